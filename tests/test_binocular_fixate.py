"""Both eyes fixating a target: orientations and forces, fixed and active pulleys, the pulley-model inverse."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial.transform import Rotation

from eyecontrol import InvalidInput, PlantParams, preset
from eyecontrol.binocular import Head, NotHoldable, fixate, target_from_version
from eyecontrol.geometry import insertion_points, listing_rotvec
from eyecontrol.inverse import (
    closed_form_forces,
    least_residual_forces,
    pulley_equilibrium,
    pulley_forces,
    qp_forces,
    qp_forces_exact,
)
from tolerances import (
    FIXATE_FAR_FORCE_N,
    FIXATE_FAR_VERGENCE_DEG,
    INVERSE_SYMMETRY_N,
    L2_FIXED_RESIDUAL_SHARE,
    L2_TORSION_DEG,
    MIRROR_SWAP_BACKEND_N,
    PULLEY_RANK3_MIN_RATIO,
    QP_FORCE_ATOL,
    QP_TORQUE_RESIDUAL_NM,
    TORQUE_RESIDUAL_NM,
)

H = Head()
D = math.radians
# (method, solver): the closed form, the exact batched QP, OSQP and one more installed backend
METHODS = [("closed-form", None), ("qp", "exact"), ("qp", "osqp"), ("qp", "daqp")]
# (rule, pulleys) settings that can hold their orientations
HOLDABLE = [("listing", "fixed"), ("listing", "active"), ("l2", "active")]


def _midline(elevation_deg: float, vergence_deg: float) -> np.ndarray:
    """The midline target at an elevation whose lines of sight meet at the vergence (63 mm IPD)."""
    return target_from_version(0.0, D(elevation_deg), 0.0315 / math.tan(D(vergence_deg) / 2))


def _primary_forces(method: str, solver: str | None) -> np.ndarray:
    return (closed_form_forces(0.0, 0.0) if method == "closed-form" else qp_forces_exact(0.0, 0.0)).forces


@pytest.mark.parametrize("method, solver", METHODS)
@pytest.mark.parametrize("rule, pulleys", [*HOLDABLE, ("l2", "fixed")])
def test_a_far_target_puts_both_eyes_at_primary(method, solver, rule, pulleys):
    r = fixate([0.0, 0.0, 1e8], rule=rule, pulleys=pulleys, method=method, solver=solver)
    assert math.degrees(r.vergence) < FIXATE_FAR_VERGENCE_DEG
    for eye in (r.left, r.right):
        assert math.degrees(np.linalg.norm(eye.orientation.rotation_vector)) < FIXATE_FAR_VERGENCE_DEG
        np.testing.assert_allclose(eye.forces, _primary_forces(method, solver), rtol=0, atol=FIXATE_FAR_FORCE_N)
        assert eye.residual_torque_Nm < (TORQUE_RESIDUAL_NM if solver in (None, "exact") else QP_TORQUE_RESIDUAL_NM)
    assert r.converged and r.pulleys == pulleys


def test_a_near_midline_target_converges_both_eyes_on_the_medial_recti():
    near, far = fixate([0.0, 0.0, 0.25]), fixate([0.0, 0.0, 1e8])
    verg = 2 * math.atan(0.0315 / 0.25)
    np.testing.assert_allclose(near.vergence, verg, rtol=0, atol=1e-14)
    assert round(math.degrees(verg), 2) == 14.36
    for eye, nasal in (("left", -1.0), ("right", 1.0)):  # the nose is at -h1 for the left eye, +h1 for the right
        o = near.eye(eye).orientation
        np.testing.assert_allclose(o.theta, verg / 2, rtol=0, atol=1e-14)
        assert round(math.degrees(float(o.theta)), 2) == 7.18
        assert nasal * o.gaze[0] > 0 and o.torsion == 0.0
        f, f_far = near.eye(eye).forces, far.eye(eye).forces
        assert f[2] > f_far[2] and f[0] < f_far[0]  # medial up, lateral down
    qp_near, qp_far = (fixate(t, method="qp", solver="exact") for t in ([0, 0, 0.25], [0, 0, 1e8]))
    for eye in ("left", "right"):
        np.testing.assert_allclose(qp_far.eye(eye).forces, 0.0, atol=FIXATE_FAR_FORCE_N)
        f = qp_near.eye(eye).forces
        assert f[0] == 0.0 and f[2] == f.max() > 0.05  # least effort: the medial holds, the lateral falls silent


_RNG = np.random.default_rng(7)
_TARGETS = np.column_stack([_RNG.uniform(-0.3, 0.3, 6), _RNG.uniform(-0.25, 0.25, 6), _RNG.uniform(0.3, 2.0, 6)])


@pytest.mark.parametrize("method, solver", METHODS)
@pytest.mark.parametrize("rule, pulleys", [*HOLDABLE, ("l2", "fixed")])
def test_mirrored_targets_swap_the_eyes(method, solver, rule, pulleys):
    targets = _TARGETS.copy()
    if pulleys == "fixed" and rule == "l2":
        targets[:, 1] = 0.0  # fixed pulleys hold L2 only in the horizontal plane, where it has no torsion
    a = fixate(targets, rule=rule, pulleys=pulleys, method=method, solver=solver)
    b = fixate(targets * [-1, 1, 1], rule=rule, pulleys=pulleys, method=method, solver=solver)
    atol = INVERSE_SYMMETRY_N if solver in (None, "exact") else MIRROR_SWAP_BACKEND_N
    np.testing.assert_allclose(a.left.forces, b.right.forces, rtol=0, atol=atol)
    np.testing.assert_allclose(a.right.forces, b.left.forces, rtol=0, atol=atol)
    np.testing.assert_allclose(a.left.orientation.torsion, b.right.orientation.torsion, rtol=0, atol=1e-15)
    assert not np.allclose(a.left.forces, a.right.forces)  # the test can fail: the eyes do differ


def _l2_torsion_reference(head: Head, target: np.ndarray, gain: float, eye: str) -> float:
    """Eye-frame torsion of R = Q R_L(Q^T g), written with scipy's rotations [deg]."""
    centre = head.centre(eye)
    sight = [(target - head.centre(e)) / np.linalg.norm(target - head.centre(e)) for e in ("left", "right")]
    verg = math.atan2(np.linalg.norm(np.cross(*sight)), float(np.dot(*sight)))
    g = (target - centre) / np.linalg.norm(target - centre)
    if eye == "right":
        g = g * [-1, 1, 1]  # the right eye's model frame is the mirror image
    Q = Rotation.from_rotvec([0.0, gain * verg, 0.0])  # the primary direction turned temporally
    gp = Q.inv().apply(g)
    axis = np.cross([0.0, 0.0, 1.0], gp)
    R_L = Rotation.from_rotvec(axis / np.linalg.norm(axis) * math.acos(gp[2]))  # h3 -> g' about an axis _|_ h3
    return math.degrees((Q * R_L).as_rotvec()[2])


