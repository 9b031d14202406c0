"""Restricted Voronoi cells: the control volumes of the Voronoi finite volume method.

Every point k of a grid gets the cell the finite volume method of :mod:`delmesh.fvm`
integrates over: the union of k's wedge quadrilaterals (k, mid(k, a), c_T, mid(k, b)),
one per triangle T = (k, a, b) at k, c_T the circumcentre of T. On a
boundary-conforming Delaunay grid these are the Voronoi cells of the points cut by
the domain (and their pieces per region the cells cut by the regions); on any other
grid they are still what the finite volume method computes, and
:attr:`RestrictedVoronoi.improper` says which of them are not a proper dual.

One code path: the per-triangle pieces come from :func:`dual_pieces`, the sums per
point from :func:`point_sums` and the boundary shares from :func:`face_shares`, which
``delmesh.fvm.geometry`` uses too, so ``restricted_voronoi(grid).areas`` and
``fvm.geometry_factors(grid).node_volumes`` are the same numbers.

    cells = delmesh.restricted_voronoi(grid)
    cells.polygon(7)          # (q, 2) float64, counterclockwise, closed implicitly
    cells.areas               # (n,) float64, = fvm's node volumes
    cells.region_areas[2]     # (n,) float64, the parts in cell region 2
    cells.boundary_lengths[1] # (n,) float64, the parts of bface region 1's faces
    cells.improper            # points whose cell is not a proper dual

This module takes a Grid as any object with the Grid's fields (``inputs.grid``), and
does not import :mod:`delmesh.grid`: the Grid's meshio methods write these cells
(``io.meshio_io.write_voronoi_cells``), so grid.py imports this module through them.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Iterator, Mapping

import numpy as np

from . import inputs
from .errors import InvalidInputError
from .kernels import restricted_voronoi as _kernels

if TYPE_CHECKING:
    from .grid import Grid

__all__ = ["RestrictedVoronoi", "restricted_voronoi", "dual_pieces", "point_sums", "face_lengths", "face_shares"]


# ---------------------------------------------------------------------------
# the shared pieces (also used by delmesh.fvm.geometry)
# ---------------------------------------------------------------------------

def dual_pieces(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """The per-triangle pieces of the Voronoi dual of a grid.

    Parameters
    ----------
    grid : Grid
        A grid of counterclockwise, non-degenerate cells.

    Returns
    -------
    edge_factors : (m, 3) float64
        cot(theta_j) / 2 for the edge opposite local vertex j: the signed length of the
        bisector piece from the edge's midpoint to the circumcentre over the edge's
        length.
    pieces : (m, 3) float64
        The signed area |omega_k ∩ T| of the wedge quadrilateral of local vertex j
        (vertex, midpoint, circumcentre, midpoint); each row sums to the cell's area.

    Raises
    ------
    InvalidInputError
        Cells that are clockwise or have zero area.
    """
    pts = np.ascontiguousarray(grid.points)
    cells = np.ascontiguousarray(grid.cells)
    ef, piece, first_bad = _kernels.triangle_duals(pts, cells)
    if first_bad >= 0:
        a, b, c = pts[cells[first_bad]]
        area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        n_bad = int(np.isnan(ef[:, 0]).sum())
        raise InvalidInputError(
            f"{n_bad} cell(s) are not counterclockwise or have zero area (first: cell {first_bad}, "
            f"signed area {area:.3g}); the finite volume method needs proper triangles")
    return ef, piece


def point_sums(cells: np.ndarray, pieces: np.ndarray, n_points: int, mask: np.ndarray | None = None) -> np.ndarray:
    """(n,) float64: the sum of the (m, 3) per-wedge ``pieces`` at each point.

    cells (m, 3) int64; ``mask`` (m,) bool keeps only some cells (a region's).
    """
    if mask is not None:
        cells, pieces = cells[mask], pieces[mask]
    return np.bincount(cells.ravel(), weights=pieces.ravel(), minlength=n_points)


def face_lengths(points: np.ndarray, bfaces: np.ndarray) -> np.ndarray:
    """(k,) float64 lengths of the (k, 2) int64 boundary faces."""
    d = points[bfaces[:, 1]] - points[bfaces[:, 0]]
    return np.hypot(d[:, 0], d[:, 1])


def face_shares(bfaces: np.ndarray, lengths: np.ndarray, n_points: int, mask: np.ndarray | None = None) -> np.ndarray:
    """(n,) float64 |gamma_k|: half the length of every face that ends at point k.

    The part of a face inside the cell of either endpoint runs from the endpoint to
    the face's midpoint. bfaces (k, 2) int64, lengths (k,) float64, ``mask`` (k,) bool
    keeps only some faces (a bface region's).
    """
    if mask is not None:
        bfaces, lengths = bfaces[mask], lengths[mask]
    return np.bincount(bfaces.ravel(), weights=np.repeat(0.5 * lengths, 2), minlength=n_points)


# ---------------------------------------------------------------------------
# the record
# ---------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class RestrictedVoronoi:
    """The restricted Voronoi cells of a grid with n points and m cells (arrays read-only).

    Attributes
    ----------
    vertices : (q, 2) float64
        The polygons' vertices, polygon after polygon.
    offsets : (n + 1,) int64
        Point k's polygon is ``vertices[offsets[k]:offsets[k + 1]]``: counterclockwise,
        its last vertex joined to its first (not repeated). For a point inside the
        domain it runs mid(k, a), c_T, mid(k, b), c_U, ... around k; for a point on the
        boundary it starts at the point and ends at the midpoint of the boundary edge it
        came in on. A vertex equal to the one before it is left out. Where several fans
        of cells meet at a point (the boundary touches itself), the polygon visits the
        point once per fan. Points in no cell have empty polygons. Between two
        circumcentres whose bisector piece turns back at an edge's midpoint (an obtuse
        cell, Delaunay grids included) the polygon has a zero-area spike along the
        bisector.
    areas : (n,) float64
        The signed area of each polygon, ``|omega_k|``: the sum of k's wedge pieces,
        exactly ``fvm.geometry_factors(grid).node_volumes`` (0 for points in no cell).
    region_areas : mapping int -> (n,) float64
        For each cell region r, ``|omega_k ∩ r|``: the pieces of the cells of region r
        (``FVGeometry.region_node_volumes(r)``). They sum over r to ``areas``.
    boundary_lengths : mapping int -> (n,) float64
        For each bface region s, the length of the region's faces inside the cell:
        half of every face of s that ends at k (``FVGeometry.boundary_shares``). On
        the outer boundary this is the part of the polygon's outline on the faces of s;
        faces inside the domain (interfaces) run through the cell, from k to the
        midpoint. Boundary edges that are no bface belong to no region.
    offending_cells : (j,) int64
        The cells of :func:`delmesh.checks.restricted_voronoi_offenders`, sorted.
    improper : (i,) int64
        The points whose cell is not a proper dual, sorted: the vertices of the
        offending cells. Every other cell is a union of pieces whose circumcentres
        lie in their own cell's region and whose edges are locally Delaunay.
    """

    vertices: np.ndarray
    offsets: np.ndarray
    areas: np.ndarray
    region_areas: Mapping[int, np.ndarray]
    boundary_lengths: Mapping[int, np.ndarray]
    offending_cells: np.ndarray
    improper: np.ndarray

    @property
    def n_points(self) -> int:
        """The number of points n (and of polygons)."""
        return len(self.offsets) - 1

    @property
    def sizes(self) -> np.ndarray:
        """(n,) int64: the number of vertices of each polygon."""
        return np.diff(self.offsets)

    def polygon(self, i: int) -> np.ndarray:
        """(q, 2) float64: the vertices of point i's cell, counterclockwise (a view)."""
        i = int(i)
        if not -self.n_points <= i < self.n_points:
            raise InvalidInputError(f"polygon: point {i} out of range 0..{self.n_points - 1}")
        i %= self.n_points
        return self.vertices[self.offsets[i]:self.offsets[i + 1]]

    def polygons(self) -> Iterator[np.ndarray]:
        """Every point's polygon, in point order (views, as :meth:`polygon`)."""
        for i in range(self.n_points):
            yield self.vertices[self.offsets[i]:self.offsets[i + 1]]

    def outline_areas(self) -> np.ndarray:
        """(n,) float64: each polygon's signed area by the shoelace formula.

        An independent check of ``areas`` (they agree up to rounding).
        """
        v = self.vertices
        if len(v) == 0:
            return np.zeros(self.n_points)
        owner = np.repeat(np.arange(self.n_points), self.sizes)
        nxt = np.arange(1, len(v) + 1)
        nxt[self.offsets[1:][self.sizes > 0] - 1] = self.offsets[:-1][self.sizes > 0]
        origin = v[self.offsets[:-1]][owner]  # each polygon's first vertex: small numbers
        a, b = v - origin, v[nxt] - origin
        return 0.5 * np.bincount(owner, weights=a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], minlength=self.n_points)


