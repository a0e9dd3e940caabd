"""The result of the static direct problem, its settings and equilibrium residuals.

Both solvers share these pieces: :class:`DirectResult`, the check of their
settings against :data:`eyecontrol.limits.RANGES`, the eq. (16) and eq. (5)
torque residuals in numpy, and the rule that turns per-case residuals into
a result or an exception: a case is converged only when the torque residual
``|K u - tau(u)|``, recomputed from the returned orientation apart from the
solver, is at most ``RESIDUAL_TOL_FACTOR * K * tol``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import Infeasible, NotConverged
from ..geometry import insertion_points, moment_arms, n_omega_R_from_rotvec, split_rotvec, torque_directions
from ..limits import THETA_MAX_DEG, check, check_int
from ..params import PlantParams
from ..results import NOT_REPORTED, SolveResult
from ..validation import check_angle

__all__ = [
    "DirectResult",
    "THETA_MAX_DEFAULT",
    "RESIDUAL_TOL_FACTOR",
    "NOT_REPORTED",
    "check_settings",
    "listing_torque",
    "pulley_torque",
    "finish",
    "cross",
    "gamma_scale",
]

# Largest supported equilibrium angle by default [rad]; the paper's tables stop at 30-45 degrees.
THETA_MAX_DEFAULT = math.radians(THETA_MAX_DEG)
# A case is converged when |K u - tau(u)| <= RESIDUAL_TOL_FACTOR K tol [N m], recomputed from the returned u.
# The stopping tests leave at most 1.8 K tol (Newton's |g|_inf <= tol bounds the 2-norm by sqrt(3) K tol;
# the recursion's last change bounds its remaining error), seen over 4000 realistic force sets.
RESIDUAL_TOL_FACTOR = 10.0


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
    iterations : iterations used: an int for one case, an int array (...) for a
        batch; ``NOT_REPORTED`` (-1) where the rootfinder does not count them
        (kinsol, compiled rootfinders, mapped batches).
    converged_mask : (...) True where the case's residual met the tolerance and
        its angle the range.
    case_status : (...) per case: "converged", "not_converged", "diverged"
        or "out_of_range".
    residual_torque_Nm : (...) equilibrium torque residual ``|K u - tau(u)|`` per
        case [N m], recomputed from the returned ``u`` (for ``listing``, tau is
        eq. 16's right-hand side; for ``pulley``, eq. 5's torque).
    residual : the largest of ``residual_torque_Nm`` [N m]; a case is converged
        when its residual is at most ``RESIDUAL_TOL_FACTOR * K * tol``.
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
    iterations: int | np.ndarray = 0  # type: ignore[assignment]
    converged_mask: np.ndarray = field(default_factory=lambda: np.array(True))
    case_status: np.ndarray = field(default_factory=lambda: np.array("converged"))
    residual_torque_Nm: np.ndarray = field(default_factory=lambda: np.array(0.0))
    theta_max: float = THETA_MAX_DEFAULT
    tol: float = 1e-12

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """The leading shape ``...`` of the forces."""
        return tuple(np.shape(self.forces)[:-1])


def check_settings(tol: object, max_iter: object, theta_max: object) -> tuple[float, int, float]:
    """``tol`` and ``max_iter`` inside ``RANGES``, ``theta_max`` [rad] inside ``RANGES["theta_max"]``."""
    return check("tol", tol), check_int("max_iter", max_iter), check_angle("theta_max", theta_max)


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


def listing_torque(u: np.ndarray, forces: np.ndarray, params: PlantParams) -> np.ndarray:
    """Right-hand side of eq. (16), ``n_omega^R x sum_i gamma_i c_i`` [N m], (..., 3).

    ``gamma_i = f_i r / |n_omega^R x c_i|``; ``u`` is a Listing rotation vector.
    """
    C = insertion_points(params)
    nR = n_omega_R_from_rotvec(u)
    gamma = forces * params.radius * gamma_scale(nR, C)
    return cross(nR, gamma @ C)


def pulley_torque(u: np.ndarray, forces: np.ndarray, params: PlantParams) -> np.ndarray:
    """``tau(u) = sum_i f_i r m_i(u)`` with ``m_i`` from eq. (5) [N m], (..., 3).

    On wrapping paths each ``r m_i`` is the moment arm ``a_i m_i`` of :mod:`eyecontrol.paths`.
    """
    if params.path != "arc":
        return np.einsum("...i,...ij->...j", forces, moment_arms(u, params))
    m = torque_directions(u, params)
    return params.radius * np.einsum("...i,...ij->...j", forces, m)


def _orientation(u: np.ndarray) -> dict[str, np.ndarray]:
    if u.ndim == 1:  # one case: scalar math, a tenth of the array calls' cost
        theta = math.sqrt(float(u @ u))
        axis = u / theta if theta > 0 else np.array([1.0, 0.0, 0.0])
        return {"theta": np.float64(theta), "axis": axis,
                "alpha": np.float64(math.atan2(u[1], u[0]) if theta > 0 else 0.0),
                "rotation_vector": u, "torsion": u[2]}
    alpha, theta, torsion = split_rotvec(u)
    safe = np.where(theta > 0, theta, 1.0)[..., None]
    axis = np.where(theta[..., None] > 0, u / safe, np.array([1.0, 0.0, 0.0]))
    return {"theta": theta, "axis": axis, "alpha": np.where(theta > 0, alpha, 0.0),
            "rotation_vector": u, "torsion": torsion}


def finish(*, u: np.ndarray, forces: np.ndarray, diverged: np.ndarray, residuals: np.ndarray, theta_max: float,
           tol: float, params: PlantParams, **fields: object) -> DirectResult:
    """Assemble a :class:`DirectResult` from the returned ``u`` and its residuals; raise if any case failed.

    A case is "converged" only when its residual (recomputed from ``u`` by the
    caller, apart from the solver) is finite and at most ``RESIDUAL_TOL_FACTOR *
    K * tol``, and its angle within ``theta_max``; whatever the solver's own
    flag says.  Otherwise it is "out_of_range" when its last iterate has
    theta > ``theta_max`` (:class:`Infeasible`), "diverged" (the iteration left
    the rotations) or "not_converged" (:class:`NotConverged`).  The exception
    carries the whole result (``result=``), last iterates included, so nothing
    wrong is returned as if it had converged.  An empty batch gives an empty result.
    """
    orient = _orientation(u)
    limit = RESIDUAL_TOL_FACTOR * params.K * tol
    if forces.ndim == 1 and not diverged and residuals <= limit and orient["theta"] <= theta_max:
        return DirectResult(forces=forces, converged=True, status="converged", converged_mask=np.array(True),
                            case_status=np.array("converged"), residual_torque_Nm=residuals,
                            residual=float(residuals), theta_max=theta_max, tol=tol,
                            **orient, **fields)  # type: ignore[arg-type]
    converged = residuals <= limit  # False for NaN
    out_of_range = orient["theta"] > theta_max
    status = np.where(out_of_range, "out_of_range",
                      np.where(diverged, "diverged", np.where(converged, "converged", "not_converged")))
    ok = converged & ~out_of_range & ~diverged
    all_ok = bool(np.all(ok))
    overall = "converged" if all_ok else str(next(s for s in ("out_of_range", "diverged", "not_converged")
                                                   if np.any(status == s)))
    result = DirectResult(forces=forces, converged=all_ok, status=overall, converged_mask=ok,
                          case_status=status, residual_torque_Nm=residuals,
                          residual=float(np.max(residuals, initial=0.0)), theta_max=theta_max, tol=tol,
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
    worst = float(np.ravel(residuals)[bad[0]])
    raise NotConverged(
        f"the {fields.get('method')} solve did not converge ({overall}){where}; last theta = "
        f"{theta_deg:.4g} deg, torque residual {worst:.3g} N m (tolerance {limit:.3g} N m); try more "
        "iterations, a looser tol or the other method",
        status=overall, result=result)
