"""Carving: remove the exterior and the holes, and flood regions, stopping at segments.

Triangles get a state: ALIVE, EXTERIOR (reached from the hull without crossing a
segment) or HOLE (reached from a hole point). Floods move between triangles across
unconstrained edges only (``edge_mark == 0``), breadth first from an explicit queue.
"""
import math

import numpy as np

from ._config import helper, kernel
from .delaunay import IN_GHOST, IN_TRIANGLE, ON_EDGE, ON_VERTEX, WALK_FAILED, locate, locate_exhaustive
from .predicates import orient2d
from .trimesh import DEAD, is_ghost, next_edge, triangle_of

ALIVE = 1
EXTERIOR = 0
HOLE = 2
GHOST_STATE = -1

# codes of locate_in_domain
IN_DOMAIN = 0
OUTSIDE_HULL = 1
ON_SEGMENT = 2
ON_A_VERTEX = 3
LOCATE_FAILED = 4
IN_EXTERIOR = 5  # (carve_domain) inside the hull, but in the carved exterior
NOTHING_LEFT = 6  # (carve_domain) the exterior and the holes took every triangle


@kernel
def initial_states(tri_vertex, n_tri):
    """(n_tri,) int64: ALIVE for real triangles, GHOST_STATE for ghosts and dead slots."""
    state = np.empty(n_tri, dtype=np.int64)
    for t in range(n_tri):
        if tri_vertex[3 * t] == DEAD or is_ghost(tri_vertex, t):
            state[t] = GHOST_STATE
        else:
            state[t] = ALIVE
    return state


@helper
def flood(twin, edge_mark, state, seeds, from_state, to_state, queue):
    """Change ``state`` from ``from_state`` to ``to_state`` for every triangle reachable
    from ``seeds`` (triangle numbers) without crossing a constrained edge; queue: scratch
    with room for every triangle (a helper: carving floods once per hole, and as a kernel
    each call would allocate and reference-count). Returns the number of triangles
    changed."""
    head = 0
    tail = 0
    for s in seeds:
        if state[s] == from_state:
            state[s] = to_state
            queue[tail] = s
            tail += 1
    while head < tail:
        t = queue[head]
        head += 1
        for k in range(3):
            e = 3 * t + k
            if edge_mark[e] != 0:
                continue
            u = triangle_of(twin[e])
            if state[u] == from_state:
                state[u] = to_state
                queue[tail] = u
                tail += 1
    return tail


@kernel
def constrain_hull(tri_vertex, twin, edge_mark, n_tri, first_id):
    """Make every unconstrained hull edge a segment (-c, and point sets that are refined):
    ids first_id, first_id + 1, ... in half-edge order on both halves. Returns the new
    segments' endpoints (k, 2) int64, directed with the interior on their left."""
    out = np.empty((n_tri, 2), dtype=np.int64)
    k = 0
    for e in range(3 * n_tri):
        a = tri_vertex[e]
        b = tri_vertex[next_edge(e)]
        if a < 0 or b < 0 or edge_mark[e] != 0 or not is_ghost(tri_vertex, triangle_of(e)):
            continue
        edge_mark[e] = first_id + k
        edge_mark[twin[e]] = first_id + k
        out[k, 0] = b  # e is the ghost's side: the real triangle sees b -> a
        out[k, 1] = a
        k += 1
    return out[:k].copy()


@kernel
def exterior_seeds(tri_vertex, twin, edge_mark, n_tri):
    """Real triangles next to a ghost across an unconstrained hull edge."""
    count = 0
    out = np.empty(n_tri, dtype=np.int64)
    for t in range(n_tri):
        if tri_vertex[3 * t] == DEAD or not is_ghost(tri_vertex, t):
            continue
        for k in range(3):
            e = 3 * t + k
            if tri_vertex[e] >= 0 and tri_vertex[triangle_of(e) * 3 + (k + 1) % 3] >= 0:
                # e is the ghost's hull half-edge
                if edge_mark[e] == 0:
                    out[count] = triangle_of(twin[e])
                    count += 1
    return out[:count]


@helper
def _first_real_triangle(tri_vertex, n_tri):
    """The first triangle that is neither dead nor a ghost (a walk's start), or -1."""
    for t in range(n_tri):
        if tri_vertex[3 * t] != DEAD and not is_ghost(tri_vertex, t):
            return t
    return -1


