"""The PSLG stages: constrained Delaunay triangulation, carving, regions, markers.

Python side of kernels/constrain.py, carve.py, refine.py and extract.py: one kernel call
per stage (on small inputs the calls cost as much as the work), with the kernels'
status codes turned into errors and warnings in between: segments out of range,
zero-length and repeated segments dropped (duplicate points merged first), hole and
region points outside the domain or on a segment, nothing left after carving.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError
from .kernels import carve as _carve
from .kernels import constrain as _constrain
from .kernels import extract as _extract
from .kernels.sort import hilbert_levels
from .triangulation import check_triangulable, raise_for_delaunay_status


HELPER_MARKER = -(2**62)  # segment marker of -r scaffolding edges (see mesher.read_mesh_input)


class SegmentWarning(UserWarning):
    """Segments were dropped or merged (zero length, repeated, or through a duplicate point)."""


@dataclass
class PSLG:
    """A planar straight line graph, ready for meshing.

    points (n, 2) float64; point_markers (n,) int64; point_attributes (n, na) float64;
    segments (k, 2) int64; segment_markers (k,) int64; holes (h, 2) float64;
    regions (r, 4) float64 rows [x, y, attribute, max_area] (max_area <= 0: none).
    """

    points: np.ndarray
    point_markers: np.ndarray
    point_attributes: np.ndarray
    segments: np.ndarray
    segment_markers: np.ndarray
    holes: np.ndarray
    regions: np.ndarray
    # For -r: (m, 4) rows [x, y, attribute, max_area] at the centroids of the input
    # mesh's triangles, and the indices of segments that only rebuild that mesh.
    cell_seeds: np.ndarray | None = None
    released_segments: np.ndarray | None = None

    def validate(self) -> None:
        """Check what the kernels do not: hole and region coordinates finite. (Segment
        endpoints are range-checked by constrain.triangulate_pslg.)"""
        for name, arr in (("holes", self.holes), ("regions", self.regions)):
            if arr.size and not np.isfinite(arr[:, :2]).all():
                raise InvalidInputError(f"{name}: non-finite coordinates")


@dataclass
class MeshResult:
    """Extracted mesh of a PSLG run (output numbering: input vertices first, new ones after)."""

    points: np.ndarray  # (N, 2) float64
    triangles: np.ndarray  # (m, 3) int64
    neighbors: np.ndarray  # (m, 3) int64
    triangle_region: np.ndarray  # (m,) float64 regional attribute (0 where no region point reached)
    bfaces: np.ndarray  # (k, 2) int64
    bface_markers: np.ndarray  # (k,) int64
    point_markers: np.ndarray  # (N,) int64
    point_attributes: np.ndarray  # (N, na) float64
    n_duplicates: int
    used: np.ndarray  # (N,) bool: vertex of some triangle
    n_steiner: int = 0  # vertices added by refinement
    steiner_limit_reached: bool = False


def _warn_dropped_segments(drops) -> None:
    """Warn about the segments triangulate_pslg dropped: drops = [zero-length count, first
    such row, repeated count, first such row]."""
    if drops[0]:
        warnings.warn(f"{int(drops[0])} zero-length segment(s) dropped (first: segment {int(drops[1])})",
                      SegmentWarning, stacklevel=5)
    if drops[2]:
        warnings.warn(f"{int(drops[2])} repeated segment(s) dropped (first: segment {int(drops[3])})",
                      SegmentWarning, stacklevel=5)


def _raise_for_carving(code: int, which: int, holes: np.ndarray, regions: np.ndarray) -> None:
    """Turn carve_domain's complaint about hole ``which`` (or region point which - h) into
    an exception."""
    if code == _carve.NOTHING_LEFT:
        raise InvalidInputError(
            "no triangle is left: the exterior (or a hole) reached every triangle, so the "
            "outer boundary is not closed by segments (use -c to keep the convex hull)"
        )
    kind, i = ("hole", which) if which < len(holes) else ("region point", which - len(holes))
    x, y = (holes if kind == "hole" else regions)[i, :2]
    if code in (_carve.OUTSIDE_HULL, _carve.IN_EXTERIOR):
        where = "" if code == _carve.OUTSIDE_HULL else " (in the exterior)"
        raise InvalidInputError(f"{kind} {i} at ({x}, {y}) lies outside the domain{where}")
    if code == _carve.ON_SEGMENT:
        raise InvalidInputError(f"{kind} {i} at ({x}, {y}) lies on a segment; move it inside")
    if code == _carve.ON_A_VERTEX:
        raise InvalidInputError(f"{kind} {i} at ({x}, {y}) lies on a vertex; move it inside")
    raise RuntimeError(f"could not locate {kind} {i}; please report this input as a bug")


@dataclass
class Refinement:
    """What Delaunay refinement should achieve (see kernels/refine.py).

    min_angle degrees (0: no angle bound); max_area (<= 0: none); region_areas: honour
    the regions' maximum areas; max_steiner (< 0: no limit); no_steiner 0/1/2 (-Y/-YY);
    conforming (-D); segment_splitting (-s).
    """

    min_angle: float = 0.0
    max_area: float = -1.0
    region_areas: bool = False
    max_steiner: int = -1
    no_steiner: int = 0
    conforming: bool = False
    segment_splitting: bool = False  # -s: segments need only be Delaunay edges
    size_field: np.ndarray | None = None  # (ny, nx) maximum areas on a regular grid
    size_box: np.ndarray | None = None  # [x0, y0, dx, dy] of that grid


def _mark_hull_segments(tv, tw, mk, n_tri, segs, seg_markers):
    """Give every unconstrained hull edge a new segment id; returns the extended segments."""
    new = _carve.constrain_hull(tv, tw, mk, n_tri, len(segs) + 1)
    if len(new) == 0:
        return segs, seg_markers
    return np.vstack([segs, new]), np.concatenate([seg_markers, np.zeros(len(new), np.int64)])


def _run_with_progress(kernel, progress, args):
    """Run the refinement kernel; with a progress callback, in a worker thread (the kernel
    releases the GIL) while this thread reports the Steiner count every half second and
    turns Ctrl-C into a request the kernel honours. Returns the kernel's result."""
    flags = np.zeros(2, dtype=np.int64)
    if progress is None:
        return kernel(*args, flags)
    import threading

    result = []
    errors = []

    def work():
        try:
            result.append(kernel(*args, flags))
        except BaseException as exc:  # re-raised in the calling thread
            errors.append(exc)

    worker = threading.Thread(target=work, name="delmesh-refine", daemon=True)
    started = time.perf_counter()
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.5)
            if worker.is_alive():
                progress(int(flags[0]), time.perf_counter() - started)
    except KeyboardInterrupt:
        flags[1] = 1
        worker.join()
        raise
    if errors:
        raise errors[0]
    return result[0]


