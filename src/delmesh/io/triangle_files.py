"""Reading and writing the plain-text file formats of J.R. Shewchuk's Triangle.

Every format is a sequence of whitespace-separated numbers. A ``#`` starts a
comment that runs to the end of its line; blank lines and comment lines may
appear anywhere. Each file opens with a header line of counts, followed by one
line per item, and every item line starts with the item's own number. Items
are numbered consecutively from 0 or from 1. The number of the first vertex of
a ``.node`` (or ``.poly``) file fixes the file's *base*: vertex references in
the companion ``.ele``, ``.poly``, ``.edge`` files are counted from that base.

Formats (``[...]`` marks optional columns, present when the header says so):

``.node``  vertices.
    header ``<n> [<dim = 2> [<n attributes> [<markers 0|1>]]]`` (missing header
    fields default to 2, 0, 0); then ``n`` lines
    ``<vertex #> <x> <y> [attribute ...] [marker]``.
``.poly``  a planar straight line graph.
    a ``.node`` section (its vertex count may be 0, meaning the vertices live in
    the ``.node`` file of the same stem); then ``<k> [<markers 0|1>]`` and ``k``
    lines ``<segment #> <endpoint> <endpoint> [marker]``; then, optionally,
    ``<h>`` and ``h`` lines ``<hole #> <x> <y>``; then, optionally,
    ``<r>`` and ``r`` lines ``<region #> <x> <y> <attribute> [<max area>]``.
    A region line with a single value after ``x y`` uses that value as both
    the attribute and the area bound. A negative area bound means "no
    constraint" (Triangle's convention); readers never produce NaN.
``.ele``  triangles.
    header ``<m> [<nodes per triangle 3|6> [<n attributes>]]``; then ``m``
    lines ``<triangle #> <v1> <v2> <v3> [<v4> <v5> <v6>] [attribute ...]``.
    The first three vertices are the corners, counter-clockwise; with six,
    vertices 4, 5, 6 are the midpoints of the edges opposite corners 1, 2, 3.
``.area``  per-triangle area bounds for refinement.
    header ``<m>``; then ``m`` lines ``<triangle #> <max area>``. A bound that
    is negative (and in effect also zero) leaves its triangle unconstrained.
``.edge``  edges.
    header ``<e> [<markers 0|1>]``; then ``e`` lines
    ``<edge #> <endpoint> <endpoint> [marker]``.
``.neigh``  triangle neighbours.
    header ``<m> [3]``; then ``m`` lines ``<triangle #> <n1> <n2> <n3>``, where
    neighbour ``i`` is across from corner ``i`` and ``-1`` means "none" (the
    triangle lies on the outer boundary), whatever the base.
``.v.node`` / ``.v.edge``  a Voronoi diagram.
    ``.v.node`` is an ordinary ``.node`` file of Voronoi vertices (no markers).
    ``.v.edge`` is an ``.edge`` file without markers in which an infinite ray is
    written ``<edge #> <endpoint> -1 <direction x> <direction y>``.

This module is stricter than Triangle itself: a file whose numbers do not
match its header (too few or too many values on a line, a missing or extra
item, items numbered out of sequence or not from 0 or 1, an index out of
range, a negative count, a value that is NaN, infinite or too large for a
float64, anything that is not a decimal number, a non-integer where an
integer belongs) raises :class:`~delmesh.errors.TriangleFileError`, whose
message names the file and the 1-based line. An integer may be written as an
integral decimal ("3.0", "1e2"). Missing trailing header fields take
Triangle's defaults. Each list (vertices, segments, holes, regions,
triangles, edges) may start at 0 or 1 independently; the vertices' start is
the base for vertex references. Nothing here imports Triangle.

Conventions of the returned arrays: coordinates, attributes and areas are
``float64``; indices and markers are ``int32``; every index is **zero-based**
(with ``-1`` kept for "no neighbour" and for the missing end of a Voronoi
ray); the file's base is returned as ``first_index`` so that a writer can
number its output the same way. Writers print floats with ``%.17g`` so that
every ``float64`` survives a round trip exactly, and replace their target
atomically (a temporary file in the same directory, then :func:`os.replace`).
"""

from __future__ import annotations

import math
import os
import re
import uuid
import warnings
from dataclasses import dataclass
from typing import Callable, Iterator, Sequence, Union

import numpy as np

from delmesh import inputs
from delmesh.errors import InvalidInputError, TriangleFileError

__all__ = [
    "NodeData",
    "PolyData",
    "EleData",
    "EdgeData",
    "VoronoiData",
    "read_node",
    "read_poly",
    "read_ele",
    "read_area",
    "read_edge",
    "read_neigh",
    "read_voronoi",
    "parse_node",
    "parse_poly",
    "parse_ele",
    "parse_area",
    "parse_edge",
    "parse_neigh",
    "parse_voronoi",
    "format_node",
    "format_poly",
    "format_ele",
    "format_area",
    "format_edge",
    "format_neigh",
    "format_voronoi",
    "format_off",
    "write_node",
    "write_poly",
    "write_ele",
    "write_area",
    "write_edge",
    "write_neigh",
    "write_voronoi",
    "output_stem",
    "as_dict",
    "resolve_input",
    "read_input",
    "read_mesh_input",
]

PathLike = Union[str, "os.PathLike[str]"]


# --------------------------------------------------------------------------
# Result types
# --------------------------------------------------------------------------


@dataclass
class NodeData:
    """Contents of a ``.node`` file.

    points: (n, 2) float64; attributes: (n, na) float64 (na may be 0);
    markers: (n,) int32, or None when the file has no marker column;
    first_index: 0 or 1, the number of the file's first vertex.
    """

    points: np.ndarray
    attributes: np.ndarray
    markers: np.ndarray | None
    first_index: int


@dataclass
class PolyData:
    """Contents of a ``.poly`` file (vertices possibly taken from the ``.node`` beside it).

    points: (n, 2) float64; point_attributes: (n, na) float64;
    point_markers: (n,) int32 or None; segments: (k, 2) int32, zero-based;
    segment_markers: (k,) int32 or None; holes: (h, 2) float64;
    regions: (r, 4) float64 rows ``[x, y, attribute, max_area]`` where a
    negative ``max_area`` means "no area constraint" (Triangle's convention);
    first_index: 0 or 1, the base of the vertex numbering.
    """

    points: np.ndarray
    point_attributes: np.ndarray
    point_markers: np.ndarray | None
    segments: np.ndarray
    segment_markers: np.ndarray | None
    holes: np.ndarray
    regions: np.ndarray
    first_index: int


@dataclass
class EleData:
    """Contents of an ``.ele`` file.

    triangles: (m, 3) or (m, 6) int32, zero-based vertex indices;
    attributes: (m, na) float64; first_index: the base used to convert the
    file's vertex references to zero-based indices.
    """

    triangles: np.ndarray
    attributes: np.ndarray
    first_index: int = 1


@dataclass
class EdgeData:
    """Contents of an ``.edge`` file.

    edges: (e, 2) int32, zero-based; markers: (e,) int32 or None;
    first_index: the base used for the vertex references.
    """

    edges: np.ndarray
    markers: np.ndarray | None
    first_index: int = 1


@dataclass
class VoronoiData:
    """A Voronoi diagram read from ``stem.v.node`` and ``stem.v.edge``.

    vertices: (nv, 2) float64; edges: (e, 2) int32, zero-based, whose second
    entry is -1 for an infinite ray; ray_directions: (e, 2) float64, the
    direction of each ray and ``(0, 0)`` on the rows of finite edges;
    vertex_attributes: (nv, na) float64; first_index: base of the files.

    Iterating yields ``vertices, edges, ray_directions``, so
    ``v, e, d = read_voronoi(stem)`` works.
    """

    vertices: np.ndarray
    edges: np.ndarray
    ray_directions: np.ndarray
    vertex_attributes: np.ndarray
    first_index: int = 1

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.vertices, self.edges, self.ray_directions))


