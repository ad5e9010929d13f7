"""Control-authority probes: how much can an agent's action change the outcome at all?

A residual agent adds a force that the integral sliding-mode controller underneath
treats as a matched disturbance and rejects; a tuning agent changes only the
reaching-law gains. Before asking whether an agent beats NSSTC, the report measures
how far the extreme *open-loop* actions move the metrics: constant residuals of
``+1``/``-1``, and for a tuning env the corners of two tunables' ranges (or, with more
tunables, each one at its low and its high end with the others at their defaults),
against the action that is NSSTC alone (the zero residual, the default gains), on the
same seed and start, on the 1 kHz grid.
"""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np

from crane_gym.metrics import episode_metrics

from .rollout import run_vector_episodes

__all__ = ["PROBE_METRICS", "authority_probes"]

PROBE_METRICS = ("mae_position", "mae_payload", "mae_hook", "peak_force")


#: Up to this many tunables the probes are the corners of their ranges.
MAX_CORNER_TUNABLES = 2


def _baseline_action(env) -> np.ndarray:
    """The action that leaves the controller as it is (default gains, zero residual)."""
    default = getattr(env.unwrapped, "default_action", None)
    return np.zeros(env.action_space.shape) if default is None else np.asarray(default, float)


def _probe_actions(env) -> list[tuple[str, np.ndarray]]:
    """``(label, constant action)`` of every probe of the scalar ``env``."""
    k = env.action_space.shape[0]
    names = getattr(getattr(env.unwrapped, "tuning", None), "names", None)
    if k == 1 and names is None:
        return [("+1 (largest push)", np.ones(1)), ("-1 (largest pull)", -np.ones(1))]
    label = names or [f"a{j}" for j in range(k)]
    if k <= MAX_CORNER_TUNABLES:
        return [
            (", ".join(f"{n} {'high' if c > 0 else 'low'}" for n, c in zip(label, corner)), corner)
            for corner in map(np.array, itertools.product((-1.0, 1.0), repeat=k))
        ]
    base = _baseline_action(env)
    return [
        (f"{n} {end}", np.where(np.arange(k) == j, value, base))
        for j, n in enumerate(label)
        for end, value in (("low", -1.0), ("high", 1.0))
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
    baseline = _baseline_action(scalar)
    scalar.close()
    held = np.stack([baseline, *(a for _, a in probes)]).astype(np.float32)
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
