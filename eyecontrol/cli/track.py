"""``eyecontrol track``: the planner in a closed loop on the simulator, with sensor noise and a plant mismatch."""

from __future__ import annotations

import argparse
import math
import os

import numpy as np

from ..errors import InvalidInput
from ..saccade.double_step import gaze_target
from ..plant import PLANT_MUSCLES
from ..saccade.planner import Planner
from ..saccade.track import TargetPath, ramp_target, step_target, track, trace_target
from . import _signals
from .saccade import MUSCLE_HELP
from ._common import CliError, add_common, add_number, check_outputs, emit, format_table, plant_from_args, read_csv

CSV_COLUMNS = ("t_s", "az_deg", "el_deg")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("track", help="the planner in a closed loop on the simulated plant (noise, mismatch)",
                       description="Run a control loop at --rate on a simulated plant whose orbital stiffness is "
                       "(1 + --mismatch) and whose muscles' strengths are (1 - --mismatch) times the planner's "
                       "model, with Gaussian noise of --noise-deg on the measured orientation. Each step estimates "
                       "the state (an observer on the model), commands the current plan's drive plus a PID "
                       "correction, and never a NaN or a negative drive. The planner replans beside the loop "
                       "whenever the target moves: its measured latency delays its plan by that many periods "
                       "(it cannot run inside one step; see eyecontrol.saccade.track). --target step jumps to "
                       "--to AZ EL at --step-at; ramp moves from primary along --ramp-direction at --velocity; "
                       "a CSV file gives t_s,az_deg,el_deg rows (Fick gaze angles, positive abduction and up).")
    p.add_argument("--target", default="step", metavar="step|ramp|CSV",
                   help="the target: step (default), ramp, or a CSV trace t_s,az_deg,el_deg")
    add_number(p, "--to", limit="gaze_angle", nargs=2, metavar=("AZ", "EL"), default=[20.0, 0.0],
               help="step: the target's gaze [deg] (default 20 0)")
    add_number(p, "--step-at", limit="ramp_onset", default=0.02, help="step and ramp: when it starts [s] (default 0.02)")
    add_number(p, "--velocity", limit="pursuit_velocity", default=10.0, help="ramp: its speed [deg/s] (default 10)")
    add_number(p, "--ramp-direction", limit="gaze_angle", nargs=2, metavar=("AZ", "EL"), default=[1.0, 0.0],
               help="ramp: its direction in gaze angles (default 1 0, horizontal)")
    add_number(p, "--rate", limit="loop_rate", default=500.0, help="the loop's rate [Hz] (default 500)")
    add_number(p, "--noise-deg", limit="sensor_noise_deg", default=0.05, help="the sensor's SD [deg] (default 0.05)")
    add_number(p, "--mismatch", limit="plant_mismatch", default=0.1, help="the plant's relative error (default 0.1)")
    add_number(p, "--duration", limit="track_duration", default=1.5, help="simulated time [s] (default 1.5)")
    add_number(p, "--seed", limit="max_iter", integer=True, default=1, help="the noise's seed (default 1)")
    add_number(p, "--intervals", limit="intervals", integer=True, default=50, help="the planner's intervals (default 50)")
    p.add_argument("--muscle", default="linear", choices=PLANT_MUSCLES, help=MUSCLE_HELP)
    p.add_argument("--plot", metavar="PATH", help="write target and eye, the error, and the latency histogram")
    add_common(p)
    p.set_defaults(func=run)


def target_path(args: argparse.Namespace) -> TargetPath:
    """The target the options name (checked before any work)."""
    if args.target == "step":
        return step_target(gaze_target(*args.to), args.step_at)
    if args.target == "ramp":
        reach = args.velocity * max(args.duration - args.step_at, 0.0)
        if reach > 40.0:
            raise CliError(f"the ramp reaches {reach:.4g} deg from primary in --duration {args.duration:g} s; keep "
                           "--velocity x (--duration - --step-at) within 40 deg")
        try:
            return ramp_target(np.array(args.ramp_direction), args.velocity, args.step_at, args.duration)
        except InvalidInput as exc:
            raise CliError(f"--ramp-direction: {exc}") from None
    if not os.path.isfile(args.target):
        raise CliError(f"--target must be step, ramp or a CSV file; {args.target!r} is none of them")
    data, lines = read_csv(args.target, CSV_COLUMNS, with_lines=True)
    for row, line in zip(data, lines):
        for value, name in zip(row[1:], CSV_COLUMNS[1:]):
            if abs(value) > 45.0:
                raise CliError(f"{args.target}: line {line}: {name} = {value:g} is outside [-45, 45] deg")
        if row[0] < 0:
            raise CliError(f"{args.target}: line {line}: t_s = {row[0]:g} must not be negative")
    steps = np.diff(data[:, 0])
    if np.any(steps <= 0):
        bad = int(np.argmax(steps <= 0)) + 1
        raise CliError(f"{args.target}: line {lines[bad]}: t_s = {data[bad, 0]:g} does not increase")
    try:
        return trace_target(data[:, 0], np.array([gaze_target(a, e) for _, a, e in data]))
    except InvalidInput as exc:
        raise CliError(f"{args.target}: {exc}") from None


def run(args: argparse.Namespace) -> int:
    check_outputs({"--plot": args.plot})
    path = target_path(args)
    params = plant_from_args(args, any_plant=True)
    planner = Planner(params, args.muscle, args.intervals)
    _signals.check()
    res = track(planner, path, rate_hz=args.rate, noise_deg=args.noise_deg, mismatch=args.mismatch,
                duration_s=args.duration, seed=args.seed)
    payload = res.summary()
    _signals.check()
    if args.plot:
        from ..plots.realtime import plot_track

        plot_track(res, path=args.plot)
    table = format_table(["target", "rate_hz", "landed", "landing_s", "max_error_after_deg", "rms_last_half_deg",
                          "p50_us", "p99_us",
                          "period_us", "overruns", "replans", "planner_max_ms", "fallbacks"],
                         [[path.kind, args.rate, res.landed, res.landing_time_s, res.max_error_after_landing_deg,
                           payload["rms_error_last_half_deg"],
                           payload["step_latency_p50_s"] * 1e6, payload["step_latency_p99_s"] * 1e6,
                           res.period_s * 1e6, res.overruns, len(res.replans),
                           payload["planner_latency_max_s"] * 1e3 if math.isfinite(payload["planner_latency_max_s"])
                           else math.nan, res.fallbacks]])
    emit(args, payload, table)
    return 0
