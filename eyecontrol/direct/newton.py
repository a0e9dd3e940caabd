"""Newton rootfinds of the static equilibrium, on the CasADi geometry.

Two formulations, both in the rotation vector ``u`` (smooth at primary
position, unlike ``(alpha, theta)`` whose alpha is undefined there) and
scaled by the orbit stiffness so that the residual is in radians:

``listing``
    Eq. (16), 2 unknowns ``(u_x, u_y)``, ``u_z = 0``:
    ``u - n_omega^R(u) x sum_i gamma_i c_i / K``; its x and y components are
    the two independent equations (the residual is orthogonal to n_omega^R,
    whose z component cos(theta/2) is positive).
``pulley``
    The full 3-D equilibrium, 3 unknowns: ``u - sum_i f_i r m_i(u) / K`` with
    ``m_i`` from eq. (5) and the pulley positions of ``params``.  Nothing
    assumes Listing's law; with mirror pulleys the torsion u_z comes out
    zero to round-off, so Listing's law emerges from the mechanics.

The Jacobian at primary is ``I - (d tau/du)/K``: the orbit's stiffness K
keeps the torsional row well conditioned even with silent muscles, so the
default start at primary position converges in at most 8 steps for forces
holding up to 45 degrees, silent muscles included (see the tests).  A start
from one recursive step is offered (``guess="recursive"``), but it
undershoots theta by about half and, with strong co-contraction, can lead
Newton to a far root: primary is the default for that reason.

One rootfinder is built per (params, model, solver, tol, max_iter, jit) and
cached; batches go through ``Function.map`` with two threads.  The default
``solver="auto"`` runs CasADi's ``fast_newton`` (plain Newton steps with a
dense QR, the cheapest plugin) and re-solves with ``newton`` only the cases it
leaves unconverged, so it is as robust as ``newton`` at the cost of the faster
one.  A single solve is evaluated through a Function buffer bound to numpy
arrays (``Function.buffer``): no DM is built per call, which is most of a
single solve's cost in Python.
"""

from __future__ import annotations

import math
import threading
import time
from functools import lru_cache

import casadi as ca
import numpy as np

from ..compiled import compile_function, compiler_available
from ..errors import InvalidInput, SolverNotFound
from ..geometry import casadi_geometry, insertion_points
from ..params import PlantParams
from ._result import THETA_MAX_DEFAULT, DirectResult, check_forces, finish
from .recursive import _check_settings

__all__ = ["direct_newton", "newton_iterates", "MODELS", "SOLVERS"]

MODELS = ("listing", "pulley")
SOLVERS = ("auto", "newton", "fast_newton", "kinsol")
_N_UNKNOWNS = {"listing": 2, "pulley": 3}
JIT_MIN_BATCH = 256  # below this the compile (once per machine, then cached) is not worth it
_DEFAULT_PARAMS = PlantParams()  # validated once; PlantParams is frozen
_LOCAL = threading.local()  # per-thread evaluation buffers (a buffer holds one call's memory)


@lru_cache(maxsize=16)
def _residual(params: PlantParams, model: str) -> ca.Function:
    """``(x, f) -> (g, gap)``: the scaled residual g [rad] and the torque gap ``K u - tau`` [N m].

    The rootfinder zeroes g; it returns gap evaluated at its solution, so one
    call gives the answer and its check.
    """
    G = casadi_geometry(params)
    f = ca.SX.sym("f", 4)
    scale = params.radius / params.K
    if model == "listing":
        x = ca.SX.sym("x", 2)
        q = G.rotvec_to_quat(ca.vertcat(x, 0))
        nR = ca.vertcat(-q[2], q[1], q[0])  # h3 cos(t/2) + (h3 x v) sin(t/2), plus sign
        C = ca.DM(insertion_points(params).T)
        cross = ca.horzcat(*[ca.cross(nR, C[:, i]) for i in range(4)])
        gamma = f * scale / ca.sqrt(ca.sum1(cross**2)).T  # eq. (16), divided by K
        u = ca.vertcat(x, 0)
        rhs = ca.cross(nR, C @ gamma)
        g = x - rhs[:2]
    else:
        x = ca.SX.sym("x", 3)
        m = G.torque_directions(G.rotvec_to_quat(x))  # eq. (5), 3 x 4
        u, rhs = x, scale * (m @ f)
        g = x - rhs
    return ca.Function(f"residual_{model}", [x, f], [g, params.K * (u - rhs)], ["x", "f"], ["g", "gap"])


