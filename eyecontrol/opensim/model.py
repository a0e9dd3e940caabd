"""The plant as an OpenSim 4 model: one builder for one eye, mirrored for the other.

Frames
------
The head is a massless body welded to ground and turned so that OpenSim's
ground keeps its own convention (X forward, Y up, Z to the subject's right):
the head frame's ``h1`` (the subject's left) is ground's ``-Z``, ``h2`` is
``Y`` and ``h3`` (primary gaze) is ``X``.  Every head-fixed point is given in
the head frame, so the eyes can be moved onto another model's skull by
re-welding ``head``.  Each globe turns about its centre on a GimbalJoint
(:mod:`.orbit`), whose coordinates ``eye_h1, eye_h2, eye_h3`` are the X-Y-Z
body-fixed angles about ``h1, h2, h3``; at zero the globe frame is the head
frame.

The recti
---------
Each rectus runs from an origin behind its pulley, through the pulley (a
point fixed in the head), to its insertion on the globe, wrapped on a sphere
of radius ``r``.  The plant's eq. (6) gives every rectus the moment arm
``r`` about the axis ``R c_i x p_i`` (eq. 5): the muscle is taken to follow
the great circle from its insertion towards its pulley, and its shortening
is ``r`` times the change of the angle between them (:mod:`eyecontrol.plant`).
A path wrapped on the sphere does exactly that while it touches the sphere:
its straight part then leaves the sphere on a tangent, at distance ``r``
from the centre, in the plane of the centre, the pulley and the insertion.

- ``wrap="via-point"`` (default): a via point on each pulley's direction at
  ``VIA_POINT_RADII`` r from the centre, between the pulley and the
  insertion.  The tangent from it meets the sphere ``acos(1/1.05) = 17.8``
  deg from the pulley's direction, so a rectus stays wrapped until its
  insertion comes that close to its pulley's direction: 52 deg of
  eccentricity with the paper's 55 deg insertions (``180 - 2 beta - 17.8``),
  beyond the supported 50 deg.  The model is then the plant's: moment arms
  ``r m_i`` and path-length changes equal to the plant's shortening, to
  round-off.  (A via point at 1.2 r, as first built, unwraps the agonist from
  36 deg on.)
- ``wrap="exact"``: no via point; the path goes straight from the pulley,
  at the paper's distance (``pulley_distance`` r, 2 r), to the sphere.  The
  tangent from there meets it 60 deg from the pulley's direction, so a rectus
  whose insertion comes nearer leaves the sphere, and its moment arm
  ``|x x p| / |p - x|`` falls below ``r``: from 10 deg of horizontal
  eccentricity on for the agonist.  This is what exact wrapping around
  pulleys at that distance gives; eq. (6) does not model it.

Insertions sit ``INSERTION_LIFT`` (relative) outside the sphere, because
OpenSim wraps a segment only when both its ends lie outside the sphere; the
short tangent from the insertion to the sphere keeps its length and its
angle, so lengths change exactly as on the sphere and the moment arm stays
``r``.

Actuators
---------
- ``"path-actuator"`` (default): a PathActuator per rectus with optimal
  force 1 N, so the control is the tension [N] (``eyecontrol simulate
  --forces``), bounded by ``[0, N_MAX]``.
- ``"degroote"``: the linear muscle of eqs. (13) and (15) (``eyecontrol
  simulate --drives``): a DeGrooteFregly2016Muscle with a rigid tendon,
  flattened force-length and force-velocity curves and no passive fibre
  force, whose tension is its active state ``F = a f_max``, plus an
  ExpressionBasedPathForce on the same path for ``K_LT`` and the
  agonist/antagonist viscosity.  The control is ``N / f_max``.  DeGroote's
  activation, ``da/dt = (e - a) [w / (tau_a z) + (1 - w) z / tau_d]`` with
  ``z = 0.5 + 1.5 a`` and ``w = (1 + tanh(b (e - a))) / 2``, has eq. (15)'s
  form but a time constant that depends on ``a``.  With ``f_max =
  DEGROOTE_MAX_FORCE_N`` (far above the plant's tensions, so ``z`` stays near
  0.5), time constants ``2 tau_act`` and ``tau_deact / 2``, and ``b = f_max /
  ACTIVATION_BLEND_N``, it is eq. (15) with the plant's own blend and with
  time constants ``tau_act (1 + 3 a)`` on the rise and ``tau_deact / (1 + 3 a)``
  on the fall: within ``3 F / f_max``, 0.3 % per newton of active state.
  The muscle computes its time constants once per process (OpenSim 4.6 keeps
  them in function-static variables), so every DeGroote model in one process
  must share them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..geometry import MUSCLES, insertion_points, pulley_points
from ..inverse import closed_form_forces
from ..limits import check
from ..muscles import ACTIVATION_BLEND_N, VISCOSITY_BLEND_M_S
from ..params import PlantParams
from ..saccade.ocp import N_MAX
from .orbit import damper_layout, elastic_moment_expressions

__all__ = [
    "ACTUATORS",
    "WRAPS",
    "DEFAULT_IPD_M",
    "VIA_POINT_RADII",
    "INSERTION_LIFT",
    "DEGROOTE_MAX_FORCE_N",
    "MIRROR",
    "COORDINATES",
    "EyeLayout",
    "eye_layout",
    "eye_prefixes",
    "rectus_name",
    "model_spec",
]

ACTUATORS = ("path-actuator", "degroote")
WRAPS = ("via-point", "exact")
DEFAULT_IPD_M = 0.063  # adult mean interpupillary distance (Dodgson 2004)
VIA_POINT_RADII = 1.05  # keeps every rectus wrapped to 52 deg of eccentricity (module docstring)
INSERTION_LIFT = 1e-6  # insertions at (1 + lift) r: just outside the wrapping sphere
DEGROOTE_MAX_FORCE_N = 1000.0  # f_max: active states below 5 N give z within 1.5 % of 0.5
# Curves flat to ~1e-6 over the plant's range: normalised lengths change by < 0.3 and speeds stay
# below 1 m/s, so the force-length argument moves by < 3e-7 and the force-velocity one by < 3e-5.
FLAT_CURVES = 1e6
ORIGIN_BEHIND_PULLEY_M = 0.040  # the muscle belly behind the pulley (Miller and Robinson 1984)
COORDINATE_RANGE_RAD = math.radians(80.0)  # the plant's geometry holds to 80 deg (simulate.MAX_THETA)
MIRROR = np.diag([-1.0, 1.0, 1.0])  # the mid-sagittal reflection S: left eye <-> right eye
COORDINATES = ("eye_h1", "eye_h2", "eye_h3")
GRAVITY_M_S2 = 9.80665
HEAD_ORIENTATION = (0.0, math.pi / 2, 0.0)  # X-Y-Z body-fixed: h1 -> -Z, h2 -> Y, h3 -> X of ground


def rectus_name(muscle: str, prefix: str = "") -> str:
    """Name of a rectus in the model: ``lateral_rectus``, ``left_lateral_rectus``, ..."""
    return f"{prefix}{muscle}_rectus"


def eye_prefixes(binocular: bool) -> dict[str, str]:
    """The eyes of a model and their name prefixes: ``{"left": ""}`` or ``{"left": "left_", "right": "right_"}``."""
    return {"left": "left_", "right": "right_"} if binocular else {"left": ""}


@dataclass(frozen=True)
class EyeLayout:
    """Every point of one eye [m]: globe-fixed ones from the globe's centre, head-fixed ones in the head frame.

    Attributes
    ----------
    centre : (3,) the globe's centre in the head frame.
    insertions : (4, 3) insertions on the globe, from its centre (at primary position).
    pulleys, origins : (4, 3) head-fixed pulleys and origins.
    vias : (4, 3) head-fixed via points, or None for exact wrapping.
    damper_globe, damper_head : (9, 3) the orbit dampers' anchors (globe-fixed; head frame).
    damper_coefficient : the dampers' ``c`` [N s/m^3].
    """

    centre: np.ndarray
    insertions: np.ndarray
    pulleys: np.ndarray
    origins: np.ndarray
    vias: np.ndarray | None
    damper_globe: np.ndarray
    damper_head: np.ndarray
    damper_coefficient: float


def eye_layout(params: PlantParams, *, wrap: str = "via-point", mirror: bool = False,
               centre: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0)) -> EyeLayout:
    """The points of the paper's (left) eye, or with ``mirror`` of its image under ``S = diag(-1, 1, 1)``.

    The numbers come from :func:`eyecontrol.geometry.insertion_points` and
    :func:`eyecontrol.geometry.pulley_points`; ``S`` is applied to every
    point before it is shifted to ``centre``.

    Raises
    ------
    InvalidInput
        An unknown ``wrap``, or a pulley too close to the globe for the path
        (inside ``VIA_POINT_RADII`` r for the via-point model, inside the
        sphere for exact wrapping).
    """
    if wrap not in WRAPS:
        raise InvalidInput(f"unknown wrapping {wrap!r}; expected one of {', '.join(WRAPS)}")
    r = params.radius
    pulleys = pulley_points(params)
    dist = np.linalg.norm(pulleys, axis=1)
    least = VIA_POINT_RADII * r if wrap == "via-point" else r * (1.0 + INSERTION_LIFT)
    if np.any(dist <= least):
        raise InvalidInput(f"every pulley must lie more than {least * 1e3:.4g} mm from the globe's centre for "
                           f"{wrap} wrapping, got {np.round(dist * 1e3, 4).tolist()} mm")
    direction = pulleys / dist[:, None]
    S = MIRROR if mirror else np.eye(3)
    c = np.asarray(centre, dtype=float)
    globe, head, coef = damper_layout(params.B, r)
    return EyeLayout(
        centre=c,
        insertions=(1.0 + INSERTION_LIFT) * r * insertion_points(params) @ S,
        pulleys=c + pulleys @ S,
        origins=c + (pulleys + ORIGIN_BEHIND_PULLEY_M * direction) @ S,
        vias=c + VIA_POINT_RADII * r * direction @ S if wrap == "via-point" else None,
        damper_globe=globe @ S,
        damper_head=c + head @ S,
        damper_coefficient=coef,
    )


def _eye_spec(params: PlantParams, layout: EyeLayout, side: str, prefix: str, actuator: str) -> dict:
    mx, my, mz = elastic_moment_expressions(params.K)
    dampers = [{"name": f"{prefix}orbit_viscosity_{k + 1}", "globe_point": g.tolist(), "head_point": h.tolist(),
                "expression": f"{layout.damper_coefficient!r}*d*d*ddot"}
               for k, (g, h) in enumerate(zip(layout.damper_globe, layout.damper_head))]
    hold = closed_form_forces(0.0, 0.0, params).forces  # drives that hold primary position at rest
    recti = []
    for i, muscle in enumerate(MUSCLES):
        name = rectus_name(muscle, prefix)
        points = [["origin", "head", layout.origins[i].tolist()], ["pulley", "head", layout.pulleys[i].tolist()]]
        if layout.vias is not None:
            points.append(["via", "head", layout.vias[i].tolist()])
        points.append(["insertion", "globe", layout.insertions[i].tolist()])
        rectus = {"muscle": muscle, "name": name, "path_name": name, "points": points}
        if actuator == "degroote":
            rectus["default_activation"] = float(hold[i]) / DEGROOTE_MAX_FORCE_N
            rectus["passive"] = {"name": f"{name}_passive", "expression": _passive_expression(params)}
        recti.append(rectus)
    return {
        "side": side,
        "prefix": prefix,
        "globe": f"{prefix}globe",
        "joint": f"{prefix}eye",
        "coordinates": [f"{prefix}{c}" for c in COORDINATES],
        "coordinate_range": COORDINATE_RANGE_RAD,
        "centre": layout.centre.tolist(),
        "mass": params.mass,
        "inertia": params.J,
        "radius": params.radius,
        "sphere": f"{prefix}globe_surface",
        "elasticity": {"name": f"{prefix}orbit_elasticity", "moments": [mx, my, mz]},
        "dampers": dampers,
        "recti": recti,
    }


def _actuator_spec(params: PlantParams, actuator: str) -> dict:
    if actuator == "path-actuator":
        return {"type": actuator, "optimal_force": 1.0, "min_control": 0.0, "max_control": N_MAX}
    lin = params.linear
    properties = {
        "max_isometric_force": DEGROOTE_MAX_FORCE_N,
        "optimal_fiber_length": ORIGIN_BEHIND_PULLEY_M,
        "max_contraction_velocity": FLAT_CURVES,
        "active_force_width_scale": FLAT_CURVES,
        "pennation_angle_at_optimal": 0.0,
        "ignore_tendon_compliance": True,
        "ignore_passive_fiber_force": True,
        "fiber_damping": 0.0,
        # z = 0.5 + 1.5 a stays near 0.5, so these give eq. (15)'s tau_act and tau_deact
        "activation_time_constant": 2.0 * lin.tau_act,
        "deactivation_time_constant": 0.5 * lin.tau_deact,
        "activation_dynamics_smoothing": DEGROOTE_MAX_FORCE_N / ACTIVATION_BLEND_N,
    }
    return {"type": actuator, "min_control": 0.0, "max_control": N_MAX / DEGROOTE_MAX_FORCE_N,
            "properties": properties}


def _passive_expression(params: PlantParams) -> str:
    """Eq. (13)'s passive part as a path tension: ``-K_LT s - B(s') s'`` with ``s = -stretch``, ``s' = -ldot``."""
    lin = params.linear
    agonist = f"0.5*(1+tanh(-ldot/{VISCOSITY_BLEND_M_S!r}))"  # 1 while the muscle shortens
    return f"{lin.K_LT!r}*s+({lin.B_ANT!r}+{lin.B_AG - lin.B_ANT!r}*{agonist})*ldot"


def model_spec(params: PlantParams | None = None, *, actuator: str = "path-actuator", wrap: str = "via-point",
               binocular: bool = False, ipd: float = DEFAULT_IPD_M) -> dict:
    """The OpenSim model of the plant (see the module docstring) as plain data, for the OpenSim worker.

    Parameters
    ----------
    params : plant parameters; the paper's preset by default.
    actuator : "path-actuator" (control = tension [N]) or "degroote" (control = drive / f_max).
    wrap : "via-point" (the plant's constant moment arm) or "exact" (pulleys at the paper's distance).
    binocular : two eyes, the paper's left eye at ``+ipd/2`` on ``h1`` and its mirror image at
        ``-ipd/2``; names then carry ``left_`` and ``right_``.
    ipd : interpupillary distance [m], in ``limits.RANGES["ipd"]``.

    Returns
    -------
    dict
        JSON-ready: ``name``, ``gravity``, ``head``, ``head_joint``, ``head_orientation``,
        ``actuator`` (type, control bounds, DeGroote properties) and ``eyes``, one entry per
        eye with its names, centre, inertia, radius, the orbit's force expressions and
        anchors, and per rectus its path points ``[label, frame, xyz]`` (frame ``head`` or
        ``globe``, metres in that frame).

    Raises
    ------
    InvalidInput
        An unknown actuator or wrapping, an IPD out of range, a pulley too close to the globe.
    """
    params = params or PlantParams.paper()
    if actuator not in ACTUATORS:
        raise InvalidInput(f"unknown actuator {actuator!r}; expected one of {', '.join(ACTUATORS)}")
    half = 0.5 * check("ipd", ipd, "ipd")
    prefixes = eye_prefixes(binocular)
    eyes = [_eye_spec(params, eye_layout(params, wrap=wrap, centre=(half if binocular else 0.0, 0.0, 0.0)),
                      "left", prefixes["left"], actuator)]
    if binocular:
        eyes.append(_eye_spec(params, eye_layout(params, wrap=wrap, mirror=True, centre=(-half, 0.0, 0.0)),
                              "right", prefixes["right"], actuator))
    return {
        "name": f"eyecontrol_{'binocular' if binocular else 'eye'}_{actuator}_{wrap}",
        "gravity": [0.0, -GRAVITY_M_S2, 0.0],
        "head": "head",
        "head_joint": "head_to_ground",
        "head_orientation": list(HEAD_ORIENTATION),
        "wrap": wrap,
        "actuator": _actuator_spec(params, actuator),
        "eyes": eyes,
    }
