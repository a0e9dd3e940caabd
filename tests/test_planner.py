"""The real-time planner: its plans are the OCP's optima (cost, landing, KKT), from rest and in flight.

Speed is not tested here (benchmarks/ and ``eyecontrol bench --suite realtime`` measure it).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from eyecontrol.errors import InvalidInput, NotConverged
from eyecontrol.geometry import quat_to_rotvec, rotvec_to_quat
from eyecontrol.saccade.ocp import N_MAX
from eyecontrol.saccade.planner import KKT_TOL, Planner, kkt_residual
from eyecontrol.saccade.solve import saccade_endpoints, solve_saccade
from eyecontrol.saccade.track import _quat, _rotvec

from tolerances import DEG, PLANNER_COST_REL, PLANNER_POLISH_REL, PLANNER_STATE_ATOL, SACCADE_LANDING_DEG

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def planner():
    return Planner()


@pytest.fixture(scope="module")
def plan20(planner):
    u0, u1 = saccade_endpoints(20 * DEG, 90 * DEG)
    return planner.plan(u0, u1)


def _check(plan):
    assert plan.converged and plan.status == "Solve_Succeeded"
    assert plan.kkt["residual"] <= KKT_TOL
    assert plan.saccade.final_error <= SACCADE_LANDING_DEG * DEG
    assert np.all(plan.saccade.drive >= 0) and np.all(plan.saccade.drive <= N_MAX)


@pytest.mark.parametrize("amplitude, direction, start", [(20, 90, (0, 0)), (10, 200, (45, 20))])
def test_plan_is_the_full_solves_optimum(planner, amplitude, direction, start):
    """Cold plans against solve_saccade on the same OCP (the same K and M): the real-time goal's 0.1 % on the cost."""
    kw = {"from_alpha": start[0] * DEG, "from_theta": start[1] * DEG}
    u0, u1 = saccade_endpoints(amplitude * DEG, direction * DEG, **kw)
    plan = planner.plan(u0, u1)
    full = solve_saccade(amplitude * DEG, direction * DEG, **kw, intervals=planner.problem.intervals,
                         substeps=planner.problem.substeps)
    _check(plan)
    assert abs(plan.saccade.cost - full.cost) <= PLANNER_COST_REL * full.cost
    assert_allclose(plan.saccade.duration_s, full.duration_s, rtol=PLANNER_COST_REL)


def test_series_element_muscles_plan_and_replan():
    """"linear-se": the full solve's optimum, and a replan from a mid-flight state that carries the series
    elements' shortening (x[11:15])."""
    se = Planner(muscle="linear-se")
    u0, u1 = saccade_endpoints(20 * DEG, 45 * DEG)
    plan = se.plan(u0, u1)
    full = solve_saccade(20 * DEG, 45 * DEG, intervals=se.problem.intervals, substeps=se.problem.substeps,
                         muscle="linear-se")
    _check(plan)
    assert abs(plan.saccade.cost - full.cost) <= PLANNER_COST_REL * full.cost
    x = plan.state_at(0.02)
    assert x.size == 15 and np.linalg.norm(x[11:15]) > 0  # the series elements are stretched in flight
    re = se.plan(x, u1, warm=plan, warm_time_s=0.02)
    _check(re)
    assert_allclose(re.saccade.quaternion[0], x[:4], atol=PLANNER_STATE_ATOL)


def test_hill_muscles_say_when_the_duration_is_at_its_bound():
    """The Hill model at the default weights: its 20 deg optimum reaches the free duration's bound, and the planner
    says so (as the full solve does); at three times the time weight it is an optimum, the full solve's."""
    u0, u1 = saccade_endpoints(20 * DEG, 45 * DEG)
    with pytest.raises(NotConverged) as info:
        Planner(muscle="hill").plan(u0, u1)
    assert info.value.status == "Duration_At_Bound"
    weights = {"time_weight": 3 * 0.24}  # the effort cost's default, 0.24, tripled (bench realtime's Hill rows)
    hill = Planner(muscle="hill", weights=weights)
    plan = hill.plan(u0, u1)
    full = solve_saccade(20 * DEG, 45 * DEG, intervals=hill.problem.intervals, substeps=hill.problem.substeps,
                         muscle="hill", weights=weights)
    _check(plan)
    assert abs(plan.saccade.cost - full.cost) <= PLANNER_COST_REL * full.cost


