"""Building the envs agents train and evaluate on: id checks, kwargs, VecEnvs, VecNormalize."""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable, Sequence
from pathlib import Path

import gymnasium as gym
import yaml
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

import crane_gym

from .config import resolve_class

__all__ = [
    "VEC_BACKENDS",
    "check_env_id",
    "find_vecnormalize",
    "make_single_env",
    "make_vec_env",
    "native_vec_env_available",
    "parse_env_kwargs",
]

#: ``auto`` uses the native adapter when it exists and no Python wrapper is needed.
VEC_BACKENDS = ("auto", "native", "dummy", "subproc")


def check_env_id(env_id: str, gym_packages: Sequence[str] = ()) -> str:
    """Return ``env_id`` if registered (after importing ``gym_packages``), else ValueError."""
    for package in gym_packages:
        try:
            importlib.import_module(package)
        except ImportError as exc:
            raise ValueError(f"cannot import gym package {package!r}: {exc}") from exc
    try:
        gym.spec(env_id)
    except gym.error.Error:
        crane = sorted(crane_gym.ENV_IDS)
        raise ValueError(
            f"unknown env {env_id!r}; registered crane-gym ids: {crane} "
            "(other ids need --gym-packages)"
        ) from None
    return env_id


def parse_env_kwargs(items: Sequence[str] | str | None) -> dict:
    """``'{"a": 1}'`` (one JSON object) or ``["a=1", "b=true"]`` (values parsed as YAML)."""
    if items is None:
        return {}
    if isinstance(items, str):
        items = [items]
    items = list(items)
    if len(items) == 1 and items[0].lstrip().startswith("{"):
        try:
            value = json.loads(items[0])
        except json.JSONDecodeError as exc:
            raise ValueError(f"--env-kwargs is not valid JSON: {exc}") from exc
        if not isinstance(value, dict):
            raise ValueError("--env-kwargs JSON must be an object")
        return value
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--env-kwargs entries must look like key=value, got {item!r}")
        out[key.strip()] = yaml.safe_load(text) if text.strip() else None
    return out


def _wrapper_fn(wrappers: Sequence[tuple[str, dict]]) -> Callable[[gym.Env], gym.Env]:
    classes = [(resolve_class(path, "env_wrapper"), dict(kw)) for path, kw in wrappers]

    def wrap(env: gym.Env) -> gym.Env:
        for cls, kw in classes:
            env = cls(env, **kw)
        return env

    return wrap


def make_single_env(env_id: str, env_kwargs: dict | None = None, wrappers=(), monitor=True):
    """``gym.make`` + the config's wrappers (+ ``Monitor`` for episode statistics)."""
    try:
        env = gym.make(env_id, **(env_kwargs or {}))
    except TypeError as exc:
        raise ValueError(f"bad --env-kwargs for {env_id}: {exc}") from exc
    env = _wrapper_fn(wrappers)(env)
    return Monitor(env) if monitor else env


def _native_adapter():
    """``crane_gym.sb3.SB3VecEnv`` (the SB3 adapter over a native vector env), if present."""
    try:
        from crane_gym.sb3 import SB3VecEnv
    except ImportError:
        return None
    return SB3VecEnv


def _vector_wrappers(wrappers: Sequence[tuple[str, dict]]):
    """The native vector counterparts of ``wrappers``, or ``None`` if one has none."""
    out = []
    for path, kw in wrappers:
        vector_cls = getattr(resolve_class(path, "env_wrapper"), "VECTOR_WRAPPER", None)
        if vector_cls is None:
            return None
        out.append((vector_cls, dict(kw)))
    return out


def native_vec_env_available(env_id: str, wrappers: Sequence[tuple[str, dict]] = ()) -> bool:
    """True if ``env_id`` has a ``vector_entry_point``, the adapter exists and every
    wrapper has a vector counterpart."""
    try:
        spec = gym.spec(env_id)
    except gym.error.Error:
        return False
    return (
        _native_adapter() is not None
        and spec.vector_entry_point is not None
        and _vector_wrappers(wrappers) is not None
    )


def _make_native(env_id: str, n_envs: int, env_kwargs: dict, wrappers) -> VecEnv:
    from stable_baselines3.common.vec_env import VecMonitor

    try:
        venv = gym.make_vec(
            env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **env_kwargs
        )
    except TypeError as exc:
        raise ValueError(f"bad --env-kwargs for {env_id}: {exc}") from exc
    for cls, kw in _vector_wrappers(wrappers):
        venv = cls(venv, **kw)
    return VecMonitor(_native_adapter()(venv))


def make_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | None,
    env_kwargs: dict | None = None,
    wrappers: Sequence[tuple[str, dict]] = (),
    backend: str = "auto",
) -> VecEnv:
    """A seeded SB3 VecEnv: the native adapter by default, ``DummyVecEnv`` as fallback."""
    if backend not in VEC_BACKENDS:
        raise ValueError(f"vec env backend must be one of {VEC_BACKENDS}, got {backend!r}")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    env_kwargs = dict(env_kwargs or {})
    native = native_vec_env_available(env_id, wrappers)
    if backend == "native" and not native:
        raise ValueError(
            f"no native vector env for {env_id!r} with wrappers {[w for w, _ in wrappers]}; "
            "use --vec-env dummy"
        )
    if backend == "native" or (backend == "auto" and native):
        venv = _make_native(env_id, n_envs, env_kwargs, wrappers)
    else:
        fns = [(lambda: make_single_env(env_id, env_kwargs, wrappers)) for _ in range(n_envs)]
        if backend == "subproc":
            from stable_baselines3.common.vec_env import SubprocVecEnv

            venv = SubprocVecEnv(fns)
        else:
            venv = DummyVecEnv(fns)
    if seed is not None:
        venv.seed(seed)
        venv.action_space.seed(seed)
    return venv


def find_vecnormalize(model_path: str | Path) -> Path | None:
    """VecNormalize statistics saved next to a model.

    Looks for ``<stem>_vecnormalize.pkl``, the CheckpointCallback name
    (``rl_model_vecnormalize_<N>_steps.pkl`` for ``rl_model_<N>_steps.zip``) and
    ``vecnormalize.pkl`` in the model's folder, in that order.
    """
    path = Path(model_path)
    stem = path.name[:-4] if path.name.endswith(".zip") else path.name
    candidates = [path.with_name(f"{stem}_vecnormalize.pkl")]
    prefix, sep, rest = stem.rpartition("_")
    if sep and rest == "steps":
        head, _, steps = prefix.rpartition("_")
        candidates.append(path.with_name(f"{head}_vecnormalize_{steps}_steps.pkl"))
    candidates.append(path.with_name("vecnormalize.pkl"))
    return next((c for c in candidates if c.is_file()), None)


def wrap_vecnormalize(venv: VecEnv, kwargs: dict, stats_path: Path | None, training: bool):
    """Wrap ``venv`` in VecNormalize: fresh with ``kwargs``, or loaded from ``stats_path``."""
    if stats_path is not None:
        norm = VecNormalize.load(str(stats_path), venv)
    else:
        norm = VecNormalize(venv, **kwargs)
    norm.training = training
    if not training:
        norm.norm_reward = False
    return norm
