"""The pipeline: input + Options -> stages -> Grid. The one place that sequences stages.

Stages: read and validate the input (a point set, a PSLG, or a mesh for -r); for a
point set without goals, Delaunay triangulation (duplicates merged) and boundary
markers; otherwise the PSLG pipeline (segment recovery, carving, regions, refinement;
pslg.py, one kernel call); -u rounds of refinement; the Grid, with unused vertices
jettisoned (-j) and regional attributes (-A).
"""
from __future__ import annotations

import contextlib
import functools
import os
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from . import inputs
from .errors import CompatibilityWarning, InternalError, InvalidInputError, MeshCheckWarning, OptionsError
from .checks import check_all, describe_failure
from .grid import Grid, signed_areas
from .inputs import HELPER_MARKER, PSLG
from .io import triangle_files as _files
from .options import Options
from .pslg import IdentityCache, Refinement, constrained_delaunay, validation_enabled
from .second_order import SecondOrderMesh, to_second_order
from .kernels import pipeline as _pipeline
from .kernels.sort import hilbert_levels


@dataclass
class Report:
    """What a run did: stage timings in seconds and counts, for -V."""

    timings: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    # -C: delmesh.checks.check_all's result, each entry with "promised": whether the
    # switches promise that property (see promised_checks); None without -C
    checks: dict[str, dict] | None = None

    def lines(self) -> list[str]:
        out = [f"  {k}: {v}" for k, v in self.counts.items()]
        out += [f"  {k} time: {1e3 * v:.1f} ms" for k, v in self.timings.items()]
        return out


class MeshArrays(NamedTuple):
    """A finished mesh as fresh, writable arrays, not shared with the input (what a Grid
    is made of; the PyPI-triangle compat layer hands them out as they are).

    points (n, 2) float64; cells (m, 3) int64 counterclockwise; neighbors (m, 3) int64
    (-1: boundary); bfaces (k, 2) int64 with bface_regions (k,) int64; point_markers (n,)
    int64; point_attributes (n, na) float64; cell_regions (m,) int64 or None (1
    everywhere); cell_attributes (m, 1) float64 with -A, else None.
    """

    points: np.ndarray
    cells: np.ndarray
    neighbors: np.ndarray
    bfaces: np.ndarray
    bface_regions: np.ndarray
    point_markers: np.ndarray
    point_attributes: np.ndarray
    cell_regions: np.ndarray | None
    cell_attributes: np.ndarray | None

    def grid(self) -> Grid:
        """The Grid of these arrays (they become read-only: the Grid owns them)."""
        return Grid._trusted(self.points, self.cells, self.bfaces, self.cell_regions, self.bface_regions,
                             self.point_markers, self.point_attributes, self.cell_attributes, self.neighbors)


# (-i -F -l choose Triangle's algorithm for the same Delaunay triangulation and -X turns
# off exact arithmetic: delmesh has one algorithm and is always exact, so they are
# accepted, change nothing and give one CompatibilityWarning; see mesh.)


class RefinementWarning(UserWarning):
    """Refinement stopped before meeting its goals (Steiner limit)."""


@functools.lru_cache(maxsize=256)
def _parse_switches(switches: str) -> Options:
    # Options are immutable, so a parsed string can be shared (parsing and validating
    # cost shows on small meshes: docs/design-notes.md)
    return Options.from_switches(switches)


def make_options(switches: str | Sequence[str] | Options = "", **overrides: Any) -> Options:
    """Options from a switch string (or an Options) with keyword overrides by field name."""
    if isinstance(switches, Options):
        opts = switches
    elif isinstance(switches, str):
        opts = _parse_switches(switches)
    else:
        opts = Options.from_switches(switches)
    if overrides:
        opts = opts.replace(**overrides)
    return opts


def read_input(source, options: Options) -> PSLG:
    """The checked PSLG of any accepted input (delmesh.inputs has the rules): (n, 2)
    points; a dict with PyPI triangle's keys; a Geometry; a path to a Triangle ``.node``
    or ``.poly`` file (a bare name: ``.poly`` first with -p, else ``.node``). With -r
    (options.refine) a mesh: a Grid, a dict with 'triangles', or ``x.node`` + ``x.ele``
    (+ ``x.poly`` with -p, + ``x.area`` with -a and no number); see inputs.read_mesh."""
    if isinstance(source, (str, os.PathLike)):
        if options.refine:
            source = _files.read_mesh_input(source, options.pslg, options.area_constraints_from_input)
        else:
            source = _files.read_input(source, options.pslg)
    return inputs.read_mesh(source) if options.refine else inputs.read(source)


