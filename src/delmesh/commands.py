"""The work of each ``delmesh`` command once cli.py has parsed its arguments.

Each job raises on failure (DelmeshError, OSError, ImportError for a missing extra,
KeyboardInterrupt) and cli.py turns that into a message and an exit status; output
files are written atomically, all or nothing. Kept apart from cli.py so that -h, --help
and usage errors are answered without importing numpy and the mesher.
"""
from __future__ import annotations

import contextlib
import logging
import os
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Iterator, Sequence

import numpy as np

import delmesh

from . import inputs, mesher
from .checks import format_summary
from .compat import triangle as compat
from .errors import InvalidInputError, OptionsError, TriangleFileError
from .grid import Grid
from .io import triangle_files as tf
from .kernels import _engine
from .mesher import MeshArrays, second_order_mesh
from .options import Options
from .plotting import _matplotlib
from .plotting import plot as draw
from .quality import quality_statistics
from .voronoi_cells import restricted_voronoi
from .voronoi_diagram import voronoi as compute_voronoi


class _Input:
    """The input file a command line names, resolved as Triangle does, and peeked at.

    ``x.node`` and ``x.poly`` name themselves; a bare ``x`` means ``x.poly`` with -p and
    ``x.node`` without (io.triangle_files.resolve_input). Peeking reads
    the first lines only: whether a .poly holds its own vertices, and the number of the
    first vertex (0 or 1), which Triangle uses to number its output.
    """

    def __init__(self, source: str, options: Options):

        self.source = source
        self.path = tf.resolve_input(source, options.pslg)
        self.is_poly = self.path.endswith(".poly")
        rows = _first_rows(self.path, 2)
        self.poly_has_vertices = bool(self.is_poly and rows and _int(rows[0][0]) not in (0, None))
        self.node_path = self.path
        if self.is_poly and not self.poly_has_vertices:
            self.node_path = os.path.splitext(self.path)[0] + ".node"
            rows = _first_rows(self.node_path, 2)
        self.first_index = 0 if len(rows) > 1 and _int(rows[1][0]) == 0 else 1

    @property
    def files(self) -> list[str]:
        """Every file the input consists of."""
        return sorted({self.path, self.node_path})


def _int(token: str) -> int | None:
    try:
        return int(token)
    except ValueError:
        return None


def _first_rows(path: str, count: int) -> list[list[str]]:
    """The first ``count`` data rows (tokens, comments removed) of a text file; [] if unreadable."""
    rows: list[list[str]] = []
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            for line in handle:
                tokens = line.split("#", 1)[0].split()
                if tokens:
                    rows.append(tokens)
                    if len(rows) == count:
                        break
    except (OSError, ValueError):
        return []
    return rows


def _writes_node(options: Options, source: _Input | None = None) -> bool:
    # Triangle's -I also turns off the .node output, so that the input (which now has the
    # output's name) is never overwritten -- unless the input is a .poly file with its own
    # vertices, which then are written to a .node file.
    if options.no_node_output:
        return False
    return not options.no_iteration_numbers or (source is not None and source.poly_has_vertices)


def _writes_poly(options: Options) -> bool:
    # -I turns off the .poly output too.
    return (options.pslg or options.convex_hull) and not options.no_poly_output and not options.no_iteration_numbers


def planned_outputs(stem: str, options: Options, source: _Input | None = None) -> list[str]:
    """Paths of every file the switches ask for, in the order ``output_files`` writes them."""
    paths = []
    if _writes_node(options, source):
        paths.append(stem + ".node")
    if not options.no_ele_output:
        paths.append(stem + ".ele")
    if _writes_poly(options):
        paths.append(stem + ".poly")
    if options.edges:
        paths.append(stem + ".edge")
    if options.neighbors:
        paths.append(stem + ".neigh")
    if options.geomview:
        paths.append(stem + ".off")
    if options.voronoi:
        paths += [stem + ".v.node", stem + ".v.edge"]
    return paths


