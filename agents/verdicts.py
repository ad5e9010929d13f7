"""The shipped agents' verdicts, from the Holm-corrected paired tests of an analysis.

* ``tuning`` (a theta/gamma tuner of NSSTC, trained on the paper cost): its target is a
  paper cost significantly below nsstc's with a position MAE not significantly worse;
  the verdict also states the force/xi trade-off and the paper cost against
  ``nsstc-tuned`` (the scenario's best fixed theta/gamma).
* ``schedule`` (the extended tuner: the lever agent): on :data:`LEVER_SCENARIOS`, a
  position MAE at least :data:`LEVER_POSITION_GAIN` below nsstc's (the paired mean
  difference over nsstc's mean), a significantly lower payload MAE, a peak force not
  significantly larger, and a cost on its own reward (:data:`LEVER_REWARD`) significantly
  below those of ``nsstc-tuned-schedule`` and ``nsstc-tuned-schedule-limited`` (the
  scenario's best fixed gains and F blend on that cost, without and with NSSTC's blend
  force limit, which the agent's controller has).
* Off the training distribution (:func:`off_distribution_fails`): an agent fails a
  condition where it is significantly worse than nsstc on position or payload MAE by
  more than :data:`OFF_DISTRIBUTION_TOLERANCE` (the paired mean difference over
  nsstc's mean).

Every number in a verdict comes from the analysis; the words are fixed here.
"""

from __future__ import annotations

from .results import BETTER, WORSE, Analysis, BenchmarkResult

__all__ = [
    "OFF_DISTRIBUTION_METRICS",
    "OFF_DISTRIBUTION_TOLERANCE",
    "LEVER_COST",
    "LEVER_POSITION_GAIN",
    "LEVER_REWARD",
    "LEVER_SCENARIOS",
    "TUNED_REFERENCE",
    "TUNED_SCHEDULE_REFERENCE",
    "named_agent_verdicts",
    "off_distribution_fails",
    "off_distribution_rule",
    "off_distribution_verdicts",
    "percent_text",
]

#: The scenario's best fixed theta/gamma and best fixed gains (per-scenario policies).
TUNED_REFERENCE = "nsstc-tuned"
TUNED_SCHEDULE_REFERENCE = "nsstc-tuned-schedule"
#: The same, tuned with NSSTC's blend force limit on (the agent's controller has it).
TUNED_LIMITED_REFERENCE = "nsstc-tuned-schedule-limited"
#: The best fixed gains the lever agent must beat, each on its own reward.
TUNED_SCHEDULE_REFERENCES = (TUNED_SCHEDULE_REFERENCE, TUNED_LIMITED_REFERENCE)
LEVER_SCENARIOS = ("paper-zero", "paper-nonzero", "mismatch")
#: The lever agent's reward (its entry in agents/hyperparams/sac.yml; a test pins it),
#: on which it must beat the best fixed gains, and that cost's benchmark column.
LEVER_REWARD = "positioning"
LEVER_COST = f"cost_{LEVER_REWARD}"
#: Position MAE the lever agent must remove, as a share of nsstc's mean.
LEVER_POSITION_GAIN = 0.20
OFF_DISTRIBUTION_METRICS = ("mae_position", "mae_payload")
#: Increase over nsstc's mean beyond which a significant loss fails.
OFF_DISTRIBUTION_TOLERANCE = 0.05

_WORDS = {
    "mae_position": "position MAE",
    "mae_payload": "payload MAE",
    "mae_force": "force MAE",
    "mae_xi": "xi MAE",
    "peak_force": "peak force",
    "cost_paper": "paper cost",
    "cost_tracking": "tracking cost",
    "cost_motion": "motion cost",
    "cost_positioning": "positioning cost",
}


