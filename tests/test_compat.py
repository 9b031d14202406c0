"""delmesh.compat.triangle side by side with PyPI ``triangle`` (20250106) on the same input.

Row order may differ between the two, so triangles and edges are compared as sets of
sorted tuples, neighbours through the triangle correspondence, Voronoi diagrams through
coordinates. PyPI triangle is never given duplicate vertices, NaNs or other bad input
(it can crash the interpreter on them).
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import triangle as pypi

import delmesh
import delmesh.compat.triangle as compat
from naive import (assert_locally_delaunay, close, containing_triangle, edge_opposites, edge_set, exact_points,
                   is_unique_delaunay, match_points, orient, tri_set, triangle_areas)

DATA = Path(__file__).parent / "data"


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def assert_same_voronoi(ours, theirs):
    (v1, e1, o1, d1), (v2, e2, o2, d2) = ours, theirs
    assert v1.dtype == v2.dtype == np.float64 and d1.dtype == d2.dtype == np.float64
    assert e1.dtype == e2.dtype and o1.dtype == o2.dtype
    assert e1.shape == e2.shape and o1.shape == o2.shape and d1.shape == d2.shape
    m = match_points(v1, v2)
    assert {tuple(sorted((m[a], m[b]))) for a, b in e1.tolist()} == edge_set(e2)
    r1 = sorted((m[o], *d) for o, d in zip(o1.tolist(), d1.tolist()))
    r2 = sorted((o, *d) for o, d in zip(o2.tolist(), d2.tolist()))
    for a, b in zip(r1, r2):
        assert a[0] == b[0] and close(a[1:], b[1:])


def neighbour_relation(tris, neighbors) -> set:
    """{(triangle, corner, triangle across from that corner or None)} by vertex sets."""
    keys = [tuple(sorted(t)) for t in tris.tolist()]
    return {
        (keys[t], v, keys[u] if u >= 0 else None)
        for t, (corners, row) in enumerate(zip(tris.tolist(), neighbors.tolist()))
        for v, u in zip(corners, row)
    }


def assert_same_output(ours: dict, theirs: dict, exact_triangles: bool = True):
    """Same keys, dtypes, shapes and contents (up to row order) as PyPI triangle."""
    assert set(ours) == set(theirs)
    for key in theirs:
        assert ours[key].dtype == theirs[key].dtype, key
        assert ours[key].shape == theirs[key].shape, key
    for key in ("vertices", "vertex_attributes", "vertex_markers"):
        if key in theirs:
            assert np.array_equal(ours[key], theirs[key]), key
    if "triangles" in theirs and exact_triangles:
        assert tri_set(ours["triangles"]) == tri_set(theirs["triangles"])
    if "edges" in theirs and exact_triangles:
        assert edge_set(ours["edges"]) == edge_set(theirs["edges"])
        if "edge_markers" in theirs:
            by_edge = lambda d: {  # noqa: E731
                tuple(sorted(e)): m for e, m in zip(d["edges"].tolist(), d["edge_markers"].ravel().tolist())
            }
            assert by_edge(ours) == by_edge(theirs)
    if "neighbors" in theirs and "triangles" in theirs and exact_triangles:
        assert neighbour_relation(ours["triangles"], ours["neighbors"]) == neighbour_relation(
            theirs["triangles"], theirs["neighbors"]
        )
    if "segments" in theirs:
        # Hull segments: same set in the same direction (unique even for degenerate input).
        assert {tuple(s) for s in ours["segments"].tolist()} == {tuple(s) for s in theirs["segments"].tolist()}
        if "segment_markers" in theirs:
            seg = lambda d: {  # noqa: E731
                tuple(s): m for s, m in zip(d["segments"].tolist(), d["segment_markers"].ravel().tolist())
            }
            assert seg(ours) == seg(theirs)


# ---------------------------------------------------------------------------
# PyPI triangle's docstring examples
# ---------------------------------------------------------------------------


def test_docstring_triangulate():
    v = [[0, 0], [0, 1], [1, 1], [1, 0]]
    # The example itself uses an area bound: the same keys, and no triangle larger than 0.2
    refined = compat.triangulate({"vertices": v}, "a0.2")
    theirs = pypi.triangulate({"vertices": v}, "a0.2")
    assert set(refined) == set(theirs)
    p, t = refined["vertices"], refined["triangles"]
    e1, e2 = p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    assert area.max() <= 0.2 and np.isclose(area.sum(), 1.0)
    # Its input without the area bound: a square, whose four corners are cocircular,
    # so either diagonal is right. Keys, dtypes, shapes, vertices and markers agree.
    ours, theirs = compat.triangulate({"vertices": v}), pypi.triangulate({"vertices": v})
    assert_same_output(ours, theirs, exact_triangles=False)
    assert ours["vertex_markers"].tolist() == [[1], [1], [1], [1]]
    assert_locally_delaunay(ours["vertices"], ours["triangles"])
    assert len(ours["triangles"]) == 2


def test_docstring_delaunay():
    pts = [[0, 0], [0, 1], [0.5, 0.5], [1, 1], [1, 0]]
    ours, theirs = compat.delaunay(pts), pypi.delaunay(pts)
    assert ours.dtype == theirs.dtype == np.int32
    assert ours.shape == theirs.shape == (4, 3)
    assert tri_set(ours) == tri_set(theirs) == tri_set([[1, 0, 2], [2, 4, 3], [4, 2, 0], [2, 3, 1]])
    assert_locally_delaunay(pts, ours)


def test_docstring_convex_hull():
    pts = [[0, 0], [0, 1], [1, 1], [1, 0]]
    ours, theirs = compat.convex_hull(pts), pypi.convex_hull(pts)
    assert ours.dtype == theirs.dtype == np.int32
    expected = {(3, 0), (2, 3), (1, 2), (0, 1)}
    assert {tuple(s) for s in ours.tolist()} == {tuple(s) for s in theirs.tolist()} == expected


def test_docstring_voronoi():
    pts = [[0, 0], [0, 1], [0.5, 0.5], [1, 1], [1, 0]]
    ours, theirs = compat.voronoi(pts), pypi.voronoi(pts)
    assert_same_voronoi(ours, theirs)
    assert sorted(map(tuple, ours[0].tolist())) == [(0.0, 0.5), (0.5, 0.0), (0.5, 1.0), (1.0, 0.5)]
    assert len(ours[2]) == 4


# ---------------------------------------------------------------------------
# random point sets
# ---------------------------------------------------------------------------

# Output switches, plus the ones that only change how the result is found (X, i, F, l:
# the Delaunay triangulation of points in general position is unique) or checked (C),
# or that name files (v, I, Q) and so change nothing in memory.
OPTS = ["", "e", "n", "c", "cen", "z", "Q", "B", "Bcen", "j", "I", "N", "E", "P", "cP", "Ne", "En",
        "-e", "v", "C", "X", "i", "F", "l", "zQcenjC"]


@pytest.fixture(scope="module")
def random_sets():
    sets = {}
    for seed, n in [(0, 10), (1, 37), (2, 100), (3, 500), (4, 2000)]:
        rng = np.random.default_rng(seed)
        sets[(seed, n)] = rng.random((n, 2)) * (10.0 ** rng.integers(-3, 4)) + rng.normal(size=2)
    return sets


@pytest.mark.parametrize("opts", OPTS)
@pytest.mark.parametrize("key", [(0, 10), (1, 37), (2, 100), (3, 500), (4, 2000)], ids=lambda k: f"n{k[1]}")
def test_random_points_match_pypi(random_sets, key, opts):
    pts = random_sets[key]
    ours = compat.triangulate({"vertices": pts}, opts)
    theirs = pypi.triangulate({"vertices": pts}, opts)
    assert_same_output(ours, theirs)
    for k, v in ours.items():
        if k in ("vertices", "vertex_attributes"):
            assert v.dtype == np.float64
        else:
            assert v.dtype == np.int32
        if k.endswith("markers"):
            assert v.ndim == 2 and v.shape[1] == 1
    if "triangles" in ours and len(pts) <= 100:
        assert_locally_delaunay(pts, ours["triangles"])


@pytest.mark.parametrize("seed", [5, 6])
def test_random_points_with_markers_and_attributes(seed):
    rng = np.random.default_rng(seed)
    n = 300
    pts = rng.random((n, 2))
    d = {
        "vertices": pts,
        "vertex_markers": rng.integers(-3, 4, size=(n, 1)),
        "vertex_attributes": rng.normal(size=(n, 2)),
    }
    for opts in ("", "cen", "Bce"):
        assert_same_output(compat.triangulate(d, opts), pypi.triangulate(d, opts))


def test_lattice_points_degenerate():
    """An integer lattice: every cell cocircular. Counts, hull segments, markers agree;
    delmesh's triangulation is Delaunay by exact test."""
    g = np.arange(12, dtype=float)
    pts = np.array([(x, y) for x in g for y in g[:9]])
    ours = compat.triangulate({"vertices": pts}, "cen")
    theirs = pypi.triangulate({"vertices": pts}, "cen")
    assert_same_output(ours, theirs, exact_triangles=False)
    assert len(ours["edges"]) == len(theirs["edges"])
    # Points on straight hull sides are hull vertices too: 2 * (12 + 9) - 4 segments.
    assert len(ours["segments"]) == 38
    assert_locally_delaunay(pts, ours["triangles"])
    hull = {e for e, o in edge_opposites(ours["triangles"]).items() if len(o) == 1}
    assert hull == edge_set(theirs["segments"])
    marked = {tuple(sorted(e)) for e, m in zip(ours["edges"].tolist(), ours["edge_markers"].ravel()) if m}
    assert marked == hull


