"""The OpenSim bridge in OpenSim: the exported file, moment arms, path lengths, forward simulation, two eyes.

These tests run wherever ``opensim`` is installed (the ``test`` extra installs it).  They do not use
``pytest.importorskip("opensim")``: OpenSim cannot be imported into a process that has imported
casadi (eyecontrol.opensim.runtime), so importorskip would skip them here even with OpenSim
installed.  OpenSim runs in the bridge's worker process instead.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from eyecontrol import PlantParams, closed_form_forces, simulate, torque_directions
from eyecontrol.geometry import (insertion_points, listing_rotvec, matrix_to_rotvec, pulley_points, rotvec_to_matrix,
                                 rotvec_to_quat)
from eyecontrol.opensim.analysis import moment_arm_table, path_kinematics
from eyecontrol.opensim.export import check_model_file
from eyecontrol.opensim.forward import simulate_model
from eyecontrol.opensim.model import DEGROOTE_MAX_FORCE_N, INSERTION_LIFT, MIRROR, model_spec
from eyecontrol.opensim.orbit import gimbal_matrix, gimbal_rates
from eyecontrol.opensim.runtime import opensim_available, run_worker
from eyecontrol.plant import build_plant
from tolerances import OSIM_DEGROOTE_STEP_DEG, OSIM_FORWARD_DEG, OSIM_MIRROR_M, OSIM_ORBIT_TORQUE_REL, OSIM_PATH_M

pytestmark = pytest.mark.skipif(not opensim_available(), reason='needs OpenSim: pip install "eyecontrol[opensim]"')

PARAMS = PlantParams.paper()
ALPHA30, THETA20 = math.radians(30.0), math.radians(20.0)  # Figure 11's alpha = 30 deg column


def _random_listing(n: int, seed: int, theta_max_deg: float = 50.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return listing_rotvec(rng.uniform(0, 2 * np.pi, n), np.radians(theta_max_deg) * np.sqrt(rng.uniform(0, 1, n)))


def _export(tmp_path, *options):
    out = tmp_path / "eye.osim"
    proc = subprocess.run([sys.executable, "-m", "eyecontrol", "export-osim", "--output", str(out), "--json",
                           *options], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return out, json.loads(proc.stdout)


@pytest.mark.parametrize("options", [(), ("--actuator", "degroote"), ("--binocular",), ("--wrap", "exact")])
def test_exported_model_loads_and_initialises_without_warnings(tmp_path, options):
    path, payload = _export(tmp_path, *options)
    check = check_model_file(str(path))
    assert check.warnings == [], check.log
    n_eyes = 2 if "--binocular" in options else 1
    assert check.coordinates == payload["coordinates"] and len(check.coordinates) == 3 * n_eyes
    kinds = list(check.forces.values())
    assert kinds.count("ExpressionBasedBushingForce") == n_eyes
    assert kinds.count("ExpressionBasedPointToPointForce") == 9 * n_eyes
    actuator = "DeGrooteFregly2016Muscle" if "degroote" in options else "PathActuator"
    assert [name for name, kind in check.forces.items() if kind == actuator] == payload["recti"]
    assert kinds.count("ExpressionBasedPathForce") == (4 * n_eyes if "degroote" in options else 0)
    assert not any(p.name.endswith(".tmp") for p in tmp_path.iterdir())  # renamed into place


def test_orbit_torques_are_minus_K_u_minus_B_omega_in_opensim():
    """OpenSim's accelerations with slack recti: J omega' = -K u - B omega at random states."""
    rng = np.random.default_rng(7)
    q, qdot = rng.uniform(-0.7, 0.7, (6, 3)), rng.uniform(-10, 10, (6, 3))
    out = run_worker({"task": "accelerations", "spec": model_spec(PARAMS), "q": q.tolist(), "qdot": qdot.tolist(),
                      "controls": [0.0] * 4})
    qddot = np.array(out["qddot"])
    for qk, vk, ak in zip(q, qdot, qddot):
        W = gimbal_rates(qk)
        a, b = qk[0], qk[1]
        sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
        W_dot = np.array([[0, 0, cb * vk[1]],
                          [0, -sa * vk[0], -ca * cb * vk[0] + sa * sb * vk[1]],
                          [0, ca * vk[0], -sa * cb * vk[0] - ca * sb * vk[1]]])
        omega_dot = W @ ak + W_dot @ vk
        torque = -PARAMS.K * matrix_to_rotvec(gimbal_matrix(qk)) - PARAMS.B * (W @ vk)
        np.testing.assert_allclose(PARAMS.J * omega_dot, torque, atol=OSIM_ORBIT_TORQUE_REL * np.abs(torque).max())


@pytest.mark.parametrize("params", [PARAMS, PlantParams.text()], ids=["paper", "text"])
def test_moment_arms_are_the_plants_r_m_i_at_random_listing_orientations(params):
    u = _random_listing(40, seed=3)
    kin = path_kinematics(model_spec(params), u)
    np.testing.assert_allclose(kin.moment_arm[:, 0], params.radius * torque_directions(u, params), atol=OSIM_PATH_M)


def test_path_length_changes_are_the_plants_muscle_shortening():
    """l(u) - l(0) = -s(u), the great-circle wrap of eyecontrol.plant (not the straight chord of muscle_lengths)."""
    u = np.vstack([np.zeros(3), _random_listing(40, seed=4)])
    kin = path_kinematics(model_spec(PARAMS), u)
    shortening = build_plant(PARAMS).shortening.map(len(u))(rotvec_to_quat(u).T)
    np.testing.assert_allclose(kin.length[:, 0] - kin.length[0, 0], -np.array(shortening).T, atol=OSIM_PATH_M)


def test_exact_wrapping_moment_arms_follow_the_tangent_where_a_rectus_leaves_the_sphere():
    """With pulleys at 2 r a rectus unwraps beyond 60 deg from its pulley: |a| = |x x p| / |p - x| < r there."""
    u = np.vstack([listing_rotvec(ALPHA30, THETA20), _random_listing(30, seed=5)])
    kin = path_kinematics(model_spec(PARAMS, wrap="exact"), u)
    x = (1 + INSERTION_LIFT) * PARAMS.radius * np.einsum("nij,kj->nki", rotvec_to_matrix(u), insertion_points(PARAMS))
    p = pulley_points(PARAMS)
    # the path touches the sphere while the tangents from the pulley and from the (lifted) insertion do not cross
    tangent = math.acos(PARAMS.radius / np.linalg.norm(p[0])) + math.acos(1 / (1 + INSERTION_LIFT))
    angle = np.arccos(np.sum(x * p, -1) / np.linalg.norm(x, axis=-1) / np.linalg.norm(p, axis=-1))
    straight = np.linalg.norm(np.cross(x, p), axis=-1) / np.linalg.norm(p - x, axis=-1)
    expected = np.where(angle > tangent, PARAMS.radius, straight)
    np.testing.assert_allclose(np.linalg.norm(kin.moment_arm[:, 0], axis=-1), expected, atol=OSIM_PATH_M)
    # the direction stays eq. (5)'s m_i: only the length of the arm changes
    np.testing.assert_allclose(kin.moment_arm[:, 0] / np.linalg.norm(kin.moment_arm[:, 0], axis=-1, keepdims=True),
                               torque_directions(u, PARAMS), atol=1e-12)
    # at alpha = 30, theta = 20 the lateral and inferior recti have left the sphere
    assert list(angle[0] < tangent) == [True, False, False, True]


def test_moment_arm_table_reports_eq6s_departure_from_exact_wrapping():
    rows = moment_arm_table(PARAMS, thetas_deg=(5, 30), n_directions=8)
    np.testing.assert_allclose(rows[0].least_ratio, 1.0, atol=1e-12)  # within 10 deg nothing unwraps
    assert rows[0].unwrapped_fraction == 0.0
    assert np.all(rows[1].least_ratio < 0.95) and rows[1].unwrapped_fraction == 1.0


def test_forward_simulation_matches_eyecontrol_simulate_for_3_s():
    """Figure 11's alpha = 30 deg forces (closed form at alpha = 30, theta = 20): every sample within 1e-4 deg."""
    forces = closed_form_forces(ALPHA30, THETA20, PARAMS).forces
    ref = simulate(forces, duration=3.0, n_points=301, params=PARAMS)
    sim = simulate_model(model_spec(PARAMS), forces, 3.0, n_points=301, integrator="CPodes")
    np.testing.assert_allclose(np.degrees(sim.rotation_vector[:, 0]), np.degrees(ref.rotation_vector),
                               atol=OSIM_FORWARD_DEG)
    np.testing.assert_allclose(np.degrees(sim.angular_velocity[:, 0]), np.degrees(ref.angular_velocity),
                               atol=100 * OSIM_FORWARD_DEG)  # deg/s, where the response peaks at ~300 deg/s


