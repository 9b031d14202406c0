"""From the half-edge arrays (with ghosts) to the flat arrays users see.

Output triangles follow Triangle's conventions: vertices counterclockwise, and
``neighbors[t, j]`` is the triangle across the edge opposite vertex j (-1 on the hull).
Half-edge ``3t + k`` runs from vertex k to vertex k + 1, so it is opposite vertex k + 2.
"""
import numpy as np

from ._config import helper, kernel
from .trimesh import DEAD, is_ghost, next_edge, triangle_of

# index_prototype arguments: the dtype of the index and marker results (int64 for the
# Grid, int32 for PyPI triangle's arrays)
INDEX_INT64 = np.zeros(0, dtype=np.int64)
INDEX_INT32 = np.zeros(0, dtype=np.int32)
HELPER = -(2**62)  # inputs.HELPER_MARKER: -r's scaffolding edges, no marker of their own


@kernel
def number_kept_triangles(tri_vertex, n_triangles, keep):
    """New number of each real triangle t with keep[t] (carving's verdict; all true for a
    point set), -1 for the others: (n_triangles,) int32, and their count."""
    new_id = np.full(n_triangles, -1, dtype=np.int32)  # int32: read at random, half the cache footprint
    m = 0
    for t in range(n_triangles):
        if keep[t] and tri_vertex[3 * t] != DEAD and not is_ghost(tri_vertex, t):
            new_id[t] = m
            m += 1
    return new_id, m


@helper
def _label(order, v):
    """Output number of internal vertex v: order[v] for the input vertices (sorted along
    the Hilbert curve), v itself for vertices added later (their numbers follow on)."""
    return order[v] if v < order.shape[0] else v


@kernel
def triangles_and_neighbors(tri_vertex, twin, new_id, m, order, index_prototype):
    """(m, 3) triangles with vertices relabelled (see _label), and (m, 3) neighbours,
    both of index_prototype's dtype (a (0,) array: int64, or int32 for PyPI triangle's
    arrays)."""
    triangles = np.empty((m, 3), dtype=index_prototype.dtype)
    neighbors = np.empty((m, 3), dtype=index_prototype.dtype)
    for t in range(new_id.shape[0]):
        i = new_id[t]
        if i < 0:
            continue
        for k in range(3):
            e = 3 * t + k
            triangles[i, k] = _label(order, tri_vertex[e])
            # half-edge k is opposite vertex (k + 2) % 3
            neighbors[i, (k + 2) % 3] = new_id[triangle_of(twin[e])]
    return triangles, neighbors


@kernel
def unique_edges(tri_vertex, twin, new_id, vertex_label):
    """Each edge of the real triangles once: (k, 2) int64 endpoints, (k,) int64 marker (1 on the hull)."""
    n_half = 3 * new_id.shape[0]
    count = 0
    for e in range(n_half):
        if new_id[triangle_of(e)] >= 0 and (new_id[triangle_of(twin[e])] < 0 or e < twin[e]):
            count += 1
    edges = np.empty((count, 2), dtype=np.int64)
    markers = np.empty(count, dtype=np.int64)
    j = 0
    for e in range(n_half):
        if new_id[triangle_of(e)] < 0:
            continue
        on_hull = new_id[triangle_of(twin[e])] < 0
        if on_hull or e < twin[e]:
            edges[j, 0] = vertex_label[tri_vertex[e]]
            edges[j, 1] = vertex_label[tri_vertex[next_edge(e)]]
            markers[j] = 1 if on_hull else 0
            j += 1
    return edges, markers


@kernel
def hull_cycle(tri_vertex, twin, n_triangles, n_vertices):
    """Hull vertices in counterclockwise order, (h,) int64 (internal vertex numbers).

    Every vertex on the hull boundary is listed, including those in the middle of a
    straight run, because each is an endpoint of a hull edge of the triangulation.
    """
    successor = np.full(n_vertices, -1, dtype=np.int64)
    first = -1
    h = 0
    for t in range(n_triangles):
        if tri_vertex[3 * t] == DEAD or is_ghost(tri_vertex, t):
            continue
        for k in range(3):
            e = 3 * t + k
            if is_ghost(tri_vertex, triangle_of(twin[e])):
                a = tri_vertex[e]
                successor[a] = tri_vertex[next_edge(e)]
                if first < 0:
                    first = a
                h += 1
    cycle = np.empty(h, dtype=np.int64)
    v = first
    for i in range(h):
        cycle[i] = v
        v = successor[v]
    return cycle


