"""``eyecontrol saccade --binocular`` and ``eyecontrol depth-sequence``: output, files and exit codes."""

import csv
import json
import math

import pytest

from eyecontrol.cli import main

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
    assert row["vergence_change_deg"] == pytest.approx(expected, abs=1e-6)  # measured: the list has no labels
    assert row["version_amplitude_deg"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("argv, match", [
    (["--amplitudes", "5", "--vergence-changes", "-10"], "diverge"),
    (["--amplitudes", "-5"], "must be >= 0"),
    (["--amplitudes", "0", "--vergence-changes", "0"], "only the start"),
    (["--amplitudes", "5", "--intervals", "3"], "outside"),
    (["--amplitudes", "5", "--csv", "/nonexistent/x.csv"], "does not exist"),
    (["--amplitudes", "5", "--targets", "t.csv"], "either --targets or --amplitudes"),
])
def test_depth_sequence_bad_input_exit_2(capsys, argv, match):
    assert main(["depth-sequence", "--no-progress", *argv]) == 2
    assert match in capsys.readouterr().err
