"""Measures of a saccade's velocity profile and drive pattern, to compare costs.

Velocity profile (the speed ``|omega|``):

- ``n_peaks``: local maxima of the speed at the nodes whose prominence (the
  height above the higher of the two minima that separate it from a higher
  peak or the ends) is at least ``PEAK_PROMINENCE`` of the peak speed, so that
  round-off ripples at rest do not count.
- ``accel_jump``: the largest change of the mean acceleration between two
  consecutive control intervals, ``max_k |a_k+1 - a_k|`` with ``a_k =
  (v(t_k+1) - v(t_k)) / dt`` on the interval grid [rad/s^2], over the
  interior transitions (all but the first and the last).  For a smooth
  profile it shrinks like ``dt``; a kink (a jump in the acceleration) keeps it
  finite however fine the grid.  The first and last transitions are left out
  because there the plant's fastest modes (inertia over viscosity, 0.3 and
  0.7 ms, below the grid) turn the acceleration on from zero at the onset and
  off to zero on arrival within one interval whatever the drive;
  ``arrival_deceleration`` reports the arrival instead.
- ``jerk_index``: the same, in units of the peak acceleration per interval,
  ``accel_jump K / max_k |a_k|``.  For a smooth profile it converges under
  refinement to ``T max|da/dt| / max|a|`` (``60 / 5.774 = 10.4`` for the
  minimum-jerk profile); across a kink it grows like ``K``.
- ``arrival_deceleration``: the mean deceleration over the last interval as a
  fraction of the peak acceleration: near zero for a gentle landing, of order
  one for an eye braked to rest at full deceleration.
- ``landing_speed``: the speed at ``LANDING_AT = 0.95`` of the duration over
  the peak speed, interpolated on the nodes.  Unlike the two above it does
  not depend on the grid once the grid resolves the profile, so it tells a
  smooth landing from a brake within the last few milliseconds however
  fine the grid: ``30 tau^2 (1 - tau)^2 / 1.875 = 0.036`` for the
  minimum-jerk profile (``tau = 0.95``); an eye that still moves at a third
  of its peak speed 5 % before the end stops in a brake, a kink at the
  landing that the grid draws as a layer one or two intervals wide.

Drive pattern, from the drives averaged over each control interval (exact:
the active state is linear over an interval and the split controls constant):

- the *agonist* is the muscle whose holding drive rises most from start to
  target, the *antagonist* its opposite (lateral-medial, superior-inferior,
  superior-inferior oblique; a muscle without a named opposite, as an imported
  model may have, has as antagonist the muscle whose holding drive falls most);
  both are named by :func:`eyecontrol.names.labels` (the paper's short names
  for its four recti);
- ``pulse_ratio``: the agonist's largest drive over its holding drive at the
  target, and ``pulse_peak_fraction`` when it occurs (fraction of ``T``);
- the *pulse* lasts from the start until the agonist's drive falls below
  half-way between its peak and its holding drive (``pulse_end_fraction``);
- ``antagonist_pulse_ratio``: the antagonist's largest drive during the pulse
  over its holding drive at the start, taken at the end of each interval,
  where the drive of a falling active state is least (the split controls make
  the drive linear within an interval, and a silenced muscle's drive reaches
  zero at the interval's end);
- ``braking_ratio``: the antagonist's largest mean drive after the peak
  velocity over its holding drive at the target (above 1: a braking burst);
- ``zigzag``: the largest step-to-step alternation of any drive (up-down-up
  or down-up-down over three successive interval means: the smallest of the
  three changes), as a fraction of the range of all drives in the saccade.
  A step is a control interval.  Within an interval the drive ``F + P+ - P-``
  follows the active state's linear change, so where the drive falls while
  the active state still rises (a pulse decaying towards its step) the
  sampled drive rises within each interval and drops at its end; that ramp
  is the active state's change over one interval, the representation of
  eq. (15) with constant split controls, and shrinks like ``1 / K``;
  ``drive_ramp`` reports it: the largest change of a drive within one
  interval, as a fraction of the same range.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..errors import InvalidInput
from ..names import labels
from .result import SaccadeResult

__all__ = ["PEAK_PROMINENCE", "LANDING_AT", "ProfileMeasures", "profile_measures", "count_peaks", "acceleration_jump",
           "zigzag"]

PEAK_PROMINENCE = 0.01  # of the peak speed
LANDING_AT = 0.95  # of the duration: where landing_speed is read
# each muscle's antagonist: lateral <-> medial, superior <-> inferior rectus, superior <-> inferior oblique
_OPPOSITE = {"lateral_rectus": "medial_rectus", "medial_rectus": "lateral_rectus",
             "superior_rectus": "inferior_rectus", "inferior_rectus": "superior_rectus",
             "superior_oblique": "inferior_oblique", "inferior_oblique": "superior_oblique"}


@dataclass(frozen=True)
class ProfileMeasures:
    """The measures of one saccade (see the module docstring); accelerations in rad/s^2."""

    n_peaks: int
    accel_jump: float
    jerk_index: float
    arrival_deceleration: float
    landing_speed: float
    agonist: str
    antagonist: str
    pulse_ratio: float
    pulse_peak_fraction: float
    pulse_end_fraction: float
    antagonist_pulse_ratio: float
    braking_ratio: float
    zigzag: float
    drive_ramp: float

    def to_dict(self) -> dict:
        return asdict(self)


def count_peaks(speed: np.ndarray, prominence: float = PEAK_PROMINENCE) -> int:
    """Local maxima of ``speed`` with a prominence of at least ``prominence`` times its maximum."""
    v = np.asarray(speed, dtype=float)
    peak = float(np.max(v)) if v.size else 0.0
    if peak <= 0:
        return 0
    padded = np.concatenate([[-np.inf], v, [-np.inf]])  # a maximum at an end counts too
    from scipy.signal import find_peaks  # here, not at the top: importing scipy.signal costs 0.1-0.4 s per command

    found, _ = find_peaks(padded, prominence=prominence * peak)
    return int(found.size)


def acceleration_jump(speed: np.ndarray, dt: float | np.ndarray) -> tuple[float, float, float]:
    """``(accel_jump, jerk_index, arrival_deceleration)`` of speeds sampled on the interval grid, ``dt``
    apart (one spacing, or one per interval).

    See the module docstring; the first and last of the ``K - 1`` jumps are left out.
    """
    a = np.diff(np.asarray(speed, dtype=float)) / dt
    peak = float(np.max(np.abs(a))) if a.size else 0.0
    if a.size < 4 or peak == 0:
        return 0.0, 0.0, 0.0
    jump = float(np.max(np.abs(np.diff(a))[1:-1]))
    return jump, jump * a.size / peak, float(abs(a[-1]) / peak)


def zigzag(drives: np.ndarray) -> float:
    """The largest step-to-step alternation of the (n, m) interval drives, relative to their range."""
    d = np.diff(np.asarray(drives, dtype=float), axis=0)
    span = float(np.max(drives) - np.min(drives))
    if d.shape[0] < 3 or span == 0:
        return 0.0
    s = np.sign(d)
    alternating = (s[:-2] * s[1:-1] < 0) & (s[1:-1] * s[2:] < 0)
    size = np.minimum(np.minimum(np.abs(d[:-2]), np.abs(d[1:-1])), np.abs(d[2:]))
    return float(np.max(np.where(alternating, size, 0.0)) / span)


def _interval_drives(result: SaccadeResult) -> tuple[np.ndarray, np.ndarray, float]:
    """(K, N) mean drive over each control interval, the drive at each interval's end, and ``drive_ramp``."""
    M, F = result.substeps, result.active_state
    net = result.drive[:-1:M] - F[:-1:M]  # P+ - P- of each interval
    start, end = F[:-1:M], F[M::M]
    mean = 0.5 * (start + end) + net
    span = float(np.max(result.drive) - np.min(result.drive))
    ramp = float(np.max(np.abs(end - start)) / span) if span > 0 else 0.0
    return mean, end + net, ramp


