"""The ``delmesh`` command, run in-process through ``delmesh.cli.main``.

Every output file is read back with delmesh.io.triangle_files and checked against
geometry computed here with exact rational arithmetic, and against PyPI ``triangle``
(an independent implementation of the same program) on the same vertices.
"""
from __future__ import annotations

import logging
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import triangle as pypi_triangle

from delmesh import cli, commands
from delmesh.cli import main
from delmesh.io import triangle_files as tf
from naive import (check_delaunay_triangulation, circumcenter, close, edge_opposites, edge_set, exact_points,
                   hull_edges, is_unique_delaunay, match_points, orient, tri_set)

DATA = Path(__file__).parent / "data"

# Sample .node files; bbox.1 and ell contain cocircular vertex groups, so more than
# one Delaunay triangulation is valid for them.
SAMPLES = ["spiral", "dots", "diamond_02_00009", "ell", "bbox.1"]
GENERAL_POSITION = ["spiral", "dots", "diamond_02_00009"]


# ---------------------------------------------------------------------------
# running the command
# ---------------------------------------------------------------------------


def copy_input(tmp_path: Path, name: str, as_name: str | None = None) -> Path:
    target = tmp_path / (as_name or name + ".node")
    shutil.copy(DATA / f"{name}.node", target)
    return target


def write_node(tmp_path: Path, name: str, points, first=1, extra: str = "") -> Path:
    lines = [f"{len(points)} 2 0 0"]
    lines += [f"{i + first} {x!r} {y!r}" for i, (x, y) in enumerate(points)]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


def run(tmp_path: Path, *args: str, capsys=None) -> tuple[int, str, str]:
    """Run ``delmesh args`` with tmp_path as working directory; (status, stdout, stderr)."""
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        status = main(list(args))
    finally:
        os.chdir(cwd)
    out, err = capsys.readouterr() if capsys is not None else ("", "")
    assert "Traceback" not in err
    return status, out, err


def listing(tmp_path: Path) -> set[str]:
    return {p.name for p in tmp_path.iterdir()}


def input_data(name: str):
    return tf.read_node(DATA / f"{name}.node")


def pypi(name: str, opts: str = ""):
    nd = input_data(name)
    d = {"vertices": nd.points}
    if nd.markers is not None:
        d["vertex_markers"] = nd.markers.reshape(-1, 1)
    return pypi_triangle.triangulate(d, "Q" + opts)


def read_mesh(stem: Path):
    nd = tf.read_node(f"{stem}.node")
    ele = tf.read_ele(f"{stem}.ele", first_index=nd.first_index, num_points=len(nd.points))
    return nd, ele


def first_item_number(path: Path) -> int:
    """The number of the first item of a Triangle file (its second data line; for a
    .poly without vertices, the first segment line)."""
    rows = [line.split("#")[0].split() for line in path.read_text().splitlines()]
    rows = [r for r in rows if r]
    if path.suffix == ".poly" and rows[0][0] == "0":
        return int(rows[2][0])
    return int(rows[1][0])


# ---------------------------------------------------------------------------
# the default run
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", SAMPLES)
def test_default_run_writes_the_delaunay_triangulation(tmp_path, capsys, name):
    copy_input(tmp_path, name)
    status, out, err = run(tmp_path, f"{name}.node", capsys=capsys)
    assert status == 0, err
    stem = tmp_path / tf.output_stem(f"{name}.node")
    assert listing(tmp_path) == {f"{name}.node", f"{stem.name}.node", f"{stem.name}.ele"}
    nd, ele = read_mesh(stem)
    given = input_data(name)
    assert np.array_equal(nd.points, given.points)
    assert nd.first_index == 1 and ele.first_index == 1
    assert ele.triangles.shape[1] == 3
    ref = pypi(name)
    # Boundary markers: Triangle's rule (hull vertices marked 1 unless already marked).
    assert np.array_equal(nd.markers, ref["vertex_markers"].ravel())
    points = nd.points
    assert len(ele.triangles) == len(ref["triangles"])
    if is_unique_delaunay(points, ref["triangles"]):
        assert tri_set(ele.triangles) == tri_set(ref["triangles"])
    else:
        assert name not in GENERAL_POSITION
    check_delaunay_triangulation(points, ele.triangles)
    assert str(len(ele.triangles)) in out


def test_sample_classification_is_right():
    """The cocircular samples are recognised as such (the branch above is exercised)."""
    for name in SAMPLES:
        pts = input_data(name).points.tolist()
        assert is_unique_delaunay(pts, pypi(name)["triangles"]) == (name in GENERAL_POSITION)


def test_iteration_number_is_incremented(tmp_path, capsys):
    copy_input(tmp_path, "spiral", "spiral.1.node")
    status, _, err = run(tmp_path, "spiral.1.node", capsys=capsys)
    assert status == 0, err
    assert listing(tmp_path) == {"spiral.1.node", "spiral.2.node", "spiral.2.ele"}
    # The output of one run is a valid input of the next: x.2 -> x.3, same points.
    status, _, err = run(tmp_path, "spiral.2", capsys=capsys)
    assert status == 0, err
    assert {"spiral.3.node", "spiral.3.ele"} <= listing(tmp_path)
    a, ea = read_mesh(tmp_path / "spiral.2")
    b, eb = read_mesh(tmp_path / "spiral.3")
    assert np.array_equal(a.points, b.points)
    assert tri_set(ea.triangles) == tri_set(eb.triangles) == tri_set(pypi("spiral")["triangles"])