def test_newton_from_its_own_optimum_stays_there(planner, plan20):
    """Replanning from the plan's own start along it: Newton finds the point already optimal (no IPOPT)."""
    re = planner.plan(plan20.state_at(0.0), plan20.saccade.target_rotation_vector, warm=plan20, warm_time_s=0.0)
    _check(re)
    assert re.method == "newton" and re.ipopt_iterations == 0 and re.newton_iterations <= 2
    assert_allclose(re.saccade.cost, plan20.saccade.cost, rtol=PLANNER_POLISH_REL)


@pytest.mark.parametrize("t_ms", [10, 30])
def test_replan_in_flight_lands(planner, plan20, t_ms):
    """From a mid-flight state (velocity and active states not at rest) to the same target."""
    x = plan20.state_at(t_ms * 1e-3)
    assert np.linalg.norm(x[4:7]) > 1.0  # in flight, > 57 deg/s
    re = planner.plan(x, plan20.saccade.target_rotation_vector, warm=plan20, warm_time_s=t_ms * 1e-3)
    _check(re)
    assert_allclose(re.saccade.quaternion[0], x[:4], atol=PLANNER_STATE_ATOL)  # it starts where the eye is
    assert re.saccade.duration_s < plan20.saccade.duration_s


def test_state_at_is_on_the_plan(plan20):
    s = plan20.saccade
    for j in (0, 7, len(s.t) - 1):
        assert_allclose(plan20.state_at(s.t[j]), plan20.states[j], atol=PLANNER_STATE_ATOL)
    times = np.array([0.0, 0.0123, 0.04, s.duration_s, s.duration_s + 1.0])
    X, N = plan20.sample(times)
    for i, t in enumerate(times):
        assert_allclose(X[i], plan20.state_at(t), atol=PLANNER_STATE_ATOL)
        assert_allclose(N[i], plan20.drive_at(t))
    assert_allclose(X[-1], plan20.states[-1], atol=PLANNER_STATE_ATOL)  # rest at the target after the end


def test_in_place_evaluation_is_the_nlps_functions(planner, plan20):
    """Planner.evaluate and hessian_values (CasADi's buffers) give the NLP Functions' own values, to the bit,
    and a later call does not overwrite an earlier answer."""
    s = plan20.saccade
    sv = planner.problem.solver
    f, gf, g, _, Jv = planner.evaluate(s.w)
    f_ref, gf_ref = sv.get_function("nlp_grad_f")(s.w, planner.p)
    g_ref, J_ref = sv.get_function("nlp_jac_g")(s.w, planner.p)
    H_ref = sv.get_function("nlp_hess_l")(s.w, planner.p, 1.0, s.lam_g)
    assert f == float(f_ref)
    np.testing.assert_array_equal(gf, np.array(gf_ref).ravel())
    np.testing.assert_array_equal(g, np.array(g_ref).ravel())
    np.testing.assert_array_equal(Jv, np.array(J_ref.nonzeros()))
    Hv = planner.hessian_values(s.w, s.lam_g)
    np.testing.assert_array_equal(Hv, np.array(H_ref.nonzeros()))
    before = Jv.copy()
    planner.evaluate(s.w + 1e-3)
    planner.hessian_values(s.w + 1e-3, s.lam_g)
    np.testing.assert_array_equal(Jv, before)
    assert not np.array_equal(planner.hessian_values(s.w + 1e-3, s.lam_g), Hv)


