"""Differential fuzzing of delmesh.compat.triangle against PyPI triangle (20250106).

Each case is made from its seed alone: a small random input (random points, lattice
points with duplicates and collinear runs, star-shaped polygons with holes and islands,
random and crossing segments with markers, regions with attributes and area bounds,
vertex attributes, integer / float / int32 / int64 / list arrays, a previous output
refined with -r, and bad input) and a random string of Triangle's switches. Both
meshers run on it, each in its own long-lived child process (spawned; PyPI triangle
can crash the interpreter or loop forever, so a crash or a hang there means "no
reference"; delmesh gets a deadline too). The parent then

* checks delmesh's output by itself, exactly (integer arithmetic on the floats'
  exact values): every triangle counterclockwise, a manifold, every input segment
  present (as subsegments), boundary edges are segments, segments with the domain on
  their right, constrained (or, with -D, conforming) Delaunay, neighbours, edges and
  their markers, -o2 midpoints, -a bounds, -j, -S, -YY;
* compares it with PyPI triangle's: the same keys, dtypes and shapes (row counts
  within 10% for meshes with Steiner points, equal without), the same domain area (per
  regional attribute), markers and attributes of the vertices, segments, edges and
  triangles the two have in common (matched by coordinates), and for results that are
  unique (no Steiner points, no cocircular quadrilateral: exact incircle) the same
  triangles, segments, edges and neighbours.

Every discrepancy is printed with the command that reruns it; at the end a summary of
the discrepancy classes by severity, each with its smallest case:

    python bench/fuzz_compat.py [--minutes M] [--cases N] [--first-seed S] [--family F]
    python bench/fuzz_compat.py --seed S [--shrink]    # one case, in detail

Severity: 1 delmesh returns an invalid or silently different result, hangs or crashes;
2 delmesh raises where PyPI triangle returns a valid result (or raises something other
than a delmesh ValueError); 3 keys, dtypes or shapes differ; 4 counts differ by more
than 10%. Outcomes that are not discrepancies (delmesh raising a delmesh ValueError
where PyPI triangle crashes, hangs or returns an invalid result) are counted apart.
With --seed S --shrink the case is reduced greedily (dropping vertices, segments,
holes, regions, keys and switches while the same discrepancy class remains) and printed
as a few lines of Python.
"""
from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import re
import sys
import tempfile
import time
import traceback
import warnings
from collections import Counter, defaultdict
from fractions import Fraction
from pathlib import Path

import numpy as np

os.environ.setdefault("DELMESH_ENGINE", "compiled")

TESTS = Path(__file__).resolve().parent.parent / "tests"
sys.path.insert(0, str(TESTS))

FAMILIES = ("points", "lattice", "polygon", "segments", "refine", "bad")
FAMILY_WEIGHTS = (0.20, 0.15, 0.27, 0.15, 0.13, 0.10)


# ---------------------------------------------------------------------------
# the child processes
# ---------------------------------------------------------------------------


def _worker(kind: str, conn, log_path: str) -> None:
    """Serve (dict, switches) requests with PyPI triangle or delmesh.compat.triangle
    until None arrives. stdout/stderr go to log_path (truncated per request), so that
    Triangle's last words before exit() can be read by the parent."""
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    if kind == "triangle":
        import triangle as mod
    else:
        import delmesh.compat.triangle as mod
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        d, sw = msg
        sys.stdout.flush()
        os.ftruncate(1, 0)
        os.lseek(1, 0, os.SEEK_SET)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                out = mod.triangulate(d, sw)
                reply = ("ok", out)
            except BaseException as exc:  # noqa: BLE001 (everything is reported)
                t = type(exc)
                reply = ("raise", {"type": t.__qualname__, "module": t.__module__, "message": str(exc)[:400],
                                   "valueerror": isinstance(exc, ValueError),
                                   "mro": [c.__name__ for c in t.__mro__],
                                   "where": "".join(traceback.format_tb(exc.__traceback__)[-2:])[-800:]})
        warned = sorted({f"{w.category.__name__}: {str(w.message)[:120]}" for w in caught})
        try:
            conn.send(reply + (warned,))
        except Exception as exc:  # noqa: BLE001 (an unpicklable result)
            conn.send(("raise", {"type": "PicklingError", "module": "fuzz", "message": str(exc)[:200],
                                 "valueerror": False, "mro": [], "where": ""}, warned))


class Worker:
    """A long-lived child serving one mesher; restarted after a crash or a hang."""

    def __init__(self, kind: str, timeout: float, first_timeout: float):
        self.kind, self.timeout, self.first_timeout = kind, timeout, first_timeout
        self.log = os.path.join(tempfile.gettempdir(), f"fuzz_compat_{kind}_{os.getpid()}.log")
        self.proc = None
        self.restarts = 0

    def start(self):
        ctx = multiprocessing.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(self.kind, child, self.log), daemon=True)
        self.proc.start()
        child.close()
        self.fresh = True

    def stop(self):
        if self.proc is not None and self.proc.is_alive():
            try:
                self.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            self.proc.join(2)
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join()
        self.proc = None

    def _kill(self):
        if self.proc is not None:
            if self.proc.is_alive():
                self.proc.kill()
            self.proc.join()
        self.proc = None
        self.restarts += 1

    def submit(self, d, sw):
        if self.proc is None or not self.proc.is_alive():
            self.start()
        self.t0 = time.monotonic()
        try:
            self.conn.send((d, sw))
            self.sent = True
        except (BrokenPipeError, OSError):
            self.sent = False

    def _last_words(self) -> str:
        try:
            with open(self.log, errors="replace") as f:
                text = f.read()
        except OSError:
            return ""
        return " | ".join(line.strip() for line in text.strip().splitlines()[-3:])[-300:]

    def result(self):
        """("ok", out, warnings) | ("raise", info, warnings) | ("crash", info, []) | ("hang", info, [])."""
        limit = self.first_timeout if self.fresh else self.timeout
        if not self.sent:
            self._kill()
            return ("crash", {"message": "child gone before the request"}, [])
        while True:
            left = limit - (time.monotonic() - self.t0)
            if left <= 0:
                words = self._last_words()
                self._kill()
                return ("hang", {"message": f"no answer within {limit:.0f} s", "output": words}, [])
            if self.conn.poll(min(left, 0.5)):
                try:
                    reply = self.conn.recv()
                except (EOFError, OSError):
                    words = self._last_words()
                    self.proc.join(1)
                    code = self.proc.exitcode
                    self._kill()
                    return ("crash", {"message": f"exit code {code}", "output": words}, [])
                self.fresh = False
                self.seconds = time.monotonic() - self.t0
                return reply
            if not self.proc.is_alive():
                words = self._last_words()
                code = self.proc.exitcode
                self._kill()
                return ("crash", {"message": f"exit code {code}", "output": words}, [])


# ---------------------------------------------------------------------------
# switches
# ---------------------------------------------------------------------------


def parse_switches(sw: str) -> dict:
    """Triangle's reading of a switch string, as far as the checks need it."""
    f = {"letters": Counter(), "q": None, "a_fixed": None, "a_var": False, "S": None, "o2": False, "Y": 0}
    i = 0
    num = re.compile(r"[0-9.]*")
    while i < len(sw):
        c = sw[i]
        i += 1
        if c in "qaS":
            m = num.match(sw, i)
            text = m.group(0)
            i = m.end()
            val = None
            if text:
                try:
                    val = float(text)
                except ValueError:
                    val = None
            if c == "q":
                f["q"] = val if val is not None else 20.0
            elif c == "a":
                if text:
                    f["a_fixed"] = val
                else:
                    f["a_var"] = True
            else:
                f["S"] = int(val) if val is not None else None
        elif c == "o" and sw[i:i + 1] == "2":
            f["o2"] = True
            i += 1
            continue
        elif c == "Y":
            f["Y"] += 1
        f["letters"][c] += 1
    L = f["letters"]
    f["p"], f["r"], f["c"], f["D"], f["j"] = "p" in L, "r" in L, "c" in L, "D" in L, "j" in L
    f["A"], f["e"], f["n"], f["O"], f["B"] = "A" in L, "e" in L, "n" in L, "O" in L, "B" in L
    f["N"], f["E"], f["P"], f["s"], f["u"] = "N" in L, "E" in L, "P" in L, "s" in L, "u" in L
    f["refining"] = bool(f["q"] is not None or "a" in L or f["D"] or f["u"] or f["s"])
    return f


def _num(rng, lo, hi, style=None):
    if not (np.isfinite(lo) and np.isfinite(hi) and 1e-200 < lo < hi < 1e200):
        lo, hi = 1e-3, 0.5
    v = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    # (an exponent, "a1e-05", is read as a number by delmesh and as a1, e, ... by Triangle)
    style = style or rng.choice(["f", "g", "int"], p=[0.87, 0.03, 0.1])
    if style == "int" and v >= 1:
        return str(int(round(v)))
    if style == "g":
        return f"{v:.3g}"
    return f"{v:.5f}".rstrip("0").rstrip(".") or "0"


