"""Structural checks of a mesh: the invariants every stage must keep, checked in O(n).

Every topological decision in delmesh is exact, and every constructed point is checked
before it is inserted, so these checks should never fail. They are the guard that turns
a bug into an error instead of a wrong mesh: the pipeline runs ``check_output`` on every
mesh it returns (folds are checked on every mesh that went through segment recovery or
refinement, the stages that split and flip; on plain Delaunay triangulations of point
sets only when validating, for its cost there: docs/design-notes.md), and
``check_halfedges`` after every stage when the environment variable DELMESH_VALIDATE is set
(``pslg.validation_enabled``; the tests always set it).
On a finished Grid, ``delmesh.checks.admissibility_offenders`` checks the same
properties from the cells alone.

Results are (code, where): ``OK`` and -1, or the first violation found and the
half-edge (``check_halfedges``) or triangle (``check_output``) where it is.
"""
import numpy as np

from ._config import kernel
from .predicates import orient2d
from .trimesh import DEAD, GHOST, next_edge, triangle_of

OK = 0
BAD_VERTEX = 1  # a vertex number out of range
BAD_TWIN = 2  # twin out of range, the half-edge itself, in a dead slot, or not mutual
TWIN_NOT_REVERSED = 3  # a half-edge and its twin do not join the same two vertices
MARK_MISMATCH = 4  # the two halves of an edge carry different marks
INVERTED = 5  # a real triangle is not strictly counterclockwise (exact orient2d)
BAD_GHOST = 6  # a triangle with two vertices at infinity, or a live ghost
OPEN_DOMAIN = 7  # an edge between a live and a non-live triangle is not constrained
BROKEN_CHAIN = 8  # a constrained path ends at a vertex that is not a corner
NOT_FINITE = 9  # a vertex of the mesh has a non-finite coordinate
LOST_INPUT_TRIANGLE = 10  # -r: a triangle of the input mesh is not in the rebuilt one (pipeline._apply_input_triangles)
FOLDED = 11  # the triangles around a vertex cover some direction from it twice

MESSAGES = {
    BAD_VERTEX: "a vertex number is out of range",
    BAD_TWIN: "the twin of a half-edge is not its mutual twin",
    TWIN_NOT_REVERSED: "a half-edge and its twin do not join the same vertices",
    MARK_MISMATCH: "the two halves of an edge carry different segment marks",
    INVERTED: "a triangle is inverted or flat",
    BAD_GHOST: "the ring of ghost triangles around the hull is broken",
    OPEN_DOMAIN: "the domain is bounded by an edge that is not a segment",
    BROKEN_CHAIN: "a segment is broken: its chain of edges ends at a vertex that is not an end",
    NOT_FINITE: "a vertex has a non-finite coordinate",
    LOST_INPUT_TRIANGLE: "a triangle of the input mesh is not in the mesh rebuilt from it",
    FOLDED: "the mesh folds over itself: the triangles around a vertex turn around it more than once",
}


