"""The PSLG stages: constrained Delaunay triangulation, carving, regions, markers.

Python side of kernels/pipeline.py, which runs the stage kernels (constrain.py,
carve.py, refine.py, extract.py) in one call: on small inputs the calls into compiled
code, and numpy steps between them, cost as much as the work. Here the kernel's status
record goes to the input layer (inputs.py), which turns it into errors and warnings:
zero-length and repeated segments dropped (duplicate points merged first), hole and
region points outside the domain or on a segment, nothing left after carving,
refinement stopped.
"""
from __future__ import annotations

import os
import time
from typing import NamedTuple

import numpy as np

from .inputs import HELPER_MARKER, PSLG, check_triangulable, raise_for_pipeline, warn_dropped_segments
from .kernels import extract as _extract
from .kernels import pipeline as _pipeline
from .kernels import refine as _refine


class MeshResult(NamedTuple):
    """Extracted mesh of a PSLG run (output numbering: input vertices first, new ones after).
    (A NamedTuple: built once per run, and cheaper to build than a dataclass.)"""

    points: np.ndarray  # (N, 2) float64
    triangles: np.ndarray  # (m, 3) int64
    neighbors: np.ndarray  # (m, 3) int64
    triangle_region: np.ndarray  # (m,) float64 regional attribute (0 where no region point reached)
    bfaces: np.ndarray  # (k, 2) int64
    bface_markers: np.ndarray  # (k,) int64
    point_markers: np.ndarray  # (N,) int64
    point_attributes: np.ndarray  # (N, na) float64
    n_duplicates: int
    n_steiner: int = 0  # vertices added by refinement
    steiner_limit_reached: bool = False
    precision_limited: int = 0  # Steiner points refused: the feature is below double precision
    precision_limit_at: tuple[float, float] | None = None  # where the first of them was
    cascade_stops: int = 0  # bad triangles left: splitting them could only continue a cascade
    cascade_stop_at: tuple[float, float] | None = None  # a vertex of the first of them
    below_bound: int = 0  # triangles left below the angle bound, for any of the reasons above or small input angles
    below_bound_at: tuple[float, float] | None = None  # a vertex of the first of them


class Refinement(NamedTuple):
    """What Delaunay refinement should achieve (see kernels/refine.py).

    min_angle degrees (0: no angle bound); max_area (<= 0: none); region_areas: honour
    the regions' maximum areas; max_steiner (< 0: no limit); no_steiner 0/1/2 (-Y/-YY);
    conforming (-D); segment_splitting (-s). (A NamedTuple: built on every run, and
    cheaper to build than a frozen dataclass.)
    """

    min_angle: float = 0.0
    max_area: float = -1.0
    region_areas: bool = False
    max_steiner: int = -1
    no_steiner: int = 0
    conforming: bool = False
    segment_splitting: bool = False  # -s: segments need only be Delaunay edges
    size_field: np.ndarray | None = None  # (ny, nx) mesh sizes h on a regular grid
    size_box: np.ndarray | None = None  # [x0, y0, dx, dy] of that grid


_QUIET_FLAGS = np.zeros(2, dtype=np.int64)


class IdentityCache:
    """Values derived from immutable objects (Options, Refinement goals), kept per object
    by identity (hashing an Options by value costs about what deriving from it does);
    at most ``limit`` of them, and the objects stay alive while kept."""

    def __init__(self, limit: int = 256) -> None:
        self._entries: dict[int, tuple] = {}
        self._limit = limit

    def get(self, obj, make):
        """make(obj), computed once per object."""
        known = self._entries.get(id(obj))
        if known is not None and known[0] is obj:
            return known[1]
        if len(self._entries) > self._limit:
            self._entries.clear()
        value = make(obj)
        self._entries[id(obj)] = (obj, value)
        return value


def _goal_arguments(refinement: Refinement | None) -> tuple:
    """mesh_pslg's arguments refine_wanted ... size_box for these goals, with the types
    of its one compiled signature. (Kept per Refinement object, which mesher keeps per
    Options, so that small inputs do not convert them again: docs/design-notes.md.
    Not with a size field: those are made per run, and each holds its sampled field.)"""
    if refinement is not None and refinement.size_field is not None:
        return _goal_tuple(refinement)
    return _GOAL_ARGUMENTS.get(refinement, _goal_tuple)


def _goal_tuple(refinement: Refinement | None) -> tuple:
    r = refinement if refinement is not None else _NO_REFINEMENT
    return (refinement is not None, float(r.min_angle), float(r.max_area), bool(r.region_areas),
            int(r.max_steiner), int(r.no_steiner), 1 if r.conforming else (2 if r.segment_splitting else 0),
            r.size_field if r.size_field is not None else _NO_FIELD,
            r.size_box if r.size_box is not None else _NO_BOX)


_GOAL_ARGUMENTS = IdentityCache()


def _run_with_progress(kernel, progress, args):
    """Run the pipeline kernel (it takes a flags array last) in a worker thread (the
    kernel releases the GIL) while this thread reports the Steiner count every half
    second and turns Ctrl-C into a request the kernel honours (during refinement).
    Returns the kernel's result."""
    flags = np.zeros(2, dtype=np.int64)
    import threading

    result = []
    errors = []

    def work():
        try:
            result.append(kernel(*args, flags))
        except BaseException as exc:  # re-raised in the calling thread
            errors.append(exc)

    worker = threading.Thread(target=work, name="delmesh-mesh", daemon=True)
    started = time.perf_counter()
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.5)
            if worker.is_alive():
                progress(int(flags[0]), time.perf_counter() - started)
    except BaseException:  # Ctrl-C, or the callback raised: the kernel is asked to stop first
        flags[1] = 1
        worker.join()
        raise
    if errors:
        raise errors[0]
    return result[0]


