"""Scenarios inside the envs: ``gym.make(id, scenario=...)`` and its semantics.

Draw order and common random numbers, model mismatch, the moving reference, wind,
sensors, the actuator rate limit, errors and the checkers. The scalar == vector pin
under every scenario is in ``tests/test_vector.py``.
"""

import itertools
import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding
from gymnasium.utils.env_checker import check_env as gym_check_env
from helpers import BlowsUpInstanceZero
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import crane_gym
from crane_gym import TABLE2, physics
from crane_gym.actuator import Actuator
from crane_gym.disturbances import DrydenGustWind
from crane_gym.envs.dp_crane import DPCraneEnv
from crane_gym.episodes import episode_streams
from crane_gym.reference import QuinticReference
from crane_gym.scenarios import SCENARIOS, ParameterRanges, Scenario
from crane_gym.vector import DPCraneVectorEnv

IDS = list(crane_gym.ENV_IDS)
NAMES = sorted(SCENARIOS)
INFO_KEYS = ("state", "measured_state", "reference", "plant", "disturbance", "time", "force")


def run(env, actions, seed=0, options=None):
    """Reset with ``seed`` and step through ``actions``; returns the infos (reset first)."""
    _, info = env.reset(seed=seed, options=options)
    infos = [info]
    for a in actions:
        *_, terminated, truncated, info = env.step(np.array([a], np.float32))
        infos.append(info)
        assert not (terminated or truncated)
    return infos


def column(infos, *path):
    out = []
    for info in infos:
        value = info
        for key in path:
            value = value[key]
        out.append(value)
    return np.array(out)


ACTIONS = 0.3 * np.sin(np.arange(30) * 0.4)


# Every id, every scenario ------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", IDS)
def test_every_id_makes_and_steps_under_every_scenario_scalar_and_vector(env_id):
    for name in NAMES:
        env = gym.make(env_id, scenario=name)
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs), name
        assert all(key in info for key in INFO_KEYS) and info["plant"]["L2"] > 0
        for _ in range(3):
            obs, reward, *_, info = env.step(env.action_space.sample())
            assert env.observation_space.contains(obs) and math.isfinite(reward), name
        venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point",
                            scenario=name)  # fmt: skip
        assert isinstance(venv.unwrapped, DPCraneVectorEnv)
        obs, _ = venv.reset(seed=0)
        for _ in range(3):
            obs, rewards, *_ = venv.step(venv.action_space.sample())
            assert venv.observation_space.contains(obs) and np.isfinite(rewards).all(), name


