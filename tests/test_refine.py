"""Delaunay refinement (-q -a -D -S -Y -A): exact checks, Triangle's counts, pathological inputs.

The oracles here are independent of delmesh's own code:

* Angles, areas, in-circle and Gabriel tests are decided in exact integer arithmetic:
  every float64 is m * 2**e, so scaling all coordinates of a mesh by one power of two
  makes them Python integers (``exact_ints``), and orientations, dot products and
  in-circle determinants are then exact (``naive.orient`` / ``naive.incircle`` accept
  integers as well as Fractions).
* "An angle is below the bound" compares dot**2 with cos**2(bound) |u|**2 |v|**2 against
  a rational approximation of cos**2(bound - 1e-9 degrees); the 1e-9 degree slack is
  there because the refinement constructs Steiner points in floating point (an
  off-centre makes an angle of exactly the bound, then rounds), never to hide a real
  miss.
* Steiner point and triangle counts are compared with PyPI ``triangle`` (a test
  comparator only) for the same switches on Triangle's sample files.
"""
from __future__ import annotations

import functools
import math
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import delmesh
from delmesh.checks import admissibility_offenders, boundary_conforming_offenders, constrained_delaunay_offenders
from delmesh.errors import DelmeshError
from delmesh.mesher import RefinementWarning

from naive import containing_triangle, convex_hull_ring, incircle, orient, triangle_areas

triangle = pytest.importorskip("triangle")  # the comparator (test extra)

DATA = Path(__file__).parent / "data"
SAMPLES = [("A", "p"), ("face", "p"), ("box", "pc"), ("double_hex", "p"), ("square_circle_hole", "p")]
ANGLES = [20, 25, 30, 33]
ANGLE_SLACK_DEG = 1e-9
AREA_SLACK = Fraction(1, 10**12)  # relative: the kernel's area test is in floating point


# ---------------------------------------------------------------------------
# exact arithmetic
# ---------------------------------------------------------------------------

def exact_ints(points):
    """(P, den): P[i] = (X, Y) Python ints with points[i] == (X / den, Y / den) exactly.

    Every float64 is a dyadic rational, so the largest denominator (a power of two) is
    a common denominator of all coordinates."""
    fr = [(Fraction(float(x)), Fraction(float(y))) for x, y in np.asarray(points, dtype=float)]
    den = 1
    for x, y in fr:
        den = max(den, x.denominator, y.denominator)
    return [(int(x * den), int(y * den)) for x, y in fr], den


def _cross(u, v):
    return u[0] * v[1] - u[1] * v[0]


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1]


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def _cos2_threshold(bound_deg):
    return Fraction(math.cos(math.radians(bound_deg - ANGLE_SLACK_DEG)) ** 2)


def _angle_below(u, v, c2):
    """Exact: the angle between vectors u and v is below the angle whose cos**2 is c2 (< 90)."""
    d = _dot(u, v)
    return d > 0 and d * d * c2.denominator > c2.numerator * _dot(u, u) * _dot(v, v)


def _on_open_segment(a, b, p):
    """Exact: p lies on segment ab strictly between a and b."""
    return orient(a, b, p) == 0 and _dot(_sub(p, a), _sub(b, a)) > 0 and _dot(_sub(p, b), _sub(a, b)) > 0


def _angles_deg(P, tri):
    out = []
    for j in range(3):
        w, a, b = P[tri[j]], P[tri[(j + 1) % 3]], P[tri[(j + 2) % 3]]
        u, v = _sub(a, w), _sub(b, w)
        c = _dot(u, v) / math.sqrt(float(_dot(u, u)) * float(_dot(v, v)))
        out.append(math.degrees(math.acos(max(-1.0, min(1.0, c)))))
    return out


def convex_hull_edges(P, indices):
    """Hull edges (index pairs, CCW) of the exact points P[i], i in indices."""
    first = {}
    for i in indices:
        first.setdefault(P[i], i)
    ring = convex_hull_ring(first)
    return [(first[ring[k]], first[ring[(k + 1) % len(ring)]]) for k in range(len(ring))]


# ---------------------------------------------------------------------------
# the minimum angle rule and its exemption
# ---------------------------------------------------------------------------
#
# The rule: after -q<bound>, every triangle has all its angles >= bound, except
# triangles inside the wedge of a small input angle, which still have all angles
# >= a floor. Precisely:
#
# * An input angle is a pair of input segments (with -c, and for point sets, also the
#   convex hull edges, which act as segments) at a shared input vertex x, consecutive
#   in the circular order around x; its size phi is measured on the side that holds no
#   other segment at x (decided exactly). It is small if phi < bound.
# * Its wedge is the closed convex sector at x between the two segments, cut off by
#   the circle about x through the nearer far endpoint, together with the triangle of
#   x and the two far endpoints (the region the two segments enclose). A point is
#   taken as inside up to a relative slack of 1e-9 (split points on a segment are
#   rounded, so they lie a rounding error off its line, on either side).
# * A triangle with its three vertices in the wedge of a small input angle phi is
#   exempt from the bound but must keep every angle >= psi(phi) = arcsin(sqrt(3)/2 *
#   sin(phi / 2)) (psi < phi / 2, so the apex triangle, whose angle is phi itself,
#   meets it). The floor has the form of the bound in Shewchuk's analysis of
#   refinement near small input angles; here it is an empirical requirement that
#   Triangle 20250106 and delmesh both meet on every input of this file.
#
# Why not the narrower rule "the triangle's smallest angle lies between two of its own
# edges that are both boundary faces" (then that angle *is* the input angle): inside a
# small angle, refinement must not split every skinny triangle -- a split there
# encroaches both segments, whose splits make new skinny triangles nearer to x, without
# end (Ruppert's proof needs input angles >= 60 degrees; the remedies, concentric shells
# and not splitting triangles whose shortest edge spans the two segments, leave skinny
# triangles inside the wedge on purpose). Triangle itself leaves 6-150 such triangles on
# the pathological inputs below, all inside the wedges (test_exemption_rule_is_met_by_
# triangle). Nor the looser "at a vertex where some two bfaces meet at a small angle":
# at a vertex with segments at 0, 10 and 180 degrees, a triangle in the 170-degree
# opening with a 15-degree angle at that vertex would be excused though nothing forces it.
#
# Input angles from the bound up to 60 degrees (below Ruppert's 60, above the bound) are
# not small by this rule, so the bound applies next to them in full, although Triangle
# 20250106 misses it at some such corners (test_corner_between_bound_and_60_degrees).
# On the sample files the only input angles below 33 degrees are face.poly's two of
# 26.57 degrees (small at q30 and q33); A.poly's smallest is 45.4, face.poly also has
# two of 53.1, the others none below 60.

_SLACK2 = Fraction(1, 10**18)  # (1e-9)**2


def wedge_floor(phi_deg):
    """psi(phi) in degrees: the least angle allowed inside the wedge of an input angle phi."""
    return math.degrees(math.asin(math.sqrt(3) / 2 * math.sin(math.radians(phi_deg) / 2)))


def _left_of_or_on(u, w):
    """cross(u, w) >= -1e-9 |u| |w| (w is on the left of u, or within the slack)."""
    c = _cross(u, w)
    return c >= 0 or c * c <= _SLACK2 * _dot(u, u) * _dot(w, w)


def _around(u, v):
    """Circular order of directions, counterclockwise from the positive x axis."""
    hu = 0 if (u[1] > 0 or (u[1] == 0 and u[0] > 0)) else 1
    hv = 0 if (v[1] > 0 or (v[1] == 0 and v[0] > 0)) else 1
    if hu != hv:
        return hu - hv
    c = _cross(u, v)
    return -1 if c > 0 else (1 if c < 0 else 0)


def input_angle_wedges(P, segments, below):
    """Wedges (x, d1, d2, r2, e1, e2, phi) of the input angles below ``below`` degrees.

    P: exact points; segments: index pairs of the input segments (and hull edges);
    phi in degrees (float, for the floor)."""
    c2 = _cos2_threshold(below)
    around = {}
    for a, b in segments:
        if P[a] != P[b]:
            around.setdefault(a, set()).add(b)
            around.setdefault(b, set()).add(a)
    wedges = []
    for x, ends in around.items():
        if len(ends) < 2:
            continue
        dirs = sorted(((_sub(P[y], P[x]), y) for y in ends), key=functools.cmp_to_key(lambda s, t: _around(s[0], t[0])))
        for k in range(len(dirs)):
            (d1, y1), (d2, y2) = dirs[k], dirs[(k + 1) % len(dirs)]
            if _cross(d1, d2) > 0 and _angle_below(d1, d2, c2):
                phi = math.degrees(math.atan2(float(_cross(d1, d2)), float(_dot(d1, d2))))
                wedges.append((P[x], d1, d2, min(_dot(d1, d1), _dot(d2, d2)), P[y1], P[y2], phi))
    return wedges


def _in_wedge(wedge, p):
    x, d1, d2, r2, e1, e2, _ = wedge
    q = _sub(p, x)
    if not (_left_of_or_on(d1, q) and _left_of_or_on(q, d2)):
        return False
    if _dot(q, q) <= r2 + r2 / 10**9:
        return True
    return _left_of_or_on(_sub(e2, e1), _sub(p, e1))


def _has_angle_below(P, tri, c2):
    for j in range(3):
        w = P[tri[j]]
        if _angle_below(_sub(P[tri[(j + 1) % 3]], w), _sub(P[tri[(j + 2) % 3]], w), c2):
            return True
    return False


