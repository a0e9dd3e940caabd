"""A saccade planner built once and called many times: plans from any state, replans in flight.

:class:`Planner` holds one built saccade NLP (:func:`.ocp.build_problem`,
free final time, the effort cost) and answers :meth:`Planner.plan` for any
start state (rest, or mid-flight: orientation, angular velocity, active states
and, for ``"linear-se"``, the series elements' states) and any target Listing
orientation.  Every answer is an optimum of that same OCP, and says so only
when an independent check of its KKT conditions agrees (:func:`kkt_residual`).

Two ways to an optimum
----------------------
- **IPOPT** (``method="ipopt"``), from the inverse-dynamics guess
  (:func:`.solve.guess_trajectory`), with a tighter tolerance than
  :func:`.solve.solve_saccade` (``PLANNER_IPOPT_TOL``): the answer is also the
  start of later replans, and Newton's active set is read off it.
- **Newton on the KKT conditions** (``method="newton"``), warm-started from an
  earlier plan (``warm=``), resampled onto the new plan's time grid.  The active
  set is the earlier plan's (a bound or constraint is active when its multiplier
  exceeds its slack); the equality-constrained KKT system of that active set is
  solved by Newton's method (the full-size system, the rows and columns of fixed
  variables and inactive constraints replaced by identities, so that the pattern
  never changes and its sparse LDL^T is analysed once, :mod:`.kkt`).  The answer
  is then checked: primal feasibility of the inactive bounds and constraints, the
  multipliers' signs of the active ones, and the stationarity of the Lagrangian.
  A failed check, or a Newton step that does not cut the residual fourfold
  (``NEWTON_CONTRACTION``), hands over to IPOPT from the inverse-dynamics guess
  (``method`` records it).

Why not a few milliseconds
--------------------------
The real-time goal is a 20 deg plan in 5 ms; this planner does not reach it, and
the bench (:mod:`eyecontrol.bench.realtime`) says by how much, with a floor: its
``floor_*`` rows time the planner's own evaluations of this OCP (50 intervals of
two lifted steps, 1561 variables) at the 20 deg optimum.  On the 2-core
development machine the KKT check that certifies a plan (gradient, constraints and
Jacobian of the 100 compiled steps, :meth:`Planner.evaluate`) took 3.5-4.9 ms, and
the Lagrangian Hessian 6-10 ms.  So a plan that takes a single step
before its check already needs 6-9 ms with a Jacobian-only step
(Gauss-Newton, quasi-Newton) and 12-18 ms with an exact Newton step, before
its linear solve: 3-6 ms for the 3110-row KKT system by the LDL^T of :mod:`.kkt`, which
is 3.8 times faster than SuperLU (10-22 ms; its other orderings, a banded LAPACK LU
after reverse Cuthill-McKee, bandwidth 61, 14-16 ms, and CasADi's sparse QR and
MUMPS, 23-27 ms, were no faster; CasADi's LDL stopped on zero pivots).  IPOPT
needs 15-20 iterations from a cold start.  The evaluations are read in place
(:class:`_InPlace`): converting CasADi's outputs to numpy had cost more than
computing them.  The ways round it that were tried fall short:

- warm IPOPT restarts from a neighbouring optimum took 7-25 iterations (IPOPT
  re-enters its barrier path: no better than cold);
- Newton from a neighbouring saccade's optimum converged from within about half a
  degree (4 iterations), not from 2 degrees;
- Newton from the plan itself, shifted to a mid-flight start, needs 5-7 iterations,
  because the cost is not time-consistent: the late-effort weights are relative
  to the remaining duration, which is free again, so the optimum moves.

What the planner offers is the interface a loop needs (any start state, a checked
optimum, replans from a plan) at the full solve's speed, not below it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..errors import InvalidInput, NotConverged
from ..geometry import quat_to_rotvec, rotvec_to_quat
from ..limits import MAX_AMPLITUDE_DEG, MAX_ECCENTRICITY_DEG, RANGES, check_int
from ..params import PlantParams
from ..validation import check_choice, check_params
from .costs import get_cost
from .kkt import KKTSystem
from .ocp import (DEFECT_TOL, N_MAX, T_REF_S, _ipopt_options, build_problem, default_substeps,
                  end_holding_state)
from .result import SaccadeResult
from .solve import (INTERRUPTED, LANDING_TOL_RAD, SUCCESS, _angle_between, _plant_cost, _result, free_duration_bounds,
                    guess_trajectory, reference_duration)

__all__ = ["Planner", "Plan", "kkt_residual", "KKT_TOL", "PLANNER_IPOPT_TOL", "METHODS", "REGULARISATION"]

METHODS = ("auto", "newton", "ipopt")
# IPOPT's tolerance in the planner: 1e-10 (against solve_saccade's 1e-6).  At 1e-6 IPOPT leaves
# weakly active bounds with multipliers of ~1e-8 and slacks of ~5e-7, and Newton started from
# such a point with that active set steps 0.2 N away (seen at 20 deg); at 1e-10 it converges in one.
PLANNER_IPOPT_TOL = 1e-10
# The KKT check (kkt_residual): stationarity scaled as IPOPT scales it, primal violation and
# complementarity, all at most this.  IPOPT's own 1e-6 solves pass it.
KKT_TOL = 1e-5
NEWTON_MAX_ITER = 8  # per active set; quadratic convergence needs 1-4 from a good start
# Newton's iterations over all its active-set rounds: the replans it reaches take 5 (at 10 ms) and 7 (at
# 20 ms), each round converging in 2-4; one at 30 ms converged round after round on active sets that
# kept changing (14 iterations, then IPOPT all the same).
NEWTON_BUDGET = 8
NEWTON_TOL = 1e-9  # Newton's own stopping test on the active set's KKT residual (unscaled)
# Each Newton step must cut the residual at least this much, or Newton stops for IPOPT: a warm start
# within its reach converges quadratically (1e-2 -> 1e-5 -> 1e-10); one that is not crawls (the helper's
# bench saw 975 -> 3.5 -> 0.96 -> 0.19 with six muscles, 14 iterations before giving up at 0.1).
NEWTON_CONTRACTION = 0.25
ACTIVE_SET_ROUNDS = 3  # active-set corrections before Newton gives up for IPOPT
REGULARISATION = 1e-10  # on the multiplier increments: degenerate active sets (a silent muscle's rows) are singular
# A start state of a plant with obliques must keep Listing's law to this (q_z: half the torsion [rad]), as
# its plans do (1e-3 deg within an interval, 6e-8 at its ends).
LISTING_START_TOL = 1e-5
SIGN_TOL = 1e-7  # a multiplier of the wrong sign below this (scaled) is round-off on a weakly active bound


class _InPlace:
    """A CasADi Function evaluated in place on numpy arrays (:meth:`casadi.Function.buffer`).

    Its outputs are the nonzeros, in CasADi's order.  Calling the Function on numpy arguments
    instead converts every DM output into numpy through Python lists: at the 20 deg optimum that
    cost 2.3 ms for the constraint Jacobian's 17598 nonzeros (more than evaluating it, 1.9 ms).
    """

    def __init__(self, f: ca.Function) -> None:
        self._buffer, self._run = f.buffer()
        self._args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self._res = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, memoryview(r))

    def __call__(self, *args: Any) -> list[np.ndarray]:
        for a, v in zip(self._args, args):
            a[:] = v
        self._run()
        return [r.copy() for r in self._res]


@dataclass(kw_only=True)
class Plan:
    """One plan of :class:`Planner`: the optimal saccade and how it was found.

    Attributes
    ----------
    saccade : the trajectory (:class:`SaccadeResult`; its ``w``, ``lam_x`` and ``lam_g`` are the
        primal-dual optimum, the warm start of later replans).
    method : "newton" (warm-started Newton on the KKT conditions) or "ipopt".
    latency_s : wall-clock seconds from the call to the checked answer.
    newton_iterations, ipopt_iterations : the work done by each.
    kkt : the independent KKT check (:func:`kkt_residual`): its parts and their maximum ``residual``.
    converged : the check passed (``kkt["residual"] <= KKT_TOL``), the continuity defect is at most
        ``DEFECT_TOL`` and the landing is within ``LANDING_TOL_RAD``.
    states : (K M + 1, nx) the node states (unscaled).
    """

    saccade: SaccadeResult
    method: str
    latency_s: float
    newton_iterations: int = 0
    ipopt_iterations: int = 0
    kkt: dict[str, float] = field(default_factory=dict)
    converged: bool = False
    status: str = ""
    states: np.ndarray | None = None
    advance: Any = field(default=None, repr=False, compare=False)  # times (n,) -> states (n, nx), by the planner

    def state_at(self, t: float) -> np.ndarray:
        """The plant state (nx,) at time ``t`` [s] of this plan: from the node before ``t``, the OCP's own
        integration step over the remainder (so on the planned trajectory); rest at the target after its end."""
        return self.sample(np.array([float(t)]))[0][0]

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The states (n, nx) and drives (n, N) at ``times`` (n,) [s], as :meth:`state_at` and :meth:`drive_at`
        give them, in one batched call of the OCP's step (a reference for a control loop)."""
        times = np.clip(np.asarray(times, dtype=float).ravel(), 0.0, self.saccade.duration_s)
        return self.advance(times), np.array([self.drive_at(t) for t in times])

    def drive_at(self, t: float) -> np.ndarray:
        """The drives (N,) [N] commanded at time ``t`` [s] (the holding drive after the end)."""
        s = self.saccade
        k = int(np.searchsorted(s.t, t, side="right")) - 1
        return s.drive[min(max(k, 0), len(s.t) - 1)]

    def summary(self) -> dict[str, Any]:
        out = self.saccade.summary()
        out.update({"method": self.method, "latency_s": self.latency_s, "newton_iterations": self.newton_iterations,
                    "ipopt_iterations": self.ipopt_iterations, "kkt": dict(self.kkt), "converged": self.converged,
                    "status": self.status})
        return out


