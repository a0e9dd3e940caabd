"""The paper's closed form against least-effort forces, over a grid of Listing orientations.

Co-contraction index
--------------------
For forces ``f`` (lateral, superior, medial, inferior) the co-contraction index is
the share of the total force that antagonists spend against each other::

    CCI = 2 [min(f_lateral, f_medial) + min(f_superior, f_inferior)] / sum_i f_i

It lies in [0, 1]: 0 when one muscle of each antagonist pair is silent (pure
reciprocal innervation, the least-effort QP with no tone), 1 when both muscles
of each pair pull equally (the closed form at primary position).  It is 0 when
all forces are zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput
from ..geometry import MUSCLES
from ..limits import THETA_MAX_DEG, Range
from ..params import PlantParams
from ..validation import check_angle, check_forces, require_paper_muscles, validate_theta_max
from .closed_form import closed_form_forces
from .exact import check_qp_settings, qp_forces_exact
from .result import InverseResult

__all__ = ["co_contraction_index", "CCI_DEFINITION", "Comparison", "compare_methods", "MAX_GRID_POINTS"]

CCI_DEFINITION = ("co-contraction index = 2 [min(f_lateral, f_medial) + min(f_superior, f_inferior)] / sum f: "
                  "0 = one muscle of each antagonist pair silent, 1 = each pair balanced")
MAX_GRID_POINTS = 1_000_000
# a QP force at most this far above fmin counts as a silent (fully inhibited) muscle [N]
_SILENT_N = 1e-9


def co_contraction_index(forces: ArrayLike) -> np.ndarray:
    """Co-contraction index of forces (..., 4) [N], in [0, 1] (module docstring)."""
    f = check_forces(forces)
    cancelled = 2.0 * (np.minimum(f[..., 0], f[..., 2]) + np.minimum(f[..., 1], f[..., 3]))
    total = np.sum(f, axis=-1)
    return np.divide(cancelled, total, out=np.zeros_like(total), where=total > 0)


@dataclass(kw_only=True)
class Comparison:
    """Both methods on one grid.

    Attributes
    ----------
    alpha, theta : (n_alpha, n_theta) grid [rad].
    closed_form, qp : the two InverseResults, forces (n_alpha, n_theta, 4) [N].
    tone, fmin, fmax : the QP's settings [N].
    """

    alpha: np.ndarray
    theta: np.ndarray
    closed_form: InverseResult
    qp: InverseResult
    tone: float
    fmin: float
    fmax: float

    @property
    def difference(self) -> np.ndarray:
        """QP minus closed form, (n_alpha, n_theta, 4) [N]."""
        return self.qp.forces - self.closed_form.forces

    def columns(self) -> list[str]:
        """CSV header of :meth:`rows`."""
        cols = ["alpha_deg", "theta_deg"]
        for tag in ("cf", "qp", "diff"):
            cols += [f"{tag}_{m}_N" for m in MUSCLES]
        return cols + ["cf_effort_N2", "qp_effort_N2", "cf_cci", "qp_cci", "cf_min_N", "qp_min_N",
                       "max_abs_diff_N"]

    def rows(self) -> np.ndarray:
        """One row per grid point, in the order of :meth:`columns`, shape (points, 21)."""
        cf, qp, d = self.closed_form.forces, self.qp.forces, self.difference
        parts = [np.degrees(self.alpha)[..., None], np.degrees(self.theta)[..., None], cf, qp, d,
                 self.closed_form.effort[..., None], self.qp.effort[..., None],
                 co_contraction_index(cf)[..., None], co_contraction_index(qp)[..., None],
                 cf.min(-1, keepdims=True), qp.min(-1, keepdims=True), np.abs(d).max(-1, keepdims=True)]
        return np.concatenate(parts, axis=-1).reshape(-1, len(self.columns()))

    def summary(self) -> dict[str, Any]:
        """Grid-wide figures of both methods (JSON-ready)."""
        cf, qp = self.closed_form, self.qp
        d = np.abs(self.difference)
        k = np.unravel_index(int(np.argmax(d)), d.shape)
        out: dict[str, Any] = {
            "points": int(self.alpha.size),
            "max_abs_difference_N": float(d[k]),
            "max_abs_difference_at": {"alpha_deg": float(np.degrees(self.alpha[k[:2]])),
                                      "theta_deg": float(np.degrees(self.theta[k[:2]])), "muscle": MUSCLES[k[2]]},
            "mean_abs_difference_N": float(d.mean()),
            "qp_silent_fraction": float(np.mean(np.any(qp.forces <= self.fmin + _SILENT_N, axis=-1))),
        }
        for tag, r in (("closed_form", cf), ("qp", qp)):
            out[tag] = {
                "mean_effort_N2": float(r.effort.mean()),
                "max_effort_N2": float(r.effort.max()),
                "mean_cci": float(co_contraction_index(r.forces).mean()),
                "min_force_N": float(r.forces.min()),
                "max_force_N": float(r.forces.max()),
                "max_residual_torque_Nm": float(r.residual),
            }
        moving = self.theta > 0
        if np.any(moving):
            out["mean_effort_ratio_qp_over_cf"] = float(np.mean(qp.effort[moving] / cf.effort[moving]))
        return out


def _grid(theta_max: float, step: float, count: int) -> np.ndarray:
    grid = step * np.arange(count)
    if theta_max - grid[-1] > 1e-9 * max(1.0, theta_max):
        grid = np.append(grid, theta_max)
    return grid


def compare_methods(
    theta_max: float = math.radians(40.0),
    step: float = math.radians(5.0),
    tone: float = 0.0,
    params: PlantParams | None = None,
    *,
    alpha_step: float = math.radians(15.0),
    fmin: float = 0.0,
    fmax: float = math.inf,
    theta_limit: float = math.radians(THETA_MAX_DEG),
) -> Comparison:
    """Closed form (Section 4.2) against the least-effort QP on an (alpha, theta) grid.

    Parameters
    ----------
    theta_max, step : theta runs 0, step, ... up to ``theta_max`` (included) [rad].
    tone, fmin, fmax : the QP's tonic level and bounds [N].
    params : plant parameters; the paper's by default.
    alpha_step : alpha runs over the full circle in these steps [rad] (15 degrees by default).
    theta_limit : the supported range of theta [rad], as for the solvers.

    Returns
    -------
    Comparison
        Both results on the grid; ``rows()`` and ``summary()`` give the table.

    Raises
    ------
    InvalidInput
        A setting outside ``RANGES`` (before anything is allocated), ``theta_max`` beyond
        ``theta_limit``, or a grid of more than ``MAX_GRID_POINTS`` points.
    """
    params = require_paper_muscles(params, "the comparison of the paper's inverse methods")
    limit = validate_theta_max(theta_limit)
    theta_max = check_angle("theta", theta_max, "theta_max",
                            rng=Range(0.0, math.degrees(limit), "deg", "up to theta_limit"))
    step = check_angle("step", step)
    alpha_step = check_angle("alpha_step", alpha_step)
    check_qp_settings(tone, fmin, fmax)
    n_theta = int(math.floor(theta_max / step + 1e-9)) + 2  # at most: the steps, and theta_max itself
    n_alpha = int(math.ceil(2 * math.pi / alpha_step - 1e-9))
    if n_alpha * n_theta > MAX_GRID_POINTS:
        raise InvalidInput(f"the grid has about {n_alpha * n_theta} points, more than {MAX_GRID_POINTS}; "
                           "use a larger step")
    thetas = _grid(theta_max, step, n_theta - 1)
    alphas = alpha_step * np.arange(n_alpha)
    alpha, theta = np.meshgrid(alphas, thetas, indexing="ij")
    cf = closed_form_forces(alpha, theta, params, theta_max=theta_limit)
    qp = qp_forces_exact(alpha, theta, params, tone=tone, fmin=fmin, fmax=fmax, theta_max=theta_limit)
    return Comparison(alpha=alpha, theta=theta, closed_form=cf, qp=qp, tone=qp.tone, fmin=qp.fmin, fmax=qp.fmax)
