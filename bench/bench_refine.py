"""Quality meshing (-q -a): delmesh vs Triangle (PyPI `triangle`), same switches, same data.

Cases (issue 4): the unit square with -pq30a0.000001 (about 1.6 million triangles),
face.poly -pq33, a PSLG with 1e4 segments (a polygon with 1e4 vertices) -pq30, and 1e5
random points -q30. Same process, after JIT warm-up; medians of the runs and the median
of the per-run time ratios, and the ratio of triangle counts.

    python bench/bench_refine.py [--repeats N] [--quick]
"""
from __future__ import annotations

import os

# Warm speed is the compiled kernels' speed (a process otherwise runs its small calls
# interpreted, for up to a few seconds: delmesh/kernels/_engine.py).
os.environ.setdefault("DELMESH_ENGINE", "compiled")

import argparse
import statistics
from pathlib import Path

import numpy as np
from _pairs import alternate

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"


def square() -> dict:
    return {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
            "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]], np.int32)}


def polygon(n: int, seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    t = np.sort(rng.random(n)) * 2 * np.pi
    r = 1 + 0.2 * rng.random(n)
    return {"vertices": np.column_stack([r * np.cos(t), r * np.sin(t)]),
            "segments": np.column_stack([np.arange(n), np.roll(np.arange(n), -1)]).astype(np.int32)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="skip the 1.6M-triangle case")
    args = parser.parse_args()
    import triangle

    from delmesh.compat import triangle as compat

    cases = [
        ("face.poly -pq33", triangle.load(str(DATA), "face"), "pq33Q"),
        ("polygon 1e4 segs -pq30", polygon(10_000), "pq30Q"),
        ("1e5 random pts -q30", {"vertices": np.random.default_rng(2).random((100_000, 2))}, "q30Q"),
    ]
    if not args.quick:
        cases.insert(0, ("unit square -pq30a1e-6", square(), "pq30a0.000001Q"))
    compat.triangulate(square(), "pq30a0.01Q")  # warm-up (JIT cache load)
    triangle.triangulate(square(), "pq30a0.01Q")
    print(f"{'case':<26}{'delmesh s':>11}{'triangle s':>12}{'time ratio':>12}{'triangles':>11}{'Triangle':>11}{'count ratio':>13}")
    for name, d, switches in cases:
        ours, theirs, ratios, out, ref = alternate(lambda: compat.triangulate(d, switches),
                                                   lambda: triangle.triangulate(d, switches), args.repeats)
        m, mt = len(out["triangles"]), len(ref["triangles"])
        print(f"{name:<26}{statistics.median(ours):>11.4g}{statistics.median(theirs):>12.4g}"
              f"{statistics.median(ratios):>11.2f}x{m:>11}{mt:>11}{m / mt:>12.3f}x")


if __name__ == "__main__":
    main()
