"""Each eye as a pinhole camera: project points to pixels, and read a target back from pixels.

The camera of an eye sits at its globe centre and turns with the eye.  With ``R``
the eye's rotation in the head frame (from ``EyeOrientation.rotation_vector``) its
axes are ``e_k = R h_k``: the optical axis is ``e3``, the line of sight, and a
point ``P`` seen from the centre ``c`` along ``d = P - c`` has the pixel

``u = cx - f (d . e1) / (d . e3)``,   ``v = cy - f (d . e2) / (d . e3)``

with ``f`` the focal length and ``(cx, cy)`` the principal point [px].  Since
``h1`` points to the subject's left and ``h2`` up, ``u`` grows towards the
subject's **right** and ``v`` grows **downwards** (at primary, and turning with
the eye).  The same formula serves both eyes, so both images share one
convention: each is the upright image a forward-looking camera records, with
its origin at the top left as the subject sees the scene (not the inverted
retinal image)::

    (0, 0) +------------------------------> u  (towards the subject's right)
           |
           |           + (cx, cy): the line of sight e3,
           |                       the fixation point
           |
           v  v  (downwards)                  (W, H)

Pixels are floats; the image covers ``0 <= u <= W``, ``0 <= v <= H``, and the
principal point is its centre ``(W/2, H/2)`` unless given.  The principal point
of both images is the fixation point, whatever the torsion of either eye.

Depth
    ``depth`` is the camera-frame ``z`` of a point, its distance along that eye's
    optical axis ``e3`` from the globe centre (``d . e3``), as in a depth image.
    It is not the distance along the ray (the two agree at the principal point).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInput
from ..geometry import rotvec_to_matrix
from ..limits import RANGES, check, fmt
from .head import EYES, Head, check_eye
from .rules import BinocularOrientation
from .targets import _index, _points, closest_approach

__all__ = ["PinholeCamera", "PixelTarget", "project", "pixel_ray", "target_from_pixels"]


@dataclass(frozen=True)
class PinholeCamera:
    """The pinhole camera of an eye (module docstring for the axes and signs).

    Attributes
    ----------
    focal_px : focal length [px], ``limits.RANGES["focal_px"]``.
    width, height : image size W x H [px], each in ``limits.RANGES["image_px"]``.
    principal_point : ``(cx, cy)`` [px], inside the image; the image centre
        ``(W/2, H/2)`` when not given.
    """

    focal_px: float
    width: float
    height: float
    principal_point: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "focal_px", check("focal_px", self.focal_px, "focal_px"))
        object.__setattr__(self, "width", check("image_px", self.width, "image width"))
        object.__setattr__(self, "height", check("image_px", self.height, "image height"))
        if self.principal_point is None:
            pp = (self.width / 2.0, self.height / 2.0)
        else:
            try:
                pp = tuple(float(x) for x in self.principal_point)
            except (TypeError, ValueError):
                raise InvalidInput(f"principal_point must be two numbers (cx, cy) in px, "
                                   f"got {self.principal_point!r}") from None
            if len(pp) != 2 or not all(np.isfinite(pp)):
                raise InvalidInput(f"principal_point must be two finite numbers (cx, cy) in px, "
                                   f"got {self.principal_point!r}")
            if not (0.0 <= pp[0] <= self.width and 0.0 <= pp[1] <= self.height):
                raise InvalidInput(f"principal_point ({fmt(pp[0])}, {fmt(pp[1])}) is outside the "
                                   f"{fmt(self.width)} x {fmt(self.height)} image")
        object.__setattr__(self, "principal_point", pp)


@dataclass(frozen=True)
class PixelTarget:
    """A target read back from pixels.

    Attributes
    ----------
    point : (..., 3) the target in the head frame [m].
    gap_m : (...) the shortest distance between the two rays [m] when triangulated
        (0 for pixels of one point, up to round-off; more when the pixels disagree,
        e.g. a vertical disparity the geometry cannot produce); 0 from one pixel and a depth.
    source : ``"both"`` (triangulated), ``"left"`` or ``"right"`` (that eye's pixel and the depth).
    """

    point: np.ndarray
    gap_m: np.ndarray
    source: str

    def to_dict(self) -> dict[str, object]:
        return {"point_m": self.point.tolist(), "gap_m": np.asarray(self.gap_m).tolist(), "source": self.source}


def _check_camera(camera: object) -> PinholeCamera:
    if not isinstance(camera, PinholeCamera):
        raise InvalidInput(f"camera must be a PinholeCamera, got {type(camera).__name__}")
    return camera


def _axes(rotation_vector_head: ArrayLike) -> np.ndarray:
    """``R`` (..., 3, 3), whose columns are the camera axes ``e1, e2, e3`` in the head frame."""
    try:
        u = np.asarray(rotation_vector_head, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"rotation vector must be numbers, got {rotation_vector_head!r}") from None
    if u.ndim == 0 or u.shape[-1] != 3 or not np.all(np.isfinite(u)):
        raise InvalidInput(f"rotation vector must be finite with shape (..., 3), got shape {u.shape}")
    return rotvec_to_matrix(u)


def _check_pixels(camera: PinholeCamera, pixel: ArrayLike, name: str) -> np.ndarray:
    try:
        p = np.asarray(pixel, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name} must be numbers (u, v) in px, got {pixel!r}") from None
    if p.ndim == 0 or p.shape[-1] != 2:
        raise InvalidInput(f"{name} must be 2 numbers (u, v) in px, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InvalidInput(f"{name} must be finite; got NaN or infinity")
    u, v = p[..., 0], p[..., 1]
    out = (u < 0) | (u > camera.width) | (v < 0) | (v > camera.height)
    if np.any(out):
        bad = p[out][0]
        raise InvalidInput(f"{name}{_index(out.shape, out)} = ({fmt(float(bad[0]))}, {fmt(float(bad[1]))}) is "
                           f"outside the {fmt(camera.width)} x {fmt(camera.height)} image (0 <= u <= "
                           f"{fmt(camera.width)}, 0 <= v <= {fmt(camera.height)})")
    return p


def _check_depth(depth: ArrayLike) -> np.ndarray:
    try:
        z = np.asarray(depth, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInput(f"depth must be a number [m], got {depth!r}") from None
    if not np.all(np.isfinite(z)):
        raise InvalidInput("depth must be finite; got NaN or infinity")
    rng = RANGES["distance"]
    bad = (z <= 0) | (z > rng.hi)
    if np.any(bad):
        raise InvalidInput(f"depth{_index(z.shape, bad)} = {fmt(float(z[bad].flat[0]))} m is outside the supported "
                           f"range {rng.describe()} (the distance along the optical axis, in front of the eye)")
    return z


def project(head: Head, orientation: BinocularOrientation, camera: PinholeCamera,
            points: ArrayLike) -> dict[str, np.ndarray]:
    """The pixels of head-frame points (..., 3) [m] in each eye's image, by eye, each (..., 2).

    ``u = cx - f (d . e1)/(d . e3)``, ``v = cy - f (d . e2)/(d . e3)`` with ``d`` the
    point from the globe centre and ``e_k = R h_k`` (module docstring).  The batch
    shapes of ``orientation`` and ``points`` broadcast together (one fixation and
    many points, or one point per fixation).

    A point on or behind an eye's image plane through its centre (``d . e3 <= 0``)
    has no image in that eye: its pixel there is NaN in both coordinates.  A point
    in front but outside the field of view gets its pixel beyond ``[0, W] x [0, H]``,
    as the geometry gives it.

    Raises
    ------
    InvalidInput
        Non-finite points or a wrong shape; a camera or orientation of the wrong type.
    """
    _check_camera(camera)
    if not isinstance(orientation, BinocularOrientation):
        raise InvalidInput(f"orientation must be a BinocularOrientation, got {type(orientation).__name__}")
    p = _points(points, "points")
    cx, cy = camera.principal_point
    out = {}
    for eye in EYES:
        R = _axes(orientation.eye(eye).rotation_vector)
        x = (np.swapaxes(R, -1, -2) @ (p - head.centre(eye))[..., None])[..., 0]  # camera coordinates R^T d
        z = x[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([cx - camera.focal_px * x[..., 0] / z, cy - camera.focal_px * x[..., 1] / z], -1)
        out[eye] = np.where((z > 0)[..., None], uv, np.nan)
    return out


def _camera_ray(R: np.ndarray, camera: PinholeCamera, p: np.ndarray) -> np.ndarray:
    """The head-frame direction through pixels ``p``, scaled to unit camera ``z`` (``d . e3 = 1``)."""
    cx, cy = camera.principal_point
    x = np.stack([(cx - p[..., 0]) / camera.focal_px, (cy - p[..., 1]) / camera.focal_px, np.ones(p.shape[:-1])], -1)
    return (R @ x[..., None])[..., 0]


def pixel_ray(head: Head, eye: str, rotation_vector_head: ArrayLike, camera: PinholeCamera,
              pixel: ArrayLike) -> np.ndarray:
    """The unit direction (..., 3), head frame, of the ray from ``eye``'s globe centre through ``pixel``.

    The ray starts at ``head.centre(eye)``; ``rotation_vector_head`` (..., 3) is the
    eye's orientation in the head frame and ``pixel`` (..., 2) its ``(u, v)`` [px].
    The principal point gives the line of sight ``R h3``.

    Raises
    ------
    InvalidInput
        A pixel outside the image or not finite, a bad eye name or rotation vector.
    """
    if not isinstance(head, Head):
        raise InvalidInput(f"head must be a Head, got {type(head).__name__}")
    check_eye(eye)
    p = _check_pixels(_check_camera(camera), pixel, "pixel")
    d = _camera_ray(_axes(rotation_vector_head), camera, p)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def target_from_pixels(head: Head, current: BinocularOrientation, camera: PinholeCamera, *,
                       pixel_left: ArrayLike | None = None, pixel_right: ArrayLike | None = None,
                       depth: ArrayLike | None = None) -> PixelTarget:
    """The head-frame point seen at given pixels while both eyes hold ``current``.

    Give either
    - both pixels (``pixel_left`` and ``pixel_right``, (..., 2) [px]): the point is
      the one nearest both rays (:func:`~eyecontrol.binocular.targets.closest_approach`),
      with the gap between the rays in ``gap_m``; or
    - one eye's pixel and ``depth`` [m], the camera-frame ``z`` of the point in that
      eye (its distance along the optical axis, module docstring): the point is
      ``c + depth (R x)`` with ``x = ((cx - u)/f, (cy - v)/f, 1)``.
    Both pixels and a depth together are refused as ambiguous: the depth would
    either repeat the triangulation or contradict it.

    ``current`` is the fixation both eyes hold now, e.g. from
    ``fixation_orientations(head, from_point, rule)`` with this ``head``.  The
    principal point of both images (or of one, at the depth of the fixation point)
    gives back the current fixation point.

    Raises
    ------
    InvalidInput
        No pixel, one pixel without a depth, both pixels with a depth; a pixel outside
        the image; a depth that is not positive or not finite; rays that meet only
        behind an eye, or are parallel.
    """
    _check_camera(camera)
    if not isinstance(current, BinocularOrientation):
        raise InvalidInput(f"current must be a BinocularOrientation (the fixation held now), "
                           f"got {type(current).__name__}")
    given = {eye: px for eye, px in (("left", pixel_left), ("right", pixel_right)) if px is not None}
    if not given:
        raise InvalidInput("give pixel_left, pixel_right or both (with one pixel, also a depth)")
    if len(given) == 2 and depth is not None:
        raise InvalidInput("both pixels and a depth are ambiguous: give both pixels (triangulation) "
                           "or one pixel and its depth")
    if len(given) == 1 and depth is None:
        raise InvalidInput(f"one pixel (pixel_{next(iter(given))}) needs a depth [m] along that eye's optical "
                           "axis; or give both pixels")
    rays = {eye: _camera_ray(_axes(current.eye(eye).rotation_vector), camera,
                             _check_pixels(camera, px, f"pixel_{eye}")) for eye, px in given.items()}
    if len(given) == 1:
        eye, ray = next(iter(rays.items()))
        z = _check_depth(depth)
        point = head.centre(eye) + z[..., None] * ray
        return PixelTarget(point=point, gap_m=np.zeros(point.shape[:-1]), source=eye)
    point, gap, s_left, s_right = closest_approach(head.centre("left"), rays["left"], head.centre("right"),
                                                   rays["right"])
    bad = ~(np.isfinite(s_left) & np.isfinite(s_right) & (s_left > 0) & (s_right > 0))
    if np.any(bad):
        raise InvalidInput(f"the rays through pixel_left and pixel_right{_index(bad.shape, bad)} do not meet in "
                           "front of both eyes (they are parallel or diverge): the pixels are not of one point")
    return PixelTarget(point=point, gap_m=gap, source="both")
