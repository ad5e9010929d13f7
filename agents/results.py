"""Benchmark results: the per-episode rows and the statistics the report formats.

:class:`BenchmarkResult` is what :mod:`agents.benchmark` fills and :mod:`agents.report`
writes out; :meth:`BenchmarkResult.analyse` turns its rows into the records below
(:mod:`agents.stats` does the arithmetic). Lower is better for every metric but
``success``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from crane_gym.metrics import TRACKING_METRICS

from .policies import PolicySpec
from .provenance import run_provenance
from .scenarios import Scenario
from .stats import (
    ALPHA,
    CONFIDENCE,
    MIN_PAIRS,
    N_RESAMPLES,
    clopper_pearson,
    holm,
    mcnemar_exact,
    mean_ci,
    paired_difference,
    paired_relative_difference,
    settling_survival,
    signed_rank_test,
)

__all__ = [
    "BETTER",
    "COST_COLUMNS",
    "METRIC_COLUMNS",
    "NO_DIFFERENCE",
    "PAIRED_METRICS",
    "TOO_FEW_PAIRS",
    "WORSE",
    "Analysis",
    "BenchmarkResult",
    "Comparison",
    "MeanSummary",
    "SettlingSummary",
    "SuccessSummary",
    "verdict_of",
]

#: Episode cost columns: ``column -> crane_gym.costs`` preset (the envs' rewards are
#: these costs per second, so they compare every policy on what the agents optimise).
COST_COLUMNS = {
    "cost_paper": "paper",
    "cost_tracking": "tracking",
    "cost_motion": "motion",
    "cost_positioning": "positioning",
}
#: Per-episode metric columns, in output order (from ``crane_gym.metrics`` and
#: ``crane_gym.costs``).
METRIC_COLUMNS = (
    *TRACKING_METRICS,
    "mae_force",
    "mse_force",
    "mae_xi",
    "mse_xi",
    "settling_time",
    "peak_hook",
    "peak_payload",
    "residual_hook",
    "residual_payload",
    "peak_force",
    "force_total_variation",
    "final_position_error",
    "late_position_error",
    *COST_COLUMNS,
    "success",
)
#: Metrics compared pairwise against the reference by the Wilcoxon test (lower is better);
#: ``mae_xi`` only where both policies have a sliding variable.
PAIRED_METRICS = (
    *TRACKING_METRICS,
    "peak_force",
    "mae_force",
    "mae_xi",
    "force_total_variation",
    *COST_COLUMNS,
)
SETTLING = "settling_time"
SUCCESS = "success"
#: Metrics summarised by a mean; settling time and success have their own summaries.
MEAN_METRICS = tuple(m for m in METRIC_COLUMNS if m not in (SETTLING, SUCCESS))

BETTER = "better"
WORSE = "worse"
NO_DIFFERENCE = "no significant difference"
TOO_FEW_PAIRS = "too few pairs"


@dataclass(frozen=True)
class MeanSummary:
    """Mean of one metric over the episodes, with its seeded bootstrap interval."""

    scenario: str
    policy: str
    metric: str
    n: int
    mean: float | None
    ci_low: float | None
    ci_high: float | None


@dataclass(frozen=True)
class SuccessSummary:
    """Successes out of ``n`` with the Clopper-Pearson interval of the success rate."""

    scenario: str
    policy: str
    n: int
    successes: int
    ci_low: float
    ci_high: float

    @property
    def rate(self) -> float:
        return self.successes / self.n


@dataclass(frozen=True)
class SettlingSummary:
    """Settling times, a run that never settles censored at ``horizon`` (Kaplan-Meier)."""

    scenario: str
    policy: str
    n: int
    settled: int
    horizon: float
    median: float | None  # None: fewer than half settle ("not reached")
    restricted_mean: float


@dataclass(frozen=True)
class Comparison:
    """One paired test of ``policy`` against ``reference`` on the same seeds.

    ``test`` is ``"wilcoxon"`` (a metric; ``difference`` is the mean of
    ``policy - reference`` with its BCa interval) or ``"mcnemar"`` (success;
    ``difference`` is the difference of the success rates). ``p_holm`` is adjusted over
    every comparison of the analysis; ``wins``/``ties``/``losses`` count pairs where the
    policy is better/equal/worse.
    """

    scenario: str
    policy: str
    reference: str
    metric: str
    test: str
    n: int
    difference: float | None
    ci_low: float | None
    ci_high: float | None
    p_value: float
    p_holm: float
    rank_biserial: float | None
    win_rate: float
    wins: int
    ties: int
    losses: int
    verdict: str

    @staticmethod
    def key(scenario: str, policy: str, reference: str, metric: str) -> dict:
        return {"scenario": scenario, "policy": policy, "reference": reference, "metric": metric}

    @property
    def improvement(self) -> int:
        """``+1`` if the policy tends to be better, ``-1`` worse, ``0`` neither: the sign
        of ``-r`` for a metric (lower is better), of wins minus losses for success."""
        if self.rank_biserial is not None:
            return int(-np.sign(self.rank_biserial))
        return int(np.sign(self.wins - self.losses))


@dataclass(frozen=True)
class Analysis:
    """Every statistic of a result. The comparisons form the Holm family."""

    pairs: int
    reference: str | None
    means: tuple[MeanSummary, ...]
    success: tuple[SuccessSummary, ...]
    settling: tuple[SettlingSummary, ...]
    comparisons: tuple[Comparison, ...]

    @property
    def enough_pairs(self) -> bool:
        """Whether the run has the pairs for significance marks and verdicts."""
        return self.pairs >= MIN_PAIRS

    @property
    def family_size(self) -> int:
        return len(self.comparisons)

    def family(self) -> dict:
        """What the Holm correction ran over: every reference's tests in one family."""
        rows = self.comparisons
        return {
            "tests": len(rows),
            "wilcoxon_metrics": sorted({r.metric for r in rows if r.test == "wilcoxon"}),
            "mcnemar_metrics": sorted({r.metric for r in rows if r.test == "mcnemar"}),
            "policies": sorted({r.policy for r in rows}),
            "scenarios": sorted({r.scenario for r in rows}),
            "reference": self.reference,
            "tests_by_reference": {
                ref: sum(r.reference == ref for r in rows)
                for ref in dict.fromkeys(r.reference for r in rows)
            },
            "policies_by_reference": {
                ref: sorted({r.policy for r in rows if r.reference == ref})
                for ref in dict.fromkeys(r.reference for r in rows)
            },
        }

    def comparison(
        self, policy: str, scenario: str, metric: str, reference: str | None = None
    ) -> Comparison | None:
        """The test of ``policy`` against ``reference`` (default: the main reference)."""
        reference = self.reference if reference is None else reference
        key = (policy, scenario, metric, reference)
        return next(
            (r for r in self.comparisons if (r.policy, r.scenario, r.metric, r.reference) == key),
            None,
        )

    def to_dict(self) -> dict:
        """``statistics`` (settings and the Holm family), ``summary`` and ``paired``."""
        return {
            "statistics": {
                "pairs": self.pairs,
                "min_pairs": MIN_PAIRS,
                "enough_pairs": self.enough_pairs,
                "confidence": CONFIDENCE,
                "alpha": ALPHA,
                "bootstrap_resamples": N_RESAMPLES,
                "holm_family": self.family(),
            },
            "summary": {
                "means": [asdict(r) for r in self.means],
                "success": [asdict(r) for r in self.success],
                "settling": [asdict(r) for r in self.settling],
            },
            "paired": [asdict(r) for r in self.comparisons],
        }


