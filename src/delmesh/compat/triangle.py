"""Drop-in replacement for the PyPI ``triangle`` package (version 20250106), point sets.

``import delmesh.compat.triangle as triangle`` and keep your code: the functions take
and return the same dict keys, shapes, dtypes (int32 indices, (n, 1) marker columns)
and 0-based indices. Differences, all on purpose: index arrays may be int32 or int64;
duplicate vertices are merged with a warning instead of crashing the interpreter; bad
input raises a delmesh error (a ValueError) instead of crashing or hanging.

Besides the meshing functions it has PyPI triangle's whole public surface: the loaders
``load``, ``loads`` and ``get_data`` (delmesh's own samples, and Triangle's samples read
as text from an installed PyPI ``triangle``, whose extension is never imported), and the
drawing functions ``plot``, ``compare``, ``comparev`` (in :mod:`delmesh.compat._drawing`)
and ``show_data`` (here; matplotlib is imported only when one of them is called).

The loaders read a ``.poly`` region line with one value after ``x y`` as PyPI triangle
reads it: an area bound, with attribute 0 (Triangle's program takes the value as both).
A region line with two values keeps both, ``[x, y, attribute, area]`` (PyPI triangle's
loader keeps only the first, as the area). A ``.edge`` file with rays (a Voronoi
diagram's ``.v.edge``) gives ``edges`` (the finite ones), ``ray_origins`` and
``ray_directions``, as in PyPI triangle.
"""
from __future__ import annotations

import importlib.metadata
import importlib.resources
import os
import warnings
from typing import Any

import numpy as np

from .. import inputs, mesher
from ..errors import CompatibilityWarning, EmptyDomainError, OutsideDomainError, TriangleFileError
from ..grid import edge_table
from ..io import triangle_files as tf
from ..triangulation import triangulate_points
from ..voronoi_diagram import voronoi_of_triangulation
from ._drawing import compare, comparev, plot

__all__ = ["triangulate", "delaunay", "convex_hull", "voronoi", "load", "loads", "get_data",
           "plot", "compare", "comparev", "show_data"]


def _i32(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.int32)


