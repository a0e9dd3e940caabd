"""Two eyes in one head: targets, the L1 and L2 torsion rules, and the mirror between the eyes.

- :mod:`.head`: :class:`Head` (two :class:`PlantParams` and the IPD), the frame, the mirror maps.
- :mod:`.targets`: target points, version and distance, lines of sight, vergence.
- :mod:`.rules`: Listing's law (L1) and its binocular extension (L2), per eye.
- :mod:`.camera`: each eye as a pinhole camera; pixels to targets and back.
- :mod:`.alignment`: Helmholtz angles of lines of sight, horizontal vergence, vertical misalignment.
- :mod:`.direct`: the binocular direct problem, eight forces to two equilibria and a fixation point.
- :mod:`.fixate`: both eyes' orientations and forces for a target, on fixed or active pulleys.
- :mod:`.motion`: version and vergence of moving lines of sight, and their rates.
"""

from .alignment import helmholtz_angles, horizontal_vergence, vertical_misalignment
from .camera import PinholeCamera, PixelTarget, pixel_ray, project, target_from_pixels
from .direct import BinocularDirectResult, EyeEquilibrium, direct_binocular
from .fixate import PULLEYS, BinocularFixation, EyeStatics, NotHoldable, fixate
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
from .targets import (
    NEAR_POINT_M,
    check_targets,
    closest_approach,
    lines_of_sight,
    midline_target,
    target_from_version,
    vergence_angle,
    version_of,
)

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
    "midline_target",
    "PinholeCamera",
    "PixelTarget",
    "project",
    "pixel_ray",
    "target_from_pixels",
    "helmholtz_angles",
    "horizontal_vergence",
    "vertical_misalignment",
    "EyeEquilibrium",
    "BinocularDirectResult",
    "direct_binocular",
    "PULLEYS",
    "NotHoldable",
    "EyeStatics",
    "BinocularFixation",
    "fixate",
    "BinocularMotion",
    "binocular_motion",
]
