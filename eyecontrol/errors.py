"""One exception family for the whole toolkit.

Every error the toolkit raises on purpose derives from :class:`EyeControlError`
and from the matching built-in, so ``except ValueError`` keeps working for
callers who do not know this package.  The command line maps the classes to
exit codes: :class:`InvalidInput` and :class:`SolverNotFound` give 2,
:class:`Infeasible` and :class:`NotConverged` give 3.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "EyeControlError",
    "InvalidInput",
    "SolverNotFound",
    "Infeasible",
    "NotConverged",
]


class EyeControlError(Exception):
    """Base class of every error raised by eyecontrol.

    Parameters
    ----------
    message
        What was received, what was expected and how to fix it.
    status
        The solver's own status string, where there is one.
    result
        The partial result (last iterate) of a failed solve, where there is one.
    """

    exit_code = 1

    def __init__(self, message: str, *, status: str | None = None, result: Any = None) -> None:
        super().__init__(message)
        self.status = status
        self.result = result


class InvalidInput(EyeControlError, ValueError):
    """Bad shape, NaN or infinity, a negative force, an angle out of range."""

    exit_code = 2


class SolverNotFound(EyeControlError, ImportError):
    """An unknown or uninstalled solver, method or backend name."""

    exit_code = 2


class Infeasible(EyeControlError, RuntimeError):
    """The problem has no solution within the given bounds."""

    exit_code = 3


class NotConverged(EyeControlError, RuntimeError):
    """A solver stopped without meeting its tolerance."""

    exit_code = 3
