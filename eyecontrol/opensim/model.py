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
frame.  A reader that maps the file's points back into eyecontrol's eye frame
takes them through the head's weld to ground first (``(h1, h2, h3) -> (-Z, Y,
X)``), then maps OpenSim's frame as :func:`eyecontrol.presets.opensim_to_eye_frame`
does for a left eye (for a ``right_`` eye, a right one): that gives back the
plant's points to round-off.

The muscles
-----------
Every muscle of the plant (``params.muscles``, in its order) is one path,
named by its anatomical name (``lateral_rectus``, ..., ``superior_oblique``;
``left_`` and ``right_`` in front with two eyes).  It runs from its origin
(``params.origins``, else ``ORIGIN_BEHIND_PULLEY_M`` behind its pulley on the
pulley's ray) through its pulley (:func:`eyecontrol.geometry.pulley_points`,
fixed in the head; for the superior oblique, the trochlea) to its insertion
on the globe, and its last segment wraps on a sphere of radius ``r`` centred
on the globe.  How the last segment is laid out depends on the plant's
``path`` (:mod:`eyecontrol.paths`).

The paper's ``"arc"`` paths: eq. (6) gives every muscle the moment arm
``r`` about the axis ``R c_i x p_i`` (eq. 5): the muscle is taken to follow
the great circle from its insertion towards its pulley, and its shortening
is ``r`` times the change of the angle between them (:mod:`eyecontrol.plant`).
A path wrapped on the sphere does exactly that while it touches the sphere:
its straight part then leaves the sphere on a tangent, at distance ``r``
from the centre, in the plane of the centre, the pulley and the insertion.

- ``wrap="via-point"`` (the default for ``"arc"`` plants): a via point on
  each pulley's direction at ``VIA_POINT_RADII`` r from the centre, between
  the pulley and the insertion.  The tangent from it meets the sphere
  ``acos(1/1.05) = 17.8`` deg from the pulley's direction, so a rectus stays
  wrapped until its insertion comes that close to its pulley's direction: 52
  deg of eccentricity with the paper's 55 deg insertions (``180 - 2 beta -
  17.8``), beyond the supported 50 deg.  The model is then the plant's:
  moment arms ``r m_i`` and path-length changes equal to the plant's
  shortening, to round-off.  (A via point at 1.2 r, as first built, unwraps
  the agonist from 36 deg on.)
- ``wrap="exact"``: no via point; the path goes straight from the pulley,
  at the paper's distance (``pulley_distance`` r, 2 r), to the sphere.  The
  tangent from there meets it 60 deg from the pulley's direction, so a rectus
  whose insertion comes nearer leaves the sphere, and its moment arm
  ``|x x p| / |p - x|`` falls below ``r``: from 10 deg of horizontal
  eccentricity on for the agonist.  This is what exact wrapping around
  pulleys at that distance gives; eq. (6) does not model it.

``"wrap"`` plants (an OpenSim wrap sphere, e.g. ``preset("upat")``) are
exported as they are: ``wrap="exact"`` (their only, and default, layout), the
plant's own origins, pulleys and insertions ``insertion_radii[i] c_i``, no via
point.  OpenSim's wrap sphere then computes :mod:`eyecontrol.paths`' ``"wrap"``
path: straight where the segment from the pulley to the insertion misses the
sphere, two tangents and an arc where it would cut it.

An insertion at the sphere (``rho_i < (1 + INSERTION_LIFT) r``, as the
paper's, all at ``r``) is lifted to ``INSERTION_LIFT`` (relative) outside it,
because OpenSim wraps a segment only when both its ends lie outside the
sphere; the short tangent from the insertion to the sphere keeps its length
and its angle, so lengths change exactly as on the sphere and the moment arm
stays ``r``.  Insertions already outside (UPAT's lie 12.01 to 13.02 mm from
the centre of its 12 mm sphere) are written where the plant has them.

Actuators
---------
- ``"path-actuator"`` (default): a PathActuator per muscle with optimal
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

  A plant that gives its muscles' strengths (``params.f_max``, as UPAT's)
  has them as each muscle's ``max_isometric_force``, with control bounds
  ``[0, min(1, N_MAX / f_max)]`` and ``b = f_max / ACTIVATION_BLEND_N``; its
  ``l_opt`` and ``tendon_slack``, where given, are the muscles' optimal fibre
  and tendon slack lengths (with the flattened curves they change no force).
  The tension is still ``a f_max``, but with ``f_max`` of the order of the
  tensions ``z`` no longer stays near 0.5, so the time constants depart from
  eq. (15)'s by up to the factor ``1 + 3 a``.  Primary position is held at
  rest by the paper's closed form for its recti, else by the least-effort
  tensions about the resting tone ``REST_TONE_N`` (0.05 N,
  :func:`eyecontrol.inverse.pulley_forces`), the muscles' default activations.

