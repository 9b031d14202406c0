"""One input layer (issue 17, item 1): the same bad input raises the same exception with
the same message through every entry point, and the same duplicate vertices give the
same warning.

Every expected message below is written out by hand: the test states what a user reads,
it does not take it from the code under test. Each bad input lists the entry points
that can express it (a Triangle file cannot hold NaN, and its parser rejects an index out
of range with the file's line, before the input layer sees it).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from fractions import Fraction
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np
import pytest

import delmesh
from delmesh import (DegenerateInputError, DuplicatePointsWarning, EmptyDomainError, Geometry, InvalidInputError,
                     OutsideDomainError)
from delmesh import cli
from delmesh.compat import triangle as compat
from delmesh.io import meshio_io, skfem_io
from delmesh.io import triangle_files as tf

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
SIDES = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
DICT_KEYS = ("vertices, vertex_markers, vertex_attributes, segments, segment_markers, holes, regions, triangles, "
             "triangle_attributes, triangle_max_area, neighbors, edges, edge_markers")


def square(**extra: Any) -> dict:
    return dict({"vertices": SQUARE.copy(), "segments": SIDES.copy()}, **extra)


@dataclass
class Bad:
    """A bad input: PyPI-triangle keys, switches, what must be raised, where it applies."""

    data: dict
    switches: str
    error: type
    message: str
    entries: tuple[str, ...]
    build: Callable[[Geometry], Any] | None = None  # the same input through Geometry's builder


POINTS = ("delaunay", "convex_hull", "voronoi", "compat.delaunay", "compat.convex_hull", "compat.voronoi",
          "triangulate(points)", "triangulate(dict)", "compat.triangulate", "Geometry.from_dict",
          "Geometry.add_points")
PSLG = ("triangulate(dict)", "compat.triangulate", "Geometry.from_dict")
MESH = ("triangulate(dict)", "compat.triangulate")

NAN_VERTEX = np.array([[0.0, 0.0], [1.0, 0.0], [np.nan, 1.0], [0.0, 1.0]])
INF_VERTEX = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, np.inf]])
TINY = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1e-300, 0.5]])
COLLINEAR = np.column_stack([np.arange(5.0), 2 * np.arange(5.0) + 1])
MESH_CW = {"vertices": SQUARE.copy(), "triangles": np.array([[0, 2, 1], [0, 2, 3]])}

BAD = {
    # vertices
    "nan vertex": Bad({"vertices": NAN_VERTEX}, "", InvalidInputError,
                      "vertices: vertex 2 has a non-finite coordinate [nan, 1.0]", POINTS),
    "inf vertex": Bad({"vertices": INF_VERTEX}, "", InvalidInputError,
                      "vertices: vertex 3 has a non-finite coordinate [0.0, inf]", POINTS),
    "vertices of 3 columns": Bad({"vertices": np.zeros((4, 3))}, "", InvalidInputError,
                                 "vertices: expected shape (n, 2), got (4, 3)", POINTS),
    "complex vertices": Bad({"vertices": SQUARE.astype(complex)}, "", InvalidInputError,
                            "vertices: complex numbers are not allowed", POINTS),
    "text vertices": Bad({"vertices": np.array([["a", "b"], ["c", "d"], ["e", "f"]])}, "", InvalidInputError,
                         "vertices: expected real numbers, got dtype <U1", POINTS),
    "magnitudes beyond the exact range": Bad(
        {"vertices": TINY}, "", InvalidInputError,
        "vertices: coordinates range in magnitude from 1e-300 to 1, more than 1e+130 apart, beyond the exact "
        "predicates' range; round the tiny coordinates to 0", POINTS + ("cli",)),
    "magnitudes beyond the exact range, -p": Bad(
        square(vertices=TINY), "p", InvalidInputError,
        "vertices: coordinates range in magnitude from 1e-300 to 1, more than 1e+130 apart, beyond the exact "
        "predicates' range; round the tiny coordinates to 0", PSLG + ("cli",)),
    "two vertices": Bad({"vertices": SQUARE[:2]}, "", DegenerateInputError,
                        "need at least 3 vertices to triangulate, got 2", POINTS + ("cli",)),
    "collinear vertices": Bad({"vertices": COLLINEAR}, "", DegenerateInputError,
                              "all 5 vertices (5 distinct) are collinear: there is no triangle", POINTS + ("cli",)),
    # (a Geometry merges the duplicates first: it has two vertices, a case above)
    "two distinct vertices": Bad({"vertices": np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0], [1.0, 1.0]])}, "",
                                 DegenerateInputError,
                                 "need at least 3 distinct vertices to triangulate, got 2 (of 4 vertices)",
                                 tuple(e for e in POINTS if not e.startswith("Geometry")) + ("cli",)),
    # markers and attributes
    "fractional vertex marker": Bad(square(vertex_markers=[1, 0.5, 0, 0]), "p", InvalidInputError,
                                    "vertex_markers: vertex 1 has a non-integer value 0.5", PSLG),
    "nan vertex marker": Bad(square(vertex_markers=[[1.0], [np.nan], [0.0], [0.0]]), "p", InvalidInputError,
                             "vertex_markers: vertex 1 has a non-integer value nan", PSLG),
    "too few vertex markers": Bad(square(vertex_markers=[1]), "p", InvalidInputError,
                                  "vertex_markers: expected shape (4,) or (4, 1), got (1,)", PSLG),
    "nan vertex attribute": Bad(square(vertex_attributes=[[1.0], [np.nan], [2.0], [3.0]]), "p", InvalidInputError,
                                "vertex_attributes: vertex 1 has a non-finite value nan", PSLG),
    # (the PyPI triangle drop-in ignores them, as PyPI triangle does: test_compat)
    "segment markers without segments": Bad({"vertices": SQUARE.copy(), "segment_markers": [1]}, "p",
                                            InvalidInputError,
                                            "segment_markers: expected shape (0,) or (0, 1), got (1,)",
                                            ("triangulate(dict)", "Geometry.from_dict")),
    "too many segment markers": Bad(square(segment_markers=[1, 2, 3, 4, 5]), "p", InvalidInputError,
                                    "segment_markers: expected shape (4,) or (4, 1), got (5,)", PSLG),
    # segments
    "segment out of range": Bad(square(segments=[[0, 1], [1, 7]]), "p", InvalidInputError,
                                "segments: segment 1 (1, 7) refers to vertex 7, out of range 0..3", PSLG),
    "negative segment end": Bad(square(segments=[[-1, 1]]), "p", InvalidInputError,
                                "segments: segment 0 (-1, 1) refers to vertex -1, out of range 0..3", PSLG),
    "fractional segment end": Bad(square(segments=[[0, 1.5]]), "p", InvalidInputError,
                                  "segments: segment 0 has a non-integer value 1.5", PSLG),
    "segments of 3 columns": Bad(square(segments=[[0, 1, 2]]), "p", InvalidInputError,
                                 "segments: expected shape (k, 2), got (1, 3)", PSLG),
    "boolean segments": Bad(square(segments=[[True, False]]), "p", InvalidInputError,
                            "segments: expected integers, got dtype bool", PSLG),
    # holes
    "nan hole": Bad(square(holes=[[np.nan, 0.5]]), "p", InvalidInputError,
                    "holes: hole 0 has a non-finite coordinate [nan, 0.5]", PSLG + ("Geometry.add",),
                    lambda g: g.add_hole(np.nan, 0.5)),
    "holes of 3 columns": Bad(square(holes=[[0.5, 0.5, 0.5]]), "p", InvalidInputError,
                              "holes: expected shape (h, 2), got (1, 3)", PSLG),
    # (the PyPI triangle drop-in ignores it, as PyPI triangle does: test_compat)
    "hole outside the domain": Bad(square(holes=[[5.0, 5.0]]), "p", OutsideDomainError,
                                   "holes: hole 0 at (5.0, 5.0) lies outside the domain",
                                   ("triangulate(dict)", "Geometry.from_dict", "Geometry.add", "cli"),
                                   lambda g: g.add_hole(5, 5)),
    # regions: all four values of a row
    "nan regional attribute": Bad(square(regions=[[0.5, 0.5, np.nan, 0.1]]), "pqA", InvalidInputError,
                                  "regions: region 0 has a non-finite attribute nan", PSLG + ("Geometry.add",),
                                  lambda g: g.add_region(0.5, 0.5, np.nan, 0.1)),
    "inf regional attribute": Bad(square(regions=[[0.5, 0.5, np.inf, 0.1]]), "pqA", InvalidInputError,
                                  "regions: region 0 has a non-finite attribute inf", PSLG + ("Geometry.add",),
                                  lambda g: g.add_region(0.5, 0.5, np.inf, 0.1)),
    "nan region maximum area": Bad(square(regions=[[0.5, 0.5, 1.0, np.nan]]), "pqa", InvalidInputError,
                                   "regions: region 0 has a non-finite maximum area nan", PSLG + ("Geometry.add",),
                                   lambda g: g.add_region(0.5, 0.5, 1, max_area=np.nan)),
    "inf region coordinate": Bad(square(regions=[[0.5, np.inf, 1.0, 0.1]]), "pqa", InvalidInputError,
                                 "regions: region 0 has a non-finite coordinate [0.5, inf]",
                                 PSLG + ("Geometry.add",), lambda g: g.add_region(0.5, np.inf, 1, 0.1)),
    "regions of 2 columns": Bad(square(regions=[[0.5, 0.5]]), "p", InvalidInputError,
                                "regions: expected shape (r, 4) or (r, 3), got (1, 2)", PSLG),
    "region point on a segment": Bad(square(regions=[[0.5, 0.0, 1.0, 0.1]]), "pA", InvalidInputError,
                                     "regions: region 0 at (0.5, 0.0) lies on a segment; move it inside",
                                     PSLG + ("Geometry.add", "cli"), lambda g: g.add_region(0.5, 0, 1, 0.1)),
    # the dict itself
    "misspelt key next to 'vertices'": Bad({"vertices": SQUARE.copy(), "segmnets": SIDES}, "p", InvalidInputError,
                                           f"input dict: unknown key(s) ['segmnets']; the keys are PyPI triangle's: "
                                           f"{DICT_KEYS}", PSLG),
    "no vertices": Bad({"segments": SIDES}, "p", InvalidInputError,
                       "input dict: no 'vertices' entry ((n, 2) coordinates)", PSLG),
    "nothing left after carving": Bad({"vertices": SQUARE.copy()}, "p", EmptyDomainError,
                                      "no triangle is left: the exterior (or a hole) reached every triangle, so the "
                                      "outer boundary is not closed by segments (use -c to keep the convex hull)",
                                      # (compat returns PyPI triangle's empty result instead, with a warning)
                                      ("triangulate(dict)", "Geometry.from_dict", "cli")),
    # meshes for -r
    "clockwise triangle, -r": Bad(MESH_CW, "r", InvalidInputError,
                                  "triangles: triangle 0 of the input mesh is not counterclockwise (1 such triangles)",
                                  MESH + ("triangulate(Grid)", "cli")),
    "triangle out of range, -r": Bad({"vertices": SQUARE.copy(), "triangles": [[0, 1, 9]]}, "r", InvalidInputError,
                                     "triangles: triangle 0 (0, 1, 9) refers to vertex 9, out of range 0..3",
                                     MESH + ("cli",)),
    "nan triangle area, -r": Bad({"vertices": SQUARE.copy(), "triangles": [[0, 1, 2], [0, 2, 3]],
                                  "triangle_max_area": [0.1, np.nan]}, "ra", InvalidInputError,
                                 "triangle_max_area: triangle 1 has a non-finite value nan", MESH),
    "no triangles, -r": Bad({"vertices": SQUARE.copy()}, "r", InvalidInputError,
                            "-r needs a mesh: the input dict must have 'vertices' and 'triangles'", MESH),
}


def _write_input(data: dict, switches: str, folder) -> str:
    """The Triangle files of ``data`` in ``folder``; returns the name the CLI is given."""
    if "triangles" in data:
        tf.write_node(folder / "in.node", data["vertices"])
        tf.write_ele(folder / "in.ele", data["triangles"])
        return str(folder / "in")
    if "p" not in switches:
        tf.write_node(folder / "in.node", data["vertices"])
        return str(folder / "in.node")
    tf.write_poly(folder / "in.poly", data.get("segments", np.zeros((0, 2), int)), holes=data.get("holes"),
                  regions=data.get("regions"), points=data["vertices"])
    return str(folder / "in.poly")


def _run_cli(bad: Bad, folder, capsys, status: int) -> str:
    """Run the command line on bad's input written to Triangle files; its stderr."""
    path = _write_input(bad.data, bad.switches, folder)
    got = cli.main([f"-{bad.switches}Q", path])
    err = capsys.readouterr().err
    assert got == status, err
    return err


