"""Options shared by the clinical commands (``hess``, ``motility``): pathologies and drive bounds."""

from __future__ import annotations

import argparse
from typing import Any

from ..binocular.head import IPD_DEFAULT_M, Head
from ..clinical.pathology import (
    Pathology,
    apply_pathologies,
    normalise,
    parse_palsy,
    parse_pulley_shift,
    parse_recession,
)
from ..clinical.statics import DRIVE_FLOOR_N, NMAX_DEFAULT_N, DriveBounds, drive_bounds
from ..muscles import MUSCLE_MODELS
from ._common import finite_float, plant_from_args

__all__ = ["add_clinical_options", "clinical_inputs"]


def add_clinical_options(p: argparse.ArgumentParser) -> None:
    """``--palsy``, ``--recession``, ``--pulley-shift`` (each repeatable), ``--nmax``, ``--muscle``, ``--ipd``."""
    p.add_argument("--palsy", action="append", default=[], metavar="EYE:MUSCLE:FACTOR",
                   help="a muscle's active force scaled by FACTOR in [0, 1], e.g. left:lateral:0.2 (an abducens "
                   "palsy); repeatable")
    p.add_argument("--recession", action="append", default=[], metavar="EYE:MUSCLE:MM",
                   help="the insertion moved MM back along its meridian, rest length unchanged (negative: a "
                   "resection, the insertion moved forward), e.g. left:medial:3; repeatable")
    p.add_argument("--pulley-shift", action="append", default=[], metavar="EYE:MUSCLE:DX,DY,DZ",
                   help="the muscle's pulley moved by DX,DY,DZ mm in the head frame (h1 to the subject's left, h2 "
                   "up, h3 forward), e.g. right:lateral:0,-1,0; repeatable")
    p.add_argument("--nmax", type=finite_float, metavar="N",
                   help="each muscle's largest drive in N (default "
                   + ", ".join(f"{v:g} {m}" for m, v in NMAX_DEFAULT_N.items())
                   + ": the healthy field then just reaches 50 deg in every direction)")
    p.add_argument("--muscle", default="linear", choices=MUSCLE_MODELS, help="muscle model (default linear)")
    p.add_argument("--ipd", type=finite_float, default=IPD_DEFAULT_M, metavar="M",
                   help=f"interocular distance in m (default {IPD_DEFAULT_M:g})")


def clinical_inputs(args: argparse.Namespace) -> tuple[tuple[Pathology, ...], Head, DriveBounds]:
    """The pathologies (parsed, normalised and checked against the globe), the healthy head and the bounds.

    Every error is an :class:`~eyecontrol.errors.InvalidInput` (exit 2), raised before any work.
    """
    specs: list[Any] = [parse_palsy(s) for s in args.palsy]
    specs += [parse_recession(s) for s in args.recession]
    specs += [parse_pulley_shift(s) for s in args.pulley_shift]
    pathology = normalise(specs)
    params = plant_from_args(args)
    head = Head(left=params, right=params, ipd=args.ipd)
    apply_pathologies(head, pathology)  # the geometric limits, checked now
    return pathology, head, drive_bounds(args.muscle, DRIVE_FLOOR_N, args.nmax)
