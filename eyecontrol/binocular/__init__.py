"""Two eyes in one head: targets, the L1 and L2 torsion rules, and the mirror between the eyes.

- :mod:`.head`: :class:`Head` (two :class:`PlantParams` and the IPD), the frame, the mirror maps.
- :mod:`.targets`: target points, version and distance, lines of sight, vergence.
- :mod:`.rules`: Listing's law (L1) and its binocular extension (L2), per eye.
- :mod:`.motion`: version and vergence of moving lines of sight, and their rates.
"""

from .head import (
    EYES,
    IPD_DEFAULT_M,
    MIRROR,
    Head,
    matrix_to_eye_frame,
    matrix_to_head_frame,
    rotvec_to_eye_frame,
    rotvec_to_head_frame,
    to_eye_frame,
    to_head_frame,
)
from .motion import BinocularMotion, binocular_motion
from .rules import (
    L2_GAIN_DEFAULT,
    RULES,
    BinocularOrientation,
    EyeOrientation,
    fixation_orientations,
    orient_eye,
    primary_turn,
)
from .targets import NEAR_POINT_M, check_targets, closest_approach, lines_of_sight, target_from_version, vergence_angle, version_of

__all__ = [
    "EYES",
    "IPD_DEFAULT_M",
    "MIRROR",
    "Head",
    "to_eye_frame",
    "to_head_frame",
    "rotvec_to_eye_frame",
    "rotvec_to_head_frame",
    "matrix_to_eye_frame",
    "matrix_to_head_frame",
    "NEAR_POINT_M",
    "check_targets",
    "target_from_version",
    "version_of",
    "lines_of_sight",
    "vergence_angle",
    "closest_approach",
    "RULES",
    "L2_GAIN_DEFAULT",
    "EyeOrientation",
    "BinocularOrientation",
    "primary_turn",
    "orient_eye",
    "fixation_orientations",
    "BinocularMotion",
    "binocular_motion",
]