@pytest.mark.parametrize("elevation, sign", [(20.0, 1.0), (-20.0, -1.0)])
def test_l2_torsion_has_the_published_sign_and_size(elevation, sign):
    target = _midline(elevation, 10.0)
    r = fixate(target, rule="l2", l2_gain=0.23)
    np.testing.assert_allclose(math.degrees(r.vergence), 10.0, atol=1e-12)
    for eye in ("left", "right"):
        torsion = math.degrees(float(r.eye(eye).orientation.torsion))
        assert sign * torsion > 0  # intorsion in upgaze, extorsion in downgaze (Mok et al. 1992)
        np.testing.assert_allclose(torsion, _l2_torsion_reference(H, target, 0.23, eye), rtol=0,
                                   atol=L2_TORSION_DEG)
        assert round(abs(torsion), 2) == 0.40
        # on active pulleys the forces are the L1 forces at the eye's turned-frame Listing coordinates
        o = r.eye(eye).orientation
        np.testing.assert_allclose(r.eye(eye).forces, closed_form_forces(o.alpha, o.theta).forces, atol=1e-15)
    np.testing.assert_allclose(r.cyclovergence, 2 * r.left.orientation.torsion, rtol=1e-12)


@pytest.mark.parametrize("method, solver", METHODS)
def test_l2_at_gain_zero_is_l1(method, solver):
    targets = np.array([_midline(20.0, 10.0), [0.1, -0.05, 0.4]])
    a = fixate(targets, rule="l2", l2_gain=0.0, method=method, solver=solver)
    b = fixate(targets, rule="listing", method=method, solver=solver)
    for eye in ("left", "right"):
        np.testing.assert_allclose(a.eye(eye).orientation.rotation_vector, b.eye(eye).orientation.rotation_vector,
                                   rtol=0, atol=1e-15)
        np.testing.assert_allclose(a.eye(eye).forces, b.eye(eye).forces, rtol=0, atol=1e-15)


