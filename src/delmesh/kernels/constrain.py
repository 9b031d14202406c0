"""Segment recovery: turn a Delaunay triangulation into a constrained Delaunay one.

Each segment (a, b) is forced into the triangulation in three steps:

1. Walk from a towards b through the triangles the segment crosses, collecting the
   crossed edges. The walk stops early at a vertex lying exactly on the segment (the
   segment is then split there: (a, v) now, (v, b) later) and at a constrained edge
   crossing it (the two segments intersect: a new vertex is inserted at the crossing,
   splitting both).
2. Remove the crossings by flips (Sloan 1993): take a crossed edge; if its two triangles
   form a strictly convex quadrilateral, flip it, and keep the new edge in the queue if
   it still crosses the segment; otherwise put it back at the end. Some edge is always
   flippable, so this terminates; a generous bound turns a bug into an error status.
3. Mark the edge (a, b) as constrained (``edge_mark`` = segment id, id = input segment
   number + 1), and restore the Delaunay property by Lawson flips of the edges the
   flips created, never flipping constrained edges.

Edges are queued as vertex pairs, not half-edge numbers, because a flip renumbers the
half-edges of its two triangles. ``vertex_edge`` (one outgoing half-edge per vertex)
makes finding an edge a rotation around one vertex.

New vertices (segment crossings) are appended to ``points``; arrays grow by doubling.
"""
import math

import numpy as np

from ._config import helper, kernel
from .delaunay import legalize, triangulate_in_hilbert_order
from .sort import SMALL_SORT
from .predicates import incircle, orient2d
from .trimesh import (
    ensure_capacity,
    flip,
    is_ghost,
    next_edge,
    prev_edge,
    set_vertex_edges_after_flip,
    split_edge,
    triangle_of,
)

OK = 0
FAILED_FLIPS = 1  # flip loop exceeded its bound (a bug)
FAILED_TOPOLOGY = 2  # an edge or vertex expected in the mesh was not found (a bug)
FAILED_LOOP = 3  # the segment work list did not shrink within its bound (a bug)
SEGMENT_OUT_OF_RANGE = 4  # (triangulate_pslg) a segment endpoint is not a vertex number (bad input)
NEED_ROOM = 5  # (_restore_delaunay, internal) its stack is full: grow it and call again


@helper
def _orient(points, a, b, c):
    return orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], points[c, 0], points[c, 1])


@kernel
def build_vertex_edge(tri_vertex, n_triangles, n_points):
    """One outgoing half-edge per vertex, (n_points,) int64, -1 for an unused vertex."""
    vertex_edge = np.full(n_points, -1, dtype=np.int64)
    for e in range(3 * n_triangles):
        v = tri_vertex[e]
        if v >= 0 and vertex_edge[v] < 0:
            vertex_edge[v] = e
    return vertex_edge


@kernel
def unique_segments(segments):
    """Which of the (k, 2) int64 segments to keep: not zero-length, and the first of
    those joining the same two vertices (either direction). Returns keep (k,) bool and
    zero (k,) bool (the zero-length ones)."""
    k = segments.shape[0]
    keep = np.zeros(k, dtype=np.bool_)
    zero = np.zeros(k, dtype=np.bool_)
    lo = np.empty(k, dtype=np.int64)
    hi = np.empty(k, dtype=np.int64)
    top = 0
    for i in range(k):
        a = segments[i, 0]
        b = segments[i, 1]
        lo[i] = min(a, b)
        hi[i] = max(a, b)
        top = max(top, hi[i])
        zero[i] = a == b
    if k <= SMALL_SORT:
        # a few dozen segments: insertion sort by (lo, hi), without the temporary arrays
        # of a key expression and argsort
        order = np.arange(k)
        for i in range(1, k):
            s = order[i]
            j = i - 1
            while j >= 0 and (lo[order[j]] > lo[s] or (lo[order[j]] == lo[s] and hi[order[j]] > hi[s])):
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = s
    else:
        key = np.empty(k, dtype=np.int64)
        for i in range(k):
            key[i] = lo[i] * (top + 1) + hi[i]
        order = np.argsort(key)
    i = 0
    while i < k:
        # a run of equal keys: keep its smallest index (the first in input order)
        first = order[i]
        j = i + 1
        while j < k and lo[order[j]] == lo[first] and hi[order[j]] == hi[first]:
            first = min(first, order[j])
            j += 1
        keep[first] = not zero[first]
        i = j
    return keep, zero


