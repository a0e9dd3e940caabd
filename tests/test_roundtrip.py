"""Inverse then direct: the forces of Section 4.2 hold the orientation they were computed for.

Closed-form forces (with co-contraction) and minimum-effort QP forces (with
silent antagonists at ``tone = 0``), at random Listing orientations up to
45 degrees, come back through every direct method within ROUND_TRIP_DEG.
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol.direct import direct_newton, direct_recursive
from eyecontrol.geometry import listing_rotvec
from eyecontrol.inverse import closed_form_forces, qp_forces, qp_forces_exact
from tolerances import NEWTON_MAX_STEPS, PULLEY_TORSION_DEG, ROUND_TRIP_DEG

alphas = st.floats(-math.pi, math.pi)
thetas = st.floats(0.0, math.radians(45.0))
INVERSE = {
    "closed_form": lambda a, t: closed_form_forces(a, t).forces,
    "qp_osqp": lambda a, t: qp_forces(a, t, solver="osqp").forces,
    "qp_exact": lambda a, t: qp_forces_exact(a, t).forces,
    "qp_exact_tone": lambda a, t: qp_forces_exact(a, t, tone=0.3).forces,
}
DIRECT = {
    "recursive": lambda f: direct_recursive(f),
    "newton_listing": lambda f: direct_newton(f, model="listing"),
    "newton_pulley": lambda f: direct_newton(f, model="pulley"),
}


def _assert_same_orientation(result, alpha, theta):
    np.testing.assert_allclose(np.degrees(result.rotation_vector), np.degrees(listing_rotvec(alpha, theta)),
                               atol=ROUND_TRIP_DEG)


@settings(max_examples=40, deadline=None)
@given(alphas, thetas, st.sampled_from(sorted(INVERSE)))
def test_round_trip_every_direct_method(alpha, theta, inverse):
    forces = INVERSE[inverse](alpha, theta)
    for name, solve in DIRECT.items():
        r = solve(forces)
        assert r.converged, name
        _assert_same_orientation(r, alpha, theta)
        if name.startswith("newton"):
            assert r.iterations <= NEWTON_MAX_STEPS, (name, r.iterations)
    assert abs(math.degrees(r.torsion)) < PULLEY_TORSION_DEG


def test_round_trip_batches():
    rng = np.random.default_rng(11)
    alpha = rng.uniform(-math.pi, math.pi, 300)
    theta = np.radians(rng.uniform(0.0, 45.0, 300))
    for forces in (closed_form_forces(alpha, theta).forces, qp_forces_exact(alpha, theta).forces):
        for solve in DIRECT.values():
            _assert_same_orientation(solve(forces), alpha, theta)


def test_minimum_effort_forces_have_silent_muscles():
    # the hard case: zero forces in the set, started from primary position
    alpha, theta = math.radians(30.0), math.radians(40.0)
    forces = qp_forces_exact(alpha, theta).forces
    assert np.sum(forces == 0.0) >= 1
    for model in ("listing", "pulley"):
        r = direct_newton(forces, model=model)
        assert r.iterations <= NEWTON_MAX_STEPS
        _assert_same_orientation(r, alpha, theta)