@pytest.mark.parametrize("elevation", [20.0, -20.0])
@pytest.mark.parametrize("target_form", ["vergence 14 deg", "0.25 m"])
def test_fixed_pulleys_cannot_hold_l2(elevation, target_form):
    target = _midline(elevation, 14.0) if target_form == "vergence 14 deg" else \
        target_from_version(0.0, D(elevation), 0.25)
    for eye in ("left", "right"):
        u = fixate(target, rule="l2").eye(eye).orientation.rotation_vector_eye
        A, b = pulley_equilibrium(u)
        sv = np.linalg.svd(A, compute_uv=False)
        assert sv[2] / sv[0] > PULLEY_RANK3_MIN_RATIO  # the four torque directions span 3-D
        # A f = b has solutions, but none with f >= 0 (an independent LP feasibility check)
        assert np.linalg.norm(A @ np.linalg.lstsq(A, b, rcond=None)[0] - b) < TORQUE_RESIDUAL_NM
        assert linprog(np.zeros(4), A_eq=A / 0.011, b_eq=b / 0.011, bounds=(0, None)).status == 2
        best = least_residual_forces(u)
        lo, hi = L2_FIXED_RESIDUAL_SHARE
        assert lo <= float(best.residual_share) <= hi  # 2.7-4 % of the needed torque is left over
    with pytest.raises(NotHoldable, match="not holdable.*binding bound is f >= 0") as info:
        fixate(target, rule="l2", pulleys="fixed", method="qp")
    e = info.value
    assert e.status == "not holdable" and e.eye == "left"
    assert lo <= e.residual_share <= hi
    np.testing.assert_allclose(e.residual_torque_Nm, float(least_residual_forces(
        fixate(target, rule="l2").left.orientation.rotation_vector_eye).residual_torque_Nm), rtol=1e-9)
    for method, solver in METHODS:
        with pytest.raises(NotHoldable, match="left eye: not holdable"):
            fixate(target, rule="l2", pulleys="fixed", method=method, solver=solver)


def test_the_least_residual_forces_are_the_nonnegative_least_squares():
    from scipy.optimize import nnls

    u = fixate(_midline(20.0, 14.0), rule="l2").left.orientation.rotation_vector_eye
    A, b = pulley_equilibrium(u)
    f, res = nnls(A / 0.011, b / 0.011)
    best = least_residual_forces(u)
    np.testing.assert_allclose(best.forces, f, atol=1e-12)
    np.testing.assert_allclose(best.residual_torque_Nm, 0.011 * res, rtol=1e-9)
    assert not best.holdable and best.torque_rank == 3


@given(st.floats(-math.pi, math.pi), st.floats(0.0, D(45)), st.sampled_from([0.0, 0.3]))
@settings(max_examples=40, deadline=None)
def test_pulley_inverse_equals_the_two_row_qp_on_listing_orientations(alpha, theta, tone):
    u = listing_rotvec(alpha, theta)
    exact = pulley_forces(u, solver="exact", tone=tone)
    np.testing.assert_allclose(exact.forces, qp_forces_exact(alpha, theta, tone=tone).forces, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pulley_forces(u, tone=tone).forces, qp_forces(alpha, theta, tone=tone).forces,
                               rtol=0, atol=QP_FORCE_ATOL)
    assert exact.torque_rank == 2 and exact.residual_torque_Nm < TORQUE_RESIDUAL_NM


def test_pulley_inverse_with_bounds_equals_the_two_row_qp():
    alpha, theta = np.radians([0.0, 30.0, 135.0, -60.0]), np.radians([20.0, 10.0, 35.0, 25.0])
    u = listing_rotvec(alpha, theta)
    opts = dict(tone=0.4, fmin=0.1, fmax=1.5)
    for solver in ("exact", "osqp", "quadprog"):
        np.testing.assert_allclose(pulley_forces(u, solver=solver, **opts).forces,
                                   qp_forces_exact(alpha, theta, **opts).forces, rtol=0, atol=QP_FORCE_ATOL)


def _twisted_pulleys(deg: float) -> PlantParams:
    """Mirror pulleys turned about h3: a plant whose recti can hold torsion."""
    c = insertion_points(PlantParams()) * [1, 1, -1] * 2 * 0.011
    a = D(deg)
    Rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    return PlantParams(pulleys=tuple(map(tuple, c @ Rz.T)))


