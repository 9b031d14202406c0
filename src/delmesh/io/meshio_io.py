"""Grids to and from the files of other tools, through meshio (the ``io`` extra:
``pip install delmesh[io]``).

The mapping, both ways:

=========================  ===================================================
delmesh Grid               meshio Mesh
=========================  ===================================================
points (n, 2)              points (n, 3), z = 0
cells (m, 3)               a ``"triangle"`` cell block
bfaces (k, 2)              a ``"line"`` cell block (left out when k = 0)
cell_regions,              cell data ``"region"`` (one array per block); in Gmsh
bface_regions              files the physical groups (``"gmsh:physical"``)
point_markers              point data ``"marker"``
point_attributes[:, j]     point data ``"attribute_<j>"``
cell_attributes[:, j]      cell data ``"cell_attribute_<j>"`` (0 on the lines;
                           not in Gmsh 2.2 files)
=========================  ===================================================

Further point data (a solution, say) and cell data (per triangle; the line rows get
NaN, or 0 for integer data) travel beside the grid's own: ``to_meshio`` and ``write``
take them, ``Grid.from_meshio`` and ``Grid.read`` give them back with ``with_data=True``.

Formats: VTU / VTK for ParaView, Gmsh ``.msh``, XDMF (``.xdmf``; meshio needs h5py for
it, even for inline XML data), and anything else meshio writes, with the ``"region"``
cell data. Round trips through VTU, VTK, Gmsh 4.1 (ASCII and binary) and XDMF preserve
points, cells, bfaces (in order and direction), regions, markers, point attributes,
cell attributes and the extra point and cell data exactly; Gmsh 2.2 files hold no cell
data but the regions.

**Gmsh.** ``.msh`` means Gmsh 4.1, Gmsh's current format (``file_format="gmsh22"``:
2.2, for older readers; ``binary=False``: ASCII; binary is the default). The 4.1 file
is written here, not by meshio (meshio 5.3's 4.1 writer wants Gmsh's own classification
of the nodes on geometric entities, and puts each entity's elements in one block, which
reorders the cells), and read by meshio. Its layout:

- a surface entity per cell region and a curve entity per bface region (tags 1, 2, ...
  in order of first appearance), each in the physical group numbered by the region,
  with its bounding box and no bounding entities;
- one node block, all nodes in order (classified on the first surface);
- the line elements (bfaces) and then the triangles, in order, element tags 1, 2, ...,
  one element block per run of consecutive faces or cells of one region, so the order
  is kept;
- ``$NodeData`` / ``$ElementData`` for markers, attributes and extra data (Gmsh allows
  1, 3 or 9 components; the values are doubles, so integer data come back as floats,
  and the line elements get NaN in element data).

Gmsh itself (4.15, through its Python API) reads these files with their physical
groups, nodes, elements and data views. Its physical groups are meant to be positive
numbers: Gmsh takes a negative region -r as group r (meshio keeps -r).

Writing Gmsh 2.2 goes through meshio. Two limits of meshio 5.3 remain there: it cannot
read Gmsh 2.2 element data back (the data are split at wrong offsets), so no per-cell
data other than the regions go into those files (``write`` refuses ``cell_data``); and
with numpy 2 its ASCII data writer prints numbers as ``np.float64(...)``, which ``write``
avoids by handing it Python floats.

Reading a mesh some other tool wrote: triangle blocks (and the corners of 6-node
triangles) become cells, line blocks bfaces, vertex blocks are ignored, other cell
types are an error. Regions come from ``"region"``, else ``"gmsh:physical"``, else
``"medit:ref"`` cell data, else they are 1. Clockwise triangles are turned
counterclockwise. A mesh without line cells gets its boundary edges (edges of one
triangle) as bfaces, region 1, running counterclockwise around the domain.

The restricted Voronoi cells (the finite volume control volumes,
:func:`delmesh.restricted_voronoi`) go into a file of their own, as ``"polygon"`` cells
with their areas as cell data: :func:`write_voronoi_cells`.

This module knows a Grid by its fields only (``inputs.grid``): :mod:`delmesh.grid`
imports it, so it never imports the Grid class. Writing takes a Grid; reading returns
the Grid's fields (:func:`grid_fields`, :func:`read_fields`), which
:meth:`Grid.from_meshio <delmesh.Grid.from_meshio>` and :meth:`Grid.read
<delmesh.Grid.read>` make a Grid of.

meshio is imported when a function here is called (a lazy import of an optional
package), never at ``import delmesh``.
"""
from __future__ import annotations