def check_outputs(source: _Input, outputs: Sequence[str]) -> None:
    """Raise OptionsError, before anything is written, if an output path is one of the
    input files or a directory."""
    for path in outputs:
        if os.path.isdir(path):
            raise OptionsError(f"cannot write the output file {path}: it is a directory")
        for candidate in source.files:
            if os.path.isfile(candidate) and os.path.exists(path) and os.path.samefile(candidate, path):
                raise OptionsError(f"refusing to overwrite the input file {candidate} with an output file")


_PROGRESS_SHOWN = [False]


def _show_progress(steiner: int, seconds: float) -> None:
    """Refinement progress on stderr, once it has run for more than two seconds."""
    if seconds > 2.0:
        sys.stderr.write(f"\rdelmesh: refining... {steiner} Steiner points, {seconds:.0f} s (Ctrl-C stops)")
        sys.stderr.flush()
        _PROGRESS_SHOWN[0] = True


def _no_progress(steiner: int, seconds: float) -> None:
    """Progress callback that shows nothing (-Q, or stderr not a terminal)."""


def _end_progress() -> None:
    if _PROGRESS_SHOWN[0]:
        sys.stderr.write("\n")
        _PROGRESS_SHOWN[0] = False


def output_files(stem: str, grid, options: Options, command: str, first_index: int = 1,
                 source: _Input | None = None, holes=None, regions=None) -> list[tuple[str, str]]:
    """(path, text) of every file the switches ask for, in Triangle's formats.

    Items are numbered from 0 with -z, else from ``first_index`` (as Triangle does, the
    base of the input file)."""
    base = 0 if options.zero_based else first_index
    points, cells = grid.points, grid.cells
    point_markers, point_attributes = grid.point_markers, grid.point_attributes
    if options.order == 2:  # -o2: six-node triangles; .edge/.neigh/.poly keep the corners
        six = grid.second_order
        if six is None:  # a Grid not made by mesher.run with o2
            six = second_order_mesh(MeshArrays(grid.points, grid.cells, grid.neighbors, grid.bfaces,
                                               grid.bface_regions, grid.point_markers, grid.point_attributes,
                                               None, None))
        points, cells, point_markers, point_attributes = six
    markers = None if options.no_boundary_markers else point_markers
    files = []
    if _writes_node(options, source):
        files.append((stem + ".node", tf.format_node(points, point_attributes, markers, base, command=command)))
    if not options.no_ele_output:
        files.append((stem + ".ele", tf.format_ele(cells, grid.cell_attributes, base, command=command)))
    if _writes_poly(options):
        seg_markers = None if options.no_boundary_markers else grid.bface_regions
        # Grid.bfaces run counterclockwise around the domain; Triangle writes the hull
        # segments of -c the other way round, with the domain on their right. Reversed
        # here exactly as the segments of delmesh.compat.triangle are.
        segments = grid.bfaces[:, ::-1]
        # As Triangle, the output .poly repeats the input's holes and regions (-p).
        files.append((stem + ".poly", tf.format_poly(segments, seg_markers, holes, regions if regions is not None and len(regions) else None,
                                                     first_index=base, command=command)))
    if options.edges:
        edge_markers = None if options.no_boundary_markers else grid.edge_markers
        files.append((stem + ".edge", tf.format_edge(grid.edges, edge_markers, base, command=command)))
    if options.neighbors:
        files.append((stem + ".neigh", tf.format_neigh(grid.neighbors, base, command=command)))
    if options.geomview:
        files.append((stem + ".off", tf.format_off(grid.points, grid.cells)))
    if options.voronoi:
        vor = compute_voronoi(grid)
        bad = ~np.isfinite(vor.vertices).all(axis=1)
        if bad.any():
            raise InvalidInputError(
                f"-v: {int(bad.sum())} Voronoi vertices (circumcentres of triangles, the first of "
                f"triangle {int(np.flatnonzero(bad)[0]) + base}) could not be computed in floating "
                "point; the coordinates are too large or too small: rescale them, or drop -v"
            )
        node_text, edge_text = tf.format_voronoi(vor.vertices, vor.edges, vor.ray_directions, base, command=command)
        files.append((stem + ".v.node", node_text))
        files.append((stem + ".v.edge", edge_text))
    return files