def angle_offenders(grid, bound, n_input, segments, hull=False):
    """Triangles of ``grid`` that break the minimum angle rule above.

    n_input: the input vertices are grid.points[:n_input] (delmesh numbers them first);
    segments: the input segments as index pairs; hull: add the convex hull edges of the
    input vertices as segments (-c, and point sets). Returns rows (cell, angles in degrees, vertex
    coordinates, why) for the assertion message."""
    P, _ = exact_ints(grid.points)
    segs = [tuple(s) for s in np.asarray(segments, dtype=np.int64).reshape(-1, 2).tolist()]
    if hull:
        segs += convex_hull_edges(P, range(n_input))
    wedges = input_angle_wedges(P, segs, bound)
    c2 = _cos2_threshold(bound)
    floors = [_cos2_threshold(wedge_floor(w[6])) for w in wedges]
    bad = []
    for t, tri in enumerate(grid.cells.tolist()):
        if not _has_angle_below(P, tri, c2):
            continue
        holders = [k for k, w in enumerate(wedges) if all(_in_wedge(w, P[i]) for i in tri)]
        if holders and any(not _has_angle_below(P, tri, floors[k]) for k in holders):
            continue
        why = (f"inside the wedge of a {wedges[holders[0]][6]:.4f}-degree input angle, below its floor "
               f"{wedge_floor(wedges[holders[0]][6]):.4f}" if holders else "outside every small-angle wedge")
        bad.append((t, [round(a, 6) for a in _angles_deg(P, tri)], grid.points[tri].tolist(), why))
    return bad


def assert_min_angle(grid, bound, n_input, segments, hull=False, what=""):
    bad = angle_offenders(grid, bound, n_input, segments, hull)
    assert not bad, f"{what}: {len(bad)} triangle(s) break the {bound}-degree rule, e.g. {bad[:3]}"


# ---------------------------------------------------------------------------
# areas, Delaunay, Gabriel
# ---------------------------------------------------------------------------

def area_offenders(grid, limits):
    """Cells whose exact area exceeds limits[t] (relative slack 1e-12; inf: no limit)."""
    P, den = exact_ints(grid.points)
    bad = []
    for t, (a, b, c) in enumerate(grid.cells.tolist()):
        if not np.isfinite(limits[t]):
            continue
        area = Fraction(orient(P[a], P[b], P[c]), 2 * den * den)
        if area > Fraction(float(limits[t])) * (1 + AREA_SLACK):
            bad.append((t, float(area), float(limits[t])))
    return bad


def _apex_map(P, cells):
    apex = {}
    for a, b, c in cells.tolist():
        assert orient(P[a], P[b], P[c]) > 0, f"cell {(a, b, c)} is not strictly counterclockwise"
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            assert (u, v) not in apex, "a directed edge is used twice"
            apex[(u, v)] = w
    return apex


def exact_non_delaunay(grid, constrained=True):
    """Interior edges (u, v) not locally Delaunay, exactly; bfaces exempt if ``constrained``."""
    P, _ = exact_ints(grid.points)
    apex = _apex_map(P, grid.cells)
    faces = {frozenset(f) for f in grid.bfaces.tolist()} if constrained else set()
    bad = []
    for (u, v), w in apex.items():
        x = apex.get((v, u))
        if x is None or u > v or frozenset((u, v)) in faces:
            continue
        if incircle(P[u], P[v], P[w], P[x]) > 0:
            bad.append((u, v))
    return bad


def exact_non_gabriel(grid):
    """Boundary faces, hull edges and region interfaces with an obtuse opposite angle, exactly."""
    P, _ = exact_ints(grid.points)
    apex = _apex_map(P, grid.cells)
    region = {}
    for t, (a, b, c) in enumerate(grid.cells.tolist()):
        r = None if grid.cell_regions is None else int(grid.cell_regions[t])
        for u, v in ((a, b), (b, c), (c, a)):
            region[(u, v)] = r
    faces = {frozenset(f) for f in grid.bfaces.tolist()}
    bad = []
    for (u, v), w in apex.items():
        twin = (v, u) in apex
        interface = twin and region[(u, v)] != region[(v, u)]
        if (not twin) or interface or frozenset((u, v)) in faces:
            if _dot(_sub(P[u], P[w]), _sub(P[v], P[w])) < 0:
                bad.append((u, v, w))
    return bad


def added(grid, n_input):
    return len(grid.points) - n_input


def cell_areas(grid):
    return triangle_areas(grid.points[grid.cells])


def load_sample(name):
    """Triangle's sample file read by PyPI triangle's own reader (independent of delmesh's)."""
    return triangle.load(str(DATA), name)


# ---------------------------------------------------------------------------
# oracle self-tests: the checks above must be able to fail
# ---------------------------------------------------------------------------

def test_angle_check_flags_unrefined_meshes():
    src = load_sample("A")
    grid = delmesh.triangulate(DATA / "A.poly", "p")
    bad = angle_offenders(grid, 20, len(src["vertices"]), src["segments"])
    assert len(bad) > 0  # the bare CDT of A.poly has skinny triangles and no small input angle


def test_wedge_exemption_is_narrow():
    # a 10-degree wedge: the apex triangle is excused, a skinny triangle elsewhere is not
    a = math.radians(10)
    pts = np.array([[0, 0], [1, 0], [math.cos(a), math.sin(a)], [3, 0], [3, 0.1], [1, 1]])
    cells = np.array([[0, 1, 2], [1, 3, 4]])
    grid = delmesh.Grid(points=pts, cells=cells, bfaces=np.array([[0, 1], [0, 2]]))
    bad = angle_offenders(grid, 20, 6, [(0, 1), (0, 2)])
    assert [b[0] for b in bad] == [1]
    # without the segments nothing is excused
    assert [b[0] for b in angle_offenders(grid, 20, 6, [])] == [0, 1]
    # a 25-degree input angle is a small angle at q30 (its triangle is excused) and no
    # small angle at q20 (where the triangle is fine anyway)
    a = math.radians(25)
    pts = np.array([[0, 0], [1, 0], [math.cos(a), math.sin(a)]])
    grid = delmesh.Grid(points=pts, cells=np.array([[0, 1, 2]]))
    assert angle_offenders(grid, 30, 3, [(0, 1), (0, 2)]) == []
    assert angle_offenders(grid, 20, 3, []) == []


def test_area_and_delaunay_checks_flag_offenders():
    grid = delmesh.triangulate(DATA / "A.poly", "p")
    assert area_offenders(grid, np.full(len(grid.cells), 1e-3))
    pts = np.array([[0, 0], [2, 0], [1, 0.2], [1, -0.2]], float)  # a non-Delaunay diagonal (0, 1)
    g = delmesh.Grid(points=pts, cells=np.array([[0, 1, 2], [1, 0, 3]]))
    assert exact_non_delaunay(g) == [(0, 1)]
    assert exact_non_gabriel(g) == []  # the hull edges see acute angles
    g = delmesh.Grid(points=pts, cells=g.cells, bfaces=np.array([[0, 1]]))
    assert exact_non_delaunay(g) == [] and len(exact_non_gabriel(g)) == 2  # the diagonal as a constraint


# ---------------------------------------------------------------------------
# minimum angle on Triangle's sample files
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("bound", ANGLES)
@pytest.mark.parametrize("name, base", SAMPLES)
def test_min_angle_on_sample_files(name, base, bound):
    src = load_sample(name)
    switches = f"{base}q{bound}"
    grid = delmesh.triangulate(DATA / f"{name}.poly", switches)
    assert admissibility_offenders(grid).ok
    assert_min_angle(grid, bound, len(src["vertices"]), src["segments"], hull="c" in base, what=f"{name} -{switches}")
    # -q output is constrained Delaunay (delmesh's check and the exact one here)
    assert len(constrained_delaunay_offenders(grid)) == 0
    assert exact_non_delaunay(grid) == []


# ---------------------------------------------------------------------------
# random PSLGs (hypothesis)
# ---------------------------------------------------------------------------

HYPO = settings(max_examples=100, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])


@st.composite
def star_polygons(draw):
    """A simple polygon, star-shaped about the origin: vertex k at angle 2 pi (k + j_k / 16) / n
    (|j_k| <= 7, so the angles increase and consecutive gaps stay below pi) and radius r_k / 16."""
    n = draw(st.integers(4, 20))
    jitter = draw(st.lists(st.integers(-7, 7), min_size=n, max_size=n))
    radii = draw(st.lists(st.integers(2, 16), min_size=n, max_size=n))
    theta = [2 * math.pi * (k + j / 16) / n for k, j in enumerate(jitter)]
    xy = np.array([[r / 16 * math.cos(t), r / 16 * math.sin(t)] for r, t in zip(radii, theta)])
    return {"vertices": xy, "segments": np.array([[k, (k + 1) % n] for k in range(n)])}


