"""Six-muscle saccades: the UPAT eye (``preset("upat")``) in the same OCP as the paper's four recti.

The OCP holds Listing's law at every interval's end for a plant other than the
paper's (``q_z = 0``, :meth:`eyecontrol.saccade.ocp.SaccadeProblem.bounds`); here
the returned trajectory is integrated again between its nodes with a finer
integrator, and its torsion measured there from the rotation matrices, apart
from the quaternion component the OCP constrains.
"""

import json
import math
import re

import numpy as np
import pytest

import eyecontrol as ec
from eyecontrol.binocular import Head
from eyecontrol.cli import main
from eyecontrol.errors import Infeasible, InvalidInput, NotConverged
from eyecontrol.geometry import (listing_from_gaze, listing_rotvec, matrix_to_rotvec, quat_to_matrix,
                                 rotvec_to_matrix, rotvec_to_quat)
from eyecontrol.inverse.pulley import pulley_equilibrium
from eyecontrol.inverse.torsion import torsion_rotvec
from eyecontrol.names import SIX_MUSCLES
from eyecontrol.plantfile import save_plant
from eyecontrol.saccade import depth_sequence, profile_measures, solve_binocular_saccade, solve_saccade
from eyecontrol.saccade.depth_sweep import DepthSweep
from eyecontrol.saccade.holding import REST_TONE_N, least_effort_state
from eyecontrol.saccade.ocp import DEFECT_TOL, N_MAX, _split_dynamics, build_problem
from eyecontrol.saccade.solve import DEFAULT_WEIGHTS, LANDING_TOL_RAD, continuity_defect, plant_time_weight

UPAT = ec.preset("upat")
DEG = math.pi / 180
AMPLITUDE, DIRECTION = 20 * DEG, 45 * DEG
INTERVALS = 50  # two lifted substeps per interval at the free duration's bound: torsion free at every other node
FINE = 8  # re-integration substeps per OCP step


@pytest.fixture(scope="module")
def saccade():
    return solve_saccade(AMPLITUDE, DIRECTION, params=UPAT, intervals=INTERVALS)


def torsion_of(q: np.ndarray) -> np.ndarray:
    """Torsion [rad] of orientations (n, 4) about their line of sight, relative to the Listing orientation that looks
    the same way: ``R = Rot(g, T) R_L``, from the rotation matrices."""
    R = quat_to_matrix(q / np.linalg.norm(q, axis=-1, keepdims=True))
    gaze = R[..., :, 2]
    RL = rotvec_to_matrix(listing_rotvec(*listing_from_gaze(gaze)))
    return np.sum(matrix_to_rotvec(R @ np.swapaxes(RL, -1, -2)) * gaze, axis=-1)


def fine_trajectory(r):
    """The result's states integrated again from every node with ``FINE`` classical RK4 substeps per OCP step:
    (S, FINE + 1, nx) states, the last of each step to compare with the next node."""
    problem = build_problem(UPAT, r.muscle, r.intervals, r.substeps, mode=r.mode)
    X, U, T = problem.unpack(r.w)
    rate, _ = _split_dynamics(problem.plant)
    S = problem.n_steps
    f = rate.map(S)
    h = (T * problem.step_fractions / FINE)[None, :]
    P = np.repeat(U, r.substeps, axis=0).T
    x = X[:-1].T
    out = [x.T]
    for _ in range(FINE):
        k1 = np.array(f(x, P))
        k2 = np.array(f(x + h / 2 * k1, P))
        k3 = np.array(f(x + h / 2 * k2, P))
        k4 = np.array(f(x + h * k3, P))
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x.T)
    return np.stack(out, axis=1), X, U


