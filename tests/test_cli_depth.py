"""``eyecontrol saccade --binocular`` and ``eyecontrol depth-sequence``: output, files and exit codes."""

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

import eyecontrol.saccade.depth_sweep as depth_sweep
from eyecontrol.cli import main
from eyecontrol.errors import InvalidInput

KEYS = ("duration_s", "status", "iterations", "solve_time_s", "t", "version_deg", "vergence_deg",
        "peak_version_velocity_deg_s", "peak_vergence_velocity_deg_s")
EYE_KEYS = ("final_error_deg", "max_torsion_deg", "peak_velocity_deg_s", "rotation_vector_deg", "forces_N", "drive")


@pytest.mark.slow
def test_binocular_saccade_json_and_plot(capsys, tmp_path):
    plot = tmp_path / "both.png"
    code = main(["saccade", "--binocular", "--from", "0", "0", "1", "--to", "0.1", "0.05", "0.3", "--rule", "l2",
                 "--intervals", "10", "--json", "--plot", str(plot)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    for key in KEYS:
        assert key in out
    n = len(out["t"])
    assert out["status"] == "Solve_Succeeded" and out["pulleys"] == "active" and out["rule"] == "l2"
    assert len(out["version_deg"]) == n and len(out["version_deg"][0]) == 2 and len(out["vergence_deg"]) == n
    assert out["vergence_deg"][-1] == pytest.approx(10.6894, abs=1e-3)  # the target's vergence
    for eye in ("left", "right"):
        for key in EYE_KEYS:
            assert key in out[eye]
        assert len(out[eye]["rotation_vector_deg"]) == n and len(out[eye]["forces_N"][0]) == 4
        assert out[eye]["final_error_deg"] < 0.01 and out[eye]["max_torsion_deg"] > 0.15  # L2 torsion
    assert plot.stat().st_size > 0


@pytest.mark.parametrize("argv, match", [
    (["--binocular", "--from", "0", "0", "1", "--to", "0", "0", "1"], "nothing to plan"),
    (["--binocular", "--from", "0", "0", "1"], "needs --from X Y Z and --to X Y Z"),
    (["--binocular", "--amplitude", "10", "--from", "0", "0", "1", "--to", "0", "0", "0.5"], "single-eye options"),
    (["--binocular", "--from", "0", "0", "nan", "--to", "0", "0", "0.5"], "finite"),
    (["--binocular", "--from", "0", "0", "--to", "0", "0", "0.5"], "expected 3 arguments"),
    (["--binocular", "--from", "0", "0", "1", "--to", "0", "0", "-1"], "behind the eyes"),
    (["--binocular", "--from", "0", "0", "1", "--to", "-0.0315", "0", "0.002"], "inside the right globe"),
    (["--binocular", "--from", "0", "0", "1", "--to", "0", "0", "0.5", "--intervals", "4"], "outside"),
    (["--binocular", "--from", "0", "0", "1", "--to", "0", "0", "0.5", "--ipd", "0.5"], "ipd"),
    (["--from", "0", "0", "1", "--to", "0", "0", "0.5"], "needs --amplitude"),
])
def test_binocular_bad_input_exit_2(capsys, argv, match):
    assert main(["saccade", *argv]) == 2
    assert match in capsys.readouterr().err


def test_l2_on_fixed_pulleys_exit_3(capsys):
    code = main(["saccade", "--binocular", "--from", "0", "0", "1", "--to", "0.1", "0.05", "0.3", "--rule", "l2",
                 "--pulleys", "fixed", "--json"])
    captured = capsys.readouterr()
    assert code == 3
    assert json.loads(captured.out)["status"] == "not holdable"
    assert "cannot hold" in captured.err


@pytest.mark.slow
def test_binocular_too_short_exit_3(capsys):
    code = main(["saccade", "--binocular", "--from", "0", "0", "1", "--to", "0.1", "0.05", "0.3",
                 "--duration", "0.006", "--intervals", "10", "--json"])
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert code == 3 and out["converged"] is False and out["status"] != "Solve_Succeeded"
    assert "IPOPT status" in captured.err
    assert out["last_iterate"]["left"]["converged"] is False


@pytest.mark.slow
def test_depth_sequence_grid_csv_plot_json(capsys, tmp_path):
    table, plot = tmp_path / "depth.csv", tmp_path / "depth.png"
    code = main(["depth-sequence", "--amplitudes", "5", "--vergence-changes", "0", "4", "--intervals", "10",
                 "--csv", str(table), "--plot", str(plot), "--json", "--no-progress"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["converged"] is True and len(out["rows"]) == 2
    with open(table, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [float(r["vergence_change_deg"]) for r in rows] == [0.0, 4.0]
    assert all(float(r["version_amplitude_deg"]) == 5.0 for r in rows)
    assert float(rows[1]["peak_vergence_velocity_deg_s"]) > float(rows[0]["peak_vergence_velocity_deg_s"])
    assert not (tmp_path / "depth.csv.partial").exists() and plot.stat().st_size > 0


@pytest.mark.slow
def test_depth_sequence_from_a_target_list(capsys, tmp_path):
    targets = tmp_path / "targets.csv"
    targets.write_text("x_m,y_m,z_m\n0.0,0.0,0.5\n")
    code = main(["depth-sequence", "--targets", str(targets), "--intervals", "10", "--json", "--no-progress"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and len(out["rows"]) == 1
    row = out["rows"][0]
    expected = math.degrees(2 * math.atan(0.0315 / 0.5) - 2 * math.atan(0.0315 / 1.0))
    assert row["vergence_change_deg"] == pytest.approx(expected, abs=1e-9)  # on the lines of sight
    assert row["version_amplitude_deg"] == pytest.approx(0.0, abs=1e-9)
    assert out["iterations"] == [row["iterations"]] and out["iterations"][0] > 0  # one count per saccade


@pytest.mark.parametrize("argv, match", [
    (["--amplitudes", "5", "--vergence-changes", "-10"], "diverge"),
    (["--amplitudes", "-5"], "--amplitudes = -5 is outside the supported range [0, 40] deg"),
    (["--amplitudes", "5", "--vergence-changes", "120"], "--vergence-changes = 120 is outside"),
    (["--amplitudes", "5", "--direction", "400"], "--direction = 400 is outside"),
    (["--amplitudes", "0", "--vergence-changes", "0"], "only the start"),
    (["--amplitudes", "5", "--intervals", "3"], "outside"),
    (["--amplitudes", "5", "--csv", "/nonexistent/x.csv"], "does not exist"),
    (["--amplitudes", "5", "--targets", "t.csv"], "either --targets or --amplitudes"),
    (["--targets", "t.csv", "--csv", "t.csv"], "--csv t.csv: it is the same file as --targets"),
    (["--amplitudes", "5", "--csv", "d.png", "--plot", "d.png"], "name the same file"),
    (["--amplitudes", "5", "--workers", "0"], "--workers = 0 is outside the supported range"),
])
def test_depth_sequence_bad_input_exit_2(capsys, argv, match):
    assert main(["depth-sequence", "--no-progress", *argv]) == 2
    assert match in capsys.readouterr().err


@pytest.mark.parametrize("kwargs, match", [
    ({"start": (0.0, 0.0, -1.0)}, "start is behind the eyes"),
    ({"start": (0.0, 0.0)}, "start must be 3 coordinates"),
    ({"rule": "l3"}, "unknown torsion rule"),
    ({"pulleys": "loose"}, "unknown pulley model"),
    ({"intervals": 4}, "intervals = 4 is outside"),
    ({"muscle": "spring"}, "unknown muscle model"),
])
def test_depth_sweep_settings_are_checked_before_any_work(kwargs, match):
    with pytest.raises(InvalidInput, match=match):
        depth_sweep.DepthSweep(**{"start": (0.0, 0.0, 1.0), **kwargs})


GRID = ["depth-sequence", "--amplitudes", "5", "--vergence-changes", "0", "4", "--intervals", "10", "--no-progress"]


def _rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_an_interrupted_depth_sequence_resumes_from_its_partial(capsys, tmp_path, monkeypatch):
    table = tmp_path / "d.csv"
    real, calls = depth_sweep.solve_binocular_saccade, []

    def interrupted(*args, **kwargs):  # Ctrl-C during the second saccade
        calls.append(args[1])
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)
    monkeypatch.setattr(depth_sweep, "solve_binocular_saccade", interrupted)
    assert main([*GRID, "--csv", str(table)]) == 130
    partial = tmp_path / "d.csv.partial"
    assert not table.exists()
    lines = partial.read_text().splitlines()
    assert lines[0].startswith("# eyecontrol partial ") and len(lines) == 3  # settings, header, one row
    calls.clear()
    monkeypatch.setattr(depth_sweep, "solve_binocular_saccade", lambda *a, **k: calls.append(a[1]) or real(*a, **k))
    capsys.readouterr()
    assert main([*GRID, "--csv", str(table), "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert "resuming from" in captured.err and out["resumed"] == 1 and len(calls) == 1  # only the rest
    rows = _rows(table)
    assert [r["vergence_change_deg"] for r in rows] == ["0.0", "4.0"]
    assert ",".join(rows[0].values()) == lines[2]  # the resumed row as it was written
    assert [r["status"] for r in rows] == ["Solve_Succeeded"] * 2 and not partial.exists()


def _run(*argv):
    return subprocess.Popen([sys.executable, "-m", "eyecontrol", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.mark.slow
def test_depth_sequence_on_two_workers_gives_the_serial_rows(tmp_path):
    results = []
    for extra in ([], ["--workers", "2"]):
        table = tmp_path / f"d{len(extra)}.csv"
        proc = _run(*GRID, "--csv", str(table), "--json", *extra)
        stdout, stderr = proc.communicate(timeout=600)
        assert proc.returncode == 0, stderr
        results.append((json.loads(stdout), _rows(table)))
    (serial, serial_rows), (pooled, pooled_rows) = results
    assert serial["engine"] == "in-process" and pooled["engine"] == "local" and pooled["workers"] == 2
    for a, b in zip(serial_rows, pooled_rows, strict=True):
        del a["solve_time_s"], b["solve_time_s"]
        assert a == b  # every digit: each saccade is solved on its own, wherever it runs
    assert pooled["failed"] == 0 and [r["status"] for r in pooled_rows] == ["Solve_Succeeded"] * 2


def _pool_workers(pid):
    """The pool's worker processes of process ``pid`` (not its resource tracker)."""
    children = []
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/children") as handle:
            children += [int(c) for c in handle.read().split()]
    workers = []
    for child in children:
        try:
            with open(f"/proc/{child}/cmdline", "rb") as handle:
                if b"spawn_main" in handle.read():
                    workers.append(child)
        except FileNotFoundError:
            pass
    return workers


def _running(pid):
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] == "R"
    except FileNotFoundError:
        return False


# The victim is a worker seen running (state R) after the first rows are in, but it may be between two
# cases when it dies (each takes about 0.1 s): then no case is lost, the pool runs the unfinished ones again,
# and the sweep succeeds, which is right too.  Each run checks whichever happened; one in KILL_ATTEMPTS must
# lose a case in flight (a single run did not in 2 of 63 under a load of busy loops).
KILL_ATTEMPTS = 4


def _kill_a_running_worker(proc, partial, deadline):
    """SIGKILL (as the OOM killer would) a pool worker of ``proc`` once two rows are in; its pid, or None."""
    while time.monotonic() < deadline and proc.poll() is None:
        if partial.exists() and len(partial.read_text().splitlines()) >= 3:
            busy = [w for w in _pool_workers(proc.pid) if _running(w)]
            if busy:
                os.kill(busy[0], signal.SIGKILL)
                return busy[0]
        time.sleep(0.02)
    return None


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="finds the pool's workers through /proc")
def test_a_worker_that_dies_leaves_a_worker_died_row_and_exit_3(tmp_path):
    outcomes = []
    for attempt in range(KILL_ATTEMPTS):
        table = tmp_path / f"d{attempt}.csv"
        proc = _run("depth-sequence", "--amplitudes", "5", "--vergence-changes", "0", "2", "4", "6",
                    "--intervals", "10", "--no-progress", "--workers", "2", "--csv", str(table), "--json")
        try:
            killed = _kill_a_running_worker(proc, tmp_path / f"d{attempt}.csv.partial", time.monotonic() + 300)
            stdout, stderr = proc.communicate(timeout=600)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert killed is not None, stderr
        rows = _rows(table)  # the sweep went on: every case has its row
        statuses = [r["status"] for r in rows]
        assert len(rows) == 4, statuses
        outcomes.append(proc.returncode)
        if proc.returncode == 0:  # it died between cases: nothing lost, every case solved
            assert statuses == ["Solve_Succeeded"] * 4 and json.loads(stdout)["failed"] == 0
            continue
        assert proc.returncode == 3, stderr
        assert "worker_died" in statuses and statuses.count("Solve_Succeeded") == 3, statuses
        died = next(r for r in rows if r["status"] == "worker_died")
        assert died["duration_s"] == "nan"
        out = json.loads(stdout)
        assert out["failed"] == 1 and out["status"] == "failed" and "1 worker_died" in stderr
        break
    assert outcomes[-1] == 3, f"no kill in {KILL_ATTEMPTS} runs hit a case in flight (exit codes {outcomes})"