@helper
def find_edge(tri_vertex, twin, vertex_edge, a, b):
    """The half-edge a -> b, or -1 if a and b are not adjacent."""
    start = vertex_edge[a]
    if start < 0:
        return -1
    e = start
    for _ in range(tri_vertex.shape[0]):
        if tri_vertex[next_edge(e)] == b:
            return e
        e = twin[prev_edge(e)]  # next outgoing half-edge counterclockwise around a
        if e == start:
            return -1
    return -1


@kernel
def _grow_points(points, n_points):
    if n_points < points.shape[0]:
        return points
    bigger = np.empty((2 * points.shape[0] + 16, 2), dtype=np.float64)
    bigger[:n_points] = points[:n_points]
    return bigger


@kernel
def _grow_int(arr, n_used, fill):
    if n_used < arr.shape[0]:
        return arr
    bigger = np.full(2 * arr.shape[0] + 16, fill, dtype=arr.dtype)
    bigger[:n_used] = arr[:n_used]
    return bigger


@helper
def _mark_edge(twin, edge_mark, e, seg_id):
    # An edge already claimed by an overlapping collinear segment keeps its first id.
    if edge_mark[e] == 0:
        edge_mark[e] = seg_id
        edge_mark[twin[e]] = seg_id


@kernel
def insert_segments(points, n_points, tri_vertex, twin, edge_mark, n_tri, segments, snap):
    """Force every segment of (k, 2) int64 ``segments`` (internal vertex numbers) into
    the triangulation. Segment i gets the id i + 1 in ``edge_mark``. With ``snap``, a
    vertex within rounding of a segment counts as on it (see SNAP); without, only a
    vertex exactly on it (for -r: the edges of a valid mesh, slivers included, come back
    exactly as they were).

    Returns (points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments,
    status): the possibly grown arrays, and for each vertex added at a crossing the two
    segment ids that cross there, as rows of the (n_new, 2) int64 array.
    """
    vertex_edge = build_vertex_edge(tri_vertex, n_tri, points.shape[0])
    n_seg = segments.shape[0]
    # work stack of pending pieces (a, b, id)
    pending = np.empty((2 * n_seg + 16, 3), dtype=np.int64)
    n_pending = 0
    for i in range(n_seg - 1, -1, -1):
        pending[n_pending, 0] = segments[i, 0]
        pending[n_pending, 1] = segments[i, 1]
        pending[n_pending, 2] = i + 1
        n_pending += 1
    crossing_u = np.empty(64, dtype=np.int64)
    crossing_v = np.empty(64, dtype=np.int64)
    created_u = np.empty(64, dtype=np.int64)
    created_v = np.empty(64, dtype=np.int64)
    stack = np.empty(64, dtype=np.int64)
    new_vertex_segments = np.empty((16, 2), dtype=np.int64)
    n_new = 0
    # Each piece either finishes a segment or splits it at a vertex; vertices are at
    # most n_points + (crossings), so this bound is generous.
    max_pieces = 8 * (n_seg + points.shape[0]) + 1000
    pieces = 0
    while n_pending > 0:
        pieces += 1
        if pieces > max_pieces + 8 * n_new:
            return points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments[:n_new], FAILED_LOOP
        n_pending -= 1
        a = pending[n_pending, 0]
        b = pending[n_pending, 1]
        seg_id = pending[n_pending, 2]
        if a == b:
            continue
        e = find_edge(tri_vertex, twin, vertex_edge, a, b)
        if e >= 0:
            _mark_edge(twin, edge_mark, e, seg_id)
            continue
        # orient(a, b, w) of a vertex w within rounding of the line through a and b
        near_line = _rounding_distance(points, a, b) * math.sqrt(
            (points[b, 0] - points[a, 0]) ** 2 + (points[b, 1] - points[a, 1]) ** 2) if snap else 0.0
        # --- 1. find the first crossed edge: the wedge at a that holds direction a->b
        start = vertex_edge[a]
        if start < 0:
            return points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments[:n_new], FAILED_TOPOLOGY
        e = start
        first = -1
        on_segment = -1
        for _ in range(tri_vertex.shape[0]):
            x = tri_vertex[next_edge(e)]
            y = tri_vertex[prev_edge(e)]
            if x >= 0:
                ox = _orient(points, a, b, x)
                if _near_piece(points, a, b, x, ox, near_line):
                    on_segment = x  # x on the segment (or within rounding of it)
                    break
                if y >= 0 and ox < 0.0:
                    oy = _orient(points, a, b, y)
                    if oy > 0.0:
                        # x -> y crossed from right to left, unless y is (within rounding)
                        # on the segment: then the piece passes through y, and crossing
                        # the edge x -> y next to it made a vertex 1e-16 from y when
                        # another segment through y was recovered later (a feature
                        # refinement cannot resolve: it split towards y until the budget
                        # ran out)
                        if _near_piece(points, a, b, y, oy, near_line):
                            on_segment = y
                        else:
                            first = next_edge(e)
                        break
            e = twin[prev_edge(e)]
            if e == start:
                break
        if on_segment >= 0:
            # (a, x) is an edge: mark it, and continue with (x, b)
            _mark_edge(twin, edge_mark, find_edge(tri_vertex, twin, vertex_edge, a, on_segment), seg_id)
            pending = _grow_pending(pending, n_pending)
            pending[n_pending, 0] = on_segment
            pending[n_pending, 1] = b
            pending[n_pending, 2] = seg_id
            n_pending += 1
            continue
        if first < 0:
            return points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments[:n_new], FAILED_TOPOLOGY
        # --- walk along the segment
        n_cross = 0
        cur = first
        stop_vertex = b
        crossed_constraint = -1
        while True:
            if edge_mark[cur] != 0:
                crossed_constraint = cur
                break
            if n_cross >= crossing_u.shape[0]:
                crossing_u = _grow_int(crossing_u, n_cross, 0)
                crossing_v = _grow_int(crossing_v, n_cross, 0)
            crossing_u[n_cross] = tri_vertex[cur]
            crossing_v[n_cross] = tri_vertex[next_edge(cur)]
            n_cross += 1
            f = twin[cur]
            w = tri_vertex[prev_edge(f)]
            if w == b:
                break
            if w < 0:  # left the hull: impossible for a segment between two vertices
                return points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments[:n_new], FAILED_TOPOLOGY
            ow = _orient(points, a, b, w)
            # (within rounding of the line counts as on it: an end of a piece may be a
            # rounded crossing, so a vertex on the true segment lies 1e-16 off the piece,
            # and an edge passing it that closely is a feature refinement cannot resolve)
            if ow == 0.0 or _near_piece(points, a, b, w, ow, near_line):
                stop_vertex = w  # w lies on the segment: recover (a, w) now, (w, b) later
                break
            cur = prev_edge(f) if ow < 0.0 else next_edge(f)
        if crossed_constraint >= 0:
            # --- two segments cross: insert their intersection, then redo both halves
            u = tri_vertex[crossed_constraint]
            v = tri_vertex[next_edge(crossed_constraint)]
            ou = _orient(points, a, b, u)
            ov = _orient(points, a, b, v)
            s = ou / (ou - ov)  # position of the crossing along u -> v
            px = points[u, 0] + s * (points[v, 0] - points[u, 0])
            py = points[u, 1] + s * (points[v, 1] - points[u, 1])
            c = tri_vertex[prev_edge(crossed_constraint)]
            d = tri_vertex[prev_edge(twin[crossed_constraint])]
            points = _grow_points(points, n_points)
            points[n_points, 0] = px
            points[n_points, 1] = py
            p = n_points
            # The rounded crossing must lie strictly inside the quadrilateral u, d, v, c
            # for the split to be valid; if rounding put it on or beyond an edge of the
            # quadrilateral, route the segment through the nearer endpoint instead. So too
            # if it lies within rounding of u or v: three segments through one point meet
            # there in exact arithmetic, and a second vertex 1e-16 away from the first
            # was a feature no refinement can resolve (its budget ran out).
            valid = (
                _orient(points, c, u, p) > 0.0 and _orient(points, v, c, p) > 0.0
                and (d < 0 or (_orient(points, d, v, p) > 0.0 and _orient(points, u, d, p) > 0.0))
                and not _within_rounding(points, p, u, v)
            )
            pending = _grow_pending(pending, n_pending + 1)
            if not valid:
                near = u if abs(ou) < abs(ov) else v
                pending[n_pending, 0] = near
                pending[n_pending, 1] = b
                pending[n_pending, 2] = seg_id
                pending[n_pending + 1, 0] = a
                pending[n_pending + 1, 1] = near
                pending[n_pending + 1, 2] = seg_id
                n_pending += 2
                continue
            n_points += 1
            other_id = np.int64(edge_mark[crossed_constraint])
            tri_vertex, twin, edge_mark = ensure_capacity(tri_vertex, twin, edge_mark, n_tri, 2)
            vertex_edge = _grow_int(vertex_edge, p, -1)
            t1 = triangle_of(crossed_constraint)
            t2 = triangle_of(twin[crossed_constraint])
            split_edge(tri_vertex, twin, edge_mark, crossed_constraint, p, n_tri, n_tri + 1)
            t3 = n_tri
            t4 = n_tri + 1
            n_tri += 2
            # outgoing half-edges after the split (see split_edge): c->a is 3t1, etc.
            vertex_edge[p] = 3 * t1 + 2
            vertex_edge[u] = 3 * t1 + 1
            vertex_edge[v] = 3 * t3
            vertex_edge[c] = 3 * t1
            if d >= 0:
                vertex_edge[d] = 3 * t2
            if stack.shape[0] < n_tri + 8:
                stack = np.empty(2 * stack.shape[0] + n_tri + 8, dtype=np.int64)
            stack[0] = 3 * t1
            stack[1] = 3 * t3
            stack[2] = 3 * t2
            stack[3] = 3 * t4
            legalize(points, tri_vertex, twin, edge_mark, stack, 4, vertex_edge, False)
            if n_new >= new_vertex_segments.shape[0]:
                grown = np.empty((2 * n_new + 16, 2), dtype=np.int64)
                grown[:n_new] = new_vertex_segments[:n_new]
                new_vertex_segments = grown
            new_vertex_segments[n_new, 0] = seg_id
            new_vertex_segments[n_new, 1] = other_id
            n_new += 1
            pending[n_pending, 0] = p
            pending[n_pending, 1] = b
            pending[n_pending, 2] = seg_id
            pending[n_pending + 1, 0] = a
            pending[n_pending + 1, 1] = p
            pending[n_pending + 1, 2] = seg_id
            n_pending += 2
            continue
        if stop_vertex != b:
            pending = _grow_pending(pending, n_pending)
            pending[n_pending, 0] = stop_vertex
            pending[n_pending, 1] = b
            pending[n_pending, 2] = seg_id
            n_pending += 1
        # --- 2. flip the crossings away (Sloan); the crossings are the ring buffer of
        # vertex pairs, which needs one free slot; each ends as one created edge
        if n_cross + 1 > crossing_u.shape[0]:
            crossing_u = _grow_int(crossing_u, n_cross, 0)
            crossing_v = _grow_int(crossing_v, n_cross, 0)
        if n_cross + 4 > created_u.shape[0]:
            created_u = np.empty(2 * n_cross + 16, dtype=np.int64)
            created_v = np.empty(2 * n_cross + 16, dtype=np.int64)
        status, n_created = _remove_crossings(
            points, tri_vertex, twin, edge_mark, vertex_edge, a, stop_vertex,
            crossing_u, crossing_v, n_cross, created_u, created_v,
        )
        if status != OK:
            return points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments[:n_new], status
        e = find_edge(tri_vertex, twin, vertex_edge, a, stop_vertex)
        if e < 0:
            return points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments[:n_new], FAILED_TOPOLOGY
        _mark_edge(twin, edge_mark, e, seg_id)
        # --- 3. restore the Delaunay property around the new edges
        status, left = _restore_delaunay(points, tri_vertex, twin, edge_mark, vertex_edge,
                                         created_u, created_v, n_created)
        while status == NEED_ROOM:  # (a full array: _grow_int doubles it)
            created_u = _grow_int(created_u, created_u.shape[0], 0)
            created_v = _grow_int(created_v, created_v.shape[0], 0)
            status, left = _restore_delaunay(points, tri_vertex, twin, edge_mark, vertex_edge,
                                             created_u, created_v, left)
        if status != OK:
            return points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments[:n_new], status
    return points, n_points, tri_vertex, twin, edge_mark, n_tri, new_vertex_segments[:n_new], OK


