"""Mesh property checks (delmesh.checks) against a slow exact reference in this file.

The reference below uses only fractions.Fraction (every float64 is a rational, so the
arithmetic is exact; the determinants are tests/naive.py's) and obvious brute-force
loops; it shares no code with delmesh.
Overlaps are decided there by clipping one triangle with the other and measuring
the area of the intersection, an independent criterion from the separating-edge
test delmesh uses.
"""
from __future__ import annotations

import itertools
from collections import Counter, defaultdict
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import delmesh
from delmesh import Grid, InvalidInputError
from delmesh import checks as C
from delmesh.kernels.checks import dot_sign
from naive import exact_points, incircle, orient

# ======================================================================
# the exact reference
# ======================================================================


def r_dot(a, b, w):
    return (a[0] - w[0]) * (b[0] - w[0]) + (a[1] - w[1]) * (b[1] - w[1])


def r_local_edges(cell):
    """[(j, a, b)]: edge j of the cell, opposite vertex j, from a to b."""
    return [(j, cell[(j + 1) % 3], cell[(j + 2) % 3]) for j in range(3)]


def r_edge_cells(cells):
    """unordered edge -> list of (t, j)."""
    out = defaultdict(list)
    for t, cell in enumerate(cells):
        for j, a, b in r_local_edges(cell):
            out[frozenset((a, b))].append((t, j))
    return out


def r_clip_area2(P, Q):
    """Twice the area of the intersection of CCW triangles P and Q (Sutherland-Hodgman)."""
    poly = list(P)
    for i in range(3):
        a, b = Q[i], Q[(i + 1) % 3]
        new = []
        for k in range(len(poly)):
            cur, nxt = poly[k], poly[(k + 1) % len(poly)]
            oc, on = orient(a, b, cur), orient(a, b, nxt)
            if oc >= 0:
                new.append(cur)
            if (oc > 0 > on) or (oc < 0 < on):
                s = oc / (oc - on)
                new.append((cur[0] + s * (nxt[0] - cur[0]), cur[1] + s * (nxt[1] - cur[1])))
        poly = new
        if len(poly) < 3:
            return Fraction(0)
    return sum((orient(poly[0], poly[i], poly[i + 1]) for i in range(1, len(poly) - 1)), Fraction(0))


def ref_admissibility(points, cells):
    P = exact_points(points)
    cells = [tuple(c) for c in np.asarray(cells).tolist()]
    signed_areas = [orient(P[a], P[b], P[c]) for a, b, c in cells]
    out = {
        "inverted": {t for t, o in enumerate(signed_areas) if o < 0},
        "degenerate": {t for t, o in enumerate(signed_areas) if o == 0},
    }
    first = {}
    dups = set()
    for t, c in enumerate(cells):
        key = tuple(sorted(c))
        if key in first:
            dups.add((first[key], t))
        else:
            first[key] = t
    out["duplicate_cells"] = dups
    und, dire = Counter(), Counter()
    for c in cells:
        for _, a, b in r_local_edges(c):
            if a != b:
                und[(min(a, b), max(a, b))] += 1
                dire[(a, b)] += 1
    out["nonmanifold_edges"] = {e for e, k in und.items() if k > 2}
    out["same_direction_edges"] = {e for e, k in dire.items() if k > 1}
    used = sorted({v for c in cells for v in c})
    best = {}
    for v in used:
        for t, c in enumerate(cells):
            if v in c:
                continue
            for j, a, b in r_local_edges(c):
                if orient(P[a], P[b], P[v]) == 0 and r_dot(P[a], P[b], P[v]) < 0:
                    key = (v, frozenset((a, b)))
                    if key not in best or best[key][0] > t:
                        best[key] = (t, j)
    out["hanging_nodes"] = {(v, t, j) for (v, _), (t, j) in best.items()}
    ccw = []
    for (a, b, c), o in zip(cells, signed_areas):
        ccw.append((P[a], P[b], P[c]) if o > 0 else (P[a], P[c], P[b]))
    over = set()
    for s, t in itertools.combinations(range(len(cells)), 2):
        if signed_areas[s] != 0 and signed_areas[t] != 0 and r_clip_area2(ccw[s], ccw[t]) > 0:
            over.add((s, t))
    out["overlapping_cells"] = over
    groups = defaultdict(list)
    for v in used:
        groups[P[v]].append(v)
    out["coincident_points"] = {(g[0], w) for g in groups.values() for w in g[1:]}
    return out


