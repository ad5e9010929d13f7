"""Design parameters of the paper's controllers, with Table 3 as the named presets.

Every place where the paper is ambiguous (``docs/ERRATA.md`` items 4-9) is a
field here, with the reading this project takes as its default:

* ERRATA 4: Table 3's ``G`` row is the surface vector ``Gamma`` of eq. (11).
* ERRATA 5: ``formulation="linearized"`` (default) takes ``A`` as the Jacobian of the
  nominal drift at the target equilibrium and ``G`` as the nonlinear remainder, so
  ``A - B F`` is Hurwitz with Table 3's ``F``. ``formulation="paper"`` takes ``A`` as
  the integrator chain printed in eq. (10); that loop diverges (docs/REPRODUCTION.md).
* ERRATA 6: NSSTC exponents ``y = (theta-1)/theta`` and ``M = (theta-2)/theta``; theta
  is not given, the default is 3 (see :class:`NSSTCParams`).
* ERRATA 7: Table 3's ``gamma = -50`` is used as the decaying factor ``exp(-|gamma| t)``.
* ERRATA 8: ISMC's ``k`` and ``eta`` are not given; see :class:`ISMCParams`.
* ERRATA 9: eq. (22)'s ``(GB)^-1`` is ``(Gamma B)^-1``; eq. (47)'s ``GB[...]`` is read
  the same way, so all three controllers put ``xi' = v + phi`` with the same ``v`` units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from crane_gym.params import validate_positive

__all__ = [
    "FORMULATIONS",
    "TABLE3_GAMMA",
    "TABLE3_ISMC",
    "TABLE3_MSTC",
    "TABLE3_NSSTC",
    "TABLE3_STATE_FEEDBACK",
    "TABLE3_SURFACE",
    "ISMCParams",
    "MSTCParams",
    "NSSTCParams",
    "SurfaceParams",
]

#: Table 3, "G" row: the sliding-surface vector Gamma of eq. (11) (ERRATA 4).
TABLE3_GAMMA = (950.0, 480.0, 2150.0, 2250.0, -1950.0, -1200.0)
#: Table 3, "F" row: the state feedback of eq. (16).
TABLE3_STATE_FEEDBACK = (105.0, 190.0, -2000.0, -815.0, 55.0, 60.0)
#: The two readings of eq. (10)'s drift matrix A (ERRATA 5).
FORMULATIONS = ("linearized", "paper")


def vector6(owner: str, name: str, value, nonnegative: bool = False) -> tuple[float, ...]:
    """``value`` as 6 floats; ``ValueError`` naming ``owner.name`` unless they are
    finite (and ``>= 0`` if ``nonnegative``)."""
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    if arr.shape != (6,) or not np.isfinite(arr).all():
        raise ValueError(f"{owner}.{name} must be 6 finite numbers, got {value!r}")
    if nonnegative and (arr < 0.0).any():
        raise ValueError(f"{owner}.{name} must be >= 0 in every component, got {value!r}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class SurfaceParams:
    """The integral sliding surface (eq. 11) and the equivalent control (eq. 16).

    ``formulation`` selects the drift matrix ``A`` (ERRATA 5):

    * ``"linearized"`` (default): ``A = A_lin``, the Jacobian of the nominal,
      friction-free drift at the target equilibrium (``physics.linearize``);
      ``G(X) = f(X) - A_lin e`` is the nonlinear remainder, the surface integral
      uses ``Gamma (A_lin - B(X) F) e`` and ``u_eq = -(Gamma B)^-1 Gamma G - F e``.
      On the surface the error obeys ``e' ~ (A_lin - B0 F) e``, which is Hurwitz.
    * ``"paper"``: ``A`` is the integrator chain printed in eq. (10) and ``G`` is
      ``[0, g1, 0, g2, 0, g3]``, as literally written. ``A - B0 F`` then keeps a
      double eigenvalue at 0 and the closed loop diverges.

    ``min_gamma_b`` guards ``(Gamma B(X))^-1``: a surface whose ``|Gamma B0|`` at rest
    is below it is rejected with ``ValueError``; at run time ``|Gamma B(X)|`` is
    floored at it, keeping the sign, and the instance is flagged in
    ``controller.singular`` (documented fallback, never met on the paper's cases).

    ``blend_force_limit`` (default off) holds the ``surface_blend`` back wherever it
    would raise the commanded force above the larger of the episode's peak so far and
    the force without any blend: the blend applied is the largest value in
    ``[0, surface_blend]`` that keeps ``|u|`` there (``u`` is linear in the blend). The
    blend then never takes the force past that bound, whatever the start (the force
    without the blend may still pass the peak, as under NSSTC alone); off, the blend is
    applied as set.
    """

    Gamma: tuple[float, ...] = TABLE3_GAMMA
    F: tuple[float, ...] = TABLE3_STATE_FEEDBACK
    formulation: str = "linearized"
    min_gamma_b: float = 0.05
    blend_force_limit: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "Gamma", vector6("SurfaceParams", "Gamma", self.Gamma))
        object.__setattr__(self, "F", vector6("SurfaceParams", "F", self.F))
        if self.formulation not in FORMULATIONS:
            raise ValueError(
                f"SurfaceParams.formulation must be one of {FORMULATIONS}, got {self.formulation!r}"
            )
        validate_positive("SurfaceParams", "min_gamma_b", self.min_gamma_b)
        if not isinstance(self.blend_force_limit, bool):
            raise ValueError(
                f"SurfaceParams.blend_force_limit must be True or False, "
                f"got {self.blend_force_limit!r}"
            )


#: Table 3's surface (shared by MSTC-ISM and NSSTC-ISM, and used for ISMC too).
TABLE3_SURFACE = SurfaceParams()


class Params:
    """Shared validation and ``replace`` of the controller parameter dataclasses."""

    #: Fields that must be finite and >= 0.
    _NON_NEGATIVE: tuple[str, ...] = ()

    def _validate(self) -> None:
        for name in self._NON_NEGATIVE:
            validate_positive(type(self).__name__, name, getattr(self, name), allow_zero=True)

    def _check_names(self, changes, allowed: set[str]) -> None:
        unknown = set(changes) - allowed
        if unknown:
            raise ValueError(
                f"{type(self).__name__} has no field(s) {sorted(unknown)}; "
                f"allowed: {sorted(allowed)}"
            )

    def replace(self, **changes):
        """A validated copy with ``changes``."""
        self._check_names(changes, {f.name for f in fields(self)})
        return replace(self, **changes)


class _GainParams(Params):
    """The paper's controllers: a sliding surface and their switching gains.

    ``surface_blend`` (sigma in ``[0, 1]``, default 0) schedules the state feedback of
    eq. (16) between the surface's ``F`` (Table 3's) and the LQR-designed one:
    ``F(sigma) = (1 - sigma) F + sigma F_designed``
    (:class:`~baselines.sliding_mode.SlidingModeController`).
    """

    def _validate(self) -> None:
        if not isinstance(self.surface, SurfaceParams):
            raise ValueError(
                f"{type(self).__name__}.surface must be a SurfaceParams, got {self.surface!r}"
            )
        super()._validate()
        validate_blend(f"{type(self).__name__}.surface_blend", self.surface_blend)

    def replace(self, **changes):
        """A validated copy with ``changes``; surface fields may be given directly too."""
        own = {f.name for f in fields(self)}
        surface_names = {f.name for f in fields(SurfaceParams)}
        self._check_names(changes, own | surface_names)
        surface_changes = {k: changes.pop(k) for k in list(changes) if k in surface_names}
        if surface_changes:
            changes["surface"] = replace(changes.get("surface", self.surface), **surface_changes)
        return replace(self, **changes)


@dataclass(frozen=True)
class ISMCParams(_GainParams):
    """Classical ISMC with the exponential reaching law, eq. (47).

    ``F_c = u_eq - (Gamma B)^-1 [k xi + eta sgn(xi)]`` (ERRATA 9 reading of ``GB``).
    The paper gives neither gain (ERRATA 8). Defaults: ``k = 30`` equals the linear
    gain ``lambda2`` of MSTC-ISM, so the three controllers share one linear rate on
    ``xi``; ``eta = 30`` equals ``lambda1`` and exceeds ``|Gamma B0| max|d(t)| = 27``,
    the bound of the paper's matched disturbance seen on the surface.
    """

    surface: SurfaceParams = field(default_factory=SurfaceParams)
    k: float = 30.0
    eta: float = 30.0
    surface_blend: float = 0.0

    _NON_NEGATIVE = ("k", "eta")

    def __post_init__(self) -> None:
        self._validate()


@dataclass(frozen=True)
class MSTCParams(_GainParams):
    """MSTC-ISM, eqs. (11), (16), (20); Table 3 gains.

    ``u_sw = (Gamma B)^-1 [-lambda1 |xi|^(1/2) sgn xi - lambda2 xi + w]`` with
    ``w' = -lambda3 sgn xi - lambda4 xi``.
    """

    surface: SurfaceParams = field(default_factory=SurfaceParams)
    lambda1: float = 30.0
    lambda2: float = 30.0
    lambda3: float = 20.0
    lambda4: float = 5.0
    surface_blend: float = 0.0

    _NON_NEGATIVE = ("lambda1", "lambda2", "lambda3", "lambda4")

    def __post_init__(self) -> None:
        self._validate()


@dataclass(frozen=True)
class NSSTCParams(_GainParams):
    """NSSTC-ISM, eqs. (11), (16), (21), (22); Table 3 gains.

    ``u_sw = (Gamma B)^-1 [-lambda1 |xi|^y sgn xi - lambda2 xi exp(-|gamma| t) + w]``
    with ``w' = -lambda3 |xi|^M sgn xi - lambda4 xi``, ``y = (theta-1)/theta``,
    ``M = (theta-2)/theta`` (ERRATA 6), ``t`` the controller clock since reset.

    * ``gamma``: Table 3 prints -50 while the text calls it positive; the factor is
      always ``exp(-|gamma| t)`` (ERRATA 7), so 50 and -50 mean the same.
    * ``theta`` (>= 2, not given in the paper): default 3. It is the smallest
      integer for which ``M > 0``, i.e. ``w'`` is continuous in ``xi`` (the
      "smooth" of NSSTC: theta = 2 is the classical discontinuous STC integral),
      while ``y = 2/3`` stays well below 1 so the ``lambda1`` term keeps its
      finite-time character. The sweep in docs/REPRODUCTION.md shows its effect.
    """

    surface: SurfaceParams = field(default_factory=SurfaceParams)
    lambda1: float = 30.0
    lambda2: float = 30.0
    lambda3: float = 20.0
    lambda4: float = 5.0
    gamma: float = 50.0
    theta: float = 3.0
    surface_blend: float = 0.0

    _NON_NEGATIVE = ("lambda1", "lambda2", "lambda3", "lambda4")

    def __post_init__(self) -> None:
        self._validate()
        g = float(self.gamma)
        if not math.isfinite(g):
            raise ValueError(f"NSSTCParams.gamma must be finite, got {self.gamma!r}")
        validate_theta("NSSTCParams.theta", self.theta)


def validate_blend(name: str, blend) -> np.ndarray:
    """``blend`` as a float array; ``ValueError`` unless every value is in ``[0, 1]``."""
    arr = np.asarray(blend, dtype=np.float64)
    if not np.isfinite(arr).all() or (arr < 0.0).any() or (arr > 1.0).any():
        raise ValueError(f"{name} must be in [0, 1], got {blend!r}")
    return arr


def validate_theta(name: str, theta) -> np.ndarray:
    """``theta`` as a float array; ``ValueError`` unless every value is finite and >= 2."""
    arr = np.asarray(theta, dtype=np.float64)
    if not np.isfinite(arr).all() or (arr < 2.0).any():
        raise ValueError(f"{name} must be finite and >= 2 (ERRATA 6), got {theta!r}")
    return arr


#: Table 3 presets (with the documented choices for what Table 3 leaves out).
TABLE3_ISMC = ISMCParams()
TABLE3_MSTC = MSTCParams()
TABLE3_NSSTC = NSSTCParams()
