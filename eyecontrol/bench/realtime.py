"""Benchmark suite ``realtime``: the saccade planner built once, planned cold and replanned in flight.

:class:`eyecontrol.saccade.planner.Planner` holds one built saccade NLP (free time, the effort
cost, ``INTERVALS`` intervals) and plans from any state.  This suite times it, in one process and
one run, beside :func:`eyecontrol.saccade.solve_saccade` solving the same OCP (same intervals,
same substeps), and checks every answer.

Solvers (``--solver``) and their rows:

- ``planner`` / ``ocp`` (either selects both): cold plans from rest, ``Planner.plan(u0, u1)``
  (tight IPOPT, tol 1e-10) against ``solve_saccade`` (IPOPT, tol 1e-6), the two alternated case by
  case (which goes first alternates too) so that machine noise hits both.  Rows
  ``cold_{A}deg`` (from primary, ``DIRECTIONS_DEG``), ``cold_eccentric`` (starts at
  ``ECCENTRICITY_DEG`` from primary in ``ECCENTRIC_STARTS_DEG``, targets of
  ``ECCENTRIC_AMPLITUDES_DEG`` that stay within 45 deg of primary) and ``cold_all`` (every case).
  ``cold_20deg`` is the real-time goal's case: its p95 is set against ``GOAL_20DEG_P95_S`` in the notes,
  reported, never asserted.
- ``replan``: for every 20 deg cold case, a replan from ``plan.state_at(t)``,
  ``t`` in ``REPLAN_TIMES_S``, towards the same target with ``warm=plan`` (Newton on the KKT
  conditions, IPOPT as fallback).  Rows ``replan_20deg_t{t}ms`` and ``replan_20deg``.  The replan
  is another OCP (the remaining time is free), so it is checked by its own KKT residual and
  landing, not by a cost gap to the first plan.
- ``six``: the same for the six-muscle UPAT eye (``preset("upat")``), 20 deg in ``SIX_DIRECTIONS_DEG``
  (quick: one direction, as the ``saccade`` suite's ``six`` rows also run in quick mode); its
  planner's build (which may compile C code on a cold cache) is the rows' ``build_s``.
- ``muscles``: the same for the other muscle models of the four recti, ``"linear-se"`` (rows ``se_*``) and
  ``"hill"`` (rows ``hill_*``, at ``HILL_TIME_FACTOR`` times the time weight, :func:`hill_weights`), 20 deg
  in ``SIX_DIRECTIONS_DEG`` (quick: one direction, cold only).
- ``loop``: the closed loop's control step (:func:`loop_row`).
- ``floor``: what any certified plan costs at least, the planner's own evaluations of its NLP at a
  20 deg optimum (:func:`floor_rows`): rows ``floor_check``, ``floor_jacobian``, ``floor_hessian``,
  ``floor_kkt_superlu`` and ``floor_kkt_ldl``, with their sums against ``GOAL_20DEG_P95_S`` in the notes.

Every latency is one wall-clock call per case (``time.perf_counter`` around the call, after an
untimed warm-up of each side); a row's ``n`` counts its cases and ``median_s``/``p95_s`` are per
plan over them (as in the ``saccade`` suite's iteration table: the report's "per solve" column,
which divides by ``n``, does not apply).  The maximum is in ``settings``.  Checks, per case:

- a ``planner`` row: converged (its independent KKT residual at most
  :data:`~eyecontrol.saccade.planner.KKT_TOL`), landed within ``LANDING_DEG`` and at a cost at
  most ``COST_GAP_REL`` above the full solve's; ``max_error`` is the largest relative cost gap
  ``(plan.cost - full.cost) / full.cost`` (negative: the planner's tighter optimum is cheaper in
  every case), ``error_unit`` "rel. cost";
- an ``ocp`` row: converged and landed within ``LANDING_DEG``; ``max_error`` its largest landing
  error [deg];
- a ``replan`` row: converged, KKT residual at most ``KKT_TOL``, landed within ``LANDING_DEG``;
  ``max_error`` its largest KKT residual, ``error_unit`` "KKT".

A case that raises (``NotConverged`` and the like) counts as not found and is named in the notes.
Ratios (by :meth:`Ratio.between`, per plan): the full solve over the cold plan, in wall and CPU time;
the cold plan and the full solve over the replan.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import EyeControlError
from ..params import PlantParams
from ..saccade.costs import get_cost
from ..saccade.kkt import KKTSystem
from ..saccade.planner import KKT_TOL, REGULARISATION, Plan, Planner, kkt_residual
from ..saccade.result import SaccadeResult
from ..saccade.solve import saccade_endpoints, solve_saccade
from . import core
from .core import BenchRow, Ratio, Suite, summarize

__all__ = ["run", "SOLVERS", "Case", "ColdRecord", "ReplanRecord", "cold_cases", "eccentric_cases", "cold_plans",
           "replans", "cold_rows", "replan_rows", "floor_rows", "loop_row", "hill_weights", "INTERVALS", "LANDING_DEG",
           "COST_GAP_REL", "GOAL_20DEG_P95_S", "REPLAN_TIMES_S", "HILL_TIME_FACTOR"]

SOLVERS = ("planner", "ocp", "replan", "six", "muscles", "loop", "floor")
LOOP_RATE_HZ = 500.0  # the closed loop (eyecontrol.saccade.track): the real-time goal's rate, noise and mismatch
LOOP_NOISE_DEG, LOOP_MISMATCH, LOOP_DURATION_S = 0.05, 0.1, 1.5
INTERVALS = 50  # the planner's default grid
AMPLITUDES_DEG = (0.5, 2.0, 5.0, 10.0, 20.0, 30.0, 40.0)
QUICK_AMPLITUDES_DEG = (5.0, 20.0)
DIRECTIONS_DEG = tuple(float(d) for d in range(0, 360, 45))
QUICK_DIRECTIONS_DEG = DIRECTIONS_DEG[::4]
ECCENTRICITY_DEG = 20.0
ECCENTRIC_STARTS_DEG = (0.0, 90.0, 180.0, 270.0)  # the starts' from_alpha
ECCENTRIC_AMPLITUDES_DEG = (5.0, 10.0, 20.0)
QUICK_ECCENTRIC = ((0.0, 10.0, 135.0),)  # (from_alpha, amplitude, direction) [deg]
REPLAN_AMPLITUDE_DEG = 20.0
REPLAN_TIMES_S = (0.010, 0.020, 0.030)
SIX_DIRECTIONS_DEG = (0.0, 90.0)
QUICK_SIX_DIRECTIONS_DEG = (90.0,)
LANDING_DEG = 0.01  # the project's landing tolerance (LANDING_TOL_RAD, the saccade suite's AGREE_DEG)
COST_GAP_REL = 1e-3  # the planner's cost at most this far above the full solve's (which stops at tol 1e-6)
GOAL_20DEG_P95_S = 0.005  # The real-time goal: a cold 20 deg plan within 5 ms, p95 (reported, never asserted)
# The Hill model's rows (solver "muscles") triple the effort cost's time weight: at the default weights its 20 deg
# optimum reaches the free duration's bound (97.5 ms, Duration_At_Bound) in the full solve as well; at three times
# it lands in 73.5 ms, and in 54.6 ms at ten times.
HILL_TIME_FACTOR = 3.0
FLOOR_BUDGET_S = 0.3  # timing budget of each floor row (at least 3 calls)
FD_STEP = 1e-6  # central differences of the floor's derivative checks, in the scaled variables
# The floor rows' acceptance: a KKT residual as the planner's own check; the derivatives against central
# differences (truncation ~ step^2, round-off ~ 1e-16 / step: ~1e-10 relative); the KKT solves' residual.
FLOOR_LIMITS = {"KKT": KKT_TOL, "rel. FD": 1e-6, "rel. residual": 1e-8}


@dataclass(frozen=True)
class Case:
    """One saccade: ``amplitude_deg`` along ``direction_deg`` from the Listing orientation
    (``from_alpha_deg``, ``from_theta_deg``) (:func:`.saccade.solve.saccade_endpoints`)."""

    amplitude_deg: float
    direction_deg: float
    from_alpha_deg: float = 0.0
    from_theta_deg: float = 0.0

    @property
    def label(self) -> str:
        start = f" from {self.from_theta_deg:g}@{self.from_alpha_deg:g}" if self.from_theta_deg else ""
        return f"{self.amplitude_deg:g} deg at {self.direction_deg:g}{start}"

    def radians(self) -> dict[str, float]:
        """The keyword arguments of :func:`solve_saccade` and :func:`saccade_endpoints`, in rad."""
        return {"amplitude": math.radians(self.amplitude_deg), "direction": math.radians(self.direction_deg),
                "from_alpha": math.radians(self.from_alpha_deg), "from_theta": math.radians(self.from_theta_deg)}

    def endpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """Start and target rotation vectors [rad]."""
        return saccade_endpoints(**self.radians())


@dataclass
class ColdRecord:
    """A cold plan and the full solve of the same case, timed side by side."""

    case: Case
    plan_s: float
    plan_cpu_s: float
    full_s: float
    full_cpu_s: float
    plan: Plan | None = None
    full: SaccadeResult | None = None
    plan_error: str = ""
    full_error: str = ""

    @property
    def cost_gap(self) -> float:
        """``(plan.cost - full.cost) / full.cost``; NaN when either side has no answer."""
        if self.plan is None or self.full is None:
            return math.nan
        return (self.plan.saccade.cost - self.full.cost) / self.full.cost

    @property
    def plan_landing_deg(self) -> float:
        return math.degrees(self.plan.saccade.final_error) if self.plan is not None else math.nan

    @property
    def full_landing_deg(self) -> float:
        return math.degrees(self.full.final_error) if self.full is not None else math.nan

    @property
    def plan_ok(self) -> bool:
        """Converged (KKT checked), landed, and no dearer than the full solve beyond ``COST_GAP_REL``."""
        return (not self.plan_error and self.plan is not None and self.plan.converged
                and self.plan.kkt["residual"] <= KKT_TOL and self.plan_landing_deg <= LANDING_DEG
                and self.cost_gap <= COST_GAP_REL)

    @property
    def full_ok(self) -> bool:
        return (not self.full_error and self.full is not None and self.full.converged
                and self.full_landing_deg <= LANDING_DEG)


@dataclass
class ReplanRecord:
    """A replan in flight from ``plan.state_at(t_s)`` of a cold plan, towards its target."""

    case: Case
    t_s: float
    latency_s: float
    cpu_s: float
    plan: Plan | None = None
    error: str = ""
    end_shift_s: float = math.nan  # the replan's end against the first plan's: (t + T_re) - T_first

    @property
    def landing_deg(self) -> float:
        return math.degrees(self.plan.saccade.final_error) if self.plan is not None else math.nan

    @property
    def kkt(self) -> float:
        return self.plan.kkt["residual"] if self.plan is not None else math.nan

    @property
    def ok(self) -> bool:
        return (not self.error and self.plan is not None and self.plan.converged and self.kkt <= KKT_TOL
                and self.landing_deg <= LANDING_DEG)


# --- the cases ------------------------------------------------------------------------------------------------

def cold_cases(quick: bool = False) -> list[Case]:
    """The cold grid from primary: ``AMPLITUDES_DEG`` x ``DIRECTIONS_DEG`` (quick: 2 x 2)."""
    amps = QUICK_AMPLITUDES_DEG if quick else AMPLITUDES_DEG
    dirs = QUICK_DIRECTIONS_DEG if quick else DIRECTIONS_DEG
    return [Case(a, d) for a in amps for d in dirs]


def eccentric_cases(quick: bool = False) -> list[Case]:
    """Starts off primary (``ECCENTRICITY_DEG`` in ``ECCENTRIC_STARTS_DEG``), targets of
    ``ECCENTRIC_AMPLITUDES_DEG`` in ``DIRECTIONS_DEG`` that stay within 45 deg of primary (quick: one)."""
    if quick:
        return [Case(a, d, s, ECCENTRICITY_DEG) for s, a, d in QUICK_ECCENTRIC]
    out = []
    for s in ECCENTRIC_STARTS_DEG:
        for a in ECCENTRIC_AMPLITUDES_DEG:
            for d in DIRECTIONS_DEG:
                case = Case(a, d, s, ECCENTRICITY_DEG)
                try:
                    case.endpoints()  # refuses a target beyond 45 deg from primary
                except EyeControlError:
                    continue
                out.append(case)
    return out


# --- timing ---------------------------------------------------------------------------------------------------

def _tick() -> None:
    """Advance the runner's progress display (it counts timed cases, :func:`core.progress_hook`)."""
    if core._PROGRESS is not None:
        core._PROGRESS()


