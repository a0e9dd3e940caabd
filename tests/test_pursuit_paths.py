"""Pursuit paths: exact jets, the step-ramp's smooth onset, sampled paths and their refusals."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import InvalidInput
from eyecontrol.pursuit import (circle_path, hold_path, line_target_path, listing_path_from_samples, ramp_path,
                                sine_path, target_path_from_samples)
from eyecontrol.pursuit.paths import SAMPLING_TOLERANCE_DEG, septic_step
from tolerances import GEOMETRY_ATOL, PURSUIT_JET_FD

H = 1e-6  # central-difference step [s]: truncation h^2 x''' / 6, round-off 1e-16 |x| / h


def _check_jet(jet, t):
    """Each derivative of the jet against central differences of the one below it."""
    J, Jp, Jm = jet(t), jet(t + H), jet(t - H)
    for k in range(3):
        fd = (Jp[k] - Jm[k]) / (2 * H)
        scale = max(1.0, float(np.max(np.abs(J[k + 1]))))
        np.testing.assert_allclose(J[k + 1], fd, atol=PURSUIT_JET_FD * scale)


@settings(max_examples=20, deadline=None)
@given(amp=st.floats(1.0, 40.0), freq=st.floats(0.1, 3.0), alpha=st.floats(0.0, 2 * math.pi))
def test_sine_and_circle_jets_are_exact(amp, freq, alpha):
    t = np.linspace(0.0, 2.0, 37)
    for path in (sine_path(math.radians(amp), freq, alpha), circle_path(math.radians(amp), freq, alpha)):
        _check_jet(path.jet, t)
        assert np.all(path.jet(t)[:, :, 2] == 0.0)  # Listing's plane: no torsion
        assert np.max(np.linalg.norm(path.jet(t)[0], axis=-1)) <= math.radians(amp) + GEOMETRY_ATOL


def test_circle_keeps_its_eccentricity_and_sine_its_axis():
    t = np.linspace(0.0, 4.0, 101)
    u = circle_path(math.radians(10), 0.5).jet(t)[0]
    np.testing.assert_allclose(np.linalg.norm(u, axis=-1), math.radians(10), atol=GEOMETRY_ATOL)
    s = sine_path(math.radians(10), 0.5).jet(t)[0]  # direction 90 deg: about h2, a horizontal sinusoid
    np.testing.assert_allclose(s[:, [0, 2]], 0.0, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(s[:, 1], math.radians(10) * np.sin(math.pi * t), atol=GEOMETRY_ATOL)


def test_septic_step_has_three_vanishing_derivatives_at_both_ends():
    S = septic_step(np.array([0.0, 1.0, 0.5]))
    np.testing.assert_allclose(S[:, 0], [0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(S[:, 1], [1, 0, 0, 0], atol=1e-15)
    assert S[0, 2] == pytest.approx(0.5)


def test_ramp_joins_the_stepped_target_with_a_continuous_third_derivative():
    V, onset, D = math.radians(20), 0.1, 0.15
    p = ramp_path(V, duration=1.0, onset=onset, transient=D)
    t = np.linspace(0.0, 1.0, 1001)
    _check_jet(p.jet, t)
    for edge in (onset, onset + D):  # no jump in any derivative at the onset or where the eye lands
        before, after = p.jet(np.array([edge - 1e-9])), p.jet(np.array([edge + 1e-9]))
        np.testing.assert_allclose(before, after, atol=1e-5)
    late = t >= p.settled
    np.testing.assert_allclose(p.jet(t)[0][late], p.target(t)[late], atol=GEOMETRY_ATOL)
    # Rashbass's step: the target jumps back by V D / 2, then moves at V
    np.testing.assert_allclose(p.target(np.array([onset]))[0, 1], -V * D / 2, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(p.jet(t)[1][late, 1], V, atol=GEOMETRY_ATOL)
    np.testing.assert_allclose(p.jet(t)[0][t < onset], 0.0, atol=0)


def test_line_target_rests_at_both_ends():
    p = line_target_path([0, 0, 1.0], [0, 0, 0.3], 2.0)
    J = p.jet(np.array([0.0, 2.0]))
    np.testing.assert_allclose(J[0], [[0, 0, 1.0], [0, 0, 0.3]], atol=1e-15)
    np.testing.assert_allclose(J[1:], 0.0, atol=1e-15)
    _check_jet(p.jet, np.linspace(0.025, 1.975, 40))  # inside: the path is not defined beyond its ends


def test_sampled_listing_path_interpolates_with_a_quintic():
    t = np.linspace(0.0, 2.0, 201)
    ref = sine_path(math.radians(10), 0.5, direction=math.radians(30))
    u = ref.jet(t)[0]
    theta = np.linalg.norm(u, axis=-1)
    alpha = np.arctan2(u[:, 1], u[:, 0])
    p = listing_path_from_samples(t, alpha, theta)
    np.testing.assert_allclose(p.jet(t)[0], u, atol=GEOMETRY_ATOL)  # through the samples, across primary
    mid = t[:-1] + 0.005
    np.testing.assert_allclose(p.jet(mid)[1], ref.jet(mid)[1], atol=1e-7)  # velocity between samples [rad/s]
    assert (p.t_start, p.t_end) == (0.0, 2.0)


def test_sampled_paths_refuse_coarse_sampling():
    t = np.linspace(0.0, 2.0, 14)  # 7 samples per cycle of a 0.5 Hz sine
    u = sine_path(math.radians(10), 0.5, direction=0.0).jet(t)[0]
    with pytest.raises(InvalidInput, match=f"too coarsely.*more than {SAMPLING_TOLERANCE_DEG:g} deg"):
        listing_path_from_samples(t, np.zeros(14), u[:, 0])
    points = np.stack([np.sin(3 * t), np.zeros(14), np.ones(14)], -1)
    with pytest.raises(InvalidInput, match="too coarsely"):
        target_path_from_samples(t, points)


@pytest.mark.parametrize("t, theta, match", [
    (np.arange(5.0), np.zeros(5), "at least 12 samples"),
    (np.r_[np.arange(6.0), 5.0, np.arange(7.0, 12.0)], np.zeros(12), "line 8: time must increase strictly"),
    (np.arange(12.0), np.r_[np.zeros(11), np.nan], "line 13: theta must be finite"),
])
def test_sampled_path_bad_input_names_the_line(t, theta, match):
    lines = np.arange(2, 2 + len(t))  # line 1 is the header
    with pytest.raises(InvalidInput, match=match):
        listing_path_from_samples(t, np.zeros(len(t)), theta, lines=lines)


@pytest.mark.parametrize("make, match", [
    (lambda: sine_path(math.radians(10), 0.0), "frequency = 0 is outside"),
    (lambda: sine_path(math.radians(10), -1.0), "frequency = -1 is outside"),
    (lambda: sine_path(math.radians(10), 0.5, duration=0.0), "duration = 0 is outside"),
    (lambda: circle_path(math.radians(60), 0.5), "amplitude = 60 is outside"),
    (lambda: ramp_path(math.radians(20), duration=0.2), "must end before the path does"),
    (lambda: hold_path([0.1, 0.0, 0.01]), "zero torsion"),
    (lambda: sine_path(math.radians(10), 0.5).grid(0.0), "rate = 0 is outside"),
])
def test_path_options_are_checked(make, match):
    with pytest.raises(InvalidInput, match=match):
        make()
