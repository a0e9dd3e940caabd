"""The double-step paradigm: the target jumps again during the saccade, and the plan is replanned in flight.

Becker & Jürgens, "An analysis of the saccadic system by means of double
step stimuli", Vision Res. 19 (1979) 967-983.  A first saccade starts at
``t = 0`` towards the first target; at ``step_time`` the target jumps to the
second.  The planner (:class:`.planner.Planner`) replans from the eye's state
at ``step_time + latency``: while it plans, the eye keeps moving on the old
plan.  The latency is the planner's own, measured: a plan from the state at
``step_time`` is timed first, and the replan starts from the state that the eye
reaches that much later (``latency_s`` imposes one instead).  Should the
first saccade land before the replan is ready, the eye rests on the first
target until it is, and the second plan is a saccade from rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry import listing_from_gaze, listing_rotvec, quat_to_rotvec
from ..limits import check
from ..results import SolveResult, to_jsonable
from ..clinical.actions import gaze_vector
from .planner import Plan, Planner

__all__ = ["DoubleStepResult", "double_step", "gaze_target"]


def gaze_target(horizontal_deg: float, vertical_deg: float) -> np.ndarray:
    """The Listing rotation vector [rad] whose line of sight has Fick angles ``horizontal_deg`` (positive
    abduction) and ``vertical_deg`` (positive up), as ``actions --gaze AZ EL`` reads them."""
    for name, x in (("the horizontal gaze", horizontal_deg), ("the vertical gaze", vertical_deg)):
        check("gaze_angle", x, f"{name} [deg]")
    alpha, theta = listing_from_gaze(gaze_vector(math.radians(horizontal_deg), math.radians(vertical_deg)))
    return listing_rotvec(alpha, theta)


@dataclass(kw_only=True)
class DoubleStepResult(SolveResult):
    """A double-step trial (module docstring), SI units.

    Attributes
    ----------
    t : (n,) time [s] from the first saccade's onset; rotation_vector : (n, 3) [rad]; speed : (n,) [rad/s]:
        the eye's path, on the first plan up to ``switch_time_s`` and on the second after.
    first, second : the two plans (the second starts at ``switch_time_s``).
    fresh : a saccade from the start straight to the second target, for comparison.
    step_time_s : when the target jumped; replan_latency_s : the planning latency the eye waited for;
    measured_latency_s : the latency of the probe plan that measured it (equal to it unless imposed).
    switch_time_s : ``step_time_s + replan_latency_s``, when the second plan took over.
    landed_first : the first saccade had landed before the switch.
    total_time_s : ``switch_time_s + second.duration``, when the eye came to rest on the second target;
    fresh_time_s : the fresh saccade's duration; extra_time_s : their difference.
    final_error : the landing's angle to the second target [rad].
    residual : the second plan's KKT residual (:func:`.planner.kkt_residual`).
    """

    t: np.ndarray
    rotation_vector: np.ndarray
    speed: np.ndarray
    first: Plan
    second: Plan
    fresh: Plan
    step_time_s: float
    replan_latency_s: float
    measured_latency_s: float
    switch_time_s: float
    landed_first: bool
    total_time_s: float
    fresh_time_s: float
    extra_time_s: float
    final_error: float
    first_target: np.ndarray = field(default_factory=lambda: np.zeros(3))
    second_target: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def summary(self) -> dict[str, Any]:
        """The JSON payload of ``eyecontrol double-step``."""
        def plan(p: Plan, role: str, start: float) -> dict[str, Any]:
            s = p.saccade
            return {"role": role, "start_time_s": start, "duration_s": s.duration_s, "method": p.method,
                    "latency_s": p.latency_s, "kkt_residual": p.kkt["residual"], "status": p.status,
                    "start_rotation_vector_deg": np.degrees(s.start_rotation_vector),
                    "target_rotation_vector_deg": np.degrees(s.target_rotation_vector),
                    "peak_velocity_deg_s": math.degrees(s.peak_velocity), "cost": s.cost,
                    "t": s.t + start, "rotation_vector_deg": np.degrees(s.rotation_vector)}
        out = {"status": self.status, "converged": self.converged, "t": self.t,
               "rotation_vector_deg": np.degrees(self.rotation_vector), "speed_deg_s": np.degrees(self.speed),
               "plans": [plan(self.first, "first", 0.0), plan(self.second, "second", self.switch_time_s),
                         plan(self.fresh, "fresh", 0.0)],
               "step_time_s": self.step_time_s, "replan_latency_s": self.replan_latency_s,
               "measured_latency_s": self.measured_latency_s, "switch_time_s": self.switch_time_s,
               "landed_first": self.landed_first, "total_time_s": self.total_time_s,
               "fresh_time_s": self.fresh_time_s, "extra_time_s": self.extra_time_s,
               "final_error_deg": math.degrees(self.final_error), "kkt_residual": self.residual,
               "first_target_rotation_vector_deg": np.degrees(self.first_target),
               "second_target_rotation_vector_deg": np.degrees(self.second_target)}
        return to_jsonable(out)


def double_step(planner: Planner, first: np.ndarray, second: np.ndarray, step_time_s: float, *,
                start: np.ndarray | None = None, latency_s: float | None = None) -> DoubleStepResult:
    """Simulate one double-step trial (module docstring).

    Parameters
    ----------
    planner : the planner (built once).
    first, second : the two targets' Listing rotation vectors [rad].
    step_time_s : when the target jumps [s] after the first saccade's onset, in ``[0, 0.5]``.
    start : the start's rotation vector [rad], at rest; primary by default.
    latency_s : a planning latency [s] to impose (``[0, 1]``); by default the planner's own, measured.

    Raises
    ------
    InvalidInput
        Bad targets, start or times.
    NotConverged
        A plan without a checked optimum.
    """
    T = check("step_time_ms", float(step_time_s) * 1e3, "the step time [ms]") * 1e-3
    imposed = None if latency_s is None else check("latency_ms", float(latency_s) * 1e3, "the latency [ms]") * 1e-3
    first, second = planner.check_target(first), planner.check_target(second)  # before any work
    u0 = np.zeros(3) if start is None else planner.check_target(start)
    plan1 = planner.plan(u0, first)
    probe = planner.plan(plan1.state_at(T), second)
    measured = probe.latency_s
    L = measured if imposed is None else imposed
    ts = T + L
    x_sw = plan1.state_at(ts)  # at rest on the first target if that saccade has landed
    plan2 = planner.plan(x_sw, second)
    fresh = planner.plan(u0, second)
    s1, s2 = plan1.saccade, plan2.saccade
    keep = s1.t < ts
    t = np.concatenate([s1.t[keep], [ts], ts + s2.t[1:]])
    rv = np.concatenate([s1.rotation_vector[keep], [quat_to_rotvec(x_sw[:4])], s2.rotation_vector[1:]])
    speed = np.concatenate([s1.speed[keep], [np.linalg.norm(x_sw[4:7])], s2.speed[1:]])
    final_error = s2.final_error
    total = ts + s2.duration_s
    ok = plan1.converged and plan2.converged and fresh.converged
    return DoubleStepResult(status="landed" if ok else "not_converged", converged=ok, solver=plan2.method,
                            iterations=plan2.newton_iterations + plan2.ipopt_iterations,
                            build_time_s=planner.build_time_s, solve_time_s=plan2.latency_s,
                            residual=plan2.kkt["residual"], t=t, rotation_vector=rv, speed=speed, first=plan1,
                            second=plan2, fresh=fresh, step_time_s=T, replan_latency_s=L,
                            measured_latency_s=measured, switch_time_s=ts, landed_first=ts >= s1.duration_s,
                            total_time_s=total, fresh_time_s=fresh.saccade.duration_s,
                            extra_time_s=total - fresh.saccade.duration_s, final_error=final_error,
                            first_target=first, second_target=second)
