"""The pipelines: for a PSLG, CDT, carving, refinement, extraction (mesh_pslg); for a
point set, Delaunay triangulation and extraction (mesh_points).

mesh_pslg is plain Python that runs three kernels, one per part of the pipeline:
everything up to refinement (_constrained_and_carved: constrain.triangulate_pslg,
carve.carve_domain, ...), refinement (refine.refine_carved) and extraction with the
final check (_extracted_and_checked), and returns only what the Grid needs, with one
status record for the Python side (pslg.constrained_delaunay) to turn into errors and
warnings. numba links every callee's code into its caller and optimises the whole
again, so one kernel for all of it would compile refinement twice; one kernel per stage
would cross into compiled code ten times per run, which small inputs feel
(docs/design-notes.md). mesh_points, the point-set path, is one kernel: it is small.
"""
import numpy as np

from ._config import kernel
from .carve import ALIVE, HOLE, IN_DOMAIN, carve_domain, constrain_hull
from .constrain import OK, build_vertex_edge, find_edge, triangulate_pslg
from .delaunay import triangulate_in_hilbert_order
from .extract import (duplicates_in_caller_order, extract_mesh, hull_in_caller_order, number_kept_triangles,
                      segment_vertex_markers, triangles_and_neighbors)
from .inputs import INPUT_OK, input_status
from .integrity import OK as OK_CHECK
from .integrity import LOST_INPUT_TRIANGLE, check_halfedges, check_output
from .refine import DONE, STEINER_LIMIT, refine_carved
from .sort import hilbert_levels
from .trimesh import prev_edge, triangle_of

# Which stage stopped the run (INFO_STAGE); the detail is in the other info fields.
FINISHED = 0
STAGE_SEGMENTS = 1  # segment range check or recovery failed (INFO_SEGMENT_STATUS, INFO_WHICH: row)
STAGE_DELAUNAY = 2  # the points cannot be triangulated (INFO_DELAUNAY_STATUS)
STAGE_CARVING = 3  # a hole or region point is misplaced, or nothing is left (INFO_CODE, INFO_WHICH)
STAGE_REFINEMENT = 4  # refinement stopped (INFO_REFINE_STATUS; INFO_DEMAND in demand)
STAGE_INPUT = 5  # input_status is not INPUT_OK (INFO_CODE): non-finite, or beyond the exact range
STAGE_CHECK = 6  # an integrity check failed (a bug): after stage INFO_CHECKED_AFTER, INFO_CODE, INFO_WHICH
STAGE_EXTRACTION = 7  # (INFO_CHECKED_AFTER only) the finished mesh

# Layout of the (N_INFO,) int64 info record.
INFO_STAGE = 0
INFO_SEGMENT_STATUS = 1
INFO_DELAUNAY_STATUS = 2
INFO_CODE = 3  # carving's code (or input_status's, STAGE_INPUT)
INFO_WHICH = 4  # the offending segment row; hole, or n_holes + region index (carving)
INFO_DUPLICATES = 5  # duplicate points merged
INFO_ZERO_SEGMENTS = 6  # zero-length segments dropped, and the first one's row
INFO_FIRST_ZERO = 7
INFO_REPEATED_SEGMENTS = 8  # repeated segments dropped, and the first one's row
INFO_FIRST_REPEATED = 9
INFO_STEINER = 10  # vertices added by refinement
INFO_REFINE_STATUS = 11  # refine's status (DONE, STEINER_LIMIT, ...)
INFO_PRECISION_LIMITED = 12  # Steiner points refused at the precision limit (at limit_xy)
INFO_CHECKED_AFTER = 13  # STAGE_CHECK: the stage after which the check failed
INFO_RELAXED = 14  # bad triangles left where splitting them could only continue a cascade (at limit_xy[2:])
INFO_BELOW_BOUND = 15  # triangles left below the angle bound, for whatever reason (at limit_xy[4:])
N_INFO = 16


