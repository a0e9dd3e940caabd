"""The result of the static direct problem, input checks and equilibrium residuals.

Both solvers share these pieces: :class:`DirectResult`, the validation of
a (..., 4) force array, the eq. (16) and eq. (5) torque residuals in numpy
(an independent check of whatever a solver returns), and the rule that
turns per-case convergence into a result or an exception.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import Infeasible, InvalidInput, NotConverged
from ..geometry import insertion_points, listing_from_rotvec, rotvec_to_quat, torque_directions
from ..params import PlantParams
from ..results import SolveResult

__all__ = [
    "DirectResult",
    "THETA_MAX_DEFAULT",
    "check_forces",
    "n_omega_R_from_rotvec",
    "listing_torque",
    "pulley_torque",
    "finish",
    "cross",
    "gamma_scale",
]

# Largest supported equilibrium angle [rad]; the paper's tables stop at 30-45 degrees.
THETA_MAX_DEFAULT = math.radians(50.0)


@dataclass(kw_only=True)
class DirectResult(SolveResult):
    """Orientation held by four forces (Section 4.1).

    Every array field has the batch shape ``...`` of the forces (empty for
    one case).  Angles are radians.

    Attributes
    ----------
    forces : (..., 4) muscle forces [N], lateral, superior, medial, inferior.
    method : ``"recursive"`` (eqs. 17-21) or ``"newton"``.
    model : ``"listing"`` (eq. 16, 2 unknowns) or ``"pulley"`` (eq. 5, 3 unknowns).
    theta : (...) rotation angle ``|u|``.
    axis : (..., 3) unit rotation axis ``u / |u|``; ``(1, 0, 0)`` at primary position.
    alpha : (...) ``atan2(u_y, u_x)`` of eq. (41); 0 at primary position.
    rotation_vector : (..., 3) ``u = theta * axis``.
    torsion : (...) ``u_z``, the component out of Listing's plane.
    trace_theta : (..., n) theta after each iteration (recursive only).  In a
        batch, a case that has converged keeps its final value in later columns.
    iterations : iterations used (int, or (...) per case).  ``None`` for a
        batch solved by a mapped CasADi rootfinder, which does not report them.
    converged_mask : (...) True where the case met the tolerance and the range.
    case_status : (...) per case: "converged", "not_converged", "diverged"
        or "out_of_range".
    residuals : (...) equilibrium torque residual per case [N m].
    residual : the largest of ``residuals`` [N m].
    theta_max : the supported range of theta [rad].
    tol : the stopping tolerance used.
    """

    forces: np.ndarray
    method: str
    model: str
    theta: np.ndarray
    axis: np.ndarray
    alpha: np.ndarray
    rotation_vector: np.ndarray
    torsion: np.ndarray
    trace_theta: np.ndarray | None = None
    iterations: int | np.ndarray | None = 0  # type: ignore[assignment]
    converged_mask: np.ndarray = field(default_factory=lambda: np.array(True))
    case_status: np.ndarray = field(default_factory=lambda: np.array("converged"))
    residuals: np.ndarray = field(default_factory=lambda: np.array(0.0))
    theta_max: float = THETA_MAX_DEFAULT
    tol: float = 1e-12

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """The leading shape ``...`` of the forces."""
        return tuple(np.shape(self.forces)[:-1])


def check_forces(forces: object) -> np.ndarray:
    """Return ``forces`` as a float array (..., 4) of finite non-negative newtons.

    Raises
    ------
    InvalidInput
        For a wrong last dimension, NaN or infinity, or a negative force.
    """
    try:
        f = np.asarray(forces, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"forces must be numbers [N], got {forces!r}") from exc
    # one reduction for the common, valid case: a NaN or inf makes the sum non-finite
    if f.ndim and f.shape[-1] == 4 and f.size and math.isfinite(f.sum()) and f.min() >= 0:
        return f
    if f.ndim == 0 or f.shape[-1] != 4:
        raise InvalidInput(
            f"forces must have shape (..., 4) (lateral, superior, medial, inferior) in N, "
            f"got shape {f.shape}"
        )
    if not np.all(np.isfinite(f)):
        raise InvalidInput("forces must be finite; got NaN or infinity - check the input")
    if np.any(f < 0):
        raise InvalidInput(
            f"forces must be non-negative (muscles only pull), got a minimum of {f.min():.6g} N"
        )
    return f


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of (..., 3) arrays; written out, as np.cross costs ~20 us a call."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], -1)


def gamma_scale(nR: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``1 / |n_omega^R x c_i|`` of eqs. (16)-(17), (..., 4), for unit nR and c_i.

    ``|n x c|^2 = 1 - (n . c)^2`` for unit vectors.
    """
    return 1.0 / np.sqrt(1.0 - (nR @ C.T) ** 2)


