"""The saccade cost library: names, parameters, the noise model's pieces, the profile measures."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from eyecontrol import InvalidInput
from eyecontrol.saccade.costs import COSTS, VarianceTerms, get_cost
from eyecontrol.saccade.measures import acceleration_jump, count_peaks, zigzag
from eyecontrol.saccade.mesh import MESHES, step_fractions
from eyecontrol.saccade.variance import NoiseWeights, fixation_weight, noise_weights, orientation_error_matrix
from tolerances import (FIXATION_WEIGHT_REL, KINK_INDEX_GROWTH, MIN_JERK_INDEX, MIN_JERK_INDEX_REL, NOISE_SLOPE_REL,
                        TIME_COST_FD_ABS, TIME_COST_FD_REL, TIME_COST_REL)


def test_cost_names_and_bad_names():
    assert list(COSTS) == ["effort", "min-variance", "min-variance+time", "min-jerk"]
    assert get_cost().name == "effort" and get_cost("min-jerk").name == "min-jerk"
    with pytest.raises(InvalidInput, match="unknown cost 'fast'; expected one of effort, min-variance, "
                                           r"min-variance\+time, min-jerk"):
        get_cost("fast")


@pytest.mark.parametrize("name, weights, match", [
    ("min-variance", {"noise_constant": -0.01}, r"noise_constant = -0.01 is outside the supported range \(0, 1\]"),
    ("min-variance", {"noise_constant": 0.0}, "noise_constant = 0 is outside"),
    ("min-variance+time", {"fixation_s": -0.05}, r"fixation_s = -0.05 is outside the supported range \[0, 1\] s"),
    ("min-variance+time", {"time_weight": -1.0}, "time_weight = -1 is outside"),
    ("min-variance", {"time_weight": 1.0}, "unknown parameter 'time_weight' of the min-variance cost"),
    ("min-jerk", {"effort_weight": float("nan")}, "effort_weight = nan is outside"),
    ("min-variance+time", {"jerk_weight": -0.01}, r"jerk_weight = -0.01 is outside the supported range \[0, 10\]"),
    ("effort", {"noise_constant": 0.01}, "unknown cost weight 'noise_constant'"),
])
def test_bad_cost_parameters(name, weights, match):
    with pytest.raises(InvalidInput, match=match):
        get_cost(name, weights)


def test_parameters_override_defaults():
    c = get_cost("min-variance+time", {"fixation_s": 0.0})
    assert c.values["fixation_s"] == 0.0 and c.values["noise_constant"] == COSTS["min-variance"]().parameters[0].default
    assert get_cost(c, {"time_weight": 2.0}).values == {**c.values, "time_weight": 2.0}
    assert not COSTS["min-variance"].free_time and COSTS["min-variance+time"].free_time


@pytest.mark.parametrize("name", list(COSTS))
def test_each_eye_reads_its_own_parameters(name):
    """Several eyes' p: the shared entries once, then each eye's own; each eye's slice is one eye's p."""
    terms, S = get_cost(name).terms(), 7
    own = terms.n_own(S)
    eyes = [np.arange(terms.n_global + own, dtype=float) + 100.0 * e for e in range(2)]
    p = terms.join_params(eyes)
    assert p.shape == (terms.n_params(S, 2),) == (terms.n_global + 2 * own,)
    sym = ca.MX.sym("p", p.size)
    for e in range(2):
        picked = np.array(ca.Function("f", [sym], [terms.eye_params(sym, e, S)])(p)).ravel()
        np.testing.assert_array_equal(picked, np.r_[eyes[0][:terms.n_global], eyes[e][terms.n_global:]])


def test_fixation_weight_against_quadrature():
    """Van Loan's exponential against the trapezoidal rule on exp(A s) for a stiff stable matrix."""
    rng = np.random.default_rng(7)
    Q_, _ = np.linalg.qr(rng.normal(size=(5, 5)))
    A = Q_ @ np.diag([-3000.0, -1400.0, -110.0, -17.0, 0.0]) @ Q_.T + 0.3 * rng.normal(size=(5, 5))
    C = rng.normal(size=(3, 5))
    period = 0.05
    s = np.linspace(0.0, period, 40001)
    vals = np.array([expm(A * t).T @ C.T @ C @ expm(A * t) for t in s[::100]])  # coarse check of scale
    fine = np.zeros((5, 5))
    Phi = np.eye(5)
    step = expm(A * (s[1] - s[0]))
    prev = C.T @ C
    for _ in range(len(s) - 1):  # trapezoid with the exact one-step propagator
        Phi = step @ Phi
        cur = Phi.T @ C.T @ C @ Phi
        fine += 0.5 * (prev + cur) * (s[1] - s[0])
        prev = cur
    W = fixation_weight(A, C, period)
    np.testing.assert_allclose(W, fine / period, rtol=FIXATION_WEIGHT_REL,
                               atol=FIXATION_WEIGHT_REL * np.abs(vals).max())
    np.testing.assert_array_equal(fixation_weight(A, C, 0.0), C.T @ C)
    np.testing.assert_allclose(fixation_weight(A, C, 1e-9), C.T @ C, rtol=1e-6, atol=1e-6 * np.abs(C.T @ C).max())