def random_switches(rng, base: str, area_scale: float, family: str) -> str:
    """A random string of Triangle's switches: ``base`` and a few more, shuffled."""
    toks = []
    r = rng.random
    if r() < 0.45:
        q = rng.choice(["", "", f"{rng.integers(0, 35)}", f"{rng.uniform(5, 34):.1f}", "33", "34"])
        if r() < 0.02:  # beyond Triangle's guarantee: may not terminate
            q = f"{rng.uniform(35, 41):.1f}"
        toks.append("q" + q)
    if r() < 0.35:
        # a fixed bound giving at most ~1500 triangles; sometimes a bare a (regional /
        # per-triangle bounds), rarely both
        bound = _num(rng, area_scale / 1200, area_scale / 2)
        toks.append(rng.choice(["a" + bound, "a" + bound, "a"], p=[0.55, 0.2, 0.25]))
        if r() < 0.1:
            toks.append("a")
    for s, prob in [("A", 0.25), ("c", 0.2), ("D", 0.1), ("e", 0.3), ("n", 0.3), ("v", 0.06), ("o2", 0.1),
                    ("Y", 0.08), ("YY", 0.04), ("j", 0.15), ("z", 0.1), ("Q", 0.1), ("B", 0.06), ("P", 0.06),
                    ("N", 0.04), ("E", 0.04), ("I", 0.05), ("O", 0.05), ("X", 0.04), ("i", 0.04), ("F", 0.04),
                    ("l", 0.03), ("s", 0.04), ("C", 0.05), ("u", 0.02), ("V", 0.01), ("g", 0.01)]:
        if r() < prob:
            toks.append(s)
    if r() < 0.07:
        toks.append(f"S{rng.integers(0, 40)}")
    if family == "bad" and r() < 0.3:
        toks.append(rng.choice(["q-5", "a-1", "q90", "S-1", "o3", "x", "a1e-3", "q2e1", "K", "#", " ", "-"]))
    order = rng.permutation(len(toks))
    toks = [toks[i] for i in order]
    # numbers must not run into a following digit: keep a number-taking switch's digits apart
    s = base
    for t in toks:
        if s and s[-1] in "0123456789." and t[:1] in "0123456789.":
            s += "z"
        s += t
    return s


# ---------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------


def as_index(rng, a):
    """Index arrays in the forms users pass: int32, int64, intc, lists."""
    a = np.asarray(a, dtype=np.int64)
    k = rng.choice(["int32", "int64", "list", "intc"], p=[0.45, 0.35, 0.1, 0.1])
    if k == "list":
        return a.tolist()
    return a.astype(np.int32 if k == "int32" else (np.intc if k == "intc" else np.int64))


def as_markers(rng, m):
    m = np.asarray(m, dtype=np.int64)
    k = rng.choice(["col32", "col64", "flat32", "flat64", "list"], p=[0.35, 0.25, 0.15, 0.15, 0.1])
    if k == "list":
        return m.reshape(-1).tolist()
    m = m.reshape(-1, 1) if k.startswith("col") else m.reshape(-1)
    return m.astype(np.int32 if k.endswith("32") else np.int64)


def as_coords(rng, p, allow_int=True):
    """Coordinates as float64 (mostly), a list of lists, float32-exact values, or
    integers when they are integral."""
    p = np.asarray(p, dtype=np.float64)
    if allow_int and np.all(p == np.round(p)) and np.abs(p).max(initial=0) < 2**31 and rng.random() < 0.5:
        return p.astype(rng.choice([np.int64, np.int32])) if rng.random() < 0.8 else p.astype(np.int64).tolist()
    k = rng.random()
    if k < 0.12:
        return p.tolist()
    return p


def transform(rng, p, extra=()):
    """Scale and shift, or quantize to a grid (collinear runs, cocircular quadruples,
    even duplicates or crossings): the same map applied to ``extra`` point arrays."""
    k = rng.random()
    arrays = [p, *extra]
    if k < 0.25:
        q = float(rng.choice([4, 8, 16, 32, 64, 100]))
        return [np.round(a * q) for a in arrays[:1]] + [a * q for a in arrays[1:]], True
    if k < 0.45:
        s = 10.0 ** rng.integers(-4, 5)
        t = rng.normal(size=2) * 10.0 ** rng.integers(0, 7)
        return [a * s + t for a in arrays], False
    return arrays, False


def star_polygon(rng, center, radius, m, rmin=0.5):
    """A simple polygon star-shaped around center: m corners, angular gaps below pi."""
    while True:
        ang = np.sort(rng.uniform(0, 2 * np.pi, m))
        gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi]))
        if gaps.max() < 0.9 * np.pi and gaps.min() > 1e-3:
            break
    rad = radius * rng.uniform(rmin, 1.0, m)
    return np.column_stack([center[0] + rad * np.cos(ang), center[1] + rad * np.sin(ang)])