def profile_measures(result: SaccadeResult) -> ProfileMeasures:
    """The velocity-profile and drive-pattern measures of ``result`` (see the module docstring).

    Raises
    ------
    InvalidInput
        ``result`` is not a :class:`SaccadeResult`.
    """
    if not isinstance(result, SaccadeResult):
        raise InvalidInput(f"result must be a SaccadeResult, got {type(result).__name__}")
    K, M, T = result.intervals, result.substeps, result.duration_s
    edges = result.t[::M] / T  # the intervals' ends over the duration (the mesh, eyecontrol.saccade.mesh)
    jump, index, arrival = acceleration_jump(result.speed[::M], np.diff(result.t[::M]))
    mean, end, ramp = _interval_drives(result)
    F = result.active_state  # at rest (the first and last nodes) the active states are the holding drives
    names = list(result.muscles)
    ag = int(np.argmax(F[-1] - F[0]))
    opposite = _OPPOSITE.get(names[ag])
    an = names.index(opposite) if opposite in names else int(np.argmin(F[-1] - F[0]))
    hold_ag, hold_an0, hold_an1 = F[-1, ag], F[0, an], F[-1, an]
    t_mid = 0.5 * (edges[:-1] + edges[1:])
    k_peak = int(np.argmax(mean[:, ag]))
    half = 0.5 * (mean[k_peak, ag] + hold_ag)
    below = np.flatnonzero(mean[k_peak:, ag] < half)
    k_end = k_peak + int(below[0]) if below.size else K  # the first interval below half-way ends the pulse
    after = t_mid >= result.acceleration_fraction
    return ProfileMeasures(
        n_peaks=count_peaks(result.speed),
        accel_jump=jump,
        jerk_index=index,
        arrival_deceleration=arrival,
        landing_speed=float(np.interp(LANDING_AT * T, result.t, result.speed) / np.max(result.speed)),
        agonist=labels(names)[ag],
        antagonist=labels(names)[an],
        pulse_ratio=float(mean[k_peak, ag] / hold_ag),
        pulse_peak_fraction=float(t_mid[k_peak]),
        pulse_end_fraction=float(edges[k_end]),
        antagonist_pulse_ratio=float(np.max(end[:max(k_end, 1), an]) / hold_an0),
        braking_ratio=float(np.max(mean[after, an]) / hold_an1) if np.any(after) else float("nan"),
        zigzag=zigzag(mean),
        drive_ramp=ramp,
    )