@helper
def locate_in_domain(points, tri_vertex, twin, n_tri, edge_mark, px, py):
    """Find the real triangle holding (px, py): returns (code, triangle).

    code: IN_DOMAIN (strictly inside a triangle, or on an unconstrained edge: either side
    is fine for a flood), OUTSIDE_HULL, ON_SEGMENT (on a constrained edge), ON_A_VERTEX,
    or LOCATE_FAILED.
    """
    start = _first_real_triangle(tri_vertex, n_tri)
    if start < 0:
        return LOCATE_FAILED, -1
    code, e = locate(points, tri_vertex, twin, start, px, py)
    if code == WALK_FAILED:
        # A constrained triangulation need not be Delaunay, where the walk may cycle.
        code, e = locate_exhaustive(points, tri_vertex, twin, n_tri, px, py)
    if code == IN_TRIANGLE:
        return IN_DOMAIN, triangle_of(e)
    if code == ON_EDGE:
        if edge_mark[e] != 0:
            return ON_SEGMENT, triangle_of(e)
        return IN_DOMAIN, triangle_of(e)
    if code == ON_VERTEX:
        return ON_A_VERTEX, triangle_of(e)
    if code == IN_GHOST:
        return OUTSIDE_HULL, -1
    return LOCATE_FAILED, -1


@kernel
def flood_regions(twin, edge_mark, state, seeds, attributes, areas, region_attr, region_area):
    """Give every live triangle reachable from seeds[i] (without crossing a constrained
    edge) attributes[i] and areas[i]; a later seed overrides an earlier one, as when
    regions are listed in order. seeds: (r,) int64 triangle numbers (-1: skip)."""
    n_tri = state.shape[0]
    stamp = np.full(n_tri, -1, dtype=np.int64)
    queue = np.empty(n_tri, dtype=np.int64)
    for i in range(seeds.shape[0]):
        s = seeds[i]
        if s < 0 or state[s] != ALIVE:
            continue
        head = 0
        tail = 1
        queue[0] = s
        stamp[s] = i
        while head < tail:
            t = queue[head]
            head += 1
            region_attr[t] = attributes[i]
            region_area[t] = areas[i]
            for k in range(3):
                e = 3 * t + k
                if edge_mark[e] != 0:
                    continue
                u = triangle_of(twin[e])
                if state[u] == ALIVE and stamp[u] != i:
                    stamp[u] = i
                    queue[tail] = u
                    tail += 1


@helper
def _pseudo_angle(dx, dy):
    """A number in (-2, 2] that orders directions as atan2(dy, dx) does, without atan2."""
    p = dy / (abs(dx) + abs(dy))
    if dx < 0.0:
        return 2.0 - p if dy >= 0.0 else -2.0 - p
    return p


@helper
def _unit_towards(points, v, w):
    """The unit vector from vertex v towards vertex w ((0, 0) if they coincide). hypot:
    squared coordinates overflow beyond ~1e154."""
    dx = points[w, 0] - points[v, 0]
    dy = points[w, 1] - points[v, 1]
    length = math.hypot(dx, dy)
    if length == 0.0:
        return 0.0, 0.0
    return dx / length, dy / length


@helper
def _wedge_sides(points, other, v, j, lo, hi):
    """The unit vectors from vertex v along the two segments bounding its wedge j, which
    runs counter-clockwise from direction j to the next (the last wraps around to lo)."""
    ux, uy = _unit_towards(points, v, other[j])
    wx, wy = _unit_towards(points, v, other[j + 1] if j + 1 < hi else other[lo])
    return ux, uy, wx, wy


WEDGE_SLACK = 1e-9  # corner_angles' pre-test errs towards "narrow" by this much in cosine
# Directions from a vertex whose pseudo-angles differ by less than this are ordered by
# exact orientation (see _turns_after): a pseudo-angle is rounded to ~1e-16, and two
# segments from a vertex at an angle about that small (their far ends a unit in the
# last place apart) got equal keys and an arbitrary order.
KEY_TIE = 1e-12


