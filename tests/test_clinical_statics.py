"""Drive-level statics: least-effort drives (inverse), the drive-level direct problem, fixation, N_max."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from qpsolvers import solve_qp

from eyecontrol import Infeasible, InvalidInput, NotConverged, PlantParams
from eyecontrol.binocular import Head
from eyecontrol.clinical import (
    NMAX_DEFAULT_N,
    STIFFNESS_TOL_NM_PER_RAD,
    apply_pathologies,
    calibrate_nmax,
    drive_bounds,
    drive_equilibrium,
    fixation_drives,
    hold_drives,
    parse_palsy,
    parse_pulley_shift,
    parse_recession,
    stiffness,
)
from eyecontrol.geometry import gaze_direction, insertion_points, listing_rotvec, rotvec_to_quat, torque_directions
from eyecontrol.clinical.statics import _rate_matrix, rest_tension
from eyecontrol.direct._result import pulley_torque
from eyecontrol.plant import build_plant
from eyecontrol.saccade.holding import _affine_tension
from tolerances import (
    DRIVE_QP_N,
    DRIVE_ROUND_TRIP_DEG,
    FIXATION_NLP_N,
    FIXATION_NLP_TORSION_DEG,
    STIFFNESS_FD_NM_PER_RAD,
    STIFFNESS_FD_RTOL,
    STIFFNESS_SYMMETRY_NM_PER_RAD,
)

HEAD = Head()
EYES = {
    "healthy": HEAD.left,
    "palsy": apply_pathologies(HEAD, [parse_palsy("left:lateral:0.3")]).left,
    "recession": apply_pathologies(HEAD, [parse_palsy("left:lateral:0.3"), parse_recession("left:medial:3")]).left,
    "pulley": apply_pathologies(HEAD, [parse_pulley_shift("left:inferior:0.5,0,-1")]).left,
    "paralysed": apply_pathologies(HEAD, [parse_palsy("left:superior:0")]).left,
}
# the paper's geometry written out per muscle: not "mirror" by its flags, so it takes the NLP path
SAME_AS_MIRROR = PlantParams().replace(insertions=tuple(map(tuple, insertion_points(PlantParams()))))


def test_primary_position_holds_the_tone_and_the_bounds_are_checked():
    h = hold_drives(HEAD.left, np.zeros(3))
    np.testing.assert_allclose(h.drives, 0.05, atol=1e-15)
    assert h.holdable and h.residual <= 1e-15
    with pytest.raises(InvalidInput, match="every floor must lie below its nmax"):
        drive_bounds("linear", 0.5, 0.4)
    with pytest.raises(InvalidInput, match="unknown muscle model 'spring'"):
        drive_bounds("spring")
    with pytest.raises(InvalidInput, match=r"nmax = inf is outside the supported range"):
        drive_bounds("linear", nmax=math.inf)
    with pytest.raises(Infeasible, match=r"no drives within \[floor, nmax\] = \[0.05, 0.3\] N hold 1 of 1"):
        hold_drives(HEAD.left, listing_rotvec(0.0, math.radians(30)), bounds=drive_bounds(nmax=0.3))


def _reference_qp(params, u, bounds):
    """The same drive QP handed to quadprog, on an independent basis of the equilibrium rows."""
    plant = build_plant(params, bounds.muscle)
    a, c = (x[0] for x in _affine_tension(plant, rotvec_to_quat(u)[None], np.zeros((1, 3))))
    A = params.radius * torque_directions(u, params).T * a  # 3 x 4, torque per unit drive
    b = params.K * u - params.radius * torque_directions(u, params).T @ c
    U, S, Vt = np.linalg.svd(A)
    k = int(np.sum(S > 1e-10 * S[0]))  # two independent rows with mirror pulleys, three otherwise
    lb = np.maximum(np.array(bounds.floor), -c / a)
    return solve_qp(np.eye(4), np.zeros(4), A=S[:k, None] * Vt[:k], b=U[:, :k].T @ b, lb=lb,
                    ub=np.array(bounds.nmax), solver="quadprog")


@pytest.mark.parametrize("name", ["healthy", "palsy", "recession", "pulley"])
@pytest.mark.parametrize("drives", [[0.3, 0.4, 0.35, 0.2], [0.6, 0.2, 0.3, 0.45], [0.1, 0.1, 0.7, 0.5]])
def test_least_effort_drives_are_the_qp_optimum(name, drives):
    params = EYES[name]
    bounds = drive_bounds(floor=[0.05, 0.06, 0.05, 0.04], nmax=[0.9, 0.85, 1.0, 0.95])
    # an orientation that the eye holds: where these drives, inside the bounds, put it
    u = drive_equilibrium(params, drives).rotation_vector
    h = hold_drives(params, u, bounds=bounds)
    np.testing.assert_allclose(h.drives, _reference_qp(params, u, bounds), atol=DRIVE_QP_N)
    assert np.all(h.forces >= 0) and h.residual <= 1e-12
    assert np.sum(h.drives ** 2) <= np.sum(np.square(drives)) + 1e-12  # least effort: no more than the given ones


def test_mirror_pulleys_hold_no_torsion():
    """Along a line of sight, only the Listing orientation is holdable with mirror pulleys (the fixation's premise)."""
    g = gaze_direction(math.radians(40), math.radians(25))
    u0 = listing_rotvec(math.radians(40), math.radians(25))
    taus = np.radians([-2.0, -0.5, -0.05, 0.0, 0.05, 0.5, 2.0])
    from eyecontrol.geometry import matrix_to_rotvec, rotvec_to_matrix
    u = matrix_to_rotvec(rotvec_to_matrix(g * taus[:, None]) @ rotvec_to_matrix(u0))
    held = hold_drives(HEAD.left, u, bounds=drive_bounds(nmax=5.0), strict=False).holdable
    np.testing.assert_array_equal(held, taus == 0.0)
    # a recession does leave a range of torsions holdable
    held = hold_drives(EYES["recession"], u, bounds=drive_bounds(nmax=5.0), strict=False).holdable
    assert held.sum() >= 2


@pytest.mark.parametrize("alpha_deg, theta_deg", [(0, 0), (30, 20), (130, 35), (250, 45)])
def test_torsion_free_fixation_reduces_to_listing_with_mirror_pulleys(alpha_deg, theta_deg):
    g = gaze_direction(math.radians(alpha_deg), math.radians(theta_deg))
    exact = fixation_drives(HEAD.left, g)
    nlp = fixation_drives(SAME_AS_MIRROR, g)
    assert exact.method == "listing" and nlp.method == "nlp" and nlp.holdable
    np.testing.assert_allclose(nlp.drives, exact.drives, atol=FIXATION_NLP_N)
    assert abs(math.degrees(nlp.torsion)) <= FIXATION_NLP_TORSION_DEG


def test_recession_fixation_finds_a_torsion_where_listing_fails():
    g = gaze_direction(math.radians(180), math.radians(20))  # 20 deg up
    fix = fixation_drives(EYES["recession"], g)
    assert fix.holdable and fix.method == "nlp"
    assert not hold_drives(EYES["recession"], listing_rotvec(math.pi, math.radians(20)), strict=False).holdable
    assert 0.01 < abs(math.degrees(fix.torsion)) < 2.0  # a few tenths of a degree off Listing's plane
    # the gaze is the asked one
    from eyecontrol.geometry import rotvec_to_matrix
    np.testing.assert_allclose(rotvec_to_matrix(fix.rotation_vector)[:, 2], g, atol=1e-12)


def _fd_stiffness(params, u, N, muscle, h=1e-6):
    """The potential's Hessian by central differences of the numpy torque: B(u)^T d tau / du."""
    plant = build_plant(params, muscle)

    def tau(v):
        return params.K * v - pulley_torque(v, rest_tension(plant, v, N), params)

    J = np.stack([(tau(u + h * e) - tau(u - h * e)) / (2 * h) for e in np.eye(3)], -1)
    return _rate_matrix(u[None])[0].T @ J


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(sorted(EYES)), muscle=st.sampled_from(["linear", "hill"]),
       alpha=st.floats(0.0, 2 * math.pi), theta=st.floats(0.0, math.radians(40.0)))
