"""Soak test (slow): the native vector env under every scenario for a million env steps
with random actions and frequent resets - no exception, no NaN, no memory growth.

Run with ``pytest -m slow tests/test_soak.py``. ``CRANE_SOAK_STEPS`` (env steps per
scenario, default 1,000,000) shortens it for a quick look.
"""

import os

import gymnasium as gym
import numpy as np
import pytest
from tqdm import tqdm

import crane_gym  # noqa: F401  (registers the ids)
from crane_gym.scenarios import SCENARIOS

SOAK_STEPS = int(os.environ.get("CRANE_SOAK_STEPS", 1_000_000))
NUM_ENVS = 64
#: Short episodes (50 steps) so every instance resets ~20,000 times per soak.
EPISODE_DURATION = 0.5
FULL_RESET_EVERY = 500  # vector steps between explicit reset(seed=...) calls
BAD_ACTION_EVERY = 997  # vector steps between NaN actions that must be refused
MAX_RSS_GROWTH = 64 * 2**20  # [bytes] after warm-up

def resident_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def assert_finite_step(obs, rewards, infos):
    assert np.isfinite(obs).all()
    assert np.isfinite(rewards).all()
    assert np.isfinite(infos["state"]).all()


def soak(env_kwargs: dict, total_steps: int, label: str, seed: int = 0) -> dict:
    """Drive a ``DPCrane-v0`` vector env for ``total_steps`` env steps; returns counts."""
    venv = gym.make_vec(
        "DPCrane-v0",
        num_envs=NUM_ENVS,
        vectorization_mode="vector_entry_point",
        episode_duration=EPISODE_DURATION,
        **env_kwargs,
    )
    rng = np.random.default_rng(seed)
    obs, infos = venv.reset(seed=seed)
    assert np.isfinite(obs).all()
    pending_reset = np.zeros(NUM_ENVS, dtype=bool)
    vector_steps = max(total_steps // NUM_ENVS, 1)
    warm_up = max(vector_steps // 10, 1)
    counts = {"episodes": 0, "terminated": 0, "refused": 0}
    baseline = None
    for k in tqdm(range(vector_steps), desc=f"soak {label}", mininterval=5.0, leave=False):
        if k == warm_up:
            baseline = resident_bytes()
        if k % FULL_RESET_EVERY == FULL_RESET_EVERY - 1:
            obs, infos = venv.reset(seed=int(rng.integers(2**31)))
            pending_reset[:] = False
            assert np.isfinite(obs).all()
        if k % BAD_ACTION_EVERY == BAD_ACTION_EVERY - 1:
            if pending_reset.all():  # let the autoresets happen first
                *_, terminated, truncated, _ = venv.step(np.zeros((NUM_ENVS, 1), np.float32))
                pending_reset = terminated | truncated
            bad = rng.uniform(-1, 1, (NUM_ENVS, 1)).astype(np.float32)
            # Instances that finished last step autoreset now and ignore their action
            # (NEXT_STEP semantics), so the NaN goes to one that will really step.
            bad[rng.choice(np.flatnonzero(~pending_reset))] = np.nan
            with pytest.raises(ValueError):
                venv.step(bad)
            counts["refused"] += 1
        # Out-of-bound actions too: they are clipped, as documented.
        actions = rng.uniform(-1.5, 1.5, (NUM_ENVS, 1)).astype(np.float32)
        obs, rewards, terminated, truncated, infos = venv.step(actions)
        pending_reset = terminated | truncated
        assert_finite_step(obs, rewards, infos)
        counts["episodes"] += int(np.sum(terminated | truncated))
        counts["terminated"] += int(np.sum(terminated))
    growth = resident_bytes() - (baseline if baseline is not None else resident_bytes())
    venv.close()
    assert growth < MAX_RSS_GROWTH, f"resident memory grew by {growth / 2**20:.1f} MiB"
    counts["rss_growth_mib"] = growth / 2**20
    return counts


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_vector_env_soak_under_every_scenario(name):
    counts = soak({"scenario": name}, SOAK_STEPS, name)
    # Every instance finished many short episodes, and bad actions were refused.
    assert counts["episodes"] >= SOAK_STEPS // int(round(EPISODE_DURATION / 0.01)) // 2
    assert counts["refused"] == SOAK_STEPS // NUM_ENVS // BAD_ACTION_EVERY