def kkt_residual(grad_f: np.ndarray, jac_g: sp.spmatrix, g: np.ndarray, w: np.ndarray, lam_x: np.ndarray,
                 lam_g: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray,
                 ubg: np.ndarray) -> dict[str, float]:
    """The first-order optimality conditions of ``min f s.t. lbg <= g <= ubg, lbx <= w <= ubx`` at ``(w, lam)``.

    CasADi's signs: ``grad f + J^T lam_g + lam_x = 0``, a multiplier negative at an
    active lower bound and positive at an active upper bound.  Returns

    - ``stationarity``: ``|grad f + J^T lam_g + lam_x|_inf / s_d``, with IPOPT's
      scaling ``s_d = max(1, mean |lam| / 100)`` (its ``s_max = 100``);
    - ``primal``: the largest violation of a bound or constraint;
    - ``complementarity``: the largest ``|lam_i| * slack_i`` (slack to the bound the
      sign points at), and a multiplier that points at an infinite bound counts in full;
    - ``residual``: the largest of the three.

    Computed from the NLP's functions at the point, apart from any solver's own report.
    """
    lam = np.concatenate([lam_x, lam_g])
    s_d = max(1.0, float(np.mean(np.abs(lam))) / 100.0)
    stat = float(np.max(np.abs(grad_f + jac_g.T @ lam_g + lam_x))) / s_d
    primal = float(max(np.max(lbx - w, initial=0.0), np.max(w - ubx, initial=0.0),
                       np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))

    def compl(lam_: np.ndarray, v: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
        neg, pos = np.minimum(lam_, 0.0), np.maximum(lam_, 0.0)
        with np.errstate(invalid="ignore"):
            low = np.where(np.isfinite(lo), -neg * np.abs(v - lo), -neg / s_d)
            high = np.where(np.isfinite(hi), pos * np.abs(hi - v), pos / s_d)
        return float(np.max(np.maximum(low, high), initial=0.0))

    comp = max(compl(lam_x, w, lbx, ubx), compl(lam_g, g, lbg, ubg))
    return {"stationarity": stat, "primal": primal, "complementarity": comp, "residual": max(stat, primal, comp)}


class Planner:
    """The saccade OCP built once, planned from any state to any target (module docstring).

    Parameters
    ----------
    params : plant parameters (the paper's preset by default; any plant, six muscles included).
    muscle : "linear", "linear-se" or "hill".
    intervals : control intervals ``K`` (default 50, the bench's).
    substeps : lifted steps per interval; by default enough for the longest free duration (150 ms),
        so that one build serves every amplitude.
    weights : the effort cost's weights (for a plant other than the paper's, the default time weight
        is calibrated to it, as in :func:`.solve.solve_saccade`).
    compile_steps : run the step Functions as native code.

    A planner keeps its evaluation buffers and its KKT factors between calls: use one per thread.

    Raises
    ------
    InvalidInput
        Bad parameters, an unknown muscle model, ``intervals`` or ``substeps`` out of range.
    """

    def __init__(self, params: PlantParams | None = None, muscle: str = "linear", intervals: int = 50,
                 substeps: int | None = None, *, weights: dict[str, float] | None = None,
                 compile_steps: bool = True) -> None:
        t0 = time.perf_counter()
        self.params = check_params(params)
        K = check_int("intervals", intervals)
        M = default_substeps(K) if substeps is None else check_int("substeps", substeps)
        self.problem = build_problem(self.params, muscle, K, M, mode="free", compile_steps=compile_steps)
        self.plant = self.problem.plant
        self.muscle = muscle
        cost = _plant_cost(get_cost("effort", weights), [self.params], muscle)
        self.weights = dict(cost.values)
        self.p = cost.nlp_parameters(0.0, 0.0, T_REF_S)
        sv = self.problem.solver
        self._f, self._g = sv.get_function("nlp_f"), sv.get_function("nlp_g")
        self._grad, self._jac, self._hess = (sv.get_function(n) for n in ("nlp_grad_f", "nlp_jac_g", "nlp_hess_l"))
        x, p = ca.MX.sym("x", self.problem.nw), ca.MX.sym("p", len(self.p))
        opts = _ipopt_options(False)
        opts.update({"ipopt.tol": PLANNER_IPOPT_TOL, "ipopt.mu_min": 1e-13, "ipopt.mumps_pivtol": 1e-6,
                     "jac_g": self._jac, "hess_lag": self._hess})
        self._ipopt = ca.nlpsol("saccade_planner", "ipopt", {"x": x, "p": p, "f": self._f(x, p), "g": self._g(x, p)},
                                opts)
        self.lbg, self.ubg = self.problem.constraint_bounds()
        self._pattern()
        self._grad_in, self._jac_in, self._hess_in = (_InPlace(f) for f in (self._grad, self._jac, self._hess))
        self.build_time_s = time.perf_counter() - t0

    # --- the KKT system's fixed pattern ---------------------------------------------------------------
    def _pattern(self) -> None:
        nw, ng = self.problem.nw, self.problem.ng
        jr, jc = (np.array(a, dtype=np.int64) for a in self._jac.sparsity_out(1).get_triplet())
        hr, hc = (np.array(a, dtype=np.int64) for a in self._hess.sparsity_out(0).get_triplet())
        self._jr, self._jc = jr, jc
        self._n = nw + ng
        # the (rows, cols) of the Jacobian's and the upper Hessian's nonzeros, in CasADi's order
        self.jac_pattern, self.hess_pattern = (jr, jc), (hr, hc)
        self._kkt = KKTSystem(nw, ng, (hr, hc), (jr, jc))

    def evaluate(self, w: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, sp.csc_matrix, np.ndarray]:
        """The NLP at ``w``: objective, its gradient, the constraints, their Jacobian (sparse) and the
        Jacobian's values in CasADi's order (what the KKT check and Newton's method read)."""
        f, gf = self._grad_in(w, self.p)
        g, Jv = self._jac_in(w, self.p)
        Jm = sp.csc_matrix((Jv, (self._jr, self._jc)), shape=(self.problem.ng, self.problem.nw))
        return float(f[0]), gf, g, Jm, Jv

    def hessian_values(self, w: np.ndarray, lam_g: np.ndarray) -> np.ndarray:
        """The upper triangle of the Lagrangian's Hessian at ``(w, lam_g)`` (objective weight 1), its nonzeros in
        CasADi's order."""
        return self._hess_in(w, self.p, 1.0, lam_g)[0]

    # --- the problem of one plan ------------------------------------------------------------------------
    def rest_state(self, rotation_vector: np.ndarray) -> np.ndarray:
        """The state (nx,) at rest at the Listing orientation ``rotation_vector`` [rad], held by the least-effort
        drives (:func:`.ocp.end_holding_state`)."""
        u = self.check_target(rotation_vector, "the rest orientation")
        _, F = end_holding_state(self.plant, u)
        return self.plant.rest_state(rotvec_to_quat(u), F)

    def _orientation(self, name: str, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float).ravel()
        if u.shape != (3,) or not np.all(np.isfinite(u)):
            raise InvalidInput(f"{name} must be 3 finite numbers (a rotation vector in rad), got {u.tolist()}")
        if math.degrees(np.linalg.norm(u)) > MAX_ECCENTRICITY_DEG + 1e-9:
            raise InvalidInput(f"{name} lies {math.degrees(np.linalg.norm(u)):.3g} deg from primary, beyond the "
                               f"supported {MAX_ECCENTRICITY_DEG:g} deg ({RANGES['eccentricity'].why})")
        return u

    def check_target(self, target: np.ndarray, name: str = "the target") -> np.ndarray:
        """``target`` (3,) checked: a finite Listing rotation vector (third component 0) within 45 deg of primary
        (a rest start too: its holding drives are those of a Listing orientation).

        Raises
        ------
        InvalidInput
            It is not.
        """
        u = self._orientation(name, target)
        if abs(u[2]) > 1e-12:
            raise InvalidInput(f"{name} must be a Listing orientation (rotation vector with zero third "
                               f"component), got {u.tolist()}")
        return u

    def check_state(self, state: np.ndarray) -> np.ndarray:
        """``state`` (nx,) checked: finite, a unit quaternion (normalised within 1e-6), an orientation within
        the joint range (45 deg from primary), active states in ``[0, N_MAX]``; returns it normalised.

        Raises
        ------
        InvalidInput
            Any of these fails (the message names it).
        """
        x = np.asarray(state, dtype=float).ravel()
        nx, n = self.plant.nx, self.plant.nu
        if x.shape != (nx,):
            raise InvalidInput(f"a state of this plant has {nx} entries (quaternion 4, angular velocity 3, "
                               f"{n} active states{', ' + str(nx - 7 - n) + ' series elements' if nx > 7 + n else ''}"
                               f"), got {x.size}")
        if not np.all(np.isfinite(x)):
            raise InvalidInput(f"the state has non-finite entries at {np.flatnonzero(~np.isfinite(x)).tolist()}")
        norm = np.linalg.norm(x[:4])
        if abs(norm - 1.0) > 1e-6:
            raise InvalidInput(f"the state's quaternion x[0:4] must have unit norm, got {norm:.9g}")
        x[:4] /= norm
        u = quat_to_rotvec(x[:4])
        self._orientation("the state's orientation", u)
        F = x[7:7 + n]
        if np.any(F < -1e-9) or np.any(F > N_MAX + 1e-9):
            raise InvalidInput(f"the state's active states {F.round(4).tolist()} N fall outside [0, {N_MAX:g}] N")
        speed = math.degrees(np.linalg.norm(x[4:7]))
        if speed > 1500.0:
            raise InvalidInput(f"the state's angular speed {speed:.4g} deg/s exceeds 1500 deg/s, beyond any saccade")
        if not self.params.is_paper_set and abs(x[3]) > LISTING_START_TOL:
            raise InvalidInput(f"the state's torsion q_z = {x[3]:.3g} breaks Listing's law, which this plant's saccade "
                               f"OCP holds at every interval's end (|q_z| <= {LISTING_START_TOL:g})")
        x[7:7 + n] = np.clip(F, 0.0, N_MAX)
        return x

    def _setup(self, x0: np.ndarray, u1: np.ndarray):
        q0 = x0[:4]
        q1 = rotvec_to_quat(u1)
        A = float(_angle_between(q0, q1))
        if math.degrees(A) > MAX_AMPLITUDE_DEG + 1e-9:
            raise InvalidInput(f"the target lies {math.degrees(A):.4g} deg from the start, beyond the planner's "
                               f"{MAX_AMPLITUDE_DEG:g} deg ({RANGES['amplitude'].why}): unreachable in one plan")
        f1, F1 = end_holding_state(self.plant, u1)
        x1 = self.plant.rest_state(q1, F1)
        T_bounds = free_duration_bounds(A)
        lbx, ubx = self.problem.bounds(x0, x1, T_bounds, fix_torsion=False)
        return A, f1, x1, T_bounds, lbx, ubx

    def bounds(self, plan: Plan) -> tuple[np.ndarray, np.ndarray]:
        """``(lbx, ubx)``, the variable bounds of ``plan``'s OCP (its start state and target), which
        :func:`kkt_residual` checks it against."""
        return self._setup(plan.states[0], plan.saccade.target_rotation_vector)[-2:]

    def plan(self, start: np.ndarray, target: np.ndarray, *, warm: Plan | None = None, warm_time_s: float = 0.0,
             method: str = "auto") -> Plan:
        """The optimal saccade from ``start`` to rest at ``target``.

        Parameters
        ----------
        start : a rotation vector (3,) [rad], the eye at rest there (least-effort drives), or a full
            state (nx,): quaternion, angular velocity [rad/s], active states [N] (and, for
            ``"linear-se"``, the contractile elements' shortening [m]), e.g. mid-flight.
        target : the target's Listing rotation vector (3,) [rad] (third component 0).
        warm : an earlier plan to start Newton from; ``warm_time_s`` [s] is where ``start`` lies on its
            time axis (a replan in flight along the same plan: the earlier plan from there on is the guess).
        method : "auto" (Newton when ``warm`` plans to the same target, IPOPT should Newton fail or the
            target differ), "newton" (Newton from ``warm`` whatever its target, no IPOPT fallback: a
            failed Newton raises) or "ipopt".  A changed target (the double step) goes to IPOPT from
            the inverse-dynamics guess: Newton from the old plan does not reach the new optimum
            (seen: 16-18 iterations, then IPOPT from its iterate took longer than from the guess).

        Raises
        ------
        InvalidInput
            A malformed or out-of-range start or target, a target further than 40 deg, an unknown method.
        NotConverged
            No checked optimum (the last attempt's plan is ``.result``).
        """
        t0 = time.perf_counter()
        check_choice("method", method, METHODS)
        s = np.asarray(start, dtype=float).ravel()
        x0 = self.rest_state(s) if s.shape == (3,) else self.check_state(s)
        u1 = self.check_target(target)
        if warm is not None and not isinstance(warm, Plan):
            raise InvalidInput(f"warm must be a Plan or None, got {type(warm).__name__}")
        if warm is not None and warm.saccade.w.size != self.problem.nw:
            raise InvalidInput("the warm plan comes from another planner (its NLP has another size)")
        if warm is not None and not (math.isfinite(warm_time_s) and 0.0 <= warm_time_s <= warm.saccade.duration_s):
            raise InvalidInput(f"warm_time_s must lie on the warm plan, in [0, {warm.saccade.duration_s:.6g}] s, got "
                               f"{warm_time_s!r}")
        A, f1, x1, T_bounds, lbx, ubx = self._setup(x0, u1)
        newton_it, ipopt_it, tried = 0, 0, "ipopt"
        sol = None
        same_target = warm is not None and np.allclose(warm.saccade.target_rotation_vector, u1, rtol=0, atol=1e-12)
        if warm is not None and (method == "newton" or (method == "auto" and same_target)):
            tried = "newton"
            w0, lg0, lx0 = self._resample(warm, float(warm_time_s), lbx, ubx)
            sol, newton_it = self._newton(w0, lg0, lx0, lbx, ubx)
            if sol is None and method == "newton":
                raise NotConverged("Newton's method from the warm start did not reach a checked optimum "
                                   f"(after {newton_it} iterations); use method='auto' for IPOPT's fallback",
                                   status="newton_failed")
        if sol is None:
            guess = self._guess(x0, u1, A, T_bounds)
            sol, ipopt_it = self._solve_ipopt(guess, lbx, ubx)
            tried = "ipopt"
        plan = self._finish(sol, x0, u1, f1, A, lbx, ubx, tried, newton_it, ipopt_it, t0)
        if not plan.converged:
            raise NotConverged(f"the planner found no checked optimum ({plan.status}; KKT residual "
                               f"{plan.kkt.get('residual', math.nan):.3g}, continuity defect "
                               f"{plan.saccade.residual:.3g}, landing {math.degrees(plan.saccade.final_error):.3g} deg)",
                               status=plan.status, result=plan)
        return plan

    # --- the two methods ----------------------------------------------------------------------------------
    def _guess(self, x0: np.ndarray, u1: np.ndarray, A: float, T_bounds: tuple[float, float]) -> np.ndarray:
        # From the inverse-dynamics guess, also after a failed Newton: IPOPT from the resampled warm plan
        # took as many iterations (18-22) or more (the bench's 30 ms replans).
        T = float(np.clip(reference_duration(max(A, 1e-6)), *T_bounds))
        u0 = quat_to_rotvec(x0[:4])
        X, U = guess_trajectory(self.plant, self.problem.intervals, self.problem.substeps, u0, u1, T,
                                self.problem.mesh)
        X[0] = x0
        return self.problem.pack(X, U, T)

    def _solve_ipopt(self, w0: np.ndarray, lbx: np.ndarray, ubx: np.ndarray) -> tuple[dict, int]:
        try:
            sol = self._ipopt(x0=np.clip(w0, lbx, ubx), lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg, p=self.p)
        except RuntimeError as exc:
            if "KeyboardInterrupt" in str(exc):
                raise KeyboardInterrupt("the plan was interrupted") from exc
            raise NotConverged(f"IPOPT raised an error: {exc}".splitlines()[0], status="error") from exc
        stats = self._ipopt.stats()
        status = str(stats.get("return_status", "unknown"))
        if status in INTERRUPTED:
            raise KeyboardInterrupt(f"the plan was interrupted (IPOPT status {status})")
        out = {k: np.array(sol[k]).ravel() for k in ("x", "lam_x", "lam_g")}
        out["f"], out["status"] = float(sol["f"]), status
        return out, int(stats.get("iter_count", 0))

    def _resample(self, warm: Plan, t_start: float, lbx: np.ndarray, ubx: np.ndarray):
        """The warm plan from ``t_start`` on, on this plan's grid: states and multipliers interpolated in time,
        controls and bound multipliers of the interval that holds each new interval's midpoint."""
        pr = self.problem
        old = warm.saccade
        K, M, S, nx, nu = pr.intervals, pr.substeps, pr.n_steps, pr.nx, pr.nu
        T_old = old.duration_s
        t_start = float(np.clip(t_start, 0.0, T_old))
        T_new = float(np.clip(T_old - t_start, lbx[-1] * T_REF_S, ubx[-1] * T_REF_S))
        frac_old = old.t / T_old
        nodes_new = (t_start + pr.node_times(T_new)) / T_old  # in the old plan's fractions
        nodes_new = np.clip(nodes_new, 0.0, 1.0)
        nX = nx * (S + 1)
        Xs_old = old.w[:nX].reshape(S + 1, nx)
        Xs = np.column_stack([np.interp(nodes_new, frac_old, Xs_old[:, i]) for i in range(nx)])
        U_old = old.w[nX:nX + nu * K].reshape(K, nu)
        mid = (nodes_new[:-1:M] + nodes_new[M::M]) / 2
        k_old = np.minimum((mid * K).astype(int), K - 1)  # uniform mesh: interval k spans [k/K, (k+1)/K)
        U = U_old[k_old]
        w = np.concatenate([Xs.ravel(), U.ravel(), np.full(K, T_new / T_REF_S)])
        # multipliers: the defects' by time (a costate), the interval rows' and bounds' by interval
        lx_old, lg_old = old.lam_x, old.lam_g
        step_mid = (nodes_new[:-1] + nodes_new[1:]) / 2
        j_old = np.minimum((step_mid * S).astype(int), S - 1)
        lam_def = lg_old[:nx * S].reshape(S, nx)[j_old]
        n_tie = K - 1
        tie = lg_old[nx * S:nx * S + n_tie]
        n_path = pr.plant.nu * K  # the path rows: interval-major within each of the two blocks (ocp._eye_nlp)
        rest = lg_old[nx * S + n_tie:]
        lo_rows, hi_rows = (rest[i * n_path:(i + 1) * n_path].reshape(K, pr.plant.nu)[k_old] for i in (0, 1))
        lg = np.concatenate([lam_def.ravel(), tie, lo_rows.ravel(), hi_rows.ravel()])
        lxX = lx_old[:nX].reshape(S + 1, nx)
        n_old = np.minimum(np.rint(nodes_new * S).astype(int), S)
        lx = np.concatenate([lxX[n_old].ravel(), lx_old[nX:nX + nu * K].reshape(K, nu)[k_old].ravel(),
                             lx_old[nX + nu * K:][k_old]])
        return w, lg, lx

    def _newton(self, w: np.ndarray, lam_g: np.ndarray, lam_x: np.ndarray, lbx: np.ndarray,
                ubx: np.ndarray) -> tuple[dict | None, int]:
        """Newton's method on the KKT conditions of the warm start's active set, corrected up to
        ``ACTIVE_SET_ROUNDS`` times; ``(None, iterations)`` when it finds no checked optimum."""
        nw, n = self.problem.nw, self._n
        lbg, ubg = self.lbg, self.ubg
        g0 = self.evaluate(w)[2]
        slack_x = np.minimum(w - lbx, ubx - w)
        slack_g = np.minimum(g0 - lbg, ubg - g0)
        fixed = (lbx == ubx) | (np.abs(lam_x) > np.maximum(slack_x, 0.0)) | (slack_x < 0)
        at_lo_x = np.where(lbx == ubx, True, np.where(np.isfinite(lbx) & ~np.isfinite(ubx), True,
                                                      np.where(~np.isfinite(lbx), False, lam_x <= 0)))
        active = (lbg == ubg) | (np.abs(lam_g) > np.maximum(slack_g, 0.0)) | (slack_g < 0)
        at_lo_g = np.where(lbg == ubg, True, np.where(np.isfinite(lbg) & ~np.isfinite(ubg), True,
                                                      np.where(~np.isfinite(lbg), False, lam_g <= 0)))
        iterations = 0
        for _ in range(ACTIVE_SET_ROUNDS + 1):
            bx = np.where(at_lo_x, lbx, ubx)
            bg = np.where(at_lo_g, lbg, ubg)
            w = w.copy()
            w[fixed] = bx[fixed]
            lam = np.where(active, lam_g, 0.0)
            replaced = np.r_[fixed, ~active]
            ok, previous = False, math.inf
            for it in range(NEWTON_MAX_ITER):
                f, gf, g, Jm, Jv = last = self.evaluate(w)
                r_stat = gf + Jm.T @ lam
                r_g = g - bg
                res = max(np.max(np.abs(r_stat[~fixed]), initial=0.0), np.max(np.abs(r_g[active]), initial=0.0))
                if not np.isfinite(res) or res > 1e6:
                    return None, iterations
                if res <= NEWTON_TOL:
                    ok = True
                    break
                if (it >= 1 and res > NEWTON_CONTRACTION * previous) or iterations >= NEWTON_BUDGET:
                    return None, iterations  # not converging fast, or not settling: out of Newton's reach
                previous = res
                Hv = self.hessian_values(w, lam)  # only when a step follows
                iterations += 1
                diag = np.zeros(n)
                diag[nw:][active] = -REGULARISATION
                rhs = np.r_[-gf, -r_g]
                rhs[:nw][fixed] = 0.0  # w[fixed] is on its bound already
                rhs[nw:][~active] = 0.0
                rhs[nw:][active] = -r_g[active] - REGULARISATION * lam[active]
                try:
                    step, _ = self._kkt.solve(Hv, Jv, diag, replaced, rhs)
                except RuntimeError:  # a singular active set
                    return None, iterations
                w = w + step[:nw]
                lam = np.where(active, step[nw:], 0.0)
            if not ok:
                return None, iterations
            # the bounds' multipliers from stationarity; then the check of the active set
            lam_xn = np.where(fixed, -(gf + Jm.T @ lam), 0.0)
            s_d = max(1.0, float(np.mean(np.abs(np.r_[lam_xn, lam]))) / 100.0)
            tol = SIGN_TOL * s_d
            wrong_x = fixed & (lbx < ubx) & np.where(at_lo_x, lam_xn > tol, lam_xn < -tol)
            wrong_g = active & (lbg < ubg) & np.where(at_lo_g, lam > tol, lam < -tol)
            viol_x = ~fixed & ((w < lbx - 1e-9) | (w > ubx + 1e-9))
            viol_g = ~active & ((g < lbg - 1e-9) | (g > ubg + 1e-9))
            if not (wrong_x.any() or wrong_g.any() or viol_x.any() or viol_g.any()):
                sol = {"x": w, "lam_x": lam_xn, "lam_g": lam, "f": f, "status": "Solve_Succeeded", "eval": last}
                return sol, iterations
            fixed = (fixed & ~wrong_x) | viol_x
            at_lo_x = np.where(viol_x, w < lbx, at_lo_x)
            active = (active & ~wrong_g) | viol_g
            at_lo_g = np.where(viol_g, g < lbg, at_lo_g)
            lam_g = lam
        return None, iterations

    def _finish(self, sol, x0, u1, f1, A, lbx, ubx, method, newton_it, ipopt_it, t0) -> Plan:
        f, gf, g, Jm, _ = sol.get("eval") or self.evaluate(sol["x"])  # Newton's last evaluation is at its answer
        kkt = kkt_residual(gf, Jm, g, sol["x"], sol["lam_x"], sol["lam_g"], lbx, ubx, self.lbg, self.ubg)
        u0 = quat_to_rotvec(x0[:4])
        F0 = x0[7:7 + self.plant.nu]
        f0 = np.array(self.plant.tension(x0, F0)).ravel()
        du = u1 - u0
        direction = float(math.atan2(du[1], du[0])) if np.linalg.norm(du[:2]) > 0 else 0.0
        status = sol["status"]
        res = _result(self.problem, {"x": sol["x"], "f": f, "lam_x": sol["lam_x"], "lam_g": sol["lam_g"]},
                      status, {"iter_count": newton_it + ipopt_it}, u0, u1, f0, f1, A, direction, self.weights,
                      "free", self.build_time_s, 0.0)
        res.solver = method
        res.cost_name = "effort"
        if status in SUCCESS:
            if not kkt["residual"] <= KKT_TOL:
                status = "KKT_Check_Failed"
            elif not res.residual <= DEFECT_TOL:
                status = "Defect_Above_Tolerance"
            elif not res.final_error <= LANDING_TOL_RAD:
                status = "Target_Missed"
            elif res.duration_s >= free_duration_bounds(A)[1] * (1 - 1e-4):
                status = "Duration_At_Bound"
        res.status, res.converged = status, status in SUCCESS
        latency = time.perf_counter() - t0
        res.solve_time_s = latency
        plan = Plan(saccade=res, method=method, latency_s=latency, newton_iterations=newton_it,
                    ipopt_iterations=ipopt_it, kkt=kkt, converged=res.converged, status=status,
                    states=self.problem.unpack(sol["x"])[0])
        plan.advance = lambda times: self._advance(sol["x"], plan.saccade.t, times)
        return plan

    def _advance(self, w: np.ndarray, t_nodes: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The states (n, nx) at ``times`` of the plan ``w`` (node times ``t_nodes``), by the OCP's step."""
        pr = self.problem
        nx, S, nu = pr.nx, pr.n_steps, pr.nu
        j = np.clip(np.searchsorted(t_nodes, times, side="right") - 1, 0, S - 1)
        dt = times - t_nodes[j]
        Xs = w[:nx * (S + 1)].reshape(S + 1, nx)
        U = w[nx * (S + 1):nx * (S + 1) + nu * pr.intervals].reshape(pr.intervals, nu)
        Ts = float(w[-1])
        n = len(times)
        x = np.array(pr.steps.step.map(n)(Xs[j].T, U[j // pr.substeps].T, Ts, (dt / Ts)[None, :])).T
        x = x * pr.state_scale
        x[:, :4] /= np.linalg.norm(x[:, :4], axis=1, keepdims=True)
        return x
