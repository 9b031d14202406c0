"""delmesh.compat.triangle offers PyPI ``triangle`` (20250106)'s whole public surface.

Scripts written for PyPI triangle's documentation examples (get_data, triangulate,
compare, plot, voronoi) run unchanged with ``import delmesh.compat.triangle as tr``:

- every public name of PyPI triangle exists here, with the same parameters;
- get_data returns what PyPI triangle's returns for each of Triangle's samples, and
  delmesh's own samples without PyPI triangle;
- triangulate's result has PyPI triangle's keys and dtypes for the same switches (the
  counts of triangles differ legitimately and are not compared);
- plot draws the same artists as PyPI triangle's plot, from the same dict;
- doc-style scripts run through the drop-in on matplotlib's Agg backend, and what they
  draw is checked against the dicts they drew.

The tests that need PyPI triangle skip without it. PyPI triangle is only given input it
handles (it crashes the interpreter on some, e.g. -ra without areas).
"""
from __future__ import annotations

import importlib.metadata
import inspect
import os
import subprocess
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import pytest

import delmesh.compat.triangle as compat
from delmesh.errors import InvalidInputError, TriangleFileError
from naive import containing_triangle, triangle_areas

try:
    import triangle as pypi
except ImportError:  # the tests of delmesh's own samples still run
    pypi = None

needs_pypi = pytest.mark.skipif(pypi is None, reason="PyPI triangle is not installed")

OWN_SAMPLES = ["square_hole", "ring_regions", "sunflower"]


def _pypi_data_folder() -> Path | None:
    try:
        return Path(importlib.metadata.distribution("triangle").locate_file("triangle/data"))
    except importlib.metadata.PackageNotFoundError:
        return None


def _pypi_sample_names() -> list[str]:
    """The samples in PyPI triangle's data folder: its files' names less the kind."""
    folder = _pypi_data_folder()
    if folder is None or not folder.is_dir():
        return []
    return sorted({p.name.rsplit(".", 1)[0] for p in folder.iterdir()
                   if p.suffix in (".node", ".ele", ".poly", ".area", ".edge", ".neigh")})


PYPI_SAMPLES = _pypi_sample_names()


@pytest.fixture
def plt():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")  # never a window in the tests
    import matplotlib.pyplot as pyplot

    yield pyplot
    pyplot.close("all")


def assert_same_dict(ours: dict, theirs: dict, skip: tuple[str, ...] = ()):
    assert set(ours) == set(theirs)
    for key in theirs:
        assert ours[key].dtype == theirs[key].dtype, key
        assert ours[key].shape == theirs[key].shape, key
        if key not in skip:
            assert np.array_equal(ours[key], theirs[key]), key


def unique_edges(triangles) -> set:
    tris = np.asarray(triangles)[:, :3]
    return {tuple(sorted((int(t[i]), int(t[(i + 1) % 3])))) for t in tris for i in range(3)}


# ---------------------------------------------------------------------------
# the public surface
# ---------------------------------------------------------------------------


def pypi_public_names() -> list[str]:
    """PyPI triangle's public names, by this rule: the names of dir(triangle) that do
    not start with an underscore, less those bound to a module (its submodules core,
    data, tri, version; ``plot`` is a submodule too, but the package binds the name to
    the function, which is kept)."""
    return [name for name in dir(pypi)
            if not name.startswith("_") and not isinstance(getattr(pypi, name), types.ModuleType)]


@needs_pypi
def test_every_public_name_of_pypi_triangle_exists():
    names = pypi_public_names()
    assert {"triangulate", "get_data", "plot", "compare", "comparev", "show_data", "load", "loads"} <= set(names)
    for name in names:
        assert hasattr(compat, name), name
        ours, theirs = getattr(compat, name), getattr(pypi, name)
        assert callable(ours) == callable(theirs), name
        assert name in compat.__all__, name
        if callable(theirs):
            # the same parameters (names, kinds, defaults), so that calls by keyword work
            p_ours = [(p.name, p.kind, p.default) for p in inspect.signature(ours).parameters.values()]
            p_theirs = [(p.name, p.kind, p.default) for p in inspect.signature(theirs).parameters.values()]
            assert p_ours == p_theirs, name


def test_surface_without_pypi_triangle():
    """The names that scripts of PyPI triangle's examples use are there (also without PyPI triangle)."""
    for name in ("triangulate", "delaunay", "convex_hull", "voronoi", "load", "loads", "get_data",
                 "plot", "compare", "comparev", "show_data"):
        assert callable(getattr(compat, name)), name
        assert getattr(compat, name).__doc__, name


