"""Policies the benchmark can run: the paper's controllers, zero force, saved SB3 models.

A policy spec on the command line is one of

* ``nsstc``, ``mstc``, ``ismc``: a baseline from :mod:`baselines`, run on
  ``DPCrane-v0`` with ``control_period=0.001`` (one controller update per substep);
* ``zero``: zero cart force on ``DPCrane-v0``;
* a path to a saved SB3 model (``.zip``, or a folder holding ``model.zip``), optionally
  ``label=path``. The model's ``config.yml`` (written by ``agents.train``) names its
  algorithm, env id and env kwargs; its VecNormalize statistics are found next to it
  (:func:`agents.envs.find_vecnormalize`) and applied to every observation.

Trust: SB3 unpickles parts of a model zip, so loading a model can run code; load only
models you trained or trust. The statistics are read from ``vecnormalize.npz`` (plain
arrays, no unpickling) when it exists, else from the pickle with a warning
(:mod:`agents.normalization`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .checkpoints import checkpoint_problem
from .config import ALGOS, resolve_class
from .envs import find_vecnormalize
from .normalization import load_stats

__all__ = ["BASELINE_NAMES", "PolicySpec", "ZeroPolicy", "load_policy_spec"]

BASELINE_NAMES = ("nsstc", "mstc", "ismc")
BASE_ENV_ID = "DPCrane-v0"
CONTROLLER_PERIOD = 0.001  # [s] the paper's 1 kHz loop


class ZeroPolicy:
    """Always zero action (no force): the do-nothing reference."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros(1, dtype=np.float32), state


class NormalizedModel:
    """An SB3 model with its VecNormalize observation statistics applied
    (``obs_normalizer``: an :class:`agents.normalization.NormalizationStats`)."""

    def __init__(self, model, obs_normalizer=None):
        self.model = model
        self.obs_normalizer = obs_normalizer

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer.normalize_obs(obs)
        return self.model.predict(
            obs, state=state, episode_start=episode_start, deterministic=deterministic
        )


@dataclass
class PolicySpec:
    """How to build a policy and the env configuration it needs."""

    label: str
    kind: str  # "baseline" | "zero" | "model"
    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    source: str = ""
    config: dict[str, Any] = field(default_factory=dict)

    def build(self, env):
        """The policy object for ``env`` (an env made from ``env_id``/``env_kwargs``)."""
        if self.kind == "zero":
            return ZeroPolicy()
        if self.kind == "baseline":
            from baselines import ControllerPolicy

            return ControllerPolicy.from_env(env, self.source)
        return load_model(Path(self.source), self.config)

    def xi_source(self, env, policy):
        """Callable giving the current sliding variable, if a controller is in the loop."""
        from .rollout import find_controller

        ctrl = getattr(policy, "controller", None) or find_controller(env)
        if ctrl is None:
            return None
        return lambda: float(np.asarray(ctrl.xi).reshape(-1)[0])


def _model_file(path: Path) -> Path:
    return path / "model.zip" if path.is_dir() else path


#: Sub-folders of a run folder that hold models whose ``config.yml`` is the run's.
_RUN_SUBFOLDERS = ("best", "checkpoints")


def read_model_config(model_path: Path) -> dict:
    """``config.yml`` beside the model, or the run folder's for ``best/`` and
    ``checkpoints/`` models; ``{}`` if there is none."""
    model_path = Path(model_path)
    files = [model_path.with_name("config.yml")]
    if model_path.parent.name in _RUN_SUBFOLDERS:
        files.append(model_path.parent.parent / "config.yml")
    file = next((f for f in files if f.is_file()), None)
    if file is None:
        return {}
    with open(file) as fh:
        return yaml.safe_load(fh) or {}


def config_normalizes(config: dict) -> bool:
    """Whether the run that wrote ``config`` trained with VecNormalize."""
    return bool((config.get("hyperparams") or {}).get("normalize"))


def check_model_files(model_path: Path, config: dict) -> None:
    """ValueError if the model zip is broken, or if its run normalised observations
    and no statistics lie beside it."""
    problem = checkpoint_problem(model_path)
    if problem is not None:
        raise ValueError(f"cannot load SB3 model {str(model_path)!r}: {problem}")
    if find_vecnormalize(model_path) is None and config_normalizes(config):
        stem = model_path.name[:-4] if model_path.name.endswith(".zip") else model_path.name
        raise ValueError(
            f"{str(model_path)!r} was trained on normalised observations (its config.yml "
            "sets normalize) but no VecNormalize statistics lie beside it; without them "
            "it would run on raw observations. Copy the run's statistics next to it as "
            f"{stem}_vecnormalize.npz/.pkl or vecnormalize.npz/.pkl"
        )


def _load_normalizer(model_path: Path, config: dict):
    stats = find_vecnormalize(model_path)
    return None if stats is None else load_stats(stats)


def load_model(model_path: Path, config: dict):
    """Load an SB3 model (algo from ``config`` or by trying each) plus its obs stats."""
    model_path = _model_file(model_path)
    check_model_files(model_path, config)
    normalizer = _load_normalizer(model_path, config)
    algos = [config["algo"]] if config.get("algo") in ALGOS else list(ALGOS)
    model, errors = None, []
    for algo in algos:
        try:
            model = resolve_class(ALGOS[algo], "algo").load(str(model_path), device="cpu")
            break
        except Exception as exc:  # wrong algo class: try the next one
            errors.append(f"{algo}: {exc}")
    if model is None:
        raise ValueError(f"cannot load SB3 model {str(model_path)!r}: {'; '.join(errors)}")
    return NormalizedModel(model, normalizer)


def load_policy_spec(text: str, default_env: str | None = None) -> PolicySpec:
    """Parse one ``--policies`` entry (see the module docstring)."""
    label, sep, rest = text.partition("=")
    if not sep:
        label, rest = "", text
    name = rest.strip()
    if name in BASELINE_NAMES:
        return PolicySpec(
            label or name,
            "baseline",
            BASE_ENV_ID,
            {"control_period": CONTROLLER_PERIOD},
            source=name,
        )
    if name == "zero":
        return PolicySpec(label or "zero", "zero", BASE_ENV_ID, source="zero")
    path = _model_file(Path(name))
    if not path.is_file():
        raise ValueError(
            f"unknown policy {text!r}: not one of {[*BASELINE_NAMES, 'zero']} "
            f"and no saved model at {str(path)!r}"
        )
    config = read_model_config(path)
    env_id = config.get("env_id", default_env)
    if env_id is None:
        raise ValueError(f"{str(path)!r} has no config.yml naming its env; pass --model-env ENV_ID")
    check_model_files(path, config)
    algo = config.get("algo", "model")
    return PolicySpec(
        label or f"{algo}@{env_id}",
        "model",
        env_id,
        dict(config.get("env_kwargs") or {}),
        source=str(path),
        config=config,
    )
