"""The perturbed double-pendulum overhead crane as a Gymnasium environment."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from .. import physics, straight_line
from ..actuator import Actuator
from ..constraints import ConstraintMonitor
from ..disturbances import (
    DrydenGustWind,
    NoMatchedDisturbance,
    NoUnmatchedDisturbance,
    PaperMatchedDisturbance,
    UniformUnmatchedDisturbance,
)
from ..params import TABLE2, CraneParams, strict_bool, validate_positive
from ..reference import QuinticReference, StepReference
from ..reward import QuadraticCost
from ..scenarios import PAPER_NONZERO_STATE, PAPER_ZERO_STATE, Scenario, get_scenario
from ..sensors import GaussianStateNoise, SensorChain, StateDelay

__all__ = [
    "OBSERVATION_NAMES",
    "PAPER_NONZERO_STATE",
    "PAPER_ZERO_STATE",
    "DPCraneEnv",
    "episode_streams",
    "first_episode_stream",
    "scenario_sensor",
    "scenario_wind",
]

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
# The paper's initial states (Sect. 4; both track a 1 m target) are
# ``PAPER_ZERO_STATE`` and ``PAPER_NONZERO_STATE``, defined in crane_gym.scenarios.

#: A state component beyond this magnitude counts as a numerical blow-up.
BLOW_UP = 1e9
#: Random initial states are uniform in ``[-half, half]`` per component (paper order).
INITIAL_STATE_HALF_WIDTH = np.array([0.05, 0.05, 0.02, 0.02, 0.02, 0.02])
InputFn = Callable[[np.ndarray, float], float]
#: Child generators spawned from an episode's generator at every reset, in this order.
EPISODE_STREAMS = ("plant", "wind", "sensor", "unmatched")


def episode_streams(rng: np.random.Generator) -> list[np.random.Generator]:
    """The per-episode child generators of :data:`EPISODE_STREAMS` (plant, wind,
    sensor, unmatched disturbance).

    ``Generator.spawn`` derives them from ``rng``'s seed sequence without drawing
    from ``rng``, so the initial state (drawn from ``rng`` itself) and the
    unmatched disturbance are the same whichever components a scenario switches
    on, and one component's draws never shift another's. A generator without a seed
    sequence falls back to seeding the children from ``rng``'s own draws.
    """
    try:
        return rng.spawn(len(EPISODE_STREAMS))
    except (TypeError, ValueError):
        seeds = rng.integers(0, 2**63, size=len(EPISODE_STREAMS))
        return [np.random.default_rng(int(s)) for s in seeds]


def first_episode_stream(seed: int, name: str) -> np.random.Generator:
    """The ``name`` stream (one of :data:`EPISODE_STREAMS`) of the first episode after
    ``reset(seed=seed)``: what that episode's component draws from."""
    rng, _ = seeding.np_random(int(seed))
    return episode_streams(rng)[EPISODE_STREAMS.index(name)]


def scenario_wind(scenario: Scenario, wind):
    """The wind object: ``wind`` if given (needs ``reset``/``sample``), else the
    scenario's :class:`~crane_gym.disturbances.DrydenGustWind`, else ``None`` (off)."""
    if wind is not None:
        if not all(callable(getattr(wind, m, None)) for m in ("reset", "sample")):
            raise ValueError(f"wind must have reset(rngs, indices) and sample(t), got {wind!r}")
        return wind
    return None if scenario.wind is None else DrydenGustWind(**scenario.wind)


def scenario_sensor(scenario: Scenario, sensor):
    """The sensor model: ``sensor`` if given (needs ``reset``/``measure``), else the
    scenario's delay then noise (:class:`~crane_gym.sensors.SensorChain`), else
    ``None`` (a perfect sensor)."""
    if sensor is not None:
        if not all(callable(getattr(sensor, m, None)) for m in ("reset", "measure")):
            raise ValueError(
                f"sensor must have reset(rngs, state, indices) and measure(state), got {sensor!r}"
            )
        return sensor
    parts = []
    if scenario.sensor_delay:
        parts.append(StateDelay(scenario.sensor_delay))
    if scenario.sensor_noise is not None:
        parts.append(GaussianStateNoise(scenario.sensor_noise))
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else SensorChain(*parts)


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


_CELL_CONSTANT_SAMPLES = (UniformUnmatchedDisturbance.sample, NoUnmatchedDisturbance.sample)


