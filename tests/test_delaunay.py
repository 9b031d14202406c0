"""Point-set Delaunay triangulation: against scipy/Qhull, exact rational checks, degenerate sets."""
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
from scipy.spatial import Delaunay as QhullDelaunay

import delmesh
from delmesh import DegenerateInputError, DuplicatePointsWarning, InvalidInputError
from delmesh.kernels.extract import hull_cycle
from delmesh.kernels.inputs import all_finite
from delmesh.kernels.sort import SMALL_SORT, radix_argsort_u32
from delmesh.kernels.trimesh import is_ghost, next_edge
from delmesh.triangulation import triangulate_points

from naive import brute_force_empty_circles, check_delaunay_triangulation, exact_points, orient


def triangle_set(triangles):
    """Triangles as a set of rotation-normalised CCW tuples (orientation is kept)."""
    out = set()
    for a, b, c in np.asarray(triangles).tolist():
        k = int(np.argmin([a, b, c]))
        out.add(tuple([a, b, c][k:] + [a, b, c][:k]))
    return out


# ---------------------------------------------------------------- general position


@pytest.mark.parametrize("n", [100, 1000, 10_000, 100_000])
def test_random_points_match_qhull_exactly(n):
    pts = np.random.default_rng(n).random((n, 2))
    ours = delmesh.delaunay(pts)
    ref = QhullDelaunay(pts).simplices
    # Qhull's orientation varies: compare unoriented sets, and check ours is CCW below.
    assert {tuple(sorted(t)) for t in ours.tolist()} == {tuple(sorted(t)) for t in ref.tolist()}
    p = pts[ours]
    area = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    assert (area > 0).all()


@pytest.mark.parametrize("seed", range(4))
def test_random_points_exact_checks(seed):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(300, 2)) * rng.uniform(0.1, 10)
    tri = triangulate_points(pts)
    check_delaunay_triangulation(pts, tri.triangles)
    # Euler: with h hull vertices, 2n - h - 2 triangles
    assert len(tri.triangles) == 2 * len(pts) - len(tri.hull) - 2


@pytest.mark.parametrize("n", [0, 1, 7, SMALL_SORT, SMALL_SORT + 1, 3000])
def test_argsort_kernel_is_numpys_stable_argsort(n):
    # both branches (insertion sort for few keys, radix passes beyond), with many ties
    rng = np.random.default_rng(n)
    for bits in (4, 12, 32):
        keys = rng.integers(0, 2**bits, n, dtype=np.uint64).astype(np.uint32)
        assert np.array_equal(radix_argsort_u32(keys, bits), np.argsort(keys, kind="stable"))


def test_finite_scan_kernel_agrees_with_numpy():
    rng = np.random.default_rng(5)
    for shape in [(0, 2), (1, 2), (7, 2), (50, 4), (3, 0)]:
        for bad in (None, np.nan, np.inf, -np.inf):
            values = rng.random(shape)
            if bad is not None and values.size:
                values[rng.integers(shape[0]), rng.integers(shape[1])] = bad
            for columns in range(shape[1] + 1):
                assert all_finite(values, columns) == bool(np.isfinite(values[:, :columns]).all())


def test_brute_force_empty_circumcircles():
    pts = np.random.default_rng(7).random((120, 2))
    brute_force_empty_circles(pts, delmesh.delaunay(pts))


def test_half_edge_structure_invariants():
    pts = np.random.default_rng(3).random((2000, 2))
    tri = triangulate_points(pts)
    tv, tw, nt = tri.tri_vertex, tri.twin, tri.n_triangles
    half = np.arange(3 * nt)
    assert (tw[:3 * nt] >= 0).all(), "with ghost triangles every half-edge has a twin"
    assert (tw[tw[half]] == half).all(), "twin is an involution"
    assert (tw[half] != half).all()
    # twins run in opposite directions
    nxt = np.array([next_edge(e) for e in half])
    assert (tv[half] == tv[nxt[tw[half]]]).all() and (tv[nxt] == tv[tw[half]]).all()
    ghosts = sum(is_ghost(tv, t) for t in range(nt))
    assert ghosts == len(tri.hull)
    assert nt == 2 * len(pts) - 2  # real + ghost triangles of a sphere-like triangulation