def _grid(data: dict) -> delmesh.Grid:
    return delmesh.Grid(points=data["vertices"], cells=data["triangles"])


def _call(entry: str, bad: Bad) -> Callable[[], Any]:
    """The call of ``entry`` on ``bad``'s input (the CLI aside)."""
    d, switches, vertices = bad.data, bad.switches, bad.data.get("vertices")
    calls = {
        "delaunay": lambda: delmesh.delaunay(vertices),
        "convex_hull": lambda: delmesh.convex_hull(vertices),
        "voronoi": lambda: delmesh.voronoi(vertices),
        "compat.delaunay": lambda: compat.delaunay(vertices),
        "compat.convex_hull": lambda: compat.convex_hull(vertices),
        "compat.voronoi": lambda: compat.voronoi(vertices),
        "triangulate(points)": lambda: delmesh.triangulate(vertices, switches),
        "triangulate(dict)": lambda: delmesh.triangulate(d, switches),
        "compat.triangulate": lambda: compat.triangulate(d, switches),
        "Geometry.from_dict": lambda: delmesh.triangulate(Geometry.from_dict(d), switches),
        "Geometry.add_points": lambda: delmesh.triangulate(_added_points(vertices), switches),
        "Geometry.add": lambda: delmesh.triangulate(_built(bad), switches),
        "triangulate(Grid)": lambda: delmesh.triangulate(_grid(d), switches),
    }
    return calls[entry]


