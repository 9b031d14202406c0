"""delmesh.io.skfem_io: Grids to and from scikit-fem meshes, and the example that solves
one Poisson problem with scikit-fem (P1) and with delmesh.fvm on the same grid."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

skfem = pytest.importorskip("skfem")

import delmesh  # noqa: E402
from delmesh import Grid, InvalidInputError  # noqa: E402
from delmesh.io import skfem_io  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def load_example():
    spec = importlib.util.spec_from_file_location("skfem_poisson_example", ROOT / "examples" / "skfem_poisson.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def example():
    return load_example()


@pytest.fixture(scope="module")
def two_regions(example):
    return example.make_grid(0.01)


def first_appearance_order(regions: np.ndarray) -> np.ndarray:
    """The permutation that groups ``regions`` by value, values in order of first
    appearance, stable within each group (what a round trip does to bfaces)."""
    _, first = np.unique(regions, return_index=True)
    rank = {int(r): i for i, r in enumerate(regions[np.sort(first)])}
    return np.argsort([rank[int(r)] for r in regions], kind="stable")


def same_cycle(a, b) -> bool:
    """Whether the rows of a and b are the same triangles with the same cyclic order."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and all(
        any(list(x) == list(np.roll(y, s)) for s in range(3)) for x, y in zip(a.tolist(), b.tolist()))


def hand_made() -> Grid:
    """Two squares side by side; regions 0 and -2; an interface bface running each way
    round; an outer side of region 7 made of two faces."""
    points = [[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1]]
    cells = [[0, 1, 4], [0, 4, 5], [1, 2, 3], [1, 3, 4]]
    bfaces = [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [4, 1], [1, 4]]
    return Grid(points=points, cells=cells, bfaces=bfaces, cell_regions=[0, 0, -2, -2],
                bface_regions=[7, 7, 3, 7, 7, 4, 9, 10])


def random_points() -> Grid:
    return delmesh.triangulate(np.random.default_rng(5).random((60, 2)))


GRIDS = {
    "tensor": lambda ex: Grid.tensor([0.0, 0.3, 1.0, 1.5], [0.0, 0.5, 2.0]),
    "two-regions": lambda ex: ex.make_grid(0.02),
    "hand-made": lambda ex: hand_made(),
    "random": lambda ex: random_points(),
}


# ---------------------------------------------------------------------------
# Grid -> MeshTri
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("which", list(GRIDS))
def test_mesh_contents(which, example):
    grid = GRIDS[which](example)
    mesh = grid.to_skfem(sort_t=False)
    assert isinstance(mesh, skfem.MeshTri)
    np.testing.assert_array_equal(mesh.p, grid.points.T)
    np.testing.assert_array_equal(mesh.t, grid.cells.T)
    # one subdomain per cell region, holding exactly its cells
    assert sorted(mesh.subdomains) == sorted(f"region{r}" for r in set(grid.cell_regions.tolist()))
    for r in set(grid.cell_regions.tolist()):
        np.testing.assert_array_equal(np.sort(mesh.subdomains[f"region{r}"]), np.nonzero(grid.cell_regions == r)[0])
    # one boundary per bface region, on exactly the facets of its bfaces
    assert sorted(mesh.boundaries) == sorted(f"region{r}" for r in set(grid.bface_regions.tolist()))
    for r in set(grid.bface_regions.tolist()):
        facets = mesh.facets[:, mesh.boundaries[f"region{r}"]].T
        expected = grid.bfaces[grid.bface_regions == r]
        assert sorted(map(sorted, facets.tolist())) == sorted(map(sorted, expected.tolist()))


def test_default_sorts_t_like_skfem(two_regions):
    mesh = two_regions.to_skfem()
    assert (np.diff(mesh.t, axis=0) > 0).all()  # scikit-fem's sorted element vertices
    back = Grid.from_skfem(mesh)
    assert same_cycle(back.cells, two_regions.cells)
    assert (back.cell_areas > 0).all()


