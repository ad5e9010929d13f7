"""Matched and unmatched disturbances (paper Assumption 4, eqs. 3-6).

Both kinds are small objects a user can replace: anything with the same methods
works. They are written for a batch of ``N`` cranes; the scalar env uses ``N = 1``.

* A **matched** disturbance is a force [N] in the cart-force channel, a function of
  time only, evaluated at the RK4 stage times: ``force(t) -> float | (N,) array``.
* An **unmatched** disturbance is three accelerations added to ``x''``, ``th''``,
  ``tp''``. It is piecewise constant on its *own* time grid (ERRATA item 3), so a
  finer integrator step does not change the disturbance a run sees. Its random
  draws come from the generator the env passes to :meth:`reset` (``env.np_random``).
"""

from __future__ import annotations

import math

import numpy as np

from .params import validate_positive

__all__ = [
    "NoMatchedDisturbance",
    "NoUnmatchedDisturbance",
    "PaperMatchedDisturbance",
    "UniformUnmatchedDisturbance",
]


class PaperMatchedDisturbance:
    """``d(t) = 2 sin 3t + cos t + 2`` [N], the paper's matched uncertainty."""

    def force(self, t):
        if isinstance(t, float):
            return 2.0 * math.sin(3.0 * t) + math.cos(t) + 2.0
        return 2.0 * np.sin(3.0 * t) + np.cos(t) + 2.0

    def __repr__(self) -> str:
        return "PaperMatchedDisturbance()"


class NoMatchedDisturbance:
    """No matched disturbance."""

    def force(self, t):
        return 0.0 if isinstance(t, float) else np.zeros_like(t)

    def __repr__(self) -> str:
        return "NoMatchedDisturbance()"


class UniformUnmatchedDisturbance:
    """Independent uniform draws in ``[-amplitude, amplitude]`` [m/s^2, rad/s^2],
    held for ``period`` seconds, on each of the three acceleration channels.

    The value at time ``t`` belongs to grid cell ``floor(t / period)``. Cells are
    drawn in order as time advances, so the random stream (and hence the whole
    episode) depends only on the seed and the grid, never on the integrator step.
    """

    def __init__(self, amplitude: float = 0.1, period: float = 0.01):
        validate_positive("UniformUnmatchedDisturbance", "amplitude", amplitude, allow_zero=True)
        validate_positive("UniformUnmatchedDisturbance", "period", period)
        self.amplitude = float(amplitude)
        self.period = float(period)
        self._rngs: list[np.random.Generator] = []
        self._cell = np.zeros(0, dtype=np.int64)
        self._value = np.zeros((0, 3))

    def reset(self, rngs: list[np.random.Generator], indices=None) -> None:
        """Start new episodes for the instances ``indices`` (all when ``None``)."""
        n = len(rngs)
        if indices is None or len(self._rngs) != n:
            self._rngs = list(rngs)
            self._cell = np.full(n, -1, dtype=np.int64)
            self._value = np.zeros((n, 3))
            return
        for i in np.flatnonzero(indices) if np.asarray(indices).dtype == bool else indices:
            self._rngs[i] = rngs[i]
            self._cell[i] = -1

    def _cell_of(self, t: np.ndarray) -> np.ndarray:
        # The tiny offset keeps t = k * period (built from integer substeps) in cell k.
        return np.floor(np.asarray(t) / self.period + 1e-9).astype(np.int64)

    def sample(self, t) -> np.ndarray:
        """The ``(N, 3)`` held accelerations at times ``t`` (shape ``(N,)``)."""
        cell = self._cell_of(t).reshape(-1)
        stale = np.flatnonzero(cell != self._cell)
        for i in stale:
            # Draw every cell passed since the last call, so the stream is step-independent.
            skipped = max(int(cell[i] - self._cell[i]), 1)
            draws = self._rngs[i].uniform(-self.amplitude, self.amplitude, size=(skipped, 3))
            self._value[i] = draws[-1]
            self._cell[i] = cell[i]
        return self._value

    def __repr__(self) -> str:
        return f"UniformUnmatchedDisturbance(amplitude={self.amplitude}, period={self.period})"


class NoUnmatchedDisturbance:
    """No unmatched disturbance."""

    def __init__(self):
        self._n = 0

    def reset(self, rngs, indices=None) -> None:
        self._n = len(rngs)

    def sample(self, t) -> np.ndarray:
        return np.zeros((np.size(t), 3))

    def __repr__(self) -> str:
        return "NoUnmatchedDisturbance()"
