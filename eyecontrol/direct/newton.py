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
one.  Every evaluation goes through a Function buffer bound to numpy arrays
(``Function.buffer``): no DM is built per call, which is most of a single
solve's cost in Python and a good part of a batch's.

Convergence is judged apart from the rootfinder: the torque gap
``K u - tau(u)`` is evaluated again at the returned ``u`` by its own Function
(compiled for batches when a C compiler is found).  The rootfinder's own
auxiliary output is not used: CasADi computes it at the iterate before the
last step.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from functools import lru_cache

import casadi as ca
import numpy as np

from ..compiled import compile_function, compiler_available
from ..errors import InvalidInput, SolverNotFound
from ..geometry import casadi_geometry, insertion_points, n_omega_R_parts
from ..limits import RANGES, check_int
from ..params import PlantParams
from ..paths import ca_elastic_torque
from ..validation import check_choice, check_forces, check_params, check_vectors, require_paper_muscles
from ._result import (NOT_REPORTED, RESIDUAL_TOL_FACTOR, THETA_MAX_DEFAULT, DirectResult, check_settings,
                      finish)

__all__ = ["direct_newton", "newton_iterates", "MODELS", "SOLVERS"]

MODELS = ("listing", "pulley")
SOLVERS = ("auto", "newton", "fast_newton", "kinsol")
GUESSES = ("primary", "recursive")
_N_UNKNOWNS = {"listing": 2, "pulley": 3}
JIT_MIN_BATCH = 256  # below this the compile (once per machine, then cached) is not worth it
_LOCAL = threading.local()  # per-thread evaluation buffers (a buffer holds one call's memory)
_BUFFERS_PER_THREAD = 16  # buffers kept per thread: each batch size has its own


@lru_cache(maxsize=16)
def _residual(params: PlantParams, model: str) -> ca.Function:
    """``(x, f) -> (g, gap)``: the scaled residual g [rad] and the torque gap ``K u - tau`` [N m]."""
    G = casadi_geometry(params)
    f = ca.SX.sym("f", params.n_muscles)
    scale = params.radius / params.K
    if model == "listing":
        x = ca.SX.sym("x", 2)
        q = G.rotvec_to_quat(ca.vertcat(x, 0))
        nR = ca.vertcat(*n_omega_R_parts(q[1], q[2], q[0]))  # eq. (20), plus sign
        C = ca.DM(insertion_points(params).T)
        cross = ca.horzcat(*[ca.cross(nR, C[:, i]) for i in range(4)])
        gamma = f * scale / ca.sqrt(ca.sum1(cross**2)).T  # eq. (16), divided by K
        u = ca.vertcat(x, 0)
        rhs = ca.cross(nR, C @ gamma)
        g = x - rhs[:2]
    elif params.path == "arc" and params.K3 == 0.0:
        x = ca.SX.sym("x", 3)
        m = G.torque_directions(G.rotvec_to_quat(x))  # eq. (5), 3 x 4
        u, rhs = x, scale * (m @ f)
        g = x - rhs
    else:  # any plant: the moment arms of eyecontrol.paths, the elastic torque with its cubic term
        x = ca.SX.sym("x", 3)
        u = x
        gap = ca_elastic_torque(x, params) - G.moment_arms(G.rotvec_to_quat(x)) @ f
        return ca.Function(f"residual_{model}", [x, f], [gap / params.K, gap], ["x", "f"], ["g", "gap"])
    return ca.Function(f"residual_{model}", [x, f], [g, params.K * (u - rhs)], ["x", "f"], ["g", "gap"])


@lru_cache(maxsize=16)
def _gap(params: PlantParams, model: str, compiled: bool) -> ca.Function:
    """``(x, f) -> K u - tau(u)`` [N m] alone: the check of a returned ``x``, native code when ``compiled``."""
    n = _N_UNKNOWNS[model]
    x, f = ca.MX.sym("x", n), ca.MX.sym("f", params.n_muscles)
    fn = ca.Function(f"direct_gap_{model}", [x, f], [_residual(params, model)(x, f)[1]], ["x", "f"], ["gap"])
    if compiled:
        try:
            return compile_function(fn)
        except SolverNotFound:  # no working compiler: the interpreted Function gives the same numbers
            pass
    return fn


