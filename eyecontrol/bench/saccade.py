"""Benchmark suite ``saccade``: the project's OCP in process and as a command, against plain Opti.

Solvers (``--solver``) and their rows:

- ``ocp``: the 20 deg saccade solved in process by
  :func:`eyecontrol.saccade.solve_saccade`, the problem built (or loaded)
  once outside the timing, its build time in ``build_s``.
  ``20deg_free_K100``: the default command's saccade (free time, direction
  0, 100 intervals), serial (``ocp``) and with the step derivatives on two
  threads (``ocp-2threads``), and warm-started from the 18 deg optimum
  (``ocp-warm``, as the main-sequence sweep does: in free time the warm start
  sets the first attempt's duration).  ``20deg_K*``: at the fixed human
  duration (65 ms, direction 90 deg), where a warm start changes nothing;
- ``rk4``: the same free saccade with classical RK4 (two substeps per
  interval), the integrator before the exponential one;
- ``opti``: :func:`eyecontrol.bench.baselines.opti_saccade` at the fixed
  duration (MX, RK4 shooting unrolled, no map, no compiled code), in process;
  its answer is checked against the OCP with RK4 at the same grid (the same
  discrete NLP), its time against the OCP's default;
- ``process``: whole processes, timed from launch to exit with bytecode
  cached as an installed package has it: ``eyecontrol saccade --amplitude 20
  --direction 0 --json`` on a cold cache (no saved problem: it builds and
  saves the NLP; the compiled step libraries are copied in, their one-off
  compile is not timed) and warm (it loads it), against the same free-time
  saccade as a plain Opti script; the fixed-duration saccade as a command and
  as a plain Opti script; ``eyecontrol main-sequence`` over 6 amplitudes
  (5-30 deg, warm);
- ``binocular``: both eyes in one OCP (:func:`eyecontrol.saccade.solve_binocular_saccade`),
  a free-time pure version of 20 deg between far targets (1 km), against the free-time
  single-eye saccade of the same amplitude (``ocp-free``), timed side by side after a warm-up
  (builds outside the timing); ``max_error`` is the largest deviation [deg] of either eye's
  head-frame path from the single-eye one at the same fraction of the duration;
- ``sweep``: the default free-time main sequence over 6 amplitudes
  (5-30 deg), each saccade on its own, through the sweep runner in this
  process (what ``eyecontrol main-sequence`` runs; the ``sweep`` suite times
  it on several workers), timed once as a batch; ``max_error`` is its largest duration error [%]
  against the human ``2.2 A + 21`` ms, and ``found`` counts the saccades
  within the project's 30 % (``SWEEP_DURATION_REL``).

- ``six``: the free-time 20 deg saccade of the six-muscle UPAT eye (``preset("upat")``: 12 split
  controls, Listing's law held at every interval's end, its cost of time calibrated once outside the
  timing) against the paper's four recti (``ocp-free``), the same grid, timed side by side; the
  ratio is what the obliques cost a plan (for a real-time planner that must serve every plant).
  ``max_error`` is each plan's landing error [deg], ``found`` whether it converged and landed within
  ``AGREE_DEG``;
- ``table``: the iteration table, one row per amplitude over 8 directions
  (0, 45, ..., 315 deg) at the default settings: ``found`` counts the
  directions solved by the first attempt in at most ``FIRST_ATTEMPT_MAX_IT``
  iterations, the settings list those iterations, and ``max_error`` is the
  largest of them (``error_unit`` "iterations"; NaN when one needed a retry);
- ``moco`` (full runs only, when OpenSim is installed): the same 20 deg saccade
  as a MocoStudy (:func:`eyecontrol.opensim.moco.moco_saccade`: the ``degroote``
  export, MocoCasADiSolver, 50 mesh intervals after a 10-interval solve as its
  guess) against ``ocp-same-cost``, the OCP
  with the same cost (``MOCO_CASES``): pure effort (``late_growth = 0``,
  ``time_weight = 0``) at the human duration, and with free time effort plus the
  default linear cost of time (``time_weight = 0.24``).  Pure effort has no
  saccade-like free-time optimum: with the least-effort holding it runs to the
  OCP's default bound (1.5 times the human duration, 97.5 ms), and within
  5-300 ms it lies at 166 ms on a cost so flat (0.3584 against 0.3588 at 150 ms)
  that the OCP needs about 190 iterations.  Each Moco solve takes minutes, so it
  is timed once.  ``max_error`` of a ``moco`` row is the larger relative
  difference [%] in duration (free time) and peak velocity; ``found`` is 1 when
  both solves converged and it is within ``MOCO_AGREE_REL``.  A ``blended-plant``
  row solves the same case on the study's own plant (its activation blends the
  two time constants where eq. (15) switches them) with exact derivatives
  (:func:`.baselines.blended_plant_saccade`, ``BLENDED_INTERVALS``); its
  ``max_error`` is Moco's larger relative difference [%] from that optimum.

For the ``ocp``, ``rk4``, ``opti``, ``process`` and ``binocular`` rows ``max_error``
is the largest deviation [deg] of the orientation at the interval boundaries from
the converged OCP of the same case, and ``found`` counts answers within
``AGREE_DEG``; ``error_unit`` names the unit ("deg"; "%" for the sweep and the
Moco peer, "iterations" for the table).  Ratios (by :meth:`Ratio.between`): Opti
over the OCP (in process, goal >= 20; as whole processes, goal >= 30), RK4 over
the exponential integrator, serial over two threads, cold over warm, the cold
over the warm command, Moco over the same-cost OCP, binocular over single eye in
wall time and in CPU time (goal: at most 2.5, in the notes), six muscles over four.
"""

