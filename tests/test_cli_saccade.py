"""``eyecontrol saccade`` and ``eyecontrol main-sequence``: output and exit codes."""

import json

import pytest

from eyecontrol.cli import main

KEYS = ("duration_s", "peak_velocity_deg_s", "final_error_deg", "max_torsion_deg", "status", "iterations",
        "solve_time_s", "t", "rotation_vector_deg", "angular_velocity_deg_s", "forces_N", "drive")


def test_saccade_json_and_plot(capsys, tmp_path):
    plot = tmp_path / "sac.png"
    code = main(["saccade", "--amplitude", "20", "--direction", "45", "--duration", "0.065",
                 "--intervals", "100", "--json", "--plot", str(plot)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    for key in KEYS:
        assert key in out
    assert out["status"] == "Solve_Succeeded" and out["converged"] is True
    assert out["final_error_deg"] < 0.01 and out["max_torsion_deg"] < 0.1
    n = len(out["t"])
    assert len(out["forces_N"]) == n and len(out["forces_N"][0]) == 4 and len(out["drive"]) == n
    assert len(out["rotation_vector_deg"][0]) == 3
    assert plot.stat().st_size > 0


@pytest.mark.parametrize("argv, match", [
    (["--amplitude", "0"], "(0 deg) is outside the supported range (0, 40] deg"),
    (["--amplitude", "-3"], "(-3 deg) is outside the supported range (0, 40] deg"),
    (["--amplitude", "60"], "(60 deg) is outside the supported range (0, 40] deg"),
    (["--amplitude", "10", "--intervals", "4"], "intervals = 4 is outside the supported range [5, 1000]"),
    (["--amplitude", "10", "--from-theta", "80"], "(80 deg) is outside the supported range [0, 45] deg"),
    (["--amplitude", "10", "--duration", "2"], "duration = 2 is outside the supported range [0.005, 0.5] s"),
])
def test_saccade_bad_input_exit_2(capsys, argv, match):
    assert main(["saccade", *argv]) == 2
    assert match in capsys.readouterr().err


@pytest.mark.parametrize("value, match", [("nan", "finite"), ("inf", "finite"), ("abc", "expected a number")])
def test_saccade_non_finite_exit_2(capsys, value, match):
    assert main(["saccade", "--amplitude", value]) == 2
    assert match in capsys.readouterr().err


def test_saccade_too_short_exit_3(capsys):
    code = main(["saccade", "--amplitude", "30", "--duration", "0.006", "--intervals", "10", "--json"])
    captured = capsys.readouterr()
    assert code == 3
    out = json.loads(captured.out)
    assert out["converged"] is False and out["status"] and out["status"] != "Solve_Succeeded"
    assert "IPOPT status" in captured.err


def test_main_sequence_bad_input_exit_2(capsys, tmp_path):
    assert main(["main-sequence", "--amplitudes", "5", "0", "--no-progress"]) == 2
    assert "amplitudes[1] = 0 rad (0 deg) is outside the supported range" in capsys.readouterr().err
    assert main(["main-sequence", "--amplitudes", "5", "--csv", str(tmp_path / "no" / "x.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["main-sequence", "--amplitudes", "5", "--intervals", "3", "--no-progress"]) == 2
