"""Writing an exported model to a file, and reading one back the way a user's OpenSim would."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

from .runtime import run_worker

__all__ = ["write_model", "ModelCheck", "check_model_file"]

# OpenSim's log levels that mean something in the file was not as it expected.
_TROUBLE = re.compile(r"\[(warning|error|critical)\]", re.IGNORECASE)


def write_model(spec: dict, path: str) -> dict:
    """Build ``spec``'s model in OpenSim, initialise it and write it to ``path`` (``.osim`` XML).

    The file is written where ``path`` says; callers that replace an existing
    file write to a temporary name in the same folder and rename it.
    Returns the worker's summary (numbers of forces and bodies).
    """
    return run_worker({"task": "export", "spec": spec, "path": os.path.abspath(path)})  # the worker runs elsewhere


@dataclass
class ModelCheck:
    """What OpenSim said while loading and initialising a model file.

    ``log`` is every message at level info and above; ``warnings`` the lines
    at warning, error or critical level; ``forces`` maps force names to their
    OpenSim class; ``coordinates`` and ``bodies`` are the model's names.
    """

    log: str
    warnings: list[str]
    forces: dict[str, str]
    coordinates: list[str]
    bodies: list[str]


def check_model_file(path: str) -> ModelCheck:
    """Load ``path`` with ``opensim.Model``, initialise it and realise its dynamics, collecting the log."""
    out = run_worker({"task": "load", "path": os.path.abspath(path)})
    lines = out["log"].splitlines()
    return ModelCheck(log=out["log"], warnings=[line for line in lines if _TROUBLE.search(line)],
                      forces=out["forces"], coordinates=out["coordinates"], bodies=out["bodies"])
