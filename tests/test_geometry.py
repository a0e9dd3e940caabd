"""Geometry identities: rotations, the half-angle rule, eq. (5) against eq. (7)."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import geometry as g
from eyecontrol.params import PlantParams
from tolerances import DEG, GEOMETRY_ATOL

P = PlantParams.paper()
G = g.casadi_geometry(P)

alphas = st.floats(-np.pi, np.pi)
thetas = st.floats(0.0, 50 * DEG)
rotvecs = st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3).map(np.array)
fast = settings(max_examples=60, deadline=None)


def test_insertions_and_mirror_pulleys():
    c = g.insertion_points(P)
    np.testing.assert_allclose(np.linalg.norm(c, axis=1), 1.0, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(c[0], [np.sin(P.beta), 0, np.cos(P.beta)], atol=GEOMETRY_ATOL)
    p = g.pulley_points(P)
    np.testing.assert_allclose(p, c * [1, 1, -1] * 2 * P.radius, atol=GEOMETRY_ATOL)


def test_sign_convention():
    # +theta about +h1 turns the gaze to -h2; about +h2 turns it to +h1.
    np.testing.assert_allclose(g.gaze_direction(0.0, 0.3), [0, -np.sin(0.3), np.cos(0.3)], atol=GEOMETRY_ATOL)
    R = g.rotvec_to_matrix(np.array([0.0, 0.3, 0.0]))
    np.testing.assert_allclose(R @ g.H3, [np.sin(0.3), 0, np.cos(0.3)], atol=GEOMETRY_ATOL)


@fast
@given(rotvecs)
def test_rotation_round_trips(u):
    q = g.rotvec_to_quat(u)
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(g.quat_to_rotvec(q), u, atol=GEOMETRY_ATOL)
    R = g.rotvec_to_matrix(u)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(g.quat_to_matrix(q), R, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(g.matrix_to_rotvec(R), u, atol=1e-10)  # acos-free Shepperd, ~1e-15 typical
    np.testing.assert_allclose(g.matrix_to_quat(R), q, atol=1e-10)


@fast
@given(rotvecs, rotvecs)
def test_quaternion_product_composes_rotations(u1, u2):
    q = g.quat_multiply(g.rotvec_to_quat(u1), g.rotvec_to_quat(u2))
    np.testing.assert_allclose(g.quat_to_matrix(q), g.rotvec_to_matrix(u1) @ g.rotvec_to_matrix(u2),
                               atol=GEOMETRY_ATOL)


def test_small_angles_are_exact():
    for t in [0.0, 1e-12, 1e-8, 1e-7, 2e-7]:
        u = np.array([t, -t / 2, t / 3])
        np.testing.assert_allclose(g.quat_to_rotvec(g.rotvec_to_quat(u)), u, atol=1e-22)
        np.testing.assert_allclose(np.array(G.quat_to_rotvec(G.rotvec_to_quat(u))).ravel(), u, atol=1e-22)


@fast
@given(alphas, thetas)
def test_listing_and_gaze_round_trip(alpha, theta):
    a, t = g.listing_from_gaze(g.gaze_direction(alpha, theta))
    np.testing.assert_allclose(t, theta, atol=1e-7)  # arccos near 0 loses half the digits
    if theta > 1e-3:
        np.testing.assert_allclose(np.cos(a - alpha), 1.0, atol=1e-9)
    a2, t2, torsion = g.listing_from_rotvec(g.listing_rotvec(alpha, theta))
    assert torsion == 0.0
    np.testing.assert_allclose(t2, theta, atol=GEOMETRY_ATOL)


@fast
@given(alphas, thetas)
def test_half_angle_rule(alpha, theta):
    """n_omega makes theta/2 with h3 (eq. 1), and R^T n_omega is the plus-sign form (eq. 20, corrected)."""
    n = g.n_omega(alpha, theta)
    np.testing.assert_allclose(n @ g.H3, np.cos(theta / 2), atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(n @ g.listing_axis(alpha), 0.0, atol=GEOMETRY_ATOL)
    R = g.rotvec_to_matrix(g.listing_rotvec(alpha, theta))
    np.testing.assert_allclose(R.T @ n, g.n_omega_R(alpha, theta), atol=GEOMETRY_ATOL)
    # Listing motions (omega along any rotation of v by the half-angle plane) satisfy eq. (2):
    # the angular velocity of a Listing trajectory u(t) = theta(t) v(t) is orthogonal to n_omega.
    dt = 1e-6
    R2 = g.rotvec_to_matrix(g.listing_rotvec(alpha + 0.3 * dt, theta + dt))
    W = (R2 - R) / dt @ R.T
    omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
    assert abs(g.half_angle_residual(n, omega)) < 1e-5 * np.linalg.norm(omega) + 1e-12


@fast
@given(alphas, thetas)
def test_eq5_equals_eq7_and_lies_in_half_angle_plane(alpha, theta):
    m5 = g.torque_directions(g.listing_rotvec(alpha, theta), P)
    m7 = g.torque_directions_half_angle(alpha, theta, P)
    np.testing.assert_allclose(m5, m7, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(m5 @ g.n_omega(alpha, theta), 0.0, atol=GEOMETRY_ATOL)


@pytest.mark.parametrize("shift", [(0.0, 0.0, 2e-3), (1e-3, 0.0, 0.0), (0.0, -1e-3, 1e-3)])
def test_displaced_pulleys_break_orthogonality(shift):
    moved = PlantParams(pulley_shift=shift)
    alpha, theta = np.deg2rad(30.0), np.deg2rad(20.0)
    dots = g.torque_directions(g.listing_rotvec(alpha, theta), moved) @ g.n_omega(alpha, theta)
    assert np.max(np.abs(dots)) > 1e-3  # against ~1e-17 with mirror pulleys


def test_displacement_effect_grows():
    alpha, theta = np.deg2rad(30.0), np.deg2rad(20.0)
    sizes = [0.25e-3, 0.5e-3, 1e-3, 2e-3]
    worst = [np.max(np.abs(g.torque_directions(g.listing_rotvec(alpha, theta), PlantParams(pulley_shift=(0, 0, s)))
                           @ g.n_omega(alpha, theta))) for s in sizes]
    assert np.all(np.diff(worst) > 0)


@fast
@given(rotvecs)
def test_casadi_path_agrees_with_numpy(u):
    q = g.rotvec_to_quat(u)
    np.testing.assert_allclose(np.array(G.rotvec_to_quat(u)).ravel(), q, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(np.array(G.rotvec_to_matrix(u)), g.rotvec_to_matrix(u), atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(np.array(G.quat_to_rotvec(q)).ravel(), u, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(np.array(G.torque_directions(q)).T, g.torque_directions(u, P), atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(np.array(G.muscle_lengths(q)).ravel(), g.muscle_lengths(u, P), atol=GEOMETRY_ATOL)


def test_casadi_batched_map_and_symbols():
    rng = np.random.default_rng(1)
    a, t = rng.uniform(-np.pi, np.pi, 50), rng.uniform(0, 50 * DEG, 50)
    m7 = np.array(G.torque_directions_half_angle.map(50)(a, t)).reshape(3, 50, 4).transpose(1, 2, 0)
    np.testing.assert_allclose(m7, g.torque_directions_half_angle(a, t, P), atol=GEOMETRY_ATOL)
    n = np.array(G.n_omega.map(50)(a, t)).T
    np.testing.assert_allclose(n, g.n_omega(a, t), atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(np.array(G.n_omega_R.map(50)(a, t)).T, g.n_omega_R(a, t), atol=GEOMETRY_ATOL)
    # symbolic use: derivative of the elastic rotation vector at primary is the identity
    u = ca.SX.sym("u", 3)
    J = ca.Function("J", [u], [ca.jacobian(G.quat_to_rotvec(G.rotvec_to_quat(u)), u)])
    np.testing.assert_allclose(np.array(J([0, 0, 0])), np.eye(3), atol=GEOMETRY_ATOL)


def test_batched_numpy_shapes():
    u = np.zeros((2, 5, 3))
    assert g.rotvec_to_matrix(u).shape == (2, 5, 3, 3)
    assert g.torque_directions(u, P).shape == (2, 5, 4, 3)
    assert g.muscle_lengths(u, P).shape == (2, 5, 4)


@fast
@given(alphas, thetas)
def test_n_omega_R_has_one_definition_in_every_form(alpha, theta):
    """n_omega^R = R^T n_omega (eq. 20 with the plus sign): numpy, CasADi and the quaternion form agree."""
    v = np.array([np.cos(alpha), np.sin(alpha), 0.0])
    n_eq1 = g.H3 * np.cos(theta / 2) - np.cross(g.H3, v) * np.sin(theta / 2)  # eq. (1), written out here
    expected = g.rotvec_to_matrix(theta * v).T @ n_eq1
    np.testing.assert_allclose(g.n_omega_R(alpha, theta), expected, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(np.array(G.n_omega_R(alpha, theta)).ravel(), expected, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(g.n_omega_R_from_rotvec(theta * v), expected, atol=GEOMETRY_ATOL)
    q = ca.SX.sym("q", 4)
    kernel = ca.Function("kernel", [q], [ca.vertcat(*g.n_omega_R_parts(q[1], q[2], q[0]))])
    np.testing.assert_allclose(np.array(kernel(g.rotvec_to_quat(theta * v))).ravel(), expected, atol=GEOMETRY_ATOL)
    # the sign the paper prints wrong: turning about +h1 tilts the normal towards +h2
    np.testing.assert_allclose(g.n_omega_R(0.0, theta), [0.0, np.sin(theta / 2), np.cos(theta / 2)],
                               atol=GEOMETRY_ATOL)
