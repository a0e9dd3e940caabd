"""An OpenSim eye model as an eyecontrol plant: ``eyecontrol import-osim`` (no OpenSim needed).

:func:`plant_from_osim` reads the file with :func:`.osim_reader.read_osim`
and maps it as :mod:`eyecontrol.presets` maps the UPAT model:

- **The eye** is the child body of the eye joint; its centre is the joint's
  centre.  Points fixed in the ground (the origins and the pulleys or the
  trochlea) and points on the eye (the insertions) are taken relative to it.
- **Each muscle**'s first path point is its origin, its last ground-fixed
  point before the insertion its effective origin (its pulley), its last
  point on the eye its insertion.  A path of two points pulls from its origin.
- **The globe** is the wrap sphere that the paths wrap on, centred on the eye;
  the paths are eyecontrol's ``"wrap"`` paths on it (:mod:`eyecontrol.paths`).
- **The orbit**: one ``ExpressionBasedCoordinateForce`` per rotational
  coordinate of the eye joint, each ``-K q - K3 q^3 - B qdot`` with the same
  ``K``, ``K3`` and ``B``, becomes eyecontrol's isotropic orbit.
- **The frame**: OpenSim's x anterior, y up, z right, by
  :func:`eyecontrol.presets.opensim_to_eye_frame` for the model's side.
- **Names**: ``r_Lateral_Rectus`` and the like become the anatomical names;
  the six muscles are put in eyecontrol's order (the recti as in Figure 11,
  then the obliques).

Anything the mapping cannot take (no eye joint, a muscle with no path, a path
point on a third body, a rotated joint frame, a tissue law of another form,
two different orbits) raises :class:`.osim_reader.OsimError`, naming the
element.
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
from .osim_reader import Joint, Muscle, OsimError, OsimModel, read_osim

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


def _points(m: Muscle, eye: str, ground: str, where: str) -> tuple[tuple, tuple, tuple]:
    for p in m.points:
        if p.body not in (eye, ground):
            raise OsimError(f"{where}: {p.kind} {p.name!r} of muscle {m.name!r} is fixed in body {p.body!r}; "
                            f"only points in {ground!r} (origin, pulley) and {eye!r} (insertion) can be mapped")
    if m.points[-1].body != eye or m.points[0].body != ground:
        raise OsimError(f"{where}: muscle {m.name!r} must run from {ground!r} to the eye body {eye!r}")
    fixed = [p for p in m.points if p.body == ground]
    return fixed[0].location, fixed[-1].location, m.points[-1].location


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
        "eye_body", "side", "muscles": {anatomical: file name}, "radius_m", ...}``.
    """
    where = os.fspath(path)
    model = read_osim(where)
    joint = model.eye_joint()
    eye, ground = joint.child, joint.parent
    if any(joint.parent_orientation) or any(joint.child_orientation):
        raise OsimError(f"{where}: Joint {joint.name!r} has rotated frames; only translated ones can be mapped")
    if side is None:
        side = model_side(model, joint)
        if side is None:
            raise OsimError(f"{where}: cannot tell whether Joint {joint.name!r} moves a right or a left eye; "
                            "give --eye right or --eye left")
    centre_g, centre_e = np.array(joint.parent_translation), np.array(joint.child_translation)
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
    rows = [_points(muscles[i], eye, ground, where) for i in order]
    pts = np.array(rows)  # (N, 3 points, 3)
    pts[:, :2] -= centre_g
    pts[:, 2] -= centre_e
    pts = opensim_to_eye_frame(pts, side)
    K, K3, B = _orbit(model, joint)
    mass, inertia = _body_mass(where, eye)
    chosen = [muscles[i] for i in order]
    params = plant_from_points(
        tuple(names[i] for i in order), pts[:, 0], pts[:, 1], pts[:, 2], radius=radius,
        f_max=[m.max_isometric_force for m in chosen], l_opt=[m.optimal_fiber_length for m in chosen],
        tendon_slack=[m.tendon_slack_length for m in chosen], stiffness=K, cubic_stiffness=K3, viscosity=B,
        inertia=inertia, mass=mass)
    summary = {"model": model.name, "eye_joint": joint.name, "eye_body": eye, "side": side,
               "muscles": {names[i]: muscles[i].name for i in order}, "radius_m": radius, "K_Nm_per_rad": K,
               "K3_Nm_per_rad3": K3, "B_Nms_per_rad": B}
    return params, summary
