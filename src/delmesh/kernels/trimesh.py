"""The triangulation data structure: flat half-edge arrays, and its primitives.

Conventions (every kernel in delmesh relies on them)
----------------------------------------------------
A triangulation of ``n`` vertices lives in three flat arrays indexed by *half-edge*:

- triangle ``t`` owns the half-edges ``3t, 3t+1, 3t+2``, in counterclockwise order;
- ``tri_vertex[e]`` is the vertex the half-edge ``e`` starts from; ``e`` runs from
  ``tri_vertex[e]`` to ``tri_vertex[next_edge(e)]``;
- ``twin[e]`` is the oppositely directed half-edge of the neighbouring triangle;
- ``edge_mark[e]`` is 0 for an ordinary edge; later stages store constraint flags and
  boundary markers there (both halves of an edge carry the same mark).

Navigation::

    next_edge(e) = e + 1 if e % 3 < 2 else e - 2      (the next half-edge, CCW, in t)
    prev_edge(e) = e - 1 if e % 3 > 0 else e + 2      (the previous one)
    triangle_of(e) = e // 3
    onext(e)     = twin[prev_edge(e)]                  (next half-edge out of the same
                                                         vertex, rotating CCW)

The hull is closed by *ghost triangles*: each convex-hull edge ``a -> b`` (interior to
its left) has a twin ``b -> a`` in a ghost triangle whose third vertex is the vertex at
infinity, ``GHOST = -1``. With ghosts every half-edge has a twin, a point outside the
hull is "inside" the ghost triangle of a hull edge that sees it, and insertion needs no
special cases. A ghost triangle's circumcircle degenerates to the open half-plane beyond
its hull edge. Ghost triangles are dropped when a mesh is extracted.

Dead triangles (removed by later stages) have ``tri_vertex[3t] == DEAD``; compaction
renumbers the survivors.

Edge flip (``flip(e)``, e = a -> b; apex p of e's triangle, apex w of its twin's)::

          p                      p
         / \\                    /|\\
        /   \\                  / | \\
       /  e  \\                /  |  \\
      a ----> b      ==>      a   |   b
       \\ <--- /                \\  |  /
        \\ f  /                  \\ | /
         \\  /                    \\|/
          w                       w

    before: t(e) = (a, b, p), t(f) = (b, a, w)
    after:  t(e) = (a, w, p) with e = a -> w,   t(f) = (b, p, w) with f = b -> p

The triangle numbers stay; after the flip the half-edges opposite p are ``e`` and
``prev_edge(f)`` — the Lawson loop pushes exactly these two.
"""
import numpy as np

from ._config import helper, kernel

GHOST = -1  # the vertex at infinity
DEAD = -2  # tri_vertex[3t] of a deleted triangle


# Half-edge numbers are never negative, so the corner e % 3 is taken unsigned: a
# multiply and a shift, without the sign corrections of Python's modulo that numba
# compiles for a signed e (a dozen instructions; next_edge and prev_edge run thousands
# of times per small mesh, on the hottest paths).
_THREE = np.uint64(3)
_TWO = np.uint64(2)
_ZERO = np.uint64(0)


@helper
def next_edge(e):
    """The next half-edge counterclockwise in e's triangle (e >= 0)."""
    return e + 1 if np.uint64(e) % _THREE != _TWO else e - 2


@helper
def prev_edge(e):
    """The previous half-edge counterclockwise in e's triangle (e >= 0)."""
    return e - 1 if np.uint64(e) % _THREE != _ZERO else e + 2


