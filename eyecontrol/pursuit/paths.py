"""Paths to pursue: an eye's Listing orientation, or a 3-D target, against time, with exact derivatives.

The drives of a pursuit need the path's third time derivative: eq. (10)
gives the torque from the angular acceleration, and eq. (15) needs the
rate of the active state, which follows the rate of the torque.  So a path
here is a *jet*: a function of time that returns the value and its first
three time derivatives exactly, ``(4, T, 3)``.

- :class:`ListingPath`: one eye's rotation vector ``u(t)`` in Listing's plane
  (eq. 41, ``u = theta v``, ``v = (cos alpha, sin alpha, 0)``) [rad, rad/s, ...].
  The rotation vector is smooth where ``(alpha, theta)`` is not (alpha jumps
  when the eye crosses primary position), so paths are written in ``u``.
- :class:`TargetPath`: a target point in the head frame [m, m/s, ...]
  (:mod:`eyecontrol.binocular.head`).

Built-in paths (analytic jets): :func:`sine_path`, :func:`circle_path`,
:func:`ramp_path` (Rashbass's step-ramp), :func:`hold_path`, and the target
paths :func:`line_target_path` and :func:`cyclopean_target_path`.  Sampled
paths (a CSV) are interpolated by quintic splines (:func:`listing_path_from_samples`,
:func:`target_path_from_samples`), whose third derivative is continuous
(scipy's ``make_interp_spline``, k = 5, not-a-knot ends).  A sampling too
coarse (or too noisy) for the motion it implies is refused: the spline
through every other sample must reproduce the samples it left out to
:data:`SAMPLING_TOLERANCE_DEG`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import make_interp_spline

from ..errors import InvalidInput
from ..geometry import listing_axis
from ..limits import RANGES, check, fmt
from .kinematics import gaze_jet

__all__ = [
    "ListingPath",
    "TargetPath",
    "SAMPLING_TOLERANCE_DEG",
    "MIN_SAMPLES",
    "RASHBASS_REFERENCE",
    "sine_path",
    "circle_path",
    "ramp_path",
    "hold_path",
    "line_target_path",
    "cyclopean_target_path",
    "listing_path_from_samples",
    "target_path_from_samples",
    "septic_step",
    "when",
]

Jet = Callable[[np.ndarray], np.ndarray]  # t (T,) -> (4, T, 3): value and three time derivatives

# A quintic through every other sample must land within this of the samples it skipped [deg]: the
# pursuit's tracking tolerance.  The spline through all samples is then about 2^6 = 64 times closer.
SAMPLING_TOLERANCE_DEG = 0.01
MAX_SAMPLES = int(RANGES["points"].hi)  # the supported output samples
MIN_SAMPLES = 12  # a quintic needs 6 points; the sampling check builds one from every other sample
RASHBASS_REFERENCE = ("Rashbass, C. (1961). The relationship between saccadic and smooth tracking eye "
                      "movements. J. Physiol. 159:326-338")


@dataclass(frozen=True)
class ListingPath:
    """One eye's rotation vector in Listing's plane against time, with exact derivatives.

    Attributes
    ----------
    name : what the path is ("sine", "circle", "ramp", "hold", "samples").
    jet : ``t (T,) -> (4, T, 3)``: ``u``, ``du/dt``, ``d2u/dt2``, ``d3u/dt3`` [rad, rad/s, rad/s^2, rad/s^3].
    t_start, t_end : the time span the path is defined on [s].
    target : for a step-ramp, ``t -> (T, 3)`` the stepped target's rotation vector, which the eye
        cannot follow through the step; None when the eye follows the path itself.
    settled : the time [s] from which the eye's path equals ``target`` (the end of the step's
        transient); None without a target.
    """

    name: str
    jet: Jet
    t_start: float
    t_end: float
    target: Callable[[np.ndarray], np.ndarray] | None = None
    settled: float | None = None

    def grid(self, rate: float) -> np.ndarray:
        """Equally spaced sample times from ``t_start`` to ``t_end``, at least ``rate`` [Hz]."""
        return _grid(self.t_start, self.t_end, rate)


@dataclass(frozen=True)
class TargetPath:
    """A target point in the head frame against time, with exact derivatives.

    Attributes
    ----------
    name : what the path is.
    jet : ``t (T,) -> (4, T, 3)``: position and three derivatives [m, m/s, m/s^2, m/s^3].
    t_start, t_end : the time span [s].
    """

    name: str
    jet: Jet
    t_start: float
    t_end: float

    def grid(self, rate: float) -> np.ndarray:
        """Equally spaced sample times from ``t_start`` to ``t_end``, at least ``rate`` [Hz]."""
        return _grid(self.t_start, self.t_end, rate)


def when(t: float) -> str:
    """``"at t = 0.941 s"``: a sample's time in a message."""
    return f"at t = {float(t):.6g} s"


