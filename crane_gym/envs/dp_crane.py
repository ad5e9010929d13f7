"""The perturbed double-pendulum overhead crane as a Gymnasium environment.

:class:`DPCraneEnv` composes the parts of :mod:`crane_gym` (physics, actuator,
disturbances, sensors, reference, reward, constraints), built once by
:class:`~crane_gym.config.CraneConfig`. Its episode bookkeeping is
:class:`~crane_gym.episodes.EpisodeBook` at ``N = 1``, shared with the vector env;
only the integrator is its own: a float RK4 loop (:func:`crane_gym.straight_line.rk4_step`).
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import physics, straight_line
from ..config import DEFAULT_DT, CraneConfig
from ..episodes import (
    BLOW_UP,
    OBSERVATION_NAMES,
    EpisodeBook,
    HeldUnmatched,
    SubstepListeners,
    checked_actions,
    scalar_info,
)
from ..params import TABLE2, CraneParams
from ..protocols import Capability, has_capability
from ..scenarios import PAPER_NONZERO_STATE, PAPER_ZERO_STATE, SCENARIO_SEMANTICS

__all__ = [
    "DEFAULT_DT",
    "OBSERVATION_NAMES",
    "PAPER_NONZERO_STATE",
    "PAPER_ZERO_STATE",
    "DPCraneEnv",
]

#: ``input_fn(measured_state (6,), t) -> physical input``, called at every substep.
InputFn = Callable[[np.ndarray, float], float]
#: ``listener(state (6,), applied_input, t, unmatched (3,))``, called at every substep.
SubstepListener = Callable[[np.ndarray, float, float, np.ndarray], None]
_ONE = np.ones(1, dtype=bool)


def _finite_state(components) -> bool:
    """Every component finite and below :data:`BLOW_UP` in magnitude."""
    if sum(map(abs, components)) < BLOW_UP:  # NaN/inf fail it; the exact test below
        return True
    return all(abs(s) < BLOW_UP for s in components)  # False for NaN too


def _rk4_or_none(c, state, u, dt, t, matched, unmatched, *wind):
    """One float-path RK4 step, or ``None`` when a stage overflows: ``math.cos(inf)``
    raises where numpy would return NaN, and that is divergence, not a user error.
    ``wind`` is ``straight_line.rk4_step``'s wind arguments."""
    try:
        return straight_line.rk4_step(c, state, u, dt, t, matched, unmatched, *wind)
    except OverflowError:
        return None
    except ValueError as exc:
        if "math domain error" in str(exc):
            return None
        raise


