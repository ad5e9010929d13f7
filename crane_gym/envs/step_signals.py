"""What the controller-loop envs reward: the ``reward=`` argument and its substep signals.

``reward=`` of :class:`~crane_gym.envs.DPCraneResidualEnv`,
:class:`~crane_gym.envs.DPCraneTuningEnv` and their native vector versions takes

* ``"tracking"``: the crane's reward (:class:`crane_gym.reward.QuadraticCost` of the
  state at the end of the step, unless ``reward_fn=`` replaced it) times the
  control period, i.e. accrued per second of simulated time, so returns compare
  across control periods;
* ``"paper"``: :data:`crane_gym.costs.PAPER` accrued per second (:class:`PresetReward`);
* ``"motion"``: :data:`crane_gym.costs.MOTION` (position error, payload sway, peak
  force) accrued the same way;
* ``"positioning"``: :data:`crane_gym.costs.POSITIONING` (position error and payload
  sway, and the payload sway and force peak above the baseline twin's on the same
  draw) accrued the same way; it needs ``baseline_subtracted=True``;
* a :class:`~crane_gym.costs.CostPreset` whose terms can be accrued substep by
  substep (:data:`ACCRUED_TERMS`), e.g. ``PAPER.replace(weights={"mae_xi": 0.0})``
  for a controller without a sliding variable, or :data:`crane_gym.costs.TRACKING`
  (its MSE terms at 1 kHz, with its stop penalty);
* a mapping ``{"preset": name, "weights": {term: weight, ...}}``: the named preset
  with those weights changed (:meth:`crane_gym.costs.CostPreset.replace`), the form a
  YAML file or ``--env-kwargs`` can carry, e.g. ``{"preset": "positioning",
  "weights": {"mae_position": 1.0}}``;
* a callable ``reward(signals: StepSignals) -> (N,)`` (a float for the scalar env's
  ``N = 1``), called once per env step with that step's substep signals.

The signals are recorded by :class:`SubstepSignals`, a substep listener of the
crane, exactly as :mod:`crane_gym.recording` records an episode: the true state at
each substep's start, the cart force applied over it and the controller's ``xi``
right after it computed that substep's input. So an episode's return under a preset
equals ``-(T * measured + H * (stop + peak))``, with ``measured`` the preset's measured
terms, ``stop`` its stop terms and ``peak`` its peak-force term on the 1 kHz record of
the episode (``T`` its duration, ``H`` the horizon ``episode_duration``,
:func:`episode_return`); for an episode that runs to its horizon that is
``-H * costs.episode_cost(preset, record)``.
The peak is charged as it grows: a step that raises the episode's peak ``|F|`` from
``p`` to ``p'`` pays ``H * w / scale * (p' - p)``, so the charges of an episode add up
to its peak and a step pays for the peak it makes. An excess term
(:data:`crane_gym.costs.EXCESS_TERMS`) is charged the same way, as the running excess
over the baseline twin grows or shrinks: ``e = max(0, x - x_b)`` of the episode's
payload-sway integral or peak so far, ``x_b`` the twin's after the same step, so the
charges add up to the episode's excess.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import NamedTuple

import numpy as np

from .. import costs

__all__ = [
    "ACCRUED_TERMS",
    "MAPPING_PRESETS",
    "REWARD_NAMES",
    "PresetReward",
    "StepSignals",
    "SubstepSignals",
    "episode_return",
    "resolve_reward",
]

#: The named rewards (``"tracking"`` is the crane's own; the others are cost presets).
REWARD_NAMES = ("tracking", "paper", "motion", "positioning")
#: Measured terms accrued substep by substep: the signal and its power (``mae_*``: 1,
#: ``mse_*``: 2). ``force_variation_rate`` accrues ``|F_k - F_{k-1}|``; ``peak_force`` the
#: rise of the episode's peak ``|F|`` in each step; the stop terms ``terminated`` and
#: ``unfinished`` are charged when the episode terminates.
_SIGNALS = {"position": "position_error", "hook": "hook", "payload": "payload"}
ACCRUED_TERMS = (
    *(
        f"{kind}_{name}"
        for name in ("position", "hook", "payload", "force", "xi")
        for kind in ("mae", "mse")
    ),
    "force_variation_rate",
    "peak_force",
    *costs.EXCESS_TERMS,
)
STOP_TERMS = ("terminated", "unfinished")
#: The terms charged once per episode, over the horizon ``H`` (not per second).
HORIZON_TERMS = (*STOP_TERMS, "peak_force", "peak_force_excess")
SUMMARY_KEYS = ("xi_start", "mean_reaching", "mean_force", "duration")


class StepSignals(NamedTuple):
    """One env step's substep signals of ``N`` instances, ``K = n_substeps`` columns.

    Arrays are views the env reuses: copy what you keep. Samples after an instance
    stopped integrating (divergence, or an instance that does not step) are NaN and
    ``active`` is False there (the active samples of a row are a prefix).
    """

    time: np.ndarray  # (N, K) substep start times [s]
    state: np.ndarray  # (N, K, 6) true states at the substep starts
    force: np.ndarray  # (N, K) cart force applied over each substep [N]
    xi: np.ndarray  # (N, K) the controller's sliding variable (0 without one)
    reaching: np.ndarray  # (N, K) its reaching-law value v (0 without one)
    active: np.ndarray  # (N, K) bool
    previous_force: np.ndarray  # (N,) force of the substep before the step (NaN at a start)
    target: np.ndarray  # (N,) the task's target position [m]
    terminated: np.ndarray  # (N,) bool: a constraint ended the episode in this step
    samples: np.ndarray  # (N,) substeps the episode has run, this step's included
    dt: float  # substep [s]
    horizon: float  # episode_duration [s]
    peak_before: np.ndarray  # (N,) the episode's peak |F| before the step (0 at a start)
    peak_after: np.ndarray  # (N,) ... and after it
    #: (N, 2) the running excess over the baseline twin of the payload-sway integral
    #: and of the peak |F| (columns as costs.EXCESS_TERMS) before and after the step
    #: (0 without a twin)
    excess_before: np.ndarray | None = None
    excess_after: np.ndarray | None = None

    @property
    def position_error(self) -> np.ndarray:
        """``(N, K)`` cart position minus the target (as the metrics take it)."""
        return self.state[..., 0] - self.target[:, None]

    @property
    def hook(self) -> np.ndarray:
        return self.state[..., 2]

    @property
    def payload(self) -> np.ndarray:
        return self.state[..., 4]


class SubstepSignals:
    """A substep listener that records one step of ``N`` instances at a time.

    Call :meth:`begin` before the step's substeps, :meth:`end` after them (it also
    keeps the step summary :attr:`summary` the plant observation reads) and
    :meth:`restart` for instances whose episode starts.
    """

    def __init__(
        self, num_envs: int, n_substeps: int, dt: float, controller, force_of_input: Callable
    ):
        n, k = int(num_envs), int(n_substeps)
        self.dt = float(dt)
        self.controller = controller
        self.force_of_input = force_of_input
        self.time = np.full((n, k), np.nan)
        self.state = np.full((n, k, 6), np.nan)
        self.force = np.full((n, k), np.nan)
        self.xi = np.full((n, k), np.nan)
        self.reaching = np.full((n, k), np.nan)
        self.active = np.zeros((n, k), dtype=bool)
        self.previous_force = np.full(n, np.nan)
        self.step_previous_force = self.previous_force.copy()
        self.peak_force = np.zeros(n)  # the episode's peak |F| so far
        self.step_peak_before = self.peak_force.copy()
        self.payload_integral = np.zeros(n)  # the episode's integral of |payload| so far
        #: The baseline twin's recorder (set by the env with ``baseline_subtracted``):
        #: the excess is over its running values, which step before these.
        self.baseline: SubstepSignals | None = None
        self.excess = np.zeros((n, len(costs.EXCESS_TERMS)))
        self.step_excess_before = self.excess.copy()
        self.samples = np.zeros(n, dtype=np.int64)
        #: The last step per instance: ``xi`` at its first substep, the means of ``v``
        #: and of the applied force, and its duration [s] (0 before the first step).
        self.summary = {k: np.zeros(n) for k in SUMMARY_KEYS}
        self._column = 0

    # Recording ------------------------------------------------------------
    def begin(self) -> None:
        self._column = 0
        self.active[:] = False

    def on_vector_substep(self, state, u, t, unmatched, active) -> None:
        """The vector env's listener signature."""
        k = self._column
        self.time[:, k] = t
        self.state[:, k] = state
        self.force[:, k] = self.force_of_input(u, state[:, 1])
        self._record_controller(k)
        self.active[:, k] = active
        self._column = k + 1

    def on_substep(self, state, u, t, unmatched) -> None:
        """The scalar env's listener signature."""
        k = self._column
        self.time[0, k] = t
        self.state[0, k] = state
        self.force[0, k] = self.force_of_input(u, state[1])
        self._record_controller(k)
        self.active[0, k] = True
        self._column = k + 1

    def _record_controller(self, k: int) -> None:
        c = self.controller
        self.xi[:, k] = c.xi
        reaching = getattr(c, "reaching", None)
        self.reaching[:, k] = 0.0 if reaching is None else reaching

    def end(self) -> None:
        """Mark the samples after each instance's last active one as NaN, update the
        per-episode counters and the step summary."""
        active = self.active
        counts = active.sum(axis=1)
        if not active.all():
            idle = ~active
            for arr in (self.time, self.force, self.xi, self.reaching):
                arr[idle] = np.nan
            self.state[idle] = np.nan
        self.step_previous_force = self.previous_force.copy()
        self.step_peak_before = self.peak_force.copy()
        step_peak = np.where(active, np.abs(self.force), 0.0).max(axis=1)
        self.peak_force = np.maximum(self.peak_force, step_peak)
        sway = np.where(active, np.abs(self.state[..., 4]), 0.0).sum(axis=1)
        self.payload_integral += self.dt * sway
        self._update_excess()
        rows = np.flatnonzero(counts)
        self.previous_force[rows] = self.force[rows, counts[rows] - 1]
        self.samples += counts
        per_row = np.maximum(counts, 1)
        self.summary = {
            "xi_start": np.where(counts > 0, self.xi[:, 0], 0.0),
            "mean_reaching": np.where(active, self.reaching, 0.0).sum(axis=1) / per_row,
            "mean_force": np.where(active, self.force, 0.0).sum(axis=1) / per_row,
            "duration": counts * self.dt,
        }

    def _update_excess(self) -> None:
        """The running excess over the baseline twin (0 without one)."""
        self.step_excess_before = self.excess.copy()
        base = self.baseline
        if base is None:
            return
        self.excess[:, 0] = np.maximum(self.payload_integral - base.payload_integral, 0.0)
        self.excess[:, 1] = np.maximum(self.peak_force - base.peak_force, 0.0)

    def restart(self, mask) -> None:
        """Instances in ``mask`` start an episode: no previous force, no samples."""
        self.previous_force[mask] = np.nan
        self.peak_force[mask] = 0.0
        self.payload_integral[mask] = 0.0
        self.excess[mask] = 0.0
        self.samples[mask] = 0
        for value in self.summary.values():
            value[mask] = 0.0

    def signals(self, terminated, target, horizon: float) -> StepSignals:
        return StepSignals(
            self.time,
            self.state,
            self.force,
            self.xi,
            self.reaching,
            self.active,
            self.step_previous_force,
            np.asarray(target, dtype=np.float64),
            np.asarray(terminated, dtype=bool),
            self.samples,
            self.dt,
            float(horizon),
            self.step_peak_before,
            self.peak_force,
            self.step_excess_before,
            self.excess,
        )


