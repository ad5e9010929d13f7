"""``DPCrane`` as a native Gymnasium vector env: ``N`` cranes advanced by one batched RK4.

The scalar :class:`~crane_gym.envs.dp_crane.DPCraneEnv` and this class share every
piece: the EOM (:mod:`crane_gym.physics` with ``xp=numpy`` on ``(N,)`` components, run
as :class:`~crane_gym.straight_line.BatchedRK4`, its traced form, pinned equal),
:func:`~crane_gym.envs.dp_crane.build_observation`, the reward function, the
:class:`~crane_gym.constraints.ConstraintMonitor`, the
:class:`~crane_gym.actuator.Actuator` and the (already batched) disturbance objects.
The configuration is validated by building one scalar env from the same kwargs, so
both accept and reject exactly the same arguments.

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
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import physics, straight_line
from ..disturbances import NoMatchedDisturbance, PaperMatchedDisturbance
from ..envs.dp_crane import (
    _CELL_CONSTANT_SAMPLES,
    BLOW_UP,
    DPCraneEnv,
    build_observation,
    episode_streams,
)
from ..params import TABLE2, CraneParams
from ..reference import _quintic

__all__ = ["DPCraneVectorEnv", "VectorInputFn"]

#: ``input_fn(state (N, 6), t (N,)) -> (N,)`` physical inputs, called at every substep.
VectorInputFn = Callable[[np.ndarray, np.ndarray], np.ndarray]

#: Attributes that differ between instances (``get_attr`` returns one value per instance).
PER_INSTANCE_ATTRS = ("state", "measured_state", "time", "target", "np_random", "params")


class MatchedForceTable:
    """The matched force at the RK4 stage times ``k dt``, ``k dt + dt/2``, ``k dt + dt``
    of every substep ``k`` of an episode, computed once.

    The matched disturbance is a function of time only and an instance's time is
    ``k dt`` (an integer substep count), so a table lookup per substep replaces
    three evaluations of ``force`` on ``(N,)`` times; the table is built by that
    same ``force`` on the same times, so the values are the same. Substeps past the
    table (an episode longer than the time limit) are evaluated directly.
    """

    @classmethod
    def of(cls, disturbance, dt: float, substeps: int):
        """The table of ``disturbance``, or ``None`` unless its ``force`` is the library's
        own time-only one (a user's may depend on the instance, or on the call)."""
        own = (PaperMatchedDisturbance.force, NoMatchedDisturbance.force)
        if getattr(type(disturbance), "force", None) not in own:
            return None
        return cls(disturbance.force, dt, substeps)

    def __init__(self, force: Callable, dt: float, substeps: int):
        self.force, self.dt = force, dt
        t = np.arange(substeps + 1) * dt
        values = (force(t), force(t + 0.5 * dt), force(t + dt))
        self._values = tuple(
            np.broadcast_to(np.asarray(v, dtype=np.float64), t.shape) for v in values
        )
        self.size = t.size

    def stage_values(self, substep: np.ndarray, t: np.ndarray) -> tuple:
        """``(d(t), d(t + dt/2), d(t + dt))`` for instances at ``substep`` (times ``t``)."""
        if substep.max() < self.size:
            return tuple(v.take(substep) for v in self._values)
        dt = self.dt
        return (self.force(t), self.force(t + 0.5 * dt), self.force(t + dt))


def _read_only(view: np.ndarray) -> np.ndarray:
    """``view`` made read-only: an ``input_fn`` sees the integrator's own state."""
    view.flags.writeable = False
    return view


class DPCraneVectorEnv(VectorEnv):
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
        # One scalar env validates the kwargs and owns the shared configuration.
        template = DPCraneEnv(params=plants[0], **env_kwargs)
        self._template = template
        self.render_mode = render_mode
        self.max_episode_steps = self._check_max_steps(max_episode_steps)
        self.metadata = {
            **type(self).metadata,
            "render_fps": template.metadata["render_fps"],
            "autoreset_mode": self.autoreset_mode,
        }
        self._plants = plants
        self.nominal_params = template.nominal_params
        self.actuator = template.actuator
        self.constraints = template.constraints
        self.reward_fn = template.reward_fn
        self.matched_disturbance = template.matched_disturbance
        self.unmatched_disturbance = template.unmatched_disturbance
        self.scenario = template.scenario
        self.wind, self.sensor = template.wind, template.sensor
        self.dt, self.n_substeps = template.dt, template.n_substeps
        self.control_period = template.control_period
        self.episode_duration = template.episode_duration
        self.max_substeps = template.max_substeps
        self.friction = template.friction
        self.perturbed = template.perturbed
        self._base_plants = list(plants)
        self._plants = list(plants)
        randomised = self.scenario.parameter_ranges is not None
        self.coefs, self._actuator_params, self.force_scale = self._plant_arrays(
            plants, per_instance=randomised
        )
        self._rk4 = straight_line.BatchedRK4(self.coefs, self.num_envs)
        self._tabulated = self.matched_disturbance  # a replaced disturbance is not tabulated
        self._matched_table = MatchedForceTable.of(
            self.matched_disturbance, self.dt, self.max_substeps + self.n_substeps
        )

        self.single_action_space = template.action_space
        self.single_observation_space = template.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._obs_high = self.single_observation_space.high

        n = self.num_envs
        self._rngs: list[np.random.Generator] | None = None
        self._state = np.zeros((n, 6))
        self._substep = np.zeros(n, dtype=np.int64)
        self._episode_steps = np.zeros(n, dtype=np.int64)
        self._targets = np.full(n, template.target)
        self._ref_start = np.zeros(n)
        self._measured = np.zeros((n, 6))
        self._last_wind = np.zeros(n)
        self._wind_rngs: list = [None] * n
        self._sensor_rngs: list = [None] * n
        self._unmatched_rngs: list = [None] * n
        self._plant_info = {
            k: np.array([float(getattr(p, k)) for p in plants]) for k in TABLE2.as_dict()
        }
        self._last_input = np.zeros(n)
        self._last_force = np.zeros(n)
        self._last_friction = np.zeros(n)
        self._last_matched = np.zeros(n)
        self._last_unmatched = np.zeros((n, 3))
        self._autoreset = np.zeros(n, dtype=bool)
        self._never_reset = np.ones(n, dtype=bool)
        self._sample_t = np.zeros(n)
        self._unmatched_cells = None  # (disturbance, cell of each substep)
        self._held_unmatched = None  # (disturbance, cells, (N, 3), (3, N)) last sampled
        self._renderer = None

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

    def _coefs_of(self, plant: CraneParams) -> physics.Coefficients:
        voltage = self.actuator.voltage_input
        return physics.coefficients(plant, friction=self.friction, voltage_input=voltage)

    def _plant_arrays(self, plants, per_instance: bool = False):
        """Coefficients, actuator parameters and force scale: floats when all plants are
        equal (and not ``per_instance``, which a scenario's per-episode draws need)."""
        voltage = self.actuator.voltage_input
        coefs_of = self._coefs_of

        if not per_instance and all(p == plants[0] for p in plants):
            p0 = plants[0]
            scale = self._template.force_scale
            return coefs_of(p0), p0, scale
        coefs = physics.stack_coefficients([coefs_of(p) for p in plants])
        gains = np.array([p.voltage_gain for p in plants])
        actuator_params = SimpleNamespace(
            voltage_gain=gains, back_emf_damping=np.array([p.back_emf_damping for p in plants])
        )
        scale = self.actuator.limit * gains if voltage else self.actuator.limit
        return coefs, actuator_params, scale

    # Read-only views ------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The ``(N, 6)`` true states (a copy)."""
        return self._state.copy()

    @property
    def time(self) -> np.ndarray:
        """Simulated time of each instance's episode [s], shape ``(N,)``."""
        return self._substep * self.dt

    @property
    def target(self) -> np.ndarray:
        return self._targets.copy()

    @property
    def params(self) -> list[CraneParams]:
        return list(self._plants)

    @property
    def measured_state(self) -> np.ndarray:
        """The ``(N, 6)`` states the sensor reads (the true ones without a sensor model)."""
        return self._measured.copy()

    def _reference_shape(self, t):
        tau = (np.asarray(t, dtype=np.float64) - 0.0) / self.scenario.move_duration
        return _quintic(tau)

    def reference_state(self, t=None) -> np.ndarray:
        """Desired ``(N, 6)`` states ``X^d(t)`` at times ``t`` (default: each instance's
        time): the step to each target, or the scenario's S-curve from each start
        (the same arithmetic as :class:`~crane_gym.reference.QuinticReference`)."""
        ref = np.zeros((self.num_envs, 6))
        if self.scenario.reference != "s-curve":
            ref[:, 0] = self._targets
            return ref
        pos, vel, _ = self._reference_shape(self.time if t is None else t)
        dist = self._targets - self._ref_start
        ref[:, 0] = self._ref_start + dist * pos
        ref[:, 1] = dist * vel / self.scenario.move_duration
        return ref

    def reference_rate(self, reference: np.ndarray, t) -> np.ndarray | None:
        """``dX^d/dt`` rows ``[x_d', x_d'', 0, 0, 0, 0]`` (``None`` for a step), the
        controllers' feed-forward, as :func:`crane_gym.wrappers.loop.reference_rate`."""
        if self.scenario.reference != "s-curve":
            return None
        _, _, acc = self._reference_shape(t)
        rate = np.zeros_like(reference)
        rate[:, 0] = reference[:, 1]
        rate[:, 1] = (self._targets - self._ref_start) * acc / self.scenario.move_duration**2
        return rate

    # Seeding and reset ----------------------------------------------------
    def _seeds(self, seed) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(n)]
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(f"seed must be an int or a sequence of {n} seeds, got {len(seeds)}")
        return seeds

    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        """Reset all instances, or those in ``options["reset_mask"]`` (bool, shape ``(N,)``).

        ``options`` may also hold ``"initial_state"`` (6 floats, or ``(N, 6)``) and
        ``"target"`` (a float or ``(N,)``), as the scalar env's reset options. Bad
        options raise ``ValueError`` before anything changes.
        """
        options = dict(options or {})
        mask = self._reset_mask(options.pop("reset_mask", None))
        seeds = self._seeds(seed)
        rows = self._reset_rows(mask, options)
        if isinstance(seed, (int, np.integer)):
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        if self._rngs is None:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        else:
            for i in np.flatnonzero(mask):
                if seeds[i] is not None:
                    self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._reset_instances(mask, *rows)
        self._autoreset[mask] = False
        self._never_reset[mask] = False
        obs = self._observations()
        return obs, self._infos(mask, np.zeros(self.num_envs, dtype=bool), None)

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

    def _reset_rows(self, mask: np.ndarray, options: dict[str, Any]):
        """Validated per-instance targets and fixed initial states (``None``: random)."""
        unknown = set(options) - {"initial_state", "target"}
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {sorted(unknown)}; "
                "allowed: 'initial_state', 'target', 'reset_mask'"
            )
        n, env = self.num_envs, self._template
        targets = [env._default_target] * n
        initial = [None] * n
        if "target" in options:
            value = np.asarray(options["target"], dtype=np.float64)
            if value.shape not in ((), (n,)):
                raise ValueError(
                    f"options['target'] must be a float or have shape ({n},), got {value.shape}"
                )
            targets = list(np.broadcast_to(value, (n,)))
        if "initial_state" in options:
            value = np.asarray(options["initial_state"])
            if value.shape not in ((6,), (n, 6)):
                raise ValueError(
                    f"options['initial_state'] must have shape (6,) or ({n}, 6), got {value.shape}"
                )
            initial = list(np.broadcast_to(value, (n, 6)))
        for i in np.flatnonzero(mask):
            targets[i] = env._check_target(targets[i])
            if initial[i] is not None:
                initial[i] = env._initial_state(initial[i])
        return targets, initial

    def _reset_instances(self, mask: np.ndarray, targets=None, initial=None) -> None:
        """Start new episodes for the instances in ``mask``, drawing from their generators."""
        idx = np.flatnonzero(mask)
        ranges = self.scenario.parameter_ranges
        for i in idx:  # the scalar env's draw order, per instance generator
            rng = self._rngs[i]
            self._targets[i] = self._template._default_target if targets is None else targets[i]
            if initial is None or initial[i] is None:
                self._state[i] = self.scenario.draw_initial_state(rng)
            else:
                self._state[i] = initial[i]
            streams = episode_streams(rng)
            plant_rng, self._wind_rngs[i], self._sensor_rngs[i], self._unmatched_rngs[i] = streams
            if ranges is not None:
                self._set_plant(i, ranges.sample(self._base_plants[i], plant_rng))
            self._ref_start[i] = self._state[i, 0]
        self._substep[mask] = 0
        self._episode_steps[mask] = 0
        self._last_input[mask] = 0.0
        self._last_force[mask] = 0.0
        self._last_friction[mask] = 0.0
        self._last_unmatched[mask] = 0.0
        self._last_wind[mask] = 0.0
        rows = None if mask.all() else mask
        self.unmatched_disturbance.reset(self._unmatched_rngs, rows)
        self._held_unmatched = None  # new draws
        self._last_matched[mask] = self.matched_disturbance.force(np.zeros(idx.size))
        if self.wind is not None:
            self.wind.reset(self._wind_rngs, rows)
        if self.sensor is not None:
            self.sensor.reset(self._sensor_rngs, self._state, rows)
        self._measured[mask] = self._state[mask]  # the sensor starts at the true state
        self._on_reset(mask)

    def _set_plant(self, i: int, plant: CraneParams) -> None:
        """Instance ``i``'s plant for this episode, written into the per-instance arrays
        in place (the batched integrator holds references to them)."""
        self._plants[i] = plant
        for column, value in zip(self.coefs, self._coefs_of(plant)):
            column[i] = value
        if isinstance(self._actuator_params, SimpleNamespace):
            self._actuator_params.voltage_gain[i] = plant.voltage_gain
            self._actuator_params.back_emf_damping[i] = plant.back_emf_damping
        for name, column in self._plant_info.items():
            column[i] = float(getattr(plant, name))

    def _on_reset(self, mask: np.ndarray) -> None:
        """Hook for subclasses (e.g. a batched controller) when instances in ``mask`` reset."""

    # Stepping -------------------------------------------------------------
    def step(self, actions):
        """Advance every instance one control period holding its action's input."""
        stepping = self._begin_step()
        inputs = self._inputs_from_actions(actions, stepping)
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging instance is flagged
            diverged = self._integrate(inputs, None, stepping)
        return self._finish_step(stepping, diverged)

    def step_with(self, input_fn: VectorInputFn):
        """Advance one control period calling ``input_fn(state (N, 6), t (N,))`` for the
        ``(N,)`` physical inputs at every substep (a batched controller at 1 kHz).

        Inputs are saturated; a non-finite input of a running instance raises
        ``ValueError`` before that substep, as the scalar env's ``step_with``. The
        ``state`` array ``input_fn`` gets is read-only (it is the integrator's own).
        """
        stepping = self._begin_step()
        with np.errstate(over="ignore", invalid="ignore"):
            diverged = self._integrate(None, input_fn, stepping)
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

    def _inputs_from_actions(self, actions, stepping: np.ndarray) -> np.ndarray:
        return self.actuator.input_from_action(self._checked_actions(actions, stepping, 1)[:, 0])

    def _checked_actions(self, actions, stepping: np.ndarray, size: int) -> np.ndarray:
        """``(N, size)`` float64 actions; ``ValueError`` (nothing stepped) when they are
        not real numbers of that shape, or not finite for an instance that steps."""
        a = np.asarray(actions)
        if not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
            raise ValueError(f"actions must be real and numeric, got dtype {a.dtype}")
        n = self.num_envs
        allowed = ((n, size), (n,)) if size == 1 else ((n, size),)
        if a.shape not in allowed:
            shapes = " or ".join(str(s) for s in allowed)
            raise ValueError(f"actions must have shape {shapes}, got shape {a.shape}")
        a = a.astype(np.float64).reshape(n, size)
        bad = stepping & ~np.isfinite(a).all(axis=1)
        if bad.any():
            idx = np.flatnonzero(bad).tolist()
            raise ValueError(
                f"actions must be finite, got {a[bad].tolist()} for instance(s) {idx}; "
                "no instance was stepped"
            )
        return a

    def _integrate(self, held, input_fn, active: np.ndarray) -> np.ndarray:
        """Run ``n_substeps`` RK4 substeps on the ``active`` instances; returns divergence."""
        dt = self.dt
        matched = self.matched_disturbance.force
        table = self._matched_table if self._tabulated is self.matched_disturbance else None
        wind, sensor, actuator = self.wind, self.sensor, self.actuator
        max_change = actuator.max_change(dt)
        active = active.copy()
        diverged = np.zeros(self.num_envs, dtype=bool)
        state = np.ascontiguousarray(self._state.T)  # (6, N): one row per component
        measured = self._measured.copy()
        u_rec, d_rec = self._last_input.copy(), self._last_unmatched.copy()
        w_rec = self._last_wind.copy()
        command = None if held is None else actuator.saturate(held)
        pf = trig = None
        for _ in range(self.n_substeps):
            if not active.any():
                break
            t = self._substep * dt
            if input_fn is not None:
                self._integrating = active  # for controller loops that record per instance
                seen = _read_only(state.T) if sensor is None else measured.copy()
                command = self._checked_input(input_fn(seen, t), t, active)
                trig = None if sensor is not None else self._trig_of_input_state()
            # u_rec holds each instance's last applied input: the rate limit's reference.
            u = actuator.rate_limited(command, u_rec, max_change)
            # Inactive instances re-sample their last time: no draw leaves their generator.
            everyone = active.all()
            t_sample = t if everyone else np.where(active, t, self._sample_t)
            unmatched, d = self._unmatched_values(t_sample, everyone)
            if wind is not None:
                pf = np.asarray(wind.sample(t_sample), dtype=np.float64)
            self._sample_t = t_sample
            if table is not None:
                matched = table.stage_values(self._substep, t)
            new = self._rk4.step_array(state, u, dt, t, matched, d, pf, trig)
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
                self._substep += 1
            else:
                if all_finite:
                    finite = np.ones(self.num_envs, dtype=bool)
                diverged |= active & ~finite
                active &= finite
                state = np.where(active, new, state)
                self._substep += active
            if sensor is not None:  # instances that did not step keep their last reading
                reading = sensor.measure(np.ascontiguousarray(state.T))
                measured = np.where(active[:, None], reading, measured)
        self._state = np.ascontiguousarray(state.T)
        self._measured = self._state.copy() if sensor is None else measured
        self._record_inputs(u_rec, d_rec, w_rec)
        return diverged

    def _unmatched_values(self, t_sample: np.ndarray, everyone: bool):
        """``(N, 3)`` unmatched accelerations and their ``(3, N)`` copy. The library's
        disturbances are constant within a grid cell, so while no instance changes
        cell (known from its integer substep) the last values are reused."""
        disturbance = self.unmatched_disturbance
        cells = None
        if everyone and type(disturbance).sample in _CELL_CONSTANT_SAMPLES:
            table = self._unmatched_cells
            if table is None or table[0] is not disturbance:
                t = np.arange(self.max_substeps + self.n_substeps + 1) * self.dt  # k dt
                table = self._unmatched_cells = (disturbance, disturbance.cells_of(t))
            if self._substep.max() < table[1].size:
                cells = table[1].take(self._substep)
                held = self._held_unmatched
                if held is not None and held[0] is disturbance and np.array_equal(held[1], cells):
                    return held[2], held[3]
        unmatched = disturbance.sample(t_sample)
        d = np.ascontiguousarray(unmatched.T)
        self._held_unmatched = None if cells is None else (disturbance, cells, unmatched, d)
        return unmatched, d

    def _trig_of_input_state(self):
        """``physics.trig`` of the state ``input_fn`` just saw, if it computed it (a
        batched controller does), for the integrator's first stage; else ``None``."""
        return None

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
        v = self._state[:, 1]
        self._last_input = u
        self._last_force = np.asarray(
            self.actuator.force_from_input(self._actuator_params, u, v), dtype=np.float64
        )
        self._last_friction = physics.friction_force(np, self.coefs, v)
        self._last_matched = self.matched_disturbance.force(self.time)
        self._last_unmatched = unmatched
        self._last_wind = wind_force

    def _finish_step(self, stepping: np.ndarray, diverged: np.ndarray):
        n = self.num_envs
        reasons = self.constraints.reasons(self._state, diverged)
        terminated = stepping & (reasons != "")
        self._episode_steps += stepping
        truncated = stepping & ~terminated & (self._substep >= self.max_substeps)
        if self.max_episode_steps is not None:
            truncated |= stepping & (self._episode_steps >= self.max_episode_steps)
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
            reset_info = self._infos(resetting, np.zeros(n, dtype=bool), None)
            infos = self._merge_info(infos, reset_info, resetting)
        self._autoreset = done
        return obs, rewards, terminated, truncated, infos

    def _same_step_reset(self, done, obs, infos):
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done):
            final_obs[i] = obs[i]
        final_info = self._select_info(infos, done)
        self._reset_instances(done)
        reset_info = self._infos(done, np.zeros(self.num_envs, dtype=bool), None)
        infos = self._merge_info(infos, reset_info, done)
        infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
        infos["final_info"], infos["_final_info"] = final_info, done.copy()
        return infos

    # Observation, reward, info --------------------------------------------
    def _observations(self) -> np.ndarray:
        obs = build_observation(
            self._measured,
            self.reference_state(),
            self._last_force,
            self.nominal_params,
            self.force_scale,
        )
        high = self._obs_high
        return np.minimum(np.maximum(obs.astype(np.float32), -high), high)  # np.clip, faster

    def _rewards(self) -> np.ndarray:
        e_x = self._state[:, 0] - self.reference_state()[:, 0]
        reward = self.reward_fn(
            e_x, self._state[:, 2], self._state[:, 4], self._last_force / self.force_scale
        )
        return np.asarray(reward, dtype=np.float64)

    def _infos(self, mask, terminated, reasons) -> dict[str, Any]:
        """Vector info dict (Gymnasium's ``_add_info`` layout) for the instances in ``mask``."""
        m = mask.copy
        hidden = None if mask.all() else ~mask

        def masked(values):
            values = np.array(values, dtype=np.float64)
            if hidden is not None:
                values[hidden] = 0.0
            return values

        info = {
            "state": masked(self._state),
            "_state": m(),
            "time": masked(self.time),
            "_time": m(),
            "target": masked(self._targets),
            "_target": m(),
            "force": masked(self._last_force),
            "_force": m(),
            "input": masked(self._last_input),
            "_input": m(),
            "friction": masked(self._last_friction),
            "_friction": m(),
            "disturbance": {
                "matched": masked(self._last_matched),
                "_matched": m(),
                "unmatched": masked(self._last_unmatched),
                "_unmatched": m(),
                "wind": masked(self._last_wind),
                "_wind": m(),
            },
            "_disturbance": m(),
            "reference": masked(self.reference_state()),
            "_reference": m(),
            "measured_state": masked(self._measured),
            "_measured_state": m(),
            "plant": {k: masked(v) for k, v in self._plant_info.items()},
            "_plant": m(),
        }
        for key in self._plant_info:
            info["plant"][f"_{key}"] = m()
        if terminated.any():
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
        if name == "state":
            return tuple(row.copy() for row in self._state)
        if name == "measured_state":
            return tuple(row.copy() for row in self._measured)
        if name == "time":
            return tuple(float(t) for t in self.time)
        if name == "target":
            return tuple(float(t) for t in self._targets)
        if name == "np_random":
            return tuple(self._rngs) if self._rngs is not None else (None,) * self.num_envs
        if name == "params":
            return tuple(self._plants)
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
        return tuple(
            self._renderer.draw(self._state[i], self._targets[i], self.nominal_params, t)
            for i, t in enumerate(self.time)
        )

    def close_extras(self, **kwargs) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self._template.close()


def make_dp_crane_vector(num_envs: int = 1, **kwargs) -> DPCraneVectorEnv:
    """``vector_entry_point`` of ``DPCrane-v0``/``DPCraneNominal-v0``."""
    return DPCraneVectorEnv(num_envs, **kwargs)
