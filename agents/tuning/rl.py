"""RL hyperparameter studies for ``agents.train``: short trainings, pruned on their evaluations.

A trial starts from the env's entry in ``agents/hyperparams/<algo>.yml`` (or
``--hyperparams``), applies ``--hyperparam`` overrides, then the values rl-zoo3's
sampler for the algorithm draws (:data:`rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER`,
turned back into entry values: ``policy_kwargs`` as a ``dict(...)`` string, TD3's
action noise as ``noise_type``/``noise_std``), trains ``--timesteps`` steps and
evaluates every ``--eval-freq`` steps on the tuning seeds
(:data:`agents.scenarios.TUNE_SEED_START` onward) with
:class:`agents.callbacks.CraneEvalCallback`. Each evaluation's mean return is reported
to the trial; the median pruner (rl-zoo3's setting: warm-up of a third of the
evaluations) stops a trial that falls below the median of the earlier trials at the
same evaluation. The trial's value is its last mean return (maximised).

The best trial's entry is written as ``best_hyperparams.yml``, an rl-zoo3 file with
one entry for the env id: ``python -m agents.train --algo <algo> --env <id>
--hyperparams runs/tune/<study>/best_hyperparams.yml``.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import optuna
import yaml

from ..atomic import atomic_write_text
from ..callbacks import CraneEvalCallback
from ..config import ALGOS, check_algo_keys, load_train_config, resolve_class
from ..envs import (
    check_env_id,
    make_eval_env,
    make_vec_env,
    parse_env_kwargs,
    wrap_vecnormalize,
)
from ..scenarios import TUNE_SEED_START
from .outputs import write_plots, write_trials

__all__ = ["PruningEvalCallback", "RLTrials", "kwargs_string", "run_rl", "sample_entry"]

HYPERPARAMS_ATTR = "hyperparams"


# Sampling -----------------------------------------------------------------------
def _literal(value) -> str:
    if isinstance(value, type):
        return f"nn.{value.__name__}"
    if isinstance(value, Mapping):
        return kwargs_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    if isinstance(value, (bool, int, float, str)) or value is None:
        return repr(value)
    raise ValueError(f"cannot write {value!r} into a kwargs string")


def kwargs_string(kwargs: Mapping) -> str:
    """``{"net_arch": [64], "activation_fn": nn.ReLU}`` as
    ``"dict(net_arch=[64], activation_fn=nn.ReLU)"``
    (the form :func:`agents.config.parse_kwargs_string` reads)."""
    return "dict(" + ", ".join(f"{k}={_literal(v)}" for k, v in kwargs.items()) + ")"


def sample_entry(trial, algo: str, n_actions: int, n_envs: int) -> dict:
    """rl-zoo3's sample for ``algo`` as hyperparameter-file values."""
    try:
        from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER
    except ImportError:
        raise ValueError("tune rl uses rl-zoo3's samplers: pip install crane-gym[zoo]") from None
    raw = HYPERPARAMS_SAMPLER[algo](trial, n_actions, n_envs, {"using_her_replay_buffer": False})
    out = {}
    for key, value in raw.items():
        if key == "action_noise":
            continue
        out[key] = kwargs_string(value) if key == "policy_kwargs" else _number(value)
    if "noise_type" in trial.params:  # TD3: the sampled noise, or none
        out["noise_type"] = trial.params["noise_type"]
        out["noise_std"] = float(trial.params["noise_std"])
    return out


def _number(value):
    return value.item() if isinstance(value, np.generic) else value


# Training ------------------------------------------------------------------------
class PruningEvalCallback(CraneEvalCallback):
    """:class:`~agents.callbacks.CraneEvalCallback` that reports each evaluation's mean
    return to an Optuna trial (step = evaluation number, as rl-zoo3) and stops training
    when the trial's pruner says so."""

    def __init__(self, trial, eval_env, seeds, **kwargs):
        super().__init__(eval_env, seeds, **kwargs)
        self.trial = trial
        self.evaluations_done = 0
        self.is_pruned = False

    def _on_step(self) -> bool:
        before = len(self.evaluations_metrics)
        keep_going = super()._on_step()
        if len(self.evaluations_metrics) > before:
            self.evaluations_done += 1
            self.trial.report(float(self.last_mean_reward), self.evaluations_done)
            if self.trial.should_prune():
                self.is_pruned = True
                return False
        return keep_going


