"""The OpenSim bridge's analysis and forward simulation with any muscle set: the UPAT eye's six muscles.

OpenSim runs in the bridge's worker (see test_opensim_bridge.py for why there is no importorskip).
"""

import math

import numpy as np
import pytest

from eyecontrol import InvalidInput, preset, simulate
from eyecontrol.geometry import listing_rotvec, rotvec_to_matrix
from eyecontrol.inverse.pulley import pulley_forces
from eyecontrol.opensim.analysis import muscles_per_eye, path_kinematics
from eyecontrol.opensim.forward import simulate_model
from eyecontrol.opensim.model import model_spec
from eyecontrol.opensim.runtime import opensim_available
from eyecontrol.paths import path_state
from eyecontrol.geometry import pulley_points
from tolerances import OSIM_FORWARD_DEG, OSIM_PATH_M

pytestmark = pytest.mark.skipif(not opensim_available(), reason='needs OpenSim: pip install "eyecontrol[opensim]"')

UPAT = preset("upat")


def test_path_kinematics_counts_the_six_muscles_and_measures_the_plants_arms():
    spec = model_spec(UPAT)
    assert muscles_per_eye(spec) == 6 and muscles_per_eye(model_spec(preset("paper"))) == 4
    u = np.random.default_rng(11).uniform(-0.6, 0.6, (20, 3))
    kin = path_kinematics(spec, u)
    assert kin.length.shape == (20, 1, 6) and kin.moment_arm.shape == (20, 1, 6, 3) and len(kin.names) == 6
    state = path_state(rotvec_to_matrix(u), UPAT)
    assert 0.1 < np.mean(~state.wrapped) < 0.9  # both branches of the wrapping paths
    np.testing.assert_allclose(kin.moment_arm[:, 0], state.moment_arms, rtol=0, atol=OSIM_PATH_M)
    origin_to_pulley = np.linalg.norm(np.array(UPAT.origins) - pulley_points(UPAT), axis=1)
    np.testing.assert_allclose(kin.length[:, 0] - origin_to_pulley, state.lengths, rtol=0, atol=OSIM_PATH_M)


def test_six_muscle_forward_simulation_matches_eyecontrol_simulate():
    """The least-effort forces that hold (alpha, theta) = (30, 20) deg, from primary, for 1 s."""
    u = listing_rotvec(math.radians(30.0), math.radians(20.0))
    forces = pulley_forces(u, UPAT, solver="exact").forces
    ref = simulate(forces, duration=1.0, n_points=101, params=UPAT)
    sim = simulate_model(model_spec(UPAT), forces, 1.0, n_points=101, integrator="CPodes")
    np.testing.assert_allclose(np.degrees(sim.rotation_vector[:, 0]), np.degrees(ref.rotation_vector),
                               atol=OSIM_FORWARD_DEG)
    # and the forces hold the eye where they should (the orbit's time constant B / K is ~0.9 s: start there)
    held = simulate_model(model_spec(UPAT), forces, 0.5, n_points=3, initial_rotation_vector=u, integrator="CPodes")
    np.testing.assert_allclose(np.degrees(held.rotation_vector[-1, 0]), np.degrees(u), rtol=0, atol=OSIM_FORWARD_DEG)


def test_simulate_model_wants_one_control_per_muscle():
    spec = model_spec(UPAT)
    with pytest.raises(InvalidInput, match="controls must be 6 finite numbers, one per muscle"):
        simulate_model(spec, [0.1] * 4, 0.1)
    with pytest.raises(InvalidInput, match=r"initial_activation must be 6 numbers in \[0, 1\]"):
        simulate_model(model_spec(UPAT, actuator="degroote"), [0.1] * 6, 0.1, initial_activation=[0.1] * 4)
