"""The on-disk compile cache for small CasADi Functions."""

import casadi as ca
import numpy as np
import pytest

from eyecontrol import SolverNotFound
from eyecontrol.compiled import compile_function, compiler_available

pytestmark = pytest.mark.skipif(not compiler_available(), reason="no C compiler on this machine")


def _function() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("ec_test_poly", [x], [ca.vertcat(ca.sin(x[0]) * x[1], ca.exp(x[2]) - x[0] ** 2)])


def test_compiled_function_agrees_and_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("EYECONTROL_CACHE", str(tmp_path))
    f = _function()
    g = compile_function(f)
    x = np.array([0.3, -1.2, 0.7])
    np.testing.assert_allclose(np.array(g(x)), np.array(f(x)), rtol=0, atol=1e-15)
    (lib,) = tmp_path.glob("ec_test_poly-*.so")
    stamp = lib.stat().st_mtime_ns
    np.testing.assert_allclose(np.array(compile_function(_function())(x)), np.array(f(x)), atol=1e-15)
    assert lib.stat().st_mtime_ns == stamp  # loaded, not compiled again
    assert list(tmp_path.glob(".*tmp")) == []


def test_a_failing_compiler_is_reported(tmp_path, monkeypatch):
    monkeypatch.setenv("EYECONTROL_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(SolverNotFound, match="the C compiler failed on ec_test_poly"):
        compile_function(_function())
