"""rl-zoo3-style hyperparameters: load ``hyperparams/<algo>.yml`` and turn an entry into
keyword arguments for an SB3 algorithm.

The files use rl-zoo3's format, so they also work with
``python -m rl_zoo3.train --conf-file agents/hyperparams/<algo>.yml``:

* one top-level key per env id, plus ``default`` for ids without an entry;
* ``n_timesteps``, ``n_envs``, ``policy``, ``normalize`` (bool, or a string/dict of
  ``VecNormalize`` kwargs), ``env_kwargs``, ``env_wrapper`` (dotted class path, or a
  one-key mapping to its kwargs, or a list of those);
* ``policy_kwargs`` as a string such as ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``;
* schedules as ``lin_<value>`` for ``learning_rate``, ``clip_range``, ``clip_range_vf``;
* everything else is passed to the algorithm's constructor.

Strings are evaluated by a small whitelist evaluator (literals, ``dict(...)`` and
``nn.<Module>``/``th.optim.<Optimizer>`` classes), never by ``eval``. A hyperparameter
file is still an input that names code to run, so ``env_wrapper`` entries must be
wrapper classes of :data:`WRAPPER_PACKAGES`; anything else is refused before it is
imported.
"""

from __future__ import annotations

import ast
import copy
import difflib
import importlib
import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import HYPERPARAMS_DIR

__all__ = [
    "ALGOS",
    "CONFIG_KEYS",
    "WRAPPER_PACKAGES",
    "LinearSchedule",
    "TrainConfig",
    "check_algo_keys",
    "config_from_entry",
    "load_train_config",
    "parse_kwargs_string",
    "resolve_class",
    "resolve_wrapper",
]

#: Algorithms the training CLI accepts (name -> SB3 class path).
ALGOS = {
    "ppo": "stable_baselines3.PPO",
    "sac": "stable_baselines3.SAC",
    "td3": "stable_baselines3.TD3",
}
_SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")
_UNSUPPORTED = ("frame_stack", "vec_env_wrapper", "callback", "monitor_kwargs")
#: Entry keys that configure the run rather than the algorithm's constructor.
CONFIG_KEYS = ("n_timesteps", "n_envs", "policy", "normalize", "env_kwargs", "env_wrapper")
#: Constructor arguments the command line sets (flags), not the hyperparameters.
_SET_BY_FLAGS = ("self", "policy", "env", "tensorboard_log", "verbose", "seed", "device",
                 "_init_setup_model")  # fmt: skip
#: rl-zoo3's action-noise keys, turned into ``action_noise`` for off-policy algorithms.
_NOISE_KEYS = ("noise_type", "noise_std")
#: Packages whose ``gym.Wrapper`` classes a hyperparameter file may name as ``env_wrapper``.
WRAPPER_PACKAGES = ("agents.wrappers", "crane_gym.wrappers", "gymnasium.wrappers")


class LinearSchedule:
    """``progress_remaining * initial_value`` (rl-zoo3's ``lin_<value>``); picklable."""

    def __init__(self, initial_value: float):
        self.initial_value = float(initial_value)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial_value

    def __repr__(self) -> str:
        return f"LinearSchedule({self.initial_value})"


