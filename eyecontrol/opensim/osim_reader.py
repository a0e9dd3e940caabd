"""Reading an OpenSim model file (``.osim``) of an eye, with the standard library only.

The reader takes what an eye model's plant needs from the XML: the bodies, the
joints and their coordinates, the muscles (path points in the frame of the body
they are fixed in, wrap objects, peak force and lengths), the wrap spheres and,
generically, every other force (the orbital tissue, bushings, dampers, with
the bodies their frame sockets name).  It does not
import OpenSim and runs no model: frames are composed from the file's numbers.

Formats
-------
OpenSim 4 files (``Model/BodySet/objects/Body``, joints in ``JointSet`` with
``socket_parent_frame`` / ``socket_child_frame`` or, in 4.0's 30516 format,
``socket_..._connectee_name``, and offset frames in a joint's ``frames``), and
the OpenSim 3 layout (a joint inside its child ``Body``, ``parent_body``; a path
point's ``body``).

Frames
------
A socket names a frame by a component path (``../../../ground``,
``/jointset/j/ground_offset``, ``ground_offset``).  The last name of the path is
the frame; the name before it, where that is a joint or a body, says whose
frame it is.  A ``PhysicalOffsetFrame`` is placed in its parent by
``translation`` (in the parent frame) and ``orientation`` (X-Y-Z body-fixed
Euler angles, OpenSim's convention), so a point ``p`` given in the offset frame
is ``R p + t`` in the parent; offset frames are composed down to the body.

Units
-----
The model's ``length_units`` and ``force_units`` (OpenSim writes ``meters`` and
``N``).  Lengths in ``meters``/``m`` or ``millimeters``/``mm`` are returned in
metres; forces must be in newtons.  Angles are radians, as OpenSim has them.
Only the fields this module names are converted: ``Muscle.properties`` and the
numbers of :attr:`OsimModel.other_forces` are the file's own.

Errors
------
Every problem with the file raises :class:`OsimError` (an
:class:`eyecontrol.errors.InvalidInput`, so the command line exits 2), naming
the file and the element (its tag and ``name``).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass, field
from typing import NamedTuple, Union

from ..errors import InvalidInput

__all__ = [
    "OsimError",
    "PathPoint",
    "WrapSphere",
    "OtherWrap",
    "Muscle",
    "Coordinate",
    "Joint",
    "OtherForce",
    "ForceFrame",
    "OsimModel",
    "read_osim",
]

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
Number = Union[float, tuple[float, ...]]

_IDENTITY: Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_ZERO: Vec3 = (0.0, 0.0, 0.0)

_LENGTH_UNITS = {
    "meters": ("meters", 1.0), "meter": ("meters", 1.0), "metres": ("meters", 1.0), "metre": ("meters", 1.0),
    "m": ("meters", 1.0),
    "millimeters": ("millimeters", 1e-3), "millimeter": ("millimeters", 1e-3),
    "millimetres": ("millimeters", 1e-3), "millimetre": ("millimeters", 1e-3), "mm": ("millimeters", 1e-3),
}
_FORCE_UNITS = {"n": 1.0, "newton": 1.0, "newtons": 1.0}

# Names in a component path that are containers, not components (OpenSim 4's absolute paths).
_CONTAINERS = frozenset({
    "bodyset", "jointset", "forceset", "constraintset", "markerset", "contactgeometryset", "controllerset",
    "probeset", "componentset", "wrapobjectset", "frames", "components", "geometrypath", "path",
})

# Muscle properties returned as fields, not in Muscle.properties.
_MUSCLE_FIELDS = ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length")

# Motion types of the coordinates of OpenSim's fixed-layout joints, in order.
_JOINT_MOTION = {
    "PinJoint": ("rotational",),
    "SliderJoint": ("translational",),
    "BallJoint": ("rotational",) * 3,
    "GimbalJoint": ("rotational",) * 3,
    "EllipsoidJoint": ("rotational",) * 3,
    "UniversalJoint": ("rotational",) * 2,
    "FreeJoint": ("rotational",) * 3 + ("translational",) * 3,
    "PlanarJoint": ("rotational",) + ("translational",) * 2,
    "ScapulothoracicJoint": ("rotational",) * 4,
    "WeldJoint": (),
}


class OsimError(InvalidInput):
    """An ``.osim`` file that cannot be read as a model: missing, not XML, or not as OpenSim has it."""


@dataclass(frozen=True)
class PathPoint:
    """One point of a muscle's path.

    Attributes
    ----------
    name
        The point's ``name``.
    body
        The body whose frame the point is fixed in (``"ground"`` for an orbit-fixed point).
    location
        ``(x, y, z)`` in metres, in that body's frame (offset frames composed).
    kind
        The element's tag: ``"PathPoint"``, ``"ConditionalPathPoint"`` or ``"MovingPathPoint"``.
        A moving point's location is its value at the coordinates' default values.
    """

    name: str
    body: str
    location: Vec3
    kind: str = "PathPoint"


@dataclass(frozen=True)
class WrapSphere:
    """A spherical wrap object: a ``WrapSphere``, or a ``WrapEllipsoid`` whose three semi-axes are equal.

    Attributes
    ----------
    name
        The wrap object's ``name`` (what a ``PathWrap``'s ``wrap_object`` says).
    body
        The body it is fixed to.
    radius
        Radius [m].
    translation
        Its centre in the body's frame [m].
    rotation
        Its orientation in the body's frame, X-Y-Z body-fixed Euler angles [rad] (``xyz_body_rotation``).
    kind
        The element's tag.
    """

    name: str
    body: str
    radius: float
    translation: Vec3
    rotation: Vec3
    kind: str = "WrapSphere"


class OtherWrap(NamedTuple):
    """A wrap object that is not a sphere (a cylinder, a torus, an unequal ellipsoid), kept generically.

    ``properties`` holds its numeric child elements, as in the file (not converted).
    """

    name: str
    type: str
    body: str
    properties: dict[str, Number]


@dataclass(frozen=True)
class Muscle:
    """A muscle of the ``ForceSet`` (any element whose tag contains ``Muscle``).

    Attributes
    ----------
    name, type
        The element's ``name`` and tag (e.g. ``"Millard2012EquilibriumMuscle"``).
    max_isometric_force
        Peak isometric force [N].
    optimal_fiber_length, tendon_slack_length
        [m].
    points
        The ``GeometryPath``'s path points in file order (origin first, insertion last).
    wraps
        The names of the wrap objects of the path's ``PathWrapSet``, in order.
    properties
        The muscle's other numeric scalar child elements (``pennation_angle_at_optimal``,
        ``fiber_damping``, ...), as in the file.
    """

    name: str
    type: str
    max_isometric_force: float
    optimal_fiber_length: float
    tendon_slack_length: float
    points: tuple[PathPoint, ...]
    wraps: tuple[str, ...] = ()
    properties: dict[str, float] = field(default_factory=dict, hash=False)

    @property
    def origin(self) -> PathPoint:
        """The first path point."""
        return self.points[0]

    @property
    def insertion(self) -> PathPoint:
        """The last path point."""
        return self.points[-1]


@dataclass(frozen=True)
class Coordinate:
    """A joint coordinate.

    Attributes
    ----------
    name, joint
        The coordinate's and its joint's names.
    default_value
        Its default value [rad, or m for a translational coordinate]; OpenSim's default 0 if absent.
    range
        ``(min, max)`` in the same units; OpenSim's default ``(-10, 10)`` if absent.
    motion_type
        ``"rotational"``, ``"translational"``, ``"coupled"`` (a CustomJoint coordinate on both
        rotation and translation axes) or ``"unknown"``: the file's ``motion_type`` if it has one,
        else from the joint type or the CustomJoint's ``TransformAxis`` names.
    """

    name: str
    joint: str
    default_value: float
    range: tuple[float, float]
    motion_type: str


@dataclass(frozen=True)
class Joint:
    """A joint between two bodies.

    Attributes
    ----------
    name, type
        The element's ``name`` and tag (e.g. ``"CustomJoint"``).
    parent, child
        The bodies its parent and child frames are fixed in.
    coordinates
        Its coordinates, in file order.
    parent_translation, parent_orientation
        Where the joint's parent frame is in the parent body: origin [m] and X-Y-Z body-fixed
        angles [rad] (offset frames composed; OpenSim 3's ``location_in_parent`` and
        ``orientation_in_parent``).
    child_translation, child_orientation
        The same for the child frame in the child body (OpenSim 3's ``location`` and ``orientation``).
    """

    name: str
    type: str
    parent: str
    child: str
    coordinates: tuple[Coordinate, ...] = ()
    parent_translation: Vec3 = (0.0, 0.0, 0.0)
    parent_orientation: Vec3 = (0.0, 0.0, 0.0)
    child_translation: Vec3 = (0.0, 0.0, 0.0)
    child_orientation: Vec3 = (0.0, 0.0, 0.0)


class ForceFrame(NamedTuple):
    """Where a frame socket of a force (a bushing's ``frame1``) is: ``(body, translation, orientation)``.

    The body the frame is fixed in, and the frame's origin [m] and X-Y-Z body-fixed angles [rad] in
    that body (offset frames composed), as a :class:`Joint`'s frames are given.
    """

    body: str
    translation: Vec3
    orientation: Vec3


class OtherForce(NamedTuple):
    """A force of the ``ForceSet`` that is not a muscle: ``(name, type, properties)``.

    ``properties`` holds its numeric child elements (a float, or a tuple of floats for a vector
    such as a bushing's ``rotational_stiffness``), as in the file.  Its text elements (an
    ``ExpressionBasedCoordinateForce``'s ``coordinate`` and ``expression``) are in
    :attr:`OsimModel.other_force_text`.
    """

    name: str
    type: str
    properties: dict[str, Number]


@dataclass(frozen=True)
class OsimModel:
    """What :func:`read_osim` read from an ``.osim`` file.  Lengths in metres, forces in newtons.

    Attributes
    ----------
    name
        The ``Model``'s ``name``.
    length_unit
        The file's length unit, ``"meters"`` or ``"millimeters"`` (the values here are in metres
        either way).
    bodies
        The names of the bodies, ground first.
    joints, muscles, wrap_spheres
        In file order.
    other_forces
        Every force that is not a muscle, as ``(name, type, numeric properties)``.
    other_wraps
        The wrap objects that are not spheres.
    other_force_text
        For each other force, by name, its non-numeric text child elements.
    other_force_frames
        For each other force, by name, its frame sockets that resolve to a body, by socket name
        (``"frame1"`` for ``socket_frame1``), as :class:`ForceFrame`.  A socket that does not
        resolve is left out; a reader that needs it says so.
    source
        The file read.
    """

    name: str
    length_unit: str
    bodies: tuple[str, ...]
    joints: tuple[Joint, ...]
    muscles: tuple[Muscle, ...]
    wrap_spheres: tuple[WrapSphere, ...]
    other_forces: tuple[OtherForce, ...] = field(default=(), hash=False)
    other_wraps: tuple[OtherWrap, ...] = field(default=(), hash=False)
    other_force_text: dict[str, dict[str, str]] = field(default_factory=dict, hash=False)
    source: str = ""
    other_force_frames: dict[str, dict[str, ForceFrame]] = field(default_factory=dict, hash=False)

    def muscle(self, name: str) -> Muscle:
        """The muscle called ``name``.

        Raises
        ------
        OsimError
            If there is none; the message lists the muscles.
        """
        for m in self.muscles:
            if m.name == name:
                return m
        raise OsimError(f"{self.source}: no muscle {name!r}; the muscles are {[m.name for m in self.muscles]}")

    def joint(self, name: str) -> Joint:
        """The joint called ``name`` (:class:`OsimError` if there is none)."""
        for j in self.joints:
            if j.name == name:
                return j
        raise OsimError(f"{self.source}: no joint {name!r}; the joints are {[j.name for j in self.joints]}")

    def eye_body(self) -> str:
        """The body the muscles insert on: the body of the last path point of most muscles.

        Raises
        ------
        OsimError
            If the model has no muscles.
        """
        if not self.muscles:
            raise OsimError(f"no eye joint: {self.source} has no muscles, so no body they insert on "
                            f"to find the eye by")
        counts = Counter(m.points[-1].body for m in self.muscles)
        return counts.most_common(1)[0][0]

    def eye_joint(self) -> Joint:
        """The joint whose child body is the eye (see :meth:`eye_body`).

        Raises
        ------
        OsimError
            ``"no eye joint: ..."``, naming the body looked for, if no joint has it as its child.
        """
        eye = self.eye_body()
        for j in self.joints:
            if j.child == eye:
                return j
        n = sum(m.points[-1].body == eye for m in self.muscles)
        have = ", ".join(f"{j.type} {j.name!r} (child {j.child!r})" for j in self.joints) or "none"
        raise OsimError(f"no eye joint: {self.source} has no joint whose child is body {eye!r}, where "
                        f"{n} of {len(self.muscles)} muscles insert (their last path point); joints: {have}")


# --------------------------------------------------------------------------- small helpers


def _label(elem: ET.Element) -> str:
    """``Tag 'name'``, how messages name an element."""
    name = elem.get("name")
    return f"{elem.tag} {name!r}" if name is not None else f"<{elem.tag}>"


def _text(elem: ET.Element | None) -> str | None:
    if elem is None or elem.text is None:
        return None
    t = elem.text.strip()
    return t or None


def _numbers(text: str | None) -> list[float] | None:
    """The finite numbers of a space-separated text, or None if any is not one."""
    if text is None:
        return None
    try:
        values = [float(s) for s in text.split()]
    except ValueError:
        return None
    if not values or not all(math.isfinite(v) for v in values):
        return None
    return values


def _is_leaf(elem: ET.Element) -> bool:
    return len(elem) == 0


def _numeric_children(elem: ET.Element, skip: tuple[str, ...] = ()) -> dict[str, Number]:
    out: dict[str, Number] = {}
    for child in elem:
        if not isinstance(child.tag, str) or not _is_leaf(child) or child.tag in skip:
            continue
        values = _numbers(_text(child))
        if values is not None:
            out[child.tag] = values[0] if len(values) == 1 else tuple(values)
    return out


def _text_children(elem: ET.Element) -> dict[str, str]:
    out: dict[str, str] = {}
    for child in elem:
        if not isinstance(child.tag, str) or not _is_leaf(child):
            continue
        t = _text(child)
        if t is not None and _numbers(t) is None:
            out[child.tag] = t
    return out


def _objects(parent: ET.Element | None, set_tag: str) -> list[ET.Element]:
    """The elements of ``parent/set_tag/objects``."""
    if parent is None:
        return []
    s = parent.find(set_tag)
    if s is None:
        return []
    objs = s.find("objects")
    return [e for e in (objs if objs is not None else []) if isinstance(e.tag, str)]


def _first(elem: ET.Element, *tags: str) -> ET.Element | None:
    for tag in tags:
        e = elem.find(tag)
        if e is not None:
            return e
    return None


def _matmul(a: Mat3, b: Mat3) -> Mat3:
    rows = [tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3)]
    return tuple(rows)  # type: ignore[return-value]


def _apply(r: Mat3, v: Vec3) -> Vec3:
    return tuple(sum(r[i][k] * v[k] for k in range(3)) for i in range(3))  # type: ignore[return-value]


def _add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _xyz_body_fixed(angles: Vec3) -> Mat3:
    """``R = Rx(a) Ry(b) Rz(c)``: SimTK's X-Y-Z body-fixed sequence, as OpenSim's ``orientation``."""
    a, b, c = angles
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    rx: Mat3 = ((1.0, 0.0, 0.0), (0.0, ca, -sa), (0.0, sa, ca))
    ry: Mat3 = ((cb, 0.0, sb), (0.0, 1.0, 0.0), (-sb, 0.0, cb))
    rz: Mat3 = ((cc, -sc, 0.0), (sc, cc, 0.0), (0.0, 0.0, 1.0))
    return _matmul(_matmul(rx, ry), rz)


def _xyz_angles(r: Mat3) -> Vec3:
    """The X-Y-Z body-fixed angles of ``r`` (inverse of :func:`_xyz_body_fixed`; ``c = 0`` at gimbal lock)."""
    sb = max(-1.0, min(1.0, r[0][2]))
    b = math.asin(sb)
    if math.hypot(r[0][0], r[0][1]) < 1e-12:
        return (math.atan2(r[2][1], r[1][1]), b, 0.0)
    return (math.atan2(-r[1][2], r[2][2]), b, math.atan2(-r[0][1], r[0][0]))


# --------------------------------------------------------------------------- frames


@dataclass
class _Offset:
    name: str
    owner: str | None
    parent_ref: str
    translation: Vec3
    orientation: Vec3
    elem: ET.Element


class _Frames:
    """The model's frames: bodies (and ground) and offset frames, resolved to a body and a transform."""

    def __init__(self, source: str, bodies: list[str], offsets: list[_Offset]) -> None:
        self.source = source
        self.bodies = bodies
        self.offsets = offsets
        self._cache: dict[int, tuple[str, Mat3, Vec3]] = {}

    def _describe(self) -> str:
        offs = ", ".join(f"{o.name!r}" + (f" (in {o.owner!r})" if o.owner else "") for o in self.offsets)
        return f"bodies {self.bodies}" + (f", offset frames {offs}" if offs else "")

    def find(self, ref: str, ctx: str | None, what: str) -> str | _Offset:
        """The frame ``ref`` names, from a socket of the component ``ctx``: a body name or an offset frame."""
        parts = ref.strip().split("/")
        names = [p for p in parts if p not in ("", ".", "..")]
        if not names:
            raise OsimError(f"{self.source}: {what}: socket frame {ref!r} names no frame")
        target = names[-1]
        qualifier = next((p for p in reversed(names[:-1]) if p.lower() not in _CONTAINERS), None)
        cands: list[str | _Offset] = [b for b in self.bodies if b == target]
        cands += [o for o in self.offsets if o.name == target]
        if qualifier is not None:
            owned = [c for c in cands if isinstance(c, _Offset) and c.owner == qualifier]
            if owned:
                cands = owned
        elif ctx is not None and not ref.startswith("/") and ".." not in parts:
            owned = [c for c in cands if isinstance(c, _Offset) and c.owner == ctx]
            if owned:
                cands = owned
        if len(cands) > 1:
            bodies = [c for c in cands if isinstance(c, str)]
            if len(bodies) == 1:
                cands = bodies
        if not cands:
            raise OsimError(f"{self.source}: {what}: socket frame {ref!r} does not resolve to a body "
                            f"(no frame {target!r}; the model has {self._describe()})")
        if len(cands) > 1:
            owners = [c.owner for c in cands if isinstance(c, _Offset)]
            raise OsimError(f"{self.source}: {what}: socket frame {ref!r} is ambiguous: offset frames "
                            f"{target!r} in {owners}; give the owner in the path")
        return cands[0]

    def resolve(self, frame: str | _Offset, what: str, _seen: tuple[int, ...] = ()) -> tuple[str, Mat3, Vec3]:
        """``(body, R, t)``: a point ``p`` in ``frame`` is ``R p + t`` in ``body``'s frame."""
        if isinstance(frame, str):
            return frame, _IDENTITY, _ZERO
        key = id(frame)
        if key in self._cache:
            return self._cache[key]
        if key in _seen:
            raise OsimError(f"{self.source}: {_label(frame.elem)}: its parent frames form a loop")
        where = f"{_label(frame.elem)} (parent of {what})"
        if frame.parent_ref.strip() and any(p not in ("", ".", "..") for p in frame.parent_ref.split("/")):
            parent = self.find(frame.parent_ref, frame.owner, where)
        elif frame.owner is not None:  # ".." : the component that holds the frame
            parent = self.find(frame.owner, None, where)
        else:
            raise OsimError(f"{self.source}: {where}: has no parent frame")
        body, r_p, t_p = self.resolve(parent, what, _seen + (key,))
        r_f = _xyz_body_fixed(frame.orientation)
        out = (body, _matmul(r_p, r_f), _add(_apply(r_p, frame.translation), t_p))
        self._cache[key] = out
        return out

    def to_body(self, ref: str, ctx: str | None, what: str) -> tuple[str, Mat3, Vec3]:
        return self.resolve(self.find(ref, ctx, what), what)


# --------------------------------------------------------------------------- the reader


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source
        self.scale = 1.0

    def fail(self, msg: str) -> OsimError:
        return OsimError(f"{self.source}: {msg}")

    def vec3(self, elem: ET.Element | None, owner: ET.Element, tag: str, *, scale: float = 1.0,
             default: Vec3 | None = None) -> Vec3:
        if elem is None:
            if default is not None:
                return default
            raise self.fail(f"{_label(owner)} has no <{tag}>")
        raw = _text(elem)
        values = _numbers(raw)
        if values is None or len(values) != 3:
            raise self.fail(f"{_label(owner)}: <{tag}> {raw!r} is not 3 finite numbers")
        return (values[0] * scale, values[1] * scale, values[2] * scale)

    def scalar(self, owner: ET.Element, tag: str, *, default: float | None = None, what: str = "") -> float:
        elem = owner.find(tag)
        raw = _text(elem)
        if raw is None:
            if default is not None:
                return default
            raise self.fail(f"{what or _label(owner)} has no <{tag}>")
        values = _numbers(raw)
        if values is None or len(values) != 1:
            raise self.fail(f"{what or _label(owner)}: <{tag}> {raw!r} is not a finite number")
        return values[0]

    # ------------------------------------------------------------------ model-level

    def units(self, model: ET.Element) -> str:
        raw = _text(model.find("length_units"))
        known = _LENGTH_UNITS.get((raw or "meters").lower())
        if known is None:
            raise self.fail(f"{_label(model)}: <length_units> {raw!r} is an unknown unit; "
                            f"expected meters, m, millimeters or mm")
        unit, self.scale = known
        force = _text(model.find("force_units"))
        if force is not None and force.lower() not in _FORCE_UNITS:
            raise self.fail(f"{_label(model)}: <force_units> {force!r} is an unknown unit; expected N")
        return unit

    def offsets(self, model: ET.Element) -> list[_Offset]:
        out: list[_Offset] = []

        def walk(elem: ET.Element, owner: str | None) -> None:
            for child in elem:
                if not isinstance(child.tag, str):
                    continue
                if child.tag == "PhysicalOffsetFrame":
                    name = child.get("name")
                    if not name:
                        raise self.fail(f"a <PhysicalOffsetFrame> in {owner!r} has no name")
                    ref = _text(_first(child, "socket_parent", "socket_parent_connectee_name")) or ""
                    out.append(_Offset(
                        name, owner, ref,
                        self.vec3(child.find("translation"), child, "translation", scale=self.scale, default=_ZERO),
                        self.vec3(child.find("orientation"), child, "orientation", default=_ZERO),
                        child))
                walk(child, child.get("name") or owner)

        walk(model, None)
        return out

    def wraps(self, model: ET.Element, bodies: list[ET.Element], ground: ET.Element | None,
              frames: _Frames) -> tuple[list[WrapSphere], list[OtherWrap]]:
        holders: list[tuple[ET.Element, str | _Offset]] = [(b, b.get("name", "")) for b in bodies]
        if ground is not None:
            holders.append((ground, ground.get("name") or "ground"))
        holders += [(o.elem, o) for o in frames.offsets]
        spheres: list[WrapSphere] = []
        others: list[OtherWrap] = []
        for holder, frame in holders:
            for w in _objects(holder, "WrapObjectSet"):
                name = w.get("name")
                if not name:
                    raise self.fail(f"a <{w.tag}> on {_label(holder)} has no name")
                body, r_f, t_f = frames.resolve(frame, _label(w))
                t = _add(_apply(r_f, self.vec3(w.find("translation"), w, "translation", scale=self.scale,
                                               default=_ZERO)), t_f)
                rot = self.vec3(w.find("xyz_body_rotation"), w, "xyz_body_rotation", default=_ZERO)
                if r_f is not _IDENTITY:
                    rot = _xyz_angles(_matmul(r_f, _xyz_body_fixed(rot)))
                radius = None
                if w.tag == "WrapSphere":
                    radius = self.scalar(w, "radius") * self.scale
                elif w.tag == "WrapEllipsoid":
                    d = self.vec3(w.find("dimensions"), w, "dimensions", scale=self.scale)
                    if max(d) - min(d) <= 1e-9 * max(abs(v) for v in d):
                        radius = d[0]
                if radius is None:
                    others.append(OtherWrap(name, w.tag, body, _numeric_children(w)))
                    continue
                if not radius > 0:
                    raise self.fail(f"{_label(w)}: radius {radius!r} is not positive")
                spheres.append(WrapSphere(name, body, radius, t, rot, w.tag))
        return spheres, others

    # ------------------------------------------------------------------ joints

    def coordinates(self, joint: ET.Element, coord_elems: list[ET.Element]) -> tuple[Coordinate, ...]:
        jname = joint.get("name", "")
        fixed = _JOINT_MOTION.get(joint.tag)
        axes: dict[str, set[str]] = {}
        for ax in joint.iter("TransformAxis"):
            for c in (_text(ax.find("coordinates")) or "").split():
                axes.setdefault(c, set()).add("rotational" if (ax.get("name") or "").startswith("rotation")
                                              else "translational")
        out = []
        for i, c in enumerate(coord_elems):
            name = c.get("name")
            if not name:
                raise self.fail(f"a <Coordinate> of {_label(joint)} has no name")
            mt = (_text(c.find("motion_type")) or "").lower()
            if not mt:
                if fixed is not None and i < len(fixed):
                    mt = fixed[i]
                elif name in axes:
                    mt = axes[name].pop() if len(axes[name]) == 1 else "coupled"
                else:
                    mt = "unknown"
            what = f"Coordinate {name!r} of {_label(joint)}"
            k = self.scale if mt == "translational" else 1.0
            default = self.scalar(c, "default_value", default=0.0, what=what) * k
            rng_raw = _text(c.find("range"))
            rng = _numbers(rng_raw) if rng_raw is not None else [-10.0, 10.0]
            if rng is None or len(rng) != 2:
                raise self.fail(f"{what}: <range> {rng_raw!r} is not 2 finite numbers")
            out.append(Coordinate(name, jname, default, (rng[0] * k, rng[1] * k), mt))
        return tuple(out)

    def joints(self, model: ET.Element, body_elems: list[ET.Element], frames: _Frames) -> list[Joint]:
        out: list[Joint] = []
        for j in _objects(model, "JointSet"):
            name = j.get("name", "")
            sides = []
            for side in ("parent", "child"):
                ref = _text(_first(j, f"socket_{side}_frame", f"socket_{side}_frame_connectee_name"))
                if ref is None:
                    raise self.fail(f"{_label(j)} has no {side} frame (socket_{side}_frame)")
                body, r_f, t_f = frames.to_body(ref, name, f"{side} frame of {_label(j)}")
                sides.append((body, t_f, _xyz_angles(r_f) if r_f is not _IDENTITY else _ZERO))
            holder = j.find("coordinates")
            coords = [c for c in (holder if holder is not None else []) if c.tag == "Coordinate"]
            (pb, pt, po), (cb, ct, co) = sides
            out.append(Joint(name, j.tag, pb, cb, self.coordinates(j, coords), pt, po, ct, co))
        for b in body_elems:  # OpenSim 3: <Body><joint><CustomJoint><parent_body>
            holder = b.find("joint")
            for j in (holder if holder is not None else []):
                if not isinstance(j.tag, str):
                    continue
                parent = _text(j.find("parent_body"))
                if parent is None:
                    raise self.fail(f"{_label(j)} in {_label(b)} has no <parent_body>")
                pbody = frames.to_body(parent, None, f"parent body of {_label(j)}")[0]
                coords = _objects(j, "CoordinateSet")

                def pose(loc: str, ori: str, j: ET.Element = j) -> tuple[Vec3, Vec3]:
                    return (self.vec3(j.find(loc), j, loc, scale=self.scale, default=_ZERO),
                            self.vec3(j.find(ori), j, ori, default=_ZERO))

                out.append(Joint(j.get("name", ""), j.tag, pbody, b.get("name", ""), self.coordinates(j, coords),
                                 *pose("location_in_parent", "orientation_in_parent"),
                                 *pose("location", "orientation")))
        return out

    # ------------------------------------------------------------------ muscles

    def _function(self, fn: ET.Element, x: float, what: str) -> float:
        tag = fn.tag
        if tag == "Constant":
            return self.scalar(fn, "value", what=what)
        nums = _numbers(_text(fn.find("coefficients")))
        if tag == "LinearFunction" and nums is not None and len(nums) == 2:
            return nums[0] * x + nums[1]
        if tag == "PolynomialFunction" and nums is not None:
            return sum(c * x ** (len(nums) - 1 - i) for i, c in enumerate(nums))
        xs, ys = _numbers(_text(fn.find("x"))), _numbers(_text(fn.find("y")))
        if xs is not None and ys is not None and len(xs) == len(ys) and xs:
            for xi, yi in zip(xs, ys):
                if abs(xi - x) <= 1e-12 * max(1.0, abs(x)):
                    return yi
            if tag == "PiecewiseLinearFunction" and len(xs) >= 2:
                i = max(1, min(len(xs) - 1, next((k for k, xk in enumerate(xs) if xk > x), len(xs) - 1)))
                return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - xs[i - 1]) / (xs[i] - xs[i - 1])
        raise self.fail(f"{what}: cannot evaluate its {tag} at the coordinate's default value {x!r} "
                        f"(Constant, LinearFunction, PolynomialFunction and PiecewiseLinearFunction are "
                        f"read; a spline only at a knot)")

    def _moving(self, p: ET.Element, what: str, coords: dict[str, float]) -> Vec3 | None:
        """A MovingPathPoint's location at the default coordinates, or None if it has no location functions."""
        if not any(p.find(f"{a}_location") is not None for a in "xyz"):
            return None
        out = []
        for a in "xyz":
            holder = p.find(f"{a}_location")
            fn = next((e for e in holder if isinstance(e.tag, str)), None) if holder is not None else None
            if fn is None:
                out.append(0.0)  # OpenSim's default Constant(0)
                continue
            cref = _text(_first(p, f"socket_{a}_coordinate", f"socket_{a}_coordinate_connectee_name",
                                f"{a}_coordinate"))
            cname = cref.split("/")[-1] if cref else None
            if fn.tag != "Constant" and (cname is None or cname not in coords):
                raise self.fail(f"{what}: its {a}_location depends on coordinate {cref!r}, which no joint has")
            out.append(self._function(fn, coords.get(cname or "", 0.0), f"{what} {a}_location") * self.scale)
        return (out[0], out[1], out[2])

    def muscle(self, m: ET.Element, frames: _Frames, wrap_names: set[str], coords: dict[str, float]) -> Muscle:
        name = m.get("name", "")
        mlabel = f"{m.tag} {name!r}"
        path = m.find("GeometryPath")
        if path is None:
            holder = m.find("path")
            path = next((e for e in (holder if holder is not None else []) if isinstance(e.tag, str)), None)
        if path is None or path.find("PathPointSet") is None:
            kind = f" (a {path.tag})" if path is not None else " (no <GeometryPath>)"
            raise self.fail(f"{mlabel}: muscle {name!r} has no path{kind}")
        elems = _objects(path, "PathPointSet")
        if len(elems) < 2:
            raise self.fail(f"{mlabel}: muscle {name!r} has no path: its GeometryPath has {len(elems)} "
                            f"path point(s), and a path needs at least 2")
        points = []
        for p in elems:
            pname = p.get("name", "")
            what = f"{p.tag} {pname!r} of muscle {name!r}"
            if not p.tag.endswith("PathPoint"):
                raise self.fail(f"{what}: unknown path point type <{p.tag}>")
            ref = _text(_first(p, "socket_parent_frame", "socket_parent_frame_connectee_name", "body",
                               "parent_frame"))
            if ref is None:
                raise self.fail(f"{what} names no frame (socket_parent_frame or body)")
            body, r_f, t_f = frames.to_body(ref, name, what)
            loc = self._moving(p, what, coords) if p.tag == "MovingPathPoint" else None
            if loc is None:
                loc_elem = p.find("location")
                if loc_elem is None:
                    raise self.fail(f"{what} has no <location>")
                raw = _text(loc_elem)
                values = _numbers(raw)
                if values is None or len(values) != 3:
                    raise self.fail(f"{what}: <location> {raw!r} is not 3 finite numbers")
                loc = (values[0] * self.scale, values[1] * self.scale, values[2] * self.scale)
            points.append(PathPoint(pname, body, _add(_apply(r_f, loc), t_f), p.tag))
        wraps = []
        for pw in _objects(path, "PathWrapSet"):
            w = _text(pw.find("wrap_object"))
            if w is None or w not in wrap_names:
                raise self.fail(f"{pw.tag} {pw.get('name', '')!r} of muscle {name!r}: wrap object {w!r} "
                                f"is on no body (wrap objects: {sorted(wrap_names)})")
            wraps.append(w)
        fields = [self.scalar(m, tag, what=f"{mlabel}") for tag in _MUSCLE_FIELDS]
        if not fields[0] >= 0:
            raise self.fail(f"{mlabel}: max_isometric_force {fields[0]!r} is negative")
        props = {k: v for k, v in _numeric_children(m, _MUSCLE_FIELDS).items() if isinstance(v, float)}
        return Muscle(name, m.tag, fields[0], fields[1] * self.scale, fields[2] * self.scale,
                      tuple(points), tuple(wraps), props)

    # ------------------------------------------------------------------ other forces

    def force_frames(self, force: ET.Element, frames: _Frames) -> dict[str, ForceFrame]:
        """The frame sockets of a force (``socket_frame1``, ``socket_body2``, ...) that resolve to a body."""
        name = force.get("name", "")
        out: dict[str, ForceFrame] = {}
        for child in force:
            if not isinstance(child.tag, str) or not _is_leaf(child) or not child.tag.startswith("socket_"):
                continue
            socket = child.tag[len("socket_"):].removesuffix("_connectee_name")
            ref = _text(child)
            if ref is None or not ("frame" in socket or "body" in socket):
                continue
            try:
                body, r_f, t_f = frames.to_body(ref, name, f"{socket} of {_label(force)}")
            except OsimError:
                continue  # not needed to read the model; whoever maps this force names it
            out[socket] = ForceFrame(body, t_f, _xyz_angles(r_f) if r_f is not _IDENTITY else _ZERO)
        return out

    # ------------------------------------------------------------------ all

    def model(self, root: ET.Element) -> OsimModel:
        model = root if root.tag == "Model" else root.find("Model")
        if model is None:
            model = next(root.iter("Model"), None)
        if model is None:
            raise self.fail(f"no <Model> element (the root element is <{root.tag}>)")
        unit = self.units(model)
        ground = model.find("Ground")
        ground_name = (ground.get("name") if ground is not None else None) or "ground"
        body_elems = _objects(model, "BodySet")
        bodies = [ground_name]
        for b in body_elems:
            bname = b.get("name")
            if not bname:
                raise self.fail(f"a <{b.tag}> in the BodySet has no name")
            if bname not in bodies:
                bodies.append(bname)
        frames = _Frames(self.source, bodies, self.offsets(model))
        spheres, other_wraps = self.wraps(model, body_elems, ground, frames)
        joints = self.joints(model, body_elems, frames)
        coords = {c.name: c.default_value for j in joints for c in j.coordinates}
        wrap_names = {w.name for w in spheres} | {w.name for w in other_wraps}
        muscles, others, texts, force_frames = [], [], {}, {}
        for f in _objects(model, "ForceSet"):
            if "Muscle" in f.tag:
                muscles.append(self.muscle(f, frames, wrap_names, coords))
            else:
                fname = f.get("name", "")
                others.append(OtherForce(fname, f.tag, _numeric_children(f)))
                texts[fname] = _text_children(f)
                force_frames[fname] = self.force_frames(f, frames)
        return OsimModel(model.get("name", ""), unit, tuple(bodies), tuple(joints), tuple(muscles),
                         tuple(spheres), tuple(others), tuple(other_wraps), texts, self.source, force_frames)


def read_osim(path: str | os.PathLike[str]) -> OsimModel:
    """Read an OpenSim model file.

    Parameters
    ----------
    path
        The ``.osim`` file.

    Returns
    -------
    OsimModel
        Bodies, joints and coordinates, muscles with their path points in body frames, wrap
        spheres and the other forces; lengths in metres, forces in newtons.

    Raises
    ------
    OsimError
        If the file is missing or is not XML (with the line and column), has no ``Model``, has
        an unknown unit, a muscle without a path (fewer than 2 path points), a location that is
        not 3 finite numbers, or a socket frame that does not resolve to a body.

    Examples
    --------
    >>> m = read_osim("tests/data/UPAT_Eye_Model_Passive_Pulleys_v4.osim")  # doctest: +SKIP
    >>> m.eye_joint().name  # doctest: +SKIP
    'Right_Eye_Joint'
    """
    source = os.fspath(path)
    try:
        with open(source, "rb") as fh:
            tree = ET.parse(fh)
    except FileNotFoundError:
        raise OsimError(f"{source}: no such file") from None
    except ET.ParseError as exc:
        line = getattr(exc, "position", (0, 0))[0]
        raise OsimError(f"{source}: not well-formed XML at line {line}: {exc}") from None
    except (OSError, ValueError) as exc:
        raise OsimError(f"{source}: cannot read the file: {exc}") from None
    reader = _Reader(source)
    try:
        return reader.model(tree.getroot())
    except OsimError:
        raise
    except (ValueError, TypeError, AttributeError, KeyError, IndexError, ZeroDivisionError,
            RecursionError, OverflowError) as exc:  # a shape of file this reader did not foresee
        raise OsimError(f"{source}: cannot read the model: {type(exc).__name__}: {exc}") from None