def _added_points(vertices) -> Geometry:
    g = Geometry()
    g.add_points(vertices)
    return g


def _built(bad: Bad) -> Geometry:
    """The square of bad.data through the builder, then bad.build's call."""
    g = Geometry()
    g.add_polygon(SQUARE)
    bad.build(g)
    return g


CASES = [pytest.param(name, entry, id=f"{name} | {entry}") for name, bad in BAD.items() for entry in bad.entries]


@pytest.mark.parametrize("name, entry", CASES)
def test_the_same_bad_input_raises_the_same_error_everywhere(name, entry, tmp_path, capsys):
    bad = BAD[name]
    if entry == "cli":
        assert f"delmesh: error: {bad.message}\n" in _run_cli(bad, tmp_path, capsys, cli.EXIT_ERROR)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DuplicatePointsWarning)
        with pytest.raises(bad.error) as caught:
            _call(entry, bad)()
    assert type(caught.value) is bad.error
    assert str(caught.value) == bad.message


DUPLICATE = "1 duplicate vertex(es) merged (first: vertex 3, same as vertex 2)"
WITH_DUPLICATE = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0], [1.0, 1.0]])
SQUARE_WITH_DUPLICATE = {"vertices": np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0], [0.0, 1.0]]),
                         "segments": np.array([[0, 1], [1, 2], [2, 4], [4, 0]])}
