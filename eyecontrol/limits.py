"""One home for the supported range of every numeric setting.

The API and the command line check their numbers against :data:`RANGES`
before any work starts, so that a number that parses but makes no sense
(``max_iter = 2**63``, ``tol = 1e300``, ``tone = 1e308``) is refused as
input instead of overflowing downstream into a wrong "converged" answer.
Each range is closed unless marked open, and carries its unit and the
reason for its bounds.  Messages print numbers with :func:`fmt`, which keeps
every digit needed to tell the value from the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .errors import InvalidInput

__all__ = ["Range", "RANGES", "THETA_MAX_DEG", "THETA_MAX_LIMIT_DEG", "MAX_FORCE_N", "check", "check_int", "fmt"]

# The physiological oculomotor range; Figure 11 and the paper's simulations stay within it.
THETA_MAX_DEG = 50.0
# Beyond 90 degrees an insertion point can pass its pulley; the half-angle model no longer describes the plant.
THETA_MAX_LIMIT_DEG = 90.0
# A rectus pulls with about 1 N at 30 deg and 2 N in a saccadic pulse; 100 N is far beyond any muscle and
# keeps every product of forces finite (1e308 N would overflow in the torque).
MAX_FORCE_N = 100.0


def fmt(value: float) -> str:
    """A number with every digit it needs (``50.0000001``, not ``50``); integers without a point."""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int):
        return str(value)
    x = float(value)
    if math.isfinite(x) and x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


@dataclass(frozen=True)
class Range:
    """A closed interval ``[lo, hi]`` (``lo_open``/``hi_open`` make an end open) with its unit and reason."""

    lo: float
    hi: float
    unit: str = ""
    why: str = ""
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, x: float) -> bool:
        if not math.isfinite(x) and not (x == math.inf and self.hi == math.inf):
            return False
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below

    def describe(self) -> str:
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        unit = f" {self.unit}" if self.unit else ""
        return f"{left}{fmt(self.lo)}, {fmt(self.hi)}{right}{unit}"


RANGES: dict[str, Range] = {
    # iteration limits: a few hundred suffice everywhere; beyond 10^5 a C int counter could overflow
    "max_iter": Range(1, 100_000, "", "iteration limit"),
    # stopping tolerances [solver unit]: below 1e-16 is below double round-off, above 1e-3 is no answer
    "tol": Range(1e-16, 1e-3, "", "stopping tolerance"),
    # forces, tones and bounds [N]
    "force": Range(0.0, MAX_FORCE_N, "N", "a muscle force"),
    "tone": Range(0.0, MAX_FORCE_N, "N", "a tonic level"),
    "fmin": Range(0.0, MAX_FORCE_N, "N", "a lower force bound"),
    "fmax": Range(0.0, math.inf, "N", "an upper force bound (inf: none)"),
    # rotation angles [deg]
    "theta": Range(0.0, THETA_MAX_DEG, "deg", "the supported oculomotor range"),
    "theta_max": Range(0.0, THETA_MAX_LIMIT_DEG, "deg", "the half-angle model's reach", lo_open=True),
    # saccade grid: fewer than 5 intervals cannot shape a pulse; 1000 already takes minutes and GBs
    "intervals": Range(5, 1000, "", "control intervals"),
    "amplitude": Range(0.0, THETA_MAX_DEG, "deg", "saccade amplitude", lo_open=True),
    "saccade_duration": Range(0.005, 1.0, "s", "saccade duration"),
    "sim_duration": Range(0.0, 60.0, "s", "simulated time", lo_open=True),
    "points": Range(2, 100_000, "", "output samples"),
    # compare: the theta grid's step [deg]; its point count is checked separately
    "step": Range(0.01, THETA_MAX_LIMIT_DEG, "deg", "grid step"),
    # two eyes
    "ipd": Range(0.0, 0.2, "m", "interocular distance", lo_open=True),
    "distance": Range(0.0, 1e12, "m", "target distance", lo_open=True),
    # the vergence that sets active pulleys: a few degrees of divergence (exophoria) to 90 deg, well beyond
    # the 35 deg of the near point (0.10 m); each eye's own range is checked separately
    "vergence": Range(-10.0, 90.0, "deg", "vergence of the pulley setting"),
    "l2_gain": Range(0.0, 1.0, "", "L2 gain (primary-position turn per degree of vergence)"),
    "focal_px": Range(0.0, 1e7, "px", "focal length", lo_open=True),
    "image_px": Range(1.0, 1e6, "px", "image size"),
    "workers": Range(1, 256, "", "worker processes"),
    # saccade costs (eyecontrol.saccade.costs): the drive's noise is white with intensity (k N)^2; k = 1 s^0.5
    # is 1000 % relative SD over 10 ms, far beyond any muscle, and k = 0 would leave no variance to minimise
    "noise_constant": Range(0.0, 1.0, "s^0.5", "signal-dependent noise constant", lo_open=True),
    # the post-saccadic fixation period: 0 is the variance at the saccade's end; fixations last < 1 s
    "fixation_period": Range(0.0, 1.0, "s", "post-saccadic fixation period"),
    # the variance [deg^2] a second of flight is worth: 0 leaves the duration to its bound; 1e6 is a
    # 1000 deg SD for a second, beyond any meaning
    "variance_time_weight": Range(0.0, 1e6, "deg^2/s", "cost of time against variance"),
    # the effort's weight against the normalised jerk (1 at the minimum-jerk optimum): beyond 100 the
    # cost is effort with a trace of jerk
    "effort_weight": Range(0.0, 100.0, "", "effort weight of the min-jerk cost", lo_open=True),
}


def check(name: str, value: Any, what: str | None = None, *, rng: Range | None = None) -> float:
    """``value`` as a float inside ``RANGES[name]`` (or ``rng``), else :class:`InvalidInput`.

    ``what`` names the value in the message (an option such as ``--tol``); ``name`` by default.
    """
    r = rng if rng is not None else RANGES[name]
    label = what or name
    if isinstance(value, bool):
        raise InvalidInput(f"{label} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInput(f"{label} must be a number, got {value!r}") from None
    if not r.contains(x):
        shown = fmt(value) if isinstance(value, (int, float)) else repr(value)
        raise InvalidInput(f"{label} = {shown} is outside the supported range {r.describe()} ({r.why})")
    return x


def check_int(name: str, value: Any, what: str | None = None) -> int:
    """``value`` as an int inside ``RANGES[name]``; a float or bool is refused."""
    label = what or name
    if isinstance(value, bool) or not isinstance(value, (int,)) and not (
            hasattr(value, "__index__") and not isinstance(value, float)):
        raise InvalidInput(f"{label} must be an integer, got {value!r}")
    n = int(value)
    r = RANGES[name]
    if not r.contains(n):
        raise InvalidInput(f"{label} = {n} is outside the supported range {r.describe()} ({r.why})")
    return n