def constrained_delaunay(pslg: PSLG, *, convex_hull: bool = False, ignore_holes: bool = False,
                         refinement: Refinement | None = None, progress=None) -> MeshResult:
    """Constrained Delaunay triangulation of a PSLG, carved, with regions, optionally refined.

    convex_hull (-c): keep every triangle of the convex hull (no exterior removal);
    ignore_holes (-O): do not eat holes; progress: None or a callable
    progress(steiner_points, seconds) called every half second during refinement.
    Raises DegenerateInputError / InvalidInputError (KeyboardInterrupt if interrupted).
    """
    pslg.validate()
    pts = pslg.points
    n = len(pts)
    check_triangulable(pts)
    (order, tv, tw, mk, n_tri, n_duplicates, points_all, n_points, crossing_ids, segs, seg_index, drops,
     delaunay_status, status) = _constrain.triangulate_pslg(pts, hilbert_levels(n),
                                                            np.ascontiguousarray(pslg.segments, dtype=np.int64))
    if status == _constrain.SEGMENT_OUT_OF_RANGE:
        bad = int(drops[0])
        raise InvalidInputError(
            f"segment {bad} has endpoint {pslg.segments[bad].tolist()} out of range 0..{n - 1}")
    raise_for_delaunay_status(delaunay_status, pts)
    if status != _constrain.OK:
        raise RuntimeError(f"segment recovery failed (status {status}); please report this input as a bug")
    _warn_dropped_segments(drops)
    seg_markers = pslg.segment_markers[seg_index]
    if convex_hull:
        # -c: the hull edges become segments (marker 0, so boundary marker 1 below)
        segs, seg_markers = _mark_hull_segments(tv, tw, mk, n_tri, segs, seg_markers)
    # --- carving
    points_xy = points_all[:n_points]
    state, region_attr, region_area, code, which = _carve.carve_domain(
        points_xy, tv, tw, mk, n_tri, np.ascontiguousarray(pslg.holes, dtype=np.float64),
        np.ascontiguousarray(pslg.regions, dtype=np.float64), convex_hull, ignore_holes)
    if code != _carve.IN_DOMAIN:
        _raise_for_carving(code, which, pslg.holes, pslg.regions)
    if pslg.cell_seeds is not None and len(pslg.cell_seeds):
        # -r: the input mesh's triangles, reproduced exactly because all their edges were
        # inserted as segments; each gets its attribute and area bound from its centroid
        cs = pslg.cell_seeds
        tris = _carve.locate_seeds(points_xy, tv, tw, n_tri, np.ascontiguousarray(cs[:, :2]))
        ok = tris >= 0
        region_attr[tris[ok]] = np.nan_to_num(cs[ok, 2])
        region_area[tris[ok]] = np.where(cs[ok, 3] > 0, cs[ok, 3], -1.0)
        # what no input triangle covers (the input mesh's holes) is not part of the domain
        covered = np.zeros(n_tri, dtype=bool)
        covered[tris[ok]] = True
        state[(state == _carve.ALIVE) & ~covered] = _carve.HOLE
    if pslg.released_segments is not None and len(pslg.released_segments):
        # the input mesh's interior edges were constraints only to rebuild it: free them
        used = mk[: 3 * n_tri]  # (beyond n_tri the arrays are uninitialised)
        released = np.zeros(int(used.max()) + 1, dtype=bool)
        kept = np.searchsorted(seg_index, pslg.released_segments)
        kept = kept[(kept < len(seg_index)) & (seg_index[np.minimum(kept, len(seg_index) - 1)] == pslg.released_segments)]
        released[kept + 1] = True
        used[released[used]] = 0
    # vertex attributes in internal numbering (crossing vertices interpolate along the segment)
    n_attrs = pslg.point_attributes.shape[1]
    attrs_int = np.zeros((len(points_all), n_attrs))
    if n_attrs:
        attrs_int[:n] = pslg.point_attributes[order]
    if n_points > n and attrs_int.shape[1]:
        seg_rows = seg_index[crossing_ids[:, 0] - 1]
        a_orig, b_orig = pslg.segments[seg_rows, 0], pslg.segments[seg_rows, 1]
        pa, pb, pc = pts[a_orig], pts[b_orig], points_all[n:n_points]
        t = np.linalg.norm(pc - pa, axis=1) / np.maximum(np.linalg.norm(pb - pa, axis=1), 1e-300)
        attrs_int[n:n_points] = (1 - t)[:, None] * pslg.point_attributes[a_orig] + t[:, None] * pslg.point_attributes[b_orig]
    n_steiner = 0
    refine_status = 0
    if refinement is not None:
        from .kernels import refine as _refine

        (points_all, attrs_int, n_points, tv, tw, mk, n_tri, live, region_attr, region_area,
         n_steiner, refine_status, demand) = _run_with_progress(_refine.refine_carved, progress, (
            points_all, attrs_int, n_points, n, tv, tw, mk, n_tri, state, region_attr, region_area,
            np.ascontiguousarray(segs, dtype=np.int64), float(refinement.min_angle),
            float(refinement.max_area), bool(refinement.region_areas), int(refinement.max_steiner),
            int(refinement.no_steiner),
            1 if refinement.conforming else (2 if refinement.segment_splitting else 0),
            refinement.size_field if refinement.size_field is not None else np.zeros((0, 0)),
            refinement.size_box if refinement.size_box is not None else np.zeros(4),
        ))
        if refine_status == _refine.TOO_MANY_TRIANGLES:
            raise InvalidInputError(
                f"the area bounds ask for about {demand:.3g} triangles, more than delmesh's "
                f"mesh arrays can index ({_refine.MAX_TRIANGLES:.3g}): use a larger maximum area")
        if refine_status == _refine.INTERRUPTED:
            raise KeyboardInterrupt
        region_attr = region_attr[:n_tri]
        state = live[:n_tri]  # 1 = _carve.ALIVE
        if refine_status == _refine.STOPPED:
            raise RuntimeError("refinement exceeded its safety budget of Steiner points; please report this input")
    # --- extraction
    (triangles, neighbors, out_region, bfaces, bface_markers, used, out_points, markers,
     attrs) = _extract.extract_mesh(tv, tw, mk, n_tri, state == _carve.ALIVE, order, n_points, region_attr,
                                    seg_markers, pts, pslg.point_markers, points_all, attrs_int)
    if pslg.released_segments is not None:  # -r: the input mesh's interior edges were only scaffolding
        helper = bface_markers == HELPER_MARKER
        bfaces, bface_markers = bfaces[~helper], bface_markers[~helper]
        markers[markers == HELPER_MARKER] = 0
    return MeshResult(
        points=out_points,
        triangles=triangles,
        neighbors=neighbors,
        triangle_region=out_region,
        bfaces=bfaces,
        bface_markers=bface_markers,
        point_markers=markers,
        point_attributes=attrs,
        n_duplicates=int(n_duplicates),
        used=used,
        n_steiner=int(n_steiner),
        steiner_limit_reached=refine_status == 1,
    )