# (Geometry's builder methods merge vertices on purpose and say nothing: add_point returns
# the index of the vertex it merged into; Geometry.from_dict, a whole input, warns.)
DUPLICATES = {
    "points": Bad({"vertices": WITH_DUPLICATE}, "", DuplicatePointsWarning, DUPLICATE,
                  tuple(e for e in POINTS if e != "Geometry.add_points") + ("cli",)),
    "PSLG": Bad(SQUARE_WITH_DUPLICATE, "p", DuplicatePointsWarning, DUPLICATE, PSLG + ("cli",)),
    "quality mesh of points": Bad({"vertices": WITH_DUPLICATE}, "q", DuplicatePointsWarning, DUPLICATE,
                                  ("triangulate(points)", "triangulate(dict)", "compat.triangulate")),
}


@pytest.mark.parametrize("name, entry", [pytest.param(name, entry, id=f"{name} | {entry}")
                                         for name, bad in DUPLICATES.items() for entry in bad.entries])
def test_the_same_duplicates_give_the_same_warning_everywhere(name, entry, tmp_path, capsys):
    bad = DUPLICATES[name]
    if entry == "cli":
        err = _run_cli(bad, tmp_path, capsys, cli.EXIT_OK)
        assert err.count("duplicate") == 1 and f"delmesh: warning: {bad.message}\n" in err
        return
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _call(entry, bad)()
    said = [w for w in caught if issubclass(w.category, DuplicatePointsWarning)]
    assert [str(w.message) for w in said] == [bad.message]
    assert said[0].filename == __file__  # attributed to the caller's line, not delmesh's


