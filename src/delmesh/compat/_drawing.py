"""Drawing for the PyPI ``triangle`` drop-in: ``plot``, ``compare``, ``comparev`` (``show_data``,
which needs the samples, is in :mod:`delmesh.compat.triangle`).

The pictures are made of the same kinds of matplotlib artists, in the same colours, as
PyPI triangle's (learnt by running it): vertices a black scatter; segments thick red
outline patches, one per segment; triangles a black ``triplot`` (one line of the unique
edges and one of the vertices as markers); holes red crosses; edges (and the rays of a
Voronoi diagram) thin black outline patches, one per edge; regions blue stars labelled
with their attribute; triangle attributes magenta dots at the centroids labelled with
the first attribute; equal aspect and no ticks. ``compare`` and ``comparev`` draw the
second dict in the first one's view. Scripts that inspect the axes of a PyPI triangle
picture find the same things here. matplotlib is imported inside the functions only, so that importing
:mod:`delmesh.compat.triangle` does not import it.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInputError

# Colours, markers and widths of PyPI triangle's pictures.
VERTEX_COLOR = "k"
SEGMENT_COLOR, SEGMENT_WIDTH = "r", 3.0
TRIANGLE_STYLE = "ko-"
HOLE_COLOR, HOLE_MARKER = "r", "x"
EDGE_COLOR, EDGE_WIDTH = "k", 0.5
REGION_COLOR, REGION_MARKER = "b", "*"
ATTRIBUTE_COLOR, ATTRIBUTE_MARKER = "m", "."
RAY_LENGTH = 100.0  # a ray is drawn out to origin + RAY_LENGTH * direction, at least


def _table(kw: dict[str, Any], key: str, columns: int, dtype) -> np.ndarray | None:
    """kw[key] as an (n, >= columns) array of dtype; None if absent or empty."""
    value = kw.get(key)
    if value is None:
        return None
    arr = np.asarray(value, dtype=dtype)
    if arr.size == 0:
        return None
    if arr.ndim == 1:
        arr = arr.reshape(-1, 1) if columns == 1 else arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] < columns:
        raise InvalidInputError(f"plot: {key} must be a table of at least {columns} columns, "
                                f"got shape {np.shape(value)}")
    return arr


def _indices(kw: dict[str, Any], key: str, columns: int, vertices: np.ndarray | None) -> np.ndarray | None:
    """kw[key] as an (n, columns) int array of vertex numbers, checked against vertices."""
    arr = _table(kw, key, columns, np.int64)
    if arr is None:
        return None
    if vertices is None:
        raise InvalidInputError(f"plot: {key} needs the vertices they refer to (vertices=...)")
    arr = arr[:, :columns]
    if arr.min() < 0 or arr.max() >= len(vertices):
        raise InvalidInputError(f"plot: {key} refer to vertices outside 0..{len(vertices) - 1}")
    return arr


def _outline(ax, start: np.ndarray, end: np.ndarray, color: str, width: float, zorder: float | None) -> None:
    """One line from start to end as an outline patch (the kind PyPI triangle draws)."""
    from matplotlib.patches import Polygon

    patch = Polygon(np.array([start, end]), closed=True, facecolor="none", edgecolor=color,
                    linewidth=width)
    if zorder is not None:
        patch.set_zorder(zorder)
    ax.add_patch(patch)


def _label(ax, points: np.ndarray, values: np.ndarray, color: str, marker: str, zorder: float | None) -> None:
    """Markers at points, each labelled with its value (to its right)."""
    ax.scatter(points[:, 0], points[:, 1], color=color, marker=marker)
    for (x, y), value in zip(points.tolist(), values.tolist()):
        text = ax.text(x, y, f" {value:g}", color=color, horizontalalignment="left",
                       verticalalignment="center")
        if zorder is not None:
            text.set_zorder(zorder)


def plot(ax, **kw: Any) -> None:
    """Draw a triangle dict onto matplotlib axes, as PyPI triangle's ``plot`` draws it.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on. Their aspect is set to equal and their x and y axes
        (ticks and tick labels) are hidden.
    **kw : array_like
        The keys of a triangle dict (the input or output of :func:`triangulate`, or
        :func:`get_data`'s result); each one present is drawn, the others are ignored:

        - ``vertices`` (n, 2): black dots;
        - ``segments`` (k, 2): a thick red line per segment;
        - ``triangles`` (m, 3) (or (m, 6): the corners are drawn): the unique edges as
          one black line, the vertices as black circle markers (``ax.triplot``);
        - ``holes`` (h, 2): red crosses;
        - ``edges`` (e, 2): a thin black line per edge; with ``ray_origins`` (r,) or
          (r, 1) and ``ray_directions`` (r, 2) (a Voronoi diagram, as from
          ``get_data('dots.1.v')``), a thin black line per ray, from its origin vertex
          out of the picture, the axes' limits kept as they were before the rays;
        - ``regions`` (r, >= 3) rows ``[x, y, attribute, ...]``: blue stars labelled
          with the attribute;
        - ``triangle_attributes`` (m, >= 1): magenta dots at the triangles' centroids
          labelled with the first attribute (needs ``triangles``).

    Returns
    -------
    None

    Raises
    ------
    delmesh.errors.InvalidInputError
        A table of the wrong shape, or indices (segments, triangles, edges, ray origins)
        without vertices or out of their range.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import delmesh.compat.triangle as tr
    >>> mesh = tr.triangulate(tr.get_data("square_hole"), "pq")
    >>> fig, ax = plt.subplots()
    >>> tr.plot(ax, **mesh)
    """
    vertices = _table(kw, "vertices", 2, np.float64)
    if vertices is not None:
        vertices = vertices[:, :2]
    segments = _indices(kw, "segments", 2, vertices)
    triangles = _indices(kw, "triangles", 3, vertices)
    edges = _indices(kw, "edges", 2, vertices)
    ax.set_aspect("equal")
    ax.xaxis.set_visible(False)  # a picture of the geometry: no ticks
    ax.yaxis.set_visible(False)
    if vertices is not None:
        ax.scatter(vertices[:, 0], vertices[:, 1], color=VERTEX_COLOR)
    if segments is not None:
        for a, b in segments:
            _outline(ax, vertices[a], vertices[b], SEGMENT_COLOR, SEGMENT_WIDTH, 0)
    if triangles is not None:
        ax.triplot(vertices[:, 0], vertices[:, 1], triangles, TRIANGLE_STYLE)
    holes = _table(kw, "holes", 2, np.float64)
    if holes is not None:
        ax.scatter(holes[:, 0], holes[:, 1], color=HOLE_COLOR, marker=HOLE_MARKER)
    if edges is not None:
        for a, b in edges:
            _outline(ax, vertices[a], vertices[b], EDGE_COLOR, EDGE_WIDTH, None)
        _rays(ax, kw, vertices)
    regions = _table(kw, "regions", 3, np.float64)
    if regions is not None:
        _label(ax, regions[:, :2], regions[:, 2], REGION_COLOR, REGION_MARKER, None)
    attributes = _table(kw, "triangle_attributes", 1, np.float64)
    if attributes is not None:
        if triangles is None or len(triangles) != len(attributes):
            raise InvalidInputError("plot: triangle_attributes needs the triangles, one row each")
        centroids = vertices[triangles].mean(axis=1)
        _label(ax, centroids, attributes[:, 0], ATTRIBUTE_COLOR, ATTRIBUTE_MARKER, 1)


def _rays(ax, kw: dict[str, Any], vertices: np.ndarray) -> None:
    """The rays of a Voronoi diagram, drawn past the axes' current limits, which are kept."""
    origins = _indices(kw, "ray_origins", 1, vertices)
    directions = _table(kw, "ray_directions", 2, np.float64)
    if origins is None or directions is None:
        return
    if len(origins) != len(directions):
        raise InvalidInputError(f"plot: {len(origins)} ray_origins but {len(directions)} ray_directions")
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    # long enough to leave the picture whatever the scale of the directions
    diagonal = np.hypot(xlim[1] - xlim[0], ylim[1] - ylim[0])
    for origin, direction in zip(vertices[origins[:, 0]], directions[:, :2]):
        norm = np.hypot(direction[0], direction[1])
        length = max(RAY_LENGTH, 2 * diagonal / norm) if norm > 0 else 0.0
        _outline(ax, origin, origin + length * direction, EDGE_COLOR, EDGE_WIDTH, None)
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)