@dataclass
class TrainConfig:
    """One resolved hyperparameter entry."""

    algo: str
    env_id: str
    source: str  # file and key the entry came from
    policy: str = "MlpPolicy"
    n_timesteps: int = 100_000
    n_envs: int = 1
    normalize: bool = False
    normalize_kwargs: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    env_wrappers: list = field(default_factory=list)  # [(class path, kwargs)]
    algo_kwargs: dict = field(default_factory=dict)  # raw YAML values (strings kept)

    def model_kwargs(self, n_actions: int = 1) -> dict[str, Any]:
        """Constructor kwargs for the SB3 algorithm (strings resolved; rl-zoo3's
        ``noise_type``/``noise_std`` become ``action_noise``)."""
        out = copy.deepcopy(self.algo_kwargs)
        noise_type, noise_std = out.pop("noise_type", None), out.pop("noise_std", 0.1)
        if noise_type is not None:
            out["action_noise"] = _action_noise(noise_type, float(noise_std), n_actions)
        if isinstance(out.get("policy_kwargs"), str):
            out["policy_kwargs"] = parse_kwargs_string(out["policy_kwargs"], "policy_kwargs")
        for key in _SCHEDULED:
            value = out.get(key)
            if isinstance(value, str):
                out[key] = _parse_schedule(key, value)
        if isinstance(out.get("train_freq"), list):
            out["train_freq"] = tuple(out["train_freq"])
        return out

    def override(self, key: str, value) -> None:
        """Set one entry key as if the YAML had it (``--hyperparam key=value``).

        As in rl-zoo3, VecNormalize's return discount follows ``gamma``.
        """
        if key == "normalize":
            self.normalize, self.normalize_kwargs = _parse_normalize(
                value, self.algo_kwargs.get("gamma")
            )
        elif key in ("n_envs", "n_timesteps"):
            setattr(self, key, int(float(value)))
        elif key == "policy":
            self.policy = str(value)
        elif key == "env_kwargs":
            if not isinstance(value, dict):
                raise ValueError(f"env_kwargs must be a mapping, got {value!r}")
            self.env_kwargs = {**self.env_kwargs, **value}
        elif key == "env_wrapper":
            self.env_wrappers = _parse_wrappers(value)
        else:
            self.algo_kwargs[key] = value
            if key == "gamma" and self.normalize:
                self.normalize_kwargs["gamma"] = value

    def steps_per_rollout(self) -> tuple[int, str] | None:
        """Env steps SB3 collects between two checks of ``total_timesteps`` (so training
        runs a multiple of them), with the why; ``None`` if episodes decide it."""
        from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

        cls = resolve_class(ALGOS[self.algo], "algo")
        defaults = inspect.signature(cls.__init__).parameters
        if issubclass(cls, OnPolicyAlgorithm):
            n_steps = int(self.algo_kwargs.get("n_steps", defaults["n_steps"].default))
            return n_steps * self.n_envs, f"n_steps={n_steps} x n_envs={self.n_envs}"
        freq = self.algo_kwargs.get("train_freq", defaults["train_freq"].default)
        if isinstance(freq, (list, tuple)):
            if len(freq) != 2 or str(freq[1]) != "step":
                return None
            freq = freq[0]
        return int(freq) * self.n_envs, f"train_freq={int(freq)} x n_envs={self.n_envs}"

    def to_yaml_dict(self) -> dict[str, Any]:
        """The entry as rl-zoo3 would read it back (for ``config.yml`` next to a model)."""
        entry: dict[str, Any] = {
            "policy": self.policy,
            "n_timesteps": self.n_timesteps,
            "n_envs": self.n_envs,
        }
        if self.normalize:
            entry["normalize"] = dict(self.normalize_kwargs) if self.normalize_kwargs else True
        if self.env_kwargs:
            entry["env_kwargs"] = copy.deepcopy(self.env_kwargs)
        if self.env_wrappers:
            entry["env_wrapper"] = [
                {path: dict(kw)} if kw else path for path, kw in self.env_wrappers
            ]
        entry.update(copy.deepcopy(self.algo_kwargs))
        return entry


def _action_noise(kind: str, std: float, n_actions: int):
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    classes = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
    if kind not in classes:
        raise ValueError(f"noise_type must be one of {sorted(classes)}, got {kind!r}")
    return classes[kind](np.zeros(n_actions), std * np.ones(n_actions))


def _parse_schedule(key: str, value: str):
    kind, _, number = value.partition("_")
    try:
        initial = float(number)
    except ValueError:
        initial = None
    if kind != "lin" or initial is None:
        raise ValueError(f"{key} schedule must look like 'lin_3e-4', got {value!r}")
    return LinearSchedule(initial)


def algo_arguments(algo: str) -> list[str]:
    """Hyperparameter keys the algorithm's constructor accepts (plus rl-zoo3's noise keys)."""
    params = inspect.signature(resolve_class(ALGOS[algo], "algo").__init__).parameters
    names = [n for n in params if n not in _SET_BY_FLAGS]
    if "action_noise" in names:
        names += _NOISE_KEYS
    return names