def _run_python(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_import_imports_neither_matplotlib_nor_pypi_triangle():
    out = _run_python("import sys, delmesh.compat.triangle as tr\n"
                      "d = tr.get_data('square_hole')\n"
                      "print(sorted(m for m in ('matplotlib', 'triangle', 'triangle.core') if m in sys.modules))")
    assert out == "[]"


@needs_pypi
def test_get_data_of_triangles_samples_does_not_import_pypi_triangle():
    out = _run_python("import sys, delmesh.compat.triangle as tr\n"
                      "d = tr.get_data('A'); v = tr.get_data('dots.1.v')\n"
                      "print(len(d['vertices']), len(v['ray_origins']), 'triangle' in sys.modules)")
    assert out == "29 11 False"


# ---------------------------------------------------------------------------
# get_data
# ---------------------------------------------------------------------------

# la.1.poly's region lines have two values after x y; PyPI triangle's loader reads that
# section as if each line had one and shifts the numbers between rows (its second row
# is [2, 25, 0, -0.1] where the file says region 2 is at (25, -0.1)). delmesh reads the
# file's rows; the test checks them against the file below instead.
GARBLED_BY_PYPI = {"la.1": ("regions",)}


@needs_pypi
@pytest.mark.skipif(not PYPI_SAMPLES, reason="PyPI triangle's data folder is missing")
@pytest.mark.parametrize("name", PYPI_SAMPLES)
def test_get_data_matches_pypi(name):
    skip = GARBLED_BY_PYPI.get(name, ())
    assert_same_dict(compat.get_data(name), pypi.get_data(name), skip=skip)


@needs_pypi
def test_every_sample_of_pypi_triangle_is_tested():
    expected = {"A", "bbox.1", "box", "diamond_02_00009", "diamond_02_00009.1.v", "dots", "dots.1.v",
                "double_hex", "ell", "face", "greenland", "la", "spiral"}
    assert expected <= set(PYPI_SAMPLES)


@needs_pypi
def test_get_data_la_1_regions_as_in_the_file():
    regions = compat.get_data("la.1")["regions"]
    lines = (_pypi_data_folder() / "la.1.poly").read_text().split("\n")
    rows = [line.split() for line in lines if line.strip() and not line.lstrip().startswith("#")][-6:]
    assert np.array_equal(regions, np.array([[float(v) for v in row[1:]] for row in rows]))
    assert regions[1, :2].tolist() == [25.0, -0.1]


@needs_pypi
def test_get_data_voronoi_sample():
    """A sample's .v.node / .v.edge: finite edges, and rays as origins and directions."""
    v = compat.get_data("diamond_02_00009.1.v")
    assert sorted(v) == ["edges", "ray_directions", "ray_origins", "vertices"]
    assert v["edges"].shape == (16, 2) and v["ray_origins"].shape == (4, 1)
    # "3  1  -1  -1  0" in the 1-based file: a ray from vertex 0 towards -x
    assert v["ray_origins"][0, 0] == 0 and v["ray_directions"][0].tolist() == [-1.0, 0.0]
    assert (v["edges"] >= 0).all()


def test_own_samples():
    square = compat.get_data("square_hole")
    assert square["vertices"].shape == (8, 2) and square["vertices"][2].tolist() == [4.0, 4.0]
    assert square["vertex_markers"].ravel().tolist() == [1, 1, 1, 1, 2, 2, 2, 2]
    assert square["segments"].dtype == np.int32 and square["segments"][0].tolist() == [0, 1]
    assert square["holes"].tolist() == [[2.0, 2.0]]
    ring = compat.get_data("ring_regions")
    assert ring["vertices"].shape == (24, 2) and ring["segments"].shape == (26, 2)
    assert ring["regions"].tolist() == [[0.0, 1.5, 1.0, 0.05], [0.0, -1.5, 2.0, 0.2]]
    radii = np.hypot(*ring["vertices"].T)
    assert np.allclose(ring["vertex_attributes"].ravel(), radii, atol=1e-11)
    flower = compat.get_data("sunflower")
    assert flower["vertices"].shape == (40, 2) and np.hypot(*flower["vertices"].T).max() < 1
    assert flower["vertex_attributes"].ravel().tolist() == list(range(40))


def test_own_samples_mesh():
    square = compat.triangulate(compat.get_data("square_hole"), "pq")
    p = square["vertices"][square["triangles"]]
    assert triangle_areas(p).sum() == pytest.approx(12.0)
    centroids = p.mean(axis=1)
    assert not ((abs(centroids - 2) < 1).all(axis=1)).any()  # nothing in the hole
    ring = compat.triangulate(compat.get_data("ring_regions"), "pqaA")
    p = ring["vertices"][ring["triangles"]]
    areas, centroids = triangle_areas(p), p.mean(axis=1)
    assert areas.sum() == pytest.approx(9.0)  # 3 R^2 - 3 r^2 for regular 12-gons
    attribute = ring["triangle_attributes"].ravel()
    assert set(attribute) == {1.0, 2.0}
    assert np.array_equal(attribute == 1.0, centroids[:, 1] > 0)  # the upper half is region 1
    assert areas[attribute == 1.0].max() <= 0.05 and areas[attribute == 2.0].max() <= 0.2
    pts, edges, origins, directions = compat.voronoi(compat.get_data("sunflower")["vertices"])
    assert len(origins) == len(directions) > 0 and len(edges) > 0


def test_get_data_unknown_name_says_where_it_looked():
    with pytest.raises(FileNotFoundError) as info:
        compat.get_data("no_such_sample")
    message = str(info.value)
    assert "no_such_sample" in message and "square_hole" in message
    assert str(Path(compat.__file__).parent / "data") in message
    folder = _pypi_data_folder()
    if folder is not None:
        assert str(folder) in message
    for bad in ("", "../square_hole", "square_hole.poly"):
        with pytest.raises(FileNotFoundError):
            compat.get_data(bad)


def test_get_data_without_pypi_triangle(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    assert len(compat.get_data("square_hole")["vertices"]) == 8
    with pytest.raises(FileNotFoundError, match="not installed"):
        compat.get_data("A")


# ---------------------------------------------------------------------------
# loads: Voronoi files and the regions rule
# ---------------------------------------------------------------------------

SQUARE_POLY = "4 2 0 0\n1 0 0\n2 1 0\n3 1 1\n4 0 1\n4 0\n1 1 2\n2 2 3\n3 3 4\n4 4 1\n0\n"


def test_loads_region_lines():
    """One value after x y: an area bound, attribute 0 (PyPI triangle's reading); two
    values: attribute and area bound."""
    one = compat.loads(poly=SQUARE_POLY + "2\n1 0.2 0.2 0.5\n2 0.7 0.7 0.25 # comment\n")
    assert one["regions"].tolist() == [[0.2, 0.2, 0.0, 0.5], [0.7, 0.7, 0.0, 0.25]]
    two = compat.loads(poly=SQUARE_POLY + "1\n1 0.2 0.2 7 0.5\n\n# the end\n")
    assert two["regions"].tolist() == [[0.2, 0.2, 7.0, 0.5]]
    if pypi is not None:
        text = SQUARE_POLY + "2\n1 0.2 0.2 0.5\n2 0.7 0.7 0.25\n"
        assert_same_dict(compat.loads(poly=text), pypi.loads(poly=text))


def test_loads_voronoi_files():
    node = "3 2 0 0\n1 0 0\n2 1 0\n3 0 1\n"
    edge = "4 0\n1 1 2\n2 2 3\n3 1 -1 -1 0\n4 3 -1 0 2.5\n"
    v = compat.loads(node=node, edge=edge)
    assert v["edges"].tolist() == [[0, 1], [1, 2]] and v["edges"].dtype == np.int32
    assert v["ray_origins"].tolist() == [[0], [2]] and v["ray_origins"].dtype == np.int32
    assert v["ray_directions"].tolist() == [[-1.0, 0.0], [0.0, 2.5]]
    if pypi is not None:
        assert_same_dict(v, pypi.loads(node=node, edge=edge))
    with pytest.raises(TriangleFileError, match="v.node"):
        compat.loads(edge=edge)
    with pytest.raises(TriangleFileError):
        compat.loads(node=node, edge="1 0\n1 1 5 -1 0\n")  # a ray must end in -1


@needs_pypi
@pytest.mark.parametrize("name", ["dots.1.v", "diamond_02_00009.1.v"])
def test_loads_voronoi_sample_matches_pypi(name):
    folder = _pypi_data_folder()
    node, edge = (folder / f"{name}.node").read_text(), (folder / f"{name}.edge").read_text()
    assert_same_dict(compat.loads(node=node, edge=edge), pypi.loads(node=node, edge=edge))
    assert_same_dict(compat.load(str(folder), name), pypi.load(str(folder), name))


# ---------------------------------------------------------------------------
# triangulate: PyPI triangle's keys and dtypes
# ---------------------------------------------------------------------------


def _attributed_square() -> dict:
    """A square with a square hole, two regions (one without an area bound), two vertex
    attributes, vertex and segment markers: every optional input key."""
    return dict(
        vertices=np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 1], [2, 1], [2, 2], [1, 2], [3, 3]], float),
        segments=np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]]),
        holes=np.array([[1.5, 1.5]]), regions=np.array([[3.5, 0.5, 7.0, 0.5], [0.5, 3.5, 2.0, -1]]),
        vertex_attributes=np.arange(18.0).reshape(9, 2), vertex_markers=np.arange(9).reshape(-1, 1),
        segment_markers=np.arange(8).reshape(-1, 1) + 10)