@dataclass
class BenchmarkResult:
    """Per-episode rows plus what the report and plots need."""

    specs: list[PolicySpec]
    scenarios: list[Scenario]
    seeds: list[int]
    rows: list[dict] = field(default_factory=list)
    examples: dict = field(default_factory=dict)  # (policy, scenario) -> downsampled record
    reference: str | None = None
    probes: list[dict] = field(default_factory=list)
    #: The run's conditions: ``env_kwargs`` given to every policy's env, reset ``options``.
    conditions: dict = field(default_factory=dict)
    #: Metrics fingerprint and source hashes (:func:`agents.provenance.run_provenance`).
    provenance: dict = field(default_factory=run_provenance)
    #: The trained agents are also compared against these labels (same Holm family).
    agent_references: tuple = ()
    #: Per-scenario policies left out of a scenario: policy, scenario, path, command.
    skipped: list[dict] = field(default_factory=list)
    #: ``"label / scenario" -> source`` where a per-scenario policy's file differs.
    cell_sources: dict = field(default_factory=dict)

    def relative_difference(self, policy: str, reference: str, scenario: str, metric: str):
        """The paired mean difference over the reference's mean, with its bootstrap
        interval (:func:`agents.stats.paired_relative_difference`); ``None`` if undefined."""
        a = self.values(policy, scenario, metric)
        b = self.values(reference, scenario, metric)
        if a.size == 0 or a.size != b.size:
            return None
        return paired_relative_difference(a, b)

    def ran(self, policy: str, scenario: str) -> bool:
        """Whether ``policy`` has episodes on ``scenario`` (a per-scenario policy may not)."""
        return self.values(policy, scenario, "mae_position").size > 0

    def values(self, policy: str, scenario: str, metric: str) -> np.ndarray:
        rows = [r for r in self.rows if r["policy"] == policy and r["scenario"] == scenario]
        rows.sort(key=lambda r: r["episode"])
        return np.array([r.get(metric, math.nan) for r in rows], dtype=np.float64)

    def analyse(self) -> Analysis:
        """Means, success, settling and the Holm-corrected comparisons against the reference."""
        return Analysis(
            pairs=len(self.seeds),
            reference=self.reference,
            means=tuple(self._means()),
            success=tuple(self._success()),
            settling=tuple(self._settling()),
            comparisons=tuple(self._comparisons()),
        )

    def _cells(self):
        for sc in self.scenarios:
            for spec in self.specs:
                yield sc.name, spec.label

    def _means(self):
        for scenario, policy in self._cells():
            for metric in MEAN_METRICS:
                v = self.values(policy, scenario, metric)
                if v.size == 0 or np.isnan(v).all():
                    continue
                ci = mean_ci(v)
                yield MeanSummary(scenario, policy, metric, int(v.size), *ci)

    def _success(self):
        for scenario, policy in self._cells():
            v = self.values(policy, scenario, SUCCESS)
            if v.size:
                k = int(np.sum(v == 1.0))
                yield SuccessSummary(scenario, policy, int(v.size), k, *clopper_pearson(k, v.size))

    def horizon(self, scenario: str) -> float:
        """The longest recorded episode of the scenario [s], the same for every policy: a
        run that never settles (or stops early) is censored there."""
        d = [r.get("duration", math.nan) for r in self.rows if r["scenario"] == scenario]
        if not d or np.isnan(d).any():
            raise ValueError(f"rows of scenario {scenario} need a 'duration' [s]")
        return float(np.max(d))

    def _settling(self):
        for scenario, policy in self._cells():
            v = self.values(policy, scenario, SETTLING)
            if v.size:
                s = settling_survival(v, self.horizon(scenario))
                yield SettlingSummary(
                    scenario, policy, s.n, s.events, s.horizon, s.median, s.restricted_mean
                )

    def tested_pairs(self):
        """``(scenario, policy, reference)`` of every paired test: each policy against
        the reference, each trained agent also against every agent reference."""
        agents = {s.label for s in self.specs if s.kind == "model"}
        for scenario, policy in self._cells():
            if self.reference is not None and policy != self.reference:
                yield scenario, policy, self.reference
            if policy in agents:
                for ref in self.agent_references:
                    yield scenario, policy, ref

    def _comparisons(self) -> list[Comparison]:
        untested = []
        for scenario, policy, reference in self.tested_pairs():
            for metric in (*PAIRED_METRICS, SUCCESS):
                a = self.values(policy, scenario, metric)
                b = self.values(reference, scenario, metric)
                if a.size == 0 or a.size != b.size or np.isnan(a).any() or np.isnan(b).any():
                    continue
                test = _mcnemar if metric == SUCCESS else _wilcoxon
                untested.append(test(Comparison.key(scenario, policy, reference, metric), a, b))
        adjusted = holm([c.p_value for c in untested])
        return [
            replace(c, p_holm=p, verdict=verdict_of(p, c.improvement, c.n))
            for c, p in zip(untested, adjusted)
        ]