@example(name="paralysed", muscle="linear", alpha=3.0, theta=0.625)
def test_round_trip_inverse_then_direct(name, muscle, alpha, theta):
    """Least-effort drives of an orientation, fed to the drive-level direct problem from primary, give it back.

    With a paralysed muscle they need not: the least-effort drives co-contract the three others so hard
    (nmax = 5 N) that about half the orientations are held only at a saddle, which has no physical answer,
    and for a few per cent the rise of the drives from zero reaches another minimum first (hysteresis), by
    continuation, or by Newton at once when that minimum lies beyond the supported range, which the
    result then reports as ``out_of_range``, not converged (the example: 36 deg from primary, held at a
    barely stable minimum, smallest stiffness 0.0004, while the drives from primary settle at 57 deg).
    The test checks that those are the reasons whenever the orientation is not given back.
    """
    params, bounds = EYES[name], drive_bounds(muscle, nmax=5.0)
    fix = fixation_drives(params, gaze_direction(alpha, theta), bounds=bounds)
    if not fix.holdable:  # a paralysed muscle cannot hold every orientation
        assert name == "paralysed"
        return
    eq = drive_equilibrium(params, fix.drives, muscle=muscle, strict=name != "paralysed")
    if name != "paralysed" or np.allclose(eq.rotation_vector, fix.rotation_vector, rtol=0, atol=1e-9):
        np.testing.assert_allclose(np.degrees(eq.rotation_vector), np.degrees(fix.rotation_vector),
                                   atol=DRIVE_ROUND_TRIP_DEG)
        np.testing.assert_allclose(eq.forces, fix.forces, atol=1e-9)
        assert eq.stable and eq.case_status in ("converged", "out_of_range")
        return
    saddle = np.linalg.eigvalsh(stiffness(params, fix.rotation_vector, fix.drives, muscle=muscle))[0] <= 0
    beyond = eq.case_status == "out_of_range" and not eq.converged
    assert saddle or (eq.stable and (eq.rule == "continuation" or beyond))
    assert eq.case_status in (("unstable", "not_converged") if np.isnan(eq.rotation_vector).any()
                              else ("converged", "out_of_range"))


