"""The static inverse problem: muscle forces that hold a Listing orientation (Section 4.2).

- :func:`closed_form_forces`: the paper's closed form (eqs. 26-40), vectorised.
- :func:`qp_forces`: least effort about a tonic level within force bounds,
  through any installed qpsolvers backend (OSQP by default).
- :func:`qp_forces_exact`: the same QP solved exactly for whole batches by
  active-set enumeration.
- :func:`equilibrium_matrix`, :func:`torque`, :func:`equilibrium_residual`:
  the torque balance of eq. (24) in the half-angle plane.
- :func:`pulley_forces`, :func:`least_residual_forces`: any orientation, torsion included, on
  the 3-D pulley model with fixed pulleys (eq. 5), and what is left over when it cannot be held.
- :func:`compare_methods`, :func:`co_contraction_index`: closed form against QP on a grid.
- :func:`validate_listing_angles`: the shared check of ``(alpha, theta)``.
"""

from .closed_form import HOMOGENEOUS_WEIGHT, closed_form_forces
from .compare import CCI_DEFINITION, Comparison, co_contraction_index, compare_methods
from .equilibrium import equilibrium_matrix, equilibrium_residual, torque
from .exact import qp_forces_exact, solve_box_qp
from .pulley import PulleyInverseResult, least_residual_forces, pulley_equilibrium, pulley_forces
from .qp import EXACT, OSQPSession, available_qp_solvers, qp_forces, resolve_qp_solver
from ..limits import THETA_MAX_DEG
from ..validation import validate_listing_angles, validate_theta_max
from .result import RESIDUAL_TOL_NM, InverseResult

__all__ = [
    "InverseResult",
    "RESIDUAL_TOL_NM",
    "closed_form_forces",
    "HOMOGENEOUS_WEIGHT",
    "qp_forces",
    "qp_forces_exact",
    "solve_box_qp",
    "OSQPSession",
    "EXACT",
    "available_qp_solvers",
    "resolve_qp_solver",
    "PulleyInverseResult",
    "pulley_equilibrium",
    "pulley_forces",
    "least_residual_forces",
    "equilibrium_matrix",
    "equilibrium_residual",
    "torque",
    "validate_listing_angles",
    "validate_theta_max",
    "compare_methods",
    "Comparison",
    "co_contraction_index",
    "CCI_DEFINITION",
    "THETA_MAX_DEG",
]