import contextlib
import io
import os
import warnings
from typing import TYPE_CHECKING, Any, BinaryIO, Mapping

import numpy as np

from .. import inputs
from ..errors import InvalidInputError
from ..voronoi_cells import restricted_voronoi

if TYPE_CHECKING:  # pragma: no cover
    import meshio

    from ..grid import Grid

__all__ = ["write", "read_fields", "to_meshio", "grid_fields", "voronoi_cells_to_meshio", "write_voronoi_cells"]

_INSTALL_HINT = "pip install delmesh[io]  (or: pip install meshio)"

#: Cell data keys that hold regions, in the order ``grid_fields`` looks for them.
REGION_KEYS = ("region", "gmsh:physical", "medit:ref")

#: file_format names of Gmsh 4.1, written by this module.
GMSH41_FORMATS = ("gmsh", "gmsh4", "gmsh41")
#: file_format names of Gmsh 2.2, written by meshio.
GMSH22_FORMATS = ("gmsh22",)


def _meshio():
    try:
        import meshio
    except ImportError as exc:
        raise ImportError(
            f"delmesh.io.meshio_io needs meshio, which is not installed; install the 'io' extra: {_INSTALL_HINT}"
        ) from exc
    return meshio


def _file_format(path: str, file_format: str | None) -> str | None:
    """The format name to use: ``.msh`` means Gmsh 4.1; else as given or None (meshio
    decides by the extension)."""
    if file_format is None and path.lower().endswith(".msh"):
        return "gmsh41"
    if file_format == "gmsh40":
        raise InvalidInputError(
            "file_format='gmsh40': delmesh writes Gmsh files in format 4.1 (file_format='gmsh41', "
            "the default for .msh) or 2.2 (file_format='gmsh22'), which Gmsh reads"
        )
    return file_format


def _is_xdmf(path: str, file_format: str | None) -> bool:
    return file_format == "xdmf" or (file_format is None and path.lower().endswith((".xdmf", ".xmf")))


def _grid_data(grid: "Grid", point_data: Mapping[str, Any] | None, cell_data: Mapping[str, Any] | None,
               *, cell_attributes: bool = True, taken: tuple[str, ...] = ("region",)):
    """The point data {name: (n,) or (n, c)} and per-triangle cell data {name: (m,) or
    (m, c)} that go into a file: the grid's own (markers, attributes) and the extra
    ones, checked for their number of rows and for names already taken."""
    n, m = grid.n_points, grid.n_cells
    pdata: dict[str, np.ndarray] = {"marker": np.array(grid.point_markers)}
    for j in range(grid.point_attributes.shape[1]):
        pdata[f"attribute_{j}"] = np.array(grid.point_attributes[:, j])
    cdata: dict[str, np.ndarray] = {}
    if cell_attributes:
        for j in range(grid.cell_attributes.shape[1]):
            cdata[f"cell_attribute_{j}"] = np.array(grid.cell_attributes[:, j])
    for name, value in (point_data or {}).items():
        if name in pdata or name == "gmsh:dim_tags":
            raise InvalidInputError(f"write: point_data name {name!r} is taken by the grid's own data")
        arr = np.asarray(value)
        if arr.ndim not in (1, 2) or len(arr) != n:
            raise InvalidInputError(f"write: point_data[{name!r}] must have {n} rows (one per point), got shape {arr.shape}")
        pdata[name] = arr
    for name, value in (cell_data or {}).items():
        if name in cdata or name in taken or name in REGION_KEYS or name == "gmsh:geometrical":
            raise InvalidInputError(f"write: cell_data name {name!r} is taken by the grid's own data")
        arr = np.asarray(value)
        if arr.ndim not in (1, 2) or len(arr) != m:
            raise InvalidInputError(f"write: cell_data[{name!r}] must have {m} rows (one per cell), got shape {arr.shape}")
        cdata[name] = arr
    return pdata, cdata


def _line_fill(arr: np.ndarray, k: int) -> np.ndarray:
    """k rows for the line cells beside per-triangle data ``arr``: NaN, or 0 for
    non-float data."""
    fill = np.nan if np.issubdtype(arr.dtype, np.floating) else 0
    return np.full((k,) + arr.shape[1:], fill, dtype=arr.dtype)


