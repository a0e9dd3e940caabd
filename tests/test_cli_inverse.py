"""``eyecontrol inverse`` and ``eyecontrol compare``: outputs and every exit code of the command-line contract."""

import csv
import re
import json

import numpy as np
import pytest

from eyecontrol.cli import main
from tolerances import PRINTED_4DP, QP_FORCE_ATOL, TORQUE_RESIDUAL_NM


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_closed_form_json_reproduces_figure_11(capsys):
    code, out, err = run(capsys, "inverse", "--alpha", "30", "--theta", "20", "--json")
    assert code == 0, err
    payload = json.loads(out)
    np.testing.assert_allclose(payload["forces_N"], [0.7471, 0.6846, 0.7106, 0.7505], atol=PRINTED_4DP)
    assert payload["method"] == "closed-form" and payload["solver"] == "closed-form"
    assert payload["residual_torque_Nm"] < TORQUE_RESIDUAL_NM
    assert payload["muscles"] == ["lateral", "superior", "medial", "inferior"]
    assert {"effort_N2", "status", "converged", "timings"} <= set(payload)


def test_qp_json_and_table(capsys):
    code, out, _ = run(capsys, "inverse", "--alpha", "0", "--theta", "20", "--method", "qp", "--json")
    assert code == 0
    payload = json.loads(out)
    np.testing.assert_allclose(payload["forces_N"], [0.02990233, 0.0, 0.02990233, 0.24773923], atol=1e-8)
    assert payload["solver"] == "osqp" and payload["converged"] is True and payload["fmax_N"] is None
    code, out, _ = run(capsys, "inverse", "--alpha", "0", "--theta", "20", "--method", "qp", "--solver", "exact",
                       "--tone", "0.5", "--fmin", "0.1", "--fmax", "2")
    assert code == 0 and "inferior" in out and "exact" in out