@helper
def _turns_after(points, v, ka, a, kb, b):
    """True if the direction from vertex v to vertex a comes after the one to b in the
    counterclockwise order of pseudo-angles (ka, kb their keys): by the keys where
    they differ clearly, else by the exact orientation of (v, b, a)."""
    if abs(ka - kb) > KEY_TIE:
        return ka > kb
    return orient2d(points[v, 0], points[v, 1], points[b, 0], points[b, 1], points[a, 0], points[a, 1]) > 0.0


@kernel
def corner_angles(points, segs, n, tri_vertex, n_tri, state, relevant):
    """(n,) float64: for vertices below n, the smallest angle (radians) between two
    consecutive segments around the vertex, counting only the wedges that lie in the
    domain (an ALIVE triangle has its corner at the vertex inside the wedge); inf where
    fewer than two segments meet or no such wedge is narrower than ``relevant``
    (radians, at most pi: callers only compare the result with angles up to that).

    Directions are sorted by a pseudo-angle, and a wedge's width is computed only where
    it may be narrower than ``relevant``: most vertices need no trigonometry at all (an
    atan2 per segment end and per live corner was half of refinement's setup on small
    inputs).

    A wedge outside the domain (the exterior of a notch, a hole) is no small input
    angle: nothing is meshed inside it, and its two segments cannot encroach each other
    across it, so neither concentric shells nor the segment-cluster rule belong there.
    (Counting such wedges made the reflex vertices of a jagged polygon "acute", so the
    segments from them to a truly acute vertex were split at their midpoints, off the
    shells of the neighbouring segment: the splits then cascaded into the acute angle.)
    """
    out = np.full(n, np.inf)
    degree = np.zeros(n + 1, dtype=np.int64)
    for i in range(segs.shape[0]):
        for k in range(2):
            if segs[i, k] < n:
                degree[segs[i, k] + 1] += 1
    for v in range(n):
        degree[v + 1] += degree[v]
    fill = degree[:-1].copy()
    key = np.empty(degree[n], dtype=np.float64)
    other = np.empty(degree[n], dtype=np.int64)  # the segment's far end
    for i in range(segs.shape[0]):
        for k in range(2):
            v = segs[i, k]
            if v < n:
                w = segs[i, 1 - k]
                key[fill[v]] = _pseudo_angle(points[w, 0] - points[v, 0], points[w, 1] - points[v, 1])
                other[fill[v]] = w
                fill[v] += 1
    cos_relevant = math.cos(relevant)
    narrow = np.zeros(degree[n], dtype=np.bool_)  # wedge j (from direction j on) may be narrow
    unsettled = np.zeros(n, dtype=np.bool_)
    for v in range(n):
        lo = degree[v]
        hi = degree[v + 1]
        # insertion sort of the vertex's few directions (np.sort would allocate per vertex)
        for i in range(lo + 1, hi):
            a = key[i]
            b = other[i]
            j = i - 1
            while j >= lo and _turns_after(points, v, key[j], other[j], a, b):
                key[j + 1] = key[j]
                other[j + 1] = other[j]
                j -= 1
            key[j + 1] = a
            other[j + 1] = b
        if hi - lo < 2:
            continue
        for j in range(lo, hi):
            # a pseudo-angle span of 2 is half a turn: wider wedges are never narrow (and
            # the wrap-around wedge of directions that all coincide is a full turn)
            span = (key[j + 1] if j + 1 < hi else key[lo] + 4.0) - key[j]
            if span >= 2.0:
                continue
            ux, uy, wx, wy = _wedge_sides(points, other, v, j, lo, hi)
            if ux * wx + uy * wy >= cos_relevant - WEDGE_SLACK:  # the cosine of its width
                narrow[j] = True  # (with some slack: the width is computed exactly below)
                unsettled[v] = True
    # mark the narrow wedges holding a live corner (at unsettled vertices only)
    in_domain = np.zeros(degree[n], dtype=np.bool_)
    for t in range(n_tri):
        if state[t] != ALIVE:
            continue
        for k in range(3):
            x = tri_vertex[3 * t + k]
            if x < 0 or x >= n or not unsettled[x]:
                continue
            lo = degree[x]
            hi = degree[x + 1]
            # The corner runs counterclockwise from the direction of its first edge, x -> a,
            # which no segment direction follows inside the corner: its wedge is the one
            # of the last direction not after a's (a's own, if x -> a is a segment). (Found
            # by the corner's bisector, a wedge narrower than rounding had none.)
            a = tri_vertex[3 * t + (k + 1) % 3]
            theta = _pseudo_angle(points[a, 0] - points[x, 0], points[a, 1] - points[x, 1])
            j = hi - 1  # before the first direction: the wrap-around wedge
            for i in range(lo, hi):
                if other[i] == a or not _turns_after(points, x, key[i], other[i], theta, a):
                    j = i
                else:
                    break
            in_domain[j] = True
    for v in range(n):
        if not unsettled[v]:
            continue
        lo = degree[v]
        hi = degree[v + 1]
        for j in range(lo, hi):
            if not (narrow[j] and in_domain[j]):
                continue
            ux, uy, wx, wy = _wedge_sides(points, other, v, j, lo, hi)
            dot = ux * wx + uy * wy
            width = math.atan2(ux * wy - uy * wx, dot)
            if width < 0.0:
                # by rounding: a wedge of nearly half a turn, or (its sides in exact
                # counterclockwise order, see _turns_after) one narrower than rounding
                width = 0.0 if dot > 0.0 else width + 2.0 * math.pi
            if width < relevant:
                out[v] = min(out[v], width)
    return out