from __future__ import annotations

import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..binocular import target_from_version
from ..compiled import cache_dir
from ..errors import EyeControlError
from ..params import PlantParams
from ..saccade import solve_binocular_saccade, solve_saccade
from ..saccade.sweep import SaccadeSweep, saccade_task
from ..sweep import run_sweep
from .baselines import blended_plant_saccade, opti_saccade
from .core import BenchRow, Ratio, Suite, summarize, time_call, time_call_cpu

__all__ = ["run", "SOLVERS", "AGREE_DEG", "FIRST_ATTEMPT_MAX_IT", "SOLVE_GOAL_S"]

SOLVERS = ("ocp", "rk4", "opti", "process", "table", "binocular", "six", "sweep", "moco")
BINOCULAR_GOAL = 2.5  # a binocular solve costs at most this many single-eye solves
SWEEP_DEG = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
SWEEP_DURATION_REL = 0.3  # free-time durations within 30 % of the human main sequence
TABLE_DEG = (2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0)
TABLE_DIRECTIONS_DEG = tuple(range(0, 360, 45))
FIRST_ATTEMPT_MAX_IT = 40  # the iteration table's goal: every case on its first attempt within this
AGREE_DEG = 0.01  # the project's landing tolerance; two IPOPT solves at tol 1e-6 agree to ~2e-3 deg
SOLVE_GOAL_S = 0.15  # the 20 deg solve's goal, median [s]
PROCESS_GOAL_S = 1.0  # the warm command's goal [s]
WARM_FROM_DEG = 18.0  # the ocp-warm row starts from this amplitude's optimum
SWEEP_PROCESS_GOAL_S = 3.0  # the 6-amplitude main sequence as a whole process [s]
AMPLITUDE, DIRECTION, DURATION = math.radians(20.0), math.radians(90.0), 0.065
MOCO_INTERVALS = 50
# (label, fixed duration or None for free time, cost weights): costs both tools can state
MOCO_CASES = (
    ("effort_fixed", DURATION, {"late_growth": 0.0, "time_weight": 0.0}),
    ("effort+time_free", None, {"late_growth": 0.0, "time_weight": 0.24}),
)
MOCO_TIMEOUT_S = 3600.0
MOCO_AGREE_REL = 0.01  # duration and peak velocity within 1 %: two transcriptions of one problem
# the study's own plant with exact derivatives (blended_plant_saccade): its optimum moves < 0.05 % from 200 to
# 400 intervals in duration, peak velocity and cost (2026-12-24)
BLENDED_INTERVALS = 200


def _boundaries(res) -> np.ndarray:
    return res.rotation_vector[::res.substeps]


def _error(u: np.ndarray, ref: np.ndarray) -> float:
    return float(np.degrees(np.max(np.abs(u - ref))))


