"""The double step and the closed loop: landing, continuity, safe drives, bad input and the CLI contract."""

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from eyecontrol.cli import main
from eyecontrol.errors import InvalidInput
from eyecontrol.saccade.double_step import double_step, gaze_target
from eyecontrol.saccade.ocp import N_MAX
from eyecontrol.saccade.planner import KKT_TOL, Planner
from eyecontrol.saccade.track import SETTLED_DEG, step_target, trace_target, track

from tolerances import DEG, PLANNER_STATE_ATOL, SACCADE_LANDING_DEG, TRACK_SETTLED_DEG

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def planner():
    return Planner()


def test_double_step_replans_in_flight(planner):
    """With a 10 ms latency the replan starts mid-flight (the first saccade has not landed) and lands on the
    second target; the path is continuous at the switch."""
    first, second = gaze_target(15, 0), gaze_target(15, 10)
    res = double_step(planner, first, second, 0.02, latency_s=0.01)
    assert res.converged and not res.landed_first
    assert_allclose(res.switch_time_s, 0.03)
    assert res.final_error <= SACCADE_LANDING_DEG * DEG and res.second.kkt["residual"] <= KKT_TOL
    x_switch = res.first.state_at(res.switch_time_s)
    assert_allclose(res.second.states[0], x_switch, atol=PLANNER_STATE_ATOL)  # it starts where the eye was
    assert np.linalg.norm(x_switch[4:7]) > 1.0  # in flight
    k = int(np.searchsorted(res.t, res.switch_time_s))
    assert_allclose(res.t[k], res.switch_time_s)
    assert_allclose(res.total_time_s, res.switch_time_s + res.second.saccade.duration_s)
    assert res.total_time_s > res.fresh_time_s  # the detour costs time


def test_double_step_checks_before_work(planner):
    with pytest.raises(InvalidInput, match="Listing orientation"):
        double_step(planner, gaze_target(10, 0), np.array([0.1, 0.0, 0.2]), 0.01)
    with pytest.raises(InvalidInput, match="the step time"):
        double_step(planner, gaze_target(10, 0), gaze_target(0, 5), -0.01)


def test_double_step_measured_latency(planner):
    res = double_step(planner, gaze_target(10, 0), gaze_target(-5, 0), 0.01)
    assert res.replan_latency_s == res.measured_latency_s > 0
    assert res.converged and res.final_error <= SACCADE_LANDING_DEG * DEG


def test_track_step_lands_with_noise_and_mismatch(planner):
    """The real-time goal's case: 500 Hz, 0.05 deg noise, 10 % mismatch, a 20 deg step: within 0.1 deg and staying."""
    res = track(planner, step_target(gaze_target(20, 0)), duration_s=1.5)
    assert res.landed and res.max_error_after_landing_deg <= TRACK_SETTLED_DEG
    assert SETTLED_DEG == TRACK_SETTLED_DEG
    assert np.all(np.isfinite(res.drive)) and np.all(res.drive >= 0) and np.all(res.drive <= N_MAX)
    assert res.error_deg[-1] <= TRACK_SETTLED_DEG
    assert res.mismatch == 0.1 and len(res.replans) >= 1
    assert len(res.step_latency_s) == len(res.t) == 750


def test_track_survives_a_sensor_dropout(planner):
    """20 ms of NaN measurements after the landing: dropped with a warning, the command held, the drives
    finite and safe, and the eye still within 0.1 deg."""
    with pytest.warns(RuntimeWarning, match="non-finite measurement was dropped; the command was held"):
        res = track(planner, step_target(gaze_target(10, 0)), duration_s=1.5, dropout_s=(1.3, 1.32))
    assert res.fallbacks == 10
    assert np.all(np.isfinite(res.drive)) and np.all(res.drive >= 0)
    blind = (res.t >= 1.3) & (res.t < 1.32)
    assert np.all(np.isnan(res.measured[blind]))
    assert np.all(res.drive[blind] == res.drive[np.flatnonzero(blind)[0] - 1])
    assert res.landed and res.max_error_after_landing_deg <= TRACK_SETTLED_DEG


def test_track_unreachable_jump_falls_back(planner):
    """A jump 50 deg away from where the eye rests is beyond one plan: the loop keeps its reference, warns once,
    and never commands a NaN or a negative drive."""
    path = trace_target(np.array([0.0, 0.02, 0.0201, 1.0, 1.0001, 1.5]),
                        np.array([gaze_target(*g) for g in ((0, 0), (0, 0), (-25, 0), (-25, 0), (25, 0), (25, 0))]))
    with pytest.warns(RuntimeWarning, match="the replan failed"):
        res = track(planner, path, duration_s=1.3, noise_deg=0.0)
    failed = [r for r in res.replans if r["status"].startswith("failed")]
    assert len(failed) == 1 and "unreachable in one plan" in failed[0]["status"]
    assert np.all(np.isfinite(res.drive)) and np.all(res.drive >= 0) and np.all(res.drive <= N_MAX)
    assert abs(math.degrees(res.rotation_vector[-1, 1]) + 25.0) < 0.5  # still on the last reachable target


