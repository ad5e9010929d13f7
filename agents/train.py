"""Train an SB3 agent on a crane-gym env.

Example (the shipped gain-schedule agent)::

    python -m agents.train --algo sac --env DPCraneGainSchedule-v0 --zoo --eval-freq 10000

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (rl-zoo3 format, keyed by
env id); command-line flags override them. A run writes to ``--output`` (default
``runs/<env-id>/<algo>_seed<seed>``, or ``..._2``, ``..._3`` when that folder holds an
earlier run): ``model.zip``, ``vecnormalize.npz``/``.pkl``, ``config.yml``,
``checkpoints/`` and ``best/`` (best model on the held-out eval seeds), and TensorBoard
logs to ``--tensorboard-log`` (default ``runs/``). ``--zoo`` also copies the selected
model to ``agents/zoo/<env-id>/`` for the benchmark.

Every file is written atomically (:mod:`agents.atomic`), so a killed run leaves complete
checkpoints only. Ctrl-C saves the model, its statistics and the config, prints one
line and exits with status 130 (128 + SIGINT, the shell's convention for a run stopped
by Ctrl-C), so scripts can tell an interrupted run from a finished one.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import shlex
import shutil
import signal
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import yaml

from . import ZOO_DIR
from .atomic import atomic_path, atomic_write_text
from .checkpoints import checkpoint_problem, newest_valid_checkpoint, save_model
from .cli import TRUST_EPILOG, HelpFormatter, notice
from .config import (
    ALGOS,
    CONFIG_KEYS,
    TrainConfig,
    check_algo_keys,
    load_train_config,
    resolve_class,
    resolve_wrapper,
)
from .envs import (
    VEC_BACKENDS,
    auto_backend,
    check_env_id,
    find_vecnormalize,
    make_eval_env,
    make_vec_env,
    parse_env_kwargs,
    wrap_vecnormalize,
)
from .normalization import npz_path, pickle_path, save_vecnormalize
from .scenarios import EVAL_SEED_START

__all__ = ["INTERRUPTED_EXIT_CODE", "build_parser", "main", "train"]

PROG = "crane-train"
#: Exit status after Ctrl-C (the run is saved): 128 + SIGINT.
INTERRUPTED_EXIT_CODE = 128 + signal.SIGINT
DEFAULT_RUNS = Path("runs")

_EPILOG = f"""\
outputs: a run folder never overwrites an earlier run. Without --output the run goes to
runs/<env>/<algo>_seed<seed>, or the first free of ..._2, ..._3, ...; an explicit
--output that already holds files needs --force. Ctrl-C saves model.zip, the
VecNormalize statistics and config.yml, then exits with status {INTERRUPTED_EXIT_CODE}.

