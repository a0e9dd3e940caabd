"""Optimal saccades (issue 5): the OCP's solutions checked against the model's invariants."""

import math

import numpy as np
import pytest

from eyecontrol import Infeasible, InvalidInput, NotConverged
from eyecontrol.saccade import build_problem, saccade_endpoints, solve_saccade
from eyecontrol.saccade.result import peak_of
from eyecontrol.simulate import simulate
from tolerances import (
    SACCADE_HOLDING_N,
    SACCADE_LANDING_DEG,
    SACCADE_PEAK_VELOCITY_20_DEG_S,
    SACCADE_REFINEMENT_REL,
    SACCADE_TORSION_DEG,
)

DEG = math.pi / 180
HUMAN_20 = 0.065  # 2.2 A + 21 ms at A = 20 deg


@pytest.fixture(scope="module")
def horizontal():
    """20 deg towards the lateral rectus (rotation about h2) at the human duration."""
    return solve_saccade(20 * DEG, 90 * DEG, duration=HUMAN_20, intervals=100)


@pytest.fixture(scope="module")
def oblique():
    return solve_saccade(20 * DEG, 45 * DEG, duration=HUMAN_20, intervals=100)


def test_lands_on_target_and_stays(horizontal):
    r = horizontal
    assert r.converged and r.status == "Solve_Succeeded"
    assert math.degrees(r.final_error) < SACCADE_LANDING_DEG
    np.testing.assert_allclose(r.rotation_vector[-1], r.target_rotation_vector, atol=SACCADE_LANDING_DEG * DEG)
    np.testing.assert_allclose(r.angular_velocity[-1], 0.0, atol=1e-9)
    # tensions at the end equal the static holding forces: after the saccade the eye stays
    np.testing.assert_allclose(r.forces[-1], r.holding_forces_target, atol=SACCADE_HOLDING_N)
    after = simulate(drives=r.drive[-1], duration=0.3, initial_rotation_vector=r.rotation_vector[-1],
                     initial_active_state=r.active_state[-1], n_points=31)
    np.testing.assert_allclose(after.final_rotation_vector, r.target_rotation_vector,
                               atol=SACCADE_LANDING_DEG * DEG)


def test_listing_law_in_flight(horizontal, oblique):
    for r in (horizontal, oblique):
        assert math.degrees(r.max_torsion) < SACCADE_TORSION_DEG


def test_peak_velocity_physiological(horizontal):
    lo, hi = SACCADE_PEAK_VELOCITY_20_DEG_S
    assert lo <= math.degrees(horizontal.peak_velocity) <= hi
    # skewed profile: the acceleration phase is the shorter one
    assert horizontal.acceleration_fraction < 0.5


def test_pulse_step_innervation(horizontal):
    r = horizontal
    lateral, medial = r.drive[:-1, 0], r.drive[:-1, 2]
    # a burst of the agonist's drive above the level that holds the target ...
    assert lateral.max() >= 1.3 * r.drive[-1, 0]
    # ... with the antagonist silenced during the movement
    mid = slice(len(medial) // 10, len(medial) // 2)
    assert np.all(medial[mid] < 0.05 * r.drive[-1, 2])
    assert np.all(r.drive >= 0) and np.all(r.drive <= 5.0)


def test_oblique_directions_keep_torsion_small():
    r = solve_saccade(15 * DEG, 150 * DEG, duration=0.054, intervals=50)
    assert math.degrees(r.max_torsion) < SACCADE_TORSION_DEG
    assert math.degrees(r.final_error) < SACCADE_LANDING_DEG


def test_refinement_changes_peak_velocity_little(oblique):
    fine = solve_saccade(20 * DEG, 45 * DEG, duration=HUMAN_20, intervals=200)
    rel = abs(fine.peak_velocity - oblique.peak_velocity) / fine.peak_velocity
    assert rel < SACCADE_REFINEMENT_REL
    assert abs(fine.acceleration_fraction - oblique.acceleration_fraction) < 0.01


def test_problem_is_built_once():
    a = build_problem(intervals=50)
    b = build_problem(None, "linear", 50)
    assert a is b
    assert a.nw == 11 * (a.n_steps + 1) + 4 * 50 + 50


def test_endpoints_from_an_eccentric_start():
    u0, u1 = saccade_endpoints(10 * DEG, 90 * DEG, from_alpha=0.0, from_theta=15 * DEG)
    np.testing.assert_allclose(u0, [15 * DEG, 0, 0], atol=1e-15)
    from eyecontrol.geometry import quat_multiply, rotvec_to_quat

    q0, q1 = rotvec_to_quat(u0), rotvec_to_quat(u1)
    d = quat_multiply(q1, q0 * [1, -1, -1, -1])
    assert 2 * math.atan2(np.linalg.norm(d[1:]), abs(d[0])) == pytest.approx(10 * DEG, abs=1e-12)
    assert u1[2] == 0.0  # the target is a Listing orientation
    np.testing.assert_allclose(saccade_endpoints(12 * DEG, 30 * DEG)[1],
                               12 * DEG * np.array([math.cos(30 * DEG), math.sin(30 * DEG), 0]), atol=1e-15)


def test_peak_of_refines_a_parabola():
    t = np.linspace(0, 1, 11)
    y = 1 - (t - 0.437) ** 2
    tp, yp = peak_of(t, y)
    assert tp == pytest.approx(0.437, abs=1e-12) and yp == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("amplitude, match", [
    (0.0, "amplitude must be in"), (-5 * DEG, "amplitude must be in"), (45 * DEG, "amplitude must be in"),
    (float("nan"), "amplitude must be finite"),
])
def test_bad_amplitude(amplitude, match):
    with pytest.raises(InvalidInput, match=match):
        solve_saccade(amplitude, 0.0)


def test_bad_intervals_and_duration():
    with pytest.raises(InvalidInput, match="at least 5"):
        solve_saccade(10 * DEG, 0.0, intervals=4)
    with pytest.raises(InvalidInput, match="duration must be in"):
        solve_saccade(10 * DEG, 0.0, duration=1.0)
    with pytest.raises(InvalidInput, match="direction must be finite"):
        solve_saccade(10 * DEG, float("inf"))


def test_too_short_duration_is_not_solved():
    with pytest.raises((Infeasible, NotConverged)) as info:
        solve_saccade(30 * DEG, 0.0, duration=0.006, intervals=10)
    assert info.value.status and info.value.status != "Solve_Succeeded"
    assert info.value.result is not None and not info.value.result.converged