@contextlib.contextmanager
def _log_on_stderr(enabled: bool) -> Iterator[None]:
    """Print the "delmesh" logger's records (the note that kernels are being compiled)
    on stderr while the block runs."""
    if not enabled:
        yield
        return
    logger = logging.getLogger("delmesh")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("delmesh: %(message)s"))
    level = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


def _compile_jobs() -> list[tuple[str, Callable[[], object]]]:
    """Small runs that together call every kernel in the signatures the API, the CLI and
    the compat layer use (numba compiles each on first call and caches it)."""
    fvm = delmesh.fvm  # (the package's lazy attribute: scipy only for --compile)

    points = np.random.default_rng(0).random((40, 2))
    square = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], float),
              "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]]), "regions": np.array([[0.2, 0.2, 1, 0.01]])}
    geometry = delmesh.Geometry()
    geometry.add_rectangle(0, 0, 1, 1)

    def finite_volumes():
        grid = delmesh.triangulate(geometry, "pq30a0.01D")
        return fvm.solve(grid, delta=1.0, f=1.0, bc={1: fvm.Dirichlet(0.0)}, default_bc=fvm.Neumann(0.0))

    return [
        ("Delaunay triangulations, convex hulls, Voronoi diagrams",
         lambda: (delmesh.delaunay(points), delmesh.convex_hull(points), delmesh.voronoi(points))),
        ("constrained Delaunay triangulations (-p)", lambda: delmesh.triangulate(square, "pAen")),
        ("quality meshes (-pq -a -A)", lambda: delmesh.triangulate(square, "pq30a0.01Aenv")),
        ("quality meshes of point sets (-q)", lambda: delmesh.triangulate(points, "q30")),
        ("the PyPI triangle drop-in", lambda: (compat.triangulate(square, "pq30a0.01"), compat.triangulate(square, "p"),
                                               compat.delaunay(points))),
        ("finite volumes", finite_volumes),
        ("restricted Voronoi cells", lambda: delmesh.restricted_voronoi(delmesh.triangulate(geometry, "pq30a0.01D"))),
        ("mesh improvement", lambda: delmesh.improve(delmesh.triangulate(geometry, "pq30a0.01"), iterations=2)),
    ]


def _show_grid(stem: str):
    """The Grid of stem.node + stem.ele (+ stem.poly), and the base of their numbering."""
    for ext in (".node", ".ele"):
        if not os.path.isfile(stem + ext):
            raise OptionsError(f"cannot read {stem + ext}: no such file (show needs {stem}.node and {stem}.ele)")
    node = tf.read_node(stem + ".node")
    n = len(node.points)
    ele = tf.read_ele(stem + ".ele", first_index=node.first_index, num_points=n)
    cells = np.asarray(ele.triangles)[:, :3]
    attributes = np.asarray(ele.attributes, dtype=np.float64)
    bfaces = bface_regions = None
    poly_path = stem + ".poly"
    if os.path.isfile(poly_path):
        with open(poly_path, "rb") as handle:
            text = handle.read().decode("utf-8", errors="replace")
        poly = tf.parse_poly(text, poly_path, nodes=node)
        if len(poly.points) != n:
            raise TriangleFileError(f"its segments refer to its own {len(poly.points)} vertices, "
                                    f"but {stem}.node has {n}", path=poly_path)
        bfaces = np.asarray(poly.segments, dtype=np.int64)
        if poly.segment_markers is not None:
            bface_regions = np.asarray(poly.segment_markers, dtype=np.int64)
    regions = None
    if attributes.ndim == 2 and attributes.shape[1] and np.isfinite(attributes[:, 0]).all():
        regions = np.round(attributes[:, 0]).astype(np.int64)  # -A: the regional attribute
    grid = Grid(points=node.points, cells=cells, bfaces=bfaces, cell_regions=regions,
                bface_regions=bface_regions, point_markers=node.markers,
                point_attributes=node.attributes, cell_attributes=attributes if attributes.size else None)
    return grid, node.first_index