def test_input_without_extension(tmp_path, capsys):
    copy_input(tmp_path, "dots")
    status, _, err = run(tmp_path, "dots", capsys=capsys)
    assert status == 0, err
    assert listing(tmp_path) == {"dots.node", "dots.1.node", "dots.1.ele"}


# ---------------------------------------------------------------------------
# output switches
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["spiral", "dots", "ell"])
def test_edges(tmp_path, capsys, name):
    copy_input(tmp_path, name)
    status, _, err = run(tmp_path, "-e", name, capsys=capsys)
    assert status == 0, err
    stem = tmp_path / f"{name}.1"
    nd, ele = read_mesh(stem)
    edge = tf.read_edge(f"{stem}.edge", first_index=1, num_points=len(nd.points))
    assert edge.markers is not None
    ours = edge_set(edge.edges)
    assert len(ours) == len(edge.edges), "an edge is listed twice"
    assert ours == set(edge_opposites(ele.triangles)), ".edge does not list the edges of .ele"
    hull = hull_edges(ele.triangles)
    for e, m in zip(edge.edges.tolist(), edge.markers.tolist()):
        assert m == (1 if tuple(sorted(e)) in hull else 0), f"edge {e} has marker {m}"
    ref = pypi(name, "e")
    if is_unique_delaunay(nd.points.tolist(), ref["triangles"]):
        assert ours == edge_set(ref["edges"])
        ref_markers = {tuple(sorted(e)): m for e, m in zip(ref["edges"].tolist(), ref["edge_markers"].ravel().tolist())}
        assert {tuple(sorted(e)): m for e, m in zip(edge.edges.tolist(), edge.markers.tolist())} == ref_markers
    else:
        assert len(ours) == len(ref["edges"])
        assert hull == hull_edges(ref["triangles"])  # the hull is unique even then


@pytest.mark.parametrize("name", ["spiral", "dots", "bbox.1"])
def test_neighbors(tmp_path, capsys, name):
    copy_input(tmp_path, name)
    status, _, err = run(tmp_path, "-n", name, capsys=capsys)
    assert status == 0, err
    stem = tmp_path / tf.output_stem(f"{name}.node")
    nd, ele = read_mesh(stem)
    neigh = tf.read_neigh(f"{stem}.neigh", first_index=1)
    tris = ele.triangles.tolist()
    assert neigh.shape == (len(tris), 3)
    hull = hull_edges(tris)
    for t, row in enumerate(neigh.tolist()):
        for j, u in enumerate(row):
            opposite_edge = {tris[t][(j + 1) % 3], tris[t][(j + 2) % 3]}
            if u == -1:
                assert tuple(sorted(opposite_edge)) in hull
            else:
                assert tuple(sorted(opposite_edge)) not in hull
                assert opposite_edge <= set(tris[u]), f"triangle {u} does not share edge {opposite_edge} with {t}"
                assert t in neigh[u].tolist(), "neighbour relation is not symmetric"
    # -1 appears exactly once per hull edge.
    assert int((neigh == -1).sum()) == len(hull)
    ref = pypi(name, "n")
    if is_unique_delaunay(nd.points.tolist(), ref["triangles"]):
        key_ours = [tuple(sorted(t)) for t in tris]
        key_ref = [tuple(sorted(t)) for t in ref["triangles"].tolist()]

        def relation(tr, nb, keys):
            return {
                (keys[t], v, keys[u] if u >= 0 else None)
                for t, (corners, row) in enumerate(zip(tr, nb))
                for v, u in zip(corners, row)
            }

        assert relation(tris, neigh.tolist(), key_ours) == relation(
            ref["triangles"].tolist(), ref["neighbors"].tolist(), key_ref
        )


@pytest.mark.parametrize("name", ["spiral", "dots", "diamond_02_00009"])
def test_voronoi(tmp_path, capsys, name):
    copy_input(tmp_path, name)
    status, _, err = run(tmp_path, "-v", name, capsys=capsys)
    assert status == 0, err
    stem = tmp_path / f"{name}.1"
    assert {f"{name}.1.v.node", f"{name}.1.v.edge"} <= listing(tmp_path)
    nd, ele = read_mesh(stem)
    vor = tf.read_voronoi(stem)
    pts = nd.points.tolist()
    tris = ele.triangles.tolist()
    # One Voronoi vertex per triangle: its circumcentre.
    assert len(vor.vertices) == len(tris)
    for v, t in zip(vor.vertices.tolist(), tris):
        assert close(v, circumcenter(pts[t[0]], pts[t[1]], pts[t[2]]))
    rays = vor.edges[:, 1] == -1
    assert int(rays.sum()) == len(hull_edges(tris))
    assert len(vor.edges) == len(edge_opposites(tris))
    # Side by side with PyPI triangle's voronoi().
    ref_v, ref_e, ref_origin, ref_dir = pypi_triangle.voronoi(nd.points)
    m = match_points(vor.vertices, ref_v)
    finite = {tuple(sorted((m[a], m[b]))) for a, b in vor.edges[~rays].tolist()}
    assert finite == edge_set(ref_e)
    ours = sorted((m[o], *d) for o, d in zip(vor.edges[rays, 0].tolist(), vor.ray_directions[rays].tolist()))
    theirs = sorted((o, *d) for o, d in zip(ref_origin.tolist(), ref_dir.tolist()))
    assert len(ours) == len(theirs)
    for a, b in zip(ours, theirs):
        assert a[0] == b[0] and close(a[1:], b[1:])