def run(source, options: Options, *, size=None, unsuitable=None, progress=None) -> tuple[Grid, Report]:
    """Run the pipeline on ``source`` (see read_input) with ``options``; return the grid and a report.

    size: a mesh-size function h(x, y) (or a number): triangles are refined until their
    area is at most that of an equilateral triangle of side h at their centroid.
    unsuitable: Triangle's -u test as a Python callable unsuitable(p0, p1, p2, area) on
    arrays ((m, 2), (m, 2), (m, 2), (m,)) returning a bool array: flagged triangles are
    refined (their area bound halved, round after round) until none is flagged.
    progress: None, or progress(steiner_points, seconds), called every half second while
    the mesh is made (the CLI shows it; see pslg.constrained_delaunay).
    """
    arrays, report = mesh(source, options, size=size, unsuitable=unsuitable, progress=progress)
    grid = arrays.grid()
    if options.order == 2:
        grid._attach_second_order(second_order_mesh(arrays))
    return grid, report


def second_order_mesh(arrays: MeshArrays):
    """-o2: the six-node mesh of a finished mesh (a SecondOrderMesh; see Grid.second_order).
    The one place -o2 is applied: triangulate's Grid, the CLI's files and the PyPI-triangle
    drop-in all take it from here."""
    return SecondOrderMesh(*to_second_order(arrays.points, arrays.cells, arrays.neighbors, arrays.bfaces,
                                            arrays.bface_regions, arrays.point_markers, arrays.point_attributes))


def mesh(source, options: Options, *, size=None, unsuitable=None, with_report: bool = True,
         triangle_layout: bool = False, progress=None) -> tuple[MeshArrays, Report | None]:
    """As run, but the mesh as fresh arrays (no Grid); without with_report, no Report
    (None: the stage timings and counts are not taken, which small inputs notice).
    triangle_layout: where the PSLG pipeline makes the mesh, its index and marker arrays
    as PyPI triangle returns them, int32 and bfaces with the domain on their right (int32
    cells tell: not with -r, -u or -C, whose steps after the kernel need the Grid's
    layout, nor for a point set without refinement, which skips the pipeline)."""
    report = Report() if with_report else None
    t0 = time.perf_counter()
    if options.no_exact_arithmetic or options.incremental or options.sweepline or options.vertical_cuts:
        warnings.warn(options.no_effect_message(), CompatibilityWarning, stacklevel=4)
    triangle_layout = triangle_layout and not (options.refine or unsuitable is not None or options.check_consistency)
    data = read_input(source, options)
    if options.refine:
        options = options.replace(pslg=True)
    if report is not None:
        report.timings["input"] = time.perf_counter() - t0
    if options.user_test and unsuitable is None:
        raise OptionsError("-u needs a test: pass unsuitable=callable (Python API) to triangulate")
    refinement = _refinement(options, size, data.points)
    if len(data.segments) or refinement is not None or unsuitable is not None:
        inputs.check_constrained_range(data.points)
    if options.pslg or refinement is not None or unsuitable is not None:
        if unsuitable is None:
            arrays = _run_pslg(data, options, report, refinement, triangle_layout, progress)
        else:
            with _only_the_last(BELOW_BOUND):  # (each -u round says it of its own mesh)
                arrays = _run_pslg(data, options, report, refinement, triangle_layout, progress)
                arrays = _refine_until_suitable(arrays, options, report, unsuitable, size, progress,
                                                steiner_used=max(len(arrays.points) - len(data.points), 0))
    else:
        arrays = _run_points(data, options, report)  # (int64: triangle_layout is the pipeline's)
    if report is not None:
        report.timings["total"] = time.perf_counter() - t0
        counts = report.counts
        counts["input vertices"] = len(data.points)
        counts["output vertices"] = len(arrays.points)
        counts["triangles"] = len(arrays.cells)
        counts["boundary faces"] = len(arrays.bfaces)
    if options.check_consistency:
        t1 = time.perf_counter()
        summary = _check_mesh(arrays, promised_checks(options, data, unsuitable is not None))
        if report is not None:
            report.checks = summary
            report.timings["checks (-C)"] = time.perf_counter() - t1
    return arrays, report


