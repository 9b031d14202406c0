"""The grid record that finite element and finite volume codes consume.

In the spirit of numcxx's SimpleGrid and ExtendableGrids.jl: the primary data are
``points``, ``cells``, ``bfaces`` (boundary faces: hull edges, segments, interfaces),
``cell_regions`` and ``bface_regions``; everything else (edges, neighbours, areas) is
derived lazily and cached. A Grid is immutable: its arrays are read-only views.

Files and other tools' meshes: :meth:`Grid.write`, :meth:`Grid.read`,
:meth:`Grid.to_meshio`, :meth:`Grid.from_meshio` (meshio, the ``io`` extra) and
:meth:`Grid.to_skfem`, :meth:`Grid.from_skfem` (scikit-fem, the ``fem`` extra) are thin
methods over :mod:`delmesh.io.meshio_io` and :mod:`delmesh.io.skfem_io`. The imports go
one way: this module imports those, and they know a Grid only by its fields (they read a
Grid's attributes and return the fields a Grid is made of), so they never import this
module. They import meshio and scikit-fem only when called.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from . import inputs
from .errors import InvalidInputError
from .io import meshio_io, skfem_io
from .kernels import topology as _topology
from .second_order import SecondOrderMesh

if TYPE_CHECKING:  # optional packages, only named in type hints
    import meshio
    import skfem


def _frozen(arr: np.ndarray, given) -> np.ndarray:
    """A checked array as the Grid's own, read-only: a copy if it may be the caller's
    ``given`` (the rules hand back a caller's array that has the right type as it is)."""
    if isinstance(given, np.ndarray) and np.may_share_memory(arr, given):
        arr = arr.copy()
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Grid:
    """A two-dimensional simplex grid.

    points (n, 2) float64; cells (m, 3) int64, counterclockwise; bfaces (k, 2) int64;
    cell_regions (m,) int64; bface_regions (k,) int64; point_markers (n,) int64
    (Triangle's boundary markers: 0 interior, nonzero on the boundary);
    point_attributes (n, na) float64; cell_attributes (m, nc) float64.

    second_order: None, or with the ``o2`` switch (``delmesh.triangulate(src, "pq30o2")``)
    the six-node version of the same mesh, a
    :class:`~delmesh.SecondOrderMesh` of read-only arrays: ``points``
    (n + e, 2), the Grid's points followed by one midpoint per edge, ``cells`` (m, 6),
    the Grid's cells followed by the midpoints of the edges opposite corners 0, 1, 2,
    ``point_markers`` (n + e,) and ``point_attributes`` (n + e, na). Every other field
    describes the three-node mesh of the corners, with or without ``o2``.

    Examples
    --------
    >>> import numpy as np
    >>> grid = Grid(points=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], cells=[[0, 1, 2]])
    >>> grid
    Grid(3 points, 1 cells, 0 bfaces, regions [1])
    >>> grid.neighbors.tolist()
    [[-1, -1, -1]]
    >>> Grid(points=[[0.0, 0.0], [1.0, 0.0], [np.nan, 1.0]], cells=[[0, 1, 2]])
    Traceback (most recent call last):
    ...
    delmesh.errors.InvalidInputError: Grid.points: point 2 has a non-finite coordinate [nan, 1.0]
    """

    points: np.ndarray
    cells: np.ndarray
    bfaces: np.ndarray = None
    cell_regions: np.ndarray = None
    bface_regions: np.ndarray = None
    point_markers: np.ndarray = None
    point_attributes: np.ndarray = None
    cell_attributes: np.ndarray = None
    # Neighbours known from the mesher (saves deriving them); not part of the record.
    _known_neighbors: np.ndarray | None = field(default=None, repr=False)
    second_order: SecondOrderMesh | None = field(default=None, repr=False)

    def __post_init__(self):
        # (every array checked by the input layer's rules, delmesh.inputs)
        set_ = object.__setattr__
        points = _frozen(inputs.coordinates(self.points, "Grid.points", "point"), self.points)
        n = len(points)
        cells = _frozen(inputs.index_rows(self.cells, "Grid.cells", 3, n, "cell"), self.cells)
        m = len(cells)
        bfaces = _frozen(inputs.index_rows(self.bfaces, "Grid.bfaces", 2, n, "bface"), self.bfaces)
        k = len(bfaces)

        def column(value, length, default, name, noun):
            if value is None:
                return _frozen(np.full(length, default, dtype=np.int64), None)
            return _frozen(inputs.markers(value, length, f"Grid.{name}", noun), value)

        def table(value, length, name, noun):
            return _frozen(inputs.attributes(value, length, f"Grid.{name}", noun), value)

        set_(self, "points", points)
        set_(self, "cells", cells)
        set_(self, "bfaces", bfaces)
        set_(self, "cell_regions", column(self.cell_regions, m, 1, "cell_regions", "cell"))
        set_(self, "bface_regions", column(self.bface_regions, k, 1, "bface_regions", "bface"))
        set_(self, "point_markers", column(self.point_markers, n, 0, "point_markers", "point"))
        set_(self, "point_attributes", table(self.point_attributes, n, "point_attributes", "point"))
        set_(self, "cell_attributes", table(self.cell_attributes, m, "cell_attributes", "cell"))
        if self.second_order is not None:
            set_(self, "second_order", _checked_second_order(self.second_order, points, cells))

    @classmethod
    def _trusted(cls, points, cells, bfaces, cell_regions, bface_regions, point_markers, point_attributes,
                 cell_attributes, known_neighbors) -> "Grid":
        """A Grid from arrays the mesher has just made (right dtypes and shapes, indices in
        range, not shared with anyone): no copies and no checks, only made read-only.
        cell_regions None means 1 everywhere, cell_attributes None no columns."""
        m = len(cells)
        if cell_regions is None:
            cell_regions = np.empty(m, dtype=np.int64)
            cell_regions.fill(1)  # (np.ones is Python code around these two calls)
        if cell_attributes is None:
            cell_attributes = np.zeros((m, 0))
        grid = object.__new__(cls)
        values = dict(points=points, cells=cells, bfaces=bfaces, cell_regions=cell_regions,
                      bface_regions=bface_regions, point_markers=point_markers,
                      point_attributes=point_attributes, cell_attributes=cell_attributes)
        for arr in values.values():
            arr.setflags(write=False)
        # (frozen: fields go straight into the instance dict, as object.__setattr__ would)
        grid.__dict__.update(values, _known_neighbors=known_neighbors, second_order=None)
        return grid

    def _attach_second_order(self, mesh: SecondOrderMesh) -> None:
        """Set ``second_order`` on a Grid the mesher has just made (arrays made read-only)."""
        for arr in mesh:
            arr.setflags(write=False)
        self.__dict__["second_order"] = mesh

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_cells(self) -> int:
        return len(self.cells)

    @cached_property
    def neighbors(self) -> np.ndarray:
        """(m, 3) int64: entry j is the cell across the edge opposite vertex j, -1 on the boundary."""
        if self._known_neighbors is not None:
            nb = np.array(self._known_neighbors, dtype=np.int64)
        else:
            nb, _ = _topology.cell_neighbors(self.cells, self.n_points)
        nb.setflags(write=False)
        return nb

    @cached_property
    def _edge_table(self):
        edges, markers = edge_table(self.cells, self.neighbors, self.bfaces, self.bface_regions, self.n_points)
        edges.setflags(write=False)
        markers.setflags(write=False)
        return edges, markers

    @property
    def edges(self) -> np.ndarray:
        """(e, 2) int64: every edge of the cells once."""
        return self._edge_table[0]

    @property
    def edge_markers(self) -> np.ndarray:
        """(e,) int64 Triangle-style edge markers: a bface's region, 1 on other boundary edges, 0 inside."""
        return self._edge_table[1]

    @cached_property
    def cell_areas(self) -> np.ndarray:
        """(m,) float64 signed areas (positive for counterclockwise cells)."""
        area = signed_areas(self.points, self.cells)
        area.setflags(write=False)
        return area

    @cached_property
    def edge_lengths(self) -> np.ndarray:
        """(e,) float64 lengths of ``edges``."""
        d = self.points[self.edges[:, 1]] - self.points[self.edges[:, 0]]
        length = np.hypot(d[:, 0], d[:, 1])
        length.setflags(write=False)
        return length

    @classmethod
    def tensor(cls, x, y) -> "Grid":
        """Structured triangle grid of the rectangle spanned by increasing 1-D coordinates.

        x (nx,), y (ny,) strictly increasing floats, nx, ny >= 2. Point k = i + nx * j is
        (x[i], y[j]); each rectangle is cut by its diagonal from (x[i], y[j]) to
        (x[i+1], y[j+1]) into two counterclockwise cells. Boundary faces run
        counterclockwise with regions 1 = south, 2 = east, 3 = north, 4 = west (as numcxx
        SimpleGrid(x, y)); point markers carry the region of a boundary face they touch.

        Examples
        --------
        >>> grid = Grid.tensor([0.0, 0.5, 1.0], [0.0, 0.5, 1.0])
        >>> grid
        Grid(9 points, 8 cells, 8 bfaces, regions [1])
        >>> grid.cells[:2].tolist()
        [[0, 1, 4], [0, 4, 3]]
        >>> float(grid.cell_areas.sum())
        1.0
        >>> sorted(set(grid.bface_regions.tolist()))
        [1, 2, 3, 4]
        """
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        for name, c in (("x", x), ("y", y)):
            if c.ndim != 1 or len(c) < 2:
                raise InvalidInputError(f"Grid.tensor: {name} must be 1-D with at least 2 values")
            if not np.isfinite(c).all() or not (np.diff(c) > 0).all():
                raise InvalidInputError(f"Grid.tensor: {name} must be finite and strictly increasing")
        nx, ny = len(x), len(y)
        X, Y = np.meshgrid(x, y)
        points = np.column_stack([X.ravel(), Y.ravel()])
        i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1))
        p00 = (i + nx * j).ravel()
        p10, p01, p11 = p00 + 1, p00 + nx, p00 + nx + 1
        cells = np.empty((2 * len(p00), 3), dtype=np.int64)
        cells[0::2] = np.column_stack([p00, p10, p11])
        cells[1::2] = np.column_stack([p00, p11, p01])
        south = np.arange(nx - 1)
        east = (nx - 1) + nx * np.arange(ny - 1)
        north = (nx * ny - 1) - np.arange(nx - 1)
        west = nx * (ny - 1) - nx * np.arange(ny - 1)
        bfaces = np.concatenate([
            np.column_stack([south, south + 1]),
            np.column_stack([east, east + nx]),
            np.column_stack([north, north - 1]),
            np.column_stack([west, west - nx]),
        ])
        regions = np.repeat([1, 2, 3, 4], [nx - 1, ny - 1, nx - 1, ny - 1])
        markers = np.zeros(nx * ny, dtype=np.int64)
        markers[bfaces[:, 0]] = regions
        return cls(points=points, cells=cells, bfaces=bfaces, cell_regions=np.ones(len(cells), np.int64),
                   bface_regions=regions, point_markers=markers)

    def write(self, path, file_format: str | None = None, point_data: Mapping[str, Any] | None = None,
              cell_data: Mapping[str, Any] | None = None, **kwargs: Any) -> None:
        """Write the grid with meshio: VTU, Gmsh .msh, XDMF, ... (the ``io`` extra).

        Parameters
        ----------
        path : str or path-like
            The file; its extension names the format unless ``file_format`` does.
        file_format : str, optional
            A meshio format name (``.msh`` is Gmsh 4.1; ``"gmsh22"`` for 2.2).
        point_data, cell_data : mapping of str to array_like, optional
            Extra per-point and per-cell data (a solution, say).
        **kwargs
            ``binary`` for Gmsh; other formats' keywords go to ``meshio.write``.

        See :func:`delmesh.io.meshio_io.write` for the details.

        Examples
        --------
        >>> import os, tempfile
        >>> import meshio  # the io extra
        >>> grid = Grid.tensor([0.0, 1.0, 2.0], [0.0, 1.0])
        >>> path = os.path.join(tempfile.mkdtemp(), "mesh.vtu")
        >>> grid.write(path)
        >>> Grid.read(path)
        Grid(6 points, 4 cells, 6 bfaces, regions [1])
        """
        meshio_io.write(self, path, file_format, point_data, cell_data, **kwargs)

    @classmethod
    def read(cls, path, file_format: str | None = None, *, with_data: bool = False):
        """Read a triangle mesh with meshio (the ``io`` extra).

        Parameters
        ----------
        path : str or path-like
            The file.
        file_format : str, optional
            A meshio format name; by default from the extension.
        with_data : bool, default False
            Also return the file's point and cell data that the Grid does not hold.

        Returns
        -------
        Grid or tuple of (Grid, dict, dict)
            The grid (see :meth:`from_meshio`); with ``with_data`` also
            ``{name: (n,) or (n, c) array}`` of point data and ``{name: (m,) or (m, c)
            array}`` of cell data. See :func:`delmesh.io.meshio_io.read_fields`.
        """
        try:
            fields, point_data, cell_data = meshio_io.read_fields(path, file_format)
            grid = cls(**fields)
        except InvalidInputError as exc:  # a Grid's rule broken: say which file broke it
            if str(exc).startswith(f"{os.fspath(path)}: "):
                raise
            raise type(exc)(f"{os.fspath(path)}: {exc}") from exc
        return (grid, point_data, cell_data) if with_data else grid

    def to_meshio(self, point_data: Mapping[str, Any] | None = None, cell_data: Mapping[str, Any] | None = None,
                  *, gmsh: bool = False) -> "meshio.Mesh":
        """The ``meshio.Mesh`` of the grid (the ``io`` extra).

        Parameters
        ----------
        point_data : mapping of str to array_like, optional
            Extra per-point data, ``{name: (n,) or (n, c) array}``.
        cell_data : mapping of str to array_like, optional
            Extra per-cell data, ``{name: (m,) or (m, c) array}``.
        gmsh : bool, default False
            Regions as ``"gmsh:physical"`` / ``"gmsh:geometrical"`` (meshio's Gmsh 2.2
            writer) instead of ``"region"``.

        Returns
        -------
        meshio.Mesh
            points (n, 3) float64 (z = 0), a ``"triangle"`` block (m, 3) int64 and a
            ``"line"`` block (k, 2) int64 of the bfaces, regions as int64 cell data,
            markers and attributes as point and cell data.
            See :func:`delmesh.io.meshio_io.to_meshio`.

        Examples
        --------
        >>> import meshio  # the io extra
        >>> grid = Grid.tensor([0.0, 1.0], [0.0, 1.0])
        >>> mesh = grid.to_meshio(point_data={"u": [0.0, 1.0, 2.0, 3.0]})
        >>> [block.type for block in mesh.cells]
        ['triangle', 'line']
        >>> Grid.from_meshio(mesh).n_cells
        2
        """
        return meshio_io.to_meshio(self, point_data, cell_data, gmsh=gmsh)

    @classmethod
    def from_meshio(cls, mesh: "meshio.Mesh", *, with_data: bool = False):
        """The Grid of a ``meshio.Mesh`` with triangle cells (the ``io`` extra).

        Parameters
        ----------
        mesh : meshio.Mesh
            Points (n, 2) or (n, 3) with z = 0, triangle cells, optionally line cells
            (the bfaces) and regions as cell data ``"region"`` or ``"gmsh:physical"``.
        with_data : bool, default False
            Also return the mesh's point and cell data that the Grid does not hold.

        Returns
        -------
        Grid or tuple of (Grid, dict, dict)
            See :func:`delmesh.io.meshio_io.grid_fields` for the rules.
        """
        fields, point_data, cell_data = meshio_io.grid_fields(mesh)
        grid = cls(**fields)
        return (grid, point_data, cell_data) if with_data else grid

    def to_skfem(self, subdomains: Mapping[int, str] | None = None, boundaries: Mapping[int, str] | None = None,
                 *, sort_t: bool = True) -> "skfem.MeshTri":
        """The scikit-fem ``MeshTri`` of the grid (the ``fem`` extra).

        Parameters
        ----------
        subdomains : mapping of int to str, optional
            Names of cell regions; others are called ``"region<r>"``.
        boundaries : mapping of int to str, optional
            Names of bface regions; others are called ``"region<r>"``.
        sort_t : bool, default True
            scikit-fem's sorting of each element's vertices; False keeps the cells as
            they are.

        Returns
        -------
        skfem.MeshTri
            p (2, n) float64, t (3, m) int32, one named subdomain per cell region and one
            named boundary per bface region. See :func:`delmesh.io.skfem_io.to_skfem`.

        Examples
        --------
        >>> import skfem  # the fem extra
        >>> grid = Grid.tensor([0.0, 1.0, 2.0], [0.0, 1.0])
        >>> mesh = grid.to_skfem({1: "inside"}, {1: "south"})
        >>> sorted(mesh.boundaries)
        ['region2', 'region3', 'region4', 'south']
        >>> Grid.from_skfem(mesh, {"inside": 1}, {"south": 1}).n_cells
        4
        """
        return skfem_io.to_skfem(self, subdomains, boundaries, sort_t=sort_t)

    @classmethod
    def from_skfem(cls, mesh: "skfem.MeshTri", subdomains: Mapping[str, int] | None = None,
                   boundaries: Mapping[str, int] | None = None, *, default_region: int = 1) -> "Grid":
        """The Grid of a scikit-fem triangle mesh (the ``fem`` extra).

        Parameters
        ----------
        mesh : skfem.MeshTri
            The mesh, with or without named subdomains and boundaries.
        subdomains : mapping of str to int, optional
            Region numbers of subdomain names other than ``"region<r>"``.
        boundaries : mapping of str to int, optional
            Region numbers of boundary names other than ``"region<r>"``.
        default_region : int, default 1
            The region of cells in no named subdomain.

        Returns
        -------
        Grid
            Cells counterclockwise, regions from the subdomains, bfaces from the named
            boundaries (all boundary facets, region 1, if none are named).
            See :func:`delmesh.io.skfem_io.grid_fields`.
        """
        return cls(**skfem_io.grid_fields(mesh, subdomains, boundaries, default_region=default_region))

    def __repr__(self) -> str:
        return (
            f"Grid({self.n_points} points, {self.n_cells} cells, {len(self.bfaces)} bfaces, "
            f"regions {sorted(set(self.cell_regions.tolist()))[:8]})"
        )