def run(quick: bool = False, solvers: Sequence[str] | None = None) -> Suite:
    """Time the saccade OCP in process and as a command against Opti; see the module docstring."""
    chosen = list(SOLVERS) if not solvers else [s for s in solvers if s in SOLVERS]
    suite = Suite("saccade")
    budget = 1.0 if quick else 5.0
    if "ocp" in chosen or "rk4" in chosen:
        _free(suite, chosen, quick, budget)
    if "ocp" in chosen or "opti" in chosen:
        _fixed(suite, chosen, quick, budget)
    if "process" in chosen:
        _processes(suite, quick)
    if "table" in chosen:
        _table(suite, quick)
    if "binocular" in chosen:
        _binocular(suite, quick)
    if "six" in chosen:
        _six(suite, quick)
    if "sweep" in chosen:
        _sweep(suite, quick)
    if "moco" in chosen and not quick:
        _moco(suite)
    return suite


def _free(suite: Suite, chosen: list[str], quick: bool, budget: float) -> None:
    """The default command's 20 deg saccade in process: serial, two threads, and RK4."""
    K = 20 if quick else 100
    case = f"20deg_free_K{K}"
    try:
        ref = solve_saccade(AMPLITUDE, 0.0, intervals=K)
    except EyeControlError as exc:
        suite.notes.append(f"{case}: the reference OCP solve failed: {exc}")
        return
    ref_u = _boundaries(ref)
    rows: dict[str, BenchRow] = {}
    variants = []
    if "ocp" in chosen:
        variants += [("ocp", {}, ""), ("ocp-2threads", {"threads": 2}, ", step derivatives on 2 threads")]
        try:  # free time is where a warm start acts: it sets the first attempt's duration
            near = solve_saccade(math.radians(WARM_FROM_DEG), 0.0, intervals=K)
            variants.append(("ocp-warm", {"warm_start": near}, f", warm from {WARM_FROM_DEG:g} deg"))
        except EyeControlError as exc:
            suite.notes.append(f"{case}: the {WARM_FROM_DEG:g} deg saccade for the warm start failed: {exc}")
    if "rk4" in chosen:
        variants.append(("ocp-rk4", {"integrator": "rk4"}, ", classical RK4"))
    for name, kw, what in variants:
        try:
            solve_saccade(AMPLITUDE, 0.0, intervals=K, **kw)  # builds (or loads) outside the timing
            times, res = time_call(lambda: solve_saccade(AMPLITUDE, 0.0, intervals=K, **kw), budget_s=budget,
                                   warmup=0)
        except EyeControlError as exc:
            suite.notes.append(f"{case} / {name}: {exc}")
            continue
        # RK4 carries 2 substeps per interval: compare the interval boundaries
        err = _error(_boundaries(res), ref_u)
        med, p95, total = summarize(times)
        rows[name] = BenchRow("saccade", case, name, f"free time, K={K} M={res.substeps}{what}, {res.iterations} it",
                              1, med, p95, total, res.build_time_s, int(res.converged and err <= AGREE_DEG), err,
                              "deg")
        suite.rows.append(rows[name])
    for name, what in (("ocp", "serial"), ("ocp-2threads", "two threads")):
        if name in rows and not quick:  # the goal is set for the default 100 intervals
            met = "met" if rows[name].median_s <= SOLVE_GOAL_S else "not met"
            suite.notes.append(f"saccade: the {case} solve ({what}) takes {rows[name].median_s:.3f} s median in "
                               f"process (goal <= {SOLVE_GOAL_S:g} s: {met})")
    if "ocp" in rows and "ocp-rk4" in rows:
        suite.ratios.append(Ratio.between(f"rk4 / exponential RK4, {case}", rows["ocp-rk4"], rows["ocp"]))
    if "ocp" in rows and "ocp-2threads" in rows:
        suite.ratios.append(Ratio.between(f"serial / 2 threads, {case}", rows["ocp"], rows["ocp-2threads"]))
    if "ocp" in rows and "ocp-warm" in rows:
        suite.ratios.append(Ratio.between(f"ocp cold / warm, {case}", rows["ocp"], rows["ocp-warm"],
                                          slow_label="ocp", fast_label="ocp-warm"))


