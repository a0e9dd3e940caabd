"""The binocular main sequence: saccades between depth planes over a grid or a list of targets.

A grid is given from a start point by version amplitudes ``A`` (along the
version direction ``direction``: 0 towards ``+h1``, the subject's left, 90 up)
and vergence changes ``dV``: the target is the point whose lines of sight have
the version (:mod:`eyecontrol.binocular.motion`, the bisector of the lines of
sight) ``version(start) + A (cos direction, sin direction)`` in (azimuth,
elevation) and the vergence ``vergence(start) + dV``.  Each row reports the
measured version and vergence changes, the duration and the peaks of the
version speed and of the vergence velocity.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..binocular.head import Head
from ..binocular.motion import binocular_motion
from ..binocular.rules import L2_GAIN_DEFAULT
from ..binocular.targets import NEAR_POINT_M, check_targets, lines_of_sight, target_from_version
from ..errors import EyeControlError, InvalidInput
from ..limits import RANGES
from ..results import SolveResult, to_jsonable
from ..validation import float_array
from .binocular import binocular_endpoints, check_eyes, solve_binocular_saccade
from .binocular_result import BinocularSaccadeResult

__all__ = ["COLUMNS", "LABELS", "DepthSequenceResult", "depth_grid", "depth_sequence", "row_of", "target_labels"]

COLUMNS = ("version_amplitude_deg", "vergence_change_deg", "x_m", "y_m", "z_m", "duration_s",
           "peak_version_velocity_deg_s", "peak_version_time_s", "peak_vergence_velocity_deg_s",
           "peak_vergence_time_s", "left_amplitude_deg", "right_amplitude_deg", "left_peak_velocity_deg_s",
           "right_peak_velocity_deg_s", "status", "iterations", "solve_time_s")
LABELS = COLUMNS[:2]  # the row's label: the version amplitude and the vergence change [deg]


def _sight(head: Head, point: np.ndarray) -> tuple[np.ndarray, float]:
    s = lines_of_sight(head, point)
    m = binocular_motion(s["left"], s["right"])
    return m.version, float(m.vergence)


def _target(head: Head, version: np.ndarray, vergence: float) -> np.ndarray:
    """The point whose lines of sight have this version (bisector) and vergence [rad]."""
    aim = np.array(version, dtype=float)  # the head-origin direction, corrected towards the bisector's
    d_far = RANGES["distance"].hi
    for _ in range(50):
        lo, hi = math.log(NEAR_POINT_M), math.log(min(d_far, 1e6))
        for _ in range(60):  # vergence falls with distance along a ray
            mid = 0.5 * (lo + hi)
            if _sight(head, target_from_version(*aim, math.exp(mid)))[1] > vergence:
                lo = mid
            else:
                hi = mid
        point = target_from_version(*aim, math.exp(0.5 * (lo + hi)))
        seen, v = _sight(head, point)
        miss = version - seen
        aim = aim + miss
        if np.max(np.abs(miss)) < 1e-13 and abs(v - vergence) < 1e-12:
            return point
    raise InvalidInput(f"no point has version {np.degrees(version).round(6).tolist()} deg and vergence "
                       f"{math.degrees(vergence):.6g} deg between the near point {NEAR_POINT_M:g} m and 1e6 m")


def depth_grid(start: ArrayLike, amplitudes: Sequence[float], vergence_changes: Sequence[float],
               head: Head | None = None, direction: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Targets (n, 3) [m] of the version-by-vergence grid (module docstring) and its (n, 2) [rad] labels.

    ``amplitudes`` [rad] >= 0 and ``vergence_changes`` [rad] are crossed, amplitudes outermost.

    Raises
    ------
    InvalidInput
        Non-finite values, a negative amplitude, an empty list, a start or grid point
        that cannot be fixated (too near, behind, diverging lines of sight).
    """
    head = head if head is not None else Head()
    a = float_array("amplitudes", amplitudes, " [rad]").ravel()
    dv = float_array("vergence_changes", vergence_changes, " [rad]").ravel()
    if a.size == 0 or dv.size == 0 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(dv))):
        raise InvalidInput("the grid needs non-empty lists of finite version amplitudes and vergence changes")
    if np.any(a < 0) or not math.isfinite(direction):
        raise InvalidInput(f"version amplitudes must be >= 0 (the direction sets the sign), got "
                           f"{np.degrees(a).tolist()} deg")
    version0, vergence0 = _sight(head, check_targets(head, start, name="start"))
    step = np.array([math.cos(direction), math.sin(direction)])
    labels = np.array([(x, y) for x in a for y in dv])
    targets = []
    for x, y in labels:
        if vergence0 + y <= 0:
            raise InvalidInput(f"a vergence change of {math.degrees(y):g} deg from {math.degrees(vergence0):.4g} deg "
                               "would make the lines of sight diverge")
        targets.append(_target(head, version0 + x * step, vergence0 + y))
    return np.array(targets), labels


def target_labels(head: Head, start: ArrayLike, targets: ArrayLike) -> np.ndarray:
    """(n, 2) [rad]: each target's version amplitude (the angular distance between the versions, in
    (azimuth, elevation)) and vergence change from ``start``, on the lines of sight.

    Raises
    ------
    InvalidInput
        A start or target that cannot be fixated.
    """
    version0, vergence0 = _sight(head, check_targets(head, start, name="start"))
    out = []
    for p in np.atleast_2d(check_targets(head, targets, name="target")):
        version, vergence = _sight(head, p)
        out.append((math.hypot(*(version - version0)), vergence - vergence0))
    return np.array(out, dtype=float).reshape(-1, 2)


