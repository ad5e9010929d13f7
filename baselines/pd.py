"""Cart PD: position and speed feedback only, no sway feedback."""

from __future__ import annotations

import numpy as np

from .classical_params import PDParams
from .feedback import StateFeedbackController

__all__ = ["PD", "cart_pd_design"]


def cart_pd_design(params: PDParams, A_lin, B0) -> tuple[np.ndarray, np.ndarray]:
    """``(K, poles)`` of the cart PD: ``K = [kp, kd, 0, 0, 0, 0]`` and the eigenvalues
    of ``A_lin - B0 K``, sorted."""
    K = np.array([params.kp, params.kd, 0.0, 0.0, 0.0, 0.0])
    return K, np.sort_complex(np.linalg.eigvals(A_lin - np.outer(B0, K)))


class PD(StateFeedbackController):
    """``u = u_ff - kp (x - x_d) - kd (x' - x_d')``: the reference that shows what the
    sway states are worth. Nothing damps the sway but its coupling to the cart.

    With the preset gains (:data:`~baselines.classical_params.DEFAULT_PD`,
    ``kp = kd = 200``) on Table 2 the nominal closed-loop poles
    (``python -m baselines``; pinned in ``tests/test_classical.py``) are::

        -1.861 +- 0.788j (cart), -0.1377 +- 1.757j, -0.001255 +- 6.802j (pendulum)

    so the hook-payload mode is practically undamped.

    Tunables (per instance): ``kp``, ``kd``; :attr:`K` and :attr:`poles` are those
    of the preset gains. Feed-forward as
    :class:`~baselines.feedback.StateFeedbackController`.
    """

    NAME = "pd"
    PARAMS = PDParams
    TUNABLES = ("kp", "kd")

    def _gain(self):
        return cart_pd_design(self.params, self.A_lin, self.B0)

    def _feedback(self, error):
        return self.kp * error[:, 0] + self.kd * error[:, 1]
