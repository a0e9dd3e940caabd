"""The clinic with six muscles: Hering's yokes, the fourth-nerve palsy and the head-tilt test.

A right superior-oblique palsy, the left eye fixing, must give the pattern that every strabismus
text describes (SIX-MUSCLES.md): a right hypertropia that grows in left gaze, in downgaze and on
right head tilt (Bielschowsky), and a right excyclodeviation.  Only signs and trends are asserted.
"""

import json
import math

import numpy as np
import pytest

from eyecontrol import InvalidInput, preset
from eyecontrol.binocular import Head
from eyecontrol.cli import main
from eyecontrol.clinical.hess import HERING, YOKE, deviation_table, hess_chart, yokes
from eyecontrol.clinical.pathology import parse_palsy
from eyecontrol.clinical.statics import calibrate_nmax, default_nmax
from eyecontrol.names import RECTI, SIX_MUSCLES

UPAT = Head.symmetric(preset("upat"))
H, V, T = 0, 1, 2


@pytest.fixture(scope="module")
def so_palsy():
    return deviation_table([parse_palsy("right:SO:0")], head=UPAT, fixing="left")


def _at(table, az_deg, el_deg):
    k = int(np.flatnonzero(np.all(np.isclose(np.degrees(table.gaze), [az_deg, el_deg]), -1))[0])
    return table.deviation[k]


def test_herings_yoke_pairs_are_exact_with_six_muscles():
    y = yokes(SIX_MUSCLES)
    pairs = {(SIX_MUSCLES[i], SIX_MUSCLES[j]) for i, j in enumerate(y)}
    assert pairs == set(HERING.items())
    assert {("superior_rectus", "inferior_oblique"), ("inferior_rectus", "superior_oblique"),
            ("lateral_rectus", "medial_rectus")} <= pairs
    assert yokes(RECTI) == YOKE  # the paper's four recti keep their chart


def test_right_so_palsy_gives_right_hypertropia_and_excyclodeviation(so_palsy):
    primary = _at(so_palsy, 0, 0)
    assert so_palsy.deviating == "right"
    assert primary[V] > 0 and primary[T] < 0


def test_the_hypertropia_grows_in_left_gaze_and_in_downgaze(so_palsy):
    assert _at(so_palsy, 15, 0)[V] > _at(so_palsy, 0, 0)[V] > 0  # azimuth + is the subject's left
    assert _at(so_palsy, 15, 0)[V] > _at(so_palsy, -15, 0)[V]
    assert _at(so_palsy, 0, -15)[V] > _at(so_palsy, 0, 0)[V] > 0
    assert _at(so_palsy, 0, -15)[V] > _at(so_palsy, 0, 15)[V]
    worst = np.degrees(so_palsy.gaze[np.argmax(so_palsy.deviation[:, V])])
    assert worst[0] > 0 and worst[1] < 0  # largest down and to the left: the paretic muscle's field


def test_the_hypertropia_grows_on_right_head_tilt(so_palsy):
    right, left = so_palsy.tilts
    assert right > 0 > left
    assert so_palsy.tilt_deviation[0, V] > so_palsy.tilt_deviation[1, V]
    assert so_palsy.tilt_deviation[0, V] > _at(so_palsy, 0, 0)[V]


def test_a_healthy_head_has_no_deviation_at_any_tilt():
    t = deviation_table([], head=UPAT, fixing="left")
    assert np.max(np.abs(t.deviation)) < 1e-9 and np.max(np.abs(t.tilt_deviation)) < 1e-9


def test_the_counter_roll_is_conjugate_with_herings_yokes():
    """On a right tilt the right eye intorts and the left extorts, and the healthy chart stays flat."""
    chart = hess_chart([], head=UPAT, fixing="left", head_tilt=math.radians(25))
    f = chart.fields["left"]
    assert np.nanmax(np.abs(f.deviation)) < 1e-9
    assert f.reference[4, 2] < 0  # the right eye's head-frame u3 < 0 is intorsion (the mirror)


def test_the_paper_plant_has_no_obliques_to_palsy():
    with pytest.raises(InvalidInput, match="unknown muscle 'superior_oblique': this plant has the muscles"):
        hess_chart([parse_palsy("right:SO:0")])


def test_upat_drive_ceiling_is_calibrated_as_the_papers():
    nmax = default_nmax(preset("upat"))
    assert nmax == pytest.approx(math.ceil(calibrate_nmax(preset("upat"), directions=72, tol=1e-4) * 100) / 100)
    assert 0.05 < nmax < 5


def test_cli_hess_defaults_to_upat_and_says_so(capsys):
    code = main(["hess", "--palsy", "right:superior_oblique:0", "--fixing", "left"])
    out = capsys.readouterr().out
    assert code == 0
    assert "plant upat (the default of the clinical commands): 6 muscles" in out
    assert "nine-gaze deviations of the right eye, left eye fixing" in out and "head tilt" in out


