"""Newton rootfinds of the direct problem: agreement, iterations, Listing's law emerging."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import PlantParams
from eyecontrol.direct import NOT_REPORTED, direct_newton, direct_recursive, newton_iterates, solve_direct
from eyecontrol.direct._result import listing_torque, pulley_torque
from eyecontrol.errors import Infeasible, InvalidInput, NotConverged, SolverNotFound
from tolerances import (
    DIRECT_AGREE_DEG,
    DIRECT_AGREE_SOLVER_TOL,
    DIRECT_BATCH_DEG,
    NEWTON_MAX_STEPS,
    PULLEY_TORSION_DEG,
    PULLEY_TORSION_ROUNDOFF_RAD,
    TORQUE_RESIDUAL_NM,
)

FIG14_FORCES = [0.5635, 0.4786, 0.5026, 0.5867]
# forces up to 0.3 N, a muscle silent with probability ~1/2: equilibria below ~40 deg
forces_small = st.lists(st.one_of(st.just(0.0), st.floats(0.0, 0.3)), min_size=4, max_size=4)
TIGHT = DIRECT_AGREE_SOLVER_TOL


def _all_methods(f, tol=TIGHT):
    return (direct_recursive(f, tol=tol), direct_newton(f, model="listing", tol=tol),
            direct_newton(f, model="pulley", tol=tol))


def test_figure14_all_methods_agree():
    rec, lst, pul = _all_methods(FIG14_FORCES)
    for r in (lst, pul):
        np.testing.assert_allclose(np.degrees(r.rotation_vector), np.degrees(rec.rotation_vector),
                                   atol=DIRECT_AGREE_DEG)
    np.testing.assert_allclose(math.degrees(lst.theta), 20.005917, atol=1e-6)


@settings(max_examples=40, deadline=None)
@given(forces_small)
def test_random_forces_methods_agree(f):
    rec, lst, pul = _all_methods(f)
    for r in (lst, pul):
        np.testing.assert_allclose(np.degrees(r.rotation_vector), np.degrees(rec.rotation_vector),
                                   atol=DIRECT_AGREE_DEG)


@settings(max_examples=40, deadline=None)
@given(forces_small)
def test_newton_steps_and_listing_law(f):
    for model in ("listing", "pulley"):
        r = direct_newton(f, model=model)
        assert r.converged and r.iterations <= NEWTON_MAX_STEPS
    # nothing in the pulley model assumes Listing's law, yet its torsion vanishes
    assert abs(math.degrees(r.torsion)) < PULLEY_TORSION_DEG


def test_pulley_torsion_is_round_off_when_converged_further():
    rng = np.random.default_rng(7)
    F = rng.uniform(0.0, 0.3, (200, 4)) * (rng.random((200, 4)) < 0.7)
    r = direct_newton(F, model="pulley", tol=1e-15)
    assert np.max(np.abs(r.torsion)) < PULLEY_TORSION_ROUNDOFF_RAD


def test_independent_numpy_residuals():
    # the CasADi solutions checked with the numpy geometry (eq. 5 and eq. 16)
    P = PlantParams()
    f = np.asarray(FIG14_FORCES)
    lst = direct_newton(f, model="listing")
    pul = direct_newton(f, model="pulley")
    assert np.linalg.norm(P.K * lst.rotation_vector - listing_torque(lst.rotation_vector, f, P)) < TORQUE_RESIDUAL_NM
    assert np.linalg.norm(P.K * pul.rotation_vector - pulley_torque(pul.rotation_vector, f, P)) < TORQUE_RESIDUAL_NM
    assert lst.residual < TORQUE_RESIDUAL_NM and pul.residual < TORQUE_RESIDUAL_NM


def test_silent_muscles_from_primary():
    # minimum-effort-like force sets: two agonists, the antagonists silent
    for f in ([0.25, 0.0, 0.0, 0.2], [0.0, 0.3, 0.05, 0.0], [0.3, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.28]):
        for model in ("listing", "pulley"):
            r = direct_newton(f, model=model)
            assert r.converged and r.iterations <= NEWTON_MAX_STEPS, (f, model, r.iterations)


@pytest.mark.parametrize("solver", ["fast_newton", "kinsol"])
@pytest.mark.parametrize("model", ["listing", "pulley"])
def test_other_rootfinders_agree(solver, model):
    ref = direct_newton(FIG14_FORCES, model=model, tol=TIGHT)
    r = direct_newton(FIG14_FORCES, model=model, solver=solver, tol=TIGHT)
    np.testing.assert_allclose(np.degrees(r.rotation_vector), np.degrees(ref.rotation_vector),
                               atol=DIRECT_AGREE_DEG)


def test_jit_fast_newton_agrees():
    try:
        r = direct_newton(FIG14_FORCES, model="pulley", solver="fast_newton", jit=True)
    except SolverNotFound as exc:  # no C compiler on this machine
        pytest.skip(str(exc))
    ref = direct_newton(FIG14_FORCES, model="pulley")
    np.testing.assert_allclose(r.rotation_vector, ref.rotation_vector, atol=1e-14)
    assert r.iterations == NOT_REPORTED  # a compiled rootfinder does not report them


@pytest.mark.parametrize("guess", ["recursive", [0.3, 0.2, 0.0]])
def test_initial_guesses_reach_the_same_root(guess):
    ref = direct_newton(FIG14_FORCES, model="pulley")
    r = direct_newton(FIG14_FORCES, model="pulley", guess=guess)
    np.testing.assert_allclose(r.rotation_vector, ref.rotation_vector, atol=1e-13)


@pytest.mark.parametrize("model", ["listing", "pulley"])
def test_zero_forces_give_primary(model):
    r = direct_newton(np.zeros(4), model=model)
    np.testing.assert_array_equal(r.rotation_vector, np.zeros(3))
    assert r.theta == 0.0 and r.alpha == 0.0


@pytest.mark.parametrize("model", ["listing", "pulley"])
def test_mapped_batch_matches_single_solves(model):
    rng = np.random.default_rng(3)
    F = rng.uniform(0.0, 0.3, (3, 5, 4))
    batch = direct_newton(F, model=model)
    assert batch.rotation_vector.shape == (3, 5, 3) and batch.converged_mask.all()
    # the mapped rootfinder does not report them: one int per case all the same
    assert batch.iterations.shape == (3, 5) and np.all(batch.iterations == NOT_REPORTED)
    for f, u in zip(F.reshape(-1, 4), batch.rotation_vector.reshape(-1, 3)):
        np.testing.assert_allclose(np.degrees(u), np.degrees(direct_newton(f, model=model).rotation_vector),
                                   atol=DIRECT_BATCH_DEG)


def test_newton_iterates_converge_quadratically():
    it = newton_iterates(FIG14_FORCES, model="pulley", steps=4)
    ref = direct_newton(FIG14_FORCES, model="pulley", tol=TIGHT).rotation_vector
    err = np.linalg.norm(it - ref, axis=-1)
    assert err[0] == pytest.approx(np.linalg.norm(ref))
    assert err[1] < 0.5 * err[0] and err[2] < err[1] ** 1.5 and err[3] < 1e-10


def test_not_converged_carries_last_iterate():
    with pytest.raises(NotConverged, match="did not converge") as info:
        direct_newton(FIG14_FORCES, max_iter=1)
    assert info.value.status == "not_converged"
    assert 0 < info.value.result.theta < math.radians(20)


def test_out_of_range_is_infeasible():
    with pytest.raises(Infeasible, match="outside the supported range") as info:
        direct_newton([0.9, 0.0, 0.0, 0.8], model="listing")
    assert info.value.result.case_status == "out_of_range"


def test_batch_failure_marks_the_cases():
    F = np.array([FIG14_FORCES, [0.9, 0.0, 0.0, 0.8]])
    with pytest.raises(Infeasible, match="1 of 2 cases") as info:
        direct_newton(F)
    r = info.value.result
    np.testing.assert_array_equal(r.converged_mask, [True, False])
    assert list(r.case_status) == ["converged", "out_of_range"]


def test_bad_names():
    with pytest.raises(InvalidInput, match="unknown model"):
        direct_newton(FIG14_FORCES, model="hill")
    with pytest.raises(SolverNotFound, match="unknown rootfinder"):
        direct_newton(FIG14_FORCES, solver="ipopt")
    with pytest.raises(InvalidInput, match="guess"):
        direct_newton(FIG14_FORCES, guess="middle")
    with pytest.raises(InvalidInput, match="unknown method"):
        solve_direct(FIG14_FORCES, method="bisection")
    with pytest.raises(InvalidInput, match="listing model only"):
        solve_direct(FIG14_FORCES, method="recursive", model="pulley")
    with pytest.raises(InvalidInput, match="non-negative"):
        direct_newton([0.1, -0.1, 0.1, 0.1])


@pytest.mark.parametrize("solver", ["auto", "newton"])
def test_denormal_scale_force_from_primary(solver):
    # a force of ~1e-158 N once made the dense-QR Newton stop at primary (pulley model)
    f = [0.0, 0.0, 0.25, 6.716866313089834e-158]
    ref = direct_recursive(f, tol=TIGHT)
    r = direct_newton(f, model="pulley", solver=solver)
    assert r.converged and r.iterations <= NEWTON_MAX_STEPS
    np.testing.assert_allclose(np.degrees(r.rotation_vector), np.degrees(ref.rotation_vector),
                               atol=DIRECT_AGREE_DEG)


def test_auto_batch_falls_back_to_newton_where_fast_newton_fails():
    # fast_newton diverges on the denormal-scale case; "auto" re-solves it with newton
    F = np.array([FIG14_FORCES, [0.0, 0.0, 0.25, 6.716866313089834e-158]])
    with pytest.raises(NotConverged):
        direct_newton(F, model="pulley", solver="fast_newton")
    r = direct_newton(F, model="pulley")
    assert r.converged_mask.all() and r.solver == "casadi auto"
    for f, u in zip(F, r.rotation_vector):
        np.testing.assert_allclose(u, direct_newton(f, model="pulley", solver="newton").rotation_vector,
                                   atol=1e-13)
