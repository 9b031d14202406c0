"""The REV balance: a species diffusing through two materials around a hole, to steady state.

Domain [0, 2] x [0, 1]: material 1 (x < 1, delta = 1) with a square hole, material 2
(x > 1, delta = 0.1). The species is held at u = 1 on the left side and u = 0 on the
right side (Dirichlet); top and bottom are impermeable (Neumann 0); the hole's wall
releases the species with inflow density 0.5 (Neumann). Starting from u = 0 the
transient problem runs with adaptive implicit Euler steps until it is stationary; the
script prints the balance of the run (storage change = inflow + sources), compares
the end state with the stationary solver and writes a picture.

    python examples/rev_balance.py [--out rev_balance.png]

Meshing the domain with its hole needs ``delmesh.triangulate(dict, "pqaAD")`` (PSLG
meshing, issue 4). Until that exists the script falls back to a tensor grid of the
rectangle with the same two regions and no hole, and says so.
"""
from __future__ import annotations

import argparse

import numpy as np

import delmesh
from delmesh import Grid, fvm

# boundary markers (bface regions) and materials (cell regions)
SOUTH, EAST, NORTH, WEST, HOLE, INTERFACE = 1, 2, 3, 4, 5, 6
DELTA = {1: 1.0, 2: 0.1}

GEOMETRY = dict(
    vertices=[[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1],
              [0.35, 0.35], [0.65, 0.35], [0.65, 0.65], [0.35, 0.65]],
    segments=[[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 0], [1, 4],
              [6, 7], [7, 8], [8, 9], [9, 6]],
    segment_markers=[SOUTH, SOUTH, EAST, NORTH, NORTH, WEST, INTERFACE, HOLE, HOLE, HOLE, HOLE],
    holes=[[0.5, 0.5]],
    # x, y, region attribute, maximum area
    regions=[[0.15, 0.15, 1, 0.0005], [1.5, 0.5, 2, 0.0005]],
)


def mesh() -> Grid:
    """The boundary-conforming Delaunay grid of the two materials around the hole."""
    grid = delmesh.triangulate(GEOMETRY, "pqaAD")
    # the regional attribute (-A) is the material; take it from the cell regions or attributes
    if len(np.unique(grid.cell_regions)) < 2 and grid.cell_attributes.shape[1]:
        grid = Grid(points=grid.points, cells=grid.cells, bfaces=grid.bfaces, bface_regions=grid.bface_regions,
                    cell_regions=np.rint(grid.cell_attributes[:, 0]).astype(np.int64))
    return grid


def main(argv=None):
    ap = argparse.ArgumentParser(description="REV balance example")
    ap.add_argument("--out", default="rev_balance.png", help="the picture to write (PNG)")
    args = ap.parse_args(argv)

    grid = mesh()
    geom = fvm.geometry_factors(grid)
    print(f"{grid}; domain area {geom.node_volumes.sum():.6f}; "
          f"negative edge factors: {len(geom.negative_edges)}")
    bc = {SOUTH: fvm.Neumann(0.0), NORTH: fvm.Neumann(0.0), WEST: fvm.Dirichlet(1.0), EAST: fvm.Dirichlet(0.0),
          HOLE: fvm.Neumann(0.5)}
    # the interface between the materials is an interior boundary face region: no condition

    stats = {}
    times, sols = fvm.solve_transient(grid, delta=DELTA, bc=bc, u0=0.0, t_end=1e3, dt=1e-3, adaptive=True,
                                      tol=1e-3, steady_tol=1e-8, stats=stats)
    print(f"transient: {stats['steps']} steps ({stats['rejected']} rejected), "
          f"{stats['factorizations']} factorisations, stationary at t = {times[-1]:.4g}")
    bal = fvm.balance(grid, times, sols, delta=DELTA, bc=bc)
    u_end = sols[-1]
    u_stat = fvm.solve(grid, delta=DELTA, bc=bc)
    print(f"max |u(t_end) - stationary solution| = {np.abs(u_end - u_stat).max():.2e}")
    inflow = {r: fvm.boundary_flux(grid, u_stat, DELTA, r, bc=bc) for r in sorted(bc)}
    print("stationary inflows: " + ", ".join(f"region {r}: {q:+.6f}" for r, q in inflow.items())
          + f"  (sum {sum(inflow.values()):+.2e})")
    print(f"mass: material 1 {fvm.integrate(grid, u_end, 1):.6f}, material 2 {fvm.integrate(grid, u_end, 2):.6f}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.tri import Triangulation

    tri = Triangulation(grid.points[:, 0], grid.points[:, 1], grid.cells)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 7.5), gridspec_kw=dict(height_ratios=[2, 1]))
    cf = ax.tricontourf(tri, u_end, levels=21, cmap="viridis")
    ax.tricontour(tri, u_end, levels=11, colors="k", linewidths=0.5)
    ax.triplot(tri, color="w", linewidth=0.1, alpha=0.4)
    for (a, b), r in zip(grid.bfaces, grid.bface_regions):
        if r == INTERFACE:
            ax.plot(*grid.points[[a, b]].T, color="r", linewidth=1.0)
    ax.axvline(1.0, color="r", linewidth=0.8, linestyle="--")
    ax.set_aspect("equal")
    ax.set_title(f"steady state u (delta = {DELTA[1]} | {DELTA[2]})")
    fig.colorbar(cf, ax=ax, shrink=0.8)
    mass = np.array([fvm.integrate(grid, s) for s in sols])
    ax2.semilogx(times[1:], mass[1:], label="total mass")
    ax2.semilogx(times[1:], np.cumsum(bal.storage), "--", label="cumulative storage change")
    ax2.semilogx(times[1:], np.cumsum(sum(bal.inflow.values()) + bal.sources), ":",
                 label="cumulative inflow + sources")
    ax2.set_xlabel("t")
    ax2.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