def _fixed(suite: Suite, chosen: list[str], quick: bool, budget: float) -> None:
    """The 20 deg saccade at the fixed human duration: OCP cold and warm, and the Opti baseline."""
    grids = [10] if quick else [50, 100, 200]
    for K in grids:
        case = f"20deg_K{K}"
        kw = dict(duration=DURATION, intervals=K)
        try:
            ref = solve_saccade(AMPLITUDE, DIRECTION, **kw)
        except EyeControlError as exc:
            suite.notes.append(f"{case}: the reference OCP solve failed: {exc}")
            continue
        ref_u = _boundaries(ref)
        ocp_row = None
        if "ocp" in chosen:  # no warm row: with a fixed duration a warm start changes nothing (solve_saccade)
            times, res = time_call(lambda: solve_saccade(AMPLITUDE, DIRECTION, **kw), budget_s=budget, warmup=0)
            err = _error(_boundaries(res), ref_u)
            med, p95, total = summarize(times)
            ocp_row = BenchRow("saccade", case, "ocp", f"K={K} M={res.substeps}, {res.iterations} it", 1, med, p95,
                               total, ref.build_time_s, int(res.converged and err <= AGREE_DEG), err, "deg")
            suite.rows.append(ocp_row)
        if "opti" in chosen and (quick or K == 100):
            try:
                ref_rk4 = solve_saccade(AMPLITUDE, DIRECTION, integrator="rk4", **kw)
                base = opti_saccade(AMPLITUDE, DIRECTION, DURATION, K, ref_rk4.substeps)
            except EyeControlError as exc:
                suite.notes.append(f"{case}: {exc}")
                continue
            err = _error(base["rotation_vector"], _boundaries(ref_rk4))
            ok = base["status"] == "Solve_Succeeded" and err <= AGREE_DEG
            t = base["solve_time_s"]
            opti_row = BenchRow("saccade", case, "opti", f"MX, no map, RK4 M={ref_rk4.substeps}, "
                                f"{base['iterations']} it", 1,
                                t, t, t, base["build_time_s"], int(ok), err, "deg")
            suite.rows.append(opti_row)
            if ocp_row:
                suite.ratios.append(Ratio.between(f"opti / ocp (cold), K={K}", opti_row, ocp_row, 20.0,
                                                  slow_label="opti", fast_label="ocp"))


# --- whole processes ------------------------------------------------------------------------------------------

_OPTI_SCRIPT = """
import json, math, sys
from eyecontrol.bench.baselines import opti_saccade
r = opti_saccade(math.radians(20), math.radians({direction!r}), {duration!r}, {K}, {M})
json.dump({{"status": r["status"], "iterations": r["iterations"],
            "rotation_vector_deg": [[math.degrees(v) for v in row] for row in r["rotation_vector"]]}}, sys.stdout)
"""


class _Processes:
    """Runs commands as fresh processes on one cache folder, with bytecode cached as after an install."""

    def __init__(self, folder: Path) -> None:
        self.cache = folder / "cache"
        self.env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        self.env.update(EYECONTROL_CACHE=str(self.cache), PYTHONPYCACHEPREFIX=str(folder / "pycache"))
        self.cache.mkdir()
        source = cache_dir()  # the compiled step libraries: their one-off compile is not what is timed
        for path in source.glob("saccade_step*.so*"):
            shutil.copy2(path, self.cache / path.name)

    def run(self, args: list[str]) -> tuple[float, float, str]:
        """(wall s, CPU s, stdout) of ``python args``; raises EyeControlError on a failure."""
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, *args], env=self.env, capture_output=True, text=True,
                              timeout=3600)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        if proc.returncode != 0:
            raise EyeControlError(f"{' '.join(args[:4])} ... exited with {proc.returncode}: "
                                  f"{proc.stderr.strip().splitlines()[-1:] or ''}")
        return wall, cpu, proc.stdout

    def timed(self, args: list[str], reps: int) -> tuple[np.ndarray, np.ndarray, dict]:
        """Per-run wall and CPU seconds of ``reps`` runs, and the last run's JSON."""
        walls, cpus, out = [], [], ""
        for _ in range(reps):
            wall, cpu, out = self.run(args)
            walls.append(wall)
            cpus.append(cpu)
        return np.array(walls), np.array(cpus), json.loads(out)


