"""The planner's KKT solve (:mod:`eyecontrol.saccade.kkt`): LDL^T with refinement, SuperLU when it must."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol.errors import InvalidInput
from eyecontrol.saccade import kkt
from eyecontrol.saccade.kkt import SOLVE_TOL, KKTSystem


def _system(seed: int, nw: int = 12, ng: int = 5, density: float = 0.3):
    """A KKT system with an indefinite Hessian (upper triangle) and a full-row-rank Jacobian."""
    rng = np.random.default_rng(seed)
    H = sp.random(nw, nw, density=density, random_state=rng)
    H = sp.triu(H + H.T + sp.diags(rng.uniform(-1.0, 2.0, nw))).tocoo()
    J = sp.random(ng, nw, density=density, random_state=rng).tolil()
    J[np.arange(ng), rng.choice(nw, ng, replace=False)] = 1.0  # full row rank
    J = J.tocoo()
    return (H.row, H.col, H.data), (J.row, J.col, J.data), rng


def _dense(nw, ng, H, J, diag, replaced):
    (hr, hc, hv), (jr, jc, jv) = H, J
    A = np.zeros((nw + ng, nw + ng))
    np.add.at(A, (hr, hc), hv)
    A = A + np.triu(A, 1).T
    A[nw + jr, jc] += jv
    A[jc, nw + jr] += jv
    A[np.diag_indices_from(A)] += diag
    A[replaced, :] = 0.0
    A[:, replaced] = 0.0
    A[replaced, replaced] = 1.0
    return A


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), frac=st.floats(0.0, 0.5))
def test_solves_the_replaced_system(seed, frac):
    """Any such system, some rows and columns replaced by identities: the solution meets SOLVE_TOL against the
    dense matrix, and a replaced unknown equals its right-hand side."""
    nw, ng = 12, 5
    H, J, rng = _system(seed, nw, ng)
    system = KKTSystem(nw, ng, H[:2], J[:2])
    replaced = rng.random(nw + ng) < frac
    diag = np.r_[np.zeros(nw), np.full(ng, -1e-10)]
    b = rng.standard_normal(nw + ng)
    A = _dense(nw, ng, H, J, diag, replaced)
    if np.linalg.cond(A) > 1e10:  # a singular draw: nothing to hold the solve to
        return
    x, how = system.solve(H[2], J[2], diag, replaced, b)
    residual = np.linalg.norm(A @ x - b)
    if how == "ldl":  # held to SOLVE_TOL by its own refinement
        assert residual <= SOLVE_TOL * np.linalg.norm(b)
    else:  # SuperLU: backward stable, to round-off
        assert how == "superlu" and residual <= 1e-13 * np.linalg.norm(A, 2) * np.linalg.norm(x)
    np.testing.assert_array_equal(x[replaced], b[replaced])
    np.testing.assert_allclose(system.matrix().toarray(), A, rtol=0, atol=1e-15)


def test_falls_back_to_superlu_when_ldl_misses_the_tolerance(monkeypatch):
    """A free variable without curvature: the factors' diagonal shift leaves a 1e-10 error, which no refinement
    removes when none is allowed; SuperLU answers, exactly."""
    monkeypatch.setattr(kkt, "REFINEMENTS", 0)
    system = KKTSystem(1, 1, (np.array([0]), np.array([0])), (np.array([0]), np.array([0])))
    b = np.array([1.0, 2.0])
    x, how = system.solve(np.array([0.0]), np.array([1.0]), np.zeros(2), np.zeros(2, bool), b)
    assert how == "superlu"
    np.testing.assert_allclose(x, [2.0, 1.0], rtol=1e-15)


def test_refinement_recovers_the_shifted_factors():
    x, how = KKTSystem(1, 1, (np.array([0]), np.array([0])), (np.array([0]), np.array([0]))).solve(
        np.array([0.0]), np.array([1.0]), np.zeros(2), np.zeros(2, bool), np.array([1.0, 2.0]))
    assert how == "ldl"
    np.testing.assert_allclose(x, [2.0, 1.0], rtol=1e-12)


def test_a_zero_pivot_goes_to_superlu(monkeypatch):
    class Broken:
        def __init__(self, *args, **kwargs):
            raise RuntimeError("zero pivot")

    monkeypatch.setattr(kkt.qdldl, "Solver", Broken)
    H, J, rng = _system(3)
    system = KKTSystem(12, 5, H[:2], J[:2])
    b = rng.standard_normal(17)
    x, how = system.solve(H[2], J[2], np.zeros(17), np.zeros(17, bool), b)
    assert how == "superlu"
    assert np.linalg.norm(system.matrix() @ x - b) <= 1e-10 * np.linalg.norm(b)


def test_singular_matrix_raises():
    system = KKTSystem(1, 1, (np.array([0]), np.array([0])), (np.array([0]), np.array([0])))
    with pytest.raises(RuntimeError):
        system.solve(np.array([0.0]), np.array([0.0]), np.zeros(2), np.zeros(2, bool), np.array([1.0, 1.0]))


def test_rejects_a_lower_triangle():
    with pytest.raises(InvalidInput, match="upper triangle"):
        KKTSystem(2, 0, (np.array([1]), np.array([0])), (np.array([], int), np.array([], int)))