# --------------------------------------------------------------------------
# Low-level reading
# --------------------------------------------------------------------------
#
# Every section is read in one of two ways. The fast way hands the section's
# lines to numpy in one go and then checks the result with array operations;
# it gives up (returns None) at the first thing it does not like. The careful
# way goes line by line and token by token, and is the one that raises the
# precise error. Both produce identical arrays for a valid file, so the fast
# way is only an optimisation; ``_FAST = False`` switches it off (the tests
# run both).

_FAST = True

_INT_RE = re.compile(r"[+-]?[0-9]+\Z")
_FLOAT_RE = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_NONFINITE_RE = re.compile(r"[+-]?(?:nan|inf|infinity)\Z", re.IGNORECASE)
# Characters of plain decimal numbers and the blanks between them. A section
# made only of these is parsed by numpy exactly as float() would parse it.
_PLAIN_CHARS = re.compile(r"[0-9eE+\-. \t\f\v\r]*")
_INT32_MIN = -(2**31)
_INT32_MAX = 2**31 - 1


def _plural_word(count: int, singular: str, plural: str) -> str:
    return f"{count} {singular if count == 1 else plural}"


def _plural(count: int, word: str) -> str:
    return _plural_word(count, word, word + "s")


class _Lines:
    """The data lines of one file: comments and blank lines removed, line numbers kept."""

    def __init__(self, text: str, name: str):
        self.name = name
        if text.startswith("\ufeff"):
            text = text[1:]
        raw = text.split("\n")
        if raw and raw[-1] == "":
            raw.pop()
        self.last_line = max(len(raw), 1)
        if "#" in text:
            raw = [line.partition("#")[0] for line in raw]
        stripped = [line.strip() for line in raw]
        # Data lines only: their text and their 1-based line numbers.
        self.texts = [line for line in stripped if line]
        self.numbers = [number for number, line in enumerate(stripped, start=1) if line]
        self.pos = 0

    # -- errors -------------------------------------------------------------
    def error(self, message: str, line: int | None) -> TriangleFileError:
        return TriangleFileError(message, path=self.name, line=line)

    # -- navigation ---------------------------------------------------------
    def at_end(self) -> bool:
        return self.pos >= len(self.texts)

    def remaining(self) -> int:
        return len(self.texts) - self.pos

    def room(self, count: int) -> int:
        """How many rows to allocate for ``count`` items (never more than the file holds)."""
        return min(count, self.remaining())

    def next(self, eof_message: str) -> tuple[int, list[str]]:
        if self.pos >= len(self.texts):
            raise self.error(eof_message, self.last_line)
        pos = self.pos
        self.pos += 1
        return self.numbers[pos], self.texts[pos].split()

    def peek(self) -> tuple[int, list[str]]:
        return self.numbers[self.pos], self.texts[self.pos].split()

    def expect_end(self, what: str) -> None:
        if self.pos < len(self.texts):
            raise self.error(
                f"unexpected data after {what}: {self.texts[self.pos]!r}", self.numbers[self.pos]
            )

    def expect_end_of_items(self, count: int, singular: str, plural: str) -> None:
        self.expect_end(f"the {_plural_word(count, singular, plural)} the header declares")

    # -- number conversion (careful path) -----------------------------------
    def int_(self, token: str, line: int, what: str) -> int:
        if _INT_RE.match(token):
            return int(token)
        if _FLOAT_RE.match(token):
            # Integral values written as decimals ("3.0", "1e2") are accepted.
            value = float(token)
            if math.isfinite(value) and value == math.floor(value):
                return int(value)
            raise self.error(f"{what} must be an integer, got {token!r}", line)
        if _NONFINITE_RE.match(token):
            raise self.error(f"{what} must be an integer, got {token!r}", line)
        raise self.error(f"not a number: {token!r} (expected {what})", line)

    def float_(self, token: str, line: int, what: str) -> float:
        if _FLOAT_RE.match(token):
            value = float(token)
            if not math.isfinite(value):
                raise self.error(f"{what} is too large for a float64: {token!r}", line)
            return value
        if _NONFINITE_RE.match(token):
            raise self.error(f"{what} is not finite: {token!r}", line)
        raise self.error(f"not a number: {token!r} (expected {what})", line)

    def count(self, token: str, line: int, what: str) -> int:
        value = self.int_(token, line, what)
        if value < 0:
            raise self.error(f"negative {what}: {value}", line)
        return value

    def flag(self, token: str, line: int, what: str) -> int:
        value = self.int_(token, line, what)
        if value not in (0, 1):
            raise self.error(f"{what} must be 0 or 1, got {value}", line)
        return value

    def marker(self, token: str, line: int) -> int:
        value = self.int_(token, line, "boundary marker")
        if not (_INT32_MIN <= value <= _INT32_MAX):
            raise self.error(f"boundary marker {value} does not fit in 32 bits", line)
        return value

    def fields(self, tokens: list[str], line: int, expected: int | Sequence[int], desc: str) -> None:
        allowed = (expected,) if isinstance(expected, int) else tuple(expected)
        if len(tokens) not in allowed:
            want = " or ".join(str(a) for a in allowed)
            noun = "number" if allowed == (1,) else "numbers"
            raise self.error(f"expected {want} {noun}, got {len(tokens)} ({desc})", line)

    def header(self, kind: str, max_fields: int, names: str) -> tuple[int, list[str]]:
        line, tokens = self.next(f"file holds no data: the {kind} header line is missing")
        if len(tokens) > max_fields:
            raise self.error(
                f"expected at most {max_fields} numbers in the {kind} header "
                f"({names}), got {len(tokens)}",
                line,
            )
        return line, tokens

    # -- fast path -----------------------------------------------------------
    def table(self, count: int, widths: Sequence[int]) -> np.ndarray | None:
        """The next ``count`` lines as a (count, width) float64 array, or None.

        None means "use the careful path": the fast path is off, a line holds
        something other than a plain decimal number, the lines differ in
        length, a value is not finite, or the items are not numbered
        consecutively from 0 or 1. Does not advance; see :meth:`skip`.
        """
        if not _FAST or count == 0 or self.remaining() < count:
            return None
        texts = self.texts[self.pos:self.pos + count]
        if _PLAIN_CHARS.fullmatch(" ".join(texts)) is None:
            return None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                table = np.loadtxt(texts, dtype=np.float64, comments=None, ndmin=2)
        except ValueError:
            return None
        if table.shape[0] != count or table.shape[1] not in widths:
            return None
        if not np.isfinite(table).all():
            return None
        first = table[0, 0]
        if first not in (0.0, 1.0) or not np.array_equal(table[:, 0], first + np.arange(count)):
            return None
        return table

    def skip(self, count: int) -> None:
        self.pos += count


def _integers(values: np.ndarray, low: float = _INT32_MIN, high: float = _INT32_MAX) -> np.ndarray | None:
    """float64 values as int32 if all are integral and within [low, high], else None."""
    if values.size == 0:
        return values.astype(np.int32)
    if not np.array_equal(values, np.floor(values)):
        return None
    if values.min() < low or values.max() > high:
        return None
    return values.astype(np.int32)


def _index_bounds(base: int, count: int | None) -> tuple[float, float]:
    high = _INT32_MAX + base if count is None else base + count - 1
    return float(base), float(min(high, _INT32_MAX + base))


class _Numbering:
    """Checks that items are numbered consecutively from 0 or 1 (careful path)."""

    def __init__(self, lines: _Lines, kind: str):
        self.lines = lines
        self.kind = kind
        self.first: int | None = None
        self.expected = 0

    def check(self, token: str, line: int) -> int:
        value = self.lines.int_(token, line, f"{self.kind} number")
        if self.first is None:
            if value not in (0, 1):
                raise self.lines.error(
                    f"first {self.kind} must be numbered 0 or 1, got {value}", line
                )
            self.first = value
        elif value != self.expected:
            if self.first <= value < self.expected:
                raise self.lines.error(
                    f"duplicate {self.kind} number {value} (expected {self.expected})", line
                )
            raise self.lines.error(
                f"{self.kind} number {value} is not consecutive (expected {self.expected})",
                line,
            )
        self.expected = value + 1
        return value


