"""Second-order (six-node) triangles, as Triangle's ``-o2`` switch makes them.

Every edge of the mesh gets one new node at its midpoint, shared by the triangles on
both sides; a triangle's nodes are then its three corners followed by the midpoints of
the edges opposite corners 1, 2 and 3 (the layout of a six-node ``.ele`` file). The
corner vertices keep their numbers; the midpoints are numbered after them, in the
order Triangle creates them: cell by cell, and within a cell the edges opposite
corners 3, 1, 2 (counting corners from 1), each edge when its first cell is reached.
So, given the same corner triangles, the nodes come out numbered as Triangle's.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import inputs
from .errors import InvalidInputError

__all__ = ["SecondOrderMesh", "to_second_order"]


class SecondOrderMesh(NamedTuple):
    """The six-node version of a mesh: what :func:`to_second_order` returns, by name.

    ``delmesh.triangulate(..., "o2")`` puts one on ``Grid.second_order``. For a mesh of
    n corner vertices, m cells and e distinct edges:

    * points (n + e, 2) float64: the corners unchanged (``points[:n]`` is the Grid's
      ``points``), then one midpoint per edge, exactly ``(a + b) / 2``;
    * cells (m, 6) int64: the three corners (``cells[:, :3]`` is the Grid's ``cells``),
      then the midpoints of the edges opposite corners 0, 1 and 2;
    * point_markers (n + e,) int64: the corners' markers, then each edge's marker
      (the region of a bface on it, else 1 on the boundary, else 0);
    * point_attributes (n + e, na) float64: the corners', then each midpoint the mean
      of its edge's endpoints'.

    Examples
    --------
    >>> import delmesh
    >>> square = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]],
    ...           "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    >>> six = delmesh.triangulate(square, "pq30a0.1o2").second_order
    >>> six.points.shape, six.cells.shape, six.point_markers.shape
    ((41, 2), (16, 6), (41,))
    """

    points: np.ndarray
    cells: np.ndarray
    point_markers: np.ndarray
    point_attributes: np.ndarray

# Half-edges are taken per cell in Triangle's creation order: the edges opposite
# corners 2, 0, 1 (zero-based). Column i of the half-edge tables is the edge opposite
# corner _OPPOSITE[i]; the edge opposite corner k is in column _COLUMN[k].
_OPPOSITE = np.array([2, 0, 1])
_COLUMN = np.array([1, 2, 0])


def to_second_order(points, cells, neighbors=None, bfaces=None, bface_regions=None,
                    point_markers=None, point_attributes=None):
    """Six-node triangles from three-node ones.

    A bface that is no edge of a cell is ignored; of two bfaces on one edge the first
    one's region counts.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Finite real coordinates.
    cells : array_like, shape (m, 3)
        Zero-based vertex numbers.
    neighbors : array_like, shape (m, 3), optional
        Entry j the cell across the edge opposite corner j, -1 on the boundary (as
        ``Grid.neighbors``); saves finding the shared edges, and is checked against
        ``cells``.
    bfaces : array_like, shape (k, 2), optional
        Boundary faces, whose regions mark the midpoints on them.
    bface_regions : array_like, shape (k,), optional
        The bfaces' markers (default 1).
    point_markers : array_like, shape (n,), optional
        Default 0.
    point_attributes : array_like, shape (n, na), optional
        Default none (na = 0).

    Returns
    -------
    points2 : numpy.ndarray, shape (n + e, 2), float64
        The corners unchanged, then the midpoints of the e distinct edges, each exactly
        ``(a + b) / 2`` of its endpoints.
    cells6 : numpy.ndarray, shape (m, 6), int64
        The corners, then the midpoints of the edges opposite corners 0, 1, 2
        (Triangle's six-node order).
    markers2 : numpy.ndarray, shape (n + e,), int64
        The corners' point_markers; a midpoint takes its edge's marker: the region of
        the bface on that edge (wherever it is, inside or on the boundary), else 1 on
        the boundary (an edge of one cell), else 0.
    attributes2 : numpy.ndarray, shape (n + e, na), float64
        The corners' attributes, a midpoint the mean of its endpoints'.

    Raises
    ------
    InvalidInputError
        An array of the wrong shape, a non-finite coordinate, an index out of range,
        or ``neighbors`` that do not match ``cells``.

    Examples
    --------
    >>> import delmesh
    >>> points2, cells6, markers2, attributes2 = delmesh.to_second_order(
    ...     [[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])
    >>> points2.tolist()
    [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]]
    >>> cells6.tolist(), markers2.tolist(), attributes2.shape
    ([[0, 1, 2, 4, 5, 3]], [0, 0, 0, 1, 1, 1], (6, 0))
    """
    # (the input layer's rules, delmesh.inputs)
    pts = inputs.coordinates(points, "points", "point")
    n = len(pts)
    tri = inputs.index_rows(cells, "cells", 3, n, "cell")
    m = len(tri)
    markers = inputs.markers(point_markers, n, "point_markers", "point")
    attrs = inputs.attributes(point_attributes, n, "point_attributes", "point")
    faces = inputs.index_rows(bfaces, "bfaces", 2, n, "bface")
    k = len(faces)
    regions = inputs.markers(1 if bface_regions is None else bface_regions, k, "bface_regions", "bface")

    # half-edge h = 3 c + i runs from start[c, i] to end[c, i]: the edge opposite corner _OPPOSITE[i]
    start = tri[:, (_OPPOSITE + 1) % 3]
    end = tri[:, (_OPPOSITE + 2) % 3]
    lo = np.minimum(start, end).ravel()
    hi = np.maximum(start, end).ravel()
    key = lo * max(n, 1) + hi
    if neighbors is None:
        uniq, first, inverse, counts = np.unique(key, return_index=True, return_inverse=True, return_counts=True)
        inverse = inverse.reshape(-1)
        rank = np.empty(len(uniq), np.int64)
        rank[np.argsort(first, kind="stable")] = np.arange(len(uniq))
        edge_of_half = rank[inverse]  # edges numbered by first occurrence
        e = len(uniq)
        edge_start = lo[np.sort(first)]
        edge_end = hi[np.sort(first)]
        boundary = np.zeros(e, dtype=bool)
        boundary[rank[counts == 1]] = True
    else:
        edge_of_half, edge_start, edge_end, boundary = _edges_from_neighbors(tri, neighbors, lo, hi)
        e = len(edge_start)

    # the edge markers: bface region, else 1 on the boundary, else 0
    edge_marker = boundary.astype(np.int64)
    if k and e:
        face_key = np.minimum(faces[:, 0], faces[:, 1]) * max(n, 1) + np.maximum(faces[:, 0], faces[:, 1])
        order = np.argsort(face_key, kind="stable")  # stable: the first of equal keys comes first
        sorted_keys = face_key[order]
        ekey = edge_start * max(n, 1) + edge_end
        pos = np.minimum(np.searchsorted(sorted_keys, ekey, side="left"), k - 1)
        hit = sorted_keys[pos] == ekey
        edge_marker[hit] = regions[order[pos[hit]]]

    points2 = np.empty((n + e, 2), np.float64)
    points2[:n] = pts
    points2[n:] = (pts[edge_start] + pts[edge_end]) / 2
    cells6 = np.empty((m, 6), np.int64)
    cells6[:, :3] = tri
    cells6[:, 3:] = (n + edge_of_half.reshape(m, 3))[:, _COLUMN]
    markers2 = np.concatenate([markers, edge_marker])
    attributes2 = np.empty((n + e, attrs.shape[1]), np.float64)
    attributes2[:n] = attrs
    attributes2[n:] = (attrs[edge_start] + attrs[edge_end]) / 2
    return points2, cells6, markers2, attributes2


def _edges_from_neighbors(tri, neighbors, lo, hi):
    """Edge numbering from the neighbour table (checked against the cells)."""
    m = len(tri)
    nb = inputs.index_rows(neighbors, "neighbors", 3, m, "cell", "cell", low=-1)
    if len(nb) != m:
        raise InvalidInputError(f"neighbors: expected {m} rows, got {len(nb)}")
    cell = np.repeat(np.arange(m, dtype=np.int64), 3)
    across = nb[:, _OPPOSITE].ravel()  # the cell across each half-edge
    if (across == cell).any():
        raise InvalidInputError("neighbors: a cell is its own neighbour")
    owner = (across < 0) | (across > cell)  # the half-edge of the edge's first cell
    e = int(owner.sum())
    edge_of_half = np.full(3 * m, -1, np.int64)
    edge_of_half[owner] = np.arange(e)
    inner = np.flatnonzero(across >= 0)
    if len(inner):
        # each neighbour must hold the same edge and point back across it
        other = across[inner]
        corners = tri[other]
        off_edge = (corners != lo[inner, None]) & (corners != hi[inner, None])
        opposite = np.argmax(off_edge, axis=1)  # the other cell's corner across the edge
        ok = (off_edge.sum(axis=1) == 1) & (nb[other, opposite] == cell[inner])
        if not ok.all():
            bad = inner[np.flatnonzero(~ok)[0]]
            raise InvalidInputError(
                f"neighbors: cell {int(bad // 3)} and its neighbour {int(across[bad])} do not share "
                "that edge both ways; the neighbour table does not match the cells"
            )
        later = ~owner[inner]
        edge_of_half[inner[later]] = edge_of_half[3 * other[later] + _COLUMN[opposite[later]]]
    edge_start = lo[owner]
    edge_end = hi[owner]
    boundary = across[owner] < 0
    return edge_of_half, edge_start, edge_end, boundary
