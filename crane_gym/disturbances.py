"""Matched and unmatched disturbances (paper Assumption 4, eqs. 3-6).

Both kinds are small objects a user can replace: anything with the same methods
works. They are written for a batch of ``N`` cranes; the scalar env uses ``N = 1``.

* A **matched** disturbance is a force [N] in the cart-force channel, a function of
  time only, evaluated at the RK4 stage times: ``force(t) -> float | (N,) array``.
* An **unmatched** disturbance is three accelerations added to ``x''``, ``th''``,
  ``tp''``. It is piecewise constant on its *own* time grid (ERRATA item 3), so a
  finer integrator step does not change the disturbance a run sees. Its random
  draws come from the generator the env passes to :meth:`reset` (``env.np_random``).

What a replacement must provide is in :mod:`crane_gym.protocols`; the classes here
declare their :class:`~crane_gym.protocols.Capability` values (time-only, constant
per grid cell), which the envs' fast paths rely on. A subclass that changes the
values must declare its own ``capabilities``.
"""

from __future__ import annotations

import math

import numpy as np

from .params import validate_positive
from .protocols import Capability

_TIME_ONLY = frozenset({Capability.TIME_ONLY})
_CELL_CONSTANT = frozenset({Capability.CELL_CONSTANT})
_CELL_CONSTANT_AIR_SPEED = frozenset({Capability.CELL_CONSTANT, Capability.AIR_SPEED})

__all__ = [
    "DrydenGustWind",
    "NoMatchedDisturbance",
    "NoUnmatchedDisturbance",
    "NoWind",
    "PaperMatchedDisturbance",
    "UniformUnmatchedDisturbance",
]


class PaperMatchedDisturbance:
    """``d(t) = 2 sin 3t + cos t + 2`` [N], the paper's matched uncertainty."""

    capabilities = _TIME_ONLY

    def force(self, t):
        if isinstance(t, float):
            return 2.0 * math.sin(3.0 * t) + math.cos(t) + 2.0
        return 2.0 * np.sin(3.0 * t) + np.cos(t) + 2.0

    def __repr__(self) -> str:
        return "PaperMatchedDisturbance()"


class NoMatchedDisturbance:
    """No matched disturbance."""

    capabilities = _TIME_ONLY

    def force(self, t):
        return 0.0 if isinstance(t, float) else np.zeros_like(t)

    def __repr__(self) -> str:
        return "NoMatchedDisturbance()"


class _GridProcess:
    """Per-instance random process advanced cell by cell on its own time grid."""

    capabilities = _CELL_CONSTANT

    def __init__(self, period: float, width: int):
        self.period = float(period)
        self._width = width
        self._rngs: list[np.random.Generator] = []
        self._cell = np.zeros(0, dtype=np.int64)
        self._value = np.zeros((0, width))

    def reset(self, rngs: list[np.random.Generator], indices=None) -> None:
        n = len(rngs)
        if indices is None or len(self._rngs) != n:
            self._rngs = list(rngs)
            self._cell = np.full(n, -1, dtype=np.int64)
            self._value = np.zeros((n, self._width))
            for i in range(n):
                self._value[i] = self._initial(self._rngs[i])
            return
        idx = np.flatnonzero(indices) if np.asarray(indices).dtype == bool else indices
        for i in idx:
            self._rngs[i] = rngs[i]
            self._cell[i] = -1
            self._value[i] = self._initial(rngs[i])

    def _initial(self, rng) -> np.ndarray:
        return np.zeros(self._width)

    def _advance(self, i: int, value: np.ndarray, cells: int) -> np.ndarray:
        """Instance ``i``'s value ``cells`` grid cells after ``value`` (its generator
        is ``self._rngs[i]``)."""
        raise NotImplementedError

    def _advance_rows(self, rows: np.ndarray, steps: np.ndarray) -> np.ndarray:
        """The values of instances ``rows`` advanced by ``steps`` cells (one per row)."""
        value, advance = self._value, self._advance
        return np.array([advance(i, value[i], k) for i, k in zip(rows.tolist(), steps.tolist())])

    def _finish(self, rows: np.ndarray) -> np.ndarray:
        """Vectorised post-processing of freshly advanced rows (identity by default)."""
        return rows

    def _values(self, t) -> np.ndarray:
        if isinstance(t, float) and self._cell.shape == (1,):
            return self._scalar_values(t)
        cell = self.cells_of(t).reshape(-1)
        if cell.shape != self._cell.shape:  # one time for the whole batch
            cell = np.broadcast_to(cell, self._cell.shape)
        stale = np.flatnonzero(cell != self._cell)
        if stale.size:
            steps = np.maximum(cell[stale] - self._cell[stale], 1)
            self._value[stale] = self._finish(self._advance_rows(stale, steps))
            self._cell[stale] = cell[stale]
        return self._value.copy()  # callers may keep it; our buffer changes

    def cell_of(self, t: float) -> int:
        """The grid cell of time ``t``: the value is constant within a cell."""
        return math.floor(t / self.period + 1e-9)

    def cells_of(self, t) -> np.ndarray:
        """:meth:`cell_of` for an array of times (``int64``)."""
        return np.floor(np.asarray(t) / self.period + 1e-9).astype(np.int64)

    def _scalar_values(self, t: float) -> np.ndarray:
        """``_values`` for one instance at a float time: the same cell arithmetic
        without the array round trip (the scalar env's hot path)."""
        cell = self.cell_of(t)
        last = int(self._cell[0])
        if cell != last:
            self._value[0] = self._advance(0, self._value[0], max(cell - last, 1))
            self._value[:1] = self._finish(self._value[:1])
            self._cell[0] = cell
        return self._value.copy()


