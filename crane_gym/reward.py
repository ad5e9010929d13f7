"""Normalised quadratic tracking cost, the default reward."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import validate_positive

__all__ = ["QuadraticCost"]


@dataclass(frozen=True)
class QuadraticCost:
    """``reward = -(w_x (e_x/s_x)^2 + w_h (th/s_th)^2 + w_p (tp/s_th)^2 + w_u (F/F_max)^2)``.

    Each term is normalised by a scale, so a 1 m position error, a 0.1 rad sway or
    full actuator force each cost their weight. Each normalised term is capped at
    ``cap`` so a single diverging step cannot dominate a return.
    """

    position_weight: float = 1.0
    hook_weight: float = 0.25
    payload_weight: float = 0.25
    effort_weight: float = 0.05
    position_scale: float = 1.0  # [m]
    angle_scale: float = 0.1  # [rad]
    cap: float = 100.0

    def __post_init__(self) -> None:
        for name in ("position_weight", "hook_weight", "payload_weight", "effort_weight"):
            validate_positive("QuadraticCost", name, getattr(self, name), allow_zero=True)
        for name in ("position_scale", "angle_scale", "cap"):
            validate_positive("QuadraticCost", name, getattr(self, name))

    def __call__(self, position_error, hook_angle, payload_angle, effort_fraction):
        """Reward for arrays (or floats) of the four signals; ``effort_fraction = F/F_max``."""

        def term(z, scale):
            return np.minimum((np.asarray(z, dtype=np.float64) / scale) ** 2, self.cap)

        cost = (
            self.position_weight * term(position_error, self.position_scale)
            + self.hook_weight * term(hook_angle, self.angle_scale)
            + self.payload_weight * term(payload_angle, self.angle_scale)
            + self.effort_weight * term(effort_fraction, 1.0)
        )
        return -cost
