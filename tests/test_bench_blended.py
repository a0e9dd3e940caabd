"""The Moco peer's reference on the study's own plant (:func:`eyecontrol.bench.baselines.blended_plant_saccade`)."""

import math

import pytest

from eyecontrol.bench.baselines import blended_plant_saccade
from eyecontrol.opensim.model import DEGROOTE_MAX_FORCE_N
from eyecontrol.opensim.moco import MOCO_ACTIVATION_BLEND_N
from eyecontrol.muscles import ACTIVATION_BLEND_N
from eyecontrol.saccade import solve_saccade
from tolerances import BLENDED_REDUCES_REL

pytestmark = pytest.mark.slow

DEG = math.pi / 180
EFFORT = {"late_growth": 0.0, "time_weight": 0.0}  # the Moco peer's pure effort


def test_with_the_plants_own_blend_it_is_eq_15():
    """With the plant's 0.05 N blend the study's activation is eq. (15), and the effort is the OCP's."""
    ref = blended_plant_saccade(20 * DEG, 90 * DEG, 0.065, 100, blend=ACTIVATION_BLEND_N, f_max=DEGROOTE_MAX_FORCE_N)
    ocp = solve_saccade(20 * DEG, 90 * DEG, duration=0.065, intervals=100, weights=EFFORT)
    assert ref["status"] == "Solve_Succeeded" and ref["duration_s"] == 0.065
    assert ref["cost"] == pytest.approx(ocp.cost, rel=BLENDED_REDUCES_REL)


def test_the_studys_blend_is_a_cheaper_plant_with_a_shorter_free_time_optimum():
    """The 0.5 N blend lets a rising drive use some of the faster tau_deact: at a fixed duration it costs less
    than eq. (15), and with the linear cost of time its optimum is shorter than the OCP's."""
    kw = dict(blend=MOCO_ACTIVATION_BLEND_N, f_max=DEGROOTE_MAX_FORCE_N)
    fixed = blended_plant_saccade(20 * DEG, 90 * DEG, 0.065, 100, **kw)
    assert fixed["cost"] < solve_saccade(20 * DEG, 90 * DEG, duration=0.065, intervals=100, weights=EFFORT).cost
    free = blended_plant_saccade(20 * DEG, 90 * DEG, None, 100, time_weight=0.24, **kw)
    ocp = solve_saccade(20 * DEG, 90 * DEG, intervals=100, weights={"late_growth": 0.0, "time_weight": 0.24})
    assert free["status"] == "Solve_Succeeded" and free["duration_s"] < ocp.duration_s


def test_a_reference_that_misses_when_re_integrated_is_not_converged(monkeypatch):
    """The re-integration is checked independently of IPOPT: below its observed miss, the solve is refused."""
    from eyecontrol import NotConverged
    from eyecontrol.bench import baselines

    monkeypatch.setattr(baselines, "BLENDED_RESIDUAL", 1e-12)
    # 50 intervals keep RK4 stable on the stiff viscous mode (h |lambda| = 2.3 < 2.79; at 30 intervals the sweep
    # overflows), so what is refused is the real ~1e-8 miss, not an overflow
    with pytest.raises(NotConverged, match="misses the target by [0-9.e-]+ when re-integrated"):
        blended_plant_saccade(20 * DEG, 90 * DEG, 0.065, 50, blend=MOCO_ACTIVATION_BLEND_N, f_max=DEGROOTE_MAX_FORCE_N)