@kernel
def _grow_pending(pending, n_pending):
    if n_pending + 2 <= pending.shape[0]:
        return pending
    bigger = np.empty((2 * pending.shape[0] + 16, 3), dtype=np.int64)
    bigger[:n_pending] = pending[:n_pending]
    return bigger


# "Within rounding" of a piece or of a vertex: a rounded crossing of u -> v is off by
# a few units in the last place of the coordinates (its magnitude) plus a few of the
# edge's length (the fraction along it). Both terms, with a wide margin: SNAP relative to
# the edge's length, MAGNITUDE_SNAP relative to the coordinates' magnitude (why both,
# and why 8 units: docs/design-notes.md).
SNAP = 1e-12
MAGNITUDE_SNAP = 2.0 ** -49  # 8 units in the last place


@helper
def _between(points, a, b, x):
    """True if x projects strictly between a and b onto the line through them."""
    dx = points[b, 0] - points[a, 0]
    dy = points[b, 1] - points[a, 1]
    dot = (points[x, 0] - points[a, 0]) * dx + (points[x, 1] - points[a, 1]) * dy
    return 0.0 < dot < dx * dx + dy * dy


@helper
def _rounding_distance(points, u, v):
    """How far a point constructed on the edge u -> v may lie from where it should, by
    rounding: SNAP times the edge's length plus MAGNITUDE_SNAP times the largest
    coordinate magnitude of its ends (see SNAP)."""
    length = math.sqrt((points[v, 0] - points[u, 0]) ** 2 + (points[v, 1] - points[u, 1]) ** 2)
    magnitude = max(max(abs(points[u, 0]), abs(points[u, 1])), max(abs(points[v, 0]), abs(points[v, 1])))
    return SNAP * length + MAGNITUDE_SNAP * magnitude


