"""Envs that run a controller at every 1 ms physics substep inside the env step.

* :class:`DPCraneResidualEnv` (``DPCraneResidual-v0``): the agent's residual acts on
  the controller's force, the reference it tracks or its reaching law.
* :class:`DPCraneTuningEnv` (``DPCraneTuning-v0``): the agent re-tunes the
  controller's gains online (theta and gamma of NSSTC by default).

Both take ``reward=`` (:mod:`crane_gym.envs.step_signals`), ``baseline_subtracted=``
(a twin env running the baseline alone on the same draws), ``observe_plant=`` and
``observe_progress=``.

Both compose a :class:`~crane_gym.envs.dp_crane.DPCraneEnv` and any controller that
follows :class:`~crane_gym.protocols.Controller`; the registered ids build the
paper's controllers by name through ``baselines.envs`` (this package never imports
``baselines``). Their per-step pieces (:mod:`crane_gym.envs.features`) are batched,
shared with the native vector versions in :mod:`crane_gym.vector.controller_loop`.
"""

from __future__ import annotations

import copy
import textwrap
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..episodes import OBSERVATION_NAMES, checked_actions
from ..protocols import Controller
from .dp_crane import DPCraneEnv
from .features import (
    INTERNAL_NAMES,
    PLANT_NAMES,
    PROGRESS_NAMES,
    ResidualChannel,
    SchedulePrior,
    TuningSpec,
    checked_flag,
    internal_features,
    loop_observation_high,
    plant_features,
    progress_features,
    unchanged_force,
)
from .step_signals import SubstepSignals, checked_rewards, resolve_reward

_ONE = np.ones(1, dtype=bool)

__all__ = [
    "CRANE_ATTRIBUTES",
    "ControllerLoopEnv",
    "DPCraneResidualEnv",
    "DPCraneTuningEnv",
    "check_controller",
]

#: The crane's public attributes these envs answer for it (as ``get_attr`` on any
#: vector backend expects of every id).
CRANE_ATTRIBUTES = (
    "state",
    "measured_state",
    "time",
    "target",
    "params",
    "base_params",
    "nominal_params",
    "scenario",
    "actuator",
    "constraints",
    "dt",
    "n_substeps",
    "control_period",
    "episode_duration",
    "max_substeps",
    "force_scale",
    "book",
    "config",
    "reward_fn",
    "matched_disturbance",
    "unmatched_disturbance",
    "force_of_input",
    "reference_state",
)


def check_controller(controller, dt: float, num_envs: int):
    """``controller`` if it follows :class:`~crane_gym.protocols.Controller` with this
    ``dt`` and batch size, else ``ValueError``."""
    if not isinstance(controller, Controller):
        raise ValueError(
            "controller must follow crane_gym.protocols.Controller (reset, evaluate, "
            f"compute, set_tunables, NAME, TUNABLES, internals), got {controller!r}"
        )
    if abs(controller.dt - dt) > 1e-12:
        raise ValueError(
            f"controller.dt ({controller.dt}) must equal the env's physics substep ({dt})"
        )
    if controller.num_envs != num_envs:
        raise ValueError(f"controller.num_envs ({controller.num_envs}) must be {num_envs}")
    return controller


def controller_info(controller, baseline, applied) -> dict[str, Any]:
    """The ``info["controller"]`` entries as ``(N,)`` arrays."""
    c = controller
    return {
        "xi": c.xi,
        "w": c.w,
        "u_eq": c.u_eq,
        "u_sw": c.u_sw,
        "baseline_force": baseline,
        "applied_force": applied,
        **{name: getattr(c, name) for name in c.TUNABLES},
    }