inputs.register_grid_class(Grid)


def _checked_second_order(value, points: np.ndarray, cells: np.ndarray):
    """A caller's ``Grid.second_order`` as a SecondOrderMesh of read-only copies, checked
    against the Grid's corner points and cells."""
    try:
        p2, c6, markers, attrs = value
    except (TypeError, ValueError):
        raise InvalidInputError("Grid.second_order: expected a SecondOrderMesh "
                                "(points, cells, point_markers, point_attributes)") from None
    given = (p2, c6, markers, attrs)
    p2 = inputs.coordinates(p2, "Grid.second_order.points", "node")
    n, n2 = len(points), len(p2)
    c6 = inputs.index_rows(c6, "Grid.second_order.cells", 6, n2, "cell", "node")
    if n2 < n or not np.array_equal(p2[:n], points):
        raise InvalidInputError("Grid.second_order.points must start with the Grid's points")
    if len(c6) != len(cells) or not np.array_equal(c6[:, :3], cells):
        raise InvalidInputError("Grid.second_order.cells must start with the Grid's cells (columns 0-2)")
    markers = inputs.markers(markers, n2, "Grid.second_order.point_markers", "node")
    attrs = inputs.attributes(attrs, n2, "Grid.second_order.point_attributes", "node")
    return SecondOrderMesh(*(_frozen(arr, value) for arr, value in zip((p2, c6, markers, attrs), given)))


