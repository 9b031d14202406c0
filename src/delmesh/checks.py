"""Checks of the properties the lecture defines, each returning the offenders.

A check returns the offending cells or edges (empty when the property holds), never
just a bool, so a failure can be shown and debugged; each ``is_*`` function is the
boolean convenience of one check. ``check_all`` runs them all (the ``-C`` switch, on
every mesh delmesh makes; a failing property that the switches promise is a
``MeshCheckWarning``, see ``delmesh.mesher.promised_checks``).

Every sign decision is exact: orientation and in-circle tests use the adaptive exact
predicates of ``kernels/predicates.py``, angle tests the exact sign of a dot product
(``kernels/checks.dot_sign``). Floating point only narrows down candidates.

Conventions, shared by all checks:

* "edge j of cell t" is the edge opposite vertex j of ``grid.cells[t]``, from
  ``cells[t, (j+1) % 3]`` to ``cells[t, (j+2) % 3]``; rows ``[t, j]`` name such edges.
* An *interior edge* has a cell on both sides (``grid.neighbors[t, j] >= 0``); a
  *boundary edge* of the mesh has one.
* A *constrained edge* is an edge that is one of the grid's ``bfaces`` (boundary
  faces: hull or domain boundary, hole boundaries, interior interfaces and other
  segment pieces), compared as unordered vertex pairs.
* An *interface* is an interior edge whose two cells have different ``cell_regions``.

The Delaunay-type checks (Delaunay, constrained, boundary-conforming) and the angle
checks assume an admissible mesh of counterclockwise cells: on an inverted cell the
in-circle sign is reversed and the result means nothing. Run
``admissibility_offenders`` first (``check_all`` reports both).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from . import inputs
from .errors import InvalidInputError
from .grid import Grid
from .kernels import checks as _checks
from .kernels import integrity as _integrity
from .kernels import restricted_voronoi as _rv
from .voronoi_cells import dual_pieces, offending_cells

__all__ = [
    "AdmissibilityReport",
    "BoundaryConformingReport",
    "admissibility_offenders",
    "is_admissible",
    "delaunay_offenders",
    "is_delaunay",
    "constrained_delaunay_offenders",
    "is_constrained_delaunay",
    "boundary_conforming_offenders",
    "is_boundary_conforming_delaunay",
    "angle_signs",
    "acute_offenders",
    "is_acute",
    "weakly_acute_offenders",
    "is_weakly_acute",
    "restricted_voronoi_offenders",
    "structural_problem",
    "check_all",
    "describe_failure",
    "format_summary",
]


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------

def _require_grid(grid) -> Grid:
    if not isinstance(grid, Grid):
        raise InvalidInputError(f"expected a delmesh.Grid, got {type(grid).__name__}")
    return grid


def _frozen(arr: np.ndarray, dtype=np.int64, cols: int | None = None) -> np.ndarray:
    out = np.ascontiguousarray(arr, dtype=dtype)
    if cols is not None:
        out = out.reshape(-1, cols)
    out.setflags(write=False)
    return out


def _local_edges(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m, 3) arrays a, b: edge j of cell t runs from a[t, j] to b[t, j]."""
    return cells[:, [1, 2, 0]], cells[:, [2, 0, 1]]


