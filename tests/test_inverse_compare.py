"""The closed-form / QP comparison and the co-contraction index."""

import math

import numpy as np
import pytest

from eyecontrol import InvalidInput
from eyecontrol.inverse import co_contraction_index, compare_methods
from tolerances import DEG


def test_co_contraction_index_definition():
    np.testing.assert_allclose(co_contraction_index([[1, 1, 1, 1], [1, 0, 0, 1], [0.5, 0.2, 0.25, 0.2], [0, 0, 0, 0]]),
                               [1.0, 0.0, 2 * (0.25 + 0.2) / 1.15, 0.0])
    with pytest.raises(InvalidInput, match=r"shape \(\.\.\., 4\)"):
        co_contraction_index([1, 2, 3])


def test_grid_and_summary():
    c = compare_methods(theta_max=40 * DEG, step=15 * DEG, tone=0.0)
    # alpha every 15 degrees around the circle; theta 0, 15, 30 and the end point 40
    np.testing.assert_allclose(np.degrees(c.alpha[:, 0]), np.arange(0, 360, 15))
    np.testing.assert_allclose(np.degrees(c.theta[0]), [0, 15, 30, 40])
    s = c.summary()
    assert s["points"] == 96
    # the closed form co-contracts (CCI near 1), least effort does not; effort drops by an order of magnitude
    assert s["closed_form"]["mean_cci"] > 0.9 and s["qp"]["mean_cci"] < 0.1
    assert s["mean_effort_ratio_qp_over_cf"] < 0.1
    assert s["qp_silent_fraction"] == 1.0 and s["qp"]["min_force_N"] == 0.0
    rows = c.rows()
    assert rows.shape == (96, len(c.columns()))
    np.testing.assert_allclose(rows[:, 14], np.sum(rows[:, 2:6] ** 2, axis=1))


def test_bad_grids():
    with pytest.raises(InvalidInput, match=r"step = 0 rad \(0 deg\) is outside the supported range \[0.01, 90\] deg"):
        compare_methods(step=0.0)
    with pytest.raises(InvalidInput, match="more than"):
        compare_methods(step=0.01 * DEG, alpha_step=0.01 * DEG)
    with pytest.raises(InvalidInput, match="alpha_step"):
        compare_methods(alpha_step=-1.0)
    # a step that parses but would allocate without bound is refused before any work
    with pytest.raises(InvalidInput, match=r"step = 1e-300 rad"):
        compare_methods(step=1e-300)
    assert math.isclose(compare_methods(theta_max=0.0).theta.max(), 0.0)
