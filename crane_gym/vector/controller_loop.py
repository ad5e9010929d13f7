"""Native vector versions of ``DPCraneResidual-v0`` and ``DPCraneTuning-v0``.

One batched paper controller (``baselines``, ``(N,)`` internals) runs at every
1 ms substep of all ``N`` cranes, through :meth:`DPCraneVectorEnv.step_with`. The
per-step pieces are the scalar wrappers' own batched helpers
(:func:`~crane_gym.wrappers.core.internal_features`,
:func:`~crane_gym.wrappers.core.residual_force`,
:class:`~crane_gym.wrappers.core.TuningSpec`), so observations, rewards and
infos equal ``N`` scalar :class:`~crane_gym.wrappers.ResidualAction` /
:class:`~crane_gym.wrappers.GainTuning` envs (``tests/test_vector.py``).

One documented difference: when an instance diverges (``"non_finite_state"``)
mid-period, the scalar env stops calling its controller, while the batched
controller keeps running on that instance's frozen state until the period ends,
so ``info["controller"]`` of that terminal step can differ. The episode then
resets, controller included.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import batch_space

from ..wrappers.core import INTERNAL_BOUNDS, TuningSpec, internal_features, residual_force
from .dp_crane import DPCraneVectorEnv

__all__ = [
    "ControllerLoopVectorEnv",
    "GainTuningVectorEnv",
    "ResidualActionVectorEnv",
    "make_residual_vector",
    "make_tuning_vector",
]


class ControllerLoopVectorEnv(DPCraneVectorEnv):
    """Base class: a batched controller computes the force at every substep.

    Subclasses define the action space, ``_extra_columns``/``_extra_observation``
    and ``step``, which calls :meth:`_run_step` with ``force_fn(baseline) -> applied``.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        baseline: str = "nsstc",
        controller_kwargs: dict | None = None,
        **env_kwargs: Any,
    ):
        from baselines import make_controller

        super().__init__(num_envs, **env_kwargs)
        self.controller = make_controller(
            baseline,
            nominal_params=self.nominal_params,
            dt=self.dt,
            num_envs=self.num_envs,
            **dict(controller_kwargs or {}),
        )
        self._last_baseline = np.zeros(self.num_envs)
        self._last_applied = np.zeros(self.num_envs)
        self._pending_evaluation = None
        self._integrating = np.ones(self.num_envs, dtype=bool)
        self._set_observation_space()

    # Spaces ---------------------------------------------------------------
    def _extra_columns(self) -> int:
        return 0

    def _set_observation_space(self) -> None:
        base = self._template.observation_space
        high = np.concatenate(
            [base.high, INTERNAL_BOUNDS, np.ones(self._extra_columns(), dtype=np.float32)]
        ).astype(np.float32)
        self.single_observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)

    # Episode hooks ----------------------------------------------------------
    def _on_reset(self, mask: np.ndarray) -> None:
        if not hasattr(self, "controller"):
            return  # the base constructor does not reset
        everyone = bool(mask.all())
        self.controller.reset(self._measured, self.reference_state(), None if everyone else mask)
        self._last_baseline[mask] = 0.0
        self._last_applied[mask] = 0.0

    # Stepping -------------------------------------------------------------
    def _run_step(self, force_fn, stepping: np.ndarray):
        ctrl, actuator, nominal = self.controller, self.actuator, self.nominal_params
        moving = self.scenario.reference == "s-curve"
        step_reference = None if moving else self.reference_state()  # constant in the step

        # The last observation evaluated the controller at this very state: reuse it
        # for the first substep unless something changed since (gains, a reset, ...).
        pending = self._pending_evaluation
        first = [
            pending is not None
            and pending[0] is ctrl
            and pending[1] == ctrl.generation
            and pending[2] is self._measured
        ]

        def input_fn(state: np.ndarray, t: np.ndarray) -> np.ndarray:
            # ``state`` is the measured state; X^d(t) and its feed-forward per substep.
            evaluation = pending[3] if first[0] else None
            first[0] = False
            if moving:
                reference = self.reference_state(t)
                rate = self.reference_rate(reference, t)
                baseline = ctrl.compute(state, reference, rate, evaluation=evaluation)
            else:
                baseline = ctrl.compute(state, step_reference, evaluation=evaluation)
            applied = force_fn(baseline)
            # Record only running instances, as a scalar env stops at divergence.
            running = self._integrating
            if running.all():
                self._last_baseline, self._last_applied = baseline, applied
            else:
                self._last_baseline = np.where(running, baseline, self._last_baseline)
                self._last_applied = np.where(running, applied, self._last_applied)
            return actuator.input_from_force(nominal, applied, state[:, 1])

        with np.errstate(over="ignore", invalid="ignore"):
            diverged = self._integrate(None, input_fn, stepping)
        return self._finish_step(stepping, diverged)

    def _trig_of_input_state(self):
        return self.controller.trig  # its evaluation of this substep's (true) state

    def step_with(self, input_fn):
        raise NotImplementedError(
            f"{type(self).__name__} runs its own controller; use step(actions)"
        )

    # Observation and info ---------------------------------------------------
    def _observations(self) -> np.ndarray:
        crane_obs = super()._observations()
        reference = self.reference_state()
        rate = self.reference_rate(reference, self.time)
        ev = self.controller.evaluate(self._measured, reference, rate)
        c = self.controller
        self._pending_evaluation = (c, c.generation, self._measured, ev)
        extra = internal_features(ev.xi, ev.w, ev.force, self.force_scale)
        parts = [crane_obs, extra.astype(np.float32), self._extra_observation()]
        out = np.concatenate(parts, axis=1).astype(np.float32)
        space = self.single_observation_space
        return np.minimum(np.maximum(out, space.low), space.high)  # np.clip, faster

    def _extra_observation(self) -> np.ndarray:
        return np.zeros((self.num_envs, 0), dtype=np.float32)

    def _infos(self, mask, terminated, reasons) -> dict[str, Any]:
        info = super()._infos(mask, terminated, reasons)
        c = self.controller
        values = {
            "xi": c.xi,
            "w": c.w,
            "u_eq": c.u_eq,
            "u_sw": c.u_sw,
            "baseline_force": self._last_baseline,
            "applied_force": self._last_applied,
            **{name: getattr(c, name) for name in c.TUNABLES},
            **self._extra_info(),
        }
        hidden = None if mask.all() else ~mask
        if getattr(self, "_names", (None,))[0] != c.NAME:  # object arrays are slow to build
            self._names = (c.NAME, np.full(self.num_envs, c.NAME, dtype=object))
        names = self._names[1].copy()
        if hidden is not None:
            names[hidden] = None
        controller = {"name": names, "_name": mask.copy()}
        for key, value in values.items():
            value = np.array(value, dtype=np.float64)
            if hidden is not None:
                value[hidden] = 0.0
            controller[key], controller[f"_{key}"] = value, mask.copy()
        info["controller"], info["_controller"] = controller, mask.copy()
        return info

    def _extra_info(self) -> dict[str, np.ndarray]:
        return {}