@pytest.mark.parametrize("seed, n", [(10, 50), (11, 1000)])
def test_delaunay_convex_hull_voronoi_random(seed, n):
    pts = np.random.default_rng(seed).normal(size=(n, 2))
    ours, theirs = compat.delaunay(pts), pypi.delaunay(pts)
    assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
    assert tri_set(ours) == tri_set(theirs)
    P = exact_points(pts)
    for t in ours.tolist()[:200]:
        assert orient(P[t[0]], P[t[1]], P[t[2]]) > 0
    hull_ours, hull_theirs = compat.convex_hull(pts), pypi.convex_hull(pts)
    assert hull_ours.dtype == hull_theirs.dtype and hull_ours.shape == hull_theirs.shape
    assert {tuple(s) for s in hull_ours.tolist()} == {tuple(s) for s in hull_theirs.tolist()}
    assert_same_voronoi(compat.voronoi(pts), pypi.voronoi(pts))


# ---------------------------------------------------------------------------
# input forms
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "markers",
    [
        np.arange(20, dtype=np.int64) * 1000 - 7000,
        np.arange(20, dtype=np.int32),
        (np.arange(20) % 3).astype(np.int64).reshape(-1, 1),
        np.zeros((20, 1), dtype=np.int32),
        [int(i % 2) for i in range(20)],
    ],
    ids=["int64-flat", "int32-flat", "int64-column", "int32-zeros", "list"],
)
def test_marker_arrays(markers):
    pts = np.random.default_rng(3).random((20, 2))
    d = {"vertices": pts, "vertex_markers": markers}
    for opts in ("", "ce"):
        ours, theirs = compat.triangulate(d, opts), pypi.triangulate(d, opts)
        assert_same_output(ours, theirs)
        assert ours["vertex_markers"].dtype == np.int32


@pytest.mark.parametrize("shape", [(15,), (15, 1), (15, 3)])
def test_vertex_attributes_pass_through(shape):
    rng = np.random.default_rng(4)
    pts = rng.random((15, 2))
    attrs = rng.normal(size=shape)
    ours = compat.triangulate({"vertices": pts, "vertex_attributes": attrs})
    theirs = pypi.triangulate({"vertices": pts, "vertex_attributes": attrs})
    assert_same_output(ours, theirs)
    assert np.array_equal(ours["vertex_attributes"], attrs.reshape(15, -1))