def mesh_pslg(points, segments, segment_markers, point_markers, point_attributes, holes, regions,
              keep_hull, ignore_holes, cell_triangles, cell_values, released_segments, refine_wanted, min_angle, max_area,
              use_local_area, max_steiner, no_steiner, conforming, size_field, size_box, index_prototype,
              domain_on_right, validate, progress):
    """Constrained Delaunay triangulation of a PSLG, carved, optionally refined, extracted.

    points (n, 2) float64 (n >= 3), holes (h, 2) and regions (r, 4) float64 (see
    carve_domain), all checked here (finite, magnitudes: inputs.input_status,
    STAGE_INPUT); segments (k, 2) int64 or int32 caller's vertex numbers (range-checked
    here) with markers (k,) int64 or int32; point_markers (n,) int64 or int32 (int32: PyPI
    triangle's arrays, taken as they are); point_attributes (n, na) float64; keep_hull
    (-c: the hull edges become segments, marker 0), ignore_holes (-O); for -r,
    cell_triangles (m, 3) int64 the input mesh's triangles (caller's vertex numbers; what
    none covers is a hole) with cell_values (m, 2) float64 rows [attribute (NaN: none),
    max_area (<= 0: none)] (see _apply_input_triangles), and released_segments (q,) int64
    the segment rows that are constraints only to rebuild that mesh (freed before
    refinement); refine_wanted and the goals min_angle ... size_box, progress as in
    refine.refine_carved; index_prototype (0,) int64 or int32 and domain_on_right as in
    extract.extract_mesh (the results' index dtype and segment orientation); validate:
    check the half-edge structure after every stage (integrity.check_halfedges; the
    finished mesh is always checked, integrity.check_output), STAGE_CHECK if one fails.

    Returns (info (N_INFO,) int64 (INFO_* fields; INFO_STAGE FINISHED, or the stage that
    stopped), demand (float: triangles the area bounds ask for), limit_xy (6,) float64
    (where refinement first met the precision limit, see INFO_PRECISION_LIMITED, where
    it first left a triangle that could only continue a cascade, INFO_RELAXED, and a
    vertex of the first triangle left below the angle bound, INFO_BELOW_BOUND; else NaN), then extract_mesh's
    results: triangles (m, 3), neighbors (m, 3), region attribute per triangle (m,)
    float64, bfaces (b, 2), bface markers (b,), points (N, 2), point
    markers (N,), point attributes (N, na)), all empty if a stage stopped.
    """
    segments = np.asarray(segments, dtype=np.int64)
    segment_markers = np.asarray(segment_markers, dtype=np.int64)
    point_markers = np.asarray(point_markers, dtype=np.int64)
    na = point_attributes.shape[1]
    info = np.zeros(N_INFO, dtype=np.int64)
    (order, tv, tw, mk, n_tri, points_all, n_points, state, region_attr, region_area, seg_markers,
     attrs, early_markers) = _constrained_and_carved(points, segments, segment_markers, point_attributes, holes, regions, keep_hull,
                                      ignore_holes, cell_triangles, cell_values, released_segments, validate, info)
    if info[INFO_STAGE] != FINISHED:
        return (info, 0.0, np.full(6, np.nan)) + _nothing(na, index_prototype)
    demand = 0.0
    limit_xy = np.full(6, np.nan)
    n_before = n_points  # the corners: input vertices and segment crossings
    if refine_wanted:
        (points_all, attrs, n_points, tv, tw, mk, n_tri, live, region_attr, region_area, n_steiner,
         refine_status, n_limited, limited_at, n_relaxed, relaxed_at, demand, n_below, below_at) = refine_carved(
            points_all, attrs, n_points, tv, tw, mk, n_tri, state, region_attr, region_area,
            min_angle, max_area, use_local_area, max_steiner, no_steiner, conforming, size_field, size_box,
            progress)
        info[INFO_STEINER] = n_steiner
        info[INFO_REFINE_STATUS] = refine_status
        info[INFO_PRECISION_LIMITED] = n_limited
        if n_limited:
            limit_xy[0] = points_all[limited_at, 0]
            limit_xy[1] = points_all[limited_at, 1]
        info[INFO_RELAXED] = n_relaxed
        if n_relaxed:
            limit_xy[2] = points_all[relaxed_at, 0]
            limit_xy[3] = points_all[relaxed_at, 1]
        info[INFO_BELOW_BOUND] = n_below
        if n_below:
            limit_xy[4] = points_all[below_at, 0]
            limit_xy[5] = points_all[below_at, 1]
        if refine_status != DONE and refine_status != STEINER_LIMIT:  # the limit: only a warning
            info[INFO_STAGE] = STAGE_REFINEMENT
            return (info, demand, limit_xy) + _nothing(na, index_prototype)
        keep = _alive(live, n_tri)  # (refine's LIVE is carving's ALIVE)
        if validate and _failed_check(info, STAGE_REFINEMENT, check_halfedges(points_all, n_points, tv, tw, mk,
                                                                              n_tri, keep, n_before)):
            return (info, demand, limit_xy) + _nothing(na, index_prototype)
    else:
        keep = _alive(state, n_tri)
    mesh = _extracted_and_checked(tv, tw, mk, n_tri, keep, order, n_points, region_attr, seg_markers, points,
                                  point_markers, points_all, attrs, index_prototype, domain_on_right, early_markers,
                                  info)
    if info[INFO_STAGE] != FINISHED:
        return (info, demand, limit_xy) + _nothing(na, index_prototype)
    return (info, demand, limit_xy) + mesh