def _pair(plt, first: dict[str, Any], second: dict[str, Any], rows: int, columns: int, figsize) -> None:
    """A new figure of two axes (sharing the coordinate along which they are laid out):
    first drawn on one, second on the other in the first's view."""
    fig, (ax1, ax2) = plt.subplots(rows, columns, figsize=figsize, sharex=rows > 1, sharey=columns > 1)
    plot(ax1, **first)
    view = ax1.get_xlim(), ax1.get_ylim()  # (before second can widen a shared axis)
    plot(ax2, **second)
    ax2.set_xlim(view[0])
    ax2.set_ylim(view[1])
    fig.tight_layout()


def compare(plt, A: dict[str, Any], B: dict[str, Any], figsize: tuple[float, float] = (6, 3)) -> None:
    """Draw two triangle dicts side by side (typically an input and its triangulation).

    Parameters
    ----------
    plt : module
        ``matplotlib.pyplot`` (passed in, as PyPI triangle takes it).
    A, B : dict
        Triangle dicts, drawn with :func:`plot` on the left and on the right.
    figsize : tuple of float, default (6, 3)
        The new figure's size in inches.

    Returns
    -------
    None
        The figure is pyplot's current figure: two axes in a row sharing y, without
        ticks, B drawn in A's view (the limits that fit A).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import delmesh.compat.triangle as tr
    >>> A = tr.get_data("square_hole")
    >>> tr.compare(plt, A, tr.triangulate(A, "pq"))
    """
    _pair(plt, A, B, 1, 2, figsize)


def comparev(plt, A: dict[str, Any], B: dict[str, Any], figsize: tuple[float, float] = (3, 6)) -> None:
    """Draw two triangle dicts one above the other (as :func:`compare`, in a column).

    Parameters
    ----------
    plt : module
        ``matplotlib.pyplot``.
    A, B : dict
        Triangle dicts, drawn with :func:`plot` at the top and at the bottom.
    figsize : tuple of float, default (3, 6)
        The new figure's size in inches.

    Returns
    -------
    None
        The figure is pyplot's current figure: two axes in a column sharing x, without
        ticks, B drawn in A's view (the limits that fit A).
    """
    _pair(plt, A, B, 2, 1, figsize)