@helper
def _seed_triangle(points, tri_vertex, twin, n_tri, edge_mark, state, x, y):
    """(code, triangle) of a hole or region point: locate_in_domain's code, or
    IN_EXTERIOR when it lands in a triangle already carved as exterior."""
    code, t = locate_in_domain(points, tri_vertex, twin, n_tri, edge_mark, x, y)
    if code == IN_DOMAIN and state[t] == EXTERIOR:
        return IN_EXTERIOR, t
    return code, t


@kernel
def carve_domain(points, tri_vertex, twin, edge_mark, n_tri, holes, regions, keep_hull, ignore_holes):
    """All of carving in one call: the exterior eaten from the hull (unless keep_hull,
    -c), each hole eaten from its (h, 2) point (unless ignore_holes, -O), then the (r, 4)
    region rows [x, y, attribute, max_area] flooded into region_attr and region_area.

    Returns (state (n_tri,) int64 (ALIVE, EXTERIOR, HOLE, GHOST_STATE), region_attr
    (n_tri,) float64 (0 where no region point reaches), region_area (n_tri,) float64
    (-1: none), code, which): code IN_DOMAIN when all went well, else what was wrong
    with hole ``which`` (or region point ``which - h``): OUTSIDE_HULL, IN_EXTERIOR,
    ON_SEGMENT, ON_A_VERTEX, LOCATE_FAILED; or NOTHING_LEFT (which -1).
    """
    state = initial_states(tri_vertex, n_tri)
    region_attr = np.zeros(n_tri)
    region_area = np.full(n_tri, -1.0)
    queue = np.empty(n_tri, dtype=np.int64)
    if not keep_hull:
        flood(twin, edge_mark, state, exterior_seeds(tri_vertex, twin, edge_mark, n_tri), ALIVE, EXTERIOR, queue)
    n_holes = holes.shape[0]
    if not ignore_holes:
        seed = np.empty(1, dtype=np.int64)
        for i in range(n_holes):
            code, t = _seed_triangle(points, tri_vertex, twin, n_tri, edge_mark, state, holes[i, 0], holes[i, 1])
            if code != IN_DOMAIN:
                return state, region_attr, region_area, code, i
            seed[0] = t
            flood(twin, edge_mark, state, seed, ALIVE, HOLE, queue)
    alive = False
    for t in range(n_tri):
        if state[t] == ALIVE:
            alive = True
            break
    if not alive:
        return state, region_attr, region_area, NOTHING_LEFT, -1
    r = regions.shape[0]
    if r:
        seeds = np.empty(r, dtype=np.int64)
        attributes = np.empty(r)
        areas = np.empty(r)
        for i in range(r):
            code, t = _seed_triangle(points, tri_vertex, twin, n_tri, edge_mark, state, regions[i, 0], regions[i, 1])
            if code != IN_DOMAIN:
                return state, region_attr, region_area, code, n_holes + i
            seeds[i] = t
            attributes[i] = regions[i, 2]
            areas[i] = regions[i, 3] if regions[i, 3] > 0.0 else -1.0
        flood_regions(twin, edge_mark, state, seeds, attributes, areas, region_attr, region_area)
    return state, region_attr, region_area, IN_DOMAIN, -1
