"""Envs that run a paper controller at 1 kHz inside the step, and their factories.

* :class:`ResidualAction` (``DPCraneResidual-v0``): the agent adds a residual force.
* :class:`GainTuning` (``DPCraneTuning-v0``): the agent re-tunes theta, gamma (and
  optionally the lambdas) online.
* :class:`ObservationNoise`, :class:`ObservationDelay` and :class:`ActionRateLimit`:
  composable sensor and actuator wrappers for any of them (stack in any order).

The batched pieces they share with a vector env live in :mod:`crane_gym.wrappers.core`.
"""

from __future__ import annotations

from .actuator import ActionRateLimit
from .core import DEFAULT_RANGES, INTERNAL_NAMES, TuningSpec, internal_features, residual_force
from .loop import ControllerLoopEnv
from .residual import ResidualAction
from .sensors import ObservationDelay, ObservationNoise
from .tuning import GainTuning

__all__ = [
    "DEFAULT_RANGES",
    "ActionRateLimit",
    "INTERNAL_NAMES",
    "ControllerLoopEnv",
    "GainTuning",
    "ObservationDelay",
    "ObservationNoise",
    "ResidualAction",
    "TuningSpec",
    "internal_features",
    "make_residual_env",
    "make_tuning_env",
    "residual_force",
]


def _crane_and_controller(baseline, controller_kwargs, env_kwargs):
    from baselines import make_controller

    from ..envs.dp_crane import DPCraneEnv

    crane = DPCraneEnv(**env_kwargs)
    controller = make_controller(
        baseline, nominal_params=crane.nominal_params, dt=crane.dt, **dict(controller_kwargs or {})
    )
    return crane, controller


def make_residual_env(
    baseline: str = "nsstc",
    residual_scale: float = 0.2,
    controller_kwargs: dict | None = None,
    **env_kwargs,
) -> ResidualAction:
    """``DPCraneResidual-v0``: a ``DPCraneEnv(**env_kwargs)`` under ``baseline``
    (``"nsstc"``, ``"mstc"`` or ``"ismc"``, built with the env's nominal model;
    ``controller_kwargs`` override its Table 3 parameters, e.g. ``formulation=``)."""
    crane, controller = _crane_and_controller(baseline, controller_kwargs, env_kwargs)
    return ResidualAction(crane, controller, residual_scale=residual_scale)


def make_tuning_env(
    baseline: str = "nsstc",
    tunables=("theta", "gamma"),
    ranges: dict | None = None,
    controller_kwargs: dict | None = None,
    **env_kwargs,
) -> GainTuning:
    """``DPCraneTuning-v0``: a ``DPCraneEnv(**env_kwargs)`` whose ``baseline``
    controller's ``tunables`` the agent sets each step (see :class:`GainTuning`)."""
    crane, controller = _crane_and_controller(baseline, controller_kwargs, env_kwargs)
    return GainTuning(crane, controller, tunables=tunables, ranges=ranges)
