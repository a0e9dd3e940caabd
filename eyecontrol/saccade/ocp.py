"""The saccade as a multiple-shooting optimal control problem (built once, reused).

The plant is :func:`eyecontrol.plant.build_plant`'s ODE: eq. (10) with
quaternion kinematics and the muscles' active states ``F``, eq. (15), the
states ``x[7:7+N]`` of its ``N`` muscles (the paper's four recti: ``x[7:11]``);
with ``muscle="linear-se"`` also the contractile elements' shortening
``x[7+N:7+2N]`` (eq. 13 with its series element), which ``F`` drives.

Controls.  Eq. (15), ``dF/dt = (N - F) / tau`` with ``tau = tau_act`` while
``N > F`` and ``tau_deact`` otherwise, switches its time constant on the sign
of ``N - F``.  Written with ``N`` as the control, the switch (even smoothed,
as :mod:`eyecontrol.muscles` does for simulation) makes IPOPT take 50-300
iterations or fail.  Here the switch is exact and smooth: ``N - F`` is split
into its positive and negative parts, the controls ``P = (P+, P-) >= 0`` [N]
(``2 N`` per interval, 8 for the four recti, constant over it), so that::

    N = F + P+ - P-,     dF/dt = P+ / tau_act - P- / tau_deact,
    P- <= F,  F + P+ <= N_max   (hence 0 <= N <= N_max).

``dF/dt`` is linear in the controls.  The split is exact at the optimum:
with ``tau_act > tau_deact``, raising both parts at a fixed ``dF/dt`` only
raises ``N`` and the effort, so one of them is zero (the OCP never uses
both).  ``F`` is linear in time over an interval, and the two path
constraints are needed at its end node only: while ``F`` falls, the end is
where ``F - P-`` is least (and ``N <= F <= N_max`` throughout); while it
rises, ``N > F >= 0`` and the end is where ``F + P+`` is largest.  Either
way ``0 <= N <= N_max`` and the physical rate limits
``-F / tau_deact <= dF/dt <= (N_max - F) / tau_act`` hold at every instant.
The drive ``N`` is piecewise linear in time; its effort ``int N^2`` is
integrated exactly per step.  This is the excitation-derivative formulation
of De Groote et al., "Evaluation of direct collocation optimal control
problem formulations for solving the muscle redundancy problem", Ann.
Biomed. Eng. 44 (2016), in its exact split form.

The saccade's time ``[0, T]`` is cut into ``K`` intervals, equal or (the
variance costs') finer at the landing (:mod:`.mesh`); on each the controls
are constant and the state is carried by ``M`` equal substeps, of length
``h = T / (K M)`` on the uniform mesh, time-scaled by ``T``, which is a
decision variable with free final time.  Each substep is an exponential
RK4 step that integrates the plant's 0.3 ms viscous mode exactly
(:mod:`.integrator`), so one substep per interval is enough at 100 intervals
(classical RK4, still available, needs two or three, and its NLP converges
less steadily).  The
substeps are *lifted*: the state at every substep is a shooting node of the
NLP, so each constraint is one step, ``g_j = phi(x_j, N_k(j), T) - x_{j+1}``.  That keeps the
derivative Functions small: one step's Jacobian and Lagrangian Hessian are
SX Functions, mapped over the ``K M`` steps with :meth:`casadi.Function.map`
and scattered into the sparse NLP matrices (:mod:`.assembly`), which are
handed to IPOPT (:func:`casadi.nlpsol`) as ``jac_g`` and ``hess_lag``.  The
three step Functions are compiled to native code and cached on disk
(:mod:`eyecontrol.compiled`) when a C compiler is there; the NLP itself is
never compiled.  The built solver is saved in the same cache and loaded by
later processes (:mod:`.persist`).

Everything that changes between saccades enters through the variable bounds
and parameters, not the graph: the start state (fixed at rest), the
target's quaternion vector part, zero final velocity and the final active
states (fixed), the duration (``lbx = ubx`` for a fixed duration, a range for
free time) and the cost weights (parameters).  So one build per
``(params, muscle, K, M)`` serves every amplitude, direction, start,
duration and weight, and IPOPT removes the fixed variables itself.  The
cost is one of :mod:`.costs` (one build per kind of cost): its terms give
the objective's term of each step, the steps' weights and the cost of time,
and nothing else here depends on it.

Decision vector: ``[X (nx x (K M + 1)), P (2N x K), T_k / T_REF (K)]`` with
``omega`` scaled by ``OMEGA_REF``.  The duration has one copy per interval,
tied together by ``T_k = T_{k+1}`` in free-time mode (the ``"free"`` build);
in the ``"fixed"`` build the copies are fixed by their bounds.  One copy per
interval keeps the KKT system banded (see :mod:`.assembly`).

Several eyes, one duration.  Given one :class:`PlantParams` per eye, the NLP
is the eyes' single-eye NLPs side by side, ``w = [w_1; w_2; ...]`` (each in
the layout above, with its own plant, steps and duration copies), with the
last duration copies linked, ``T_1 = T_e`` (free time; with a fixed duration
the bounds tie them).  The Jacobian and the Hessian are block diagonal apart
from the link rows, so the KKT system is one band per eye (the eyes'
states interleaved at every node with shared duration copies couple the two
bands: that two-eye solve cost 2.6 single-eye solves, this one about 2).  The
cost is the sum of the eyes' single-eye costs
with the same weights, the cost of time included for each eye.  The step
Functions are each eye's own, compiled once per :class:`PlantParams` (two
identical eyes share one library).  With one eye this is exactly the
single-eye problem.

Any muscle set.  Nothing above depends on the number of muscles ``N``
(``params.muscles``): the controls, the path constraints and the effort run
over the plant's ``N`` muscles, and for the paper's four recti
(:attr:`PlantParams.is_paper_set`) every expression is the one of the
four-recti build, so its compiled steps and its answers are unchanged.  A plant
that is not the paper's (e.g. ``preset("upat")``, six muscles on wrapping
paths) differs in two places.  Its ends rest at the Listing orientations held
by the least-effort drives of all three torque rows of eq. (5)
(:func:`end_holding_state`; the two half-angle rows of eq. (24) are the
recti's on mirror pulleys).  And it holds Listing's law in flight: with the
obliques the torsion is controllable, and an effort optimum would spend it
(:meth:`SaccadeProblem.bounds`).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import EyeControlError, Infeasible, InvalidInput
from ..limits import RANGES, check_int
from ..params import HillMuscleParams, LinearMuscleParams, PlantParams
from ..plant import PLANT_MUSCLES, Plant, build_plant
from ..validation import check_choice, check_params
from .assembly import StepFunctions, hessian_function, jacobian_function, step_functions
from .costs import CostTerms, SaccadeCost, get_cost
from .holding import HOLDING_MODELS, REST_TONE_N, holding_state, least_effort_state
from .integrator import viscous_rates
from .mesh import interval_fractions, node_fractions, step_fractions

__all__ = [
    "SaccadeProblem",
    "build_problem",
    "default_substeps",
    "step_scale",
    "T_REF_S",
    "OMEGA_REF",
    "MAX_STEP_S",
    "INTEGRATORS",
    "FREE_DURATION_BOUNDS_S",
    "FREE_DURATION_SPAN",
    "MAX_DURATION_S",
    "N_MAX",
    "MIN_INTERVALS",
    "N_PARAMS",
    "NU",
    "DEFECT_TOL",
    "n_controls",
    "end_holding_state",
]

T_REF_S = 0.1  # duration scale of the decision variable [s]
OMEGA_REF = 10.0  # angular-velocity scale [rad/s] (~570 deg/s)
SHORTENING_REF_M = 0.01  # scale of the contractile elements' shortening [m] ("linear-se": 1 cm ~ 50 deg)
# Largest substep [s] of each integrator (:mod:`.integrator`).  The plant's fastest mode is
# inertia over viscosity, J / (B + muscle viscosity) ~ 0.3 ms.  Classical RK4 is stable up to 2.8x
# that; at 0.5 ms the mode is still damped.  The exponential RK4 integrates that mode exactly: at
# 1.5 ms (the step at the longest free 40 deg saccade, 100 intervals) it is stable, and the free
# 40 deg optimum (0.9 ms steps) with one substep differs from the one with three by 0.06 % in
# duration and 0.07 % in peak velocity.  Both integrate the driven motion (time scale > 5 ms) far
# better than the 1 % that interval refinement is held to.
MAX_STEP_S = {"rk4": 0.5e-3, "etd4": 1.5e-3}
INTEGRATORS = tuple(MAX_STEP_S)
FREE_DURATION_BOUNDS_S = (RANGES["saccade_duration"].lo, 0.15)  # free final time lies here (40 deg needs ~0.09 s)
# Free time is also bounded by this multiple of the human duration 2.2 A + 21 ms: the optima lie
# within 0.8-1.1 of it, and a tighter bound needs fewer substeps (a smaller NLP).  A solve
# whose duration reaches the bound is reported as not converged, never as an optimum.
FREE_DURATION_SPAN = 1.5
MAX_DURATION_S = RANGES["saccade_duration"].hi  # longest fixed duration [s]
N_MAX = 5.0  # upper bound of every neural drive [N], ~6x the holding drive at primary
MIN_INTERVALS = int(RANGES["intervals"].lo)
# A solve is converged only when its continuity defect, recomputed from the solution, is at most this
# (the scaled state's units, see solve.continuity_defect); IPOPT is told the same (constr_viol_tol).
DEFECT_TOL = 1e-6
QUICK_MAX_ITER = 30  # iterations of a quick first attempt (30 two-eye solves took 13-18)
N_PARAMS = 3  # NLP parameters of the effort cost: late-effort growth c, time weight, time exponent
NU = 8  # controls per interval of the paper's four recti: P+ and P- of each muscle [N] (n_controls: any plant)


def n_controls(plant: Plant) -> int:
    """The split controls per interval, ``P+`` and ``P-`` of each of the plant's muscles: ``2 N`` (``NU`` = 8 for
    the four recti)."""
    return 2 * plant.nu


def end_holding_state(plant: Plant, u: np.ndarray, holding: str = "least_effort") -> tuple[np.ndarray, np.ndarray]:
    """Tendon forces and drives [N] (..., N) that hold the Listing orientations ``u`` (..., 3) [rad] at rest.

    For the paper's four recti, :func:`.holding.holding_state` itself (the two
    rows of eq. 24 in the half-angle plane, or the closed form of Section 4.2).
    For any other plant the least-effort drives with the resting tone
    ``REST_TONE_N`` that balance all three components of the torque, eq. (5)
    with the plant's moment arms and elastic torque (``rows="pulley"``): with
    obliques the torsional row is the muscles' to hold as well.

    Raises
    ------
    InvalidInput
        ``holding="closed_form"`` for a plant other than the paper's (that closed form is the four recti's),
        an unknown holding model.
    Infeasible
        No taut-tendon, non-negative drives hold an orientation.
    """
    if plant.params.is_paper_set:
        return holding_state(plant, u, holding)
    check_choice("holding model", holding, HOLDING_MODELS)
    if holding != "least_effort":
        raise InvalidInput(f"the closed-form holding forces (Section 4.2) are the paper's four recti's; this plant "
                           f"has {plant.params.n_muscles} muscles ({', '.join(plant.params.muscles)}): use "
                           "holding='least_effort'")
    return least_effort_state(plant, np.asarray(u, dtype=float), floor=REST_TONE_N, rows="pulley")


def default_substeps(intervals: int, max_duration: float = FREE_DURATION_BOUNDS_S[1],
                     integrator: str = "etd4", mesh: str = "uniform") -> int:
    """Substeps per interval so that no substep exceeds ``MAX_STEP_S[integrator]`` at ``max_duration``
    (in the mesh's longest interval, :mod:`.mesh`)."""
    if mesh == "uniform":
        return max(1, math.ceil(max_duration / (intervals * MAX_STEP_S[integrator]) - 1e-9))
    longest = float(np.max(interval_fractions(mesh, intervals))) * max_duration
    return max(1, math.ceil(longest / MAX_STEP_S[integrator] - 1e-9))


@dataclass(frozen=True)
class SaccadeProblem:
    """A built saccade NLP, reusable for any start, target, duration and weights.

    Attributes
    ----------
    plant : the plant whose ODE the problem integrates (the first eye's, with several).
    intervals, substeps : ``K`` control intervals, ``M`` lifted integration substeps each.
    mode : "free" (free final time) or "fixed" (duration fixed by the bounds).
    solver : the IPOPT ``nlpsol`` Function.
    steps : the per-step Functions (compiled or SX); the first eye's, with several.
    compiled : whether the step Functions run as native code.
    nw, ng : numbers of decision variables and constraints.
    build_time_s : wall-clock seconds spent building (compiling included).
    plants, eye_steps : each eye's plant and step Functions (``(plant,)``, ``(steps,)`` for one eye).
    terms : the cost's NLP terms (:mod:`.costs`); ``p`` has ``terms.n_params(n_steps, n_eyes)`` entries.
    warm_solver : for a cost solved as a fixed point, the same NLP with IPOPT set to start
        from a given primal-dual point (:func:`_warm_options`), else None.

    With several eyes, :meth:`pack` and :meth:`unpack` take and give the eyes'
    node states and controls side by side (``(K M + 1, sum nx)``, ``(K, sum 2 N)``),
    and :meth:`eye` is one eye's single-eye problem.  An eye of ``N`` muscles has
    ``2 N`` split controls per interval (:func:`n_controls`; 8 for the four recti).
    """

    plant: Plant
    intervals: int
    substeps: int
    mode: str
    solver: ca.Function
    steps: StepFunctions
    compiled: bool
    nw: int
    ng: int
    build_time_s: float
    plants: tuple[Plant, ...] = ()
    eye_steps: tuple[StepFunctions, ...] = ()
    terms: CostTerms | None = None
    warm_solver: ca.Function | None = None

    def __post_init__(self) -> None:
        if not self.plants:
            object.__setattr__(self, "plants", (self.plant,))
        if not self.eye_steps:
            object.__setattr__(self, "eye_steps", (self.steps,))
        if self.terms is None:  # a problem loaded from disk (.persist) is the effort's
            object.__setattr__(self, "terms", get_cost("effort").terms())

    @property
    def nx(self) -> int:
        return sum(p.nx for p in self.plants)

    @property
    def n_steps(self) -> int:
        return self.intervals * self.substeps

    @property
    def mesh(self) -> str:
        """Where the intervals lie in the duration (:mod:`.mesh`): the cost's choice."""
        return self.terms.mesh

    @property
    def step_fractions(self) -> np.ndarray:
        """(K M,) each integration step's fraction of the duration."""
        return step_fractions(self.mesh, self.intervals, self.substeps)

    def node_times(self, T: float) -> np.ndarray:
        """(K M + 1,) the node times [s] of a saccade of duration ``T``."""
        return T * node_fractions(self.mesh, self.intervals, self.substeps)

    @property
    def state_scale(self) -> np.ndarray:
        """Scale of each state component: the NLP holds ``x / scale``."""
        return np.concatenate([_scale(p.nx, p.nu) for p in self.plants])

    @property
    def nu(self) -> int:
        """Split controls per interval, all eyes together (8 per eye of four muscles)."""
        return sum(n_controls(p) for p in self.plants)

    def _views(self) -> list["SaccadeProblem"]:
        """Each eye's single-eye problem (the layout of its block; the solver is the whole problem's)."""
        if len(self.plants) == 1:
            return [self]
        S, K = self.n_steps, self.intervals
        ties = K - 1 if self.mode == "free" else 0
        return [replace(self, plant=pl, steps=st, plants=(pl,), eye_steps=(st,),
                        nw=pl.nx * (S + 1) + n_controls(pl) * K + K, ng=pl.nx * S + ties + n_controls(pl) * K)
                for pl, st in zip(self.plants, self.eye_steps)]

    def _split(self, v: np.ndarray, sizes: Sequence[int]) -> list[np.ndarray]:
        return np.split(np.asarray(v, dtype=float).ravel(), np.cumsum(sizes)[:-1])

    def eye(self, eye: int, sol: dict) -> tuple["SaccadeProblem", dict]:
        """Eye ``eye``'s single-eye problem and its part of IPOPT's solution ``sol`` (``x``, ``lam_x``,
        ``g``, ``lam_g``).  With one eye: ``(self, sol)``."""
        if len(self.plants) == 1:
            return self, sol
        views = self._views()
        part = {k: self._split(sol[k], [v.nw for v in views])[eye] for k in ("x", "lam_x")}
        part.update({k: self._split(sol[k], [v.ng for v in views] + [len(views) - 1])[eye] for k in ("g", "lam_g")})
        return views[eye], {**sol, **part}

    def eye_vectors(self, w: np.ndarray) -> list[tuple["SaccadeProblem", np.ndarray]]:
        """Each eye's single-eye problem and its part of the decision vector ``w``."""
        views = self._views()
        return list(zip(views, self._split(w, [v.nw for v in views])))

    def join(self, ws: Sequence[np.ndarray]) -> np.ndarray:
        """The decision vector made of the eyes' single-eye vectors ``ws``."""
        return np.concatenate([np.asarray(w, dtype=float).ravel() for w in ws])

    def pack(self, X: np.ndarray, U: np.ndarray, T: float) -> np.ndarray:
        """Decision vector from node states (K M + 1, nx), controls (K, 2 N per eye) and duration [s]."""
        if len(self.plants) > 1:
            cols = np.cumsum([p.nx for p in self.plants])[:-1]
            ucols = np.cumsum([n_controls(p) for p in self.plants])[:-1]
            return self.join([v.pack(x, u, T) for v, x, u in zip(self._views(), np.split(np.asarray(X), cols, axis=1),
                                                                 np.split(np.asarray(U), ucols, axis=1))])
        Xs = np.asarray(X, dtype=float) / self.state_scale
        return np.concatenate([Xs.ravel(), np.asarray(U, dtype=float).ravel(),
                               np.full(self.intervals, T / T_REF_S)])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Node states (K M + 1, nx), controls (K, 2 N per eye) and duration [s] from a decision vector."""
        if len(self.plants) > 1:
            views = self._views()
            parts = [v.unpack(x) for v, x in zip(views, self._split(w, [v.nw for v in views]))]
            return np.hstack([X for X, _, _ in parts]), np.hstack([U for _, U, _ in parts]), parts[0][2]
        w = np.asarray(w, dtype=float).ravel()
        nX = (self.n_steps + 1) * self.nx
        nu = self.nu
        X = w[:nX].reshape(self.n_steps + 1, self.nx) * self.state_scale
        U = w[nX:nX + nu * self.intervals].reshape(self.intervals, nu)
        return X, U, float(w[-1] * T_REF_S)  # the copies agree to IPOPT's tolerance

    def bounds(self, x_start: np.ndarray, x_end: np.ndarray, duration: tuple[float, float],
               n_max: float = N_MAX, *, fix_torsion: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``(lbx, ubx)``: start fixed; end quaternion vector part, velocity and active states fixed.

        The final quaternion's scalar part stays free: the three vector
        components fix the orientation, and fixing all four would
        over-determine it by the round-off drift of ``|q|``.  With several
        eyes ``x_start`` and ``x_end`` are the eyes' states side by side.

        With ``fix_torsion=False`` the final torsional components (``q_z``
        and ``omega_z``) stay free too.  At Listing orientations the recti's
        torques have no torsional component (the mirror pulleys, eq. 7), so
        the torsion follows from the mechanics and is not the controls' to
        set: fixing it adds two end constraints whose Jacobian rows nearly
        vanish.  IPOPT then carries multipliers of ~1e7 and crawls (small
        oblique saccades: 40-300 iterations); without them every case
        takes 12-17 (2-40 deg, 24 directions).  The caller checks the landing afterwards.

        Listing's law, for a plant that is not the paper's four recti (with
        obliques, say).  There the torsion is the controls' to set, and nothing
        in the effort keeps it at the rule's: the optimum would trade torsion
        for effort in flight (and could land anywhere a torsional drive is
        cheap).  So the orientation at the end node of every control interval
        is held at Listing's law by its quaternion's torsional component,
        ``q_z = 0``: writing an orientation
        as ``Rot(g, T) R_L`` (a torsion ``T`` about the line of sight ``g`` of
        the Listing orientation ``R_L``, :func:`eyecontrol.inverse.torsion.torsion_rotvec`)
        gives ``q_z = sin(T/2) cos(theta/2)``, with ``theta < 180 deg`` the
        eccentricity of ``g``, so ``q_z = 0`` exactly when ``T = 0``: the
        orientation is the Listing orientation of its line of sight (rotation
        axis in Listing's plane, eq. 41).  It is a bound on the node states
        (fixed, so IPOPT takes it out of the problem), not a row of ``g``; at
        the end it is the target's torsion, and the final ``omega_z`` stays
        fixed at rest whatever ``fix_torsion`` says (the torsion is held, not
        left to the mechanics).  Only the intervals' ends: the controls are
        constant over an interval, and pinning the torsion at each of its
        ``M`` lifted substeps as well over-determines it (seen: 20 deg on 50
        intervals of two substeps, multipliers of 2e7 on those rows and
        IPOPT at its iteration limit; at the intervals' ends, 15 iterations).
        Within an interval the torsion stays within ~1e-3 deg of the rule
        (tested on the re-integrated trajectory).  The paper's plant keeps its
        bounds exactly.
        """
        if len(self.plants) > 1:
            sizes = [p.nx for p in self.plants]
            parts = [v.bounds(a, b, duration, n_max, fix_torsion=fix_torsion) for v, a, b in
                     zip(self._views(), self._split(x_start, sizes), self._split(x_end, sizes))]
            return np.concatenate([lo for lo, _ in parts]), np.concatenate([hi for _, hi in parts])
        n, nx = self.n_steps + 1, self.nx
        lo, hi = np.full((n, nx), -np.inf), np.full((n, nx), np.inf)
        # No state bounds on the path: |q| = 1 follows from the dynamics and 0 <= F <= N_max
        # from the control constraints (see constraint_bounds).
        lo[0], hi[0] = x_start, x_start
        lo[-1, 1:], hi[-1, 1:] = x_end[1:], x_end[1:]
        if not self.plant.params.is_paper_set:
            # Listing's law, q_z = 0, at every interval's end node (see above): six muscles control the torsion
            # (from the first interval's end: the start is the caller's, x_start, never overwritten)
            lo[self.substeps::self.substeps, 3], hi[self.substeps::self.substeps, 3] = 0.0, 0.0
        elif not fix_torsion:
            lo[-1, [3, 6]], hi[-1, [3, 6]] = -np.inf, np.inf
        s = self.state_scale
        K, nu = self.intervals, self.nu
        lbx = np.concatenate([(lo / s).ravel(), np.zeros(nu * K), np.full(K, duration[0] / T_REF_S)])
        ubx = np.concatenate([(hi / s).ravel(), np.full(nu * K, n_max), np.full(K, duration[1] / T_REF_S)])
        return lbx, ubx

    def constraint_bounds(self, n_max: float = N_MAX) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)``: defects and duration ties are equalities; at each interval's end node
        ``F - P- >= 0`` (N K rows, N the muscles), then ``F + P+ <= n_max`` (N K rows); each eye's
        rows in turn, then the duration links (equalities)."""
        if len(self.plants) > 1:
            parts = [v.constraint_bounds(n_max) for v in self._views()]
            links = np.zeros(self.ng - sum(len(lo) for lo, _ in parts))
            return (np.concatenate([lo for lo, _ in parts] + [links]),
                    np.concatenate([hi for _, hi in parts] + [links]))
        n = self.plant.nu * self.intervals
        n_eq = self.ng - 2 * n
        lbg = np.concatenate([np.zeros(n_eq), np.zeros(n), np.full(n, -np.inf)])
        ubg = np.concatenate([np.zeros(n_eq), np.full(n, np.inf), np.full(n, n_max)])
        return lbg, ubg


def step_scale(mesh: str, intervals: int, substeps: int) -> float | ca.DM:
    """The step Functions' ``c``, each step's length over the scaled duration ``Ts``: one number on the
    uniform mesh (as in every earlier build), else one per step (1 x K M)."""
    if mesh == "uniform":
        return T_REF_S / (intervals * substeps)
    return ca.DM(T_REF_S * step_fractions(mesh, intervals, substeps)).T


def _scale(nx: int, n_muscles: int = 4) -> np.ndarray:
    """The scale of each state (see the decision vector): ``omega`` by ``OMEGA_REF``, the contractile elements'
    shortening (after the ``n_muscles`` active states) by ``SHORTENING_REF_M``."""
    s = np.ones(nx)
    s[4:7] = OMEGA_REF
    s[7 + n_muscles:] = SHORTENING_REF_M
    return s


def muscle_params(plant: Plant) -> LinearMuscleParams | HillMuscleParams:
    """The muscle parameters of ``plant``'s model (``"linear-se"`` has the linear muscle's)."""
    return plant.params.hill if plant.muscle == "hill" else plant.params.linear


def _ipopt_options(verbose: bool, robust: bool = False, quick: bool = False) -> dict:
    """IPOPT's settings; ``robust`` keeps MUMPS's default pivot tolerance (slower, steadier);
    ``quick`` gives up early on a solve that crawls (a first attempt that a better start follows)."""
    opts = {
        "ipopt.print_level": 5 if verbose else 0,
        "print_time": bool(verbose),
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-6,
        "ipopt.constr_viol_tol": DEFECT_TOL,
        "ipopt.acceptable_iter": 0,  # no early "acceptable" stop: only a full solve counts (solve.py)
        "ipopt.max_iter": 300,
        "ipopt.mu_strategy": "adaptive",
        # the default filter globalization lets mu fall to 1e-11 before the nonconvex part is
        # settled, and IPOPT then stalls on large saccades (25-30 deg); the KKT-error test does not
        "ipopt.adaptive_mu_globalization": "kkt-error",
        "ipopt.mu_min": 1e-9,  # with the default 1e-11 the barrier collapses early and IPOPT crawls
        # MUMPS's own (permuting) scaling costs ~0.3 s per factorisation of this banded KKT system
        # and buys nothing: the NLP is scaled by construction.
        "ipopt.mumps_permuting_scaling": 0,
        "ipopt.mumps_scaling": 0,
        # fewer delayed pivots: ~10x faster factorisations here, but now and then a factorisation
        # too inaccurate to step on (Error_In_Step_Computation); the robust build keeps 1e-6
        "ipopt.mumps_pivtol": 1e-6 if robust else 1e-10,
        "ipopt.mumps_pivot_order": 0,  # AMD: ~1.5x faster than the automatic choice on this banded KKT
        "error_on_fail": False,
        "calc_lam_p": False,  # would differentiate the (compiled) steps through the NLP graph
    }
    if quick:
        # A solve that goes wrong here crawls: the inertia correction raises the Hessian's
        # regularisation to 1e10-1e17 through ~20 factorisations per iteration (seen: 60
        # iterations in 340 s).  Capped, such an iteration fails in a few factorisations.  The
        # constraint multipliers' step chosen to reduce the dual infeasibility: with the default
        # (the primal step) 8 of 30 two-eye solves went astray after a long early step and took
        # 50-350 iterations; with it all 30 took 13-18.  The default pivot tolerance: with 1e-10
        # the mirror-image movements of two eyes come out 4e-6 deg apart, with 1e-6 4e-10 deg.
        opts.update({"ipopt.max_iter": QUICK_MAX_ITER, "ipopt.max_hessian_perturbation": 1e6,
                     "ipopt.alpha_for_y": "min-dual-infeas", "ipopt.mumps_pivtol": 1e-6})
    return opts


def _warm_options(opts: dict) -> dict:
    """IPOPT restarted at an optimum of a nearby NLP: its multipliers kept, the barrier started small."""
    push = 1e-9
    return {**opts, "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
            "ipopt.warm_start_bound_push": push, "ipopt.warm_start_bound_frac": push,
            "ipopt.warm_start_slack_bound_push": push, "ipopt.warm_start_slack_bound_frac": push,
            "ipopt.warm_start_mult_bound_push": push}


def _split_dynamics(plant: Plant) -> tuple[ca.Function, ca.Function]:
    """``rate(x, P) -> dx/dt`` and ``drive(x, P) -> N`` of the split controls (module docstring), for the
    plant's ``N`` muscles: ``P = (P+ (N), P- (N))``, active states ``x[7:7+N]``."""
    mp = muscle_params(plant)
    if not mp.tau_act > mp.tau_deact:
        raise InvalidInput(f"the saccade OCP needs tau_act > tau_deact for its exact split of eq. (15), got "
                           f"tau_act = {mp.tau_act:g} s, tau_deact = {mp.tau_deact:g} s")
    n = plant.nu
    x, P = ca.SX.sym("x", plant.nx), ca.SX.sym("P", n_controls(plant))
    up, down = P[:n], P[n:]
    xdot = plant.ode(x, x[7:7 + n])  # the mechanics do not depend on the drive, only on F
    # x[7+N:]: the series elements' contractile elements ("linear-se"), driven by F
    rate = ca.vertcat(xdot[:7], up / mp.tau_act - down / mp.tau_deact, xdot[7 + n:])
    return (ca.Function("saccade_rate", [x, P], [rate]),
            ca.Function("saccade_drive", [x, P], [x[7:7 + n] + up - down]))


