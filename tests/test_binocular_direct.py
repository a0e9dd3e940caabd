"""The binocular direct problem: eight forces to two equilibria, a fixation point and the alignment.

The round trip is the acceptance: fixate a target, compute each eye's forces, solve the direct
problem, and get the target and both orientations back.
"""

import math
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import eyecontrol.binocular.direct as binocular_direct
from eyecontrol import Infeasible, InvalidInput, NotConverged
from eyecontrol.binocular import (
    Head,
    direct_binocular,
    fixate,
    fixation_orientations,
    horizontal_vergence,
    primary_turn,
    target_from_version,
    to_head_frame,
)
from eyecontrol.direct import direct_newton
from eyecontrol.geometry import matrix_to_rotvec, pulley_points, rotvec_to_matrix
from eyecontrol.inverse import closed_form_forces
from tolerances import (
    BINOCULAR_JOINT_RAD,
    BINOCULAR_MIRROR,
    BINOCULAR_OSQP_DEG,
    BINOCULAR_POINT_M,
    BINOCULAR_TIGHT_TOL,
    BINOCULAR_VERTICAL_RAD,
    ROUND_TRIP_DEG,
)

H = Head()
EYES = ("left", "right")
METHODS = {"closed-form": {}, "exact": {"method": "qp", "solver": "exact"},
           "osqp": {"method": "qp", "solver": "osqp"}}
ORIENTATION_DEG = {"closed-form": ROUND_TRIP_DEG, "exact": ROUND_TRIP_DEG, "osqp": BINOCULAR_OSQP_DEG}
RULES = {"listing": "fixed", "l2": "active"}  # L1 on fixed pulleys, L2 on active pulleys


def fixation_forces(head, target, rule, method):
    """Fixate ``target``: both eyes' orientations and the forces that hold them."""
    r = fixate(target, head, rule=rule, **METHODS[method])
    return r.orientation, {eye: r.eye(eye).forces for eye in EYES}


# targets 0.15 m to 10 m from the head origin, up to 30 deg from straight ahead, in every direction
targets = st.builds(
    lambda ecc, phi, log_d: 10.0**log_d * np.array([math.sin(ecc) * math.cos(phi), math.sin(ecc) * math.sin(phi),
                                                     math.cos(ecc)]),
    st.floats(0.0, math.radians(30.0)), st.floats(-math.pi, math.pi), st.floats(math.log10(0.15), 1.0))


@settings(max_examples=60, deadline=None)
@given(targets, st.sampled_from(sorted(METHODS)), st.sampled_from(sorted(RULES)))
def test_round_trip_returns_the_target_and_both_orientations(target, method, rule):
    b, f = fixation_forces(H, target, rule, method)
    r = direct_binocular(f["left"], f["right"], H, pulleys=RULES[rule])
    assert r.converged and r.status == "converged" and r.fixation_status == "finite"
    np.testing.assert_allclose(r.fixation_point, target, rtol=0, atol=BINOCULAR_POINT_M)
    for eye in EYES:
        got, want = r.eye(eye).orientation, b.eye(eye)
        np.testing.assert_allclose(np.degrees(got.rotation_vector), np.degrees(want.rotation_vector), rtol=0,
                                   atol=ORIENTATION_DEG[method])
        np.testing.assert_allclose(got.gaze, want.gaze, rtol=0, atol=math.radians(ORIENTATION_DEG[method]))
        np.testing.assert_allclose(np.degrees(got.torsion), np.degrees(want.torsion), rtol=0,
                                   atol=ORIENTATION_DEG[method])
    np.testing.assert_allclose(np.degrees(r.vergence), np.degrees(b.vergence), rtol=0,
                               atol=2 * ORIENTATION_DEG[method])
    np.testing.assert_allclose(r.misalignment, r.vergence, rtol=0, atol=BINOCULAR_VERTICAL_RAD)
    np.testing.assert_allclose(r.version, b.version, rtol=0, atol=1e-9)
    assert abs(r.vertical_misalignment) <= BINOCULAR_VERTICAL_RAD
    if rule == "l2":
        np.testing.assert_allclose(r.primary_turn, 0.23 * b.vergence, rtol=0, atol=1e-9)