def test_oriented_boundary_normals(example):
    """scikit-fem's facet normals on an interface point to the right of each bface's
    direction, as the outward normals do on a counterclockwise outer boundary."""
    grid = hand_made()
    mesh = grid.to_skfem(sort_t=False)
    element = skfem.ElementTriP1()
    for r in (9, 10, 7):  # interface 1 -> 4, interface 4 -> 1, outer boundary
        faces = grid.bfaces[grid.bface_regions == r]
        basis = skfem.FacetBasis(mesh, element, facets=mesh.boundaries[f"region{r}"])
        d = grid.points[faces[:, 1]] - grid.points[faces[:, 0]]
        right = np.column_stack([d[:, 1], -d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
        normals = basis.normals.mean(axis=2).T  # (facets, 2), constant on each facet
        np.testing.assert_allclose(normals, right, atol=1e-14)
    # the two interfaces lie on one facet, running opposite ways: one of them needs ori = 1
    kinds = {r: isinstance(mesh.boundaries[f"region{r}"], skfem_io_oriented()) for r in (9, 10)}
    assert sorted(kinds.values()) == [False, True]
    assert not isinstance(mesh.boundaries["region7"], skfem_io_oriented())


def skfem_io_oriented():
    from skfem.generic_utils import OrientedBoundary

    return OrientedBoundary


def test_names(two_regions):
    mesh = two_regions.to_skfem({2: "stiff"}, {5: "interface", 1: "bottom"})
    assert set(mesh.subdomains) == {"region1", "stiff"}
    assert set(mesh.boundaries) == {"bottom", "region2", "region3", "region4", "interface"}
    assert len(mesh.boundaries["interface"]) == np.count_nonzero(two_regions.bface_regions == 5)
    back = Grid.from_skfem(mesh, {"stiff": 2}, {"interface": 5, "bottom": 1})
    np.testing.assert_array_equal(back.cell_regions, two_regions.cell_regions)
    assert sorted(back.bface_regions.tolist()) == sorted(two_regions.bface_regions.tolist())
    with pytest.raises(InvalidInputError, match=r"subdomains=\{'stiff'"):
        Grid.from_skfem(mesh, boundaries={"interface": 5, "bottom": 1})
    with pytest.raises(InvalidInputError, match=r"'interface' has no region number"):
        Grid.from_skfem(mesh, {"stiff": 2})
    assert skfem_io.region_name(-3) == "region-3"


def test_to_skfem_errors(two_regions):
    with pytest.raises(InvalidInputError, match=r"\[7\].*not cell regions"):
        two_regions.to_skfem({7: "nowhere"})
    with pytest.raises(InvalidInputError, match="both be called 'region1'"):
        two_regions.to_skfem({2: "region1"})
    with pytest.raises(InvalidInputError, match="both be called 'x'"):
        two_regions.to_skfem(boundaries={1: "x", 2: "x"})
    with pytest.raises(InvalidInputError, match="non-empty string"):
        two_regions.to_skfem({1: ""})
    square = Grid.tensor([0.0, 1.0], [0.0, 1.0])
    diagonal = Grid(points=square.points, cells=square.cells, bfaces=[[0, 3]], bface_regions=[1])  # interior edge
    assert len(diagonal.to_skfem().boundaries["region1"]) == 1
    bad = Grid(points=square.points, cells=square.cells[:1], bfaces=[[0, 3], [3, 2]])  # 3-2 is no edge of cell 0
    with pytest.raises(InvalidInputError, match=r"bface 1 \(3, 2\) is not an edge"):
        bad.to_skfem()
    with pytest.raises(InvalidInputError, match="no cells"):
        Grid(points=square.points, cells=np.zeros((0, 3), np.int64)).to_skfem()
    with pytest.raises(InvalidInputError, match="delmesh.Grid"):
        skfem_io.to_skfem(np.zeros((3, 2)))


# ---------------------------------------------------------------------------
# round trips Grid -> MeshTri -> Grid
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("sort_t", [False, True])
@pytest.mark.parametrize("which", list(GRIDS))
def test_round_trip(which, sort_t, example):
    grid = GRIDS[which](example)
    back = Grid.from_skfem(grid.to_skfem(sort_t=sort_t))
    np.testing.assert_array_equal(back.points, grid.points)
    assert back.points.dtype == np.float64 and back.cells.dtype == np.int64 and back.bfaces.dtype == np.int64
    if sort_t:
        assert same_cycle(back.cells, grid.cells)
    else:
        np.testing.assert_array_equal(back.cells, grid.cells)
    np.testing.assert_array_equal(back.cell_regions, grid.cell_regions)
    order = first_appearance_order(grid.bface_regions)
    np.testing.assert_array_equal(back.bfaces, grid.bfaces[order])
    np.testing.assert_array_equal(back.bface_regions, grid.bface_regions[order])
    assert back.bface_regions.dtype == np.int64


def test_round_trip_keeps_contiguous_bface_order():
    grid = Grid.tensor(np.linspace(0, 1, 5), np.linspace(0, 2, 4))  # bface regions 1, 2, 3, 4 in turn
    back = Grid.from_skfem(grid.to_skfem(sort_t=False))
    np.testing.assert_array_equal(back.bfaces, grid.bfaces)
    np.testing.assert_array_equal(back.bface_regions, grid.bface_regions)


def test_clockwise_outer_bface_comes_back_counterclockwise():
    square = Grid.tensor([0.0, 1.0], [0.0, 1.0])
    faces = np.array(square.bfaces)
    faces[0] = faces[0][::-1]  # cell on its right: no cell on its left
    grid = Grid(points=square.points, cells=square.cells, bfaces=faces, bface_regions=square.bface_regions)
    back = Grid.from_skfem(grid.to_skfem())
    np.testing.assert_array_equal(back.bfaces, square.bfaces)


def test_no_bfaces_stays_without():
    grid = Grid(points=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], cells=[[0, 1, 2]])
    mesh = grid.to_skfem()
    assert mesh.boundaries == {}
    back = Grid.from_skfem(mesh)
    assert back.bfaces.shape == (0, 2)


# ---------------------------------------------------------------------------
# meshes made by scikit-fem
# ---------------------------------------------------------------------------


def test_hand_built_skfem_mesh():
    """A unit square of two clockwise triangles, named by hand, against the Grid written out."""
    p = np.array([[0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 1.0, 1.0]])
    t = np.array([[0, 2], [2, 0], [1, 3]])  # (0, 2, 1) and (2, 0, 3): both clockwise
    mesh = skfem.MeshTri(p, t, sort_t=False)
    mesh = mesh.with_subdomains({"region4": np.array([1])}).with_boundaries(
        {"bottom": lambda x: x[1] == 0.0, "diagonal": lambda x: np.isclose(x[0], x[1])}, boundaries_only=False)
    grid = Grid.from_skfem(mesh, boundaries={"bottom": 1, "diagonal": 8}, default_region=2)
    np.testing.assert_array_equal(grid.points, p.T)
    np.testing.assert_array_equal(grid.cells, [[0, 1, 2], [2, 3, 0]])
    np.testing.assert_array_equal(grid.cell_regions, [2, 4])
    np.testing.assert_array_equal(grid.bface_regions, [1, 8])
    np.testing.assert_array_equal(grid.bfaces[0], [0, 1])  # the bottom, inside on its left
    assert sorted(grid.bfaces[1].tolist()) == [0, 2]
    assert (grid.point_markers == 0).all() and grid.point_attributes.shape == (4, 0)


def test_skfem_tensor_with_defaults():
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, 5), np.linspace(0, 2, 3)).with_defaults()
    with pytest.raises(InvalidInputError, match="no region number"):
        Grid.from_skfem(mesh)
    sides = {"bottom": 1, "right": 2, "top": 3, "left": 4}
    grid = Grid.from_skfem(mesh, boundaries=sides)
    assert (grid.cell_areas > 0).all() and (grid.cell_regions == 1).all()
    reference = Grid.tensor(np.linspace(0, 1, 5), np.linspace(0, 2, 3))
    assert sorted(grid.bface_regions.tolist()) == sorted(reference.bface_regions.tolist())
    x, y = grid.points[:, 0], grid.points[:, 1]
    on = {"bottom": y == 0, "right": x == 1, "top": y == 2, "left": x == 0}
    for name, r in sides.items():
        faces = grid.bfaces[grid.bface_regions == r]
        assert on[name][faces].all()
    # the outer boundary runs counterclockwise: the domain is on the left of each face
    d = grid.points[grid.bfaces[:, 1]] - grid.points[grid.bfaces[:, 0]]
    to_centre = np.array([0.5, 1.0]) - grid.points[grid.bfaces[:, 0]]
    assert (d[:, 0] * to_centre[:, 1] - d[:, 1] * to_centre[:, 0] > 0).all()


