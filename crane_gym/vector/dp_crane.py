"""``DPCrane`` as a native Gymnasium vector env: ``N`` cranes advanced by one batched RK4.

The scalar :class:`~crane_gym.envs.dp_crane.DPCraneEnv` and this class are built
from the same :class:`~crane_gym.config.CraneConfig` (so both accept and reject
exactly the same arguments) and share the episode bookkeeping of
:class:`~crane_gym.episodes.EpisodeBook`: reset draws, observation, reward, info
rows, action checks, termination and the reference. Only the integrator differs:
here one batched RK4 (:class:`~crane_gym.straight_line.BatchedRK4`, the traced form
of :mod:`crane_gym.physics`, pinned equal) advances all instances.

Conventions (Gymnasium 1.x):

* ``metadata["autoreset_mode"]`` is ``NEXT_STEP`` by default, like Gymnasium's own
  vector envs: the step after an episode ends resets that instance, ignores its
  action and returns its reset observation with reward 0. ``autoreset_mode=`` also
  accepts ``SAME_STEP`` (``info["final_obs"]``/``info["final_info"]``) and
  ``DISABLED`` (reset with ``options={"reset_mask": mask}``), as ``SyncVectorEnv``.
* ``reset(seed=s)`` seeds instance ``i`` with ``s + i``, so the vector env equals
  ``N`` scalar envs reset with those seeds (``tests/test_vector.py`` pins this).
  A list of seeds (``None`` keeps an instance's generator) is accepted too.
* Infos are Gymnasium's vector dicts: every key holds an array over instances and
  ``"_key"`` marks which instances have it (``termination_reason`` only where an
  instance terminated).
* Every instance has its own generator: initial states and unmatched-disturbance
  draws are independent across instances.
* Scenarios (``scenario=``) behave as in the scalar env, per instance: each
  instance draws its start, plant (written into per-instance coefficient arrays),
  gusts and sensor noise from its own generator in the scalar env's order, so the
  vector env equals ``N`` scalar envs under every scenario too.
* A non-finite or wrongly shaped action raises ``ValueError`` before anything
  moves. A diverging instance terminates with ``"non_finite_state"`` and keeps its
  last finite state; the other instances are unaffected.
* ``add_substep_listener(fn)`` calls ``fn(state, applied_input, t, unmatched, active)``
  at every substep, before it is integrated, as the scalar env's listeners: ``(N, 6)``
  true states at its start (a copy), ``(N,)`` applied inputs and times, ``(N, 3)``
  unmatched accelerations, and which instances integrate it (a finished instance
  waits for its reset with its state frozen).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import physics, straight_line
from ..config import CraneConfig
from ..episodes import (
    BLOW_UP,
    EpisodeBook,
    HeldUnmatched,
    MatchedForceTable,
    SubstepListeners,
    checked_actions,
    vector_info,
)
from ..params import TABLE2, CraneParams
from ..protocols import Capability, has_capability

__all__ = [
    "DPCraneVectorEnv",
    "SubstepInput",
    "VectorInputFn",
    "instance_seeds",
    "make_dp_crane_vector",
]

#: ``input_fn(state (N, 6), t (N,)) -> (N,)`` physical inputs, called at every substep.
VectorInputFn = Callable[[np.ndarray, np.ndarray], np.ndarray]
#: What the integrator calls at every substep: ``(state, t, active) -> (inputs, trig)``,
#: ``trig`` being ``physics.trig`` of ``state`` if the caller computed it, else ``None``.
SubstepInput = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple]
#: ``listener(state (N, 6), applied_input (N,), t (N,), unmatched (N, 3), active (N,))``.
VectorSubstepListener = Callable[..., None]

#: Attributes that differ between instances (``get_attr`` returns one value per instance).
PER_INSTANCE_ATTRS = ("state", "measured_state", "time", "target", "np_random", "params")


def _read_only(view: np.ndarray) -> np.ndarray:
    """``view`` made read-only: an ``input_fn`` sees the integrator's own state."""
    view.flags.writeable = False
    return view