def test_regions_keep_their_documented_no_bound():
    """A region's max_area <= 0 means "no bound" on every path, stored as -1."""
    g = Geometry()
    g.add_polygon(SQUARE)
    assert g.add_region(0.5, 0.5, 2, max_area=0.0) == 0
    g.add_region(0.5, 0.5, 3, max_area=-5)
    g.add_region(0.5, 0.5, 4)
    np.testing.assert_array_equal(g.regions[:, 3], [-1, -1, -1])
    d = square(regions=[[0.5, 0.5, 2.0, 0.0]])
    np.testing.assert_array_equal(Geometry.from_dict(d).regions, [[0.5, 0.5, 2.0, -1.0]])
    grid = delmesh.triangulate(d, "pqaA")
    assert set(grid.cell_regions.tolist()) == {2}
    assert len(grid.cells) == len(delmesh.triangulate(square(regions=[[0.5, 0.5, 2.0]]), "pqaA").cells)


def test_a_pypi_result_passed_back_is_not_an_unknown_key():
    """PyPI triangle's output keys (neighbors, edges, ...) are its vocabulary too."""
    out = compat.triangulate(square(), "pen")
    assert {"neighbors", "edges", "edge_markers", "triangles"} <= set(out)
    assert len(compat.triangulate(out, "p")["triangles"]) == len(out["triangles"])
    assert len(Geometry.from_dict(out).points) == len(out["vertices"])


@pytest.mark.parametrize("rows", [3, 1000])  # (small tables are read in Python, large ones by numpy)
def test_index_ranges_are_checked_alike_in_small_and_large_tables(rows):
    n = rows + 1
    vertices = np.column_stack([np.arange(n, dtype=float), np.arange(n, dtype=float) ** 2])
    segments = np.column_stack([np.arange(rows), np.arange(1, n)])
    segments[-1, 1] = n + 4
    with pytest.raises(InvalidInputError) as caught:
        delmesh.triangulate({"vertices": vertices, "segments": segments}, "p")
    assert str(caught.value) == (f"segments: segment {rows - 1} ({rows - 1}, {n + 4}) refers to vertex {n + 4}, "
                                 f"out of range 0..{n - 1}")
    segments[-1, 1] = -2
    with pytest.raises(InvalidInputError, match=rf"^segments: segment {rows - 1} .* refers to vertex -2, out of"):
        delmesh.triangulate({"vertices": vertices, "segments": segments}, "p")


# --------------------------------------------------------------------------
# Meshes from other tools, and the functions that take a Grid
# --------------------------------------------------------------------------

TRIANGLES = np.array([[0, 1, 2], [0, 2, 3]])


def _meshio_mesh(points, cells, **cell_data):
    meshio = pytest.importorskip("meshio")
    return meshio.Mesh(np.column_stack([points, np.zeros(len(points))]), [("triangle", cells)],
                       cell_data={key: [np.asarray(v)] for key, v in cell_data.items()})


def _skfem_grid(points, cells, **_):
    skfem = pytest.importorskip("skfem")
    return delmesh.Grid.from_skfem(skfem.MeshTri(np.array(points, float).T, np.array(cells).T, sort_t=False))