def test_listing_orientations_are_those_without_a_torsional_quaternion_component():
    # Rot(g, T) R_L(alpha, theta) has q_z = sin(T/2) cos(theta/2): zero exactly for T = 0 (theta < 180 deg)
    rng = np.random.default_rng(3)
    alpha, theta, T = rng.uniform(-np.pi, np.pi, 200), rng.uniform(0, 0.8, 200), rng.uniform(-0.3, 0.3, 200)
    q = rotvec_to_quat(torsion_rotvec(alpha, theta, T))
    q *= np.sign(q[:, :1])
    np.testing.assert_allclose(q[:, 3], np.sin(T / 2) * np.cos(theta / 2), atol=1e-14)
    np.testing.assert_allclose(torsion_of(q), T, atol=1e-12)
    assert np.max(np.abs(rotvec_to_quat(torsion_rotvec(alpha, theta, 0.0))[:, 3])) < 1e-15


def test_a_six_muscle_saccade_converges_and_lands(saccade):
    r = saccade
    assert r.status == "Solve_Succeeded" and r.converged
    assert r.muscles == SIX_MUSCLES
    # the independent checks: the continuity defect recomputed from w, the landing
    problem = build_problem(UPAT, r.muscle, r.intervals, r.substeps, mode=r.mode)
    assert r.residual == continuity_defect(problem, r.w) <= DEFECT_TOL
    assert r.final_error <= LANDING_TOL_RAD
    np.testing.assert_allclose(r.rotation_vector[-1], r.target_rotation_vector, atol=1e-8)
    assert np.max(np.abs(r.angular_velocity[-1])) < 1e-6
    n = len(r.t)
    for a in (r.forces, r.drive, r.active_state):
        assert a.shape == (n, 6)
    assert r.holding_forces_start.shape == r.holding_forces_target.shape == (6,)
    # the cost of time calibrated to the plant: on the human main sequence (65 ms at 20 deg)
    assert r.weights["time_weight"] == plant_time_weight(UPAT) != DEFAULT_WEIGHTS["time_weight"]
    assert 0.9 < r.duration_s / 0.065 < 1.1
    assert 300 * DEG < r.peak_velocity < 500 * DEG


def test_torsion_stays_on_listings_law_between_the_nodes(saccade):
    r = saccade
    assert r.substeps == 2  # so that half the nodes are not constrained: the rule must hold there too
    fine, X, _ = fine_trajectory(r)
    # the fine integration is the trajectory: each step's end meets the next node
    assert np.max(np.abs(fine[:, -1, :4] - X[1:, :4])) < 2e-5  # the OCP's own integration error, ~5e-6 per step
    torsion = torsion_of(fine[..., :4].reshape(-1, 4))
    assert np.degrees(np.max(np.abs(torsion))) <= 0.1
    assert np.degrees(np.max(np.abs(torsion))) < 1e-2  # observed 1.3e-4 deg
    assert np.degrees(np.max(np.abs(torsion_of(r.quaternion)))) < 1e-2
    # and the constrained nodes (every interval's end) hold it exactly
    assert np.max(np.abs(X[::r.substeps, 3])) < 1e-12


def test_drives_and_forces_are_non_negative(saccade):
    r = saccade
    fine, X, U = fine_trajectory(r)
    assert np.min(U) >= -1e-8  # the split controls (P+, P-)
    n = 6
    P = np.repeat(U, r.substeps, axis=0)
    unclipped = X[:-1, 7:7 + n] + P[:, :n] - P[:, n:]  # N = F + P+ - P- before the result's clip
    assert np.min(unclipped) >= -1e-7 and np.max(unclipped) <= N_MAX + 1e-7
    assert np.min(r.drive) >= 0 and np.min(r.forces) >= 0 and np.min(r.active_state) >= -1e-8
    # the tensions along the re-integrated path (the drive acts through F only)
    plant = build_problem(UPAT, r.muscle, r.intervals, r.substeps, mode=r.mode).plant
    states = fine.reshape(-1, X.shape[1])
    tension = np.array(plant.tension.map(len(states))(states.T, np.zeros((n, len(states))))).T
    assert np.min(tension) >= 0


