"""Voronoi finite volumes (delmesh.fvm): geometry factors, convergence, balance, maximum principle.

References are independent of the code under test: exact solutions, analytic geometry
factors of tensor grids, Voronoi cell areas from scipy.spatial (Qhull), areas and
lengths of the domains.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial import Voronoi as QhullVoronoi

import delmesh
from delmesh import Grid, fvm
from delmesh.checks import is_delaunay

PI = np.pi


# ----------------------------------------------------------------------------- helpers
def unit_square(n: int) -> Grid:
    x = np.linspace(0.0, 1.0, n + 1)
    return Grid.tensor(x, x)


def boundary_faces(cells: np.ndarray) -> np.ndarray:
    """Edges with one cell, oriented as in that (counterclockwise) cell."""
    e = np.concatenate([cells[:, [1, 2]], cells[:, [2, 0]], cells[:, [0, 1]]])
    key = np.sort(e, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return e[cnt[inv.ravel()] == 1]


def lshape(n: int) -> Grid:
    """[0,1]^2 without (1/2,1]x(1/2,1] from a tensor grid (n even); bface regions:
    1 south y=0, 2 east x=1, 3 inner y=1/2, 4 inner x=1/2, 5 north y=1, 6 west x=0."""
    assert n % 2 == 0
    g = unit_square(n)
    c = g.points[g.cells].mean(axis=1)
    keep = ~((c[:, 0] > 0.5) & (c[:, 1] > 0.5))
    cells = g.cells[keep]
    used = np.unique(cells)
    renumber = np.full(g.n_points, -1)
    renumber[used] = np.arange(len(used))
    pts, cells = g.points[used], renumber[cells]
    bf = boundary_faces(cells)
    mid = pts[bf].mean(axis=1)
    x, y = mid[:, 0], mid[:, 1]
    eps = 1e-12
    reg = np.select([abs(y) < eps, abs(x - 1) < eps, abs(y - 0.5) < eps, abs(x - 0.5) < eps,
                     abs(y - 1) < eps, abs(x) < eps], [1, 2, 3, 4, 5, 6], 0)
    assert (reg > 0).all()
    return Grid(points=pts, cells=cells, bfaces=bf, cell_regions=np.ones(len(cells), np.int64), bface_regions=reg)


def classify_square_bfaces(grid: Grid, x0=0.0, x1=1.0, y0=0.0, y1=1.0) -> Grid:
    """Reclassify the hull faces of a rectangle into 1 south, 2 east, 3 north, 4 west."""
    mid = grid.points[grid.bfaces].mean(axis=1)
    d = np.column_stack([abs(mid[:, 1] - y0), abs(mid[:, 0] - x1), abs(mid[:, 1] - y1), abs(mid[:, 0] - x0)])
    reg = np.argmin(d, axis=1) + 1
    assert d.min(axis=1).max() < 1e-12
    return Grid(points=grid.points, cells=grid.cells, bfaces=grid.bfaces, cell_regions=grid.cell_regions,
                bface_regions=reg)


def jittered_square(n: int, seed: int = 0, amount: float = 0.25) -> Grid:
    """Delaunay grid of a jittered (n+1)^2 lattice of the unit square: interior points
    moved by up to amount*h, boundary points on the lattice (boundary-conforming)."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1.0, n + 1)
    X, Y = np.meshgrid(x, x)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    inner = (pts > 0).all(axis=1) & (pts < 1).all(axis=1)
    pts[inner] += rng.uniform(-amount, amount, (inner.sum(), 2)) / n
    return classify_square_bfaces(delmesh.triangulate(pts))


def fit_order(h, err) -> float:
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


def errors(grid: Grid, u: np.ndarray, exact: np.ndarray) -> tuple[float, float]:
    """Discrete L2 (with the control volumes) and max norms of u - exact."""
    vol = fvm.geometry_factors(grid).node_volumes
    d = u - exact
    return float(np.sqrt(np.sum(vol * d * d))), float(np.abs(d).max())


# ------------------------------------------------------------------- geometry factors
@pytest.mark.parametrize("make, area", [
    (lambda: unit_square(7), 1.0),
    (lambda: Grid.tensor(np.array([0.0, 0.1, 0.5, 0.6, 2.0]), np.array([-1.0, 0.0, 0.3, 3.0])), 2.0 * 4.0),
    (lambda: lshape(8), 0.75),
    (lambda: jittered_square(12, seed=1), 1.0),
    (lambda: delmesh.triangulate(np.random.default_rng(5).random((300, 2))), None),
])
def test_node_volumes_sum_to_area(make, area):
    grid = make()
    geom = fvm.geometry_factors(grid)
    if area is None:  # point set: the convex hull's area by the shoelace formula
        from scipy.spatial import ConvexHull
        area = ConvexHull(grid.points).volume
    assert geom.node_volumes.sum() == pytest.approx(area, rel=1e-12)
    np.testing.assert_allclose(geom.cell_node_volumes.sum(axis=1), grid.cell_areas, rtol=1e-10, atol=1e-15)
    # boundary shares: half of each face to each end, so they sum to the boundary length
    total = sum(geom.boundary_shares(r)[1].sum() for r in geom.bface_region_ids)
    lengths = np.linalg.norm(grid.points[grid.bfaces[:, 1]] - grid.points[grid.bfaces[:, 0]], axis=1)
    assert total == pytest.approx(lengths.sum(), rel=1e-12)


