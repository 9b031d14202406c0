"""Stationary Poisson problem: delmesh.fvm vs scikit-fem's P1 assembly, same mesh, same process.

-Laplace u = 1 on the unit square, u = 0 on the boundary, on an (N x N)-point tensor
grid (N = 1001: 1.0e6 points, 2.0e6 triangles). scikit-fem (``pip install scikit-fem``)
is a bench-only comparator, never a runtime dependency.

Timed, after a warm-up on a small grid (JIT cache, imports), each ``--repeat`` times
(medians and median per-run ratios are reported, the machine is shared and noisy):

* delmesh assembly: a fresh Grid from points/cells/bfaces (its neighbours derived),
  fvm.geometry_factors, and the Discretization (Dirichlet elimination, csr matrix,
  right-hand side);
* scikit-fem assembly: MeshTri + Basis(ElementTriP1) + asm of the Laplace form and
  the load vector;
* solves (once): delmesh's direct solve (SuperLU, minimum degree on A^T + A, symmetric
  mode) and cg with IC(0); scikit-fem's condense + solve (scipy's spsolve).

On a tensor grid of right triangles the finite volume matrix equals the P1 stiffness
matrix (both are the cotangent formula), so the two solutions differ only by the
right-hand side (lumped vs. consistent mass), O(h^2); the bench prints that difference.

    python bench/bench_fvm.py              # N = 1001
    python bench/bench_fvm.py --n 301 --repeat 5 --no-cg
"""
from __future__ import annotations

import os

# Warm speed is the compiled kernels' speed (a process otherwise runs its small calls
# interpreted, for up to a few seconds: delmesh/kernels/_engine.py).
os.environ.setdefault("DELMESH_ENGINE", "compiled")

import argparse
import statistics
import time

import numpy as np


def tensor_data(n: int):
    from delmesh import Grid

    x = np.linspace(0.0, 1.0, n)
    g = Grid.tensor(x, x)
    return dict(points=np.array(g.points), cells=np.array(g.cells), bfaces=np.array(g.bfaces),
                bface_regions=np.array(g.bface_regions))


def delmesh_assemble(data):
    from delmesh import Grid, fvm

    grid = Grid(**data)
    geom = fvm.geometry_factors(grid)
    bc = {r: fvm.Dirichlet(0.0) for r in (1, 2, 3, 4)}
    disc = fvm.Discretization(grid, 1.0, 1.0, bc)
    b = disc.rhs()
    return grid, geom, disc, b


def skfem_assemble(data):
    import skfem
    from skfem.helpers import dot, grad

    @skfem.BilinearForm
    def laplace(u, v, w):
        return dot(grad(u), grad(v))

    @skfem.LinearForm
    def load(v, w):
        return 1.0 * v

    mesh = skfem.MeshTri(np.ascontiguousarray(data["points"].T), np.ascontiguousarray(data["cells"].T))
    basis = skfem.Basis(mesh, skfem.ElementTriP1())
    return mesh, laplace.assemble(basis), load.assemble(basis)


def timed(fn, *args):
    t = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1001, help="points per side (default 1001: 1e6 points)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-cg", action="store_true", help="skip the cg + IC(0) solve")
    ap.add_argument("--no-solve", action="store_true", help="assembly only")
    args = ap.parse_args(argv)

    import skfem

    from delmesh import fvm

    # warm-up: JIT-compiled kernels loaded from the cache, imports, first-call paths
    small = tensor_data(21)
    _, _, disc, b = delmesh_assemble(small)
    fvm.LinearSolver(disc.K)(b)
    fvm.LinearSolver(disc.K, "cg")(b)
    skfem_assemble(small)

    data = tensor_data(args.n)
    print(f"tensor grid {args.n} x {args.n}: {len(data['points']):,} points, {len(data['cells']):,} triangles; "
          f"scikit-fem {skfem.__version__}")
    ours, theirs, ratios = [], [], []
    for _ in range(args.repeat):
        t_ours, (grid, geom, disc, b) = timed(delmesh_assemble, data)
        t_skfem, (mesh, A, f) = timed(skfem_assemble, data)
        ours.append(t_ours), theirs.append(t_skfem), ratios.append(t_ours / t_skfem)
    # a breakdown of ours (once)
    t_grid, grid = timed(lambda: __import__("delmesh").Grid(**data))
    t_nb, _ = timed(lambda: grid.neighbors)
    t_geom, geom = timed(fvm.geometry_factors, grid)
    t_disc, disc = timed(lambda: fvm.Discretization(grid, 1.0, 1.0, {r: fvm.Dirichlet(0.0) for r in (1, 2, 3, 4)}))
    print(f"assembly   delmesh {statistics.median(ours):7.3f} s   scikit-fem {statistics.median(theirs):7.3f} s   "
          f"ratio {statistics.median(ratios):.3f}x")
    print(f"  delmesh breakdown: Grid {t_grid:.3f} s, Grid.neighbors {t_nb:.3f} s, geometry factors "
          f"{t_geom:.3f} s, system {t_disc:.3f} s")
    if args.no_solve:
        return
    t_lu, lu = timed(fvm.LinearSolver, disc.K, "direct")
    t_lus, x = timed(lu, b)
    u = disc.full(x)
    print(f"solve      delmesh direct: factor {t_lu:.2f} s + solve {t_lus:.2f} s")
    t_total_ours = statistics.median(ours) + t_lu + t_lus

    t_sk, u_sk = timed(lambda: skfem.solve(*skfem.condense(A, f, D=mesh.boundary_nodes())))
    print(f"solve      scikit-fem condense + solve {t_sk:.2f} s   ratio (direct) {(t_lu + t_lus) / t_sk:.3f}x")
    print(f"assembly + solve: delmesh {t_total_ours:.2f} s, scikit-fem {statistics.median(theirs) + t_sk:.2f} s, "
          f"ratio {t_total_ours / (statistics.median(theirs) + t_sk):.3f}x")
    h = 1.0 / (args.n - 1)
    print(f"max |u_fvm - u_P1| = {np.abs(u - u_sk).max():.2e} (h^2 = {h * h:.2e}), max u = {u.max():.6f}")
    if not args.no_cg:
        t_cg, (cg, xc) = timed(lambda: (lambda s: (s, s(b)))(fvm.LinearSolver(disc.K, "cg", rtol=1e-8)))
        print(f"solve      delmesh cg + IC(0) (rtol 1e-8): {t_cg:.2f} s, {cg.iterations} iterations, "
              f"ratio to scikit-fem's solve {t_cg / t_sk:.3f}x, max |u_cg - u_direct| = {np.abs(xc - x).max():.1e}")


if __name__ == "__main__":
    main()
