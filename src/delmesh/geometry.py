"""Geometry: a builder of planar straight line graphs (PSLGs) for the mesher.

A :class:`Geometry` collects what a constrained Delaunay mesh needs:

- **points** with an integer boundary marker and optional float attributes;
- **segments** between points, each with an integer boundary marker (called
  ``region`` in the builder methods: the number of the boundary region the
  segment belongs to, as in numcxx / SimplexGridFactory.jl);
- **hole points**: the mesher eats the triangles reachable from them without
  crossing a segment;
- **region points** with a region number and an optional maximum triangle area
  for the region reached from them.

It is a mutable builder: ``add_*`` methods return the index of what they add
(a point, segment, hole or region index, or a list of point indices for the
shapes); ``set_*`` methods return the geometry itself, so they chain. The
arrays the mesher consumes are exported as read-only properties
(:attr:`Geometry.points`, :attr:`Geometry.segments`, ...) and, in the
dictionary layout of the PyPI ``triangle`` package, by
:meth:`Geometry.to_dict`. Constructors read Triangle's ``.poly`` files
(:meth:`Geometry.from_poly`), PyPI-``triangle`` dictionaries
(:meth:`Geometry.from_dict`) and shapely polygons
(:meth:`Geometry.from_shapely`; shapely is the optional ``shapely`` extra).

Indices are zero-based everywhere. Nothing here meshes anything.

The merging rule for near-identical points
------------------------------------------
Distances are Chebyshev distances, ``d(p, q) = max(|px - qx|, |py - qy|)``.
Each call that adds points (``add_point``, ``add_points`` and the shape
methods built on them) computes one absolute tolerance ``eps``: ``atol`` if the
geometry was made with one, else ``tol * S`` where ``S`` is the larger side of
the bounding box of the points already stored *together with all the points of
this call*. The new points are then taken in order; each one

1. goes where an earlier point of the same call with exactly the same
   coordinates went, if there is one; otherwise
2. is merged into the stored point ``q`` with the smallest ``d(p, q) <= eps``
   (ties: the lowest index), whose index is returned; otherwise
3. is stored as a new point (and later points of the call may merge into it).

A stored point keeps the coordinates and attributes it was stored with; a
nonzero marker of a point merged into it replaces a zero marker (a nonzero
marker is never replaced). Candidates are found with spatial hashes, never by
comparing all pairs: point-by-point calls look in the 3 x 3 cells around the
point in a dict of grid cells at least ``2 eps`` wide; large calls (and the
build-time pass) sort the points into four shifted grids of cells ``4 eps``
wide with numpy (a close pair shares a cell in one of them). Both give the
same result; adding ``n`` points costs ``O(n)`` (``O(n log n)`` for the sorts).

Why two phases: a tolerance relative to the bounding box is what makes the rule
independent of units and of an offset of all coordinates, but the bounding box
is only known at the end, while ``add_point`` has to return an index at once.

Because ``S`` only grows, ``eps`` never shrinks, and an early call may have used
a smaller tolerance than the final bounding box implies (two points 1e-13 apart
added before the rest of a unit square were not merged). So, when the exported
arrays are built (at the first access after a change), the stored points are
consolidated once more with the tolerance of the final bounding box,
``merge_tolerance`` (``atol``, or ``tol`` times the larger side of the final
bounding box), by the same greedy rule in index order. In the common case this
changes nothing and :attr:`Geometry.index_map` is the identity; when it merges
points, a :class:`GeometryWarning` says which, the exported arrays hold one
point per merged group, segments are renumbered through ``index_map`` (segments
that become zero-length or duplicate are dropped, with a warning), and
``index_map[i]`` is the exported index of builder index ``i``.

Segments
--------
A segment is an unordered pair of distinct points. Adding a segment between a
pair that already has one keeps the first (and its marker) and warns; a
zero-length segment (``i == j``) is not added and warns. ``add_segment``
returns the index of the segment kept, or -1 for a rejected zero-length one.
Within ``add_polyline`` / ``add_polygon`` consecutive points that merge into
one simply give no segment (no warning): a closing point that repeats the first
is fine.

Conventions of the exported arrays: ``points (n, 2) float64``,
``point_markers (n,) int64``, ``point_attributes (n, na) float64`` (``na`` may
be 0), ``segments (k, 2) int64``, ``segment_markers (k,) int64``,
``holes (h, 2) float64``, ``regions (r, 4) float64`` with rows
``[x, y, region, max_area]`` and ``max_area = -1`` meaning "no area
constraint" (Triangle's convention).

Every bad input raises :class:`~delmesh.errors.InvalidInputError` before the
geometry is changed.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Mapping, Sequence, Union

import numpy as np

from delmesh import inputs
from delmesh.errors import InvalidInputError
from delmesh.io.triangle_files import read_poly

__all__ = ["Geometry", "GeometryWarning"]

PathLike = Union[str, "os.PathLike[str]"]

# Bulk calls adding at least this fraction of the stored point count use the
# vectorised merge; smaller ones go point by point through the dict hash.
_BULK_FRACTION = 0.125


class GeometryWarning(UserWarning):
    """A geometry input was repaired: points merged late, duplicate or zero-length segments."""


def _warn(message: str) -> None:
    """Issue a GeometryWarning attributed to the first caller outside delmesh."""
    inputs.warn(message, GeometryWarning)


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    return arr


def _extent(xmin: float, xmax: float, ymin: float, ymax: float) -> float:
    s = max(xmax - xmin, ymax - ymin)
    if not math.isfinite(s):
        raise InvalidInputError(
            "the points span a range too large for float64 arithmetic "
            f"(x in [{xmin!r}, {xmax!r}], y in [{ymin!r}, {ymax!r}])"
        )
    return s


# --------------------------------------------------------------------------
# The vectorised merge (used by large calls and at build time)
# --------------------------------------------------------------------------


def _merge_plan(px: np.ndarray, py: np.ndarray, eps: float, protected: int) -> np.ndarray:
    """Where each point goes under the merging rule: rep (n,) int64, rep[i] == i for kept points.

    Points ``0 .. protected-1`` are already stored: they are kept and never
    merged with each other. The others are taken in index order: a point equal
    to an earlier one goes where that one went; else it merges into the
    nearest (Chebyshev; ties lowest index) kept point before it within
    ``eps``; else it is kept.
    """
    n = px.shape[0]
    rep = np.arange(n, dtype=np.int64)
    if n - protected <= 0 or n < 2:
        return rep

    # Exact duplicates: each group of equal points follows its lowest index.
    order = np.lexsort((py, px))
    sx, sy = px[order], py[order]
    new_group = np.ones(n, dtype=bool)
    new_group[1:] = (sx[1:] != sx[:-1]) | (sy[1:] != sy[:-1])
    group_id = np.cumsum(new_group) - 1
    n_groups = int(group_id[-1]) + 1
    leader_of_group = np.full(n_groups, n, dtype=np.int64)
    np.minimum.at(leader_of_group, group_id, order)
    leader = np.empty(n, dtype=np.int64)
    leader[order] = leader_of_group[group_id]

    if eps > 0.0 and n_groups > 1:
        lead = np.sort(leader_of_group)
        pairs_i, pairs_j, dist = _near_pairs(px[lead], py[lead], eps)
        gi, gj = lead[pairs_i], lead[pairs_j]
        keep = gj >= protected  # pairs of stored points are never merged
        gi, gj, dist = gi[keep], gj[keep], dist[keep]
        if gi.size:
            sequence = np.lexsort((gi, dist, gj))
            current = -1
            done = False
            for i, j in zip(gi[sequence].tolist(), gj[sequence].tolist()):
                if j != current:
                    current, done = j, False
                if done:
                    continue
                if rep[i] == i:
                    rep[j] = i
                    done = True
    # Duplicates follow their leader (which has its final place by now).
    return rep[leader]


def _near_pairs(x: np.ndarray, y: np.ndarray,
                eps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All pairs a < b of distinct points with Chebyshev distance <= eps: (a, b, distance).

    Four grids of cells of side ``c >= 4 eps``, shifted by 0 or c/2 in x and
    in y: along each axis a pair closer than c/2 shares a cell in one of the
    two shifts, so every close pair shares a cell in one of the four grids.
    Only points sharing a cell are compared (a sort per grid, no searching).
    """
    xmin, ymin = float(x.min()), float(y.min())
    span = _extent(xmin, float(x.max()), ymin, float(y.max()))
    # Cell coordinates stay below 2**40, so they keep 12 bits below the cell.
    cell = max(4.0 * eps, span * 2.0**-40)
    ux = (x - xmin) / cell
    uy = (y - ymin) / cell
    found_a, found_b = [], []
    for sx in (0.0, 0.5):
        kx = np.floor(ux + sx).astype(np.int64)
        for sy in (0.0, 0.5):
            ky = np.floor(uy + sy).astype(np.int64)
            order = np.lexsort((ky, kx))
            skx, sky = kx[order], ky[order]
            same = (skx[1:] == skx[:-1]) & (sky[1:] == sky[:-1])
            if not same.any():
                continue
            # Runs of equal cells: for each position, how many later ones share its cell.
            new_run = np.ones(order.shape[0], dtype=bool)
            new_run[1:] = ~same
            run_id = np.cumsum(new_run) - 1
            run_end = np.flatnonzero(np.append(new_run[1:], True))  # last position of each run
            later = run_end[run_id] - np.arange(order.shape[0])
            first = np.repeat(np.arange(order.shape[0]), later)
            starts = np.cumsum(later) - later
            second = first + 1 + (np.arange(first.shape[0]) - np.repeat(starts, later))
            a, b = order[first], order[second]
            found_a.append(np.minimum(a, b))
            found_b.append(np.maximum(a, b))
    if not found_a:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    a = np.concatenate(found_a)
    b = np.concatenate(found_b)
    pairs = np.unique(np.column_stack([a, b]), axis=0)
    a, b = pairs[:, 0], pairs[:, 1]
    d = np.maximum(np.abs(x[a] - x[b]), np.abs(y[a] - y[b]))
    close = d <= eps
    return a[close], b[close], d[close]


