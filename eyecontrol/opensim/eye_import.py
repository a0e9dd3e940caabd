"""An OpenSim eye model as an eyecontrol plant: ``eyecontrol import-osim`` (no OpenSim needed).

:func:`plant_from_osim` reads the file with :func:`.osim_reader.read_osim`
and maps it as :mod:`eyecontrol.presets` maps the UPAT model, so that both
the UPAT file and what ``eyecontrol export-osim`` writes come back as their
plants:

- **The eye** is the child body of the eye joint; its centre is the joint's
  centre, and every point is taken relative to it.  The joint's parent may
  be ground or a body welded to it (the exporter's ``head``).
- **Fixed points** (origins, pulleys or the trochlea) are those in ground or
  in a body welded to it by a ``WeldJoint``, taken to ground through the
  weld's frames.  Its frames may be translated, or turned by quarter turns:
  those only relabel the axes (the exporter's head frame is eyecontrol's
  ``h1, h2, h3`` so that ground keeps OpenSim's); any other turn would tilt
  the plant in ground, whose axes are taken as the eye's.
- **Each muscle**'s first path point is its origin, its last fixed point
  before the insertion its effective origin (its pulley; the exporter's via
  point where it has one), its last point on the eye its insertion.  A path
  of two points pulls from its origin.
- **The globe** is the wrap sphere that the paths wrap on, centred on the eye;
  the paths are eyecontrol's ``"wrap"`` paths on it (:mod:`eyecontrol.paths`).
- **The orbit**, ``-(K + K3 |u|^2) u - B omega``, in either of two forms:

  - one ``ExpressionBasedCoordinateForce`` per rotational coordinate of the
    eye joint, each ``-K q - K3 q^3 - B qdot`` with the same numbers (UPAT's);
  - the exporter's exact form (:mod:`.orbit`): an
    ``ExpressionBasedBushingForce`` on the eye joint's frames whose moments are
    the generalised forces ``(K + K3 |u|^2) W(q)^T u``, plus
    ``ExpressionBasedPointToPointForce`` dampers of tension ``c d^2 d'``
    between the globe and fixed points, whose torque must be ``-B omega`` at
    every orientation.  Lepton expressions cannot be matched symbolically, so
    both are checked at sampled orientations (to 1e-9); ``K`` and ``K3`` are
    then the numbers the file writes, not a fit's round-off.

- **The frame**: OpenSim's x anterior, y up, z right, by
  :func:`eyecontrol.presets.opensim_to_eye_frame` for the model's side.
- **Names**: ``r_Lateral_Rectus`` and the like become the anatomical names;
  the six muscles are put in eyecontrol's order (the recti as in Figure 11,
  then the obliques).

Anything the mapping cannot take (no eye joint, a muscle with no path, a path
point on a body that is not fixed, a rotated joint frame, a weld turned other
than by quarter turns, a tissue law or a damper of another form, two orbits)
raises :class:`.osim_reader.OsimError`, naming the element.
"""

from __future__ import annotations

import ast
import math
import os
import re
import xml.etree.ElementTree as ET

import numpy as np

from ..names import SIX_MUSCLES, canonical_name
from ..params import PlantParams
from ..presets import opensim_to_eye_frame, plant_from_points
from .orbit import gimbal_matrix, gimbal_rates
from .osim_reader import Joint, Muscle, OsimError, OsimModel, _xyz_body_fixed, read_osim

__all__ = ["plant_from_osim", "tissue_coefficients", "muscle_name", "model_side"]

_SIDE_PREFIX = re.compile(r"^(r|l|right|left)[_\s-]+", re.IGNORECASE)
_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name, ast.Add, ast.Sub, ast.Mult, ast.Div,
            ast.Pow, ast.BitXor, ast.USub, ast.UAdd, ast.Load)


def muscle_name(name: str) -> str:
    """The anatomical name of an OpenSim muscle name (``r_Superior_Oblique`` -> ``superior_oblique``)."""
    return canonical_name(_SIDE_PREFIX.sub("", name.strip()))


def model_side(model: OsimModel, joint: Joint) -> str | None:
    """``"right"`` or ``"left"`` from the eye body's or joint's name (``r_eye``, ``Right_Eye_Joint``), else None."""
    for name in (joint.child, joint.name):
        m = _SIDE_PREFIX.match(name + "_")
        if m:
            return "right" if m.group(1).lower().startswith("r") else "left"
    return None


