"""Pictures of grids with matplotlib (the ``plot`` extra: ``pip install delmesh[plot]``).

:func:`plot` draws a :class:`~delmesh.grid.Grid` into a matplotlib Axes: cells filled by
region, the edges as thin lines, the boundary faces as thick lines coloured by their
region, and optionally the Voronoi diagram, point and cell numbers, and a per-point
solution (what the finite volume solver computes) with isolines.

matplotlib is imported only when :func:`plot` is called. Without a display (a Linux box
with neither ``DISPLAY`` nor ``WAYLAND_DISPLAY``, and no backend chosen by the user, by
``MPLBACKEND`` or by a notebook) the non-interactive Agg backend is selected, so no
window ever opens. ``delmesh show`` does not use pyplot at all.

Every artist :func:`plot` adds carries a ``gid`` (``"delmesh-cells"``,
``"delmesh-edges"``, ``"delmesh-bfaces"``, ``"delmesh-voronoi"``,
``"delmesh-voronoi-improper"``, ``"delmesh-values"``,
``"delmesh-contours"``, ``"delmesh-points"``, ``"delmesh-point-number"``,
``"delmesh-cell-number"``), so that callers and tests can find them again.
"""
from __future__ import annotations

import os
import sys

import numpy as np

from .errors import InvalidInputError
from .grid import Grid
from .voronoi_cells import restricted_voronoi
from .voronoi_diagram import voronoi as compute_voronoi

__all__ = ["plot", "region_colors"]

_INSTALL_HINT = "pip install delmesh[plot]  (or: pip install matplotlib)"

#: Above this many distinct cell regions the regions are named by a colorbar, not a legend.
MAX_LEGEND_REGIONS = 10


def _matplotlib():
    try:
        import matplotlib
    except ImportError as exc:
        raise ImportError(
            f"delmesh.plot needs matplotlib, which is not installed; install the 'plot' extra: {_INSTALL_HINT}"
        ) from exc
    return matplotlib


def _no_display() -> bool:
    if sys.platform.startswith(("win", "darwin")):
        return False
    return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _pyplot():
    """matplotlib.pyplot, with the Agg backend selected first when there is no display."""
    mpl = _matplotlib()
    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND") and _no_display():
        # Only when nobody (matplotlibrc, a notebook) has chosen a backend yet.
        chosen = getattr(mpl.rcParams, "_get_backend_or_none", None)
        if chosen is None or chosen() is None:
            mpl.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def region_colors(ids, cmap=None, *, lighten: float = 0.0) -> dict[int, tuple]:
    """A colour (RGBA) for each region number in ``ids``, in the sorted order of the ids.

    cmap: a matplotlib colormap or its name; default ``Set3`` (light colours) for up to
    12 regions, ``tab20`` for up to 20, else ``viridis`` sampled evenly. ``lighten`` in [0, 1]
    blends the colours with white (0: unchanged).
    """
    _matplotlib()
    import matplotlib.colors as mcolors
    from matplotlib import colormaps

    ids = sorted({int(i) for i in np.asarray(ids).reshape(-1).tolist()})
    k = len(ids)
    if cmap is None:
        cmap = "Set3" if k <= 12 else "tab20" if k <= 20 else "viridis"
    cmap = colormaps[cmap] if isinstance(cmap, str) else cmap
    n_listed = getattr(cmap, "N", 256)
    if isinstance(cmap, mcolors.ListedColormap) and k <= n_listed:
        samples = [cmap(i) for i in range(k)]  # a qualitative map: its first k colours
    else:
        samples = [cmap(x) for x in (np.linspace(0.0, 1.0, k) if k > 1 else [0.5])]
    out = {}
    for region, rgba in zip(ids, samples):
        rgb = np.asarray(rgba[:3]) * (1.0 - lighten) + lighten
        out[region] = (float(rgb[0]), float(rgb[1]), float(rgb[2]), float(rgba[3]))
    return out


