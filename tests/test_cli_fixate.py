"""``eyecontrol fixate``: JSON keys, the table, batch CSV, and every bad-input row of the exit-code table."""

import csv
import json
import math

import numpy as np
import pytest

from eyecontrol.binocular import fixate
from eyecontrol.cli import main
from tolerances import L2_FIXED_RESIDUAL_SHARE, TORQUE_RESIDUAL_NM



def run(capsys, *argv):
    code = main(["fixate", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_keys_and_numbers(capsys):
    code, out, err = run(capsys, "--target", "0", "0", "0.25", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert {"target_m", "vergence_deg", "version_deg", "cyclovergence_deg", "rule"} <= set(d)
    for eye in ("left", "right"):
        assert {"rotation_vector_deg", "gaze", "alpha_deg", "theta_deg", "torsion_deg", "forces_N",
                "residual_torque_Nm"} <= set(d[eye])
        np.testing.assert_allclose(d[eye]["theta_deg"], math.degrees(math.atan(0.0315 / 0.25)), atol=1e-12)
        np.testing.assert_allclose(d[eye]["forces_N"], fixate([0, 0, 0.25]).eye(eye).forces, atol=1e-15)
        assert d[eye]["residual_torque_Nm"] < TORQUE_RESIDUAL_NM
    np.testing.assert_allclose(d["vergence_deg"], math.degrees(2 * math.atan(0.0315 / 0.25)), atol=1e-12)
    assert d["rule"] == "listing" and d["version_deg"] == [0.0, 0.0] and d["cyclovergence_deg"] == 0.0
    # head-frame rotation vectors: the mirror flips the horizontal component between the eyes
    np.testing.assert_allclose(d["left"]["rotation_vector_deg"], np.multiply(d["right"]["rotation_vector_deg"],
                                                                             [1, -1, -1]), atol=1e-12)


def test_table_and_version_form(capsys):
    code, out, err = run(capsys, "--version-deg", "10", "-5", "--distance", "0.5", "--rule", "l2")
    assert code == 0, err
    assert "vergence" in out and "rule l2 (gain 0.23), pulleys active" in out
    assert out.count("left") == 1 and "right" in out and "medial_N" in out
    code, out2, _ = run(capsys, "--version-deg", "10", "-5", "--distance", "0.5", "--rule", "l2", "--json")
    d = json.loads(out2)
    np.testing.assert_allclose(d["version_deg"], [10.0, -5.0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(d["target_m"]), 0.5, rtol=1e-15)
    assert d["left"]["torsion_deg"] < 0 and d["right"]["torsion_deg"] < 0  # L2 in downgaze: extorsion


def test_qp_options_as_in_inverse(capsys):
    code, out, err = run(capsys, "--target", "0.1", "0", "0.4", "--method", "qp", "--solver", "daqp", "--tone",
                         "0.3", "--fmin", "0.05", "--fmax", "2", "--json")
    assert code == 0, err
    d = json.loads(out)
    ref = fixate([0.1, 0, 0.4], method="qp", solver="exact", tone=0.3, fmin=0.05, fmax=2.0)
    np.testing.assert_allclose(d["left"]["forces_N"], ref.left.forces, atol=1e-8)
    assert d["solver"] == "daqp" and min(d["right"]["forces_N"]) >= 0.05


def test_batch_csv_has_prefixed_columns(capsys, tmp_path):
    src, dst = tmp_path / "targets.csv", tmp_path / "out.csv"
    src.write_text("x_m,y_m,z_m\n0,0,0.25\n\n0.1,-0.05,0.6\n-0.1,0.05,1.5\n")
    code, out, err = run(capsys, "--input", str(src), "--output", str(dst), "--rule", "l2")
    assert code == 0, err and "wrote 3 rows" in out
    with open(dst) as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 3
    for col in ("x_m", "vergence_deg", "left_rotation_vector_x_deg", "left_alpha_deg", "left_theta_deg",
                "left_torsion_deg", "left_lateral_N", "right_inferior_N", "right_residual_torque_Nm"):
        assert col in rows[0]
    ref = fixate([[0, 0, 0.25], [0.1, -0.05, 0.6], [-0.1, 0.05, 1.5]], rule="l2")
    got = np.array([[float(r[f"{e}_{m}_N"]) for e in ("left", "right") for m in
                     ("lateral", "superior", "medial", "inferior")] for r in rows])
    np.testing.assert_allclose(got, np.hstack([ref.left.forces, ref.right.forces]), rtol=0, atol=1e-15)
    np.testing.assert_allclose([float(r["vergence_deg"]) for r in rows], np.degrees(ref.vergence), atol=1e-13)
    code, out, _ = run(capsys, "--input", str(src), "--json")
    d = json.loads(out)
    assert code == 0 and d["n"] == 3 and len(d["left"]["forces_N"]) == 3


def test_not_holdable_exits_3_with_the_eye_and_the_residual(capsys):
    code, out, err = run(capsys, "--version-deg", "0", "20", "--distance", "0.25", "--rule", "l2", "--pulleys",
                         "fixed", "--json")
    assert code == 3
    assert "the left eye: not holdable" in err and "binding bound is f >= 0" in err and len(err.splitlines()) == 1
    d = json.loads(out)
    assert d["status"] == "not holdable" and d["eye"] == "left" and d["exit_code"] == 3
    assert L2_FIXED_RESIDUAL_SHARE[0] <= d["residual_share"] <= L2_FIXED_RESIDUAL_SHARE[1]
    assert d["residual_torque_Nm"] > 1e-4
    # on fixed pulleys L2 is holdable in the horizontal plane, where it has no torsion
    assert run(capsys, "--target", "0.05", "0", "0.3", "--rule", "l2", "--pulleys", "fixed")[0] == 0


def test_infeasible_bounds_exit_3_naming_the_eye_and_the_bound(capsys):
    code, out, err = run(capsys, "--target", "0", "0", "0.25", "--method", "qp", "--fmax", "0.05", "--json")
    assert code == 3 and "the left eye" in err and "fmax = 0.05 N is binding" in err
    d = json.loads(out)
    assert d["status"] == "infeasible" and d["residual_torque_Nm"] > 0


def test_a_bad_csv_row_names_its_line_and_writes_nothing(capsys, tmp_path):
    dst = tmp_path / "out.csv"
    for body, match in [("0,0,0.5\n0,0,-1\n", "line 3: target is behind the eyes"),
                        ("0,0,0.5\n0,0,oops\n", "line 3: z_m is not a number"),
                        ("0,0,0.5\n\n1.0,0,0.3\n", "line 4: the left eye would have to turn"),
                        ("0,0,0.5\n0,0\n", "line 3: expected 3 fields")]:
        src = tmp_path / "bad.csv"
        src.write_text("x_m,y_m,z_m\n" + body)
        code, _, err = run(capsys, "--input", str(src), "--output", str(dst))
        assert code == 2 and match in err, err
        assert not dst.exists()
    src.write_text("x_m,y_m,z_m\n0,0,0.5\n0,0.1,0.3\n")
    code, _, err = run(capsys, "--input", str(src), "--output", str(dst), "--rule", "l2", "--pulleys", "fixed")
    assert code == 3 and "line 3: the left eye: not holdable" in err and not dst.exists()


@pytest.mark.parametrize("argv, match", [
    (["--target", "0", "0", "-1"], "behind the eyes"),
    (["--target", "0", "0", "0.005"], "behind the eyes or inside a globe"),
    (["--target", "0", "0", "0.05"], "nearer than the near point"),
    (["--target", "0", "0", "nan"], "expected a finite number"),
    (["--target", "0", "inf", "1"], "expected a finite number"),
    (["--target", "0", "0"], "expected 3 arguments"),
    (["--version-deg", "0"], "expected 2 arguments"),
    (["--target", "0", "0", "1", "--ipd", "0"], "--ipd = 0 is outside the supported range"),
    (["--target", "0", "0", "1", "--ipd", "-0.06"], "--ipd = -0.06 is outside"),
    (["--pixel-left", "1", "2", "--depth", "-1", "--from", "0", "0", "1"], "--depth = -1 is outside the supported range"),
    (["--target", "1.0", "0", "0.3"], "the left eye would have to turn"),
    (["--target", "0.22", "0", "0.2"], "the right eye would have to turn"),
    (["--target", "0", "0", "1", "--method", "closed-form", "--tone", "0.2"], "--tone applies only to --method qp"),
    (["--target", "0", "0", "1", "--method", "qp", "--tone", "-1"], "--tone = -1 is outside"),
    (["--target", "0", "0", "1", "--method", "qp", "--solver", "nope"], "unknown or uninstalled QP solver"),
    (["--target", "0", "0", "1", "--rule", "l2", "--l2-gain", "3"], "--l2-gain = 3 is outside"),
    (["--target", "0", "0", "1", "--l2-gain", "0.2"], "--l2-gain applies only to --rule l2"),
    (["--version-deg", "0", "0"], "--version-deg needs --distance"),
    (["--version-deg", "95", "0", "--distance", "1"], "must lie in (-90, 90) deg"),
    (["--target", "0", "0", "1", "--distance", "1"], "--distance goes with --version-deg"),
    (["--target", "0", "0", "1", "--version-deg", "0", "0"], "give one target"),
    ([], "give one target"),
    (["--target", "0", "0", "1", "--output", "x.csv"], "--output goes with --input"),
    (["--pixel-left", "1", "2", "--depth", "1"], "a pixel target needs --from, --focal-px, --image"),
    (["--target", "0", "0", "1", "--pulleys", "loose"], "invalid choice"),
    (["--target", "0", "0", "1", "--theta-max", "95"], "--theta-max = 95 is outside the supported range (0, 90] deg"),
])
def test_bad_input_exits_2(capsys, argv, match):
    code, out, err = run(capsys, *argv)
    assert code == 2 and match in err and out == "", err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_output_paths_are_checked_before_any_solve(capsys, tmp_path):
    src = tmp_path / "t.csv"
    src.write_text("x_m,y_m,z_m\n0,0,0.5\n")
    code, _, err = run(capsys, "--input", str(src), "--output", str(tmp_path / "no" / "out.csv"))
    assert code == 2 and "folder" in err and "does not exist" in err
    code, _, err = run(capsys, "--input", str(tmp_path / "missing.csv"))
    assert code == 2 and "cannot read" in err
    code, _, err = run(capsys, "--input", str(src), "--plot", str(tmp_path / "v.png"))
    assert code == 2 and "--plot draws the top view of one target" in err


def test_plot_writes_the_top_view(capsys, tmp_path):
    path = tmp_path / "top.png"
    code, _, err = run(capsys, "--target", "0.05", "0", "0.4", "--plot", str(path))
    assert code == 0, err
    assert path.stat().st_size > 1000
    code, _, err = run(capsys, "--target", "0.05", "0", "0.4", "--plot", str(tmp_path / "top.nope"))
    assert code == 2 and "unknown image format" in err


PIXEL = ["--from", "0", "0", "0.5", "--focal-px", "500", "--image", "640", "480"]


def test_the_principal_point_of_both_images_is_the_current_fixation_point(capsys):
    code, out, err = run(capsys, "--pixel-left", "320", "240", "--pixel-right", "320", "240", *PIXEL, "--json")
    assert code == 0, err
    np.testing.assert_allclose(json.loads(out)["target_m"], [0.0, 0.0, 0.5], atol=1e-9)


def test_one_pixel_and_a_depth_give_a_target_and_its_forces(capsys):
    from eyecontrol.binocular import Head, fixation_orientations
    from eyecontrol.binocular.camera import PinholeCamera, project

    head, target = Head(), np.array([0.04, -0.02, 0.35])
    current = fixation_orientations(head, [0.0, 0.0, 0.5])
    uv = project(head, current, PinholeCamera(500.0, 640.0, 480.0), target)["left"]
    both = ["--pixel-left", repr(float(uv[0])), repr(float(uv[1]))]
    code, out, err = run(capsys, *both, "--pixel-right",
                         *map(repr, map(float, project(head, current, PinholeCamera(500.0, 640.0, 480.0),
                                                        target)["right"])), *PIXEL, "--json")
    assert code == 0, err
    d = json.loads(out)
    np.testing.assert_allclose(d["target_m"], target, atol=1e-9)
    np.testing.assert_allclose(d["left"]["forces_N"], fixate(target).left.forces, atol=1e-9)


def test_a_pixel_outside_the_image_exits_2(capsys):
    code, out, err = run(capsys, "--pixel-left", "700", "240", "--depth", "0.4", *PIXEL)
    assert code == 2 and "outside" in err and out == ""
