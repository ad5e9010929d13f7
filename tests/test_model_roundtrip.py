"""A saved SB3 model predicts the same actions after reloading in a fresh process."""

import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO

import crane_gym  # noqa: F401  (registers the ids)

PREDICT = textwrap.dedent(
    """
    import sys
    import numpy as np
    from stable_baselines3 import PPO
    import crane_gym  # noqa: F401  (the env ids, as a user script would)

    model_path, obs_path, out_path = sys.argv[1:4]
    model = PPO.load(model_path, device="cpu")
    actions, _ = model.predict(np.load(obs_path), deterministic=True)
    np.save(out_path, actions)
    """
)


def observations(n=64, seed=0):
    """Realistic observations: a random-action rollout, plus a few from far states."""
    env = gym.make("DPCrane-v0")
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    rows = [obs]
    while len(rows) < n - 8:
        obs, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        rows.append(obs)
        if terminated or truncated:
            rows.append(env.reset()[0])
    space = env.observation_space
    rows.extend(rng.uniform(space.low, space.high, (8, *space.shape)) * 0.1)
    return np.array(rows, dtype=np.float32)


def test_saved_ppo_predicts_the_same_actions_in_a_fresh_process(tmp_path):
    env = gym.make("DPCrane-v0")
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=128,
        batch_size=64,
        n_epochs=2,
        policy_kwargs={"net_arch": [16, 16]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    model_path = tmp_path / "ppo_dpcrane.zip"
    model.save(model_path)

    obs = observations()
    obs_path, out_path = tmp_path / "obs.npy", tmp_path / "actions.npy"
    np.save(obs_path, obs)
    here, _ = model.predict(obs, deterministic=True)
    assert here.shape == (len(obs), 1)
    assert len(np.unique(here)) > len(obs) // 2  # a real function of the observation

    done = subprocess.run(
        [sys.executable, "-c", PREDICT, str(model_path), str(obs_path), str(out_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    there = np.load(out_path)
    np.testing.assert_array_equal(there, here)

    # Reloading in this process agrees too, and deterministic=True is not a sample.
    again, _ = PPO.load(model_path, device="cpu").predict(obs, deterministic=True)
    np.testing.assert_array_equal(again, here)
    sampled, _ = model.predict(obs, deterministic=False)
    assert not np.array_equal(sampled, here)