@lru_cache(maxsize=64)
def _rootfinder(params: PlantParams, model: str, solver: str, tol: float, max_iter: int,
                jit: bool) -> ca.Function:
    """A rootfinder ``(x0, f) -> x``, built once and cached."""
    opts: dict = {"abstol": tol, "max_iter": max_iter, "error_on_fail": False}
    if solver != "kinsol":
        # a step below tol/1000 leaves a residual far below tol (the Jacobian is near I)
        opts["abstolStep"] = tol * 1e-3
    if solver == "newton":
        # sparse LU: CasADi's default dense QR underflows on Jacobians with ~1e-158 entries (a muscle
        # with a denormal-scale force) and stops at primary; newton is the robust fallback of "auto"
        opts["linear_solver"] = "csparse"
    try:
        rf = ca.rootfinder(f"direct_{model}_{solver}", solver, _residual(params, model), opts)
    except RuntimeError as exc:
        raise SolverNotFound(f"CasADi rootfinder {solver!r} is not available: {exc}; "
                             f"use one of {SOLVERS}") from exc
    if not jit:
        return rf
    n = _N_UNKNOWNS[model]
    x0, f = ca.MX.sym("x0", n), ca.MX.sym("f", 4)
    try:
        # compiled once, then loaded from the on-disk cache by later processes
        return compile_function(ca.Function(f"direct_{model}_{solver}_tol{tol:.0e}_it{max_iter}".replace("-", "m")
                                            .replace("+", "p"), [x0, f], rf(x0, f)))
    except RuntimeError as exc:
        raise SolverNotFound(f"JIT compilation of the {solver!r} rootfinder failed ({exc}); only "
                             "'fast_newton' can be code-generated, and a C compiler is needed; "
                             "use jit=False") from exc


@lru_cache(maxsize=64)
def _mapped(rf: ca.Function, n: int) -> ca.Function:
    return rf.map(n, "thread", 2) if n > 1 else rf


def _initial_guess(guess: object, flat: np.ndarray, params: PlantParams, n_unknowns: int) -> np.ndarray:
    """Starting points (N, n_unknowns): primary, one recursive step (eqs. 17-19), or given."""
    if isinstance(guess, str):
        if guess == "primary":
            return np.zeros((flat.shape[0], n_unknowns))
        if guess == "recursive":
            # one step from n_omega^R = h3: u = h3 x sum f_i r c_i / (K sin(beta)), in Listing's plane
            u1 = np.cross([0.0, 0.0, 1.0], flat @ insertion_points(params)) * (
                params.radius / (params.K * math.sin(params.beta)))
            return u1[:, :n_unknowns]
        raise InvalidInput(f"guess must be 'primary', 'recursive' or an array, got {guess!r}")
    x0 = np.broadcast_to(np.asarray(guess, dtype=float), flat.shape[:1] + (3,))
    if not np.all(np.isfinite(x0)):
        raise InvalidInput("guess must be finite rotation vectors [rad]")
    return np.array(x0[:, :n_unknowns])


def _check_model(model: str, solver: str) -> None:
    if model not in MODELS:
        raise InvalidInput(f"unknown model {model!r}; expected one of {MODELS}")
    if solver not in SOLVERS:
        raise SolverNotFound(f"unknown rootfinder {solver!r}; expected one of {SOLVERS}")


class _Buffer:
    """Numpy arrays bound to one rootfinder's inputs and outputs (``Function.buffer``).

    Evaluating through it skips the DM conversions of a Python call, which cost
    more than the solve itself for one case.
    """

    def __init__(self, rf: ca.Function, n_unknowns: int, solver: str) -> None:
        self.rf = rf  # keeps the Function (and its id) alive
        self.x0, self.f = np.zeros(n_unknowns), np.zeros(4)
        self.x, self.gap = np.zeros(n_unknowns), np.zeros(3)
        self.buf, self.run = rf.buffer()
        for i, a in enumerate((self.x0, self.f)):
            self.buf.set_arg(i, memoryview(a))
        for i, a in enumerate((self.x, self.gap)):
            self.buf.set_res(i, memoryview(a))
        # kinsol and jit-compiled solvers do not report iterations; CasADi's
        # newton counts its final residual check, fast_newton counts steps
        self.counts = solver != "kinsol" and rf.class_name() not in ("MXFunction", "External")
        self.offset = 1 if solver == "newton" else 0

    def __call__(self, x0: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray, int | None]:
        self.x0[:] = x0
        self.f[:] = f
        self.run()
        iters = int(self.buf.stats()["iter_count"]) - self.offset if self.counts else None
        return self.x[None].copy(), self.gap[None].copy(), iters


