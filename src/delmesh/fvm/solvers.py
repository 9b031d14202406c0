"""Stationary and transient (implicit Euler) solvers of the finite volume system."""
from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .. import inputs
from ..errors import InvalidInputError
from ..grid import Grid
from . import _kernels
from .problem import BoundaryCondition, Discretization, initial_values

METHODS = ("direct", "cg", "bicgstab")
PRECONDITIONERS = ("auto", "ic", "ilu", "jacobi", "none")


class SolverError(RuntimeError):
    """A linear solve failed (singular matrix, iterative solver not converged, step too small)."""


class IncompleteCholesky:
    """IC(0) preconditioner of a symmetric positive definite csr matrix (numba kernels).

    The factor has the sparsity pattern of A's lower triangle. On a breakdown (possible
    when A is not an M-matrix, e.g. with negative edge factors) the diagonal is scaled
    by 1 + shift with shift = 1e-3, 1e-2, ... until the factorisation exists.
    """

    def __init__(self, A: sp.csr_matrix):
        low = sp.tril(A, format="csr")
        low.sort_indices()
        self.indptr = low.indptr.astype(np.int64)
        self.indices = low.indices.astype(np.int64)
        data = low.data.astype(np.float64)
        self.shift = 0.0
        while True:
            L, ok = _kernels.ic0_factor(self.indptr, self.indices, data, self.shift)
            if ok:
                break
            self.shift = 1e-3 if self.shift == 0.0 else 10.0 * self.shift
            if self.shift > 1e3:
                raise SolverError("incomplete Cholesky failed: the matrix is not positive definite")
        self.L = L
        self.shape = A.shape

    def solve(self, r: np.ndarray) -> np.ndarray:
        return _kernels.ic0_solve(self.indptr, self.indices, self.L, np.ascontiguousarray(r, dtype=np.float64))

    def operator(self) -> spla.LinearOperator:
        return spla.LinearOperator(self.shape, self.solve, dtype=np.float64)