def _index(lines: _Lines, token: str, line: int, base: int, count: int | None,
           what: str = "vertex index", allow_minus_one: bool = False) -> int:
    """One index of the careful path, converted to zero-based."""
    value = lines.int_(token, line, what)
    if allow_minus_one and value == -1:
        return -1
    if count is None:
        if value < base:
            raise lines.error(
                f"{what} {value} out of range {base}.. (indices are counted from {base})", line
            )
    elif not (base <= value < base + count):
        if count == 0:
            raise lines.error(f"{what} {value} out of range (there is nothing to refer to)", line)
        raise lines.error(f"{what} {value} out of range {base}..{base + count - 1}", line)
    if value - base > _INT32_MAX:
        raise lines.error(f"{what} {value} is too large", line)
    return value - base


def _read_text(path: PathLike) -> tuple[str, str]:
    name = os.fspath(path)
    try:
        with open(name, "rb") as handle:
            data = handle.read()
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise TriangleFileError(f"cannot read file: {reason}", path=name) from exc
    return data.decode("utf-8", errors="replace"), name


def _base(first_index: int | None, optional: bool = False) -> int | None:
    """The first index of a file's numbering, 0 or 1 (None too, if optional: unknown)."""
    if first_index is None and optional:
        return None
    if isinstance(first_index, bool) or first_index not in (0, 1):
        raise InvalidInputError(f"first_index must be 0 or 1, got {first_index!r}")
    return int(first_index)


# --------------------------------------------------------------------------
# Section parsers
# --------------------------------------------------------------------------


def _parse_node_header(lines: _Lines, kind: str = ".node") -> tuple[int, int, int, int]:
    line, tokens = lines.header(kind, 4, "vertices, dimension, attributes, boundary markers")
    n = lines.count(tokens[0], line, "vertex count")
    dim = lines.int_(tokens[1], line, "dimension") if len(tokens) > 1 else 2
    if dim != 2:
        raise lines.error(f"dimension must be 2, got {dim}", line)
    na = lines.count(tokens[2], line, "attribute count") if len(tokens) > 2 else 0
    nb = lines.flag(tokens[3], line, "boundary marker count") if len(tokens) > 3 else 0
    return line, n, na, nb


def _parse_vertices(lines: _Lines, n: int, na: int, nb: int) -> NodeData:
    width = 3 + na + nb
    table = lines.table(n, (width,))
    if table is not None:
        markers = _integers(table[:, 3 + na]) if nb else None
        if not nb or markers is not None:
            lines.skip(n)
            return NodeData(
                np.ascontiguousarray(table[:, 1:3]),
                np.ascontiguousarray(table[:, 3:3 + na]),
                markers,
                int(table[0, 0]),
            )
    desc = "vertex number, x, y"
    if na:
        desc += ", " + _plural(na, "attribute")
    if nb:
        desc += ", boundary marker"
    size = lines.room(n)
    if size:
        # Check the first line's width before allocating, so that an absurd
        # attribute count in the header cannot exhaust memory.
        line, tokens = lines.peek()
        lines.fields(tokens, line, width, desc)
    points = np.empty((size, 2), dtype=np.float64)
    attributes = np.empty((size, na), dtype=np.float64)
    markers = np.empty(size, dtype=np.int32) if nb else None
    numbering = _Numbering(lines, "vertex")
    for i in range(n):
        line, tokens = lines.next(f"file ends after {i} of {_plural_word(n, 'vertex', 'vertices')}")
        lines.fields(tokens, line, width, desc)
        numbering.check(tokens[0], line)
        points[i, 0] = lines.float_(tokens[1], line, "x coordinate")
        points[i, 1] = lines.float_(tokens[2], line, "y coordinate")
        for j in range(na):
            attributes[i, j] = lines.float_(tokens[3 + j], line, "attribute")
        if markers is not None:
            markers[i] = lines.marker(tokens[3 + na], line)
    first = numbering.first if numbering.first is not None else 1
    return NodeData(points, attributes, markers, first)


def _node_from_lines(lines: _Lines) -> NodeData:
    _, n, na, nb = _parse_node_header(lines)
    data = _parse_vertices(lines, n, na, nb)
    lines.expect_end_of_items(n, "vertex", "vertices")
    return data


def _parse_segments(lines: _Lines, k: int, sb: int, base: int, npts: int
                    ) -> tuple[np.ndarray, np.ndarray | None]:
    table = lines.table(k, (3 + sb,))
    if table is not None:
        low, high = _index_bounds(base, npts)
        ends = _integers(table[:, 1:3], low, high)
        markers = _integers(table[:, 3]) if sb else None
        if ends is not None and (not sb or markers is not None):
            lines.skip(k)
            return ends - np.int32(base), markers
    segments = np.empty((lines.room(k), 2), dtype=np.int32)
    markers = np.empty(lines.room(k), dtype=np.int32) if sb else None
    desc = "segment number, endpoint, endpoint" + (", boundary marker" if sb else "")
    numbering = _Numbering(lines, "segment")
    for i in range(k):
        line, tokens = lines.next(f"file ends after {i} of {_plural(k, 'segment')}")
        lines.fields(tokens, line, 3 + sb, desc)
        numbering.check(tokens[0], line)
        segments[i, 0] = _index(lines, tokens[1], line, base, npts)
        segments[i, 1] = _index(lines, tokens[2], line, base, npts)
        if markers is not None:
            markers[i] = lines.marker(tokens[3], line)
    return segments, markers


def _parse_holes(lines: _Lines, h: int) -> np.ndarray:
    table = lines.table(h, (3,))
    if table is not None:
        lines.skip(h)
        return np.ascontiguousarray(table[:, 1:3])
    holes = np.empty((lines.room(h), 2), dtype=np.float64)
    numbering = _Numbering(lines, "hole")
    for i in range(h):
        line, tokens = lines.next(f"file ends after {i} of {_plural(h, 'hole')}")
        lines.fields(tokens, line, 3, "hole number, x, y")
        numbering.check(tokens[0], line)
        holes[i, 0] = lines.float_(tokens[1], line, "x coordinate")
        holes[i, 1] = lines.float_(tokens[2], line, "y coordinate")
    return holes


def _parse_regions(lines: _Lines, r: int) -> np.ndarray:
    table = lines.table(r, (4, 5))
    if table is not None:
        lines.skip(r)
        regions = np.empty((r, 4), dtype=np.float64)
        regions[:, :3] = table[:, 1:4]
        regions[:, 3] = table[:, 4] if table.shape[1] == 5 else table[:, 3]
        return regions
    regions = np.empty((lines.room(r), 4), dtype=np.float64)
    numbering = _Numbering(lines, "region")
    for i in range(r):
        line, tokens = lines.next(f"file ends after {i} of {_plural(r, 'region')}")
        lines.fields(tokens, line, (4, 5), "region number, x, y, attribute, optional maximum area")
        numbering.check(tokens[0], line)
        regions[i, 0] = lines.float_(tokens[1], line, "x coordinate")
        regions[i, 1] = lines.float_(tokens[2], line, "y coordinate")
        regions[i, 2] = lines.float_(tokens[3], line, "regional attribute")
        if len(tokens) == 5:
            regions[i, 3] = lines.float_(tokens[4], line, "maximum area")
        else:
            # One value after x y serves as both the attribute and the area bound.
            regions[i, 3] = regions[i, 2]
    return regions


def _section_count(lines: _Lines, what: str) -> int:
    line, tokens = lines.next("")
    lines.fields(tokens, line, 1, what)
    return lines.count(tokens[0], line, what)