def test_batch_csv_round_trip(capsys, tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("alpha_deg,theta_deg\n0,20\n45,20\n\n90,20\n")
    dst = tmp_path / "out.csv"
    code, out, err = run(capsys, "inverse", "--input", str(src), "--output", str(dst))
    assert code == 0, err
    with open(dst) as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0])[:6] == ["alpha_deg", "theta_deg", "lateral_N", "superior_N", "medial_N", "inferior_N"]
    forces = np.array([[float(r[k]) for k in list(rows[0])[2:6]] for r in rows])
    np.testing.assert_allclose(forces, [[0.7344, 0.6729, 0.7344, 0.7506], [0.7496, 0.6969, 0.6969, 0.7496],
                                        [0.7506, 0.7344, 0.6729, 0.7344]], atol=PRINTED_4DP)
    code, out, _ = run(capsys, "inverse", "--input", str(src), "--method", "qp", "--solver", "daqp", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["n"] == 3 and len(payload["forces_N"]) == 3
    exact = json.loads(run(capsys, "inverse", "--input", str(src), "--method", "qp", "--solver", "exact",
                           "--json")[1])
    np.testing.assert_allclose(payload["forces_N"], exact["forces_N"], atol=QP_FORCE_ATOL)


@pytest.mark.parametrize("argv, match", [
    (["--alpha", "0", "--theta", "nan"], "expected a finite number"),
    (["--alpha", "abc", "--theta", "10"], "expected a number"),
    (["--alpha", "0", "--theta", "inf"], "expected a finite number"),
    (["--alpha", "0", "--theta", "55"], r"outside the supported range \[0, 50\] deg"),
    (["--alpha", "0", "--theta", "-1"], "outside the supported range"),
    (["--alpha", "0", "--theta", "70", "--theta-max", "60"], r"outside the supported range \[0, 60\] deg"),
    (["--alpha", "0", "--theta", "10", "--theta-max", "120"], r"--theta-max = 120 is outside the supported range \(0, 90\] deg"),
    (["--alpha", "0", "--theta", "10", "--method", "newton"], "invalid choice: 'newton'"),
    (["--alpha", "0", "--theta", "10", "--method", "qp", "--solver", "nosuch"],
     r"unknown or uninstalled QP solver 'nosuch'; installed: .*osqp"),
    (["--alpha", "0", "--theta", "10", "--method", "qp", "--fmin", "1", "--fmax", "0.5"],
     "--fmin 1 N is larger than --fmax 0.5 N"),
    (["--alpha", "0", "--theta", "10", "--fmax", "1"], "--fmax applies only to --method qp"),
    (["--alpha", "0"], "give --alpha DEG and --theta DEG"),
])
def test_bad_input_exits_2(capsys, argv, match):
    code, out, err = run(capsys, "inverse", *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert re.search(match, err), err


def test_malformed_csv_row_names_the_line(capsys, tmp_path):
    src = tmp_path / "bad.csv"
    src.write_text("alpha_deg,theta_deg\n0,20\n30,twenty\n")
    code, _, err = run(capsys, "inverse", "--input", str(src))
    assert code == 2 and "line 3: theta_deg is not a number: 'twenty'" in err
    src.write_text("alpha_deg,theta_deg\n0,20\n30,nan\n")
    code, _, err = run(capsys, "inverse", "--input", str(src))
    assert code == 2 and "line 3: theta_deg must be finite" in err
    src.write_text("alpha_deg,theta_deg\n0,20\n30,80\n")
    code, _, err = run(capsys, "inverse", "--input", str(src))
    assert code == 2 and "line 3: theta_deg = 80 is outside" in err
    src.write_text("alpha_deg,theta_deg\n0,20\n\n30,80\n")  # a blank line still counts
    code, _, err = run(capsys, "inverse", "--input", str(src))
    assert code == 2 and "line 4: theta_deg = 80 is outside" in err


def test_infeasible_exits_3_and_names_the_bound(capsys):
    code, out, err = run(capsys, "inverse", "--alpha", "0", "--theta", "30", "--method", "qp", "--fmax", "0.01")
    assert code == 3 and "upper bound fmax = 0.01 N is binding" in err and "Traceback" not in err
    code, out, err = run(capsys, "inverse", "--alpha", "0", "--theta", "30", "--method", "qp", "--fmax", "0.01",
                         "--json")
    payload = json.loads(out)
    assert code == 3 and payload["status"] == "infeasible" and payload["exit_code"] == 3
    assert "nan" not in out.lower()


def test_infeasible_batch_row_exits_3(capsys, tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("alpha_deg,theta_deg\n0,1\n30,30\n")
    code, _, err = run(capsys, "inverse", "--input", str(src), "--method", "qp", "--solver", "exact", "--fmax", "0.1")
    assert code == 3 and "alpha = 30 deg, theta = 30 deg" in err and "fmax = 0.1 N is binding" in err


def test_compare_csv_plot_and_json(capsys, tmp_path):
    table, figure = tmp_path / "cmp.csv", tmp_path / "cmp.png"
    code, out, err = run(capsys, "compare", "--theta-max", "20", "--step", "10", "--tone", "0.2",
                         "--csv", str(table), "--plot", str(figure), "--json")
    assert code == 0, err
    payload = json.loads(out)
    assert payload["summary"]["points"] == 24 * 3
    assert figure.stat().st_size > 10_000
    with open(table) as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 72
    row = rows[1]  # alpha = 0, theta = 10
    assert float(row["theta_deg"]) == 10.0
    for m in ("lateral", "superior", "medial", "inferior"):
        assert float(row[f"diff_{m}_N"]) == pytest.approx(float(row[f"qp_{m}_N"]) - float(row[f"cf_{m}_N"]))
    assert 0 <= float(row["qp_cci"]) <= float(row["cf_cci"]) <= 1
    assert payload["summary"]["qp"]["mean_effort_N2"] < payload["summary"]["closed_form"]["mean_effort_N2"]


def test_compare_table_and_bad_input(capsys):
    code, out, _ = run(capsys, "compare", "--theta-max", "10", "--step", "5")
    assert code == 0 and "mean co-contraction" in out and "co-contraction index = 2 [min" in out
    code, _, err = run(capsys, "compare", "--theta-max", "60")
    assert code == 2 and "--theta-max = 60 is outside the supported range [0, 50] deg" in err
    code, _, err = run(capsys, "compare", "--step", "-1")
    assert code == 2


def test_compare_bounds(capsys):
    code, out, _ = run(capsys, "compare", "--step", "10", "--tone", "0.3", "--fmin", "0.1", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["fmin_N"] == 0.1 and data["fmax_N"] is None
    assert data["summary"]["qp"]["min_force_N"] >= 0.1 - QP_FORCE_ATOL
    code, _, err = run(capsys, "compare", "--step", "10", "--fmax", "0.1")
    assert code == 3 and "the upper bound fmax = 0.1 N is binding" in err
    code, _, err = run(capsys, "compare", "--fmin", "1", "--fmax", "0.5")
    assert code == 2 and "--fmin 1 N is larger than --fmax 0.5 N" in err