@helper
def _near_piece(points, a, b, x, orientation, near_line):
    """True if vertex x, with orient(a, b, x) = orientation, lies within rounding of the
    piece a-b: within _rounding_distance of its line (near_line: that distance times
    |ab|, the matching bound on the orientation) and strictly between its ends."""
    return abs(orientation) <= near_line and _between(points, a, b, x)


@helper
def _within_rounding(points, p, u, v):
    """True if point p lies within _rounding_distance(u, v) of u or of v."""
    limit = _rounding_distance(points, u, v)
    limit2 = limit * limit
    du2 = (points[p, 0] - points[u, 0]) ** 2 + (points[p, 1] - points[u, 1]) ** 2
    dv2 = (points[p, 0] - points[v, 0]) ** 2 + (points[p, 1] - points[v, 1]) ** 2
    return du2 <= limit2 or dv2 <= limit2


@helper
def _crosses(points, a, b, u, v):
    """True if the edge (u, v) crosses the open segment (a, b) properly."""
    if u == a or u == b or v == a or v == b:
        return False
    ou = _orient(points, a, b, u)
    ov = _orient(points, a, b, v)
    return (ou > 0.0 and ov < 0.0) or (ou < 0.0 and ov > 0.0)


@helper
def _remove_crossings(points, tri_vertex, twin, edge_mark, vertex_edge, a, b,
                      crossing_u, crossing_v, n_cross, created_u, created_v):
    """Flip edges crossing segment (a, b) until none is left (Sloan's loop).

    The n_cross crossed edges in crossing_u/crossing_v (room for n_cross + 1) serve as
    the ring buffer of the loop, which overwrites them. The edges created by the flips
    that do not cross the segment go to created_u/created_v (room for n_cross: each
    crossed edge ends as one of them), for the Delaunay restoration. A helper that never
    allocates (as a kernel, its dozen array arguments would be reference-counted at
    every recovered segment). Returns (status, n_created).
    """
    size = n_cross + 1  # the ring never holds more than n_cross entries
    head = 0
    count = n_cross
    n_created = 0
    # Each pass over the queue flips at least one edge, so n^2 + n steps suffice.
    max_steps = n_cross * n_cross + 10 * n_cross + 16
    steps = 0
    while count > 0:
        steps += 1
        if steps > max_steps:
            return FAILED_FLIPS, n_created
        u = crossing_u[head]
        v = crossing_v[head]
        head = (head + 1) % size
        count -= 1
        e = find_edge(tri_vertex, twin, vertex_edge, u, v)
        if e < 0:
            return FAILED_TOPOLOGY, n_created
        f = twin[e]
        p = tri_vertex[prev_edge(e)]
        w = tri_vertex[prev_edge(f)]
        # strictly convex quadrilateral u, w, v, p: the diagonal p-w separates u from v
        opu = _orient(points, p, w, u)
        opv = _orient(points, p, w, v)
        tail = (head + count) % size
        if (opu > 0.0 and opv < 0.0) or (opu < 0.0 and opv > 0.0):
            flip(tri_vertex, twin, edge_mark, e)
            set_vertex_edges_after_flip(tri_vertex, vertex_edge, e, f)
            if _crosses(points, a, b, p, w):
                crossing_u[tail] = p
                crossing_v[tail] = w
                count += 1
            else:
                if n_created >= created_u.shape[0]:
                    return FAILED_FLIPS, n_created  # more than n_cross: cannot happen
                created_u[n_created] = p
                created_v[n_created] = w
                n_created += 1
        else:
            crossing_u[tail] = u
            crossing_v[tail] = v
            count += 1
    return OK, n_created


