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

import copy
from typing import Any

import numpy as np
from gymnasium import spaces

from ..envs.controller_loop import LoopOptions, check_controller, controller_info
from ..envs.features import (
    ResidualChannel,
    SchedulePrior,
    TuningSpec,
    internal_features,
    unchanged_force,
)
from ..envs.step_signals import SubstepSignals, checked_rewards
from ..episodes import checked_actions, vector_info
from ..protocols import Controller
from .dp_crane import DPCraneVectorEnv

__all__ = ["ControllerLoopVectorEnv", "DPCraneResidualVectorEnv", "DPCraneTuningVectorEnv"]


class ControllerLoopVectorEnv(LoopOptions, DPCraneVectorEnv):
    """Base class: a batched controller computes the force at every substep.

    Subclasses define the action space, the extra observation columns
    (``extra_names``, ``_extra_observation``) and ``step``, which calls
    :meth:`_run_step` with ``force_fn(baseline) -> applied``, and end their
    ``__init__`` with :meth:`_start_twin`. ``reward``, ``baseline_subtracted``,
    ``observe_plant`` and ``observe_progress`` are those of the scalar envs.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        controller: Controller,
        extra_names=(),
        action_size: int = 1,
        reward="tracking",
        baseline_subtracted: bool = False,
        observe_plant: bool = False,
        observe_progress: bool = False,
        **env_kwargs: Any,
    ):
        super().__init__(num_envs, **env_kwargs)
        self.controller = check_controller(controller, self.dt, self.num_envs)
        self._configure_loop(
            reward, baseline_subtracted, observe_plant, observe_progress, extra_names
        )
        self.single_action_space = spaces.Box(-1.0, 1.0, (action_size,), dtype=np.float32)
        high = self._observation_high(self.single_observation_space.high, len(extra_names))
        self._set_spaces(spaces.Box(-high, high, dtype=np.float32))
        self._last_baseline = np.zeros(self.num_envs)
        self._last_applied = np.zeros(self.num_envs)
        self._pending_evaluation = None
        self._names = np.full(self.num_envs, controller.NAME, dtype=object)
        self._signals = None
        if self._needs_signals:
            self._signals = SubstepSignals(
                self.num_envs, self.n_substeps, self.dt, controller, self.force_of_input
            )
            self.add_substep_listener(self._signals.on_vector_substep)
        self._velocity_start = self._velocity_change = np.zeros(self.num_envs)
        self._step_context = None  # (stepping, diverged) of the step being finished
        self._twin_running = np.zeros(self.num_envs, dtype=bool)
        self._twin_rewards = np.zeros(self.num_envs)

    # Episode hooks ----------------------------------------------------------
    def _reset_instances(self, mask: np.ndarray, targets=None, initial=None) -> None:
        twin = self._twin
        if twin is not None:  # before this env draws: the twin gets copies of its generators
            if twin._rngs is None:
                twin._rngs = [None] * self.num_envs
            for i in np.flatnonzero(mask).tolist():
                twin._rngs[i] = copy.deepcopy(self._rngs[i])
        super()._reset_instances(mask, targets, initial)
        if twin is not None:
            twin._reset_instances(mask, targets, initial)
            twin._twin_running[mask] = True

    def _on_reset(self, mask: np.ndarray) -> None:
        everyone = bool(mask.all())
        book = self.book
        self.controller.reset(book.measured, book.reference_state(), None if everyone else mask)
        self._last_baseline[mask] = 0.0
        self._last_applied[mask] = 0.0
        self._velocity_change[mask] = 0.0
        if self._signals is not None:
            self._signals.restart(mask)

    def _controller_reference(self, reference, rate, running):
        """The reference and feed-forward the controller tracks this substep."""
        return reference, rate

    def _observed_reference(self, reference, rate):
        """The reference and feed-forward the observation evaluates the controller at."""
        return reference, rate

    @property
    def _reuses_evaluation(self) -> bool:
        """Whether the observation's evaluation may serve the next first substep."""
        return True

    # Stepping -------------------------------------------------------------
    def _run_step(self, force_fn, stepping: np.ndarray):
        if self._twin is not None:
            self._twin_rewards = self._twin._shadow_step(stepping)
        self._velocity_start = self.book.measured[:, 1].copy()
        if self._signals is not None:
            self._signals.begin()
        return self._run_period(stepping, self._substep_input(force_fn))

    def _substep_input(self, force_fn):
        """The integrator's per-substep callback: the controller on the measured state."""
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
            self._reuses_evaluation
            and pending is not None
            and pending[0] is ctrl
            and pending[1] == ctrl.generation
            and pending[2] == book.version
        ]

        def substep_input(state: np.ndarray, t: np.ndarray, running: np.ndarray):
            # ``state`` is the measured state; X^d(t) and its feed-forward per substep.
            evaluation = pending[3] if first[0] else None
            first[0] = False
            if moving:
                reference, rate = book.reference_state(t), book.reference_rate(t)
            else:
                reference, rate = step_reference, None
            reference, rate = self._controller_reference(reference, rate, running)
            baseline = ctrl.compute(state, reference, rate, evaluation=evaluation)
            applied = force_fn(baseline)
            # Record only running instances, as a scalar env stops at divergence.
            if running.all():
                self._last_baseline, self._last_applied = baseline, applied
            else:
                self._last_baseline = np.where(running, baseline, self._last_baseline)
                self._last_applied = np.where(running, applied, self._last_applied)
            # The controller's trig of this (true) state serves the integrator's first stage.
            return actuator.input_from_force(nominal, applied, state[:, 1]), ctrl.trig

        return substep_input

    def _finish_step(self, stepping: np.ndarray, diverged: np.ndarray):
        if self._signals is not None:
            self._signals.end()
        change = self.book.measured[:, 1] - self._velocity_start
        self._velocity_change = np.where(stepping, change, self._velocity_change)
        self._step_context = (stepping, diverged)
        return super()._finish_step(stepping, diverged)

    def _shadow_step(self, stepping: np.ndarray) -> np.ndarray:
        """The twin's step: the baseline alone on the instances that step and whose
        twin episode runs; returns its ``(N,)`` rewards (0 elsewhere)."""
        active = stepping & self._twin_running
        if not active.any():
            return np.zeros(self.num_envs)
        if self._signals is not None:
            self._signals.begin()
        with np.errstate(over="ignore", invalid="ignore"):
            diverged = self._integrate(active, self._substep_input(unchanged_force), None)
        if self._signals is not None:
            self._signals.end()
        reasons, terminated, truncated = self.book.outcome(active, diverged, self.max_episode_steps)
        rewards = np.where(active, self._own_rewards(terminated), 0.0)
        self._twin_running &= ~(terminated | truncated)
        return rewards

    def step_with(self, input_fn):
        raise NotImplementedError(
            f"{type(self).__name__} runs its own controller; use step(actions)"
        )

    # Reward, observation and info ---------------------------------------------
    def _rewards(self) -> np.ndarray:
        stepping, diverged = self._step_context
        reasons = self.constraints.reasons(self.book.state, diverged)
        rewards = self._own_rewards(stepping & (reasons != ""))
        if self._twin is not None:
            rewards = rewards - self._twin_rewards
        return rewards

    def _own_rewards(self, terminated: np.ndarray) -> np.ndarray:
        """This step's rewards (see ``reward=``), before a baseline is subtracted."""
        if self._reward_fn is None:
            return self.book.rewards() * self.control_period
        target, horizon = self.book.reference.target, self.episode_duration
        signals = self._signals.signals(terminated, target, horizon)
        return checked_rewards(self._reward_fn(signals), self.num_envs)

    def _observations(self) -> np.ndarray:
        crane_obs = super()._observations()
        book, c = self.book, self.controller
        reference, rate = self._observed_reference(
            book.reference_state(), book.reference_rate(book.time)
        )
        ev = c.evaluate(book.measured, reference, rate)
        self._pending_evaluation = (c, c.generation, book.version, ev)
        extra = internal_features(ev.xi, ev.w, ev.force, book.force_scale)
        parts = [crane_obs, extra.astype(np.float32), self._extra_observation()]
        parts += self._observed_signals(book, ev.xi)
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
    """``N`` :class:`~crane_gym.envs.DPCraneResidualEnv` envs: the agent's held residual
    acts on the force, the reference or the reaching law (same docs and validation)."""

    def __init__(
        self,
        num_envs: int = 1,
        *,
        controller: Controller,
        residual_scale: float = 0.2,
        residual: str = "force",
        max_offset: float = 0.5,
        max_offset_rate: float = 1.0,
        max_offset_acceleration: float = 2.0,
        **kwargs: Any,
    ):
        kwargs["extra_names"] = ResidualChannel.names_of(residual)
        super().__init__(num_envs, controller=controller, **kwargs)
        self.channel = ResidualChannel(
            residual, self.controller, self.num_envs, self.force_scale, self.dt,
            residual_scale, max_offset, max_offset_rate, max_offset_acceleration,
        )  # fmt: skip
        self.residual = residual
        self.residual_scale = float(residual_scale)
        self.max_residual = self.channel.max_residual
        self._stepping = np.zeros(self.num_envs, dtype=bool)
        self._start_twin()

    def _on_reset(self, mask: np.ndarray) -> None:
        super()._on_reset(mask)
        self.channel.reset(mask)

    def _controller_reference(self, reference, rate, running):
        return self.channel.shaped(reference, rate, running)

    def _observed_reference(self, reference, rate):
        return self.channel.held(reference, rate)

    @property
    def _reuses_evaluation(self) -> bool:
        return not self.channel.shapes_reference  # the offset's rate enters the next one

    def _extra_observation(self) -> np.ndarray:
        return self.channel.observation().astype(np.float32)

    def step(self, actions):
        stepping = self._begin_step()
        a = checked_actions(actions, self.num_envs, 1, stepping)
        self._stepping = stepping
        return self._run_step(self.channel.apply(a, stepping), stepping)

    def _extra_info(self, stepped: bool) -> dict[str, np.ndarray]:
        # Step infos only (reset infos have none), as the scalar env: the channel after
        # the step, zero where nothing stepped.
        if not stepped:
            return {}
        return {k: np.where(self._stepping, v, 0.0) for k, v in self.channel.info_rows().items()}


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
        reward="paper",
        prior=None,
        **kwargs,
    ):
        tuning = TuningSpec.build(controller.TUNABLES, tunables, ranges)
        extra = [f"{n}_fraction" for n in tuning.names]
        super().__init__(
            num_envs,
            controller=controller,
            extra_names=extra,
            action_size=tuning.size,
            reward=reward,
            **kwargs,
        )
        self.tuning = tuning
        defaults = {n: getattr(self.controller.params, n) for n in tuning.names}
        self.default_gains = tuning.clip(defaults)
        self.prior = None if prior is None else SchedulePrior(tuning, self.default_gains, prior)
        self._start_twin()

    @property
    def default_action(self) -> np.ndarray:
        """``(N, k)`` actions that map (up to rounding) onto :attr:`default_gains`."""
        gains = {n: np.full(self.num_envs, v) for n, v in self.default_gains.items()}
        return self.tuning.normalized(gains).astype(np.float32)

    def _on_reset(self, mask: np.ndarray) -> None:
        super()._on_reset(mask)
        self.controller.set_tunables(mask=mask, **self.default_gains)

    def _extra_observation(self) -> np.ndarray:
        current = {n: getattr(self.controller, n) for n in self.tuning.names}
        return self.tuning.normalized(current).astype(np.float32)

    def step(self, actions):
        stepping = self._begin_step()
        a = checked_actions(actions, self.num_envs, self.tuning.size, stepping)
        if self.prior is not None:
            a = self.prior.actions(a, self.book.time)
        values = self.tuning.values(a)
        self.controller.set_tunables(mask=stepping, **{n: v[stepping] for n, v in values.items()})
        return self._run_step(unchanged_force, stepping)
