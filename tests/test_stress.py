"""The small robustness stress suite (issue 15, item 2): seeded cases of every family.

Each case (family, seed, switch-set name, transform) of tests/stress_cases.py is meshed
by delmesh in a forked child with a deadline (a hang fails the test instead of stopping
the run) and checked exactly by tests/stress_check.py. What is asserted:

* termination: no hang, no exception, no "safety budget" error, for every input and
  every bound up to 33 degrees (where small input angles make the bound unreachable,
  refinement must relax it there and finish); at 34 degrees, only that a mesh returned
  is valid;
* a valid mesh (see stress_check) with finite coordinates, and the Delaunay property
  the switches promise;
* the angle bound, on inputs whose input angles are all at least 60 degrees (bounds up
  to 33); area bounds and -u tests everywhere; none of these where delmesh warned that
  features are below double precision (points within rounding of a hull edge: no double
  between them and the edge resolves them), only validity.

A failing test names the command that reruns its case with all details:
``python bench/stress.py --family F --seed S --switches X --transform T``. The long
campaign over thousands of cases is bench/stress.py.
"""
from __future__ import annotations

import itertools

import pytest

from stress_cases import (FAMILIES, CaseUnavailable, call_isolated, make_case, plan, precision_limited, run_and_check,
                          warm_up)

TIMEOUT = 30.0  # seconds per case; the largest here mesh in well under a second
PER_FAMILY = 12
GREENLAND_SEEDS = range(4)  # the first 300 .. 4477 vertices (the larger sizes are for the long run)


def _cases():
    keys = []
    for family in FAMILIES:
        cases = (k for k in plan([family]) if family != "greenland" or k[1] in GREENLAND_SEEDS)
        keys += itertools.islice(cases, PER_FAMILY)
    # from issue 15: face.poly's -pq20 vertices at q30 and q33 ended in the budget error;
    # greenland's first 4477 vertices at q30 gave an inverted triangle; lattice
    # segments at pq25 shifted by 1e6 gave budget errors, NaN vertices and inverted
    # triangles
    keys += [("refined", 1, "q30", "none"), ("refined", 1, "q33", "none"), ("greenland", 3, "q30", "none")]
    keys += [("lattice", seed, "pq25", "shift1e6") for seed in range(8)]
    return keys


@pytest.fixture(scope="module", autouse=True)
def _kernels_loaded():
    """Load the kernels in this process once, so that the forked children need not."""
    warm_up()


@pytest.mark.parametrize("key", _cases(), ids=lambda k: "-".join(map(str, k)))
def test_stress_case(key):
    try:
        case = make_case(*key)
    except CaseUnavailable as exc:
        pytest.skip(str(exc))
    rerun = f"rerun: {case.rerun()} ({case.label})"
    status, outcome = call_isolated(run_and_check, (case,), TIMEOUT)
    assert status == "ok", f"delmesh did not finish: {status} {outcome or ''}; {rerun}"
    bound = case.expect.min_angle
    if bound > 33 and outcome.kind in ("budget", "exception"):
        return  # no promise of termination above 33 degrees
    assert outcome.kind not in ("budget", "exception"), f"{outcome.message}; {rerun}"
    assert outcome.kind not in ("invalid", "nan"), f"invalid mesh: {outcome.verdict.errors}; {rerun}"
    v = outcome.verdict
    assert not v.property_errors, f"{v.property_errors}; {rerun}"
    if precision_limited(outcome.warnings):
        return  # the bounds are not met where features are below double precision, as warned
    if case.min_input_angle >= 60 and bound <= 33:
        assert v.angle_misses == 0, f"{v.angle_misses} triangles below {bound} degrees; {rerun}"
    assert v.area_misses == 0, f"{v.area_misses} triangles above their area bound; {rerun}"
    assert v.user_misses == 0, f"{v.user_misses} triangles still flagged by -u; {rerun}"


@pytest.mark.parametrize("key", [("collinear", 113, "q25u", "shift1e9"), ("refined", 126, "q25u", "none"),
                                 ("collinear", 128, "q25u", "shift1e6")], ids=lambda k: "-".join(map(str, k)))