@st.composite
def points_in_square(draw):
    """The unit square's boundary plus up to 30 distinct points on a 1/64 grid inside it."""
    inner = draw(st.lists(st.tuples(st.integers(1, 63), st.integers(1, 63)), min_size=1, max_size=30, unique=True))
    xy = np.array([[0, 0], [1, 0], [1, 1], [0, 1]] + [[i / 64, j / 64] for i, j in inner], float)
    return {"vertices": xy, "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]])}


def _compatible(a, b, c, d):
    """Exact: segments ab and cd (integer points) meet at most in one shared endpoint."""
    shared = {a, b} & {c, d}
    if len(shared) == 2:
        return False
    if shared:
        s = shared.pop()
        x = b if a == s else a
        y = d if c == s else c
        return not (orient(s, x, y) == 0 and _dot(_sub(x, s), _sub(y, s)) > 0)  # no overlap
    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return False  # proper crossing
    for p, q, r in ((a, b, c), (a, b, d), (c, d, a), (c, d, b)):
        in_box = min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])
        if orient(p, q, r) == 0 and in_box:
            return False  # an endpoint touches the other segment
    return True


@st.composite
def non_crossing_segments(draw):
    """The unit square plus random segments between points of a 1/16 grid inside it that
    do not cross or overlap; they may share endpoints (so small input angles occur)."""
    cands = draw(st.lists(st.tuples(st.integers(1, 15), st.integers(1, 15), st.integers(1, 15), st.integers(1, 15)),
                          min_size=1, max_size=12))
    chosen = []
    for x0, y0, x1, y1 in cands:
        a, b = (x0, y0), (x1, y1)
        if a != b and all(_compatible(a, b, c, d) for c, d in chosen):
            chosen.append((a, b))
    index = {(0, 0): 0, (16, 0): 1, (16, 16): 2, (0, 16): 3}
    segs = [[0, 1], [1, 2], [2, 3], [3, 0]]
    for a, b in chosen:
        segs.append([index.setdefault(a, len(index)), index.setdefault(b, len(index))])
    xy = np.array(sorted(index, key=index.get), float) / 16
    return {"vertices": xy, "segments": np.array(segs)}


def _check_random_pslg(d, bound, area=None, conforming=False):
    switches = f"pq{bound}" + (f"a{area}" if area else "") + ("D" if conforming else "")
    grid = delmesh.triangulate(d, switches)
    n = len(d["vertices"])
    assert added(grid, n) <= 20_000
    assert admissibility_offenders(grid).ok
    assert exact_non_delaunay(grid) == []
    if area:
        assert area_offenders(grid, np.full(len(grid.cells), area)) == []
    if conforming:
        _assert_boundary_conforming(grid, switches)
    what = f"-{switches} on {d['vertices'].tolist()} / {d['segments'].tolist()}"
    assert_min_angle(grid, bound, n, d["segments"], what=what)


AREAS = st.sampled_from([None, 0.01, 0.001])


@HYPO
@given(star_polygons(), st.sampled_from(ANGLES), AREAS)
def test_min_angle_random_star_polygons(d, bound, area):
    _check_random_pslg(d, bound, area)


@HYPO
@given(points_in_square(), st.sampled_from(ANGLES), AREAS)
def test_min_angle_random_points_in_square(d, bound, area):
    _check_random_pslg(d, bound, area)


@HYPO
@given(non_crossing_segments(), st.sampled_from(ANGLES), AREAS)
def test_min_angle_random_non_crossing_segments(d, bound, area):
    _check_random_pslg(d, bound, area)


@HYPO
@given(st.one_of(star_polygons(), points_in_square(), non_crossing_segments()), st.sampled_from(ANGLES))
def test_conforming_delaunay_random_pslgs(d, bound):
    """-pqD on the random PSLGs: boundary-conforming Delaunay as well as the angle rule."""
    _check_random_pslg(d, bound, conforming=True)


@st.composite
def point_sets(draw):
    """3 to 30 distinct points of a 1/64 grid, not all collinear."""
    xy = draw(st.lists(st.tuples(st.integers(0, 64), st.integers(0, 64)), min_size=3, max_size=30, unique=True))
    P = [tuple(p) for p in xy]
    hull = convex_hull_edges(P, range(len(P)))
    assume(len(hull) >= 3)
    return np.array(xy, float) / 64


@HYPO
@given(point_sets(), st.sampled_from(ANGLES))
def test_min_angle_random_point_sets(pts, bound):
    """Point sets with -q and no segments: the convex hull's edges act as segments."""
    grid = delmesh.triangulate(pts, f"q{bound}")
    assert added(grid, len(pts)) <= 20_000
    assert admissibility_offenders(grid).ok
    assert exact_non_delaunay(grid) == []
    assert_min_angle(grid, bound, len(pts), [], hull=True, what=f"-q{bound} on {pts.tolist()}")


# Regressions found by the random tests: corners between the bound and 60 degrees, where
# the segment-cluster exemption once applied whatever the corner's angle.
CORNER_CASES = {
    # a vertical and a diagonal segment meeting at 45 degrees at (1/16, 1/16); Triangle
    # 20250106 leaves a (38.8, 28.7, 112.5)-degree triangle there, delmesh did too.
    "45deg_segments": {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1],
                                    [0.0625, 0.0625], [0.0625, 0.1875], [0.1875, 0.1875]],
                       "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [4, 6]]},
    # a 49.94-degree corner at vertex 10 of a star polygon; delmesh left a (74.1, 24.0,
    # 81.9)-degree triangle whose short edge joined the two segments 1/16 from the corner
    # (its third vertex beyond the corner's segments); Triangle meets the bound here.
    "50deg_star": {"vertices": [[0.125, 0.0], [0.10515669160389765, 0.0675801021819497],
                                [0.051926876625235804, 0.11370399941931479], [-0.017789354784160626, 0.1237276802351166],
                                [-0.08185759174316062, 0.09446869679428228], [-0.11993662170181217, 0.03521656960517871],
                                [-0.11993662170181218, -0.035216569605178674], [-0.08185759174316065, -0.09446869679428227],
                                [-0.017789354784160653, -0.12372768023511659], [0.051926876625235756, -0.11370399941931482],
                                [0.21500356005192506, -0.12756750826522503]],
                   "segments": [[k, (k + 1) % 11] for k in range(11)]},
}


@pytest.mark.parametrize("name, bound", [("45deg_segments", 30), ("45deg_segments", 33), ("50deg_star", 33)])
def test_corner_between_bound_and_60_degrees(name, bound):
    d = {k: np.asarray(v) for k, v in CORNER_CASES[name].items()}
    grid = delmesh.triangulate(d, f"pq{bound}")
    assert_min_angle(grid, bound, len(d["vertices"]), d["segments"], what=f"{name} -pq{bound}")


# ---------------------------------------------------------------------------
# maximum area
# ---------------------------------------------------------------------------

# (file, switches, area limit, angle bound or None)
GLOBAL_AREA = [("A", "pa0.001", 0.001, None), ("A", "pq30a0.002", 0.002, 30), ("face", "pq25a20", 20, 25),
               ("box", "pcqa0.01", 0.01, 20), ("double_hex", "pq30a0.001", 0.001, 30),
               ("square_circle_hole", "pqa0.05", 0.05, 20)]


@pytest.mark.parametrize("name, switches, limit, bound", GLOBAL_AREA)
def test_global_max_area_on_sample_files(name, switches, limit, bound):
    src = load_sample(name)
    grid = delmesh.triangulate(DATA / f"{name}.poly", switches)
    assert area_offenders(grid, np.full(len(grid.cells), limit)) == []
    if bound is not None:
        assert_min_angle(grid, bound, len(src["vertices"]), src["segments"], hull="c" in switches,
                         what=f"{name} -{switches}")
    assert exact_non_delaunay(grid) == []


# Two unit squares side by side (interface x = 1), a square hole in the right one, and
# two regions: left attribute 7 (max area 0.01), right attribute 9 (max area 0.05).
TWO_REGIONS = {
    "vertices": np.array([[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1],
                          [1.25, 0.25], [1.5, 0.25], [1.5, 0.5], [1.25, 0.5]], float),
    "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [1, 4],
                          [6, 7], [7, 8], [8, 9], [9, 6]]),
    "segment_markers": np.array([1, 2, 3, 4, 5, 6, 7, 8, 8, 8, 8]),
    "holes": np.array([[1.375, 0.375]]),
    "regions": np.array([[0.5, 0.5, 7, 0.01], [1.75, 0.75, 9, 0.05]]),
}


def _side_of_interface(grid):
    """Per cell: 7 if it lies left of x = 1, 9 if right (exactly: all vertices' x on one side)."""
    x = grid.points[grid.cells][:, :, 0]
    left = (x <= 1).all(axis=1)
    right = (x >= 1).all(axis=1)
    assert (left ^ right).all(), "a cell straddles the interface x = 1"
    return np.where(left, 7, 9)


def write_poly(path, d):
    v, s = d["vertices"], d["segments"]
    m = d.get("segment_markers", np.zeros(len(s), int))
    lines = [f"{len(v)} 2 0 0"] + [f"{i + 1} {x!r} {y!r}" for i, (x, y) in enumerate(v.tolist())]
    lines += [f"{len(s)} 1"]
    lines += [f"{i + 1} {a + 1} {b + 1} {k}" for i, ((a, b), k) in enumerate(zip(s.tolist(), m.tolist()))]
    h = d.get("holes", np.zeros((0, 2)))
    lines += [f"{len(h)}"] + [f"{i + 1} {x!r} {y!r}" for i, (x, y) in enumerate(h.tolist())]
    r = d.get("regions", np.zeros((0, 4)))
    lines += [f"{len(r)}"] + [f"{i + 1} {x!r} {y!r} {a!r} {m!r}" for i, (x, y, a, m) in enumerate(r.tolist())]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("switches, global_limit, bound", [("pa", None, None), ("pqa", None, 20), ("pq30aA", None, 30),
                                                           ("pqa0.004a", 0.004, 20), ("pqDa", None, 20)])