def _processes(suite: Suite, quick: bool) -> None:
    K = 20 if quick else 100
    reps = 3 if quick else 7
    free = ["-m", "eyecontrol", "saccade", "--amplitude", "20", "--direction", "0", "--intervals", str(K), "--json"]
    fixed = ["-m", "eyecontrol", "saccade", "--amplitude", "20", "--direction", "90", "--duration", str(DURATION),
             "--intervals", str(K), "--json"]
    sweep = ["-m", "eyecontrol", "main-sequence", "--amplitudes", *(f"{a:g}" for a in SWEEP_DEG),
             "--direction", "90", "--intervals", str(K), "--json", "--no-progress"]
    try:
        ref_free = solve_saccade(AMPLITUDE, 0.0, intervals=K)
        ref_fixed = solve_saccade(AMPLITUDE, DIRECTION, duration=DURATION, intervals=K)
        ref_rk4 = solve_saccade(AMPLITUDE, DIRECTION, duration=DURATION, intervals=K, integrator="rk4")
        ref_rk4_free = solve_saccade(AMPLITUDE, 0.0, intervals=K, integrator="rk4")
    except EyeControlError as exc:
        suite.notes.append(f"process: the reference OCP solves failed: {exc}")
        return
    with tempfile.TemporaryDirectory(prefix="eyecontrol-bench-") as tmp:
        procs = _Processes(Path(tmp))
        rows: dict[str, BenchRow] = {}

        def add(name: str, case: str, args: list[str], reps_: int, what: str, ref=None, ref_u=None) -> None:
            try:
                walls, cpus, out = procs.timed(args, reps_)
            except (EyeControlError, subprocess.TimeoutExpired, ValueError) as exc:
                suite.notes.append(f"{case} / {name}: {exc}")
                return
            if ref_u is None:  # the main sequence: every saccade solved
                err, ok = 0.0, bool(out.get("rows")) and all(r["status"] == "Solve_Succeeded" for r in out["rows"])
            else:
                u = np.radians(np.array(out["rotation_vector_deg"]))
                err = _error(u[::ref.substeps] if ref is not None else u, ref_u)
                ok = out.get("status") == "Solve_Succeeded" and err <= AGREE_DEG
            med, p95, total = summarize(walls)
            rows[name] = BenchRow("saccade", case, name, f"{what}; CPU {np.median(cpus):.3g} s median", 1,
                                  med, p95, total, 0.0, int(ok), err, "deg")
            suite.rows.append(rows[name])

        try:
            procs.run(["-m", "eyecontrol", "--version"])  # bytecode of every module, as after an install
        except EyeControlError as exc:
            suite.notes.append(f"process: {exc}")
            return
        add("cli-cold", f"process_20deg_free_K{K}", free, 1, "eyecontrol saccade, no saved problem: builds and saves",
            ref_free, _boundaries(ref_free))
        add("cli-warm", f"process_20deg_free_K{K}", free, reps, "eyecontrol saccade, loads the saved problem",
            ref_free, _boundaries(ref_free))
        procs.run(fixed)  # saves its problem
        add("cli-warm", f"process_20deg_K{K}", fixed, reps, "eyecontrol saccade --duration 0.065, warm",
            ref_fixed, _boundaries(ref_fixed))
        procs.run(sweep)
        add("cli-warm", f"process_main_sequence_{len(SWEEP_DEG)}_K{K}", sweep, 3 if not quick else 1,
            "eyecontrol main-sequence, warm")
        script = _OPTI_SCRIPT.format(direction=90.0, duration=DURATION, K=K, M=ref_rk4.substeps)
        add("opti", f"process_20deg_K{K}", ["-c", script], 1, f"python: the plain Opti script, RK4 M={ref_rk4.substeps}",
            None, _boundaries(ref_rk4))
        M_free = ref_rk4_free.substeps
        script = _OPTI_SCRIPT.format(direction=0.0, duration=None, K=K, M=M_free)
        add("opti", f"process_20deg_free_K{K}", ["-c", script], 1,
            f"python: the plain Opti script, free time, RK4 M={M_free}", None, _boundaries(ref_rk4_free))
    free_case, fixed_case = f"process_20deg_free_K{K}", f"process_20deg_K{K}"
    cold = next((r for r in suite.rows if r.case == free_case and r.solver == "cli-cold"), None)
    warm = next((r for r in suite.rows if r.case == free_case and r.solver == "cli-warm"), None)
    fixed_warm = next((r for r in suite.rows if r.case == fixed_case and r.solver == "cli-warm"), None)
    opti = next((r for r in suite.rows if r.case == fixed_case and r.solver == "opti"), None)
    opti_free = next((r for r in suite.rows if r.case == free_case and r.solver == "opti"), None)
    if cold and warm:
        suite.ratios.append(Ratio.between("command cold / warm cache", cold, warm))
    if opti_free and warm:  # the goal's command: free time, direction 0
        suite.ratios.append(Ratio.between(f"opti / eyecontrol saccade, free time, whole processes, K={K}", opti_free,
                                          warm, 30.0))
    if opti and fixed_warm:
        suite.ratios.append(Ratio.between(f"opti / eyecontrol saccade --duration, whole processes, K={K}", opti,
                                          fixed_warm))
    if warm and not quick:
        met = "met" if warm.median_s < PROCESS_GOAL_S else "not met"
        suite.notes.append(f"saccade: the warm command takes {warm.median_s:.3f} s median "
                           f"(goal < {PROCESS_GOAL_S:g} s: {met})")
    seq = next((r for r in suite.rows if r.case.startswith("process_main_sequence")), None)
    if seq and not quick:
        met = "met" if seq.median_s < SWEEP_PROCESS_GOAL_S else "not met"
        suite.notes.append(f"saccade: the {len(SWEEP_DEG)}-amplitude main sequence takes {seq.median_s:.2f} s as a "
                           f"whole process (goal < {SWEEP_PROCESS_GOAL_S:g} s: {met})")


