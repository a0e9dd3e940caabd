"""Least-effort muscle forces through qpsolvers (Section 4.2, reformulated as a QP).

``min 1/2 sum_i (f_i - tone)^2`` subject to the two independent rows of the
equilibrium eq. (24), built from the CasADi geometry
(:func:`equilibrium_matrix`), and ``fmin <= f_i <= fmax``.  The rows are divided
by the radius r before they reach a solver, so that every coefficient is of
order one and the solver tolerances are in newtons.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import Infeasible, InvalidInput, NotConverged, SolverNotFound
from ..limits import THETA_MAX_DEG
from ..params import PlantParams
from ..validation import float_array, require_paper_muscles, validate_listing_angles
from .equilibrium import matrix_rows
from .exact import binding_bound_message, check_qp_settings, qp_forces_exact, solve_box_qp
from .result import InverseResult

__all__ = ["qp_forces", "available_qp_solvers", "resolve_qp_solver", "solve_one", "SOLVER_SETTINGS", "EXACT", "OSQPSession"]

EXACT = "exact"  # the built-in batched active-set solver, offered next to the qpsolvers backends

def _osqp_polish_key() -> str:
    """OSQP 1.x renamed the setting ``polish`` to ``polishing``."""
    try:
        from importlib.metadata import version

        return "polishing" if int(version("osqp").split(".")[0]) >= 1 else "polish"
    except Exception:  # noqa: BLE001 - metadata missing: the newer name
        return "polishing"


_OSQP_POLISH = _osqp_polish_key()

# Settings tight enough for forces to 1e-8 N (the defaults of the first-order and
# interior-point solvers stop near 1e-5..1e-8).
SOLVER_SETTINGS: dict[str, dict[str, Any]] = {
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "eps_prim_inf": 1e-12, "eps_dual_inf": 1e-12,
             _OSQP_POLISH: True, "max_iter": 200_000},
    # the objective is quadratic in the forces: a gap of 1e-12 N^2 would leave 1e-6 N at a zero force
    "clarabel": {"tol_gap_abs": 1e-17, "tol_gap_rel": 1e-13, "tol_feas": 1e-13, "tol_ktratio": 1e-10,
                 "max_iter": 400},
    "proxqp": {"eps_abs": 1e-12, "eps_rel": 0.0},
    # HiGHS regularises QPs by 1e-7 by default, which moves forces by ~6e-8 N; P = I needs none.
    "highs": {"qp_regularization_value": 1e-12},
    "scs": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000},
    "piqp": {"eps_abs": 1e-11, "eps_rel": 1e-11},
}
# A converged answer may sit this far outside a bound [N]; it is projected back (well below 1e-8 N).
_BOUND_SLACK_N = 1e-9
_highs_quiet = False


def _qpsolvers():
    import qpsolvers

    return qpsolvers


def available_qp_solvers() -> list[str]:
    """Names of the installed qpsolvers backends, sorted."""
    return sorted(_qpsolvers().available_solvers)


def resolve_qp_solver(name: str) -> str:
    """Normalise a backend name; SolverNotFound (listing the installed ones) when it is not usable."""
    if not isinstance(name, str):
        raise SolverNotFound(f"the QP solver must be named by a string, got {name!r}; installed: "
                             f"{', '.join(available_qp_solvers())}, or {EXACT!r}")
    key = name.strip().lower()
    installed = available_qp_solvers()
    if key == EXACT or key in installed:
        return key
    known = " (known to qpsolvers but not installed)" if hasattr(_qpsolvers(), f"{key}_solve_qp") else ""
    raise SolverNotFound(
        f"unknown or uninstalled QP solver {name!r}{known}; installed: {', '.join(installed)}, "
        f"or {EXACT!r} (the built-in exact batched solver)"
    )


@contextlib.contextmanager
def _stdout_to_devnull() -> Iterator[None]:
    """Silence C-level writes to stdout (HiGHS prints a banner when its first instance is made)."""
    try:
        fd = os.dup(1)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)


def _prepare(solver: str) -> None:
    global _highs_quiet
    if solver == "highs" and not _highs_quiet:
        import highspy

        with _stdout_to_devnull():
            highspy.Highs()
        _highs_quiet = True


def _problem(A: np.ndarray, b: np.ndarray, tone: float, fmin: float, fmax: float, sparse: bool):
    qps = _qpsolvers()
    n = A.shape[-1]  # one variable per muscle
    P = np.eye(n)
    if sparse:
        import scipy.sparse as sp

        P, A = sp.eye(n, format="csc"), sp.csc_matrix(A)
    lb = np.full(n, fmin)
    ub = np.full(n, fmax) if math.isfinite(fmax) else None
    return qps.Problem(P, np.full(n, -tone), A=A, b=b, lb=lb, ub=ub)


def _status(solution: Any) -> tuple[str, int]:
    info = (solution.extras or {}).get("info") if solution is not None else None
    if info is not None and hasattr(info, "status"):
        return str(info.status), int(getattr(info, "iter", 0) or 0)
    return ("optimal" if solution is not None and solution.found else "failed"), 0


def solve_one(name: str, problem: Any, opts: dict[str, Any], fmin: float,
              fmax: float) -> tuple[np.ndarray | None, Any, str, int, Exception | None]:
    """One backend solve of a qpsolvers ``problem``, its own errors caught.

    Returns the forces (None unless found, finite and within the bounds), the
    solution, its status, its iterations and the backend's exception, if any.
    """
    error: Exception | None = None
    solution = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            solution = _qpsolvers().solve_problem(problem, name, **opts)
    except Exception as exc:  # noqa: BLE001 - a backend's own error, wrapped by the caller
        error = exc
    status, iters = _status(solution)
    x = None if solution is None or not solution.found else solution.x
    if x is not None and (not np.all(np.isfinite(x)) or np.any(x < fmin - _BOUND_SLACK_N)
                          or np.any(x > fmax + _BOUND_SLACK_N)):
        x, status = None, f"{status}, answer outside the bounds"
    return x, solution, status, iters, error


def qp_forces(
    alpha: ArrayLike,
    theta: ArrayLike,
    params: PlantParams | None = None,
    *,
    tone: float = 0.0,
    fmin: float = 0.0,
    fmax: float = math.inf,
    solver: str = "osqp",
    theta_max: float = math.radians(THETA_MAX_DEG),
    settings: dict[str, Any] | None = None,
) -> InverseResult:
    """Least-effort forces about a tonic level, solved by a qpsolvers backend.

    ``min 1/2 sum_i (f_i - tone)^2`` s.t. ``A f = b`` (the two rows of eq. 24,
    :func:`equilibrium_matrix`) and ``fmin <= f_i <= fmax``.  ``tone = 0`` is pure
    least effort: an antagonist falls silent.  ``tone > 0`` gives reciprocal
    innervation about the tonic level: the agonist rises above it, the
    antagonist falls below it, down to ``fmin``.

    Parameters
    ----------
    alpha, theta : Listing orientation(s) [rad] (eq. 41).  A batch is solved one
        QP at a time (use :func:`qp_forces_exact` for grids).
    params : plant parameters; the paper's by default.
    tone, fmin, fmax : tonic level and bounds [N].
    solver : any installed qpsolvers backend (:func:`available_qp_solvers`), or ``"exact"``.
        OSQP (the default) runs with ``eps_abs = eps_rel = 1e-10`` and polishing.
    theta_max : largest accepted ``theta`` [rad].
    settings : solver options that replace the defaults of :data:`SOLVER_SETTINGS`.

    Returns
    -------
    InverseResult
        ``iterations`` per orientation (an int array for a batch) where the backend reports
        them, else 0.  Converged only if every equilibrium residual, recomputed from the
        returned forces by the numpy geometry, is at most ``RESIDUAL_TOL_NM``, whatever
        the backend's own status says.  An empty batch gives an empty result.

    Raises
    ------
    InvalidInput
        Bad angles, parameters, settings (``RANGES``) or ``settings`` that is not a dict.
    SolverNotFound
        Unknown or uninstalled backend; the message lists the installed ones.
    Infeasible
        No forces within the bounds hold an orientation; the message names the binding bound.
    NotConverged
        The backend stopped without a solution although one exists, or its answer does not
        hold the orientation.
    """
    params = require_paper_muscles(params, "the two-row Listing QP (eq. 40)")
    name = resolve_qp_solver(solver)
    tone, fmin, fmax = check_qp_settings(tone, fmin, fmax)
    if settings is not None and not isinstance(settings, dict):
        raise InvalidInput(f"settings must be a dict of solver options or None, got {type(settings).__name__}")
    if name == EXACT:
        return qp_forces_exact(alpha, theta, params, tone=tone, fmin=fmin, fmax=fmax, theta_max=theta_max)
    a, t = validate_listing_angles(alpha, theta, theta_max=theta_max)
    _prepare(name)
    opts = dict(SOLVER_SETTINGS.get(name, {})) if settings is None else dict(settings)
    sparse = name in _qpsolvers().sparse_solvers
    t0 = time.perf_counter()
    A, b = matrix_rows(a, t, params)
    As, bs = A.reshape(-1, 2, 4) / params.radius, b.reshape(-1, 2) / params.radius
    build = time.perf_counter() - t0
    n = As.shape[0]
    f, y, z = np.empty((n, 4)), np.empty((n, 2)), np.empty((n, 4))
    iterations, statuses, solve = np.zeros(n, dtype=int), set(), 0.0
    for k in range(n):
        t1 = time.perf_counter()
        x, solution, status, iters, error = solve_one(name, _problem(As[k], bs[k], tone, fmin, fmax, sparse), opts,
                                                      fmin, fmax)
        solve += time.perf_counter() - t1
        iterations[k] = iters
        if x is None:
            _fail(name, status, error, As[k], bs[k], float(a.ravel()[k]), float(t.ravel()[k]), tone, fmin, fmax)
        statuses.add(status)
        f[k] = np.clip(x, fmin, fmax)
        yk = np.asarray(solution.y if solution.y is not None else [], dtype=float).ravel()
        zk = np.asarray(solution.z_box if solution.z_box is not None else [], dtype=float).ravel()
        y[k] = yk if yk.size == 2 else np.nan  # not every backend reports multipliers
        z[k] = zk if zk.size == 4 else np.nan
    f = f.reshape(a.shape + (4,))
    return InverseResult.from_forces(
        f, a, t, params, method="qp", solver=name, status=", ".join(sorted(statuses)) or "optimal",
        iterations=iterations, tone=tone, fmin=fmin, fmax=fmax,
        lagrange_eq=(y / params.radius).reshape(a.shape + (2,)), lagrange_box=z.reshape(a.shape + (4,)),
        build_time_s=build, solve_time_s=solve)


def _fail(name: str, status: str, error: Exception | None, A: np.ndarray, b: np.ndarray, alpha: float,
          theta: float, tone: float, fmin: float, fmax: float) -> None:
    """Raise Infeasible (naming the binding bound) or NotConverged for a failed backend solve."""
    if not solve_box_qp(A, b, tone, fmin, fmax).feasible:
        raise Infeasible(binding_bound_message(A, b, alpha, theta, tone, fmin, fmax),
                         status="infeasible") from error
    detail = f": {type(error).__name__}: {error}" if error is not None else ""
    raise NotConverged(
        f"{name} did not solve the QP at alpha = {math.degrees(alpha):g} deg, theta = {math.degrees(theta):g} deg "
        f"(status {status}{detail}); a solution exists: try another --solver, e.g. 'exact' or 'daqp'",
        status=status,
    ) from error


class OSQPSession:
    """One OSQP workspace reused across orientations: set up once, then ``update`` and solve.

    The constraint matrix ``[A; I]`` (equilibrium rows over the identity of the
    bounds) keeps a dense sparsity pattern, so every orientation only changes its
    values (``Ax``) and the bounds (``l``, ``u``); OSQP warm-starts from the last
    answer.  Rows are scaled by 1/r as in :func:`qp_forces`.

    Parameters
    ----------
    params, tone, fmin, fmax : as for :func:`qp_forces`.
    settings : OSQP settings; :data:`SOLVER_SETTINGS` ``["osqp"]`` by default.
    """

    def __init__(self, params: PlantParams | None = None, *, tone: float = 0.0, fmin: float = 0.0,
                 fmax: float = math.inf, settings: dict[str, Any] | None = None) -> None:
        import osqp
        import scipy.sparse as sp

        self.params = require_paper_muscles(params, "the two-row Listing QP (eq. 40)")
        self.tone, self.fmin, self.fmax = check_qp_settings(tone, fmin, fmax)
        if settings is not None and not isinstance(settings, dict):
            raise InvalidInput(f"settings must be a dict of OSQP options or None, got {type(settings).__name__}")
        opts = dict(SOLVER_SETTINGS["osqp"] if settings is None else settings)
        opts.setdefault("verbose", False)
        indptr = np.arange(0, 13, 3)
        indices = np.array([[0, 1, 2 + j] for j in range(4)]).ravel()
        A0, b0 = matrix_rows(np.array(0.0), np.array(0.1), self.params)
        self._osqp = osqp.OSQP()
        self._osqp.setup(sp.eye(4, format="csc"), np.full(4, -self.tone),
                         sp.csc_matrix((self._data(A0 / self.params.radius), indices, indptr), shape=(6, 4)),
                         *self._bounds(b0 / self.params.radius), **opts)
        self._solved = osqp.SolverStatus.OSQP_SOLVED

    @staticmethod
    def _data(A: np.ndarray) -> np.ndarray:
        return np.column_stack([A[0], A[1], np.ones(4)]).ravel()

    def _bounds(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.r_[b, np.full(4, self.fmin)], np.r_[b, np.full(4, self.fmax)]

    def solve_rows(self, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, str]:
        """Solve for one orientation given its rows ``A`` (2 x 4) [m] and ``b`` (2) [N m]."""
        A, b = float_array("A", A), float_array("b", b)
        if A.shape != (2, 4) or b.shape != (2,) or not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
            raise InvalidInput(f"A must be finite (2, 4) rows [m] and b a finite (2,) vector [N m], got shapes "
                               f"{A.shape} and {b.shape}")
        r = self.params.radius
        lower, upper = self._bounds(b / r)
        self._osqp.update(Ax=self._data(A / r), l=lower, u=upper)
        res = self._osqp.solve(raise_error=False)
        if res.info.status_val != self._solved:
            raise NotConverged(f"OSQP stopped with status {res.info.status}", status=str(res.info.status))
        return np.clip(res.x, self.fmin, self.fmax), str(res.info.status)
