"""The point-set stage: validate points, sort them, triangulate, hand back flat arrays.

This module is the Python side of kernels/sort.py and kernels/delaunay.py: it checks
the input by the input layer's rules (inputs.py), copies the coordinates into Hilbert
order (the largest single speed-up: the insertion loop then reads memory
sequentially), calls the kernel and translates its internal vertex numbers back to the
caller's.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from . import inputs
from .kernels import delaunay as _delaunay
from .kernels import extract as _extract
from .kernels.sort import hilbert_levels


@dataclass(frozen=True, eq=False)
class PointTriangulation:
    """Delaunay triangulation of a point set in the kernel's half-edge form.

    points: (n, 2) float64 in the caller's order. ``order[i]`` is the caller's number of
    internal vertex i. ``duplicate_of[j]`` is the caller's number of the point that point
    j repeats exactly, or -1. The half-edge arrays include ghost triangles.
    """

    points: np.ndarray
    order: np.ndarray
    tri_vertex: np.ndarray
    twin: np.ndarray
    edge_mark: np.ndarray
    n_triangles: int
    duplicate_of: np.ndarray

    @cached_property
    def _numbering(self):
        return _extract.number_kept_triangles(self.tri_vertex, self.n_triangles,
                                              np.ones(self.n_triangles, dtype=np.bool_))

    @cached_property
    def _triangles_and_neighbors(self):
        new_id, m = self._numbering
        return _extract.triangles_and_neighbors(self.tri_vertex, self.twin, new_id, m, self.order,
                                                _extract.INDEX_INT64)

    @property
    def triangles(self) -> np.ndarray:
        """(m, 3) int64 vertex numbers, counterclockwise."""
        return self._triangles_and_neighbors[0]

    @property
    def neighbors(self) -> np.ndarray:
        """(m, 3) int64; entry j is the triangle across the edge opposite vertex j, -1 on the hull."""
        return self._triangles_and_neighbors[1]

    @cached_property
    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """((k, 2) int64 edges, (k,) int64 markers: 1 on the hull, else 0)."""
        new_id, _ = self._numbering
        return _extract.unique_edges(self.tri_vertex, self.twin, new_id, self.order)

    @cached_property
    def hull(self) -> np.ndarray:
        """(h,) int64 hull vertices in counterclockwise order, starting at the smallest number."""
        return _extract.hull_in_caller_order(self.tri_vertex, self.twin, self.n_triangles, self.order)

    @cached_property
    def n_duplicates(self) -> int:
        return int(np.count_nonzero(self.duplicate_of >= 0))


def triangulate_points(points, *, warn_duplicates: bool = True) -> PointTriangulation:
    """Delaunay triangulation of (n, 2) points; exact duplicates are merged (with a warning).

    Raises InvalidInputError for bad arrays and DegenerateInputError when fewer than
    three distinct points remain or all points are collinear (see delmesh.inputs).
    """
    pts = inputs.coordinates(points)
    inputs.check_triangulable(pts)
    (order, _, tri_vertex, twin, edge_mark, n_tri, dup_internal,
     status) = _delaunay.triangulate_in_hilbert_order(pts, hilbert_levels(len(pts)))
    inputs.raise_for_delaunay_status(status, pts)
    duplicate_of, _ = _extract.duplicates_in_caller_order(order, dup_internal)
    result = PointTriangulation(pts, order, tri_vertex, twin, edge_mark, int(n_tri), duplicate_of)
    if warn_duplicates:
        inputs.warn_duplicates(pts, result.n_duplicates, duplicate_of)
    return result


def delaunay(points: ArrayLike) -> np.ndarray:
    """Delaunay triangulation of a point set.

    Every topological decision is an exact predicate, so the result is Delaunay for any
    input.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Finite real coordinates (the rules of :mod:`delmesh.inputs`).

    Returns
    -------
    numpy.ndarray
        (m, 3) int64 point numbers of the triangles, counterclockwise.
    {errors}
    Examples
    --------
    >>> import delmesh
    >>> delmesh.delaunay([[0, 0], [1, 0], [0, 1]]).tolist()
    [[0, 1, 2]]
    """
    return triangulate_points(points).triangles


def convex_hull(points: ArrayLike) -> np.ndarray:
    """Convex hull of a point set.

    Points in the middle of a straight hull edge are included (they are vertices of the
    triangulation's boundary), unlike scipy.spatial.ConvexHull.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Finite real coordinates, as for :func:`delaunay`.

    Returns
    -------
    numpy.ndarray
        (h,) int64 point numbers in counterclockwise order, from the smallest.
    {errors}
    Examples
    --------
    >>> import delmesh
    >>> delmesh.convex_hull([[0, 0], [1, 0], [0, 1], [0.2, 0.2]]).tolist()
    [0, 1, 2]
    """
    return triangulate_points(points).hull


# (the errors and the warning of the two, written once)
_ERRORS = """
    Raises
    ------
    InvalidInputError
        ``points`` is not an (n, 2) table of finite real numbers, or its magnitudes lie
        too far apart for exact arithmetic.
    DegenerateInputError
        Fewer than three distinct points, or all of them collinear.

    Warns
    -----
    DuplicatePointsWarning
        Exact duplicates were merged (the first occurrence is used).
"""
for _function in (delaunay, convex_hull):
    if _function.__doc__:  # (None under python -OO)
        _function.__doc__ = _function.__doc__.replace("{errors}", _ERRORS)
