"""Control-authority probes: how much can an agent's action change the outcome at all?

A residual agent adds a force that the integral sliding-mode controller underneath
treats as a matched disturbance and rejects; a tuning agent changes only the
reaching-law gains. Before asking whether an agent beats NSSTC, the report measures
how far the extreme *open-loop* actions move the metrics: constant residuals of
``+1``/``-1`` and the corners of the tuning ranges, against the zero action (which
is NSSTC alone), on the same seed and start, on the 1 kHz grid.
"""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np

from crane_gym.metrics import episode_metrics

from .rollout import SubstepRecorder, run_episode

__all__ = ["PROBE_METRICS", "ConstantPolicy", "authority_probes"]

PROBE_METRICS = ("mae_position", "mae_payload", "mae_hook", "peak_force")


class ConstantPolicy:
    """The same action every step."""

    def __init__(self, action):
        self.action = np.asarray(action, dtype=np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.action.copy(), state


def _probe_actions(env) -> list[tuple[str, np.ndarray]]:
    k = env.action_space.shape[0]
    names = getattr(getattr(env.unwrapped, "tuning", None), "names", None)
    if k == 1:
        return [("+1 (largest push)", np.ones(1)), ("-1 (largest pull)", -np.ones(1))]
    corners = itertools.product((-1.0, 1.0), repeat=k)
    label = names or [f"a{j}" for j in range(k)]
    return [
        (", ".join(f"{n} {'high' if c > 0 else 'low'}" for n, c in zip(label, corner)), corner)
        for corner in map(np.array, corners)
    ]


def authority_probes(env_id: str, env_kwargs: dict, scenario, seed: int) -> list[dict]:
    """Metric changes of constant extreme actions relative to the zero action."""
    env = gym.make(env_id, **{**env_kwargs, "scenario": scenario.name})
    recorder = SubstepRecorder(env)
    options = None
    zero = ConstantPolicy(np.zeros(env.action_space.shape))
    base = episode_metrics(run_episode(env, zero, recorder, seed, options)[0])
    rows = []
    for label, action in _probe_actions(env):
        traj = run_episode(env, ConstantPolicy(action), recorder, seed, options)[0]
        m = episode_metrics(traj)
        rows.append(
            {
                "env_id": env_id,
                "action": label,
                **{f"zero_{k}": base[k] for k in PROBE_METRICS},
                **{f"delta_{k}": m[k] - base[k] for k in PROBE_METRICS},
            }
        )
    env.close()
    return rows