@pytest.mark.parametrize("via", ["poly", "dict"])
def test_region_max_areas(tmp_path, via, switches, global_limit, bound):
    d = TWO_REGIONS
    source = write_poly(tmp_path / "two.poly", d) if via == "poly" else d
    grid = delmesh.triangulate(source, switches)
    side = _side_of_interface(grid)
    limits = np.where(side == 7, 0.01, 0.05)
    if global_limit is not None:
        limits = np.minimum(limits, global_limit)
    assert area_offenders(grid, limits) == []
    assert np.array_equal(grid.cell_regions, side)
    if global_limit is None:  # the regional limits differ: the right region keeps larger triangles
        assert cell_areas(grid)[side == 9].max() > 0.01
    if bound is not None:
        assert_min_angle(grid, bound, len(d["vertices"]), d["segments"], what=f"-{switches}")


def test_global_and_region_areas_combine_with_unlimited_region():
    d = dict(TWO_REGIONS, regions=np.array([[0.5, 0.5, 7, 0.01], [1.75, 0.75, 9, -1]]))
    grid = delmesh.triangulate(d, "pq30a0.03a")
    side = _side_of_interface(grid)
    assert area_offenders(grid, np.where(side == 7, 0.01, 0.03)) == []
    grid = delmesh.triangulate(d, "pq30a")  # no global limit: the right region is free
    side = _side_of_interface(grid)
    assert area_offenders(grid, np.where(side == 7, 0.01, np.inf)) == []
    assert cell_areas(grid)[side == 9].max() > 0.03




@pytest.mark.parametrize("area", ["1e-12", "1e-9"])
def test_area_bound_beyond_the_index_range_is_refused(area):
    """The unit square at area 1e-12 needs ~1.5e12 triangles; the int32 mesh arrays hold
    7e8: a clear error before any work, not an overflow or hours of refinement."""
    square = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
              "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]])}
    with pytest.raises(DelmeshError, match=r"the mesh would need about 1\.5e\+(12|09) triangles or more"):
        delmesh.triangulate(square, "pqa" + area)

# ---------------------------------------------------------------------------
# -D: conforming (boundary-conforming) Delaunay; -q: constrained Delaunay
# ---------------------------------------------------------------------------

def _assert_boundary_conforming(grid, what):
    rep = boundary_conforming_offenders(grid)
    assert rep.ok, f"{what}: {rep.counts()}"
    assert exact_non_delaunay(grid, constrained=False) == [], what
    assert exact_non_gabriel(grid) == [], what


@pytest.mark.parametrize("extra", ["qD", "q30D", "q33D", "D"])
@pytest.mark.parametrize("name, base", SAMPLES)
def test_conforming_delaunay_on_sample_files(name, base, extra):
    grid = delmesh.triangulate(DATA / f"{name}.poly", base + extra)
    _assert_boundary_conforming(grid, f"{name} -{base + extra}")


def _star(n, seed):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.random(n)) * 2 * np.pi
    r = 0.4 + rng.random(n)
    xy = np.column_stack([r * np.cos(t), r * np.sin(t)])
    return {"vertices": xy, "segments": np.column_stack([np.arange(n), np.roll(np.arange(n), -1)])}


def _segments_covered(grid, src):
    """Every input segment is covered by boundary faces lying on it (lengths add up)."""
    pts, faces = grid.points, grid.bfaces
    for a, b in np.asarray(src["segments"]):
        A, B = np.asarray(src["vertices"][a], float), np.asarray(src["vertices"][b], float)
        d = B - A
        L2 = d @ d
        pu, pv = pts[faces[:, 0]] - A, pts[faces[:, 1]] - A
        off = np.abs(pu[:, 0] * d[1] - pu[:, 1] * d[0]) + np.abs(pv[:, 0] * d[1] - pv[:, 1] * d[0])
        on = off <= 1e-9 * L2
        tu, tv = pu[on] @ d / L2, pv[on] @ d / L2
        lo, hi = np.clip(np.minimum(tu, tv), 0, 1), np.clip(np.maximum(tu, tv), 0, 1)
        assert abs(np.sum(np.maximum(hi - lo, 0)) - 1) <= 1e-9, f"segment {(a, b)} not covered"


@pytest.mark.parametrize("src", [pytest.param(_star(n, seed), id=f"star{n}-{seed}")
                                 for n, seed in ((12, 0), (60, 1), (300, 2))]
                         + [pytest.param(name, id=name) for name, _ in SAMPLES])
def test_segment_splitting_gives_a_delaunay_mesh(src):
    """-s: segments forced in by splitting, so that the mesh of the domain is Delaunay (all
    its interior edges, segments included, locally Delaunay, exactly), every input segment
    is covered by mesh edges, and the area is the domain's. Steiner points: as Triangle's
    -s on the sample files; on the star polygons at most Triangle's (Triangle makes the
    segments edges of the Delaunay triangulation of all vertices, outside included, before
    carving; delmesh asks it of the domain, as its -D does)."""
    if isinstance(src, str):
        base = dict(SAMPLES)[src]
        switches = base.replace("p", "ps")
        grid = delmesh.triangulate(DATA / f"{src}.poly", switches)
        ref = triangle.triangulate(load_sample(src), switches)
        n = len(load_sample(src)["vertices"])
        cdt = delmesh.triangulate(DATA / f"{src}.poly", base)
    else:
        grid = delmesh.triangulate(src, "ps")
        ref = triangle.triangulate(src, "ps")
        n = len(src["vertices"])
        _segments_covered(grid, src)
        cdt = delmesh.triangulate(src, "p")
    assert exact_non_delaunay(grid, constrained=False) == []
    assert admissibility_offenders(grid).ok
    assert np.isclose(np.abs(grid.cell_areas).sum(), np.abs(cdt.cell_areas).sum(), rtol=1e-12)
    ours, theirs = len(grid.points) - n, len(ref["vertices"]) - n
    if isinstance(src, str):
        assert abs(ours - theirs) <= max(2, 0.15 * theirs), (ours, theirs)
    else:
        assert ours <= 1.15 * theirs + 2, (ours, theirs)


def test_segment_splitting_star_polygon_needs_splits():
    """The star polygons' CDTs are not Delaunay (a boundary segment is no Delaunay edge
    of the vertices), so -s has to split."""
    for n, seed in ((60, 1), (300, 2)):
        src = _star(n, seed)
        assert len(delmesh.triangulate(src, "ps").points) > n
        assert len(delmesh.triangulate(src, "p").points) == n


@pytest.mark.parametrize("switches", ["pqD", "pq30DA", "pDa0.01", "pq33Da"])
def test_conforming_delaunay_with_interfaces_and_holes(switches):
    grid = delmesh.triangulate(TWO_REGIONS, switches)
    assert np.array_equal(grid.cell_regions, _side_of_interface(grid))
    _assert_boundary_conforming(grid, f"-{switches}")


