"""Delaunay refinement (Ruppert / Chew with off-centres) on the carved CDT.

State: the half-edge arrays (with ghosts and carved triangles kept as ``dead``), and
per triangle slot its ``state`` (1 live, else dead), regional attribute and maximum
area. Flips never cross constrained edges and the domain is bounded by them, so flips
never mix live and dead triangles; new triangles inherit the state and region of the
triangle they were split from.

The loop (Shewchuk's formulation of Ruppert's algorithm):

1. While a subsegment is encroached (a vertex of an adjacent live triangle sees it
   at an angle > 90 degrees, i.e. lies strictly inside its diametral circle), split it:
   at its midpoint, or, next to an input vertex shared with another segment, at the
   power-of-two distance from that vertex nearest the midpoint (concentric shells:
   splits on segments meeting at a small angle then land on common circles and do not
   cascade).
2. Take a bad triangle (an angle below the bound, or too large). Its Steiner point is
   the circumcentre, or the off-centre on the way from the shortest edge's midpoint to
   it (Ungor 2004): the point at which the shortest edge would see an angle exactly the
   bound. Locate it by a straight walk from the triangle. If the walk meets a segment,
   split that instead and keep the triangle for later. Otherwise insert the point; if it
   lies inside the diametral circle (lens) of a subsegment in its link (the boundary of
   its insertion cavity), undo the insertion and split those subsegments instead.
3. Triangles whose smallest angle sits between two segments (a small input angle)
   are not refined for quality: nothing inside the wedge can fix them.

4. A bad triangle (not too large for its area bound) whose Steiner point's insertion
   radius r (its distance to the nearest vertex of the triangle) is below f / CASCADE,
   f the feature size there (see feature_size; at most the size the area bounds ask
   for), is left as it is, counted, and named in a warning: splitting it could only
   continue a cascade.

Termination. Ruppert's and Shewchuk's arguments (bound <= ~33 degrees in practice,
input angles of 60 degrees or more, off-centres, shells) bound every insertion radius
from below by lfs / C, so vertices stay that far apart and their number is at most a
constant times the integral of 1 / lfs**2 over the domain. Where small input angles (or
segments crossing at small angles) or bounds above that break the argument, refinement
can enter a cascade: a pattern that comes back at half the size, its points multiplying
at each level (seen: a bad triangle whose shortest edge is a hull subsegment puts its
point on that subsegment's bisector, the point encroaches the subsegment, and its
halves leave the same right triangle at half the size, far from every input vertex). A
cascade drives r towards zero where the feature size is not small, which rule 4 does not
let it do:

* It stops every cascade. With rule 4, every Steiner point p of a triangle has
  r(p) >= f(p) / K (K = CASCADE), f 1-Lipschitz. The disks of radius f(p) / (2K + 1)
  around these points are disjoint: for p inserted before q, |pq| >= r(q) >= f(q) / K
  and f(p) <= f(q) + |pq|, so f(p) / (2K + 1) + f(q) / (2K + 1) <= |pq|. In each disk
  f >= f(p) 2K / (2K + 1), so each holds at least pi / (2K)**2 of the integral of 1 / f**2:
  there are at most (4 K**2 / pi) times that integral of them, however the splits go.
  Segment splits follow from points that encroach (Ruppert's argument bounds them by
  those points' radii) or, at small input angles, from each other, which the shells and
  the segment-cluster rules stop; f tends to zero only at the corners, where the
  precision limits (RESOLUTION, ROUNDING) end what is left.
* It never fires where the bound is reachable: there r >= lfs / C >= f / C, with C the
  constant of the argument (f is at most Ruppert's lfs), so it fires only if
  CASCADE < C. The arguments' constants are not sharp for the bounds used here, so the
  margin is measured: CASCADE is 40 times the largest f / r of any Steiner point in the
  tests and the stress campaign where refinement terminates without rule 4.

A safety budget of Steiner points turns anything unexpected into a clean stop with a
status, never a hang: first from the number of vertices and the area bounds, widened
once, when that runs out, to what the features ask for (geometric_budget), up to the
triangles the arrays can index (TOO_MANY_TRIANGLES, not a bug); ``max_steiner`` (-S)
replaces it.
"""
import math

import numpy as np

from ._config import helper, inlined_helper, kernel
from .carve import corner_angles
from .constrain import find_edge
from .delaunay import legalize
from .predicates import incircle, orient2d
from .trimesh import (
    allocate,
    insert_in_triangle,
    is_ghost,
    next_edge,
    prev_edge,
    set_vertex_edge,
    set_vertex_edges_after_flip,
    split_edge,
    uninsert_in_triangle,
    triangle_of,
    unflip,
    unsplit_edge,
)

DONE = 0
STEINER_LIMIT = 1  # max_steiner reached
STOPPED = 2  # the safety budget ran out (should not happen)
INTERRUPTED = 3  # the caller set progress[1] (Ctrl-C)
TOO_MANY_TRIANGLES = 4  # (refine_carved) the area bounds ask for more than MAX_TRIANGLES

# The half-edge arrays are int32: 3 half-edges per triangle must stay below 2**31.
MAX_TRIANGLES = (2**31 - 1) // 3 - 1

LIVE = 1
EQUILATERAL_AREA = math.sqrt(3.0) / 4.0  # times h**2: the area bound of a size field's h
# Split on concentric shells next to corners below this. The cascade it stops was seen at
# 100 degrees; at 120, shells at the letter A's wider corners gave it 1.12x Triangle's
# triangles at -pq30 (1.08x at 105).
SHELL_CORNER = math.radians(105.0)
ACUTE_CORNER = math.radians(60.0)  # a whole segment, between two input vertices: only next to corners below this
# Splits on a segment piece with an end at a corner below THIN_WEDGE are at dyadic distances
# from that end all along it (_segment_split_point). Only for thin wedges: there midpoint
# splits on the two sides cascaded (1e-4 rad: 44,668 triangles, 1e-6: the safety budget),
# while at wider corners the dyadic splits left crossings of lattice segments next to a
# segment unsplit (-pq33D not conforming, 7367 triangles where 758 do; a 9.6 degree corner).
THIN_WEDGE = math.radians(1.0)
# Without encroachment checks (area bounds alone), a Steiner point that sees a subsegment
# of its triangle at 150 degrees or more (its diametral lens of cos(60 degrees)) splits
# that subsegment instead: inserted, a point on or next to a segment left slivers whose
# circumcentres lay beyond the segment, and the splits that followed halved it towards
# the point until rounding made them coincide (zero-area triangles in -u rounds).
FLAT_LENS = 0.5
# A Steiner point not yet inserted gives way to a subsegment it sees at 120 degrees or
# more (the diametral lens of 30 degrees: cos 60 degrees), even where the bound's own lens
# is thinner (below 30 degrees: 140 at -q20). Inserted at 135 degrees from a hull edge,
# the circumcentre of a triangle beside it left skinny triangles between it and the edge,
# and four more points followed (diamond_02_00009 -q20: 26 triangles against Triangle's
# 20, now 20; A.poly -pq20 65 against 60, now 61). Vertices already in the mesh encroach
# by the bound's lens, as before.
CANDIDATE_LENS = 0.5


# Products of squared lengths (degree 4 in _encroaches, 6 in _is_bad) are used as they
# are inside this range (~1e-271 to ~1e271: no overflow, no subnormals) and recomputed on
# coordinate differences scaled by one power of two outside it.
PRODUCT_MIN = 2.0 ** -900
PRODUCT_MAX = 2.0 ** 900


@helper
def _orient(points, a, b, c):
    return orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], points[c, 0], points[c, 1])


@helper
def _encroaches(ax, ay, bx, by, wx, wy, lens):
    """True if w encroaches the subsegment ab.

    lens = 0: w lies strictly inside the diametral circle (sees ab at more than 90
    degrees), Ruppert's rule and the one -D needs. lens = cos(2 theta) > 0: w lies in the
    diametral lens, i.e. sees ab at an angle >= 180 - 2 theta; with the angle bound theta
    this splits fewer segments and still guarantees the bound (Chew, Shewchuk).
    """
    ux = ax - wx
    uy = ay - wy
    vx = bx - wx
    vy = by - wy
    dot = ux * vx + uy * vy
    if dot >= 0.0:
        return False
    if lens <= 0.0:
        return True
    lu = ux * ux + uy * uy
    lv = vx * vx + vy * vy
    if not PRODUCT_MIN < lu * lv < PRODUCT_MAX:
        # degree 4: beyond ~1e77 (inf >= inf) or below ~1e-77 (0 >= 0) every obtuse
        # apex encroached, the lens became the diametral circle; rescale by a power of two
        shift = math.frexp(max(abs(ux), abs(uy), abs(vx), abs(vy)))[1]
        ux, uy, vx, vy = math.ldexp(ux, -shift), math.ldexp(uy, -shift), math.ldexp(vx, -shift), math.ldexp(vy, -shift)
        dot = ux * vx + uy * vy
        lu = ux * ux + uy * uy
        lv = vx * vx + vy * vy
    return dot * dot >= lens * lens * lu * lv


@helper
def _sees_obtuse(points, a, b, w, lens):
    """True if vertex w encroaches the subsegment (a, b) (see _encroaches)."""
    return _encroaches(points[a, 0], points[a, 1], points[b, 0], points[b, 1], points[w, 0], points[w, 1], lens)


@inlined_helper
def _encroached_half(points, tri_vertex, twin, e, lens):
    """True if the subsegment of half-edge e (in a live triangle) must be split because of
    the apex of e's triangle: the apex encroaches it (lens >= 0, see _encroaches); or, with
    lens < 0 (-s: segments only need to be Delaunay edges), the edge is not locally
    Delaunay: the apex lies strictly inside the circumcircle of the triangle across e."""
    u = tri_vertex[e]
    v = tri_vertex[next_edge(e)]
    w = tri_vertex[prev_edge(e)]
    if lens >= 0.0:
        return _sees_obtuse(points, u, v, w, lens)
    x = tri_vertex[prev_edge(twin[e])]
    if x < 0:
        return False  # a hull edge is a Delaunay edge
    # the triangle across e is (v, u, x), counterclockwise
    return incircle(points[v, 0], points[v, 1], points[u, 0], points[u, 1],
                    points[x, 0], points[x, 1], points[w, 0], points[w, 1]) > 0.0


