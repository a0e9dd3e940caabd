"""Cheap sweep cases for the runner's tests: importable by name, so that worker processes can load them.

``y = x^2 + 10 (x mod 2)``, where the offset ``10 (x mod 2)`` is the "built problem" of the case's group.
With ``Cheap.log`` set, every solve and every build appends a line to a file, so that a test counts
the solves and builds made in any process; ``crash_at`` ends the worker process that meets that case,
as a segfault would, and ``fail_at`` makes that case fail as a solver that does not converge.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

from eyecontrol.errors import NotConverged
from eyecontrol.sweep import SweepTask

COLUMNS = ("x", "y", "group", "status")


@dataclass(frozen=True)
class Cheap:
    log: str | None = None
    crash_at: float | None = None
    fail_at: float | None = None
    sleep_s: float = 0.0


def group(settings: Cheap, case: dict) -> int:
    return int(case["x"]) % 2


def prepare(settings: Cheap, group: int) -> tuple[Cheap, float]:
    if settings.log:
        with open(settings.log + ".builds", "a") as handle:
            handle.write(f"{os.getpid()} {group}\n")
    return settings, 10.0 * group


def solve(context: tuple[Cheap, float], case: dict) -> dict:
    settings, offset = context
    x = float(case["x"])
    if settings.log:
        with open(settings.log, "a") as handle:
            handle.write(f"{x!r}\n")
    if settings.crash_at is not None and x == settings.crash_at:
        os._exit(1)
    if settings.fail_at is not None and x == settings.fail_at:
        raise NotConverged(f"case {x:g} does not converge", status="Maximum_Iterations_Exceeded")
    time.sleep(settings.sleep_s)
    return {"y": x * x + offset, "group": int(x) % 2}


def task(settings: Cheap | None = None, chunk_size: int = 1) -> SweepTask:
    return SweepTask("cheap", COLUMNS, ("x",), solve, settings or Cheap(), prepare, group, chunk_size=chunk_size)


def expected_y(x: float) -> float:
    return x * x + 10.0 * (int(x) % 2)


def solves(settings: Cheap) -> list[float]:
    """The cases solved so far, in every process."""
    if not settings.log or not os.path.exists(settings.log):
        return []
    with open(settings.log) as handle:
        return [float(line) for line in handle]


def builds(settings: Cheap) -> list[tuple[int, int]]:
    """(pid, group) of every context prepared so far."""
    path = f"{settings.log}.builds"
    if not os.path.exists(path):
        return []
    with open(path) as handle:
        return [(int(pid), int(g)) for pid, g in (line.split() for line in handle)]