def test_region_volumes_sum_to_region_areas():
    grid = unit_square(8)
    c = grid.points[grid.cells].mean(axis=1)
    reg = np.where(c[:, 0] < 0.375, 1, 2)
    grid = Grid(points=grid.points, cells=grid.cells, bfaces=grid.bfaces, cell_regions=reg,
                bface_regions=grid.bface_regions)
    geom = fvm.geometry_factors(grid)
    assert geom.region_node_volumes(1).sum() == pytest.approx(0.375, rel=1e-12)
    assert geom.region_node_volumes(2).sum() == pytest.approx(0.625, rel=1e-12)
    assert fvm.integrate(grid, np.ones(grid.n_points), region=2) == pytest.approx(0.625, rel=1e-12)
    assert fvm.integrate(grid, grid.points[:, 0]) == pytest.approx(0.5, rel=1e-12)


def test_edge_factors_on_tensor_grid_are_analytic():
    x = np.array([0.0, 0.2, 0.5, 1.1, 1.3])
    y = np.array([0.0, 0.4, 0.5, 1.0])
    grid = Grid.tensor(x, y)
    geom = fvm.geometry_factors(grid)
    p = grid.points
    e = geom.edges
    d = p[e[:, 1]] - p[e[:, 0]]
    horizontal = np.abs(d[:, 1]) == 0
    vertical = np.abs(d[:, 0]) == 0
    diagonal = ~horizontal & ~vertical
    assert diagonal.sum() == (len(x) - 1) * (len(y) - 1)
    # right triangles: the diagonal's opposite angles are right angles
    np.testing.assert_array_equal(geom.edge_factors[diagonal], 0.0)
    # an axis edge: |sigma| / h = (half the neighbouring spacings across it) / its length
    def perp(coord, grid_coords):
        i = np.searchsorted(grid_coords, coord)
        lo = np.where(i > 0, grid_coords[np.maximum(i - 1, 0)], coord)
        hi = np.where(i < len(grid_coords) - 1, grid_coords[np.minimum(i + 1, len(grid_coords) - 1)], coord)
        return 0.5 * (hi - lo)
    ph = perp(p[e[horizontal, 0], 1], y)
    np.testing.assert_allclose(geom.edge_factors[horizontal], ph / np.abs(d[horizontal, 0]), rtol=1e-12)
    pv = perp(p[e[vertical, 0], 0], x)
    np.testing.assert_allclose(geom.edge_factors[vertical], pv / np.abs(d[vertical, 1]), rtol=1e-12)
    assert len(geom.negative_edges) == 0
    # tensor control volumes are the dual rectangles
    np.testing.assert_allclose(geom.node_volumes, perp(p[:, 0], x) * perp(p[:, 1], y), rtol=1e-12)


def test_control_volumes_are_voronoi_cells_inside():
    grid = jittered_square(16, seed=3)
    geom = fvm.geometry_factors(grid)
    vor = QhullVoronoi(grid.points)
    p = grid.points
    inside = np.flatnonzero((p > 0.2).all(axis=1) & (p < 0.8).all(axis=1))
    assert len(inside) > 50
    for k in inside:
        poly = vor.vertices[vor.regions[vor.point_region[k]]]
        c = poly - poly.mean(axis=0)
        order = np.argsort(np.arctan2(c[:, 1], c[:, 0]))
        q = poly[order]
        area = 0.5 * abs(np.dot(q[:, 0], np.roll(q[:, 1], -1)) - np.dot(q[:, 1], np.roll(q[:, 0], -1)))
        assert geom.node_volumes[k] == pytest.approx(area, rel=1e-9)
    # edge factors: the Voronoi face length over the edge length, for the same nodes
    lookup = {tuple(sorted(r)): i for i, r in enumerate(vor.ridge_points.tolist())}
    e = geom.edges
    checked = 0
    for i in np.flatnonzero(np.isin(e[:, 0], inside) & np.isin(e[:, 1], inside)):
        ridge = vor.ridge_vertices[lookup[tuple(sorted(e[i].tolist()))]]
        sigma = np.linalg.norm(vor.vertices[ridge[0]] - vor.vertices[ridge[1]])
        h = np.linalg.norm(p[e[i, 0]] - p[e[i, 1]])
        assert geom.edge_factors[i] == pytest.approx(sigma / h, rel=1e-7, abs=1e-9)
        checked += 1
    assert checked > 100


def test_obtuse_triangle_pieces_are_signed_and_reported():
    grid = Grid(points=[[0.0, 0.0], [1.0, 0.0], [0.5, 0.1]], cells=[[0, 1, 2]], bfaces=[[0, 1], [1, 2], [2, 0]])
    geom = fvm.geometry_factors(grid)
    assert geom.cell_node_volumes[0].sum() == pytest.approx(0.05, rel=1e-12)
    # the circumcentre lies below the base: the two acute vertices get negative pieces
    # (1/8)(|e_01|^2 cot(theta_2) + |e_02|^2 cot(theta_1)) and the obtuse one the rest
    theta = 2 * np.arctan(0.5 / 0.1)
    side2 = 0.5**2 + 0.1**2
    piece = (1.0 / np.tan(theta) + side2 * (0.5 / 0.1)) / 8
    np.testing.assert_allclose(geom.cell_node_volumes[0], [piece, piece, 0.05 - 2 * piece], rtol=1e-12)
    assert piece < 0
    assert geom.negative_pieces.tolist() == [[0, 0], [0, 1]]
    # edge 0-1 is opposite the obtuse angle: cot < 0
    i = int(np.flatnonzero((np.sort(geom.edges, axis=1) == [0, 1]).all(axis=1))[0])
    assert geom.edge_factors[i] == pytest.approx(0.5 / np.tan(theta), rel=1e-12)
    assert geom.negative_edges.tolist() == [i]


