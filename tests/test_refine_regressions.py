"""Refinement regressions from the long stress run (issue 15, trust).

Each test names the command that reruns its case with all details
(``python bench/stress.py --family F --seed S --switches X --transform T``) and checks
the result with the stress checker's exact predicates (tests/stress_check.py).
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import delmesh
from delmesh.checks import structural_problem
from stress_cases import call_isolated, make_case, run_and_check
from stress_check import Expectations, check_mesh

TIMEOUT = 30.0


def _wedge_at_the_boundary(shift: float, degrees: float = 5.0, reach: float = 3e-3):
    """The unit square with a segment from the middle of its bottom edge at ``degrees``
    to it, ``reach`` long: its far end lies reach * sin(degrees) (2.6e-4) from the bottom
    edge, inside that edge's diametral circle. Shifted by ``shift``."""
    a = np.radians(degrees)
    V = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0], [0.5 + reach * np.cos(a), reach * np.sin(a)]]) + shift
    S = np.array([[0, 4], [4, 1], [1, 2], [2, 3], [3, 0], [4, 5]])
    return V, S


@pytest.mark.parametrize("shift", [0.0, 1e6, 1e9])
def test_a_segment_end_near_a_boundary_edge_is_resolved_at_every_shift(shift):
    """-D: every subsegment Gabriel. The segment's far end, 2.6e-4 from the bottom edge
    (2000 units in the last place at 1e9), was taken as within rounding of it once the
    input was shifted to 1e9 (the tolerance was relative to the coordinates' magnitude,
    9e-4 there), and the bottom edge's subsegment it encroaches was left unsplit: a mesh
    that is not conforming Delaunay, though splitting resolves it as it does unshifted."""
    V, S = _wedge_at_the_boundary(shift)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        grid = delmesh.triangulate({"vertices": V, "segments": S}, "pq30D")
    assert structural_problem(grid) is None
    verdict = check_mesh(grid.points, grid.cells, Expectations(vertices=V, segments=S, hull_boundary=False,
                                                               conforming=True))
    assert verdict.valid, verdict.errors
    assert not verdict.property_errors, (shift, verdict.property_errors)


def test_contour_1501_pcq30D_shifted_to_1e9_is_conforming_delaunay():
    """The stress case of the test above: an input vertex 2.4e-4 from a hull edge, at the
    end of a contour segment that meets the hull edge at 4.8 degrees."""
    case = make_case("contour", 1501, "pcq30D", "shift1e9")
    status, outcome = call_isolated(run_and_check, (case,), TIMEOUT)
    assert status == "ok", f"delmesh did not finish: {status}; rerun: {case.rerun()}"
    assert outcome.kind == "valid", f"{outcome.kind}: {outcome.message}; rerun: {case.rerun()}"


CASCADE = "could only continue a cascade"


@pytest.mark.parametrize("switches, transform, seed", [
    ("q33", "scale1e9", 953), ("q31", "scale1e9", 953), ("q32", "scale1e9", 953),
    ("q34", "scale1e-9", 1511), ("q34", "scale1e9", 1367)])
def test_a_refinement_cascade_stops_with_a_warning_that_says_where(switches, transform, seed):
    """Points near a line (smallest input angle 14.9 degrees for seed 953). Above 30
    degrees refinement entered a self-similar cascade on a hull edge, far from every input
    vertex: a bad triangle whose shortest edge is a subsegment put its point on that
    subsegment's bisector, the point encroached the subsegment, its halves left the same
    right triangle at half the size, and the points multiplied by four per level, until
    the safety budget ran out (-S1500000 did not finish either). Now the triangles whose
    Steiner point lies far below the feature size there are left, and a warning says
    where. (34 degrees is beyond the termination claim even for inputs without small
    angles; there the stop lets the two cases finish too.)"""
    case = make_case("collinear", seed, switches, transform)
    status, outcome = call_isolated(run_and_check, (case,), TIMEOUT)
    assert status == "ok", f"delmesh did not finish: {status}; rerun: {case.rerun()}"
    assert outcome.kind == "valid", f"{outcome.kind}: {outcome.message}; rerun: {case.rerun()}"
    stops = [w for w in outcome.warnings if CASCADE in w]
    assert stops and "next to (" in stops[0], outcome.warnings


def test_two_nearly_parallel_segments_1e_5_apart_are_meshed():
    """Two disjoint segments 0.8 long, 1e-5 apart, in the unit square, -pq30: the mesh
    needs about 7e5 triangles (PyPI triangle: 7.3e6 at 1e-6 apart), beyond the safety
    budget sized by the number of vertices and the area bounds, which ran out. The budget
    now widens to what the features ask for (the integral of 1 / feature size along the
    segments), so it is a trap for bugs only."""
    gap = 1e-5
    V = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.1, 0.5], [0.9, 0.5], [0.1, 0.5 + gap], [0.9, 0.5 + gap]])
    S = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [6, 7]])
    status, grid = call_isolated(_triangulate_quietly, ({"vertices": V, "segments": S}, "pq30"), TIMEOUT)
    assert status == "ok", status
    points, cells = grid
    assert len(cells) > 5e5
    verdict = check_mesh(points, cells, Expectations(vertices=V, segments=S, hull_boundary=False, min_angle=30.0))
    assert verdict.valid, verdict.errors
    assert not verdict.property_errors, verdict.property_errors[:3]
    assert verdict.angle_misses == 0


def _triangulate_quietly(data, switches):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        grid = delmesh.triangulate(data, switches)
    return np.asarray(grid.points), np.asarray(grid.cells)


def _smallest_angle_degrees(points, cells) -> float:
    """The smallest angle, in degrees, of the triangles, computed on the coordinates
    normalised to the unit box (angles do not change under scaling)."""
    p = np.asarray(points, float)
    p = (p - p.min(0)) / (p.max(0) - p.min(0))
    t = p[np.asarray(cells)]
    worst = 180.0
    for i in range(3):
        u = t[:, (i + 1) % 3] - t[:, i]
        v = t[:, (i + 2) % 3] - t[:, i]
        c = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        worst = min(worst, float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))).min()))
    return worst


@pytest.mark.parametrize("switches", ["pq30D", "pq30"])
@pytest.mark.parametrize("scale", [1.0, 1e52, 1e53, 1e60, 1e100, 1e150, 1e-53, 1e-60, 1e-100, 1e-150,
                                   2.0 ** 200, 2.0 ** -200])
def test_quality_bound_is_met_at_every_scale(switches, scale):
    """The quality test compares products of degree 6 in the coordinates: beyond ~1e51
    they overflowed and below ~1e-52 they underflowed (inf < inf, 0 < 0), no triangle
    was ever bad, and the mesh had 0.57 degree angles without a warning. Scaling by a
    power of two is exact, so it must give the very same mesh."""
    v = np.array([(0, 0), (1, 0), (1, 1), (0, 1), (0.01, 0.01), (0.75, 0.01)]) * scale
    seg = np.array([(0, 1), (1, 2), (2, 3), (3, 0), (4, 5)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no feature here is near double precision's limits
        grid = delmesh.triangulate({"vertices": v, "segments": seg}, switches)
    assert _smallest_angle_degrees(grid.points, grid.cells) >= 30.0 - 1e-7
    if scale in (2.0 ** 200, 2.0 ** -200):
        ref = delmesh.triangulate({"vertices": v / scale, "segments": seg}, switches)
        assert np.array_equal(grid.cells, ref.cells)
        assert np.array_equal(grid.points, ref.points * scale)

