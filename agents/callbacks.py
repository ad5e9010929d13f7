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
    """Run one episode per seed on a single-env VecEnv.

    Returns ``(returns, lengths, metric_rows)``; the metrics are computed by
    :func:`crane_gym.metrics.episode_metrics` on the env-step grid (state before
    each step, force applied during it).
    """
    if venv.num_envs != 1:
        raise ValueError(f"evaluation needs a VecEnv with one env, got {venv.num_envs}")
    base = venv.unwrapped
    returns, lengths, rows = [], [], []
    for seed in seeds:
        venv.seed(int(seed))
        obs = venv.reset()
        info = base.reset_infos[0]
        states, times, forces, xis = [info["state"]], [info["time"]], [], []
        xi0 = _xi_from_info(info)
        if xi0 is not None:
            xis.append(xi0)
        total, steps, state, done, terminated = 0.0, 0, None, False, False
        episode_start = np.ones(1, dtype=bool)
        while not done:
            action, state = model.predict(
                obs, state=state, episode_start=episode_start, deterministic=deterministic
            )
            obs, reward, dones, infos = venv.step(action)
            episode_start = dones
            info, done = infos[0], bool(dones[0])
            total += float(reward[0])
            steps += 1
            forces.append(info["force"])
            if done:
                terminated = not info.get("TimeLimit.truncated", False)
            else:
                states.append(info["state"])
                times.append(info["time"])
                xi = _xi_from_info(info)
                if xi is not None:
                    xis.append(xi)
        xi_arr = np.asarray(xis) if len(xis) == len(times) else None
        traj = Trajectory(
            np.asarray(times),
            np.asarray(states),
            np.asarray(forces),
            float(info["target"]),
            terminated=terminated,
            xi=xi_arr,
        )
        returns.append(total)
        lengths.append(steps)
        rows.append(episode_metrics(traj))
    return returns, lengths, rows


class CraneEvalCallback(EvalCallback):
    """``EvalCallback`` on fixed held-out seeds that also logs the paper's metrics.

    Every ``eval_freq`` calls it runs one deterministic episode per seed in ``seeds``
    (so every evaluation sees the same starts and disturbances), logs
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
            self._save_best()
            if self.callback_on_new_best is not None:
                continue_training = self.callback_on_new_best.on_step()
        if self.callback is not None:
            continue_training = continue_training and self._on_event()
        return continue_training

    def _sync_normalization(self) -> None:
        """Copy the training VecNormalize statistics to the eval env's (the two VecEnv
        stacks may differ below it: native adapter for training, DummyVecEnv here)."""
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
