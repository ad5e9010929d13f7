"""Episode rollouts recorded at the physics substep rate (1 kHz by default).

Every policy is recorded on the same grid, whatever its control period: the
:class:`SubstepRecorder` is a substep listener of the crane (``add_substep_listener``,
called at every substep of the plain, residual and tuning envs) and stores, for each
substep, the true state at its start, the cart force applied over it, the unmatched
disturbance and, when a controller is in the loop, its sliding variable ``xi``. A
baseline on ``control_period=0.001`` and an agent on a 10 ms env therefore give
records with identical time grids, which is what the metrics compare.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from crane_gym.recording import EpisodeRecorder

__all__ = ["SubstepRecorder", "find_controller", "find_crane", "run_episode"]


def find_crane(env):
    """The ``DPCraneEnv`` under Gymnasium wrappers (the crane of a controller-loop env)."""
    from crane_gym.envs import ControllerLoopEnv, DPCraneEnv

    crane = env.unwrapped
    if isinstance(crane, ControllerLoopEnv):
        crane = crane.env
    if not isinstance(crane, DPCraneEnv):
        raise ValueError(f"no DPCraneEnv inside {env!r}: nothing to record")
    return crane


def find_controller(env):
    """The controller inside a controller-loop env (residual/tuning), or None."""
    return getattr(env.unwrapped, "controller", None)


class SubstepRecorder(EpisodeRecorder):
    """An :class:`~crane_gym.recording.EpisodeRecorder` of the crane under ``env``;
    ``xi_source`` returns the current sliding variable (``None``: no controller)."""

    def __init__(self, env, xi_source: Callable[[], float] | None = None):
        internals = None if xi_source is None else (lambda: {"xi": xi_source()})
        super().__init__(find_crane(env), internals)
        self.base = self.env


def run_episode(env, policy, recorder: SubstepRecorder, seed: int, options: dict | None):
    """One deterministic episode; returns ``(Trajectory, return, info)``.

    ``policy`` has SB3's ``predict``; if it has ``reset()`` it is called first.
    """
    recorder.clear()
    if hasattr(policy, "reset"):
        policy.reset()
    obs, info = env.reset(seed=int(seed), options=options)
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
    return traj, total, info