# --------------------------------------------------------------------------
# Exported arrays
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class _Built:
    points: np.ndarray
    point_markers: np.ndarray
    point_attributes: np.ndarray
    segments: np.ndarray
    segment_markers: np.ndarray
    holes: np.ndarray
    regions: np.ndarray
    index_map: np.ndarray


def _circle_unit_points(n: int) -> list[tuple[float, float]]:
    """(cos, sin) of 2*pi*k/n, k = 0..n-1, computed from angles in [0, pi/4] only.

    Reducing the angle exactly (integer arithmetic on k/n) keeps every point
    within rounding of the unit circle and makes the set exactly symmetric:
    quarter turns give exactly (1, 0), (0, 1), ...
    """
    result = []
    half_pi = 0.5 * math.pi
    for k in range(n):
        quadrant, rest = divmod(4 * k, n)  # angle = (quadrant + rest/n) * pi/2
        if rest == 0:
            c, s = 1.0, 0.0
        elif 2 * rest == n:
            c = s = math.sqrt(0.5)
        elif 2 * rest < n:
            phi = half_pi * rest / n
            c, s = math.cos(phi), math.sin(phi)
        else:
            phi = half_pi * (n - rest) / n
            c, s = math.sin(phi), math.cos(phi)
        if quadrant == 0:
            result.append((c, s))
        elif quadrant == 1:
            result.append((-s, c))
        elif quadrant == 2:
            result.append((-c, -s))
        else:
            result.append((s, -c))
    return result


# --------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------


