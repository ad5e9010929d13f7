"""Controllers by name: ``make_controller("nsstc", formulation="paper", theta=4)``."""

from __future__ import annotations

from crane_gym.params import TABLE2, CraneParams

from .ismc import ISMC
from .mstc import MSTC
from .nsstc import NSSTC

__all__ = ["CONTROLLERS", "make_controller"]

#: Name -> controller class (names as used by ``gym.make(..., baseline=...)``).
CONTROLLERS = {cls.NAME: cls for cls in (ISMC, MSTC, NSSTC)}


def make_controller(
    name: str,
    *,
    nominal_params: CraneParams = TABLE2,
    dt: float = 0.001,
    num_envs: int = 1,
    params=None,
    **overrides,
):
    """Build a controller by name with its Table 3 preset (or ``params``), applying
    ``overrides`` to any parameter field, surface fields included (``formulation=``)."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; allowed: {sorted(CONTROLLERS)}")
    cls = CONTROLLERS[name]
    p = cls.PARAMS() if params is None else params
    if overrides:
        p = p.replace(**overrides)
    return cls(p, nominal_params=nominal_params, dt=dt, num_envs=num_envs)