@dataclass(kw_only=True)
class DepthSequenceResult(SolveResult):
    """Binocular saccades from one start to many targets.

    Attributes
    ----------
    start : (3,) [m]; targets : (n, 3) [m]; labels : (n, 2) the requested version amplitude and
        vergence change [rad] (for a list of targets, :func:`target_labels`).
    iterations : (n,) int, IPOPT's iterations per saccade (as :class:`~eyecontrol.saccade.MainSequenceResult`).
    saccades : the :class:`BinocularSaccadeResult` of each target.
    """

    start: np.ndarray
    targets: np.ndarray
    labels: np.ndarray
    saccades: list[BinocularSaccadeResult] = field(repr=False)

    def rows(self) -> list[dict[str, Any]]:
        """One row per target (:data:`COLUMNS`), in degrees."""
        return [dict(zip(COLUMNS, row_of(r, lab))) for r, lab in zip(self.saccades, self.labels)]

    def to_dict(self) -> dict[str, Any]:
        out = to_jsonable({k: getattr(self, k) for k in ("status", "converged", "solver", "iterations",
                                                          "build_time_s", "solve_time_s", "residual", "start",
                                                          "targets", "labels")})
        out["rows"] = self.rows()
        return out


def row_of(r: BinocularSaccadeResult, label: ArrayLike) -> list[Any]:
    """The :data:`COLUMNS` of one saccade; ``label`` = (version amplitude, vergence change) [rad]."""
    amp, dv = (float(x) for x in np.asarray(label, dtype=float).reshape(2))
    deg = math.degrees
    return [deg(amp), deg(dv), *(float(x) for x in r.target), r.duration_s, deg(r.peak_version_velocity),
            r.peak_version_time_s, deg(r.peak_vergence_velocity), r.peak_vergence_time_s, deg(r.left.amplitude),
            deg(r.right.amplitude), deg(r.left.peak_velocity), deg(r.right.peak_velocity), r.status, r.iterations,
            r.solve_time_s]


def depth_sequence(
    start: ArrayLike,
    targets: ArrayLike,
    head: Head | None = None,
    *,
    labels: ArrayLike | None = None,
    rule: str = "listing",
    pulleys: str | None = None,
    l2_gain: float = L2_GAIN_DEFAULT,
    intervals: int = 100,
    muscle: str = "linear",
    weights: Mapping[str, float] | None = None,
    warm: bool = True,
    progress: Callable[[int, BinocularSaccadeResult], None] | None = None,
) -> DepthSequenceResult:
    """Free-time binocular saccades from ``start`` to each of ``targets`` (n, 3) [m], in order.

    Each solve is warm-started from the previous one (``warm``).  ``labels`` (n, 2)
    name the rows (see :func:`depth_grid`); :func:`target_labels` by default.  The other
    arguments are those of :func:`eyecontrol.saccade.solve_binocular_saccade`.  The command
    line's ``depth-sequence`` solves each target on its own instead, on the sweep runner
    (:mod:`eyecontrol.saccade.depth_sweep`).

    Raises
    ------
    InvalidInput
        Bad targets (before any solve: every target is checked first); eyes other than the paper's
        four recti under L2 on fixed pulleys (:func:`eyecontrol.saccade.binocular.check_eyes`).
    NotConverged, Infeasible
        A saccade failed; ``.result`` holds the finished part of the sequence.
    """
    head = check_eyes(head if head is not None else Head(), rule, pulleys)
    pts = np.atleast_2d(check_targets(head, targets, name="target"))
    if pts.ndim != 2 or len(pts) == 0:
        raise InvalidInput(f"targets must be a non-empty list of (x, y, z) points, got shape {pts.shape}")
    lab = target_labels(head, start, pts) if labels is None else np.asarray(labels, dtype=float).reshape(len(pts), 2)
    options = dict(rule=rule, pulleys=pulleys, l2_gain=l2_gain, intervals=intervals, muscle=muscle, weights=weights)
    for p in pts:  # every target, before the first solve
        binocular_endpoints(head, start, p, rule, pulleys, l2_gain)
    done: list[BinocularSaccadeResult] = []
    t0 = time.perf_counter()
    for i, p in enumerate(pts):
        try:
            r = solve_binocular_saccade(start, p, head, warm_start=done[-1] if warm and done else None, **options)
        except EyeControlError as exc:
            partial = _collect(start, pts[:i], lab[:i], done, time.perf_counter() - t0)
            raise type(exc)(f"depth sequence stopped at target {i + 1} {p.tolist()} m: {exc}", status=exc.status,
                            result=partial) from exc
        done.append(r)
        if progress is not None:
            progress(i, r)
    return _collect(start, pts, lab, done, time.perf_counter() - t0)


def _collect(start: ArrayLike, pts: np.ndarray, lab: np.ndarray, done: list[BinocularSaccadeResult],
             wall: float) -> DepthSequenceResult:
    ok = all(r.converged for r in done)
    return DepthSequenceResult(
        status="ok" if ok else "not_converged", converged=ok, solver="ipopt",
        iterations=np.array([r.iterations for r in done], dtype=int),
        build_time_s=float(sum(r.build_time_s for r in done[:1])), solve_time_s=wall,
        residual=float(max((r.residual for r in done), default=0.0)),
        start=np.asarray(start, dtype=float), targets=pts, labels=lab, saccades=done)
