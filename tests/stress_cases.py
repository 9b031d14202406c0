"""Input families of the robustness stress suite (issue 15, item 2).

A family is a function ``family(seed) -> Base``: an input in PyPI triangle's dict form
(``vertices``, optional ``segments``, ``holes``, ``regions``) in the family's own
coordinates, the names of the switch sets that apply to it, and what the checker must
know of its domain. ``make_case(family, seed, switches, transform)`` scales or shifts
the input (``TRANSFORMS``) and turns a switch-set name into the switch strings for
delmesh and for PyPI triangle, and into the checker's ``Expectations``. Everything is a
function of its arguments, so a failure of the long run (bench/stress.py) reruns from
its (family, seed, switches, transform).

Switch-set names read like Triangle's switches with the numbers that depend on the
input left out: ``q25`` (a point set), ``q30a`` (with an area bound, the family's
``area_bound``), ``q25u`` (a -u callback, ``AreaField``), ``pq25``, ``pcq30``,
``pq30D``, ``pq30a``, ``pq30aA`` (the regions' own area bounds, with their attributes).

Families (``FAMILIES``; their switch-set names in ``FAMILY_SWITCHES``): ``refined``
(the vertices of PyPI triangle's meshes of the sample files, refined again as point
sets), ``lattice`` (random segments on a 16 x 16 integer lattice in a box: crossings,
overlaps, vertices on segments, zero-length segments, duplicate vertices), ``star``
(star polygons with star holes and star islands), ``collinear`` (hull runs of nearly
collinear points, points within ~1e-14 relative of hull edges), ``contour`` (points
along polylines plus lattice points, in polyline order) and ``greenland`` (the first N
vertices of Triangle's greenland.node).
"""
from __future__ import annotations

import functools
import importlib.util
import math
import multiprocessing
import re
import time
import warnings
import zlib
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import triangle
from delmesh.mesher import make_options, mesh

from stress_check import (Expectations, Verdict, Wedge, check_mesh, convex_hull, exact, orient, orient_signs,
                          point_in_ring, ring_area2)

DATA = Path(__file__).resolve().parent / "data"
SAMPLES = ("A.poly", "face.poly", "box.poly", "double_hex.poly", "square_circle_hole.poly",
           "dots.node", "spiral.node", "diamond_02_00009.node", "ell.node", "bbox.1.node")
TRANSFORMS = {"none": (1.0, 0.0), "scale1e-9": (1e-9, 0.0), "scale1e9": (1e9, 0.0),
              "shift1e6": (1.0, 1e6), "shift1e9": (1.0, 1e9)}
POINT_SWITCHES = ("q20", "q22", "q25", "q28", "q30", "q32", "q33", "q34", "q30a", "q25u")
PSLG_SWITCHES = ("pq20", "pq25", "pq28", "pq30", "pq32", "pq33", "pq34", "pcq25", "pcq33",
                 "pq25D", "pq33D", "pq30a", "pq25aA", "pq33aA", "pq30u")
GREENLAND_SIZES = (300, 1000, 2000, 4477, 10000, 33343)
_NAME = re.compile(r"^(p?)(c?)q(\d+)(D?)(a?)(A?)(u?)$")


class CaseUnavailable(Exception):
    """The case cannot be built here (greenland.node missing; PyPI triangle failed or
    timed out making a refined family's input)."""


@dataclass
class Base:
    """A family's input before transformation.

    data: PyPI-triangle dict; rings: the domain as polygons of vertex indices, (ring, +1)
    outer and (ring, -1) a hole (empty: the convex hull of the vertices); area_bound: the
    area bound of the ``a`` names; label: what the input is, for reports.
    """

    data: dict
    rings: tuple = ()
    area_bound: float = 0.0
    label: str = ""


@dataclass(frozen=True)
class AreaField:
    """A -u test, vectorised as Triangle's triunsuitable: a triangle is unsuitable if its
    area exceeds area0 * (0.1 + |centroid - centre|**2 / length**2)."""

    centre: tuple[float, float]
    length: float
    area0: float

    def __call__(self, p0, p1, p2, area):
        c = (np.asarray(p0) + np.asarray(p1) + np.asarray(p2)) / 3.0
        r2 = ((c[:, 0] - self.centre[0]) ** 2 + (c[:, 1] - self.centre[1]) ** 2) / self.length ** 2
        return np.asarray(area) > self.area0 * (0.1 + r2)


