"""The ``realtime`` bench suite (:mod:`eyecontrol.bench.realtime`): schema and optimality, never times.

The quick suite (about 30 s on two cores) runs once; every row must have found all its answers and
report an error within its unit's tolerance.  A tiny case list through the suite's own functions
checks the planner's answers one by one: cost gap to the full solve, landing, KKT residual.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from eyecontrol.bench import SUITES, BenchRow, Suite
from eyecontrol.bench import realtime as rt
from eyecontrol.bench.core import ROW_FIELDS
from eyecontrol.errors import NotConverged
from eyecontrol.saccade.planner import KKT_TOL, Planner

import tolerances as tol

pytestmark = pytest.mark.slow

MAX_ERROR = {"rel. cost": tol.BENCH_REALTIME_COST_GAP_REL, "deg": tol.SACCADE_LANDING_DEG, "KKT": KKT_TOL,
             "deg (loop)": tol.TRACK_SETTLED_DEG, "rel. FD": tol.BENCH_REALTIME_FD_REL,
             "rel. residual": tol.BENCH_REALTIME_LU_REL}


@pytest.fixture(scope="module")
def quick_suite() -> Suite:
    return rt.run(quick=True)


@pytest.fixture(scope="module")
def tiny():
    """One planner, one 20 deg case planned cold beside the full solve, and its replans."""
    planner = Planner(intervals=rt.INTERVALS)
    cold = rt.cold_plans(planner, [rt.Case(20.0, 45.0)])
    return planner, cold, rt.replans(planner, cold)


def test_registered():
    assert SUITES["realtime"] == "eyecontrol.bench.realtime"
    assert set(rt.SOLVERS) == {"planner", "ocp", "replan", "six", "muscles", "loop", "floor"}


def test_quick_rows_are_correct(quick_suite):
    assert quick_suite.name == "realtime" and quick_suite.rows
    assert not quick_suite.failures, [(r.label, r.found, r.n) for r in quick_suite.failures]
    for r in quick_suite.rows:
        assert isinstance(r, BenchRow) and set(r.as_dict()) == set(ROW_FIELDS)
        assert r.suite == "realtime" and r.n >= 1 and r.found == r.n, r.label
        assert r.error_unit in MAX_ERROR, f"{r.label}: error_unit {r.error_unit!r}"
        assert math.isfinite(r.max_error) and r.max_error <= MAX_ERROR[r.error_unit], r.label
        assert r.median_s > 0 and r.p95_s >= r.median_s  # a measurement, not its value


def test_quick_covers_the_brief(quick_suite):
    """Cold rows side by side (the 20 deg row among them), replans at 10/20/30 ms, the six-muscle plant, the
    linear-se and Hill muscles, ratios in wall and CPU time, and the 20 deg p95 set against the goal in the notes."""
    cases = {(r.case, r.solver) for r in quick_suite.rows}
    for case in ("cold_5deg", "cold_20deg", "cold_eccentric", "cold_all", "six_cold_20deg", "se_cold_20deg",
                 "hill_cold_20deg"):
        assert {(case, "planner"), (case, "ocp")} <= cases, case
    for case in ("replan_20deg_t10ms", "replan_20deg_t20ms", "replan_20deg_t30ms", "replan_20deg",
                 "six_replan_20deg"):
        assert (case, "replan") in cases, case
    assert quick_suite.row("cold_20deg", "planner").n == len(rt.QUICK_DIRECTIONS_DEG)
    assert "time weight x3" in quick_suite.row("hill_cold_20deg", "planner").settings
    assert quick_suite.row("replan_20deg", "replan").n == len(rt.QUICK_DIRECTIONS_DEG) * len(rt.REPLAN_TIMES_S)
    names = [q.name for q in quick_suite.ratios]
    assert "solve_saccade / Planner.plan (cold), cold_20deg" in names
    assert "solve_saccade / Planner.plan (cold), cold_20deg, CPU time" in names
    assert all(math.isfinite(q.value) for q in quick_suite.ratios)
    assert any("cold 20 deg plans" in n and "goal p95 <= 5 ms" in n for n in quick_suite.notes)
    loop = quick_suite.row("loop_20deg_step", "loop")
    assert loop.ok and loop.max_error <= tol.TRACK_SETTLED_DEG and "against the period 2000 us" in loop.settings
    assert any("closed loop's control step" in n and "goal p99 < period" in n for n in quick_suite.notes)


def test_quick_has_the_floor(quick_suite):
    """The floor rows (a plan's KKT check, the Jacobian, the Hessian, the KKT system by SuperLU and by LDL^T), each
    checked, their solvers' ratio, and the note that sets their sums against the goal."""
    for case in ("floor_check", "floor_jacobian", "floor_hessian", "floor_kkt_superlu", "floor_kkt_ldl"):
        row = quick_suite.row(case, "floor")
        assert row.ok and row.n == 1 and "at the 20 deg optimum" in row.settings, case  # n: one evaluation a call
    assert quick_suite.row("floor_check", "floor").error_unit == "KKT"
    (note,) = [n for n in quick_suite.notes if n.startswith("realtime: the floor")]
    assert "against the 5 ms goal" in note and "one exact Newton step and the check" in note
    (ratio,) = [q for q in quick_suite.ratios if q.name.startswith("SuperLU / the planner's LDL^T")]
    assert math.isfinite(ratio.value)


def test_floor_derivative_check_can_fail():
    """The floor's central-difference check: a derivative off by 1 % fails it; the exact one passes."""
    x, d = np.linspace(0.1, 1.0, 7), np.ones(7)
    h = rt.FD_STEP
    plus, minus = np.sin(x + h * d), np.sin(x - h * d)
    assert rt._fd_error(np.cos(x) * d, plus, minus) <= tol.BENCH_REALTIME_FD_REL
    assert rt._fd_error(1.01 * np.cos(x) * d, plus, minus) > 1e3 * tol.BENCH_REALTIME_FD_REL


def test_cold_plan_is_the_optimum(tiny):
    _, cold, _ = tiny
    (rec,) = cold
    assert not rec.plan_error and not rec.full_error
    assert rec.plan.converged and rec.full.converged
    assert rec.cost_gap <= tol.BENCH_REALTIME_COST_GAP_REL
    assert rec.plan_landing_deg <= tol.SACCADE_LANDING_DEG
    assert rec.plan.kkt["residual"] <= KKT_TOL
    assert rec.plan_ok and rec.full_ok


def test_replans_are_checked_optima(tiny):
    _, cold, re = tiny
    assert [r.t_s for r in re] == list(rt.REPLAN_TIMES_S)
    for r in re:
        assert not r.error and r.plan.converged and r.plan.method in ("newton", "ipopt")
        assert r.kkt <= KKT_TOL and r.landing_deg <= tol.SACCADE_LANDING_DEG
        assert r.plan.saccade.target_rotation_vector == pytest.approx(cold[0].plan.saccade.target_rotation_vector)
        assert r.ok


def test_rows_of_records(tiny):
    planner, cold, re = tiny
    suite = Suite("realtime")
    prow, frow = rt.cold_rows(suite, "cold_20deg", cold, planner_build_s=planner.build_time_s)
    row = rt.replan_rows(suite, "replan_20deg", re)
    assert (prow.found, frow.found, row.found) == (1, 1, len(re))
    assert prow.max_error == pytest.approx(cold[0].cost_gap)
    assert frow.max_error == pytest.approx(cold[0].full_landing_deg)
    assert row.max_error == pytest.approx(max(r.kkt for r in re))
    assert len(suite.ratios) == 2 and not suite.notes


def test_a_case_that_raises_is_a_failure_row(monkeypatch):
    """NotConverged on either side: recorded, counted as not found, named in the notes; no crash."""
    def fail(*args, **kwargs):
        raise NotConverged("no optimum", status="Maximum_Iterations_Exceeded")

    monkeypatch.setattr(rt, "solve_saccade", fail)
    fake = SimpleNamespace(problem=SimpleNamespace(intervals=rt.INTERVALS, substeps=2), muscle="linear", plan=fail)
    cases = [rt.Case(20.0, 0.0), rt.Case(5.0, 90.0)]
    cold = rt.cold_plans(fake, cases)
    assert [r.plan_error.startswith("NotConverged") for r in cold] == [True, True]
    assert all(r.full_error and not r.plan_ok and not r.full_ok for r in cold)
    suite = Suite("realtime")
    prow, frow = rt.cold_rows(suite, "cold_all", cold)
    assert (prow.found, prow.n, frow.found) == (0, 2, 0) and not prow.ok
    assert len(suite.failures) == 2 and sum("raised NotConverged" in n for n in suite.notes) == 4
    assert all(math.isnan(q.value) for q in suite.ratios)  # no speed-up claimed from failures
    re = rt.replans(fake, cold)
    assert len(re) == 2 * len(rt.REPLAN_TIMES_S) and not any(r.ok for r in re)
    row = rt.replan_rows(suite, "replan_20deg", re)
    assert row.found == 0 and not row.ok