def mesh(options: Options, source: str, command: str) -> None:
    """``delmesh -switches source``: mesh the input file, write the files the switches
    ask for, print what was made (and -C's checks, -V's statistics)."""
    say = (lambda *a: None) if options.quiet else (lambda *a: print(*a))
    started = time.perf_counter()
    given = _Input(source, options)
    stem = tf.output_stem(given.path, not options.no_iteration_numbers)
    check_outputs(given, planned_outputs(stem, options, given))
    # Always through the callback: refinement then runs in a worker thread, so that
    # Ctrl-C is noticed at once (a numba kernel on the main thread would delay it).
    show = not options.quiet and sys.stderr.isatty()
    with warnings.catch_warnings(record=True) as caught, _log_on_stderr(not options.quiet):
        warnings.simplefilter("always")
        try:
            grid, report = mesher.run(given.path, options, progress=_show_progress if show else _no_progress)
        finally:
            _end_progress()
    for w in caught:
        print(f"delmesh: warning: {w.message}", file=sys.stderr)
    renumbered = grid.n_points != report.counts.get("input vertices", grid.n_points) or options.order == 2
    if renumbered and not _writes_node(options, given) and not options.no_node_output \
            and not (options.no_ele_output and not options.edges and not _writes_poly(options)):
        raise OptionsError(
            "the output's vertex numbers differ from the input's (-j dropped vertices, or "
            "vertices were added), and with -I no .node file is written to match them: drop -I"
        )
    holes = regions = None
    if options.pslg and given.is_poly and _writes_poly(options):
        # the holes and regions, for the output .poly
        pslg_input = inputs.read(tf.read_input(given.path))
        holes, regions = pslg_input.holes, pslg_input.regions
    files_out = output_files(stem, grid, options, command, given.first_index, given, holes, regions)
    if [path for path, _ in files_out] != planned_outputs(stem, options, given):  # pragma: no cover
        raise RuntimeError("internal error: output file list mismatch")
    t_write = time.perf_counter()
    tf._atomic_write(files_out)
    report.timings["writing files"] = time.perf_counter() - t_write
    report.timings.pop("total", None)  # the whole run, writing included, listed last
    report.timings["total"] = time.perf_counter() - started
    say(f"{source}: {grid.n_points} vertices, {grid.n_cells} triangles")
    if report.checks is not None:  # -C
        say("Checks of the final mesh (-C):")
        for line in format_summary(report.checks):
            say(line)
    if options.verbosity:
        say("Statistics:")
        for line in report.lines():
            say(line)
        say(quality_statistics(grid).format())
        say("Wrote: " + ", ".join(path for path, _ in files_out))


def compile_all() -> None:
    """``delmesh --compile``: compile (or load from numba's cache) every kernel now, with
    a line per group on stderr."""
    started = time.perf_counter()
    jobs = _compile_jobs()
    for i, (name, job) in enumerate(jobs, 1):
        sys.stderr.write(f"delmesh: [{i}/{len(jobs)}] {name} ...")
        sys.stderr.flush()
        t0 = time.perf_counter()
        with warnings.catch_warnings(), _engine.using(_engine.COMPILED):  # (small jobs: else interpreted)
            warnings.simplefilter("ignore")
            job()
        sys.stderr.write(f" {time.perf_counter() - t0:.1f} s\n")
    print(f"delmesh: kernels ready in {time.perf_counter() - started:.1f} s", file=sys.stderr)