def triangulate(tri: dict[str, Any], opts: str = "") -> dict[str, np.ndarray]:
    """Triangulate a dict of PyPI triangle's keys with Triangle's switches.

    Parameters
    ----------
    tri : dict
        ``vertices`` (n, 2), optional ``vertex_markers``, ``vertex_attributes``; with
        ``p`` also ``segments``, ``segment_markers``, ``holes``, ``regions``; with ``r``
        ``triangles`` (and ``triangle_attributes``, ``triangle_max_area``).
    opts : str, default ""
        Triangle's switches, e.g. ``"pq30a0.01"``.

    Returns
    -------
    dict
        PyPI triangle's keys: vertices, vertex_markers, triangles, and with the switches
        neighbors (n), edges and edge_markers (e), segments and segment_markers (c),
        vertex_attributes if given. With p, also holes and regions (as given) and, with
        A and regions, triangle_attributes; with r, the input's triangle_attributes,
        each new triangle taking those of the input triangle it lies in (as Triangle;
        -A is ignored with -r). As in PyPI triangle, N leaves out the vertex keys, E
        the triangles, P the .poly keys. Index arrays are int32, markers (n, 1).

    Raises
    ------
    InvalidInputError
        Bad input (a ``ValueError`` subclass), the message naming the table and row.
    OptionsError
        Unknown or impossible switches.

    Warns
    -----
    EmptyMeshWarning
        Carving left no triangle; the result then has no triangle keys.

    Examples
    --------
    >>> import delmesh.compat.triangle as tr
    >>> square = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]],
    ...           "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    >>> t = tr.triangulate(square, "pq30a0.1")
    >>> sorted(t)
    ['segment_markers', 'segments', 'triangles', 'vertex_markers', 'vertices']
    >>> t["triangles"].shape, t["triangles"].dtype.name, t["vertex_markers"].shape
    ((16, 3), 'int32', (13, 1))
    """
    options = mesher.make_options(opts)
    if isinstance(tri, dict) and tri.get("segment_markers") is not None and tri.get("segments") is None:
        # PyPI triangle ignores markers of segments that are not there: so does the drop-in,
        # saying so (the native API refuses them)
        warnings.warn("segment_markers without segments: ignored, as PyPI triangle ignores them",
                      CompatibilityWarning, stacklevel=2)
        tri = {key: value for key, value in tri.items() if key != "segment_markers"}
    carried = None
    if options.refine:
        tri, options, carried = _carry_triangle_attributes(tri, options)
    # PyPI triangle runs in memory: the switches that suppress an output file leave the
    # matching keys out of the result, as PyPI triangle does: N the vertex keys, E the
    # triangle keys, P the .poly keys (segments, holes, regions).
    # (fresh arrays, handed out as they are; where it can, the kernel writes them in PyPI
    # triangle's int32 layout, saving an astype call per array. Not for -o2 and -e, which
    # work on the Grid's layout below.)
    fast = options.order == 1 and not options.edges
    given = tri  # (the output repeats the holes and regions as given)
    while True:
        try:
            mesh, _ = mesher.mesh(tri, options, with_report=False, triangle_layout=fast)
            break
        except OutsideDomainError as exc:
            # PyPI triangle ignores a hole or region point outside the domain: so does the
            # drop-in, saying so (the native API raises)
            warnings.warn(f"{exc}: ignored, as PyPI triangle ignores it", CompatibilityWarning, stacklevel=2)
            tri = _without_row(tri, exc.kind + "s", exc.index)
        except EmptyDomainError as exc:
            warnings.warn(f"the result has no triangles: {exc}", EmptyMeshWarning, stacklevel=2)
            return _without_triangles(given, options)
    tri = given
    points, cells = mesh.points, mesh.cells
    # int32 cells: the arrays are in that layout (see mesher.mesh; mesher._finish keeps
    # -j's renumbering in the cells' dtype for this)
    laid_out = cells.dtype == np.int32
    point_markers, point_attributes = mesh.point_markers, mesh.point_attributes
    if options.order == 2:  # six-node triangles; neighbours, edges, segments keep the corners
        points, cells, point_markers, point_attributes = mesher.second_order_mesh(mesh)
    out: dict[str, np.ndarray] = {}
    if not options.no_node_output:
        out["vertices"] = points
        if point_attributes.shape[1]:
            out["vertex_attributes"] = point_attributes
        if not options.no_boundary_markers:
            out["vertex_markers"] = _col32(point_markers)
    regions = _rows(tri.get("regions"))
    if not options.no_ele_output:
        out["triangles"] = _i32(cells)
        if options.refine:
            # -r: the input triangles' attributes, passed on to the triangles made from
            # them (Triangle ignores -A with -r)
            if carried is not None and mesh.cell_attributes is not None:
                out["triangle_attributes"] = carried[np.round(mesh.cell_attributes[:, 0]).astype(np.intp)]
        # Triangle adds the regional attribute (-A) only to a PSLG with regions.
        elif options.regional_attributes and options.pslg and len(regions) and mesh.cell_attributes is not None:
            out["triangle_attributes"] = mesh.cell_attributes
    if options.neighbors:
        out["neighbors"] = _i32(mesh.neighbors)
    if (options.convex_hull or options.pslg) and not options.no_poly_output:
        # Triangle lists hull segments with the domain on their right.
        out["segments"] = mesh.bfaces if laid_out else mesh.bfaces[:, ::-1].astype(np.int32)
        if not options.no_boundary_markers:
            out["segment_markers"] = _col32(mesh.bface_regions)
        if options.pslg:
            holes = _rows(tri.get("holes"))
            if len(holes):
                out["holes"] = holes
            if len(regions):
                out["regions"] = regions
    if options.edges:
        edges, edge_markers = edge_table(mesh.cells, mesh.neighbors, mesh.bfaces, mesh.bface_regions,
                                         len(mesh.points))
        out["edges"] = edges.astype(np.int32)
        if not options.no_boundary_markers:
            out["edge_markers"] = _col32(edge_markers)
    return out


