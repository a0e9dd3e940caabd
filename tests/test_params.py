import math

import pytest

from eyecontrol import InvalidInput, PlantParams, preset
from eyecontrol.params import HillMuscleParams, LinearMuscleParams


def test_presets():
    assert PlantParams.paper().radius == 0.011
    assert preset("text").radius == 0.012
    p = preset("paper")
    assert math.isclose(p.K, 66.4 * 0.011**2)
    assert math.isclose(p.B, 3.1 * 0.011**2)
    assert math.isclose(p.J, 2.2e-3 * 0.011**2)
    assert math.isclose(math.degrees(p.beta), 55.0)
    assert p.is_mirror


def test_frozen_and_hashable():
    p = PlantParams()
    with pytest.raises(AttributeError):
        p.radius = 0.02  # type: ignore[misc]
    assert hash(p) == hash(PlantParams())


@pytest.mark.parametrize("field", ["radius", "Kp", "Bp", "Jp", "mass", "pulley_distance"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_invalid_values_name_the_field(field, value):
    with pytest.raises(InvalidInput, match=rf"PlantParams\.{field} must be positive and finite"):
        PlantParams(**{field: value})


@pytest.mark.parametrize("beta", [0.0, math.pi / 2, -0.1, 2.0, float("nan")])
def test_beta_range(beta):
    with pytest.raises(InvalidInput, match=r"PlantParams\.beta must lie in \(0, pi/2\)"):
        PlantParams(beta=beta)


def test_unknown_preset():
    with pytest.raises(InvalidInput, match="unknown parameter preset 'wide'"):
        preset("wide")


def test_pulley_options_validated():
    with pytest.raises(InvalidInput, match="pulley_shift must be 3 finite numbers"):
        PlantParams(pulley_shift=(0.0, 0.0))
    with pytest.raises(InvalidInput, match="pulleys must be four"):
        PlantParams(pulleys=((0, 0, 1),))
    assert not PlantParams(pulley_shift=(0.0, 0.0, 1e-3)).is_mirror


@pytest.mark.parametrize("cls,field", [(LinearMuscleParams, "K_LT"), (HillMuscleParams, "f_max")])
def test_muscle_params_validated(cls, field):
    with pytest.raises(InvalidInput, match=rf"{cls.__name__}\.{field} must be positive"):
        cls(**{field: -1.0})