def promised_checks(options: Options, data: PSLG | None = None, user_test: bool = False) -> tuple[str, ...]:
    """The names of the delmesh.checks.check_all properties the switches promise of the
    mesh (what -C warns about when one fails).

    Always ``admissible``. ``delaunay`` for a point set (no -p, -r or -u), with -D
    (conforming Delaunay) and with -p -s (segments split until every piece is a
    Delaunay edge). ``constrained_delaunay`` (with the bfaces as the constraints)
    wherever ``delaunay`` is promised, and with -p or -r; but not with -u, nor with -r
    when the input mesh's edges between triangles of different attributes or area bounds
    stayed constraints (they are no bfaces). ``boundary_conforming_delaunay`` with -D.
    data: the PSLG the mesh was made of (for -r; options with refine set pslg too)."""
    conforming = options.conforming_delaunay
    points_only = not (options.pslg or options.refine or user_test)
    promised = ["admissible"]
    if points_only or conforming or (options.segment_splitting and options.pslg):
        promised += ["delaunay", "constrained_delaunay"]
    elif options.pslg and not user_test and not _kept_interior_constraints(data):
        promised.append("constrained_delaunay")
    if conforming:
        promised.append("boundary_conforming_delaunay")
    return tuple(promised)


def _kept_interior_constraints(data: PSLG | None) -> bool:
    """-r: whether edges of the input mesh stayed constraints without being bfaces (see
    inputs.read_mesh: between triangles of different attributes or area bounds)."""
    if data is None or data.cell_triangles is None:
        return False
    helpers = int(np.count_nonzero(data.segment_markers == HELPER_MARKER))
    released = 0 if data.released_segments is None else len(data.released_segments)
    return helpers > released


def _check_mesh(arrays: MeshArrays, promised: Sequence[str]) -> dict[str, dict]:
    """-C: check_all on the mesh; one MeshCheckWarning naming every promised property
    that fails. Returns check_all's dict, each entry with "promised" added."""
    copies = MeshArrays(*(None if a is None else a.copy() for a in arrays))
    summary = check_all(copies.grid())
    failures = []
    for name, entry in summary.items():
        entry["promised"] = name in promised
        if entry["promised"] and not entry["ok"]:
            failures.append(describe_failure(name, entry))
    if failures:
        warnings.warn(f"-C: {'; '.join(failures)}; the switches promise {'it' if len(failures) == 1 else 'them'}",
                      MeshCheckWarning, stacklevel=4)
    return summary


def _run_points(data: PSLG, options: Options, report: Report | None) -> MeshArrays:
    t1 = time.perf_counter()
    pts = data.points
    inputs.check_triangulable(pts)
    status, cells, neighbors, bfaces, markers, duplicate_of, n_duplicates, code, where = _pipeline.mesh_points(
        pts, hilbert_levels(len(pts)), data.point_markers, validation_enabled())
    if status == _pipeline.CHECK_FAILED:
        inputs.raise_integrity_failure("Delaunay triangulation", code, where)
    inputs.raise_for_delaunay_status(status, pts)
    inputs.warn_duplicates(pts, n_duplicates, duplicate_of)
    if report is not None:
        report.timings["Delaunay triangulation"] = time.perf_counter() - t1
        report.counts["duplicate vertices"] = n_duplicates
    # copies: the result's arrays are handed out as they are, and these may be the caller's
    return _finish(options, pts.copy(), cells, neighbors, bfaces, np.ones(len(bfaces), np.int64), markers,
                   data.point_attributes.copy(), duplicate_of < 0, None)


SIZE_GRID = 256  # samples per side of the background grid a size function is read on


