"""The input layer: what delmesh accepts, checked by one set of rules.

Every entry point (``delmesh.triangulate``, ``delaunay``, ``convex_hull``, ``voronoi``,
the CLI, ``delmesh.compat.triangle``, :class:`~delmesh.Geometry`, :class:`~delmesh.Grid`,
``to_second_order``, ``delmesh.checks`` and the Triangle file writers) checks what it is
given here, so that the same bad input raises the same exception with the same message
on every path, and the same duplicate vertices give the same warning.

Sources, each turned into one checked :class:`PSLG` (a point set is a PSLG without
segments):

- an (n, 2) array-like of points (:func:`read`);
- a dict with PyPI ``triangle``'s keys (:data:`DICT_KEYS`; any other key is an error);
- a :class:`~delmesh.Geometry`, or a parsed ``.poly`` file
  (:class:`~delmesh.io.triangle_files.PolyData`): any object with the attributes
  ``points, point_markers, point_attributes, segments, segment_markers, holes, regions``;
- for ``-r`` (:func:`read_mesh`): a :class:`~delmesh.Grid` (any object with ``points``
  and ``cells``), or a dict with ``triangles``. Triangle files are parsed into such
  dicts first (``io.triangle_files.read_input`` and ``read_mesh_input``).

The rules (one function each):

- coordinates (:func:`coordinates`): real numbers, shape (n, 2), finite;
- index rows (:func:`index_rows`): integers (integral floats are accepted), in range;
- markers (:func:`markers`): integers, one per row, (n,) or (n, 1), or one for all;
- attributes (:func:`attributes`): finite real numbers, (n,) or (n, na);
- holes (:func:`holes`): finite (h, 2) rows;
- regions (:func:`regions`): rows ``[x, y, attribute, max_area]`` ((r, 3) rows have no
  max_area), every value finite; a max_area <= 0 means "no bound" and is stored as -1;
- every table may be empty (``[]``); an absent entry (None) is an empty one, or zeros.

Messages name the table and the first offending row: ``"vertices: vertex 3 has a
non-finite coordinate [nan, 0.0]"``. The checks are O(n) numpy (and one compiled scan
for finiteness); where a rule fails, the offender is looked for on the slow path only.

Last, the kernels' status codes as exceptions and warnings: the kernels find what
needs the triangulation (too few distinct points, collinear points, a hole outside the
domain, ...), and :func:`raise_for_pipeline` and :func:`raise_for_delaunay_status`
say so, as the rules above do.
"""
from __future__ import annotations

import math
import numbers
import operator
import sys
import warnings
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from .errors import DegenerateInputError, EmptyDomainError, InternalError, InvalidInputError, OutsideDomainError
from .kernels import carve as _carve
from .kernels import integrity as _integrity
from .kernels import pipeline as _pipeline
from .kernels import refine as _refine
from .kernels import topology as _topology
from .kernels.checks import cell_orientations
from .kernels.inputs import EXACT_RANGE, all_finite, in_exact_range, magnitude_range

F64 = np.dtype(np.float64)
I64 = np.dtype(np.int64)
_INT64_MAX = 2**63 - 1
_INT32_MIN = -(2**31)
_INT32_MAX = 2**31 - 1

# The keys of PyPI triangle's dicts (its reader raises KeyError for any other). The
# last three are only ever output; with the -r keys they are accepted and ignored where
# they do not apply, so that a result can be passed back in.
DICT_KEYS = ("vertices", "vertex_markers", "vertex_attributes", "segments", "segment_markers", "holes",
             "regions", "triangles", "triangle_attributes", "triangle_max_area", "neighbors", "edges",
             "edge_markers")

_DICT_KEY_SET = frozenset(DICT_KEYS)

HELPER_MARKER = -(2**62)  # segment marker of -r's scaffolding edges (see read_mesh)


class DuplicatePointsWarning(UserWarning):
    """Exact duplicate vertices were merged into one (the first of them is used)."""


class SegmentWarning(UserWarning):
    """Segments were dropped (zero length, or repeated; duplicate vertices merged first)."""