def _viscous_linear(plant: Plant, rate: ca.Function) -> np.ndarray:
    """The exponential integrator's ``L``: the viscous mode at rest at primary, holding drives included."""
    try:
        _, F_rest = end_holding_state(plant, np.zeros(3))
    except Infeasible as exc:
        if plant.params.is_paper_set:
            raise
        p = plant.params
        raise Infeasible(f"the primary position cannot be held at rest by this plant's {p.n_muscles} muscles "
                         f"({', '.join(p.muscles)}): {exc}", status="not holdable") from None
    return viscous_rates(rate, plant.rest_state(np.array([1.0, 0, 0, 0]), F_rest), slice(4, 7), n_controls(plant))


@lru_cache(maxsize=8)
def _step_functions(params: PlantParams, muscle: str, compile_steps: bool,
                    integrator: str = "etd4", terms: CostTerms | None = None) -> tuple[StepFunctions, bool]:
    if not compile_steps:
        plant = build_plant(params, muscle)
        rate, drive = _split_dynamics(plant)
        linear = _viscous_linear(plant, rate) if integrator == "etd4" else None
        # the effort's step Functions are built as they always were (terms=None): the same code, the same cache
        stage = None if terms is None or terms.kind == "effort" else terms
        return step_functions(rate, drive, plant.nx, n_controls(plant), _scale(plant.nx, plant.nu), T_REF_S, linear,
                              stage), False
    fns, _ = _step_functions(params, muscle, False, integrator, terms)
    from ..compiled import compile_function, compiler_available

    if not compiler_available():
        return fns, False
    try:
        native = fns.compiled(compile_function)
    except EyeControlError as exc:  # a broken compiler: the SX virtual machine still works
        warnings.warn(f"saccade step functions not compiled ({exc}); running them interpreted",
                      RuntimeWarning, stacklevel=3)
        return fns, False
    # an unusable compile cache leaves a Function interpreted (compile_function warns)
    return native, all(g.class_name() == "External" for g in (native.step, native.jac, native.hess))


