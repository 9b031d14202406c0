"""delmesh.plot (matplotlib, Agg backend) and the ``delmesh show`` command."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")  # never a window in the tests
import matplotlib.pyplot as plt  # noqa: E402

import delmesh  # noqa: E402
from delmesh import Grid, InvalidInputError  # noqa: E402
from delmesh.cli import main  # noqa: E402
from delmesh.plotting import MAX_LEGEND_REGIONS, _clip_to_box, plot, region_colors  # noqa: E402

DATA = Path(__file__).parent / "data"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# Two unit squares side by side, regions 10 and 20, an interface (marker 7) between them.
TWO_REGIONS_POLY = """\
6 2 0 0
1 0 0
2 1 0
3 2 0
4 2 1
5 1 1
6 0 1
7 1
1 1 2 1
2 2 3 1
3 3 4 2
4 4 5 3
5 5 6 3
6 6 1 4
7 2 5 7
0
2
1 0.5 0.5 10 -1
2 1.5 0.5 20 -1
"""


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def tensor():
    return Grid.tensor(np.linspace(0.0, 1.0, 5), np.array([0.0, 0.2, 0.5, 1.0]))


def with_regions(grid, cell_regions):
    return Grid(points=grid.points, cells=grid.cells, bfaces=grid.bfaces, cell_regions=cell_regions,
                bface_regions=grid.bface_regions, point_markers=grid.point_markers)


def cross(u, v):
    return u[0] * v[1] - u[1] * v[0]


def by_gid(ax, gid):
    artists = list(ax.collections) + list(ax.texts) + list(ax.lines)
    return [a for a in artists if a.get_gid() == gid]


def one(ax, gid):
    found = by_gid(ax, gid)
    assert len(found) == 1, f"{len(found)} artists with gid {gid}"
    return found[0]


def legend_labels(ax):
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


# ---------------------------------------------------------------------------
# the default picture
# ---------------------------------------------------------------------------


def test_default_artists():
    g = tensor()
    ax = plot(g)
    cells = one(ax, "delmesh-cells")
    assert isinstance(cells, matplotlib.collections.PolyCollection)
    assert len(cells.get_paths()) == g.n_cells
    edges = one(ax, "delmesh-edges")
    assert isinstance(edges, matplotlib.collections.LineCollection)
    assert len(edges.get_segments()) == len(g.edges)
    bfaces = one(ax, "delmesh-bfaces")
    assert len(bfaces.get_segments()) == len(g.bfaces)
    np.testing.assert_array_equal(np.array(bfaces.get_segments()), g.points[g.bfaces])
    assert legend_labels(ax) == ["cell region 1"] + [f"bface region {r}" for r in (1, 2, 3, 4)]
    assert by_gid(ax, "delmesh-voronoi") == [] and len(ax.texts) == 0
    assert ax.get_aspect() == 1.0
    x0, x1 = ax.get_xlim()
    assert x0 < 0.0 and x1 > 1.0


def test_cells_coloured_by_region():
    g = tensor()
    regions = np.where(g.points[g.cells].mean(axis=1)[:, 0] < 0.5, 3, 8)
    ax = plot(with_regions(g, regions))
    colors = one(ax, "delmesh-cells").get_facecolor()
    assert len(colors) == g.n_cells
    for r in (3, 8):
        assert len(np.unique(colors[regions == r], axis=0)) == 1
    assert not np.array_equal(colors[regions == 3][0], colors[regions == 8][0])
    assert legend_labels(ax)[:2] == ["cell region 3", "cell region 8"]


def test_bfaces_coloured_by_region():
    g = tensor()
    ax = plot(g)
    colors = one(ax, "delmesh-bfaces").get_color()
    assert len(colors) == len(g.bfaces)
    first = {r: colors[np.flatnonzero(g.bface_regions == r)] for r in (1, 2, 3, 4)}
    assert all(len(np.unique(c, axis=0)) == 1 for c in first.values())
    assert len({tuple(c[0]) for c in first.values()}) == 4


def test_many_regions_get_a_colorbar():
    g = tensor()
    regions = np.arange(g.n_cells) + 1
    assert g.n_cells > MAX_LEGEND_REGIONS
    ax = plot(with_regions(g, regions))
    assert len(ax.figure.axes) == 2  # the colorbar
    assert not any(label.startswith("cell region") for label in legend_labels(ax))
    assert len(np.unique(one(ax, "delmesh-cells").get_facecolor(), axis=0)) == g.n_cells


def test_switches_off():
    g = tensor()
    ax = plot(g, cells=False, edges=False, bfaces=False)
    assert len(ax.collections) == 0 and len(ax.texts) == 0 and ax.get_legend() is None
    ax = plot(g, cells=False)
    assert by_gid(ax, "delmesh-cells") == [] and len(by_gid(ax, "delmesh-edges")) == 1
    ax = plot(g, legend=False)
    assert ax.get_legend() is None


def test_color_by_area_and_array():
    g = Grid.tensor([0.0, 1.0, 3.0], [0.0, 1.0])
    ax = plot(g, color_by="area")
    np.testing.assert_array_equal(one(ax, "delmesh-cells").get_array(), g.cell_areas)
    assert len(ax.figure.axes) == 2
    values = np.arange(g.n_cells, dtype=float)
    ax = plot(g, color_by=values, cmap="magma")
    np.testing.assert_array_equal(one(ax, "delmesh-cells").get_array(), values)
    ax = plot(g, color_by=None)
    assert len(np.unique(one(ax, "delmesh-cells").get_facecolor(), axis=0)) == 1
    with pytest.raises(InvalidInputError, match="per cell"):
        plot(g, color_by=np.zeros(g.n_cells + 1))
    with pytest.raises(InvalidInputError, match="color_by"):
        plot(g, color_by="bogus")


def test_given_axes_and_title():
    fig, ax = plt.subplots()
    assert plot(tensor(), ax=ax, title="the grid") is ax
    assert ax.get_title() == "the grid"
    assert fig.axes == [ax]


def test_region_colors():
    colors = region_colors([5, 1, 5, 3])
    assert list(colors) == [1, 3, 5]
    assert len(set(colors.values())) == 3
    light = region_colors([1], "tab10", lighten=1.0)
    assert light[1][:3] == (1.0, 1.0, 1.0)
    assert len(set(region_colors(range(40)).values())) == 40


def test_bad_input():
    with pytest.raises(InvalidInputError, match="Grid"):
        plot(np.zeros((3, 2)))
    with pytest.raises(InvalidInputError, match="voronoi"):
        plot(tensor(), voronoi="sometimes")
    with pytest.raises(InvalidInputError, match="shading"):
        plot(tensor(), values=np.zeros(tensor().n_points), shading="flat")


def test_grid_without_cells():
    g = Grid(points=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], cells=np.zeros((0, 3), np.int64))
    ax = plot(g, point_numbers=True, voronoi=True)
    assert len(by_gid(ax, "delmesh-point-number")) == 3


# ---------------------------------------------------------------------------
# numbers, points, Voronoi
# ---------------------------------------------------------------------------


def test_point_and_cell_numbers():
    g = tensor()
    ax = plot(g, point_numbers=True)
    texts = by_gid(ax, "delmesh-point-number")
    assert [t.get_text() for t in texts] == [str(i) for i in range(g.n_points)]
    np.testing.assert_array_equal([t.get_position() for t in texts], g.points)
    ax = plot(g, cell_numbers=True, number_base=1)
    texts = by_gid(ax, "delmesh-cell-number")
    assert [t.get_text() for t in texts] == [str(i + 1) for i in range(g.n_cells)]
    np.testing.assert_allclose([t.get_position() for t in texts], g.points[g.cells].mean(axis=1))
    ax = plot(g, point_numbers=True, cell_numbers=True)
    assert len(ax.texts) == g.n_points + g.n_cells


def test_points():
    g = tensor()
    marks = one(plot(g, points=True), "delmesh-points")
    np.testing.assert_array_equal(np.column_stack(marks.get_data()), g.points)


def test_voronoi_clipped_to_box():
    rng = np.random.default_rng(7)
    g = delmesh.triangulate(rng.random((40, 2)))
    ax = plot(g, voronoi=True)
    segments = np.array(one(ax, "delmesh-voronoi").get_segments())
    vor = delmesh.voronoi(g)
    lo, hi = g.points.min(axis=0), g.points.max(axis=0)
    pad = 0.05 * np.max(hi - lo)
    box_lo, box_hi = lo - pad, hi + pad
    assert 0 < len(segments) <= len(vor.edges)
    assert (segments >= box_lo - 1e-12).all() and (segments <= box_hi + 1e-12).all()
    # Finite edges inside the box are drawn unchanged.
    inside = [e for e in vor.finite_edges
              if (vor.vertices[e] >= box_lo).all() and (vor.vertices[e] <= box_hi).all()]
    drawn = {tuple(np.round(s.ravel(), 12)) for s in segments}
    for e in inside:
        assert tuple(np.round(vor.vertices[e].ravel(), 12)) in drawn
    # Every ray whose origin is inside reaches the box.
    rays = 0
    for origin, d in zip(vor.ray_origins, vor.rays):
        start = vor.vertices[origin]
        if (start > box_lo).all() and (start < box_hi).all():
            rays += 1
            along = [s[1] for s in segments if np.allclose(s[0], start)
                     and abs(cross(s[1] - s[0], d)) <= 1e-9 * np.linalg.norm(s[1] - s[0]) * np.linalg.norm(d)
                     and np.dot(s[1] - s[0], d) > 0]
            assert len(along) == 1
            end = along[0]
            assert np.isclose(end, box_lo).any() or np.isclose(end, box_hi).any()  # on the box
    assert rays > 0
    assert "Voronoi" in legend_labels(ax)


def test_voronoi_restricted():
    g = tensor()
    segments = np.array(one(plot(g, voronoi="restricted"), "delmesh-voronoi").get_segments())
    # the sides of delmesh.restricted_voronoi's polygons, each once
    sides = set()
    for poly in delmesh.restricted_voronoi(g).polygons():
        rows = [tuple(v) for v in poly.tolist()]
        sides |= {tuple(sorted((a, b))) for a, b in zip(rows, rows[1:] + rows[:1]) if a != b}
    assert len(segments) == len(sides)
    assert {tuple(sorted(map(tuple, s.tolist()))) for s in segments} == sides
    # On this grid of right triangles every circumcentre is the midpoint of the hypotenuse.
    assert (segments >= -1e-15).all() and (segments <= 1.0 + 1e-15).all()


def test_clip_to_box():
    box = np.array([0.0, 0.0, 1.0, 1.0])
    start = np.array([[0.5, 0.5], [-1.0, 0.5], [2.0, 2.0], [0.5, 0.5], [0.5, 2.0], [0.2, 0.2]])
    direction = np.array([[1.0, 0.0], [3.0, 0.0], [1.0, 1.0], [0.0, -1.0], [1.0, 0.0], [0.1, 0.1]])
    t_max = np.array([np.inf, 1.0, np.inf, 0.25, np.inf, 1.0])
    keep, segments = _clip_to_box(start, direction, t_max, box)
    np.testing.assert_array_equal(keep, [True, True, False, True, False, True])
    np.testing.assert_allclose(segments, [[[0.5, 0.5], [1.0, 0.5]], [[0.0, 0.5], [1.0, 0.5]],
                                          [[0.5, 0.5], [0.5, 0.25]], [[0.2, 0.2], [0.3, 0.3]]])


# ---------------------------------------------------------------------------
# a solution: values=
# ---------------------------------------------------------------------------


def test_values_colorbar_and_contours():
    g = Grid.tensor(np.linspace(0, 1, 9), np.linspace(0, 1, 7))
    u = np.sin(3 * g.points[:, 0]) * g.points[:, 1]
    ax = plot(g, values=u, title="u")
    assert len(by_gid(ax, "delmesh-values")) == 1
    assert by_gid(ax, "delmesh-cells") == []  # the solution replaces the region colours
    assert len(ax.figure.axes) == 2
    assert ax.figure.axes[1].get_ylabel() == "value"
    assert by_gid(ax, "delmesh-contours") == []
    plt.close("all")
    ax = plot(g, values=u, contours=5, values_label="u")
    contours = one(ax, "delmesh-contours")
    assert 2 <= len(contours.levels) <= 6  # about 5 'nice' levels, as matplotlib picks them
    ax = plot(g, values=u, contours=[0.25, 0.5], shading="contourf")
    np.testing.assert_array_equal(one(ax, "delmesh-contours").levels, [0.25, 0.5])
    assert len(by_gid(ax, "delmesh-values")) == 1
    # bfaces still drawn, their legend moves below the picture
    assert len(one(ax, "delmesh-bfaces").get_segments()) == len(g.bfaces)


def test_values_edge_cases():
    g = tensor()
    plot(g, values=np.ones(g.n_points), contours=4)  # constant: no isolines, no complaint
    ax = plot(g, values=np.arange(g.n_points, dtype=float), colorbar=False)
    assert len(ax.figure.axes) == 1
    with pytest.raises(InvalidInputError, match="per point"):
        plot(g, values=np.ones(g.n_cells))


# ---------------------------------------------------------------------------
# files, backend, missing matplotlib
# ---------------------------------------------------------------------------


def test_save_png_and_svg(tmp_path):
    g = delmesh.triangulate(str(DATA / "A.poly"), "pA")
    ax = plot(g, voronoi=True, point_numbers=True)
    ax.figure.savefig(tmp_path / "a.png", dpi=60)
    assert (tmp_path / "a.png").read_bytes()[:8] == PNG_SIGNATURE
    ax.figure.savefig(tmp_path / "a.svg")
    text = (tmp_path / "a.svg").read_text()
    assert "<svg" in text


def test_missing_matplotlib(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    with pytest.raises(ImportError, match=r"pip install delmesh\[plot\]"):
        plot(tensor())


def test_headless_uses_agg(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MPLBACKEND")}
    env["MPLCONFIGDIR"] = str(tmp_path)  # no user matplotlibrc
    code = ("import delmesh, matplotlib; from delmesh.plotting import plot; "
            "ax = plot(delmesh.Grid.tensor([0, 1], [0, 1])); print(matplotlib.get_backend().lower())")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("agg")


# ---------------------------------------------------------------------------
# delmesh show
# ---------------------------------------------------------------------------


@pytest.fixture
def a_mesh(tmp_path):
    """A.1.node/.ele/.poly written by ``delmesh -p`` from a copy of A.poly."""
    shutil.copy(DATA / "A.poly", tmp_path / "A.poly")
    assert main(["-pQ", str(tmp_path / "A.poly")]) == 0
    for ext in (".node", ".ele", ".poly"):
        assert (tmp_path / ("A.1" + ext)).is_file()
    return tmp_path / "A.1"


def test_show_png(a_mesh, capsys):
    assert main(["show", str(a_mesh)]) == 0
    png = a_mesh.with_name("A.1.png")
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    assert "29 triangles" in capsys.readouterr().out
    assert [p.name for p in a_mesh.parent.iterdir() if p.name.startswith(".delmesh-show")] == []


def test_show_svg_with_options(a_mesh, tmp_path):
    out = tmp_path / "pic.svg"
    assert main(["show", str(a_mesh) + ".ele", "-o", str(out), "--voronoi", "--numbers", "--cell-numbers",
                 "--title", "A letter"]) == 0
    text = out.read_text()
    assert "<svg" in text
    png = tmp_path / "pic.png"
    assert main(["show", str(a_mesh), f"--output={png}", "--dpi", "40"]) == 0
    assert png.read_bytes()[:8] == PNG_SIGNATURE


def test_show_regions(tmp_path):
    from delmesh.commands import _show_grid

    (tmp_path / "two.poly").write_text(TWO_REGIONS_POLY)
    assert main(["-pAQ", str(tmp_path / "two.poly")]) == 0
    grid, base = _show_grid(str(tmp_path / "two.1"))
    expected = delmesh.triangulate(str(tmp_path / "two.poly"), "pA")
    assert base == 1
    np.testing.assert_array_equal(grid.points, expected.points)
    np.testing.assert_array_equal(grid.cells, expected.cells)
    np.testing.assert_array_equal(grid.cell_regions, expected.cell_regions)
    assert sorted(map(tuple, np.sort(grid.bfaces, axis=1))) == sorted(map(tuple, np.sort(expected.bfaces, axis=1)))
    order = lambda g: np.lexsort(np.sort(g.bfaces, axis=1).T[::-1])  # noqa: E731
    np.testing.assert_array_equal(grid.bface_regions[order(grid)], expected.bface_regions[order(expected)])
    assert set(grid.cell_regions.tolist()) == {10, 20}
    assert main(["show", str(tmp_path / "two.1")]) == 0
    assert (tmp_path / "two.1.png").read_bytes()[:8] == PNG_SIGNATURE


def test_show_without_poly(a_mesh):
    a_mesh.with_name("A.1.poly").unlink()
    out = a_mesh.with_name("nopoly.png")
    assert main(["show", str(a_mesh), "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG_SIGNATURE


def test_show_errors(a_mesh, tmp_path, capsys):
    assert main(["show", str(tmp_path / "missing.1")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("delmesh: error:") and "missing.1.node" in err
    a_mesh.with_name("A.1.ele").write_text("2 3 0\n1 1 2 3\n2 1 2 oops\n")
    assert main(["show", str(a_mesh)]) == 1
    err = capsys.readouterr().err
    assert "A.1.ele" in err and "line 3" in err
    assert not a_mesh.with_name("A.1.png").exists()  # nothing half-written
    assert main(["show", str(a_mesh), "-o", str(tmp_path / "x.jpg")]) == 2
    assert ".png" in capsys.readouterr().err
    assert main(["show", str(a_mesh), "--bogus"]) == 2
    assert "unknown option --bogus" in capsys.readouterr().err
    assert main(["show"]) == 2
    assert main(["show", str(a_mesh), "-o"]) == 2
    assert main(["show", str(a_mesh), "--dpi", "-3"]) == 2
    assert main(["show", "--help"]) == 0
    assert "usage: delmesh show" in capsys.readouterr().out


def test_show_output_is_directory(a_mesh, tmp_path, capsys):
    (tmp_path / "pic.png").mkdir()
    assert main(["show", str(a_mesh), "-o", str(tmp_path / "pic.png")]) == 1
    assert "directory" in capsys.readouterr().err


def test_show_missing_matplotlib(a_mesh, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    assert main(["show", str(a_mesh)]) == 1
    assert "delmesh[plot]" in capsys.readouterr().err
