"""Each eye as a pinhole camera: projection, rays, and targets read back from pixels."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import InvalidInput
from eyecontrol.binocular import (
    Head,
    PinholeCamera,
    fixation_orientations,
    midline_target,
    pixel_ray,
    project,
    target_from_pixels,
    target_from_version,
)
from eyecontrol.geometry import rotvec_to_matrix
from tolerances import GEOMETRY_ATOL, PIXEL_PX, PIXEL_ROUND_TRIP_M

H = Head()
CAM = PinholeCamera(800.0, 1280, 960)

# within +-20 deg and beyond 0.15 m every fixation lies within the 50 deg range (47.5 deg at worst)
angles = st.floats(-20.0, 20.0).map(math.radians)
distances = st.floats(0.15, 10.0)
rules = st.sampled_from([("listing", 0.0), ("l2", 0.23), ("l2", 0.6)])
focals = st.floats(100.0, 5000.0)


def _fixation(az, el, dist, rule):
    name, gain = rule
    return fixation_orientations(H, target_from_version(az, el, dist), name, l2_gain=gain)


def _camera_holding(focal, pixels):
    """A camera with focal length ``focal`` whose centred image holds every pixel offset in ``pixels``."""
    half = max(float(np.max(np.abs(p - 0.5))) for p in pixels.values())  # offsets from the probe's (0.5, 0.5)
    return PinholeCamera(focal, 2 * half + 2, 2 * half + 2)


@given(angles, angles, distances, rules, angles, angles, distances, focals)
@settings(max_examples=100, deadline=None)
def test_project_then_read_back_returns_the_point(az, el, dist, rule, paz, pel, pdist, focal):
    current = _fixation(az, el, dist, rule)
    point = target_from_version(paz, pel, pdist)
    cam = _camera_holding(focal, project(H, current, PinholeCamera(focal, 1, 1), point))
    px = project(H, current, cam, point)
    both = target_from_pixels(H, current, cam, pixel_left=px["left"], pixel_right=px["right"])
    np.testing.assert_allclose(both.point, point, rtol=0, atol=PIXEL_ROUND_TRIP_M)
    assert both.source == "both" and both.gap_m < PIXEL_ROUND_TRIP_M
    for eye in ("left", "right"):
        axis = rotvec_to_matrix(current.eye(eye).rotation_vector)[:, 2]
        depth = float((point - H.centre(eye)) @ axis)  # the camera-frame z
        one = target_from_pixels(H, current, cam, depth=depth, **{f"pixel_{eye}": px[eye]})
        np.testing.assert_allclose(one.point, point, rtol=0, atol=PIXEL_ROUND_TRIP_M)
        assert one.source == eye and one.gap_m == 0.0


@given(angles, angles, distances, rules, focals)
@settings(max_examples=50, deadline=None)
def test_the_principal_point_is_the_fixation_point(az, el, dist, rule, focal):
    current = _fixation(az, el, dist, rule)
    cam = PinholeCamera(focal, 640, 480, principal_point=(300.5, 250.25))
    pp = cam.principal_point
    both = target_from_pixels(H, current, cam, pixel_left=pp, pixel_right=pp)
    np.testing.assert_allclose(both.point, current.target, rtol=0, atol=PIXEL_ROUND_TRIP_M)
    for eye in ("left", "right"):
        depth = np.linalg.norm(current.target - H.centre(eye))  # on the axis, depth is the distance
        one = target_from_pixels(H, current, cam, depth=depth, **{f"pixel_{eye}": pp})
        np.testing.assert_allclose(one.point, current.target, rtol=0, atol=PIXEL_ROUND_TRIP_M)
        # and the fixation point projects to the principal point
        np.testing.assert_allclose(project(H, current, cam, current.target)[eye], pp, rtol=0, atol=PIXEL_PX)
        ray = pixel_ray(H, eye, current.eye(eye).rotation_vector, cam, pp)
        np.testing.assert_allclose(ray, current.eye(eye).gaze, atol=GEOMETRY_ATOL)


@given(st.floats(4.0, 30.0), st.floats(-25.0, 25.0), rules, st.floats(-0.2, 0.2), st.floats(0.12, 3.0), focals)
@settings(max_examples=50, deadline=None)
def test_a_midline_point_has_mirror_images_under_a_symmetric_fixation(verg, el, rule, y, z, focal):
    current = fixation_orientations(H, midline_target(H, math.radians(verg), math.radians(el)), rule[0],
                                    l2_gain=rule[1])
    cam = PinholeCamera(focal, 1000, 800)
    cx, cy = cam.principal_point
    px = project(H, current, cam, [0.0, y, z])
    np.testing.assert_allclose(px["left"][0] - cx, -(px["right"][0] - cx), rtol=0, atol=PIXEL_PX)
    np.testing.assert_allclose(px["left"][1], px["right"][1], rtol=0, atol=PIXEL_PX)


@given(angles, angles, distances, rules, st.floats(0.001, 0.1))
@settings(max_examples=50, deadline=None)
def test_u_grows_to_the_subjects_right_and_v_downwards(az, el, dist, rule, step):
    current = _fixation(az, el, dist, rule)
    t = current.target
    cx, cy = CAM.principal_point
    right = project(H, current, CAM, t + [-step * dist, 0.0, 0.0])  # h1 points to the subject's left
    up = project(H, current, CAM, t + [0.0, step * dist, 0.0])
    for eye in ("left", "right"):
        assert right[eye][0] > cx
        assert up[eye][1] < cy


def test_at_primary_the_images_are_the_textbook_pinhole():
    current = fixation_orientations(H, [0.0, 0.0, 1e8])  # both eyes at primary (to 3e-10 rad)
    px = project(H, current, CAM, [0.0, 0.1, 2.0])
    # from the left eye (x = +0.0315) the midline point is 0.0315 m to the right: u = cx + f 0.0315/2
    np.testing.assert_allclose(px["left"], [640 + 800 * 0.0315 / 2, 480 - 800 * 0.1 / 2], atol=1e-6)
    np.testing.assert_allclose(px["right"], [640 - 800 * 0.0315 / 2, 480 - 800 * 0.1 / 2], atol=1e-6)


def test_batches_broadcast_and_points_behind_have_no_pixel():
    current = fixation_orientations(H, [0.05, 0.0, 0.5])
    pts = np.array([[0.0, 0.0, 1.0], [0.1, 0.1, 0.3], [0.0, 0.0, -0.5], [0.0315, 0.0, 0.0]])
    px = project(H, current, CAM, pts)
    assert px["left"].shape == px["right"].shape == (4, 2)
    assert np.all(np.isfinite(px["left"][:2])) and np.all(np.isnan(px["left"][2:]))
    # the left centre itself: no image in the left eye, an image far to the side in the right one
    assert np.all(np.isnan(px["left"][3])) and np.all(np.isfinite(px["right"][3]))
    one_by_one = [project(H, current, CAM, p)["right"] for p in pts[:2]]
    np.testing.assert_allclose(px["right"][:2], one_by_one, rtol=0, atol=0)

    many = fixation_orientations(H, [[0.0, 0.0, 0.4], [0.1, -0.1, 1.0], [-0.2, 0.1, 2.0]], "l2")
    back = target_from_pixels(H, many, CAM, pixel_left=[CAM.principal_point] * 3,
                              pixel_right=[CAM.principal_point] * 3)
    np.testing.assert_allclose(back.point, many.target, rtol=0, atol=PIXEL_ROUND_TRIP_M)
    assert back.gap_m.shape == (3,)
    assert back.to_dict()["source"] == "both" and len(back.to_dict()["point_m"]) == 3


def test_pixel_rays_are_unit_and_pass_through_their_pixel():
    current = fixation_orientations(H, [0.1, 0.05, 0.6], "l2")
    pix = np.array([[0.0, 0.0], [1280.0, 960.0], [100.0, 700.0]])
    for eye in ("left", "right"):
        ray = pixel_ray(H, eye, current.eye(eye).rotation_vector, CAM, pix)
        np.testing.assert_allclose(np.linalg.norm(ray, axis=-1), 1.0, rtol=0, atol=GEOMETRY_ATOL)
        back = project(H, current, CAM, H.centre(eye) + 0.7 * ray)[eye]
        np.testing.assert_allclose(back, pix, rtol=0, atol=PIXEL_PX)


pp = CAM.principal_point
CURRENT = fixation_orientations(H, [0.0, 0.0, 0.5])


@pytest.mark.parametrize("kwargs, match", [
    ({}, "give pixel_left, pixel_right or both"),
    ({"pixel_left": pp, "pixel_right": pp, "depth": 0.5}, "both pixels and a depth are ambiguous"),
    ({"pixel_right": pp}, r"one pixel \(pixel_right\) needs a depth"),
    ({"pixel_left": (-0.5, 10.0), "depth": 1.0}, r"pixel_left = \(-0.5, 10\) is outside the 1280 x 960 image"),
    ({"pixel_left": [pp, (10.0, 961.0)], "depth": 1.0}, "pixel_left at index 1 = .* outside"),
    ({"pixel_right": (10.0, float("nan")), "depth": 1.0}, "pixel_right must be finite"),
    ({"pixel_right": (1.0, 2.0, 3.0), "depth": 1.0}, r"pixel_right must be 2 numbers \(u, v\)"),
    ({"pixel_left": pp, "depth": 0.0}, "depth = 0 m is outside the supported range"),
    ({"pixel_left": pp, "depth": -2.0}, "depth = -2 m is outside"),
    ({"pixel_left": pp, "depth": float("inf")}, "depth must be finite"),
    ({"pixel_left": (0.0, 480.0), "pixel_right": (1280.0, 480.0)}, "do not meet in front of both eyes"),
])
def test_bad_pixel_targets(kwargs, match):
    with pytest.raises(InvalidInput, match=match):
        target_from_pixels(H, CURRENT, CAM, **kwargs)


@pytest.mark.parametrize("args, match", [
    ((0.0, 640, 480), "focal_px = 0 is outside"),
    ((800.0, 0.5, 480), "image width = 0.5 is outside"),
    ((800.0, 640, float("nan")), "image height = nan is outside"),
    ((800.0, 640, 480, (641.0, 10.0)), r"principal_point \(641, 10\) is outside the 640 x 480 image"),
    ((800.0, 640, 480, (1.0,)), "principal_point must be two finite numbers"),
])
def test_bad_cameras(args, match):
    with pytest.raises(InvalidInput, match=match):
        PinholeCamera(*args)


def test_bad_arguments():
    with pytest.raises(InvalidInput, match="current must be a BinocularOrientation"):
        target_from_pixels(H, [0, 0, 1], CAM, pixel_left=pp, depth=1.0)
    with pytest.raises(InvalidInput, match="camera must be a PinholeCamera"):
        project(H, CURRENT, (800, 640, 480), [0, 0, 1])
    with pytest.raises(InvalidInput, match="points must be finite"):
        project(H, CURRENT, CAM, [0, float("inf"), 1])
    with pytest.raises(InvalidInput, match="eye must be 'left' or 'right'"):
        pixel_ray(H, "cyclops", [0, 0, 0], CAM, pp)
    with pytest.raises(InvalidInput, match=r"vergence must lie in \(0, 180\) deg"):
        midline_target(H, 0.0)