def _clip_to_box(start, direction, t_max, box):
    """Liang-Barsky clipping of the pieces start + t * direction, 0 <= t <= t_max, to an
    axis-parallel box (xmin, ymin, xmax, ymax). Returns (kept mask, clipped (k', 2, 2))."""
    lo = np.zeros(len(start))
    hi = np.array(t_max, dtype=np.float64)
    keep = np.ones(len(start), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis in (0, 1):
            p, d = start[:, axis], direction[:, axis]
            low, high = box[axis], box[axis + 2]
            flat = d == 0.0
            keep &= ~flat | ((p >= low) & (p <= high))
            t1 = (low - p) / d
            t2 = (high - p) / d
            lo = np.where(flat, lo, np.maximum(lo, np.minimum(t1, t2)))
            hi = np.where(flat, hi, np.minimum(hi, np.maximum(t1, t2)))
    keep &= lo <= hi
    a = start[keep] + lo[keep, None] * direction[keep]
    b = start[keep] + hi[keep, None] * direction[keep]
    return keep, np.stack([a, b], axis=1)


def _voronoi_segments(grid, kind, box):
    """(s, 2, 2) segments of the Voronoi picture."""
    if kind == "restricted":
        return _restricted_segments(grid)[0]
    vor = compute_voronoi(grid)
    verts = vor.vertices
    finite = vor.edges[:, 1] >= 0
    start = verts[vor.edges[:, 0]]
    end = np.where(finite[:, None], verts[np.maximum(vor.edges[:, 1], 0)], 0.0)
    direction = np.where(finite[:, None], end - start, vor.ray_directions)
    t_max = np.where(finite, 1.0, np.inf)
    ok = np.isfinite(start).all(axis=1) & np.isfinite(direction).all(axis=1)
    ok &= (direction != 0.0).any(axis=1)
    _, segments = _clip_to_box(start[ok], direction[ok], t_max[ok], box)
    return segments


def _restricted_segments(grid):
    """The sides of the restricted Voronoi cells (:func:`delmesh.restricted_voronoi`),
    each once: (s, 2, 2) of all cells, and (s', 2, 2) of the improper cells only."""
    rv = restricted_voronoi(grid)
    v = np.asarray(rv.vertices)
    sizes = rv.sizes
    if len(v) == 0:
        return np.zeros((0, 2, 2)), np.zeros((0, 2, 2))
    nxt = np.arange(1, len(v) + 1)
    ends = sizes > 0
    nxt[rv.offsets[1:][ends] - 1] = rv.offsets[:-1][ends]
    segments = np.stack([v, v[nxt]], axis=1)
    owner = np.repeat(np.arange(rv.n_points), sizes)
    bad = np.zeros(rv.n_points, dtype=bool)
    bad[rv.improper] = True
    improper = segments[bad[owner]]
    # a side between two cells is in both, walked both ways: keep one of each pair
    flat = segments.reshape(-1, 4)
    swap = (flat[:, 0] > flat[:, 2]) | ((flat[:, 0] == flat[:, 2]) & (flat[:, 1] > flat[:, 3]))
    flat = np.where(swap[:, None], flat[:, [2, 3, 0, 1]], flat)
    flat = flat[(flat[:, :2] != flat[:, 2:]).any(axis=1)]
    return np.unique(flat, axis=0).reshape(-1, 2, 2), improper


def _discrete_colorbar(fig, ax, colors, label):
    import matplotlib.cm as mcm
    import matplotlib.colors as mcolors

    ids = list(colors)
    cmap = mcolors.ListedColormap([colors[i] for i in ids])
    norm = mcolors.BoundaryNorm(np.arange(len(ids) + 1) - 0.5, len(ids))
    cbar = fig.colorbar(mcm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label=label)
    step = max(1, len(ids) // 20)
    ticks = np.arange(0, len(ids), step)
    cbar.set_ticks(ticks)
    cbar.set_ticklabels([str(ids[i]) for i in ticks])
    return cbar


def plot(
    grid,
    ax=None,
    *,
    cells: bool = True,
    color_by="region",
    edges: bool = True,
    bfaces: bool = True,
    voronoi=False,
    points: bool = False,
    point_numbers: bool = False,
    cell_numbers: bool = False,
    number_base: int = 0,
    values=None,
    contours=0,
    shading: str = "gouraud",
    cmap=None,
    bface_cmap=None,
    title: str | None = None,
    legend: bool = True,
    colorbar: bool = True,
    values_label: str = "value",
    edge_color="0.25",
    edge_width: float = 0.4,
    bface_width: float = 2.5,
    voronoi_color="darkcyan",
    improper_color="crimson",
    fontsize: float = 7.0,
    figsize=None,
):
    """Draw ``grid`` into a matplotlib Axes and return the Axes.

    Parameters
    ----------
    grid : Grid
        The mesh to draw.
    ax : matplotlib.axes.Axes, optional
        The Axes to draw into; default a new pyplot figure of size ``figsize``.
    cells : bool, default True
        Fill the cells, coloured as ``color_by`` says.
    color_by : "region", "area", array_like of shape (m,) or None, default "region"
        ``"region"``: the cell regions, a discrete colormap named in a legend (a
        colorbar above ``MAX_LEGEND_REGIONS`` regions); ``"area"``: cell areas, with a
        colorbar; an (m,) array of per-cell values, with a colorbar; None: one neutral
        colour.
    edges : bool, default True
        Draw every edge as a thin line (``edge_color``, ``edge_width``).
    bfaces : bool, default True
        Draw the boundary faces as thick lines (``bface_width``) coloured by bface
        region (``bface_cmap``), named in the legend.
    voronoi : bool or str, default False
        True or ``"full"``: the Voronoi diagram (finite edges and rays, clipped to the
        grid's bounding box enlarged by 5 %); ``"restricted"``: the Voronoi cells
        restricted to the grid, as the finite volume method uses them (the sides of the
        polygons of :func:`delmesh.restricted_voronoi`, each once, in
        ``voronoi_color``), with the outlines of its improper cells dashed in
        ``improper_color``.
    points, point_numbers, cell_numbers : bool, default False
        Mark the points; write each point's / cell's number (its index plus
        ``number_base``; 1 matches Triangle's files) in ``fontsize``.
    values : array_like of shape (n,), optional
        A per-point solution, drawn instead of the region colours as a piecewise
        linear function (``shading="gouraud"``) or filled contours
        (``shading="contourf"``), with a colorbar labelled ``values_label``.
    contours : int or sequence of float, default 0
        With ``values``: that many isolines, or isolines at these levels.
    shading : {"gouraud", "contourf"}, default "gouraud"
        How ``values`` are drawn.
    number_base : int, default 0
        Added to the numbers ``point_numbers`` and ``cell_numbers`` write.
    cmap, bface_cmap : colormap or str, optional
        Colormaps of the cell colours (or ``values``) and of the bface regions.
    title : str, optional
        The Axes title.
    legend, colorbar : bool, default True
        Whether to add them.
    values_label, edge_color, edge_width, bface_width, voronoi_color, improper_color, fontsize, figsize
        Labels, colours, widths and sizes as named.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn into.

    Raises
    ------
    ImportError
        matplotlib is missing (the message names the ``plot`` extra).
    InvalidInputError
        Arrays of the wrong size, or an unknown option value.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")  # no display needed
    >>> import delmesh
    >>> square = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]],
    ...           "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    >>> grid = delmesh.triangulate(square, "pq30a0.1")
    >>> ax = delmesh.plot(grid, values=grid.points[:, 0], title="x")
    >>> ax.get_title()
    'x'
    """
    _matplotlib()  # the ImportError naming the extra, before any other import
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if not isinstance(grid, Grid):
        raise InvalidInputError(f"plot: expected a delmesh.Grid, got {type(grid).__name__}")
    if voronoi not in (False, True, None, "full", "restricted"):
        raise InvalidInputError(f"plot: voronoi must be False, True, 'full' or 'restricted', got {voronoi!r}")
    if shading not in ("gouraud", "contourf"):
        raise InvalidInputError(f"plot: shading must be 'gouraud' or 'contourf', got {shading!r}")
    n, m = grid.n_points, grid.n_cells
    if values is not None:
        values = np.asarray(values, dtype=np.float64)
        if values.shape != (n,):
            raise InvalidInputError(f"plot: values must have one entry per point, shape ({n},), got {values.shape}")
    cell_values = None
    if isinstance(color_by, str):
        if color_by not in ("region", "area"):
            raise InvalidInputError(f"plot: color_by must be 'region', 'area', None or an (m,) array, got {color_by!r}")
        if color_by == "area":
            cell_values = np.asarray(grid.cell_areas)
    elif color_by is not None:
        cell_values = np.asarray(color_by, dtype=np.float64)
        if cell_values.shape != (m,):
            raise InvalidInputError(f"plot: color_by array must have one entry per cell, shape ({m},), got {cell_values.shape}")

    if ax is None:
        _, ax = _pyplot().subplots(figsize=figsize)
    fig = ax.figure
    n_axes = len(fig.axes)
    pts = np.asarray(grid.points)
    handles = []

    # --- cells -------------------------------------------------------------------
    if values is not None and m:
        import matplotlib.tri as mtri

        tri = mtri.Triangulation(pts[:, 0], pts[:, 1], np.asarray(grid.cells))
        if shading == "gouraud":
            mappable = ax.tripcolor(tri, values, shading="gouraud", cmap=cmap)
        else:
            levels = contours if not isinstance(contours, (int, np.integer)) or contours > 0 else 20
            mappable = ax.tricontourf(tri, values, levels=levels, cmap=cmap)
        mappable.set_gid("delmesh-values")
        lines = None
        want_lines = (not isinstance(contours, (int, np.integer))) or contours > 0
        if want_lines and np.ptp(values) > 0:
            lines = ax.tricontour(tri, values, levels=contours, colors="k", linewidths=0.7)
            lines.set_gid("delmesh-contours")
        if colorbar:
            cbar = fig.colorbar(mappable, ax=ax, label=values_label)
            if lines is not None:
                cbar.add_lines(lines)
    elif cells and m:
        verts = pts[np.asarray(grid.cells)]
        poly = PolyCollection(verts, edgecolors="face", linewidths=0.2, zorder=1)
        poly.set_gid("delmesh-cells")
        if cell_values is not None:
            poly.set_array(cell_values)
            poly.set_cmap(cmap if cmap is not None else "viridis")
            ax.add_collection(poly)
            if colorbar:
                fig.colorbar(poly, ax=ax, label="cell area" if isinstance(color_by, str) else "cell value")
        elif color_by == "region":
            colors = region_colors(grid.cell_regions, cmap, lighten=0.0 if cmap is None else 0.45)
            index = {r: i for i, r in enumerate(colors)}
            table = np.array(list(colors.values()))
            poly.set_facecolor(table[[index[int(r)] for r in grid.cell_regions.tolist()]])
            ax.add_collection(poly)
            if len(colors) <= MAX_LEGEND_REGIONS:
                handles += [Patch(facecolor=c, edgecolor="0.4", label=f"cell region {r}") for r, c in colors.items()]
            elif colorbar:
                _discrete_colorbar(fig, ax, colors, "cell region")
        else:
            poly.set_facecolor("#dfe7ef")
            ax.add_collection(poly)

    # --- edges, Voronoi, boundary faces ------------------------------------------
    if edges and m:
        lc = LineCollection(pts[np.asarray(grid.edges)], colors=edge_color, linewidths=edge_width, zorder=2)
        lc.set_gid("delmesh-edges")
        ax.add_collection(lc)

    if voronoi:
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.05 * max(float(np.max(hi - lo)), 1e-300)
        box = np.array([lo[0] - pad, lo[1] - pad, hi[0] + pad, hi[1] + pad])
        improper = np.zeros((0, 2, 2))
        if not m:
            segments = np.zeros((0, 2, 2))
        elif voronoi == "restricted":
            segments, improper = _restricted_segments(grid)
        else:
            segments = _voronoi_segments(grid, "full", box)
        vc = LineCollection(segments, colors=voronoi_color, linewidths=0.8, linestyles="-", zorder=3)
        vc.set_gid("delmesh-voronoi")
        ax.add_collection(vc)
        handles.append(Line2D([], [], color=voronoi_color, lw=0.8, label="Voronoi"))
        if len(improper):
            ic = LineCollection(improper, colors=improper_color, linewidths=1.2, linestyles="--", zorder=3.5)
            ic.set_gid("delmesh-voronoi-improper")
            ax.add_collection(ic)
            handles.append(Line2D([], [], color=improper_color, lw=1.2, ls="--", label="improper Voronoi cells"))

    if bfaces and len(grid.bfaces):
        if bface_cmap is None:  # strong colours, apart from the light ones of the cells
            k = len(np.unique(grid.bface_regions))
            bface_cmap = "Set1" if k <= 9 else "tab20" if k <= 20 else "turbo"
        colors = region_colors(grid.bface_regions, bface_cmap)
        index = {r: i for i, r in enumerate(colors)}
        table = np.array(list(colors.values()))
        bc = LineCollection(pts[np.asarray(grid.bfaces)], colors=table[[index[int(r)] for r in grid.bface_regions.tolist()]],
                            linewidths=bface_width, capstyle="round", zorder=4)
        bc.set_gid("delmesh-bfaces")
        ax.add_collection(bc)
        if len(colors) <= MAX_LEGEND_REGIONS:
            handles += [Line2D([], [], color=c, lw=bface_width, label=f"bface region {r}") for r, c in colors.items()]
        else:
            handles.append(Line2D([], [], color=table[0], lw=bface_width, label=f"bfaces ({len(colors)} regions)"))

    # --- points and numbers ------------------------------------------------------
    if points and n:
        (marks,) = ax.plot(pts[:, 0], pts[:, 1], "o", color="k", markersize=2.5, linestyle="none", zorder=5)
        marks.set_gid("delmesh-points")
    if point_numbers:
        for i, (x, y) in enumerate(pts.tolist()):
            t = ax.text(x, y, str(i + number_base), fontsize=fontsize, color="navy", ha="left", va="bottom",
                        clip_on=True, zorder=6)
            t.set_gid("delmesh-point-number")
    if cell_numbers and m:
        centroids = pts[np.asarray(grid.cells)].mean(axis=1)
        for i, (x, y) in enumerate(centroids.tolist()):
            t = ax.text(x, y, str(i + number_base), fontsize=fontsize, color="darkred", ha="center", va="center",
                        clip_on=True, zorder=6)
            t.set_gid("delmesh-cell-number")

    # --- frame -------------------------------------------------------------------
    if legend and handles:
        if len(fig.axes) > n_axes:  # a colorbar took the right side: the legend goes below
            ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), borderaxespad=0.0,
                      fontsize="small", frameon=False, ncol=min(len(handles), 4))
        else:
            ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                      fontsize="small", frameon=False)
    if title is not None:
        ax.set_title(title)
    ax.set_aspect("equal")
    if n:
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.03 * max(float(np.max(hi - lo)), 1e-300)
        if voronoi and voronoi != "restricted":
            pad = max(pad, 0.05 * max(float(np.max(hi - lo)), 1e-300))
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    return ax
