"""The simulator: Figure 13, the Listing plane in flight, muscle drives, bad input."""

import numpy as np
import pytest

from eyecontrol import Infeasible, InvalidInput, NotConverged, PlantParams
from eyecontrol.geometry import listing_from_rotvec, rotvec_to_quat
from eyecontrol.plant import build_plant
from eyecontrol.simulate import simulate
from tolerances import ACTIVE_STATE_ATOL, FIG13_THETA_DEG, FIG13_TORSION_DEG, GEOMETRY_ATOL

FIG11_ALPHA30 = [0.7471, 0.6846, 0.7106, 0.7505]  # Figure 11, alpha = 30, theta = 20


def test_figure13_settles_at_the_static_equilibrium():
    res = simulate(FIG11_ALPHA30, duration=3.0)
    alpha, theta, torsion = listing_from_rotvec(res.final_rotation_vector)
    # the paper's 20 deg, moved to 20.011 by the four-decimal rounding of its forces (SEED-NOTES)
    assert abs(np.rad2deg(theta) - 20.01) < FIG13_THETA_DEG
    np.testing.assert_allclose(res.final_rotation_vector / theta, [0.866, 0.5, 0.0], atol=1e-3)
    assert np.rad2deg(res.max_torsion) < FIG13_TORSION_DEG
    assert np.linalg.norm(res.angular_velocity[-1]) < 1e-4  # rad/s: at rest
    # at rest the muscle torque balances the orbit, eq. (16)
    plant = build_plant(PlantParams.paper())
    x = np.concatenate([rotvec_to_quat(res.final_rotation_vector), np.zeros(3)])
    assert np.max(np.abs(np.array(plant.ode(x, FIG11_ALPHA30))[4:])) * PlantParams().J < 1e-9


def test_zero_forces_stay_at_primary():
    res = simulate([0, 0, 0, 0], duration=0.2)
    np.testing.assert_allclose(res.rotation_vector, 0.0, atol=GEOMETRY_ATOL)


def test_mirror_symmetry_of_the_response():
    """Swapping superior and inferior mirrors the trajectory across h1 = 0's vertical: u_x flips."""
    f = np.array([0.74, 0.70, 0.72, 0.76])
    a = simulate(f, duration=0.5, n_points=51)
    b = simulate(f[[0, 3, 2, 1]], duration=0.5, n_points=51)
    np.testing.assert_allclose(b.rotation_vector[:, 0], -a.rotation_vector[:, 0], atol=1e-9)
    np.testing.assert_allclose(b.rotation_vector[:, 1], a.rotation_vector[:, 1], atol=1e-9)


def test_batch_equals_single_cases():
    F = np.array([FIG11_ALPHA30, [0.7344, 0.6729, 0.7344, 0.7506]])
    both = simulate(F, duration=0.5, n_points=11)
    assert both.rotation_vector.shape == (2, 11, 3)
    for k in range(2):
        one = simulate(F[k], duration=0.5, n_points=11)
        np.testing.assert_allclose(both.rotation_vector[k], one.rotation_vector, atol=1e-12)


@pytest.mark.parametrize("muscle", ["linear", "hill"])
def test_drives_through_a_muscle_model_hold_the_orientation(muscle):
    """The holding drive of the tensions at an orientation keeps the eye there, at rest."""
    plant = build_plant(PlantParams.paper(), muscle)
    u = res0 = simulate(FIG11_ALPHA30, duration=3.0).final_rotation_vector
    N = np.array(plant.holding_drive(rotvec_to_quat(u), FIG11_ALPHA30)).ravel()
    res = simulate(drive=N, muscle=muscle, duration=0.5, initial_rotation_vector=res0, n_points=11)
    np.testing.assert_allclose(res.final_rotation_vector, u, atol=1e-9)
    np.testing.assert_allclose(res.forces[-1], FIG11_ALPHA30, atol=1e-8)
    assert np.rad2deg(res.max_torsion) < FIG13_TORSION_DEG


def test_active_state_follows_eq15():
    """Eq. (15): F rises with tau_act and falls with tau_deact, away from the blend of the switch."""
    p = PlantParams.paper()
    rise = simulate(drive=[1.0] * 4, muscle="linear", duration=0.010, initial_active_state=[0.0] * 4, n_points=11)
    np.testing.assert_allclose(rise.active_state[:, 0], 1.0 - np.exp(-rise.t / p.linear.tau_act), atol=ACTIVE_STATE_ATOL)
    fall = simulate(drive=[0.0] * 4, muscle="linear", duration=0.006, initial_active_state=[1.0] * 4, n_points=7)
    np.testing.assert_allclose(fall.active_state[:, 0], np.exp(-fall.t / p.linear.tau_deact), atol=ACTIVE_STATE_ATOL)


@pytest.mark.parametrize("forces,match", [
    ([1, 2, 3], r"must have shape \(\.\.\., 4\)"),
    ([1, 2, 3, 1e308], "must be at most 100 N"),
    ([1, 2, 3, np.nan], "must be finite"),
    ([1, 2, 3, np.inf], "must be finite"),
    ([1, 2, 3, -1], "must be non-negative"),
])
def test_bad_forces(forces, match):
    with pytest.raises(InvalidInput, match=match):
        simulate(forces)


@pytest.mark.parametrize("duration", [0.0, -1.0, np.nan, 61.0])
def test_bad_duration(duration):
    with pytest.raises(InvalidInput, match=r"duration = .* is outside the supported range \(0, 60\] s"):
        simulate(FIG11_ALPHA30, duration=duration)


def test_forces_beyond_the_geometry_are_reported():
    for forces in ([0.5, 0.5, 1.5, 0.5], [0.2, 0.2, 2.0, 0.2]):
        with pytest.raises((Infeasible, NotConverged), match="80 deg where the pulley geometry holds") as info:
            simulate(forces, duration=1.0)
        assert info.value.exit_code == 3