# --- iteration table ------------------------------------------------------------------------------------------

def _table(suite: Suite, quick: bool) -> None:
    K = 20 if quick else 100
    amplitudes = (5.0, 20.0, 40.0) if quick else TABLE_DEG
    directions = TABLE_DIRECTIONS_DEG[::4] if quick else TABLE_DIRECTIONS_DEG
    solve_saccade(math.radians(amplitudes[0]), 0.0, intervals=K)  # the build, outside the timing
    firsts = []
    for A in amplitudes:
        its, times, first = [], [], 0
        for D in directions:
            t0 = time.perf_counter()
            try:
                res = solve_saccade(math.radians(A), math.radians(D), intervals=K)
            except EyeControlError as exc:
                res = exc.result
            times.append(time.perf_counter() - t0)
            it = res.iterations if res is not None and res.attempts == 1 else -1
            its.append(it)
            first += int(res is not None and res.converged and res.attempts == 1 and it <= FIRST_ATTEMPT_MAX_IT)
        med, p95, total = summarize(np.array(times))
        shown = " ".join(str(i) if i >= 0 else "retry" for i in its)
        suite.rows.append(BenchRow("saccade", f"iterations_{A:g}deg", "table",
                                   f"first-attempt iterations at {'/'.join(f'{d:g}' for d in directions)} deg: "
                                   f"{shown}", len(directions), med, p95, total, 0.0, first,
                                   float(max(its) if min(its) >= 0 else math.nan), "iterations"))
        firsts.append(first)
    suite.notes.append(f"saccade: iteration table (default settings, K={K}, free time, from primary): {sum(firsts)} "
                       f"of {len(amplitudes) * len(directions)} cases solved on the first attempt within "
                       f"{FIRST_ATTEMPT_MAX_IT} iterations (rows iterations_*)")


def _binocular(suite: Suite, quick: bool) -> None:
    K = 30 if quick else 50  # not 20: there the single-eye ladder crawls (244 iterations)
    budget = 1.0 if quick else 5.0
    case = f"20deg_version_K{K}"
    far = (np.array([0.0, 0.0, 1e3]), target_from_version(math.radians(20.0), 0.0, 1e3))
    try:
        t_mono, c_mono, mono = time_call_cpu(lambda: solve_saccade(AMPLITUDE, DIRECTION, intervals=K),
                                             budget_s=budget)
        t_bino, c_bino, bino = time_call_cpu(lambda: solve_binocular_saccade(*far, intervals=K), budget_s=budget)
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
                             res.build_time_s, int(res.converged and err <= AGREE_DEG), err, "deg"))
    suite.rows.extend(rows)
    ratio = Ratio.between(f"binocular / single eye, K={K}", rows[1], rows[0])
    # the CPU time beside the wall time: on a shared machine a wall ratio also holds the waits for a core
    cpu = Ratio.between(f"binocular / single eye, K={K}, CPU time", rows[1], rows[0],
                        seconds=(float(np.median(c_bino)), float(np.median(c_mono))))
    suite.ratios.extend((ratio, cpu))
    if math.isfinite(ratio.value):
        verdict = {r.name: "met" if r.value <= BINOCULAR_GOAL else "not met" for r in (ratio, cpu)}
        suite.notes.append(f"{case}: a binocular solve costs {ratio.value:.2f} single-eye solves in wall time "
                           f"({verdict[ratio.name]}) and {cpu.value:.2f} in CPU time ({verdict[cpu.name]}); goal <= "
                           f"{BINOCULAR_GOAL:g}; median CPU {np.median(c_bino):.3f} s against "
                           f"{np.median(c_mono):.3f} s")