def test_conforming_delaunay_with_dangling_interior_segments():
    d = {"vertices": np.array([[0, 0], [4, 0], [4, 3], [0, 3], [1, 1], [3, 1.2], [2, 2], [2.1, 2.9]]),
         "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [6, 7]])}
    for switches in ("pD", "pqD", "pq30D"):
        _assert_boundary_conforming(delmesh.triangulate(d, switches), switches)


@pytest.mark.parametrize("switches", ["pq", "pq30a0.01", "pq33"])
def test_quality_output_is_constrained_delaunay(switches):
    grid = delmesh.triangulate(TWO_REGIONS, switches)
    assert len(constrained_delaunay_offenders(grid)) == 0
    assert exact_non_delaunay(grid) == []


# ---------------------------------------------------------------------------
# Steiner point and triangle counts against Triangle
# ---------------------------------------------------------------------------

# No known misses of the 15% bar since the queue orders bad triangles by shortest edge.
COUNT_MISSES: dict = {}
COUNT_CASES = [(name, base + f"q{q}") for name, base in SAMPLES for q in ANGLES] + [
    ("A", "pa0.01"), ("A", "pq20a0.001"), ("face", "pq30a10"), ("box", "pca0.01"), ("box", "pcq30a0.01"),
    ("double_hex", "pa0.001"), ("double_hex", "pq30a0.01"), ("square_circle_hole", "pq30a0.01"),
    ("A", "pq30D"), ("face", "pqD"), ("double_hex", "pq33D"),
]
COUNT_CASES = [pytest.param(*case, marks=pytest.mark.xfail(strict=True, reason=COUNT_MISSES[case]))
               if case in COUNT_MISSES else case for case in COUNT_CASES]


def _ratio(ours, theirs):
    if theirs == 0:
        return 1.0 if ours == 0 else math.inf
    return ours / theirs


@pytest.mark.parametrize("name, switches", COUNT_CASES)
def test_counts_match_triangle(name, switches):
    src = load_sample(name)
    n = len(src["vertices"])
    ours = delmesh.triangulate(DATA / f"{name}.poly", switches)
    ref = triangle.triangulate(src, switches)
    steiner = _ratio(added(ours, n), len(ref["vertices"]) - n)
    cells = _ratio(len(ours.cells), len(ref["triangles"]))
    msg = (f"{name} -{switches}: Steiner points {added(ours, n)} vs Triangle {len(ref['vertices']) - n} "
           f"(ratio {steiner:.3f}); triangles {len(ours.cells)} vs {len(ref['triangles'])} (ratio {cells:.3f})")
    assert abs(steiner - 1) <= 0.15 and abs(cells - 1) <= 0.15, msg


# Twenty random points and eighteen random segments among them (one of zero length): 42
# crossings, several at small angles. The angles at crossings were unknown to
# refinement (it knew only the input segments' ends as corners), so splits cascaded
# into them: 59939 triangles at -pcq against Triangle's 3715.
CROSSING_POINTS = [
    [0.18486291447293113, 0.1860984780009467], [0.5520937283529084, 0.01397785459812206],
    [0.25166888676778865, 0.9599205539208453], [0.9609004188056243, 0.3797592669657648],
    [0.7986256577446876, 0.4389091858929971], [0.196073294706392, 0.3231549239026662],
    [0.49519647007200895, 0.38464423623101673], [0.41010328589664, 0.12227351655500951],
    [0.7167070161059461, 0.1954691380720831], [0.7856545256169392, 0.8615567854894625],
    [0.8783297957648172, 0.775252120384807], [0.9321501692556534, 0.7086059761158781],
    [0.12800835644843245, 0.25460545252503664], [0.11222611111015313, 0.9853127324252564],
    [0.17169081526169183, 0.2764528600215981], [0.4189401315747491, 0.12197235423581221],
    [0.3819238970947868, 0.9173747317427697], [0.8607541248056777, 0.3742157421144442],
    [0.10745135301136732, 0.9878141608077401], [0.35161812161938255, 0.9058172073485796]]
CROSSING_SEGMENTS = [[10, 15], [15, 16], [9, 0], [9, 12], [8, 13], [15, 9], [0, 0], [11, 18], [12, 11],
                     [18, 9], [2, 9], [6, 4], [11, 0], [5, 18], [15, 11], [13, 19], [3, 6], [2, 1]]


@pytest.mark.parametrize("switches", ["pcq", "pcq25a0.05"])
def test_crossing_segments_refine_like_triangle(switches):
    """Small angles where segments cross are protected like those at segment ends: the
    mesh stays within 1.5x of Triangle's size (on the same input without its zero-length
    segment, which crashes Triangle), and the quality bound holds outside small angles."""
    src = {"vertices": np.array(CROSSING_POINTS), "segments": np.array(CROSSING_SEGMENTS)}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the zero-length segment
        grid = delmesh.triangulate(src, switches)
    kept = np.array([s for s in CROSSING_SEGMENTS if s[0] != s[1]], dtype=np.int32)
    ref = triangle.triangulate({"vertices": src["vertices"], "segments": kept}, switches + "Q")
    assert len(grid.cells) <= 1.5 * len(ref["triangles"]), (len(grid.cells), len(ref["triangles"]))
    assert len(constrained_delaunay_offenders(grid)) == 0


# 29 points on the 1/16 grid and 48 segments among them: several segments pass through
# one point, where a crossing computed in floating point landed 1e-16 from a vertex (a
# feature no refinement resolves: the Steiner budget ran out).
GRID_POINTS = [[14, 11], [7, 11], [12, 8], [1, 0], [3, 4], [15, 11], [10, 9], [13, 9], [16, 15], [4, 10],
               [10, 16], [11, 15], [7, 11], [1, 6], [6, 15], [6, 12], [2, 7], [7, 4], [5, 0], [10, 16],
               [5, 5], [3, 15], [15, 3], [14, 10], [7, 13], [11, 12], [4, 3], [14, 2], [12, 7]]
GRID_SEGMENTS = [[3, 19], [15, 14], [5, 27], [12, 22], [26, 25], [25, 0], [5, 18], [11, 2], [24, 8], [28, 27],
                 [5, 21], [3, 21], [17, 12], [23, 25], [19, 18], [0, 21], [26, 3], [21, 0], [1, 24], [2, 13],
                 [27, 21], [0, 15], [16, 9], [27, 4], [27, 25], [26, 6], [14, 0], [8, 11], [22, 15], [0, 22],
                 [26, 4], [18, 15], [24, 8], [2, 2], [20, 22], [4, 12], [8, 21], [0, 10], [23, 28], [8, 7],
                 [0, 6], [21, 22], [9, 16], [3, 5], [10, 13], [19, 17], [4, 16], [11, 0]]


# Another such input: here a piece from a rounded crossing passed a vertex that lies on
# its segment 1e-16 off (the piece's end is rounded), so it counts as on the piece.
GRID_POINTS_2 = [[4, 9], [2, 6], [6, 13], [3, 9], [14, 5], [6, 16], [1, 5], [10, 1], [12, 3], [14, 16], [2, 1],
                 [10, 1], [3, 1], [4, 13], [11, 1], [3, 13], [10, 9], [12, 12], [1, 7], [2, 14], [11, 10],
                 [13, 11], [6, 1], [8, 14], [0, 15], [8, 7], [9, 16], [13, 15], [12, 0], [16, 11], [4, 2],
                 [10, 5], [13, 15], [10, 15]]
GRID_SEGMENTS_2 = [[29, 1], [13, 15], [22, 7], [24, 5], [26, 33], [17, 2], [20, 20], [21, 29], [4, 16], [27, 7],
                   [0, 26], [2, 22], [18, 19], [14, 9], [1, 31], [18, 16], [2, 17], [4, 31], [25, 16], [3, 9],
                   [20, 30], [4, 19], [6, 28], [27, 18], [33, 26], [29, 21], [20, 8], [16, 1], [16, 7], [7, 21],
                   [28, 13], [29, 20], [8, 21], [21, 33], [10, 15], [22, 21], [8, 9], [16, 22], [19, 2],
                   [26, 11], [8, 12]]


# A third: two segments pass through the vertex [8, 6]; the first one's piece from a
# rounded crossing passed it 1e-16 off, and the walk along it crossed the edge that ends
# at the vertex, so the second segment then crossed the first 1e-16 from the vertex
# (at -pcq30 that ran out of the Steiner budget; PyPI triangle crashes on it at -pcq).
GRID_POINTS_3 = [[8, 3], [5, 14], [7, 2], [11, 6], [8, 6], [2, 12], [9, 16], [0, 9], [7, 7], [12, 4], [6, 2],
                 [9, 7], [1, 4], [6, 9], [1, 10], [13, 5], [1, 2], [12, 9], [2, 3], [13, 11], [11, 2], [16, 4],
                 [6, 4], [15, 10], [9, 7], [11, 7], [7, 2], [13, 1], [15, 15], [8, 3], [3, 2]]
GRID_SEGMENTS_3 = [[16, 21], [10, 11], [0, 30], [1, 10], [21, 10], [25, 20], [28, 27], [23, 16], [19, 3],
                   [11, 5], [19, 22], [20, 23], [8, 30], [1, 17], [21, 24], [4, 20], [25, 17], [4, 25], [15, 6],
                   [15, 4], [13, 9]]


@pytest.mark.parametrize("switches", ["pcq", "pcq30"])
@pytest.mark.parametrize("points, segments", [(GRID_POINTS, GRID_SEGMENTS), (GRID_POINTS_2, GRID_SEGMENTS_2),
                                              (GRID_POINTS_3, GRID_SEGMENTS_3)])
def test_concurrent_segments_on_a_grid_refine(points, segments, switches):
    """A crossing that lands (in exact arithmetic) on a vertex is that vertex, and a
    vertex within rounding of a piece is on it: refinement then finishes, with no vertex
    within rounding of another."""
    src = {"vertices": np.array(points) / 16.0, "segments": np.array(segments)}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # duplicate points, repeated and zero-length segments
        plain = delmesh.triangulate(src, "pc")
        grid = delmesh.triangulate(src, switches)
    p = np.unique(plain.points, axis=0)  # (the input repeats some points)
    gaps = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() > 1e-6  # input vertices and crossings lie on the 1/16 grid's rationals
    assert len(constrained_delaunay_offenders(grid)) == 0
    assert grid.n_points < 50 * plain.n_points


# ---------------------------------------------------------------------------
# termination on pathological inputs
# ---------------------------------------------------------------------------

def _ring(n, start=0):
    return [[start + i, start + (i + 1) % n] for i in range(n)]


def _wedge():  # a lone 1-degree wedge (a triangle)
    a = math.radians(1)
    return {"vertices": [[0, 0], [1, 0], [math.cos(a), math.sin(a)]], "segments": _ring(3)}


def _wedge_room():  # a 1-degree corner opening into a room
    a = math.radians(1)
    return {"vertices": [[0, 0], [2, 0], [2, 1], [math.cos(a), math.sin(a)]], "segments": _ring(4)}


def _wedge_inside():  # two interior segments at 1 degree in a square, open end
    a = math.radians(1)
    v = [[-1, -1], [1, -1], [1, 1], [-1, 1], [0, 0], [0.9, 0], [0.9 * math.cos(a), 0.9 * math.sin(a)]]
    return {"vertices": v, "segments": _ring(4) + [[4, 5], [4, 6]]}


def _spike():  # a unit square with a spike of 0.1 degree at its tip on the top edge
    half = math.tan(math.radians(0.05))
    v = [[0, 0], [1, 0], [1, 1], [0.5 + half, 1], [0.5, 2], [0.5 - half, 1], [0, 1]]
    return {"vertices": v, "segments": _ring(7)}


def _fan():  # 50 segments meeting at the centre of a square
    v = [[-1, -1], [1, -1], [1, 1], [-1, 1], [0, 0]]
    s = _ring(4)
    for k in range(50):
        t = 2 * math.pi * k / 50
        v.append([0.5 * math.cos(t), 0.5 * math.sin(t)])
        s.append([4, len(v) - 1])
    return {"vertices": v, "segments": s}


def _nearly_collinear_out():  # a vertex 1e-9 below the bottom edge's line
    return {"vertices": [[0, 0], [0.5, -1e-9], [1, 0], [1, 1], [0, 1]], "segments": _ring(5)}


def _nearly_collinear_in():  # a reflex vertex 1e-9 above it
    return {"vertices": [[0, 0], [0.5, 1e-9], [1, 0], [1, 1], [0, 1]], "segments": _ring(5)}


def _vertex_near_segment():  # an isolated vertex 1e-9 off the middle of an interior segment
    return {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1], [0.25, 0.5], [0.75, 0.5], [0.5, 0.5 + 1e-9]],
            "segments": _ring(4) + [[4, 5]]}


