"""A head with two eyes: the paper's eye, which is a left eye, and its mirror image.

Frame and signs (the one binocular frame of eyecontrol)
-------------------------------------------------------
The head frame is right-handed: ``h2`` points up, ``h3`` forward (the primary gaze
direction), so ``h1 = h2 x h3`` points to the subject's **left**.  The head origin
is midway between the two globe centres, which sit at ``+/- ipd/2`` along ``h1``:
the left eye at ``+ipd/2 h1``, the right eye at ``-ipd/2 h1``.

The paper's eye has its lateral rectus at ``+h1``, superior at ``+h2`` and gaze
``+h3`` at primary (:mod:`eyecontrol.geometry`): its lateral side is the subject's
left, so it is a **left** eye.  The right eye is its mirror image across the
mid-sagittal plane, ``S = diag(-1, 1, 1)``:

- a point or direction ``p`` of the right eye's model maps to ``S p`` in the head;
- a rotation ``R`` of the model maps to ``S R S``;
- a rotation vector ``(u1, u2, u3)`` maps to ``(u1, -u2, -u3)`` (an axial vector);
- muscle names keep their anatomical meaning (lateral stays lateral).

So every single-eye computation runs on the *eye frame* (the paper's model frame,
identity for the left eye, ``S`` for the right) and its answers are mapped back:
there is one geometry, the paper's, and no second copy of it.

In the eye frame ``u3 > 0`` moves the top of the globe towards ``-h1``, which is
the nose for the left eye and, through the mirror, for the right eye too: it is
**intorsion** in either eye.  Torsion is therefore reported from the eye frame,
positive for intorsion in both eyes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput
from ..limits import check
from ..params import PlantParams

__all__ = [
    "EYES",
    "Eye",
    "IPD_DEFAULT_M",
    "MIRROR",
    "Head",
    "check_eye",
    "to_eye_frame",
    "to_head_frame",
    "rotvec_to_eye_frame",
    "rotvec_to_head_frame",
    "matrix_to_eye_frame",
    "matrix_to_head_frame",
]

Eye = Literal["left", "right"]
EYES: tuple[Eye, Eye] = ("left", "right")
# The adult mean interpupillary distance: Dodgson, "Variation and extrema of human interpupillary
# distance", Proc. SPIE 5291:36-46 (2004), 63 mm.
IPD_DEFAULT_M = 0.063
MIRROR = np.diag([-1.0, 1.0, 1.0])  # S, the reflection across the mid-sagittal plane
_AXIAL = np.array([1.0, -1.0, -1.0])  # S acting on an axial vector: det(S) S = diag(1, -1, -1)


def check_eye(eye: str) -> Eye:
    """``eye`` if it is ``"left"`` or ``"right"``, else :class:`InvalidInput`."""
    if eye not in EYES:
        raise InvalidInput(f"eye must be 'left' or 'right', got {eye!r}")
    return eye  # type: ignore[return-value]


def _vectors(v: ArrayLike, name: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name} must be numbers, got {v!r}") from None
    if a.ndim == 0 or a.shape[-1] != 3:
        raise InvalidInput(f"{name} must have shape (..., 3), got {a.shape}")
    return a


def to_eye_frame(eye: str, v: ArrayLike) -> np.ndarray:
    """Polar vectors (points, directions) (..., 3) from the head frame to ``eye``'s model frame.

    Directions only: positions must first be taken relative to the globe centre.
    The identity for the left eye, ``S`` for the right (``S`` is its own inverse).
    """
    a = _vectors(v, "vectors")
    return a.copy() if check_eye(eye) == "left" else a * MIRROR.diagonal()


to_head_frame = to_eye_frame  # S is an involution: the same map goes both ways


def rotvec_to_eye_frame(eye: str, u: ArrayLike) -> np.ndarray:
    """Rotation vectors (..., 3) from the head frame to ``eye``'s model frame: ``(u1, -u2, -u3)`` for the right."""
    a = _vectors(u, "rotation vectors")
    return a.copy() if check_eye(eye) == "left" else a * _AXIAL


rotvec_to_head_frame = rotvec_to_eye_frame


def matrix_to_eye_frame(eye: str, R: ArrayLike) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from the head frame to ``eye``'s model frame: ``S R S`` for the right."""
    M = np.asarray(R, dtype=float)
    if M.ndim < 2 or M.shape[-2:] != (3, 3):
        raise InvalidInput(f"rotation matrices must have shape (..., 3, 3), got {M.shape}")
    return M.copy() if check_eye(eye) == "left" else MIRROR @ M @ MIRROR


matrix_to_head_frame = matrix_to_eye_frame


@dataclass(frozen=True)
class Head:
    """Two eyes in one head frame (module docstring for the frame and the mirror).

    Attributes
    ----------
    left, right : each eye's :class:`PlantParams`, in its own model frame (the
        paper's).  They may differ, so that a palsy or a surgery changes one eye.
    ipd : interocular distance between the globe centres [m]; 63 mm by default
        (Dodgson 2004).
    """

    left: PlantParams = field(default_factory=PlantParams)
    right: PlantParams = field(default_factory=PlantParams)
    ipd: float = IPD_DEFAULT_M

    def __post_init__(self) -> None:
        for eye in EYES:
            if not isinstance(getattr(self, eye), PlantParams):
                raise InvalidInput(f"Head.{eye} must be a PlantParams, got {type(getattr(self, eye)).__name__}")
        object.__setattr__(self, "ipd", check("ipd", self.ipd, "Head.ipd"))
        if self.ipd <= self.left.radius + self.right.radius:
            raise InvalidInput(f"Head.ipd = {self.ipd:g} m is less than the two globe radii together "
                               f"({self.left.radius + self.right.radius:g} m): the globes would overlap")

    def params(self, eye: str) -> PlantParams:
        """The :class:`PlantParams` of ``eye``."""
        return getattr(self, check_eye(eye))

    def centre(self, eye: str) -> np.ndarray:
        """The globe centre of ``eye`` in the head frame [m]: ``(+ipd/2, 0, 0)`` left, ``(-ipd/2, 0, 0)`` right."""
        sign = 1.0 if check_eye(eye) == "left" else -1.0
        return np.array([sign * self.ipd / 2.0, 0.0, 0.0])

    def replace(self, **changes: object) -> "Head":
        """A copy with some fields changed, validated again."""
        from dataclasses import replace

        return replace(self, **changes)

    @classmethod
    def symmetric(cls, params: PlantParams | None = None, ipd: float = IPD_DEFAULT_M) -> "Head":
        """Two identical eyes with ``params`` (the paper's by default)."""
        p = params if params is not None else PlantParams()
        if not isinstance(p, PlantParams):
            raise InvalidInput(f"params must be a PlantParams, got {type(p).__name__}")
        return cls(left=p, right=p, ipd=ipd)

