"""Training callbacks: evaluation on fixed held-out seeds with the paper's metrics, and
checkpoints written atomically."""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Sequence

import numpy as np
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize

from crane_gym.metrics import TRACKING_METRICS, Trajectory, episode_metrics

from .atomic import atomic_writer
from .checkpoints import save_checkpoint

__all__ = ["LOGGED_METRICS", "AtomicCheckpointCallback", "CraneEvalCallback", "evaluate_on_seeds"]

#: Metrics logged to TensorBoard under ``eval/`` (means over the eval episodes).
LOGGED_METRICS = (
    *TRACKING_METRICS,
    "mae_force",
    "mse_force",
    "peak_force",
    "peak_payload",
    "success",
)


def _xi_from_info(info: dict) -> float | None:
    value = info.get("xi")
    if value is None and isinstance(info.get("controller"), dict):
        value = info["controller"].get("xi")
    return None if value is None else float(np.asarray(value).reshape(-1)[0])


def evaluate_on_seeds(model, venv: VecEnv, seeds: Sequence[int], deterministic: bool = True):
    """Run one episode per seed, ``venv.num_envs`` episodes at a time.

    Instance ``i`` of a batch runs seed ``first + i`` (``VecEnv.seed``), so with more
    than one env the seeds of a batch must be consecutive; the instances left over in
    the last batch run and are discarded. Returns ``(returns, lengths, metric_rows)`` in
    the order of ``seeds``; the metrics are computed by
    :func:`crane_gym.metrics.episode_metrics` on the env-step grid (state before each
    step, force applied during it). A batch on the native vector env gives what one
    env gives seed by seed (``tests/test_agents.py``), at a fraction of the time.
    """
    seeds = [int(s) for s in seeds]
    n = venv.num_envs
    returns, lengths, rows = [], [], []
    for first in range(0, len(seeds), n):
        batch = seeds[first : first + n]
        if batch != list(range(batch[0], batch[0] + len(batch))):
            raise ValueError(f"a batch of {n} eval episodes needs consecutive seeds, got {batch}")
        for episode in _run_batch(model, venv, batch, deterministic):
            returns.append(episode.total)
            lengths.append(episode.steps)
            rows.append(episode_metrics(episode.trajectory()))
    return returns, lengths, rows


class _EpisodeRecord:
    """One eval episode's return and env-step record, from its reset info on."""

    def __init__(self, info: dict):
        self.states, self.times, self.forces, self.xis = [info["state"]], [info["time"]], [], []
        self._add_xi(info)
        self.total, self.steps, self.terminated = 0.0, 0, False
        self.target = float(info["target"])

    def _add_xi(self, info: dict) -> None:
        xi = _xi_from_info(info)
        if xi is not None:
            self.xis.append(xi)

    def add(self, reward: float, info: dict, done: bool) -> None:
        self.total += reward
        self.steps += 1
        self.forces.append(info["force"])
        if done:
            self.terminated = not info.get("TimeLimit.truncated", False)
        else:
            self.states.append(info["state"])
            self.times.append(info["time"])
            self._add_xi(info)

    def trajectory(self) -> Trajectory:
        xi = np.asarray(self.xis) if len(self.xis) == len(self.times) else None
        return Trajectory(
            np.asarray(self.times),
            np.asarray(self.states),
            np.asarray(self.forces),
            self.target,
            terminated=self.terminated,
            xi=xi,
        )


def _run_batch(model, venv: VecEnv, seeds: list[int], deterministic: bool) -> list:
    """Env ``i`` of ``venv`` runs one episode from ``seeds[i]`` (consecutive); the
    envs beyond ``len(seeds)`` run along, unrecorded."""
    venv.seed(seeds[0])
    obs = venv.reset()
    base = venv.unwrapped
    episodes = [_EpisodeRecord(base.reset_infos[i]) for i in range(len(seeds))]
    running = np.zeros(venv.num_envs, dtype=bool)
    running[: len(seeds)] = True
    state, episode_start = None, np.ones(venv.num_envs, dtype=bool)
    while running.any():
        action, state = model.predict(
            obs, state=state, episode_start=episode_start, deterministic=deterministic
        )
        obs, rewards, dones, infos = venv.step(action)
        episode_start = dones
        for i in np.flatnonzero(running):
            episodes[i].add(float(rewards[i]), infos[i], bool(dones[i]))
        running &= ~dones
    return episodes


