"""The perturbed double-pendulum overhead crane as a Gymnasium environment."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import physics, straight_line
from ..actuator import Actuator
from ..constraints import ConstraintMonitor
from ..disturbances import (
    NoMatchedDisturbance,
    NoUnmatchedDisturbance,
    PaperMatchedDisturbance,
    UniformUnmatchedDisturbance,
)
from ..params import TABLE2, CraneParams, validate_positive
from ..reference import StepReference
from ..reward import QuadraticCost

__all__ = ["OBSERVATION_NAMES", "PAPER_NONZERO_STATE", "PAPER_ZERO_STATE", "DPCraneEnv"]

#: Observation layout (see the class docstring's table).
OBSERVATION_NAMES = (
    "position_error",
    "velocity_error",
    "hook_angle",
    "hook_rate",
    "payload_angle",
    "payload_rate",
    "payload_position_error",
    "last_force_fraction",
)
#: The paper's initial states (Sect. 4); both track a 1 m target.
PAPER_ZERO_STATE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
PAPER_NONZERO_STATE = (1.5, 0.4, 0.1, 0.0, 0.1, 0.1)

#: A state component beyond this magnitude counts as a numerical blow-up.
BLOW_UP = 1e9
#: Random initial states are uniform in ``[-half, half]`` per component (paper order).
INITIAL_STATE_HALF_WIDTH = np.array([0.05, 0.05, 0.02, 0.02, 0.02, 0.02])
InputFn = Callable[[np.ndarray, float], float]


def build_observation(state, reference_state, last_force, params: CraneParams, force_scale):
    """Observation rows for ``(N, 6)`` states; shared by the scalar and vector envs."""
    e = state - reference_state
    payload_x = state[:, 0] + params.L1 * np.sin(state[:, 2]) + params.L2 * np.sin(state[:, 4])
    obs = np.empty((state.shape[0], len(OBSERVATION_NAMES)), dtype=np.float64)
    obs[:, 0:2] = e[:, 0:2]
    obs[:, 2:6] = state[:, 2:6]
    obs[:, 6] = payload_x - reference_state[:, 0]
    obs[:, 7] = last_force / force_scale
    return obs


#: Speed bounds of the observation box; faster motion is clipped in the observation.
MAX_OBSERVED_SPEED = 20.0  # [m/s]
MAX_OBSERVED_RATE = 50.0  # [rad/s]


def observation_bounds(rail_limits, params: CraneParams) -> np.ndarray:
    """Symmetric float32 bounds of the observation box (targets lie on the rail)."""
    span = rail_limits[1] - rail_limits[0]
    half_pi = math.pi / 2
    return np.array(
        [
            span,
            MAX_OBSERVED_SPEED,
            half_pi,
            MAX_OBSERVED_RATE,
            half_pi,
            MAX_OBSERVED_RATE,
            span + params.L1 + params.L2,
            1.0,
        ],
        dtype=np.float32,
    )


def _rk4_or_none(c, state, u, dt, t, matched, unmatched):
    """One float-path RK4 step, or ``None`` when a stage overflows: ``math.cos(inf)``
    raises where numpy would return NaN, and that is divergence, not a user error."""
    try:
        return straight_line.rk4_step(c, state, u, dt, t, matched, unmatched)
    except OverflowError:
        return None
    except ValueError as exc:
        if "math domain error" in str(exc):
            return None
        raise


class DPCraneEnv(gym.Env):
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
    The true 6-state is in ``info["state"]`` (float64).

    ## Rewards

    A normalised quadratic cost (:class:`crane_gym.reward.QuadraticCost`), per step:
    ``-(1.0 (e_x/1 m)^2 + 0.25 (th_h/0.1)^2 + 0.25 (th_p/0.1)^2 + 0.05 (F_c/max_force)^2)``,
    each normalised term capped at 100. Pass ``reward_fn=`` to replace it.

    ## Starting State

    Uniform in ``[-0.05, 0.05]`` for ``x`` and ``x'`` and ``[-0.02, 0.02]`` for the
    angles and rates; the target is 1 m. ``reset(options=...)`` accepts
    ``"initial_state"`` (6 floats, paper order) and ``"target"`` (float, m); the
    paper's cases are ``PAPER_ZERO_STATE`` and ``PAPER_NONZERO_STATE`` with target 1.

    ## Episode End

    *Termination* (``info["termination_reason"]``): ``"sway_limit"`` when a sway
    angle leaves ``(-pi/2, pi/2)`` (paper Remark 1), ``"rail_limit"`` when the cart
    leaves ``rail_limits``, ``"non_finite_state"`` when the integration diverges
    (the last finite state is kept, so the observation stays finite).
    *Truncation*: after ``episode_duration`` seconds of simulated time (10 s).

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``params`` | ``TABLE2`` | plant :class:`~crane_gym.params.CraneParams` |
    | ``nominal_params`` | ``params`` | model known to observers/controllers |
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
    | ``target`` | ``1.0`` | default target position [m] |
    | ``reward_fn`` | ``QuadraticCost()`` | callable of (e_x, th_h, th_p, F/F_max) |
    | ``render_mode`` | ``None`` | ``"human"`` or ``"rgb_array"`` |

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(
        self,
        params: CraneParams = TABLE2,
        *,
        nominal_params: CraneParams | None = None,
        perturbed: bool = True,
        friction: bool | None = None,
        matched_disturbance=None,
        unmatched_disturbance=None,
        action_mode: str = "force",
        max_force: float | None = None,
        max_voltage: float | None = None,
        dt: float = 0.001,
        control_period: float = 0.01,
        episode_duration: float = 10.0,
        rail_limits=(-2.0, 4.0),
        target: float = 1.0,
        reward_fn=None,
        render_mode: str | None = None,
    ):
        if not isinstance(params, CraneParams):
            raise ValueError(f"params must be a CraneParams, got {type(params).__name__}")
        self.params = params
        self.nominal_params = params if nominal_params is None else nominal_params
        self.perturbed = bool(perturbed)
        self.friction = self.perturbed if friction is None else bool(friction)
        self.matched_disturbance = self._default_matched(matched_disturbance)
        self.unmatched_disturbance = self._default_unmatched(unmatched_disturbance)
        limit = max_force if action_mode == "force" else max_voltage
        if limit is not None:
            name = "max_force" if action_mode == "force" else "max_voltage"
            validate_positive("DPCraneEnv", name, limit)
        self.actuator = Actuator(action_mode, limit)
        self.force_scale = (
            self.actuator.limit
            if action_mode == "force"
            else (self.actuator.limit * params.voltage_gain)
        )
        self.dt, self.n_substeps = self._validate_timing(dt, control_period)
        self.control_period = self.dt * self.n_substeps
        validate_positive("DPCraneEnv", "episode_duration", episode_duration)
        self.episode_duration = float(episode_duration)
        self.max_substeps = int(round(self.episode_duration / self.dt))
        self.constraints = ConstraintMonitor(rail_limits)
        self._default_target = self._check_target(target)
        self.reference = StepReference(self._default_target)
        self.reward_fn = QuadraticCost() if reward_fn is None else reward_fn
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": int(round(1.0 / self.control_period))}
        self.coefs = physics.coefficients(
            params, friction=self.friction, voltage_input=self.actuator.voltage_input
        )

        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        bound = observation_bounds(self.constraints.rail_limits, self.nominal_params)
        self.observation_space = spaces.Box(-bound, bound, dtype=np.float32)
        self._renderer = None
        self._state = np.zeros(6)
        self._substep = 0
        self._last_force = 0.0
        self._last_input = 0.0
        self._last_friction = 0.0
        self._last_matched = 0.0
        self._last_unmatched = np.zeros(3)

    # Construction helpers -------------------------------------------------
    def _default_matched(self, disturbance):
        if disturbance is not None:
            return disturbance
        return PaperMatchedDisturbance() if self.perturbed else NoMatchedDisturbance()

    def _default_unmatched(self, disturbance):
        if disturbance is not None:
            return disturbance
        return UniformUnmatchedDisturbance() if self.perturbed else NoUnmatchedDisturbance()

    @staticmethod
    def _validate_timing(dt, control_period):
        validate_positive("DPCraneEnv", "dt", dt)
        validate_positive("DPCraneEnv", "control_period", control_period)
        ratio = control_period / dt
        n = int(round(ratio))
        if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
            raise ValueError(
                f"DPCraneEnv.control_period ({control_period}) must be a positive integer "
                f"multiple of dt ({dt})"
            )
        return float(dt), n

    # Public read-only views -----------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The true 6-state ``[x, x', th_h, th_h', th_p, th_p']`` (a copy)."""
        return self._state.copy()

    @property
    def time(self) -> float:
        return self._substep * self.dt

    @property
    def target(self) -> float:
        return self.reference.target

    # Gymnasium API --------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"initial_state", "target"}
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {sorted(unknown)}; allowed: 'initial_state', 'target'"
            )
        self.reference = StepReference(
            self._check_target(options.get("target", self._default_target))
        )
        self._state = self._initial_state(options.get("initial_state"))
        self._substep = 0
        self._last_force = self._last_input = self._last_friction = 0.0
        self.unmatched_disturbance.reset([self.np_random])
        self._last_matched = float(self.matched_disturbance.force(0.0))
        self._last_unmatched = np.zeros(3)
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info()

    def _check_target(self, target) -> float:
        lo, hi = self.constraints.rail_limits
        t = float(target)
        if not (lo <= t <= hi):
            raise ValueError(f"target must lie on the rail [{lo}, {hi}] m, got {target!r}")
        return t

    def _initial_state(self, initial_state) -> np.ndarray:
        if initial_state is None:
            half = INITIAL_STATE_HALF_WIDTH
            return self.np_random.uniform(-half, half)
        s = np.asarray(initial_state, dtype=np.float64)
        if s.shape != (6,) or not np.isfinite(s).all():
            raise ValueError(
                f"options['initial_state'] must be 6 finite floats, got {initial_state!r}"
            )
        if self.constraints.reasons(s)[0]:
            raise ValueError(f"options['initial_state'] violates the constraints: {s.tolist()}")
        return s.copy()

    def step(self, action):
        u = float(self.actuator.input_from_action(self._check_action(action))[0])
        return self._advance(None, u)

    def _check_action(self, action) -> np.ndarray:
        a = np.asarray(action)
        real = np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)
        if not real:  # complex would silently lose its imaginary part in astype
            raise ValueError(f"action must be real and numeric, got dtype {a.dtype}")
        if a.size != 1 or a.ndim > 1:
            raise ValueError(f"action must have shape (1,), got shape {a.shape}")
        a = a.astype(np.float64).reshape(1)
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a.tolist()}")
        return a

    def step_with(self, input_fn: InputFn):
        """Advance one control period, asking ``input_fn(state, t)`` for the physical
        input (force [N] or voltage [V]) at every substep. Used by wrappers that run
        a controller at the substep rate; ``step`` holds one input over the period.
        Inputs are saturated at the actuator limit; a non-finite input raises
        ``ValueError`` before that substep is taken.
        """
        return self._advance(input_fn, None)

    def _advance(self, input_fn: InputFn | None, held: float | None):
        """One control period driven by ``input_fn``, or by the ``held`` input when it is None."""
        diverged = self._integrate(input_fn, held)
        reasons = self.constraints.reasons(self._state, np.array([diverged]))
        reason = reasons[0]
        terminated = bool(reason)
        truncated = (not terminated) and self._substep >= self.max_substeps
        obs = self._observation()
        reward = float(self._reward())
        info = self._info()
        if terminated:
            info["termination_reason"] = reason
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def _integrate(self, input_fn: InputFn | None, held: float | None = None) -> bool:
        """Run ``n_substeps`` RK4 substeps in place; ``True`` if the state diverged."""
        state = tuple(float(s) for s in self._state)
        c, dt = self.coefs, self.dt
        matched = self.matched_disturbance.force
        diverged = False
        u, unmatched = self._last_input, tuple(self._last_unmatched)
        if input_fn is None:  # step(): one held input, checked by _check_action
            u = self.actuator.saturate(held)
        for _ in range(self.n_substeps):
            t = self._substep * dt
            if input_fn is not None:
                u = float(input_fn(np.array(state), t))
                if not math.isfinite(u):
                    self._state = np.array(state)  # keep state and time consistent
                    raise ValueError(f"input_fn returned a non-finite input {u} at t={t}")
                u = self.actuator.saturate(u)
            unmatched = tuple(self.unmatched_disturbance.sample(t)[0].tolist())
            new = _rk4_or_none(c, state, u, dt, t, matched, unmatched)
            if new is None or not all(abs(s) < BLOW_UP for s in new):  # False for NaN too
                diverged = True  # keep the last finite state
                break
            state = new
            self._substep += 1
        self._state = np.array(state)
        self._record_inputs(u, unmatched)
        return diverged

    def _record_inputs(self, u, unmatched) -> None:
        """Input-side signals at the end of the period, for ``info``."""
        v = self._state[1]
        self._last_input = u
        self._last_force = float(self.actuator.force_from_input(self.params, u, v))
        self._last_friction = float(physics.friction_force(math, self.coefs, v))
        self._last_matched = float(self.matched_disturbance.force(self.time))
        self._last_unmatched = np.array(unmatched, dtype=np.float64)

    def _observation(self) -> np.ndarray:
        ref = self.reference.state(self.time)[None]
        obs = build_observation(
            self._state[None],
            ref,
            np.array([self._last_force]),
            self.nominal_params,
            self.force_scale,
        )[0]
        high = self.observation_space.high
        return np.clip(obs.astype(np.float32), -high, high)

    def _reward(self) -> float:
        e = self._state - self.reference.state(self.time)
        return self.reward_fn(
            e[0], self._state[2], self._state[4], self._last_force / self.force_scale
        )

    def _info(self) -> dict[str, Any]:
        return {
            "state": self._state.copy(),
            "time": self.time,
            "target": self.reference.target,
            "force": self._last_force,
            "input": self._last_input,
            "friction": self._last_friction,
            "disturbance": {
                "matched": self._last_matched,
                "unmatched": self._last_unmatched.copy(),
            },
        }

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
        return self._renderer.draw(
            self._state, self.reference.target, self.nominal_params, self.time
        )

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
