"""Constrained Delaunay triangulation of PSLGs (-p): against Triangle, exact checks, degenerate inputs."""
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import delmesh
from delmesh import InvalidInputError
from delmesh.inputs import SegmentWarning

from naive import exact_points, incircle, orient

triangle = pytest.importorskip("triangle")  # the comparator (test extra)

DATA = Path(__file__).parent / "data"


def check_cdt(grid, segments_xy=None):
    """Exact checks of a constrained Delaunay mesh: CCW cells, manifold edges, every
    unconstrained interior edge locally Delaunay, and (if given) every input segment a
    chain of bfaces. Returns the number of cocircular (tie) edges."""
    P = exact_points(grid.points)
    apex = {}
    for a, b, c in grid.cells.tolist():
        assert orient(P[a], P[b], P[c]) > 0
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            assert (u, v) not in apex, "directed edge used twice"
            apex[(u, v)] = w
    constrained = {tuple(sorted(f)) for f in grid.bfaces.tolist()}
    ties = 0
    for (u, v), w in apex.items():
        x = apex.get((v, u))
        if x is None or tuple(sorted((u, v))) in constrained:
            continue
        s = incircle(P[u], P[v], P[w], P[x])
        assert s <= 0, f"edge {(u, v)} is not locally Delaunay"
        ties += s == 0
    if segments_xy is not None:
        for (ax, ay), (bx, by) in segments_xy:
            A, B = (Fraction(ax), Fraction(ay)), (Fraction(bx), Fraction(by))
            # the bfaces on the segment's line between A and B must cover it exactly
            length = Fraction(0)
            for u, v in constrained:
                pu, pv = P[u], P[v]
                if orient(A, B, pu) == 0 and orient(A, B, pv) == 0:
                    d = (B[0] - A[0], B[1] - A[1])
                    tu = (pu[0] - A[0]) * d[0] + (pu[1] - A[1]) * d[1]
                    tv = (pv[0] - A[0]) * d[0] + (pv[1] - A[1]) * d[1]
                    lo, hi = sorted((tu, tv))
                    full = d[0] * d[0] + d[1] * d[1]
                    lo, hi = max(lo, 0), min(hi, full)
                    if hi > lo:
                        length += hi - lo
            assert length == (B[0] - A[0]) ** 2 + (B[1] - A[1]) ** 2, "segment not recovered as mesh edges"
    return ties


def exact_area(grid):
    P = exact_points(grid.points)
    return sum(orient(P[a], P[b], P[c]) for a, b, c in grid.cells.tolist()) / 2


def polygon_area(xy):
    P = exact_points(xy)
    return sum(P[i][0] * P[(i + 1) % len(P)][1] - P[(i + 1) % len(P)][0] * P[i][1] for i in range(len(P))) / 2


SAMPLES = [
    ("A", "p"), ("face", "p"), ("box", "pc"), ("double_hex", "p"), ("square_circle_hole", "p"),
    ("A", "pc"), ("face", "pcA"), ("double_hex", "pA"), ("square_circle_hole", "pc"), ("box", "pcO"),
]


@pytest.mark.parametrize("name, switches", SAMPLES)
def test_triangle_sample_files_match_triangle(name, switches):
    ours = delmesh.triangulate(DATA / f"{name}.poly", switches)
    ref = triangle.triangulate(triangle.load(str(DATA), name), switches)
    assert len(ours.cells) == len(ref["triangles"])
    np.testing.assert_array_equal(ours.points, ref["vertices"])
    np.testing.assert_array_equal(ours.point_markers, ref["vertex_markers"].ravel())
    ref_seg = dict(zip(map(tuple, np.sort(ref["segments"], 1).tolist()), ref["segment_markers"].ravel().tolist()))
    our_seg = dict(zip(map(tuple, np.sort(ours.bfaces, 1).tolist()), ours.bface_regions.tolist()))
    assert our_seg == ref_seg
    ties = check_cdt(ours)
    ours_set = {tuple(sorted(t)) for t in ours.cells.tolist()}
    ref_set = {tuple(sorted(t)) for t in ref["triangles"].tolist()}
    if ties == 0:  # in general position the CDT is unique
        assert ours_set == ref_set
    # the areas agree exactly: both cover the same domain
    ref_grid = delmesh.Grid(points=ref["vertices"], cells=ref["triangles"])
    assert exact_area(ours) == exact_area(ref_grid)
    if "A" in switches:
        ref_attr = ref["triangle_attributes"].ravel() if "triangle_attributes" in ref else np.zeros(len(ref["triangles"]))
        assert np.array_equal(np.sort(ours.cell_attributes.ravel()), np.sort(ref_attr))


