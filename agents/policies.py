"""Policies the benchmark can run: the paper's controllers, zero force, saved SB3 models.

A policy spec on the command line is one of

* a name of :data:`baselines.CONTROLLERS` (``nsstc``, ``mstc``, ``ismc``, ...): that
  controller inside ``DPCraneResidual-v0`` (``baseline=name``) with a zero residual,
  so it computes the force at every 1 ms physics substep of each 10 ms env step, on
  the crane's nominal model;
* ``name@file.yml``: the same controller with the parameters of a baseline file
  (:func:`read_baseline_file`: ``baseline``, ``controller_kwargs`` and optional
  ``env_kwargs``, e.g. tuned gains);
* ``zero``: zero cart force on ``DPCrane-v0``;
* ``prior@MODEL``: the zero action in a saved model's env, whose ``prior=`` schedule
  (a tuning env's, ``crane_gym.envs.features.SchedulePrior``) then plays alone: what
  the model's residual adds is its difference to this;
* a path to a saved SB3 model (``.zip``, or a folder holding ``model.zip``). The
  model's ``config.yml`` (written by ``agents.train``) names its algorithm, env id
  and env kwargs; its VecNormalize statistics are found next to it
  (:func:`agents.envs.find_vecnormalize`) and applied to every observation.

Any of them may be prefixed ``label=``. A model's policy network is evaluated in
float64 (:func:`float64_policy`), so its actions do not depend on how many
observations are evaluated together: float32 matrix products round differently for
a batch of one and a batch of many, which would make the benchmark's vector and
scalar paths disagree at about 1e-6 in the actions.

Trust: SB3 unpickles parts of a model zip, so loading a model can run code; load only
models you trained or trust. The statistics are read from ``vecnormalize.npz`` (plain
arrays, no unpickling) when it exists, else from the pickle with a warning
(:mod:`agents.normalization`).
"""

from __future__ import annotations

import copy
import difflib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .checkpoints import checkpoint_problem
from .config import ALGOS, resolve_class
from .envs import find_vecnormalize
from .normalization import load_stats

__all__ = [
    "BASELINE_ENV_ID",
    "BASELINE_FILE_KEYS",
    "SCENARIO_FIELD",
    "PolicySpec",
    "ScenarioPolicy",
    "ZeroPolicy",
    "baseline_names",
    "batch_predictor",
    "float64_policy",
    "is_scenario_policy",
    "load_policy_spec",
    "load_scenario_policy",
    "read_baseline_file",
]

#: The env a baseline runs in: the controller at every substep, under a zero residual.
BASELINE_ENV_ID = "DPCraneResidual-v0"
ZERO_ENV_ID = "DPCrane-v0"
#: The keys of a baseline file (``name@file.yml``); only ``controller_kwargs`` is required.
BASELINE_FILE_KEYS = ("baseline", "controller_kwargs", "env_kwargs")

#: Env keywords a baseline file may not set: they define the policy or the scenario.
_POLICY_KEYWORDS = ("baseline", "controller_kwargs", "scenario")


def baseline_names() -> list[str]:
    """The controller names a policy spec accepts (``baselines.CONTROLLERS``)."""
    from baselines import CONTROLLERS

    return sorted(CONTROLLERS)


class ZeroPolicy:
    """Always zero action: no force on ``DPCrane-v0``, the controller alone in
    ``DPCraneResidual-v0``, the prior alone in a tuning env with ``prior=``."""

    def __init__(self, action_size: int = 1):
        self.action_size = int(action_size)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Zeros of one action, or of one per row of a batch of observations."""
        batch = np.shape(observation)[:-1] if np.ndim(observation) > 1 else ()
        return np.zeros((*batch, self.action_size), dtype=np.float32), state


def _to_float64(module, args):
    import torch  # loaded with the model already; not at import (the report needs none)

    return tuple(a.double() if isinstance(a, torch.Tensor) and a.is_floating_point() else a
                 for a in args)  # fmt: skip


def float64_policy(policy):
    """A float64 copy of an SB3 policy network (the saved one is not changed).

    SB3 casts observations to float32 before the network; a forward pre-hook on each
    module holding parameters casts its inputs back to float64. Row ``i`` of a batch
    then equals the same observation evaluated alone to about 1e-16 (float32 matrix
    products differ by about 1e-6 between batch sizes).
    """
    double = copy.deepcopy(policy).double()
    for module in double.modules():
        if next(module.parameters(recurse=False), None) is not None:
            module.register_forward_pre_hook(_to_float64)
    return double


class NormalizedModel:
    """An SB3 model with its VecNormalize observation statistics applied
    (``obs_normalizer``: an :class:`agents.normalization.NormalizationStats`); it
    predicts with :func:`float64_policy` of the model's policy."""

    def __init__(self, model, obs_normalizer=None):
        self.model = model
        self.obs_normalizer = obs_normalizer
        self.policy = float64_policy(model.policy)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer.normalize_obs(obs)
        return self.policy.predict(
            obs, state=state, episode_start=episode_start, deterministic=deterministic
        )