def test_list_of_lists_input():
    pts = np.random.default_rng(8).random((30, 2))
    as_list = pts.tolist()
    ours = compat.triangulate({"vertices": as_list}, "cen")
    assert_same_output(ours, pypi.triangulate({"vertices": as_list}, "cen"))
    assert_same_output(ours, compat.triangulate({"vertices": pts}, "cen"))
    assert tri_set(compat.delaunay(as_list)) == tri_set(pypi.delaunay(as_list))
    int_pts = [[0, 0], [3, 0], [0, 4], [5, 5], [1, 1]]  # integers
    assert_same_output(compat.triangulate({"vertices": int_pts}), pypi.triangulate({"vertices": int_pts}))


def test_input_dict_is_not_modified():
    pts = np.random.default_rng(9).random((12, 2))
    markers = np.zeros((12, 1), dtype=np.int32)
    d = {"vertices": pts, "vertex_markers": markers}
    before = {k: v.copy() for k, v in d.items()}
    out = compat.triangulate(d, "c")
    for k in d:
        assert np.array_equal(d[k], before[k])
    assert out["vertex_markers"].sum() > 0  # the hull got marked in the output only


# ---------------------------------------------------------------------------
# duplicates (never given to PyPI triangle: it crashes the interpreter)
# ---------------------------------------------------------------------------


def test_duplicates_are_merged_with_a_warning():
    rng = np.random.default_rng(12)
    unique = rng.random((40, 2))
    pts = np.vstack([unique, unique[[3, 17, 3]]])  # 40, 41, 42 repeat 3, 17, 3
    with pytest.warns(delmesh.DuplicatePointsWarning):
        ours = compat.triangulate({"vertices": pts}, "ne")
    theirs = pypi.triangulate({"vertices": unique}, "ne")
    assert np.array_equal(ours["vertices"], pts)  # without j the duplicates are kept
    used = set(np.unique(ours["triangles"]).tolist())
    assert used == set(range(40))
    assert tri_set(ours["triangles"]) == tri_set(theirs["triangles"])
    assert edge_set(ours["edges"]) == edge_set(theirs["edges"])
    with pytest.warns(delmesh.DuplicatePointsWarning):
        jettisoned = compat.triangulate({"vertices": pts}, "j")
    assert np.array_equal(jettisoned["vertices"], unique)
    assert tri_set(jettisoned["triangles"]) == tri_set(theirs["triangles"])


def test_duplicates_in_delaunay_convex_hull_voronoi():
    unique = np.random.default_rng(13).random((25, 2))
    pts = np.vstack([unique, unique[:2]])
    with pytest.warns(delmesh.DuplicatePointsWarning):
        tris = compat.delaunay(pts)
    assert tri_set(tris) == tri_set(pypi.delaunay(unique))
    with pytest.warns(delmesh.DuplicatePointsWarning):
        hull = compat.convex_hull(pts)
    assert {tuple(s) for s in hull.tolist()} == {tuple(s) for s in pypi.convex_hull(unique).tolist()}
    with pytest.warns(delmesh.DuplicatePointsWarning):
        vor = compat.voronoi(pts)
    assert_same_voronoi(vor, pypi.voronoi(unique))


# ---------------------------------------------------------------------------
# load / loads
# ---------------------------------------------------------------------------

SAMPLE_STEMS = ["dots", "spiral", "diamond_02_00009", "ell", "bbox.1", "A", "box", "face", "double_hex"]


def assert_same_dict(ours: dict, theirs: dict):
    assert set(ours) == set(theirs)
    for key in theirs:
        assert ours[key].dtype == theirs[key].dtype, key
        assert ours[key].shape == theirs[key].shape, key
        assert np.array_equal(ours[key], theirs[key]), key


@pytest.mark.parametrize("name", SAMPLE_STEMS)
def test_load_matches_pypi(name):
    ours, theirs = compat.load(str(DATA), name), pypi.load(str(DATA), name)
    assert_same_dict(ours, theirs)
    assert "vertices" in ours


@pytest.mark.parametrize("name", SAMPLE_STEMS)
def test_triangulate_loaded_dict(name):
    """A loaded dict (with segments, holes, triangles, areas in it) is valid input; without
    p or r those extra keys are ignored, as PyPI triangle ignores them."""
    d = pypi.load(str(DATA), name)
    for opts in ("", "cen"):
        ours, theirs = compat.triangulate(d, opts), pypi.triangulate(d, opts)
        unique = is_unique_delaunay(d["vertices"], theirs["triangles"])
        assert_same_output(ours, theirs, exact_triangles=unique)
        assert len(ours["triangles"]) == len(theirs["triangles"])
        if not unique:
            assert_locally_delaunay(d["vertices"], ours["triangles"])


def test_load_expected_contents():
    """Facts about the samples read off the files themselves (not from either loader)."""
    d = compat.load(str(DATA), "bbox.1")
    assert d["vertices"].shape == (12, 2) and d["triangles"].shape == (12, 3)
    assert d["vertices"][3].tolist() == [3.0, 3.0] and d["vertex_markers"][3, 0] == 33
    assert d["triangles"][0].tolist() == [6, 10, 7]  # "1  7 11 8" in the 1-based file
    assert d["triangle_max_area"].shape == (12, 1)
    ell = compat.load(str(DATA), "ell")
    assert ell["triangles"][0].tolist() == [0, 1, 5]
    a = compat.load(str(DATA), "A")
    assert a["vertex_attributes"].shape == (29, 1) and a["holes"].shape == (1, 2)


def test_load_missing():
    with pytest.raises(FileNotFoundError):
        compat.load(str(DATA), "no_such_stem")


