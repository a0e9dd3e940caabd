"""The on-disk compile cache for small CasADi Functions: verified, locked, cleaned up.

The fault tests run real processes on a temporary cache, with ``$CC`` a
wrapper script around the real compiler that logs each invocation (and can
be made slow, or hang after writing part of its output).
"""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time

import casadi as ca
import numpy as np
import pytest
from tolerances import COMPILED_ATOL

from eyecontrol import SolverNotFound
from eyecontrol.cache import Store, StoreUnavailable
from eyecontrol.compiled import compile_function, compiler_available

pytestmark = pytest.mark.skipif(not compiler_available(), reason="no C compiler on this machine")

X = [0.3, -1.2, 0.7]

# builds the Function the tests compile; the probe process prints what it computed
_FUNCTION = """
import casadi as ca
x = ca.SX.sym("x", 3)
f = ca.Function("ec_test_poly", [x], [ca.vertcat(ca.sin(x[0]) * x[1], ca.exp(x[2]) - x[0] ** 2)])
"""
_PROBE = _FUNCTION + """
import json, os, sys, time
import numpy as np
from eyecontrol.compiled import compile_function
barrier = os.environ.get("EC_BARRIER")
if barrier:  # start compile_function together with the other probe
    open(os.path.join(barrier, str(os.getpid())), "w").close()
    while len(os.listdir(barrier)) < 2:
        time.sleep(0.01)
g = compile_function(f)
print(json.dumps({"value": np.array(g(%r)).ravel().tolist(), "class": g.class_name()}))
""" % (X,)


def _function() -> ca.Function:
    scope: dict = {}
    exec(_FUNCTION, scope)
    return scope["f"]


def _expected() -> np.ndarray:
    return np.array(_function()(X)).ravel()


@pytest.fixture
def env(tmp_path):
    """A process environment with its own cache, temp folder and logging compiler."""
    cc = tmp_path / "cc"
    cc.write_text(textwrap.dedent(f"""\
        #!/bin/sh
        if [ -n "$EC_CC_HANG" ]; then
          # a compiler that has written part of its output when it is stopped
          for a in "$@"; do [ "$prev" = "-o" ] && printf partial > "$a"; prev="$a"; done
          echo $$ >> "$EC_CC_LOG"
          exec sleep 30
        fi
        echo $$ >> "$EC_CC_LOG"
        sleep "${{EC_CC_SLEEP:-0}}"
        exec {shutil.which("gcc") or shutil.which("cc")} "$@"
        """))
    cc.chmod(0o755)
    (tmp_path / "tmp").mkdir()
    return {**os.environ, "EYECONTROL_CACHE": str(tmp_path / "cache"), "CC": str(cc),
            "EC_CC_LOG": str(tmp_path / "cc.log"), "TMPDIR": str(tmp_path / "tmp")}


def _compiles(env) -> int:
    try:
        with open(env["EC_CC_LOG"]) as fh:
            return len(fh.read().split())
    except FileNotFoundError:
        return 0