def test_convex_hull_poly(tmp_path, capsys):
    copy_input(tmp_path, "dots")
    status, _, err = run(tmp_path, "-c", "dots", capsys=capsys)
    assert status == 0, err
    assert listing(tmp_path) == {"dots.node", "dots.1.node", "dots.1.ele", "dots.1.poly"}
    poly = tf.read_poly(tmp_path / "dots.1.poly")  # 0 vertices: they are in dots.1.node
    nd, ele = read_mesh(tmp_path / "dots.1")
    assert np.array_equal(poly.points, nd.points)
    assert edge_set(poly.segments) == hull_edges(ele.triangles)
    assert poly.segment_markers is not None and set(poly.segment_markers.tolist()) == {1}
    assert len(poly.holes) == 0
    ref = pypi("dots", "c")
    # Same segments, in the same direction, as Triangle's (PyPI triangle's) output.
    assert {tuple(s) for s in poly.segments.tolist()} == {tuple(s) for s in ref["segments"].tolist()}


def test_zero_based_numbering_in_every_file(tmp_path, capsys):
    copy_input(tmp_path, "spiral")
    status, _, err = run(tmp_path, "-zcenv", "spiral", capsys=capsys)
    assert status == 0, err
    names = ["node", "ele", "poly", "edge", "neigh", "v.node", "v.edge"]
    assert listing(tmp_path) == {"spiral.node"} | {f"spiral.1.{x}" for x in names}
    for x in names:
        assert first_item_number(tmp_path / f"spiral.1.{x}") == 0, x
    nd = tf.read_node(tmp_path / "spiral.1.node")
    assert nd.first_index == 0
    # The raw numbers in the 0-based .ele are PyPI triangle's (0-based) indices.
    ele = tf.read_ele(tmp_path / "spiral.1.ele", first_index=0, num_points=15)
    assert tri_set(ele.triangles) == tri_set(pypi("spiral")["triangles"])
    assert int(ele.triangles.min()) == 0 and int(ele.triangles.max()) == 14
    edge = tf.read_edge(tmp_path / "spiral.1.edge", first_index=0, num_points=15)
    assert edge_set(edge.edges) == edge_set(pypi("spiral", "e")["edges"])
    # A 1-based reading of the same files must fail: index 0 is out of range.
    with pytest.raises(Exception):
        tf.read_ele(tmp_path / "spiral.1.ele", first_index=1, num_points=15)


def test_zero_based_input_gives_zero_based_output(tmp_path, capsys):
    """Triangle numbers its output like its input: a .node counted from 0 gives 0-based files."""
    pts = input_data("spiral").points
    write_node(tmp_path, "s0.node", pts.tolist(), first=0)
    status, _, err = run(tmp_path, "-e", "s0.node", capsys=capsys)
    assert status == 0, err
    for x in ("node", "ele", "edge"):
        assert first_item_number(tmp_path / f"s0.1.{x}") == 0, x
    ele = tf.read_ele(tmp_path / "s0.1.ele", first_index=0, num_points=len(pts))
    assert tri_set(ele.triangles) == tri_set(pypi("spiral")["triangles"])


def test_no_iteration_numbers_never_overwrites_the_input(tmp_path, capsys):
    src = copy_input(tmp_path, "spiral")
    before = src.read_bytes()
    status, _, err = run(tmp_path, "-Ie", "spiral.node", capsys=capsys)
    assert status == 0, err
    assert src.read_bytes() == before
    # As in Triangle, -I also turns off the .node (and .poly) output.
    assert listing(tmp_path) == {"spiral.node", "spiral.ele", "spiral.edge"}
    ele = tf.read_ele(tmp_path / "spiral.ele", first_index=1, num_points=15)
    assert tri_set(ele.triangles) == tri_set(pypi("spiral")["triangles"])
    # The same without the extension, and with -c (no .poly either).
    (tmp_path / "spiral.ele").unlink()
    (tmp_path / "spiral.edge").unlink()
    status, _, err = run(tmp_path, "-Ic", "spiral", capsys=capsys)
    assert status == 0, err
    assert src.read_bytes() == before
    assert listing(tmp_path) == {"spiral.node", "spiral.ele"}


