"""The SB3 VecEnv adapter, pinned step for step to DummyVecEnv over scalar envs."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from helpers import TERMINATING
from stable_baselines3 import PPO
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

from crane_gym.sb3 import SB3VecEnv, make_sb3_vec_env

TOL = 1e-12
N = 3
#: The shared terminating config with shorter episodes.
SHORT_TERMINATING = {**TERMINATING, "episode_duration": 0.3}
def assert_same(want, got, path="value"):
    """Equal nested infos: same keys and types, floats within ``TOL``."""
    if isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), path
        for i, (w, g) in enumerate(zip(want, got)):
            assert_same(w, g, f"{path}[{i}]")
    elif isinstance(want, dict):
        assert isinstance(got, dict) and want.keys() == got.keys(), (path, want, got)
        for key in want:
            assert_same(want[key], got[key], f"{path}[{key!r}]")
    elif isinstance(want, np.ndarray):
        assert isinstance(got, np.ndarray) and got.dtype == want.dtype, path
        np.testing.assert_allclose(got, want, rtol=0, atol=TOL, err_msg=path)
    elif isinstance(want, (bool, str)):
        assert type(got) is type(want) and got == want, (path, want, got)
    else:
        assert isinstance(got, float) and abs(got - want) <= TOL, (path, want, got)


def pair(env_id="DPCrane-v0", n=N, autoreset_mode=AutoresetMode.NEXT_STEP, **kwargs):
    dummy = DummyVecEnv([lambda: gym.make(env_id, **kwargs) for _ in range(n)])
    venv = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=autoreset_mode,
        **kwargs,
    )
    return dummy, SB3VecEnv(venv)


def step_both(dummy, adapter, steps, seed=0):
    rng = np.random.default_rng(seed)
    dones = 0
    for step in range(steps):
        actions = np.sign(rng.uniform(-1, 1, (dummy.num_envs, 1))).astype(np.float32)
        want, got = dummy.step(actions), adapter.step(actions)
        for name, w, g in zip(("obs", "rewards", "dones"), want[:3], got[:3]):
            assert g.dtype == w.dtype and g.shape == w.shape, (step, name)
            np.testing.assert_allclose(g, w, rtol=0, atol=TOL, err_msg=f"step {step} {name}")
        assert_same(want[3], got[3], f"step {step} infos")
        assert_same(dummy.reset_infos, adapter.reset_infos, f"step {step} reset_infos")
        dones += int(want[2].sum())
    return dones


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_adapter_equals_dummy_vec_env_step_for_step(mode):
    dummy, adapter = pair(autoreset_mode=mode, **SHORT_TERMINATING)
    assert dummy.seed(21) == adapter.seed(21) == [21, 22, 23]
    np.testing.assert_allclose(adapter.reset(), dummy.reset(), rtol=0, atol=TOL)
    assert_same(dummy.reset_infos, adapter.reset_infos, "reset_infos")
    dones = step_both(dummy, adapter, 300)
    assert dones >= 10  # terminal_observation and TimeLimit.truncated were both exercised


def test_reset_options_and_reseeding_match_dummy_vec_env():
    dummy, adapter = pair()
    options = [{"initial_state": [0.5, 0, 0.1, 0, 0, 0]}, {}, {"target": 2.0}]
    for env in (dummy, adapter):
        env.seed(5)
        env.set_options(options)
    np.testing.assert_allclose(adapter.reset(), dummy.reset(), rtol=0, atol=TOL)
    assert_same(dummy.reset_infos, adapter.reset_infos)
    step_both(dummy, adapter, 5)
    # Seeds and options apply to one reset only.
    np.testing.assert_allclose(adapter.reset(), dummy.reset(), rtol=0, atol=TOL)
    assert adapter.get_attr("target") == dummy.get_attr("target") == [1.0, 1.0, 1.0]


def test_vec_normalize_over_both_agrees():
    dummy, adapter = pair(**SHORT_TERMINATING)
    norms = [VecNormalize(env, gamma=0.99) for env in (dummy, adapter)]
    for env in norms:
        env.seed(8)
    np.testing.assert_allclose(norms[1].reset(), norms[0].reset(), rtol=0, atol=1e-9)
    rng = np.random.default_rng(1)
    for _ in range(100):
        actions = rng.uniform(-1, 1, (N, 1)).astype(np.float32)
        want, got = norms[0].step(actions), norms[1].step(actions)
        np.testing.assert_allclose(got[0], want[0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(got[1], want[1], rtol=0, atol=1e-6)
        for w, g in zip(want[3], got[3]):
            if "terminal_observation" in w:
                np.testing.assert_allclose(
                    g["terminal_observation"], w["terminal_observation"], atol=1e-9
                )
    np.testing.assert_allclose(norms[1].obs_rms.mean, norms[0].obs_rms.mean, atol=1e-9)


def test_attribute_access_matches_dummy_vec_env():
    dummy, adapter = pair()
    for env in (dummy, adapter):
        env.seed(0)
        env.reset()
    for name in ("state", "time", "target", "dt"):
        assert_same(dummy.get_attr(name), adapter.get_attr(name), name)
        assert_same(dummy.get_attr(name, [0, 2]), adapter.get_attr(name, [0, 2]), name)
    assert adapter.get_attr("n_substeps") == dummy.get_attr("n_substeps") == [10] * N
    assert adapter.render_mode is dummy.render_mode is None
    assert adapter.env_is_wrapped(Monitor) == dummy.env_is_wrapped(Monitor) == [False] * N
    assert adapter.has_attr("dt") and not adapter.has_attr("no_such_attribute")
    assert adapter.env_method("reference_state", indices=[1])[0][0] == 1.0
    adapter.set_attr("episode_duration", 10.0)
    with pytest.raises(ValueError, match="for all envs"):
        adapter.set_attr("episode_duration", 5.0, indices=[0])


def test_make_sb3_vec_env_trains_ppo_with_vec_monitor():
    env = make_sb3_vec_env("DPCrane-v0", n_envs=4, seed=0, env_kwargs={"episode_duration": 0.2})
    assert isinstance(env, VecMonitor)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=128)
    assert len(model.ep_info_buffer) >= 4  # episodes of 20 steps were recorded
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (4, 1)


def test_adapter_rejects_non_vector_envs():
    with pytest.raises(ValueError, match=r"gymnasium\.vector\.VectorEnv"):
        SB3VecEnv(gym.make("DPCrane-v0"))