class LinearSolver:
    """Solve A x = b repeatedly for one sparse matrix A (nf, nf).

    method "direct": SuperLU factorisation (minimum degree ordering of A^T + A, since A
    is symmetric), computed once and reused for every right-hand side.
    method "cg" (A symmetric positive definite, the case of these problems): a numba
    preconditioned conjugate gradient loop with an incomplete Cholesky IC(0) ("ic", the
    default), diagonal ("jacobi") or no preconditioner; method "bicgstab" with scipy's incomplete LU ("ilu", the default,
    scipy.sparse.linalg.spilu) or the others. Krylov solvers stop at the relative
    residual ``rtol``. SuperLU's incomplete LU is not symmetric and makes cg stagnate,
    so ("cg", "ilu") is refused.
    """

    def __init__(self, A: sp.csr_matrix, method: str = "direct", *, rtol: float = 1e-10,
                 maxiter: int | None = None, preconditioner: str = "auto"):
        if method not in METHODS:
            raise InvalidInputError(f"method: expected one of {METHODS}, got {method!r}")
        if preconditioner not in PRECONDITIONERS:
            raise InvalidInputError(f"preconditioner: expected one of {PRECONDITIONERS}, got {preconditioner!r}")
        if preconditioner == "auto":
            preconditioner = "ic" if method == "cg" else "ilu"
        if method == "cg" and preconditioner == "ilu":
            raise InvalidInputError("preconditioner 'ilu' is not symmetric and cannot be used with cg; "
                                    "use 'ic' or 'jacobi', or method='bicgstab'")
        self.A, self.method, self.rtol, self.maxiter = A, method, rtol, maxiter
        self.preconditioner = preconditioner
        self.n = A.shape[0]
        self.iterations = 0
        if self.n == 0:
            return
        if method == "direct":
            try:
                self._lu = spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                     options=dict(SymmetricMode=True))
            except RuntimeError as exc:
                raise SolverError(f"the matrix is singular ({exc}); does every part of the domain have a "
                                  f"Dirichlet or Robin boundary?") from None
            return
        empty_i, empty_f = np.zeros(1, np.int64), np.zeros(1)
        self._pre = (0, empty_i, empty_i, empty_f, empty_f)
        if method == "cg":
            csr = A.tocsr()
            csr.sort_indices()
            self._csr = (csr.indptr.astype(np.int64), csr.indices.astype(np.int64), csr.data.astype(np.float64))
            if preconditioner == "ic":
                ic = IncompleteCholesky(csr)
                self._pre = (2, ic.indptr, ic.indices, ic.L, empty_f)
            elif preconditioner == "jacobi":
                self._pre = (1, empty_i, empty_i, empty_f, csr.diagonal().astype(np.float64))
            return
        if preconditioner == "ic":
            self._M = IncompleteCholesky(A).operator()
        elif preconditioner == "ilu":
            ilu = spla.spilu(A.tocsc(), drop_tol=1e-4, fill_factor=5, permc_spec="MMD_AT_PLUS_A",
                             diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
            self._M = spla.LinearOperator(A.shape, ilu.solve, dtype=np.float64)
        elif preconditioner == "jacobi":
            d = A.diagonal()
            self._M = spla.LinearOperator(A.shape, lambda r: r / d, dtype=np.float64)
        else:
            self._M = None

    def __call__(self, b: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """x (nf,) float64 with A x = b (b (nf,) float64); x0: start of an iterative solve."""
        if self.n == 0:
            return np.zeros(0)
        if self.method == "direct":
            x = self._lu.solve(b)
            if not np.isfinite(x).all():
                raise SolverError("the direct solve produced non-finite values (singular matrix?)")
            return x
        maxiter = self.maxiter if self.maxiter is not None else 10 * self.n
        if self.method == "cg":
            x = np.zeros(self.n) if x0 is None else np.array(x0, dtype=np.float64)
            kind, Lptr, Lind, L, diag = self._pre
            its, ok = _kernels.pcg(*self._csr, np.ascontiguousarray(b, dtype=np.float64), x, float(self.rtol),
                                   int(maxiter), kind, Lptr, Lind, L, diag)
            self.iterations += int(its)
            if not ok:
                raise SolverError(f"cg did not converge to rtol={self.rtol} in {its} iterations "
                                  f"(is the matrix positive definite?)")
            return x
        count = [0]

        def cb(_):
            count[0] += 1

        x, info = spla.bicgstab(self.A, b, x0=x0, rtol=self.rtol, atol=0.0, maxiter=maxiter, M=self._M, callback=cb)
        self.iterations += count[0]
        if info != 0:
            raise SolverError(f"bicgstab did not converge to rtol={self.rtol} (info={info})")
        return x


def _check_singular(disc: Discretization):
    if len(disc.free) and not len(disc.dirichlet) and not (disc.robin_diag > 0).any():
        raise InvalidInputError(
            "the stationary problem has no Dirichlet and no Robin (alpha > 0) boundary: its solution is "
            "determined only up to a constant; add one, or solve the transient problem")


def solve(grid: Grid, *, delta=1.0, f=0.0, bc: Mapping[int, BoundaryCondition] | None = None,
          default_bc: BoundaryCondition | None = None, t: float = 0.0, method: str = "direct",
          rtol: float = 1e-10, maxiter: int | None = None, preconditioner: str = "auto") -> np.ndarray:
    """Solve the stationary problem -div(delta grad u) = f; returns u (n_points,) float64.

    delta: number, delta(x, y), or {cell region: number or function}; must be > 0.
    f: number, f(x, y), f(x, y, t) (evaluated at ``t``), or {cell region: ...} (missing
    regions: no source). bc: {bface region: Dirichlet | Neumann | Robin}; every bface
    region on the outer boundary needs one unless ``default_bc`` is given; outer
    boundary edges that are not bfaces are no-flux. method: "direct" (default), "cg" or
    "bicgstab" (``preconditioner``: "auto" = IC(0) for cg, ILU for bicgstab; "jacobi";
    "none"; relative tolerance ``rtol``); see :class:`LinearSolver`.
    Points used by no cell get NaN.

    Examples
    --------
    >>> import delmesh
    >>> from delmesh import fvm
    >>> grid = delmesh.Grid.tensor([0.0, 0.5, 1.0], [0.0, 0.5, 1.0])
    >>> u = fvm.solve(grid, f=1.0, bc={4: fvm.Dirichlet(0.0)}, default_bc=fvm.Neumann(0.0))
    >>> u.shape, round(float(u.max()), 6)
    ((9,), 0.5)
    """
    disc = Discretization(grid, delta, f, bc if bc is not None else {}, default_bc)
    _check_singular(disc)
    solver = LinearSolver(disc.K, method, rtol=rtol, maxiter=maxiter, preconditioner=preconditioner)
    g = disc.dirichlet_values(t)
    return disc.full(solver(disc.rhs(t, g)), t, g)


class _StepCache:
    """Linear solvers of (M/dt + K) by dt, least recently used first out."""

    def __init__(self, disc: Discretization, size: int, **solver_args):
        self.disc, self.size, self.args = disc, size, solver_args
        self.cache: OrderedDict[float, LinearSolver] = OrderedDict()
        self.factorizations = 0
        self.evicted_iterations = 0
        K = disc.K.tocsr()
        K.sort_indices()
        rows = np.repeat(np.arange(K.shape[0]), np.diff(K.indptr))
        self._diag_pos = np.flatnonzero(K.indices == rows)
        if len(self._diag_pos) != K.shape[0]:
            raise AssertionError("stiffness matrix without a full diagonal")
        self.K = K

    def get(self, dt: float) -> LinearSolver:
        if dt in self.cache:
            self.cache.move_to_end(dt)
            return self.cache[dt]
        A = self.K.copy()
        A.data[self._diag_pos] += self.disc.volumes / dt
        solver = LinearSolver(A, **self.args)
        self.factorizations += 1
        self.cache[dt] = solver
        if len(self.cache) > self.size:
            self.evicted_iterations += self.cache.popitem(last=False)[1].iterations
        return solver

    @property
    def iterations(self) -> int:
        return self.evicted_iterations + sum(s.iterations for s in self.cache.values())


def solve_transient(grid: Grid, *, delta=1.0, f=0.0, bc: Mapping[int, BoundaryCondition] | None = None,
                    u0=0.0, t_end: float, dt: float, t0: float = 0.0, adaptive: bool = False,
                    tol: float = 1e-3, atol: float = 1e-6, dt_min: float | None = None,
                    dt_max: float | None = None, steady_tol: float | None = None,
                    default_bc: BoundaryCondition | None = None, method: str = "direct",
                    rtol: float = 1e-10, maxiter: int | None = None, preconditioner: str = "auto",
                    stats: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Implicit Euler for du/dt - div(delta grad u) = f from t0 to t_end.

    Returns times (s,) float64 (times[0] = t0, times[-1] = t_end unless stopped at a
    steady state) and solutions (s, n_points) float64 (solutions[0] = u0 as given, NaN
    at unused points). Data as in :func:`solve`; f and the boundary values may depend
    on t (evaluated at the end of each step). u0: number, u0(x, y) or (n,) array.

    Fixed steps (adaptive=False): steps of dt, the last one shortened to end at t_end;
    one factorisation serves all steps of equal length.

    Adaptive (adaptive=True): step doubling. Each step of length dt is also taken as two
    steps of dt/2; their difference estimates the local error of the half steps,
    err = max|u_half - u_full| / (atol + tol * max|u_half|). If err <= 1 both half steps
    are accepted (and stored); the next dt is doubled if err < 1/4 (the error of
    implicit Euler grows like dt^2 locally), else kept; if err > 1 the step is retried
    with dt/2. dt thus stays on the ladder dt0 * 2^j, so the factorisations (kept for
    the four most recent step lengths) are reused. dt_min (default dt * 2^-20) and
    dt_max (default t_end - t0) bound it.

    steady_tol: stop when max|u^{n+1} - u^n| / dt <= steady_tol. stats: a dict, filled
    with "steps", "rejected", "factorizations", "linear_solves", "iterations".
    """
    disc = Discretization(grid, delta, f, bc if bc is not None else {}, default_bc)
    for name, val in (("t_end", t_end), ("dt", dt), ("t0", t0), ("tol", tol), ("atol", atol)):
        inputs.real(val, name)
    if not t_end > t0:
        raise InvalidInputError(f"t_end = {t_end} must be greater than t0 = {t0}")
    if not dt > 0:
        raise InvalidInputError(f"dt = {dt} must be positive")
    dt_min = dt * 2.0 ** -20 if dt_min is None else float(dt_min)
    dt_max = (t_end - t0) if dt_max is None else float(dt_max)
    steps = _StepCache(disc, 4, method=method, rtol=rtol, maxiter=maxiter, preconditioner=preconditioner)
    u = initial_values(disc, u0, t0)
    times, sols = [t0], [u.copy()]
    uf = u[disc.free]
    n_solves = [0]
    rhs_const = None if disc.time_dependent else disc.rhs(t0)

    def step(uf_old, t_new, h):
        b = disc.volumes / h * uf_old + (rhs_const if rhs_const is not None else disc.rhs(t_new))
        n_solves[0] += 1
        return steps.get(h)(b, x0=uf_old)

    def accept(uf_new, t_new):
        times.append(t_new)
        sols.append(disc.full(uf_new, t_new))

    t = t0
    h = float(dt)
    n_steps = n_rejected = 0
    eps = 1e-12 * (t_end - t0)
    while t < t_end - eps:
        h_try = min(h, dt_max)
        last = t + h_try >= t_end - eps
        if last and abs((t_end - t) - h_try) > 1e-9 * h_try:
            h_try = t_end - t   # a shorter last step (a full one that only rounding shortens is kept)
        if not adaptive:
            # end times t0 + k dt computed afresh (no drift from summing dt)
            t_new = t_end if last else t0 + (n_steps + 1) * h_try
            new = step(uf, t_new, h_try)
            change = np.max(np.abs(new - uf), initial=0.0) / h_try
            uf, t = new, t_new
            accept(uf, t)
            n_steps += 1
        else:
            full = step(uf, t + h_try, h_try)
            half1 = step(uf, t + 0.5 * h_try, 0.5 * h_try)
            half2 = step(half1, t + h_try, 0.5 * h_try)
            err = np.max(np.abs(half2 - full), initial=0.0) / (atol + tol * np.max(np.abs(half2), initial=0.0))
            if err > 1.0:
                n_rejected += 1
                h = 0.5 * h_try
                if h < dt_min:
                    raise SolverError(f"adaptive step size fell below dt_min = {dt_min:.3g} at t = {t:.6g}")
                continue
            accept(half1, t + 0.5 * h_try)
            change = np.max(np.abs(half2 - uf), initial=0.0) / h_try
            t_new = t_end if last else t + h_try
            uf, t = half2, t_new
            accept(uf, t)
            n_steps += 2
            if not last:
                h = h_try * 2.0 if err < 0.25 else h_try
                h = min(h, dt_max)
        if steady_tol is not None and change <= steady_tol:
            break
    if stats is not None:
        stats.update(steps=n_steps, rejected=n_rejected, factorizations=steps.factorizations,
                     linear_solves=n_solves[0],
                     iterations=steps.iterations)
    return np.array(times), np.array(sols)
