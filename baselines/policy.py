"""Any baseline controller as an SB3-style policy: ``predict(obs) -> (action, state)``.

It runs on ``DPCraneEnv`` observations (single ``(8,)`` or batched ``(N, 8)``), so
the evaluation code that runs a trained SB3 model runs the baselines unchanged:

    env = gym.make("DPCrane-v0", control_period=0.001)
    policy = ControllerPolicy.from_env(env, "nsstc")
    evaluate_policy(policy, env)  # stable_baselines3.common.evaluation

Why the observation suffices for the paper's step reference: ``obs[:6]`` is the
tracking error ``e = X - X^d``, and ``g(X)``, ``b(X)`` depend only on the angles and
rates, which ``e`` contains; so the controller runs on ``(state=e, reference=0)``.
The classical controllers need only ``e`` too (the ZVD shaper's staircase then runs
from ``e_x(0)`` to 0, the same motion shifted by ``x_d``).
The observation is float32, so the force differs from a float64 in-loop controller
by rounding only. The env step must equal the controller period (one substep per
``predict``), otherwise the controller's integrals would advance at the wrong rate.
"""

from __future__ import annotations

import numpy as np

from crane_gym.actuator import DEFAULT_MAX_FORCE, Actuator
from crane_gym.params import TABLE2, CraneParams

from .base import BatchedController
from .registry import make_controller

__all__ = ["ControllerPolicy"]


class ControllerPolicy:
    """Wraps a :class:`~baselines.base.BatchedController` as a policy.

    Args:
        controller: the controller (its ``dt`` must equal the env's control period).
        actuator: the env's :class:`~crane_gym.actuator.Actuator`; the action is the
            controller's input divided by the actuator limit, clipped to ``[-1, 1]``.
            In voltage mode eq. (9) is inverted with ``nominal_params``.
        nominal_params: model used for that inversion (default Table 2).

    ``predict(..., episode_start=...)`` resets the instances whose episode starts
    (taking ``e(0)`` from their observation); the first call resets all. Call
    :meth:`reset` to force a fresh start. ``state`` is passed through (no RNN state).
    """

    def __init__(
        self,
        controller: BatchedController,
        actuator: Actuator | None = None,
        nominal_params: CraneParams = TABLE2,
    ):
        if not isinstance(controller, BatchedController):
            raise ValueError(f"controller must be a baselines controller, got {controller!r}")
        self.controller = controller
        self.actuator = Actuator("force", DEFAULT_MAX_FORCE) if actuator is None else actuator
        self.nominal_params = nominal_params
        self._started = False

    @classmethod
    def from_env(cls, env, controller="nsstc", **controller_kwargs) -> ControllerPolicy:
        """A policy for ``env`` (a ``DPCraneEnv``, possibly wrapped): the controller is
        built with the env's nominal model and ``dt = env.control_period``, which must
        equal the physics substep ``env.dt``."""
        base = env.unwrapped
        if abs(base.control_period - base.dt) > 1e-12:
            raise ValueError(
                f"ControllerPolicy needs control_period == dt ({base.dt} s) so the "
                f"controller runs once per substep; got control_period={base.control_period}. "
                "Use gym.make(id, control_period=0.001), or the residual/tuning wrappers."
            )
        if isinstance(controller, str):
            controller = make_controller(
                controller, nominal_params=base.nominal_params, dt=base.dt, **controller_kwargs
            )
        return cls(controller, base.actuator, base.nominal_params)

    def reset(self) -> None:
        """Forget all episodes: the next ``predict`` restarts every instance."""
        self._started = False

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """SB3's signature. Returns ``(actions, state)``; actions ``(1,)`` for one
        observation or ``(N, 1)`` for a batch, float32 in ``[-1, 1]``."""
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = np.atleast_2d(obs)
        if obs.ndim != 2 or obs.shape[1] < 6:
            raise ValueError(f"observation must be (8,) or (N, 8), got {np.shape(observation)}")
        error = obs[:, :6]
        zero_ref = np.zeros_like(error)
        n = error.shape[0]
        ctrl = self.controller
        if not self._started or ctrl.num_envs != n:
            ctrl.reset(error, zero_ref)
            self._started = True
        elif episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            if starts.any():
                ctrl.reset(error, zero_ref, mask=starts)
        force = ctrl.compute(error, zero_ref)
        u = self.actuator.input_from_force(self.nominal_params, force, error[:, 1])
        action = np.clip(u / self.actuator.limit, -1.0, 1.0).astype(np.float32)[:, None]
        return (action[0] if single else action), state

    def __repr__(self) -> str:
        return f"ControllerPolicy({self.controller!r})"
