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

from .config import resolve_wrapper
from .normalization import load_stats, npz_path, pickle_path
from .wrappers import VECTOR_WRAPPERS

__all__ = [
    "EVAL_BATCH",
    "NATIVE_MIN_ENVS",
    "VEC_BACKENDS",
    "auto_backend",
    "check_env_id",
    "find_vecnormalize",
    "make_eval_env",
    "make_single_env",
    "make_vec_env",
    "native_vec_env_available",
    "parse_env_kwargs",
]

#: ``auto`` picks ``native`` or ``dummy`` (:func:`auto_backend`).
VEC_BACKENDS = ("auto", "native", "dummy", "subproc")
#: Smallest ``n_envs`` at which ``auto`` uses a crane id's native vector env: below it,
#: ``DummyVecEnv`` over scalar envs steps faster. The crossovers are measured by
#: ``python -m agents.envs --crossover`` (the controller-loop ids cross over earlier:
#: their scalar env pays the Python controller at every substep).
NATIVE_MIN_ENVS = {
    "DPCrane-v0": 10,
    "DPCraneNominal-v0": 10,
    "DPCraneResidual-v0": 2,
    "DPCraneTuning-v0": 2,
}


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
    classes = [(resolve_wrapper(path), dict(kw)) for path, kw in wrappers]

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
        vector_cls = VECTOR_WRAPPERS.get(resolve_wrapper(path))
        if vector_cls is None:
            return None
        out.append((vector_cls, dict(kw)))
    return out


def native_vec_env_available(env_id: str, wrappers: Sequence[tuple[str, dict]] = ()) -> bool:
    """True if ``env_id`` is a crane-gym id with a ``vector_entry_point``, the adapter
    exists and every wrapper has a vector counterpart. (The adapter follows the crane
    vector envs' reset API; other ids' vector envs differ, e.g. in how they take seeds.)"""
    if env_id not in crane_gym.ENV_IDS:
        return False
    return (
        _native_adapter() is not None
        and gym.spec(env_id).vector_entry_point is not None
        and _vector_wrappers(wrappers) is not None
    )


def auto_backend(env_id: str, n_envs: int, wrappers: Sequence[tuple[str, dict]] = ()) -> str:
    """``native`` for a crane id with a native vector env and at least
    :data:`NATIVE_MIN_ENVS` envs, else ``dummy``."""
    minimum = NATIVE_MIN_ENVS.get(env_id, 2)
    if n_envs >= minimum and native_vec_env_available(env_id, wrappers):
        return "native"
    return "dummy"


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


def _without_sigint(make: Callable[[], gym.Env]) -> Callable[[], gym.Env]:
    """``make`` run in a worker process that ignores Ctrl-C: the parent handles it
    (saves the run, then closes the workers), instead of every worker dying with a
    traceback."""

    def make_in_worker() -> gym.Env:
        import signal

        signal.signal(signal.SIGINT, signal.SIG_IGN)
        return make()

    return make_in_worker


def make_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | None,
    env_kwargs: dict | None = None,
    wrappers: Sequence[tuple[str, dict]] = (),
    backend: str = "auto",
) -> VecEnv:
    """A seeded SB3 VecEnv; ``backend="auto"`` chooses by :func:`auto_backend`."""
    if backend not in VEC_BACKENDS:
        raise ValueError(f"vec env backend must be one of {VEC_BACKENDS}, got {backend!r}")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    env_kwargs = dict(env_kwargs or {})
    if backend == "auto":
        backend = auto_backend(env_id, n_envs, wrappers)
    if backend == "native" and not native_vec_env_available(env_id, wrappers):
        raise ValueError(
            f"no native vector env for {env_id!r} with wrappers {[w for w, _ in wrappers]} "
            "(only crane-gym ids have one); use --vec-env dummy or subproc"
        )
    if backend == "native":
        venv = _make_native(env_id, n_envs, env_kwargs, wrappers)
    else:
        fns = [(lambda: make_single_env(env_id, env_kwargs, wrappers)) for _ in range(n_envs)]
        if backend == "subproc":
            from stable_baselines3.common.vec_env import SubprocVecEnv

            venv = SubprocVecEnv([_without_sigint(fn) for fn in fns])
        else:
            venv = DummyVecEnv(fns)
    if seed is not None:
        venv.seed(seed)
        venv.action_space.seed(seed)
    return venv