@pytest.mark.parametrize("rule", sorted(RULES))
@pytest.mark.parametrize("distance", [0.15, 0.25, 1.0, 10.0])
def test_midline_targets_have_zero_vertical_misalignment(rule, distance):
    target = target_from_version(0.0, math.radians(-20.0), distance)
    _, f = fixation_forces(H, target, rule, "closed-form")
    r = direct_binocular(f["left"], f["right"], H, pulleys=RULES[rule])
    if rule == "listing":  # two bit-identical single-eye solves, mirrored
        assert r.vertical_misalignment == 0.0
    else:  # one joint solve, whose round-off need not be symmetric
        assert abs(r.vertical_misalignment) <= BINOCULAR_VERTICAL_RAD
    np.testing.assert_allclose(r.fixation_point, target, rtol=0, atol=BINOCULAR_POINT_M)


def _decoupled(forces, gain):
    """The active-pulley answer from single-eye solves and a scalar root in psi (Brent, not Newton)."""
    turned = {eye: direct_newton(forces[eye], H.params(eye), model="pulley", tol=BINOCULAR_TIGHT_TOL).rotation_vector
              for eye in EYES}

    def eye_frame(eye, psi):
        return matrix_to_rotvec(primary_turn(psi) @ rotvec_to_matrix(turned[eye]))

    def excess(psi):
        gl, gr = (to_head_frame(eye, rotvec_to_matrix(eye_frame(eye, psi))[:, 2]) for eye in EYES)
        return psi - gain * horizontal_vergence(gl, gr)

    psi = brentq(excess, -0.5, 0.5, xtol=1e-16, rtol=4 * np.finfo(float).eps)
    return psi, {eye: eye_frame(eye, psi) for eye in EYES}


@settings(max_examples=30, deadline=None)
@given(targets, st.floats(0.0, 1.0), st.floats(0.0, 0.02))
def test_joint_solution_is_the_decoupled_fixed_point(target, gain, lift):
    _, f = fixation_forces(H, target, "l2", "closed-form")
    f["left"] = f["left"] + [0.0, lift, 0.0, 0.0]  # and off the fixation: a vertically misaligned pair
    r = direct_binocular(f["left"], f["right"], H, pulleys="active", l2_gain=gain, tol=BINOCULAR_TIGHT_TOL)
    psi, u = _decoupled(f, gain)
    np.testing.assert_allclose(r.primary_turn, psi, rtol=0, atol=BINOCULAR_JOINT_RAD)
    for eye in EYES:
        np.testing.assert_allclose(r.eye(eye).orientation.rotation_vector_eye, u[eye], rtol=0,
                                   atol=BINOCULAR_JOINT_RAD)
    np.testing.assert_allclose(r.primary_turn, gain * r.vergence, rtol=0, atol=BINOCULAR_JOINT_RAD)


def test_active_pulleys_couple_the_eyes_and_a_given_vergence_decouples_them():
    _, f = fixation_forces(H, [0.02, 0.05, 0.3], "l2", "closed-form")
    other = f["right"] + [0.05, 0.0, 0.0, 0.0]  # the right eye turns: the vergence changes
    joint = [direct_binocular(f["left"], fr, H, pulleys="active", tol=BINOCULAR_TIGHT_TOL)
             for fr in (f["right"], other)]
    assert abs(joint[0].vergence - joint[1].vergence) > 1e-2
    # the pulleys follow the vergence, so the left eye moves although its forces did not change
    assert np.max(np.abs(joint[0].left.rotation_vector - joint[1].left.rotation_vector)) > 1e-3
    fixed = [direct_binocular(f["left"], fr, H, pulleys="active", vergence=0.2) for fr in (f["right"], other)]
    np.testing.assert_array_equal(fixed[0].left.rotation_vector, fixed[1].left.rotation_vector)
    # a given vergence turns each eye's single-eye solution by Q(gain * vergence)
    alone = direct_newton(f["left"], H.left, model="pulley").rotation_vector
    np.testing.assert_allclose(fixed[0].left.orientation.rotation_vector_eye,
                               matrix_to_rotvec(primary_turn(0.23 * 0.2) @ rotvec_to_matrix(alone)),
                               rtol=0, atol=BINOCULAR_JOINT_RAD)
    np.testing.assert_allclose(fixed[0].primary_turn, 0.23 * 0.2)
    # the pulleys set for the joint solution's own vergence give the joint solution
    again = direct_binocular(f["left"], f["right"], H, pulleys="active", vergence=float(joint[0].vergence),
                             tol=BINOCULAR_TIGHT_TOL)
    for eye in EYES:
        np.testing.assert_allclose(again.eye(eye).rotation_vector, joint[0].eye(eye).rotation_vector, rtol=0,
                                   atol=BINOCULAR_JOINT_RAD)
    # fixed pulleys: the eyes are two single-eye problems in their model frames
    r = direct_binocular(f["left"], f["right"], H)
    np.testing.assert_array_equal(r.left.orientation.rotation_vector_eye, alone)
    assert r.primary_turn == 0.0 and r.l2_gain == 0.0


