"""The six-muscle preset: the UPAT eye model, mapped into eyecontrol's frame.

Source
------
Filip, Stanev & Moustakas, "An Open-Source OpenSim Oculomotor Model for
Kinematics and Dynamics Simulation", 2018 (arXiv:1807.07332): the OpenSim model
``UPAT_Eye_Model_Passive_Pulleys_v4.osim`` of the public repository
mitkof6/upat_eye_model (commit 6243e63), CC BY 4.0.  A copy of the file, with
its licence line, is among the test data, and ``eyecontrol import-osim`` of it
reproduces this preset exactly (tested).

Every number below is the file's, to full precision: the path points (origin,
pulley or trochlea, insertion) of its six Millard2012EquilibriumMuscles, their
maximum isometric forces, optimal fibre and tendon slack lengths, the radius of
its wrap spheres (12 mm), the eye body's mass and inertia, and its orbital
tissue, one ExpressionBasedCoordinateForce per coordinate,
``tau = -0.002225 q - 34.5297e-4 q^3 - 0.002 qdot`` [N m, rad].

Frames
------
UPAT's ground and eye body are centred on the globe, with x anterior, y up and
z to the subject's right, and the model is a **right** eye.  eyecontrol's
single eye is a left eye (``h1`` towards its lateral rectus, ``h2`` up, ``h3``
forward, :mod:`eyecontrol.geometry`).  A right eye becomes the single eye by
the mirror across the mid-sagittal plane: ``(x, y, z) -> (z, y, x)``, which
puts its lateral rectus (at ``+z``) at ``+h1``.  This is a reflection, so the
points are mapped and every torque is computed from the mapped points
(:mod:`eyecontrol.paths`); a torque vector would pick up a sign.  A left-eye
OpenSim model maps by the proper rotation ``(x, y, z) -> (-z, y, x)``.

Departures from the OpenSim model
---------------------------------
- The orbital tissue acts on UPAT's three joint coordinates (Euler angles).
  eyecontrol's orbit is isotropic in the rotation vector ``u``:
  ``-(K + K3 |u|^2) u - B omega`` with the same K, K3 and B.  The two agree to
  first order and, for rotations about one coordinate axis, exactly.
- The muscles' dynamics are eyecontrol's (:mod:`eyecontrol.muscles`), with
  UPAT's maximum forces and optimal fibre lengths as each muscle's Hill
  ``f_max`` and ``l_opt``; the Millard curves are not carried over.
- The paths wrap on one sphere of the globe's radius (UPAT's two wrap
  ellipsoids are both that sphere), by :mod:`eyecontrol.paths`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidInput
from .names import SIX_MUSCLES
from .params import PlantParams

__all__ = ["UPAT_SOURCE", "UPAT_RIGHT_EYE", "opensim_to_eye_frame", "plant_from_points", "upat"]

UPAT_SOURCE = ("UPAT eye model: Filip, Stanev & Moustakas 2018, arXiv:1807.07332; "
               "mitkof6/upat_eye_model@6243e63, UPAT_Eye_Model_Passive_Pulleys_v4.osim; CC BY 4.0")

# name: (origin, pulley or trochlea, insertion) [m] in UPAT's frame; max isometric force [N];
# optimal fibre length [m]; tendon slack length [m].  The file's order is LR, MR, SR, IR, SO, IO.
UPAT_RIGHT_EYE = {
    "lateral_rectus": (((-0.034, 0.0006, -0.013), (-0.0102, 0.0003, 0.012), (0.0065, 0.0, 0.0101)),
                       1.471, 0.04898, 0.0084),
    "medial_rectus": (((-0.03, 0.0006, -0.017), (-0.0053, 0.00014, -0.0146), (0.0088, 0.0, -0.0096)),
                      1.574, 0.04084, 0.0038),
    "superior_rectus": (((-0.0317, 0.0036, -0.016), (-0.0092, 0.012, -0.002), (0.0076, 0.0104, 0.0)),
                        1.1768, 0.04487, 0.0054),
    "inferior_rectus": (((-0.0317, -0.0024, -0.016), (-0.0042, -0.0128, -0.0042), (0.00805, -0.0102, 0.0)),
                        1.4269, 0.04549, 0.0048),
    "superior_oblique": (((-0.0308342, 0.00114521, -0.0164402), (0.0082, 0.0122, -0.0152),
                          (-0.0044, 0.011, 0.0029)), 0.6031, 0.03956, 0.0265),
    "inferior_oblique": (((0.0113, -0.0154, -0.0111), (-0.00718, -0.0135, 0.0), (-0.008, 0.0, 0.009)),
                         0.559, 0.0411, 0.0015),
}
UPAT_RADIUS_M = 0.012
UPAT_MASS_KG = 0.0075
UPAT_INERTIA_KG_M2 = 4.32e-07
UPAT_STIFFNESS = 0.002225  # N m/rad
UPAT_CUBIC_STIFFNESS = 34.5297 * 0.0001  # N m/rad^3, as the file writes it
UPAT_VISCOSITY = 1 * 0.002  # N m s/rad, as the file writes it


def opensim_to_eye_frame(points: ArrayLike, side: str) -> np.ndarray:
    """Points (..., 3) of an OpenSim eye model (x anterior, y up, z right) in eyecontrol's eye frame.

    ``side`` is the model eye's side: ``"right"`` maps by the mirror
    ``(x, y, z) -> (z, y, x)`` (the single eye is a left eye), ``"left"`` by
    the rotation ``(x, y, z) -> (-z, y, x)``.  Either way the lateral side goes
    to ``+h1`` and the gaze to ``+h3``.
    """
    p = np.asarray(points, dtype=float)
    if side not in ("left", "right"):
        raise InvalidInput(f"the model's eye must be 'left' or 'right', got {side!r}")
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    return np.stack([z if side == "right" else -z, y, x], -1)


def plant_from_points(names: tuple[str, ...], origins: ArrayLike, pulleys: ArrayLike, insertions: ArrayLike, *,
                      radius: float, f_max: ArrayLike, l_opt: ArrayLike, tendon_slack: ArrayLike,
                      stiffness: float, cubic_stiffness: float, viscosity: float, inertia: float,
                      mass: float) -> PlantParams:
    """A wrapping plant from points [m] in eyecontrol's eye frame and the orbit's rotational terms.

    The insertions are split into unit vectors and distances from the centre;
    ``K``, ``B`` and ``J`` become the paper's linear-equivalent ``Kp``, ``Bp``
    and ``Jp`` by dividing by ``radius^2``.
    """
    ins = np.asarray(insertions, dtype=float)
    dist = np.linalg.norm(ins, axis=-1)
    r2 = radius**2
    return PlantParams(
        radius=radius, Kp=stiffness / r2, Bp=viscosity / r2, Jp=inertia / r2, mass=mass, muscles=tuple(names),
        insertions=tuple(map(tuple, ins / dist[:, None])), insertion_radii=tuple(dist),
        pulleys=tuple(map(tuple, np.asarray(pulleys, dtype=float))),
        origins=tuple(map(tuple, np.asarray(origins, dtype=float))),
        f_max=tuple(np.asarray(f_max, dtype=float)), l_opt=tuple(np.asarray(l_opt, dtype=float)),
        tendon_slack=tuple(np.asarray(tendon_slack, dtype=float)), path="wrap", K3=cubic_stiffness)


def upat() -> PlantParams:
    """The six-muscle UPAT right eye as eyecontrol's single eye (module docstring).

    The muscles are in eyecontrol's order: the recti as in Figure 11 (lateral,
    superior, medial, inferior), then the superior and inferior obliques.
    """
    rows = [UPAT_RIGHT_EYE[name] for name in SIX_MUSCLES]
    points = opensim_to_eye_frame(np.array([r[0] for r in rows]), "right")
    return plant_from_points(
        SIX_MUSCLES, points[:, 0], points[:, 1], points[:, 2], radius=UPAT_RADIUS_M,
        f_max=[r[1] for r in rows], l_opt=[r[2] for r in rows], tendon_slack=[r[3] for r in rows],
        stiffness=UPAT_STIFFNESS, cubic_stiffness=UPAT_CUBIC_STIFFNESS, viscosity=UPAT_VISCOSITY,
        inertia=UPAT_INERTIA_KG_M2, mass=UPAT_MASS_KG)
