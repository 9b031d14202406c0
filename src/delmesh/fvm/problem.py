"""Problem data (coefficients, sources, boundary conditions) and the discrete system.

The equation is ``du/dt - div(delta grad u) = f`` with the flux ``j = -delta grad u``.
Boundary conditions are stated with the *inflow* flux density ``delta du/dn`` (n the
outward normal), which is what enters the domain through the boundary:

* ``Dirichlet(g)``:   u = g
* ``Neumann(g)``:     delta du/dn = g          (g > 0: the species flows in)
* ``Robin(a, b)``:    delta du/dn + a u = b    (inflow b - a u; Neumann(g) = Robin(0, g))

The discrete balance of the control volume omega_k of node k is

    |omega_k| du_k/dt + sum_l delta_kl |sigma_kl|/h_kl (u_k - u_l)
        = f_k |omega_k| + sum_{boundary faces at k} |gamma_k| (b - a u_k),

with delta_kl |sigma_kl|/h_kl summed triangle by triangle (each triangle with the
delta of its region) and f_k |omega_k| summed region by region. Dirichlet nodes are
eliminated: they are not unknowns, their known values move to the right-hand side,
so the matrix of the remaining unknowns stays symmetric (and positive definite when
some Dirichlet or Robin condition is present).
"""
from __future__ import annotations

import inspect
import numbers
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Union

import numpy as np
import scipy.sparse as sp

from .. import inputs
from ..errors import InvalidInputError
from ..grid import Grid
from .geometry import NEGATIVE_TOL, FVGeometry, geometry_factors

Number = Union[int, float]
Data = Union[Number, Callable]


class MissingBoundaryConditionError(InvalidInputError):
    """A boundary face region on the outer boundary has no boundary condition."""


class NonDelaunayWarning(UserWarning):
    """Negative edge factors or control volumes touch the unknowns: the grid is not
    boundary-conforming Delaunay, and the discrete maximum principle may fail."""


