"""Gain studies: a baseline's parameters on a scenario, scored by an episode cost.

Each trial is one parameter set of :mod:`agents.tuning.space`; its value is the mean
:func:`crane_gym.costs.episode_cost` over the training seeds
``seed_start .. seed_start + episodes - 1`` (by default from
:data:`agents.scenarios.TUNE_SEED_START`, disjoint from the benchmark's seeds). A
batch of trials runs as one batched simulation (:class:`~agents.tuning.evaluate.GainEvaluator`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from baselines import CONTROLLERS
from crane_gym.costs import (
    PRESETS,
    SCALED_TERMS,
    CostLike,
    CostPreset,
    needs_baseline,
    resolve_cost,
)
from crane_gym.scenarios import get_scenario

from ..scenarios import BENCHMARK_SEED_START, TUNE_SEED_START
from .evaluate import EpisodeSetup, GainEvaluator
from .outputs import write_plots, write_trials
from .presets import write_preset
from .space import SearchSpace, search_space
from .study import StudyOptions

__all__ = ["GainResult", "GainStudy", "check_training_seeds", "gain_evaluate", "tune_gains"]

#: Episode metrics kept with every trial (means over its episodes).
TRIAL_METRICS = (*SCALED_TERMS, "mse_position", "terminated", "duration", "success")


def check_training_seeds(seed_start: int, episodes: int) -> range:
    """The training seeds; ``ValueError`` unless they lie below the benchmark's range."""
    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    if seed_start < 0:
        raise ValueError(f"--seed-start must be >= 0, got {seed_start}")
    if seed_start + episodes > BENCHMARK_SEED_START:
        raise ValueError(
            f"--seed-start {seed_start} with --episodes {episodes} reaches the benchmark's seeds "
            f"(from agents.scenarios.BENCHMARK_SEED_START = {BENCHMARK_SEED_START}); training "
            "seeds must stay below them"
        )
    return range(seed_start, seed_start + episodes)


@dataclass(frozen=True)
class GainStudy:
    """Everything a gain study measures (stored with the study, checked on resume)."""

    baseline: str = "nsstc"
    scenario: str = "paper-zero"
    params: tuple[str, ...] = ()
    cost: CostLike = PRESETS["paper"]  # a preset, its name, or metrics -> float
    episodes: int = 64
    seed_start: int = TUNE_SEED_START
    episode_duration: float = 10.0
    control_period: float = 0.01
    controller_kwargs: Mapping = field(default_factory=dict)

    def __post_init__(self) -> None:
        get_scenario(self.scenario)  # ValueError naming the scenarios
        space = search_space(self.baseline, self.params or None)
        object.__setattr__(self, "params", space.names)
        object.__setattr__(self, "controller_kwargs", dict(self.controller_kwargs))
        overlap = sorted(set(self.params) & set(self.controller_kwargs))
        if overlap:
            raise ValueError(f"--controller-kwargs fixes {overlap}, which --params searches")
        object.__setattr__(self, "cost", resolve_cost(self.cost))
        check_training_seeds(self.seed_start, self.episodes)

    @property
    def space(self) -> SearchSpace:
        return search_space(self.baseline, self.params)

    @property
    def seeds(self) -> range:
        return range(self.seed_start, self.seed_start + self.episodes)

    @property
    def setup(self) -> EpisodeSetup:
        return EpisodeSetup(
            self.baseline,
            self.scenario,
            self.episode_duration,
            self.control_period,
            self.controller_kwargs,
        )

    @property
    def cost_name(self) -> str:
        c = self.cost
        return c.name if isinstance(c, CostPreset) else getattr(c, "__name__", type(c).__name__)

    def cost_record(self) -> dict:
        """The cost as data: a preset's weights and scales, or a callable's name."""
        if isinstance(self.cost, CostPreset):
            return self.cost.to_dict()
        fn = self.cost
        return {
            "callable": f"{getattr(fn, '__module__', '?')}."
            f"{getattr(fn, '__qualname__', self.cost_name)}"
        }

    def default_name(self) -> str:
        """The study's name: what it searches, and any fixed controller parameters (a
        study with other fixed ones is another study)."""
        fixed = "".join(f"-{k}={v}" for k, v in sorted(self.controller_kwargs.items()))
        return f"{self.baseline}-{self.scenario}-{self.cost_name}-{'-'.join(self.params)}{fixed}"

    def config(self) -> dict:
        return {
            "kind": "gains",
            "baseline": self.baseline,
            "scenario": self.scenario,
            "params": list(self.params),
            "cost": self.cost_record(),
            "episodes": self.episodes,
            "seed_start": self.seed_start,
            "episode_duration": self.episode_duration,
            "control_period": self.control_period,
            "controller_kwargs": dict(self.controller_kwargs),
        }

    def default_params(self) -> dict[str, float]:
        """The searched parameters' values in the baseline's preset (Table 3 for the
        paper's controllers), with the fixed ``controller_kwargs`` applied."""
        preset = CONTROLLERS[self.baseline].PARAMS()
        fixed = {k: v for k, v in self.controller_kwargs.items() if hasattr(preset, k)}
        preset = preset.replace(**fixed) if fixed else preset
        return {name: float(getattr(preset, name)) for name in self.params if hasattr(preset, name)}

    def best_kwargs(self, best_params: Mapping[str, float]) -> dict:
        """The full ``controller_kwargs`` of a best trial (the fixed ones included)."""
        return {**self.controller_kwargs, **self.space.kwargs_of(best_params)}


