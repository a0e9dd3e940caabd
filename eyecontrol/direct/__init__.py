"""The static direct problem (Section 4.1): which orientation do four forces hold?

- :func:`direct_recursive`: the paper's recursive algorithm, eqs. (17)-(21).
- :func:`direct_newton`: CasADi Newton rootfinds of eq. (16) (``model="listing"``)
  or of the full 3-D pulley equilibrium with eq. (5) (``model="pulley"``).
- :func:`solve_direct`: either, by name.
- :func:`pulley_displacement_sweep`: torsion of the pulley model as the pulleys move.
"""

from __future__ import annotations

import inspect

from ..errors import InvalidInput
from ..params import PlantParams
from ._result import NOT_REPORTED, RESIDUAL_TOL_FACTOR, THETA_MAX_DEFAULT, DirectResult
from .newton import MODELS, SOLVERS, direct_newton, newton_iterates
from .recursive import direct_recursive
from .sweep import PulleySweep, pulley_displacement_sweep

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
    "RESIDUAL_TOL_FACTOR",
    "NOT_REPORTED",
]

METHODS = ("recursive", "newton")


def solve_direct(forces: object, params: PlantParams | None = None, *, method: str = "newton",
                 model: str = "listing", **options: object) -> DirectResult:
    """Dispatch to :func:`direct_recursive` or :func:`direct_newton` by name.

    The recursive algorithm solves the Listing model (eq. 16) only.  ``options``
    are the chosen solver's keyword arguments; any other name is refused.
    """
    if not isinstance(method, str) or method not in METHODS:
        raise InvalidInput(f"unknown method {method!r}; expected one of {list(METHODS)}")
    if method == "recursive" and model != "listing":
        raise InvalidInput("the recursive algorithm (eqs. 17-21) solves the listing model only; "
                           f"got model {model!r}; use method='newton' for model='pulley'")
    fn = direct_recursive if method == "recursive" else direct_newton
    known = [p for p in inspect.signature(fn).parameters if p not in ("forces", "params", "model")]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise InvalidInput(f"unknown option(s) {', '.join(map(repr, unknown))} for method {method!r}; "
                           f"expected some of {known}")
    if method == "recursive":
        return direct_recursive(forces, params, **options)  # type: ignore[arg-type]
    return direct_newton(forces, params, model=model, **options)  # type: ignore[arg-type]
