"""Mesh improvement by moving vertices: ``delmesh.improve`` (ODT, CVT, Laplace smoothing).

``improve(grid)`` returns a new Grid with the same vertices (by number), boundary faces,
regions and markers, whose free vertices have been moved to improve the triangles'
shapes and equilibrate their sizes; after each sweep over the vertices, edge flips
restore the (constrained) Delaunay property. See ``docs/improve.md``; the kernels are
in ``kernels/improve.py``.
"""
from __future__ import annotations

import math
import numbers
import sys
import types
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import inputs
from .errors import InvalidInputError
from .grid import Grid
from .kernels import checks as _kchecks
from .kernels import improve as _k
from .kernels import sort as _sort
from .kernels.topology import vertex_to_cells

__all__ = ["improve", "ImproveReport", "METHODS"]

#: The methods ``improve`` knows.
METHODS = ("odt", "cvt", "laplace")

# halvings of a move before it is skipped; retries of a sweep that broke the
# boundary-conforming property (each retry freezes the vertices at fault)
_HALVINGS = 4
_RETRIES = 8
# a move must keep the sine of every angle of the star at least this much above the
# mesh's smallest one, relative (so that rounding in the angle computed elsewhere
# cannot show a smaller smallest angle)
_FLOOR_MARGIN = 1e-9
# per move, neither the sum of the radius ratios nor the edge length spread may get
# worse (kernels.improve.KEEP_SUM_SPREAD)
_KEEP = 2


@dataclass(frozen=True, eq=False)
class ImproveReport:
    """What ``improve`` did.

    method: the method. iterations: the sweeps kept (each a pass over the vertices
    followed by flips). stopped: why it stopped: ``"iterations"`` (the limit),
    ``"converged"`` (a sweep improved neither measure by ``tol``, or moved
    nothing), ``"worse"`` (a sweep lowered the mean radius ratio or raised the edge
    length spread; it was undone), ``"nothing to move"``, or
    ``"boundary-conforming"`` (a sweep could not be made to keep the mesh
    boundary-conforming; it was undone). free, sliding, fixed: numbers of vertices of
    each kind. boundary_conforming: the input was boundary-conforming Delaunay, so the
    output is kept so. initial_flips: flips that made the input constrained Delaunay
    before the first sweep (0 for a mesh from ``triangulate`` without ``-u``).
    moved, flips: per kept sweep. min_angle (degrees),
    mean_radius_ratio (2r/R, 1 for equilateral triangles), edge_spread (std / mean of
    the edge lengths divided by the target size at their midpoints): before the first
    sweep and after each kept one (floating-point measures of this module; see
    ``delmesh.quality`` for Triangle-style statistics).
    """

    method: str
    iterations: int
    stopped: str
    free: int
    sliding: int
    fixed: int
    boundary_conforming: bool
    initial_flips: int
    moved: tuple[int, ...]
    flips: tuple[int, ...]
    min_angle: tuple[float, ...]
    mean_radius_ratio: tuple[float, ...]
    edge_spread: tuple[float, ...]

    def lines(self) -> list[str]:
        """A short summary, one line per item."""
        return [
            f"{self.method}: {self.iterations} sweeps ({self.stopped}); {self.free} free, {self.sliding} sliding, "
            f"{self.fixed} fixed vertices" + ("; kept boundary-conforming" if self.boundary_conforming else ""),
            f"  smallest angle     {self.min_angle[0]:.4g} -> {self.min_angle[-1]:.4g} degrees",
            f"  mean radius ratio  {self.mean_radius_ratio[0]:.4g} -> {self.mean_radius_ratio[-1]:.4g}",
            f"  edge length spread {self.edge_spread[0]:.4g} -> {self.edge_spread[-1]:.4g}",
        ]


def _check_grid(grid) -> Grid:
    inputs.grid(grid, "improve")
    inputs.finite_points(grid.points, "Grid.points", "point")  # (a Grid made by the mesher is not checked)
    return grid


def _check_method(method) -> str:
    if not isinstance(method, str) or method.lower() not in METHODS:
        raise InvalidInputError(f"improve: unknown method {method!r}; expected one of {', '.join(METHODS)}")
    return method.lower()