def ref_delaunay(points, cells, exempt=()):
    """Rows (t, j), t the lower cell, of interior non-exempt edges not locally Delaunay."""
    P = exact_points(points)
    cells = np.asarray(cells).tolist()
    exempt = {frozenset(map(int, e)) for e in exempt}
    bad = set()
    for e, sides in r_edge_cells(cells).items():
        if len(sides) != 2 or e in exempt:
            continue
        (t, j), (u, i) = sorted(sides)
        a, b, c = cells[t]
        w = cells[u][i]
        if incircle(P[a], P[b], P[c], P[w]) > 0:
            bad.add((t, j))
    return bad


def ref_globally_delaunay(points, cells):
    """No point strictly inside any cell's circumcircle (brute force)."""
    P = exact_points(points)
    for a, b, c in np.asarray(cells).tolist():
        for v in range(len(P)):
            if incircle(P[a], P[b], P[c], P[v]) > 0:
                return False
    return True


def ref_angle_signs(points, cells):
    P = exact_points(points)
    out = []
    for cell in np.asarray(cells).tolist():
        row = []
        for j in range(3):
            d = r_dot(P[cell[(j + 1) % 3]], P[cell[(j + 2) % 3]], P[cell[j]])
            row.append((d > 0) - (d < 0))
        out.append(row)
    return out


def ref_boundary_conforming(points, cells, bfaces=(), regions=None):
    cells_l = np.asarray(cells).tolist()
    m = len(cells_l)
    regions = [1] * m if regions is None else list(regions)
    signs = ref_angle_signs(points, cells)
    bset = {frozenset(map(int, e)) for e in bfaces}
    boundary, interface = set(), set()
    ec = r_edge_cells(cells_l)
    for e, sides in ec.items():
        for t, j in sides:
            if signs[t][j] >= 0:
                continue
            if len(sides) == 1 or e in bset:
                boundary.add((t, j))
            if len(sides) == 2 and len({regions[s] for s, _ in sides}) == 2:
                interface.add((t, j))
    missing = {k for k, e in enumerate(bfaces) if frozenset(map(int, e)) not in ec}
    return {
        "non_delaunay": ref_delaunay(points, cells),
        "non_gabriel_boundary": boundary,
        "non_gabriel_interface": interface,
        "bfaces_not_edges": missing,
    }


def rows(arr):
    a = np.asarray(arr)
    if a.ndim == 1:
        return set(a.tolist())
    return {tuple(r) for r in a.tolist()}


def assert_admissibility_matches(grid):
    got = C.admissibility_offenders(grid)
    ref = ref_admissibility(grid.points, grid.cells)
    for name, expected in ref.items():
        assert rows(getattr(got, name)) == expected, name
    assert got.ok == all(len(v) == 0 for v in ref.values())
    return got


def assert_boundary_conforming_matches(grid):
    got = C.boundary_conforming_offenders(grid)
    ref = ref_boundary_conforming(grid.points, grid.cells, grid.bfaces.tolist(), grid.cell_regions.tolist())
    for name, expected in ref.items():
        assert rows(getattr(got, name)) == expected, name
    return got


def assert_all_match(grid):
    """Every check agrees with the reference; returns the check_all summary."""
    assert_admissibility_matches(grid)
    assert rows(C.delaunay_offenders(grid)) == ref_delaunay(grid.points, grid.cells)
    assert rows(C.constrained_delaunay_offenders(grid)) == ref_delaunay(grid.points, grid.cells, grid.bfaces.tolist())
    assert_boundary_conforming_matches(grid)
    signs = ref_angle_signs(grid.points, grid.cells)
    assert C.angle_signs(grid).tolist() == signs
    P = exact_points(grid.points)
    degenerate = {t for t, (a, b, c) in enumerate(grid.cells.tolist()) if orient(P[a], P[b], P[c]) == 0}
    assert rows(C.acute_offenders(grid)) == {t for t, s in enumerate(signs) if min(s) <= 0} | degenerate
    assert rows(C.weakly_acute_offenders(grid)) == {t for t, s in enumerate(signs) if min(s) < 0} | degenerate
    return C.check_all(grid)


def transformed(grid, scale=1.0, shift=0.0):
    """The same mesh with points scaled and shifted (exact for powers of two)."""
    return Grid(points=np.asarray(grid.points) * scale + shift, cells=grid.cells, bfaces=grid.bfaces,
                cell_regions=grid.cell_regions, bface_regions=grid.bface_regions)


