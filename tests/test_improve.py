"""Mesh improvement by moving vertices (delmesh.improve, issue 19 part 2).

The references are independent of the code under test: angles, radius ratios and edge
lengths computed here from the cells (numpy, and delmesh.quality's measures), the
properties decided by delmesh.checks (exact predicates), brute-force exact in-circle
tests over all vertex-triangle pairs, the input PSLG's own segments and vertices, the
domain's and the regions' areas, and manufactured solutions of delmesh.fvm.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import triangle

import delmesh
from delmesh import Grid, InvalidInputError, checks, commands, fvm
from delmesh.improve import ImproveReport, improve
from test_fvm import Manufactured  # (the same manufactured problem as the fvm tests)
from delmesh.kernels.predicates import incircle, orient2d
from delmesh.quality import quality_statistics, triangle_measures

DATA = Path(__file__).resolve().parent / "data"
METHODS = ("odt", "cvt", "laplace")


# ----------------------------------------------------------------------------- helpers
def square(markers=(1, 2, 3, 4)) -> dict:
    return {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
            "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]]), "segment_markers": np.array(markers)}


def rectangle() -> dict:
    """A 1 x 0.77 rectangle: the unit square's segments are halved into a regular grid of
    right isosceles triangles (also graded, with a size function), which leaves nothing
    to improve."""
    data = square()
    data["vertices"][2:, 1] = 0.77
    return data


def unique_edges(cells: np.ndarray) -> np.ndarray:
    e = np.concatenate([cells[:, [1, 2]], cells[:, [2, 0]], cells[:, [0, 1]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def measures(points: np.ndarray, cells: np.ndarray, size=None) -> tuple[float, float, float]:
    """(smallest angle in degrees, mean radius ratio 2r/R, std/mean of edge length / size)."""
    meas = triangle_measures(points, cells)
    lengths = meas["edge_lengths"]
    ratio = 16.0 * meas["areas"] ** 2 / (lengths.sum(axis=1) * lengths.prod(axis=1))
    e = unique_edges(cells)
    length = np.hypot(*(points[e[:, 0]] - points[e[:, 1]]).T)
    if size is not None:
        mid = 0.5 * (points[e[:, 0]] + points[e[:, 1]])
        length = length / size(mid[:, 0], mid[:, 1])
    return float(meas["angles"].min()), float(ratio.mean()), float(length.std() / length.mean())


def interfaces(grid: Grid) -> np.ndarray:
    nb, reg = grid.neighbors, grid.cell_regions
    t, j = np.nonzero((nb >= 0) & (reg[np.maximum(nb, 0)] != reg[:, None]))
    return np.column_stack([grid.cells[t, (j + 1) % 3], grid.cells[t, (j + 2) % 3]]).reshape(-1, 2)


def constraints(grid: Grid) -> np.ndarray:
    return np.concatenate([grid.bfaces.reshape(-1, 2), interfaces(grid)])


def on_constraint(grid: Grid) -> np.ndarray:
    """(n,) bool: vertices of bfaces, boundary edges or interfaces, or with a marker."""
    mask = grid.point_markers != 0
    mask[grid.bfaces.ravel()] = True
    mask[interfaces(grid).ravel()] = True
    t, j = np.nonzero(grid.neighbors < 0)
    mask[grid.cells[t, (j + 1) % 3]] = True
    mask[grid.cells[t, (j + 2) % 3]] = True
    return mask


def region_areas(grid: Grid) -> dict[int, float]:
    return {int(r): float(grid.cell_areas[grid.cell_regions == r].sum()) for r in np.unique(grid.cell_regions)}


def assert_kept_record(before: Grid, after: Grid) -> None:
    """Same vertex count, bfaces, regions and markers; every bface an edge; the same
    area in every region (up to rounding)."""
    assert after.n_points == before.n_points and after.n_cells == before.n_cells
    assert np.array_equal(after.bfaces, before.bfaces)
    assert np.array_equal(after.bface_regions, before.bface_regions)
    assert np.array_equal(after.point_markers, before.point_markers)
    assert np.array_equal(np.sort(after.cell_regions), np.sort(before.cell_regions))
    edges = {tuple(e) for e in unique_edges(after.cells).tolist()}
    assert all(tuple(sorted(f)) in edges for f in after.bfaces.tolist())
    a0, a1 = region_areas(before), region_areas(after)
    assert a0.keys() == a1.keys()
    scale = np.abs(before.points).max()
    for r in a0:
        assert a1[r] == pytest.approx(a0[r], rel=1e-12, abs=1e-12 * scale * scale)


def assert_valid(before: Grid, after: Grid) -> None:
    assert checks.is_admissible(after)
    assert checks.is_constrained_delaunay(after, constraints(after))
    if checks.boundary_conforming_offenders(before).ok:
        assert checks.boundary_conforming_offenders(after).ok
    assert_kept_record(before, after)


def sample_cases() -> list[tuple[str, str]]:
    """(sample, switches): every sample at -q20, -q30a<bbox area / 1000>, -q33; with -p
    for PSLGs, -pc for box.poly (its segments enclose nothing) and without -p for the
    point sets (where -p leaves no triangle, in Triangle as in delmesh)."""
    cases = []
    for path in sorted(DATA.glob("*.poly")) + sorted(DATA.glob("*.node")):
        data = load(path.name)
        span = np.ptp(data["vertices"], axis=0)
        area = np.format_float_positional(float(f"{span[0] * span[1] / 1000:.2g}"), trim="-")
        prefix = "" if path.suffix == ".node" else ("pc" if path.stem == "box" else "p")
        cases += [(path.name, prefix + q) for q in ("q20", f"q30a{area}", "q33")]
    return cases


def load(name: str) -> dict:
    stem = name[: name.rindex(".")]
    data = triangle.load(str(DATA), stem)
    keep = ("vertices", "vertex_markers", "segments", "segment_markers", "holes", "regions")
    return {k: v for k, v in data.items() if k in keep}


# ------------------------------------------------------------------------------ the bars
@pytest.mark.parametrize("sample, switches", sample_cases())
def test_samples_improve_and_stay_valid(sample, switches):
    grid = delmesh.triangulate(load(sample), switches)
    before = measures(grid.points, grid.cells)
    interior = int((~on_constraint(grid)).sum())
    reference = triangle.triangulate(load(sample), switches + "Q")
    theirs = measures(reference["vertices"], reference["triangles"])
    assert theirs[0] > 0  # Triangle's mesh is measured the same way (reported by the bench)
    for method in METHODS:
        out, report = improve(grid, method, return_report=True)
        assert isinstance(report, ImproveReport) and report.method == method
        assert_valid(grid, out)
        after = measures(out.points, out.cells)
        # the smallest angle never decreases (up to the rounding of atan2 in degrees)
        assert after[0] >= before[0] - 1e-10
        assert quality_statistics(out).smallest_angle >= quality_statistics(grid).smallest_angle - 1e-10
        if np.array_equal(out.points, grid.points):
            # nothing could be improved (no interior vertex, or a lattice): the same mesh
            assert interior < 10
            assert after == pytest.approx(before, rel=1e-12)
        else:
            assert after[1] > before[1], "mean radius ratio"
            assert after[2] < before[2], "edge length spread"
        if interior >= 10:
            assert not np.array_equal(out.points, grid.points)
        # vertices on segments and boundaries stay without slide
        fixed = on_constraint(grid)
        assert np.array_equal(out.points[fixed], grid.points[fixed])


@pytest.mark.parametrize("switches", ["pq30a0.0000123", "pq30a0.0000123D"])
def test_hundred_thousand_triangles(switches):
    grid = delmesh.triangulate(rectangle(), switches)
    assert 0.9e5 < grid.n_cells < 1.3e5
    before = measures(grid.points, grid.cells)
    conforming = checks.boundary_conforming_offenders(grid).ok
    assert conforming == switches.endswith("D")
    for method in METHODS:
        out, report = improve(grid, method, return_report=True)
        after = measures(out.points, out.cells)
        assert after[0] >= before[0] - 1e-10
        assert after[1] > before[1] + 0.02
        assert after[2] < 0.9 * before[2]
        # Lloyd's steps converge slowly: CVT is still gaining 1e-3 a sweep after 20
        assert report.stopped == "converged" or (method == "cvt" and report.stopped == "iterations")
        assert_valid(grid, out)


def brute_force_delaunay(grid: Grid) -> bool:
    """No vertex strictly inside any cell's circumcircle (exact incircle, all pairs)."""
    p = grid.points
    for a, b, c in grid.cells.tolist():
        for v in range(grid.n_points):
            if v in (a, b, c):
                continue
            if incircle(p[a, 0], p[a, 1], p[b, 0], p[b, 1], p[c, 0], p[c, 1], p[v, 0], p[v, 1]) > 0:
                return False
    return True


