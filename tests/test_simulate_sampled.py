"""simulate with sampled inputs: piecewise linear in time, a start velocity, and bad samples."""

import numpy as np
import pytest

from eyecontrol import InvalidInput
from eyecontrol.simulate import simulate

FORCES = np.array([0.7471, 0.6846, 0.7106, 0.7505])
RAMP_ATOL = 1e-9  # two CVODES runs at rtol 1e-10 over the same ODE: their own error, ~1e-11 rad


def test_constant_samples_equal_constant_inputs():
    t = np.linspace(0.0, 0.5, 51)
    const = simulate(FORCES, duration=0.5, n_points=51)
    sampled = simulate(np.tile(FORCES, (51, 1)), times=t)
    np.testing.assert_allclose(sampled.rotation_vector, const.rotation_vector, atol=RAMP_ATOL)
    np.testing.assert_allclose(sampled.t, t, atol=0)


def test_samples_are_interpolated_linearly_in_time():
    """Two samples of a ramp give the same motion as the ramp sampled finely (linear between samples)."""
    f0, f1 = FORCES, FORCES * np.array([1.2, 1.0, 0.8, 1.0])
    coarse = simulate(np.stack([f0, f1]), times=[0.0, 0.3])
    fine_t = np.linspace(0.0, 0.3, 31)
    fine = simulate(f0 + np.outer(fine_t / 0.3, f1 - f0), times=fine_t)
    np.testing.assert_allclose(coarse.rotation_vector[-1], fine.rotation_vector[-1], atol=RAMP_ATOL)
    # and differs from holding the first sample (a zero-order hold would)
    hold = simulate(f0, duration=0.3, n_points=2)
    assert np.max(np.abs(hold.rotation_vector[-1] - coarse.rotation_vector[-1])) > 1e-3


def test_start_velocity_and_batches():
    w0 = np.array([0.0, 2.0, 0.0])
    moving = simulate(FORCES, duration=0.01, n_points=3, initial_angular_velocity=w0)
    np.testing.assert_allclose(moving.angular_velocity[0], w0, atol=0)
    assert moving.rotation_vector[1, 1] > 0  # it moved off with that velocity
    t = np.linspace(0.0, 0.1, 11)
    both = simulate(np.stack([np.tile(FORCES, (11, 1)), np.tile(FORCES[::-1], (11, 1))]), times=t)
    assert both.rotation_vector.shape == (2, 11, 3)
    one = simulate(np.tile(FORCES[::-1], (11, 1)), times=t)
    np.testing.assert_allclose(both.rotation_vector[1], one.rotation_vector, atol=1e-12)


@pytest.mark.parametrize("times, inputs, match", [
    ([0.0, 0.1, 0.1], np.tile(FORCES, (3, 1)), r"strictly increasing; sample 2 \(t = 0.1 s\)"),
    ([0.0, 0.1], np.tile(FORCES, (3, 1)), r"shape \(\.\.\., 2, 4\)"),
    ([0.0, np.nan], np.tile(FORCES, (2, 1)), "times must be finite"),
    ([0.0, 61.0], np.tile(FORCES, (2, 1)), "at most 60 s"),
    ([0.0], np.tile(FORCES, (1, 1)), "at least 2 sample times"),
])
def test_bad_samples(times, inputs, match):
    with pytest.raises(InvalidInput, match=match):
        simulate(inputs, times=times)


def test_bad_start_velocity():
    with pytest.raises(InvalidInput, match="initial_angular_velocity must be finite"):
        simulate(FORCES, duration=0.1, initial_angular_velocity=[0.0, np.inf, 0.0])