def _inputs() -> dict:
    cases = {name: compat.get_data(name) for name in OWN_SAMPLES}
    cases["attributed square"] = _attributed_square()
    if pypi is not None:
        for name in ("dots", "A", "la", "face", "box"):
            cases[name] = pypi.get_data(name)
    return cases


INPUTS = _inputs()
POINT_SETS = {name for name, d in INPUTS.items() if "segments" not in d}
SWITCHES = ["", "p", "pq", "pq30a0.1", "pqa0.1A", "pe", "pn", "pen", "pc", "pA", "pqAo2", "peo2",
            "pj", "pz", "pDq", "pY", "pNP", "pE", "pB", "pv", "c", "cv", "v", "cen", "ceB", "cnN"]


def layout(d: dict) -> dict:
    """Each key's dtype and its shape less the number of rows."""
    return {key: (value.dtype.str, value.shape[1:]) for key, value in d.items()}


def _both(tri: dict, opts: str) -> tuple[dict, dict]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # -p on a point set: no triangle is left
        return compat.triangulate(tri, opts), pypi.triangulate(tri, opts)


def assert_consistent(out: dict):
    """Row counts that belong together agree."""
    for rows, keys in (("vertices", ("vertex_markers", "vertex_attributes")),
                       ("triangles", ("triangle_attributes", "neighbors")),
                       ("segments", ("segment_markers",)), ("edges", ("edge_markers",))):
        for key in keys:
            if key in out and rows in out:
                assert len(out[key]) == len(out[rows]), key


