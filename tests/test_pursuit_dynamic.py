"""The dynamic inverse problem of one eye: the acceptance numbers, the exact rates and drives, bad paths."""

import math

import numpy as np
import pytest
from qpsolvers import solve_qp

from eyecontrol import Infeasible, InvalidInput
from eyecontrol.geometry import torque_directions
from eyecontrol.muscles import activation_rate
from eyecontrol.plant import build_plant
from eyecontrol.pursuit import (DRIVE_MAX_N, bandwidth, circle_path, drive_for_rate, dynamic_inverse, hold_path,
                                listing_kinematics, pursue, ramp_path, sine_path)
from eyecontrol.saccade import REST_TONE_N, holding_state
from eyecontrol.saccade.holding import least_effort_state
from tolerances import (PURSUIT_HOLDING_N, PURSUIT_OUT_OF_PLANE_NM, PURSUIT_PLANE_ANGLE_RAD, PURSUIT_RATE_FD_N_S,
                        PURSUIT_RATE_N_S, PURSUIT_TORQUE_NM, PURSUIT_TORSION_DEG, PURSUIT_TRACKING_DEG, QP_FORCE_ATOL)

DEG = math.pi / 180


@pytest.fixture(scope="module")
def sine():
    """The acceptance sinusoid: 10 deg horizontal at 0.5 Hz for 4 s, at 1 kHz, verified."""
    return pursue(sine_path(10 * DEG, 0.5, direction=90 * DEG, duration=4.0))


def test_horizontal_sinusoid_is_tracked_within_the_bounds(sine):
    assert sine.status == "tracked" and sine.converged and sine.feasible
    assert sine.t.size == 4001
    assert 0.0 <= sine.min_drive and sine.max_drive <= DRIVE_MAX_N
    assert np.max(np.degrees(sine.tracking.error)) <= PURSUIT_TRACKING_DEG
    assert np.degrees(sine.tracking.max_torsion) < PURSUIT_TORSION_DEG
    assert np.max(sine.out_of_plane_torque) < PURSUIT_OUT_OF_PLANE_NM
    assert np.max(sine.torque_residual) < PURSUIT_TORQUE_NM
    # the drives vary over the cycle: a pursuit, not a hold; antagonists rest at the floor
    assert np.ptp(sine.drive[:, 0]) > 0.1 and np.min(sine.active_state) >= REST_TONE_N - 1e-12


def test_the_drives_are_eq15_inverted_not_the_sharp_law(sine):
    mp = sine.params.linear
    F, N, rate = sine.active_state, sine.drive, sine.active_state_rate
    back = np.asarray(activation_rate(N, F, mp.tau_act, mp.tau_deact))
    np.testing.assert_allclose(back, rate, atol=PURSUIT_RATE_N_S)
    sharp = F + np.where(rate > 0, mp.tau_act, mp.tau_deact) * rate
    assert np.max(np.abs(sharp - N)) > 1e-3  # inside the 50 mN blend the sharp law misses by mN


def test_active_state_rate_is_the_exact_derivative_of_the_optimum():
    """Central differences of the optimum, the path evaluated exactly at t +- h, away from its face changes."""
    path = sine_path(10 * DEG, 0.5, duration=4.0)
    t = np.linspace(0.2, 0.8, 31)
    h = 1e-5

    def optimum(s):
        return dynamic_inverse(listing_kinematics(s, path.jet(s)))

    mid, plus, minus = optimum(t), optimum(t + h), optimum(t - h)
    same = np.all((plus.face == mid.face) & (minus.face == mid.face), axis=-1)
    assert np.sum(same) > 20
    fd = (plus.active_state - minus.active_state) / (2 * h)
    np.testing.assert_allclose(mid.active_state_rate[same], fd[same], atol=PURSUIT_RATE_FD_N_S)
    assert np.max(np.abs(mid.active_state_rate)) > 0.1


def test_constant_target_gets_the_saccade_holding_drives():
    u = np.radians([8.0, -12.0, 0.0])
    res = pursue(hold_path(u, duration=0.2), verify=False)
    f_hold, N_hold = holding_state(build_plant(res.params, "linear"), u)
    np.testing.assert_allclose(res.drive, np.broadcast_to(N_hold, res.drive.shape), atol=PURSUIT_HOLDING_N)
    np.testing.assert_allclose(res.forces, np.broadcast_to(f_hold, res.forces.shape), atol=PURSUIT_HOLDING_N)


def test_step_ramp_tracks_the_target_after_the_transient():
    path = ramp_path(20 * DEG, direction=90 * DEG, duration=1.0)
    res = pursue(path)
    assert res.status == "tracked"
    assert np.degrees(res.tracking.max_target_error_settled) <= PURSUIT_TRACKING_DEG
    assert np.degrees(res.tracking.max_error) <= PURSUIT_TRACKING_DEG
    # before the eye lands, the stepped target is ahead of it: the error is the step's, not round-off
    assert np.degrees(np.max(res.tracking.target_error)) > 1.0


def test_circle_is_tracked_with_the_velocity_in_the_half_angle_plane():
    res = pursue(circle_path(10 * DEG, 0.5, duration=4.0))
    assert np.degrees(res.tracking.max_error) <= PURSUIT_TRACKING_DEG
    assert np.max(res.velocity_plane_angle) < PURSUIT_PLANE_ANGLE_RAD
    assert np.degrees(res.tracking.max_torsion) < PURSUIT_TORSION_DEG
    np.testing.assert_allclose(np.linalg.norm(res.rotation_vector, axis=-1), 10 * DEG, atol=1e-14)