@kernel
def check_halfedges(points, n_points, tri_vertex, twin, edge_mark, n_tri, live, n_corners):
    """Check the half-edge arrays of ``n_tri`` triangle slots on ``n_points`` vertices.

    points (>= n_points, 2) float64; tri_vertex, twin, edge_mark (>= 3 n_tri,) int32 (see
    trimesh); live (n_tri,) bool or empty: which triangles are in the domain (empty: no
    domain yet, every real triangle counts); n_corners: vertices below this number may
    end a chain of constrained edges (input vertices and segment crossings), the others
    (added on segments by refinement) must not. Dead slots (``tri_vertex[3t] == DEAD``)
    are skipped. Returns (code, half-edge).
    """
    has_domain = live.shape[0] > 0
    constrained_degree = np.zeros(n_points, dtype=np.int64)
    for t in range(n_tri):
        if tri_vertex[3 * t] == DEAD:
            continue
        ghosts = 0
        for e in range(3 * t, 3 * t + 3):
            v = tri_vertex[e]
            if v == GHOST:
                ghosts += 1
            elif v < 0 or v >= n_points:
                return BAD_VERTEX, e
            f = twin[e]
            if f < 0 or f >= 3 * n_tri or f == e or twin[f] != e or tri_vertex[3 * triangle_of(f)] == DEAD:
                return BAD_TWIN, e
            if tri_vertex[f] != tri_vertex[next_edge(e)] or tri_vertex[next_edge(f)] != v:
                return TWIN_NOT_REVERSED, e
            if edge_mark[f] != edge_mark[e]:
                return MARK_MISMATCH, e
        if ghosts > 1 or (ghosts == 1 and has_domain and live[t]):
            return BAD_GHOST, 3 * t
        if ghosts == 1:
            # the ghost's two edges at infinity lead to ghosts: the ring stays closed
            for e in range(3 * t, 3 * t + 3):
                if tri_vertex[e] != GHOST and tri_vertex[next_edge(e)] != GHOST:
                    continue
                g = triangle_of(twin[e])
                if (tri_vertex[3 * g] != GHOST and tri_vertex[3 * g + 1] != GHOST
                        and tri_vertex[3 * g + 2] != GHOST):
                    return BAD_GHOST, e
            continue
        a = tri_vertex[3 * t]
        b = tri_vertex[3 * t + 1]
        c = tri_vertex[3 * t + 2]
        for v in (a, b, c):
            if not (np.isfinite(points[v, 0]) and np.isfinite(points[v, 1])):
                return NOT_FINITE, 3 * t
        if not orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], points[c, 0], points[c, 1]) > 0.0:
            return INVERTED, 3 * t
        if has_domain and live[t]:
            for e in range(3 * t, 3 * t + 3):
                if edge_mark[e] == 0 and not live[triangle_of(twin[e])]:
                    return OPEN_DOMAIN, e
    # constrained edges per vertex, each edge counted once (from its lower half-edge)
    for e in range(3 * n_tri):
        if tri_vertex[3 * triangle_of(e)] == DEAD or edge_mark[e] == 0 or e > twin[e]:
            continue
        u = tri_vertex[e]
        v = tri_vertex[next_edge(e)]
        if u >= 0 and v >= 0:
            constrained_degree[u] += 1
            constrained_degree[v] += 1
    for v in range(n_corners, n_points):
        if constrained_degree[v] == 1:
            return BROKEN_CHAIN, v
    return OK, -1


@kernel
def check_output(points, triangles, neighbors, folds):
    """Check a finished mesh: every coordinate of a used vertex finite, every triangle
    (m, 3) (int32 or int64 vertex numbers into points (n, 2) float64) in range and
    strictly counterclockwise by the exact orient2d, and, if ``folds``, no fold
    (``_fold_at``; neighbors (m, 3) as made by extract.triangles_and_neighbors, -1 on a
    boundary edge). Returns (code, triangle) (for FOLDED, the vertex)."""
    n = points.shape[0]
    for t in range(triangles.shape[0]):
        for k in range(3):
            v = triangles[t, k]
            if v < 0 or v >= n:
                return BAD_VERTEX, t
            if not (np.isfinite(points[v, 0]) and np.isfinite(points[v, 1])):
                return NOT_FINITE, t
        a = triangles[t, 0]
        b = triangles[t, 1]
        c = triangles[t, 2]
        if not orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], points[c, 0], points[c, 1]) > 0.0:
            return INVERTED, t
    v = _fold_at(points, triangles, neighbors) if folds else -1
    if v >= 0:
        return FOLDED, v
    return OK, -1


