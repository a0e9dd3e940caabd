"""Pulley displacement: how much misplacement Listing's law tolerates.

With the pulleys at the mirror images of the insertions, the 3-D pulley
model holds every force set in Listing's plane (torsion ~1e-17 rad).  Moving
the pulleys off that placement (``PlantParams.pulley_shift``) breaks the
orthogonality of eq. (5)'s torque directions to n_omega, and the
equilibrium acquires torsion that grows with the displacement.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..limits import RANGES, fmt
from ..params import PlantParams
from ..validation import check_forces, check_params, check_vectors, float_array
from .newton import direct_newton

__all__ = ["PulleySweep", "pulley_displacement_sweep"]


@dataclass(kw_only=True)
class PulleySweep:
    """Equilibria of the pulley model for a series of pulley shifts.

    Attributes
    ----------
    shifts : (S, 3) displacement added to every pulley [m].
    forces : (..., 4) force sets [N].
    rotation_vector : (S, ..., 3) equilibrium rotation vectors [rad].
    theta, torsion : (S, ...) rotation angle and torsion u_z [rad].
    """

    shifts: np.ndarray
    forces: np.ndarray
    rotation_vector: np.ndarray
    theta: np.ndarray
    torsion: np.ndarray

    @property
    def distance(self) -> np.ndarray:
        """(S,) length of each shift [m]."""
        return np.linalg.norm(self.shifts, axis=-1)


def pulley_displacement_sweep(shifts: object, forces: object, params: PlantParams | None = None, *,
                              direction: object = (1.0, 0.0, 0.0), tol: float = 1e-12) -> PulleySweep:
    """Solve the pulley model for each pulley displacement in ``shifts``.

    Parameters
    ----------
    shifts
        (S,) distances [m] along ``direction``, or (S, 3) displacement vectors [m].
    forces
        (..., 4) force sets [N], solved as one batch per shift.
    params
        The plant whose pulleys are moved (its own ``pulley_shift`` is replaced).
    direction
        Unit direction of scalar shifts, in the head frame (default h1, lateral).

    Raises
    ------
    InvalidInput
        Bad shifts (none, non-finite, or longer than ``RANGES["pulley_shift"]``), forces or direction.
    NotConverged, Infeasible
        From :func:`direct_newton`, for a shift whose equilibrium is not found.
    """
    params = check_params(params)
    f = check_forces(forces)
    s = float_array("shifts", shifts, " [m]")
    if s.ndim == 1:
        try:
            d = check_vectors("direction", direction, 3)
        except InvalidInput:
            d = np.zeros(0)
        if d.shape != (3,) or np.linalg.norm(d) == 0:
            raise InvalidInput(f"direction must be a non-zero 3-vector, got {direction!r}")
        s = s[:, None] * (d / np.linalg.norm(d))
    if s.ndim != 2 or s.shape[1] != 3 or s.shape[0] == 0 or not np.isfinite(s).all():
        raise InvalidInput(f"shifts must be (S,) distances or (S, 3) vectors in metres, S >= 1, finite; got "
                           f"shape {s.shape}")
    r = RANGES["pulley_shift"]
    longest = float(np.max(np.linalg.norm(s, axis=-1)))
    if longest > r.hi:
        raise InvalidInput(f"a pulley shift of {fmt(longest)} m is outside the supported range {r.describe()} "
                           f"({r.why}: the pulleys sit {fmt(params.pulley_distance * params.radius)} m from the centre)")
    # one rootfinder per geometry: the loop runs over a handful of plants, not over cases
    u = np.stack([direct_newton(f, params.replace(pulley_shift=tuple(shift)), model="pulley",
                                tol=tol).rotation_vector for shift in s])
    return PulleySweep(shifts=s, forces=f, rotation_vector=u, theta=np.linalg.norm(u, axis=-1),
                       torsion=u[..., 2])
