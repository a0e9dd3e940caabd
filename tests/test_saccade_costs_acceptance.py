"""The saccade costs against the physiology: the acceptance of min-variance+time, and effort unchanged.

Where the min-variance+time cost misses an acceptance number with this plant, the test asserts
the number as specified and is marked ``xfail(strict=True)`` with what was measured (50 intervals,
horizontal saccades), so that the shortfall is on record and a change that meets it shows up.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from eyecontrol.cli import main
from eyecontrol.saccade import main_sequence, reference_duration, solve_saccade
from eyecontrol.saccade.costs import FIXATION_S, NOISE_CONSTANT
from eyecontrol.saccade.measures import profile_measures
from eyecontrol.saccade.ocp import build_problem
from eyecontrol.saccade.solve import FIXED_POINT_TOL
from eyecontrol.saccade.variance import endpoint_variance
from tolerances import (
    ACCEL_FRACTION_LARGE_MAX,
    ACCEL_FRACTION_SMALL_MIN,
    ANTAGONIST_SILENT,
    COST_DURATION_REL,
    COST_PULSE_RATIO,
    COST_REFINEMENT_REL,
    COST_ZIGZAG,
    EFFORT_UNCHANGED,
    KINK_INDEX_GROWTH,
    MIN_JERK_PEAK_REL,
)

pytestmark = pytest.mark.slow

DEG = math.pi / 180
AMPLITUDES_DEG = [5, 10, 20, 40]
REFINED_DEG = [5, 20, 40]
COST = "min-variance+time"
RECORDED = json.loads((Path(__file__).parent / "data" / "saccade_effort_main.json").read_text())


@pytest.fixture(scope="module")
def sweep():
    """The min-variance+time main sequence at its defaults, horizontal (towards the lateral rectus)."""
    return main_sequence(np.radians(AMPLITUDES_DEG), 90 * DEG, intervals=50, cost=COST)


@pytest.fixture(scope="module")
def measures(sweep):
    return [profile_measures(r) for r in sweep.saccades]


@pytest.fixture(scope="module")
def fine():
    """The same saccades on 100 intervals, at the smallest, a middle and the largest amplitude."""
    return {a: solve_saccade(a * DEG, 90 * DEG, intervals=100, cost=COST) for a in REFINED_DEG}


def test_fixed_point_of_the_noise_weights_converges(sweep):
    for r in sweep.saccades:
        assert r.converged and r.cost_name == COST and r.status == "Solve_Succeeded"
        changes = [h["weight_change"] for h in r.fixed_point]
        assert len(changes) >= 2 and changes[-1] <= FIXED_POINT_TOL < changes[0]
        assert changes[-1] == min(changes)
        # the result's variance is that of its own weights, the fixed point's
        assert r.fixed_point[-1]["variance_rad2"] == pytest.approx(r.variance, rel=1e-12)
        assert r.fixed_point[-1]["duration_s"] == pytest.approx(r.duration_s, rel=1e-12)


@pytest.mark.parametrize("i", range(len(AMPLITUDES_DEG)), ids=[f"{a}deg" for a in AMPLITUDES_DEG])
def test_single_peak_and_deceleration_at_least_as_long(sweep, measures, i):
    r, m = sweep.saccades[i], measures[i]
    assert m.n_peaks == 1
    assert r.acceleration_fraction <= 0.5


_ARRIVAL = pytest.mark.xfail(
    strict=True, reason="measured 2.00: the eye stops with an agonist burst at the very end, in a layer that thins "
    "with the grid (steepest at 0.979, 0.990, 0.995, 0.9975 of the duration on 50, 100, 200, 400 intervals; jerk "
    "index 10.9, 21.8, 36.6, 61.5); on a uniform mesh, where this check passed unseen, 8.3, 10.8, 36.6, 75.4")


@pytest.mark.parametrize("amplitude", [pytest.param(a, marks=_ARRIVAL if a == 5 else (), id=f"{a}deg")
                                       for a in REFINED_DEG])
def test_no_kink_under_refinement(sweep, measures, fine, amplitude):
    """A jump in the acceleration would double the jerk index from 50 to 100 intervals."""
    coarse = measures[AMPLITUDES_DEG.index(amplitude)]
    assert profile_measures(fine[amplitude]).jerk_index < KINK_INDEX_GROWTH * coarse.jerk_index


def test_skew_from_above_042_to_below_036(sweep):
    """Van Opstal & Van Gisbergen 1987: small saccades nearly symmetric, large ones accelerate for about a third."""
    f = sweep.acceleration_fraction
    assert f[-1] <= ACCEL_FRACTION_LARGE_MAX
    assert f[0] >= ACCEL_FRACTION_SMALL_MIN


def test_skew_falls_monotonically_with_amplitude(sweep):
    """Van Opstal & Van Gisbergen 1987: the longer the saccade, the more skewed its velocity profile."""
    assert np.all(np.diff(sweep.acceleration_fraction) < 0)


def test_durations_within_ten_percent_of_the_human_main_sequence(sweep):
    np.testing.assert_allclose(sweep.duration_s, reference_duration(np.radians(AMPLITUDES_DEG)),
                               rtol=COST_DURATION_REL)


def test_peak_velocity_rises(sweep):
    assert np.all(np.diff(sweep.peak_velocity) > 0)


def test_peak_velocity_saturates(sweep):
    slope = np.diff(np.degrees(sweep.peak_velocity)) / np.diff(AMPLITUDES_DEG)
    assert np.all(np.diff(slope) < 0)


def test_pulse_of_one_and_a_half_times_the_holding_drive_early(sweep, measures):
    for r, m in zip(sweep.saccades, measures):
        assert m.pulse_ratio >= COST_PULSE_RATIO
        assert m.pulse_peak_fraction <= r.acceleration_fraction  # early: within the acceleration


def test_step_with_a_silent_antagonist_that_brakes(sweep, measures):
    for m in measures:
        assert (m.agonist, m.antagonist) == ("lateral", "medial")
        assert m.pulse_ratio > 1.0
        assert m.zigzag <= COST_ZIGZAG
        assert m.antagonist_pulse_ratio <= ANTAGONIST_SILENT
        assert m.braking_ratio > 1.0  # the antagonist brakes at the end


REFINED = [(a, n) for a in REFINED_DEG for n in ("duration_s", "peak_velocity", "variance")]


@pytest.mark.parametrize("amplitude, name", REFINED, ids=[f"{a}deg-{n}" for a, n in REFINED])
def test_refinement_changes_duration_peak_and_variance_little(sweep, fine, amplitude, name):
    coarse = sweep.saccades[AMPLITUDES_DEG.index(amplitude)]
    assert coarse.intervals == 50 and fine[amplitude].intervals == 100
    assert abs(getattr(coarse, name) / getattr(fine[amplitude], name) - 1) < COST_REFINEMENT_REL


def _variance(r, cost):
    problem = build_problem(intervals=r.intervals, substeps=r.substeps, mode=r.mode, cost=cost)
    X, U, T = problem.unpack(r.w)
    return endpoint_variance(problem.plant, X, U, T, r.substeps, NOISE_CONSTANT, FIXATION_S,
                             fractions=problem.step_fractions)[0]


def test_min_variance_plan_has_the_least_variance_and_min_jerk_is_min_jerk():
    """At one duration, under one noise model, no other cost's plan is more accurate; min-jerk's kinematics."""
    T = float(reference_duration(10 * DEG))
    plans = {c: solve_saccade(10 * DEG, 90 * DEG, duration=T, intervals=20, cost=c)
             for c in ("min-variance", "effort", "min-jerk")}
    V = {c: _variance(r, c) for c, r in plans.items()}
    assert V["min-variance"] == pytest.approx(plans["min-variance"].variance, rel=1e-12)
    assert V["min-variance"] < V["effort"] and V["min-variance"] < V["min-jerk"]
    jerk = plans["min-jerk"]
    assert jerk.peak_velocity == pytest.approx(1.875 * 10 * DEG / T, rel=MIN_JERK_PEAK_REL)
    assert 0.45 <= jerk.acceleration_fraction <= 0.5


@pytest.mark.parametrize("case", RECORDED["cases"], ids=lambda c: " ".join(c["argv"][1:6]))
def test_effort_is_unchanged(capsys, case):
    """The default cost gives main's answers (recorded before the cost library) within 1e-6."""
    assert main([*case["argv"], "--cost", "effort"] if "--duration" in case["argv"] else case["argv"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cost"] == "effort" and out["status"] == case["status"]
    for key in ("duration_s", "peak_velocity_deg_s", "acceleration_fraction", "rotation_vector_deg",
                "angular_velocity_deg_s", "forces_N", "drive"):
        np.testing.assert_allclose(out[key], case[key], rtol=EFFORT_UNCHANGED, atol=EFFORT_UNCHANGED, err_msg=key)