def _timed(fn: Callable[[], Any]) -> tuple[float, float, Any, str]:
    """(wall s, CPU s, result or the exception's result, "" or why it raised)."""
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        out, why = fn(), ""
    except EyeControlError as exc:
        out, why = getattr(exc, "result", None), f"{type(exc).__name__}: {exc}"
    return time.perf_counter() - t0, time.process_time() - c0, out, why


def cold_plans(planner: Planner, cases: Sequence[Case], *, params: PlantParams | None = None,
               weights: dict[str, float] | None = None) -> list[ColdRecord]:
    """Each case planned cold by ``planner`` and solved by :func:`solve_saccade` (the same OCP: the planner's
    intervals, substeps, muscle model and ``weights``), the two alternated and the first of them alternating from
    case to case."""
    pr = planner.problem
    records = []
    for i, case in enumerate(cases):
        u0, u1 = case.endpoints()
        sides = {"plan": lambda: planner.plan(u0, u1),
                 "full": lambda: solve_saccade(**case.radians(), intervals=pr.intervals, substeps=pr.substeps,
                                               params=params, muscle=planner.muscle, weights=weights)}
        timed = {}
        for name in (("plan", "full") if i % 2 == 0 else ("full", "plan")):
            timed[name] = _timed(sides[name])
        (ps, pc, plan, pe), (fs, fc, full, fe) = timed["plan"], timed["full"]
        records.append(ColdRecord(case, ps, pc, fs, fc, plan if isinstance(plan, Plan) else None,
                                  full if isinstance(full, SaccadeResult) else None, pe, fe))
        _tick()
    return records


