"""Designs computed once from the nominal model's linearisation at the target.

* :func:`lqr`: the infinite-horizon LQR gain and its closed-loop poles;
* :func:`pendulum_modes` and :func:`zvd_shaper`: the pendulum modes of a closed loop
  and the two-mode ZVD input shaper that cancels them;
* :func:`designed_surface`: the sliding surface of the paper's controllers with
  ``F`` replaced by an LQR gain on ``(A_lin, B0)``.

Every design takes the *nominal* model the controller is given, never the plant of
a mismatched episode.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np
import scipy.linalg

from crane_gym import physics
from crane_gym.params import TABLE2, CraneParams

from .classical_params import DESIGNED_SURFACE_WEIGHTS
from .params import TABLE3_STATE_FEEDBACK, TABLE3_SURFACE, SurfaceParams

__all__ = [
    "SURFACES",
    "LQRDesign",
    "Mode",
    "designed_surface",
    "lqr",
    "pendulum_modes",
    "surface_preset",
    "zvd_shaper",
]


class LQRDesign(NamedTuple):
    """``u = -K x`` minimising ``integral(x^T Q x + R u^2) dt`` for ``x' = A x + B u``."""

    K: np.ndarray  # (n,) gain
    poles: np.ndarray  # eigenvalues of A - B K, sorted by real part, then imaginary part
    P: np.ndarray  # (n, n) solution of the Riccati equation


def lqr(A, B, Q, R: float, owner: str = "LQR") -> LQRDesign:
    """The LQR gain for the diagonal weights ``Q`` (n values) and ``R`` (> 0), via
    ``scipy.linalg.solve_continuous_are``. ``ValueError`` naming ``owner.Q`` when no
    stabilising solution exists (an unweighted marginal mode, e.g. ``Q_x = 0``)."""
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64).reshape(-1, 1)
    try:
        P = scipy.linalg.solve_continuous_are(A, B, np.diag(Q), np.array([[float(R)]]))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"{owner}.Q: the Riccati equation has no stabilising solution") from exc
    K = (B.T @ P).reshape(-1) / float(R)
    poles = np.sort_complex(np.linalg.eigvals(A - B @ K[None, :]))
    if not (np.isfinite(K).all() and poles.real.max() < -1e-9):
        raise ValueError(
            f"{owner}.Q: the closed loop is not asymptotically stable (poles {poles}); "
            "weight every marginal mode (the position error, for the crane)"
        )
    return LQRDesign(K, poles, P)


class Mode(NamedTuple):
    """A lightly damped mode ``s = -zeta omega +- j omega sqrt(1 - zeta^2)``."""

    frequency: float  # natural frequency omega [rad/s]
    damping: float  # damping ratio zeta (0 <= zeta < 1)


def pendulum_modes(A_closed, L1: float, L2: float) -> tuple[Mode, Mode]:
    """The two pendulum modes of a closed crane loop ``e' = A_closed e``, by increasing
    frequency: of its complex pole pairs, the two whose eigenvectors are most made of
    the swing of hook and payload relative to the cart, ``|L1 th_h| + |L1 th_h + L2 th_p|``
    against the cart's ``|x|`` (the remaining pair is the cart's own mode).
    ``ValueError`` when the loop has fewer than two complex pairs."""
    eigenvalues, vectors = np.linalg.eig(np.asarray(A_closed, dtype=np.float64))
    pairs = []
    for s, v in zip(eigenvalues, vectors.T):
        if s.imag > 1e-9:
            swing = abs(L1 * v[2]) + abs(L1 * v[2] + L2 * v[4])
            pairs.append((swing / (swing + abs(v[0])), Mode(abs(s), -s.real / abs(s))))
    if len(pairs) < 2:
        raise ValueError(
            f"need 2 oscillatory pendulum modes to shape, the loop has {len(pairs)}: {eigenvalues}"
        )
    pairs.sort(key=lambda pair: pair[0], reverse=True)
    return tuple(sorted(mode for _, mode in pairs[:2]))


def _zvd(mode: Mode) -> tuple[np.ndarray, np.ndarray]:
    """Times and amplitudes of the ZVD shaper of one mode: three impulses half a damped
    period apart, ``(1, 2K, K^2) / (1 + K)^2``, ``K = exp(-zeta pi / sqrt(1 - zeta^2))``."""
    root = math.sqrt(1.0 - mode.damping**2)
    k = math.exp(-mode.damping * math.pi / root)
    half_period = math.pi / (mode.frequency * root)
    times = np.array([0.0, half_period, 2.0 * half_period])
    return times, np.array([1.0, 2.0 * k, k * k]) / (1.0 + k) ** 2


def zvd_shaper(modes) -> tuple[np.ndarray, np.ndarray]:
    """The convolution of one ZVD shaper per mode: impulse times [s] (increasing, the
    first 0) and amplitudes (summing to 1). A reference passed through it excites
    none of the modes, and is insensitive to small errors in their frequencies."""
    times, amplitudes = np.zeros(1), np.ones(1)
    for mode in modes:
        t, a = _zvd(mode)
        times = (times[:, None] + t[None, :]).reshape(-1)
        amplitudes = (amplitudes[:, None] * a[None, :]).reshape(-1)
    order = np.argsort(times, kind="stable")
    return times[order], amplitudes[order]


#: Names accepted by ``make_controller(..., surface=...)`` for the paper's controllers.
SURFACES = ("table3", "designed")


def designed_surface(
    nominal_params: CraneParams = TABLE2, weights=None, surface: SurfaceParams = TABLE3_SURFACE
) -> SurfaceParams:
    """``surface`` (Table 3's by default) with ``F`` replaced by the LQR gain on the
    nominal linearisation ``(A_lin, B0)`` for ``weights`` (an
    :class:`~baselines.classical_params.LQRParams`; default
    :data:`~baselines.classical_params.DESIGNED_SURFACE_WEIGHTS`, the ``lqr``
    preset's). ``Gamma``, the formulation and the singularity floor are kept, and
    the switching gains are the controller's own.

    On the surface the error obeys ``e' ~ (A_lin - B0 F) e`` (see
    :mod:`baselines.sliding_mode`), so ``F`` is what sets the motion. On Table 2
    (``python -m baselines``; pinned in ``tests/test_baselines.py``)::

        F = [250, 403, -2957, -109, 1650, 99.17]
        eig(A_lin - B0 F): -4.875, -1.111, -0.7316 +- 6.908j, -0.6686 +- 1.536j

    against Table 3's ``F``, whose slowest poles are ``-0.1156 +- 6.637j`` and
    ``-0.2976 +- 0.6333j``."""
    weights = DESIGNED_SURFACE_WEIGHTS if weights is None else weights
    A_lin, B0 = physics.linearize(nominal_params)
    design = lqr(A_lin, B0, weights.Q, weights.R, owner="designed surface weights")
    return replace(surface, F=tuple(design.K.tolist()))


def surface_preset(name: str, nominal_params: CraneParams, surface: SurfaceParams) -> SurfaceParams:
    """``surface`` with the ``F`` of preset ``name``: ``"table3"`` (the paper's) or
    ``"designed"`` (:func:`designed_surface` on ``nominal_params``)."""
    if name == "table3":
        return replace(surface, F=TABLE3_STATE_FEEDBACK)
    if name == "designed":
        return designed_surface(nominal_params, surface=surface)
    raise ValueError(f"surface must be one of {SURFACES} or a SurfaceParams, got {name!r}")