@pytest.mark.parametrize("kw, match", [
    ({"rate_hz": 20.0}, "the loop rate"), ({"noise_deg": -1.0}, "sensor noise"), ({"mismatch": 0.9}, "mismatch"),
    ({"duration_s": 100.0}, "duration"), ({"dropout_s": (0.5, 0.1)}, "dropout_s"),
])
def test_track_bad_input(planner, kw, match):
    with pytest.raises(InvalidInput, match=match):
        track(planner, step_target(gaze_target(5, 0)), **kw)


def test_cli_double_step_and_track(capsys, tmp_path):
    plot = tmp_path / "ds.png"
    assert main(["double-step", "--first", "15", "0", "--second", "15", "10", "--step-ms", "20", "--latency-ms",
                 "10", "--json", "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("t", "rotation_vector_deg", "plans", "replan_latency_s", "final_error_deg"):
        assert key in out
    assert out["final_error_deg"] <= SACCADE_LANDING_DEG and out["replan_latency_s"] == pytest.approx(0.01)
    assert [p["role"] for p in out["plans"]] == ["first", "second", "fresh"]
    assert plot.stat().st_size > 0
    trace = tmp_path / "trace.csv"
    trace.write_text("t_s,az_deg,el_deg\n0,0,0\n0.02,0,0\n0.0201,8,4\n1,8,4\n")
    plot = tmp_path / "track.png"
    assert main(["track", "--target", str(trace), "--duration", "1.5", "--json", "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("t", "error_deg", "step_latency_s", "overruns"):
        assert key in out
    assert len(out["t"]) == len(out["error_deg"]) == len(out["step_latency_s"]) == 750
    assert out["landed"] and out["max_error_after_landing_deg"] <= TRACK_SETTLED_DEG
    assert min(min(row) for row in out["drive"]) >= 0
    assert plot.stat().st_size > 0


def test_cli_saccade_planner_fast(capsys):
    assert main(["saccade", "--amplitude", "10", "--direction", "30", "--intervals", "50", "--planner", "fast",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["planner"]["planner"] == "fast" and out["planner"]["kkt"]["residual"] <= KKT_TOL
    assert out["converged"] and out["final_error_deg"] <= SACCADE_LANDING_DEG and out["amplitude_deg"] == 10


@pytest.mark.parametrize("argv, match", [
    (["saccade", "--amplitude", "10", "--planner", "fast", "--duration", "0.05"], "--duration: not with --planner"),
    (["saccade", "--amplitude", "10", "--planner", "fast", "--cost", "min-jerk"], "--cost min-jerk: not with"),
    (["double-step", "--first", "50", "0", "--second", "0", "0", "--step-ms", "20"], "--first = 50 is outside"),
    (["double-step", "--first", "5", "0", "--second", "0", "0", "--step-ms", "nan"], "finite"),
    (["double-step", "--first", "5", "0", "--second", "0", "0", "--step-ms", "900"], "--step-ms = 900"),
    (["track", "--rate", "10"], "--rate = 10 is outside"),
    (["track", "--target", "nowhere.csv"], "step, ramp or a CSV file"),
    (["track", "--target", "ramp", "--velocity", "100", "--duration", "2"], "within 40 deg"),
    (["track", "--noise-deg", "inf"], "finite"),
])
def test_cli_bad_input_exit_2(capsys, argv, match):
    assert main(argv) == 2
    assert match in capsys.readouterr().err


@pytest.mark.parametrize("rows, match", [
    ("t_s,az_deg,el_deg\n0,0,0\n0.1,60,0\n", "line 3: az_deg = 60 is outside"),
    ("t_s,az_deg,el_deg\n0,0,0\n0,1,0\n", "line 3: t_s = 0 does not increase"),
    ("t_s,az_deg,el_deg\n0,0,0\n0.1,x,0\n", "line 3"),
    ("t_s,az_deg\n0,0\n", "el_deg"),
])
def test_cli_track_bad_csv(capsys, tmp_path, rows, match):
    path = tmp_path / "bad.csv"
    path.write_text(rows)
    assert main(["track", "--target", str(path)]) == 2
    assert match in capsys.readouterr().err
