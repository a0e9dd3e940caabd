"""The result of a static inverse solve, and the independent check that makes it "converged"."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import NotConverged
from ..params import PlantParams
from ..results import SolveResult
from .equilibrium import residual_torque

__all__ = ["InverseResult", "RESIDUAL_TOL_NM"]

# An answer holds its orientation when its equilibrium torque residual (eq. 24) is at most this [N m].
# The torques are K theta ~ 1e-3 N m; the closed form and the exact solver meet the equilibrium to
# ~1e-17 N m, the qpsolvers backends at their 1e-10 N tolerances to ~1e-12 N m (rows scaled by 1/r).
RESIDUAL_TOL_NM = 1e-10


@dataclass(kw_only=True)
class InverseResult(SolveResult):
    """Muscle forces that hold Listing orientations, and how well they hold them.

    Attributes
    ----------
    forces : (..., 4) forces [N], lateral, superior, medial, inferior.
    alpha, theta : (...) the orientations solved for [rad] (eq. 41).
    method : ``"closed-form"`` (Section 4.2) or ``"qp"`` (least effort about a tone).
    residual_torque_Nm : (...) norm of ``sum f_i r m_i - K theta v`` (eq. 24) [N m], computed from
        the returned forces.
    residual : the largest ``residual_torque_Nm`` of the batch [N m]; ``converged`` means it is
        finite and at most :data:`RESIDUAL_TOL_NM`.
    iterations : the solver's iterations, an int for one orientation and an int array (...) for a
        batch; 0 for the closed form and the exact solver, which solve in closed form.
    effort : (...) ``sum f_i^2`` [N^2].
    tone, fmin, fmax : the QP's tonic level and bounds [N] (NaN-free: ``fmax`` may be inf).
    lagrange_eq : (..., 2) multipliers of the two equilibrium rows of
        :func:`equilibrium_matrix` [N/m], qpsolvers' convention
        ``f - tone + A^T y + z = 0``; None for the closed form.
    lagrange_box : (..., 4) multipliers of the bounds [N], negative at ``fmin``,
        positive at ``fmax``, zero in between; None for the closed form.
    """

    forces: np.ndarray
    alpha: np.ndarray
    theta: np.ndarray
    method: str
    residual_torque_Nm: np.ndarray
    effort: np.ndarray
    tone: float = 0.0
    fmin: float = 0.0
    fmax: float = float("inf")
    lagrange_eq: np.ndarray | None = field(default=None, repr=False)
    lagrange_box: np.ndarray | None = field(default=None, repr=False)

    @classmethod
    def from_forces(cls, forces: np.ndarray, alpha: np.ndarray, theta: np.ndarray, params: PlantParams,
                    residual_torque_Nm: np.ndarray | None = None, iterations: Any = None,
                    **fields: Any) -> "InverseResult":
        """A checked result for ``forces`` holding (alpha, theta).

        The residual of eq. (24) is computed here from the forces (numpy geometry); a
        solver whose own rows give it from the returned forces passes it as
        ``residual_torque_Nm``.  Whatever the solver reported, the result is
        converged only if every residual is finite and at most :data:`RESIDUAL_TOL_NM`.

        Raises
        ------
        NotConverged
            Some orientation is not held; ``result=`` carries the whole result.
        """
        residual = residual_torque(forces, alpha, theta, params) if residual_torque_Nm is None \
            else residual_torque_Nm
        shape = np.shape(alpha)
        its = np.zeros(shape, dtype=int) if iterations is None else np.asarray(iterations, dtype=int).reshape(shape)
        ok = residual <= RESIDUAL_TOL_NM  # False for NaN: non-finite forces give a NaN residual
        converged = bool(np.all(ok))
        status = fields.pop("status", "ok")
        status = status if converged else "not_converged"
        result = cls(forces=forces, alpha=alpha, theta=theta, residual_torque_Nm=residual,
                     residual=float(np.max(residual)) if residual.size else 0.0,
                     effort=np.sum(forces * forces, axis=-1), iterations=int(its) if its.ndim == 0 else its,
                     converged=converged, status=status, **fields)
        if not converged:
            bad = np.flatnonzero(~np.ravel(ok))
            where = f" (first of {bad.size} at flat index {bad[0]})" if np.ndim(ok) else ""
            worst = float(np.ravel(residual)[bad[0]])
            raise NotConverged(
                f"the {result.solver} forces do not hold the orientation: equilibrium residual "
                f"{worst if math.isnan(worst) else f'{worst:.3g}'} N m > {RESIDUAL_TOL_NM:g} N m{where}; "
                "try another solver", status="not_converged", result=result)
        return result