def to_meshio(grid: "Grid", point_data: Mapping[str, Any] | None = None,
              cell_data: Mapping[str, Any] | None = None, *, gmsh: bool = False) -> "meshio.Mesh":
    """The ``meshio.Mesh`` of ``grid`` (see the module docstring for the mapping).

    Parameters
    ----------
    grid : Grid
        The grid.
    point_data : mapping of str to array_like, optional
        Extra per-point data, ``{name: (n,) or (n, c) array}``, beside ``"marker"`` and
        ``"attribute_<j>"``.
    cell_data : mapping of str to array_like, optional
        Extra per-triangle data, ``{name: (m,) or (m, c) array}``; the line block gets
        NaN rows (0 for integer data).
    gmsh : bool, default False
        Lay the mesh out for meshio's Gmsh 2.2 writer: the regions as
        ``"gmsh:physical"`` and ``"gmsh:geometrical"`` instead of ``"region"``, no cell
        attributes and no ``cell_data`` (meshio cannot read Gmsh 2.2 element data back).
        Gmsh 4.1 files are written by :func:`write`.

    Returns
    -------
    meshio.Mesh
        ``points`` (n, 3) float64 with z = 0; cells ``[("triangle", (m, 3) int64),
        ("line", (k, 2) int64)]`` (no line block when k = 0); cell data ``"region"``
        ``[(m,) int64, (k,) int64]`` and ``"cell_attribute_<j>"``; point data
        ``"marker"`` (n,) int64 and ``"attribute_<j>"`` (n,) float64.

    Raises
    ------
    InvalidInputError
        Not a Grid, data of the wrong length, a data name taken by the grid's own data,
        or cell data with ``gmsh=True``.
    ImportError
        meshio is not installed.
    """
    meshio = _meshio()
    inputs.grid(grid, "write")
    if gmsh and cell_data:
        raise InvalidInputError(
            "write: Gmsh 2.2 files hold no cell_data here: meshio 5.3 cannot read Gmsh 2.2 element data "
            "back (it splits it at the wrong places); write cell data to Gmsh 4.1 (.msh), VTU or XDMF instead"
        )
    pdata, extra = _grid_data(grid, point_data, cell_data, cell_attributes=not gmsh)
    k = len(grid.bfaces)
    points = np.zeros((grid.n_points, 3), dtype=np.float64)
    points[:, :2] = grid.points
    blocks = [("triangle", np.array(grid.cells, dtype=np.int64))]
    if k:
        blocks.append(("line", np.array(grid.bfaces, dtype=np.int64)))

    def per_block(on_cells, on_lines):
        return [on_cells, on_lines] if k else [on_cells]

    cdata: dict[str, list] = {}
    regions = per_block(np.array(grid.cell_regions), np.array(grid.bface_regions))
    if gmsh:
        cdata["gmsh:physical"] = regions
        cdata["gmsh:geometrical"] = [r.copy() for r in regions]
    else:
        cdata["region"] = regions
    for name, arr in extra.items():
        cdata[name] = per_block(arr, _line_fill(arr, k))
    return meshio.Mesh(points, blocks, point_data=pdata, cell_data=cdata)


def write(grid: "Grid", path: str | os.PathLike, file_format: str | None = None,
          point_data: Mapping[str, Any] | None = None, cell_data: Mapping[str, Any] | None = None,
          **kwargs: Any) -> None:
    """Write ``grid`` to ``path``: Gmsh 4.1 here, every other format through meshio.

    Parameters
    ----------
    grid : Grid
        The grid.
    path : str or path-like
        The file to write.
    file_format : str, optional
        A meshio format name; by default from the extension: ``.vtu``, ``.vtk``,
        ``.msh`` (Gmsh 4.1; ``"gmsh22"`` for 2.2), ``.xdmf``, ...
    point_data : mapping of str to array_like, optional
        Extra per-point data, ``{name: (n,) or (n, c) array}`` (a solution, say),
        written beside the grid's own.
    cell_data : mapping of str to array_like, optional
        Extra per-triangle data, ``{name: (m,) or (m, c) array}``; not for Gmsh 2.2.
    **kwargs
        For Gmsh (4.1 and 2.2): ``binary`` (default True; False writes ASCII). For
        other formats: passed to ``meshio.write``.

    Raises
    ------
    InvalidInputError
        Bad data (see :func:`to_meshio`), a format meshio does not know or cannot
        write, Gmsh data with other than 1, 3 or 9 components, or an unknown keyword
        for Gmsh 4.1.
    ImportError
        meshio (or, for XDMF, h5py) is not installed.
    """
    path = os.fspath(path)
    file_format = _file_format(path, file_format)
    if file_format in GMSH41_FORMATS:
        binary = kwargs.pop("binary", True)
        if kwargs:
            raise InvalidInputError(f"write: Gmsh 4.1 takes only the keyword binary, not {sorted(kwargs)}")
        inputs.grid(grid, "write")
        pdata, cdata = _grid_data(grid, point_data, cell_data)
        _write_gmsh41(path, grid, pdata, cdata, binary=bool(binary))
        return
    meshio = _meshio()
    gmsh = file_format in GMSH22_FORMATS
    mesh = to_meshio(grid, point_data, cell_data, gmsh=gmsh)
    if gmsh and not kwargs.get("binary", True):
        # meshio formats ASCII data with repr(): numpy 2 scalars print as np.float64(x);
        # Python floats in object arrays print as numbers.
        mesh.point_data = {key: np.array(np.asarray(v, dtype=np.float64).tolist(), dtype=object)
                           for key, v in mesh.point_data.items()}
    _meshio_write(meshio, path, mesh, file_format, kwargs, "write")


