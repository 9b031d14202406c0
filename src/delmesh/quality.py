"""Mesh quality statistics: angles, areas, edge lengths, shape ratios, angle histograms.

:func:`quality_statistics` measures a triangle mesh (a :class:`~delmesh.grid.Grid`, or
anything with ``points`` (n, 2) and ``cells`` (m, 3)) and returns a
:class:`QualityStats`; :meth:`QualityStats.format` prints it as a table, the kind
of summary Triangle's ``-V`` switch prints, in delmesh's own layout.

Definitions (per triangle, with edge lengths ``l_min <= l_mid <= l_max`` and area ``A``):

* angles: the three interior angles in degrees, ``atan2(2 A, dot)`` with the dot
  product of the two edge vectors at each corner (accurate near 0 and 180 degrees);
* area: half the absolute cross product of two edge vectors (a clockwise cell has a
  positive area too); exactly 0 only for collinear corners (see
  :func:`triangle_measures`);
* altitude: ``2 A / l`` for an edge of length ``l``; the shortest is ``2 A / l_max``;
* aspect ratio: **longest edge divided by shortest altitude**, ``l_max**2 / (2 A)``;
  ``2 / sqrt(3) = 1.1547...`` for an equilateral triangle (the smallest possible),
  infinite for a degenerate (zero-area) one;
* radius-edge ratio: **circumradius divided by shortest edge**,
  ``R / l_min = l_min l_mid l_max / (4 A l_min)``, which equals
  ``1 / (2 sin(smallest angle))``: ``1 / sqrt(3) = 0.577...`` for an equilateral
  triangle, infinite for a degenerate one. A Delaunay refinement bound ``-q theta``
  means a radius-edge ratio of at most ``1 / (2 sin theta)``.

Mesh-wide: edges are the distinct vertex pairs of the cells; a boundary edge belongs to
exactly one cell. The angle histograms have 18 bins of 10 degrees, bin ``k`` holding the
angles ``10 k <= angle < 10 (k + 1)`` (the last bin also holds 180); an angle within
``1e-9`` degrees of a bin edge counts as lying on it, so that the 60-degree angles of an
equilateral triangle, computed as 59.99999999999999 or 60.00000000000001, all go to
the 60-70 bin. ``angle_histogram`` counts all ``3 m`` angles, ``min_angle_histogram``
the smallest angle of each triangle (``m`` in all).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .kernels.predicates import orient2d

__all__ = ["QualityStats", "quality_statistics", "triangle_measures", "ANGLE_BIN_EDGES", "ASPECT_RATIO_BIN_EDGES"]

#: Edges of the angle-histogram bins in degrees: 0, 10, ..., 180 (18 bins).
ANGLE_BIN_EDGES = np.arange(0, 190, 10, dtype=np.float64)
#: Edges of the aspect-ratio histogram bins; the first is the equilateral triangle's value.
ASPECT_RATIO_BIN_EDGES = np.array(
    [2.0 / np.sqrt(3.0), 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0, 1e3, 1e4, np.inf]
)
ANGLE_BIN_EDGES.setflags(write=False)
ASPECT_RATIO_BIN_EDGES.setflags(write=False)
_SNAP = 1e-9  # degrees: an angle this close to a multiple of 10 counts as on it
# a relative error bound of the floating cross product (that of the orient2d predicate)
_ORIENT_ERRBOUND = (3.0 + 16.0 * np.finfo(np.float64).eps) * np.finfo(np.float64).eps


def triangle_measures(points, cells) -> dict[str, np.ndarray]:
    """Per-triangle measures, vectorised: a dict of arrays over the m cells.

    ``angles`` (m, 3) degrees, angle j at corner j; ``edge_lengths`` (m, 3), entry j the
    edge opposite corner j; ``areas`` (m,) non-negative; ``aspect_ratio`` (m,) longest
    edge / shortest altitude; ``radius_edge`` (m,) circumradius / shortest edge. A
    zero-area cell has infinite ratios (no warnings are raised).

    Twice the area is one cross product per triangle, taken at the corner opposite the
    longest edge (the most accurate choice in floating point); where rounding could
    dominate it (slivers), the exact-sign ``orient2d`` predicate supplies it, so a
    triangle has zero area exactly when its corners are collinear. All three angles
    use that same value: ``atan2(2 A, dot)``, so they sum to 180 degrees up to rounding.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    c = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    m = len(c)
    corners = p[c]  # (m, 3, 2)
    nxt, prv = [1, 2, 0], [2, 0, 1]
    u = corners[:, nxt] - corners  # from corner j to corner j+1
    v = corners[:, prv] - corners  # from corner j to corner j+2
    e = corners[:, prv] - corners[:, nxt]  # the edge opposite corner j
    lengths = np.hypot(e[..., 0], e[..., 1])
    dot = (u * v).sum(axis=2)
    rows = np.arange(m)
    k = np.argmax(lengths, axis=1)  # the corner opposite the longest edge
    left = u[rows, k, 0] * v[rows, k, 1]
    right = u[rows, k, 1] * v[rows, k, 0]
    twice_area = np.abs(left - right)
    doubtful = np.flatnonzero(twice_area <= _ORIENT_ERRBOUND * (np.abs(left) + np.abs(right)) + 2.0**-1000)
    if len(doubtful):
        a, b, d = corners[doubtful, 0], corners[doubtful, 1], corners[doubtful, 2]
        twice_area[doubtful] = [abs(orient2d(*row)) for row in np.column_stack([a, b, d]).tolist()]
    angles = np.degrees(np.arctan2(twice_area[:, None], dot))
    areas = 0.5 * twice_area
    l_sorted = np.sort(lengths, axis=1)
    positive = areas > 0
    safe = np.where(positive, areas, 1.0)
    aspect = np.where(positive, l_sorted[:, 2] ** 2 / (2.0 * safe), np.inf)
    # R = l_min l_mid l_max / (4 A), so R / l_min = l_mid l_max / (4 A)
    radius_edge = np.where(positive, l_sorted[:, 1] * l_sorted[:, 2] / (4.0 * safe), np.inf)
    return {"angles": angles, "edge_lengths": lengths, "areas": areas,
            "aspect_ratio": aspect, "radius_edge": radius_edge}


