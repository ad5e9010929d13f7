"""Native vector versions of ``DPCraneResidual-v0`` and ``DPCraneTuning-v0``.

One batched controller (any :class:`~crane_gym.protocols.Controller` of ``N``
instances) runs at every 1 ms substep of all ``N`` cranes. The per-step pieces are
the scalar envs' own batched helpers (:mod:`crane_gym.envs.features`), so
observations, rewards and infos equal ``N`` scalar
:class:`~crane_gym.envs.DPCraneResidualEnv` / :class:`~crane_gym.envs.DPCraneTuningEnv`
envs (``tests/test_vector.py``). The registered ids build the paper's controllers by
name through ``baselines.envs``.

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

from ..envs.controller_loop import check_controller, controller_info
from ..envs.features import INTERNAL_BOUNDS, TuningSpec, internal_features, residual_force
from ..episodes import checked_actions, vector_info
from ..params import validate_positive
from ..protocols import Controller
from .dp_crane import DPCraneVectorEnv

__all__ = ["ControllerLoopVectorEnv", "DPCraneResidualVectorEnv", "DPCraneTuningVectorEnv"]


class ControllerLoopVectorEnv(DPCraneVectorEnv):
    """Base class: a batched controller computes the force at every substep.

    Subclasses define the action space, the extra observation columns
    (``extra_names``, ``_extra_observation``) and ``step``, which calls
    :meth:`_run_step` with ``force_fn(baseline) -> applied``.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        controller: Controller,
        extra_names=(),
        action_size: int = 1,
        **env_kwargs: Any,
    ):
        super().__init__(num_envs, **env_kwargs)
        self.controller = check_controller(controller, self.dt, self.num_envs)
        self.extra_names = tuple(extra_names)
        self.single_action_space = spaces.Box(-1.0, 1.0, (action_size,), dtype=np.float32)
        base = self.single_observation_space.high
        extra = np.ones(len(self.extra_names), dtype=np.float32)
        high = np.concatenate([base, INTERNAL_BOUNDS, extra]).astype(np.float32)
        self._set_spaces(spaces.Box(-high, high, dtype=np.float32))
        self._last_baseline = np.zeros(self.num_envs)
        self._last_applied = np.zeros(self.num_envs)
        self._pending_evaluation = None
        self._names = np.full(self.num_envs, controller.NAME, dtype=object)

    # Episode hooks ----------------------------------------------------------
    def _on_reset(self, mask: np.ndarray) -> None:
        everyone = bool(mask.all())
        book = self.book
        self.controller.reset(book.measured, book.reference_state(), None if everyone else mask)
        self._last_baseline[mask] = 0.0
        self._last_applied[mask] = 0.0

    # Stepping -------------------------------------------------------------
    def _run_step(self, force_fn, stepping: np.ndarray):
        ctrl, actuator, nominal, book = (
            self.controller,
            self.actuator,
            self.nominal_params,
            self.book,
        )
        moving = book.reference.moving
        step_reference = None if moving else book.reference_state()  # constant in the step

        # The last observation evaluated the controller at this very state: reuse it
        # for the first substep unless something changed since (gains, a reset, ...).
        pending = self._pending_evaluation
        first = [
            pending is not None
            and pending[0] is ctrl
            and pending[1] == ctrl.generation
            and pending[2] == book.version
        ]

        def substep_input(state: np.ndarray, t: np.ndarray, running: np.ndarray):
            # ``state`` is the measured state; X^d(t) and its feed-forward per substep.
            evaluation = pending[3] if first[0] else None
            first[0] = False
            if moving:
                baseline = ctrl.compute(
                    state, book.reference_state(t), book.reference_rate(t), evaluation=evaluation
                )
            else:
                baseline = ctrl.compute(state, step_reference, evaluation=evaluation)
            applied = force_fn(baseline)
            # Record only running instances, as a scalar env stops at divergence.
            if running.all():
                self._last_baseline, self._last_applied = baseline, applied
            else:
                self._last_baseline = np.where(running, baseline, self._last_baseline)
                self._last_applied = np.where(running, applied, self._last_applied)
            # The controller's trig of this (true) state serves the integrator's first stage.
            return actuator.input_from_force(nominal, applied, state[:, 1]), ctrl.trig

        return self._run_period(stepping, substep_input)

    def step_with(self, input_fn):
        raise NotImplementedError(
            f"{type(self).__name__} runs its own controller; use step(actions)"
        )

    # Observation and info ---------------------------------------------------
    def _observations(self) -> np.ndarray:
        crane_obs = super()._observations()
        book, c = self.book, self.controller
        ev = c.evaluate(book.measured, book.reference_state(), book.reference_rate(book.time))
        self._pending_evaluation = (c, c.generation, book.version, ev)
        extra = internal_features(ev.xi, ev.w, ev.force, book.force_scale)
        parts = [crane_obs, extra.astype(np.float32), self._extra_observation()]
        out = np.concatenate(parts, axis=1).astype(np.float32)
        space = self.single_observation_space
        return np.minimum(np.maximum(out, space.low), space.high)  # np.clip, faster

    def _extra_observation(self) -> np.ndarray:
        return np.zeros((self.num_envs, 0), dtype=np.float32)

    def _infos(self, mask, terminated, reasons) -> dict[str, Any]:
        info = super()._infos(mask, terminated, reasons)
        rows = {
            "name": self._names,
            **controller_info(self.controller, self._last_baseline, self._last_applied),
        }
        rows.update(self._extra_info(reasons is not None))
        info["controller"], info["_controller"] = vector_info(rows, mask), mask.copy()
        return info

    def _extra_info(self, stepped: bool) -> dict[str, np.ndarray]:
        return {}