# --------------------------------------------------------------- manufactured solutions
class Manufactured:
    """u = exp(x - y/2) + x^2 y with delta = 1 + x/2 + y^2/4, f = -div(delta grad u)."""

    @staticmethod
    def u(x, y):
        return np.exp(x - 0.5 * y) + x * x * y

    @staticmethod
    def grad(x, y):
        e = np.exp(x - 0.5 * y)
        return e + 2 * x * y, -0.5 * e + x * x

    @staticmethod
    def delta(x, y):
        return 1.0 + 0.5 * x + 0.25 * y * y

    @classmethod
    def f(cls, x, y):
        e = np.exp(x - 0.5 * y)
        ux, uy = cls.grad(x, y)
        lap = (e + 2 * y) + 0.25 * e
        return -(cls.delta(x, y) * lap + 0.5 * ux + 0.5 * y * uy)

    @classmethod
    def inflow(cls, nx, ny):
        """delta du/dn on a boundary with outward normal (nx, ny)."""
        def g(x, y):
            ux, uy = cls.grad(x, y)
            return cls.delta(x, y) * (ux * nx + uy * ny)
        return g

    @classmethod
    def robin(cls, alpha, nx, ny):
        flux = cls.inflow(nx, ny)
        return fvm.Robin(alpha, lambda x, y: flux(x, y) + alpha * cls.u(x, y))


def test_sine_dirichlet_second_order_on_tensor_grids():
    hs, e2, emax = [], [], []
    for n in (8, 16, 32, 64, 128):
        grid = unit_square(n)
        u = fvm.solve(grid, delta=1.0, f=lambda x, y: 2 * PI**2 * np.sin(PI * x) * np.sin(PI * y),
                      bc={r: fvm.Dirichlet(0.0) for r in (1, 2, 3, 4)})
        x, y = grid.points.T
        a, b = errors(grid, u, np.sin(PI * x) * np.sin(PI * y))
        hs.append(1 / n), e2.append(a), emax.append(b)
    assert fit_order(hs, e2) == pytest.approx(2.0, abs=0.2)
    assert fit_order(hs, emax) == pytest.approx(2.0, abs=0.2)


def mixed_bc_square():
    m = Manufactured
    return {1: fvm.Dirichlet(m.u), 2: fvm.Neumann(m.inflow(1, 0)), 3: m.robin(2.0, 0, 1),
            4: fvm.Neumann(m.inflow(-1, 0))}


def test_mixed_bc_variable_delta_second_order_on_tensor_grids():
    m = Manufactured
    hs, e2, emax = [], [], []
    for n in (8, 16, 32, 64, 128):
        # a non-uniform tensor grid (smoothly graded)
        s = np.linspace(0.0, 1.0, n + 1)
        grid = Grid.tensor(s + 0.1 * np.sin(PI * s) / PI, s)
        u = fvm.solve(grid, delta=m.delta, f=m.f, bc=mixed_bc_square())
        a, b = errors(grid, u, m.u(*grid.points.T))
        hs.append(1 / n), e2.append(a), emax.append(b)
    assert fit_order(hs, e2) == pytest.approx(2.0, abs=0.2)
    assert fit_order(hs, emax) == pytest.approx(2.0, abs=0.2)
    assert emax[-1] < 1e-3


def lshape_bc():
    m = Manufactured
    return {1: fvm.Dirichlet(m.u), 2: fvm.Neumann(m.inflow(1, 0)), 3: m.robin(1.0, 0, 1),
            4: fvm.Neumann(m.inflow(1, 0)), 5: fvm.Dirichlet(m.u), 6: m.robin(0.5, -1, 0)}


def test_mixed_bc_second_order_on_lshape():
    m = Manufactured
    hs, e2, emax = [], [], []
    for n in (8, 16, 32, 64, 128):
        grid = lshape(n)
        u = fvm.solve(grid, delta=m.delta, f=m.f, bc=lshape_bc())
        a, b = errors(grid, u, m.u(*grid.points.T))
        hs.append(1 / n), e2.append(a), emax.append(b)
    assert fit_order(hs, e2) == pytest.approx(2.0, abs=0.2)
    assert fit_order(hs, emax) == pytest.approx(2.0, abs=0.2)


def test_second_order_on_jittered_delaunay_grids():
    m = Manufactured
    hs, e2, emax = [], [], []
    for n in (8, 16, 32, 64):
        grid = jittered_square(n, seed=n)
        u = fvm.solve(grid, delta=m.delta, f=m.f, bc=mixed_bc_square())
        a, b = errors(grid, u, m.u(*grid.points.T))
        hs.append(1 / n), e2.append(a), emax.append(b)
    assert fit_order(hs, e2) == pytest.approx(2.0, abs=0.2)
    assert fit_order(hs, emax) > 1.5   # max norm on random grids: noisier


def test_iterative_solver_agrees_with_direct():
    m = Manufactured
    grid = lshape(32)
    direct = fvm.solve(grid, delta=m.delta, f=m.f, bc=lshape_bc())
    for method, pre in (("cg", "auto"), ("cg", "jacobi"), ("bicgstab", "ilu")):
        it = fvm.solve(grid, delta=m.delta, f=m.f, bc=lshape_bc(), method=method, preconditioner=pre, rtol=1e-12)
        np.testing.assert_allclose(it, direct, atol=1e-9)
    with pytest.raises(delmesh.InvalidInputError, match="symmetric"):
        fvm.solve(grid, delta=m.delta, f=m.f, bc=lshape_bc(), method="cg", preconditioner="ilu")


