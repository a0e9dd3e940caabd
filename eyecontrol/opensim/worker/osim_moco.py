"""The saccade as a MocoStudy (MocoCasADiSolver), set up from a task of :mod:`eyecontrol.opensim.moco`.

The task gives the model specification (DeGroote muscles), the start and
end states (coordinates, zero speeds, activations), the duration (fixed) or
its bounds (free), the goal weights and the solver settings.  Moco's own
defaults are kept where the task says nothing: Hermite-Simpson collocation,
finite-difference derivatives and IPOPT with a limited-memory Hessian, and
its default initial guess, on a coarse mesh first when the task gives
``coarse_intervals`` (its solution is then the fine mesh's guess).  The task
adds the mesh, IPOPT's tolerances, one
thread (``parallel``) and variables scaled by their bounds: the activations
are ~1e-3 (``f_max`` is far above the plant's tensions), and unscaled IPOPT
does not converge in 400 iterations even on 10 intervals.
"""

from __future__ import annotations

import numpy as np
import opensim as osim

from osim_build import build_model, eye_muscles

__all__ = ["solve"]


def _problem(study: osim.MocoStudy, task: dict) -> None:
    spec = task["spec"]
    eye = spec["eyes"][0]
    problem = study.updProblem()
    problem.setModelAsCopy(build_model(spec))
    if task["duration"] is not None:
        problem.setTimeBounds(0.0, task["duration"])
    else:
        lo, hi = task["time_bounds"]
        problem.setTimeBounds(osim.MocoInitialBounds(0.0), osim.MocoFinalBounds(lo, hi))
    lim, speed = task["coordinate_bound"], task["speed_bound"]
    for name, q0, q1 in zip(eye["coordinates"], task["q0"], task["q1"]):
        path = f"/jointset/{eye['joint']}/{name}"
        problem.setStateInfo(f"{path}/value", osim.MocoBounds(-lim, lim), osim.MocoInitialBounds(q0),
                             osim.MocoFinalBounds(q1))
        problem.setStateInfo(f"{path}/speed", osim.MocoBounds(-speed, speed), osim.MocoInitialBounds(0.0),
                             osim.MocoFinalBounds(0.0))
    amax = task["control_bound"]
    for entry, a0, a1 in zip(eye_muscles(eye), task["a0"], task["a1"]):
        path = f"/forceset/{entry['name']}"
        problem.setStateInfo(f"{path}/activation", osim.MocoBounds(0.0, amax), osim.MocoInitialBounds(a0),
                             osim.MocoFinalBounds(a1))
        problem.setControlInfo(path, osim.MocoBounds(0.0, amax))
    problem.addGoal(osim.MocoControlGoal("effort", task["effort_weight"]))
    if task["time_weight"] > 0:
        problem.addGoal(osim.MocoFinalTimeGoal("time", task["time_weight"]))


def solve(task: dict) -> dict:
    """Solve the study; the trajectory, Moco's status, IPOPT's iterations and the solver's own time."""
    study = osim.MocoStudy()
    study.setName("eyecontrol_saccade")
    _problem(study, task)
    solver = study.initCasADiSolver()
    solver.set_num_mesh_intervals(task["intervals"])
    solver.set_optim_convergence_tolerance(task["tolerance"])
    solver.set_optim_constraint_tolerance(task["constraint_tolerance"])
    solver.set_optim_max_iterations(task["max_iterations"])
    solver.set_parallel(task["parallel"])
    solver.set_scale_variables_using_bounds(task["scale_variables"])
    solver.set_optim_ipopt_print_level(task.get("print_level", 0))
    solver.set_verbosity(1 if task.get("print_level", 0) else 0)
    iterations, seconds = 0, 0.0
    coarse = task.get("coarse_intervals")
    if coarse:
        # mesh continuation: from Moco's default guess on the fine mesh IPOPT stops far from the optimum
        solver.set_num_mesh_intervals(coarse)
        first = study.solve()
        if not first.success():
            first.unseal()
        iterations, seconds = first.getNumIterations(), first.getSolverDuration()
        solver.set_num_mesh_intervals(task["intervals"])
        solver.setGuess(first)
    solution = study.solve()
    success = bool(solution.success())
    if not success:
        solution.unseal()
    return {
        "success": success,
        "status": solution.getStatus(),
        "iterations": iterations + solution.getNumIterations(),
        "coarse_iterations": iterations,
        "solver_duration_s": seconds + solution.getSolverDuration(),
        "objective": solution.getObjective(),
        "time": np.asarray(solution.getTimeMat()).tolist(),
        "state_names": list(solution.getStateNames()),
        "states": np.asarray(solution.getStatesTrajectoryMat()).tolist(),
        "control_names": list(solution.getControlNames()),
        "controls": np.asarray(solution.getControlsTrajectoryMat()).tolist(),
    }
