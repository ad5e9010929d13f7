"""Physical parameters of the double-pendulum crane (paper Table 1/Table 2)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

__all__ = ["TABLE2", "CraneParams", "validate_positive"]


def finite_real(owner: str, name: str, value) -> float:
    """``value`` as a float; ``ValueError`` naming ``owner.name`` unless it is a finite real."""
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{owner}.{name} must be a real number, got {value!r}") from exc
    if not math.isfinite(v):
        raise ValueError(f"{owner}.{name} must be finite, got {value!r}")
    return v


def validate_positive(owner: str, name: str, value: float, allow_zero: bool = False) -> None:
    """Raise ``ValueError`` naming ``owner.name`` unless ``value`` is finite and positive."""
    v = finite_real(owner, name, value)
    if v < 0.0 or (v == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{owner}.{name} must be {bound}, got {v}")


@dataclass(frozen=True)
class CraneParams:
    """Cart-hook-payload crane parameters. The defaults are the paper's Table 2.

    Friction follows eq. (7): ``F_f = a1 (tanh(b1 v) - tanh(b2 v)) + a2 tanh(b3 v) + a3 v``.
    The DC motor follows eq. (9): ``F_c = K_m/(R r_p) V - K_m K_E/(R r_p^2) v``.
    Table 2 prints ``r_p = 0.07 m/s``; the unit is metres (ERRATA item 2).
    """

    m_c: float = 50.0  # cart mass [kg]
    m_h: float = 12.0  # hook mass [kg]
    m_p: float = 4.5  # payload mass [kg]
    L1: float = 3.0  # cart-hook rope length [m]
    L2: float = 0.3  # hook-payload rope length [m]
    g: float = 9.8  # gravity [m/s^2]
    alpha1: float = 3.9  # Stribeck friction amplitude [N]
    alpha2: float = 2.2  # Coulomb friction amplitude [N]
    alpha3: float = 0.15  # viscous friction [N s/m]
    beta1: float = 50.0  # Stribeck sharpness [s/m]
    beta2: float = 0.9  # Stribeck decay [s/m]
    beta3: float = 70.0  # Coulomb sharpness [s/m]
    K_m: float = 0.24  # motor torque constant [N m/A]
    K_E: float = 0.24  # motor back-EMF constant [V s/rad]
    R: float = 3.35  # motor resistance [ohm]
    r_p: float = 0.07  # pulley radius [m]

    _POSITIVE = ("m_c", "m_h", "m_p", "L1", "L2", "g", "K_m", "K_E", "R", "r_p")
    _NON_NEGATIVE = ("alpha1", "alpha2", "alpha3", "beta1", "beta2", "beta3")

    def __post_init__(self) -> None:
        for name in self._POSITIVE:
            validate_positive("CraneParams", name, getattr(self, name))
        for name in self._NON_NEGATIVE:
            validate_positive("CraneParams", name, getattr(self, name), allow_zero=True)

    # Derived quantities -------------------------------------------------
    @property
    def M_hp(self) -> float:
        """Hook plus payload mass ``m_h + m_p``."""
        return self.m_h + self.m_p

    @property
    def M_chp(self) -> float:
        """Total mass ``m_c + m_h + m_p``."""
        return self.m_c + self.m_h + self.m_p

    @property
    def voltage_gain(self) -> float:
        """Force per volt in eq. (9): ``K_m / (R r_p)`` [N/V]."""
        return self.K_m / (self.R * self.r_p)

    @property
    def back_emf_damping(self) -> float:
        """Velocity damping in eq. (9): ``K_m K_E / (R r_p^2)`` [N s/m]."""
        return self.K_m * self.K_E / (self.R * self.r_p**2)

    def without_friction(self) -> CraneParams:
        """A copy with every friction coefficient set to zero."""
        return replace(self, alpha1=0.0, alpha2=0.0, alpha3=0.0)

    def replace(self, **changes: float) -> CraneParams:
        """A validated copy with ``changes`` applied."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"CraneParams has no field(s) {sorted(unknown)}")
        return replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


#: The paper's Table 2, the default plant.
TABLE2 = CraneParams()
