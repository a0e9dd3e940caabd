"""``eyecontrol export-osim``: bad input exits 2 with one line, before OpenSim is started."""

import contextlib
import io
import json
import re

import pytest

import eyecontrol.opensim.runtime as runtime
from eyecontrol.cli import main


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("extra, match", [
    (["--actuator", "muscle"], "argument --actuator: invalid choice: 'muscle'"),
    (["--wrap", "cylinder"], "argument --wrap: invalid choice: 'cylinder'"),
    (["--ipd", "0.06"], "--ipd applies to two eyes; add --binocular"),
    (["--binocular", "--ipd", "0.5"], r"--ipd = 0.5 is outside the supported range \(0, 0.2\] m"),
    (["--binocular", "--ipd", "nan"], "expected a finite number"),
])
def test_bad_options_exit_2(tmp_path, extra, match):
    code, out, err = _run(["export-osim", "--output", str(tmp_path / "eye.osim"), *extra])
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert re.search(match, err)
    assert not list(tmp_path.iterdir())


def test_unwritable_output_exits_2(tmp_path):
    code, _, err = _run(["export-osim", "--output", str(tmp_path / "missing" / "eye.osim")])
    assert code == 2
    assert "cannot write" in err and "does not exist" in err
    code, _, err = _run(["export-osim", "--output", str(tmp_path)])
    assert code == 2 and "it is a folder" in err


def test_missing_opensim_exits_2_with_the_install_command(tmp_path, monkeypatch):
    monkeypatch.setattr(runtime, "opensim_available", lambda: False)
    code, out, err = _run(["export-osim", "--output", str(tmp_path / "eye.osim"), "--json"])
    assert code == 2
    assert 'install it with pip install "eyecontrol[opensim]"' in err
    assert json.loads(out)["exit_code"] == 2
    assert not list(tmp_path.iterdir())