class DPCraneEnv(SubstepListeners, gym.Env):
    r"""
    ## Description

    A cart on a horizontal rail carries a hook on a rope of length ``L1``; the
    payload hangs from the hook on a second rope of length ``L2``. This is the
    double-pendulum overhead crane of Shehu & Li, *A Novel Smooth Super-Twisting
    Control Method for Perturbed Nonlinear Double-Pendulum-Type Overhead Cranes*,
    Sect. 2: the Euler-Lagrange model of eq. (1) with the friction of eq. (7), the
    DC motor of eq. (9) and the matched and unmatched disturbances of Assumption 4.
    The goal is to move the cart to a target position while suppressing both sways.

    Integration is fixed-step RK4 with a ``dt = 1 ms`` substep (the paper's solver);
    the input is held over each substep and over each ``control_period``.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``, scaled by the actuator limit: the cart force
    ``F_c`` in ``[-max_force, max_force]`` N (``action_mode="force"``, default
    250 N) or the motor voltage ``V_DC`` in ``[-max_voltage, max_voltage]`` V
    (``action_mode="voltage"``, default 244.3 V, the same stall force). Actions
    outside ``[-1, 1]`` are clipped; NaN, infinite or wrongly shaped actions raise
    ``ValueError`` and leave the state untouched.

    ## Observation Space

    ``Box(-high, high, (8,), float32)``; values beyond ``high`` are clipped (the
    true state is always in ``info["state"]``). With rail span ``S``:

    | Num | Observation                                    | high            | Unit  |
    |-----|------------------------------------------------|-----------------|-------|
    | 0   | position error ``x - x_d``                     | ``S``           | m     |
    | 1   | cart velocity error ``x' - x'_d``              | 20              | m/s   |
    | 2   | hook sway ``th_h``                             | pi/2            | rad   |
    | 3   | hook sway rate ``th_h'``                       | 50              | rad/s |
    | 4   | payload sway ``th_p``                          | pi/2            | rad   |
    | 5   | payload sway rate ``th_p'``                    | 50              | rad/s |
    | 6   | payload horizontal position error              | ``S + L1 + L2`` | m     |
    | 7   | last applied cart force / force limit          | 1               | -     |

    Row 6 is ``x + L1 sin th_h + L2 sin th_p - x_d`` with the nominal lengths.
    ``x_d, x'_d`` are the reference ``X^d(t)`` at the current time (a constant
    target for the step reference). The observation is built from the *measured*
    state (``info["measured_state"]``: the true state unless a sensor model is on);
    the true 6-state is in ``info["state"]`` (float64).

    ## Rewards

    A normalised quadratic cost (:class:`crane_gym.reward.QuadraticCost`) of the
    *true* state against ``X^d(t)``, per step:
    ``-(1.0 (e_x/1 m)^2 + 0.25 (th_h/0.1)^2 + 0.25 (th_p/0.1)^2 + 0.05 (F_c/max_force)^2)``,
    each normalised term capped at 100. Pass ``reward_fn=`` to replace it.

    ## Starting State

    The scenario's (default: uniform in ``[-0.05, 0.05]`` for ``x`` and ``x'`` and
    ``[-0.02, 0.02]`` for the angles and rates; the target is 1 m).
    ``reset(options=...)`` accepts ``"initial_state"`` (6 floats, paper order) and
    ``"target"`` (float, m), which override the scenario's; the paper's cases are
    ``PAPER_ZERO_STATE`` and ``PAPER_NONZERO_STATE`` with target 1 (or
    ``scenario="paper-zero"``/``"paper-nonzero"``). The draw order is documented
    in :mod:`crane_gym.episodes`.

    ## Scenarios

    <SCENARIO_SEMANTICS>

    ## Episode End

    *Termination* (``info["termination_reason"]``): ``"sway_limit"`` when a sway
    angle leaves ``(-pi/2, pi/2)`` (paper Remark 1), ``"rail_limit"`` when the cart
    leaves ``rail_limits``, ``"non_finite_state"`` when the integration diverges
    (the last finite state is kept, so the observation stays finite).
    *Truncation*: after ``episode_duration`` seconds of simulated time (10 s).
    The horizon is set in seconds, by ``episode_duration``, and ``env.spec``
    reports it in steps (``max_episode_steps``, so Gymnasium's
    ``TimeAwareObservation`` works). ``gym.make(..., max_episode_steps=K)`` adds
    Gymnasium's ``TimeLimit`` on top, which can only end episodes earlier: for
    longer episodes raise ``episode_duration``.

    ## Substep listeners

    ``env.add_substep_listener(fn)`` calls ``fn(state, applied_input, t, unmatched)``
    at every physics substep, before it is integrated: the true 6-state at its start
    (a copy), the input applied over it (after saturation and rate limit: a force
    [N] or a voltage [V]; ``env.force_of_input`` turns it into the cart force), its
    start time [s] and the unmatched accelerations held over it.
    ``remove_substep_listener(fn)`` removes it. The benchmark records its 1 kHz
    trajectories this way (:mod:`crane_gym.recording`).

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``params`` | ``TABLE2`` | plant :class:`~crane_gym.params.CraneParams` |
    | ``nominal_params`` | ``TABLE2`` | model known to observers/controllers (see below) |
    | ``perturbed`` | ``True`` | paper Assumption 4 disturbances and friction |
    | ``friction`` | ``perturbed`` | eq. (7) friction on the cart |
    | ``matched_disturbance`` | paper's ``2 sin 3t + cos t + 2`` | object with ``force(t)`` |
    | ``unmatched_disturbance`` | uniform ``[-0.1, 0.1]``, held 10 ms | ``reset``/``sample`` |
    | ``action_mode`` | ``"force"`` | ``"force"`` or ``"voltage"`` (eq. 9) |
    | ``max_force`` / ``max_voltage`` | 250 N / 244.3 V | actuator saturation |
    | ``dt`` | ``0.001`` | RK4 substep [s] |
    | ``control_period`` | ``0.01`` | env step [s], a multiple of ``dt`` |
    | ``episode_duration`` | ``10.0`` | time limit [s] (truncation) |
    | ``rail_limits`` | ``(-2, 4)`` | allowed cart positions [m] |
    | ``target`` | scenario's (1.0) | default target position [m] |
    | ``reward_fn`` | ``QuadraticCost()`` | callable of (e_x, th_h, th_p, F/F_max) arrays |
    | ``render_mode`` | ``None`` | ``"human"`` or ``"rgb_array"`` |
    | ``scenario`` | ``"default"`` | a scenario name or :class:`~crane_gym.scenarios.Scenario` |
    | ``wind`` | scenario's (none) | payload wind, an object with ``reset``/``sample`` |
    | ``sensor`` | scenario's (perfect) | sensor model with ``reset``/``measure`` |
    | ``rate_limit`` | scenario's (none) | actuator slew limit [N/s or V/s] |

    ``params`` is the plant; ``nominal_params`` is the model the controllers of the
    controller-loop envs are designed on (and observation row 6 uses). They are
    separate on purpose: ``params=TABLE2.replace(m_p=9)`` alone is a heavier payload
    the controllers do *not* know about (a mismatch); pass ``nominal_params=`` too
    for a controller that knows it.

    Bad arguments raise ``ValueError`` naming the field: an unknown scenario (the
    message lists the names), a scenario whose target, fixed initial state or
    random-start centre lies off this env's rail, a random sway spread reaching
    the sway limit, a flag that is not a bool, more than
    :data:`~crane_gym.config.MAX_SUBSTEPS_PER_STEP` substeps per step, a control
    period longer than the episode. An unknown keyword raises ``TypeError`` that
    lists the allowed ones. The components a user may replace (disturbances,
    wind, sensor, reward) follow the protocols of :mod:`crane_gym.protocols`.

    ## Version History

    * v0: initial release; scenarios added without changing the default episode.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(self, params: CraneParams = TABLE2, *, render_mode: str | None = None, **kwargs):
        config = CraneConfig.from_named_kwargs("DPCraneEnv", params, kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.config = config
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": config.render_fps}
        self._expose(config)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        bound = config.observation_bounds()
        self.observation_space = spaces.Box(-bound, bound, dtype=np.float32)
        self.book = EpisodeBook(config, 1, [config.params])
        self._unmatched = HeldUnmatched(
            config.unmatched_disturbance, config.dt, config.max_substeps + config.n_substeps
        )
        self._renderer = None
        self._spec = None

    def _expose(self, config: CraneConfig) -> None:
        """The configuration's parts as attributes (what wrappers and controllers read)."""
        vars(self).update(config.parts())
        self.base_params = self.params = config.params
        self.force_scale = config.force_scale
        self.coefs = config.coefficients(config.params)

    # The horizon in steps, for wrappers that read env.spec (TimeAwareObservation).
    @property
    def spec(self):
        return self._spec

    @spec.setter
    def spec(self, value) -> None:
        if value is not None and value.max_episode_steps is None:
            value = dataclasses.replace(value, max_episode_steps=self.config.max_episode_steps)
        self._spec = value

    # Public read-only views -----------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The true 6-state ``[x, x', th_h, th_h', th_p, th_p']`` (a copy)."""
        return self.book.state[0].copy()

    @property
    def measured_state(self) -> np.ndarray:
        """What the sensor reads now (the true state under a perfect sensor; a copy)."""
        return self.book.measured[0].copy()

    @property
    def time(self) -> float:
        return float(self.book.substep[0]) * self.dt

    @property
    def target(self) -> float:
        return float(self.book.reference.target[0])

    def reference_state(self, t: float | None = None) -> np.ndarray:
        """``X^d`` at time ``t`` (default: now), shape ``(6,)``."""
        return self.book.reference_state(self.time if t is None else t)[0]

    def force_of_input(self, u, v):
        """The cart force [N] that input ``u`` gives at cart speed ``v`` on this episode's plant."""
        return self.actuator.force_from_input(self.params, u, v)

    # Gymnasium API --------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        book = self.book
        targets, initial = book.check_reset_options(dict(options or {}), vector=False)
        wind_rngs, sensor_rngs, unmatched_rngs = book.start(
            _ONE, [self.np_random], targets, initial
        )
        if self.config.randomised_plant:
            self.params = book.plants[0]
            self.coefs = self.config.coefficients(self.params)
        self.unmatched_disturbance.reset(unmatched_rngs)
        self._unmatched.forget()
        if self.wind is not None:
            self.wind.reset(wind_rngs)
        if self.sensor is not None:
            self.sensor.reset(sensor_rngs, book.state)
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info()

    def step(self, action):
        a = checked_actions(action, 1, 1, single=True)[0]
        u = float(self.actuator.input_from_action(a)[0])
        return self._advance(None, u)

    def step_with(self, input_fn: InputFn):
        """Advance one control period, asking ``input_fn(state, t)`` for the physical
        input (force [N] or voltage [V]) at every substep. Used by envs that run a
        controller at the substep rate; ``step`` holds one input over the period.
        ``state`` is the *measured* state (the true one under a perfect sensor).
        Inputs are saturated at the actuator limit (and rate limited, if the
        actuator has a rate limit); a non-finite input raises ``ValueError`` before
        that substep is taken.
        """
        return self._advance(input_fn, None)

    def _advance(self, input_fn: InputFn | None, held: float | None):
        """One control period driven by ``input_fn``, or by the ``held`` input when it is None."""
        diverged = self._integrate(input_fn, held)
        reasons, terminated, truncated = self.book.outcome(_ONE, np.array([diverged]))
        obs = self._observation()
        reward = float(self.book.rewards()[0])
        info = self._info()
        if terminated[0]:
            info["termination_reason"] = reasons[0]
        if self.render_mode == "human":
            self.render()
        return obs, reward, bool(terminated[0]), bool(truncated[0]), info

    def _integrate(self, input_fn: InputFn | None, held: float | None = None) -> bool:
        """Run ``n_substeps`` RK4 substeps; ``True`` if the state diverged."""
        book = self.book
        state = tuple(book.state[0].tolist())
        c, dt = self.coefs, self.dt
        matched = self.matched_disturbance.force
        wind, sensor, actuator = self.wind, self.sensor, self.actuator
        listeners = self.substep_listeners
        max_change = actuator.max_change(dt)
        diverged = False
        substep = int(book.substep[0])
        u = float(book.last_input[0])
        unmatched, wind_force = tuple(book.last_unmatched[0].tolist()), float(book.last_wind[0])
        air_speed = None  # the held air speed, for a wind declaring Capability.AIR_SPEED
        relative = wind is not None and has_capability(wind, Capability.AIR_SPEED)
        measured = book.measured[0].copy()
        command = u
        if input_fn is None:  # step(): one held input, already checked
            command = actuator.saturate(held)
        for _ in range(self.n_substeps):
            t = substep * dt
            if input_fn is not None:
                seen = np.array(state) if sensor is None else measured.copy()
                command = float(input_fn(seen, t))
                if not math.isfinite(command):
                    self._store(state, measured, substep)  # keep state and time consistent
                    raise ValueError(f"input_fn returned a non-finite input {command} at t={t}")
                command = actuator.saturate(command)
            u = command if max_change is None else actuator.rate_limited(command, u, max_change)
            unmatched = self._unmatched.at_time(t)
            for listener in listeners:
                listener(np.array(state), u, t, np.array(unmatched))
            if wind is None:
                new = _rk4_or_none(c, state, u, dt, t, matched, unmatched)
            elif relative:  # the air speed is held; the drag follows the payload's speed
                air_speed = float(wind.speed(t)[0])
                wind_args = (None, air_speed, wind.drag_gain)
                new = _rk4_or_none(c, state, u, dt, t, matched, unmatched, *wind_args)
            else:  # the gust force is held over the substep, like the unmatched draw
                wind_force = float(wind.sample(t)[0])
                new = _rk4_or_none(c, state, u, dt, t, matched, unmatched, wind_force)
            if new is None or not _finite_state(new):
                diverged = True  # keep the last finite state
                break
            state = new
            substep += 1
            if sensor is not None:
                measured = sensor.measure(np.array(state)[None])[0]
        self._store(state, measured, substep)
        if air_speed is not None:  # the drag at the end-of-period state
            wind_force = physics.relative_drag(math, c, state, air_speed, wind.drag_gain)
        self._record_inputs(u, unmatched, wind_force)
        return diverged

    def _store(self, state, measured, substep: int) -> None:
        book = self.book
        book.state[0] = state
        book.measured[0] = state if self.sensor is None else measured
        book.substep[0] = substep
        book.version += 1

    def _record_inputs(self, u, unmatched, wind_force=0.0) -> None:
        """Input-side signals at the end of the period, for ``info``."""
        book = self.book
        v = float(book.state[0, 1])
        book.last_input[0] = u
        book.last_force[0] = self.actuator.force_from_input(self.params, u, v)
        book.last_friction[0] = physics.friction_force(math, self.coefs, v)
        book.last_matched[0] = self.matched_disturbance.force(self.time)
        book.last_unmatched[0] = unmatched
        book.last_wind[0] = wind_force

    def _observation(self) -> np.ndarray:
        return self.book.observations()[0]

    def _info(self) -> dict[str, Any]:
        return scalar_info(self.book.info_rows())

    # Rendering ------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to make()")
            return None
        if self._renderer is None:
            from ..rendering import CraneRenderer  # lazy: pygame is an optional extra

            self._renderer = CraneRenderer(
                self.render_mode, self.metadata["render_fps"], self.constraints.rail_limits
            )
        return self._renderer.draw(self.book.state[0], self.target, self.nominal_params, self.time)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


# The scenario semantics are written once, in crane_gym.scenarios; help() shows them here.
if DPCraneEnv.__doc__ is not None:  # None under python -OO
    DPCraneEnv.__doc__ = DPCraneEnv.__doc__.replace(
        "    <SCENARIO_SEMANTICS>\n", textwrap.indent(SCENARIO_SEMANTICS, "    ")
    )