# ----------------------------------------------------- piecewise constant coefficients
def strip(x, regions_at, ny=3):
    grid = Grid.tensor(x, np.linspace(0.0, 0.1, ny))
    c = grid.points[grid.cells].mean(axis=1)
    return Grid(points=grid.points, cells=grid.cells, bfaces=grid.bfaces, cell_regions=regions_at(c[:, 0]),
                bface_regions=grid.bface_regions)


@pytest.mark.parametrize("east", ["dirichlet", "neumann"])
def test_piecewise_constant_delta_gives_exact_piecewise_linear(east):
    d1, d2, a = 1.0, 25.0, 0.35
    x = np.sort(np.concatenate([[0.0, a, 1.0], np.random.default_rng(2).uniform(0, 1, 17)]))
    grid = strip(x, lambda cx: np.where(cx < a, 1, 2))
    if east == "dirichlet":
        q = 1.0 / (a / d1 + (1 - a) / d2)          # the flux through the strip for u(0)=0, u(1)=1
        bc2 = fvm.Dirichlet(1.0)
    else:
        q = -3.0                                   # delta du/dn = q at x = 1 (outflow 3)
        bc2 = fvm.Neumann(q)
    bc = {1: fvm.Neumann(0.0), 2: bc2, 3: fvm.Neumann(0.0), 4: fvm.Dirichlet(0.0)}
    u = fvm.solve(grid, delta={1: d1, 2: d2}, bc=bc)
    xs = grid.points[:, 0]
    exact = np.where(xs < a, q * xs / d1, q * a / d1 + q * (xs - a) / d2)
    np.testing.assert_allclose(u, exact, atol=1e-10 * max(1, abs(exact).max()))
    # the flux through both ends equals q (in at x=1 / out at x=0), times the strip width
    assert fvm.boundary_flux(grid, u, {1: d1, 2: d2}, 4, bc=bc) == pytest.approx(-0.1 * q, rel=1e-9)
    assert fvm.boundary_flux(grid, u, {1: d1, 2: d2}, 2, bc=bc) == pytest.approx(0.1 * q, rel=1e-9)


def test_piecewise_constant_delta_exact_on_unstructured_strip():
    # columns of points at fixed x (the interface x = 0.4 among them), jittered in y
    rng = np.random.default_rng(7)
    xs = np.linspace(0.0, 1.0, 11)
    ys = np.linspace(0.0, 0.5, 11)
    X, Y = np.meshgrid(xs, ys)
    Y[1:-1, :] += rng.uniform(-0.01, 0.01, Y[1:-1, :].shape)
    grid = classify_square_bfaces(delmesh.triangulate(np.column_stack([X.ravel(), Y.ravel()])), y1=0.5)
    p = grid.points[grid.cells]
    assert not ((p[:, :, 0].min(axis=1) < 0.4 - 1e-12) & (p[:, :, 0].max(axis=1) > 0.4 + 1e-12)).any()
    reg = np.where(p[:, :, 0].mean(axis=1) < 0.4, 1, 2)
    grid = Grid(points=grid.points, cells=grid.cells, bfaces=grid.bfaces, cell_regions=reg,
                bface_regions=grid.bface_regions)
    d1, d2 = 3.0, 0.2
    q = 1.0 / (0.4 / d1 + 0.6 / d2)
    u = fvm.solve(grid, delta={1: d1, 2: d2},
                  bc={1: fvm.Neumann(0), 2: fvm.Dirichlet(1.0), 3: fvm.Neumann(0), 4: fvm.Dirichlet(0.0)})
    x = grid.points[:, 0]
    np.testing.assert_allclose(u, np.where(x < 0.4, q * x / d1, q * 0.4 / d1 + q * (x - 0.4) / d2), atol=1e-10)


def test_interior_bfaces_need_no_condition_and_can_carry_one():
    # the interface x = 0.5 of a strip listed as interior boundary faces (region 5)
    x = np.linspace(0.0, 1.0, 11)
    base = strip(x, lambda cx: np.where(cx < 0.5, 1, 2))
    p = base.points
    on = np.flatnonzero(np.isclose(p[:, 0], 0.5))
    on = on[np.argsort(p[on, 1])]
    inner = np.column_stack([on[:-1], on[1:]])
    grid = Grid(points=p, cells=base.cells, bfaces=np.concatenate([base.bfaces, inner]),
                cell_regions=base.cell_regions, bface_regions=np.concatenate([base.bface_regions, [5] * len(inner)]))
    geom = fvm.geometry_factors(grid)
    assert not geom.bface_on_boundary[grid.bface_regions == 5].any()
    bc = {1: fvm.Neumann(0.0), 2: fvm.Dirichlet(1.0), 3: fvm.Neumann(0.0), 4: fvm.Dirichlet(0.0)}
    u = fvm.solve(grid, delta={1: 1.0, 2: 3.0}, bc=bc)
    np.testing.assert_allclose(u, fvm.solve(base, delta={1: 1.0, 2: 3.0}, bc=bc), atol=1e-14)
    # an internal Dirichlet line at x = 0.5 holds u = 2 there: two linear pieces
    u = fvm.solve(grid, delta={1: 1.0, 2: 3.0}, bc=bc | {5: fvm.Dirichlet(2.0)})
    xs = grid.points[:, 0]
    np.testing.assert_allclose(u, np.where(xs < 0.5, 4 * xs, 2 - 2 * (xs - 0.5)), atol=1e-12)
    # the line source: its inflow is what leaves through both ends
    q_line = fvm.boundary_flux(grid, u, {1: 1.0, 2: 3.0}, 5, bc=bc | {5: fvm.Dirichlet(2.0)})
    assert q_line == pytest.approx(0.1 * (4.0 * 1.0 + 2.0 * 3.0), rel=1e-10)