def build_problem(params: PlantParams | Sequence[PlantParams] | None = None, muscle: str = "linear",
                  intervals: int = 100, substeps: int | None = None, *, mode: str = "free",
                  compile_steps: bool = True, verbose: bool = False, robust: bool = False,
                  quick: bool = False, persist: bool = True, integrator: str = "etd4",
                  threads: int = 1, cost: str | SaccadeCost = "effort") -> SaccadeProblem:
    """Build (once per arguments, then cached) the saccade NLP.

    The default cost, ``effort`` (normalised by ``T_REF_S`` and 1 N^2)::

        J = sum_k w_k int_{interval k} |N(t)|^2 dt / T_REF  +  lambda (T / T_REF)^p

    with the late-effort weight ``w_k = exp(c t_k / T) / mean_k exp(c t_k / T)``
    at the interval midpoints ``t_k``.  ``(c, lambda, p)`` are NLP
    parameters (defaults and their reasons in :mod:`eyecontrol.saccade.solve`).
    With several eyes ``J`` is the sum of their single-eye costs (module docstring).
    The other costs of :mod:`.costs` have their own terms and parameters.

    The sum runs over the plant's ``N`` muscles (``params.muscles``; the paper's
    four recti by default), and so do the controls (``2 N`` per interval) and the
    path constraints (module docstring).

    Parameters
    ----------
    params : plant parameters, the paper's preset by default; a sequence gives one
        eye block per entry, all sharing the duration (and their number of muscles).
    muscle : "linear" (default) or "hill".
    intervals : ``K >= 5`` control intervals.
    substeps : lifted substeps per interval; :func:`default_substeps` by default.
    mode : "free" (free final time, the default) or "fixed" (duration fixed through the bounds).
    compile_steps : compile the three per-step Functions (cached on disk); they
        run in CasADi's virtual machine when False or when no C compiler is found.
    verbose : let IPOPT print its log.
    robust : IPOPT with MUMPS's default pivot tolerance, the solver's last attempt.
    quick : IPOPT that gives up after ``QUICK_MAX_ITER`` iterations or a Hessian
        regularisation above 1e6, steps the multipliers to reduce the dual
        infeasibility and keeps MUMPS's default pivot tolerance (the two-eye solve's
        first attempt, see :func:`eyecontrol.saccade.solve.solve_eyes`).
    persist : load the problem that an earlier process saved in the cache folder,
        and save it there after building it (:mod:`eyecontrol.saccade.persist`); the
        effort cost's only (the others are built in each process).
    integrator : "etd4" (default), the exponential RK4 of :mod:`.integrator`, or
        "rk4", classical RK4 (which needs about three times the substeps).
    threads : threads that evaluate the step Jacobians and Hessians (1: serial, the
        default and the commands' choice; the answers are the same to the bit).  On
        two cores, two cut a 20 deg solve from 0.22 s to 0.15 s once while a core
        was free, gained nothing in a bench run at load 1.5 (0.162 against 0.159 s)
        and doubled it at load 3.5 (0.451 against 0.235 s): worth it only on cores
        that nothing else uses.
    cost : a cost name of :data:`eyecontrol.saccade.costs.COSTS` or a cost; only its kind
        matters here (its parameter values enter through ``p``).

    Raises
    ------
    InvalidInput
        ``intervals``, ``substeps`` or ``threads`` outside ``RANGES`` (5-1000, 1-200, 1-64), an
        unknown muscle model, mode, integrator or cost, ``tau_act <= tau_deact``, an empty or
        mistyped eye list, eyes of different numbers of muscles.
    """
    eyes = (params,) if params is None or isinstance(params, PlantParams) else tuple(params)
    if not eyes:
        raise InvalidInput(f"params must be a PlantParams or a non-empty sequence of them, got {params!r}")
    eyes = tuple(check_params(e) for e in eyes)
    K = check_int("intervals", intervals)
    check_choice("muscle model", muscle, PLANT_MUSCLES)
    check_choice("mode", mode, ("free", "fixed"))
    check_choice("integrator", integrator, INTEGRATORS)
    n_threads = check_int("threads", threads)
    counts = sorted({e.n_muscles for e in eyes})
    if len(counts) > 1:
        raise InvalidInput(f"the eyes of one saccade problem must have the same number of muscles, got "
                           f"{' and '.join(map(str, counts))}")
    terms = get_cost(cost).terms().for_muscles(counts[0])  # the paper's four recti: the terms as they are
    M = (default_substeps(K, integrator=integrator, mesh=terms.mesh) if substeps is None
         else check_int("substeps", substeps))
    check_int("shooting_steps", K * M, f"intervals x substeps = {K} x {M}")
    return _problem(eyes, muscle, K, M, mode, bool(compile_steps), bool(verbose), bool(robust), bool(quick),
                    bool(persist) and terms.kind == "effort", integrator, n_threads, terms)