def test_a_torsion_that_the_recti_can_hold_solves_on_the_line():
    import qpsolvers

    params = _twisted_pulleys(10.0)
    u = np.radians([[15.0, -4.0, 2.3], [1.0, -17.0, 5.7], [-10.0, -22.0, 6.7]])
    r = pulley_forces(u, params, solver="exact", tone=0.2)
    assert np.all(r.torque_rank == 3) and r.residual < TORQUE_RESIDUAL_NM
    A, b = pulley_equilibrium(u, params)
    for k in range(len(u)):  # an independent QP on the raw (unrotated) rows
        x = qpsolvers.solve_qp(np.eye(4), np.full(4, -0.2), A=A[k] / 0.011, b=b[k] / 0.011, lb=np.zeros(4),
                               solver="quadprog")
        np.testing.assert_allclose(r.forces[k], x, rtol=0, atol=QP_FORCE_ATOL)
    np.testing.assert_allclose(pulley_forces(u, params, solver="osqp", tone=0.2).forces, r.forces, atol=QP_FORCE_ATOL)


def test_fixed_pulleys_and_the_paper_plant_hold_no_torsion_at_all():
    rng = np.random.default_rng(3)
    u = rng.uniform(-0.5, 0.5, (50, 3))
    best = least_residual_forces(u)
    assert np.all(~best.holdable) and np.all(best.torque_rank == 3)
    with pytest.raises(Exception, match="not holdable: orientation 0"):
        pulley_forces(u, solver="exact")


def test_a_batch_is_the_cases_one_by_one():
    targets = _TARGETS[:4]
    for rule, pulleys, method, solver in (("listing", None, "closed-form", None), ("l2", None, "qp", "exact")):
        batch = fixate(targets, rule=rule, pulleys=pulleys, method=method, solver=solver)
        for k, t in enumerate(targets):
            one = fixate(t, rule=rule, pulleys=pulleys, method=method, solver=solver)
            for eye in ("left", "right"):
                np.testing.assert_allclose(batch.eye(eye).forces[k], one.eye(eye).forces, rtol=0, atol=1e-14)
    grid = fixate(targets.reshape(2, 2, 3), method="qp", solver="exact")
    assert grid.left.forces.shape == (2, 2, 4) and grid.vergence.shape == (2, 2)


def test_each_eye_uses_its_own_plant():
    head = Head(left=PlantParams(), right=PlantParams.text())
    r = fixate([0.05, 0.1, 0.4], head)
    for eye, params in (("left", PlantParams()), ("right", PlantParams.text())):
        o = r.eye(eye).orientation
        np.testing.assert_allclose(r.eye(eye).forces, closed_form_forces(o.alpha, o.theta, params).forces,
                                   rtol=0, atol=1e-15)
    symmetric = fixate([0.05, 0.1, 0.4])
    assert not np.allclose(r.right.forces, symmetric.right.forces)
    np.testing.assert_allclose(r.left.forces, symmetric.left.forces, rtol=0, atol=0)


def test_bounds_that_no_forces_meet_name_the_eye_and_the_bound():
    with pytest.raises(NotHoldable, match=r"the left eye \(target 1\).*upper bound fmax = 0.2 N is binding") as info:
        fixate([[0.0, 0.0, 0.3], [0.2, 0.1, 0.25]], method="qp", solver="exact", fmax=0.2)
    assert info.value.status == "infeasible" and info.value.residual_torque_Nm > 1e-4
    stiff_right = Head(right=PlantParams(Kp=200.0))  # the right orbit three times stiffer: more force
    with pytest.raises(NotHoldable, match="the right eye: no forces.*fmax = 0.2 N is binding") as info:
        fixate([0.0, 0.0, 0.25], stiff_right, method="qp", fmax=0.2)
    assert info.value.eye == "right"


def test_to_dict_has_the_command_line_keys():
    d = fixate([0.0, 0.1, 0.5], rule="l2").to_dict()
    assert {"target_m", "vergence_deg", "version_deg", "cyclovergence_deg", "rule"} <= set(d)
    for eye in ("left", "right"):
        assert {"rotation_vector_deg", "gaze", "alpha_deg", "theta_deg", "torsion_deg", "forces_N",
                "residual_torque_Nm"} <= set(d[eye])
    assert d["rule"] == "l2" and d["pulleys"] == "active" and len(d["version_deg"]) == 2
    np.testing.assert_allclose(d["version_deg"][1], math.degrees(math.atan2(0.1, 0.5)))


