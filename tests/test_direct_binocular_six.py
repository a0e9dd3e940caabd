"""The binocular direct problem with six muscles per eye: forces in, both orientations out (round trips)."""

import json
import math

import numpy as np
import pytest

from eyecontrol import InvalidInput, preset
from eyecontrol.binocular import Head
from eyecontrol.binocular.direct import direct_binocular
from eyecontrol.cli import main
from eyecontrol.geometry import listing_rotvec
from eyecontrol.inverse.pulley import pulley_forces
from eyecontrol.inverse.torsion import torsion_rotvec
from eyecontrol.names import SIX_MUSCLES

UPAT = preset("upat")
HEAD = Head.symmetric(UPAT)
ROUND_TRIP_RAD = 1e-10  # Newton's tol 1e-12 on the scaled residual, through a stiffness of ~1e-3 N m/rad


def _holding(u):
    return pulley_forces(u, UPAT, solver="exact").forces


def test_six_forces_per_eye_give_back_the_orientations_they_hold():
    # each eye at its own orientation (in its model frame), one with torsion: the obliques hold it
    u_left = listing_rotvec(math.radians(30), math.radians(15))
    u_right = torsion_rotvec(math.radians(200), math.radians(10), math.radians(2))
    r = direct_binocular(_holding(u_left), _holding(u_right), HEAD)
    assert r.converged and r.pulleys == "fixed"
    np.testing.assert_allclose(r.left.orientation.rotation_vector_eye, u_left, rtol=0, atol=ROUND_TRIP_RAD)
    np.testing.assert_allclose(r.right.orientation.rotation_vector_eye, u_right, rtol=0, atol=ROUND_TRIP_RAD)
    assert r.residual < 1e-12


def test_mirror_forces_look_straight_ahead_on_active_pulleys():
    f = _holding(np.zeros(3))
    r = direct_binocular(f, f, HEAD, pulleys="active")
    assert r.converged
    assert abs(float(r.vergence)) < 1e-9 and abs(float(r.cyclovergence)) < 1e-9


def test_cli_direct_binocular_with_six_muscles(capsys):
    u = listing_rotvec(math.radians(0), math.radians(10))
    f = [f"{x:.17g}" for x in _holding(u)]
    code = main(["direct", "--binocular", "--preset", "upat", "--forces-left", *f, "--forces-right", *f, "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["converged"] and out["muscles"] == list(SIX_MUSCLES)
    np.testing.assert_allclose(np.radians(out["left"]["rotation_vector_deg"]), u, atol=ROUND_TRIP_RAD)
    assert main(["direct", "--binocular", "--preset", "upat", "--forces-left", "1", "1", "1", "1",
                 "--forces-right", *f]) == 2
    assert "--forces-left needs 6 forces (LR SR MR IR SO IO) in N, got 4" in capsys.readouterr().err


def test_eyes_of_different_muscle_sets_are_refused():
    with pytest.raises(InvalidInput, match="both eyes must have the same muscles, got 4 and 6"):
        direct_binocular(np.ones(4), np.ones(6), Head(left=preset("paper"), right=UPAT))
