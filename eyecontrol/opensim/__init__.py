"""The OpenSim bridge: the plant as an OpenSim model, its moment arms, and the saccade in OpenSim Moco.

- :mod:`.model`: the model, as a specification built from :class:`eyecontrol.PlantParams`
  and :mod:`eyecontrol.geometry` (one builder, mirrored for the right eye);
- :mod:`.orbit`: the gimbal joint's angles and the orbit's exact ``K u`` and ``B omega``;
- :mod:`.export`: writing the ``.osim`` file and reading it back;
- :mod:`.analysis`: moment arms and path lengths measured by OpenSim, and how far eq. (6)'s
  constant arm is from exact wrapping;
- :mod:`.forward`: forward simulation in OpenSim, the peer of :func:`eyecontrol.simulate`;
- :mod:`.moco`: the saccade as a MocoStudy, the peer of :func:`eyecontrol.saccade.solve_saccade`.

OpenSim is optional (``pip install "eyecontrol[opensim]"``) and runs in a separate process
(:mod:`.runtime` says why); nothing here imports it.
"""

from .analysis import MomentArmRow, PathKinematics, moment_arm_table, path_kinematics
from .export import ModelCheck, check_model_file, write_model
from .forward import ModelSimulation, simulate_model
from .model import ACTUATORS, DEFAULT_IPD_M, WRAPS, eye_layout, model_spec
from .moco import MocoSaccadeResult, moco_saccade
from .runtime import INSTALL_HINT, opensim_available, require_opensim

__all__ = [
    "ACTUATORS",
    "WRAPS",
    "DEFAULT_IPD_M",
    "INSTALL_HINT",
    "model_spec",
    "eye_layout",
    "write_model",
    "check_model_file",
    "ModelCheck",
    "path_kinematics",
    "PathKinematics",
    "moment_arm_table",
    "MomentArmRow",
    "simulate_model",
    "ModelSimulation",
    "moco_saccade",
    "MocoSaccadeResult",
    "opensim_available",
    "require_opensim",
]