class _Cell:
    """The tests of one agent on one scenario against one reference."""

    def __init__(self, result: BenchmarkResult, analysis: Analysis, agent, scenario, reference):
        self.result, self.analysis = result, analysis
        self.agent, self.scenario, self.reference = agent, scenario, reference

    def verdict(self, metric: str) -> str | None:
        c = self.analysis.comparison(self.agent, self.scenario, metric, self.reference)
        return None if c is None else c.verdict

    def relative(self, metric: str):
        return self.result.relative_difference(self.agent, self.reference, self.scenario, metric)

    def text(self, metric: str) -> str:
        """``position MAE -23 % [-25, -21] vs nsstc (significantly lower)``."""
        words = _WORDS.get(metric, metric)
        change = percent_text(self.relative(metric))
        return f"{words} {change} vs {self.reference} ({_significance(self.verdict(metric))})"

    @property
    def present(self) -> bool:
        return self.result.ran(self.reference, self.scenario)


def percent_text(interval) -> str:
    """``-23 % [-25, -21]``: a relative difference with its interval (``n/a`` without one)."""
    if interval is None or interval.mean is None:
        return "n/a"
    if interval.low is None:
        return f"{100 * interval.mean:+.3g} %"
    return f"{100 * interval.mean:+.3g} % [{100 * interval.low:+.3g}, {100 * interval.high:+.3g}]"


def _significance(verdict: str | None) -> str:
    if verdict is None:
        return "not tested"
    return {BETTER: "significantly lower", WORSE: "significantly higher"}.get(
        verdict, "not significantly different"
    )


def _meets(ok: bool) -> str:
    return "meets" if ok else "does not meet"


def _missing(result: BenchmarkResult, reference: str, scenario: str) -> str:
    skipped = [s for s in result.skipped if (s["policy"], s["scenario"]) == (reference, scenario)]
    why = f"; {skipped[0]['command']}" if skipped else ""
    return f"no {reference} on {scenario}{why}"


def _direction(interval) -> str:
    if interval is None or interval.mean is None:
        return "changes"
    return "lowers" if interval.mean < 0 else "raises"


def tuning_verdict(result: BenchmarkResult, analysis: Analysis, agent: str, scenario: str) -> str:
    ref = _Cell(result, analysis, agent, scenario, result.reference)
    ok = ref.verdict("cost_paper") == BETTER and ref.verdict("mae_position") != WORSE
    trade = "; ".join(
        f"it {_direction(ref.relative(m))} {ref.text(m)}" for m in ("mae_force", "mae_xi")
    )
    return (
        f"- **{agent}** on **{scenario}**: {_meets(ok)} its target (paper cost significantly "
        f"below {ref.reference}'s, position MAE not significantly worse): "
        f"{ref.text('cost_paper')}, {ref.text('mae_position')}. Trade-off: {trade}. "
        "Against the scenario's best fixed theta/gamma: "
        f"{_tuned_cost(result, analysis, agent, scenario)}."
    )


def _tuned_cost(result: BenchmarkResult, analysis: Analysis, agent: str, scenario: str) -> str:
    tuned = _Cell(result, analysis, agent, scenario, TUNED_REFERENCE)
    if not tuned.present:
        return _missing(result, TUNED_REFERENCE, scenario)
    text = tuned.text("cost_paper")
    rel = tuned.relative("cost_paper")
    if rel is not None and rel.mean is not None and rel.mean > 0:
        text += f"; worse by {100 * rel.mean:.3g} % on average"
    return text


def _lever_checks(result, analysis, agent: str, scenario: str) -> list[tuple[bool, str]]:
    ref = _Cell(result, analysis, agent, scenario, result.reference)
    position = ref.relative("mae_position")
    gain_ok = position is not None and position.mean is not None
    gain_ok = gain_ok and position.mean <= -LEVER_POSITION_GAIN
    checks = [
        (gain_ok, ref.text("mae_position")),
        (ref.verdict("mae_payload") == BETTER, ref.text("mae_payload")),
        (ref.verdict("peak_force") != WORSE, ref.text("peak_force")),
    ]
    for reference in TUNED_SCHEDULE_REFERENCES:
        gains = _Cell(result, analysis, agent, scenario, reference)
        if gains.present:
            checks.append((gains.verdict(LEVER_COST) == BETTER, gains.text(LEVER_COST)))
        else:
            checks.append((False, _missing(result, reference, scenario)))
    return checks


