"""``eyecontrol saccade``: one optimal saccade (multiple-shooting OCP).

The single-eye saccade takes any plant (``--preset upat``'s six muscles, a
``--plant`` file): its JSON names the muscles (``muscles``, the paper's short
names for its four recti) in the order of the ``forces_N`` and ``drive``
columns.  ``--binocular`` takes any muscle set, but L2 on fixed pulleys only with the paper's
four recti (:func:`eyecontrol.saccade.binocular.check_eyes`; exit 2).
"""

from __future__ import annotations

import argparse

import numpy as np

from ..binocular import IPD_DEFAULT_M, L2_GAIN_DEFAULT, RULES, Head
from ..plant import PLANT_MUSCLES
from ..saccade import saccade_endpoints, solve_binocular_saccade, solve_saccade
from ..saccade.binocular import PULLEYS, TIMINGS
from ..saccade.costs import COSTS, DEFAULT_COST, get_cost
from . import _signals
from ._common import (CliError, add_common, add_number, check_outputs, emit, finite_float, format_table,
                      plant_from_args, require_finite)

MUSCLE_CHOICES = PLANT_MUSCLES
MUSCLE_HELP = ("muscle model: linear (a rigid series element), linear-se (eq. 13 with its series elastic element) "
               "or hill (default linear)")
# command-line flag -> the cost parameter it sets (eyecontrol.saccade.costs)
COST_FLAGS = {"noise_constant": "--noise-constant", "fixation_s": "--fixation-period",
              "time_weight": "--time-weight", "time_exponent": "--time-exponent",
              "discount_rate": "--discount-rate", "effort_weight": "--effort-weight",
              "force_weight": "--force-weight", "jerk_weight": "--jerk-weight"}