class PresetReward:
    """A :class:`~crane_gym.costs.CostPreset` accrued per second, substep by substep.

    Per substep ``-dt * sum_k w_k |s_k|^p_k / scale_k`` over the measured terms
    (signals at the substep's start), ``-w / scale * |F_k - F_{k-1}|`` for
    ``force_variation_rate`` (none at an episode's first substep), per step
    ``-H * w / scale`` times the rise of the episode's peak ``|F|`` for
    ``peak_force``, the change of the running excess over the baseline twin for an
    excess term (``-w / scale`` for the payload-sway integral's, ``-H * w / scale`` for
    the peak's; :attr:`needs_baseline`) and, when a
    constraint ends the episode, ``-H * (w_t / s_t + w_u / s_u * unfinished)`` with
    ``unfinished = 1 - T / H`` clipped to ``[0, 1]`` (``T`` the episode's duration,
    ``H`` its horizon): the stop costs at least what running to the horizon at the
    preset's unit cost rate would.
    """

    def __init__(self, preset: costs.CostPreset):
        allowed = (*ACCRUED_TERMS, *STOP_TERMS)
        bad = [t for t in preset.terms if t not in allowed]
        if bad:
            raise ValueError(
                f"reward preset {preset.name!r}: term(s) {bad} cannot be accrued per substep; "
                f"allowed terms: {list(allowed)}"
            )
        coef = {t: preset.weights[t] / preset.scales[t] for t in preset.terms}
        self.name = preset.name  # plain data only: the env (and its twin) copy and pickle
        self._measured = []  # (StepSignals attribute, power, weight / scale)
        for term in preset.terms:
            if term.startswith(("mae_", "mse_")) and term not in costs.EXCESS_TERMS:
                kind, name = term.split("_", 1)
                power = 1 if kind == "mae" else 2
                self._measured.append((_SIGNALS.get(name, name), power, coef[term]))
        self._variation = coef.get("force_variation_rate", 0.0)
        self._peak = coef.get("peak_force", 0.0)
        #: weight / scale per excess column, and which columns are horizon terms.
        self._excess = np.array([coef.get(t, 0.0) for t in costs.EXCESS_TERMS])
        self._excess_over_horizon = np.array([t in HORIZON_TERMS for t in costs.EXCESS_TERMS])
        #: Whether it prices the excess over a baseline twin (``baseline_subtracted``).
        self.needs_baseline = costs.needs_baseline(preset)
        self._stop = (coef.get("terminated", 0.0), coef.get("unfinished", 0.0))

    def __call__(self, s: StepSignals) -> np.ndarray:
        active = s.active
        total = np.zeros(active.shape[0])
        for name, power, coef in self._measured:
            values = getattr(s, name)
            values = np.abs(values) if power == 1 else values * values
            total += coef * np.where(active, values, 0.0).sum(axis=1)
        total *= s.dt
        if self._variation:
            total += self._variation * _force_variation(s)
        if self._peak:
            total += self._peak * s.horizon * (s.peak_after - s.peak_before)
        if self.needs_baseline:
            coef = self._excess * np.where(self._excess_over_horizon, s.horizon, 1.0)
            total += (s.excess_after - s.excess_before) @ coef
        if any(self._stop) and s.terminated.any():
            unfinished = np.clip(1.0 - s.samples * s.dt / s.horizon, 0.0, 1.0)
            stop = s.horizon * (self._stop[0] + self._stop[1] * unfinished)
            total += np.where(s.terminated, stop, 0.0)
        return -total