def test_unclosed_outer_boundary_is_an_error():
    with pytest.raises(InvalidInputError, match="not closed"):
        delmesh.triangulate(DATA / "box.poly", "p")


def square_with(inner_pts, inner_segs, holes=()):
    pts = [[0, 0], [4, 0], [4, 4], [0, 4]] + list(inner_pts)
    segs = [[0, 1], [1, 2], [2, 3], [3, 0]] + [[a + 4, b + 4] for a, b in inner_segs]
    return {"vertices": np.array(pts, float), "segments": np.array(segs), "holes": np.array(holes, float).reshape(-1, 2)}


def segments_xy(d):
    v = np.asarray(d["vertices"], float)
    return [(v[a], v[b]) for a, b in np.asarray(d["segments"])]


F = Fraction
# name -> (PSLG dict, exact area of the meshed domain, are all segments on its boundary or inside)
DEGENERATE = {
    "crossing_diagonals": ({"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]],
                            "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]]}, F(1), True),
    # an inner segment starting on the outer edge
    "t_junction": (square_with([[2, 0], [2, 2]], [[0, 1]]), F(16), True),
    "overlapping_collinear": (square_with([[1, 0], [3, 0], [0.5, 2], [3.5, 2], [1, 2], [3, 2]],
                                          [[0, 1], [2, 3], [4, 5]]), F(16), True),
    "duplicate_ring_vertices": ({"vertices": [[0, 0], [1, 0], [1, 1], [1, 1], [0, 1]],
                                 "segments": [[0, 1], [1, 2], [3, 4], [4, 0]]}, F(1), True),
    # two squares touching at the vertex (2, 2), one ring passing through it twice
    "self_touching_ring": ({"vertices": [[0, 0], [2, 0], [2, 2], [4, 2], [4, 4], [2, 4], [2, 2], [0, 2]],
                            "segments": [[i, (i + 1) % 8] for i in range(8)]}, F(8), True),
    # a triangular hole whose base lies on the outer boundary
    "hole_touching_outer": (square_with([[1, 0.0], [2, 1], [3, 0]], [[0, 1], [1, 2]], holes=[[2, 0.5]]), F(15), False),
    "holes_touching_each_other": (square_with([[1, 1], [2, 1], [2, 2], [1, 2], [3, 1], [3, 2]],
                                              [[0, 1], [1, 2], [2, 3], [3, 0], [1, 4], [4, 5], [5, 2]],
                                              holes=[[1.5, 1.5], [2.5, 1.5]]), F(14), False),
    "many_crossings": (None, F(16), True),  # built below
    "vertex_on_segment": (square_with([[2, 2], [1, 1], [3, 3]], [[1, 2]]), F(16), True),
}


def many_crossings():
    rng = np.random.default_rng(4)
    inner = rng.random((40, 2)) * 4
    return square_with(inner, [[2 * i, 2 * i + 1] for i in range(20)])


DEGENERATE["many_crossings"] = (many_crossings(), F(16), True)
TRANSFORMS = {"identity": (lambda p: p, 1), "tiny": (lambda p: p * 1e-9, None), "huge": (lambda p: p * 1e9, None),
              "shifted": (lambda p: p + 1e6, 1)}


@pytest.mark.parametrize("transform", TRANSFORMS)
@pytest.mark.parametrize("name", DEGENERATE)
def test_degenerate_pslgs(name, transform):
    d, area, all_on_mesh = DEGENERATE[name]
    d = dict(d)
    f, area_scale = TRANSFORMS[transform]
    d["vertices"] = f(np.asarray(d["vertices"], float))
    if "holes" in d:
        d["holes"] = f(np.asarray(d["holes"], float))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        grid = delmesh.triangulate(d, "p")
    # Crossing points are rounded, so the recovered pieces of crossed segments are only
    # nearly collinear: check exact recovery where no crossing vertex was added.
    exact_recovery = all_on_mesh and len(grid.points) == len(np.unique(d["vertices"], axis=0))
    check_cdt(grid, segments_xy(d) if exact_recovery else None)
    got = exact_area(grid)
    if area_scale is not None:
        assert got == area  # translation keeps the exact area of these inputs
    else:
        scale = F(1e-9) ** 2 if transform == "tiny" else F(1e9) ** 2
        assert abs(got / scale - area) <= area * F(1, 10**12)


def test_crossing_segments_split_at_their_intersection():
    d = DEGENERATE["crossing_diagonals"][0]
    grid = delmesh.triangulate(d, "p")
    assert len(grid.points) == 5
    np.testing.assert_allclose(grid.points[4], [0.5, 0.5])
    assert len(grid.bfaces) == 8 and len(grid.cells) == 4


def test_duplicate_and_zero_length_segments_warn():
    d = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [1, 0], [2, 2]]}
    with pytest.warns(SegmentWarning) as record:
        grid = delmesh.triangulate(d, "p")
    text = " ".join(str(r.message) for r in record)
    assert "zero-length" in text and "repeated" in text
    assert len(grid.cells) == 2