def _probe(env, **extra):
    # Ctrl-C's default action: a shell's background job (pytest run with &) starts with SIGINT
    # ignored, and its children would inherit that and never see the SIGINT a test sends.
    return subprocess.Popen([sys.executable, "-c", _PROBE], env={**env, **extra}, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _check_answer(proc, compiled=True) -> str:
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    result = json.loads(out)
    np.testing.assert_allclose(result["value"], _expected(), rtol=0, atol=COMPILED_ATOL)
    assert (result["class"] == "External") == compiled
    return err


def _check_cache(env) -> None:
    """Only the library, its manifest (which it matches) and its lock file are left."""
    folder = env["EYECONTROL_CACHE"]
    names = sorted(os.listdir(folder))
    (lib,) = [n for n in names if n.endswith(".so")]
    assert names == sorted([lib, f"{lib}.json", f".{lib}.lock"])
    data = open(os.path.join(folder, lib), "rb").read()
    manifest = json.load(open(os.path.join(folder, f"{lib}.json")))
    assert (manifest["size"], manifest["sha256"]) == (len(data), hashlib.sha256(data).hexdigest())
    assert os.listdir(env["TMPDIR"]) == []


def test_compiled_function_agrees_and_is_cached(env):
    _check_answer(_probe(env))
    assert _compiles(env) == 1
    (lib,) = [n for n in os.listdir(env["EYECONTROL_CACHE"]) if n.endswith(".so")]
    stamp = os.stat(os.path.join(env["EYECONTROL_CACHE"], lib)).st_mtime_ns
    _check_answer(_probe(env))
    assert _compiles(env) == 1  # loaded, not compiled again
    assert os.stat(os.path.join(env["EYECONTROL_CACHE"], lib)).st_mtime_ns == stamp
    _check_cache(env)


@pytest.mark.parametrize("damage", ["truncated", "empty"])
def test_a_damaged_library_is_rebuilt(env, damage):
    _check_answer(_probe(env))
    (lib,) = [n for n in os.listdir(env["EYECONTROL_CACHE"]) if n.endswith(".so")]
    path = os.path.join(env["EYECONTROL_CACHE"], lib)
    os.truncate(path, os.path.getsize(path) // 2 if damage == "truncated" else 0)
    _check_answer(_probe(env))  # no bus error, no CasADi assertion: the return code is 0
    assert _compiles(env) == 2
    _check_cache(env)


def test_two_processes_on_an_empty_cache_compile_once(env, tmp_path):
    barrier = tmp_path / "barrier"
    barrier.mkdir()
    procs = [_probe(env, EC_BARRIER=str(barrier), EC_CC_SLEEP="1") for _ in range(2)]
    for proc in procs:
        _check_answer(proc)
    assert _compiles(env) == 1
    _check_cache(env)


@pytest.mark.parametrize("where", ["a file", "under a file", "unwritable"])
def test_an_unusable_cache_runs_interpreted_with_a_warning(env, tmp_path, where):
    blocker = tmp_path / "blocker"
    if where == "unwritable":
        blocker.mkdir()
        blocker.chmod(0o500)
        if os.access(blocker, os.W_OK):
            pytest.skip("running as a user who can write anywhere")
    else:
        blocker.write_text("not a folder")
    cache = blocker if where == "a file" else blocker / "eyecontrol"
    err = _check_answer(_probe({**env, "EYECONTROL_CACHE": str(cache)}), compiled=False)
    assert "RuntimeWarning: the compile cache cannot be used" in err
    assert "set EYECONTROL_CACHE to a writable folder" in err
    assert err.count("RuntimeWarning") == 1
    assert _compiles(env) == 0


def test_missing_parents_are_created(env, tmp_path):
    env = {**env, "EYECONTROL_CACHE": str(tmp_path / "a" / "b" / "cache")}
    assert "Warning" not in _check_answer(_probe(env))
    _check_cache(env)


def _hang(env):
    """A probe whose compiler has started, written part of the library, and hangs."""
    proc = _probe(env, EC_CC_HANG="1")
    deadline = time.monotonic() + 60
    while _compiles(env) == 0:
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    return proc


def _leftovers(env) -> list[str]:
    return [n for n in os.listdir(env["EYECONTROL_CACHE"]) if not n.endswith(".lock")] + os.listdir(env["TMPDIR"])


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_an_interrupted_compile_leaves_nothing_behind(env, sig):
    proc = _hang(env)
    proc.send_signal(sig)
    proc.communicate(timeout=30)
    assert proc.returncode == -sig  # the process still ends by the signal
    assert _leftovers(env) == []
    _check_answer(_probe(env))
    _check_cache(env)


def test_a_killed_compile_is_cleaned_by_the_next_process(env):
    proc = _hang(env)
    proc.kill()
    proc.communicate(timeout=30)
    with open(env["EC_CC_LOG"]) as fh:
        os.kill(int(fh.read().split()[0]), signal.SIGKILL)  # the orphaned compiler
    assert _leftovers(env) != []  # what a SIGKILL leaves: the partial build folder
    _check_answer(_probe(env))
    assert _compiles(env) == 2
    _check_cache(env)


def test_a_failing_compiler_is_reported(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(SolverNotFound, match="the C compiler failed on ec_test_poly"):
        compile_function(_function(), directory=tmp_path / "cache")
    assert [n for n in os.listdir(tmp_path / "cache") if not n.endswith(".lock")] == []


def _writer(calls: list, text: bytes = b"artifact"):
    def build(path):
        calls.append(path)
        path.write_bytes(text)
    return build


def test_store_builds_once_and_rebuilds_what_does_not_verify(tmp_path):
    store, calls = Store(tmp_path), []
    path = store.get_or_build("k.bin", _writer(calls), meta={"v": "1"})
    assert path.read_bytes() == b"artifact" and len(calls) == 1
    assert store.get_or_build("k.bin", _writer(calls), meta={"v": "1"}) == path and len(calls) == 1
    path.write_bytes(b"artifacT")  # same size, other content
    store.get_or_build("k.bin", _writer(calls), meta={"v": "1"})
    assert len(calls) == 2 and path.read_bytes() == b"artifact"
    store.get_or_build("k.bin", _writer(calls), meta={"v": "2"})  # other inputs
    assert len(calls) == 3
    (tmp_path / "k.bin.json").write_text("{")  # a damaged manifest
    store.get_or_build("k.bin", _writer(calls), meta={"v": "2"})
    assert len(calls) == 4


def test_store_a_failing_build_leaves_no_temporaries(tmp_path):
    def build(path):
        (path.parent / "scratch").write_text("x")
        raise ZeroDivisionError("boom")

    with pytest.raises(ZeroDivisionError, match="boom"):
        Store(tmp_path).get_or_build("k.bin", build)
    assert os.listdir(tmp_path) == [".k.bin.lock"]


def test_store_a_waiter_gives_up_after_its_timeout(tmp_path):
    started, release, calls = threading.Event(), threading.Event(), []

    def slow(path):
        started.set()
        release.wait(30)
        _writer(calls)(path)

    builder = threading.Thread(target=Store(tmp_path).get_or_build, args=("k.bin", slow))
    builder.start()
    try:
        assert started.wait(30)
        with pytest.raises(StoreUnavailable, match="another process has been building k.bin .* for over 0.2 s"):
            Store(tmp_path).get_or_build("k.bin", _writer(calls), wait_s=0.2)
    finally:
        release.set()
        builder.join()
    assert len(calls) == 1
    assert Store(tmp_path).get_or_build("k.bin", _writer(calls)).read_bytes() == b"artifact" and len(calls) == 1


def test_store_removes_the_leftovers_of_killed_builds_of_any_key(tmp_path):
    stale = tmp_path / ".other.bin.999999.part"
    stale.mkdir()
    (stale / "other.bin").write_text("partial")
    Store(tmp_path).get_or_build("k.bin", _writer([]))
    assert sorted(os.listdir(tmp_path)) == [".k.bin.lock", ".other.bin.lock", "k.bin", "k.bin.json"]