def replans(planner: Planner, records: Sequence[ColdRecord], times_s: Sequence[float] = REPLAN_TIMES_S) -> \
        list[ReplanRecord]:
    """From each record's converged cold plan, a replan in flight at each of ``times_s`` towards the same
    target, warm-started from that plan (a record without one gives failed replans)."""
    out = []
    for rec in records:
        for t in times_s:
            first = rec.plan
            if first is None or not first.converged:
                out.append(ReplanRecord(rec.case, float(t), math.nan, math.nan, error="no converged cold plan"))
                continue
            x = first.state_at(t)
            target = first.saccade.target_rotation_vector
            wall, cpu, re, why = _timed(lambda: planner.plan(x, target, warm=first, warm_time_s=t))
            re = re if isinstance(re, Plan) else None
            shift = t + re.saccade.duration_s - first.saccade.duration_s if re is not None else math.nan
            out.append(ReplanRecord(rec.case, float(t), wall, cpu, re, why, shift))
            _tick()
    return out


# --- rows -----------------------------------------------------------------------------------------------------

def _ms(values: Sequence[float]) -> str:
    """p50/p95/max of seconds, in ms."""
    med, p95, _ = summarize(np.asarray(values))
    return f"p50 {1e3 * med:.1f} / p95 {1e3 * p95:.1f} / max {1e3 * float(np.max(values)):.1f} ms"