# a point set meshed as a PSLG has no triangles left: 'p' and 'pj' are enough of those
TRIANGULATE_CASES = [(name, opts) for name in sorted(INPUTS) for opts in SWITCHES
                     if not (name in POINT_SETS and "p" in opts and opts not in ("p", "pj"))]


@needs_pypi
@pytest.mark.parametrize(("name", "opts"), TRIANGULATE_CASES)
def test_triangulate_keys_and_dtypes_match_pypi(name, opts):
    tri = INPUTS[name]
    ours, theirs = _both(tri, opts)
    assert layout(ours) == layout(theirs)
    assert_consistent(ours)
    for key in ("holes", "regions"):  # handed back as given
        if key in theirs:
            assert np.array_equal(ours[key], theirs[key]), key


def _refinable() -> dict:
    cases = {}
    for name in ("ring_regions", "attributed square"):
        mesh = compat.triangulate(INPUTS[name], "pqA")
        cases[name] = mesh
        two = mesh["triangle_attributes"]
        cases[name + ", two attribute columns"] = dict(mesh, triangle_attributes=np.column_stack([two, 10 - two]))
        cases[name + ", areas"] = dict(mesh, triangle_max_area=np.full((len(mesh["triangles"]), 1), 0.3))
    if pypi is not None:
        for name in ("A.1", "bbox.1", "face.1", "la.1", "ell", "spiral.1"):
            cases[name] = pypi.get_data(name)
    return cases


REFINABLE = _refinable()
REFINE_SWITCHES = ["r", "rq", "ra0.1", "rp", "rpq", "rA", "rpA", "rn", "re", "rpe", "rj", "ro2", "rpnev"]


# (-ra and -rpa only with per-triangle areas: PyPI triangle crashes without them)
REFINE_CASES = [(name, opts) for name in sorted(REFINABLE) for opts in REFINE_SWITCHES + ["ra", "rpa"]
                if opts not in ("ra", "rpa") or "triangle_max_area" in REFINABLE[name]]


@needs_pypi
@pytest.mark.parametrize(("name", "opts"), REFINE_CASES)
def test_refine_keys_and_dtypes_match_pypi(name, opts):
    tri = REFINABLE[name]
    ours, theirs = _both(tri, opts)
    assert layout(ours) == layout(theirs)
    assert_consistent(ours)


@pytest.mark.parametrize("opts", ["r", "rq", "rpa0.05", "rpA"])
@pytest.mark.parametrize("name", ["ring_regions", "ring_regions, two attribute columns",
                                  "attributed square, two attribute columns"])
def test_refine_passes_triangle_attributes_on(name, opts):
    """With -r each new triangle has the attributes (all columns) of the input triangle it
    lies in, as Triangle; -A does not replace them."""
    tri = REFINABLE[name]
    out = compat.triangulate(tri, opts)
    attrs = out["triangle_attributes"]
    assert attrs.shape == (len(out["triangles"]), tri["triangle_attributes"].shape[1])
    centroids = out["vertices"][out["triangles"]].mean(axis=1)
    parents = containing_triangle(tri["vertices"], tri["triangles"], centroids)
    assert min(parents) >= 0
    assert np.array_equal(attrs, tri["triangle_attributes"][parents])


def test_refine_without_triangle_attributes_has_none():
    mesh = compat.triangulate(INPUTS["ring_regions"], "pq")
    for opts in ("r", "rpA", "rqA"):
        assert "triangle_attributes" not in compat.triangulate(mesh, opts)


def test_empty_result_with_jettison_has_no_vertices():
    with pytest.warns(compat.EmptyMeshWarning):
        out = compat.triangulate(INPUTS["sunflower"], "pj")
    assert out == {}
    with pytest.warns(compat.EmptyMeshWarning):
        out = compat.triangulate(INPUTS["sunflower"], "p")
    assert sorted(out) == ["vertex_attributes", "vertex_markers", "vertices"]


# ---------------------------------------------------------------------------
# plot: the same artists as PyPI triangle's
# ---------------------------------------------------------------------------


def _hex(color) -> str:
    from matplotlib.colors import to_hex

    return to_hex(color, keep_alpha=True)


