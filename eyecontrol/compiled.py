"""Compile small CasADi Functions to C once, and keep the shared library on disk.

CasADi's own ``jit`` option compiles again in every process.  Here a
Function's generated C source is hashed, compiled with the system C compiler
into ``cache_dir()/<name>-<hash>.so`` and loaded with ``casadi.external``;
later processes load the cached library in milliseconds.  Use it for small
per-interval or per-case Functions only: compiling a whole expanded NLP takes
many minutes.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from .errors import SolverNotFound

__all__ = ["cache_dir", "compile_function", "compiler_available"]

_FLAGS = ("-O2", "-fPIC", "-shared")


def cache_dir() -> Path:
    """``$EYECONTROL_CACHE``, else ``$XDG_CACHE_HOME/eyecontrol``, else ``~/.cache/eyecontrol``."""
    root = os.environ.get("EYECONTROL_CACHE")
    if root:
        return Path(root)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "eyecontrol"


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc") or shutil.which("clang")


def compiler_available() -> bool:
    """True when a C compiler is on the PATH (or named by ``$CC``)."""
    return _compiler() is not None


def compile_function(f: ca.Function, *, directory: Path | None = None) -> ca.Function:
    """Return ``f`` compiled to native code, from the disk cache when it is there.

    Parameters
    ----------
    f : a CasADi Function that supports code generation (SX Functions, and
        rootfinders with ``fast_newton``).
    directory : where the libraries live; :func:`cache_dir` by default.

    Raises
    ------
    SolverNotFound
        No C compiler, or the compiler failed.
    """
    cc = _compiler()
    if cc is None:
        raise SolverNotFound("compiling a CasADi Function needs a C compiler (gcc, cc or clang, or $CC); "
                             "none was found: install one or run without compilation")
    folder = Path(directory) if directory is not None else cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    name = f.name()
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(f"{name}.c")
        gen.add(f)
        gen.generate(tmp + os.sep)
        source = Path(tmp) / f"{name}.c"
        stamp = " ".join((cc, *_FLAGS, ca.__version__)).encode()
        digest = hashlib.sha256(source.read_bytes() + stamp).hexdigest()[:16]
        library = folder / f"{name}-{digest}.so"
        if not library.exists():
            # compile beside the target, then rename: concurrent processes never load a partial file
            partial = folder / f".{library.name}.{os.getpid()}.tmp"
            try:
                subprocess.run([cc, *_FLAGS, str(source), "-o", str(partial), "-lm"], check=True,
                               capture_output=True, text=True)
            except (subprocess.CalledProcessError, OSError) as exc:
                detail = getattr(exc, "stderr", None) or str(exc)
                raise SolverNotFound(f"the C compiler failed on {name}: {detail.strip()[:300]}") from exc
            os.replace(partial, library)
    return ca.external(name, str(library))