def test_cli_hess_json_has_the_nine_gaze_table(capsys):
    import json

    assert main(["hess", "--palsy", "right:SO:0", "--fixing", "left", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    rows = data["deviation_table"]["left"]
    assert data["muscles"] == list(SIX_MUSCLES) and len(rows) == 11
    assert [r["row"] for r in rows].count("head tilt") == 2
    primary = rows[4]
    assert primary["vertical_pd"] == pytest.approx(100 * math.tan(math.radians(primary["vertical_deg"])))


def test_cli_motility_upat_with_an_oblique_palsy(capsys):
    code = main(["motility", "--palsy", "right:IO:0", "--directions", "8", "--step", "10"])
    out = capsys.readouterr().out
    assert code == 0 and "plant upat (the default of the clinical commands)" in out


def test_cli_bad_oblique_specs(capsys):
    assert main(["hess", "--palsy", "right:oblique:0"]) == 2
    assert "unknown muscle 'oblique'" in capsys.readouterr().err
    assert main(["hess", "--recession", "right:SO:3"]) == 2
    assert "a recession of the superior oblique is not modelled" in capsys.readouterr().err


def _fixate(capsys, *argv):
    code = main(["fixate", "--json", *argv])
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if captured.out else None), captured.err


def test_cli_fixate_with_a_palsy_is_one_point_of_the_hess_chart(capsys):
    # the same point of the chart taken at the target's own distance: the same numbers
    code, out, _ = _fixate(capsys, "--palsy", "right:SO:0", "--version-deg", "15", "-15", "--distance", "1")
    assert code == 0 and out["plant"] == "upat" and out["muscles"] == list(SIX_MUSCLES)
    assert out["fixing_eye"] == "left" and out["deviating_eye"] == "right" and out["deviation_role"] == "primary"
    chart = hess_chart([parse_palsy("right:SO:0")], head=UPAT, fixing="left", distance=1.0)
    k = int(np.flatnonzero(np.all(np.isclose(np.degrees(chart.points), [15, -15]), -1))[0])
    np.testing.assert_allclose(out["deviation_deg"], np.degrees(chart.fields["left"].deviation[k]), rtol=0,
                               atol=1e-9)  # two runs of the same solves
    h, v, t = out["deviation_deg"]
    assert v > 0 and t < 0  # right hypertropia and excyclodeviation in left downgaze
    assert out["deviation_pd"][1] == pytest.approx(100 * math.tan(math.radians(v)), rel=1e-12)
    assert out["status"] == "ok" and out["converged"] and out["residual_torque_Nm"] < 1e-9
    assert len(out["right"]["drives_N"]) == 6


def test_cli_fixate_with_a_palsy_paretic_eye_fixing_is_the_secondary_deviation(capsys):
    code, out, _ = _fixate(capsys, "--palsy", "right:SO:0", "--target", "0", "0", "1", "--fixing", "right")
    assert code == 0 and out["deviating_eye"] == "left" and out["deviation_role"] == "secondary"
    _, primary, _ = _fixate(capsys, "--palsy", "right:SO:0", "--target", "0", "0", "1")
    assert primary["deviation_deg"][V] > 0 > out["deviation_deg"][V]  # right hyper = left hypo


def test_cli_fixate_with_a_palsy_says_its_plant_and_follows_a_head_tilt(capsys):
    assert main(["fixate", "--palsy", "right:SO:0", "--target", "0", "0", "1"]) == 0
    assert "plant upat (the default of the clinical commands)" in capsys.readouterr().out
    _, level, _ = _fixate(capsys, "--palsy", "right:SO:0", "--target", "0", "0", "1")
    _, tilted, _ = _fixate(capsys, "--palsy", "right:SO:0", "--target", "0", "0", "1", "--head-tilt", "25")
    assert tilted["deviation_deg"][V] > level["deviation_deg"][V] > 0  # Bielschowsky: worse on right tilt


@pytest.mark.parametrize("argv, message", [
    (["--palsy", "right:SO:0", "--target", "0", "0", "1", "--preset", "paper"], "unknown muscle 'superior_oblique'"),
    (["--palsy", "right:SO:0", "--target", "0", "0", "1", "--rule", "l2"], "--rule l2 does not apply"),
    (["--palsy", "right:SO:0", "--target", "0", "0", "1", "--method", "qp"], "--method do not go with --palsy"),
    (["--palsy", "right:SO:2", "--target", "0", "0", "1"], "palsy factor = 2 is outside the supported range [0, 1]"),
    (["--target", "0", "0", "1", "--fixing", "left"], "--fixing goes with --palsy"),
])
def test_cli_fixate_bad_palsy_input_exits_2(capsys, argv, message):
    assert main(["fixate", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