def test_regions_flood_and_stop_at_segments():
    # two squares side by side, region 7 left, region 9 right, left has a max area
    d = {
        "vertices": [[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1]],
        "segments": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [1, 4]],
        "segment_markers": [1, 2, 3, 4, 5, 6, 7],
        "regions": [[0.5, 0.5, 7, 0.1], [1.5, 0.5, 9, -1]],
    }
    grid = delmesh.triangulate(d, "pA")
    centroids = grid.points[grid.cells].mean(axis=1)
    assert (grid.cell_regions[centroids[:, 0] < 1] == 7).all()
    assert (grid.cell_regions[centroids[:, 0] > 1] == 9).all()
    assert np.array_equal(grid.cell_attributes[:, 0], grid.cell_regions.astype(float))
    interface = [tuple(sorted(f)) for f, r in zip(grid.bfaces.tolist(), grid.bface_regions) if r == 7]
    assert interface == [(1, 4)]


def test_large_polygon_area_and_recovery():
    n = 10_000
    t = np.sort(np.random.default_rng(1).random(n)) * 2 * np.pi
    r = 1 + 0.3 * np.random.default_rng(2).random(n)
    xy = np.column_stack([r * np.cos(t), r * np.sin(t)])
    segs = np.column_stack([np.arange(n), np.roll(np.arange(n), -1)])
    grid = delmesh.triangulate({"vertices": xy, "segments": segs}, "p")
    assert len(grid.cells) == n - 2  # a simple polygon without interior vertices
    assert exact_area(grid) == polygon_area(xy)
    assert {tuple(sorted(f)) for f in grid.bfaces.tolist()} == {tuple(sorted(s)) for s in segs.tolist()}


