"""Tests of delmesh.geometry.Geometry, the PSLG builder."""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import delmesh.geometry as geometry_module
from delmesh.errors import InvalidInputError
from delmesh.geometry import Geometry, GeometryWarning
from delmesh.inputs import DuplicatePointsWarning
from delmesh.io.triangle_files import read_poly

DATA = Path(__file__).parent / "data"
SAMPLES = ["A", "face", "box", "double_hex", "square_circle_hole"]


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    """An unexpected GeometryWarning fails the test; expected ones use pytest.warns."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", GeometryWarning)
        yield


# --------------------------------------------------------------------------
# A naive reference of the documented merging rule (O(n^2), no hashing)
# --------------------------------------------------------------------------


class NaiveMerger:
    """The rule of the module docstring, written out literally."""

    def __init__(self, tol=1e-12, atol=None):
        self.tol, self.atol = tol, atol
        self.pts: list[tuple[float, float]] = []

    def add_call(self, xy):
        xy = [tuple(map(float, p)) for p in xy]
        allx = [p[0] for p in self.pts + xy]
        ally = [p[1] for p in self.pts + xy]
        span = max(max(allx) - min(allx), max(ally) - min(ally))
        eps = self.atol if self.atol is not None else self.tol * span
        out, seen = [], {}
        for p in xy:
            if p in seen:
                out.append(seen[p])
                continue
            best, best_d = None, math.inf
            for q, s in enumerate(self.pts):
                d = max(abs(s[0] - p[0]), abs(s[1] - p[1]))
                if d <= eps and d < best_d:
                    best, best_d = q, d
            if best is None:
                self.pts.append(p)
                best = len(self.pts) - 1
            seen[p] = best
            out.append(best)
        return out


def clustered_points(rng, n, eps):
    """Points in a unit square with many near-duplicates at distances around eps."""
    base = rng.random((n, 2))
    picks = rng.integers(0, n, size=n // 2)
    near = base[picks] + rng.uniform(-2.0, 2.0, size=(n // 2, 2)) * eps
    exact = base[rng.integers(0, n, size=n // 8)]
    pts = np.vstack([base, near, exact])
    return pts[rng.permutation(len(pts))]


# --------------------------------------------------------------------------
# Constructors: .poly files
# --------------------------------------------------------------------------


@pytest.mark.parametrize("name", SAMPLES)
def test_from_poly_matches_read_poly(name):
    path = DATA / f"{name}.poly"
    data = read_poly(path)
    g = Geometry.from_poly(path)
    n = data.points.shape[0]
    np.testing.assert_array_equal(g.points, data.points)
    np.testing.assert_array_equal(g.point_attributes, data.point_attributes)
    expected_pm = np.zeros(n, np.int64) if data.point_markers is None else data.point_markers
    np.testing.assert_array_equal(g.point_markers, expected_pm)
    np.testing.assert_array_equal(g.segments, data.segments)
    k = data.segments.shape[0]
    expected_sm = np.zeros(k, np.int64) if data.segment_markers is None else data.segment_markers
    np.testing.assert_array_equal(g.segment_markers, expected_sm)
    np.testing.assert_array_equal(g.holes, data.holes)
    assert g.regions.shape == (data.regions.shape[0], 4)
    np.testing.assert_array_equal(g.index_map, np.arange(n))
    assert g.points.dtype == np.float64 and g.segments.dtype == np.int64
    assert g.point_markers.dtype == np.int64 and g.segment_markers.dtype == np.int64


@pytest.mark.parametrize("name", SAMPLES)
def test_from_poly_matches_pypi_triangle_load(name):
    triangle = pytest.importorskip("triangle")
    ref = triangle.load(str(DATA), name)
    d = Geometry.from_poly(DATA / f"{name}.poly").to_dict()
    for key, value in ref.items():
        assert key in d, key
        assert d[key].shape == value.shape, key
        assert d[key].dtype == value.dtype, key
        np.testing.assert_array_equal(d[key], value, err_msg=key)
    # What triangle leaves out (no marker column in the file) we hold as zeros.
    for key in set(d) - set(ref):
        assert key in ("vertex_markers", "segment_markers"), key
        assert not d[key].any()


@pytest.mark.parametrize("name", SAMPLES)
def test_from_dict_of_triangle_load_equals_from_poly(name):
    triangle = pytest.importorskip("triangle")
    ref = triangle.load(str(DATA), name)
    assert Geometry.from_dict(ref) == Geometry.from_poly(DATA / f"{name}.poly")


def test_from_poly_regions_and_areas(tmp_path):
    text = """4 2 0 1
