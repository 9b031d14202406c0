"""The Voronoi diagram of a point set (or of any grid), as the dual of its triangulation."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grid import Grid
from .kernels import voronoi as _voronoi
from .triangulation import triangulate_points


@dataclass(frozen=True, eq=False)
class Voronoi:
    """Voronoi diagram, dual to a triangulation with m triangles of n points.

    vertices (m, 2) float64: the circumcentre of each triangle (Voronoi vertex t belongs
    to triangle t). edges (k, 2) int64: one per triangulation edge; ``edges[i, 1] == -1``
    marks a ray from vertex ``edges[i, 0]`` in direction ``ray_directions[i]``
    ((k, 2) float64, zero for finite edges; outward normal of the hull edge, as long as
    the edge). Cells: ``cell_vertices[cell_offsets[v]:cell_offsets[v+1]]`` are the
    Voronoi vertices around point v, counterclockwise; ``cell_open[v]`` marks unbounded
    cells (point on the hull), which run from one ray's origin to the other's.

    Examples
    --------
    >>> import delmesh
    >>> vor = delmesh.voronoi([[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0.5]])
    >>> vor.vertices.shape, vor.finite_edges.shape, vor.rays.shape
    ((4, 2), (4, 2), (4, 2))
    >>> vor.cell(4).tolist(), bool(vor.cell_open[4])
    ([0, 2, 3, 1], False)
    """

    vertices: np.ndarray
    edges: np.ndarray
    ray_directions: np.ndarray
    cell_offsets: np.ndarray
    cell_vertices: np.ndarray
    cell_open: np.ndarray

    @property
    def finite_edges(self) -> np.ndarray:
        """(kf, 2) int64 edges between two Voronoi vertices."""
        return self.edges[self.edges[:, 1] >= 0]

    @property
    def ray_origins(self) -> np.ndarray:
        """(r,) int64 Voronoi vertex each ray starts from."""
        return self.edges[self.edges[:, 1] < 0, 0]

    @property
    def rays(self) -> np.ndarray:
        """(r, 2) float64 direction of each ray, in the order of ``ray_origins``."""
        return self.ray_directions[self.edges[:, 1] < 0]

    def cell(self, v: int) -> np.ndarray:
        """Voronoi vertices (int64) of point v's cell, counterclockwise."""
        return self.cell_vertices[self.cell_offsets[v] : self.cell_offsets[v + 1]]


def voronoi_of_triangulation(points: np.ndarray, triangles: np.ndarray, neighbors: np.ndarray) -> Voronoi:
    """Voronoi diagram dual to a triangulation: points (n, 2) float64, triangles and
    neighbors (m, 3) int64 in Triangle's convention."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    triangles = np.ascontiguousarray(triangles, dtype=np.int64)
    neighbors = np.ascontiguousarray(neighbors, dtype=np.int64)
    centres = _voronoi.circumcenters(points, triangles)
    edges, directions = _voronoi.dual_edges(points, triangles, neighbors)
    offsets, cell_tris, is_open, _complete = _voronoi.vertex_cells(triangles, neighbors, len(points))
    # Unused points (duplicates) get empty cells; pinch vertices (not in point sets) keep
    # their first fan only and are flagged open.
    keep = cell_tris >= 0
    if not keep.all():
        owner = np.repeat(np.arange(len(points)), np.diff(offsets))
        counts = np.bincount(owner[keep], minlength=len(points))
        offsets = np.concatenate([[0], np.cumsum(counts)])
        cell_tris = cell_tris[keep]
        is_open = is_open | ~_complete
    return Voronoi(centres, edges, directions, offsets, cell_tris, is_open)


def voronoi(points) -> Voronoi:
    """Voronoi diagram of a point set, or the dual of a Grid's triangulation.

    The Voronoi vertices are the circumcentres of the Delaunay triangles (of the Grid's
    cells, which need not be Delaunay); a hull edge's dual is a ray.

    Parameters
    ----------
    points : array_like, shape (n, 2), or Grid
        Finite real coordinates (the rules of :mod:`delmesh.inputs`), triangulated by
        :func:`delmesh.delaunay`; or a :class:`~delmesh.Grid`, whose cells are used as
        they are.

    Returns
    -------
    Voronoi
        Vertices, edges (``-1`` as the second end of a ray), ray directions and the
        cells of the points (see :class:`Voronoi`).

    Raises
    ------
    InvalidInputError
        ``points`` is not an (n, 2) table of finite real numbers.
    DegenerateInputError
        Fewer than three distinct points, or all of them collinear.

    Warns
    -----
    DuplicatePointsWarning
        Exact duplicates were merged; a duplicate's cell is empty.

    Examples
    --------
    Four corners of a square and its centre: the centre's cell is the bounded one.

    >>> import delmesh
    >>> vor = delmesh.voronoi([[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0.5]])
    >>> vor.vertices.tolist()
    [[0.0, 0.5], [0.5, 1.0], [0.5, 0.0], [1.0, 0.5]]
    >>> vor.cell_open.tolist()
    [True, True, True, True, False]
    """

    if isinstance(points, Grid):
        return voronoi_of_triangulation(points.points, points.cells, points.neighbors)
    tri = triangulate_points(points)
    return voronoi_of_triangulation(tri.points, tri.triangles, tri.neighbors)