class ResidualActionVectorEnv(ControllerLoopVectorEnv):
    """``N`` :class:`~crane_gym.wrappers.ResidualAction` envs: the agent adds a held
    residual ``residual_scale * max_force * a`` to the baseline force (same docs)."""

    def __init__(self, num_envs: int = 1, *, residual_scale: float = 0.2, **kwargs: Any):
        from ..params import validate_positive

        validate_positive("ResidualAction", "residual_scale", residual_scale)
        super().__init__(num_envs, **kwargs)
        self.residual_scale = float(residual_scale)
        self.max_residual = self.residual_scale * self.force_scale
        self._residual = np.zeros(self.num_envs)
        self._residual_rows = np.zeros(self.num_envs, dtype=bool)

    def step(self, actions):
        stepping = self._begin_step()
        a = self._checked_actions(actions, stepping, 1)
        residual = residual_force(a, self.max_residual)
        self._residual = np.where(stepping, residual, 0.0)
        return self._run_step(lambda f: f + residual, stepping)

    def _infos(self, mask, terminated, reasons) -> dict[str, Any]:
        info = super()._infos(mask, terminated, reasons)
        if reasons is not None:  # step infos only (reset infos have no reasons), as the scalar env
            info["controller"]["residual_force"] = np.where(mask, self._residual, 0.0)
            info["controller"]["_residual_force"] = mask.copy()
        return info


class GainTuningVectorEnv(ControllerLoopVectorEnv):
    """``N`` :class:`~crane_gym.wrappers.GainTuning` envs: each step's action sets the
    controller gains of its instance (same docs, ranges and validation)."""

    def __init__(self, num_envs: int = 1, *, tunables=("theta", "gamma"), ranges=None, **kwargs):
        super().__init__(num_envs, **kwargs)
        self.tuning = TuningSpec.build(self.controller.TUNABLES, tunables, ranges)
        self._set_observation_space()
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.tuning.size,), dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        defaults = {n: getattr(self.controller.params, n) for n in self.tuning.names}
        self.default_gains = self.tuning.clip(defaults)

    def _extra_columns(self) -> int:
        return self.tuning.size if hasattr(self, "tuning") else 0

    def _on_reset(self, mask: np.ndarray) -> None:
        super()._on_reset(mask)
        if hasattr(self, "default_gains"):
            self.controller.set_tunables(mask=mask, **self.default_gains)

    def _extra_observation(self) -> np.ndarray:
        if not hasattr(self, "tuning"):
            return super()._extra_observation()
        current = {n: getattr(self.controller, n) for n in self.tuning.names}
        return self.tuning.normalized(current).astype(np.float32)

    def step(self, actions):
        stepping = self._begin_step()
        a = self._checked_actions(actions, stepping, self.tuning.size)
        values = self.tuning.values(a)
        self.controller.set_tunables(mask=stepping, **{n: v[stepping] for n, v in values.items()})
        return self._run_step(lambda f: f, stepping)


def make_residual_vector(
    num_envs: int = 1,
    baseline: str = "nsstc",
    residual_scale: float = 0.2,
    controller_kwargs: dict | None = None,
    **env_kwargs,
) -> ResidualActionVectorEnv:
    """``vector_entry_point`` of ``DPCraneResidual-v0`` (kwargs as ``make_residual_env``)."""
    return ResidualActionVectorEnv(
        num_envs,
        baseline=baseline,
        residual_scale=residual_scale,
        controller_kwargs=controller_kwargs,
        **env_kwargs,
    )


def make_tuning_vector(
    num_envs: int = 1,
    baseline: str = "nsstc",
    tunables=("theta", "gamma"),
    ranges: dict | None = None,
    controller_kwargs: dict | None = None,
    **env_kwargs,
) -> GainTuningVectorEnv:
    """``vector_entry_point`` of ``DPCraneTuning-v0`` (kwargs as ``make_tuning_env``)."""
    return GainTuningVectorEnv(
        num_envs,
        baseline=baseline,
        tunables=tunables,
        ranges=ranges,
        controller_kwargs=controller_kwargs,
        **env_kwargs,
    )