def test_loads_from_strings_matches_pypi():
    node = (DATA / "ell.node").read_text()
    ele = (DATA / "ell.ele").read_text()
    assert_same_dict(compat.loads(node=node, ele=ele), pypi.loads(node=node, ele=ele))
    node = (DATA / "bbox.1.node").read_text()
    ele = (DATA / "bbox.1.ele").read_text()
    area = (DATA / "bbox.1.area").read_text()
    assert_same_dict(compat.loads(node=node, ele=ele, area=area), pypi.loads(node=node, ele=ele, area=area))
    poly = (DATA / "box.poly").read_text()
    assert_same_dict(compat.loads(poly=poly), pypi.loads(poly=poly))


def test_loads_small_strings():
    d = compat.loads(node="3 2 0 1\n0 0 0 5\n1 1 0 0\n2 0 1 0\n", ele="1 3\n0 0 1 2\n")
    assert d["vertices"].tolist() == [[0, 0], [1, 0], [0, 1]]
    assert d["vertex_markers"].tolist() == [[5], [0], [0]]
    assert d["triangles"].tolist() == [[0, 1, 2]] and d["triangles"].dtype == np.int32
    d = compat.loads(node="3\n1 0 0\n2 1 0\n3 0 1\n", ele="1\n1 1 2 3\n")
    assert d["triangles"].tolist() == [[0, 1, 2]] and "vertex_markers" not in d
    # the loaded dict is valid input of triangulate, with the same result as PyPI's
    assert_same_output(compat.triangulate(d, "e"), pypi.triangulate(d, "e"))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"node": "3 2 0 0\n1 0 0\n2 1 zz\n3 0 1\n"},
        {"node": "3 2 0 0\n1 0 0\n2 1 0\n"},
        {"node": "3 2 0 0\n1 0 0\n2 1 nan\n3 0 1\n"},
        {"node": "3 2 0 0\n1 0 0\n2 1 0\n3 0 1\n", "ele": "1 3 0\n1 1 2 4\n"},
        {"node": "3 2 0 0\n1 0 0\n2 1 0\n3 0 1\n", "ele": "1 3 0\n1 1 2\n"},
        {"poly": "3 2 0 0\n1 0 0\n2 1 0\n3 0 1\n1 0\n1 1 9\n"},
        {"node": ""},
    ],
)
def test_loads_malformed_raises_triangle_file_error(kwargs):
    with pytest.raises(delmesh.TriangleFileError) as info:
        compat.loads(**kwargs)
    assert isinstance(info.value, ValueError)
    assert "line" in str(info.value) or "no data" in str(info.value)


# ---------------------------------------------------------------------------
# bad input raises delmesh errors (ValueErrors), never a crash
# ---------------------------------------------------------------------------

BAD_POINTS = {
    "nan": ([[0, 0], [1, 0], [float("nan"), 1], [0, 1]], delmesh.InvalidInputError),
    "inf": ([[0, 0], [1, 0], [1, float("inf")], [0, 1]], delmesh.InvalidInputError),
    "three_columns": (np.zeros((5, 3)), delmesh.InvalidInputError),
    "one_dimensional": (np.zeros(6), delmesh.InvalidInputError),
    "two_points": ([[0, 0], [1, 1]], delmesh.DegenerateInputError),
    "no_points": (np.zeros((0, 2)), delmesh.DegenerateInputError),
    "collinear": ([[0, 0], [1, 1], [2, 2], [3, 3]], delmesh.DegenerateInputError),
    "all_same": ([[1, 1]] * 5, delmesh.DegenerateInputError),
    "strings": ([["a", "b"], ["c", "d"], ["e", "f"]], delmesh.InvalidInputError),
    "ragged": ([[0, 0], [1], [0, 1]], delmesh.InvalidInputError),
}


@pytest.mark.parametrize("case", sorted(BAD_POINTS))
def test_bad_points(case):
    pts, error = BAD_POINTS[case]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", delmesh.DuplicatePointsWarning)
        for call in (
            lambda: compat.triangulate({"vertices": pts}),
            lambda: compat.delaunay(pts),
            lambda: compat.convex_hull(pts),
            lambda: compat.voronoi(pts),
        ):
            with pytest.raises(error) as info:
                call()
            assert isinstance(info.value, ValueError) and isinstance(info.value, delmesh.DelmeshError)


def test_missing_vertices_key():
    with pytest.raises(delmesh.InvalidInputError, match="vertices"):
        compat.triangulate({"points": [[0, 0], [1, 0], [0, 1]]})


@pytest.mark.parametrize(
    "extra",
    [
        {"vertex_markers": np.zeros(4)[:3]},  # wrong length
        {"vertex_attributes": np.zeros((2, 1))},
        {"vertex_attributes": np.array([[0.0], [np.nan], [0.0], [0.0]])},
        {"vertex_markers": np.array([0.5, 0, 0, 0])},
    ],
)
def test_bad_side_arrays(extra):
    d = {"vertices": [[0, 0], [1, 0], [0, 1], [1, 1]], **extra}
    with pytest.raises(delmesh.InvalidInputError):
        compat.triangulate(d)


def test_bad_switches():
    pts = {"vertices": [[0, 0], [1, 0], [0, 1]]}
    with pytest.raises(delmesh.OptionsError):
        compat.triangulate(pts, "x")
    with pytest.raises(delmesh.OptionsError):
        compat.triangulate(pts, "o3")


# ---------------------------------------------------------------------------
# PSLGs (p): the keys PyPI triangle returns, side by side
# ---------------------------------------------------------------------------


