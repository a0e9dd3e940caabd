"""Pulley displacement: torsion appears and grows as the pulleys leave the mirror placement."""

import math

import numpy as np
import pytest

from eyecontrol import PlantParams
from eyecontrol.direct import pulley_displacement_sweep
from eyecontrol.direct._result import pulley_torque
from eyecontrol.errors import InvalidInput
from tolerances import PULLEY_TORSION_DEG, TORQUE_RESIDUAL_NM

FORCES = np.array([[0.5635, 0.4786, 0.5026, 0.5867], [0.25, 0.0, 0.0, 0.2]])
SHIFTS = np.array([0.0, 0.25e-3, 0.5e-3, 1e-3, 2e-3])  # m


@pytest.mark.parametrize("direction", [(1, 0, 0), (0, 1, 0), (0, 0, 1)])
def test_torsion_grows_with_displacement(direction):
    s = pulley_displacement_sweep(SHIFTS, FORCES, direction=direction)
    assert s.torsion.shape == (len(SHIFTS), 2)
    tors = np.abs(np.degrees(s.torsion))
    assert np.all(tors[0] < PULLEY_TORSION_DEG)  # mirror pulleys: Listing's law
    assert np.all(np.diff(tors, axis=0) > 0)
    np.testing.assert_allclose(s.distance, SHIFTS)


def test_sweep_equilibria_checked_with_numpy_geometry():
    s = pulley_displacement_sweep(SHIFTS, FORCES)
    for shift, u in zip(s.shifts, s.rotation_vector):
        P = PlantParams(pulley_shift=tuple(shift))
        gap = P.K * u - pulley_torque(u, FORCES, P)
        assert np.max(np.linalg.norm(gap, axis=-1)) < TORQUE_RESIDUAL_NM
    # 1 mm of lateral shift is far from negligible: about half a degree of torsion
    assert 0.1 < abs(math.degrees(s.torsion[3, 0])) < 2.0


def test_vector_shifts_and_bad_input():
    s = pulley_displacement_sweep([[0, 0, 0], [1e-3, 0, 0]], FORCES[0])
    assert s.torsion.shape == (2,)
    with pytest.raises(InvalidInput, match="shifts"):
        pulley_displacement_sweep(np.zeros((2, 2)), FORCES)
    with pytest.raises(InvalidInput, match="direction"):
        pulley_displacement_sweep(SHIFTS, FORCES, direction=(0, 0, 0))