def _arity(fn: Callable) -> int:
    """2 for f(x, y), 3 for f(x, y, t) (three or more positional parameters, or *args)."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return 2
    count = 0
    for p in sig.parameters.values():
        if p.kind == p.VAR_POSITIONAL:
            return 3
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD):
            count += 1
    return 3 if count >= 3 else 2


class Field:
    """A number, f(x, y) or f(x, y, t), evaluated on arrays of points."""

    def __init__(self, value: Data, what: str, allow_time: bool = True):
        self.what = what
        if isinstance(value, Field):
            value = value.value
        if callable(value):
            self.arity = _arity(value)
            if self.arity == 3 and not allow_time:
                raise InvalidInputError(f"{what}: must not depend on t (give a function of (x, y))")
        elif isinstance(value, numbers.Real) and not isinstance(value, bool):
            value = inputs.real(value, what)
            self.arity = 0
        else:
            raise InvalidInputError(f"{what}: expected a number or a function, got {type(value).__name__}")
        self.value = value

    @property
    def is_constant(self) -> bool:
        return self.arity == 0

    @property
    def time_dependent(self) -> bool:
        return self.arity == 3

    def __call__(self, x: np.ndarray, y: np.ndarray, t: float = 0.0) -> np.ndarray:
        """(j,) float64 values at the points (x[i], y[i]); raises on non-finite values."""
        if self.arity == 0:
            return np.full(x.shape, self.value)
        raw = self.value(x, y, t) if self.arity == 3 else self.value(x, y)
        try:
            vals = np.broadcast_to(np.asarray(raw, dtype=np.float64), x.shape)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{self.what}: the function returned {np.shape(raw)} values "
                                    f"for {x.shape} points ({exc})") from None
        bad = ~np.isfinite(vals)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InvalidInputError(f"{self.what}: non-finite value {vals[i]} at (x, y) = "
                                    f"({x[i]:.6g}, {y[i]:.6g})" + (f", t = {t:.6g}" if self.arity == 3 else ""))
        return vals


class BoundaryCondition:
    """Base class of Dirichlet, Neumann, Robin."""


@dataclass(frozen=True)
class Dirichlet(BoundaryCondition):
    """u = value on the boundary faces: value is a number, g(x, y) or g(x, y, t)."""

    value: Data = 0.0

    def __post_init__(self):
        Field(self.value, "Dirichlet value")


@dataclass(frozen=True)
class Neumann(BoundaryCondition):
    """delta du/dn = flux: the inflow flux density (n the outward normal; > 0 flows in).

    flux: a number, g(x, y) or g(x, y, t). Neumann(0) is a no-flux boundary.
    """

    flux: Data = 0.0

    def __post_init__(self):
        Field(self.flux, "Neumann flux")


@dataclass(frozen=True)
class Robin(BoundaryCondition):
    """delta du/dn + alpha u = beta: inflow beta - alpha u.

    alpha: a number or a(x, y) (not time dependent: it enters the matrix), normally >= 0;
    beta: a number, b(x, y) or b(x, y, t).
    """

    alpha: Data
    beta: Data = 0.0

    def __post_init__(self):
        Field(self.alpha, "Robin alpha", allow_time=False)
        Field(self.beta, "Robin beta")


#: How the boundary integrals of Neumann/Robin data over gamma_k are approximated:
#: "node" (|gamma_k| g(x_k), the standard choice and the default), "midpoint" (the
#: midpoint rule on each half face) or "hat" (int g phi_k, as P1 finite elements).
#: A module-level switch for experiments, not part of the API; docs/fvm.md has the
#: measured orders (only "node" keeps second order in the max norm on tensor grids).
BOUNDARY_QUADRATURE = "node"


class _HalfFaces:
    """The boundary faces of one bface region, each shared by its two endpoints.

    nodes (j,) int64 sorted endpoints; owner (q,) int64 index into nodes, weight (q,)
    float64 and qx, qy (q,) float64: a quadrature rule per (face, endpoint) whose
    weights sum to half the face length, so that sum(weight * g) over a node's entries
    approximates its boundary integral (see BOUNDARY_QUADRATURE)."""

    def __init__(self, geom: FVGeometry, points: np.ndarray, region: int):
        mask = geom.bface_regions == region
        faces = geom.bfaces[mask]
        ends = faces.ravel()
        nodes, owner = np.unique(ends, return_inverse=True)
        self.nodes = nodes
        half = np.repeat(0.5 * geom.bface_lengths[mask], 2)
        p = points[ends]
        other = points[faces[:, ::-1].ravel()]
        owner = owner.ravel()
        if BOUNDARY_QUADRATURE == "node":
            s, w = np.array([0.0]), np.array([1.0])
        elif BOUNDARY_QUADRATURE == "midpoint":
            s, w = np.array([0.25]), np.array([1.0])
        else:  # "hat": 2-point Gauss on the face, weighted by the endpoint's hat function
            g = 0.5 / np.sqrt(3.0)
            s = np.array([0.5 - g, 0.5 + g])
            w = 1.0 - s   # times L/2 each: sum = L/2
        self.owner = np.repeat(owner, len(s))
        self.weight = np.repeat(half, len(s)) * np.tile(w, len(owner))
        q = p[:, None, :] + s[None, :, None] * (other - p)[:, None, :]
        self.qx, self.qy = q[:, :, 0].ravel(), q[:, :, 1].ravel()

    def integrate(self, field: "Field", t: float = 0.0) -> np.ndarray:
        """(j,) float64: each node's boundary integral of a field by the quadrature rule."""
        return np.bincount(self.owner, weights=self.weight * field(self.qx, self.qy, t), minlength=len(self.nodes))


def _region_map(spec, regions: tuple[int, ...], what: str, required: bool, allow_time: bool) -> dict[int, Field]:
    """{region: Field} from a number, a function or a mapping region -> number/function."""
    if isinstance(spec, Mapping):
        out = {}
        for key, value in spec.items():
            if isinstance(key, bool) or not isinstance(key, numbers.Integral):
                raise InvalidInputError(f"{what}: region keys must be integers, got {key!r}")
            if int(key) not in regions:
                raise InvalidInputError(f"{what}: unknown cell region {key}; the grid's cell regions are {list(regions)}")
            out[int(key)] = Field(value, f"{what} in region {key}", allow_time)
        missing = [r for r in regions if r not in out]
        if required and missing:
            raise InvalidInputError(f"{what}: no value for cell region(s) {missing}")
        return out
    field = Field(spec, what, allow_time)
    return {r: field for r in regions}


