"""``python -m baselines``: the gains, poles and shapers of the classical presets and
of the designed sliding surface on Table 2 (the numbers their docstrings quote)."""

from __future__ import annotations

import numpy as np

from crane_gym import physics
from crane_gym.params import TABLE2, CraneParams

from .design import designed_surface
from .registry import CLASSICAL_CONTROLLERS, make_controller


def _fmt(values, digits: int = 4) -> str:
    values = np.asarray(values)
    if np.iscomplexobj(values):
        upper = [s for s in values if s.imag >= 0.0]  # one of each conjugate pair
        return ", ".join(
            f"{s.real:.{digits}g}" + (f" +- {s.imag:.{digits}g}j" if s.imag > 0 else "")
            for s in upper
        )
    return "[" + ", ".join(f"{v:.{digits}g}" for v in values) + "]"


def design_report(nominal_params: CraneParams = TABLE2, dt: float = 0.001) -> str:
    """The gains, poles and shaper every classical preset and the designed surface get
    on ``nominal_params`` (the numbers the docstrings quote): ``python -m baselines``."""
    lines = []
    for name in CLASSICAL_CONTROLLERS:
        c = make_controller(name, nominal_params=nominal_params, dt=dt)
        lines.append(f"{name}: K = {_fmt(c.K)}")
        if hasattr(c, "integral_gain"):
            lines.append(f"{name}: k_i = {c.integral_gain:.4g}")
        lines.append(f"{name}: poles {_fmt(c.poles)}")
        if hasattr(c, "modes"):
            for m in c.modes:
                lines.append(
                    f"{name}: mode omega = {m.frequency:.4g} rad/s, zeta = {m.damping:.3g}"
                )
            lines.append(f"{name}: impulse times [s] {_fmt(c.impulse_times)}")
            lines.append(f"{name}: amplitudes {_fmt(c.impulse_amplitudes)}")
    surface = designed_surface(nominal_params)
    A_lin, B0 = physics.linearize(nominal_params)
    eig = np.sort_complex(np.linalg.eigvals(A_lin - np.outer(B0, surface.F)))
    lines.append(f"designed surface: F = {_fmt(surface.F)}")
    lines.append(f"designed surface: eig(A_lin - B0 F) {_fmt(eig)}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(design_report())