def describe(ax, rays: int = 0) -> dict:
    """What a picture is made of: its artists in order (kind, colours, markers, widths,
    coordinates), its texts, limits, aspect and axes. The last ``rays`` line patches are
    a Voronoi diagram's rays: where they start and their direction (PyPI triangle draws
    them to 100 times the direction, delmesh past the picture's edge)."""
    import matplotlib.markers as mmarkers

    def marker(collection):
        path = collection.get_paths()[0]
        for name in ("o", "x", "*", "."):
            style = mmarkers.MarkerStyle(name)
            ref = style.get_path().transformed(style.get_transform())
            if ref.vertices.shape == path.vertices.shape and np.allclose(ref.vertices, path.vertices):
                return name
        return "?"

    artists = []
    ray_patches = ax.patches[len(ax.patches) - rays:] if rays else []
    for a in ax.get_children():
        kind = type(a).__name__
        if kind == "PathCollection":
            artists.append((kind, marker(a), tuple(_hex(c) for c in a.get_facecolor()),
                            tuple(a.get_linewidths()), a.get_zorder(),
                            np.round(np.asarray(a.get_offsets(), float), 12).tolist()))
        elif kind == "Polygon":
            start, end = a.get_xy()[:2]
            if any(a is ray for ray in ray_patches):
                where = [np.round(start, 12).tolist(), np.round((end - start) / np.hypot(*(end - start)), 9).tolist()]
            else:  # a segment or an edge: its two ends
                where = sorted(np.round([start, end], 12).tolist())
            artists.append((kind, _hex(a.get_facecolor()), _hex(a.get_edgecolor()), a.get_linewidth(),
                            a.get_zorder(), where))
        elif kind == "Line2D":
            x, y = a.get_data()
            artists.append((kind, a.get_linestyle(), a.get_marker(), _hex(a.get_color()), a.get_linewidth(),
                            a.get_zorder(), len(x), int(np.isnan(np.asarray(x, float)).sum())))
        elif kind == "Text" and a.get_text():
            artists.append((kind, a.get_text(), a.get_color(), a.get_zorder(), a.get_horizontalalignment(),
                            a.get_verticalalignment(), np.round(a.get_position(), 12).tolist()))
    return dict(artists=artists, xlim=np.round(ax.get_xlim(), 9).tolist(), ylim=np.round(ax.get_ylim(), 9).tolist(),
                aspect=ax.get_aspect(), adjustable=ax.get_adjustable(),
                autoscale=(ax.get_autoscalex_on(), ax.get_autoscaley_on()),
                axes_shown=(ax.xaxis.get_visible(), ax.yaxis.get_visible()))


def ray_count(d: dict) -> int:
    """How many rays plot draws for the dict d."""
    return len(d["ray_origins"]) if "edges" in d and "ray_origins" in d and "ray_directions" in d else 0


def _drawn(plt, module, d: dict) -> dict:
    fig, ax = plt.subplots()
    module.plot(ax, **d)
    described = describe(ax, ray_count(d))
    plt.close(fig)
    return described


def _plot_cases() -> dict:
    cases = {name: compat.get_data(name) for name in OWN_SAMPLES}
    cases["ring_regions pqaA"] = compat.triangulate(cases["ring_regions"], "pqaA")
    cases["square_hole pqe"] = compat.triangulate(cases["square_hole"], "pqe")
    v = compat.voronoi(cases["sunflower"]["vertices"])
    cases["sunflower voronoi"] = dict(vertices=v[0], edges=v[1], ray_origins=v[2], ray_directions=v[3])
    cases["attributed square pA"] = compat.triangulate(_attributed_square(), "pA")
    if pypi is not None:
        for name in PYPI_SAMPLES:
            if name != "greenland":  # 64125 triangles: slow to draw, nothing new
                cases[name] = pypi.get_data(name)
        cases["la pqA (PyPI's mesh)"] = pypi.triangulate(pypi.get_data("la"), "pqA")
        cases["face pe (PyPI's mesh)"] = pypi.triangulate(pypi.get_data("face"), "pe")
    return cases


PLOT_CASES = _plot_cases()


@needs_pypi
@pytest.mark.parametrize("name", sorted(PLOT_CASES))
def test_plot_draws_what_pypi_draws(plt, name):
    d = PLOT_CASES[name]
    assert _drawn(plt, compat, d) == _drawn(plt, pypi, d)


@needs_pypi
@pytest.mark.parametrize("pair", ["input and mesh", "different extents"])
def test_compare_and_comparev_lay_out_as_pypi(plt, pair):
    A = compat.get_data("square_hole")
    B = compat.triangulate(A, "pq")
    if pair == "different extents":  # B is drawn in A's view
        A, B = compat.get_data("sunflower"), B
    for function, size in (("compare", (7, 2.5)), ("comparev", (2.5, 7))):
        layouts = []
        for module in (compat, pypi):
            getattr(module, function)(plt, A, B, figsize=size)
            fig = plt.gcf()
            layouts.append((tuple(fig.get_size_inches()), [np.round(ax.get_position().bounds, 6).tolist() for ax in fig.axes],
                            [describe(ax) for ax in fig.axes], len(fig.axes),
                            [sorted(fig.axes.index(o) for o in ax.get_shared_x_axes().get_siblings(ax)) for ax in fig.axes],
                            [sorted(fig.axes.index(o) for o in ax.get_shared_y_axes().get_siblings(ax)) for ax in fig.axes]))
            plt.close(fig)
        assert layouts[0] == layouts[1], function


def _patches(ax, color: str) -> list:
    return [p for p in ax.patches if _hex(p.get_edgecolor()) == _hex(color)]