def test_no_iteration_numbers_with_jettison_refuses_inconsistent_files(tmp_path, capsys):
    pts = input_data("spiral").points.tolist()
    src = write_node(tmp_path, "dup.node", pts + [pts[3]])
    before = src.read_bytes()
    status, _, err = run(tmp_path, "-Ij", "dup", capsys=capsys)
    assert status != 0
    assert "-I" in err and "-j" in err
    assert listing(tmp_path) == {"dup.node"}
    assert src.read_bytes() == before


@pytest.mark.parametrize(
    "switches, expected",
    [
        ("-N", {"ele"}),
        ("-E", {"node"}),
        ("-NE", set()),
        ("-NEe", {"edge"}),
        ("-cP", {"node", "ele"}),
        ("-c", {"node", "ele", "poly"}),
        ("-cPNEn", {"neigh"}),
    ],
)
def test_suppression_switches(tmp_path, capsys, switches, expected):
    copy_input(tmp_path, "spiral")
    status, _, err = run(tmp_path, switches, "spiral", capsys=capsys)
    assert status == 0, err
    assert listing(tmp_path) == {"spiral.node"} | {f"spiral.1.{x}" for x in expected}


def test_no_boundary_markers(tmp_path, capsys):
    copy_input(tmp_path, "ell")  # an input that has markers
    status, _, err = run(tmp_path, "-Bce", "ell", capsys=capsys)
    assert status == 0, err
    stem = tmp_path / "ell.1"
    header = [l.split() for l in (tmp_path / "ell.1.node").read_text().splitlines() if l.strip() and not l.startswith("#")]
    assert header[0] == ["21", "2", "0", "0"]
    assert all(len(row) == 3 for row in header[1:])
    nd = tf.read_node(f"{stem}.node")
    assert nd.markers is None
    assert np.array_equal(nd.points, input_data("ell").points)
    assert tf.read_edge(f"{stem}.edge").markers is None
    assert tf.read_poly(f"{stem}.poly").segment_markers is None


def test_markers_written_without_B(tmp_path, capsys):
    copy_input(tmp_path, "ell")
    status, _, err = run(tmp_path, "-ce", "ell", capsys=capsys)
    assert status == 0, err
    ref = pypi("ell", "ce")
    nd = tf.read_node(tmp_path / "ell.1.node")
    assert np.array_equal(nd.markers, ref["vertex_markers"].ravel())
    edge = tf.read_edge(tmp_path / "ell.1.edge")
    assert edge.markers is not None
    poly = tf.read_poly(tmp_path / "ell.1.poly")
    assert sorted(poly.segment_markers.tolist()) == sorted(ref["segment_markers"].ravel().tolist())


def _with_duplicates():
    pts = input_data("spiral").points.tolist()
    # vertex 15 repeats vertex 3, vertex 16 repeats vertex 0, vertex 17 repeats vertex 9
    return pts + [pts[3], pts[0], pts[9]], [15, 16, 17]


def test_jettison_drops_duplicates(tmp_path, capsys):
    pts, dups = _with_duplicates()
    write_node(tmp_path, "dup.node", pts)
    status, _, err = run(tmp_path, "-j", "dup", capsys=capsys)
    assert status == 0, err
    assert "duplicate" in err.lower()
    nd, ele = read_mesh(tmp_path / "dup.1")
    unique = [p for i, p in enumerate(pts) if i not in dups]
    assert nd.points.tolist() == unique
    assert sorted(np.unique(ele.triangles).tolist()) == list(range(len(unique)))
    ref = pypi_triangle.triangulate({"vertices": np.array(unique)}, "Q")
    assert tri_set(ele.triangles) == tri_set(ref["triangles"])


def test_without_jettison_duplicates_are_kept_but_unused(tmp_path, capsys):
    pts, dups = _with_duplicates()
    write_node(tmp_path, "dup.node", pts)
    status, _, err = run(tmp_path, "dup", capsys=capsys)
    assert status == 0, err
    assert "duplicate" in err.lower()
    nd, ele = read_mesh(tmp_path / "dup.1")
    assert nd.points.tolist() == pts
    used = set(np.unique(ele.triangles).tolist())
    assert len(used) == len(pts) - len(dups)
    # One copy of each duplicated point is used, the other is not.
    for d, original in zip(dups, [3, 0, 9]):
        assert (d in used) != (original in used)
    # As coordinates, the triangles are those of the duplicate-free point set.
    as_coords = {tuple(sorted(tuple(pts[v]) for v in t)) for t in ele.triangles.tolist()}
    unique = [p for i, p in enumerate(pts) if i not in dups]
    ref = pypi_triangle.triangulate({"vertices": np.array(unique)}, "Q")["triangles"]
    assert as_coords == {tuple(sorted(tuple(unique[v]) for v in t)) for t in ref.tolist()}


def test_quiet(tmp_path, capsys):
    copy_input(tmp_path, "spiral")
    status, out, err = run(tmp_path, "-Q", "spiral", capsys=capsys)
    assert status == 0, err
    assert out == ""
    assert {"spiral.1.node", "spiral.1.ele"} <= listing(tmp_path)
    # Errors are still reported.
    status, out, err = run(tmp_path, "-Q", "missing", capsys=capsys)
    assert status == 1 and out == "" and "missing" in err