@settings(max_examples=30, deadline=None)
@given(targets, st.floats(0.0, 0.02), st.sampled_from(["fixed", "active"]))
def test_swapping_the_eyes_forces_mirrors_the_result(target, lift, pulleys):
    _, f = fixation_forces(H, target, "l2" if pulleys == "active" else "listing", "exact")
    fl = f["left"] + [0.0, lift, 0.0, 0.0]
    a = direct_binocular(fl, f["right"], H, pulleys=pulleys)
    b = direct_binocular(f["right"], fl, H, pulleys=pulleys)
    atol = BINOCULAR_MIRROR * (1 + float(np.nan_to_num(a.fixation_distance, posinf=0.0)))
    assert a.fixation_status == b.fixation_status
    np.testing.assert_allclose(b.fixation_point, a.fixation_point * [-1, 1, 1], rtol=0, atol=atol)
    for x, y in ((a.left, b.right), (a.right, b.left)):
        np.testing.assert_allclose(y.rotation_vector, x.rotation_vector * [1, -1, -1], rtol=0, atol=BINOCULAR_MIRROR)
        np.testing.assert_allclose(y.gaze, x.gaze * [-1, 1, 1], rtol=0, atol=BINOCULAR_MIRROR)
        np.testing.assert_allclose(y.torsion, x.torsion, rtol=0, atol=BINOCULAR_MIRROR)
    np.testing.assert_allclose(b.vertical_misalignment, -a.vertical_misalignment, rtol=0, atol=BINOCULAR_MIRROR)
    np.testing.assert_allclose([b.vergence, b.misalignment], [a.vergence, a.misalignment], rtol=0,
                               atol=BINOCULAR_MIRROR)
    np.testing.assert_allclose(b.version, a.version * [-1, 1], rtol=0, atol=BINOCULAR_MIRROR)


@pytest.mark.parametrize("pulleys", ["fixed", "active"])
@pytest.mark.parametrize("eye, muscle, sign", [("left", 1, 1.0), ("left", 3, -1.0), ("right", 1, -1.0),
                                               ("right", 3, 1.0)])
def test_vertical_misalignment_is_positive_when_the_left_eye_looks_higher(pulleys, eye, muscle, sign):
    target = target_from_version(math.radians(10.0), math.radians(5.0), 0.4)
    _, f = fixation_forces(H, target, "l2" if pulleys == "active" else "listing", "closed-form")
    f[eye] = f[eye] + 0.01 * np.eye(4)[muscle]  # more superior (1) or inferior (3) rectus force
    r = direct_binocular(f["left"], f["right"], H, pulleys=pulleys)
    assert sign * r.vertical_misalignment > math.radians(0.5)
    assert r.fixation_gap > 1e-4 and r.fixation_status == "finite"
    # the lines miss each other: the full angle between them exceeds its horizontal part
    assert r.misalignment > abs(r.vergence)