def _meshio_write(meshio, path: str, mesh, file_format: str | None, kwargs: dict, caller: str) -> None:
    """meshio.write, with its printed complaints and exits turned into InvalidInputError
    and its printed warnings ("Discarding line cells") into Python warnings."""
    said = io.StringIO()
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            meshio.write(path, mesh, file_format=file_format, **kwargs)
    except ImportError as exc:
        if _is_xdmf(path, file_format):
            raise ImportError(f"writing XDMF with meshio needs h5py, which is not installed: pip install h5py ({exc})") from exc
        raise
    except meshio.ReadError as exc:  # what meshio raises for an extension it does not know
        raise InvalidInputError(f"{path}: {exc} Name the format: {caller}(..., file_format='vtu')") from None
    except (meshio.WriteError, SystemExit) as exc:
        details = " ".join(said.getvalue().split()) or str(exc)
        raise InvalidInputError(f"{path}: meshio cannot write this file ({details})") from None
    message = " ".join(said.getvalue().split())
    if message:
        warnings.warn(f"meshio, writing {path}: {message}", stacklevel=3)


# ---------------------------------------------------------------------------
# Gmsh 4.1
# ---------------------------------------------------------------------------

_GMSH_LINE, _GMSH_TRIANGLE = 1, 2  # Gmsh element types
_SIZE_T = np.dtype(np.uint64)  # written as data-size 8
_INT = np.dtype(np.int32)
_DOUBLE = np.dtype(np.float64)


def _runs(values: np.ndarray) -> list[tuple[int, int]]:
    """[(start, stop)] of the maximal runs of equal consecutive values."""
    if not len(values):
        return []
    cuts = np.nonzero(values[1:] != values[:-1])[0] + 1
    bounds = np.concatenate([[0], cuts, [len(values)]])
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def _entities(regions: np.ndarray) -> dict[int, int]:
    """{region: entity tag 1, 2, ...} in order of first appearance."""
    _, first = np.unique(regions, return_index=True)
    return {int(r): i + 1 for i, r in enumerate(regions[np.sort(first)])}


def _components(name: str, arr: np.ndarray, kind: str) -> np.ndarray:
    values = np.asarray(arr, dtype=np.float64)
    values = values.reshape(len(values), -1)
    if values.shape[1] not in (1, 3, 9):
        raise InvalidInputError(
            f"write: Gmsh {kind} fields have 1, 3 or 9 components; {name!r} has {values.shape[1]} "
            "(pad a 2-D vector with a zero column)"
        )
    return values


class _Out:
    """ASCII or binary pieces of a Gmsh 4.1 file."""

    def __init__(self, fh: BinaryIO, binary: bool):
        self.fh, self.binary = fh, binary

    def text(self, line: str) -> None:
        self.fh.write(line.encode())

    def ints(self, dtype: np.dtype, values) -> None:
        """A row of integers: binary values of dtype, or one ASCII line."""
        values = np.asarray(values, dtype=np.int64).reshape(-1)
        if self.binary:
            self.fh.write(values.astype(dtype).tobytes())
        else:
            self.text(" ".join(str(v) for v in values.tolist()) + "\n")

    def table(self, columns: list[tuple[np.dtype, np.ndarray]]) -> None:
        """Rows made of the given columns (2-D arrays, one row each): binary records, or
        ASCII lines (integers as integers, doubles to 17 significant digits)."""
        rows = len(columns[0][1])
        if self.binary:
            record = np.dtype([(f"f{i}", dtype, (arr.shape[1],)) for i, (dtype, arr) in enumerate(columns)])
            out = np.empty(rows, dtype=record)
            for i, (dtype, arr) in enumerate(columns):
                out[f"f{i}"] = arr
            self.fh.write(out.tobytes())
            return
        parts = []
        for dtype, arr in columns:
            if dtype == _DOUBLE:
                parts.append(np.char.mod("%.17g", np.asarray(arr, dtype=np.float64)))
            else:
                parts.append(np.asarray(arr, dtype=np.int64).astype(str))
        lines = np.concatenate(parts, axis=1) if parts else np.zeros((rows, 0), dtype=str)
        self.text("".join(" ".join(row) + "\n" for row in lines.tolist()))

    def end(self, section: str) -> None:
        self.text(("\n" if self.binary else "") + f"$End{section}\n")