@dataclass
class Case:
    """One run: an input, the switches for delmesh and PyPI triangle, the expectations.

    triangle: PyPI triangle's switches (None: no comparison, -u); triangle_data: the
    input without duplicate vertices and degenerate segments (which PyPI triangle may
    crash or hang on); min_input_angle: the smallest input angle in the domain, degrees.
    """

    family: str
    seed: int
    switches: str
    transform: str
    label: str
    data: dict
    delmesh: str
    triangle: str | None
    triangle_data: dict
    expect: Expectations
    unsuitable: AreaField | None = None
    min_input_angle: float = 180.0

    def rerun(self) -> str:
        """The command that reruns this case."""
        return (f"python bench/stress.py --family {self.family} --seed {self.seed} "
                f"--switches {self.switches} --transform {self.transform}")


def rng_for(family: str, seed: int) -> np.random.Generator:
    """The family's random generator for a seed (stable across processes and numpy versions)."""
    return np.random.default_rng([zlib.crc32(family.encode()), seed])


# ---------------------------------------------------------------------------
# running PyPI triangle safely
# ---------------------------------------------------------------------------
def _child(send, fn, args):
    try:
        send.send(("ok", fn(*args)))
    except BaseException as exc:  # reported to the parent
        send.send(("error", f"{type(exc).__name__}: {exc}"))
    send.close()


def call_isolated(fn, args=(), timeout: float = 60.0):
    """Run fn(*args) in a forked child process. Returns ("ok", value), ("error",
    message), ("timeout", None) or ("crash", exit code): Triangle can loop forever or
    take the interpreter down."""
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(send, fn, args), daemon=True)
    proc.start()
    send.close()
    try:
        if not recv.poll(timeout):
            return "timeout", None
        try:
            return recv.recv()
        except EOFError:
            proc.join()
            return "crash", proc.exitcode
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        recv.close()


def _triangulate(data: dict, switches: str) -> dict:
    return triangle.triangulate(data, switches)


def triangle_count(data: dict, switches: str, timeout: float = 30.0) -> tuple[str, int | None]:
    """PyPI triangle's triangle count for the input, in a child process: (status, count)."""
    status, out = call_isolated(lambda: len(_triangulate(data, switches).get("triangles", ())), (), timeout)
    return (status, out) if status == "ok" else (status, None)


