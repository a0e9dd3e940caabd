"""The linear muscle with its series elastic element, eq. (13) in full ("linear-se")."""

import json
import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import InvalidInput
from eyecontrol.cli import main
from eyecontrol.geometry import listing_axis, rotvec_to_quat
from eyecontrol.inverse import equilibrium_residual
from eyecontrol.muscles import linear_tension, series_shortening_rate, series_steady_tension
from eyecontrol.plant import PLANT_MUSCLES, build_plant
from eyecontrol.saccade import REST_TONE_N, holding_state, profile_measures, solve_saccade
from eyecontrol.simulate import simulate

from tolerances import (KINK_INDEX_GROWTH, SACCADE_HOLDING_N, SACCADE_LANDING_DEG, SERIES_LANDING_SPEED,
                        SERIES_REST_ATOL)

RIGID = build_plant(None, "linear")
SERIES = build_plant(None, "linear-se")
MP = SERIES.params.linear
K = MP.K_SE / (MP.K_SE + MP.K_LT)
DEG = math.pi / 180


def test_the_series_plant_has_a_second_state_per_muscle():
    assert "linear-se" in PLANT_MUSCLES
    assert (RIGID.nx, SERIES.nx) == (11, 15)
    with pytest.raises(InvalidInput, match="unknown muscle model 'linear-sea'"):
        build_plant(None, "linear-sea")


@settings(max_examples=30, deadline=None)
@given(alpha=st.floats(0.0, 2 * math.pi), theta=st.floats(0.0, math.radians(40.0)))
def test_the_holding_state_is_a_rest_of_the_series_plant(alpha, theta):
    u = listing_axis(alpha) * theta
    f, N = holding_state(SERIES, u)
    assert equilibrium_residual(f, alpha, theta) < 1e-12
    assert np.all(f >= 0.0) and np.all(N >= REST_TONE_N - 1e-12)
    x = SERIES.rest_state(rotvec_to_quat(u), N)
    # the series elements carry the holding tensions, and nothing moves: F, c and omega at rest
    np.testing.assert_allclose(np.array(SERIES.tension(x, N)).ravel(), f, atol=SERIES_REST_ATOL)
    rates = np.array(SERIES.ode(x, N)).ravel()
    np.testing.assert_allclose(rates[7:], 0.0, atol=SERIES_REST_ATOL)
    # the same tensions through the rigid muscle take less drive: f = K (N - K_LT s) against N - K_LT s
    s = np.array(SERIES.shortening(rotvec_to_quat(u))).ravel()
    np.testing.assert_allclose(f, K * (N - MP.K_LT * s), atol=SERIES_REST_ATOL)


def test_the_steady_tension_is_the_rigid_one_through_the_series_pair():
    F, s, sdot = ca.SX.sym("F"), ca.SX.sym("s"), ca.SX.sym("sdot")
    gap = ca.Function("gap", [F, s, sdot], [series_steady_tension(F, s, sdot, MP) - K * linear_tension(F, s, sdot, MP)])
    for args in [(0.3, 0.004, 0.0), (0.8, -0.006, 0.05), (0.1, 0.0, -0.2)]:
        assert abs(float(gap(*args))) < 1e-15


@pytest.mark.parametrize("K_SE", [MP.K_SE, 1e9])
def test_a_contractile_element_moving_with_its_muscle_pulls_the_rigid_tension_times_k(K_SE):
    # a stretch e that the contractile element's force balance holds while it shortens at v:
    # K_SE e = F - K_LT (s + e) - B_AG v; then dc/dt = v, and K_SE e is the steady tension,
    # which a stiff series element (K_SE = 1e9 N/m) makes the rigid one
    p = replace(MP, K_SE=K_SE)
    F, s, v = 0.6, 0.0, 0.1  # s = 0: c = e, with no cancellation in c - s; v far beyond either blend
    e = (F - p.K_LT * s - p.B_AG * v) / (p.K_SE + p.K_LT)
    assert float(series_shortening_rate(F, s + e, s, p)) == pytest.approx(v, rel=1e-12)
    assert float(series_steady_tension(F, s, v, p)) == pytest.approx(p.K_SE * e, rel=1e-12)
    rigid = float(linear_tension(F, s, v, p))
    assert abs(p.K_SE * e - rigid) == pytest.approx(p.K_LT / (p.K_SE + p.K_LT) * rigid, rel=1e-9)
    if K_SE == 1e9:
        assert abs(p.K_SE * e - rigid) < 1e-8


def test_the_viscosity_follows_the_contractile_element():
    # shortening (net force > 0) meets B_AG, lengthening B_ANT, as the rigid muscle's shortening does
    s, c = 0.0, 0.0
    assert float(series_shortening_rate(0.5, c, s, MP)) == pytest.approx(0.5 / MP.B_AG, rel=1e-12)
    c = 0.01  # pulled back by K_LT c + K_SE c = 1.57 N against 0.5 N
    D = 0.5 - (MP.K_LT + MP.K_SE) * c
    assert float(series_shortening_rate(0.5, c, s, MP)) == pytest.approx(D / MP.B_ANT, rel=1e-12)


def test_the_series_muscle_is_the_saccade_ocps_only():
    # the simulator's muscles have one state each
    with pytest.raises(InvalidInput, match="unknown muscle model 'linear-se'"):
        simulate(drive=np.full(4, 0.1), duration=0.01, muscle="linear-se")


@pytest.fixture(scope="module")
def variance_20():
    """20 deg with min-variance+time at its defaults (fitted on the rigid plant), 50 and 100 intervals."""
    return {K: solve_saccade(20 * DEG, 90 * DEG, intervals=K, cost="min-variance+time", muscle="linear-se")
            for K in (50, 100)}


def test_a_saccade_on_the_series_plant_lands_and_holds(variance_20):
    r = variance_20[50]
    assert r.converged and r.muscle == "linear-se"
    assert math.degrees(r.final_error) < SACCADE_LANDING_DEG
    # the tensions at the end are the series elements' at rest, the holding forces
    np.testing.assert_allclose(r.forces[-1], r.holding_forces_target, atol=SACCADE_HOLDING_N)
    assert r.active_state.shape == r.drive.shape == (r.t.size, 4)


def test_the_series_element_takes_the_brake_out_of_the_landing(variance_20):
    # On the rigid plant this cost's landing is a brake: the speed at 0.95 T is 0.49 of the peak and
    # the jerk index grows 1.17x, then 3.27x, per halving of the grid.  Through the series element
    # the acceleration follows the tension, which lags the drive (measured: 0.24-0.26, 1.11x).
    coarse, fine = (profile_measures(variance_20[K]) for K in (50, 100))
    assert fine.jerk_index < KINK_INDEX_GROWTH * coarse.jerk_index
    assert coarse.landing_speed < SERIES_LANDING_SPEED and fine.landing_speed < SERIES_LANDING_SPEED
    assert coarse.n_peaks == fine.n_peaks == 1


def test_the_saccade_command_takes_the_series_muscle(capsys):
    code = main(["saccade", "--amplitude", "10", "--direction", "0", "--intervals", "30", "--muscle", "linear-se",
                 "--cost", "min-variance+time", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["converged"] and out["muscle"] == "linear-se"