def edge_table(cells: np.ndarray, neighbors: np.ndarray, bfaces: np.ndarray, bface_regions: np.ndarray,
               n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Every edge of the (m, 3) int64 cells once, (e, 2) int64, with Triangle-style markers
    (e,) int64: the region of the bface on it, else 1 on the boundary, 0 inside.
    neighbors (m, 3) int64 (-1: boundary); bfaces (k, 2) int64 with regions (k,) int64."""
    edges, boundary = _topology.edges_from_neighbors(cells, neighbors)
    markers = boundary.astype(np.int64)
    if len(bfaces):
        n = n_points
        key_b = np.minimum(bfaces[:, 0], bfaces[:, 1]) * n + np.maximum(bfaces[:, 0], bfaces[:, 1])
        key_e = np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])
        order = np.argsort(key_b)
        pos = np.searchsorted(key_b[order], key_e)
        pos = np.minimum(pos, len(order) - 1)
        hit = key_b[order][pos] == key_e
        markers[hit] = bface_regions[order][pos[hit]]
    return edges, markers


def signed_areas(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """(m,) float64 signed areas of the (m, 3) int64 cells of (n, 2) float64 points
    (positive for counterclockwise cells)."""
    a, b, c = points[cells[:, 0]], points[cells[:, 1]], points[cells[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
