"""Running OpenSim, an optional dependency, in its own process.

OpenSim 4.6 bundles CasADi 3.6.5 under the library name of the casadi wheel
that eyecontrol runs on (``libcasadi.so.3.7``); the dynamic loader keeps
whichever copy comes first, so ``import opensim`` after ``import casadi``
fails (and the other way round).  The bridge therefore never imports
``opensim`` here: :func:`run_worker` hands a JSON task to the scripts of
:mod:`eyecontrol.opensim.worker` in a fresh interpreter and reads back their
JSON result.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from ..errors import EyeControlError, SolverNotFound

__all__ = ["INSTALL_HINT", "WORKER", "opensim_available", "require_opensim", "run_worker"]

INSTALL_HINT = 'pip install "eyecontrol[opensim]"'
WORKER = Path(__file__).with_name("worker") / "main.py"


def opensim_available() -> bool:
    """True when the ``opensim`` package is installed (found without importing it)."""
    return importlib.util.find_spec("opensim") is not None


def require_opensim() -> None:
    """Raise :class:`SolverNotFound` with the install command when OpenSim is missing."""
    if not opensim_available():
        raise SolverNotFound(f"OpenSim is not installed; install it with {INSTALL_HINT}")


def run_worker(task: dict[str, Any], *, timeout_s: float | None = None) -> dict[str, Any]:
    """Run one OpenSim task in a separate interpreter and return its result.

    Raises
    ------
    SolverNotFound
        OpenSim is not installed.
    EyeControlError
        The worker failed (its message, or the tail of its log when it crashed).
    """
    require_opensim()
    with tempfile.TemporaryDirectory(prefix="eyecontrol-opensim-") as folder:
        task_path, result_path = os.path.join(folder, "task.json"), os.path.join(folder, "result.json")
        with open(task_path, "w") as handle:
            json.dump(task, handle)
        try:
            # in the temporary folder, where OpenSim's opensim.log and Moco's stop file go
            proc = subprocess.run([sys.executable, str(WORKER), task_path, result_path], capture_output=True,
                                  text=True, timeout=timeout_s, cwd=folder)
        except subprocess.TimeoutExpired as exc:
            raise EyeControlError(f"the OpenSim worker ({task['task']}) did not finish in {timeout_s:g} s",
                                  status="timeout") from exc
        if not os.path.exists(result_path):
            tail = (proc.stderr or proc.stdout or "").strip().splitlines()[-3:]
            raise EyeControlError(f"the OpenSim worker ({task['task']}) crashed with exit code {proc.returncode}: "
                                  f"{' / '.join(tail) or 'no output'}", status="worker_crashed")
        with open(result_path) as handle:
            out = json.load(handle)
    if not out["ok"]:
        raise EyeControlError(f"OpenSim failed ({task['task']}): {out['error']}", status="opensim_error")
    result = out["result"]
    result["worker_log"] = proc.stdout + proc.stderr
    return result