def _nearly_straight_polyline():  # two interior segments at 180 - 4e-7 degrees
    return {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1], [0.25, 0.5], [0.5, 0.5 + 1e-9], [0.75, 0.5]],
            "segments": _ring(4) + [[4, 5], [5, 6]]}


def _tiny_hole():  # a 1e-6 square hole in the unit square
    e = 0.5e-6
    v = [[0, 0], [1, 0], [1, 1], [0, 1], [0.5 - e, 0.5 - e], [0.5 + e, 0.5 - e], [0.5 + e, 0.5 + e], [0.5 - e, 0.5 + e]]
    return {"vertices": v, "segments": _ring(4) + _ring(4, 4), "holes": [[0.5, 0.5]]}


def _random_points():
    return {"vertices": np.random.default_rng(0).random((60, 2))}


def _grid_points():
    x, y = np.meshgrid(np.arange(10.0), np.arange(10.0))
    return {"vertices": np.column_stack([x.ravel(), y.ravel()])}


# name -> (builder, bound on Steiner points). Bounds: 10 x PyPI triangle's count for the
# same input (the worst of q20 / q30 over the four transforms below, measured once) + 200.
PATHOLOGICAL = {
    "wedge_1deg": (_wedge, 1220),
    "wedge_1deg_room": (_wedge_room, 1040),
    "wedge_1deg_inside": (_wedge_inside, 1030),
    "spike_0.1deg": (_spike, 970),
    "fan_50": (_fan, 3260),
    "nearly_collinear_out": (_nearly_collinear_out, 230),
    "nearly_collinear_in": (_nearly_collinear_in, 230),
    "vertex_near_segment": (_vertex_near_segment, 6170),
    "nearly_straight_polyline": (_nearly_straight_polyline, 340),
    "tiny_hole_1e-6": (_tiny_hole, 4270),
    "random_points": (_random_points, 2270),
    "grid_points": (_grid_points, 200),
}
TRANSFORMS = {"identity": lambda p: p, "scaled_1e-9": lambda p: p * 1e-9, "scaled_1e9": lambda p: p * 1e9,
              "shifted_1e6": lambda p: p + 1e6}


def pathological(name, transform):
    d = {k: np.asarray(v) for k, v in PATHOLOGICAL[name][0]().items()}
    f = TRANSFORMS[transform]
    d["vertices"] = f(d["vertices"].astype(float))
    if "holes" in d:
        d["holes"] = f(d["holes"].astype(float))
    return d


def _mesh_pathological(name, transform, bound):
    """Mesh a pathological input. A DelmeshError with a message is tolerated on the
    rescaled and shifted variants (where floating point may run out) and returns None;
    any other exception, and any error at the original scale, fails."""
    d = pathological(name, transform)
    switches = ("p" if "segments" in d else "") + f"q{bound}"
    try:
        grid = delmesh.triangulate(d, switches)
    except DelmeshError as e:
        if transform == "identity" or not str(e):
            raise
        return d, switches, None
    return d, switches, grid


@pytest.mark.parametrize("bound", [20, 30])
@pytest.mark.parametrize("transform", TRANSFORMS)
@pytest.mark.parametrize("name", PATHOLOGICAL)
def test_termination_on_pathological_inputs(name, transform, bound):
    d, switches, grid = _mesh_pathological(name, transform, bound)
    if grid is None:
        return
    limit = PATHOLOGICAL[name][1]
    steiner = added(grid, len(d["vertices"]))
    assert steiner <= limit, f"{name} ({transform}) -{switches}: {steiner} Steiner points (bound {limit})"
    assert admissibility_offenders(grid).ok
    assert len(constrained_delaunay_offenders(grid)) == 0


@pytest.mark.parametrize("bound", [20, 30])
@pytest.mark.parametrize("transform", TRANSFORMS)
@pytest.mark.parametrize("name", PATHOLOGICAL)
def test_min_angle_on_pathological_inputs(name, transform, bound):
    d, switches, grid = _mesh_pathological(name, transform, bound)
    if grid is None:
        return
    segs = d.get("segments", np.zeros((0, 2), np.int64))
    assert_min_angle(grid, bound, len(d["vertices"]), segs, hull="segments" not in d, what=f"{name} ({transform}) -{switches}")


@pytest.mark.parametrize("bound", [20, 30])
@pytest.mark.parametrize("name", ["wedge_1deg", "wedge_1deg_inside", "spike_0.1deg", "fan_50"])
def test_exemption_rule_is_met_by_triangle(name, bound):
    """The exemption rule is not stricter than the reference: Triangle's own output meets it
    (and needs it: Triangle leaves skinny triangles inside these wedges)."""
    d = pathological(name, "identity")
    ref = triangle.triangulate({k: v for k, v in d.items()}, f"pq{bound}")
    grid = delmesh.Grid(points=ref["vertices"], cells=ref["triangles"], bfaces=ref["segments"])
    assert angle_offenders(grid, bound, len(d["vertices"]), d["segments"]) == []
    assert angle_offenders(grid, bound, len(d["vertices"]), []) != []


# ---------------------------------------------------------------------------
# -S, -Y, -YY
# ---------------------------------------------------------------------------

def test_steiner_limit():
    n = len(load_sample("A")["vertices"])
    with pytest.warns(RefinementWarning, match="S10"):
        grid = delmesh.triangulate(DATA / "A.poly", "pq30S10")
    assert added(grid, n) <= 10
    assert admissibility_offenders(grid).ok
    with pytest.warns(RefinementWarning):
        grid = delmesh.triangulate(DATA / "A.poly", "pq30S0")
    assert added(grid, n) == 0
    # a limit that is not reached changes nothing and does not warn
    with warnings.catch_warnings():
        warnings.simplefilter("error", RefinementWarning)
        limited = delmesh.triangulate(DATA / "A.poly", "pq30S100000")
    assert added(limited, n) == added(delmesh.triangulate(DATA / "A.poly", "pq30"), n)


# outer square [0, 4]^2 (markers 11-14), interior horizontal segment (21), interior
# 45-degree segment (22), square hole (31-34); input vertex markers 100 + i
MARKED = {
    "vertices": np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 2], [3, 2], [0.5, 2.5], [1.5, 3.5],
                          [2.5, 0.5], [3.5, 0.5], [3.5, 1.5], [2.5, 1.5]], float),
    "vertex_markers": np.arange(100, 112),
    "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [6, 7], [8, 9], [9, 10], [10, 11], [11, 8]]),
    "segment_markers": np.array([11, 12, 13, 14, 21, 22, 31, 32, 33, 34]),
    "holes": np.array([[3.0, 1.0]]),
}
BOUNDARY_SEGMENTS = [0, 1, 2, 3, 6, 7, 8, 9]  # rows of MARKED["segments"] on the domain's boundary
INTERIOR_SEGMENTS = [4, 5]


def _segments_through(P, d, p):
    """Rows of d['segments'] whose open segment contains the exact point p."""
    return [k for k, (a, b) in enumerate(d["segments"].tolist()) if _on_open_segment(P[a], P[b], p)]


def _new_vertices_on_segments(grid, d):
    n = len(d["vertices"])
    P, _ = exact_ints(grid.points)
    return {v: _segments_through(P, d, P[v]) for v in range(n, len(grid.points))}


@pytest.mark.parametrize("switches", ["pq30a0.05Y", "pqY", "pq33Y"])
def test_no_steiner_points_on_the_boundary(switches):
    d = MARKED
    grid = delmesh.triangulate(d, switches)
    on = _new_vertices_on_segments(grid, d)
    assert all(set(k) <= set(INTERIOR_SEGMENTS) for k in on.values()), {v: k for v, k in on.items() if k}
    faces = {frozenset(f) for f in grid.bfaces.tolist()}
    for k in BOUNDARY_SEGMENTS:
        assert frozenset(d["segments"][k].tolist()) in faces, f"boundary segment {k} was split"
    assert added(grid, len(d["vertices"])) > 0
    assert admissibility_offenders(grid).ok and exact_non_delaunay(grid) == []


@pytest.mark.parametrize("switches", ["pq30a0.05YY", "pqYY"])
def test_no_steiner_points_on_any_segment(switches):
    d = MARKED
    grid = delmesh.triangulate(d, switches)
    on = _new_vertices_on_segments(grid, d)
    assert not any(on.values()), {v: k for v, k in on.items() if k}
    faces = {frozenset(f) for f in grid.bfaces.tolist()}
    for k, seg in enumerate(d["segments"].tolist()):
        assert frozenset(seg) in faces, f"segment {k} was split"
    if "a" in switches:
        assert added(grid, len(d["vertices"])) > 0
    assert admissibility_offenders(grid).ok and exact_non_delaunay(grid) == []


