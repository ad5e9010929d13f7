"""Batched building blocks of the controller-in-the-loop envs.

Every function here works on ``(N, ...)`` arrays so the scalar envs in this package
(``N = 1``) and a native vector env share one implementation:

* :func:`internal_features` - the controller internals appended to the crane
  observation, scaled and clipped into fixed bounds;
* :func:`residual_force` - a residual action in ``[-1, 1]`` as a force [N];
* :class:`TuningSpec` - the affine map from a tuning action in ``[-1, 1]^k`` to
  gain values, its inverse for the observation, and the validation of both;
* :class:`ResidualChannel` - what a residual action acts on: the force, the
  reference the controller tracks, or its reaching law;
* :func:`plant_features` - the columns ``observe_plant=True`` appends, from which
  the plant and the disturbance can be inferred;
* :func:`progress_features` - the columns ``observe_progress=True`` appends: the
  episode's elapsed time and its peak force so far, which a reward on the horizon
  (the ``"motion"`` and ``"positioning"`` presets' peak) depends on.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..params import validate_positive

__all__ = [
    "ACCELERATION_SCALE",
    "DEFAULT_RANGES",
    "INTERNAL_BOUNDS",
    "INTERNAL_NAMES",
    "PLANT_BOUNDS",
    "PLANT_NAMES",
    "PROGRESS_BOUNDS",
    "PROGRESS_NAMES",
    "RESIDUAL_MODES",
    "SAFE_LIMITS",
    "SAFE_RANGES",
    "SchedulePrior",
    "TIME_SCALE",
    "W_SCALE",
    "XI_SCALE",
    "ResidualChannel",
    "TuningSpec",
    "internal_features",
    "loop_observation_high",
    "plant_features",
    "progress_features",
    "checked_flag",
    "residual_force",
    "unchanged_force",
]

#: Names of the appended observation columns (after the crane's 8).
INTERNAL_NAMES = ("sliding_variable", "twisting_integral", "baseline_force_fraction")
#: ``xi`` and ``w`` are divided by these scales. With Table 3's surface, ``|xi|``
#: stays below about 10 and ``|w|`` below about 60 on the paper's cases.
XI_SCALE = 10.0
W_SCALE = 50.0
#: Symmetric bounds of the appended columns (values beyond are clipped).
INTERNAL_BOUNDS = np.array([10.0, 10.0, 1.0], dtype=np.float32)

#: Default affine ranges of the tunable gains (Table 3 / documented defaults inside).
DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "theta": (2.0, 10.0),  # smoothness factor, >= 2 (ERRATA 6)
    "gamma": (1.0, 100.0),  # decay rate of exp(-|gamma| t) [1/s]; the paper's 50 inside
    "lambda1": (0.0, 60.0),  # [0, 2 x Table 3]
    "lambda2": (0.0, 60.0),
    "lambda3": (0.0, 40.0),
    "lambda4": (0.0, 10.0),
    "k": (0.0, 60.0),  # ISMC, [0, 2 x default]
    "eta": (0.0, 60.0),
    "kp": (0.0, 400.0),  # cart PD [N/m], [0, 2 x default]
    "kd": (0.0, 400.0),  # [N s/m]
    "surface_blend": (0.0, 1.0),  # F(sigma) between Table 3's F and the designed one
}
#: Lowest and highest value each tunable may take (theta >= 2, gains >= 0, sigma <= 1).
_MINIMUM = {"theta": 2.0}
_MAXIMUM = {"surface_blend": 1.0}

#: Narrower ranges for the gains whose default range is unsafe on a plant the
#: controller does not know: on a payload twice Table 2's (``m_p = 9`` kg, the
#: controller designed on Table 2), NSSTC with ``theta`` above 3 drives the actuator
#: into saturation and leaves a large, lasting payload sway, at every gamma of its
#: default range (measured at the corners of both ranges on the paper's two cases by
#: ``python -m tools.lever_table --safety``). Every corner of these ranges keeps
#: the :data:`SAFE_LIMITS` (``tests/test_lever.py``). ``ranges="safe"`` selects them.
SAFE_RANGES: dict[str, tuple[float, float]] = {
    "theta": (2.0, 3.0),
    "gamma": (1.0, 100.0),
}
#: What "safe" means above: the share of substeps at the actuator limit and the
#: peak payload sway [rad] over the episode.
SAFE_LIMITS = {"saturated_share": 0.01, "peak_payload": 0.2}


def internal_features(xi, w, baseline_force, force_scale) -> np.ndarray:
    """``(N, 3)``: ``xi / XI_SCALE``, ``w / W_SCALE``, ``F_baseline / force_scale``,
    clipped to ``INTERNAL_BOUNDS`` (float64; cast to float32 at the very end)."""
    out = np.stack(
        [
            np.asarray(xi, dtype=np.float64) / XI_SCALE,
            np.asarray(w, dtype=np.float64) / W_SCALE,
            np.asarray(baseline_force, dtype=np.float64) / force_scale,
        ],
        axis=-1,
    )
    bounds = INTERNAL_BOUNDS.astype(np.float64)
    out[np.isnan(out)] = 0.0  # np.nan_to_num(nan=0.0) then np.clip, minus their wrappers
    return np.minimum(np.maximum(out, -bounds), bounds)


def residual_force(actions, max_residual) -> np.ndarray:
    """``(N,)`` residual forces [N]: ``clip(a, -1, 1) * max_residual`` for ``(N, 1)`` actions."""
    a = np.asarray(actions, dtype=np.float64).reshape(-1)
    return np.clip(a, -1.0, 1.0) * max_residual


@dataclass(frozen=True)
class TuningSpec:
    """Which gains a tuning action sets, and the affine range of each.

    Action component ``a_j`` in ``[-1, 1]`` (clipped) maps to
    ``low_j + (a_j + 1) / 2 * (high_j - low_j)``.
    """

    names: tuple[str, ...]
    low: np.ndarray
    high: np.ndarray

    @classmethod
    def build(
        cls,
        allowed: Sequence[str],
        tunables: Sequence[str],
        ranges: Mapping[str, Sequence[float]] | None = None,
    ) -> TuningSpec:
        """Validate ``tunables`` against ``allowed`` (the controller's ``TUNABLES``) and
        merge ``ranges`` over :data:`DEFAULT_RANGES`; ``ValueError`` on bad input."""
        if not allowed:
            raise ValueError("this controller has no tunable gains (its TUNABLES is empty)")
        if isinstance(tunables, str):
            tunables = (tunables,)
        names = tuple(tunables)
        if not names:
            raise ValueError("tunables must name at least one gain")
        if len(set(names)) != len(names):
            raise ValueError(f"tunables must not repeat a name, got {names}")
        unknown = [n for n in names if n not in allowed]
        if unknown:
            raise ValueError(
                f"unknown tunable(s) {unknown}; this controller allows {list(allowed)}"
            )
        if isinstance(ranges, str):
            if ranges != "safe":
                raise ValueError(f'ranges must be a mapping or "safe", got {ranges!r}')
            ranges = {n: SAFE_RANGES[n] for n in names if n in SAFE_RANGES}
        ranges = dict(ranges or {})
        extra = set(ranges) - set(names)
        if extra:
            raise ValueError(f"ranges given for {sorted(extra)}, which are not in tunables {names}")
        low, high = [], []
        for n in names:
            lo, hi = cls._check_range(n, ranges.get(n, DEFAULT_RANGES[n]))
            low.append(lo)
            high.append(hi)
        return cls(names, np.array(low), np.array(high))

    @staticmethod
    def _check_range(name: str, rng) -> tuple[float, float]:
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"ranges[{name!r}] must be (low, high), got {rng!r}") from exc
        minimum = _MINIMUM.get(name, 0.0)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ValueError(f"ranges[{name!r}] must be finite, got {rng!r}")
        if not lo < hi:
            raise ValueError(f"ranges[{name!r}] must have low < high, got ({lo}, {hi})")
        if lo < minimum:
            raise ValueError(f"ranges[{name!r}] low must be >= {minimum}, got {lo}")
        maximum = _MAXIMUM.get(name, np.inf)
        if hi > maximum:
            raise ValueError(f"ranges[{name!r}] high must be <= {maximum}, got {hi}")
        return lo, hi

    @property
    def size(self) -> int:
        return len(self.names)

    def values(self, actions) -> dict[str, np.ndarray]:
        """``(N, k)`` actions -> ``{name: (N,) values}``."""
        a = np.clip(np.asarray(actions, dtype=np.float64).reshape(-1, self.size), -1.0, 1.0)
        v = self.low + 0.5 * (a + 1.0) * (self.high - self.low)
        return {n: v[:, j] for j, n in enumerate(self.names)}

    def normalized(self, values: Mapping[str, np.ndarray]) -> np.ndarray:
        """Inverse map, ``{name: (N,)}`` -> ``(N, k)`` in ``[-1, 1]`` (clipped)."""
        v = np.stack([np.asarray(values[n], dtype=np.float64) for n in self.names], axis=-1)
        return np.clip(2.0 * (v - self.low) / (self.high - self.low) - 1.0, -1.0, 1.0)

    def clip(self, values: Mapping[str, float]) -> dict[str, float]:
        """Clip default gain values into the ranges (used at reset)."""
        return {
            n: float(np.clip(values[n], self.low[j], self.high[j]))
            for j, n in enumerate(self.names)
        }


class SchedulePrior:
    """An open-loop schedule of the tunables that a tuning action is relative to
    (``prior=`` of the tuning envs): residual learning around a known schedule.

    ``prior = {"times": [t_0 = 0, t_1, ...], "values": {name: [v_0, v_1, ...]},
    "scale": s}``: each named tunable follows its values at the knot times [s],
    piecewise linear, held after the last knot; an unnamed one sits at its default.
    The env applies ``clip(p(t) + s * a, -1, 1)`` in normalised units, ``p(t)`` the
    schedule at the step's start and ``a`` the agent's action, so the zero action
    plays the schedule. Values must lie inside the tunable's range. ``s`` is one
    number for all tunables, or a mapping that gives each tunable its own (a wider
    reach on one of them than on the others).
    """

    def __init__(self, spec: TuningSpec, defaults: Mapping[str, float], prior: Mapping):
        if not isinstance(prior, Mapping) or not {"times", "values"} <= set(prior):
            raise ValueError(f"prior must be a mapping with 'times' and 'values', got {prior!r}")
        extra = set(prior) - {"times", "values", "scale"}
        if extra:
            raise ValueError(f"prior has unknown key(s) {sorted(extra)}")
        times = np.asarray(prior["times"], dtype=np.float64)
        if times.ndim != 1 or times.size < 1 or not np.isfinite(times).all():
            raise ValueError(f"prior times must be finite numbers, got {prior['times']!r}")
        if times[0] != 0.0 or (np.diff(times) <= 0).any():
            raise ValueError(f"prior times must start at 0 and increase, got {times.tolist()}")
        self.scale = self._scales(spec, prior.get("scale", 1.0))
        values = prior["values"]
        unknown = sorted(set(values) - set(spec.names)) if isinstance(values, Mapping) else None
        if unknown is None or unknown:
            raise ValueError(f"prior values must map tunables {spec.names} to lists: {values!r}")
        self.times = times
        columns = []
        for j, name in enumerate(spec.names):
            v = np.asarray(values.get(name, [defaults[name]] * times.size), dtype=np.float64)
            if v.shape != times.shape or not np.isfinite(v).all():
                raise ValueError(f"prior values of {name!r} must be {times.size} finite numbers")
            if (v < spec.low[j]).any() or (v > spec.high[j]).any():
                raise ValueError(
                    f"prior values of {name!r} must lie in its range "
                    f"[{spec.low[j]:g}, {spec.high[j]:g}], got {v.tolist()}"
                )
            columns.append(v)
        self._normalized = spec.normalized(dict(zip(spec.names, columns)))  # (knots, k)

    @staticmethod
    def _scales(spec: TuningSpec, scale) -> np.ndarray:
        """``(k,)`` residual scales: one number for all tunables, or one per tunable
        (a mapping that names each of them)."""
        if isinstance(scale, Mapping):
            if set(scale) != set(spec.names):
                raise ValueError(f"prior scale must name each of {spec.names}: {dict(scale)!r}")
            scale = [scale[name] for name in spec.names]
        try:
            values = np.broadcast_to(np.asarray(scale, dtype=np.float64), (spec.size,))
        except (TypeError, ValueError):
            raise ValueError(f"prior scale must be a number or a mapping, got {scale!r}") from None
        if not (np.isfinite(values).all() and (values > 0).all()):
            raise ValueError(f"prior scale must be finite and > 0, got {scale!r}")
        return values.copy()

    def actions(self, actions, time) -> np.ndarray:
        """``(N, k)`` env actions for agent ``actions`` at step start times ``time`` (N,)."""
        t = np.atleast_1d(np.asarray(time, dtype=np.float64))
        p = np.stack([np.interp(t, self.times, col) for col in self._normalized.T], axis=-1)
        a = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0).reshape(p.shape)
        return np.clip(p + self.scale * a, -1.0, 1.0)


# Residual channels -------------------------------------------------------------------
#: What a residual action acts on (``DPCraneResidualEnv(residual=...)``).
RESIDUAL_MODES = ("force", "reference", "switching")


#: Natural frequency [rad/s] of the critically damped approach of the reference
#: offset to its goal (``ResidualChannel``, ``residual="reference"``).
OFFSET_BANDWIDTH = 4.0


class ResidualChannel:
    """Where the residual action ``a`` in ``[-1, 1]`` (clipped, held over the step) of
    ``N`` instances goes:

    * ``"force"``: ``F_c = F_baseline + residual_scale * max_force * a``;
    * ``"reference"``: the controller tracks ``X^d + [o, o', 0, 0, 0, 0]`` with the
      offset's rate ``[o', o'', 0, 0, 0, 0]`` added to its feed-forward. The offset
      ``o`` follows the goal ``max_offset * a`` [m] as a critically damped
      second-order filter (:data:`OFFSET_BANDWIDTH`) whose speed and acceleration
      are limited to ``max_offset_rate`` [m/s] and ``max_offset_acceleration``
      [m/s^2], braking in time so that it never passes the goal (so ``|o| <=
      max_offset``). Its velocity is continuous on purpose: a jump ``delta o'`` of
      the reference's velocity would make the sliding variable jump by
      ``Gamma_2 delta o'`` (480 per m/s with Table 3's surface), which the
      switching law answers with a force spike;
    * ``"switching"``: ``r = residual_scale * max_force * |Gamma B0| * a`` is added to
      the reaching law, ``u_sw = (Gamma B)^-1 (v + r)`` (the sliding-mode
      controllers); at rest that is the force bound of ``"force"``.

    With ``a = 0`` every mode leaves the controller's force exactly as it is.
    """

    def __init__(
        self,
        mode: str,
        controller,
        num_envs: int,
        force_scale,
        dt: float,
        residual_scale: float = 0.2,
        max_offset: float = 0.5,
        max_offset_rate: float = 1.0,
        max_offset_acceleration: float = 2.0,
    ):
        if mode not in RESIDUAL_MODES:
            raise ValueError(f"residual must be one of {RESIDUAL_MODES}, got {mode!r}")
        for name, value in (
            ("residual_scale", residual_scale),
            ("max_offset", max_offset),
            ("max_offset_rate", max_offset_rate),
            ("max_offset_acceleration", max_offset_acceleration),
        ):
            validate_positive("DPCraneResidualEnv", name, value)
        if mode == "switching" and not hasattr(controller, "set_reaching_offset"):
            raise ValueError(
                f'residual="switching" adds to a reaching law, which {controller.NAME!r} has '
                "not; use a sliding-mode controller (ismc, mstc, nsstc) or another residual"
            )
        self.mode = mode
        self.controller = controller
        self.dt = float(dt)
        self.max_residual = float(residual_scale) * force_scale
        self.max_offset = float(max_offset)
        self.max_offset_rate = float(max_offset_rate)
        self.max_offset_acceleration = float(max_offset_acceleration)
        if mode == "switching":
            self.max_reaching = self.max_residual * abs(controller.gamma_b0)
        n = int(num_envs)
        self.residual = np.zeros(n)  # force residual [N] or reaching offset
        self.offset = np.zeros(n)  # reference offset o [m]
        self.offset_rate = np.zeros(n)  # o' [m/s]
        self.goal = np.zeros(n)  # the offset's goal [m]

    @property
    def shapes_reference(self) -> bool:
        return self.mode == "reference"

    @staticmethod
    def names_of(mode: str) -> tuple[str, ...]:
        """The observation columns a channel of ``mode`` adds (the offset is state)."""
        if mode == "reference":
            return ("reference_offset_fraction", "reference_offset_rate_fraction")
        return ()

    @property
    def extra_names(self) -> tuple[str, ...]:
        return self.names_of(self.mode)

    def reset(self, mask) -> None:
        for arr in (self.residual, self.offset, self.offset_rate, self.goal):
            arr[mask] = 0.0

    def apply(self, actions, stepping):
        """Hold ``(N, 1)`` actions of the ``stepping`` instances over the next step;
        returns ``force_fn(baseline) -> applied force``."""
        a = np.clip(np.asarray(actions, dtype=np.float64).reshape(-1), -1.0, 1.0)
        if self.mode == "reference":
            self.goal = np.where(stepping, a * self.max_offset, self.goal)
            return unchanged_force
        if self.mode == "switching":
            r = a * self.max_reaching
            self.residual = np.where(stepping, r, 0.0)
            self.controller.set_reaching_offset(r[stepping], mask=stepping)
            return unchanged_force
        residual = a * self.max_residual
        self.residual = np.where(stepping, residual, 0.0)
        return lambda baseline: baseline + residual

    def shaped(self, reference, rate, running):
        """The reference and feed-forward the controller gets this substep; advances
        the offset of the ``running`` instances by one substep."""
        if not self.shapes_reference:
            return reference, rate
        o, o_rate = self.offset, self.offset_rate
        error = self.goal - o
        if not (error.any() or o_rate.any() or o.any()):
            return reference, rate
        acceleration = self._acceleration(error, o_rate)
        shaped = np.array(reference, dtype=np.float64)
        shaped[:, 0] += o
        shaped[:, 1] += o_rate
        feed_forward = np.zeros_like(shaped) if rate is None else np.array(rate, dtype=np.float64)
        feed_forward[:, 0] += o_rate
        feed_forward[:, 1] += acceleration
        dt = self.dt  # constant acceleration over the substep
        self.offset = np.where(running, o + dt * o_rate + 0.5 * dt * dt * acceleration, o)
        self.offset_rate = np.where(running, o_rate + dt * acceleration, o_rate)
        return shaped, feed_forward

    def _acceleration(self, error, rate):
        """``o''``: towards the speed ``min(max rate, w/2 |e|, sqrt(a_max |e|))`` in the
        goal's direction (the last is the speed from which half the acceleration limit
        still stops at the goal), with gain ``2 w`` and clipped to the limit; in the
        linear zone that is ``o'' = w^2 e - 2 w o'``, critically damped."""
        w, a_max = OFFSET_BANDWIDTH, self.max_offset_acceleration
        distance = np.abs(error)
        speed = np.minimum(np.minimum(self.max_offset_rate, 0.5 * w * distance),
                           np.sqrt(a_max * distance))  # fmt: skip
        return np.clip(2.0 * w * (np.sign(error) * speed - rate), -a_max, a_max)

    def held(self, reference, rate):
        """The shaped reference and feed-forward now, the offset's acceleration taken as
        zero (what the observation evaluates the controller at)."""
        if not (self.shapes_reference and (self.offset.any() or self.offset_rate.any())):
            return reference, rate
        shaped = np.array(reference, dtype=np.float64)
        shaped[:, 0] += self.offset
        shaped[:, 1] += self.offset_rate
        feed_forward = np.zeros_like(shaped) if rate is None else np.array(rate, dtype=np.float64)
        feed_forward[:, 0] += self.offset_rate
        return shaped, feed_forward

    def observation(self) -> np.ndarray:
        """``(N, len(extra_names))`` columns."""
        if self.shapes_reference:
            return np.stack(
                [self.offset / self.max_offset, self.offset_rate / self.max_offset_rate], axis=1
            )
        return np.zeros((self.offset.size, 0))

    def info_rows(self) -> dict[str, np.ndarray]:
        if self.mode == "reference":
            return {
                "reference_offset": self.offset.copy(),
                "reference_offset_rate": self.offset_rate.copy(),
                "offset_goal": self.goal.copy(),
            }
        if self.mode == "switching":
            return {"reaching_offset": self.residual.copy()}
        return {"residual_force": self.residual.copy()}