class LoopOptions:
    """What the scalar and the vector controller-loop envs configure alike: the
    reward, the baseline twin and the plant and progress observations (documented in
    the envs)."""

    def _configure_loop(
        self, reward, baseline_subtracted, observe_plant, observe_progress, extra_names
    ):
        """Validate and keep the options; the observation columns after the internals."""
        self.reward = reward
        self._reward_fn = resolve_reward(reward)
        self.baseline_subtracted = checked_flag("baseline_subtracted", baseline_subtracted)
        self.observe_plant = checked_flag("observe_plant", observe_plant)
        self.observe_progress = checked_flag("observe_progress", observe_progress)
        self.extra_names = (
            *extra_names,
            *(PLANT_NAMES if self.observe_plant else ()),
            *(PROGRESS_NAMES if self.observe_progress else ()),
        )
        self._twin = None

    def _observation_high(self, crane_high, extra_count: int) -> np.ndarray:
        return loop_observation_high(
            crane_high, extra_count, self.observe_plant, self.observe_progress
        )

    @property
    def _needs_signals(self) -> bool:
        return self._reward_fn is not None or self.observe_plant or self.observe_progress

    def _observed_signals(self, book, xi_end) -> list[np.ndarray]:
        """The ``(N, k)`` plant and progress columns where observed (float32)."""
        parts = []
        if self.observe_plant:
            plant = plant_features(
                xi_end, self._signals.summary, self._velocity_change, self.controller,
                book.force_scale,
            )  # fmt: skip
            parts.append(plant)
        if self.observe_progress:
            peak = self._signals.peak_force
            parts.append(progress_features(book.time, peak, book.force_scale))
        return [part.astype(np.float32) for part in parts]

    def _start_twin(self) -> None:
        """With ``baseline_subtracted``: a copy of this env, made before anything ran
        (the reward object is shared, not copied), that runs the baseline alone in
        lockstep on the same draws (``_shadow_step``)."""
        if getattr(self._reward_fn, "needs_baseline", False) and not self.baseline_subtracted:
            raise ValueError(
                f"reward {getattr(self._reward_fn, 'name', self.reward)!r} prices the excess "
                "over the baseline on the same draws: pass baseline_subtracted=True"
            )
        if self.baseline_subtracted:
            twin = copy.deepcopy(self, {id(self.reward): self.reward})
            twin.baseline_subtracted = False
            twin.render_mode = None
            self._twin = twin
            if self._signals is not None:  # the excess terms are over the twin's
                self._signals.baseline = twin._signals