@dataclass
class PolicySpec:
    """How to build a policy and the env configuration it needs."""

    label: str
    kind: str  # "baseline" | "zero" | "prior" | "model"
    env_id: str
    env_kwargs: dict = field(default_factory=dict)
    source: str = ""
    config: dict[str, Any] = field(default_factory=dict)

    def build(self):
        """The policy (SB3's ``predict``): the saved model, else :class:`ZeroPolicy` (a
        baseline's controller runs inside its env)."""
        if self.kind == "model":
            return load_model(Path(self.source), self.config)
        if self.kind == "prior":
            import gymnasium as gym

            env = gym.make(self.env_id, **self.env_kwargs)
            size = env.action_space.shape[0]
            env.close()
            return ZeroPolicy(size)
        return ZeroPolicy()


def batch_predictor(policy) -> Callable[[np.ndarray], np.ndarray] | None:
    """``obs (N, ...) -> actions (N, ...)`` of ``policy``, deterministic; ``None`` for
    :class:`ZeroPolicy` (zero actions)."""
    if isinstance(policy, ZeroPolicy):
        return None
    return lambda obs: policy.predict(obs, deterministic=True)[0]


def model_file(path: Path) -> Path:
    """``path``, or the ``model.zip`` in it if it is a folder."""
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
    model_path = model_file(model_path)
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


# Baselines ---------------------------------------------------------------------------
def _mapping(owner: str, key: str, value) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise ValueError(f"{owner}: {key} must be a mapping of names to values, got {value!r}")
    return dict(value)


def read_baseline_file(path: str | Path, name: str) -> tuple[dict, dict]:
    """``(controller_kwargs, env_kwargs)`` of baseline ``name`` from a YAML file holding
    ``{"baseline": name, "controller_kwargs": {...}, "env_kwargs": {...}}``
    (``baseline`` and ``env_kwargs`` optional; ``baseline``, if given, must be
    ``name``). Other keys are a record (a tuned preset's study, costs, seeds) and are
    not read, but one that looks like a misspelt key, or env kwargs that would change
    the policy or the scenario, is a ValueError. The suite's one reader of preset
    files (``agents.tuning.load_preset`` uses it)."""
    owner = f"baseline file {str(path)!r}"
    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"cannot read {owner}: {exc}") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"{owner} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{owner} must hold a mapping with keys {list(BASELINE_FILE_KEYS)}")
    extra = sorted(set(map(str, data)) - set(BASELINE_FILE_KEYS))
    typos = [k for k in extra if difflib.get_close_matches(k, BASELINE_FILE_KEYS, cutoff=0.75)]
    if typos:
        raise ValueError(
            f"{owner}: unknown key(s) {typos} (a misspelt {list(BASELINE_FILE_KEYS)}?)"
        )
    if "controller_kwargs" not in data:
        raise ValueError(f"{owner} has no controller_kwargs")
    if data.get("baseline", name) != name:
        raise ValueError(f"{owner} is for baseline {data['baseline']!r}, not {name!r}")
    controller_kwargs = _mapping(owner, "controller_kwargs", data["controller_kwargs"])
    env_kwargs = _mapping(owner, "env_kwargs", data.get("env_kwargs"))
    reserved = sorted(set(env_kwargs) & set(_POLICY_KEYWORDS))
    if reserved:
        raise ValueError(f"{owner}: env_kwargs may not set {reserved}")
    return controller_kwargs, env_kwargs


