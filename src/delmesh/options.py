"""Triangle-style command-line switches as a validated, immutable value.

delmesh speaks the switch language of J. R. Shewchuk's Triangle: a run of
single-letter switches, some followed by a number, such as ``-pq30a0.1zV``.
:class:`Options` holds one field per switch and converts in both directions::

    >>> o = Options.from_switches("pq30a1e-5zV")
    >>> o.min_angle, o.max_area, o.zero_based, o.verbosity
    (30.0, 1e-05, True, 1)
    >>> o.to_switches()
    'pq30a0.00001zV'
    >>> Options.from_switches(o.to_switches()) == o
    True

Grammar accepted by :meth:`Options.from_switches`
-------------------------------------------------

* A leading ``-`` is optional, letters are case-sensitive and may be grouped.
  A sequence of strings (as a command line delivers them, ``["-p", "-q30"]``)
  is read as if concatenated; whitespace inside a string also separates
  groups, and each group may start with its own ``-``.
* ``q``, ``a`` and ``S`` may be followed by a number.  Unlike Triangle, numbers
  may use exponents (``a1e-5``, ``a2.5E+3``) as well as decimals (``q.5``).
  Because ``e`` and ``E`` are also switches, an ``e``/``E`` right after a
  number belongs to the number only when a digit, or a sign and a digit,
  follows it: ``q30e`` is ``q30`` plus ``e``, ``a1e5`` is an area of 1e5,
  ``a1E`` is ``a1`` plus ``E``.
* ``q`` without a number means 20 degrees.  ``a`` without a number asks for
  per-region area limits read from the input; it may be combined with ``a``
  and a number (``pa0.1a``).  ``S`` without a number means zero Steiner points.
* ``o`` must be followed by exactly ``2``.
* ``V`` may be repeated to raise the verbosity; ``Y`` may be given once or
  twice (``YY``).
* When a numeric switch is repeated (``q20q30``) the last value wins, as in
  Triangle; repeating a plain switch changes nothing.

Every problem raises :class:`~delmesh.errors.OptionsError` with a message that
names the switch and its position.  :meth:`Options.to_switches` writes the
switches in one fixed order with plain decimal numbers (no exponents), so its
output is also understood by Triangle itself.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from decimal import Decimal
from typing import Any, NoReturn

from delmesh.errors import OptionsError

__all__ = ["Options", "SWITCH_HELP", "DEFAULT_MIN_ANGLE", "NO_EFFECT_SWITCHES"]

#: Minimum angle, in degrees, meant by a bare ``q``.
DEFAULT_MIN_ANGLE = 20.0
#: Angles are accepted up to (not including) this bound: no triangle can do better.
_ANGLE_LIMIT = 60.0
#: Above this angle Triangle's refinement is documented to usually run forever.
_ANGLE_PRACTICAL_LIMIT = 34.0
#: A Steiner-point budget has to fit a signed 64-bit integer.
_MAX_STEINER_LIMIT = 2**63 - 1

# A number after q, a or S: optional sign, digits with an optional fraction (or
# a bare fraction), then an exponent only when 'e'/'E' is followed by a digit,
# possibly after a sign.  The exponent rule is what settles "q30e" = q30 + e.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_DIGITS_AND_DOTS = re.compile(r"[0-9.]*")
_DIGITS = "0123456789"  # ASCII only: str.isdigit() also accepts other scripts


@dataclass(frozen=True)
class _Switch:
    """One row of the switch table: its letter(s), field and help line."""

    syntax: str  # how the switch is written in the help text, e.g. "q[angle]"
    field: str  # the Options field it sets
    help: str  # one line, our own wording


# Canonical order (the order of Triangle's usage line); drives parsing,
# to_switches(), describe() and SWITCH_HELP alike.
_SWITCHES: tuple[_Switch, ...] = (
    _Switch("p", "pslg", "triangulate a planar straight line graph (.poly): vertices, segments, holes, regions"),
    _Switch("r", "refine", "refine a mesh made earlier (.node + .ele, plus .poly/.area when given)"),
    _Switch("q[angle]", "min_angle", "quality mesh: no angle below ANGLE degrees (20 if no number); keep it under 34"),
    _Switch("a[area]", "max_area", "no triangle larger than AREA; bare 'a': per-region limits (.poly with -p, .area with -r)"),
    _Switch("u", "user_test", "refine wherever a user-supplied test says a triangle is unsuitable"),
    _Switch("A", "regional_attributes", "tag each triangle with the attribute of the region it lies in"),
    _Switch("c", "convex_hull", "close the input with segments along its convex hull"),
    _Switch("D", "conforming_delaunay", "conforming Delaunay: every triangle truly Delaunay, not only constrained Delaunay"),
    _Switch("j", "jettison_unused", "drop vertices that belong to no triangle from the output .node file"),
    _Switch("e", "edges", "also write the list of mesh edges (.edge)"),
    _Switch("v", "voronoi", "also write the Voronoi diagram (.v.node, .v.edge)"),
    _Switch("n", "neighbors", "also write the three neighbours of every triangle (.neigh)"),
    _Switch("g", "geomview", "also write the mesh as a Geomview object file (.off)"),
    _Switch("B", "no_boundary_markers", "leave boundary markers out of the output .node, .poly and .edge files"),
    _Switch("P", "no_poly_output", "do not write an output .poly file"),
    _Switch("N", "no_node_output", "do not write an output .node file"),
    _Switch("E", "no_ele_output", "do not write an output .ele file"),
    _Switch("I", "no_iteration_numbers", "do not put an iteration number into output file names"),
    _Switch("O", "ignore_holes", "ignore the holes listed in the .poly file"),
    _Switch("X", "no_exact_arithmetic", "accepted for compatibility, no effect (delmesh's arithmetic is always exact)"),
    _Switch("z", "zero_based", "number vertices, triangles and segments from 0 instead of 1"),
    _Switch("o2", "order", "second-order triangles: six nodes, the extra three at the edge midpoints"),
    _Switch("Y", "no_steiner_on_boundary", "add no vertices on the outer boundary; 'YY': on no segment at all"),
    _Switch("S[count]", "max_steiner", "add at most COUNT Steiner points (0 if no number; default: no limit)"),
    _Switch("i", "incremental", "accepted for compatibility, no effect (Triangle's choice of algorithm; delmesh has one)"),
    _Switch("F", "sweepline", "accepted for compatibility, no effect (Triangle's choice of algorithm; delmesh has one)"),
    _Switch("l", "vertical_cuts", "accepted for compatibility, no effect (Triangle's choice of algorithm; delmesh has one)"),
    _Switch("s", "segment_splitting", "split segments until every piece is a Delaunay edge (a Delaunay mesh, not only constrained)"),
    _Switch("C", "check_consistency", "check the final mesh (admissible, (constrained) Delaunay, boundary-conforming) and report offenders; slow"),
    _Switch("Q", "quiet", "quiet: report nothing unless an error occurs"),
    _Switch("V", "verbosity", "verbose: progress and statistics; 'VV' and 'VVV' report more and more detail"),
    _Switch("h", "help", "print this list of switches and stop"),
)
_BY_LETTER: dict[str, _Switch] = {s.syntax[0]: s for s in _SWITCHES}
#: Switches accepted for compatibility with Triangle that change nothing in delmesh
#: (field -> letter): -X (delmesh's arithmetic is always exact) and -i, -F, -l
#: (Triangle's choice among its triangulation algorithms; delmesh has one). Using
#: them gives one CompatibilityWarning.
NO_EFFECT_SWITCHES: dict[str, str] = {"no_exact_arithmetic": "X", "incremental": "i", "sweepline": "F",
                                      "vertical_cuts": "l"}
_LETTER_OF: dict[str, str] = {s.field: s.syntax[0] for s in _SWITCHES}
_LETTER_OF["area_constraints_from_input"] = "a"  # the bare form of the a switch


def _build_help() -> str:
    width = max(len(s.syntax) for s in _SWITCHES) + 2
    lines = ["Switches (group them freely, e.g. -pq30a0.1; the leading '-' is optional):"]
    lines += [f"  -{s.syntax:<{width}}{s.help}" for s in _SWITCHES]
    lines += [
        "Numbers may use decimals and exponents (a1e-5, q.5).  An 'e' or 'E' right after",
        "a number is an exponent only if a digit (or a sign and a digit) follows it;",
        "otherwise it is the next switch: q30e means q30 and e.",
    ]
    return "\n".join(lines)


#: The text printed for ``-h``: one line per switch, in canonical order.
SWITCH_HELP: str = _build_help()


def _format_number(value: float) -> str:
    """Shortest text that reads back as exactly ``value``, without an exponent.

    Triangle's own parser does not understand exponents, so positional notation
    keeps :meth:`Options.to_switches` output usable there too.
    """
    text = format(Decimal(repr(value)), "f")
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return text


# --------------------------------------------------------------------------
# Validation shared by keyword construction and parsing
# --------------------------------------------------------------------------


def _check_angle(value: float) -> str | None:
    if math.isnan(value):
        return "the minimum angle is NaN"
    if not 0.0 <= value < _ANGLE_LIMIT:
        return (
            f"the minimum angle must be at least 0 and below {_ANGLE_LIMIT:g} degrees "
            f"(no triangle has all angles of {_ANGLE_LIMIT:g} or more), got {value!r}"
        )
    return None


def _check_area(value: float) -> str | None:
    if math.isnan(value):
        return "the maximum area is NaN"
    if math.isinf(value):
        return f"the maximum area must be finite, got {value!r}"
    if value <= 0.0:
        return f"the maximum area must be positive, got {value!r}"
    return None


def _check_steiner(value: int) -> str | None:
    if value < 0:
        return f"the Steiner point limit must be 0 or more, got {value}"
    if value > _MAX_STEINER_LIMIT:
        return f"the Steiner point limit must fit a 64-bit integer, got {value}"
    return None


def _is_bool(value: Any) -> bool:
    kind = type(value)  # numpy's bool scalar (numpy.bool_, named "bool" since numpy 2)
    return isinstance(value, bool) or (kind.__module__ == "numpy" and kind.__name__ in ("bool", "bool_"))


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not _is_bool(value)


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not _is_bool(value)


# --------------------------------------------------------------------------
# The value class
# --------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Options:
    """Every Triangle command-line switch, as one immutable, validated value.

    Build it from a switch string with :meth:`from_switches`, or by keyword
    (``Options(pslg=True, min_angle=30)``); both paths are checked by the same
    rules and raise :class:`~delmesh.errors.OptionsError` on any bad value.
    Numbers are normalised (``min_angle=30`` is stored as ``30.0``).  Use
    :meth:`replace` for a modified copy and :meth:`to_switches` to get the
    canonical switch string back.

    Raises
    ------
    OptionsError
        An unknown switch, a bad number, or switches that contradict each other.

    Examples
    --------
    >>> from delmesh import Options
    >>> opts = Options.from_switches("pq30")
    >>> opts.pslg, opts.min_angle, opts.max_area
    (True, 30.0, None)
    >>> opts.replace(max_area=0.5).to_switches()
    'pq30a0.5'
    >>> Options(pslg=True, min_angle=30) == opts
    True
    """

    pslg: bool = False  # -p: input is a planar straight line graph (.poly)
    refine: bool = False  # -r: refine a previously generated mesh
    min_angle: float | None = None  # -q[angle]: minimum angle in degrees; bare q = 20
    max_area: float | None = None  # -a<area>: one area limit for every triangle
    area_constraints_from_input: bool = False  # -a (bare): per-region limits from .poly (-p) or .area (-r)
    user_test: bool = False  # -u: user-defined test for triangles that are too big
    regional_attributes: bool = False  # -A: attach each region's attribute to its triangles
    convex_hull: bool = False  # -c: enclose the convex hull with segments
    conforming_delaunay: bool = False  # -D: conforming (truly) Delaunay mesh
    jettison_unused: bool = False  # -j: drop unused vertices from the output
    edges: bool = False  # -e: write an .edge file
    voronoi: bool = False  # -v: write the Voronoi diagram
    neighbors: bool = False  # -n: write a .neigh file
    geomview: bool = False  # -g: write a Geomview .off file
    no_boundary_markers: bool = False  # -B: no boundary markers in the output
    no_poly_output: bool = False  # -P: no output .poly file
    no_node_output: bool = False  # -N: no output .node file
    no_ele_output: bool = False  # -E: no output .ele file
    no_iteration_numbers: bool = False  # -I: no iteration number in output names
    ignore_holes: bool = False  # -O: ignore holes in the .poly file
    no_exact_arithmetic: bool = False  # -X: Triangle's "no exact arithmetic"; no effect here
    zero_based: bool = False  # -z: number items from zero
    order: int = 1  # -o2: 2 for six-node (second-order) triangles, else 1
    no_steiner_on_boundary: int = 0  # -Y / -YY: 1 = none on the outer boundary, 2 = none on any segment
    max_steiner: int | None = None  # -S[count]: Steiner point limit; None = unlimited, bare S = 0
    incremental: bool = False  # -i: Triangle's incremental algorithm; no effect here
    sweepline: bool = False  # -F: Triangle's sweepline algorithm; no effect here
    vertical_cuts: bool = False  # -l: Triangle's vertical cuts only; no effect here
    segment_splitting: bool = False  # -s: insert segments by splitting them
    check_consistency: bool = False  # -C: check the final mesh
    quiet: bool = False  # -Q: quiet
    verbosity: int = 0  # -V: number of V's given (V, VV, VVV)
    help: bool = False  # -h: print help

    # ------------------------------------------------------------------ checks

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            name = f.name
            value = getattr(self, name)
            where = f"Options.{name} (switch -{_LETTER_OF[name]})"
            if f.type == "bool":
                if not _is_bool(value):
                    raise OptionsError(f"{where} must be True or False, got {value!r}")
                object.__setattr__(self, name, bool(value))
            elif name in ("min_angle", "max_area"):
                if value is None:
                    continue
                if not _is_real(value):
                    raise OptionsError(f"{where} must be a number or None, got {value!r}")
                number = float(value) + 0.0  # also turns -0.0 into 0.0
                problem = (_check_angle if name == "min_angle" else _check_area)(number)
                if problem:
                    raise OptionsError(f"{where}: {problem}")
                object.__setattr__(self, name, number)
            elif name == "max_steiner":
                if value is None:
                    continue
                if not _is_int(value):
                    raise OptionsError(f"{where} must be an integer or None, got {value!r}")
                problem = _check_steiner(int(value))
                if problem:
                    raise OptionsError(f"{where}: {problem}")
                object.__setattr__(self, name, int(value))
            else:  # order, no_steiner_on_boundary, verbosity
                if not _is_int(value):
                    raise OptionsError(f"{where} must be an integer, got {value!r}")
                allowed = {"order": (1, 2), "no_steiner_on_boundary": (0, 1, 2)}.get(name)
                if allowed is not None and int(value) not in allowed:
                    raise OptionsError(f"{where} must be one of {allowed}, got {value!r}")
                if name == "verbosity" and int(value) < 0:
                    raise OptionsError(f"{where} must be 0 or more, got {value!r}")
                object.__setattr__(self, name, int(value))

    def replace(self, **changes: Any) -> Options:
        """Return a copy with the given fields changed, validated like a new value.

        Raises :class:`OptionsError` for an unknown field name or a bad value.
        """
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise OptionsError(f"Options has no field {unknown[0]!r}")
        return dataclasses.replace(self, **changes)

    # ----------------------------------------------------------------- parsing

    @classmethod
    def from_switches(cls, switches: str | Sequence[str]) -> Options:
        """Parse Triangle switches, e.g. ``"pq30a1e-5zV"`` or ``["-p", "-q30"]``.

        See the module docstring for the grammar.  Raises :class:`OptionsError`
        naming the offending switch and its (1-based) position for an unknown
        letter, a number where none is allowed, a malformed number or an
        impossible value.
        """
        if isinstance(switches, str):
            texts: Sequence[Any] = [switches]
        elif isinstance(switches, Sequence) and not isinstance(switches, (bytes, bytearray)):
            texts = switches
        else:
            raise OptionsError(
                f"switches must be a string or a sequence of strings, got {type(switches).__name__}"
            )
        parser = _Parser()
        for number, text in enumerate(texts):
            if not isinstance(text, str):
                raise OptionsError(
                    f"argument {number + 1} of the switches is not a string: {text!r}"
                )
            parser.parse(text, number, len(texts))
        return cls(**parser.values)

    def to_switches(self) -> str:
        """The canonical switch string, without a leading ``-``.

        Switches come in Triangle's usage order
        (``prqauAcDjevngBPNEIOXzo2YSiFlsCQVh``) and numbers are written in full
        decimal form (``q20``, ``a0.00001``, ``S0``), so the result reads back
        to an equal :class:`Options` and is also valid input for Triangle.
        The default value gives the empty string.
        """
        parts: list[str] = []
        for switch in _SWITCHES:
            letter = switch.syntax[0]
            value = getattr(self, switch.field)
            if switch.field == "min_angle":
                if value is not None:
                    parts.append("q" + _format_number(value))
            elif switch.field == "max_area":
                if value is not None:
                    parts.append("a" + _format_number(value))
                if self.area_constraints_from_input:
                    parts.append("a")
            elif switch.field == "order":
                if value == 2:
                    parts.append("o2")
            elif switch.field == "max_steiner":
                if value is not None:
                    parts.append(f"S{value}")
            elif switch.field in ("no_steiner_on_boundary", "verbosity"):
                parts.append(letter * value)
            elif value:
                parts.append(letter)
        return "".join(parts)

    # ---------------------------------------------------------------- reporting

    def describe(self) -> str:
        """A human-readable list of the switches in effect, one per line.

        Meant for ``-V`` and ``-h`` output; each line shows the switch as
        written by :meth:`to_switches` and what it does with this value.
        """
        rows: list[tuple[str, str]] = []
        for switch in _SWITCHES:
            rows.extend(_describe_switch(self, switch))
        if not rows:
            return "No switches: Delaunay triangulation of the input vertices."
        width = max(len(text) for text, _ in rows) + 2
        lines = ["Switches in effect:"]
        lines += [f"  -{text:<{width}}{meaning}" for text, meaning in rows]
        return "\n".join(lines)

    def no_effect_switches(self) -> str:
        """The switches given that delmesh accepts for compatibility with Triangle but
        that change nothing (see NO_EFFECT_SWITCHES), in canonical order: e.g. "Xi"."""
        return "".join(letter for field, letter in NO_EFFECT_SWITCHES.items() if getattr(self, field))

    def no_effect_message(self) -> str:
        """The one warning about the no-effect switches given ("" if none)."""
        given = self.no_effect_switches()
        if not given:
            return ""
        reasons = []
        if "X" in given:
            reasons.append("the arithmetic is always exact")
        if set(given) & set("iFl"):
            reasons.append("there is one triangulation algorithm")
        listed = " ".join("-" + letter for letter in given)
        return (f"{listed}: accepted for compatibility with Triangle, no effect "
                f"(in delmesh {' and '.join(reasons)})")

    def warnings(self) -> list[str]:
        """Advice about legal but doubtful combinations; empty when all is well.

        Nothing here is an error: the value is kept, and the caller decides
        whether to print the messages.
        """
        out: list[str] = []
        if self.min_angle is not None and self.min_angle > _ANGLE_PRACTICAL_LIMIT:
            out.append(
                f"-q{_format_number(self.min_angle)}: quality refinement usually never "
                f"finishes for minimum angles above {_ANGLE_PRACTICAL_LIMIT:g} degrees "
                "(about 20.7 is guaranteed in theory, about 33 often works in practice)"
            )
        if self.area_constraints_from_input and not (self.pslg or self.refine):
            out.append(
                "-a without a number reads area limits from a .poly (-p) or .area (-r) "
                "file; with neither -p nor -r it has no effect"
            )
        if self.regional_attributes and not (self.pslg or self.refine):
            out.append("-A needs regions from a .poly file (-p) or a mesh to refine (-r)")
        if self.convex_hull and not self.pslg:
            out.append("-c only matters with -p: without segments the mesh already fills the convex hull")
        if self.ignore_holes and not self.pslg:
            out.append("-O only matters with -p: holes come from the .poly file")
        if self.segment_splitting and not self.pslg:
            out.append("-s only matters with -p: without segments there is nothing to split")
        if self.no_effect_switches():
            out.append(self.no_effect_message())
        if self.no_steiner_on_boundary and self.segment_splitting:
            out.append("-Y does not stop -s from putting vertices on segments")
        if self.max_steiner is not None and self.conforming_delaunay:
            out.append("-S with -D: stopping early may leave a mesh that is not truly Delaunay")
        if self.quiet and self.verbosity:
            out.append("-Q and -V both given: they ask for opposite amounts of output")
        if self.verbosity > 3:
            out.append(f"-{'V' * self.verbosity}: more than three V's gives no more detail than -VVV")
        return out


def _describe_switch(o: Options, switch: _Switch) -> list[tuple[str, str]]:
    """(switch text, meaning) rows for one table entry, empty when not in effect."""
    field = switch.field
    value = getattr(o, field)
    if field == "min_angle":
        if value is None:
            return []
        return [(f"q{_format_number(value)}", f"quality mesh: no angle smaller than {value:g} degrees")]
    if field == "max_area":
        rows = []
        if value is not None:
            rows.append((f"a{_format_number(value)}", f"no triangle with an area above {value:g}"))
        if o.area_constraints_from_input:
            rows.append(("a", "per-region area limits from the .poly (-p) or .area (-r) file"))
        return rows
    if field == "order":
        return [("o2", switch.help)] if value == 2 else []
    if field == "max_steiner":
        if value is None:
            return []
        return [(f"S{value}", f"add at most {value} Steiner point{'s' if value != 1 else ''}")]
    if field == "no_steiner_on_boundary":
        return {
            0: [],
            1: [("Y", "add no vertices on the outer boundary")],
            2: [("YY", "add no vertices on any segment")],
        }[value]
    if field == "verbosity":
        if value == 0:
            return []
        level = ("", "progress and statistics", "more detail", "full detail")[min(value, 3)]
        return [("V" * value, f"verbose: {level}")]
    return [(switch.syntax, switch.help)] if value else []


# --------------------------------------------------------------------------
# The parser
# --------------------------------------------------------------------------


class _Parser:
    """Reads switch strings one after another into a dict of field values."""

    def __init__(self) -> None:
        self.values: dict[str, Any] = {}
        self.verbosity = 0
        self.steiner_on_boundary = 0

    def parse(self, text: str, arg_index: int, arg_count: int) -> None:
        self.text = text
        self.arg_index = arg_index
        self.arg_count = arg_count
        i = 0
        group_start = True  # a '-' is allowed here
        while i < len(text):
            ch = text[i]
            if ch.isspace():
                group_start = True
                i += 1
                continue
            if ch == "-" and group_start:
                group_start = False
                i += 1
                continue
            group_start = False
            switch = _BY_LETTER.get(ch)
            if switch is None:
                self._unexpected(i)
            handler: Callable[[int], int] = getattr(self, "_sw_" + switch.field, self._sw_flag)
            i = handler(i)

    # ---------------------------------------------------------------- helpers

    def _where(self, pos: int) -> str:
        if self.arg_count == 1:
            return f"position {pos + 1} of {self.text!r}"
        return f"position {pos + 1} of argument {self.arg_index + 1} ({self.text!r})"

    def _fail(self, pos: int, message: str) -> NoReturn:
        raise OptionsError(f"{message} ({self._where(pos)})")

    def _unexpected(self, pos: int) -> NoReturn:
        ch = self.text[pos]
        after = self.text[pos + 1 : pos + 2]
        if ch in _DIGITS + "." or (ch in "+-" and after != "" and after in _DIGITS + "."):
            run = ch + _DIGITS_AND_DOTS.match(self.text, pos + 1).group()
            self._fail(
                pos,
                f"number {run!r} does not follow a switch that takes one "
                "(only q, a and S take numbers, and o takes 2)",
            )
        if ch == "-":
            self._fail(pos, "unexpected '-': a '-' may only start a group of switches")
        other = ch.swapcase()
        hint = f"; switches are case-sensitive, did you mean {other!r}?" if other in _BY_LETTER else ""
        self._fail(pos, f"unknown switch {ch!r}{hint}")

    def _number_at(self, pos: int) -> str | None:
        """The number text starting at ``pos``, None if none starts there."""
        text = self.text
        if pos >= len(text):
            return None
        ch = text[pos]
        starts = ch in _DIGITS or ch == "." or (
            ch in "+-" and pos + 1 < len(text) and text[pos + 1] in _DIGITS + "."
        )
        if not starts:
            return None
        match = _NUMBER.match(text, pos)
        end = match.end() if match else pos
        tail = _DIGITS_AND_DOTS.match(text, end).group()
        if match is None or tail:
            bad = text[pos:end] + tail if match else text[pos] + _DIGITS_AND_DOTS.match(text, pos + 1).group()
            self._fail(pos, f"malformed number {bad!r} after switch {text[pos - 1]!r}")
        return match.group()

    def _no_number_after(self, pos: int, letter: str, hint: str = "") -> None:
        nxt = pos + 1
        if nxt < len(self.text) and self.text[nxt] in _DIGITS + ".":
            run = _DIGITS_AND_DOTS.match(self.text, nxt).group()
            self._fail(pos, f"switch {letter!r} takes no number but is followed by {run!r}{hint}")

    # ------------------------------------------------------ switch handlers

    def _sw_flag(self, pos: int) -> int:
        letter = self.text[pos]
        self._no_number_after(pos, letter)
        self.values[_BY_LETTER[letter].field] = True
        return pos + 1

    def _sw_min_angle(self, pos: int) -> int:
        number = self._number_at(pos + 1)
        if number is None:
            self.values["min_angle"] = DEFAULT_MIN_ANGLE
            return pos + 1
        value = float(number)
        problem = _check_angle(value)
        if problem:
            self._fail(pos, f"switch 'q{number}': {problem}")
        self.values["min_angle"] = value
        return pos + 1 + len(number)

    def _sw_max_area(self, pos: int) -> int:
        number = self._number_at(pos + 1)
        if number is None:
            self.values["area_constraints_from_input"] = True
            return pos + 1
        value = float(number)
        problem = _check_area(value)
        if problem:
            self._fail(pos, f"switch 'a{number}': {problem}")
        self.values["max_area"] = value
        return pos + 1 + len(number)

    def _sw_max_steiner(self, pos: int) -> int:
        number = self._number_at(pos + 1)
        if number is None:
            self.values["max_steiner"] = 0
            return pos + 1
        exact = Decimal(number)
        if exact != exact.to_integral_value():
            self._fail(pos, f"switch 'S{number}': the Steiner point limit must be a whole number")
        if exact.adjusted() > 20:  # far beyond any limit; avoid building a huge int
            self._fail(pos, f"switch 'S{number}': the Steiner point limit must fit a 64-bit integer")
        value = int(exact)
        problem = _check_steiner(value)
        if problem:
            self._fail(pos, f"switch 'S{number}': {problem}")
        self.values["max_steiner"] = value
        return pos + 1 + len(number)

    def _sw_order(self, pos: int) -> int:
        run = _DIGITS_AND_DOTS.match(self.text, pos + 1).group()
        if run == "2":
            self.values["order"] = 2
            return pos + 2
        if run == "":
            self._fail(pos, "switch 'o' must be followed by '2': o2 asks for second-order triangles")
        if run == "1":
            self._fail(pos, "switch 'o1' is not accepted: first order is the default, leave 'o' out")
        self._fail(pos, f"switch 'o{run}' is not supported: only second order (o2) exists")

    def _sw_no_steiner_on_boundary(self, pos: int) -> int:
        self._no_number_after(pos, "Y", "; write Y or YY")
        self.steiner_on_boundary += 1
        if self.steiner_on_boundary > 2:
            self._fail(pos, "switch 'Y' given more than twice; Y and YY are the only levels")
        self.values["no_steiner_on_boundary"] = self.steiner_on_boundary
        return pos + 1

    def _sw_verbosity(self, pos: int) -> int:
        self._no_number_after(pos, "V", "; repeat the letter instead (VV, VVV)")
        self.verbosity += 1
        self.values["verbosity"] = self.verbosity
        return pos + 1