def test_exact_wrapping_moves_the_equilibrium():
    """The variant eq. (6) does not describe: the shorter lateral and inferior arms leave the eye ~1.3 deg away."""
    forces = closed_form_forces(ALPHA30, THETA20, PARAMS).forces
    sim = simulate_model(model_spec(PARAMS, wrap="exact"), forces, 1.0, n_points=3, integrator="CPodes")
    gap = np.degrees(np.linalg.norm(sim.rotation_vector[-1, 0] - listing_rotvec(ALPHA30, THETA20)))
    assert 1.0 < gap < 1.5


def test_degroote_export_follows_the_linear_muscle_plant():
    """A drive step from primary to alpha = 30, theta = 20 deg: eq. (15) with the muscle's time constants."""
    forces = closed_form_forces(ALPHA30, THETA20, PARAMS).forces
    plant = build_plant(PARAMS, "linear")
    drives = np.array(plant.holding_drive(rotvec_to_quat(listing_rotvec(ALPHA30, THETA20)), forces)).ravel()
    start = closed_form_forces(0.0, 0.0, PARAMS).forces
    ref = simulate(drive=drives, duration=0.3, n_points=151, params=PARAMS, initial_active_state=start)
    sim = simulate_model(model_spec(PARAMS, actuator="degroote"), drives / DEGROOTE_MAX_FORCE_N, 0.3, n_points=151,
                         initial_activation=start / DEGROOTE_MAX_FORCE_N, integrator="CPodes")
    np.testing.assert_allclose(np.degrees(sim.rotation_vector[:, 0]), np.degrees(ref.rotation_vector),
                               atol=OSIM_DEGROOTE_STEP_DEG)
    # the active state itself: within 3 F / f_max of eq. (15)'s time constants
    np.testing.assert_allclose(sim.activation * DEGROOTE_MAX_FORCE_N, ref.active_state, atol=1e-3)