def _nanmax(values: Sequence[float]) -> float:
    v = np.asarray(values, dtype=float)
    return float(np.max(v[np.isfinite(v)])) if np.isfinite(v).any() else math.nan


def _iterations(values: Sequence[int], none: str = "no answer") -> str:
    if not values:
        return none
    return f"{min(values)} it" if min(values) == max(values) else f"{min(values)}-{max(values)} it"


def cold_rows(suite: Suite, case: str, records: Sequence[ColdRecord], *, planner_build_s: float = 0.0,
              full_build_s: float = 0.0, what: str = "") -> tuple[BenchRow, BenchRow]:
    """The ``planner`` and ``ocp`` rows of ``records`` and their ratios (wall and CPU), added to ``suite``;
    the cases that raised are named in its notes."""
    n = len(records)
    plans = [r.plan for r in records if r.plan is not None]
    fulls = [r.full for r in records if r.full is not None]
    gaps = [r.cost_gap for r in records]
    finite = [g for g in gaps if math.isfinite(g)]
    gap_range = f"{min(finite):+.1e} to {max(finite):+.1e}" if finite else "n/a"
    K, M = (plans[0].saccade.intervals, plans[0].saccade.substeps) if plans else (INTERVALS, 0)
    p_med, p_p95, p_tot = summarize([r.plan_s for r in records])
    f_med, f_p95, f_tot = summarize([r.full_s for r in records])
    prow = BenchRow(
        suite.name, case, "planner",
        f"{what}Planner.plan cold, K={K} M={M}, IPOPT tol 1e-10, {_iterations([p.ipopt_iterations for p in plans])}; "
        f"{_ms([r.plan_s for r in records])}; cost gap to the full solve {gap_range}; landing <= "
        f"{_nanmax([r.plan_landing_deg for r in records]):.1e} deg; KKT <= "
        f"{_nanmax([p.kkt['residual'] for p in plans]):.1e}",
        n, p_med, p_p95, p_tot, planner_build_s, sum(r.plan_ok for r in records), _nanmax(gaps), "rel. cost")
    frow = BenchRow(
        suite.name, case, "ocp",
        f"{what}solve_saccade, K={K} M={M}, IPOPT tol 1e-6, {_iterations([s.iterations for s in fulls])}; "
        f"{_ms([r.full_s for r in records])}", n, f_med, f_p95, f_tot, full_build_s,
        sum(r.full_ok for r in records), _nanmax([r.full_landing_deg for r in records]), "deg")
    suite.rows += [prow, frow]
    cpu = (float(np.median([r.full_cpu_s for r in records])), float(np.median([r.plan_cpu_s for r in records])))
    suite.ratios += [
        Ratio.between(f"solve_saccade / Planner.plan (cold), {case}", frow, prow, seconds=(f_med, p_med),
                      slow_label=f"{case} / ocp", fast_label=f"{case} / planner"),
        Ratio.between(f"solve_saccade / Planner.plan (cold), {case}, CPU time", frow, prow, seconds=cpu,
                      slow_label=f"{case} / ocp", fast_label=f"{case} / planner")]
    for r in records:
        for side, why in (("Planner.plan", r.plan_error), ("solve_saccade", r.full_error)):
            if why:
                suite.notes.append(f"realtime: {case}: {r.case.label}: {side} raised {why}")
        if not r.plan_error and r.plan is not None and not r.plan_ok:
            suite.notes.append(f"realtime: {case}: {r.case.label}: the plan missed its checks (status "
                               f"{r.plan.status}, KKT {r.plan.kkt['residual']:.2g}, landing {r.plan_landing_deg:.2g} "
                               f"deg, cost gap {r.cost_gap:+.2g})")
    return prow, frow


