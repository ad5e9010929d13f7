"""Two-mode ZVD input shaping of the cart reference, tracked by the cart PD loop."""

from __future__ import annotations

import numpy as np

from .base import Evaluation
from .classical_params import ZVDParams
from .design import pendulum_modes, zvd_shaper
from .feedback import StateFeedbackController
from .pd import cart_pd_design

__all__ = ["ZVD"]


class ZVD(StateFeedbackController):
    """The cart PD loop (``kp``, ``kd`` of :class:`~baselines.classical_params.ZVDParams`,
    no sway feedback) tracking a reference shaped by two ZVD shapers in series.

    Design (once, on the nominal model): the reference drives the loop
    ``e' = (A_lin - B0 K) e`` with ``K = [kp, kd, 0, 0, 0, 0]``; of its three complex
    pole pairs, the two pendulum modes are those whose eigenvectors are mostly rope
    swing (:func:`~baselines.design.pendulum_modes`), with natural frequency ``|s|``
    and damping ``-Re s / |s|``: the loop's damping and the cart's participation
    are in them, unlike in ``sqrt(g/L)``. Each mode gets a ZVD shaper (three impulses over one
    damped period, :func:`~baselines.design.zvd_shaper`); their convolution has nine
    impulses ``(t_j, a_j)``, ``sum a_j = 1``, rounded to whole substeps.

    Shaping: the cart rows of the reference, ``(x_d, x_d', x_d'')`` (``x_d''`` from
    ``reference_rate``, 0 without), become ``sum_j a_j r(t - t_j)`` with ``r`` before
    the episode start equal to the cart's start position at rest (from ``reset``).
    For a step the shaped position is a staircase from the start to the target
    beginning at the episode start (:meth:`shaped_reference`); the PD loop tracks it
    with the feed-forward of :class:`~baselines.feedback.StateFeedbackController`.
    Each instance keeps the last ``t_9`` seconds of its reference (a ring buffer of
    ``3 t_9 / dt`` floats, about 100 kB at 1 kHz).

    With the preset on Table 2 (``python -m baselines``; pinned in
    ``tests/test_classical.py``)::

        modes: omega = 1.762 rad/s, zeta = 0.0781; omega = 6.802 rad/s, zeta = 0.000185
        impulse times [s]: [0, 0.4619, 0.9238, 1.788, 2.25, 2.712, 3.576, 4.038, 4.5]
        amplitudes: [0.07879, 0.1575, 0.0787, 0.1232, 0.2462, 0.1231, 0.04816, 0.09625, 0.0481]

    No tunables: the shaper is matched to the preset loop gains.
    """

    NAME = "zvd"
    PARAMS = ZVDParams

    def _gain(self):
        K, poles = cart_pd_design(self.params, self.A_lin, self.B0)
        closed = self.A_lin - np.outer(self.B0, K)
        self.modes = pendulum_modes(closed, self.nominal_params.L1, self.nominal_params.L2)
        self.impulse_times, self.impulse_amplitudes = zvd_shaper(self.modes)
        delays = np.rint(self.impulse_times / self.dt).astype(np.int64)
        self._now = float(self.impulse_amplitudes[delays == 0].sum())
        self._delays = delays[delays > 0]
        self._amplitudes = self.impulse_amplitudes[delays > 0]
        self._history_length = max(int(delays.max()), 1)
        return K, poles

    def _allocate_state(self, n: int) -> None:
        super()._allocate_state(n)
        self.history = np.zeros((n, self._history_length, 3))  # ring buffer of (x_d, x_d', x_d'')
        self.steps = np.zeros(n, dtype=np.int64)  # substeps since the episode start
        self._rows = np.arange(n)[:, None]

    def _reset_state(self, state, reference, sel) -> None:
        start = np.zeros((self.num_envs, 3))
        start[:, 0] = state[:, 0]
        self.history[sel] = start[sel][:, None, :]
        self.steps[sel] = 0

    @staticmethod
    def _cart_rows(reference, reference_rate) -> np.ndarray:
        rows = np.zeros((reference.shape[0], 3))
        rows[:, :2] = reference[:, :2]
        if reference_rate is not None:
            rows[:, 2] = np.asarray(reference_rate, dtype=np.float64)[:, 1]
        return rows

    def shaped_reference(self, reference, reference_rate=None) -> np.ndarray:
        """``(N, 3)``: the shaped ``(x_d, x_d', x_d'')`` for this substep's reference
        (no side effects)."""
        current = self._cart_rows(np.asarray(reference, dtype=np.float64), reference_rate)
        shaped = self._now * current
        past = self.history[self._rows, (self.steps[:, None] - self._delays) % self._history_length]
        for j, amplitude in enumerate(self._amplitudes):  # elementwise: the same bits for any N
            shaped = shaped + amplitude * past[:, j]
        return shaped

    def evaluate(self, state, reference, reference_rate=None) -> Evaluation:
        """The PD force on the shaped reference (``xi = w = u_sw = 0``)."""
        state, reference = self._check_arrays(state, reference)
        shaped = self.shaped_reference(reference, reference_rate)
        target = reference.copy()
        target[:, :2] = shaped[:, :2]
        rate = None
        if reference_rate is not None:
            rate = np.array(reference_rate, dtype=np.float64)
            rate[:, :2] = shaped[:, 1:]
        force = self._linear_law(state - target, target, rate)
        zeros = self._zeros
        return Evaluation(zeros, zeros, force, zeros, force)

    def _advance(self, evaluation: Evaluation, reference, reference_rate) -> None:
        current = self._cart_rows(np.asarray(reference, dtype=np.float64), reference_rate)
        self.history[self._rows[:, 0], self.steps % self._history_length] = current
        self.steps = self.steps + 1