def test_binocular_export_mirrors_the_left_eye():
    spec = model_spec(PARAMS, binocular=True, ipd=0.064)
    points = run_worker({"task": "points", "spec": spec})["points"]
    left = {k[len("left_"):]: np.array(v) for k, v in points.items() if k.startswith("left_")}
    right = {k[len("right_"):]: np.array(v) for k, v in points.items() if k.startswith("right_")}
    assert set(left) == set(right) and len(left) == 16  # 4 recti x origin, pulley, via, insertion
    for name, x in left.items():
        # the centres are +-ipd/2 on h1, so S applied to the left eye's head-frame points gives the right eye's
        np.testing.assert_allclose(right[name], MIRROR @ x, atol=OSIM_MIRROR_M)
    # the left eye's lateral rectus sits at +h1, temporally
    lateral = 0.032 + (1 + INSERTION_LIFT) * PARAMS.radius * math.sin(PARAMS.beta)
    np.testing.assert_allclose(left["lateral_rectus_insertion"][0], lateral, atol=OSIM_MIRROR_M)


def test_binocular_moment_arms_are_mirror_images():
    """At mirrored orientations (u1, -u2, -u3) the right eye's moment arms are the left's mirrored the same way."""
    u_left = _random_listing(10, seed=6, theta_max_deg=30.0)
    flip = np.array([1.0, -1.0, -1.0])
    kin = path_kinematics(model_spec(PARAMS, binocular=True), np.stack([u_left, u_left * flip], axis=1))
    np.testing.assert_allclose(kin.moment_arm[:, 1], kin.moment_arm[:, 0] * flip, atol=OSIM_PATH_M)