def test_orientation_error_matrix_is_the_small_rotation():
    q1 = np.array([math.cos(0.2), 0.0, math.sin(0.2), 0.0])
    C = orientation_error_matrix(q1, 11)
    dq = np.zeros(11)
    dq[:4] = 1e-7 * np.array([-math.sin(0.2), 0.0, math.cos(0.2), 0.0])  # a rotation about h2 by 2e-7 rad
    np.testing.assert_allclose(C @ dq, [0.0, 2e-7, 0.0], atol=1e-15)
    dq[:4] = 1e-7 * q1  # a change of |q| is no rotation
    np.testing.assert_allclose(C @ dq, 0.0, atol=1e-20)


@pytest.mark.parametrize("mesh", MESHES)
def test_noise_weights_slope_matches_finite_differences(mesh):
    """d s / dT from the differentiated recursion against central differences of the weights."""
    from eyecontrol.saccade import build_problem, saccade_endpoints
    from eyecontrol.saccade.solve import guess_trajectory

    problem = build_problem(intervals=20, substeps=5, mode="fixed")  # RK4 steps of 0.43 ms: stable
    u0, u1 = saccade_endpoints(math.radians(10), math.radians(90))
    X, U = guess_trajectory(problem.plant, 20, 5, u0, u1, 0.043, mesh)
    T, fractions = 0.043, step_fractions(mesh, 20, 5)
    nw = noise_weights(problem.plant, X, U, T, 5, 0.01, 0.05, fractions=fractions)
    d = 1e-6 * T
    hi = noise_weights(problem.plant, X, U, T + d, 5, 0.01, 0.05, fractions=fractions).weights
    lo = noise_weights(problem.plant, X, U, T - d, 5, 0.01, 0.05, fractions=fractions).weights
    np.testing.assert_allclose(nw.d_weights_dT, (hi - lo) / (2 * d), rtol=NOISE_SLOPE_REL,
                               atol=NOISE_SLOPE_REL * np.abs(nw.d_weights_dT).max())
    assert np.all(nw.weights > 0)
    # early noise is forgotten by the plant: the weights grow towards the end of the saccade
    assert np.all(nw.weights[-1, [0, 2]] > 2 * nw.weights[0, [0, 2]])


def _min_jerk_speed(n: int) -> np.ndarray:
    tau = np.linspace(0, 1, n + 1)
    return 30 * tau**2 * (1 - tau) ** 2