def constrained_delaunay(pslg: PSLG, *, convex_hull: bool = False, ignore_holes: bool = False,
                         refinement: Refinement | None = None, progress=None,
                         triangle_layout: bool = False) -> MeshResult:
    """Constrained Delaunay triangulation of a PSLG, carved, with regions, optionally refined.

    convex_hull (-c): keep every triangle of the convex hull (no exterior removal);
    ignore_holes (-O): do not eat holes; progress: None or a callable
    progress(steiner_points, seconds) called every half second while the kernel runs
    (then in a worker thread, refinement or not); triangle_layout: the index and marker
    results as PyPI triangle returns them, int32 and bfaces with the domain on their
    right (else int64, domain on the left).
    Raises DegenerateInputError / InvalidInputError (KeyboardInterrupt if interrupted).
    """
    pts = pslg.points
    n = len(pts)
    if n < 3:
        check_triangulable(pts)  # raises
    cell_triangles = pslg.cell_triangles if pslg.cell_triangles is not None else _NO_TRIANGLES
    cell_values = pslg.cell_values if pslg.cell_values is not None else _NO_VALUES
    released = pslg.released_segments if pslg.released_segments is not None else _NO_ROWS
    # (the PSLG's arrays have exact dtypes and C layout, see PSLG: any other combination
    # would compile the kernel again)
    args = (pts, pslg.segments, pslg.segment_markers, pslg.point_markers, pslg.point_attributes, pslg.holes,
            pslg.regions, bool(convex_hull), bool(ignore_holes), cell_triangles, cell_values, released) + _goal_arguments(refinement) + (
                _extract.INDEX_INT32 if triangle_layout else _extract.INDEX_INT64, bool(triangle_layout),
                validation_enabled())
    if progress is None:
        # (nobody reads the count, and only a worker is ever asked to stop: the runs
        # without a callback share one flags array)
        result = _pipeline.mesh_pslg(*args, _QUIET_FLAGS)
    else:
        result = _run_with_progress(_pipeline.mesh_pslg, progress, args)
    info, demand, limit_xy, triangles, neighbors, out_region, bfaces, bface_markers, out_points, markers, attrs = result
    info = info.tolist()  # (Python ints: cheaper to read one by one)
    stage = info[_pipeline.INFO_STAGE]
    # the segments dropped are known once segment recovery ran: say so even if a later
    # stage fails (the warning may explain the failure)
    if stage in _AFTER_RECOVERY and (info[_pipeline.INFO_ZERO_SEGMENTS] or info[_pipeline.INFO_REPEATED_SEGMENTS]):
        warn_dropped_segments(*info[_pipeline.INFO_ZERO_SEGMENTS:_pipeline.INFO_FIRST_REPEATED + 1])
    if stage != _pipeline.FINISHED:
        raise_for_pipeline(info, demand, pslg)
    if released is not _NO_ROWS:  # -r: the input mesh's interior edges were only scaffolding
        helper = bface_markers == HELPER_MARKER
        bfaces, bface_markers = bfaces[~helper], bface_markers[~helper]
        markers[markers == HELPER_MARKER] = 0
    return MeshResult(out_points, triangles, neighbors, out_region, bfaces, bface_markers, markers, attrs,
                      info[_pipeline.INFO_DUPLICATES], info[_pipeline.INFO_STEINER],
                      info[_pipeline.INFO_REFINE_STATUS] == _refine.STEINER_LIMIT,
                      info[_pipeline.INFO_PRECISION_LIMITED],
                      (float(limit_xy[0]), float(limit_xy[1])) if info[_pipeline.INFO_PRECISION_LIMITED] else None,
                      info[_pipeline.INFO_RELAXED],
                      (float(limit_xy[2]), float(limit_xy[3])) if info[_pipeline.INFO_RELAXED] else None,
                      info[_pipeline.INFO_BELOW_BOUND],
                      (float(limit_xy[4]), float(limit_xy[5])) if info[_pipeline.INFO_BELOW_BOUND] else None)


_AFTER_RECOVERY = (_pipeline.FINISHED, _pipeline.STAGE_CARVING, _pipeline.STAGE_REFINEMENT, _pipeline.STAGE_CHECK)

# what mesh_pslg gets for an absent argument (shared: the kernel does not write them)
_NO_REFINEMENT = Refinement()
_NO_TRIANGLES = np.zeros((0, 3), dtype=np.int64)
_NO_VALUES = np.zeros((0, 2))
_NO_ROWS = np.zeros(0, dtype=np.int64)
_NO_FIELD = np.zeros((0, 0))
_NO_BOX = np.zeros(4)


def validation_enabled() -> bool:
    """True if the environment variable DELMESH_VALIDATE is set to something other than
    "" or "0": then the pipeline checks the mesh's structure after every stage, not only
    the finished mesh (kernels/integrity.py; the tests run with it set)."""
    return os.environ.get("DELMESH_VALIDATE", "0") not in ("", "0")