def test_the_ends_rest_on_the_least_effort_drives_of_all_three_torque_rows(saccade):
    r = saccade
    plant = build_problem(UPAT, r.muscle, r.intervals, r.substeps, mode=r.mode).plant
    for u, F, f in ((r.start_rotation_vector, r.active_state[0], r.holding_forces_start),
                    (r.target_rotation_vector, r.active_state[-1], r.holding_forces_target)):
        f_ref, F_ref = least_effort_state(plant, u, floor=REST_TONE_N, rows="pulley")
        np.testing.assert_allclose(F, F_ref, atol=1e-12)
        np.testing.assert_allclose(f, f_ref, atol=1e-12)
        A, b = pulley_equilibrium(u[None], UPAT)
        assert np.max(np.abs(A[0] @ f - b[0])) < 1e-9  # torsion included: the three rows of eq. (5)
    m = profile_measures(r)
    assert m.agonist in SIX_MUSCLES and m.antagonist in SIX_MUSCLES and m.agonist != m.antagonist


def test_a_given_time_weight_is_used_as_given():
    # the paper plant's 0.24 lets this plant's optimum run past the free duration's bound: reported, not returned
    with pytest.raises(NotConverged, match="Duration_At_Bound") as info:
        solve_saccade(AMPLITUDE, DIRECTION, params=UPAT, intervals=INTERVALS, weights={"time_weight": 0.24})
    assert info.value.result.weights["time_weight"] == 0.24
    # the paper's own default is untouched
    r = solve_saccade(10 * DEG, 0.0, intervals=20, duration=0.043)
    assert r.weights == DEFAULT_WEIGHTS and r.muscles == ec.PlantParams().muscles


