"""The OpenSim bridge's numbers, checked without OpenSim: gimbal angles, the orbit's expressions, the layout."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import InvalidInput, PlantParams
from eyecontrol.geometry import insertion_points, matrix_to_rotvec, pulley_points, rotvec_to_matrix
from eyecontrol.opensim.model import (INSERTION_LIFT, MIRROR, VIA_POINT_RADII, eye_layout, model_spec)
from eyecontrol.opensim.orbit import (damper_layout, elastic_moment_expressions, gimbal_angles, gimbal_matrix,
                                      gimbal_rates)
from tolerances import GEOMETRY_ATOL, OSIM_MIRROR_M, OSIM_ORBIT_TORQUE_REL

ANGLE = st.floats(-1.2, 1.2)
LEPTON_NAMES = {"sin": math.sin, "cos": math.cos, "atan": math.atan, "sqrt": math.sqrt}


def _evaluate(expressions, q):
    """The bushing's expressions, read by Python: the same syntax as OpenSim's Lepton for these operations."""
    names = dict(LEPTON_NAMES, theta_x=q[0], theta_y=q[1], theta_z=q[2])
    return np.array([eval(e, {"__builtins__": {}}, names) for e in expressions])  # noqa: S307 - our own strings


@settings(max_examples=200, deadline=None)
@given(ANGLE, ANGLE, ANGLE)
def test_gimbal_angles_invert_the_gimbal_matrix(a, b, c):
    q = np.array([a, b, c])
    np.testing.assert_allclose(gimbal_angles(gimbal_matrix(q)), q, atol=GEOMETRY_ATOL)


@settings(max_examples=50, deadline=None)
@given(ANGLE, ANGLE, ANGLE, st.integers(0, 2))
def test_gimbal_rates_map_angle_rates_to_angular_velocity(a, b, c, k):
    """omega = W q': the skew part of dR/dt R^T, by central differences of R(q) along q_k."""
    q, h = np.array([a, b, c]), 1e-6
    dq = np.eye(3)[k] * h
    dR = (gimbal_matrix(q + dq) - gimbal_matrix(q - dq)) / (2 * h)
    S = dR @ gimbal_matrix(q).T
    omega = np.array([S[2, 1], S[0, 2], S[1, 0]])
    np.testing.assert_allclose(gimbal_rates(q)[:, k], omega, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(ANGLE, ANGLE, ANGLE)
def test_elastic_moments_are_the_gradient_of_half_K_u_squared(a, b, c):
    """The bushing's moments K W^T u against eyecontrol's rotation vector, and against dV/dq by differences."""
    params = PlantParams.paper()
    q = np.array([a, b, c])
    moments = _evaluate(elastic_moment_expressions(params.K), q)
    u = matrix_to_rotvec(gimbal_matrix(q))
    expected = params.K * gimbal_rates(q).T @ u
    np.testing.assert_allclose(moments, expected, atol=OSIM_ORBIT_TORQUE_REL * params.K * max(1.0, np.linalg.norm(u)))
    h = 1e-3 * max(float(np.linalg.norm(q)), 1e-3)  # a step relative to the angles (a fixed 1e-6 failed near primary)
    V = [[0.5 * params.K * np.sum(matrix_to_rotvec(gimbal_matrix(q + s * h * np.eye(3)[k])) ** 2) for s in (1, -1)]
         for k in range(3)]
    np.testing.assert_allclose(moments, [(p - m) / (2 * h) for p, m in V], rtol=1e-6, atol=1e-12)


def test_elastic_moments_vanish_at_primary_and_are_linear_near_it():
    K = PlantParams.paper().K
    expressions = elastic_moment_expressions(K)
    np.testing.assert_array_equal(_evaluate(expressions, [0.0, 0.0, 0.0]), 0.0)
    q = np.array([1e-9, -2e-9, 3e-9])
    np.testing.assert_allclose(_evaluate(expressions, q), K * q, rtol=1e-8)


@settings(max_examples=100, deadline=None)
@given(ANGLE, ANGLE, ANGLE, st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10))
def test_nine_point_dampers_dissipate_B_omega_squared(a, b, c, w1, w2, w3):
    """sum over the dampers of c (d d')^2 = B |omega|^2, the dissipation of the torque -B omega."""
    params = PlantParams.paper()
    globe, head, coef = damper_layout(params.B, params.radius)
    R, omega = gimbal_matrix(np.array([a, b, c])), np.array([w1, w2, w3])
    P = globe @ R.T  # globe points in the head frame
    d = np.linalg.norm(P - head, axis=1)
    d_dot = np.sum((P - head) * np.cross(omega, P), axis=1) / d
    np.testing.assert_allclose(np.sum(coef * (d * d_dot) ** 2), params.B * omega @ omega,
                               rtol=1e-12, atol=1e-30)


