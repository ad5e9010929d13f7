"""Reference generators: the desired state ``X^d(t)`` the crane tracks."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["StepReference"]


class StepReference:
    """The paper's set point: ``X^d = [target, 0, 0, 0, 0, 0]`` for all ``t``."""

    def __init__(self, target: float = 1.0):
        target = float(target)
        if not math.isfinite(target):
            raise ValueError(f"StepReference.target must be finite, got {target}")
        self.target = target

    def state(self, t) -> np.ndarray:
        """Desired 6-state at time(s) ``t``: shape ``(6,)`` for a float, ``(N, 6)`` for an array."""
        if np.ndim(t) == 0:
            out = np.zeros(6)
            out[0] = self.target
            return out
        out = np.zeros((np.size(t), 6))
        out[:, 0] = self.target
        return out

    def final_position(self) -> float:
        return self.target

    def __repr__(self) -> str:
        return f"StepReference(target={self.target})"