class Discretization:
    """The assembled finite volume system of one problem on one grid.

    Attributes (n points, nf unknowns, nd Dirichlet nodes):
    geom: FVGeometry; conductance (e,) float64: delta-weighted edge factors;
    free (nf,) int64 and dirichlet (nd,) int64: sorted node numbers;
    index (n,) int64: position of a node among the unknowns, -1 otherwise;
    K (nf, nf) csr: the stiffness matrix of the unknowns (diffusion + Robin alpha);
    W (nf, nd) csr: couplings to Dirichlet nodes (right-hand side W @ g);
    volumes (nf,) float64: ``|omega_k|`` of the unknowns.
    """

    def __init__(self, grid: Grid, delta, f=0.0, bc: Mapping | None = None,
                 default_bc: BoundaryCondition | None = None):
        geom = geometry_factors(grid)
        self.grid, self.geom = grid, geom
        x, y = grid.points[:, 0], grid.points[:, 1]
        self.x, self.y = x, y
        n = grid.n_points
        regions = geom.regions
        self.delta = _region_map(delta, regions, "delta", required=True, allow_time=False)
        self.f = _region_map(f, regions, "f", required=False, allow_time=True)
        self.bc = self._boundary_conditions(bc, default_bc)
        self.conductance = self._conductances()

        # Dirichlet nodes: regions in increasing order, a later (higher) region's value wins
        self.dirichlet_parts = []      # (region, nodes, Field)
        self.flux_parts = []           # (region, nodes, _HalfFaces, int_gamma_k alpha (j,) or None, beta Field)
        is_dir = np.zeros(n, dtype=bool)
        robin_diag = np.zeros(n)
        for region, cond in sorted(self.bc.items()):
            if isinstance(cond, Dirichlet):
                nodes, _ = geom.boundary_shares(region)
                self.dirichlet_parts.append((region, nodes, Field(cond.value, f"Dirichlet value of region {region}")))
                is_dir[nodes] = True
                continue
            halves = _HalfFaces(geom, grid.points, region)
            if isinstance(cond, Neumann):
                self.flux_parts.append((region, halves.nodes, halves, None,
                                        Field(cond.flux, f"Neumann flux of region {region}")))
            else:
                alpha = halves.integrate(Field(cond.alpha, f"Robin alpha of region {region}", allow_time=False))
                self.flux_parts.append((region, halves.nodes, halves, alpha,
                                        Field(cond.beta, f"Robin beta of region {region}")))
                robin_diag[halves.nodes] += alpha
        self.has_bc = bc is not None
        self.active = geom.point_used
        free_mask = self.active & ~is_dir
        self.free = np.flatnonzero(free_mask)
        self.dirichlet = np.flatnonzero(is_dir)
        self.index = np.full(n, -1, dtype=np.int64)
        self.index[self.free] = np.arange(len(self.free))
        self.dindex = np.full(n, -1, dtype=np.int64)
        self.dindex[self.dirichlet] = np.arange(len(self.dirichlet))
        self.robin_diag = robin_diag
        self.volumes = geom.node_volumes[self.free]
        self.K, self.W = self._matrices()
        self.time_dependent = any(fl.time_dependent for fl in self.f.values()) or any(
            p[2].time_dependent for p in self.dirichlet_parts) or any(p[4].time_dependent for p in self.flux_parts)
        self._source_parts = []
        for region, field in sorted(self.f.items()):
            if field.is_constant and field.value == 0.0:
                continue
            nodes = geom.region_nodes(region)
            self._source_parts.append((nodes, geom.region_node_volumes(region)[nodes], field))
        self._warn_non_delaunay()

    # -- set-up ------------------------------------------------------------------------
    def _boundary_conditions(self, bc, default_bc) -> dict[int, BoundaryCondition]:
        geom = self.geom
        present = geom.bface_region_ids
        if default_bc is not None and not isinstance(default_bc, BoundaryCondition):
            raise InvalidInputError(f"default_bc: expected Dirichlet, Neumann or Robin, got {type(default_bc).__name__}")
        if bc is None:
            return {}
        if not isinstance(bc, Mapping):
            raise InvalidInputError(f"bc: expected a mapping {{bface region: condition}}, got {type(bc).__name__}")
        out = {}
        for key, cond in bc.items():
            if isinstance(key, bool) or not isinstance(key, numbers.Integral):
                raise InvalidInputError(f"bc: region keys must be integers, got {key!r}")
            if int(key) not in present:
                raise InvalidInputError(f"bc: unknown boundary face region {key}; the grid's bface regions are {list(present)}")
            if not isinstance(cond, BoundaryCondition):
                raise InvalidInputError(f"bc[{key}]: expected fvm.Dirichlet, fvm.Neumann or fvm.Robin, got {cond!r}")
            out[int(key)] = cond
        outer = set(np.unique(geom.bface_regions[geom.bface_on_boundary]).tolist())
        missing = sorted(r for r in outer if r not in out)
        if missing:
            if default_bc is None:
                raise MissingBoundaryConditionError(
                    f"bc: no boundary condition for the outer boundary face region(s) {missing}; give one "
                    f"for each (fvm.Neumann(0.0) for no flux) or pass default_bc=")
            for r in missing:
                out[r] = default_bc
        return out

    def _conductances(self) -> np.ndarray:
        geom = self.geom
        fields = {r: fl for r, fl in self.delta.items()}
        if all(fl.is_constant for fl in fields.values()) and len({fl.value for fl in fields.values()}) == 1:
            d = next(iter(fields.values())).value
            inputs.positive(d, "delta")
            return d * geom.edge_factors
        weights = np.empty_like(geom.cell_edge_factors)
        cells, pts = geom.cells, self.grid.points
        for region, fl in fields.items():
            mask = geom.cell_regions == region
            if fl.is_constant:
                d = fl.value
                inputs.positive(d, f"delta in region {region}")
                weights[mask] = d * geom.cell_edge_factors[mask]
                continue
            c = cells[mask]
            # delta at the midpoint of the edge opposite each local vertex
            mx = 0.5 * (pts[np.roll(c, -1, axis=1), 0] + pts[np.roll(c, -2, axis=1), 0])
            my = 0.5 * (pts[np.roll(c, -1, axis=1), 1] + pts[np.roll(c, -2, axis=1), 1])
            d = fl(mx.ravel(), my.ravel()).reshape(mx.shape)
            if (d <= 0).any():
                raise InvalidInputError(f"delta in region {region} must be positive; found {d.min():.3g}")
            weights[mask] = d * geom.cell_edge_factors[mask]
        return np.bincount(geom.cell_edges.ravel(), weights=weights.ravel(), minlength=len(geom.edges))

    def _matrices(self):
        geom, w = self.geom, self.conductance
        n = geom.n_points
        a, b = geom.edges[:, 0], geom.edges[:, 1]
        diag = np.bincount(a, weights=w, minlength=n) + np.bincount(b, weights=w, minlength=n) + self.robin_diag
        nz = w != 0.0
        a, b, w = a[nz], b[nz], w[nz]
        ia, ib = self.index[a], self.index[b]
        nf, nd = len(self.free), len(self.dirichlet)
        ff = (ia >= 0) & (ib >= 0)
        rows = np.concatenate([ia[ff], ib[ff], np.arange(nf)])
        cols = np.concatenate([ib[ff], ia[ff], np.arange(nf)])
        vals = np.concatenate([-w[ff], -w[ff], diag[self.free]])
        K = sp.csr_matrix((vals, (rows, cols)), shape=(nf, nf))
        K.sum_duplicates()
        fd = (ia >= 0) & (ib < 0)
        df = (ia < 0) & (ib >= 0)
        jd_b, jd_a = self.dindex[b[fd]], self.dindex[a[df]]
        W = sp.csr_matrix((np.concatenate([w[fd], w[df]]),
                           (np.concatenate([ia[fd], ib[df]]), np.concatenate([jd_b, jd_a]))), shape=(nf, nd))
        return K, W

    def _warn_non_delaunay(self):
        geom = self.geom
        neg = np.flatnonzero(self.conductance < -NEGATIVE_TOL * np.abs(self.conductance).max(initial=0.0))
        if len(neg):
            touches = (self.index[geom.edges[neg, 0]] >= 0) | (self.index[geom.edges[neg, 1]] >= 0)
            neg = neg[touches]
        negvol = np.flatnonzero(self.volumes < 0)
        if len(neg) or len(negvol):
            msg = []
            if len(neg):
                e = geom.edges[neg[0]]
                msg.append(f"{len(neg)} edge(s) with negative edge factor next to unknowns (first: edge "
                           f"{e.tolist()}, factor {self.conductance[neg[0]]:.3g})")
            if len(negvol):
                msg.append(f"{len(negvol)} unknown(s) with negative control volume")
            warnings.warn("; ".join(msg) + ": the grid is not boundary-conforming Delaunay, the discrete "
                          "maximum principle may fail", NonDelaunayWarning, stacklevel=4)

    # -- evaluation ----------------------------------------------------------------------
    def source(self, t: float = 0.0) -> np.ndarray:
        """(n,) float64 integrated sources f_k ``|omega_k ∩ region|`` summed over regions."""
        F = np.zeros(self.geom.n_points)
        for nodes, vols, field in self._source_parts:
            F[nodes] += field(self.x[nodes], self.y[nodes], t) * vols
        return F

    def dirichlet_values(self, t: float = 0.0) -> np.ndarray:
        """(nd,) float64 the Dirichlet values of ``self.dirichlet`` at time t."""
        g = np.zeros(self.geom.n_points)
        for _, nodes, field in self.dirichlet_parts:
            g[nodes] = field(self.x[nodes], self.y[nodes], t)
        return g[self.dirichlet]

    def flux_inflows(self, u: np.ndarray, t: float = 0.0):
        """Per Neumann/Robin region: (region, nodes, inflow (j,) float64 = int_gamma_k beta - u_k int_gamma_k alpha)."""
        out = []
        for region, nodes, halves, alpha, beta in self.flux_parts:
            q = halves.integrate(beta, t)
            if alpha is not None:
                q = q - alpha * u[nodes]
            out.append((region, nodes, q))
        return out

    def rhs(self, t: float = 0.0, g: np.ndarray | None = None) -> np.ndarray:
        """(nf,) float64 right-hand side of the unknowns at time t (sources, beta and Dirichlet terms)."""
        b = self.source(t)
        for _, nodes, halves, _, beta in self.flux_parts:
            b[nodes] += halves.integrate(beta, t)
        out = b[self.free]
        if len(self.dirichlet):
            out += self.W @ (self.dirichlet_values(t) if g is None else g)
        return out

    def laplacian(self, u: np.ndarray) -> np.ndarray:
        """(n,) float64: sum_l conductance_kl (u_k - u_l), over all edges (Dirichlet nodes included)."""
        a, b = self.geom.edges[:, 0], self.geom.edges[:, 1]
        q = self.conductance * (u[a] - u[b])
        n = self.geom.n_points
        return np.bincount(a, weights=q, minlength=n) - np.bincount(b, weights=q, minlength=n)

    def full(self, u_free: np.ndarray, t: float = 0.0, g: np.ndarray | None = None) -> np.ndarray:
        """(n,) float64 solution from the unknowns: Dirichlet values filled in, NaN at unused points."""
        u = np.full(self.geom.n_points, np.nan)
        u[self.free] = u_free
        if len(self.dirichlet):
            u[self.dirichlet] = self.dirichlet_values(t) if g is None else g
        return u