def test_peaks_counted_with_prominence():
    t = np.linspace(0, 1, 201)
    bell = np.sin(np.pi * t) ** 2
    assert count_peaks(bell) == 1
    assert count_peaks(bell + 0.3 * np.exp(-((t - 0.8) / 0.05) ** 2)) == 2
    assert count_peaks(bell + 0.002 * np.sin(60 * np.pi * t) * bell) == 1  # a 0.2 % ripple is no peak
    assert count_peaks(np.zeros(5)) == 0


def test_jerk_index_converges_for_a_smooth_profile_and_grows_across_a_kink():
    smooth = {n: acceleration_jump(_min_jerk_speed(n), 1.0 / n) for n in (50, 100)}
    assert smooth[100][1] == pytest.approx(MIN_JERK_INDEX, rel=MIN_JERK_INDEX_REL)
    assert smooth[50][1] < smooth[100][1] < KINK_INDEX_GROWTH * smooth[50][1] < MIN_JERK_INDEX * KINK_INDEX_GROWTH
    assert smooth[100][0] < 0.6 * smooth[50][0]  # the largest jump shrinks like dt
    assert smooth[100][2] < 0.06  # a gentle landing
    kinked = {}
    for n in (50, 100):
        tau = np.linspace(0, 1, n + 1)
        kinked[n] = acceleration_jump(np.where(tau < 0.4, tau / 0.4, (1 - tau) / 0.6), 1.0 / n)  # a corner at 0.4
    assert kinked[100][1] > 1.9 * kinked[50][1] > KINK_INDEX_GROWTH * kinked[50][1]  # grows like K
    assert kinked[100][0] == pytest.approx(kinked[50][0], rel=1e-9) == pytest.approx(1 / 0.4 + 1 / 0.6)
    assert kinked[100][2] == pytest.approx(1 / 0.6 / (1 / 0.4))  # it lands at full deceleration


@settings(max_examples=30, deadline=None)
@given(st.floats(0.01, 0.2), st.integers(5, 40))
def test_zigzag_finds_alternation_and_ignores_monotone_drives(amp, k):
    n = 60
    smooth = np.column_stack([np.linspace(1.0, 0.5, n), np.linspace(0.05, 0.3, n)])
    assert zigzag(smooth) == 0.0
    saw = smooth.copy()
    saw[k:k + 4, 0] += amp * np.array([1, -1, 1, -1])
    z = zigzag(saw)
    span = saw.max() - saw.min()
    assert z == pytest.approx((2 * amp - 0.5 / (n - 1)) / span, rel=1e-9)


@pytest.mark.parametrize("rate, exponent", [(0.0, 1.0), (0.0, 1.5), (1.5, 1.0), (2.0, 1.5)])
def test_cost_of_time_and_its_curvature(rate, exponent):
    """lambda Ts^e / (1 + b Ts): the power, the hyperbolic discount and linear forms, and the Hessian's entry."""
    from eyecontrol.saccade.costs import VarianceTerms

    lam, T = 0.69, ca.MX.sym("T")
    p = ca.vertcat(lam, rate, exponent)
    cost, curvature = VarianceTerms().time_cost(T, p)
    f = ca.Function("f", [T], [cost, curvature])
    for Ts in (0.3, 0.7, 1.1):
        c, k = (float(v) for v in f(Ts))
        assert c == pytest.approx(lam * Ts ** exponent / (1 + rate * Ts), rel=TIME_COST_REL)
        h = 1e-4
        second = (float(f(Ts + h)[0]) - 2 * c + float(f(Ts - h)[0])) / h ** 2
        assert k == pytest.approx(second, rel=TIME_COST_FD_REL, abs=TIME_COST_FD_ABS)
    if rate > 0 and exponent == 1.0:  # a reward lam / b discounted hyperbolically: lam/b (1 - 1 / (1 + b Ts))
        assert float(f(0.7)[0]) == pytest.approx(lam / rate * (1 - 1 / (1 + rate * 0.7)), rel=TIME_COST_REL)