def replan_rows(suite: Suite, case: str, records: Sequence[ReplanRecord], *, build_s: float = 0.0,
                what: str = "") -> BenchRow:
    """The ``replan`` row of ``records``, added to ``suite``; the replans that raised go in its notes."""
    timed = [r for r in records if math.isfinite(r.latency_s)]
    lat = [r.latency_s for r in timed] or [math.nan]
    newton = sum(r.plan is not None and r.plan.method == "newton" for r in records)
    plans = [r.plan for r in records if r.plan is not None]
    shifts = [r.end_shift_s for r in records if math.isfinite(r.end_shift_s)]
    shift = (f"; ends {1e3 * min(shifts):+.2f} to {1e3 * max(shifts):+.2f} ms from the first plan's end"
             if shifts else "")
    if all(math.isfinite(v) for v in lat):
        med, p95, total = summarize(lat)
        times = _ms(lat)
    else:
        med = p95 = total = math.nan
        times = "no timed replan"
    row = BenchRow(
        suite.name, case, "replan",
        f"{what}Planner.plan(state_at(t), warm=plan) at t = "
        f"{'/'.join(f'{1e3 * t:g}' for t in sorted({r.t_s for r in records}))} ms; Newton {newton}/{len(records)} "
        f"(Newton {_iterations([p.newton_iterations for p in plans])}, IPOPT fallback "
        f"{_iterations([p.ipopt_iterations for p in plans if p.method == 'ipopt'], 'none')}); {times}; landing <= "
        f"{_nanmax([r.landing_deg for r in records]):.1e} deg{shift}",
        len(records), med, p95, total, build_s, sum(r.ok for r in records), _nanmax([r.kkt for r in records]), "KKT")
    suite.rows.append(row)
    for r in records:
        if r.error:
            suite.notes.append(f"realtime: {case}: {r.case.label} at {1e3 * r.t_s:g} ms: {r.error}")
    return row


# --- the suite ------------------------------------------------------------------------------------------------

def _warm_up(planner: Planner, params: PlantParams | None, weights: dict[str, float] | None = None) -> float:
    """One untimed plan and full solve (the full solve's problem built or loaded); its build time [s]."""
    case = Case(REPLAN_AMPLITUDE_DEG, 45.0)
    planner.plan(*case.endpoints())
    full = solve_saccade(**case.radians(), intervals=planner.problem.intervals, substeps=planner.problem.substeps,
                         params=params, muscle=planner.muscle, weights=weights)
    return full.build_time_s


def _ratio_per_plan(suite: Suite, name: str, slow: BenchRow, fast: BenchRow) -> None:
    suite.ratios.append(Ratio.between(name, slow, fast, seconds=(slow.median_s, fast.median_s)))