def _force_variation(s: StepSignals) -> np.ndarray:
    """``(N,)`` ``sum |F_k - F_{k-1}|`` over the step's active substeps, the first one
    against the step's previous force (none at an episode's start)."""
    f, active = s.force, s.active
    within = np.where(active[:, 1:], np.abs(np.diff(f, axis=1)), 0.0).sum(axis=1)
    first = np.abs(f[:, 0] - s.previous_force)
    joined = active[:, 0] & np.isfinite(s.previous_force)
    return within + np.where(joined, first, 0.0)


#: The presets a reward mapping may name ("tracking" is the crane's own reward, not a
#: preset of accrued terms).
MAPPING_PRESETS = tuple(n for n in REWARD_NAMES if n != "tracking")


def _reweighted_preset(spec: Mapping) -> costs.CostPreset:
    """The preset ``spec["preset"]`` with ``spec["weights"]`` changed."""
    unknown = sorted(map(str, set(spec) - {"preset", "weights"}))
    name = spec.get("preset")
    if unknown or not isinstance(name, str) or name not in MAPPING_PRESETS:
        raise ValueError(
            f"a reward mapping takes 'preset' (one of {MAPPING_PRESETS}) and 'weights', "
            f"got {dict(spec)!r}"
        )
    weights = spec.get("weights") or {}
    if not isinstance(weights, Mapping):
        raise ValueError(f"reward weights must be a mapping of term to weight, got {weights!r}")
    base = costs.PRESETS[name]
    unknown_terms = sorted(map(str, set(weights) - set(base.weights) - set(base.scales)))
    if unknown_terms:
        raise ValueError(f"reward {name!r} has no term(s) {unknown_terms}")
    if not weights:
        return base
    changed = ", ".join(f"{k}={v}" for k, v in weights.items())
    try:
        return base.replace(name=f"{name}({changed})", weights=dict(weights))
    except ValueError as exc:
        raise ValueError(f"reward weights of {name!r}: {exc}") from None


