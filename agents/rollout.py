"""The benchmark's episodes, recorded at the physics substep rate (1 kHz by default).

Every record is taken by a substep listener of the crane
(:mod:`crane_gym.recording`), called at every substep of the plain and the
controller-loop envs: the true state at the substep's start, the cart force applied
over it, the unmatched disturbance and, when a controller is in the loop, its
sliding variable ``xi``. Policies with different control periods therefore give
records on identical time grids, which is what the metrics compare.

* :func:`run_vector_episodes`: one episode per seed, all in one batch of the native
  vector env (:func:`crane_gym.recording.run_batch`), the benchmark's default path;
* :func:`run_scalar_episodes`: the same episodes one at a time on a scalar env
  (``--scalar``), the reference the vector path is pinned to.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

import numpy as np

from crane_gym.metrics import Trajectory
from crane_gym.recording import (
    TRAJECTORY_INTERNALS,
    EpisodeRecorder,
    controller_signals,
    run_batch,
)

__all__ = ["Episode", "controller_internals", "run_scalar_episodes", "run_vector_episodes"]

#: One recorded episode: its trajectory, return and termination reason (``""``: none).
Episode = tuple[Trajectory, float, str]


def controller_internals(env) -> Callable[[], dict] | None:
    """``() -> {"xi": ...}`` of the controller inside ``env`` (a controller-loop env,
    scalar or vector, possibly wrapped), or ``None`` without a controller."""
    controller = getattr(env.unwrapped, "controller", None)
    if controller is None:
        return None
    return controller_signals(controller)


def run_vector_episodes(
    env,
    seeds: Sequence[int],
    predict: Callable[[np.ndarray], np.ndarray] | None,
    options: dict | None = None,
) -> list[Episode]:
    """Episode ``i`` on instance ``i`` of the native vector ``env`` (``num_envs ==
    len(seeds)``) with seed ``seeds[i]``; ``predict(obs) -> actions`` for the batch
    (``None``: zero actions)."""
    record, returns = run_batch(
        env,
        list(seeds),
        predict,
        options=options,
        internals=controller_internals(env),
        record_internals=TRAJECTORY_INTERNALS,
    )
    return [
        (record.trajectory(i), float(returns[i]), str(record.reason[i]))
        for i in range(record.num_runs)
    ]


def run_scalar_episodes(
    env, policy, seeds: Sequence[int], options: dict | None = None
) -> Iterator[Episode]:
    """The episodes of ``seeds`` one after another on the scalar ``env``; ``policy`` has
    SB3's ``predict`` (deterministic; ``reset()`` is called before each episode if it
    has one)."""
    recorder = EpisodeRecorder(env.unwrapped, controller_internals(env))
    try:
        for seed in seeds:
            yield _scalar_episode(env, policy, recorder, int(seed), options)
    finally:
        recorder.close()


def _scalar_episode(env, policy, recorder: EpisodeRecorder, seed: int, options) -> Episode:
    recorder.clear()
    if hasattr(policy, "reset"):
        policy.reset()
    obs, info = env.reset(seed=seed, options=options)
    state, episode_start, total = None, np.ones(1, dtype=bool), 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        action, state = policy.predict(
            obs, state=state, episode_start=episode_start, deterministic=True
        )
        episode_start = np.zeros(1, dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
    traj = recorder.trajectory(float(info["target"]), bool(terminated))
    return traj, total, str(info.get("termination_reason", ""))
