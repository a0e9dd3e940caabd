"""``eyecontrol bench --quick`` on the real suites: correctness fields, never times.

One CLI run covers every suite, through ``--suite all``, with a small solver
filter per suite so that the test stays short on two cores; each timed row
must have found every answer (``found == n``) with ``max_error`` below the
tolerance of its ``error_unit``.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import json

import pytest

from eyecontrol.bench import SUITES
from eyecontrol.cli import main
from eyecontrol.saccade.planner import KKT_TOL

import tolerances as tol

# A few solvers per suite: the project's own methods and one fast backend.
FILTER = {
    "inverse": ("closed-form", "exact", "daqp", "osqp-reused"),
    "direct": ("recursive", "fast_newton"),
    "saccade": ("ocp", "opti", "binocular", "six"),
    "pursuit": ("exact", "daqp"),
    "sweep": ("serial", "local"),  # the Dask engine has its own tests (tests/test_sweep.py)
    "realtime": ("planner", "replan", "six", "muscles", "loop", "floor"),  # the quick suite whole (tests/test_bench_realtime.py checks it closer)
    "fit": ("screened",),  # the exhaustive reference doubles the time; benchmarks/fit.py runs both
}

# (suite, error_unit) -> the largest max_error a row may report, in that unit
MAX_ERROR = {
    ("inverse", "N m"): tol.BENCH_INVERSE_MAX_ERROR_NM,
    ("inverse", "N"): tol.BENCH_INVERSE_MAX_ERROR,
    ("direct", "deg"): tol.BENCH_DIRECT_MAX_ERROR_DEG,
    ("saccade", "deg"): tol.BENCH_SACCADE_MAX_ERROR,
    ("saccade", "%"): tol.BENCH_SACCADE_SWEEP_MAX_ERROR_PCT,
    ("saccade", "iterations"): tol.SACCADE_FIRST_ATTEMPT_IT,  # the iteration table's most, at the first attempt
    ("pursuit", "N m"): tol.BENCH_PURSUIT_MAX_ERROR_NM,
    ("pursuit", "N"): tol.BENCH_PURSUIT_MAX_ERROR,
    ("sweep", "s"): tol.BENCH_SWEEP_MAX_ERROR_S,
    ("realtime", "rel. cost"): tol.BENCH_REALTIME_COST_GAP_REL,  # the planner's cost over the full solve's
    ("realtime", "deg"): tol.SACCADE_LANDING_DEG,  # the full solve's landing
    ("realtime", "KKT"): KKT_TOL,  # a replan's KKT residual, held to the planner's own check
    ("realtime", "deg (loop)"): tol.TRACK_SETTLED_DEG,  # the closed loop's error once landed
    ("realtime", "rel. FD"): tol.BENCH_REALTIME_FD_REL,  # the floor's derivatives against central differences
    ("realtime", "rel. residual"): tol.BENCH_REALTIME_LU_REL,  # the floor's LU solve
    ("fit", "size"): tol.BENCH_FIT_SIZE_ERROR,  # the best fault's size against the simulated one, 1 PD noise
}


def _present(name: str) -> bool:
    try:
        importlib.import_module(SUITES[name])
    except ModuleNotFoundError:
        return False
    return True


def _filter(name: str) -> list[str]:
    """FILTER[name], kept to the names the suite declares (all of them if none match)."""
    if not _present(name):
        return []
    declared = getattr(importlib.import_module(SUITES[name]), "SOLVERS", None)
    if declared is None:
        return list(FILTER[name])
    return [s for s in FILTER[name] if s in declared] or list(declared)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bench")
    solvers = [s for name in SUITES for s in _filter(name)]
    paths = {k: str(folder / f"bench.{k}") for k in ("md", "csv", "png")}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["bench", "--quick", "--json", "--no-progress", "--solver", *solvers,
                     "--output", paths["md"], "--csv", paths["csv"], "--plot", paths["png"]])
    return code, json.loads(out.getvalue()), paths


@pytest.mark.parametrize("suite", list(SUITES))
def test_quick_suite_is_correct(quick_run, suite):
    if not _present(suite):
        pytest.skip(f"suite {suite} is not built yet")
    code, data, _ = quick_run
    assert code == 0
    rows = [r for r in data["rows"] if r["suite"] == suite]
    assert rows, f"suite {suite} produced no rows; notes: {data['notes']}"
    for r in rows:
        label = f"{r['case']} / {r['solver']}"
        assert r["found"] == r["n"], f"{label}: found {r['found']} of {r['n']}"
        # every row names the unit of its error, and is held to that unit's tolerance
        assert (suite, r["error_unit"]) in MAX_ERROR, f"{label}: error_unit {r['error_unit']!r}"
        assert r["max_error"] is not None and r["max_error"] <= MAX_ERROR[suite, r["error_unit"]], label
        assert r["median_s"] > 0 and r["p95_s"] >= r["median_s"]  # a measurement, not its value


def test_quick_outputs_agree(quick_run):
    _, data, paths = quick_run
    with open(paths["csv"]) as handle:
        assert len(handle.read().strip().splitlines()) == len(data["rows"]) + 1
    with open(paths["md"]) as handle:
        report = handle.read()
    for r in data["rows"]:
        assert f"| {r['case']} | {r['solver']} |" in report
    with open(paths["png"], "rb") as handle:
        assert handle.read(8) == b"\x89PNG\r\n\x1a\n"