def check_algo_keys(keys, algo: str, where: str) -> None:
    """ValueError naming the close match and the allowed keys for an unknown key."""
    allowed = [*CONFIG_KEYS, *algo_arguments(algo)]
    for key in keys:
        if key in allowed:
            continue
        close = difflib.get_close_matches(key, allowed, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise ValueError(
            f"{where}: unknown hyperparameter {key!r} for {algo}; {hint}"
            f"allowed: {', '.join(sorted(allowed))}"
        )


#: The names a kwargs string may use: ``prefix.<Name>`` where Name is a subclass of base.
_NAME_ROOTS = (
    (("nn",), "torch.nn", "Module"),
    (("th", "nn"), "torch.nn", "Module"),
    (("torch", "nn"), "torch.nn", "Module"),
    (("th", "optim"), "torch.optim", "Optimizer"),
    (("torch", "optim"), "torch.optim", "Optimizer"),
)
_NAMES_ALLOWED = "literals, dict(...), nn.<Module>, th.nn.<Module>, th.optim.<Optimizer>"


def _eval_node(node: ast.AST, where: str):
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _eval_node(node.operand, where)
        return -value if isinstance(node.op, ast.USub) else +value
    if isinstance(node, (ast.List, ast.Tuple)):
        items = [_eval_node(e, where) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict):
        return {_eval_node(k, where): _eval_node(v, where) for k, v in zip(node.keys, node.values)}
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args:
            raise ValueError(f"{where}: dict(...) takes keyword arguments only")
        return {kw.arg: _eval_node(kw.value, where) for kw in node.keywords}
    if isinstance(node, (ast.Attribute, ast.Name)):
        return _resolve_name(node, where)
    raise ValueError(f"{where}: unsupported expression {ast.unparse(node)!r}")


def _resolve_name(node: ast.AST, where: str):
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        raise ValueError(f"{where}: unsupported expression {ast.unparse(node)!r}")
    parts.append(node.id)
    parts.reverse()
    if parts == ["True"] or parts == ["False"] or parts == ["None"]:
        return {"True": True, "False": False, "None": None}[parts[0]]
    dotted = ".".join(parts)
    for prefix, module_name, base_name in _NAME_ROOTS:
        if tuple(parts[:-1]) == prefix:
            return _torch_class(module_name, base_name, parts[-1], dotted, where)
    raise ValueError(f"{where}: unknown name {dotted!r}; allowed: {_NAMES_ALLOWED}")


def _torch_class(module_name: str, base_name: str, name: str, dotted: str, where: str):
    module = importlib.import_module(module_name)
    obj = None if name.startswith("_") else getattr(module, name, None)
    base = getattr(module, base_name)
    if not (isinstance(obj, type) and issubclass(obj, base)):
        raise ValueError(
            f"{where}: {dotted!r} is not a {module_name}.{base_name} class; "
            f"allowed: {_NAMES_ALLOWED}"
        )
    return obj


def parse_kwargs_string(text: str, where: str = "kwargs") -> dict[str, Any]:
    """Evaluate an rl-zoo3 kwargs string like ``"dict(net_arch=[64, 64])"`` safely."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"{where}: cannot parse {text!r}: {exc.msg}") from exc
    value = _eval_node(tree.body, where)
    if not isinstance(value, dict):
        raise ValueError(f"{where} must evaluate to a dict, got {type(value).__name__}")
    return value


def resolve_class(path: str, where: str = "class"):
    """Import ``package.module.Name``; clear error if it does not exist."""
    module_name, _, name = path.rpartition(".")
    if not module_name:
        raise ValueError(f"{where} must be a dotted path like 'agents.wrappers.X', got {path!r}")
    try:
        return getattr(importlib.import_module(module_name), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"{where}: cannot import {path!r} ({exc})") from exc


def resolve_wrapper(path: str):
    """The ``gym.Wrapper`` class at ``path``, which must lie in :data:`WRAPPER_PACKAGES`.

    Checked before anything is imported: a hyperparameter file is data, and an arbitrary
    dotted path called with the env would let it run any function.
    """
    import gymnasium as gym

    allowed = ", ".join(f"{p}.*" for p in WRAPPER_PACKAGES)
    if not isinstance(path, str) or not any(path.startswith(f"{p}.") for p in WRAPPER_PACKAGES):
        raise ValueError(f"env_wrapper {path!r} is not allowed: only wrappers from {allowed}")
    cls = resolve_class(path, "env_wrapper")
    if not (isinstance(cls, type) and issubclass(cls, gym.Wrapper)):
        raise ValueError(
            f"env_wrapper {path!r} is not a gymnasium.Wrapper class (allowed: {allowed})"
        )
    return cls


def _parse_wrappers(value) -> list[tuple[str, dict]]:
    if value is None:
        return []
    items = value if isinstance(value, list) else [value]
    out = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1 and isinstance(next(iter(item)), str):
            (path, kwargs), *_ = item.items()
            if kwargs is not None and not isinstance(kwargs, dict):
                raise ValueError(f"env_wrapper {path!r}: kwargs must be a mapping, got {kwargs!r}")
            out.append((path, dict(kwargs or {})))
        else:
            raise ValueError(
                f"env_wrapper entries must be a class path or {{path: kwargs}}, got {item!r}"
            )
    return out


def _parse_normalize(value, gamma) -> tuple[bool, dict]:
    if isinstance(value, str):
        kwargs = parse_kwargs_string(value, "normalize")
    elif isinstance(value, dict):
        kwargs = dict(value)
    else:
        return bool(value), ({"gamma": gamma} if gamma is not None and value else {})
    if gamma is not None:
        kwargs.setdefault("gamma", gamma)
    return True, kwargs


def hyperparams_file(algo: str, path: str | Path | None = None) -> Path:
    """The YAML file for ``algo``: ``path`` if given, else the shipped one."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; choose from {sorted(ALGOS)}")
    file = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not file.is_file():
        raise ValueError(f"hyperparameter file {str(file)!r} does not exist")
    return file