def test_minus_u_rounds_keep_every_sliver(key):
    """-u rebuilds the mesh with -r round by round. The rebuilt triangles were found by
    their centroids, and the rounded centroid of a precision-limited sliver can lie in
    its neighbour: the sliver was carved away as a hole (an input vertex vanished), or the
    float area of a counterclockwise sliver (0) failed -r's input check. Now they are
    found by their vertices and checked exactly."""
    case = make_case(*key)
    status, outcome = call_isolated(run_and_check, (case,), TIMEOUT)
    assert status == "ok"
    assert outcome.kind == "valid", f"{outcome.kind}: {outcome.message}; rerun: {case.rerun()}"


@pytest.mark.parametrize("key", [("collinear", 825, "q25u", "scale1e-9"), ("collinear", 825, "q25u", "none"),
                                 ("refined", 646, "q25u", "scale1e-9")], ids=lambda k: "-".join(map(str, k)))
def test_minus_u_rounds_finish_next_to_precision_limited_slivers(key):
    """-u's -r rounds keep an edge between triangles of different area bounds as a
    constraint, so the two long edges of a sliver left from the round before (a Steiner
    point a unit in the last place from an input vertex, two input points 1e-13 apart
    next to a hull edge) became segments meeting at an angle of about rounding, or
    running side by side 1e-13 apart. Their splits cascaded along them until the safety
    budget ran out: the segments' far ends were at different distances from their
    common vertex, so the midpoints on the two did not match and each encroached the
    other (now every split of a segment with an acute end is at a dyadic distance from
    it); the corner's angle was found as a full turn (its two directions had the same
    pseudo-angle); and vertices within rounding of the other segment kept splitting it
    (now left, as below double precision). See also tests/test_thin_wedges.py."""
    try:
        case = make_case(*key)
    except CaseUnavailable as exc:
        pytest.skip(str(exc))
    status, outcome = call_isolated(run_and_check, (case,), TIMEOUT)
    assert status == "ok", f"delmesh did not finish: {status}; rerun: {case.rerun()}"
    assert outcome.kind == "valid", f"{outcome.kind}: {outcome.message}; rerun: {case.rerun()}"
    assert case.min_input_angle >= 60  # (a point set: no small input angle excuses a give-up)


@pytest.mark.parametrize("transform", ["none", "scale1e-9"])
def test_no_cascade_into_a_wide_corner(transform):
    """At an input vertex where two segments meet at about 100 degrees, -pq33D halved
    both segments by midpoints into pieces in a ratio near 1.45: the corner triangle
    stayed below 33 degrees and its circumcentre encroached, and the splits cascaded
    into the corner down to rounding (the boundary edges left there not Gabriel, 2.6
    times Triangle's triangles). Shells at such corners keep the ratios powers of two.
    The check is stress_check's own, with exact predicates."""
    case = make_case("star", 328, "pq33D", transform)
    status, outcome = call_isolated(run_and_check, (case,), TIMEOUT)
    assert status == "ok"
    assert outcome.kind == "valid", f"{outcome.kind}: {outcome.message}; rerun: {case.rerun()}"
    assert not precision_limited(outcome.warnings)
    assert not outcome.verdict.property_errors


def test_an_input_vertex_fifty_units_in_the_last_place_off_a_segment_stays_off_it():
    """Shifted to 1e9, a lattice point 1.1e-5 (about 50 units in the last place) from a
    contour segment was taken as lying on it (segment recovery's tolerance was 64 units)
    and the segment bent through it: the recovered segment was no longer the input's.
    Now 8 units; stress_check allows 16, with its own tolerance and predicates."""
    case = make_case("contour", 618, "pcq33", "shift1e9")
    status, outcome = call_isolated(run_and_check, (case,), TIMEOUT)
    assert status == "ok"
    assert outcome.kind == "valid", f"{outcome.kind}: {outcome.message}; rerun: {case.rerun()}"