def test_verbose_statistics(tmp_path, capsys):
    copy_input(tmp_path, "dots")
    status, quiet_out, _ = run(tmp_path, "dots", capsys=capsys)
    assert status == 0
    status, out, err = run(tmp_path, "-Ve", "dots", capsys=capsys)
    assert status == 0, err
    ref = pypi("dots", "e")
    assert len(out.splitlines()) > len(quiet_out.splitlines()) + 3
    assert "100" in out  # input vertices
    assert str(len(ref["triangles"])) in out
    assert str(len(hull_edges(ref["triangles"]))) in out  # hull edges
    for x in ("node", "ele", "edge"):
        assert f"dots.1.{x}" in out


def test_help(tmp_path, capsys):
    status, out, err = run(tmp_path, "-h", capsys=capsys)
    assert status == 0
    assert listing(tmp_path) == set()
    lines = [l.strip() for l in out.splitlines()]
    for letter in "cvenzjBNEPIQVhpqa":
        assert any(l.startswith(f"-{letter}") for l in lines), f"-{letter} missing from help"
    # -h wins over an input file: help, success, nothing written.
    copy_input(tmp_path, "spiral")
    status, out2, _ = run(tmp_path, "-eh", "spiral", capsys=capsys)
    assert status == 0 and out2 == out
    assert listing(tmp_path) == {"spiral.node"}


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("switch", ["-x", "-K", "-q1.2.3", "-o3", "-S-1", "-a-1"])
def test_bad_switch(tmp_path, capsys, switch):
    copy_input(tmp_path, "spiral")
    status, out, err = run(tmp_path, switch, "spiral", capsys=capsys)
    assert status != 0
    assert err.startswith("delmesh: error:")
    assert listing(tmp_path) == {"spiral.node"}


@pytest.mark.parametrize("name", ["missing.node", "missing"])
def test_missing_file(tmp_path, capsys, name):
    status, _, err = run(tmp_path, name, capsys=capsys)
    assert status != 0
    assert "missing" in err
    assert listing(tmp_path) == set()


BAD_NODE_FILES = {
    "non_numeric": ("4 2 0 0\n1 0 0\n2 1 0\n3 1 abc\n4 0 1\n", 4),
    "nan": ("4 2 0 0\n1 0 0\n2 1 0\n3 nan 1\n4 0 1\n", 4),
    "inf": ("# comment\n4 2 0 0\n1 0 0\n2 1 0\n3 1 1\n4 -inf 1\n", 6),
    "too_few_lines": ("5 2 0 0\n1 0 0\n2 1 0\n3 1 1\n4 0 1\n", None),
    "too_many_values": ("4 2 0 0\n1 0 0\n2 1 0 7\n3 1 1\n4 0 1\n", 3),
    "bad_numbering": ("4 2 0 0\n1 0 0\n2 1 0\n5 1 1\n4 0 1\n", 4),
    "bad_header": ("four 2 0 0\n1 0 0\n2 1 0\n3 1 1\n", 1),
    "dimension_3": ("3 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n", 1),
    "empty": ("", None),
    "only_comments": ("# nothing\n\n# here\n", None),
}


@pytest.mark.parametrize("case", sorted(BAD_NODE_FILES))
def test_malformed_node_file(tmp_path, capsys, case):
    text, line = BAD_NODE_FILES[case]
    (tmp_path / "bad.node").write_text(text)
    status, _, err = run(tmp_path, "-cenv", "bad.node", capsys=capsys)
    assert status != 0
    assert "bad.node" in err
    if line is not None:
        assert f"line {line}" in err
    assert len(err.strip().splitlines()) == 1
    assert listing(tmp_path) == {"bad.node"}, "output (or temporary) files left behind"


def test_binary_garbage(tmp_path, capsys):
    (tmp_path / "junk.node").write_bytes(bytes(range(256)) * 4)
    status, _, err = run(tmp_path, "junk", capsys=capsys)
    assert status != 0 and "junk.node" in err
    assert listing(tmp_path) == {"junk.node"}


def test_directory_as_input(tmp_path, capsys):
    (tmp_path / "adir").mkdir()
    status, _, err = run(tmp_path, "adir", capsys=capsys)
    assert status != 0 and "adir" in err
    assert listing(tmp_path) == {"adir"}


@pytest.mark.parametrize(
    "points, words",
    [
        ([(0.0, 0.0), (1.0, 1.0)], ["3"]),
        ([(0.0, 0.0), (1.0, 1.0), (0.0, 0.0), (1.0, 1.0)], ["3", "distinct"]),
        ([(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0), (0.5, 0.5)], ["collinear"]),
        ([(0.0, 0.0), (1e-300, 0.0), (2e-300, 0.0)], ["collinear"]),
    ],
)
def test_degenerate_point_sets(tmp_path, capsys, points, words):
    write_node(tmp_path, "deg.node", points)
    status, _, err = run(tmp_path, "deg", capsys=capsys)
    assert status == 1
    for w in words:
        assert w in err
    assert listing(tmp_path) == {"deg.node"}


