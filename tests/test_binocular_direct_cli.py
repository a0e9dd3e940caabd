"""``eyecontrol direct --binocular``: JSON keys, values, the table and exit codes."""

import json
import math

import numpy as np
import pytest

from eyecontrol.binocular import Head, fixation_orientations
from eyecontrol.cli import main
from eyecontrol.inverse import closed_form_forces
from tolerances import BINOCULAR_POINT_M, BINOCULAR_VERTICAL_RAD, ROUND_TRIP_DEG

TARGET = [0.05, -0.08, 0.35]
EYE_KEYS = {"rotation_vector_deg", "gaze", "theta_deg", "alpha_deg", "torsion_deg", "forces_N", "converged",
            "iterations"}


def forces_args(head, target, rule="listing"):
    """``--forces-left ... --forces-right ...`` holding ``target`` (repr keeps every digit)."""
    b = fixation_orientations(head, target, rule)
    args = []
    for eye in ("left", "right"):
        o = b.eye(eye)
        args += [f"--forces-{eye}", *map(repr, closed_form_forces(o.alpha, o.theta, head.params(eye)).forces.tolist())]
    return b, args


def run_json(capsys, *args):
    code = main(["direct", "--binocular", *args, "--json"])
    out = capsys.readouterr()
    return code, json.loads(out.out), out.err


@pytest.mark.parametrize("rule, extra", [("listing", []), ("l2", ["--pulleys", "active"])])
def test_json_keys_and_the_fixation_point(capsys, rule, extra):
    b, args = forces_args(Head(), TARGET, rule)
    code, data, err = run_json(capsys, *args, *extra)
    assert code == 0 and err == ""
    for key in ("fixation_point_m", "vertical_misalignment_deg", "vergence_deg", "version_deg", "left", "right",
                "misalignment_deg", "fixation_status", "cyclovergence_deg", "pulleys", "converged", "status"):
        assert key in data
    assert EYE_KEYS <= set(data["left"]) and EYE_KEYS <= set(data["right"])
    np.testing.assert_allclose(data["fixation_point_m"], TARGET, rtol=0, atol=BINOCULAR_POINT_M)
    assert data["fixation_status"] == "finite" and data["converged"] is True
    assert abs(data["vertical_misalignment_deg"]) <= math.degrees(BINOCULAR_VERTICAL_RAD)
    np.testing.assert_allclose(data["vergence_deg"], math.degrees(b.vergence), atol=2 * ROUND_TRIP_DEG)
    np.testing.assert_allclose(data["version_deg"], np.degrees(b.version), atol=1e-9)
    for eye in ("left", "right"):
        np.testing.assert_allclose(data[eye]["rotation_vector_deg"], np.degrees(b.eye(eye).rotation_vector),
                                   rtol=0, atol=ROUND_TRIP_DEG)
        np.testing.assert_allclose(data[eye]["torsion_deg"], math.degrees(b.eye(eye).torsion), atol=ROUND_TRIP_DEG)
        assert data[eye]["converged"] is True and 1 <= data[eye]["iterations"] <= 8
    assert data["pulleys"] == ("active" if rule == "l2" else "fixed")
    if rule == "l2":
        np.testing.assert_allclose(data["primary_turn_deg"], 0.23 * data["vergence_deg"], atol=1e-9)


def test_ipd_and_a_given_vergence(capsys):
    head = Head(ipd=0.07)
    _, args = forces_args(head, TARGET)
    code, data, _ = run_json(capsys, *args, "--ipd", "0.07")
    assert code == 0 and data["ipd_m"] == 0.07
    np.testing.assert_allclose(data["fixation_point_m"], TARGET, rtol=0, atol=BINOCULAR_POINT_M)
    code, data, _ = run_json(capsys, *args, "--vergence-deg", "10", "--l2-gain", "0.3")
    assert code == 0 and data["pulleys"] == "active"  # --vergence-deg sets active pulleys
    np.testing.assert_allclose(data["primary_turn_deg"], 3.0, atol=1e-12)


def test_table_and_parallel_lines(capsys):
    primary = [repr(f) for f in closed_form_forces(0.0, 0.0).forces.tolist()]
    assert main(["direct", "--binocular", "--forces-left", *primary, "--forces-right", *primary]) == 0
    out = capsys.readouterr().out
    assert "fixation_point_m" in out and "parallel" in out and "vertical_misalignment_deg" in out
    code, data, _ = run_json(capsys, "--forces-left", *primary, "--forces-right", *primary)
    assert code == 0 and data["fixation_point_m"] == [None, None, None] and data["fixation_status"] == "parallel"
    assert data["fixation_distance_m"] is None  # infinite: no finite fixation point


GOOD = ["--forces-left", "0.7", "0.7", "0.8", "0.7", "--forces-right", "0.7", "0.7", "0.8", "0.7"]


@pytest.mark.parametrize("args, message", [
    (["--forces-left", "1", "1", "1", "--forces-right", "1", "1", "1", "1"], "--forces-left needs 4 forces"),
    (["--forces-left", "1", "1", "1", "1", "--forces-right", "1", "1", "1", "1", "1"], "--forces-right needs 4"),
    (["--forces-left", "1", "-1", "1", "1", "--forces-right", "1", "1", "1", "1"], "--forces-left = -1 is outside the supported range [0, 100] N"),
    (["--forces-left", "1", "nan", "1", "1", "--forces-right", "1", "1", "1", "1"], "finite"),
    (["--forces-left", "1", "1", "1", "1", "--forces-right", "1", "1", "inf", "1"], "finite"),
    (["--forces-left", "1", "1", "1", "1"], "needs --forces-left F F F F and --forces-right"),
    ([*GOOD, "--forces", "1", "1", "1", "1"], "not --forces"),
    ([*GOOD, "--input", "x.csv"], "not --forces, --input"),
    ([*GOOD, "--l2-gain", "1.5", "--pulleys", "active"], "--l2-gain = 1.5 is outside"),
    ([*GOOD, "--vergence-deg", "120"], "--vergence-deg = 120 is outside"),
    ([*GOOD, "--pulleys", "fixed", "--vergence-deg", "5"], "use --pulleys active"),
    ([*GOOD, "--l2-gain", "0.3"], "use --pulleys active"),
    ([*GOOD, "--ipd", "0"], "ipd = 0 is outside"),
    ([*GOOD, "--method", "recursive"], "--method recursive does not apply"),
    ([*GOOD, "--pulleys", "sliding"], "invalid choice"),
])
def test_bad_input_exits_2(capsys, args, message):
    assert main(["direct", "--binocular", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_binocular_options_need_binocular(capsys):
    assert main(["direct", *GOOD]) == 2
    assert "--forces-left needs --binocular" in capsys.readouterr().err
    assert main(["direct"]) == 2
    assert "one of --forces, --input or --binocular" in capsys.readouterr().err


@pytest.mark.parametrize("args, eye, status", [
    (["--forces-left", "0.7", "0.7", "0.8", "0.7", "--forces-right", "3", "0", "0", "0"], "right", "out_of_range"),
    ([*GOOD, "--max-iter", "1"], "left", "not_converged"),
    ([*GOOD, "--max-iter", "1", "--pulleys", "active"], "left", "not_converged"),
])
def test_failures_exit_3_naming_the_eye(capsys, args, eye, status):
    code, data, err = run_json(capsys, *args)
    assert code == 3 and f"the {eye} eye" in err and "Traceback" not in err
    assert data["status"] == status and data["converged"] is False and data["last_iterate"]["eye"] == eye