def find_vecnormalize(model_path: str | Path) -> Path | None:
    """VecNormalize statistics saved next to a model.

    Looks for ``<stem>_vecnormalize``, the CheckpointCallback name
    (``rl_model_vecnormalize_<N>_steps`` for ``rl_model_<N>_steps.zip``) and
    ``vecnormalize`` in the model's folder, in that order; each as ``.npz`` (returned
    when present: it loads without unpickling) or ``.pkl``.
    """
    path = Path(model_path)
    stem = path.name[:-4] if path.name.endswith(".zip") else path.name
    candidates = [path.with_name(f"{stem}_vecnormalize.pkl")]
    prefix, sep, rest = stem.rpartition("_")
    if sep and rest == "steps":
        head, _, steps = prefix.rpartition("_")
        candidates.append(path.with_name(f"{head}_vecnormalize_{steps}_steps.pkl"))
    candidates.append(path.with_name("vecnormalize.pkl"))
    for candidate in candidates:
        for found in (npz_path(candidate), pickle_path(candidate)):
            if found.is_file():
                return found
    return None


#: At most this many eval episodes run as one batch (more run in several).
EVAL_BATCH = 64


def make_eval_env(
    cfg, n_episodes: int, training_backend: str = "auto", stats_path: Path | None = None
) -> VecEnv:
    """The env a training run evaluates on: one instance per eval episode, up to
    :data:`EVAL_BATCH` (on the native vector env they run as one batch), normalised as
    ``cfg`` trains, frozen (at the statistics in ``stats_path`` if given; a training run
    copies its own in). A run that chose a Python backend (``dummy``, ``subproc``)
    evaluates on ``dummy``."""
    backend = "auto" if training_backend in ("auto", "native") else "dummy"
    n = max(1, min(n_episodes, EVAL_BATCH))
    env = make_vec_env(cfg.env_id, n, None, cfg.env_kwargs, cfg.env_wrappers, backend)
    if cfg.normalize:
        env = wrap_vecnormalize(env, cfg.normalize_kwargs, stats_path, training=False)
    return env


def wrap_vecnormalize(venv: VecEnv, kwargs: dict, stats_path: Path | None, training: bool):
    """Wrap ``venv`` in VecNormalize: fresh with ``kwargs``, or loaded from ``stats_path``
    (``.npz`` without unpickling when present, see :mod:`agents.normalization`)."""
    if stats_path is not None:
        norm = load_stats(stats_path).to_vecnormalize(venv, training)
    else:
        norm = VecNormalize(venv, **kwargs)
    norm.training = training
    if not training:
        norm.norm_reward = False
    return norm


# Measuring the backends ------------------------------------------------------
def _steps_per_second(env_id: str, n_envs: int, backend: str, steps: int, rounds: int) -> float:
    import time

    import numpy as np

    venv = make_vec_env(env_id, n_envs, 0, {}, (), backend)
    venv.reset()
    actions = np.zeros((n_envs, *venv.action_space.shape), dtype=np.float32)
    best = float("inf")
    for _ in range(rounds):
        started = time.perf_counter()
        for _ in range(steps):
            venv.step(actions)
        best = min(best, time.perf_counter() - started)
    venv.close()
    return steps * n_envs / best


def crossover_table(env_ids: Sequence[str], sizes: Sequence[int], steps: int = 100, rounds=3):
    """Markdown rows: env steps/s of ``DummyVecEnv`` and the native adapter per ``n_envs``,
    and the smallest ``n_envs`` where the native one is faster."""
    lines = ["| env id | n_envs | dummy [steps/s] | native [steps/s] | native / dummy |",
             "|---|---:|---:|---:|---:|"]  # fmt: skip
    crossover = {}
    for env_id in env_ids:
        for n in sizes:
            dummy = _steps_per_second(env_id, n, "dummy", steps, rounds)
            native = _steps_per_second(env_id, n, "native", max(steps // n, 10), rounds)
            ratio = native / dummy
            lines.append(f"| {env_id} | {n} | {dummy:,.0f} | {native:,.0f} | {ratio:.2f} |")
            if native >= dummy:
                crossover.setdefault(env_id, n)
    lines.append("")
    for env_id in env_ids:
        found = crossover.get(env_id)
        at = f"n_envs = {found}" if found else f"above n_envs = {max(sizes)}"
        lines.append(f"- {env_id}: the native vector env is faster from {at}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m agents.envs",
        description="Measure where a crane id's native vector env overtakes DummyVecEnv "
        "(the basis of NATIVE_MIN_ENVS, which --vec-env auto uses).",
    )
    parser.add_argument("--crossover", action="store_true", help="run the measurement")
    parser.add_argument(
        "--env", nargs="+", default=sorted(crane_gym.ENV_IDS), help="env ids (default: all)"
    )
    parser.add_argument(
        "--n-envs", nargs="+", type=int, default=[1, 2, 4, 8, 10, 12, 16], help="sizes to time"
    )
    args = parser.parse_args(argv)
    if not args.crossover:
        parser.error("nothing to do: pass --crossover")
    print(crossover_table(args.env, args.n_envs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