TRANSFORMS = [(1.0, 0.0), (1e-9, 0.0), (1e9, 0.0), (1.0, 1e6), (2.0 ** -30, 2.0 ** 20)]


def flip(cells, t, j, neighbors):
    """Flip edge j of cell t (convex quad assumed); returns new cells."""
    cells = np.array(cells)
    u = neighbors[t, j]
    r, p, q = cells[t, j], cells[t, (j + 1) % 3], cells[t, (j + 2) % 3]
    w = [v for v in cells[u] if v != p and v != q][0]
    cells[t] = (r, p, w)
    cells[u] = (r, w, q)
    return cells


# ======================================================================
# hand-made meshes
# ======================================================================

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def square_grid():
    return Grid(points=SQUARE, cells=[[0, 1, 2], [0, 2, 3]], bfaces=[[0, 1], [1, 2], [2, 3], [3, 0]])


def hexagon_fan():
    ang = np.arange(6) * np.pi / 3
    pts = np.vstack([[0.0, 0.0], np.column_stack([np.cos(ang), np.sin(ang)])])
    cells = [[0, 1 + k, 1 + (k + 1) % 6] for k in range(6)]
    bfaces = [[1 + k, 1 + (k + 1) % 6] for k in range(6)]
    return Grid(points=pts, cells=cells, bfaces=bfaces)


@pytest.mark.parametrize("make", [square_grid, hexagon_fan, lambda: Grid.tensor([0, 0.5, 2, 2.25], [0, 1, 1.5])])
@pytest.mark.parametrize("scale,shift", TRANSFORMS)
def test_admissible_hand_made(make, scale, shift):
    grid = transformed(make(), scale, shift)
    report = assert_admissibility_matches(grid)
    assert report.ok and C.is_admissible(grid)
    assert all(v == 0 for v in report.counts().values())
    summary = assert_all_match(grid)
    assert summary["admissible"]["ok"] and summary["delaunay"]["ok"]


def test_hanging_node_square():
    # (A, C, D) is one half of the square; the other half is split at M, the midpoint
    # of AC, into (A, B, M) and (B, C, M): M hangs on the edge AC of the first cell.
    pts = np.vstack([SQUARE, [[0.5, 0.5]]])
    grid = Grid(points=pts, cells=[[0, 2, 3], [0, 1, 4], [1, 2, 4]])
    for scale, shift in TRANSFORMS:
        g = transformed(grid, scale, shift)
        rep = assert_admissibility_matches(g)
        assert rep.hanging_nodes.tolist() == [[4, 0, 2]]  # edge AC is opposite D (j = 2)
        assert rep.counts() == {**{k: 0 for k in rep.counts()}, "hanging_nodes": 1}
        assert not C.is_admissible(g)
    summary = C.check_all(grid)
    assert summary["admissible"]["counts"]["hanging_nodes"] == 1
    assert "  FEM-admissible: no (1 hanging nodes)" in C.format_summary(summary)
    # the conforming version (M a vertex of all four cells) is admissible
    fixed = Grid(points=pts, cells=[[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    assert C.is_admissible(fixed)


def test_hanging_node_at_extreme_coordinates():
    # coordinates near the top of the float range: differences overflow in floats
    pts = np.vstack([(SQUARE - 0.5) * 2e307 * 10, [[0.0, 0.0]]])
    with np.errstate(over="ignore"):
        assert np.isfinite(pts).all() and pts.max() - pts.min() == np.inf
    grid = Grid(points=pts, cells=[[0, 2, 3], [0, 1, 4], [1, 2, 4]])
    rep = assert_admissibility_matches(grid)
    assert rep.hanging_nodes.tolist() == [[4, 0, 2]]
    assert_all_match(grid)


def test_hanging_node_near_miss_is_not_hanging():
    # M moved off the diagonal by one ulp: no hanging node, but the cells overlap or
    # leave a sliver uncovered; exactness decides
    pts = np.vstack([SQUARE, [[0.5, np.nextafter(0.5, 1.0)]]])
    grid = Grid(points=pts, cells=[[0, 2, 3], [0, 1, 4], [1, 2, 4]])
    rep = assert_admissibility_matches(grid)
    assert len(rep.hanging_nodes) == 0
    # M above the diagonal lies inside (A, C, D): both small cells poke into it
    assert rep.overlapping_cells.tolist() == [[0, 1], [0, 2]]
    pts[4, 1] = np.nextafter(0.5, 0.0)
    rep = assert_admissibility_matches(Grid(points=pts, cells=grid.cells))
    assert rep.ok  # a gap along the diagonal is not an admissibility defect of the cells


def test_inverted_cell():
    grid = Grid(points=SQUARE, cells=[[0, 1, 2], [0, 3, 2]])  # second one clockwise
    rep = assert_admissibility_matches(grid)
    assert rep.inverted.tolist() == [1]
    assert rep.same_direction_edges.tolist() == [[2, 0]]
    assert len(rep.overlapping_cells) == 0  # reoriented, the two halves do not overlap
    assert not C.is_admissible(grid)


def test_folded_vertex_overlaps():
    # the centre of the hexagon fan pushed outside: some cells invert and overlap others
    g = hexagon_fan()
    pts = np.array(g.points)
    pts[0] = [1.6, 0.3]
    folded = Grid(points=pts, cells=g.cells)
    rep = assert_admissibility_matches(folded)
    assert len(rep.inverted) > 0 and len(rep.overlapping_cells) > 0


def test_degenerate_and_duplicate_cells():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]])
    grid = Grid(points=pts, cells=[[0, 1, 3], [1, 2, 3], [0, 2, 1], [3, 1, 0], [0, 0, 3]])
    rep = assert_admissibility_matches(grid)
    assert rep.degenerate.tolist() == [2, 4]
    assert rep.duplicate_cells.tolist() == [[0, 3]]
    # vertex 1 lies inside edge 0-2 of the flat cell 2, but is its own vertex: not hanging
    assert len(rep.hanging_nodes) == 0
    assert rep.inverted.tolist() == [3]
    assert rep.overlapping_cells.tolist() == [[0, 3]]
    # a degenerate cell has no angles: never acute
    assert {2, 4} <= set(C.acute_offenders(grid).tolist())
    assert {2, 4} <= set(C.weakly_acute_offenders(grid).tolist())