def assert_same_pslg_output(ours: dict, theirs: dict):
    assert set(ours) == set(theirs)
    for key in theirs:
        assert ours[key].dtype == theirs[key].dtype, key
        assert ours[key].shape == theirs[key].shape, key
    for key in ("vertices", "vertex_attributes", "vertex_markers", "holes", "regions"):
        if key in theirs:
            assert np.array_equal(ours[key], theirs[key]), key
    if "segments" in theirs:
        # Triangle's segment directions are its own; compare the segments as edges.
        assert edge_set(ours["segments"]) == edge_set(theirs["segments"])
        if "segment_markers" in theirs:
            seg = lambda d: {  # noqa: E731
                tuple(sorted(s)): m for s, m in zip(d["segments"].tolist(), d["segment_markers"].ravel().tolist())
            }
            assert seg(ours) == seg(theirs)
    if "triangles" in theirs:
        segments = theirs.get("segments", ours.get("segments"))
        if segments is not None and "vertices" in theirs and is_unique_delaunay(theirs["vertices"], theirs["triangles"], segments):
            assert tri_set(ours["triangles"]) == tri_set(theirs["triangles"])
            if "triangle_attributes" in theirs:
                attr = lambda d: {  # noqa: E731
                    tuple(sorted(t)): a for t, a in zip(d["triangles"].tolist(), d["triangle_attributes"].tolist())
                }
                assert attr(ours) == attr(theirs)
            if "neighbors" in theirs:
                assert neighbour_relation(ours["triangles"], ours["neighbors"]) == neighbour_relation(
                    theirs["triangles"], theirs["neighbors"]
                )


@pytest.mark.parametrize("name", ["A", "face", "square_circle_hole", "double_hex"])
@pytest.mark.parametrize("opts", ["p", "pc", "pen", "pP", "pE", "pN", "pB"])
def test_pslg_keys_match_pypi(name, opts):
    d = pypi.load(str(DATA), name)
    assert_same_pslg_output(compat.triangulate(d, opts), pypi.triangulate(d, opts))


@pytest.mark.parametrize("opts", ["pA", "pAn", "pAE", "pAP", "A"])
def test_pslg_regional_attributes_match_pypi(opts):
    d = pypi.load(str(DATA), "square_circle_hole")
    # square_circle_hole's outer region, away from the hole
    lo = d["vertices"].min(axis=0)
    hi = d["vertices"].max(axis=0)
    corner = lo + 0.01 * (hi - lo)
    d["regions"] = np.array([[corner[0], corner[1], 7.0, 0.0]])
    ours, theirs = compat.triangulate(d, opts), pypi.triangulate(d, opts)
    assert_same_pslg_output(ours, theirs)
    if "triangle_attributes" in theirs:
        assert set(np.unique(ours["triangle_attributes"]).tolist()) == set(np.unique(theirs["triangle_attributes"]).tolist())


def _square_with_hole_ring(markers=None):
    """A square whose only segments are a ring round an inner square, without a hole in
    it: the exterior reaches every triangle (the ring encloses area, but it is eaten from
    outside up to the ring and from the ring's inside nothing is kept either)."""
    d = {"vertices": np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [3, 1], [3, 3], [1, 3]], float),
         "segments": np.array([[4, 5], [5, 6], [6, 7], [7, 4]], np.int32),
         "holes": np.array([[2.0, 2.0]])}
    if markers is not None:
        d["segment_markers"] = np.array(markers, np.int32).reshape(-1, 1)
    return d


EMPTY_CASES = [
    ("box", "p"), ("box", "pA"), ("box", "pe"), ("box", "pq"), ("ring", "p"), ("ring", "pq"),
    ("ring markers", "p"), ("ring markers", "pB"), ("points", "p"), ("points", "pv"),
]


@pytest.mark.parametrize("name, switches", EMPTY_CASES)
def test_a_result_without_triangles_is_pypi_triangles(name, switches):
    """Where carving leaves no triangle, PyPI triangle returns a dict without triangles
    (vertices, markers, holes and regions as given); the drop-in returns the same keys
    and values with an EmptyMeshWarning (the native API raises EmptyDomainError)."""
    if name == "box":
        d = pypi.load(str(DATA), "box")
    elif name == "points":
        d = {"vertices": np.random.default_rng(1).random((12, 2))}
    else:
        d = _square_with_hole_ring([3, 4, 5, 6] if name == "ring markers" else None)
    theirs = pypi.triangulate(d, switches)
    assert "triangles" not in theirs
    with pytest.warns(compat.EmptyMeshWarning, match="no triangles"):
        ours = compat.triangulate(d, switches)
    assert set(ours) == set(theirs)
    for key in theirs:
        assert ours[key].dtype == theirs[key].dtype, key
        np.testing.assert_array_equal(ours[key], theirs[key], err_msg=key)
    with pytest.raises(delmesh.EmptyDomainError, match="no triangle"):
        delmesh.triangulate(d, switches)
    assert_same_pslg_output(compat.triangulate(pypi.load(str(DATA), "box"), "pc"),
                            pypi.triangulate(pypi.load(str(DATA), "box"), "pc"))


# ---------------------------------------------------------------------------
# refinement switches (issue 4): same keys, dtypes and columns as PyPI triangle
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("stem, switches", [
    ("face", "pq"), ("face", "pq30a5"), ("A", "pqD"), ("A", "pq33Y"), ("A", "pqYY"),
    pytest.param("double_hex", "pq30S20", marks=pytest.mark.filterwarnings("ignore:the Steiner point limit")),
    ("face", "pqo2"), ("face", "pqAa"), ("box", "pcq30e"),
    ("bbox.1", "rqa"), ("bbox.1", "ra"), ("A", "ps"), ("face", "pqn"),
])
def test_refinement_switches_keys_and_dtypes_match_pypi(stem, switches):
    src = pypi.load(str(DATA), stem)
    ours, theirs = compat.triangulate(src, switches), pypi.triangulate(src, switches)
    assert set(ours) == set(theirs), (set(ours) ^ set(theirs))
    for key in theirs:
        assert ours[key].dtype == theirs[key].dtype, key
        assert ours[key].shape[1:] == theirs[key].shape[1:], key
    n = len(src["vertices"])
    # input vertices keep their numbers and coordinates; new ones come after
    assert np.array_equal(ours["vertices"][:n], src["vertices"])
    if "o2" in switches:
        assert ours["triangles"].shape[1] == 6
    if "S20" in switches:
        assert len(ours["vertices"]) - n <= 20
    if "YY" in switches:  # no vertex added on any segment: every segment piece is whole
        seg = {tuple(sorted(s)) for s in src["segments"].tolist()}
        assert {tuple(sorted(s)) for s in ours["segments"].tolist()} <= seg
    if "a5" in switches:
        p = ours["vertices"][ours["triangles"]]
        u, v = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        assert (0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) <= 5 * (1 + 1e-12)).all()
    # Steiner points: same order of magnitude as Triangle's (the exact counts are tested
    # on the sample files in test_refine.py). Not for -r: delmesh keeps each input
    # triangle's area bound inside that triangle, Triangle lets bounds move with flips and
    # leaves triangles of area 0.295 where bbox.1 asks for 0.02; honouring the bound takes
    # more points (bbox.1 -ra: 36 against 9; docs/performance.md).
    added, theirs_added = len(ours["vertices"]) - n, len(theirs["vertices"]) - n
    if not switches.startswith("r"):
        assert added <= 2 * theirs_added + 10


