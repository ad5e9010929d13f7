"""Number and table formatting shared by the report's sections."""

from __future__ import annotations

import math

import numpy as np

from .claims import Claim
from .runs import LABELS

__all__ = ["eig_text", "fmt", "measured_text", "secs", "table", "verdict"]


def fmt(v: float, digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "never"
    if abs(v) >= 10**digits:
        return f"{v:.0f}"
    return f"{v:.{digits}g}"


def secs(v: float) -> str:
    return "never" if math.isinf(v) else f"{fmt(v)} s"


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def eig_text(values: np.ndarray) -> str:
    parts = []
    for v in sorted(values, key=lambda z: (z.real, z.imag)):
        re = round(float(v.real), 3) + 0.0  # no "-0.000"
        if abs(v.imag) < 1e-9:
            parts.append(f"{re:.3f}")
        elif v.imag > 0:
            parts.append(f"{re:.3f} ± {v.imag:.3f}j")
    return ", ".join(parts)


def verdict(ok: bool, seed_hits: int | None, n_seeds: int) -> str:
    base = "**holds**" if ok else "**does not hold**"
    if seed_hits is None:
        return base
    return f"{base} (other seeds: {seed_hits}/{n_seeds})"


def measured_text(claim: Claim) -> str:
    def one(v, group):
        return fmt(v, group.digits) + ("" if math.isinf(v) else group.unit)

    groups = []
    for group in claim.measured:
        text = ", ".join(f"{LABELS[n]} {one(v, group)}" for n, v in group.values.items())
        groups.append(f"{group.label}: {text}" if group.label else text)
    return "; ".join(groups)
