"""Constraint monitor: decides termination and names the reason."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["REASONS", "ConstraintMonitor"]

#: Termination reasons reported in ``info["termination_reason"]``.
REASONS = ("non_finite_state", "sway_limit", "rail_limit")


class ConstraintMonitor:
    """Terminates on a sway angle leaving ``(-pi/2, pi/2)`` (paper Remark 1), the cart
    leaving the rail ``[rail_limits[0], rail_limits[1]]``, or a non-finite state."""

    def __init__(self, rail_limits=(-2.0, 4.0), sway_limit: float = math.pi / 2):
        lo, hi = (float(v) for v in rail_limits)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"rail_limits must be finite with low < high, got {rail_limits!r}")
        if not (0.0 < sway_limit <= math.pi / 2):
            raise ValueError(f"sway_limit must be in (0, pi/2], got {sway_limit!r}")
        self.rail_limits = (lo, hi)
        self.sway_limit = float(sway_limit)

    def reasons(self, state: np.ndarray, diverged: np.ndarray | None = None) -> np.ndarray:
        """Reason per instance for an ``(N, 6)`` state: ``""`` when within limits."""
        state = np.atleast_2d(state)
        x, th, tp = state[:, 0], state[:, 2], state[:, 4]
        lo, hi = self.rail_limits
        rail = (x < lo) | (x > hi)
        sway = (np.abs(th) >= self.sway_limit) | (np.abs(tp) >= self.sway_limit)
        bad = ~np.isfinite(state).all(axis=1)
        if diverged is not None:
            bad |= np.asarray(diverged, dtype=bool)
        out = self._no_reasons(state.shape[0])
        if rail.any() or sway.any() or bad.any():
            out[rail] = "rail_limit"
            out[sway] = "sway_limit"
            out[bad] = "non_finite_state"
        return out

    def _no_reasons(self, n: int) -> np.ndarray:
        """A fresh ``(n,)`` object array of ``""`` (copied from a template: object arrays
        are slow to build)."""
        template = getattr(self, "_empty", None)
        if template is None or template.shape[0] != n:
            template = self._empty = np.full(n, "", dtype=object)
        return template.copy()