def _scatter(ax, marker_color: str) -> list:
    return [c for c in ax.collections if type(c).__name__ == "PathCollection"
            and _hex(c.get_facecolor()[0]) == _hex(marker_color)]


def check_picture(ax, d: dict):
    """What plot drew on ax matches the dict d it drew."""
    n = len(d["vertices"])
    (dots,) = _scatter(ax, "k")
    assert np.array_equal(dots.get_offsets(), d["vertices"])  # one marker per vertex
    assert ax.get_aspect() == 1.0
    segments = _patches(ax, "r")
    assert len(segments) == len(d.get("segments", ()))
    for patch, (a, b) in zip(segments, d.get("segments", ())):
        assert np.array_equal(patch.get_xy()[:2], d["vertices"][[a, b]]) and patch.get_linewidth() == 3.0
    lines = [line for line in ax.lines if line.get_linestyle() == "-"]
    markers = [line for line in ax.lines if line.get_marker() == "o"]
    if "triangles" in d:
        # the triangles' unique edges, each drawn once as a piece of one line
        (line,) = lines
        x, y = (np.asarray(c, float) for c in line.get_data())
        pieces = np.flatnonzero(np.isnan(x))
        assert len(pieces) == len(unique_edges(d["triangles"]))
        ends = np.column_stack([x, y]).reshape(-1, 3, 2)[:, :2]
        index = {tuple(p): i for i, p in enumerate(d["vertices"].tolist())}
        drawn = {tuple(sorted((index[tuple(a)], index[tuple(b)]))) for a, b in ends.tolist()}
        assert drawn == unique_edges(d["triangles"])
        (vertex_markers,) = markers
        assert len(vertex_markers.get_xdata()) == n
    else:
        assert not lines and not markers
    holes = _scatter(ax, "r")
    assert len(holes) == (1 if "holes" in d else 0)
    if holes:
        assert np.array_equal(holes[0].get_offsets(), d["holes"])
    texts = [t.get_text() for t in ax.texts]
    expected = [f" {v:g}" for v in d["regions"][:, 2]] if "regions" in d else []
    if "triangle_attributes" in d:
        expected += [f" {v:g}" for v in d["triangle_attributes"][:, 0]]
        (centroids,) = _scatter(ax, "m")
        assert np.allclose(centroids.get_offsets(), d["vertices"][d["triangles"][:, :3]].mean(axis=1))
    assert texts == expected


@pytest.mark.parametrize("name", ["square_hole", "ring_regions", "sunflower", "ring_regions pqaA",
                                  "square_hole pqe", "attributed square pA"])
def test_plot_draws_the_dict(plt, name):
    d = PLOT_CASES[name]
    fig, ax = plt.subplots()
    assert compat.plot(ax, **d) is None
    check_picture(ax, d)
    edges = _patches(ax, "k")
    assert len(edges) == len(d.get("edges", ()))
    assert all(p.get_linewidth() == 0.5 for p in edges)


def test_plot_voronoi_rays_leave_the_limits_alone(plt):
    d = PLOT_CASES["sunflower voronoi"]
    fig, (ax1, ax2) = plt.subplots(1, 2)
    compat.plot(ax1, vertices=d["vertices"], edges=d["edges"])
    compat.plot(ax2, **d)
    assert ax1.get_xlim() == ax2.get_xlim() and ax1.get_ylim() == ax2.get_ylim()
    edges, rays = _patches(ax2, "k")[:len(d["edges"])], _patches(ax2, "k")[len(d["edges"]):]
    assert len(edges) == len(d["edges"]) and len(rays) == len(d["ray_origins"])
    (x0, x1), (y0, y1) = ax2.get_xlim(), ax2.get_ylim()
    for patch, origin, direction in zip(rays, d["ray_origins"].ravel(), d["ray_directions"]):
        start, end = patch.get_xy()[:2]
        assert np.array_equal(start, d["vertices"][origin])
        along = end - start
        cross = along[0] * direction[1] - along[1] * direction[0]
        assert cross == pytest.approx(0, abs=1e-9 * np.hypot(*along) * np.hypot(*direction))
        assert np.dot(along, direction) > 0
        assert not (x0 <= end[0] <= x1 and y0 <= end[1] <= y1)  # out of the picture


def test_plot_bad_input(plt):
    fig, ax = plt.subplots()
    with pytest.raises(InvalidInputError, match="vertices"):
        compat.plot(ax, triangles=[[0, 1, 2]])
    with pytest.raises(InvalidInputError, match="outside"):
        compat.plot(ax, vertices=[[0, 0], [1, 0], [0, 1]], segments=[[0, 3]])
    with pytest.raises(InvalidInputError, match="triangle_attributes"):
        compat.plot(ax, vertices=[[0, 0], [1, 0], [0, 1]], triangle_attributes=[[1.0]])
    # empty tables and unknown keys draw nothing
    fig, ax = plt.subplots()
    compat.plot(ax, vertices=np.zeros((3, 2)), triangles=np.zeros((0, 3), int), segments=np.zeros((0, 2), int),
                holes=np.zeros((0, 2)), vertex_markers=np.ones((3, 1)), something_else=1)
    assert len(ax.collections) == 1 and not ax.lines and not ax.patches


