"""The binocular figures render, draw what they say, and save."""

import math
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from eyecontrol import InvalidInput
from eyecontrol.binocular import Head, fixation_orientations, midline_target
from eyecontrol.plots.binocular import TOP_VIEW_DEPTH_M, plot_l2_torsion, plot_top_view
from tolerances import GEOMETRY_ATOL

H = Head()


def _lines(ax) -> dict[str, Line2D]:
    return {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}


def test_top_view_draws_globes_lines_of_sight_and_target(tmp_path):
    target = np.array([0.05, 0.02, 0.25])
    o = fixation_orientations(H, target, "l2", l2_gain=0.5)
    path = tmp_path / "top.png"
    fig = plot_top_view(o, H, path=str(path))
    assert path.stat().st_size > 0
    ax = fig.axes[0]
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert len(circles) == 2
    np.testing.assert_allclose(sorted(c.center[0] for c in circles), [-31.5, 31.5])  # mm, to scale
    np.testing.assert_allclose([c.radius for c in circles], [1e3 * H.left.radius] * 2)
    lines = _lines(ax)
    assert set(lines) == {"left line of sight", "right line of sight", "left primary direction",
                          "right primary direction", "target"}
    for eye in ("left", "right"):  # each line of sight runs from its globe centre to the target (mm)
        x, z = lines[f"{eye} line of sight"].get_data()
        np.testing.assert_allclose([x[0], z[0]], [1e3 * H.centre(eye)[0], 0.0], atol=GEOMETRY_ATOL)
        np.testing.assert_allclose([x[1], z[1]], [1e3 * target[0], 1e3 * target[2]], atol=1e-9)
    # under L2 the primary directions turn temporally: away from the midline
    assert lines["left primary direction"].get_data()[0][1] > 31.5
    assert lines["right primary direction"].get_data()[0][1] < -31.5
    # seen from above, face up the page: +h1 (the subject's left) on the viewer's left
    assert ax.xaxis_inverted() and not ax.yaxis_inverted()
    assert "subject's left" in ax.get_xlabel()
    plt.close(fig)


def test_top_view_of_a_far_batch_and_of_a_result():
    o = fixation_orientations(H, [[1.0, 0.0, 10.0], [0.0, 0.0, 1.0]], "listing")
    fig = plot_top_view(SimpleNamespace(orientation=o), H)  # anything with .orientation
    ax = fig.axes[0]
    lines = _lines(ax)
    assert "case 1 of 2" in ax.get_title()
    assert "target at z = 10 m (beyond the view)" in lines
    for eye in ("left", "right"):  # clipped at the edge of the view
        assert lines[f"{eye} line of sight"].get_data()[1][1] == pytest.approx(1e3 * TOP_VIEW_DEPTH_M)
    plt.close(fig)
    with pytest.raises(InvalidInput, match="needs a BinocularOrientation"):
        plot_top_view([0.0, 0.0, 1.0], H)


def test_l2_torsion_figure(tmp_path):
    vergences, elevations = [5.0, 10.0, 20.0], [-20.0, -10.0, 0.0, 10.0, 20.0]
    path = tmp_path / "l2.pdf"
    fig = plot_l2_torsion(H, vergences, elevations, l2_gain=0.23, path=str(path))
    assert path.stat().st_size > 0
    lines = _lines(fig.axes[0])
    assert len(lines) == 2 * len(vergences)
    for v in vergences:
        expected = fixation_orientations(H, midline_target(H, math.radians(v), np.radians(elevations)), "l2",
                                         l2_gain=0.23)
        for eye in ("left", "right"):
            x, y = lines[f"vergence {v:g}°, {eye} eye"].get_data()
            np.testing.assert_allclose(x, elevations)
            np.testing.assert_allclose(y, np.degrees(expected.eye(eye).torsion), rtol=0, atol=1e-12)
            assert y[-1] > 0 > y[0]  # intorsion in upgaze, extorsion in downgaze
    # more vergence, more torsion; about 0.40 deg at 10 deg vergence and 20 deg up
    top = [lines[f"vergence {v:g}°, left eye"].get_data()[1][-1] for v in vergences]
    assert top[0] < top[1] < top[2]
    np.testing.assert_allclose(top[1], 0.40, atol=0.01)
    plt.close(fig)


def test_l2_torsion_bad_input():
    with pytest.raises(InvalidInput, match="vergences_deg must be one or more finite numbers"):
        plot_l2_torsion(H, [], [0.0, 10.0])
    with pytest.raises(InvalidInput, match=r"vergence must lie in \(0, 180\) deg"):
        plot_l2_torsion(H, [0.0], [0.0, 10.0])
    with pytest.raises(InvalidInput, match="l2_gain = 2 is outside"):
        plot_l2_torsion(H, [10.0], [0.0, 10.0], l2_gain=2.0)
