"""MSTC-ISM: the modified super-twisting law (eq. 20) on the integral surface."""

from __future__ import annotations

import numpy as np

from .params import MSTCParams
from .sliding_mode import SlidingModeController

__all__ = ["MSTC"]


class MSTC(SlidingModeController):
    """``v = -lambda1 |xi|^(1/2) sgn xi - lambda2 xi + w``, ``w' = -lambda3 sgn xi - lambda4 xi``.

    ``u_sw = (Gamma B)^-1 v``, by analogy with eq. (22). Tunables: ``lambda1..4``,
    ``surface_blend`` (see :mod:`baselines.sliding_mode`).
    """

    NAME = "mstc"
    PARAMS = MSTCParams
    TUNABLES = ("lambda1", "lambda2", "lambda3", "lambda4", "surface_blend")

    def _switching(self, xi, w, t):
        s = np.sign(xi)
        v = -self.lambda1 * np.sqrt(np.abs(xi)) * s - self.lambda2 * xi + w
        return v, -self.lambda3 * s - self.lambda4 * xi
