"""Built saccade problems kept on disk, so that a new process loads them instead of building.

Building the NLP (:func:`eyecontrol.saccade.ocp.build_problem`) takes seconds
in every new process: the step Functions' symbolic derivatives, the MX graph
and IPOPT's ``nlpsol``.  Here the built solver and its step Functions are
saved with CasADi's serialiser (:class:`casadi.StringSerializer`, zlib-compressed) into the
verified, locked artifact folder of the compiled libraries
(:class:`eyecontrol.cache.Store`, :func:`eyecontrol.compiled.cache_dir`), and
a later process loads them (a few tenths of a second).

- **Key.**  The artifact's name holds a sha256 of everything that goes into
  the build: every argument of the build (plant parameters, muscle model,
  ``K``, ``M``, mode, compilation, IPOPT's verbosity and robustness), IPOPT's
  options, the CasADi version, whether a C compiler is there, the folder and
  the toolkit's own source.  The same inputs are recorded in the manifest,
  so any change builds (and saves) a new artifact and never uses the old one.
- **Verified.**  The Store opens an artifact only when its size and sha256
  match its manifest; a damaged or truncated one is built again.  A saved
  solver refers to its compiled step libraries by path, and CasADi loads them
  as it deserialises: each is checked against its own manifest first
  (a truncated shared library can kill the process when it is loaded), and if
  one is not whole the problem is built afresh, which compiles the library
  again.
- **Fallbacks.**  A folder that cannot be used, or a saved file that CasADi
  cannot read, leaves the problem built in the process, as without this module.
"""

from __future__ import annotations

import hashlib
import json
import time
import zlib
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import casadi as ca

from ..cache import Store, StoreUnavailable
from ..compiled import cache_dir, compiler_available, library_of
from ..plant import build_plant
from .assembly import StepFunctions
from .ocp import SaccadeProblem, _ipopt_options

__all__ = ["FORMAT", "problem_key", "load_or_build"]

FORMAT = 1  # a saved problem: zlib of the serialised JSON header, solver and four step Functions
_PACKAGE = Path(__file__).resolve().parent.parent


@lru_cache(maxsize=1)
def _source_digest() -> str:
    """sha256 of the toolkit's Python source: a saved problem is only as current as the code that built it."""
    h = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*.py")):
        h.update(path.relative_to(_PACKAGE).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def problem_key(args: dict[str, object], folder: Path) -> tuple[str, dict[str, str]]:
    """The artifact name and the manifest entries of the problem built from ``args``.

    ``args`` are the build's keyword arguments (see :func:`load_or_build`);
    each enters through its ``repr``, which for the frozen parameter
    dataclasses lists every field.
    """
    meta = {f"arg.{name}": repr(value) for name, value in sorted(args.items())}
    meta.update({
        "format": str(FORMAT),
        "casadi": ca.__version__,
        "ipopt": json.dumps(_ipopt_options(bool(args.get("verbose")), bool(args.get("robust"))), sort_keys=True),
        "compiler": str(compiler_available()),
        "folder": str(Path(folder).resolve()),
        "source": _source_digest(),
    })
    digest = hashlib.sha256(json.dumps(meta, sort_keys=True).encode()).hexdigest()
    name = f"saccade_nlp-K{args.get('K')}-M{args.get('M')}-{args.get('mode')}-{digest[:16]}.casadi"
    return name, meta


def load_or_build(build: Callable[..., SaccadeProblem], **args: object) -> SaccadeProblem:
    """The problem ``build(**args)``, loaded from the cache folder when it was saved there before.

    Parameters
    ----------
    build : the builder, :func:`eyecontrol.saccade.ocp._build`; its keyword
        arguments must include ``params`` and ``muscle``.
    args : the builder's keyword arguments, all part of the key.
    """
    store = Store(cache_dir())
    key, meta = problem_key(args, store.folder)
    fresh: list[SaccadeProblem] = []

    def build_and_save(out: Path) -> None:
        problem = build(**args)
        fresh.append(problem)
        _save(problem, out)

    try:
        path = store.get_or_build(key, build_and_save, meta=meta)
    except StoreUnavailable:
        return fresh[0] if fresh else build(**args)
    if fresh:
        return fresh[0]
    t0 = time.perf_counter()
    try:
        loaded = _load(path)
    except RuntimeError:  # a file this CasADi cannot read: build in the process
        loaded = None
    if loaded is None:
        return build(**args)
    solver, steps, header = loaded
    return SaccadeProblem(plant=build_plant(args["params"], args["muscle"]), intervals=int(header["intervals"]),
                          substeps=int(header["substeps"]), mode=str(header["mode"]), solver=solver, steps=steps,
                          compiled=bool(header["compiled"]), nw=int(header["nw"]), ng=int(header["ng"]),
                          build_time_s=time.perf_counter() - t0)


def _save(problem: SaccadeProblem, out: Path) -> None:
    libraries = [library_of(f) for f in problem.steps.functions()]
    header = {"intervals": problem.intervals, "substeps": problem.substeps, "mode": problem.mode,
              "compiled": problem.compiled, "nw": problem.nw, "ng": problem.ng,
              "libraries": [str(p) for p in libraries if p is not None]}
    writer = ca.StringSerializer()
    writer.pack(json.dumps(header))
    writer.pack(problem.solver)
    writer.pack(list(problem.steps.functions()))
    # CasADi's text encoding of the graph's index vectors shrinks ~13x, and a small file hashes faster
    out.write_bytes(zlib.compress(writer.encode().encode("ascii"), 1))


def _load(path: Path) -> tuple[ca.Function, StepFunctions, dict] | None:
    """The saved solver, step Functions and header; ``None`` when a library it needs is not whole."""
    try:
        text = zlib.decompress(path.read_bytes()).decode("ascii")
    except (OSError, zlib.error, UnicodeDecodeError):
        return None
    reader = ca.StringDeserializer(text)
    header = json.loads(reader.unpack())
    for library in map(Path, header["libraries"]):
        if not Store(library.parent).intact(library.name):
            return None  # checked before CasADi opens it with the solver below
    solver = reader.unpack()
    steps = StepFunctions.from_functions(*reader.unpack())
    return solver, steps, header