@helper
def _restore_delaunay(points, tri_vertex, twin, edge_mark, vertex_edge, stack_u, stack_v, n):
    """Lawson flips from the n edges (vertex pairs) on the stack stack_u/stack_v until all
    unconstrained edges are locally Delaunay. Never allocates: returns (OK, 0) when done,
    or (NEED_ROOM, n) when a flip's four pushes might not fit; the caller grows the stack
    (keeping its first n entries) and calls again."""
    while n > 0:
        if n + 3 > stack_u.shape[0]:
            return NEED_ROOM, n
        n -= 1
        u = stack_u[n]
        v = stack_v[n]
        e = find_edge(tri_vertex, twin, vertex_edge, u, v)
        if e < 0:
            continue  # flipped away since it was queued
        if edge_mark[e] != 0:
            continue
        f = twin[e]
        if is_ghost(tri_vertex, triangle_of(e)) or is_ghost(tri_vertex, triangle_of(f)):
            continue
        p = tri_vertex[prev_edge(e)]
        w = tri_vertex[prev_edge(f)]
        if incircle(points[u, 0], points[u, 1], points[v, 0], points[v, 1],
                    points[p, 0], points[p, 1], points[w, 0], points[w, 1]) > 0.0:
            flip(tri_vertex, twin, edge_mark, e)
            set_vertex_edges_after_flip(tri_vertex, vertex_edge, e, f)
            stack_u[n] = u
            stack_v[n] = w
            stack_u[n + 1] = w
            stack_v[n + 1] = v
            stack_u[n + 2] = v
            stack_v[n + 2] = p
            stack_u[n + 3] = p
            stack_v[n + 3] = u
            n += 4
    return OK, 0