@kernel
def _fold_at(points, triangles, neighbors):
    """The first vertex around which the (counterclockwise) triangles cover some
    direction twice, or -1.

    Counterclockwise triangles whose neighbours agree can still overlap: a fan that
    turns twice around an inner vertex, or past itself at a boundary vertex. A corner
    (v, a, b) turns counterclockwise by less than 180 degrees, so it crosses the ray
    from v in the +x direction exactly when a is below v and b is not (ay < vy <= by;
    float comparisons, exact). Around an inner vertex the fan must cross that ray once.
    A boundary vertex's fan runs from the first edge v -> s to the last e -> v and turns
    by angle(e) - angle(s) + 360 k degrees for k crossings (angles in [0, 360) from +x),
    which must stay below 360: k = 0, or k = 1 with e before s (one exact orient2d).
    Where several fans meet at a vertex (a pinch), ``_overlapping_fans`` decides.
    O(m), float comparisons and an orient2d per boundary vertex.
    """
    n = points.shape[0]
    crossings = np.zeros(n, dtype=np.int64)
    used = np.zeros(n, dtype=np.bool_)
    n_fans = np.zeros(n, dtype=np.int64)
    first = np.full(n, -1, dtype=np.int64)
    last = np.full(n, -1, dtype=np.int64)
    for t in range(triangles.shape[0]):
        for k in range(3):
            v = triangles[t, k]
            a = triangles[t, (k + 1) % 3]
            b = triangles[t, (k + 2) % 3]
            used[v] = True
            if points[a, 1] < points[v, 1] <= points[b, 1]:
                crossings[v] += 1
            if neighbors[t, (k + 2) % 3] < 0:  # the edge v -> a (opposite corner k + 2) is on the boundary
                n_fans[v] += 1
                first[v] = a
            if neighbors[t, (k + 1) % 3] < 0:  # the edge b -> v
                last[v] = b
    pinched = False
    for v in range(n):
        if not used[v]:
            continue
        if n_fans[v] == 0:
            if crossings[v] != 1:
                return v
        elif n_fans[v] == 1:
            if crossings[v] > 1 or (crossings[v] == 1 and not _angle_before(points, v, last[v], first[v])):
                return v
        else:
            pinched = True
    if pinched:
        return _overlapping_fans(points, triangles, neighbors, n_fans)
    return -1


@kernel
def _angle_before(points, v, p, q):
    """Whether the direction from v to p comes strictly before the one to q in angle
    counted counterclockwise from +x in [0, 360) (exact)."""
    return _half(points, v, p) < _half(points, v, q) or (
        _half(points, v, p) == _half(points, v, q)
        and orient2d(points[v, 0], points[v, 1], points[p, 0], points[p, 1], points[q, 0], points[q, 1]) > 0.0)


@kernel
def _half(points, v, p):
    """0 where the direction from v to p has an angle in [0, 180) from +x, else 1."""
    dy = points[p, 1] - points[v, 1]
    return 0 if dy > 0.0 or (dy == 0.0 and points[p, 0] > points[v, 0]) else 1


@kernel
def _overlapping_fans(points, triangles, neighbors, n_fans):
    """Where several boundary fans meet at a vertex: the first such vertex where the
    direction of some fan's first edge v -> s is covered by more than one corner
    (closed wedges [a, b], which contain s exactly when orient(v, a, s) >= 0 and
    orient(v, s, b) >= 0), or -1. Two arcs of the circle that overlap contain one
    another's start, so this finds every overlap, and a fan that reaches around to
    its own start."""
    n = points.shape[0]
    offsets = np.zeros(n + 1, dtype=np.int64)
    for v in range(n):
        offsets[v + 1] = offsets[v] + (n_fans[v] if n_fans[v] > 1 else 0)
    starts = np.empty(offsets[n], dtype=np.int64)
    fill = offsets[:n].copy()
    for t in range(triangles.shape[0]):
        for k in range(3):
            v = triangles[t, k]
            if n_fans[v] > 1 and neighbors[t, (k + 2) % 3] < 0:
                starts[fill[v]] = triangles[t, (k + 1) % 3]
                fill[v] += 1
    covered = np.zeros(offsets[n], dtype=np.int64)
    for t in range(triangles.shape[0]):
        for k in range(3):
            v = triangles[t, k]
            if n_fans[v] < 2:
                continue
            a = triangles[t, (k + 1) % 3]
            b = triangles[t, (k + 2) % 3]
            vx, vy = points[v, 0], points[v, 1]
            for j in range(offsets[v], offsets[v + 1]):
                sx, sy = points[starts[j], 0], points[starts[j], 1]
                if (orient2d(vx, vy, points[a, 0], points[a, 1], sx, sy) >= 0.0
                        and orient2d(vx, vy, sx, sy, points[b, 0], points[b, 1]) >= 0.0):
                    covered[j] += 1
    for v in range(n):
        for j in range(offsets[v], offsets[v + 1]):
            if covered[j] != 1:
                return v
    return -1
