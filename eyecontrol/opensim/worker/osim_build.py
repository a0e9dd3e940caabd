"""Build an ``opensim.Model`` from the model specification of :func:`eyecontrol.opensim.model.model_spec`.

Only OpenSim calls live here; every number and expression comes from the
specification, whose layout is documented in :mod:`eyecontrol.opensim.model`.
"""

from __future__ import annotations

import opensim as osim

__all__ = ["build_model", "eye_muscles", "muscle_forces"]


def _vec3(x) -> osim.Vec3:
    return osim.Vec3(*(float(v) for v in x))


def eye_muscles(eye: dict) -> list[dict]:
    """An eye's muscles in the specification's order (``recti`` in a specification of the four-recti bridge)."""
    return eye["muscles"] if "muscles" in eye else eye["recti"]


def _route(path, entry: dict, frames: dict, sphere) -> None:
    """The muscle's path points in order, wrapped on the globe's sphere over its last segment only."""
    for label, frame, x in entry["points"]:
        path.appendNewPathPoint(f"{entry['path_name']}_{label}", frames[frame], _vec3(x))
    path.addPathWrap(sphere)
    wrap = path.updWrapSet().get(0)
    n = len(entry["points"])
    wrap.set_range(0, n - 1)  # 1-based point indices
    wrap.set_range(1, n)


def _actuator(spec: dict, entry: dict):
    act_spec = spec["actuator"]
    if act_spec["type"] == "path-actuator":
        act = osim.PathActuator()
        act.set_optimal_force(act_spec["optimal_force"])
    else:
        act = osim.DeGrooteFregly2016Muscle()
        # the muscle's own properties (its f_max, l_opt, tendon slack) over the shared ones
        for name, value in dict(act_spec["properties"], **entry.get("properties", {})).items():
            getattr(act, f"set_{name}")(value)
        act.set_default_activation(entry["default_activation"])
    act.setMinControl(entry.get("min_control", act_spec["min_control"]))
    act.setMaxControl(entry.get("max_control", act_spec["max_control"]))
    return act


def _add_eye(model: osim.Model, head: osim.Body, spec: dict, eye: dict) -> None:
    J = eye["inertia"]
    globe = osim.Body(eye["globe"], eye["mass"], osim.Vec3(0), osim.Inertia(J, J, J, 0.0, 0.0, 0.0))
    model.addBody(globe)
    joint = osim.GimbalJoint(eye["joint"], head, _vec3(eye["centre"]), osim.Vec3(0), globe, osim.Vec3(0), osim.Vec3(0))
    for k, name in enumerate(eye["coordinates"]):
        coord = joint.upd_coordinates(k)
        coord.setName(name)
        coord.setRangeMin(-eye["coordinate_range"])
        coord.setRangeMax(eye["coordinate_range"])
    model.addJoint(joint)

    sphere = osim.WrapSphere()
    sphere.setName(eye["sphere"])
    sphere.set_radius(eye["radius"])
    globe.addWrapObject(sphere)

    elastic = osim.ExpressionBasedBushingForce(eye["elasticity"]["name"], head, _vec3(eye["centre"]), osim.Vec3(0),
                                               globe, osim.Vec3(0), osim.Vec3(0))
    mx, my, mz = eye["elasticity"]["moments"]
    elastic.setMxExpression(mx)
    elastic.setMyExpression(my)
    elastic.setMzExpression(mz)
    model.addForce(elastic)
    for damper_spec in eye["dampers"]:
        damper = osim.ExpressionBasedPointToPointForce()
        damper.setName(damper_spec["name"])
        damper.setBody1Name(eye["globe"])  # the points are read in the bodies' own frames
        damper.setBody2Name(head.getName())
        damper.setPoint1(_vec3(damper_spec["globe_point"]))
        damper.setPoint2(_vec3(damper_spec["head_point"]))
        damper.setExpression(damper_spec["expression"])
        model.addForce(damper)

    frames = {"head": head, "globe": globe}
    for entry in eye_muscles(eye):
        act = _actuator(spec, entry)
        act.setName(entry["name"])
        _route(act.updGeometryPath(), entry, frames, sphere)
        model.addForce(act)
        passive_spec = entry.get("passive")
        if passive_spec is not None:
            passive = osim.ExpressionBasedPathForce()
            passive.setName(passive_spec["name"])
            passive.setClampStretch(False)
            passive.setExpression(passive_spec["expression"])
            passive.set_path(osim.GeometryPath())  # set_path copies: route the force's own copy
            _route(osim.GeometryPath.safeDownCast(passive.updPath()), dict(entry, path_name=passive_spec["name"]),
                   frames, sphere)
            model.addForce(passive)


def muscle_forces(model: osim.Model, spec: dict) -> list[tuple[dict, object, object]]:
    """``(muscle spec, actuator, passive force or None)`` for every muscle of every eye, in spec order."""
    out = []
    forces = model.updForceSet()
    for eye in spec["eyes"]:
        for entry in eye_muscles(eye):
            passive = entry.get("passive")
            out.append((entry, osim.PathActuator.safeDownCast(forces.get(entry["name"])),
                        None if passive is None else osim.ExpressionBasedPathForce.safeDownCast(
                            forces.get(passive["name"]))))
    return out


def _rest_lengths(model: osim.Model, spec: dict) -> None:
    """Passive rest lengths, and tendon slack where the muscle has none of its own, from the paths at primary
    position (all coordinates zero): the fibre is then at its optimal length there."""
    state = model.initSystem()
    model.realizePosition(state)
    shared = spec["actuator"]["properties"]
    for entry, act, passive in muscle_forces(model, spec):
        muscle = osim.DeGrooteFregly2016Muscle.safeDownCast(act)
        length = muscle.getGeometryPath().getLength(state)
        own = entry.get("properties", {})
        if "tendon_slack_length" not in own:
            muscle.set_tendon_slack_length(length - own.get("optimal_fiber_length", shared["optimal_fiber_length"]))
        passive.set_resting_length(length)


def build_model(spec: dict) -> osim.Model:
    """The model of ``spec``, connected and initialisable (``initSystem`` is left to the caller)."""
    model = osim.Model()
    model.setName(spec["name"])
    model.setGravity(_vec3(spec["gravity"]))
    head = osim.Body(spec["head"], 0.0, osim.Vec3(0), osim.Inertia(0.0, 0.0, 0.0))
    model.addBody(head)
    model.addJoint(osim.WeldJoint(spec["head_joint"], model.getGround(), osim.Vec3(0),
                                  _vec3(spec["head_orientation"]), head, osim.Vec3(0), osim.Vec3(0)))
    for eye in spec["eyes"]:
        _add_eye(model, head, spec, eye)
    model.finalizeConnections()
    if spec["actuator"]["type"] == "degroote":
        _rest_lengths(model, spec)
        model.finalizeConnections()
    return model