# ---------------------------------------------------------------------------
# markers, attributes, regional attributes
# ---------------------------------------------------------------------------

def _segment_of(grid, d, P, v):
    """Rows of d['segments'] holding vertex v: decided exactly; for a vertex on a boundary
    face but exactly on no segment (a split point rounded off a slanted segment's line),
    the segments within 1e-12 of the domain's size, with a note that rounding decided."""
    rows = _segments_through(P, d, P[v])
    if rows:
        return rows, True
    p = grid.points[v]
    size = np.ptp(d["vertices"], axis=0).max()
    near = []
    for k, (a, b) in enumerate(d["segments"].tolist()):
        A, B = d["vertices"][a], d["vertices"][b]
        t = np.clip(np.dot(p - A, B - A) / np.dot(B - A, B - A), 0, 1)
        if np.linalg.norm(A + t * (B - A) - p) <= 1e-12 * size and 0 < t < 1:
            near.append(k)
    return near, False


@pytest.mark.parametrize("switches", ["pq30a0.05", "pqD", "pq33"])
def test_new_vertices_inherit_segment_markers(switches):
    d = MARKED
    grid = delmesh.triangulate(d, switches)
    n = len(d["vertices"])
    assert np.array_equal(grid.point_markers[:n], d["vertex_markers"])  # input vertices keep theirs
    P, _ = exact_ints(grid.points)
    on_some_bface = set(np.unique(grid.bfaces).tolist())
    n_on = n_exact = 0
    for v in range(n, len(grid.points)):
        rows, exact = _segment_of(grid, d, P, v)
        if v in on_some_bface or exact:
            assert len(rows) == 1, f"vertex {v} at {grid.points[v]} is on a boundary face but on segments {rows}"
            assert grid.point_markers[v] == d["segment_markers"][rows[0]], (v, grid.points[v], rows)
            n_on += 1
            n_exact += exact
        else:
            assert grid.point_markers[v] == 0, (v, grid.points[v])
    assert 0 < n_exact <= n_on < len(grid.points) - n  # some on segments, some inside
    # every boundary face lies on one segment and carries its marker
    for (a, b), m in zip(grid.bfaces.tolist(), grid.bface_regions.tolist()):
        ends = [set(_segment_of(grid, d, P, v)[0]) if v >= n else
                {k for k, s in enumerate(d["segments"].tolist()) if v in s} for v in (a, b)]
        rows = ends[0] & ends[1]
        assert len(rows) == 1 and m == d["segment_markers"][rows.pop()], ((a, b), m)


def _linear_attributes(xy):
    return np.column_stack([2 * xy[:, 0] + 3 * xy[:, 1], 1 - xy[:, 0] + 0.5 * xy[:, 1]])


@pytest.mark.parametrize("switches", ["pq30a0.05", "pqD", "pq33"])
def test_vertex_attributes_are_interpolated_linearly(switches):
    d = dict(MARKED)
    # shift away from the origin and add two crossing segments (their crossing is a new vertex)
    v = np.vstack([d["vertices"] + 1, [[2.25, 1.25], [3.25, 2.75], [2.25, 2.75], [3.25, 1.25]]])
    d["vertices"] = v
    d["vertex_markers"] = np.arange(len(v))
    d["holes"] = d["holes"] + 1
    d["segments"] = np.vstack([d["segments"], [[12, 13], [14, 15]]])
    d["segment_markers"] = np.arange(len(d["segments"]))
    d["vertex_attributes"] = _linear_attributes(v)
    grid = delmesh.triangulate(d, switches)
    assert added(grid, len(v)) > 1
    xy = grid.points
    expected = _linear_attributes(xy)
    scale = np.column_stack([2 * np.abs(xy[:, 0]) + 3 * np.abs(xy[:, 1]), 1 + np.abs(xy[:, 0]) + 0.5 * np.abs(xy[:, 1])])
    err = np.abs(grid.point_attributes - expected)
    assert (err <= 1e-9 * scale).all(), f"worst relative error {np.max(err / scale):.3g}"


@pytest.mark.parametrize("switches", ["pq30a0.01A", "pqDA", "pq33aA", "paA"])
def test_regional_attributes_survive_refinement(switches):
    grid = delmesh.triangulate(TWO_REGIONS, switches)
    side = _side_of_interface(grid)
    assert grid.cell_attributes is not None and grid.cell_attributes.shape == (len(grid.cells), 1)
    assert np.array_equal(grid.cell_attributes[:, 0], side.astype(float))
    assert np.array_equal(grid.cell_regions, side)
    ref = triangle.triangulate({k: v for k, v in TWO_REGIONS.items() if k != "segment_markers"}, switches)
    assert set(np.unique(ref["triangle_attributes"]).tolist()) == set(np.unique(grid.cell_attributes).tolist())


# ---------------------------------------------------------------------------
# -r (refine an existing mesh), per-triangle areas, -u, size functions
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("switches", ["ra", "rqa", "rq30a", "rpqa"])
def test_refine_existing_mesh_bbox_sample(switches):
    """-r on Triangle's bbox.1 (.node/.ele/.area): the input vertices keep their numbers,
    the refined mesh covers the input mesh exactly, and every new triangle respects the
    area bound of the input triangle it lies in (read from the .area file, -1: none)."""
    src = triangle.load(str(DATA), "bbox.1")  # PyPI triangle's reader, independent of ours
    pts, tris = src["vertices"], src["triangles"]
    bounds = src["triangle_max_area"][:, 0]
    grid = delmesh.triangulate(DATA / "bbox.1", switches)
    n = len(pts)
    assert np.array_equal(grid.points[:n], pts)  # numbers kept, new vertices appended
    assert admissibility_offenders(grid).ok
    area_in = triangle_areas(pts[tris])
    assert math.isclose(cell_areas(grid).sum(), area_in.sum(), rel_tol=1e-12)
    owner = np.array(containing_triangle(pts, tris, grid.points[grid.cells].mean(axis=1)))
    assert (owner >= 0).all()
    limit = bounds[owner]
    bounded = limit > 0
    assert (cell_areas(grid)[bounded] <= limit[bounded] * (1 + 1e-12)).all()
    assert len(grid.cells) > len(tris)  # the bounds ask for refinement
    if "q" in switches:
        bound = 30 if "q30" in switches else 20
        segs = src.get("segments", np.zeros((0, 2), int))
        assert_min_angle(grid, bound, n, segs, hull=True, what=f"bbox.1 -{switches}")
    # the same through the compat dict, as PyPI triangle takes it
    from delmesh.compat import triangle as compat

    out = compat.triangulate(src, switches)
    assert np.array_equal(out["vertices"][:n], pts)
    assert len(out["triangles"]) == len(grid.cells)


def test_refine_existing_mesh_per_triangle_max_area_from_dict():
    """-ra with triangle_max_area given per triangle in the dict (no file)."""
    from delmesh.compat import triangle as compat

    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    tris = np.array([[0, 1, 2], [0, 2, 3]])
    out = compat.triangulate({"vertices": pts, "triangles": tris,
                              "triangle_max_area": np.array([[0.01], [-1.0]])}, "ra")
    p = out["vertices"][out["triangles"]]
    area = triangle_areas(p)
    centroid = p.mean(axis=1)
    lower = centroid[:, 0] > centroid[:, 1]  # inside triangle 0 (below the diagonal)
    assert (area[lower] <= 0.01 * (1 + 1e-12)).all() and lower.sum() >= 50
    # the unbounded half only gets what the split diagonal forces on it
    assert (~lower).sum() < lower.sum() / 4 and area[~lower].max() > 0.03


def test_user_test_unsuitable_callable():
    """-u / unsuitable=: refine until no triangle is flagged (Triangle's triunsuitable,
    as a vectorised Python callable)."""
    square = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
              "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]])}

    def unsuitable(p0, p1, p2, area):
        cx = (p0[..., 0] + p1[..., 0] + p2[..., 0]) / 3
        return (cx < 0.5) & (area > 0.002)

    grid = delmesh.triangulate(square, "pu", unsuitable=unsuitable)
    p = grid.points[grid.cells]
    assert not unsuitable(p[:, 0], p[:, 1], p[:, 2], cell_areas(grid)).any()
    assert cell_areas(grid)[p.mean(axis=1)[:, 0] > 0.5].max() > 0.01  # the right half is not refined
    assert admissibility_offenders(grid).ok
    with pytest.raises(DelmeshError, match="-u needs a test"):
        delmesh.triangulate(square, "pu")


def _flags_triangles_over(point, max_area):
    """A -u test: flag the triangles whose bounding box holds ``point`` while their area
    exceeds ``max_area``, which refines towards that point only, one halving a round."""
    def unsuitable(p0, p1, p2, area):
        xs, ys = np.stack([p0[:, 0], p1[:, 0], p2[:, 0]]), np.stack([p0[:, 1], p1[:, 1], p2[:, 1]])
        inside = ((xs.min(0) <= point[0]) & (point[0] <= xs.max(0))
                  & (ys.min(0) <= point[1]) & (point[1] <= ys.max(0)))
        return inside & (area > max_area)
    return unsuitable


UNIT_SQUARE = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
               "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]])}