def _polynomial(node: ast.AST, what: str) -> dict[str, float]:
    """``{monomial: coefficient}`` of a sum of products (monomials ``""``, ``"q"``, ``"q3"``, ``"qdot"``)."""
    if isinstance(node, ast.Expression):
        return _polynomial(node.body, what)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return {"": float(node.value)}
    if isinstance(node, ast.Name) and node.id in ("q", "qdot"):
        return {node.id: 1.0}
    if isinstance(node, ast.UnaryOp):
        inner = _polynomial(node.operand, what)
        return {k: -v for k, v in inner.items()} if isinstance(node.op, ast.USub) else inner
    if isinstance(node, ast.BinOp):
        a, b = _polynomial(node.left, what), _polynomial(node.right, what)
        if isinstance(node.op, (ast.Add, ast.Sub)):
            sign = 1.0 if isinstance(node.op, ast.Add) else -1.0
            out = dict(a)
            for k, v in b.items():
                out[k] = out.get(k, 0.0) + sign * v
            return out
        if isinstance(node.op, (ast.Pow, ast.BitXor)) and set(a) == {"q"} and set(b) == {""} and b[""] == 3:
            return {"q3": a["q"] ** 3}
        if isinstance(node.op, ast.Mult) and (set(a) == {""} or set(b) == {""}):
            c, p = (a[""], b) if set(a) == {""} else (b[""], a)
            return {k: c * v for k, v in p.items()}  # constants multiply left to right, as written
        if isinstance(node.op, ast.Div) and set(b) == {""}:
            return {k: v / b[""] for k, v in a.items()}
    raise OsimError(f"{what}: the tissue expression is not of the form -K*q - K3*q^3 - B*qdot")


def tissue_coefficients(expression: str, what: str) -> tuple[float, float, float]:
    """``(K, K3, B)`` of an ``ExpressionBasedCoordinateForce`` expression ``-K*q - K3*q^3 - B*qdot``."""
    try:
        tree = ast.parse(expression.replace("^", "**"), mode="eval")
    except SyntaxError:
        raise OsimError(f"{what}: cannot read the expression {expression!r}") from None
    if not all(isinstance(n, _ALLOWED) for n in ast.walk(tree)):
        raise OsimError(f"{what}: the expression {expression!r} has terms other than q, q^3 and qdot")
    poly = _polynomial(tree, what)
    if set(poly) - {"q", "q3", "qdot"} or poly.get("", 0.0) != 0.0:
        raise OsimError(f"{what}: the expression {expression!r} has terms other than q, q^3 and qdot")
    K, K3, B = (-poly.get(k, 0.0) for k in ("q", "q3", "qdot"))
    if K <= 0 or K3 < 0 or B <= 0:
        raise OsimError(f"{what}: the tissue must be stiff and damped (K > 0, K3 >= 0, B > 0), got K = {K:g}, "
                        f"K3 = {K3:g}, B = {B:g}")
    return K, K3, B


def _orbit(model: OsimModel, joint: Joint) -> tuple[float, float, float]:
    rotational = {c.name for c in joint.coordinates if c.motion_type in ("rotational", "coupled")}
    found: dict[str, tuple[float, float, float]] = {}
    for force in model.other_forces:
        if force.type != "ExpressionBasedCoordinateForce":
            continue
        text = model.other_force_text.get(force.name, {})
        if text.get("coordinate") in rotational:
            what = f"ExpressionBasedCoordinateForce {force.name!r}"
            found[text["coordinate"]] = tissue_coefficients(text.get("expression", ""), what)
    missing = sorted(rotational - set(found))
    if missing:
        raise OsimError(f"{model.source}: no ExpressionBasedCoordinateForce acts on the eye coordinate "
                        f"{missing[0]!r} of Joint {joint.name!r}; eyecontrol needs the orbit's tissue law")
    laws = set(found.values())
    if len(laws) != 1:
        raise OsimError(f"{model.source}: the eye coordinates of Joint {joint.name!r} have different tissue laws "
                        f"{sorted(laws)}; eyecontrol's orbit is isotropic")
    return laws.pop()


# --------------------------------------------------------------------------- bodies fixed in the orbit