def _six(suite: Suite, quick: bool) -> None:
    """The six-muscle plan against the four recti's, side by side (module docstring)."""
    from ..params import preset

    K = 30 if quick else 50
    budget = 1.0 if quick else 5.0
    case = f"20deg_free_K{K}_six"
    plans = {"ocp-free": PlantParams(), "ocp-six": preset("upat")}
    timed = {}
    try:
        for label, params in plans.items():
            timed[label] = time_call_cpu(lambda params=params: solve_saccade(AMPLITUDE, DIRECTION, intervals=K,
                                                                              params=params), budget_s=budget)
    except EyeControlError as exc:
        suite.notes.append(f"{case}: {exc}")
        return
    rows = {}
    for label, (times, _, res) in timed.items():
        med, p95, total = summarize(times)
        err = math.degrees(res.final_error)
        rows[label] = BenchRow("saccade", case, label, f"free time, {len(res.muscles)} muscles, {res.iterations} it",
                               1, med, p95, total, res.build_time_s, int(res.converged and err <= AGREE_DEG), err,
                               "deg")
    suite.rows.extend(rows.values())
    suite.ratios.append(Ratio.between(f"six muscles / four recti, {case}", rows["ocp-six"], rows["ocp-free"]))
    suite.ratios.append(Ratio.between(f"six muscles / four recti, {case}, CPU time", rows["ocp-six"],
                                      rows["ocp-free"], seconds=(float(np.median(timed["ocp-six"][1])),
                                                                 float(np.median(timed["ocp-free"][1])))))


def _path_error(res, u: np.ndarray, ref) -> float:
    """Largest deviation [deg] of head-frame orientations ``u`` at ``res.t`` from ``ref``'s, at the same
    normalised time (both eyes of a pure version to the left turn about +h2, as the single eye does)."""
    tau, ref_tau = res.t / res.duration_s, ref.t / ref.duration_s
    return _error(u, np.stack([np.interp(tau, ref_tau, ref.rotation_vector[:, k]) for k in range(3)], -1))


def _sweep(suite: Suite, quick: bool) -> None:
    K = 20 if quick else 50
    amps = SWEEP_DEG[::2] if quick else SWEEP_DEG
    case = f"main_sequence_{len(amps)}_K{K}"
    task = saccade_task(SaccadeSweep(PlantParams.paper(), "linear", K, math.degrees(DIRECTION)))
    times, res = time_call(lambda: run_sweep(task, [{"amplitude_deg": a} for a in amps]), budget_s=0.0, warmup=0,
                           min_reps=1)
    rows = res.as_dicts()
    for failure in res.failures:
        suite.notes.append(f"{case}: the saccade of {failure.case['amplitude_deg']:g} deg failed: {failure.status}")
    err = np.abs(np.array([r["duration_s"] / r["reference_duration_s"] for r in rows]) - 1)
    iterations = sum(r["iterations"] for r, outcome in zip(rows, res.outcomes) if outcome.ok)
    med, p95, total = summarize(times)
    suite.rows.append(BenchRow("saccade", case, "sweep", f"free time, each on its own, {iterations} it", len(amps),
                               med, p95, total, res.build_time_s, int(np.sum(err <= SWEEP_DURATION_REL)),
                               float(100 * np.nanmax(err)), "%"))