class PSLG(NamedTuple):
    """A checked planar straight line graph, ready for meshing.

    points (n, 2) float64, finite; point_markers (n,) int64; point_attributes (n, na)
    float64; segments (k, 2) int64 in 0..n-1; segment_markers (k,) int64; holes (h, 2)
    float64; regions (r, 4) float64 rows [x, y, attribute, max_area] (max_area -1: no
    bound). Every array writable and C-contiguous with exactly these dtypes: the
    pipeline kernel takes them as they are (another dtype, layout or a read-only array
    would be another numba type). Made by :func:`read`, :func:`pslg` and
    :func:`read_mesh` (the tuple itself only from arrays these made).
    """

    points: np.ndarray
    point_markers: np.ndarray
    point_attributes: np.ndarray
    segments: np.ndarray
    segment_markers: np.ndarray
    holes: np.ndarray
    regions: np.ndarray
    # For -r: the input mesh's (m, 3) triangles with (m, 2) rows [attribute (NaN: none),
    # max_area (-1: none)], and the indices of the segments that only rebuild that mesh.
    cell_triangles: np.ndarray | None = None
    cell_values: np.ndarray | None = None
    released_segments: np.ndarray | None = None

    def without_constraints(self) -> "PSLG":
        """The same vertices without segments, holes and regions (a point set)."""
        return PSLG(self.points, self.point_markers, self.point_attributes, _NO_SEGMENTS, _NO_MARKERS,
                    _NO_HOLES, _NO_REGIONS)


# Absent tables (shared: nothing can be written into an empty array).
_NO_SEGMENTS = np.zeros((0, 2), np.int64)
_NO_MARKERS = np.zeros(0, np.int64)
_NO_HOLES = np.zeros((0, 2))
_NO_REGIONS = np.zeros((0, 4))