def triangle_safe(data: dict) -> dict:
    """The input as PyPI triangle survives it: duplicate vertices merged (segments
    renumbered), zero-length and repeated segments dropped."""
    V = np.asarray(data["vertices"], float)
    _, first, inverse = np.unique(V, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    keep = np.sort(first)
    number = np.full(len(first), -1)
    number[np.argsort(first)] = np.arange(len(first))  # unique row -> new index, in input order
    out = {"vertices": V[keep]}
    if "segments" in data:
        S = number[inverse[np.asarray(data["segments"], np.int64).reshape(-1, 2)]]
        S = S[S[:, 0] != S[:, 1]]
        _, rows = np.unique(np.sort(S, axis=1), axis=0, return_index=True)
        out["segments"] = S[np.sort(rows)].astype(np.int32)
    for key in ("holes", "regions"):
        if key in data and len(data[key]):
            out[key] = np.asarray(data[key], float)
    return out


# ---------------------------------------------------------------------------
# families
# ---------------------------------------------------------------------------
def _load(directory: Path, name: str) -> dict:
    return triangle.load(str(directory), name)


@functools.lru_cache(maxsize=64)
def _refined_vertices(sample: str, switches: str) -> np.ndarray:
    status, out = call_isolated(lambda: _triangulate(_load(DATA, sample), switches)["vertices"], (), 60.0)
    if status != "ok":
        raise CaseUnavailable(f"PyPI triangle -{switches} on {sample}: {status} {out or ''}")
    return out


def refined(seed: int) -> Base:
    """The vertices of PyPI triangle's mesh of a sample file at -pq20..-pq34 (seed // 10,
    with an area bound of a 300th of the bounding box for odd seed // 150; -pcq for
    box.poly, whose segments do not close; -q for the .node files), as a point set."""
    sample = SAMPLES[seed % len(SAMPLES)]
    name = sample.rsplit(".", 1)[0]
    angle = 20 + (seed // len(SAMPLES)) % 15
    bounded = (seed // (15 * len(SAMPLES))) % 2 == 1
    switches = ("q" if sample.endswith(".node") else "pcq" if name == "box" else "pq") + str(angle)
    if bounded:
        V = _load(DATA, name)["vertices"]
        switches += "a%.6g" % (np.prod(V.max(axis=0) - V.min(axis=0)) / 300)
    V = np.array(_refined_vertices(name, switches), dtype=np.float64)
    box = np.prod(V.max(axis=0) - V.min(axis=0))
    return Base({"vertices": V}, area_bound=box / 300,
                label=f"{sample} -{switches}: {len(V)} vertices")


def lattice(seed: int) -> Base:
    """Random segments with endpoints on the integer lattice of [0, 16]^2, inside the box
    that bounds the domain: crossings, collinear overlaps, segments on the box, zero-length
    segments, vertices on segments, duplicate vertices; regions at off-lattice points."""
    rng = rng_for("lattice", seed)
    pts = [(0, 0), (16, 0), (16, 16), (0, 16)]
    segs = [(0, 1), (1, 2), (2, 3), (3, 0)]
    index = {p: i for i, p in enumerate(pts)}
    duplicates = rng.random() < 0.3

    def vertex(p):
        p = (int(p[0]), int(p[1]))
        if p not in index or (duplicates and rng.random() < 0.1):
            index[p] = len(pts)
            pts.append(p)
        return index[p]

    def lattice_point():
        return tuple(rng.integers(0, 17, 2))

    for _ in range(int(rng.integers(2, 25))):
        kind = rng.choice(["random", "overlap", "zero", "on box"], p=[0.65, 0.15, 0.08, 0.12])
        if kind == "random":
            a, b = lattice_point(), lattice_point()
        elif kind == "overlap":  # collinear with an earlier segment, sharing part of it
            a0, b0 = (np.array(pts[i]) for i in segs[rng.integers(len(segs))])
            d = b0 - a0
            g = math.gcd(int(d[0]), int(d[1]))
            if g == 0:
                continue
            d //= g
            steps = [k for k in range(-16, 33) if ((a0 + k * d) >= 0).all() and ((a0 + k * d) <= 16).all()]
            i, j = rng.choice(steps, 2)
            a, b = a0 + i * d, a0 + j * d
        elif kind == "zero":
            a = b = lattice_point()
        else:
            side = int(rng.integers(4))
            s, t = rng.integers(0, 17, 2)
            a, b = [((s, 0), (t, 0)), ((16, s), (16, t)), ((s, 16), (t, 16)), ((0, s), (0, t))][side]
        segs.append((vertex(a), vertex(b)))
    for _ in range(int(rng.integers(0, 4))):  # isolated vertices, some on segments
        a, b = (np.array(pts[i]) for i in segs[rng.integers(len(segs))])
        d = b - a
        g = math.gcd(int(d[0]), int(d[1]))
        vertex(a + (d // g) * int(rng.integers(0, g + 1)) if g and rng.random() < 0.7 else lattice_point())
    n_regions = int(rng.integers(1, 4))
    cells = rng.choice(256, n_regions, replace=False)
    regions = np.array([[c % 16 + 0.3183098861837907, c // 16 + 0.7071067811865476, k + 1,
                         256 * 10 ** -rng.uniform(1.5, 3)] for k, c in enumerate(cells)])
    data = {"vertices": np.array(pts, dtype=np.float64), "segments": np.array(segs, dtype=np.int32),
            "regions": regions}
    return Base(data, rings=(([0, 1, 2, 3], 1),), area_bound=256 / 400,
                label=f"{len(segs) - 4} lattice segments in a box")


def _star_ring(rng, n: int, centre, r_lo: float, r_hi: float) -> np.ndarray:
    """n vertices (n >= 5) of a polygon that is star-shaped about ``centre``, counterclockwise,
    at radii in [r_lo, r_hi] and angular gaps below 2 pi * 1.9 / n (< pi)."""
    t = 2 * np.pi * (np.arange(n) + 0.9 * rng.random(n)) / n
    r = rng.uniform(r_lo, r_hi, n)
    return np.column_stack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def star(seed: int) -> Base:
    """A star polygon (about the origin; spiky for odd seeds) with up to four star-shaped
    inner polygons, each a hole (seed at its centre) or an island (a region), placed in
    the disc the outer polygon surely contains; a region at the origin."""
    rng = rng_for("star", seed)
    n = int(rng.integers(6, 60))
    r_lo = 0.15 if seed % 2 else 0.5
    outer = _star_ring(rng, n, (0.0, 0.0), r_lo, 1.0)
    inner_radius = r_lo * math.cos(math.pi * 1.9 / n)
    vertices, segs = [outer], [(k, (k + 1) % n) for k in range(n)]
    rings = [(list(range(n)), 1)]
    holes, regions = [], [[0.0, 0.0, 1, 10 ** -rng.uniform(2, 3.5)]]
    discs = []
    for _ in range(int(rng.integers(0, 5))):
        for _ in range(50):
            rho = rng.uniform(0.05, 0.3) * inner_radius
            c = rng.uniform(-inner_radius, inner_radius, 2)
            d = math.hypot(*c)
            if (d + rho < 0.95 * inner_radius and d > rho + 0.05 * inner_radius
                    and all(math.hypot(*(c - c2)) > rho + r2 + 0.02 * inner_radius for c2, r2 in discs)):
                break
        else:
            continue
        discs.append((c, rho))
        m = int(rng.integers(5, 16))
        first = sum(len(v) for v in vertices)
        vertices.append(_star_ring(rng, m, c, 0.3 * rho, rho))
        segs += [(first + k, first + (k + 1) % m) for k in range(m)]
        if rng.random() < 0.7:
            holes.append(c)
            rings.append((list(range(first, first + m)), -1))
        else:
            regions.append([c[0], c[1], len(regions) + 1, 10 ** -rng.uniform(2.5, 4)])
    data = {"vertices": np.vstack(vertices), "segments": np.array(segs, dtype=np.int32),
            "holes": np.array(holes).reshape(-1, 2), "regions": np.array(regions)}
    return Base(data, rings=tuple(rings), area_bound=1 / 300,
                label=f"star of {n} with {len(discs)} inner stars ({len(holes)} holes)")


def collinear(seed: int) -> Base:
    """Point sets with nearly collinear hull runs: a convex polygon (a square, or a
    regular 3- to 8-gon) with points along its edges (exactly on them where that is
    representable; else rounded), each moved off its edge by 0 or +-1e-16..1e-13 of the
    size (so within ~1e-14 relative of the hull edge, inside or out), plus interior
    points; or (seed % 3 == 2) points on a line through rounding, and one to three points
    off it."""
    rng = rng_for("collinear", seed)
    offsets = np.array([0, 0, 1e-16, 1e-15, 1e-14, 1e-13])
    if seed % 3 == 2:
        x = np.sort(rng.random(int(rng.integers(5, 80))))
        slope, height = rng.uniform(-2, 2), rng.uniform(-1, 1)
        line = np.column_stack([x, slope * x + height])
        off = rng.uniform(0, 1, (int(rng.integers(1, 4)), 1)) * np.array([[1.0, 0.0]]) + np.array(
            [[0.0, height]]) + rng.choice([0.3, 0.1, -0.1, -0.3], (1, 1)) * np.array([[0.0, 1.0]])
        V = np.vstack([line, off])
        return Base({"vertices": V}, area_bound=0.3 / 300, label=f"{len(line)} points on a line")
    k = 4 if seed % 3 == 0 else int(rng.integers(3, 9))
    phase = 0.0 if seed % 3 == 0 else rng.uniform(0, 2 * np.pi)
    if k == 4 and seed % 3 == 0:
        corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    else:
        t = phase + 2 * np.pi * np.arange(k) / k
        corners = np.column_stack([np.cos(t), np.sin(t)])
    pts = [corners]
    for i in range(k):
        a, b = corners[i], corners[(i + 1) % k]
        m = int(rng.integers(0, 12))
        s = rng.integers(1, 64, m) / 64.0
        normal = np.array([b[1] - a[1], a[0] - b[0]])  # outward for a CCW polygon
        shift = rng.choice(offsets, m) * rng.choice([-1.0, 1.0], m)
        pts.append(a + s[:, None] * (b - a) + shift[:, None] * normal)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    pts.append(0.5 * (lo + hi) + (rng.random((int(rng.integers(0, 30)), 2)) - 0.5) * 0.5 * (hi - lo))
    V = np.vstack(pts)
    return Base({"vertices": V}, area_bound=np.prod(hi - lo) / 300,
                label=f"{k}-gon with {len(V)} points near its edges")


def contour(seed: int) -> Base:
    """Contour-like data: one to five nested, non-crossing open curves r(theta) = R_k (1 +
    0.15 sin(m theta + phi)) sampled at increasing theta (in polyline order, as segments
    for the -pc names), then the points of a regular lattice over the unit square."""
    rng = rng_for("contour", seed)
    centre = rng.uniform(0.3, 0.7, 2)
    pts, segs = [], []
    for k in range(int(rng.integers(1, 6))):
        radius = 0.08 * 1.45 ** k
        span = rng.uniform(0.5, 1.95) * np.pi
        theta = rng.uniform(0, 2 * np.pi) + np.sort(rng.random(int(rng.integers(4, 60)))) * span
        r = radius * (1 + 0.15 * np.sin(int(rng.integers(1, 6)) * theta + rng.uniform(0, 2 * np.pi)))
        first = sum(len(p) for p in pts)
        pts.append(np.column_stack([centre[0] + r * np.cos(theta), centre[1] + r * np.sin(theta)]))
        segs += [(first + i, first + i + 1) for i in range(len(theta) - 1)]
    g = int(rng.integers(3, 12))
    grid = np.arange(g + 1) / g
    pts.append(np.column_stack([np.repeat(grid, g + 1), np.tile(grid, g + 1)]))
    V = np.vstack(pts)
    return Base({"vertices": V, "segments": np.array(segs, dtype=np.int32)},
                area_bound=1 / 300, label=f"{len(segs)} contour segments, {(g + 1) ** 2} lattice points")


def greenland_path() -> Path | None:
    """greenland.node in the installed PyPI triangle's data folder, or None."""
    spec = importlib.util.find_spec("triangle")
    if spec is None or spec.origin is None:
        return None
    path = Path(spec.origin).parent / "data" / "greenland.node"
    return path if path.exists() else None


@functools.lru_cache(maxsize=1)
def _greenland() -> np.ndarray:
    path = greenland_path()
    if path is None:
        raise CaseUnavailable("greenland.node is not in the installed PyPI triangle")
    return np.asarray(_load(path.parent, "greenland")["vertices"], dtype=np.float64)


def greenland(seed: int) -> Base:
    """The first N vertices of greenland.node (N = GREENLAND_SIZES[seed % 6]) as a point set:
    lattice-valued hull points at half-integers, interior points with 11-17 digits,
    collinear and cocircular runs."""
    V = _greenland()[:GREENLAND_SIZES[seed % len(GREENLAND_SIZES)]].copy()
    box = np.prod(V.max(axis=0) - V.min(axis=0))
    return Base({"vertices": V}, area_bound=box / 1000, label=f"greenland, first {len(V)}")


FAMILIES = {"refined": refined, "lattice": lattice, "star": star, "collinear": collinear,
            "contour": contour, "greenland": greenland}
FAMILY_SWITCHES = {"refined": POINT_SWITCHES, "lattice": PSLG_SWITCHES, "star": PSLG_SWITCHES,
                   "collinear": POINT_SWITCHES, "greenland": POINT_SWITCHES,
                   "contour": POINT_SWITCHES + ("pcq25", "pcq30", "pcq33", "pcq30D", "pcq30a")}


# ---------------------------------------------------------------------------
# input angles
# ---------------------------------------------------------------------------
def _nodes_on_pieces(V: np.ndarray, pieces: list[tuple[int, int]]) -> list[list]:
    """For each piece (a, b), the exact points where the input meets it, ordered from a to
    b: its ends, input vertices on it, and crossings with the other pieces."""
    A = np.array([p[0] for p in pieces], dtype=np.int64)
    B = np.array([p[1] for p in pieces], dtype=np.int64)
    everyone = np.arange(len(V))
    out = []
    for i, (a, b) in enumerate(pieces):
        pa, pb = exact(V[a]), exact(V[b])
        axis = 0 if abs(V[b, 0] - V[a, 0]) >= abs(V[b, 1] - V[a, 1]) else 1
        lo, hi = sorted((V[a, axis], V[b, axis]))
        nodes = [pa, pb]
        on = orient_signs(V, np.full(len(V), a), np.full(len(V), b), everyone) == 0
        for k in np.flatnonzero(on & (V[:, axis] > lo) & (V[:, axis] < hi)):
            nodes.append(exact(V[k]))
        sa = orient_signs(V, np.full(len(A), a), np.full(len(A), b), A)
        sb = orient_signs(V, np.full(len(A), a), np.full(len(A), b), B)
        sc = orient_signs(V, A, B, np.full(len(A), a))
        sd = orient_signs(V, A, B, np.full(len(A), b))
        for j in np.flatnonzero((sa * sb < 0) & (sc * sd < 0)):
            pc, pd = exact(V[A[j]]), exact(V[B[j]])
            oa, ob = orient(pc, pd, pa), orient(pc, pd, pb)
            t = oa / (oa - ob)
            nodes.append((pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])))
        ab = (pb[0] - pa[0], pb[1] - pa[1])
        out.append(sorted(set(nodes), key=lambda p: (p[0] - pa[0]) * ab[0] + (p[1] - pa[1]) * ab[1]))
    return out


def input_angles(vertices, segments, hull_boundary: bool, rings=(), below: float = 90.0) -> list[Wedge]:
    """The input angles below ``below`` degrees that open into the domain.

    An input angle is a pair of input segments (and, with hull_boundary, convex hull
    edges) that meet at a point (a shared end, an input vertex on a segment, or a
    crossing), consecutive in the circular order around it; its arms run to the next
    point where the input meets each segment. It opens into the domain if a point just
    inside it is in the domain: inside the rings (even-odd over all of them) or, without
    rings, inside the convex hull (decided exactly). Returns Wedges (for the checker)."""
    V = np.asarray(vertices, dtype=np.float64)
    pieces = {}
    for a, b in np.asarray(segments, dtype=np.int64).reshape(-1, 2).tolist():
        if (V[a] != V[b]).any():
            pieces[frozenset((tuple(V[a]), tuple(V[b])))] = (a, b)
    hull = convex_hull(V)
    if hull_boundary:
        for k in range(len(hull)):
            a, b = int(hull[k - 1]), int(hull[k])
            pieces.setdefault(frozenset((tuple(V[a]), tuple(V[b]))), (a, b))
    pieces = list(pieces.values())
    if not pieces:
        return []
    arms: dict[tuple, dict] = {}
    for nodes in _nodes_on_pieces(V, pieces):
        for p, q in zip(nodes[:-1], nodes[1:]):
            for x, y in ((p, q), (q, p)):
                d = (y[0] - x[0], y[1] - x[1])
                scale = max(abs(d[0]), abs(d[1]))
                key = (d[0] / scale, d[1] / scale)
                length = math.hypot(float(d[0]), float(d[1]))
                around = arms.setdefault(x, {})
                if key not in around or around[key][0] > length:
                    around[key] = (length, y)
    hull_pts = [exact(V[i]) for i in hull]

    def in_domain(q):
        if rings:
            return sum(point_in_ring(V, ring, q) for ring, _ in rings) % 2 == 1
        return all(orient(hull_pts[k - 1], hull_pts[k], q) > 0 for k in range(len(hull_pts)))

    wedges = []
    for x, around in arms.items():
        if len(around) < 2:
            continue
        dirs = sorted(around, key=lambda d: math.atan2(float(d[1]), float(d[0])))
        for d1, d2 in zip(dirs, dirs[1:] + dirs[:1]):
            f1, f2 = (float(d1[0]), float(d1[1])), (float(d2[0]), float(d2[1]))
            degrees = math.degrees(math.atan2(f1[0] * f2[1] - f1[1] * f2[0], f1[0] * f2[0] + f1[1] * f2[1])) % 360
            if degrees >= below:
                continue
            (r1, y1), (r2, y2) = around[d1], around[d2]
            # a point just inside: x + step (d1 + d2), with d1, d2 of max norm 1
            step = Fraction(min(r1, r2)) / 2 ** 30
            q = (x[0] + step * (d1[0] + d2[0]), x[1] + step * (d1[1] + d2[1]))
            if in_domain(q):
                wedges.append(Wedge(*((float(p[0]), float(p[1])) for p in (x, y1, y2)), degrees))
    return wedges


# ---------------------------------------------------------------------------
# cases
# ---------------------------------------------------------------------------
def parse_switches(name: str) -> dict:
    """The parts of a switch-set name (see the module docstring)."""
    m = _NAME.match(name)
    if m is None:
        raise ValueError(f"not a switch-set name: {name!r}")
    p, c, angle, d, a, regions, u = m.groups()
    return {"pslg": bool(p), "hull": bool(c) or not p, "angle": int(angle), "conforming": bool(d),
            "area": bool(a) and not regions, "regions": bool(regions), "user": bool(u)}


def transform(base: Base, name: str) -> Base:
    """The base input scaled, then shifted (TRANSFORMS[name]): coordinates of vertices,
    holes and regions; area bounds (the regions' and ``area_bound``) by the scale squared."""
    scale, shift = TRANSFORMS[name]
    data = dict(base.data)
    for key in ("vertices", "holes", "regions"):
        if key in data:
            arr = np.array(data[key], dtype=np.float64)
            arr[:, :2] = arr[:, :2] * scale + shift
            if key == "regions":
                arr[:, 3] *= scale * scale
            data[key] = arr
    return replace(base, data=data, area_bound=base.area_bound * scale * scale)


def make_case(family: str, seed: int, switches: str, transform_name: str = "none") -> Case:
    """The case (family, seed, switch-set name, transform); raises CaseUnavailable."""
    base = transform(FAMILIES[family](seed), transform_name)
    sw = parse_switches(switches)
    data = base.data if sw["pslg"] else {"vertices": base.data["vertices"]}
    if not sw["regions"]:
        data = {k: v for k, v in data.items() if k != "regions"}
    V = data["vertices"]
    core = ("p" if sw["pslg"] else "") + ("c" if sw["pslg"] and sw["hull"] else "") + f"q{sw['angle']}"
    core += "D" if sw["conforming"] else ""
    if sw["area"]:
        core += "a%.17g" % base.area_bound
    if sw["regions"]:
        core += "aA"
    unsuitable = None
    if sw["user"]:
        lo, hi = V.min(axis=0), V.max(axis=0)
        unsuitable = AreaField(tuple(0.5 * (lo + hi)), float(np.hypot(*(hi - lo))), 3 * base.area_bound)
    segments = np.asarray(data.get("segments", np.zeros((0, 2))), dtype=np.int64).reshape(-1, 2)
    if not sw["pslg"]:
        rings = ()  # the convex hull
    elif sw["hull"]:
        rings = ((convex_hull(V).tolist(), 1),) + tuple(r for r in base.rings if r[1] < 0)
    else:
        rings = base.rings
    domain_area2 = sum((sign * ring_area2(V, ring) for ring, sign in rings), Fraction(0)) if rings else None
    wedges = input_angles(V, segments, sw["hull"], rings)
    region_rows = np.asarray(data.get("regions", np.zeros((0, 4))), dtype=np.float64).reshape(-1, 4)
    expect = Expectations(
        vertices=V, segments=segments, hull_boundary=sw["hull"], domain_area2=domain_area2,
        holes=np.asarray(data.get("holes", np.zeros((0, 2))), dtype=np.float64).reshape(-1, 2),
        # -u refines by -r rounds with per-triangle area bounds, which keep the edges between
        # triangles of different bounds as constraints (delmesh.mesher): not Delaunay
        regions=region_rows, delaunay=not sw["user"], conforming=sw["conforming"], min_angle=float(sw["angle"]),
        max_area=base.area_bound if sw["area"] else None,
        region_areas={float(r[2]): float(r[3]) for r in region_rows} if sw["regions"] else None,
        unsuitable=unsuitable, wedges=wedges)
    return Case(family, seed, switches, transform_name, base.label, data, core,
                None if sw["user"] else core + "Q", triangle_safe(data), expect, unsuitable,
                min((w.degrees for w in wedges), default=180.0))


def plan(families, first_seed: int = 0, per_seed: int = 3):
    """The cases (family, seed, switch-set name, transform) in campaign order, without
    end: round robin over the families, seed after seed, each seed with ``per_seed``
    distinct switch sets, each with a transform, drawn from the family and seed."""
    seed = first_seed
    while True:
        for family in families:
            names = FAMILY_SWITCHES[family]
            rng = rng_for("plan:" + family, seed)
            for name in rng.choice(names, min(per_seed, len(names)), replace=False):
                yield family, seed, str(name), str(rng.choice(list(TRANSFORMS)))
        seed += 1


def warm_up() -> None:
    """Load every kernel signature the cases use into this process, so that children
    forked from it do not each load them from numba's cache."""
    for key in (("lattice", 1, "pq30", "none"), ("lattice", 1, "pq25aA", "none"), ("lattice", 1, "pq25D", "none"),
                ("lattice", 1, "pq30u", "none"), ("collinear", 0, "q30", "none"), ("collinear", 0, "q25u", "none"),
                ("contour", 0, "pcq30a", "none")):
        run_and_check(make_case(*key))


def precision_limited(messages: list[str]) -> bool:
    """True if delmesh's warnings (run_delmesh's strings) say that refinement left features
    below double precision unrefined, or left triangles where splitting them could only
    continue a cascade: the bounds are not met there, and it says so."""
    return any("smaller than double precision" in m or "could only continue a cascade" in m for m in messages)


def run_delmesh(case: Case):
    """delmesh on the case: (MeshArrays, [warning messages]). Exceptions propagate."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        arrays, _ = mesh(case.data, make_options(case.delmesh), unsuitable=case.unsuitable, with_report=False)
    return arrays, [f"{w.category.__name__}: {w.message}" for w in caught]


@dataclass
class Outcome:
    """What happened to a case: ``kind`` is valid, invalid, nan, not-delaunay, budget or
    exception; ``verdict`` the checker's (None after an exception); ``message`` the
    first error."""

    kind: str
    message: str = ""
    verdict: Verdict | None = None
    warnings: list = field(default_factory=list)
    seconds: float = 0.0


def run_and_check(case: Case) -> Outcome:
    """Mesh the case with delmesh and check the result; never raises for delmesh's errors."""
    t0 = time.perf_counter()
    try:
        arrays, caught = run_delmesh(case)
    except RuntimeError as exc:
        kind = "budget" if "safety budget" in str(exc) else "exception"
        return Outcome(kind, f"RuntimeError: {exc}", seconds=time.perf_counter() - t0)
    except Exception as exc:  # any other failure to mesh a valid input
        return Outcome("exception", f"{type(exc).__name__}: {exc}", seconds=time.perf_counter() - t0)
    seconds = time.perf_counter() - t0
    attrs = arrays.cell_attributes[:, 0] if arrays.cell_attributes is not None else None
    verdict = check_mesh(arrays.points, arrays.cells, case.expect, attrs)
    if not verdict.valid:
        return Outcome("invalid" if verdict.finite else "nan", verdict.errors[0], verdict, caught, seconds)
    if verdict.property_errors:
        return Outcome("not-delaunay", verdict.property_errors[0], verdict, caught, seconds)
    return Outcome("valid", "", verdict, caught, seconds)
