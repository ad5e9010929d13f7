"""Named episode costs: weights over normalised episode metrics (lower is better).

A :class:`CostPreset` is data: ``cost = sum_k weights[k] * metrics[k] / scales[k]``
over the terms ``k`` of its ``weights`` (a zero weight drops the term). The terms are
keys of :func:`cost_metrics`, i.e. :func:`crane_gym.metrics.episode_metrics` of the
episode plus ``duration`` [s], ``terminated`` (0 or 1), ``unfinished`` (the share of
the episode's horizon a constraint stop cut off) and
``force_variation_rate = force_total_variation / duration`` [N/s]. Compute the
metrics on the suite's 1 kHz record (:class:`crane_gym.recording.BatchRecord`): the
total variation of the force depends on the sampling rate.

Presets (:data:`PRESETS`):

* ``"tracking"``: the default env reward :class:`crane_gym.reward.QuadraticCost` as an
  episode mean: the MSE of the position error over ``position_scale**2``, of both
  sways over ``angle_scale**2`` and of the force over the default actuator limit
  squared, with the reward's weights (uncapped). On a full episode it is minus the
  mean reward per 1 ms sample.
* ``"paper"``: the criteria the paper evaluates (eqs. 48-49) as MAE, equally weighted
  (weights sum to 1): the cart position error, hook and payload sways, the control
  force, the sliding variable ``xi``, plus the force variation per second (the
  chattering measure ``TV(F) / T``). MAE rather than MSE: it is linear in the error, so
  no single large transient dominates the sum. Each term is divided by its mean under
  Table 3's NSSTC-ISM on the paper's two cases (``paper-zero``, ``paper-nonzero``),
  so Table 3 there costs about 1 and no term wins by its units. Those scales are
  written into this module by ``python -m tools.cost_scales --write`` (never typed by
  hand; a test checks they equal what the command computes). ``xi`` exists only for
  the sliding-mode controllers and scales with the surface ``Gamma``: for another
  controller, or when the surface is searched, drop it with
  ``PAPER.replace(weights={"mae_xi": 0.0})``.
* ``"motion"``: what a controller that moves the load faster is judged on: the cart
  position error and the payload sway as MAE, and the episode's peak force, equally
  weighted, each over its Table 3 NSSTC value on the paper cases (the same
  calibration as ``"paper"``). Faster motion alone raises the sway and the force
  peak, so the preset prices all three.
* ``"positioning"``: what the lever target asks for (:data:`POSITIONING_WEIGHTS`): a
  position error well below the baseline's, at a payload sway and a force peak no
  higher. The position and payload MAE are priced as in ``"motion"`` (position twice
  as heavily), and the payload sway and the peak force above the baseline's on the
  same draw (:data:`EXCESS_TERMS`) four times as heavily as the position error. A
  peak below the baseline's earns nothing: under ``"motion"`` a gentler initial kick
  on the random starts of the training mixture was worth as much as a faster
  approach. It is the gain-schedule agent's reward; the excess terms need the
  baseline's metrics (:func:`excess_metrics`), so in an env it needs
  ``baseline_subtracted=True``.

Excess terms (:data:`EXCESS_TERMS`) compare an episode with the baseline's on the same
draw: ``mae_payload_excess = max(0, I - I_b) / T`` with ``I = T * mae_payload`` the
integral of ``|payload sway|`` over the episode (``T`` its duration), and
``peak_force_excess = max(0, peak_force - peak_force_b)``.

Every preset adds ``terminated`` and ``unfinished`` (scale 1), half of the stop penalty
each: an episode that hits a constraint costs between half the penalty (a stop at
the very end) and all of it (at the start), so surviving longer is better even where
every episode stops; its metrics cover only the samples before the stop.

A user callable ``metrics -> float`` is accepted wherever a preset is
(:func:`resolve_cost`, :func:`episode_cost`). This module imports no env.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from .actuator import DEFAULT_MAX_FORCE
from .metrics import Trajectory, episode_metrics
from .reward import QuadraticCost

__all__ = [
    "DERIVED_TERMS",
    "EXCESS_OF",
    "EXCESS_TERMS",
    "PAPER",
    "PAPER_SCALES",
    "MOTION",
    "MOTION_TERMS",
    "POSITIONING",
    "POSITIONING_WEIGHTS",
    "PAPER_TERMS",
    "PRESETS",
    "SCALED_TERMS",
    "TRACKING",
    "CostLike",
    "CostPreset",
    "cost_metrics",
    "episode_cost",
    "excess_metrics",
    "needs_baseline",
    "resolve_cost",
]

#: Terms :func:`cost_metrics` adds to :func:`crane_gym.metrics.episode_metrics`.
DERIVED_TERMS = ("duration", "terminated", "unfinished", "force_variation_rate")
#: The measured terms of the ``"paper"`` preset (each normalised by :data:`PAPER_SCALES`).
PAPER_TERMS = (
    "mae_position",
    "mae_hook",
    "mae_payload",
    "mae_force",
    "mae_xi",
    "force_variation_rate",
)
#: The terms of the ``"motion"`` preset.
MOTION_TERMS = ("mae_position", "mae_payload", "peak_force")
#: Terms against the baseline's episode on the same draw (:func:`excess_metrics`), and
#: the metric each is the excess of.
EXCESS_TERMS = ("mae_payload_excess", "peak_force_excess")
EXCESS_OF = {"mae_payload_excess": "mae_payload", "peak_force_excess": "peak_force"}
#: Every term with a Table 3 scale in :data:`PAPER_SCALES`.
SCALED_TERMS = (*PAPER_TERMS, *(t for t in MOTION_TERMS if t not in PAPER_TERMS))

# BEGIN PAPER_SCALES (written by `python -m tools.cost_scales --write`; do not edit)
PAPER_SCALES = {
    "mae_position": 0.2574837519482711,
    "mae_hook": 0.01185766103189042,
    "mae_payload": 0.013967723585055103,
    "mae_force": 11.17011964952,
    "mae_xi": 2.0109864462178706,
    "force_variation_rate": 473.743807120973,
    "peak_force": 84.36767953869597,
}
PAPER_SCALES_SOURCE = "Table 3 NSSTC-ISM, paper-zero and paper-nonzero, 10 s at 1 kHz, seeds 0..3"
# END PAPER_SCALES


def _frozen(name: str, mapping, positive: bool) -> Mapping[str, float]:
    if not isinstance(mapping, Mapping):
        raise ValueError(f"CostPreset.{name} must be a mapping of term -> number, got {mapping!r}")
    out = {}
    for key, value in mapping.items():
        if not isinstance(key, str):
            raise ValueError(f"CostPreset.{name}: term names must be strings, got {key!r}")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(
                f"CostPreset.{name}[{key!r}] must be a number, got {value!r}"
            ) from None
        if not math.isfinite(v) or v < 0 or (positive and v == 0):
            kind = "> 0" if positive else ">= 0"
            raise ValueError(f"CostPreset.{name}[{key!r}] must be finite and {kind}, got {value!r}")
        out[key] = v
    return MappingProxyType(out)


@dataclass(frozen=True)
class CostPreset:
    """``cost(metrics) = sum_k weights[k] * metrics[k] / scales[k]`` (see the module doc).

    Every weighted term needs a scale; a term with weight 0 is neither computed nor
    required in ``metrics``.
    """

    name: str
    weights: Mapping[str, float]
    scales: Mapping[str, float]
    description: str = ""
    _active: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        weights = _frozen("weights", self.weights, positive=False)
        scales = _frozen("scales", self.scales, positive=True)
        missing = sorted(k for k, w in weights.items() if w > 0 and k not in scales)
        if missing:
            raise ValueError(f"CostPreset {self.name!r}: weighted terms {missing} have no scale")
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "scales", scales)
        active = tuple((k, w, scales[k]) for k, w in weights.items() if w > 0)
        object.__setattr__(self, "_active", active)

    def replace(self, **changes) -> CostPreset:
        """A copy with ``changes``; ``weights=`` and ``scales=`` mappings update the named
        terms and keep the others (``PAPER.replace(weights={"mae_xi": 0.0})``)."""
        allowed = {"name", "weights", "scales", "description"}
        unknown = sorted(set(changes) - allowed)
        if unknown:
            raise ValueError(
                f"CostPreset.replace: unknown field(s) {unknown}; allowed {sorted(allowed)}"
            )
        fields_ = {
            "name": self.name,
            "description": self.description,
            "weights": dict(self.weights),
            "scales": dict(self.scales),
        }
        for key in ("weights", "scales"):
            if key in changes:
                if not isinstance(changes[key], Mapping):
                    raise ValueError(f"CostPreset.replace: {key} must be a mapping")
                fields_[key].update(changes.pop(key))
        fields_.update(changes)
        return CostPreset(**fields_)

    @property
    def terms(self) -> tuple[str, ...]:
        """The terms with a positive weight (the keys ``metrics`` must hold)."""
        return tuple(k for k, _, _ in self._active)

    def contributions(self, metrics: Mapping[str, float]) -> dict[str, float]:
        """``weights[k] * metrics[k] / scales[k]`` for every weighted term."""
        missing = [k for k in self.terms if k not in metrics]
        if missing:
            raise ValueError(
                f"cost {self.name!r} needs the metric(s) {missing}; pass a Trajectory or the "
                "dict of crane_gym.costs.cost_metrics(trajectory), or set their weight to 0 "
                f"with .replace(weights={{{missing[0]!r}: 0.0}})"
            )
        return {k: w * float(metrics[k]) / s for k, w, s in self._active}

    def __call__(self, metrics: Mapping[str, float]) -> float:
        return float(sum(self.contributions(metrics).values()))

    def to_dict(self) -> dict[str, Any]:
        """Plain data (for a study's record or a YAML file)."""
        return {
            "name": self.name,
            "weights": dict(self.weights),
            "scales": {k: self.scales[k] for k in self.terms},
        }


#: The stop terms are a flag and a fraction: no normalisation.
_STOP_SCALES = {"terminated": 1.0, "unfinished": 1.0}


def _stop_weights(penalty: float) -> dict[str, float]:
    """Half of ``penalty`` for any stop, half in proportion to the time it cut off."""
    return {"terminated": penalty / 2, "unfinished": penalty / 2}


def _tracking() -> CostPreset:
    q = QuadraticCost()
    return CostPreset(
        "tracking",
        weights={
            "mse_position": q.position_weight,
            "mse_hook": q.hook_weight,
            "mse_payload": q.payload_weight,
            "mse_force": q.effort_weight,
            # A stop at the start costs the position term held at the reward's cap.
            **_stop_weights(q.cap * q.position_weight),
        },
        scales={
            "mse_position": q.position_scale**2,
            "mse_hook": q.angle_scale**2,
            "mse_payload": q.angle_scale**2,
            "mse_force": DEFAULT_MAX_FORCE**2,
            **_STOP_SCALES,
        },
        description="QuadraticCost (the default reward) as an episode mean of MSE terms",
    )


#: A stop at an episode's start costs this many Table-3 paper episodes more (``"paper"``).
PAPER_STOP_PENALTY = 10.0


def _table3_preset(
    name: str, terms: tuple[str, ...], description: str, weights=None
) -> CostPreset:
    """``terms`` equally weighted (or by ``weights``), each over its Table 3 scale (an
    excess term over its metric's), with the stop penalty."""
    weights = weights or {k: 1.0 / len(terms) for k in terms}
    excess_scales = {t: PAPER_SCALES[m] for t, m in EXCESS_OF.items()}
    return CostPreset(
        name,
        weights={**weights, **_stop_weights(PAPER_STOP_PENALTY)},
        scales={**PAPER_SCALES, **excess_scales, **_STOP_SCALES},
        description=description,
    )


def _paper() -> CostPreset:
    return _table3_preset(
        "paper",
        PAPER_TERMS,
        "eqs. 48-49 as MAE (position error, both sways, force, xi) plus TV(F)/T, "
        "each over its Table 3 NSSTC value on the paper cases, equally weighted",
    )


def _motion() -> CostPreset:
    return _table3_preset(
        "motion",
        MOTION_TERMS,
        "position error and payload sway as MAE, and the peak force, each over its "
        "Table 3 NSSTC value on the paper cases, equally weighted",
    )


#: The ``"positioning"`` weights: a share of position error is worth two of payload
#: sway; a share of payload sway or force peak above the baseline's costs four of
#: position error.
POSITIONING_WEIGHTS = {
    "mae_position": 0.5,
    "mae_payload": 0.25,
    "mae_payload_excess": 2.0,
    "peak_force_excess": 2.0,
}


def _positioning() -> CostPreset:
    return _table3_preset(
        "positioning",
        tuple(POSITIONING_WEIGHTS),
        "position MAE 1/2 and payload MAE 1/4, and the payload MAE and peak force above "
        "the baseline's on the same draw 2 each, each over its Table 3 NSSTC value on "
        "the paper cases",
        weights=POSITIONING_WEIGHTS,
    )


TRACKING = _tracking()
PAPER = _paper()
MOTION = _motion()
POSITIONING = _positioning()
#: The named presets.
PRESETS: dict[str, CostPreset] = {p.name: p for p in (TRACKING, PAPER, MOTION, POSITIONING)}

#: What :func:`resolve_cost` accepts: a preset name, a preset, or ``metrics -> float``.
CostLike = str | CostPreset | Callable[[Mapping[str, float]], float]


def resolve_cost(cost: CostLike) -> Callable[[Mapping[str, float]], float]:
    """The callable for ``cost`` (a name of :data:`PRESETS`, a preset or a callable)."""
    if isinstance(cost, str):
        if cost not in PRESETS:
            raise ValueError(f"unknown cost {cost!r}; presets: {sorted(PRESETS)}")
        return PRESETS[cost]
    if callable(cost):
        return cost
    raise ValueError(f"cost must be a preset name, a CostPreset or a callable, got {cost!r}")


def cost_metrics(traj: Trajectory, horizon: float | None = None) -> dict[str, float]:
    """:func:`~crane_gym.metrics.episode_metrics` plus :data:`DERIVED_TERMS`.

    ``duration`` is the time the record covers (each sample stands for one grid step);
    ``horizon`` is the episode's full length [s], for ``unfinished`` (without it a
    terminated episode counts as wholly unfinished).
    """
    out = episode_metrics(traj)
    n = traj.t.size
    step = float(traj.t[1] - traj.t[0]) if n > 1 else 0.0
    duration = n * step
    out["duration"] = duration
    terminated = bool(traj.terminated)
    out["terminated"] = float(terminated)
    if not terminated:
        out["unfinished"] = 0.0
    elif horizon is None:
        out["unfinished"] = 1.0
    else:
        if not (math.isfinite(horizon) and horizon > 0):
            raise ValueError(f"cost_metrics: horizon must be a positive time, got {horizon!r}")
        out["unfinished"] = min(max(1.0 - duration / horizon, 0.0), 1.0)
    tv = out["force_total_variation"]
    out["force_variation_rate"] = tv / duration if duration > 0 else 0.0
    return out


def needs_baseline(cost: CostLike) -> bool:
    """Whether ``cost`` weighs a term of :data:`EXCESS_TERMS` (it then needs the metrics
    of :func:`excess_metrics`)."""
    if isinstance(cost, str):
        cost = resolve_cost(cost)
    return isinstance(cost, CostPreset) and any(t in EXCESS_TERMS for t in cost.terms)


def excess_metrics(metrics: Mapping[str, float], baseline: Mapping[str, float]) -> dict:
    """:data:`EXCESS_TERMS` of an episode's :func:`cost_metrics` over the baseline's on
    the same draw (see the module doc)."""
    duration = float(metrics["duration"])
    own = duration * float(metrics["mae_payload"])
    base = float(baseline["duration"]) * float(baseline["mae_payload"])
    payload = max(0.0, own - base) / duration if duration > 0 else 0.0
    peak = max(0.0, float(metrics["peak_force"]) - float(baseline["peak_force"]))
    return {"mae_payload_excess": payload, "peak_force_excess": peak}


def episode_cost(
    cost: CostLike, episode: Trajectory | Mapping[str, float], horizon: float | None = None
) -> float:
    """The cost of one episode (lower is better): ``episode`` is a
    :class:`~crane_gym.metrics.Trajectory` (``horizon`` as in :func:`cost_metrics`) or a
    metrics dict of :func:`cost_metrics`."""
    fn = resolve_cost(cost)
    metrics = cost_metrics(episode, horizon) if isinstance(episode, Trajectory) else episode
    if not isinstance(metrics, Mapping):
        raise ValueError(f"episode must be a Trajectory or a metrics mapping, got {episode!r}")
    return float(fn(metrics))