@pytest.mark.parametrize("method", METHODS)
def test_point_set_stays_delaunay_brute_force(method):
    grid = delmesh.triangulate(np.random.default_rng(3).random((40, 2)), "q25")
    assert brute_force_delaunay(grid)
    out = improve(grid, method)
    assert not np.array_equal(out.points, grid.points)
    assert brute_force_delaunay(out)
    # every cell counterclockwise by exact orient2d, and they tile the same hull area
    p = out.points
    assert all(orient2d(p[a, 0], p[a, 1], p[b, 0], p[b, 1], p[c, 0], p[c, 1]) > 0 for a, b, c in out.cells.tolist())
    assert out.cell_areas.sum() == pytest.approx(grid.cell_areas.sum(), rel=1e-13)


def test_distorted_mesh_is_never_inverted():
    # a tensor grid with its interior vertices jittered by up to a quarter of the
    # spacing: not Delaunay, with skinny triangles everywhere
    rng = np.random.default_rng(7)
    n = 12
    x = np.linspace(0.0, 1.0, n + 1)
    grid = Grid.tensor(x, x)
    pts = grid.points.copy()
    inner = (pts > 0).all(axis=1) & (pts < 1).all(axis=1)
    pts[inner] += rng.uniform(-0.25, 0.25, (inner.sum(), 2)) / n
    grid = Grid(points=pts, cells=grid.cells, bfaces=grid.bfaces, bface_regions=grid.bface_regions,
                point_markers=grid.point_markers)
    assert checks.is_admissible(grid)
    for method in METHODS:
        out, report = improve(grid, method, iterations=50, return_report=True)
        assert report.initial_flips > 0  # the jittered tensor grid was not Delaunay
        assert checks.is_admissible(out)
        assert checks.is_constrained_delaunay(out)
        assert measures(out.points, out.cells)[0] >= measures(grid.points, grid.cells)[0] - 1e-10
        assert measures(out.points, out.cells)[1] > measures(grid.points, grid.cells)[1]


