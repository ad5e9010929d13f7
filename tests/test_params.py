"""Plant parameters are validated strictly at construction: types, signs, and every
coefficient the equations of motion derive from them."""

import math

import gymnasium as gym
import numpy as np
import pytest

import crane_gym  # noqa: F401  (registers the ids)
from crane_gym import TABLE2, physics
from crane_gym.envs.dp_crane import DPCraneEnv
from crane_gym.params import MIN_MASS_MATRIX_CONDITION, CraneParams, strict_bool


# The absurd plants that used to fail late, with an arithmetic or a name error -----------
@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"m_c": 1e308}, r"m_c=1e\+308.* overflow"),  # was NameError: 'inf' in generated code
        ({"L1": 1e300}, r"L1=1e\+300.* overflow"),  # was OverflowError in coefficients
        ({"L1": 1e-300}, r"L1=1e-300.* underflow"),  # was ZeroDivisionError mid-step
        ({"m_c": "50"}, r"CraneParams\.m_c must be a real number, got '50'"),  # was stored
    ],
)
def test_absurd_plants_raise_value_error_naming_the_field(changes, message):
    with pytest.raises(ValueError, match=message):
        TABLE2.replace(**changes)
    with pytest.raises(ValueError, match=message):
        CraneParams(**changes)


@pytest.mark.parametrize("flag", ["perturbed", "friction"])
@pytest.mark.parametrize("value", ["False", "True", 0, 1, 0.0])
def test_env_flags_must_be_bools(flag, value):
    """``perturbed="False"`` used to mean True."""
    with pytest.raises(ValueError, match=rf"DPCraneEnv\.{flag} must be True or False"):
        DPCraneEnv(**{flag: value})
    with pytest.raises(ValueError, match=rf"DPCraneEnv\.{flag}"):
        gym.make("DPCrane-v0", **{flag: value})


def test_env_flags_accept_python_and_numpy_bools():
    env = DPCraneEnv(perturbed=np.bool_(False), friction=True)
    assert env.perturbed is False and env.friction is True
    assert strict_bool("X", "flag", np.True_) is True


# Types ---------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", ["50", b"50", True, False, 1 + 0j, None, [50.0], np.array([50.0])])
@pytest.mark.parametrize("field", ["m_c", "L2", "alpha1", "r_p"])
def test_fields_must_be_real_numbers(field, bad):
    with pytest.raises(ValueError, match=rf"CraneParams\.{field} must be a real number"):
        TABLE2.replace(**{field: bad})


@pytest.mark.parametrize("good", [50, np.float32(50.0), np.int64(50), np.array(50.0)])
def test_real_numbers_of_any_kind_are_stored_as_floats(good):
    params = TABLE2.replace(m_c=good)
    assert type(params.m_c) is float and params.m_c == 50.0
    assert params == TABLE2.replace(m_c=50.0)


@pytest.mark.parametrize(
    ("changes", "field"),
    [({"m_c": math.inf}, "m_c"), ({"g": math.nan}, "g"), ({"m_h": 10**400}, "m_h")],
)
def test_fields_must_be_finite(changes, field):
    with pytest.raises(ValueError, match=rf"CraneParams\.{field} must be finite"):
        TABLE2.replace(**changes)


@pytest.mark.parametrize(("field", "value"), [("m_p", 0.0), ("L1", -3.0), ("beta1", -1.0)])
def test_signs(field, value):
    with pytest.raises(ValueError, match=rf"CraneParams\.{field} must be"):
        TABLE2.replace(**{field: value})


# Derived coefficients ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"r_p": 1e-200}, r"r_p=1e-200 make R r_p\^2 underflow"),
        ({"r_p": 1e200}, r"r_p=1e\+200 make R r_p\^2 overflow"),
        ({"K_m": 1e300, "K_E": 1e300}, r"K_m=1e\+300, K_E=1e\+300.* overflow"),
        ({"g": 1e-320}, r"g=1e-320.*underflow"),  # subnormal: its inverse overflows
        ({"L2": 1e-170}, r"L2=1e-170 make m_p L2\^2 underflow"),
        ({"m_c": 1e-200, "m_h": 1e-200, "m_p": 1e-200}, r"m_c=1e-200.* underflow"),
    ],
)
def test_non_finite_derived_coefficients_name_their_fields(changes, message):
    with pytest.raises(ValueError, match=message):
        TABLE2.replace(**changes)


def test_a_numerically_singular_mass_matrix_is_rejected():
    """``det M / (M11 M22 M33) = m_c m_h / (M_chp M_hp)`` at rest, its minimum."""
    ratio = lambda p: (p.m_c / p.M_chp) * (p.m_h / p.M_hp)  # noqa: E731
    light_cart = TABLE2.replace(m_c=1e-6)
    assert ratio(light_cart) > MIN_MASS_MATRIX_CONDITION
    with pytest.raises(ValueError, match=r"m_c=1e-09.* numerically singular"):
        TABLE2.replace(m_c=1e-9)
    with pytest.raises(ValueError, match=r"m_h=1e-09.* numerically singular"):
        TABLE2.replace(m_h=1e-9)


@pytest.mark.parametrize("changes", [{"m_c": 1e300}, {"m_p": 1e-300}, {"m_c": 1e-6}])
def test_extreme_plants_that_pass_validation_step_without_arithmetic_errors(changes):
    params = TABLE2.replace(**changes)
    state = (0.0, 0.1, 0.2, 0.0, -0.1, 0.3)
    c = physics.coefficients(params)
    state = physics.rk4_step(math, c, state, 10.0, 1e-3, 0.0, None, (0.0, 0.0, 0.0))
    assert all(math.isfinite(s) for s in state)
    env = gym.make("DPCrane-v0", params=params)
    env.reset(seed=0)
    for _ in range(5):
        *_, info = env.step(np.array([0.5], dtype=np.float32))
    assert np.isfinite(info["state"]).all()
