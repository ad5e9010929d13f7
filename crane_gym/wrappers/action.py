"""Composable actuator wrapper: a slew (rate) limit on the agent's action per env step.

Saturation is the env's own (actions outside the ``Box`` are clipped, the physical
input at ``max_force``/``max_voltage``). :class:`ActionRateLimit` adds the slew
limit of a real drive at the agent's rate, in the style of gym-electric-motor's
action processors; it composes with :mod:`crane_gym.wrappers.observation` in any order.
A limit on the physical input at the 1 ms substep rate is a scenario's
``rate_limit`` (see :mod:`crane_gym.scenarios`).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ActionRateLimit"]


class ActionRateLimit(gym.Wrapper, gym.utils.RecordConstructorArgs):
    r"""Limits how far the action may move in one env step.

    The applied action is ``a_k = clip(clip(action, low, high), a_{k-1} - max_delta,
    a_{k-1} + max_delta)``, with ``a_{-1} = initial_action`` at every reset. It is
    reported in ``info["applied_action"]``.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``env`` | - | any env with a ``Box`` action space |
    | ``max_delta`` | - | largest change per step (action units), > 0; float or per component |
    | ``initial_action`` | zeros, clipped to the box | the action assumed before the first step |

    For ``DPCrane-v0`` the action is the force (or voltage) as a fraction of the
    actuator limit, so ``max_delta=0.2`` lets the force move by at most
    ``0.2 x 250 N = 50 N`` per 10 ms step, i.e. a 5 kN/s slew rate.

    A NaN, infinite, non-numeric or wrongly shaped action raises ``ValueError``
    before anything moves (the env and the wrapper's memory are unchanged).
    """

    def __init__(self, env: gym.Env, max_delta, initial_action=None):
        gym.utils.RecordConstructorArgs.__init__(
            self, max_delta=max_delta, initial_action=initial_action
        )
        gym.Wrapper.__init__(self, env)
        space = env.action_space
        if not isinstance(space, spaces.Box):
            raise ValueError(f"ActionRateLimit needs a Box action space, got {space!r}")
        self._low = space.low.astype(np.float64)
        self._high = space.high.astype(np.float64)
        self.max_delta = self._check_max_delta(max_delta, space.shape)
        self.initial_action = self._check_initial(initial_action, space)
        self._previous = self.initial_action.copy()

    @staticmethod
    def _check_max_delta(max_delta, shape) -> np.ndarray:
        try:
            arr = np.asarray(max_delta, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"ActionRateLimit.max_delta must be real numbers, got {max_delta!r}"
            ) from exc
        if arr.ndim and arr.shape != shape:
            raise ValueError(
                f"ActionRateLimit.max_delta must be a float or have the action shape {shape}, "
                f"got shape {arr.shape}"
            )
        if not np.isfinite(arr).all() or (arr <= 0).any():
            raise ValueError(f"ActionRateLimit.max_delta must be finite and > 0, got {max_delta!r}")
        return np.broadcast_to(arr, shape).copy()

    def _check_initial(self, initial_action, space: spaces.Box) -> np.ndarray:
        if initial_action is None:
            return np.clip(np.zeros(space.shape), self._low, self._high)
        try:
            arr = np.asarray(initial_action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"ActionRateLimit.initial_action must be real numbers, got {initial_action!r}"
            ) from exc
        if arr.shape != space.shape or not np.isfinite(arr).all():
            raise ValueError(
                f"ActionRateLimit.initial_action must be finite with shape {space.shape}, "
                f"got {initial_action!r}"
            )
        if (arr < self._low).any() or (arr > self._high).any():
            raise ValueError(
                f"ActionRateLimit.initial_action must lie in [{self._low.tolist()}, "
                f"{self._high.tolist()}], got {arr.tolist()}"
            )
        return arr

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._previous = self.initial_action.copy()
        return obs, info

    def limit(self, action) -> np.ndarray:
        """The action this wrapper would apply next (does not change its memory)."""
        a = np.clip(self._checked(action), self._low, self._high)
        return np.clip(a, self._previous - self.max_delta, self._previous + self.max_delta)

    def step(self, action):
        applied = self.limit(action).astype(self.action_space.dtype)
        obs, reward, terminated, truncated, info = self.env.step(applied)
        self._previous = applied.astype(np.float64)  # only after the env accepted it
        info = dict(info)
        info["applied_action"] = applied.copy()
        return obs, reward, terminated, truncated, info

    def _checked(self, action) -> np.ndarray:
        a = np.asarray(action)
        real = np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)
        if not real:
            raise ValueError(f"action must be real and numeric, got dtype {a.dtype}")
        shape = self.action_space.shape
        if a.size != int(np.prod(shape)):
            raise ValueError(f"action must have shape {shape}, got shape {a.shape}")
        a = a.astype(np.float64).reshape(shape)
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a.tolist()}")
        return a