def test_a_saddle_is_not_an_answer():
    """A paralysed superior rectus: the least-effort drives of 28.6 deg down-nasal hold it only at a saddle."""
    params = EYES["paralysed"]
    fix = fixation_drives(params, gaze_direction(3.0, 0.5), bounds=drive_bounds(nmax=5.0))
    H = stiffness(params, fix.rotation_vector, fix.drives)
    np.testing.assert_allclose(H, H.T, atol=STIFFNESS_SYMMETRY_NM_PER_RAD)
    assert np.linalg.eigvalsh(H)[0] < -1e-4  # one negative stiffness, -2.7e-4 N m/rad against K = 8e-3
    # started on it, Newton stays there; the answer is the stable root (56 deg, beyond the supported range)
    eq = drive_equilibrium(params, fix.drives, guess=fix.rotation_vector, strict=False)
    assert eq.stable and eq.case_status == "out_of_range" and eq.rule == "continuation"
    assert math.degrees(eq.theta) > 50.0
    with pytest.raises(Infeasible, match="beyond the supported 50 deg"):
        drive_equilibrium(params, fix.drives, guess=fix.rotation_vector)


@settings(max_examples=40, deadline=None)
@given(name=st.sampled_from(sorted(EYES)), muscle=st.sampled_from(["linear", "hill"]),
       drives=st.lists(st.floats(0.0, 1.5), min_size=4, max_size=4))
def test_returned_equilibria_are_stable(name, muscle, drives):
    """Every equilibrium returned is a minimum of the potential: the stiffness (checked by differences) > 0."""
    params = EYES[name]
    eq = drive_equilibrium(params, drives, muscle=muscle, strict=False)
    assert eq.stable == (eq.case_status in ("converged", "out_of_range"))
    if not eq.stable:
        assert eq.case_status in ("unstable", "not_converged") and not eq.converged
        return
    assert eq.min_stiffness > STIFFNESS_TOL_NM_PER_RAD
    a, c = (x[0] for x in _affine_tension(build_plant(params, muscle), rotvec_to_quat(eq.rotation_vector)[None],
                                          np.zeros((1, 3))))
    if np.min(np.abs(a * np.asarray(drives) + c)) < 1e-5:  # a tendon just slack: the differences straddle its kink
        return
    H = _fd_stiffness(params, eq.rotation_vector, np.asarray(drives), muscle)
    tol = {"atol": STIFFNESS_FD_NM_PER_RAD, "rtol": STIFFNESS_FD_RTOL}
    np.testing.assert_allclose(H, stiffness(params, eq.rotation_vector, drives, muscle=muscle), **tol)
    np.testing.assert_allclose(H, H.T, atol=STIFFNESS_FD_NM_PER_RAD + STIFFNESS_FD_RTOL * np.abs(H).max())
    least = np.linalg.eigvalsh(0.5 * (H + H.T))[0]
    assert least > STIFFNESS_TOL_NM_PER_RAD
    np.testing.assert_allclose(eq.min_stiffness, least, **tol)