def test_kkt_check_can_fail(planner, plan20):
    """The independent check rejects a point that is not an optimum: a nudged control, a flipped multiplier."""
    s = plan20.saccade
    lbx, ubx = planner.bounds(plan20)

    def residual(w, lam_x, lam_g):
        _, gf, g, J, _ = planner.evaluate(w)
        return kkt_residual(gf, J, g, w, lam_x, lam_g, lbx, ubx, planner.lbg, planner.ubg)

    assert residual(s.w, s.lam_x, s.lam_g)["residual"] <= KKT_TOL
    nX = planner.problem.nx * (planner.problem.n_steps + 1)
    w = s.w.copy()
    w[nX + 3] += 1e-3  # one split control of one interval
    assert residual(w, s.lam_x, s.lam_g)["residual"] > KKT_TOL
    lam_x = s.lam_x.copy()
    k = int(np.argmax(np.where(lbx < ubx, np.abs(lam_x), 0.0)))  # the largest multiplier of a bound
    lam_x[k] = -lam_x[k]
    out = residual(s.w, lam_x, s.lam_g)
    assert out["stationarity"] > KKT_TOL


@pytest.mark.parametrize("start, target, match", [
    (np.full(11, np.nan), np.zeros(3), "non-finite entries"),
    (np.ones(5), np.zeros(3), "a state of this plant has 11 entries"),
    (np.r_[2.0, np.zeros(10)], np.zeros(3), "unit norm"),
    (np.r_[1.0, np.zeros(6), [9.0, 0.1, 0.1, 0.1]], np.zeros(3), r"fall outside \[0, 5\] N"),
    (np.r_[rotvec_to_quat(np.array([0.0, 50 * DEG, 0.0])), np.zeros(3), 0.1 * np.ones(4)], np.zeros(3),
     "beyond the supported 45 deg"),
    (np.zeros(3), np.array([0.0, 0.1, 0.05]), "Listing orientation"),
    (np.array([0.0, -25 * DEG, 0.0]), np.array([0.0, 25 * DEG, 0.0]), "unreachable in one plan"),
    (np.zeros(3), np.array([np.nan, 0.0, 0.0]), "3 finite numbers"),
    (np.array([0.1, 0.0, 0.05]), np.zeros(3), "the rest orientation must be a Listing orientation"),
])
def test_bad_input(planner, start, target, match):
    with pytest.raises(InvalidInput, match=match):
        planner.plan(start, target)


def test_bad_method_and_warm(planner, plan20):
    with pytest.raises(InvalidInput, match="warm_time_s must lie on the warm plan"):
        planner.plan(plan20.state_at(0.01), plan20.saccade.target_rotation_vector, warm=plan20, warm_time_s=np.nan)
    with pytest.raises(InvalidInput, match="warm_time_s must lie on the warm plan"):
        planner.plan(plan20.state_at(0.01), plan20.saccade.target_rotation_vector, warm=plan20, warm_time_s=1.0)
    with pytest.raises(InvalidInput, match="method"):
        planner.plan(np.zeros(3), np.array([0.1, 0, 0]), method="fast")
    with pytest.raises(InvalidInput, match="warm must be a Plan"):
        planner.plan(np.zeros(3), np.array([0.1, 0, 0]), warm="no")


def test_newton_alone_reports_failure(planner, plan20):
    """method='newton' to another target: no IPOPT fallback, so a miss is a NotConverged, never a wrong plan."""
    other = np.array([15 * DEG, 0.0, 0.0])
    try:
        re = planner.plan(plan20.state_at(0.02), other, warm=plan20, warm_time_s=0.02, method="newton")
    except NotConverged as exc:
        assert exc.status in ("newton_failed",) or "checked optimum" in str(exc)
    else:  # should Newton reach it, it is a checked optimum all the same
        _check(re)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3))
def test_loop_rotation_conversions(u):
    """The loop's unchecked conversions agree with the geometry module's."""
    u = np.array(u)
    q = rotvec_to_quat(u)
    assert_allclose(_quat(u), q, atol=1e-15)
    assert_allclose(_rotvec(q), quat_to_rotvec(q), atol=1e-12)
    assert_allclose(_rotvec(-q), quat_to_rotvec(-q), atol=1e-12)
    assert math.isfinite(float(np.sum(_rotvec(q))))
