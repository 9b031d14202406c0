"""Mesh improvement (delmesh.improve, issue 19 part 2): quality gained, and time per sweep.

Part 1, quality: every sample of tests/data (Triangle's examples) meshed with -q20,
-q30a<A> and -q33 (with -p for the PSLGs, -pc for box.poly, whose segments enclose
nothing, and without -p for the point sets, where -p would leave no triangle, in
Triangle as in delmesh), plus the unit square with about 1e5 triangles
(-pq30a0.000016, and -pq30a0.000016D, boundary-conforming). A is a thousandth of
the bounding box's area. For each case and method: the smallest angle, the mean
radius ratio 2r/R and the spread of edge lengths (std / mean; the target size is
uniform) of delmesh's mesh before and after improve, and of Triangle's mesh (PyPI
`triangle`) of the same switches. "ok" says that the smallest angle did not decrease,
the mean radius ratio rose and the spread fell, and that the output is admissible and
constrained Delaunay (and boundary-conforming if the input was), by delmesh.checks;
"same" that no vertex moved (no interior vertex, or none whose move would not make
the mesh worse, as on ell.node's lattice), so the mesh is the input.

Part 2, time: ODT sweeps on unit-square meshes of 1e4 to 1e6 vertices (-pq30a); a
fixed number of sweeps (tol=0), timed after a warm-up; time per sweep and per sweep
and vertex (flat if a sweep is linear in the number of vertices).

    python bench/bench_improve.py [--quick] [--methods odt,cvt,laplace] [--sweeps N]
"""
from __future__ import annotations

import os

# Warm speed is the compiled kernels' speed (a process otherwise runs its small calls
# interpreted, for up to a few seconds: delmesh/kernels/_engine.py).
os.environ.setdefault("DELMESH_ENGINE", "compiled")

import argparse
import time
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"


def square() -> dict:
    return {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
            "segments": np.array([[0, 1], [1, 2], [2, 3], [3, 0]], np.int32),
            "segment_markers": np.array([1, 2, 3, 4], np.int32)}


def area_bound(vertices: np.ndarray) -> str:
    span = np.ptp(vertices, axis=0)
    return np.format_float_positional(float(f"{span[0] * span[1] / 1000:.2g}"), trim="-")


def sample_cases() -> list[tuple[str, dict, str]]:
    """(name, triangle-style dict, switches without q) for each sample and switch set."""
    import triangle

    cases = []
    for path in sorted(DATA.glob("*.poly")) + sorted(DATA.glob("*.node")):
        stem = path.name[: -len(path.suffix)]
        data = triangle.load(str(DATA), stem)
        data = {k: v for k, v in data.items() if k in ("vertices", "vertex_markers", "segments",
                                                       "segment_markers", "holes", "regions")}
        prefix = "" if path.suffix == ".node" else ("pc" if stem == "box" else "p")
        a = area_bound(data["vertices"])
        for q in ("q20", f"q30a{a}", "q33"):
            cases.append((path.name, data, prefix + q))
    return cases


def measures(points: np.ndarray, cells: np.ndarray) -> tuple[float, float, float]:
    """(smallest angle in degrees, mean radius ratio 2r/R, std/mean of the edge lengths)."""
    from delmesh import Grid
    from delmesh.quality import triangle_measures

    meas = triangle_measures(points, cells)
    lengths = meas["edge_lengths"]
    area = meas["areas"]
    ratio = 16.0 * area**2 / (lengths.sum(axis=1) * lengths.prod(axis=1))
    edges = Grid(points=points, cells=cells).edge_lengths
    return float(meas["angles"].min()), float(ratio.mean()), float(edges.std() / edges.mean())