def add_saccade_options(p: argparse.ArgumentParser) -> None:
    """Options shared by ``saccade`` and ``main-sequence``."""
    add_number(p, "--direction", limit="alpha", default=0.0,
               help="angle alpha [deg] of the Listing-plane direction v = (cos a, sin a, 0) (eq. 41); default 0")
    add_number(p, "--intervals", limit="intervals", integer=True, default=100, help="control intervals (default 100)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_CHOICES, help=MUSCLE_HELP)
    add_cost_options(p)


def add_cost_options(p: argparse.ArgumentParser) -> None:
    """``--cost`` and the cost parameters (shared by ``saccade`` and ``main-sequence``)."""
    p.add_argument("--cost", default=DEFAULT_COST, choices=list(COSTS),
                   help="the saccade's cost (default effort): " + "; ".join(
                       f"{name}: {cls.summary}" for name, cls in COSTS.items()))
    add_number(p, "--noise-constant", limit="noise_constant", default=None, metavar="K",
               help="min-variance costs: the drive's noise constant k [s^0.5] (white noise of intensity (k N)^2)")
    add_number(p, "--fixation-period", limit="fixation_period", default=None, metavar="S",
               help="min-variance costs: the post-saccadic period [s] whose variance is minimised")
    add_number(p, "--time-weight", limit="variance_time_weight", default=None, metavar="W",
               help="the cost of time: N^2 per 0.1 s for effort (its own range: 0 to 100), deg^2 of variance "
               "per s for min-variance+time")
    add_number(p, "--time-exponent", limit="time_exponent", default=None, metavar="E",
               help="effort and min-variance+time: the exponent of the duration in the cost of time")
    add_number(p, "--discount-rate", limit="discount_rate", default=None, metavar="B",
               help="min-variance+time: the hyperbolic discount rate [1/s] of the cost of time (0: none)")
    add_number(p, "--effort-weight", limit="variance_effort_weight", default=None, metavar="MU",
               help="min-variance+time: the motor cost beside the variance [deg^2 per N^2 0.1 s]; min-jerk: the "
               "effort against the normalised jerk (its own range: above 0)")
    add_number(p, "--force-weight", limit="variance_force_weight", default=None, metavar="MU_F",
               help="min-variance+time: the motor cost on the muscles' active forces F, mu_F int sum F^2 dt, beside "
               "the variance [deg^2 per N^2 0.1 s]")
    add_number(p, "--jerk-weight", limit="variance_jerk_weight", default=None, metavar="NU",
               help="min-variance+time: the angular jerk nu int |d^2 omega/dt^2|^2 dt over the minimum-jerk value "
               "at the human duration, beside the variance [deg^2]; smooths the landing (default 0: none)")


def cost_from_args(args: argparse.Namespace):
    """The cost the options name, its parameters checked (exit 2); one the chosen cost lacks is a CliError."""
    params = {p.name for p in COSTS[args.cost].parameters}
    weights = {}
    for name, flag in COST_FLAGS.items():
        value = getattr(args, flag[2:].replace("-", "_"))
        if value is None:
            continue
        if name not in params:
            raise CliError(f"{flag} does not apply to the {args.cost} cost (its parameters: "
                           f"{', '.join(sorted(params)) or 'none'})")
        weights[name] = value
    return get_cost(args.cost, weights)


def add_binocular_options(p: argparse.ArgumentParser) -> None:
    """Options of the two-eye saccade shared by ``saccade --binocular`` and ``depth-sequence``."""
    p.add_argument("--rule", default="listing", choices=RULES, help="torsion rule: listing (L1, default) or l2")
    p.add_argument("--pulleys", default=None, choices=PULLEYS,
                   help="pulley model (default: active under l2, fixed under listing)")
    add_number(p, "--l2-gain", limit="l2_gain", default=L2_GAIN_DEFAULT,
               help=f"L2 primary-position turn per degree of vergence (default {L2_GAIN_DEFAULT})")
    add_number(p, "--ipd", limit="ipd", default=IPD_DEFAULT_M,
               help=f"distance between the globe centres [m] (default {IPD_DEFAULT_M})")


def head_from_args(args: argparse.Namespace) -> Head:
    """Two eyes of the plant the options name (another muscle set than the paper's does not plan L2 on fixed
    pulleys: :func:`eyecontrol.saccade.binocular.check_eyes`, exit 2)."""
    return Head.symmetric(plant_from_args(args, any_plant=True), ipd=args.ipd)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("saccade", help="optimal saccade trajectory (multiple-shooting OCP, IPOPT)",
                       description="Plan the saccade that minimises the cost (--cost; default effort plus a "
                       "cost of time), from rest at the start to rest at the target Listing orientation, with "
                       "free final time (or --duration; min-variance and min-jerk default to the human "
                       "2.2 A + 21 ms). From a start other than primary, the target lies at angular "
                       "distance --amplitude along v(--direction) in Listing's plane. With --binocular, both "
                       "eyes move in one problem from fixating --from to fixating --to (head frame: x to the "
                       "subject's left, y up, z forward, in metres).")
    add_number(p, "--amplitude", limit="amplitude", default=None, help="saccade amplitude [deg]")
    add_saccade_options(p)
    add_number(p, "--from-alpha", limit="alpha", default=0.0, help="start orientation alpha [deg]")
    add_number(p, "--from-theta", limit="eccentricity", default=0.0, help="start orientation theta [deg]")
    p.add_argument("--binocular", action="store_true", help="both eyes between two fixation points")
    p.add_argument("--from", dest="from_point", nargs=3, type=finite_float, metavar=("X", "Y", "Z"),
                   help="binocular: the start fixation point [m]")
    p.add_argument("--to", dest="to_point", nargs=3, type=finite_float, metavar=("X", "Y", "Z"),
                   help="binocular: the target fixation point [m]")
    p.add_argument("--timing", default="shared", choices=TIMINGS,
                   help="binocular: one duration for both eyes (shared, default) or each its own (independent)")
    add_binocular_options(p)
    add_number(p, "--duration", limit="saccade_duration", default=None,
               help="fixed duration [s] (default: free final time)")
    p.add_argument("--verbose", action="store_true", help="IPOPT's log on stdout")
    p.add_argument("--planner", default="full", choices=("full", "fast"),
                   help="full (default): solve_saccade's IPOPT solve with its retries; fast: the real-time "
                   "planner (eyecontrol.saccade.Planner: one build, a tightly solved and KKT-checked optimum "
                   "of the same OCP; the effort cost with free time, one eye). fast is not the default: from "
                   "rest it is an IPOPT solve too, and no faster (see the README's real-time section)")
    p.add_argument("--plot", metavar="PATH", help="write orientation, speed, forces and drives against time")
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_outputs({"--plot": args.plot})
    cost = cost_from_args(args)
    if args.binocular:
        return _run_binocular(args, cost)
    if args.amplitude is None or args.from_point or args.to_point:
        raise CliError("the single-eye saccade needs --amplitude (and no --from/--to); "
                       "use --binocular --from X Y Z --to X Y Z for both eyes")
    start = {"from_alpha": np.radians(args.from_alpha), "from_theta": np.radians(args.from_theta)}
    u0, u1 = saccade_endpoints(np.radians(args.amplitude), np.radians(args.direction), **start)  # before any work
    params = plant_from_args(args, any_plant=True)
    if args.planner == "fast":
        res, planner_info = _fast(args, params, cost, u0, u1)
    else:
        res = solve_saccade(np.radians(args.amplitude), np.radians(args.direction), **start,
                            duration=args.duration, intervals=args.intervals, muscle=args.muscle,
                            params=params, verbose=args.verbose, cost=cost)
        planner_info = None
    require_finite("the saccade's residual", res.residual)
    payload = res.summary()
    if planner_info is not None:
        payload["planner"] = planner_info
    _signals.check()
    if args.plot:
        from ..plots.saccade import plot_saccade

        plot_saccade(res, path=args.plot)
    table = format_table(
        ["cost", "amplitude_deg", "duration_s", "peak_velocity_deg_s", "accel_fraction", "final_error_deg",
         "max_torsion_deg", "status", "iterations", "solve_time_s"],
        [[res.cost_name, args.amplitude, res.duration_s, payload["peak_velocity_deg_s"], res.acceleration_fraction,
          payload["final_error_deg"], payload["max_torsion_deg"], res.status, res.iterations,
          res.solve_time_s]])
    emit(args, payload, table)
    return 0


def _fast(args: argparse.Namespace, params, cost, u0: np.ndarray, u1: np.ndarray):
    """The saccade by the real-time planner, and its report (method, latency, KKT check)."""
    given = [flag for flag, bad in (("--duration", args.duration is not None), ("--verbose", args.verbose),
                                    (f"--cost {args.cost}", cost.name != "effort")) if bad]
    if given:
        raise CliError(f"{', '.join(given)}: not with --planner fast, which plans the effort cost with free time; "
                       "use --planner full")
    from ..saccade.planner import Planner

    planner = Planner(params, args.muscle, args.intervals, weights={k: cost.values[k] for k in cost.given})
    _signals.check()
    plan = planner.plan(u0, u1)
    res = plan.saccade
    res.amplitude, res.direction = float(np.radians(args.amplitude)), float(np.radians(args.direction))
    return res, {"planner": "fast", "method": plan.method, "latency_s": plan.latency_s,
                 "build_time_s": planner.build_time_s, "kkt": plan.kkt, "newton_iterations": plan.newton_iterations,
                 "ipopt_iterations": plan.ipopt_iterations}


def _run_binocular(args: argparse.Namespace, cost) -> int:
    single = [name for name, given in (("--amplitude", args.amplitude is not None), ("--direction", args.direction),
                                      ("--from-alpha", args.from_alpha), ("--from-theta", args.from_theta)) if given]
    if single:
        raise CliError(f"{', '.join(single)}: single-eye options; the binocular saccade moves between --from and --to")
    if args.from_point is None or args.to_point is None:
        raise CliError("--binocular needs --from X Y Z and --to X Y Z (fixation points in metres)")
    res = solve_binocular_saccade(args.from_point, args.to_point, head_from_args(args), rule=args.rule,
                                  pulleys=args.pulleys, l2_gain=args.l2_gain, duration=args.duration,
                                  intervals=args.intervals, timing=args.timing, muscle=args.muscle,
                                  verbose=args.verbose, cost=cost)
    payload = res.summary()
    if args.plot:
        from ..plots.depth_saccade import plot_binocular_saccade

        plot_binocular_saccade(res, path=args.plot)
    rows = [[e, res.eye(e).duration_s, payload[e]["amplitude_deg"], payload[e]["peak_velocity_deg_s"],
             payload[e]["final_error_deg"], payload[e]["max_torsion_deg"], payload[e]["max_torsion_from_rule_deg"]]
            for e in ("left", "right")]
    table = format_table(["eye", "duration_s", "amplitude_deg", "peak_velocity_deg_s", "final_error_deg",
                          "max_torsion_deg", "torsion_from_rule_deg"], rows)
    both = format_table(
        ["duration_s", "version_deg", "vergence_deg", "peak_version_velocity_deg_s", "peak_vergence_velocity_deg_s",
         "status", "iterations", "solve_time_s"],
        [[res.duration_s, " ".join(f"{v:.4g}" for v in payload["version_deg"][-1]), payload["vergence_deg"][-1],
          payload["peak_version_velocity_deg_s"], payload["peak_vergence_velocity_deg_s"], res.status,
          res.iterations, res.solve_time_s]])
    emit(args, payload, f"{both}\n\n{table}")
    return 0