def test_skfem_mesh_without_names():
    mesh = skfem.MeshTri.init_sqsymmetric().refined(1)
    assert mesh.boundaries is None and mesh.subdomains is None
    grid = Grid.from_skfem(mesh)
    assert (grid.cell_regions == 1).all() and (grid.bface_regions == 1).all()
    assert len(grid.bfaces) == len(mesh.boundary_facets())
    directed = {(int(c[i]), int(c[(i + 1) % 3])) for c in grid.cells for i in range(3)}
    assert all((int(a), int(b)) in directed for a, b in grid.bfaces)  # each face as in its cell


def test_skfem_quadratic_mesh_keeps_vertices():
    linear = skfem.MeshTri.init_symmetric()
    grid = Grid.from_skfem(skfem.MeshTri2.from_mesh(linear))
    np.testing.assert_array_equal(grid.points, linear.p.T)
    assert same_cycle(grid.cells, Grid.from_skfem(linear).cells)


def test_from_skfem_errors():
    mesh = skfem.MeshTri.init_symmetric()
    both = mesh.with_subdomains({"region1": np.array([0, 1]), "region2": np.array([1, 2])})
    with pytest.raises(InvalidInputError, match="element 1 is in subdomain 'region2'"):
        Grid.from_skfem(both)
    same = mesh.with_subdomains({"a": np.array([0, 1]), "b": np.array([1, 2])})
    assert Grid.from_skfem(same, {"a": 5, "b": 5}).cell_regions.tolist() == [5, 5, 5, 1]
    outside = mesh.with_boundaries({"region1": np.array([0, 999])})
    with pytest.raises(InvalidInputError, match=r"^from_skfem: boundary 'region1': entry 1 refers to facet 999, "
                                                r"out of range 0\.\.7$"):
        Grid.from_skfem(outside)
    with pytest.raises(InvalidInputError, match="integer region"):
        Grid.from_skfem(mesh.with_boundaries({"x": np.array([0])}), boundaries={"x": 1.5})
    with pytest.raises(InvalidInputError, match="triangle mesh"):
        Grid.from_skfem(skfem.MeshQuad())


