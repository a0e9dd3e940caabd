"""Plant parameters: the globe, the orbit, the pulleys and the muscles.

All values are SI (m, N, s, rad).  The defaults are those of the paper's
Section 5 and of its MATLAB appendix (see ``PlantParams.paper``).  The
paper's text gives r = 12 mm while its code, and its Figure 11, use
r = 11 mm; both are offered as presets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

from .errors import InvalidInput

__all__ = ["LinearMuscleParams", "HillMuscleParams", "PlantParams", "PRESETS", "preset"]


def _floats(values: Any) -> tuple[float, ...] | None:
    """``values`` as a tuple of floats, or None when they are not a sequence of numbers."""
    if isinstance(values, (str, bytes)):
        return None
    try:
        return tuple(float(v) for v in values)
    except (TypeError, ValueError, OverflowError):
        return None


def _check_positive(obj: Any, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(obj, name)
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise InvalidInput(f"{type(obj).__name__}.{name} must be a number, got {value!r}")
        if not math.isfinite(value) or value <= 0:
            raise InvalidInput(
                f"{type(obj).__name__}.{name} must be positive and finite, got {value!r}"
            )


def _four_numbers(values: Any, name: str, what: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise InvalidInput(f"PlantParams.{name} must be four {what}, got {values!r}") from None
    if len(out) != 4 or not all(math.isfinite(v) for v in out):
        raise InvalidInput(f"PlantParams.{name} must be four finite {what}, one per muscle, got {values!r}")
    return out


def _four_triples(values: Any, name: str, what: str) -> tuple[tuple[float, ...], ...]:
    try:
        out = tuple(tuple(float(x) for x in p) for p in values)
    except (TypeError, ValueError):
        raise InvalidInput(f"PlantParams.{name} must be four (x, y, z) {what}, got {values!r}") from None
    if len(out) != 4 or any(len(p) != 3 for p in out) or not all(math.isfinite(x) for p in out for x in p):
        raise InvalidInput(f"PlantParams.{name} must be four finite (x, y, z) {what}, got {values!r}")
    return out


@dataclass(frozen=True)
class LinearMuscleParams:
    """Linear homeomorphic muscle of Section 3.4 (eqs. 13 and 15).

    Values from Enderle, *Introduction to Biomedical Engineering*, ch. 13
    (the Bahill/Enderle linear homeomorphic saccade model).

    Attributes
    ----------
    K_SE : series elasticity [N/m].  The ``"linear"`` plant treats it as rigid
        (K_SE -> infinity) so that a muscle has one state; the ``"linear-se"``
        plant keeps it (:mod:`eyecontrol.muscles`).
    K_LT : length-tension elasticity of the muscle [N/m].
    B_AG, B_ANT : viscosity of a shortening (agonist) and of a lengthening
        (antagonist) muscle [N s/m].
    tau_act, tau_deact : activation and deactivation time constants of the
        active state, eq. (15) [s].
    """

    K_SE: float = 125.0
    K_LT: float = 32.0
    B_AG: float = 3.4
    B_ANT: float = 1.2
    tau_act: float = 9e-3
    tau_deact: float = 5.4e-3

    def __post_init__(self) -> None:
        _check_positive(self, tuple(f.name for f in fields(self)))


@dataclass(frozen=True)
class HillMuscleParams:
    """Hill-type muscle of Section 3.3 (eq. 11), with a rigid tendon.

    The curve shapes are the generic ones of Thelen, "Adjustment of muscle
    mechanics model parameters to simulate dynamic contractions in older
    adults", J. Biomech. Eng. 125:70-77 (2003): Gaussian force-length of
    width ``fl_width``, hyperbolic force-velocity with curvature ``fv_af``,
    eccentric plateau ``fv_flen`` and maximum shortening speed ``v_max``
    optimal lengths per second, exponential passive elasticity with
    ``pe_k`` and ``pe_strain``.  Rectus lengths follow Miller and Robinson,
    "A model of the mechanics of binocular alignment", Comput. Biomed. Res.
    17:436-470 (1984), about 40 mm of muscle belly.  ``f_max`` is chosen above
    the largest tensions this plant needs (holding forces near 1 N at 30
    degrees, saccadic pulses of about twice that); human rectus tensions in
    saccades are of the order of 1 N (Collins et al., 1975).  ``B_m`` is
    Enderle's antagonist viscosity, the passive part of a muscle's damping.
    """

    f_max: float = 2.5
    l_opt: float = 0.040
    fl_width: float = 0.45
    fv_af: float = 0.25
    fv_flen: float = 1.4
    v_max: float = 10.0
    pe_k: float = 5.0
    pe_strain: float = 0.6
    B_m: float = 1.2
    tau_act: float = 9e-3
    tau_deact: float = 5.4e-3

    def __post_init__(self) -> None:
        _check_positive(self, tuple(f.name for f in fields(self)))


@dataclass(frozen=True)
class PlantParams:
    """Globe, orbit and pulley geometry of the oculomotor plant (Section 3.2).

    Attributes
    ----------
    radius : eyeball radius r [m].  11 mm reproduces the paper's tables.
    beta : angle of the insertion points from the optical axis [rad].
    Kp, Bp, Jp : the paper's linear-equivalent orbit elasticity [N/m],
        viscosity [N s/m] and globe inertia [N s^2/m].  The rotational values
        are ``K = Kp r^2`` [N m/rad], ``B = Bp r^2``, ``J = Jp r^2``.
    mass : globe mass [kg] (informational; the globe rotates about its centre).
    pulley_distance : distance of each pointwise pulley from the centre, in
        multiples of ``radius``.  Only muscle lengths depend on it.
    pulley_shift : a displacement [m] added to every pulley, in the head
        frame.  Zero keeps the mirror placement that makes Listing's law
        exact; non-zero values let one ask how much misplacement it tolerates.
    pulleys : explicit pulley positions [m], four (x, y, z) triples in muscle
        order; overrides the mirror placement (``pulley_shift`` still adds).
    insertions : explicit unit insertion vectors at primary position, four
        (x, y, z) triples in muscle order; overrides the ones at ``beta``.  The
        default pulleys stay at the mirror images of the ``beta`` insertions, so
        moving an insertion (a recession) does not move its pulley.
    strength : each muscle's share of its active force, in [0, 1] (a palsy
        scales it); the passive elasticity is unchanged.
    slack : how much shorter than its rest length each muscle's path is at
        primary position [m] (a recession slackens a muscle by about the
        distance its insertion moved back; negative values tighten it).  It
        adds to the shortening that the muscle models see.
    linear, hill : muscle parameters.
    """

    radius: float = 0.011
    beta: float = math.radians(55.0)
    Kp: float = 66.4
    Bp: float = 3.1
    Jp: float = 2.2e-3
    mass: float = 8e-3
    pulley_distance: float = 2.0
    pulley_shift: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pulleys: tuple[tuple[float, float, float], ...] | None = None
    insertions: tuple[tuple[float, float, float], ...] | None = None
    strength: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    slack: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    linear: LinearMuscleParams = field(default_factory=LinearMuscleParams)
    hill: HillMuscleParams = field(default_factory=HillMuscleParams)

    def __post_init__(self) -> None:
        _check_positive(self, ("radius", "Kp", "Bp", "Jp", "mass", "pulley_distance"))
        if not (isinstance(self.beta, (int, float)) and 0.0 < self.beta < math.pi / 2):
            raise InvalidInput(
                f"PlantParams.beta must lie in (0, pi/2) rad, i.e. (0, 90) degrees, got {self.beta!r}"
            )
        shift = _floats(self.pulley_shift)
        if shift is None or len(shift) != 3 or not all(math.isfinite(s) for s in shift):
            raise InvalidInput(
                f"PlantParams.pulley_shift must be 3 finite numbers [m], got {self.pulley_shift!r}"
            )
        object.__setattr__(self, "pulley_shift", shift)
        if self.pulleys is not None:
            try:
                pts = tuple(_floats(p) for p in self.pulleys)
            except TypeError:  # not a sequence
                pts = ()
            if len(pts) != 4 or any(p is None or len(p) != 3 for p in pts):
                raise InvalidInput(
                    "PlantParams.pulleys must be four (x, y, z) positions in metres, "
                    f"got {self.pulleys!r}"
                )
            if not all(math.isfinite(x) for p in pts for x in p):
                raise InvalidInput(f"PlantParams.pulleys must be finite, got {self.pulleys!r}")
            object.__setattr__(self, "pulleys", pts)
        if self.insertions is not None:
            pts = _four_triples(self.insertions, "insertions", "unit vectors")
            if not all(abs(math.hypot(*p) - 1.0) <= 1e-9 for p in pts):
                raise InvalidInput(f"PlantParams.insertions must be unit vectors, got {self.insertions!r}")
            object.__setattr__(self, "insertions", pts)
        strength = _four_numbers(self.strength, "strength", "factors in [0, 1]")
        if not all(0.0 <= a <= 1.0 for a in strength):
            raise InvalidInput(f"PlantParams.strength must be four factors in [0, 1], got {self.strength!r}")
        object.__setattr__(self, "strength", strength)
        object.__setattr__(self, "slack", _four_numbers(self.slack, "slack", "lengths [m]"))
        if not isinstance(self.linear, LinearMuscleParams):
            raise InvalidInput("PlantParams.linear must be a LinearMuscleParams")
        if not isinstance(self.hill, HillMuscleParams):
            raise InvalidInput("PlantParams.hill must be a HillMuscleParams")

    @property
    def K(self) -> float:
        """Rotational orbit stiffness Kp r^2 [N m/rad]."""
        return self.Kp * self.radius**2

    @property
    def B(self) -> float:
        """Rotational orbit viscosity Bp r^2 [N m s/rad]."""
        return self.Bp * self.radius**2

    @property
    def J(self) -> float:
        """Globe moment of inertia Jp r^2 [kg m^2]."""
        return self.Jp * self.radius**2

    @property
    def is_mirror(self) -> bool:
        """True when the pulleys sit at the mirror images of the insertions."""
        return self.pulleys is None and self.insertions is None and self.pulley_shift == (0.0, 0.0, 0.0)

    def replace(self, **changes: Any) -> "PlantParams":
        """A copy with some fields changed, validated again."""
        return replace(self, **changes)

    @classmethod
    def paper(cls) -> "PlantParams":
        """r = 11 mm, as the MATLAB code and Figures 11 and 14 need."""
        return cls()

    @classmethod
    def text(cls) -> "PlantParams":
        """r = 12 mm, as printed in Section 5's parameter list."""
        return cls(radius=0.012)


PRESETS = {"paper": PlantParams.paper, "text": PlantParams.text}


def preset(name: str) -> PlantParams:
    """Return a named preset: ``"paper"`` (r = 11 mm) or ``"text"`` (r = 12 mm)."""
    try:
        return PRESETS[name]()
    except (KeyError, TypeError):
        raise InvalidInput(
            f"unknown parameter preset {name!r}; expected one of {sorted(PRESETS)}"
        ) from None