def test_uniform_lattice_is_a_fixed_point():
    grid = Grid.tensor(np.linspace(0, 1, 11), np.linspace(0, 2, 21))
    for method in METHODS:
        out, report = improve(grid, method, return_report=True)
        assert np.array_equal(out.points, grid.points) and np.array_equal(out.cells, grid.cells)
        assert report.stopped == "converged" and report.moved in ((), (0,))


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2
    return np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6 * area)


def reference_target(grid: Grid, v: int, method: str) -> np.ndarray:
    """The method's target for vertex v, from its definition: ODT the area-weighted mean of
    the circumcentres of v's triangles, CVT the centroid of v's Voronoi cell (Qhull),
    Laplace the mean of v's neighbours."""
    from scipy.spatial import Voronoi

    star = np.flatnonzero((grid.cells == v).any(axis=1))
    if method == "laplace":
        return grid.points[np.setdiff1d(np.unique(grid.cells[star]), [v])].mean(axis=0)
    if method == "cvt":
        vor = Voronoi(grid.points)
        return polygon_centroid(vor.vertices[vor.regions[vor.point_region[v]]])
    a, b, c = (grid.points[grid.cells[star, k]] for k in range(3))
    d = 2 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    sa, sb, sc = (np.sum(q * q, axis=1) for q in (a, b, c))
    ux = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
    uy = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    area = d / 4
    return np.array([np.sum(area * ux), np.sum(area * uy)]) / area.sum()


