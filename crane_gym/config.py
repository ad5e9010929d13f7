"""One validated env configuration: the env keywords turned into components, once.

:meth:`CraneConfig.from_kwargs` is the only place that reads the keywords of
``DPCrane-v0`` (``params``, ``scenario``, ``dt``, ...). The scalar env, the vector
env and the controller-loop envs are all built from a :class:`CraneConfig`, so they
accept and reject exactly the same arguments with the same messages.

The components it makes (disturbances, wind, sensor model, actuator, constraint
monitor, reward) are stateful per env: every env builds its own configuration.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import physics
from .actuator import Actuator
from .constraints import ConstraintMonitor
from .disturbances import (
    DrydenGustWind,
    NoMatchedDisturbance,
    NoUnmatchedDisturbance,
    PaperMatchedDisturbance,
    UniformUnmatchedDisturbance,
)
from .params import TABLE2, CraneParams, strict_bool, validate_positive
from .protocols import MatchedDisturbance, SensorModel, UnmatchedDisturbance, Wind
from .reward import QuadraticCost
from .scenarios import Scenario, get_scenario
from .sensors import GaussianStateNoise, SensorChain, StateDelay

__all__ = [
    "DEFAULT_DT",
    "MAX_STEPS_PER_EPISODE",
    "MAX_SUBSTEPS_PER_STEP",
    "MAX_OBSERVED_RATE",
    "MAX_OBSERVED_SPEED",
    "CraneConfig",
]

#: The default RK4 substep [s] (the paper's solver step).
DEFAULT_DT = 0.001
#: Largest number of RK4 substeps in one env step (``control_period / dt``): a step
#: is one call; beyond this it would run for minutes.
MAX_SUBSTEPS_PER_STEP = 100_000
#: Largest number of env steps in one episode (``episode_duration / control_period``).
MAX_STEPS_PER_EPISODE = 100_000_000
#: Speed bounds of the observation box; faster motion is clipped in the observation.
MAX_OBSERVED_SPEED = 20.0  # [m/s]
MAX_OBSERVED_RATE = 50.0  # [rad/s]

_OWNER = "DPCraneEnv"


def _check_params(name: str, value) -> CraneParams:
    if not isinstance(value, CraneParams):
        raise ValueError(f"{_OWNER}.{name} must be a CraneParams, got {type(value).__name__}")
    return value


def _check_part(name: str, part, protocol) -> None:
    if not isinstance(part, protocol):
        methods = [m for m in ("force", "reset", "sample", "measure") if hasattr(protocol, m)]
        raise ValueError(f"{_OWNER}.{name} must have {', '.join(methods)}(), got {part!r}")


def _timing(dt, control_period, episode_duration) -> tuple[float, int, int, float]:
    """``(dt, substeps per step, substeps per episode, duration)``, bounded."""
    validate_positive(_OWNER, "dt", dt)
    validate_positive(_OWNER, "control_period", control_period)
    validate_positive(_OWNER, "episode_duration", episode_duration)
    ratio = control_period / dt
    if not ratio <= MAX_SUBSTEPS_PER_STEP:
        raise ValueError(
            f"{_OWNER}.control_period ({control_period}) / dt ({dt}) = {ratio:.3g} substeps "
            f"per step; at most {MAX_SUBSTEPS_PER_STEP} are allowed"
        )
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ValueError(
            f"{_OWNER}.control_period ({control_period}) must be a positive integer "
            f"multiple of dt ({dt})"
        )
    control_period = dt * n
    if control_period > episode_duration * (1.0 + 1e-12):
        raise ValueError(
            f"{_OWNER}.control_period ({control_period}) must not exceed episode_duration "
            f"({episode_duration})"
        )
    steps = episode_duration / control_period
    if steps > MAX_STEPS_PER_EPISODE:
        raise ValueError(
            f"{_OWNER}.episode_duration ({episode_duration}) / control_period "
            f"({control_period}) = {steps:.3g} steps; at most {MAX_STEPS_PER_EPISODE} are allowed"
        )
    return float(dt), n, int(round(episode_duration / dt)), float(episode_duration)


def _scenario_wind(scenario: Scenario, wind):
    if wind is not None:
        _check_part("wind", wind, Wind)
        return wind
    return None if scenario.wind is None else DrydenGustWind(**scenario.wind)


def _scenario_sensor(scenario: Scenario, sensor):
    if sensor is not None:
        _check_part("sensor", sensor, SensorModel)
        return sensor
    parts = []
    if scenario.sensor_delay:
        parts.append(StateDelay(scenario.sensor_delay))
    if scenario.sensor_noise is not None:
        parts.append(GaussianStateNoise(scenario.sensor_noise))
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else SensorChain(*parts)


@dataclass(frozen=True)
class CraneConfig:
    """Everything an env of this package is made of (see :meth:`from_kwargs`)."""

    params: CraneParams  # the plant, and the centre of a scenario's plant draws
    nominal_params: CraneParams  # the model observers and controllers know
    perturbed: bool
    friction: bool
    matched_disturbance: Any
    unmatched_disturbance: Any
    wind: Any
    sensor: Any
    actuator: Actuator
    dt: float
    n_substeps: int
    max_substeps: int
    episode_duration: float
    constraints: ConstraintMonitor
    target: float  # the default target [m]
    scenario: Scenario
    reward_fn: Any

    @classmethod
    def from_kwargs(
        cls,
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
        dt: float = DEFAULT_DT,
        control_period: float = 0.01,
        episode_duration: float = 10.0,
        rail_limits=(-2.0, 4.0),
        target: float | None = None,
        reward_fn=None,
        scenario: str | Scenario = "default",
        wind=None,
        sensor=None,
        rate_limit: float | None = None,
    ) -> CraneConfig:
        """Validate the env keywords (documented in ``DPCraneEnv``) and build the parts."""
        params = _check_params("params", params)
        # The plant and the model the controllers know are separate names: changing the
        # plant alone makes a mismatch, as a robustness study means it.
        nominal = _check_params(
            "nominal_params", TABLE2 if nominal_params is None else nominal_params
        )
        scenario = get_scenario(scenario)
        perturbed = strict_bool(_OWNER, "perturbed", perturbed)
        friction = perturbed if friction is None else strict_bool(_OWNER, "friction", friction)
        matched = cls._part(
            "matched_disturbance", matched_disturbance, perturbed,
            PaperMatchedDisturbance, NoMatchedDisturbance, MatchedDisturbance,
        )  # fmt: skip
        unmatched = cls._part(
            "unmatched_disturbance", unmatched_disturbance, perturbed,
            UniformUnmatchedDisturbance, NoUnmatchedDisturbance, UnmatchedDisturbance,
        )  # fmt: skip
        actuator = cls._actuator(action_mode, max_force, max_voltage, rate_limit, scenario)
        dt, n_substeps, max_substeps, duration = _timing(dt, control_period, episode_duration)
        constraints = ConstraintMonitor(rail_limits)
        target = cls._check_target(constraints, scenario.target if target is None else target)
        config = cls(
            params=params,
            nominal_params=nominal,
            perturbed=perturbed,
            friction=friction,
            matched_disturbance=matched,
            unmatched_disturbance=unmatched,
            wind=_scenario_wind(scenario, wind),
            sensor=_scenario_sensor(scenario, sensor),
            actuator=actuator,
            dt=dt,
            n_substeps=n_substeps,
            max_substeps=max_substeps,
            episode_duration=duration,
            constraints=constraints,
            target=target,
            scenario=scenario,
            reward_fn=QuadraticCost() if reward_fn is None else reward_fn,
        )
        config._check_scenario_start()
        return config

    @classmethod
    def keywords(cls) -> tuple[str, ...]:
        """The env keywords :meth:`from_kwargs` takes (besides ``params``)."""
        return tuple(inspect.signature(cls.from_kwargs).parameters)[1:]

    @classmethod
    def check_keywords(cls, owner: str, kwargs) -> None:
        """``TypeError`` naming ``owner`` for a keyword that is not a crane keyword."""
        unknown = sorted(set(kwargs) - set(cls.keywords()))
        if unknown:
            raise TypeError(
                f"{owner} got unexpected keyword argument(s) {unknown}; "
                f"the crane keywords are {['params', *cls.keywords()]}"
            )

    @classmethod
    def from_named_kwargs(cls, owner: str, params, kwargs: dict) -> CraneConfig:
        """:meth:`from_kwargs`, with an unknown keyword named against ``owner``."""
        cls.check_keywords(owner, kwargs)
        return cls.from_kwargs(params, **kwargs)

    # Construction helpers -------------------------------------------------
    @staticmethod
    def _part(name: str, given, perturbed: bool, paper, none, protocol):
        """A user's part (checked against ``protocol``), or the paper's or none."""
        if given is None:
            return paper() if perturbed else none()
        _check_part(name, given, protocol)
        return given

    @staticmethod
    def _actuator(action_mode, max_force, max_voltage, rate_limit, scenario) -> Actuator:
        limit = max_force if action_mode == "force" else max_voltage
        if limit is not None:
            name = "max_force" if action_mode == "force" else "max_voltage"
            validate_positive(_OWNER, name, limit)
        if rate_limit is None:
            rate_limit = scenario.rate_limit
        else:
            validate_positive(_OWNER, "rate_limit", rate_limit)
        return Actuator(action_mode, limit, rate_limit)

    @staticmethod
    def _check_target(constraints: ConstraintMonitor, target) -> float:
        lo, hi = constraints.rail_limits
        try:
            t = float(target)
        except (TypeError, ValueError):
            raise ValueError(f"target must be a real number, got {target!r}") from None
        if not (lo <= t <= hi):
            raise ValueError(f"target must lie on the rail [{lo}, {hi}] m, got {target!r}")
        return t

    def check_target(self, target) -> float:
        """``target`` as a float; ``ValueError`` unless it lies on the rail."""
        return self._check_target(self.constraints, target)

    def _check_scenario_start(self) -> None:
        """The scenario's initial states must lie inside the constraints."""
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

    def check_initial_state(self, initial_state) -> np.ndarray:
        """A fixed initial state from a reset option, validated."""
        s = np.asarray(initial_state, dtype=np.float64)
        if s.shape != (6,) or not np.isfinite(s).all():
            raise ValueError(
                f"options['initial_state'] must be 6 finite floats, got {initial_state!r}"
            )
        if self.constraints.reasons(s)[0]:
            raise ValueError(f"options['initial_state'] violates the constraints: {s.tolist()}")
        return s.copy()

    def parts(self) -> dict[str, Any]:
        """The parts every env exposes as attributes (what wrappers, controllers and
        agents read), by attribute name."""
        return {
            "nominal_params": self.nominal_params,
            "perturbed": self.perturbed,
            "friction": self.friction,
            "matched_disturbance": self.matched_disturbance,
            "unmatched_disturbance": self.unmatched_disturbance,
            "wind": self.wind,
            "sensor": self.sensor,
            "actuator": self.actuator,
            "constraints": self.constraints,
            "reward_fn": self.reward_fn,
            "scenario": self.scenario,
            "dt": self.dt,
            "n_substeps": self.n_substeps,
            "control_period": self.control_period,
            "episode_duration": self.episode_duration,
            "max_substeps": self.max_substeps,
        }

    # Derived values ---------------------------------------------------------
    @property
    def control_period(self) -> float:
        return self.dt * self.n_substeps

    @property
    def max_episode_steps(self) -> int:
        """Env steps until the time limit truncates (the last step may be shorter)."""
        return -(-self.max_substeps // self.n_substeps)

    @property
    def randomised_plant(self) -> bool:
        return self.scenario.parameter_ranges is not None

    def force_scale_of(self, plant: CraneParams):
        """The force the actuator limit stands for [N] (the action's unit)."""
        if self.actuator.voltage_input:
            return self.actuator.limit * plant.voltage_gain
        return self.actuator.limit

    @property
    def force_scale(self) -> float:
        return self.force_scale_of(self.params)

    def coefficients(self, plant: CraneParams) -> physics.Coefficients:
        return physics.coefficients(
            plant, friction=self.friction, voltage_input=self.actuator.voltage_input
        )

    @property
    def render_fps(self) -> int:
        return int(round(1.0 / self.control_period))

    def observation_bounds(self) -> np.ndarray:
        """Symmetric float32 bounds of the crane observation (targets lie on the rail)."""
        lo, hi = self.constraints.rail_limits
        span = hi - lo
        half_pi = math.pi / 2
        L = self.nominal_params.L1 + self.nominal_params.L2
        return np.array(
            [
                span,
                MAX_OBSERVED_SPEED,
                half_pi,
                MAX_OBSERVED_RATE,
                half_pi,
                MAX_OBSERVED_RATE,
                span + L,
                1.0,
            ],
            dtype=np.float32,
        )