def _inner_radius(poly, center):
    """The distance from center to the polygon's nearest edge."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", center - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    return float(np.hypot(*(a + t[:, None] * ab - center).T).min())


def _inside(poly, x, y):
    """Even-odd point in polygon (floating point; the callers keep away from edges)."""
    n = len(poly)
    inside = False
    for i in range(n):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def gen_points(rng):
    n = int(rng.choice([rng.integers(3, 12), rng.integers(12, 80)]))
    kind = rng.choice(["uniform", "normal", "cluster", "thin", "circle"], p=[0.45, 0.2, 0.15, 0.1, 0.1])
    if kind == "uniform":
        p = rng.random((n, 2))
    elif kind == "normal":
        p = rng.normal(size=(n, 2))
    elif kind == "cluster":
        c = rng.random((3, 2))
        p = c[rng.integers(0, 3, n)] + 1e-3 * rng.normal(size=(n, 2))
    elif kind == "thin":
        p = np.column_stack([rng.random(n), 1e-3 * rng.random(n)])
    else:
        t = rng.uniform(0, 2 * np.pi, n)
        p = np.column_stack([np.cos(t), np.sin(t)])
        if rng.random() < 0.5:
            p = np.vstack([p, [[0.0, 0.0]]])
    (p,), _ = transform(rng, p)
    d = {"vertices": as_coords(rng, p)}
    _add_vertex_extras(rng, d, len(p))
    return d, rng.choice(["", "", "c", "p", "pc"], p=[0.5, 0.1, 0.25, 0.05, 0.1])


def _add_vertex_extras(rng, d, n):
    if rng.random() < 0.3:
        d["vertex_markers"] = as_markers(rng, rng.integers(-2, 5, n) * (rng.random(n) < 0.5))
    if rng.random() < 0.25:
        k = int(rng.integers(1, 4))
        a = rng.normal(size=(n, k)).round(int(rng.integers(1, 6)))
        d["vertex_attributes"] = a if rng.random() < 0.85 else (a[:, 0] if k == 1 else a.tolist())


def gen_lattice(rng):
    nx, ny = int(rng.integers(2, 8)), int(rng.integers(1, 8))
    g = np.array([(x, y) for x in range(nx) for y in range(ny)], dtype=float)
    keep = rng.random(len(g)) < rng.uniform(0.4, 1.0)
    p = g[keep] if keep.sum() >= 3 else g
    if rng.random() < 0.5 and len(p) > 2:  # duplicates
        p = np.vstack([p, p[rng.integers(0, len(p), int(rng.integers(1, 4)))]])
    if rng.random() < 0.3:  # a collinear run off the lattice
        t = np.arange(int(rng.integers(2, 7)))
        p = np.vstack([p, np.column_stack([t * 0.5, t * 0.5 + 0.25])])
    p = p[rng.permutation(len(p))]
    if rng.random() < 0.3:
        p = p * rng.choice([0.1, 3.0, 1e-3, 1e4]) + rng.choice([0.0, 0.5, 1e5])
    d = {"vertices": as_coords(rng, p)}
    _add_vertex_extras(rng, d, len(p))
    base = rng.choice(["", "c", "p", "pc"], p=[0.4, 0.25, 0.15, 0.2])
    if "p" in base and rng.random() < 0.8:  # segments along lattice lines (some overlap)
        segs = []
        for _ in range(int(rng.integers(1, 8))):
            i = int(rng.integers(0, len(p)))
            same = np.flatnonzero((p[:, 0] == p[i, 0]) | (p[:, 1] == p[i, 1]))
            j = int(rng.choice(same))
            if i != j:
                segs.append((i, j))
        if segs:
            d["segments"] = as_index(rng, segs)
            if rng.random() < 0.5:
                d["segment_markers"] = as_markers(rng, rng.integers(0, 5, len(segs)))
    return d, base


def gen_polygon(rng):
    m = int(rng.integers(3, 15))
    outer = star_polygon(rng, (0.0, 0.0), 1.0, m, rmin=0.6)
    rin = _inner_radius(outer, np.zeros(2))
    holes, islands, discs = [], [], []
    for _ in range(int(rng.choice([0, 1, 1, 2, 3]))):
        for _try in range(20):
            rh = rin * rng.uniform(0.1, 0.35)
            c = rng.uniform(-1, 1, 2) * (0.9 * rin - rh)
            if np.hypot(*c) + rh < 0.9 * rin and all(np.hypot(*(c - c2)) > rh + r2 + 0.02 for c2, r2 in discs):
                discs.append((c, rh))
                poly = star_polygon(rng, c, rh, int(rng.integers(3, 9)), rmin=0.6)
                (holes if rng.random() < 0.6 else islands).append((c, poly))
                break
    pieces = [outer] + [poly for _, poly in holes + islands]
    pts, segs = [], []
    for poly in pieces:
        k = len(pts)
        pts.extend(poly.tolist())
        segs.extend((k + i, k + (i + 1) % len(poly)) for i in range(len(poly)))
    # loose interior vertices and a dangling segment ("crack")
    free = []
    for _ in range(int(rng.choice([0, 0, 2, 5, 12]))):
        x = rng.uniform(-rin, rin, 2) * 0.95
        if np.hypot(*x) < 0.95 * rin and all(np.hypot(*(x - c)) > r * 1.05 for c, r in discs):
            free.append(x)
    k = len(pts)
    pts.extend(np.array(free).tolist())
    if len(free) >= 2 and rng.random() < 0.4:
        segs.append((k, k + 1))
    p = np.array(pts)
    hole_pts = np.array([c for c, _ in holes]).reshape(-1, 2)
    # region seeds: inside the outer polygon, outside the hole discs
    region_pts = []
    if rng.random() < 0.5:
        for _try in range(50):
            x = rng.uniform(-rin, rin, 2)
            if np.hypot(*x) < 0.9 * rin and all(np.hypot(*(x - c)) > r * 1.05 for c, r in discs):
                region_pts.append(x)
                break
        region_pts.extend(c for c, _ in islands if rng.random() < 0.8)
    region_pts = np.array(region_pts).reshape(-1, 2)
    out_pts, quantized = transform(rng, p, (hole_pts, region_pts))
    p, hole_pts, region_pts = out_pts
    scale = float(np.ptp(p, axis=0).max()) or 1.0
    d = {"vertices": as_coords(rng, p)}
    perm = rng.permutation(len(segs))
    segs = np.array(segs)[perm]
    if rng.random() < 0.2:
        segs = segs[:, ::-1]
    d["segments"] = as_index(rng, segs)
    if rng.random() < 0.6:
        d["segment_markers"] = as_markers(rng, rng.integers(0, 6, len(segs)))
    _add_vertex_extras(rng, d, len(p))
    if len(hole_pts) and rng.random() < 0.9:
        d["holes"] = hole_pts if rng.random() < 0.85 else hole_pts.tolist()
    if rng.random() < 0.08:  # a hole point outside the domain
        d["holes"] = np.vstack([np.asarray(d.get("holes", np.zeros((0, 2))), float), [[3 * scale, 3 * scale]]])
    if len(region_pts):
        area = scale * scale
        rows = [[x, y, float(rng.choice([rng.integers(-3, 9), rng.normal()])),
                 float(rng.choice([-1.0, 0.0, area * rng.uniform(0.001, 0.05)]))] for x, y in region_pts]
        d["regions"] = np.array(rows) if rng.random() < 0.9 else rows
    base = rng.choice(["p", "p", "pc", "", "c"], p=[0.5, 0.2, 0.2, 0.05, 0.05])
    return d, base


def gen_segments(rng):
    n = int(rng.integers(3, 30))
    if rng.random() < 0.4:
        p = rng.integers(0, 6, (n, 2)).astype(float)
        p = np.unique(p, axis=0) if rng.random() < 0.7 else p
    else:
        p = rng.random((n, 2))
    n = len(p)
    if n < 3:
        p = np.vstack([p, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]])
        n = len(p)
    segs = []
    for _ in range(int(rng.integers(1, 12))):
        i, j = rng.integers(0, n, 2)
        if i != j:
            segs.append((int(i), int(j)))
    if rng.random() < 0.5:  # an enclosing box
        lo, hi = p.min(axis=0) - 0.5, p.max(axis=0) + 0.5
        k = len(p)
        p = np.vstack([p, [lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]]])
        segs += [(k, k + 1), (k + 1, k + 2), (k + 2, k + 3), (k + 3, k)]
    if not segs:
        segs = [(0, 1)]
    (p,), _ = transform(rng, p)
    d = {"vertices": as_coords(rng, p), "segments": as_index(rng, segs)}
    if rng.random() < 0.6:
        d["segment_markers"] = as_markers(rng, rng.integers(0, 6, len(segs)))
    _add_vertex_extras(rng, d, len(p))
    return d, rng.choice(["p", "pc"], p=[0.6, 0.4])


def gen_bad(rng):
    d, base = (gen_polygon if rng.random() < 0.5 else gen_points)(rng)
    v = np.array(d["vertices"], dtype=float)
    n = len(v)
    k = rng.choice(["nan", "inf", "seg_range", "seg_negative", "seg_loop", "few", "collinear", "same",
                    "empty", "markers_len", "attr_len", "regions_3col", "hole_nan", "huge", "tiny",
                    "seg_markers_len", "float_segments", "seg_shape", "r_without_triangles"])
    if k in ("nan", "inf"):
        v[rng.integers(0, n), rng.integers(0, 2)] = np.nan if k == "nan" else -np.inf
        d["vertices"] = v
    elif k.startswith("seg_") and k not in ("seg_markers_len", "seg_shape"):
        segs = np.array(d.get("segments", [[0, 1]]), dtype=np.int64).reshape(-1, 2)
        segs[rng.integers(0, len(segs)), rng.integers(0, 2)] = {"seg_range": n + int(rng.integers(0, 3)),
                                                                 "seg_negative": -1, "seg_loop": segs[0, 0]}[k]
        if k == "seg_loop":
            segs[0, 1] = segs[0, 0]
        d["segments"] = segs.astype(np.int32)
        base = "p" + base.replace("p", "")
    elif k == "few":
        d = {"vertices": v[: int(rng.integers(0, 3))]}
    elif k == "collinear":
        t = rng.random(int(rng.integers(3, 10)))
        d = {"vertices": np.column_stack([t, 2 * t + 1])}
    elif k == "same":
        d = {"vertices": np.repeat(v[:1], int(rng.integers(3, 6)), axis=0)}
    elif k == "empty":
        d = {"vertices": np.zeros((0, 2))}
    elif k == "markers_len":
        d["vertex_markers"] = np.zeros((n + 1, 1), np.int32)
    elif k == "attr_len":
        d["vertex_attributes"] = np.zeros((max(n - 1, 0), 1))
    elif k == "regions_3col":
        d["regions"] = np.array([[v[:, 0].mean(), v[:, 1].mean(), 1.0]])
        base = "p" + base.replace("p", "") + "A"
    elif k == "hole_nan":
        d["holes"] = np.array([[np.nan, 0.0]])
        base = "p" + base.replace("p", "")
    elif k == "huge":
        d["vertices"] = v * 1e300
    elif k == "tiny":
        d["vertices"] = v * 1e-300
    elif k == "seg_markers_len":
        if "segments" in d:
            d["segment_markers"] = np.zeros((len(np.asarray(d["segments"])) + 2, 1), np.int32)
    elif k == "float_segments":
        if "segments" in d:
            d["segments"] = np.asarray(d["segments"], dtype=float) + 0.25
    elif k == "seg_shape":
        if "segments" in d:
            d["segments"] = np.asarray(d["segments"]).reshape(-1)[: 3 * (len(np.asarray(d["segments"])) // 2)]
            d["segments"] = np.asarray(d["segments"]).reshape(-1, 3)
    elif k == "r_without_triangles":
        base = "r"
    return d, base, k


def domain_area_scale(d) -> float:
    v = np.array(d["vertices"], dtype=float).reshape(-1, 2)
    if not len(v) or not np.isfinite(v).all():
        return 1.0
    e = np.ptp(v, axis=0)
    return float(max(e[0] * e[1], 1e-300)) or 1.0


def make_case(seed: int, first_pass=None, family: str | None = None):
    """(family, label, dict, switches) for a seed. ``first_pass(d, sw)`` makes the
    previous output for the refine family (returns a dict or None)."""
    rng = np.random.default_rng(seed)
    fam = family or rng.choice(FAMILIES, p=FAMILY_WEIGHTS)
    label = ""
    if fam == "points":
        d, base = gen_points(rng)
    elif fam == "lattice":
        d, base = gen_lattice(rng)
    elif fam == "polygon":
        d, base = gen_polygon(rng)
    elif fam == "segments":
        d, base = gen_segments(rng)
    elif fam == "bad":
        d, base, label = gen_bad(rng)
    else:
        src, _ = (gen_polygon if rng.random() < 0.6 else gen_points)(rng)
        sw1 = str(rng.choice(["p", "pq", "pa" + _num(rng, domain_area_scale(src) / 300, domain_area_scale(src) / 10),
                              "", "c", "pqA", "pA"]))
        if "segments" not in src:
            sw1 = sw1.replace("p", "")
        who = "triangle" if rng.random() < 0.5 else "delmesh"
        prev = first_pass(src, sw1, who) if first_pass is not None else None
        if prev is None or "triangles" not in prev or "vertices" not in prev:
            return fam, f"first pass {sw1!r} failed", None, None
        d = {k: v for k, v in prev.items() if k in ("vertices", "vertex_markers", "vertex_attributes", "triangles",
                                                    "segments", "segment_markers", "holes", "regions",
                                                    "triangle_attributes")}
        m = len(prev["triangles"])
        a = domain_area_scale(src)
        if rng.random() < 0.6:
            t = np.where(rng.random(m) < 0.5, a * rng.uniform(0.002, 0.05, m), rng.choice([-1.0, 0.0], m))
            d["triangle_max_area"] = t.reshape(-1, 1) if rng.random() < 0.8 else t
        if "triangle_attributes" not in d and rng.random() < 0.3:
            d["triangle_attributes"] = rng.integers(0, 3, (m, 1)).astype(float)
        for key in ("segments", "holes", "regions"):
            if key in d and rng.random() < 0.2:
                del d[key]
        label = f"first pass {sw1!r} by {who}"
        base = "r" + str(rng.choice(["", "", "p"]))
    sw = random_switches(rng, str(base), domain_area_scale(d), fam)
    if fam == "refine":
        sw = sw.replace("o2", "")  # (a first pass with -o2 is another case)
    return fam, label, d, sw


# ---------------------------------------------------------------------------
# exact geometry (Python integers: every float is an integer times a power of 2)
# ---------------------------------------------------------------------------


def int_coords(p, with_denominator=False):
    """Exact integer coordinates (x * 2^k for one k): orient/incircle signs are exact."""
    flat = np.asarray(p, dtype=np.float64).reshape(-1).tolist()
    ratios = [float(x).as_integer_ratio() for x in flat]
    den = max((q for _, q in ratios), default=1)
    ints = [n * (den // q) for n, q in ratios]
    pts = list(zip(ints[0::2], ints[1::2]))
    return (pts, den) if with_denominator else pts


def orient(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def incircle(a, b, c, d):
    adx, ady, bdx, bdy, cdx, cdy = a[0] - d[0], a[1] - d[1], b[0] - d[0], b[1] - d[1], c[0] - d[0], c[1] - d[1]
    return ((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy) + (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy)
            + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady))


# ---------------------------------------------------------------------------
# checks of one output
# ---------------------------------------------------------------------------


class Bad(Exception):
    """A failed check: .kind names the check."""

    def __init__(self, kind, detail=""):
        super().__init__(f"{kind}: {detail}")
        self.kind, self.detail = kind, detail


def input_view(d):
    """The input's vertices (float64), segments (list of pairs) and markers, or None
    where a table is malformed."""
    try:
        v = np.array(d["vertices"], dtype=np.float64).reshape(-1, 2)
    except Exception:  # noqa: BLE001
        return None
    segs, smark = [], None
    if d.get("segments") is not None:
        try:
            segs = np.array(d["segments"]).astype(np.int64).reshape(-1, 2).tolist()
        except Exception:  # noqa: BLE001
            segs = []
        if d.get("segment_markers") is not None:
            smark = np.array(d["segment_markers"]).reshape(-1).astype(np.int64).tolist()
    vmark = None
    if d.get("vertex_markers") is not None:
        vmark = np.array(d["vertex_markers"]).reshape(-1).astype(np.int64).tolist()
    return {"v": v, "segs": segs, "smark": smark, "vmark": vmark}


def mesh_view(out):
    """Vertices, corner triangles, and maps the checks share, or None without both keys."""
    if "vertices" not in out or "triangles" not in out:
        return None
    V = np.asarray(out["vertices"], dtype=np.float64)
    T = np.asarray(out["triangles"])
    C = T[:, :3].astype(np.int64)
    keys = [tuple(x) for x in V.tolist()]
    directed = {}
    for t, (a, b, c) in enumerate(C.tolist()):
        for u, w in ((a, b), (b, c), (c, a)):
            directed.setdefault((u, w), []).append(t)
    undirected = defaultdict(list)
    for (u, w), ts in directed.items():
        undirected[(min(u, w), max(u, w))].extend(ts)
    return {"V": V, "T": T, "C": C, "keys": keys, "directed": directed, "undirected": undirected}


def min_angles(V, T):
    """The smallest angle (degrees) of each triangle."""
    p = np.asarray(V, float)[np.asarray(T)[:, :3]]
    out = np.full(len(p), 180.0)
    for k in range(3):
        a, b = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cross = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        out = np.minimum(out, np.degrees(np.arctan2(cross, np.einsum("ij,ij->i", a, b))))
    return out


def float_areas(V, C):
    p = V[C]
    u, w = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])


def on_segment(P, a, b, tol):
    """Is P (float) on the closed segment ab within tol (relative to |ab|)?"""
    ab = b - a
    L2 = float(ab @ ab)
    if L2 == 0:
        return False
    t = float((P - a) @ ab) / L2
    if t < -1e-12 or t > 1 + 1e-12:
        return False
    dist = abs(ab[0] * (P[1] - a[1]) - ab[1] * (P[0] - a[0])) / math.sqrt(L2)
    return dist <= tol * math.sqrt(L2)


def check_output(d, sw, f, out, who="delmesh"):
    """Raise Bad for the first failed check of ``out`` (delmesh's or triangle's)."""
    for k, v in out.items():
        if not isinstance(v, np.ndarray):
            raise Bad("not an array", k)
    mv = mesh_view(out)
    iv = input_view(d)
    if mv is None or iv is None:
        return
    V, T, C = mv["V"], mv["T"], mv["C"]
    nv = len(V)
    if not np.isfinite(V).all():
        raise Bad("non-finite vertex")
    if T.ndim != 2 or T.shape[1] != (6 if f["o2"] else 3):
        raise Bad("triangles shape", str(T.shape))
    if len(T) and (T.min() < 0 or T.max() >= nv):
        raise Bad("triangle index out of range")
    P = int_coords(V)
    for t, (a, b, c) in enumerate(C.tolist()):
        if orient(P[a], P[b], P[c]) <= 0:
            raise Bad("triangle not strictly CCW", f"triangle {t} {(a, b, c)} {V[[a, b, c]].tolist()}")
    if max((len(ts) for ts in mv["directed"].values()), default=1) > 1:
        raise Bad("directed edge used twice (overlap)")
    # a fold: two triangles on the same side of an edge
    for (u, w), ts in mv["undirected"].items():
        if len(ts) > 2:
            raise Bad("edge in more than two triangles", str((u, w)))
    # vertices used: no vertex with the same coordinates used twice
    used = np.unique(C)
    ukeys = [mv["keys"][i] for i in used.tolist()]
    if len(set(ukeys)) != len(ukeys):
        raise Bad("two used vertices at the same place")
    n_in = len(iv["v"])
    if f["j"]:
        if set(np.unique(T).tolist()) != set(range(nv)):
            raise Bad("-j left an unused vertex")
    elif nv < n_in or not np.array_equal(V[:n_in], iv["v"]):
        raise Bad("input vertices renumbered or moved without -j")
    # o2 midpoints
    if f["o2"]:
        for t in T.tolist():
            for k in range(3):
                a, b = t[(k + 1) % 3], t[(k + 2) % 3]
                mid = (V[a] + V[b]) / 2
                if np.abs(V[t[3 + k]] - mid).max() > 1e-12 * max(1.0, np.abs(mid).max()):
                    raise Bad("-o2 node not at the midpoint of the edge opposite its corner", str(t))
    # edges of the mesh
    segs_out = None
    if "segments" in out:
        segs_out = np.asarray(out["segments"]).astype(np.int64).tolist()
        for a, b in segs_out:
            if (min(a, b), max(a, b)) not in mv["undirected"]:
                raise Bad("output segment is not a mesh edge", str((a, b)))
            if who == "delmesh" and (b, a) not in mv["directed"]:
                raise Bad("output segment without the domain on its right", str((a, b)))
    seg_set = {(min(a, b), max(a, b)) for a, b in segs_out} if segs_out is not None else None
    boundary = [e for e, ts in mv["undirected"].items() if len(ts) == 1]
    if seg_set is not None and (f["p"] or f["c"]):
        for e in boundary:
            if e not in seg_set:
                raise Bad("boundary edge is not a segment", str(e))
    # input segments present: every piece between consecutive output vertices on an
    # input segment is an output segment, unless it lies outside the domain
    if f["p"] and segs_out is not None and iv["segs"] and not f["r"]:
        from naive import containing_triangle
        vin = iv["v"]
        corner = np.zeros(nv, bool)
        corner[np.unique(C)] = True
        index_of = defaultdict(list)
        for i, k in enumerate(mv["keys"]):
            index_of[k].append(i)
        for s, (a, b) in enumerate(iv["segs"]):
            if not (0 <= a < n_in and 0 <= b < n_in):
                continue
            pa, pb = vin[a], vin[b]
            ab = pb - pa
            L2 = float(ab @ ab)
            if L2 == 0:
                continue
            whole = {(min(u, w), max(u, w)) for u in index_of.get(tuple(pa.tolist()), ())
                     for w in index_of.get(tuple(pb.tolist()), ())}
            if whole & seg_set:
                continue  # (kept whole; a vertex an ulp off its line is no piece of it)
            t = (V - pa) @ ab / L2
            # (distance from the line: within 1e-9 |ab| plus a few ulps of the coordinates,
            # where crossings and splits put their rounded points)
            dist = np.abs(ab[0] * (V[:, 1] - pa[1]) - ab[1] * (V[:, 0] - pa[0])) / math.sqrt(L2)
            near = 1e-9 * math.sqrt(L2) + 1e-14 * float(np.abs(V).max())
            on = np.flatnonzero((t >= -1e-9) & (t <= 1 + 1e-9) & (dist <= near) & corner)
            stops = sorted([(0.0, None, tuple(pa.tolist())), (1.0, None, tuple(pb.tolist()))]
                           + [(float(t[i]), int(i), mv["keys"][i]) for i in on], key=lambda x: (x[0], x[2]))
            chain = []
            for stop in stops:  # one stop per place, preferring output vertices
                if chain and chain[-1][2] == stop[2]:
                    if chain[-1][1] is None:
                        chain[-1] = stop
                    continue
                chain.append(stop)
            for (_, u, ku), (_, w, kw) in zip(chain, chain[1:]):
                if u is not None and w is not None and (min(u, w), max(u, w)) in seg_set:
                    continue
                mid = ((np.array(ku) + np.array(kw)) / 2)[None, :]
                if containing_triangle(V, C, mid)[0] >= 0:
                    raise Bad("input segment missing", f"segment {s} {(a, b)}: piece {ku} - {kw}")
    # (constrained / conforming) Delaunay
    conforming = f["D"] and not f["Y"] and f["S"] is None  # (-Y keeps segments whole; -S may stop early)
    constrained = seg_set if (seg_set is not None and not conforming) else set()
    if not f["r"] and not f["s"] and len(C) <= 6000 and not (f["p"] and seg_set is None and not f["D"]):
        apex = {}
        for a, b, c in C.tolist():
            apex[(a, b)], apex[(b, c)], apex[(c, a)] = c, a, b
        for (u, w), x in apex.items():
            if u < w:
                y = apex.get((w, u))
                if y is not None and (u, w) not in constrained:
                    if incircle(P[u], P[w], P[x], P[y]) > 0:
                        raise Bad("not (constrained) Delaunay" if not conforming else "-D: not conforming Delaunay",
                                  f"edge {(u, w)}")
    # neighbours
    if "neighbors" in out:
        N = np.asarray(out["neighbors"])
        if N.shape != (len(C), 3):
            raise Bad("neighbors shape", str(N.shape))
        for t, (row, corners) in enumerate(zip(N.tolist(), C.tolist())):
            for k in range(3):
                a, b = corners[(k + 1) % 3], corners[(k + 2) % 3]
                others = [x for x in mv["undirected"][(min(a, b), max(a, b))] if x != t]
                want = others[0] if others else -1
                if row[k] != want:
                    raise Bad("wrong neighbour", f"triangle {t} corner {k}: {row[k]} != {want}")
    # edges and their markers
    seg_marker = {}
    if segs_out is not None and "segment_markers" in out:
        for (a, b), m in zip(segs_out, np.asarray(out["segment_markers"]).reshape(-1).tolist()):
            seg_marker[(min(a, b), max(a, b))] = m
    if "edges" in out:
        E = np.asarray(out["edges"]).astype(np.int64).tolist()
        es = [(min(a, b), max(a, b)) for a, b in E]
        if len(set(es)) != len(es) or set(es) != set(mv["undirected"]):
            raise Bad("edges are not the mesh's edges")
        if "edge_markers" in out:
            em = np.asarray(out["edge_markers"]).reshape(-1).tolist()
            for e, m in zip(es, em):
                if e in seg_marker and m != seg_marker[e]:
                    raise Bad("edge marker differs from its segment's marker", f"{e}: {m} != {seg_marker[e]}")
                if seg_set is not None and e not in seg_set and len(mv["undirected"][e]) == 2 and m != 0:
                    raise Bad("interior non-segment edge with a nonzero marker", f"{e}: {m}")
                if len(mv["undirected"][e]) == 1 and m == 0 and not (f["r"] and seg_set is None):
                    raise Bad("boundary edge with marker 0", str(e))
    # segment markers: a piece of one input segment with a nonzero marker keeps it
    if seg_marker and iv["segs"] and iv["smark"] is not None and f["p"] and not f["r"]:
        vin = iv["v"]
        for (a, b), m in seg_marker.items():
            hosts = {iv["smark"][s] for s, (x, y) in enumerate(iv["segs"])
                     if 0 <= x < n_in and 0 <= y < n_in and s < len(iv["smark"])
                     and on_segment(V[a], vin[x], vin[y], 1e-9) and on_segment(V[b], vin[x], vin[y], 1e-9)}
            if len(hosts) == 1:
                h = hosts.pop()
                if h != 0 and m != h:
                    raise Bad("segment marker differs from its input segment's", f"{(a, b)}: {m} != {h}")
    # vertex markers: input vertices with a nonzero marker keep it
    if "vertex_markers" in out and iv["vmark"] is not None and not f["j"] and not f["r"]:
        vm = np.asarray(out["vertex_markers"]).reshape(-1).tolist()
        for i in range(min(n_in, len(vm), len(iv["vmark"]))):
            if iv["vmark"][i] != 0 and vm[i] != iv["vmark"][i]:
                raise Bad("input vertex marker changed", f"vertex {i}: {vm[i]} != {iv['vmark'][i]}")
    if "vertex_markers" in out:
        vm = np.asarray(out["vertex_markers"]).reshape(-1)
        bverts = {v for e in boundary for v in e}
        if any(vm[v] == 0 for v in bverts) and not f["r"]:
            raise Bad("boundary vertex with marker 0")
    # -r: delmesh keeps the edges between input triangles of different attributes, so
    # each attribute keeps its area
    if who == "delmesh" and f["r"] and "triangle_attributes" in out and d.get("triangle_attributes") is not None:
        try:
            tin = np.array(d["triangles"]).astype(np.int64)[:, :3]
            ain = np.array(d["triangle_attributes"], float).reshape(len(tin), -1)
        except Exception:  # noqa: BLE001
            tin = None
        if tin is not None:
            want, got = defaultdict(float), defaultdict(float)
            for t, a in zip(float_areas(iv["v"], tin).tolist(), map(tuple, ain.tolist())):
                want[a] += t
            for t, a in zip(float_areas(V, C).tolist(), map(tuple, np.asarray(out["triangle_attributes"]).tolist())):
                got[a] += t
            tot = sum(want.values()) or 1.0
            for a in set(want) | set(got):
                if abs(want[a] - got[a]) > 1e-9 * tot:
                    raise Bad("-r: a triangle attribute's area changed", f"{a}: {got[a]} vs input {want[a]}")
    # area bound
    if (f["a_fixed"] is not None and f["a_fixed"] > 0 and len(C) and f["S"] is None and not f["Y"]
            and not exponent_note(sw)):  # (delmesh reads "a1e-3" as 0.001, Triangle as a1 e -3)
        areas = float_areas(V, C)
        if areas.max() > f["a_fixed"] * (1 + 1e-9):
            raise Bad("-a bound exceeded", f"{areas.max()} > {f['a_fixed']}")
    # -YY: no Steiner point on any segment
    if f["Y"] >= 2 and not f["s"] and segs_out is not None and iv["segs"] and f["p"] and not f["r"]:
        inkeys = set(map(tuple, iv["v"].tolist()))
        if not crossing_input(iv):  # (crossings make new vertices on segments)
            for a, b in segs_out:
                if mv["keys"][a] not in inkeys or mv["keys"][b] not in inkeys:
                    raise Bad("-YY split a segment", str((a, b)))
    # -S: at most that many Steiner points (without crossings, without o2 nodes)
    if f["S"] is not None and not f["o2"] and not f["j"]:
        added = len(np.unique(C)) - len(set(map(tuple, iv["v"].tolist())))
        if added > f["S"] and not crossing_input(iv):
            raise Bad("-S limit exceeded", f"{added} > {f['S']}")


def crossing_input(iv) -> bool:
    """Do two input segments cross or overlap (other than at shared endpoints)?"""
    v, segs = iv["v"], [s for s in iv["segs"] if 0 <= s[0] < len(iv["v"]) and 0 <= s[1] < len(iv["v"])]
    if len(segs) < 2:
        return False
    P = int_coords(v)
    for i in range(len(segs)):
        a, b = segs[i]
        for j in range(i + 1, len(segs)):
            c, e = segs[j]
            if len({P[a], P[b]} & {P[c], P[e]}) == 2:
                return True  # the same segment twice
            o1, o2 = orient(P[a], P[b], P[c]), orient(P[a], P[b], P[e])
            o3, o4 = orient(P[c], P[e], P[a]), orient(P[c], P[e], P[b])
            if o1 == o2 == 0:  # collinear: overlap beyond a shared endpoint?
                key = (lambda p: p) if P[a][0] != P[b][0] else (lambda p: (p[1], p[0]))
                lo1, hi1 = sorted([key(P[a]), key(P[b])])
                lo2, hi2 = sorted([key(P[c]), key(P[e])])
                if max(lo1, lo2) < min(hi1, hi2):
                    return True
                continue
            if (o1 * o2 <= 0) and (o3 * o4 <= 0):
                shared = {P[a], P[b]} & {P[c], P[e]}
                if not shared:
                    return True
    # a vertex in the interior of a segment also splits it
    for a, b in segs:
        for k in range(len(P)):
            if P[k] in (P[a], P[b]) or orient(P[a], P[b], P[k]) != 0:
                continue
            if min(P[a], P[b]) < P[k] < max(P[a], P[b]):
                return True
    return False


# ---------------------------------------------------------------------------
# comparing with PyPI triangle
# ---------------------------------------------------------------------------


def input_tag(iv) -> str:
    """The input's most notable degeneracy, for the discrepancy classes: duplicate
    vertices, repeated segments, overlapping or crossing segments."""
    if iv is None:
        return ""
    keys = list(map(tuple, iv["v"].tolist()))
    if len(set(keys)) != len(keys):
        return " [duplicate vertices]"
    segs = [s for s in iv["segs"] if 0 <= s[0] < len(keys) and 0 <= s[1] < len(keys)]
    und = [frozenset((keys[a], keys[b])) for a, b in segs]
    if len(set(und)) != len(und):
        return " [repeated segments]"
    if crossing_input(iv):
        return " [crossing or overlapping segments]"
    return ""


def vertices_on_differing_segments(iv) -> set:
    """Input vertices (by coordinates) that end segments with different nonzero markers."""
    if iv is None or iv["smark"] is None:
        return set()
    seen = defaultdict(set)
    keys = list(map(tuple, iv["v"].tolist()))
    for (a, b), m in zip(iv["segs"], iv["smark"]):
        if 0 <= a < len(keys) and 0 <= b < len(keys) and m != 0:
            seen[keys[a]].add(m)
            seen[keys[b]].add(m)
    return {k for k, ms in seen.items() if len(ms) > 1}


def steiner_free(out, iv, f):
    """Are the output's corner vertices all input vertices (no Steiner point)?"""
    if "triangles" not in out:
        return None
    C = np.asarray(out["triangles"])[:, :3]
    if "vertices" in out:
        V = np.asarray(out["vertices"], dtype=float)
        inkeys = set(map(tuple, iv["v"].tolist()))
        return all(tuple(V[i].tolist()) in inkeys for i in np.unique(C).tolist())
    return int(C.max(initial=-1)) < len(iv["v"])


