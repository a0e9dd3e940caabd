"""The sweep runner with cheap cases: engines agree, rows stream and resume, dead workers are named.

The cases (``tests/sweep_cases.py``) log every solve and every build to files, so that the tests count
them in any process.  The Dask tests share one real 2-worker ``LocalCluster``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os

import pytest

import sweep_cases as sc
from eyecontrol.errors import InvalidInput
from eyecontrol.sweep import (RETRIED_ON_RESUME, WORKER_DIED, InProcess, LocalPool, Sweep, SweepTask, open_engine,
                              run_sweep)

CASES = [{"x": float(x)} for x in range(10)]


def _read(path):
    with open(path, newline="") as handle:
        return list(csv.reader(handle))


def _serial_rows():
    return run_sweep(sc.task(), CASES).rows


@pytest.fixture(scope="module")
def dask_engine():
    pytest.importorskip("distributed")
    from eyecontrol.sweep import DaskEngine

    engine = DaskEngine(2)
    yield engine
    engine.close()


def test_serial_rows_are_the_cases_in_order():
    rows = _serial_rows()
    assert [row[0] for row in rows] == [c["x"] for c in CASES]
    assert [row[1] for row in rows] == [sc.expected_y(c["x"]) for c in CASES]
    assert {row[3] for row in rows} == {"ok"}


@pytest.mark.parametrize("chunk_size", [1, 3])
def test_local_pool_gives_the_serial_rows_and_builds_once_per_worker_and_group(tmp_path, chunk_size):
    settings = sc.Cheap(log=str(tmp_path / "log"), sleep_s=0.02)
    with LocalPool(2) as engine:
        result = run_sweep(sc.task(settings, chunk_size), CASES, engine)
    assert result.rows == _serial_rows()
    assert sorted(sc.solves(settings)) == [c["x"] for c in CASES]  # each case solved once
    builds = sc.builds(settings)
    assert len(builds) == len(set(builds)) == result.builds  # no (process, group) built twice
    ran = {(int(o.worker.rsplit(":", 1)[1]), int(o.case["x"]) % 2) for o in result.outcomes}
    assert set(builds) == ran  # ... and each one that ran a case built it once, with its first case
    assert result.engine == "local" and result.workers == 2
    assert 0 < result.cpu_s <= 2 * result.solve_time_s  # two processes' CPU time, over the chunks


def test_dask_gives_the_serial_rows(dask_engine):
    result = run_sweep(sc.task(chunk_size=2), CASES, dask_engine)
    assert result.rows == _serial_rows()
    assert result.engine == "dask" and result.workers == 2
    assert 1 <= result.builds <= 4  # at most one per worker and group


class _Stop(KeyboardInterrupt):
    """Ctrl-C, as the progress callback of an in-process sweep sees it."""


def _stop_after(n):
    def progress(done, total, outcome):
        if outcome is not None and done == n:
            raise _Stop()
    return progress


def test_interrupted_sweep_keeps_its_partial_and_a_rerun_solves_only_the_rest(tmp_path):
    out = str(tmp_path / "out.csv")
    (tmp_path / "logs").mkdir()
    first = sc.Cheap(log=str(tmp_path / "logs" / "first"))
    with pytest.raises(_Stop):
        run_sweep(sc.task(first), CASES, csv=out, settings={"n": 1}, progress=_stop_after(3))
    assert sorted(os.listdir(tmp_path)) == ["logs", "out.csv.partial"]  # nothing under the final name
    partial = _read(out + ".partial")
    assert len(partial) == 2 + 3  # settings line, header, three rows
    done = {float(row[0]) for row in partial[2:]}

    second = sc.Cheap(log=str(tmp_path / "logs" / "second"))
    seen = []
    with LocalPool(2) as engine:
        result = run_sweep(sc.task(second), CASES, engine, csv=out, settings={"n": 1},
                           progress=lambda done, total, outcome: seen.append((done, total)))
    assert sorted(sc.solves(second)) == sorted({c["x"] for c in CASES} - done)  # the three done: not again
    assert seen[0] == (3, 10) and seen[-1] == (10, 10)
    assert result.resumed == 3 and [o.resumed for o in result.outcomes] == [c["x"] in done for c in CASES]
    assert not os.path.exists(out + ".partial")
    rows = _read(out)
    assert rows[0] == list(sc.COLUMNS) and len(rows) == 11
    assert [[float(r[0]), float(r[1])] for r in rows[1:]] == [[c["x"], sc.expected_y(c["x"])] for c in CASES]
    assert result.rows == _serial_rows()  # resumed cells come back as the numbers they were


def test_a_partial_from_other_settings_is_refused(tmp_path):
    out = str(tmp_path / "out.csv")
    with pytest.raises(_Stop):
        run_sweep(sc.task(), CASES, csv=out, settings={"n": 1}, progress=_stop_after(1))
    with pytest.raises(InvalidInput, match="was written with other settings"):
        Sweep(sc.task(), CASES, csv=out, settings={"n": 2})


def test_killed_worker_fails_its_case_by_name_and_the_others_complete(tmp_path):
    settings = sc.Cheap(log=str(tmp_path / "log"), crash_at=4.0, sleep_s=0.02)
    out = str(tmp_path / "out.csv")
    with LocalPool(2) as engine:
        result = run_sweep(sc.task(settings), CASES, engine, csv=out)
    dead = [o for o in result.outcomes if not o.ok]
    assert [o.case["x"] for o in dead] == [4.0]
    assert dead[0].status == WORKER_DIED and "ended abruptly" in dead[0].message
    assert math.isnan(dead[0].row[1])
    for outcome in result.outcomes:
        if outcome.ok:
            assert outcome.row[1] == sc.expected_y(outcome.case["x"])
    rows = {r[0]: r for r in _read(out)[1:]}
    assert rows["4.0"][1:] == ["nan", "nan", WORKER_DIED] and rows["5.0"][3] == "ok"

    # the command line reports it: exit 3, one line naming the case, the JSON with every row
    args = argparse.Namespace(command="cheap", json=True, csv=out)
    payload = {"rows": result.as_dicts(), "status": "ok", "converged": True}
    return_code, stdout, stderr = _finish(args, result, payload)
    assert return_code == 3
    assert "1 of 10 cases failed (1 worker_died); first x=4" in stderr and f"every row is in {out}" in stderr
    data = json.loads(stdout)
    assert data["status"] == "failed" and data["failed"] == 1 and data["rows"][4]["status"] == WORKER_DIED
    assert data["rows"][4]["y"] is None


def _finish(args, result, payload):
    import contextlib
    import io

    from eyecontrol.cli._common import reset_stdout
    from eyecontrol.cli._sweep import finish

    out, err = io.StringIO(), io.StringIO()
    reset_stdout()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = finish(args, result, payload, "table")
    return code, out.getvalue(), err.getvalue()


def test_killed_dask_worker_fails_its_case_and_the_others_complete(dask_engine):
    cases = CASES[:4]
    result = run_sweep(sc.task(sc.Cheap(crash_at=1.0, sleep_s=0.05)), cases, dask_engine)
    assert [(o.case["x"], o.status) for o in result.failures] == [(1.0, WORKER_DIED)]
    assert "every Dask worker that ran it died" in result.failures[0].message
    assert [o.row for o in result.outcomes if o.ok] == [r for r in run_sweep(sc.task(), cases).rows if r[0] != 1.0]


def test_a_failed_solve_keeps_its_row_and_its_status_on_resume(tmp_path):
    out = str(tmp_path / "out.csv")
    settings = sc.Cheap(log=str(tmp_path / "log"), fail_at=2.0)
    with pytest.raises(_Stop):
        run_sweep(sc.task(settings), CASES, csv=out, progress=_stop_after(4))
    with Sweep(sc.task(settings), CASES, csv=out) as sweep:
        result = sweep.run()
        sweep.commit()
    assert sorted(sc.solves(settings)) == [c["x"] for c in CASES]  # the failed case is not solved again
    failed = result.failures
    assert [(o.case["x"], o.status, o.resumed) for o in failed] == [(2.0, "Maximum_Iterations_Exceeded", True)]
    assert _read(out)[3][1:] == ["nan", "nan", "Maximum_Iterations_Exceeded"]


def test_rows_of_dead_workers_are_retried_on_resume(tmp_path):
    out = str(tmp_path / "out.csv")
    with open(out + ".partial", "w") as handle:  # what an interrupted sweep with a dead worker leaves
        handle.write('# eyecontrol partial {}\n' + ",".join(sc.COLUMNS) + "\n"
                     f"0.0,0.0,0,ok\n1.0,nan,nan,{WORKER_DIED}\n")
    settings = sc.Cheap(log=str(tmp_path / "log"))
    result = run_sweep(sc.task(settings), CASES[:3], csv=out)
    assert WORKER_DIED in RETRIED_ON_RESUME
    assert sc.solves(settings) == [1.0, 2.0] and result.ok and result.resumed == 1
    assert result.rows == _serial_rows()[:3]


@pytest.mark.parametrize("kwargs, match", [
    (dict(scheduler="tcp://localhost:8786", dask=True), "not both"),
    (dict(scheduler="tcp://localhost:8786", workers=2), "--workers does not apply to --scheduler"),
    (dict(scheduler="localhost:8786"), "not a Dask scheduler address; expected tcp://HOST:PORT"),
    (dict(workers=0), "--workers = 0 is outside the supported range"),
])
def test_bad_engine_options_are_refused(kwargs, match):
    with pytest.raises(InvalidInput, match=match):
        open_engine(**kwargs)


def test_engine_choice():
    assert isinstance(open_engine(), InProcess) and isinstance(open_engine(1), InProcess)
    pool = open_engine(3)
    assert isinstance(pool, LocalPool) and pool.workers == 3
    pool.close()  # never started: nothing to stop


def _lambda_task():
    return SweepTask("bad", sc.COLUMNS, ("x",), lambda context, case: {})


@pytest.mark.parametrize("make, cases, match", [
    (_lambda_task, CASES, "must be importable by name and picklable"),
    (sc.task, [{"x": 1.0, "z": 2.0}], r"case 0 of cheap must map exactly the keys \('x',\)"),
    (lambda: SweepTask("bad", ("x", "y"), ("x",), sc.solve), CASES, "need a 'status' column"),
    (lambda: SweepTask("bad", sc.COLUMNS, ("w",), sc.solve), CASES, "every key of a sweep must be one of"),
    (lambda: sc.task(chunk_size=0), CASES, "chunk_size = 0 is outside the supported range"),
])
def test_misuse_is_refused(make, cases, match):
    with pytest.raises(InvalidInput, match=match):
        Sweep(make(), cases)


def test_plain_progress_lines_without_tqdm(monkeypatch, capsys):
    import sys

    from eyecontrol.cli._sweep import progress_bar

    monkeypatch.setitem(sys.modules, "tqdm", None)  # import tqdm now raises ImportError
    update, close = progress_bar("cheap", True, lambda outcome: f"x={outcome.case['x']:g}")
    result = run_sweep(sc.task(), CASES[:2], progress=update)
    close()
    lines = capsys.readouterr().err.splitlines()
    assert lines == [f"cheap: {n}/2 x={o.case['x']:g} ok" for n, o in enumerate(result.outcomes, 1)]


@pytest.mark.slow
def test_a_saccade_case_solves_on_the_problem_its_worker_prepared():
    from eyecontrol.params import PlantParams
    from eyecontrol.saccade import ocp
    from eyecontrol.saccade.sweep import SaccadeSweep, saccade_task

    task = saccade_task(SaccadeSweep(PlantParams.paper(), "linear", 21))  # 21 intervals: built by no other test
    case = {"amplitude_deg": 12.0}
    context = task.prepare(task.settings, task.group_of(case))
    builds = ocp._build.cache_info().misses
    row = task.solve(context, case)
    assert ocp._build.cache_info().misses == builds  # the solve found the prepared NLP: no build per case
    assert row["status"] == "Solve_Succeeded" and 0.03 < row["duration_s"] < 0.07


@pytest.mark.parametrize("kwargs, match", [
    (dict(muscle="x"), "unknown muscle model 'x'"),
    (dict(intervals=3), "intervals = 3 is outside the supported range"),
    (dict(direction_deg=float("nan")), "direction_deg = nan is outside the supported range"),
    (dict(params="paper"), "params must be a PlantParams"),
])
def test_saccade_sweep_settings_are_checked_before_any_build(kwargs, match):
    from eyecontrol.params import PlantParams
    from eyecontrol.saccade.sweep import SaccadeSweep

    with pytest.raises(InvalidInput, match=match):
        SaccadeSweep(**{"params": PlantParams.paper(), **kwargs})