def _grid(t0: float, t1: float, rate: float) -> np.ndarray:
    """Equally spaced times from t0 to t1, at least ``rate`` per second (the span in whole intervals)."""
    rate = check("rate", rate, "rate")
    n = max(1, math.ceil((t1 - t0) * rate - 1e-9))  # intervals
    if n + 1 > MAX_SAMPLES:
        raise InvalidInput(f"{n + 1} samples ({fmt(t1 - t0)} s at {fmt(rate)} Hz) exceed the supported "
                           f"{MAX_SAMPLES}; lower the rate or shorten the path")
    return np.linspace(t0, t1, n + 1)


def _times(t: ArrayLike) -> np.ndarray:
    return np.atleast_1d(np.asarray(t, dtype=float))


def _along(axis: np.ndarray, scalar_jet: np.ndarray) -> np.ndarray:
    """(4, T, 3): a scalar jet (4, T) along a fixed unit axis (3,)."""
    return scalar_jet[:, :, None] * axis[None, None, :]


def _angle(name: str, value: float, what: str) -> float:
    """``value`` [rad or rad/s], checked in degrees against ``RANGES[name]`` (to 9 decimals: no round-trip noise)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(f"{what} must be a number, got {value!r}") from None
    check(name, round(math.degrees(x), 9) if math.isfinite(x) else x, what)
    return x


def _duration(duration: float) -> float:
    return check("pursuit_duration", duration, "duration")


def sine_path(amplitude: float, frequency: float, direction: float = math.pi / 2,
              duration: float = 4.0) -> ListingPath:
    """``u(t) = amplitude sin(2 pi frequency t) v(direction)``: a sinusoid about a fixed Listing axis.

    Parameters
    ----------
    amplitude : peak rotation [rad] (> 0, within the 50 deg range).
    frequency : [Hz] (> 0).
    direction : alpha of the axis ``v`` [rad] (eq. 41): pi/2 (the default) rotates about ``h2``,
        a horizontal sinusoid; 0 rotates about ``h1``, a vertical one.
    duration : [s].
    """
    A = _angle("pursuit_amplitude", amplitude, "amplitude")
    f = check("frequency", frequency, "frequency")
    T = _duration(duration)
    v = listing_axis(float(direction))
    w = 2 * math.pi * f

    def jet(t: ArrayLike) -> np.ndarray:
        p = w * _times(t)
        s, c = np.sin(p), np.cos(p)
        return _along(v, A * np.stack([s, w * c, -w**2 * s, -w**3 * c]))

    return ListingPath("sine", jet, 0.0, T)


def circle_path(radius: float, frequency: float, direction: float = 0.0, duration: float = 4.0) -> ListingPath:
    """``u(t) = radius v(direction + 2 pi frequency t)``: the gaze circles primary position at a fixed eccentricity.

    Listing's law holds in flight: the rotation vectors stay in Listing's plane,
    and the angular velocity in the half-angle plane.

    Parameters
    ----------
    radius : eccentricity theta [rad]; frequency : turns per second [Hz] (> 0, counter-clockwise in alpha);
    direction : alpha at t = 0 [rad]; duration : [s].
    """
    A = _angle("pursuit_amplitude", radius, "amplitude")
    f = check("frequency", frequency, "frequency")
    T = _duration(duration)
    w = 2 * math.pi * f
    a0 = float(direction)

    def jet(t: ArrayLike) -> np.ndarray:
        p = a0 + w * _times(t)
        c, s, z = np.cos(p), np.sin(p), np.zeros_like(p)
        return A * np.stack([np.stack([c, s, z], -1), w * np.stack([-s, c, z], -1),
                             -w**2 * np.stack([c, s, z], -1), w**3 * np.stack([s, -c, z], -1)])

    return ListingPath("circle", jet, 0.0, T)


def septic_step(tau: np.ndarray) -> np.ndarray:
    """(4, ...) the step ``S = 35 t^4 - 84 t^5 + 70 t^6 - 20 t^7`` on [0, 1] and its first three derivatives in t.

    S rises from 0 to 1 with zero first, second and third derivatives at both
    ends, so a blend through it keeps a path's third derivative continuous.
    Outside [0, 1] it is 0 or 1.
    """
    x = np.clip(tau, 0.0, 1.0)
    inside = (tau > 0) & (tau < 1)
    S = x**4 * (35 - 84 * x + 70 * x**2 - 20 * x**3)
    d1 = 140 * x**3 * (1 - x) ** 3
    d2 = 420 * x**2 * (1 - x) ** 2 * (1 - 2 * x)
    d3 = 840 * x * (1 - x) * (1 - 5 * x + 5 * x**2)
    return np.stack([S, np.where(inside, d1, 0.0), np.where(inside, d2, 0.0), np.where(inside, d3, 0.0)])


def _onset_profile(t: np.ndarray, onset: float, transient: float, speed: float) -> np.ndarray:
    """(4, T) the eye's displacement that accelerates from rest to ``speed`` through ``septic_step``.

    ``e' = speed S((t - onset) / D)``, so ``e = speed D G(tau)`` with
    ``G = int_0^tau S = 7 t^5 - 14 t^6 + 10 t^7 - 5/2 t^8`` (G(1) = 1/2) during the
    transient and ``speed (t - onset) - speed D / 2`` after it.
    """
    D = transient
    tau = (t - onset) / D
    x = np.clip(tau, 0.0, 1.0)
    G = x**5 * (7 - 14 * x + 10 * x**2 - 2.5 * x**3)
    S = septic_step(tau)
    after = tau >= 1
    e = np.where(after, speed * (t - onset) - speed * D / 2, speed * D * G)
    return np.stack([e, speed * S[0], speed * S[1] / D, speed * S[2] / D**2])


def ramp_path(velocity: float, direction: float = math.pi / 2, duration: float = 1.0, *,
              onset: float = 0.1, transient: float = 0.15) -> ListingPath:
    """Rashbass's step-ramp: the target steps back, then moves at constant velocity; the eye joins it smoothly.

    The target holds at primary until ``onset``, then steps by ``-s`` and moves
    at ``velocity`` along the Listing axis ``v(direction)``:
    ``u_T = v (-s + velocity (t - onset))``.  No eye can follow a step, so the
    eye's path (the one the drives make it follow) takes it by a smooth
    pursuit onset instead of a saccade: it starts from rest at ``onset`` and
    accelerates to ``velocity`` over ``transient`` through :func:`septic_step`,
    with a continuous third derivative.  The step is Rashbass's: with
    ``s = velocity transient / 2`` the eye then lands exactly on the ramp, with
    the target's velocity, without a catch-up saccade (Rashbass 1961, see
    :data:`RASHBASS_REFERENCE`).  From ``onset + transient`` on (``settled``)
    the eye's path is the target's.

    Parameters
    ----------
    velocity : ramp speed [rad/s] (> 0); direction : alpha of the axis [rad] (pi/2: horizontal).
    duration : [s]; onset : the step's time [s]; transient : the pursuit onset's duration [s].
    """
    V = _angle("pursuit_velocity", velocity, "velocity")
    T = _duration(duration)
    onset = check("ramp_onset", onset, "onset")
    D = check("ramp_transient", transient, "transient")
    if onset + D >= T:
        raise InvalidInput(f"the step at {fmt(onset)} s and its {fmt(D)} s transient must end before the path "
                           f"does ({fmt(T)} s); lengthen the duration")
    v = listing_axis(float(direction))

    def jet(t: ArrayLike) -> np.ndarray:
        return _along(v, _onset_profile(_times(t), onset, D, V))

    def target(t: ArrayLike) -> np.ndarray:
        t = _times(t)
        return np.where((t >= onset)[:, None], (V * (t - onset) - V * D / 2)[:, None] * v, 0.0)

    return ListingPath("ramp", jet, 0.0, T, target=target, settled=onset + D)


def hold_path(rotation_vector: ArrayLike, duration: float = 1.0) -> ListingPath:
    """A constant orientation: the eye held at rest at a Listing rotation vector [rad] (torsion 0)."""
    u = np.asarray(rotation_vector, dtype=float)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or u[2] != 0.0:
        raise InvalidInput(f"a held orientation must be a Listing rotation vector (3 finite numbers, zero "
                           f"torsion) [rad], got {u.tolist()}")
    check("theta", math.degrees(float(np.linalg.norm(u))), "theta")
    T = _duration(duration)

    def jet(t: ArrayLike) -> np.ndarray:
        n = _times(t).size
        out = np.zeros((4, n, 3))
        out[0] = u
        return out

    return ListingPath("hold", jet, 0.0, T)


def line_target_path(start: ArrayLike, end: ArrayLike, duration: float = 2.0, *, hold: float = 0.0) -> TargetPath:
    """A target moving along a straight line from ``start`` to ``end`` [m, head frame], from rest to rest.

    ``T(t) = start + (end - start) S((t - hold) / (duration - 2 hold))`` with
    :func:`septic_step`: it rests ``hold`` seconds at each end and its third
    derivative is continuous.  From 1 m to 0.3 m on the midline it is a
    target moving in depth.
    """
    p0, p1 = (np.asarray(p, dtype=float) for p in (start, end))
    if p0.shape != (3,) or p1.shape != (3,) or not (np.all(np.isfinite(p0)) and np.all(np.isfinite(p1))):
        raise InvalidInput(f"start and end must be points (x, y, z) [m], got {p0.tolist()} and {p1.tolist()}")
    T = _duration(duration)
    hold = float(hold)
    if not (math.isfinite(hold) and 0.0 <= hold < T / 2):
        raise InvalidInput(f"hold must lie in [0, duration / 2) = [0, {fmt(T / 2)}) s, got {hold!r}")
    D = T - 2 * hold
    d = p1 - p0

    def jet(t: ArrayLike) -> np.ndarray:
        S = septic_step((_times(t) - hold) / D) * (D ** -np.arange(4.0))[:, None]
        out = S[:, :, None] * d
        out[0] += p0
        return out

    return TargetPath("line", jet, 0.0, T)


def cyclopean_target_path(path: ListingPath, distance: float) -> TargetPath:
    """The target ``distance [m] * R(u(t)) h3``: a point that a cyclopean eye at the head origin follows along ``path``.

    Under Listing's law the gaze of ``u = theta v`` is ``R h3``
    (:func:`eyecontrol.geometry.gaze_direction`); its derivatives follow by
    exact automatic differentiation (:func:`eyecontrol.pursuit.kinematics.propagate`).
    """
    dist = check("distance", distance, "distance")
    return TargetPath(f"{path.name} at {fmt(dist)} m", lambda t: dist * gaze_jet(path.jet(t)), path.t_start,
                      path.t_end)


# --------------------------------------------------------------------------- sampled paths
def _check_times(t: np.ndarray, lines: ArrayLike | None) -> None:
    where = (lambda k: f"line {int(np.asarray(lines)[k])}") if lines is not None else (lambda k: f"sample {k}")
    if t.ndim != 1 or t.size < MIN_SAMPLES:
        raise InvalidInput(f"a sampled path needs at least {MIN_SAMPLES} samples (a quintic spline, and a check "
                           f"of its sampling), got {t.size}")
    if not np.all(np.isfinite(t)):
        k = int(np.argmin(np.isfinite(t)))
        raise InvalidInput(f"{where(k)}: t_s must be finite, got {t[k]!r}")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise InvalidInput(f"{where(k)}: time must increase strictly: t_s = {fmt(float(t[k]))} does not follow "
                           f"{fmt(float(t[k - 1]))}")
    if t[-1] - t[0] > 60.0:
        raise InvalidInput(f"the samples span {fmt(float(t[-1] - t[0]))} s; at most 60 s are supported")


def _spline_jet(t: np.ndarray, values: np.ndarray) -> Jet:
    spline = make_interp_spline(t, values, k=5)

    def jet(s: ArrayLike) -> np.ndarray:
        s = _times(s)
        return np.stack([spline(s, nu) for nu in range(4)])

    return jet


def _sampling_error(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The miss of the quintic through the even samples at the odd ones (interior: it does not extrapolate)."""
    half = make_interp_spline(t[::2], values[::2], k=5)
    odd = np.arange(1, t.size - 1, 2)
    return values[odd] - half(t[odd])