def test_nonmanifold_edge():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 1.0], [0.5, -1.0], [0.6, 2.0]])
    grid = Grid(points=pts, cells=[[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    rep = assert_admissibility_matches(grid)
    assert rep.nonmanifold_edges.tolist() == [[0, 1]]
    assert rep.same_direction_edges.tolist() == [[0, 1]]
    assert rep.overlapping_cells.tolist() == [[0, 2]]


def test_stacked_components_overlap():
    # two separate triangles, one above the other: no edge is shared, no vertex lies on
    # an edge, the area identity holds - only a pairwise test sees the overlap
    pts = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [1.0, 1.0], [2.0, 1.0], [1.0, 2.0]])
    grid = Grid(points=pts, cells=[[0, 1, 2], [3, 4, 5]])
    rep = assert_admissibility_matches(grid)
    assert rep.counts() == {**{k: 0 for k in rep.counts()}, "overlapping_cells": 1}
    assert rep.overlapping_cells.tolist() == [[0, 1]]


def test_star_winding_twice():
    # seven ring vertices at angles 4 pi k / 7 around the centre: every edge is shared
    # by two cells in opposite directions, all cells are counterclockwise, yet the star
    # covers the disc twice
    ang = 4 * np.pi * np.arange(7) / 7
    pts = np.vstack([[0.0, 0.0], np.column_stack([np.cos(ang), np.sin(ang)])])
    cells = [[0, 1 + k, 1 + (k + 1) % 7] for k in range(7)]
    grid = Grid(points=pts, cells=cells)
    rep = assert_admissibility_matches(grid)
    assert len(rep.inverted) == len(rep.same_direction_edges) == len(rep.nonmanifold_edges) == 0
    assert len(rep.overlapping_cells) > 0


def test_coincident_points():
    # two triangles touching along a geometric edge whose vertices are duplicated
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    grid = Grid(points=pts, cells=[[0, 1, 2], [3, 4, 5]])
    rep = assert_admissibility_matches(grid)
    assert rep.coincident_points.tolist() == [[0, 3], [2, 4]]
    assert len(rep.overlapping_cells) == 0 and len(rep.hanging_nodes) == 0
    # unused points are ignored
    pts2 = np.vstack([SQUARE, [[0.0, 0.0], [0.5, 0.5]]])
    assert C.is_admissible(Grid(points=pts2, cells=[[0, 1, 2], [0, 2, 3]]))


def test_obtuse_pair_not_delaunay_then_flipped():
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.2], [1.0, -0.2]])
    grid = Grid(points=pts, cells=[[0, 1, 2], [1, 0, 3]])
    for scale, shift in TRANSFORMS:
        g = transformed(grid, scale, shift)
        assert C.delaunay_offenders(g).tolist() == [[0, 2]]
        assert not C.is_delaunay(g)
        assert_all_match(g)
    flipped = Grid(points=pts, cells=flip(grid.cells, 0, 2, grid.neighbors))
    assert C.is_admissible(flipped)
    assert C.is_delaunay(flipped)
    assert ref_globally_delaunay(pts, flipped.cells)
    assert_all_match(flipped)
    # as a constraint the non-Delaunay edge is fine
    constrained = Grid(points=pts, cells=grid.cells, bfaces=[[0, 1]])
    assert C.is_constrained_delaunay(constrained)
    assert not C.is_constrained_delaunay(constrained, segments=np.zeros((0, 2), int))
    assert C.is_constrained_delaunay(grid, segments=[[1, 0]])
    assert not C.is_constrained_delaunay(grid)


