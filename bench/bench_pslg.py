"""Constrained Delaunay (-p): delmesh vs Triangle (PyPI `triangle`) on the same PSLGs.

Cases: a random star-shaped polygon with 1e5 vertices, and Triangle's
square_circle_hole.poly. Same process, after JIT warm-up; median of several runs and
the median of the per-run time ratios.

    python bench/bench_pslg.py [--repeats N]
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


def star_polygon(n: int, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.random(n)) * 2 * np.pi
    radii = 0.5 + rng.random(n)
    xy = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    segments = np.column_stack([np.arange(n), np.roll(np.arange(n), -1)]).astype(np.int32)
    return {"vertices": xy, "segments": segments}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    import triangle

    import delmesh
    from delmesh.compat import triangle as compat

    cases = {
        "star polygon 1e5": star_polygon(100_000),
        "square_circle_hole.poly": triangle.load(str(DATA), "square_circle_hole"),
    }
    warm = star_polygon(50)
    delmesh.triangulate(warm, "p")
    triangle.triangulate(warm, "pQ")
    print(f"{'case':<26}{'delmesh s':>11}{'triangle s':>12}{'ratio':>8}{'triangles':>12}")
    for name, d in cases.items():
        ours, theirs, ratios, out, ref = alternate(lambda: compat.triangulate(d, "pQ"),
                                                   lambda: triangle.triangulate(d, "pQ"), args.repeats)
        assert len(out["triangles"]) == len(ref["triangles"])
        print(f"{name:<26}{statistics.median(ours):>11.6f}{statistics.median(theirs):>12.6f}"
              f"{statistics.median(ratios):>7.2f}x{len(out['triangles']):>12}")


if __name__ == "__main__":
    main()
