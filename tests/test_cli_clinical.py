"""``eyecontrol hess`` and ``eyecontrol motility``: JSON keys, CSV, figures and exit codes."""

import csv
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from eyecontrol.cli import main


PAPER = ("--preset", "paper")  # these tests are of the paper's four recti; the clinical default is upat


def run(capsys, command, *args):
    code = main([command, *args, *(() if "--preset" in args else PAPER)])
    out = capsys.readouterr()
    return code, out.out, out.err


def run_json(capsys, command, *args):
    code, out, err = run(capsys, command, *args, "--json")
    return code, json.loads(out), err


def test_hess_json_keys(capsys):
    code, data, err = run_json(capsys, "hess", "--palsy", "left:LR:0.3")
    assert code == 0
    assert len(data["points"]) == 9 and data["points"][4] == [0.0, 0.0] and data["points"][0] == [15.0, 15.0]
    assert data["pathology"] == {"palsy": [{"eye": "left", "muscle": "lateral", "factor": 0.3}], "recession": [],
                                 "pulley_shift": []}
    assert data["paretic_eyes"] == ["left"] and data["chart_distance_m"] is None
    for eye, other, role in (("right", "left", "primary"), ("left", "right", "secondary")):
        block = data[eye]
        assert block["fixing_eye"] == eye and block["deviating_eye"] == other and block["deviation_role"] == role
        assert np.shape(block["deviation_deg"]) == (9, 3) and len(block["primary_deviation_deg"]) == 3
    np.testing.assert_allclose(data["right"]["primary_deviation_deg"], [1.433, 0, 0], atol=1e-3)
    np.testing.assert_allclose(data["left"]["primary_deviation_deg"], [4.776, 0, 0], atol=1e-3)
    # the paretic eye cannot fix the left column: marked, null deviations, a warning, exit 0
    assert data["left"]["holdable"] == [False, True, True] * 3
    assert data["left"]["deviation_deg"][0] == [None, None, None]
    assert data["left"]["status"][0] == "not holdable" and data["status"] == "partial"
    assert ("3 of 9 chart points not solved with the left eye fixing (not holdable: no drives within the bounds "
            "hold the fixing eye there); they are marked, not dropped") in err