{TRUST_EPILOG}"""


class TrainingInterrupted(Exception):
    """Ctrl-C during training; the run was saved to ``out``."""

    def __init__(self, out: Path, steps: int):
        super().__init__(f"interrupted at {steps} steps")
        self.out, self.steps = out, steps


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Train a Stable-Baselines3 agent on a crane-gym env.",
        epilog=_EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument("--algo", required=True, choices=sorted(ALGOS), help="RL algorithm")
    p.add_argument("--env", required=True, help="registered env id, e.g. DPCraneResidual-v0")
    p.add_argument(
        "--env-kwargs",
        nargs="+",
        default=None,
        help="env kwargs as one JSON object ('{\"perturbed\": false}') or key=value pairs "
        "(values parsed as YAML), merged over the YAML entry's env_kwargs "
        "(default: the entry's env_kwargs only)",
    )
    p.add_argument(
        "--gym-packages",
        nargs="*",
        default=[],
        help="extra modules to import that register env ids (default: none)",
    )
    p.add_argument(
        "--hyperparams",
        default=None,
        help="rl-zoo3-style YAML; its entry for --env, else 'default' "
        "(default: agents/hyperparams/<algo>.yml)",
    )
    p.add_argument(
        "--hyperparam",
        nargs="+",
        action="extend",
        default=[],
        metavar="KEY=VALUE",
        help="override single hyperparameters (values parsed as YAML; the flag may be "
        "repeated): the algorithm's constructor arguments or " + ", ".join(CONFIG_KEYS),
    )
    p.add_argument(
        "--n-envs", type=int, default=None, help="parallel envs (default: the entry's n_envs)"
    )
    p.add_argument(
        "--timesteps",
        type=int,
        default=None,
        help="total env steps, rounded up to whole rollouts with a note "
        "(default: the entry's n_timesteps)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the envs and the algorithm")
    p.add_argument(
        "--output",
        default=None,
        help="run folder (default: runs/<env>/<algo>_seed<seed>, or the first free "
        "_2, _3, ... of it)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="write into an --output folder that already holds files (they may be replaced)",
    )
    p.add_argument("--tensorboard-log", default="runs", help="TensorBoard folder ('' disables)")
    p.add_argument(
        "--checkpoint-freq",
        type=int,
        default=50_000,
        help="env steps between checkpoints (model and statistics); 0 disables",
    )
    p.add_argument(
        "--save-replay-buffer", action="store_true", help="also checkpoint the replay buffer"
    )
    p.add_argument(
        "--eval-freq", type=int, default=50_000, help="env steps between evaluations; 0 disables"
    )
    p.add_argument(
        "--eval-episodes",
        type=int,
        default=32,
        help="held-out eval seeds per evaluation (one batch on a native vector env)",
    )
    p.add_argument(
        "--resume",
        default=None,
        help="checkpoint .zip to continue from, up to --timesteps total steps "
        "(default: start a new model)",
    )
    p.add_argument(
        "--vec-env",
        default="auto",
        choices=VEC_BACKENDS,
        help="VecEnv backend; auto: the native vector env for crane ids from "
        "agents.envs.NATIVE_MIN_ENVS envs on (where it is faster), else DummyVecEnv",
    )
    p.add_argument(
        "--progress-bar",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="show a progress bar",
    )
    p.add_argument("--zoo", action="store_true", help="copy the model to agents/zoo/<env-id>/")
    p.add_argument("--zoo-dir", default=str(ZOO_DIR), help=argparse.SUPPRESS)
    p.add_argument("--device", default="cpu", help="torch device")
    p.add_argument("--torch-threads", type=int, default=1, help="torch intra-op threads")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity: 0, 1 (info), 2 (debug)")
    return p


# Configuration -----------------------------------------------------------------
def _apply_overrides(cfg: TrainConfig, args, parser) -> TrainConfig:
    for item in args.hyperparam:
        key, sep, text = item.partition("=")
        if not sep or not key:
            parser.error(f"--hyperparam entries must look like key=value, got {item!r}")
        check_algo_keys([key], cfg.algo, f"--hyperparam {item}")
        cfg.override(key, yaml.safe_load(text))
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


def _validate(cfg: TrainConfig) -> None:
    """Fail before any env is built on bad strings in the YAML (ValueError)."""
    cfg.model_kwargs()
    for path, _ in cfg.env_wrappers:
        resolve_wrapper(path)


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


def _fallback_hint(path: Path, normalize: bool) -> str:
    fallback = newest_valid_checkpoint(path.parent, normalize, skip=[path])
    if fallback is None:
        return f"no complete checkpoint lies beside it in {path.parent}"
    return f"the newest complete checkpoint is {fallback}: pass --resume {fallback}"


def _check_resume(path: Path, cfg: TrainConfig) -> None:
    """ValueError naming a usable checkpoint if ``path`` is broken or lacks statistics."""
    problem = checkpoint_problem(path)
    if problem is not None:
        raise ValueError(
            f"--resume {path} cannot be used: {problem}; {_fallback_hint(path, cfg.normalize)}"
        )
    stats = find_vecnormalize(path)
    if cfg.normalize and stats is None:
        raise ValueError(
            f"--resume {path}: the config normalizes observations but no VecNormalize "
            "statistics lie beside the checkpoint, so they would restart from zero; "
            f"{_fallback_hint(path, True)}, or copy the statistics beside it"
        )
    if stats is not None and not cfg.normalize:
        raise ValueError(
            f"--resume {path} was trained with VecNormalize statistics ({stats.name}) but "
            "the config does not normalize; pass --hyperparam normalize=true"
        )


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


def _prepare(args, parser):
    """Config, envs and model; any bad input becomes an argparse-style error."""
    try:
        cfg = load_train_config(args.algo, args.env, args.hyperparams)
        check_algo_keys(cfg.algo_kwargs, cfg.algo, cfg.source)
        cfg = _apply_overrides(cfg, args, parser)
        _validate(cfg)
        if args.resume:
            _check_resume(Path(args.resume), cfg)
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


def _note_rounding(cfg: TrainConfig, args, start: int, remaining: int) -> int:
    """The step count SB3 will reach; a note on stderr when it is not the requested one."""
    rollout = cfg.steps_per_rollout()
    if rollout is None:
        return start + remaining
    chunk, why = rollout
    planned = start + math.ceil(remaining / chunk) * chunk
    if planned != cfg.n_timesteps:
        asked = "--timesteps" if args.timesteps is not None else f"n_timesteps of {cfg.source}"
        notice(
            PROG,
            f"{asked} {cfg.n_timesteps} becomes {planned} env steps: {cfg.algo} trains in "
            f"whole rollouts of {why} = {chunk} steps",
        )
    return planned


# Run folder -------------------------------------------------------------------
def _holds_files(folder: Path) -> bool:
    return folder.is_dir() and any(folder.iterdir())


def _check_output(args, parser) -> None:
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        parser.error(f"--output {str(out)!r} is a file, not a folder")
    if _holds_files(out) and not args.force:
        parser.error(
            f"--output {str(out)!r} already holds an earlier run; pass --force to write into "
            "it (its files may be replaced) or choose another folder"
        )


def _claim_run_folder(args) -> Path:
    """``--output``, or the first default run folder that is free (rl-zoo3-style run ids)."""
    if args.output:
        out = Path(args.output)
        out.mkdir(parents=True, exist_ok=True)
        return out
    base = DEFAULT_RUNS / args.env / f"{args.algo}_seed{args.seed}"
    for k in range(1, 10_000):
        out = base if k == 1 else base.with_name(f"{base.name}_{k}")
        try:
            out.mkdir(parents=True)
            return out
        except FileExistsError:
            if not _holds_files(out):
                return out
    raise ValueError(f"no free run folder next to {base}")


# Training ---------------------------------------------------------------------
def _callbacks(cfg: TrainConfig, args, out: Path):
    from .callbacks import AtomicCheckpointCallback, CraneEvalCallback

    callbacks = []
    if args.checkpoint_freq > 0:
        callbacks.append(
            AtomicCheckpointCallback(
                save_freq=max(args.checkpoint_freq // cfg.n_envs, 1),
                save_path=str(out / "checkpoints"),
                save_replay_buffer=args.save_replay_buffer,
                save_vecnormalize=cfg.normalize,
            )
        )
    eval_cb = None
    if args.eval_freq > 0 and args.eval_episodes > 0:
        eval_env = make_eval_env(cfg, args.eval_episodes, args.vec_env)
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
    atomic_write_text(path, yaml.safe_dump(json.loads(json.dumps(data)), sort_keys=False))


def _run_info(cfg: TrainConfig, args, model, seconds: float, eval_cb, status: str) -> dict:
    backend = args.vec_env
    if backend == "auto":
        backend = auto_backend(cfg.env_id, cfg.n_envs, cfg.env_wrappers)
    return {
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "env_kwargs": cfg.env_kwargs,
        "seed": args.seed,
        "status": status,
        "total_timesteps": int(model.num_timesteps),
        "train_seconds": round(seconds, 1),
        "vec_env": backend,
        "command": shlex.join(["python", "-m", "agents.train", *args.argv]),
        "hyperparams_source": cfg.source,
        "hyperparams": cfg.to_yaml_dict(),
        "eval_seeds": list(eval_cb.seeds) if eval_cb else [],
        "eval_metrics": eval_cb.last_metrics if eval_cb else {},
        "versions": _versions(),
    }


@contextmanager
def _sigint_ignored():
    """Let a save finish even if Ctrl-C is pressed again (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _save_run(model, out: Path, info: dict) -> None:
    save_model(model, out / "model.zip")
    norm = model.get_vec_normalize_env()
    if norm is not None:
        save_vecnormalize(norm, out / "vecnormalize.pkl")
    _write_yaml(out / "config.yml", info)


def _learn(model, remaining: int, callbacks, args) -> bool:
    """``model.learn``; True if Ctrl-C stopped it."""
    from stable_baselines3.common.callbacks import ProgressBarCallback

    bar = ProgressBarCallback() if args.progress_bar else None
    try:
        model.learn(
            total_timesteps=remaining,
            callback=[*callbacks, *([bar] if bar else [])],
            tb_log_name=f"{args.algo}_{args.env}",
            reset_num_timesteps=not args.resume,
        )
    except KeyboardInterrupt:
        if bar is not None and hasattr(bar, "pbar"):
            bar.pbar.close()
        return True
    return False


def _close(venv) -> None:
    try:
        venv.close()
    except (EOFError, BrokenPipeError, ConnectionError):
        pass  # subprocess workers already gone


def train(args, parser) -> Path:
    """Run training for parsed ``args``; returns the run folder.

    Raises :class:`TrainingInterrupted` after saving the run if Ctrl-C stopped it.
    """
    import torch

    torch.set_num_threads(max(args.torch_threads, 1))
    cfg, model = _prepare(args, parser)
    start = model.num_timesteps if args.resume else 0
    remaining = cfg.n_timesteps - start
    if remaining <= 0:
        parser.error(
            f"--resume checkpoint already has {model.num_timesteps} steps >= --timesteps "
            f"{cfg.n_timesteps}; pass a larger --timesteps"
        )
    _note_rounding(cfg, args, start, remaining)
    out = _claim_run_folder(args)
    callbacks, eval_cb = _callbacks(cfg, args, out)
    _write_yaml(out / "config.yml", _run_info(cfg, args, model, 0.0, eval_cb, "running"))
    started = time.perf_counter()
    try:
        interrupted = _learn(model, remaining, callbacks, args)
        with _sigint_ignored():
            seconds = time.perf_counter() - started
            status = "interrupted" if interrupted else "complete"
            info = _run_info(cfg, args, model, seconds, eval_cb, status)
            _save_run(model, out, info)
            if args.zoo and not interrupted:
                _copy_to_zoo(out, Path(args.zoo_dir) / cfg.env_id, info, eval_cb)
    finally:
        _close(model.get_env())
    if interrupted:
        raise TrainingInterrupted(out, int(model.num_timesteps))
    print(f"trained {cfg.algo} on {cfg.env_id} for {model.num_timesteps} steps in {seconds:.0f} s")
    print(f"saved to {out}")
    return out


# Zoo --------------------------------------------------------------------------
def _copy_atomic(src: Path, dest: Path) -> None:
    with atomic_path(dest) as tmp:
        shutil.copyfile(src, tmp)


def _copy_to_zoo(out: Path, dest: Path, info: dict, eval_cb) -> None:
    """Ship the best eval model if there is one (else the final one) with its stats."""
    best = out / "best" / "best_model.zip"
    use_best = eval_cb is not None and best.is_file()
    src = best if use_best else out / "model.zip"
    dest.mkdir(parents=True, exist_ok=True)
    _copy_atomic(src, dest / "model.zip")
    stats = find_vecnormalize(src)
    for form in (npz_path, pickle_path):
        target = form(dest / "vecnormalize.pkl")
        if stats is not None and form(stats).is_file():
            _copy_atomic(form(stats), target)
        elif target.exists():
            target.unlink()  # stale statistics of an earlier model
    selection = "best mean eval return" if use_best else "final"
    selected = {"model_selection": selection}
    if use_best:  # the run's info describes its final model; this one is the kept one's
        selected.update(
            eval_metrics=eval_cb.best_metrics,
            selected_at_timesteps=eval_cb.best_timesteps,
            best_mean_eval_return=float(eval_cb.best_mean_reward),
        )
    _write_yaml(dest / "config.yml", {**info, **selected})
    print(f"copied {selection} model to {dest}")


# Command line -----------------------------------------------------------------
def _check_args(args, parser) -> None:
    try:
        check_env_id(args.env, args.gym_packages)
    except ValueError as exc:
        parser.error(str(exc))
    if args.resume and not Path(args.resume).is_file():
        parser.error(f"--resume checkpoint {args.resume!r} does not exist")
    if args.hyperparams and not Path(args.hyperparams).is_file():
        parser.error(f"--hyperparams file {args.hyperparams!r} does not exist")
    if args.output:
        _check_output(args, parser)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    args.argv = argv
    try:
        _check_args(args, parser)
        train(args, parser)
    except TrainingInterrupted as stop:
        print(
            f"{PROG}: interrupted at {stop.steps} steps; saved model, statistics and config "
            f"to {stop.out} (continue with --resume {stop.out / 'model.zip'})",
            file=sys.stderr,
        )
        return INTERRUPTED_EXIT_CODE
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted before training started; nothing saved", file=sys.stderr)
        return INTERRUPTED_EXIT_CODE
    return 0


if __name__ == "__main__":
    sys.exit(main())
