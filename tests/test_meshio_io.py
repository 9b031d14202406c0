"""delmesh.io.meshio_io: Grids to and from VTU, VTK, Gmsh and XDMF through meshio."""
from __future__ import annotations

import importlib.util
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

meshio = pytest.importorskip("meshio")

import delmesh  # noqa: E402
from delmesh import Grid, InvalidInputError  # noqa: E402
from delmesh.io import meshio_io  # noqa: E402

DATA = Path(__file__).parent / "data"

HAVE_H5PY = importlib.util.find_spec("h5py") is not None
HAVE_GMSH = importlib.util.find_spec("gmsh") is not None
XDMF_SKIP = pytest.mark.skipif(not HAVE_H5PY, reason="meshio's XDMF needs h5py (pip install h5py)")
# name -> (suffix, keywords for write, whether the format holds per-cell data)
FORMATS = {
    "vtu": ("vtu", {}, True),
    "vtk": ("vtk", {}, True),
    "gmsh41-binary": ("msh", {}, True),
    "gmsh41-ascii": ("msh", {"binary": False}, True),
    "gmsh22-binary": ("msh", {"file_format": "gmsh22"}, False),
    "gmsh22-ascii": ("msh", {"file_format": "gmsh22", "binary": False}, False),
    "xdmf": ("xdmf", {}, True),
}
FORMAT_PARAMS = [pytest.param(name, marks=XDMF_SKIP) if name == "xdmf" else name for name in FORMATS]
FIELDS = ["points", "cells", "bfaces", "cell_regions", "bface_regions", "point_markers", "point_attributes"]