# The same bad mesh made into a Grid three ways: the constructor, from a meshio.Mesh, from
# a scikit-fem MeshTri. Before, meshio_io said "<mesh>: not a planar mesh in the xy plane:
# z ranges over [0, 0]" for a NaN x and "<mesh>: triangle cells refer to points outside
# 0..3" for an index out of range, and "<mesh>: cell data 'region' must be integers".
GRID_MAKERS = {
    "Grid": lambda points, cells, **kw: delmesh.Grid(points=points, cells=cells, **kw),
    "Grid.from_meshio": lambda points, cells, **kw: delmesh.Grid.from_meshio(
        _meshio_mesh(points, cells, **({"region": kw["cell_regions"]} if "cell_regions" in kw else {}))),
    "Grid.from_skfem": _skfem_grid,
}
BAD_MESHES = {
    "nan coordinate": (dict(points=NAN_VERTEX, cells=TRIANGLES),
                       "Grid.points: point 2 has a non-finite coordinate [nan, 1.0]", tuple(GRID_MAKERS)),
    "cell index out of range": (dict(points=SQUARE, cells=np.array([[0, 1, 2], [0, 2, 9]])),
                                "Grid.cells: cell 1 (0, 2, 9) refers to vertex 9, out of range 0..3",
                                ("Grid", "Grid.from_meshio")),
    "fractional region": (dict(points=SQUARE, cells=TRIANGLES, cell_regions=np.array([1.0, 2.5])),
                          "Grid.cell_regions: cell 1 has a non-integer value 2.5", ("Grid", "Grid.from_meshio")),
}


@pytest.mark.parametrize("name, entry", [pytest.param(name, entry, id=f"{name} | {entry}")
                                         for name, (_, _, entries) in BAD_MESHES.items() for entry in entries])
def test_the_same_bad_mesh_gives_the_same_error_on_every_path_to_a_grid(name, entry):
    args, message, _ = BAD_MESHES[name]
    with pytest.raises(InvalidInputError) as caught:
        GRID_MAKERS[entry](**args)
    assert str(caught.value) == message


def _unit_grid() -> delmesh.Grid:
    return delmesh.Grid.tensor([0.0, 0.5, 1.0], [0.0, 0.5, 1.0])


# Bad arguments of the functions that take a Grid, each through the input layer's rules
# (inputs.real / positive / count / indices / grid). Before: "delta: nan is not a finite
# number", "improve: size must be positive and finite, got nan", "improve: fixed: vertex
# number out of range 0..8", "improve: fixed must be vertex numbers (integers) or a boolean
# mask", "t_end: nan is not finite", "expected a delmesh.Grid, got ndarray" (fvm).
BAD_ARGUMENTS = {
    "fvm.solve, nan delta": (lambda: delmesh.fvm.solve(_unit_grid(), delta=np.nan, bc={1: delmesh.fvm.Dirichlet(0)}, default_bc=delmesh.fvm.Neumann(0.0)),
                             "delta must be finite, got nan"),
    "fvm.solve, negative delta": (lambda: delmesh.fvm.solve(_unit_grid(), delta=-1.0,
                                                            bc={1: delmesh.fvm.Dirichlet(0)}, default_bc=delmesh.fvm.Neumann(0.0)),
                                  "delta must be positive, got -1.0"),
    "fvm.solve, nan source": (lambda: delmesh.fvm.solve(_unit_grid(), f=np.nan, bc={1: delmesh.fvm.Dirichlet(0)}, default_bc=delmesh.fvm.Neumann(0.0)),
                              "f must be finite, got nan"),
    "fvm.solve_transient, nan t_end": (lambda: delmesh.fvm.solve_transient(
        _unit_grid(), u0=0.0, t_end=np.nan, dt=0.1, bc={1: delmesh.fvm.Dirichlet(0)}, default_bc=delmesh.fvm.Neumann(0.0)), "t_end must be finite, got nan"),
    "fvm.solve, not a grid": (lambda: delmesh.fvm.solve(np.zeros((3, 2))), "fvm: expected a delmesh.Grid, got ndarray"),
    "improve, nan size": (lambda: delmesh.improve(_unit_grid(), size=np.nan), "improve: size must be finite, got nan"),
    "improve, negative size": (lambda: delmesh.improve(_unit_grid(), size=-2.0),
                               "improve: size must be positive, got -2.0"),
    "improve, fixed vertex out of range": (lambda: delmesh.improve(_unit_grid(), fixed=[0, 9]),
                                           "improve: fixed: entry 1 refers to vertex 9, out of range 0..8"),
    "improve, fractional fixed vertex": (lambda: delmesh.improve(_unit_grid(), fixed=[0.5]),
                                         "improve: fixed: entry 0 has a non-integer value 0.5"),
    "improve, negative iterations": (lambda: delmesh.improve(_unit_grid(), iterations=-1),
                                     "improve: iterations must be >= 0, got -1"),
    "improve, not a grid": (lambda: delmesh.improve(np.zeros((3, 2))), "improve: expected a delmesh.Grid, got ndarray"),
    "restricted_voronoi, not a grid": (lambda: delmesh.restricted_voronoi(np.zeros((3, 2))),
                                       "restricted_voronoi: expected a delmesh.Grid, got ndarray"),
}