def is_unique(mv, seg_set, f):
    """Every interior edge that is no segment strictly locally Delaunay (exact)."""
    P = int_coords(mv["V"])
    apex = {}
    for a, b, c in mv["C"].tolist():
        apex[(a, b)], apex[(b, c)], apex[(c, a)] = c, a, b
    constrained = seg_set if not f["D"] else set()
    for (u, w), x in apex.items():
        if u < w and (u, w) not in constrained:
            y = apex.get((w, u))
            if y is not None and incircle(P[u], P[w], P[x], P[y]) == 0:
                return False
    return True


def keyed(out, mv):
    """Coordinate-keyed views of an output: vertex markers, segments with markers,
    edges with markers, triangles with attributes."""
    K = mv["keys"]
    res = {}
    if "vertex_markers" in out:
        vm = defaultdict(set)
        for k, m in zip(K, np.asarray(out["vertex_markers"]).reshape(-1).tolist()):
            vm[k].add(m)
        res["vertex_markers"] = vm
    if "vertex_attributes" in out:
        va = defaultdict(set)
        for k, a in zip(K, np.asarray(out["vertex_attributes"]).tolist()):
            va[k].add(tuple(a))
        res["vertex_attributes"] = va
    for key, mk in (("segments", "segment_markers"), ("edges", "edge_markers")):
        if key in out:
            S = np.asarray(out[key]).astype(np.int64).tolist()
            ms = np.asarray(out[mk]).reshape(-1).tolist() if mk in out else [None] * len(S)
            res[key] = {frozenset((K[a], K[b])): m for (a, b), m in zip(S, ms)}
            if key == "segments":  # (the direction of a boundary segment is defined)
                res["directed_segments"] = {(K[a], K[b]) for a, b in S
                                            if len(mv["undirected"].get((min(a, b), max(a, b)), ())) == 1}
    ta = np.asarray(out["triangle_attributes"]).tolist() if "triangle_attributes" in out else None
    tris = {}
    for t, corners in enumerate(mv["C"].tolist()):
        tris[frozenset(K[c] for c in corners)] = tuple(ta[t]) if ta is not None else None
    res["triangles"] = tris
    if "neighbors" in out:
        keys_t = [frozenset(K[c] for c in corners) for corners in mv["C"].tolist()]
        rel = set()
        for t, (corners, row) in enumerate(zip(mv["C"].tolist(), np.asarray(out["neighbors"]).tolist())):
            for c, u in zip(corners, row):
                rel.add((keys_t[t], K[c], keys_t[u] if u >= 0 else None))
        res["neighbors"] = rel
    # twice the area per triangle attribute, exactly
    P, den = int_coords(mv["V"], with_denominator=True)
    per = defaultdict(int)
    for t, (a, b, c) in enumerate(mv["C"].tolist()):
        per[tuple(ta[t]) if ta is not None else ()] += orient(P[a], P[b], P[c])
    res["area"] = {k: Fraction(v, den * den) for k, v in per.items()}
    return res