TWO_REGIONS_POLY = """\
6 2 1 1
1 0 0 0.5 1
2 1 0 1.5 1
3 2 0 2.5 1
4 2 1 3.5 2
5 1 1 4.5 3
6 0 1 5.5 4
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


def tensor():
    return Grid.tensor(np.array([0.0, 0.1, 0.35, 1.0]), np.array([-1.0, 0.0, 2.5]))


def random_points():
    rng = np.random.default_rng(3)
    return delmesh.triangulate(rng.random((40, 2)) * 1e3 - 1e6)


def a_poly():
    return delmesh.triangulate(str(DATA / "A.poly"), "pA")


def two_regions(tmp_path):
    path = tmp_path / "two.poly"
    path.write_text(TWO_REGIONS_POLY)
    return delmesh.triangulate(str(path), "pA")


def hand_made():
    """Attributes in several columns, markers, negative and zero regions."""
    g = Grid.tensor([0.0, 1.0, 2.0], [0.0, 1.0])
    rng = np.random.default_rng(0)
    return Grid(points=g.points + rng.random(g.points.shape) * 1e-9, cells=g.cells, bfaces=g.bfaces,
                cell_regions=[0, -2, 5, 5], bface_regions=np.arange(len(g.bfaces)) + 1,
                point_markers=np.arange(g.n_points) * 3, point_attributes=rng.random((g.n_points, 2)),
                cell_attributes=rng.random((g.n_cells, 3)))


GRIDS = {"tensor": lambda tmp: tensor(), "random": lambda tmp: random_points(), "A.poly": lambda tmp: a_poly(),
         "two-regions": two_regions, "hand-made": lambda tmp: hand_made()}


def assert_same(a: Grid, b: Grid, cell_attributes=True):
    for name in FIELDS + (["cell_attributes"] if cell_attributes else []):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype, name
        np.testing.assert_array_equal(x, y, err_msg=name)


# ---------------------------------------------------------------------------
# round trips
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMAT_PARAMS)
@pytest.mark.parametrize("which", list(GRIDS))
def test_round_trip(which, fmt, tmp_path):
    grid = GRIDS[which](tmp_path)
    suffix, kwargs, per_cell = FORMATS[fmt]
    path = tmp_path / f"grid.{suffix}"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        meshio_io.write(grid, path, **kwargs)
        back = Grid.read(path)
    assert_same(grid, back, cell_attributes=per_cell)
    if not per_cell:  # Gmsh 2.2 files hold no cell attributes
        assert back.cell_attributes.shape == (grid.n_cells, 0)


def test_gmsh_version_on_disk(tmp_path):
    grid = tensor()
    grid.write(tmp_path / "a.msh")
    grid.write(tmp_path / "b.msh", binary=False)
    grid.write(tmp_path / "c.msh", file_format="gmsh22", binary=False)
    assert (tmp_path / "a.msh").read_bytes().startswith(b"$MeshFormat\n4.1 1 8\n")
    assert (tmp_path / "b.msh").read_text().startswith("$MeshFormat\n4.1 0 8\n")
    assert (tmp_path / "c.msh").read_text().startswith("$MeshFormat\n2.2 0 8\n")
    assert "np.float64" not in (tmp_path / "c.msh").read_text()


def test_meshio_methods_in_memory(tmp_path):
    grid = hand_made()
    mesh = grid.to_meshio()
    assert isinstance(mesh, meshio.Mesh)
    assert_same(grid, Grid.from_meshio(mesh))
    # meshio itself writes and reads what to_meshio makes
    meshio.write(tmp_path / "m.vtu", mesh)
    assert_same(grid, Grid.from_meshio(meshio.read(tmp_path / "m.vtu")))
    u = np.linspace(0, 1, grid.n_points)
    q = np.arange(grid.n_cells) * 2.5
    mesh = grid.to_meshio(point_data={"u": u}, cell_data={"q": q})
    back, point_data, cell_data = Grid.from_meshio(mesh, with_data=True)
    assert_same(grid, back)
    np.testing.assert_array_equal(point_data["u"], u)
    np.testing.assert_array_equal(cell_data["q"], q)
    assert set(point_data) == {"u"} and set(cell_data) == {"q"}


def test_regions_survive(tmp_path):
    grid = two_regions(tmp_path)
    assert set(grid.cell_regions.tolist()) == {10, 20} and 7 in grid.bface_regions
    for fmt in ("vtu", "msh"):
        grid.write(tmp_path / f"g.{fmt}")
        assert_same(grid, Grid.read(tmp_path / f"g.{fmt}"), cell_attributes=False)


def test_grid_methods(tmp_path):
    grid = hand_made()
    grid.write(tmp_path / "g.vtu")
    back = Grid.read(tmp_path / "g.vtu")
    assert isinstance(back, Grid)
    assert_same(grid, back)
    grid.write(str(tmp_path / "g.data"), file_format="vtu")  # the format named, not guessed
    assert_same(grid, Grid.read(tmp_path / "g.data", "vtu"))


@pytest.mark.parametrize("fmt", FORMAT_PARAMS)
def test_point_data(fmt, tmp_path):
    grid = random_points()
    u = np.sin(grid.points[:, 0])
    flux = np.column_stack([u, 2 * u, 3 * u])
    suffix, kwargs, _ = FORMATS[fmt]
    meshio_io.write(grid, tmp_path / f"u.{suffix}", point_data={"u": u, "flux": flux}, **kwargs)
    back, point_data, cell_data = Grid.read(tmp_path / f"u.{suffix}", with_data=True)
    assert_same(grid, back, cell_attributes=False)
    np.testing.assert_array_equal(point_data["u"], u)
    np.testing.assert_array_equal(point_data["flux"], flux)
    assert point_data["u"].dtype.isnative
    assert "marker" not in point_data and "region" not in cell_data


@pytest.mark.parametrize("fmt", ["vtu", "vtk"])
def test_cell_data(fmt, tmp_path):
    grid = tensor()
    q = np.arange(grid.n_cells) * 0.25
    meshio_io.write(grid, tmp_path / f"q.{fmt}", cell_data={"q": q, "k": np.arange(grid.n_cells)})
    _, _, cell_data = Grid.read(tmp_path / f"q.{fmt}", with_data=True)
    np.testing.assert_array_equal(cell_data["q"], q)
    np.testing.assert_array_equal(cell_data["k"], np.arange(grid.n_cells))
    # what the file holds for the lines: NaN / 0
    mesh = meshio.read(tmp_path / f"q.{fmt}")
    assert np.isnan(mesh.cell_data["q"][1]).all() and (mesh.cell_data["k"][1] == 0).all()


@pytest.mark.parametrize("fmt", ["gmsh41-binary", "gmsh41-ascii", pytest.param("xdmf", marks=XDMF_SKIP)])
def test_cell_data_more_formats(fmt, tmp_path):
    grid = two_regions(tmp_path)  # cell regions interleaved: Gmsh 4.1 needs many element blocks
    rng = np.random.default_rng(1)
    q, vec = rng.random(grid.n_cells), rng.random((grid.n_cells, 3))
    suffix, kwargs, _ = FORMATS[fmt]
    meshio_io.write(grid, tmp_path / f"q.{suffix}", cell_data={"q": q, "vec": vec, "k": np.arange(grid.n_cells)},
                    **kwargs)
    back, point_data, cell_data = Grid.read(tmp_path / f"q.{suffix}", with_data=True)
    assert_same(grid, back)
    np.testing.assert_array_equal(cell_data["q"], q)
    np.testing.assert_array_equal(cell_data["vec"], vec)
    np.testing.assert_array_equal(cell_data["k"], np.arange(grid.n_cells))  # (Gmsh: as float)
    assert set(cell_data) == {"q", "vec", "k"} and point_data == {}


def test_file_layout(tmp_path):
    """What other tools see: triangle + line blocks, region cell data, marker point data."""
    grid = two_regions(tmp_path)
    meshio_io.write(grid, tmp_path / "g.vtu")
    mesh = meshio.read(tmp_path / "g.vtu")
    assert [block.type for block in mesh.cells] == ["triangle", "line"]
    np.testing.assert_array_equal(mesh.points[:, :2], grid.points)
    assert (mesh.points[:, 2] == 0).all()
    np.testing.assert_array_equal(mesh.cell_data["region"][0], grid.cell_regions)
    np.testing.assert_array_equal(mesh.cell_data["region"][1], grid.bface_regions)
    np.testing.assert_array_equal(mesh.point_data["marker"], grid.point_markers)
    np.testing.assert_array_equal(mesh.point_data["attribute_0"], grid.point_attributes[:, 0])
    meshio_io.write(grid, tmp_path / "g.msh", file_format="gmsh22")
    mesh = meshio.read(tmp_path / "g.msh", file_format="gmsh")
    np.testing.assert_array_equal(mesh.cell_data["gmsh:physical"][0], grid.cell_regions)
    np.testing.assert_array_equal(mesh.cell_data["gmsh:geometrical"][1], grid.bface_regions)


@pytest.mark.parametrize("binary", [True, False])
def test_gmsh41_file_layout(binary, tmp_path):
    """What other tools see in a Gmsh 4.1 file: the nodes in order, the lines then the
    triangles in order in blocks of one region each, the regions as physical groups."""
    grid = two_regions(tmp_path)
    meshio_io.write(grid, tmp_path / "g.msh", binary=binary)
    mesh = meshio.read(tmp_path / "g.msh")
    np.testing.assert_array_equal(mesh.points[:, :2], grid.points)
    assert (mesh.point_data["gmsh:dim_tags"] == [2, 1]).all()
    kinds = [block.type for block in mesh.cells]
    n_lines = kinds.count("line")
    assert kinds == ["line"] * n_lines + ["triangle"] * (len(kinds) - n_lines)
    np.testing.assert_array_equal(np.concatenate([b.data for b in mesh.cells[:n_lines]]), grid.bfaces)
    np.testing.assert_array_equal(np.concatenate([b.data for b in mesh.cells[n_lines:]]), grid.cells)
    physical = mesh.cell_data["gmsh:physical"]
    geometrical = mesh.cell_data["gmsh:geometrical"]
    np.testing.assert_array_equal(np.concatenate(physical[:n_lines]), grid.bface_regions)
    np.testing.assert_array_equal(np.concatenate(physical[n_lines:]), grid.cell_regions)
    # one entity per region, numbered in order of first appearance
    for blocks, regions in ((slice(0, n_lines), grid.bface_regions), (slice(n_lines, None), grid.cell_regions)):
        _, first = np.unique(regions, return_index=True)
        tag = {int(r): i + 1 for i, r in enumerate(regions[np.sort(first)])}
        for phys, geo in zip(physical[blocks], geometrical[blocks]):
            assert len(set(phys.tolist())) == 1 and (geo == tag[int(phys[0])]).all()
    # every block is a maximal run of one region
    for blocks in (physical[:n_lines], physical[n_lines:]):
        assert all(a[0] != b[0] for a, b in zip(blocks, blocks[1:]))


@pytest.mark.skipif(not HAVE_GMSH, reason="the gmsh package (Gmsh itself) is not installed")
@pytest.mark.parametrize("binary", [True, False])
def test_gmsh_itself_reads_gmsh41(binary, tmp_path):
    """Gmsh (its Python API) reads the file: nodes, triangles per physical group, names."""
    import gmsh

    grid = two_regions(tmp_path)
    path = tmp_path / "g.msh"
    meshio_io.write(grid, path, binary=binary, point_data={"u": grid.points[:, 0] * 2})
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        tags, coords, _ = gmsh.model.mesh.getNodes()
        xyz = np.asarray(coords).reshape(-1, 3)
        np.testing.assert_array_equal(xyz[np.argsort(tags), :2], grid.points)
        groups = gmsh.model.getPhysicalGroups()
        assert sorted(groups) == sorted({(2, int(r)) for r in grid.cell_regions} | {(1, int(r)) for r in grid.bface_regions})
        for dim, region in groups:
            found = []
            for entity in gmsh.model.getEntitiesForPhysicalGroup(dim, region):
                _, _, nodes = gmsh.model.mesh.getElements(dim, entity)
                found.append(np.asarray(nodes[0], dtype=np.int64).reshape(-1, dim + 1) - 1)
            expected = grid.cells[grid.cell_regions == region] if dim == 2 else grid.bfaces[grid.bface_regions == region]
            assert sorted(map(tuple, np.concatenate(found).tolist())) == sorted(map(tuple, expected.tolist()))
        views = {gmsh.option.getString(f"View[{gmsh.view.getIndex(v)}].Name"): v for v in gmsh.view.getTags()}
        assert set(views) == {"marker", "attribute_0", "cell_attribute_0", "u"}
        kind, tags, data, _, _ = gmsh.view.getModelData(views["u"], 0)
        assert kind == "NodeData"
        np.testing.assert_array_equal(np.asarray(data)[np.argsort(tags), 0], grid.points[:, 0] * 2)
        kind, tags, data, _, _ = gmsh.view.getModelData(views["cell_attribute_0"], 0)
        assert kind == "ElementData"
        values = np.asarray(data)[np.argsort(tags), 0]  # the lines first (NaN), then the cells
        np.testing.assert_array_equal(values[len(grid.bfaces):], grid.cell_attributes[:, 0])
    finally:
        gmsh.finalize()


def test_no_bfaces(tmp_path):
    grid = Grid(points=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], cells=[[0, 1, 2]])
    assert len(grid.bfaces) == 0
    meshio_io.write(grid, tmp_path / "t.vtu")
    mesh = meshio.read(tmp_path / "t.vtu")
    assert [block.type for block in mesh.cells] == ["triangle"]
    back = Grid.read(tmp_path / "t.vtu")
    # no line cells in the file: the boundary edges become bfaces
    assert sorted(map(tuple, back.bfaces.tolist())) == [(0, 1), (1, 2), (2, 0)]


# ---------------------------------------------------------------------------
# meshes written by meshio directly (other tools)
# ---------------------------------------------------------------------------


def test_foreign_mesh_without_regions(tmp_path):
    g = tensor()
    cells = np.array(g.cells)
    cells[::3] = cells[::3, ::-1]  # some clockwise triangles
    meshio.write(tmp_path / "plain.vtu", meshio.Mesh(g.points, [("triangle", cells)]))
    back = Grid.read(tmp_path / "plain.vtu")
    np.testing.assert_array_equal(back.points, g.points)
    assert (back.cell_areas > 0).all()
    assert {frozenset(c) for c in back.cells.tolist()} == {frozenset(c) for c in g.cells.tolist()}
    assert (back.cell_regions == 1).all() and (back.bface_regions == 1).all()
    assert (back.point_markers == 0).all()
    # bfaces: the boundary edges, counterclockwise (each one an edge of its cell, in order)
    assert len(back.bfaces) == len(g.bfaces)
    assert {frozenset(e) for e in back.bfaces.tolist()} == {frozenset(e) for e in g.bfaces.tolist()}
    directed = {(int(c[i]), int(c[(i + 1) % 3])) for c in back.cells for i in range(3)}
    assert all((int(a), int(b)) in directed for a, b in back.bfaces)


def test_foreign_mesh_with_lines_no_data(tmp_path):
    g = tensor()
    mesh = meshio.Mesh(np.column_stack([g.points, np.zeros(g.n_points)]),
                       [("vertex", np.array([[0]])), ("line", g.bfaces[:3]), ("triangle", g.cells)])
    meshio.write(tmp_path / "lines.vtu", mesh)
    back = Grid.read(tmp_path / "lines.vtu")
    np.testing.assert_array_equal(back.bfaces, g.bfaces[:3])
    np.testing.assert_array_equal(back.cells, g.cells)
    assert (back.bface_regions == 1).all() and (back.cell_regions == 1).all()


def test_foreign_gmsh_physical_groups(tmp_path):
    g = tensor()
    physical = [np.arange(g.n_cells) % 2 + 5, np.full(len(g.bfaces), 9)]
    mesh = meshio.Mesh(np.column_stack([g.points, np.zeros(g.n_points)]), [("triangle", g.cells), ("line", g.bfaces)],
                       cell_data={"gmsh:physical": physical, "gmsh:geometrical": physical})
    meshio.write(tmp_path / "phys.msh", mesh, file_format="gmsh22")
    back = Grid.read(tmp_path / "phys.msh")
    np.testing.assert_array_equal(back.cell_regions, physical[0])
    np.testing.assert_array_equal(back.bface_regions, physical[1])


def test_foreign_higher_order_and_blocks(tmp_path):
    g = tensor()
    half = g.n_cells // 2
    six = np.column_stack([g.cells, g.cells])  # corner columns first; the rest is ignored
    mesh = meshio.Mesh(g.points, [("triangle", g.cells[:half]), ("triangle6", six[half:])],
                       cell_data={"region": [np.full(half, 2), np.full(g.n_cells - half, 3)]})
    back = Grid.from_meshio(mesh)
    np.testing.assert_array_equal(back.cells, g.cells)
    np.testing.assert_array_equal(back.cell_regions, [2] * half + [3] * (g.n_cells - half))


# ---------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------


def test_read_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothere.vtu"):
        Grid.read(tmp_path / "nothere.vtu")
    quads = meshio.Mesh(np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]]), [("quad", np.array([[0, 1, 2, 3]]))])
    meshio.write(tmp_path / "quad.vtu", quads)
    with pytest.raises(InvalidInputError, match="quad"):
        Grid.read(tmp_path / "quad.vtu")
    lifted = meshio.Mesh(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 1]]), [("triangle", np.array([[0, 1, 2]]))])
    with pytest.raises(InvalidInputError, match="planar"):
        Grid.from_meshio(lifted)
    lines = meshio.Mesh(np.array([[0.0, 0], [1, 0]]), [("line", np.array([[0, 1]]))])
    with pytest.raises(InvalidInputError, match="no triangle"):
        Grid.from_meshio(lines)
    (tmp_path / "junk.vtu").write_text("not xml at all")
    with pytest.raises(InvalidInputError, match="cannot read"):
        Grid.read(tmp_path / "junk.vtu")
    frac = meshio.Mesh(np.array([[0.0, 0], [1, 0], [0, 1]]), [("triangle", np.array([[0, 1, 2]]))],
                       cell_data={"region": [np.array([1.5])]})
    with pytest.raises(InvalidInputError, match="^Grid.cell_regions: cell 0 has a non-integer value 1.5$"):
        Grid.from_meshio(frac)
    meshio.write(tmp_path / "frac.vtu", frac)
    with pytest.raises(InvalidInputError) as caught:  # the Grid's rule, and the file that broke it
        Grid.read(tmp_path / "frac.vtu")
    assert str(caught.value) == f"{tmp_path / 'frac.vtu'}: Grid.cell_regions: cell 0 has a non-integer value 1.5"


def test_write_errors(tmp_path):
    grid = tensor()
    with pytest.raises(InvalidInputError, match="Grid"):
        meshio_io.write(np.zeros((3, 2)), tmp_path / "x.vtu")
    with pytest.raises(InvalidInputError, match="taken"):
        meshio_io.write(grid, tmp_path / "x.vtu", point_data={"marker": np.zeros(grid.n_points)})
    with pytest.raises(InvalidInputError, match="one per point"):
        meshio_io.write(grid, tmp_path / "x.vtu", point_data={"u": np.zeros(grid.n_points + 1)})
    with pytest.raises(InvalidInputError, match="one per cell"):
        meshio_io.write(grid, tmp_path / "x.vtu", cell_data={"q": np.zeros(grid.n_cells + 1)})
    with pytest.raises(InvalidInputError, match="VTU"):
        meshio_io.write(grid, tmp_path / "x.msh", file_format="gmsh22", cell_data={"q": np.zeros(grid.n_cells)})
    with pytest.raises(InvalidInputError, match="gmsh40"):
        meshio_io.write(grid, tmp_path / "x.msh", file_format="gmsh40")
    with pytest.raises(InvalidInputError, match="1, 3 or 9 components"):
        meshio_io.write(grid, tmp_path / "x.msh", point_data={"v": np.zeros((grid.n_points, 2))})
    with pytest.raises(InvalidInputError, match="only the keyword binary"):
        meshio_io.write(grid, tmp_path / "x.msh", float_fmt=".3e")
    with pytest.raises(InvalidInputError, match="taken"):
        meshio_io.write(grid, tmp_path / "x.msh", cell_data={"gmsh:physical": np.zeros(grid.n_cells)})
    with pytest.raises(InvalidInputError, match="file_format"):
        meshio_io.write(grid, tmp_path / "x.unknownext")
    assert not (tmp_path / "x.vtu").exists() and not (tmp_path / "x.msh").exists()
    assert list(tmp_path.iterdir()) == []  # no partial files left either


def test_meshio_warnings_become_python_warnings(tmp_path):
    with pytest.warns(UserWarning, match="Discarding line"):  # STL keeps triangles only
        meshio_io.write(tensor(), tmp_path / "x.stl")


@pytest.mark.skipif(HAVE_H5PY, reason="h5py is installed")
def test_xdmf_without_h5py(tmp_path):
    with pytest.raises(ImportError, match="h5py"):
        meshio_io.write(tensor(), tmp_path / "x.xdmf")


def test_missing_meshio(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "meshio", None)  # import meshio -> ImportError
    with pytest.raises(ImportError, match=r"pip install delmesh\[io\]"):
        meshio_io.write(tensor(), tmp_path / "x.vtu")
    with pytest.raises(ImportError, match=r"delmesh\[io\]"):
        Grid.read(tmp_path / "x.vtu")