@kernel
def hull_in_caller_order(tri_vertex, twin, n_triangles, order):
    """The hull cycle (see hull_cycle) in the caller's numbering (order: internal vertex
    -> caller's number), counterclockwise from its smallest vertex: (h,) int64."""
    cycle = hull_cycle(tri_vertex, twin, n_triangles, order.shape[0])
    h = cycle.shape[0]
    first = 0
    for i in range(h):
        if order[cycle[i]] < order[cycle[first]]:
            first = i
    hull = np.empty(h, dtype=np.int64)
    for i in range(h):
        hull[i] = order[cycle[(first + i) % h]]
    return hull


@kernel
def duplicates_in_caller_order(order, duplicate_internal):
    """The exact duplicates the triangulation merged, in the caller's numbering:
    duplicate_of (n,) int64 (the point each duplicate repeats, else -1) and their count.
    duplicate_internal (n,) int64: triangulate_sorted's duplicate_of, internal numbers."""
    n = order.shape[0]
    duplicate_of = np.full(n, -1, dtype=np.int64)
    count = 0
    for i in range(n):
        d = duplicate_internal[i]
        if d >= 0:
            duplicate_of[order[i]] = order[d]
            count += 1
    return duplicate_of, count


@kernel
def boundary_faces(tri_vertex, twin, edge_mark, new_id, neighbors, order, marker_of_id, point_markers,
                   domain_on_right):
    """Boundary faces of a carved mesh and Triangle's boundary markers.

    A boundary face is a constrained edge with a live triangle on at least one side
    (each interior one once), or an unconstrained edge between a live triangle and a
    carved or ghost one (hull edges kept by -c). new_id and neighbors as made by
    triangles_and_neighbors (whether the other side is live is read from neighbors, in
    order, rather than from new_id at random); vertices relabelled as there.
    ``marker_of_id[id]`` is the input marker of segment id (id 0: no segment, marker 0).
    Markers: an edge on the mesh boundary whose marker is 0 gets 1. Vertex markers
    (``point_markers``, output numbering, updated in place; the input vertices and
    crossings already hold segment_vertex_markers' verdict): a vertex whose marker is
    still 0 (a Steiner point) takes the marker of the segment it lies on (the smallest
    id, i.e. first in input order, if several); one still 0 after that and on a
    boundary face whose marker is 1 by default (a 0-marker segment on the mesh boundary,
    a -c hull edge) gets 1, as Triangle's carving and -c give it.

    Returns bfaces (k, 2) (oriented with a live triangle on the left, or with
    domain_on_right on its right as Triangle lists segments) and markers (k,), of
    point_markers' dtype.
    """
    # (loops over triangles and their three half-edges, not over half-edges: no e // 3
    # and e % 3 per half-edge; docs/design-notes.md)
    n_half = 3 * new_id.shape[0]
    is_bface = np.zeros(n_half, dtype=np.bool_)
    count = 0
    for t in range(new_id.shape[0]):
        i = new_id[t]
        if i < 0:
            continue
        for k in range(3):
            e = 3 * t + k
            # half-edge k is opposite vertex (k + 2) % 3
            if neighbors[i, (k + 2) % 3] < 0 or (edge_mark[e] != 0 and e < twin[e]):
                is_bface[e] = True
                count += 1
    bfaces = np.empty((count, 2), dtype=point_markers.dtype)
    markers = np.empty(count, dtype=point_markers.dtype)
    first = 1 if domain_on_right else 0
    explicit = np.zeros(count, dtype=np.bool_)
    face_id = np.zeros(count, dtype=np.int64)
    j = 0
    for t in range(new_id.shape[0]):
        i = new_id[t]
        if i < 0:
            continue
        for k in range(3):
            e = 3 * t + k
            if not is_bface[e]:
                continue
            bfaces[j, first] = _label(order, tri_vertex[e])
            bfaces[j, 1 - first] = _label(order, tri_vertex[3 * t + (k + 1) % 3])
            m = marker_of_id[edge_mark[e]]
            face_id[j] = edge_mark[e]
            explicit[j] = m != 0 and m != HELPER
            if m == 0 and neighbors[i, (k + 2) % 3] < 0:
                m = 1
            markers[j] = m
            j += 1
    given = point_markers != 0
    best = np.zeros(point_markers.shape[0], dtype=np.int64)  # smallest segment id so far
    for i in range(count):  # segments with a marker, the first in input order winning
        if explicit[i]:
            for k in range(2):
                v = bfaces[i, k]
                if not given[v] and (best[v] == 0 or face_id[i] < best[v]):
                    best[v] = face_id[i]
                    point_markers[v] = markers[i]
    for i in range(count):  # then the default 1 of the boundary (never a 0 over it)
        if not explicit[i] and markers[i] != 0 and markers[i] != HELPER:
            for k in range(2):
                v = bfaces[i, k]
                if point_markers[v] == 0:
                    point_markers[v] = markers[i]
    return bfaces, markers


