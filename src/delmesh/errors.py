"""Exceptions raised by delmesh. Every bad input ends in one of these, never a crash."""


class DelmeshError(Exception):
    """Base class of all delmesh errors."""


class DegenerateInputError(DelmeshError, ValueError):
    """The input has no two-dimensional triangulation (too few distinct points, all collinear)."""


class InvalidInputError(DelmeshError, ValueError):
    """Input arrays of the wrong shape, dtype or content (NaN, inf, out-of-range index)."""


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


class NotYetImplementedError(DelmeshError, NotImplementedError):
    """A Triangle switch that delmesh accepts but does not implement yet. (Every switch is
    implemented at present, so nothing raises it; kept for code that catches it.)"""