# ------------------------------------------------------------------------- transient
def decaying_sine(n=50):
    grid = unit_square(n)
    x, y = grid.points.T
    exact = lambda t: np.exp(-2 * PI**2 * t) * np.sin(PI * x) * np.sin(PI * y)  # noqa: E731
    return grid, exact


def test_implicit_euler_first_order_in_time():
    grid, exact = decaying_sine()
    bc = {r: fvm.Dirichlet(0.0) for r in (1, 2, 3, 4)}
    dts, errs = [], []
    for dt in (0.02, 0.01, 0.005, 0.0025):
        stats = {}
        t, sol = fvm.solve_transient(grid, delta=1.0, bc=bc, u0=exact(0.0), t_end=0.1, dt=dt, stats=stats)
        assert t[-1] == pytest.approx(0.1, abs=1e-15) and len(t) == round(0.1 / dt) + 1
        assert stats["factorizations"] == 1           # one factorisation for all the steps
        errs.append(np.abs(sol[-1] - exact(0.1)).max())
        dts.append(dt)
    assert fit_order(dts, errs) == pytest.approx(1.0, abs=0.2)


def test_adaptive_steps_meet_the_tolerance_with_few_factorisations():
    # u = x + exp(-2 pi^2 t) sin(pi x) sin(pi y): decays to the steady state u = x, which
    # the scheme reproduces exactly, so the steps can grow as the transient dies out
    grid = unit_square(32)
    x, y = grid.points.T
    exact = lambda t: x + np.exp(-2 * PI**2 * t) * np.sin(PI * x) * np.sin(PI * y)  # noqa: E731
    bc = {r: fvm.Dirichlet(lambda x, y: x) for r in (1, 2, 3, 4)}
    stats = {}
    t, sol = fvm.solve_transient(grid, delta=1.0, bc=bc, u0=exact(0.0), t_end=1.0, dt=1e-3, adaptive=True,
                                 tol=1e-3, atol=1e-8, stats=stats)
    assert t[-1] == pytest.approx(1.0, abs=1e-14)
    dt = np.diff(t)
    assert dt[-3] > 30 * dt[0]                         # steps grow as the solution settles
    err = np.abs(sol - np.array([exact(s) for s in t])).max(axis=1)
    assert err.max() < 0.02                            # global error ~ a few times tol
    assert stats["steps"] == len(t) - 1
    assert stats["factorizations"] <= 2 * np.log2(dt.max() / dt.min()) + 6   # reused along the ladder
    # the same accuracy with fixed steps of the smallest size would take many more steps
    assert stats["steps"] < 0.2 / dt.min()


def test_transient_with_cg_matches_direct():
    grid, exact = decaying_sine(24)
    bc = {1: fvm.Dirichlet(0.0), 2: fvm.Robin(1.0, 0.0), 3: fvm.Dirichlet(lambda x, y, t: t * x), 4: fvm.Neumann(0.0)}
    ref = fvm.solve_transient(grid, bc=bc, u0=exact(0.0), t_end=0.05, dt=0.01)[1]
    stats = {}
    got = fvm.solve_transient(grid, bc=bc, u0=exact(0.0), t_end=0.05, dt=0.01, method="cg", rtol=1e-12,
                              stats=stats)[1]
    np.testing.assert_allclose(got, ref, atol=1e-10)
    assert stats["iterations"] > 0 and stats["factorizations"] == 1


def test_steady_state_is_reached():
    grid = lshape(8)
    m = Manufactured
    ref = fvm.solve(grid, delta=m.delta, f=m.f, bc=lshape_bc())
    t, sol = fvm.solve_transient(grid, delta=m.delta, f=m.f, bc=lshape_bc(), u0=0.0, t_end=1e3, dt=1e-3,
                                 adaptive=True, tol=1e-4, steady_tol=1e-10)
    assert t[-1] < 1e3
    np.testing.assert_allclose(sol[-1], ref, atol=1e-8)


def test_balance_with_constant_data_is_exact():
    # only Neumann data: the mass grows by (inflow * boundary length + f * area) * T exactly
    grid = jittered_square(10, seed=4)
    g_in, g_out, src, T = 2.0, -0.5, 0.3, 0.7
    bc = {1: fvm.Neumann(g_in), 2: fvm.Neumann(0.0), 3: fvm.Neumann(g_out), 4: fvm.Neumann(0.0)}
    x, y = grid.points.T
    t, sol = fvm.solve_transient(grid, delta=0.7, f=src, bc=bc, u0=np.cos(3 * x) * y, t_end=T, dt=0.05)
    gained = fvm.integrate(grid, sol[-1]) - fvm.integrate(grid, sol[0])
    expected = (g_in * 1.0 + g_out * 1.0 + src * 1.0) * T
    assert gained == pytest.approx(expected, rel=1e-10)