def exact(a: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """``a`` as a writable C-contiguous array of ``dtype`` (``a`` itself if it is one)."""
    if a.dtype is dtype:
        flags = a.flags
        if flags.c_contiguous and flags.writeable:
            return a
    out = np.ascontiguousarray(a, dtype=dtype)
    # (read-only arrays, a Grid's or a Geometry's, are another type to numba)
    return out if out.flags.writeable else out.copy()


# --------------------------------------------------------------------------
# Scalars (the builder's arguments)
# --------------------------------------------------------------------------


def real(value: Any, what: str) -> float:
    """``value`` as a finite Python float; InvalidInputError for anything else (bools too)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidInputError(f"{what} must be a real number, got {value!r}")
    result = float(value)
    if not math.isfinite(result):
        raise InvalidInputError(f"{what} must be finite, got {result!r}")
    return result


def integer(value: Any, what: str) -> int:
    """``value`` as a Python int that fits in 64 bits; bools and non-integers raise."""
    if isinstance(value, (bool, np.bool_)):
        raise InvalidInputError(f"{what} must be an integer, got {value!r}")
    try:
        result = operator.index(value)
    except TypeError:
        raise InvalidInputError(f"{what} must be an integer, got {value!r}") from None
    if not -_INT64_MAX - 1 <= result <= _INT64_MAX:
        raise InvalidInputError(f"{what} {result} does not fit in 64 bits")
    return result


# --------------------------------------------------------------------------
# Arrays
# --------------------------------------------------------------------------


def _array(value: Any, name: str) -> np.ndarray:
    if type(value) is np.ndarray:
        return value
    try:
        return np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged lists and the like
        raise InvalidInputError(f"{name}: cannot be read as an array of numbers ({exc})") from None


def _real_array(value: Any, name: str) -> np.ndarray:
    arr = _array(value, name)
    # (dtype kinds tested directly: cheaper than np.issubdtype, design-notes.md)
    kind = arr.dtype.kind
    if kind not in "iuf":
        if kind == "c":
            raise InvalidInputError(f"{name}: complex numbers are not allowed")
        raise InvalidInputError(f"{name}: expected real numbers, got dtype {arr.dtype}")
    return arr


def _no_rows(arr: np.ndarray) -> bool:
    """An empty table: ``[]``, or an array with no rows."""
    return arr.size == 0 and (arr.ndim == 1 or (arr.ndim == 2 and arr.shape[0] == 0))


def _shape_error(name: str, arr: np.ndarray, expected: str) -> InvalidInputError:
    return InvalidInputError(f"{name}: expected shape {expected}, got {arr.shape}")


def _check_finite(arr: np.ndarray, name: str, noun: str, what: str, first: int = 0) -> None:
    """Raise for the first row of the 2-d float64 ``arr`` with a NaN or inf (rows are
    numbered from ``first``)."""
    if all_finite(arr, arr.shape[1]):
        return
    row = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])  # (only on bad input)
    values = arr[row].tolist()
    shown = values if len(values) > 1 else values[0]
    raise InvalidInputError(f"{name}: {noun} {row + first} has a non-finite {what} {shown}")


def coordinates(value: Any, name: str = "vertices", noun: str = "vertex", first: int = 0) -> np.ndarray:
    """(n, 2) finite real numbers as writable C-contiguous float64 (``value`` itself if
    it is one). An empty ``value`` is (0, 2). ``first``: the number of the first row in
    messages (a Geometry's next vertex)."""
    arr = _real_array(value, name)
    if arr.ndim != 2 or arr.shape[1] != 2:
        if not _no_rows(arr):
            raise _shape_error(name, arr, "(n, 2)")
        arr = arr.reshape(0, 2)
    arr = exact(arr, F64)
    _check_finite(arr, name, noun, "coordinate", first)
    return arr


def _integers(arr: np.ndarray, name: str, noun: str) -> np.ndarray:
    """The numbers of ``arr`` (any shape; rows are its first axis) as int64: integer
    dtypes, or floats that are integral and fit in 64 bits."""
    kind = arr.dtype.kind
    if kind == "i" or (kind == "u" and arr.dtype.itemsize < 8):
        return exact(arr, I64)
    if kind == "u":
        if arr.size and int(arr.max()) > _INT64_MAX:
            raise InvalidInputError(f"{name}: a value does not fit in 64 bits")
        return exact(arr, I64)
    if kind == "f":
        # (NaN and inf compare unequal or are out of range: no warnings, no special case)
        good = (np.abs(arr) <= 2.0**62) & (arr == np.round(arr))
        if not good.all():
            at = np.argwhere(~good)[0]
            raise InvalidInputError(f"{name}: {noun} {int(at[0])} has a non-integer value {arr[tuple(at)].item()}")
        return np.ascontiguousarray(arr, dtype=I64)
    raise InvalidInputError(f"{name}: expected integers, got dtype {arr.dtype}")


def index_rows(value: Any, name: str, width: int | tuple[int, ...], count: int | None,
               noun: str, of: str = "vertex", low: int = 0) -> np.ndarray:
    """(k, width) integers as writable C-contiguous int64, each in ``low..count-1``
    (``count`` None: only ``>= low``). ``width`` may be a tuple of allowed widths (the
    first is an empty table's). None or an empty ``value`` is (0, width)."""
    widths = width if isinstance(width, tuple) else (width,)
    if value is None:
        return np.zeros((0, widths[0]), np.int64)
    arr = _array(value, name)
    if arr.ndim != 2 or arr.shape[1] not in widths:
        if not _no_rows(arr):
            letter = "k" if noun != "triangle" else "m"
            raise _shape_error(name, arr, " or ".join(f"({letter}, {w})" for w in widths))
        return np.zeros((0, widths[0]), np.int64)
    arr = _integers(arr, name, noun)
    if arr.size:
        if arr.size <= _SMALL:
            # (Python's min and max: cheaper than numpy's on small arrays, design-notes.md)
            numbers = arr.ravel().tolist()
            lo, hi = min(numbers), max(numbers)
        else:
            lo, hi = int(arr.min()), int(arr.max())
        if lo < low or (count is not None and hi >= count):
            _raise_out_of_range(arr, name, count, noun, of, low)
    return arr


_SMALL = 512  # up to this many numbers, index_rows reads them in Python


def _raise_out_of_range(arr: np.ndarray, name: str, count: int | None, noun: str, of: str, low: int) -> None:
    """Raise for the first row of ``arr`` with a number outside ``low..count-1``."""
    out = (arr < low) if count is None else (arr < low) | (arr >= count)
    row = int(np.flatnonzero(out.any(axis=1))[0])
    bad = int(arr[row][out[row]][0])
    if count is not None and count <= low:
        where = f"but there are no {of} numbers to refer to"
    else:
        where = f"out of range {low}..{count - 1}" if count is not None else f"below {low}"
    raise InvalidInputError(f"{name}: {noun} {row} {tuple(arr[row].tolist())} refers to {of} {bad}, {where}")


def markers(value: Any, n: int, name: str, noun: str) -> np.ndarray:
    """Integer markers, one per row: None (zeros), one integer for all, (n,) or (n, 1);
    a new or exact (n,) int64 array."""
    if value is None:
        return np.zeros(n, np.int64)
    arr = _array(value, name)
    if arr.ndim == 0:
        return np.full(n, integer(value if not isinstance(value, np.ndarray) else value.item(), name), np.int64)
    if arr.shape != (n,) and arr.shape != (n, 1):
        if n == 0 and _no_rows(arr):
            return np.zeros(0, np.int64)
        raise _shape_error(name, arr, f"({n},) or ({n}, 1)")
    arr = arr.reshape(n)
    out = _integers(arr, name, noun)
    return out.copy() if out is arr else out  # (a new array: the kernels write into markers)


def attributes(value: Any, n: int, name: str, noun: str) -> np.ndarray:
    """Finite real attributes, one row per item: None (no columns), (n,) (one column) or
    (n, na); writable C-contiguous (n, na) float64."""
    if value is None:
        return np.zeros((n, 0))
    arr = _real_array(value, name)
    if arr.ndim == 1 and arr.shape[0] == n and n:
        arr = arr.reshape(n, 1)
    if arr.ndim != 2 or arr.shape[0] != n:
        if n == 0 and _no_rows(arr):
            return np.zeros((0, arr.shape[1] if arr.ndim == 2 else 0))
        raise _shape_error(name, arr, f"({n}, na)")
    arr = exact(arr, F64)
    if arr.shape[1]:
        _check_finite(arr, name, noun, "value")
    return arr


def values(value: Any, n: int | None, name: str, noun: str) -> np.ndarray:
    """One finite real number per row, (n,) or (n, 1) (``n`` None: any count), as a
    writable C-contiguous (n,) float64 array."""
    arr = _real_array(value, name)
    if not (arr.ndim == 1 or (arr.ndim == 2 and arr.shape[1] == 1)) or (n is not None and len(arr) != n):
        if not (n == 0 and _no_rows(arr)):
            raise _shape_error(name, arr, "(m,)" if n is None else f"({n},) or ({n}, 1)")
    arr = arr.reshape(-1)
    arr = exact(arr, F64)
    _check_finite(arr.reshape(-1, 1), name, noun, "value")
    return arr


def holes(value: Any, first: int = 0) -> np.ndarray:
    """Hole points: (h, 2) finite, as writable C-contiguous float64 (``value`` itself if
    it is one).
    ``first``: the number of the first row in messages (a Geometry's next hole)."""
    if value is None:
        return _NO_HOLES
    arr = _real_array(value, "holes")
    if arr.ndim != 2 or arr.shape[1] != 2:
        if not _no_rows(arr):
            raise _shape_error("holes", arr, "(h, 2)")
        return _NO_HOLES
    arr = exact(arr, F64)
    _check_finite(arr, "holes", "hole", "coordinate", first)
    return arr


def regions(value: Any, first: int = 0, as_given: bool = False) -> np.ndarray:
    """Region rows [x, y, attribute, max_area], or (r, 3) rows without max_area: every
    value finite; a max_area <= 0 means "no bound" and becomes -1 (as_given: stays as it
    is, for a writer's exact round trip). Writable C-contiguous (r, 4) float64 (a new
    array); ``first`` as in :func:`holes`."""
    if value is None:
        return _NO_REGIONS
    arr = _real_array(value, "regions")
    if arr.ndim != 2 or arr.shape[1] not in (3, 4):
        if not _no_rows(arr):
            raise _shape_error("regions", arr, "(r, 4) or (r, 3)")
        return _NO_REGIONS
    rows = np.full((arr.shape[0], 4), -1.0)
    rows[:, :arr.shape[1]] = arr
    if not all_finite(rows, 4):
        for columns, what in ((slice(0, 2), "coordinate"), (2, "attribute"), (3, "maximum area")):
            bad = ~np.isfinite(rows[:, columns])
            bad = bad.any(axis=1) if bad.ndim == 2 else bad
            if bad.any():
                row = int(np.flatnonzero(bad)[0])
                shown = rows[row, columns].tolist()
                raise InvalidInputError(f"regions: region {row + first} has a non-finite {what} {shown}")
    if not as_given:
        rows[rows[:, 3] <= 0, 3] = -1.0
    return rows


def planar_points(value: Any, name: str, noun: str) -> np.ndarray:
    """Coordinates as :func:`coordinates` checks them, from (n, 2) rows or (n, 3) rows
    whose z is 0 (another tool's mesh in the xy plane): writable (n, 2) float64."""
    arr = _real_array(value, name)
    if arr.ndim == 2 and arr.shape[1] == 3:
        xy = coordinates(arr[:, :2], name, noun)
        z = arr[:, 2]
        flat = z == 0.0
        if not flat.all():
            row = int(np.flatnonzero(~flat)[0])
            if not np.isfinite(z[row]):
                raise InvalidInputError(f"{name}: {noun} {row} has a non-finite z coordinate {z[row].item()}")
            raise InvalidInputError(f"{name}: not a planar mesh in the xy plane: z ranges over "
                                    f"[{z.min():.6g}, {z.max():.6g}]")
        return xy
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise _shape_error(name, arr, "(n, 2) or (n, 3)")
    return coordinates(arr, name, noun)


def indices(value: Any, count: int, name: str, of: str) -> np.ndarray:
    """A list of ``of`` numbers in ``0..count-1`` (integers, or integral floats), any
    shape, as a new (k,) int64 array."""
    arr = _array(value, name).reshape(-1)
    if arr.dtype.kind == "b":
        raise InvalidInputError(f"{name}: expected integers, got dtype bool")
    if not arr.size:
        return np.zeros(0, np.int64)
    arr = _integers(arr, name, "entry").copy()
    out = (arr < 0) | (arr >= count)
    if out.any():
        i = int(np.flatnonzero(out)[0])
        raise InvalidInputError(f"{name}: entry {i} refers to {of} {int(arr[i])}, out of range 0..{count - 1}")
    return arr


def finite_points(points: np.ndarray, name: str, noun: str) -> None:
    """Raise as :func:`coordinates` does for the first non-finite row of (n, 2) float64
    ``points`` that are already of that type (a Grid's, read-only: not copied)."""
    if not np.isfinite(points).all():
        _check_finite(np.array(points), name, noun, "coordinate")


def positive(value: Any, what: str) -> float:
    """``value`` as a finite Python float > 0 (:func:`real`'s rules, and the sign)."""
    result = real(value, what)
    if not result > 0:
        raise InvalidInputError(f"{what} must be positive, got {result!r}")
    return result


def count(value: Any, what: str) -> int:
    """``value`` as a Python int >= 0 (:func:`integer`'s rules, and the sign)."""
    result = integer(value, what)
    if result < 0:
        raise InvalidInputError(f"{what} must be >= 0, got {result}")
    return result



# The Grid class, registered by grid.py when it is imported (grid.py imports this module
# and the io modules, so they cannot import it; without grid.py no Grid exists).
_GRID_CLASSES: list[type] = []


def register_grid_class(cls: type) -> None:
    """Make ``grid`` accept instances of ``cls`` (grid.py registers Grid)."""
    _GRID_CLASSES.append(cls)


def grid(value: Any, what: str) -> Any:
    """``value`` if it is a :class:`~delmesh.Grid` (whose arrays were checked when it was
    made), else InvalidInputError."""
    if not isinstance(value, tuple(_GRID_CLASSES)):
        raise InvalidInputError(f"{what}: expected a delmesh.Grid, got {type(value).__name__}")
    return value


def fits_int32(arr: np.ndarray, what: str) -> None:
    """Raise unless the integers ``arr`` fit in int32 (what PyPI triangle and Triangle's
    files hold)."""
    if arr.size and (int(arr.min()) < _INT32_MIN or int(arr.max()) > _INT32_MAX):
        raise InvalidInputError(f"{what} do not fit in 32-bit integers, as Triangle's formats need")


# --------------------------------------------------------------------------
# Sources
# --------------------------------------------------------------------------


def pslg(vertices: Any, vertex_markers: Any = None, vertex_attributes: Any = None, segments: Any = None,
         segment_markers: Any = None, holes_: Any = None, regions_: Any = None) -> PSLG:
    """The checked PSLG of these tables (PyPI triangle's names; None: absent)."""
    points = coordinates(vertices)
    n = len(points)
    segs = _NO_SEGMENTS if segments is None else index_rows(segments, "segments", 2, n, "segment")
    return PSLG(points, markers(vertex_markers, n, "vertex_markers", "vertex"),
                attributes(vertex_attributes, n, "vertex_attributes", "vertex"), segs,
                markers(segment_markers, len(segs), "segment_markers", "segment"),
                holes(holes_), regions(regions_))


def check_dict(source: Any) -> None:
    """Raise unless ``source`` is a mapping of PyPI triangle's keys with 'vertices'."""
    if type(source) is not dict and not isinstance(source, Mapping):
        raise InvalidInputError(f"expected a dict of PyPI triangle's keys, got {type(source).__name__}")
    if not source.keys() <= _DICT_KEY_SET:
        unknown = [key for key in source if key not in _DICT_KEY_SET]
        raise InvalidInputError(f"input dict: unknown key(s) {sorted(map(str, unknown))}; "
                                f"the keys are PyPI triangle's: {', '.join(DICT_KEYS)}")
    if source.get("vertices") is None:
        raise InvalidInputError("input dict: no 'vertices' entry ((n, 2) coordinates)")


def read(source: Any) -> PSLG:
    """The checked PSLG of any source but files (see the module docstring): a dict of
    PyPI triangle's keys, an object with PSLG attributes (a Geometry, a parsed .poly),
    or (n, 2) points."""
    if type(source) is dict or isinstance(source, Mapping):
        check_dict(source)
        get = source.get
        return pslg(source["vertices"], get("vertex_markers"), get("vertex_attributes"), get("segments"),
                    get("segment_markers"), get("holes"), get("regions"))
    if hasattr(source, "segments") and hasattr(source, "points"):
        return pslg(source.points, source.point_markers, source.point_attributes, source.segments,
                    source.segment_markers, source.holes, source.regions)
    points = coordinates(source)
    return PSLG(points, np.zeros(len(points), np.int64), np.zeros((len(points), 0)), _NO_SEGMENTS, _NO_MARKERS,
                _NO_HOLES, _NO_REGIONS)


def read_mesh(source: Any, keep_interfaces: bool = True) -> PSLG:
    """For -r: a mesh as a PSLG that rebuilds it exactly.

    source: a Grid (any object with ``points`` and ``cells``), or a dict of PyPI
    triangle's keys with 'vertices' and 'triangles' (and optionally vertex_markers,
    vertex_attributes, segments, segment_markers, triangle_attributes (the first column
    is used), triangle_max_area (<= 0: none), holes). The mesh's edges become segments so
    that its triangles are reproduced; interior edges are released before refinement
    (they are not constraints), boundary edges and the given segments stay, and so do
    edges between triangles of different attributes or area bounds.
    """
    area_col = attr_col = None
    if isinstance(source, Mapping):
        check_dict(source)
        if source.get("triangles") is None:
            raise InvalidInputError("-r needs a mesh: the input dict must have 'vertices' and 'triangles'")
        get = source.get
        base = pslg(source["vertices"], get("vertex_markers"), get("vertex_attributes"), get("segments"),
                    get("segment_markers"), get("holes"))
        points, triangles = base.points, index_rows(source["triangles"], "triangles", 3, len(base.points),
                                                    "triangle")
        m = len(triangles)
        if get("triangle_max_area") is not None:
            area_col = values(source["triangle_max_area"], m, "triangle_max_area", "triangle")
        if get("triangle_attributes") is not None:
            table = attributes(source["triangle_attributes"], m, "triangle_attributes", "triangle")
            attr_col = table[:, 0].copy() if table.shape[1] else None
    elif hasattr(source, "cells") and hasattr(source, "points"):
        base = pslg(source.points, source.point_markers, source.point_attributes, source.bfaces,
                    source.bface_regions)
        points = base.points
        triangles = index_rows(source.cells, "cells", 3, len(points), "cell")
        table = source.cell_attributes
        if table is not None and np.shape(table)[1:] != (0,):
            attr_col = attributes(table, len(triangles), "cell_attributes", "cell")[:, 0].copy()
    else:
        raise InvalidInputError(f"-r needs a mesh: a Grid, a dict with 'vertices' and 'triangles', or Triangle "
                                f"files x.node and x.ele, got {type(source).__name__}")
    segments, seg_markers = base.segments, base.segment_markers
    n, m = len(points), len(triangles)
    if m == 0:
        raise InvalidInputError("-r needs a mesh with at least one triangle")
    # A vertex at the same place as an earlier one (Triangle's outputs keep duplicate
    # input vertices, unused) is that vertex: the mesher keeps the first of them only,
    # so the triangles and segments that use a later copy are read as using the first.
    duplicate_of = first_occurrences(points)
    if (duplicate_of >= 0).any():
        first = np.where(duplicate_of >= 0, duplicate_of, np.arange(n))
        triangles, segments = first[triangles], first[segments]
    # (exactly: a sliver refinement made is counterclockwise, and its rounded area may be 0)
    bad = np.flatnonzero(cell_orientations(points, triangles) <= 0)
    if len(bad):
        raise InvalidInputError(f"triangles: triangle {int(bad[0])} of the input mesh is not counterclockwise "
                                f"({len(bad)} such triangles)")
    if attr_col is None:
        attr_col = np.full(m, np.nan)  # NaN: none given
    area_col = np.where(area_col > 0, area_col, -1.0) if area_col is not None else np.full(m, -1.0)
    # Each edge once, with the triangles on its two sides (-1: boundary). An interior
    # edge is released unless its two triangles differ in attribute or area bound: such
    # edges stay constraints, so that the bounds keep to their triangles' areas (a flip
    # across them would carry a bound into a neighbour, and refinement spread it).
    nb, _ = _topology.cell_neighbors(triangles, n)
    t_idx, j_idx = np.nonzero((nb < 0) | (nb > np.arange(m)[:, None]))
    ends = np.column_stack([triangles[t_idx, (j_idx + 1) % 3], triangles[t_idx, (j_idx + 2) % 3]])
    other = nb[t_idx, j_idx]
    on_boundary = other < 0
    o = np.maximum(other, 0)
    same_attr = (attr_col[t_idx] == attr_col[o]) | (np.isnan(attr_col[t_idx]) & np.isnan(attr_col[o]))
    same = same_attr & (area_col[t_idx] == area_col[o])
    releasable = ~on_boundary & same
    kept = ~releasable
    if len(segments):  # edges that are given segments already (boundary, interfaces): only those
        given = np.minimum(segments[:, 0], segments[:, 1]) * n + np.maximum(segments[:, 0], segments[:, 1])
        key = np.minimum(ends[:, 0], ends[:, 1]) * n + np.maximum(ends[:, 0], ends[:, 1])
        repeated = np.isin(key, given)
        kept &= ~repeated
        releasable &= ~repeated  # (an interface segment inside: it stays, not released)
    all_segments = np.ascontiguousarray(np.vstack([segments, ends[kept], ends[releasable]]), dtype=np.int64)
    # interior helper edges carry a sentinel marker so that they never become bfaces
    helper = np.where(on_boundary, 0, HELPER_MARKER)
    all_markers = np.concatenate([seg_markers, helper[kept], helper[releasable]]).astype(np.int64)
    released = (len(segments) + kept.sum() + np.arange(releasable.sum())).astype(np.int64)
    return PSLG(points, base.point_markers, base.point_attributes, all_segments, all_markers, base.holes,
                _NO_REGIONS, triangles, np.column_stack([attr_col, area_col]), released)


# --------------------------------------------------------------------------
# Warnings
# --------------------------------------------------------------------------


def warn(message: str, category: type[Warning]) -> None:
    """Issue a warning attributed to the first caller outside delmesh (the user's line)."""
    frame = sys._getframe(1)
    level = 2
    while frame is not None and frame.f_globals.get("__name__", "").startswith("delmesh."):
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)


def first_occurrences(points: np.ndarray) -> np.ndarray:
    """(n,) int64: for each of the (n, 2) points that repeats an earlier one exactly, the
    number of its first occurrence; -1 for the others. O(n log n): a sort."""
    order = np.lexsort((points[:, 1], points[:, 0]))  # stable: equal points in index order
    ordered = points[order]
    starts = np.concatenate([[True], (ordered[1:] != ordered[:-1]).any(axis=1)])
    first = order[np.flatnonzero(starts)][np.cumsum(starts) - 1]  # each sorted point's run's first
    duplicate_of = np.full(len(points), -1, np.int64)
    duplicate_of[order[~starts]] = first[~starts]
    return duplicate_of


def warn_duplicates(points: np.ndarray, count: int, duplicate_of: np.ndarray | None = None) -> None:
    """The one warning about ``count`` exact duplicates among the (n, 2) ``points``, each
    merged into its first occurrence. duplicate_of: as :func:`first_occurrences` returns
    it (the point-set kernel's), or None: found here (a sort, on this rare path only)."""
    if not count:
        return
    if duplicate_of is None:
        duplicate_of = first_occurrences(points)
    first = int(np.flatnonzero(duplicate_of >= 0)[0])
    warn(f"{count} duplicate vertex(es) merged (first: vertex {first}, same as vertex {int(duplicate_of[first])})",
         DuplicatePointsWarning)


def warn_dropped_segments(zero: int, first_zero: int, repeated: int, first_repeated: int) -> None:
    """The warnings about the segments segment recovery dropped."""
    if zero:
        warn(f"{zero} zero-length segment(s) dropped (first: segment {first_zero})", SegmentWarning)
    if repeated:
        warn(f"{repeated} repeated segment(s) dropped (first: segment {first_repeated})", SegmentWarning)


# --------------------------------------------------------------------------
# Kernel status codes -> exceptions
# --------------------------------------------------------------------------


def check_exact_range(points: np.ndarray) -> None:
    """Raise InvalidInputError if the (n, 2) float64 points mix magnitudes too far apart
    for exact arithmetic (a coordinate of 1e-300 next to 1.0): the mesh could be wrong."""
    if not in_exact_range(points):
        small, big = magnitude_range(points)
        raise InvalidInputError(
            f"vertices: coordinates range in magnitude from {small:.3g} to {big:.3g}, more than "
            f"{EXACT_RANGE:.0e} apart, beyond the exact predicates' range; round the tiny "
            f"coordinates to 0")


# Segments and refinement compute with products of coordinate differences (segment
# crossings, circumcentres, quality tests; refinement rescales its own, kernels/refine.py):
# they stay in floating point's range for inputs within these bounds, where they are
# tested (tests/test_refine_regressions.py); beyond them a crossing underflowed to nothing
# (two crossing segments at 1e-200 lost their crossing vertex) or overflowed.
MAGNITUDE_MAX = 1e150  # the largest |coordinate|
EXTENT_MIN = 1e-150  # the smallest extent (width or height of the bounding box, the larger)


def check_constrained_range(points: np.ndarray) -> None:
    """Raise InvalidInputError if checked (n, 2) points are too large or span too small
    an extent for meshing with segments or refinement (MAGNITUDE_MAX, EXTENT_MIN)."""
    if not len(points):
        return
    big = float(np.abs(points).max())
    extent = float(np.ptp(points, axis=0).max())
    if big > MAGNITUDE_MAX or 0 < extent < EXTENT_MIN:
        raise InvalidInputError(
            f"vertices: coordinates up to {big:.3g} in magnitude over an extent of {extent:.3g}; meshing with "
            f"segments or refinement needs magnitudes up to {MAGNITUDE_MAX:.0e} and an extent of at least "
            f"{EXTENT_MIN:.0e} (products of coordinate differences would overflow or underflow): rescale the "
            "input")


def check_triangulable(points: np.ndarray) -> None:
    """What must hold before a triangulation kernel runs on checked (n, 2) points: at
    least three of them (DegenerateInputError), magnitudes in the exact range."""
    if len(points) < 3:
        raise DegenerateInputError(f"need at least 3 vertices to triangulate, got {len(points)}")
    check_exact_range(points)


def raise_for_delaunay_status(status: int, points: np.ndarray) -> None:
    """Turn a Delaunay kernel's status into an exception (0: all went well)."""
    if status == 1:
        # the kernel stopped early; count the distinct points here (rare path)
        n = len(points)
        n_distinct = len(np.unique(points, axis=0))
        if n_distinct < 3:
            raise DegenerateInputError(
                f"need at least 3 distinct vertices to triangulate, got {n_distinct} (of {n} vertices)")
        raise DegenerateInputError(f"all {n} vertices ({n_distinct} distinct) are collinear: there is no triangle")
    if status != 0:  # a located point was found in no triangle: a bug, not bad input
        raise RuntimeError("point location failed; please report this input as a bug")


_STAGE_NAMES = {_pipeline.STAGE_SEGMENTS: "segment recovery", _pipeline.STAGE_CARVING: "carving",
                _pipeline.STAGE_REFINEMENT: "refinement", _pipeline.STAGE_EXTRACTION: "extraction"}


def raise_integrity_failure(after: str, code: int, where: int) -> None:
    """Raise InternalError for a failed integrity check (code, where) after a stage."""
    raise InternalError(f"delmesh's integrity check failed after {after}: "
                        f"{_integrity.MESSAGES.get(code, f'code {code}')} (at {where}); no mesh is returned. "
                        "This is a bug in delmesh: please report the input")


def _raise_for_carving(code: int, which: int, holes_: np.ndarray, regions_: np.ndarray) -> None:
    """Turn carve_domain's complaint about hole ``which`` (or region point which - h) into
    an exception."""
    if code == _carve.NOTHING_LEFT:
        raise EmptyDomainError(
            "no triangle is left: the exterior (or a hole) reached every triangle, so the "
            "outer boundary is not closed by segments (use -c to keep the convex hull)"
        )
    kind, i = ("hole", which) if which < len(holes_) else ("region", which - len(holes_))
    x, y = (holes_ if kind == "hole" else regions_)[i, :2]
    if code in (_carve.OUTSIDE_HULL, _carve.IN_EXTERIOR):
        where = "" if code == _carve.OUTSIDE_HULL else " (in the exterior)"
        raise OutsideDomainError(f"{kind}s: {kind} {i} at ({x}, {y}) lies outside the domain{where}", kind, i)
    if code == _carve.ON_SEGMENT:
        raise InvalidInputError(f"{kind}s: {kind} {i} at ({x}, {y}) lies on a segment; move it inside")
    if code == _carve.ON_A_VERTEX:
        raise InvalidInputError(f"{kind}s: {kind} {i} at ({x}, {y}) lies on a vertex; move it inside")
    raise RuntimeError(f"could not locate {kind} {i}; please report this input as a bug")


def raise_for_pipeline(info: list[int], demand: float, data: PSLG) -> None:
    """Turn the stage that stopped the PSLG pipeline kernel (its info record, see
    kernels/pipeline.py) into an exception."""
    stage = info[_pipeline.INFO_STAGE]
    if stage == _pipeline.STAGE_CHECK:
        raise_integrity_failure(_STAGE_NAMES[info[_pipeline.INFO_CHECKED_AFTER]], info[_pipeline.INFO_CODE],
                                info[_pipeline.INFO_WHICH])
    if stage == _pipeline.STAGE_INPUT:
        # (a checked PSLG has finite coordinates: only the magnitudes are left)
        check_exact_range(data.points)
    if stage == _pipeline.STAGE_SEGMENTS:
        raise RuntimeError(f"segment recovery failed (status {info[_pipeline.INFO_SEGMENT_STATUS]}); "
                           "please report this input as a bug")
    if stage == _pipeline.STAGE_DELAUNAY:
        raise_for_delaunay_status(int(info[_pipeline.INFO_DELAUNAY_STATUS]), data.points)
    if stage == _pipeline.STAGE_CARVING:
        _raise_for_carving(int(info[_pipeline.INFO_CODE]), int(info[_pipeline.INFO_WHICH]), data.holes, data.regions)
    status = info[_pipeline.INFO_REFINE_STATUS]
    if status == _refine.TOO_MANY_TRIANGLES:
        # (raised before refining, when the area bounds alone ask for too many, or when
        # refinement reaches the arrays' limit, near features far smaller than the domain)
        raise InvalidInputError(
            f"the mesh would need about {demand:.3g} triangles or more (for the area bounds, or for "
            f"the angle bound near the input's smallest features), more than delmesh's mesh arrays "
            f"can index ({_refine.MAX_TRIANGLES:.3g}): use a larger maximum area or a smaller angle bound")
    if status == _refine.INTERRUPTED:
        raise KeyboardInterrupt
    raise RuntimeError("refinement exceeded its safety budget of Steiner points; please report this input")