def test_no_input_file(tmp_path, capsys):
    status, out, err = run(tmp_path, capsys=capsys)
    assert status != 0
    assert "usage" in (out + err).lower()
    status, out, err = run(tmp_path, "-e", capsys=capsys)
    assert status != 0
    assert "input" in err
    assert listing(tmp_path) == set()


def test_two_input_files(tmp_path, capsys):
    copy_input(tmp_path, "spiral")
    copy_input(tmp_path, "dots")
    status, _, err = run(tmp_path, "spiral", "dots", capsys=capsys)
    assert status != 0
    assert "spiral" in err and "dots" in err
    assert listing(tmp_path) == {"spiral.node", "dots.node"}


def test_existing_outputs_are_replaced_not_appended(tmp_path, capsys):
    copy_input(tmp_path, "spiral")
    (tmp_path / "spiral.1.ele").write_text("garbage\n")
    status, _, err = run(tmp_path, "spiral", capsys=capsys)
    assert status == 0, err
    ele = tf.read_ele(tmp_path / "spiral.1.ele", first_index=1, num_points=15)
    assert tri_set(ele.triangles) == tri_set(pypi("spiral")["triangles"])
    assert listing(tmp_path) == {"spiral.node", "spiral.1.node", "spiral.1.ele"}


def test_footer_names_the_command(tmp_path, capsys):
    copy_input(tmp_path, "spiral")
    status, _, _ = run(tmp_path, "-e", "spiral", capsys=capsys)
    assert status == 0
    comments = [l for l in (tmp_path / "spiral.1.ele").read_text().splitlines() if l.startswith("#")]
    assert comments == ["# Generated by delmesh -e spiral"]


# ---------------------------------------------------------------------------
# a second process
# ---------------------------------------------------------------------------