def test_discrete_balance_with_dirichlet_robin_and_time_dependent_source(capsys):
    grid = jittered_square(12, seed=6)
    c = grid.points[grid.cells].mean(axis=1)
    grid = Grid(points=grid.points, cells=grid.cells, bfaces=grid.bfaces,
                cell_regions=np.where(c[:, 1] < 0.5, 1, 2), bface_regions=grid.bface_regions)
    delta = {1: 1.0, 2: lambda x, y: 0.1 + x}
    f = {1: lambda x, y, t: np.sin(5 * t) * x, 2: 2.0}
    bc = {1: fvm.Dirichlet(lambda x, y, t: t * x), 2: fvm.Robin(3.0, lambda x, y, t: 1 + t),
          3: fvm.Neumann(lambda x, y: -y * x), 4: fvm.Dirichlet(0.0)}
    t, sol = fvm.solve_transient(grid, delta=delta, f=f, bc=bc, u0=0.5, t_end=0.4, dt=0.02, adaptive=True,
                                 tol=1e-4)
    bal = fvm.balance(grid, t, sol, delta=delta, f=f, bc=bc)
    assert "storage change" in capsys.readouterr().out
    assert bal.relative_error < 1e-10
    assert np.abs(bal.residual).max() < 1e-10 * np.abs(bal.storage).max()
    # the Neumann and Robin fluxes agree with their data: half of each face to each
    # endpoint, data and u at the endpoint
    bf, reg = grid.bfaces, grid.bface_regions
    p = grid.points
    for i in range(1, len(t)):
        dt = t[i] - t[i - 1]
        q3 = 0.0
        q2 = 0.0
        for (a, b) in bf[reg == 3]:
            L = np.linalg.norm(p[a] - p[b])
            q3 += 0.5 * L * (-(p[a, 1] * p[a, 0]) - p[b, 1] * p[b, 0])
        for (a, b) in bf[reg == 2]:
            L = np.linalg.norm(p[a] - p[b])
            q2 += 0.5 * L * ((1 + t[i] - 3.0 * sol[i, a]) + (1 + t[i] - 3.0 * sol[i, b]))
        assert bal.inflow[3][i - 1] == pytest.approx(dt * q3, rel=1e-12)
        assert bal.inflow[2][i - 1] == pytest.approx(dt * q2, rel=1e-12)


def test_stationary_boundary_fluxes_balance_sources():
    m = Manufactured
    grid = lshape(16)
    bc = lshape_bc()
    u = fvm.solve(grid, delta=m.delta, f=m.f, bc=bc)
    total_in = sum(fvm.boundary_flux(grid, u, m.delta, r, f=m.f, bc=bc) for r in range(1, 7))
    disc = fvm.Discretization(grid, m.delta, m.f, bc)
    assert total_in == pytest.approx(-disc.source().sum(), rel=1e-10)
    # and each region's discrete inflow approximates the exact one (second order)
    y = np.linspace(0, 1, 2001)
    exact_south = np.trapezoid(m.inflow(0, -1)(y, 0 * y), y)
    assert fvm.boundary_flux(grid, u, m.delta, 1, f=m.f, bc=bc) == pytest.approx(exact_south, rel=2e-2)


@pytest.mark.parametrize("seed", [0, 1])
def test_discrete_maximum_principle_on_delaunay_grid(seed):
    grid = jittered_square(16, seed=10 + seed, amount=0.3)
    assert is_delaunay(grid)
    geom = fvm.geometry_factors(grid)
    assert len(geom.negative_edges) == 0 and len(geom.negative_volumes) == 0
    rng = np.random.default_rng(seed)
    u0 = rng.uniform(0.2, 0.8, grid.n_points)
    bc = {1: fvm.Dirichlet(0.2), 2: fvm.Neumann(0.0), 3: fvm.Dirichlet(lambda x, y: 0.2 + 0.6 * x),
          4: fvm.Neumann(0.0)}
    for adaptive in (False, True):
        t, sol = fvm.solve_transient(grid, delta=1.0, bc=bc, u0=u0, t_end=0.05, dt=1e-4, adaptive=adaptive)
        assert sol.min() >= 0.2 - 1e-12 and sol.max() <= 0.8 + 1e-12
        # between steps too: no new extrema relative to the previous step and the boundary data
        for k in range(1, len(t)):
            assert sol[k].max() <= max(sol[k - 1].max(), 0.8) + 1e-12


def kite(diagonal: str) -> Grid:
    """Four points A(-1,0) B(0,-0.3) C(1,0) D(0,0.3); 'BD' is the Delaunay diagonal, 'AC' not."""
    pts = np.array([[-1.0, 0.0], [0.0, -0.3], [1.0, 0.0], [0.0, 0.3]])
    cells = [[0, 1, 3], [1, 2, 3]] if diagonal == "BD" else [[0, 1, 2], [0, 2, 3]]
    bfaces = [[0, 1], [1, 2], [2, 3], [3, 0]]
    return Grid(points=pts, cells=cells, bfaces=bfaces, bface_regions=[1, 2, 3, 4])


def test_non_delaunay_grid_has_negative_edge_factors_and_violates_maximum_principle():
    good, bad = kite("BD"), kite("AC")
    assert len(fvm.geometry_factors(good).negative_edges) == 0
    neg = fvm.geometry_factors(bad).negative_edges
    assert [sorted(e) for e in fvm.geometry_factors(bad).edges[neg].tolist()] == [[0, 2]]
    assert not is_delaunay(bad)
    # B, D held at 0 (regions 1..3 touch B, C, D), C at 1, A free with no-flux faces
    bc = {1: fvm.Neumann(0.0), 2: fvm.Dirichlet(lambda x, y: np.where(x > 0.5, 1.0, 0.0)),
          3: fvm.Dirichlet(lambda x, y: np.where(x > 0.5, 1.0, 0.0)), 4: fvm.Neumann(0.0)}
    # region 1 (A-B) and 4 (D-A) are Neumann, so B and D get their value from regions 2 and 3
    u_good = fvm.solve(good, bc=bc)
    assert 0.0 <= u_good[0] <= 1.0
    with pytest.warns(fvm.NonDelaunayWarning, match="negative edge factor"):
        u_bad = fvm.solve(bad, bc=bc)
    assert u_bad[0] < -0.5                               # far below every boundary value
    with pytest.warns(fvm.NonDelaunayWarning):
        _, sol = fvm.solve_transient(bad, bc=bc, u0=np.array([0.0, 0.0, 1.0, 0.0]), t_end=1.0, dt=0.1)
    # A's control volume is negative too: the implicit Euler steps amplify, far beyond [0, 1]
    assert fvm.geometry_factors(bad).node_volumes[0] < 0
    assert sol[:, 0].max() > 10.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", fvm.NonDelaunayWarning)
        _, sol_good = fvm.solve_transient(good, bc=bc, u0=np.array([0.0, 0.0, 1.0, 0.0]), t_end=1.0, dt=0.1)
    assert sol_good.min() >= 0.0 and sol_good.max() <= 1.0


