"""Episodes of a baseline under many parameter sets, batched on the native vector env.

:class:`GainEvaluator` runs ``DPCraneResidual-v0`` with a zero residual (the
controller alone) through :func:`crane_gym.recording.run_batch`, one episode per
seed, recorded at 1 kHz, and turns every episode into
:func:`crane_gym.costs.cost_metrics`. Parameter sets that differ only in the
controller's per-instance gains (``TUNABLES``) share ONE run: instance
``j * len(seeds) + i`` runs set ``j`` on seed ``i`` (the same seeds for every set:
common random numbers). A set that changes anything else (the surface, the
formulation) gets a run of its own.

With ``baseline_relative`` every episode's metrics also carry its excess terms
(:func:`crane_gym.costs.excess_metrics`) over the setup's controller at its default
gains on the same seed (the envs' baseline twin), run once, for a cost that prices
them (``"positioning"``).

The residual env checks the constraints once per env step, so ``control_period``
(0.01 s by default) is the resolution at which a stop is detected; with a zero
residual it changes nothing else in the record.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

import crane_gym  # noqa: F401  (registers the env ids)
from baselines import CONTROLLERS
from crane_gym.costs import cost_metrics, excess_metrics
from crane_gym.recording import TRAJECTORY_INTERNALS, controller_signals, run_batch

__all__ = ["EpisodeSetup", "GainEvaluator"]

ENV_ID = "DPCraneResidual-v0"
#: Environments a :class:`GainEvaluator` keeps built (one per batch size and fixed kwargs).
_ENV_CACHE_SIZE = 2


@dataclass(frozen=True)
class EpisodeSetup:
    """Which controller runs on which episodes (everything but the seeds and gains)."""

    baseline: str = "nsstc"
    scenario: str = "default"
    episode_duration: float = 10.0
    control_period: float = 0.01
    controller_kwargs: Mapping = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.baseline not in CONTROLLERS:
            raise ValueError(f"unknown baseline {self.baseline!r}; allowed: {sorted(CONTROLLERS)}")
        object.__setattr__(self, "controller_kwargs", dict(self.controller_kwargs))

    @property
    def tunables(self) -> tuple[str, ...]:
        return CONTROLLERS[self.baseline].TUNABLES

    def make_env(self, num_envs: int, controller_kwargs: Mapping | None = None):
        """The native vector residual env of ``num_envs`` instances."""
        kwargs = {**self.controller_kwargs, **dict(controller_kwargs or {})}
        return gym.make_vec(
            ENV_ID,
            num_envs=num_envs,
            vectorization_mode="vector_entry_point",
            baseline=self.baseline,
            controller_kwargs=kwargs,
            scenario=self.scenario,
            episode_duration=self.episode_duration,
            control_period=self.control_period,
        )


class GainEvaluator:
    """Runs parameter sets of one :class:`EpisodeSetup` on fixed seeds."""

    #: The controller internals each run records: only those ``cost_metrics`` reads.
    record_internals: tuple[str, ...] = TRAJECTORY_INTERNALS

    def __init__(self, setup: EpisodeSetup, seeds: Sequence[int], baseline_relative=False):
        seeds = [int(s) for s in seeds]
        if not seeds:
            raise ValueError("GainEvaluator needs at least one seed")
        self.setup = setup
        self.seeds = seeds
        self.baseline_relative = bool(baseline_relative)
        self._baseline_rows: list[dict] | None = None
        self._envs: OrderedDict = OrderedDict()

    def _env(self, fixed: Mapping, num_envs: int):
        key = (json.dumps(fixed, sort_keys=True, default=repr), num_envs)
        if key in self._envs:
            self._envs.move_to_end(key)
            return self._envs[key]
        env = self.setup.make_env(num_envs, fixed)
        self._envs[key] = env
        while len(self._envs) > _ENV_CACHE_SIZE:
            self._envs.popitem(last=False)[1].close()
        return env

    def _groups(self, param_sets: Sequence[Mapping]) -> dict[str, list[int]]:
        """Indices of the sets that share their non-tunable kwargs (one run each)."""
        groups: dict[str, list[int]] = {}
        for j, params in enumerate(param_sets):
            fixed = {k: v for k, v in params.items() if k not in self.setup.tunables}
            groups.setdefault(json.dumps(fixed, sort_keys=True, default=repr), []).append(j)
        return groups

    def run(self, param_sets: Sequence[Mapping]) -> list[list[dict[str, float]]]:
        """``cost_metrics`` of every seed under every set (``out[j][i]``: set ``j``, seed ``i``)."""
        out: list = [None] * len(param_sets)
        for indices in self._groups(param_sets).values():
            sets = [param_sets[j] for j in indices]
            for j, rows in zip(indices, self._run_group(sets)):
                out[j] = rows
        if self.baseline_relative:
            if self._baseline_rows is None and {} in param_sets:  # ran already: reuse it
                self._baseline_rows = out[list(param_sets).index({})]
            base = self._baseline()
            out = [[{**m, **excess_metrics(m, b)} for m, b in zip(rows, base)] for rows in out]
        return out

    def _baseline(self) -> list[dict]:
        """The default gains' metrics per seed (run once; a batch's ``{}`` set equals it
        bit for bit, ``tests/test_tune.py``)."""
        if self._baseline_rows is None:
            self._baseline_rows = self._run_group([{}])[0]
        return self._baseline_rows

    def _run_group(self, sets: Sequence[Mapping]) -> list[list[dict[str, float]]]:
        tunables = self.setup.tunables
        fixed = {k: v for k, v in sets[0].items() if k not in tunables}
        n_seeds = len(self.seeds)
        env = self._env(fixed, len(sets) * n_seeds)
        controller = env.controller
        # Every tunable is set for every instance: a cached env keeps no earlier batch's gains.
        defaults = {g: float(getattr(controller.params, g)) for g in tunables}
        gains = {
            g: np.repeat([float(s.get(g, defaults[g])) for s in sets], n_seeds) for g in tunables
        }
        controller.set_tunables(**gains)
        record, _ = run_batch(
            env,
            np.tile(self.seeds, len(sets)),
            internals=controller_signals(controller, self.record_internals),
            record_internals=self.record_internals,
        )
        horizon = self.setup.episode_duration
        rows = [cost_metrics(record.trajectory(i), horizon) for i in range(record.num_runs)]
        return [rows[j * n_seeds : (j + 1) * n_seeds] for j in range(len(sets))]

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()