The orbit
---------
:mod:`.orbit`'s exact ``K u`` and ``B omega``; with a cubic stiffness
(``params.K3 > 0``, UPAT's) the bushing's moments are
``(K + K3 |u|^2) W(q)^T u``, the generalised forces of the potential
``K |u|^2 / 2 + K3 |u|^4 / 4`` (:func:`elastic_moments`), so the torque is
``-(K + K3 |u|^2) u`` (:func:`eyecontrol.paths.elastic_torque`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..geometry import insertion_points, pulley_points
from ..inverse import closed_form_forces, pulley_forces
from ..limits import check
from ..muscles import ACTIVATION_BLEND_N, VISCOSITY_BLEND_M_S
from ..names import RECTI
from ..params import PlantParams
from ..saccade.holding import REST_TONE_N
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
    "muscle_name",
    "default_wrap",
    "elastic_moments",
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
# tr R of R = Rx(a) Ry(b) Rz(c), the gimbal's matrix (orbit.gimbal_matrix), in the bushing's angles
_TRACE = ("(cos(theta_y)*cos(theta_z)+cos(theta_x)*cos(theta_z)-sin(theta_x)*sin(theta_y)*sin(theta_z)"
          "+cos(theta_x)*cos(theta_y))")


def rectus_name(muscle: str, prefix: str = "") -> str:
    """Name of a rectus in the model from its short name: ``lateral_rectus``, ``left_lateral_rectus``, ..."""
    return f"{prefix}{muscle}_rectus"


def muscle_name(muscle: str, prefix: str = "") -> str:
    """Name of a muscle in the model from its anatomical name: ``superior_oblique``, ``left_superior_oblique``, ..."""
    return f"{prefix}{muscle}"


def eye_prefixes(binocular: bool) -> dict[str, str]:
    """The eyes of a model and their name prefixes: ``{"left": ""}`` or ``{"left": "left_", "right": "right_"}``."""
    return {"left": "left_", "right": "right_"} if binocular else {"left": ""}


def default_wrap(params: PlantParams) -> str:
    """The layout of a plant's paths: ``"via-point"`` for the paper's ``"arc"`` paths, ``"exact"`` for ``"wrap"``."""
    return "via-point" if params.path == "arc" else "exact"


def elastic_moments(K: float, K3: float = 0.0) -> tuple[str, str, str]:
    """The bushing's moments ``(K + K3 |u|^2) W(q)^T u`` [N m] in ``theta_x, theta_y, theta_z``.

    With ``K3 = 0`` these are :func:`.orbit.elastic_moment_expressions` to
    the character.  Otherwise ``|u|^2 = phi^2`` with ``phi = 2 atan(sqrt((3 -
    tr R) / (1 + tr R)))`` (``tan^2(phi/2) = (1 - cos phi) / (1 + cos phi)``
    and ``tr R = 1 + 2 cos phi``); the ``abs`` keeps the root real where
    round-off takes ``tr R`` a hair above 3 at primary position.  Only ``+ - *
    /``, ``sin``, ``cos``, ``atan``, ``sqrt`` and ``abs``: Lepton and Python
    read them alike.
    """
    if K3 == 0.0:
        return elastic_moment_expressions(K)
    half = f"atan(sqrt(abs(3-{_TRACE})/(1+{_TRACE})))"  # phi / 2
    stiffness = f"({K!r}+{K3!r}*4*{half}*{half})"
    return tuple(f"{stiffness}*{unit}" for unit in elastic_moment_expressions(1.0))  # type: ignore[return-value]


@dataclass(frozen=True)
class EyeLayout:
    """Every point of one eye [m]: globe-fixed ones from the globe's centre, head-fixed ones in the head frame.

    Attributes
    ----------
    centre : (3,) the globe's centre in the head frame.
    insertions : (N, 3) insertions on the globe, from its centre (at primary position), muscles in
        ``params.muscles``' order.
    pulleys, origins : (N, 3) head-fixed pulleys and origins.
    vias : (N, 3) head-fixed via points, or None for exact wrapping.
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


def _check_wrap(params: PlantParams, wrap: str | None) -> str:
    wrap = default_wrap(params) if wrap is None else wrap
    if wrap not in WRAPS:
        raise InvalidInput(f"unknown wrapping {wrap!r}; expected one of {', '.join(WRAPS)}")
    if wrap == "via-point" and params.path != "arc":
        raise InvalidInput(f"the via point models the paper's great-circle ('arc') paths; this plant's paths are "
                           f"{params.path!r}, exported as they are with exact wrapping (wrap 'exact', its default)")
    return wrap


def eye_layout(params: PlantParams, *, wrap: str | None = None, mirror: bool = False,
               centre: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0)) -> EyeLayout:
    """The points of the plant's (left) eye, or with ``mirror`` of its image under ``S = diag(-1, 1, 1)``.

    The numbers come from :func:`eyecontrol.geometry.insertion_points`,
    :func:`eyecontrol.geometry.pulley_points`, ``params.insertion_radii`` and
    ``params.origins`` (module docstring); ``S`` is applied to every point
    before it is shifted to ``centre``.  ``wrap`` is :func:`default_wrap`'s by
    default.

    Raises
    ------
    InvalidInput
        An unknown ``wrap``, a via point for a ``"wrap"`` plant, or a pulley
        too close to the globe for the path (inside ``VIA_POINT_RADII`` r for
        the via-point model, inside the sphere for exact wrapping).
    """
    wrap = _check_wrap(params, wrap)
    r = params.radius
    pulleys = pulley_points(params)
    dist = np.linalg.norm(pulleys, axis=1)
    least = VIA_POINT_RADII * r if wrap == "via-point" else r * (1.0 + INSERTION_LIFT)
    if np.any(dist <= least):
        raise InvalidInput(f"every pulley must lie more than {least * 1e3:.4g} mm from the globe's centre for "
                           f"{wrap} wrapping, got {np.round(dist * 1e3, 4).tolist()} mm")
    direction = pulleys / dist[:, None]
    lifted = (1.0 + INSERTION_LIFT) * r
    rho = [r] * params.n_muscles if params.insertion_radii is None else params.insertion_radii
    radii = np.array([d if d >= lifted else lifted for d in rho])  # only insertions at the sphere are lifted
    origins = pulleys + ORIGIN_BEHIND_PULLEY_M * direction if params.origins is None \
        else np.array(params.origins, dtype=float)
    S = MIRROR if mirror else np.eye(3)
    c = np.asarray(centre, dtype=float)
    globe, head, coef = damper_layout(params.B, r)
    return EyeLayout(
        centre=c,
        insertions=radii[:, None] * insertion_points(params) @ S,
        pulleys=c + pulleys @ S,
        origins=c + origins @ S,
        vias=c + VIA_POINT_RADII * r * direction @ S if wrap == "via-point" else None,
        damper_globe=globe @ S,
        damper_head=c + head @ S,
        damper_coefficient=coef,
    )


def _holding_forces(params: PlantParams) -> np.ndarray:
    """Tensions [N] that hold primary position at rest: the paper's closed form, else the least-effort ones
    about the resting tone (a DeGroote muscle's default activation must be positive: OpenSim 4.6 crashes
    initialising one at zero)."""
    if params.is_paper_set:
        return closed_form_forces(0.0, 0.0, params).forces
    return np.asarray(pulley_forces(np.zeros(3), params, tone=REST_TONE_N).forces, dtype=float)


def _degroote_overrides(params: PlantParams, i: int) -> tuple[dict, float, float]:
    """Muscle ``i``'s own DeGroote properties, its ``f_max`` [N] and its control ceiling (module docstring)."""
    props: dict = {}
    f_max = DEGROOTE_MAX_FORCE_N
    if params.f_max is not None:
        f_max = params.f_max[i]
        props["max_isometric_force"] = f_max
        props["activation_dynamics_smoothing"] = f_max / ACTIVATION_BLEND_N
    if params.l_opt is not None:
        props["optimal_fiber_length"] = params.l_opt[i]
    if params.tendon_slack is not None:
        props["tendon_slack_length"] = params.tendon_slack[i]
    return props, f_max, min(1.0, N_MAX / f_max)


def _eye_spec(params: PlantParams, layout: EyeLayout, side: str, prefix: str, actuator: str) -> dict:
    mx, my, mz = elastic_moments(params.K, params.K3)
    dampers = [{"name": f"{prefix}orbit_viscosity_{k + 1}", "globe_point": g.tolist(), "head_point": h.tolist(),
                "expression": f"{layout.damper_coefficient!r}*d*d*ddot"}
               for k, (g, h) in enumerate(zip(layout.damper_globe, layout.damper_head))]
    hold = _holding_forces(params) if actuator == "degroote" else None  # drives that hold primary position
    paper_recti = params.muscles == RECTI
    muscles = []
    for i, muscle in enumerate(params.muscles):
        name = muscle_name(muscle, prefix)  # the recti's as rectus_name(MUSCLES[i], prefix) always had them
        points = [["origin", "head", layout.origins[i].tolist()], ["pulley", "head", layout.pulleys[i].tolist()]]
        if layout.vias is not None:
            points.append(["via", "head", layout.vias[i].tolist()])
        points.append(["insertion", "globe", layout.insertions[i].tolist()])
        entry = {"muscle": muscle, "name": name, "path_name": name, "points": points}
        if actuator == "degroote":
            props, f_max, ceiling = _degroote_overrides(params, i)
            entry["default_activation"] = float(hold[i]) / f_max
            if props:
                entry["properties"] = props
                entry["max_control"] = ceiling
            entry["passive"] = {"name": f"{name}_passive", "expression": _passive_expression(params)}
        muscles.append(entry)
    eye = {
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
        "muscles": muscles,
    }
    if paper_recti:
        eye["recti"] = muscles  # the four-recti key that analysis, forward and moco read
    return eye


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


def model_spec(params: PlantParams | None = None, *, actuator: str = "path-actuator", wrap: str | None = None,
               binocular: bool = False, ipd: float = DEFAULT_IPD_M) -> dict:
    """The OpenSim model of the plant (see the module docstring) as plain data, for the OpenSim worker.

    Parameters
    ----------
    params : plant parameters, any muscles; the paper's preset by default.
    actuator : "path-actuator" (control = tension [N]) or "degroote" (control = drive / f_max).
    wrap : "via-point" (the plant's constant moment arm) or "exact" (pulleys at the paper's distance)
        for the paper's ``"arc"`` paths; "exact" for ``"wrap"`` plants.  :func:`default_wrap`'s by default.
    binocular : two eyes, the plant's left eye at ``+ipd/2`` on ``h1`` and its mirror image at
        ``-ipd/2``; names then carry ``left_`` and ``right_``.
    ipd : interpupillary distance [m], in ``limits.RANGES["ipd"]``.

    Returns
    -------
    dict
        JSON-ready: ``name``, ``gravity``, ``head``, ``head_joint``, ``head_orientation``, ``wrap``,
        ``actuator`` (type, control bounds, DeGroote properties) and ``eyes``, one entry per
        eye with its names, centre, inertia, radius, the orbit's force expressions and
        anchors, and ``muscles``: per muscle its anatomical name (``muscle``), its name in the
        model, its path points ``[label, frame, xyz]`` (frame ``head`` or ``globe``, metres in
        that frame) and, for DeGroote muscles, its default activation, its own ``properties``
        and ``max_control`` where the plant gives its strength, and its passive path force.  An
        eye of the paper's four recti has the same list as ``recti`` too.

    Raises
    ------
    InvalidInput
        An unknown actuator or wrapping, a via point for a ``"wrap"`` plant, an IPD out of range,
        a pulley too close to the globe.
    """
    params = params or PlantParams.paper()
    if actuator not in ACTUATORS:
        raise InvalidInput(f"unknown actuator {actuator!r}; expected one of {', '.join(ACTUATORS)}")
    wrap = _check_wrap(params, wrap)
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