# A weld turned by quarter turns has entries within round-off of -1, 0 and 1 (pi/2 has no exact double).
_QUARTER_TURN_TOL = 1e-12
# The orbit's forces must give the isotropic law to this relative tolerance (they are sampled, not read
# symbolically); the exporter's agree to ~1e-15.
_LAW_REL = 1e-9
_SAMPLES = 32


def _rotation(angles: tuple[float, float, float]) -> np.ndarray:
    return np.array(_xyz_body_fixed(tuple(float(a) for a in angles)))


def _ground_pose(model: OsimModel, body: str, what: str,
                 _seen: tuple[str, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """``(R, t)`` with ``x_ground = R x + t`` for a body fixed in the orbit: ground, or welded to it."""
    ground = model.bodies[0]
    if body == ground:
        return np.eye(3), np.zeros(3)
    joints = [j for j in model.joints if j.child == body]
    if not joints:
        raise OsimError(f"{model.source}: {what} is fixed in body {body!r}, which no joint joins to a parent; only "
                        f"points in {ground!r} or in a body welded to it can be mapped as fixed in the orbit")
    joint = joints[0]
    if joint.type != "WeldJoint":
        raise OsimError(f"{model.source}: {what} is fixed in body {body!r}, which {joint.type} {joint.name!r} joins "
                        f"to {joint.parent!r}; only points in {ground!r} or in a body welded to it (a WeldJoint) "
                        "can be mapped as fixed in the orbit")
    if body in _seen:
        raise OsimError(f"{model.source}: the welds of body {body!r} form a loop")
    R = _rotation(joint.parent_orientation) @ _rotation(joint.child_orientation).T
    turn = np.round(R)
    if np.abs(R - turn).max() > _QUARTER_TURN_TOL:
        parent, child = ([round(math.degrees(a), 6) + 0.0 for a in o]
                         for o in (joint.parent_orientation, joint.child_orientation))
        raise OsimError(f"{model.source}: WeldJoint {joint.name!r} welds body {body!r} to {joint.parent!r} turned "
                        f"by its frames (X-Y-Z angles {parent} deg in {joint.parent!r}, {child} deg in {body!r}), "
                        "not by quarter turns; only a weld with translated frames, or with frames turned by "
                        "quarter turns (which relabel the axes, as export-osim's head), can be mapped, because "
                        "ground's axes are taken as the eye's (x anterior, y up, z right)")
    t = np.array(joint.parent_translation) - turn @ np.array(joint.child_translation)
    R_p, t_p = _ground_pose(model, joint.parent, f"body {body!r} (welded by {joint.name!r})", _seen + (body,))
    return R_p @ turn, R_p @ t + t_p


# --------------------------------------------------------------------------- the orbit as a bushing and dampers

_BINARY = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide, ast.Pow: np.power}
_FUNCTIONS = {  # Lepton's, as OpenSim reads them
    "sin": (np.sin, 1), "cos": (np.cos, 1), "tan": (np.tan, 1), "asin": (np.arcsin, 1), "acos": (np.arccos, 1),
    "atan": (np.arctan, 1), "sinh": (np.sinh, 1), "cosh": (np.cosh, 1), "tanh": (np.tanh, 1), "exp": (np.exp, 1),
    "log": (np.log, 1), "sqrt": (np.sqrt, 1), "abs": (np.abs, 1), "square": (np.square, 1),
    "cube": (lambda x: x * x * x, 1), "recip": (np.reciprocal, 1), "min": (np.minimum, 2), "max": (np.maximum, 2),
}


def _parse(expression: str, what: str) -> ast.Expression:
    try:
        return ast.parse(expression.replace("^", "**"), mode="eval")
    except (SyntaxError, ValueError, RecursionError):
        raise OsimError(f"{what}: cannot read the expression {expression!r}") from None


def _number(node: ast.AST) -> float | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return float(node.value)
    return None


def _evaluate(expression: str, variables: dict[str, np.ndarray], what: str) -> tuple[np.ndarray, list[float]]:
    """An expression's values at the samples ``variables``, and the numbers it is written with."""
    tree = _parse(expression, what)

    def value(node: ast.AST):
        if isinstance(node, ast.Expression):
            return value(node.body)
        number = _number(node)
        if number is not None:
            return number
        if isinstance(node, ast.Name) and node.id in variables:
            return variables[node.id]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = value(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](value(node.left), value(node.right))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCTIONS \
                and not node.keywords and len(node.args) == _FUNCTIONS[node.func.id][1]:
            return _FUNCTIONS[node.func.id][0](*(value(a) for a in node.args))
        raise OsimError(f"{what}: the expression {expression!r} has {ast.unparse(node)!r}; eyecontrol evaluates "
                        f"numbers, {', '.join(sorted(variables))}, + - * / ^ and {', '.join(sorted(_FUNCTIONS))}")

    shape = np.shape(next(iter(variables.values())))
    try:
        with np.errstate(all="ignore"):
            out = np.broadcast_to(np.asarray(value(tree), dtype=float), shape)
    except RecursionError:
        raise OsimError(f"{what}: the expression {expression!r} is nested too deeply to read") from None
    return out, [n for n in map(_number, ast.walk(tree)) if n is not None]


def _damper_coefficient(expression: str, what: str) -> float:
    """``c`` of a point damper's tension ``c*d^2*ddot``: its dissipation ``c (d d')^2`` is quadratic in omega."""
    tree = _parse(expression, what)

    def monomials(node: ast.AST) -> dict[tuple[int, int], float]:  # {(power of d, power of ddot): coefficient}
        if isinstance(node, ast.Expression):
            return monomials(node.body)
        number = _number(node)
        if number is not None:
            return {(0, 0): number}
        if isinstance(node, ast.Name) and node.id in ("d", "ddot"):
            return {(1, 0) if node.id == "d" else (0, 1): 1.0}
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            sign = -1.0 if isinstance(node.op, ast.USub) else 1.0
            return {k: sign * v for k, v in monomials(node.operand).items()}
        if isinstance(node, ast.BinOp):
            a, b = monomials(node.left), monomials(node.right)
            if isinstance(node.op, (ast.Add, ast.Sub)):
                sign, out = (1.0 if isinstance(node.op, ast.Add) else -1.0), dict(a)
                for k, v in b.items():
                    out[k] = out.get(k, 0.0) + sign * v
                return out
            if isinstance(node.op, ast.Mult):
                out = {}
                for (i, j), v in a.items():  # constants multiply left to right, as written
                    for (k, m), w in b.items():
                        out[(i + k, j + m)] = out.get((i + k, j + m), 0.0) + v * w
                return out
            if isinstance(node.op, ast.Div) and set(b) == {(0, 0)}:
                return {k: v / b[(0, 0)] for k, v in a.items()}
            power = b.get((0, 0)) if set(b) == {(0, 0)} else None
            if isinstance(node.op, ast.Pow) and power in (1.0, 2.0, 3.0) and len(a) == 1:
                ((i, j), v), = a.items()
                n = int(power)
                return {(n * i, n * j): v ** n}
        raise OsimError(f"{what}: the tension {expression!r} is not of the form c*d^2*ddot (c > 0), the point "
                        "damper whose sum is the orbit's viscous torque -B omega")

    terms = {k: v for k, v in monomials(tree).items() if v != 0.0}
    if set(terms) != {(2, 1)} or not (math.isfinite(terms[(2, 1)]) and terms[(2, 1)] > 0):
        raise OsimError(f"{what}: the tension {expression!r} is not of the form c*d^2*ddot (c > 0), the point "
                        "damper whose sum is the orbit's viscous torque -B omega")
    return terms[(2, 1)]


def _rotvec(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (n, 3) of rotations (n, 3, 3) by less than 180 deg."""
    vee = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], -1)
    s = np.linalg.norm(vee, axis=-1)  # 2 sin(phi)
    phi = np.arctan2(s, np.trace(R, axis1=1, axis2=2) - 1.0)
    return vee * np.where(s > 0, phi / np.where(s > 0, s, 1.0), 0.5)[:, None]


def _snap(value: float, literals: list[float]) -> float:
    """The number the file writes for a fitted coefficient, where one agrees with it; else the fit."""
    near = [c for c in literals if abs(c - value) <= _LAW_REL * abs(value)]
    return min(near, key=lambda c: abs(c - value)) if near else value


def _expression(model: OsimModel, force, key: str, default: str = "0") -> str:
    text = model.other_force_text.get(force.name, {})
    if key in text:
        return text[key]
    value = force.properties.get(key)
    if isinstance(value, tuple):
        raise OsimError(f"{model.source}: {force.type} {force.name!r}: <{key}> is not an expression")
    return default if value is None else repr(value)


def _elastic_law(model: OsimModel, force) -> tuple[float, float]:
    """``(K, K3)`` of an ExpressionBasedBushingForce whose moments are ``dV/dq`` of ``K |u|^2/2 + K3 |u|^4/4``."""
    what = f"{model.source}: ExpressionBasedBushingForce {force.name!r}"
    for key, value in force.properties.items():
        if ("damping" in key or "stiffness" in key) and np.any(np.asarray(value) != 0):
            raise OsimError(f"{what}: <{key}> is {value}; the orbit's bushing can only have its moment expressions "
                            "(its damping would act on the angles' rates, not on the angular velocity)")
    q = np.vstack([np.zeros(3), np.random.default_rng(0).uniform(-0.8, 0.8, (_SAMPLES, 3))])
    zero = np.zeros(len(q))
    names = {"theta_x": q[:, 0], "theta_y": q[:, 1], "theta_z": q[:, 2], "delta_x": zero, "delta_y": zero,
             "delta_z": zero}
    for key in ("Fx_expression", "Fy_expression", "Fz_expression"):
        f, _ = _evaluate(_expression(model, force, key), names, f"{what}: <{key}>")
        if np.any(f != 0):
            raise OsimError(f"{what}: <{key}> is not zero; the orbit's bushing only turns the globe")
    moments, literals = [], []
    for key in ("Mx_expression", "My_expression", "Mz_expression"):
        m, numbers = _evaluate(_expression(model, force, key), names, f"{what}: <{key}>")
        moments.append(m)
        literals += numbers
    M = np.stack(moments, -1)
    u = _rotvec(gimbal_matrix(q))
    a = np.einsum("nji,nj->ni", gimbal_rates(q), u)  # W(q)^T u: the moments of K |u|^2 / 2 per unit K
    b = np.sum(u * u, -1)[:, None] * a
    form = ("(K + K3 |u|^2) W(q)^T u, the generalised forces of the isotropic orbit's torque -(K + K3 |u|^2) u "
            "in the X-Y-Z angles theta")
    if not np.all(np.isfinite(M)):
        raise OsimError(f"{what}: its moments are not finite at every sampled orientation; expected {form}")
    (K, K3), *_ = np.linalg.lstsq(np.stack([a.ravel(), b.ravel()], -1), M.ravel(), rcond=None)
    K = _snap(float(K), literals)
    K3 = 0.0 if abs(K3) <= _LAW_REL * abs(K) else _snap(float(K3), literals)
    n = np.linalg.norm(u, axis=-1)
    scale = abs(K) * np.maximum(n, 1e-3) + abs(K3) * n**3
    error = np.linalg.norm(M - K * a - K3 * b, axis=-1)
    if not np.all(error <= _LAW_REL * scale):
        k = int(np.argmax(error / scale))
        raise OsimError(f"{what}: its moments are not of the form {form}: the best K = {K:g}, K3 = {K3:g} miss "
                        f"them by {error[k] / scale[k]:.2g} (relative) at theta = {np.round(q[k], 4).tolist()} rad")
    if K <= 0 or K3 < 0:
        raise OsimError(f"{what}: the tissue must be stiff (K > 0, K3 >= 0), got K = {K:g}, K3 = {K3:g}")
    return K, K3


def _damper_bodies(model: OsimModel, force) -> tuple[str | None, str | None]:
    text, frames = model.other_force_text.get(force.name, {}), model.other_force_frames.get(force.name, {})
    out = []
    for k in ("body1", "body2"):
        ref = text.get(k)
        out.append(ref.strip().split("/")[-1] if ref else frames[k].body if k in frames else None)
    return out[0], out[1]


def _viscous_law(model: OsimModel, dampers: list, eye: str, centre_e: np.ndarray, rest: np.ndarray,
                 centre_g: np.ndarray) -> float:
    """``B`` of point dampers between the globe and the orbit whose torque is ``-B omega`` at every orientation.

    A damper of tension ``c d^2 d'`` between globe point ``g`` and orbit point ``h`` (from the centre, in
    ground at primary position) dissipates ``c (omega . (R g x h))^2``: the torque is ``-M(R) omega`` with
    ``M = sum c a a^T``, ``a = R g x h``.  It must be ``B I`` at every ``R`` (sampled).
    """
    G, H, C = [], [], []
    for force in dampers:
        what = f"{force.type} {force.name!r}"
        if force.type != "ExpressionBasedPointToPointForce":
            raise OsimError(f"{model.source}: {what} acts on the eye body {eye!r}; only ExpressionBasedPointToPoint"
                            "Forces (the orbit's viscosity) and one ExpressionBasedBushingForce can be mapped")
        b1, b2 = _damper_bodies(model, force)
        points = []
        for key in ("point1", "point2"):
            p = force.properties.get(key, (0.0, 0.0, 0.0))
            if not (isinstance(p, tuple) and len(p) == 3):
                raise OsimError(f"{model.source}: {what}: <{key}> {p!r} is not 3 finite numbers")
            points.append(np.array(p))
        if (b1 == eye) == (b2 == eye):
            raise OsimError(f"{model.source}: {what} joins bodies {b1!r} and {b2!r}; an orbit damper joins the eye "
                            f"body {eye!r} to a body fixed in the orbit")
        (g, other, h) = (points[0], b2, points[1]) if b1 == eye else (points[1], b1, points[0])
        R_o, t_o = _ground_pose(model, other, f"the orbit point of {what}")
        C.append(_damper_coefficient(_expression(model, force, "expression", ""), f"{model.source}: {what}"))
        G.append(rest @ (g - centre_e))
        H.append(R_o @ h + t_o - centre_g)
    G, H, C = np.array(G), np.array(H), np.array(C)
    angles = np.random.default_rng(1).uniform(-1.5, 1.5, (_SAMPLES, 3))
    turns = np.concatenate([np.eye(3)[None], gimbal_matrix(angles)])
    A = np.cross(np.einsum("nij,kj->nki", turns, G), H)  # (n, k, 3): a = R g x h
    M = np.einsum("k,nki,nkj->nij", C, A, A)
    B = float(np.trace(M[0])) / 3.0
    error = np.abs(M - B * np.eye(3)).max()
    if not (B > 0 and error <= _LAW_REL * B):
        raise OsimError(f"{model.source}: the {len(C)} point dampers on the eye body {eye!r} "
                        f"({', '.join(repr(f.name) for f in dampers)}) do not give an isotropic viscous torque "
                        f"-B omega at every orientation (their damping matrix departs from B I by {error:.3g} "
                        f"N m s with B = {B:.6g} N m s); eyecontrol's orbit is isotropic")
    return B


def _orbit_law(model: OsimModel, joint: Joint, centre_e: np.ndarray, rest: np.ndarray,
               centre_g: np.ndarray) -> tuple[float, float, float, list[str]]:
    """``(K, K3, B)`` and the forces they come from: coordinate forces, or a bushing and point dampers."""
    eye = joint.child
    frames = model.other_force_frames
    bushings = [f for f in model.other_forces if "Bushing" in f.type
                and any(fr.body == eye for fr in frames.get(f.name, {}).values())]
    dampers = [f for f in model.other_forces if "PointToPoint" in f.type and eye in _damper_bodies(model, f)]
    rotational = {c.name for c in joint.coordinates if c.motion_type in ("rotational", "coupled")}
    coordinate = [f.name for f in model.other_forces if f.type == "ExpressionBasedCoordinateForce"
                  and model.other_force_text.get(f.name, {}).get("coordinate") in rotational]
    if not bushings and not dampers:
        return (*_orbit(model, joint), coordinate)
    where = f"{model.source}: the orbit of Joint {joint.name!r}"
    if coordinate:
        raise OsimError(f"{where} is given twice, by ExpressionBasedCoordinateForces {coordinate} and by "
                        f"{[f.name for f in bushings + dampers]}; eyecontrol reads one orbit")
    if model.length_unit != "meters":
        raise OsimError(f"{where}: a bushing and point dampers are read in a model in meters only, this one is in "
                        f"{model.length_unit}")
    if len(rotational) != 3:
        raise OsimError(f"{where}: Joint {joint.name!r} has {len(rotational)} rotational coordinates; a bushing's "
                        "orbit needs the globe free to turn (three)")
    if len(bushings) != 1 or bushings[0].type != "ExpressionBasedBushingForce":
        found = ", ".join(f"{f.type} {f.name!r}" for f in bushings) or "none"
        raise OsimError(f"{where}: the eye body {eye!r} has point dampers, so one ExpressionBasedBushingForce must "
                        f"give the orbit's elasticity; found {found}")
    bushing = bushings[0]
    f1, f2 = frames[bushing.name].get("frame1"), frames[bushing.name].get("frame2")
    ok = f1 is not None and f2 is not None and f2.body == eye and f1.body != eye
    if ok:
        R1, t1 = _ground_pose(model, f1.body, f"frame1 of ExpressionBasedBushingForce {bushing.name!r}")
        ok = (np.abs(R1 @ _rotation(f1.orientation) - rest).max() <= _QUARTER_TURN_TOL
              and np.abs(R1 @ np.array(f1.translation) + t1 - centre_g).max() <= 1e-12
              and np.abs(_rotation(f2.orientation) - np.eye(3)).max() <= _QUARTER_TURN_TOL
              and np.abs(np.array(f2.translation) - centre_e).max() <= 1e-12)
    if not ok:
        raise OsimError(f"{model.source}: ExpressionBasedBushingForce {bushing.name!r}: its frames must be the eye "
                        f"joint's: frame1 fixed in the orbit where the parent frame of Joint {joint.name!r} is, frame2 "
                        f"on the eye body {eye!r} at its centre, so that its angles are the globe's turn from "
                        "primary position")
    if not dampers:
        raise OsimError(f"{where}: ExpressionBasedBushingForce {bushing.name!r} gives its elasticity, but no "
                        "ExpressionBasedPointToPointForce damps it; eyecontrol needs the orbit's viscosity B")
    K, K3 = _elastic_law(model, bushing)
    B = _viscous_law(model, dampers, eye, centre_e, rest, centre_g)
    return K, K3, B, [bushing.name] + [f.name for f in dampers]


def _body_mass(path: str, body: str) -> tuple[float, float]:
    """The eye body's ``mass`` [kg] and its (isotropic) moment of inertia [kg m^2]."""
    root = ET.parse(path).getroot()
    for elem in root.iter("Body"):
        if elem.get("name") == body:
            try:
                mass = float((elem.findtext("mass") or "").strip())
                inertia = [float(x) for x in (elem.findtext("inertia") or "").split()]
            except ValueError:
                break
            if len(inertia) != 6 or not (math.isfinite(mass) and mass > 0):
                break
            if not (inertia[0] == inertia[1] == inertia[2] > 0) or any(inertia[3:]):
                raise OsimError(f"{path}: Body {body!r} has the inertia {inertia}; eyecontrol's globe is a sphere "
                                "(Ixx = Iyy = Izz, no products)")
            return mass, inertia[0]
    raise OsimError(f"{path}: Body {body!r} needs a positive mass and six inertia numbers")


def _points(m: Muscle, eye: str, fixed_pose, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Origin and pulley in ground, and the insertion in the eye body's frame, of a muscle."""
    ground = fixed_pose.ground
    for p in m.points:
        if p.body != eye:
            fixed_pose(p.body, f"{p.kind} {p.name!r} of muscle {m.name!r}")  # fixed in the orbit, or an error
    if m.points[-1].body != eye or m.points[0].body == eye:
        raise OsimError(f"{where}: muscle {m.name!r} must run from {ground!r} (or a body welded to it) to the eye "
                        f"body {eye!r}")
    fixed = [p for p in m.points if p.body != eye]

    def in_ground(p) -> np.ndarray:
        if p.body == ground:
            return np.array(p.location)
        R, t = fixed_pose(p.body, "")
        return R @ np.array(p.location) + t

    return in_ground(fixed[0]), in_ground(fixed[-1]), np.array(m.points[-1].location)


class _FixedPoses:
    """The poses in ground of the bodies fixed in the orbit, computed once each."""

    def __init__(self, model: OsimModel) -> None:
        self.model, self.ground, self._poses = model, model.bodies[0], {}

    def __call__(self, body: str, what: str) -> tuple[np.ndarray, np.ndarray]:
        if body not in self._poses:
            self._poses[body] = _ground_pose(self.model, body, what)
        return self._poses[body]


def plant_from_osim(path: str | os.PathLike[str], side: str | None = None) -> tuple[PlantParams, dict]:
    """The plant of an OpenSim eye model, and a summary of what was mapped (module docstring).

    Parameters
    ----------
    path : the ``.osim`` file.
    side : ``"right"`` or ``"left"``, the model eye's side; by default from its
        eye body's or joint's name (``r_eye``), else an error.

    Returns
    -------
    (PlantParams, dict)
        The plant in eyecontrol's eye frame, and ``{"model", "eye_joint",
        "eye_body", "side", "muscles": {anatomical: file name}, "radius_m",
        "K_Nm_per_rad", "K3_Nm_per_rad3", "B_Nms_per_rad", "orbit_forces"}``
        (``orbit_forces``: the names of the forces the orbit was read from).
    """
    where = os.fspath(path)
    model = read_osim(where)
    joint = model.eye_joint()
    eye = joint.child
    if any(joint.parent_orientation) or any(joint.child_orientation):
        raise OsimError(f"{where}: Joint {joint.name!r} has rotated frames; only translated ones can be mapped")
    if side is None:
        side = model_side(model, joint)
        if side is None:
            raise OsimError(f"{where}: cannot tell whether Joint {joint.name!r} moves a right or a left eye; "
                            "give --eye right or --eye left")
    fixed_pose = _FixedPoses(model)
    # the eye's rest orientation and centre in ground: its joint's frames are only translated
    rest, head = fixed_pose(joint.parent, f"the parent frame of Joint {joint.name!r}")
    centre_e = np.array(joint.child_translation)
    centre_g = np.array(joint.parent_translation) if joint.parent == fixed_pose.ground \
        else rest @ np.array(joint.parent_translation) + head
    muscles = [m for m in model.muscles if m.points[-1].body == eye]
    if not muscles:
        raise OsimError(f"{where}: no muscle inserts on the eye body {eye!r}")
    names = [muscle_name(m.name) for m in muscles]
    order = sorted(range(len(muscles)), key=lambda i: SIX_MUSCLES.index(names[i]) if names[i] in SIX_MUSCLES
                   else len(SIX_MUSCLES) + i)
    spheres = {w.name: w for w in model.wrap_spheres}
    radii = set()
    for m in muscles:
        for w in m.wraps:
            sphere = spheres.get(w)
            if sphere is None or sphere.body != eye:
                raise OsimError(f"{where}: muscle {m.name!r} wraps on {w!r}, which is not a sphere on the eye body")
            if not np.allclose(sphere.translation, centre_e, rtol=0, atol=1e-12):
                raise OsimError(f"{where}: {sphere.kind} {w!r} is not centred on the eye")
            radii.add(sphere.radius)
    if len(radii) != 1:
        raise OsimError(f"{where}: the muscles must wrap on one sphere of the globe, found radii {sorted(radii)} m")
    radius = radii.pop()
    rows = [_points(muscles[i], eye, fixed_pose, where) for i in order]
    pts = np.array(rows)  # (N, 3 points, 3)
    pts[:, :2] -= centre_g
    pts[:, 2] -= centre_e
    if joint.parent != fixed_pose.ground:
        pts[:, 2] = pts[:, 2] @ rest.T  # the insertions at primary position, in ground's axes
    pts = opensim_to_eye_frame(pts, side)
    K, K3, B, orbit_forces = _orbit_law(model, joint, centre_e, rest, centre_g)
    mass, inertia = _body_mass(where, eye)
    chosen = [muscles[i] for i in order]
    params = plant_from_points(
        tuple(names[i] for i in order), pts[:, 0], pts[:, 1], pts[:, 2], radius=radius,
        f_max=[m.max_isometric_force for m in chosen], l_opt=[m.optimal_fiber_length for m in chosen],
        tendon_slack=[m.tendon_slack_length for m in chosen], stiffness=K, cubic_stiffness=K3, viscosity=B,
        inertia=inertia, mass=mass)
    summary = {"model": model.name, "eye_joint": joint.name, "eye_body": eye, "side": side,
               "muscles": {names[i]: muscles[i].name for i in order}, "radius_m": radius, "K_Nm_per_rad": K,
               "K3_Nm_per_rad3": K3, "B_Nms_per_rad": B, "orbit_forces": orbit_forces}
    return params, summary
