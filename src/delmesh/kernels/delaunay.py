"""Delaunay triangulation of a point set: incremental insertion with Lawson flips.

The points arrive already in insertion order (the caller sorts them along a Hilbert
curve and copies the coordinates into that order, so that consecutive insertions touch
neighbouring memory). Each point is located by a visibility walk from the triangle of
the previous insertion, inserted by splitting the triangle (or edge) containing it,
and the Delaunay property is restored by Lawson's edge flips from an explicit stack.
Every decision is an exact predicate, so the result is exactly Delaunay for any input:
cocircular points give one of the valid triangulations, exact duplicates are reported
and skipped.

With ghost triangles (see trimesh.py) a point outside the hull lies in the ghost
triangle of a hull edge that sees it; splitting that ghost and flipping repairs the
hull with the same code path. The flip rule for an edge with a ghost on one side is
"flip if the real triangle the flip would create is strictly counterclockwise".

The triangulation of n points with ghosts has exactly 2n - 2 triangles (Euler), so the
arrays are allocated once and never grow here.
"""
import numpy as np

from ._config import helper, inlined_helper, kernel
from .sort import gather_rows, hilbert_order
from .predicates import incircle, orient2d
from .trimesh import (
    GHOST,
    flip,
    insert_in_triangle,
    is_ghost,
    next_edge,
    prev_edge,
    link,
    set_triangle,
    set_vertex_edges_after_flip,
    split_edge,
    triangle_of,
)

# Result codes of locate()
IN_TRIANGLE = 0
ON_EDGE = 1
ON_VERTEX = 2
IN_GHOST = 3
WALK_FAILED = 4


@helper
def _orient_edge(points, a, b, p):
    return orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], points[p, 0], points[p, 1])


@inlined_helper
def locate(points, tri_vertex, twin, start, px, py):
    """Walk from real triangle ``start`` towards the point (px, py).

    Returns (code, half-edge): IN_TRIANGLE and any half-edge of the triangle holding p
    strictly inside; ON_EDGE and a half-edge whose segment holds p; ON_VERTEX and a
    half-edge starting at the vertex equal to p; IN_GHOST and the ghost triangle's hull
    half-edge that p sees strictly from outside; WALK_FAILED if the step bound was hit.

    This is the visibility walk: cross any edge that has p strictly on its far side.
    In a Delaunay triangulation it cannot cycle (Edelsbrunner's acyclicity of the
    in-front-of relation), so no randomisation is needed; the step bound only guards
    against a bug, and the caller then scans exhaustively.
    """
    t = start
    came_from = -1  # half-edge of t through which the walk entered
    max_steps = tri_vertex.shape[0] + 16
    for _ in range(max_steps):
        e0 = 3 * t
        moved = False
        zeros = 0
        zero_edge = -1
        for k in range(3):
            e = e0 + k
            if e == came_from:
                continue  # p is strictly on the inner side of the entry edge
            a = tri_vertex[e]
            b = tri_vertex[next_edge(e)]
            o = orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], px, py)
            if o < 0.0:
                f = twin[e]
                t = triangle_of(f)
                came_from = f
                if is_ghost(tri_vertex, t):
                    return IN_GHOST, f
                moved = True
                break
            if o == 0.0:
                zeros += 1
                zero_edge = e
        if moved:
            continue
        if zeros == 0:
            return IN_TRIANGLE, e0
        if zeros == 1:
            return ON_EDGE, zero_edge
        # p is on two edge lines of a proper triangle: it is their common vertex.
        for k in range(3):
            e = e0 + k
            v = tri_vertex[e]
            if points[v, 0] == px and points[v, 1] == py:
                return ON_VERTEX, e
        return WALK_FAILED, -1
    return WALK_FAILED, -1


@helper
def locate_exhaustive(points, tri_vertex, twin, n_triangles, px, py):
    """Locate (px, py) by testing every triangle (the fallback of ``locate``); same codes."""
    for t in range(n_triangles):
        if is_ghost(tri_vertex, t):
            continue
        e0 = 3 * t
        zeros = 0
        zero_edge = -1
        outside = False
        for k in range(3):
            e = e0 + k
            a = tri_vertex[e]
            b = tri_vertex[next_edge(e)]
            o = orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], px, py)
            if o < 0.0:
                outside = True
                break
            if o == 0.0:
                zeros += 1
                zero_edge = e
        if outside:
            continue
        if zeros == 0:
            return IN_TRIANGLE, e0
        if zeros == 1:
            return ON_EDGE, zero_edge
        for k in range(3):
            v = tri_vertex[e0 + k]
            if points[v, 0] == px and points[v, 1] == py:
                return ON_VERTEX, e0 + k
    # Outside the hull: find a ghost whose hull edge p sees strictly.
    for t in range(n_triangles):
        if not is_ghost(tri_vertex, t):
            continue
        for k in range(3):
            e = 3 * t + k
            a = tri_vertex[e]
            b = tri_vertex[next_edge(e)]
            # e is the ghost side of a hull edge: the hull's interior is to its right
            if a >= 0 and b >= 0:
                if orient2d(points[a, 0], points[a, 1], points[b, 0], points[b, 1], px, py) > 0.0:
                    return IN_GHOST, e
    return WALK_FAILED, -1


