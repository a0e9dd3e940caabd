"""The saccade OCP's time meshes (eyecontrol.saccade.mesh): their fractions, and what uses them."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol import InvalidInput
from eyecontrol.saccade import solve_saccade
from eyecontrol.saccade.mesh import (LANDING_SHARE, LANDING_SPAN, MESHES, interval_fractions, node_fractions,
                                     step_fractions)
from eyecontrol.saccade.ocp import MAX_STEP_S, build_problem, default_substeps
from eyecontrol.saccade.variance import endpoint_variance
from tolerances import MESH_NODE_RTOL, MESH_SUM_ATOL

INTERVALS = st.integers(min_value=5, max_value=1000)


@settings(max_examples=60, deadline=None)
@given(K=INTERVALS, M=st.integers(min_value=1, max_value=4), mesh=st.sampled_from(MESHES))
def test_fractions_are_positive_and_sum_to_one(K, M, mesh):
    f = step_fractions(mesh, K, M)
    assert f.shape == (K * M,) and np.all(f > 0)
    np.testing.assert_allclose(f.sum(), 1.0, rtol=0, atol=MESH_SUM_ATOL)
    t = node_fractions(mesh, K, M)
    assert t[0] == 0.0 and t[-1] == 1.0 and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(np.diff(t), f, rtol=MESH_NODE_RTOL, atol=MESH_SUM_ATOL)


@settings(max_examples=60, deadline=None)
@given(K=INTERVALS)
def test_the_landing_gets_its_share_of_the_intervals(K):
    f = interval_fractions("landing", K)
    n_end = int(np.sum(np.isclose(f, f[-1])))
    assert abs(n_end - LANDING_SHARE * K) <= 0.5 + 1e-9 or n_end == 1
    np.testing.assert_allclose(f[-n_end:].sum(), LANDING_SPAN, rtol=0, atol=MESH_SUM_ATOL)
    assert f[-1] < f[0]  # finer at the end


@settings(max_examples=60, deadline=None)
@given(K=INTERVALS, T=st.floats(min_value=0.005, max_value=0.3), mesh=st.sampled_from(MESHES),
       integrator=st.sampled_from(list(MAX_STEP_S)))
def test_default_substeps_keep_every_step_within_its_limit(K, T, mesh, integrator):
    M = default_substeps(K, T, integrator, mesh)
    assert T * np.max(step_fractions(mesh, K, M)) <= MAX_STEP_S[integrator] * (1 + MESH_NODE_RTOL)
    if M > 1:  # and no more than needed
        assert T * np.max(step_fractions(mesh, K, M - 1)) > MAX_STEP_S[integrator]


def test_an_unknown_mesh_is_refused():
    with pytest.raises(InvalidInput, match="unknown mesh 'graded'"):
        interval_fractions("graded", 10)


def test_a_variance_saccade_lies_on_the_landing_mesh_and_its_variance_needs_the_mesh():
    r = solve_saccade(math.radians(10), math.radians(90), intervals=20, cost="min-variance")
    problem = build_problem(intervals=r.intervals, substeps=r.substeps, mode=r.mode, cost="min-variance")
    assert r.mesh == problem.mesh == "landing" and r.summary()["mesh"] == "landing"
    np.testing.assert_array_equal(r.t, r.duration_s * node_fractions("landing", 20, r.substeps))
    X, U, T = problem.unpack(r.w)
    V, _ = endpoint_variance(problem.plant, X, U, T, r.substeps, 0.01, 0.01, fractions=problem.step_fractions)
    assert V == pytest.approx(r.variance, rel=1e-12)  # the result's variance is the one on its own mesh
    with pytest.raises(InvalidInput, match="positive step fractions of the duration that sum to 1"):
        endpoint_variance(problem.plant, X, U, T, r.substeps, 0.01, 0.01, fractions=np.ones(problem.n_steps))