@kernel
def _extracted_and_checked(tv, tw, mk, n_tri, keep, order, n_points, region_attr, seg_markers, points,
                           point_markers, points_all, attrs, index_prototype, domain_on_right, early_markers, info):
    """extract.extract_mesh's results, checked (integrity.check_output, folds included;
    a failure is recorded in info as STAGE_CHECK after STAGE_EXTRACTION)."""
    mesh = extract_mesh(tv, tw, mk, n_tri, keep, order, n_points, region_attr, seg_markers, points,
                        point_markers, points_all, attrs, index_prototype, domain_on_right, early_markers)
    _failed_check(info, STAGE_EXTRACTION, check_output(mesh[5], mesh[0], mesh[1], True))
    return mesh


@kernel
def _constrained_and_carved(points, segments, segment_markers, point_attributes, holes, regions, keep_hull,
                            ignore_holes, cell_triangles, cell_values, released_segments, validate, info):
    """mesh_pslg's stages up to refinement in one kernel: input checks, the constrained
    Delaunay triangulation (triangulate_pslg; no snapping for -r rebuilds), the hull
    kept as segments for -c, carving, -r's input triangles and released segments, and
    the vertex attributes in internal numbering; the half-edges checked after the
    segments and after carving when validating. Fills info (INFO_STAGE FINISHED unless
    a stage stopped) and returns (order, tri_vertex, twin, edge_mark, n_tri, points
    (cap, 2), n_points, carving's states (n_tri,) int64, region attributes and area
    bounds (n_tri,) float64, segment markers per segment id - 1 (int64), vertex
    attributes (cap, na) float64, the vertex markers the segments give (n_points,)
    int64, extract.segment_vertex_markers); all empty when a stage stopped."""
    n = points.shape[0]
    no_int = np.zeros(0, dtype=np.int64)
    no_half = np.zeros(0, dtype=np.int32)
    no_float = np.zeros(0)
    stopped = (no_int, no_half, no_half, no_half, 0, np.zeros((0, 2)), 0, no_int, no_float, no_float, no_int,
               np.zeros((0, point_attributes.shape[1])), no_int)
    status = input_status(points, holes, regions)
    if status != INPUT_OK:
        info[INFO_STAGE] = STAGE_INPUT
        info[INFO_CODE] = status
        return stopped
    (order, tv, tw, mk, n_tri, n_duplicates, points_all, n_points, crossing_ids, segs, seg_index, drops,
     delaunay_status, segment_status) = triangulate_pslg(points, hilbert_levels(n), segments,
                                                           cell_triangles.shape[0] == 0)
    info[INFO_SEGMENT_STATUS] = segment_status
    info[INFO_DELAUNAY_STATUS] = delaunay_status
    info[INFO_DUPLICATES] = n_duplicates
    info[INFO_ZERO_SEGMENTS] = drops[0]
    info[INFO_FIRST_ZERO] = drops[1]
    info[INFO_REPEATED_SEGMENTS] = drops[2]
    info[INFO_FIRST_REPEATED] = drops[3]
    if segment_status != OK:
        info[INFO_STAGE] = STAGE_SEGMENTS
        info[INFO_WHICH] = drops[0]
        return stopped
    if delaunay_status != 0:
        info[INFO_STAGE] = STAGE_DELAUNAY
        return stopped
    if validate and _failed_check(info, STAGE_SEGMENTS, check_halfedges(points_all, n_points, tv, tw, mk, n_tri,
                                                                         np.zeros(0, dtype=np.bool_), n_points)):
        return stopped
    seg_markers = np.empty(segs.shape[0], dtype=np.int64)
    for i in range(segs.shape[0]):
        seg_markers[i] = segment_markers[seg_index[i]]
    if keep_hull:
        hull = constrain_hull(tv, tw, mk, n_tri, segs.shape[0] + 1)
        seg_markers = np.concatenate((seg_markers, np.zeros(hull.shape[0], dtype=np.int64)))
    points_xy = points_all[:n_points]
    state, region_attr, region_area, code, which = carve_domain(
        points_xy, tv, tw, mk, n_tri, holes, regions, keep_hull, ignore_holes)
    if code != IN_DOMAIN:
        info[INFO_STAGE] = STAGE_CARVING
        info[INFO_CODE] = code
        info[INFO_WHICH] = which
        return stopped
    if cell_triangles.shape[0]:
        lost = _apply_input_triangles(tv, tw, n_tri, order, n_points, cell_triangles, cell_values, state,
                                      region_attr, region_area)
        if lost >= 0:
            _failed_check(info, STAGE_CARVING, (LOST_INPUT_TRIANGLE, lost))
            return stopped
    if released_segments.shape[0]:
        _release_segments(mk, n_tri, seg_index, released_segments)
    if validate and _failed_check(info, STAGE_CARVING, check_halfedges(points_xy, n_points, tv, tw, mk, n_tri,
                                                                       _alive(state, n_tri), n_points)):
        return stopped
    attrs = _internal_attributes(points, point_attributes, segments, order, points_all, n_points, crossing_ids,
                                 seg_index)
    # Triangle marks vertices as it inserts the segments: before carving and refinement
    early_markers = segment_vertex_markers(tv, tw, mk, n_tri, n_points, seg_markers, _alive(state, n_tri))
    return (order, tv, tw, mk, n_tri, points_all, n_points, state, region_attr, region_area, seg_markers, attrs,
            early_markers)