def test_direct_problem_errors():
    with pytest.raises(InvalidInput, match=r"drives must be \(\.\.\., 4\) finite numbers"):
        drive_equilibrium(HEAD.left, [0.1, 0.2, -0.1, 0.3])
    with pytest.raises(InvalidInput, match="drives must be"):
        drive_equilibrium(HEAD.left, [0.1, 0.2, math.nan, 0.3])
    with pytest.raises(InvalidInput, match="unknown muscle model"):
        drive_equilibrium(HEAD.left, [0.1] * 4, muscle="spring")
    with pytest.raises(Infeasible, match="beyond the supported 50 deg"):
        drive_equilibrium(HEAD.left, [1.5, 0.05, 0.05, 0.05])  # 58 deg
    res = drive_equilibrium(HEAD.left, [[1.5, 0.05, 0.05, 0.05], [0.3, 0.2, 0.2, 0.2]], strict=False)
    assert list(res.case_status) == ["out_of_range", "converged"]


def test_slack_tendon_transmits_nothing():
    """A recessed muscle at its resting tone is slack: it pulls nothing (the linear model alone would push)."""
    params = apply_pathologies(HEAD, [parse_recession("left:medial:3")]).left
    eq = drive_equilibrium(params, [0.05, 0.05, 0.05, 0.05])  # 0.05 N - K_LT 3 mm < 0: slack
    assert eq.converged and eq.forces[2] == 0.0
    assert eq.rotation_vector[1] > 0.0  # the lateral rectus, unopposed, abducts the eye
    # with enough drive the medial rectus is taut again and balances at primary
    eq = drive_equilibrium(params, [0.05, 0.05, 0.05 + 32.0 * 3e-3, 0.05])
    np.testing.assert_allclose(eq.rotation_vector, 0.0, atol=1e-15)


def test_nmax_calibration():
    """The default N_max is the least with which the healthy eye holds 50 deg in every direction (to 0.01 N)."""
    for muscle, nmax in NMAX_DEFAULT_N.items():
        value = calibrate_nmax(muscle=muscle, directions=72)
        assert nmax - 0.01 < value <= nmax
        alpha = np.radians(np.arange(360.0))
        u = listing_rotvec(alpha, np.full_like(alpha, math.radians(50.0)))
        assert hold_drives(HEAD.left, u, bounds=drive_bounds(muscle, nmax=nmax), strict=False).holdable.all()
        assert not hold_drives(HEAD.left, u, bounds=drive_bounds(muscle, nmax=nmax - 0.01),
                               strict=False).holdable.all()


def test_stiffness_errors():
    with pytest.raises(InvalidInput, match="rotation_vector must be finite 3-vectors"):
        stiffness(HEAD.left, [0.1, math.nan, 0.0], [0.1] * 4)
    with pytest.raises(InvalidInput, match=r"drives must be \(\.\.\., 4\) finite numbers"):
        stiffness(HEAD.left, np.zeros(3), [0.1, -0.2, 0.1, 0.1])
    with pytest.raises(InvalidInput, match=r"drives of shape \(2, 4\) do not match rotation vectors of shape \(3, 3\)"):
        stiffness(HEAD.left, np.zeros((3, 3)), np.full((2, 4), 0.1))
    with pytest.raises(InvalidInput, match="unknown muscle model 'spring'"):
        stiffness(HEAD.left, np.zeros(3), [0.1] * 4, muscle="spring")
    H = stiffness(HEAD.left, np.zeros((2, 3)), [0.05] * 4)  # primary position at rest tone: K plus the muscles'
    assert H.shape == (2, 3, 3) and np.all(np.linalg.eigvalsh(H) > HEAD.left.K)