_CACHE: "weakref.WeakKeyDictionary[Grid, RestrictedVoronoi]" = weakref.WeakKeyDictionary()


def offending_cells(grid: Grid, centres: np.ndarray, obtuse: np.ndarray, right: np.ndarray,
                    edge_factors: np.ndarray) -> np.ndarray:
    """:func:`delmesh.checks.restricted_voronoi_offenders` from the kernels' centres,
    obtuse and right corners (``dual_centres``) and edge factors (:func:`dual_pieces`):
    (k,) int64, read-only."""
    pts, cells, nb = grid.points, grid.cells, grid.neighbors
    bad = np.zeros(len(cells), dtype=bool)
    _kernels.centres_outside_regions(pts, cells, nb, np.ascontiguousarray(grid.cell_regions), centres, obtuse, bad)
    _kernels.non_delaunay_cells(pts, cells, nb, edge_factors, right, bad)
    return _readonly(np.flatnonzero(bad).astype(np.int64))


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


def restricted_voronoi(grid: Grid) -> RestrictedVoronoi:
    """The restricted Voronoi cells of a grid, as the finite volume method defines them.

    Parameters
    ----------
    grid : Grid
        A grid of counterclockwise, non-degenerate cells.

    Returns
    -------
    RestrictedVoronoi
        The cells as polygons in CSR form, their areas (= ``fvm``'s node volumes),
        their parts per cell region and per bface region, and the improper ones.
        Cached per grid object.

    Raises
    ------
    InvalidInputError
        Not a Grid, no cells, or cells that are clockwise or have zero area.

    Examples
    --------
    >>> import delmesh
    >>> grid = delmesh.Grid.tensor([0.0, 0.5, 1.0], [0.0, 0.5, 1.0])
    >>> cells = delmesh.restricted_voronoi(grid)
    >>> cells.areas.tolist()
    [0.0625, 0.125, 0.0625, 0.125, 0.25, 0.125, 0.0625, 0.125, 0.0625]
    >>> cells.polygon(4).shape      # the middle point's cell: 8 corners
    (8, 2)
    >>> len(cells.improper)
    0
    """
    inputs.grid(grid, "restricted_voronoi")
    cached = _CACHE.get(grid)
    if cached is not None:
        return cached
    if grid.n_cells == 0:
        raise InvalidInputError("restricted_voronoi: the grid has no cells")

    n = grid.n_points
    pts = np.ascontiguousarray(grid.points)
    cells = np.ascontiguousarray(grid.cells)
    edge_factors, pieces = dual_pieces(grid)
    centres, obtuse, right = _kernels.dual_centres(pts, cells)
    vertices, offsets = _kernels.cell_polygons(pts, cells, np.ascontiguousarray(grid.neighbors), centres)
    areas = point_sums(cells, pieces, n)
    regions = grid.cell_regions
    ids = np.unique(regions)
    region_areas = {}
    for r in ids.tolist():
        mask = regions == r
        region_areas[int(r)] = _readonly(areas.copy() if len(ids) == 1 else point_sums(cells, pieces, n, mask))
    boundary_lengths = {}
    if len(grid.bfaces):
        lengths = face_lengths(pts, grid.bfaces)
        for s in np.unique(grid.bface_regions).tolist():
            boundary_lengths[int(s)] = _readonly(face_shares(grid.bfaces, lengths, n, grid.bface_regions == s))
    offenders = offending_cells(grid, centres, obtuse, right, edge_factors)
    improper = np.unique(cells[offenders]).astype(np.int64)
    record = RestrictedVoronoi(
        vertices=_readonly(vertices), offsets=_readonly(offsets), areas=_readonly(areas),
        region_areas=MappingProxyType(region_areas), boundary_lengths=MappingProxyType(boundary_lengths),
        offending_cells=_readonly(offenders), improper=_readonly(improper))
    _CACHE[grid] = record
    return record