@pytest.mark.parametrize("weights, match", [
    ({"discount_rate": -1.0}, r"discount_rate = -1 is outside the supported range \[0, 1000\] 1/s"),
    ({"effort_weight": -0.1}, "effort_weight = -0.1 is outside"),
    ({"force_weight": -0.1}, "force_weight = -0.1 is outside"),
    ({"force_weight": float("inf")}, "force_weight = inf is outside"),
    ({"time_exponent": 0.0}, "time_exponent = 0 is outside"),
])
def test_bad_time_and_motor_cost_parameters(weights, match):
    with pytest.raises(InvalidInput, match=match):
        get_cost("min-variance+time", weights)


@pytest.mark.slow
def test_a_binocular_saccade_takes_a_variance_cost():
    """Both eyes' variance costs side by side, one fixed point over both eyes' noise weights."""
    from eyecontrol.saccade import solve_binocular_saccade
    from eyecontrol.saccade.solve import FIXED_POINT_TOL

    r = solve_binocular_saccade([0, 0, 1], [0.2, 0.05, 0.5], intervals=30, cost="min-variance+time")
    left, right = r.eye("left").plan, r.eye("right").plan
    assert r.converged and left.cost_name == right.cost_name == "min-variance+time"
    assert left.fixed_point == right.fixed_point and left.fixed_point[-1]["weight_change"] <= FIXED_POINT_TOL
    # the eyes move by different angles, and so differ in their variance; the record holds their sum
    assert 0 < left.variance < right.variance
    assert left.fixed_point[-1]["variance_rad2"] == pytest.approx(left.variance + right.variance, rel=1e-12)


def test_the_jerk_term_is_its_own_build():
    """Without a jerk weight the NLP is the one before the term; with one, each step has one more parameter."""
    plain = get_cost("min-variance+time", {"jerk_weight": 0.0})
    smooth = get_cost("min-variance+time", {"jerk_weight": 0.01})
    assert plain.terms() == VarianceTerms() == get_cost("min-variance").terms() and plain.terms().n_theta == 11
    assert smooth.terms() == VarianceTerms(jerk=True) != plain.terms() and smooth.terms().n_theta == 12
    # nu over the minimum-jerk value at the human 43 ms, whatever the duration guess; the first step free
    p = smooth.nlp_parameters(math.radians(10), 0.05, 0.1, NoiseWeights(np.ones((6, 4)), np.zeros((6, 4)), 0.043))
    theta = p[3:].reshape(6, 12)  # per step, column-major
    np.testing.assert_allclose(theta[:, 11], [0.0] + [0.01 * 0.043 ** 5 / (720 * math.radians(10) ** 2)] * 5,
                               rtol=1e-12)


@pytest.mark.slow
def test_the_jerk_term_smooths_the_landing():
    """nu int |jerk|^2 dt: the larger nu, the slower the eye 5 % before the end, and the less jerky the plan."""
    from eyecontrol.saccade import solve_saccade
    from eyecontrol.saccade.measures import profile_measures

    plans = [solve_saccade(math.radians(20), math.radians(90), intervals=30, cost="min-variance+time",
                           weights={"jerk_weight": nu}) for nu in (0.0, 0.003, 0.03)]
    assert all(r.converged for r in plans)
    landing = [profile_measures(r).landing_speed for r in plans]
    jerk = [np.sum(np.diff(np.diff(r.speed) / np.diff(r.t)) ** 2 / np.diff(r.t)[1:]) for r in plans]
    assert landing[0] > landing[1] > landing[2] and jerk[0] > jerk[1] > jerk[2]


@pytest.mark.slow
def test_the_force_term_holds_the_peak_velocity_down():
    """mu_F int sum F^2 dt penalises the agonist's force, hence its speed: the peak velocity falls as mu_F grows."""
    from eyecontrol.saccade import solve_saccade

    peaks = [solve_saccade(math.radians(20), math.radians(90), intervals=30, cost="min-variance+time",
                           weights={"force_weight": mu_f}).peak_velocity for mu_f in (0.0, 1.5, 3.0)]
    assert peaks[0] > peaks[1] > peaks[2]