def _plant(suite: Suite, params: PlantParams | None, cases: list[Case], eccentric: list[Case], *,
           cold: bool, replan: bool, prefix: str = "", plant: str = "four recti", what: str = "",
           muscle: str = "linear", weights: dict[str, float] | None = None) -> None:
    """Build a planner for ``params`` and ``muscle`` (with the cost's ``weights``), then its cold rows and (for
    the 20 deg cases) replan rows."""
    try:
        planner = Planner(params=params, muscle=muscle, intervals=INTERVALS, weights=weights)
        full_build = _warm_up(planner, params, weights)
    except EyeControlError as exc:
        suite.notes.append(f"realtime: {plant}: the planner's build or warm-up failed: {exc}")
        return
    records = cold_plans(planner, cases + eccentric, params=params, weights=weights)
    kw = {"planner_build_s": planner.build_time_s, "full_build_s": full_build, "what": what}
    by_amp = {}
    for r in records[:len(cases)]:
        by_amp.setdefault(r.case.amplitude_deg, []).append(r)
    cold20 = None
    if cold:
        for amp, group in by_amp.items():
            rows = cold_rows(suite, f"{prefix}cold_{amp:g}deg", group, **kw)
            if amp == REPLAN_AMPLITUDE_DEG:
                cold20 = rows
        if eccentric:
            cold_rows(suite, f"{prefix}cold_eccentric", records[len(cases):], **kw)
        if len(by_amp) > 1 or eccentric:
            cold_rows(suite, f"{prefix}cold_all", records, **kw)
    if cold20 is not None:
        p95 = cold20[0].p95_s
        met = "met" if cold20[0].ok and p95 <= GOAL_20DEG_P95_S else "not met"
        suite.notes.append(f"realtime: {plant}, cold 20 deg plans from primary ({cold20[0].n} "
                           f"direction{'s' if cold20[0].n > 1 else ''}): "
                           f"p50 {1e3 * cold20[0].median_s:.1f} ms, p95 {1e3 * p95:.1f} ms (goal p95 <= "
                           f"{1e3 * GOAL_20DEG_P95_S:g} ms: {met}); the full solve p50 "
                           f"{1e3 * cold20[1].median_s:.1f} ms")
    if not replan:
        return
    twenty = [r for r in records if r.case.amplitude_deg == REPLAN_AMPLITUDE_DEG]
    re = replans(planner, twenty)
    for t in REPLAN_TIMES_S:
        replan_rows(suite, f"{prefix}replan_20deg_t{1e3 * t:g}ms", [r for r in re if r.t_s == t],
                    build_s=planner.build_time_s, what=what)
    whole = replan_rows(suite, f"{prefix}replan_20deg", re, build_s=planner.build_time_s, what=what)
    if cold20 is not None:
        _ratio_per_plan(suite, f"Planner.plan cold / replan in flight, 20 deg, {plant}", cold20[0], whole)
        _ratio_per_plan(suite, f"solve_saccade / replan in flight, 20 deg, {plant}", cold20[1], whole)
    if math.isfinite(whole.median_s):
        newton = sum(r.plan is not None and r.plan.method == "newton" for r in re)
        suite.notes.append(f"realtime: {plant}, replans in flight at 20 deg: p50 {1e3 * whole.median_s:.1f} ms, p95 "
                           f"{1e3 * whole.p95_s:.1f} ms over {whole.n}, {newton} by Newton, {whole.found} checked")


def loop_row(suite: Suite) -> BenchRow | None:
    """The closed loop's row: a 20 deg step through :func:`eyecontrol.saccade.track.track` at ``LOOP_RATE_HZ`` with
    the real-time goal's noise and mismatch; per call, one control step.  ``found`` is 1 when it landed (within 0.1 deg and
    staying there), ``max_error`` its largest error from the landing on.  The step latency's p99 against the period
    goes in the notes."""
    from ..saccade.double_step import gaze_target
    from ..saccade.track import step_target, track

    try:
        planner = Planner(intervals=INTERVALS)
        res = track(planner, step_target(gaze_target(REPLAN_AMPLITUDE_DEG, 0.0)), rate_hz=LOOP_RATE_HZ,
                    noise_deg=LOOP_NOISE_DEG, mismatch=LOOP_MISMATCH, duration_s=LOOP_DURATION_S)
    except EyeControlError as exc:
        suite.notes.append(f"realtime: the closed loop failed: {exc}")
        return None
    lat = res.step_latency_s
    med, p95, total = summarize(lat)
    p99, worst = float(np.percentile(lat, 99)), float(np.max(lat))
    planner_ms = "/".join(f"{1e3 * r['latency_s']:.0f}" for r in res.replans)
    row = BenchRow(
        suite.name, f"loop_{REPLAN_AMPLITUDE_DEG:g}deg_step", "loop",
        f"track at {LOOP_RATE_HZ:g} Hz, noise {LOOP_NOISE_DEG:g} deg, mismatch {100 * LOOP_MISMATCH:g} %, "
        f"{len(lat)} steps; step latency p50 {1e6 * med:.0f} / p95 {1e6 * p95:.0f} / p99 {1e6 * p99:.0f} / max "
        f"{1e6 * worst:.0f} us against the period {1e6 * res.period_s:.0f} us, {res.overruns} overruns; the "
        f"planner beside the loop {planner_ms} ms; landed at {res.landing_time_s:.3f} s",
        1, med, p95, total, planner.build_time_s, int(res.landed),
        res.max_error_after_landing_deg if res.landed else math.nan, "deg (loop)")
    suite.rows.append(row)
    met = "met" if p99 < res.period_s else "not met"
    suite.notes.append(f"realtime: the closed loop's control step, p99 {1e6 * p99:.0f} us against its period "
                       f"{1e6 * res.period_s:.0f} us (goal p99 < period: {met}); {res.overruns} of {len(lat)} steps "
                       "overran")
    return row