def test_refine_honours_per_triangle_bounds_where_triangle_does_not():
    """bbox.1 asks for area <= 0.02 in one input triangle (area 0.75). delmesh meets it;
    PyPI triangle's output still has a triangle of area ~0.3 there (why delmesh's -ra adds
    more points than Triangle's). Located by the centroids, areas by the shoelace rule."""
    src = pypi.load(str(DATA), "bbox.1")
    pts, tris = src["vertices"], src["triangles"]
    k = int(np.flatnonzero(src["triangle_max_area"][:, 0] > 0)[0])

    def worst_area_inside(out):
        p = out["vertices"][out["triangles"]]
        inside = np.array(containing_triangle(pts, tris[k:k + 1], p.mean(axis=1))) == 0
        return triangle_areas(p)[inside].max()

    bound = src["triangle_max_area"][k, 0]
    assert worst_area_inside(compat.triangulate(src, "ra")) <= bound
    assert worst_area_inside(pypi.triangulate(src, "ra")) > 5 * bound


# ---------------------------------------------------------------------------
# the compat layer's own kernel results (int32, segments with the domain on their right)
# ---------------------------------------------------------------------------

def _square_with_a_vertex_in_its_hole() -> dict:
    """A square with a square hole and a loose vertex inside the hole (-j drops it)."""
    outer = [[0, 0], [4, 0], [4, 4], [0, 4]]
    inner = [[1, 1], [3, 1], [3, 3], [1, 3]]
    ring = lambda k: [[k + i, k + (i + 1) % 4] for i in range(4)]  # noqa: E731
    return {"vertices": np.array(outer + inner + [[2.0, 2.0]]), "vertex_markers": np.zeros((9, 1), np.int32),
            "segments": np.array(ring(0) + ring(4), np.int32), "segment_markers": np.ones((8, 1), np.int32),
            "holes": np.array([[2.5, 1.5]])}


@pytest.mark.parametrize("stem, switches", [("face", "pq33"), ("A", "pcn"), ("double_hex", "pq30a0.5j"),
                                            ("box", "pc"), ("square_circle_hole", "pqA"),
                                            ("hole with a vertex", "pj"), ("hole with a vertex", "pq30jn")])
def test_compat_results_are_the_native_mesh_in_triangle_layout(stem, switches):
    """compat.triangulate has the pipeline kernel write PyPI triangle's int32 arrays (and
    segments reversed) itself: the same mesh as the native path's int64 Grid, with every
    segment having a triangle of the mesh on its right, as Triangle lists them (also
    after -j renumbers the vertices)."""
    src = _square_with_a_vertex_in_its_hole() if stem == "hole with a vertex" else pypi.load(str(DATA), stem)
    ours = compat.triangulate(src, switches)
    if stem == "hole with a vertex":  # -j dropped the loose vertex: the others were renumbered
        assert not (ours["vertices"] == [2.0, 2.0]).all(axis=1).any()
    grid = delmesh.triangulate(src, switches)
    assert ours["triangles"].dtype == np.int32 and ours["segments"].dtype == np.int32
    assert np.array_equal(ours["vertices"], grid.points)
    assert np.array_equal(ours["triangles"], grid.cells)
    assert np.array_equal(ours["segments"], grid.bfaces[:, ::-1])
    assert np.array_equal(ours["segment_markers"].ravel(), grid.bface_regions)
    assert np.array_equal(ours["vertex_markers"].ravel(), grid.point_markers)
    if "n" in switches:
        assert np.array_equal(ours["neighbors"], grid.neighbors)
    # domain on the right: the directed edge (b, a) of segment (a, b) belongs to a triangle
    directed = {(int(t[k]), int(t[(k + 1) % 3])) for t in ours["triangles"] for k in range(3)}
    assert all((b, a) in directed for a, b in ours["segments"].tolist())


@pytest.mark.parametrize("switches", ["c", "cn", "q", "cq30n", "cj"])
def test_compat_point_set_results_are_the_native_mesh_in_triangle_layout(switches):
    """Point sets: without refinement they skip the PSLG pipeline (int64 results the
    compat layer converts), with -q they go through it (int32 from the kernel); either
    way the same mesh as the native path, segments with the domain on their right."""
    pts = np.random.default_rng(5).random((60, 2))
    ours, grid = compat.triangulate({"vertices": pts}, switches), delmesh.triangulate(pts, switches)
    assert ours["triangles"].dtype == np.int32 and np.array_equal(ours["triangles"], grid.cells)
    assert np.array_equal(ours["vertex_markers"].ravel(), grid.point_markers)
    if "n" in switches:
        assert ours["neighbors"].dtype == np.int32 and np.array_equal(ours["neighbors"], grid.neighbors)
    if "c" in switches:
        assert ours["segments"].dtype == np.int32 and np.array_equal(ours["segments"], grid.bfaces[:, ::-1])
        directed = {(int(t[k]), int(t[(k + 1) % 3])) for t in ours["triangles"] for k in range(3)}
        assert all((b, a) in directed for a, b in ours["segments"].tolist())