class RLTrials:
    """The RL study's ``suggest`` and ``evaluate`` (one trial at a time)."""

    def __init__(self, args):
        check_env_id(args.env)
        for name in ("timesteps", "eval_freq", "eval_episodes"):
            if getattr(args, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} must be >= 1")
        self.args = args
        cfg = load_train_config(args.algo, args.env, args.hyperparams)
        for item in args.hyperparam:
            key, sep, text = item.partition("=")
            if not sep or not key:
                raise ValueError(f"--hyperparam entries must look like key=value, got {item!r}")
            check_algo_keys([key], cfg.algo, f"--hyperparam {item}")
            cfg.override(key, yaml.safe_load(text))
        cfg.env_kwargs = {**cfg.env_kwargs, **parse_env_kwargs(args.env_kwargs)}
        if args.n_envs is not None:
            cfg.n_envs = args.n_envs
        self.full_timesteps = cfg.n_timesteps  # what a full training of the best entry runs
        cfg.n_timesteps = args.timesteps
        self.base = cfg
        self.seeds = list(range(TUNE_SEED_START, TUNE_SEED_START + args.eval_episodes))
        venv = self._train_env(cfg)
        self.n_actions = int(np.prod(venv.action_space.shape))
        venv.close()

    def config(self) -> dict:
        a = self.args
        return {
            "kind": "rl",
            "algo": a.algo,
            "env": a.env,
            "base": self.base.to_yaml_dict(),
            "source": self.base.source,
            "eval_freq": a.eval_freq,
            "eval_seeds": {"start": self.seeds[0], "count": len(self.seeds)},
            "train_seed": a.train_seed,
        }

    def default_name(self) -> str:
        return f"rl-{self.args.algo}-{self.args.env}"

    def pruner(self):
        if self.args.pruner == "none":
            return optuna.pruners.NopPruner()
        evaluations = max(self.args.timesteps // self.args.eval_freq, 1)
        return optuna.pruners.MedianPruner(
            n_startup_trials=self.args.n_startup_trials, n_warmup_steps=evaluations // 3
        )

    def _train_env(self, cfg):
        venv = make_vec_env(
            cfg.env_id,
            cfg.n_envs,
            self.args.train_seed,
            cfg.env_kwargs,
            cfg.env_wrappers,
            self.args.vec_env,
        )
        if cfg.normalize:
            venv = wrap_vecnormalize(venv, cfg.normalize_kwargs, None, training=True)
        return venv

    def _eval_env(self, cfg):
        return make_eval_env(cfg, len(self.seeds), self.args.vec_env)

    def entry(self, values: Mapping):
        """The base entry with ``values`` applied (a fresh :class:`TrainConfig`)."""
        cfg = copy.deepcopy(self.base)
        for key, value in values.items():
            cfg.override(key, value)
        return cfg

    def suggest(self, trial) -> dict:
        values = sample_entry(trial, self.base.algo, self.n_actions, self.base.n_envs)
        trial.set_user_attr(HYPERPARAMS_ATTR, values)
        return values

    def evaluate(self, trials: Sequence, payloads: Sequence[Mapping]) -> list:
        return [self._train(trial, values) for trial, values in zip(trials, payloads)]

    def _train(self, trial, values: Mapping):
        import torch

        torch.set_num_threads(max(self.args.torch_threads, 1))
        cfg = self.entry(values)
        check_algo_keys(cfg.algo_kwargs, cfg.algo, "sampled hyperparameters")
        venv, eval_env = self._train_env(cfg), self._eval_env(cfg)
        try:
            model = resolve_class(ALGOS[cfg.algo], "algo")(
                cfg.policy,
                venv,
                seed=self.args.train_seed,
                device=self.args.device,
                verbose=0,
                **cfg.model_kwargs(self.n_actions),
            )
            callback = PruningEvalCallback(
                trial,
                eval_env,
                self.seeds,
                eval_freq=max(self.args.eval_freq // cfg.n_envs, 1),
                verbose=0,
            )
            model.learn(total_timesteps=cfg.n_timesteps, callback=callback)
        finally:
            venv.close()
            eval_env.close()
        if callback.is_pruned:
            return optuna.TrialPruned()
        if callback.evaluations_done == 0:
            raise ValueError(
                f"--eval-freq {self.args.eval_freq} exceeds the steps trained ({cfg.n_timesteps}): "
                "no evaluation, no value"
            )
        return float(callback.last_mean_reward)


def run_rl(args, options, prog: str) -> Path:
    """Run (or continue) an RL study with :class:`~agents.tuning.study.StudyOptions`
    ``options``; returns its run folder."""
    trials = RLTrials(args)
    name = args.study_name or trials.default_name()
    study, heartbeat, run_dir, _ = options.open(name, "maximize", trials.config(), trials.pruner())
    options.run(study, heartbeat, trials.suggest, trials.evaluate)
    write_trials(study, run_dir)
    sampled = [
        t
        for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
        if HYPERPARAMS_ATTR in t.user_attrs  # trials of this command (not added by hand)
    ]
    if sampled:
        best = (max if study.direction.name == "MAXIMIZE" else min)(sampled, key=lambda t: t.value)
        cfg = trials.entry(best.user_attrs[HYPERPARAMS_ATTR])
        cfg.n_timesteps = trials.full_timesteps
        entry = cfg.to_yaml_dict()
        text = (
            f"# Best trial {best.number} of study {name} (mean return {best.value:.4g} on the "
            f"tuning seeds); written by {prog} rl.\n"
            + yaml.safe_dump({args.env: entry}, sort_keys=False)
        )
        atomic_write_text(run_dir / "best_hyperparams.yml", text)
        print(f"best of {name}: return {best.value:.4g} (trial {best.number})")
    if options.plots:
        write_plots(study, run_dir, prog)
    print(f"study {name}: {run_dir}")
    return run_dir