def _check_tol(tol) -> float:
    value = inputs.real(tol, "improve: tol")
    if value < 0:
        raise InvalidInputError(f"improve: tol must be >= 0, got {value!r}")
    return value


def _size_function(size) -> Callable[[np.ndarray], np.ndarray] | None:
    """None (uniform), or a function of the (n, 2) points returning (n,) positive sizes."""
    if size is None:
        return None
    if not callable(size):
        if isinstance(size, numbers.Real) and not isinstance(size, (bool, np.bool_)):
            inputs.positive(size, "improve: size")
            return None  # a constant size is the uniform target
        raise InvalidInputError(f"improve: size must be None, a positive number or a callable h(x, y), "
                                f"got {type(size).__name__}")

    def evaluate(points: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(points[:, 0])
        y = np.ascontiguousarray(points[:, 1])
        try:
            h = np.asarray(size(x, y), dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"improve: size(x, y) failed on the vertex arrays: {exc}") from exc
        try:
            h = np.broadcast_to(h, x.shape).copy()
        except ValueError:
            raise InvalidInputError(f"improve: size(x, y) returned shape {h.shape}, expected {x.shape}") from None
        bad = ~(np.isfinite(h) & (h > 0))
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise InvalidInputError(f"improve: size(x, y) must be positive and finite; it is {h[k]!r} at "
                                    f"({x[k]!r}, {y[k]!r}) (vertex {k})")
        return h / h.mean()  # only ratios matter; keeps the weights h**-4 in range

    return evaluate


def _fixed_mask(fixed, n: int) -> np.ndarray:
    mask = np.zeros(n, dtype=np.bool_)
    if fixed is None:
        return mask
    arr = np.asarray(fixed)
    if arr.dtype == np.bool_:
        if arr.shape != (n,):
            raise InvalidInputError(f"improve: a boolean fixed mask must have shape ({n},), got {arr.shape}")
        return arr.copy()
    mask[inputs.indices(arr, n, "improve: fixed", "vertex")] = True
    return mask


def _constraints(cells: np.ndarray, nbr: np.ndarray, bface_of: np.ndarray, regions: np.ndarray,
                 attrs: np.ndarray) -> np.ndarray:
    """cons (m, 3) int8 (see kernels.improve): GABRIEL on the boundary, on bfaces and on
    region interfaces, CONSTRAINED between cells of other attributes."""
    inside = nbr >= 0
    other = np.where(inside, nbr, 0)
    interface = inside & (regions[other] != regions[:, None])
    gabriel = ~inside | (bface_of >= 0) | interface
    cons = np.where(gabriel, _k.GABRIEL, _k.UNCONSTRAINED).astype(np.int8)
    if attrs.shape[1]:
        mine, theirs = attrs[:, None, :], attrs[other]
        same = (mine == theirs) | (np.isnan(mine) & np.isnan(theirs))
        cons[inside & ~np.all(same, axis=2) & ~gabriel] = _k.CONSTRAINED
    return np.ascontiguousarray(cons)


def _edge_classes(nbr, slot, bface_of, bface_regions, regions) -> np.ndarray:
    """A class number per constrained edge: edges of one class may form one input segment
    (same bface region or none, same cell regions on their two sides)."""
    if len(slot) == 0:
        return np.zeros(0, dtype=np.int64)
    t, j = slot[:, 0], slot[:, 1]
    u = nbr[t, j]
    bf = bface_of[t, j]
    region_bf = np.where(bf >= 0, bface_regions[np.maximum(bf, 0)], 0) if len(bface_regions) else np.zeros(len(t), np.int64)
    left = regions[t]
    right = np.where(u >= 0, regions[np.maximum(u, 0)], np.iinfo(np.int64).min)
    rows = np.column_stack([bf >= 0, region_bf, np.minimum(left, right), np.maximum(left, right)])
    _, classes = np.unique(rows, axis=0, return_inverse=True)
    return np.ascontiguousarray(classes.reshape(-1), dtype=np.int64)


def _spatial_order(points: np.ndarray, cells: np.ndarray):
    """Vertex and cell permutations that put both in Hilbert-curve order (the sweeps then
    read memory almost in order: a third faster at 1e6 vertices), with their inverses."""
    n, m = len(points), len(cells)
    order = _sort.hilbert_order(points, _sort.hilbert_levels(n))
    inv = np.empty(n, dtype=np.int64)
    inv[order] = np.arange(n)
    first = inv[cells].min(axis=1) if m else np.zeros(0, np.int64)
    cell_order = np.argsort(first, kind="stable")
    cell_inv = np.empty(m, dtype=np.int64)
    cell_inv[cell_order] = np.arange(m)
    return order, inv, cell_order, cell_inv


def improve(grid: Grid, method: str = "odt", iterations: int = 20, *, size=None, slide: bool = False,
            fixed=None, tol: float = 1e-3, return_report: bool = False) -> Grid | tuple[Grid, ImproveReport]:
    """Improve a triangle mesh by moving its free vertices (mesh smoothing).

    Each sweep moves every free vertex once, in vertex order, to the target of the
    method, and then flips edges until every unconstrained edge is locally Delaunay
    (exact in-circle test). Constrained edges are never flipped: edges on the
    boundary, ``bfaces`` and interfaces between cells of different ``cell_regions``
    (or of different ``cell_attributes``). So every bface stays an edge, every cell keeps
    its region and attributes, and the output is constrained Delaunay with those
    edges as constraints.

    Parameters
    ----------
    grid : Grid
        The mesh: counterclockwise cells (checked exactly), e.g. from
        ``delmesh.triangulate``.
    method : {"odt", "cvt", "laplace"}, default "odt"
        ``"odt"``: optimal Delaunay triangulation (Chen and Xu; Alliez et al.): the
        vertex goes to the average of the circumcentres of its triangles, weighted by
        their areas (times the density ``size**-4`` with a size function).
        ``"cvt"``: Lloyd's step of a centroidal Voronoi tessellation: the centroid
        (density ``size**-4``) of the vertex's Voronoi cell restricted to its star
        (cut at constrained edges of the star, the domain's or a region's boundary).
        ``"laplace"``: the average of the neighbours (weighted by ``1 / size`` at the
        edges' midpoints).
    iterations : int, default 20
        Most sweeps; 0 returns a copy. Fewer are done when the quality stops
        improving (see ``tol``).
    size : None, float or callable, optional
        Target edge length: None or a number (uniform), or ``h(x, y)`` taking two (n,)
        float64 arrays and returning (n,) positive finite sizes (only ratios matter).
        Evaluated at the vertices at the start of each sweep.
    slide : bool, default False
        Let vertices on constrained edges move along their input segment: a vertex
        with exactly two constrained edges of the same kind (same bface region, same
        regions on their sides), inside a straight piece of its chain of constrained
        edges (every vertex of the piece within 2**-46 times the coordinates'
        magnitude of the line through its ends: 128 units in the last place, far
        above the rounding of points constructed on a segment). It moves
        on the line through the piece's ends, strictly between its two neighbours on
        it (so the segment stays straight, up to rounding of the new coordinates),
        toward the point that equilibrates the two edge lengths (over the size).
        Corners (the ends of pieces) never move. Without ``slide`` every vertex on a
        constrained edge stays.
    fixed : array_like, optional
        Vertices that must not move: (k,) int vertex numbers or an (n,) bool mask.
        Vertices with a nonzero ``point_markers`` entry and no constrained edge, and
        vertices of no cell, never move either.
    tol : float, default 1e-3
        Stop when a sweep raises the mean radius ratio by less than ``tol`` (relative)
        and lowers the edge length spread by less than ``tol`` (relative).
    return_report : bool, default False
        Also return an ``ImproveReport`` (iterations done, why it stopped, measures).

    Returns
    -------
    Grid
        A new grid: points (n, 2) float64 (moved), cells (m, 3) int64 (counterclockwise,
        flipped), and the input's bfaces, bface_regions, point_markers and
        point_attributes; cell_regions and cell_attributes follow the cells (flips
        never mix them). With ``return_report``, ``(grid, report)``.

    Raises
    ------
    InvalidInputError
        ``grid`` is not a Grid or has non-finite coordinates or cells that are not
        counterclockwise; unknown ``method``; ``iterations`` not an integer >= 0;
        bad ``size`` (not positive and finite, NaN, wrong shape), ``fixed`` or ``tol``.

    Notes
    -----
    Guarantees, each decided exactly where it is a sign: no triangle is ever
    inverted or flattened (every move is checked by ``orient2d`` on all triangles of
    the star, and halved up to four times or skipped); the smallest angle of the mesh
    never decreases (a move may not take a triangle of the star below it; flips only
    raise it) and, per move, the worst radius ratio of the star does not decrease;
    if the input is boundary-conforming Delaunay
    (``checks.boundary_conforming_offenders(grid).ok``) so is the output (moves that
    would take a vertex into the diametral circle of a constrained edge near it are
    shortened or skipped, and a sweep after which the check still fails is redone with
    the vertices at fault frozen). A sweep that makes both the mean radius ratio and
    the edge length spread worse is undone, and improvement stops.

    Examples
    --------
    >>> import delmesh
    >>> grid = delmesh.Grid.tensor([0.0, 0.5, 1.0], [0.0, 0.5, 1.0])
    >>> better = delmesh.improve(grid, iterations=2)
    >>> better
    Grid(9 points, 8 cells, 8 bfaces, regions [1])
    >>> bool((better.points[better.point_markers != 0] == grid.points[grid.point_markers != 0]).all())
    True
    """
    grid = _check_grid(grid)
    method = _check_method(method)
    iterations = inputs.count(iterations, "improve: iterations")
    tol = _check_tol(tol)
    if not isinstance(slide, (bool, np.bool_)):
        raise InvalidInputError(f"improve: slide must be True or False, got {slide!r}")
    size_at = _size_function(size)
    n, m = grid.n_points, grid.n_cells
    user_fixed = _fixed_mask(fixed, n)

    if m and (_kchecks.cell_orientations(grid.points, grid.cells) != 1).any():
        raise InvalidInputError("improve: the grid has cells that are not counterclockwise (inverted or "
                                "degenerate); improve needs a valid mesh (see delmesh.checks.is_admissible)")
    # work in Hilbert-curve order of vertices and cells; mapped back at the end
    order, inv, cell_order, cell_inv = _spatial_order(grid.points, grid.cells)
    points = np.ascontiguousarray(grid.points[order], dtype=np.float64)
    cells = np.ascontiguousarray(inv[grid.cells[cell_order]], dtype=np.int64)
    nbr_in = grid.neighbors[cell_order]
    nbr = np.ascontiguousarray(np.where(nbr_in >= 0, cell_inv[np.maximum(nbr_in, 0)], -1), dtype=np.int64)
    regions = np.ascontiguousarray(grid.cell_regions[cell_order])
    bfaces = np.ascontiguousarray(inv[grid.bfaces], dtype=np.int64).reshape(-1, 2)
    markers = grid.point_markers[order]
    user_fixed = user_fixed[order]
    off, inc = vertex_to_cells(cells, n)
    bface_of, missing = _k.bface_slots(cells, off, inc, bfaces)
    cons = _constraints(cells, nbr, bface_of, regions, grid.cell_attributes[cell_order])
    ends, slot = _k.constrained_edges(cells, nbr, cons)
    classes = _edge_classes(nbr, slot, bface_of, grid.bface_regions, regions)
    candidate = np.full(n, bool(slide)) & ~user_fixed
    slider, seg_a, seg_b, prev, nxt = _k.segment_sliders(points, ends, classes, candidate)
    on_constraint = np.zeros(n, dtype=np.bool_)
    on_constraint[ends.reshape(-1)] = True
    used = np.zeros(n, dtype=np.bool_)
    used[cells.reshape(-1)] = True
    kind = np.full(n, _k.FIXED, dtype=np.int8)
    kind[used & ~on_constraint & (markers == 0) & ~user_fixed] = _k.FREE
    kind[used & slider] = _k.SLIDER
    method_code = {"odt": _k.ODT, "cvt": _k.CVT, "laplace": _k.LAPLACE}[method]
    # boundary-conforming Delaunay, as checks.boundary_conforming_offenders decides it
    conforming = bool(m and missing == 0 and _k.is_conforming(points, cells, nbr, cons))
    uniform = np.zeros(0)
    initial_flips = 0
    if iterations and m:
        # an input that is not (constrained) Delaunay is made so first: flips only raise
        # the smallest angle
        initial_flips = int(_k.lawson_flips(points, cells, nbr, cons, np.ones(n, dtype=np.bool_)))
    hv = size_at(points) if size_at is not None else uniform
    s0, q0, e0 = _k.mesh_measures(points, cells, nbr, hv) if m else (1.0, 1.0, 0.0)
    floor = s0 * (1.0 + _FLOOR_MARGIN)
    history_s, history_q, history_e = [s0], [q0], [e0]
    moved_log: list[int] = []
    flips_log: list[int] = []
    stopped = "iterations"
    if not (kind != _k.FIXED).any():
        stopped = "nothing to move"
        iterations = 0
    for _ in range(iterations):
        saved = (points.copy(), cells.copy(), nbr.copy(), cons.copy())
        if size_at is not None:
            hv = size_at(points)
        off, inc = vertex_to_cells(cells, n)
        near = _k.near_constraints(cells, cons, off, inc, 2) if conforming else np.zeros(n, dtype=np.bool_)
        frozen = np.zeros(n, dtype=np.bool_)
        for attempt in range(_RETRIES + 1):
            moved_mask = np.zeros(n, dtype=np.bool_)
            moved = _k.sweep(points, cells, nbr, cons, off, inc, kind, seg_a, seg_b, prev, nxt, hv, method_code,
                             floor, _KEEP, conforming, near, frozen, _HALVINGS, moved_mask)
            flips = _k.lawson_flips(points, cells, nbr, cons, moved_mask)
            if not conforming:
                break
            at_fault = _k.conforming_offenders(points, cells, nbr, cons)
            if len(at_fault) == 0:
                break
            at_fault = np.unique(at_fault)
            moved_now = moved_mask[at_fault]
            points[:], cells[:], nbr[:], cons[:] = saved
            if attempt == _RETRIES or not moved_now.any():
                moved = -1
                break
            frozen[at_fault[moved_now]] = True
            # the stars of the restored mesh
            off, inc = vertex_to_cells(cells, n)
        if moved < 0:
            stopped = "boundary-conforming"
            break
        s, q, e = _k.mesh_measures(points, cells, nbr, hv)
        if q < history_q[-1] or e > history_e[-1]:
            points[:], cells[:], nbr[:], cons[:] = saved
            stopped = "worse"
            break
        moved_log.append(int(moved))
        flips_log.append(int(flips))
        history_s.append(s)
        history_q.append(q)
        history_e.append(e)
        if moved == 0:
            stopped = "converged"
            break
        gain_q = (q - history_q[-2]) / max(history_q[-2], 1e-300)
        gain_e = (history_e[-2] - e) / max(history_e[-2], 1e-300)
        if gain_q < tol and gain_e < tol:
            stopped = "converged"
            break

    points_out = np.empty_like(points)
    points_out[order] = points
    cells_out = np.empty_like(cells)
    cells_out[cell_order] = order[cells]
    nbr_out = np.empty_like(nbr)
    nbr_out[cell_order] = np.where(nbr >= 0, cell_order[np.maximum(nbr, 0)], -1)
    out = Grid(points=points_out, cells=cells_out, bfaces=grid.bfaces, cell_regions=grid.cell_regions,
               bface_regions=grid.bface_regions, point_markers=grid.point_markers,
               point_attributes=grid.point_attributes, cell_attributes=grid.cell_attributes,
               _known_neighbors=nbr_out)
    if not return_report:
        return out
    to_deg = lambda s: math.degrees(math.asin(min(max(s, 0.0), 1.0)))  # noqa: E731
    report = ImproveReport(
        method=method, iterations=len(moved_log), stopped=stopped,
        free=int((kind == _k.FREE).sum()), sliding=int((kind == _k.SLIDER).sum()),
        fixed=int((kind == _k.FIXED).sum()), boundary_conforming=bool(conforming), initial_flips=initial_flips,
        moved=tuple(moved_log), flips=tuple(flips_log),
        min_angle=tuple(to_deg(s) for s in history_s), mean_radius_ratio=tuple(history_q),
        edge_spread=tuple(history_e))
    return out, report


class _CallableModule(types.ModuleType):
    """This module, callable as its ``improve`` function.

    ``delmesh.improve`` is the function when reached through the package's lazy
    attribute; but importing this module first (``from delmesh.improve import
    ImproveReport``) makes the import system bind the package's attribute of the same
    name to the module. Either way ``delmesh.improve(grid, ...)`` then works.
    """

    def __call__(self, *args, **kwargs):
        return improve(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
