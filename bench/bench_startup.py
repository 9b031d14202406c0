"""Time to first result: whole processes, from an empty numba cache (cold) and again (warm).

Small jobs run on the interpreted kernels (kernels/_engine.py), so their cold and warm
times differ little; the 20000-point job runs compiled and shows what compiling costs.
Each job runs as a fresh ``python`` process, timed from start to exit, first with
``NUMBA_CACHE_DIR`` pointing at an empty directory (every kernel the job needs is
compiled) and then again with that cache filled (they are loaded). The anchors run the
same job in their own fresh process: Triangle (PyPI ``triangle``) for the meshing jobs,
scikit-fem for the finite-volume one (when installed). Every job is timed ``--repeats``
times warm, and the table gives the median; cold runs are timed once per job (each
needs its own empty cache), and the cold column of a job counts only what that job
compiles, since each starts from an empty cache of its own.

    python bench/bench_startup.py             # all jobs
    python bench/bench_startup.py --repeats 3
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "sunflower_ring.poly"


def points(name: str, n: int) -> str:
    """Job source that writes n random points to OUT/name.node."""
    return f"""
import numpy as np
pts = np.random.default_rng(0).random(({n}, 2))
with open(OUT + "/{name}.node", "w") as f:
    f.write("{n} 2 0 0\\n" + "".join(f"{{i}} {{x:.17g}} {{y:.17g}}\\n" for i, (x, y) in enumerate(pts)))
"""



# name -> (delmesh job, anchor job, anchor name); jobs are Python source with OUT, the
# scratch directory, and EXAMPLE defined
JOBS = {
    "import delmesh": ("import delmesh", "import triangle", "triangle"),
    "CLI, 10 points": (
        points("ten", 10) + "from delmesh.cli import main; main(['-Q', OUT + '/ten.node'])",
        points("ten", 10) + "import triangle; d = triangle.load(OUT, 'ten'); triangle.triangulate(d, 'Q')",
        "triangle"),
    "CLI -q30, 20000 points (large: compiled)": (
        points("many", 20000) + "from delmesh.cli import main; main(['-Qq30', OUT + '/many.node'])",
        points("many", 20000) + "import triangle; d = triangle.load(OUT, 'many'); triangle.triangulate(d, 'q30Q')",
        "triangle"),
    "CLI -pq30a0.01evn sunflower_ring.poly (README)": (
        "import shutil; shutil.copy(EXAMPLE, OUT)\n"
        "from delmesh.cli import main; main(['-Q', '-pq30a0.01evn', OUT + '/sunflower_ring.poly'])",
        "import triangle; d = triangle.load(str(EXAMPLE.parent), 'sunflower_ring');"
        " triangle.triangulate(d, 'pq30a0.01evnQ')",
        "triangle"),
    "compat triangulate(..., 'pq30a0.01')": (
        "import delmesh.compat.triangle as tr; d = tr.load(str(EXAMPLE.parent), 'sunflower_ring');"
        " tr.triangulate(d, 'pq30a0.01')",
        "import triangle as tr; d = tr.load(str(EXAMPLE.parent), 'sunflower_ring');"
        " tr.triangulate(d, 'pq30a0.01')",
        "triangle"),
    "fvm.solve, unit square 0.01": (
        "import delmesh; from delmesh import fvm\n"
        "g = delmesh.Geometry(); g.add_rectangle(0, 0, 1, 1)\n"
        "grid = delmesh.triangulate(g, 'pq30a0.01D')\n"
        "fvm.solve(grid, delta=1.0, f=1.0, bc={1: fvm.Dirichlet(0.0)}, default_bc=fvm.Neumann(0.0))",
        "import skfem\n"
        "from skfem.models.poisson import laplace, unit_load\n"
        "m = skfem.MeshTri.init_sqsymmetric().refined(3); b = skfem.Basis(m, skfem.ElementTriP1())\n"
        "A = laplace.assemble(b); f = unit_load.assemble(b)\n"
        "skfem.solve(*skfem.condense(A, f, D=b.get_dofs()))",
        "scikit-fem"),
}


def run(source: str, cache: str | None, scratch: str) -> float:
    """Wall time of a fresh interpreter running source; raises if it fails."""
    env = dict(os.environ)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    prologue = f"from pathlib import Path\nOUT = {scratch!r}\nEXAMPLE = Path({str(EXAMPLE)!r})\n"
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", prologue + source], env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"job failed ({done.returncode}):\n{source}\n{done.stderr[-2000:]}")
    return elapsed


def available(module: str) -> bool:
    return subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True).returncode == 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="warm runs per job (median)")
    parser.add_argument("--jobs", nargs="*", default=None, help="substrings of the job names to run")
    args = parser.parse_args()
    rows = []
    for name, (ours, anchor, anchor_name) in JOBS.items():
        if args.jobs and not any(j in name for j in args.jobs):
            continue
        with tempfile.TemporaryDirectory() as scratch, tempfile.TemporaryDirectory() as cache:
            cold = run(ours, cache, scratch)
            warm = statistics.median(run(ours, cache, scratch) for _ in range(args.repeats))
            module = "skfem" if anchor_name == "scikit-fem" else "triangle"
            theirs = (statistics.median(run(anchor, None, scratch) for _ in range(args.repeats))
                      if available(module) else float("nan"))
        rows.append((name, cold, warm, anchor_name, theirs))
        print(f"{name}: cold {cold:.2f} s, warm {warm:.2f} s, {anchor_name} {theirs:.2f} s", flush=True)
    print()
    print("| job | delmesh, empty cache | delmesh, warm | anchor | anchor's process |")
    print("| --- | --- | --- | --- | --- |")
    for name, cold, warm, anchor_name, theirs in rows:
        print(f"| {name} | {cold:.1f} s | {warm:.2f} s | {anchor_name} | {theirs:.2f} s |")


if __name__ == "__main__":
    main()
