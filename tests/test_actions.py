"""The textbook actions of the six muscles come out of the UPAT geometry, in sign and in trend.

Gazes are horizontal (positive abduction) at 0 vertical; actions are split on the eye's own axes
(eyecontrol.clinical.actions).  Nothing here is a number that the data were set to: signs at
primary, and which end of the +-30 deg sweep of adduction and abduction is larger.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from eyecontrol import InvalidInput, preset
from eyecontrol.cli import main
from eyecontrol.clinical.actions import muscle_actions
from tolerances import GEOMETRY_ATOL

UPAT = preset("upat")
SWEEP = np.radians([(-30.0, 0.0), (-15.0, 0.0), (0.0, 0.0), (15.0, 0.0), (30.0, 0.0)])
ACTIONS = muscle_actions(UPAT, SWEEP)
H, V, T = 0, 1, 2


def act(muscle: str, axis: int) -> np.ndarray:
    """The action over the sweep, adduction 30 deg first, abduction 30 deg last."""
    return ACTIONS.actions[:, UPAT.index(muscle), axis]


def primary(muscle: str, axis: int) -> float:
    return float(act(muscle, axis)[2])


def test_superior_oblique_depresses_more_in_adduction_and_intorts_more_in_abduction():
    assert primary("SO", V) < 0 and primary("SO", T) > 0
    assert act("SO", V)[0] < act("SO", V)[-1]  # more negative (more depression) in adduction
    assert np.all(np.diff(act("SO", V)) > 0)
    assert act("SO", T)[-1] > act("SO", T)[0]


def test_inferior_oblique_elevates_extorts_abducts_and_extorts_more_in_abduction():
    assert primary("IO", V) > 0 and primary("IO", T) < 0 and primary("IO", H) > 0
    assert act("IO", T)[-1] < act("IO", T)[0]


def test_superior_rectus_elevates_more_in_abduction_and_intorts_more_in_adduction():
    assert primary("SR", V) > 0 and primary("SR", T) > 0
    assert act("SR", V)[-1] > act("SR", V)[0]
    assert act("SR", T)[0] > act("SR", T)[-1] and np.all(np.diff(act("SR", T)) < 0)


def test_inferior_rectus_depresses_more_in_abduction_and_extorts_more_in_adduction():
    assert primary("IR", V) < 0 and primary("IR", T) < 0
    assert act("IR", V)[-1] < act("IR", V)[0] and np.all(np.diff(act("IR", V)) < 0)
    assert act("IR", T)[0] < act("IR", T)[-1]


def test_horizontal_recti_abduct_and_adduct():
    assert np.all(act("LR", H) > 0) and np.all(act("MR", H) < 0)


def test_the_inferior_oblique_elevates_about_as_much_in_adduction_as_in_abduction():
    """The classical 'elevates more in adduction' is weak or reversed with pulleys: UPAT gives under 15 % change
    over +-30 deg (reported in the README), far less than the superior oblique's change in depression."""
    io = act("IO", V)
    assert abs(io[-1] - io[0]) < 0.15 * abs(io[2])
    so = act("SO", V)
    assert abs(so[-1] - so[0]) > 0.5 * abs(so[2])


def test_actions_on_the_paper_plant_are_its_moment_arms():
    a = muscle_actions(preset("paper"), np.zeros((1, 2)))
    assert_allclose(np.abs(a.actions[0, [0, 2], 0]), preset("paper").radius, atol=GEOMETRY_ATOL)


def test_vertical_action_is_about_the_axis_perpendicular_to_the_line_of_sight():
    """In 30 deg of abduction the superior rectus pulls nearly along its plane: its vertical action is
    larger than its head-fixed h1 component would suggest at the primary position's axis."""
    a = muscle_actions(UPAT, np.radians([[30.0, 0.0]]))
    from eyecontrol.clinical.actions import gaze_vector
    from eyecontrol.geometry import listing_from_gaze, listing_rotvec, moment_arms

    g = gaze_vector(math.radians(30), 0.0)
    M = moment_arms(listing_rotvec(*listing_from_gaze(g)), UPAT)[UPAT.index("SR")]
    axis = np.cross([0.0, 1.0, 0.0], g)
    assert_allclose(a.actions[0, UPAT.index("SR"), V], -M @ (axis / np.linalg.norm(axis)), atol=GEOMETRY_ATOL)


@pytest.mark.parametrize("gazes, match", [
    (np.zeros((0, 2)), "gazes must be a list"),
    (np.array([[np.nan, 0.0]]), "finite"),
    (np.radians([[60.0, 0.0]]), "a horizontal gaze = .* is outside the supported range"),
])
def test_bad_gazes(gazes, match):
    with pytest.raises(InvalidInput, match=match):
        muscle_actions(UPAT, gazes)


def test_cli_actions_table_csv_and_plot(capsys, tmp_path):
    csv, png = tmp_path / "a.csv", tmp_path / "a.png"
    code = main(["actions", "--vertical", "0", "20", "--output", str(csv), "--plot", str(png)])
    out = capsys.readouterr().out
    assert code == 0 and "elevation (about the horizontal axis perpendicular to the line of sight)" in out
    lines = csv.read_text().splitlines()
    assert lines[0] == ("horizontal_gaze_deg,vertical_gaze_deg,muscle,horizontal_action_mm,vertical_action_mm,"
                        "torsional_action_mm")
    assert len(lines) == 1 + 10 * 6 and png.stat().st_size > 10_000


def test_cli_actions_help_defines_the_vertical_action(capsys):
    assert main(["actions", "--help"]) == 0
    assert "horizontal axis that is perpendicular to it" in " ".join(capsys.readouterr().out.split())
