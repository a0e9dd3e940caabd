"""``--cost`` on ``saccade`` and ``main-sequence``, and ``compare-costs``: output and exit codes."""

import csv
import json

import pytest

from eyecontrol.cli import main
from eyecontrol.saccade.compare_costs import COMPARE_COLUMNS


@pytest.mark.parametrize("argv, match", [
    (["saccade", "--amplitude", "10", "--cost", "fast"],
     "invalid choice: 'fast' (choose from 'effort', 'min-variance', 'min-variance+time', 'min-jerk')"),
    (["saccade", "--amplitude", "10", "--cost", "min-variance", "--noise-constant", "-0.01"],
     "--noise-constant = -0.01 is outside the supported range (0, 1] s^0.5"),
    (["saccade", "--amplitude", "10", "--cost", "min-variance+time", "--fixation-period", "-0.05"],
     "--fixation-period = -0.05 is outside the supported range [0, 1] s"),
    (["saccade", "--amplitude", "10", "--noise-constant", "0.02"],
     "--noise-constant does not apply to the effort cost"),
    (["saccade", "--amplitude", "10", "--cost", "min-jerk", "--time-weight", "1"],
     "--time-weight does not apply to the min-jerk cost (its parameters: effort_weight)"),
    (["saccade", "--amplitude", "10", "--cost", "min-variance", "--force-weight", "1"],
     "--force-weight does not apply to the min-variance cost (its parameters: fixation_s, noise_constant)"),
    (["saccade", "--amplitude", "10", "--cost", "min-variance+time", "--force-weight", "-1"],
     "--force-weight = -1 is outside the supported range [0, 100] deg^2/N^2"),
    (["saccade", "--amplitude", "10", "--cost", "min-variance+time", "--jerk-weight", "11"],
     "--jerk-weight = 11 is outside the supported range [0, 10] deg^2"),
    (["saccade", "--amplitude", "10", "--cost", "min-variance", "--jerk-weight", "0.01"],
     "--jerk-weight does not apply to the min-variance cost"),
    (["main-sequence", "--amplitudes", "5", "--cost", "min-variance+time", "--jerk-weight", "inf"], "finite"),
    (["main-sequence", "--amplitudes", "5", "--cost", "min-variance", "--fixation-period", "nan"], "finite"),
    (["compare-costs", "--costs", "effort", "nope"], "invalid choice: 'nope'"),
    (["compare-costs", "--amplitudes", "5", "--noise-constant", "-1"], "--noise-constant = -1 is outside"),
    (["compare-costs", "--amplitudes", "5", "--fixation-period", "-1"], "--fixation-period = -1 is outside"),
    (["compare-costs", "--amplitudes", "0"], "--amplitudes = 0 is outside the supported range (0, 40] deg"),
])
def test_bad_cost_input_exits_2_before_any_solve(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_saccade_json_gains_the_cost(capsys):
    assert main(["saccade", "--amplitude", "10", "--direction", "90", "--cost", "min-variance", "--intervals", "20",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cost"] == "min-variance" and out["mode"] == "fixed" and out["converged"] is True
    assert out["duration_s"] == pytest.approx(0.043, rel=1e-12)  # the human duration, fixed
    assert out["weights"] == {"noise_constant": 0.01, "fixation_s": 0.01}
    assert 0 < out["endpoint_sd_deg"] < 1 and out["variance_deg2"] == pytest.approx(out["endpoint_sd_deg"] ** 2)
    assert out["fixed_point"][-1]["weight_change"] <= 1e-4 < out["fixed_point"][0]["weight_change"]
    assert main(["saccade", "--amplitude", "10", "--intervals", "20", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cost"] == "effort" and out["variance_deg2"] is None and out["fixed_point"] == []


@pytest.mark.slow
def test_a_failed_cost_solve_exits_3_with_its_status(capsys):
    code = main(["saccade", "--amplitude", "30", "--cost", "min-variance", "--duration", "0.006", "--intervals", "10",
                 "--json"])
    captured = capsys.readouterr()
    assert code == 3
    out = json.loads(captured.out)
    assert out["converged"] is False and out["status"] and out["status"] != "Solve_Succeeded"
    assert "IPOPT status" in captured.err and "Solve_Succeeded" not in captured.err


@pytest.mark.slow
def test_compare_costs_writes_rows_csv_and_plot(capsys, tmp_path):
    csv_path, plot = tmp_path / "costs.csv", tmp_path / "costs.png"
    code = main(["compare-costs", "--amplitudes", "5", "--costs", "effort", "min-jerk", "--intervals", "20",
                 "--csv", str(csv_path), "--plot", str(plot), "--json", "--no-progress"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["converged"] is True and out["costs"] == ["effort", "min-jerk"]
    rows = out["rows"]
    assert [r["cost"] for r in rows] == ["effort", "min-jerk"] and all(r["amplitude_deg"] == 5 for r in rows)
    assert set(COMPARE_COLUMNS) <= set(rows[0])
    jerk = rows[1]
    assert jerk["duration_error"] == pytest.approx(0.0, abs=1e-12)  # min-jerk runs at the human duration
    assert jerk["n_peaks"] == 1 and 0.45 < jerk["acceleration_fraction"] <= 0.5
    assert out["cost_details"]["min-jerk"]["citation"].startswith("Flash & Hogan 1985")
    with open(csv_path) as handle:
        table = list(csv.DictReader(handle))
    assert [r["cost"] for r in table] == ["effort", "min-jerk"] and list(table[0]) == list(COMPARE_COLUMNS)
    assert plot.stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["costs.csv", "costs.png"]  # no temporary files left


@pytest.mark.slow
def test_main_sequence_with_a_cost(capsys):
    assert main(["main-sequence", "--amplitudes", "5", "--cost", "min-jerk", "--intervals", "20", "--json",
                 "--no-progress"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cost"] == "min-jerk" and out["rows"][0]["duration_s"] == pytest.approx(0.032, rel=1e-12)
