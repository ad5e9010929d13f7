"""Train an SB3 agent on a crane-gym env.

Example (the shipped residual agent)::

    python -m agents.train --algo sac --env DPCraneResidual-v0 --zoo

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (rl-zoo3 format, keyed by
env id); command-line flags override them. A run writes to ``--output`` (default
``runs/<env-id>/<algo>_seed<seed>``): ``model.zip``, ``vecnormalize.pkl``,
``config.yml``, ``checkpoints/`` and ``best/`` (best model on the held-out eval seeds),
and TensorBoard logs to ``--tensorboard-log`` (default ``runs/``). ``--zoo`` also
copies the selected model to ``agents/zoo/<env-id>/`` for the benchmark.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from . import ZOO_DIR
from .config import ALGOS, TrainConfig, load_train_config, resolve_class
from .envs import (
    VEC_BACKENDS,
    check_env_id,
    find_vecnormalize,
    make_vec_env,
    native_vec_env_available,
    parse_env_kwargs,
    wrap_vecnormalize,
)
from .scenarios import EVAL_SEED_START

__all__ = ["build_parser", "main", "train"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="crane-train",
        description="Train a Stable-Baselines3 agent on a crane-gym env.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--algo", required=True, choices=sorted(ALGOS), help="RL algorithm")
    p.add_argument("--env", required=True, help="registered env id, e.g. DPCraneResidual-v0")
    p.add_argument(
        "--env-kwargs",
        nargs="+",
        default=None,
        help="env kwargs as one JSON object ('{\"perturbed\": false}') or key=value pairs; "
        "override the YAML's env_kwargs",
    )
    p.add_argument("--gym-packages", nargs="*", default=[], help="extra modules that register envs")
    p.add_argument("--hyperparams", default=None, help="rl-zoo3-style YAML (default: shipped)")
    p.add_argument(
        "--hyperparam",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="override single hyperparameters (values parsed as YAML)",
    )
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: YAML)")
    p.add_argument("--timesteps", type=int, default=None, help="total env steps (default: YAML)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--output", default=None, help="run folder (default runs/<env>/<algo>_seed<seed>)"
    )
    p.add_argument("--tensorboard-log", default="runs", help="TensorBoard folder ('' disables)")
    p.add_argument("--checkpoint-freq", type=int, default=50_000, help="env steps; 0 disables")
    p.add_argument("--save-replay-buffer", action="store_true", help="also checkpoint the buffer")
    p.add_argument("--eval-freq", type=int, default=50_000, help="env steps; 0 disables")
    p.add_argument("--eval-episodes", type=int, default=6, help="held-out eval seeds")
    p.add_argument("--resume", default=None, help="checkpoint .zip to continue from")
    p.add_argument("--vec-env", default="auto", choices=VEC_BACKENDS, help="VecEnv backend")
    p.add_argument(
        "--progress-bar",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="show a progress bar",
    )
    p.add_argument("--zoo", action="store_true", help="copy the model to agents/zoo/<env-id>/")
    p.add_argument("--zoo-dir", default=str(ZOO_DIR), help=argparse.SUPPRESS)
    p.add_argument("--device", default="cpu")
    p.add_argument("--torch-threads", type=int, default=1, help="torch intra-op threads")
    p.add_argument("--verbose", type=int, default=0)
    return p


def _apply_overrides(cfg: TrainConfig, args, parser) -> TrainConfig:
    for item in args.hyperparam:
        key, sep, text = item.partition("=")
        if not sep:
            parser.error(f"--hyperparam entries must look like key=value, got {item!r}")
        value = yaml.safe_load(text)
        if key == "normalize":
            cfg.normalize = bool(value)
        elif key in ("n_envs", "n_timesteps"):
            setattr(cfg, key, int(float(value)))
        else:
            cfg.algo_kwargs[key] = value
    cfg.env_kwargs = {**cfg.env_kwargs, **parse_env_kwargs(args.env_kwargs)}
    if args.n_envs is not None:
        cfg.n_envs = args.n_envs
    if args.timesteps is not None:
        cfg.n_timesteps = args.timesteps
    if cfg.n_envs < 1:
        parser.error(f"--n-envs must be >= 1, got {cfg.n_envs}")
    if cfg.n_timesteps < 1:
        parser.error(f"--timesteps must be >= 1, got {cfg.n_timesteps}")
    return cfg


def _validate(cfg: TrainConfig, parser) -> None:
    """Fail before any env is built on bad strings in the YAML."""
    try:
        cfg.model_kwargs()
        for path, _ in cfg.env_wrappers:
            resolve_class(path, "env_wrapper")
    except ValueError as exc:
        parser.error(str(exc))


def _model_class(algo: str):
    return resolve_class(ALGOS[algo], "algo")


def _replay_buffer_next_to(path: Path) -> Path | None:
    stem = path.name[:-4] if path.name.endswith(".zip") else path.name
    candidates = [path.with_name(f"{stem}_replay_buffer.pkl")]
    head, _, rest = stem.rpartition("_")
    if rest == "steps":
        prefix, _, steps = head.rpartition("_")
        candidates.append(path.with_name(f"{prefix}_replay_buffer_{steps}_steps.pkl"))
    return next((c for c in candidates if c.is_file()), None)


def _build_model(cfg: TrainConfig, venv, args):
    cls = _model_class(cfg.algo)
    tb = args.tensorboard_log or None
    if args.resume:
        model = cls.load(args.resume, env=venv, device=args.device, tensorboard_log=tb)
        buffer = _replay_buffer_next_to(Path(args.resume))
        if buffer is not None and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(str(buffer))
        return model
    return cls(
        cfg.policy,
        venv,
        seed=args.seed,
        device=args.device,
        tensorboard_log=tb,
        verbose=args.verbose,
        **cfg.model_kwargs(int(np.prod(venv.action_space.shape))),
    )


def _callbacks(cfg: TrainConfig, args, out: Path):
    from stable_baselines3.common.callbacks import CheckpointCallback

    from .callbacks import CraneEvalCallback

    callbacks = []
    if args.checkpoint_freq > 0:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(args.checkpoint_freq // cfg.n_envs, 1),
                save_path=str(out / "checkpoints"),
                save_replay_buffer=args.save_replay_buffer,
                save_vecnormalize=cfg.normalize,
            )
        )
    eval_cb = None
    if args.eval_freq > 0 and args.eval_episodes > 0:
        eval_env = make_vec_env(
            cfg.env_id, 1, None, cfg.env_kwargs, cfg.env_wrappers, backend="dummy"
        )
        if cfg.normalize:
            eval_env = wrap_vecnormalize(eval_env, cfg.normalize_kwargs, None, training=False)
        seeds = range(EVAL_SEED_START, EVAL_SEED_START + args.eval_episodes)
        eval_cb = CraneEvalCallback(
            eval_env,
            seeds,
            eval_freq=max(args.eval_freq // cfg.n_envs, 1),
            best_model_save_path=str(out / "best"),
            log_path=str(out),
            verbose=1,
        )
        callbacks.append(eval_cb)
    return callbacks, eval_cb


def _versions() -> dict:
    import gymnasium
    import stable_baselines3
    import torch

    import crane_gym

    return {
        "python": platform.python_version(),
        "crane_gym": crane_gym.__version__,
        "gymnasium": gymnasium.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }


def _write_yaml(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(yaml.safe_dump(data, sort_keys=False))
    os.replace(tmp, path)


def _prepare(args, parser):
    """Config, envs and model; any bad input becomes an argparse-style error."""
    try:
        cfg = _apply_overrides(
            load_train_config(args.algo, args.env, args.hyperparams), args, parser
        )
        _validate(cfg, parser)
        venv = make_vec_env(
            cfg.env_id, cfg.n_envs, args.seed, cfg.env_kwargs, cfg.env_wrappers, args.vec_env
        )
        if cfg.normalize:
            stats = find_vecnormalize(args.resume) if args.resume else None
            venv = wrap_vecnormalize(venv, cfg.normalize_kwargs, stats, training=True)
        model = _build_model(cfg, venv, args)
    except ValueError as exc:
        parser.error(str(exc))
    return cfg, model


def _backend_used(cfg: TrainConfig, backend: str) -> str:
    if backend == "auto":
        return "native" if native_vec_env_available(cfg.env_id, cfg.env_wrappers) else "dummy"
    return backend


def train(args, parser) -> Path:
    """Run training for parsed ``args``; returns the run folder."""
    import torch

    torch.set_num_threads(max(args.torch_threads, 1))
    cfg, model = _prepare(args, parser)
    remaining = cfg.n_timesteps - (model.num_timesteps if args.resume else 0)
    if remaining <= 0:
        parser.error(
            f"--resume checkpoint already has {model.num_timesteps} steps >= --timesteps "
            f"{cfg.n_timesteps}; pass a larger --timesteps"
        )
    out = Path(args.output or Path("runs") / args.env / f"{args.algo}_seed{args.seed}")
    out.mkdir(parents=True, exist_ok=True)
    callbacks, eval_cb = _callbacks(cfg, args, out)
    started = time.perf_counter()
    model.learn(
        total_timesteps=remaining,
        callback=callbacks,
        progress_bar=args.progress_bar,
        tb_log_name=f"{args.algo}_{args.env}",
        reset_num_timesteps=not args.resume,
    )
    seconds = time.perf_counter() - started
    model.save(out / "model")
    norm = model.get_vec_normalize_env()
    if norm is not None:
        norm.save(str(out / "vecnormalize.pkl"))
    info = {
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "env_kwargs": cfg.env_kwargs,
        "seed": args.seed,
        "total_timesteps": int(model.num_timesteps),
        "train_seconds": round(seconds, 1),
        "vec_env": _backend_used(cfg, args.vec_env),
        "command": " ".join(["python -m agents.train", *args.argv]),
        "hyperparams_source": cfg.source,
        "hyperparams": cfg.to_yaml_dict(),
        "eval_seeds": list(eval_cb.seeds) if eval_cb else [],
        "eval_metrics": eval_cb.last_metrics if eval_cb else {},
        "versions": _versions(),
    }
    _write_yaml(out / "config.yml", json.loads(json.dumps(info)))
    if args.zoo:
        _copy_to_zoo(out, Path(args.zoo_dir) / cfg.env_id, info, eval_cb)
    print(f"trained {cfg.algo} on {cfg.env_id} for {model.num_timesteps} steps in {seconds:.0f} s")
    print(f"saved to {out}")
    return out


def _copy_atomic(src: Path, dest: Path) -> None:
    tmp = dest.with_name(f".{dest.name}.tmp-{os.getpid()}")
    shutil.copyfile(src, tmp)
    os.replace(tmp, dest)


def _copy_to_zoo(out: Path, dest: Path, info: dict, eval_cb) -> None:
    """Ship the best eval model if there is one (else the final one) with its stats."""
    best = out / "best" / "best_model.zip"
    use_best = eval_cb is not None and best.is_file()
    src = best if use_best else out / "model.zip"
    dest.mkdir(parents=True, exist_ok=True)
    _copy_atomic(src, dest / "model.zip")
    stats = find_vecnormalize(src)
    if stats is not None:
        _copy_atomic(stats, dest / "vecnormalize.pkl")
    elif (dest / "vecnormalize.pkl").exists():
        (dest / "vecnormalize.pkl").unlink()  # stale statistics of an earlier model
    selection = "best mean eval return" if use_best else "final"
    _write_yaml(dest / "config.yml", {**json.loads(json.dumps(info)), "model_selection": selection})
    print(f"copied {selection} model to {dest}")


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    args.argv = argv
    try:
        check_env_id(args.env, args.gym_packages)
    except ValueError as exc:
        parser.error(str(exc))
    if args.resume and not Path(args.resume).is_file():
        parser.error(f"--resume checkpoint {args.resume!r} does not exist")
    if args.hyperparams and not Path(args.hyperparams).is_file():
        parser.error(f"--hyperparams file {args.hyperparams!r} does not exist")
    train(args, parser)
    return 0


if __name__ == "__main__":
    sys.exit(main())