@lru_cache(maxsize=64)
def _rootfinder(params: PlantParams, model: str, solver: str, tol: float, max_iter: int,
                jit: bool) -> ca.Function:
    """A rootfinder ``(x0, f) -> x`` (and the lagging gap, unused), built once and cached."""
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
    x0, f = ca.MX.sym("x0", n), ca.MX.sym("f", params.n_muscles)
    try:
        # compiled once, then loaded from the on-disk cache by later processes
        return compile_function(ca.Function(f"direct_{model}_{solver}_tol{tol:.0e}_it{max_iter}".replace("-", "m")
                                            .replace("+", "p"), [x0, f], rf(x0, f)))
    except RuntimeError as exc:
        raise SolverNotFound(f"JIT compilation of the {solver!r} rootfinder failed ({exc}); only "
                             "'fast_newton' can be code-generated, and a C compiler is needed; "
                             "use jit=False") from exc


@lru_cache(maxsize=64)
def _mapped(fn: ca.Function, n: int, threads: int) -> ca.Function:
    if n == 1:
        return fn
    return fn.map(n, "thread", threads) if threads > 1 else fn.map(n)


def _initial_guess(guess: object, flat: np.ndarray, params: PlantParams, n_unknowns: int) -> np.ndarray:
    """Starting points (N, n_unknowns): primary, one recursive step (eqs. 17-19), or given."""
    if isinstance(guess, str):
        check_choice("guess", guess, GUESSES)
        if guess == "primary":
            return np.zeros((flat.shape[0], n_unknowns))
        # one step from n_omega^R = h3: u = h3 x sum f_i r c_i / (K sin(beta)), in Listing's plane
        u1 = np.cross([0.0, 0.0, 1.0], flat @ insertion_points(params)) * (
            params.radius / (params.K * math.sin(params.beta)))
        return u1[:, :n_unknowns]
    x0 = check_vectors("guess", guess, 3, " [rad]")
    try:
        x0 = np.broadcast_to(x0, flat.shape[:1] + (3,)) if x0.ndim == 1 else x0.reshape(flat.shape[0], 3)
    except ValueError:
        raise InvalidInput(f"guess must be one rotation vector (3,) or one per case (..., 3) [rad], got shape "
                           f"{x0.shape} for {flat.shape[0]} cases") from None
    r = RANGES["start_theta"]
    if np.any(np.linalg.norm(x0, axis=-1) > math.radians(r.hi)):
        raise InvalidInput(f"guess must lie within {r.hi:g} deg of primary ({r.why}), got "
                           f"{math.degrees(float(np.max(np.linalg.norm(x0, axis=-1)))):.6g} deg")
    return np.array(x0[:, :n_unknowns])


class _Buffer:
    """Numpy arrays bound to one Function's inputs and outputs (``Function.buffer``), one row per case.

    Evaluating through it skips the DM conversions of a Python call, which cost
    more than the solve itself for one case.  Outputs are set to NaN before each
    run, so that an output the Function leaves unwritten cannot pass a check.
    """

    def __init__(self, fn: ca.Function, n: int, solver: str | None = None) -> None:
        self.fn = fn  # keeps the Function (and its id) alive
        self.args = [np.zeros((n, fn.size1_in(i))) for i in range(fn.n_in())]
        self.res = [np.zeros((n, fn.size1_out(i))) for i in range(fn.n_out())]
        self.buf, self.run = fn.buffer()
        for i, a in enumerate(self.args):
            self.buf.set_arg(i, memoryview(a))
        for i, a in enumerate(self.res):
            self.buf.set_res(i, memoryview(a))
        # kinsol and jit-compiled solvers do not report iterations; CasADi's
        # newton counts its final residual check, fast_newton counts steps
        self.counts = n == 1 and solver not in (None, "kinsol") and fn.class_name() not in ("MXFunction", "External")
        self.offset = 1 if solver == "newton" else 0

    def __call__(self, *inputs: np.ndarray) -> tuple[list[np.ndarray], int]:
        for a, x in zip(self.args, inputs):
            a[...] = x
        for r in self.res:
            r.fill(np.nan)
        self.run()
        iters = int(self.buf.stats()["iter_count"]) - self.offset if self.counts else NOT_REPORTED
        return [r.copy() for r in self.res], iters


def _evaluate(fn: ca.Function, inputs: list[np.ndarray], solver: str | None = None) -> tuple[list[np.ndarray], int]:
    """``fn`` on every row of the (N, k) ``inputs`` (mapped when N > 1): its (N, k) outputs, and iterations."""
    n = inputs[0].shape[0]
    f = _mapped(fn, n, 2 if solver is not None else 1)  # rootfinders on two threads, the check serial
    cache = _LOCAL.__dict__.setdefault("buffers", OrderedDict())
    b = cache.get(id(f))
    if b is None or b.fn is not f:
        b = cache[id(f)] = _Buffer(f, n, solver)
        while len(cache) > _BUFFERS_PER_THREAD:
            cache.popitem(last=False)
    else:
        cache.move_to_end(id(f))
    return b(*inputs)