def _display_path(file: Path) -> str:
    """Path relative to the working directory when it lies below it."""
    try:
        return str(file.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(file)


def load_train_config(algo: str, env_id: str, path: str | Path | None = None) -> TrainConfig:
    """The entry for ``env_id`` (or ``default``) in the algo's hyperparameter file."""
    file = hyperparams_file(algo, path)
    with open(file) as fh:
        table = yaml.safe_load(fh) or {}
    if not isinstance(table, dict):
        raise ValueError(f"{file}: top level must map env ids to hyperparameters")
    key = env_id if env_id in table else "default"
    if key not in table:
        raise ValueError(f"{file} has no entry for {env_id!r} and no 'default' entry")
    entry = dict(table[key] or {})
    return config_from_entry(algo, env_id, f"{_display_path(file)}[{key}]", entry)


def config_from_entry(algo: str, env_id: str, source: str, entry: dict) -> TrainConfig:
    """A :class:`TrainConfig` of one hyperparameter entry (a file's, or the
    ``hyperparams`` a run writes into its ``config.yml``); ``source`` names it."""
    entry = dict(entry)
    bad = [k for k in _UNSUPPORTED if k in entry]
    if bad:
        raise ValueError(f"{source}: keys {bad} are rl-zoo3 features agents.train does not support")
    normalize, normalize_kwargs = _parse_normalize(
        entry.pop("normalize", False), entry.get("gamma")
    )
    return TrainConfig(
        algo=algo,
        env_id=env_id,
        source=source,
        policy=entry.pop("policy", "MlpPolicy"),
        n_timesteps=int(float(entry.pop("n_timesteps", 100_000))),
        n_envs=int(entry.pop("n_envs", 1)),
        normalize=normalize,
        normalize_kwargs=normalize_kwargs,
        env_kwargs=dict(entry.pop("env_kwargs", None) or {}),
        env_wrappers=_parse_wrappers(entry.pop("env_wrapper", None)),
        algo_kwargs=entry,
    )
