"""Benchmark output: the JSON payload, the Markdown report and the CSV table.

Everything is built from one JSON-ready payload (:func:`assemble`), so that
the report, the CSV file and the plot of one run always agree and can be
made again from a saved ``--json`` file:

``rows``
    one object per timed case with the fields of
    :data:`eyecontrol.bench.core.ROW_FIELDS` (``suite``, ``case``,
    ``solver``, ``settings``, ``n``, ``median_s``, ``p95_s``, ``total_s``,
    ``build_s``, ``found``, ``max_error``, ``error_unit``);
``ratios``
    ``name``, ``slow``, ``fast``, ``ratio`` (per solve), ``goal``, ``met``;
``machine``
    CPU, cores, Python and library versions, date;
``notes``
    skipped backends and suites, and what each suite says about its method;
``suites``, ``quick``, ``solvers``
    what was run, with the wall time of each suite.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from typing import Any

from ..fileio import atomic_write
from ..results import to_jsonable
from .core import ROW_FIELDS, BenchRow, Suite

__all__ = ["assemble", "to_markdown", "write_csv", "write_text", "format_seconds", "row_ok"]


def assemble(suites: Sequence[Suite], machine: dict[str, Any], *, quick: bool = False,
             solvers: Sequence[str] | None = None,
             wall_s: dict[str, float] | None = None) -> dict[str, Any]:
    """The JSON payload of one run (strict JSON: non-finite numbers become null)."""
    wall_s = wall_s or {}
    payload = {
        "rows": [r.as_dict() for s in suites for r in s.rows],
        "ratios": [dict(q.as_dict(), suite=s.name) for s in suites for q in s.ratios],
        "machine": machine,
        "notes": [n for s in suites for n in s.notes],
        "suites": [{"name": s.name, "rows": len(s.rows), "failures": len(s.failures),
                    "wall_s": wall_s.get(s.name)} for s in suites],
        "quick": bool(quick),
        "solvers": list(solvers) if solvers else None,
    }
    return to_jsonable(payload)


def row_ok(row: dict[str, Any]) -> bool:
    """A payload row whose every answer matched the reference."""
    err = row.get("max_error")
    return row.get("found") == row.get("n") and err is not None and math.isfinite(err)


def format_seconds(value: float | None) -> str:
    """Seconds in a readable unit: ``812 ns``, ``3.41 µs``, ``12.0 ms``, ``1.52 s``."""
    if value is None or not math.isfinite(value):
        return "n/a"
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "µs")):
        if abs(value) >= scale:
            return f"{value / scale:.3g} {unit}"
    return f"{value * 1e9:.3g} ns"


def _error(value: float | None, unit: str | None = None) -> str:
    return "n/a" if value is None else f"{value:.1e}" + (f" {unit}" if unit else "")


def _md_table(headers: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return lines


def _rows_table(rows: list[dict[str, Any]]) -> list[str]:
    body = []
    for r in rows:
        n = r["n"] or 1
        per = None if r["median_s"] is None else r["median_s"] / n
        found = f"{r['found']}/{r['n']}" + ("" if row_ok(r) else " **FAIL**")
        body.append([r["case"], r["solver"], r["settings"], str(r["n"]),
                     format_seconds(r["median_s"]), format_seconds(r["p95_s"]),
                     format_seconds(per), format_seconds(r["build_s"]) if r["build_s"] else "-",
                     found, _error(r["max_error"], r.get("error_unit"))])
    headers = ["case", "solver", "settings", "n", "median / call", "p95 / call",
               "median / solve", "build", "found", "max error"]
    return _md_table(headers, body)


def _ratio_table(ratios: list[dict[str, Any]], failing: set[str]) -> list[str]:
    body = []
    for q in ratios:
        if q["ratio"] is None:
            value = "n/a (a side failed)"
        else:
            value = f"{q['ratio']:,.0f}×" if q["ratio"] >= 100 else f"{q['ratio']:.3g}×"
        if q["ratio"] is not None and q["suite"] in failing:
            value += " (suite has FAIL rows)"  # a suite may build ratios without Ratio.between
        goal = "-" if q["goal"] is None else f"≥ {q['goal']:g}×"
        met = {True: "yes", False: "**no**", None: "-"}[q["met"]]
        body.append([q["suite"], q["name"], q["fast"], q["slow"], value, goal, met])
    return _md_table(["suite", "ratio", "fast", "slow", "speed-up", "goal", "met"], body)


def _machine_line(machine: dict[str, Any]) -> str:
    libs = ", ".join(f"{k} {machine.get(k)}" for k in ("numpy", "casadi", "osqp", "qpsolvers")
                     if machine.get(k))
    backends = ", ".join(f"{k} {v}" for k, v in (machine.get("backends") or {}).items() if v)
    line = (f"{machine.get('cpu')}, {machine.get('cores')} cores, {machine.get('platform')}; "
            f"Python {machine.get('python')}; {libs}")
    line += f"; backends: {backends}" if backends else ""
    load = machine.get("load_1min")
    return line + (f"; load average at start {load:g}" if load is not None else "")


def to_markdown(payload: dict[str, Any], *, title: str = "eyecontrol bench") -> str:
    """The Markdown report of a payload: machine, one table per suite, ratios, notes."""
    machine = payload.get("machine", {})
    mode = "quick" if payload.get("quick") else "full"
    lines = [f"# {title}", "",
             f"Run on {machine.get('date')} ({mode} mode"
             + (f", solvers: {', '.join(payload['solvers'])}" if payload.get("solvers") else "")
             + ").", "",
             f"**Machine:** {_machine_line(machine)}.", "",
             "Times are in-process wall-clock medians and 95th percentiles of repeated calls "
             "after a warm-up; *per solve* divides a batched call by its n. `found` counts the "
             "answers that matched the reference; a row marked **FAIL** is shown but no speed-up "
             "is claimed from it.", ""]
    rows = payload.get("rows", [])
    for s in payload.get("suites", []):
        mine = [r for r in rows if r["suite"] == s["name"]]
        wall = s.get("wall_s")
        lines += [f"## {s['name']}" + (f" ({wall:.1f} s)" if wall is not None else ""), ""]
        lines += (_rows_table(mine) if mine else ["No rows: see the notes."]) + [""]
    if payload.get("ratios"):
        lines += ["## Ratios", "", "Measured side by side in this run, per solve.", ""]
        failing = {s["name"] for s in payload.get("suites", []) if s.get("failures")}
        lines += _ratio_table(payload["ratios"], failing) + [""]
    if payload.get("notes"):
        lines += ["## Notes", ""] + [f"- {n}" for n in payload["notes"]] + [""]
    return "\n".join(lines)


def write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (the caller checked that it is writable)."""
    with atomic_write(path) as handle:
        handle.write(text if text.endswith("\n") else text + "\n")


def write_csv(path: str, payload: dict[str, Any] | Sequence[BenchRow]) -> None:
    """The rows as CSV, one column per field of ``ROW_FIELDS``, full precision."""
    rows = payload["rows"] if isinstance(payload, dict) else [r.as_dict() for r in payload]
    with atomic_write(path, newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(ROW_FIELDS)
        for r in rows:
            writer.writerow(["" if r.get(k) is None else (repr(float(r[k])) if isinstance(r[k], float)
                                                           else r[k]) for k in ROW_FIELDS])