def _check_model(model: str, solver: str) -> None:
    check_choice("model", model, MODELS)
    check_choice("rootfinder", solver, SOLVERS, SolverNotFound)


def _residuals(params: PlantParams, model: str, x: np.ndarray, flat: np.ndarray, compiled: bool) -> np.ndarray:
    """``|K u - tau(u)|`` [N m] at the returned ``x``, (N,), evaluated apart from the rootfinder."""
    (gap,), _ = _evaluate(_gap(params, model, compiled), [x, flat])
    return np.sqrt(np.einsum("ij,ij->i", gap, gap))


def _rootfind(x0: np.ndarray, flat: np.ndarray, params: PlantParams, model: str, solver: str,
              tol: float, max_iter: int, jit: bool) -> tuple[np.ndarray, np.ndarray, int, float]:
    """(x, residuals [N m], iterations, build time): one rootfinder, or for ``auto`` fast_newton then newton."""
    t0 = time.perf_counter()
    first = "fast_newton" if solver == "auto" else solver
    rf = _rootfinder(params, model, first, tol, max_iter, jit)
    build = time.perf_counter() - t0
    (x, _), iterations = _evaluate(rf, [x0, flat], first)
    res = _residuals(params, model, x, flat, bool(jit))
    if solver != "auto":
        return x, res, iterations, build
    redo = ~(res <= RESIDUAL_TOL_FACTOR * params.K * tol)
    if redo.any():  # plain Newton steps stalled or diverged: the newton plugin on those cases only
        t0 = time.perf_counter()
        rf = _rootfinder(params, model, "newton", tol, max_iter, False)
        build += time.perf_counter() - t0
        (x[redo], _), it = _evaluate(rf, [x0[redo], flat[redo]], "newton")
        res[redo] = _residuals(params, model, x[redo], flat[redo], bool(jit))
        iterations = it if flat.shape[0] == 1 else NOT_REPORTED
    return x, res, iterations, build