def _poly_from_lines(lines: _Lines, load_nodes: Callable[[int], NodeData]) -> PolyData:
    header_line, n, na, nb = _parse_node_header(lines, ".poly")
    nodes = load_nodes(header_line) if n == 0 else _parse_vertices(lines, n, na, nb)
    base = nodes.first_index
    npts = nodes.points.shape[0]

    line, tokens = lines.next("file ends before the segment header line")
    if len(tokens) > 2:
        raise lines.error(
            "expected at most 2 numbers in the segment header (segments, boundary markers), "
            f"got {len(tokens)}",
            line,
        )
    k = lines.count(tokens[0], line, "segment count")
    sb = lines.flag(tokens[1], line, "segment boundary marker count") if len(tokens) > 1 else 0
    segments, segment_markers = _parse_segments(lines, k, sb, base, npts)

    holes = np.empty((0, 2), dtype=np.float64)
    regions = np.empty((0, 4), dtype=np.float64)
    if not lines.at_end():
        holes = _parse_holes(lines, _section_count(lines, "hole count"))
    if not lines.at_end():
        regions = _parse_regions(lines, _section_count(lines, "region count"))
    lines.expect_end("the regions section")
    return PolyData(
        points=nodes.points,
        point_attributes=nodes.attributes,
        point_markers=nodes.markers,
        segments=segments,
        segment_markers=segment_markers,
        holes=holes,
        regions=regions,
        first_index=base,
    )


def _collect(lines: _Lines, count: int, width: int | Sequence[int], kind: str, plural: str,
             desc: str) -> tuple[list[tuple[int, list[str]]], int]:
    """Careful path: the next ``count`` item lines, checked for width and numbering."""
    rows = []
    numbering = _Numbering(lines, kind)
    for i in range(count):
        line, tokens = lines.next(f"file ends after {i} of {_plural_word(count, kind, plural)}")
        lines.fields(tokens, line, width, desc)
        numbering.check(tokens[0], line)
        rows.append((line, tokens))
    return rows, (numbering.first if numbering.first is not None else 1)


def _ele_from_lines(lines: _Lines, first_index: int | None, num_points: int | None) -> EleData:
    _base(first_index, optional=True)
    line, tokens = lines.header(".ele", 3, "triangles, nodes per triangle, attributes")
    m = lines.count(tokens[0], line, "triangle count")
    corners = lines.int_(tokens[1], line, "nodes per triangle") if len(tokens) > 1 else 3
    if corners not in (3, 6):
        raise lines.error(f"nodes per triangle must be 3 or 6, got {corners}", line)
    na = lines.count(tokens[2], line, "attribute count") if len(tokens) > 2 else 0
    width = 1 + corners + na

    table = lines.table(m, (width,))
    if table is not None:
        base = int(table[0, 0]) if first_index is None else first_index
        low, high = _index_bounds(base, num_points)
        tris = _integers(table[:, 1:1 + corners], low, high)
        if tris is not None:
            lines.skip(m)
            lines.expect_end_of_items(m, "triangle", "triangles")
            return EleData(
                tris - np.int32(base), np.ascontiguousarray(table[:, 1 + corners:]), base
            )

    desc = f"triangle number, {corners} vertices"
    if na:
        desc += ", " + _plural(na, "attribute")
    rows, numbered_from = _collect(lines, m, width, "triangle", "triangles", desc)
    lines.expect_end_of_items(m, "triangle", "triangles")
    base = numbered_from if first_index is None else first_index
    triangles = np.empty((m, corners), dtype=np.int32)
    attributes = np.empty((m, na), dtype=np.float64)
    for i, (line, tokens) in enumerate(rows):
        for j in range(corners):
            triangles[i, j] = _index(lines, tokens[1 + j], line, base, num_points)
        for j in range(na):
            attributes[i, j] = lines.float_(tokens[1 + corners + j], line, "attribute")
    return EleData(triangles, attributes, base)


def _area_from_lines(lines: _Lines) -> np.ndarray:
    line, tokens = lines.header(".area", 1, "triangles")
    m = lines.count(tokens[0], line, "triangle count")
    table = lines.table(m, (2,))
    if table is not None:
        lines.skip(m)
        areas = np.ascontiguousarray(table[:, 1])
    else:
        rows, _ = _collect(lines, m, 2, "triangle", "triangles", "triangle number, maximum area")
        areas = np.empty(m, dtype=np.float64)
        for i, (line, tokens) in enumerate(rows):
            areas[i] = lines.float_(tokens[1], line, "maximum area")
    lines.expect_end_of_items(m, "triangle", "triangles")
    return areas


def _edge_from_lines(lines: _Lines, first_index: int | None, num_points: int | None) -> EdgeData:
    _base(first_index, optional=True)
    line, tokens = lines.header(".edge", 2, "edges, boundary markers")
    e = lines.count(tokens[0], line, "edge count")
    nb = lines.flag(tokens[1], line, "boundary marker count") if len(tokens) > 1 else 0

    table = lines.table(e, (3 + nb,))
    if table is not None:
        base = int(table[0, 0]) if first_index is None else first_index
        low, high = _index_bounds(base, num_points)
        ends = _integers(table[:, 1:3], low, high)
        markers = _integers(table[:, 3]) if nb else None
        if ends is not None and (not nb or markers is not None):
            lines.skip(e)
            lines.expect_end_of_items(e, "edge", "edges")
            return EdgeData(ends - np.int32(base), markers, base)

    desc = "edge number, endpoint, endpoint" + (", boundary marker" if nb else "")
    rows, numbered_from = _collect(lines, e, 3 + nb, "edge", "edges", desc)
    lines.expect_end_of_items(e, "edge", "edges")
    base = numbered_from if first_index is None else first_index
    edges = np.empty((e, 2), dtype=np.int32)
    markers = np.empty(e, dtype=np.int32) if nb else None
    for i, (line, tokens) in enumerate(rows):
        edges[i, 0] = _index(lines, tokens[1], line, base, num_points)
        edges[i, 1] = _index(lines, tokens[2], line, base, num_points)
        if markers is not None:
            markers[i] = lines.marker(tokens[3], line)
    return EdgeData(edges, markers, base)


def _neigh_from_lines(lines: _Lines, first_index: int | None) -> np.ndarray:
    _base(first_index, optional=True)
    line, tokens = lines.header(".neigh", 2, "triangles, neighbours per triangle")
    m = lines.count(tokens[0], line, "triangle count")
    if len(tokens) > 1:
        per = lines.int_(tokens[1], line, "neighbours per triangle")
        if per != 3:
            raise lines.error(f"neighbours per triangle must be 3, got {per}", line)

    table = lines.table(m, (4,))
    if table is not None:
        base = int(table[0, 0]) if first_index is None else first_index
        values = table[:, 1:4]
        valid = (values == -1) | ((values >= base) & (values < base + m))
        result = _integers(values, -1, base + m - 1)
        if result is not None and valid.all():
            lines.skip(m)
            lines.expect_end_of_items(m, "triangle", "triangles")
            return np.where(result == -1, np.int32(-1), result - np.int32(base)).astype(np.int32)

    rows, numbered_from = _collect(lines, m, 4, "triangle", "triangles", "triangle number, 3 neighbours")
    lines.expect_end_of_items(m, "triangle", "triangles")
    base = numbered_from if first_index is None else first_index
    neighbors = np.empty((m, 3), dtype=np.int32)
    for i, (line, tokens) in enumerate(rows):
        for j in range(3):
            neighbors[i, j] = _index(
                lines, tokens[1 + j], line, base, m, what="neighbour index", allow_minus_one=True
            )
    return neighbors


