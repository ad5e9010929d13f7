"""The scenario registry: every entry valid, lookups, parameter ranges and draws."""

import math

import numpy as np
import pytest

from crane_gym import TABLE2, CraneParams
from crane_gym.constraints import ConstraintMonitor
from crane_gym.disturbances import DrydenGustWind
from crane_gym.envs import dp_crane
from crane_gym.scenarios import (
    PAPER_NONZERO_STATE,
    SCENARIOS,
    ParameterRanges,
    Scenario,
    get_scenario,
)

#: The scenario names the suite documents and the benchmark presets use.
REQUIRED = ("paper-zero", "paper-nonzero", "random-ic", "mismatch", "wind", "noisy", "s-curve",
            "stress")  # fmt: skip


# Registry ------------------------------------------------------------------------------
def test_registry_has_every_required_scenario_under_its_own_name():
    assert set(REQUIRED) <= set(SCENARIOS)
    for key, s in SCENARIOS.items():
        assert isinstance(s, Scenario) and s.name == key
        assert s.description.strip()


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_is_valid(name):
    """Initial states on the rail and inside the sway limits for many draws, target on
    the rail, wind buildable, noise/delay/rate limit well formed, plant draws valid."""
    s = SCENARIOS[name]
    monitor = ConstraintMonitor()  # the env's default rail (-2, 4) m
    lo, hi = monitor.rail_limits
    assert lo <= s.target <= hi
    rng = np.random.default_rng(0)
    states = np.array([s.draw_initial_state(rng) for _ in range(200)])
    assert states.shape == (200, 6) and np.isfinite(states).all()
    assert np.all(monitor.reasons(states) == "")
    assert s.reference in ("step", "s-curve") and s.move_duration > 0
    if s.wind is not None:
        assert isinstance(DrydenGustWind(**s.wind), DrydenGustWind)
    if s.sensor_noise is not None:
        assert len(s.sensor_noise) == 6 and min(s.sensor_noise) >= 0
    assert isinstance(s.sensor_delay, int) and s.sensor_delay >= 0
    assert s.rate_limit is None or s.rate_limit > 0
    if s.parameter_ranges is not None:
        for _ in range(20):
            assert isinstance(s.parameter_ranges.sample(TABLE2, rng), CraneParams)


def test_paper_scenarios_use_the_paper_initial_states():
    np.testing.assert_array_equal(SCENARIOS["paper-zero"].draw_initial_state(None), np.zeros(6))
    np.testing.assert_array_equal(
        SCENARIOS["paper-nonzero"].draw_initial_state(None), PAPER_NONZERO_STATE
    )
    assert PAPER_NONZERO_STATE == dp_crane.PAPER_NONZERO_STATE  # one definition, two names
    assert SCENARIOS["paper-zero"].target == SCENARIOS["paper-nonzero"].target == 1.0


def test_scenario_contents_match_their_descriptions():
    ric = SCENARIOS["random-ic"]
    rng = np.random.default_rng(1)
    states = np.array([ric.draw_initial_state(rng) for _ in range(2000)])
    low, high = states.min(0), states.max(0)
    np.testing.assert_allclose(low, [0, -0.3, -0.1, -0.1, -0.1, -0.1], atol=0.02)
    np.testing.assert_allclose(high, [2, 0.3, 0.1, 0.1, 0.1, 0.1], atol=0.02)
    assert SCENARIOS["mismatch"].parameter_ranges == ParameterRanges()
    wind = DrydenGustWind(**SCENARIOS["wind"].wind)
    assert (wind.mean_speed, wind.intensity) == (5.0, 0.2)
    assert SCENARIOS["noisy"].sensor_delay == 5 and SCENARIOS["noisy"].sensor_noise is not None
    assert SCENARIOS["s-curve"].reference == "s-curve"
    stress = SCENARIOS["stress"]
    assert stress.initial_state is None and stress.reference == "s-curve"
    assert stress.parameter_ranges is not None and stress.wind is not None
    assert stress.sensor_noise is not None and stress.sensor_delay > 0
    assert stress.rate_limit == 2000.0


def test_random_initial_state_is_reproducible_from_a_seed_and_within_the_spread():
    s = SCENARIOS["random-ic"]
    a = [s.draw_initial_state(np.random.default_rng(3)) for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])
    b = s.draw_initial_state(np.random.default_rng(4))
    assert not np.array_equal(a[0], b)
    center = np.array([s.initial_center, 0, 0, 0, 0, 0])
    assert np.all(np.abs(b - center) <= np.array(s.initial_spread))


# Lookup ----------------------------------------------------------------------------------
def test_get_scenario_by_name_none_and_instance():
    assert get_scenario("wind") is SCENARIOS["wind"]
    assert get_scenario(None) is SCENARIOS["default"]
    custom = Scenario("mine", "a custom one", target=2.0)
    assert get_scenario(custom) is custom


@pytest.mark.parametrize("bad", ["windy", "", "Stress", 3, ["wind"]])
def test_get_scenario_error_names_every_allowed_name(bad):
    with pytest.raises(ValueError, match="unknown scenario") as err:
        get_scenario(bad)
    for name in SCENARIOS:
        assert repr(name) in str(err.value)


# Parameter ranges ----------------------------------------------------------------------
def test_default_ranges_are_the_documented_spans():
    f = ParameterRanges().factors
    assert f["m_h"] == f["m_p"] == (0.7, 1.3)
    for name in ("L1", "L2", "alpha1", "alpha2", "alpha3"):
        assert f[name] == (0.5, 1.5)


