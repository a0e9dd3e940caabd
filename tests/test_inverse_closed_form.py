"""The paper's closed form (Section 4.2): Figure 11, the theta = 0 limit, invariants."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import InvalidInput, PlantParams
from eyecontrol.inverse import closed_form_forces, equilibrium_residual, torque
from eyecontrol.geometry import listing_axis
from tolerances import DEG, INVERSE_SYMMETRY_N, PRINTED_4DP, TORQUE_RESIDUAL_NM

# Figure 11: alpha [deg], theta [deg], f1..f4 [N] (lateral, superior, medial, inferior)
FIGURE_11 = np.array([
    [0, 20, 0.7344, 0.6729, 0.7344, 0.7506],
    [30, 20, 0.7471, 0.6846, 0.7106, 0.7505],
    [45, 20, 0.7496, 0.6969, 0.6969, 0.7496],
    [60, 20, 0.7505, 0.7106, 0.6846, 0.7471],
    [90, 20, 0.7506, 0.7344, 0.6729, 0.7344],
])

orientations = st.tuples(st.floats(-math.pi, math.pi), st.floats(0.0, 50 * DEG))


def test_figure_11_all_twenty_numbers():
    result = closed_form_forces(FIGURE_11[:, 0] * DEG, FIGURE_11[:, 1] * DEG)
    assert result.forces.shape == (5, 4)
    np.testing.assert_allclose(result.forces, FIGURE_11[:, 2:], rtol=0, atol=PRINTED_4DP)
    np.testing.assert_array_equal(np.round(result.forces, 4), FIGURE_11[:, 2:])
    assert result.residual < TORQUE_RESIDUAL_NM


def test_printed_code_variant_is_the_one_seed_notes_reject():
    # the homogeneous part added whole: about 0.2 N too large (SEED-NOTES)
    f = closed_form_forces(0.0, 20 * DEG, homogeneous_weight=1.0).forces
    np.testing.assert_allclose(f, [0.9407, 0.8934, 0.9407, 0.9212], atol=PRINTED_4DP)


def test_theta_zero_limit_is_continuous():
    p = PlantParams()
    at0 = closed_form_forces(0.3, 0.0)
    near = closed_form_forces(0.3, 1e-10)  # forces change by ~0.1 N/rad
    np.testing.assert_allclose(at0.forces, near.forces, atol=1e-9)
    # gamma_p = K / (2 cos beta): f_p = gamma_p |h3 x c_i| / r = K tan(beta) / (2 r) for each muscle
    f_p = p.K * math.tan(p.beta) / (2 * p.radius)
    assert np.all(np.isfinite(at0.forces))
    np.testing.assert_allclose(at0.forces, at0.forces[0], atol=INVERSE_SYMMETRY_N)
    assert at0.forces[0] > f_p
    assert at0.residual < TORQUE_RESIDUAL_NM


def test_batches_keep_their_shape():
    alpha = np.linspace(0, 2 * math.pi, 12).reshape(3, 4)
    result = closed_form_forces(alpha, 25 * DEG)
    assert result.forces.shape == (3, 4, 4)
    assert result.residual_torque_Nm.shape == (3, 4)
    np.testing.assert_allclose(result.effort, np.sum(result.forces**2, -1))
    single = closed_form_forces(alpha[1, 2], 25 * DEG)
    np.testing.assert_allclose(single.forces, result.forces[1, 2], atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(orientations)
def test_equilibrium_residual_below_1e_12(o):
    alpha, theta = o
    result = closed_form_forces(alpha, theta)
    assert result.residual_torque_Nm < TORQUE_RESIDUAL_NM
    assert np.all(result.forces > 0)
    # the head-frame torque of eq. (24) with eq. (7), an independent path
    p = PlantParams()
    tau = torque(result.forces, alpha, theta)
    np.testing.assert_allclose(tau, p.K * theta * listing_axis(alpha), atol=TORQUE_RESIDUAL_NM)


@settings(max_examples=40, deadline=None)
@given(orientations)
def test_mirror_and_rotation_symmetries(o):
    alpha, theta = o
    f = closed_form_forces(alpha, theta).forces
    # Figure 11: alpha <-> 90 - alpha swaps lateral<->inferior and superior<->medial
    cases = {
        math.pi / 2 - alpha: [3, 2, 1, 0],
        -alpha: [2, 1, 0, 3],  # reflection across h1: lateral <-> medial
        math.pi - alpha: [0, 3, 2, 1],  # reflection across h2: superior <-> inferior
        alpha + math.pi / 2: [3, 0, 1, 2],  # a quarter turn cycles the muscles
    }
    for mirrored, perm in cases.items():
        g = closed_form_forces(mirrored, theta).forces
        np.testing.assert_allclose(g, f[perm], atol=INVERSE_SYMMETRY_N)


def test_other_radius_still_holds_the_eye():
    p = PlantParams.text()
    result = closed_form_forces(0.7, 30 * DEG, p)
    assert equilibrium_residual(result.forces, 0.7, 30 * DEG, p) < TORQUE_RESIDUAL_NM


@pytest.mark.parametrize("alpha, theta, match", [
    (0.0, float("nan"), "theta must be finite"),
    (float("inf"), 0.1, "alpha must be finite"),
    (0.0, 60 * DEG, r"outside the supported range \[0, 50\] deg"),
    (0.0, -0.1, "outside the supported range"),
    ("abc", 0.1, "alpha must be a number"),
    ([0.0, 0.1], [0.1, 0.2, 0.3], "broadcast"),
])
def test_bad_angles_are_refused(alpha, theta, match):
    with pytest.raises(InvalidInput, match=match):
        closed_form_forces(alpha, theta)


def test_batch_error_names_the_index_and_theta_max_is_configurable():
    with pytest.raises(InvalidInput, match=r"theta = 55 deg at index 2"):
        closed_form_forces(0.0, np.array([10, 20, 55]) * DEG)
    ok = closed_form_forces(0.0, 55 * DEG, theta_max=60 * DEG)
    assert ok.residual < TORQUE_RESIDUAL_NM
    with pytest.raises(InvalidInput, match=r"theta_max = .* rad \(100 deg\) is outside the supported range \(0, 90\] deg"):
        closed_form_forces(0.0, 0.1, theta_max=100 * DEG)