@pytest.mark.parametrize("name", list(BAD_ARGUMENTS))
def test_bad_arguments_of_the_grid_functions_are_checked_by_the_input_layer(name):
    call, message = BAD_ARGUMENTS[name]
    with pytest.raises(InvalidInputError) as caught:
        call()
    assert str(caught.value) == message


def _grid_look_alike():
    """An object with every field of a Grid that is not one (its arrays never checked)."""
    grid = _unit_grid()
    return SimpleNamespace(**{name: getattr(grid, name) for name in (
        "points", "cells", "bfaces", "cell_regions", "bface_regions", "point_markers", "point_attributes",
        "cell_attributes")})


@pytest.mark.parametrize("name, call", [
    ("restricted_voronoi", lambda g: delmesh.restricted_voronoi(g)),
    ("improve", lambda g: delmesh.improve(g)),
    ("fvm", lambda g: delmesh.fvm.solve(g, delta=1.0, f=1.0)),
    ("to_skfem", lambda g: skfem_io.to_skfem(g)),
    ("write", lambda g: meshio_io.write(g, "never-written.vtu")),
])
def test_an_object_with_a_grids_fields_is_not_taken_for_a_grid(name, call):
    """Only a Grid is taken where a Grid is expected: a look-alike got TypeError or
    AttributeError from deep inside (restricted_voronoi, fvm, improve, to_skfem)."""
    with pytest.raises(InvalidInputError) as caught:
        call(_grid_look_alike())
    assert str(caught.value) == f"{name}: expected a delmesh.Grid, got SimpleNamespace"


def test_improve_takes_any_real_size():
    """A constant size is any real number (a Fraction as well as a float), as the other
    number rules take them."""
    assert delmesh.improve(_unit_grid(), size=Fraction(1, 2)).n_points == 9
    with pytest.raises(InvalidInputError, match="improve: size must be positive, got -0.5"):
        delmesh.improve(_unit_grid(), size=Fraction(-1, 2))



@pytest.mark.parametrize("scale, switches", [(1e299, "q"), (1e299, "q23.6a0.16328"), (1e200, "p"), (1e-200, "p"),
                                             (1e-200, "pq30")])
def test_segments_and_refinement_refuse_coordinates_beyond_their_range(scale, switches):
    """Coordinates near 1e300 gave a bare OverflowError or 'negative dimensions' from
    refinement, 'segment recovery failed' from -p; at 1e-200 two crossing segments lost
    their crossing vertex and -p returned a mesh without one of them, silently. Point
    sets without refinement have no such limit."""
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.2, 0.3], [0.7, 0.6], [0.1, 0.8], [0.9, 0.2]]) * scale
    d = {"vertices": square, "segments": [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [6, 7]]}
    if "p" not in switches:
        d = {"vertices": square}
    for call in (lambda: delmesh.triangulate(d, switches), lambda: compat.triangulate(d, switches)):
        with pytest.raises(InvalidInputError, match=r"meshing with segments or refinement needs magnitudes up to "
                                                    r"1e\+150 and an extent of at least 1e-150"):
            call()
    assert delmesh.triangulate({"vertices": square}).n_cells == 10  # the points' Delaunay triangulation