def _refuse_coarse(t: np.ndarray, angle_miss_deg: np.ndarray, lines: ArrayLike | None) -> None:
    worst = int(np.argmax(angle_miss_deg))
    if angle_miss_deg[worst] > SAMPLING_TOLERANCE_DEG:
        k = 2 * worst + 1
        where = f" (line {int(np.asarray(lines)[k])})" if lines is not None else ""
        raise InvalidInput(
            f"the path is sampled too coarsely (or is too noisy) for the motion it implies: a quintic spline "
            f"through every other sample misses the sample {when(t[k])}{where} by "
            f"{angle_miss_deg[worst]:.3g} deg, more than {fmt(SAMPLING_TOLERANCE_DEG)} deg; sample it more densely "
            "or smooth it first")


def listing_path_from_samples(t: ArrayLike, alpha: ArrayLike, theta: ArrayLike, *,
                              lines: ArrayLike | None = None) -> ListingPath:
    """One eye's path from samples of its Listing orientation ``(alpha, theta)`` [rad] at times ``t`` [s].

    The rotation vectors ``u = theta v(alpha)`` are interpolated by a quintic
    spline (module docstring).  ``lines`` (the samples' line numbers in a file)
    name the offending line in messages.

    Raises
    ------
    InvalidInput
        Too few samples, non-finite values, time not strictly increasing, an
        orientation beyond the supported range, or a sampling too coarse for the motion.
    """
    t = np.asarray(t, dtype=float)
    a, th = np.broadcast_arrays(np.asarray(alpha, dtype=float), np.asarray(theta, dtype=float))
    _check_times(t, lines)
    if a.shape != t.shape:
        raise InvalidInput(f"alpha and theta must have one value per sample time ({t.size}), got {a.shape}")
    for name, x in (("alpha", a), ("theta", th)):
        if not np.all(np.isfinite(x)):
            k = int(np.argmin(np.isfinite(x)))
            where = f"line {int(np.asarray(lines)[k])}" if lines is not None else f"sample {k}"
            raise InvalidInput(f"{where}: {name} must be finite, got {x[k]!r}")
    u = listing_axis(a) * th[:, None]
    miss = _sampling_error(t, u[:, :2])
    _refuse_coarse(t, np.rad2deg(np.linalg.norm(miss, axis=-1)), lines)
    spline = _spline_jet(t, u[:, :2])

    def jet(s: ArrayLike) -> np.ndarray:
        j = spline(s)
        return np.concatenate([j, np.zeros(j.shape[:-1] + (1,))], axis=-1)  # zero torsion: Listing's plane

    return ListingPath("samples", jet, float(t[0]), float(t[-1]))