def test_hill_muscle_pursuit_is_tracked():
    res = pursue(sine_path(10 * DEG, 1.0, duration=1.0), muscle="hill")
    assert res.status == "tracked" and np.degrees(res.tracking.max_error) <= PURSUIT_TRACKING_DEG


def test_hill_muscle_is_not_invertible_beyond_its_shortening_speed():
    path = sine_path(40 * DEG, 10.0, duration=0.1)  # peak speed 44 rad/s: a rectus shortens at > 0.4 m/s
    t = path.grid(2000)
    with pytest.raises(Infeasible, match=r"rectus shortens faster than the Hill muscle's maximum speed"):
        dynamic_inverse(listing_kinematics(t, path.jet(t)), muscle="hill")


def test_least_effort_state_with_tone_and_bounds_is_the_qp_optimum():
    """The per-instant problem with tone, fmin and fmax against quadprog, in active states."""
    plant = build_plant(None, "linear")
    path = sine_path(10 * DEG, 2.0, direction=60 * DEG, duration=0.5)
    t = np.linspace(0.0, 0.5, 7)
    kin = listing_kinematics(t, path.jet(t))
    tone, fmin, fmax = 0.1, 0.065, 0.22
    f, F = least_effort_state(plant, kin.rotation_vector, kin.angular_velocity, kin.torque, REST_TONE_N,
                              tone=tone, fmin=fmin, fmax=fmax)
    assert np.all(f >= fmin - 1e-12) and np.all(f <= fmax + 1e-12)
    assert np.any(np.isclose(f, fmax, atol=1e-12)) and np.any(np.isclose(f, fmin, atol=1e-12))  # both bind
    x0 = np.concatenate([kin.quaternion, kin.angular_velocity], axis=1)
    for k in range(t.size):
        c = np.asarray(plant.tension(np.r_[x0[k], np.zeros(4)], np.zeros(4))).ravel()
        a = np.asarray(plant.tension(np.r_[x0[k], np.ones(4)], np.zeros(4))).ravel() - c
        M = plant.params.radius * torque_directions(kin.rotation_vector[k], plant.params).T  # 3 x 4
        # two in-plane rows suffice; take those of the QR basis of M's columns
        Q, _ = np.linalg.qr(M)
        A, b = Q[:, :2].T @ M * a, Q[:, :2].T @ (kin.torque[k] - M @ c)
        lo, hi = np.maximum((fmin - c) / a, REST_TONE_N), (fmax - c) / a
        ref = solve_qp(np.eye(4), -tone * np.ones(4), A=A, b=b, lb=lo, ub=hi, solver="quadprog")
        np.testing.assert_allclose(F[k], ref, atol=QP_FORCE_ATOL)


def test_fmax_too_low_names_the_time_and_muscle():
    with pytest.raises(Infeasible, match=r"at t = [0-9.]+ s the eye's (lateral|medial) rectus needs a tension of "
                                         r"[0-9.]+ N, above fmax = 0.1 N"):
        pursue(sine_path(10 * DEG, 0.5, duration=1.0), fmax=0.1, verify=False)


def test_activation_inverse_round_trips_any_rate():
    rng = np.random.default_rng(1)
    F = rng.uniform(0.0, 1.0, (200, 4))
    rate = rng.normal(0.0, 20.0, (200, 4))
    N = drive_for_rate(F, rate, 9e-3, 5.4e-3)
    np.testing.assert_allclose(np.asarray(activation_rate(N, F, 9e-3, 5.4e-3)), rate, atol=PURSUIT_RATE_N_S)
    with pytest.raises(InvalidInput, match="not monotone in the drive"):
        drive_for_rate(F, rate, 50e-3, 5e-3)


def test_bandwidth_peak_drive_rises_and_the_limit_breaks_the_bounds():
    res = bandwidth(10 * DEG, [0.25, 0.5, 1.0, 2.0, 4.0])
    assert np.all(np.diff(res.peak_drive) > 0)
    assert list(res.feasible) == [True, True, True, True, False]
    f_max = res.max_frequency
    assert 2.0 < f_max < 4.0 and res.residual <= 1e-3
    with pytest.raises(Infeasible, match=r"at t = [0-9.]+ s the eye's (lateral|medial) rectus needs a drive of "
                                         r"-[0-9.e-]+ N, below 0 N") as info:
        pursue(sine_path(10 * DEG, 1.05 * f_max, duration=1.0), rate=4000, verify=False)
    assert info.value.exit_code == 3 and info.value.status == "saturated"
    assert not info.value.result.feasible
    ok = pursue(sine_path(10 * DEG, 0.98 * f_max, duration=1.0), rate=4000, verify=False)
    assert ok.min_drive >= 0.0


def test_allowed_saturation_clips_and_reports():
    res = pursue(sine_path(10 * DEG, 5.0, duration=0.4), rate=4000, allow_saturation=True)
    assert not res.feasible and res.status == "saturated" and not res.converged
    assert res.min_drive < 0.0 and np.min(res.drive) == 0.0
    assert res.violation.startswith("at t = ")


def test_path_beyond_the_range_names_the_time():
    # the eye turns 100 (t - 0.05) deg after the transient: past 50 deg at t = 0.55 s, the 0.56 s sample at 100 Hz
    with pytest.raises(InvalidInput, match=r"at t = 0.56 s the eye would have to turn 51 deg, beyond its "
                                           r"supported range of 50 deg"):
        pursue(ramp_path(100 * DEG, duration=0.7, onset=0.0, transient=0.1), rate=100)


def test_too_low_a_rate_is_refused():
    with pytest.raises(InvalidInput, match=r"a rate of 20 Hz is too low for this path.*use at least \d+ Hz"):
        pursue(sine_path(10 * DEG, 0.5, duration=2.0), rate=20)