def test_sample_is_reproducible_within_ranges_and_leaves_other_fields_nominal():
    ranges = ParameterRanges()
    draws = [ranges.sample(TABLE2, np.random.default_rng(s)) for s in range(300)]
    again = ranges.sample(TABLE2, np.random.default_rng(0))
    assert again == draws[0]
    assert draws[0] != draws[1]
    for name in TABLE2.as_dict():
        values = np.array([getattr(p, name) for p in draws])
        nominal = getattr(TABLE2, name)
        if name not in ranges.factors:
            np.testing.assert_array_equal(values, nominal)
            continue
        lo, hi = ranges.factors[name]
        assert np.all(values >= lo * nominal) and np.all(values <= hi * nominal)
        # 300 uniform draws fill the range: within 3 % of both ends.
        span = (hi - lo) * nominal
        assert values.min() - lo * nominal < 0.03 * span
        assert hi * nominal - values.max() < 0.03 * span


def test_sample_does_not_depend_on_the_order_fields_are_listed():
    forward = ParameterRanges({"m_p": (0.5, 2.0), "L2": (0.8, 1.2)})
    backward = ParameterRanges({"L2": (0.8, 1.2), "m_p": (0.5, 2.0)})
    a = forward.sample(TABLE2, np.random.default_rng(9))
    b = backward.sample(TABLE2, np.random.default_rng(9))
    assert a == b


def test_ranges_are_normalised_to_floats_and_copied():
    given = {"m_p": ["0.5", 2]}
    ranges = ParameterRanges(given)
    given["m_p"] = (5.0, 6.0)  # the caller's dict changes later
    assert ranges.factors == {"m_p": (0.5, 2.0)}
    p = ranges.sample(TABLE2, np.random.default_rng(0))
    assert 0.5 * TABLE2.m_p <= p.m_p <= 2.0 * TABLE2.m_p


def test_degenerate_range_gives_an_exact_factor():
    p = ParameterRanges({"m_p": (2.0, 2.0)}).sample(TABLE2, np.random.default_rng(0))
    assert p.m_p == pytest.approx(2 * TABLE2.m_p, rel=1e-15)


@pytest.mark.parametrize(
    ("factors", "match"),
    [
        ({"mass": (0.5, 1.5)}, "'mass'"),
        ({"m_p": (1.5, 0.5)}, r"ParameterRanges\['m_p'\]"),
        ({"m_p": (0.0, 1.0)}, r"ParameterRanges\['m_p'\]"),
        ({"L1": (-1.0, 1.0)}, r"ParameterRanges\['L1'\]"),
        ({"L1": (0.5, math.inf)}, r"ParameterRanges\['L1'\]"),
        ({"L1": (0.5, math.nan)}, r"ParameterRanges\['L1'\]"),
        ({"L1": (0.5, 1.0, 2.0)}, r"ParameterRanges\['L1'\]"),
        ({"L1": 1.2}, r"ParameterRanges\['L1'\]"),
        ({"L1": ("a", "b")}, r"ParameterRanges\['L1'\]"),
        ([("L1", (0.5, 1.0))], "ParameterRanges.factors"),
    ],
)
def test_parameter_ranges_errors_name_the_field(factors, match):
    with pytest.raises(ValueError, match=match):
        ParameterRanges(factors)


# Scenario validation ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"initial_state": (0.0,) * 5}, "initial_state"),
        ({"initial_state": (0.0,) * 5 + (math.nan,)}, "initial_state"),
        ({"initial_center": math.inf}, "initial_center"),
        ({"initial_spread": (0.1,) * 5 + (-0.1,)}, "initial_spread"),
        ({"target": "far"}, "target"),
        ({"reference": "jerk"}, "reference"),
        ({"move_duration": 0.0}, "move_duration"),
        ({"parameter_ranges": {"m_p": (0.5, 1.5)}}, "parameter_ranges"),
        ({"wind": {"gust": 3.0}}, "wind"),
        ({"wind": {"intensity": -0.2}}, "wind"),
        ({"wind": 5.0}, "wind"),
        ({"sensor_noise": (1e-3,) * 4}, "sensor_noise"),
        ({"sensor_noise": (1e-3,) * 5 + (-1.0,)}, "sensor_noise"),
        ({"sensor_delay": -1}, "sensor_delay"),
        ({"sensor_delay": 2.5}, "sensor_delay"),
        ({"rate_limit": 0.0}, "rate_limit"),
        ({"rate_limit": math.nan}, "rate_limit"),
    ],
)
def test_scenario_rejects_bad_fields_naming_them(kwargs, field):
    with pytest.raises(ValueError, match=rf"Scenario\('bad'\)\.{field}"):
        Scenario("bad", "a bad one", **kwargs)


def test_scenario_rejects_empty_name_and_normalises_sequences():
    with pytest.raises(ValueError, match=r"Scenario\.name"):
        Scenario("", "nameless")
    s = Scenario("lists", "lists in", initial_state=[0, 0, 0.1, 0, 0, 0], sensor_noise=[0.0] * 6)
    assert s.initial_state == (0.0, 0.0, 0.1, 0.0, 0.0, 0.0)
    assert isinstance(s.sensor_noise, tuple)


# Env integration -------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_makes_an_env_that_steps(name):
    import gymnasium as gym

    env = gym.make("DPCrane-v0", scenario=name)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(
            rng.uniform(-1, 1, 1).astype(np.float32)
        )
        assert env.observation_space.contains(obs) and math.isfinite(reward)
        assert np.isfinite(info["state"]).all()
        if terminated or truncated:
            env.reset()
    env.close()