def hill_weights() -> dict[str, float]:
    """The effort cost's weights with the time weight times ``HILL_TIME_FACTOR`` (the Hill model's rows)."""
    weights = dict(get_cost("effort").values)
    weights["time_weight"] *= HILL_TIME_FACTOR
    return weights


def _fd_error(exact: np.ndarray, plus: np.ndarray, minus: np.ndarray) -> float:
    """``|exact - (plus - minus) / (2 FD_STEP)|_inf / max(|exact|_inf, 1)``: a derivative's value against its
    central difference."""
    fd = (plus - minus) / (2.0 * FD_STEP)
    return float(np.max(np.abs(exact - fd)) / max(float(np.max(np.abs(exact))), 1.0))


def floor_rows(suite: Suite, planner: Planner, plan: Plan) -> list[BenchRow]:
    """What any certified plan, and one Newton iteration, cost at least: the planner's own evaluations of
    its NLP at the optimum ``plan``, each timed alone over repeated calls (``floor_*`` rows, solver ``floor``;
    ``n`` = 1: one evaluation a call, the calls counted in ``settings``).

    - ``floor_check``: the independent KKT check of one plan (:meth:`Planner.evaluate`: gradient,
      constraints and their Jacobian; then :func:`kkt_residual`); found when the residual is at most
      ``KKT_TOL``.
    - ``floor_jacobian``, ``floor_hessian``: the constraint Jacobian and the Lagrangian Hessian, each held
      against central differences along a fixed random direction (unit "rel. FD").
    - ``floor_kkt_superlu`` and ``floor_kkt_ldl``: one solve of the full KKT system
      ``[[H, J^T], [J, -d I]]``, by a sparse LU (SuperLU) and by the planner's LDL^T on its fixed pattern
      (:class:`~eyecontrol.saccade.kkt.KKTSystem`), each held to its relative residual, with their ratio.
      The linear algebra could be cut further; the evaluations could not.

    A certified plan needs the check at least once, and an exact Newton iteration the Jacobian and the
    Hessian: the notes set both against ``GOAL_20DEG_P95_S``.
    """
    import scipy.sparse.linalg as spl

    s = plan.saccade
    w, lam_x, lam_g = s.w, s.lam_x, s.lam_g
    lbx, ubx = planner.bounds(plan)
    nw, ng = w.size, lam_g.size

    def check() -> float:
        _, gf, g, Jm, _ = planner.evaluate(w)
        return kkt_residual(gf, Jm, g, w, lam_x, lam_g, lbx, ubx, planner.lbg, planner.ubg)["residual"]

    def lagrangian_gradient(x: np.ndarray) -> np.ndarray:
        _, gf, _, Jm, _ = planner.evaluate(x)
        return gf + Jm.T @ lam_g

    _, gf0, g0, J0, Jv = planner.evaluate(w)
    Hv, b = planner.hessian_values(w, lam_g), np.r_[gf0, g0]
    system = KKTSystem(nw, ng, planner.hess_pattern, planner.jac_pattern)
    diag, none = np.r_[np.zeros(nw), np.full(ng, -REGULARISATION)], np.zeros(nw + ng, dtype=bool)
    system.solve(Hv, Jv, diag, none, b)  # its analysis, untimed; and the matrix that both solves take
    A = system.matrix()  # its (1, 1) block is the whole Hessian (no shift on the primal diagonal)
    d = np.random.default_rng(0).standard_normal(nw)
    jac_err = _fd_error(J0 @ d, planner.evaluate(w + FD_STEP * d)[2], planner.evaluate(w - FD_STEP * d)[2])
    hess_err = _fd_error(A[:nw, :nw] @ d, lagrangian_gradient(w + FD_STEP * d), lagrangian_gradient(w - FD_STEP * d))

    def residual(x: np.ndarray) -> float:
        return float(np.linalg.norm(A @ x - b) / np.linalg.norm(b))

    parts = {
        "check": (check, lambda r: r, "KKT", "the independent KKT check of one plan: gradient, constraints, "
                  "Jacobian (Planner.evaluate), kkt_residual"),
        "jacobian": (lambda: planner.evaluate(w), lambda _: jac_err, "rel. FD",
                     "the gradient, the constraints and their Jacobian (Planner.evaluate), against central "
                     "differences"),
        "hessian": (lambda: planner.hessian_values(w, lam_g), lambda _: hess_err, "rel. FD",
                    "the Lagrangian Hessian (Planner.hessian_values), against central differences of the "
                    "Lagrangian's gradient"),
        "kkt_superlu": (lambda: spl.splu(A).solve(b), residual, "rel. residual",
                        f"a sparse LU (SuperLU, COLAMD) of the {nw + ng}-row KKT system and one solve"),
        "kkt_ldl": (lambda: system.solve(Hv, Jv, diag, none, b)[0], residual, "rel. residual",
                    f"the planner's LDL^T of the {nw + ng}-row KKT system (KKTSystem: QDLDL on the fixed pattern, "
                    "refined) and one solve"),
    }
    rows = []
    for name, (fn, error, unit, what) in parts.items():
        wall, _, out = core.time_call_cpu(fn, budget_s=FLOOR_BUDGET_S)
        err = float(error(out))
        med, p95, total = summarize(wall)
        ok = math.isfinite(err) and err <= FLOOR_LIMITS[unit]
        row = BenchRow(suite.name, f"floor_{name}", "floor",
                       f"{what}; at the 20 deg optimum, {s.intervals} intervals x {s.substeps} substeps, {nw} "
                       f"variables; {len(wall)} calls", 1, med, p95, total, 0.0, int(ok), err, unit)
        rows.append(row)
        suite.rows.append(row)
    suite.ratios.append(Ratio.between("SuperLU / the planner's LDL^T, the KKT system at 20 deg", rows[3], rows[4]))
    by = {r.case: r.median_s for r in rows}
    one_step = by["floor_check"] + by["floor_jacobian"]
    newton = one_step + by["floor_hessian"]
    goal = GOAL_20DEG_P95_S
    suite.notes.append(
        f"realtime: the floor at the 20 deg optimum (medians, against the {1e3 * goal:g} ms goal): the KKT check "
        f"alone {1e3 * by['floor_check']:.2f} ms ({by['floor_check'] / goal:.2f}x); one step that needs only the "
        f"Jacobian (Gauss-Newton, quasi-Newton), then the check, {1e3 * one_step:.2f} ms ({one_step / goal:.2f}x); "
        f"one exact Newton step and the check {1e3 * newton:.2f} ms ({newton / goal:.2f}x), before its linear "
        f"solve (the planner's LDL^T {1e3 * by['floor_kkt_ldl']:.2f} ms, SuperLU {1e3 * by['floor_kkt_superlu']:.2f} "
        "ms)")
    return rows


