"""The registered controller-loop envs, with a controller built by name.

``DPCraneResidual-v0`` and ``DPCraneTuning-v0`` name these factories as their entry
points (as strings, so ``crane_gym`` itself never imports this package). Each
builds the crane configuration from the env keywords, then the controller
``baseline`` on that crane's *nominal* model and ``dt`` (never the true plant of a
mismatched episode), then the env of :mod:`crane_gym.envs.controller_loop` or
:mod:`crane_gym.vector.controller_loop`.
"""

from __future__ import annotations

from crane_gym.config import CraneConfig
from crane_gym.envs import DPCraneEnv, DPCraneResidualEnv, DPCraneTuningEnv
from crane_gym.params import TABLE2
from crane_gym.protocols import Controller
from crane_gym.vector.controller_loop import DPCraneResidualVectorEnv, DPCraneTuningVectorEnv

from .registry import make_controller

__all__ = [
    "DEFAULT_BASELINE",
    "LOOP_KEYWORDS",
    "RESIDUAL_KEYWORDS",
    "make_residual_env",
    "make_residual_vector",
    "make_tuning_env",
    "make_tuning_vector",
]

#: The controller of a controller-loop env made without ``baseline=``.
DEFAULT_BASELINE = "nsstc"


def _controller(owner: str, baseline, controller_kwargs, config: CraneConfig, num_envs: int):
    """``baseline`` (a name or a :class:`~crane_gym.protocols.Controller`) for this crane."""
    if isinstance(baseline, Controller):
        if controller_kwargs:
            raise ValueError(
                f"{owner}: controller_kwargs apply to a controller name, not an object"
            )
        return baseline
    if not isinstance(baseline, str):
        raise ValueError(f"{owner}: baseline must be a controller name or object, got {baseline!r}")
    return make_controller(
        baseline,
        nominal_params=config.nominal_params,
        dt=config.dt,
        num_envs=num_envs,
        **dict(controller_kwargs or {}),
    )


#: The keywords of the controller-loop envs themselves (the rest are the crane's).
LOOP_KEYWORDS = ("reward", "baseline_subtracted", "observe_plant", "observe_progress")
RESIDUAL_KEYWORDS = (
    "residual", "max_offset", "max_offset_rate", "max_offset_acceleration", *LOOP_KEYWORDS,
)  # fmt: skip


def _split(env_kwargs: dict, names) -> dict:
    """Remove the env's own keywords ``names`` from ``env_kwargs``; returns them."""
    return {k: env_kwargs.pop(k) for k in names if k in env_kwargs}


def _crane(owner: str, env_kwargs: dict) -> DPCraneEnv:
    params = env_kwargs.pop("params", TABLE2)
    # Name the factory in a bad keyword's error; the env then builds its configuration once.
    CraneConfig.check_keywords(owner, set(env_kwargs) - {"render_mode"})
    return DPCraneEnv(params, **env_kwargs)


def make_residual_env(
    baseline: str | Controller = DEFAULT_BASELINE,
    residual_scale: float = 0.2,
    controller_kwargs: dict | None = None,
    **env_kwargs,
) -> DPCraneResidualEnv:
    """``DPCraneResidual-v0``: a ``DPCraneEnv(**env_kwargs)`` under ``baseline`` (a name of
    :data:`baselines.CONTROLLERS`; ``controller_kwargs`` override its parameters).
    :data:`RESIDUAL_KEYWORDS` (``residual=``, ``reward=``, ...) go to
    :class:`~crane_gym.envs.DPCraneResidualEnv`."""
    loop = _split(env_kwargs, RESIDUAL_KEYWORDS)
    crane = _crane("make_residual_env", env_kwargs)
    controller = _controller("make_residual_env", baseline, controller_kwargs, crane.config, 1)
    return DPCraneResidualEnv(crane, controller, residual_scale=residual_scale, **loop)


def make_tuning_env(
    baseline: str | Controller = DEFAULT_BASELINE,
    tunables=("theta", "gamma"),
    ranges: dict | str | None = None,
    controller_kwargs: dict | None = None,
    prior: dict | None = None,
    **env_kwargs,
) -> DPCraneTuningEnv:
    """``DPCraneTuning-v0``: a ``DPCraneEnv(**env_kwargs)`` whose ``baseline``
    controller's ``tunables`` the agent sets each step; :data:`LOOP_KEYWORDS`
    (``reward=``, ...) go to :class:`~crane_gym.envs.DPCraneTuningEnv`."""
    loop = _split(env_kwargs, LOOP_KEYWORDS)
    crane = _crane("make_tuning_env", env_kwargs)
    controller = _controller("make_tuning_env", baseline, controller_kwargs, crane.config, 1)
    return DPCraneTuningEnv(
        crane, controller, tunables=tunables, ranges=ranges, prior=prior, **loop
    )


def _vector_config(owner: str, env_kwargs: dict, own=()) -> CraneConfig:
    params = env_kwargs.get("params", TABLE2)
    first = params if not isinstance(params, (list, tuple)) else params[0]
    skip = ("params", "render_mode", "autoreset_mode", "max_episode_steps", *own)
    crane_kwargs = {k: v for k, v in env_kwargs.items() if k not in skip}
    return CraneConfig.from_named_kwargs(owner, first, crane_kwargs)


def make_residual_vector(
    num_envs: int = 1,
    baseline: str | Controller = DEFAULT_BASELINE,
    residual_scale: float = 0.2,
    controller_kwargs: dict | None = None,
    **env_kwargs,
) -> DPCraneResidualVectorEnv:
    """``vector_entry_point`` of ``DPCraneResidual-v0`` (kwargs as :func:`make_residual_env`)."""
    config = _vector_config("make_residual_vector", env_kwargs, RESIDUAL_KEYWORDS)
    controller = _controller("make_residual_vector", baseline, controller_kwargs, config, num_envs)
    return DPCraneResidualVectorEnv(
        num_envs, controller=controller, residual_scale=residual_scale, **env_kwargs
    )


def make_tuning_vector(
    num_envs: int = 1,
    baseline: str | Controller = DEFAULT_BASELINE,
    tunables=("theta", "gamma"),
    ranges: dict | str | None = None,
    controller_kwargs: dict | None = None,
    prior: dict | None = None,
    **env_kwargs,
) -> DPCraneTuningVectorEnv:
    """``vector_entry_point`` of ``DPCraneTuning-v0`` (kwargs as :func:`make_tuning_env`)."""
    config = _vector_config("make_tuning_vector", env_kwargs, LOOP_KEYWORDS)
    controller = _controller("make_tuning_vector", baseline, controller_kwargs, config, num_envs)
    return DPCraneTuningVectorEnv(
        num_envs,
        controller=controller,
        tunables=tunables,
        ranges=ranges,
        prior=prior,
        **env_kwargs,
    )
