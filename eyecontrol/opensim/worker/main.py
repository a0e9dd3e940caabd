"""Entry point of the OpenSim worker: ``python main.py TASK.json RESULT.json``.

Reads one task (``{"task": name, ...}``), runs it and writes
``{"ok": true, "result": ...}`` or ``{"ok": false, "error": message}`` to the
result file.  OpenSim's own log goes to stdout and stderr, which the caller
keeps apart from the result.
"""

from __future__ import annotations

import json
import sys


def _run(task: dict) -> dict:
    import opensim

    opensim.Logger.setLevelString("Warn")
    from osim_tasks import TASKS

    if task.get("task") == "moco":
        from osim_moco import solve

        return solve(task)
    if task.get("task") not in TASKS:
        raise ValueError(f"unknown worker task {task.get('task')!r}")
    return TASKS[task["task"]](task)


def main(argv: list[str]) -> int:
    task_path, result_path = argv[1], argv[2]
    with open(task_path) as handle:
        task = json.load(handle)
    try:
        out = {"ok": True, "result": _run(task)}
    except Exception as exc:  # noqa: BLE001 - reported to the caller, which raises its own error
        out = {"ok": False, "error": f"{type(exc).__name__}: {exc}".strip()}
    with open(result_path, "w") as handle:
        json.dump(out, handle)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