def test_cocircular_quad_is_delaunay_either_way():
    for cells in ([[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]):
        g = Grid(points=SQUARE, cells=cells)
        assert C.is_delaunay(g) and C.is_weakly_acute(g) and not C.is_acute(g)
        assert C.is_boundary_conforming_delaunay(g)


def test_right_triangle_weakly_acute_not_acute():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    for scale, shift in TRANSFORMS:
        g = transformed(Grid(points=pts, cells=[[0, 1, 2]]), scale, shift)
        assert C.angle_signs(g).tolist() == [[0, 1, 1]] or shift != 0.0
        assert C.is_weakly_acute(g) == (ref_angle_signs(g.points, g.cells)[0][0] >= 0)
        assert_all_match(g)
    g = Grid(points=pts, cells=[[0, 1, 2]])
    assert C.is_weakly_acute(g) and not C.is_acute(g)
    assert C.acute_offenders(g).tolist() == [0]
    assert C.weakly_acute_offenders(g).tolist() == []
    # an equilateral-ish triangle is acute
    assert C.is_acute(Grid(points=[[0, 0], [2, 0], [1, 1.5]], cells=[[0, 1, 2]]))


def test_right_angle_exact_at_large_offset():
    # at offset 1e6 + a tiny grid, the right angle must still be exactly right
    h = 2.0 ** -20
    pts = np.array([[0.0, 0.0], [3 * h, 0.0], [0.0, 5 * h]]) + 1e6
    g = Grid(points=pts, cells=[[0, 1, 2]])
    assert C.angle_signs(g)[0, 0] == 0
    pts[2, 0] = np.nextafter(pts[2, 0], 0.0)  # one ulp to the left: obtuse
    g = Grid(points=pts, cells=[[0, 1, 2]])
    assert C.angle_signs(g)[0, 0] == -1
    assert C.weakly_acute_offenders(g).tolist() == [0]


def test_non_gabriel_boundary_edge():
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.5]])
    g = Grid(points=pts, cells=[[0, 1, 2]], bfaces=[[0, 1], [1, 2], [2, 0]])
    rep = assert_boundary_conforming_matches(g)
    assert rep.non_gabriel_boundary.tolist() == [[0, 2]]
    assert len(rep.non_delaunay) == len(rep.non_gabriel_interface) == 0
    assert C.is_delaunay(g) and not C.is_boundary_conforming_delaunay(g)
    # no bfaces given: the mesh boundary still counts
    g2 = Grid(points=pts, cells=[[0, 1, 2]])
    assert C.boundary_conforming_offenders(g2).non_gabriel_boundary.tolist() == [[0, 2]]


