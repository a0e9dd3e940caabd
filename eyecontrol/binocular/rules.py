"""Torsion rules of two fixating eyes: Listing's law (L1) and its binocular extension (L2).

Each rule turns an eye's line of sight into a full orientation.  Everything is
computed in the eye's model frame (:mod:`eyecontrol.binocular.head`), where the
single-eye geometry of the paper applies, and mapped back to the head frame.

``listing`` (L1)
    Each eye obeys its own Listing's law with a fronto-parallel Listing's plane:
    the orientation is the Listing rotation ``(v, theta)`` (eq. 41) that takes
    ``h3`` to the gaze.  No torsion.
``l2``
    The binocular extension of Listing's law.  In convergence each eye's primary
    direction ``p`` turns temporally about ``h2`` by ``psi = gain * vergence``, and
    Listing's law holds about ``p``:

    ``R = Rot(p -> g, about an axis perpendicular to p) . Rot_h2(psi) = Q R_L(Q^T g)``

    with ``Q = Rot_h2(psi)`` (in the eye frame, ``+psi`` turns ``h3`` towards the
    lateral rectus: temporally) and ``R_L(g')`` the Listing rotation that takes
    ``h3`` to ``g' = Q^T g``.  The plane of rotation vectors, measured from straight
    ahead, then tilts by ``psi / 2`` (the half-angle rule); ``psi`` is the turn of the
    primary position.  The result is extorsion of both eyes in downgaze and
    intorsion in upgaze, growing with vergence (Mok, Ro, Cadera, Crawford & Vilis
    1992, Vision Res. 32:2055).

    The default gain is 0.23: Steffen, Walker & Zee 2000 (IOVS 41:715) measured a
    temporal turn of the primary position of about 3.9 deg at about 17 deg of
    vergence.  Studies differ (Kapoula, Bernotas & Haslwanter 1999).

``alpha`` and ``theta`` of an :class:`EyeOrientation` are the Listing coordinates
of ``R_L(g')``: the orientation relative to the eye's own (turned) primary
position, in the eye frame.  They are what the single-eye statics solve for
when the pulleys and the orbit's rest orientation turn with the primary
direction (``pulleys="active"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput
from ..geometry import axis_angle_to_matrix, listing_from_gaze, listing_rotvec, matrix_to_rotvec, rotvec_to_matrix
from ..inverse.torsion import COUNTER_ROLL_GAIN
from ..limits import THETA_MAX_DEG, check, fmt
from .head import EYES, Head, check_eye, rotvec_to_head_frame, to_eye_frame
from .targets import check_targets, lines_of_sight, vergence_angle, version_of

__all__ = [
    "RULES",
    "L2_GAIN_DEFAULT",
    "EyeOrientation",
    "BinocularOrientation",
    "primary_turn",
    "orient_eye",
    "fixation_orientations",
]

RULES = ("listing", "l2")
# Steffen, Walker & Zee 2000: 3.9 deg of temporal turn of the primary position at ~17 deg of vergence.
L2_GAIN_DEFAULT = 0.23


def primary_turn(psi: ArrayLike) -> np.ndarray:
    """``Q = Rot_h2(psi)`` (..., 3, 3) in the eye frame: turns ``h3`` temporally (towards ``+h1``) by ``psi`` [rad]."""
    psi = np.asarray(psi, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    z, o = np.zeros_like(psi), np.ones_like(psi)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


@dataclass(frozen=True)
class EyeOrientation:
    """One eye's orientation while it fixates, in both frames.

    Attributes
    ----------
    eye : ``"left"`` or ``"right"``.
    rotation_vector : (..., 3) in the head frame [rad].
    rotation_vector_eye : (..., 3) in the eye's model frame [rad]: what the
        single-eye plant with head-fixed pulleys and rest orientation sees.
    gaze : (..., 3) unit line of sight in the head frame.
    alpha, theta : (...) Listing coordinates (eq. 41) relative to the eye's own
        primary position (turned by ``primary_turn`` under L2), eye frame [rad].
    torsion : (...) the eye-frame ``u3`` [rad], positive for intorsion in either eye.
    primary_turn : (...) ``psi``, the temporal turn of the primary direction [rad]; 0 under L1.
    counter_roll : (...) the torsion about the line of sight added to the rule's orientation [rad],
        positive intorsion (ocular counter-roll of a head tilt; 0 without).
    """

    eye: str
    rotation_vector: np.ndarray
    rotation_vector_eye: np.ndarray
    gaze: np.ndarray
    alpha: np.ndarray
    theta: np.ndarray
    torsion: np.ndarray
    primary_turn: np.ndarray
    counter_roll: np.ndarray | float = 0.0


@dataclass(frozen=True)
class BinocularOrientation:
    """Both eyes fixating one target: the orientations and the binocular angles.

    Attributes
    ----------
    target : (..., 3) the fixated point in the head frame [m].
    rule : ``"listing"`` or ``"l2"``; l2_gain : the L2 gain (0 under L1).
    left, right : the :class:`EyeOrientation` of each eye.
    vergence : (...) the angle between the lines of sight [rad].
    version : (..., 2) azimuth (towards ``+h1``) and elevation (up) of the direction
        from the head origin to the target [rad].
    distance : (...) distance of the target from the head origin [m].
    cyclovergence : (...) left intorsion plus right intorsion [rad], positive for incyclovergence.
    """

    target: np.ndarray
    rule: str
    l2_gain: float
    left: EyeOrientation
    right: EyeOrientation
    vergence: np.ndarray
    version: np.ndarray
    distance: np.ndarray
    cyclovergence: np.ndarray

    def eye(self, name: str) -> EyeOrientation:
        """The orientation of ``"left"`` or ``"right"``."""
        return getattr(self, check_eye(name))


def check_rule(rule: str) -> str:
    if rule not in RULES:
        raise InvalidInput(f"unknown torsion rule {rule!r}; expected one of {', '.join(RULES)}")
    return rule


def orient_eye(head: Head, eye: str, gaze: ArrayLike, rule: str = "listing", psi: ArrayLike = 0.0, *,
               theta_max: float = math.radians(THETA_MAX_DEG), roll: ArrayLike = 0.0) -> EyeOrientation:
    """The orientation of ``eye`` looking along ``gaze`` (head frame, (..., 3)) under ``rule``.

    Parameters
    ----------
    head : the head (only the eye's side matters here).
    eye : ``"left"`` or ``"right"``.
    gaze : lines of sight in the head frame; need not be unit.
    rule : ``"listing"`` (``psi`` must be 0) or ``"l2"``.
    psi : the temporal turn of the primary direction [rad] (``gain * vergence`` under L2).
    roll : a torsion about the line of sight added to the rule's [rad], positive intorsion
        (the ocular counter-roll of a head tilt).
    theta_max : the supported range [rad] of the eye's rotation, both about its own
        primary position and about the head's straight ahead.

    Raises
    ------
    InvalidInput
        An unknown rule, or an orientation beyond the supported range (the message names the eye).
    """
    check_eye(eye)
    check_rule(rule)
    limit = check("theta_max", math.degrees(theta_max), "theta_max") * math.pi / 180.0
    g = to_eye_frame(eye, gaze)
    g = g / np.linalg.norm(g, axis=-1, keepdims=True)
    psi = np.broadcast_to(np.asarray(psi, dtype=float), g.shape[:-1]).copy()
    if rule == "listing":
        if np.any(psi != 0):
            raise InvalidInput("the listing rule (L1) has no primary-position turn; use rule='l2' for psi != 0")
        alpha, theta = listing_from_gaze(g)
        u_eye = listing_rotvec(alpha, theta)  # exact zero torsion
    else:
        Q = primary_turn(psi)
        g_turned = np.einsum("...ji,...j->...i", Q, g)  # Q^T g
        alpha, theta = listing_from_gaze(g_turned)
        u_eye = matrix_to_rotvec(Q @ rotvec_to_matrix(listing_rotvec(alpha, theta)))
    roll = np.broadcast_to(np.asarray(roll, dtype=float), g.shape[:-1]).copy()
    if np.any(roll != 0):
        u_eye = matrix_to_rotvec(axis_angle_to_matrix(g, roll) @ rotvec_to_matrix(u_eye))
    reach = np.maximum(theta, np.linalg.norm(u_eye, axis=-1))
    bad = reach > limit + 1e-12
    if np.any(bad):
        worst = float(np.max(reach[bad]))
        raise InvalidInput(f"the {eye} eye would have to turn {fmt(round(math.degrees(worst), 6))} deg, beyond "
                           f"its supported range of {fmt(math.degrees(limit))} deg")
    return EyeOrientation(eye=eye, rotation_vector=rotvec_to_head_frame(eye, u_eye), rotation_vector_eye=u_eye,
                          gaze=to_eye_frame(eye, g), alpha=alpha, theta=theta, torsion=u_eye[..., 2].copy(),
                          primary_turn=psi, counter_roll=roll)


def fixation_orientations(head: Head, target: ArrayLike, rule: str = "listing", *,
                          l2_gain: float = L2_GAIN_DEFAULT,
                          theta_max: float = math.radians(THETA_MAX_DEG), head_tilt: float = 0.0,
                          counter_roll_gain: float = COUNTER_ROLL_GAIN) -> BinocularOrientation:
    """Both eyes' orientations when they fixate ``target`` (..., 3) [m, head frame] under ``rule``.

    Under L2 each eye's primary direction turns temporally by ``psi = l2_gain * vergence``,
    with the vergence of the target's two lines of sight.  A ``head_tilt`` [rad]
    (positive right ear down) adds ocular counter-roll against it, ``counter_roll_gain *
    head_tilt`` (:data:`eyecontrol.inverse.torsion.COUNTER_ROLL_GAIN`): on a right tilt the
    right eye intorts and the left eye extorts.
    """
    tilt = math.radians(check("head_tilt", math.degrees(float(head_tilt)), "head_tilt"))
    roll = check("counter_roll_gain", counter_roll_gain, "counter_roll_gain") * tilt
    rolls = {"left": -roll, "right": roll}
    check_rule(rule)
    gain = check("l2_gain", l2_gain, "l2_gain") if rule == "l2" else 0.0
    t = check_targets(head, target)
    sight = lines_of_sight(head, t)
    verg = vergence_angle(sight["left"], sight["right"])
    psi = gain * verg
    eyes = {eye: orient_eye(head, eye, sight[eye], rule, psi if rule == "l2" else 0.0, theta_max=theta_max,
                            roll=rolls[eye]) for eye in EYES}
    az, el, dist = version_of(t)
    return BinocularOrientation(target=t, rule=rule, l2_gain=gain, left=eyes["left"], right=eyes["right"],
                                vergence=verg, version=np.stack([az, el], -1), distance=dist,
                                cyclovergence=eyes["left"].torsion + eyes["right"].torsion)