CHECKED = ("mismatch", "noisy", "stress")


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_and_sb3_checkers_pass_under_representative_scenarios(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in CHECKED:
            gym_check_env(gym.make(env_id, scenario=name).unwrapped, skip_render_check=True)
            sb3_check_env(gym.make(env_id, scenario=name).unwrapped, warn=True)


# Draw order and common random numbers ------------------------------------------------------------
def test_default_scenario_draws_the_historic_initial_state():
    """Bit-identical default: the initial state is ``np_random.uniform(-h, h)``."""
    rng, _ = seeding.np_random(42)
    expected = rng.uniform(
        -np.array([0.05, 0.05, 0.02, 0.02, 0.02, 0.02]), [0.05, 0.05] + [0.02] * 4
    )
    _, info = DPCraneEnv(scenario="default").reset(seed=42)
    np.testing.assert_array_equal(info["state"], expected)
    a, b = DPCraneEnv(), DPCraneEnv(scenario=SCENARIOS["default"])
    for ia, ib in zip(run(a, ACTIONS), run(b, ACTIONS)):
        np.testing.assert_array_equal(ia["state"], ib["state"])


def held_air_speeds(env) -> list:
    """The air speeds ``env`` holds over its substeps, recorded as it asks its wind."""
    speeds, speed = [], env.wind.speed

    def recording(t):
        w = speed(t)
        speeds.append(float(w[0]))
        return w

    env.wind.speed = recording
    return speeds


def test_same_seed_shares_every_draw_across_scenarios_and_policies():
    """Common random numbers: components draw from their own child streams, so the
    initial state, unmatched disturbance, plant and gusts of a seed do not depend on
    which other components a scenario has, nor on the actions (the drag does: it
    follows the payload's speed)."""
    envs = {name: DPCraneEnv(scenario=name) for name in NAMES}
    other_env = DPCraneEnv(scenario="stress")
    gusts = {name: held_air_speeds(envs[name]) for name in ("wind", "stress")}
    other_gusts = held_air_speeds(other_env)
    runs = {name: run(env, ACTIONS, seed=7) for name, env in envs.items()}
    other_policy = run(other_env, -ACTIONS, seed=7)
    same_start = ("default", "mismatch", "wind", "noisy", "s-curve")
    for name in same_start:
        np.testing.assert_array_equal(runs[name][0]["state"], runs["default"][0]["state"])
    unmatched = column(runs["default"], "disturbance", "unmatched")
    for name in ("mismatch", "wind", "noisy", "s-curve"):
        np.testing.assert_array_equal(column(runs[name], "disturbance", "unmatched"), unmatched)
    assert runs["mismatch"][0]["plant"] == runs["stress"][0]["plant"] == other_policy[0]["plant"]
    assert len(gusts["wind"]) == 10 * len(ACTIONS)  # one held speed per substep
    assert gusts["stress"] == gusts["wind"] and other_gusts == gusts["wind"]
    np.testing.assert_array_equal(
        column(other_policy, "disturbance", "unmatched"),
        column(runs["stress"], "disturbance", "unmatched"),
    )


def test_episode_streams_are_spawned_without_drawing_from_the_generator():
    rng, _ = seeding.np_random(3)
    before = rng.bit_generator.state
    children = episode_streams(rng)
    assert rng.bit_generator.state == before and len(children) == 4
    again = episode_streams(seeding.np_random(3)[0])
    assert [c.random() for c in children] == [c.random() for c in again]


def test_pickle_mid_episode_continues_identically_under_stress():
    env = gym.make("DPCrane-v0", scenario="stress")
    run(env, ACTIONS[:10], seed=4)
    clone = pickle.loads(pickle.dumps(env))
    for a in ACTIONS[10:]:
        want, got = env.step(np.array([a], np.float32)), clone.step(np.array([a], np.float32))
        np.testing.assert_array_equal(want[0], got[0])
        np.testing.assert_array_equal(want[4]["measured_state"], got[4]["measured_state"])


# Mismatch ----------------------------------------------------------------------------------------
def test_mismatch_integrates_the_drawn_plant_while_the_model_stays_nominal():
    env = DPCraneEnv(scenario="mismatch")
    infos = run(env, ACTIONS, seed=11)
    plant = env.params
    assert infos[-1]["plant"] == plant.as_dict() and plant != TABLE2
    assert env.nominal_params == TABLE2
    for name, (lo, hi) in ParameterRanges().factors.items():
        assert lo * getattr(TABLE2, name) <= getattr(plant, name) <= hi * getattr(TABLE2, name)
    # The same seed on a fixed plant equal to the draw: the very same episode.
    fixed = run(DPCraneEnv(params=plant, nominal_params=TABLE2), ACTIONS, seed=11)
    np.testing.assert_array_equal(column(infos, "state"), column(fixed, "state"))
    env.reset()
    assert env.params != plant  # a new plant every episode
    residual = gym.make("DPCraneResidual-v0", scenario="mismatch").unwrapped
    residual.reset(seed=0)
    assert residual.controller.nominal_params == TABLE2 != residual.env.params


# Reference ---------------------------------------------------------------------------------------
def test_s_curve_reference_drives_observation_reward_and_info():
    env = DPCraneEnv(scenario="s-curve")
    obs, info = env.reset(seed=0, options={"target": 2.0})
    x0 = info["state"][0]
    expected = QuinticReference(x0, 2.0, SCENARIOS["s-curve"].move_duration)
    for a in ACTIONS:
        obs, reward, *_, info = env.step(np.array([a], np.float32))
        ref = expected.state(info["time"])
        np.testing.assert_array_equal(info["reference"], ref)
        e = info["state"] - ref
        assert obs[0] == np.float32(e[0]) and obs[1] == np.float32(e[1])
        assert reward == env.reward_fn(e[0], e[2], e[4], info["force"] / env.force_scale)
    assert 0 < info["reference"][1]  # still moving at 0.3 s


def test_controllers_track_the_moving_reference_with_its_feed_forward():
    """In the residual env the controller gets X^d(t) and [x_d', x_d''] at every substep:
    its first-substep force equals a fresh controller's on the same inputs."""
    from baselines import make_controller

    env = gym.make("DPCraneResidual-v0", scenario="s-curve", control_period=0.001)
    _, info = env.reset(seed=0)
    move = SCENARIOS["s-curve"].move_duration
    ref = QuinticReference(info["state"][0], info["target"], move)  # built independently
    ctrl = make_controller("nsstc")
    state = info["measured_state"][None]
    ctrl.reset(state, ref.state(0.0)[None])
    for k in range(200):
        t = k * 0.001
        rate = np.array([[ref.state(t)[1], ref.acceleration(t), 0, 0, 0, 0]])
        want = ctrl.compute(state, ref.state(t)[None], rate)[0]
        *_, info = env.step(np.zeros(1))
        assert info["controller"]["baseline_force"] == want
        state = info["measured_state"][None]
    assert rate[0, 1] != 0.0


# Wind --------------------------------------------------------------------------------------------
def test_wind_is_the_scenario_dryden_gust_on_its_own_stream_and_moves_the_payload():
    """The env holds the gust's air speed of each substep's start; the info is the
    drag of the last one on the payload's horizontal velocity at the end of the step."""
    env = DPCraneEnv(scenario="wind")
    infos = run(env, ACTIONS, seed=5)
    rng, _ = seeding.np_random(5)
    SCENARIOS["wind"].draw_initial_state(rng)
    gust = DrydenGustWind(**SCENARIOS["wind"].wind)
    gust.reset([episode_streams(rng)[1]])
    last_substep = np.array([info["time"] - 0.001 for info in infos[1:]])
    speeds = [gust.speed(t)[0] for t in np.arange(0, last_substep[-1] + 1e-9, 0.001)][9::10]
    expected = [
        physics.relative_drag(math, env.coefs, tuple(info["state"]), w, gust.drag_gain)
        for info, w in zip(infos[1:], speeds)
    ]
    np.testing.assert_array_equal(column(infos, "disturbance", "wind")[1:], expected)
    assert 5.0 < np.mean(expected) < 15.0  # about the documented 9.6 N mean at rest
    calm = run(DPCraneEnv(), ACTIONS, seed=5)
    assert not np.array_equal(column(infos, "state"), column(calm, "state"))
    # A user's own wind object (same kwargs) reproduces the scenario exactly.
    own = run(DPCraneEnv(wind=DrydenGustWind()), ACTIONS, seed=5)
    np.testing.assert_array_equal(column(own, "state"), column(infos, "state"))


# Sensors -----------------------------------------------------------------------------------------
class _Offset:
    """A biased position sensor: reads 0.1 m too far."""

    def reset(self, rngs, state, indices=None):
        pass

    def measure(self, state):
        return state + np.array([0.1, 0, 0, 0, 0, 0])


def test_noise_reaches_the_observation_but_not_reward_or_termination():
    noisy = Scenario("noise-only", "noise", sensor_noise=(1e-2,) * 6)
    env = DPCraneEnv(scenario=noisy)
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(info["measured_state"], info["state"])  # starts exact
    for a in ACTIONS:
        obs, reward, *_, info = env.step(np.array([a], np.float32))
        measured, state, ref = info["measured_state"], info["state"], info["reference"]
        assert not np.array_equal(measured, state)
        assert obs[2] == np.float32(measured[2])  # the observation reads the sensor
        e = state - ref
        assert reward == env.reward_fn(e[0], e[2], e[4], info["force"] / env.force_scale)
    clean = run(DPCraneEnv(), ACTIONS, seed=0)
    np.testing.assert_array_equal(info["state"], clean[-1]["state"])  # plant untouched


def test_delay_is_counted_in_substeps():
    delayed = Scenario("delay-5", "5 ms delay", sensor_delay=5)
    infos = run(DPCraneEnv(scenario=delayed, control_period=0.005), ACTIONS, seed=1)
    for previous, now in itertools.pairwise(infos):
        np.testing.assert_array_equal(now["measured_state"], previous["state"])


def test_controllers_in_the_loop_get_the_measured_state():
    """The sensor starts at the true state (reset reading); from the first substep on
    the controller computes on what the sensor reads."""
    from baselines import make_controller

    biased = gym.make("DPCraneResidual-v0", sensor=_Offset(), control_period=0.001)
    honest = gym.make("DPCraneResidual-v0", control_period=0.001)
    _, info = biased.reset(seed=0)
    honest.reset(seed=0)
    ref = np.array([[1.0, 0, 0, 0, 0, 0]])
    ctrl = make_controller("nsstc")
    ctrl.reset(info["state"][None], ref)
    first = ctrl.compute(info["state"][None], ref)[0]
    *_, info = biased.step(np.zeros(1))
    *_, clean = honest.step(np.zeros(1))
    assert info["controller"]["baseline_force"] == first == clean["controller"]["baseline_force"]
    np.testing.assert_array_equal(info["measured_state"], info["state"] + [0.1, 0, 0, 0, 0, 0])
    second = ctrl.compute(info["measured_state"][None], ref)[0]
    *_, info = biased.step(np.zeros(1))
    *_, clean = honest.step(np.zeros(1))
    assert info["controller"]["baseline_force"] == second != clean["controller"]["baseline_force"]


# Actuator rate limit -----------------------------------------------------------------------------
def test_rate_limit_slews_the_held_input_per_substep():
    env = DPCraneEnv(scenario=Scenario("slew", "1 kN/s", rate_limit=1000.0))
    env.reset(seed=0)
    inputs = [env.step(np.ones(1, np.float32))[4]["input"] for _ in range(30)]
    np.testing.assert_allclose(inputs[:24], 10.0 * np.arange(1, 25), rtol=1e-12)
    assert inputs[25:] == [250.0] * 5  # then saturated
    *_, info = env.step(-np.ones(1, np.float32))
    assert info["input"] == pytest.approx(240.0)
    assert DPCraneEnv(rate_limit=50.0).actuator.rate_limit == 50.0  # the kwarg overrides
    assert DPCraneEnv(scenario="stress").actuator.rate_limit == 2000.0


# Errors ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", IDS)
def test_unknown_scenario_lists_the_names(env_id):
    for make in (
        lambda: gym.make(env_id, scenario="windy"),
        lambda: gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point", scenario=3),
    ):
        with pytest.raises(ValueError, match="unknown scenario") as err:
            make()
        assert all(repr(name) in str(err.value) for name in NAMES)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"scenario": Scenario("far", "off the rail", target=9.0)}, "target"),
        ({"scenario": "paper-nonzero", "rail_limits": (-1.0, 1.0)}, "initial_state"),
        ({"scenario": "default", "rail_limits": (0.5, 4.0)}, "initial_center"),
        ({"scenario": Scenario("tip", "x", initial_spread=(0, 0, 2.0, 0, 0, 0))}, "initial_spread"),
        ({"wind": 5.0}, "wind"),
        ({"sensor": object()}, "sensor"),
        ({"rate_limit": 0.0}, "rate_limit"),
        ({"nominal_params": "TABLE2"}, "nominal_params"),
    ],
)
def test_invalid_combinations_raise_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DPCraneEnv(**kwargs)
    with pytest.raises(ValueError, match=match):
        DPCraneVectorEnv(2, **kwargs)


