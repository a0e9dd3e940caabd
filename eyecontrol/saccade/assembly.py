"""Sparse constraint Jacobian and Lagrangian Hessian of the lifted multiple-shooting NLP.

The NLP's constraints are ``S = K M`` copies of one integration step,
``g_j = phi(x_j, u_{k(j)}, T_{k(j)}) - x_{j+1}``, with ``k(j) = j // M``.  The
duration has one copy ``T_k`` per interval (tied by ``T_k = T_{k+1}`` with
free time): a single duration variable would be a dense column in the
Jacobian and a dense row in the Hessian, and the sparse factorisation of the
KKT system fills in and slows down by orders of magnitude.  CasADi
would differentiate the mapped step through its MX graph; here each step's
Jacobian (11 x 20 for the four recti with one state each; ``nx x (nx + 2 N + 1)``
for N muscles) and the Hessian of its Lagrangian and effort (20 x 20, upper
triangle) are small SX Functions,
mapped over the steps and scattered into
the global sparse matrices by a fixed index pattern.  Entries that several
steps share (the drive of an interval and the duration) are summed with a
constant matrix product.  The step Functions may be compiled
(:mod:`eyecontrol.compiled`), which is where the speed comes from.

The objective's per-step term comes from the cost (:mod:`.costs`): by default
the effort, otherwise the cost's ``stage`` of :class:`StepSymbols`, with
per-step parameters ``theta``.  Its Hessian is part of the step's Lagrangian
Hessian, so a cost adds no Hessian entries of its own beyond its cost of time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .integrator import etdrk4_step, rk4_step

__all__ = ["StepSymbols", "StepFunctions", "step_functions", "jacobian_function", "hessian_function"]


@dataclass(frozen=True)
class StepSymbols:
    """The symbols of one lifted integration step that a cost's per-step term is written in (SI units).

    ``x``, ``x1``: the (unscaled) state at the step's start and end; ``u`` its
    controls; ``h`` its length [s]; ``Ts`` the duration over ``T_REF``;
    ``n0``, ``n1`` the drives at its start and end (linear in time between);
    ``rate(x, u)`` the ODE; ``theta`` the cost's per-step parameters;
    ``t_ref`` the duration scale [s].
    """

    x: ca.SX
    x1: ca.SX
    u: ca.SX
    h: ca.SX
    Ts: ca.SX
    n0: ca.SX
    n1: ca.SX
    rate: ca.Function
    theta: ca.SX
    t_ref: float

    def drive_squares(self) -> ca.SX:
        """``int_step N_i^2 dt / t_ref`` per drive, exact for drives linear in time (Simpson's rule)."""
        n0, n1 = self.n0, self.n1
        return self.h / (3 * self.t_ref) * (n0 * n0 + n0 * n1 + n1 * n1)


class StepFunctions:
    """One integration step in scaled variables, its cost, Jacobian and Lagrangian Hessian.

    The step is classical RK4, or with ``linear`` (the diagonal of the plant's
    viscous mode, :func:`.integrator.viscous_rates`) the exponential RK4 of
    :func:`.integrator.etdrk4_step`.

    ``step(xs, u, Ts, c) -> xs_next``: state ``x = scale * xs``, controls ``u``,
    duration ``T = T_REF * Ts``, step length ``h = c * Ts`` (``c = T_REF / (K M)``).
    ``cost(xs, u, Ts, c[, theta])`` is the objective's term of the step: by default
    (``terms=None``) the effort ``int_step sum_i N_i^2 dt / T_REF``, exact for a
    drive ``N = drive(x, u)`` that is linear in time over the step (Simpson's
    rule); otherwise ``terms.stage(StepSymbols)`` with ``terms.n_theta``
    per-step parameters ``theta`` (:mod:`.costs`).
    ``jac(xs, u, Ts, c) -> d xs_next / d(xs, u, Ts)``.
    ``hess(xs, u, Ts, c, lam, sigma[, theta]) -> triu hessian of lam . step + sigma cost``.
    """

    def __init__(self, rate: ca.Function, drive: ca.Function, nx: int, nu: int, scale: np.ndarray,
                 t_ref: float, linear: np.ndarray | None = None, terms: Any = None) -> None:
        xs, u = ca.SX.sym("xs", nx), ca.SX.sym("u", nu)
        Ts, c = ca.SX.sym("Ts"), ca.SX.sym("c")
        lam, sigma = ca.SX.sym("lam", nx), ca.SX.sym("sigma")
        S = ca.DM(scale)
        x, h = S * xs, c * Ts
        x1 = rk4_step(rate, x, u, h) if linear is None else etdrk4_step(rate, linear, x, u, h)
        nxt = x1 / S
        n0, n1 = drive(x, u), drive(x1, u)
        n_theta = 0 if terms is None else int(terms.n_theta)
        theta = ca.SX.sym("theta", n_theta)
        if terms is None:  # the effort: these expressions and names are those of every earlier build
            stage = h / (3 * t_ref) * ca.sum1(n0 * n0 + n0 * n1 + n1 * n1)
            cost_name, hess_name = "saccade_step_effort", "saccade_step_hess"
        else:
            stage = terms.stage(StepSymbols(x, x1, u, h, Ts, n0, n1, rate, theta, t_ref))
            cost_name, hess_name = f"saccade_step_cost_{terms.kind}", f"saccade_step_hess_{terms.kind}"
        extra = [theta] if n_theta else []
        z = ca.vertcat(xs, u, Ts)
        lagr = ca.dot(lam, nxt) + sigma * stage
        hess = ca.triu(ca.hessian(lagr, z)[0])
        opts = {"cse": True}
        self.nx, self.nu, self.n_theta = nx, nu, n_theta
        self.step = ca.Function("saccade_step", [xs, u, Ts, c], [nxt], opts)
        self.cost = ca.Function(cost_name, [xs, u, Ts, c, *extra], [stage], opts)
        self.jac = ca.Function("saccade_step_jac", [xs, u, Ts, c], [ca.jacobian(nxt, z)], opts)
        self.hess = ca.Function(hess_name, [xs, u, Ts, c, lam, sigma, *extra], [hess], opts)

    @classmethod
    def from_functions(cls, step: ca.Function, cost: ca.Function, jac: ca.Function,
                       hess: ca.Function) -> "StepFunctions":
        """The four Functions built earlier (e.g. loaded from disk), as a :class:`StepFunctions`."""
        out = object.__new__(cls)
        out.nx, out.nu = cost.size1_in(0), cost.size1_in(1)
        out.n_theta = cost.size1_in(4) if cost.n_in() > 4 else 0
        out.step, out.cost, out.jac, out.hess = step, cost, jac, hess
        return out

    def functions(self) -> tuple[ca.Function, ca.Function, ca.Function, ca.Function]:
        """``(step, cost, jac, hess)``, the arguments of :meth:`from_functions`."""
        return self.step, self.cost, self.jac, self.hess

    def compiled(self, compile_fn) -> "StepFunctions":
        """The same Functions replaced by ``compile_fn(f)`` (native code); the cost stays SX."""
        return StepFunctions.from_functions(compile_fn(self.step), self.cost, compile_fn(self.jac),
                                            compile_fn(self.hess))


def step_functions(rate: ca.Function, drive: ca.Function, nx: int, nu: int, scale: np.ndarray,
                   t_ref: float, linear: np.ndarray | None = None, terms: Any = None) -> StepFunctions:
    """Build the per-step Functions for the rate ``rate(x, u)`` (see :class:`StepFunctions`)."""
    return StepFunctions(rate, drive, nx, nu, scale, t_ref, linear, terms)


def _local_columns(nx: int, nu: int, n_nodes: int, n_steps: int, substeps: int) -> np.ndarray:
    """(n_steps, nx + nu + 1) global variable index of each step's local variables."""
    j = np.arange(n_steps)
    nX = nx * n_nodes
    cols_x = nx * j[:, None] + np.arange(nx)
    cols_u = nX + nu * (j // substeps)[:, None] + np.arange(nu)
    cols_t = (nX + nu * (n_steps // substeps) + j // substeps)[:, None]
    return np.hstack([cols_x, cols_u, cols_t])


def _ccs(nrow: int, ncol: int, rows: np.ndarray, cols: np.ndarray) -> tuple[ca.Sparsity, np.ndarray]:
    """Sparsity of the triplets and the permutation that puts values in its nonzero order."""
    order = np.lexsort((rows, cols))
    sp = ca.Sparsity.triplet(nrow, ncol, rows[order].tolist(), cols[order].tolist())
    if sp.nnz() != len(rows):
        raise RuntimeError("internal error: duplicate entries in the saccade NLP's sparsity pattern")
    return sp, order


def _mapped(f: ca.Function, n: int, threads: int) -> ca.Function:
    """``f`` over ``n`` steps, on ``threads`` threads (the steps are independent)."""
    return f.map(n, "serial") if threads <= 1 else f.map(n, "thread", int(threads))


def jacobian_function(fns: StepFunctions, Xs: ca.MX, Uexp: ca.MX, Texp: ca.MX, c: float | ca.DM,
                      n_steps: int, substeps: int, nw: int, tie_durations: bool,
                      linear: tuple[np.ndarray, np.ndarray, np.ndarray], threads: int = 1) -> ca.MX:
    """The sparse Jacobian ``dg/dw`` as an MX expression.

    Rows: the ``nx n_steps`` defects, then (``tie_durations``) the ``K - 1``
    rows ``T_k - T_{k+1}``, then constant linear rows given as triplets
    ``linear = (rows, cols, values)`` counted from the end of those.  The
    step Jacobians are evaluated on ``threads`` threads.
    """
    nx = fns.nx
    sp_loc = fns.jac.sparsity_out(0)
    r_loc, c_loc = (np.array(a) for a in sp_loc.get_triplet())
    cols = _local_columns(nx, fns.nu, n_steps + 1, n_steps, substeps)
    j = np.arange(n_steps)[:, None]
    rows_j = (nx * j + r_loc).ravel()
    cols_j = cols[:, c_loc].ravel()
    rows_i = (nx * j + np.arange(nx)).ravel()
    cols_i = (nx * (j + 1) + np.arange(nx)).ravel()
    n_int = n_steps // substeps
    n_tie = n_int - 1 if tie_durations else 0
    k = np.arange(n_tie)
    t0 = nw - n_int
    rows_t = np.r_[nx * n_steps + k, nx * n_steps + k]
    cols_t = np.r_[t0 + k, t0 + k + 1]
    r_lin, c_lin, v_lin = linear
    n_lin = int(r_lin.max()) + 1 if len(r_lin) else 0
    sp, order = _ccs(nx * n_steps + n_tie + n_lin, nw, np.r_[rows_j, rows_i, rows_t, nx * n_steps + n_tie + r_lin],
                     np.r_[cols_j, cols_i, cols_t, c_lin])
    blocks = _mapped(fns.jac, n_steps, threads)(Xs[:, :n_steps], Uexp, Texp, c)
    values = ca.vertcat(blocks.nz[:], -ca.DM.ones(nx * n_steps), ca.DM.ones(n_tie), -ca.DM.ones(n_tie),
                        ca.DM(v_lin))
    return ca.MX(sp, values[order.tolist()])


def hessian_function(fns: StepFunctions, Xs: ca.MX, Uexp: ca.MX, Texp: ca.MX, c: float | ca.DM, lam: ca.MX,
                     sigma: ca.MX, extra_tt: ca.MX, n_steps: int, substeps: int, nw: int,
                     threads: int = 1, theta: ca.MX | None = None) -> ca.MX:
    """The upper triangle of the Lagrangian's Hessian (nw x nw) as an MX expression.

    ``lam`` (nx x n_steps) are the constraint multipliers, ``sigma``
    (1 x n_steps) each step's effort weight times the objective multiplier,
    ``extra_tt`` the cost of time's second derivative, which the objective
    puts on the last interval's duration, ``theta`` (n_theta x n_steps) the
    cost's per-step parameters, if it has any.  The step Hessians are evaluated on
    ``threads`` threads.
    """
    nx = fns.nx
    nz = nx + fns.nu
    sp_loc = fns.hess.sparsity_out(0)
    a_loc, b_loc = (np.array(v) for v in sp_loc.get_triplet())
    per_step = a_loc < nx  # (a <= b) entries touching a state are unique to their step
    shared = ~per_step  # drive and duration entries: summed over an interval
    tt = np.flatnonzero((a_loc[shared] == nz) & (b_loc[shared] == nz))
    if len(tt) != 1:
        raise RuntimeError("internal error: the step's Hessian has no duration-duration entry")
    n_int = n_steps // substeps
    cols = _local_columns(nx, fns.nu, n_steps + 1, n_steps, substeps)

    e1, e2 = np.flatnonzero(per_step), np.flatnonzero(shared)
    rows1 = cols[:, a_loc[e1]].ravel()
    cols1 = cols[:, b_loc[e1]].ravel()
    first = np.arange(n_int) * substeps  # one representative step per interval
    rows2 = cols[first][:, a_loc[e2]].ravel()
    cols2 = cols[first][:, b_loc[e2]].ravel()
    sp, order = _ccs(nw, nw, np.r_[rows1, rows2], np.r_[cols1, cols2])

    extra = [theta] if fns.n_theta else []
    blocks = _mapped(fns.hess, n_steps, threads)(Xs[:, :n_steps], Uexp, Texp, c, lam, sigma, *extra)
    H = ca.reshape(blocks.nz[:], sp_loc.nnz(), n_steps)
    v1 = ca.vec(H[e1.tolist(), :])
    n2 = len(e2)
    summer = ca.DM(np.kron(np.ones((1, substeps)), np.eye(n2)))  # adds the substeps of an interval
    last_tt = np.zeros((n2, n_int))
    last_tt[tt[0], -1] = 1.0
    v2 = ca.mtimes(summer, ca.reshape(H[e2.tolist(), :], n2 * substeps, n_int)) + extra_tt * ca.DM(last_tt)
    values = ca.vertcat(v1, ca.vec(v2))
    return ca.MX(sp, values[order.tolist()])