@kernel
def triangulate_pslg(points, levels, segments, snap):
    """Constrained Delaunay triangulation of a PSLG: Delaunay triangulation of the (n, 2) float64 points in
    Hilbert order (``levels`` deep), then the (k, 2) int64 ``segments`` (caller's vertex
    numbers) mapped to the internal representatives of their endpoints, zero-length and
    repeated ones dropped (unique_segments), and the rest forced in (insert_segments).

    Returns (order (n,) int64, tri_vertex, twin, edge_mark, n_tri, the number of
    duplicate points (merged), points (cap, 2) with n_points used (internal numbering,
    crossings appended), n_points, crossing ids (n_points - n, 2), segments kept (s, 2) int64
    internal, their input rows (s,) int64, drops (4,) int64 [zero-length count, first
    zero-length row, repeated count, first repeated row (-1: none)], Delaunay status
    (triangulate_sorted's), segment status (OK, SEGMENT_OUT_OF_RANGE with the row in
    drops[0], or insert_segments' failure)); snap as in insert_segments.
    """
    n = points.shape[0]
    drops = np.full(4, -1, dtype=np.int64)
    drops[0] = 0
    drops[2] = 0
    for i in range(segments.shape[0]):
        if min(segments[i, 0], segments[i, 1]) < 0 or max(segments[i, 0], segments[i, 1]) >= n:
            drops[0] = i
            empty = np.zeros(0, dtype=np.int64)
            halves = np.zeros(0, dtype=np.int32)
            return (empty, halves, halves, halves, 0, 0, np.zeros((0, 2)), 0, np.zeros((0, 2), dtype=np.int64),
                    np.zeros((0, 2), dtype=np.int64), empty, drops, 0, SEGMENT_OUT_OF_RANGE)
    order, sorted_points, tri_vertex, twin, edge_mark, n_tri, duplicate_of, status = \
        triangulate_in_hilbert_order(points, levels)
    if status != 0:
        return (order, tri_vertex, twin, edge_mark, n_tri, 0, sorted_points, n,
                np.zeros((0, 2), dtype=np.int64), np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64),
                drops, status, OK)
    kept, rows, n_duplicates = _segments_to_insert(segments, order, duplicate_of, drops)
    # room for a few crossing vertices; insert_segments grows the array if needed
    capacity = np.empty((n + 16 + kept.shape[0] // 8, 2), dtype=np.float64)
    capacity[:n] = sorted_points
    (points_all, n_points, tri_vertex, twin, edge_mark, n_tri, crossing_ids,
     seg_status) = insert_segments(capacity, n, tri_vertex, twin, edge_mark, n_tri, kept, snap)
    return (order, tri_vertex, twin, edge_mark, n_tri, n_duplicates, points_all, n_points, crossing_ids,
            kept, rows, drops, 0, seg_status)


@kernel
def _segments_to_insert(segments, order, duplicate_of, drops):
    """The (k, 2) int64 segments (caller's vertex numbers) as (s, 2) internal numbers of
    the representatives of their endpoints (order, duplicate_of from the Delaunay stage),
    zero-length and repeated ones left out and counted in drops (see triangulate_pslg).
    Returns (kept segments, their input rows (s,) int64, the number of duplicate points)."""
    n = order.shape[0]
    # caller's vertex number -> internal number of its representative (duplicates merged)
    representative = np.empty(n, dtype=np.int64)
    n_duplicates = 0
    for i in range(n):
        d = duplicate_of[i]
        representative[order[i]] = d if d >= 0 else i
        n_duplicates += d >= 0
    k = segments.shape[0]
    mapped = np.empty((k, 2), dtype=np.int64)
    for i in range(k):
        mapped[i, 0] = representative[segments[i, 0]]
        mapped[i, 1] = representative[segments[i, 1]]
    keep, zero = unique_segments(mapped)
    n_keep = 0
    for i in range(k):
        if keep[i]:
            n_keep += 1
        elif zero[i]:
            if drops[0] == 0:
                drops[1] = i
            drops[0] += 1
        else:
            if drops[2] == 0:
                drops[3] = i
            drops[2] += 1
    kept = np.empty((n_keep, 2), dtype=np.int64)
    rows = np.empty(n_keep, dtype=np.int64)
    j = 0
    for i in range(k):
        if keep[i]:
            kept[j, 0] = mapped[i, 0]
            kept[j, 1] = mapped[i, 1]
            rows[j] = i
            j += 1
    return kept, rows, n_duplicates