def _vedge_fast(lines: _Lines, e: int, base: int, nv: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Fast path for .v.edge, whose lines have 3 (finite edge) or 5 (ray) numbers."""
    if not _FAST or e == 0 or lines.remaining() < e:
        return None
    texts = lines.texts[lines.pos:lines.pos + e]
    if _PLAIN_CHARS.fullmatch(" ".join(texts)) is None:
        return None
    widths = np.fromiter((len(t.split()) for t in texts), dtype=np.int64, count=e)
    table = np.zeros((e, 5), dtype=np.float64)
    for width in (3, 5):
        chosen = np.flatnonzero(widths == width)
        if chosen.size == 0:
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                part = np.loadtxt([texts[i] for i in chosen], dtype=np.float64,
                                  comments=None, ndmin=2)
        except ValueError:
            return None
        table[chosen, :width] = part
    if not ((widths == 3) | (widths == 5)).all() or not np.isfinite(table).all():
        return None
    first = table[0, 0]
    if first not in (0.0, 1.0) or not np.array_equal(table[:, 0], first + np.arange(e)):
        return None
    rays = widths == 5
    low, high = _index_bounds(base, nv)
    starts = _integers(table[:, 1], low, high)
    second = table[:, 2]
    if starts is None or not (second[rays] == -1).all():
        return None
    ends = _integers(second[~rays], low, high)
    if ends is None:
        return None
    edges = np.empty((e, 2), dtype=np.int32)
    edges[:, 0] = starts - np.int32(base)
    edges[rays, 1] = -1
    edges[~rays, 1] = ends - np.int32(base)
    directions = np.where(rays[:, None], table[:, 3:5], 0.0)
    lines.skip(e)
    return edges, directions


def _vedge_from_lines(lines: _Lines, base: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    line, tokens = lines.header(".v.edge", 2, "edges, boundary markers")
    e = lines.count(tokens[0], line, "edge count")
    if len(tokens) > 1 and lines.flag(tokens[1], line, "boundary marker count"):
        raise lines.error("Voronoi edge files have no boundary markers (the header says 1)", line)
    fast = _vedge_fast(lines, e, base, nv)
    if fast is not None:
        lines.expect_end_of_items(e, "edge", "edges")
        return fast
    rows, _ = _collect(
        lines, e, (3, 5), "edge", "edges",
        "edge number, endpoint, endpoint; or, for a ray, edge number, endpoint, -1, "
        "direction x, direction y",
    )
    lines.expect_end_of_items(e, "edge", "edges")
    edges = np.empty((e, 2), dtype=np.int32)
    directions = np.zeros((e, 2), dtype=np.float64)
    for i, (line, tokens) in enumerate(rows):
        edges[i, 0] = _index(lines, tokens[1], line, base, nv)
        second = lines.int_(tokens[2], line, "vertex index")
        if len(tokens) == 5:
            if second != -1:
                raise lines.error(
                    "a ray (a line with a direction) must have -1 as its second endpoint, "
                    f"got {second}",
                    line,
                )
            edges[i, 1] = -1
            directions[i, 0] = lines.float_(tokens[3], line, "direction x")
            directions[i, 1] = lines.float_(tokens[4], line, "direction y")
        else:
            if second == -1:
                raise lines.error("a ray (second endpoint -1) needs a direction x y", line)
            edges[i, 1] = _index(lines, tokens[2], line, base, nv)
    return edges, directions


# --------------------------------------------------------------------------
# Public readers
# --------------------------------------------------------------------------


def parse_node(text: str, name: str = "<string>") -> NodeData:
    """Parse the text of a ``.node`` file; ``name`` is used in error messages.

    Returns :class:`NodeData` (points (n,2) float64, attributes (n,na) float64,
    markers (n,) int32 or None, first_index 0 or 1).
    """
    return _node_from_lines(_Lines(text, name))


def read_node(path: PathLike) -> NodeData:
    """Read a ``.node`` file (str or pathlib.Path). See :func:`parse_node`."""
    text, name = _read_text(path)
    return parse_node(text, name)


def parse_poly(text: str, name: str = "<string>", nodes: NodeData | None = None) -> PolyData:
    """Parse the text of a ``.poly`` file; ``name`` is used in error messages.

    If the file declares 0 vertices, they must be supplied as ``nodes`` (the
    parsed ``.node`` file that goes with it); :func:`read_poly` does this by
    itself. Returns :class:`PolyData`; segments are zero-based int32 (k,2),
    regions (r,4) float64 rows ``[x, y, attribute, max_area]``.
    """

    def load(line: int) -> NodeData:
        if nodes is None:
            raise TriangleFileError(
                "the .poly declares 0 vertices, so they belong in a separate .node "
                "file, and none was given",
                path=name,
                line=line,
            )
        return nodes

    return _poly_from_lines(_Lines(text, name), load)


def read_poly(path: PathLike) -> PolyData:
    """Read a ``.poly`` file (str or pathlib.Path).

    When its vertex count is 0, the vertices (with their attributes, markers
    and base) are read from the ``.node`` file of the same stem in the same
    directory (``x.poly`` -> ``x.node``). The holes and regions sections may
    be absent at the end of the file. Returns :class:`PolyData`.
    """
    text, name = _read_text(path)

    def load(line: int) -> NodeData:
        node_path = _sibling(name, ".node")
        if not os.path.exists(node_path):
            raise TriangleFileError(
                f"the .poly declares 0 vertices, so they are read from {node_path}, "
                "which does not exist",
                path=name,
                line=line,
            )
        return read_node(node_path)

    return _poly_from_lines(_Lines(text, name), load)


def parse_ele(text: str, name: str = "<string>", first_index: int | None = None,
              *, num_points: int | None = None) -> EleData:
    """Parse the text of an ``.ele`` file.

    ``first_index`` is the base of the vertex numbering (that of the matching
    ``.node`` file); when None it is taken from the number of the first
    triangle. ``num_points``, when given, bounds the vertex references.
    Returns :class:`EleData` with triangles (m,3) or (m,6) int32 zero-based
    and attributes (m,na) float64.
    """
    return _ele_from_lines(_Lines(text, name), first_index, num_points)


def read_ele(path: PathLike, first_index: int | None = None,
             *, num_points: int | None = None) -> EleData:
    """Read an ``.ele`` file (str or pathlib.Path). See :func:`parse_ele`."""
    text, name = _read_text(path)
    return parse_ele(text, name, first_index, num_points=num_points)


def parse_area(text: str, name: str = "<string>") -> np.ndarray:
    """Parse the text of an ``.area`` file into a (m,) float64 array.

    Values are returned as written; a bound <= 0 means "no constraint".
    """
    return _area_from_lines(_Lines(text, name))


def read_area(path: PathLike) -> np.ndarray:
    """Read an ``.area`` file (str or pathlib.Path) into a (m,) float64 array.

    A negative (or zero) bound leaves its triangle unconstrained, as in Triangle.
    """
    text, name = _read_text(path)
    return parse_area(text, name)


def parse_edge(text: str, name: str = "<string>", first_index: int | None = None,
               *, num_points: int | None = None) -> EdgeData:
    """Parse the text of an ``.edge`` file.

    Returns :class:`EdgeData`: edges (e,2) int32 zero-based, markers (e,)
    int32 or None. ``first_index`` as for :func:`parse_ele`.
    """
    return _edge_from_lines(_Lines(text, name), first_index, num_points)


def read_edge(path: PathLike, first_index: int | None = None,
              *, num_points: int | None = None) -> EdgeData:
    """Read an ``.edge`` file (str or pathlib.Path). See :func:`parse_edge`."""
    text, name = _read_text(path)
    return parse_edge(text, name, first_index, num_points=num_points)


def parse_neigh(text: str, name: str = "<string>", first_index: int | None = None) -> np.ndarray:
    """Parse the text of a ``.neigh`` file into a (m,3) int32 array.

    Entries are zero-based triangle indices; -1 (no neighbour) stays -1.
    ``first_index`` as for :func:`parse_ele`.
    """
    return _neigh_from_lines(_Lines(text, name), first_index)


def read_neigh(path: PathLike, first_index: int | None = None) -> np.ndarray:
    """Read a ``.neigh`` file (str or pathlib.Path). See :func:`parse_neigh`."""
    text, name = _read_text(path)
    return parse_neigh(text, name, first_index)


def parse_voronoi(node_text: str, edge_text: str, node_name: str = "<string>.v.node",
                  edge_name: str = "<string>.v.edge") -> VoronoiData:
    """Parse the texts of a ``.v.node`` and a ``.v.edge`` file.

    The edge file's vertex references use the base of the ``.v.node`` file.
    Returns :class:`VoronoiData`.
    """
    nodes = _node_from_lines(_Lines(node_text, node_name))
    edges, directions = _vedge_from_lines(
        _Lines(edge_text, edge_name), nodes.first_index, nodes.points.shape[0]
    )
    return VoronoiData(nodes.points, edges, directions, nodes.attributes, nodes.first_index)


def read_voronoi(stem: PathLike) -> VoronoiData:
    """Read ``stem.v.node`` and ``stem.v.edge`` (e.g. stem ``"dots.1"``).

    Returns :class:`VoronoiData`: vertices (nv,2) float64, edges (e,2) int32
    zero-based with -1 as the second entry of a ray, ray_directions (e,2)
    float64 (zeros for finite edges), vertex_attributes (nv,na) float64.
    """
    stem = os.fspath(stem)
    node_text, node_name = _read_text(stem + ".v.node")
    edge_text, edge_name = _read_text(stem + ".v.edge")
    return parse_voronoi(node_text, edge_text, node_name, edge_name)


def _sibling(path: str, extension: str) -> str:
    root, _ = os.path.splitext(path)
    return root + extension


# --------------------------------------------------------------------------
# Files as PyPI triangle's dicts (what the input layer, delmesh.inputs, takes)
# --------------------------------------------------------------------------


def as_dict(node: NodeData | None = None, ele: EleData | None = None, poly: PolyData | None = None,
            area: np.ndarray | None = None, edge: EdgeData | None = None, neigh: np.ndarray | None = None,
            voronoi: VoronoiData | None = None) -> dict[str, np.ndarray]:
    """PyPI triangle's dict of parsed files (any argument may be None): its keys, int32
    indices, (n, 1) int32 marker columns; absent sections leave their keys out. A
    Voronoi diagram gives ``edges`` (the finite ones), ``ray_origins`` and
    ``ray_directions``, as PyPI triangle's loader does."""
    def column(a, dtype):
        return np.ascontiguousarray(np.asarray(a).reshape(-1, 1), dtype=dtype)

    def int32(a):
        return np.ascontiguousarray(a, dtype=np.int32)

    out: dict[str, np.ndarray] = {}
    if poly is not None:
        if len(poly.points):
            out["vertices"] = poly.points
            if poly.point_attributes.shape[1]:
                out["vertex_attributes"] = poly.point_attributes
            if poly.point_markers is not None:
                out["vertex_markers"] = column(poly.point_markers, np.int32)
        if len(poly.segments):
            out["segments"] = int32(poly.segments)
            if poly.segment_markers is not None:
                out["segment_markers"] = column(poly.segment_markers, np.int32)
        if len(poly.holes):
            out["holes"] = poly.holes
        if len(poly.regions):
            out["regions"] = poly.regions
    if node is not None:
        out["vertices"] = node.points
        if node.attributes.shape[1]:
            out["vertex_attributes"] = node.attributes
        if node.markers is not None:
            out["vertex_markers"] = column(node.markers, np.int32)
    if ele is not None:
        out["triangles"] = int32(ele.triangles)
        if ele.attributes.shape[1]:
            out["triangle_attributes"] = ele.attributes
    if area is not None:
        out["triangle_max_area"] = column(area, np.float64)
    if edge is not None:
        out["edges"] = int32(edge.edges)
        if edge.markers is not None:
            out["edge_markers"] = column(edge.markers, np.int32)
    if neigh is not None:
        out["neighbors"] = int32(neigh)
    if voronoi is not None:
        rays = voronoi.edges[:, 1] < 0
        out["edges"] = int32(voronoi.edges[~rays])
        out["ray_origins"] = column(voronoi.edges[rays, 0], np.int32)
        out["ray_directions"] = np.ascontiguousarray(voronoi.ray_directions[rays])
    return out


def resolve_input(path: PathLike, pslg: bool = True) -> str:
    """The input file a name means, as Triangle resolves it: ``x.node`` and ``x.poly``
    name themselves; a bare ``x`` is ``x.poly`` with ``pslg`` (-p) and ``x.node``
    without, falling back to the other one, then to ``x`` itself."""
    name = os.fspath(path)
    if os.path.splitext(name)[1] not in (".node", ".poly"):
        for ext in (".poly", ".node") if pslg else (".node", ".poly"):
            if os.path.isfile(name + ext):
                return name + ext
    return name


def read_input(path: PathLike, pslg: bool = True) -> dict[str, np.ndarray]:
    """The PyPI-triangle dict (see :func:`as_dict`) of the input file ``path`` names (see
    :func:`resolve_input`): a ``.poly`` file's PSLG, or a ``.node`` file's vertices.
    Raises InvalidInputError if there is no such file, TriangleFileError if it is
    malformed."""
    name = resolve_input(path, pslg)
    if not os.path.exists(name):
        raise InvalidInputError(f"{os.fspath(path)}: no such file")
    if name.endswith(".poly"):
        return as_dict(poly=read_poly(name))
    return as_dict(node=read_node(name))


def read_mesh_input(path: PathLike, pslg: bool = False, areas: bool = False) -> dict[str, np.ndarray]:
    """For -r: the PyPI-triangle dict (see :func:`as_dict`) of the mesh ``x.node`` +
    ``x.ele`` (``path`` is ``x`` or one of ``x.node``, ``x.ele``, ``x.poly``,
    ``x.area``), with ``x.poly``'s segments and holes if ``pslg`` and it exists, and
    ``x.area``'s area bounds if ``areas`` (-a without a number: it must exist)."""
    stem = os.fspath(path)
    for ext in (".node", ".ele", ".poly", ".area"):
        if stem.endswith(ext):
            stem = stem[: -len(ext)]
    node = read_node(stem + ".node")
    ele = read_ele(stem + ".ele", first_index=node.first_index)
    out = as_dict(node=node, ele=EleData(ele.triangles[:, :3], ele.attributes, ele.first_index))  # (corners)
    if pslg and os.path.exists(stem + ".poly"):
        poly = read_poly(stem + ".poly")
        out.update({key: value for key, value in as_dict(poly=poly).items() if key in ("segments", "segment_markers",
                                                                                        "holes")})
    if areas:
        if not os.path.exists(stem + ".area"):
            raise InvalidInputError(f"-ra needs per-triangle areas: {stem}.area does not exist")
        bounds = read_area(stem + ".area")
        if len(bounds) != len(ele.triangles):
            raise InvalidInputError(f"{stem}.area has {len(bounds)} entries for {len(ele.triangles)} triangles")
        out["triangle_max_area"] = bounds
    return out


# --------------------------------------------------------------------------
# Formatting (text) and writing (atomic files)
# --------------------------------------------------------------------------
#
# Lines follow the layout of Triangle's own output: the item number right-
# aligned in four columns, then the values; floats as "%.17g", which is enough
# for every float64 to read back bit for bit.


def _markers_column(markers, n: int, name: str, noun: str) -> np.ndarray | None:
    """Markers to write, (n,) int64 that fit in 32 bits (the format's), or None (no column)."""
    if markers is None:
        return None
    arr = inputs.markers(markers, n, name, noun)
    inputs.fits_int32(arr, name)
    return arr


def _indices(values, name: str, widths: int | tuple[int, ...], count: int | None, noun: str,
             of: str = "vertex", low: int = 0) -> np.ndarray:
    """Index rows to write (see inputs.index_rows), within 32 bits."""
    arr = inputs.index_rows(values, name, widths, count, noun, of, low)
    inputs.fits_int32(arr, name)
    return arr


def _footer(command: str | None) -> list[str]:
    if command is None:
        return []
    return ["# Generated by delmesh" + (f" {command}" if command else "")]


def _rows(base: int, *columns: np.ndarray) -> list[list]:
    """Rows of [item number, values...] as Python numbers, ready for %-formatting."""
    n = columns[0].shape[0]
    if n == 0:
        return []
    parts = [np.arange(base, base + n, dtype=np.int64).reshape(n, 1).astype(object)]
    for column in columns:
        column = column.reshape(n, -1)
        if column.shape[1]:
            parts.append(column.astype(object))
    return np.concatenate(parts, axis=1).tolist()


def _item_lines(fmt: str, base: int, *columns: np.ndarray) -> list[str]:
    return [fmt % tuple(row) for row in _rows(base, *columns)]


def _vertex_lines(points: np.ndarray, attributes: np.ndarray, markers: np.ndarray | None,
                  base: int) -> list[str]:
    fmt = "%4d    %.17g  %.17g" + "  %.17g" * attributes.shape[1]
    columns = [points, attributes]
    if markers is not None:
        fmt += "    %d"
        columns.append(markers)
    return _item_lines(fmt, base, *columns)


def _join(lines: list[str]) -> str:
    return "\n".join(lines) + "\n"


def format_node(points, attributes=None, markers=None, first_index: int = 1,
                *, command: str | None = None) -> str:
    """Return the text of a ``.node`` file.

    points (n,2) float; attributes (n,na) float or None; markers (n,) int or
    None (None writes no marker column); vertices are numbered from
    ``first_index``. ``command``, if given, adds ``# Generated by delmesh <command>``.
    """
    base = _base(first_index)
    pts = inputs.coordinates(points, "points")
    n = pts.shape[0]
    attrs = inputs.attributes(attributes, n, "attributes", "vertex")
    marks = _markers_column(markers, n, "markers", "vertex")
    lines = [f"{n}  2  {attrs.shape[1]}  {0 if marks is None else 1}"]
    lines += _vertex_lines(pts, attrs, marks, base)
    lines += _footer(command)
    return _join(lines)


def format_ele(triangles, attributes=None, first_index: int = 1,
               *, command: str | None = None) -> str:
    """Return the text of an ``.ele`` file.

    triangles (m,3) or (m,6) zero-based ints (written + first_index);
    attributes (m,na) float or None.
    """
    base = _base(first_index)
    tri = _indices(triangles, "triangles", (3, 6), None, "triangle")
    m, corners = tri.shape
    attrs = inputs.attributes(attributes, m, "attributes", "triangle")
    lines = [f"{m}  {corners}  {attrs.shape[1]}"]
    fmt = "%4d   " + "  %4d" * corners + "  %.17g" * attrs.shape[1]
    lines += _item_lines(fmt, base, tri + base, attrs)
    lines += _footer(command)
    return _join(lines)


def format_poly(segments, segment_markers=None, holes=None, regions=None, points=None,
                first_index: int = 1, point_markers=None, *, point_attributes=None,
                command: str | None = None) -> str:
    """Return the text of a ``.poly`` file.

    segments (k,2) zero-based ints; segment_markers (k,) ints or None;
    holes (h,2) floats or None; regions (r,4) rows ``[x, y, attribute,
    max_area]`` or (r,3) rows ``[x, y, attribute]``, all values finite (the rules
    of :mod:`delmesh.inputs`); a missing max_area means "no area constraint" and is
    written as -1 (a bound <= 0 is Triangle's "no constraint"; it is written as it
    is). Every array is checked as the input layer checks it (InvalidInputError).
    points (n,2) or None: None writes a
    vertex count of 0, meaning the vertices are in the ``.node`` file of the
    same stem, as in the ``.poly`` files Triangle writes (so does an empty
    ``points``: the format cannot express an empty vertex list).
    point_markers (n,) and point_attributes (n,na) go with ``points``. The
    holes count is always written; the regions section only when there are
    regions.
    """
    base = _base(first_index)
    seg = _indices(segments, "segments", 2, None, "segment")
    k = seg.shape[0]
    smarks = _markers_column(segment_markers, k, "segment_markers", "segment")
    lines: list[str] = []
    if points is None:
        if point_markers is not None or point_attributes is not None:
            raise InvalidInputError("point_markers and point_attributes need points")
        npts = None
        lines.append(f"0  2  0  {0 if smarks is None else 1}")
    else:
        pts = inputs.coordinates(points, "points")
        npts = pts.shape[0]
        attrs = inputs.attributes(point_attributes, npts, "point_attributes", "vertex")
        pmarks = _markers_column(point_markers, npts, "point_markers", "vertex")
        lines.append(f"{npts}  2  {attrs.shape[1]}  {0 if pmarks is None else 1}")
        lines += _vertex_lines(pts, attrs, pmarks, base)
        seg = _indices(seg, "segments", 2, npts, "segment")
    lines.append(f"{k}  {0 if smarks is None else 1}")
    if smarks is None:
        lines += _item_lines("%4d    %4d  %4d", base, seg + base)
    else:
        lines += _item_lines("%4d    %4d  %4d    %d", base, seg + base, smarks)
    hole_arr = inputs.holes(holes)
    lines.append(f"{hole_arr.shape[0]}")
    lines += _item_lines("%4d    %.17g  %.17g", base, hole_arr)
    if regions is not None:
        reg = inputs.regions(regions, as_given=True)
        if reg.shape[0]:
            lines.append(f"{reg.shape[0]}")
            lines += _item_lines("%4d    %.17g  %.17g  %.17g  %.17g", base, reg)
    lines += _footer(command)
    return _join(lines)


def format_area(areas, first_index: int = 1, *, command: str | None = None) -> str:
    """Return the text of an ``.area`` file; areas (m,) float (<= 0: no constraint)."""
    base = _base(first_index)
    arr = inputs.values(areas, None, "areas", "triangle")
    lines = [f"{arr.shape[0]}"]
    lines += _item_lines("%4d    %.17g", base, arr)
    lines += _footer(command)
    return _join(lines)


def format_edge(edges, markers=None, first_index: int = 1, *, command: str | None = None) -> str:
    """Return the text of an ``.edge`` file; edges (e,2) zero-based ints, markers (e,) or None."""
    base = _base(first_index)
    arr = _indices(edges, "edges", 2, None, "edge")
    e = arr.shape[0]
    marks = _markers_column(markers, e, "markers", "edge")
    lines = [f"{e}  {0 if marks is None else 1}"]
    if marks is None:
        lines += _item_lines("%4d   %4d  %4d", base, arr + base)
    else:
        lines += _item_lines("%4d   %4d  %4d  %d", base, arr + base, marks)
    lines += _footer(command)
    return _join(lines)


def format_neigh(neighbors, first_index: int = 1, *, command: str | None = None) -> str:
    """Return the text of a ``.neigh`` file; neighbors (m,3) zero-based ints, -1 for none."""
    base = _base(first_index)
    arr = _indices(neighbors, "neighbors", 3, None, "triangle", "triangle", low=-1)
    m = arr.shape[0]
    inputs.index_rows(arr, "neighbors", 3, m, "triangle", "triangle", low=-1)  # (within its own rows)
    shifted = np.where(arr >= 0, arr + base, -1)
    lines = [f"{m}  3"]
    lines += _item_lines("%4d    %4d  %4d  %4d", base, shifted)
    lines += _footer(command)
    return _join(lines)


def format_off(points, triangles) -> str:
    """Return the text of a Geomview ``.off`` file (switch -g): points (n,2) as z = 0
    vertices, triangles (m,3) zero-based (OFF numbers vertices from 0 whatever -z says)."""
    pts = inputs.coordinates(points, "points")
    tri = inputs.index_rows(triangles, "triangles", 3, len(pts), "triangle")
    lines = ["OFF", f"{len(pts)}  {len(tri)}  0"]
    lines += ["%.17g  %.17g  0" % (x, y) for x, y in pts.tolist()]
    lines += [f"3   {a}  {b}  {c}" for a, b, c in tri.tolist()]
    return _join(lines)


def format_voronoi(vertices, edges, ray_directions, first_index: int = 1, *,
                   attributes=None, command: str | None = None) -> tuple[str, str]:
    """Return the texts ``(v_node, v_edge)`` of a Voronoi diagram.

    vertices (nv,2) float; edges (e,2) zero-based ints whose second entry is
    -1 for a ray; ray_directions (e,2) float (used on ray rows only; may be
    None when there are no rays); attributes (nv,na) float or None.
    """
    base = _base(first_index)
    verts = inputs.coordinates(vertices, "vertices", "Voronoi vertex")
    nv = verts.shape[0]
    attrs = inputs.attributes(attributes, nv, "attributes", "Voronoi vertex")
    # (-1: the missing end of a ray, only in the second column)
    arr = _indices(edges, "edges", 2, nv, "edge", "Voronoi vertex", low=-1)
    inputs.index_rows(arr[:, :1], "edges", 1, nv, "edge", "Voronoi vertex")
    e = arr.shape[0]
    rays = arr[:, 1] == -1
    if ray_directions is None:
        if rays.any():
            raise InvalidInputError("ray_directions is required when edges contain rays")
        dirs = np.zeros((e, 2))
    else:
        dirs = np.asarray(ray_directions, dtype=np.float64)
        if dirs.size == 0 and e == 0:
            dirs = np.zeros((0, 2))
        if dirs.shape != (e, 2):
            raise InvalidInputError(f"ray_directions must have shape ({e}, 2), got {dirs.shape}")
        if not np.isfinite(dirs[rays]).all():
            raise InvalidInputError("ray_directions has a NaN or infinite value on a ray")
    node_lines = [f"{nv}  2  {attrs.shape[1]}  0"]
    node_lines += _vertex_lines(verts, attrs, None, base)
    node_lines += _footer(command)
    finite_fmt = "%4d   %4d  %4d"
    ray_fmt = "%4d   %4d  %4d    %.17g  %.17g"
    shifted = arr + base
    shifted[rays, 1] = -1
    ray_dirs = iter(dirs[rays].tolist())
    edge_lines = [f"{e}  0"]
    edge_lines += [
        ray_fmt % (*row, *next(ray_dirs)) if is_ray else finite_fmt % tuple(row)
        for row, is_ray in zip(_rows(base, shifted), rays.tolist())
    ]
    edge_lines += _footer(command)
    return _join(node_lines), _join(edge_lines)


def _atomic_write(items: Sequence[tuple[PathLike, str]]) -> None:
    """Write every (path, text), all or nothing.

    Each text is first written (and flushed to disk) to a temporary file in its
    target's directory. Only when all are staged are they moved into place: an
    existing target is first moved aside to a backup name in the same directory,
    then the temporary replaces it. If anything fails on the way (an OSError, a
    KeyboardInterrupt, ...) every target already replaced gets its backup back
    (or is removed when it did not exist before), the remaining temporaries are
    deleted and the exception propagates: the directory is left as it was. On
    success the backups are deleted. A target that is a directory is refused
    before anything is written. Not guarded: a second interruption during the
    rollback itself, or a crash of the whole process.
    """
    import errno

    def sibling(target: str, kind: str) -> str:  # a fresh hidden name beside target
        directory = os.path.dirname(os.path.abspath(target))
        return os.path.join(directory, f".{os.path.basename(target)}.{uuid.uuid4().hex[:12]}.{kind}")

    staged: list[tuple[str, str]] = []  # (temporary, target), in the order given
    # (target, temporary, backup name or None), recorded before the moves are made, so that
    # an interruption between two statements cannot lose track; the rollback reads what
    # actually happened from the file system.
    moves: list[tuple[str, str, str | None]] = []
    try:
        for path, text in items:
            target = os.fspath(path)
            if os.path.isdir(target):
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), target)
            temp = sibling(target, "tmp")
            fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            staged.append((temp, target))
            with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
                handle.write(text)
                handle.flush()
                os.fsync(handle.fileno())
        for temp, target in staged:
            backup = sibling(target, "bak") if os.path.lexists(target) else None
            moves.append((target, temp, backup))
            if backup is not None:
                os.replace(target, backup)
            os.replace(temp, target)
    except BaseException:
        for target, temp, backup in reversed(moves):
            try:
                if backup is not None:
                    if os.path.lexists(backup):  # moved aside: put it back over the new file
                        os.replace(backup, target)
                elif not os.path.lexists(temp):  # the new file is in place, nothing was there
                    os.unlink(target)
            except OSError:
                pass
        for temp, _ in staged:
            try:
                os.unlink(temp)
            except OSError:
                pass
        raise
    for _, _, backup in moves:
        if backup is not None:
            try:
                os.unlink(backup)
            except OSError:
                pass