def _pair_keys(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """int64 key of the unordered pair {a, b} of vertex numbers below n."""
    lo = np.minimum(a, b).astype(np.int64)
    hi = np.maximum(a, b).astype(np.int64)
    return lo * np.int64(max(n, 1)) + hi


def _edge_in_set(grid: Grid, pairs: np.ndarray) -> np.ndarray:
    """(m, 3) bool: edge j of cell t is one of the unordered vertex pairs ``pairs``."""
    m = grid.n_cells
    if len(pairs) == 0 or m == 0:
        return np.zeros((m, 3), dtype=bool)
    n = grid.n_points
    wanted = np.unique(_pair_keys(pairs[:, 0], pairs[:, 1], n))
    a, b = _local_edges(grid.cells)
    keys = _pair_keys(a, b, n)
    pos = np.minimum(np.searchsorted(wanted, keys), len(wanted) - 1)
    return wanted[pos] == keys


def _validate_segments(grid: Grid, segments) -> np.ndarray:
    if segments is None:
        return np.asarray(grid.bfaces, dtype=np.int64).reshape(-1, 2)
    return inputs.index_rows(segments, "segments", 2, grid.n_points, "segment")


def _orientations(grid: Grid) -> np.ndarray:
    return _checks.cell_orientations(grid.points, grid.cells)


# ---------------------------------------------------------------------------
# FEM-admissible
# ---------------------------------------------------------------------------

class _OffenderLists:
    """What the check reports share: one array of offenders per dataclass field."""

    @property
    def ok(self) -> bool:
        """True if no offender of any kind was found."""
        return all(len(getattr(self, f.name)) == 0 for f in fields(self))

    def counts(self) -> dict[str, int]:
        """Number of offenders of each kind."""
        return {f.name: len(getattr(self, f.name)) for f in fields(self)}

    def as_dict(self) -> dict[str, np.ndarray]:
        """Field name -> its offender array."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, eq=False)
class AdmissibilityReport(_OffenderLists):
    """Offenders of FEM-admissibility (see ``admissibility_offenders``); all int64.

    inverted (k,): cells with exact orientation < 0 (clockwise).

    degenerate (k,): cells with orientation exactly 0 (collinear or repeated vertices).

    duplicate_cells (k, 2): rows [s, t], s < t, cells with the same three vertex
        numbers (in any order); s is the first such cell.

    nonmanifold_edges (k, 2): unordered vertex pairs [a, b], a < b, that are an edge
        of more than two cells.

    same_direction_edges (k, 2): directed edges [a, b] that more than one cell
        traverses from a to b (two cells on the same side of an edge overlap).

    hanging_nodes (k, 3): rows [v, t, j]: vertex v lies in the relative interior of
        edge j of cell t (each vertex-edge incidence once, with the lowest such t).

    overlapping_cells (k, 2): rows [s, t], s < t, cells whose open interiors
        intersect (degenerate cells have none and never appear here).

    coincident_points (k, 2): rows [v, w], v < w, distinct vertex numbers used by
        cells with identical coordinates (v the lowest of its group).
    """

    inverted: np.ndarray
    degenerate: np.ndarray
    duplicate_cells: np.ndarray
    nonmanifold_edges: np.ndarray
    same_direction_edges: np.ndarray
    hanging_nodes: np.ndarray
    overlapping_cells: np.ndarray
    coincident_points: np.ndarray



def _duplicate_cells(cells: np.ndarray) -> np.ndarray:
    if len(cells) < 2:
        return np.zeros((0, 2), np.int64)
    srt = np.sort(cells, axis=1)
    order = np.lexsort((srt[:, 2], srt[:, 1], srt[:, 0]))
    s = srt[order]
    same = np.all(s[1:] == s[:-1], axis=1)
    if not same.any():
        return np.zeros((0, 2), np.int64)
    # group starts: the first cell of each run of equal rows (stable sort: lowest index)
    group = np.concatenate([[0], np.cumsum(~same)])
    first = order[np.concatenate([[True], ~same])][group]
    dup = np.concatenate([[False], same])
    return np.column_stack([first[dup], order[dup]])


def _edge_multiplicities(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Non-manifold unordered edges and directed edges used more than once."""
    n = grid.n_points
    a, b = _local_edges(grid.cells)
    a, b = a.ravel(), b.ravel()
    proper = a != b
    a, b = a[proper], b[proper]
    if len(a) == 0:
        empty = np.zeros((0, 2), np.int64)
        return empty, empty
    key_u, count_u = np.unique(_pair_keys(a, b, n), return_counts=True)
    over = key_u[count_u > 2]
    nonmanifold = np.column_stack([over // n, over % n])
    key_d, count_d = np.unique(a.astype(np.int64) * n + b, return_counts=True)
    twice = key_d[count_d > 1]
    same_dir = np.column_stack([twice // n, twice % n])
    return nonmanifold.astype(np.int64), same_dir.astype(np.int64)


def _coincident_points(grid: Grid) -> np.ndarray:
    used = np.unique(grid.cells)
    if len(used) < 2:
        return np.zeros((0, 2), np.int64)
    xy = grid.points[used]
    order = np.lexsort((used, xy[:, 1], xy[:, 0]))
    s = xy[order]
    same = np.all(s[1:] == s[:-1], axis=1)
    if not same.any():
        return np.zeros((0, 2), np.int64)
    group = np.concatenate([[0], np.cumsum(~same)])
    first = used[order][np.concatenate([[True], ~same])][group]
    dup = np.concatenate([[False], same])
    return np.column_stack([first[dup], used[order][dup]]).astype(np.int64)


def _dedupe_hanging(cells: np.ndarray, rows: np.ndarray, n: int) -> np.ndarray:
    if len(rows) == 0:
        return np.zeros((0, 3), np.int64)
    v, t, j = rows[:, 0], rows[:, 1], rows[:, 2]
    ea = cells[t, (j + 1) % 3]
    eb = cells[t, (j + 2) % 3]
    edge = _pair_keys(ea, eb, n)
    order = np.lexsort((j, t, edge, v))
    r, e = rows[order], edge[order]
    keep = np.ones(len(r), dtype=bool)
    keep[1:] = (r[1:, 0] != r[:-1, 0]) | (e[1:] != e[:-1])
    return np.ascontiguousarray(r[keep])


def admissibility_offenders(grid: Grid) -> AdmissibilityReport:
    """Offenders of FEM-admissibility (conforming, non-overlapping triangulation).

    The mesh is FEM-admissible if every cell is a proper triangle (exact orientation
    > 0: counterclockwise, not degenerate), the closed cells cover their union
    without overlap (open interiors pairwise disjoint), and any two distinct cells
    meet in nothing, in a common vertex or in a common edge (conforming). In terms
    of the report's fields (``AdmissibilityReport``), all of these are empty:

    * ``inverted``, ``degenerate``: orientation < 0 / == 0, exactly.
    * ``duplicate_cells``: the same vertex triple twice.
    * ``nonmanifold_edges``: an edge of more than two cells; with no such edges and
      no overlaps, every interior edge is shared by exactly two cells.
    * ``same_direction_edges``: two cells traversing an edge in the same direction
      (both lie on the same side of it, so they overlap or one is inverted).
    * ``hanging_nodes``: a vertex in the relative interior of another cell's edge
      (exact orient2d == 0 and inside the edge's bounding box, not at an endpoint).
    * ``overlapping_cells``: all pairs of cells with intersecting interiors, found
      by an exact separating-edge test on every pair of cells whose bounding boxes
      meet (see kernels/checks.py). This also catches what no local test sees:
      two stacked components, or the star of a vertex wrapping twice around it.
    * ``coincident_points``: two vertex numbers at the same place; the cells at that
      point then touch geometrically without sharing a vertex (a seam or slit).

    On the area identity: the signed cell areas sum to the area enclosed by the
    mesh's boundary edges (Green's theorem) as soon as every interior edge is used
    once in each direction, because the contributions of the two directions cancel.
    The identity is therefore implied by the edge tests above and cannot see
    overlaps that keep edges paired (stacked components), which is why overlaps are
    tested pairwise instead. Boundary faces (``grid.bfaces``) are not part of this
    check; ``boundary_conforming_offenders`` reports bfaces that are not edges.

    Points not used by any cell are ignored. Cost: O(m log m) plus the number of
    cell pairs with intersecting bounding boxes.
    """
    grid = _require_grid(grid)
    cells = grid.cells
    n = grid.n_points
    orient = _orientations(grid)
    nonmanifold, same_dir = _edge_multiplicities(grid)
    pairs, hanging = _checks.overlaps_and_hanging(grid.points, cells, orient)
    if len(pairs):
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    return AdmissibilityReport(
        inverted=_frozen(np.flatnonzero(orient < 0)),
        degenerate=_frozen(np.flatnonzero(orient == 0)),
        duplicate_cells=_frozen(_duplicate_cells(cells), cols=2),
        nonmanifold_edges=_frozen(nonmanifold, cols=2),
        same_direction_edges=_frozen(same_dir, cols=2),
        hanging_nodes=_frozen(_dedupe_hanging(cells, hanging, n), cols=3),
        overlapping_cells=_frozen(pairs, cols=2),
        coincident_points=_frozen(_coincident_points(grid), cols=2),
    )


def is_admissible(grid: Grid) -> bool:
    """True if the grid is FEM-admissible (see admissibility_offenders)."""
    return admissibility_offenders(grid).ok


# ---------------------------------------------------------------------------
# Delaunay and constrained Delaunay
# ---------------------------------------------------------------------------

def delaunay_offenders(grid: Grid) -> np.ndarray:
    """Interior edges that are not locally Delaunay: (k, 2) int64 rows [cell, j].

    Row [t, j] is the edge of cell t opposite its vertex j, with the neighbour
    u = grid.neighbors[t, j] >= 0; it is reported when the vertex of u off the edge
    lies strictly inside the circumcircle of t (exact incircle > 0). Each edge is
    reported once, from the lower-numbered of its two cells. Cocircular quadruples
    (incircle exactly 0, as in every rectangle of a tensor grid) are allowed.
    A triangulation of a convex region is Delaunay (no vertex strictly inside any
    cell's circumcircle) iff every interior edge is locally Delaunay (Delaunay's
    lemma). For a non-convex region, or one with holes, the local property means
    Delaunay with visibility blocked by the region's boundary (see
    ``constrained_delaunay_offenders``), which is what meshers of domains produce.
    """
    grid = _require_grid(grid)
    return _frozen(_checks.non_delaunay_edges(grid.points, grid.cells, grid.neighbors), cols=2)


def is_delaunay(grid: Grid) -> bool:
    """True if every interior edge is locally Delaunay (see delaunay_offenders)."""
    return len(delaunay_offenders(grid)) == 0


def constrained_delaunay_offenders(grid: Grid, segments=None) -> np.ndarray:
    """Unconstrained interior edges that are not locally Delaunay: rows [cell, j].

    Like ``delaunay_offenders``, but edges that are constraints are exempt.
    segments: (k, 2) vertex numbers of the constrained edges; None (default) means
    ``grid.bfaces``. Given segments replace the bfaces (pass both concatenated to
    keep both). A segment is matched to a mesh edge as an unordered vertex pair, so
    segments must be given as the mesh edges they consist of (as bfaces are), not as
    the longer input segments a mesher split.

    A triangulation is constrained Delaunay if the circumcircle of each cell contains
    no vertex, strictly inside, that is visible from the cell's interior, visibility
    being blocked by the constrained edges and by the boundary of the meshed region.
    The local test is equivalent for a triangulation (an admissible mesh whose edges
    include all constraints):

    * If an unconstrained interior edge between t and u fails, the far vertex w of u
      is strictly inside the circumcircle of t and is seen from t's interior through
      the open edge, which blocks nothing: t violates the definition.
    * Conversely, suppose every unconstrained edge is locally Delaunay and a vertex v
      strictly inside the circumcircle of t is visible from a point x inside t (x
      chosen so that the sight line meets no other vertex). Walking from x to v, the
      sight line crosses cells t = t0, t1, ..., tk (v a vertex of tk) through
      interior edges that are neither constraints nor boundary edges (those would
      block the sight), so all of them are locally Delaunay. Two circles through
      the endpoints of an edge are nested on each side of its line; since the far
      vertex of t(i) is not strictly inside the circle of t(i-1), on t(i)'s side the
      disc of t(i-1) lies within the disc of t(i). v is on that side (the sight line
      crosses the edge's line once, before reaching v), so by induction v is
      strictly inside the circumcircle of every t(i), finally of tk, which passes
      through v: a contradiction.

    The same argument is the proof of Delaunay's lemma with no constraints.
    """
    grid = _require_grid(grid)
    seg = _validate_segments(grid, segments)
    exempt = _edge_in_set(grid, seg)
    return _frozen(_checks.locally_non_delaunay(grid.points, grid.cells, grid.neighbors, exempt), cols=2)


def is_constrained_delaunay(grid: Grid, segments=None) -> bool:
    """True if every unconstrained interior edge is locally Delaunay."""
    return len(constrained_delaunay_offenders(grid, segments)) == 0


# ---------------------------------------------------------------------------
# angles: Gabriel, acute, weakly acute
# ---------------------------------------------------------------------------

def angle_signs(grid: Grid) -> np.ndarray:
    """(m, 3) int8: entry [t, j] is the exact sign of the cosine of cell t's angle at vertex j.

    1: acute (< 90 degrees), 0: right (exactly 90 degrees, or vertex j coincides with
    another vertex of t), -1: obtuse (> 90 degrees). The angle at w opposite the edge
    (a, b) is obtuse iff (a - w) . (b - w) < 0; its sign is computed exactly.
    """
    grid = _require_grid(grid)
    return _frozen(_checks.cell_angle_signs(grid.points, grid.cells), dtype=np.int8, cols=3)


@dataclass(frozen=True, eq=False)
class BoundaryConformingReport(_OffenderLists):
    """Offenders of the boundary-conforming Delaunay property; all int64.

    non_delaunay (k, 2): rows [t, j], interior edges not locally Delaunay
        (``delaunay_offenders``).
    non_gabriel_boundary (k, 2): rows [t, j]: edge j of cell t is a boundary face
        (a bface, or an edge of the mesh with one cell) and the angle of t at
        vertex j, opposite it, is greater than 90 degrees.
    non_gabriel_interface (k, 2): rows [t, j]: edge j of cell t separates cells of
        different regions and the angle of t at vertex j is greater than 90 degrees.
        An edge that is both a bface and an interface appears in both lists, and
        an interior edge appears once for each cell in which it fails.
    bfaces_not_edges (k,): indices into ``grid.bfaces`` of boundary faces that are not
        an edge of any cell (so they cannot be checked and the grid is inconsistent).
    """

    non_delaunay: np.ndarray
    non_gabriel_boundary: np.ndarray
    non_gabriel_interface: np.ndarray
    bfaces_not_edges: np.ndarray


def _bfaces_not_edges(grid: Grid) -> np.ndarray:
    k = len(grid.bfaces)
    if k == 0:
        return np.zeros(0, np.int64)
    n = grid.n_points
    a, b = _local_edges(grid.cells)
    edge_keys = np.unique(_pair_keys(a.ravel(), b.ravel(), n))
    keys = _pair_keys(grid.bfaces[:, 0], grid.bfaces[:, 1], n)
    if len(edge_keys) == 0:
        return np.arange(k, dtype=np.int64)
    pos = np.minimum(np.searchsorted(edge_keys, keys), len(edge_keys) - 1)
    return np.flatnonzero(edge_keys[pos] != keys)


def boundary_conforming_offenders(grid: Grid) -> BoundaryConformingReport:
    """Offenders of the boundary-conforming Delaunay property.

    A mesh is boundary-conforming Delaunay if it is Delaunay (every interior edge
    locally Delaunay, cocircular allowed) and every boundary face and every interior
    interface has the Gabriel property, decided here as: no angle opposite the edge,
    in any cell adjacent to it, is greater than 90 degrees (exact sign of a dot
    product; exactly 90 degrees is allowed). Boundary faces are the grid's bfaces
    together with the edges of the mesh that have one cell; interfaces are interior
    edges between cells of different ``cell_regions``. By Thales' theorem the angle
    at w opposite (a, b) exceeds 90 degrees iff w is strictly inside the circle with
    diameter ab, so the condition says that no vertex of a cell at the edge lies
    strictly inside the edge's diametral circle; in a Delaunay mesh the half of that
    disc on each adjacent cell's side then has no vertex strictly inside. It is what the
    Voronoi finite volume method needs: the circumcentre of each cell at the edge
    lies on that cell's side of the edge (or on it), so the Voronoi cells are cut
    properly by the boundary and by the interfaces.
    The result says which edges fail and why (``BoundaryConformingReport``).
    """
    grid = _require_grid(grid)
    nb = grid.neighbors
    signs = _checks.cell_angle_signs(grid.points, grid.cells)
    obtuse = signs < 0
    boundary = (nb < 0) | _edge_in_set(grid, np.asarray(grid.bfaces).reshape(-1, 2))
    regions = grid.cell_regions
    interior = nb >= 0
    other = np.where(interior, regions[np.maximum(nb, 0)], 0)
    interface = interior & (other != regions[:, None])
    return BoundaryConformingReport(
        non_delaunay=delaunay_offenders(grid),
        non_gabriel_boundary=_frozen(np.argwhere(boundary & obtuse), cols=2),
        non_gabriel_interface=_frozen(np.argwhere(interface & obtuse), cols=2),
        bfaces_not_edges=_frozen(_bfaces_not_edges(grid)),
    )


def is_boundary_conforming_delaunay(grid: Grid) -> bool:
    """True if the grid is boundary-conforming Delaunay (see boundary_conforming_offenders)."""
    return boundary_conforming_offenders(grid).ok


def _angle_offenders(grid: Grid, strict: bool) -> np.ndarray:
    grid = _require_grid(grid)
    signs = _checks.cell_angle_signs(grid.points, grid.cells)
    orient = _orientations(grid)
    worst = signs.min(axis=1) if len(signs) else np.zeros(0, np.int8)
    bad = (worst <= 0) if strict else (worst < 0)
    return _frozen(np.flatnonzero(bad | (orient == 0)))


def acute_offenders(grid: Grid) -> np.ndarray:
    """Cells with an angle of 90 degrees or more: (k,) int64.

    A mesh is acute if every angle of every cell is strictly less than 90 degrees
    (exact: (a - w) . (b - w) > 0 at every vertex w). Degenerate cells (exact
    orientation 0) have no proper angles and are always offenders.
    """
    return _angle_offenders(grid, strict=True)


def is_acute(grid: Grid) -> bool:
    """True if every angle is < 90 degrees (see acute_offenders)."""
    return len(acute_offenders(grid)) == 0


def weakly_acute_offenders(grid: Grid) -> np.ndarray:
    """Cells with an angle greater than 90 degrees: (k,) int64.

    A mesh is weakly acute if every angle is at most 90 degrees (exact:
    (a - w) . (b - w) >= 0 at every vertex w); right angles are allowed. Degenerate
    cells (exact orientation 0) are always offenders.
    """
    return _angle_offenders(grid, strict=False)


def is_weakly_acute(grid: Grid) -> bool:
    """True if every angle is <= 90 degrees (see weakly_acute_offenders)."""
    return len(weakly_acute_offenders(grid)) == 0


# ---------------------------------------------------------------------------
# restricted Voronoi cells (the finite volume method's control volumes)
# ---------------------------------------------------------------------------

def restricted_voronoi_offenders(grid: Grid) -> np.ndarray:
    """Cells whose piece of the restricted Voronoi cells is not a proper dual: (k,) int64.

    The finite volume method's cell of a point k is the union of k's wedge
    quadrilaterals (k, mid(k, a), c_T, mid(k, b)) over the cells T = (k, a, b) at k,
    c_T the circumcentre (``delmesh.restricted_voronoi``). Cell T is an offender if

    * its circumcentre is not reached within the closure of T's region. Only an
      obtuse cell (exact sign of a dot product) has c_T outside T, beyond the edge e
      opposite the obtuse angle. T is an offender when e is an edge of the mesh
      boundary or an interface (exactly the non-Gabriel faces of
      ``boundary_conforming_offenders``), and otherwise when the straight segment
      from T's centroid to c_T, which leaves T through e, leaves the union of the
      closed cells of T's region through a boundary edge or an interface before it
      reaches a cell containing c_T. The wedges of T then reach beyond the domain or
      into another region. The segment is followed cell by cell with exact
      orientation tests of the rounded centroid and circumcentre; one that meets a
      vertex is decided as if it passed just right of it. Faces (bfaces) inside one
      region do not block;
    * or it has an interior edge that is not locally Delaunay (the far vertex strictly
      inside the circumcircle, as ``delaunay_offenders``; the sum of the two cells'
      cotangents decides where it is clearly away from zero, the exact incircle test
      elsewhere). Both cells of such an edge are offenders: their bisector pieces
      turn back on each other, and the cells of the edge's endpoints overlap.

    Obtuse cells are no offenders by themselves: their negative wedge pieces cancel
    against the neighbours' on a Delaunay grid. On a boundary-conforming Delaunay grid
    (``boundary_conforming_offenders``) no cell is an offender: its boundary faces and
    interfaces are Gabriel edges, and then no circumcentre lies beyond them (the
    lemma Delaunay refinement rests on; ``tests/test_restricted_voronoi.py`` checks it
    on meshes made with -D). The ``improper`` points of
    ``delmesh.restricted_voronoi(grid)`` are the vertices of these cells.

    Raises InvalidInputError for clockwise or degenerate cells (they have no
    circumcentre to speak of); run ``admissibility_offenders`` first.
    """
    grid = _require_grid(grid)
    if grid.n_cells == 0:
        return _frozen(np.zeros(0, np.int64))
    edge_factors, _ = dual_pieces(grid)
    centres, obtuse, right = _rv.dual_centres(np.ascontiguousarray(grid.points), np.ascontiguousarray(grid.cells))
    return offending_cells(grid, centres, obtuse, right, edge_factors)


# ---------------------------------------------------------------------------
# everything at once
# ---------------------------------------------------------------------------

def _entry(offenders, kind: str | None = None) -> dict:
    if isinstance(offenders, (AdmissibilityReport, BoundaryConformingReport)):
        counts = offenders.counts()
        return {"ok": offenders.ok, "count": sum(counts.values()), "counts": counts,
                "offenders": offenders.as_dict()}
    return {"ok": len(offenders) == 0, "count": len(offenders), "counts": {kind: len(offenders)},
            "offenders": {kind: offenders}}


def structural_problem(grid: Grid) -> str | None:
    """The first violation of the O(m) structural check the mesher runs on every mesh it
    returns, as a message, or None.

    The check (``kernels/integrity.check_output``): every vertex number in range, every
    used vertex finite, every cell strictly counterclockwise (exact orient2d), and no
    fold: around every vertex the cells turn once at most (an exact winding count, which
    sees a fan that wraps twice around a vertex even when every cell is
    counterclockwise and every edge is shared consistently). It is the fast subset of
    ``admissibility_offenders``, which also finds overlaps of separate pieces and
    hanging nodes, at O(m log m) and more. During meshing, the environment variable
    DELMESH_VALIDATE=1 also checks the half-edge structure after every stage.

    Examples
    --------
    >>> import delmesh
    >>> grid = delmesh.triangulate([[0, 0], [1, 0], [0, 1], [1, 1]])
    >>> print(delmesh.checks.structural_problem(grid))
    None
    """
    grid = _require_grid(grid)  # (a Grid's vertex numbers are in range and its points finite)
    cells = np.ascontiguousarray(grid.cells, dtype=np.int64)
    points = np.ascontiguousarray(grid.points, dtype=np.float64)
    code, where = _integrity.check_output(points, cells, np.ascontiguousarray(grid.neighbors, dtype=np.int64), True)
    if code == _integrity.OK:
        return None
    return f"{_integrity.MESSAGES[code]} ({'vertex' if code == _integrity.FOLDED else 'cell'} {int(where)})"


def check_all(grid: Grid) -> dict[str, dict]:
    """Run every check; a dict keyed by property name, in this order:

    ``admissible``, ``delaunay``, ``constrained_delaunay`` (with the bfaces as
    constraints), ``boundary_conforming_delaunay``, ``weakly_acute``, ``acute``.
    Each value is a dict with ``ok`` (bool), ``count`` (total offenders), ``counts``
    (offenders per kind) and ``offenders`` (kind -> int64 array, as the individual
    check returns them). The kinds are the fields of ``AdmissibilityReport`` and
    ``BoundaryConformingReport``, ``non_delaunay`` for the two Delaunay checks,
    ``obtuse_cells`` (weakly acute) and ``non_acute_cells`` (acute).
    ``format_summary`` turns the result into lines of text.

    Parameters
    ----------
    grid : Grid
        The mesh to check.

    Returns
    -------
    dict
        Property name -> ``{"ok", "count", "counts", "offenders"}``, as above.

    Raises
    ------
    InvalidInputError
        ``grid`` is not a :class:`~delmesh.Grid`.

    Examples
    --------
    The unit square cut into right isosceles triangles is conforming Delaunay, and
    not acute:

    >>> import delmesh
    >>> square = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]],
    ...           "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    >>> report = delmesh.checks.check_all(delmesh.triangulate(square, "pq30a0.1D"))
    >>> {name: entry["ok"] for name, entry in report.items()}  # doctest: +NORMALIZE_WHITESPACE
    {'admissible': True, 'delaunay': True, 'constrained_delaunay': True,
     'boundary_conforming_delaunay': True, 'weakly_acute': True, 'acute': False}
    >>> for line in delmesh.checks.format_summary(report):
    ...     print(line)
      FEM-admissible: yes
      Delaunay: yes
      constrained Delaunay: yes
      boundary-conforming Delaunay: yes
      weakly acute: yes
      acute: no (16 cells with an angle >= 90 degrees)
    """
    grid = _require_grid(grid)
    return {
        "admissible": _entry(admissibility_offenders(grid)),
        "delaunay": _entry(delaunay_offenders(grid), "non_delaunay"),
        "constrained_delaunay": _entry(constrained_delaunay_offenders(grid), "non_delaunay"),
        "boundary_conforming_delaunay": _entry(boundary_conforming_offenders(grid)),
        "weakly_acute": _entry(weakly_acute_offenders(grid), "obtuse_cells"),
        "acute": _entry(acute_offenders(grid), "non_acute_cells"),
    }


_TITLES = {
    "admissible": "FEM-admissible",
    "delaunay": "Delaunay",
    "constrained_delaunay": "constrained Delaunay",
    "boundary_conforming_delaunay": "boundary-conforming Delaunay",
    "weakly_acute": "weakly acute",
    "acute": "acute",
}

_LABELS = {
    "inverted": "inverted cells",
    "degenerate": "degenerate cells",
    "duplicate_cells": "duplicate cells",
    "nonmanifold_edges": "edges of more than two cells",
    "same_direction_edges": "edges used twice in one direction",
    "hanging_nodes": "hanging nodes",
    "overlapping_cells": "overlapping cell pairs",
    "coincident_points": "coincident points",
    "non_delaunay": "non-Delaunay edges",
    "non_gabriel_boundary": "non-Gabriel boundary faces",
    "non_gabriel_interface": "non-Gabriel interfaces",
    "bfaces_not_edges": "bfaces that are not edges",
    "obtuse_cells": "cells with an angle > 90 degrees",
    "non_acute_cells": "cells with an angle >= 90 degrees",
}


def _offender_counts(entry: dict) -> str:
    return ", ".join(f"{c} {_LABELS.get(kind, kind)}" for kind, c in entry["counts"].items() if c)


def describe_failure(name: str, entry: dict) -> str:
    """One sentence on a failed ``check_all`` entry: the property, the offenders per
    kind and the first offender, e.g. ``the mesh is not constrained Delaunay (2
    non-Delaunay edges; the first: non_delaunay [17, 1])``."""
    title = _TITLES.get(name, name)
    first = next(((kind, arr) for kind, arr in entry["offenders"].items() if len(arr)), None)
    where = f"; the first: {first[0]} {np.asarray(first[1])[0].tolist()}" if first is not None else ""
    return f"the mesh is not {title} ({_offender_counts(entry)}{where})"


def format_summary(summary: dict[str, dict]) -> list[str]:
    """Lines of text for a ``check_all`` result, e.g. for ``delmesh -C``. An entry with
    ``"promised": True`` (the mesher's -C adds it) is marked "(promised)"."""
    lines = []
    for name, entry in summary.items():
        title = _TITLES.get(name, name)
        mark = " (promised)" if entry.get("promised") else ""
        if entry["ok"]:
            lines.append(f"  {title}{mark}: yes")
            continue
        lines.append(f"  {title}{mark}: no ({_offender_counts(entry)})")
    return lines
