"""Composable observation wrappers: Gaussian sensor noise and a measurement delay.

In the style of gym-electric-motor's state-noise and dead-time processors: each is a
thin ``gymnasium.Wrapper`` that changes only what the agent *sees*. The plant, its
random stream (``env.np_random``), the reward and ``info["state"]`` (the true state)
are untouched, so wrappers stack in any order and a wrapped run follows exactly the
trajectory of the unwrapped env under the same actions.

They act once per env step on the agent's observation. Sensor models that act at
the 1 ms substep rate (seen by controllers inside the step) are
:mod:`crane_gym.sensors`, selected by a scenario.

* :class:`ObservationNoise` - additive zero-mean Gaussian noise, seeded from reset.
* :class:`ObservationDelay` - the observation from a whole number of steps ago.
"""

from __future__ import annotations

from collections import deque
from copy import deepcopy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ObservationDelay", "ObservationNoise"]

#: Mixed into the reset seed so the noise stream differs from the env's own
#: ``np_random`` stream (same seed, independent draws).
NOISE_STREAM = 0x0B5E_4015E


def _box_space(owner: str, env: gym.Env) -> spaces.Box:
    space = env.observation_space
    if not isinstance(space, spaces.Box):
        raise ValueError(f"{owner} needs a Box observation space, got {space!r}")
    return space


def _layer_depth(env: gym.Env, cls: type) -> int:
    """How many ``cls`` wrappers are already below: stacked noise layers draw
    independent streams from one seed."""
    depth = 0
    while isinstance(env, gym.Wrapper):
        depth += isinstance(env, cls)
        env = env.env
    return depth


class ObservationNoise(gym.Wrapper, gym.utils.RecordConstructorArgs):
    r"""Adds ``N(0, std^2)`` noise to every observation (reset and step).

    ## Arguments

    | argument | meaning |
    |---|---|
    | ``env`` | any env with a ``Box`` observation space |
    | ``std`` | standard deviation ``>= 0``: one float, or one per observation channel |
    | ``clip`` | ``True`` (default): clip the noisy observation into the observation box |

    A zero ``std`` keeps that channel exact.

    For ``DPCrane-v0`` (observation table in its docstring) an encoder-and-inclinometer
    class sensor suite is ``std=(1e-3, 5e-3, 1e-3, 5e-3, 1e-3, 5e-3, 1e-3, 0.0)``: 1 mm,
    5 mm/s, 1 mrad, 5 mrad/s, ..., and an exact last-force channel (the agent knows
    what it commanded).

    ## Randomness

    The noise has its own generator, :attr:`noise_random`, so it never consumes the
    env's ``np_random`` (the plant's trajectory is the unwrapped one).
    ``reset(seed=s)`` re-seeds it from ``s`` (mixed with a fixed stream tag and the
    wrapper's depth among stacked noise wrappers, so it is independent of the env's
    own draws and of other noise layers); ``reset()`` without a seed continues the
    stream, and the first unseeded reset draws fresh OS entropy, as Gymnasium's
    ``np_random`` does. Same seed, same actions: same noisy observations.
    """

    def __init__(self, env: gym.Env, std, clip: bool = True):
        gym.utils.RecordConstructorArgs.__init__(self, std=std, clip=clip)
        gym.Wrapper.__init__(self, env)
        space = _box_space("ObservationNoise", env)
        self.std = self._check_std(std, space.shape)
        self.clip = bool(clip)
        self._depth = _layer_depth(env, ObservationNoise)
        self.noise_random: np.random.Generator | None = None

    @staticmethod
    def _check_std(std, shape) -> np.ndarray:
        try:
            arr = np.asarray(std, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"ObservationNoise.std must be real numbers, got {std!r}") from exc
        if arr.ndim and arr.shape != shape:
            raise ValueError(
                f"ObservationNoise.std must be a float or have the observation shape {shape}, "
                f"got shape {arr.shape}"
            )
        if not np.isfinite(arr).all() or (arr < 0).any():
            raise ValueError(f"ObservationNoise.std must be finite and >= 0, got {std!r}")
        return np.broadcast_to(arr, shape).copy()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None:
            self.noise_random = np.random.default_rng([seed, NOISE_STREAM, self._depth])
        elif self.noise_random is None:
            self.noise_random = np.random.default_rng()
        return self._noisy(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._noisy(obs), reward, terminated, truncated, info

    def _noisy(self, obs) -> np.ndarray:
        space = self.observation_space
        draws = self.noise_random.standard_normal(space.shape)
        noisy = np.asarray(obs, dtype=np.float64) + self.std * draws
        if self.clip:
            noisy = np.clip(noisy, space.low, space.high)
        return noisy.astype(space.dtype)


class ObservationDelay(gym.Wrapper, gym.utils.RecordConstructorArgs):
    r"""Returns the observation from ``steps`` env steps ago (a sensor dead time).

    ## Arguments

    | argument | meaning |
    |---|---|
    | ``env`` | any env |
    | ``steps`` | delay in env steps, an integer ``>= 0`` (0 is the identity) |

    Step ``j`` after a reset returns the observation of step ``j - steps``; until
    then it returns the reset observation (the sensor's first reading is held, as
    :class:`crane_gym.sensors.StateDelay` does; Gymnasium's ``DelayObservation``
    pads with zeros instead). The delay is in env steps: for ``DPCrane-v0`` one step
    is ``control_period`` (10 ms). Reward, termination and ``info`` are not delayed.
    """

    def __init__(self, env: gym.Env, steps: int):
        gym.utils.RecordConstructorArgs.__init__(self, steps=steps)
        gym.Wrapper.__init__(self, env)
        integral = isinstance(steps, (int, np.integer)) and not isinstance(steps, bool)
        if not integral or steps < 0:
            raise ValueError(f"ObservationDelay.steps must be an integer >= 0, got {steps!r}")
        self.steps = int(steps)
        self._buffer: deque = deque(maxlen=self.steps + 1)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._buffer.clear()
        self._buffer.extend(deepcopy(obs) for _ in range(self.steps + 1))
        return deepcopy(self._buffer[0]), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._buffer.append(deepcopy(obs))  # drops the oldest; a copy, in case env reuses it
        return deepcopy(self._buffer[0]), reward, terminated, truncated, info
