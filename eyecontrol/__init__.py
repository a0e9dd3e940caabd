"""eyecontrol: the human oculomotor plant in CasADi.

The eyeball and the four recti, routed through pulleys, with Listing's law
and the half-angle rule built into the geometry (EYESHOTS deliverable D1.4a).
Inverse and direct static problems, dynamics, and optimal saccades.
"""

from ._version import __version__
from .errors import EyeControlError, Infeasible, InvalidInput, NotConverged, SolverNotFound
from .params import HillMuscleParams, LinearMuscleParams, PlantParams, preset
from .results import SolveResult
from .geometry import (
    MUSCLES,
    casadi_geometry,
    gaze_direction,
    listing_from_gaze,
    listing_from_rotvec,
    listing_rotvec,
    n_omega,
    n_omega_R,
    torque_directions,
    torque_directions_half_angle,
)

# --- plant and muscles
from .plant import PLANT_MUSCLES, Plant, build_plant
from .simulate import SimulationResult, simulate
# --- inverse
from .inverse import (
    InverseResult,
    closed_form_forces,
    equilibrium_matrix,
    equilibrium_residual,
    qp_forces,
    qp_forces_exact,
    torque,
    validate_listing_angles,
)
# --- direct
from .direct import (
    DirectResult,
    PulleySweep,
    solve_direct,
    direct_newton,
    direct_recursive,
    pulley_displacement_sweep,
)
# --- saccade
from .saccade import MainSequenceResult, SaccadeResult, build_problem, main_sequence, solve_saccade

__all__ = [
    "__version__",
    # errors
    "EyeControlError",
    "InvalidInput",
    "SolverNotFound",
    "Infeasible",
    "NotConverged",
    # parameters and results
    "PlantParams",
    "LinearMuscleParams",
    "HillMuscleParams",
    "preset",
    "SolveResult",
    # geometry
    "MUSCLES",
    "casadi_geometry",
    "gaze_direction",
    "listing_from_gaze",
    "listing_from_rotvec",
    "listing_rotvec",
    "n_omega",
    "n_omega_R",
    "torque_directions",
    "torque_directions_half_angle",
    # --- plant and muscles
    "PLANT_MUSCLES",
    "Plant",
    "build_plant",
    "SimulationResult",
    "simulate",
    # --- inverse
    "InverseResult",
    "closed_form_forces",
    "qp_forces",
    "qp_forces_exact",
    "equilibrium_matrix",
    "equilibrium_residual",
    "torque",
    "validate_listing_angles",
    # --- direct
    "DirectResult",
    "PulleySweep",
    "solve_direct",
    "direct_newton",
    "direct_recursive",
    "pulley_displacement_sweep",
    # --- saccade
    "SaccadeResult",
    "MainSequenceResult",
    "build_problem",
    "solve_saccade",
    "main_sequence",
]
