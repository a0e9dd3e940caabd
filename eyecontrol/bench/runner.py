"""Run the selected benchmark suites, with progress on stderr.

The runner is what ``eyecontrol bench`` and ``benchmarks/run_all.py`` call.
It resolves suite names through :data:`eyecontrol.bench.SUITES`, checks the
``--solver`` filter against every name a suite or qpsolvers knows, shows a
progress bar (tqdm when installed, plain lines otherwise) and turns a
suite's missing optional backend into a note instead of a crash.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

from ..errors import InvalidInput
from . import SUITES
from .core import Suite, machine_info, progress_hook

__all__ = ["BenchRun", "KNOWN_QP_BACKENDS", "select_suites", "check_solvers", "known_solvers",
           "run_suites", "payload"]

# Every backend name qpsolvers 4 defines, installed or not: a filter naming
# one that is missing here is skipped with a note, not refused.
KNOWN_QP_BACKENDS = (
    "clarabel", "copt", "cvxopt", "daqp", "ecos", "gurobi", "highs", "hpipm", "jaxopt_osqp",
    "kvxopt", "mosek", "nppro", "osqp", "pdhcg", "piqp", "proxqp", "pyqpmad", "qpalm", "qpax",
    "qpoases", "qpswift", "qtqp", "quadprog", "scs", "sip",
)

# The project's own methods, per suite, used when a suite module does not
# declare its own ``SOLVERS`` tuple.
DEFAULT_SUITE_SOLVERS: dict[str, tuple[str, ...]] = {
    "inverse": ("closed-form", "exact") + KNOWN_QP_BACKENDS,
    "direct": ("recursive", "newton"),
    "saccade": ("ocp", "opti"),
}


@dataclass
class BenchRun:
    """The suites of one run, with the machine, the options and wall times."""

    suites: list[Suite]
    machine: dict[str, Any]
    quick: bool = False
    solvers: list[str] | None = None
    wall_s: dict[str, float] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)


def select_suites(name: str = "all") -> list[str]:
    """The suite names that ``name`` ("all" or one suite) selects."""
    if name == "all":
        return list(SUITES)
    if name not in SUITES:
        raise InvalidInput(f"unknown suite {name!r}; expected one of {', '.join(SUITES)} or all")
    return [name]


def _qpsolvers_names() -> set[str]:
    try:
        import qpsolvers
    except ImportError:
        return set()
    return set(qpsolvers.available_solvers)


def _import_suite(name: str) -> tuple[ModuleType | None, str | None]:
    """(module, None), or (None, why it cannot be imported)."""
    module_name = SUITES[name]
    try:
        return importlib.import_module(module_name), None
    except ModuleNotFoundError as exc:
        if exc.name == module_name:
            return None, f"{name}: suite not available in this installation ({module_name})"
        return None, f"{name}: skipped, optional dependency {exc.name!r} is not installed"
    except ImportError as exc:
        return None, f"{name}: skipped, {exc}"


def _suite_solvers(name: str) -> set[str]:
    module, _ = _import_suite(name)
    declared = getattr(module, "SOLVERS", None) if module is not None else None
    names = declared if declared is not None else DEFAULT_SUITE_SOLVERS.get(name, ())
    return {str(s).lower() for s in names}


def known_solvers(suites: Sequence[str] | None = None) -> set[str]:
    """Every solver name the filter accepts for these suites (default: all)."""
    names = set(KNOWN_QP_BACKENDS) | _qpsolvers_names()
    for suite in suites if suites is not None else SUITES:
        names |= _suite_solvers(suite)
    return names


def check_solvers(solvers: Sequence[str] | None,
                  suites: Sequence[str] | None = None) -> list[str] | None:
    """Normalise the ``--solver`` filter (lower case); unknown names raise."""
    if not solvers:
        return None
    wanted = [s.strip().lower() for s in solvers]
    known = known_solvers(suites)
    unknown = [s for s in wanted if s not in known]
    if unknown:
        raise InvalidInput(
            f"unknown solver {', '.join(map(repr, unknown))}; expected one of "
            f"{', '.join(sorted(known))}")
    return list(dict.fromkeys(wanted))


class _Progress:
    """A tqdm bar over suites, counting timed cases; plain lines without tqdm."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.enabled = enabled
        self.cases = 0
        self.suite = ""
        self.bar = None
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, desc="bench", unit="suite", file=sys.stderr,
                                leave=True, dynamic_ncols=True)

    def start(self, suite: str, index: int, total: int) -> None:
        self.suite, self.cases = suite, 0
        if self.bar is not None:
            self.bar.set_description(f"bench {suite}")
        elif self.enabled:
            print(f"bench: [{index}/{total}] {suite} ...", file=sys.stderr, flush=True)

    def tick(self) -> None:
        self.cases += 1
        if self.bar is not None:
            self.bar.set_postfix_str(f"{self.cases} cases timed", refresh=True)

    def done(self, seconds: float) -> None:
        if self.bar is not None:
            self.bar.update(1)
        elif self.enabled:
            print(f"bench: {self.suite}: {self.cases} cases in {seconds:.1f} s",
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run_one(name: str, quick: bool, solvers: list[str] | None,
             errors: list[str]) -> Suite:
    module, why = _import_suite(name)
    if module is None:
        return Suite(name, notes=[why or f"{name}: not available"])
    if solvers is not None:
        mine = _suite_solvers(name)
        if not set(solvers) & mine:
            return Suite(name, notes=[f"{name}: skipped, none of the selected solvers "
                                      f"({', '.join(solvers)}) belongs to this suite"])
    try:
        suite = module.run(quick=quick, solvers=solvers)
    except ImportError as exc:  # includes SolverNotFound: a backend that is not installed
        return Suite(name, notes=[f"{name}: skipped, {exc}"])
    except Exception as exc:  # noqa: BLE001 - keep the other suites' results; reported as an error
        message = f"{name}: ERROR, the suite raised {type(exc).__name__}: {exc}"
        errors.append(message)
        return Suite(name, notes=[message])
    if not isinstance(suite, Suite):
        raise TypeError(f"suite {name} returned {type(suite).__name__}, expected Suite")
    return suite


def run_suites(names: Sequence[str], *, quick: bool = False,
               solvers: Sequence[str] | None = None, progress: bool = True) -> BenchRun:
    """Run each named suite in turn and collect the results.

    Parameters
    ----------
    names
        Suite names from :data:`eyecontrol.bench.SUITES` (see :func:`select_suites`).
    quick
        Smaller problems and budgets: every suite together in under two minutes.
    solvers
        Optional filter of solver names (see :func:`check_solvers`); a suite
        none of whose solvers is selected is skipped with a note.
    progress
        Show a progress bar on stderr.
    """
    for name in names:
        select_suites(name)
    chosen = check_solvers(solvers, names)
    bar = _Progress(len(names), progress)
    run = BenchRun(suites=[], machine=machine_info(), quick=quick, solvers=chosen)
    try:
        with progress_hook(bar.tick):
            for index, name in enumerate(names, 1):
                bar.start(name, index, len(names))
                t0 = time.perf_counter()
                run.suites.append(_run_one(name, quick, chosen, run.errors))
                run.wall_s[name] = time.perf_counter() - t0
                bar.done(run.wall_s[name])
    finally:
        bar.close()
    return run


def payload(run: BenchRun) -> dict[str, Any]:
    """The JSON payload of a run (see :func:`eyecontrol.bench.report.assemble`)."""
    from .report import assemble

    return assemble(run.suites, run.machine, quick=run.quick, solvers=run.solvers,
                    wall_s=run.wall_s)