def _without_row(tri: dict[str, Any], key: str, row: int) -> dict[str, Any]:
    """A copy of the input dict whose table ``key`` (holes, regions) lacks ``row``."""
    table = np.asarray(tri[key], dtype=np.float64)
    return {**tri, key: np.delete(table.reshape(len(table), -1), row, axis=0)}


def _carry_triangle_attributes(tri: dict[str, Any], options) -> tuple[dict[str, Any], Any, np.ndarray | None]:
    """For -r: the input dict and options that make the mesher carry the input triangles'
    attributes (all their columns) through refinement, and the table to map them back.

    The mesher carries one value per triangle (and keeps the edges between triangles of
    different values, so that every new triangle lies in one old value's area): each
    distinct row of attributes goes through as its row number in ``carried``. Attributes
    that are not a finite numeric table with a row per triangle go to the mesher as they
    are, which reports them. Returns (tri, options, carried), carried None if there is
    nothing to carry.
    """
    value, triangles = tri.get("triangle_attributes"), tri.get("triangles")
    if value is None or triangles is None:
        return tri, options, None
    attrs = np.asarray(value)
    if attrs.ndim == 1:
        attrs = attrs.reshape(-1, 1)
    if (attrs.ndim != 2 or attrs.shape[1] == 0 or attrs.dtype.kind not in "iuf"
            or len(attrs) != len(np.asarray(triangles)) or not np.isfinite(attrs).all()):
        return tri, options, None
    carried, numbers = np.unique(attrs.astype(np.float64), axis=0, return_inverse=True)
    tri = dict(tri, triangle_attributes=numbers.reshape(-1, 1).astype(np.float64))
    return tri, options.replace(regional_attributes=True), carried


class EmptyMeshWarning(UserWarning):
    """triangulate's result has no triangles (carving removed them all), as PyPI
    triangle returns it; delmesh's own API raises EmptyDomainError instead."""


def _without_triangles(tri: dict[str, Any], options) -> dict[str, np.ndarray]:
    """What PyPI triangle returns when carving leaves no triangle: the input vertices
    (and attributes), their markers, and with -p the holes and regions as given. A vertex
    marker of 0 takes the marker of the first segment with a nonzero marker that ends
    there (segments without markers have marker 1), as in a mesh that has triangles."""
    pslg = inputs.read(tri)
    out: dict[str, np.ndarray] = {}
    # (with -j there are none: no vertex is used by a triangle)
    if not options.no_node_output and not options.jettison_unused:
        out["vertices"] = pslg.points.copy()
        if pslg.point_attributes.shape[1]:
            out["vertex_attributes"] = pslg.point_attributes.copy()
        if not options.no_boundary_markers:
            markers = np.array(pslg.point_markers, dtype=np.int64)
            for (a, b), marker in zip(pslg.segments.tolist(), pslg.segment_markers.tolist()):
                for v in (a, b):
                    if markers[v] == 0:
                        markers[v] = marker
            out["vertex_markers"] = _col32(markers)
    if options.pslg and not options.no_poly_output:
        for key in ("holes", "regions"):
            rows = _rows(tri.get(key))
            if len(rows):
                out[key] = rows
    return out


def _col32(a: np.ndarray) -> np.ndarray:
    """An (n,) int64 or int32 column as PyPI triangle's (n, 1) int32 (a new array, or a
    view of the int32 one)."""
    return _i32(a).reshape(-1, 1)


_NO_ROWS = np.zeros((0, 0))
_NO_ROWS.setflags(write=False)


def _rows(value) -> np.ndarray:
    """An optional input table (holes, regions) as a float64 2-d array; (0, 0) if absent
    or empty."""
    if value is None:
        return _NO_ROWS  # (shared and read-only: only its length is read)
    arr = np.array(value, dtype=np.float64)
    if not arr.size:
        return np.zeros((0, 0))
    return arr if arr.ndim == 2 else arr.reshape(len(arr), -1)