@inlined_helper
def legalize(points, tri_vertex, twin, edge_mark, stack, n_stack, vertex_edge, log_flips):
    """Lawson's flips: pop half-edges opposite the new vertex and flip illegal ones.

    ``stack[:n_stack]`` holds half-edges whose triangle's apex is the new vertex p.
    Constrained edges (edge_mark != 0) are never flipped. If ``vertex_edge`` is not
    empty it is kept valid (one outgoing half-edge per vertex) through the flips. With
    ``log_flips`` the flipped half-edges are recorded from the end of ``stack`` down
    (``stack[-1]`` first), so that the caller can undo the insertion with ``unflip``;
    the stack must then hold 3 entries per flip, plus the initial ones.
    Returns (a half-edge of a real triangle incident to p, the next walk's start;
    the number of flips logged).
    """
    track = vertex_edge.shape[0] > 0
    last_real = -1
    n_log = 0
    while n_stack > 0:
        n_stack -= 1
        e = stack[n_stack]
        f = twin[e]
        a = tri_vertex[e]
        b = tri_vertex[next_edge(e)]
        p = tri_vertex[prev_edge(e)]
        w = tri_vertex[prev_edge(f)]
        if edge_mark[e] != 0 or w == GHOST:
            if a >= 0 and b >= 0:
                last_real = e
            continue
        if a == GHOST:
            # e's triangle is a ghost; the flip would create the real triangle (b, p, w)
            do_flip = _orient_edge(points, b, p, w) > 0.0
        elif b == GHOST:
            # the flip would create the real triangle (a, w, p)
            do_flip = _orient_edge(points, a, w, p) > 0.0
        else:
            do_flip = (
                incircle(
                    points[a, 0], points[a, 1], points[b, 0], points[b, 1],
                    points[p, 0], points[p, 1], points[w, 0], points[w, 1],
                )
                > 0.0
            )
        if do_flip:
            flip(tri_vertex, twin, edge_mark, e)
            if track:
                set_vertex_edges_after_flip(tri_vertex, vertex_edge, e, f)
            if log_flips:
                n_log += 1
                stack[stack.shape[0] - n_log] = e
            stack[n_stack] = e
            stack[n_stack + 1] = prev_edge(f)
            n_stack += 2
        elif a >= 0 and b >= 0:
            last_real = e
    return last_real, n_log


@helper
def _insert_points(points, tri_vertex, twin, edge_mark, duplicate_of, i0, i1, i2, n_tri, stack, resume):
    """Insert points resume[0], resume[0] + 1, ... (all but the first triangle's i0, i1, i2
    and duplicates, which get duplicate_of) into the triangulation, walking from
    triangle resume[1]. Returns (n_tri, code): 0 all done, 1 the flip stack is too small
    for the next point (resume says where to go on), 2 point location failed."""
    no_tracking = stack[:0]
    start = resume[1]
    for p in range(resume[0], points.shape[0]):
        if p == i0 or p == i1 or p == i2 or duplicate_of[p] >= 0:
            continue
        if stack.shape[0] < n_tri + 8:
            resume[0] = p
            resume[1] = start
            return n_tri, 1
        px = points[p, 0]
        py = points[p, 1]
        code, e = locate(points, tri_vertex, twin, start, px, py)
        if code == WALK_FAILED:  # cannot happen in a Delaunay triangulation
            code, e = locate_exhaustive(points, tri_vertex, twin, n_tri, px, py)
            if code == WALK_FAILED:
                return n_tri, 2
        if code == ON_VERTEX:
            duplicate_of[p] = tri_vertex[e]
            continue
        if code == ON_EDGE:
            t1 = triangle_of(e)
            t2 = triangle_of(twin[e])
            split_edge(tri_vertex, twin, edge_mark, e, p, n_tri, n_tri + 1)
            stack[0] = 3 * t1
            stack[1] = 3 * t2
            stack[2] = 3 * n_tri
            stack[3] = 3 * (n_tri + 1)
            n_tri += 2
            last, _ = legalize(points, tri_vertex, twin, edge_mark, stack, 4, no_tracking, False)
        else:  # IN_TRIANGLE or IN_GHOST
            # A ghost splits like any triangle: the piece holding its hull edge is real.
            t = triangle_of(e)
            insert_in_triangle(tri_vertex, twin, edge_mark, t, p, n_tri, n_tri + 1)
            stack[0] = 3 * t
            stack[1] = 3 * n_tri
            stack[2] = 3 * (n_tri + 1)
            n_tri += 2
            last, _ = legalize(points, tri_vertex, twin, edge_mark, stack, 3, no_tracking, False)
        if last >= 0:
            start = triangle_of(last)
    return n_tri, 0