@pytest.mark.parametrize(
    "d, match",
    [
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "segments": [[0, 5]]}, "out of range"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "segments": [[0, 1], [1, 2], [2, 0]], "holes": [[5, 5]]}, "outside the domain"),
        ({"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]], "holes": [[0.5, 0.5]]}, "on a segment"),
        ({"vertices": [[0, 0], [1, 0], [np.nan, 1]], "segments": [[0, 1]]}, "non-finite"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "segments": [[0, 1.5]]}, "integer"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "segments": [[0, 1], [1, 2], [2, 0]], "holes": [[np.nan, 0]]}, "non-finite"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "segments": [[0, 1], [1, 2], [2, 0]],
          "regions": [[0.2, np.inf, 1, 0.1]]}, r"regions: region 0 has a non-finite coordinate \[0.2, inf\]"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "vertex_attributes": [[1.0], [np.nan], [2.0]]},
         "vertex_attributes: vertex 1 has a non-finite value nan"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "vertex_markers": [[1.0], [np.nan], [2.0]]},
         "vertex_markers: vertex 1 has a non-integer value nan"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "segment_markers": [[1], [2]]},
         r"segment_markers: expected shape \(0,\) or \(0, 1\), got \(2, 1\)"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "segments": [[0, 1], [1, 2]], "segment_markers": [[1]]},
         r"segment_markers: expected shape \(2,\) or \(2, 1\), got \(1, 1\)"),
    ],
)
def test_bad_pslgs_raise(d, match):
    with pytest.raises(InvalidInputError, match=match):
        delmesh.triangulate(d, "p")


def test_malformed_poly_names_the_line(tmp_path):
    bad = tmp_path / "bad.poly"
    bad.write_text("3 2 0 0\n1 0 0\n2 1 0\n3 0 x\n0 0\n0\n")
    with pytest.raises(delmesh.TriangleFileError, match=r"bad.poly, line 4"):
        delmesh.triangulate(bad, "p")


@pytest.mark.parametrize("switches", ["", "p", "pq30", "pj"])
def test_grid_is_read_only_and_leaves_the_callers_arrays_alone(switches):
    """The mesher hands its own arrays to the Grid without copying; the caller's input
    must stay writable and unchanged, and every array of the Grid read-only."""
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.4, 0.6]], float)
    attrs = np.arange(5.0).reshape(5, 1)
    segs = np.array([[0, 1], [1, 2], [2, 3], [3, 0]], np.int64)
    src = {"vertices": pts, "vertex_attributes": attrs, "segments": segs} if switches else pts
    before = pts.copy(), attrs.copy()
    grid = delmesh.triangulate(src, switches)
    assert pts.flags.writeable and attrs.flags.writeable
    assert (pts == before[0]).all() and (attrs == before[1]).all()
    for name in ("points", "cells", "bfaces", "cell_regions", "bface_regions", "point_markers",
                 "point_attributes", "cell_attributes", "neighbors"):
        assert not getattr(grid, name).flags.writeable, name
    assert not np.shares_memory(grid.points, pts)


def test_every_input_path_reaches_the_pipeline_kernels_with_the_same_types():
    """The stage kernels take the PSLG's arrays as they are: a float32, Fortran-ordered
    or read-only array (a Grid's, with -r) reaching them would compile them again (a
    minute of waiting), and so would a constant argument typed as a literal, so PSLG
    converts the arrays and the kernels are typed without literals (kernels/_config.py).
    One compiled signature of each after all these paths (extraction: the int64 one; the
    compat layer's int32 results are the other, tested in test_compat)."""
    from delmesh.compat import triangle as compat
    from delmesh.kernels import pipeline

    face = compat.load(DATA, "face")
    grid = delmesh.triangulate(face, "pq30")
    rng = np.random.default_rng(3)
    sources = [
        (face, "pq33"), (face, "pcA"), (DATA / "face.poly", "pq"), (rng.random((30, 2)), "q"),
        (grid, "rpq34a50"), (compat.load(DATA, "bbox.1"), "rq"),
        ({"vertices": face["vertices"].astype(np.float32), "segments": face["segments"].astype(np.int64),
          "vertex_markers": np.ones(len(face["vertices"]), np.int16)}, "p"),
        ({"vertices": np.asfortranarray(face["vertices"]), "segments": face["segments"].T.copy().T,
          "vertex_attributes": np.asfortranarray(rng.random((len(face["vertices"]), 2)))}, "pq"),
    ]
    for source, switches in sources:
        assert delmesh.triangulate(source, switches).n_cells > 0
    delmesh.triangulate(grid, "rq", unsuitable=lambda a, b, c, area: area > 5)
    geometry = delmesh.Geometry()
    geometry.add_polygon([(0, 0), (1, 0), (1, 1), (0, 1)])
    delmesh.triangulate(geometry, "pq")
    for stage in _STAGE_KERNELS():
        assert len(stage.signatures) == 1, (stage.py_func.__name__, stage.signatures)
    assert len(_signatures_by_index_dtype(pipeline._extracted_and_checked, np.int64)) == 1