class DPCraneResidualVectorEnv(ControllerLoopVectorEnv):
    """``N`` :class:`~crane_gym.envs.DPCraneResidualEnv` envs: the agent adds a held
    residual ``residual_scale * max_force * a`` to the controller's force (same docs)."""

    def __init__(self, num_envs: int = 1, *, residual_scale: float = 0.2, **kwargs: Any):
        validate_positive("DPCraneResidualEnv", "residual_scale", residual_scale)
        super().__init__(num_envs, **kwargs)
        self.residual_scale = float(residual_scale)
        self.max_residual = self.residual_scale * self.force_scale
        self._residual = np.zeros(self.num_envs)

    def step(self, actions):
        stepping = self._begin_step()
        a = checked_actions(actions, self.num_envs, 1, stepping)
        residual = residual_force(a, self.max_residual)
        self._residual = np.where(stepping, residual, 0.0)
        return self._run_step(lambda f: f + residual, stepping)

    def _extra_info(self, stepped: bool) -> dict[str, np.ndarray]:
        # Step infos only (reset infos have none), as the scalar env.
        return {"residual_force": self._residual} if stepped else {}


class DPCraneTuningVectorEnv(ControllerLoopVectorEnv):
    """``N`` :class:`~crane_gym.envs.DPCraneTuningEnv` envs: each step's action sets the
    controller gains of its instance (same docs, ranges and validation)."""

    def __init__(
        self,
        num_envs: int = 1,
        *,
        controller: Controller,
        tunables=("theta", "gamma"),
        ranges=None,
        **kwargs,
    ):
        tuning = TuningSpec.build(controller.TUNABLES, tunables, ranges)
        extra = [f"{n}_fraction" for n in tuning.names]
        super().__init__(
            num_envs, controller=controller, extra_names=extra, action_size=tuning.size, **kwargs
        )
        self.tuning = tuning
        defaults = {n: getattr(self.controller.params, n) for n in tuning.names}
        self.default_gains = tuning.clip(defaults)

    def _on_reset(self, mask: np.ndarray) -> None:
        super()._on_reset(mask)
        self.controller.set_tunables(mask=mask, **self.default_gains)

    def _extra_observation(self) -> np.ndarray:
        current = {n: getattr(self.controller, n) for n in self.tuning.names}
        return self.tuning.normalized(current).astype(np.float32)

    def step(self, actions):
        stepping = self._begin_step()
        a = checked_actions(actions, self.num_envs, self.tuning.size, stepping)
        values = self.tuning.values(a)
        self.controller.set_tunables(mask=stepping, **{n: v[stepping] for n, v in values.items()})
        return self._run_step(lambda f: f, stepping)