def _blended(suite: Suite, case: str, duration: float | None, weights: dict, moco) -> None:
    """The Moco study's own plant (its blended activation) with exact derivatives: a row, and Moco against it."""
    from ..opensim.model import DEGROOTE_MAX_FORCE_N
    from ..opensim.moco import MOCO_ACTIVATION_BLEND_N

    try:
        ref = blended_plant_saccade(AMPLITUDE, DIRECTION, duration, BLENDED_INTERVALS, blend=MOCO_ACTIVATION_BLEND_N,
                                    f_max=DEGROOTE_MAX_FORCE_N, time_weight=weights["time_weight"])
    except EyeControlError as exc:
        suite.notes.append(f"{case}: the blended-plant reference failed: {exc}")
        return
    t = ref["solve_time_s"]
    rel = {k: 100 * (getattr(moco, k) / ref[k] - 1) for k in ("duration_s", "peak_velocity", "cost")}
    suite.rows.append(BenchRow("saccade", case, "blended-plant", f"the Moco study's plant (activation blend "
                               f"{MOCO_ACTIVATION_BLEND_N:g} N), Opti, exact derivatives, {BLENDED_INTERVALS} "
                               f"intervals, {ref['iterations']} it; max_error: Moco against it in % (duration, "
                               "peak velocity)", 1, t, t, t, 0.0, 1,
                               max(abs(rel["peak_velocity"]), abs(rel["duration_s"])), "%"))
    suite.notes.append(
        f"{case}: on the study's own plant (blended activation, exact derivatives, {BLENDED_INTERVALS} intervals) "
        f"the optimum lies at {1e3 * ref['duration_s']:.2f} ms, {math.degrees(ref['peak_velocity']):.1f} deg/s, "
        f"cost {ref['cost']:.5f}; Moco against it: duration {rel['duration_s']:+.2f} %, peak velocity "
        f"{rel['peak_velocity']:+.2f} %, cost {rel['cost']:+.2f} %")


def _moco(suite: Suite) -> None:
    """The Moco peer: one row per side and mode, a ratio, and the comparison in the notes."""
    from ..opensim.moco import MOCO_COARSE_INTERVALS, moco_saccade
    from ..opensim.runtime import INSTALL_HINT, opensim_available

    if not opensim_available():
        suite.notes.append(f"moco: skipped, OpenSim is not installed ({INSTALL_HINT})")
        return
    for label, duration, weights in MOCO_CASES:
        mode = "fixed" if duration is not None else "free"
        case = f"20deg_{label}_K{MOCO_INTERVALS}"
        kw = dict(duration=duration, intervals=MOCO_INTERVALS, weights=weights)
        try:
            times, ours = time_call(lambda: solve_saccade(AMPLITUDE, DIRECTION, **kw), budget_s=2.0, warmup=1)
        except EyeControlError as exc:
            suite.notes.append(f"{case}: the OCP failed: {exc}")
            continue
        try:
            moco = moco_saccade(AMPLITUDE, DIRECTION, timeout_s=MOCO_TIMEOUT_S, **kw)
        except EyeControlError as exc:
            suite.notes.append(f"{case}: {exc}")
            if exc.result is None:
                continue
            moco = exc.result  # its last iterate: shown, and marked as a failure (found 0)
        rel = {"peak velocity": moco.peak_velocity / ours.peak_velocity - 1}
        if mode == "free":
            rel["duration"] = moco.duration_s / ours.duration_s - 1
        worst = max(abs(v) for v in rel.values())
        ok = ours.converged and moco.converged and worst <= MOCO_AGREE_REL
        med, p95, total = summarize(times)
        ocp_row = BenchRow("saccade", case, "ocp-same-cost", f"{label}, {ours.iterations} it", 1, med, p95, total,
                           ours.build_time_s, int(ours.converged), 0.0, "%")
        moco_row = BenchRow("saccade", case, "moco", f"MocoCasADiSolver, Hermite-Simpson, finite differences, "
                            f"L-BFGS, {moco.iterations} it ({moco.coarse_iterations} of them on a "
                            f"{MOCO_COARSE_INTERVALS}-interval mesh first); max_error in % (duration, peak velocity)",
                            1,
                            moco.solve_time_s, moco.solve_time_s, moco.solve_time_s, moco.build_time_s, int(ok),
                            100 * worst, "%")
        suite.rows += [ocp_row, moco_row]
        suite.ratios.append(Ratio.between(f"moco / ocp ({label})", moco_row, ocp_row))
        suite.notes.append(
            f"{case}: duration {1e3 * moco.duration_s:.2f} vs {1e3 * ours.duration_s:.2f} ms, peak velocity "
            f"{math.degrees(moco.peak_velocity):.1f} vs {math.degrees(ours.peak_velocity):.1f} deg/s, cost "
            f"{moco.cost:.5f} vs {ours.cost:.5f}, IPOPT iterations {moco.iterations} vs {ours.iterations}, "
            f"solve {moco.solve_time_s:.1f} s vs {med:.2f} s (Moco vs eyecontrol); "
            + ", ".join(f"{k} {100 * v:+.2f} %" for k, v in rel.items()))
        _blended(suite, case, duration, weights, moco)