def test_hess_table_csv_and_plot(capsys, tmp_path):
    csv_path, png = tmp_path / "hess.csv", tmp_path / "hess.png"
    code, out, _ = run(capsys, "hess", "--palsy", "left:lateral:0.3", "--recession", "left:medial:1", "--grid", "25",
                       "--csv", str(csv_path), "--plot", str(png))
    assert code == 0
    assert "right eye fixing: left eye deviation [deg] (+ eso, + hyper, + incyclo)" in out
    with open(csv_path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 50 and set(rows[0]) == {"fixing_eye", "deviating_eye", "azimuth_deg", "elevation_deg",
                                                "horizontal_deg", "vertical_deg", "torsion_deg", "holdable",
                                                "status", "saturated"}
    centre = [r for r in rows if r["fixing_eye"] == "right" and float(r["azimuth_deg"]) == 0
              and float(r["elevation_deg"]) == 0]
    np.testing.assert_allclose(float(centre[0]["horizontal_deg"]), 0.123, atol=1e-3)
    unheld = [r for r in rows if r["holdable"] == "False"]
    assert unheld and all(r["status"] == "not holdable" and math.isnan(float(r["horizontal_deg"])) for r in unheld)
    assert png.stat().st_size > 10_000


def test_hess_finite_distance_and_single_fixing(capsys):
    code, data, _ = run_json(capsys, "hess", "--chart-distance", "0.5", "--fixing", "right", "--muscle", "hill")
    assert code == 0 and "left" not in data and data["chart_distance_m"] == 0.5
    np.testing.assert_allclose(data["right"]["deviation_deg"], 0.0, atol=1e-6)


@pytest.mark.parametrize("args, message", [
    (["--palsy", "left:lateral"], "malformed palsy 'left:lateral'"),
    (["--palsy", "cyclops:lateral:0.3"], "unknown eye 'cyclops'"),
    (["--palsy", "left:trochlear:0.3"], "unknown muscle 'trochlear'"),
    (["--palsy", "left:lateral:1.5"], r"palsy factor = 1.5 is outside the supported range \[0, 1\]"),
    (["--palsy", "left:lateral:nan"], "the value must be finite"),
    (["--recession", "left:medial:5"], "beyond what the globe allows: at most 3.84 mm"),
    (["--recession", "left:medial:-inf"], "the value must be finite"),
    (["--pulley-shift", "right:lateral:0,1"], "expected three numbers DX,DY,DZ"),
    (["--chart-distance", "inf"], "expected a finite number"),
    (["--chart-distance", "0.01"], "--chart-distance = 0.01 is outside the supported range"),
    (["--nmax", "0"], "nmax = 0 is outside the supported range"),
    (["--nmax", "0.04"], "every floor must lie below its nmax"),
    (["--grid", "16"], "invalid choice"),
    (["--fixing", "both-ish"], "invalid choice"),
    (["--ipd", "0.5"], "ipd"),
])
def test_hess_bad_input_exits_2(capsys, args, message):
    code, out, err = run(capsys, "hess", *args)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert re.search(message, err), err


def test_hess_exit_3_when_no_point_is_held(capsys):
    code, data, err = run_json(capsys, "hess", "--palsy", "left:lateral:0", "--nmax", "0.06", "--fixing", "left")
    assert code == 3 and data["status"] == "not holdable"
    assert not any(data["left"]["holdable"][k] and data["left"]["status"][k] == "ok" for k in range(9))
    assert "no chart point solved with the left eye fixing" in err


def test_hess_marks_a_saddle_fixation_in_json_and_csv(capsys, tmp_path):
    csv_path = tmp_path / "hess.csv"
    code, data, err = run_json(capsys, "hess", "--palsy", "left:lateral:0", "--nmax", "3", "--grid", "25",
                               "--fixing", "left", "--csv", str(csv_path))
    assert code == 0 and data["status"] == "partial"
    points, block = data["points"], data["left"]
    for k, (az, el) in enumerate(points):
        want = "unstable fixation" if az > 0 else ("not holdable" if az == 0 else "ok")
        assert block["status"][k] == want and block["holdable"][k] == (az < 0)
        assert (block["deviation_deg"][k] == [None] * 3) == (az >= 0)
    assert ("15 of 25 chart points not solved with the left eye fixing (not holdable: no drives within the bounds "
            "hold the fixing eye there; unstable fixation: the fixing eye's least-effort drives hold it there only "
            "at a saddle: it would drift off); they are marked, not dropped") in err
    with open(csv_path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 25
    for row, block_status in zip(rows, block["status"]):
        assert row["status"] == block_status
        assert row["holdable"] == str(block_status == "ok")
    assert sum(r["status"] == "unstable fixation" for r in rows) == 10
    assert all(r["horizontal_deg"] == "nan" for r in rows if r["status"] == "unstable fixation")


def test_hess_unwritable_output_exits_2_before_work(capsys, tmp_path):
    code, _, err = run(capsys, "hess", "--csv", str(tmp_path / "missing" / "x.csv"))
    assert code == 2 and "folder" in err and "does not exist" in err


def test_motility_json_and_plot(capsys, tmp_path):
    png = tmp_path / "motility.png"
    code, data, _ = run_json(capsys, "motility", "--palsy", "left:lateral:0.3", "--directions", "12", "--step",
                             "10", "--plot", str(png))
    assert code == 0 and png.stat().st_size > 10_000
    assert len(data["directions_deg"]) == 12 and data["eccentricities_deg"] == [0, 10, 20, 30, 40, 50]
    for eye in ("left", "right"):
        assert np.shape(data[eye]["holdable"]) == (12, 6) and len(data[eye]["largest_eccentricity_deg"]) == 12
    left = data["left"]["largest_eccentricity_deg"]
    assert left[0] < 20 and left[6] == 50  # abduction (towards the subject's left) against adduction
    assert data["right"]["largest_eccentricity_deg"] == [50.0] * 12
    assert data["nmax_N"] == {"lateral": 0.87, "superior": 0.87, "medial": 0.87, "inferior": 0.87}


def test_motility_table_and_bad_input(capsys):
    code, out, _ = run(capsys, "motility", "--directions", "4")
    assert code == 0 and "largest holdable eccentricity [deg] per direction" in out
    code, _, err = run(capsys, "motility", "--directions", "3")
    assert code == 2 and "directions = 3 is outside the supported range" in err
    code, _, err = run(capsys, "motility", "--palsy", "left:lateral:-1")
    assert code == 2 and "outside the supported range" in err


def test_console_script_lists_the_commands():
    out = subprocess.run([sys.executable, "-m", "eyecontrol", "--help"], capture_output=True, text=True, check=True)
    assert "hess" in out.stdout and "motility" in out.stdout


def test_motility_reports_the_saddles(capsys):
    code, data, err = run_json(capsys, "motility", "--palsy", "left:lateral:0", "--nmax", "3", "--directions", "8",
                               "--step", "10")
    assert code == 0
    status, holdable = np.array(data["left"]["status"]), np.array(data["left"]["holdable"])
    assert status.shape == (8, 6) and list(status[0]) == ["not holdable"] + ["unstable"] * 3 + ["holdable"] * 2
    np.testing.assert_array_equal(holdable, status == "holdable")
    assert set(np.ravel(data["right"]["status"])) == {"holdable"}
    n = int((status == "unstable").sum())
    assert (f"the left eye's least-effort drives hold {n} of 48 grid points only at a saddle (status unstable): "
            "the eye would drift off, so they count as not holdable") in err
    assert "right eye" not in err
