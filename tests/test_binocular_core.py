"""The binocular frame, the mirror between the eyes, targets and the L1/L2 rules."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import InvalidInput, PlantParams
from eyecontrol.binocular import (
    MIRROR,
    Head,
    fixation_orientations,
    matrix_to_eye_frame,
    primary_turn,
    rotvec_to_eye_frame,
    target_from_version,
    version_of,
)
from eyecontrol.geometry import MUSCLES, insertion_points, matrix_to_rotvec, rotvec_to_matrix
from tolerances import GEOMETRY_ATOL

H = Head()


def test_the_papers_eye_is_a_left_eye():
    # right-handed: h1 = h2 x h3 with h2 up and h3 forward points to the subject's left
    h1 = np.cross([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(h1, [1.0, 0.0, 0.0])
    lateral = insertion_points(PlantParams())[MUSCLES.index("lateral")]
    assert lateral[0] > 0  # the lateral rectus sits at +h1: the subject's left, so a left eye
    assert H.centre("left")[0] > 0 > H.centre("right")[0]
    np.testing.assert_allclose(H.centre("left") - H.centre("right"), [0.063, 0.0, 0.0])


rotvecs = st.lists(st.floats(-0.8, 0.8), min_size=3, max_size=3).map(np.array)


@given(rotvecs)
@settings(max_examples=50, deadline=None)
def test_the_mirror_maps_rotations_as_S_R_S(u):
    R = rotvec_to_matrix(u)
    np.testing.assert_allclose(rotvec_to_matrix(rotvec_to_eye_frame("right", u)), MIRROR @ R @ MIRROR,
                               atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(matrix_to_rotvec(matrix_to_eye_frame("right", R)), u * [1, -1, -1],
                               atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(rotvec_to_eye_frame("left", u), u)


def test_a_near_midline_target_turns_each_eye_nasally():
    b = fixation_orientations(H, [0.0, 0.0, 0.25])
    expected = 2 * math.atan(0.0315 / 0.25)
    np.testing.assert_allclose(b.vergence, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(math.degrees(expected), 14.3628, atol=1e-4)
    for eye in (b.left, b.right):
        np.testing.assert_allclose(eye.theta, expected / 2, atol=1e-14)
        assert eye.torsion == 0.0
    assert b.left.gaze[0] < 0 < b.right.gaze[0]  # both towards the midline: nasal
    np.testing.assert_allclose(b.left.rotation_vector, b.right.rotation_vector * [1, -1, -1], atol=1e-16)


@given(st.floats(-0.4, 0.4), st.floats(-0.4, 0.4), st.floats(0.15, 10.0))
@settings(max_examples=50, deadline=None)
def test_version_round_trip(az, el, d):
    t = target_from_version(az, el, d)
    a, e, r = version_of(t)
    np.testing.assert_allclose([a, e, r], [az, el, d], rtol=1e-12, atol=1e-12)


def _l2_target(elevation_deg: float, vergence_deg: float) -> np.ndarray:
    """A midline target at ``elevation_deg`` whose lines of sight meet at ``vergence_deg``."""
    d = 0.0315 / math.tan(math.radians(vergence_deg / 2))  # distance from each centre's chord midpoint
    return target_from_version(0.0, math.radians(elevation_deg), d)


@pytest.mark.parametrize("elevation, sign", [(20.0, 1.0), (-20.0, -1.0)])
def test_l2_intorts_in_upgaze_and_extorts_in_downgaze(elevation, sign):
    b = fixation_orientations(H, _l2_target(elevation, 10.0), "l2", l2_gain=0.23)
    np.testing.assert_allclose(math.degrees(b.vergence), 10.0, atol=1e-9)
    for eye in (b.left, b.right):
        assert sign * eye.torsion > 0
        np.testing.assert_allclose(abs(math.degrees(eye.torsion)), 0.40, atol=0.01)
        # R h3 is the line of sight, and R = Q R_L(Q^T g) by construction (module docstring)
        R = rotvec_to_matrix(eye.rotation_vector_eye)
        np.testing.assert_allclose(R[:, 2], eye.gaze * ([1, 1, 1] if eye.eye == "left" else [-1, 1, 1]),
                                   atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(b.left.torsion, b.right.torsion, atol=1e-15)
    np.testing.assert_allclose(b.cyclovergence, 2 * b.left.torsion)


def test_l2_at_gain_zero_is_l1():
    t = _l2_target(20.0, 10.0)
    a, b = fixation_orientations(H, t, "l2", l2_gain=0.0), fixation_orientations(H, t, "listing")
    for eye in ("left", "right"):
        np.testing.assert_allclose(a.eye(eye).rotation_vector, b.eye(eye).rotation_vector, atol=1e-15)


def test_primary_turn_is_temporal():
    # +psi turns h3 towards +h1, the lateral side of the (left) model eye
    assert (primary_turn(0.1) @ [0, 0, 1])[0] > 0


@pytest.mark.parametrize("target, match", [
    ([0.0, 0.0, -1.0], "behind the eyes"),
    ([0.0, 0.0, 0.005], "behind the eyes or inside a globe"),
    ([0.0, 0.0, 0.05], "nearer than the near point"),
    ([0.0, 0.0, float("nan")], "finite"),
    ([0.0, 1.0], "3 coordinates"),
    ([1.0, 0.0, 0.3], "left eye would have to turn"),
])
def test_bad_targets(target, match):
    with pytest.raises(InvalidInput, match=match):
        fixation_orientations(H, target)


def test_bad_heads():
    with pytest.raises(InvalidInput, match="ipd"):
        Head(ipd=-0.06)
    with pytest.raises(InvalidInput, match="PlantParams"):
        Head(left="paper")
    with pytest.raises(InvalidInput, match="unknown torsion rule"):
        fixation_orientations(H, [0, 0, 1], "l3")


@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3), st.floats(0.15, 5.0))
@settings(max_examples=50, deadline=None)
def test_both_lines_of_sight_pass_through_the_target(offset, scale):
    from eyecontrol.binocular import closest_approach, lines_of_sight

    target = np.array([0.2 * offset[0], 0.2 * offset[1], 0.2 + scale])
    sight = lines_of_sight(H, target)
    point, gap, s_left, s_right = closest_approach(H.centre("left"), sight["left"], H.centre("right"), sight["right"])
    np.testing.assert_allclose(point, target, rtol=0, atol=1e-12 * (1 + scale))
    assert gap < 1e-12 * (1 + scale)
    np.testing.assert_allclose(s_left, np.linalg.norm(target - H.centre("left")), rtol=1e-12)
