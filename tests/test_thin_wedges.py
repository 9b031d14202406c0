"""Segments meeting at angles far below the bound, down to rounding (issue 15, item 3).

Two segments from a common vertex X whose far ends are ``width`` apart (a wedge of
about ``width`` radians, the far ends at different distances from X), in a box. Before
the segments on the two sides were split at distances from X that both agreed on, the
splits cascaded along the whole wedge: at -pq25 a wedge of 1e-4 gave 44,668 triangles,
and 1e-6 or less ended in "refinement exceeded its safety budget of Steiner points".
-u rounds make such wedges (and narrower ones, a unit in the last place wide) of the
edges of precision-limited slivers, whose area bounds differ from their neighbours':
bench/stress.py's collinear 825 and refined 646 at q25u, scaled by 1e-9, ended there
(tests/test_stress.py reruns them).

What is asserted: the mesh is valid (delmesh.checks.structural_problem, and the stress
checker's exact checks); every triangle meets the bound except inside the input angles
below 60 degrees (the stress checker's wedges); the mesh is small; and scaling by
powers of ten or two, or shifting, does not change it: the same numbers of triangles and
vertices, and exactly the same mesh under a power-of-two scale.
Wedges narrower than rounding: the mesh is valid and the warning says where the bound
is not met.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import delmesh
from delmesh.checks import structural_problem
from delmesh.mesher import BELOW_BOUND, RefinementWarning
from stress_cases import input_angles
from stress_check import Expectations, check_mesh

BOX = [3, 4, 5, 6]
TRANSFORMS = [(1.0, 0.0), (1e-9, 0.0), (1e9, 0.0), (2.0 ** -30, 0.0), (1.0, 1e3)]


def thin_wedge(width: float, scale: float = 1.0, shift: float = 0.0, phi: float = 0.3):
    """X = (0, 0), far ends at (1, 0) and (1 - width, width), rotated by phi, in the box
    [-1, 2] x [-1, 1]; scaled, then shifted."""
    c, s = np.cos(phi), np.sin(phi)
    V = np.array([[0, 0], [1, 0], [1 - width, width], [-1, -1], [2, -1], [2, 1], [-1, 1]], float)
    V[:3] = V[:3] @ np.array([[c, s], [-s, c]])
    segments = np.array([[0, 1], [0, 2], [1, 2], [3, 4], [4, 5], [5, 6], [6, 3]])
    return V * scale + shift, segments


def mesh_and_check(V, S, switches="pq25"):
    """The grid, the stress checker's verdict (bound 25 degrees, excused in the input
    angles below 60), and the RefinementWarnings given."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        grid = delmesh.triangulate({"vertices": V, "segments": S}, switches)
    expect = Expectations(vertices=V, segments=S, hull_boundary=False, min_angle=25.0,
                          wedges=input_angles(V, S, False, ((BOX, 1),)))
    verdict = check_mesh(grid.points, grid.cells, expect)
    # (the count of triangles left below the bound, at the small input angles, is not
    # one of the warnings that something was left unresolved; test_the_warning_counts...)
    return grid, verdict, [str(w.message) for w in caught
                           if issubclass(w.category, RefinementWarning) and BELOW_BOUND not in str(w.message)]


@pytest.mark.parametrize("width", [1e-4, 1e-8])
def test_the_warning_counts_the_triangles_left_below_the_bound(width):
    """The warning about triangles below the bound counts them as an independent angle
    computation does (up to triangles within 1e-6 degrees of the bound, which rounding
    may put on either side)."""
    V, S = thin_wedge(width)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        grid = delmesh.triangulate({"vertices": V, "segments": S}, "pq25")
    (message,) = [str(w.message) for w in caught if BELOW_BOUND in str(w.message)]
    said = int(message.split(" ", 1)[0])
    p = grid.points[grid.cells]
    smallest = np.full(len(p), 180.0)
    for i in range(3):
        u, v = p[:, (i + 1) % 3] - p[:, i], p[:, (i + 2) % 3] - p[:, i]
        cos = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        smallest = np.minimum(smallest, np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    assert (smallest < 25 - 1e-6).sum() <= said <= (smallest < 25 + 1e-6).sum()
    assert said > 0


@pytest.mark.parametrize("width", [1e-4, 1e-6, 1e-8])
def test_a_thin_wedge_meshes_the_same_at_every_scale(width):
    grids = []
    for scale, shift in TRANSFORMS:
        V, S = thin_wedge(width, scale, shift)
        grid, verdict, refinement_warnings = mesh_and_check(V, S)
        where = f"width {width:g}, scale {scale:g}, shift {shift:g}"
        assert structural_problem(grid) is None, where
        assert verdict.valid, (where, verdict.errors)
        assert not verdict.property_errors, (where, verdict.property_errors)
        assert not refinement_warnings, (where, refinement_warnings)  # nothing below double precision here
        assert verdict.angle_misses == 0, where  # below 25 degrees only inside the small input angles
        assert len(grid.cells) < 1000, where  # 197, 323, 435 (the cascade: 44,668 at 1e-4)
        grids.append(((grid.points - shift) / scale, grid.cells))
    (p0, t0), rest = grids[0], grids[1:]
    for (scale, shift), (p, t) in zip(TRANSFORMS[1:], rest):
        # the same numbers of triangles and vertices (where they are depends on the
        # rounding of the transformed input: near the far ends, only ``width`` apart,
        # shifted to 1e3 it moves them by 1e-5 of their distance, and the circumcentres
        # of the triangles there amplify it)
        assert (len(t), len(p)) == (len(t0), len(p0)), f"width {width:g}, scale {scale:g}, shift {shift:g}"
    p, t = grids[TRANSFORMS.index((2.0 ** -30, 0.0))]
    assert np.array_equal(t, t0) and np.array_equal(p, p0)  # an exact scale: exactly the same mesh


@pytest.mark.parametrize("width", [1e-16, 3e-16])
@pytest.mark.parametrize("switches", ["pq25", "pq25a0.01"])
def test_a_wedge_narrower_than_rounding_is_left_with_a_warning(width, switches):
    """The far ends a unit or two in the last place apart: the wedge cannot be split;
    refinement leaves it, says so, and refines the rest."""
    V, S = thin_wedge(width)
    grid, verdict, refinement_warnings = mesh_and_check(V, S, switches)
    assert structural_problem(grid) is None
    assert verdict.valid, verdict.errors
    assert any("smaller than double precision" in w for w in refinement_warnings)
    if "a" in switches:
        assert len(grid.cells) > 600  # the box is refined to its area bound (6 / 0.01)