def _mean(values) -> float:
    return float(np.mean(values))


def gain_evaluate(study_spec: GainStudy, evaluator: GainEvaluator, delay: float = 0.0):
    """The ``evaluate(trials, payloads)`` of :func:`agents.tuning.study.run_worker`:
    mean episode cost per trial, with per-trial metric means as user attributes.

    ``delay`` [s] sleeps before each batch (to test a worker killed mid-trial)."""
    cost = study_spec.cost

    def evaluate(trials: Sequence, payloads: Sequence[Mapping]) -> list[float]:
        if delay > 0:
            time.sleep(delay)
        values = []
        for trial, rows in zip(trials, evaluator.run(payloads)):
            costs = [cost(m) for m in rows]
            trial.set_user_attr("cost_std", float(np.std(costs)))
            for key in TRIAL_METRICS:
                if key in rows[0]:
                    trial.set_user_attr(key, _mean([m[key] for m in rows]))
            value = _mean(costs)
            values.append(value if math.isfinite(value) else float("nan"))
        return values

    return evaluate


@dataclass
class GainResult:
    """One gain study after a worker ran it."""

    name: str
    run_dir: Path
    study: object
    best_kwargs: dict | None  # None: no finished trial
    best_value: float | None
    finished_here: int  # trials this worker finished
    seconds: float  # this worker's wall time in the trial loop
    cpu_seconds: float  # and its process CPU time there


def _enqueue_defaults(study, spec: GainStudy) -> None:
    """Trial 0 of a new study is the baseline's preset (Table 3): the tuner starts from it
    and its training cost sits in the history beside the tuned ones."""
    defaults = spec.default_params()
    inside = all(d.low <= defaults.get(d.name, d.low - 1) <= d.high for d in spec.space.dimensions)
    if inside:
        study.enqueue_trial(defaults, user_attrs={"preset": True})


def tune_gains(
    spec: GainStudy,
    options: StudyOptions,
    name: str | None = None,
    *,
    delay: float = 0.0,
    enqueue_defaults: bool = True,
    prog: str = "crane-tune",
) -> GainResult:
    """Run (or continue) the gain study ``name`` (default :meth:`GainStudy.default_name`)
    and write its run folder: ``trials.json``, ``best.yml`` and the plots."""
    name = name or spec.default_name()
    study, heartbeat, run_dir, created = options.open(name, "minimize", spec.config())
    if enqueue_defaults and created:
        _enqueue_defaults(study, spec)
    evaluator = GainEvaluator(spec.setup, spec.seeds, baseline_relative=needs_baseline(spec.cost))
    started, cpu_started = time.perf_counter(), time.process_time()
    try:
        finished = options.run(
            study, heartbeat, spec.space.suggest, gain_evaluate(spec, evaluator, delay)
        )
    finally:
        evaluator.close()
    seconds, cpu_seconds = time.perf_counter() - started, time.process_time() - cpu_started
    write_trials(study, run_dir)
    best_kwargs = best_value = None
    try:
        best = study.best_trial
    except ValueError:
        best = None
    if best is not None:
        best_kwargs, best_value = spec.best_kwargs(best.params), float(best.value)
        write_preset(
            run_dir / "best.yml",
            spec.baseline,
            best_kwargs,
            scenario=spec.scenario,
            cost=spec.cost_name,
            study=name,
            trial=best.number,
            value=best_value,
            training_seeds={"start": spec.seed_start, "count": spec.episodes},
            episode_duration=spec.episode_duration,
        )
    if options.plots:
        write_plots(study, run_dir, prog)
    return GainResult(name, run_dir, study, best_kwargs, best_value, finished, seconds, cpu_seconds)