def same_values(a: set, b: set) -> bool:
    """One marker (exactly) or one attribute row (to 1e-9: interpolated at Steiner points)."""
    (x,), (y,) = a, b
    if not isinstance(x, tuple):
        return x == y
    x, y = np.array(x, float), np.array(y, float)
    return x.shape == y.shape and bool(np.allclose(x, y, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(y).max(initial=0))))


def compare(d, sw, f, ref, ours, problems):
    """Append (severity, class, detail) for each difference between triangle's and delmesh's outputs."""
    iv = input_view(d)
    tag = input_tag(iv)
    if f["r"] and not f["p"] and d.get("segments") is not None:
        tag += " [-r without -p, the dict has segments]"
    if set(ours) != set(ref):
        problems.append((3, f"keys differ: delmesh has {sorted(set(ours) - set(ref))}, "
                            f"triangle has {sorted(set(ref) - set(ours))}", ""))
    sf_ref, sf_ours = steiner_free(ref, iv, f), steiner_free(ours, iv, f)
    exact_counts = bool(sf_ref and sf_ours)
    for key in sorted(set(ours) & set(ref)):
        a, b = ours[key], ref[key]
        if not isinstance(a, np.ndarray):
            continue
        if a.dtype != b.dtype:
            problems.append((3, f"dtype differs: {key} ({a.dtype} vs triangle's {b.dtype})", ""))
        if a.ndim != b.ndim or a.shape[1:] != b.shape[1:]:
            problems.append((3, f"shape differs: {key} (columns/ndim)", f"{a.shape} vs {b.shape}"))
        elif a.shape[0] != b.shape[0] and exact_counts and key not in ("holes", "regions"):
            problems.append((3, f"row count differs without Steiner points: {key}" + tag, f"{a.shape} vs {b.shape}"))
        elif key in ("holes", "regions") and a.shape != b.shape:
            problems.append((3, f"shape differs: {key}", f"{a.shape} vs {b.shape}"))
    if sf_ref is not None and sf_ours is not None and sf_ref != sf_ours:
        who = "delmesh" if sf_ref else "triangle"
        problems.append((4 if f["refining"] else 1,
                         f"only {who} adds Steiner points"
                         + ("" if f["refining"] else " (no refinement switch)") + tag, ""))
    if f["q"] is not None and 0 < f["q"] < 60 and "vertices" in ref and "vertices" in ours and \
            "triangles" in ref and "triangles" in ours:
        b1 = int((min_angles(ours["vertices"], ours["triangles"]) < f["q"] - 1e-6).sum())
        b2 = int((min_angles(ref["vertices"], ref["triangles"]) < f["q"] - 1e-6).sum())
        if b1 > b2:
            problems.append((4, "more triangles below the -q angle than triangle's"
                             + (" (with -Y/-YY)" if f["Y"] else "")
                             + (" (with -S)" if f["S"] is not None else ""), f"{b1} vs triangle's {b2}"))
    if "triangles" in ref and "triangles" in ours and not exact_counts:
        n1, n2 = len(ours["triangles"]), len(ref["triangles"])
        if max(n1, n2) > 1.10 * min(n1, n2) and abs(n1 - n2) > 2:
            problems.append((4, "triangle count differs by more than 10%" + (" (-r)" if f["r"] else ""),
                             f"{n1} vs triangle's {n2}"))
    for key in ("holes", "regions"):
        if key in ref and key in ours and ref[key].shape == ours[key].shape:
            if not np.array_equal(ref[key], ours[key], equal_nan=True):
                problems.append((3, f"{key} not passed through as triangle does", ""))
    mr, mo = mesh_view(ref), mesh_view(ours)
    if mr is None or mo is None:
        return
    n_in = len(iv["v"])
    if exact_counts and not f["j"] and not np.array_equal(ours["vertices"][:n_in], ref["vertices"][:n_in]):
        problems.append((1, "input vertices differ without Steiner points", ""))
    kr, ko = keyed(ref, mr), keyed(ours, mo)
    # domain area (per attribute; exact, equal without Steiner points)
    tot = abs(sum(kr["area"].values())) or 1
    Vr = np.asarray(ref["vertices"], float)
    reach = float(np.abs(Vr).max(initial=0)) * float(np.ptp(Vr, axis=0).max(initial=0)) if len(Vr) else 0.0
    # (Steiner points on a boundary segment are rounded off its line: an ulp of the
    # coordinates times the domain's size, per point)
    slack = 1e-9 * tot + 1e-13 * reach * max(1, len(Vr) - n_in)
    for attr in set(kr["area"]) | set(ko["area"]):
        x, y = ko["area"].get(attr, 0), kr["area"].get(attr, 0)
        if abs(x - y) > (0 if exact_counts else slack):
            x, y = float(x), float(y)
            if attr == ():
                problems.append((1, "area of the mesh differs" + tag + (" (-r)" if f["r"] else ""),
                                 f"{x} vs triangle's {y}"))
            elif f["r"]:  # (delmesh keeps each input attribute's area: checked by itself)
                problems.append((4, "area per triangle attribute differs (-r: triangle's attributes move with flips)",
                                 f"attribute {attr}: {x} vs triangle's {y}"))
            else:
                problems.append((1, "area per triangle attribute differs" + tag,
                                 f"attribute {attr}: {x} vs triangle's {y}"))
            break
    # common vertices: markers and attributes
    inkeys = set(map(tuple, iv["v"].tolist()))
    shared = vertices_on_differing_segments(iv)
    used_keys = {mo["keys"][i] for i in np.unique(mo["C"]).tolist()}
    for key in ("vertex_markers", "vertex_attributes"):
        if key in kr and key in ko:
            for k, ms in ko[key].items():
                if key == "vertex_attributes" and k not in inkeys:
                    continue  # (interpolated at Steiner points from whichever triangle holds them)
                if k in kr[key] and len(ms) == 1 and len(kr[key][k]) == 1 and not same_values(ms, kr[key][k]):
                    where = "an input vertex" if k in inkeys else "a Steiner vertex"
                    if key == "vertex_markers" and k in shared:
                        where = "an input vertex where segments with different markers meet"
                    if k not in used_keys:
                        where += " (unused by the triangles)"
                    problems.append((1, f"{key} differ at {where}" + tag + (" (-r)" if f["r"] else ""),
                                     f"at {k}: {ms} vs triangle's {kr[key][k]}"))
                    break
    # common segments / edges: markers
    for key in ("segments", "edges"):
        if key in kr and key in ko:
            for e, m in ko[key].items():
                if e in kr[key] and m != kr[key][e]:
                    problems.append((1, f"{key[:-1]} markers differ on a common {key[:-1]}" + tag
                                     + (" (-r)" if f["r"] else ""),
                                     f"{sorted(e)}: {m} vs triangle's {kr[key][e]}"))
                    break
    # common triangles: attributes
    for t, a in ko["triangles"].items():
        if t in kr["triangles"] and a != kr["triangles"][t]:
            problems.append((1, "triangle attributes differ on a common triangle" + (" (-r)" if f["r"] else ""),
                             f"{a} vs triangle's {kr['triangles'][t]}"))
            break
    if not exact_counts:
        return
    def undirected(out):
        return {(min(a, b), max(a, b)) for a, b in np.asarray(out.get("segments", np.zeros((0, 2)))).tolist()}

    seg_set = undirected(ours)
    if "segments" in ko and "segments" in kr and set(ko["segments"]) != set(kr["segments"]):
        problems.append((1, "segments differ without Steiner points" + tag, ""))
    if not (is_unique(mo, seg_set, f) and is_unique(mr, undirected(ref), f)):
        return
    if set(ko["triangles"]) != set(kr["triangles"]):
        problems.append((1, "different triangles where the result is unique" + (" (-r)" if f["r"] else ""),
                         f"{len(set(ko['triangles']) - set(kr['triangles']))} of {len(ko['triangles'])} differ"))
        return
    if "directed_segments" in ko and "directed_segments" in kr and ko["directed_segments"] != kr["directed_segments"]:
        problems.append((3, "boundary segment directions differ (unique result)", ""))
    if "edges" in ko and "edges" in kr and set(ko["edges"]) != set(kr["edges"]):
        problems.append((1, "edges differ (unique result)", ""))
    if "neighbors" in ko and "neighbors" in kr and ko["neighbors"] != kr["neighbors"]:
        problems.append((1, "neighbors differ (unique result)", ""))


