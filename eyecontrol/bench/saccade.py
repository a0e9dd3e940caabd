"""Benchmark suite ``saccade``: the project's OCP against a plain Opti formulation.

The case is the 20 deg saccade (direction 90 deg) at the human duration
(65 ms), where both formulations solve the same discrete NLP.  Rows:

- ``ocp`` cold: :func:`eyecontrol.saccade.solve_saccade` from its
  minimum-jerk guess (the problem is built once, outside the timing; its
  build time, compilation included, is ``build_s``);
- ``ocp`` warm: the same solve given a neighbouring solution (the 18 deg
  saccade) as ``warm_start``, as the main-sequence sweep does.  At a fixed
  duration the warm start adds nothing (it carries the duration over, and
  the path is rebuilt by inverse dynamics), so this ratio stays near 1;
- ``opti``: :func:`eyecontrol.bench.baselines.opti_saccade` (MX, RK4
  multiple shooting unrolled, no map, no warm start), timed once;
- ``binocular``: both eyes in one OCP (:func:`eyecontrol.saccade.solve_binocular_saccade`),
  a free-time pure version of 20 deg between far targets (1 km), against the free-time
  single-eye saccade of the same amplitude (``ocp-free``), timed side by side after a warm-up
  (builds outside the timing); ``max_error`` is the largest deviation [deg] of either eye's
  head-frame path from the single-eye one at the same fraction of the duration;
- ``sweep``: the default free-time main sequence over 6 amplitudes
  (5-30 deg), warm-started in turn (:func:`eyecontrol.saccade.main_sequence`),
  timed once as a batch; ``max_error`` is its largest duration error [%]
  against the human ``2.2 A + 21`` ms, and ``found`` counts the saccades
  within the issue's 30 %.

``max_error`` is the largest deviation [deg] of the orientation at the
interval boundaries from the converged OCP at the same grid; ``found`` counts
runs that converged and agree within ``AGREE_DEG``.  Ratio: Opti over cold OCP
(goal >= 20); cold over warm; binocular over single-eye (goal: at most 2.5, in the notes).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import EyeControlError
from ..binocular import target_from_version
from ..saccade import main_sequence, reference_duration, solve_binocular_saccade, solve_saccade
from .baselines import opti_saccade
from .core import BenchRow, Ratio, Suite, summarize, time_call

__all__ = ["run", "SOLVERS", "AGREE_DEG"]

SOLVERS = ("ocp", "opti", "binocular", "sweep")
BINOCULAR_GOAL = 2.5  # a binocular solve costs at most this many single-eye solves
SWEEP_DEG = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
AGREE_DEG = 0.01  # the landing tolerance; two IPOPT solves at tol 1e-6 agree to ~2e-3 deg
AMPLITUDE, DIRECTION, DURATION = math.radians(20.0), math.radians(90.0), 0.065


def _boundaries(res) -> np.ndarray:
    return res.rotation_vector[::res.substeps]


def _error(u: np.ndarray, ref: np.ndarray) -> float:
    return float(np.degrees(np.max(np.abs(u - ref))))


def run(quick: bool = False, solvers: Sequence[str] | None = None) -> Suite:
    """Time the saccade OCP (cold and warm) and the Opti baseline; see the module docstring."""
    chosen = list(SOLVERS) if not solvers else [s for s in solvers if s in SOLVERS]
    suite = Suite("saccade")
    grids = [(10, 13)] if quick else [(50, 6), (100, 3), (200, 2)]
    budget = 1.0 if quick else 5.0
    for K, M in grids:
        case = f"20deg_K{K}"
        kw = dict(duration=DURATION, intervals=K, substeps=M)
        try:
            ref = solve_saccade(AMPLITUDE, DIRECTION, **kw)
        except EyeControlError as exc:
            suite.notes.append(f"{case}: the reference OCP solve failed: {exc}")
            continue
        ref_u = _boundaries(ref)
        ocp_median = warm_median = None
        if "ocp" in chosen:
            times, res = time_call(lambda: solve_saccade(AMPLITUDE, DIRECTION, **kw), budget_s=budget, warmup=0)
            err = _error(_boundaries(res), ref_u)
            med, p95, total = summarize(times)
            ocp_median = med
            suite.rows.append(BenchRow("saccade", case, "ocp", f"cold, K={K} M={M}, {res.iterations} it", 1,
                                       med, p95, total, ref.build_time_s,
                                       int(res.converged and err <= AGREE_DEG), err))
            try:
                near = solve_saccade(math.radians(18.0), DIRECTION, **kw)
            except EyeControlError as exc:
                suite.notes.append(f"{case}: the 18 deg saccade for the warm start failed: {exc}")
                near = None
            if near is not None:
                times, res = time_call(lambda: solve_saccade(AMPLITUDE, DIRECTION, warm_start=near, **kw),
                                       budget_s=budget, warmup=0)
                err = _error(_boundaries(res), ref_u)
                med, p95, total = summarize(times)
                warm_median = med
                suite.rows.append(BenchRow("saccade", case, "ocp-warm", f"from 18 deg, {res.iterations} it", 1,
                                           med, p95, total, 0.0, int(res.converged and err <= AGREE_DEG), err))
        if ocp_median and warm_median:
            suite.ratios.append(Ratio(f"ocp cold / warm, K={K}", "ocp", "ocp-warm", ocp_median / warm_median, None))
        if "opti" in chosen and (quick or K <= 100):
            try:
                base = opti_saccade(AMPLITUDE, DIRECTION, DURATION, K, M)
            except EyeControlError as exc:
                suite.notes.append(f"{case}: {exc}")
                continue
            err = _error(base["rotation_vector"], ref_u)
            ok = base["status"] == "Solve_Succeeded" and err <= AGREE_DEG
            t = base["solve_time_s"]
            suite.rows.append(BenchRow("saccade", case, "opti", f"MX, no map, {base['iterations']} it", 1,
                                       t, t, t, base["build_time_s"], int(ok), err))
            if ocp_median:
                suite.ratios.append(Ratio(f"opti / ocp (cold), K={K}", "opti", "ocp", t / ocp_median, 20.0))
    if "binocular" in chosen:
        _binocular(suite, quick)
    if "sweep" in chosen:
        _sweep(suite, quick)
    return suite


def _binocular(suite: Suite, quick: bool) -> None:
    K = 30 if quick else 50  # not 20: there the single-eye ladder crawls (244 iterations)
    budget = 1.0 if quick else 5.0
    case = f"20deg_version_K{K}"
    far = (np.array([0.0, 0.0, 1e3]), target_from_version(math.radians(20.0), 0.0, 1e3))
    try:
        t_mono, mono = time_call(lambda: solve_saccade(AMPLITUDE, DIRECTION, intervals=K), budget_s=budget)
        t_bino, bino = time_call(lambda: solve_binocular_saccade(*far, intervals=K), budget_s=budget)
    except EyeControlError as exc:
        suite.notes.append(f"{case}: {exc}")
        return
    rows = []
    for label, times, res, err in (
            ("ocp-free", t_mono, mono, 0.0),
            ("binocular", t_bino, bino, max(_path_error(bino, bino.eye(e).rotation_vector, mono)
                                            for e in ("left", "right")))):
        med, p95, total = summarize(times)
        rows.append(BenchRow("saccade", case, label, f"free time, {res.iterations} it", 1, med, p95, total,
                             res.build_time_s, int(res.converged and err <= AGREE_DEG), err))
    suite.rows.extend(rows)
    ratio = Ratio.between(f"binocular / single eye, K={K}", rows[1], rows[0])
    suite.ratios.append(ratio)
    if math.isfinite(ratio.value):
        verdict = "met" if ratio.value <= BINOCULAR_GOAL else "not met"
        suite.notes.append(f"{case}: a binocular solve costs {ratio.value:.2f} single-eye solves (goal <= "
                           f"{BINOCULAR_GOAL:g}: {verdict})")


def _path_error(res, u: np.ndarray, ref) -> float:
    """Largest deviation [deg] of head-frame orientations ``u`` at ``res.t`` from ``ref``'s, at the same
    normalised time (both eyes of a pure version to the left turn about +h2, as the single eye does)."""
    tau, ref_tau = res.t / res.duration_s, ref.t / ref.duration_s
    return _error(u, np.stack([np.interp(tau, ref_tau, ref.rotation_vector[:, k]) for k in range(3)], -1))


def _sweep(suite: Suite, quick: bool) -> None:
    K = 20 if quick else 50
    amps = np.radians(SWEEP_DEG[::2] if quick else SWEEP_DEG)
    case = f"main_sequence_{len(amps)}_K{K}"
    try:
        times, res = time_call(lambda: main_sequence(amps, DIRECTION, intervals=K), budget_s=0.0, warmup=0, min_reps=1)
    except EyeControlError as exc:
        suite.notes.append(f"{case}: the main-sequence sweep failed: {exc}")
        return
    err = np.abs(res.duration_s / reference_duration(amps) - 1)
    med, p95, total = summarize(times)
    suite.rows.append(BenchRow("saccade", case, "sweep", f"free time, warm, {res.iterations} it", len(amps),
                               med, p95, total, res.build_time_s, int(np.sum(err <= 0.3)), float(100 * err.max())))