@helper
def triangle_of(e):
    """The triangle of half-edge e (e >= 0): e // 3, taken unsigned (see next_edge)."""
    return np.int64(np.uint64(e) // _THREE)


@kernel
def allocate(n_triangles):
    """Empty arrays for ``n_triangles`` triangles: tri_vertex, twin, edge_mark, each (3m,) int32."""
    size = 3 * n_triangles
    tri_vertex = np.full(size, DEAD, dtype=np.int32)
    twin = np.full(size, -1, dtype=np.int32)
    edge_mark = np.zeros(size, dtype=np.int32)
    return tri_vertex, twin, edge_mark


@kernel
def ensure_capacity(tri_vertex, twin, edge_mark, n_used, n_more):
    """Arrays with room for ``n_used + n_more`` triangles (doubling; the same arrays if they fit)."""
    capacity = tri_vertex.shape[0] // 3
    needed = n_used + n_more
    if needed <= capacity:
        return tri_vertex, twin, edge_mark
    new_capacity = max(needed, 2 * capacity)
    tv, tw, mk = allocate(new_capacity)
    tv[: 3 * n_used] = tri_vertex[: 3 * n_used]
    tw[: 3 * n_used] = twin[: 3 * n_used]
    mk[: 3 * n_used] = edge_mark[: 3 * n_used]
    return tv, tw, mk


@helper
def is_ghost(tri_vertex, t):
    """True if triangle t has the vertex at infinity."""
    return tri_vertex[3 * t] < 0 or tri_vertex[3 * t + 1] < 0 or tri_vertex[3 * t + 2] < 0


@helper
def link(twin, e, f):
    """Make half-edges e and f twins of each other."""
    twin[e] = f
    twin[f] = e


@helper
def set_triangle(tri_vertex, t, a, b, c):
    """Set triangle t's vertices to (a, b, c), counterclockwise."""
    tri_vertex[3 * t] = a
    tri_vertex[3 * t + 1] = b
    tri_vertex[3 * t + 2] = c


@helper
def flip(tri_vertex, twin, edge_mark, e):
    """Flip the edge of half-edge e (see the module docstring's picture).

    The caller guarantees that the quadrilateral a, w, b, p is strictly convex and the
    edge is not constrained.
    """
    f = twin[e]
    e_next = next_edge(e)
    e_prev = prev_edge(e)
    f_next = next_edge(f)
    f_prev = prev_edge(f)
    p = tri_vertex[e_prev]
    w = tri_vertex[f_prev]
    outer_e_next = twin[e_next]  # b -> p side, moves to f
    outer_f_next = twin[f_next]  # a -> w side, moves to e
    mark_e_next = edge_mark[e_next]
    mark_f_next = edge_mark[f_next]
    tri_vertex[e_next] = w
    tri_vertex[f_next] = p
    link(twin, e, outer_f_next)
    link(twin, f, outer_e_next)
    link(twin, e_next, f_next)
    edge_mark[e] = mark_f_next
    edge_mark[f] = mark_e_next
    edge_mark[e_next] = 0
    edge_mark[f_next] = 0


@helper
def unflip(tri_vertex, twin, edge_mark, e):
    """Undo ``flip(e)`` exactly (same slots, same rotations), given the state it left.

    After the flip the new diagonal is next_edge(e) with twin next_edge(f), f the old
    twin of e; the unconstrained old diagonal gets mark 0 back.
    """
    e_next = next_edge(e)
    f_next = twin[e_next]
    f = prev_edge(f_next)
    a = tri_vertex[e]
    b = tri_vertex[f]
    outer_f_next = twin[e]
    outer_e_next = twin[f]
    mark_f_next = edge_mark[e]
    mark_e_next = edge_mark[f]
    tri_vertex[e_next] = b
    tri_vertex[f_next] = a
    link(twin, e, f)
    link(twin, e_next, outer_e_next)
    link(twin, f_next, outer_f_next)
    edge_mark[e] = 0
    edge_mark[f] = 0
    edge_mark[e_next] = mark_e_next
    edge_mark[f_next] = mark_f_next


@helper
def set_vertex_edges_after_flip(tri_vertex, vertex_edge, e, f):
    """Keep ``vertex_edge`` (one outgoing half-edge per vertex) valid after ``flip(e)``.

    f is the old twin of e. After the flip e, f and their predecessors leave the four
    vertices of the quadrilateral (see the picture above).
    """
    set_vertex_edge(tri_vertex, vertex_edge, e)
    set_vertex_edge(tri_vertex, vertex_edge, f)
    set_vertex_edge(tri_vertex, vertex_edge, prev_edge(e))
    set_vertex_edge(tri_vertex, vertex_edge, prev_edge(f))


@helper
def set_vertex_edge(tri_vertex, vertex_edge, h):
    v = tri_vertex[h]
    if v >= 0:  # the vertex at infinity has no entry
        vertex_edge[v] = h


@helper
def insert_in_triangle(tri_vertex, twin, edge_mark, t, p, t1, t2):
    """Split triangle t = (a, b, c) by the new vertex p into (a,b,p), (b,c,p), (c,a,p).

    t keeps (a, b, p); t1 and t2 are free triangle slots that receive the others.
    Afterwards the half-edges opposite p are 3t, 3t1, 3t2.
    """
    e0 = 3 * t
    a = tri_vertex[e0]
    b = tri_vertex[e0 + 1]
    c = tri_vertex[e0 + 2]
    out1 = twin[e0 + 1]
    out2 = twin[e0 + 2]
    mark1 = edge_mark[e0 + 1]
    mark2 = edge_mark[e0 + 2]
    f0 = 3 * t1
    g0 = 3 * t2
    set_triangle(tri_vertex, t, a, b, p)
    set_triangle(tri_vertex, t1, b, c, p)
    set_triangle(tri_vertex, t2, c, a, p)
    link(twin, f0, out1)
    link(twin, g0, out2)
    edge_mark[f0] = mark1
    edge_mark[g0] = mark2
    link(twin, e0 + 1, f0 + 2)
    link(twin, f0 + 1, g0 + 2)
    link(twin, g0 + 1, e0 + 2)
    edge_mark[e0 + 1] = 0
    edge_mark[e0 + 2] = 0
    edge_mark[f0 + 1] = 0
    edge_mark[f0 + 2] = 0
    edge_mark[g0 + 1] = 0
    edge_mark[g0 + 2] = 0


@helper
def split_edge(tri_vertex, twin, edge_mark, e, p, t3, t4):
    """Split the edge of half-edge e = a -> b by the new vertex p lying on it.

    e's triangle (a, b, c) becomes (c, a, p) and t3 = (b, c, p); the twin's triangle
    (b, a, d) becomes (d, b, p) and t4 = (a, d, p). The two halves of the split edge keep
    its mark. Afterwards the half-edges opposite p are the first half-edges of the four
    triangles.
    """
    f = twin[e]
    t1 = triangle_of(e)
    t2 = triangle_of(f)
    a = tri_vertex[e]
    b = tri_vertex[next_edge(e)]
    c = tri_vertex[prev_edge(e)]
    d = tri_vertex[prev_edge(f)]
    mark = edge_mark[e]
    out_bc = twin[next_edge(e)]
    out_ca = twin[prev_edge(e)]
    out_ad = twin[next_edge(f)]
    out_db = twin[prev_edge(f)]
    mark_bc = edge_mark[next_edge(e)]
    mark_ca = edge_mark[prev_edge(e)]
    mark_ad = edge_mark[next_edge(f)]
    mark_db = edge_mark[prev_edge(f)]
    set_triangle(tri_vertex, t1, c, a, p)
    set_triangle(tri_vertex, t3, b, c, p)
    set_triangle(tri_vertex, t2, d, b, p)
    set_triangle(tri_vertex, t4, a, d, p)
    e1 = 3 * t1
    e3 = 3 * t3
    e2 = 3 * t2
    e4 = 3 * t4
    link(twin, e1, out_ca)
    link(twin, e3, out_bc)
    link(twin, e2, out_db)
    link(twin, e4, out_ad)
    edge_mark[e1] = mark_ca
    edge_mark[e3] = mark_bc
    edge_mark[e2] = mark_db
    edge_mark[e4] = mark_ad
    # interior spokes
    link(twin, e1 + 1, e4 + 2)  # a -> p  with  p -> a
    link(twin, e1 + 2, e3 + 1)  # p -> c  with  c -> p
    link(twin, e3 + 2, e2 + 1)  # p -> b  with  b -> p
    link(twin, e2 + 2, e4 + 1)  # p -> d  with  d -> p
    edge_mark[e1 + 1] = mark
    edge_mark[e4 + 2] = mark
    edge_mark[e3 + 2] = mark
    edge_mark[e2 + 1] = mark
    edge_mark[e1 + 2] = 0
    edge_mark[e3 + 1] = 0
    edge_mark[e2 + 2] = 0
    edge_mark[e4 + 1] = 0


@helper
def uninsert_in_triangle(tri_vertex, twin, edge_mark, t, t1, t2):
    """Undo ``insert_in_triangle(t, p, t1, t2)`` (with every flip since undone): t gets
    back (a, b, c), its outer twins and marks; the slots t1, t2 are free again."""
    e0 = 3 * t
    f0 = 3 * t1
    g0 = 3 * t2
    tri_vertex[e0 + 2] = tri_vertex[f0 + 1]
    link(twin, e0 + 1, twin[f0])
    link(twin, e0 + 2, twin[g0])
    edge_mark[e0 + 1] = edge_mark[f0]
    edge_mark[e0 + 2] = edge_mark[g0]


@helper
def unsplit_edge(tri_vertex, twin, edge_mark, e, f, t3, t4):
    """Undo ``split_edge(e, p, t3, t4)`` (with every flip since undone); f is the old twin
    of e. Both triangles get back their vertices in their old rotation; t3, t4 are free."""
    e1 = 3 * triangle_of(e)
    e2 = 3 * triangle_of(f)
    e3 = 3 * t3
    e4 = 3 * t4
    c = tri_vertex[e1]
    a = tri_vertex[e1 + 1]
    b = tri_vertex[e3]
    d = tri_vertex[e2]
    out_ca, out_bc, out_db, out_ad = twin[e1], twin[e3], twin[e2], twin[e4]
    mark_ca, mark_bc, mark_db, mark_ad = edge_mark[e1], edge_mark[e3], edge_mark[e2], edge_mark[e4]
    mark = edge_mark[e1 + 1]
    tri_vertex[e] = a
    tri_vertex[next_edge(e)] = b
    tri_vertex[prev_edge(e)] = c
    tri_vertex[f] = b
    tri_vertex[next_edge(f)] = a
    tri_vertex[prev_edge(f)] = d
    link(twin, e, f)
    link(twin, next_edge(e), out_bc)
    link(twin, prev_edge(e), out_ca)
    link(twin, next_edge(f), out_ad)
    link(twin, prev_edge(f), out_db)
    edge_mark[e] = mark
    edge_mark[f] = mark
    edge_mark[next_edge(e)] = mark_bc
    edge_mark[prev_edge(e)] = mark_ca
    edge_mark[next_edge(f)] = mark_ad
    edge_mark[prev_edge(f)] = mark_db
