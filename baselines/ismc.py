"""Classical ISMC with the exponential reaching law (paper eq. 47)."""

from __future__ import annotations

import numpy as np

from .params import ISMCParams
from .sliding_mode import SlidingModeController

__all__ = ["ISMC"]


class ISMC(SlidingModeController):
    """``F_c = u_eq - (Gamma B)^-1 [k xi + eta sgn(xi)]`` (ERRATA 8, 9).

    The discontinuous ``sgn`` term, sampled at 1 kHz, is what makes it chatter.
    Tunables (per instance): ``k``, ``eta``, ``surface_blend`` (see
    :mod:`baselines.sliding_mode`).
    """

    NAME = "ismc"
    PARAMS = ISMCParams
    TUNABLES = ("k", "eta", "surface_blend")

    def _switching(self, xi, w, t):
        return -self.k * xi - self.eta * np.sign(xi), np.zeros_like(xi)