def direct_newton(forces: object, params: PlantParams | None = None, *, model: str = "listing",
                  tol: float = 1e-12, max_iter: int = 50, solver: str = "auto",
                  guess: object = "primary", jit: bool | None = None,
                  theta_max: float = THETA_MAX_DEFAULT) -> DirectResult:
    """Orientation held by the forces, by a CasADi Newton rootfind.

    Parameters
    ----------
    forces
        (..., N) muscle forces [N], one per muscle of ``params``.  A batch is solved by one mapped rootfinder.
    params
        Plant parameters; pulley positions (``pulley_shift``, ``pulleys``)
        matter to the ``pulley`` model only.
    model
        ``"listing"``: eq. (16), 2 unknowns (the paper's four recti only).  ``"pulley"``: the 3-D
        equilibrium ``tau(u) = sum f_i r m_i(u) = K u`` with eq. (5), for any plant (with the moment
        arms of :mod:`eyecontrol.paths` and the cubic orbit where the plant has them).
    tol
        Stop when the scaled residual ``|g|_inf`` [rad] is below ``tol``; in ``RANGES["tol"]``.
    max_iter
        Largest number of Newton steps, in ``RANGES["max_iter"]``.
    solver
        ``"auto"`` (the default): CasADi's ``fast_newton``, then ``newton`` for
        the cases it leaves unconverged.  Or one CasADi rootfinder plugin:
        ``"newton"``, ``"fast_newton"`` or ``"kinsol"``.
    guess
        ``"primary"``, ``"recursive"`` (one step of eqs. 17-19) or rotation
        vectors (3,) or (..., 3) [rad] within 80 deg of primary.
    jit
        Compile the rootfinder with the system C compiler (``fast_newton``
        and ``auto``, whose fallback stays interpreted); the library is cached
        on disk (:mod:`eyecontrol.compiled`).  ``None`` (the default) compiles
        for batches of at least ``JIT_MIN_BATCH`` cases when a compiler is
        found, and quietly stays interpreted when compiling fails.
    theta_max
        Supported range [rad], at most 90 deg; a larger equilibrium raises :class:`Infeasible`.

    Returns
    -------
    DirectResult
        ``residual_torque_Nm`` is ``|K u - tau(u)|`` [N m] evaluated again at the
        returned ``u`` (for ``listing``, tau is eq. 16's right-hand side); a case
        is converged when it is at most ``RESIDUAL_TOL_FACTOR * K * tol``.
        ``iterations`` is ``NOT_REPORTED`` (-1) for batches, kinsol and compiled
        rootfinders.  An empty batch gives an empty result.

    Raises
    ------
    InvalidInput, SolverNotFound
        Bad forces, parameters, model, settings or solver name.
    NotConverged, Infeasible
        As :func:`direct_recursive`; ``result=`` holds the last iterate.
    """
    params = check_params(params)
    if model == "listing":
        require_paper_muscles(params, "the Listing model of the direct problem (eq. 16)")
    f = check_forces(forces, params=params)
    tol, max_iter, theta_max = check_settings(tol, max_iter, theta_max)
    _check_model(model, solver)
    if jit is not None and not isinstance(jit, (bool, np.bool_)):
        raise InvalidInput(f"jit must be True, False or None, got {jit!r}")
    shape = f.shape[:-1]
    flat = f.reshape(-1, params.n_muscles)
    n_unknowns = _N_UNKNOWNS[model]
    if isinstance(guess, str) and guess == "recursive" and not params.is_paper_set:
        raise InvalidInput("guess='recursive' is one step of the paper's recursive algorithm (eqs. 17-19), a "
                           "four-recti method; use guess='primary' or rotation vectors for this plant")
    x0 = _initial_guess(guess, flat, params, n_unknowns)
    if flat.shape[0] == 0:
        return finish(u=np.zeros(shape + (3,)), forces=f, diverged=np.zeros(shape, bool),
                      residuals=np.zeros(shape), theta_max=theta_max, tol=tol, params=params, method="newton",
                      model=model, solver=f"casadi {solver}", iterations=np.zeros(shape, int))

    if jit is None:  # compile batches when a compiler is there; single solves report their iterations
        jit = solver in ("auto", "fast_newton") and flat.shape[0] >= JIT_MIN_BATCH and compiler_available()
        try:
            _rootfinder(params, model, "fast_newton" if solver == "auto" else solver, tol, max_iter, jit)
        except SolverNotFound:
            jit = False
    t0 = time.perf_counter()
    x, residuals, iterations, build = _rootfind(x0, flat, params, model, solver, tol, max_iter, bool(jit))
    solve_time = time.perf_counter() - t0 - build

    u = x if n_unknowns == 3 else np.concatenate([x, np.zeros((x.shape[0], 1))], axis=1)
    finite = np.all(np.isfinite(u), axis=-1)
    return finish(
        u=u.reshape(shape + (3,)), forces=f, diverged=~finite.reshape(shape),
        residuals=residuals.reshape(shape), theta_max=theta_max, tol=tol, params=params,
        method="newton", model=model, solver=f"casadi {solver}" + (" (jit)" if jit else ""),
        iterations=iterations if not shape else np.full(shape, NOT_REPORTED),
        build_time_s=build, solve_time_s=solve_time,
    )


def newton_iterates(forces: object, params: PlantParams | None = None, *, model: str = "listing",
                    steps: int = 8, solver: str = "newton") -> np.ndarray:
    """Rotation vectors after 0, 1, ..., ``steps`` Newton steps from primary, shape (steps + 1, ..., 3).

    For convergence plots: each entry is the rootfinder stopped at that many
    steps (``tol`` 1e-300, so only ``max_iter`` stops it).  ``steps`` is in
    ``RANGES["newton_steps"]``.
    """
    params = check_params(params)
    if model == "listing":
        require_paper_muscles(params, "the Listing model of the direct problem (eq. 16)")
    f = check_forces(forces, params=params)
    _check_model(model, solver)
    steps = check_int("newton_steps", steps, "steps")
    if solver == "auto":
        raise InvalidInput("newton_iterates needs one rootfinder, not 'auto'; use 'newton' or 'fast_newton'")
    flat = f.reshape(-1, params.n_muscles)
    n_unknowns = _N_UNKNOWNS[model]
    out = [np.zeros(flat.shape[:1] + (3,))]
    for k in range(1, steps + 1):
        rf = _rootfinder(params, model, solver, 1e-300, k, False)
        (x, _), _ = _evaluate(rf, [np.zeros((flat.shape[0], n_unknowns)), flat], solver)
        out.append(np.concatenate([x, np.zeros((x.shape[0], 3 - n_unknowns))], axis=1))
    return np.stack(out).reshape((steps + 1,) + f.shape[:-1] + (3,))
