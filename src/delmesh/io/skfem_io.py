"""Grids to and from scikit-fem meshes (the ``fem`` extra: ``pip install delmesh[fem]``).

The mapping, both ways:

=====================  ======================================================
delmesh Grid           scikit-fem ``MeshTri``
=====================  ======================================================
points (n, 2)          ``mesh.p`` (2, n)
cells (m, 3)           ``mesh.t`` (3, m); see ``sort_t`` below
cell region r          ``mesh.subdomains[name]``: the indices of its cells
bface region r         ``mesh.boundaries[name]``: the indices (into
                       ``mesh.facets``) of the facets its bfaces lie on
=====================  ======================================================

**Names.** Region ``r`` is called ``"region<r>"`` (``"region1"``, ``"region-2"``),
cell regions in ``subdomains`` and bface regions in ``boundaries``, unless a mapping
``{region: name}`` names it otherwise. Reading back, a name is turned into a region
number by the mapping ``{name: region}`` given to ``Grid.from_skfem``, else by the same
``"region<r>"`` rule; any other name is an error that says which mapping to pass.

**Orientation.** A bface ``(a, b)`` has its "own" cell on its left (for the
counterclockwise outer boundary of a mesh from delmesh: the cell inside). In scikit-fem
a boundary is an index array, or an ``OrientedBoundary`` whose ``ori`` picks the cell
``mesh.f2t[ori, facet]`` that is inside it (normals point away from it). Boundaries
made here are plain index arrays where every bface's own cell is ``f2t[0]``, else
oriented so that ``f2t[ori]`` is the own cell, which is what scikit-fem's facet bases
use for the normal. Reading back, each facet is directed with its inside cell on the
left. A bface with no cell on its left (a clockwise outer face) cannot be told apart
from the counterclockwise one and comes back counterclockwise.

**What a round trip keeps.** Grid -> MeshTri -> Grid gives back the points exactly,
the cells (exactly with ``sort_t=False``; with scikit-fem's default ``sort_t=True``
each cell's vertices come back in the same cyclic, counterclockwise order but may start
at another vertex), the cell regions, and the bfaces with their regions as described
above; the bfaces come grouped by region, regions in the order of their first bface
(so a grid whose bface regions are contiguous comes back in the same order). Point
markers and attributes and cell attributes have no place in a MeshTri and are not
carried (they come back 0 / empty).

**Meshes made by scikit-fem.** ``mesh.subdomains`` None (no named subdomains) means
one region, ``default_region``; cells in no named subdomain get ``default_region`` too.
A cell in two subdomains with different region numbers is an error. ``mesh.boundaries``
None means that the boundary facets (facets of one element) become the bfaces, region 1;
with named boundaries only the named facets become bfaces (the others are the natural,
no-flux boundary both in scikit-fem and in :mod:`delmesh.fvm`), a facet in two
boundaries gives two bfaces. Clockwise elements are turned counterclockwise. For a
quadratic ``MeshTri2`` the vertices are kept and the midpoint nodes dropped.

This module knows a Grid by its fields only (``inputs.grid``): :mod:`delmesh.grid`
imports it, so it never imports the Grid class; :func:`grid_fields` returns the
fields :meth:`Grid.from_skfem <delmesh.Grid.from_skfem>` makes a Grid of.

scikit-fem is imported when a function here is called (a lazy import of an optional
package), never at ``import delmesh``.
"""
from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from .. import inputs
from ..errors import InvalidInputError

if TYPE_CHECKING:  # pragma: no cover
    import skfem

    from ..grid import Grid

__all__ = ["to_skfem", "grid_fields", "region_name"]

_INSTALL_HINT = "pip install delmesh[fem]  (or: pip install scikit-fem)"
_NAME = re.compile(r"region(-?[0-9]+)")


def _skfem():
    try:
        import skfem
    except ImportError as exc:
        raise ImportError(
            f"delmesh.io.skfem_io needs scikit-fem, which is not installed; install the 'fem' extra: {_INSTALL_HINT}"
        ) from exc
    return skfem


def region_name(region: int) -> str:
    """The default scikit-fem name of a region: ``"region<r>"``.

    Parameters
    ----------
    region : int
        A cell or bface region number.

    Returns
    -------
    str
        ``f"region{region}"``, e.g. ``"region3"``, ``"region-1"``.
    """
    return f"region{int(region)}"


