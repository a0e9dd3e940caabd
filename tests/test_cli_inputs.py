"""The command line against careless input: ranges, early checks, real-world CSV files, outputs over inputs."""

import csv
import json
import os

import numpy as np
import pytest

from eyecontrol.cli import main

FIG14 = ["0.5635", "0.4786", "0.5026", "0.5867"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# --- numbers that parse but make no sense: refused at parse time, with the range ----------------------------

@pytest.mark.parametrize("argv, message", [
    (["direct", "--forces", *FIG14, "--max-iter", str(2**63)],
     "--max-iter = 9223372036854775808 is outside the supported range [1, 100000]"),
    (["direct", "--forces", *FIG14, "--tol", "1e300"], "--tol = 1e+300 is outside the supported range [1e-16, 0.001]"),
    (["direct", "--forces", "1e308", "0", "0", "0"], "--forces = 1e+308 is outside the supported range [0, 100] N"),
    (["direct", "--forces", *FIG14, "--theta-max", "1e300"], "--theta-max = 1e+300 is outside"),
    (["inverse", "--alpha", "30", "--theta", "20", "--method", "qp", "--tone", "1e308"],
     "--tone = 1e+308 is outside the supported range [0, 100] N"),
    (["inverse", "--alpha", "1e300", "--theta", "20"], "--alpha = 1e+300 is outside the supported range [-360, 360]"),
    (["compare", "--step", "1e-300"], "--step = 1e-300 is outside the supported range [0.01, 90] deg"),
    (["compare", "--fmin", "1e308"], "--fmin = 1e+308 is outside"),
    (["simulate", "--forces", "1", "1", "1", "1", "--points", "1000000000"], "--points = 1000000000 is outside"),
    (["simulate", "--drives", "1e308", "1", "1", "1"], "--drives = 1e+308 is outside"),
    (["saccade", "--amplitude", "10", "--intervals", "100000"], "--intervals = 100000 is outside the supported range"),
    (["saccade", "--amplitude", "10", "--direction", "1e300"], "--direction = 1e+300 is outside"),
    (["main-sequence", "--amplitudes", "5", "10", "--intervals", "2.5"], "--intervals: expected an integer"),
])
def test_absurd_numbers_exit_2_before_any_work(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1


def test_absurd_max_iter_refused_for_a_batch_too(capsys, tmp_path):
    src = tmp_path / "forces.csv"
    src.write_text("lateral_N,superior_N,medial_N,inferior_N\n" + "\n".join([",".join(FIG14)] * 300) + "\n")
    code, out, err = run(capsys, "direct", "--input", str(src), "--max-iter", str(2**63))
    assert code == 2 and out == "" and "--max-iter = 9223372036854775808 is outside" in err


def test_batch_rows_out_of_range_name_their_line(capsys, tmp_path):
    src = tmp_path / "forces.csv"
    src.write_text("lateral_N,superior_N,medial_N,inferior_N\n0.5,0.5,0.5,0.5\n1e308,0,0,0\n")
    code, _, err = run(capsys, "direct", "--input", str(src))
    assert code == 2 and "line 3: lateral_N = 1e+308 is outside the supported range [0, 100] N" in err


@pytest.mark.parametrize("command, option, shown", [
    ("direct", "--max-iter", "range [1, 100000]"), ("direct", "--tol", "range [1e-16, 0.001]"),
    ("inverse", "--tone", "range [0, 100] N"), ("compare", "--step", "range [0.01, 90] deg"),
    ("simulate", "--points", "range [2, 100000]"), ("saccade", "--intervals", "range [5, 1000]"),
    ("main-sequence", "--amplitudes", "range (0, 40] deg"),
])
def test_help_documents_every_range(capsys, command, option, shown):
    code, out, _ = run(capsys, command, "--help")
    text = " ".join(out.split())
    assert code == 0 and option in text and shown in text


def test_non_finite_result_is_never_success(capsys, monkeypatch):
    import eyecontrol.cli.inverse as cli_inverse

    real = cli_inverse.closed_form_forces

    def overflowing(*args, **kwargs):
        r = real(*args, **kwargs)
        r.residual_torque_Nm = np.full_like(np.asarray(r.residual_torque_Nm, dtype=float), np.inf)
        return r
    monkeypatch.setattr(cli_inverse, "closed_form_forces", overflowing)
    code, out, err = run(capsys, "inverse", "--alpha", "30", "--theta", "20", "--json")
    assert code == 3 and json.loads(out)["converged"] is False
    assert "the residual torque is not finite" in err


# --- messages with every digit, and input refused as input --------------------------------------------------

def test_out_of_range_message_shows_the_digits(capsys):
    code, _, err = run(capsys, "inverse", "--alpha", "30", "--theta", "50.0000001")
    assert code == 2 and "--theta = 50.0000001 is outside the supported range [0, 50] deg" in err


def test_start_orientation_out_of_range_is_bad_input(capsys):
    code, _, err = run(capsys, "simulate", "--forces", "0.7", "0.7", "0.7", "0.7", "--from-theta", "85")
    assert code == 2 and "--from-theta = 85 is outside the supported range [0, 50] deg" in err
    assert "forces" not in err


# --- every check before any solve ---------------------------------------------------------------------------

def test_unknown_plot_format_fails_before_the_csv_is_written(capsys, tmp_path):
    table, figure = tmp_path / "cmp.csv", tmp_path / "cmp.xyz"
    code, _, err = run(capsys, "compare", "--step", "10", "--csv", str(table), "--plot", str(figure))
    assert code == 2 and "unknown image format 'xyz'" in err and "png" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command, argv", [
    ("saccade", ["--amplitude", "10", "--plot", "{tmp}/s.xyz"]),
    ("saccade", ["--amplitude", "10", "--plot", "{tmp}/missing/s.png"]),
    ("main-sequence", ["--amplitudes", "5", "10", "--csv", "{tmp}/ms.csv", "--plot", "{tmp}/ms.csv"]),
    ("main-sequence", ["--amplitudes", "5", "10", "--csv", "{tmp}"]),
    ("main-sequence", ["--amplitudes", "5", "60"]),
])
def test_saccade_commands_check_everything_before_solving(capsys, monkeypatch, tmp_path, command, argv):
    import eyecontrol.cli.main_sequence as cli_ms
    import eyecontrol.cli.saccade as cli_sac

    def no_solve(*args, **kwargs):
        raise AssertionError("a solve started before the arguments were checked")
    monkeypatch.setattr(cli_sac, "solve_saccade", no_solve)
    monkeypatch.setattr(cli_ms, "run_cases", no_solve)
    code, _, err = run(capsys, command, *[a.format(tmp=tmp_path) for a in argv], "--no-progress"
                       if command == "main-sequence" else "--json")
    assert code == 2 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


