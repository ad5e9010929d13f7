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

from .rollout import run_vector_episodes

__all__ = ["PROBE_METRICS", "authority_probes"]

PROBE_METRICS = ("mae_position", "mae_payload", "mae_hook", "peak_force")


def _probe_actions(env) -> list[tuple[str, np.ndarray]]:
    """``(label, constant action)`` of every probe of the scalar ``env``."""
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


def authority_probes(
    env_id: str, env_kwargs: dict, scenario, seed: int, options: dict | None = None
) -> list[dict]:
    """Metric changes of constant extreme actions relative to the zero action, all on
    seed ``seed`` of ``scenario``: one batch of the native vector env, one instance
    per action."""
    kwargs = {**env_kwargs, "scenario": scenario}
    scalar = gym.make(env_id, **kwargs)
    probes = _probe_actions(scalar)
    scalar.close()
    held = np.stack([np.zeros_like(probes[0][1]), *(a for _, a in probes)]).astype(np.float32)
    env = gym.make_vec(env_id, num_envs=len(held), vectorization_mode="vector_entry_point",
                       **kwargs)  # fmt: skip
    try:
        episodes = run_vector_episodes(env.unwrapped, [seed] * len(held), lambda _: held, options)
    finally:
        env.close()
    base, *others = (episode_metrics(traj) for traj, _, _ in episodes)
    return [
        {
            "env_id": env_id,
            "action": label,
            **{f"zero_{k}": base[k] for k in PROBE_METRICS},
            **{f"delta_{k}": m[k] - base[k] for k in PROBE_METRICS},
        }
        for (label, _), m in zip(probes, others)
    ]
