"""Tests of delmesh.io.triangle_files: Triangle's .node/.ele/.poly/.area/.edge/.neigh/.v.* files."""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from delmesh.errors import InvalidInputError, TriangleFileError
from delmesh.io import triangle_files as tf
from delmesh.io.triangle_files import (
    EdgeData,
    EleData,
    NodeData,
    PolyData,
    VoronoiData,
    output_stem,
    parse_ele,
    parse_node,
    parse_poly,
    read_area,
    read_edge,
    read_ele,
    read_neigh,
    read_node,
    read_poly,
    read_voronoi,
    write_area,
    write_edge,
    write_ele,
    write_neigh,
    write_node,
    write_poly,
    write_voronoi,
)

DATA = Path(__file__).parent / "data"

triangle = pytest.importorskip("triangle")


@contextlib.contextmanager
def reading(fast: bool):
    """Run the readers with (fast=True) or without their numpy fast path."""
    saved = tf._FAST
    tf._FAST = fast
    try:
        yield
    finally:
        tf._FAST = saved


@pytest.fixture(params=["fast", "careful"])
def mode(request):
    """Parametrises a test over both reading paths; they must agree exactly."""
    with reading(request.param == "fast"):
        yield request.param


def same_floats(a, b) -> bool:
    """Bit-for-bit equality of float64 arrays (tells -0.0 from 0.0)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def header_numbers(path: Path) -> list[int]:
    """The first data line of a file, as integers (test helper, independent of the reader)."""
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].split()
        if line:
            return [int(t) for t in line]
    raise AssertionError("no header")


def data_lines(path: Path) -> list[list[str]]:
    out = []
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].split()
        if line:
            out.append(line)
    return out


# --------------------------------------------------------------------------
# Sample files
# --------------------------------------------------------------------------

NODE_SAMPLES = ["spiral", "dots", "diamond_02_00009", "ell", "bbox.1"]
POLY_SAMPLES = ["A", "face", "box", "double_hex", "square_circle_hole"]


@pytest.mark.parametrize("name", NODE_SAMPLES)
def test_sample_node_files(name, mode):
    path = DATA / f"{name}.node"
    n, dim, na, nb = header_numbers(path)
    data = read_node(path)
    assert isinstance(data, NodeData)
    assert data.points.shape == (n, 2) and data.points.dtype == np.float64
    assert data.attributes.shape == (n, na) and data.attributes.dtype == np.float64
    if nb:
        assert data.markers.shape == (n,) and data.markers.dtype == np.int32
    else:
        assert data.markers is None
    assert data.first_index == 1
    # Same result from str path and from text.
    again = read_node(str(path))
    assert same_floats(again.points, data.points)
    text = parse_node(path.read_text(), path.name)
    assert same_floats(text.points, data.points)

    ref = triangle.load(str(DATA), name)
    assert same_floats(data.points, ref["vertices"])
    if nb:
        np.testing.assert_array_equal(data.markers, ref["vertex_markers"][:, 0])


def test_sample_node_values():
    data = read_node(DATA / "spiral.node")
    assert data.points[1].tolist() == [-0.416, 0.909]
    data = read_node(DATA / "bbox.1.node")
    assert data.markers.tolist()[:4] == [5, 5, 1, 33]


@pytest.mark.parametrize("name", POLY_SAMPLES)
def test_sample_poly_files(name, mode):
    path = DATA / f"{name}.poly"
    n, dim, na, nb = header_numbers(path)
    data = read_poly(path)
    assert isinstance(data, PolyData)
    assert data.points.shape == (n, 2)
    assert data.point_attributes.shape == (n, na)
    assert (data.point_markers is not None) == bool(nb)
    assert data.segments.dtype == np.int32
    assert data.segments.min() >= 0 and data.segments.max() < n
    assert data.first_index == 1
    assert data.regions.shape == (0, 4)

    # Counts against the section headers, found by walking the data lines.
    rows = data_lines(path)
    k = int(rows[1 + n][0])
    assert data.segments.shape == (k, 2)
    h = int(rows[2 + n + k][0])
    assert data.holes.shape == (h, 2)
    assert len(rows) == 3 + n + k + h

    ref = triangle.load(str(DATA), name)
    assert same_floats(data.points, ref["vertices"])
    np.testing.assert_array_equal(data.segments, ref["segments"])
    assert same_floats(data.holes, ref["holes"])
    if na:
        assert same_floats(data.point_attributes, ref["vertex_attributes"])
    if nb:
        np.testing.assert_array_equal(data.point_markers, ref["vertex_markers"][:, 0])
    if "segment_markers" in ref:
        np.testing.assert_array_equal(data.segment_markers, ref["segment_markers"][:, 0])
    else:
        assert data.segment_markers is None


def test_sample_box_poly_details():
    data = read_poly(DATA / "box.poly")
    assert data.point_markers.tolist() == [0, 0, 0, 33, 0, 0, 0, 0]
    assert data.segments.tolist() == [[0, 1], [4, 6], [6, 7], [7, 5], [5, 4]]
    assert data.segment_markers.tolist() == [5, 0, 0, 10, 0]
    assert data.holes.tolist() == [[1.5, 1.5]]


@pytest.mark.parametrize("name", ["ell", "bbox.1"])
def test_sample_ele_files(name, mode):
    path = DATA / f"{name}.ele"
    m, corners, na = header_numbers(path)
    nodes = read_node(DATA / f"{name}.node")
    data = read_ele(path)
    assert isinstance(data, EleData)
    assert data.triangles.shape == (m, corners) and data.triangles.dtype == np.int32
    assert data.attributes.shape == (m, na)
    assert data.first_index == 1
    given_base = read_ele(path, first_index=nodes.first_index, num_points=len(nodes.points))
    np.testing.assert_array_equal(given_base.triangles, data.triangles)
    ref = triangle.load(str(DATA), name)
    np.testing.assert_array_equal(data.triangles, ref["triangles"])


def test_sample_area_file(mode):
    areas = read_area(DATA / "bbox.1.area")
    (m,) = header_numbers(DATA / "bbox.1.area")
    assert areas.shape == (m,) and areas.dtype == np.float64
    ref = triangle.load(str(DATA), "bbox.1")
    assert same_floats(areas, ref["triangle_max_area"][:, 0])
    assert areas[2] == 0.02 and (areas[[0, 1, 3]] == -1).all()


# --------------------------------------------------------------------------
# Round trips through files
# --------------------------------------------------------------------------

rng = np.random.default_rng(20240611)


def random_points(n):
    pts = rng.normal(size=(n, 2)) * 10.0 ** rng.integers(-300, 300, size=(n, 2))
    if n:
        pts[0] = [-0.0, 5e-324]
    return pts


@pytest.mark.parametrize("base", [0, 1])
@pytest.mark.parametrize("na", [0, 2])
@pytest.mark.parametrize("with_markers", [False, True])
def test_node_round_trip(tmp_path, base, na, with_markers, mode):
    n = 17
    pts = random_points(n)
    attrs = rng.normal(size=(n, na)) if na else None
    markers = rng.integers(-5, 2**31 - 1, size=n, dtype=np.int64) if with_markers else None
    path = tmp_path / "r.node"
    write_node(path, pts, attrs, markers, first_index=base)
    back = read_node(path)
    assert back.first_index == base
    assert same_floats(back.points, pts)
    assert same_floats(back.attributes, attrs if na else np.empty((n, 0)))
    if with_markers:
        np.testing.assert_array_equal(back.markers, markers)
        assert back.markers.dtype == np.int32
    else:
        assert back.markers is None
    # and PyPI triangle agrees on what was written
    ref = triangle.load(str(tmp_path), "r")
    assert same_floats(ref["vertices"], pts)


@pytest.mark.parametrize("base", [0, 1])
@pytest.mark.parametrize("corners", [3, 6])
@pytest.mark.parametrize("na", [0, 1])
def test_ele_round_trip(tmp_path, base, corners, na, mode):
    m = 11
    tris = rng.integers(0, 40, size=(m, corners)).astype(np.int32)
    attrs = rng.normal(size=(m, na)) if na else None
    path = tmp_path / "r.ele"
    write_ele(path, tris, attrs, first_index=base)
    back = read_ele(path)
    assert back.first_index == base
    np.testing.assert_array_equal(back.triangles, tris)
    assert back.triangles.dtype == np.int32
    assert same_floats(back.attributes, attrs if na else np.empty((m, 0)))
    given = read_ele(path, first_index=base, num_points=40)
    np.testing.assert_array_equal(given.triangles, tris)


@pytest.mark.parametrize("base", [0, 1])
@pytest.mark.parametrize("full", [False, True])
def test_poly_round_trip(tmp_path, base, full, mode):
    n = 9
    pts = random_points(n)
    seg = np.array([[i, (i + 1) % n] for i in range(n)], dtype=np.int32)
    kwargs = {}
    if full:
        kwargs = dict(
            segment_markers=np.arange(n, dtype=np.int32) - 3,
            holes=rng.normal(size=(2, 2)),
            regions=np.array([[0.5, 0.5, 7.0, 0.25], [1.0, -2.0, -3.5, -1.0]]),
            point_markers=np.arange(n) % 3,
            point_attributes=rng.normal(size=(n, 3)),
        )
    path = tmp_path / "r.poly"
    write_poly(path, seg, points=pts, first_index=base, **kwargs)
    back = read_poly(path)
    assert back.first_index == base
    assert same_floats(back.points, pts)
    np.testing.assert_array_equal(back.segments, seg)
    if full:
        np.testing.assert_array_equal(back.segment_markers, kwargs["segment_markers"])
        assert same_floats(back.holes, kwargs["holes"])
        assert same_floats(back.regions, kwargs["regions"])
        np.testing.assert_array_equal(back.point_markers, kwargs["point_markers"])
        assert same_floats(back.point_attributes, kwargs["point_attributes"])
    else:
        assert back.segment_markers is None and back.point_markers is None
        assert back.holes.shape == (0, 2) and back.regions.shape == (0, 4)
        assert back.point_attributes.shape == (n, 0)
    ref = triangle.load(str(tmp_path), "r")
    np.testing.assert_array_equal(ref["segments"], seg)


@pytest.mark.parametrize("base", [0, 1])
def test_poly_without_points_uses_node_beside_it(tmp_path, base, mode):
    pts = random_points(5)
    markers = np.array([1, 0, 2, 0, 1])
    write_node(tmp_path / "m.1.node", pts, markers=markers, first_index=base)
    seg = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 0]])
    write_poly(tmp_path / "m.1.poly", seg, segment_markers=[1, 1, 2, 2, 3], first_index=base)
    text = (tmp_path / "m.1.poly").read_text()
    assert text.split()[0] == "0"
    back = read_poly(tmp_path / "m.1.poly")
    assert back.first_index == base
    assert same_floats(back.points, pts)
    np.testing.assert_array_equal(back.point_markers, markers)
    np.testing.assert_array_equal(back.segments, seg)
    # The string variant needs the nodes handed to it.
    nodes = read_node(tmp_path / "m.1.node")
    assert np.array_equal(parse_poly(text, "m.1.poly", nodes=nodes).segments, seg)
    with pytest.raises(TriangleFileError, match=r"m\.1\.poly, line 1: .*separate \.node"):
        parse_poly(text, "m.1.poly")


def test_poly_without_points_missing_node_file(tmp_path):
    path = tmp_path / "lonely.poly"
    path.write_text("# vertices elsewhere\n0 2 0 1\n1 0\n1 1 2\n0\n")
    with pytest.raises(TriangleFileError) as info:
        read_poly(path)
    message = str(info.value)
    assert "lonely.poly" in message and "line 2" in message
    assert "lonely.node" in message and "does not exist" in message
    assert info.value.line == 2


@pytest.mark.parametrize("base", [0, 1])
@pytest.mark.parametrize("with_markers", [False, True])
def test_edge_round_trip(tmp_path, base, with_markers, mode):
    edges = rng.integers(0, 30, size=(13, 2))
    markers = rng.integers(-3, 3, size=13) if with_markers else None
    path = tmp_path / "r.edge"
    write_edge(path, edges, markers, first_index=base)
    back = read_edge(path)
    assert isinstance(back, EdgeData)
    assert back.first_index == base
    np.testing.assert_array_equal(back.edges, edges)
    assert back.edges.dtype == np.int32
    if with_markers:
        np.testing.assert_array_equal(back.markers, markers)
    else:
        assert back.markers is None


@pytest.mark.parametrize("base", [0, 1])
def test_neigh_round_trip(tmp_path, base, mode):
    m = 10
    neigh = rng.integers(-1, m, size=(m, 3))
    neigh[0] = [-1, -1, -1]
    neigh[1] = [0, m - 1, -1]
    path = tmp_path / "r.neigh"
    write_neigh(path, neigh, first_index=base)
    lines = path.read_text().splitlines()
    assert lines[0].split() == [str(m), "3"]
    assert lines[1].split() == [str(base), "-1", "-1", "-1"]
    back = read_neigh(path)
    np.testing.assert_array_equal(back, neigh)
    assert back.dtype == np.int32
    np.testing.assert_array_equal(read_neigh(path, first_index=base), neigh)


@pytest.mark.parametrize("base", [0, 1])
def test_area_round_trip(tmp_path, base, mode):
    areas = np.array([0.5, -1.0, 0.0, 1e-300, 3.0000000000000004, -0.0])
    path = tmp_path / "r.area"
    write_area(path, areas, first_index=base)
    assert path.read_text().splitlines()[1].split()[0] == str(base)
    assert same_floats(read_area(path), areas)


@pytest.mark.parametrize("base", [0, 1])
@pytest.mark.parametrize("na", [0, 1])
def test_voronoi_round_trip(tmp_path, base, na, mode):
    verts = random_points(6)
    edges = np.array([[0, 1], [1, 2], [2, -1], [3, 4], [5, -1], [4, 5]])
    dirs = np.zeros((6, 2))
    dirs[2] = [0.25, -1.5]
    dirs[4] = [-0.0, 2.0]
    attrs = rng.normal(size=(6, na)) if na else None
    stem = tmp_path / "dots.1"
    write_voronoi(stem, verts, edges, dirs, first_index=base, attributes=attrs)
    edge_lines = (tmp_path / "dots.1.v.edge").read_text().splitlines()
    assert edge_lines[0].split() == ["6", "0"]
    assert edge_lines[3].split()[:3] == [str(2 + base), str(2 + base), "-1"]
    back = read_voronoi(stem)
    assert isinstance(back, VoronoiData)
    assert back.first_index == base
    assert same_floats(back.vertices, verts)
    np.testing.assert_array_equal(back.edges, edges)
    assert same_floats(back.ray_directions, dirs)
    assert back.vertex_attributes.shape == (6, na)
    v, e, d = read_voronoi(str(stem))
    assert same_floats(v, verts) and np.array_equal(e, edges) and same_floats(d, dirs)
    # .v.node is an ordinary .node file
    assert same_floats(read_node(tmp_path / "dots.1.v.node").points, verts)


def test_writer_output_layout(tmp_path):
    path = tmp_path / "t.node"
    write_node(path, [[0.1, 2.0]], markers=[3], command="-pq box")
    lines = path.read_text().splitlines()
    assert lines[0].split() == ["1", "2", "0", "1"]
    assert lines[1].split() == ["1", "0.10000000000000001", "2", "3"]
    assert lines[2] == "# Generated by delmesh -pq box"
    write_ele(tmp_path / "t.ele", [[0, 1, 2]], first_index=0)
    assert (tmp_path / "t.ele").read_text().split() == ["1", "3", "0", "0", "0", "1", "2"]
    write_poly(tmp_path / "t.poly", [[0, 1]], holes=[[0.5, 0.5]])
    assert (tmp_path / "t.poly").read_text().split() == (
        "0 2 0 0 1 0 1 1 2 1 1 0.5 0.5".split()
    )


def test_write_poly_region_without_area(tmp_path):
    path = tmp_path / "reg.poly"
    write_poly(path, [[0, 1], [1, 2], [2, 0]], points=[[0, 0], [1, 0], [0, 1]],
               regions=[[0.2, 0.2, 4.0, -1.0], [0.1, 0.1, 5.0, 0.5]])
    back = read_poly(path)
    assert back.regions.tolist() == [[0.2, 0.2, 4.0, -1.0], [0.1, 0.1, 5.0, 0.5]]
    # a NaN bound is bad input, as everywhere (delmesh.inputs.regions): nothing is written
    with pytest.raises(InvalidInputError, match="regions: region 0 has a non-finite maximum area nan"):
        write_poly(tmp_path / "nan.poly", [[0, 1]], points=[[0, 0], [1, 0]], regions=[[0.2, 0.2, 4.0, np.nan]])
    assert not (tmp_path / "nan.poly").exists()
    write_poly(path, [[0, 1], [1, 2], [2, 0]], points=[[0, 0], [1, 0], [0, 1]],
               regions=[[0.2, 0.2, 4.0]])
    assert read_poly(path).regions.tolist() == [[0.2, 0.2, 4.0, -1.0]]


# --------------------------------------------------------------------------
# Round trips through text, property-based
# --------------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@st.composite
def node_sets(draw):
    n = draw(st.integers(0, 12))
    na = draw(st.integers(0, 3))
    pts = draw(hnp.arrays(np.float64, (n, 2), elements=finite))
    attrs = draw(hnp.arrays(np.float64, (n, na), elements=finite))
    markers = draw(st.none() | hnp.arrays(np.int32, (n,)))
    base = draw(st.sampled_from([0, 1]))
    return pts, attrs, markers, base


@pytest.mark.parametrize("fast", [True, False])
@settings(max_examples=60, deadline=None)
@given(node_sets())
def test_node_text_round_trip_property(fast, case):
    pts, attrs, markers, base = case
    text = tf.format_node(pts, attrs, markers, base)
    with reading(fast):
        back = parse_node(text, "p.node")
    assert same_floats(back.points, pts)
    assert same_floats(back.attributes, attrs)
    if markers is None:
        assert back.markers is None
    else:
        np.testing.assert_array_equal(back.markers, markers)
    if len(pts):
        assert back.first_index == base


@pytest.mark.parametrize("fast", [True, False])
@settings(max_examples=60, deadline=None)
@given(node_sets(), st.data())
def test_poly_text_round_trip_property(fast, case, data):
    pts, attrs, markers, base = case
    n = len(pts)
    k = data.draw(st.integers(0, 8)) if n else 0
    seg = data.draw(hnp.arrays(np.int32, (k, 2), elements=st.integers(0, max(n - 1, 0))))
    smarks = data.draw(st.none() | hnp.arrays(np.int32, (k,)))
    holes = data.draw(hnp.arrays(np.float64, (data.draw(st.integers(0, 3)), 2), elements=finite))
    regions = data.draw(hnp.arrays(np.float64, (data.draw(st.integers(0, 3)), 4), elements=finite))
    text = tf.format_poly(seg, smarks, holes, regions, pts if n else np.empty((0, 2)), base,
                          markers, point_attributes=attrs)
    with reading(fast):
        if n == 0:
            back = parse_poly(text, "p.poly", nodes=NodeData(pts, attrs, markers, base))
        else:
            back = parse_poly(text, "p.poly")
    assert same_floats(back.points, pts)
    np.testing.assert_array_equal(back.segments, seg)
    assert same_floats(back.holes, holes)
    assert same_floats(back.regions, regions)
    if smarks is None:
        assert back.segment_markers is None
    else:
        np.testing.assert_array_equal(back.segment_markers, smarks)


@pytest.mark.parametrize("fast", [True, False])
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10), st.sampled_from([3, 6]), st.integers(0, 2), st.sampled_from([0, 1]), st.data())
def test_ele_text_round_trip_property(fast, m, corners, na, base, data):
    tris = data.draw(hnp.arrays(np.int32, (m, corners), elements=st.integers(0, 2**31 - 3)))
    attrs = data.draw(hnp.arrays(np.float64, (m, na), elements=finite))
    with reading(fast):
        back = parse_ele(tf.format_ele(tris, attrs, base), "p.ele", base)
    np.testing.assert_array_equal(back.triangles, tris)
    assert same_floats(back.attributes, attrs)


# --------------------------------------------------------------------------
# Comments, blank lines, line endings
# --------------------------------------------------------------------------


def test_comments_blank_lines_and_crlf(mode):
    text = (
        "# leading comment\r\n"
        "\r\n"
        "  3 2 1 1   # header with a comment\r\n"
        "#\r\n"
        "0 1.5 -2 9 7\r\n"
        "\t1 1e3 .5 -1 0 # trailing\r\n"
        "\r\n"
        "2 -0 +4. 0 -3\r\n"
        "# the end"
    )
    data = parse_node(text, "c.node")
    assert data.first_index == 0
    assert data.points.tolist() == [[1.5, -2.0], [1000.0, 0.5], [0.0, 4.0]]
    assert data.attributes[:, 0].tolist() == [9.0, -1.0, 0.0]
    assert data.markers.tolist() == [7, 0, -3]


def test_short_headers_use_defaults():
    data = parse_node("2\n1 0 0\n2 1 1\n", "h.node")
    assert data.points.shape == (2, 2) and data.markers is None
    ele = parse_ele("1\n1 1 2 3\n", "h.ele")
    assert ele.triangles.tolist() == [[0, 1, 2]] and ele.attributes.shape == (1, 0)


def test_poly_holes_and_regions_sections_are_optional(mode):
    base = "3 2 0 0\n1 0 0\n2 1 0\n3 0 1\n3 0\n1 1 2\n2 2 3\n3 3 1\n"
    data = parse_poly(base, "o.poly")
    assert data.holes.shape == (0, 2) and data.regions.shape == (0, 4)
    data = parse_poly(base + "0\n", "o.poly")
    assert data.holes.shape == (0, 2) and data.regions.shape == (0, 4)
    data = parse_poly(base + "0\n2\n1 0.2 0.2 3 0.1\n2 0.3 0.3 5\n", "o.poly")
    # A single value after x y is both the attribute and the area bound.
    assert data.regions.tolist() == [[0.2, 0.2, 3.0, 0.1], [0.3, 0.3, 5.0, 5.0]]


def test_ele_base_inference_and_override(mode):
    text = "2 3 0\n0 0 1 2\n1 2 1 3\n"
    assert parse_ele(text, "z.ele").triangles.tolist() == [[0, 1, 2], [2, 1, 3]]
    assert parse_ele(text, "z.ele").first_index == 0
    # elements numbered from 0, but the .node numbers its vertices from 1
    ele = parse_ele("1 3 0\n0 1 2 3\n", "z.ele", first_index=1)
    assert ele.triangles.tolist() == [[0, 1, 2]] and ele.first_index == 1


def test_missing_file_is_a_triangle_file_error(tmp_path):
    with pytest.raises(TriangleFileError, match="nothing.node"):
        read_node(tmp_path / "nothing.node")


# --------------------------------------------------------------------------
# Malformed files
# --------------------------------------------------------------------------

NODE_OK = "4 2 0 1\n1 0 0 1\n2 1 0 1\n3 1 1 0\n4 0 1 1\n"

MALFORMED = [
    # (file name, content, reader, expected line, expected text)
    ("short.node", "3 2 0 0\n1 0 0\n2 1\n3 1 1\n", "node", 3, "expected 3 numbers, got 2"),
    ("long.node", "2 2 0 0\n1 0 0\n2 1 1 5\n", "node", 3, "expected 3 numbers, got 4"),
    ("word.node", "2 2 0 0\n1 0 0\n# c\n2 abc 1\n", "node", 4, "not a number: 'abc'"),
    ("nan.node", "2 2 0 0\n1 0 0\n2 nan 1\n", "node", 3, "not finite: 'nan'"),
    ("inf.node", "2 2 0 0\n1 0 -inf\n2 0 1\n", "node", 2, "not finite: '-inf'"),
    ("infattr.node", "1 2 1 0\n1 0 0 Infinity\n", "node", 2, "not finite"),
    ("ends.node", "5 2 0 0\n1 0 0\n2 1 0\n3 1 1\n\n# nothing more\n", "node", 6,
     "file ends after 3 of 5 vertices"),
    ("negative.node", "-2 2 0 0\n", "node", 1, "negative vertex count: -2"),
    ("negattr.node", "\n1 2 -1 0\n1 0 0\n", "node", 2, "negative attribute count: -1"),
    ("dim.node", "1 3 0 0\n1 0 0 0\n", "node", 1, "dimension must be 2, got 3"),
    ("marker2.node", "1 2 0 2\n1 0 0 0\n", "node", 1, "must be 0 or 1, got 2"),
    ("dup.node", "3 2 0 0\n1 0 0\n2 1 0\n2 1 1\n", "node", 4, "duplicate vertex number 2"),
    ("gap.node", "3 2 0 0\n1 0 0\n2 1 0\n4 1 1\n", "node", 4,
     "vertex number 4 is not consecutive (expected 3)"),
    ("start.node", "2 2 0 0\n5 0 0\n6 1 0\n", "node", 2, "numbered 0 or 1, got 5"),
    ("extra.node", "1 2 0 0\n1 0 0\n2 1 1\n", "node", 3, "unexpected data"),
    ("empty.node", "# only a comment\n\n", "node", 2, "header line is missing"),
    ("floatmark.node", "1 2 0 1\n1 0 0 1.5\n", "node", 2, "must be an integer, got '1.5'"),
    ("floatcount.node", "2.5 2 0 0\n", "node", 1, "must be an integer"),
    ("underscore.node", "1 2 0 0\n1 1_0 0\n", "node", 2, "not a number: '1_0'"),
    ("bighead.node", "1 2 0 0 0\n1 0 0\n", "node", 1, "at most 4 numbers"),
    ("range.poly", "5 2 0 0\n1 0 0\n2 1 0\n3 1 1\n4 0 1\n5 2 2\n2 0\n1 1 2\n2 3 7\n", "poly", 9,
     "vertex index 7 out of range 1..5"),
    ("zero.poly", NODE_OK + "1 0\n1 0 1\n", "poly", 7, "vertex index 0 out of range 1..4"),
    ("segshort.poly", NODE_OK + "2 1\n1 1 2 0\n2 2 3\n", "poly", 8, "expected 4 numbers, got 3"),
    ("noseg.poly", NODE_OK + "# nothing\n", "poly", 6, "segment header"),
    ("segends.poly", NODE_OK + "3 0\n1 1 2\n", "poly", 7, "file ends after 1 of 3 segments"),
    ("holenan.poly", NODE_OK + "1 0\n1 1 2\n1\n1 NaN 0.5\n", "poly", 9, "not finite: 'NaN'"),
    ("holeends.poly", NODE_OK + "0 0\n2\n1 0.5 0.5\n", "poly", 8, "file ends after 1 of 2 holes"),
    ("holecount.poly", NODE_OK + "0 0\n1 2\n", "poly", 7, "expected 1 number, got 2"),
    ("regshort.poly", NODE_OK + "0 0\n0\n1\n1 0.5 0.5\n", "poly", 9, "expected 4 or 5 numbers, got 3"),
    ("regdup.poly", NODE_OK + "0 0\n0\n2\n1 0.5 0.5 1 1\n1 0.5 0.5 1\n", "poly", 10,
     "duplicate region number 1"),
    ("regneg.poly", NODE_OK + "0 0\n0\n-1\n", "poly", 8, "negative region count"),
    ("trailing.poly", NODE_OK + "0 0\n0\n0\n7\n", "poly", 9, "unexpected data"),
    ("ele_short.ele", "2 3 0\n1 1 2 3\n2 1 2\n", "ele", 3, "expected 4 numbers, got 3"),
    ("ele_corners.ele", "1 4 0\n1 1 2 3 4\n", "ele", 1, "must be 3 or 6, got 4"),
    ("ele_range.ele", "2 3 0\n1 1 2 3\n2 1 2 0\n", "ele", 3, "vertex index 0 out of range 1.."),
    ("ele_ends.ele", "3 3 0\n1 1 2 3\n", "ele", 2, "file ends after 1 of 3 triangles"),
    ("ele_attr.ele", "1 3 1\n1 1 2 3 inf\n", "ele", 2, "not finite"),
    ("ele_neg.ele", "1 3 0\n1 1 -2 3\n", "ele", 2, "vertex index -2 out of range"),
    ("ele_num.ele", "2 3 0\n1 1 2 3\n3 1 2 3\n", "ele", 3, "not consecutive (expected 2)"),
    ("bad.area", "2\n1 0.5\n2 x\n", "area", 3, "not a number: 'x'"),
    ("ends.area", "3\n1 0.5\n", "area", 2, "file ends after 1 of 3 triangles"),
    ("nan.area", "1\n1 nan\n", "area", 2, "not finite"),
    ("bad.edge", "2 1\n1 1 2 0\n2 1 2\n", "edge", 3, "expected 4 numbers, got 3"),
    ("ray.edge", "1 0\n1 1 -1\n", "edge", 2, "vertex index -1 out of range"),
    ("bad.neigh", "2 3\n1 -1 2 -1\n2 1 3 -1\n", "neigh", 3, "neighbour index 3 out of range 1..2"),
    ("zero.neigh", "1 3\n1 0 -1 -1\n", "neigh", 2, "neighbour index 0 out of range 1..1"),
    ("per.neigh", "1 4\n1 -1 -1 -1\n", "neigh", 1, "must be 3, got 4"),
]


def _read(kind, path):
    return {
        "node": read_node,
        "poly": read_poly,
        "ele": read_ele,
        "area": read_area,
        "edge": read_edge,
        "neigh": read_neigh,
    }[kind](path)


@pytest.mark.parametrize(
    "name, content, kind, line, expected", MALFORMED, ids=[m[0] for m in MALFORMED]
)
def test_malformed_files(tmp_path, name, content, kind, line, expected, mode):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(TriangleFileError) as info:
        _read(kind, path)
    message = str(info.value)
    assert name in message
    assert f"line {line}:" in message, message
    assert expected in message, message
    assert info.value.line == line
    assert info.value.path == str(path)


def test_malformed_string_names_the_given_name():
    with pytest.raises(TriangleFileError) as info:
        parse_node("2 2 0 0\n1 0 0\n2 0 oops\n", "mesh.node")
    assert str(info.value).startswith("mesh.node, line 3: ")


def test_edge_range_with_num_points(tmp_path, mode):
    path = tmp_path / "n.edge"
    path.write_text("1 0\n1 1 6\n")
    with pytest.raises(TriangleFileError, match=r"n\.edge, line 2: vertex index 6 out of range 1\.\.5"):
        read_edge(path, num_points=5)
    ele = tmp_path / "n.ele"
    ele.write_text("1 3 0\n0 0 1 5\n")
    with pytest.raises(TriangleFileError, match=r"line 2: vertex index 5 out of range 0\.\.4"):
        read_ele(ele, num_points=5)


def test_malformed_voronoi(tmp_path, mode):
    (tmp_path / "v.v.node").write_text("2 2 0 0\n1 0 0\n2 1 1\n")
    (tmp_path / "v.v.edge").write_text("2 0\n1 1 2\n2 2 3 0.5 0.5\n")
    with pytest.raises(TriangleFileError) as info:
        read_voronoi(tmp_path / "v")
    assert "v.v.edge, line 3" in str(info.value) and "-1" in str(info.value)
    (tmp_path / "v.v.edge").write_text("1 0\n1 1 -1\n")
    with pytest.raises(TriangleFileError, match=r"v\.v\.edge, line 2: .*direction"):
        read_voronoi(tmp_path / "v")
    (tmp_path / "v.v.edge").write_text("1 0\n1 3 1\n")
    with pytest.raises(TriangleFileError, match=r"line 2: vertex index 3 out of range 1\.\.2"):
        read_voronoi(tmp_path / "v")


def test_huge_counts_do_not_allocate(tmp_path, mode):
    path = tmp_path / "huge.node"
    path.write_text("1000000000000 2 0 0\n1 0 0\n")
    with pytest.raises(TriangleFileError, match="file ends after 1 of 1000000000000 vertices"):
        read_node(path)
    path.write_text("1 2 1000000000000 0\n1 0 0\n")
    with pytest.raises(TriangleFileError, match="line 2: expected 1000000000003 numbers, got 3"):
        read_node(path)


@pytest.mark.parametrize("fast", [True, False])
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 12), st.integers(1, 6), st.sampled_from([0, 1]), st.data())
def test_voronoi_text_round_trip_property(fast, e, nv, base, data):
    edges = data.draw(hnp.arrays(np.int64, (e, 2), elements=st.integers(0, nv - 1)))
    rays = data.draw(hnp.arrays(np.bool_, (e,)))
    edges[rays, 1] = -1
    dirs = data.draw(hnp.arrays(np.float64, (e, 2), elements=finite))
    dirs[~rays] = 0.0
    verts = data.draw(hnp.arrays(np.float64, (nv, 2), elements=finite))
    node_text, edge_text = tf.format_voronoi(verts, edges, dirs, base)
    with reading(fast):
        back = tf.parse_voronoi(node_text, edge_text)
    assert same_floats(back.vertices, verts)
    np.testing.assert_array_equal(back.edges, edges)
    assert same_floats(back.ray_directions, dirs)


def test_integral_decimals_are_accepted_as_integers(mode):
    data = parse_node("2.0 2 0 1\n1.0 0 0 3.0\n2 1 1 1e1\n", "d.node")
    assert data.markers.tolist() == [3, 10] and data.first_index == 1
    ele = parse_ele("1 3 0\n1 1.0 2 3e0\n", "d.ele")
    assert ele.triangles.tolist() == [[0, 1, 2]]


def test_overflowing_number_is_rejected(mode):
    with pytest.raises(TriangleFileError, match=r"o\.node, line 3: y coordinate is too large.*1e400"):
        parse_node("2 2 0 0\n1 0 0\n2 0 1e400\n", "o.node")


def test_fast_and_careful_paths_agree_on_sample_files():
    for path in sorted(DATA.iterdir()):
        reader = {".node": read_node, ".poly": read_poly, ".ele": read_ele, ".area": read_area}.get(path.suffix)
        if reader is None:
            continue
        with reading(True):
            fast = reader(path)
        with reading(False):
            careful = reader(path)
        if isinstance(fast, np.ndarray):
            assert same_floats(fast, careful)
            continue
        for field in fast.__dataclass_fields__:
            a, b = getattr(fast, field), getattr(careful, field)
            if isinstance(a, np.ndarray):
                assert a.dtype == b.dtype and a.shape == b.shape, (path, field)
                assert np.array_equal(a, b), (path, field)
            else:
                assert a == b, (path, field)


def test_voronoi_without_rays(tmp_path):
    write_voronoi(tmp_path / "t", [[0.0, 0.0], [1.0, 1.0]], [[0, 1]], None, first_index=0)
    back = read_voronoi(tmp_path / "t")
    assert back.edges.tolist() == [[0, 1]] and back.ray_directions.tolist() == [[0.0, 0.0]]
    assert back.first_index == 0
    with pytest.raises(InvalidInputError):
        write_voronoi(tmp_path / "u", [[0.0, 0.0]], [[0, -1]], None)
    assert not (tmp_path / "u.v.node").exists()


# --------------------------------------------------------------------------
# Writers: validation and atomicity
# --------------------------------------------------------------------------


def test_writers_reject_bad_arrays(tmp_path):
    with pytest.raises(InvalidInputError):
        write_node(tmp_path / "a.node", [[0.0, np.nan]])
    with pytest.raises(InvalidInputError):
        write_node(tmp_path / "a.node", [[0.0, 1.0, 2.0]])
    with pytest.raises(InvalidInputError):
        write_node(tmp_path / "a.node", [[0.0, 1.0]], first_index=2)
    with pytest.raises(InvalidInputError):
        write_ele(tmp_path / "a.ele", [[0, 1, -1]])
    with pytest.raises(InvalidInputError):
        write_poly(tmp_path / "a.poly", [[0, 3]], points=[[0, 0], [1, 1]])
    with pytest.raises(InvalidInputError):
        write_neigh(tmp_path / "a.neigh", [[0, 1, -2]])
    assert list(tmp_path.iterdir()) == []


def test_writes_are_atomic(tmp_path, monkeypatch):
    path = tmp_path / "keep.node"
    write_node(path, [[1.0, 2.0]])
    before = path.read_bytes()

    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(tf.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_node(path, [[3.0, 4.0], [5.0, 6.0]])
    with pytest.raises(KeyboardInterrupt):
        write_voronoi(tmp_path / "vor", [[0.0, 0.0]], np.empty((0, 2), int), np.empty((0, 2)))
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.node"]
    write_node(path, [[3.0, 4.0]])
    assert read_node(path).points.tolist() == [[3.0, 4.0]]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.node"]


def test_writers_accept_str_paths(tmp_path):
    write_area(str(tmp_path / "s.area"), [1.0, -1.0])
    assert read_area(str(tmp_path / "s.area")).tolist() == [1.0, -1.0]


# --------------------------------------------------------------------------
# Output naming
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "given, numbered, plain",
    [
        ("x.node", "x.1", "x"),
        ("x.poly", "x.1", "x"),
        ("x.1.node", "x.2", "x.1"),
        ("x.12.ele", "x.13", "x.12"),
        ("x.9.area", "x.10", "x.9"),
        ("x.1.poly", "x.2", "x.1"),
        ("x", "x.1", "x"),
        ("mesh.3", "mesh.4", "mesh.3"),
        ("x.v1.node", "x.v1.1", "x.v1"),
        ("dir.2/x.node", "dir.2/x.1", "dir.2/x"),
        ("data/box.poly", "data/box.1", "data/box"),
        (".5.node", ".5.1", ".5"),
        ("dir/.5.node", "dir/.6", "dir/.5"),
    ],
)
def test_output_stem(given, numbered, plain):
    assert output_stem(given) == numbered
    assert output_stem(given, iteration_numbers=False) == plain
    assert output_stem(Path(given)) == str(Path(numbered))


def test_clean_files_take_the_fast_path(monkeypatch):
    def careful(*args, **kwargs):
        raise AssertionError("the careful path was used")

    pts = random_points(50)
    text = tf.format_node(pts, rng.normal(size=(50, 2)), np.arange(50), 0, command="test")
    poly = tf.format_poly([[0, 1], [1, 2]], [4, 5], [[0.5, 0.5]], [[1, 2, 3, 4]], pts, 1, np.arange(50))
    ele = tf.format_ele(rng.integers(0, 50, size=(20, 6)), rng.normal(size=(20, 1)))
    node_v, edge_v = tf.format_voronoi(pts, [[0, 1], [2, -1], [3, 4]], [[0, 0], [1.5, 2.5], [0, 0]])
    with reading(True):
        monkeypatch.setattr(tf._Numbering, "check", careful)
        assert same_floats(parse_node(text).points, pts)
        assert same_floats(parse_poly(poly).points, pts)
        assert parse_ele(ele).triangles.shape == (20, 6)
        assert tf.parse_voronoi(node_v, edge_v).edges.tolist() == [[0, 1], [2, -1], [3, 4]]
        assert tf.parse_neigh(tf.format_neigh([[-1, 1, -1], [0, -1, -1]])).tolist() == [[-1, 1, -1], [0, -1, -1]]
        assert tf.parse_edge(tf.format_edge([[0, 1]], [7])).markers.tolist() == [7]
        assert tf.parse_area(tf.format_area([0.5, -1])).tolist() == [0.5, -1]