@kernel
def _failed_check(info, stage, check):
    """Record a failed integrity check (code, where) after ``stage`` in info; True if it failed."""
    code, where = check
    if code == OK_CHECK:
        return False
    info[INFO_STAGE] = STAGE_CHECK
    info[INFO_CHECKED_AFTER] = stage
    info[INFO_CODE] = code
    info[INFO_WHICH] = where
    return True


@kernel
def _alive(states, n_tri):
    """(n_tri,) bool: which of the first n_tri triangle states are ALIVE (int8 or int64)."""
    keep = np.empty(n_tri, dtype=np.bool_)
    for t in range(n_tri):
        keep[t] = states[t] == ALIVE
    return keep


@kernel
def _internal_attributes(points, point_attributes, segments, order, points_all, n_points, crossing_ids, seg_index):
    """(len(points_all), na) float64 vertex attributes in internal numbering (order: the
    caller's number of each); a vertex where segments cross interpolates along the first
    of its two segments (crossing_ids and seg_index as triangulate_pslg returns them)."""
    n = points.shape[0]
    na = point_attributes.shape[1]
    attrs = np.zeros((points_all.shape[0], na))
    if na:
        for i in range(n):
            attrs[i] = point_attributes[order[i]]
        for c in range(n_points - n):
            row = seg_index[crossing_ids[c, 0] - 1]
            a = segments[row, 0]
            b = segments[row, 1]
            length = np.sqrt((points[b, 0] - points[a, 0]) ** 2 + (points[b, 1] - points[a, 1]) ** 2)
            s = np.sqrt((points_all[n + c, 0] - points[a, 0]) ** 2 + (points_all[n + c, 1] - points[a, 1]) ** 2)
            s /= max(length, 1e-300)
            attrs[n + c] = (1.0 - s) * point_attributes[a] + s * point_attributes[b]
    return attrs


def _nothing(na, index_prototype):
    """extract_mesh's results for no mesh (a stage stopped)."""
    empty3 = np.zeros((0, 3), dtype=index_prototype.dtype)
    empty2 = np.zeros((0, 2), dtype=index_prototype.dtype)
    empty = np.zeros(0, dtype=index_prototype.dtype)
    return (empty3, empty3, np.zeros(0), empty2, empty, np.zeros((0, 2)), empty,
            np.zeros((0, na)))


@kernel
def _apply_input_triangles(tv, tw, n_tri, order, n_points, cell_triangles, cell_values, state, region_attr,
                           region_area):
    """-r: each input triangle (cell_triangles (m, 3) int64, the caller's vertex numbers)
    is reproduced exactly, as all its edges are segments, and found by its vertices (not
    by a point inside it: a sliver's rounded centroid can lie in its neighbour); it gets
    its row [attribute (NaN: none), max_area (<= 0: none)] of cell_values (m, 2). What
    no input triangle covers (the input mesh's holes) is carved away. order (n,) maps
    internal vertex numbers to the caller's. Returns -1, or the first input triangle not
    found (a vertex merged as a duplicate): the caller stops rather than carve it away."""
    internal = np.full(order.shape[0], -1, dtype=np.int64)
    for i in range(order.shape[0]):
        internal[order[i]] = i
    vertex_edge = build_vertex_edge(tv, n_tri, n_points)
    covered = np.zeros(n_tri, dtype=np.bool_)
    for i in range(cell_triangles.shape[0]):
        a = internal[cell_triangles[i, 0]]
        b = internal[cell_triangles[i, 1]]
        c = internal[cell_triangles[i, 2]]
        e = find_edge(tv, tw, vertex_edge, a, b) if a >= 0 and b >= 0 else -1
        if e < 0 or tv[prev_edge(e)] != c or covered[triangle_of(e)]:
            return i
        t = triangle_of(e)
        attribute = cell_values[i, 0]  # (as np.nan_to_num: NaN, no attribute, is 0)
        if np.isnan(attribute):
            attribute = 0.0
        elif np.isinf(attribute):
            attribute = np.finfo(np.float64).max if attribute > 0 else -np.finfo(np.float64).max
        region_attr[t] = attribute
        region_area[t] = cell_values[i, 1] if cell_values[i, 1] > 0.0 else -1.0
        covered[t] = True
    for t in range(n_tri):
        if state[t] == ALIVE and not covered[t]:
            state[t] = HOLE
    return -1