def _names(regions: np.ndarray, mapping: Mapping[int, str] | None, what: str) -> dict[int, str]:
    """{region: name} for the distinct ``regions`` in order of first appearance."""
    _, first = np.unique(regions, return_index=True)
    ordered = [int(r) for r in regions[np.sort(first)]]
    mapping = dict(mapping or {})
    unknown = sorted(set(int(k) for k in mapping) - set(ordered))
    if unknown:
        raise InvalidInputError(f"to_skfem: {what} {unknown} named in the mapping are not {what} of the grid "
                                f"(it has {sorted(ordered)})")
    names: dict[int, str] = {}
    for r in ordered:
        name = mapping.get(r, region_name(r))
        if not isinstance(name, str) or not name:
            raise InvalidInputError(f"to_skfem: the name of {what[:-1]} {r} must be a non-empty string, got {name!r}")
        names[r] = name
    seen: dict[str, int] = {}
    for r, name in names.items():
        if name in seen:
            raise InvalidInputError(f"to_skfem: {what} {seen[name]} and {r} would both be called {name!r}")
        seen[name] = r
    return names


def _edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """Undirected int64 keys of (k, 2) edges."""
    a = np.minimum(edges[:, 0], edges[:, 1]).astype(np.int64)
    b = np.maximum(edges[:, 0], edges[:, 1]).astype(np.int64)
    return a * n + b


def _left_cells(cells: np.ndarray, faces: np.ndarray, n: int) -> np.ndarray:
    """(k,) int64: the cell that has the directed edge ``faces[i]`` (a -> b) in its
    cyclic vertex order, i.e. lies on its left when the cells are counterclockwise; -1
    if none does."""
    if not len(faces):
        return np.zeros(0, dtype=np.int64)
    m = len(cells)
    directed = np.concatenate([cells[:, [0, 1]], cells[:, [1, 2]], cells[:, [2, 0]]]).astype(np.int64)
    owner = np.tile(np.arange(m, dtype=np.int64), 3)
    keys = directed[:, 0] * n + directed[:, 1]
    order = np.argsort(keys, kind="stable")
    keys = keys[order]
    want = faces[:, 0].astype(np.int64) * n + faces[:, 1].astype(np.int64)
    pos = np.minimum(np.searchsorted(keys, want), len(keys) - 1)
    hit = keys[pos] == want
    return np.where(hit, owner[order][pos], -1)


def to_skfem(grid: "Grid", subdomains: Mapping[int, str] | None = None,
             boundaries: Mapping[int, str] | None = None, *, sort_t: bool = True) -> "skfem.MeshTri":
    """The scikit-fem ``MeshTri`` of ``grid``, its regions as named subdomains and boundaries.

    Parameters
    ----------
    grid : Grid
        The grid: points (n, 2) float64, cells (m, 3) int64 (m >= 1), bfaces (k, 2)
        int64, each bface an edge of some cell.
    subdomains : mapping of int to str, optional
        Names of cell regions, ``{region: name}``; regions left out are called
        ``"region<r>"`` (see :func:`region_name`). Every key must be a cell region.
    boundaries : mapping of int to str, optional
        Names of bface regions, likewise.
    sort_t : bool, default True
        Passed to ``MeshTri``: scikit-fem's default sorts the vertex indices of each
        element, which some of its elements (e.g. Morley, Argyris) need; ``False``
        keeps each cell's vertices in the grid's (counterclockwise) order, enough for
        Lagrange elements and needed for a round trip that keeps the cells exactly.

    Returns
    -------
    skfem.MeshTri
        ``p`` (2, n) float64, ``t`` (3, m) int32, ``subdomains`` {name: (c,) int64 cell
        indices} with one entry per cell region, ``boundaries`` {name: (f,) int32 facet
        indices, or an ``OrientedBoundary``} with one entry per bface region, in the order
        of each region's first bface (empty when the grid has no bfaces). Points used by
        no cell stay in ``p``; scikit-fem numbers P1 degrees of freedom up to the largest
        vertex index in ``t``, so such a point gets a degree of freedom that no element
        couples (a zero row: condense it away) or, after the last used index, none.

    Raises
    ------
    InvalidInputError
        A grid without cells, a bface that is no edge of a cell, a mapping key that is
        no region, or two regions given the same name.
    ImportError
        scikit-fem is not installed.
    """
    skfem = _skfem()
    inputs.grid(grid, "to_skfem")
    if grid.n_cells == 0:
        raise InvalidInputError("to_skfem: the grid has no cells; a scikit-fem mesh needs at least one")
    n = grid.n_points
    cells = np.asarray(grid.cells)
    bfaces = np.asarray(grid.bfaces)
    cell_names = _names(np.asarray(grid.cell_regions), subdomains, "cell regions")
    face_names = _names(np.asarray(grid.bface_regions), boundaries, "bface regions")

    mesh = skfem.MeshTri(np.ascontiguousarray(grid.points.T, dtype=np.float64), np.ascontiguousarray(cells.T), sort_t=sort_t)

    named_cells = {name: np.nonzero(grid.cell_regions == r)[0] for r, name in cell_names.items()}
    named_faces: dict[str, Any] = {}
    if len(bfaces):
        facets = np.asarray(mesh.facets)
        facet_keys = _edge_keys(facets.T, n)
        order = np.argsort(facet_keys)
        want = _edge_keys(bfaces, n)
        pos = np.minimum(np.searchsorted(facet_keys[order], want), len(order) - 1)
        found = facet_keys[order][pos] == want
        if not found.all():
            i = int(np.nonzero(~found)[0][0])
            raise InvalidInputError(f"to_skfem: bface {i} {tuple(bfaces[i].tolist())} is not an edge of any cell")
        facet_of = order[pos].astype(np.int32)
        left = _left_cells(cells, bfaces, n)
        f2t = np.asarray(mesh.f2t)
        ori = ((f2t[1, facet_of] == left) & (f2t[0, facet_of] != left) & (left >= 0)).astype(np.int32)
        from skfem.generic_utils import OrientedBoundary  # (scikit-fem: an optional package)

        for r, name in face_names.items():
            mine = grid.bface_regions == r
            if ori[mine].any():
                named_faces[name] = OrientedBoundary(facet_of[mine], ori[mine])
            else:
                named_faces[name] = facet_of[mine]
    # with_boundaries on a mesh without boundaries keeps an empty dict (not None): a
    # grid without bfaces comes back without bfaces.
    return mesh.with_subdomains(named_cells).with_boundaries(named_faces)