1 0 0 5
2 2 0 0
3 2 1 0
4 0 1 0
4 1
1 1 2 7
2 2 3 8
3 3 4 9
4 4 1 10
1
1 1.9 0.9
3
1 0.5 0.5 10 0.25
2 1.5 0.5 20 -1
3 1.2 0.2 0.125
"""
    path = tmp_path / "r.poly"
    path.write_text(text)
    g = Geometry.from_poly(path)
    np.testing.assert_array_equal(g.point_markers, [5, 0, 0, 0])
    np.testing.assert_array_equal(g.segments, [[0, 1], [1, 2], [2, 3], [3, 0]])
    np.testing.assert_array_equal(g.segment_markers, [7, 8, 9, 10])
    np.testing.assert_array_equal(g.holes, [[1.9, 0.9]])
    # A single value after x y is both attribute and area; negative area = none.
    np.testing.assert_array_equal(
        g.regions, [[0.5, 0.5, 10, 0.25], [1.5, 0.5, 20, -1], [1.2, 0.2, 0.125, 0.125]]
    )


def test_from_poly_zero_area_means_none(tmp_path):
    path = tmp_path / "z.poly"
    path.write_text("3 2 0 0\n1 0 0\n2 1 0\n3 0 1\n3 0\n1 1 2\n2 2 3\n3 3 1\n0\n1\n1 0.2 0.2 4 0\n")
    assert Geometry.from_poly(path).regions.tolist() == [[0.2, 0.2, 4.0, -1.0]]


def test_from_poly_with_separate_node_file(tmp_path):
    (tmp_path / "s.node").write_text("3 2 1 1\n0 0 0 1.5 3\n1 1 0 2.5 0\n2 0 1 3.5 0\n")
    (tmp_path / "s.poly").write_text("0 2 1 1\n3 1\n0 0 1 4\n1 1 2 5\n2 2 0 6\n0\n")
    g = Geometry.from_poly(tmp_path / "s.poly")
    np.testing.assert_array_equal(g.point_attributes, [[1.5], [2.5], [3.5]])
    np.testing.assert_array_equal(g.point_markers, [3, 0, 0])
    np.testing.assert_array_equal(g.segment_markers, [4, 5, 6])


def test_from_poly_duplicate_vertices_are_merged_with_warning(tmp_path):
    path = tmp_path / "d.poly"
    path.write_text("4 2 0 0\n1 0 0\n2 1 0\n3 0 1\n4 0 0\n3 0\n1 1 2\n2 2 3\n3 3 4\n")
    with pytest.warns(DuplicatePointsWarning, match=r"^1 duplicate vertex\(es\) merged \(first: vertex 3, same as vertex 0\)$"):
        g = Geometry.from_poly(path)
    assert g.points.shape == (3, 2)
    np.testing.assert_array_equal(g.segments, [[0, 1], [1, 2], [2, 0]])


# --------------------------------------------------------------------------
# Constructors: dicts
# --------------------------------------------------------------------------


def _rich_geometry() -> Geometry:
    g = Geometry()
    g.add_point(0.0, 0.0, marker=7, attributes=(1.0, 2.0))
    g.add_rectangle(0, 0, 4, 3, regions=(11, 12, 13, 14))
    g.add_circle(2, 1.5, 0.5, n=12, region=5)
    g.add_point(3.5, 2.5, marker=-3)
    g.add_hole(2, 1.5)
    g.add_region(0.5, 0.5, 1)
    g.add_region(3.0, 0.5, 2, max_area=0.01)
    return g


def test_dict_round_trip():
    g = _rich_geometry()
    d = g.to_dict()
    assert Geometry.from_dict(d) == g
    assert d["vertices"].dtype == np.float64 and d["vertices"].shape == (17, 2)
    assert d["vertex_markers"].dtype == np.int32 and d["vertex_markers"].shape == (17, 1)
    assert d["vertex_attributes"].shape == (17, 2)
    assert d["segments"].dtype == np.int32 and d["segments"].shape == (16, 2)
    assert d["segment_markers"].dtype == np.int32 and d["segment_markers"].shape == (16, 1)
    assert d["holes"].shape == (1, 2)
    np.testing.assert_array_equal(d["regions"], [[0.5, 0.5, 1, -1], [3.0, 0.5, 2, 0.01]])
    # Fresh copies: changing the dict does not change the geometry.
    d["vertices"][0, 0] = 99.0
    assert g.points[0, 0] == 0.0


def test_to_dict_omits_empty_arrays():
    g = Geometry()
    g.add_point(0, 0)
    g.add_point(1, 0)
    assert set(g.to_dict()) == {"vertices", "vertex_markers"}
    assert set(Geometry().to_dict()) == {"vertices"}
    assert Geometry().to_dict()["vertices"].shape == (0, 2)


@pytest.mark.parametrize("name", ["A", "face", "double_hex"])
def test_to_dict_is_accepted_by_pypi_triangle(name):
    triangle = pytest.importorskip("triangle")
    ours = triangle.triangulate(Geometry.from_poly(DATA / f"{name}.poly").to_dict(), "p")
    ref = triangle.triangulate(triangle.load(str(DATA), name), "p")
    assert len(ours["triangles"]) > 0
    for key in ("vertices", "triangles", "segments", "segment_markers"):
        np.testing.assert_array_equal(ours[key], ref[key], err_msg=key)


def test_from_dict_accepts_dtypes_shapes_and_lists():
    ref = Geometry.from_dict({
        "vertices": np.array([[0, 0], [1, 0], [0, 1]], dtype=np.float64),
        "vertex_markers": np.array([[1], [2], [3]], dtype=np.int32),
        "segments": np.array([[0, 1], [1, 2]], dtype=np.int32),
        "segment_markers": np.array([[4], [5]], dtype=np.int32),
    })
    variants = [
        {"vertices": [[0, 0], [1, 0], [0, 1]], "vertex_markers": [1, 2, 3],
         "segments": [[0, 1], [1, 2]], "segment_markers": [4, 5]},
        {"vertices": np.array([[0, 0], [1, 0], [0, 1]], dtype=np.int64),
         "vertex_markers": np.array([1, 2, 3], dtype=np.int64),
         "segments": np.array([[0, 1], [1, 2]], dtype=np.int64),
         "segment_markers": np.array([4, 5], dtype=np.int64)},
        {"vertices": np.array([[0, 0], [1, 0], [0, 1]], dtype=np.float32),
         "vertex_markers": np.array([1.0, 2.0, 3.0]),
         "segments": np.array([[0.0, 1.0], [1.0, 2.0]]),
         "segment_markers": np.array([[4], [5]], dtype=np.int16)},
    ]
    for d in variants:
        assert Geometry.from_dict(d) == ref
    np.testing.assert_array_equal(ref.segment_markers, [4, 5])
    np.testing.assert_array_equal(ref.point_markers, [1, 2, 3])


def test_from_dict_extras():
    g = Geometry.from_dict({
        "vertices": [[0, 0], [1, 0], [0, 1]],
        "vertex_attributes": [0.5, 1.5, 2.5],  # (n,) is one attribute
        "holes": [],
        "regions": [[0.2, 0.2, 3]],  # (r, 3): no area
        "triangles": [[0, 1, 2]],  # triangle output keys are ignored
    })
    np.testing.assert_array_equal(g.point_attributes, [[0.5], [1.5], [2.5]])
    assert g.holes.shape == (0, 2)
    np.testing.assert_array_equal(g.regions, [[0.2, 0.2, 3, -1]])
    g = Geometry.from_dict({"vertices": [[0, 0], [1, 0], [0, 1]],
                            "regions": [[0.2, 0.2, 3, 0], [0.1, 0.1, 4, -2]]})
    np.testing.assert_array_equal(g.regions[:, 3], [-1, -1])


@pytest.mark.parametrize(
    "d, match",
    [
        ({"segments": [[0, 1]]}, r"^input dict: no 'vertices' entry"),
        ({"vertices": [[0, 0], [np.nan, 1]]}, r"^vertices: vertex 1 has a non-finite coordinate \[nan, 1.0\]$"),
        ({"vertices": [[0, 0], [np.inf, 1]]}, r"^vertices: vertex 1 has a non-finite coordinate \[inf, 1.0\]$"),
        ({"vertices": [[0, 0, 0]]}, r"^vertices: expected shape \(n, 2\), got \(1, 3\)$"),
        ({"vertices": [["a", "b"]]}, "real numbers"),
        ({"vertices": [[0, 0], [1, 0]], "segments": [[0, 1], [1, 2]]},
         r"^segments: segment 1 \(1, 2\) refers to vertex 2, out of range 0..1$"),
        ({"vertices": [[0, 0], [1, 0]], "segments": [[-1, 1]]},
         r"^segments: segment 0 \(-1, 1\) refers to vertex -1, out of range 0..1$"),
        ({"vertices": [[0, 0], [1, 0]], "segments": [[0, 1.5]]}, r"^segments: segment 0 has a non-integer value 1.5$"),
        ({"vertices": [[0, 0], [1, 0]], "segments": [[0, 1, 1]]}, r"shape \(k, 2\)"),
        ({"vertices": [[0, 0], [1, 0]], "segments": [[True, False]]}, "expected integers, got dtype bool"),
        ({"vertices": [[0, 0], [1, 0]], "segment_markers": [1]}, r"^segment_markers: expected shape \(0,\)"),
        ({"vertices": [[0, 0], [1, 0]], "segments": [[0, 1]], "segment_markers": [1, 2]},
         r"^segment_markers: expected shape \(1,\) or \(1, 1\), got \(2,\)$"),
        ({"vertices": [[0, 0], [1, 0]], "vertex_markers": [1]}, r"^vertex_markers: expected shape \(2,\)"),
        ({"vertices": [[0, 0], [1, 0]], "vertex_markers": [1, 0.5]}, r"^vertex_markers: vertex 1 has a non-integer"),
        ({"vertices": [[0, 0], [1, 0]], "vertex_attributes": [[1], [np.nan]]},
         r"^vertex_attributes: vertex 1 has a non-finite value nan$"),
        ({"vertices": [[0, 0], [1, 0]], "holes": [[np.nan, 0]]}, r"^holes: hole 0 has a non-finite coordinate"),
        ({"vertices": [[0, 0], [1, 0]], "holes": [[0, 0, 0]]}, r"^holes: expected shape \(h, 2\)"),
        ({"vertices": [[0, 0], [1, 0]], "regions": [[0, np.inf, 1, 1]]},
         r"^regions: region 0 has a non-finite coordinate \[0.0, inf\]$"),
        ({"vertices": [[0, 0], [1, 0]], "regions": [[0, 0, 1, np.nan]]},
         r"^regions: region 0 has a non-finite maximum area nan$"),
        ({"vertices": [[0, 0], [1, 0]], "regions": [[0, 0]]}, r"^regions: expected shape \(r, 4\) or \(r, 3\)"),
        ({"vertices": [[0, 0]], "vertex_marker": [1]}, r"^input dict: unknown key\(s\) \['vertex_marker'\]"),
    ],
)
def test_from_dict_bad_input(d, match):
    with pytest.raises(InvalidInputError, match=match):
        Geometry.from_dict(d)


def test_from_dict_not_a_mapping():
    with pytest.raises(InvalidInputError, match="expected a dict of PyPI triangle's keys, got list"):
        Geometry.from_dict([[0, 0]])


# --------------------------------------------------------------------------
# Point merging
# --------------------------------------------------------------------------


@pytest.mark.parametrize("scale, shift", [(1.0, 0.0), (1e-9, 0.0), (1e9, 0.0), (1e6, 1e6)])
def test_merging_within_tolerance_and_not_beyond(scale, shift):
    g = Geometry()
    corners = g.add_polygon(np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) * scale + shift)
    eps = 1e-12 * scale
    base = 1.0 * scale + shift
    assert g.add_point(base + 0.5 * eps, base) == corners[2]
    assert g.add_point(base - 0.9 * eps, base + 0.9 * eps) == corners[2]  # Chebyshev, not Euclid
    far = g.add_point(base + 4 * eps, base)
    assert far == 4
    assert g.points.shape == (5, 2)
    assert g.merge_tolerance == pytest.approx(1e-12 * (base + 4 * eps - shift))


def test_merged_point_keeps_its_coordinates():
    g = Geometry()
    g.add_point(0, 0)
    g.add_point(1, 1)
    assert g.add_point(1 + 1e-13, 1 - 1e-13) == 1
    np.testing.assert_array_equal(g.points[1], [1.0, 1.0])


def test_nearest_stored_point_wins_and_ties_go_to_lowest_index():
    g = Geometry(atol=1.0)
    g.add_point(0, 0)
    g.add_point(1.5, 0)
    assert g.add_point(1.0, 0) == 1
    assert g.add_point(0.75, 0) == 0
    assert g.add_point(0.25, 100) == 2


@pytest.mark.parametrize("path", ["bulk", "one_by_one"])
def test_nearest_and_ties_in_one_call(path, monkeypatch):
    monkeypatch.setattr(geometry_module, "_BULK_FRACTION", 0.0 if path == "bulk" else 1e9)
    g = Geometry(atol=1.0)
    pts = [(0, 0), (1.5, 0), (0.75, 0), (1.0, 0), (0.25, 100), (50, 50), (51.5, 50), (50.75, 50)]
    assert g.add_points(pts).tolist() == [0, 1, 0, 1, 2, 3, 4, 3]


@pytest.mark.parametrize("path", ["bulk", "one_by_one"])
def test_stored_points_are_never_merged_by_a_later_call(path, monkeypatch):
    monkeypatch.setattr(geometry_module, "_BULK_FRACTION", 0.0 if path == "bulk" else 1e9)
    g = Geometry()
    assert g.add_points([(0.0, 0.0), (1e-13, 0.0)]).tolist() == [0, 1]  # tiny bbox: both kept
    rest = np.random.default_rng(5).random((10, 2)) + 1.0
    idx = g.add_points(np.vstack([[(1e-13, 0.0), (0.0, 1e-13), (0.0, 0.0)], rest]))
    # Now eps = 2e-12 covers both stored points; each new point goes to its nearest one.
    assert idx[:3].tolist() == [1, 0, 0]
    assert idx[3:].tolist() == list(range(2, 12))


def test_tol_zero_merges_exact_duplicates_only():
    g = Geometry(tol=0.0)
    g.add_point(0, 0)
    g.add_point(1, 1)
    assert g.add_point(1, 1) == 1
    assert g.add_point(1 + 2**-52, 1) == 2
    np.testing.assert_array_equal(g.add_points([[0, 0], [1, 1], [5, 5], [5, 5]]), [0, 1, 3, 3])


def test_absolute_tolerance():
    g = Geometry(atol=0.1)
    assert g.add_points([[0, 0], [0.05, 0.05], [0.2, 0], [100, 100]]).tolist() == [0, 0, 1, 2]
    assert g.merge_tolerance == 0.1


def test_marker_merging_rule():
    g = Geometry()
    g.add_polygon([[0, 0], [1, 0], [1, 1]])
    assert g.add_point(1, 0, marker=4) == 1
    assert g.add_point(1, 0, marker=9) == 1
    np.testing.assert_array_equal(g.point_markers, [0, 4, 0])
    g.set_point_marker(1, 9).set_point_marker(2, 2)
    np.testing.assert_array_equal(g.point_markers, [0, 9, 2])


def test_late_merge_at_build_time():
    g = Geometry()
    a = g.add_point(0.0, 0.0, marker=0)
    b = g.add_point(1e-13, 0.0, marker=6)  # bbox still tiny: kept for now
    assert (a, b) == (0, 1)
    c = g.add_point(1.0, 1.0)
    d = g.add_point(1.0, 0.0)
    g.add_segment(a, c, region=1)
    g.add_segment(b, c, region=2)  # becomes a duplicate of (a, c)
    g.add_segment(a, b, region=3)  # becomes zero-length
    g.add_segment(b, d, region=4)
    with pytest.warns(GeometryWarning) as record:
        pts = g.points
    messages = " | ".join(str(w.message) for w in record)
    assert "1 -> 0" in messages and "index_map" in messages
    assert "1 segment(s) became zero-length and 1 duplicate" in messages
    np.testing.assert_array_equal(pts, [[0, 0], [1, 1], [1, 0]])
    np.testing.assert_array_equal(g.index_map, [0, 0, 1, 2])
    np.testing.assert_array_equal(g.segments, [[0, 1], [0, 2]])
    np.testing.assert_array_equal(g.segment_markers, [1, 4])
    np.testing.assert_array_equal(g.point_markers, [6, 0, 0])


def test_points_of_one_call_use_the_call_bounding_box():
    # The same two close points merge when the call's bbox is large.
    g = Geometry()
    assert g.add_points([[0.0, 0.0], [1e-13, 0.0], [1.0, 1.0]]).tolist() == [0, 0, 1]
    np.testing.assert_array_equal(g.index_map, [0, 1])


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("path", ["bulk", "one_by_one"])
def test_merging_matches_naive_reference(seed, path, monkeypatch):
    monkeypatch.setattr(geometry_module, "_BULK_FRACTION", 0.0 if path == "bulk" else 1e9)
    rng = np.random.default_rng(seed)
    atol = 1e-3
    naive = NaiveMerger(atol=atol)
    g = Geometry(atol=atol)
    for _ in range(3):  # several calls, each merging into the points before
        pts = clustered_points(rng, 200, atol)
        got = g.add_points(pts)
        want = naive.add_call(pts)
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(g.points, np.array(naive.pts))


@pytest.mark.parametrize("path", ["bulk", "one_by_one"])
def test_relative_merging_matches_naive_reference(path, monkeypatch):
    monkeypatch.setattr(geometry_module, "_BULK_FRACTION", 0.0 if path == "bulk" else 1e9)
    rng = np.random.default_rng(7)
    naive = NaiveMerger(tol=1e-3)
    g = Geometry(tol=1e-3)
    for scale in (1e-6, 1e-3, 1.0, 1e3):  # growing bbox: eps grows between calls
        pts = clustered_points(rng, 100, 1e-3 * scale) * scale
        np.testing.assert_array_equal(g.add_points(pts), naive.add_call(pts))


def test_add_point_one_at_a_time_matches_naive_reference_with_growing_bbox():
    rng = np.random.default_rng(3)
    naive = NaiveMerger(tol=1e-2)
    g = Geometry(tol=1e-2)
    scale = 1e-8
    for k in range(400):
        if k % 3 == 0 and naive.pts:
            q = naive.pts[rng.integers(len(naive.pts))]
            p = (q[0] + rng.uniform(-2, 2) * 1e-2 * scale, q[1] + rng.uniform(-2, 2) * 1e-2 * scale)
        else:
            p = tuple(rng.random(2) * scale)
        scale *= 1.05
        assert g.add_point(*p) == naive.add_call([p])[0]
    # The final consolidation may still merge pairs added while the bbox was smaller.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GeometryWarning)
        pts = g.points
    d = np.abs(pts[:, None, :] - pts[None, :, :]).max(axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() > g.merge_tolerance


def test_bulk_merging_many_exact_duplicates_is_fast_enough():
    pts = np.repeat(np.random.default_rng(0).random((1000, 2)), 50, axis=0)
    g = Geometry()
    idx = g.add_points(pts)
    assert g.points.shape == (1000, 2)
    np.testing.assert_array_equal(g.points[idx], pts)


# --------------------------------------------------------------------------
# Segments
# --------------------------------------------------------------------------


def test_duplicate_segments_are_kept_once_with_warning():
    g = Geometry()
    g.add_points([[0, 0], [1, 0], [0, 1]])
    assert g.add_segment(0, 1, region=3) == 0
    with pytest.warns(GeometryWarning, match=r"duplicate segment.*marker 3 is kept"):
        assert g.add_segment(1, 0, region=5) == 0
    with pytest.warns(GeometryWarning, match="duplicate"):
        assert g.add_segment(np.int64(0), np.int32(1)) == 0
    np.testing.assert_array_equal(g.segments, [[0, 1]])
    np.testing.assert_array_equal(g.segment_markers, [3])


def test_zero_length_segment_is_rejected_with_warning():
    g = Geometry()
    g.add_points([[0, 0], [1, 0]])
    with pytest.warns(GeometryWarning, match="zero-length"):
        assert g.add_segment(1, 1) == -1
    assert g.segments.shape == (0, 2)


def test_shared_edge_of_adjacent_rectangles_is_warned_and_kept_once():
    g = Geometry()
    g.add_rectangle(0, 0, 1, 1, regions=(1, 2, 3, 4))
    with pytest.warns(GeometryWarning, match="1 duplicate segment"):
        g.add_rectangle(1, 0, 2, 1, regions=(5, 6, 7, 8))
    assert g.points.shape == (6, 2)
    assert g.segments.shape == (7, 2)
    shared = [k for k, s in enumerate(g.segments.tolist()) if sorted(s) == [1, 2]]
    assert len(shared) == 1 and g.segment_markers[shared[0]] == 2


def test_add_segments_bulk_path():
    g = Geometry()
    n = 200
    g.add_points(np.column_stack([np.arange(n), np.zeros(n)]).astype(float))
    g.add_segment(5, 6, region=9)
    pairs = np.column_stack([np.arange(n - 1), np.arange(1, n)])
    pairs = np.vstack([pairs, pairs[::-1, ::-1][:10], [[3, 3]]])
    with pytest.warns(GeometryWarning) as record:
        idx = g.add_segments(pairs, regions=np.arange(len(pairs)))
    messages = " | ".join(str(w.message) for w in record)
    assert "11 duplicate segment(s)" in messages and "1 zero-length" in messages
    assert g.segments.shape == (n - 1, 2)
    assert idx[5] == 0 and idx[-1] == -1
    assert g.segment_markers[0] == 9  # the first one kept
    np.testing.assert_array_equal(g.segments[idx[:n - 1]], pairs[:n - 1][np.argsort(idx[:n - 1])][
        np.argsort(np.argsort(idx[:n - 1]))])
    # The reversed duplicates map to the segments they repeat.
    np.testing.assert_array_equal(idx[n - 1:-1], idx[:n - 1][::-1][:10])


@pytest.mark.parametrize(
    "i, j, match",
    [
        (0, 3, r"^segments: segment 0 \(0, 3\) refers to vertex 3, out of range 0..2$"),
        (-1, 1, r"^segments: segment 0 \(-1, 1\) refers to vertex -1, out of range 0..2$"),
        (0, 1.0, "must be an integer"),
        (0.5, 1, "must be an integer"),
        ("0", 1, "must be an integer"),
        (True, 1, "must be an integer"),
    ],
)
def test_add_segment_bad_indices(i, j, match):
    g = Geometry()
    g.add_points([[0, 0], [1, 0], [0, 1]])
    with pytest.raises(InvalidInputError, match=match):
        g.add_segment(i, j)
    assert g.segments.shape == (0, 2)


def test_add_segment_bad_marker():
    g = Geometry()
    g.add_points([[0, 0], [1, 0]])
    with pytest.raises(InvalidInputError, match="integer"):
        g.add_segment(0, 1, region=1.5)
    with pytest.raises(InvalidInputError, match="64 bits"):
        g.add_segment(0, 1, region=2**70)


def test_add_segments_bad_input():
    g = Geometry()
    g.add_points([[0, 0], [1, 0], [0, 1]])
    with pytest.raises(InvalidInputError, match=r"segments: segment 1 \(1, 7\) refers to vertex 7, out of range 0..2"):
        g.add_segments([[0, 1], [1, 7]])
    with pytest.raises(InvalidInputError, match=r"shape \(k, 2\)"):
        g.add_segments([0, 1, 2])
    with pytest.raises(InvalidInputError, match=r"segment_markers: expected shape \(2,\)"):
        g.add_segments([[0, 1], [1, 2]], regions=[1, 2, 3])
    assert g.segments.shape == (0, 2)


def test_set_segment_marker():
    g = Geometry()
    g.add_polygon([[0, 0], [1, 0], [0, 1]], region=1)
    assert g.set_segment_marker(2, 8) is g
    np.testing.assert_array_equal(g.segment_markers, [1, 1, 8])
    with pytest.raises(InvalidInputError, match="segment index 3 is out of range"):
        g.set_segment_marker(3, 1)


# --------------------------------------------------------------------------
# Shapes
# --------------------------------------------------------------------------


def test_rectangle_regions_are_south_east_north_west():
    g = Geometry()
    sw, se, ne, nw = g.add_rectangle(1, 2, 4, 6, regions=(10, 20, 30, 40))
    np.testing.assert_array_equal(g.points[[sw, se, ne, nw]], [[1, 2], [4, 2], [4, 6], [1, 6]])
    side_of = {}
    for (a, b), mark in zip(g.segments.tolist(), g.segment_markers.tolist()):
        (xa, ya), (xb, yb) = g.points[a], g.points[b]
        if ya == yb == 2:
            side_of["south"] = mark
        elif xa == xb == 4:
            side_of["east"] = mark
        elif ya == yb == 6:
            side_of["north"] = mark
        elif xa == xb == 1:
            side_of["west"] = mark
    assert side_of == {"south": 10, "east": 20, "north": 30, "west": 40}


def test_rectangle_corners_are_sorted_and_default_regions():
    g = Geometry()
    assert g.add_rectangle(4, 6, 1, 2) == [0, 1, 2, 3]
    np.testing.assert_array_equal(g.points, [[1, 2], [4, 2], [4, 6], [1, 6]])
    np.testing.assert_array_equal(g.segment_markers, [1, 2, 3, 4])
    with pytest.raises(InvalidInputError, match="zero area"):
        g.add_rectangle(0, 0, 0, 1)
    with pytest.raises(InvalidInputError, match=r"regions: expected shape \(4,\)"):
        g.add_rectangle(0, 0, 1, 1, regions=(1, 2, 3))


@pytest.mark.parametrize("n", [3, 4, 7, 8, 12, 32, 100, 1001])
@pytest.mark.parametrize("r", [1.0, 1e-9, 1e9, 0.3])
def test_circle_points_lie_on_the_circle(n, r):
    g = Geometry()
    idx = g.add_circle(0.0, 0.0, r, n=n, region=6)
    assert len(idx) == n and len(set(idx)) == n
    p = g.points[idx]
    radius = np.hypot(p[:, 0], p[:, 1])
    assert np.max(np.abs(radius / r - 1.0)) <= 1e-15
    # Angles 2 pi k / n, counter-clockwise from (r, 0).
    angles = np.mod(np.arctan2(p[:, 1], p[:, 0]), 2 * np.pi)
    np.testing.assert_allclose(angles, 2 * np.pi * np.arange(n) / n, rtol=0, atol=1e-13)
    area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    assert area > 0
    assert g.segments.shape == (n, 2)
    assert (g.segment_markers == 6).all()


def test_circle_with_offset_centre_and_symmetry():
    g = Geometry()
    cx, cy, r = 1e3, -2e3, 5.0
    idx = g.add_circle(cx, cy, r, n=16)
    p = g.points[idx]
    err = np.abs(np.hypot(p[:, 0] - cx, p[:, 1] - cy) - r)
    assert err.max() <= 4 * np.spacing(2e3)
    g = Geometry()
    g.add_circle(0, 0, 1, n=8)
    q = g.points
    np.testing.assert_array_equal(q[[0, 2, 4, 6]], [[1, 0], [0, 1], [-1, 0], [0, -1]])
    assert q[1, 0] == q[1, 1] == -q[3, 0] == q[3, 1] == math.sqrt(0.5)
    np.testing.assert_array_equal(q[5], -q[1])


@pytest.mark.parametrize(
    "args, match",
    [((0, 0, 0.0), "positive"), ((0, 0, -1.0), "positive"), ((0, 0, 1.0, 2), "n >= 3"),
     ((np.nan, 0, 1.0), "finite"), ((0, 0, np.inf), "finite"), ((0, 0, 1.0, 3.0), "integer")],
)
def test_circle_bad_input(args, match):
    with pytest.raises(InvalidInputError, match=match):
        Geometry().add_circle(*args)


def test_polygon_with_repeated_closing_point():
    g = Geometry()
    idx = g.add_polygon([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], region=3)
    assert idx == [0, 1, 2, 3, 0]
    np.testing.assert_array_equal(g.segments, [[0, 1], [1, 2], [2, 3], [3, 0]])
    np.testing.assert_array_equal(g.segment_markers, [3, 3, 3, 3])


def test_open_polyline():
    g = Geometry()
    idx = g.add_polyline([[0, 0], [1, 0], [1, 0], [2, 1]], region=2)
    assert idx == [0, 1, 1, 2]
    np.testing.assert_array_equal(g.segments, [[0, 1], [1, 2]])
    with pytest.warns(GeometryWarning, match="duplicate"):
        g.add_polyline([[2, 1], [1, 0]])


def test_polyline_collapse_warns():
    g = Geometry()
    g.add_point(0, 0)
    g.add_point(1, 1)
    with pytest.warns(GeometryWarning, match="collapsed to 1 distinct"):
        g.add_polygon([[0.5, 0.5], [0.5 + 1e-14, 0.5], [0.5, 0.5 + 1e-14]])


@pytest.mark.parametrize(
    "pts, closed, match",
    [
        ([[0, 0]], False, "at least 2"),
        ([[0, 0], [1, 0]], True, "at least 3"),
        ([[0, 0], [1, np.nan], [0, 1]], True, r"^vertices: vertex 1 has a non-finite coordinate \[1.0, nan\]$"),
        ([[0, 0, 0], [1, 0, 0]], False, r"shape \(n, 2\)"),
        ([], False, "at least 2 points, got 0"),
        ([[0, 0], [1]], False, "regular array|shape"),
    ],
)
def test_polyline_bad_input_changes_nothing(pts, closed, match):
    g = Geometry()
    g.add_rectangle(0, 0, 1, 1)
    before = g.copy()
    with pytest.raises(InvalidInputError, match=match):
        g.add_polyline(pts, closed=closed)
    assert g == before


# --------------------------------------------------------------------------
# Points, holes, regions: validation
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((np.nan, 0), {}, "finite"),
        ((0, np.inf), {}, "finite"),
        (("1", 0), {}, "real number"),
        ((0, 0), {"marker": 1.5}, "integer"),
        ((0, 0), {"attributes": (np.nan,)}, "vertex 0 has a non-finite value nan"),
        ((0, 0), {"attributes": 3.0}, "sequence"),
    ],
)
def test_add_point_bad_input(args, kwargs, match):
    g = Geometry()
    with pytest.raises(InvalidInputError, match=match):
        g.add_point(*args, **kwargs)
    assert g.points.shape == (0, 2)


def test_coordinates_whose_range_overflows():
    g = Geometry()
    g.add_point(-1e308, 0)
    with pytest.raises(InvalidInputError, match="too large"):
        g.add_point(1e308, 0)


def test_point_attributes():
    g = Geometry()
    g.add_point(0, 0)
    g.add_point(1, 0, attributes=(1.0, 2.0))
    g.add_point(2, 0)
    with pytest.raises(InvalidInputError, match="2 attribute"):
        g.add_point(3, 0, attributes=(1.0,))
    with pytest.raises(InvalidInputError, match="2 attribute"):
        g.add_points([[4, 0]], attributes=[[1.0, 2.0, 3.0]])
    g.set_point_attributes(2, [5.0, 6.0])
    np.testing.assert_array_equal(g.point_attributes, [[0, 0], [1, 2], [5, 6]])
    assert g.num_point_attributes == 2
    # A merged point keeps the attributes it was stored with.
    assert g.add_point(1, 0, attributes=(9.0, 9.0)) == 1
    np.testing.assert_array_equal(g.point_attributes[1], [1, 2])


def test_add_points_markers_and_return_dtype():
    g = Geometry()
    idx = g.add_points(np.array([[0, 0], [1, 0], [0, 1]]), markers=np.array([[1], [2], [3]]))
    assert idx.dtype == np.int64
    np.testing.assert_array_equal(g.point_markers, [1, 2, 3])
    assert g.add_points(np.zeros((0, 2))).shape == (0,)
    with pytest.raises(InvalidInputError, match=r"vertex_markers: expected shape \(1,\)"):
        g.add_points([[5, 5]], markers=[1, 2])


def test_holes_and_regions():
    g = Geometry()
    assert g.add_hole(0.5, 0.5) == 0
    assert g.add_hole(np.float32(1.5), 2) == 1
    assert g.add_region(1, 2, 3) == 0
    assert g.add_region(1, 2, 4, max_area=0.5) == 1
    np.testing.assert_array_equal(g.holes, [[0.5, 0.5], [1.5, 2]])
    np.testing.assert_array_equal(g.regions, [[1, 2, 3, -1], [1, 2, 4, 0.5]])
    assert g.regions.dtype == np.float64 and g.holes.dtype == np.float64


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda g: g.add_hole(np.nan, 0), r"^holes: hole 0 has a non-finite coordinate \[nan, 0.0\]$"),
        (lambda g: g.add_hole(0, np.inf), r"^holes: hole 0 has a non-finite coordinate \[0.0, inf\]$"),
        (lambda g: g.add_region(np.nan, 0, 1), r"^regions: region 0 has a non-finite coordinate \[nan, 0.0\]$"),
        (lambda g: g.add_region(0, 0, np.nan), r"^regions: region 0 has a non-finite attribute nan$"),
        (lambda g: g.add_region(0, 0, 1, max_area=np.nan), r"^regions: region 0 has a non-finite maximum area nan$"),
        (lambda g: g.add_region(0, 0, 1, max_area=np.inf), r"^regions: region 0 has a non-finite maximum area inf$"),
        (lambda g: g.set_point_marker(5, 1), "point index 5 is out of range"),
        (lambda g: g.set_point_marker(0, "x"), "integer"),
        (lambda g: Geometry(tol=-1), "tol"),
        (lambda g: Geometry(tol=np.nan), "tol"),
        (lambda g: Geometry(atol=-1e-3), "atol"),
    ],
)
def test_bad_input_errors(call, match):
    g = Geometry()
    g.add_point(0, 0)
    with pytest.raises(InvalidInputError, match=match):
        call(g)


# --------------------------------------------------------------------------
# Views, repr, copy, equality
# --------------------------------------------------------------------------


def test_views_are_read_only_and_typed():
    g = _rich_geometry()
    for name, shape1, dtype in [("points", 2, np.float64), ("point_markers", None, np.int64),
                                ("point_attributes", 2, np.float64), ("segments", 2, np.int64),
                                ("segment_markers", None, np.int64), ("holes", 2, np.float64),
                                ("regions", 4, np.float64)]:
        arr = getattr(g, name)
        assert arr.dtype == dtype, name
        assert (arr.ndim == 1) if shape1 is None else (arr.shape[1] == shape1), name
        with pytest.raises(ValueError):
            arr[...] = 0
    empty = Geometry()
    assert empty.points.shape == (0, 2)
    assert empty.point_attributes.shape == (0, 0)
    assert empty.segments.shape == (0, 2)
    assert empty.regions.shape == (0, 4)


def test_repr_bbox_copy_eq():
    g = _rich_geometry()
    assert repr(g) == "Geometry(points=17, segments=16, holes=1, regions=2, point_attributes=2)"
    assert g.bounding_box() == (0.0, 0.0, 4.0, 3.0)
    h = g.copy()
    assert h == g and h is not g
    h.add_point(10, 10)
    h.add_hole(1, 1)
    assert h != g
    assert g.points.shape == (17, 2) and g.holes.shape == (1, 2)
    assert h.add_point(10, 10) == 17  # the copy merges like the original
    assert (g == "not a geometry") is False
    with pytest.raises(InvalidInputError, match="empty"):
        Geometry().bounding_box()


def test_cached_views_follow_changes():
    g = Geometry()
    g.add_point(0, 0)
    first = g.points
    assert g.points is first
    g.add_point(1, 1)
    assert g.points.shape == (2, 2)


def test_to_dict_int32_overflow():
    g = Geometry()
    g.add_point(0, 0, marker=2**40)
    with pytest.raises(InvalidInputError, match="do not fit in 32-bit integers"):
        g.to_dict()


# --------------------------------------------------------------------------
# shapely
# --------------------------------------------------------------------------


def _holes_inside_rings(g, geom, rings):
    from shapely.geometry import Point, Polygon

    assert g.holes.shape == (len(rings), 2)
    for ring, (x, y) in zip(rings, g.holes.tolist()):
        p = Point(x, y)
        assert Polygon(ring).contains(p)  # strictly inside the interior ring
        assert not geom.intersects(p)  # and outside the domain (not even on its boundary)


def test_from_shapely_polygon_with_holes():
    shapely = pytest.importorskip("shapely")
    from shapely.geometry import Point, Polygon

    outer = [(0, 0), (10, 0), (10, 6), (0, 6)]
    hole1 = [(1, 1), (3, 1), (3, 3), (1, 3)]
    hole2 = [(5, 1), (6, 4), (8, 1), (7, 1), (6, 3), (6, 1)]  # concave, W-shaped
    geom = Polygon(outer, [hole1, hole2])
    assert geom.is_valid
    g = Geometry.from_shapely(geom, region=2, hole_region=7)
    assert g.points.shape == (4 + 4 + 6, 2)
    assert g.segments.shape == (14, 2)
    np.testing.assert_array_equal(g.segment_markers, [2] * 4 + [7] * 10)
    _holes_inside_rings(g, geom, geom.interiors)
    assert g.regions.shape == (1, 4)
    x, y, number, area = g.regions[0]
    assert geom.contains(Point(x, y)) and number == 1 and area == -1
    # Every ring is a closed chain of the segments.
    np.testing.assert_array_equal(g.points[:4], outer)
    assert shapely.__version__


def test_from_shapely_default_hole_region_and_z():
    pytest.importorskip("shapely")
    from shapely.geometry import Polygon

    geom = Polygon([(0, 0, 5), (4, 0, 5), (4, 4, 5), (0, 4, 5)],
                   [[(1, 1, 5), (2, 1, 5), (2, 2, 5), (1, 2, 5)]])
    g = Geometry.from_shapely(geom, region=3)
    assert (g.segment_markers == 3).all()
    assert g.points.shape == (8, 2)
    _holes_inside_rings(g, geom, geom.interiors)


def test_from_shapely_multipolygon_with_island_in_hole():
    pytest.importorskip("shapely")
    from shapely.geometry import MultiPolygon, Point, Polygon

    frame = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(2, 2), (8, 2), (8, 8), (2, 8)]])
    island = Polygon([(3, 3), (7, 3), (7, 7), (3, 7)])  # fills the middle of the hole
    other = Polygon([(12, 0), (14, 0), (13, 2)])
    geom = MultiPolygon([frame, island, other])
    assert geom.is_valid
    g = Geometry.from_shapely(geom)
    assert g.points.shape == (4 + 4 + 4 + 3, 2)
    assert g.segments.shape == (15, 2)
    _holes_inside_rings(g, geom, frame.interiors)
    assert not island.intersects(Point(*g.holes[0]))
    assert g.regions.shape == (3, 4)
    for part, (x, y, number, area) in zip(geom.geoms, g.regions.tolist()):
        assert part.contains(Point(x, y))
    np.testing.assert_array_equal(g.regions[:, 2], [1, 2, 3])
    np.testing.assert_array_equal(g.regions[:, 3], [-1, -1, -1])


def test_from_shapely_hole_touching_the_exterior():
    pytest.importorskip("shapely")
    from shapely.geometry import Polygon

    geom = Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(0, 0), (2, 1), (1, 2)]])
    assert geom.is_valid
    g = Geometry.from_shapely(geom)
    assert g.points.shape == (6, 2)  # the touching vertex is shared
    _holes_inside_rings(g, geom, geom.interiors)


def test_from_shapely_round_trip_through_dict():
    pytest.importorskip("shapely")
    from shapely.geometry import Point

    geom = Point(0, 0).buffer(1.0, 16).difference(Point(0.3, 0).buffer(0.2, 8))
    g = Geometry.from_shapely(geom)
    assert Geometry.from_dict(g.to_dict()) == g
    _holes_inside_rings(g, geom, geom.interiors)


def test_from_shapely_bad_input():
    pytest.importorskip("shapely")
    from shapely.geometry import LineString, Polygon

    with pytest.raises(InvalidInputError, match="Polygon or MultiPolygon, got LineString"):
        Geometry.from_shapely(LineString([(0, 0), (1, 1)]))
    with pytest.raises(InvalidInputError, match="Polygon or MultiPolygon"):
        Geometry.from_shapely([(0, 0), (1, 0), (0, 1)])
    with pytest.raises(InvalidInputError, match="empty"):
        Geometry.from_shapely(Polygon())
    bowtie = Polygon([(0, 0), (2, 2), (2, 0), (0, 2)])
    with pytest.warns(GeometryWarning, match="not valid"):
        Geometry.from_shapely(bowtie)


def test_from_shapely_without_shapely(monkeypatch):
    monkeypatch.setitem(sys.modules, "shapely", None)
    monkeypatch.setitem(sys.modules, "shapely.geometry", None)
    monkeypatch.setitem(sys.modules, "shapely.validation", None)
    with pytest.raises(ImportError, match=r"pip install delmesh\[shapely\]"):
        Geometry.from_shapely(object())


def test_warnings_point_at_the_callers_line():
    g = Geometry()
    g.add_rectangle(0, 0, 1, 1)
    with pytest.warns(GeometryWarning) as record:
        g.add_rectangle(1, 0, 2, 1)
    assert record[0].filename == __file__
    with pytest.warns(GeometryWarning) as record:
        g.add_segment(0, 0)
    assert record[0].filename == __file__


def test_merge_tolerance_and_identity_index_map():
    assert Geometry().merge_tolerance == 0.0
    assert Geometry(atol=0.5).merge_tolerance == 0.5
    g = _rich_geometry()
    assert g.merge_tolerance == pytest.approx(4e-12)
    np.testing.assert_array_equal(g.index_map, np.arange(g.points.shape[0]))