# --- files from the real world ------------------------------------------------------------------------------

def test_csv_with_a_byte_order_mark_is_read(capsys, tmp_path):
    src = tmp_path / "bom.csv"
    src.write_bytes(b"\xef\xbb\xbfalpha_deg,theta_deg\r\n30,20\r\n")
    code, out, err = run(capsys, "inverse", "--input", str(src), "--json")
    assert code == 0, err
    np.testing.assert_allclose(json.loads(out)["forces_N"], [[0.7471, 0.6846, 0.7106, 0.7505]], atol=0.5e-4)


def test_csv_with_a_byte_that_is_not_utf8_names_the_line(capsys, tmp_path):
    src = tmp_path / "latin1.csv"
    src.write_bytes(b"alpha_deg,theta_deg,note\n0,20,ok\n10,20,caf\xe9\n")  # in a column that is not used
    code, _, err = run(capsys, "inverse", "--input", str(src))
    assert code == 2 and f"{src}: line 3: byte 0xe9 is not UTF-8" in err and "Traceback" not in err


def test_csv_with_a_duplicated_column_is_refused(capsys, tmp_path):
    src = tmp_path / "dup.csv"
    src.write_text("alpha_deg,theta_deg,theta_deg\n0,20,30\n")
    code, _, err = run(capsys, "inverse", "--input", str(src))
    assert code == 2 and "line 1: column 'theta_deg' appears more than once" in err