# ------------------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def square():
    return unit_square(4)


def neumann_all():
    return {r: fvm.Neumann(0.0) for r in (1, 2, 3, 4)}


def test_unknown_region_in_bc(square):
    bc = neumann_all() | {7: fvm.Dirichlet(0.0)}
    with pytest.raises(delmesh.InvalidInputError, match="unknown boundary face region 7"):
        fvm.solve(square, bc=bc)


def test_missing_bc_is_an_error_unless_default_given(square):
    bc = {1: fvm.Dirichlet(0.0), 2: fvm.Neumann(0.0)}
    with pytest.raises(fvm.MissingBoundaryConditionError, match=r"\[3, 4\]"):
        fvm.solve(square, bc=bc)
    with pytest.raises(ValueError):
        fvm.solve(square)
    u = fvm.solve(square, f=1.0, bc=bc, default_bc=fvm.Neumann(0.0))
    ref = fvm.solve(square, f=1.0, bc=bc | {3: fvm.Neumann(0.0), 4: fvm.Neumann(0.0)})
    np.testing.assert_array_equal(u, ref)


@pytest.mark.parametrize("kwargs, match", [
    (dict(delta=np.nan), "delta"),
    (dict(delta=-1.0), "positive"),
    (dict(delta={1: 1.0, 2: 2.0}), "unknown cell region 2"),
    (dict(delta=lambda x, y: np.where(x > 0.5, np.nan, 1.0)), "non-finite"),
    (dict(delta=lambda x, y, t: 1.0), "must not depend on t"),
    (dict(f=np.nan), "f"),
    (dict(f=lambda x, y: np.where(x > 0.5, np.inf, 0.0)), "non-finite"),
    (dict(f="one"), "number or a function"),
    (dict(bc={1: fvm.Dirichlet(0.0), 2: fvm.Neumann(0.0), 3: fvm.Neumann(0.0), 4: "wall"}), "fvm.Dirichlet"),
    (dict(bc={1: fvm.Dirichlet(lambda x, y: np.full_like(x, np.nan)), 2: fvm.Neumann(0.0),
              3: fvm.Neumann(0.0), 4: fvm.Neumann(0.0)}), "non-finite"),
    (dict(bc={1: fvm.Neumann(0.0), 2: fvm.Neumann(0.0), 3: fvm.Neumann(0.0), 4: fvm.Neumann(0.0)}), "constant"),
    (dict(bc={1: fvm.Dirichlet(0.0), 2: fvm.Neumann(0.0), 3: fvm.Neumann(0.0), 4: fvm.Neumann(0.0)},
          method="lu"), "method"),
])
def test_bad_data_raise_value_errors(square, kwargs, match):
    args = dict(bc={1: fvm.Dirichlet(0.0), 2: fvm.Neumann(0.0), 3: fvm.Neumann(0.0), 4: fvm.Neumann(0.0)})
    args.update(kwargs)
    with pytest.raises(delmesh.InvalidInputError, match=match):
        fvm.solve(square, **args)


@pytest.mark.parametrize("make", [
    lambda: fvm.Dirichlet(float("nan")),
    lambda: fvm.Neumann(float("inf")),
    lambda: fvm.Robin(float("nan"), 0.0),
    lambda: fvm.Robin(lambda x, y, t: 1.0, 0.0),
    lambda: fvm.Dirichlet([1.0, 2.0]),
])
def test_bad_boundary_conditions(make):
    with pytest.raises(ValueError):
        make()


def test_bad_transient_arguments(square):
    bc = neumann_all()
    with pytest.raises(delmesh.InvalidInputError, match="u0"):
        fvm.solve_transient(square, bc=bc, u0=np.zeros(3), t_end=1.0, dt=0.1)
    with pytest.raises(delmesh.InvalidInputError, match="u0"):
        fvm.solve_transient(square, bc=bc, u0=np.full(square.n_points, np.nan), t_end=1.0, dt=0.1)
    with pytest.raises(delmesh.InvalidInputError, match="t_end"):
        fvm.solve_transient(square, bc=bc, u0=0.0, t_end=0.0, dt=0.1)
    with pytest.raises(delmesh.InvalidInputError, match="dt"):
        fvm.solve_transient(square, bc=bc, u0=0.0, t_end=1.0, dt=-0.1)
    with pytest.raises(delmesh.InvalidInputError, match="dt"):
        fvm.solve_transient(square, bc=bc, u0=0.0, t_end=1.0, dt=np.nan)


