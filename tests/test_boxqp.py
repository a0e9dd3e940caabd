"""The exact batched box QP of eyecontrol.inverse.boxqp against qpsolvers, its KKT invariants and its edges."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eyecontrol.errors import InvalidInput
from eyecontrol.inverse import boxqp
from eyecontrol.inverse.boxqp import BoxQPResult, solve_box_qp_n

qpsolvers = pytest.importorskip("qpsolvers")

# Tolerances, each with its reason.
# The reference: quadprog (Goldfarb-Idnani, an exact dual active-set method) solves to round-off; its
# forces and ours, O(0.1..1) N, agree to a few ulps of the m x m solves.  Clarabel and OSQP are
# interior-point / ADMM solvers that stop at their own tolerances: far looser.
EXACT_REF_ATOL = 1e-10  # [N] against quadprog
ITERATIVE_REF_ATOL = 1e-6  # [N] against clarabel / proxqp / osqp at tightened tolerances
# A f = b, row k: relative to |b_k| + |A_k|_1 * fscale, the size of the terms, with fscale the largest force,
# tone or finite bound (the solver's own EQ_RTOL is 1e-12); 1e-11 leaves a decade for the test's arithmetic.
EQ_RTOL = 1e-11
BOUND_ATOL = 0.0  # the returned forces are clipped into the box: bounds hold exactly
# The objective is compared with a feasible point's.  Both meet A f = b only to round-off, and where the
# rows leave (nearly) a single point, e.g. m = N, the two differ by cond(A) times that: 1e-9 relative
# covers the conditioning of the random draws.
OBJ_RTOL = 1e-9
KKT_TOL = boxqp.KKT_RTOL  # the solver's scaled KKT violation, reported per case

RNG = np.random.default_rng(20240611)


def _reference_solver() -> str:
    for name in ("quadprog", "clarabel", "proxqp", "osqp"):
        if name in qpsolvers.available_solvers:
            return name
    pytest.skip("no qpsolvers backend installed")


REF = _reference_solver()
REF_ATOL = EXACT_REF_ATOL if REF == "quadprog" else ITERATIVE_REF_ATOL


def reference(A, b, t, lo, hi):
    """One case through qpsolvers; the bounds as inequalities (quadprog takes no infinite bounds)."""
    N = A.shape[1]
    G, h = [], []
    for i in range(N):
        if math.isfinite(lo[i]):
            G.append(-np.eye(N)[i]); h.append(-lo[i])
        if math.isfinite(hi[i]):
            G.append(np.eye(N)[i]); h.append(hi[i])
    G = np.array(G) if G else None
    h = np.array(h) if h else None
    opts = {} if REF == "quadprog" else {"eps_abs": 1e-12, "eps_rel": 1e-12} if REF in ("osqp", "proxqp") else \
        {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return qpsolvers.solve_qp(np.eye(N), -np.asarray(t, float), G, h, A, b, solver=REF, **opts)


def torque_problems(B, m, N, rng, *, tone=0.0, upper=np.inf):
    """Random problems like the use case: unit directions times a 0.012 m radius, b from a feasible f0."""
    D = rng.normal(size=(B, m, N))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    A = 0.012 * D
    top = 0.3 if math.isinf(upper) else upper
    f0 = rng.uniform(0.0, top, size=(B, N))
    b = np.einsum("bmn,bn->bm", A, f0)
    return A, b, f0


def row_scale(A, b, f, *others):
    """|b_k| + |A_k|_1 * fscale per case and row, fscale the largest of |f| and the finite |others|."""
    fscale = np.abs(f).max(-1)
    for x in others:
        x = np.broadcast_to(np.abs(np.asarray(x, dtype=float)), f.shape)
        fscale = np.maximum(fscale, np.where(np.isfinite(x), x, 0.0).max(-1))
    return np.abs(b) + np.abs(A).sum(-1) * fscale[:, None]


def objective(f, t):
    return 0.5 * np.sum((f - t) ** 2, -1)


def assert_feasible_answer(r, A, b, lo, hi):
    assert r.feasible.all()
    f = r.f
    assert np.all(f >= np.broadcast_to(lo, f.shape) - BOUND_ATOL)
    assert np.all(f <= np.broadcast_to(hi, f.shape) + BOUND_ATOL)
    res = np.einsum("bmn,bn->bm", A, f) - b
    scale = row_scale(A, b, f, lo, hi)
    assert np.all(np.abs(res) <= EQ_RTOL * scale)
    # the reported |A f - b| is this residual, up to the order of summation
    np.testing.assert_allclose(r.residual, np.linalg.norm(res, axis=-1), rtol=0, atol=EQ_RTOL * scale.max())
    assert np.all(r.kkt <= KKT_TOL)


# --------------------------------------------------------------------------------- against qpsolvers

@pytest.mark.parametrize("N", [4, 5, 6])
@pytest.mark.parametrize("m", [1, 2, 3])
@pytest.mark.parametrize("tone, upper", [(0.0, np.inf), (0.05, np.inf), (0.05, 0.25)])
def test_matches_qpsolvers(N, m, tone, upper):
    rng = np.random.default_rng(1000 * N + 10 * m + int(upper < np.inf))
    A, b, _ = torque_problems(40, m, N, rng, upper=upper)
    r = solve_box_qp_n(A, b, tone, 0.0, upper)
    assert isinstance(r, BoxQPResult)
    assert_feasible_answer(r, A, b, 0.0, upper)
    for k in range(A.shape[0]):
        x = reference(A[k], b[k], np.full(N, tone), np.zeros(N), np.full(N, upper))
        assert x is not None
        np.testing.assert_allclose(r.f[k], x, rtol=0, atol=REF_ATOL)


def test_per_case_tone_and_bounds_match_qpsolvers():
    rng = np.random.default_rng(7)
    B, m, N = 60, 3, 6
    A, _, _ = torque_problems(B, m, N, rng)
    t = rng.uniform(0.0, 0.2, (B, N))
    lo = rng.uniform(-0.1, 0.05, (B, N))
    hi = lo + rng.uniform(0.2, 0.5, (B, N))
    hi[::3, 2] = np.inf
    f0 = rng.uniform(lo, np.where(np.isfinite(hi), hi, lo + 0.3))
    b = np.einsum("bmn,bn->bm", A, f0)
    r = solve_box_qp_n(A, b, t, lo, hi)
    assert_feasible_answer(r, A, b, lo, hi)
    for k in range(B):
        np.testing.assert_allclose(r.f[k], reference(A[k], b[k], t[k], lo[k], hi[k]), rtol=0, atol=REF_ATOL)


def test_large_batch_is_exact_and_settles():
    """A batch of use-case problems: every answer is a verified KKT point, the fallback included."""
    A, b, f0 = torque_problems(40000, 3, 6, np.random.default_rng(3))
    r = solve_box_qp_n(A, b)
    assert_feasible_answer(r, A, b, 0.0, np.inf)
    assert np.all(objective(r.f, 0.0) <= objective(f0, 0.0) * (1 + OBJ_RTOL))
    assert 2 <= r.iterations <= boxqp._MAX_STEPS
    for k in range(0, 40000, 4000):
        np.testing.assert_allclose(r.f[k], reference(A[k], b[k], np.zeros(6), np.zeros(6), np.full(6, np.inf)),
                                   rtol=0, atol=REF_ATOL)


def test_fallback_agrees_with_fast_path():
    """The enumeration run on cases the fast path solved gives the same forces."""
    A, b, _ = torque_problems(300, 3, 6, np.random.default_rng(4), upper=0.25)
    fast = solve_box_qp_n(A, b, 0.02, 0.0, 0.25)
    B, N = 300, 6
    f, feasible, kkt = boxqp._fallback(A, b, np.full((B, N), 0.02), np.zeros((B, N)), np.full((B, N), 0.25), 1e-8)
    assert feasible.all() and np.all(kkt <= KKT_TOL)
    np.testing.assert_allclose(f, fast.f, rtol=0, atol=1e-12)


def test_too_many_faces_path_matches_qpsolvers():
    """N = 12 with upper bounds (3^12 faces): phase 1, warm start and active-set steps."""
    rng = np.random.default_rng(5)
    K, m, N = 12, 3, 12
    A, b, _ = torque_problems(K, m, N, rng, upper=0.4)
    t, lo, hi = np.full((K, N), 0.05), np.zeros((K, N)), np.full((K, N), 0.4)
    lo[:, 0] = hi[:, 0] = 0.1  # a fixed variable (lo = hi)
    f0 = rng.uniform(0.0, 0.4, (K, N))
    f0[:, 0] = 0.1
    b = np.einsum("kmn,kn->km", A, f0)
    b[-1] = -np.abs(A[-1]).sum(-1)  # and one infeasible case
    A[-1] = np.abs(A[-1])
    f, feasible, kkt = boxqp._fallback(A, b, t, lo, hi, 1e-8)
    assert feasible[:-1].all() and not feasible[-1] and np.all(np.isnan(f[-1]))
    for k in range(K - 1):
        np.testing.assert_allclose(f[k], reference(A[k], b[k], t[k], lo[k], hi[k]), rtol=0, atol=REF_ATOL)
    r = solve_box_qp_n(A, b, t, lo, hi)
    np.testing.assert_allclose(r.f[:-1], f[:-1], rtol=0, atol=1e-12)
    assert not r.feasible[-1]


@pytest.mark.parametrize("N, upper", [(1, np.inf), (2, 1.0), (8, np.inf), (8, 0.3)])
def test_other_sizes(N, upper):
    rng = np.random.default_rng(N)
    m = min(3, N)
    A, b, _ = torque_problems(30, m, N, rng, upper=upper)
    r = solve_box_qp_n(A, b, 0.01, 0.0, upper)
    assert_feasible_answer(r, A, b, 0.0, upper)
    for k in range(30):
        np.testing.assert_allclose(r.f[k], reference(A[k], b[k], np.full(N, 0.01), np.zeros(N), np.full(N, upper)),
                                   rtol=0, atol=REF_ATOL)


# -------------------------------------------------------------------------------------- invariants

@st.composite
def feasible_problems(draw):
    N = draw(st.integers(2, 7))
    m = draw(st.integers(1, min(3, N)))
    B = draw(st.integers(1, 6))
    seed = draw(st.integers(0, 2 ** 32 - 1))
    rng = np.random.default_rng(seed)
    scale = draw(st.sampled_from([1.0, 0.012, 1e-3]))
    A = rng.normal(size=(B, m, N)) * scale
    if draw(st.booleans()):  # integer data: degenerate faces, exact ties
        A = rng.integers(-2, 3, size=(B, m, N)).astype(float) * scale
    lo = rng.uniform(-0.5, 0.5, (B, N)) if draw(st.booleans()) else np.zeros((B, N))
    hi = lo + rng.uniform(0.0, 1.0, (B, N)) if draw(st.booleans()) else np.full((B, N), np.inf)
    if draw(st.booleans()):
        f0 = np.where(rng.random((B, N)) < 0.5, lo, np.where(np.isfinite(hi), hi, lo + 1.0))  # a vertex
    else:
        f0 = rng.uniform(lo, np.where(np.isfinite(hi), hi, lo + 1.0))
    b = np.einsum("bmn,bn->bm", A, f0)
    t = rng.uniform(-0.5, 0.5, (B, N)) if draw(st.booleans()) else np.zeros((B, N))
    return A, b, t, lo, hi, f0


@settings(max_examples=150, deadline=None, database=None)
@given(feasible_problems())
def test_kkt_invariants(problem):
    A, b, t, lo, hi, f0 = problem
    r = solve_box_qp_n(A, b, t, lo, hi)
    # feasible by construction (f0): the answer is feasible, in the box, meets A f = b, and is no worse than f0
    assert r.feasible.all()
    assert np.all(r.f >= lo) and np.all(r.f <= hi)
    res = np.einsum("bmn,bn->bm", A, r.f) - b
    # integer rows can be rank-deficient: a dropped (rank_rtol) row keeps ~1e-8 of its demand at most
    assert np.all(np.abs(res) <= 1e-8 * row_scale(A, b, r.f, f0, t, lo, hi))
    assert np.all(objective(r.f, t) <= objective(f0, t) * (1 + OBJ_RTOL) + 1e-15)
    assert np.all(r.kkt <= KKT_TOL)


# -------------------------------------------------------------------------------------- infeasible

def test_infeasible_lower_bound():
    """Nonnegative columns and lo = 0 give A f >= 0: b < 0 in one row cannot be met."""
    rng = np.random.default_rng(9)
    A = np.abs(rng.normal(size=(20, 3, 6))) * 0.012
    b = np.einsum("bmn,bn->bm", A, rng.uniform(0, 0.3, (20, 6)))
    b[::2, 1] = -1e-4  # even cases infeasible
    r = solve_box_qp_n(A, b)
    assert not r.feasible[::2].any() and r.feasible[1::2].all()
    assert np.all(np.isnan(r.f[::2])) and np.all(np.isinf(r.residual[::2])) and np.all(np.isinf(r.kkt[::2]))
    assert np.all(np.isfinite(r.f[1::2]))


def test_infeasible_upper_bound():
    """With f <= hi the row a . f is at most sum(max(a, 0)) hi: ask for 10 % more."""
    rng = np.random.default_rng(10)
    A = rng.normal(size=(10, 2, 5)) * 0.012
    hi = 0.4
    b = np.einsum("bmn,bn->bm", A, rng.uniform(0, hi, (10, 5)))
    reach = np.clip(A[:, 0], 0, None).sum(-1) * hi
    b[:5, 0] = 1.1 * reach[:5]
    r = solve_box_qp_n(A, b, 0.0, 0.0, hi)
    assert not r.feasible[:5].any() and r.feasible[5:].all()
    # exactly the reach, with the other row asked for what that point gives: a single feasible point,
    # every force at hi where a > 0 and at 0 where a < 0
    corner = np.where(A[:5, 0] > 0, hi, 0.0)
    b[:5] = np.einsum("bmn,bn->bm", A[:5], corner)
    r = solve_box_qp_n(A, b, 0.0, 0.0, hi)
    assert r.feasible.all()
    np.testing.assert_allclose(r.f[:5], corner, rtol=0, atol=1e-12)


def test_infeasible_many_faces():
    """N = 16 without upper bounds (2^16 faces): phase 1 decides before any enumeration."""
    A = np.abs(np.random.default_rng(11).normal(size=(3, 3, 16))) * 0.012
    b = -A.sum(-1)
    r = solve_box_qp_n(A, b)
    assert not r.feasible.any()


# ------------------------------------------------------------------------------------ rank-deficient

def test_identical_rows():
    A, b, _ = torque_problems(10, 3, 6, np.random.default_rng(12))
    A[:, 2] = A[:, 1]
    b[:, 2] = b[:, 1]
    r = solve_box_qp_n(A, b)
    assert_feasible_answer(r, A, b, 0.0, np.inf)
    for k in range(10):
        x = reference(A[k, :2], b[k, :2], np.zeros(6), np.zeros(6), np.full(6, np.inf))
        np.testing.assert_allclose(r.f[k], x, rtol=0, atol=REF_ATOL)
    b[:, 2] = b[:, 1] + 1e-4  # the same row asked for two torques: infeasible
    r = solve_box_qp_n(A, b)
    assert not r.feasible.any()


def test_zero_row():
    A, b, _ = torque_problems(10, 3, 6, np.random.default_rng(13))
    A[:, 0] = 0.0
    b[:, 0] = 0.0
    r = solve_box_qp_n(A, b, 0.05, 0.0, 0.3)
    assert_feasible_answer(r, A, b, 0.0, 0.3)
    for k in range(10):
        x = reference(A[k, 1:], b[k, 1:], np.full(6, 0.05), np.zeros(6), np.full(6, 0.3))
        np.testing.assert_allclose(r.f[k], x, rtol=0, atol=REF_ATOL)
    b[:, 0] = 1e-4
    assert not solve_box_qp_n(A, b, 0.05, 0.0, 0.3).feasible.any()


def test_zero_matrix_and_degenerate_faces():
    # A = 0, b = 0: the tone clipped into the box
    r = solve_box_qp_n(np.zeros((2, 2, 4)), np.zeros((2, 2)), [0.5, -1.0, 2.0, 0.1], 0.0, 1.0)
    np.testing.assert_array_equal(r.f, [[0.5, 0.0, 1.0, 0.1]] * 2)
    assert r.feasible.all() and np.all(r.residual == 0) and np.all(r.kkt == 0)
    # b = 0, t = 0 at lo = 0: f = 0 with every force at its bound (an empty free set)
    A = np.random.default_rng(14).normal(size=(3, 3, 6))
    r = solve_box_qp_n(A, np.zeros((3, 3)))
    np.testing.assert_array_equal(r.f, 0.0)
    assert r.feasible.all()
    # a degenerate optimum whose multipliers need the LP certificate: f = (1, 0, 0) is forced
    A = np.array([[[0.0, 2.0, 2.0], [0.0, 0.0, 0.0], [1.0, 0.0, 1.0]]])
    r = solve_box_qp_n(A, np.array([[0.0, 0.0, 1.0]]), [1.0, 1.0, 0.0], 0.0, 1.0)
    np.testing.assert_allclose(r.f, [[1.0, 0.0, 0.0]], atol=1e-15)
    assert r.feasible.all() and r.kkt[0] <= KKT_TOL


def test_empty_batch():
    r = solve_box_qp_n(np.zeros((0, 3, 6)), np.zeros((0, 3)))
    assert r.f.shape == (0, 6) and r.feasible.shape == (0,) and r.iterations == 0


# ------------------------------------------------------------------------------------------- inputs

A_OK, B_OK = np.ones((2, 3, 6)), np.zeros((2, 3))


@pytest.mark.parametrize("A, b, match", [
    (np.ones((3, 6)), np.zeros(3), r"A must have shape \(B, m, N\)"),
    (np.ones((2, 4, 6)), np.zeros((2, 4)), r"1 <= m <= 3"),
    (np.ones((2, 3, 17)), np.zeros((2, 3)), r"1 <= N <= 16"),
    (np.ones((2, 0, 6)), np.zeros((2, 0)), r"1 <= m <= 3"),
    (A_OK, np.zeros((2, 2)), r"b must have shape \(B, m\) = \(2, 3\)"),
    (A_OK, np.zeros(3), r"b must have shape"),
    ("abc", B_OK, r"A must be a number or an array"),
])
def test_bad_shapes(A, b, match):
    with pytest.raises(InvalidInput, match=match):
        solve_box_qp_n(A, b)


@pytest.mark.parametrize("where, value, match", [
    ("A", np.nan, "A must be finite"), ("A", np.inf, "A must be finite"),
    ("b", np.nan, "b must be finite"), ("b", -np.inf, "b must be finite"),
])
def test_non_finite_data(where, value, match):
    A, b = A_OK.copy(), B_OK.copy()
    (A if where == "A" else b).flat[3] = value
    with pytest.raises(InvalidInput, match=match):
        solve_box_qp_n(A, b)


@pytest.mark.parametrize("kwargs, match", [
    ({"lo": 1.0, "hi": 0.5}, r"lo = 1 is larger than hi = 0.5"),
    ({"lo": np.zeros((2, 6)), "hi": np.r_[np.ones(5), -1.0]}, r"lo = 0 is larger than hi = -1 at index \(0, 5\)"),
    ({"lo": np.nan}, "lo must not contain NaN"),
    ({"hi": [np.nan] * 6}, "hi must not contain NaN"),
    ({"tone": np.inf}, "tone must be finite"),
    ({"lo": np.inf}, r"lo must be below \+inf"),
    ({"hi": -np.inf}, r"hi must be above -inf"),
    ({"tone": np.zeros(5)}, r"tone must be a number or an array that broadcasts to \(B, N\) = \(2, 6\)"),
    ({"hi": np.ones((3, 6))}, r"hi must be a number or an array that broadcasts"),
    ({"rank_rtol": -1.0}, r"rank_rtol must be a number in \[0, 1\)"),
    ({"rank_rtol": "x"}, r"rank_rtol must be a number"),
])
def test_bad_settings(kwargs, match):
    with pytest.raises(InvalidInput, match=match):
        solve_box_qp_n(A_OK, B_OK, **kwargs)


def test_invalid_input_is_a_value_error():
    with pytest.raises(ValueError):
        solve_box_qp_n(A_OK, B_OK, lo=2.0, hi=1.0)
