"""Controllers by name: ``make_controller("nsstc", formulation="paper", theta=4)``."""

from __future__ import annotations

from crane_gym.params import TABLE2, CraneParams

from .design import surface_preset
from .ismc import ISMC
from .lqr import LQI, LQR
from .mstc import MSTC
from .nsstc import NSSTC
from .pd import PD
from .zvd import ZVD

__all__ = ["CLASSICAL_CONTROLLERS", "CONTROLLERS", "PAPER_CONTROLLERS", "make_controller"]

#: The paper's controllers (a sliding surface each) and the classical baselines.
PAPER_CONTROLLERS = tuple(cls.NAME for cls in (ISMC, MSTC, NSSTC))
CLASSICAL_CONTROLLERS = tuple(cls.NAME for cls in (LQR, LQI, PD, ZVD))
#: Name -> controller class (names as used by ``gym.make(..., baseline=...)``).
CONTROLLERS = {cls.NAME: cls for cls in (ISMC, MSTC, NSSTC, LQR, LQI, PD, ZVD)}


def make_controller(
    name: str,
    *,
    nominal_params: CraneParams = TABLE2,
    dt: float = 0.001,
    num_envs: int = 1,
    params=None,
    **overrides,
):
    """Build a controller by name with its preset (or ``params``), applying
    ``overrides`` to any parameter field, surface fields included (``formulation=``).

    For the paper's controllers ``surface=`` also takes a preset name:
    ``"table3"`` (the default, Table 3's ``F``) or ``"designed"`` (``F`` by LQR on
    ``nominal_params``, :func:`baselines.design.designed_surface`)."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; allowed: {sorted(CONTROLLERS)}")
    cls = CONTROLLERS[name]
    p = cls.PARAMS() if params is None else params
    if isinstance(overrides.get("surface"), str):
        if name not in PAPER_CONTROLLERS:
            raise ValueError(
                f"surface= applies to the sliding-mode controllers {PAPER_CONTROLLERS}, "
                f"not {name!r}"
            )
        overrides["surface"] = surface_preset(overrides["surface"], nominal_params, p.surface)
    if overrides:
        p = p.replace(**overrides)
    return cls(p, nominal_params=nominal_params, dt=dt, num_envs=num_envs)
