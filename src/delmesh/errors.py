"""Exceptions raised by delmesh (every bad input ends in one of these, never a crash),
and the warnings that concern the switches."""


class DelmeshError(Exception):
    """Base class of all delmesh errors."""


class DegenerateInputError(DelmeshError, ValueError):
    """The input has no two-dimensional triangulation (too few distinct points, all collinear)."""


class InvalidInputError(DelmeshError, ValueError):
    """Input arrays of the wrong shape, dtype or content (NaN, inf, out-of-range index)."""


class EmptyDomainError(InvalidInputError):
    """Carving removed every triangle: the exterior or the holes reached them all (an
    outer boundary not closed by segments, or a point set meshed with -p). The PyPI
    triangle drop-in turns this into a result without triangles, as PyPI triangle does."""


class OutsideDomainError(InvalidInputError):
    """A hole or region point lies outside the domain. ``kind`` is "hole" or "region",
    ``index`` its row. The PyPI triangle drop-in ignores such a point with a warning, as
    PyPI triangle does."""

    def __init__(self, message: str, kind: str, index: int):
        super().__init__(message)
        self.kind = kind
        self.index = index


class TriangleFileError(DelmeshError, ValueError):
    """A malformed Triangle file; the message names the file and the line."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None):
        where = ""
        if path is not None:
            where = f"{path}"
            if line is not None:
                where += f", line {line}"
            where += ": "
        super().__init__(where + message)
        self.path = path
        self.line = line


class OptionsError(DelmeshError, ValueError):
    """An unknown, malformed or impossible switch or option."""


class InternalError(DelmeshError, RuntimeError):
    """A bug in delmesh, never the caller's fault: a mesh failed delmesh's own integrity
    check (kernels/integrity.py; the message names the stage after which), or an
    interpreted kernel indexed outside an array (kernels/_engine.py). Raised instead of
    returning a broken mesh."""


class MeshCheckWarning(UserWarning):
    """-C (check the final mesh) found that the mesh lacks a property its switches
    promise: FEM-admissible always; Delaunay for a point set, with -D and with -s;
    constrained Delaunay with -p and -r; boundary-conforming Delaunay with -D. The
    message names the property and counts its offenders (``delmesh.checks.check_all``
    lists them)."""


class CompatibilityWarning(UserWarning):
    """A switch delmesh accepts for compatibility with Triangle was given, but it has no
    effect in delmesh (-X, -i, -F, -l; see ``delmesh.options.NO_EFFECT_SWITCHES``)."""