def write_node(path: PathLike, points, attributes=None, markers=None, first_index: int = 1,
               *, command: str | None = None) -> None:
    """Write a ``.node`` file atomically. See :func:`format_node`."""
    _atomic_write([(path, format_node(points, attributes, markers, first_index, command=command))])


def write_ele(path: PathLike, triangles, attributes=None, first_index: int = 1,
              *, command: str | None = None) -> None:
    """Write an ``.ele`` file atomically. See :func:`format_ele`."""
    _atomic_write([(path, format_ele(triangles, attributes, first_index, command=command))])


def write_poly(path: PathLike, segments, segment_markers=None, holes=None, regions=None,
               points=None, first_index: int = 1, point_markers=None, *,
               point_attributes=None, command: str | None = None) -> None:
    """Write a ``.poly`` file atomically. See :func:`format_poly`."""
    text = format_poly(
        segments, segment_markers, holes, regions, points, first_index, point_markers,
        point_attributes=point_attributes, command=command,
    )
    _atomic_write([(path, text)])


def write_area(path: PathLike, areas, first_index: int = 1, *, command: str | None = None) -> None:
    """Write an ``.area`` file atomically. See :func:`format_area`."""
    _atomic_write([(path, format_area(areas, first_index, command=command))])


def write_edge(path: PathLike, edges, markers=None, first_index: int = 1,
               *, command: str | None = None) -> None:
    """Write an ``.edge`` file atomically. See :func:`format_edge`."""
    _atomic_write([(path, format_edge(edges, markers, first_index, command=command))])


