"""Parameters of the classical baselines (LQR, LQI, PD, ZVD) and their presets.

Each is a frozen dataclass whose fields are validated at construction (bad values
raise ``ValueError`` naming the field) and copied with ``replace(**changes)``.
Everything a controller derives from them (gains, poles, shaper) is designed once
on the nominal model the controller is given (``baselines.design``).

Weights follow Bryson's rule: ``R = 1 / (250 N)^2`` makes the full actuator force
as costly as a unit error in a state whose weight is 1, i.e. a 1 m position error
or 1 m/s of speed; the sway weights 10 (angles) and 1 (rates) ask for about
0.3 rad and 1 rad/s of sway per 250 N.
"""

from __future__ import annotations

from dataclasses import dataclass

from crane_gym.actuator import DEFAULT_MAX_FORCE
from crane_gym.params import validate_positive

from .params import Params, vector6

__all__ = [
    "DEFAULT_LQI",
    "DEFAULT_LQR",
    "DEFAULT_PD",
    "DEFAULT_ZVD",
    "DESIGNED_SURFACE_WEIGHTS",
    "LQIParams",
    "LQRParams",
    "PDParams",
    "ZVDParams",
]

#: Bryson weights of the error ``e = X - X^d`` ``[x, x', th_h, th_h', th_p, th_p']``.
BRYSON_Q = (1.0, 1.0, 10.0, 1.0, 10.0, 1.0)
#: ``1 / (250 N)^2``.
BRYSON_R = 1.0 / DEFAULT_MAX_FORCE**2


def _validate_weights(params) -> None:
    owner = type(params).__name__
    object.__setattr__(params, "Q", vector6(owner, "Q", params.Q, nonnegative=True))
    validate_positive(owner, "R", params.R)


@dataclass(frozen=True)
class LQRParams(Params):
    """Infinite-horizon LQR on the nominal linearisation ``e' = A_lin e + B0 u``,
    minimising ``integral(e^T diag(Q) e + R u^2) dt``.

    ``Q``: six weights >= 0 on ``e = X - X^d`` [1/m^2, s^2/m^2, 1/rad^2, s^2/rad^2,
    ...]; ``Q[0] > 0`` is needed (the position is a marginal mode). ``R`` > 0 [1/N^2].
    """

    Q: tuple = BRYSON_Q
    R: float = BRYSON_R

    def __post_init__(self) -> None:
        _validate_weights(self)


@dataclass(frozen=True)
class LQIParams(Params):
    """LQR with integral action on the cart position error ``q = integral(x - x_d) dt``:
    the weights of the augmented state ``[e, q]`` are ``Q``, then ``integral_weight``
    [1/(m^2 s^2)]; ``R`` as :class:`LQRParams`.

    ``max_force`` [N] is the actuator limit the controller assumes: it saturates its
    force there and integrates conditionally (anti-windup, see :class:`~baselines.LQI`).
    Give the env's limit when it is not the default 250 N
    (``controller_kwargs={"max_force": ...}``); in voltage mode it is a force bound
    of the controller's own. ``bumpless_start``: see :class:`~baselines.LQI`.
    """

    Q: tuple = (3.0, 3.0, 10.0, 1.0, 10.0, 1.0)
    integral_weight: float = 3.0
    R: float = BRYSON_R
    max_force: float = DEFAULT_MAX_FORCE
    bumpless_start: bool = True

    def __post_init__(self) -> None:
        _validate_weights(self)
        validate_positive("LQIParams", "integral_weight", self.integral_weight)
        validate_positive("LQIParams", "max_force", self.max_force)
        if not isinstance(self.bumpless_start, bool):
            raise ValueError(
                f"LQIParams.bumpless_start must be a bool, got {self.bumpless_start!r}"
            )


@dataclass(frozen=True)
class PDParams(Params):
    """Cart PD ``u = -kp (x - x_d) - kd (x' - x_d')``, no sway feedback.

    Defaults ``kp = 200`` N/m, ``kd = 200`` N s/m: a 1 m step asks 200 N (inside the
    250 N limit) and the cart mode is well damped (pole list: :class:`~baselines.PD`).
    """

    kp: float = 200.0
    kd: float = 200.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        validate_positive(owner, "kp", self.kp)
        validate_positive(owner, "kd", self.kd, allow_zero=True)


@dataclass(frozen=True)
class ZVDParams(PDParams):
    """The cart PD loop (:class:`PDParams` gains) that tracks the ZVD-shaped reference;
    the shaper is designed from this loop's modes (see :class:`~baselines.ZVD`)."""


#: Named presets.
DEFAULT_LQR = LQRParams()
DEFAULT_LQI = LQIParams()
DEFAULT_PD = PDParams()
DEFAULT_ZVD = ZVDParams()
#: LQR weights of the designed sliding surface (``make_controller(..., surface="designed")``):
#: the ``lqr`` preset's, so that on the surface the error moves as under that LQR.
DESIGNED_SURFACE_WEIGHTS = DEFAULT_LQR
