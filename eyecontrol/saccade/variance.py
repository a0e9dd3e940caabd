"""Endpoint variance of a saccade under signal-dependent noise in the drives.

Noise model (Harris & Wolpert 1998, Nature 394:780).  Each drive carries
white noise whose standard deviation is proportional to the drive: the
muscle receives ``N_i (1 + k xi_i(t))`` with ``xi_i`` independent unit white
noise and ``k`` the noise constant [s^0.5].  The noise is a Wiener
increment: over a step of length ``h`` it adds variance ``k^2 N_i^2 h``, so
the variance does not depend on the grid (noise drawn per interval would).

Where it enters.  The noise acts on the drive ``N`` and enters the
activation dynamics, eq. (15), with the activation time constant::

    d dF/dt = (dN - dF) / tau_act.

Eq. (15) switches to ``tau_deact`` where the active state falls, but it is
not differentiable where the plan rests (``P+ = P- = 0``: the OCP's split
controls give no branch of their own there, and every muscle rests at the
start, at the end and through the fixation period).  Following the plan's
branch instead would make a drive's weight jump by ``(tau_act /
tau_deact)^2 = 2.8`` where its active state turns from rising to falling,
a step in the cost that the plan would shape itself around.  With one time
constant the weights are smooth in the trajectory.  The mechanics (eq. 10)
are linearised along the trajectory by CasADi's AD of an RK4 step of the
OCP's ODE over each of its steps (cut in parts of at most 0.5 ms, where RK4
is stable on the plant's viscous mode).  The OCP's step Jacobian holds the
split controls ``P`` fixed, under which ``F`` integrates ``P`` and a
perturbation of ``F`` would never decay; holding the drive ``N`` fixed
instead is the physiological reading (the plan is the drive, the active
state follows it), so the step used here integrates the same ODE with
``dF/dt`` given the decay ``-(F - F_planned(t)) / tau_act`` (zero on the plan).

Fixation period.  The cost is the mean of the orientation's variance
``E |e(t)|^2`` (``e`` the rotation vector of the error, torsion included)
over ``[T, T + T_fix]``.  After ``T`` the drives hold the target, and the
linearised plant at rest there, ``de/dt = A_r de``, is propagated
analytically: the weight of the state's covariance at ``T`` is
``W = (1/T_fix) int_0^T_fix exp(A_r' s) C' C exp(A_r s) ds`` (``C`` maps the
state to ``e``), computed exactly as a matrix exponential of the Kronecker
sum ``A_r' (+) A_r'`` (``W = C' C`` for ``T_fix = 0``).

Weights.  With ``Phi_j`` the state transition from node ``j`` to ``T``
(products of the step Jacobians), the variance is::

    V = sum_j sum_i s_ij int_step_j N_i^2 dt,
    s_ij = k^2 / tau_act^2 * (g_i(t_j) + g_i(t_j+1)) / 2,
    g_i(t_j) = e_Fi' Phi_j' W Phi_j e_Fi,

the squared sensitivity of the post-saccadic orientation to the noise in
drive ``i`` at ``t_j``, found by the backward recursion ``P_j = A_j' P_j+1
A_j``, ``P_S = W``; the average of the two ends makes the step's weight
second-order accurate.  ``ds_ij / dT`` (the same recursion differentiated in
the step length) lets the NLP trade variance against time correctly.

Fixed point.  The weights depend on the trajectory (weakly: through the
linearisation of the geometry along the path) and on the duration.  The
solver (:mod:`eyecontrol.saccade.solve`) iterates solve -> weights -> solve,
later solves warm-started, until the weights computed from a solution differ
from those it was solved with by at most ``FIXED_POINT_TOL`` (1e-4,
relative): 3-7 solves at 5-40 deg, the changes falling from ~0.1 to ~1e-3 to
below 1e-4.  At the fixed point the weights are the squared sensitivities of
its own trajectory, and, with their duration slopes in the NLP, it is
stationary for ``V`` in the duration; what it neglects is the derivative of
the weights in the states, that of the plant's linearisation along the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import InvalidInput
from ..geometry import quat_multiply
from ..params import PlantParams
from ..plant import Plant, build_plant
from .ocp import MAX_STEP_S, _split_dynamics, muscle_params, n_controls

RK4_STEP_S = MAX_STEP_S["rk4"]  # the longest RK4 step of the linearisation [s] (see _linearisation)

__all__ = ["NoiseWeights", "noise_weights", "fixation_weight", "orientation_error_matrix", "drive_squares",
           "endpoint_variance"]


@dataclass(frozen=True)
class NoiseWeights:
    """The noise weights of one trajectory's steps.

    Attributes
    ----------
    weights : (S, n_drives) ``s_ij`` [rad^2 / (N^2 s)]: the variance per unit ``int N_i^2 dt``.
    d_weights_dT : (S, n_drives) their derivative in the duration, the path held by step index.
    duration_s : the duration ``T`` they were computed at.
    """

    weights: np.ndarray
    d_weights_dT: np.ndarray
    duration_s: float

    def evened(self) -> "NoiseWeights":
        """Each drive's weight averaged over the saccade and independent of the duration (a homotopy's start)."""
        mean = np.broadcast_to(self.weights.mean(axis=0), self.weights.shape).copy()
        return NoiseWeights(weights=mean, d_weights_dT=np.zeros_like(mean), duration_s=self.duration_s)

    def variance(self, squares: np.ndarray) -> float:
        """``V = sum s_ij int N_ij^2 dt`` [rad^2] for the per-step ``int N^2 dt`` [N^2 s] (:func:`drive_squares`)."""
        return float(np.sum(self.weights * squares))


@lru_cache(maxsize=16)
def _linearisation(params: PlantParams, muscle: str, parts: int = 1) -> tuple[ca.Function, ca.Function, float]:
    """``step(x, P, h, F0) -> (A, dA/dh)``, ``rate_jac(x) -> A_c`` at rest, and ``tau_act``.

    ``parts`` RK4 steps of ``h / parts`` of the OCP's ODE with the active states pulled back to the
    plan ``F0 + s dF/dt`` at the rate ``1 / tau_act`` (see the module
    docstring); ``F0``, the planned active state at the step's start, is an
    input that is not differentiated.  RK4 is stable on the plant's 0.3 ms
    viscous mode up to steps of 0.8 ms: longer OCP steps (its exponential
    integrator takes up to 1.5 ms) are cut into ``parts``.
    """
    plant = build_plant(params, muscle)
    rate, _ = _split_dynamics(plant)
    mp = muscle_params(plant)
    nx, n, nu = plant.nx, plant.nu, n_controls(plant)
    x, P = ca.SX.sym("x", nx), ca.SX.sym("P", nu)
    h, F0 = ca.SX.sym("h"), ca.SX.sym("F0", n)
    F_dot = P[:n] / mp.tau_act - P[n:] / mp.tau_deact

    def f(y: ca.SX, s: ca.SX | float) -> ca.SX:
        pull = (y[7:7 + n] - F0 - s * F_dot) / mp.tau_act
        return rate(y, P) - ca.vertcat(ca.DM.zeros(7), pull, ca.DM.zeros(nx - 7 - n))

    x1, d = x, h / parts
    for i in range(parts):
        s0 = i * d
        k1 = f(x1, s0)
        k2 = f(x1 + d / 2 * k1, s0 + d / 2)
        k3 = f(x1 + d / 2 * k2, s0 + d / 2)
        k4 = f(x1 + d * k3, s0 + d)
        x1 = x1 + d / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    A = ca.jacobian(x1, x)
    dA = ca.reshape(ca.jacobian(ca.vec(A), h), nx, nx)
    step = ca.Function("noise_step", [x, P, h, F0], [A, dA], {"cse": True})
    rest = ca.substitute(ca.jacobian(f(x, 0.0), x), ca.vertcat(P, F0), ca.vertcat(ca.DM.zeros(nu), x[7:7 + n]))
    return step, ca.Function("noise_rate_jac_rest", [x], [rest]), mp.tau_act


def orientation_error_matrix(q_target: np.ndarray, nx: int) -> np.ndarray:
    """``C`` (3 x nx): the rotation vector ``2 vec(q_target^* dq)`` of a small change ``dq`` of the quaternion."""
    conj = np.asarray(q_target, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])
    C = np.zeros((3, nx))
    C[:, :4] = 2.0 * np.array([quat_multiply(conj, e)[1:] for e in np.eye(4)]).T
    return C


def fixation_weight(A_rest: np.ndarray, C: np.ndarray, period: float) -> np.ndarray:
    """``W = (1/T_fix) int_0^T_fix exp(A' s) C' C exp(A s) ds`` (``C' C`` for ``T_fix = 0``).

    Exact: with ``B = A' (+) A'`` (Kronecker sum), ``vec(exp(A' s) Q exp(A s)) =
    exp(B s) vec(Q)``, and ``int_0^t exp(B s) ds`` is the upper right block of
    ``exp([[B, I], [0, 0]] t)`` (Van Loan 1978).  ``B``'s eigenvalues are sums of
    two of ``A``'s, so the exponential stays bounded for a stable plant.
    """
    Q = C.T @ C
    if period == 0.0:
        return Q
    n = A_rest.shape[0]
    eye = np.eye(n)
    B = np.kron(A_rest.T, eye) + np.kron(eye, A_rest.T)
    big = np.zeros((2 * n * n, 2 * n * n))
    big[:n * n, :n * n] = B * period
    big[:n * n, n * n:] = np.eye(n * n) * period
    from scipy.linalg import expm  # here, not at the top: importing scipy.linalg costs 0.1-0.4 s per command

    integral = expm(big)[:n * n, n * n:]
    W = (integral @ Q.ravel(order="F")).reshape(n, n, order="F") / period
    return 0.5 * (W + W.T)


def drive_squares(X: np.ndarray, U: np.ndarray, substeps: int, h: float | np.ndarray) -> np.ndarray:
    """(S, N) ``int_step N_i^2 dt`` [N^2 s] for steps of length ``h`` [s] (one, or (S,)): the drive
    ``F + P+ - P-`` is linear in time over a step.  ``U`` (K, 2 N) holds the split controls of N muscles."""
    P = np.repeat(np.asarray(U, dtype=float), substeps, axis=0)
    n = P.shape[1] // 2
    n0 = X[:-1, 7:7 + n] + P[:, :n] - P[:, n:]
    n1 = X[1:, 7:7 + n] + P[:, :n] - P[:, n:]
    return np.reshape(h, (-1, 1)) / 3.0 * (n0 * n0 + n0 * n1 + n1 * n1)


def noise_weights(plant: Plant, X: np.ndarray, U: np.ndarray, T: float, substeps: int, noise_constant: float,
                  fixation_period: float, *, fractions: np.ndarray) -> NoiseWeights:
    """The noise weights ``s_ij`` and ``ds_ij / dT`` of a trajectory (see the module docstring).

    Parameters
    ----------
    plant : the plant with a muscle model (one eye).
    X : (S + 1, nx) node states (unscaled); U : (K, 2 N) split controls of the N muscles; T : duration [s].
    substeps : lifted integration steps per control interval (``S = K substeps``).
    noise_constant : ``k`` [s^0.5]; fixation_period : ``T_fix`` [s].
    fractions : (S,) each step's fraction of ``T``, the plan's mesh
        (:attr:`eyecontrol.saccade.ocp.SaccadeProblem.step_fractions`).
    """
    X = np.asarray(X, dtype=float)
    S, nx = X.shape[0] - 1, X.shape[1]
    F = slice(7, 7 + plant.nu)  # the active states: the noise enters there
    delta = _fractions(fractions, S)
    step, rate_jac, tau_act = _linearisation(plant.params, plant.muscle,
                                             max(1, math.ceil(T * float(np.max(delta)) / RK4_STEP_S)))
    P = np.repeat(np.asarray(U, dtype=float), substeps, axis=0)
    A, dA = step.map(S)(X[:-1].T, P.T, T * delta[None], X[:-1, F].T)
    A = np.array(A).reshape(nx, S, nx).transpose(1, 0, 2)
    # d/dT = d/dh dh/dT, h = T delta
    dA = np.array(dA).reshape(nx, S, nx).transpose(1, 0, 2) * delta[:, None, None]
    q1 = X[-1, :4] / np.linalg.norm(X[-1, :4])
    A_rest = np.array(rate_jac(X[-1]))
    Pn = fixation_weight(A_rest, orientation_error_matrix(q1, nx), fixation_period)
    dPn = np.zeros_like(Pn)
    g, dg = np.empty((S + 1, plant.nu)), np.empty((S + 1, plant.nu))
    g[S], dg[S] = np.diag(Pn)[F], 0.0  # the active states' rows: the noise enters there
    for j in range(S - 1, -1, -1):
        Aj, dAj = A[j], dA[j]
        PA = Pn @ Aj
        dPn = dAj.T @ PA + PA.T @ dAj + Aj.T @ dPn @ Aj
        Pn = Aj.T @ PA
        g[j], dg[j] = np.diag(Pn)[F], np.diag(dPn)[F]
    gain = (noise_constant / tau_act) ** 2
    return NoiseWeights(weights=gain * 0.5 * (g[:-1] + g[1:]), d_weights_dT=gain * 0.5 * (dg[:-1] + dg[1:]),
                        duration_s=float(T))


def endpoint_variance(plant: Plant, X: np.ndarray, U: np.ndarray, T: float, substeps: int,
                      noise_constant: float, fixation_period: float, *,
                      fractions: np.ndarray) -> tuple[float, NoiseWeights]:
    """The fixation-period variance ``V`` [rad^2] of a trajectory on the mesh ``fractions``
    (:func:`noise_weights`), and its noise weights."""
    nw = noise_weights(plant, X, U, T, substeps, noise_constant, fixation_period, fractions=fractions)
    h = T * np.asarray(fractions, dtype=float).ravel()  # checked by noise_weights
    return nw.variance(drive_squares(np.asarray(X, dtype=float), U, substeps, h)), nw


def _fractions(fractions: np.ndarray, n_steps: int) -> np.ndarray:
    """The step fractions, checked: ``n_steps`` positive numbers that sum to 1."""
    delta = np.asarray(fractions, dtype=float).ravel()
    if delta.shape != (n_steps,) or not np.all(np.isfinite(delta)) or np.any(delta <= 0) \
            or abs(float(delta.sum()) - 1.0) > 1e-9:
        raise InvalidInput(f"fractions must be {n_steps} positive step fractions of the duration that sum to 1, "
                           f"got shape {delta.shape}")
    return delta