@lru_cache(maxsize=16)
def _problem(eyes: tuple[PlantParams, ...], muscle: str, K: int, M: int, mode: str, compile_steps: bool,
             verbose: bool, robust: bool, quick: bool, persist: bool, integrator: str,
             threads: int, terms: CostTerms) -> SaccadeProblem:
    args = dict(eyes=eyes, muscle=muscle, K=K, M=M, mode=mode, compile_steps=compile_steps, verbose=verbose,
                robust=robust, quick=quick, integrator=integrator, threads=threads)
    if not persist:
        return _build(**args, terms=terms)
    from .persist import load_or_build  # it builds with _build, on a miss

    return load_or_build(_build, **args)


@lru_cache(maxsize=16)
def _build(eyes: tuple[PlantParams, ...], muscle: str, K: int, M: int, mode: str, compile_steps: bool,
           verbose: bool, robust: bool = False, quick: bool = False, integrator: str = "etd4",
           threads: int = 1, terms: CostTerms | None = None) -> SaccadeProblem:
    t0 = time.perf_counter()
    terms = terms or get_cost("effort").terms()
    plants = tuple(build_plant(e, muscle) for e in eyes)
    steps = [_step_functions(e, muscle, compile_steps, integrator, terms) for e in eyes]
    plain = [_step_functions(e, muscle, False, integrator, terms)[0] for e in eyes]
    S, tie = K * M, mode == "free"
    sizes = [pl.nx * (S + 1) + n_controls(pl) * K + K for pl in plants]
    n_rows = [pl.nx * S + (K - 1 if tie else 0) + n_controls(pl) * K for pl in plants]
    links = len(eyes) - 1 if tie else 0
    nw, ng = sum(sizes), sum(n_rows) + links
    w = ca.MX.sym("w", nw)
    p = ca.MX.sym("p", terms.n_params(S, len(eyes)))
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng)
    if len(eyes) == 1:  # the single-eye NLP itself
        nlps = [_eye_nlp(w, p, lam_f, lam_g, steps[0][0], plain[0], plants[0].nx, K, M, tie, terms, threads,
                         plants[0].nu)]
    else:
        ow, og = np.cumsum([0] + sizes), np.cumsum([0] + n_rows)
        nlps = [_eye_nlp(w[int(ow[e]):int(ow[e + 1])], terms.eye_params(p, e, S), lam_f,
                         lam_g[int(og[e]):int(og[e + 1])], steps[e][0], plain[e], plants[e].nx, K, M, tie, terms,
                         threads, plants[e].nu)
                for e in range(len(eyes))]
    g, g_plain, cost, jac, hess = (ca.vertcat(*[n[i] for n in nlps]) if i < 2 else
                                   sum((n[i] for n in nlps[1:]), nlps[0][i]) if i == 2 else
                                   ca.diagcat(*[n[i] for n in nlps]) for i in range(5))
    if links:  # T_1 = T_e at the last copies
        last = [int(o) - 1 for o in np.cumsum(sizes)]
        link = ca.DM(ca.Sparsity.triplet(links, nw, list(range(links)) * 2, [last[0]] * links + last[1:]),
                     [1.0] * links + [-1.0] * links)
        g, g_plain = ca.vertcat(g, ca.mtimes(link, w)), ca.vertcat(g_plain, ca.mtimes(link, w))
        jac = ca.vertcat(jac, ca.MX(link))
    opts = _ipopt_options(verbose, robust, quick)
    opts["jac_g"] = ca.Function("nlp_jac_g", [w, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
    opts["hess_lag"] = ca.Function("nlp_hess_l", [w, p, lam_f, lam_g], [hess],
                                   ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    nlp = {"x": w, "f": cost, "g": g_plain, "p": p}
    solver = ca.nlpsol("saccade", "ipopt", nlp, opts)
    warm = ca.nlpsol("saccade_warm", "ipopt", nlp, _warm_options(opts)) if terms.resolved else None
    build = time.perf_counter() - t0
    return SaccadeProblem(plant=plants[0], intervals=K, substeps=M, mode=mode, solver=solver, steps=steps[0][0],
                          compiled=all(c for _, c in steps), nw=nw, ng=ng, build_time_s=build, plants=plants,
                          eye_steps=tuple(f for f, _ in steps), terms=terms, warm_solver=warm)


def _eye_nlp(w: ca.MX, p: ca.MX, lam_f: ca.MX, lam_g: ca.MX, fns: StepFunctions, plain: StepFunctions, nx: int,
             K: int, M: int, tie: bool, terms: CostTerms,
             threads: int = 1, n_muscles: int = 4) -> tuple[ca.MX, ca.MX, ca.MX, ca.MX, ca.MX]:
    """One eye's ``(g, g_plain, cost, jac_g, triu hess_lag)`` on its decision vector ``w`` (module docstring);
    ``p`` the eye's cost parameters (:meth:`.costs.CostTerms.eye_params`); ``threads`` evaluate the step
    derivatives; ``n_muscles`` the eye's muscles (``2 n_muscles`` controls per interval)."""
    S = K * M
    n = int(n_muscles)
    nu = 2 * n
    nX = nx * (S + 1)
    nw = nX + nu * K + K
    c = step_scale(terms.mesh, K, M)
    Xs = ca.reshape(w[:nX], nx, S + 1)
    U = ca.reshape(w[nX:nX + nu * K], nu, K)
    Ts = w[nw - K:].T  # 1 x K
    expand = np.repeat(np.arange(K), M).tolist()
    Uexp, Texp = U[:, expand], Ts[:, expand]

    # F - P- >= 0 and F + P+ <= N_max at the end node of every interval (rows of the n muscles)
    blocks = np.arange(K)
    ends = (blocks + 1) * M
    F_cols = (nx * ends[:, None] + 7 + np.arange(n)).ravel()
    up_cols = (nX + nu * blocks[:, None] + np.arange(n)).ravel()
    down_cols = up_cols + n
    n_half = n * K
    lin_rows = np.r_[np.arange(n_half), np.arange(n_half), n_half + np.arange(n_half), n_half + np.arange(n_half)]
    lin_cols = np.r_[F_cols, down_cols, F_cols, up_cols]
    lin_vals = np.r_[np.ones(n_half), -np.ones(n_half), np.ones(n_half), np.ones(n_half)]
    F_nodes = Xs[7:7 + n, ends.tolist()]
    path = ca.vertcat(ca.vec(F_nodes - U[n:, blocks.tolist()]), ca.vec(F_nodes + U[:n, blocks.tolist()]))

    def constraints(step: ca.Function) -> ca.MX:
        d = ca.vec(step.map(S, "serial")(Xs[:, :S], Uexp, Texp, c) - Xs[:, 1:])
        parts = [d, (Ts[:, :-1] - Ts[:, 1:]).T] if tie else [d]
        return ca.vertcat(*parts, path)

    # IPOPT's g and its derivatives come from the (compiled) step Functions; the NLP's own g
    # keeps the SX step, which CasADi can differentiate for its optional sensitivities.
    g = constraints(fns.step)

    # the cost's three terms (eyecontrol.saccade.costs): step weights and parameters, the cost of time
    wexp, theta = terms.step_weights(p, K, M)
    extra = [theta] if theta is not None else []
    T_last = Ts[:, -1]
    time_cost, time_curvature = terms.time_cost(T_last, p)
    cost = ca.sum2(wexp * plain.cost.map(S, "serial")(Xs[:, :S], Uexp, Texp, c, *extra)) + time_cost

    jac = jacobian_function(fns, Xs, Uexp, Texp, c, S, M, nw, tie, (lin_rows, lin_cols, lin_vals), threads)
    sigma = lam_f * wexp
    tt = lam_f * time_curvature
    hess = hessian_function(fns, Xs, Uexp, Texp, c, ca.reshape(lam_g[:nx * S], nx, S), sigma, tt, S, M, nw,
                            threads, theta)
    return g, constraints(plain.step), cost, jac, hess