# --- data safety --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("how", ["same", "relative", "symlink", "hardlink"])
@pytest.mark.parametrize("command, header, row", [
    ("inverse", "alpha_deg,theta_deg,extra", "30,20,keep me"),
    ("direct", "lateral_N,superior_N,medial_N,inferior_N,extra", ",".join(FIG14) + ",keep me"),
])
def test_output_over_the_input_is_refused(capsys, tmp_path, monkeypatch, how, command, header, row):
    src = tmp_path / "in.csv"
    src.write_text(f"{header}\n{row}\n")
    before = src.read_bytes()
    monkeypatch.chdir(tmp_path)
    out = {"same": str(src), "relative": "./in.csv", "symlink": str(tmp_path / "link.csv"),
           "hardlink": str(tmp_path / "hard.csv")}[how]
    if how == "symlink":
        os.symlink(src, out)
    if how == "hardlink":
        os.link(src, out)
    code, _, err = run(capsys, command, "--input", str(src), "--output", out)
    assert code == 2 and "refusing to write --output" in err and "same file as --input" in err
    assert src.read_bytes() == before


def test_failing_inverse_batch_writes_every_row_and_names_the_line(capsys, tmp_path):
    src, dst = tmp_path / "in.csv", tmp_path / "out.csv"
    src.write_text("alpha_deg,theta_deg\n0,1\n\n30,30\n10,1\n")
    code, out, err = run(capsys, "inverse", "--input", str(src), "--output", str(dst), "--method", "qp",
                         "--solver", "exact", "--fmax", "0.1", "--json")
    assert code == 3
    assert f"{src}: line 4: " in err and "index" not in err and "fmax = 0.1 N is binding" in err
    assert json.loads(out)["status"] == "infeasible"
    with open(dst) as handle:
        rows = list(csv.DictReader(handle))
    assert [r["status"] for r in rows] == ["optimal", "infeasible", "optimal"]
    assert rows[1]["lateral_N"] == "nan" and float(rows[2]["inferior_N"]) > 0


def _partial(path, settings, rows):
    header = ("amplitude_deg,duration_s,peak_velocity_deg_s,acceleration_fraction,status,iterations,"
              "solve_time_s,reference_duration_s")
    path.write_text("# eyecontrol partial " + json.dumps(settings, sort_keys=True) + "\n" + header + "\n"
                    + "".join(r + "\n" for r in rows))


SETTINGS = {"command": "main-sequence", "direction_deg": 0.0, "intervals": 20, "muscle": "linear", "preset": "paper"}


def test_main_sequence_resumes_from_its_partial(capsys, tmp_path):
    out = tmp_path / "ms.csv"
    # a finished 5 deg row with a duration no solve would give: kept, not recomputed
    _partial(tmp_path / "ms.csv.partial", SETTINGS, ["5.0,0.5,1.0,0.5,Solve_Succeeded,1,0.0,0.032"])
    code, stdout, err = run(capsys, "main-sequence", "--amplitudes", "10", "5", "--intervals", "20", "--csv",
                            str(out), "--no-progress", "--json")
    assert code == 0, err
    assert "resuming from" in err and "1 of 2 cases done" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ms.csv"]
    with open(out) as handle:
        rows = list(csv.DictReader(handle))
    assert [r["amplitude_deg"] for r in rows] == ["10.0", "5.0"]  # in the order asked for
    assert rows[1]["duration_s"] == "0.5" and 0.03 < float(rows[0]["duration_s"]) < 0.06
    assert [r["duration_s"] for r in json.loads(stdout)["rows"]] == [float(rows[0]["duration_s"]), 0.5]


def test_main_sequence_refuses_a_partial_from_other_settings(capsys, tmp_path):
    partial = tmp_path / "ms.csv.partial"
    _partial(partial, {**SETTINGS, "intervals": 50}, ["5.0,0.5,1.0,0.5,Solve_Succeeded,1,0.0,0.032"])
    before = partial.read_bytes()
    code, _, err = run(capsys, "main-sequence", "--amplitudes", "5", "10", "--intervals", "20", "--csv",
                       str(tmp_path / "ms.csv"), "--no-progress")
    assert code == 2 and "was written with other settings (intervals = 50 there, 20 now)" in err
    assert partial.read_bytes() == before and not (tmp_path / "ms.csv").exists()