def write_neigh(path: PathLike, neighbors, first_index: int = 1,
                *, command: str | None = None) -> None:
    """Write a ``.neigh`` file atomically (-1 written as -1). See :func:`format_neigh`."""
    _atomic_write([(path, format_neigh(neighbors, first_index, command=command))])


def write_voronoi(stem: PathLike, vertices, edges, ray_directions, first_index: int = 1,
                  *, attributes=None, command: str | None = None) -> None:
    """Write ``stem.v.node`` and ``stem.v.edge`` atomically. See :func:`format_voronoi`."""
    stem = os.fspath(stem)
    node_text, edge_text = format_voronoi(
        vertices, edges, ray_directions, first_index, attributes=attributes, command=command
    )
    _atomic_write([(stem + ".v.node", node_text), (stem + ".v.edge", edge_text)])


# --------------------------------------------------------------------------
# Output naming
# --------------------------------------------------------------------------

_INPUT_EXTENSIONS = (".node", ".poly", ".ele", ".area")


def output_stem(input_path: PathLike, iteration_numbers: bool = True) -> str:
    """Stem of the files Triangle would write for ``input_path``.

    The input's extension (``.node``, ``.poly``, ``.ele`` or ``.area``) is
    dropped. If the remaining name ends in ``.<digits>`` (an iteration number)
    that number is incremented, otherwise ``.1`` is appended:
    ``x.node -> x.1``, ``x.1.node -> x.2``, ``x.12.ele -> x.13``. With
    ``iteration_numbers=False`` (Triangle's ``-I``) the stem is returned as is:
    ``x.node -> x``, ``x.1.node -> x.1``. Directory parts are kept.
    """
    name = os.fspath(input_path)
    for ext in _INPUT_EXTENSIONS:
        if name.endswith(ext) and len(name) > len(ext):
            name = name[: -len(ext)]
            break
    if not iteration_numbers:
        return name
    head, sep, tail = name.rpartition(".")
    # A dot at the very start of the name does not introduce a number.
    if sep and head and tail.isascii() and tail.isdigit():
        return f"{head}.{int(tail) + 1}"
    return name + ".1"