def test_plot_second_order_triangles_draws_the_corners(plt):
    d = compat.triangulate(compat.get_data("square_hole"), "pqo2")
    assert d["triangles"].shape[1] == 6
    fig, ax = plt.subplots()
    compat.plot(ax, **d)
    (line,) = [line for line in ax.lines if line.get_linestyle() == "-"]
    assert np.isnan(np.asarray(line.get_xdata(), float)).sum() == len(unique_edges(d["triangles"][:, :3]))


def test_show_data(plt, monkeypatch):
    shown = []
    monkeypatch.setattr(plt, "show", lambda *args, **kwargs: shown.append(plt.gcf()))
    assert compat.show_data("ring_regions") is None
    (fig,) = shown
    (ax,) = fig.axes
    check_picture(ax, compat.get_data("ring_regions"))
    with pytest.raises(FileNotFoundError):
        compat.show_data("no_such_sample")


# ---------------------------------------------------------------------------
# scripts in the style of PyPI triangle's documentation, run unchanged
# ---------------------------------------------------------------------------

SCRIPTS = {
    "delaunay of a point set": """
import matplotlib.pyplot as plt
import delmesh.compat.triangle as tr

pts = tr.get_data('sunflower')
t = tr.triangulate(pts)
tr.compare(plt, pts, t)
plt.show()
""",
    "quality mesh of a square with a hole": """
import matplotlib.pyplot as plt
import delmesh.compat.triangle as tr

A = tr.get_data('square_hole')
B = tr.triangulate(A, 'pq30a0.2')
tr.comparev(plt, A, B, figsize=(3, 7))
plt.show()
""",
    "regions and their attributes": """
import matplotlib.pyplot as plt
import delmesh.compat.triangle as tr

ring = tr.get_data('ring_regions')
t = tr.triangulate(ring, 'pqaA')
ax = plt.axes()
tr.plot(ax, **t)
plt.show()
""",
    "a mesh built in the script": """
import numpy as np
import matplotlib.pyplot as plt
import delmesh.compat.triangle as tr

theta = np.linspace(0, 2 * np.pi, 24, endpoint=False)
outer = np.stack([np.cos(theta), np.sin(theta)], axis=1)
inner = 0.4 * outer
pts = np.vstack([outer, inner])
seg = np.array([[i, (i + 1) % 24] for i in range(24)] + [[24 + i, 24 + (i + 1) % 24] for i in range(24)])
A = dict(vertices=pts, segments=seg, holes=[[0, 0]])
B = tr.triangulate(A, 'qpa0.05')
tr.compare(plt, A, B)
plt.show()
""",
    "voronoi diagram": """
import matplotlib.pyplot as plt
import delmesh.compat.triangle as tr

points = tr.get_data('sunflower')['vertices']
pts, edges, ray_origin, ray_direct = tr.voronoi(points)
d = dict(vertices=pts, edges=edges, ray_origins=ray_origin, ray_directions=ray_direct)
fig, (ax1, ax2) = plt.subplots(1, 2, sharey=True)
tr.plot(ax1, vertices=points)
tr.plot(ax2, **d)
fig.tight_layout()
plt.show()
""",
    "Triangle's Voronoi sample": """
import matplotlib.pyplot as plt
import delmesh.compat.triangle as tr

dots = tr.get_data('dots')
v = tr.get_data('dots.1.v')
tr.compare(plt, dots, v)
plt.show()
""",
    "Triangle's spiral, refined": """
import matplotlib.pyplot as plt
import delmesh.compat.triangle as tr

spiral = tr.get_data('spiral')
t = tr.triangulate(spiral, 'q')
r = tr.triangulate(t, 'ra0.5')
tr.comparev(plt, t, r)
plt.show()
""",
}

# Triangle's own samples meshed and compared, one script each, all of the same form
SAMPLE_SCRIPT = """
import matplotlib.pyplot as plt
import delmesh.compat.triangle as tr

sample = tr.get_data('{sample}')
t = tr.triangulate(sample, '{switches}')
tr.compare(plt, sample, t{figsize})
plt.show()
"""
for _name, _sample, _switches, _figsize in [
        ("Triangle's A, quality mesh", "A", "pq", ""),
        ("Triangle's face with holes and its edges", "face", "pe", ""),
        ("Triangle's box, convex hull", "box", "pc", ""),
        ("Triangle's la, area bounds by region", "la", "pqa", ", figsize=(10, 3)")]:
    SCRIPTS[_name] = SAMPLE_SCRIPT.format(sample=_sample, switches=_switches, figsize=_figsize)

USES_TRIANGLES_SAMPLES = {name for name in SCRIPTS if name.startswith("Triangle's")}


