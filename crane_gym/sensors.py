"""Sensor models: what a controller or agent measures instead of the true state.

Batched over ``N`` instances, each with its own generator (``env.np_random`` in the
scalar env). A sensor model maps true ``(N, 6)`` states to measured ones at every
substep, so noise and delay reach the substep-rate controllers too, not only the
agent's observation.

* :class:`GaussianStateNoise` - additive zero-mean Gaussian noise per state channel.
* :class:`StateDelay` - a pure transport delay of a whole number of substeps.
* :class:`SensorChain` - composes models left to right (e.g. delay, then noise).
"""

from __future__ import annotations

import numpy as np

from .params import validate_positive

__all__ = ["PerfectSensor", "GaussianStateNoise", "StateDelay", "SensorChain"]


def _reset_mask(indices, n: int) -> np.ndarray:
    """``(n,)`` bool mask from a bool mask or a list of instance indices (as the
    disturbances accept); ``ValueError`` on anything else."""
    idx = np.asarray(indices)
    if idx.dtype == bool:
        if idx.shape != (n,):
            raise ValueError(f"reset mask must have shape ({n},), got {idx.shape}")
        return idx
    if idx.size and not np.issubdtype(idx.dtype, np.integer):
        raise ValueError(f"reset indices must be a bool mask or integers, got {indices!r}")
    idx = idx.reshape(-1).astype(np.int64)
    if idx.size and (idx.min() < -n or idx.max() >= n):
        raise ValueError(f"reset indices must lie in [0, {n}), got {idx.tolist()}")
    mask = np.zeros(n, dtype=bool)
    mask[idx] = True
    return mask


class PerfectSensor:
    """Measures the true state."""

    def reset(self, rngs, state, indices=None) -> None:
        pass

    def measure(self, state: np.ndarray) -> np.ndarray:
        return state

    def __repr__(self) -> str:
        return "PerfectSensor()"


class GaussianStateNoise:
    """Adds ``N(0, std_i^2)`` to state channel ``i`` at every measurement.

    Default standard deviations: 1 mm, 5 mm/s, 1 mrad, 5 mrad/s, 1 mrad, 5 mrad/s -
    an encoder-and-inclinometer class crane sensor suite.
    """

    DEFAULT_STD = (1e-3, 5e-3, 1e-3, 5e-3, 1e-3, 5e-3)

    def __init__(self, std=DEFAULT_STD):
        std = np.asarray(std, dtype=np.float64).reshape(-1)
        if std.shape != (6,):
            raise ValueError(f"GaussianStateNoise.std must hold 6 values, got shape {std.shape}")
        for i, s in enumerate(std):
            validate_positive("GaussianStateNoise", f"std[{i}]", s, allow_zero=True)
        self.std = std
        self._rngs: list[np.random.Generator] = []

    def reset(self, rngs, state, indices=None) -> None:
        if indices is None or len(self._rngs) != len(rngs):
            self._rngs = list(rngs)
            return
        for i in np.flatnonzero(_reset_mask(indices, len(rngs))):
            self._rngs[i] = rngs[i]

    def measure(self, state: np.ndarray) -> np.ndarray:
        if len(self._rngs) != len(state):
            raise ValueError(
                f"GaussianStateNoise has {len(self._rngs)} generators for {len(state)} "
                "states; call reset(rngs, state) with one generator per instance first"
            )
        noise = np.stack([rng.standard_normal(6) for rng in self._rngs])
        return state + noise * self.std

    def __repr__(self) -> str:
        return f"GaussianStateNoise(std={self.std.tolist()})"


class StateDelay:
    """Returns the state measured ``substeps`` calls ago (the initial state until then)."""

    def __init__(self, substeps: int = 5):
        integral = isinstance(substeps, (int, np.integer)) and not isinstance(substeps, bool)
        if not integral or substeps < 0:
            raise ValueError(f"StateDelay.substeps must be an integer >= 0, got {substeps!r}")
        self.substeps = int(substeps)
        self._buffer = np.zeros((0, 0, 6))
        self._head = 0

    def reset(self, rngs, state, indices=None) -> None:
        state = np.atleast_2d(np.asarray(state, dtype=np.float64))
        if indices is None or self._buffer.shape[1] != state.shape[0]:
            self._buffer = np.repeat(state[None], self.substeps + 1, axis=0)
            self._head = 0
            return
        mask = _reset_mask(indices, state.shape[0])
        self._buffer[:, mask] = state[mask][None]

    def measure(self, state: np.ndarray) -> np.ndarray:
        if self.substeps == 0:
            return state
        self._buffer[self._head] = state
        self._head = (self._head + 1) % (self.substeps + 1)
        return self._buffer[self._head].copy()  # the oldest entry

    def __repr__(self) -> str:
        return f"StateDelay(substeps={self.substeps})"


class SensorChain:
    """Applies sensor models in order: ``SensorChain(StateDelay(5), GaussianStateNoise())``."""

    def __init__(self, *models):
        for i, m in enumerate(models):
            if not (callable(getattr(m, "reset", None)) and callable(getattr(m, "measure", None))):
                raise ValueError(
                    f"SensorChain.models[{i}] must have reset() and measure(), got {m!r}"
                )
        self.models = models

    def reset(self, rngs, state, indices=None) -> None:
        for m in self.models:
            m.reset(rngs, state, indices)

    def measure(self, state: np.ndarray) -> np.ndarray:
        for m in self.models:
            state = m.measure(state)
        return state

    def __repr__(self) -> str:
        return f"SensorChain{self.models!r}"