def lever_verdict(result: BenchmarkResult, analysis: Analysis, agent: str, scenario: str) -> str:
    checks = _lever_checks(result, analysis, agent, scenario)
    ok = all(passed for passed, _ in checks)
    scope = "" if scenario in LEVER_SCENARIOS else " (not one of its target's scenarios)"
    return (
        f"- **{agent}** on **{scenario}**{scope}: {_meets(ok)} its target (position MAE at least "
        f"{LEVER_POSITION_GAIN:.0%} below {result.reference}'s, payload MAE significantly "
        f"lower, peak force not significantly larger, {_WORDS[LEVER_COST]} significantly below "
        f"{' and '.join(TUNED_SCHEDULE_REFERENCES)}'s): "
        + "; ".join(text for _, text in checks)
        + "."
    )


def _lever_overall(result: BenchmarkResult, analysis: Analysis, agent: str) -> str:
    scenarios = [sc.name for sc in result.scenarios if sc.name in LEVER_SCENARIOS]
    failed = [
        s for s in scenarios if not all(ok for ok, _ in _lever_checks(result, analysis, agent, s))
    ]
    ok = bool(scenarios) and not failed and len(scenarios) == len(LEVER_SCENARIOS)
    missing = [s for s in LEVER_SCENARIOS if s not in scenarios]
    why = (f"; not met on {', '.join(failed)}" if failed else "") + (
        f"; not run on {', '.join(missing)}" if missing else ""
    )
    return (
        f"- **{agent}** overall: {_meets(ok)} its target on all of "
        f"{', '.join(LEVER_SCENARIOS)}{why}."
    )


#: The agents with a verdict of their own (by label).
AGENT_VERDICTS = {"tuning": tuning_verdict, "schedule": lever_verdict}


def named_agent_verdicts(result: BenchmarkResult, analysis: Analysis, agent: str) -> list[str]:
    """The lines of ``agent``'s own verdict, one per scenario (schedule: and overall)."""
    verdict = AGENT_VERDICTS[agent]
    lines = [verdict(result, analysis, agent, sc.name) for sc in result.scenarios]
    if agent == "schedule":
        lines.append(_lever_overall(result, analysis, agent))
    return lines


# Off the training distribution -------------------------------------------------------
def off_distribution_rule() -> str:
    """The rule, as the report states it."""
    metrics = " or ".join(_WORDS[m] for m in OFF_DISTRIBUTION_METRICS)
    return (
        "An agent **fails** a condition where it is significantly worse than the reference "
        f"(Holm-adjusted) on {metrics} by more than {OFF_DISTRIBUTION_TOLERANCE:.0%} (the "
        "mean paired difference over the seeds as a share of the reference's mean); "
        "otherwise it passes."
    )


def off_distribution_fails(verdict: str | None, relative: float | None) -> bool:
    """The rule for one metric: a significant loss larger than the tolerance."""
    return verdict == WORSE and relative is not None and relative > OFF_DISTRIBUTION_TOLERANCE


def _off_distribution_line(result, analysis, agent: str, scenario: str) -> str:
    ref = _Cell(result, analysis, agent, scenario, result.reference)
    failed = []
    for m in OFF_DISTRIBUTION_METRICS:
        rel = ref.relative(m)
        if off_distribution_fails(ref.verdict(m), None if rel is None else rel.mean):
            failed.append(_WORDS[m])
    outcome = f"FAILS ({', '.join(failed)})" if failed else "passes"
    details = "; ".join(ref.text(m) for m in OFF_DISTRIBUTION_METRICS)
    return f"- **{agent}** on **{scenario}**: {outcome}: {details}."


def off_distribution_verdicts(result: BenchmarkResult, analysis: Analysis) -> list[str]:
    """One line per (trained agent, condition); none without a reference or pairs."""
    if result.reference is None or not analysis.enough_pairs:
        return []
    agents = [s.label for s in result.specs if s.kind == "model"]
    return [
        _off_distribution_line(result, analysis, agent, sc.name)
        for agent in agents
        for sc in result.scenarios
    ]