def _wilcoxon(key: dict, a: np.ndarray, b: np.ndarray) -> Comparison:
    diff = paired_difference(a, b)
    t = signed_rank_test(a, b)
    return Comparison(
        **key, test="wilcoxon", n=int(a.size), difference=diff.mean, ci_low=diff.low,
        ci_high=diff.high, p_value=t.p_value, p_holm=t.p_value, rank_biserial=t.rank_biserial,
        win_rate=t.win_rate, wins=t.wins, ties=t.ties, losses=t.losses, verdict=NO_DIFFERENCE,
    )  # fmt: skip


def _mcnemar(key: dict, a: np.ndarray, b: np.ndarray) -> Comparison:
    t = mcnemar_exact(a, b)
    return Comparison(
        **key, test="mcnemar", n=int(a.size), difference=float(np.mean(a) - np.mean(b)),
        ci_low=None, ci_high=None, p_value=t.p_value, p_holm=t.p_value, rank_biserial=None,
        win_rate=t.win_rate, wins=t.wins, ties=t.ties, losses=t.losses, verdict=NO_DIFFERENCE,
    )  # fmt: skip


def verdict_of(p_holm: float, improvement: int, n: int) -> str:
    """``better``/``worse`` where the Holm-adjusted p is below ``ALPHA`` (given the pairs)."""
    if n < MIN_PAIRS:
        return TOO_FEW_PAIRS
    if p_holm >= ALPHA or improvement == 0:
        return NO_DIFFERENCE
    return BETTER if improvement > 0 else WORSE