def test_missing_skfem(monkeypatch):
    monkeypatch.setitem(sys.modules, "skfem", None)  # import skfem -> ImportError
    with pytest.raises(ImportError, match=r"pip install delmesh\[fem\]"):
        Grid.tensor([0.0, 1.0], [0.0, 1.0]).to_skfem()
    with pytest.raises(ImportError, match=r"delmesh\[fem\]"):
        Grid.from_skfem(object())


def test_import_delmesh_does_not_import_skfem():
    code = ("import sys, delmesh, delmesh.io.skfem_io; delmesh.Grid.tensor([0.0, 1.0], [0.0, 1.0]); "
            "assert 'skfem' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


# ---------------------------------------------------------------------------
# the example: P1 (scikit-fem) and finite volumes (delmesh.fvm) on one grid
# ---------------------------------------------------------------------------


def test_same_matrix_without_sources(example, monkeypatch):
    """Without a source and Neumann data both methods solve the same linear system on a
    Delaunay grid (the cotangent matrix, k weighted per region): the solutions agree to
    round-off. A subdomain or boundary mixed up in the bridge would show here."""
    monkeypatch.setattr(example, "source", lambda x, y: 0.0 * x)
    monkeypatch.setattr(example, "top_inflow", lambda x, y: 0.0 * x)
    grid = example.make_grid(0.005)
    u_fem, u_fvm = example.solve_fem(grid), example.solve_fvm(grid)
    assert np.abs(u_fem - u_fvm).max() < 1e-11 * np.abs(u_fvm).max()
    assert np.abs(u_fvm).max() > 0.1


def test_convergence_and_difference(example):
    rows = example.study([0.01 / 4**i for i in range(4)])
    assert [row["points"] for row in rows] == sorted(row["points"] for row in rows)
    orders = {key: example.order(rows, key) for key in ("fem_l2", "fvm_l2", "diff_l2", "fem_max", "diff_max")}
    print("orders", orders, "finest", rows[-1])
    # each method converges to the exact solution at second order ...
    assert orders["fem_l2"] >= 1.8 and orders["fvm_l2"] >= 1.8
    # (the maximum norm is O(h^2 |log h|) for P1, and on unstructured meshes whose layout
    # changes from one to the next its fitted order scatters more: 1.6-2.0 measured)
    assert orders["fem_max"] >= 1.5
    assert rows[-1]["fem_l2"] < 2e-4 and rows[-1]["fvm_l2"] < 1e-4
    # ... and the two discretisations approach each other at about second order too
    assert orders["diff_l2"] >= 1.7 and orders["diff_max"] >= 1.7
    assert all(b["diff_l2"] < a["diff_l2"] / 3 for a, b in zip(rows, rows[1:]))
    assert rows[-1]["diff_l2"] > 0  # they are different methods


def test_example_script_runs():
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "skfem_poisson.py"), "--levels", "2"],
                         check=True, capture_output=True, text=True).stdout
    assert "order" in out and len(out.strip().splitlines()) == 4