def test_compat_inputs_share_the_kernel_signatures():
    """Whatever index dtypes the dict holds, the compat layer's runs reach the stage
    kernels with the same signatures (another would compile them again: a minute of
    waiting): the index arrays are converted to int64 on the way in, and extraction has
    one signature for int32 results."""
    from delmesh.kernels import pipeline
    from test_pslg import _STAGE_KERNELS, _signatures_by_index_dtype

    face = pypi.load(str(DATA), "face")
    variants = [face, {k: (v.astype(np.int64) if v.dtype.kind == "i" else v) for k, v in face.items()},
                {"vertices": face["vertices"].tolist(), "segments": face["segments"].tolist()}]
    for d in variants:
        for switches in ("p", "pq", "pcA", "pq30a5n"):
            assert len(compat.triangulate(d, switches)["triangles"]) > 0
    assert len(_signatures_by_index_dtype(pipeline._extracted_and_checked, np.int32)) == 1
    for stage in _STAGE_KERNELS():
        assert len(stage.signatures) == 1, (stage.py_func.__name__, stage.signatures)


@pytest.mark.parametrize("where, value, message", [
    ("vertices", np.nan, "vertices: vertex 5 has a non-finite coordinate"),
    ("vertices", np.inf, "vertices: vertex 5 has a non-finite coordinate"),
    ("holes", np.nan, "holes: hole 2 has a non-finite coordinate"),
    ("regions", -np.inf, "regions: region 0 has a non-finite coordinate"),
    ("vertices", 1e-300, "coordinates range in magnitude"),
])
@pytest.mark.parametrize("switches", ["p", "pq30", "pcA"])
def test_bad_coordinates_in_a_pypi_dict_are_named(where, value, message, switches):
    """Bad coordinates in a PyPI triangle dict raise InvalidInputError saying what is
    wrong, the same through the compat layer as on the native path (tests/test_input_layer.py
    has the whole table of bad inputs and entry points)."""
    d = pypi.load(str(DATA), "face")
    d["regions"] = np.array([[0.5, 0.5, 1.0, 0.0]])
    rows = d[where] = d[where].copy()
    rows[-1 if where != "vertices" else 5, 1] = value
    if value == 1e-300:
        rows[5, 0] = 0.0
    for call in (lambda: compat.triangulate(d, switches), lambda: delmesh.triangulate(d, switches)):
        with pytest.raises(delmesh.InvalidInputError, match=message):
            call()


def test_a_non_finite_vertex_is_named_before_too_few_vertices():
    with pytest.raises(delmesh.InvalidInputError, match="vertex 1 has a non-finite"):
        compat.triangulate({"vertices": np.array([[0, 0], [np.nan, 1]]),
                            "segments": np.array([[0, 1]], np.int32)}, "p")


def test_refining_a_mesh_with_a_duplicate_vertex():
    """-r of a mesh whose triangles use a later copy of a vertex (PyPI triangle's outputs
    keep duplicate input vertices): the same triangles by coordinates, with the copies
    merged and a warning; it used to fail delmesh's own integrity check (InternalError)."""
    d = {"vertices": np.array([[0, 0], [1, 0], [0, 1], [0, 0], [1, 1]], float),
         "triangles": np.array([[3, 1, 2], [1, 4, 2]])}
    theirs = pypi.triangulate(d, "r")
    with pytest.warns(delmesh.DuplicatePointsWarning, match="vertex 3, same as vertex 0"):
        ours = compat.triangulate(d, "r")

    def by_coordinates(out):
        return {tuple(sorted(map(tuple, out["vertices"][t].tolist()))) for t in out["triangles"]}
    assert by_coordinates(ours) == by_coordinates(theirs)
    assert_locally_delaunay(ours["vertices"], ours["triangles"])
    refined = compat.triangulate(d, "ra0.05")
    assert triangle_areas(refined["vertices"][refined["triangles"]]).max() <= 0.05
    assert np.isclose(triangle_areas(refined["vertices"][refined["triangles"]]).sum(), 1.0)


# --- vertex markers where segments with different markers meet, side by side with PyPI
# triangle: segments mark their ends in input order (the first nonzero marker wins, a
# nonzero input marker is kept, a carved segment's ends keep its marker), Steiner points
# take their segment's, and the mesh boundary's and -c's hull default is 1