def n_omega_R_from_rotvec(u: np.ndarray) -> np.ndarray:
    """``n_omega^R = h3 cos(theta/2) + (h3 x v) sin(theta/2)`` from u = theta v (..., 3).

    With the quaternion ``q = (cos(theta/2), sin(theta/2) v)`` this is
    ``(-q_y, q_x, q_w)``; smooth at primary position.  PLUS sign, see SEED-NOTES
    (eq. 20 prints minus).
    """
    q = rotvec_to_quat(u)
    return np.stack([-q[..., 2], q[..., 1], q[..., 0]], -1)


def listing_torque(u: np.ndarray, forces: np.ndarray, params: PlantParams) -> np.ndarray:
    """Right-hand side of eq. (16), ``n_omega^R x sum_i gamma_i c_i`` [N m], (..., 3).

    ``gamma_i = f_i r / |n_omega^R x c_i|``; ``u`` is a Listing rotation vector.
    """
    C = insertion_points(params)
    nR = n_omega_R_from_rotvec(u)
    gamma = forces * params.radius * gamma_scale(nR, C)
    return cross(nR, gamma @ C)


def pulley_torque(u: np.ndarray, forces: np.ndarray, params: PlantParams) -> np.ndarray:
    """``tau(u) = sum_i f_i r m_i(u)`` with ``m_i`` from eq. (5) [N m], (..., 3)."""
    m = torque_directions(u, params)
    return params.radius * np.einsum("...i,...ij->...j", forces, m)


def _orientation(u: np.ndarray) -> dict[str, np.ndarray]:
    if u.ndim == 1:  # one case: scalar math, a tenth of the array calls' cost
        theta = math.sqrt(float(u @ u))
        axis = u / theta if theta > 0 else np.array([1.0, 0.0, 0.0])
        return {"theta": np.float64(theta), "axis": axis,
                "alpha": np.float64(math.atan2(u[1], u[0]) if theta > 0 else 0.0),
                "rotation_vector": u, "torsion": u[2]}
    alpha, theta, torsion = listing_from_rotvec(u)
    safe = np.where(theta > 0, theta, 1.0)[..., None]
    axis = np.where(theta[..., None] > 0, u / safe, np.array([1.0, 0.0, 0.0]))
    return {"theta": theta, "axis": axis, "alpha": np.where(theta > 0, alpha, 0.0),
            "rotation_vector": u, "torsion": torsion}


def finish(*, u: np.ndarray, forces: np.ndarray, converged: np.ndarray, diverged: np.ndarray,
           residuals: np.ndarray, theta_max: float, **fields: object) -> DirectResult:
    """Assemble a :class:`DirectResult`; raise if any case failed.

    A case is "out_of_range" when its last iterate has theta > ``theta_max``
    (:class:`Infeasible`), "diverged" or "not_converged" otherwise
    (:class:`NotConverged`).  The exception carries the whole result
    (``result=``), last iterates included, so nothing wrong is returned as if
    it had converged.
    """
    orient = _orientation(u)
    if forces.ndim == 1 and converged and not diverged and orient["theta"] <= theta_max:
        return DirectResult(forces=forces, converged=True, status="converged", converged_mask=np.array(True),
                            case_status=np.array("converged"), residuals=residuals,
                            residual=float(residuals), theta_max=theta_max,
                            **orient, **fields)  # type: ignore[arg-type]
    out_of_range = orient["theta"] > theta_max
    status = np.where(out_of_range, "out_of_range",
                      np.where(diverged, "diverged", np.where(converged, "converged", "not_converged")))
    ok = converged & ~out_of_range & ~diverged
    all_ok = bool(np.all(ok))
    overall = "converged" if all_ok else str(next(s for s in ("out_of_range", "diverged", "not_converged")
                                                   if np.any(status == s)))
    result = DirectResult(forces=forces, converged=all_ok, status=overall, converged_mask=ok,
                          case_status=status, residuals=residuals,
                          residual=float(np.max(residuals, initial=0.0)), theta_max=theta_max,
                          **orient, **fields)  # type: ignore[arg-type]
    if all_ok:
        return result
    bad = np.flatnonzero(~ok.ravel())
    where = "" if forces.ndim == 1 else f" in {bad.size} of {ok.size} cases (first: flat index {bad[0]})"
    theta_deg = math.degrees(float(np.ravel(orient["theta"])[bad[0]]))
    if overall == "out_of_range":
        raise Infeasible(
            f"the equilibrium lies outside the supported range{where}: theta = {theta_deg:.4g} deg "
            f"> {math.degrees(theta_max):.4g} deg; lower the forces' imbalance or raise theta_max",
            status=overall, result=result)
    raise NotConverged(
        f"the {fields.get('method')} solve did not converge ({overall}){where}; last theta = "
        f"{theta_deg:.4g} deg; try more iterations, a looser tol or the other method",
        status=overall, result=result)