def _write_gmsh41(path: str, grid: "Grid", pdata: Mapping[str, np.ndarray], cdata: Mapping[str, np.ndarray],
                  *, binary: bool) -> None:
    """Write ``grid`` as a Gmsh 4.1 file (layout in the module docstring)."""
    n, m, k = grid.n_points, grid.n_cells, len(grid.bfaces)
    points = np.zeros((n, 3), dtype=np.float64)
    points[:, :2] = grid.points
    cell_regions, face_regions = np.asarray(grid.cell_regions), np.asarray(grid.bface_regions)
    surfaces, curves = _entities(cell_regions), _entities(face_regions)
    if not surfaces:  # nodes need an entity: an empty surface, in no physical group
        surfaces_out = [(1, None, np.zeros(0, dtype=np.int64))]
    else:
        surfaces_out = [(tag, r, np.unique(grid.cells[cell_regions == r])) for r, tag in surfaces.items()]
    curves_out = [(tag, r, np.unique(grid.bfaces[face_regions == r])) for r, tag in curves.items()]
    point_fields = [(name, _components(name, arr, "node data")) for name, arr in pdata.items()]
    cell_fields = [(name, _components(name, arr, "element data")) for name, arr in cdata.items()]

    tmp = f"{path}.part{os.getpid()}"
    try:
        with open(tmp, "wb") as fh:
            out = _Out(fh, binary)
            out.text(f"$MeshFormat\n4.1 {1 if binary else 0} {_SIZE_T.itemsize}\n")
            if binary:
                fh.write(np.array([1], dtype=_INT).tobytes())
                out.text("\n")
            out.text("$EndMeshFormat\n")

            out.text("$Entities\n")
            out.ints(_SIZE_T, [0, len(curves_out), len(surfaces_out), 0])
            for tag, region, nodes in curves_out + surfaces_out:
                box = np.zeros(6)
                if len(nodes):
                    box = np.concatenate([points[nodes].min(axis=0), points[nodes].max(axis=0)])
                physical = [] if region is None else [region]
                if binary:
                    out.ints(_INT, [tag])
                    fh.write(box.astype(_DOUBLE).tobytes())
                    out.ints(_SIZE_T, [len(physical)])
                    out.ints(_INT, physical)
                    out.ints(_SIZE_T, [0])  # no bounding entities
                else:
                    out.text(f"{tag} " + " ".join("%.17g" % v for v in box.tolist()) + " "
                             + " ".join(str(v) for v in [len(physical)] + physical + [0]) + "\n")
            out.end("Entities")

            out.text("$Nodes\n")
            out.ints(_SIZE_T, [1, n, min(n, 1), n])
            out.ints(_INT, [2, surfaces_out[0][0], 0])
            out.ints(_SIZE_T, [n])
            tags = np.arange(1, n + 1, dtype=np.int64)[:, None]
            if binary:
                fh.write(tags.astype(_SIZE_T).tobytes())
                fh.write(points.astype(_DOUBLE).tobytes())
            else:
                out.table([(_SIZE_T, tags)])
                out.table([(_DOUBLE, points)])
            out.end("Nodes")

            line_runs = [(a, b, curves[int(face_regions[a])]) for a, b in _runs(face_regions)]
            cell_runs = [(a, b, surfaces[int(cell_regions[a])]) for a, b in _runs(cell_regions)]
            out.text("$Elements\n")
            out.ints(_SIZE_T, [len(line_runs) + len(cell_runs), k + m, min(k + m, 1), k + m])
            for dim, etype, runs, first_tag, conn in ((1, _GMSH_LINE, line_runs, 1, grid.bfaces),
                                                      (2, _GMSH_TRIANGLE, cell_runs, k + 1, grid.cells)):
                for a, b, entity in runs:
                    out.ints(_INT, [dim, entity, etype])
                    out.ints(_SIZE_T, [b - a])
                    element_tags = np.arange(first_tag + a, first_tag + b, dtype=np.int64)[:, None]
                    rows = np.concatenate([element_tags, np.asarray(conn[a:b], dtype=np.int64) + 1], axis=1)
                    out.table([(_SIZE_T, rows)])
            out.end("Elements")

            for section, fields, pad in (("NodeData", point_fields, 0), ("ElementData", cell_fields, k)):
                for name, values in fields:
                    if pad:  # the line elements come first: NaN there
                        values = np.concatenate([np.full((pad, values.shape[1]), np.nan), values])
                    out.text(f'${section}\n1\n"{name}"\n1\n0.0\n3\n0\n{values.shape[1]}\n{len(values)}\n')
                    index = np.arange(1, len(values) + 1, dtype=np.int64)[:, None]
                    out.table([(_INT, index), (_DOUBLE, values)])
                    out.end(section)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


