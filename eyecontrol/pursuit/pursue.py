"""One eye's smooth pursuit, end to end: sample the path, invert the plant's dynamics, verify by simulation.

:func:`pursue` samples a :class:`~eyecontrol.pursuit.paths.ListingPath` at a
rate, checks the path against the eye's range and the rate against the
drives it produces, runs :func:`~eyecontrol.pursuit.dynamic.dynamic_inverse`
and verifies the drives by forward simulation
(:func:`~eyecontrol.pursuit.verify.verify_pursuit`).

**The rate.** Between samples the plant sees the drives interpolated
linearly, so a rate is too low for a path when that interpolation moves the
active states off their planned course by more than
:data:`DRIVE_INTERPOLATION_N`.  Over an interval the interpolation misses a
smooth drive by ``-h^2 N''/12`` on average, estimated from the samples as
``(N_k+1 - 2 N_k + N_k-1) / 12``; eq. (15) passes that miss to the active
state through a first-order lag, so the estimate is the miss filtered with
the faster time constant ``tau_deact`` (the larger response).  It is
measured wherever no muscle reaches or leaves its floor: there the drive
jumps by design.  0.1 mN of active state moves the eye by about 0.004 deg
(measured on a 10 deg, 2 Hz sinusoid: 0.1 mN at 200 Hz tracked within
0.0043 deg, 0.4 mN at 100 Hz strayed 0.018 deg).  Where the drive jumps, the
interpolation across that one interval costs tracking error in proportion
to the interval, which the forward simulation measures: a pursuit that
strays beyond the tolerance is not reported as tracked.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import lfilter

from ..errors import InvalidInput, NotConverged
from ..limits import THETA_MAX_DEG, fmt
from ..params import PlantParams
from ..saccade.holding import REST_TONE_N
from .dynamic import DRIVE_MAX_N, PursuitResult, dynamic_inverse
from .kinematics import listing_kinematics
from .paths import ListingPath, when
from .verify import TRACKING_TOLERANCE_DEG, verify_pursuit

__all__ = ["pursue", "check_range", "check_rate", "raise_if_not_tracked", "DEFAULT_RATE_HZ",
           "DRIVE_INTERPOLATION_N"]

DEFAULT_RATE_HZ = 1000.0
DRIVE_INTERPOLATION_N = 1e-4  # module docstring


def check_range(t: np.ndarray, u: np.ndarray, eye: str | None = None,
                theta_max: float = math.radians(THETA_MAX_DEG)) -> None:
    """:class:`InvalidInput` naming the first time (and the eye) where ``|u|`` passes ``theta_max`` [rad]."""
    theta = np.linalg.norm(u, axis=-1)
    bad = np.flatnonzero(theta > theta_max + 1e-12)
    if bad.size:
        k = int(bad[0])
        who = "the eye" if eye is None else f"the {eye} eye"
        raise InvalidInput(f"{when(t[k])} {who} would have to turn "
                           f"{math.degrees(theta[k]):.4g} deg, beyond its supported range of "
                           f"{fmt(math.degrees(theta_max))} deg")


def check_rate(result: PursuitResult) -> None:
    """:class:`InvalidInput` when the sampling rate is too low for the drives (module docstring)."""
    N, t = result.drive, result.t
    if t.size < 3:
        return
    h = float(np.max(np.diff(t)))
    f = result.face
    smooth = np.all((f[2:] == f[1:-1]) & (f[1:-1] == f[:-2]), axis=-1)
    miss = np.where(smooth[:, None], N[2:] - 2 * N[1:-1] + N[:-2], 0.0) / 12.0
    mp = result.params.linear if result.muscle == "linear" else result.params.hill
    decay = math.exp(-h / min(mp.tau_act, mp.tau_deact))
    lag = np.max(np.abs(lfilter([1.0 - decay], [1.0, -decay], miss, axis=0)), axis=-1)
    k = int(np.argmax(lag))
    if lag[k] > DRIVE_INTERPOLATION_N:
        need = math.sqrt(lag[k] / DRIVE_INTERPOLATION_N) * 1.1 / h  # the miss falls with the square of the rate
        raise InvalidInput(f"a rate of {1.0 / h:.6g} Hz is too low for this path: the drives, interpolated linearly "
                           f"between samples, would move the active states by {lag[k]:.3g} N ({when(t[k + 1])}"
                           f"), more than {fmt(DRIVE_INTERPOLATION_N)} N; "
                           f"use at least {math.ceil(need)} Hz")


def raise_if_not_tracked(result: PursuitResult) -> None:
    """:class:`NotConverged` (with ``result``) when a feasible pursuit's simulation strays beyond the tolerance."""
    tr = result.tracking
    if tr is None or not result.feasible or tr.max_error <= math.radians(TRACKING_TOLERANCE_DEG):
        return
    k = int(np.argmax(tr.error))
    who = "" if result.eye is None else f" of the {result.eye} eye"
    raise NotConverged(f"the forward simulation{who} strays {math.degrees(tr.max_error):.3g} deg from the path "
                       f"{when(tr.t[k])}, more than {fmt(TRACKING_TOLERANCE_DEG)} deg: the "
                       "drives jump where a muscle reaches its floor and the plant sees them interpolated linearly "
                       "between samples; raise the rate", status="not tracked", result=result)


def pursue(path: ListingPath, params: PlantParams | None = None, *, rate: float = DEFAULT_RATE_HZ,
           muscle: str = "linear", floor: float = REST_TONE_N, tone: float = 0.0, fmin: float = 0.0,
           fmax: float = math.inf, drive_max: float = DRIVE_MAX_N, allow_saturation: bool = False,
           verify: bool = True) -> PursuitResult:
    """Drives that make one eye follow ``path``, verified by forward simulation.

    Parameters
    ----------
    path : the eye's path in Listing's plane (:mod:`eyecontrol.pursuit.paths`).
    params : the plant; the paper's by default.
    rate : sampling rate of the drives [Hz] (module docstring).
    muscle, floor, tone, fmin, fmax, drive_max, allow_saturation : as :func:`dynamic_inverse`.
    verify : simulate the drives forward and measure the tracking error.

    Raises
    ------
    InvalidInput
        The path leaves the eye's range (naming the time), or the rate is too low for it.
    Infeasible
        The drives or tensions leave their bounds (naming the time and muscle; see ``allow_saturation``).
    NotConverged
        The simulated eye strays from the path by more than the tracking tolerance.
    """
    t = path.grid(rate)
    jet = path.jet(t)
    check_range(t, jet[0])
    # the drives at the samples are exact whatever the rate: a saturation there is real, so it is reported
    # before the rate is judged (which concerns only the plant's view between samples)
    result = dynamic_inverse(listing_kinematics(t, jet, params or PlantParams()), muscle=muscle, floor=floor,
                             tone=tone, fmin=fmin, fmax=fmax, drive_max=drive_max, allow_saturation=allow_saturation)
    check_rate(result)
    if verify:
        result = verify_pursuit(result, target=path.target, settled=path.settled)
        raise_if_not_tracked(result)
    return result
