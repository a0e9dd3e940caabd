"""Version and vergence of moving lines of sight (eyecontrol.binocular.motion) and the depth grid."""

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from eyecontrol.binocular import Head, lines_of_sight, target_from_version, version_of
from eyecontrol.binocular.motion import binocular_motion
from eyecontrol.geometry import rotvec_to_matrix
from eyecontrol.saccade import depth_grid
from tolerances import GEOMETRY_ATOL, MOTION_RATE_ATOL

H = Head()
vectors = st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3).map(np.array)
rates = st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3).map(np.array)


@settings(max_examples=50, deadline=None)
@given(vectors, vectors, rates, rates)
def test_rates_are_the_derivatives_of_the_angles(ul, ur, wl, wr):
    """Rotate each gaze at its angular velocity for +-h: the central differences match the rates."""
    g0 = {"l": rotvec_to_matrix(ul)[:, 2], "r": rotvec_to_matrix(ur)[:, 2]}
    h = 1e-7

    def at(s):
        return binocular_motion(rotvec_to_matrix(wl * s) @ g0["l"], rotvec_to_matrix(wr * s) @ g0["r"])

    m = binocular_motion(g0["l"], g0["r"], wl, wr)
    assume(m.vergence > 0.02)  # |gL x gR| has a kink where the lines of sight are parallel
    plus, minus = at(h), at(-h)
    np.testing.assert_allclose(m.vergence_velocity, (plus.vergence - minus.vergence) / (2 * h), atol=MOTION_RATE_ATOL)
    np.testing.assert_allclose(m.version_velocity, (plus.version - minus.version) / (2 * h), atol=MOTION_RATE_ATOL)
    az, el = m.version
    speed = math.hypot(m.version_velocity[0] * math.cos(el), m.version_velocity[1])
    assert math.isclose(m.version_speed, speed, rel_tol=1e-9, abs_tol=1e-12)


@given(st.floats(-0.6, 0.6), st.floats(0.1, 100.0))
def test_midline_targets_have_their_own_version_and_the_textbook_vergence(el, d):
    target = target_from_version(0.0, el, d)
    s = lines_of_sight(H, target)
    m = binocular_motion(s["left"], s["right"])
    np.testing.assert_allclose(m.version, [0.0, el], atol=GEOMETRY_ATOL)
    r = np.hypot(d * math.cos(el), d * math.sin(el))  # distance from the head origin
    assert math.isclose(m.vergence, 2 * math.atan(H.ipd / 2 / r), rel_tol=1e-9)


def test_off_the_midline_the_bisector_is_less_eccentric():
    """The documented deviation of the bisector from the head-origin direction."""
    target = np.array([0.10, 0.05, 0.30])
    s = lines_of_sight(H, target)
    az, el, _ = version_of(target)
    m = binocular_motion(s["left"], s["right"])
    np.testing.assert_allclose(np.degrees(m.version - [az, el]), [-0.165, 0.008], atol=1e-3)


def test_depth_grid_hits_the_requested_version_and_vergence():
    start = np.array([0.0, 0.0, 1.0])
    a = np.radians([0.0, 10.0, 20.0])
    dv = np.radians([-2.0, 0.0, 6.0])
    targets, labels = depth_grid(start, a, dv, H, direction=math.radians(30.0))
    s0 = lines_of_sight(H, start)
    m0 = binocular_motion(s0["left"], s0["right"])
    s = lines_of_sight(H, targets)
    m = binocular_motion(s["left"], s["right"])
    step = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])
    np.testing.assert_allclose(m.version, m0.version + labels[:, :1] * step, atol=1e-12)
    np.testing.assert_allclose(m.vergence, m0.vergence + labels[:, 1], atol=1e-12)
    assert labels.shape == (9, 2)
