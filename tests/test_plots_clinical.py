"""Clinical figures: the Hess chart and the motility field."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from eyecontrol import InvalidInput  # noqa: E402
from eyecontrol.clinical import hess_chart, motility, parse_palsy  # noqa: E402
from eyecontrol.plots.clinical import plot_hess, plot_motility  # noqa: E402


def test_hess_figure_marks_every_unsolved_point(tmp_path):
    chart = hess_chart([parse_palsy("left:lateral:0.3")], grid=25)
    fig = plot_hess(chart, tmp_path / "hess.png")
    left_ax, right_ax = fig.axes[:2]
    assert "left eye (right eye fixing) - primary deviation" in left_ax.get_title()
    assert "1.43° eso" in left_ax.get_title()
    assert "secondary deviation" in right_ax.get_title()
    # the right eye's chart (left eye fixing) has 10 points the paretic eye cannot hold: 10 crosses
    crosses = [line for line in right_ax.get_lines() if line.get_marker() == "x"]
    assert len(crosses) == 1 and len(crosses[0].get_xdata()) == int((~chart.fields["left"].solved).sum()) == 10
    # where the left eye points: displaced towards the nose (the subject's right, +x) by the esodeviation
    dots = [line for line in left_ax.get_lines() if line.get_marker() == "o"][0]
    centre = np.flatnonzero(np.all(chart.points == 0, axis=1))[0]
    np.testing.assert_allclose(dots.get_xdata()[centre], 1.433, atol=1e-3)
    assert (tmp_path / "hess.png").stat().st_size > 10_000


def test_hess_figure_with_one_fixing_eye_and_bad_input():
    fig = plot_hess(hess_chart([], fixing="left"))
    assert "not computed" in fig.axes[0].get_title()
    with pytest.raises(InvalidInput, match="plot_hess needs a HessChart"):
        plot_hess({"points": []})


def test_motility_figure(tmp_path):
    m = motility([parse_palsy("left:lateral:0.3")], directions=12, step_deg=10)
    fig = plot_motility(m, tmp_path / "motility.png")
    assert [ax.name for ax in fig.axes[:2]] == ["polar", "polar"]
    boundary = [line for line in fig.axes[0].get_lines() if line.get_label() == "largest holdable eccentricity"][0]
    # the subject's left (abduction of the left eye, direction 0) is drawn on the page's left (angle pi)
    np.testing.assert_allclose(boundary.get_xdata()[0], np.pi)
    np.testing.assert_allclose(boundary.get_ydata()[0], np.degrees(m.left.largest[0]))
    with pytest.raises(InvalidInput, match="plot_motility needs a Motility"):
        plot_motility(m.left)