class UniformUnmatchedDisturbance(_GridProcess):
    """Independent uniform draws in ``[-amplitude, amplitude]`` [m/s^2, rad/s^2],
    held for ``period`` seconds, on each of the three acceleration channels.

    The value at time ``t`` belongs to grid cell ``floor(t / period)``. Cells are
    drawn in order as time advances, so the random stream (and hence the whole
    episode) depends only on the seed and the grid, never on the integrator step.
    The generators passed to :meth:`reset` must be this disturbance's own (the env
    spawns one per episode): it reads them ahead, ``block`` cells per call, since
    one generator call per instance and cell is what a batch of cranes pays for.
    """

    def __init__(self, amplitude: float = 0.1, period: float = 0.01, block: int = 128):
        validate_positive("UniformUnmatchedDisturbance", "amplitude", amplitude, allow_zero=True)
        validate_positive("UniformUnmatchedDisturbance", "period", period)
        if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
            raise ValueError(
                f"UniformUnmatchedDisturbance.block must be an integer >= 1, got {block!r}"
            )
        super().__init__(period, 3)
        self.amplitude = float(amplitude)
        self.block = int(block)
        self._ahead = np.zeros((0, self.block, 3))  # raw draws read ahead, per instance
        self._used = np.zeros(0, dtype=np.int64)  # how many of them are consumed

    def reset(self, rngs, indices=None) -> None:
        n = len(rngs)
        if indices is None or len(self._used) != n:
            self._ahead = np.zeros((n, self.block, 3))
            self._used = np.full(n, self.block, dtype=np.int64)
        else:
            self._used[indices] = self.block
        super().reset(rngs, indices)

    def _advance(self, i, value, cells):
        end = int(self._used[i]) + cells
        if end > self.block:
            return self._refill(i, cells)
        self._used[i] = end
        return self._ahead[i, end - 1]

    def _advance_rows(self, rows, steps):
        # Raw doubles here, scaled for all instances at once in _finish: bit for bit
        # rng.uniform(-a, a), which computes low + (high - low) * random() itself.
        end = self._used[rows] + steps
        fits = end <= self.block
        out = np.empty((len(rows), 3))
        out[fits] = self._ahead[rows[fits], end[fits] - 1]
        self._used[rows[fits]] = end[fits]
        for j in np.flatnonzero(~fits).tolist():
            out[j] = self._refill(int(rows[j]), int(steps[j]))
        return out

    def _refill(self, i: int, cells: int) -> np.ndarray:
        """Consume ``cells`` rows of instance ``i``, reading ahead to a full buffer; the
        stream stays the one that a draw of ``(cells, 3)`` per call gives."""
        ahead, used = self._ahead[i], int(self._used[i])
        if cells > self.block:  # a jump longer than the buffer: draw it in one go
            rest = ahead[used:]
            rows = np.concatenate([rest, self._rngs[i].random((cells - len(rest), 3))])
            self._used[i] = self.block  # empty
            return rows[cells - 1]
        kept = self.block - used
        ahead[:kept] = ahead[used:]  # the unconsumed rows first, then fresh ones after
        self._rngs[i].random(out=ahead[kept:])
        self._used[i] = cells
        return ahead[cells - 1]

    def _finish(self, rows):
        a = self.amplitude
        return -a + (a - -a) * rows

    def sample(self, t) -> np.ndarray:
        """The ``(N, 3)`` held accelerations at times ``t`` (shape ``(N,)``)."""
        return self._values(t)

    def __repr__(self) -> str:
        return f"UniformUnmatchedDisturbance(amplitude={self.amplitude}, period={self.period})"


class NoUnmatchedDisturbance:
    """No unmatched disturbance."""

    capabilities = _CELL_CONSTANT

    def __init__(self):
        self._n = 0

    def reset(self, rngs, indices=None) -> None:
        self._n = len(rngs)

    def sample(self, t) -> np.ndarray:
        return np.zeros((np.size(t), 3))

    def cell_of(self, t: float) -> int:
        return 0  # constant

    def cells_of(self, t) -> np.ndarray:
        return np.zeros(np.shape(t), dtype=np.int64)

    def __repr__(self) -> str:
        return "NoUnmatchedDisturbance()"


