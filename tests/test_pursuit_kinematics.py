"""Exact kinematics along a path: the quaternion jet near primary position, Listing's law in motion, eq. (10)."""

import math

import numpy as np
import pytest

from eyecontrol import InvalidInput, PlantParams
from eyecontrol.binocular import Head
from eyecontrol.geometry import rotvec_to_quat
from eyecontrol.pursuit import circle_path, eye_rotation_jet, listing_kinematics
from tolerances import GEOMETRY_ATOL, PURSUIT_JET_FD

AXIS = np.array([0.6, 0.8, 0.0])


def _fixed_axis_jet(theta):
    """(4, T, 3): theta(t) = theta0 + t + 0.3 t^2/2 - 0.2 t^3/6 about AXIS, at t = 0, for each theta0."""
    d = np.stack([theta, np.ones_like(theta), 0.3 * np.ones_like(theta), -0.2 * np.ones_like(theta)])
    return d[:, :, None] * AXIS


@pytest.mark.parametrize("theta", [0.0, 1e-9, 1e-7, 1e-5, 1e-3, 0.0999, 0.1001, 0.5])
def test_angular_velocity_and_its_derivatives_are_exact_near_primary(theta):
    """About a fixed axis w = theta' v, w' = theta'' v, w'' = theta''' v: no cancellation at small angles."""
    jet = _fixed_axis_jet(np.array([theta]))
    kin = listing_kinematics(np.zeros(1), jet)
    np.testing.assert_allclose(kin.quaternion, rotvec_to_quat(jet[0]), atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(kin.angular_velocity, jet[1], atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(kin.angular_acceleration, jet[2], atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(kin.angular_jerk, jet[3], atol=GEOMETRY_ATOL)


def test_listing_motion_keeps_velocity_and_acceleration_in_the_half_angle_plane():
    path = circle_path(math.radians(25), 0.7, direction=0.4)
    t = np.linspace(0.0, 2.0, 201)
    kin = listing_kinematics(t, path.jet(t))
    n = kin.half_angle_normal
    for vector in (kin.angular_velocity, kin.angular_acceleration, kin.torque):
        np.testing.assert_allclose(np.sum(n * vector, -1), 0.0, atol=GEOMETRY_ATOL)
    p = PlantParams()
    np.testing.assert_allclose(kin.torque, p.J * kin.angular_acceleration + p.B * kin.angular_velocity
                               + p.K * kin.rotation_vector, atol=1e-18)
    # the angular velocity is not the rate of the rotation vector away from a fixed axis
    assert np.max(np.abs(kin.angular_velocity - kin.rotation_vector_rate)) > 1e-3


def test_eye_rotation_jet_is_exact_through_the_eye_primary_direction():
    """A target crossing straight ahead of the left eye: the Listing map's series branch and its derivatives."""
    head = Head()
    x0 = head.centre("left")[0]
    h = 1e-5

    def target(t):
        # moves along h1 through the point straight ahead of the left eye at t = 0, at 0.2 m/s, 0.5 m away
        t = np.atleast_1d(t)
        z = np.zeros_like(t)
        return np.stack([np.stack([x0 + 0.2 * t + 0.05 * t**3, z, 0.5 + z], -1),
                         np.stack([0.2 + 0.15 * t**2, z, z], -1), np.stack([0.3 * t, z, z], -1),
                         np.stack([0.3 + z, z, z], -1)])

    t = np.array([0.0, 1e-9, 1e-6, 1e-3, 0.05])
    jet, plus, minus = (eye_rotation_jet(head, "left", target(s)) for s in (t, t + h, t - h))
    np.testing.assert_allclose(jet[0][0], 0.0, atol=0.0)
    for k in range(3):
        np.testing.assert_allclose(jet[k + 1], (plus[k] - minus[k]) / (2 * h), atol=PURSUIT_JET_FD)


def test_bad_jets_are_refused():
    with pytest.raises(InvalidInput, match=r"must have shape \(4, 3, 3\)"):
        listing_kinematics(np.zeros(3), np.zeros((3, 3, 3)))
    jet = np.zeros((4, 2, 3))
    jet[2, 1, 0] = np.nan
    with pytest.raises(InvalidInput, match="not finite"):
        listing_kinematics(np.zeros(2), jet)