def _check_controller_kwargs(name: str, controller_kwargs: dict, source: str) -> None:
    from baselines import make_controller

    try:
        make_controller(name, **controller_kwargs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"controller_kwargs of {source!r}: {exc}") from None


def _baseline_spec(label: str, text: str) -> PolicySpec | None:
    """The spec of ``name`` or ``name@file.yml``; ``None`` if ``text`` names no controller."""
    name, at, path = text.partition("@")
    if name not in baseline_names():
        return None
    controller_kwargs, env_kwargs = read_baseline_file(path, name) if at else ({}, {})
    _check_controller_kwargs(name, controller_kwargs, text)
    kwargs = {**env_kwargs, "baseline": name}
    if controller_kwargs:
        kwargs["controller_kwargs"] = controller_kwargs
    default_label = f"{name}@{Path(path).stem}" if at else name
    return PolicySpec(label or default_label, "baseline", BASELINE_ENV_ID, kwargs, source=text)


def load_policy_spec(text: str, default_env: str | None = None) -> PolicySpec:
    """Parse one ``--policies`` entry (see the module docstring)."""
    label, sep, rest = text.partition("=")
    if not sep:
        label, rest = "", text
    name = rest.strip()
    baseline = _baseline_spec(label, name)
    if baseline is not None:
        return baseline
    if name == "zero":
        return PolicySpec(label or "zero", "zero", ZERO_ENV_ID, source="zero")
    if name.startswith(PRIOR_PREFIX):
        return _prior_spec(label, name)
    path = model_file(Path(name))
    if not path.is_file():
        raise ValueError(
            f"unknown policy {text!r}: not one of {[*baseline_names(), 'zero']} "
            "(optionally name@file.yml) and no saved model at "
            f"{str(path)!r}"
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


#: ``prior@MODEL``: the zero action in the model's env (its prior alone).
PRIOR_PREFIX = "prior@"


def prior_model(name: str) -> tuple[Path, dict]:
    """The saved model of ``prior@MODEL`` and its ``config.yml``, which must give the
    env and its ``prior``."""
    path = model_file(Path(name[len(PRIOR_PREFIX) :]))
    if not path.is_file():
        raise ValueError(f"{name!r}: no saved model at {str(path)!r}")
    config = read_model_config(path)
    if "prior" not in (config.get("env_kwargs") or {}) or not config.get("env_id"):
        raise ValueError(f"{name!r}: the model's config.yml has no env_id and env prior")
    return path, config


def _prior_spec(label: str, name: str) -> PolicySpec:
    _, config = prior_model(name)
    env_kwargs = dict(config["env_kwargs"])
    return PolicySpec(label or "prior", "prior", config["env_id"], env_kwargs, source=name)


#: A policy file path holding this is resolved per scenario (``agents/tuned/{scenario}/...``).
SCENARIO_FIELD = "{scenario}"


@dataclass
class ScenarioPolicy:
    """A policy whose baseline file depends on the scenario (:data:`SCENARIO_FIELD` in
    its path): ``specs`` where the file exists, ``missing`` the paths where it does not."""

    label: str
    text: str
    specs: dict[str, PolicySpec]
    missing: dict[str, str]


def is_scenario_policy(text: str) -> bool:
    """Whether ``text`` (a ``--policies`` entry) names a per-scenario file."""
    return SCENARIO_FIELD in text


def load_scenario_policy(text: str, scenarios, default_env: str | None = None) -> ScenarioPolicy:
    """Resolve ``text`` for each scenario name; ValueError without a ``label=`` (the
    label must be the same on every scenario) or for a file that exists but is invalid."""
    label, sep, rest = text.partition("=")
    if not sep or not label.strip() or SCENARIO_FIELD in label:
        raise ValueError(
            f"policy {text!r} with {SCENARIO_FIELD} in its path needs a label: label=name@path"
        )
    specs, missing = {}, {}
    for name in scenarios:
        resolved = rest.replace(SCENARIO_FIELD, name)
        path = resolved.partition("@")[2] or resolved
        if Path(path).exists():
            specs[name] = load_policy_spec(f"{label}={resolved}", default_env)
        else:
            missing[name] = path
    return ScenarioPolicy(label.strip(), text, specs, missing)
