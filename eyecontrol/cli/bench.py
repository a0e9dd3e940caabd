"""``eyecontrol bench``: solver timings, checked against references.

Runs the suites of :data:`eyecontrol.bench.SUITES` and writes the report:
the Markdown report on stdout (or one JSON object with ``--json``), and on
request a Markdown file, a CSV table and a latency plot.  Every output path
is checked before anything runs, so a typo costs no benchmark time.
"""

from __future__ import annotations

import argparse
import json

from ..bench import SUITES
from ..bench.report import to_markdown, write_csv, write_text
from ..bench.runner import check_solvers, payload, run_suites, select_suites
from ..results import to_jsonable
from . import _signals
from ._common import CliError, check_outputs, log, write_stdout


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "bench", help="time the solvers on this machine, checked against references",
        description="Time the inverse, direct and saccade solvers in-process (warm-up, "
        "repetitions until a time budget is used, median and p95) and check every answer "
        "against a reference. Progress goes to stderr.")
    parser.add_argument("--suite", default="all", choices=[*SUITES, "all"],
                        help="which suite to run (default: all)")
    parser.add_argument("--solver", nargs="+", action="extend", metavar="NAME",
                        help="only these solvers or methods (e.g. osqp daqp newton); "
                        "an uninstalled backend is skipped with a note")
    parser.add_argument("--quick", action="store_true",
                        help="smaller problems and budgets: all suites in under two minutes")
    parser.add_argument("--json", action="store_true", help="write one JSON object to stdout")
    parser.add_argument("--output", metavar="PATH", help="write the Markdown report here")
    parser.add_argument("--csv", metavar="PATH", help="write the rows as CSV here")
    parser.add_argument("--plot", metavar="PATH",
                        help="bar chart of per-solve latency (format from the extension)")
    parser.add_argument("--strict", action="store_true",
                        help="exit 3 when any timed answer missed its reference")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=handler)


def _plot(data: dict, path: str) -> None:
    import matplotlib.pyplot as plt

    from ..plots.bench import plot_latency

    plt.close(plot_latency(data, path))


def handler(args: argparse.Namespace) -> int:
    names = select_suites(args.suite)
    solvers = check_solvers(args.solver, names)
    check_outputs({"--output": args.output, "--csv": args.csv, "--plot": args.plot})

    run = run_suites(names, quick=args.quick, solvers=solvers, progress=not args.no_progress)
    data = payload(run)
    report = to_markdown(data)
    _signals.check()
    for path, write in ((args.output, lambda p: write_text(p, report)), (args.csv, lambda p: write_csv(p, data)),
                        (args.plot, lambda p: _plot(data, p))):
        if path:
            try:
                write(path)
            except OSError as exc:
                raise CliError(f"cannot write {path}: {exc.strerror or exc}") from None

    write_stdout(json.dumps(to_jsonable(data)) if args.json else report)
    failed = [r for s in run.suites for r in s.failures]
    for row in failed:
        log(f"eyecontrol bench: FAIL {row.suite} {row.label}: found {row.found}/{row.n}, "
            f"max error {row.max_error:.3g}")
    for message in run.errors:
        log(f"eyecontrol bench: error: {message}")
    if run.errors:
        return 1
    return 3 if failed and args.strict else 0