def size_field(size, points: np.ndarray, samples: int = SIZE_GRID) -> tuple[np.ndarray, np.ndarray]:
    """Sample a mesh-size function h(x, y) (vectorised: arrays in, array out; or a number)
    on a regular grid over the bounding box of ``points``. Returns (field (ny, nx) of h,
    [x0, y0, dx, dy]); refinement interpolates h bilinearly and bounds a triangle's area
    by that of the equilateral triangle of side h at its centroid (h, not the area,
    is interpolated: a linear h is then exact). Features of h finer than the grid
    spacing are smoothed out."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    extent = np.maximum(hi - lo, 1e-300)
    nx = ny = samples
    xs = np.linspace(lo[0], hi[0], nx)
    ys = np.linspace(lo[1], hi[1], ny)
    X, Y = np.meshgrid(xs, ys)
    if callable(size):
        h = np.asarray(size(X, Y), dtype=np.float64)
        if h.shape != X.shape:
            h = np.broadcast_to(h, X.shape).astype(np.float64)
    else:
        h = np.full(X.shape, float(size))
    if not np.isfinite(h).all() or (h <= 0).any():
        raise InvalidInputError("the size function must be finite and positive over the domain's bounding box")
    return np.ascontiguousarray(h), np.array([lo[0], lo[1], extent[0] / (nx - 1), extent[1] / (ny - 1)])


def _refinement(options: Options, size=None, points=None) -> Refinement | None:
    """The refinement goals the switches (and a size function) ask for, or None."""
    if size is None:
        # (a pure function of the switches; Options are immutable and parsed strings are
        # shared, so the goals are kept per Options object: docs/design-notes.md)
        return _GOALS.get(options, _switch_goals)
    return _goals(options, size, points)


def _switch_goals(options: Options) -> Refinement | None:
    return _goals(options, None, None)


_GOALS = IdentityCache()


def _goals(options: Options, size, points) -> Refinement | None:
    wanted = (
        options.min_angle is not None
        or options.max_area is not None
        or options.area_constraints_from_input
        or options.conforming_delaunay
        or (options.segment_splitting and options.pslg)
        or size is not None
    )
    if not wanted:
        return None
    field, box = size_field(size, points) if size is not None else (None, None)
    return Refinement(
        size_field=field,
        size_box=box,
        min_angle=options.min_angle or 0.0,
        max_area=options.max_area if options.max_area is not None else -1.0,
        region_areas=options.area_constraints_from_input,
        max_steiner=options.max_steiner if options.max_steiner is not None else -1,
        # -s: segments are forced in by splitting them until every piece is an edge of the
        # Delaunay triangulation (so every triangle is Delaunay); -Y does not stop that,
        # as in Triangle.
        no_steiner=0 if options.segment_splitting and options.pslg else options.no_steiner_on_boundary,
        conforming=options.conforming_delaunay,
        segment_splitting=options.segment_splitting and options.pslg,
    )


BELOW_BOUND = "are below the angle bound of"  # (in the warning _run_pslg gives)


@contextlib.contextmanager
def _only_the_last(text: str):
    """Pass on the warnings the block gives, in order, except those whose message holds
    ``text``: of those only the last."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    matching = [w for w in caught if text in str(w.message)]
    for w in caught:
        if text not in str(w.message) or w is matching[-1]:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


# -u halves the flagged triangles' area bounds each round; after this many halvings any
# float64 area is below the smallest subnormal number, so a run that gets here is a bug
# (a round that cannot split anything ends the run first).
MAX_USER_ROUNDS = 2200


def _refine_until_suitable(mesh: MeshArrays, options: Options, report: Report | None, unsuitable,
                           size, progress, steiner_used: int) -> MeshArrays:
    """-u: refine the triangles the user's test flags, round by round (-r with halved
    per-triangle areas), until none is flagged, or until a round adds no vertex (the
    flagged triangles are at the limit of double precision), or until -S's Steiner
    points are spent (``steiner_used`` of them before the first round); a warning says
    which and how many triangles are still flagged."""
    for rounds in range(MAX_USER_ROUNDS):
        p = mesh.points[mesh.cells]
        area = np.abs(signed_areas(mesh.points, mesh.cells))
        flags = np.asarray(unsuitable(p[:, 0], p[:, 1], p[:, 2], area))
        if flags.shape != area.shape:
            try:  # a scalar test: call it per triangle
                flags = np.array([bool(unsuitable(p[i, 0], p[i, 1], p[i, 2], area[i])) for i in range(len(area))])
            except Exception as exc:
                raise InvalidInputError(f"the unsuitable test failed: {exc}") from exc
        flags = flags.astype(bool)
        if report is not None:
            report.counts["triangles flagged by -u, round %d" % (rounds + 1)] = int(flags.sum())
        if not flags.any():
            return mesh
        steiner_left = None if options.max_steiner is None else options.max_steiner - steiner_used
        if steiner_left is not None and steiner_left <= 0:
            warnings.warn(f"-u: {int(flags.sum())} triangles are still flagged after {rounds} rounds of refinement: "
                          f"the Steiner point limit -S{options.max_steiner} was reached", RefinementWarning,
                          stacklevel=3)
            return mesh
        areas = np.where(flags, area / 2.0, -1.0)
        source = {"vertices": mesh.points, "vertex_markers": mesh.point_markers,
                  "vertex_attributes": mesh.point_attributes, "triangles": mesh.cells,
                  "triangle_max_area": areas, "segments": mesh.bfaces, "segment_markers": mesh.bface_regions}
        if mesh.cell_attributes is not None:
            source["triangle_attributes"] = mesh.cell_attributes[:, :1]
        sub = options.replace(refine=True, pslg=True, area_constraints_from_input=True, max_steiner=steiner_left)
        data = inputs.read_mesh(source)
        before = len(mesh.points)
        with warnings.catch_warnings():  # (the round's own -S warning would name the round's share)
            warnings.filterwarnings("ignore", message="the Steiner point limit", category=RefinementWarning)
            mesh = _run_pslg(data, sub, report, _refinement(sub, size, data.points), progress=progress)
        steiner_used += len(mesh.points) - before
        if len(mesh.points) == before:
            warnings.warn(f"-u: {int(flags.sum())} triangles are still flagged after {rounds + 1} rounds of "
                          "refinement; they cannot be split further in double precision", RefinementWarning,
                          stacklevel=3)
            return mesh
    raise InternalError(f"-u: triangles still flagged after {MAX_USER_ROUNDS} rounds of refinement, each of "
                        "which split some; the area bounds cannot have been met by halving that often (a bug)")


