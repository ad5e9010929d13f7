"""Actuator: how a normalised action becomes the held plant input (force or voltage)."""

from __future__ import annotations

import numpy as np

from .params import CraneParams, validate_positive

__all__ = ["DEFAULT_MAX_FORCE", "DEFAULT_MAX_VOLTAGE", "Actuator"]

#: Force-mode saturation [N]. The paper gives none; this is well above the peaks
#: of the three paper controllers on both paper cases (see docs/REPRODUCTION.md).
DEFAULT_MAX_FORCE = 250.0
#: Voltage-mode saturation [V]; through eq. (9) it gives the same stall force.
DEFAULT_MAX_VOLTAGE = DEFAULT_MAX_FORCE / CraneParams().voltage_gain


class Actuator:
    """Scales ``[-1, 1]`` actions to a held input and saturates it.

    ``mode="force"``: the input is the cart force ``F_c`` [N], clipped to
    ``[-limit, limit]``. ``mode="voltage"``: the input is ``V_DC`` [V], clipped to
    ``[-limit, limit]``; the force then follows eq. (9) inside the integrator, so
    back-EMF damping acts continuously.

    ``rate_limit`` (``None``: off) is a slew limit on the held input [N/s or V/s]:
    at every substep the applied input moves from the previous substep's by at most
    ``rate_limit * dt`` towards the saturated command (:meth:`rate_limited`).
    """

    MODES = ("force", "voltage")

    def __init__(
        self, mode: str = "force", limit: float | None = None, rate_limit: float | None = None
    ):
        if mode not in self.MODES:
            raise ValueError(f"action_mode must be one of {self.MODES}, got {mode!r}")
        if limit is None:
            limit = DEFAULT_MAX_FORCE if mode == "force" else DEFAULT_MAX_VOLTAGE
        validate_positive("Actuator", "limit", limit)
        if rate_limit is not None:
            validate_positive("Actuator", "rate_limit", rate_limit)
            rate_limit = float(rate_limit)
        self.mode = mode
        self.limit = float(limit)
        self.rate_limit = rate_limit

    @property
    def voltage_input(self) -> bool:
        return self.mode == "voltage"

    def input_from_action(self, action):
        """Map ``[-1, 1]`` to ``[-limit, limit]`` (out-of-range actions are clipped)."""
        return np.clip(action, -1.0, 1.0) * self.limit

    def saturate(self, u):
        """Clip a physical input (force or voltage) to the actuator limit."""
        if isinstance(u, float):
            return min(max(u, -self.limit), self.limit)
        return np.minimum(np.maximum(u, -self.limit), self.limit)  # np.clip, minus its wrapper

    def max_change(self, dt: float) -> float | None:
        """Largest input change per substep of ``dt`` seconds (``None``: no rate limit)."""
        return None if self.rate_limit is None else self.rate_limit * dt

    def rate_limited(self, u, previous, max_change: float | None):
        """``u`` moved at most ``max_change`` away from ``previous`` (the last applied
        input); the identity when ``max_change`` is ``None``."""
        if max_change is None:
            return u
        if isinstance(u, float):
            return min(max(u, previous - max_change), previous + max_change)
        return np.clip(u, previous - max_change, previous + max_change)

    def force_from_input(self, params: CraneParams, u, v):
        """Cart force [N] produced by the held input ``u`` at cart speed ``v``."""
        if self.mode == "force":
            return u
        return params.voltage_gain * u - params.back_emf_damping * v

    def input_from_force(self, params: CraneParams, force, v):
        """Input that produces ``force`` at cart speed ``v`` (inverse of eq. 9)."""
        if self.mode == "force":
            return force
        return (force + params.back_emf_damping * v) / params.voltage_gain

    def __repr__(self) -> str:
        rate = "" if self.rate_limit is None else f", rate_limit={self.rate_limit}"
        return f"Actuator(mode={self.mode!r}, limit={self.limit}{rate})"
