"""Slow, obviously correct references in exact rational arithmetic (no delmesh code).

Every float64 is a rational number, so ``Fraction(x)`` is exact, and so are the
determinants below. Used to check delmesh's outputs independently of its predicates.
"""
from __future__ import annotations

import math
from collections import Counter
from fractions import Fraction

import numpy as np


def exact_points(points) -> list[tuple[Fraction, Fraction]]:
    return [(Fraction(float(x)), Fraction(float(y))) for x, y in np.asarray(points, dtype=float)]


def orient(a, b, c) -> Fraction:
    """Twice the signed area of triangle abc (positive if counterclockwise)."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def incircle(a, b, c, d) -> Fraction:
    """Positive iff d is strictly inside the circle through the CCW triangle abc."""
    rows = []
    for p in (a, b, c):
        dx, dy = p[0] - d[0], p[1] - d[1]
        rows.append((dx, dy, dx * dx + dy * dy))
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = rows
    return a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)


def convex_hull_ring(pts) -> list:
    """The corners of the convex hull of exact points, counterclockwise (monotone chain;
    points in the middle of a hull edge are left out); [] for fewer than 3 distinct."""
    ps = sorted(set(pts))
    if len(ps) < 3:
        return []

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and orient(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    return half(ps)[:-1] + half(ps[::-1])[:-1]


def convex_hull_area2(pts) -> Fraction:
    """Twice the area of the convex hull of exact points."""
    hull = convex_hull_ring(pts)
    return sum((orient(hull[0], hull[i], hull[i + 1]) for i in range(1, len(hull) - 1)), Fraction(0))


def triangle_areas(p):
    """Areas (m,) of triangles given by their corners (m, 3, 2), in floating point."""
    u, v = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])


def containing_triangle(points, triangles, xy):
    """For each point of xy (k, 2), the first of the triangles (points[triangles]) that
    holds it by barycentric coordinates (tolerance 1e-12), or -1."""
    p = points[triangles]
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    d = (b[:, 1] - c[:, 1]) * (a[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (a[:, 1] - c[:, 1])
    out = []
    for x, y in xy:
        l1 = ((b[:, 1] - c[:, 1]) * (x - c[:, 0]) + (c[:, 0] - b[:, 0]) * (y - c[:, 1])) / d
        l2 = ((c[:, 1] - a[:, 1]) * (x - c[:, 0]) + (a[:, 0] - c[:, 0]) * (y - c[:, 1])) / d
        inside = (l1 >= -1e-12) & (l2 >= -1e-12) & (1 - l1 - l2 >= -1e-12)
        out.append(int(inside.argmax()) if inside.any() else -1)
    return out


def check_delaunay_triangulation(points, triangles, *, used=None, check_boundary=None) -> None:
    """Assert that ``triangles`` is a Delaunay triangulation of the distinct ``points``.

    Checks, exactly: every triangle strictly CCW; every edge used once or twice, twice
    with opposite directions (a manifold); the triangles' areas sum to the convex
    hull's area (so they cover it without overlap); every interior edge locally
    Delaunay (which, for a triangulation of the hull, makes it globally Delaunay);
    every distinct point is a vertex (``used``: indices that must appear, default all
    points whose coordinates are distinct, first occurrence); and (``check_boundary``,
    default for up to 600 points, O(n h)) every boundary edge is a hull edge, which with
    the rest rules out folded coverings.
    """
    P = exact_points(points)
    if check_boundary is None:
        check_boundary = len(P) <= 600
    T = np.asarray(triangles)
    assert T.ndim == 2 and T.shape[1] == 3
    directed = Counter()
    area2 = Fraction(0)
    for a, b, c in T.tolist():
        o = orient(P[a], P[b], P[c])
        assert o > 0, f"triangle {(a, b, c)} is not strictly counterclockwise"
        area2 += o
        for u, v in ((a, b), (b, c), (c, a)):
            directed[(u, v)] += 1
    assert max(directed.values()) == 1, "a directed edge is used twice: overlapping triangles"
    assert area2 == convex_hull_area2(P), "triangles do not cover the convex hull exactly"
    apex = {}
    for a, b, c in T.tolist():
        apex[(a, b)] = c
        apex[(b, c)] = a
        apex[(c, a)] = b
    for (u, v), w in apex.items():
        x = apex.get((v, u))
        if x is not None:
            assert incircle(P[u], P[v], P[w], P[x]) <= 0, f"edge {(u, v)} is not locally Delaunay"
        elif check_boundary:
            # a boundary edge must have every point on its inner side: it is a hull edge
            assert all(orient(P[u], P[v], p) >= 0 for p in P), f"boundary edge {(u, v)} is not on the hull"
    if used is None:
        first = {}
        for i, p in enumerate(P):
            first.setdefault(p, i)
        used = set(first.values())
    assert set(np.unique(T).tolist()) == set(used), "the vertex set differs from the distinct points"


def brute_force_empty_circles(points, triangles) -> None:
    """Assert that no point lies strictly inside any triangle's circumcircle (O(m n))."""
    P = exact_points(points)
    for a, b, c in np.asarray(triangles).tolist():
        for i, d in enumerate(P):
            assert incircle(P[a], P[b], P[c], d) <= 0, f"point {i} inside circumcircle of {(a, b, c)}"


