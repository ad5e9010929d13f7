"""The gain-schedule agent's first prior: ``python -m tools.lever_prior``.

The gain-schedule agent acts as a residual around an open-loop schedule of its
tunables (``prior=`` of the tuning envs, ``agents/hyperparams/sac.yml``). This tool
finds the schedule it acted around before the blend force limit, where
``tools.lever_ceiling``'s searches start (which now finds the agent's prior): one
``kick`` schedule of ``tools.lever_frontier`` (NSSTC over the
first agent step, then searched constant gains and a ``surface_blend`` schedule),
searched by the same cross-entropy method and score, but on the three target scenarios
at once (the mean of their scores, so a miss on any one is penalised), on search
seeds. It rounds the schedule as it prints it, runs the rounded one on validation
seeds (``VALIDATION_SEED_START`` onward, where the agents are chosen; the benchmark's
held-out seeds stay unseen), paired with NSSTC and with each scenario's best fixed
gains, and writes ``docs/LEVER_PRIOR.md`` with its ``prior:`` block.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from agents.scenarios import TUNE_SEED_START, VALIDATION_SEED_START
from agents.verdicts import LEVER_REWARD, LEVER_SCENARIOS
from tools.lever_frontier import (
    CONTROL_PERIOD,
    GAINS,
    KNOTS,
    METRICS,
    ROOT,
    Search,
    _adjusted,
    _result_rows,
    agent_gain_bounds,
    evaluate,
    search_jointly,
    table3_gains,
)
from tools.lever_frontier import PENALTY as FRONTIER_PENALTY

COMMAND = "python -m tools.lever_prior"
DOC = ROOT / "docs" / "LEVER_PRIOR.md"
CHANNEL = "kick"
#: A miss on any criterion costs this much per unit share, more than in the frontier's
#: searches: the prior is to meet the target's criteria on all three before it lowers
#: the cost.
PENALTY = 10.0
#: The fenced block of the page that holds the prior as ``sac.yml`` carries it.
FENCE = "```yaml"


def rounded(gains: np.ndarray, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The schedule as the page prints it: gains to three significant digits (kept in
    the agent's ranges), blends to two decimals."""
    gains = np.clip([float(f"{v:.3g}") for v in gains], *agent_gain_bounds())
    return gains, np.round(knots, 2)


def as_prior(gains: np.ndarray, knots: np.ndarray) -> dict:
    """A ``kick`` schedule as the tuning envs' ``prior=`` (without its scale): Table 3's
    gains and no blend at 0, then the gains held and the blend through the knots. At
    every agent step from the second on both give the same values: the prior's segment
    from :data:`CONTROL_PERIOD` to the second knot lies on the knots' first segment."""
    times = prior_times()
    values = {
        g: [float(t3), *[float(v)] * (len(times) - 1)]
        for g, t3, v in zip(GAINS, table3_gains(), gains)
    }
    values["surface_blend"] = prior_blend(knots)
    return {"times": times, "values": values}


def prior_times() -> list[float]:
    """The times of a prior made from a schedule: 0, the first agent step's end, then
    the blend's knots after the first."""
    if not CONTROL_PERIOD < KNOTS[1]:  # the prior's first segment lies in the knots' first
        raise ValueError(f"the agent step {CONTROL_PERIOD} s must end before {KNOTS[1]} s")
    return [0.0, CONTROL_PERIOD, *KNOTS[1:]]


def prior_blend(knots: np.ndarray) -> list[float]:
    """The ``surface_blend`` column of a prior made from a kick-form schedule's ``knots``
    at :func:`prior_times`: no blend over the first step, the knots' line at its end,
    then the knots (4 decimals)."""
    blend = [0.0, float(np.interp(CONTROL_PERIOD, KNOTS, knots)), *map(float, knots[1:])]
    return [round(b, 4) for b in blend]


def blend_knots(prior: dict) -> np.ndarray:
    """The blend ``knots`` a prior of :func:`prior_blend` holds: its blend at the knots
    after the first, and at 0 s the value on the line through its blend at
    :data:`CONTROL_PERIOD` and at the second knot (where :func:`prior_blend` took it
    from)."""
    times, blend_column = prior["times"], prior["values"]["surface_blend"]
    blend = np.interp(KNOTS[1:], times, blend_column)
    at_step = float(np.interp(CONTROL_PERIOD, times, blend_column))
    first = blend[0] + (at_step - blend[0]) * KNOTS[1] / (KNOTS[1] - CONTROL_PERIOD)
    return np.concatenate([[np.clip(first, 0.0, 1.0)], blend])


def schedule_of(prior: dict) -> tuple[np.ndarray, np.ndarray]:
    """The ``kick`` schedule ``(gains, knots)`` a ``prior=`` holds (the inverse of
    :func:`as_prior`): its gains from the second step on, its blend at the knots after
    the first, and at 0 s the value on the line through its blend at
    :data:`CONTROL_PERIOD` and at the second knot (where :func:`as_prior` took it from)."""
    gains = np.array([prior["values"][g][1] for g in GAINS], dtype=float)
    return gains, blend_knots(prior)