def test_cli_saccade_names_six_muscles(capsys):
    code = main(["saccade", "--preset", "upat", "--amplitude", "20", "--direction", "45", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["status"] == "Solve_Succeeded" and out["converged"] is True
    assert out["muscles"] == list(SIX_MUSCLES)
    assert all(len(row) == 6 for key in ("forces_N", "drive") for row in out[key])
    assert len(out["holding_forces_target_N"]) == 6
    assert out["final_error_deg"] < 0.01 and out["max_torsion_deg"] < 0.1


def test_cli_saccade_of_the_paper_keeps_its_short_names(capsys):
    code = main(["saccade", "--amplitude", "10", "--intervals", "20", "--duration", "0.043", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["muscles"] == ["lateral", "superior", "medial", "inferior"]
    assert len(out["forces_N"][0]) == 4


def test_cli_main_sequence_with_six_muscles(capsys):
    code = main(["main-sequence", "--preset", "upat", "--amplitudes", "10", "--intervals", "30", "--json",
                 "--no-progress"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    (row,) = out["rows"]
    assert row["status"] == "Solve_Succeeded" and 0.8 < row["duration_s"] / row["reference_duration_s"] < 1.2


@pytest.fixture(scope="module")
def binocular():
    # a depth saccade: 10 deg of version to the left, converging from 1 m to 0.5 m
    return solve_binocular_saccade([0, 0, 1], [0.09, 0, 0.49], Head.symmetric(UPAT), intervals=INTERVALS)


def test_a_binocular_six_muscle_saccade_holds_listings_law_in_both_eyes(binocular):
    r = binocular
    assert r.status == "Solve_Succeeded" and r.converged and r.rule == "listing" and r.pulleys == "fixed"
    for e in ("left", "right"):
        eye = r.eye(e)
        assert eye.plan.muscles == SIX_MUSCLES and eye.forces.shape[1] == 6
        assert eye.final_error <= LANDING_TOL_RAD
        assert np.degrees(eye.max_torsion_error) < 1e-2  # the rule's torsion (L1: none), well inside 0.1 deg
        assert np.min(eye.drive) >= 0
    summary = json.loads(json.dumps(r.summary()))  # JSON-ready
    assert summary["left"]["muscles"] == list(SIX_MUSCLES)
    assert r.peak_vergence_velocity > 0


def test_an_l2_depth_saccade_with_six_muscles_follows_the_rule_on_active_pulleys():
    r = solve_binocular_saccade([0, 0, 1], [0.09, 0.05, 0.30], Head.symmetric(UPAT), rule="l2",
                                intervals=INTERVALS)
    assert r.converged and r.pulleys == "active"
    for e in ("left", "right"):
        eye = r.eye(e)
        assert eye.final_error <= LANDING_TOL_RAD
        assert np.degrees(eye.max_torsion) > 0.1  # L2 torsion, not Listing's
        assert np.degrees(eye.max_torsion_error) < 1e-3  # observed 6e-5 deg


def test_binocular_and_depth_saccades_refuse_l2_on_fixed_pulleys_with_six_muscles(capsys):
    head = Head.symmetric(UPAT)
    match = r"under l2 on fixed pulleys are the paper's four recti's; the left eye has 6 muscles \(lateral_rectus"
    with pytest.raises(InvalidInput, match=match):
        solve_binocular_saccade([0, 0, 1], [0.1, 0.05, 0.5], head, rule="l2", pulleys="fixed")
    with pytest.raises(InvalidInput, match=match):
        depth_sequence([0, 0, 1], [[0.1, 0.05, 0.5]], head, rule="l2", pulleys="fixed")
    with pytest.raises(InvalidInput, match=match):
        DepthSweep((0.0, 0.0, 1.0), head, rule="l2", pulleys="fixed")
    with pytest.raises(InvalidInput, match="head must be a Head, got str"):
        DepthSweep((0.0, 0.0, 1.0), "head")
    code = main(["saccade", "--binocular", "--preset", "upat", "--rule", "l2", "--pulleys", "fixed", "--from", "0",
                 "0", "1", "--to", "0.1", "0.05", "0.5"])
    assert code == 2
    err = capsys.readouterr().err
    assert "plan on active pulleys (the default under l2) or under the listing rule" in err
    assert "Traceback" not in err


def test_cli_binocular_and_depth_saccades_with_six_muscles(capsys, tmp_path):
    code = main(["saccade", "--binocular", "--preset", "upat", "--from", "0", "0", "1", "--to", "0.09", "0", "0.49",
                 "--intervals", str(INTERVALS), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["converged"] is True
    assert out["left"]["muscles"] == list(SIX_MUSCLES) and len(out["right"]["forces_N"][0]) == 6
    csv = tmp_path / "depth.csv"
    code = main(["depth-sequence", "--preset", "upat", "--amplitudes", "10", "--vergence-changes", "5",
                 "--intervals", "30", "--csv", str(csv), "--no-progress", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and csv.exists()
    (row,) = out["rows"]
    assert row["status"] == "Solve_Succeeded"


def test_a_target_the_plant_cannot_hold_is_infeasible(tmp_path, capsys):
    weak = UPAT.replace(strength=(1.0, 1.0, 1.0, 1.0, 0.0, 0.0))  # no obliques: no torsional torque to hold with
    with pytest.raises(Infeasible, match="target, the Listing orientation .* cannot be held at rest") as info:
        solve_saccade(AMPLITUDE, DIRECTION, params=weak, intervals=20)
    assert info.value.status == "not holdable"
    path = tmp_path / "weak.toml"
    save_plant(weak, str(path))
    code = main(["saccade", "--plant", str(path), "--amplitude", "20", "--direction", "45", "--intervals", "20"])
    err = capsys.readouterr().err
    assert code == 3 and "cannot be held at rest" in err and "Traceback" not in err


def test_the_variance_costs_are_refused_for_six_muscles(capsys):
    for cost in ("min-variance", "min-variance+time"):
        with pytest.raises(InvalidInput, match=f"the {re.escape(cost)} cost is validated for the paper's four recti "
                           "only; this plant has 6 muscles"):
            solve_saccade(10 * DEG, 0.0, params=UPAT, intervals=20, cost=cost)
    assert main(["saccade", "--preset", "upat", "--amplitude", "10", "--cost", "min-variance"]) == 2
    err = capsys.readouterr().err
    assert "use the effort or the min-jerk cost" in err and "Traceback" not in err


def test_a_six_muscle_min_jerk_saccade_is_min_jerk_like():
    r = solve_saccade(10 * DEG, math.radians(90), params=UPAT, intervals=30, cost="min-jerk")
    assert r.converged and r.final_error <= LANDING_TOL_RAD
    assert 0.45 < r.peak_time_s / r.duration_s < 0.55  # the symmetric min-jerk profile peaks at half time