def _marker_cases():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    ring = [[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [3, 1], [3, 3], [1, 3]]
    yield {"vertices": square, "segments": [[0, 1], [1, 2], [2, 3], [3, 0]], "segment_markers": [5, 6, 7, 8]}
    yield {"vertices": square, "segments": [[3, 0], [2, 3], [1, 2], [0, 1]], "segment_markers": [5, 6, 7, 8]}
    # the bug-2 case: hull vertices of -c whose segments have marker 0 (no closed
    # boundary: only with -c, see the test)
    yield {"open": True, "vertices": [[96, 18], [96, 81], [31, 38], [15, 84], [16, 38]], "segments": [[4, 3], [2, 3], [3, 0]]}
    # a vertex touched by three segments; 0-marker segments inside and on the boundary
    yield {"vertices": square + [[0.5, 0.5]], "segments": [[0, 4], [0, 1], [1, 2], [2, 3], [3, 0]],
           "segment_markers": [7, 0, 6, 0, 0]}
    yield {"vertices": square + [[0.5, 0.5]], "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 4]],
           "segment_markers": [0, 6, 0, 0, 7], "vertex_markers": [0, 0, 0, 9, 0]}
    # a hole with a dangling segment inside it (carved, its ends keep its marker)
    yield {"vertices": ring + [[2, 2]], "segments": [[4, 8], [4, 5], [5, 6], [6, 7], [7, 4], [0, 1], [1, 2], [2, 3],
                                                     [3, 0]],
           "segment_markers": [9, 2, 2, 2, 2, 3, 3, 3, 3], "holes": [[2.5, 1.5]]}
    # a segment outside the domain; 0-marker hull segments around a carved wedge
    yield {"vertices": square + [[2, 2]], "segments": [[2, 4], [0, 1], [1, 2], [2, 3], [3, 0]],
           "segment_markers": [7, 3, 3, 3, 3]}
    yield {"vertices": square + [[2, 0.5]], "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [1, 4], [4, 2]],
           "segment_markers": [3, 3, 3, 3, 0, 0], "holes": [[1.3, 0.5]]}
    # crossing segments (the crossing takes the first one's marker)
    yield {"vertices": ring, "segments": [[4, 6], [5, 7], [0, 1], [1, 2], [2, 3], [3, 0]],
           "segment_markers": [4, 5, 1, 2, 3, 0]}
    yield {"vertices": ring, "segments": [[4, 6], [5, 7], [0, 1], [1, 2], [2, 3], [3, 0]],
           "segment_markers": [0, 5, 1, 2, 3, 0]}
    rng = np.random.default_rng(7)
    for _ in range(6):  # random polygons with a hole, random markers and segment order
        k, h = int(rng.integers(4, 8)), int(rng.integers(3, 6))
        outer = np.linspace(0, 2 * np.pi, k, endpoint=False) + rng.uniform(0, 0.5, k)
        inner = np.linspace(0, 2 * np.pi, h, endpoint=False) + rng.uniform(0, 0.5, h)
        r_out, r_in = rng.uniform(6, 10, k), rng.uniform(1.5, 3, h)
        pts = np.vstack([np.column_stack([r_out * np.cos(outer), r_out * np.sin(outer)]),
                         np.column_stack([r_in * np.cos(inner), r_in * np.sin(inner)])]).round(3)
        segs = [[i, (i + 1) % k] for i in range(k)] + [[k + i, k + (i + 1) % h] for i in range(h)]
        segs += [[0, k], [k // 2, k + h // 2]]  # spokes: vertices touched by three segments
        segs = [segs[i] for i in rng.permutation(len(segs))]
        yield {"vertices": pts, "segments": segs, "segment_markers": rng.integers(0, 5, len(segs)),
               "holes": [[0.0, 0.0]]}


@pytest.mark.parametrize("opts", ["p", "pc", "pD", "pY", "pq", "pcq", "pqD", "pqY", "pcq6.1", "pq30a0.5"])
def test_vertex_markers_match_pypi_where_segments_meet(opts):
    for d in _marker_cases():
        if d.pop("open", False) and "c" not in opts:
            continue  # an empty mesh: Triangle's markers there depend on its carving order
        want, got = pypi.triangulate(d, opts), compat.triangulate(d, opts)
        n = len(d["vertices"])
        wm, gm = want["vertex_markers"].ravel(), got["vertex_markers"].ravel()
        if "q" in opts or "D" in opts:  # Steiner points may differ: the input vertices'
            np.testing.assert_array_equal(gm[:n], wm[:n], err_msg=f"{opts} {d}")
            continue
        # no Steiner points but crossings: all of them, matched by coordinates
        assert len(got["vertices"]) == len(want["vertices"]), (opts, d)
        dist = np.abs(want["vertices"][:, None, :] - got["vertices"][None, :, :]).sum(-1)
        assert (dist.min(1) < 1e-9).all(), (opts, d)
        np.testing.assert_array_equal(gm[dist.argmin(1)], wm, err_msg=f"{opts} {d}")


@pytest.mark.parametrize("key, rows", [("holes", [[5.0, 5.0]]), ("holes", [[5.0, 5.0], [0.5, 0.5]]),
                                        ("regions", [[3.0, 3.0, 7.0, 0.1], [0.25, 0.5, 2.0, 0.1]])])
def test_a_hole_or_region_outside_the_domain_is_ignored_as_pypi_triangle_does(key, rows):
    """PyPI triangle ignores a hole or region point outside the domain: the drop-in does
    too, with a CompatibilityWarning; the native API raises OutsideDomainError."""
    ring = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1], [0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]],
            "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]], key: rows}
    theirs = pypi.triangulate(ring, "pA")
    with pytest.warns(delmesh.CompatibilityWarning, match=rf"{key}: {key[:-1]} 0 at .* lies outside the domain: "
                                                          r"ignored, as PyPI triangle ignores it"):
        ours = compat.triangulate(ring, "pA")
    assert sorted(ours) == sorted(theirs)
    assert len(ours["triangles"]) == len(theirs["triangles"])  # (the ring's CDT is not unique)
    assert np.array_equal(ours[key], theirs[key])  # the rows as given, the ignored one included

    def area_by_attribute(out):
        areas = triangle_areas(out["vertices"][out["triangles"]])
        values = out["triangle_attributes"].ravel() if "triangle_attributes" in out else np.zeros(len(areas))
        return {v: round(float(areas[values == v].sum()), 12) for v in np.unique(values)}
    assert area_by_attribute(ours) == area_by_attribute(theirs)
    with pytest.raises(delmesh.OutsideDomainError, match="lies outside the domain") as caught:
        delmesh.triangulate(ring, "pA")
    assert (caught.value.kind, caught.value.index) == (key[:-1], 0)


def test_segment_markers_without_segments_are_ignored_as_pypi_triangle_does():
    """PyPI triangle ignores segment_markers when there are no segments; the drop-in does
    too, with a CompatibilityWarning (it raised InvalidInputError); the native API still
    refuses them."""
    d = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float), "segment_markers": [1, 2, 3, 4]}
    theirs = pypi.triangulate(d, "")
    with pytest.warns(delmesh.CompatibilityWarning, match="segment_markers without segments: ignored"):
        ours = compat.triangulate(d, "")
    assert sorted(ours) == sorted(theirs)
    assert len(ours["triangles"]) == len(theirs["triangles"]) == 2
    assert np.array_equal(ours["vertex_markers"], theirs["vertex_markers"])
    with pytest.raises(delmesh.InvalidInputError, match="segment_markers"):
        delmesh.triangulate(d, "")
