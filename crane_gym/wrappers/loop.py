"""The shared base of the residual and tuning envs: a controller at 1 kHz inside the step."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..envs.dp_crane import OBSERVATION_NAMES, DPCraneEnv
from ..reference import StepReference
from .core import INTERNAL_BOUNDS, INTERNAL_NAMES, internal_features

__all__ = ["ControllerLoopEnv", "reference_rate"]


def reference_rate(reference, ref_state: np.ndarray, t):
    """``dX^d/dt`` rows ``[x_d', x_d'', 0, 0, 0, 0]`` for a reference with an
    ``acceleration(t)`` method (moving references); ``None`` (zero) for a step."""
    if isinstance(reference, StepReference) or not hasattr(reference, "acceleration"):
        return None
    rate = np.zeros_like(ref_state)
    rate[:, 0] = ref_state[:, 1]
    rate[:, 1] = reference.acceleration(t)
    return rate


def _resolve_controller(controller, crane: DPCraneEnv):
    """A controller instance, or a name built with the crane's nominal model and ``dt``."""
    from baselines import Controller, make_controller

    if isinstance(controller, str):
        return make_controller(controller, nominal_params=crane.nominal_params, dt=crane.dt)
    if not isinstance(controller, Controller):
        raise ValueError(
            f"controller must be a baselines controller or one of 'ismc', 'mstc', 'nsstc', "
            f"got {controller!r}"
        )
    if abs(controller.dt - crane.dt) > 1e-12:
        raise ValueError(
            f"controller.dt ({controller.dt}) must equal the env's physics substep ({crane.dt})"
        )
    return controller


class ControllerLoopEnv(gym.Env):
    """Base class. It composes a :class:`~crane_gym.envs.dp_crane.DPCraneEnv` and runs a
    paper controller at every physics substep via ``DPCraneEnv.step_with``, with the
    float64 state the crane's sensor measures (exact without a sensor model). It
    tracks the crane's reference ``X^d(t)``, with the reference's acceleration as
    feed-forward (:func:`reference_rate`). It is a ``gym.Env`` rather than a
    ``gym.Wrapper`` because it replaces the crane's step by its own 1 kHz loop;
    ``.env`` is the crane env (any wrappers around a given env are bypassed), and
    random numbers are the crane's.

    Subclasses define the action space and ``_force_fn(action)``, which returns the
    function turning the baseline force into the applied force during one step.
    """

    def __init__(self, env: gym.Env, controller):
        crane = env.unwrapped
        if not isinstance(crane, DPCraneEnv):
            raise ValueError(f"env must be a DPCraneEnv (possibly wrapped), got {env!r}")
        self.env = crane
        self.controller = _resolve_controller(controller, crane)
        self.render_mode = crane.render_mode
        self.metadata = dict(crane.metadata)
        self._base_observation_size = crane.observation_space.shape[0]
        self._extra_high = np.zeros(0, dtype=np.float32)
        self._last_baseline = 0.0
        self._last_applied = 0.0
        self._set_observation_space()

    # Spaces ---------------------------------------------------------------
    def _extra_columns(self) -> int:
        """Number of subclass-specific columns after the controller internals."""
        return 0

    def _set_observation_space(self) -> None:
        base = self.env.observation_space
        high = np.concatenate(
            [base.high, INTERNAL_BOUNDS, np.ones(self._extra_columns(), dtype=np.float32)]
        ).astype(np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)

    @property
    def observation_names(self) -> tuple[str, ...]:
        return (*OBSERVATION_NAMES, *INTERNAL_NAMES, *self._extra_names())

    def _extra_names(self) -> tuple[str, ...]:
        return ()

    # Random numbers are the crane's (so seeding and the env checker see one stream).
    @property
    def np_random(self) -> np.random.Generator:
        return self.env.np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self.env.np_random = value

    @property
    def _np_random(self):
        return self.env._np_random

    @_np_random.setter
    def _np_random(self, value) -> None:
        self.env._np_random = value

    @property
    def np_random_seed(self) -> int:
        return self.env.np_random_seed

    # Gymnasium API --------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        crane = self.env
        # The controller knows what the sensor reads (the true state without sensor models).
        self.controller.reset(crane.measured_state[None], crane.reference.state(crane.time)[None])
        self._on_reset()
        self._last_baseline = self._last_applied = 0.0
        return self._augment(obs), self._with_controller_info(info)

    def _on_reset(self) -> None:
        """Hook for subclasses (e.g. restoring default gains)."""

    def _run_step(self, force_fn):
        """One env step with ``force_fn(baseline_force) -> applied force`` per substep."""
        crane, ctrl = self.env, self.controller
        nominal, actuator, reference = crane.nominal_params, crane.actuator, crane.reference

        def input_fn(state: np.ndarray, t: float) -> float:
            ref = reference.state(t)[None]
            rate = reference_rate(reference, ref, t)
            baseline = float(ctrl.compute(state[None], ref, rate)[0])
            applied = force_fn(baseline)
            self._last_baseline, self._last_applied = baseline, applied
            return actuator.input_from_force(nominal, applied, state[1])

        obs, reward, terminated, truncated, info = crane.step_with(input_fn)
        return self._augment(obs), reward, terminated, truncated, self._with_controller_info(info)

    def _augment(self, obs: np.ndarray) -> np.ndarray:
        """Crane observation + controller internals evaluated at the current state."""
        crane = self.env
        ref = crane.reference.state(crane.time)[None]
        rate = reference_rate(crane.reference, ref, crane.time)
        ev = self.controller.evaluate(crane.measured_state[None], ref, rate)
        extra = internal_features(ev.xi, ev.w, ev.force, crane.force_scale)
        parts = [obs, extra[0].astype(np.float32), self._extra_observation()]
        out = np.concatenate(parts).astype(np.float32)
        return np.clip(out, self.observation_space.low, self.observation_space.high)

    def _extra_observation(self) -> np.ndarray:
        return np.zeros(0, dtype=np.float32)

    def _with_controller_info(self, info: dict) -> dict:
        c = self.controller
        info["controller"] = {
            "name": c.NAME,
            "xi": float(c.xi[0]),
            "w": float(c.w[0]),
            "u_eq": float(c.u_eq[0]),
            "u_sw": float(c.u_sw[0]),
            "baseline_force": self._last_baseline,
            "applied_force": self._last_applied,
            **{name: float(getattr(c, name)[0]) for name in c.TUNABLES},
        }
        return info

    @staticmethod
    def _check_action(action, size: int) -> np.ndarray:
        a = np.asarray(action)
        real = np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)
        if not real:  # complex would silently lose its imaginary part
            raise ValueError(f"action must be real and numeric, got dtype {a.dtype}")
        if a.size != size or a.ndim > 1:
            raise ValueError(f"action must have shape ({size},), got shape {a.shape}")
        a = a.astype(np.float64).reshape(size)
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a.tolist()}")
        return a

    def render(self):
        return self.env.render()

    def close(self):
        self.env.close()