class Geometry:
    """A planar straight line graph under construction (see the module docstring).

    Parameters
    ----------
    tol : float, default 1e-12
        Points closer than ``tol`` times the larger side of the bounding box
        (Chebyshev distance) are merged into one; ``tol=0`` merges exact duplicates
        only. In [0, 1).
    atol : float, optional
        An absolute merge tolerance instead (``>= 0``).

    Raises
    ------
    InvalidInputError
        ``tol`` or ``atol`` out of range; the ``add_*`` methods raise it for bad
        coordinates, indices and region data.

    Examples
    --------
    Two rectangles side by side, with a region each, meshed by :func:`delmesh.triangulate`:

    >>> import delmesh
    >>> g = delmesh.Geometry()
    >>> g.add_rectangle(0, 0, 2, 1)      # boundary regions 1..4 (S, E, N, W)
    [0, 1, 2, 3]
    >>> g.add_segment(g.add_point(1, 0), g.add_point(1, 1), region=5)
    4
    >>> g.add_region(0.5, 0.5, 1, max_area=0.01), g.add_region(1.5, 0.5, 2, max_area=0.05)
    (0, 1)
    >>> g.points.shape, g.segments.shape
    ((6, 2), (5, 2))
    >>> grid = delmesh.triangulate(g, "pq30aA")
    >>> sorted(set(grid.cell_regions.tolist())), sorted(set(grid.bface_regions.tolist()))
    ([1, 2], [1, 2, 3, 4, 5])
    """

    def __init__(self, tol: float = 1e-12, atol: float | None = None) -> None:
        tol = inputs.real(tol, "tol")
        if tol < 0.0 or tol >= 1.0:
            raise InvalidInputError(f"tol must lie in [0, 1), got {tol!r}")
        if atol is not None:
            atol = inputs.real(atol, "atol")
            if atol < 0.0:
                raise InvalidInputError(f"atol must be >= 0, got {atol!r}")
        self._tol = tol
        self._atol = atol
        # Stored (builder) points.
        self._x: list[float] = []
        self._y: list[float] = []
        self._mark: list[int] = []
        self._attr: list[tuple[float, ...]] = []
        self._na: int | None = None  # number of attributes, fixed by the first point with any
        self._bbox: list[float] | None = None  # xmin, xmax, ymin, ymax of stored points
        # The smallest tolerance of a call that stored points: if it is not below
        # the final tolerance, the build-time consolidation cannot merge anything.
        self._eps_min = math.inf
        # Segments.
        self._si: list[int] = []
        self._sj: list[int] = []
        self._smark: list[int] = []
        self._skey: dict[tuple[int, int], int] | None = {}  # None: rebuild on demand
        # Holes and regions.
        self._holes: list[tuple[float, float]] = []
        self._regions: list[tuple[float, float, float, float]] = []
        # Spatial hash for point-by-point merging (built lazily).
        self._hash: dict[tuple[int, int], list[int]] | None = None
        self._hash_cell = 1.0
        self._hash_origin = (0.0, 0.0)
        self._built: _Built | None = None

    # ------------------------------------------------------------------
    # Tolerances
    # ------------------------------------------------------------------

    @property
    def tol(self) -> float:
        """The relative merge tolerance (float)."""
        return self._tol

    @property
    def atol(self) -> float | None:
        """The absolute merge tolerance, or None when ``tol`` is used."""
        return self._atol

    def _eps(self, span: float) -> float:
        return self._atol if self._atol is not None else self._tol * span

    @property
    def merge_tolerance(self) -> float:
        """Absolute tolerance of the build-time pass: ``atol``, or ``tol`` * larger bbox side."""
        if self._bbox is None:
            return self._atol if self._atol is not None else 0.0
        return self._eps(_extent(*self._bbox))

    # ------------------------------------------------------------------
    # Points
    # ------------------------------------------------------------------

    @property
    def num_point_attributes(self) -> int:
        """Number of attributes per point (0 until a point with attributes is added)."""
        return self._na or 0

    def _changed(self) -> None:
        self._built = None

    def _check_attributes(self, width: int, what: str) -> None:
        if width and self._na is not None and width != self._na:
            raise InvalidInputError(
                f"{what}: every point has {self._na} attribute(s), got {width}"
            )

    def add_point(self, x: float, y: float, marker: int = 0,
                  attributes: Sequence[float] = ()) -> int:
        """Add the point (x, y) and return its index (an existing index if it merges).

        marker: int boundary marker (0 = none); attributes: a sequence of na
        floats (the first point with attributes fixes na; points without get
        zeros). See the module docstring for the merging rule.
        """
        xy = inputs.coordinates([[x, y]], first=len(self._x))
        mk = inputs.integer(marker, "marker")
        try:
            values = list(attributes)
        except TypeError:
            raise InvalidInputError(
                f"attributes must be a sequence of numbers, got {attributes!r}"
            ) from None
        attr = inputs.attributes([values] if values else None, 1, "vertex_attributes", "vertex")
        self._check_attributes(attr.shape[1], "attributes")
        return int(self._add(xy[:, 0], xy[:, 1], np.array([mk], dtype=np.int64), attr)[0])

    def add_points(self, xy: Any, markers: Any = None, attributes: Any = None) -> np.ndarray:
        """Add the points xy (m, 2); return their indices, (m,) int64.

        markers: None (all 0), an int, or (m,) / (m, 1) ints; attributes: None,
        (m,) or (m, na) floats. One tolerance for the whole call (see the
        module docstring); later points may merge into earlier ones.
        """
        pts = inputs.coordinates(xy)
        m = pts.shape[0]
        marks = inputs.markers(markers, m, "vertex_markers", "vertex")
        attrs = inputs.attributes(attributes, m, "vertex_attributes", "vertex")
        self._check_attributes(attrs.shape[1], "attributes")
        if m == 0:
            return np.zeros(0, dtype=np.int64)
        return self._add(pts[:, 0], pts[:, 1], marks, attrs)

    def _add(self, xs: np.ndarray, ys: np.ndarray, marks: np.ndarray,
             attrs: np.ndarray) -> np.ndarray:
        """Add validated points; return their indices."""
        m = xs.shape[0]
        xmin, xmax = float(xs.min()), float(xs.max())
        ymin, ymax = float(ys.min()), float(ys.max())
        if self._bbox is not None:
            bx0, bx1, by0, by1 = self._bbox
            xmin, xmax = min(xmin, bx0), max(xmax, bx1)
            ymin, ymax = min(ymin, by0), max(ymax, by1)
        span = _extent(xmin, xmax, ymin, ymax)
        eps = self._eps(span)
        if attrs.shape[1]:
            self._na = attrs.shape[1]
        n0 = len(self._x)
        if m >= 8 and m >= _BULK_FRACTION * n0:
            result = self._add_bulk(xs, ys, marks, attrs, eps)
        else:
            result = self._add_one_by_one(xs, ys, marks, attrs, eps, span)
        if len(self._x) > n0:
            self._eps_min = min(self._eps_min, eps)
            # The bbox of the stored points (merged points do not count).
            nx, ny = self._x[n0:], self._y[n0:]
            box = [min(nx), max(nx), min(ny), max(ny)]
            if self._bbox is not None:
                box = [min(box[0], self._bbox[0]), max(box[1], self._bbox[1]),
                       min(box[2], self._bbox[2]), max(box[3], self._bbox[3])]
            self._bbox = box
        self._changed()
        return result

    def _store(self, x: float, y: float, mark: int, attr: tuple[float, ...]) -> int:
        index = len(self._x)
        self._x.append(x)
        self._y.append(y)
        self._mark.append(mark)
        self._attr.append(attr)
        return index

    def _merge_marker(self, index: int, mark: int) -> None:
        if mark != 0 and self._mark[index] == 0:
            self._mark[index] = mark

    def _add_bulk(self, xs, ys, marks, attrs, eps) -> np.ndarray:
        n0 = len(self._x)
        px = np.concatenate([np.asarray(self._x, dtype=np.float64), xs])
        py = np.concatenate([np.asarray(self._y, dtype=np.float64), ys])
        rep = _merge_plan(px, py, eps, n0)
        kept_new = np.flatnonzero(rep[n0:] == np.arange(n0, n0 + xs.shape[0]))
        # Stored index of every point of the combined list that is kept.
        final = np.arange(n0 + xs.shape[0], dtype=np.int64)
        final[n0 + kept_new] = n0 + np.arange(kept_new.shape[0], dtype=np.int64)
        result = final[rep[n0:]]
        self._x.extend(xs[kept_new].tolist())
        self._y.extend(ys[kept_new].tolist())
        self._mark.extend(marks[kept_new].tolist())
        if attrs.shape[1]:
            self._attr.extend(tuple(row) for row in attrs[kept_new].tolist())
        else:
            self._attr.extend([()] * kept_new.shape[0])
        merged = np.flatnonzero(rep[n0:] != np.arange(n0, n0 + xs.shape[0]))
        nonzero = merged[marks[merged] != 0]
        for k, target in zip(nonzero.tolist(), result[nonzero].tolist()):
            self._merge_marker(target, int(marks[k]))
        self._hash = None
        return result

    # -- point-by-point path ------------------------------------------------

    def _ensure_hash(self, eps: float, span: float, origin: tuple[float, float]) -> None:
        target = max(2.0 * eps, span * 2.0**-40)
        cell = self._hash_cell
        if self._hash is not None and 2.0 * eps <= cell and span <= cell * 2.0**44 and (
            span == 0.0 or cell <= 64.0 * target
        ):
            return
        # Room for the tolerance to grow fourfold before the next rebuild.
        cell = max(8.0 * eps, span * 2.0**-40) if target > 0.0 else 1.0
        if self._x:
            origin = (self._x[0], self._y[0])
        self._hash_cell = cell
        self._hash_origin = origin
        table: dict[tuple[int, int], list[int]] = {}
        ox, oy = origin
        for i, (x, y) in enumerate(zip(self._x, self._y)):
            key = (math.floor((x - ox) / cell), math.floor((y - oy) / cell))
            table.setdefault(key, []).append(i)
        self._hash = table

    def _add_one_by_one(self, xs, ys, marks, attrs, eps, span) -> np.ndarray:
        m = xs.shape[0]
        result = np.empty(m, dtype=np.int64)
        self._ensure_hash(eps, span, (float(xs[0]), float(ys[0])))
        table = self._hash
        assert table is not None
        cell = self._hash_cell
        ox, oy = self._hash_origin
        seen: dict[tuple[float, float], int] = {}
        X, Y = self._x, self._y
        width = attrs.shape[1]
        for k in range(m):
            x, y = float(xs[k]), float(ys[k])
            mark = int(marks[k])
            found = seen.get((x, y))
            if found is None:
                kx = math.floor((x - ox) / cell)
                ky = math.floor((y - oy) / cell)
                best_d = math.inf
                for cx in (kx - 1, kx, kx + 1):
                    for cy in (ky - 1, ky, ky + 1):
                        for q in table.get((cx, cy), ()):
                            d = max(abs(X[q] - x), abs(Y[q] - y))
                            if d <= eps and (d < best_d or (d == best_d and q < found)):
                                best_d, found = d, q
                if found is None:
                    attr = tuple(attrs[k].tolist()) if width else ()
                    found = self._store(x, y, mark, attr)
                    table.setdefault((kx, ky), []).append(found)
                    seen[(x, y)] = found
                    result[k] = found
                    continue
                seen[(x, y)] = found
            self._merge_marker(found, mark)
            result[k] = found
        return result

    def _point_index(self, value: Any, what: str) -> int:
        i = inputs.integer(value, what)
        n = len(self._x)
        if not (0 <= i < n):
            raise InvalidInputError(f"{what} {i} is out of range: the geometry has {n} point(s)")
        return i

    def set_point_marker(self, i: int, marker: int) -> "Geometry":
        """Set the boundary marker (int) of point i; returns self (chainable)."""
        i = self._point_index(i, "point index")
        self._mark[i] = inputs.integer(marker, "marker")
        self._changed()
        return self

    def set_point_attributes(self, i: int, attributes: Sequence[float]) -> "Geometry":
        """Set the na float attributes of point i; returns self (chainable)."""
        i = self._point_index(i, "point index")
        try:
            values = list(attributes)
        except TypeError:
            raise InvalidInputError(
                f"attributes must be a sequence of numbers, got {attributes!r}"
            ) from None
        if not values:
            raise InvalidInputError("attributes must not be empty")
        attr = inputs.attributes([values], 1, "vertex_attributes", "vertex")
        if attr.shape[1] == 0:
            raise InvalidInputError("attributes must not be empty")
        self._check_attributes(attr.shape[1], "attributes")
        self._na = attr.shape[1]
        self._attr[i] = tuple(attr[0].tolist())
        self._changed()
        return self

    # ------------------------------------------------------------------
    # Segments
    # ------------------------------------------------------------------

    def add_segment(self, i: int, j: int, region: int = 1) -> int:
        """Add the segment between points i and j with boundary marker ``region`` (int).

        Returns the segment index; for a pair that already has a segment, the
        index of that one (the first segment and its marker are kept, with a
        :class:`GeometryWarning`); -1 for a zero-length segment (i == j),
        which is not added (with a warning).
        """
        ii = inputs.integer(i, f"segment ({i!r}, {j!r}): endpoint")
        jj = inputs.integer(j, f"segment ({i!r}, {j!r}): endpoint")
        seg = inputs.index_rows([[ii, jj]], "segments", 2, len(self._x), "segment")
        mark = inputs.integer(region, "segment region")
        return int(self._add_segments(seg, np.array([mark], dtype=np.int64), "segment")[0])

    def add_segments(self, pairs: Any, regions: Any = 1) -> np.ndarray:
        """Add the segments pairs (k, 2) of point indices; return their indices, (k,) int64.

        regions: an int or (k,) / (k, 1) ints, the boundary markers. Duplicates
        and zero-length segments are handled as in :meth:`add_segment` (one
        warning per kind and call).
        """
        seg = inputs.index_rows(pairs, "segments", 2, len(self._x), "segment")
        marks = inputs.markers(regions, seg.shape[0], "segment_markers", "segment")
        return self._add_segments(seg, marks, "segments")

    def _add_segments(self, seg: np.ndarray, marks: np.ndarray, what: str) -> np.ndarray:
        k = seg.shape[0]
        result = np.full(k, -1, dtype=np.int64)
        if k == 0:
            return result
        a, b = seg[:, 0], seg[:, 1]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        zero = lo == hi
        if zero.any():
            first = int(np.flatnonzero(zero)[0])
            count = int(zero.sum())
            _warn(
                f"{count} zero-length segment(s) ignored (first: {what} "
                f"({int(a[first])}, {int(b[first])}))"
            )
        duplicates = []
        if k <= 64:
            if self._skey is None:
                self._skey = {
                    (min(i, j), max(i, j)): s for s, (i, j) in enumerate(zip(self._si, self._sj))
                }
            skey = self._skey
            for r in np.flatnonzero(~zero).tolist():
                key = (int(lo[r]), int(hi[r]))
                existing = skey.get(key)
                if existing is None:
                    existing = len(self._si)
                    self._si.append(int(a[r]))
                    self._sj.append(int(b[r]))
                    self._smark.append(int(marks[r]))
                    skey[key] = existing
                else:
                    duplicates.append((r, existing))
                result[r] = existing
        else:
            n = max(len(self._x), 1)
            live = np.flatnonzero(~zero)
            key = lo[live] * n + hi[live]
            uniq, first_pos, inverse = np.unique(key, return_index=True, return_inverse=True)
            inverse = inverse.reshape(-1)
            target = np.full(uniq.shape[0], -1, dtype=np.int64)
            if self._si:
                old_a = np.asarray(self._si, dtype=np.int64)
                old_b = np.asarray(self._sj, dtype=np.int64)
                old_key = np.minimum(old_a, old_b) * n + np.maximum(old_a, old_b)
                old_order = np.argsort(old_key)
                pos = np.searchsorted(old_key[old_order], uniq)
                pos_c = np.minimum(pos, old_key.shape[0] - 1)
                hit = (pos < old_key.shape[0]) & (old_key[old_order][pos_c] == uniq)
                target[hit] = old_order[pos_c[hit]]
            fresh = np.flatnonzero(target < 0)
            # New segments in the order of their first occurrence.
            fresh = fresh[np.argsort(first_pos[fresh], kind="stable")]
            start = len(self._si)
            target[fresh] = start + np.arange(fresh.shape[0], dtype=np.int64)
            rows = live[first_pos[fresh]]
            self._si.extend(a[rows].tolist())
            self._sj.extend(b[rows].tolist())
            self._smark.extend(marks[rows].tolist())
            self._skey = None
            result[live] = target[inverse]
            is_first_new = np.zeros(live.shape[0], dtype=bool)
            is_first_new[first_pos[fresh]] = True
            for r in live[~is_first_new].tolist():
                duplicates.append((r, int(result[r])))
        if duplicates:
            r, kept = duplicates[0]
            _warn(
                f"{len(duplicates)} duplicate segment(s) ignored (first: {what} "
                f"({int(a[r])}, {int(b[r])}) with marker {int(marks[r])}; segment {kept} "
                f"({self._si[kept]}, {self._sj[kept]}) with marker {self._smark[kept]} is kept)"
            )
        self._changed()
        return result

    def set_segment_marker(self, s: int, region: int) -> "Geometry":
        """Set the boundary marker (int) of segment s; returns self (chainable)."""
        s = inputs.integer(s, "segment index")
        if not (0 <= s < len(self._si)):
            raise InvalidInputError(
                f"segment index {s} is out of range: the geometry has {len(self._si)} segment(s)"
            )
        self._smark[s] = inputs.integer(region, "segment region")
        self._changed()
        return self

    # ------------------------------------------------------------------
    # Shapes
    # ------------------------------------------------------------------

    def add_polyline(self, points_xy: Any, region: int = 1, closed: bool = False) -> list[int]:
        """Add points (m, 2) and segments joining consecutive ones (and last to first if closed).

        region: boundary marker (int) of the segments. Returns the m point
        indices, one per input point (merged points share an index;
        consecutive points that merge give no segment).
        """
        pts = inputs.coordinates(points_xy)
        need = 3 if closed else 2
        if pts.shape[0] < need:
            kind = "a closed polyline (polygon)" if closed else "a polyline"
            raise InvalidInputError(f"{kind} needs at least {need} points, got {pts.shape[0]}")
        mark = inputs.integer(region, "region")
        idx = self.add_points(pts)
        self._chain(idx, np.full(idx.shape[0], mark, dtype=np.int64), closed)
        return idx.tolist()

    def _chain(self, idx: np.ndarray, marks: np.ndarray, closed: bool) -> None:
        """Segments idx[k] - idx[k+1] (and idx[-1] - idx[0] if closed) with marks[k]."""
        if closed:
            pairs = np.column_stack([idx, np.roll(idx, -1)])
        else:
            pairs = np.column_stack([idx[:-1], idx[1:]])
            marks = marks[:-1]
        distinct = np.unique(idx).shape[0]
        if distinct < (3 if closed else 2):
            _warn(
                f"the {'polygon' if closed else 'polyline'} collapsed to {distinct} distinct "
                f"point(s) after merging within tolerance"
            )
        live = pairs[:, 0] != pairs[:, 1]
        self._add_segments(pairs[live], marks[live], "segments")

    def add_polygon(self, points_xy: Any, region: int = 1) -> list[int]:
        """Add a closed polygon, points (m, 2), m >= 3 (the first need not be repeated).

        region: boundary marker (int) of its m segments. Returns the m point indices.
        """
        return self.add_polyline(points_xy, region=region, closed=True)

    def add_rectangle(self, x0: float, y0: float, x1: float, y1: float,
                      regions: Sequence[int] = (1, 2, 3, 4)) -> list[int]:
        """Add the axis-parallel rectangle with corners (x0, y0), (x1, y1).

        regions: the boundary markers of the south, east, north and west sides
        (numcxx's order). Returns the corner indices [south-west, south-east,
        north-east, north-west]; the corners are sorted, so (x0, y0) need not
        be the south-west corner. Sides of zero length are an error.
        """
        xa, xb = sorted((inputs.real(x0, "x0"), inputs.real(x1, "x1")))
        ya, yb = sorted((inputs.real(y0, "y0"), inputs.real(y1, "y1")))
        if xa == xb or ya == yb:
            raise InvalidInputError(f"the rectangle ({x0}, {y0}) - ({x1}, {y1}) has zero area")
        marks = inputs.markers(regions, 4, "regions", "side")
        idx = self.add_points(np.array([[xa, ya], [xb, ya], [xb, yb], [xa, yb]]))
        self._chain(idx, marks, closed=True)
        return idx.tolist()

    def add_circle(self, cx: float, cy: float, r: float, n: int = 32, region: int = 1) -> list[int]:
        """Add a regular n-gon inscribed in the circle of centre (cx, cy) and radius r > 0.

        Points at angles 2*pi*k/n, k = 0..n-1 (counter-clockwise from (cx + r,
        cy)), each within rounding of the circle; region: boundary marker of the
        n segments. Returns the n point indices.
        """
        cxf, cyf = inputs.real(cx, "cx"), inputs.real(cy, "cy")
        rf = inputs.real(r, "r")
        if rf <= 0.0:
            raise InvalidInputError(f"the radius must be positive, got {rf!r}")
        nn = inputs.integer(n, "n")
        if nn < 3:
            raise InvalidInputError(f"a circle needs n >= 3 points, got {nn}")
        unit = np.array(_circle_unit_points(nn))
        pts = np.column_stack([cxf + rf * unit[:, 0], cyf + rf * unit[:, 1]])
        return self.add_polygon(pts, region=region)

    # ------------------------------------------------------------------
    # Holes and regions
    # ------------------------------------------------------------------

    def add_hole(self, x: float, y: float) -> int:
        """Add a hole point (x, y); returns its hole index."""
        row = inputs.holes([[x, y]], first=len(self._holes))
        self._holes.append(tuple(row[0].tolist()))
        self._changed()
        return len(self._holes) - 1

    def add_region(self, x: float, y: float, region: float, max_area: float | None = None) -> int:
        """Add a region point (x, y) with region number ``region`` and optional ``max_area``.

        The region number is stored as a float (Triangle's regional attribute;
        integers are recommended). ``max_area`` None, or a value <= 0, means no area
        bound (stored as -1), as in a region row of a dict or a ``.poly`` file (the
        same rules: see :func:`delmesh.inputs.regions`). Returns the region index.
        """
        row = inputs.regions([[x, y, region, -1.0 if max_area is None else max_area]], first=len(self._regions))
        self._regions.append(tuple(row[0].tolist()))
        self._changed()
        return len(self._regions) - 1

    # ------------------------------------------------------------------
    # Exported arrays
    # ------------------------------------------------------------------

    def _build(self) -> _Built:
        if self._built is not None:
            return self._built
        n = len(self._x)
        px = np.asarray(self._x, dtype=np.float64)
        py = np.asarray(self._y, dtype=np.float64)
        marks = np.asarray(self._mark, dtype=np.int64)
        na = self._na or 0
        attrs = np.zeros((n, na), dtype=np.float64)
        if na:
            for i, row in enumerate(self._attr):
                if row:
                    attrs[i] = row
        if n and self._eps_min < self.merge_tolerance:
            rep = _merge_plan(px, py, self.merge_tolerance, 0)
        else:
            rep = np.arange(n, dtype=np.int64)
        kept = rep == np.arange(n)
        new_index = np.cumsum(kept) - 1
        index_map = new_index[rep] if n else np.zeros(0, np.int64)
        late = np.flatnonzero(~kept)
        if late.size:
            for j in late.tolist():
                r = int(rep[j])
                if marks[j] != 0 and marks[r] == 0:
                    marks[r] = marks[j]
            shown = ", ".join(f"{j} -> {int(rep[j])}" for j in late[:5].tolist())
            _warn(
                f"{late.size} point(s) merged at build time (within the final merge tolerance "
                f"{self.merge_tolerance:.3g}, added when the bounding box was smaller): {shown}"
                f"{', ...' if late.size > 5 else ''}; exported indices differ from builder "
                "indices, see index_map"
            )
        points = np.column_stack([px[kept], py[kept]]) if n else np.zeros((0, 2))
        seg = np.column_stack([np.asarray(self._si, dtype=np.int64),
                               np.asarray(self._sj, dtype=np.int64)]).reshape(-1, 2)
        smarks = np.asarray(self._smark, dtype=np.int64)
        if late.size and seg.shape[0]:
            seg = index_map[seg]
            zero = seg[:, 0] == seg[:, 1]
            lo, hi = seg.min(axis=1), seg.max(axis=1)
            key = lo * max(n, 1) + hi
            _, first = np.unique(key, return_index=True)
            keep = np.zeros(seg.shape[0], dtype=bool)
            keep[first] = True
            keep &= ~zero
            dropped = int((~keep).sum())
            if dropped:
                _warn(
                    f"{int(zero.sum())} segment(s) became zero-length and "
                    f"{dropped - int(zero.sum())} duplicate(s) after merging points at build "
                    "time; they are dropped"
                )
            seg, smarks = seg[keep], smarks[keep]
        holes = np.array(self._holes, dtype=np.float64).reshape(-1, 2)
        regions = np.array(self._regions, dtype=np.float64).reshape(-1, 4)
        self._built = _Built(
            points=_readonly(np.ascontiguousarray(points, dtype=np.float64)),
            point_markers=_readonly(marks[kept].copy()),
            point_attributes=_readonly(np.ascontiguousarray(attrs[kept])),
            segments=_readonly(np.ascontiguousarray(seg, dtype=np.int64)),
            segment_markers=_readonly(np.ascontiguousarray(smarks, dtype=np.int64)),
            holes=_readonly(holes),
            regions=_readonly(regions),
            index_map=_readonly(np.asarray(index_map, dtype=np.int64)),
        )
        return self._built

    @property
    def points(self) -> np.ndarray:
        """(n, 2) float64 point coordinates (read-only)."""
        return self._build().points

    @property
    def point_markers(self) -> np.ndarray:
        """(n,) int64 point boundary markers (read-only; 0 = none)."""
        return self._build().point_markers

    @property
    def point_attributes(self) -> np.ndarray:
        """(n, na) float64 point attributes (read-only; na may be 0)."""
        return self._build().point_attributes

    @property
    def segments(self) -> np.ndarray:
        """(k, 2) int64 zero-based point indices of the segments (read-only)."""
        return self._build().segments

    @property
    def segment_markers(self) -> np.ndarray:
        """(k,) int64 boundary markers of the segments (read-only)."""
        return self._build().segment_markers

    @property
    def holes(self) -> np.ndarray:
        """(h, 2) float64 hole points (read-only)."""
        return self._build().holes

    @property
    def regions(self) -> np.ndarray:
        """(r, 4) float64 rows [x, y, region, max_area], max_area = -1 for none (read-only)."""
        return self._build().regions

    @property
    def index_map(self) -> np.ndarray:
        """(n_builder,) int64: the exported point index of each builder index (usually identity)."""
        return self._build().index_map

    def bounding_box(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the points; InvalidInputError if there are none."""
        pts = self.points
        if pts.shape[0] == 0:
            raise InvalidInputError("an empty geometry has no bounding box")
        return (float(pts[:, 0].min()), float(pts[:, 1].min()),
                float(pts[:, 0].max()), float(pts[:, 1].max()))

    def to_dict(self) -> dict[str, np.ndarray]:
        """The PSLG in PyPI ``triangle``'s input layout.

        Keys: ``vertices`` (n, 2) float64 (always present); ``vertex_markers``
        (n, 1) int32; ``vertex_attributes`` (n, na) float64; ``segments``
        (k, 2) int32; ``segment_markers`` (k, 1) int32; ``holes`` (h, 2)
        float64; ``regions`` (r, 4) float64 (max_area -1 for none). Keys whose
        arrays would be empty are omitted, as ``triangle`` does. Markers or
        indices outside int32 raise InvalidInputError. Arrays are fresh copies.
        """
        built = self._build()

        def int32(arr: np.ndarray, what: str) -> np.ndarray:
            inputs.fits_int32(arr, what)
            return arr.astype(np.int32)

        out: dict[str, np.ndarray] = {"vertices": built.points.copy()}
        n = built.points.shape[0]
        if n:
            out["vertex_markers"] = int32(built.point_markers, "point markers").reshape(n, 1)
        if built.point_attributes.shape[1] and n:
            out["vertex_attributes"] = built.point_attributes.copy()
        k = built.segments.shape[0]
        if k:
            out["segments"] = int32(built.segments, "segment indices")
            out["segment_markers"] = int32(built.segment_markers, "segment markers").reshape(k, 1)
        if built.holes.shape[0]:
            out["holes"] = built.holes.copy()
        if built.regions.shape[0]:
            out["regions"] = built.regions.copy()
        return out

    # ------------------------------------------------------------------
    # Constructors
    # ------------------------------------------------------------------

    @classmethod
    def _of_pslg(cls, data: inputs.PSLG, source: str, tol: float, atol: float | None) -> "Geometry":
        """The geometry of a checked PSLG (from_dict, from_poly). Exact duplicate vertices
        give the input layer's DuplicatePointsWarning; vertices merged within the
        tolerance beyond those, a GeometryWarning listing them."""
        g = cls(tol=tol, atol=atol)
        idx = g.add_points(data.points, data.point_markers, data.point_attributes)
        duplicate_of = inputs.first_occurrences(data.points)
        repeats = duplicate_of >= 0
        inputs.warn_duplicates(data.points, int(repeats.sum()), duplicate_of)
        moved = np.flatnonzero((idx != np.arange(idx.shape[0])) & ~repeats)
        if moved.size:
            shown = ", ".join(f"{int(j)} -> {int(idx[j])}" for j in moved[:5])
            _warn(
                f"{source}: {moved.size} vertex(es) merged with others within the merge "
                f"tolerance (input index -> geometry index: {shown}"
                f"{', ...' if moved.size > 5 else ''})"
            )
        g.add_segments(idx[data.segments], data.segment_markers)
        g._holes.extend(map(tuple, data.holes.tolist()))
        g._regions.extend(map(tuple, data.regions.tolist()))
        g._changed()
        return g

    @classmethod
    def from_poly(cls, path: PathLike, *, tol: float = 1e-12,
                  atol: float | None = None) -> "Geometry":
        """Read a Triangle ``.poly`` file (see :func:`delmesh.io.triangle_files.read_poly`).

        Keeps point markers and attributes, segment markers (missing marker
        columns become 0), holes and regions (an area bound <= 0 becomes -1,
        "none"), by the rules of :mod:`delmesh.inputs`. Vertex indices are the
        file's, made zero-based, unless vertices merge (then a warning lists them).
        """
        return cls._of_pslg(inputs.read(read_poly(path)), os.fspath(path), tol, atol)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, tol: float = 1e-12,
                  atol: float | None = None) -> "Geometry":
        """Build from a PyPI-``triangle`` style dict (the keys of :meth:`to_dict`).

        The dict is read as ``delmesh.triangulate`` reads it (:mod:`delmesh.inputs`):
        ``vertices`` (n, 2) is required; markers may be (n,) or (n, 1), any
        integer dtype (integral floats too), lists are fine; ``regions`` may
        be (r, 4) or (r, 3) (no area); an area <= 0 means none. Output-only
        keys of triangle (triangles, neighbors, edges, ...) are ignored; any
        other key is an error.
        """
        inputs.check_dict(d)
        return cls._of_pslg(inputs.read(d), "from_dict", tol, atol)

    @classmethod
    def from_shapely(cls, geom: Any, region: int = 1, hole_region: int | None = None, *,
                     tol: float = 1e-12, atol: float | None = None) -> "Geometry":
        """Build from a shapely Polygon or MultiPolygon (needs the ``shapely`` extra).

        Every exterior ring becomes a closed polygon with boundary marker
        ``region``, every interior ring one with ``hole_region`` (default:
        ``region``). For each interior ring a hole point is computed, strictly
        inside the ring and outside the geometry (the representative point of
        the ring's polygon minus the geometry, so islands of a MultiPolygon
        lying in the hole are respected). Each polygon (part) k = 1, 2, ...
        gets a region point strictly inside it (its representative point) with
        region number k. Z coordinates are dropped. Invalid geometries warn.
        """
        try:
            from shapely.geometry import Polygon
            from shapely.validation import explain_validity
        except ImportError:
            raise ImportError(
                "Geometry.from_shapely needs shapely; install the extra with "
                "`pip install delmesh[shapely]`"
            ) from None
        kind = getattr(geom, "geom_type", None)
        if kind == "Polygon":
            parts = [geom]
        elif kind == "MultiPolygon":
            parts = list(geom.geoms)
        else:
            raise InvalidInputError(
                f"from_shapely needs a shapely Polygon or MultiPolygon, got "
                f"{kind or type(geom).__name__}"
            )
        if geom.is_empty:
            raise InvalidInputError("from_shapely: the geometry is empty")
        if not geom.is_valid:
            _warn(
                f"from_shapely: the geometry is not valid ({explain_validity(geom)})"
            )
        outer = inputs.integer(region, "region")
        inner = outer if hole_region is None else inputs.integer(hole_region, "hole_region")

        def ring_xy(ring: Any) -> np.ndarray:
            xy = np.asarray(ring.coords, dtype=np.float64)
            if xy.ndim != 2 or xy.shape[0] < 4:
                raise InvalidInputError("from_shapely: a ring with fewer than 3 distinct points")
            return xy[:-1, :2]

        # Compute everything first, so that an error leaves nothing half-built.
        rings: list[tuple[np.ndarray, int]] = []
        hole_points: list[tuple[float, float]] = []
        region_points: list[tuple[float, float, float]] = []
        for k, part in enumerate(parts, start=1):
            if part.is_empty:
                continue
            rings.append((inputs.coordinates(ring_xy(part.exterior), "exterior coordinates"), outer))
            for interior in part.interiors:
                rings.append((inputs.coordinates(ring_xy(interior), "interior coordinates"), inner))
                uncovered = Polygon(interior).difference(geom)
                if not uncovered.is_empty and uncovered.area > 0.0:
                    p = uncovered.representative_point()
                    hole_points.append((p.x, p.y))
            p = part.representative_point()
            region_points.append((p.x, p.y, float(k)))
        g = cls(tol=tol, atol=atol)
        for xy, mark in rings:
            g.add_polygon(xy, region=mark)
        for x, y in hole_points:
            g.add_hole(x, y)
        for x, y, k in region_points:
            g.add_region(x, y, k)
        return g

    # ------------------------------------------------------------------
    # Python protocol
    # ------------------------------------------------------------------

    def copy(self) -> "Geometry":
        """An independent deep copy (same tolerances and contents)."""
        g = type(self)(tol=self._tol, atol=self._atol)
        g._x, g._y = list(self._x), list(self._y)
        g._mark, g._attr, g._na = list(self._mark), list(self._attr), self._na
        g._bbox = None if self._bbox is None else list(self._bbox)
        g._eps_min = self._eps_min
        g._si, g._sj, g._smark = list(self._si), list(self._sj), list(self._smark)
        g._skey = None
        g._holes, g._regions = list(self._holes), list(self._regions)
        g._built = self._built  # read-only arrays can be shared
        return g

    def __eq__(self, other: object) -> bool:
        """Equal when all exported arrays are equal (tolerances are not compared)."""
        if not isinstance(other, Geometry):
            return NotImplemented
        a, b = self._build(), other._build()
        return all(
            np.array_equal(getattr(a, name), getattr(b, name))
            for name in ("points", "point_markers", "point_attributes", "segments",
                         "segment_markers", "holes", "regions")
        )

    __hash__ = None  # type: ignore[assignment]  # mutable

    def __repr__(self) -> str:
        built = self._build()
        return (
            f"Geometry(points={built.points.shape[0]}, segments={built.segments.shape[0]}, "
            f"holes={built.holes.shape[0]}, regions={built.regions.shape[0]}, "
            f"point_attributes={built.point_attributes.shape[1]})"
        )
