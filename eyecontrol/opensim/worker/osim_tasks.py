"""The worker's tasks on a built model: export, load check, path kinematics, accelerations, forward simulation.

Each task takes the task's JSON (a dict) and returns a JSON-ready dict.
States are set through the model's coordinates in the order the
specification lists them (every eye's ``coordinates``); controls in the
order of its muscles (every eye's ``muscles``).
"""

from __future__ import annotations

import numpy as np
import opensim as osim

from osim_build import build_model, muscle_forces

__all__ = ["TASKS"]


def _coordinates(model: osim.Model, spec: dict) -> list:
    cs = model.getCoordinateSet()
    return [cs.get(name) for eye in spec["eyes"] for name in eye["coordinates"]]


def _set_state(model: osim.Model, state, coords: list, q, qdot) -> None:
    for coord, value, speed in zip(coords, q, qdot):
        coord.setValue(state, float(value), False)
        coord.setSpeedValue(state, float(speed))
    model.assemble(state)


def export(task: dict) -> dict:
    """Build the model, initialise it once and write it to ``task["path"]``."""
    model = build_model(task["spec"])
    model.initSystem()
    model.printToXML(task["path"])
    return {"path": task["path"], "forces": model.getForceSet().getSize(), "bodies": model.getBodySet().getSize()}


def load(task: dict) -> dict:
    """Load a model file and initialise it, with every log message OpenSim emits on the way."""
    sink = osim.StringLogSink()
    osim.Logger.addSink(sink)
    osim.Logger.setLevelString("Info")
    try:
        model = osim.Model(task["path"])
        state = model.initSystem()
        model.realizeDynamics(state)
    finally:
        osim.Logger.removeSink(sink)
    forces = model.getForceSet()
    return {
        "log": sink.getString(),
        "forces": {forces.get(i).getName(): forces.get(i).getConcreteClassName() for i in range(forces.getSize())},
        "coordinates": [model.getCoordinateSet().get(i).getName()
                        for i in range(model.getCoordinateSet().getSize())],
        "bodies": [model.getBodySet().get(i).getName() for i in range(model.getBodySet().getSize())],
    }


def points(task: dict) -> dict:
    """Every muscle path point's location in the head frame at primary position, by point name."""
    spec = task["spec"]
    model = build_model(spec)
    state = model.initSystem()
    model.realizePosition(state)
    head = model.getBodySet().get(spec["head"])
    out = {}
    for _, act, _ in muscle_forces(model, spec):
        path = act.getGeometryPath()
        pps = path.getPathPointSet()
        for i in range(pps.getSize()):
            pp = pps.get(i)
            x = pp.getParentFrame().findStationLocationInAnotherFrame(state, pp.getLocation(state), head)
            out[pp.getName()] = [x.get(k) for k in range(3)]
    return {"points": out}


def paths(task: dict) -> dict:
    """Path length [m] and lengthening speed [m/s] of every muscle at each ``(q, qdot)`` of ``task["states"]``."""
    spec = task["spec"]
    model = build_model(spec)
    state = model.initSystem()
    coords = _coordinates(model, spec)
    muscles = muscle_forces(model, spec)
    lengths, speeds = [], []
    for q, qdot in zip(task["q"], task["qdot"]):
        _set_state(model, state, coords, q, qdot)
        model.realizeVelocity(state)
        lengths.append([act.getGeometryPath().getLength(state) for _, act, _ in muscles])
        speeds.append([act.getGeometryPath().getLengtheningSpeed(state) for _, act, _ in muscles])
    return {"length": lengths, "lengthening_speed": speeds}


def _controlled(task: dict) -> tuple[osim.Model, object, list]:
    """The task's model under its constant ``controls`` (a PrescribedController), initialised; its coordinates."""
    spec = task["spec"]
    model = build_model(spec)
    controller = osim.PrescribedController()
    controller.setName("constant_controls")
    for (entry, act, _), value in zip(muscle_forces(model, spec), task["controls"]):
        controller.addActuator(act)
        controller.prescribeControlForActuator(entry["name"], osim.Constant(float(value)))
    model.addController(controller)
    state = model.initSystem()
    return model, state, _coordinates(model, spec)


def accelerations(task: dict) -> dict:
    """Generalised accelerations at each ``(q, qdot)`` under the constant ``task["controls"]``."""
    model, state, coords = _controlled(task)
    out = []
    for q, qdot in zip(task["q"], task["qdot"]):
        _set_state(model, state, coords, q, qdot)
        model.realizeAcceleration(state)
        out.append([c.getAccelerationValue(state) for c in coords])
    return {"qddot": out}


def simulate(task: dict) -> dict:
    """Integrate from rest at ``task["q0"]`` under constant controls; coordinates sampled at ``task["t"]``."""
    spec = task["spec"]
    model, state, coords = _controlled(task)
    _set_state(model, state, coords, task["q0"], np.zeros(len(coords)))
    muscles = [osim.DeGrooteFregly2016Muscle.safeDownCast(act) for _, act, _ in muscle_forces(model, spec)]
    if task.get("activation0") is not None:
        for muscle, a in zip(muscles, task["activation0"]):
            muscle.setActivation(state, float(a))
    manager = osim.Manager(model)
    manager.setIntegratorMethod(getattr(osim.Manager, "IntegratorMethod_" + task.get("integrator", "RungeKuttaMerson")))
    manager.setIntegratorAccuracy(task["accuracy"])
    manager.setIntegratorMaximumStepSize(task.get("max_step", 1.0))
    state.setTime(0.0)
    manager.initialize(state)
    q, qdot, activation = [], [], []
    for t in task["t"]:
        if t > 0.0:
            state = manager.integrate(float(t))
        q.append([c.getValue(state) for c in coords])
        qdot.append([c.getSpeedValue(state) for c in coords])
        if spec["actuator"]["type"] == "degroote":
            activation.append([m.getActivation(state) for m in muscles])
    return {"t": list(task["t"]), "q": q, "qdot": qdot, "activation": activation or None}


TASKS = {"export": export, "load": load, "points": points, "paths": paths, "accelerations": accelerations,
         "simulate": simulate}