def _angle_histogram(angles: np.ndarray) -> np.ndarray:
    snapped = np.where(np.abs(angles - 10.0 * np.round(angles / 10.0)) <= _SNAP, 10.0 * np.round(angles / 10.0), angles)
    k = np.clip(np.floor(snapped / 10.0).astype(np.int64), 0, 17)
    return np.bincount(k.ravel(), minlength=18).astype(np.int64)


@dataclass(frozen=True, eq=False)
class QualityStats:
    """Quality statistics of a triangle mesh (see the module docstring for definitions).

    Counts: ``n_vertices`` (all points, used or not), ``n_triangles``, ``n_edges``,
    ``n_boundary_edges``. Extremes over all triangles (NaN when there are none):
    ``smallest_angle``/``largest_angle`` (degrees), ``smallest_area``/``largest_area``,
    ``shortest_edge``/``longest_edge``, ``shortest_altitude``. Ratios:
    ``aspect_ratio_{min,max,mean}`` (longest edge / shortest altitude) and
    ``radius_edge_{min,max,mean}`` (circumradius / shortest edge). Histograms (int64):
    ``angle_histogram`` (18,) of all angles and ``min_angle_histogram`` (18,) of each
    triangle's smallest angle over ``ANGLE_BIN_EDGES``; ``aspect_ratio_histogram``
    over ``ASPECT_RATIO_BIN_EDGES`` (bin k: ``edges[k] <= ratio < edges[k+1]``, the
    first bin also takes values a rounding error below 2/sqrt(3), the last one inf).
    """

    n_vertices: int
    n_triangles: int
    n_edges: int
    n_boundary_edges: int
    smallest_angle: float
    largest_angle: float
    smallest_area: float
    largest_area: float
    shortest_edge: float
    longest_edge: float
    shortest_altitude: float
    aspect_ratio_min: float
    aspect_ratio_max: float
    aspect_ratio_mean: float
    radius_edge_min: float
    radius_edge_max: float
    radius_edge_mean: float
    angle_histogram: np.ndarray = field(repr=False)
    min_angle_histogram: np.ndarray = field(repr=False)
    aspect_ratio_histogram: np.ndarray = field(repr=False)

    def format(self) -> str:
        """A multi-line table of the statistics (no trailing newline)."""
        def g(x: float) -> str:
            return f"{x:.6g}"

        rows = [
            ("angle (degrees)", self.smallest_angle, self.largest_angle),
            ("triangle area", self.smallest_area, self.largest_area),
            ("edge length", self.shortest_edge, self.longest_edge),
            ("aspect ratio", self.aspect_ratio_min, self.aspect_ratio_max),
            ("radius-edge ratio", self.radius_edge_min, self.radius_edge_max),
        ]
        out = [
            "Mesh quality",
            f"  {self.n_vertices} vertices, {self.n_triangles} triangles, {self.n_edges} edges "
            f"({self.n_boundary_edges} on the boundary)",
            "",
            f"  {'':<20}{'min':>14}{'max':>14}{'mean':>14}",
        ]
        means = {"aspect ratio": self.aspect_ratio_mean, "radius-edge ratio": self.radius_edge_mean}
        for name, lo, hi in rows:
            mean = g(means[name]) if name in means else ""
            out.append(f"  {name:<20}{g(lo):>14}{g(hi):>14}{mean:>14}")
        out.append(f"  {'shortest altitude':<20}{g(self.shortest_altitude):>14}")
        out += [
            "",
            "  aspect ratio = longest edge / shortest altitude (equilateral: 1.1547)",
            "  radius-edge ratio = circumradius / shortest edge (equilateral: 0.57735)",
            "",
            f"  {'angle (degrees)':<18}{'all angles':>12}{'smallest per triangle':>24}",
        ]
        for k in range(18):
            label = f"{10 * k:3d} - {10 * k + 10:3d}"
            out.append(f"  {label:<18}{int(self.angle_histogram[k]):>12}{int(self.min_angle_histogram[k]):>24}")
        out += ["", f"  {'aspect ratio':<18}{'triangles':>12}"]
        edges = ASPECT_RATIO_BIN_EDGES
        for k in range(len(edges) - 1):
            hi = "inf" if np.isinf(edges[k + 1]) else f"{edges[k + 1]:g}"
            label = f"{edges[k]:.5g} - {hi}"
            out.append(f"  {label:<18}{int(self.aspect_ratio_histogram[k]):>12}")
        return "\n".join(out)

    def __str__(self) -> str:
        return self.format()


