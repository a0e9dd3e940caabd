"""The command line: version, help, simulate, and the error contract."""

import json

import numpy as np
import pytest

from eyecontrol import __version__
from eyecontrol.cli import COMMANDS, build_parser, main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0
    assert __version__ in out


def test_help_lists_only_existing_commands():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    import importlib.util

    existing = {n.replace("_", "-") for n in COMMANDS
                if importlib.util.find_spec(f"eyecontrol.cli.{n}") is not None}
    assert set(sub.choices) == existing
    assert "simulate" in existing


def test_no_command_is_usage_error(capsys):
    code, _, err = run(capsys)
    assert code == 2


def test_simulate_figure13_json(capsys):
    code, out, _ = run(capsys, "simulate", "--forces", "0.7471", "0.6846", "0.7106", "0.7505", "--json",
                       "--points", "101")
    assert code == 0
    data = json.loads(out)
    final = np.array(data["final_rotation_vector_deg"])
    assert abs(np.linalg.norm(final) - 20.01) < 0.01
    assert data["max_torsion_deg"] < 1e-6
    assert len(data["t"]) == 101 and np.array(data["rotation_vector_deg"]).shape == (101, 3)
    assert np.array(data["forces_N"]).shape == (101, 4)


def test_simulate_table_and_plot(capsys, tmp_path):
    path = tmp_path / "fig13.png"
    code, out, _ = run(capsys, "simulate", "--forces", "0.7471", "0.6846", "0.7106", "0.7505",
                       "--plot", str(path), "--points", "51")
    assert code == 0
    assert "final theta [deg]" in out and "20.011" in out
    assert path.stat().st_size > 10_000


def test_simulate_drives(capsys):
    code, out, _ = run(capsys, "simulate", "--drives", "0.8", "0.7", "0.7", "0.8", "--muscle", "hill",
                       "--json", "--duration", "0.5", "--points", "11")
    assert code == 0
    assert "active_state_N" in json.loads(out)


@pytest.mark.parametrize("argv,match", [
    (["--forces", "1", "2", "3"], "needs 4 forces"),
    (["--forces", "1", "2", "3", "4", "5"], "needs 4 forces"),
    (["--forces", "1", "2", "3", "nan"], "expected a finite number"),
    (["--forces", "1", "2", "3", "inf"], "expected a finite number"),
    (["--forces", "1", "2", "3", "-inf"], "expected a finite number"),
    (["--forces", "1", "2", "3", "x"], "expected a number"),
    (["--forces", "1", "2", "3", "-1"], "--forces = -1 is outside the supported range [0, 100] N"),
    (["--forces", "1", "1", "1", "1", "--duration", "0"], "outside the supported range (0, 60] s"),
    (["--forces", "1", "1", "1", "1", "--duration", "-2"], "outside the supported range (0, 60] s"),
    (["--forces", "1", "1", "1", "1", "--duration", "100"], "--duration = 100 is outside the supported range (0, 60] s"),
    (["--forces", "1", "1", "1", "1", "--muscle", "spring"], "invalid choice"),
    (["--forces", "1", "1", "1", "1", "--plot", "/nonexistent/dir/x.png"], "does not exist"),
])
def test_simulate_bad_input_exits_2_with_one_line(capsys, argv, match):
    code, out, err = run(capsys, "simulate", *argv)
    assert code == 2
    assert match in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_simulate_out_of_range_exits_3_with_status_in_json(capsys):
    code, out, err = run(capsys, "simulate", "--forces", "0.2", "0.2", "2.0", "0.2", "--json")
    assert code == 3
    data = json.loads(out)
    assert data["converged"] is False and data["status"] in {"out_of_range", "integrator_failed"}
    assert len(err.strip().splitlines()) == 1