def test_layout_takes_its_numbers_from_the_geometry():
    params = PlantParams.paper()
    lay = eye_layout(params)
    r = params.radius
    np.testing.assert_allclose(lay.insertions, (1 + INSERTION_LIFT) * r * insertion_points(params), atol=OSIM_MIRROR_M)
    np.testing.assert_allclose(lay.pulleys, pulley_points(params), atol=OSIM_MIRROR_M)
    p_hat = pulley_points(params) / np.linalg.norm(pulley_points(params), axis=1, keepdims=True)
    np.testing.assert_allclose(lay.vias, VIA_POINT_RADII * r * p_hat, atol=OSIM_MIRROR_M)
    # each origin lies behind its pulley on the same ray
    behind = lay.origins - lay.pulleys
    np.testing.assert_allclose(behind / np.linalg.norm(behind, axis=1, keepdims=True), p_hat, atol=GEOMETRY_ATOL)
    assert eye_layout(params, wrap="exact").vias is None


def test_mirrored_layout_is_S_applied_to_every_point_then_shifted():
    params = PlantParams.paper()
    left, right = eye_layout(params), eye_layout(params, mirror=True, centre=(-0.03, 0.0, 0.0))
    for name in ("insertions", "damper_globe"):  # globe-fixed: from the centre
        np.testing.assert_allclose(getattr(right, name), getattr(left, name) @ MIRROR, atol=OSIM_MIRROR_M)
    for name in ("pulleys", "origins", "vias", "damper_head"):
        np.testing.assert_allclose(getattr(right, name), right.centre + getattr(left, name) @ MIRROR,
                                   atol=OSIM_MIRROR_M)


def test_the_via_point_keeps_every_rectus_wrapped_over_the_supported_range():
    """Wrapped while angle(R c_i, p_i) exceeds the tangent angle acos(r / |via|): check 50 deg in every direction."""
    params = PlantParams.paper()
    tangent = math.acos(1.0 / VIA_POINT_RADII)
    alpha = np.linspace(0, 2 * np.pi, 361)
    u = 0.8727 * np.stack([np.cos(alpha), np.sin(alpha), 0 * alpha], -1)  # 50 deg
    x = np.einsum("nij,kj->nki", rotvec_to_matrix(u), insertion_points(params))
    p = pulley_points(params) / np.linalg.norm(pulley_points(params), axis=1, keepdims=True)
    angle = np.arccos(np.clip(np.sum(x * p, axis=-1), -1, 1))
    assert angle.min() > tangent


def test_model_spec_names_and_controls():
    spec = model_spec(binocular=True, actuator="degroote")
    assert [e["side"] for e in spec["eyes"]] == ["left", "right"]
    assert spec["eyes"][0]["coordinates"] == ["left_eye_h1", "left_eye_h2", "left_eye_h3"]
    assert [r["name"] for r in spec["eyes"][1]["recti"]] == [
        "right_lateral_rectus", "right_superior_rectus", "right_medial_rectus", "right_inferior_rectus"]
    assert spec["eyes"][0]["centre"][0] == pytest.approx(0.0315)  # the left eye on +h1
    assert spec["actuator"]["max_control"] * spec["actuator"]["properties"]["max_isometric_force"] == pytest.approx(5.0)


@pytest.mark.parametrize("kwargs, match", [
    ({"actuator": "muscle"}, "unknown actuator 'muscle'"),
    ({"wrap": "cylinder"}, "unknown wrapping 'cylinder'"),
    ({"binocular": True, "ipd": 0.5}, r"ipd = 0.5 is outside the supported range \(0, 0.2\] m"),
    ({"binocular": True, "ipd": float("nan")}, "ipd = nan is outside"),
])
def test_model_spec_refuses_bad_options(kwargs, match):
    with pytest.raises(InvalidInput, match=match):
        model_spec(**kwargs)


def test_a_pulley_inside_the_via_point_is_refused():
    params = PlantParams.paper().replace(pulley_distance=1.02)
    with pytest.raises(InvalidInput, match="every pulley must lie more than 11.55 mm from the globe's centre"):
        eye_layout(params)
    assert eye_layout(params, wrap="exact").vias is None  # exact wrapping only needs it outside the sphere