def quality_statistics(grid) -> QualityStats:
    """Quality statistics of a triangle mesh, as Triangle's ``-V`` prints them.

    Parameters
    ----------
    grid : Grid or object with ``points`` and ``cells``
        ``points`` (n, 2) and ``cells`` (m, 3) zero-based vertex numbers.

    Returns
    -------
    QualityStats
        Counts, extremes of angles, areas, edge lengths and ratios, and histograms;
        ``str()`` of it is the printed report. The extremes are NaN for an empty mesh.

    Examples
    --------
    >>> import delmesh
    >>> square = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]],
    ...           "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    >>> stats = delmesh.quality_statistics(delmesh.triangulate(square, "pq30a0.1"))
    >>> stats.n_triangles, stats.n_boundary_edges
    (16, 8)
    >>> round(stats.smallest_angle, 6), round(stats.largest_angle, 6)
    (45.0, 90.0)
    >>> print(stats)  # doctest: +ELLIPSIS
    Mesh quality
      13 vertices, 16 triangles, 28 edges (8 on the boundary)
    ...
    """
    points = np.asarray(grid.points, dtype=np.float64).reshape(-1, 2)
    cells = np.asarray(grid.cells, dtype=np.int64).reshape(-1, 3)
    n, m = len(points), len(cells)
    if m == 0:
        nan = float("nan")
        empty = [np.zeros(18, np.int64), np.zeros(18, np.int64), np.zeros(len(ASPECT_RATIO_BIN_EDGES) - 1, np.int64)]
        for arr in empty:
            arr.setflags(write=False)
        return QualityStats(n, 0, 0, 0, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, *empty)
    meas = triangle_measures(points, cells)
    angles, areas = meas["angles"], meas["areas"]
    # distinct edges, and how many cells hold each
    lo = np.minimum(cells[:, [1, 2, 0]], cells[:, [2, 0, 1]]).ravel()
    hi = np.maximum(cells[:, [1, 2, 0]], cells[:, [2, 0, 1]]).ravel()
    keys, first, counts = np.unique(lo * max(n, 1) + hi, return_index=True, return_counts=True)
    edge_lengths = meas["edge_lengths"].ravel()[first]
    l_max = meas["edge_lengths"].max(axis=1)
    altitude = np.where(l_max > 0, 2.0 * areas / np.where(l_max > 0, l_max, 1.0), 0.0)
    aspect, radius_edge = meas["aspect_ratio"], meas["radius_edge"]
    edges_ar = ASPECT_RATIO_BIN_EDGES
    # bin k: edges[k] <= r < edges[k+1]; values at or below the first edge (rounding) go to bin 0
    k = np.clip(np.searchsorted(edges_ar, aspect, side="right") - 1, 0, len(edges_ar) - 2)
    aspect_hist = np.bincount(k, minlength=len(edges_ar) - 1).astype(np.int64)
    aspect_hist.setflags(write=False)
    angle_hist = _angle_histogram(angles)
    min_hist = _angle_histogram(angles.min(axis=1))
    angle_hist.setflags(write=False)
    min_hist.setflags(write=False)
    return QualityStats(
        n_vertices=n,
        n_triangles=m,
        n_edges=len(keys),
        n_boundary_edges=int((counts == 1).sum()),
        smallest_angle=float(angles.min()),
        largest_angle=float(angles.max()),
        smallest_area=float(areas.min()),
        largest_area=float(areas.max()),
        shortest_edge=float(edge_lengths.min()),
        longest_edge=float(edge_lengths.max()),
        shortest_altitude=float(altitude.min()),
        aspect_ratio_min=float(aspect.min()),
        aspect_ratio_max=float(aspect.max()),
        aspect_ratio_mean=float(aspect.mean()),
        radius_edge_min=float(radius_edge.min()),
        radius_edge_max=float(radius_edge.max()),
        radius_edge_mean=float(radius_edge.mean()),
        angle_histogram=angle_hist,
        min_angle_histogram=min_hist,
        aspect_ratio_histogram=aspect_hist,
    )
