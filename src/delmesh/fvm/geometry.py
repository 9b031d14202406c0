"""Geometry factors of the Voronoi finite volume method, triangle by triangle.

For a triangle T with vertices p_0, p_1, p_2 (counterclockwise) let theta_j be the
angle at p_j and e_j the edge opposite p_j. The perpendicular bisectors of the edges
meet in the circumcentre c_T; the part of the Voronoi face sigma_kl (dual to the edge
kl) that lies in T runs from the midpoint of kl to c_T and has the signed length
h_kl * cot(theta_opposite) / 2. Hence, per triangle,

* edge factor of e_j:           |sigma ∩ T| / h = cot(theta_j) / 2
* control volume piece of p_j:  |omega_j ∩ T| = (|e_{j+1}|^2 cot theta_{j+1}
                                                + |e_{j+2}|^2 cot theta_{j+2}) / 8

(the quadrilateral p_j, midpoint, c_T, midpoint, split into two triangles). When T is
obtuse, c_T lies outside T and some of these numbers are negative; they are kept as
they are, because exactly these signed pieces make the three pieces of T sum to |T|
and make the two-point fluxes consistent. Summed over the triangles of a grid, the
edge factor of an interior edge is (cot a + cot b) / 2 = sin(a + b) / (2 sin a sin b),
which is >= 0 iff a + b <= pi, i.e. iff the edge is locally Delaunay; a boundary
edge's factor is >= 0 iff its opposite angle is <= pi / 2. Negative edge factors are
reported by :attr:`FVGeometry.negative_edges`: the grid is then not a
boundary-conforming Delaunay grid, and the discrete maximum principle may fail.

The pieces, their sums per point and the boundary shares come from
:mod:`delmesh.voronoi_cells` (``dual_pieces``, ``point_sums``, ``face_lengths``,
``face_shares``), the code that makes :func:`delmesh.restricted_voronoi`'s polygons:
``node_volumes`` are that record's ``areas``, ``region_node_volumes(r)`` its
``region_areas[r]`` and ``boundary_shares(s)`` its ``boundary_lengths[s]``.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .. import inputs
from ..errors import InvalidInputError
from ..grid import Grid
from ..voronoi_cells import dual_pieces, face_lengths, face_shares, point_sums
from . import _kernels

#: Edge factors below -NEGATIVE_TOL count as negative. Edge factors are dimensionless
#: (a ratio of lengths), so an absolute tolerance is scale invariant.
NEGATIVE_TOL = 1e-12


@dataclass(frozen=True, eq=False)
class FVGeometry:
    """The geometry factors of a grid (all arrays read-only).

    Sizes: n points, m cells, e edges, k boundary faces.

    cells (m, 3) int64, cell_regions (m,) int64: copied from the grid.

    edges (e, 2) int64: every edge once (the same order as ``Grid.edges``).

    cell_edges (m, 3) int64: number of the edge opposite local vertex j of each cell.

    edge_is_boundary (e,) bool: edges with only one cell.

    cell_edge_factors (m, 3) float64: ``|sigma_kl ∩ T|`` / h_kl = cot(theta_j) / 2 for the
        edge opposite vertex j (signed).

    cell_node_volumes (m, 3) float64: ``|omega_k ∩ T|`` for local vertex j (signed, they
        sum to the cell area).

    edge_factors (e,) float64: sum of ``cell_edge_factors`` over the edge's cells.

    node_volumes (n,) float64: ``|omega_k|``, the sum of the pieces (0 for points in no cell).

    bfaces (k, 2) int64, bface_regions (k,) int64: copied from the grid.

    bface_lengths (k,) float64: length of each boundary face; each endpoint's share
        ``|gamma_k|`` is half of it.

    bface_edges (k,) int64: the edge each boundary face lies on.

    bface_on_boundary (k,) bool: True if the face is on the outer boundary (its edge has
        one cell), False for interior faces (interfaces, internal segments).

    point_used (n,) bool: the point is a vertex of some cell.
    """

    n_points: int
    cells: np.ndarray
    cell_regions: np.ndarray
    edges: np.ndarray
    cell_edges: np.ndarray
    edge_is_boundary: np.ndarray
    cell_edge_factors: np.ndarray
    cell_node_volumes: np.ndarray
    edge_factors: np.ndarray
    node_volumes: np.ndarray
    bfaces: np.ndarray
    bface_regions: np.ndarray
    bface_lengths: np.ndarray
    bface_edges: np.ndarray
    bface_on_boundary: np.ndarray
    point_used: np.ndarray
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def regions(self) -> tuple[int, ...]:
        """The cell regions present, sorted."""
        return tuple(int(r) for r in np.unique(self.cell_regions))

    @property
    def bface_region_ids(self) -> tuple[int, ...]:
        """The boundary face regions present, sorted."""
        return tuple(int(r) for r in np.unique(self.bface_regions))

    @cached_property
    def negative_edges(self) -> np.ndarray:
        """(j,) int64 indices into ``edges`` of edges whose factor is negative.

        Nonempty iff the grid is not boundary-conforming Delaunay (up to the tolerance
        NEGATIVE_TOL). Edges on which both endpoints carry Dirichlet values do no harm;
        the solvers warn only about the others.
        """
        out = np.flatnonzero(self.edge_factors < -NEGATIVE_TOL)
        out.setflags(write=False)
        return out

    @cached_property
    def negative_pieces(self) -> np.ndarray:
        """(j, 2) int64 rows [cell, local vertex] of negative control volume pieces (obtuse cells)."""
        rows = np.argwhere(self.cell_node_volumes < -NEGATIVE_TOL * np.abs(self.cell_node_volumes).sum(axis=1, keepdims=True))
        rows = rows.astype(np.int64)
        rows.setflags(write=False)
        return rows

    @cached_property
    def negative_volumes(self) -> np.ndarray:
        """(j,) int64 points whose control volume ``|omega_k|`` is negative."""
        out = np.flatnonzero(self.node_volumes < 0)
        out.setflags(write=False)
        return out

    def region_node_volumes(self, region: int | None = None) -> np.ndarray:
        """(n,) float64 ``|omega_k ∩ region|``: the control volumes restricted to a cell region.

        ``region=None`` gives ``node_volumes``. Unknown regions raise InvalidInputError.
        """
        if region is None:
            return self.node_volumes
        key = ("vol", int(region))
        if key not in self._cache:
            mask = self.cell_regions == int(region)
            if not mask.any():
                raise InvalidInputError(f"no cells in region {region}; regions are {list(self.regions)}")
            if mask.all():
                return self.node_volumes
            vol = point_sums(self.cells, self.cell_node_volumes, self.n_points, mask)
            vol.setflags(write=False)
            self._cache[key] = vol
        return self._cache[key]

    def region_nodes(self, region: int) -> np.ndarray:
        """(j,) int64 sorted points that are vertices of a cell of ``region``."""
        key = ("nodes", int(region))
        if key not in self._cache:
            mask = self.cell_regions == int(region)
            if mask.all():
                nodes = np.flatnonzero(self.point_used)
            else:
                nodes = np.flatnonzero(np.bincount(self.cells[mask].ravel(), minlength=self.n_points))
            nodes.setflags(write=False)
            self._cache[key] = nodes
        return self._cache[key]

    def boundary_shares(self, region: int) -> tuple[np.ndarray, np.ndarray]:
        """(nodes (j,) int64, ``|gamma_k|`` (j,) float64) of the boundary faces of a bface region.

        ``|gamma_k|`` is half the total length of the region's faces that end at node k.
        """
        key = ("gamma", int(region))
        if key not in self._cache:
            mask = self.bface_regions == int(region)
            if not mask.any():
                raise InvalidInputError(f"no boundary faces in region {region}; bface regions are "
                                        f"{list(self.bface_region_ids)}")
            nodes = np.unique(self.bfaces[mask])
            share = face_shares(self.bfaces, self.bface_lengths, self.n_points, mask)[nodes]
            nodes.setflags(write=False)
            share.setflags(write=False)
            self._cache[key] = (nodes, share)
        return self._cache[key]


_CACHE: "weakref.WeakKeyDictionary[Grid, FVGeometry]" = weakref.WeakKeyDictionary()


def geometry_factors(grid: Grid) -> FVGeometry:
    """The Voronoi finite volume geometry factors of ``grid`` (cached per grid object).

    Raises InvalidInputError for cells that are not counterclockwise or are degenerate
    (zero area), and for boundary faces that are not edges of the cells.
    """
    inputs.grid(grid, "fvm")
    cached = _CACHE.get(grid)
    if cached is not None:
        return cached
    geom = _compute(grid)
    _CACHE[grid] = geom
    return geom


def _readonly(*arrays):
    for a in arrays:
        a.setflags(write=False)


def _compute(grid: Grid) -> FVGeometry:
    pts, cells = grid.points, grid.cells
    n, m = grid.n_points, grid.n_cells
    if m == 0:
        raise InvalidInputError("the grid has no cells")
    cell_ef, cell_vol = dual_pieces(grid)  # the restricted Voronoi cells' own pieces

    edges, cell_edges, edge_is_boundary = _kernels.number_edges(cells, grid.neighbors)
    ne = len(edges)
    edge_factors = np.bincount(cell_edges.ravel(), weights=cell_ef.ravel(), minlength=ne)
    node_volumes = point_sums(cells, cell_vol, n)
    point_used = np.zeros(n, dtype=bool)
    point_used[cells.ravel()] = True

    bfaces = grid.bfaces
    k = len(bfaces)
    if k:
        bface_lengths = face_lengths(pts, bfaces)
        key_e = np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])
        key_b = np.minimum(bfaces[:, 0], bfaces[:, 1]) * n + np.maximum(bfaces[:, 0], bfaces[:, 1])
        order = np.argsort(key_e, kind="stable")
        pos = np.minimum(np.searchsorted(key_e[order], key_b), ne - 1)
        hit = key_e[order][pos] == key_b
        if not hit.all():
            first = int(np.flatnonzero(~hit)[0])
            raise InvalidInputError(
                f"{int((~hit).sum())} boundary face(s) are not edges of the cells (first: bface {first} = "
                f"{bfaces[first].tolist()})")
        bface_edges = order[pos].astype(np.int64)
        bface_on_boundary = edge_is_boundary[bface_edges]
    else:
        bface_lengths = np.zeros(0)
        bface_edges = np.zeros(0, np.int64)
        bface_on_boundary = np.zeros(0, bool)
    _readonly(cell_ef, cell_vol, edges, cell_edges, edge_is_boundary, edge_factors, node_volumes,
              point_used, bface_lengths, bface_edges, bface_on_boundary)
    return FVGeometry(
        n_points=n, cells=cells, cell_regions=grid.cell_regions, edges=edges, cell_edges=cell_edges,
        edge_is_boundary=edge_is_boundary, cell_edge_factors=cell_ef, cell_node_volumes=cell_vol,
        edge_factors=edge_factors, node_volumes=node_volumes, bfaces=bfaces, bface_regions=grid.bface_regions,
        bface_lengths=bface_lengths, bface_edges=bface_edges, bface_on_boundary=bface_on_boundary,
        point_used=point_used)
