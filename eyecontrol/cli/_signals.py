"""Ctrl-C and SIGTERM at the command line: stop the work, exit 130 or 143, write nothing more.

While a command runs, SIGINT and SIGTERM raise :class:`Interrupted`, a
``BaseException`` that no ``except Exception`` catches on its way up.  CasADi
catches an exception raised inside its solvers' callbacks and reports a
failed solve instead (see :data:`eyecontrol.saccade.solve.INTERRUPTED`), so
the signal is also recorded here: :func:`check` raises again at every point
where output is written, and the exit code comes from the signal received,
not from what the solver made of it.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator
from types import FrameType

__all__ = ["Interrupted", "installed", "received", "check", "exit_code"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_received: int | None = None


class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived while a command ran; ``exit_code`` is 128 + the signal number."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.exit_code = 128 + signum


def _handler(signum: int, frame: FrameType | None) -> None:
    global _received
    _received = signum
    raise Interrupted(signum)


@contextlib.contextmanager
def installed() -> Iterator[None]:
    """Handle SIGINT and SIGTERM inside the block; restore the previous handlers after it."""
    global _received
    _received = None
    try:
        previous = {s: signal.signal(s, _handler) for s in SIGNALS}
    except ValueError:  # not the main thread (a command called from a worker): leave signals alone
        yield
        return
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def received() -> int | None:
    """The signal received during the command, if any."""
    return _received


def check() -> None:
    """Raise :class:`Interrupted` if a signal arrived, even one that a solver swallowed."""
    if _received is not None:
        raise Interrupted(_received)


def exit_code(default: int = signal.SIGINT) -> int:
    """128 + the signal received (130 for SIGINT, 143 for SIGTERM); a bare KeyboardInterrupt counts as SIGINT."""
    return 128 + (_received if _received is not None else default)
