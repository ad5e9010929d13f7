"""NSSTC-ISM: the paper's novel smooth super-twisting law (eqs. 21-22)."""

from __future__ import annotations

import numpy as np

from .params import NSSTCParams, validate_theta
from .sliding_mode import SlidingModeController

__all__ = ["NSSTC"]


class NSSTC(SlidingModeController):
    """``v = -lambda1 |xi|^y sgn xi - lambda2 xi exp(-|gamma| t) + w``,
    ``w' = -lambda3 |xi|^M sgn xi - lambda4 xi``, ``y = (theta-1)/theta``,
    ``M = (theta-2)/theta`` (ERRATA 6, 7). ``u_sw = (Gamma B)^-1 v`` (eq. 22, ERRATA 9).

    ``t`` is the controller clock (zeroed by :meth:`reset`). Tunables (per instance):
    ``theta`` (>= 2), ``gamma`` (its magnitude is used), ``lambda1..4`` and
    ``surface_blend`` (in [0, 1], see :mod:`baselines.sliding_mode`).
    """

    NAME = "nsstc"
    PARAMS = NSSTCParams
    TUNABLES = ("theta", "gamma", "lambda1", "lambda2", "lambda3", "lambda4", "surface_blend")

    def _validate_tunable(self, name, values):
        if name == "theta":
            validate_theta("NSSTC.theta", values)
        elif name == "gamma":
            if not np.isfinite(values).all():
                raise ValueError("NSSTC.gamma must be finite")
        else:
            super()._validate_tunable(name, values)

    def _gains_changed(self) -> None:
        super()._gains_changed()
        theta = self.theta
        self._y, self._M = (theta - 1.0) / theta, (theta - 2.0) / theta
        self._minus_lambda1, self._minus_lambda3 = -self.lambda1, -self.lambda3
        self._minus_rate = -np.abs(self.gamma)

    @property
    def exponents(self):
        """``(y, M)`` per instance."""
        return self._y, self._M

    def _switching(self, xi, w, t):
        s = np.sign(xi)
        mag = np.abs(xi)
        decay = np.exp(self._minus_rate * t)
        v = self._minus_lambda1 * mag**self._y * s - self.lambda2 * xi * decay + w
        return v, self._minus_lambda3 * mag**self._M * s - self.lambda4 * xi