def _run_pslg(data: PSLG, options: Options, report: Report | None, refinement: Refinement | None,
              triangle_layout: bool = False, progress=None) -> MeshArrays:
    t1 = time.perf_counter()
    if not options.pslg:
        # a point set: mesh its convex hull, whose edges act as segments (Triangle's rule)
        data = data.without_constraints()
    res = constrained_delaunay(data, convex_hull=options.convex_hull or not options.pslg,
                               ignore_holes=options.ignore_holes, refinement=refinement,
                               progress=progress, triangle_layout=triangle_layout)
    if report is not None:
        counts = report.counts
        if refinement is not None:
            report.timings["constrained Delaunay + carving + refinement"] = time.perf_counter() - t1
            counts["Steiner points"] = res.n_steiner
        else:
            report.timings["constrained Delaunay + carving"] = time.perf_counter() - t1
        counts["duplicate vertices"] = res.n_duplicates
        counts["vertices added at segment crossings"] = len(res.points) - len(data.points)
    if res.steiner_limit_reached:
        warnings.warn(f"the Steiner point limit -S{options.max_steiner} was reached; the mesh may "
                      "not meet the quality and area bounds", RefinementWarning, stacklevel=4)
    if res.precision_limited:
        x, y = res.precision_limit_at
        warnings.warn(f"refinement left {res.precision_limited} feature(s) unresolved because they are smaller "
                      f"than double precision can split (the first next to ({x:.17g}, {y:.17g})); the angle and "
                      "area bounds" + (" and the conforming Delaunay property" if options.conforming_delaunay else "")
                      + " are not met there", RefinementWarning, stacklevel=4)
    if res.cascade_stops:
        x, y = res.cascade_stop_at
        warnings.warn(f"refinement left {res.cascade_stops} triangle(s) below the angle bound where splitting them "
                      "could only continue a cascade of ever smaller splits, far below the size of the input's "
                      f"features there (the first next to ({x:.17g}, {y:.17g})); the angle bound is not met there",
                      RefinementWarning, stacklevel=4)
    if res.below_bound:
        x, y = res.below_bound_at
        warnings.warn(f"{res.below_bound} triangle(s) {BELOW_BOUND} {options.min_angle:g} degrees (the "
                      f"first has a vertex at ({x:.17g}, {y:.17g})): refinement leaves the triangles at input angles "
                      "or segment crossings too small for the bound, where splitting them would not end, and those "
                      "the warnings above name", RefinementWarning, stacklevel=4)
    inputs.warn_duplicates(data.points, res.n_duplicates)
    with_attributes = data.cell_values is not None and not np.isnan(data.cell_values[:, 0]).all()
    regions = res.triangle_region if len(data.regions) or with_attributes else None
    return _finish(options, res.points, res.triangles, res.neighbors, res.bfaces, res.bface_markers,
                   res.point_markers, res.point_attributes, None, regions)