def test_runs_as_a_module_in_a_new_process(tmp_path):
    rng = np.random.default_rng(7)
    pts = rng.random((10, 2))
    write_node(tmp_path, "ten.node", pts.tolist())
    proc = subprocess.run(
        [sys.executable, "-m", "delmesh.cli", "-e", "ten.node"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    nd, ele = read_mesh(tmp_path / "ten.1")
    assert np.array_equal(nd.points, pts)
    assert tri_set(ele.triangles) == tri_set(pypi_triangle.triangulate({"vertices": pts}, "Q")["triangles"])
    assert (tmp_path / "ten.1.edge").exists()


def test_new_process_bad_input_exit_status(tmp_path):
    (tmp_path / "bad.node").write_text("3 2 0 0\n1 0 0\n2 1 x\n3 0 1\n")
    proc = subprocess.run(
        [sys.executable, "-m", "delmesh.cli", "bad.node"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 1
    assert "bad.node" in proc.stderr and "line 3" in proc.stderr
    assert "Traceback" not in proc.stderr


# ---------------------------------------------------------------------------
# extreme coordinates
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("scale", [1e-170, 1e160])
def test_extreme_scale_triangulation(tmp_path, capsys, scale):
    """Exact predicates: the triangulation does not depend on the scale of the input."""
    base = input_data("spiral").points
    write_node(tmp_path, "s.node", (base * scale).tolist())
    status, _, err = run(tmp_path, "-e", "s", capsys=capsys)
    assert status == 0, err
    nd, ele = read_mesh(tmp_path / "s.1")
    assert tri_set(ele.triangles) == tri_set(pypi("spiral")["triangles"])


@pytest.mark.parametrize("scale", [1e-170, 1e160])
def test_extreme_scale_voronoi_fails_cleanly(tmp_path, capsys, scale):
    """With -v the command either writes finite Voronoi vertices or says why it cannot."""
    write_node(tmp_path, "s.node", (input_data("spiral").points * scale).tolist())
    status, _, err = run(tmp_path, "-v", "s", capsys=capsys)
    if status != 0:
        assert "Voronoi" in err
        assert listing(tmp_path) == {"s.node"}
    else:
        assert np.isfinite(tf.read_voronoi(tmp_path / "s.1").vertices).all()


@pytest.mark.parametrize("scale", [1e-170, 1e160])
def test_extreme_scale_voronoi_vertices(tmp_path, capsys, scale):
    pts = input_data("spiral").points * scale
    write_node(tmp_path, "s.node", pts.tolist())
    status, _, err = run(tmp_path, "-v", "s", capsys=capsys)
    assert status == 0, err
    nd, ele = read_mesh(tmp_path / "s.1")
    vor = tf.read_voronoi(tmp_path / "s.1")
    p = nd.points.tolist()
    for v, t in zip(vor.vertices.tolist(), ele.triangles.tolist()):
        c = circumcenter(p[t[0]], p[t[1]], p[t[2]])
        assert math.hypot(v[0] - c[0], v[1] - c[1]) <= 1e-9 * math.hypot(*c) + 1e-300


# ---------------------------------------------------------------------------
# all or nothing
# ---------------------------------------------------------------------------


def test_output_path_taken_by_a_directory(tmp_path, capsys):
    copy_input(tmp_path, "spiral")
    (tmp_path / "spiral.1.edge").mkdir()
    status, _, err = run(tmp_path, "-e", "spiral", capsys=capsys)
    assert status == 1
    assert "spiral.1.edge" in err
    assert listing(tmp_path) == {"spiral.node", "spiral.1.edge"}  # nothing else written


def test_interrupt_writes_nothing(tmp_path, capsys, monkeypatch):
    import delmesh.mesher

    copy_input(tmp_path, "spiral")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(delmesh.mesher, "run", interrupted)
    status, _, err = run(tmp_path, "-e", "spiral", capsys=capsys)
    assert status == 130
    assert "interrupted" in err
    assert listing(tmp_path) == {"spiral.node"}


def test_failure_while_formatting_writes_nothing(tmp_path, capsys, monkeypatch):
    copy_input(tmp_path, "spiral")

    def broken(*args, **kwargs):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(tf, "format_voronoi", broken)
    status, _, err = run(tmp_path, "-ev", "spiral", capsys=capsys)
    assert status == 1 and "disk full" in err
    assert listing(tmp_path) == {"spiral.node"}


def test_failure_while_moving_files_into_place_writes_nothing(tmp_path, capsys, monkeypatch):
    copy_input(tmp_path, "spiral")
    real_replace = os.replace
    calls = []

    def flaky_replace(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError("simulated failure of the second move")
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", flaky_replace)
    status, _, err = run(tmp_path, "-e", "spiral", capsys=capsys)
    assert status == 1
    assert listing(tmp_path) == {"spiral.node"}


# ---------------------------------------------------------------------------
# .poly input (-p): naming and file handling of the command
# ---------------------------------------------------------------------------


def test_pslg_run_matches_triangle(tmp_path, capsys):
    shutil.copy(DATA / "A.poly", tmp_path / "A.poly")
    status, _, err = run(tmp_path, "-p", "A", capsys=capsys)
    assert status == 0, err
    assert listing(tmp_path) == {"A.poly", "A.1.node", "A.1.ele", "A.1.poly"}
    given = tf.read_poly(DATA / "A.poly")
    nd, ele = read_mesh(tmp_path / "A.1")
    poly = tf.read_poly(tmp_path / "A.1.poly")
    assert np.array_equal(nd.points, given.points)
    assert np.array_equal(nd.attributes, given.point_attributes)
    assert np.array_equal(poly.holes, given.holes)  # the output .poly keeps the holes
    ref = pypi_triangle.triangulate(pypi_triangle.load(str(DATA), "A"), "pQ")
    assert edge_set(poly.segments) == edge_set(ref["segments"])
    assert np.array_equal(nd.markers, ref["vertex_markers"].ravel())
    P = exact_points(nd.points)
    for t in ele.triangles.tolist():
        assert orient(P[t[0]], P[t[1]], P[t[2]]) > 0
    assert is_unique_delaunay(nd.points, ref["triangles"], ref["segments"])
    assert tri_set(ele.triangles) == tri_set(ref["triangles"])


def test_pslg_bare_name_means_poly_with_p_and_node_without(tmp_path, capsys):
    shutil.copy(DATA / "face.poly", tmp_path / "face.poly")
    shutil.copy(DATA / "spiral.node", tmp_path / "face.node")  # a different point set
    status, _, err = run(tmp_path, "-p", "face", capsys=capsys)
    assert status == 0, err
    assert len(tf.read_node(tmp_path / "face.1.node").points) == 26  # face.poly's
    status, _, err = run(tmp_path, "face", capsys=capsys)
    assert status == 0, err
    assert len(tf.read_node(tmp_path / "face.1.node").points) == 15  # face.node's
    nd, ele = read_mesh(tmp_path / "face.1")
    assert tri_set(ele.triangles) == tri_set(pypi("spiral")["triangles"])


def test_pslg_no_iteration_numbers_with_own_vertices(tmp_path, capsys):
    """Triangle's -I: no .poly output; a .node only when the .poly holds its own vertices."""
    src = tmp_path / "face.poly"
    shutil.copy(DATA / "face.poly", src)
    before = src.read_bytes()
    status, _, err = run(tmp_path, "-pI", "face.poly", capsys=capsys)
    assert status == 0, err
    assert src.read_bytes() == before
    assert listing(tmp_path) == {"face.poly", "face.node", "face.ele"}
    assert np.array_equal(tf.read_node(tmp_path / "face.node").points, tf.read_poly(src).points)


def test_pslg_no_iteration_numbers_with_separate_node_file(tmp_path, capsys):
    given = tf.read_poly(DATA / "face.poly")
    (tmp_path / "f.node").write_text(tf.format_node(given.points, None, given.point_markers))
    (tmp_path / "f.poly").write_text(tf.format_poly(given.segments, given.segment_markers, given.holes))
    before = {name: (tmp_path / name).read_bytes() for name in ("f.node", "f.poly")}
    status, _, err = run(tmp_path, "-pIe", "f", capsys=capsys)
    assert status == 0, err
    assert listing(tmp_path) == {"f.node", "f.poly", "f.ele", "f.edge"}
    assert {name: (tmp_path / name).read_bytes() for name in before} == before
    ele = tf.read_ele(tmp_path / "f.ele", first_index=1, num_points=len(given.points))
    ref = pypi_triangle.triangulate(pypi_triangle.load(str(DATA), "face"), "pQ")
    assert len(ele.triangles) == len(ref["triangles"])


def test_geomview_off_output(tmp_path):
    """-g writes a Geomview OFF file: header counts, z = 0 vertices, 0-based triangles."""
    src = tmp_path / "sq.poly"
    src.write_text("4 2 0 0\n1 0 0\n2 1 0\n3 1 1\n4 0 1\n4 0\n1 1 2\n2 2 3\n3 3 4\n4 4 1\n0\n")
    from delmesh import cli

    assert cli.main(["-pgQ", str(src)]) == 0
    lines = (tmp_path / "sq.1.off").read_text().split("\n")
    assert lines[0] == "OFF"
    n, m, e = map(int, lines[1].split())
    assert (n, m, e) == (4, 2, 0)
    verts = [tuple(map(float, l.split())) for l in lines[2:2 + n]]
    assert sorted(verts) == [(0, 0, 0), (0, 1, 0), (1, 0, 0), (1, 1, 0)]
    faces = [list(map(int, l.split())) for l in lines[2 + n:2 + n + m]]
    assert all(f[0] == 3 and set(f[1:]) <= {0, 1, 2, 3} for f in faces)


def test_import_delmesh_loads_neither_numba_nor_scipy():
    """``import delmesh`` is cheap (issue 16): the kernels load when first used."""
    code = ("import sys, delmesh; assert 'numba' not in sys.modules and 'scipy' not in sys.modules, "
            "sorted(m for m in sys.modules if m.startswith(('numba', 'scipy')))[:5]; "
            "assert callable(delmesh.voronoi) and callable(delmesh.plot) and delmesh.Grid.__name__ == 'Grid'")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_the_first_compilation_of_a_delmesh_kernel_is_announced_once(caplog):
    """numba sends its compile event only on a cache miss; the first one of a delmesh
    kernel logs one line on the "delmesh" logger, later ones nothing."""
    import numba

    from delmesh.kernels import _config, _engine
    from delmesh.kernels import predicates

    _engine.compiled(predicates.orient2d)  # (numba in use: the listener is registered)

    def twice(x):
        return 2 * x

    twice.__module__ = "delmesh.kernels.announce_test"
    first, second = numba.njit(twice), numba.njit(lambda x: 3 * x)
    second.py_func.__module__ = "delmesh.kernels.announce_test"
    _config._compile_notice["said"] = False
    with caplog.at_level(logging.INFO, logger="delmesh"):
        assert first(2) == 4 and first(3) == 6 and second(1) == 3
    assert [r.getMessage() for r in caplog.records] == [_config.COMPILE_NOTICE]


def test_the_cli_prints_the_compile_notice_on_stderr(capsys):
    with commands._log_on_stderr(True):
        logging.getLogger("delmesh").info("compiling")
    with commands._log_on_stderr(False):
        logging.getLogger("delmesh").info("not shown")
    assert capsys.readouterr().err == "delmesh: compiling\n"


def test_compile_command_runs_every_group(capsys):
    assert cli.main(["--compile"]) == cli.EXIT_OK
    err = capsys.readouterr().err
    n = len(commands._compile_jobs())
    assert all(f"[{i}/{n}]" in err for i in range(1, n + 1)) and "kernels ready" in err
    assert cli.main(["--compile", "extra"]) == cli.EXIT_USAGE


@pytest.mark.parametrize("argv, message", [
    (["show", "x.1", "--dpi"], "--dpi needs a value"),
    (["show", "x.1", "--dpi=nan"], "--dpi: expected a positive number, got 'nan'"),
    (["show", "x.1", "--voronoi=all"], "--voronoi: expected one of full, restricted, got 'all'"),
    (["show", "x.1", "y.1"], "show: expected one input, got 2 (x.1 y.1)"),
    (["show", "x.1", "-Q"], "show: unknown option -Q"),
    (["improve", "x.1", "--tol", "inf"], "--tol: expected a number >= 0, got 'inf'"),
    (["improve", "x.1", "--iterations=1.5"], "--iterations: expected an integer >= 0, got '1.5'"),
    (["improve", "x.1", "--method", "smooth"], "--method: expected odt, cvt or laplace, got 'smooth'"),
    (["improve"], "improve: expected one input, got 0 ()"),
    (["improve", "x.1", "--voronoi"], "improve: unknown option --voronoi"),
])
def test_show_and_improve_refuse_bad_arguments_by_the_same_rules(argv, message, capsys):
    """One parser for both subcommands: a usage error (exit 2) with the message, before
    any file is read."""
    assert cli.main(argv) == 2
    assert f"delmesh: error: {message}\n" in capsys.readouterr().err