def _finite_state(components) -> bool:
    """Every component finite and below :data:`BLOW_UP` in magnitude."""
    if sum(map(abs, components)) < BLOW_UP:  # NaN/inf fail it; the exact test below
        return True
    return all(abs(s) < BLOW_UP for s in components)  # False for NaN too


def _rk4_or_none(c, state, u, dt, t, matched, unmatched, payload_force=None):
    """One float-path RK4 step, or ``None`` when a stage overflows: ``math.cos(inf)``
    raises where numpy would return NaN, and that is divergence, not a user error."""
    try:
        return straight_line.rk4_step(c, state, u, dt, t, matched, unmatched, payload_force)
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
    ``scenario="paper-zero"``/``"paper-nonzero"``).

    ## Scenarios

    ``scenario=`` (a name from :data:`crane_gym.scenarios.SCENARIOS` or a
    :class:`~crane_gym.scenarios.Scenario`; table in ``docs/SCENARIOS.md``) sets the
    start, the target, the reference and the realistic components below. The
    default, ``"default"``, is the paper's perturbed crane with a step reference.

    * **Per-episode draws**, in this order at every reset: the initial state from
      ``env.np_random`` (unless fixed by the scenario or the reset option); then
      four child generators spawned from ``env.np_random`` (``Generator.spawn``,
      which draws nothing from it): plant, wind, sensor and unmatched disturbance,
      each read only by its component. So a seed gives the
      same start, unmatched disturbance, plant and gusts under every scenario that
      has them, and under every policy (common random numbers).
    * **Mismatch** (``parameter_ranges``): the plant integrated this episode is
      drawn around ``params``; ``nominal_params`` (observation row 6, the
      controllers of the residual/tuning envs) stay fixed, so the mismatch is real.
      ``info["plant"]`` is the plant of the episode (a dict of floats), ``env.params``
      the same ``CraneParams``. ``force_scale`` stays that of ``params``.
    * **Reference** (``reference``): ``"step"`` to the target, or ``"s-curve"``: a
      :class:`~crane_gym.reference.QuinticReference` from the initial cart position
      to the target over ``move_duration`` seconds. The observation's error rows,
      the reward and the in-loop controllers (with ``[x_d', x_d'']`` as feed-forward)
      use ``X^d(t)``; ``info["reference"]`` is ``X^d`` now.
    * **Wind** (``wind``): a :class:`~crane_gym.disturbances.DrydenGustWind` force on
      the payload, sampled at each substep start and held over it (like the
      unmatched disturbance); ``info["disturbance"]["wind"]`` is the last one [N].
    * **Sensors** (``sensor_delay`` substeps, then ``sensor_noise``): the sensor
      reads the state after every substep; it starts at the true initial state (the
      reset observation and the controllers' ``e(0)`` are exact). The agent's
      observation and ``step_with``'s ``input_fn`` get the reading; reward,
      termination and ``info["state"]`` use the true state.
    * **Rate limit** (``rate_limit``, N/s or V/s): the applied input moves at most
      ``rate_limit * dt`` per substep towards the saturated command
      (:class:`~crane_gym.actuator.Actuator`); ``info["input"]`` is the applied one.

    The ``wind=``, ``sensor=`` and ``rate_limit=`` arguments (and the disturbance
    objects) replace the scenario's component when given.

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
    | ``target`` | scenario's (1.0) | default target position [m] |
    | ``reward_fn`` | ``QuadraticCost()`` | callable of (e_x, th_h, th_p, F/F_max) |
    | ``render_mode`` | ``None`` | ``"human"`` or ``"rgb_array"`` |
    | ``scenario`` | ``"default"`` | a scenario name or :class:`~crane_gym.scenarios.Scenario` |
    | ``wind`` | scenario's (none) | payload wind, an object with ``reset``/``sample`` |
    | ``sensor`` | scenario's (perfect) | sensor model with ``reset``/``measure`` |
    | ``rate_limit`` | scenario's (none) | actuator slew limit [N/s or V/s] |

    Bad arguments raise ``ValueError`` naming the field: an unknown scenario (the
    message lists the names), a scenario whose target, fixed initial state or
    random-start centre lies off this env's rail, a random sway spread reaching
    the sway limit.

    ## Version History

    * v0: initial release; scenarios added without changing the default episode.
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
        target: float | None = None,
        reward_fn=None,
        render_mode: str | None = None,
        scenario: str | Scenario = "default",
        wind=None,
        sensor=None,
        rate_limit: float | None = None,
    ):
        if not isinstance(params, CraneParams):
            raise ValueError(f"params must be a CraneParams, got {type(params).__name__}")
        self.scenario = get_scenario(scenario)
        self.base_params = params  # the centre of a scenario's plant draws
        self.params = params
        self.nominal_params = params if nominal_params is None else nominal_params
        if not isinstance(self.nominal_params, CraneParams):
            raise ValueError(
                f"nominal_params must be a CraneParams, got {type(self.nominal_params).__name__}"
            )
        self.perturbed = strict_bool("DPCraneEnv", "perturbed", perturbed)
        self.friction = (
            self.perturbed if friction is None else strict_bool("DPCraneEnv", "friction", friction)
        )
        self.matched_disturbance = self._default_matched(matched_disturbance)
        self.unmatched_disturbance = self._default_unmatched(unmatched_disturbance)
        self.wind = scenario_wind(self.scenario, wind)
        self.sensor = scenario_sensor(self.scenario, sensor)
        limit = max_force if action_mode == "force" else max_voltage
        if limit is not None:
            name = "max_force" if action_mode == "force" else "max_voltage"
            validate_positive("DPCraneEnv", name, limit)
        if rate_limit is None:
            rate_limit = self.scenario.rate_limit
        else:
            validate_positive("DPCraneEnv", "rate_limit", rate_limit)
        self.actuator = Actuator(action_mode, limit, rate_limit)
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
        self._default_target = self._check_target(
            self.scenario.target if target is None else target
        )
        self._check_scenario_start()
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
        self._measured = self._state
        self._plant_info = self._plant_dict(self.params)
        self._last_wind = 0.0
        self._substep = 0
        self._unmatched_cache = (None, ())  # (disturbance, grid cell) -> held floats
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

    def _check_scenario_start(self) -> None:
        """The scenario's initial states must lie inside the constraints of this env."""
        sc, monitor = self.scenario, self.constraints
        owner = f"scenario {sc.name!r}"
        if sc.initial_state is not None:
            if monitor.reasons(np.array(sc.initial_state))[0]:
                raise ValueError(
                    f"{owner}: initial_state {list(sc.initial_state)} violates the constraints "
                    f"(rail_limits={monitor.rail_limits}, |sway| < {monitor.sway_limit})"
                )
            return
        # A random start may straddle a rail edge (it then terminates at once, which
        # tests use); its centre must lie on the rail and its sways inside the limit.
        lo, hi = monitor.rail_limits
        spread = sc.initial_spread
        if not lo <= sc.initial_center <= hi:
            raise ValueError(
                f"{owner}: initial_center ({sc.initial_center}) must lie on the rail [{lo}, {hi}] m"
            )
        if max(spread[2], spread[4]) >= monitor.sway_limit:
            raise ValueError(
                f"{owner}: initial_spread of the sway angles must be < {monitor.sway_limit} rad, "
                f"got {spread[2]}, {spread[4]}"
            )

    @staticmethod
    def _plant_dict(params: CraneParams) -> dict[str, float]:
        return {name: float(value) for name, value in params.as_dict().items()}

    def make_reference(self, start: float, target: float):
        """The scenario's ``X^d(t)`` from cart position ``start`` to ``target``."""
        if self.scenario.reference == "s-curve":
            return QuinticReference(start, target, self.scenario.move_duration)
        return StepReference(target)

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
    def measured_state(self) -> np.ndarray:
        """What the sensor reads now (the true state under a perfect sensor; a copy)."""
        return self._measured.copy()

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
        target = self._check_target(options.get("target", self._default_target))
        # Draw order (documented in the class docstring): initial state from
        # np_random, child streams spawned from it, plant, then the streams' resets.
        self._state = self._initial_state(options.get("initial_state"))
        plant_rng, wind_rng, sensor_rng, unmatched_rng = episode_streams(self.np_random)
        self._draw_plant(plant_rng)
        self.reference = self.make_reference(float(self._state[0]), target)
        self._substep = 0
        self._last_force = self._last_input = self._last_friction = 0.0
        self.unmatched_disturbance.reset([unmatched_rng])
        self._unmatched_cache = (None, ())
        self._last_matched = float(self.matched_disturbance.force(0.0))
        self._last_unmatched = np.zeros(3)
        self._last_wind = 0.0
        if self.wind is not None:
            self.wind.reset([wind_rng])
        if self.sensor is not None:
            self.sensor.reset([sensor_rng], self._state[None])
        self._measured = self._state  # the sensor starts at the true initial state
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info()

    def _check_target(self, target) -> float:
        lo, hi = self.constraints.rail_limits
        t = float(target)
        if not (lo <= t <= hi):
            raise ValueError(f"target must lie on the rail [{lo}, {hi}] m, got {target!r}")
        return t

    def _draw_plant(self, rng: np.random.Generator) -> None:
        ranges = self.scenario.parameter_ranges
        if ranges is None:
            return
        self.params = ranges.sample(self.base_params, rng)
        self.coefs = physics.coefficients(
            self.params, friction=self.friction, voltage_input=self.actuator.voltage_input
        )
        self._plant_info = self._plant_dict(self.params)

    def _initial_state(self, initial_state) -> np.ndarray:
        if initial_state is None:
            return self.scenario.draw_initial_state(self.np_random)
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
        ``state`` is the *measured* state (the true one under a perfect sensor).
        Inputs are saturated at the actuator limit (and rate limited, if the
        actuator has a rate limit); a non-finite input raises ``ValueError`` before
        that substep is taken.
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
        wind, sensor, actuator = self.wind, self.sensor, self.actuator
        max_change = actuator.max_change(dt)
        diverged = False
        u, unmatched, wind_force = self._last_input, tuple(self._last_unmatched), self._last_wind
        measured = self._measured
        command = u
        if input_fn is None:  # step(): one held input, checked by _check_action
            command = actuator.saturate(held)
        for _ in range(self.n_substeps):
            t = self._substep * dt
            if input_fn is not None:
                seen = np.array(state) if sensor is None else measured.copy()
                command = float(input_fn(seen, t))
                if not math.isfinite(command):
                    self._state = np.array(state)  # keep state and time consistent
                    self._measured = self._state if sensor is None else measured
                    raise ValueError(f"input_fn returned a non-finite input {command} at t={t}")
                command = actuator.saturate(command)
            u = command if max_change is None else actuator.rate_limited(command, u, max_change)
            unmatched = self._unmatched_at(t)
            if wind is None:
                new = _rk4_or_none(c, state, u, dt, t, matched, unmatched)
            else:  # the gust force is held over the substep, like the unmatched draw
                wind_force = float(wind.sample(t)[0])
                new = _rk4_or_none(c, state, u, dt, t, matched, unmatched, wind_force)
            if new is None or not _finite_state(new):
                diverged = True  # keep the last finite state
                break
            state = new
            self._substep += 1
            if sensor is not None:
                measured = sensor.measure(np.array(state)[None])[0]
        self._state = np.array(state)
        self._measured = self._state if sensor is None else measured
        self._record_inputs(u, unmatched, wind_force)
        return diverged

    def _unmatched_at(self, t: float) -> tuple:
        """The held unmatched accelerations as floats: one ``sample`` per grid cell for
        the library's own disturbances (constant within a cell), else every substep."""
        disturbance = self.unmatched_disturbance
        own = type(disturbance).sample in _CELL_CONSTANT_SAMPLES
        key = (disturbance, disturbance.cell_of(t)) if own else None
        if key is None or key != self._unmatched_cache[0]:
            self._unmatched_cache = (key, tuple(disturbance.sample(t)[0].tolist()))
        return self._unmatched_cache[1]

    def _record_inputs(self, u, unmatched, wind_force=0.0) -> None:
        """Input-side signals at the end of the period, for ``info``."""
        v = self._state[1]
        self._last_input = u
        self._last_force = float(self.actuator.force_from_input(self.params, u, v))
        self._last_friction = float(physics.friction_force(math, self.coefs, v))
        self._last_matched = float(self.matched_disturbance.force(self.time))
        self._last_unmatched = np.array(unmatched, dtype=np.float64)
        self._last_wind = float(wind_force)

    def _observation(self) -> np.ndarray:
        ref = self.reference.state(self.time)[None]
        obs = build_observation(
            self._measured[None],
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
                "wind": self._last_wind,
            },
            "reference": self.reference.state(self.time),
            "measured_state": self._measured.copy(),
            "plant": dict(self._plant_info),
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
