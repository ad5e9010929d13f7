"""Bounded inputs: absurd timing is refused, memory does not grow with the horizon,
the horizon is reported consistently, and bad keywords name the right owner."""

from __future__ import annotations

import pickle
import tracemalloc

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import TimeAwareObservation

import crane_gym
from crane_gym.config import MAX_SUBSTEPS_PER_STEP
from crane_gym.vector import DPCraneVectorEnv

IDS = sorted(crane_gym.ENV_IDS)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"control_period": 1e300}, "substeps per step"),
        ({"dt": 1e-9}, "substeps per step"),
        ({"control_period": 20.0}, "must not exceed episode_duration"),
        ({"episode_duration": 1e12, "control_period": 0.001}, "steps; at most"),
        ({"perturbed": "False"}, "perturbed must be True or False"),
        ({"friction": 1}, "friction must be True or False"),
    ],
)
def test_absurd_timing_and_flags_are_refused_before_anything_runs(kwargs, match):
    for make in (lambda: gym.make("DPCrane-v0", **kwargs), lambda: DPCraneVectorEnv(2, **kwargs)):
        with pytest.raises(ValueError, match=match):
            make()


def test_the_largest_allowed_step_is_accepted():
    env = gym.make("DPCrane-v0", dt=1e-4, control_period=1e-4 * MAX_SUBSTEPS_PER_STEP)
    assert env.unwrapped.n_substeps == MAX_SUBSTEPS_PER_STEP


def _allocated(episode_duration: float) -> int:
    tracemalloc.start()
    env = DPCraneVectorEnv(64, episode_duration=episode_duration)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros((64, 1)))
    size = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    del env
    return size


def test_vector_env_memory_does_not_grow_with_the_episode_duration():
    # Lookup tables cover at most the first episodes.TABLE_SUBSTEPS substeps (100 s).
    hour, day = _allocated(3_600.0), _allocated(100_000.0)
    assert day < 1.05 * hour + 100_000, (hour, day)  # was 1.7 GB and 5.2 GB
    assert day < 20e6


@pytest.mark.parametrize("env_id", IDS)
def test_spec_reports_the_horizon_in_steps_so_time_aware_wrappers_work(env_id):
    env = gym.make(env_id, control_period=0.02, episode_duration=3.0)
    assert env.spec.max_episode_steps == 150
    wrapped = TimeAwareObservation(env)
    obs, _ = wrapped.reset(seed=0)
    assert obs.shape[0] == env.observation_space.shape[0] + 1


def test_a_shorter_time_limit_from_make_ends_episodes_earlier():
    env = gym.make("DPCrane-v0", max_episode_steps=7)
    env.reset(seed=0)
    flags = [env.step(np.zeros(1, np.float32))[3] for _ in range(7)]
    assert flags == [False] * 6 + [True]


@pytest.mark.parametrize(
    "env_id, owner", [("DPCrane-v0", "DPCraneEnv"), ("DPCraneResidual-v0", "make_residual_env"),
                      ("DPCraneTuning-v0", "make_tuning_env")]
)
def test_a_misspelt_keyword_names_the_factory_and_lists_the_allowed_ones(env_id, owner):
    with pytest.raises(TypeError, match=rf"{owner} got unexpected keyword.*residual_scal.*") as err:
        gym.make(env_id, residual_scal=0.1)
    assert "episode_duration" in str(err.value)


@pytest.mark.parametrize("env_id", IDS)
def test_every_env_pickles_and_continues_identically(env_id):
    env = gym.make(env_id)
    env.reset(seed=3)
    action = np.zeros(env.action_space.shape, np.float32)
    env.step(action)
    twin = pickle.loads(pickle.dumps(env))
    for _ in range(5):
        a, b = env.step(action), twin.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]


@pytest.mark.parametrize("env_id", IDS)
def test_attribute_access_is_the_same_on_every_vector_backend(env_id):
    from stable_baselines3.common.env_util import make_vec_env

    from crane_gym.sb3 import make_sb3_vec_env

    native = make_sb3_vec_env(env_id, n_envs=2, seed=0)
    dummy = make_vec_env(env_id, n_envs=2, seed=0)
    native.reset()
    dummy.reset()
    for name in ("target", "dt", "control_period", "nominal_params"):
        assert native.get_attr(name) == dummy.get_attr(name), name