def test_undo_primitives_restore_the_arrays_exactly():
    """unflip / uninsert_in_triangle / unsplit_edge (refinement's undo of a Steiner point
    that encroaches a subsegment) give back every slot, rotation, twin and mark."""
    from delmesh.kernels import trimesh as tm

    pts = np.random.default_rng(4).random((300, 2))
    tri = triangulate_points(pts)
    nt = tri.n_triangles
    tv = np.concatenate([tri.tri_vertex[: 3 * nt], np.full(6, -2, np.int32)])
    tw = np.concatenate([tri.twin[: 3 * nt], np.full(6, -1, np.int32)])
    # marks on the edges (both halves alike, as the mesh keeps them), to see them moved
    mk = np.zeros(len(tv), dtype=np.int32)
    half = np.arange(3 * nt)
    mk[half] = np.minimum(half, tw[half]) % 5
    real = [t for t in range(nt) if not is_ghost(tv, t)]
    rng = np.random.default_rng(0)
    for t in rng.choice(real, 40, replace=False):
        t = int(t)
        for k in range(3):
            e = 3 * t + k
            if is_ghost(tv, tw[e] // 3):
                continue
            # flip / unflip of an interior edge (unconstrained: mark 0)
            m = mk.copy()
            m[e] = m[tw[e]] = 0
            before = (tv.copy(), tw.copy(), m.copy())
            tm.flip(tv, tw, m, e)
            tm.unflip(tv, tw, m, e)
            assert all((x == y).all() for x, y in zip(before, (tv, tw, m)))
            # split_edge / unsplit_edge (the split edge may carry a mark)
            f = int(tw[e])
            before = (tv.copy(), tw.copy(), mk.copy())
            tm.split_edge(tv, tw, mk, e, 300, nt, nt + 1)
            tm.unsplit_edge(tv, tw, mk, e, f, nt, nt + 1)
            assert all((x[: 3 * nt] == y[: 3 * nt]).all() for x, y in zip(before, (tv, tw, mk)))
        before = (tv.copy(), tw.copy(), mk.copy())
        tm.insert_in_triangle(tv, tw, mk, t, 300, nt, nt + 1)
        tm.uninsert_in_triangle(tv, tw, mk, t, nt, nt + 1)
        assert all((x[: 3 * nt] == y[: 3 * nt]).all() for x, y in zip(before, (tv, tw, mk)))


def test_hull_is_convex_ccw_and_contains_all_points():
    pts = np.random.default_rng(11).random((500, 2))
    hull = delmesh.convex_hull(pts)
    P = exact_points(pts)
    h = len(hull)
    for i in range(h):
        a, b = P[hull[i]], P[hull[(i + 1) % h]]
        assert all(orient(a, b, p) >= 0 for p in P)
        assert orient(a, b, P[hull[(i + 2) % h]]) > 0  # random points: strictly convex
    from scipy.spatial import ConvexHull

    assert set(hull.tolist()) == set(ConvexHull(pts).vertices.tolist())


def test_neighbors_are_consistent():
    pts = np.random.default_rng(5).random((400, 2))
    tri = triangulate_points(pts)
    T, N = tri.triangles, tri.neighbors
    hull_edges = {(int(a), int(b)) for a, b in zip(tri.hull, np.roll(tri.hull, -1))}
    for t in range(len(T)):
        for j in range(3):
            a, b = int(T[t, (j + 1) % 3]), int(T[t, (j + 2) % 3])
            u = N[t, j]
            if u < 0:
                assert (a, b) in hull_edges
            else:
                assert t in N[u] and {a, b} <= set(T[u].tolist())


# ---------------------------------------------------------------- degenerate sets


def integer_grid(k):
    i, j = np.meshgrid(np.arange(k), np.arange(k))
    return np.column_stack([i.ravel(), j.ravel()]).astype(float)


def rotated_grid(k, angle=0.3):
    g = integer_grid(k)
    c, s = np.cos(angle), np.sin(angle)
    return g @ np.array([[c, -s], [s, c]])


def circle(n, centre=False):
    t = 2 * np.pi * np.arange(n) / n
    pts = np.column_stack([np.cos(t), np.sin(t)])
    return np.vstack([pts, [[0.0, 0.0]]]) if centre else pts


def pythagorean_circle():
    # 12 points exactly on the circle of radius 5, and 4 on radius 25 scaled to 5
    base = [(5, 0), (3, 4), (4, 3), (0, 5)]
    pts = set()
    for x, y in base:
        for sx in (1, -1):
            for sy in (1, -1):
                pts.add((sx * x, sy * y))
    return np.array(sorted(pts), dtype=float)


def collinear_hull_runs():
    # a square whose sides carry many collinear points, plus interior points
    s = np.linspace(0, 1, 17)
    sides = np.vstack([np.column_stack([s, 0 * s]), np.column_stack([s, 0 * s + 1]),
                       np.column_stack([0 * s, s]), np.column_stack([0 * s + 1, s])])
    inner = np.random.default_rng(2).random((30, 2)) * 0.8 + 0.1
    return np.vstack([sides, inner])  # has duplicates at the corners


DEGENERATE = {
    "integer_grid": integer_grid(12),
    "rotated_grid": rotated_grid(12),
    "circle": circle(32),
    "circle_with_centre": circle(32, centre=True),
    "pythagorean_circle": pythagorean_circle(),
    "collinear_hull_runs": collinear_hull_runs(),
    "grid_with_duplicates": np.vstack([integer_grid(8), integer_grid(8)[::3]]),
    "three_collinear_plus_one": np.array([[0, 0], [1, 0], [2, 0], [1, 1e-9]]),
    "nearly_collinear": np.column_stack([np.linspace(0, 1, 50), np.linspace(0, 1, 50) * (1 + 1e-16)]) @ np.eye(2)
    + np.array([[0.0, 0.0]] * 49 + [[0.0, 1e-3]]),
}
TRANSFORMS = {
    "identity": lambda p: p,
    "tiny": lambda p: p * 1e-9,
    "huge": lambda p: p * 1e9,
    "shifted": lambda p: p + 1e6,
}


@pytest.mark.parametrize("transform", TRANSFORMS)
@pytest.mark.parametrize("name", DEGENERATE)
def test_degenerate_sets_are_exactly_delaunay(name, transform):
    pts = TRANSFORMS[transform](np.asarray(DEGENERATE[name], dtype=float))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DuplicatePointsWarning)
        tri = triangulate_points(pts)
    check_delaunay_triangulation(pts, tri.triangles)
    distinct = len({(float(x), float(y)) for x, y in pts})
    assert len(tri.triangles) == 2 * distinct - len(tri.hull) - 2