def test_parallel_and_divergent_lines_have_no_fixation_point():
    primary = closed_form_forces(0.0, 0.0).forces
    r = direct_binocular(primary, primary)
    assert r.fixation_status == "parallel" and np.all(np.isnan(r.fixation_point))
    assert r.fixation_distance == math.inf and np.isnan(r.fixation_gap)
    np.testing.assert_array_equal(r.version, [0.0, 0.0])
    assert r.vergence == 0.0 and r.vertical_misalignment == 0.0
    # each eye turned 2 deg temporally (alpha = +90 deg for the model's left eye): the lines diverge
    out = closed_form_forces(math.pi / 2, math.radians(2.0)).forces
    r = direct_binocular(out, out, pulleys="active")
    assert r.fixation_status == "divergent" and np.all(np.isnan(r.fixation_point))
    np.testing.assert_allclose(math.degrees(r.vergence), -4.0 / (1 + 2 * 0.23), rtol=1e-2)
    assert r.primary_turn < 0  # a divergence turns the active pulleys nasally
    d = r.to_dict()
    assert d["fixation_point"] == [None, None, None] and d["fixation_status"] == "divergent"


def test_a_batch_equals_its_cases_one_by_one():
    rng = np.random.default_rng(3)
    pts = [target_from_version(*rng.uniform(-0.4, 0.4, 2), rng.uniform(0.2, 3.0)) for _ in range(5)]
    f = [fixation_forces(H, t, "l2", "exact")[1] for t in pts]
    fl, fr = np.stack([x["left"] for x in f]), np.stack([x["right"] for x in f])
    fl[2, 1] += 0.01
    for pulleys in ("fixed", "active"):
        batch = direct_binocular(fl, fr, H, pulleys=pulleys)
        assert batch.fixation_point.shape == (5, 3) and batch.vergence.shape == (5,)
        for i in range(5):
            one = direct_binocular(fl[i], fr[i], H, pulleys=pulleys)
            for eye in EYES:
                np.testing.assert_allclose(batch.eye(eye).rotation_vector[i], one.eye(eye).rotation_vector,
                                           rtol=0, atol=BINOCULAR_MIRROR)
            np.testing.assert_allclose(batch.vertical_misalignment[i], one.vertical_misalignment, rtol=0,
                                       atol=BINOCULAR_MIRROR)


def test_each_eye_keeps_its_own_parameters():
    lifted = pulley_points(H.left) + [[0.0, 0.0005, 0.0], [0.0] * 3, [0.0] * 3, [0.0] * 3]
    weak = H.left.replace(pulleys=tuple(map(tuple, lifted)))  # the left lateral pulley 0.5 mm up
    head = Head(left=weak, right=H.right)
    _, f = fixation_forces(H, [0.0, 0.0, 0.5], "listing", "closed-form")
    r = direct_binocular(f["left"], f["right"], head)
    np.testing.assert_array_equal(r.right.orientation.rotation_vector_eye,
                                  direct_newton(f["right"], H.right, model="pulley").rotation_vector)
    np.testing.assert_array_equal(r.left.orientation.rotation_vector_eye,
                                  direct_newton(f["left"], weak, model="pulley").rotation_vector)
    assert abs(r.vertical_misalignment) > 1e-6  # the shifted lateral pulley lifts the left eye's gaze


@pytest.mark.parametrize("kwargs, error, match", [
    ({"forces_right": [3.0, 0.0, 0.0, 0.0]}, Infeasible, "the right eye: .*outside the supported range"),
    ({"forces_left": [3.0, 0.0, 0.0, 0.0], "pulleys": "active"}, Infeasible, "the left eye: .*supported range"),
    ({"max_iter": 1}, NotConverged, "the left eye: .*did not converge"),
    ({"max_iter": 1, "pulleys": "active"}, NotConverged, "the left eye: .*did not converge"),
    ({"forces_left": [1.0, 1.0, 1.0]}, InvalidInput, "forces_left: .*shape"),
    ({"forces_right": [1.0, -1.0, 1.0, 1.0]}, InvalidInput, "forces_right: .*non-negative"),
    ({"forces_right": [1.0, math.nan, 1.0, 1.0]}, InvalidInput, "forces_right: .*finite"),
    ({"forces_left": [1.0, 1.0, 1.0, 1e3]}, InvalidInput, "forces_left: forces must be at most 100 N at index 3"),
    ({"forces_left": np.ones((2, 4)), "forces_right": np.ones((3, 4))}, InvalidInput, "broadcast"),
    ({"pulleys": "sliding"}, InvalidInput, "unknown pulleys 'sliding'"),
    ({"vergence": 0.1}, InvalidInput, "fixed pulleys do not turn"),
    ({"vergence": 2.0, "pulleys": "active"}, InvalidInput, "vergence .* outside the supported range"),
    ({"vergence": "wide", "pulleys": "active"}, InvalidInput, "vergence must be a number"),
    ({"l2_gain": 1.5, "pulleys": "active"}, InvalidInput, "l2_gain = 1.5 is outside"),
    ({"tol": 0.0}, InvalidInput, "tol = 0 is outside"),
    ({"max_iter": 2.5}, InvalidInput, "max_iter must be an integer"),
    ({"theta_max": 3.0}, InvalidInput, "theta_max .* outside"),
    ({"head": "paper"}, InvalidInput, "head must be a Head"),
])
def test_bad_input_and_failures_name_the_eye(kwargs, error, match):
    _, f = fixation_forces(H, [0.05, 0.1, 0.3], "l2", "closed-form")
    args = {"forces_left": f["left"], "forces_right": f["right"], **kwargs}
    with pytest.raises(error, match=match) as info:
        direct_binocular(args.pop("forces_left"), args.pop("forces_right"), **args)
    if error is not InvalidInput:
        assert info.value.eye in EYES and info.value.result is not None


