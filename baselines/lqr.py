"""LQR and LQR with integral action (LQI) on the nominal linearisation."""

from __future__ import annotations

import numpy as np

from .base import Evaluation
from .classical_params import LQIParams, LQRParams
from .design import lqr
from .feedback import StateFeedbackController

__all__ = ["LQI", "LQR"]


class LQR(StateFeedbackController):
    """Infinite-horizon LQR ``u = u_ff - K e`` on ``(A_lin, B0)`` of the nominal model
    (``physics.linearize(nominal_params)``, ``scipy.linalg.solve_continuous_are``).

    With the preset weights (:data:`~baselines.classical_params.DEFAULT_LQR`,
    ``Q = diag(1, 1, 10, 1, 10, 1)``, ``R = 1/250^2``) on Table 2
    (``python -m baselines`` prints these; ``tests/test_classical.py`` pins them)::

        K = [250, 403, -2957, -109, 1650, 99.17]
        poles: -4.875, -1.111, -0.7316 +- 6.908j, -0.6686 +- 1.536j

    No sway limit or actuator limit is assumed: the env saturates the force. Feed-forward
    and the rest as :class:`~baselines.feedback.StateFeedbackController`; no tunables.
    """

    NAME = "lqr"
    PARAMS = LQRParams

    def _gain(self):
        design = lqr(self.A_lin, self.B0, self.params.Q, self.params.R, owner="LQRParams")
        return design.K, design.poles


class LQI(StateFeedbackController):
    """LQR with integral action on the cart position error, designed on the augmented
    nominal model ``[e, q]' = [[A_lin, 0], [c, 0]] [e, q] + [B0, 0] u`` with
    ``q = integral(x - x_d) dt`` (``c`` picks ``e_x``):
    ``u = u_ff - K e - k_i q``. A constant force on the cart or on the payload then
    leaves no steady offset of the cart (the integrator settles where ``u`` balances it).

    With the preset weights (:data:`~baselines.classical_params.DEFAULT_LQI`,
    ``Q = diag(3, 3, 10, 1, 10, 1)``, integral weight 3, ``R = 1/250^2``) on Table 2
    (``python -m baselines``; pinned in ``tests/test_classical.py``)::

        K = [909.9, 739.5, -2851, 368, 1767, 51.15], k_i = 433
        poles: -8.627, -0.8827 +- 0.5122j, -0.5746 +- 6.854j, -0.3976 +- 1.683j

    Bumpless start (``params.bumpless_start``, default on): :meth:`reset` sets
    ``q(0) = -K_x e_x(0) / k_i``, so the start's position error gives no force kick
    and the integral carries the move: for a step this is the classical servo form
    ``u = -K_x (x - x(0)) - ... - k_i integral(x - x_d)`` (sway terms as before), in
    which the set point enters through the integrator only. Started at ``q(0) = 0``
    instead, a 1 m step winds the integral up during the approach and overshoots by
    more than 20 % (with it: under 2 %; ``tests/test_classical.py``). A reference that
    starts at the cart (the S-curve) has ``e_x(0) = 0`` and so ``q(0) = 0`` either way.

    Anti-windup (conditional integration): the force is saturated at
    ``params.max_force`` (the actuator limit the controller assumes, 250 N by
    default), and while the unsaturated force lies beyond that limit the integrator
    stops whenever integrating would push it further out. So a long saturation
    (a large step, a stuck cart) does not wind the integral up.

    ``Evaluation``: ``w`` is the integral ``q`` [m s] and ``w_rate`` its rate
    (``e_x``, or 0 while the integration is held); ``force = u_eq`` is the saturated
    force. No tunables.
    """

    NAME = "lqi"
    PARAMS = LQIParams

    def _gain(self):
        p = self.params
        A = np.zeros((7, 7))
        A[:6, :6] = self.A_lin
        A[6, 0] = 1.0  # q' = e_x
        B = np.append(self.B0, 0.0)
        design = lqr(A, B, (*p.Q, p.integral_weight), p.R, owner="LQIParams")
        self.integral_gain = float(design.K[6])
        return design.K[:6], design.poles

    def _allocate_state(self, n: int) -> None:
        super()._allocate_state(n)
        self.integral = np.zeros(n)

    def _reset_state(self, state, reference, sel) -> None:
        start = 0.0
        if self.params.bumpless_start:
            start = -self.K[0] * (state[:, 0] - reference[:, 0]) / self.integral_gain
        self.integral[sel] = (start + np.zeros(self.num_envs))[sel]

    def evaluate(self, state, reference, reference_rate=None) -> Evaluation:
        """The saturated force ``clip(u_ff - K e - k_i q)`` and the integrator's rate."""
        state, reference = self._check_arrays(state, reference)
        k_i, limit = self.integral_gain, self.params.max_force
        error = state - reference
        unsaturated = self._linear_law(error, reference, reference_rate) - k_i * self.integral
        force = np.clip(unsaturated, -limit, limit)
        position_error = error[:, 0]
        # Integrating e_x changes the force by -k_i e_x dt: hold it while that deepens saturation.
        winding = (force != unsaturated) & (np.sign(-k_i * position_error) == np.sign(unsaturated))
        rate = np.where(winding, 0.0, position_error)
        zeros = self._zeros
        return Evaluation(zeros, self.integral.copy(), force, zeros, force, w_rate=rate)

    def _advance(self, evaluation: Evaluation, reference, reference_rate) -> None:
        self.integral = self.integral + self.dt * evaluation.w_rate