@kernel
def _grow_tri_data(tri_vertex, twin, edge_mark, state, region, max_area, n_tri, n_more):
    capacity = min(tri_vertex.shape[0] // 3, state.shape[0], region.shape[0], max_area.shape[0])
    if n_tri + n_more <= capacity:
        return tri_vertex, twin, edge_mark, state, region, max_area
    new_cap = max(n_tri + n_more, 2 * capacity)
    tv, tw, mk = allocate(new_cap)
    tv[: 3 * n_tri] = tri_vertex[: 3 * n_tri]
    tw[: 3 * n_tri] = twin[: 3 * n_tri]
    mk[: 3 * n_tri] = edge_mark[: 3 * n_tri]
    st = np.zeros(new_cap, dtype=state.dtype)
    st[:n_tri] = state[:n_tri]
    rg = np.zeros(new_cap, dtype=region.dtype)
    rg[:n_tri] = region[:n_tri]
    ma = np.full(new_cap, -1.0)
    ma[:n_tri] = max_area[:n_tri]
    return tv, tw, mk, st, rg, ma


@kernel
def _grow_points(points, attrs, n_points):
    if n_points < points.shape[0]:
        return points, attrs
    cap = 2 * points.shape[0] + 16
    p = np.empty((cap, 2))
    p[:n_points] = points[:n_points]
    a = np.zeros((cap, attrs.shape[1]))
    a[:n_points] = attrs[:n_points]
    return p, a


@kernel
def _grow_1d(arr, index, fill):
    """arr, or a copy grown (doubling) so that ``index`` is a valid position."""
    if index < arr.shape[0]:
        return arr
    out = np.full(max(2 * arr.shape[0] + 16, index + 1), fill, dtype=arr.dtype)
    out[: arr.shape[0]] = arr
    return out


@kernel
def _grow_2d(arr, index):
    """arr, or a copy grown (doubling) so that row ``index`` is valid."""
    if index < arr.shape[0]:
        return arr
    out = np.empty((max(2 * arr.shape[0] + 16, index + 1), arr.shape[1]), dtype=arr.dtype)
    out[: arr.shape[0]] = arr
    return out


@inlined_helper
def _is_bad(points, a, b, c, sin2_bound, max_area, local_area, size_field, size_box):
    """Quality test of triangle (a, b, c): (bad for angle, bad for area, k, shortest)
    with k in 0..2 the shortest edge (0: a-b, 1: b-c, 2: c-a) and shortest its squared length.

    Smallest angle theta < bound iff (2 area)^2 < L1^2 L2^2 sin^2(bound), with L1, L2 the
    two longer edges (law of sines: the shortest edge is 2 R sin(theta)); multiplied out
    by the shortest edge's square so that no division is needed (two dependent divisions
    were a third of this test's time).
    """
    ax = points[a, 0]
    ay = points[a, 1]
    bx = points[b, 0]
    by = points[b, 1]
    cx = points[c, 0]
    cy = points[c, 1]
    lab = (bx - ax) ** 2 + (by - ay) ** 2
    lbc = (cx - bx) ** 2 + (cy - by) ** 2
    lca = (ax - cx) ** 2 + (ay - cy) ** 2
    cross = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    area = 0.5 * abs(cross)
    k = 0
    shortest = lab
    if lbc < shortest:
        k = 1
        shortest = lbc
    if lca < shortest:
        k = 2
        shortest = lca
    product = lab * lbc * lca
    if not PRODUCT_MIN < product < PRODUCT_MAX:
        # degree 6 in the coordinates: it overflows for edges beyond ~1e51 and underflows
        # below ~1e-52 (inf < inf, 0 < 0: no triangle was ever bad). Redo it on the
        # differences scaled by one power of two (exact) to a largest one in [0.5, 1).
        _, shift = math.frexp(max(abs(bx - ax), abs(by - ay), abs(cx - ax), abs(cy - ay), abs(cx - bx), abs(cy - by)))
        ux, uy = math.ldexp(bx - ax, -shift), math.ldexp(by - ay, -shift)
        vx, vy = math.ldexp(cx - ax, -shift), math.ldexp(cy - ay, -shift)
        wx, wy = math.ldexp(cx - bx, -shift), math.ldexp(cy - by, -shift)
        sab, sbc, sca = ux * ux + uy * uy, wx * wx + wy * wy, vx * vx + vy * vy
        scross = ux * vy - uy * vx
        product = sab * sbc * sca
        cross_k = scross * scross * min(sab, sbc, sca)
    else:
        cross_k = cross * cross * shortest
    angle_bad = cross_k < sin2_bound * product
    area_bad = (max_area > 0.0 and area > max_area) or (local_area > 0.0 and area > local_area)
    if not area_bad and size_field.shape[0] > 0:
        h = _field_at(size_field, size_box, (ax + bx + cx) / 3.0, (ay + by + cy) / 3.0)
        area_bad = area > EQUILATERAL_AREA * h * h
    return angle_bad, area_bad, k, shortest


@helper
def _field_at(field, box, x, y):
    """Bilinear interpolation of field (ny, nx), sampled at box = [x0, y0, dx, dy] steps."""
    ny = field.shape[0]
    nx = field.shape[1]
    fx = (x - box[0]) / box[2] if box[2] > 0.0 else 0.0
    fy = (y - box[1]) / box[3] if box[3] > 0.0 else 0.0
    fx = min(max(fx, 0.0), nx - 1.0)
    fy = min(max(fy, 0.0), ny - 1.0)
    i = min(int(fx), nx - 2) if nx > 1 else 0
    j = min(int(fy), ny - 2) if ny > 1 else 0
    sx = fx - i
    sy = fy - j
    i1 = min(i + 1, nx - 1)
    j1 = min(j + 1, ny - 1)
    return ((1.0 - sx) * (1.0 - sy) * field[j, i] + sx * (1.0 - sy) * field[j, i1]
            + (1.0 - sx) * sy * field[j1, i] + sx * sy * field[j1, i1])


@helper
def _small_input_angle(edge_mark, t, k):
    """True if the smallest angle of triangle t (its shortest edge is 3t + k) lies between
    two constrained edges."""
    # the smallest angle is opposite the shortest edge, between the other two
    e0 = 3 * t
    return edge_mark[e0 + (k + 1) % 3] != 0 and edge_mark[e0 + (k + 2) % 3] != 0


@helper
def _in_segment_cluster(points, tri_vertex, t, k, vertex_segment, seg_ends, corner_angle, n_input, sin2):
    """True if t's shortest edge (3t + k) joins two vertices on different segments that
    meet at an input corner X below the angle bound (sin^2 of it: sin2), at equal
    distances from X (as concentric-shell splits place them). Such a skinny triangle sits
    inside the small angle at X; splitting it would only start a cascade towards X
    (Shewchuk's rule for segment clusters). corner_angle is empty if no input corner
    is below the bound."""
    if corner_angle.shape[0] == 0:
        return False  # no input corner is sharp enough to start a cluster
    e0 = 3 * t
    u = tri_vertex[e0 + k]
    v = tri_vertex[e0 + (k + 1) % 3]
    su = vertex_segment[u] if u < vertex_segment.shape[0] else -1
    sv = vertex_segment[v] if v < vertex_segment.shape[0] else -1
    if su <= 0 or sv <= 0 or su == sv:
        return False
    cluster_angle = math.asin(math.sqrt(sin2))
    for i in range(2):
        x = seg_ends[su, i]
        if x != seg_ends[sv, 0] and x != seg_ends[sv, 1]:
            continue
        if x >= n_input or not corner_angle[x] < cluster_angle:
            continue
        du = (points[u, 0] - points[x, 0]) ** 2 + (points[u, 1] - points[x, 1]) ** 2
        dv = (points[v, 0] - points[x, 0]) ** 2 + (points[v, 1] - points[x, 1]) ** 2
        if abs(du - dv) <= 1e-6 * max(du, dv):
            return True
    return False


STEINER_MIN = 2.0 ** -300  # steiner_point computes unscaled when the triangle's largest
STEINER_MAX = 2.0 ** 300  # coordinate difference lies in this range (~1e-90 to ~1e90)


@inlined_helper
def steiner_point(points, a, b, c, off_centre_factor):
    """Circumcentre of (a, b, c), or the off-centre when it is closer to the shortest edge.

    off_centre_factor = cot(bound / 2) / 2: the off-centre sits at this many shortest-edge
    lengths from the edge's midpoint, towards the circumcentre (0 disables off-centres).
    """
    # rotate so that (a, b) is the shortest edge
    lab = (points[b, 0] - points[a, 0]) ** 2 + (points[b, 1] - points[a, 1]) ** 2
    lbc = (points[c, 0] - points[b, 0]) ** 2 + (points[c, 1] - points[b, 1]) ** 2
    lca = (points[a, 0] - points[c, 0]) ** 2 + (points[a, 1] - points[c, 1]) ** 2
    if lbc < lab and lbc <= lca:
        a, b, c = b, c, a
    elif lca < lab and lca < lbc:
        a, b, c = c, a, b
    ax = points[a, 0]
    ay = points[a, 1]
    bx = points[b, 0] - ax
    by = points[b, 1] - ay
    cx = points[c, 0] - ax
    cy = points[c, 1] - ay
    # the numerators below are of degree 3 in the differences: they overflow beyond
    # ~1e102 and underflow below ~1e-102; outside that, compute on differences scaled by
    # one power of two (exact) and scale the centre back
    shift = 0
    big = max(abs(bx), abs(by), abs(cx), abs(cy))
    if not STEINER_MIN < big < STEINER_MAX:
        shift = math.frexp(big)[1]
        bx, by, cx, cy = math.ldexp(bx, -shift), math.ldexp(by, -shift), math.ldexp(cx, -shift), math.ldexp(cy, -shift)
    d = 2.0 * (bx * cy - by * cx)
    b2 = bx * bx + by * by
    c2 = cx * cx + cy * cy
    ux = (cy * b2 - by * c2) / d
    uy = (bx * c2 - cx * b2) / d
    if off_centre_factor > 0.0:
        mx = 0.5 * bx
        my = 0.5 * by
        dx = ux - mx
        dy = uy - my
        dist = math.sqrt(dx * dx + dy * dy)
        limit = off_centre_factor * math.sqrt(b2)
        if dist > limit:
            ux = mx + dx * (limit / dist)
            uy = my + dy * (limit / dist)
    if shift != 0:
        ux, uy = math.ldexp(ux, shift), math.ldexp(uy, shift)
    return ax + ux, ay + uy


# result codes of _walk_to
FOUND_IN = 0
FOUND_ON_EDGE = 1
FOUND_VERTEX = 2
BLOCKED = 3  # a constrained edge (or the hull) lies between the triangle and the point
WALK_LOST = 4


@inlined_helper
def _walk_to(points, tri_vertex, twin, edge_mark, t, px, py):
    """Straight walk from the centroid of triangle t towards (px, py), never crossing a
    constrained edge. Returns (code, half-edge): FOUND_IN (any half-edge of the holding
    triangle), FOUND_ON_EDGE (the edge holding the point), FOUND_VERTEX, BLOCKED (the
    constrained half-edge that stopped the walk), WALK_LOST."""
    a = tri_vertex[3 * t]
    b = tri_vertex[3 * t + 1]
    c = tri_vertex[3 * t + 2]
    gx = (points[a, 0] + points[b, 0] + points[c, 0]) / 3.0
    gy = (points[a, 1] + points[b, 1] + points[c, 1]) / 3.0
    came = -1
    for _ in range(tri_vertex.shape[0]):
        e0 = 3 * t
        chosen = -1
        fallback = -1
        zeros = 0
        zero_edge = -1
        for k in range(3):
            e = e0 + k
            if e == came:
                continue
            u = tri_vertex[e]
            v = tri_vertex[next_edge(e)]
            o = orient2d(points[u, 0], points[u, 1], points[v, 0], points[v, 1], px, py)
            if o < 0.0:
                # the point is beyond this edge; prefer the edge the line g -> p crosses
                ou = orient2d(gx, gy, px, py, points[u, 0], points[u, 1])
                ov = orient2d(gx, gy, px, py, points[v, 0], points[v, 1])
                if ou <= 0.0 and ov >= 0.0:
                    chosen = e
                    break
                if fallback < 0:
                    fallback = e
            elif o == 0.0:
                zeros += 1
                zero_edge = e
        if chosen < 0:
            chosen = fallback
        if chosen < 0:
            if zeros == 0:
                return FOUND_IN, e0
            if zeros == 1:
                return FOUND_ON_EDGE, zero_edge
            return FOUND_VERTEX, zero_edge
        if edge_mark[chosen] != 0:
            return BLOCKED, chosen
        f = twin[chosen]
        t = triangle_of(f)
        if is_ghost(tri_vertex, t):
            return BLOCKED, chosen
        came = f
    return WALK_LOST, -1


@inlined_helper
def _encroached_link(points, tri_vertex, twin, edge_mark, vertex_edge, p, hits, lens):
    """Subsegments in the link of vertex p (the boundary of its insertion cavity) that p
    encroaches: up to hits.shape[0] rows (u, v) written to ``hits``; returns the count."""
    px = points[p, 0]
    py = points[p, 1]
    start = vertex_edge[p]
    e = start
    n_hits = 0
    for _ in range(tri_vertex.shape[0]):
        opposite = next_edge(e)  # e leaves p; the edge of its triangle across from p
        if edge_mark[opposite] != 0 and n_hits < hits.shape[0]:
            u = tri_vertex[opposite]
            v = tri_vertex[next_edge(opposite)]
            if _encroaches(points[u, 0], points[u, 1], points[v, 0], points[v, 1], px, py, lens):
                hits[n_hits, 0] = u
                hits[n_hits, 1] = v
                n_hits += 1
        e = twin[prev_edge(e)]
        if e == start:
            break
    return n_hits


@inlined_helper
def _encroached_in_holder(points, tri_vertex, twin, edge_mark, in_triangle, e, px, py, lens):
    """A subsegment of the triangle holding (px, py) (in_triangle: any half-edge e of it;
    else the unconstrained edge e holding the point, and both its triangles) that the
    point encroaches (see _encroaches), as a half-edge; -1 if none."""
    for side in range(1 if in_triangle else 2):
        t = triangle_of(e if side == 0 else twin[e])
        for h in range(3 * t, 3 * t + 3):
            if edge_mark[h] == 0:
                continue
            u = tri_vertex[h]
            v = tri_vertex[next_edge(h)]
            if _encroaches(points[u, 0], points[u, 1], points[v, 0], points[v, 1], px, py, lens):
                return h
    return -1


@helper
def _undo_insertion(tri_vertex, twin, edge_mark, vertex_edge, stack, n_log, in_triangle, t, e, f, n_tri):
    """Take out the vertex just inserted: undo the n_log flips logged at the end of
    ``stack`` (the last first), then the split of triangle t (in_triangle) or of the edge
    e with old twin f, whose new triangles are n_tri and n_tri + 1. Every slot gets back
    its old contents, so queued entries stay valid; vertex_edge is repaired."""
    top = stack.shape[0]
    for k in range(n_log, 0, -1):
        h = stack[top - k]
        unflip(tri_vertex, twin, edge_mark, h)
        set_vertex_edges_after_flip(tri_vertex, vertex_edge, h, twin[h])
    if in_triangle:
        uninsert_in_triangle(tri_vertex, twin, edge_mark, t, n_tri, n_tri + 1)
        for h in range(3 * t, 3 * t + 3):
            set_vertex_edge(tri_vertex, vertex_edge, h)
    else:
        unsplit_edge(tri_vertex, twin, edge_mark, e, f, n_tri, n_tri + 1)
        set_vertex_edges_after_flip(tri_vertex, vertex_edge, e, f)


@kernel
def area_demand(points, tri_vertex, n_tri, live, region_area, max_area, use_region, field_min):
    """Sum over live triangles (live[t] == LIVE; carving's ALIVE is the same value) of
    area / (the smallest area bound that applies to it): about the number of triangles
    the area bounds ask for (0 without bounds). max_area
    global (<= 0: none); region_area (n_tri,) per triangle (used if use_region, <= 0:
    none); field_min the size field's smallest value (<= 0: no field)."""
    total = 0.0
    for t in range(n_tri):
        if live[t] != LIVE:
            continue
        bound = np.inf
        if max_area > 0.0:
            bound = max_area
        if use_region and region_area[t] > 0.0:
            bound = min(bound, region_area[t])
        if field_min > 0.0:
            bound = min(bound, field_min)
        if bound == np.inf:
            continue
        a = tri_vertex[3 * t]
        b = tri_vertex[3 * t + 1]
        c = tri_vertex[3 * t + 2]
        cross = ((points[b, 0] - points[a, 0]) * (points[c, 1] - points[a, 1])
                 - (points[b, 1] - points[a, 1]) * (points[c, 0] - points[a, 0]))
        total += 0.5 * abs(cross) / bound
    return total


@helper
def _encroached_initially(points, tri_vertex, twin, edge_mark, state, n_tri, lens, enc):
    """Write the subsegments encroached by the opposite vertex of a live triangle into
    enc (room for every constrained half-edge); returns their count."""
    n_enc = 0
    for e in range(3 * n_tri):
        if edge_mark[e] == 0 or state[triangle_of(e)] != LIVE:
            continue
        if _encroached_half(points, tri_vertex, twin, e, lens):
            enc[n_enc, 0] = tri_vertex[e]
            enc[n_enc, 1] = tri_vertex[next_edge(e)]
            n_enc += 1
    return n_enc


@helper
def _queue_initially(points, tri_vertex, edge_mark, state, max_area_of, n_tri, sin2, max_area, use_local_area,
                     entries, meta, scales, size_field, size_box, vertex_segment, seg_ends, cluster_corners, n_input):
    """Set the reference lengths (see SCALE_*) and queue the bad live triangles; the
    caller keeps room for n_tri pushes."""
    longest = 0.0
    longest_segment = 0.0
    for t in range(n_tri):
        if state[t] == LIVE:
            for k in range(3):
                u = tri_vertex[3 * t + k]
                v = tri_vertex[3 * t + (k + 1) % 3]
                square = (points[u, 0] - points[v, 0]) ** 2 + (points[u, 1] - points[v, 1]) ** 2
                longest = max(longest, square)
                if edge_mark[3 * t + k] != 0:
                    longest_segment = max(longest_segment, square)
    scales[SCALE_INV_REF2] = 1.0 / longest if longest > 0.0 else 1.0
    if longest_segment == 0.0:
        longest_segment = longest
    scales[SCALE_SHELL_UNIT] = math.sqrt(longest_segment) if longest_segment > 0.0 else 1.0
    for t in range(n_tri):
        if state[t] == LIVE:
            _queue_if_bad(points, tri_vertex, edge_mark, max_area_of, t, sin2, max_area, use_local_area,
                          entries, meta, scales, size_field, size_box, vertex_segment, seg_ends, cluster_corners, n_input)


@helper
def _set_vertex_edges(tri_vertex, n_tri, vertex_edge):
    """One outgoing half-edge per vertex, preferring real triangles to ghosts."""
    for e in range(3 * n_tri):
        v = tri_vertex[e]
        if v >= 0 and (vertex_edge[v] < 0 or not is_ghost(tri_vertex, triangle_of(e))):
            vertex_edge[v] = e


@kernel(polls="progress")
def refine_carved(points, attrs, n_points, tri_vertex, twin, edge_mark, n_tri, carve_state,
                  region, max_area_of, min_angle, max_area, use_local_area, max_steiner,
                  no_steiner, conforming, size_field, size_box, progress):
    """Refine a carved CDT: what refine needs prepared, then refine, in one call.

    As refine, except: no n_input (every vertex before refinement counts as one, the
    crossings of segments too); carve_state (n_tri,) int64 carving's states (ALIVE = 1 =
    LIVE); region, max_area_of (n_tri,) float64; no seg_ends and corner angles (computed
    here from the constrained edges, see _number_subsegments); no budget (a generous
    safety limit on Steiner points is derived here from the area bounds: the triangles
    they imply x8, plus 200 per vertex for grading towards small features; refine widens
    it once to what the features ask for when it runs out). The arrays
    are resized up front for the mesh the area and angle bounds lead one to expect
    (growth by doubling copies everything). Returns refine's results and, last, the number of
    triangles the area bounds ask for (status TOO_MANY_TRIANGLES, nothing refined, if
    that is more than the arrays can index, or if refinement reached that limit: then it
    is the limit, 2 MEMORY_LIMIT, the mesh needs more), and the count of triangles left
    below the angle bound with a vertex of the first (-1: none; _below_angle_bound).
    """
    n_all = points.shape[0]
    # Refinement works on subsegments: every constrained edge gets an id of its own, with
    # its endpoints in seg_ends, so that the vertices where segments cross (and input
    # vertices on a segment) are corners like segment ends. Concentric shells and the
    # segment-cluster rule then protect a small angle at a crossing too; with the input
    # segments' ids its angle was unknown, and splits cascaded into it (16x Triangle's
    # triangles on a random set of crossing segments at -q). The ids go back at the end.
    pieces, source = _number_subsegments(tri_vertex, twin, edge_mark, n_tri)
    seg_ends = np.zeros((pieces.shape[0] + 1, 2), dtype=np.int64)
    seg_ends[1:] = pieces
    # (the angles are compared with SHELL_CORNER and with the bound itself)
    corner_angle = corner_angles(points, pieces, n_points, tri_vertex, n_tri, carve_state,
                                 min(math.pi, max(SHELL_CORNER, math.radians(min_angle))))
    field_min = -1.0
    if size_field.size:
        field_min = max(EQUILATERAL_AREA * size_field.min() ** 2, 1e-300)
    by_area = area_demand(points, tri_vertex, n_tri, carve_state, max_area_of, max_area, use_local_area, field_min)
    if 1.5 * by_area > MAX_TRIANGLES:
        _restore_segment_ids(edge_mark, n_tri, source)
        return (points, attrs, n_points, tri_vertex, twin, edge_mark, n_tri, np.zeros(0, dtype=np.int8), region,
                max_area_of, 0, TOO_MANY_TRIANGLES, 0, -1, 0, -1, 1.5 * by_area, 0, -1)
    budget = int(min(8 * by_area + 200 * (n_all + 1000), MEMORY_LIMIT))
    # a mesh meeting the area bounds has about 1.5 x by_area triangles, half as many vertices
    expected = n_all + 0.8 * by_area
    if min_angle > 0.0:
        expected = max(expected, 3.0 * n_all)  # random points at -q30: x2.7
    extra = max(int(min(expected, 5e7)) - n_all, 0)
    capacity_t = tri_vertex.shape[0] // 3 + 2 * extra
    points = _grown_rows(points, n_points, n_all + extra)
    attrs = _grown_rows(attrs, n_points, n_all + extra)
    tri_vertex = _grown_rows(tri_vertex, 3 * n_tri, 3 * capacity_t)
    twin = _grown_rows(twin, 3 * n_tri, 3 * capacity_t)
    edge_mark = _grown_rows(edge_mark, 3 * n_tri, 3 * capacity_t)
    live = np.zeros(capacity_t, dtype=np.int8)  # 1 byte a triangle: read at random, stays in cache
    for t in range(n_tri):
        live[t] = carve_state[t] == LIVE
    region = _grown_filled(region, n_tri, capacity_t, 0.0)
    max_area_of = _grown_filled(max_area_of, n_tri, capacity_t, -1.0)
    # (the vertices before refinement, crossings included, are the corners: n_points)
    result = refine(points, attrs, n_points, n_points, tri_vertex, twin, edge_mark, n_tri, live, region,
                    max_area_of, seg_ends, corner_angle, min_angle, max_area, use_local_area, max_steiner,
                    no_steiner, conforming, budget, size_field, size_box, progress)
    _restore_segment_ids(result[5], result[6], source)
    if result[11] == TOO_MANY_TRIANGLES:
        return result + (max(1.5 * by_area, 2.0 * MEMORY_LIMIT), 0, -1)
    n_below, below_at = _below_angle_bound(result[0], result[3], result[7], result[6], min_angle, size_field,
                                           size_box)
    return result + (1.5 * by_area, n_below, below_at)


@helper
def _below_angle_bound(points, tri_vertex, live, n_tri, min_angle, size_field, size_box):
    """(count, a vertex of the first) of the live triangles that refinement's own angle
    test still finds below min_angle degrees: what it left (small input angles, precision
    limits, cascade stops, -S, -Y), so that the caller can say so. (0, -1) without a bound."""
    if min_angle <= 0.0:
        return 0, -1
    sin_bound = math.sin(math.radians(min_angle))
    count = 0
    first = -1
    for t in range(n_tri):
        if live[t] == 0:
            continue
        a = tri_vertex[3 * t]
        if _is_bad(points, a, tri_vertex[3 * t + 1], tri_vertex[3 * t + 2], sin_bound * sin_bound, -1.0, -1.0,
                   size_field, size_box)[0]:
            if count == 0:
                first = a
            count += 1
    return count, first


@kernel
def _number_subsegments(tri_vertex, twin, edge_mark, n_tri):
    """Give each constrained edge (both half-edges) its own id 1, 2, ... in edge_mark.
    Returns its endpoints (k, 2) int64 (row i: id i + 1) and its former id (k,) int64."""
    count = 0
    for e in range(3 * n_tri):
        if edge_mark[e] != 0 and e < twin[e]:
            count += 1
    pieces = np.empty((count, 2), dtype=np.int64)
    source = np.empty(count, dtype=np.int64)
    k = 0
    for e in range(3 * n_tri):
        f = twin[e]
        if edge_mark[e] != 0 and e < f:
            pieces[k, 0] = tri_vertex[e]
            pieces[k, 1] = tri_vertex[next_edge(e)]
            source[k] = edge_mark[e]
            k += 1
            edge_mark[e] = k
            edge_mark[f] = k
    return pieces, source


@helper
def _restore_segment_ids(edge_mark, n_tri, source):
    """Undo _number_subsegments: each constrained half-edge gets its segment's id back."""
    for e in range(3 * n_tri):
        if edge_mark[e] != 0:
            edge_mark[e] = source[edge_mark[e] - 1]


@helper
def _count_marked(edge_mark, n_tri):
    """Constrained half-edges among the first n_tri triangles."""
    count = 0
    for e in range(3 * n_tri):
        if edge_mark[e] != 0:
            count += 1
    return count


@helper
def _any_below(values, n, bound):
    """True if one of values[:n] is below bound (without the temporary array of
    ``(values[:n] < bound).any()``)."""
    for i in range(n):
        if values[i] < bound:
            return True
    return False


@helper
def _any_other_than(values, n, default):
    """True if one of values[:n] differs from default."""
    for i in range(n):
        if values[i] != default:
            return True
    return False


@kernel
def _grown_rows(arr, used, rows):
    """arr with room for ``rows`` rows (the first ``used`` copied, the rest uninitialised)."""
    if rows <= arr.shape[0]:
        return arr
    out = np.empty((rows,) + arr.shape[1:], dtype=arr.dtype)
    out[:used] = arr[:used]
    return out


@kernel
def _grown_filled(arr, used, size, fill):
    """(size,) copy of the 1-d arr's first ``used`` entries, the rest set to fill."""
    out = np.full(size, fill, dtype=arr.dtype)
    out[:used] = arr[:used]
    return out


@kernel
def refine(points, attrs, n_points, n_input, tri_vertex, twin, edge_mark, n_tri,
           state, region, max_area_of, seg_ends, corner_angle,
           min_angle, max_area, use_local_area, max_steiner, no_steiner, conforming, budget,
           size_field, size_box, progress):
    """Refine a carved CDT in place (arrays may be replaced when they grow).

    points (cap, 2) float64 with n_points used (internal numbering; the first n_input are
    the vertices before refinement, the corners of the subsegments); attrs (cap, na)
    float64 vertex attributes (interpolated linearly for new vertices);
    tri_vertex/twin/edge_mark: half-edge arrays with n_tri triangles; state (n_tri,) int8
    (1 = live); region (n_tri,) float64; max_area_of (n_tri,) float64 (<= 0: none);
    seg_ends (s + 1, 2) int64 endpoints of segment id (row 0 unused); corner_angle
    (n_input,) float64: smallest angle (radians) between two subsegments at each of
    those vertices (inf: fewer than two, or none narrower than both the bound and 60
    degrees); min_angle degrees (0: no quality test); max_area global (<= 0: none);
    use_local_area: honour max_area_of; max_steiner (< 0: none); no_steiner 0/1/2
    (-Y: no splits of boundary segments / -YY: of any segment); conforming 0/1/2 (1, -D:
    split every encroached subsegment even without -q; 2, -s: split every subsegment that
    is not a Delaunay edge, which is all -s asks for without -q); budget: the safety limit on Steiner
    points (the caller estimates it from the area bounds; widened once here, see the
    module docstring); size_field (ny, nx) float64
    mesh sizes h sampled on a regular grid with origin and steps size_box = [x0, y0, dx,
    dy] (shape (0, 0): none), interpolated at triangle centroids (area bound
    EQUILATERAL_AREA h**2); progress (2,) int64:
    the kernel writes the Steiner count to progress[0] now and then and stops with
    INTERRUPTED when another thread sets progress[1] (the kernel releases the GIL).

    Returns (points, attrs, n_points, tri_vertex, twin, edge_mark, n_tri, state, region,
    max_area_of, n_steiner, status, n_limited, limited_at, n_relaxed, relaxed_at):
    n_limited Steiner points were not placed because the feature they were to resolve is
    below double precision (the goals are unmet there), the first next to vertex
    limited_at (-1: none); n_relaxed bad triangles were left because splitting them could
    only continue a cascade (rule 4 of the module docstring), the first with vertex
    relaxed_at (-1: none).
    """
    sin_bound = math.sin(math.radians(min_angle)) if min_angle > 0.0 else 0.0
    sin2 = sin_bound * sin_bound
    # 98% of the distance at which the new triangle's angle at the Steiner point equals
    # the bound: at exactly 100% rounding leaves many new triangles a hair below the
    # bound, to be refined again (measured: 1.6x the triangles at q30, against 1.06x).
    off = 0.49 / math.tan(math.radians(min_angle) / 2.0) if min_angle > 0.0 else 0.0
    vertex_edge = np.full(points.shape[0], -1, dtype=np.int64)
    vertex_segment = np.full(points.shape[0], -1, dtype=np.int32)  # segment a Steiner vertex lies on
    # The segment-cluster test needs an input corner below the angle bound; without one
    # it is skipped (it reads vertex_segment at random places: 3% of the time on point sets).
    cluster_angle = math.asin(sin_bound)
    cluster_corners = corner_angle
    if not _any_below(corner_angle, n_input, cluster_angle):
        cluster_corners = corner_angle[:0]
    _set_vertex_edges(tri_vertex, n_tri, vertex_edge)
    # The flip stack (and the undo log at its end) needs 3 slots a triangle: sized for the
    # triangle arrays' capacity, so that it only grows when they do (sized for the
    # current count, it stopped the loop three times on face.poly to grow).
    stack = np.empty(tri_vertex.shape[0] + 64, dtype=np.int64)
    hits = np.empty((16, 2), dtype=np.int64)  # encroached subsegments of one Steiner point
    has_quality = min_angle > 0.0
    # conforming: 0 none, 1 -D (every subsegment Gabriel), 2 -s (every subsegment a
    # Delaunay edge: lens -1 selects that test where no angle bound asks for more)
    split_to_delaunay = conforming == 2
    conforming = conforming == 1
    lens = math.cos(2.0 * math.radians(min_angle)) if has_quality and not conforming else 0.0
    if split_to_delaunay and not has_quality:
        lens = -1.0
    # Encroachment matters for the angle guarantee (-q) and for -D; with area bounds
    # alone only a Steiner point beyond a segment forces a split (as in Triangle).
    check_segments = has_quality or conforming or split_to_delaunay

    # initial queues (filled by helpers: as loops here, the arrays reassigned around them
    # would be reference-counted at every iteration)
    # subsegments to split, as (u, v); room for every constrained half-edge at the start
    enc = np.empty((4 * ROOM + (_count_marked(edge_mark, n_tri) if check_segments else 0), 2), dtype=np.int64)
    n_enc = _encroached_initially(points, tri_vertex, twin, edge_mark, state, n_tri, lens, enc) if check_segments else 0
    # The initial n_tri pushes fill at most n_tri / BLOCK blocks plus one started block
    # per class, and never more than one block each (for small meshes the smaller bound:
    # the other is a 160 KB allocation, beyond malloc's mmap threshold, on every call);
    # then the ROOM the loop wants free before it starts (else it would stop to grow).
    # Entries are (t, a, b, c), so that stale ones are recognised.
    entries, meta = _queue_new(min(n_tri, n_tri // BLOCK + N_BUCKETS + 1) + ROOM)
    scales = np.zeros(N_SCALES)
    _queue_initially(points, tri_vertex, edge_mark, state, max_area_of, n_tri, sin2, max_area, use_local_area,
                     entries, meta, scales, size_field, size_box, vertex_segment, seg_ends, cluster_corners, n_input)

    if max_steiner >= 0:
        budget = max_steiner
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    counters[C_POINTS] = n_points
    counters[C_TRI] = n_tri
    counters[C_ENC] = n_enc
    counters[C_PENDING] = -1
    counters[C_LIMITED_AT] = -1
    counters[C_RELAXED_AT] = -1
    # the input features, for the cascade stop (see CASCADE)
    grid_box, grid_dims, grid_start, grid_items, grid_upper = feature_grid(points, n_input, seg_ends)
    # Regional attributes and area bounds are copied to every new triangle; when all are
    # at their defaults (0, -1: the fill of the arrays' headroom) the copies are skipped
    # (the loop gets empty arrays): they read the parent triangle's entries at random.
    keep_region = _any_other_than(region, n_tri, 0.0)
    keep_area = _any_other_than(max_area_of, n_tri, -1.0)
    if not keep_area:
        use_local_area = False
    widened = False
    # The loop runs in a helper that never allocates (so it carries no reference counts:
    # as a loop in this function, the arrays that may be replaced when they grow cost 40
    # atomic increments and decrements per Steiner point). It returns NEED_ROOM before an
    # insertion that would not fit; the arrays grow here and it resumes.
    while True:
        loop_region = region if keep_region else region[:0]
        loop_max_area = max_area_of if keep_area else max_area_of[:0]
        status = _refine_loop(
            points, attrs, n_input, tri_vertex, twin, edge_mark, state, loop_region, loop_max_area,
            vertex_edge, vertex_segment, entries, meta, scales, enc, stack, hits,
            seg_ends, corner_angle, cluster_corners, sin2, off, lens, has_quality, check_segments, max_area,
            use_local_area, max_steiner, no_steiner, budget, size_field, size_box, progress, counters,
            grid_box, grid_dims, grid_start, grid_items, grid_upper)
        if status == STOPPED and not widened and max_steiner < 0:
            # The first budget ran out: widen it to the one the features ask for (see
            # geometric_budget), computed only now (a walk along every segment), once.
            widened = True
            wider = geometric_budget(points, n_input, seg_ends, grid_box, grid_dims, grid_start, grid_items,
                                     budget, MEMORY_LIMIT)
            if wider > budget:
                budget = wider
                continue
        if status == STOPPED and budget >= MEMORY_LIMIT:
            status = TOO_MANY_TRIANGLES  # not a bug: the mesh is too large for the arrays
        if status != NEED_ROOM:
            break
        n_points = counters[C_POINTS]
        n_tri = counters[C_TRI]
        n_enc = counters[C_ENC]
        tri_vertex, twin, edge_mark, state, region, max_area_of = _grow_tri_data(
            tri_vertex, twin, edge_mark, state, region, max_area_of, n_tri, 2)
        points, attrs = _grow_points(points, attrs, n_points)
        vertex_edge = _grow_1d(vertex_edge, n_points + 1, -1)
        vertex_segment = _grow_1d(vertex_segment, n_points + 1, -1)
        if stack.shape[0] < 3 * (n_tri + 2) + 16:
            stack = np.empty(tri_vertex.shape[0] + 64, dtype=np.int64)
        p = counters[C_PENDING]
        room = ROOM
        if p >= 0:
            room += _degree(tri_vertex, twin, vertex_edge, p)
        entries = _queue_reserve(entries, meta, room)
        enc = _grow_2d(enc, n_enc + room)
        # (the loop examines the pending vertex's star when it resumes)
    if meta[Q_OVERFLOW] != 0:
        status = STOPPED  # a push found no room: cannot happen, the loop checks room first
    return (points, attrs, counters[C_POINTS], tri_vertex, twin, edge_mark, counters[C_TRI], state, region,
            max_area_of, counters[C_STEINER], status, counters[C_LIMITED], counters[C_LIMITED_AT],
            counters[C_RELAXED], counters[C_RELAXED_AT])


NEED_ROOM = -1
ROOM = 64  # queue and encroachment-list slots the loop keeps free beyond a star's degree
# layout of the loop's counters (kept in an array so that the loop can resume)
C_POINTS = 0
C_TRI = 1
C_ENC = 2
C_STEINER = 3
C_ROUNDS = 4
C_PENDING = 5  # vertex inserted whose star is not examined yet (-1: none)
C_PENDING_U = 6
C_PENDING_V = 7
C_PENDING_RETRY = 8
C_LIMITED = 9  # Steiner points refused at the precision limit (_note_precision_limit)
C_LIMITED_AT = 10  # the vertex next to the first of them
C_RELAXED = 11  # bad triangles left because splitting them could only continue a cascade
C_RELAXED_AT = 12  # a vertex of the first of them
N_COUNTERS = 13
# Lengths refinement measures by (scales, set by _queue_initially), so that an input
# scaled by any factor is refined as the original is, not only by powers of two:
SCALE_INV_REF2 = 0  # 1 / the squared length of the longest live edge at the start (the queue's classes)
# The unit whose power-of-two multiples are the concentric shells: the longest subsegment
# at the start (else the longest edge). So shells scale with the input, and where
# segments are halved into powers of two of it anyway (a square) the shells are the
# midpoints: with the longest edge (the square's diagonal) as the unit they were not, and
# the unit square -pq30a1e-6 lost its regular mesh (1.5x the triangles, 2.7x the time).
SCALE_SHELL_UNIT = 1
N_SCALES = 2


@helper
def _degree(tri_vertex, twin, vertex_edge, p):
    """Number of triangles (ghosts included) around vertex p."""
    start = vertex_edge[p]
    e = start
    count = 0
    for _ in range(tri_vertex.shape[0]):
        count += 1
        e = twin[prev_edge(e)]
        if e == start:
            break
    return count


@inlined_helper
def _after_insertion(points, tri_vertex, twin, edge_mark, state, max_area_of, vertex_edge, vertex_segment,
                     entries, meta, scales, enc, n_enc, p, split_u, split_v, retry_bad, sin2, max_area,
                     use_local_area, check_segments, lens, size_field, size_box, seg_ends, corner_angle,
                     n_input):
    """Queue what the new vertex p changed: the bad triangles of its star, the subsegments
    it encroaches, for a segment split (p between split_u and split_v, split_u >= 0) the
    two new subsegments if encroached, and the bad triangle retry_bad (>= 0) again if it
    survived. The caller keeps room for degree(p) + ROOM entries. Returns the new n_enc."""
    n_enc, half_u, half_v = _examine_star(
        points, tri_vertex, twin, edge_mark, state, max_area_of, vertex_edge, p,
        sin2, max_area, use_local_area, check_segments, entries, meta, scales, enc, n_enc, lens,
        size_field, size_box, vertex_segment, seg_ends, corner_angle, n_input, split_u, split_v)
    if split_u >= 0:
        # the two halves of the split subsegment, if encroached (found on the star's walk)
        for other, h in ((split_u, half_u), (split_v, half_v)):
            if h < 0:
                continue
            g = twin[h]
            if (state[triangle_of(h)] == LIVE and _encroached_half(points, tri_vertex, twin, h, lens)) or (
                    state[triangle_of(g)] == LIVE and _encroached_half(points, tri_vertex, twin, g, lens)):
                n_enc = _push_encroached(enc, n_enc, meta, p, other)
    if retry_bad >= 0 and state[retry_bad] == LIVE:
        # the bad triangle may have survived the split: queue it again (a stale entry is
        # skipped when popped)
        _queue_if_bad(points, tri_vertex, edge_mark, max_area_of, retry_bad, sin2, max_area,
                      use_local_area, entries, meta, scales, size_field, size_box,
                      vertex_segment, seg_ends, corner_angle, n_input)
    return n_enc


@inlined_helper
def _push_encroached(enc, n_enc, meta, u, v):
    """Append subsegment (u, v) to the encroached list; on no room set meta[Q_OVERFLOW]."""
    if n_enc >= enc.shape[0]:
        meta[Q_OVERFLOW] = 1
        return n_enc
    enc[n_enc, 0] = u
    enc[n_enc, 1] = v
    return n_enc + 1


@inlined_helper
def _star_fits(tri_vertex, twin, vertex_edge, p, entries, meta, enc, n_enc):
    """True if the queues have room for everything _after_insertion may push for p."""
    room = min(_queue_room(entries, meta), enc.shape[0] - n_enc)
    if room >= 16 * ROOM:
        return True  # no need to count: stars that large do not occur in quality meshes
    return room >= _degree(tri_vertex, twin, vertex_edge, p) + ROOM


@helper
def _refine_loop(points, attrs, n_input, tri_vertex, twin, edge_mark, state, region, max_area_of,
                 vertex_edge, vertex_segment, entries, meta, scales, enc, stack, hits,
                 seg_ends, corner_angle, cluster_corners, sin2, off, lens, has_quality, check_segments, max_area,
                 use_local_area, max_steiner, no_steiner, budget, size_field, size_box, progress, counters,
                 grid_box, grid_dims, grid_start, grid_items, grid_upper):
    """The refinement loop of ``refine`` on fixed arrays; returns a status, or NEED_ROOM
    (with the state saved in ``counters``) when an array is too small for the next step."""
    n_points = counters[C_POINTS]
    n_tri = counters[C_TRI]
    n_enc = counters[C_ENC]
    n_steiner = counters[C_STEINER]
    rounds = counters[C_ROUNDS]
    status = DONE
    # (see CANDIDATE_LENS; -D and -s keep theirs)
    candidate_lens = min(lens, CANDIDATE_LENS) if lens > 0.0 else lens
    # the domain's size, for _across_rounding: the longest edge refinement started from
    extent = 1.0 / math.sqrt(scales[SCALE_INV_REF2])
    # the cascade test's grid as scalars, and the size the global area bound asks for
    grid_x0 = grid_box[0]
    grid_y0 = grid_box[1]
    grid_inv_h = 1.0 / grid_box[2]
    grid_nx = grid_dims[0]
    grid_ny = grid_dims[1]
    # (feature sizes are at most the grid's diagonal: a cascade test below it never fires,
    # and most Steiner points of small inputs are not below it)
    area_size = min(1.52 * math.sqrt(max_area) if max_area > 0.0 else math.inf, grid_box[3])
    while n_enc > 0 or meta[Q_COUNT] > 0 or counters[C_PENDING] >= 0:
        if (3 * (n_tri + 2) > tri_vertex.shape[0] or n_tri + 2 > state.shape[0]
                or 0 < region.shape[0] < n_tri + 2 or 0 < max_area_of.shape[0] < n_tri + 2
                or n_points + 1 > points.shape[0]
                or n_points + 1 > attrs.shape[0] or n_points + 1 > vertex_edge.shape[0]
                or n_points + 1 > vertex_segment.shape[0] or stack.shape[0] < 3 * (n_tri + 2) + 16
                or n_enc + ROOM > enc.shape[0] or _queue_room(entries, meta) < ROOM):
            status = NEED_ROOM
            break
        if counters[C_PENDING] >= 0:
            # resumed after the arrays grew: the star of the vertex inserted last is
            # examined now (here, not by the caller: one copy of _after_insertion)
            inserted = counters[C_PENDING]
            split_u = counters[C_PENDING_U]
            split_v = counters[C_PENDING_V]
            retry_bad = counters[C_PENDING_RETRY]
            counters[C_PENDING] = -1
        else:
            rounds += 1
            if max_steiner >= 0 and n_steiner >= max_steiner:
                status = STEINER_LIMIT
                break
            if n_steiner > budget or rounds > 20 * budget + 100000:
                status = STOPPED
                break
            if (rounds & 4095) == 0:
                # report progress; the caller may ask to stop (Ctrl-C) through the same array
                progress[0] = n_steiner
                if progress[1] != 0:
                    status = INTERRUPTED
                    break
            split_u = -1
            split_v = -1
            split_e = -1  # the half-edge split_u -> split_v when known (else found below)
            retry_bad = -1
            inserted = -1  # the vertex this round inserts (its star is examined at the end)
            if n_enc > 0:
                n_enc -= 1
                split_u = enc[n_enc, 0]
                split_v = enc[n_enc, 1]
            else:
                t, a, b, c = _queue_pop(entries, meta)
                if tri_vertex[3 * t] != a or tri_vertex[3 * t + 1] != b or tri_vertex[3 * t + 2] != c:
                    continue  # stale: the triangle was changed since it was queued
                # (only live triangles are queued, and live triangles stay live)
                if _below_resolution(points, a, b, c):
                    _note_precision_limit(counters, a)
                    continue
                px, py = steiner_point(points, a, b, c, off if has_quality else 0.0)
                if not (math.isfinite(px) and math.isfinite(py)):
                    # the triangle is flat to rounding: its circumcentre overflowed (a walk
                    # towards NaN would end "inside" the first triangle it tried)
                    _note_precision_limit(counters, a)
                    continue
                # (the cheap part of the cascade test inline: the call passes a dozen arrays)
                cascade_r = CASCADE * math.sqrt(min((px - points[a, 0]) ** 2 + (py - points[a, 1]) ** 2,
                                                    (px - points[b, 0]) ** 2 + (py - points[b, 1]) ** 2,
                                                    (px - points[c, 0]) ** 2 + (py - points[c, 1]) ** 2))
                cell = (min(max(int((py - grid_y0) * grid_inv_h), 0), grid_ny - 1) * grid_nx
                        + min(max(int((px - grid_x0) * grid_inv_h), 0), grid_nx - 1)) if cascade_r < area_size else 0
                if has_quality and cascade_r < area_size and (grid_upper[cell] < 0.0 or cascade_r < grid_upper[cell]) and _continues_cascade(
                        points, a, b, c, t, px, py, n_input, seg_ends, grid_box, grid_dims, grid_start,
                        grid_items, grid_upper, max_area, max_area_of, use_local_area, size_field, size_box):
                    if counters[C_RELAXED] == 0:
                        counters[C_RELAXED_AT] = a
                    counters[C_RELAXED] += 1
                    continue
                code, e = _walk_to(points, tri_vertex, twin, edge_mark, t, px, py)
                held = -1
                if (check_segments or no_steiner == 0) and (
                        code == FOUND_IN or (code == FOUND_ON_EDGE and edge_mark[e] == 0)):
                    held = _encroached_in_holder(points, tri_vertex, twin, edge_mark, code == FOUND_IN, e, px, py,
                                                 candidate_lens if check_segments else FLAT_LENS)
                if code == BLOCKED or (code == FOUND_ON_EDGE and edge_mark[e] != 0):
                    # a subsegment lies between t and the Steiner point, or the point falls on
                    # one: split that instead
                    split_e = e
                elif held >= 0:
                    # the point encroaches a subsegment of the triangle(s) holding it: that edge
                    # is surely on its cavity's boundary, so the insertion below would only be
                    # undone; split the subsegment now
                    split_e = held
                if split_e >= 0:
                    split_u = tri_vertex[split_e]
                    split_v = tri_vertex[next_edge(split_e)]
                    retry_bad = t
                elif code == FOUND_IN or code == FOUND_ON_EDGE:
                    # Insert the Steiner point; if it encroaches a subsegment on the boundary of
                    # its cavity (now the link of p), take it out again and split those instead
                    # (Ruppert). Encroachment is rare away from segments, so inserting first and
                    # undoing is cheaper than previewing every cavity.
                    p = n_points
                    points[p, 0] = px
                    points[p, 1] = py
                    tt = triangle_of(e)
                    f_old = twin[e]
                    if attrs.shape[1] > 0:
                        _interpolate_attrs(points, attrs, tri_vertex, tt, p)
                    if code == FOUND_IN:
                        _insert_point(tri_vertex, twin, edge_mark, state, region, max_area_of,
                                      vertex_edge, tt, p, n_tri)
                        stack[0] = 3 * tt
                        stack[1] = 3 * n_tri
                        stack[2] = 3 * (n_tri + 1)
                        n_stack = 3
                    else:
                        n_stack = _split_point(tri_vertex, twin, edge_mark, state, region, max_area_of,
                                               vertex_edge, e, p, n_tri, stack)
                    _, n_log = legalize(points, tri_vertex, twin, edge_mark, stack, n_stack, vertex_edge, check_segments)
                    n_hit = 0
                    if check_segments:
                        n_hit = _encroached_link(points, tri_vertex, twin, edge_mark, vertex_edge, p, hits,
                                                 candidate_lens)
                    if n_hit > 0:
                        _undo_insertion(tri_vertex, twin, edge_mark, vertex_edge, stack, n_log, code == FOUND_IN,
                                        tt, e, f_old, n_tri)
                        vertex_edge[p] = -1
                        # split the encroached subsegments (the first now, the others queued)
                        for i in range(1, n_hit):
                            n_enc = _push_encroached(enc, n_enc, meta, hits[i, 0], hits[i, 1])
                        split_u = hits[0, 0]
                        split_v = hits[0, 1]
                        retry_bad = t
                    else:
                        n_points += 1
                        n_steiner += 1
                        n_tri += 2
                        inserted = p
                else:
                    continue  # the point coincides with a vertex, or the walk failed: give up on t
            if inserted < 0 and split_u < 0:
                continue
            if inserted < 0:
                # --- split the subsegment (split_u, split_v) if it still exists and is allowed
                e = split_e if split_e >= 0 else find_edge(tri_vertex, twin, vertex_edge, split_u, split_v)
                if e < 0 or edge_mark[e] == 0:
                    continue
                f = twin[e]
                live_e = state[triangle_of(e)] == LIVE
                live_f = state[triangle_of(f)] == LIVE
                # a live side's apex on a constrained edge within rounding of this one's line
                # (see _across_rounding)
                near_e = live_e and _across_rounding(points, tri_vertex, twin, edge_mark, vertex_edge,
                                                     vertex_segment, n_input, e, extent)
                near_f = live_f and _across_rounding(points, tri_vertex, twin, edge_mark, vertex_edge,
                                                     vertex_segment, n_input, f, extent)
                if retry_bad < 0:
                    # re-check: still encroached (and by an apex that is not across rounding)?
                    enc_e = live_e and _encroached_half(points, tri_vertex, twin, e, lens)
                    enc_f = live_f and _encroached_half(points, tri_vertex, twin, f, lens)
                    if not (enc_e or enc_f):
                        continue
                    if not ((enc_e and not near_e) or (enc_f and not near_f)):
                        _note_precision_limit(counters, tri_vertex[prev_edge(e if enc_e else f)])
                        continue
                elif near_e or near_f:
                    _note_precision_limit(counters, tri_vertex[prev_edge(e if near_e else f)])
                    continue
                on_boundary = not (live_e and live_f)
                if no_steiner == 2 or (no_steiner == 1 and on_boundary):
                    continue
                seg_id = edge_mark[e]
                px, py = _segment_split_point(points, split_u, split_v, corner_angle, n_input,
                                              scales[SCALE_SHELL_UNIT], seg_ends[seg_id, 0], seg_ends[seg_id, 1])
                p = n_points
                points[p, 0] = px
                points[p, 1] = py
                blocker = _split_blocker(points, tri_vertex, twin, e, p)
                if blocker >= 0:
                    # the rounded split point is not between the ends, or falls on the wrong
                    # side of a vertex next to the subsegment: the feature is smaller than
                    # double precision resolves here. Leave the subsegment (and the bound)
                    _note_precision_limit(counters, blocker)
                    continue
                n_points += 1
                n_steiner += 1
                vertex_segment[p] = seg_id
                s = math.sqrt(((px - points[split_u, 0]) ** 2 + (py - points[split_u, 1]) ** 2) /
                              max(((points[split_v, 0] - points[split_u, 0]) ** 2 + (points[split_v, 1] - points[split_u, 1]) ** 2), 1e-300))
                for k in range(attrs.shape[1]):
                    attrs[p, k] = (1.0 - s) * attrs[split_u, k] + s * attrs[split_v, k]
                n_stack = _split_point(tri_vertex, twin, edge_mark, state, region, max_area_of,
                                       vertex_edge, e, p, n_tri, stack)
                n_tri += 2
                legalize(points, tri_vertex, twin, edge_mark, stack, n_stack, vertex_edge, False)
                inserted = p
        # queue what the new vertex changed (inlined, as are the splits and the room check
        # above: the calls passed a dozen arrays each, 4 us of face.poly's 44 in the kernel,
        # for a few seconds more first-run compilation)
        if not _star_fits(tri_vertex, twin, vertex_edge, inserted, entries, meta, enc, n_enc):
            _save_pending(counters, inserted, split_u, split_v, retry_bad)
            status = NEED_ROOM
            break
        n_enc = _after_insertion(
            points, tri_vertex, twin, edge_mark, state, max_area_of, vertex_edge, vertex_segment,
            entries, meta, scales, enc, n_enc, inserted, split_u, split_v, retry_bad, sin2, max_area, use_local_area,
            check_segments, lens, size_field, size_box, seg_ends, cluster_corners, n_input)
    counters[C_POINTS] = n_points
    counters[C_TRI] = n_tri
    counters[C_ENC] = n_enc
    counters[C_STEINER] = n_steiner
    counters[C_ROUNDS] = rounds
    return status


# Where a Steiner point's insertion radius is below 1 / CASCADE of the feature size
# there, splitting its triangle can only continue a cascade: the triangle is left (see
# the module docstring, "Termination"). The largest ratio feature size / insertion radius
# in the tests and the stress campaign where refinement terminates without this stop is
# 24 (at -q34; 16 up to -q33): CASCADE is 40 times that.
CASCADE = 1024.0


@helper
def _continues_cascade(points, a, b, c, t, px, py, n_input, seg_ends, grid_box, grid_dims, grid_start, grid_items,
                       grid_upper, max_area, max_area_of, use_local_area, size_field, size_box):
    """True if the Steiner point (px, py) of the bad triangle t = (a, b, c) (not too large
    for its area bound) has an insertion radius (its distance to the nearest of a, b, c)
    below 1 / CASCADE of the feature size there (see CASCADE)."""
    r = math.sqrt(min((px - points[a, 0]) ** 2 + (py - points[a, 1]) ** 2,
                      (px - points[b, 0]) ** 2 + (py - points[b, 1]) ** 2,
                      (px - points[c, 0]) ** 2 + (py - points[c, 1]) ** 2))
    if not _feature_size_above(points, n_input, seg_ends, grid_box, grid_dims, grid_start, grid_items, grid_upper,
                               px, py, CASCADE * r):
        return False
    bound = max_area if max_area > 0.0 else math.inf
    if use_local_area and max_area_of[t] > 0.0:
        bound = min(bound, max_area_of[t])
    if size_field.shape[0] > 0:
        h = _field_at(size_field, size_box, px, py)
        bound = min(bound, EQUILATERAL_AREA * h * h)
    area = 0.5 * abs((points[b, 0] - points[a, 0]) * (points[c, 1] - points[a, 1])
                     - (points[b, 1] - points[a, 1]) * (points[c, 0] - points[a, 0]))
    if area > bound:
        return False  # too large: the area bound is always reachable
    # the size the area bound asks for (the edge of an equilateral triangle of that area)
    if not CASCADE * r < 1.52 * math.sqrt(bound):
        return False
    return True


@helper
def _save_pending(counters, p, split_u, split_v, retry_bad):
    counters[C_PENDING] = p
    counters[C_PENDING_U] = split_u
    counters[C_PENDING_V] = split_v
    counters[C_PENDING_RETRY] = retry_bad


@inlined_helper
def _split_blocker(points, tri_vertex, twin, e, p):
    """-1 if splitting the edge of half-edge e = u -> v at the point p (constructed on it,
    so on its line only up to rounding) leaves every real triangle counterclockwise,
    decided exactly; else the vertex in the way: u or v if p is not strictly between
    them, the apex that p's triangles would turn over. split_edge makes (c, u, p),
    (v, c, p), (d, v, p), (u, d, p) of the apexes c of e and d of its twin; a ghost side
    (c or d at infinity) has no triangle to turn over. Triangles outside the domain count
    too: a sliver there (between a boundary and the hull, or between two parts of the
    domain) turned over would let the triangles on its two sides overlap."""
    u = tri_vertex[e]
    v = tri_vertex[next_edge(e)]
    du = (points[p, 0] - points[u, 0]) * (points[v, 0] - points[u, 0]) + (points[p, 1] - points[u, 1]) * (
        points[v, 1] - points[u, 1])
    if not du > 0.0 or (points[p, 0] == points[u, 0] and points[p, 1] == points[u, 1]):
        return u
    dv = (points[p, 0] - points[v, 0]) * (points[u, 0] - points[v, 0]) + (points[p, 1] - points[v, 1]) * (
        points[u, 1] - points[v, 1])
    if not dv > 0.0 or (points[p, 0] == points[v, 0] and points[p, 1] == points[v, 1]):
        return v
    c = tri_vertex[prev_edge(e)]
    d = tri_vertex[prev_edge(twin[e])]
    if c >= 0 and not (_orient(points, c, u, p) > 0.0 and _orient(points, v, c, p) > 0.0):
        return c
    if d >= 0 and not (_orient(points, d, v, p) > 0.0 and _orient(points, u, d, p) > 0.0):
        return d
    return -1


# Triangles whose shortest edge is below RESOLUTION times their coordinates' magnitude
# (4096 units in the last place) are left as they are: their vertices sit on the grid of
# doubles, so rounding moves a Steiner point by a sizeable fraction of the edge and new
# skinny triangles replace the old ones (an input shifted by 1e6 with points within 1e-10
# of its hull edges was refined until the budget ran out, as Triangle loops there).
RESOLUTION = 2.0 ** -40


@helper
def _below_resolution(points, a, b, c):
    """True if triangle (a, b, c)'s shortest edge is below RESOLUTION times the largest
    coordinate magnitude of its vertices."""
    magnitude = 0.0
    shortest = math.inf
    for u, v in ((a, b), (b, c), (c, a)):
        magnitude = max(magnitude, abs(points[u, 0]), abs(points[u, 1]))
        shortest = min(shortest, (points[v, 0] - points[u, 0]) ** 2 + (points[v, 1] - points[u, 1]) ** 2)
    limit = RESOLUTION * magnitude
    return shortest < limit * limit


# Two constrained edges closer than this many units in the last place of their
# coordinates are within rounding of each other (_across_rounding): a point constructed
# on one lies a unit or two off its line, so which side of the other it falls on is
# rounding's choice.
ROUNDING = 2.0 ** -48


@helper
def _across_rounding(points, tri_vertex, twin, edge_mark, vertex_edge, vertex_segment, n_input, e, extent):
    """True if the apex w of half-edge e's triangle lies on a constrained edge (a Steiner
    point on a segment, or a vertex with a constrained edge) and nearer the line of e's
    edge, itself constrained, than the larger of RESOLUTION times ``extent`` (the
    domain's size: the longest edge of the mesh refinement started from) and ROUNDING
    times the coordinates' magnitude.

    Two segments that close together are a feature below double precision: which side
    of the other each vertex lies on, and whether it encroaches, is a matter of rounding,
    and every split of one puts a vertex within rounding of the other. Splitting them
    for each other never ended: two segments from a common vertex whose far ends are a
    unit in the last place apart (as -u rounds make of the edges of precision-limited
    slivers, whose area bounds differ from their neighbours'), or two nearly parallel
    ones 1e-13 apart along a hull edge, were split until the safety budget ran out. Such
    a subsegment is left, as a triangle below RESOLUTION is. (A free vertex that close,
    an input point next to a hull edge, still has the edge split towards it: each split
    puts a vertex next to that point only, and the splits end at RESOLUTION.)

    The two terms are the two ways two segments are that close: relative to the domain
    (1e-13 apart in a unit box: resolving them takes a vertex every 1e-13 along them),
    and within rounding of the coordinates (a few units in the last place, wherever the
    domain lies). Not RESOLUTION times the coordinates' magnitude: shifted to 1e9, that
    is 9e-4, a thousandth of a unit box, and an input vertex 2.4e-4 from a hull edge at
    the end of a contour segment meeting it at 4.8 degrees was taken as across rounding:
    the hull subsegment it encroached was left unsplit, and the -D mesh was not
    conforming Delaunay although splitting it resolves it."""
    w = tri_vertex[prev_edge(e)]
    if w < 0:
        return False
    u = tri_vertex[e]
    v = tri_vertex[next_edge(e)]
    ex = points[v, 0] - points[u, 0]
    ey = points[v, 1] - points[u, 1]
    cross = ex * (points[w, 1] - points[u, 1]) - ey * (points[w, 0] - points[u, 0])
    magnitude = max(abs(points[u, 0]), abs(points[u, 1]), abs(points[v, 0]), abs(points[v, 1]),
                    abs(points[w, 0]), abs(points[w, 1]))
    limit = max(RESOLUTION * extent, ROUNDING * magnitude)
    if cross * cross >= limit * limit * (ex * ex + ey * ey):
        return False
    if w >= n_input:
        return vertex_segment[w] > 0
    start = vertex_edge[w]
    h = start
    for _ in range(tri_vertex.shape[0]):
        if edge_mark[h] != 0:  # h leaves w
            return True
        h = twin[prev_edge(h)]
        if h == start:
            break
    return False


@helper
def _note_precision_limit(counters, vertex):
    """Count a Steiner point refinement could not place because the feature it was to
    resolve is below double precision there (its goals then stay unmet next to
    ``vertex``, the first such place kept for the warning)."""
    if counters[C_LIMITED] == 0:
        counters[C_LIMITED_AT] = vertex
    counters[C_LIMITED] += 1


@inlined_helper
def _segment_split_point(points, u, v, corner_angle, n_input, unit, x, y):
    """Where to split the subsegment (u, v) of the segment piece (x, y) (the constrained
    edge before refinement it lies on): midpoint, or a point on the concentric shells
    around an input corner, at a distance from it of ``unit`` times a dyadic rational
    (see SCALE_SHELL_UNIT).

    Next to an input vertex (u or v) at a corner below SHELL_CORNER: the power of two
    nearest to half the length. Shells are used next to every input corner below
    SHELL_CORNER, not only acute ones: the subsegments that meet there then have lengths
    in power-of-two ratios. With midpoints, two segments meeting at 100 degrees were
    halved independently into lengths in a ratio of about 1.45, which leaves a corner
    triangle below 33 degrees whose circumcentre encroaches on the longer piece, and
    every split repeats the ratio: the splits cascaded into the corner down to rounding.
    Where both ends are input vertices, the shells are those of an acute one (below
    ACUTE_CORNER; the more acute), else the first split is the midpoint.

    Between two Steiner points (or a Steiner point and a wider corner) on a piece with an
    end at a thin wedge (below THIN_WEDGE): the coarsest dyadic multiple of ``unit``
    (distance from that end) in the middle half of the subsegment, which is the midpoint
    where both ends are on the dyadic shells already. Then every split on the segments
    that meet at the wedge is at a distance from it that both agree on, wherever it is: with midpoints,
    a subsegment ending at the far end of a piece was halved at a distance from the
    corner that depended on the piece's length, and two pieces of different lengths
    kept vertices at mismatched distances all along them. Across a thin wedge each such
    vertex encroached the other piece's subsegment at the same distance, whose split
    made another mismatched vertex: the splits filled the wedge (two segments from a
    common vertex at an angle of 1e-6 whose far ends differ by that much ran out of
    the safety budget; so did the needles -u rounds make of precision-limited slivers,
    whose edges become constraints).
    """
    ux = points[u, 0]
    uy = points[u, 1]
    vx = points[v, 0]
    vy = points[v, 1]
    mx = 0.5 * (ux + vx)
    my = 0.5 * (uy + vy)
    apex = -1
    other = -1
    dyadic = False
    # the piece's end at a thin wedge, if it has one (the more acute)
    acute = -1
    if x >= 0 and y >= 0 and x < n_input and y < n_input and min(corner_angle[x], corner_angle[y]) < THIN_WEDGE:
        acute = x if corner_angle[x] <= corner_angle[y] else y
    if u < n_input and v < n_input:
        if min(corner_angle[u], corner_angle[v]) < ACUTE_CORNER:
            apex, other = (u, v) if corner_angle[u] <= corner_angle[v] else (v, u)
    elif u < n_input and corner_angle[u] < SHELL_CORNER and (acute < 0 or acute == u):
        apex = u
        other = v
    elif v < n_input and corner_angle[v] < SHELL_CORNER and (acute < 0 or acute == v):
        apex = v
        other = u
    elif acute >= 0:
        apex, other = (x, y) if acute == x else (y, x)
        dyadic = True
    if apex < 0:
        return mx, my
    ax = points[apex, 0]
    ay = points[apex, 1]
    length = math.sqrt((points[other, 0] - ax) ** 2 + (points[other, 1] - ay) ** 2)
    if not length > 0.0:
        return mx, my
    if dyadic:
        # distances of u and v from the apex, in units; the piece's far end is ``other``
        ru = math.sqrt((ux - ax) ** 2 + (uy - ay) ** 2) / unit
        rv = math.sqrt((vx - ax) ** 2 + (vy - ay) ** 2) / unit
        lo = min(ru, rv)
        hi = max(ru, rv)
        d = _coarsest_dyadic(lo + DYADIC_LOW * (hi - lo), hi - DYADIC_HIGH * (hi - lo)) * unit
        if not (d > 0.0 and d < length):
            return mx, my
    else:
        # distance from the apex: unit times the power of two nearest to half the length / unit (see OFF_LATTICE)
        d = unit * 2.0 ** math.floor(math.log2(0.5 * length / unit) + 0.5 + OFF_LATTICE)
        if d <= 0.0 or d >= length:
            return mx, my
    s = d / length
    return ax + s * (points[other, 0] - ax), ay + s * (points[other, 1] - ay)


@helper
def _coarsest_dyadic(a, b):
    """The dyadic rational (an integer times a power of two) in [a, b] (0 <= a < b)
    with the largest power of two: unique (of two multiples of 2**k next to each other
    one is a multiple of 2**(k + 1)); (a + b) / 2 if b <= a."""
    if not b > a:
        return 0.5 * (a + b)
    # from a power of two surely above the largest one with a multiple in [a, b] (which
    # is at least the largest below b - a) down to the first with one
    step = 2.0 ** (math.floor(math.log2(b - a)) + 2)
    for _ in range(8):
        m = math.ceil(a / step) * step
        if m <= b:
            return m
        step *= 0.5
    return 0.5 * (a + b)


@helper
def _interpolate_attrs(points, attrs, tri_vertex, t, p):
    """Barycentric interpolation of vertex attributes at the new vertex p inside triangle t."""
    if attrs.shape[1] == 0:
        return
    a = tri_vertex[3 * t]
    b = tri_vertex[3 * t + 1]
    c = tri_vertex[3 * t + 2]
    if a < 0 or b < 0 or c < 0:
        return
    total = orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], points[c, 0], points[c, 1])
    if total == 0.0:
        return
    la = orient2d(points[p, 0], points[p, 1], points[b, 0], points[b, 1], points[c, 0], points[c, 1]) / total
    lb = orient2d(points[a, 0], points[a, 1], points[p, 0], points[p, 1], points[c, 0], points[c, 1]) / total
    lc = 1.0 - la - lb
    for k in range(attrs.shape[1]):
        attrs[p, k] = la * attrs[a, k] + lb * attrs[b, k] + lc * attrs[c, k]


@inlined_helper
def _insert_point(tri_vertex, twin, edge_mark, state, region, max_area_of, vertex_edge, t, p, n_tri):
    """insert_in_triangle plus per-triangle data and vertex_edge upkeep."""
    c = tri_vertex[3 * t + 2]
    insert_in_triangle(tri_vertex, twin, edge_mark, t, p, n_tri, n_tri + 1)
    for s in (n_tri, n_tri + 1):
        state[s] = state[t]
        if region.shape[0] > 0:  # empty: all at the default, see refine
            region[s] = region[t]
        if max_area_of.shape[0] > 0:
            max_area_of[s] = max_area_of[t]
    vertex_edge[p] = 3 * t + 2  # p -> a
    # only 3t + 2 changed its start (c -> a became p -> a); a and b keep theirs
    if c >= 0 and vertex_edge[c] == 3 * t + 2:
        vertex_edge[c] = 3 * (n_tri + 1)  # c -> a


@inlined_helper
def _split_point(tri_vertex, twin, edge_mark, state, region, max_area_of, vertex_edge, e, p, n_tri, stack):
    """split_edge plus per-triangle data and vertex_edge upkeep; fills the flip stack."""
    f = twin[e]
    t1 = triangle_of(e)
    t2 = triangle_of(f)
    a = tri_vertex[e]
    b = tri_vertex[next_edge(e)]
    c = tri_vertex[prev_edge(e)]
    d = tri_vertex[prev_edge(f)]
    split_edge(tri_vertex, twin, edge_mark, e, p, n_tri, n_tri + 1)
    t3 = n_tri
    t4 = n_tri + 1
    state[t3] = state[t1]
    state[t4] = state[t2]
    if region.shape[0] > 0:  # empty: all at the default, see refine
        region[t3] = region[t1]
        region[t4] = region[t2]
    if max_area_of.shape[0] > 0:
        max_area_of[t3] = max_area_of[t1]
        max_area_of[t4] = max_area_of[t2]
    # after split_edge: t1 = (c, a, p), t3 = (b, c, p), t2 = (d, b, p), t4 = (a, d, p)
    vertex_edge[p] = 3 * t1 + 2
    vertex_edge[a] = 3 * t1 + 1
    vertex_edge[b] = 3 * t3
    if c >= 0:
        vertex_edge[c] = 3 * t1
    if d >= 0:
        vertex_edge[d] = 3 * t2
    # Only live triangles are legalized: the far side of a boundary subsegment is out of
    # the domain (carved, or a ghost), where flips would only make slivers (a ghost
    # flipped against a split point a rounding error beyond the hull is a real triangle
    # outside it) that later splits would have to keep valid
    n_stack = 0
    for t in (t1, t3, t2, t4):
        if state[t] == LIVE:
            stack[n_stack] = 3 * t
            n_stack += 1
    return n_stack


# Priority classes of bad triangles by the length of their shortest edge, shortest first,
# four classes per octave of its square (a factor 2**0.125 in length), FIFO within a class.
# Refining from the smallest features outwards grades the mesh better than taking the
# worst angle first (measured: 158 against 262 triangles for a unit square with two
# vertices 0.001 apart at -q30; Triangle 161), and Triangle orders its queue this way.
# Classes count quarter octaves of the squared length down from the longest edge of the
# initial mesh (relative to it, so that a scaled input is refined as the original is:
# scales' SCALE_INV_REF2), 258 octaves of them (edges 2**-129 times shorter share the
# first class); four octaves above for edges that flips make longer; the last class
# holds the triangles that are only too large. Quarter octaves, not halves: the order
# within a class is the order of discovery, and with half octaves the counts moved by
# up to 9% with the class boundaries (double_hex -pq33 at five scales: 1.10x-1.21x
# Triangle's triangles, against 1.03x-1.14x).
CLASSES_PER_OCTAVE = 4
# Where lengths are rounded to classes or shells (_bucket, _segment_split_point), the
# boundaries between them are moved by this fraction of a step: at whole or half
# octaves, lattice inputs (length ratios of sqrt 2) sat exactly on them, so the rounding
# of a scaled copy's coordinates decided the ties, and scaling by 3 changed the mesh
# (12% more triangles).
OFF_LATTICE = 0.0713
# The window of a subsegment in which _segment_split_point takes the coarsest dyadic
# distance: from DYADIC_LOW of its length above its end nearer the acute corner to
# DYADIC_HIGH below the other, about its middle half. Not exactly a quarter at each
# end (see OFF_LATTICE): a subsegment from a quarter to a third of the unit has a
# window ending at exactly 5/16, a dyadic, where rounding chose between 5/16 and 9/32,
# and an input scaled by 1e-9 was refined differently from the original.
DYADIC_LOW = 0.25 - 0.25 * OFF_LATTICE
DYADIC_HIGH = 0.25 + 0.25 * OFF_LATTICE
N_BUCKETS = 262 * CLASSES_PER_OCTAVE
BUCKET_OFFSET = N_BUCKETS - 4 * CLASSES_PER_OCTAVE
# The queue keeps each class as a chain of blocks of BLOCK entries, so that taking
# entries in order reads memory in order: as a linked list of single entries recycled
# through a free list, every pop was a cache miss (a third of the loop's time in perf).
# entries is an int32 array of blocks of BLOCK + 1 rows [t, a, b, c]; the last row of a
# block holds, in column 0, the next block of its chain (or of the free list).
BLOCK = 16
# layout of the queue's bookkeeping array
Q_COUNT = 0  # entries queued
Q_MIN = 1  # no bucket below this one holds an entry
Q_OVERFLOW = 2  # set when a push found no room (cannot happen if the caller keeps room)
Q_FRESH = 3  # blocks ever used
Q_FREE = 4  # head of the list of free blocks (-1: none)
Q_FREE_COUNT = 5  # blocks on that list
Q_HEADS = 6  # per bucket: head block, head position, tail block, tail position
Q_HEAD_POS = Q_HEADS + N_BUCKETS
Q_TAILS = Q_HEADS + 2 * N_BUCKETS
Q_TAIL_POS = Q_HEADS + 3 * N_BUCKETS


@kernel
def _queue_new(n_blocks):
    """An empty bucketed priority queue of bad triangles with room for ``n_blocks``
    blocks of BLOCK entries (each push needs at most one new block): (entries, meta). An entry is [t, a, b, c]; (a, b, c) is the triangle's vertices when
    queued, so that a stale entry (the slot now holds another triangle) is recognised
    and skipped."""
    entries = np.empty((n_blocks * (BLOCK + 1), 4), dtype=np.int32)
    # int32, and only the heads and tails (-1: empty bucket) set: a bucket's positions are
    # read only while it holds a block. (Filling all of it as int64 wrote 16 KB per call,
    # a page more than a small run's triangles.)
    meta = np.empty(Q_HEADS + 4 * N_BUCKETS, dtype=np.int32)
    meta[:Q_HEADS] = 0
    meta[Q_MIN] = N_BUCKETS
    meta[Q_FREE] = -1
    meta[Q_HEADS:Q_HEADS + N_BUCKETS] = -1
    meta[Q_TAILS:Q_TAILS + N_BUCKETS] = -1
    return entries, meta


@helper
def _queue_room(entries, meta):
    """Pushes that surely fit (each push needs at most one new block)."""
    return entries.shape[0] // (BLOCK + 1) - meta[Q_FRESH] + meta[Q_FREE_COUNT]


@helper
def _free_block(entries, meta, block):
    entries[block * (BLOCK + 1) + BLOCK, 0] = meta[Q_FREE]
    meta[Q_FREE] = block
    meta[Q_FREE_COUNT] += 1


@inlined_helper
def _queue_push(entries, meta, t, a, b, c, bucket):
    """Append (t, a, b, c) to a bucket. Never allocates (the caller keeps room, see
    _queue_reserve); if full after all, sets meta[Q_OVERFLOW] and drops the entry."""
    tail = meta[Q_TAILS + bucket]
    if tail < 0 or meta[Q_TAIL_POS + bucket] == BLOCK:
        block = meta[Q_FREE]
        if block >= 0:
            meta[Q_FREE] = entries[block * (BLOCK + 1) + BLOCK, 0]
            meta[Q_FREE_COUNT] -= 1
        elif meta[Q_FRESH] < entries.shape[0] // (BLOCK + 1):
            block = meta[Q_FRESH]
            meta[Q_FRESH] += 1
        else:
            meta[Q_OVERFLOW] = 1
            return
        entries[block * (BLOCK + 1) + BLOCK, 0] = -1
        if tail < 0:
            meta[Q_HEADS + bucket] = block
            meta[Q_HEAD_POS + bucket] = 0
        else:
            entries[tail * (BLOCK + 1) + BLOCK, 0] = block
        meta[Q_TAILS + bucket] = block
        meta[Q_TAIL_POS + bucket] = 0
        tail = block
    row = tail * (BLOCK + 1) + meta[Q_TAIL_POS + bucket]
    entries[row, 0] = t
    entries[row, 1] = a
    entries[row, 2] = b
    entries[row, 3] = c
    meta[Q_TAIL_POS + bucket] += 1
    meta[Q_COUNT] += 1
    if bucket < meta[Q_MIN]:
        meta[Q_MIN] = bucket


@kernel
def _queue_reserve(entries, meta, room):
    """entries, grown (doubling) so that ``room`` more pushes surely fit."""
    if _queue_room(entries, meta) >= room:
        return entries
    n_blocks = entries.shape[0] // (BLOCK + 1)
    bigger = np.empty((max(2 * n_blocks, n_blocks + room) * (BLOCK + 1), 4), dtype=np.int32)
    bigger[: entries.shape[0]] = entries
    return bigger


@inlined_helper
def _queue_pop(entries, meta):
    """Remove the oldest entry of the first nonempty bucket: (t, a, b, c), t = -1 if empty."""
    if meta[Q_COUNT] == 0:
        return -1, -1, -1, -1
    for bucket in range(meta[Q_MIN], N_BUCKETS):
        head = meta[Q_HEADS + bucket]
        if head < 0:
            continue
        meta[Q_MIN] = bucket
        pos = meta[Q_HEAD_POS + bucket]
        row = head * (BLOCK + 1) + pos
        t = entries[row, 0]
        a = entries[row, 1]
        b = entries[row, 2]
        c = entries[row, 3]
        pos += 1
        if head == meta[Q_TAILS + bucket] and pos == meta[Q_TAIL_POS + bucket]:
            _free_block(entries, meta, head)  # the bucket is empty now
            meta[Q_HEADS + bucket] = -1
            meta[Q_TAILS + bucket] = -1
        elif pos == BLOCK:
            meta[Q_HEADS + bucket] = entries[head * (BLOCK + 1) + BLOCK, 0]
            meta[Q_HEAD_POS + bucket] = 0
            _free_block(entries, meta, head)
        else:
            meta[Q_HEAD_POS + bucket] = pos
        meta[Q_COUNT] -= 1
        return t, a, b, c
    return -1, -1, -1, -1


@inlined_helper
def _bucket(relative):
    """Priority class of a triangle whose shortest edge has squared length ``relative``
    times the reference's (see SCALE_INV_REF2): CLASSES_PER_OCTAVE log2 of it, rounded
    down, offset, in 0..N_BUCKETS - 2."""
    k = int(math.floor(CLASSES_PER_OCTAVE * math.log2(relative) + OFF_LATTICE)) + BUCKET_OFFSET if relative > 0.0 else 0
    return min(max(k, 0), N_BUCKETS - 2)


@inlined_helper
def _queue_if_bad(points, tri_vertex, edge_mark, max_area_of, t, sin2, max_area, use_local_area, entries, meta,
                  scales, size_field, size_box, vertex_segment, seg_ends, corner_angle, n_input):
    """Queue triangle t if it is too large, or too skinny and not inside a small input angle."""
    a = tri_vertex[3 * t]
    b = tri_vertex[3 * t + 1]
    c = tri_vertex[3 * t + 2]
    angle_bad, area_bad, k, shortest = _is_bad(points, a, b, c, sin2, max_area,
                                               max_area_of[t] if use_local_area else -1.0, size_field, size_box)
    if angle_bad and not area_bad:
        if _small_input_angle(edge_mark, t, k):
            return
        if _in_segment_cluster(points, tri_vertex, t, k, vertex_segment, seg_ends, corner_angle, n_input, sin2):
            return
    if angle_bad or area_bad:
        # Triangles that are only too large wait in the last class, first in first out:
        # on a uniform area bound that splits them in generations, a clean binary
        # subdivision of a square (0.66x Triangle's triangles on the unit square -a1e-6,
        # against 1.0x when they were ordered by edge length too).
        bucket = _bucket(shortest * scales[SCALE_INV_REF2]) if angle_bad else N_BUCKETS - 1
        _queue_push(entries, meta, t, a, b, c, bucket)


@inlined_helper
def _examine_star(points, tri_vertex, twin, edge_mark, state, max_area_of, vertex_edge, p,
                  sin2, max_area, use_local_area, check_segments, entries, meta, scales, enc, n_enc, lens,
                  size_field, size_box, vertex_segment, seg_ends, corner_angle, n_input, u, v):
    """Queue the bad triangles around the new vertex p and the subsegments p encroaches.

    Never allocates: the caller keeps room (see _star_fits); a push that finds none
    after all sets meta[Q_OVERFLOW]. Returns the new n_enc and the half-edges p -> u and
    p -> v met on the way (-1 if not), for the caller's check of a split's two halves
    (u = v = -1: none; a walk of their own cost a tenth of refinement on face.poly)."""
    half_u = -1
    half_v = -1
    start = vertex_edge[p]
    e = start
    for _ in range(tri_vertex.shape[0]):
        if u >= 0:
            x = tri_vertex[next_edge(e)]  # e = p -> x
            if x == u:
                half_u = e
            elif x == v:
                half_v = e
        t = triangle_of(e)
        if not is_ghost(tri_vertex, t):
            live = state[t] == LIVE
            if live:
                _queue_if_bad(points, tri_vertex, edge_mark, max_area_of, t, sin2, max_area,
                              use_local_area, entries, meta, scales, size_field, size_box,
                              vertex_segment, seg_ends, corner_angle, n_input)
            opposite = next_edge(e)  # the edge of t not incident to p
            if (check_segments and live and edge_mark[opposite] != 0
                    and _encroached_half(points, tri_vertex, twin, opposite, lens)):  # p is its apex
                n_enc = _push_encroached(enc, n_enc, meta, tri_vertex[opposite], tri_vertex[next_edge(opposite)])
        e = twin[prev_edge(e)]
        if e == start:
            break
    return n_enc, half_u, half_v


# --- local feature size: a lower bound from a bucket grid over the input features ---
#
# The features are the vertices refinement starts from (n_input: input vertices and
# segment crossings) and the pieces of segments between them (seg_ends). For a point p,
# feature_size(p) is the second smallest of p's distances to distinct features. Any two
# distinct features are at least that far from p in the farther of the two, so this is
# at most Ruppert's local feature size (the radius of the smallest disk about p that
# meets two features not incident to each other); it is also 1-Lipschitz (the k-th
# smallest of 1-Lipschitz functions is), which the per-cell bounds below rely on. Unlike
# Ruppert's lfs it counts incident features: inside a wedge of angle theta at a corner it
# is about theta times the distance to the apex, which is how fine refinement
# legitimately gets there, while Ruppert's stays at the distance to the next feature.

# Grid cells per feature (about): a query then scans a few cells of a few features each.
CELLS_PER_FEATURE = 1.0


@kernel
def feature_grid(points, n_input, seg_ends):
    """The bucket grid of the features (vertices 0..n_input-1; pieces seg_ends[1:]):
    (box (4,) [x0, y0, h, diagonal of the box] of square cells of side h, dims (2,) [nx, ny], start
    (nx ny + 1,) int64, items (m,) int64: the features meeting cell c are
    items[start[c]:start[c + 1]], vertex v as v, piece row s as n_input + s - 1; upper
    (nx ny,) float64 per cell an upper bound of feature_size over it, -1 until needed)."""
    n_seg = seg_ends.shape[0] - 1
    x0 = math.inf
    y0 = math.inf
    x1 = -math.inf
    y1 = -math.inf
    for v in range(n_input):
        x0 = min(x0, points[v, 0])
        y0 = min(y0, points[v, 1])
        x1 = max(x1, points[v, 0])
        y1 = max(y1, points[v, 1])
    w = x1 - x0
    ht = y1 - y0
    n_feat = n_input + n_seg
    cells = max(CELLS_PER_FEATURE * n_feat, 1.0)
    h = math.sqrt(w * ht / cells) if w > 0.0 and ht > 0.0 else max(w, ht) / cells
    h = max(h, max(w, ht) / 4096.0, 1e-300)  # (thin boxes: at most 4096 cells a side)
    nx = min(int(w / h) + 1, 4096)
    ny = min(int(ht / h) + 1, 4096)
    box = np.empty(4)
    box[0] = x0
    box[1] = y0
    box[2] = h
    box[3] = math.sqrt(w * w + ht * ht)  # feature_size is at most this anywhere in the box
    dims = np.empty(2, dtype=np.int64)
    dims[0] = nx
    dims[1] = ny
    # counts in start[c + 1], summed; then start[c] is cell c's fill cursor, which ends at
    # cell c + 1's start, and the starts are shifted back (no second array)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for v in range(n_input):
        start[_cell_of(box, dims, points[v, 0], points[v, 1]) + 1] += 1
    for s in range(1, n_seg + 1):
        _register_piece(points, box, dims, seg_ends[s, 0], seg_ends[s, 1], start, start, 0, False)
    for c in range(nx * ny):
        start[c + 1] += start[c]
    items = np.empty(start[nx * ny], dtype=np.int64)
    for v in range(n_input):
        c = _cell_of(box, dims, points[v, 0], points[v, 1])
        items[start[c]] = v
        start[c] += 1
    for s in range(1, n_seg + 1):
        _register_piece(points, box, dims, seg_ends[s, 0], seg_ends[s, 1], start, items, n_input + s - 1, True)
    for c in range(nx * ny, 0, -1):
        start[c] = start[c - 1]
    start[0] = 0
    upper = np.full(nx * ny, -1.0)
    return box, dims, start, items, upper


@helper
def _cell_of(box, dims, x, y):
    """The grid cell holding (x, y) (clamped to the grid)."""
    i = min(max(int(math.floor((x - box[0]) / box[2])), 0), dims[0] - 1) if math.isfinite(x) else 0
    j = min(max(int(math.floor((y - box[1]) / box[2])), 0), dims[1] - 1) if math.isfinite(y) else 0
    return j * dims[0] + i


@helper
def _register_piece(points, box, dims, u, v, fill, items, item, write):
    """Each cell the segment uv crosses (by rows: the x range of uv within each row's band,
    widened by a cell's rounding) gets the item: counted in fill[c + 1] (write False), or
    written at items[fill[c]] (write True)."""
    ux = points[u, 0]
    uy = points[u, 1]
    vx = points[v, 0]
    vy = points[v, 1]
    h = box[2]
    nx = dims[0]
    j0 = _cell_of(box, dims, ux, min(uy, vy)) // nx
    j1 = _cell_of(box, dims, ux, max(uy, vy)) // nx
    for j in range(j0, j1 + 1):
        lo_y = max(min(uy, vy), box[1] + j * h)
        hi_y = min(max(uy, vy), box[1] + (j + 1) * h)
        if vy != uy:
            xa = ux + (vx - ux) * ((lo_y - uy) / (vy - uy))
            xb = ux + (vx - ux) * ((hi_y - uy) / (vy - uy))
        else:
            xa = ux
            xb = vx
        i0 = _cell_of(box, dims, min(xa, xb), box[1]) % nx
        i1 = _cell_of(box, dims, max(xa, xb), box[1]) % nx
        for i in range(max(i0 - 1, 0), min(i1 + 1, nx - 1) + 1):
            c = j * nx + i
            if write:
                items[fill[c]] = item
                fill[c] += 1
            else:
                fill[c + 1] += 1


@helper
def _distance_to_feature(points, n_input, seg_ends, f, px, py):
    """Distance from (px, py) to feature f (a vertex below n_input, else a piece)."""
    if f < n_input:
        return math.sqrt((points[f, 0] - px) ** 2 + (points[f, 1] - py) ** 2)
    s = f - n_input + 1
    ax = points[seg_ends[s, 0], 0]
    ay = points[seg_ends[s, 0], 1]
    dx = points[seg_ends[s, 1], 0] - ax
    dy = points[seg_ends[s, 1], 1] - ay
    qx = px - ax
    qy = py - ay
    l2 = dx * dx + dy * dy
    t = (qx * dx + qy * dy) / l2 if l2 > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    return math.sqrt((qx - t * dx) ** 2 + (qy - t * dy) ** 2)


@helper
def feature_size(points, n_input, seg_ends, box, dims, start, items, px, py):
    """The second smallest distance from (px, py) to distinct features (see above; inf if
    there are fewer than two): rings of cells around the point's cell, until the next
    ring cannot hold anything nearer."""
    nx = dims[0]
    ny = dims[1]
    h = box[2]
    c = _cell_of(box, dims, px, py)
    ci = c % nx
    cj = c // nx
    d1 = math.inf
    d2 = math.inf
    f1 = -1
    for k in range(max(nx, ny)):
        for j in range(max(cj - k, 0), min(cj + k, ny - 1) + 1):
            edge_row = j == cj - k or j == cj + k
            step = 1 if edge_row else 2 * k
            i = ci - k
            while i <= ci + k:
                if 0 <= i < nx:
                    cell = j * nx + i
                    for m in range(start[cell], start[cell + 1]):
                        f = items[m]
                        if f == f1:
                            continue
                        d = _distance_to_feature(points, n_input, seg_ends, f, px, py)
                        if d < d1:
                            d2 = d1
                            d1 = d
                            f1 = f
                        elif d < d2:
                            d2 = d
                i += step if step > 0 else 1
        # whatever is outside the scanned block is at least this far (no side beyond the
        # grid, where there is nothing)
        reach = math.inf
        if ci - k > 0:
            reach = min(reach, px - (box[0] + (ci - k) * h))
        if ci + k < nx - 1:
            reach = min(reach, box[0] + (ci + k + 1) * h - px)
        if cj - k > 0:
            reach = min(reach, py - (box[1] + (cj - k) * h))
        if cj + k < ny - 1:
            reach = min(reach, box[1] + (cj + k + 1) * h - py)
        if d2 <= reach:
            break
    return d2


# Steiner points at most (memory, not a bug): the triangles (two per point) must stay
# indexable by the int32 half-edge arrays.
MEMORY_LIMIT = MAX_TRIANGLES // 2 - 1000000
# Steiner points per unit of sum over segments of the integral of 1 / feature size along
# them (see geometric_budget).
PER_SEGMENT_INTEGRAL = 32.0


@kernel
def geometric_budget(points, n_input, seg_ends, box, dims, start, items, base, limit):
    """The safety budget of Steiner points the features ask for: ``base`` plus
    PER_SEGMENT_INTEGRAL times the sum over segment pieces of the integral of 1 /
    feature_size along them (each piece walked in steps of the feature size, from a
    sixteenth of its length from either end), at most ``limit``.

    Ruppert's bound on the number of vertices is a constant times the integral of 1 /
    lfs**2 over the domain. Away from every feature that integral is about the number of
    features, and the logarithmic terms around the vertices are what ``base`` (200 per
    vertex) allows for; where it is large, it is large because two features are close
    along a length (two nearly parallel segments), and there it is concentrated in a band
    along them whose integral across is about 1 / (the feature size on them): the
    integral along the segments."""
    total = 0.0
    for s in range(1, seg_ends.shape[0]):
        ax = points[seg_ends[s, 0], 0]
        ay = points[seg_ends[s, 0], 1]
        dx = points[seg_ends[s, 1], 0] - ax
        dy = points[seg_ends[s, 1], 1] - ay
        length = math.sqrt(dx * dx + dy * dy)
        if not length > 0.0:
            continue
        f = 1.0 / 16.0
        while f < 15.0 / 16.0 and base + PER_SEGMENT_INTEGRAL * total < limit:
            lfs = feature_size(points, n_input, seg_ends, box, dims, start, items, ax + f * dx, ay + f * dy)
            f += max(lfs / length, 2.0 ** -30)
            total += 1.0
    return int(min(base + PER_SEGMENT_INTEGRAL * total, limit))


@helper
def _feature_size_above(points, n_input, seg_ends, box, dims, start, items, upper, px, py, r):
    """True if feature_size at (px, py) is above r: first against the cached upper bound
    of its cell (its value at the centre plus half the diagonal, feature_size being
    1-Lipschitz), which answers no for nearly every point; else exactly."""
    c = _cell_of(box, dims, px, py)
    if upper[c] < 0.0:
        h = box[2]
        cx = box[0] + ((c % dims[0]) + 0.5) * h
        cy = box[1] + ((c // dims[0]) + 0.5) * h
        upper[c] = feature_size(points, n_input, seg_ends, box, dims, start, items, cx, cy) + 0.7072 * h
    if not r < upper[c]:
        return False
    return r < feature_size(points, n_input, seg_ends, box, dims, start, items, px, py)