@pytest.mark.parametrize("kwargs, match", [
    (dict(target=[0, 0, -1]), "behind the eyes"),
    (dict(target=[0, 0, 0.05]), "nearer than the near point"),
    (dict(target=[1.0, 0, 0.3]), "left eye would have to turn"),
    (dict(target=[0, 0, 1], method="newton"), "unknown method"),
    (dict(target=[0, 0, 1], pulleys="loose"), "unknown pulley setting"),
    (dict(target=[0, 0, 1], rule="l3"), "unknown torsion rule"),
    (dict(target=[0, 0, 1], tone=0.3), "tone apply only to method='qp'"),
    (dict(target=[0, 0, 1], method="qp", tone=1e300), "tone = 1e\\+300 is outside"),
    (dict(target=[0, 0, 1], method="qp", solver="nope"), "unknown or uninstalled QP solver"),
    (dict(target=[0, 0, 1], rule="l2", l2_gain=2.0), "l2_gain = 2 is outside"),
])
def test_bad_input(kwargs, match):
    with pytest.raises((InvalidInput, ImportError), match=match):
        fixate(**kwargs)


def test_along_a_depth_sweep_the_medial_recti_take_over(tmp_path):
    from eyecontrol.plots.binocular_forces import plot_depth_sweep

    d = np.geomspace(10.0, 0.15, 25)
    targets = np.column_stack([np.zeros_like(d), np.zeros_like(d), d])
    closed, least = fixate(targets), fixate(targets, method="qp", solver="exact")
    for eye in ("left", "right"):
        f = closed.eye(eye).forces
        assert np.all(np.diff(f[:, 2]) > 0) and np.all(np.diff(f[:, 0]) < 0)  # nearer: medial up, lateral down
        g = least.eye(eye).forces
        assert np.all(g[:, 0] == 0.0) and np.all(np.diff(g[:, 2]) > 0)
    fig = plot_depth_sweep(closed, path=str(tmp_path / "sweep.png"))
    lines = fig.axes[0].get_lines()
    assert len(lines) == 8 and (tmp_path / "sweep.png").stat().st_size > 1000
    np.testing.assert_array_equal(lines[4].get_ydata(), closed.left.forces[::-1, 2])  # medial, left, by distance
    with pytest.raises(ValueError, match="1-D batch"):
        plot_depth_sweep(fixate([0.0, 0.0, 1.0]))


def test_moved_pulleys_are_solved_through_the_pulley_model():
    back = PlantParams(pulley_shift=(0.0, 0.0, -0.001))  # the right eye's pulleys 1 mm further back
    r = fixate([0.0, 0.0, 0.4], Head(right=back), method="qp", solver="exact")
    u = r.right.orientation.rotation_vector_eye
    np.testing.assert_allclose(r.right.forces, pulley_forces(u, back, solver="exact").forces, atol=1e-15)
    assert r.right.residual_torque_Nm < TORQUE_RESIDUAL_NM
    assert not np.allclose(r.right.forces, r.left.forces, atol=1e-6)  # the shift does change the forces
    # 1 mm up: the torque directions leave the half-angle plane, and the recti cannot hold a Listing orientation
    with pytest.raises(NotHoldable, match="the right eye: not holdable") as info:
        fixate([0.0, 0.0, 0.4], Head(right=PlantParams(pulley_shift=(0.0, 0.001, 0.0))), method="qp")
    assert "active pulleys" not in str(info.value)
    with pytest.raises(InvalidInput, match="closed form .* assumes mirror pulleys, and the right eye's are moved"):
        fixate([0.0, 0.0, 0.4], Head(right=back))


def test_the_depth_sweep_plot_draws_every_muscle_of_a_six_muscle_plant(tmp_path):
    from eyecontrol.plots.binocular_forces import plot_depth_sweep

    d = np.geomspace(2.0, 0.2, 6)
    targets = np.column_stack([np.zeros_like(d), np.zeros_like(d), d])
    sweep = fixate(targets, Head.symmetric(preset("upat")), method="qp", solver="exact")
    fig = plot_depth_sweep(sweep)
    lines = fig.axes[0].get_lines()
    assert len(lines) == 12
    assert lines[10].get_label() == "inferior_oblique (left)"
    np.testing.assert_array_equal(lines[10].get_ydata(), sweep.left.forces[::-1, 5])
