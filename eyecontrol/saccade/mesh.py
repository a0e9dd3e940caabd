"""The saccade OCP's time mesh: where its control intervals lie in ``[0, T]``.

- ``"uniform"`` (the effort and min-jerk costs'): ``K`` equal intervals.
- ``"landing"`` (the variance costs'): the last ``LANDING_SPAN`` of the
  duration, the landing, is cut into ``LANDING_SHARE`` of the intervals, the
  rest of the saccade into the others, each part uniformly.

Why the landing.  A variance cost ends its saccades with a brake of a few
milliseconds: the agonist holds its active state until the last ~5 % of the
duration, then its drive drops and the eye stops (40 deg: from 270 deg/s to
rest in about 4 ms), since noise in the drives matters most just before the
fixation whose variance is the cost.  On a uniform mesh that brake is
resolved by two or three intervals, and the whole saccade adapts to how
finely: tying the controls of pairs of intervals in the last 4 % of a
100-interval, 40 deg min-variance+time saccade (so that the landing is as
coarse as on 50 intervals) moves its peak velocity from 512.1 to 518.7
deg/s, nearly all of the 518.9 that 50 uniform intervals give; tying them
pairwise in 0-25 %, 25-60 % or 60-90 % of the duration moves it by at most
0.03 %.  Refinement then converges slowly: 518.9, 512.1, 509.3 and 508.7
deg/s on 50, 100, 200 and 400 uniform intervals.  Graded meshes of this kind
are the usual remedy in direct transcription (Betts, "Practical Methods for
Optimal Control and Estimation Using Nonlinear Programming", SIAM 2010,
ch. 4.7, refines the mesh where the discretisation error concentrates).

What it does not resolve: the brake itself.  The eye decelerates hardest at
0.98-0.99 of the duration and comes to rest with a last agonist burst in a
layer that thins with the grid, on either mesh (its steepest point at 0.979,
0.990, 0.995 and 0.9975 of a 5 deg saccade's duration on 50, 100, 200 and
400 intervals), so a velocity profile's jerk index keeps growing under
refinement there, while its speed at 0.95 T (``landing_speed``) stays put
(:mod:`eyecontrol.saccade.costs`, the calibration notes).

The integration substeps of an interval are equal, so a step's length is
``T`` times its fraction of the duration (:func:`step_fractions`).
"""

from __future__ import annotations

import numpy as np

from ..validation import check_choice

__all__ = ["MESHES", "LANDING_SPAN", "LANDING_SHARE", "interval_fractions", "step_fractions", "node_fractions"]

MESHES = ("uniform", "landing")
LANDING_SPAN = 0.1  # the landing: the last tenth of the duration ...
LANDING_SHARE = 0.25  # ... gets a quarter of the intervals (2.5 times as fine as a uniform mesh there)


def interval_fractions(mesh: str, intervals: int) -> np.ndarray:
    """(K,) each interval's fraction of the duration (they sum to 1)."""
    K = int(intervals)
    if check_choice("mesh", mesh, MESHES) == "uniform":
        return np.full(K, 1.0 / K)
    n_end = min(max(1, round(LANDING_SHARE * K)), K - 1)
    return np.r_[np.full(K - n_end, (1.0 - LANDING_SPAN) / (K - n_end)), np.full(n_end, LANDING_SPAN / n_end)]


def step_fractions(mesh: str, intervals: int, substeps: int) -> np.ndarray:
    """(K M,) each integration step's fraction of the duration."""
    return np.repeat(interval_fractions(mesh, intervals) / substeps, substeps)


def node_fractions(mesh: str, intervals: int, substeps: int) -> np.ndarray:
    """(K M + 1,) the nodes' times over the duration, from 0 to 1."""
    if mesh == "uniform":
        return np.linspace(0.0, 1.0, intervals * substeps + 1)
    t = np.concatenate([[0.0], np.cumsum(step_fractions(mesh, intervals, substeps))])
    t[-1] = 1.0
    return t