def test_non_gabriel_interface():
    # a Delaunay pair: the angle at vertex 2 is obtuse, the one at vertex 3 acute
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [1.0, -3.0]])
    cells = [[0, 1, 2], [1, 0, 3]]
    same = Grid(points=pts, cells=cells, cell_regions=[1, 1])
    assert C.is_delaunay(same)
    assert C.is_boundary_conforming_delaunay(same)
    two = Grid(points=pts, cells=cells, cell_regions=[1, 2])
    rep = assert_boundary_conforming_matches(two)
    assert rep.non_gabriel_interface.tolist() == [[0, 2]]
    assert len(rep.non_gabriel_boundary) == 0 and len(rep.non_delaunay) == 0
    assert not C.is_boundary_conforming_delaunay(two)
    # an interior bface (a segment between equal regions) is a boundary face too
    seg = Grid(points=pts, cells=cells, bfaces=[[1, 0]])
    rep = assert_boundary_conforming_matches(seg)
    assert rep.non_gabriel_boundary.tolist() == [[0, 2]]
    summary = C.check_all(two)
    assert not summary["boundary_conforming_delaunay"]["ok"]
    assert summary["boundary_conforming_delaunay"]["counts"]["non_gabriel_interface"] == 1


def test_bfaces_not_edges():
    g = Grid(points=SQUARE, cells=[[0, 1, 2], [0, 2, 3]], bfaces=[[0, 1], [1, 3]])
    rep = C.boundary_conforming_offenders(g)
    assert rep.bfaces_not_edges.tolist() == [1]
    assert not rep.ok


# ======================================================================
# tensor grids
# ======================================================================


@pytest.mark.parametrize("x,y", [
    (np.linspace(0, 1, 5), np.linspace(0, 1, 4)),
    (np.array([0.0, 0.1, 0.5, 0.6, 2.0]), np.array([-1.0, 0.0, 1e-3, 3.0])),
    (np.linspace(0, 1, 11) ** 2, np.geomspace(1, 100, 7)),
])
def test_tensor_grids(x, y):
    g = Grid.tensor(x, y)
    summary = assert_all_match(g)
    assert summary["admissible"]["ok"]
    assert summary["delaunay"]["ok"]
    assert summary["constrained_delaunay"]["ok"]
    assert summary["boundary_conforming_delaunay"]["ok"]
    assert summary["weakly_acute"]["ok"]
    assert not summary["acute"]["ok"]
    assert summary["acute"]["count"] == g.n_cells  # every cell has its right angle
    # every rectangle is a cocircular quadruple: the diagonal is exactly neutral
    P = exact_points(g.points)
    zero = 0
    for e, sides in r_edge_cells(g.cells.tolist()).items():
        if len(sides) == 2:
            (t, j), (u, i) = sides
            a, b, c = g.cells[t].tolist()
            zero += incircle(P[a], P[b], P[c], P[int(g.cells[u][i])]) == 0
    assert zero >= (len(x) - 1) * (len(y) - 1)
    lines = C.format_summary(summary)
    assert any("acute: no" in s for s in lines) and any("Delaunay: yes" in s for s in lines)


def test_tensor_grid_large_offsets():
    for scale, shift in TRANSFORMS:
        g = transformed(Grid.tensor(np.linspace(0, 1, 4), np.linspace(0, 2, 3)), scale, shift)
        assert C.is_delaunay(g) and C.is_weakly_acute(g) and C.is_boundary_conforming_delaunay(g)
        assert C.is_admissible(g)


# ======================================================================
# random Delaunay triangulations
# ======================================================================


@pytest.mark.parametrize("seed", range(3))
def test_random_delaunay_then_flip(seed):
    rng = np.random.default_rng(seed)
    pts = rng.random((40, 2)) * 10 ** rng.uniform(-3, 3)
    g = delmesh.triangulate(pts)
    assert ref_globally_delaunay(pts, g.cells)
    summary = assert_all_match(g)
    assert summary["admissible"]["ok"] and summary["delaunay"]["ok"]
    # flip an interior edge whose quadrilateral is convex
    P = exact_points(pts)
    nb = g.neighbors
    for t, j in itertools.product(range(g.n_cells), range(3)):
        if nb[t, j] < 0:
            continue
        new = flip(g.cells, t, j, nb)
        if all(orient(*(P[v] for v in new[s])) > 0 for s in (t, nb[t, j])):
            break
    bad = Grid(points=pts, cells=new)
    off = C.delaunay_offenders(bad)
    assert len(off) >= 1
    # the new diagonal is among the offenders
    a, b = new[t][0], new[t][2]
    assert any({int(bad.cells[s][(i + 1) % 3]), int(bad.cells[s][(i + 2) % 3])} == {a, b} for s, i in off.tolist())
    assert_all_match(bad)
    assert C.is_admissible(bad)