# ---------------------------------------------------------------------------
# one case
# ---------------------------------------------------------------------------


def normalize(msg: str) -> str:
    """A message with its numbers and quoted parts blanked, for grouping."""
    msg = re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", msg)
    msg = re.sub(r"\(?-?\d[\d.e+-]*\)?", "#", msg)
    return msg[:110]


TRIANGLE_SWITCHES = set("prqaAcDjevngBPNEIOXzoYSiFlsCQVuh0123456789.")


def exponent_note(sw: str) -> str:
    return " (exponent in the switches)" if re.search(r"[qaS][0-9.]*[0-9.]e[-+]?[0-9]", sw) else ""


def input_problem(d, sw) -> str:
    """Why the input is bad in a way delmesh documents it rejects (so a clear error is
    the intended answer), or ''."""
    bad_sw = set(sw) - TRIANGLE_SWITCHES
    if bad_sw:
        return f"unknown switch characters {''.join(sorted(bad_sw))!r}"
    f = parse_switches(sw)
    if f["q"] is not None and not 0 <= f["q"] < 60:
        return "minimum angle out of range"
    if f["a_fixed"] is not None and f["a_fixed"] <= 0:
        return "area bound not positive"
    if re.search(r"o[^2]|o$", sw):
        return "o without 2"
    if f["Y"] > 2:
        return "Y given more than twice"
    try:
        v = np.array(d["vertices"], dtype=np.float64)
    except Exception:  # noqa: BLE001
        return "vertices not a table of numbers"
    if v.ndim != 2 or v.shape[1] != 2:
        return "vertices not (n, 2)"
    if not np.isfinite(v).all():
        return "non-finite vertex"
    nz = np.abs(v[v != 0])
    if len(nz) and (nz.max() > 1e150 or nz.min() < 1e-150):
        return "coordinates beyond exact range"
    for key in ("holes", "regions"):
        if d.get(key) is not None:
            try:
                a = np.array(d[key], dtype=np.float64)
            except Exception:  # noqa: BLE001
                return f"{key} not numbers"
            if a.size and (a.ndim != 2 or a.shape[1] != (2 if key == "holes" else 4)):
                return f"{key} of the wrong shape"
            if not np.isfinite(a).all():
                return f"non-finite {key}"
    n = len(v)
    for key, side in (("segments", ("segment_markers",)), ("triangles", ("triangle_attributes", "triangle_max_area"))):
        if d.get(key) is None:
            continue
        a = np.array(d[key])
        if a.size and (a.ndim != 2 or a.shape[1] not in ((2,) if key == "segments" else (3, 6))):
            return f"{key} of the wrong shape"
        if a.size and a.dtype.kind == "f" and not np.all(a == np.round(a)):
            return f"non-integer {key}"
        if a.size and (a.min() < 0 or a.max() >= n):
            return f"{key} index out of range"
        for sk in side:
            if d.get(sk) is not None and len(np.array(d[sk])) != len(a):
                return f"{sk} of the wrong length"
    for sk in ("vertex_markers", "vertex_attributes"):
        if d.get(sk) is not None and len(np.array(d[sk])) != n:
            return f"{sk} of the wrong length"
    if f["r"] and d.get("triangles") is None:
        return "-r without triangles"
    P = sorted(set(int_coords(v)))
    if len(P) < 3:
        return "fewer than 3 distinct vertices"
    if all(orient(P[0], P[1], p) == 0 for p in P[2:]):
        return "all vertices collinear"
    return ""