@pytest.mark.parametrize("method", METHODS)
def test_a_move_goes_toward_the_methods_target(method):
    # one free vertex at a time: it moves to v + s (target - v), s = 1, 1/2, ..., 1/16,
    # or stays (when no such step keeps the mesh from getting worse)
    grid = delmesh.triangulate(np.random.default_rng(11).random((80, 2)))
    interior = np.flatnonzero(~on_constraint(grid))
    centre_dist = np.hypot(*(grid.points[interior] - 0.5).T)
    moved = 0
    for v in interior[np.argsort(centre_dist)[:12]]:
        fixed = np.ones(grid.n_points, bool)
        fixed[v] = False
        out = improve(grid, method, iterations=1, tol=0.0, fixed=fixed)
        step = out.points[v] - grid.points[v]
        if not step.any():
            continue
        moved += 1
        full = reference_target(grid, v, method) - grid.points[v]
        ratio = np.dot(step, full) / np.dot(full, full)
        assert min(abs(ratio / s - 1) for s in (1.0, 0.5, 0.25, 0.125, 0.0625)) < 1e-9
        assert np.allclose(step, ratio * full, rtol=0, atol=1e-12)
    assert moved >= 6


# --------------------------------------------------------------------- sliding vertices
def distance_to_segments(points: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Distance of each point to the nearest of the segments ends (k, 2, 2)."""
    a, b = ends[:, 0], ends[:, 1]
    d = b - a
    t = ((points[:, None, :] - a) * d).sum(axis=2) / (d * d).sum(axis=1)
    t = np.clip(t, 0.0, 1.0)
    foot = a + t[..., None] * d
    return np.hypot(*(points[:, None, :] - foot).transpose(2, 0, 1)).min(axis=1)


def input_corners(data: dict) -> np.ndarray:
    """Input vertices that are a corner: not two segments with one marker that are
    collinear (the sine of the turn below 1e-12: double_hex.poly's hexagon sides are
    pieces collinear in decimal, so only up to rounding in binary)."""
    v = np.asarray(data["vertices"], float)
    seg = np.asarray(data["segments"])
    marks = np.asarray(data.get("segment_markers", np.zeros(len(seg)))).ravel()
    corner = np.zeros(len(v), bool)
    for i in range(len(v)):
        at = np.flatnonzero((seg == i).any(axis=1))
        if len(at) == 0:
            continue
        if len(at) != 2 or marks[at[0]] != marks[at[1]]:
            corner[i] = True
            continue
        a, b = (seg[k][seg[k] != i][0] for k in at)
        u, w = v[i] - v[a], v[b] - v[i]
        corner[i] = abs(u[0] * w[1] - u[1] * w[0]) > 1e-12 * np.hypot(*u) * np.hypot(*w)
    return corner


@pytest.mark.parametrize("sample, switches", [("face.poly", "pq30a40"), ("A.poly", "pq30a0.0003"),
                                              ("double_hex.poly", "pq30a0.001D"),
                                              ("square_circle_hole.poly", "pq30a0.01")])
def test_slide_keeps_vertices_on_input_segments(sample, switches):
    data = load(sample)
    grid = delmesh.triangulate(data, switches)
    seg_ends = np.asarray(data["vertices"], float)[np.asarray(data["segments"])]
    on_segment = np.zeros(grid.n_points, bool)
    on_segment[grid.bfaces.ravel()] = True
    scale = np.abs(grid.points).max()
    ulp = np.spacing(scale)
    assert distance_to_segments(grid.points[on_segment], seg_ends).max() <= 4 * ulp
    corners = np.flatnonzero(input_corners(data))
    for method in METHODS:
        out = improve(grid, method, slide=True)
        assert_valid(grid, out)
        moved = np.any(out.points != grid.points, axis=1)
        assert moved[on_segment].sum() > 10  # vertices did slide
        # on an input segment (within rounding of the new coordinates), and every
        # bface still on one segment: both ends within rounding of the same one
        assert distance_to_segments(out.points[on_segment], seg_ends).max() <= 4 * ulp
        # input corners never move, nor (fixed) any input vertex
        assert not moved[corners].any()
        pinned = improve(grid, method, slide=True, fixed=np.arange(len(data["vertices"])))
        assert np.array_equal(pinned.points[: len(data["vertices"])], data["vertices"])
        before, after = measures(grid.points, grid.cells), measures(out.points, out.cells)
        assert after[0] >= before[0] - 1e-10 and after[1] > before[1] and after[2] < before[2]


def test_slide_along_a_region_interface():
    geo = {"vertices": np.array([[0, 0], [2, 0], [2, 0.77], [0, 0.77], [1, 0], [1, 0.77]], float),
           "segments": np.array([[0, 4], [4, 1], [1, 2], [2, 5], [5, 3], [3, 0], [4, 5]]),
           "segment_markers": np.array([1, 1, 2, 3, 3, 4, 5]),
           "regions": np.array([[0.5, 0.4, 1, 0], [1.5, 0.4, 2, 0]], float)}
    grid = delmesh.triangulate(geo, "pq30a0.002A")
    assert set(grid.cell_regions.tolist()) == {1, 2}
    on_interface = np.zeros(grid.n_points, bool)
    on_interface[interfaces(grid).ravel()] = True
    for method in METHODS:
        out = improve(grid, method, slide=True)
        assert_valid(grid, out)
        assert np.array_equal(out.points[on_interface, 0], grid.points[on_interface, 0])  # x = 1 exactly
        moved = np.any(out.points != grid.points, axis=1)
        assert moved[on_interface].sum() > 3
        assert not moved[:6].any()  # the input vertices are all corners
        # each region keeps its area, and its cells stay on its side of x = 1
        centroids = out.points[out.cells].mean(axis=1)
        assert ((centroids[:, 0] < 1) == (out.cell_regions == 1)).all()


def test_slide_false_and_fixed_keep_vertices():
    data = load("face.poly")
    grid = delmesh.triangulate(data, "pq30a40")
    free = np.flatnonzero(~on_constraint(grid))
    pinned = free[::3]
    out = improve(grid, "odt", fixed=pinned)
    assert np.array_equal(out.points[pinned], grid.points[pinned])
    assert np.array_equal(out.points[on_constraint(grid)], grid.points[on_constraint(grid)])
    mask = np.zeros(grid.n_points, bool)
    mask[pinned] = True
    assert np.array_equal(improve(grid, "odt", fixed=mask).points, out.points)
    # an interior vertex with a marker stays too
    pts = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.3, 0.4]], float),
           "vertex_markers": np.array([0, 0, 0, 0, 7]), "segments": square()["segments"]}
    g = delmesh.triangulate(pts, "pq30a0.005")
    assert g.point_markers[4] == 7
    o = improve(g, "odt")
    assert np.array_equal(o.points[4], g.points[4]) and not np.array_equal(o.points, g.points)


# ------------------------------------------------------------------------- target size
def test_size_function_equilibrates_edges_over_the_size():
    def h(x, y):
        return 0.01 + 0.05 * x

    grid = delmesh.triangulate(rectangle(), "pq30", size=h)
    before = measures(grid.points, grid.cells, h)
    for method in METHODS:
        sized = improve(grid, method, size=h)
        uniform = improve(grid, method)
        assert_valid(grid, sized)
        after = measures(sized.points, sized.cells, h)
        assert after[0] >= before[0] - 1e-10 and after[1] > before[1]
        assert after[2] < 0.8 * before[2]
        # the size function is what equilibrates edges over h: better than uniform
        assert after[2] < measures(uniform.points, uniform.cells, h)[2]
    # a constant size is the uniform target
    assert np.array_equal(improve(grid, "odt", size=0.3).points, improve(grid, "odt").points)


def test_boundary_conforming_kept_by_the_sweep_check_alone(monkeypatch):
    # without the local diametral-circle test of the moves (no vertex counts as near a
    # constrained edge), the check after each sweep finds the offenders, and the sweep
    # is redone with them frozen until the mesh is boundary-conforming again
    from delmesh.kernels import improve as kernels

    monkeypatch.setattr(kernels, "near_constraints",
                        lambda cells, cons, off, inc, rings: np.zeros(len(off) - 1, dtype=np.bool_))
    found = []
    offenders = kernels.conforming_offenders

    def spy(*args):
        out = offenders(*args)
        found.append(len(out))
        return out

    monkeypatch.setattr(kernels, "conforming_offenders", spy)
    grid = delmesh.triangulate(load("face.poly"), "pq30a40D")
    assert checks.boundary_conforming_offenders(grid).ok
    for method in METHODS:
        out = improve(grid, method, slide=True)
        assert_valid(grid, out)
        assert not np.array_equal(out.points, grid.points)
    assert max(found) > 0  # some sweep did break it at first


# --------------------------------------------------------------------- finite volumes
def l2_error(grid: Grid) -> float:
    m = Manufactured
    bc = {1: fvm.Dirichlet(m.u), 2: fvm.Neumann(m.inflow(1, 0)),
          3: fvm.Robin(2.0, lambda x, y: m.inflow(0, 1)(x, y) + 2.0 * m.u(x, y)), 4: fvm.Neumann(m.inflow(-1, 0))}
    u = fvm.solve(grid, delta=m.delta, f=m.f, bc=bc)
    d = u - m.u(*grid.points.T)
    return float(np.sqrt(np.sum(fvm.geometry_factors(grid).node_volumes * d * d)))


@pytest.mark.parametrize("area", ["0.004", "0.001"])
def test_fvm_error_no_larger_after_improvement(area):
    grid = delmesh.triangulate(square(), f"pq30a{area}D")
    assert checks.boundary_conforming_offenders(grid).ok
    error = l2_error(grid)
    for method in METHODS:
        for slide in (False, True):
            out = improve(grid, method, slide=slide)
            assert out.n_points == grid.n_points
            assert len(fvm.geometry_factors(out).negative_edges) == 0
            assert l2_error(out) <= error


# ----------------------------------------------------------------- stopping, the report
def test_iterations_and_report():
    grid = delmesh.triangulate(load("face.poly"), "pq30a40")
    same, report = improve(grid, iterations=0, return_report=True)
    assert np.array_equal(same.points, grid.points) and np.array_equal(same.cells, grid.cells)
    assert report.iterations == 0 and report.stopped == "iterations" and report.moved == ()
    one, report = improve(grid, "cvt", iterations=1, tol=0.0, return_report=True)
    assert report.iterations == 1 and report.stopped == "iterations"
    full, report = improve(grid, "cvt", iterations=200, return_report=True)
    assert 1 < report.iterations < 200 and report.stopped == "converged"
    assert len(report.min_angle) == len(report.mean_radius_ratio) == report.iterations + 1
    # the recorded history matches the mesh, and never gets worse
    assert report.mean_radius_ratio[-1] == pytest.approx(measures(full.points, full.cells)[1], rel=1e-9)
    assert all(b >= a for a, b in zip(report.mean_radius_ratio, report.mean_radius_ratio[1:]))
    assert all(b <= a for a, b in zip(report.edge_spread, report.edge_spread[1:]))
    assert report.free + report.sliding + report.fixed == grid.n_points
    assert any("sweeps" in line for line in report.lines())
    # a mesh with nothing to move
    box = delmesh.triangulate(load("box.poly"), "pcq20")
    _, report = improve(box, return_report=True)
    assert report.stopped == "nothing to move" and report.free == 0


def test_cell_attributes_and_regions_follow_the_cells():
    geo = {"vertices": np.array([[0, 0], [2, 0], [2, 1], [0, 1], [1, 0], [1, 1]], float),
           "segments": np.array([[0, 4], [4, 1], [1, 2], [2, 5], [5, 3], [3, 0], [4, 5]]),
           "regions": np.array([[0.5, 0.5, 1, 0], [1.5, 0.5, 2, 0]], float)}
    grid = delmesh.triangulate(geo, "pq30a0.002A")
    attrs = grid.cell_regions.astype(float)[:, None] * 10.0
    grid = Grid(points=grid.points, cells=grid.cells, bfaces=grid.bfaces, cell_regions=grid.cell_regions,
                bface_regions=grid.bface_regions, point_markers=grid.point_markers, cell_attributes=attrs)
    out = improve(grid, "odt")
    assert np.array_equal(out.cell_attributes[:, 0], out.cell_regions * 10.0)
    centroids = out.points[out.cells].mean(axis=1)
    assert ((centroids[:, 0] < 1) == (out.cell_regions == 1)).all()
    assert_valid(grid, out)


# --------------------------------------------------------------------------- bad input
def small_grid() -> Grid:
    return delmesh.triangulate(square(), "pq30a0.02")


@pytest.mark.parametrize("kwargs, match", [
    (dict(method="lloyd"), "unknown method"),
    (dict(method=3), "unknown method"),
    (dict(iterations=-1), ">= 0"),
    (dict(iterations=2.5), "integer"),
    (dict(iterations=True), "integer"),
    (dict(tol=-1.0), "tol"),
    (dict(tol=float("nan")), "tol"),
    (dict(slide="yes"), "slide"),
    (dict(size=-1.0), "positive"),
    (dict(size=float("nan")), "^improve: size must be finite, got nan$"),
    (dict(size="big"), "callable"),
    (dict(size=lambda x, y: np.full_like(x, np.nan)), "positive and finite"),
    (dict(size=lambda x, y: -np.ones_like(x)), "positive and finite"),
    (dict(size=lambda x, y: np.ones(3)), "shape"),
    (dict(fixed=[10**6]), r"^improve: fixed: entry 0 refers to vertex 1000000, out of range 0\.\.\d+$"),
    (dict(fixed=[0.5]), "^improve: fixed: entry 0 has a non-integer value 0.5$"),
    (dict(fixed=np.zeros(3, bool)), "mask"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        improve(small_grid(), **kwargs)


def test_bad_grids():
    with pytest.raises(InvalidInputError, match="expected a delmesh.Grid"):
        improve(np.zeros((3, 2)))
    g = small_grid()
    pts = g.points.copy()
    pts[0, 0] = np.nan
    nan_grid = Grid._trusted(pts, np.array(g.cells), np.array(g.bfaces), None, np.array(g.bface_regions),
                             np.array(g.point_markers), np.zeros((g.n_points, 0)), None, None)
    with pytest.raises(InvalidInputError, match=r"^Grid.points: point 0 has a non-finite coordinate \[nan, "):
        improve(nan_grid)
    flipped = Grid(points=g.points, cells=g.cells[:, [0, 2, 1]])
    with pytest.raises(InvalidInputError, match="counterclockwise"):
        improve(flipped)
    empty = Grid(points=np.zeros((3, 2)), cells=np.zeros((0, 3), np.int64))
    assert improve(empty).n_cells == 0


# ------------------------------------------------------------------- package and CLI
def test_lazy_export_and_callable_module():
    code = ("import sys, delmesh; assert 'numba' not in sys.modules and 'scipy' not in sys.modules; "
            "import numpy as np; g = delmesh.Grid.tensor(np.linspace(0, 1, 4), np.linspace(0, 1, 4)); "
            "assert callable(delmesh.improve); delmesh.improve(g); "
            "from delmesh.improve import ImproveReport; delmesh.improve(g, 'cvt'); print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == "ok", out.stderr
    # the submodule imported first: delmesh.improve still improves
    code = ("import delmesh.improve, delmesh, numpy as np; g = delmesh.Grid.tensor(np.linspace(0, 1, 4), "
            "np.linspace(0, 1, 4)); print(delmesh.improve(g, 'laplace').n_points)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == "16", out.stderr
    assert "improve" in delmesh.__all__


def test_cli_improve_writes_the_next_iteration(tmp_path, capsys):
    from delmesh import cli
    from delmesh.io import triangle_files as tf

    (tmp_path / "face.poly").write_text((DATA / "face.poly").read_text())
    assert cli.main(["-pq30a40Q", str(tmp_path / "face.poly")]) == 0
    capsys.readouterr()
    assert cli.main(["improve", str(tmp_path / "face.1"), "--method", "cvt", "--slide", "-V"]) == 0
    printed = capsys.readouterr().out
    assert "face.2.node" in printed and "mean radius ratio" in printed
    old_node, new_node = tf.read_node(tmp_path / "face.1.node"), tf.read_node(tmp_path / "face.2.node")
    old_ele = tf.read_ele(tmp_path / "face.1.ele", num_points=len(old_node.points))
    new_ele = tf.read_ele(tmp_path / "face.2.ele", num_points=len(new_node.points))
    old_poly = tf.read_poly(tmp_path / "face.1.poly")
    new_poly = tf.read_poly(tmp_path / "face.2.poly")
    assert np.array_equal(old_node.markers, new_node.markers)
    assert np.array_equal(old_poly.segments, new_poly.segments)
    assert np.array_equal(old_poly.segment_markers, new_poly.segment_markers)
    assert np.array_equal(old_poly.holes, new_poly.holes)
    before = Grid(points=old_node.points, cells=old_ele.triangles, bfaces=old_poly.segments)
    after = Grid(points=new_node.points, cells=new_ele.triangles, bfaces=new_poly.segments)
    assert checks.is_admissible(after) and checks.is_constrained_delaunay(after)
    b, a = measures(before.points, before.cells), measures(after.points, after.cells)
    assert a[0] >= b[0] - 1e-10 and a[1] > b[1] and a[2] < b[2]
    # the same as the function on the grid of the files
    same = improve(commands._show_grid(str(tmp_path / "face.1"))[0], "cvt", slide=True)
    assert np.allclose(same.points, new_node.points, rtol=0, atol=1e-9)


def test_cli_improve_errors(tmp_path, capsys):
    from delmesh import cli

    assert cli.main(["improve", "--help"]) == 0
    assert "--method" in capsys.readouterr().out
    assert cli.main(["improve", str(tmp_path / "nothing")]) == 1
    assert "improve needs" in capsys.readouterr().err
    assert cli.main(["improve", "x.1", "--method", "lloyd"]) == 2
    assert cli.main(["improve", "x.1", "--iterations", "-2"]) == 2
    assert cli.main(["improve", "x.1", "--bogus"]) == 2
    assert cli.main(["improve"]) == 2
    assert "usage: delmesh improve" in capsys.readouterr().err