def run_script(plt, source: str) -> tuple[dict, list]:
    """Run a script's text unchanged, on the Agg backend; its namespace and the figures
    it left open."""
    plt.close("all")
    namespace: dict = {"__name__": "__main__"}
    exec(compile(source, "<doc-style script>", "exec"), namespace)
    return namespace, [plt.figure(n) for n in plt.get_fignums()]


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_doc_style_script_runs_unchanged(plt, name):
    if name in USES_TRIANGLES_SAMPLES and not PYPI_SAMPLES:
        pytest.skip("PyPI triangle's samples are not installed")
    assert "import delmesh.compat.triangle as tr" in SCRIPTS[name]
    ns, figures = run_script(plt, SCRIPTS[name])
    (fig,) = figures
    if "tr.compare(plt" in SCRIPTS[name] or "tr.comparev(plt" in SCRIPTS[name]:
        first, second = (ns[k] for k in _compared(SCRIPTS[name]))
        assert len(fig.axes) == 2
        vertical = "comparev" in SCRIPTS[name]
        (a1, a2) = fig.axes
        if vertical:
            assert a1.get_position().y0 > a2.get_position().y1  # one above the other
        else:
            assert a1.get_position().x1 < a2.get_position().x0  # side by side
        default = (3.0, 6.0) if vertical else (6.0, 3.0)
        assert tuple(fig.get_size_inches()) == (_figsize(SCRIPTS[name]) or default)
        for ax, d in ((a1, first), (a2, second)):
            _check_any(ax, d)
    elif name == "voronoi diagram":
        ax1, ax2 = fig.axes
        d = ns["d"]
        assert len(_scatter(ax1, "k")[0].get_offsets()) == len(ns["points"])
        assert len(_patches(ax2, "k")) == len(d["edges"]) + len(d["ray_origins"])
        assert len(_scatter(ax2, "k")[0].get_offsets()) == len(d["vertices"])
        # each Voronoi vertex (a triangle's circumcentre) is where three cells meet
        pts, edges = d["vertices"], d["edges"]
        degree = np.bincount(np.concatenate([edges.ravel(), d["ray_origins"].ravel()]), minlength=len(pts))
        assert (degree == 3).all()
    else:
        (ax,) = fig.axes
        _check_any(ax, ns["t"])


def _compared(source: str) -> tuple[str, str]:
    """The names of the two dicts a script hands to compare / comparev."""
    call = source.split("tr.compare", 1)[1]
    args = call[call.index("(") + 1:call.index(")")].split(",")
    return args[1].strip(), args[2].strip()


def _figsize(source: str):
    if "figsize=" not in source:
        return None
    text = source.split("figsize=", 1)[1]
    return tuple(float(v) for v in text[1:text.index(")")].split(","))


def _check_any(ax, d: dict):
    """check_picture for a dict of vertices; for a Voronoi diagram, its edges and rays."""
    d = {key: np.asarray(value) for key, value in d.items()}
    if "ray_origins" in d:
        (dots,) = _scatter(ax, "k")
        assert np.array_equal(dots.get_offsets(), d["vertices"])
        assert len(_patches(ax, "k")) == len(d["edges"]) + len(d["ray_origins"])
        return
    check_picture(ax, d)
    assert len(_patches(ax, "k")) == len(d.get("edges", ()))


@needs_pypi
@pytest.mark.parametrize("name", ["delaunay of a point set", "Triangle's face with holes and its edges",
                                  "Triangle's Voronoi sample"])
def test_doc_style_script_draws_as_with_pypi(plt, name):
    """Scripts whose results do not depend on the mesher's choices (a unique Delaunay
    triangulation, a constrained one with no Steiner points, a sample read from files)
    draw the same picture with ``import triangle as tr``."""
    source = SCRIPTS[name]
    if "sunflower" in source:  # delmesh's own sample: give PyPI triangle the same dict
        source = source.replace("tr.get_data('sunflower')", "compat_get_data('sunflower')")
    pictures = []
    for line in ("import delmesh.compat.triangle as tr", "import triangle as tr"):
        text = source.replace("import delmesh.compat.triangle as tr", line)
        plt.close("all")
        namespace = {"__name__": "__main__", "compat_get_data": compat.get_data}
        exec(compile(text, "<doc-style script>", "exec"), namespace)
        (fig,) = [plt.figure(n) for n in plt.get_fignums()]
        drawn = [namespace[key] for key in _compared(text)]
        pictures.append([_sorted_description(ax, d) for ax, d in zip(fig.axes, drawn)])
    assert pictures[0] == pictures[1]


def _sorted_description(ax, d: dict) -> dict:
    """describe(ax) of the axes that show d, with the drawn triangle edges as a set and
    the artists sorted (the two may list the triangles and edges of the same
    triangulation in other orders)."""
    described = describe(ax, ray_count(d))
    described["artists"] = [a for a in described["artists"] if not (a[0] == "Line2D" and a[1] == "-")]
    lines = [line for line in ax.lines if line.get_linestyle() == "-"]
    edges = set()
    for line in lines:
        xy = np.column_stack([np.asarray(c, float) for c in line.get_data()]).reshape(-1, 3, 2)[:, :2]
        edges |= {tuple(sorted(map(tuple, np.round(pair, 12).tolist()))) for pair in xy}
    described["triangle edges"] = edges
    described["artists"] = sorted(described["artists"], key=repr)
    return described
