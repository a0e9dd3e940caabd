"""The paper's recursive algorithm (eqs. 17-21): Figure 14, invariants, failures."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import PlantParams
from eyecontrol.direct import direct_recursive
from eyecontrol.direct._result import listing_torque
from eyecontrol.errors import Infeasible, InvalidInput, NotConverged
from tolerances import DIRECT_BATCH_DEG, FIG14_AXIS, FIG14_THETA_DEG, GEOMETRY_ATOL, TORQUE_RESIDUAL_NM

FIG14_FORCES = [0.5635, 0.4786, 0.5026, 0.5867]
# Figure 14 of the paper: theta at steps 1, 2, 3 and 20, and the final axis.
FIG14_STEPS = {1: 9.7299, 2: 14.6904, 3: 17.2352, 20: 20.0000}
FIG14_V = (0.8660, 0.5000, 0.0)

forces_small = st.lists(st.one_of(st.just(0.0), st.floats(0.0, 0.3)), min_size=4, max_size=4)


def test_figure14_trace_and_axis():
    r = direct_recursive(FIG14_FORCES)
    trace = np.degrees(r.trace_theta)
    for step, theta in FIG14_STEPS.items():
        np.testing.assert_allclose(trace[step - 1], theta, atol=FIG14_THETA_DEG)
    np.testing.assert_allclose(r.axis, FIG14_V, atol=FIG14_AXIS)
    assert r.converged and r.status == "converged"
    assert r.iterations == len(r.trace_theta)
    assert r.iterations < 60  # linear convergence, about one bit per step


def test_figure14_converged_values_of_seed_notes():
    # exact pi, r = 11 mm, K = Kp r^2: 20.0059 deg, v = (0.8662, 0.4997, 0), ~41 steps
    r = direct_recursive(FIG14_FORCES)
    np.testing.assert_allclose(math.degrees(r.theta), 20.005917, atol=1e-6)
    np.testing.assert_allclose(r.axis, (0.866205, 0.499689, 0.0), atol=1e-6)
    assert r.iterations == 41


def test_stops_on_norm_of_change():
    # one more step from the result changes n_omega^R by less than tol
    for tol in (1e-6, 1e-10):
        r = direct_recursive(FIG14_FORCES, tol=tol)
        loose, tight = np.degrees(r.theta), np.degrees(direct_recursive(FIG14_FORCES, tol=1e-14).theta)
        assert abs(loose - tight) < 1e3 * math.degrees(tol)


def test_zero_forces_give_primary():
    r = direct_recursive(np.zeros(4))
    assert r.theta == 0.0 and r.iterations == 1
    np.testing.assert_array_equal(r.rotation_vector, np.zeros(3))
    np.testing.assert_array_equal(r.axis, [1.0, 0.0, 0.0])


def test_equal_forces_give_primary():
    r = direct_recursive(np.full(4, 0.5))
    assert r.theta < GEOMETRY_ATOL


def test_equilibrium_residual_is_small():
    r = direct_recursive(FIG14_FORCES)
    u = r.rotation_vector
    gap = PlantParams().K * u - listing_torque(u, np.asarray(FIG14_FORCES), PlantParams())
    assert np.linalg.norm(gap) < TORQUE_RESIDUAL_NM
    np.testing.assert_allclose(r.residual, np.linalg.norm(gap), rtol=1e-6)


def test_batch_matches_single_solves():
    F = np.array([FIG14_FORCES, [0.2, 0.0, 0.0, 0.25], [0.0, 0.0, 0.0, 0.0], [0.3, 0.1, 0.05, 0.2]])
    batch = direct_recursive(F.reshape(2, 2, 4))
    assert batch.rotation_vector.shape == (2, 2, 3) and batch.iterations.shape == (2, 2)
    for i, f in enumerate(F):
        one = direct_recursive(f)
        np.testing.assert_allclose(np.degrees(batch.rotation_vector.reshape(-1, 3)[i]),
                                   np.degrees(one.rotation_vector), atol=DIRECT_BATCH_DEG)
        assert batch.iterations.ravel()[i] == one.iterations
        # a converged case keeps its final value in the later trace columns
        trace = batch.trace_theta.reshape(4, -1)[i]
        np.testing.assert_allclose(trace[: one.iterations], one.trace_theta, atol=GEOMETRY_ATOL)
        assert np.all(trace[one.iterations:] == one.trace_theta[-1])


@settings(max_examples=40, deadline=None)
@given(forces_small)
def test_mirror_symmetry(f):
    # swapping lateral and medial mirrors h1 -> -h1, which flips the u_y component
    f = np.array(f)
    r = direct_recursive(f)
    m = direct_recursive(f[[2, 1, 0, 3]])
    np.testing.assert_allclose(m.rotation_vector[:2], [r.rotation_vector[0], -r.rotation_vector[1]],
                               atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(forces_small)
def test_random_forces_converge_in_listings_plane(f):
    r = direct_recursive(f)
    assert r.converged
    assert abs(r.torsion) < 1e-10  # v[K] is orthogonal to n_omega^R[K-1]
    assert r.residual < TORQUE_RESIDUAL_NM


def test_not_converged_carries_last_iterate():
    with pytest.raises(NotConverged, match="did not converge") as info:
        direct_recursive(FIG14_FORCES, max_iter=5)
    last = info.value.result
    assert info.value.status == "not_converged" and not last.converged
    np.testing.assert_allclose(np.degrees(last.trace_theta[2]), FIG14_STEPS[3], atol=FIG14_THETA_DEG)


def test_out_of_range_is_infeasible():
    with pytest.raises(Infeasible, match="outside the supported range") as info:
        direct_recursive([0.9, 0.0, 0.0, 0.8])
    assert info.value.status == "out_of_range"
    assert info.value.result.theta > math.radians(50)
    # the range is configurable both ways, up to the half-angle model's reach of 90 deg
    with pytest.raises(Infeasible, match="outside the supported range"):
        direct_recursive([0.6, 0.0, 0.0, 0.5])
    wide = direct_recursive([0.6, 0.0, 0.0, 0.5], theta_max=math.radians(90))
    assert wide.converged and math.degrees(wide.theta) > 60
    with pytest.raises(InvalidInput, match=r"theta_max = .* \(120 deg\) is outside the supported range \(0, 90\]"):
        direct_recursive([0.6, 0.0, 0.0, 0.5], theta_max=math.radians(120))
    with pytest.raises(Infeasible, match="15 deg"):
        direct_recursive(FIG14_FORCES, theta_max=math.radians(15))


@pytest.mark.parametrize(
    "forces, message",
    [([1, 2, 3], r"shape \(\.\.\., 4\)"), ([1, 2, 3, -1], "non-negative"),
     ([1, 2, np.nan, 1], "finite"), ([1, 2, np.inf, 1], "finite"), ("abcd", "numbers")],
)
def test_bad_forces(forces, message):
    with pytest.raises(InvalidInput, match=message):
        direct_recursive(forces)


def test_bad_settings():
    with pytest.raises(InvalidInput, match="tol"):
        direct_recursive(FIG14_FORCES, tol=0)
    with pytest.raises(InvalidInput, match="max_iter"):
        direct_recursive(FIG14_FORCES, max_iter=0)