def delaunay(pts) -> np.ndarray:
    """Delaunay triangulation of (n, 2) points: (m, 3) int32 vertex indices, CCW."""
    return _i32(triangulate_points(pts).triangles)


def convex_hull(pts) -> np.ndarray:
    """Convex hull of (n, 2) points as (h, 2) int32 segments, domain to their right (as Triangle)."""
    hull = triangulate_points(pts).hull
    return _i32(np.column_stack([np.roll(hull, -1), hull]))


def voronoi(pts) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Voronoi diagram of (n, 2) points: (vertices (m, 2) float64, finite edges (k, 2)
    int32, ray origins (r,) int32, ray directions (r, 2) float64)."""
    tri = triangulate_points(pts)
    vor = voronoi_of_triangulation(tri.points, tri.triangles, tri.neighbors)
    return vor.vertices, _i32(vor.finite_edges), _i32(vor.ray_origins), np.array(vor.rays)


def _content_lines(text: str) -> list[list[str]]:
    """The whitespace-separated fields of each line of a Triangle file that has any,
    comments (from ``#``) left out."""
    fields = (line.split("#", 1)[0].split() for line in text.splitlines())
    return [f for f in fields if f]


def _regions_as_pypi(text: str, regions: np.ndarray) -> np.ndarray:
    """PyPI triangle's reading of the regions of a parsed .poly: a region line with one
    value after ``x y`` has that value as its area bound and attribute 0 (delmesh's
    parser, like Triangle, takes it as both). The regions section ends the file (the
    parser checks that), so its lines are the file's last ``len(regions)`` lines."""
    if not len(regions):
        return regions
    rows = _content_lines(text)[-len(regions):]
    single = np.array([len(fields) == 4 for fields in rows])
    if single.any():
        regions = regions.copy()
        regions[single, 2] = 0.0
    return regions


def _has_rays(text: str) -> bool:
    """An .edge text with rays (lines ``<edge #> <endpoint> -1 <dx> <dy>``): a Voronoi
    diagram's .v.edge file (an ordinary .edge line has at most 4 numbers)."""
    return any(len(fields) == 5 for fields in _content_lines(text))


def _parse(texts: dict[str, tuple[str, str]]) -> dict[str, np.ndarray]:
    """Parse {extension: (text, name for error messages)} into PyPI triangle's dict."""
    def get(ext):
        return texts.get(ext, (None, None))

    text, name = get("node")
    nd = tf.parse_node(text, name) if text is not None else None
    text, name = get("poly")
    pl = tf.parse_poly(text, name, nodes=nd) if text is not None else None
    if pl is not None:
        pl.regions = _regions_as_pypi(text, pl.regions)
    base = nd.first_index if nd is not None else (pl.first_index if pl is not None else None)
    # Vertex references in .ele and .edge must name one of the vertices read (if any).
    if nd is not None:
        count = len(nd.points)
    elif pl is not None and len(pl.points):
        count = len(pl.points)
    else:
        count = None
    parsed = {"node": nd, "poly": pl}
    text, name = get("ele")
    parsed["ele"] = tf.parse_ele(text, name, first_index=base, num_points=count) if text is not None else None
    text, name = get("area")
    parsed["area"] = tf.parse_area(text, name) if text is not None else None
    text, name = get("edge")
    parsed["edge"] = parsed["voronoi"] = None
    if text is not None and _has_rays(text):
        node_text, node_name = get("node")
        if node_text is None:
            raise TriangleFileError("an .edge file with rays (a Voronoi diagram's .v.edge) needs "
                                    "its .v.node file as node", path=name)
        parsed["voronoi"] = tf.parse_voronoi(node_text, text, node_name, name)
    elif text is not None:
        parsed["edge"] = tf.parse_edge(text, name, first_index=base, num_points=count)
    text, name = get("neigh")
    parsed["neigh"] = tf.parse_neigh(text, name, first_index=base) if text is not None else None
    return tf.as_dict(**parsed)


def loads(node: str | None = None, ele: str | None = None, poly: str | None = None,
          area: str | None = None, edge: str | None = None, neigh: str | None = None) -> dict[str, np.ndarray]:
    """The dict for Triangle files given as strings, as PyPI triangle's ``loads``.

    Parameters
    ----------
    node, ele, poly, area, edge, neigh : str, optional
        The texts of a ``.node``, ``.ele``, ``.poly``, ``.area``, ``.edge`` and
        ``.neigh`` file (any of them). An ``edge`` text with rays (a Voronoi diagram's
        ``.v.edge``) needs the ``.v.node`` text as ``node``.

    Returns
    -------
    dict of str to numpy.ndarray
        PyPI triangle's keys (``vertices``, ``vertex_markers``, ``segments``,
        ``holes``, ``regions``, ``triangles``, ``triangle_max_area``, ``edges``,
        ``neighbors``, ...; ``ray_origins`` and ``ray_directions`` for a Voronoi
        diagram), indices 0-based int32, markers (n, 1) int32. A region line with one
        value after ``x y`` gives ``[x, y, 0, value]``, as PyPI triangle reads it.

    Raises
    ------
    delmesh.errors.TriangleFileError
        A malformed text; the message names the file kind and the line.
    """
    given = dict(node=node, ele=ele, poly=poly, area=area, edge=edge, neigh=neigh)
    return _parse({ext: (text, f"<{ext} string>") for ext, text in given.items() if text is not None})


def load(directory: str | os.PathLike, name: str) -> dict[str, np.ndarray]:
    """The dict for the Triangle files ``directory/name.{node,ele,poly,area,edge,neigh}``.

    Parameters
    ----------
    directory : str or os.PathLike
        The folder of the files.
    name : str
        Their common name, e.g. ``"box.1"`` for ``box.1.node``, ``box.1.ele``, ...
        (``"dots.1.v"`` for a Voronoi diagram's ``.v.node`` and ``.v.edge``).

    Returns
    -------
    dict of str to numpy.ndarray
        The files that exist, read as by :func:`loads`.

    Raises
    ------
    FileNotFoundError
        None of the files exists.
    delmesh.errors.TriangleFileError
        A malformed file.
    """
    texts = {}
    for ext in ("node", "ele", "poly", "area", "edge", "neigh"):
        path = os.path.join(os.fspath(directory), f"{name}.{ext}")
        if os.path.exists(path):
            with open(path, encoding="utf-8") as handle:
                texts[ext] = (handle.read(), path)
    if not texts:
        raise FileNotFoundError(f"no Triangle files {name}.* in {directory}")
    return _parse(texts)


_FILE_KINDS = ("node", "ele", "poly", "area", "edge", "neigh")


def _own_samples_folder():
    """The folder of delmesh's own samples (a Traversable: a directory when installed)."""
    return importlib.resources.files(__package__).joinpath("data")


def _triangle_samples_folder() -> tuple[importlib.metadata.Distribution | None, str]:
    """The installed PyPI ``triangle`` distribution (None if there is none) and where its
    samples folder is (for messages). Found through the distribution's metadata: nothing
    of the package is imported."""
    try:
        dist = importlib.metadata.distribution("triangle")
    except importlib.metadata.PackageNotFoundError:
        return None, "PyPI triangle's data folder (PyPI triangle is not installed)"
    return dist, f"PyPI triangle's data folder {dist.locate_file('triangle/data')}"


def _triangle_sample_texts(dist: importlib.metadata.Distribution, name: str) -> dict[str, tuple[str, str]]:
    """{kind: (text, path)} for the files ``triangle/data/<name>.<kind>`` of ``dist``."""
    wanted = {f"triangle/data/{name}.{kind}": kind for kind in _FILE_KINDS}
    listed = dist.files
    if listed is not None:
        recorded = {p.as_posix() for p in listed}
        present = [rel for rel in wanted if rel in recorded]
    else:  # no RECORD: look in the folder itself
        present = [rel for rel in wanted if os.path.isfile(dist.locate_file(rel))]
    texts = {}
    for rel in present:
        path = os.fspath(dist.locate_file(rel))
        with open(path, encoding="utf-8") as handle:
            texts[wanted[rel]] = (handle.read(), path)
    return texts


def _sample_names(folder) -> list[str]:
    """The names of the samples in a samples folder (the files' names less the kind)."""
    try:
        entries = [entry.name for entry in folder.iterdir()]
    except (FileNotFoundError, NotADirectoryError):
        return []
    return sorted({n.rsplit(".", 1)[0] for n in entries if n.rsplit(".", 1)[-1] in _FILE_KINDS})


def get_data(name: str) -> dict[str, np.ndarray]:
    """Load a sample PSLG, point set, mesh or Voronoi diagram by name.

    delmesh's own samples come first (``square_hole``: a square with a square hole;
    ``ring_regions``: a ring in two regions with area bounds and vertex attributes;
    ``sunflower``: 40 points with attributes). Any other name is looked up among
    Triangle's samples in the data folder of an installed PyPI ``triangle``
    (``A``, ``box``, ``dots``, ``face``, ``la``, ``spiral``, ``dots.1.v``, ...), found
    through its distribution metadata and read as text, without importing it.

    Parameters
    ----------
    name : str
        The sample's name: its files' names without the kind, e.g. ``"A"`` for
        ``A.poly``, ``"box.1"`` for ``box.1.node``, ``box.1.ele`` and ``box.1.poly``.

    Returns
    -------
    dict of str to numpy.ndarray
        The sample as :func:`load` reads it (PyPI triangle's keys and dtypes:
        ``vertices``, ``segments``, ``holes``, ``regions``, ``triangles``, ...). For
        Triangle's samples the dict equals what PyPI ``triangle.get_data`` returns.

    Raises
    ------
    FileNotFoundError
        No sample has that name; the message says which folders were searched.
    delmesh.errors.TriangleFileError
        A sample's file is malformed.

    Examples
    --------
    >>> import delmesh.compat.triangle as tr
    >>> square = tr.get_data("square_hole")
    >>> sorted(square)
    ['holes', 'segment_markers', 'segments', 'vertex_markers', 'vertices']
    >>> mesh = tr.triangulate(square, "pq")
    """
    if not isinstance(name, str) or not name or "/" in name or os.sep in name:
        raise FileNotFoundError(f"get_data: a sample name is a file name without its kind "
                                f"(such as 'A' or 'box.1'), got {name!r}")
    own = _own_samples_folder()
    texts = {}
    for kind in _FILE_KINDS:
        entry = own.joinpath(f"{name}.{kind}")
        if entry.is_file():
            texts[kind] = (entry.read_text(encoding="utf-8"), str(entry))
    if texts:
        return _parse(texts)
    dist, where = _triangle_samples_folder()
    if dist is not None:
        texts = _triangle_sample_texts(dist, name)
        if texts:
            return _parse(texts)
    raise FileNotFoundError(
        f"get_data: no sample named {name!r}: looked for {name}.{{{','.join(_FILE_KINDS)}}} in "
        f"delmesh's samples folder {own} (samples: {', '.join(_sample_names(own)) or 'none'}) "
        f"and in {where}")


def show_data(name: str) -> None:
    """Draw the sample ``name`` (see :func:`get_data`) in a new figure and show it.

    Parameters
    ----------
    name : str
        A sample's name, as for :func:`get_data`.

    Returns
    -------
    None
        ``matplotlib.pyplot.show()`` has been called on a new figure with one axes.

    Raises
    ------
    FileNotFoundError
        No sample has that name.
    """
    import matplotlib.pyplot as plt  # (matplotlib: an optional package)

    data = get_data(name)
    fig = plt.figure()
    plot(fig.add_subplot(), **data)
    plt.show()