def test_duplicates_are_merged_with_a_warning():
    pts = np.vstack([integer_grid(5), integer_grid(5)[:7], [[0.0, 0.0]]])
    with pytest.warns(DuplicatePointsWarning, match="8 duplicate"):
        tri = triangulate_points(pts)
    assert tri.n_duplicates == 8
    assert (tri.duplicate_of[25:32] == np.arange(7)).all() and tri.duplicate_of[32] == 0
    check_delaunay_triangulation(pts, tri.triangles)


@pytest.mark.parametrize(
    "pts, match",
    [
        (np.zeros((5, 2)), "3 distinct"),
        (np.array([[0, 0], [1, 1], [0, 0], [1, 1]]), "3 distinct"),
        (np.column_stack([np.arange(10.0), 2 * np.arange(10.0) + 1]), "collinear"),
        (np.array([[0.0, 0.0], [1.0, 1.0]]), "at least 3"),
    ],
)
def test_degenerate_inputs_raise(pts, match):
    with pytest.raises(DegenerateInputError, match=match):
        delmesh.delaunay(pts)


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.array([[0, 0], [1, np.nan], [0, 1]]), "vertex 1 has a non-finite coordinate"),
        (np.array([[0, 0], [1, np.inf], [0, 1]]), "non-finite"),
        (np.zeros((4, 3)), r"shape \(n, 2\)"),
        (np.zeros(6), r"shape \(n, 2\)"),
        ([["a", "b"], ["c", "d"], ["e", "f"]], "real numbers"),
        ([[0, 0], [1]], "cannot be read|real numbers|shape"),
        (np.zeros((3, 2), dtype=complex), "complex"),
    ],
)
def test_bad_arrays_raise_clear_errors(bad, match):
    with pytest.raises(InvalidInputError, match=match):
        delmesh.delaunay(bad)


def test_integer_and_list_input():
    pts = [[0, 0], [3, 0], [0, 4], [3, 4], [1, 1]]
    tris = delmesh.delaunay(pts)
    check_delaunay_triangulation(np.array(pts, float), tris)
    assert tris.dtype == np.int64


def test_hull_cycle_kernel_lists_collinear_boundary_points():
    pts = collinear_hull_runs()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DuplicatePointsWarning)
        tri = triangulate_points(pts)
    cycle = hull_cycle(tri.tri_vertex, tri.twin, tri.n_triangles, len(pts))
    assert len(cycle) == 64  # 4 sides x 16 distinct points each


def test_pure_python_kernels_agree(tmp_path):
    """The kernels stay valid Python: run a small case with the JIT disabled."""
    code = (
        "import numpy as np, delmesh;"
        "p=np.random.default_rng(1).random((40,2));"
        "t=delmesh.delaunay(p);"
        "np.save(%r, t)" % str(tmp_path / "t.npy")
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=300)
    pts = np.random.default_rng(1).random((40, 2))
    assert triangle_set(np.load(tmp_path / "t.npy")) == triangle_set(delmesh.delaunay(pts))


@pytest.mark.parametrize("switches", ["", "p", "pq"])
def test_magnitudes_beyond_the_exact_range_are_refused(switches):
    """1e-300 next to 1.0: the exact predicates' products would underflow (a wrong sign,
    a wrong mesh), so the input is refused with a clear message instead."""
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [1e-300, 0.5]], float)
    src = pts if not switches else {"vertices": pts, "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    with pytest.raises(InvalidInputError, match="magnitude"):
        delmesh.triangulate(src, switches)
    # the same shape at a uniform tiny scale is fine (magnitudes close to each other) for
    # a point set; with segments, within the range their crossings can be computed in
    # (inputs.EXTENT_MIN: at 1e-200 a crossing underflowed away)
    tiny = pts.copy()
    tiny[4, 0] = 0.5
    scale = 1e-300 if not switches else 1e-140
    src = tiny * scale if not switches else {"vertices": tiny * scale, "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    assert len(delmesh.triangulate(src, switches).cells) == 4
    if switches:
        with pytest.raises(InvalidInputError, match="an extent of at least 1e-150"):
            delmesh.triangulate({"vertices": tiny * 1e-300, "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}, switches)