def _finish(options, points, cells, neighbors, bfaces, bface_regions, markers, attrs, used, regions) -> MeshArrays:
    """The finished mesh: -j drops unused vertices (renumbering), -A adds the region
    attribute. used: (n,) bool, a vertex of some cell (None: derived here, for -j)."""
    if options.jettison_unused and used is None:
        used = np.zeros(len(points), dtype=bool)
        used[cells.ravel()] = True
    if options.jettison_unused and not used.all():
        new_number = (np.cumsum(used) - 1).astype(cells.dtype)  # (int32 in triangle_layout)
        points, attrs, markers = points[used], attrs[used], markers[used]
        cells, bfaces = new_number[cells], new_number[bfaces]
    cell_attributes = None
    if options.regional_attributes:
        column = regions if regions is not None else np.zeros(len(cells))
        cell_attributes = column.reshape(-1, 1)
    cell_regions = np.round(regions).astype(np.int64) if regions is not None else None
    return MeshArrays(points, cells, neighbors, bfaces, bface_regions, markers, attrs, cell_regions,
                      cell_attributes)


def triangulate(source, switches: str | Sequence[str] | Options = "", *, size=None, unsuitable=None,
                progress: Callable[[int, float], object] | None = None, **options: Any) -> Grid:
    """Triangulate ``source`` with Triangle-style ``switches``.

    Parameters
    ----------
    source : array_like, dict, Geometry, Grid, str or os.PathLike
        (n, 2) points; a dict with PyPI triangle's keys (``vertices``, ``segments``,
        ``holes``, ``regions``, ...; any other key is an error); a Geometry; a Grid
        (with ``r``); or a path to a Triangle ``.node`` / ``.poly`` file (``x.node`` +
        ``x.ele`` with ``r``). Every source is checked by the same rules
        (:mod:`delmesh.inputs`).
    switches : str, sequence of str or Options, default ""
        e.g. ``"pq30a0.01"`` (a leading ``-`` is optional).
    size : callable or float, optional
        Mesh-size function h(x, y), vectorised (a priori local refinement).
    unsuitable : callable, optional
        Triangle's triunsuitable as a Python callable on arrays (see :func:`run`).
    progress : callable, optional
        ``progress(steiner_points, seconds)``, called every half second while the mesh
        is made (the kernels then run in a worker thread); an exception it raises, such
        as KeyboardInterrupt, stops meshing and reaches the caller.
    **options
        Fields of :class:`~delmesh.Options` by name, overriding the switches
        (``triangulate(pts, jettison_unused=True)``).

    Returns
    -------
    Grid
        The mesh. With ``o2`` it is the same three-node mesh and ``grid.second_order``
        holds its six-node version (points with the edge midpoints appended, (m, 6)
        cells); without ``o2`` that is None.

    Raises
    ------
    InvalidInputError
        Bad input: the message names the table and its first offending row
        (``"regions: region 0 has a non-finite attribute nan"``), the same on every
        entry point.
    DegenerateInputError
        Fewer than three distinct vertices, or all collinear.
    EmptyDomainError
        Carving left no triangle (an outer boundary not closed by segments).
    OptionsError
        Unknown or impossible switches.

    Warns
    -----
    DuplicatePointsWarning
        Exact duplicate vertices were merged into their first occurrence.
    delmesh.mesher.RefinementWarning
        Refinement stopped before meeting its goals (the Steiner limit ``S``, ``-u``
        rounds, or features below double precision, named in the message).
    CompatibilityWarning
        A switch accepted for Triangle's sake that changes nothing (``X i F l``).
    MeshCheckWarning
        With ``C``: a property the switches promise does not hold (the offenders named).

    Examples
    --------
    A quality mesh of the unit square, its outline given as PyPI triangle's dict:

    >>> import delmesh
    >>> square = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]],
    ...           "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    >>> grid = delmesh.triangulate(square, "pq30a0.1")
    >>> grid.points.shape, grid.cells.shape, grid.bfaces.shape
    ((13, 2), (16, 3), (8, 2))
    >>> delmesh.quality_statistics(grid).smallest_angle >= 30
    True

    ``o2`` adds the six-node version of the same mesh:

    >>> delmesh.triangulate(square, "pq30a0.1o2").second_order.cells.shape
    (16, 6)

    Without switches a point set gets its Delaunay triangulation:

    >>> delmesh.triangulate([[0, 0], [1, 0], [0, 1], [1, 1]]).cells.shape
    (2, 3)
    """
    grid, _ = run(source, make_options(switches, **options), size=size, unsuitable=unsuitable, progress=progress)
    return grid
