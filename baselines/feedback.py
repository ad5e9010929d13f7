"""Linear state feedback on the tracking error, the core of the classical baselines."""

from __future__ import annotations

import numpy as np

from crane_gym import physics

from .base import BatchedController, Evaluation, rows_dot

__all__ = ["StateFeedbackController"]


class StateFeedbackController(BatchedController):
    """``u = u_ff - K e`` with ``e = X - X^d`` and a gain ``K`` designed once on the
    nominal linearisation ``(A_lin, B0) = physics.linearize(nominal_params)``.

    Feed-forward: for a moving reference (``reference_rate`` given) ``u_ff`` is the
    input under which the cart row of the nominal linear model follows the reference,
    ``x_d'' = A_lin[1] X^d + B0[1] u_ff``; for the S-curve's rows
    ``[x_d, x_d', 0, 0, 0, 0]`` that is ``u_ff = m_c x_d''`` (the reference has no
    sway, so the ropes pull nothing). With ``reference_rate=None`` (the paper's step)
    the reference is a rest point and ``u_ff = 0``. The error on ``x'`` is
    ``x' - x_d'``, so the speed is tracked too.

    Subclasses implement :meth:`_gain` (the ``(6,)`` design gain); :attr:`poles` are
    the eigenvalues of the designed nominal closed loop. The controller does not
    compute ``physics.trig``: ``trig`` stays ``None``.
    """

    def _design(self) -> None:
        A_lin, B0 = physics.linearize(self.nominal_params)
        self.A_lin, self.B0 = A_lin, B0
        cart = np.zeros(6)
        cart[1] = 1.0 / B0[1]
        self._ff_rate, self._ff_reference = cart, -A_lin[1] / B0[1]
        K, self.poles = self._gain()
        K = np.array(K, dtype=np.float64)
        K.flags.writeable = False
        self.K = K

    def _gain(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K, poles)``: the ``(6,)`` state gain and the closed-loop poles."""
        raise NotImplementedError

    def _allocate_state(self, n: int) -> None:
        zeros = np.zeros(n)
        zeros.flags.writeable = False
        self._zeros = zeros  # xi, u_sw (and w) of every evaluation

    def feedforward(self, reference, reference_rate) -> np.ndarray | float:
        """``u_ff`` [N] per instance (``0.0`` for a reference at rest)."""
        if reference_rate is None:
            return 0.0
        rate = np.asarray(reference_rate, dtype=np.float64)
        return rows_dot(rate, self._ff_rate) + rows_dot(reference, self._ff_reference)

    def _feedback(self, error: np.ndarray) -> np.ndarray:
        """``K e`` per instance."""
        return rows_dot(error, self.K)

    def _linear_law(self, error, reference, reference_rate) -> np.ndarray:
        """``u_ff - K e``."""
        return self.feedforward(reference, reference_rate) - self._feedback(error)

    def evaluate(self, state, reference, reference_rate=None) -> Evaluation:
        """``Evaluation`` with ``force = u_eq = u_ff - K e`` and ``xi = w = u_sw = 0``."""
        state, reference = self._check_arrays(state, reference)
        force = self._linear_law(state - reference, reference, reference_rate)
        zeros = self._zeros
        return Evaluation(zeros, zeros, force, zeros, force)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(K={self.K.round(3).tolist()}, num_envs={self.num_envs})"