def _STAGE_KERNELS() -> list:
    """The kernels of mesh_pslg's stages, each compiled for one signature."""
    from delmesh.kernels import pipeline, refine

    return [pipeline._constrained_and_carved, refine.refine_carved]


def _signatures_by_index_dtype(dispatcher, dtype) -> list:
    """The compiled signatures of a kernel whose index_prototype has dtype."""
    import inspect

    from numba.np.numpy_support import as_dtype

    position = list(inspect.signature(dispatcher.py_func).parameters).index("index_prototype")
    return [s for s in dispatcher.signatures if as_dtype(s[position].dtype) == np.dtype(dtype)]


def test_refining_a_mesh_keeps_its_interface_segments_without_warnings():
    """-r on a Grid: the bfaces are given segments; the mesh's edges are added as
    scaffolding, except those that are bfaces already (interfaces inside the domain were
    added twice and dropped with a SegmentWarning)."""
    from delmesh.compat import triangle as compat

    grid = delmesh.triangulate(compat.load(DATA, "face"), "pq30")
    with warnings.catch_warnings():
        warnings.simplefilter("error", SegmentWarning)
        refined = delmesh.triangulate(grid, "rpq34a50")
    # every input bface is still a union of output bfaces: its endpoints stay, and the
    # output bfaces on its line cover its length exactly
    p, q = refined.points, grid.points
    assert np.array_equal(p[: len(q)], q)
    s, t = p[refined.bfaces[:, 0]], p[refined.bfaces[:, 1]]
    for a, b in q[grid.bfaces]:
        d = b - a
        dd = d @ d

        def along(x):  # (position along a-b in units of |d|^2, distance-like offset)
            r = x - a
            return r @ d, d[0] * r[:, 1] - d[1] * r[:, 0]

        us, cs = along(s)
        ut, ct = along(t)
        on = ((np.abs(cs) < 1e-12 * dd) & (np.abs(ct) < 1e-12 * dd) & (np.minimum(us, ut) >= -1e-12 * dd)
              & (np.maximum(us, ut) <= dd * (1 + 1e-12)))
        assert np.linalg.norm(t[on] - s[on], axis=1).sum() == pytest.approx(np.sqrt(dd), rel=1e-9)


@pytest.mark.parametrize("k", [0, 1, 5, 64, 65, 400])
def test_unique_segments_kernel_against_a_direct_rule(k):
    """Keep a segment unless it has zero length or an earlier one joins the same two
    vertices (in either direction); both sort branches (insertion sort, argsort)."""
    from delmesh.kernels.constrain import unique_segments

    rng = np.random.default_rng(k)
    segs = rng.integers(0, max(3, k // 4), (k, 2)).astype(np.int64)
    keep, zero = unique_segments(segs)
    seen = set()
    for i, (a, b) in enumerate(segs.tolist()):
        assert zero[i] == (a == b)
        key = (min(a, b), max(a, b))
        assert keep[i] == (a != b and key not in seen), i
        seen.add(key)


def test_dropped_segments_are_reported_even_when_carving_then_fails():
    """A zero-length segment is dropped (SegmentWarning) before carving finds the
    boundary open; the warning still comes, ahead of the error it may explain."""
    d = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "segments": [[0, 1], [1, 2], [2, 3], [3, 3]]}
    with pytest.warns(SegmentWarning, match="zero-length"):
        with pytest.raises(InvalidInputError, match="no triangle is left"):
            delmesh.triangulate(d, "p")
