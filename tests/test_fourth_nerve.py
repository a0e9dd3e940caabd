"""The clinic with six muscles: Hering's yokes, the fourth-nerve palsy and the head-tilt test.

A right superior-oblique palsy, the left eye fixing, must give the pattern that every strabismus
text describes (SIX-MUSCLES.md): a right hypertropia that grows in left gaze, in downgaze and on
right head tilt (Bielschowsky), and a right excyclodeviation.  Only signs and trends are asserted.
"""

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
