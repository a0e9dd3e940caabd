"""The result of a static inverse solve."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..params import PlantParams
from ..results import SolveResult
from .equilibrium import equilibrium_residual

__all__ = ["InverseResult"]


@dataclass(kw_only=True)
class InverseResult(SolveResult):
    """Muscle forces that hold Listing orientations, and how well they hold them.

    Attributes
    ----------
    forces : (..., 4) forces [N], lateral, superior, medial, inferior.
    alpha, theta : (...) the orientations solved for [rad] (eq. 41).
    method : ``"closed-form"`` (Section 4.2) or ``"qp"`` (least effort about a tone).
    residual_torque_Nm : (...) norm of ``sum f_i r m_i - K theta v`` (eq. 24) [N m].
    effort : (...) ``sum f_i^2`` [N^2].
    tone, fmin, fmax : the QP's tonic level and bounds [N] (NaN-free: ``fmax`` may be inf).
    lagrange_eq : (..., 2) multipliers of the two equilibrium rows of
        :func:`equilibrium_matrix` [N/m], qpsolvers' convention
        ``f - tone + A^T y + z = 0``; None for the closed form.
    lagrange_box : (..., 4) multipliers of the bounds [N], negative at ``fmin``,
        positive at ``fmax``, zero in between; None for the closed form.
    residual : the largest ``residual_torque_Nm`` of the batch [N m].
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
                    residual_torque_Nm: np.ndarray | None = None, **fields: Any) -> "InverseResult":
        """A result for ``forces`` holding (alpha, theta): the residual (eq. 24) and effort are computed here.

        A solver that already has the residual of its equilibrium rows passes it as ``residual_torque_Nm``.
        """
        residual = equilibrium_residual(forces, alpha, theta, params) if residual_torque_Nm is None \
            else residual_torque_Nm
        return cls(forces=forces, alpha=alpha, theta=theta, residual_torque_Nm=residual,
                   residual=float(np.max(residual)) if residual.size else 0.0,
                   effort=np.sum(forces * forces, axis=-1), **fields)