def _number(name: str, mapping: Mapping[str, int], what: str, key: str) -> int:
    if name in mapping:
        value = mapping[name]
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise InvalidInputError(f"from_skfem: {key}[{name!r}] must be an integer region, got {value!r}")
        return int(value)
    match = _NAME.fullmatch(name) if isinstance(name, str) else None
    if match is None:
        raise InvalidInputError(
            f"from_skfem: {what} {name!r} has no region number: call it 'region<number>' or pass "
            f"{key}={{{name!r}: <number>, ...}}"
        )
    return int(match.group(1))


def _indices(values, length: int, what: str, noun: str) -> np.ndarray:
    """A subdomain's or boundary's members: a boolean mask, or numbers (inputs.indices)."""
    arr = np.asarray(values)
    if arr.dtype == bool:
        if arr.shape != (length,):
            raise InvalidInputError(f"from_skfem: {what}: a boolean mask of shape {arr.shape}, expected ({length},)")
        return np.nonzero(arr)[0]
    return inputs.indices(arr, length, f"from_skfem: {what}", noun)


def grid_fields(mesh: "skfem.MeshTri", subdomains: Mapping[str, int] | None = None,
                boundaries: Mapping[str, int] | None = None, *, default_region: int = 1) -> dict:
    """The Grid of a scikit-fem triangle mesh as the Grid's fields (see the module
    docstring for the rules); :meth:`Grid.from_skfem <delmesh.Grid.from_skfem>` makes
    the Grid.

    Parameters
    ----------
    mesh : skfem.MeshTri
        A ``MeshTri1`` (or ``MeshTri2``: its vertices are kept), with or without named
        subdomains and boundaries.
    subdomains : mapping of str to int, optional
        Region numbers of named subdomains, ``{name: region}``; names left out must be
        ``"region<r>"``.
    boundaries : mapping of str to int, optional
        Region numbers of named boundaries, likewise.
    default_region : int, default 1
        The region of cells in no named subdomain.

    Returns
    -------
    dict
        The keyword arguments of :class:`~delmesh.Grid`:
        points (n, 2) float64 from ``mesh.p``; cells (m, 3) int64, counterclockwise;
        cell_regions (m,) int64; bfaces (k, 2) int64, each with its inside cell on the
        left, grouped by boundary in the order of ``mesh.boundaries``; bface_regions (k,)
        int64. No point markers or attributes.

    Raises
    ------
    InvalidInputError
        Not a triangle mesh, a name without a region number, a cell in two subdomains
        of different regions, indices out of range, and what :class:`~delmesh.Grid`
        rejects (non-finite coordinates, cells that refer to points that do not exist),
        with the Grid's messages.
    ImportError
        scikit-fem is not installed.
    """
    skfem = _skfem()
    if not isinstance(mesh, skfem.MeshTri1):
        raise InvalidInputError(f"from_skfem: expected a scikit-fem triangle mesh (MeshTri), got {type(mesh).__name__}")
    t = np.asarray(mesh.t)
    doflocs = np.asarray(mesh.doflocs, dtype=np.float64)
    if t.ndim != 2 or t.shape[0] != 3 or doflocs.ndim != 2 or doflocs.shape[0] != 2:
        raise InvalidInputError(f"from_skfem: t of shape {t.shape} and p of shape {doflocs.shape}, "
                                "expected (3, m) and (2, n)")
    points = inputs.coordinates(doflocs.T if mesh.elem is skfem.ElementTriP1 else doflocs[:, :mesh.nvertices].T,
                                "Grid.points", "point")
    m = t.shape[1]
    # (the Grid's own rules, checked here already: the orientation below needs them)
    cells = inputs.index_rows(np.ascontiguousarray(t.T), "Grid.cells", 3, len(points), "cell").copy()
    a, b, c = points[cells[:, 0]], points[cells[:, 1]], points[cells[:, 2]]
    cw = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) < 0
    cells[cw] = cells[cw][:, [0, 2, 1]]

    cell_regions = np.full(m, inputs.integer(default_region, "from_skfem: default_region"), dtype=np.int64)
    assigned = np.full(m, False)
    for name, elements in (mesh.subdomains or {}).items():
        r = _number(name, subdomains or {}, "subdomain", "subdomains")
        idx = _indices(elements, m, f"subdomain {name!r}", "element")
        clash = assigned[idx] & (cell_regions[idx] != r)
        if clash.any():
            e = int(idx[np.nonzero(clash)[0][0]])
            raise InvalidInputError(f"from_skfem: element {e} is in subdomain {name!r} (region {r}) and in "
                                    f"another subdomain of region {int(cell_regions[e])}")
        cell_regions[idx] = r
        assigned[idx] = True

    facets = np.asarray(mesh.facets, dtype=np.int64)
    f2t = np.asarray(mesh.f2t, dtype=np.int64)
    nf = facets.shape[1]
    pieces, oris, regions = [], [], []
    if mesh.boundaries is None:
        found = np.nonzero(f2t[1] == -1)[0]
        pieces.append(found)
        oris.append(np.zeros(len(found), dtype=np.int64))
        regions.append(np.ones(len(found), dtype=np.int64))
    else:
        for name, facet_set in mesh.boundaries.items():
            r = _number(name, boundaries or {}, "boundary", "boundaries")
            idx = _indices(facet_set, nf, f"boundary {name!r}", "facet")
            ori = getattr(facet_set, "ori", None)
            ori = np.zeros(len(idx), dtype=np.int64) if ori is None else np.asarray(ori, dtype=np.int64).reshape(-1)
            if len(ori) != len(idx) or (len(ori) and not np.isin(ori, (0, 1)).all()):
                raise InvalidInputError(f"from_skfem: boundary {name!r}: its orientation must be 0 or 1 per facet")
            pieces.append(idx)
            oris.append(ori)
            regions.append(np.full(len(idx), r, dtype=np.int64))
    which = np.concatenate(pieces) if pieces else np.zeros(0, dtype=np.int64)
    ori = np.concatenate(oris) if oris else np.zeros(0, dtype=np.int64)
    bface_regions = np.concatenate(regions) if regions else np.zeros(0, dtype=np.int64)
    inside = f2t[ori, which] if len(which) else np.zeros(0, dtype=np.int64)
    inside = np.where(inside >= 0, inside, f2t[0, which] if len(which) else inside)
    bfaces = facets[:, which].T.copy()
    if len(bfaces):
        own = cells[inside]
        x, y = bfaces[:, :1], bfaces[:, 1:]
        # (x, y) runs counterclockwise in its own cell when y follows x in the cell's cycle
        follows = ((own == x) & (np.roll(own, -1, axis=1) == y)).any(axis=1)
        bfaces[~follows] = bfaces[~follows][:, ::-1]
    return dict(points=points, cells=cells, bfaces=bfaces, cell_regions=cell_regions, bface_regions=bface_regions)
