"""Issue 17, "honest switches": each switch does what ``delmesh -h`` says, through the
Python API, the command line and the PyPI-triangle drop-in alike.

* ``o2``: the API's Grid carries the six-node mesh (``Grid.second_order``), the same one
  the CLI writes and the compat layer returns.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import delmesh
from delmesh import cli
from delmesh.compat import triangle as compat
from delmesh.errors import InvalidInputError
from delmesh.grid import Grid
from delmesh.io import triangle_files as tf

DATA = Path(__file__).parent / "data"

SQUARE_POLY = """\
4 2 0 1
1 0 0 1
2 1 0 1
3 1 1 1
4 0 1 1
4 1
1 1 2 1
2 2 3 1
3 3 4 1
4 4 1 1
0
"""


def _square(tmp_path) -> Path:
    path = tmp_path / "square.poly"
    path.write_text(SQUARE_POLY)
    return path


def _cli_six_nodes(poly: Path, switches: str):
    assert cli.main(["-Q" + switches, str(poly)]) == 0
    stem = str(poly.with_suffix("")) + ".1"
    node = tf.read_node(stem + ".node")
    ele = tf.read_ele(stem + ".ele", first_index=node.first_index)
    return np.asarray(node.points), np.asarray(ele.triangles, np.int64), np.asarray(node.markers).reshape(-1)


def _midpoints_by_edge(points2: np.ndarray, cells6: np.ndarray) -> dict:
    """{unordered pair of corner coordinates: midpoint coordinates}, checked to be one
    midpoint per edge, whichever cell names it."""
    out: dict = {}
    for row in cells6.tolist():
        for k in range(3):
            a, b = tuple(points2[row[(k + 1) % 3]]), tuple(points2[row[(k + 2) % 3]])
            key = frozenset((a, b))
            mid = tuple(points2[row[3 + k]])
            assert out.setdefault(key, mid) == mid
    return out


@pytest.mark.parametrize("switches", ["pq30a0.1o2", "po2", "pq25a0.02o2j"])
def test_o2_api_cli_and_compat_give_the_same_six_node_mesh(tmp_path, switches):
    poly = _square(tmp_path)
    grid = delmesh.triangulate(str(poly), switches)
    six = grid.second_order
    assert six is not None
    # the Grid itself stays the three-node mesh of the corners
    assert grid.cells.shape == (grid.n_cells, 3)
    n, m = grid.n_points, grid.n_cells
    assert six.cells.shape == (m, 6) and six.cells.dtype == np.int64
    assert np.array_equal(six.points[:n], grid.points) and np.array_equal(six.cells[:, :3], grid.cells)
    assert len(six.points) == n + len(grid.edges)  # one new node per edge
    assert six.point_markers.shape == (len(six.points),)
    for arr in six:
        assert not arr.flags.writeable
    # every midpoint node is exactly the midpoint of the edge it is listed for
    p = six.points
    for k in range(3):
        a, b = p[six.cells[:, (k + 1) % 3]], p[six.cells[:, (k + 2) % 3]]
        assert np.array_equal(p[six.cells[:, 3 + k]], (a + b) / 2)

    ours = compat.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
                               "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]])}, switches)
    cli_points, cli_cells, cli_markers = _cli_six_nodes(poly, switches)
    # same numbering and coordinates in all three
    assert np.array_equal(ours["vertices"], six.points)
    assert np.array_equal(ours["triangles"], six.cells)
    assert np.array_equal(ours["vertex_markers"].ravel(), six.point_markers)
    assert np.array_equal(cli_points, six.points)
    assert np.array_equal(cli_cells, six.cells)
    assert np.array_equal(cli_markers, six.point_markers)
    # and, independently of numbering, the same midpoint on every edge
    assert _midpoints_by_edge(cli_points, cli_cells) == _midpoints_by_edge(six.points, six.cells)


def test_o2_api_with_refine_and_point_sets():
    pts = np.random.default_rng(3).random((60, 2))
    g = delmesh.triangulate(pts, "o2")
    assert g.second_order.cells.shape == (g.n_cells, 6)
    assert np.array_equal(g.second_order.cells, compat.triangulate({"vertices": pts}, "o2")["triangles"])
    r = delmesh.triangulate(g, "rq30o2")
    assert r.second_order.cells.shape == (r.n_cells, 6)
    assert np.array_equal(r.second_order.cells[:, :3], r.cells)


def test_without_o2_second_order_is_none():
    g = delmesh.triangulate(np.random.default_rng(1).random((20, 2)), "q")
    assert g.second_order is None
    assert Grid(points=g.points, cells=g.cells).second_order is None


def test_grid_checks_a_given_second_order():
    g = delmesh.triangulate(np.random.default_rng(2).random((20, 2)), "o2")
    copy = Grid(points=g.points, cells=g.cells, second_order=g.second_order)
    assert np.array_equal(copy.second_order.cells, g.second_order.cells)
    bad = g.second_order._replace(cells=g.second_order.cells[:, ::-1])
    with pytest.raises(InvalidInputError, match="second_order"):
        Grid(points=g.points, cells=g.cells, second_order=bad)


# ---------------------------------------------------------------------------
# -C: check_all on every mesh, warnings for the promised properties that fail
# ---------------------------------------------------------------------------

import warnings  # noqa: E402

from delmesh import checks, mesher  # noqa: E402
from delmesh.errors import MeshCheckWarning  # noqa: E402

SQUARE = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.3, 0.3], [0.7, 0.6]], float),
          "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5]])}
# a segment across a thin rhombus: its constrained Delaunay triangulation is not Delaunay
RHOMBUS = {"vertices": np.array([[0, 0], [1, -0.1], [2, 0], [1, 0.1]], float), "segments": np.array([[0, 2]])}


def _flip_one_edge(cells: np.ndarray, points: np.ndarray, bfaces: np.ndarray) -> np.ndarray:
    """The cells with one interior, unconstrained, strictly Delaunay edge of a convex
    quadrilateral flipped: the new edge is not locally Delaunay."""
    grid = Grid(points=points, cells=cells)
    constrained = {frozenset(f) for f in bfaces.tolist()}
    nb = grid.neighbors
    for t in range(len(cells)):
        for j in range(3):
            u = nb[t, j]
            if u < 0:
                continue
            a, b, c = cells[t, j], cells[t, (j + 1) % 3], cells[t, (j + 2) % 3]
            if frozenset((b, c)) in constrained:
                continue
            d = next(v for v in cells[u] if v not in (b, c))
            new = np.array([[a, b, d], [a, d, c]])
            area = Grid(points=points, cells=new).cell_areas
            if (area > 1e-3 * np.abs(grid.cell_areas).max()).all():
                out = cells.copy()
                out[t], out[u] = new
                flipped = Grid(points=points, cells=out)
                if len(checks.delaunay_offenders(flipped)):
                    return out
    raise AssertionError("no edge to flip")


@pytest.fixture
def broken_mesher(monkeypatch):
    """The mesher with one edge of every finished mesh flipped (a stand-in for a bug)."""
    finish = mesher._finish

    def flipped(*args):
        arrays = finish(*args)
        cells = _flip_one_edge(np.asarray(arrays.cells, np.int64), arrays.points, np.asarray(arrays.bfaces))
        nb = np.array(Grid(points=arrays.points, cells=cells).neighbors)
        return arrays._replace(cells=cells, neighbors=nb)

    monkeypatch.setattr(mesher, "_finish", flipped)


def _run_checked(source, switches, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        grid, report = mesher.run(source, mesher.make_options(switches), **kw)
    return grid, report, [w for w in caught if issubclass(w.category, MeshCheckWarning)]


@pytest.mark.parametrize("source, switches, promised", [
    (np.random.default_rng(0).random((80, 2)), "C",
     {"admissible", "delaunay", "constrained_delaunay"}),
    (np.random.default_rng(0).random((80, 2)), "q30C",
     {"admissible", "delaunay", "constrained_delaunay"}),
    (SQUARE, "pC", {"admissible", "constrained_delaunay"}),
    (SQUARE, "pq30a0.01C", {"admissible", "constrained_delaunay"}),
    (SQUARE, "pq30DC", {"admissible", "delaunay", "constrained_delaunay", "boundary_conforming_delaunay"}),
    (SQUARE, "psC", {"admissible", "delaunay", "constrained_delaunay"}),
    (RHOMBUS, "pcC", {"admissible", "constrained_delaunay"}),
])
def test_C_runs_every_check_and_a_good_mesh_passes_the_promised_ones(source, switches, promised):
    grid, report, caught = _run_checked(source, switches)
    assert caught == []
    assert list(report.checks) == list(checks.check_all(grid))
    assert {name for name, e in report.checks.items() if e["promised"]} == promised
    for name, entry in report.checks.items():
        assert entry["ok"] == checks.check_all(grid)[name]["ok"]
        if entry["promised"]:
            assert entry["ok"]


def test_C_reports_but_does_not_warn_about_what_is_not_promised():
    # -p: the forced segment is no Delaunay edge; that is allowed
    grid, report, caught = _run_checked(RHOMBUS, "pcC")
    assert not report.checks["delaunay"]["ok"] and not checks.is_delaunay(grid)
    assert report.checks["constrained_delaunay"]["ok"]
    assert caught == []


@pytest.mark.parametrize("source, switches, broken", [
    (np.random.default_rng(1).random((60, 2)), "C", "Delaunay"),
    (SQUARE, "pC", "constrained Delaunay"),
    (SQUARE, "pq30a0.02C", "constrained Delaunay"),
    (SQUARE, "pq30DC", "Delaunay"),
])
def test_C_warns_when_a_promised_check_fails(broken_mesher, source, switches, broken):
    grid, report, caught = _run_checked(source, switches)
    assert not report.checks["delaunay"]["ok"]
    messages = [str(w.message) for w in caught]
    assert any(f"not {broken} (" in m and "non-Delaunay edges" in m for m in messages), messages
    # the API gives the same warning
    with pytest.warns(MeshCheckWarning, match=f"not {broken} "):
        delmesh.triangulate(source, switches)


def test_C_warns_with_refine(broken_mesher):
    good = Grid.tensor(np.linspace(0, 1, 6), np.linspace(0, 1, 5))
    with pytest.warns(MeshCheckWarning, match="not constrained Delaunay"):
        delmesh.triangulate(good, "rq30C")


def test_C_with_refine_on_a_good_mesh():
    first = delmesh.triangulate(SQUARE, "pq30a0.02")
    grid, report, caught = _run_checked(first, "rq30a0.005C")
    assert caught == [] and report.checks["constrained_delaunay"]["promised"]
    assert all(report.checks[name]["ok"] for name in ("admissible", "constrained_delaunay"))


def test_C_boundary_conforming_after_D(monkeypatch):
    # -D's refinement goals dropped: the mesh is only constrained Delaunay, and the
    # square's boundary faces next to (0.3, 0.3) and (0.7, 0.6) are not Gabriel
    monkeypatch.setattr(mesher, "_refinement", lambda *a, **k: None)
    grid, report, caught = _run_checked(SQUARE, "pDC")
    assert not checks.boundary_conforming_offenders(grid).ok
    assert any("not boundary-conforming Delaunay" in str(w.message) for w in caught)


def test_promised_checks_with_refine_and_user_test():
    first = delmesh.triangulate(SQUARE, "pq30a0.02")
    options = mesher.make_options("rC")
    same = mesher.read_input(first, options)
    assert "constrained_delaunay" in mesher.promised_checks(options.replace(pslg=True), same)
    # different area bounds keep interior edges as constraints that are no bfaces
    areas = np.where(np.arange(first.n_cells) % 2 == 0, 0.001, 0.01)
    source = {"vertices": first.points, "triangles": first.cells, "segments": first.bfaces,
              "triangle_max_area": areas}
    options = mesher.make_options("raC")
    kept = mesher.read_input(source, options)
    assert mesher.promised_checks(options.replace(pslg=True), kept) == ("admissible",)
    assert mesher.promised_checks(mesher.make_options("puC"), None, user_test=True) == ("admissible",)
    assert "boundary_conforming_delaunay" in mesher.promised_checks(mesher.make_options("puDC"), None, True)


def test_C_on_the_command_line(tmp_path, capsys):
    poly = _square(tmp_path)
    assert cli.main(["-pq30C", str(poly)]) == 0
    out = capsys.readouterr()
    assert "Checks of the final mesh (-C):" in out.out
    assert "  constrained Delaunay (promised): yes" in out.out
    assert "  FEM-admissible (promised): yes" in out.out
    assert "warning" not in out.err


SQUARE_WITH_SEGMENT_POLY = """\
6 2 0 1
1 0 0 1
2 1 0 1
3 1 1 1
4 0 1 1
5 0.3 0.3 0
6 0.7 0.6 0
5 1
1 1 2 1
2 2 3 1
3 3 4 1
4 4 1 1
5 5 6 2
0
"""


def test_C_on_the_command_line_reports_offenders(tmp_path, capsys, broken_mesher):
    poly = tmp_path / "square_with_segment.poly"
    poly.write_text(SQUARE_WITH_SEGMENT_POLY)
    assert cli.main(["-pq30a0.02C", str(poly)]) == 0
    out = capsys.readouterr()
    assert "  constrained Delaunay (promised): no (" in out.out and "non-Delaunay edges)" in out.out
    assert "delmesh: warning: -C: the mesh is not constrained Delaunay (" in out.err
    assert "non-Delaunay edges; the first: non_delaunay [" in out.err


def test_C_in_the_compat_layer_warns(broken_mesher):
    with pytest.warns(MeshCheckWarning, match="not constrained Delaunay"):
        compat.triangulate(SQUARE, "pC")


# ---------------------------------------------------------------------------
# -X -i -F -l: accepted for compatibility, no effect, one warning
# ---------------------------------------------------------------------------

from delmesh.errors import CompatibilityWarning  # noqa: E402
from delmesh.options import NO_EFFECT_SWITCHES, SWITCH_HELP, Options  # noqa: E402


def test_no_effect_switches_say_so_in_the_help():
    lines = {line.split()[0]: line for line in SWITCH_HELP.splitlines() if line.startswith("  -")}
    for letter in "XiFl":
        assert "accepted for compatibility, no effect" in lines["-" + letter]
    assert set(NO_EFFECT_SWITCHES.values()) == set("XiFl")
    # no other switch is described so
    others = [line for key, line in lines.items() if key[1] not in "XiFl"]
    assert not any("no effect" in line for line in others)


def test_no_effect_switches_warn_once_and_change_nothing():
    pts = np.random.default_rng(5).random((300, 2))
    plain = delmesh.triangulate(pts, "q30")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        same = delmesh.triangulate(pts, "q30XiFl")
    compat_warnings = [w for w in caught if issubclass(w.category, CompatibilityWarning)]
    assert len(compat_warnings) == 1
    message = str(compat_warnings[0].message)
    assert message.startswith("-X -i -F -l: accepted for compatibility with Triangle, no effect")
    assert compat_warnings[0].filename == __file__  # points at the caller
    assert np.array_equal(same.points, plain.points) and np.array_equal(same.cells, plain.cells)


@pytest.mark.parametrize("letter", list("XiFl"))
def test_each_no_effect_switch_warns(letter):
    with pytest.warns(CompatibilityWarning, match=f"^-{letter}: accepted for compatibility"):
        delmesh.triangulate(SQUARE, "p" + letter)
    with pytest.warns(CompatibilityWarning, match=f"-{letter}: "):
        compat.triangulate(SQUARE, "p" + letter)


def test_no_warning_without_them():
    with warnings.catch_warnings():
        warnings.simplefilter("error", CompatibilityWarning)
        delmesh.triangulate(SQUARE, "pq30")
    assert Options.from_switches("pq30").no_effect_message() == ""


def test_no_misleading_advice_about_combining_them():
    advice = Options.from_switches("iFl").warnings()
    assert advice == ["-i -F -l: accepted for compatibility with Triangle, no effect "
                      "(in delmesh there is one triangulation algorithm)"]


def test_no_effect_switches_on_the_command_line(tmp_path, capsys):
    poly = _square(tmp_path)
    assert cli.main(["-pXl", str(poly)]) == 0
    err = capsys.readouterr().err
    assert err.count("delmesh: warning: -X -l: accepted for compatibility with Triangle, no effect") == 1
    assert cli.main(["-h"]) == 0
    out = capsys.readouterr().out
    assert "  -F         accepted for compatibility, no effect" in out


# ---------------------------------------------------------------------------
# the public API names what delmesh really raises and warns
# ---------------------------------------------------------------------------


def test_not_yet_implemented_error_is_gone_and_the_new_names_are_public():
    import delmesh.errors

    assert "NotYetImplementedError" not in delmesh.__all__
    assert not hasattr(delmesh.errors, "NotYetImplementedError")
    with pytest.raises(AttributeError):
        delmesh.NotYetImplementedError  # noqa: B018
    for name in ("SecondOrderMesh", "MeshCheckWarning", "CompatibilityWarning"):
        assert name in delmesh.__all__ and name in dir(delmesh)
    assert issubclass(delmesh.MeshCheckWarning, UserWarning)
    assert issubclass(delmesh.CompatibilityWarning, UserWarning)
    assert delmesh.SecondOrderMesh._fields == ("points", "cells", "point_markers", "point_attributes")


def test_C_on_the_command_line_with_refine(tmp_path, capsys):
    poly = _square(tmp_path)
    assert cli.main(["-pq30a0.05", str(poly)]) == 0
    capsys.readouterr()
    assert cli.main(["-rq30a0.01C", str(tmp_path / "square.1")]) == 0
    out = capsys.readouterr()
    assert "Checks of the final mesh (-C):" in out.out
    assert "  constrained Delaunay (promised): yes" in out.out
    assert "  Delaunay: " in out.out  # reported, not promised with -r
    assert "warning" not in out.err
    assert (tmp_path / "square.2.ele").is_file()
