"""Episode rollouts recorded at the physics substep rate (1 kHz by default).

Every policy is recorded on the same grid, whatever its control period: the
:class:`SubstepRecorder` hooks ``DPCraneEnv.step_with`` (which every step of the
plain, residual and tuning envs goes through) and stores, for each substep, the
state at its start, the cart force applied over it, the unmatched disturbance and,
when a sliding-mode controller is in the loop, its sliding variable ``xi``. A
baseline on ``control_period=0.001`` and an agent on a 10 ms env therefore give
records with identical time grids, which is what the metrics compare.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from crane_gym.metrics import Trajectory

__all__ = ["SubstepRecorder", "find_controller", "find_crane", "run_episode"]


def find_crane(env):
    """The ``DPCraneEnv`` under Gymnasium wrappers and controller-loop envs."""
    from crane_gym.envs.dp_crane import DPCraneEnv

    node, seen = env, set()
    while id(node) not in seen:
        if isinstance(node, DPCraneEnv):
            return node
        seen.add(id(node))
        inner = getattr(node, "env", None)
        node = inner if inner is not None else getattr(node, "unwrapped", node)
    raise ValueError(f"no DPCraneEnv inside {env!r}: nothing to record")


def find_controller(env):
    """The sliding-mode controller inside a wrapped env (residual/tuning), or None."""
    node = env
    while node is not None:
        ctrl = getattr(node, "controller", None)
        if ctrl is not None and hasattr(ctrl, "xi"):
            return ctrl
        node = getattr(node, "env", None)
    return None


class SubstepRecorder:
    """Records every substep of the ``DPCraneEnv`` under ``env``.

    It shadows the crane's ``step_with`` and ``step`` with instance attributes that
    wrap the per-substep input function: ``step(action)`` becomes
    ``step_with(lambda state, t: u)`` with the held input ``u`` (the same physics,
    bit for bit: ``tests/test_benchmark.py`` checks it). ``xi_source`` is a callable
    returning the current ``xi`` right after a substep's input was computed (``None``
    when no controller is in the loop).
    """

    def __init__(self, env, xi_source: Callable[[], float] | None = None):
        self.base = find_crane(env)
        self.xi_source = xi_source
        original = type(self.base).step_with
        base = self.base

        def recording_step_with(input_fn):
            def recorded(state, t):
                u = input_fn(state, t)
                self._record(state, t, float(u))
                return u

            return original(base, recorded)

        def recording_step(action):
            a = np.asarray(action, dtype=np.float64).reshape(-1)
            if a.size != 1 or not np.isfinite(a).all():
                raise ValueError(f"action must be one finite number, got {action!r}")
            u = float(base.actuator.input_from_action(a)[0])
            return recording_step_with(lambda state, t: u)

        base.step_with = recording_step_with  # instance attributes shadow the methods
        base.step = recording_step
        self.clear()

    def clear(self) -> None:
        self.t, self.states, self.forces, self.unmatched, self.xi = [], [], [], [], []

    def _record(self, state, t, u) -> None:
        base = self.base
        u_sat = base.actuator.saturate(u)
        self.t.append(t)
        self.states.append(np.array(state, dtype=np.float64))
        self.forces.append(float(base.actuator.force_from_input(base.params, u_sat, state[1])))
        self.unmatched.append(np.array(base.unmatched_disturbance.sample(t)[0], dtype=np.float64))
        if self.xi_source is not None:
            self.xi.append(float(self.xi_source()))

    def trajectory(self, target: float, terminated: bool) -> Trajectory:
        xi = np.asarray(self.xi) if self.xi_source is not None and self.xi else None
        return Trajectory(
            np.asarray(self.t),
            np.asarray(self.states),
            np.asarray(self.forces),
            target,
            terminated=terminated,
            xi=xi,
            extras={"unmatched": np.asarray(self.unmatched)},
        )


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