def test_mesher_consistency_switch_still_uses_delaunay_offenders():
    pts = np.random.default_rng(4).random((500, 2))
    g = delmesh.triangulate(pts, "C")
    assert C.is_delaunay(g)


def test_integer_grid_delaunay():
    # many cocircular quadruples; whatever diagonal the mesher picks is Delaunay
    x, y = np.meshgrid(np.arange(6.0), np.arange(5.0))
    pts = np.column_stack([x.ravel(), y.ravel()])
    g = delmesh.triangulate(pts)
    summary = assert_all_match(g)
    assert summary["delaunay"]["ok"] and summary["admissible"]["ok"]


coords = st.integers(min_value=-4, max_value=4).map(float)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(coords, coords), min_size=3, max_size=14, unique=True))
def test_property_triangulations_agree_with_reference(pts):
    pts = np.array(pts)
    # skip collinear sets (no triangles)
    P = exact_points(pts)
    if all(orient(P[0], P[1], P[k]) == 0 for k in range(2, len(P))):
        return
    g = delmesh.triangulate(pts)
    summary = assert_all_match(g)
    assert summary["admissible"]["ok"]
    assert summary["delaunay"]["ok"] and ref_globally_delaunay(pts, g.cells)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_property_perturbed_meshes_agree_with_reference(data):
    # a small tensor grid with some vertices moved to integer points, some cells
    # reversed: inversions, folds, overlaps, hanging and coincident vertices
    g = Grid.tensor(np.arange(4.0), np.arange(3.0))
    pts = np.array(g.points)
    cells = np.array(g.cells)
    for _ in range(data.draw(st.integers(1, 3))):
        v = data.draw(st.integers(0, len(pts) - 1))
        pts[v] = [data.draw(st.integers(-1, 4)) * 0.5 + 0.5, data.draw(st.integers(-1, 3)) * 0.5]
    for t in data.draw(st.lists(st.integers(0, len(cells) - 1), max_size=2)):
        cells[t] = cells[t][::-1]
    grid = Grid(points=pts, cells=cells, bfaces=g.bfaces)
    assert_all_match(grid)


def test_graded_mesh_and_stacked_copy():
    # strongly graded points (the multi-level bucket search), then a shifted, shrunken
    # copy stacked on top: every overlap found, compared with the reference restricted
    # to bounding-box candidates
    rng = np.random.default_rng(5)
    r = np.exp(-12 * rng.random(250))
    phi = 2 * np.pi * rng.random(250)
    pts = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    g = delmesh.triangulate(pts)
    rep = C.admissibility_offenders(g)
    assert rep.ok
    n, m = g.n_points, g.n_cells
    sub = g.cells[:40]
    both = Grid(points=np.vstack([pts, pts * 0.7 + 0.01]), cells=np.vstack([g.cells, sub + n]))
    got = rows(C.admissibility_offenders(both).overlapping_cells)
    P = exact_points(both.points)
    cells = both.cells.tolist()
    lo = both.points[both.cells].min(axis=1)
    hi = both.points[both.cells].max(axis=1)
    expected = set()
    for s in range(len(cells)):
        touch = np.flatnonzero((lo[:, 0] <= hi[s, 0]) & (hi[:, 0] >= lo[s, 0])
                               & (lo[:, 1] <= hi[s, 1]) & (hi[:, 1] >= lo[s, 1]))
        for t in touch[touch > s].tolist():
            if r_clip_area2([P[v] for v in cells[s]], [P[v] for v in cells[t]]) > 0:
                expected.add((s, t))
    assert got == expected
    assert all(t >= m for _, t in got)  # the original mesh has no overlaps of its own
    assert len(got) > 40


# ======================================================================
# exact dot sign
# ======================================================================


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=6, max_size=6),
       st.sampled_from([0.0, 1e6, -3e9, 1e-8]), st.sampled_from([1.0, 1e-9, 1e9]))
def test_dot_sign_against_fractions(c, shift, scale):
    c = [x * scale + shift for x in c]
    # push towards exact zero: w on the circle with diameter ab (nearly)
    a, b, w = (c[0], c[1]), (c[2], c[3]), (c[4], c[5])
    ref = r_dot(*exact_points([a, b, w]))
    assert dot_sign(a[0], a[1], b[0], b[1], w[0], w[1]) == (ref > 0) - (ref < 0)