def _buffer(rf: ca.Function, n_unknowns: int, solver: str) -> _Buffer:
    cache = _LOCAL.__dict__.setdefault("buffers", {})
    b = cache.get(id(rf))
    if b is None or b.rf is not rf:
        b = cache[id(rf)] = _Buffer(rf, n_unknowns, solver)
    return b


def _solve(x0: np.ndarray, flat: np.ndarray, rf: ca.Function,
           solver: str) -> tuple[np.ndarray, np.ndarray, int | None]:
    """Run the rootfinder on every case: (x (N, n), gap (N, 3) [N m], iterations).

    Iterations are known only for a single solve without JIT.
    """
    n = flat.shape[0]
    if n == 1:
        return _buffer(rf, x0.shape[1], solver)(x0[0], flat[0])
    x, gap = _mapped(rf, n)(ca.DM(x0.T), ca.DM(flat.T))
    return np.array(x).T, np.array(gap).T, None


def _converged(x: np.ndarray, gap: np.ndarray, K: float, tol: float, n_unknowns: int) -> np.ndarray:
    """Cases whose scaled residual ``|g|_inf`` [rad] met ``tol``, (N,)."""
    scaled = np.max(np.abs(gap[:, :n_unknowns]), axis=-1) / K
    # tol plus a few ulps: numpy and CasADi round the same residual differently
    return np.all(np.isfinite(x), axis=-1) & (scaled <= tol * (1 + 1e-6) + 1e-15)


def _rootfind(x0: np.ndarray, flat: np.ndarray, params: PlantParams, model: str, solver: str,
              tol: float, max_iter: int, jit: bool) -> tuple[np.ndarray, np.ndarray, int | None, float]:
    """(x, gap, iterations, build time): one rootfinder, or for ``auto`` fast_newton then newton."""
    t0 = time.perf_counter()
    first = "fast_newton" if solver == "auto" else solver
    rf = _rootfinder(params, model, first, tol, max_iter, jit)
    build = time.perf_counter() - t0
    x, gap, iterations = _solve(x0, flat, rf, first)
    if solver != "auto":
        return x, gap, iterations, build
    redo = ~_converged(x, gap, params.K, tol, x0.shape[1])
    if redo.any():  # plain Newton steps stalled or diverged: the newton plugin on those cases only
        t0 = time.perf_counter()
        rf = _rootfinder(params, model, "newton", tol, max_iter, False)
        build += time.perf_counter() - t0
        x[redo], gap[redo], it = _solve(x0[redo], flat[redo], rf, "newton")
        iterations = it if flat.shape[0] == 1 else None
    return x, gap, iterations, build


