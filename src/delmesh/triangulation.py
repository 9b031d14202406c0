"""The point-set stage: validate points, sort them, triangulate, hand back flat arrays.

This module is the Python side of kernels/sort.py and kernels/delaunay.py: it checks
and converts the input, copies the coordinates into Hilbert order (the largest single
speed-up: the insertion loop then reads memory sequentially), calls the kernel and
translates its internal vertex numbers back to the caller's.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import DegenerateInputError, InvalidInputError
from .kernels import delaunay as _delaunay
from .kernels import extract as _extract
from .kernels.inputs import EXACT_RANGE, all_finite, in_exact_range, magnitude_range
from .kernels.sort import hilbert_levels


def validate_points(points, name: str = "points", check_finite: bool = True) -> np.ndarray:
    """Return ``points`` as a writable C-contiguous (n, 2) float64 array (``points``
    itself if it is one: the kernels take exactly that type), or raise InvalidInputError.

    Accepts any array-like of real numbers with shape (n, 2). NaN and inf are rejected
    with the index of the first offending point (without check_finite, not looked for:
    for callers whose kernel checks them).
    """
    try:
        arr = np.asarray(points)
    except Exception as exc:  # ragged lists and the like
        raise InvalidInputError(f"{name}: cannot be read as an array ({exc})") from None
    kind = arr.dtype.kind  # (dtype kinds: np.issubdtype costs a microsecond a call)
    if kind == "c":
        raise InvalidInputError(f"{name}: complex coordinates are not allowed")
    if kind not in "iuf":
        raise InvalidInputError(f"{name}: expected real numbers, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidInputError(f"{name}: expected shape (n, 2), got {arr.shape}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if not arr.flags.writeable:  # (a read-only array is another type to numba)
        arr = arr.copy()
    if check_finite and not all_finite(arr, 2):
        finite = np.isfinite(arr).all(axis=1)  # (per row: 6x slower, so only on bad input)
        bad = int(np.flatnonzero(~finite)[0])
        raise InvalidInputError(
            f"{name}: point {bad} has a non-finite coordinate {arr[bad].tolist()} "
            f"({int((~finite).sum())} such points)"
        )
    return arr


def check_exact_range(points: np.ndarray, name: str = "points") -> None:
    """Raise InvalidInputError if the (n, 2) float64 points mix magnitudes too far apart
    for exact arithmetic (a coordinate of 1e-300 next to 1.0): the mesh could be wrong."""
    if not in_exact_range(points):
        small, big = magnitude_range(points)
        raise InvalidInputError(
            f"{name}: coordinates range in magnitude from {small:.3g} to {big:.3g}, more than "
            f"{EXACT_RANGE:.0e} apart, beyond the exact predicates' range; round the tiny "
            f"coordinates to 0")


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


def check_triangulable(pts: np.ndarray) -> None:
    """The checks before a Delaunay kernel runs on validated (n, 2) float64 points:
    at least three of them (DegenerateInputError), magnitudes in the exact range."""
    if len(pts) < 3:
        raise DegenerateInputError(f"need at least 3 points to triangulate, got {len(pts)}")
    check_exact_range(pts)


def raise_for_delaunay_status(status: int, pts: np.ndarray) -> None:
    """Turn triangulate_sorted's status into an exception (0: all went well)."""
    if status == 1:
        # the kernel stopped early; count the distinct points here (rare path)
        n = len(pts)
        n_distinct = len(np.unique(pts, axis=0))
        if n_distinct < 3:
            raise DegenerateInputError(
                f"need at least 3 distinct points to triangulate, got {n_distinct} "
                f"(of {n} points)"
            )
        raise DegenerateInputError(
            f"all {n} points ({n_distinct} distinct) are collinear: there is no triangle"
        )
    if status != 0:  # a located point was found in no triangle: a bug, not bad input
        raise RuntimeError("point location failed; please report this input as a bug")


def triangulate_points(points, *, warn_duplicates: bool = True) -> PointTriangulation:
    """Delaunay triangulation of (n, 2) points; exact duplicates are merged (with a warning).

    Raises InvalidInputError for bad arrays and DegenerateInputError when fewer than
    three distinct points remain or all points are collinear.
    """
    pts = validate_points(points)
    n = pts.shape[0]
    check_triangulable(pts)
    (order, _, tri_vertex, twin, edge_mark, n_tri, dup_internal,
     status) = _delaunay.triangulate_in_hilbert_order(pts, hilbert_levels(n))
    raise_for_delaunay_status(status, pts)
    duplicate_of, _ = _extract.duplicates_in_caller_order(order, dup_internal)
    result = PointTriangulation(pts, order, tri_vertex, twin, edge_mark, int(n_tri), duplicate_of)
    if warn_duplicates and result.n_duplicates:
        warnings.warn(
            f"{result.n_duplicates} duplicate point(s) merged (first: point "
            f"{int(np.flatnonzero(duplicate_of >= 0)[0])})",
            DuplicatePointsWarning,
            stacklevel=2,
        )
    return result


class DuplicatePointsWarning(UserWarning):
    """Exact duplicate points were merged into one vertex."""


def delaunay(points) -> np.ndarray:
    """Delaunay triangulation of (n, 2) points: (m, 3) int64 indices, counterclockwise.

    Exact duplicates are merged (the first occurrence is used, with a warning); all
    topological decisions use exact predicates, so the result is Delaunay for any input.
    """
    return triangulate_points(points).triangles


def convex_hull(points) -> np.ndarray:
    """Convex hull of (n, 2) points: (h,) int64 point indices in counterclockwise order.

    Points in the middle of a straight hull edge are included (they are vertices of the
    triangulation's boundary), unlike scipy.spatial.ConvexHull.
    """
    return triangulate_points(points).hull
