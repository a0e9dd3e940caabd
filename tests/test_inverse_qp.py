"""Least-effort QP: the exact batched solver, the qpsolvers backends, KKT, bounds, symmetries."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from eyecontrol import Infeasible, InvalidInput, NotConverged, PlantParams, SolverNotFound
from eyecontrol.geometry import torque_directions_half_angle, n_omega, listing_axis
from eyecontrol.inverse import (
    OSQPSession,
    available_qp_solvers,
    equilibrium_matrix,
    qp_forces,
    qp_forces_exact,
    solve_box_qp,
)
from tolerances import (
    DEG,
    INVERSE_MATRIX_M,
    INVERSE_SYMMETRY_N,
    QP_FORCE_ATOL,
    QP_KKT_N,
    QP_KKT_SIGN_N,
    TORQUE_RESIDUAL_NM,
)

orientations = st.tuples(st.floats(-math.pi, math.pi), st.floats(0.0, 50 * DEG))
settings_qp = st.tuples(
    st.floats(0.0, 1.0),  # tone [N]
    st.floats(0.0, 0.3),  # fmin [N]
    st.one_of(st.just(math.inf), st.floats(0.6, 2.0)),  # fmax [N]
)


def test_matrix_rows_match_the_numpy_geometry():
    p = PlantParams()
    alpha, theta = np.array([0.0, 0.4, 2.0, -1.0]), np.array([0.0, 0.2, 0.5, 0.8])
    A, b = equilibrium_matrix(alpha, theta, p)
    m = torque_directions_half_angle(alpha, theta, p)  # (n, 4, 3), eq. (7)
    v = listing_axis(alpha)
    e2 = np.cross(n_omega(alpha, theta), v)
    np.testing.assert_allclose(A[:, 0], p.radius * np.einsum("nij,nj->ni", m, v), atol=INVERSE_MATRIX_M)
    np.testing.assert_allclose(A[:, 1], p.radius * np.einsum("nij,nj->ni", m, e2), atol=INVERSE_MATRIX_M)
    np.testing.assert_allclose(b, np.stack([p.K * theta, 0 * theta], -1))
    # the third direction, n_omega, carries no torque: eq. (24) has two independent rows
    np.testing.assert_allclose(np.einsum("nij,nj->ni", m, n_omega(alpha, theta)), 0, atol=1e-15)


def test_least_effort_silences_an_antagonist():
    r = qp_forces_exact(np.array([0, 30, 45, 60, 90]) * DEG, 20 * DEG)
    assert r.residual < TORQUE_RESIDUAL_NM
    # looking down (alpha = 0): the superior rectus is silent; looking lateral-down: superior and medial
    assert r.forces[0, 1] == 0 and r.forces[2, 1] == 0 and r.forces[2, 2] == 0
    assert np.all(np.sum(r.forces == 0, axis=-1) >= 1)
    # the QP needs far less effort than the closed form's co-contraction
    from eyecontrol.inverse import closed_form_forces
    assert np.all(r.effort < 0.2 * closed_form_forces(r.alpha, r.theta).effort)


def test_primary_position():
    np.testing.assert_array_equal(qp_forces_exact(0.3, 0.0).forces, 0.0)
    np.testing.assert_allclose(qp_forces_exact(0.3, 0.0, tone=0.4).forces, 0.4, atol=1e-15)


def test_tone_gives_reciprocal_innervation():
    tone = 0.5
    r = qp_forces_exact(0.0, np.array([5, 15, 30]) * DEG, tone=tone)
    inferior, superior = r.forces[:, 3], r.forces[:, 1]
    assert np.all(inferior > tone) and np.all(superior < tone)
    assert np.all(np.diff(inferior) > 0) and np.all(np.diff(superior) < 0)
    # with a floor, the antagonist stops at fmin
    low = qp_forces_exact(0.0, 45 * DEG, tone=0.1, fmin=0.05)
    assert low.forces[1] == pytest.approx(0.05, abs=1e-15)


def _kkt(r, A):
    f, y, z = r.forces, r.lagrange_eq, r.lagrange_box
    stationarity = f - r.tone + np.einsum("...ij,...i->...j", A, y) + z
    np.testing.assert_allclose(stationarity, 0, atol=QP_KKT_N)
    at_lo = np.isclose(f, r.fmin, rtol=0, atol=1e-12)
    at_hi = np.isclose(f, r.fmax, rtol=0, atol=1e-12)
    assert np.all(z[at_lo & ~at_hi] <= QP_KKT_SIGN_N)
    assert np.all(z[at_hi & ~at_lo] >= -QP_KKT_SIGN_N)
    np.testing.assert_allclose(z[~at_lo & ~at_hi], 0, atol=QP_KKT_N)


@settings(max_examples=60, deadline=None)
@given(orientations, settings_qp)
def test_exact_solver_kkt_bounds_and_residual(o, s):
    alpha, theta = o
    tone, fmin, fmax = s
    try:
        r = qp_forces_exact(alpha, theta, tone=tone, fmin=fmin, fmax=fmax)
    except Infeasible:
        # only a finite fmax can make it infeasible; then it is infeasible without fmin too
        assert math.isfinite(fmax)
        assume(False)
    assert r.residual_torque_Nm < TORQUE_RESIDUAL_NM
    assert np.all(r.forces >= fmin) and np.all(r.forces <= fmax)
    A, _ = equilibrium_matrix(alpha, theta)
    _kkt(r, A)


@settings(max_examples=30, deadline=None)
@given(orientations, settings_qp)
def test_exact_solver_mirror_symmetries(o, s):
    alpha, theta = o
    tone, fmin, fmax = s
    fmax = math.inf
    f = qp_forces_exact(alpha, theta, tone=tone, fmin=fmin, fmax=fmax).forces
    for mirrored, perm in {math.pi / 2 - alpha: [3, 2, 1, 0], -alpha: [2, 1, 0, 3],
                           math.pi - alpha: [0, 3, 2, 1]}.items():
        g = qp_forces_exact(mirrored, theta, tone=tone, fmin=fmin, fmax=fmax).forces
        np.testing.assert_allclose(g, f[perm], atol=INVERSE_SYMMETRY_N)


@pytest.mark.parametrize("solver", available_qp_solvers())
@pytest.mark.parametrize("tone, fmin, fmax", [(0.0, 0.0, math.inf), (0.5, 0.0, math.inf), (0.5, 0.1, 0.8)])
def test_qpsolvers_backends_agree_with_the_exact_solver(solver, tone, fmin, fmax):
    rng = np.random.default_rng(3)
    alpha = np.r_[0.0, math.pi / 2, rng.uniform(-math.pi, math.pi, 10)]
    theta = np.r_[20 * DEG, 1 * DEG, rng.uniform(0, 40 * DEG, 10)]
    ref = qp_forces_exact(alpha, theta, tone=tone, fmin=fmin, fmax=fmax)
    got = qp_forces(alpha, theta, tone=tone, fmin=fmin, fmax=fmax, solver=solver)
    np.testing.assert_allclose(got.forces, ref.forces, rtol=0, atol=QP_FORCE_ATOL)
    assert got.solver == solver and got.converged
    assert np.all(got.forces >= fmin) and np.all(got.forces <= fmax)
    assert got.residual < 1e-9  # N m: the backends' own equality tolerance, scaled by r


@pytest.mark.parametrize("solver", available_qp_solvers())
def test_primary_position_is_right_or_an_error(solver):
    # f = 0 at a vertex of the box: interior-point backends may stall there; never a wrong number
    try:
        got = qp_forces(0.0, 0.0, solver=solver)
    except NotConverged as exc:
        assert solver in str(exc) and "a solution exists" in str(exc)
    else:
        np.testing.assert_allclose(got.forces, 0.0, atol=QP_FORCE_ATOL)


@settings(max_examples=30, deadline=None)
@given(orientations, settings_qp)
def test_osqp_default_agrees_with_exact(o, s):
    alpha, theta = o
    tone, fmin, fmax = s
    try:
        ref = qp_forces_exact(alpha, theta, tone=tone, fmin=fmin, fmax=fmax)
    except Infeasible:
        with pytest.raises(Infeasible, match="binding"):
            qp_forces(alpha, theta, tone=tone, fmin=fmin, fmax=fmax)
        return
    got = qp_forces(alpha, theta, tone=tone, fmin=fmin, fmax=fmax)
    np.testing.assert_allclose(got.forces, ref.forces, rtol=0, atol=QP_FORCE_ATOL)


def test_osqp_session_reuses_one_workspace():
    session = OSQPSession(tone=0.3)
    alpha = np.linspace(0, 2 * math.pi, 9)
    theta = np.linspace(0, 40 * DEG, 9)
    A, b = equilibrium_matrix(alpha, theta)
    ref = qp_forces_exact(alpha, theta, tone=0.3).forces
    got = np.array([session.solve_rows(A[k], b[k])[0] for k in range(9)])
    np.testing.assert_allclose(got, ref, rtol=0, atol=QP_FORCE_ATOL)


def test_infeasible_names_the_binding_bound():
    with pytest.raises(Infeasible, match=r"upper bound fmax = 0.01 N is binding") as info:
        qp_forces(0.0, 30 * DEG, fmax=0.01)
    assert info.value.status == "infeasible"
    with pytest.raises(Infeasible, match=r"upper bound fmax = 0.01 N is binding"):
        qp_forces_exact(0.0, 30 * DEG, fmax=0.01)
    with pytest.raises(Infeasible, match=r"fmin = 0.9 N and fmax = 0.9 N are binding together"):
        qp_forces_exact(0.0, 30 * DEG, fmin=0.9, fmax=0.9, tone=0.9)
    with pytest.raises(Infeasible, match=r"1 of 3 orientations infeasible; first at index 1:"):
        qp_forces_exact(0.0, np.array([0.0, 30, 0]) * DEG, fmax=0.1)


def test_unknown_solver_lists_the_installed_ones():
    with pytest.raises(SolverNotFound, match=r"unknown or uninstalled QP solver 'nosuch'; installed: .*osqp"):
        qp_forces(0.0, 0.1, solver="nosuch")
    assert qp_forces(0.2, 0.3, solver="exact").solver == "exact"


@pytest.mark.parametrize("kw, match", [
    (dict(fmin=0.5, fmax=0.2), r"fmin = 0.5 N is larger than fmax = 0.2 N"),
    (dict(tone=-1.0), r"tone = -1 is outside the supported range \[0, 100\] N"),
    (dict(fmin=float("nan")), r"fmin = nan is outside the supported range"),
    (dict(fmax=-1.0), r"fmax = -1 is outside the supported range \[0, inf\] N"),
    (dict(tone=1e308), r"tone = 1e\+308 is outside the supported range \[0, 100\] N"),
])
def test_bad_settings_are_refused(kw, match):
    with pytest.raises(InvalidInput, match=match):
        qp_forces_exact(0.0, 0.1, **kw)
    with pytest.raises(InvalidInput, match=match):
        qp_forces(0.0, 0.1, **kw)


def test_solve_box_qp_degenerate_faces():
    # rows that only a vertex satisfies: all forces at fmin = 0 is the optimum
    A = np.array([[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0]])
    sol = solve_box_qp(A, np.zeros(2))
    np.testing.assert_array_equal(sol.f, 0.0)
    sol = solve_box_qp(A, np.array([1.0, 0.0]), fmax=1.5)
    np.testing.assert_allclose(sol.f, [1.0, 0.0, 0.0, 0.0], atol=1e-15)
    # f1 - f2 = 1 cannot hold within [0, 0.5]
    sol = solve_box_qp(A, np.array([1.0, 0.0]), fmax=0.5)
    assert not sol.feasible and np.all(np.isnan(sol.f))


@settings(max_examples=40, deadline=None)
@given(o=orientations, lo=st.lists(st.floats(0.0, 0.3), min_size=4, max_size=4),
       width=st.lists(st.floats(0.2, 2.0), min_size=4, max_size=4),
       tone=st.lists(st.floats(0.0, 0.5), min_size=4, max_size=4))
def test_exact_solver_takes_per_muscle_tone_and_bounds(o, lo, width, tone):
    """Per-muscle tone and bounds (the saccade's holding QP): the exact solver against quadprog."""
    from qpsolvers import solve_qp

    A, b = equilibrium_matrix(*o)
    A, b = A / PlantParams().radius, b / PlantParams().radius  # O(1) rows, as the solvers use them
    lo, tone = np.array(lo), np.array(tone)
    hi = lo + np.array(width)
    ref = solve_qp(np.eye(4), -tone, A=A, b=b, lb=lo, ub=hi, solver="quadprog")
    sol = solve_box_qp(A, b, tone, lo, hi)
    assert bool(sol.feasible) == (ref is not None)
    if ref is not None:
        np.testing.assert_allclose(sol.f, ref, atol=QP_FORCE_ATOL)
    # the scalar fast path and the per-muscle path are the same solver
    scalar = solve_box_qp(A, b, 0.1, 0.05, 1.5)
    per_muscle = solve_box_qp(A, b, np.full(4, 0.1), np.full(4, 0.05), np.full(4, 1.5))
    np.testing.assert_allclose(per_muscle.f, scalar.f, atol=QP_KKT_N)
    # a batch with one row of bounds per case
    batch = solve_box_qp(np.stack([A, A]), np.stack([b, b]), tone, np.stack([lo, np.zeros(4)]), np.inf)
    np.testing.assert_allclose(batch.f[1], solve_box_qp(A, b, tone, 0.0, np.inf).f, atol=QP_KKT_N)