def show(stem: str, output: str, file_format: str, voronoi: str | bool, point_numbers: bool, cell_numbers: bool,
         dpi: float, title: str | None) -> None:
    """``delmesh show``: draw stem.node/.ele(/.poly) into the picture ``output`` (format
    ``file_format``: png, svg or pdf), written atomically."""
    if os.path.isdir(output):
        raise OptionsError(f"cannot write the picture {output}: it is a directory")
    grid, base = _show_grid(stem)
    _matplotlib()  # the ImportError naming the 'plot' extra
    from matplotlib.figure import Figure  # (an optional extra) no pyplot: no window, no global state

    span = np.ptp(grid.points, axis=0) if grid.n_points else np.ones(2)
    ratio = float(span[1] / span[0]) if span[0] > 0 and span[1] > 0 else 1.0
    fig = Figure(figsize=(8.0, min(max(6.5 * ratio, 2.5), 12.0)))
    ax = fig.add_subplot()
    draw(grid, ax=ax, voronoi=voronoi, point_numbers=point_numbers, cell_numbers=cell_numbers, number_base=base,
         title=os.path.basename(stem) if title is None else title)
    directory = os.path.dirname(os.path.abspath(output))
    handle, tmp = tempfile.mkstemp(prefix=".delmesh-show-", suffix=os.path.splitext(output)[1], dir=directory)
    os.close(handle)
    try:
        fig.savefig(tmp, format=file_format, dpi=dpi, bbox_inches="tight")
        os.replace(tmp, output)  # all or nothing
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    note = ""
    if voronoi == "restricted":
        note = f", {len(restricted_voronoi(grid).improper)} improper Voronoi cells"
    print(f"{stem}: {grid.n_points} vertices, {grid.n_cells} triangles, {len(grid.bfaces)} boundary faces{note} -> {output}")


def improve(stem: str, command: str, method: str, iterations: int, slide: bool, tol: float, quiet: bool,
            verbose: bool) -> None:
    """``delmesh improve``: read stem.node/.ele(/.poly), improve the mesh with
    ``delmesh.improve``, write the next iteration (x.1 -> x.2)."""
    for ext in (".node", ".ele"):
        if not os.path.isfile(stem + ext):
            raise OptionsError(f"cannot read {stem + ext}: no such file (improve needs {stem}.node and {stem}.ele)")
    grid, base = _show_grid(stem)
    holes = regions = None
    has_poly = os.path.isfile(stem + ".poly")
    if has_poly:
        with open(stem + ".poly", "rb") as handle:
            text = handle.read().decode("utf-8", errors="replace")
        poly = tf.parse_poly(text, stem + ".poly", nodes=tf.read_node(stem + ".node"))
        holes = poly.holes if len(poly.holes) else None
        regions = poly.regions if len(poly.regions) else None
    out_stem = tf.output_stem(stem, True)
    with _log_on_stderr(not quiet):
        improved, report = delmesh.improve(grid, method, iterations, slide=slide, tol=tol, return_report=True)
    files = [(out_stem + ".node", tf.format_node(improved.points, improved.point_attributes,
                                                 improved.point_markers, base, command=command)),
             (out_stem + ".ele", tf.format_ele(improved.cells, improved.cell_attributes, base, command=command))]
    if has_poly:
        files.append((out_stem + ".poly", tf.format_poly(improved.bfaces, improved.bface_regions, holes, regions,
                                                         first_index=base, command=command)))
    tf._atomic_write(files)
    if not quiet:
        print(f"{stem}: {grid.n_points} vertices, {grid.n_cells} triangles; {report.method}, {report.iterations} "
              f"sweeps ({report.stopped}) -> {', '.join(path for path, _ in files)}")
        if verbose:
            for line in report.lines():
                print(line)