def direct_newton(forces: object, params: PlantParams | None = None, *, model: str = "listing",
                  tol: float = 1e-12, max_iter: int = 50, solver: str = "auto",
                  guess: object = "primary", jit: bool | None = None,
                  theta_max: float = THETA_MAX_DEFAULT) -> DirectResult:
    """Orientation held by the forces, by a CasADi Newton rootfind.

    Parameters
    ----------
    forces
        (..., 4) muscle forces [N].  A batch is solved by one mapped rootfinder.
    params
        Plant parameters; pulley positions (``pulley_shift``, ``pulleys``)
        matter to the ``pulley`` model only.
    model
        ``"listing"``: eq. (16), 2 unknowns.  ``"pulley"``: the 3-D
        equilibrium ``tau(u) = sum f_i r m_i(u) = K u`` with eq. (5).
    tol
        Stop when the scaled residual ``|g|_inf`` [rad] is below ``tol``.
    max_iter
        Largest number of Newton steps.
    solver
        ``"auto"`` (the default): CasADi's ``fast_newton``, then ``newton`` for
        the cases it leaves unconverged.  Or one CasADi rootfinder plugin:
        ``"newton"``, ``"fast_newton"`` or ``"kinsol"``.
    guess
        ``"primary"``, ``"recursive"`` (one step of eqs. 17-19) or rotation
        vectors (..., 3) [rad].
    jit
        Compile the rootfinder with the system C compiler (``fast_newton``
        and ``auto``, whose fallback stays interpreted); the library is cached
        on disk (:mod:`eyecontrol.compiled`).  ``None`` (the default) compiles
        for batches of at least ``JIT_MIN_BATCH`` cases when a compiler is
        found, and quietly stays interpreted when compiling fails.
    theta_max
        Supported range [rad]; a larger equilibrium raises :class:`Infeasible`.

    Returns
    -------
    DirectResult
        ``residuals`` is ``|K u - tau(u)|`` [N m] at the solution (for
        ``listing``, tau is eq. 16's right-hand side).

    Raises
    ------
    InvalidInput, SolverNotFound
        Bad forces, model, settings or solver name.
    NotConverged, Infeasible
        As :func:`direct_recursive`; ``result=`` holds the last iterate.
    """
    params = _DEFAULT_PARAMS if params is None else params
    f = check_forces(forces)
    _check_settings(tol, max_iter, theta_max)
    _check_model(model, solver)
    shape = f.shape[:-1]
    flat = f.reshape(-1, 4)
    n_unknowns = _N_UNKNOWNS[model]
    x0 = _initial_guess(guess, flat, params, n_unknowns)

    if jit is None:  # compile batches when a compiler is there; single solves report their iterations
        jit = solver in ("auto", "fast_newton") and flat.shape[0] >= JIT_MIN_BATCH and compiler_available()
        try:
            _rootfinder(params, model, "fast_newton" if solver == "auto" else solver, float(tol), int(max_iter),
                        jit)
        except SolverNotFound:
            jit = False
    t0 = time.perf_counter()
    x, gap, iterations, build = _rootfind(x0, flat, params, model, solver, float(tol), int(max_iter), bool(jit))
    solve_time = time.perf_counter() - t0 - build

    u = x if n_unknowns == 3 else np.concatenate([x, np.zeros((x.shape[0], 1))], axis=1)
    finite = np.all(np.isfinite(u), axis=-1)
    converged = _converged(x, gap, params.K, tol, n_unknowns)
    residuals = np.sqrt(np.einsum("ij,ij->i", gap, gap))
    return finish(
        u=u.reshape(shape + (3,)), forces=f, converged=converged.reshape(shape),
        diverged=~finite.reshape(shape), residuals=residuals.reshape(shape), theta_max=theta_max,
        method="newton", model=model, solver=f"casadi {solver}" + (" (jit)" if jit else ""),
        iterations=iterations, build_time_s=build, solve_time_s=solve_time, tol=tol,
    )


def newton_iterates(forces: object, params: PlantParams | None = None, *, model: str = "listing",
                    steps: int = 8, solver: str = "newton") -> np.ndarray:
    """Rotation vectors after 0, 1, ..., ``steps`` Newton steps from primary, shape (steps + 1, ..., 3).

    For convergence plots: each entry is the rootfinder stopped at that many
    steps (``tol`` 1e-300, so only ``max_iter`` stops it).
    """
    params = _DEFAULT_PARAMS if params is None else params
    f = check_forces(forces)
    _check_model(model, solver)
    if solver == "auto":
        raise InvalidInput("newton_iterates needs one rootfinder, not 'auto'; use 'newton' or 'fast_newton'")
    flat = f.reshape(-1, 4)
    n_unknowns = _N_UNKNOWNS[model]
    out = [np.zeros(flat.shape[:1] + (3,))]
    for k in range(1, steps + 1):
        rf = _rootfinder(params, model, solver, 1e-300, k, False)
        x, _, _ = _solve(np.zeros((flat.shape[0], n_unknowns)), flat, rf, solver)
        out.append(np.concatenate([x, np.zeros((x.shape[0], 3 - n_unknowns))], axis=1))
    return np.stack(out).reshape((steps + 1,) + f.shape[:-1] + (3,))