class DrydenGustWind(_GridProcess):
    """Horizontal wind on the payload: mean speed plus a Dryden-like gust.

    The longitudinal gust ``u_g`` is first-order filtered white noise (the
    Dryden longitudinal spectrum ``S(w) ~ 1 / (1 + (L w / V)^2)``), updated exactly
    on its own grid: ``u_g <- phi u_g + sigma sqrt(1 - phi^2) n`` with
    ``phi = exp(-period V / L)`` and ``sigma = intensity * V``. The wind speed
    ``w = V + u_g`` is held over each substep.

    The payload feels quadratic drag, ``k = 0.5 rho C_d A`` (:attr:`drag_gain`):

    * ``relative=True`` (default): ``F = k (w - v_p) |w - v_p|`` on the air speed
      relative to the payload, ``v_p = x' + L1 cos th_h th_h' + L2 cos th_p th_p'``
      its horizontal velocity, evaluated by the envs at every RK4 stage
      (:attr:`~crane_gym.protocols.Capability.AIR_SPEED`). Drag then also damps
      the swing, as real drag does; in still air it only ever removes energy.
    * ``relative=False``: ``F = k w |w|``, the payload's own speed neglected, held
      over the substep: an unmatched input that never damps. An ablation of the
      damping (the force the earlier releases applied).

    :meth:`sample` is ``k w |w|`` in both cases (the force on a payload at rest).

    Defaults: mean speed 5 m/s, turbulence intensity 0.2, length scale 20 m,
    ``rho = 1.225 kg/m^3``, ``C_d = 1.2``, exposed area 0.5 m^2: a mean force on a
    payload at rest of ``0.5 rho C_d A (V^2 + sigma^2)`` = 9.555 N (the wind
    practically never reverses).
    """

    def __init__(
        self,
        mean_speed: float = 5.0,
        intensity: float = 0.2,
        length_scale: float = 20.0,
        air_density: float = 1.225,
        drag_coefficient: float = 1.2,
        area: float = 0.5,
        period: float = 0.01,
        relative: bool = True,
    ):
        owner = "DrydenGustWind"
        try:
            finite_speed = math.isfinite(float(mean_speed))
        except (TypeError, ValueError):
            finite_speed = False
        if not finite_speed:
            raise ValueError(f"{owner}.mean_speed must be a finite number, got {mean_speed!r}")
        validate_positive(owner, "intensity", intensity, allow_zero=True)
        for name, value in (
            ("length_scale", length_scale),
            ("air_density", air_density),
            ("drag_coefficient", drag_coefficient),
            ("area", area),
            ("period", period),
        ):
            validate_positive(owner, name, value)
        if not isinstance(relative, (bool, np.bool_)):
            raise ValueError(f"{owner}.relative must be a bool, got {relative!r}")
        super().__init__(period, 1)
        self.relative = bool(relative)
        self.capabilities = _CELL_CONSTANT_AIR_SPEED if self.relative else _CELL_CONSTANT
        self.mean_speed = float(mean_speed)
        self.intensity = float(intensity)
        self.length_scale = float(length_scale)
        self.drag_gain = 0.5 * air_density * drag_coefficient * area
        self.sigma = self.intensity * abs(self.mean_speed)
        speed = max(abs(self.mean_speed), 0.1)  # avoid an infinite correlation time at calm
        self.phi = math.exp(-self.period * speed / self.length_scale)
        self.innovation = self.sigma * math.sqrt(1.0 - self.phi**2)

    def _initial(self, rng) -> np.ndarray:
        return np.array([rng.normal(0.0, self.sigma)])  # start in the stationary law

    def _advance(self, i, value, cells):
        # One draw per cell, so the stream does not depend on how often we are asked.
        for n in self._rngs[i].normal(size=cells):
            value = self.phi * value + self.innovation * n
        return value

    def speed(self, t) -> np.ndarray:
        """Wind speed ``V + u_g`` [m/s] for each instance at times ``t``."""
        return self.mean_speed + self._values(t)[:, 0]

    def sample(self, t) -> np.ndarray:
        """Drag [N] of the wind speed on a payload at rest, per instance: the force the
        envs hold over the substep when ``relative=False``."""
        w = self.speed(t)
        return self.drag_gain * w * np.abs(w)

    def __repr__(self) -> str:
        return (
            f"DrydenGustWind(mean_speed={self.mean_speed}, intensity={self.intensity}, "
            f"length_scale={self.length_scale}, relative={self.relative})"
        )


class NoWind:
    """No wind."""

    capabilities = _TIME_ONLY

    def reset(self, rngs, indices=None) -> None:
        pass

    def sample(self, t) -> np.ndarray:
        return np.zeros(np.size(t))

    def __repr__(self) -> str:
        return "NoWind()"