def test_actuator_rate_limit_is_validated():
    for bad in (0.0, -1.0, math.nan, "fast"):
        with pytest.raises(ValueError, match=r"Actuator\.rate_limit"):
            Actuator("force", rate_limit=bad)


# Vector robustness under scenarios ---------------------------------------------------------------
def test_nan_action_corrupts_no_instance_under_stress():
    env, twin = DPCraneVectorEnv(3, scenario="stress"), DPCraneVectorEnv(3, scenario="stress")
    env.reset(seed=4)
    twin.reset(seed=4)
    with pytest.raises(ValueError, match=r"instance\(s\) \[1\]"):
        env.step(np.array([[0.2], [np.nan], [0.3]], np.float32))
    good = np.array([[0.2], [0.1], [0.3]], np.float32)
    for _ in range(5):
        a, b = env.step(good), twin.step(good)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[4]["measured_state"], b[4]["measured_state"])


@pytest.mark.parametrize("name", ["stress", "noisy"])
def test_a_diverging_instance_terminates_alone_under_a_scenario(name):
    env = DPCraneVectorEnv(4, scenario=name, matched_disturbance=BlowsUpInstanceZero())
    twin = DPCraneVectorEnv(4, scenario=name)
    env.reset(seed=2)
    twin.reset(seed=2)
    actions = np.full((4, 1), 0.1, np.float32)
    for _ in range(3):
        obs, _, terminated, _, info = env.step(actions)
        want = twin.step(actions)
        assert np.isfinite(obs).all() and np.isfinite(info["measured_state"]).all()
        np.testing.assert_array_equal(obs[1:], want[0][1:])
    assert terminated.tolist() == [True, False, False, False]
    assert info["termination_reason"][0] == "non_finite_state"

