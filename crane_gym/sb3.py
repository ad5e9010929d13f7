"""Stable-Baselines3 ``VecEnv`` over a native Gymnasium vector env.

SB3 does not accept Gymnasium vector envs. :class:`SB3VecEnv` adapts one (e.g.
``gym.make_vec("DPCrane-v0", num_envs=16, vectorization_mode="vector_entry_point")``)
with the semantics of SB3's ``DummyVecEnv`` over the same number of scalar envs:

* ``step_wait`` returns ``(obs, rewards float32, dones, infos)`` with one info dict
  per env, exactly the scalar env's info plus ``"TimeLimit.truncated"``; a finished
  env is reset in the same step, its last observation in ``info["terminal_observation"]``
  and its reset info in ``reset_infos``. The native env's autoreset mode is mapped:
  ``SAME_STEP`` uses its ``final_obs``/``final_info``; ``NEXT_STEP`` and ``DISABLED``
  reset the finished instances at once with ``options={"reset_mask": dones}``.
* ``seed(s)`` seeds env ``i`` with ``s + i`` at the next ``reset()``, and
  ``set_options`` passes reset options, as in ``DummyVecEnv``.
* ``get_attr``/``env_method`` go through the native env's ``get_attr``/``call``.
  Per-instance attributes (``state``, ``time``, ``target``, ``np_random``,
  ``params``) come back per env. Other attributes and methods are shared by
  every instance of a native env: ``env_method`` calls the method once for the
  batch, and ``set_attr`` can only set a value for all envs.
* ``env_is_wrapped`` is ``False`` per env (a native env has no per-env wrappers).
  Wrap the adapter in ``VecMonitor`` for episode statistics (``make_sb3_vec_env``
  does by default, like SB3's ``make_vec_env`` wraps each env in ``Monitor``).

``tests/test_sb3_adapter.py`` pins all of this step for step to ``DummyVecEnv``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

__all__ = ["SB3VecEnv", "make_sb3_vec_env", "unbatch_infos"]


def unbatch_infos(infos: dict[str, Any], num_envs: int) -> list[dict[str, Any]]:
    """Split a Gymnasium vector info dict (``key``/``_key`` masks) into per-env dicts.

    Numeric entries become Python scalars (as the scalar env's floats), array rows
    stay arrays, nested dicts are split recursively.
    """
    out: list[dict[str, Any]] = [{} for _ in range(num_envs)]
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        if isinstance(value, dict):
            rows = unbatch_infos(value, num_envs)
        elif not isinstance(value, np.ndarray) or value.dtype == object:
            rows = list(value)
        elif value.ndim == 1:
            rows = value.tolist()
        else:
            rows = list(value)
        mask = infos.get(f"_{key}")
        indices = range(num_envs) if mask is None or mask.all() else np.flatnonzero(mask)
        for i in indices:
            out[i][key] = rows[i]
    return out


class SB3VecEnv(VecEnv):
    """``DummyVecEnv``-equivalent SB3 ``VecEnv`` over a Gymnasium vector env (module docstring)."""

    def __init__(self, venv: gym.vector.VectorEnv):
        if not isinstance(venv, gym.vector.VectorEnv):
            raise ValueError(
                f"venv must be a gymnasium.vector.VectorEnv, got {type(venv).__name__}"
            )
        mode = venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        self.venv = venv
        self.autoreset_mode = AutoresetMode(mode)
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    # Core API ---------------------------------------------------------------
    def reset(self):
        """Reset every env with its pending seed and options (then forget them)."""
        groups: dict[str, list[int]] = {}
        for i, opts in enumerate(self._options):
            groups.setdefault(repr(sorted((opts or {}).items())), []).append(i)
        obs = None
        for members in groups.values():
            obs = self._reset_group(members, obs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def _reset_group(self, members: list[int], obs):
        """Reset the envs in ``members``, which share the same reset options."""
        options = dict(self._options[members[0]] or {})
        n = self.num_envs
        if len(members) < n:
            mask = np.zeros(n, dtype=bool)
            mask[members] = True
            options["reset_mask"] = mask
        seeds = [self._seeds[i] if i in members else None for i in range(n)]
        new_obs, infos = self.venv.reset(seed=seeds, options=options or None)
        rows = unbatch_infos(infos, n)
        for i in members:
            self.reset_infos[i] = rows[i]
        if obs is None:
            return np.array(new_obs)
        obs[members] = new_obs[members]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        obs = np.array(obs)
        n = self.num_envs
        dones = np.logical_or(terminated, truncated)
        final_infos = infos.pop("final_info", None)
        final_obs = infos.pop("final_obs", None)
        infos.pop("_final_info", None)
        infos.pop("_final_obs", None)
        step_infos = unbatch_infos(infos, n)
        if dones.any():
            if self.autoreset_mode == AutoresetMode.SAME_STEP:
                final_rows = unbatch_infos(final_infos, n)
                for i in np.flatnonzero(dones):
                    self.reset_infos[i] = step_infos[i]
                    step_infos[i] = final_rows[i]
                    step_infos[i]["terminal_observation"] = final_obs[i]
            else:
                reset_obs, reset_infos = self.venv.reset(options={"reset_mask": dones})
                reset_rows = unbatch_infos(reset_infos, n)
                for i in np.flatnonzero(dones):
                    step_infos[i]["terminal_observation"] = obs[i].copy()
                    self.reset_infos[i] = reset_rows[i]
                obs[dones] = reset_obs[dones]
        # Insertion order as DummyVecEnv: info, TimeLimit.truncated, terminal_observation.
        for i in range(n):
            info = step_infos[i]
            terminal = info.pop("terminal_observation", None)
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if terminal is not None:
                info["terminal_observation"] = terminal
        return obs, np.asarray(rewards, dtype=np.float32).copy(), dones.copy(), step_infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.render_mode != "rgb_array":
            return [None] * self.num_envs
        return list(self.venv.render())

    # Attribute access ---------------------------------------------------------
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        values = self._venv_attr(attr_name)
        return [values[i] for i in self._get_indices(indices)]

    def _venv_attr(self, attr_name: str) -> tuple:
        getter = getattr(self.venv, "get_attr", None)
        if getter is not None:
            return tuple(getter(attr_name))
        return (getattr(self.venv, attr_name),) * self.num_envs

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        targets = list(self._get_indices(indices))
        if sorted(targets) != list(range(self.num_envs)):
            raise ValueError(
                f"set_attr({attr_name!r}) on a native vector env sets the value for all envs; "
                f"indices {targets} select only some"
            )
        self.venv.set_attr(attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        results = self.venv.call(method_name, *method_args, **method_kwargs)
        return [results[i] for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None):
        return [False for _ in self._get_indices(indices)]

    def has_attr(self, attr_name: str) -> bool:
        return hasattr(self.venv.unwrapped, attr_name)


def make_sb3_vec_env(
    env_id: str,
    n_envs: int = 1,
    *,
    seed: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
    monitor: bool = True,
    autoreset_mode: AutoresetMode = AutoresetMode.NEXT_STEP,
):
    """An SB3 ``VecEnv`` over ``gym.make_vec(env_id, n_envs, "vector_entry_point")``.

    The drop-in for SB3's ``make_vec_env(env_id, n_envs, seed=, env_kwargs=)``:
    ``seed`` seeds env ``i`` with ``seed + i`` at the first reset, and ``monitor``
    adds ``VecMonitor`` (episode returns and lengths in ``info["episode"]``).
    """
    venv = gym.make_vec(
        env_id,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode=autoreset_mode,
        **(env_kwargs or {}),
    )
    env = SB3VecEnv(venv)
    if seed is not None:
        env.seed(seed)
    return VecMonitor(env) if monitor else env