# ---------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------


def grid_fields(mesh: "meshio.Mesh", name: str = "<mesh>") -> tuple[dict, dict, dict]:
    """The Grid of a ``meshio.Mesh`` as the Grid's fields (see the module docstring for
    the rules); :meth:`Grid.from_meshio <delmesh.Grid.from_meshio>` makes the Grid.

    Parameters
    ----------
    mesh : meshio.Mesh
        Points (n, 2) or (n, 3) with z = 0; triangle cells (``"triangle"``, or the
        corners of ``"triangle6"`` / ``"triangle7"``), optionally line cells and vertex
        cells (ignored); regions as cell data ``"region"``, ``"gmsh:physical"`` or
        ``"medit:ref"``; point data ``"marker"``, ``"attribute_<j>"``; cell data
        ``"cell_attribute_<j>"``.
    name : str, default "<mesh>"
        What error messages about the mesh's cell types call it (``read_fields`` passes
        the file name).

    Returns
    -------
    fields : dict
        The keyword arguments of :class:`~delmesh.Grid`: points (n, 2) float64, cells
        (m, 3) int64 counterclockwise, bfaces (k, 2) int64 from the line cells (else the
        boundary edges), regions (m,) and (k,) int64, markers and attributes.
    point_data : dict
        ``{name: (n,) or (n, c) array}``: the point data the Grid does not hold.
    cell_data : dict
        ``{name: (m,) or (m, c) array}``: the cell data the Grid does not hold, rows of
        the triangles only, native byte order.

    Raises
    ------
    InvalidInputError
        A mesh that is not planar, has no triangles or has cells of another type, and
        what :class:`~delmesh.Grid` rejects (non-finite coordinates, cells that refer to
        points that do not exist, regions or markers that are not integers), with the
        Grid's messages.
    """
    points = inputs.planar_points(mesh.points, "Grid.points", "point")
    n = len(points)

    region_key = next((key for key in REGION_KEYS if key in mesh.cell_data), None)
    tri_blocks, line_blocks = [], []
    for b, block in enumerate(mesh.cells):
        kind, data = block.type, np.asarray(block.data)
        if kind in ("triangle", "triangle6", "triangle7"):
            tri_blocks.append((b, data[:, :3]))
        elif kind in ("line", "line3"):
            line_blocks.append((b, data[:, :2]))
        elif kind == "vertex":
            continue
        else:
            raise InvalidInputError(f"{name}: cells of type {kind!r}; a delmesh Grid holds triangles (and lines) only")
    if not tri_blocks:
        raise InvalidInputError(f"{name}: no triangle cells")

    def gather(blocks, width):
        if not blocks:
            return np.zeros((0, width), dtype=np.int64)
        return np.concatenate([np.asarray(d).reshape(-1, width) for _, d in blocks])

    def data_of(blocks, key):
        return np.concatenate([np.asarray(mesh.cell_data[key][b]).reshape(len(d), -1) for b, d in blocks])

    # (the Grid's own rules, checked here already: the orientation below needs them)
    cells = inputs.index_rows(gather(tri_blocks, 3), "Grid.cells", 3, n, "cell")
    bfaces = inputs.index_rows(gather(line_blocks, 2), "Grid.bfaces", 2, n, "bface")
    m, k = len(cells), len(bfaces)
    cell_regions = bface_regions = None
    if region_key:
        cell_regions = inputs.markers(data_of(tri_blocks, region_key)[:, 0], m, "Grid.cell_regions", "cell")
        if line_blocks:
            bface_regions = inputs.markers(data_of(line_blocks, region_key)[:, 0], k, "Grid.bface_regions", "bface")

    # Counterclockwise cells.
    p = points
    a, b_, c = p[cells[:, 0]], p[cells[:, 1]], p[cells[:, 2]]
    cw = (b_[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b_[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) < 0
    if cw.any():
        cells[cw] = cells[cw][:, [0, 2, 1]]

    if not line_blocks:
        bfaces = _boundary_edges(cells, n)
        bface_regions = None

    markers = None
    pdata = dict(mesh.point_data)
    if "marker" in pdata:
        markers = np.asarray(pdata.pop("marker"))
        markers = markers.reshape(len(markers), -1)[:, 0] if markers.ndim == 2 else markers
    attr_names = sorted((key for key in pdata if key.startswith("attribute_") and key[10:].isdigit()), key=lambda s: int(s[10:]))
    attr_names = [key for i, key in enumerate(attr_names) if key == f"attribute_{i}"]
    point_attributes = np.column_stack([np.asarray(pdata.pop(key)).reshape(n) for key in attr_names]) if attr_names else None
    cnames = [key for key in mesh.cell_data if key.startswith("cell_attribute_") and key[15:].isdigit()]
    cnames = sorted(cnames, key=lambda s: int(s[15:]))
    cnames = [key for i, key in enumerate(cnames) if key == f"cell_attribute_{i}"]
    cell_attributes = np.column_stack([data_of(tri_blocks, key)[:, 0] for key in cnames]) if cnames else None

    fields = dict(points=points, cells=cells, bfaces=bfaces, cell_regions=cell_regions, bface_regions=bface_regions,
                  point_markers=markers, point_attributes=point_attributes, cell_attributes=cell_attributes)
    skip = set(REGION_KEYS) | {"gmsh:geometrical"} | set(cnames)
    cdata = {key: data_of(tri_blocks, key).reshape((len(cells),) + np.shape(mesh.cell_data[key][tri_blocks[0][0]])[1:])
             for key in mesh.cell_data if key not in skip}
    pdata.pop("gmsh:dim_tags", None)
    return fields, {key: _native(v) for key, v in pdata.items()}, {key: _native(v) for key, v in cdata.items()}


def _native(values) -> np.ndarray:
    arr = np.asarray(values)
    return arr.astype(arr.dtype.newbyteorder("=")) if arr.dtype.byteorder not in ("=", "|") else arr


def _boundary_edges(cells: np.ndarray, n: int) -> np.ndarray:
    """(k, 2) edges of exactly one cell, oriented as in their (counterclockwise) cell."""
    if not len(cells):
        return np.zeros((0, 2), dtype=np.int64)
    directed = np.concatenate([cells[:, [0, 1]], cells[:, [1, 2]], cells[:, [2, 0]]])
    key = np.minimum(directed[:, 0], directed[:, 1]) * n + np.maximum(directed[:, 0], directed[:, 1])
    _, first, counts = np.unique(key, return_index=True, return_counts=True)
    once = np.sort(first[counts == 1])  # in the order the cells list them
    return directed[once]


def read_fields(path: str | os.PathLike, file_format: str | None = None) -> tuple[dict, dict, dict]:
    """Read a triangle mesh with meshio, as a Grid's fields (see the module docstring);
    :meth:`Grid.read <delmesh.Grid.read>` makes the Grid.

    Parameters
    ----------
    path : str or path-like
        The file.
    file_format : str, optional
        A meshio format name; by default from the extension (``.msh`` is Gmsh, any
        version).

    Returns
    -------
    tuple of (dict, dict, dict)
        As :func:`grid_fields`: the Grid's fields and the file's other point and cell
        data (a solution, say).

    Raises
    ------
    FileNotFoundError
        No such file.
    InvalidInputError
        meshio cannot read the file, or its mesh is no triangle mesh (see
        :func:`grid_fields`).
    ImportError
        meshio (or, for XDMF, h5py) is not installed.
    """
    meshio = _meshio()
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such file")
    if file_format is None and path.lower().endswith(".msh"):
        file_format = "gmsh"  # not ANSYS first (meshio would print its complaint)
    # meshio prints its complaints and then calls sys.exit(1) on a file it cannot read:
    # its output is caught here and becomes the message of an InvalidInputError.
    said = io.StringIO()
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            mesh = meshio.read(path, file_format=file_format)
    except ImportError as exc:
        if _is_xdmf(path, file_format):
            raise ImportError(f"reading XDMF with meshio needs h5py, which is not installed: pip install h5py ({exc})") from exc
        raise
    except (meshio.ReadError, SystemExit, ValueError, KeyError, IndexError, EOFError) as exc:
        details = " ".join(" ".join(said.getvalue().split()).replace(path, "").split()) or str(exc) or type(exc).__name__
        raise InvalidInputError(f"{path}: meshio cannot read this file ({details})") from None
    return grid_fields(mesh, path)


# ---------------------------------------------------------------------------
# restricted Voronoi cells
# ---------------------------------------------------------------------------

def voronoi_cells_to_meshio(grid: "Grid") -> "meshio.Mesh":
    """The restricted Voronoi cells of ``grid`` as a ``meshio.Mesh`` of polygons.

    Parameters
    ----------
    grid : Grid
        The grid (see :func:`delmesh.restricted_voronoi`).

    Returns
    -------
    meshio.Mesh
        ``points`` (q, 3) float64 (z = 0): the polygons' vertices, each distinct
        coordinate pair once. One ``"polygon"`` cell block per polygon size, in
        increasing size, each listing its polygons in the order of the grid points
        (counterclockwise, as :class:`~delmesh.voronoi_cells.RestrictedVoronoi`);
        points in no cell have no polygon. Cell data per polygon: ``"point"`` int64
        (the grid point), ``"area"`` float64 (|omega_k|, = ``fvm``'s node volume),
        ``"improper"`` int64 (1 for improper cells, else 0), ``"area_region_<r>"``
        float64 for each cell region r and ``"boundary_length_<s>"`` float64 for each
        bface region s.

    Raises
    ------
    InvalidInputError
        Not a Grid, no cells, or cells that are clockwise or degenerate.
    ImportError
        meshio is not installed.
    """
    meshio = _meshio()
    inputs.grid(grid, "write_voronoi_cells")

    rv = restricted_voronoi(grid)
    xy, index = np.unique(rv.vertices, axis=0, return_inverse=True)
    index = index.reshape(-1).astype(np.int64)
    points = np.zeros((len(xy), 3), dtype=np.float64)
    points[:, :2] = xy
    sizes = rv.sizes
    improper = np.zeros(rv.n_points, dtype=np.int64)
    improper[rv.improper] = 1
    per_point = {"point": np.arange(rv.n_points, dtype=np.int64), "area": np.asarray(rv.areas), "improper": improper}
    for r, part in rv.region_areas.items():
        per_point[f"area_region_{r}"] = np.asarray(part)
    for s, part in rv.boundary_lengths.items():
        per_point[f"boundary_length_{s}"] = np.asarray(part)
    blocks, cdata = [], {name: [] for name in per_point}
    for size in np.unique(sizes[sizes > 0]).tolist():
        which = np.flatnonzero(sizes == size)
        rows = rv.offsets[which][:, None] + np.arange(size)[None, :]
        blocks.append(("polygon", index[rows]))
        for name, values in per_point.items():
            cdata[name].append(values[which])
    return meshio.Mesh(points, blocks, cell_data=cdata)


def write_voronoi_cells(path: str | os.PathLike, grid: "Grid", file_format: str | None = None,
                        **kwargs: Any) -> None:
    """Write the restricted Voronoi cells of ``grid`` as polygons (VTU for ParaView, say).

    Parameters
    ----------
    path : str or path-like
        The file; ``.vtu`` (or ``.vtk``) holds polygons with their cell data.
    grid : Grid
        The grid.
    file_format : str, optional
        A meshio format name; by default from the extension.
    **kwargs
        Passed to ``meshio.write`` (e.g. ``binary=False`` for VTU).

    The mesh is :func:`voronoi_cells_to_meshio`'s: one polygon per point in a cell,
    with cell data ``"point"``, ``"area"``, ``"improper"``, ``"area_region_<r>"`` and
    ``"boundary_length_<s>"``.

    Raises
    ------
    InvalidInputError
        Not a Grid, bad cells, or a format meshio does not know or cannot write.
    ImportError
        meshio is not installed.
    """
    meshio = _meshio()
    path = os.fspath(path)
    mesh = voronoi_cells_to_meshio(grid)
    _meshio_write(meshio, path, mesh, file_format, kwargs, "write_voronoi_cells")