class CraneEvalCallback(EvalCallback):
    """``EvalCallback`` on fixed held-out seeds that also logs the paper's metrics.

    Every ``eval_freq`` calls it runs one deterministic episode per seed in ``seeds``
    (so every evaluation sees the same starts and disturbances; with ``eval_env``'s
    ``num_envs`` at a time, see :func:`evaluate_on_seeds`), logs
    ``eval/mean_reward`` and ``eval/<metric>`` for :data:`LOGGED_METRICS`, appends to
    ``evaluations.npz`` and saves ``best_model.zip`` with its VecNormalize statistics
    (``best_model_vecnormalize.pkl``) when the mean reward improves.
    """

    def __init__(self, eval_env: VecEnv, seeds: Sequence[int], **kwargs):
        seeds = [int(s) for s in seeds]
        if not seeds:
            raise ValueError("CraneEvalCallback.seeds must not be empty")
        kwargs.setdefault("warn", False)
        super().__init__(eval_env, n_eval_episodes=len(seeds), **kwargs)
        self.seeds = seeds
        self.last_metrics: dict[str, float] = {}
        self.evaluations_metrics: list[dict[str, float]] = []
        self.best_metrics: dict[str, float] = {}  # of the evaluation that kept the best model
        self.best_timesteps: int | None = None

    def _on_step(self) -> bool:
        if not (self.eval_freq > 0 and self.n_calls % self.eval_freq == 0):
            return True
        self._sync_normalization()
        returns, lengths, rows = evaluate_on_seeds(
            self.model, self.eval_env, self.seeds, self.deterministic
        )
        self.last_metrics = {k: float(np.mean([r[k] for r in rows])) for k in LOGGED_METRICS}
        self.evaluations_metrics.append(self.last_metrics)
        mean_reward = float(np.mean(returns))
        self.last_mean_reward = mean_reward
        self._log(returns, lengths)
        if self.verbose >= 1:
            print(
                f"Eval num_timesteps={self.num_timesteps}, return={mean_reward:.2f}, "
                f"MAE x={self.last_metrics['mae_position']:.4f} m, "
                f"MAE th_p={self.last_metrics['mae_payload']:.4f} rad"
            )
        continue_training = True
        if mean_reward > self.best_mean_reward:
            self.best_mean_reward = mean_reward
            self.best_metrics, self.best_timesteps = self.last_metrics, int(self.num_timesteps)
            self._save_best()
            if self.callback_on_new_best is not None:
                continue_training = self.callback_on_new_best.on_step()
        if self.callback is not None:
            continue_training = continue_training and self._on_event()
        return continue_training

    def _sync_normalization(self) -> None:
        """Copy the training VecNormalize statistics to the eval env's (the two VecEnv
        stacks may differ below it, e.g. in their number of envs)."""
        train_norm = self.model.get_vec_normalize_env()
        if train_norm is None:
            return
        eval_norm = self.eval_env
        while not isinstance(eval_norm, VecNormalize):
            if not isinstance(eval_norm, VecEnvWrapper):
                raise ValueError("the training env normalizes, the eval env must too")
            eval_norm = eval_norm.venv
        eval_norm.obs_rms = copy.deepcopy(train_norm.obs_rms)
        eval_norm.ret_rms = copy.deepcopy(train_norm.ret_rms)

    def _log(self, returns, lengths) -> None:
        self.logger.record("eval/mean_reward", float(np.mean(returns)))
        self.logger.record("eval/mean_ep_length", float(np.mean(lengths)))
        for key, value in self.last_metrics.items():
            name = "success_rate" if key == "success" else key
            if math.isfinite(value):
                self.logger.record(f"eval/{name}", value)
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        if self.log_path is not None:
            self.evaluations_timesteps.append(self.num_timesteps)
            self.evaluations_results.append(list(returns))
            self.evaluations_length.append(list(lengths))
            metrics = {
                f"metric_{k}": [m[k] for m in self.evaluations_metrics] for k in LOGGED_METRICS
            }
            target = str(self.log_path)  # np.savez's name: ".npz" appended if missing
            target = target if target.endswith(".npz") else f"{target}.npz"
            with atomic_writer(target) as fh:
                np.savez(
                    fh,
                    timesteps=self.evaluations_timesteps,
                    results=self.evaluations_results,
                    ep_lengths=self.evaluations_length,
                    **metrics,
                )

    def _save_best(self) -> None:
        if self.best_model_save_path is None:
            return
        folder = self.best_model_save_path
        save_checkpoint(
            self.model,
            os.path.join(folder, "best_model.zip"),
            stats_path=os.path.join(folder, "best_model_vecnormalize.pkl"),
        )


class AtomicCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` (same file names) with every file written
    atomically, the model zip last (:func:`agents.checkpoints.save_checkpoint`)."""

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq != 0:
            return True
        buffer = None
        if self.save_replay_buffer and getattr(self.model, "replay_buffer", None) is not None:
            buffer = self._checkpoint_path("replay_buffer_", extension="pkl")
        stats = self._checkpoint_path("vecnormalize_", extension="pkl")
        path = save_checkpoint(
            self.model,
            self._checkpoint_path(extension="zip"),
            stats_path=stats if self.save_vecnormalize else None,
            buffer_path=buffer,
        )
        if self.verbose >= 2:
            print(f"Saving model checkpoint to {path}")
        return True