@kernel
def _release_segments(edge_mark, n_tri, seg_index, released_segments):
    """-r: unmark the edges of the given input segment rows (constraints only to rebuild
    the input mesh). seg_index (s,) increasing: the input row of segment id i + 1."""
    top = 0
    for e in range(3 * n_tri):
        top = max(top, edge_mark[e])
    released = np.zeros(top + 1, dtype=np.bool_)
    for row in released_segments:
        j = np.searchsorted(seg_index, row)
        if j < seg_index.shape[0] and seg_index[j] == row and j + 1 <= top:
            released[j + 1] = True
    for e in range(3 * n_tri):
        if edge_mark[e] > 0 and released[edge_mark[e]]:
            edge_mark[e] = 0


@kernel
def mesh_points(points, levels, point_markers, validate):
    """Delaunay triangulation of (n, 2) float64 points (finite, n >= 3, in the exact
    range), sorted along the Hilbert curve ``levels`` deep, with Triangle's boundary
    markers: point_markers (n,) int64, a hull vertex with marker 0 gets 1. validate:
    check the half-edge structure too (the triangles are always checked; see
    integrity.py).

    Returns (status (triangulate_sorted's: 0, or 1 if fewer than three distinct points
    or all collinear, 2 if point location failed; CHECK_FAILED if an integrity check
    failed), triangles (m, 3) int64, neighbors (m, 3) int64, hull faces (h, 2) int64
    counterclockwise from the smallest hull vertex, markers (n,) int64, duplicate_of
    (n,) int64 (the point each exact duplicate repeats, else -1), the number of
    duplicates, and the failed check's (code, where) or (0, -1)), in the caller's
    numbering. One call instead of five: on small inputs the calls cost more than the
    work.
    """
    n = points.shape[0]
    order, sorted_points, tv, tw, mk, n_tri, dup_internal, status = triangulate_in_hilbert_order(points, levels)
    markers = point_markers.copy()
    empty = np.zeros((0, 3), dtype=np.int64)
    if status != 0:
        return (status, empty, empty, np.zeros((0, 2), dtype=np.int64), markers,
                np.full(n, -1, dtype=np.int64), 0, OK_CHECK, -1)
    if validate:
        code, where = check_halfedges(sorted_points, n, tv, tw, mk, n_tri, np.zeros(0, dtype=np.bool_), n)
        if code != OK_CHECK:
            return (CHECK_FAILED, empty, empty, np.zeros((0, 2), dtype=np.int64), markers,
                    np.full(n, -1, dtype=np.int64), 0, code, where)
    duplicate_of, n_duplicates = duplicates_in_caller_order(order, dup_internal)
    new_id, m = number_kept_triangles(tv, n_tri, np.ones(n_tri, dtype=np.bool_))
    triangles, neighbors = triangles_and_neighbors(tv, tw, new_id, m, order, np.empty(0, dtype=np.int64))
    code, where = check_output(points, triangles, neighbors, validate)
    if code != OK_CHECK:
        return (CHECK_FAILED, empty, empty, np.zeros((0, 2), dtype=np.int64), markers,
                np.full(n, -1, dtype=np.int64), 0, code, where)
    hull = hull_in_caller_order(tv, tw, n_tri, order)
    h = hull.shape[0]
    bfaces = np.empty((h, 2), dtype=np.int64)
    for i in range(h):
        bfaces[i, 0] = hull[i]
        bfaces[i, 1] = hull[(i + 1) % h]
        if markers[hull[i]] == 0:
            markers[hull[i]] = 1
    return status, triangles, neighbors, bfaces, markers, duplicate_of, n_duplicates, OK_CHECK, -1


CHECK_FAILED = 3  # mesh_points' status when an integrity check failed
