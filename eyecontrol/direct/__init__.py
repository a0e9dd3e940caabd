"""The static direct problem (Section 4.1): which orientation do four forces hold?

- :func:`direct_recursive`: the paper's recursive algorithm, eqs. (17)-(21).
- :func:`direct_newton`: CasADi Newton rootfinds of eq. (16) (``model="listing"``)
  or of the full 3-D pulley equilibrium with eq. (5) (``model="pulley"``).
- :func:`solve_direct`: either, by name.
- :func:`pulley_displacement_sweep`: torsion of the pulley model as the pulleys move.
"""

from __future__ import annotations

from ..params import PlantParams
from ._result import THETA_MAX_DEFAULT, DirectResult
from .newton import MODELS, SOLVERS, direct_newton, newton_iterates
from .recursive import direct_recursive
from .sweep import PulleySweep, pulley_displacement_sweep
from ..errors import InvalidInput

__all__ = [
    "DirectResult",
    "solve_direct",
    "direct_recursive",
    "direct_newton",
    "newton_iterates",
    "pulley_displacement_sweep",
    "PulleySweep",
    "METHODS",
    "MODELS",
    "SOLVERS",
    "THETA_MAX_DEFAULT",
]

METHODS = ("recursive", "newton")


def solve_direct(forces: object, params: PlantParams | None = None, *, method: str = "newton",
           model: str = "listing", **options: object) -> DirectResult:
    """Dispatch to :func:`direct_recursive` or :func:`direct_newton` by name.

    The recursive algorithm solves the Listing model (eq. 16) only.
    """
    if method == "recursive":
        if model != "listing":
            raise InvalidInput("the recursive algorithm (eqs. 17-21) solves the listing model only; "
                               f"got model {model!r}; use method='newton' for model='pulley'")
        return direct_recursive(forces, params, **options)  # type: ignore[arg-type]
    if method == "newton":
        return direct_newton(forces, params, model=model, **options)  # type: ignore[arg-type]
    raise InvalidInput(f"unknown method {method!r}; expected one of {METHODS}")