class ControllerLoopEnv(LoopOptions, gym.Env):
    """Base class. It composes a :class:`~crane_gym.envs.dp_crane.DPCraneEnv` and runs a
    controller at every physics substep via ``DPCraneEnv.step_with``, on the state
    the crane's sensor measures (exact without a sensor model). It tracks the
    crane's reference ``X^d(t)``, with its rate as feed-forward. It is a ``gym.Env``
    rather than a ``gym.Wrapper`` because it replaces the crane's step by its own
    1 kHz loop; ``.env`` is the crane env and random numbers are the crane's.

    ``reward``, ``baseline_subtracted``, ``observe_plant`` and ``observe_progress`` are
    documented in the subclasses. Subclasses define the action space, the extra
    observation columns (``extra_names``) and ``step``, which calls
    :meth:`_run_step` with ``force_fn(baseline_force) -> applied force``, and end
    their ``__init__`` with :meth:`_start_twin`.
    """

    def __init__(
        self,
        env: DPCraneEnv,
        controller: Controller,
        extra_names=(),
        *,
        reward="tracking",
        baseline_subtracted: bool = False,
        observe_plant: bool = False,
        observe_progress: bool = False,
    ):
        if not isinstance(env, DPCraneEnv):
            raise ValueError(f"env must be a DPCraneEnv, got {env!r}")
        self.env = env
        self.controller = check_controller(controller, env.dt, 1)
        self.metadata = dict(env.metadata)
        self._configure_loop(
            reward, baseline_subtracted, observe_plant, observe_progress, extra_names
        )
        high = self._observation_high(env.observation_space.high, len(extra_names))
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self._last_baseline = np.zeros(1)
        self._last_applied = np.zeros(1)
        self._signals = None
        if self._needs_signals:
            self._signals = SubstepSignals(
                1, env.n_substeps, env.dt, controller, env.force_of_input
            )
            env.add_substep_listener(self._signals.on_substep)
        self._velocity_change = np.zeros(1)
        self._twin_running = False

    def __getattr__(self, name: str):
        if name in CRANE_ATTRIBUTES and "env" in self.__dict__:
            return getattr(self.__dict__["env"], name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def observation_names(self) -> tuple[str, ...]:
        return (*OBSERVATION_NAMES, *INTERNAL_NAMES, *self.extra_names)

    # The render mode is the crane's (it renders).
    @property
    def render_mode(self):
        return self.env.render_mode

    @render_mode.setter
    def render_mode(self, value) -> None:
        self.env.render_mode = value

    @property
    def spec(self):
        return self.env.spec

    @spec.setter
    def spec(self, value) -> None:
        self.env.spec = value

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

    # Substep listeners are the crane's.
    def add_substep_listener(self, listener) -> None:
        self.env.add_substep_listener(listener)

    def remove_substep_listener(self, listener) -> None:
        self.env.remove_substep_listener(listener)

    # Gymnasium API --------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        twin = self._twin
        # The twin draws what this env draws: the same seed, or a copy of the generator.
        twin_rng = copy.deepcopy(self.env.np_random) if twin is not None and seed is None else None
        obs, info = self.env.reset(seed=seed, options=options)
        book = self.env.book
        self.controller.reset(book.measured, book.reference_state())
        self._on_reset()
        self._last_baseline = np.zeros(1)
        self._last_applied = np.zeros(1)
        self._velocity_change = np.zeros(1)
        if self._signals is not None:
            self._signals.restart(_ONE)
        if twin is not None:
            if twin_rng is not None:
                twin.env.np_random = twin_rng
            twin.reset(seed=seed, options=options)
            twin._twin_running = True
        return self._augment(obs), self._with_controller_info(info)

    def _on_reset(self) -> None:
        """Subclasses restore what an episode starts with (e.g. default gains)."""

    def _controller_reference(self, reference, rate, running):
        """The reference and feed-forward the controller tracks this substep."""
        return reference, rate

    def _observed_reference(self, reference, rate):
        """The reference and feed-forward the observation evaluates the controller at."""
        return reference, rate

    def _run_step(self, force_fn):
        """One env step with ``force_fn(baseline_force) -> applied force`` per substep."""
        crane, ctrl = self.env, self.controller
        book, nominal, actuator = crane.book, crane.nominal_params, crane.actuator
        twin_reward = self._twin._shadow_step() if self._twin is not None else 0.0
        velocity_start = book.measured[:, 1].copy()
        if self._signals is not None:
            self._signals.begin()

        def input_fn(state: np.ndarray, t: float) -> float:
            reference, rate = self._controller_reference(
                book.reference_state(t), book.reference_rate(t), _ONE
            )
            baseline = ctrl.compute(state[None], reference, rate)
            applied = force_fn(baseline)
            self._last_baseline, self._last_applied = baseline, applied
            return float(actuator.input_from_force(nominal, applied, state[1])[0])

        obs, reward, terminated, truncated, info = crane.step_with(input_fn)
        self._velocity_change = book.measured[:, 1] - velocity_start
        reward = self._step_reward(reward, terminated) - twin_reward
        return self._augment(obs), reward, terminated, truncated, self._with_controller_info(info)

    def _step_reward(self, crane_reward: float, terminated: bool) -> float:
        """This step's reward (see ``reward=``), before a baseline is subtracted."""
        if self._signals is not None:
            self._signals.end()
        if self._reward_fn is None:
            return crane_reward * self.env.control_period
        signals = self._signals.signals(
            np.array([terminated]), self.env.book.reference.target, self.env.episode_duration
        )
        return float(checked_rewards(self._reward_fn(signals), 1)[0])

    def _shadow_step(self) -> float:
        """The twin's step: the baseline alone (neutral channel); 0 once it has ended."""
        if not self._twin_running:
            return 0.0
        _, reward, terminated, truncated, _ = self._run_step(unchanged_force)
        self._twin_running = not (terminated or truncated)
        return reward

    def _augment(self, obs: np.ndarray) -> np.ndarray:
        """Crane observation + controller internals evaluated at the current state."""
        book = self.env.book
        t = self.env.time
        reference, rate = self._observed_reference(book.reference_state(), book.reference_rate(t))
        ev = self.controller.evaluate(book.measured, reference, rate)
        extra = internal_features(ev.xi, ev.w, ev.force, book.force_scale)
        parts = [obs, extra[0].astype(np.float32), self._extra_observation()]
        signals = self._observed_signals(book, ev.xi)
        parts += [part[0] for part in signals]
        out = np.concatenate(parts).astype(np.float32)
        return np.clip(out, self.observation_space.low, self.observation_space.high)

    def _extra_observation(self) -> np.ndarray:
        return np.zeros(0, dtype=np.float32)

    def _with_controller_info(self, info: dict) -> dict:
        c = self.controller
        values = controller_info(c, self._last_baseline, self._last_applied)
        info["controller"] = {"name": c.NAME, **{k: float(v[0]) for k, v in values.items()}}
        return info

    def render(self):
        return self.env.render()

    def close(self):
        self.env.close()


class DPCraneResidualEnv(ControllerLoopEnv):
    r"""
    ## Description

    The double-pendulum crane of :class:`~crane_gym.envs.dp_crane.DPCraneEnv` with
    one of the paper's controllers (NSSTC-ISM by default) in the loop. At every
    1 ms physics substep of an env step the controller computes its force from the
    measured state (exact unless the scenario has a sensor model) and the reference
    ``X^d(t)`` (with its feed-forward). The agent's residual, held over the step,
    acts on one of three channels (``residual=``):

    * ``"force"`` (default): added to the controller's force,
      ``F_c = F_baseline(X(t)) + residual_scale * max_force * a``. The integral
      sliding mode treats it as a matched disturbance and works against it;
    * ``"reference"``: shapes the reference the controller tracks: it gets
      ``X^d + [o, o', 0, 0, 0, 0]`` and the offset's rate ``[o', o'', 0, 0, 0, 0]``
      as feed-forward, where the offset ``o`` follows the goal ``max_offset * a``
      smoothly (speed at most ``max_offset_rate``, acceleration at most
      ``max_offset_acceleration``, never past the goal, so ``|o| <= max_offset``;
      its velocity is continuous, as a jump would make the sliding variable jump:
      :class:`~crane_gym.envs.features.ResidualChannel`). The sliding mode tracks
      the shaped reference instead of rejecting it; reward and observation still
      measure against the task's ``X^d``;
    * ``"switching"``: added to the reaching law of the sliding-mode controllers,
      ``u_sw = (Gamma B)^-1 (v + r)`` with
      ``r = residual_scale * max_force * |Gamma B0| * a`` (at rest the same force
      bound as ``"force"``). A controller without a reaching law (``lqr``, ``lqi``,
      ``pd``, ``zvd``) raises ``ValueError``.

    With ``a = 0`` every channel reproduces the baseline controller alone
    (``tests/test_lever.py`` pins it to 1e-12).

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the residual as a fraction of its bound (default
    0.2 x 250 N = 50 N for ``"force"``; 0.5 m for ``"reference"``). Values outside
    ``[-1, 1]`` are clipped; NaN, infinite or wrongly shaped actions raise
    ``ValueError``. The applied force is saturated at the actuator limit; in voltage
    mode it is turned into a voltage with eq. (9) and the nominal model.

    ## Observation Space

    ``Box(-high, high, (11 + m,), float32)``, ``m`` the columns after the internals:
    the crane's 8 observations, then the controller's internals evaluated at the
    current state (before the next step), then the channel's state (``"reference"``
    only), the plant columns (``observe_plant=True`` only) and the progress columns
    (``observe_progress=True`` only):

    | Num | Observation                                        | high     | Unit |
    |-----|----------------------------------------------------|----------|------|
    | 0-7 | ``DPCraneEnv`` observation (see its table)          | as there |      |
    | 8   | sliding variable ``xi / 10`` (eq. 11)               | 10       | -    |
    | 9   | super-twisting integral ``w / 50`` (0 for ISMC)     | 10       | -    |
    | 10  | baseline force ``F_baseline / max_force``           | 1        | -    |
    | 11  | ``"reference"``: offset ``o / max_offset``           | 1        | -    |
    | 12  | ``"reference"``: its rate ``o' / max_offset_rate``   | 1        | -    |
    <PLANT_COLUMNS>

    Values beyond ``high`` are clipped; with ``"reference"`` the internals are
    evaluated against the shaped reference. ``info["controller"]`` has the unscaled
    ``xi``, ``w``, ``u_eq``, ``u_sw``, the last substep's ``baseline_force`` and
    ``applied_force`` [N], the controller's gains and, in step infos, the channel's
    state: ``residual_force`` [N], or ``reference_offset`` [m],
    ``reference_offset_rate`` [m/s] and ``offset_goal`` [m], or ``reaching_offset``.

    <PLANT_NOTE>

    ## Rewards

    <REWARDS>

    Default ``"tracking"``: the residual acts on the quantities the crane's
    quadratic cost weighs (position, sways, force), in units per second.

    ## Starting State

    As ``DPCraneEnv`` (``reset(options={"initial_state": ..., "target": ...})``).
    The controller's ``e(0)``, surface integral, ``w`` and clock reset with it, and
    so do the residual channel's offset and reaching offset.

    ## Episode End

    As ``DPCraneEnv``: termination on sway, rail or divergence (with
    ``info["termination_reason"]``), truncation after ``episode_duration``.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``baseline`` | ``"nsstc"`` | a name of ``baselines.CONTROLLERS``, or a controller |
    | ``residual`` | ``"force"`` | the channel: ``"force"``, ``"reference"``, ``"switching"`` |
    | ``residual_scale`` | ``0.2`` | ``"force"``, ``"switching"``: bound over ``max_force`` |
    | ``max_offset`` | ``0.5`` | ``"reference"``: largest offset [m] |
    | ``max_offset_rate`` | ``1.0`` | ``"reference"``: largest offset speed [m/s] |
    | ``max_offset_acceleration`` | ``2.0`` | ``"reference"``: largest offset acceleration [m/s^2] |
    | ``reward`` | ``"tracking"`` | see Rewards |
    | ``baseline_subtracted`` | ``False`` | reward minus the baseline's on the same draws |
    | ``observe_plant`` | ``False`` | append the plant columns |
    | ``observe_progress`` | ``False`` | append the elapsed time and the peak force so far |
    | ``controller_kwargs`` | ``None`` | the controller's parameters, e.g. ``{"theta": 4}`` |
    | every ``DPCraneEnv`` keyword | | the crane (``scenario=``, ``control_period=``, ...) |

    ``gym.make("DPCraneResidual-v0", baseline="mstc", residual="reference",
    reward="paper", controller_kwargs={"theta": 4}, control_period=0.02)``; the
    entry point is ``baselines.envs.make_residual_env``, which builds the controller
    on the crane's nominal model (it keeps it under ``"mismatch"``). The class
    itself takes a ``DPCraneEnv`` and any object following
    :class:`~crane_gym.protocols.Controller`.

    ## Version History

    * v0: initial release. Added since, without changing the default observation:
      ``residual=``, ``reward=``, ``baseline_subtracted=``, ``observe_plant=``,
      ``observe_progress=``; the rewards are accrued per second of simulated time
      (the crane's reward times the control period), so returns compare across
      control periods.
    """

    def __init__(
        self,
        env: DPCraneEnv,
        controller: Controller,
        residual_scale: float = 0.2,
        *,
        residual: str = "force",
        max_offset: float = 0.5,
        max_offset_rate: float = 1.0,
        max_offset_acceleration: float = 2.0,
        reward="tracking",
        baseline_subtracted: bool = False,
        observe_plant: bool = False,
        observe_progress: bool = False,
    ):
        if not isinstance(env, DPCraneEnv):
            raise ValueError(f"env must be a DPCraneEnv, got {env!r}")
        check_controller(controller, env.dt, 1)
        channel = ResidualChannel(
            residual, controller, 1, env.force_scale, env.dt,
            residual_scale, max_offset, max_offset_rate, max_offset_acceleration,
        )  # fmt: skip
        super().__init__(
            env,
            controller,
            extra_names=channel.extra_names,
            reward=reward,
            baseline_subtracted=baseline_subtracted,
            observe_plant=observe_plant,
            observe_progress=observe_progress,
        )
        self.channel = channel
        self.residual = residual
        self.residual_scale = float(residual_scale)
        self.max_residual = channel.max_residual
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self._start_twin()

    def _on_reset(self) -> None:
        self.channel.reset(_ONE)

    def _controller_reference(self, reference, rate, running):
        return self.channel.shaped(reference, rate, running)

    def _observed_reference(self, reference, rate):
        return self.channel.held(reference, rate)

    def _extra_observation(self) -> np.ndarray:
        return self.channel.observation()[0].astype(np.float32)

    def step(self, action):
        a = checked_actions(action, 1, 1, single=True)
        obs, reward, terminated, truncated, info = self._run_step(self.channel.apply(a, _ONE))
        info["controller"].update({k: float(v[0]) for k, v in self.channel.info_rows().items()})
        return obs, reward, terminated, truncated, info


class DPCraneTuningEnv(ControllerLoopEnv):
    r"""
    ## Description

    The double-pendulum crane of :class:`~crane_gym.envs.dp_crane.DPCraneEnv` under
    one of the paper's controllers (NSSTC-ISM by default), whose gains the agent
    re-tunes online, as the paper's Remark 4 and conclusions suggest. Each env step
    maps the action affinely onto the gain ranges; the controller then runs at every
    1 ms substep with those gains until the next step. Only the gains change: the
    surface integral, ``w`` and the clock carry on.

    How much the gains move the return: ``DPCraneTuning-v0`` on ``paper-zero``
    (seed 0) holding each setting for the whole episode: the return under each named
    reward:

    <!-- BEGIN LEVER TABLE: python -m tools.lever_table (do not edit) -->
    | theta | gamma | ``tracking`` | ``paper`` | ``motion`` | ``positioning`` minus Table 3's |
    |---|---|---|---|---|---|
    | 2 | 1 | -1.8435 | -9.7892 | -10.5126 | 0.0115 |
    | 2 | 100 | -1.8444 | -9.6833 | -10.5192 | 0.0059 |
    | 10 | 1 | -1.8434 | -10.0069 | -10.5352 | -0.0486 |
    | 10 | 100 | -1.8437 | -9.8589 | -10.5410 | -0.0877 |
    | 3 | 50 | -1.8439 | -9.6028 | -10.5294 | 0.0000 |
    <!-- END LEVER TABLE -->

    ## Action Space

    ``Box(-1, 1, (k,), float32)``, one component per name in ``tunables``; component
    ``a_j`` (clipped to ``[-1, 1]``) gives ``low_j + (a_j + 1)/2 (high_j - low_j)``.
    Default ranges (``crane_gym.envs.features.DEFAULT_RANGES``):

    | tunable | range | note |
    |---|---|---|
    | ``theta`` | [2, 10] | smoothness factor, ``y = (theta-1)/theta``, ``M = (theta-2)/theta`` |
    | ``gamma`` | [1, 100] 1/s | decay of ``exp(-abs(gamma) t)``; the paper's 50 inside |
    | ``lambda1``..``lambda4`` | [0, 2 x Table 3] | i.e. [0, 60], [0, 60], [0, 40], [0, 10] |
    | ``surface_blend`` | [0, 1] | ``F(sigma) = (1 - sigma) F + sigma F_designed`` (all three) |
    | ``k``, ``eta`` (ISMC) | [0, 60] | |

    ``surface_blend`` schedules the state feedback of eq. (16) between the
    surface's ``F`` (Table 3's) and the LQR-designed one
    (:func:`baselines.design.designed_surface`); ``A_lin - B0 F(sigma)`` is
    Hurwitz over the whole range (``tests/test_lever.py``). ``env.default_action``
    is the action of the default gains.

    **Safe ranges.** On a plant the controller does not know, part of the default
    ranges is unsafe: with a payload twice Table 2's, theta above 3 drives the
    actuator into saturation and leaves a large lasting payload sway
    (``python -m tools.lever_table --safety``). ``ranges="safe"`` takes
    ``crane_gym.envs.features.SAFE_RANGES`` for the tunables it covers (theta in
    [2, 3]), whose corners keep ``SAFE_LIMITS`` there (``tests/test_lever.py``).

    ## Observation Space

    ``Box(-high, high, (11 + k + m,), float32)``, ``k`` tunables and ``m`` the plant
    and progress columns where observed:

    | Num | Observation                                          | high     | Unit |
    |-----|------------------------------------------------------|----------|------|
    | 0-7 | ``DPCraneEnv`` observation (see its table)            | as there |      |
    | 8   | sliding variable ``xi / 10`` (eq. 11)                 | 10       | -    |
    | 9   | super-twisting integral ``w / 50``                    | 10       | -    |
    | 10  | baseline force ``F_baseline / max_force``             | 1        | -    |
    | 11+j | current value of tunable ``j``, mapped back to [-1, 1] | 1      | -    |
    <PLANT_COLUMNS>

    The internals are evaluated at the current state with the current gains;
    values beyond ``high`` are clipped. ``info["controller"]`` has the unscaled
    internals and every gain of the controller.

    <PLANT_NOTE>

    ## Rewards

    <REWARDS>

    Default ``"paper"``: the gains trade the paper's criteria against each other
    (tracking, sway, force, chattering), which is what the paper tunes them for.

    ## Starting State

    As ``DPCraneEnv``. At reset the controller restarts and its gains return to
    their parameter defaults (clipped into the ranges): theta = 3, gamma = 50 for
    NSSTC.

    ## Episode End

    As ``DPCraneEnv``.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``baseline`` | ``"nsstc"`` | a name of ``baselines.CONTROLLERS``, or a controller |
    | ``tunables`` | ``("theta", "gamma")`` | names from the controller's ``TUNABLES`` |
    | ``ranges`` | ``None`` | ``{name: (low, high)}`` overriding the defaults, or ``"safe"`` |
    | ``reward`` | ``"paper"`` | see Rewards |
    | ``baseline_subtracted`` | ``False`` | reward minus the default gains' on the same draws |
    | ``observe_plant`` | ``False`` | append the plant columns |
    | ``observe_progress`` | ``False`` | append the elapsed time and the peak force so far |
    | ``prior`` | ``None`` | an open-loop schedule the action is a residual around (below) |
    | ``controller_kwargs`` | ``None`` | the controller's parameters (``blend_force_limit=``) |
    | every ``DPCraneEnv`` keyword | | the crane (``scenario=``, ``control_period=``, ...) |

    Bad input raises ``ValueError``: an unknown tunable, ``low >= high``, a theta
    range reaching below 2, a ``surface_blend`` range beyond [0, 1], negative
    gains, non-finite bounds, a ``prior`` outside the ranges.

    ``prior={"times": [...], "values": {name: [...]}, "scale": s}``
    (:class:`crane_gym.envs.features.SchedulePrior`): each named tunable follows its
    values at the knot times, piecewise linear, and the env applies
    ``clip(p(t) + s * a, -1, 1)`` in normalised units, so the zero action plays the
    schedule and the agent learns a residual around it (the shipped gain-schedule
    agent's, ``agents/hyperparams/sac.yml``); ``s`` is one number, or a mapping that
    gives each tunable its own.

    ``gym.make("DPCraneTuning-v0", tunables=("theta", "gamma", "surface_blend"),
    ranges={"gamma": (5, 80)}, reward="tracking")``; the entry point is
    ``baselines.envs.make_tuning_env``. ``DPCraneGainSchedule-v0`` is the same env
    with every NSSTC tunable (theta, gamma, lambda1..lambda4, surface_blend),
    ``ranges="safe"`` and ``reward="tracking"``: the extended tuner (its shipped agent
    trains with ``reward="positioning"`` and NSSTC's blend force limit,
    ``controller_kwargs={"blend_force_limit": True}``: the blend is held back wherever it
    would raise the commanded force above the larger of the episode's peak so far and
    the force without the blend;
    ``agents/hyperparams/sac.yml``). The controller
    computes on the measured state and tracks ``X^d(t)``, as in ``DPCraneResidualEnv``.

    ## Version History

    * v0: initial release. Added since, without changing the default observation:
      the ``surface_blend`` tunable, ``ranges="safe"``, ``reward=`` (default
      ``"paper"``; it was the crane's reward per step), ``baseline_subtracted=``,
      ``observe_plant=``, ``observe_progress=``, ``prior=`` (its ``scale`` since also per tunable).
    """

    def __init__(
        self,
        env: DPCraneEnv,
        controller: Controller,
        tunables=("theta", "gamma"),
        ranges=None,
        *,
        reward="paper",
        baseline_subtracted: bool = False,
        observe_plant: bool = False,
        observe_progress: bool = False,
        prior=None,
    ):
        tuning = TuningSpec.build(controller.TUNABLES, tunables, ranges)
        super().__init__(
            env,
            controller,
            extra_names=[f"{n}_fraction" for n in tuning.names],
            reward=reward,
            baseline_subtracted=baseline_subtracted,
            observe_plant=observe_plant,
            observe_progress=observe_progress,
        )
        self.tuning = tuning
        self.action_space = spaces.Box(-1.0, 1.0, (tuning.size,), dtype=np.float32)
        defaults = {n: getattr(self.controller.params, n) for n in tuning.names}
        self.default_gains = tuning.clip(defaults)
        self.prior = None if prior is None else SchedulePrior(tuning, self.default_gains, prior)
        self._start_twin()

    @property
    def default_action(self) -> np.ndarray:
        """The action that maps (up to rounding) onto :attr:`default_gains` (without a
        ``prior``; with one the zero action plays the prior)."""
        gains = {n: np.array([v]) for n, v in self.default_gains.items()}
        return self.tuning.normalized(gains)[0].astype(np.float32)

    def _on_reset(self) -> None:
        self.controller.set_tunables(**self.default_gains)

    def _extra_observation(self) -> np.ndarray:
        current = {n: getattr(self.controller, n) for n in self.tuning.names}
        return self.tuning.normalized(current)[0].astype(np.float32)

    def step(self, action):
        a = checked_actions(action, 1, self.tuning.size, single=True)
        if self.prior is not None:
            a = self.prior.actions(a, self.env.time)
        self.controller.set_tunables(**self.tuning.values(a))
        return self._run_step(unchanged_force)


#: The sections both docstrings share (``help()`` shows them in place).
_SHARED_SECTIONS = {
    "<PLANT_COLUMNS>": """\
| p   | ``observe_plant``: uncertainty ``phi / (Gamma B0) / max_force`` | 10 | - |
| p+1 | ``observe_plant``: mean applied force ``/ max_force``  | 1        | -    |
| p+2 | ``observe_plant``: mean cart acceleration ``/ 5 m/s^2`` | 10      | -    |
| q   | ``observe_progress``: elapsed time ``t / 10 s``       | 10       | -    |
| q+1 | ``observe_progress``: peak applied ``abs(F)`` so far ``/ max_force`` | 2 | - |

``p`` is the first column after the channel's (or the tunables'); ``q`` is ``p + 3``
with ``observe_plant``, else ``p``.
""",
    "<PLANT_NOTE>": """\
``observe_plant=True`` appends the three plant columns, from which the plant and the
disturbance can be inferred; they describe the last step (zero right after a reset):
the lumped uncertainty the integral surface saw, ``phi = (xi_end - xi_start) / T -
mean(v)`` (on the surface ``xi' = v + phi``; ``v`` is the reaching-law value, ``T``
the step's duration), as the equivalent cart force ``phi / (Gamma B0)`` over
``max_force`` (0 for a controller without a sliding surface); the mean applied cart
force; the mean cart acceleration of the measured state, ``delta x' / T``
(:func:`crane_gym.envs.features.plant_features`). ``observe_progress=True`` appends
the two progress columns after them (both zero right after a reset;
:func:`crane_gym.envs.features.progress_features`): the time in seconds rather than a
fraction of the horizon, since the motion and the controller's ``exp(-gamma t)`` run
on absolute time; and the peak force the ``"motion"`` and ``"positioning"`` rewards
charge as it grows,
without which one step may or may not cost a peak. The defaults ``False`` keep the
observations of a plain controller-loop env.
""",
    "<REWARDS>": """\
``reward=`` selects the reward (:mod:`crane_gym.envs.step_signals`); each is accrued
per second of simulated time, so returns compare across control periods:

* ``"tracking"``: the crane's reward (:class:`crane_gym.reward.QuadraticCost` of the
  true state at the end of the step, unless ``reward_fn=`` replaced it) times the
  control period.
* ``"paper"``: the paper's criteria (eqs. 48-49) as :data:`crane_gym.costs.PAPER`:
  at every substep ``-dt * sum_k w_k |s_k| / scale_k`` over the substep-start cart
  error to the target, hook and payload sways, applied force and the controller's
  ``xi``, plus ``-w / scale * |F_k - F_{k-1}|`` for the force variation; when a
  constraint ends the episode, ``-H * (w_t + w_u * unfinished)`` with ``H`` the
  ``episode_duration`` (an episode's cost, like the other terms, times the horizon).
  An episode that reaches its horizon returns ``-H * costs.episode_cost(PAPER, ...)``
  of its 1 kHz record (:func:`crane_gym.envs.step_signals.episode_return`).
* ``"motion"``: :data:`crane_gym.costs.MOTION`, accrued the same way: the cart error
  and payload sway per substep, and the peak force as it grows: a step that raises
  the episode's peak ``|F|`` from ``p`` to ``p'`` pays ``-H * w / scale * (p' - p)``.
  It prices what moving faster costs (sway, force peak).
* ``"positioning"``: :data:`crane_gym.costs.POSITIONING`, accrued the same way: the
  cart error and payload sway, and the payload sway and force peak above the
  baseline twin's on the same draw (``baseline_subtracted=True`` is required): with
  ``e`` the running excess ``max(0, x - x_b)`` of the episode's payload-sway integral
  or peak so far over the twin's after the same step, a step pays ``-w / scale``
  (``-H * w / scale`` for the peak) times the change of ``e``. A lower peak than the
  twin's earns nothing. The gain-schedule agent's reward.
* a :class:`crane_gym.costs.CostPreset` whose terms accrue (``mae_*`` and ``mse_*`` of
  position, hook, payload, force and xi, ``force_variation_rate``, ``peak_force``,
  the excess terms ``mae_payload_excess`` and ``peak_force_excess``, ``terminated``,
  ``unfinished``), the same way; e.g.
  ``PAPER.replace(weights={"mae_xi": 0.0})``.
* a mapping ``{"preset": name, "weights": {...}}``: that preset with those weights
  changed, the form a YAML file can carry (``{"preset": "positioning", "weights":
  {"mae_position": 1.0}}``).
* a callable ``reward(signals) -> float`` (``(N,)`` in the vector env), called once
  per step with the step's :class:`~crane_gym.envs.step_signals.StepSignals`: the
  substep times, true states, applied forces, ``xi`` and ``v``, which samples are
  valid, the force before the step, the target, whether a constraint ended the
  episode, its substeps so far, ``dt``, the horizon, the episode's peak force
  before and after the step and the running excess over the twin before and after
  it.

``baseline_subtracted=True`` subtracts the reward of the baseline alone (the
neutral action: zero residual, or the default gains) run in lockstep on the same
draws: a twin env whose generators are copies of this env's at every reset, seeded
or not. The neutral action then earns exactly 0. Once the twin's episode has ended
(a constraint), it contributes 0 until the next reset.
""",
}

for _cls in (DPCraneResidualEnv, DPCraneTuningEnv):
    if _cls.__doc__ is not None:  # None under python -OO
        for _key, _text in _SHARED_SECTIONS.items():
            _cls.__doc__ = _cls.__doc__.replace(f"    {_key}\n", textwrap.indent(_text, "    "))
