"""Named scenarios: paper cases and the realistic ones (mismatch, wind, noise, ...).

A :class:`Scenario` is plain data. The env turns it into components at
construction (``DPCraneEnv(scenario="wind")``) and applies its per-episode draws
at every reset; ``agents.benchmark`` selects scenarios by the same names.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from .disturbances import DrydenGustWind
from .params import CraneParams, validate_positive
from .params import finite_real as _real
from .reference import REFERENCE_KINDS

__all__ = [
    "Scenario",
    "ParameterRanges",
    "SCENARIOS",
    "SCENARIO_SEMANTICS",
    "get_scenario",
    "PAPER_NONZERO_STATE",
]

PAPER_ZERO_STATE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
PAPER_NONZERO_STATE = (1.5, 0.4, 0.1, 0.0, 0.1, 0.1)
#: ``Scenario.reference`` values (``"waypoints"`` needs ``Scenario.waypoints``).
SCENARIO_REFERENCES = REFERENCE_KINDS
#: How the envs apply a scenario: the "Scenarios" section of ``DPCraneEnv``'s docstring
#: (inserted there) and of ``docs/SCENARIOS.md``.
SCENARIO_SEMANTICS = """\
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
* **Reference** (``reference``): ``"step"`` to the target, ``"s-curve"``: a
  :class:`~crane_gym.reference.QuinticReference` from the initial cart position
  to the target over ``move_duration`` seconds, or ``"waypoints"``: such S-curves
  through the scenario's ``waypoints`` to the target, each leg followed by
  ``dwell`` seconds at rest (:class:`~crane_gym.reference.ReferenceBatch`
  computes all three, per instance). The observation's error rows,
  the reward and the in-loop controllers (with ``[x_d', x_d'']`` as feed-forward)
  use ``X^d(t)``; ``info["reference"]`` is ``X^d`` now.
* **Wind** (``wind``): a :class:`~crane_gym.disturbances.DrydenGustWind` on the
  payload. Its air speed ``w`` is sampled at each substep start and held over it
  (like the unmatched disturbance); the payload feels the drag
  ``k (w - v_p) |w - v_p|`` of the air speed relative to its own horizontal
  velocity ``v_p``, evaluated at every RK4 stage, so the wind also damps the
  swing. ``"relative": False`` in the dict gives the ablation ``k w |w|`` held
  over the substep (no damping). ``info["disturbance"]["wind"]`` is the drag [N]
  at the end of the step, with the last held air speed (the last held force for
  the ablation, or for a ``wind=`` object without the ``AIR_SPEED`` capability).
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
"""


@dataclass(frozen=True)
class ParameterRanges:
    """Multiplicative ranges ``{field: (low, high)}`` around the nominal plant.

    Each episode draws every listed factor uniformly from ``np_random``; the
    controllers keep the nominal model, so the mismatch is real. The default
    spans +-30 % on masses and +-50 % on rope lengths and friction (the paper's
    motivation: payload and chain length are unknown).
    """

    factors: dict = field(
        default_factory=lambda: {
            "m_h": (0.7, 1.3),
            "m_p": (0.7, 1.3),
            "L1": (0.5, 1.5),
            "L2": (0.5, 1.5),
            "alpha1": (0.5, 1.5),
            "alpha2": (0.5, 1.5),
            "alpha3": (0.5, 1.5),
        }
    )

    def __post_init__(self) -> None:
        if not isinstance(self.factors, Mapping):
            raise ValueError(
                f"ParameterRanges.factors must map field names to (low, high), got {self.factors!r}"
            )
        known = {f.name for f in fields(CraneParams)}
        checked = {}
        for name, bounds in self.factors.items():
            if name not in known:
                raise ValueError(
                    f"ParameterRanges: CraneParams has no field {name!r}; known: {sorted(known)}"
                )
            try:
                lo, hi = (float(b) for b in bounds)
            except (TypeError, ValueError) as exc:
                raise ValueError(
                    f"ParameterRanges[{name!r}] must be a (low, high) pair, got {bounds!r}"
                ) from exc
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
                raise ValueError(
                    f"ParameterRanges[{name!r}] must satisfy 0 < low <= high, got {bounds!r}"
                )
            checked[name] = (lo, hi)
        # A private float copy: later edits to the caller's dict cannot change the draws.
        object.__setattr__(self, "factors", checked)

    def sample(self, nominal: CraneParams, rng: np.random.Generator) -> CraneParams:
        """One plant drawn around ``nominal`` (fields in sorted order, for reproducibility)."""
        changes = {
            name: getattr(nominal, name) * rng.uniform(*self.factors[name])
            for name in sorted(self.factors)
        }
        return nominal.replace(**changes)


@dataclass(frozen=True)
class Scenario:
    """Everything a named scenario changes from the paper's perturbed default.

    ``initial_state``: a fixed 6-state, or ``None`` to draw uniformly within
    ``initial_spread`` around ``[initial_center, 0, 0, 0, 0, 0]``.
    ``reference``: ``"step"``, ``"s-curve"`` (a 5th-order rest-to-rest move over
    ``move_duration`` seconds from the initial position to the target) or
    ``"waypoints"`` (such moves through ``waypoints`` [m] to the target, each leg
    followed by ``dwell`` seconds at rest).
    ``parameter_ranges``: per-episode plant draws (mismatch) or ``None``.
    ``wind``: :class:`~crane_gym.disturbances.DrydenGustWind` kwargs or ``None``
    (``{"relative": False}`` is the absolute-speed ablation of the drag).
    ``sensor_noise``: per-channel std (6) or ``None``; ``sensor_delay``: substeps.
    ``rate_limit``: actuator slew limit [N/s or V/s] or ``None``.
    """

    name: str
    description: str
    initial_state: tuple | None = None
    initial_center: float = 0.0
    initial_spread: tuple = (0.05, 0.05, 0.02, 0.02, 0.02, 0.02)
    target: float = 1.0
    reference: str = "step"
    move_duration: float = 4.0
    waypoints: tuple = ()
    dwell: float = 0.0
    parameter_ranges: ParameterRanges | None = None
    wind: dict | None = None
    sensor_noise: tuple | None = None
    sensor_delay: int = 0
    rate_limit: float | None = None

    def __post_init__(self) -> None:
        owner = f"Scenario({self.name!r})"
        if not (isinstance(self.name, str) and self.name):
            raise ValueError(f"Scenario.name must be a non-empty string, got {self.name!r}")
        if self.initial_state is not None:
            self._set("initial_state", _six(owner, "initial_state", self.initial_state))
        _real(owner, "initial_center", self.initial_center)
        self._set("initial_spread", _six(owner, "initial_spread", self.initial_spread, True))
        _real(owner, "target", self.target)
        if self.reference not in SCENARIO_REFERENCES:
            raise ValueError(
                f"{owner}.reference must be one of {SCENARIO_REFERENCES}, got {self.reference!r}"
            )
        validate_positive(owner, "move_duration", self.move_duration)
        validate_positive(owner, "dwell", self.dwell, allow_zero=True)
        self._set("waypoints", tuple(_real(owner, "waypoints", w) for w in self.waypoints))
        if (self.reference == "waypoints") != bool(self.waypoints):
            raise ValueError(
                f"{owner}: waypoints are given exactly when reference is 'waypoints', got "
                f"reference={self.reference!r} and waypoints={self.waypoints!r}"
            )
        if self.parameter_ranges is not None and not isinstance(
            self.parameter_ranges, ParameterRanges
        ):
            raise ValueError(
                f"{owner}.parameter_ranges must be a ParameterRanges or None, "
                f"got {self.parameter_ranges!r}"
            )
        if self.wind is not None:
            self._check_wind(owner)
        if self.sensor_noise is not None:
            self._set("sensor_noise", _six(owner, "sensor_noise", self.sensor_noise, True))
        delay = self.sensor_delay
        if not isinstance(delay, (int, np.integer)) or isinstance(delay, bool) or delay < 0:
            raise ValueError(f"{owner}.sensor_delay must be an integer >= 0, got {delay!r}")
        if self.rate_limit is not None:
            validate_positive(owner, "rate_limit", self.rate_limit)

    def _set(self, name: str, value) -> None:
        object.__setattr__(self, name, value)  # normalising a frozen field

    def _check_wind(self, owner: str) -> None:
        if not isinstance(self.wind, Mapping):
            raise ValueError(
                f"{owner}.wind must be a dict of DrydenGustWind kwargs or None, got {self.wind!r}"
            )
        try:
            DrydenGustWind(**self.wind)
        except TypeError as exc:  # an unknown keyword
            raise ValueError(f"{owner}.wind: {exc}") from exc
        except ValueError as exc:
            raise ValueError(f"{owner}.wind: {exc}") from exc

    def draw_initial_state(self, rng: np.random.Generator) -> np.ndarray:
        if self.initial_state is not None:
            return np.array(self.initial_state, dtype=np.float64)
        half = np.asarray(self.initial_spread, dtype=np.float64)
        center = np.zeros(6)
        center[0] = self.initial_center
        return center + rng.uniform(-half, half)


def _six(owner: str, name: str, values, nonnegative: bool = False) -> tuple:
    """Six finite floats (``>= 0`` if ``nonnegative``), as a tuple."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{owner}.{name} must be 6 real numbers, got {values!r}") from exc
    if arr.shape != (6,) or not np.isfinite(arr).all():
        raise ValueError(f"{owner}.{name} must be 6 finite numbers, got {values!r}")
    if nonnegative and (arr < 0).any():
        raise ValueError(f"{owner}.{name} must be >= 0 in every component, got {values!r}")
    return tuple(arr.tolist())


_NOISE = (1e-3, 5e-3, 1e-3, 5e-3, 1e-3, 5e-3)

SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("default", "Small random state around rest, 1 m step (the env default)."),
        Scenario("paper-zero", "Paper Sect. 4 case 1: zero initial state, 1 m step.",
                 initial_state=PAPER_ZERO_STATE),
        Scenario("paper-nonzero", "Paper Sect. 4 case 2: X0 = [1.5 0.4 0.1 0 0.1 0.1], 1 m.",
                 initial_state=PAPER_NONZERO_STATE),
        Scenario("random-ic", "Random initial state: x in [0, 2] m, |x'| <= 0.3 m/s, "
                 "sways <= 0.1 rad, rates <= 0.1 rad/s; 1 m target.",
                 initial_center=1.0, initial_spread=(1.0, 0.3, 0.1, 0.1, 0.1, 0.1)),
        Scenario("mismatch", "Plant drawn per episode (masses +-30 %, ropes and friction "
                 "+-50 %); controllers keep Table 2.", parameter_ranges=ParameterRanges()),
        Scenario("wind", "Dryden gusts on the payload: 5 m/s mean, 20 % intensity.",
                 wind={}),
        Scenario("noisy", "Gaussian sensor noise (1 mm, 1 mrad class) and a 5 ms delay.",
                 sensor_noise=_NOISE, sensor_delay=5),
        Scenario("s-curve", "Track a 4 s rest-to-rest 5th-order S-curve to 1 m.",
                 reference="s-curve"),
        Scenario("stress", "Everything at once: random IC, mismatch, wind, noise, delay, "
                 "S-curve and a 2 kN/s actuator slew limit.",
                 initial_center=0.5, initial_spread=(0.5, 0.2, 0.05, 0.05, 0.05, 0.05),
                 reference="s-curve", parameter_ranges=ParameterRanges(), wind={},
                 sensor_noise=_NOISE, sensor_delay=5, rate_limit=2000.0),
    )
}


def get_scenario(name: str | Scenario | None) -> Scenario:
    """Look a scenario up by name (``None`` is ``"default"``)."""
    if isinstance(name, Scenario):
        return name
    if name is None:
        return SCENARIOS["default"]
    try:
        return SCENARIOS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown scenario {name!r}; known: {sorted(SCENARIOS)}") from None