def _flow(values) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"


def prior_block(prior: dict) -> list[str]:
    """The ``prior:`` block as ``sac.yml`` carries it, fenced."""
    lines = [FENCE, "prior:", f"  times: {_flow(prior['times'])}", "  values:"]
    lines += [f"    {name}: {_flow(v)}" for name, v in prior["values"].items()]
    return [*lines, "```"]


def page_prior(text: str) -> dict:
    """The prior a page holds (its fenced block), as ``sac.yml``'s ``prior`` without scale."""
    import yaml

    block = text.split(FENCE, 1)[1].split("```", 1)[0]
    return yaml.safe_load(block)["prior"]


def page(results: dict, found: tuple, s: Search, seconds: float) -> str:
    p = _adjusted({CHANNEL: results})[CHANNEL]
    tests = sum(len(p[sc]) for sc in p)
    population, elites, iterations = s.shape(CHANNEL)
    gains, knots = found
    prior = as_prior(gains, knots)
    lines = [
        "# The gain-schedule agent's first prior",
        "",
        f"Generated by `{COMMAND}` in {seconds:.0f} s; do not edit by hand.",
        "",
        "The gain-schedule agent acts as a residual around an open-loop schedule of its "
        "tunables (`prior=` of the tuning envs). This page finds the one it acted around "
        "in agents/zoo/NOTES.md items 11 to 14, where LEVER_CEILING.md's searches start "
        "(since item 15 the agent acts around that page's last schedule): one schedule "
        "of the `kick` form of "
        "[LEVER_FRONTIER.md](LEVER_FRONTIER.md) (NSSTC over the first "
        f"{CONTROL_PERIOD * 1000:.0f} ms, then constant gains and a `surface_blend` "
        "schedule), searched as that page searches each scenario "
        f"({iterations} rounds of {population} candidates, {elites} elites, the same "
        f"score on the `{LEVER_REWARD}` cost, but a miss of a criterion penalised at "
        f"{s.penalty:g} per unit share rather than {FRONTIER_PENALTY:g}), on "
        f"{', '.join(LEVER_SCENARIOS)} at once: the mean of their scores, so a miss on any "
        "one is penalised. Search seeds from "
        f"{TUNE_SEED_START} ({s.search_seeds} per candidate on the paper cases, "
        f"{s.mismatch_search_seeds} on mismatch). The schedule as printed here (rounded) "
        f"is then run on {s.eval_seeds} validation seeds per scenario from "
        f"{VALIDATION_SEED_START}, where the agents are chosen; the benchmark's held-out "
        "seeds stay unseen.",
        "",
        "Each change is the paired mean difference over the reference's mean, with its "
        "seeded bootstrap 95% interval; p: two-sided Wilcoxon signed-rank test, "
        f"Holm-corrected over the {tests} tests of this page. The `{LEVER_REWARD}` cost is "
        "against the best fixed gains (`nsstc-tuned-schedule`), the other columns against "
        "NSSTC; the last column applies all four of the target's criteria:",
        "",
        "| scenario | position MAE | p | payload MAE | p | peak force | p "
        f"| {LEVER_REWARD} cost vs best fixed gains | p | meets the target |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *_result_rows(results, p, METRICS),
        "",
        "The schedule (the gains from the second step on, then `surface_blend` at each "
        "knot; the first step has no blend, so the value at 0 s only shapes the blend at "
        f"{CONTROL_PERIOD:g} s):",
        "",
        "| " + " | ".join(GAINS) + " | " + " | ".join(f"{k:g} s" for k in KNOTS) + " |",
        "|---|" + "---|" * (len(GAINS) + len(KNOTS) - 1),
        "| " + " | ".join([f"{v:g}" for v in gains] + [f"{v:g}" for v in knots]) + " |",
        "",
        "As the tuning envs' `prior=` (without the residual's scale; tools.lever_ceiling "
        "reads it from here):",
        "",
        *prior_block(prior),
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    p.add_argument("--iterations", type=int, default=None, help="rounds of the search")
    p.add_argument("--eval-seeds", type=int, default=Search.eval_seeds)
    p.add_argument(
        "--penalty", type=float, default=PENALTY, help="per unit share of a missed criterion"
    )
    p.add_argument("--doc", type=Path, default=DOC)
    args = p.parse_args(argv)
    rounds = {} if args.iterations is None else {"full_iterations": args.iterations}
    s = Search(eval_seeds=args.eval_seeds, penalty=args.penalty, **rounds)
    start = time.perf_counter()
    found = rounded(*search_jointly(LEVER_SCENARIOS, s, CHANNEL))
    print(f"searched ({time.perf_counter() - start:.0f} s)", flush=True)
    results = {
        sc: evaluate(sc, found, s, CHANNEL, seed_start=VALIDATION_SEED_START)
        for sc in LEVER_SCENARIOS
    }
    args.doc.write_text(page(results, found, s, time.perf_counter() - start))
    print(f"wrote {args.doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
