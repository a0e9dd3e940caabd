"""One result contract: "converged" is checked apart from the solver, names and types agree everywhere.

Each solver is handed a component that lies (a rootfinder, a QP backend, a
closed form or an integrator that reports success with a wrong answer): the
result must not be "converged".  Then the shared names (``forces``,
``drive``, ``residual_torque_Nm``), the type of ``iterations``, the one home
of the 50 deg limit, the force rule shared with the command line, and the
project's wording in the sources.
"""

from __future__ import annotations

import importlib
import math
import pathlib
import re
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

import eyecontrol
import eyecontrol.direct.newton as newton
import eyecontrol.inverse.closed_form as closed_form
from eyecontrol import InvalidInput, NotConverged, limits
from eyecontrol.cli import _common
from eyecontrol.direct import NOT_REPORTED, THETA_MAX_DEFAULT

simulate_module = importlib.import_module("eyecontrol.simulate")  # the package exports the function by that name

F = np.array([0.5635, 0.4786, 0.5026, 0.5867])  # Figure 14's forces [N]
DEG = math.pi / 180


def test_a_rootfinder_that_claims_success_is_not_believed(monkeypatch):
    """A rootfinder that returns its start with a zero residual output: the answer is checked at x."""
    def lying(params, model, solver, tol, max_iter, jit):
        n = 2 if model == "listing" else 3
        x0, f = ca.MX.sym("x0", n), ca.MX.sym("f", 4)
        return ca.Function("lying", [x0, f], [x0, ca.MX.zeros(3)])

    monkeypatch.setattr(newton, "_rootfinder", lying)
    for model in ("listing", "pulley"):
        with pytest.raises(NotConverged, match="torque residual") as info:
            eyecontrol.direct_newton(F, model=model)
        assert not info.value.result.converged and info.value.result.residual > 1e-4
        batch = np.tile(F, (3, 1))
        with pytest.raises(NotConverged, match="in 3 of 3 cases"):
            eyecontrol.direct_newton(batch, model=model, jit=False)


def test_a_qp_backend_that_claims_success_is_not_believed(monkeypatch):
    import qpsolvers

    wrong = SimpleNamespace(found=True, x=np.full(4, 0.5), y=None, z_box=None, extras={})
    monkeypatch.setattr(qpsolvers, "solve_problem", lambda *a, **k: wrong)
    with pytest.raises(NotConverged, match="do not hold the orientation") as info:
        eyecontrol.qp_forces(0.2, 20 * DEG, solver="osqp")
    assert info.value.result.residual > 1e-4 and not info.value.result.converged


def test_a_wrong_closed_form_is_not_believed(monkeypatch):
    right = closed_form._closed_form
    monkeypatch.setattr(closed_form, "_closed_form", lambda *a: right(*a) + np.array([0.1, 0.0, 0.0, 0.0]))
    with pytest.raises(NotConverged, match="equilibrium residual"):
        eyecontrol.closed_form_forces(0.3, 20 * DEG)


def test_an_integration_that_drifts_is_not_believed(monkeypatch):
    """A start quaternion off the unit sphere: the drift of |q| is the simulation's independent check."""
    right = simulate_module.rotvec_to_quat
    monkeypatch.setattr(simulate_module, "rotvec_to_quat", lambda u: 1.01 * right(u))
    with pytest.raises(NotConverged, match="drifted") as info:
        eyecontrol.simulate(F, duration=0.1, n_points=5)
    assert info.value.result.residual > 1e-3


def test_absurd_settings_never_converge_at_primary():
    """The overflowing iteration limit and the absurd tolerance are refused, not "converged" at theta = 0."""
    for kw in (dict(max_iter=2**63), dict(tol=1e300)):
        for solve in (eyecontrol.direct_newton, eyecontrol.direct_recursive):
            with pytest.raises(InvalidInput, match="outside the supported range"):
                solve(F, **kw)
    with pytest.raises(InvalidInput, match="outside the supported range"):
        eyecontrol.qp_forces_exact(0.2, 0.3, tone=1e308)


def test_one_name_per_quantity():
    sim = eyecontrol.simulate(drive=[0.8, 0.7, 0.7, 0.8], duration=0.05, n_points=5)
    assert sim.forces.shape == (5, 4) and not hasattr(sim, "tension")
    inv = eyecontrol.closed_form_forces(0.3, 20 * DEG)
    dirc = eyecontrol.direct_newton(inv.forces)
    # the equilibrium torque residual per case has one name and one unit [N m]
    assert inv.residual_torque_Nm.shape == () and dirc.residual_torque_Nm.shape == ()
    assert not hasattr(dirc, "residuals")
    assert inv.residual == float(inv.residual_torque_Nm) and dirc.residual == float(dirc.residual_torque_Nm)


def test_iterations_an_int_for_one_case_an_array_for_a_batch():
    alpha, theta = np.array([0.1, 0.2, 0.3]), np.array([0.1, 0.2, 0.3])
    for solve in (eyecontrol.closed_form_forces, eyecontrol.qp_forces_exact,
                  lambda a, t: eyecontrol.qp_forces(a, t, solver="osqp")):
        one, batch = solve(0.1, 0.1), solve(alpha, theta)
        assert isinstance(one.iterations, int) and batch.iterations.shape == (3,)
        assert batch.iterations.dtype.kind == "i"
    forces = eyecontrol.closed_form_forces(alpha, theta).forces
    for solve in (eyecontrol.direct_recursive, eyecontrol.direct_newton):
        one, batch = solve(forces[0]), solve(forces)
        assert isinstance(one.iterations, int) and one.iterations > 0
        assert batch.iterations.shape == (3,) and batch.iterations.dtype.kind == "i"
    assert np.all(eyecontrol.direct_newton(forces).iterations == NOT_REPORTED)  # a mapped rootfinder
    sim1 = eyecontrol.simulate(forces[0], duration=0.05, n_points=3)
    simb = eyecontrol.simulate(forces, duration=0.05, n_points=3)
    assert isinstance(sim1.iterations, int) and sim1.iterations > 0 and simb.iterations.shape == (3,)


def test_the_50_deg_limit_has_one_home():
    assert eyecontrol.inverse.THETA_MAX_DEG is limits.THETA_MAX_DEG
    assert THETA_MAX_DEFAULT == math.radians(limits.THETA_MAX_DEG)
    assert not (pathlib.Path(eyecontrol.__file__).parent / "inverse" / "validation.py").exists()


def test_the_command_line_checks_forces_by_the_apis_rule():
    # the CLI's own copy used to accept 1e308 N, which then crashed inside CasADi
    with pytest.raises(InvalidInput, match="--forces must be at most 100 N"):
        _common.check_forces([1e308, 0, 0, 0])
    np.testing.assert_array_equal(_common.check_forces(list(F)), F)


def test_sources_speak_of_the_project():
    # "task" is a name of the code (a sweep's task, a worker's task); the process words are these
    words = re.compile(r"\b(" + "|".join(["iss" + "ue", "tick" + "et"]) + r")\b", re.I)
    root = pathlib.Path(eyecontrol.__file__).parent.parent
    found = [f"{p.relative_to(root)}:{i}" for folder in ("eyecontrol", "tests", "benchmarks")
             for p in (root / folder).rglob("*.py")
             for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if words.search(line)]
    assert not found, found