def test_a_branch_that_ends_is_unstable():
    """Paralysed superior rectus, 28.6 deg towards alpha = 2 rad: a saddle, and no stable branch from rest."""
    params = EYES["paralysed"]
    fix = fixation_drives(params, gaze_direction(2.0, 0.5), bounds=drive_bounds(nmax=5.0))
    assert np.linalg.eigvalsh(stiffness(params, fix.rotation_vector, fix.drives))[0] < 0
    eq = drive_equilibrium(params, fix.drives, strict=False)
    assert eq.case_status == "unstable" and not eq.stable and np.isnan(eq.rotation_vector).all()
    with pytest.raises(NotConverged, match="no stable equilibrium is reached as the drives rise from zero for 1 of 1"):
        drive_equilibrium(params, fix.drives)


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(sorted(EYES)), muscle=st.sampled_from(["linear", "hill"]),
       nmax=st.sampled_from([None, 3.0]), alpha=st.floats(0.0, 2 * math.pi), theta=st.floats(0.0, math.radians(40.0)))
@example(name="paralysed", muscle="linear", nmax=3.0, alpha=3.0, theta=0.5)  # a saddle, -2.7e-4 N m/rad
@example(name="paralysed", muscle="hill", nmax=3.0, alpha=3.0, theta=0.5)  # a saddle, -1.1e-4 N m/rad
def test_fixation_reports_its_stability(name, muscle, nmax, alpha, theta):
    """A fixation is stable exactly where its stiffness, by differences of the numpy torque, is positive
    definite; one held only at a saddle is "unstable" and the drive-level direct problem never answers it."""
    params, bounds = EYES[name], drive_bounds(muscle, nmax=nmax)
    fix = fixation_drives(params, gaze_direction(alpha, theta), bounds=bounds)
    assert fix.stable == (fix.holdable and fix.min_stiffness > STIFFNESS_TOL_NM_PER_RAD)
    assert fix.converged == bool(fix.stable) and (fix.case_status == "unstable") == (fix.holdable and not fix.stable)
    if not fix.holdable:
        assert np.isnan(fix.min_stiffness) and fix.case_status in ("not holdable", "not converged")
        return
    assert fix.case_status == ("holdable" if fix.stable else "unstable") == fix.status
    a, c = (x[0] for x in _affine_tension(build_plant(params, muscle), rotvec_to_quat(fix.rotation_vector)[None],
                                          np.zeros((1, 3))))
    if np.min(np.abs(a * fix.drives + c)) >= 1e-5:  # no tendon just slack, where the differences straddle its kink
        H = _fd_stiffness(params, fix.rotation_vector, fix.drives, muscle)
        least = np.linalg.eigvalsh(0.5 * (H + H.T))[0]
        np.testing.assert_allclose(fix.min_stiffness, least, atol=STIFFNESS_FD_NM_PER_RAD,
                                   rtol=STIFFNESS_FD_RTOL)
    if not fix.stable:  # started on the saddle, the direct problem answers another root or none
        eq = drive_equilibrium(params, fix.drives, muscle=muscle, guess=fix.rotation_vector, strict=False)
        assert not np.allclose(eq.rotation_vector, fix.rotation_vector, rtol=0, atol=1e-6) or not eq.stable


@pytest.mark.parametrize("muscle", ["linear", "hill"])
def test_fixation_stability_by_nlp_agrees_with_the_exact_one(muscle):
    """A paralysed superior rectus at nmax = 3 N holds about a third of the orientations within 40 deg only at a
    saddle (6 and 8 of these 24, linear and Hill): the NLP path
    (the same eye spelled out per muscle) flags the same ones, at least effort and as a feasibility test."""
    params = EYES["paralysed"]
    spelled = params.replace(insertions=tuple(map(tuple, insertion_points(params))))
    rng = np.random.default_rng(1)
    g = gaze_direction(rng.uniform(0.0, 2 * math.pi, 24), rng.uniform(0.0, math.radians(40.0), 24))
    bounds = drive_bounds(muscle, nmax=3.0)
    exact = fixation_drives(params, g, bounds=bounds)
    assert exact.method == "listing" and 3 <= np.sum(exact.case_status == "unstable") <= 21
    for least_effort in (True, False):
        nlp = fixation_drives(spelled, g, bounds=bounds, least_effort=least_effort)
        assert nlp.method == "nlp"
        np.testing.assert_array_equal(nlp.case_status, exact.case_status)
    np.testing.assert_allclose(fixation_drives(spelled, g, bounds=bounds).drives, exact.drives, atol=FIXATION_NLP_N)