def test_result_fields_and_to_dict():
    _, f = fixation_forces(H, [0.05, 0.1, 0.3], "l2", "exact")
    r = direct_binocular(f["left"], f["right"], H, pulleys="active", tol=BINOCULAR_TIGHT_TOL)
    assert r.solver.startswith("casadi newton") and isinstance(r.iterations, int) and 1 <= r.iterations <= 8
    assert 0.0 <= r.residual < 1e-15 and r.build_time_s >= 0.0 and r.solve_time_s > 0.0
    for eye in EYES:
        e = r.eye(eye)
        assert e.direct.model == "pulley" and e.direct.converged
        # the single-eye result lives in the turned frame: Q^T R
        np.testing.assert_allclose(e.direct.rotation_vector,
                                   matrix_to_rotvec(primary_turn(-r.primary_turn)
                                                    @ rotvec_to_matrix(e.orientation.rotation_vector_eye)),
                                   rtol=0, atol=BINOCULAR_JOINT_RAD)
    d = r.to_dict()
    for key in ("fixation_point", "vertical_misalignment", "misalignment", "vergence", "version", "left", "right",
                "status", "converged", "iterations", "residual", "check_difference"):
        assert key in d
    assert set(d["left"]) == {"eye", "forces", "orientation", "direct"}
    np.testing.assert_allclose(d["fixation_point"], [0.05, 0.1, 0.3], atol=BINOCULAR_POINT_M)
    with pytest.raises(InvalidInput, match="eye must be"):
        r.eye("cyclops")


def test_the_independent_checks_are_enforced():
    """A joint answer that the decoupled fixed point or its own residual does not confirm is not returned."""
    _, f = fixation_forces(H, [0.05, 0.1, 0.3], "l2", "closed-form")
    joint = binocular_direct._solve_joint

    def off_by(delta):
        def solve(*args, **kwargs):
            u, psi, res, iterations, build = joint(*args, **kwargs)
            return {eye: v + delta for eye, v in u.items()}, psi + delta, res, iterations, build
        return solve

    with mock.patch.object(binocular_direct, "_solve_joint", off_by(1e-7)):
        with pytest.raises(NotConverged, match="the left eye: the equilibrium residual .* above tol") as info:
            direct_binocular(f["left"], f["right"], H, pulleys="active")
    assert info.value.result.converged is False and info.value.result.status == "not_converged"
    with mock.patch.object(binocular_direct, "_solve_joint", off_by(math.nan)):
        with pytest.raises(NotConverged, match="the left eye: the joint solve did not converge"):
            direct_binocular(f["left"], f["right"], H, pulleys="active")
    real = binocular_direct._decoupled_turn
    with mock.patch.object(binocular_direct, "_decoupled_turn", lambda u, g: (real(u, g)[0] + 1e-8, real(u, g)[1])):
        with pytest.raises(NotConverged, match="both eyes: the joint solution differs from the decoupled") as info:
            direct_binocular(f["left"], f["right"], H, pulleys="active")
    assert info.value.eye == "both" and info.value.status == "check_failed"