def unchanged_force(baseline):
    """The ``force_fn`` of a channel that leaves the controller's force as it is."""
    return baseline


def checked_flag(name: str, value) -> bool:
    """``value`` if it is a bool, else ``ValueError`` naming ``name``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a bool, got {value!r}")
    return bool(value)


# Plant observation -------------------------------------------------------------------
#: The columns ``observe_plant=True`` appends.
PLANT_NAMES = ("uncertainty_force_fraction", "mean_force_fraction", "cart_acceleration")
#: The cart acceleration column is divided by this [m/s^2] (full Table 2 force
#: accelerates the whole crane by 250 N / 66.5 kg = 3.8 m/s^2).
ACCELERATION_SCALE = 5.0
#: Symmetric bounds of those columns (values beyond are clipped).
PLANT_BOUNDS = np.array([10.0, 1.0, 10.0], dtype=np.float32)


def plant_features(xi_end, summary, velocity_change, controller, force_scale) -> np.ndarray:
    """``(N, 3)`` plant columns of the last step, from ``xi`` now (``xi_end``), the step
    ``summary`` of :class:`~crane_gym.envs.step_signals.SubstepSignals` and the
    measured cart velocity change (zero where the step's duration is 0):

    * the lumped uncertainty the integral surface saw, ``phi = (xi_end - xi_start) /
      T - mean(v)`` (on the surface ``xi' = v + phi``), as an equivalent cart force
      ``phi / (Gamma B0)`` over ``force_scale`` (0 for a controller without a
      sliding surface, i.e. without ``gamma_b0``);
    * the mean applied cart force over ``force_scale``;
    * the mean cart acceleration ``delta x' / T`` over :data:`ACCELERATION_SCALE`.
    """
    duration = summary["duration"]
    stepped = duration > 0.0
    period = np.where(stepped, duration, 1.0)
    out = np.zeros((duration.size, 3))
    gamma_b0 = getattr(controller, "gamma_b0", None)
    if gamma_b0 is not None:
        phi = (np.asarray(xi_end) - summary["xi_start"]) / period - summary["mean_reaching"]
        out[:, 0] = phi / gamma_b0 / force_scale
    out[:, 1] = summary["mean_force"] / force_scale
    out[:, 2] = np.asarray(velocity_change) / period / ACCELERATION_SCALE
    out[~stepped] = 0.0
    out[np.isnan(out)] = 0.0
    bounds = PLANT_BOUNDS.astype(np.float64)
    return np.minimum(np.maximum(out, -bounds), bounds)


# Progress observation ----------------------------------------------------------------
#: The columns ``observe_progress=True`` appends.
PROGRESS_NAMES = ("elapsed_time", "peak_force_fraction")
#: The elapsed-time column is divided by this [s] (the default horizon). Seconds, not a
#: fraction of the horizon: the motion and the controller's ``exp(-gamma t)`` run on
#: absolute time, so a longer horizon does not stretch what the agent sees.
TIME_SCALE = 10.0
#: Symmetric bounds of those columns (values beyond are clipped): 100 s, and twice the
#: force limit (in voltage mode the back-EMF term lets the force pass the limit).
PROGRESS_BOUNDS = np.array([10.0, 2.0], dtype=np.float32)


def progress_features(time, peak_force, force_scale) -> np.ndarray:
    """``(N, 2)`` progress columns: the elapsed time over :data:`TIME_SCALE` and the
    episode's peak applied ``|F|`` so far over ``force_scale`` (both 0 at a start).
    With them a reward that charges the peak as it grows (``"motion"``) depends only
    on what the agent observes: without them one step may or may not raise the peak.
    (``"positioning"`` charges the peak over the baseline twin's, which the agent does
    not observe: a twin does not exist on a real crane.)"""
    out = np.stack([np.asarray(time) / TIME_SCALE, np.asarray(peak_force) / force_scale], 1)
    bounds = PROGRESS_BOUNDS.astype(np.float64)
    return np.minimum(np.maximum(out, -bounds), bounds)


def loop_observation_high(
    crane_high, extra_count: int, observe_plant: bool, observe_progress: bool
) -> np.ndarray:
    """The observation bounds of a controller-loop env: the crane's, the internals',
    ``extra_count`` columns in ``[-1, 1]``, then the plant and the progress columns
    where observed."""
    none = np.zeros(0, dtype=np.float32)
    parts = [
        crane_high,
        INTERNAL_BOUNDS,
        np.ones(extra_count, dtype=np.float32),
        PLANT_BOUNDS if observe_plant else none,
        PROGRESS_BOUNDS if observe_progress else none,
    ]
    return np.concatenate(parts).astype(np.float32)