def quality_table(methods: list[str], quick: bool) -> None:
    import triangle

    import delmesh
    from delmesh import checks

    cases = sample_cases()
    big = [("square 1e5 tri", square(), "pq30a0.000016"), ("square 1e5 tri", square(), "pq30a0.000016D")]
    if not quick:
        cases += big
    print(f"{'case':<24}{'switches':<16}{'method':<8}{'n':>7}{'sweeps':>7}   "
          f"{'min angle: before  after  Triangle':>34}   {'mean 2r/R: before  after  Triangle':>34}   "
          f"{'spread: before  after  Triangle':>32}  ok")
    failures = unchanged = 0
    for name, data, switches in cases:
        grid = delmesh.triangulate(data, switches)
        ref = triangle.triangulate(data, switches + "Q")
        theirs = measures(ref["vertices"], ref["triangles"])
        before = measures(grid.points, grid.cells)
        conforming = checks.boundary_conforming_offenders(grid).ok
        for method in methods:
            out, report = delmesh.improve(grid, method, return_report=True)
            after = measures(out.points, out.cells)
            constraints = np.concatenate([out.bfaces.reshape(-1, 2), interfaces(out)])
            valid = (checks.is_admissible(out) and checks.is_constrained_delaunay(out, constraints)
                     and (not conforming or checks.boundary_conforming_offenders(out).ok))
            same = np.array_equal(out.points, grid.points)
            ok = valid and after[0] >= before[0] - 1e-9 and (
                same or (after[1] > before[1] and after[2] < before[2]))
            unchanged += same
            failures += not ok
            print(f"{name:<24}{switches:<16}{method:<8}{grid.n_points:>7}{report.iterations:>7}   "
                  f"{before[0]:>19.2f}{after[0]:>7.2f}{theirs[0]:>10.2f}   "
                  f"{before[1]:>19.4f}{after[1]:>7.4f}{theirs[1]:>10.4f}   "
                  f"{before[2]:>17.4f}{after[2]:>7.4f}{theirs[2]:>10.4f}  {('same' if same else 'yes') if ok else 'NO'}"
                  + ("  (boundary-conforming)" if conforming else ""))
    print(f"{failures} case(s) not meeting the bars; {unchanged} left as they were")


def interfaces(grid) -> np.ndarray:
    """Edges between cells of different regions, (k, 2)."""
    nb = grid.neighbors
    reg = grid.cell_regions
    t, j = np.nonzero((nb >= 0) & (reg[np.maximum(nb, 0)] != reg[:, None]))
    return np.column_stack([grid.cells[t, (j + 1) % 3], grid.cells[t, (j + 2) % 3]]).reshape(-1, 2)


def timings(sweeps: int, quick: bool) -> None:
    import delmesh

    sizes = [1e4, 1e5] if quick else [1e4, 1e5, 1e6]
    delmesh.improve(delmesh.triangulate(square(), "pq30a0.01"), iterations=1)  # warm-up (JIT cache)
    print(f"\n{'vertices':>10}{'triangles':>11}{'sweeps':>8}{'s / sweep':>11}{'us / sweep / vertex':>21}"
          f"{'triangulate s':>15}")
    for n in sizes:
        area = np.format_float_positional(float(f"{0.79 / n:.2g}"), trim="-")
        t0 = time.perf_counter()
        grid = delmesh.triangulate(square(), f"pq30a{area}")
        t_mesh = time.perf_counter() - t0
        best = np.inf
        for _ in range(2):
            t0 = time.perf_counter()
            out, report = delmesh.improve(grid, "odt", sweeps, tol=0.0, return_report=True)
            elapsed = time.perf_counter() - t0
            best = min(best, elapsed / max(report.iterations, 1))
        print(f"{grid.n_points:>10}{grid.n_cells:>11}{report.iterations:>8}{best:>11.4f}"
              f"{1e6 * best / grid.n_points:>21.3f}{t_mesh:>15.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="no 1e5-triangle quality case, no 1e6 timing")
    parser.add_argument("--methods", default="odt,cvt,laplace")
    parser.add_argument("--sweeps", type=int, default=5, help="sweeps per timing run")
    args = parser.parse_args()
    quality_table([m.strip() for m in args.methods.split(",") if m.strip()], args.quick)
    timings(args.sweeps, args.quick)


if __name__ == "__main__":
    main()