def judge(d, sw, ref, ours):
    """(problems, outcome): problems a list of (severity, class, detail); outcome a
    short word for the tally of non-discrepancies."""
    f = parse_switches(sw)
    problems = []
    rs, os_ = ref[0], ours[0]
    ref_valid = None
    if rs == "ok":
        try:
            check_output(d, sw, f, ref[1], "triangle")
            ref_valid = True
        except Bad as exc:
            ref_valid = exc.kind
        except Exception as exc:  # noqa: BLE001 (garbage indices and such)
            ref_valid = f"unreadable ({type(exc).__name__})"
    if os_ in ("crash", "hang"):
        problems.append((1, f"delmesh {os_}es" if os_ == "crash" else "delmesh hangs", ours[1].get("message", "")))
        return problems, "delmesh-" + os_
    if os_ == "raise":
        info = ours[1]
        clear = info["valueerror"] and info["module"].startswith("delmesh") and info["type"] != "InternalError"
        cls = f"{info['type']}: {normalize(info['message'])}"
        if not clear:
            problems.append((2,
                             f"delmesh raises an unclear {cls}", info["message"][:200] + "\n" + info["where"]))
            return problems, "unclear-raise"
        bad = input_problem(d, sw)
        if bad:
            return problems, f"clear error for bad input ({bad}), triangle {rs if rs != 'ok' else 'returns'}"
        if rs == "ok" and ref_valid is True:
            empty = len(ref[1].get("triangles", ())) == 0
            problems.append((2, f"delmesh raises where triangle returns a valid {'empty ' if empty else ''}"
                                f"result{exponent_note(sw)}: {cls}", info["message"][:200]))
            return problems, "raise-vs-valid"
        if rs == "ok":
            return problems, f"raise vs triangle invalid ({ref_valid}): {cls}"
        return problems, f"raise vs triangle {rs}: {cls}"
    # delmesh returned
    out = ours[1]
    refinement_warned = any(w.startswith("RefinementWarning") for w in ours[2])
    try:
        check_output(d, sw, f, out)
    except Bad as exc:
        if exc.kind == "-a bound exceeded" and refinement_warned:
            problems.append((4, "-a bound not met, with a RefinementWarning", exc.detail))
        else:
            problems.append((1, f"delmesh output invalid: {exc.kind}"
                             + (" (with a RefinementWarning)" if refinement_warned else ""), exc.detail))
    except Exception as exc:  # noqa: BLE001
        problems.append((1, f"delmesh output unreadable: {type(exc).__name__}", str(exc)[:200]))
    if rs == "ok" and input_problem(d, sw) == "coordinates beyond exact range":
        return problems, "delmesh returns for coordinates beyond exact range"
    if rs == "ok":
        differences = []
        try:
            compare(d, sw, f, ref[1], out, differences)
        except Exception as exc:  # noqa: BLE001
            differences.append((1, f"comparison failed: {type(exc).__name__}", traceback.format_exc()[-600:]))
        if ref_valid is not True:
            # triangle's output is invalid: comparing with it says nothing
            return problems, f"delmesh returns, triangle's output invalid ({ref_valid})"
        note = exponent_note(sw)
        return problems + [(sv, c + note, x) for sv, c, x in differences], "both ok"
    if rs == "raise":
        return problems, f"delmesh returns where triangle raises {ref[1]['type']}"
    return problems, f"delmesh returns where triangle {'crashes' if rs == 'crash' else 'hangs'}"


# ---------------------------------------------------------------------------
# printing cases
# ---------------------------------------------------------------------------


def py_literal(v) -> str:
    if isinstance(v, np.ndarray):
        return f"np.array({v.tolist()!r}, dtype=np.{v.dtype.name})".replace("nan", "np.nan").replace("inf", "np.inf")
    return repr(v).replace("nan", "np.nan").replace("inf", "np.inf")


def case_code(d, sw) -> str:
    lines = ["d = {"] + [f"    {k!r}: {py_literal(v)}," for k, v in d.items()] + ["}", f"sw = {sw!r}"]
    return "\n".join(lines)


def describe(status) -> str:
    s, x, w = status
    if s == "ok":
        return "returns " + ", ".join(f"{k}{list(v.shape)}:{v.dtype}" for k, v in x.items()) + (
            f"; warns {w}" if w else "")
    if s == "raise":
        return f"raises {x['module']}.{x['type']}: {x['message'][:200]}"
    return f"{s}: {x.get('message', '')} {x.get('output', '')}"