def test_user_test_needing_many_rounds_is_met():
    """Refining a half-unit triangle to 1e-22 takes about 70 halvings of its area bound:
    -u keeps going for as long as rounds split triangles (it used to stop after 60)."""
    unsuitable = _flags_triangles_over((0.3, 0.3), 1e-22)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # neither a give-up nor a precision warning
        grid = delmesh.triangulate(UNIT_SQUARE, "pq30", unsuitable=unsuitable)
    P = [tuple(map(Fraction, p)) for p in grid.points.tolist()]
    twice_areas = [orient(P[a], P[b], P[c]) for a, b, c in grid.cells.tolist()]
    assert min(twice_areas) > 0 and sum(twice_areas) == 2  # counterclockwise, tiling the square
    flagged = unsuitable(*np.moveaxis(grid.points[grid.cells], 1, 0), np.array([float(t / 2) for t in twice_areas]))
    assert not flagged.any()
    assert min(twice_areas) / 2 <= 1e-22 < max(twice_areas)


def test_user_test_beyond_double_precision_ends_with_a_warning():
    """A test that flags every triangle at a point, however small, cannot be met: -u
    stops at the first round that cannot split anything and says how many triangles
    are still flagged, instead of running a fixed number of rounds."""
    unsuitable = _flags_triangles_over((0.3, 0.3), 0.0)
    with pytest.warns(RefinementWarning, match=r"-u: \d+ triangles are still flagged after \d+ rounds of "
                                               r"refinement; they cannot be split further in double precision"):
        grid = delmesh.triangulate(UNIT_SQUARE, "pq30", unsuitable=unsuitable)
    P = [tuple(map(Fraction, p)) for p in grid.points.tolist()]
    twice_areas = [orient(P[a], P[b], P[c]) for a, b, c in grid.cells.tolist()]
    assert min(twice_areas) > 0 and sum(twice_areas) == 2
    # near the point, triangles are within a factor 1e4 of the coordinates' rounding unit
    assert min(twice_areas) / 2 < (1e4 * np.spacing(0.3)) ** 2


@pytest.mark.parametrize("limit", [0, 5, 40])
def test_user_test_rounds_share_the_steiner_limit(limit):
    """-S bounds the Steiner points of the whole -u run, not of each round, and the
    warning names -S as the reason triangles are still flagged."""
    def unsuitable(p0, p1, p2, area):
        return area > 1e-4

    with pytest.warns(RefinementWarning, match=rf"-u: \d+ triangles are still flagged after \d+ rounds of "
                                               rf"refinement: the Steiner point limit -S{limit} was reached"):
        grid = delmesh.triangulate(UNIT_SQUARE, f"pq30S{limit}", unsuitable=unsuitable)
    assert grid.n_points == 4 + limit
    P = [tuple(map(Fraction, p)) for p in grid.points.tolist()]
    twice_areas = [orient(P[a], P[b], P[c]) for a, b, c in grid.cells.tolist()]
    assert min(twice_areas) > 0 and sum(twice_areas) == 2


@pytest.mark.parametrize("switches", ["p", "pq30"])
def test_size_function_bounds_the_area(switches):
    """size=h(x, y): every triangle is at most the equilateral area of side h at its
    centroid. h is linear here, so the kernel's bilinear samples of it are exact."""
    square = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
              "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]])}

    def h(x, y):
        return 0.02 + 0.2 * np.asarray(x)

    grid = delmesh.triangulate(square, switches, size=h)
    c = grid.points[grid.cells].mean(axis=1)
    limit = np.sqrt(3) / 4 * h(c[:, 0], c[:, 1]) ** 2
    assert (cell_areas(grid) <= limit * (1 + 1e-9)).all()
    # graded: small triangles on the left, large ones on the right
    left, right = c[:, 0] < 0.2, c[:, 0] > 0.8
    assert np.median(cell_areas(grid)[right]) > 10 * np.median(cell_areas(grid)[left])
    if "q" in switches:
        assert_min_angle(grid, 30, 4, square["segments"], what="size function -pq30")


def _carved(pslg_dict):
    """(points, segments, tri_vertex, n_tri, state) of a carved CDT, from the stage kernels."""
    from delmesh.kernels import carve, constrain

    pts = np.ascontiguousarray(pslg_dict["vertices"], dtype=np.float64)
    segs = np.ascontiguousarray(pslg_dict["segments"], dtype=np.int64)
    (order, tv, tw, mk, n_tri, _, points_all, n_points, _, kept, _, _, _, status) = constrain.triangulate_pslg(
        pts, 6, segs, True)
    assert status == 0
    holes = np.ascontiguousarray(pslg_dict.get("holes", np.zeros((0, 2))), dtype=np.float64)
    state = carve.carve_domain(points_all[:n_points], tv, tw, mk, n_tri, holes, np.zeros((0, 4)), False, False)[0]
    return points_all[:n_points], kept, tv, n_tri, state, len(pts)


@pytest.mark.parametrize("case", ["face", "spikes", "spikes_1e100", "overlapping"])
@pytest.mark.parametrize("relevant_degrees", [20.0, 60.0, 100.0])
def test_corner_angles_against_a_direct_computation(case, relevant_degrees):
    """carve.corner_angles (pseudo-angles, widths only where narrow) against atan2 on
    every wedge, with the wedges in the domain found from the live triangles' corners."""
    from delmesh.compat import triangle as compat
    from delmesh.kernels.carve import ALIVE, corner_angles

    if case == "face":
        d = compat.load(Path(__file__).parent / "data", "face")
    elif case == "overlapping":  # two collinear segments from one vertex, the same direction
        d = {"vertices": [[0, 0], [4, 0], [4, 4], [0, 4], [1, 2], [2.5, 2], [3.75, 2]],
             "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [4, 6]]}
    else:  # a star with sharp spikes (acute interior corners, reflex ones between them)
        k = 12
        t = np.arange(2 * k) * np.pi / k
        r = np.where(np.arange(2 * k) % 2 == 0, 1.0, 0.25) * (1e100 if case == "spikes_1e100" else 1.0)
        d = {"vertices": np.column_stack([r * np.cos(t), r * np.sin(t)]),
             "segments": np.column_stack([np.arange(2 * k), np.roll(np.arange(2 * k), -1)])}
    points, segs, tv, n_tri, state, n = _carved(d)
    relevant = math.radians(relevant_degrees)
    got = corner_angles(points, segs, n, tv, n_tri, state, relevant)
    for v in range(n):
        ends = [b for a, b in segs.tolist() if a == v] + [a for a, b in segs.tolist() if b == v]
        want = math.inf
        if len(ends) >= 2:
            dirs = sorted(math.atan2(points[w, 1] - points[v, 1], points[w, 0] - points[v, 0]) for w in ends)
            for j, a in enumerate(dirs):
                b = dirs[j + 1] if j + 1 < len(dirs) else dirs[0] + 2 * math.pi
                mid = 0.5 * (a + b)
                # the wedge is in the domain if a live triangle's corner at v contains its middle
                inside = False
                for t in range(n_tri):
                    if state[t] != ALIVE or v not in tv[3 * t:3 * t + 3]:
                        continue
                    k = list(tv[3 * t:3 * t + 3]).index(v)
                    p, q = tv[3 * t + (k + 1) % 3], tv[3 * t + (k + 2) % 3]
                    ap = math.atan2(points[p, 1] - points[v, 1], points[p, 0] - points[v, 0])
                    aq = math.atan2(points[q, 1] - points[v, 1], points[q, 0] - points[v, 0])
                    span = (aq - ap) % (2 * math.pi)
                    inside |= (mid - ap) % (2 * math.pi) < span
                if inside and 0.0 < b - a < relevant:  # (a wedge of width 0 holds no corner)
                    want = min(want, b - a)
        assert got[v] == pytest.approx(want, abs=1e-12) if math.isfinite(want) else got[v] == math.inf, v
    if case == "spikes_1e100" and relevant_degrees > 30.0:
        assert np.isfinite(got).sum() == 12  # the acute spikes, at any scale


def test_progress_reports_and_ctrl_c_stops_a_long_refinement():
    """With a progress callback the pipeline kernel runs in a worker thread: the callback
    sees the Steiner count grow every half second, and a KeyboardInterrupt raised in it
    (Ctrl-C) reaches the caller, without a mesh (the kernel is asked to stop)."""
    seen = []

    def progress(steiner, seconds):
        seen.append((steiner, seconds))
        # (stop once the count has grown: on a loaded machine the first reports may
        # all come during the setup, before any Steiner point)
        if seen[-1][0] > seen[0][0]:
            raise KeyboardInterrupt

    square = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    with pytest.raises(KeyboardInterrupt):
        delmesh.triangulate(square, "pq30a0.0000001", progress=progress)  # ~10M triangles, ~3 s if not stopped
    counts, seconds = zip(*seen)
    assert len(seen) >= 2 and 0 <= counts[0] < counts[-1]
    assert list(counts) == sorted(counts) and list(seconds) == sorted(seconds)


def test_an_exception_in_the_progress_callback_stops_meshing_and_reaches_the_caller():
    import threading

    def progress(steiner, seconds):
        raise ValueError("stop here")

    square = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    with pytest.raises(ValueError, match="stop here"):
        delmesh.triangulate(square, "pq30a0.0000001", progress=progress)
    assert not any(t.name == "delmesh-mesh" for t in threading.enumerate())  # the worker stopped
