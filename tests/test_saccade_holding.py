"""The least-effort holding drives that start and end a saccade (eyecontrol.saccade.holding)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from qpsolvers import solve_qp

from eyecontrol import InvalidInput
from eyecontrol.geometry import listing_axis, rotvec_to_quat
from eyecontrol.inverse import closed_form_forces, equilibrium_matrix, equilibrium_residual
from eyecontrol.plant import build_plant
from eyecontrol.saccade import REST_TONE_N, holding_state

PLANT = build_plant(None, "linear")
K_LT = PLANT.params.linear.K_LT
# The face enumeration is exact; the QP backend (quadprog, a dual active-set method) agrees to round-off.
HOLDING_ATOL_N = 1e-9


@settings(max_examples=40, deadline=None)
@given(alpha=st.floats(0.0, 2 * math.pi), theta=st.floats(0.0, math.radians(40.0)))
def test_least_effort_holding_is_the_qp_optimum(alpha, theta):
    u = listing_axis(alpha) * theta
    f, N = holding_state(PLANT, u)
    # it holds the orientation (eq. 24), with taut tendons and at least the resting tone
    assert equilibrium_residual(f, alpha, theta) < 1e-12
    assert np.all(f >= 0.0) and np.all(N >= REST_TONE_N - 1e-12)
    # the linear muscle at rest: f = N - K_LT s; the same QP handed to a QP solver
    s = np.array(PLANT.shortening(rotvec_to_quat(u))).ravel()
    np.testing.assert_allclose(f, N - K_LT * s, atol=1e-12)
    A, b = equilibrium_matrix(alpha, theta)
    lo = np.maximum(K_LT * s, REST_TONE_N)
    ref = solve_qp(np.eye(4), np.zeros(4), A=A, b=b + A @ (K_LT * s), lb=lo, solver="quadprog")
    np.testing.assert_allclose(N, ref, atol=HOLDING_ATOL_N)


def test_primary_position_holds_just_the_tone():
    f, N = holding_state(PLANT, np.zeros(3))
    np.testing.assert_allclose(N, REST_TONE_N, atol=1e-15)
    np.testing.assert_allclose(f, REST_TONE_N, atol=1e-15)


def test_closed_form_holding_and_unknown_model():
    u = listing_axis(0.3) * math.radians(20)
    f, N = holding_state(PLANT, u, "closed_form")
    np.testing.assert_allclose(f, closed_form_forces(0.3, math.radians(20)).forces, atol=1e-15)
    s = np.array(PLANT.shortening(rotvec_to_quat(u))).ravel()
    np.testing.assert_allclose(N, f + K_LT * s, atol=1e-12)
    with pytest.raises(InvalidInput, match="unknown holding model 'qp'"):
        holding_state(PLANT, u, "qp")