# ---------------------------------------------------------------------------
# the campaign
# ---------------------------------------------------------------------------


class Runner:
    def __init__(self, ref_timeout=5.0, ours_timeout=60.0):
        self.tri = Worker("triangle", ref_timeout, 30.0)
        self.dm = Worker("delmesh", ours_timeout, 600.0)

    def both(self, d, sw):
        self.dm.submit(d, sw)
        self.tri.submit(d, sw)
        return self.tri.result(), self.dm.result()

    def first_pass(self, d, sw, who):
        w = self.tri if who == "triangle" else self.dm
        w.submit(d, sw)
        r = w.result()
        if r[0] != "ok" and who == "triangle":
            self.dm.submit(d, sw)
            r = self.dm.result()
        return r[1] if r[0] == "ok" else None

    def case(self, seed, family=None):
        fam, label, d, sw = make_case(seed, self.first_pass, family)
        if d is None:
            return fam, label, None, None, None, None, [], "skipped"
        ref, ours = self.both(d, sw)
        problems, outcome = judge(d, sw, ref, ours)
        return fam, label, d, sw, ref, ours, problems, outcome

    def stop(self):
        self.tri.stop()
        self.dm.stop()


def signature(problems):
    return sorted({(s, c) for s, c, _ in problems})


def shrink(runner, d, sw, target, budget=400):
    """Greedy reduction of (d, sw) keeping the discrepancy class ``target``."""
    def still(d2, sw2):
        try:
            ref, ours = runner.both(d2, sw2)
            problems, _ = judge(d2, sw2, ref, ours)
        except Exception:  # noqa: BLE001
            return False
        return target in signature(problems)

    def drop_vertex(d0, i):
        d2 = dict(d0)
        v = np.asarray(d0["vertices"])
        if len(v) <= 3:
            return None
        d2["vertices"] = type_like(d0["vertices"], np.delete(v, i, axis=0))
        for key in ("vertex_markers", "vertex_attributes"):
            if key in d0:
                a = np.asarray(d0[key])
                if len(a) == len(v):
                    d2[key] = type_like(d0[key], np.delete(a, i, axis=0))
        for key, side in (("segments", ("segment_markers",)),
                          ("triangles", ("triangle_attributes", "triangle_max_area"))):
            if key in d0:
                s = np.asarray(d0[key])
                if s.ndim != 2:
                    continue
                keep = ~(s == i).any(axis=1)
                s2 = s[keep]
                s2 = np.where(s2 > i, s2 - 1, s2).astype(s.dtype)
                d2[key] = type_like(d0[key], s2)
                for sk in side:
                    if sk in d0 and len(np.asarray(d0[sk])) == len(s):
                        d2[sk] = type_like(d0[sk], np.asarray(d0[sk])[keep])
        return d2

    def drop_row(d0, key, i, side=()):
        d2 = dict(d0)
        a = np.asarray(d0[key])
        if len(a) <= 1:
            d2.pop(key)
            for sk in side:
                d2.pop(sk, None)
            return d2
        d2[key] = type_like(d0[key], np.delete(a, i, axis=0))
        for sk in side:
            if sk in d0 and len(np.asarray(d0[sk])) == len(a):
                d2[sk] = type_like(d0[sk], np.delete(np.asarray(d0[sk]), i, axis=0))
        return d2

    tries = 0
    changed = True
    while changed and tries < budget:
        changed = False
        # switches, one token at a time
        toks = re.findall(r"o2|[a-zA-Z][0-9.]*|.", sw)
        for k in range(len(toks)):
            sw2 = "".join(toks[:k] + toks[k + 1:])
            tries += 1
            if still(d, sw2):
                sw, changed = sw2, True
                break
        if changed:
            continue
        for key in [k for k in d if k not in ("vertices",)]:
            d2 = dict(d)
            d2.pop(key)
            if key == "segments":
                d2.pop("segment_markers", None)
            tries += 1
            if still(d2, sw):
                d, changed = d2, True
                break
        if changed:
            continue
        for key, side in (("segments", ("segment_markers",)), ("holes", ()), ("regions", ())):
            if key in d:
                for i in reversed(range(len(np.asarray(d[key])))):
                    d2 = drop_row(d, key, i, side)
                    tries += 1
                    if still(d2, sw):
                        d, changed = d2, True
                        break
                    if tries >= budget:
                        break
            if changed:
                break
        if changed:
            continue
        n = len(np.asarray(d["vertices"]))
        for i in reversed(range(n)):
            d2 = drop_vertex(d, i)
            if d2 is None:
                break
            tries += 1
            if still(d2, sw):
                d, changed = d2, True
                break
            if tries >= budget:
                break
    return d, sw


def type_like(orig, arr):
    return arr.tolist() if isinstance(orig, list) else arr


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--cases", type=int, default=10**9)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--family", choices=FAMILIES)
    ap.add_argument("--seed", type=int, help="run one case and print it in detail")
    ap.add_argument("--shrink", action="store_true", help="with --seed: reduce the case")
    ap.add_argument("--ref-timeout", type=float, default=5.0)
    ap.add_argument("--timeout", type=float, default=60.0, help="delmesh's deadline per case (s)")
    ap.add_argument("--quiet", action="store_true", help="no line per discrepancy")
    args = ap.parse_args(argv)
    np.set_printoptions(precision=17, linewidth=150)
    runner = Runner(args.ref_timeout, args.timeout)
    try:
        if args.seed is not None:
            return one(runner, args)
        return campaign(runner, args)
    finally:
        runner.stop()


def one(runner, args):
    fam, label, d, sw, ref, ours, problems, outcome = runner.case(args.seed, args.family)
    print(f"seed {args.seed}: family {fam} {label}")
    if d is None:
        print("skipped:", label)
        return 0
    print(case_code(d, sw))
    print("triangle:", describe(ref))
    print("delmesh: ", describe(ours))
    print("outcome: ", outcome)
    for s, c, x in sorted(problems):
        print(f"  [{s}] {c}  {x}")
    if args.shrink and problems:
        for target in signature(problems):
            d2, sw2 = shrink(runner, d, sw, target)
            ref, ours = runner.both(d2, sw2)
            print(f"\nshrunk for [{target[0]}] {target[1]}:")
            print(case_code(d2, sw2))
            print("triangle:", describe(ref))
            print("delmesh: ", describe(ours))
    return 1 if problems else 0


def campaign(runner, args):
    t0 = time.monotonic()
    classes = defaultdict(list)  # (severity, class) -> [(size, seed, detail)]
    outcomes = Counter()
    outcome_seeds = defaultdict(list)
    families = Counter()
    warned = Counter()
    n = 0
    seed = args.first_seed
    rerun = f"python {sys.argv[0]}" + (f" --family {args.family}" if args.family else "")
    while n < args.cases and time.monotonic() - t0 < 60 * args.minutes:
        try:
            fam, label, d, sw, ref, ours, problems, outcome = runner.case(seed, args.family)
        except Exception:  # noqa: BLE001 (a bug of this script: say so and go on)
            print(f"seed {seed}: fuzz script error\n{traceback.format_exc()}", flush=True)
            outcomes["script error"] += 1
            seed += 1
            n += 1
            continue
        n += 1
        families[fam] += 1
        outcomes[outcome] += 1
        if len(outcome_seeds[outcome]) < 3:
            outcome_seeds[outcome].append(seed)
        if ours is not None:
            for w in ours[2]:
                warned[w.split(":")[0]] += 1
        if problems:
            size = len(np.asarray(d["vertices"])) if d is not None and "vertices" in d else 0
            for s, c, x in problems:
                classes[(s, c)].append((size, seed, sw, x))
            if not args.quiet:
                worst = min(problems)
                print(f"seed {seed} [{fam}] sw={sw!r} n={size}: [{worst[0]}] {worst[1]}"
                      + (f" (+{len(problems) - 1} more)" if len(problems) > 1 else "")
                      + f"   rerun: {rerun} --seed {seed}", flush=True)
        if n % 250 == 0:
            print(f"... {n} cases, {time.monotonic() - t0:.0f} s, {sum(len(v) for v in classes.values())} "
                  f"discrepancies in {len(classes)} classes; restarts: triangle {runner.tri.restarts}, "
                  f"delmesh {runner.dm.restarts}", flush=True)
        seed += 1
    dt = time.monotonic() - t0
    print(f"\n=== {n} cases (seeds {args.first_seed}..{seed - 1}) in {dt:.0f} s; child restarts: "
          f"triangle {runner.tri.restarts}, delmesh {runner.dm.restarts}")
    print("families: " + ", ".join(f"{k} {v}" for k, v in sorted(families.items())))
    print("\noutcomes:")
    for k, v in outcomes.most_common():
        print(f"  {v:6d}  {k}   (seeds {', '.join(map(str, outcome_seeds[k]))})")
    print("\ndelmesh warnings (cases): " + ", ".join(f"{k} {v}" for k, v in warned.most_common()))
    print("\ndiscrepancy classes (severity, class, cases, smallest case):")
    if not classes:
        print("  none")
    for (s, c), rows in sorted(classes.items(), key=lambda kv: (kv[0][0], -len(kv[1]))):
        size, sd, sw, x = min(rows)
        print(f"  [{s}] {c}\n        {len(rows)} cases; smallest: seed {sd} sw={sw!r} n={size}  {str(x)[:150]!s}")
        print(f"        rerun: {rerun} --seed {sd}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