def instance_seeds(seed, n: int) -> list[int | None]:
    """Each of ``n`` instances' seed from a ``reset(seed=...)``: ``None`` for all, ``s + i``
    for one int ``s``, or a sequence of ``n`` (ints or ``None``)."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed must be an int or a sequence of {n} seeds, got {len(seeds)}")
    return seeds


class DPCraneVectorEnv(SubstepListeners, VectorEnv):
    """``num_envs`` independent DPCrane instances stepped together (see the module docstring).

    Takes every keyword of :class:`~crane_gym.envs.dp_crane.DPCraneEnv`; ``params``
    may also be a sequence of ``num_envs`` :class:`~crane_gym.params.CraneParams`
    (one plant per instance, e.g. for domain randomisation; ``nominal_params``
    stays shared). ``max_episode_steps`` truncates like ``gymnasium.make``'s
    ``TimeLimit``.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 100,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        params: CraneParams | Sequence[CraneParams] = TABLE2,
        **env_kwargs: Any,
    ):
        self.num_envs = self._check_num_envs(num_envs)
        self.autoreset_mode = self._check_autoreset_mode(autoreset_mode)
        plants = self._per_instance_params(params)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        config = CraneConfig.from_named_kwargs(type(self).__name__, plants[0], env_kwargs)
        self.config = config
        self.render_mode = render_mode
        self.max_episode_steps = self._check_max_steps(max_episode_steps)
        self.metadata = {
            **type(self).metadata,
            "render_fps": config.render_fps,
            "autoreset_mode": self.autoreset_mode,
        }
        self._expose(config)
        self.book = EpisodeBook(config, self.num_envs, plants)
        self.coefs, self._actuator_params = self._plant_arrays(plants, config.randomised_plant)
        self.force_scale = self._shared_or_rows(self.book.force_scale)
        self._rk4 = straight_line.BatchedRK4(self.coefs, self.num_envs)
        substeps = config.max_substeps + config.n_substeps
        self._matched_table = MatchedForceTable.of(self.matched_disturbance, self.dt, substeps)
        self._unmatched = HeldUnmatched(self.unmatched_disturbance, self.dt, substeps)

        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        bound = config.observation_bounds()
        self._set_spaces(spaces.Box(-bound, bound, dtype=np.float32))

        n = self.num_envs
        self._rngs: list[np.random.Generator] | None = None
        self._autoreset = np.zeros(n, dtype=bool)
        self._never_reset = np.ones(n, dtype=bool)
        self._sample_t = np.zeros(n)
        self._renderer = None

    def _expose(self, config: CraneConfig) -> None:
        """The configuration's parts as attributes (as the scalar env has them)."""
        vars(self).update(config.parts())

    def _set_spaces(self, single_observation_space: spaces.Box) -> None:
        self.single_observation_space = single_observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(single_observation_space, self.num_envs)

    # Construction helpers -------------------------------------------------
    @staticmethod
    def _check_num_envs(num_envs) -> int:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        return int(num_envs)

    @staticmethod
    def _check_autoreset_mode(mode) -> AutoresetMode:
        try:
            return AutoresetMode(mode)
        except ValueError as exc:
            allowed = [m.value for m in AutoresetMode]
            raise ValueError(f"autoreset_mode must be one of {allowed}, got {mode!r}") from exc

    @staticmethod
    def _check_max_steps(max_episode_steps) -> int | None:
        if max_episode_steps is None:
            return None
        if isinstance(max_episode_steps, bool) or int(max_episode_steps) != max_episode_steps:
            raise ValueError(f"max_episode_steps must be a positive int, got {max_episode_steps!r}")
        if max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
        return int(max_episode_steps)

    def _per_instance_params(self, params) -> list[CraneParams]:
        if isinstance(params, CraneParams):
            return [params] * self.num_envs
        plants = list(params)
        if len(plants) != self.num_envs:
            raise ValueError(
                f"params must be one CraneParams or a sequence of num_envs={self.num_envs}, "
                f"got a sequence of {len(plants)}"
            )
        for i, p in enumerate(plants):
            if not isinstance(p, CraneParams):
                raise ValueError(f"params[{i}] must be a CraneParams, got {type(p).__name__}")
        return plants

    def _plant_arrays(self, plants, per_instance: bool):
        """Coefficients and actuator parameters: floats when all plants are equal (and
        not ``per_instance``, which a scenario's per-episode draws need)."""
        coefs_of = self.config.coefficients
        if not per_instance and all(p == plants[0] for p in plants):
            return coefs_of(plants[0]), plants[0]
        coefs = physics.stack_coefficients([coefs_of(p) for p in plants])
        actuator_params = SimpleNamespace(
            voltage_gain=np.array([p.voltage_gain for p in plants]),
            back_emf_damping=np.array([p.back_emf_damping for p in plants]),
        )
        return coefs, actuator_params

    def _shared_or_rows(self, rows: np.ndarray):
        """A float when every instance has the same value, else the ``(N,)`` rows."""
        return float(rows[0]) if (rows == rows[0]).all() else rows

    # Read-only views ------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The ``(N, 6)`` true states (a copy)."""
        return self.book.state.copy()

    @property
    def time(self) -> np.ndarray:
        """Simulated time of each instance's episode [s], shape ``(N,)``."""
        return self.book.time

    @property
    def target(self) -> np.ndarray:
        return self.book.reference.target.copy()

    @property
    def params(self) -> list[CraneParams]:
        return list(self.book.plants)

    @property
    def measured_state(self) -> np.ndarray:
        """The ``(N, 6)`` states the sensor reads (the true ones without a sensor model)."""
        return self.book.measured.copy()

    def reference_state(self, t=None) -> np.ndarray:
        """Desired ``(N, 6)`` states ``X^d(t)`` at times ``t`` (default: each instance's time)."""
        return self.book.reference_state(t)

    def reference_rate(self, t) -> np.ndarray | None:
        """``dX^d/dt`` rows ``[x_d', x_d'', 0, 0, 0, 0]`` at times ``t`` (``None`` for a step)."""
        return self.book.reference_rate(t)

    def integrator_sources(self) -> dict[str, str]:
        """The generated source of the batched RK4 kernels compiled so far (they are
        made on first use; see :mod:`crane_gym.straight_line`)."""
        return self._rk4.sources()

    def force_of_input(self, u, v):
        """``(N,)`` cart forces [N] that inputs ``u`` give at cart speeds ``v``."""
        return self.actuator.force_from_input(self._actuator_params, u, v)

    # Seeding and reset ----------------------------------------------------
    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        """Reset all instances, or those in ``options["reset_mask"]`` (bool, shape ``(N,)``).

        ``options`` may also hold ``"initial_state"`` (6 floats, or ``(N, 6)``) and
        ``"target"`` (a float or ``(N,)``), as the scalar env's reset options. Bad
        options raise ``ValueError`` before anything changes.
        """
        options = dict(options or {})
        mask = self._reset_mask(options.pop("reset_mask", None))
        seeds = instance_seeds(seed, self.num_envs)
        targets, initial = self.book.check_reset_options(options, vector=True)
        if isinstance(seed, (int, np.integer)):
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        if self._rngs is None:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        else:
            for i in np.flatnonzero(mask):
                if seeds[i] is not None:
                    self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._reset_instances(mask, targets, initial)
        self._autoreset[mask] = False
        self._never_reset[mask] = False
        return self._observations(), self._infos(mask, None, None)

    def _reset_mask(self, reset_mask) -> np.ndarray:
        if reset_mask is None:
            return np.ones(self.num_envs, dtype=bool)
        mask = np.asarray(reset_mask)
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
            raise ValueError(
                f"options['reset_mask'] must be a bool array of shape ({self.num_envs},), "
                f"got dtype {mask.dtype} shape {mask.shape}"
            )
        if not mask.any():
            raise ValueError("options['reset_mask'] must select at least one instance")
        return mask

    def _reset_instances(self, mask: np.ndarray, targets=None, initial=None) -> None:
        """Start new episodes for the instances in ``mask``, drawing from their generators."""
        book = self.book
        if targets is None:
            targets, initial = [self.config.target] * self.num_envs, [None] * self.num_envs
        wind_rngs, sensor_rngs, unmatched_rngs = book.start(mask, self._rngs, targets, initial)
        if self.config.randomised_plant:
            for i in np.flatnonzero(mask).tolist():
                self._write_plant(i, book.plants[i])
        rows = None if mask.all() else mask
        self.unmatched_disturbance.reset(unmatched_rngs, rows)
        self._unmatched.forget()
        if self.wind is not None:
            self.wind.reset(wind_rngs, rows)
        if self.sensor is not None:
            self.sensor.reset(sensor_rngs, book.state, rows)
        self._on_reset(mask)

    def _write_plant(self, i: int, plant: CraneParams) -> None:
        """Instance ``i``'s plant, written into the per-instance arrays in place (the
        batched integrator holds references to them)."""
        for column, value in zip(self.coefs, self.config.coefficients(plant)):
            column[i] = value
        self._actuator_params.voltage_gain[i] = plant.voltage_gain
        self._actuator_params.back_emf_damping[i] = plant.back_emf_damping

    def _on_reset(self, mask: np.ndarray) -> None:
        """Hook for subclasses (e.g. a batched controller) when instances in ``mask`` reset."""

    # Stepping -------------------------------------------------------------
    def step(self, actions):
        """Advance every instance one control period holding its action's input."""
        stepping = self._begin_step()
        a = checked_actions(actions, self.num_envs, 1, stepping)
        held = self.actuator.input_from_action(a[:, 0])
        return self._run_period(stepping, held=held)

    def step_with(self, input_fn: VectorInputFn):
        """Advance one control period calling ``input_fn(state (N, 6), t (N,))`` for the
        ``(N,)`` physical inputs at every substep (a batched controller at 1 kHz).

        Inputs are saturated; a non-finite input of a running instance raises
        ``ValueError`` before that substep, as the scalar env's ``step_with``. The
        ``state`` array ``input_fn`` gets is read-only (it is the integrator's own).
        """
        stepping = self._begin_step()
        return self._run_period(stepping, lambda state, t, active: (input_fn(state, t), None))

    def _run_period(self, stepping, substep_input: SubstepInput | None = None, held=None):
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging instance is flagged
            diverged = self._integrate(stepping, substep_input, held)
        return self._finish_step(stepping, diverged)

    def _begin_step(self) -> np.ndarray:
        """Which instances integrate this step (NEXT_STEP resets the others first)."""
        if self._never_reset.any():
            idx = np.flatnonzero(self._never_reset).tolist()
            raise RuntimeError(f"call reset() before step(): instance(s) {idx} were never reset")
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return ~self._autoreset
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise RuntimeError(
                "autoreset_mode=DISABLED: reset the finished instances "
                f"{np.flatnonzero(self._autoreset).tolist()} with options={{'reset_mask': ...}}"
            )
        return np.ones(self.num_envs, dtype=bool)

    def _integrate(self, active: np.ndarray, substep_input, held) -> np.ndarray:
        """Run ``n_substeps`` RK4 substeps on the ``active`` instances; returns divergence."""
        book, dt = self.book, self.dt
        matched = self.matched_disturbance.force
        table = self._matched_table
        wind, sensor, actuator = self.wind, self.sensor, self.actuator
        listeners = self.substep_listeners
        max_change = actuator.max_change(dt)
        active = active.copy()
        diverged = np.zeros(self.num_envs, dtype=bool)
        state = np.ascontiguousarray(book.state.T)  # (6, N): one row per component
        measured = book.measured.copy()
        u_rec, d_rec = book.last_input.copy(), book.last_unmatched.copy()
        w_rec = book.last_wind.copy()
        command = None if held is None else actuator.saturate(held)
        pf = trig = air_speed = None  # a held force, or a held air speed (AIR_SPEED)
        relative = wind is not None and has_capability(wind, Capability.AIR_SPEED)
        drag_gain = wind.drag_gain if relative else None
        for _ in range(self.n_substeps):
            if not active.any():
                break
            t = book.substep * dt
            if substep_input is not None:
                seen = _read_only(state.T) if sensor is None else measured.copy()
                u, trig = substep_input(seen, t, active)
                command = self._checked_input(u, t, active)
                trig = None if sensor is not None else trig
            # u_rec holds each instance's last applied input: the rate limit's reference.
            u = actuator.rate_limited(command, u_rec, max_change)
            # Inactive instances re-sample their last time: no draw leaves their generator.
            everyone = active.all()
            t_sample = t if everyone else np.where(active, t, self._sample_t)
            unmatched, d = self._unmatched.at_substeps(book.substep, t_sample, everyone)
            if relative:  # instances that wait re-sample their last held speed
                air_speed = np.asarray(wind.speed(t_sample), dtype=np.float64)
            elif wind is not None:
                pf = np.asarray(wind.sample(t_sample), dtype=np.float64)
            self._sample_t = t_sample
            if table is not None:
                matched = table.stage_values(book.substep, t)
            for listener in listeners:
                listener(np.ascontiguousarray(state.T), u, t, unmatched.copy(), active.copy())
            new = self._rk4.step_array(state, u, dt, t, matched, d, pf, trig, air_speed, drag_gain)
            all_finite = -BLOW_UP < new.min() and new.max() < BLOW_UP  # False for NaN too
            if not all_finite:
                finite = (np.abs(new) < BLOW_UP).all(axis=0)
            if everyone:
                u_rec, d_rec = u, unmatched
                w_rec = w_rec if pf is None else pf
            else:
                u_rec = np.where(active, u, u_rec)
                d_rec = np.where(active[:, None], unmatched, d_rec)
                w_rec = w_rec if pf is None else np.where(active, pf, w_rec)
            if everyone and all_finite:
                state = new
                book.substep += 1
            else:
                if all_finite:
                    finite = np.ones(self.num_envs, dtype=bool)
                diverged |= active & ~finite
                active &= finite
                state = np.where(active, new, state)
                book.substep += active
            if sensor is not None:  # instances that did not step keep their last reading
                reading = sensor.measure(np.ascontiguousarray(state.T))
                measured = np.where(active[:, None], reading, measured)
        book.state[:] = state.T
        book.measured[:] = book.state if sensor is None else measured
        book.version += 1
        if air_speed is not None:  # the drag at the end-of-period state, as the scalar env
            w_rec = physics.relative_drag(np, self.coefs, tuple(state), air_speed, drag_gain)
        self._record_inputs(u_rec, d_rec, w_rec)
        return diverged

    def _checked_input(self, u, t, active) -> np.ndarray:
        u = np.asarray(u, dtype=np.float64)
        if u.shape != (self.num_envs,):
            raise ValueError(f"input_fn must return shape ({self.num_envs},), got {u.shape}")
        if math.isfinite(u.sum()):  # all finite (an overflowing sum takes the exact check)
            return self.actuator.saturate(u)
        bad = active & ~np.isfinite(u)
        if bad.any():
            idx = np.flatnonzero(bad).tolist()
            raise ValueError(
                f"input_fn returned non-finite input(s) {u[bad].tolist()} for instance(s) {idx} "
                f"at t={t[bad].tolist()}"
            )
        return self.actuator.saturate(u)

    def _record_inputs(self, u, unmatched, wind_force) -> None:
        """Input-side signals at the end of the period, for ``info`` (as the scalar env)."""
        book = self.book
        v = book.state[:, 1]
        book.last_input[:] = u
        book.last_force[:] = self.actuator.force_from_input(self._actuator_params, u, v)
        book.last_friction[:] = physics.friction_force(np, self.coefs, v)
        book.last_matched[:] = self.matched_disturbance.force(self.time)
        book.last_unmatched[:] = unmatched
        book.last_wind[:] = wind_force

    def _finish_step(self, stepping: np.ndarray, diverged: np.ndarray):
        reasons, terminated, truncated = self.book.outcome(
            stepping, diverged, self.max_episode_steps
        )
        rewards = np.where(stepping, self._rewards(), 0.0)
        done = terminated | truncated
        obs = self._observations()
        infos = self._infos(stepping, terminated, reasons)
        resetting = ~stepping
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            infos = self._same_step_reset(done, obs, infos)
            obs = self._observations()
        elif resetting.any():  # NEXT_STEP: the instances that ended last step start over
            self._reset_instances(resetting)
            obs = self._observations()
            reset_info = self._infos(resetting, None, None)
            infos = self._merge_info(infos, reset_info, resetting)
        self._autoreset = done
        return obs, rewards, terminated, truncated, infos

    def _same_step_reset(self, done, obs, infos):
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done):
            final_obs[i] = obs[i]
        final_info = self._select_info(infos, done)
        self._reset_instances(done)
        reset_info = self._infos(done, None, None)
        infos = self._merge_info(infos, reset_info, done)
        infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
        infos["final_info"], infos["_final_info"] = final_info, done.copy()
        return infos

    # Observation, reward, info --------------------------------------------
    def _observations(self) -> np.ndarray:
        return self.book.observations()

    def _rewards(self) -> np.ndarray:
        return self.book.rewards()

    def _infos(self, mask, terminated, reasons) -> dict[str, Any]:
        """Vector info dict (Gymnasium's ``_add_info`` layout) for the instances in
        ``mask``; ``terminated``/``reasons`` are ``None`` for reset infos."""
        info = vector_info(self.book.info_rows(), mask)
        if terminated is not None and terminated.any():
            info["termination_reason"] = np.where(terminated, reasons, None)
            info["_termination_reason"] = terminated.copy()
        return info

    @staticmethod
    def _merge_info(infos, other, rows) -> dict[str, Any]:
        """``infos`` with its ``rows`` replaced by those of ``other`` (same layout):
        a key that ``other`` lacks is cleared in those rows, as ``_add_info`` would."""
        out = {}
        for key in dict.fromkeys([*infos, *other]):
            if key.startswith("_"):
                continue
            mine, theirs = infos.get(key), other.get(key)
            mask = infos.get(f"_{key}", np.zeros_like(rows)) & ~rows
            if theirs is not None:
                mask = mask | other[f"_{key}"]
            if not mask.any():
                continue
            if isinstance(theirs if mine is None else mine, dict):
                value = DPCraneVectorEnv._merge_info(mine or {}, theirs or {}, rows)
            elif theirs is None:
                value = mine.copy()
                value[rows] = None if value.dtype == object else 0
            elif mine is None:
                value = theirs.copy()
            else:
                value = mine.copy()
                value[rows] = theirs[rows]
            out[key], out[f"_{key}"] = value, mask
        return out

    @staticmethod
    def _select_info(infos, rows) -> dict[str, Any]:
        """The ``rows`` of a vector info dict, others zeroed (the layout of ``final_info``)."""
        out = {}
        for key, value in infos.items():
            if key.startswith("_"):
                continue
            mask = infos[f"_{key}"] & rows
            if not mask.any():
                continue
            if isinstance(value, dict):
                out[key] = DPCraneVectorEnv._select_info(value, rows)
            else:
                out[key] = value.copy()
                out[key][~mask] = None if value.dtype == object else 0
            out[f"_{key}"] = mask
        return out

    # Attribute access (like SyncVectorEnv) ----------------------------------
    def get_attr(self, name: str) -> tuple:
        """One value per instance: per-instance for ``PER_INSTANCE_ATTRS``, shared otherwise."""
        book = self.book
        if name == "state":
            return tuple(row.copy() for row in book.state)
        if name == "measured_state":
            return tuple(row.copy() for row in book.measured)
        if name == "time":
            return tuple(float(t) for t in self.time)
        if name == "target":
            return tuple(float(t) for t in book.reference.target)
        if name == "np_random":
            return tuple(self._rngs) if self._rngs is not None else (None,) * self.num_envs
        if name == "params":
            return tuple(book.plants)
        return (getattr(self, name),) * self.num_envs

    def set_attr(self, name: str, values) -> None:
        """Set a shared attribute; per-instance attributes cannot be set."""
        if name in PER_INSTANCE_ATTRS:
            raise ValueError(f"{name!r} is per-instance state; set it through reset(options=...)")
        if isinstance(values, (list, tuple)):
            if len(values) != self.num_envs or any(v is not values[0] for v in values):
                raise ValueError(
                    f"set_attr({name!r}): a native vector env shares {name!r} across instances; "
                    "pass one value (or num_envs identical ones)"
                )
            values = values[0]
        setattr(self, name, values)

    def call(self, name: str, *args, **kwargs) -> tuple:
        """Call a method once for the whole batch; results of length ``N`` are split per
        instance, anything else is repeated. Non-callables behave as :meth:`get_attr`."""
        value = getattr(self, name)
        if not callable(value):
            return self.get_attr(name)
        result = value(*args, **kwargs)
        if isinstance(result, (list, tuple, np.ndarray)) and len(result) == self.num_envs:
            return tuple(result)
        return (result,) * self.num_envs

    # Rendering ------------------------------------------------------------
    def render(self):
        """One ``rgb_array`` frame per instance (``None`` without a render mode)."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from ..rendering import CraneRenderer  # lazy: pygame is an optional extra

            self._renderer = CraneRenderer(
                self.render_mode, self.metadata["render_fps"], self.constraints.rail_limits
            )
        book = self.book
        return tuple(
            self._renderer.draw(book.state[i], book.reference.target[i], self.nominal_params, t)
            for i, t in enumerate(self.time)
        )

    def close_extras(self, **kwargs) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def make_dp_crane_vector(num_envs: int = 1, **kwargs) -> DPCraneVectorEnv:
    """``vector_entry_point`` of ``DPCrane-v0``/``DPCraneNominal-v0``."""
    return DPCraneVectorEnv(num_envs, **kwargs)