def initial_values(disc: Discretization, u0, t0: float = 0.0) -> np.ndarray:
    """(n,) float64 initial values from a number, u0(x, y) or an (n,) array (NaN at unused points)."""
    n = disc.geom.n_points
    if isinstance(u0, np.ndarray) or isinstance(u0, (list, tuple)):
        u = np.array(u0, dtype=np.float64).reshape(-1)
        if len(u) != n:
            raise InvalidInputError(f"u0: expected {n} values, got {len(u)}")
    else:
        fl = Field(u0, "u0")
        u = fl(disc.x, disc.y, t0)
    u = u.copy()
    bad = disc.active & ~np.isfinite(u)
    if bad.any():
        raise InvalidInputError(f"u0: non-finite value at point {int(np.flatnonzero(bad)[0])}")
    u[~disc.active] = np.nan
    return u


def as_solution(disc: Discretization, u, name: str = "u") -> np.ndarray:
    """Validate an (n,) solution array: finite at the points used by cells."""
    arr = np.asarray(u, dtype=np.float64)
    if arr.shape != (disc.geom.n_points,):
        raise InvalidInputError(f"{name}: expected shape ({disc.geom.n_points},), got {arr.shape}")
    if not np.isfinite(arr[disc.active]).all():
        raise InvalidInputError(f"{name}: non-finite values at points used by cells")
    out = arr.copy()
    out[~disc.active] = 0.0
    return out