@kernel
def triangulate_sorted(points):
    """Delaunay triangulation of (n, 2) float64 points given in insertion order.

    Returns (tri_vertex, twin, edge_mark, n_triangles, duplicate_of, status):
    the half-edge arrays including ghost triangles; ``duplicate_of[i]`` is the vertex
    that point i duplicates, or -1; status 0 on success, 1 if fewer than three distinct
    points or all points collinear (nothing is triangulated then).
    """
    n = points.shape[0]
    duplicate_of = np.full(n, -1, dtype=np.int64)
    # Uninitialised on purpose: every slot below n_tri is fully written by the
    # insertion primitives (marks included), and nothing reads beyond n_tri (filling
    # them costs first-touch page faults on large inputs: docs/design-notes.md).
    capacity = max(2 * n, 4)
    tri_vertex = np.empty(3 * capacity, dtype=np.int32)
    twin = np.empty(3 * capacity, dtype=np.int32)
    edge_mark = np.empty(3 * capacity, dtype=np.int32)
    edge_mark[:12] = 0
    # Find a first non-degenerate triangle: point 0, the first point distinct from it,
    # and the first point not collinear with both.
    i0 = 0
    i1 = -1
    for i in range(1, n):
        if points[i, 0] != points[0, 0] or points[i, 1] != points[0, 1]:
            i1 = i
            break
        duplicate_of[i] = 0
    if i1 < 0:
        return tri_vertex, twin, edge_mark, 0, duplicate_of, 1
    i2 = -1
    for i in range(i1 + 1, n):
        if _orient_edge(points, i0, i1, i) != 0.0:
            i2 = i
            break
    if i2 < 0:
        return tri_vertex, twin, edge_mark, 0, duplicate_of, 1
    a, b, c = i0, i1, i2
    if _orient_edge(points, a, b, c) < 0.0:
        b, c = c, b
    # real triangle 0 = (a, b, c); ghosts 1..3 across its edges a->b, b->c, c->a
    set_triangle(tri_vertex, 0, a, b, c)
    set_triangle(tri_vertex, 1, b, a, GHOST)
    set_triangle(tri_vertex, 2, c, b, GHOST)
    set_triangle(tri_vertex, 3, a, c, GHOST)
    link(twin, 0, 3)
    link(twin, 1, 6)
    link(twin, 2, 9)
    # ghost spokes: ghost (b,a,g) edge a->g pairs with ghost (a,c,g) edge g->a, etc.
    link(twin, 4, 11)  # a -> g  with  g -> a
    link(twin, 5, 7)   # g -> b  with  b -> g
    link(twin, 8, 10)  # g -> c  with  c -> g
    n_tri = 4
    # The insertion loop runs in a helper that never allocates: here, the flip stack's
    # reassignment when it grows would be reference-counted at every point.
    stack = np.empty(64, dtype=np.int64)
    resume = np.zeros(2, dtype=np.int64)  # next point to insert, triangle to walk from
    while True:
        n_tri, code = _insert_points(points, tri_vertex, twin, edge_mark, duplicate_of, i0, i1, i2,
                                     n_tri, stack, resume)
        if code == 0:
            break
        if code == 2:
            return tri_vertex, twin, edge_mark, n_tri, duplicate_of, 2
        stack = np.empty(2 * stack.shape[0] + n_tri + 8, dtype=np.int64)  # code 1: too small
    return tri_vertex, twin, edge_mark, n_tri, duplicate_of, 0


@kernel
def triangulate_in_hilbert_order(points, levels):
    """Sort (n, 2) float64 points along the Hilbert curve (``levels`` deep) and
    triangulate them: (order, sorted points, then triangulate_sorted's six results).
    One call instead of three: on small inputs the calls cost more than the sort."""
    order = hilbert_order(points, levels)
    sorted_points = gather_rows(points, order)
    tri_vertex, twin, edge_mark, n_tri, duplicate_of, status = triangulate_sorted(sorted_points)
    return order, sorted_points, tri_vertex, twin, edge_mark, n_tri, duplicate_of, status