@kernel
def segment_vertex_markers(tri_vertex, twin, edge_mark, n_tri, n_points, seg_markers, alive):
    """Triangle's vertex markers from the segments, before carving (Triangle marks
    vertices as it inserts segments, so a carved segment's ends keep its marker):
    (n_points,) int64 in internal numbering. A vertex on a segment (an end, a vertex it
    passes through, a crossing) takes the marker of the first such segment in input order
    (segment id i + 1 is the i-th kept input row, ids in input order; -c's hull segments
    follow them) whose marker is nonzero; a vertex still 0 on a constrained edge with a
    carved or ghost triangle on a side (-c's hull, a 0-marker segment that carving
    reaches, which Triangle's carving marks 1) gets 1. seg_markers (s,) int64: the
    marker of segment id i + 1 (HELPER: none); alive (n_tri,) bool: carving's verdict."""
    out = np.zeros(n_points, dtype=np.int64)
    best = np.zeros(n_points, dtype=np.int64)
    for e in range(3 * n_tri):
        a = tri_vertex[e]
        if a < 0 or tri_vertex[3 * triangle_of(e)] == DEAD:
            continue
        s = edge_mark[e]
        if s <= 0 or s > seg_markers.shape[0]:
            continue
        m = seg_markers[s - 1]
        if m == 0 or m == HELPER:
            continue
        if best[a] == 0 or s < best[a]:
            best[a] = s
            out[a] = m
    for e in range(3 * n_tri):
        a = tri_vertex[e]
        if a < 0 or tri_vertex[3 * triangle_of(e)] == DEAD or edge_mark[e] == 0:
            continue
        t, u = triangle_of(e), triangle_of(twin[e])
        if out[a] == 0 and (is_ghost(tri_vertex, t) or is_ghost(tri_vertex, u) or not alive[t] or not alive[u]):
            out[a] = 1
    return out


@kernel
def extract_mesh(tri_vertex, twin, edge_mark, n_tri, keep, order, n_points, region_attr,
                 segment_markers, input_points, input_markers, points, attributes, index_prototype,
                 domain_on_right, early_markers):
    """Everything a carved (and refined) mesh hands to the Grid, in one call.

    Internal vertex i < n = len(order) is output vertex order[i], later ones keep their
    number. keep (n_tri,): carving's verdict per triangle slot; region_attr (n_tri,)
    float64 per slot; segment_markers (s,) int64: the input marker of segment id i + 1;
    input_points (n, 2) float64 and input_markers (n,) int64 in the caller's order;
    points (>= n_points, 2) and attributes (>= n_points, na) float64 in internal
    numbering (the vertices past n added by the mesher). index_prototype (0,) int64 or
    int32: the dtype of the index and marker results; domain_on_right: bfaces as Triangle
    lists segments (see boundary_faces); early_markers (k <= n_points,) int64 internal
    numbering: segment_vertex_markers' verdict for the first k vertices.

    Returns triangles (m, 3), neighbors (m, 3), triangle regions (m,) float64, bfaces
    (k, 2) and their markers (k,) (see boundary_faces), and in output numbering the
    points (n_points, 2) float64, their markers (n_points,) and attributes (n_points,
    na) float64.
    """
    n = order.shape[0]
    new_id, m = number_kept_triangles(tri_vertex, n_tri, keep)
    triangles, neighbors = triangles_and_neighbors(tri_vertex, twin, new_id, m, order, index_prototype)
    out_region = np.empty(m)
    for t in range(n_tri):
        i = new_id[t]
        if i >= 0:
            out_region[i] = region_attr[t]
    marker_of_id = np.zeros(segment_markers.shape[0] + 1, dtype=np.int64)
    marker_of_id[1:] = segment_markers
    point_markers = np.zeros(n_points, dtype=index_prototype.dtype)
    point_markers[:n] = input_markers
    for i in range(min(early_markers.shape[0], n_points)):  # the segments' verdict (segment_vertex_markers)
        v = order[i] if i < n else i
        if point_markers[v] == 0:
            point_markers[v] = early_markers[i]
    bfaces, markers = boundary_faces(tri_vertex, twin, edge_mark, new_id, neighbors, order, marker_of_id,
                                     point_markers, domain_on_right)
    out_points = np.empty((n_points, 2))
    out_points[:n] = input_points
    out_points[n:] = points[n:n_points]
    na = attributes.shape[1]
    out_attributes = np.empty((n_points, na))
    for i in range(n_points):
        v = order[i] if i < n else i
        for k in range(na):
            out_attributes[v, k] = attributes[i, k]
    return triangles, neighbors, out_region, bfaces, markers, out_points, point_markers, out_attributes
