"""Newton's KKT system of a saccade NLP on a fixed pattern, factorised by sparse LDL^T.

The planner's Newton step (:mod:`.planner`) solves, for an active set, the
symmetric system::

    [ H   J^T ] [ dw  ]     [ -grad f ]
    [ J   -d I] [ lam ]  =  [ -r_g    ]

with the rows and columns of the fixed variables and of the inactive
constraints replaced by identities (their unknowns are known: no step, no
multiplier).  Its pattern is the same at every step and every plan, so the
fill-reducing ordering (AMD) and the symbolic analysis are done once, and each
step only refactorises numerically (QDLDL, from the OSQP project).

QDLDL does not pivot, and this matrix is indefinite with a tiny ``-d`` block,
so its factors alone give a relative residual of about 1e-5 here.  A few rounds
of iterative refinement against the exact matrix bring that to 1e-13 (seen at
the 20 deg optimum: 8.5e-6, 3.4e-9, 1.7e-11, 2.5e-13); the solve is held to
``SOLVE_TOL`` and hands over to SuperLU (partial pivoting) when it misses it or
QDLDL meets a zero pivot.  On the 3110-row system of the planner's default OCP the
refactorisation and its refinements took 2.8-5.7 ms where SuperLU took 15-22 ms
(side by side in the realtime bench's floor rows: 3.8 times faster).
"""

from __future__ import annotations

import numpy as np
import qdldl
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from ..errors import InvalidInput

__all__ = ["KKTSystem", "SOLVE_TOL", "REFINEMENTS"]

SOLVE_TOL = 1e-11  # the largest relative residual |A x - b| / |b| a solve may leave (then SuperLU)
REFINEMENTS = 4  # iterative refinement rounds after the LDL^T solve, at most
# Added to the free variables' diagonal in the factors only (the refinement is against the exact matrix):
# some have no curvature of their own, and without pivoting an exact zero on the diagonal stops QDLDL.
PRIMAL_SHIFT = 1e-10


class KKTSystem:
    """The KKT matrix of an NLP with ``nw`` variables and ``ng`` constraints, on the fixed pattern of its
    Hessian's upper triangle (``hess_rc``: rows, cols) and its Jacobian (``jac_rc``), plus the diagonal.

    :meth:`solve` takes the values in CasADi's nonzero order, the diagonal (``nw + ng``) and the rows
    to replace by identities, and returns the solution and which factorisation gave it.  It keeps its
    factors between calls: one system per thread.

    Raises
    ------
    InvalidInput
        ``hess_rc`` has an entry below the diagonal.
    """

    def __init__(self, nw: int, ng: int, hess_rc: tuple[np.ndarray, np.ndarray],
                 jac_rc: tuple[np.ndarray, np.ndarray]) -> None:
        hr, hc = (np.asarray(a, dtype=np.int64) for a in hess_rc)
        jr, jc = (np.asarray(a, dtype=np.int64) for a in jac_rc)
        if np.any(hr > hc):
            raise InvalidInput("the Hessian's pattern must be its upper triangle")
        n = nw + ng
        self.nw, self.ng, self.n = nw, ng, n
        # upper triangle: H at (hr, hc), J^T at (jc, nw + jr), then the whole diagonal
        self._rows = np.r_[hr, jc, np.arange(n)]
        self._cols = np.r_[hc, nw + jr, np.arange(n)]
        self._n_off = hr.size + jr.size
        key = self._cols * n + self._rows  # CSC order: by column, then row
        unique, self._slot = np.unique(key, return_inverse=True)
        rows, cols = unique % n, unique // n
        indptr = np.r_[0, np.cumsum(np.bincount(cols, minlength=n))]
        self._upper = sp.csc_matrix((np.zeros(unique.size), rows, indptr), shape=(n, n))
        self._factored = self._upper.copy()  # the same pattern, the primal diagonal shifted by PRIMAL_SHIFT
        self._primal_slot = self._slot[self._n_off:self._n_off + nw]
        self._ldl: qdldl.Solver | None = None

    def _assemble(self, hess_values: np.ndarray, jac_values: np.ndarray, diag: np.ndarray,
                  replaced: np.ndarray) -> None:
        off = np.r_[hess_values, jac_values]
        off[replaced[self._rows[:self._n_off]] | replaced[self._cols[:self._n_off]]] = 0.0
        diag = np.where(replaced, 1.0, diag)
        # a replaced row's Hessian diagonal is zeroed with its row: its slot sums to the identity's 1
        self._upper.data[:] = np.bincount(self._slot, weights=np.r_[off, diag], minlength=self._upper.nnz)

    def _times(self, x: np.ndarray) -> np.ndarray:
        U = self._upper
        return U @ x + U.T @ x - U.diagonal() * x

    def matrix(self) -> sp.csc_matrix:
        """The full symmetric matrix of the last :meth:`solve` (for checks)."""
        U = self._upper
        return (U + U.T - sp.diags(U.diagonal())).tocsc()

    def solve(self, hess_values: np.ndarray, jac_values: np.ndarray, diag: np.ndarray, replaced: np.ndarray,
              rhs: np.ndarray) -> tuple[np.ndarray, str]:
        """The solution of the system (module docstring) and ``"ldl"`` or ``"superlu"``.

        ``hess_values``, ``jac_values``: the upper Hessian's and the Jacobian's nonzeros in CasADi's
        order; ``diag`` (n,): added to the diagonal (the ``-d`` of the active constraints); ``replaced``
        (n,): the rows and columns that become identities.

        Raises
        ------
        RuntimeError
            The matrix is singular (SuperLU found it so).
        """
        self._assemble(hess_values, jac_values, diag, replaced)
        scale = max(float(np.linalg.norm(rhs)), np.finfo(float).tiny)
        try:
            self._factored.data[:] = self._upper.data
            self._factored.data[self._primal_slot[~replaced[:self.nw]]] += PRIMAL_SHIFT
            if self._ldl is None:
                self._ldl = qdldl.Solver(self._factored, upper=True)
            else:
                self._ldl.update(self._factored, upper=True)
            x = self._ldl.solve(rhs)
            for _ in range(REFINEMENTS):
                r = rhs - self._times(x)
                if not np.all(np.isfinite(r)) or np.linalg.norm(r) <= SOLVE_TOL * scale:
                    break
                x = x + self._ldl.solve(r)
            if np.all(np.isfinite(x)) and np.linalg.norm(rhs - self._times(x)) <= SOLVE_TOL * scale:
                return x, "ldl"
        except (RuntimeError, ValueError):  # a zero pivot: QDLDL stops
            self._ldl = None
        return spl.splu(self.matrix()).solve(rhs), "superlu"
