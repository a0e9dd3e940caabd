"""The free duration's bounds of the saccade OCP: the default and the ``duration_bounds`` option."""

import math

import pytest

from eyecontrol import InvalidInput, solve_saccade
from eyecontrol.saccade.solve import free_duration_bounds, reference_duration


def test_default_bounds_are_1_5_times_the_human_duration_within_150_ms():
    assert free_duration_bounds(math.radians(20.0)) == pytest.approx((0.005, 1.5 * 0.065))
    assert free_duration_bounds(math.radians(40.0)) == pytest.approx((0.005, 0.15))  # 1.5 x 109 ms, capped
    assert free_duration_bounds(math.radians(20.0), (0.01, 0.3)) == (0.01, 0.3)
    assert reference_duration(math.radians(20.0)) == pytest.approx(0.065)


@pytest.mark.parametrize("bounds, match", [
    ((0.001, 0.1), r"duration_bounds must satisfy 0.005 <= lo < hi <= 0.5 s, got \(0.001, 0.1\)"),
    ((0.1, 0.05), r"got \(0.1, 0.05\)"),
    ((0.01, 0.6), r"got \(0.01, 0.6\)"),
    ((0.01, float("nan")), "duration_bounds must be finite"),
    (0.1, r"duration_bounds must be two durations \(lo, hi\) in s, got 0.1"),
])
def test_bad_bounds_are_refused_before_any_build(bounds, match):
    with pytest.raises(InvalidInput, match=match):
        solve_saccade(math.radians(20.0), duration_bounds=bounds)