def _unknown_reward(reward) -> ValueError:
    return ValueError(
        f"reward must be one of {REWARD_NAMES}, a crane_gym.costs.CostPreset, a mapping "
        f"{{'preset': ..., 'weights': ...}} or a callable of StepSignals, got {reward!r}"
    )


def resolve_reward(reward) -> Callable[[StepSignals], np.ndarray] | None:
    """The step-signals reward for ``reward``, or ``None`` for ``"tracking"`` (the
    crane's own reward times the control period); ``ValueError`` otherwise."""
    if isinstance(reward, str):
        if reward == "tracking":
            return None
        if reward in REWARD_NAMES:
            return PresetReward(costs.PRESETS[reward])
        raise _unknown_reward(reward)
    if isinstance(reward, costs.CostPreset):
        return PresetReward(reward)
    if isinstance(reward, Mapping):
        return PresetReward(_reweighted_preset(reward))
    if callable(reward):
        return reward
    raise _unknown_reward(reward)


def checked_rewards(values, num_envs: int) -> np.ndarray:
    """A user reward's result as ``(N,)`` float64; ``ValueError`` on a wrong shape or a
    non-finite value."""
    r = np.asarray(values, dtype=np.float64)
    if r.shape not in ((), (num_envs,)):
        raise ValueError(
            f"reward callable must return a float or shape ({num_envs},), got {r.shape}"
        )
    r = np.broadcast_to(r, (num_envs,)).copy()
    if not np.isfinite(r).all():
        raise ValueError(f"reward callable returned a non-finite reward {r.tolist()}")
    return r


def episode_return(preset: costs.CostPreset, metrics, horizon: float) -> float:
    """The return a :class:`PresetReward` of ``preset`` accrues over an episode whose
    :func:`crane_gym.costs.cost_metrics` (with ``horizon``) are ``metrics``:
    ``-(T * measured + H * (stop + peak))``, ``T = metrics["duration"]``, ``H = horizon``."""
    parts = preset.contributions(metrics)
    stop = sum(v for k, v in parts.items() if k in HORIZON_TERMS)
    measured = sum(v for k, v in parts.items() if k not in HORIZON_TERMS)
    return -(metrics["duration"] * measured + horizon * stop)