def test_dot_sign_near_zero_cases():
    rng = np.random.default_rng(1)
    for _ in range(300):
        ax, ay = rng.normal(size=2)
        # w on the Thales circle of a = (ax, ay), b = (-ax, -ay), then nudged by ulps
        phi = rng.uniform(0, 2 * np.pi)
        rad = np.hypot(ax, ay)
        wx, wy = rad * np.cos(phi), rad * np.sin(phi)
        for k in range(-2, 3):
            wxk = wx
            for _ in range(abs(k)):
                wxk = np.nextafter(wxk, np.inf if k > 0 else -np.inf)
            for off in (0.0, 1e6, 2.0 ** 60):
                args = (ax + off, ay + off, -ax + off, -ay + off, wxk + off, wy + off)
                ref = r_dot(*exact_points([args[0:2], args[2:4], args[4:6]]))
                assert dot_sign(*args) == (ref > 0) - (ref < 0)
    # huge and tiny magnitudes, coincident points
    assert dot_sign(1e300, 0.0, 0.0, 1e300, 0.0, 0.0) == 0
    assert dot_sign(1e300, 1.0, -1e300, 1.0, 0.0, 0.0) == -1
    assert dot_sign(1e-300, 1e-300, 2e-300, -1e-300, 0.0, 0.0) == 1
    assert dot_sign(1.0, 2.0, 5.0, 7.0, 1.0, 2.0) == 0


# ======================================================================
# input handling, check_all, large meshes
# ======================================================================


def test_bad_input():
    with pytest.raises(InvalidInputError):
        C.delaunay_offenders(np.zeros((3, 2)))
    g = square_grid()
    with pytest.raises(InvalidInputError):
        C.constrained_delaunay_offenders(g, segments=[[0, 9]])
    with pytest.raises(InvalidInputError):
        C.constrained_delaunay_offenders(g, segments=[0, 1, 2])
    with pytest.raises(InvalidInputError):
        C.constrained_delaunay_offenders(g, segments=[[0.5, 1.0]])


def test_empty_and_tiny_grids():
    for cells in (np.zeros((0, 3), int), [[0, 1, 2]]):
        g = Grid(points=[[0, 0], [1, 0], [0, 1]], cells=cells)
        summary = C.check_all(g)
        assert summary["admissible"]["ok"] and summary["delaunay"]["ok"]
    # all vertices of a cell at one point
    g = Grid(points=[[1, 1], [1, 1], [1, 1]], cells=[[0, 1, 2], [0, 2, 1]])
    rep = assert_admissibility_matches(g)
    assert rep.degenerate.tolist() == [0, 1]


def test_results_are_int64_and_read_only():
    g = Grid(points=np.vstack([SQUARE, [[0.5, 0.5]]]), cells=[[0, 2, 3], [0, 1, 4], [1, 2, 4]])
    rep = C.admissibility_offenders(g)
    arrays = list(rep.as_dict().values()) + [C.delaunay_offenders(g), C.acute_offenders(g),
                                              C.constrained_delaunay_offenders(g)]
    arrays += list(C.boundary_conforming_offenders(g).as_dict().values())
    for arr in arrays:
        assert arr.dtype == np.int64 and not arr.flags.writeable
    assert C.delaunay_offenders(g).shape == (0, 2)
    assert rep.hanging_nodes.shape == (1, 3)


def test_large_random_mesh():
    # performance sanity only (no timing assertion): 1e5 points, every check
    pts = np.random.default_rng(11).random((100_000, 2))
    g = delmesh.triangulate(pts)
    summary = C.check_all(g)
    assert summary["admissible"]["ok"], summary["admissible"]["counts"]
    assert summary["delaunay"]["ok"] and summary["constrained_delaunay"]["ok"]
    assert summary["weakly_acute"]["count"] > 0  # random meshes have obtuse cells
    # one flipped edge is found among 2e5 cells
    nb = g.neighbors
    P = g.points
    for t in range(g.n_cells):
        j = 0
        if nb[t, j] < 0:
            continue
        new = flip(g.cells, t, j, nb)
        q = P[new[[t, nb[t, j]]]]
        o = ((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
             - (q[:, 1, 1] - q[:, 0, 1]) * (q[:, 2, 0] - q[:, 0, 0]))
        if (o > 1e-12).all():
            break
    bad = Grid(points=pts, cells=new)
    assert len(C.delaunay_offenders(bad)) >= 1
    assert C.is_admissible(bad)