def run(quick: bool = False, solvers: Sequence[str] | None = None) -> Suite:
    """Time the planner's cold plans and replans against the full solve; see the module docstring."""
    chosen = list(SOLVERS) if not solvers else [s for s in solvers if s in SOLVERS]
    suite = Suite("realtime")
    cold = "planner" in chosen or "ocp" in chosen
    replan = "replan" in chosen
    if cold or replan:
        cases = cold_cases(quick)
        if not cold:  # the replans need only the 20 deg cold plans
            cases = [c for c in cases if c.amplitude_deg == REPLAN_AMPLITUDE_DEG]
        _plant(suite, None, cases, eccentric_cases(quick) if cold else [], cold=cold, replan=replan)
    if "six" in chosen:
        from ..params import preset

        dirs = QUICK_SIX_DIRECTIONS_DEG if quick else SIX_DIRECTIONS_DEG
        _plant(suite, preset("upat"), [Case(REPLAN_AMPLITUDE_DEG, d) for d in dirs], [], cold=True, replan=True,
               prefix="six_", plant="UPAT six muscles", what="UPAT six muscles, ")
    if "floor" in chosen:
        planner = Planner(intervals=INTERVALS)
        try:
            plan = planner.plan(*Case(REPLAN_AMPLITUDE_DEG, 45.0).endpoints())
        except EyeControlError as exc:
            suite.notes.append(f"realtime: the floor's 20 deg plan failed: {exc}")
        else:
            floor_rows(suite, planner, plan)
    if "muscles" in chosen:
        dirs = QUICK_SIX_DIRECTIONS_DEG if quick else SIX_DIRECTIONS_DEG
        for muscle, prefix, weights in (("linear-se", "se_", None), ("hill", "hill_", hill_weights())):
            what = f"{muscle} muscles, " + ("" if weights is None else f"time weight x{HILL_TIME_FACTOR:g}, ")
            _plant(suite, None, [Case(REPLAN_AMPLITUDE_DEG, d) for d in dirs], [], cold=True, replan=not quick,
                   prefix=prefix, plant=f"four recti, {muscle}", what=what, muscle=muscle, weights=weights)
    if "loop" in chosen:
        loop_row(suite)
    suite.notes.append("realtime: every latency is one wall-clock call per case (after an untimed warm-up), so on a "
                       "shared machine a p95 over few cases also holds other processes' waits; compare the ratios "
                       "(wall and CPU) measured side by side")
    return suite
