"""Physical parameters of the double-pendulum crane (paper Table 1/Table 2)."""

from __future__ import annotations

import math
import numbers
import sys
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

__all__ = ["TABLE2", "CraneParams", "strict_bool", "validate_positive"]


def _is_real_number(value) -> bool:
    """A real scalar: int, float, NumPy integer/float (or a 0-d array of one); never a
    bool, str, complex or None."""
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real)


def finite_real(owner: str, name: str, value) -> float:
    """``value`` as a float; ``ValueError`` naming ``owner.name`` unless it is a finite real."""
    if not _is_real_number(value):
        raise ValueError(
            f"{owner}.{name} must be a real number, got {value!r} ({type(value).__name__})"
        )
    try:
        v = float(value)
    except OverflowError as exc:  # an int beyond the float range
        raise ValueError(f"{owner}.{name} must be finite, got {value!r}") from exc
    if not math.isfinite(v):
        raise ValueError(f"{owner}.{name} must be finite, got {value!r}")
    return v


def validate_positive(owner: str, name: str, value: float, allow_zero: bool = False) -> None:
    """Raise ``ValueError`` naming ``owner.name`` unless ``value`` is finite and positive."""
    v = finite_real(owner, name, value)
    if v < 0.0 or (v == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{owner}.{name} must be {bound}, got {v}")


def strict_bool(owner: str, name: str, value) -> bool:
    """``value`` if it is a bool (or NumPy bool); ``ValueError`` naming ``owner.name``
    otherwise, so that ``"False"`` or ``0`` never silently means a flag's opposite."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{owner}.{name} must be True or False, got {value!r}")
    return bool(value)


#: Smallest relative determinant ``det M / (M11 M22 M33)`` of the mass matrix accepted:
#: the adjugate solve loses about ``log10(1/ratio)`` digits, and below ``sqrt(eps)``
#: more than half of them would be gone.
MIN_MASS_MATRIX_CONDITION = math.sqrt(sys.float_info.epsilon)


@dataclass(frozen=True)
class CraneParams:
    """Cart-hook-payload crane parameters. The defaults are the paper's Table 2.

    Friction follows eq. (7): ``F_f = a1 (tanh(b1 v) - tanh(b2 v)) + a2 tanh(b3 v) + a3 v``.
    The DC motor follows eq. (9): ``F_c = K_m/(R r_p) V - K_m K_E/(R r_p^2) v``.
    Table 2 prints ``r_p = 0.07 m/s``; the unit is metres (docs/ERRATA.md, item 2).

    Every field must be a real number (not a bool or a string), finite, positive (the
    friction coefficients may be zero), and so must every combination the equations of
    motion form from them (masses summed, multiplied by lengths and g, the mass-matrix
    products of the 3x3 solve and their inverses, ``g/L1``, ``g/L2``, the motor gains):
    a plant whose coefficients overflow or underflow raises ``ValueError`` naming the
    fields at construction, not an arithmetic error mid-episode. The mass matrix must
    also stay solvable in floating point (``MIN_MASS_MATRIX_CONDITION``).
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
        for name in self._POSITIVE + self._NON_NEGATIVE:
            value = getattr(self, name)
            validate_positive("CraneParams", name, value, allow_zero=name in self._NON_NEGATIVE)
            object.__setattr__(self, name, float(value))  # "50" never reaches the physics
        self._check_derived()

    def _derived(self):
        """``(what, fields, value)`` of every combination the physics forms, each built
        from the ones before it (as ``physics.coefficients`` and its 3x3 solve do); a
        divisor is yielded, and so checked, before the quotient is formed."""
        m_c, m_h, m_p, L1, L2, g = self.m_c, self.m_h, self.m_p, self.L1, self.L2, self.g
        M_hp = m_h + m_p
        M_chp = m_c + M_hp
        M11, M22, M33 = M_chp, M_hp * L1 * L1, m_p * L2 * L2
        masses = ("m_c", "m_h", "m_p")
        yield "M_hp = m_h + m_p", ("m_h", "m_p"), M_hp
        yield "M_chp = m_c + m_h + m_p", masses, M_chp
        yield "M_hp L1", ("m_h", "m_p", "L1"), M_hp * L1
        yield "m_p L2", ("m_p", "L2"), m_p * L2
        yield "M_hp L1^2", ("m_h", "m_p", "L1"), M22
        yield "m_p L1 L2", ("m_p", "L1", "L2"), m_p * L1 * L2
        yield "m_p L2^2", ("m_p", "L2"), M33
        yield "M_hp g L1", ("m_h", "m_p", "g", "L1"), M_hp * g * L1
        yield "m_p g L2", ("m_p", "g", "L2"), m_p * g * L2
        yield "g / L1", ("g", "L1"), g / L1
        yield "g / L2", ("g", "L2"), g / L2
        yield "M_chp M_hp L1^2", (*masses, "L1"), M11 * M22
        yield "M_chp m_p L2^2", (*masses, "L2"), M11 * M33
        yield "M_hp L1^2 m_p L2^2", ("m_h", "m_p", "L1", "L2"), M22 * M33
        yield "M_chp M_hp L1^2 m_p L2^2", (*masses, "L1", "L2"), M11 * M22 * M33
        rest_det = m_c * m_h * m_p * (L1 * L1) * (L2 * L2)  # det M(q), smallest at rest
        yield "det M at rest = m_c m_h m_p L1^2 L2^2", (*masses, "L1", "L2"), rest_det
        motor = ("K_m", "R", "r_p")
        yield "R r_p", motor[1:], self.R * self.r_p  # checked before it divides
        yield "K_m / (R r_p)", motor, self.K_m / (self.R * self.r_p)
        yield "R r_p^2", motor[1:], self.R * self.r_p * self.r_p
        damping = self.K_m * self.K_E / (self.R * self.r_p * self.r_p)
        yield "K_m K_E / (R r_p^2)", ("K_m", "K_E", "R", "r_p"), damping

    def _check_derived(self) -> None:
        for what, names, value in self._derived():
            given = ", ".join(f"{n}={getattr(self, n)!r}" for n in names)
            if not math.isfinite(value):
                raise ValueError(f"CraneParams: {given} make {what} overflow ({value})")
            if value <= 0.0 or not math.isfinite(1.0 / value):
                raise ValueError(f"CraneParams: {given} make {what} underflow ({value})")
        # det M / (M11 M22 M33) at rest, its minimum over the angles: m_c m_h / (M_chp M_hp)
        ratio = (self.m_c / self.M_chp) * (self.m_h / self.M_hp)
        if ratio < MIN_MASS_MATRIX_CONDITION:
            raise ValueError(
                f"CraneParams: m_c={self.m_c!r}, m_h={self.m_h!r}, m_p={self.m_p!r} make the "
                f"mass matrix numerically singular (det M / (M11 M22 M33) = {ratio:.3g} < "
                f"{MIN_MASS_MATRIX_CONDITION:.3g})"
            )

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
