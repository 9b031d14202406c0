"""Point-set Delaunay: delmesh vs Triangle (PyPI `triangle`, switch Q) vs scipy/Qhull.

Same data, same process, after JIT warm-up; each case runs several times and the table
shows median times and the median of the per-run ratios to Triangle (this machine is
shared and noisy, so ratios measured side by side are what to quote). Also measures:
peak memory at 1e6 points (each method in a fresh subprocess, ru_maxrss growth). Start-up
(first runs, fresh processes) is bench/bench_startup.py's.

    python bench/bench_delaunay.py            # full table (a few minutes)
    python bench/bench_delaunay.py --quick    # smaller sizes, fewer repeats
"""
from __future__ import annotations

import os

# Warm speed is the compiled kernels' speed (a process otherwise runs its small calls
# interpreted, for up to a few seconds: delmesh/kernels/_engine.py).
os.environ.setdefault("DELMESH_ENGINE", "compiled")

import argparse
import statistics
import subprocess
import sys
import textwrap
import time

import numpy as np


def cases(quick: bool):
    rng = np.random.default_rng(2026)
    sizes = [10_000, 100_000] if quick else [10_000, 100_000, 1_000_000]
    for n in sizes:
        yield f"uniform {n:.0e}", rng.random((n, 2))
    k = 300 if quick else 1000
    i, j = np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float))
    grid = np.column_stack([i.ravel(), j.ravel()]) + rng.uniform(-0.25, 0.25, (k * k, 2))
    yield f"jittered grid {k * k:.0e}", grid


def run_delmesh(pts):
    import delmesh

    return delmesh.delaunay(pts)


def run_triangle(pts):
    import triangle

    return triangle.triangulate({"vertices": pts}, "Q")["triangles"]


def run_qhull(pts):
    from scipy.spatial import Delaunay

    return Delaunay(pts).simplices


METHODS = {"delmesh": run_delmesh, "triangle": run_triangle, "qhull": run_qhull}


def small_inputs_table() -> None:
    """Small point sets through the whole call (PyPI triangle's API), alternating call by
    call (see _pairs.py): here the Python around the kernels counts as much as they do."""
    from _pairs import alternate

    import triangle

    from delmesh.compat import triangle as compat

    rng = np.random.default_rng(5)
    compat.triangulate({"vertices": rng.random((10, 2))}, "Q")  # loads the kernel (JIT cache)
    print(f"{'small input, switch Q':<22}{'delmesh us':>11}{'triangle us':>12}{'ratio':>8}")
    for n in (3, 100, 1000):
        d = {"vertices": rng.random((n, 2))}
        ours, theirs, ratios, _, _ = alternate(lambda: compat.triangulate(d, "Q"),
                                               lambda: triangle.triangulate(d, "Q"), 3)
        print(f"{f'{n} points':<22}{1e6 * statistics.median(ours):>11.1f}{1e6 * statistics.median(theirs):>12.1f}"
              f"{statistics.median(ratios):>7.2f}x")


def timing_table(quick: bool, repeats: int) -> None:
    small = np.random.default_rng(0).random((100, 2))
    for f in METHODS.values():
        f(small)  # JIT warm-up and imports
    print(f"{'case':<22}{'delmesh s':>11}{'triangle s':>12}{'qhull s':>10}{'delmesh/triangle':>18}{'qhull/triangle':>16}")
    for name, pts in cases(quick):
        times = {m: [] for m in METHODS}
        reps = repeats if len(pts) <= 100_000 or not quick else 2
        skip_qhull = len(pts) >= 1_000_000 and quick
        for _ in range(reps):
            for m, f in METHODS.items():
                if m == "qhull" and (skip_qhull or (len(pts) >= 1_000_000 and _ > 0)):
                    continue  # Qhull at 1e6 takes ~10 s: one run is enough
                t0 = time.perf_counter()
                f(pts)
                times[m].append(time.perf_counter() - t0)
        ratio = statistics.median(d / t for d, t in zip(times["delmesh"], times["triangle"]))
        med = {m: statistics.median(v) if v else float("nan") for m, v in times.items()}
        q_ratio = med["qhull"] / med["triangle"]
        print(f"{name:<22}{med['delmesh']:>11.3f}{med['triangle']:>12.3f}{med['qhull']:>10.3f}{ratio:>17.2f}x{q_ratio:>15.1f}x")


PEAK_SCRIPT = textwrap.dedent(
    """
    import sys, numpy as np
    sys.path.insert(0, {bench!r})
    from bench_delaunay import METHODS
    pts = np.random.default_rng(1).random(({n}, 2))
    METHODS[{method!r}](pts[:100])
    def rss(field):
        with open("/proc/self/status") as fh:
            return next(int(l.split()[1]) for l in fh if l.startswith(field))
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")  # reset the peak resident set size (VmHWM) to the current one
    base = rss("VmRSS:")
    METHODS[{method!r}](pts)
    print((rss("VmHWM:") - base) / 1024)
    """
)


def peak_memory(n: int) -> None:
    bench = os.path.dirname(os.path.abspath(__file__))
    for method in METHODS:
        out = subprocess.run(
            [sys.executable, "-c", PEAK_SCRIPT.format(bench=bench, n=n, method=method)],
            capture_output=True, text=True, check=True,
        )
        print(f"peak memory above the input, {method:<9} {n:.0e} points: {float(out.stdout):8.1f} MiB")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-memory", action="store_true")
    args = parser.parse_args()
    timing_table(args.quick, 3 if args.quick else args.repeats)
    small_inputs_table()
    if not args.no_memory:
        peak_memory(100_000 if args.quick else 1_000_000)


if __name__ == "__main__":
    main()