def target_path_from_samples(t: ArrayLike, points: ArrayLike, *, lines: ArrayLike | None = None) -> TargetPath:
    """A target path from samples of its position (T, 3) [m, head frame] at times ``t`` [s].

    Interpolated by a quintic spline in each coordinate; the sampling check
    measures the spline's miss as the angle it subtends from the head origin.
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(points, dtype=float)
    _check_times(t, lines)
    if p.shape != (t.size, 3):
        raise InvalidInput(f"points must be (x, y, z) per sample time, shape ({t.size}, 3), got {p.shape}")
    if not np.all(np.isfinite(p)):
        k = int(np.argmin(np.all(np.isfinite(p), axis=-1)))
        where = f"line {int(np.asarray(lines)[k])}" if lines is not None else f"sample {k}"
        raise InvalidInput(f"{where}: the target's coordinates must be finite, got {p[k].tolist()}")
    miss = _sampling_error(t, p)
    odd = np.arange(1, t.size - 1, 2)
    dist = np.maximum(np.linalg.norm(p[odd], axis=-1), 1e-300)
    _refuse_coarse(t, np.rad2deg(np.linalg.norm(miss, axis=-1) / dist), lines)
    return TargetPath("samples", _spline_jet(t, p), float(t[0]), float(t[-1]))
