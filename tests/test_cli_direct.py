"""``eyecontrol direct``: output, JSON keys, batch CSV and exit codes."""

import csv
import json

import numpy as np
import pytest

from eyecontrol.cli import main
from tolerances import FIG14_THETA_DEG

FIG14 = ["0.5635", "0.4786", "0.5026", "0.5867"]


def run_json(capsys, *args):
    code = main(["direct", *args, "--json"])
    out = capsys.readouterr()
    return code, json.loads(out.out), out.err


@pytest.mark.parametrize("method, model", [("recursive", "listing"), ("newton", "listing"), ("newton", "pulley")])
def test_json_keys_and_values(capsys, method, model):
    code, data, _ = run_json(capsys, "--forces", *FIG14, "--method", method, "--model", model)
    assert code == 0
    for key in ("theta_deg", "axis", "alpha_deg", "rotation_vector_deg", "iterations", "converged",
                "status", "residual"):
        assert key in data
    assert data["converged"] is True and data["status"] == "converged"
    np.testing.assert_allclose(data["theta_deg"], 20.005917, atol=1e-6)
    np.testing.assert_allclose(data["axis"], [0.866205, 0.499689, 0.0], atol=1e-6)
    np.testing.assert_allclose(data["alpha_deg"], 29.9794, atol=1e-4)
    assert abs(data["rotation_vector_deg"][2]) < 1e-9
    if method == "recursive":
        assert data["iterations"] == 41 == len(data["trace_theta_deg"])
        np.testing.assert_allclose(data["trace_theta_deg"][0], 9.7299, atol=FIG14_THETA_DEG)
    else:
        assert "trace_theta_deg" not in data and data["iterations"] <= 8


def test_table_output(capsys):
    assert main(["direct", "--forces", *FIG14, "--method", "recursive"]) == 0
    out = capsys.readouterr().out
    assert "theta_deg" in out and "20.0059" in out and "converged" in out


@pytest.mark.parametrize(
    "forces, message",
    [(["1", "2", "3"], "needs 4 forces"), (["1", "2", "3", "4", "5"], "needs 4 forces"),
     (["0.1", "-0.2", "0.1", "0.1"], "--forces = -0.2 is outside the supported range [0, 100] N"), (["0.1", "nan", "0.1", "0.1"], "finite"),
     (["0.1", "inf", "0.1", "0.1"], "finite")],
)
def test_bad_forces_exit_2(capsys, forces, message):
    assert main(["direct", "--forces", *forces]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args", [["--method", "bisection"], ["--model", "hill"],
                                  ["--method", "recursive", "--model", "pulley"], ["--solver", "ipopt"]])
def test_unknown_method_or_model_exit_2(capsys, args):
    assert main(["direct", "--forces", *FIG14, *args]) == 2
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("method", ["recursive", "newton"])
def test_out_of_range_exit_3_with_last_iterate(capsys, method):
    code, data, err = run_json(capsys, "--forces", "0.9", "0", "0", "0.8", "--method", method)
    assert code == 3 and data["status"] == "out_of_range" and data["converged"] is False
    assert data["last_iterate"]["theta_deg"] > 50
    assert "outside the supported range" in err


def test_not_converged_exit_3(capsys):
    code, data, _ = run_json(capsys, "--forces", *FIG14, "--method", "recursive", "--max-iter", "5")
    assert code == 3 and data["status"] == "not_converged"
    assert len(data["last_iterate"]["trace_theta_deg"]) == 5


def test_theta_max_option(capsys):
    assert main(["direct", "--forces", "0.6", "0", "0", "0.5"]) == 3  # 70 deg, beyond the default 50
    assert main(["direct", "--forces", "0.6", "0", "0", "0.5", "--theta-max", "90"]) == 0
    assert main(["direct", "--forces", "0.6", "0", "0", "0.5", "--theta-max", "120"]) == 2  # beyond the model
    assert main(["direct", "--forces", *FIG14, "--theta-max", "15"]) == 3


def _write(path, rows, header="lateral_N,superior_N,medial_N,inferior_N"):
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return str(path)


@pytest.mark.parametrize("method, model", [("recursive", "listing"), ("newton", "pulley")])
def test_batch_csv(tmp_path, capsys, method, model):
    src = _write(tmp_path / "in.csv", [",".join(FIG14), "0,0,0,0", "0.25,0,0,0.2"])
    dst = tmp_path / "out.csv"
    assert main(["direct", "--input", src, "--output", str(dst), "--method", method, "--model", model]) == 0
    rows = list(csv.DictReader(dst.open()))
    assert len(rows) == 3
    for key in ("lateral_N", "theta_deg", "axis_x", "axis_y", "axis_z", "rotation_vector_x_deg",
                "rotation_vector_y_deg", "rotation_vector_z_deg", "status"):
        assert key in rows[0]
    np.testing.assert_allclose(float(rows[0]["theta_deg"]), 20.005917, atol=1e-6)
    assert float(rows[1]["theta_deg"]) == 0.0
    capsys.readouterr()
    code, single, _ = run_json(capsys, "--forces", "0.25", "0", "0", "0.2", "--method", method, "--model", model)
    assert code == 0
    np.testing.assert_allclose(float(rows[2]["theta_deg"]), single["theta_deg"], atol=1e-10)


def test_batch_csv_bad_row_names_line(tmp_path, capsys):
    src = _write(tmp_path / "in.csv", [",".join(FIG14), "0.1,0.1,oops,0.1"])
    assert main(["direct", "--input", src]) == 2
    assert "line 3" in capsys.readouterr().err
    src = _write(tmp_path / "neg.csv", [",".join(FIG14), ",".join(FIG14), "0.1,-0.1,0.1,0.1"])
    assert main(["direct", "--input", src]) == 2
    assert "line 4" in capsys.readouterr().err
    src = _write(tmp_path / "short.csv", ["0.1,0.1,0.1"])
    assert main(["direct", "--input", src]) == 2
    assert "line 2" in capsys.readouterr().err


def test_batch_with_failing_row_exit_3_names_line(tmp_path, capsys):
    src = _write(tmp_path / "in.csv", [",".join(FIG14), "0.9,0,0,0.8"])
    dst = tmp_path / "out.csv"
    code = main(["direct", "--input", src, "--output", str(dst), "--json"])
    out = capsys.readouterr()
    assert code == 3 and "line(s) 3" in out.err
    data = json.loads(out.out)
    assert data["status"] == "out_of_range"
    statuses = [r["status"] for r in csv.DictReader(dst.open())]
    assert statuses == ["converged", "out_of_range"]


def test_output_without_input_exit_2(tmp_path, capsys):
    assert main(["direct", "--forces", *FIG14, "--output", str(tmp_path / "x.csv")]) == 2
    assert "--input" in capsys.readouterr().err


def test_forces_and_input_are_exclusive(tmp_path, capsys):
    src = _write(tmp_path / "in.csv", [",".join(FIG14)])
    assert main(["direct", "--forces", *FIG14, "--input", src]) == 2
    assert "not allowed with" in capsys.readouterr().err