def test_bad_output_arguments(square):
    u = np.zeros(square.n_points)
    with pytest.raises(delmesh.InvalidInputError, match="unknown cell region"):
        fvm.integrate(square, u, region=3)
    with pytest.raises(delmesh.InvalidInputError, match="unknown bface region"):
        fvm.boundary_flux(square, u, 1.0, 9)
    with pytest.raises(delmesh.InvalidInputError, match="shape"):
        fvm.boundary_flux(square, u[:-1], 1.0, 1)
    with pytest.raises(delmesh.InvalidInputError, match="solutions"):
        fvm.balance(square, [0.0, 1.0], u[None, :], delta=1.0, bc=neumann_all(), verbose=False)


def test_bad_grids():
    with pytest.raises(delmesh.InvalidInputError, match="counterclockwise"):
        fvm.geometry_factors(Grid(points=[[0, 0], [1, 0], [0, 1]], cells=[[0, 2, 1]]))
    with pytest.raises(delmesh.InvalidInputError, match="not edges"):
        fvm.geometry_factors(Grid(points=[[0, 0], [1, 0], [0, 1], [1, 1]], cells=[[0, 1, 2]], bfaces=[[1, 3]]))
    with pytest.raises(delmesh.InvalidInputError, match="Grid"):
        fvm.geometry_factors(np.zeros((3, 2)))


def test_unused_points_get_nan_and_are_ignored():
    pts = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [5.0, 5.0]]
    grid = Grid(points=pts, cells=[[0, 1, 2]], bfaces=[[0, 1], [1, 2], [2, 0]], bface_regions=[1, 2, 3])
    u = fvm.solve(grid, bc={1: fvm.Dirichlet(lambda x, y: x), 2: fvm.Dirichlet(lambda x, y: x),
                            3: fvm.Dirichlet(lambda x, y: x)})
    assert np.isnan(u[3]) and np.allclose(u[:3], [0.0, 1.0, 0.0])
    # the integral is the lumped (control volume) quadrature: 1/4, 1/8, 1/8 of the cell
    assert fvm.integrate(grid, u) == pytest.approx(1.0 / 8.0)
    assert fvm.integrate(grid, np.where(np.isnan(u), np.nan, 1.0)) == pytest.approx(0.5)


# --------------------------------------------------- waiting for -pqD meshes (issue 4)
LSHAPE_PSLG = dict(
    vertices=[[0, 0], [1, 0], [1, 0.5], [0.5, 0.5], [0.5, 1], [0, 1]],
    segments=[[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0]],
    segment_markers=[1, 2, 3, 4, 5, 6],
)


def refined_lshape_orders(bc):
    m = Manufactured
    hs, e2, emax = [], [], []
    for area in (4e-3, 1e-3, 2.5e-4, 6.25e-5, 1.5625e-5):
        grid = delmesh.triangulate(LSHAPE_PSLG, f"pq30a{np.format_float_positional(area)}D")
        geom = fvm.geometry_factors(grid)
        assert len(geom.negative_edges) == 0   # boundary-conforming Delaunay
        assert geom.node_volumes.sum() == pytest.approx(0.75, rel=1e-12)
        u = fvm.solve(grid, delta=m.delta, f=m.f, bc=bc)
        a, b = errors(grid, u, m.u(*grid.points.T))
        hs.append(1 / np.sqrt(grid.n_points)), e2.append(a), emax.append(b)
    return fit_order(hs, e2), fit_order(hs, emax)


def test_mixed_bc_second_order_on_refined_lshape_meshes():
    m = Manufactured
    # Dirichlet south, north and on the inner horizontal side, Neumann east and on the
    # inner vertical side, Robin west (every corner touches a Dirichlet side)
    bc = {1: fvm.Dirichlet(m.u), 2: fvm.Neumann(m.inflow(1, 0)), 3: fvm.Dirichlet(m.u),
          4: fvm.Neumann(m.inflow(1, 0)), 5: fvm.Dirichlet(m.u), 6: m.robin(0.5, -1, 0)}
    o2, omax = refined_lshape_orders(bc)
    assert o2 == pytest.approx(2.0, abs=0.2)
    assert omax == pytest.approx(2.0, abs=0.2)


def test_flux_sides_meeting_at_corners_on_refined_lshape_meshes():
    # Known weaker spot (docs/fvm.md): at a corner between two flux (Neumann/Robin) sides
    # the max-norm error on these irregular meshes sits at the corner node and its fitted
    # order is about 1.78 over these refinements (rising slowly); L2 stays at 2. Tensor
    # grids show 2.0 for the same data (test_mixed_bc_second_order_on_lshape).
    o2, omax = refined_lshape_orders(lshape_bc())
    assert o2 == pytest.approx(2.0, abs=0.2)
    assert omax > 1.6


def test_maximum_principle_on_pqD_mesh_with_hole():
    geo = dict(vertices=[[0, 0], [1, 0], [1, 1], [0, 1], [0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]],
               segments=[[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]],
               segment_markers=[1, 2, 3, 4, 5, 5, 5, 5], holes=[[0.5, 0.5]])
    grid = delmesh.triangulate(geo, "pqa0.002D")
    geom = fvm.geometry_factors(grid)
    assert len(geom.negative_edges) == 0
    assert geom.node_volumes.sum() == pytest.approx(1.0 - 0.04, rel=1e-12)
    bc = {1: fvm.Dirichlet(0.0), 2: fvm.Neumann(0.0), 3: fvm.Dirichlet(1.0), 4: fvm.Neumann(0.0),
          5: fvm.Neumann(0.0)}
    rng = np.random.default_rng(0)
    t, sol = fvm.solve_transient(grid, bc=bc, u0=rng.uniform(0, 1, grid.n_points), t_end=0.1, dt=1e-3)
    assert sol.min() >= -1e-12 and sol.max() <= 1 + 1e-12
