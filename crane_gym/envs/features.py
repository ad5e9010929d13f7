"""Batched building blocks of the controller-in-the-loop envs.

Every function here works on ``(N, ...)`` arrays so the scalar envs in this package
(``N = 1``) and a native vector env share one implementation:

* :func:`internal_features` - the controller internals appended to the crane
  observation, scaled and clipped into fixed bounds;
* :func:`residual_force` - a residual action in ``[-1, 1]`` as a force [N];
* :class:`TuningSpec` - the affine map from a tuning action in ``[-1, 1]^k`` to
  gain values, its inverse for the observation, and the validation of both.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_RANGES",
    "INTERNAL_BOUNDS",
    "INTERNAL_NAMES",
    "W_SCALE",
    "XI_SCALE",
    "TuningSpec",
    "internal_features",
    "residual_force",
]

#: Names of the appended observation columns (after the crane's 8).
INTERNAL_NAMES = ("sliding_variable", "twisting_integral", "baseline_force_fraction")
#: ``xi`` and ``w`` are divided by these scales. With Table 3's surface, ``|xi|``
#: stays below about 10 and ``|w|`` below about 60 on the paper's cases.
XI_SCALE = 10.0
W_SCALE = 50.0
#: Symmetric bounds of the appended columns (values beyond are clipped).
INTERNAL_BOUNDS = np.array([10.0, 10.0, 1.0], dtype=np.float32)

#: Default affine ranges of the tunable gains (Table 3 / documented defaults inside).
DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "theta": (2.0, 10.0),  # smoothness factor, >= 2 (ERRATA 6)
    "gamma": (1.0, 100.0),  # decay rate of exp(-|gamma| t) [1/s]; the paper's 50 inside
    "lambda1": (0.0, 60.0),  # [0, 2 x Table 3]
    "lambda2": (0.0, 60.0),
    "lambda3": (0.0, 40.0),
    "lambda4": (0.0, 10.0),
    "k": (0.0, 60.0),  # ISMC, [0, 2 x default]
    "eta": (0.0, 60.0),
    "kp": (0.0, 400.0),  # cart PD [N/m], [0, 2 x default]
    "kd": (0.0, 400.0),  # [N s/m]
}
#: Lowest value each tunable may take (theta >= 2, gains >= 0).
_MINIMUM = {"theta": 2.0}


def internal_features(xi, w, baseline_force, force_scale) -> np.ndarray:
    """``(N, 3)``: ``xi / XI_SCALE``, ``w / W_SCALE``, ``F_baseline / force_scale``,
    clipped to ``INTERNAL_BOUNDS`` (float64; cast to float32 at the very end)."""
    out = np.stack(
        [
            np.asarray(xi, dtype=np.float64) / XI_SCALE,
            np.asarray(w, dtype=np.float64) / W_SCALE,
            np.asarray(baseline_force, dtype=np.float64) / force_scale,
        ],
        axis=-1,
    )
    bounds = INTERNAL_BOUNDS.astype(np.float64)
    out[np.isnan(out)] = 0.0  # np.nan_to_num(nan=0.0) then np.clip, minus their wrappers
    return np.minimum(np.maximum(out, -bounds), bounds)


def residual_force(actions, max_residual) -> np.ndarray:
    """``(N,)`` residual forces [N]: ``clip(a, -1, 1) * max_residual`` for ``(N, 1)`` actions."""
    a = np.asarray(actions, dtype=np.float64).reshape(-1)
    return np.clip(a, -1.0, 1.0) * max_residual


@dataclass(frozen=True)
class TuningSpec:
    """Which gains a tuning action sets, and the affine range of each.

    Action component ``a_j`` in ``[-1, 1]`` (clipped) maps to
    ``low_j + (a_j + 1) / 2 * (high_j - low_j)``.
    """

    names: tuple[str, ...]
    low: np.ndarray
    high: np.ndarray

    @classmethod
    def build(
        cls,
        allowed: Sequence[str],
        tunables: Sequence[str],
        ranges: Mapping[str, Sequence[float]] | None = None,
    ) -> TuningSpec:
        """Validate ``tunables`` against ``allowed`` (the controller's ``TUNABLES``) and
        merge ``ranges`` over :data:`DEFAULT_RANGES`; ``ValueError`` on bad input."""
        if not allowed:
            raise ValueError("this controller has no tunable gains (its TUNABLES is empty)")
        if isinstance(tunables, str):
            tunables = (tunables,)
        names = tuple(tunables)
        if not names:
            raise ValueError("tunables must name at least one gain")
        if len(set(names)) != len(names):
            raise ValueError(f"tunables must not repeat a name, got {names}")
        unknown = [n for n in names if n not in allowed]
        if unknown:
            raise ValueError(
                f"unknown tunable(s) {unknown}; this controller allows {list(allowed)}"
            )
        ranges = dict(ranges or {})
        extra = set(ranges) - set(names)
        if extra:
            raise ValueError(f"ranges given for {sorted(extra)}, which are not in tunables {names}")
        low, high = [], []
        for n in names:
            lo, hi = cls._check_range(n, ranges.get(n, DEFAULT_RANGES[n]))
            low.append(lo)
            high.append(hi)
        return cls(names, np.array(low), np.array(high))

    @staticmethod
    def _check_range(name: str, rng) -> tuple[float, float]:
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"ranges[{name!r}] must be (low, high), got {rng!r}") from exc
        minimum = _MINIMUM.get(name, 0.0)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ValueError(f"ranges[{name!r}] must be finite, got {rng!r}")
        if not lo < hi:
            raise ValueError(f"ranges[{name!r}] must have low < high, got ({lo}, {hi})")
        if lo < minimum:
            raise ValueError(f"ranges[{name!r}] low must be >= {minimum}, got {lo}")
        return lo, hi

    @property
    def size(self) -> int:
        return len(self.names)

    def values(self, actions) -> dict[str, np.ndarray]:
        """``(N, k)`` actions -> ``{name: (N,) values}``."""
        a = np.clip(np.asarray(actions, dtype=np.float64).reshape(-1, self.size), -1.0, 1.0)
        v = self.low + 0.5 * (a + 1.0) * (self.high - self.low)
        return {n: v[:, j] for j, n in enumerate(self.names)}

    def normalized(self, values: Mapping[str, np.ndarray]) -> np.ndarray:
        """Inverse map, ``{name: (N,)}`` -> ``(N, k)`` in ``[-1, 1]`` (clipped)."""
        v = np.stack([np.asarray(values[n], dtype=np.float64) for n in self.names], axis=-1)
        return np.clip(2.0 * (v - self.low) / (self.high - self.low) - 1.0, -1.0, 1.0)

    def clip(self, values: Mapping[str, float]) -> dict[str, float]:
        """Clip default gain values into the ranges (used at reset)."""
        return {
            n: float(np.clip(values[n], self.low[j], self.high[j]))
            for j, n in enumerate(self.names)
        }
