"""The ``eyecontrol`` command line: a thin layer over the API.

Each command lives in its own module with ``register(subparsers)``; the
module list below is the single place where commands are declared, so
``--help`` lists only commands that exist.  Exit codes: 0 ok, 2 bad input,
3 infeasible or not converged; an unexpected error prints one line and gives 1.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from collections.abc import Sequence

from .._version import __version__
from ..errors import EyeControlError
from ._common import CliError, fail

# Command modules, in the order --help shows them.
COMMANDS = ("inverse", "direct", "compare", "simulate", "saccade", "main_sequence", "compare_costs", "bench")


class _Parser(argparse.ArgumentParser):
    """argparse that exits with 2 and one line on bad usage.

    It also reads ``-inf``, ``-nan`` and ``-1e-3`` as values, not as options,
    so that such numbers reach the validators and get a clear message.
    """

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(
            r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="eyecontrol",
        description="Oculomotor plant toolkit: inverse and direct static problems, "
        "dynamics and optimal saccades (EYESHOTS D1.4a).",
    )
    parser.add_argument("--version", action="version", version=f"eyecontrol {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{name}":
                continue  # not built yet
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # usage errors (2), --help and --version (0)
        return exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        return fail(str(exc), exc.exit_code, args, status=exc.status)
    except EyeControlError as exc:
        return fail(str(exc), exc.exit_code, args, status=exc.status, result=exc.result)
    except KeyboardInterrupt:
        return fail("interrupted", 130, args)
    except Exception as exc:  # noqa: BLE001 - the CLI never shows a traceback
        return fail(f"internal error: {type(exc).__name__}: {exc}", 1, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