# ---------------------------------------------------------------------------
# comparing triangulations whose rows come in another order
# ---------------------------------------------------------------------------


def tri_set(tris) -> set[tuple[int, ...]]:
    """The triangles as a set of sorted vertex triples."""
    return {tuple(sorted(t)) for t in np.asarray(tris).tolist()}


def edge_set(edges) -> set[tuple[int, ...]]:
    """The edges as a set of sorted vertex pairs."""
    return {tuple(sorted(e)) for e in np.asarray(edges).tolist()}


def edge_opposites(tris) -> dict[tuple[int, int], list[int]]:
    """Sorted edge -> the vertices opposite it in the triangles that contain it."""
    out: dict[tuple[int, int], list[int]] = {}
    for t in np.asarray(tris).tolist():
        for j in range(3):
            out.setdefault(tuple(sorted((t[(j + 1) % 3], t[(j + 2) % 3]))), []).append(t[j])
    return out


def hull_edges(tris) -> set[tuple[int, int]]:
    """The edges of only one triangle: the boundary."""
    return {e for e, opp in edge_opposites(tris).items() if len(opp) == 1}


def _interior_edge_incircles(points, tris, segments):
    """For each interior edge that is not a segment: the exact incircle determinant of
    one of its triangles and the other's apex (> 0: not locally Delaunay, 0: the two
    triangles are cocircular)."""
    P = exact_points(points)
    constrained = edge_set(segments) if len(segments) else set()
    for (a, b), opp in edge_opposites(tris).items():
        assert len(opp) <= 2, f"edge {(a, b)} is in more than two triangles"
        if len(opp) == 2 and (a, b) not in constrained:
            c, d = opp
            pa, pb = (P[a], P[b]) if orient(P[a], P[b], P[c]) > 0 else (P[b], P[a])
            yield (a, b), incircle(pa, pb, P[c], P[d])


def assert_locally_delaunay(points, tris, segments=()) -> None:
    """Assert CCW triangles and every interior edge that is not one of ``segments``
    locally Delaunay, exactly: a Delaunay (constrained Delaunay) triangulation."""
    P = exact_points(points)
    for t in np.asarray(tris).tolist():
        assert orient(P[t[0]], P[t[1]], P[t[2]]) > 0, f"triangle {t} is not counterclockwise"
    for edge, det in _interior_edge_incircles(points, tris, segments):
        assert det <= 0, f"edge {edge} is not locally Delaunay"


def is_unique_delaunay(points, tris, segments=()) -> bool:
    """True when every interior edge that is not one of ``segments`` is strictly locally
    Delaunay (no cocircular quadrilateral): then the Delaunay (constrained Delaunay)
    triangulation of the input is unique and another mesher must give the same one."""
    return all(det < 0 for _, det in _interior_edge_incircles(points, tris, segments))


def circumcenter(a, b, c) -> tuple[float, float]:
    """The circumcentre of abc, computed exactly and rounded once."""
    ax, ay = map(Fraction, a)
    bx, by = Fraction(b[0]) - ax, Fraction(b[1]) - ay
    cx, cy = Fraction(c[0]) - ax, Fraction(c[1]) - ay
    d = 2 * (bx * cy - by * cx)
    ux = (cy * (bx * bx + by * by) - by * (cx * cx + cy * cy)) / d
    uy = (bx * (cx * cx + cy * cy) - cx * (bx * bx + by * by)) / d
    return float(ax + ux), float(ay + uy)


def close(p, q, tol=1e-9) -> bool:
    """p and q within tol, relative to their magnitude (absolute below 1)."""
    scale = max(1.0, *map(abs, p), *map(abs, q))
    return math.hypot(p[0] - q[0], p[1] - q[1]) <= tol * scale


def match_points(ours, theirs, tol=1e-9) -> list[int]:
    """For each row of ours, the index of the row of theirs at the same place; asserts
    that this is a bijection."""
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    assert ours.shape == theirs.shape
    mapping = []
    for p in ours:
        k = int(np.argmin(np.hypot(*(theirs - p).T)))
        assert close(p, theirs[k], tol), f"no counterpart for {p.tolist()}"
        mapping.append(k)
    assert sorted(mapping) == list(range(len(theirs))), "the point sets differ"
    return mapping
