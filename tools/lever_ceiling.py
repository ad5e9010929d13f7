"""How far the gain-schedule channel moves the position error: ``python -m tools.lever_ceiling``.

The gain-schedule agent's target asks, on each of paper-zero, paper-nonzero and
mismatch, for a position MAE at least 20 % below NSSTC's at a payload MAE significantly
lower and a peak force not significantly larger. ``tools.lever_frontier`` searches
open-loop schedules of constant gains per scenario and ``tools.lever_prior`` one
schedule for all three. This tool widens the family and asks how far the position error
can go under those constraints: each of the six gains piecewise linear through
:data:`GAIN_KNOTS`, ``surface_blend`` through the frontier's knots, NSSTC alone over the
first agent step (the ``kick`` form, so the initial force kick is NSSTC's). It searches
each scenario on its own by the frontier's cross-entropy method, started from
``tools.lever_prior``'s schedule, scored by the position change with the frontier's
penalties for a payload MAE not 2 % below NSSTC's or a peak above it (the positioning
cost against the best fixed gains, the target's fourth criterion, is left out: the
question is the position error's reach). What a search finds is what the family reaches
as far as the search goes, not a bound. The family is narrower in time than a policy
that picks its gains every step.

Then it searches one schedule for all the scenarios at once, under NSSTC's blend force
limit (``SurfaceParams.blend_force_limit``), from the first scenario's schedule and by
the worst of their scores, and refines it on the target's fourth criterion: by the worst
of the scenarios' positioning costs over their best fixed gains' under the limit, each
held to the position cut the schedule gave it (at most the target's with its margin).
That schedule is the gain-schedule
agent's prior, and the page ends with it as the ``prior:`` block of
``agents/hyperparams/sac.yml``.

The page runs NSSTC, ``tools.lever_prior``'s schedule and the schedules found on
validation seeds (``VALIDATION_SEED_START`` onward; the benchmark's held-out seeds stay
unseen), and splits their position MAE over time windows to show where each cut lies.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from itertools import pairwise
from pathlib import Path

import numpy as np

from agents.scenarios import TUNE_SEED_START, VALIDATION_SEED_START
from agents.verdicts import LEVER_POSITION_GAIN, LEVER_SCENARIOS, percent_text
from crane_gym.metrics import episode_metrics
from tools.lever_frontier import (
    CONTROL_PERIOD,
    CRITERIA,
    GAINS,
    KNOTS,
    LEVER_COST,
    PAYLOAD_MARGIN,
    POSITION_MARGIN,
    ROOT,
    ScheduleRunner,
    _adjusted,
    _full_score,
    _meets,
    _nsstc_start,
    _paired,
    _score,
    agent_gain_bounds,
    cross_entropy,
    figure_row,
    save_figure,
    set_rows,
    table3_gains,
    tuned_schedule,
    unit_gains,
)
from tools.lever_prior import DOC as PRIOR_DOC
from tools.lever_prior import (
    PENALTY,
    blend_knots,
    page_prior,
    prior_blend,
    prior_block,
    prior_times,
    schedule_of,
)

COMMAND = "python -m tools.lever_ceiling"
DOC = ROOT / "docs" / "LEVER_CEILING.md"
FIGURE = ROOT / "docs" / "figures" / "lever_ceiling.png"
#: Times [s] each gain is piecewise linear through (it holds its last value after 4 s).
GAIN_KNOTS = (0.25, 1.5, 4.0)
#: Edges [s] of the time windows the page splits the position MAE into (10 s episodes).
WINDOWS = (0.0, 1.0, 2.0, 3.0, 5.0, 10.0)
#: The page counts the part of a cut after this time [s] as late.
LATE = 3.0
ROWS = ("NSSTC", "the prior", "this page's schedule")
#: The row of the one schedule for all three scenarios under the blend force limit.
JOINT = "one schedule for all three, limited"
#: NSSTC's keywords for it (``SurfaceParams.blend_force_limit``).
LIMIT = {"blend_force_limit": True}
#: The best fixed gains under the limit (``nsstc-tuned-schedule-limited``), the
#: refinement's yardstick.
LIMITED_SPACE = "schedule-limited"
#: The refinement's penalty per unit share of a missed constraint: its start sits on the
#: constraints, so a miss must cost more than the share of the cost it could buy.
REFINE_PENALTY = 30.0


@dataclass(frozen=True)
class Ceiling:
    population: int = 32
    elites: int = 8
    iterations: int = 40
    joint_iterations: int = 30  # the joint search's rounds: each runs all the scenarios
    search_seeds: int = 12  # per candidate, paper cases: their payload sway varies by seed
    mismatch_search_seeds: int = 32  # a plant per seed: sway and peak vary much between plants
    eval_seeds: int = 100
    seed: int = 0
    penalty: float = PENALTY  # per unit share by which a candidate misses a constraint
    gain_spread: float = 0.15  # the first round's spread around the prior, unit cube
    blend_spread: float = 0.2
    refine_iterations: int = 30  # the joint schedule's refinement on the fourth criterion
    refine_spread: float = 0.5  # its first round's spread, a share of the two above


def prior_schedule() -> tuple[np.ndarray, np.ndarray]:
    """docs/LEVER_PRIOR.md's schedule (where the searches start) as ``(gains, knots)``."""
    return schedule_of(page_prior(PRIOR_DOC.read_text()))


class _Space:
    """Candidates as points of the unit cube: the six gains at each of :data:`GAIN_KNOTS`
    (on the agent's ranges), then the blend at each of :data:`KNOTS`; the first round
    samples around ``start`` (``(gains (6, len(GAIN_KNOTS)), knots)``)."""

    def __init__(self, c: Ceiling, start):
        self.low, self.high = agent_gain_bounds()
        gains, knots = start
        unit = unit_gains(np.asarray(gains).T).T  # (6, len(GAIN_KNOTS)), each knot's column
        self.mean = np.concatenate([unit.ravel(), knots])
        self.spread = np.concatenate(
            [np.full(unit.size, c.gain_spread), np.full(len(KNOTS), c.blend_spread)]
        )

    def split(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(gains (n, 6, len(GAIN_KNOTS)), knots (n, len(KNOTS)))`` of ``(n, dim)`` points."""
        size = len(GAINS) * len(GAIN_KNOTS)
        unit = points[:, :size].reshape(-1, len(GAINS), len(GAIN_KNOTS))
        return self.low[:, None] + unit * (self.high - self.low)[:, None], points[:, size:]


def _as_varying(gains: np.ndarray) -> np.ndarray:
    """Constant gains ``(6,)`` as the family's ``(6, len(GAIN_KNOTS))``."""
    return np.repeat(np.asarray(gains, float)[:, None], len(GAIN_KNOTS), axis=1)


def _batch(sets, n: int, n_refs: int = 1):
    """``(gains, knots, nsstc_start)`` of one block of ``n`` rows per ``(gains, knots)``
    set; the first ``n_refs`` sets are references (NSSTC first) run as they are, the
    others start as NSSTC (the kick form)."""
    gains, knots = set_rows(sets, n)
    start = _nsstc_start("kick", n_refs * n, (len(sets) - n_refs) * n)
    return gains, knots, start


def nsstc_set() -> tuple[np.ndarray, np.ndarray]:
    return _as_varying(table3_gains()), np.zeros(len(KNOTS))


def limited_set(scenario: str) -> tuple[np.ndarray, np.ndarray]:
    """``scenario``'s best fixed gains under the limit in the family's form."""
    gains, knots = tuned_schedule(scenario, LIMITED_SPACE)
    return _as_varying(gains), knots


class _Scorer:
    """Scores candidates on one scenario's search seeds against NSSTC in the same batch:
    the position change, with penalties for a miss of the payload or peak constraint."""

    def __init__(self, scenario: str, c: Ceiling, controller_kwargs=None, references=None):
        self.references = [nsstc_set()] if references is None else references
        self.n = c.mismatch_search_seeds if scenario == "mismatch" else c.search_seeds
        blocks = c.population + len(self.references)
        self.seeds = np.tile(TUNE_SEED_START + np.arange(self.n), blocks)
        self.penalty = c.penalty
        self.runner = ScheduleRunner(scenario, blocks * self.n, controller_kwargs)

    def means(self, gains, knots) -> dict[str, np.ndarray]:
        """Each metric's mean over the seeds, one per set: the references, then the
        candidates."""
        sets = [*self.references, *zip(gains, knots)]
        g, k, start = _batch(sets, self.n, len(self.references))
        values = self.runner.metrics(k, self.seeds, g, start, GAIN_KNOTS)
        return {m: v.reshape(-1, self.n).mean(axis=1) for m, v in values.items()}

    def relative(self, means) -> dict[str, np.ndarray]:
        n_refs = len(self.references)
        return {m: means[m][n_refs:] / means[m][0] - 1.0 for m in CRITERIA}

    def __call__(self, gains, knots) -> np.ndarray:
        return _score(self.relative(self.means(gains, knots)), self.penalty)

    def close(self) -> None:
        self.runner.close()


class _CostScorer(_Scorer):
    """Scores candidates on one scenario's search seeds under the limit by the target's
    fourth criterion: the positioning cost's change over the limited fixed gains' (run
    in the same batch), with penalties for a position cut short of ``start``'s there
    (:meth:`hold`), a payload not ``PAYLOAD_MARGIN`` below NSSTC's or a peak above
    NSSTC's."""

    def __init__(self, scenario: str, c: Ceiling, start):
        super().__init__(scenario, c, LIMIT, [nsstc_set(), limited_set(scenario)])
        self.penalty = REFINE_PENALTY
        self.position_cut = LEVER_POSITION_GAIN + POSITION_MARGIN
        try:
            self.hold(start, c.population)
        except BaseException:
            self.close()
            raise

    def hold(self, start, population: int) -> None:
        """Keep the position cut ``start`` gives here (at most the target's with its
        margin)."""
        gains, knots = (np.repeat(np.asarray(x)[None], population, axis=0) for x in start)
        cut = -self.relative(self.means(gains, knots))["mae_position"][0]
        self.position_cut = min(float(cut), self.position_cut)

    def __call__(self, gains, knots) -> np.ndarray:
        means = self.means(gains, knots)
        n_refs = len(self.references)
        cost = means[LEVER_COST][n_refs:] / means[LEVER_COST][1] - 1.0
        return _full_score(self.relative(means), cost, self.penalty, self.position_cut)


def _worst_case(make_scorer, scenarios, space: _Space, c: Ceiling, iterations: int):
    """The cross-entropy search's best ``(gains, knots)`` by the worst of the scores of
    ``make_scorer(scenario)`` over ``scenarios`` (their batches are closed after it)."""
    scorers = []
    try:
        for scenario in scenarios:
            scorers.append(make_scorer(scenario))

        def score(points):
            gains, knots = space.split(points)
            return np.max([scorer(gains, knots) for scorer in scorers], axis=0)

        shape = (c.population, c.elites, iterations)
        best = cross_entropy(score, space.mean, space.spread, shape, c.seed, include_start=True)
    finally:
        for scorer in scorers:
            scorer.close()
    gains, knots = space.split(best[None])
    return gains[0], knots[0]


def search(scenarios, c: Ceiling, start, controller_kwargs=None) -> tuple[np.ndarray, np.ndarray]:
    """The best ``(gains, knots)`` of the family on the search seeds of ``scenarios``,
    started from ``start``: by the worst of their scores, so one schedule must keep every
    scenario's constraints while it cuts the smallest of their position errors."""

    def make_scorer(scenario):
        return _Scorer(scenario, c, controller_kwargs)

    return _worst_case(make_scorer, scenarios, _Space(c, start), c, c.iterations)


def refine(scenarios, c: Ceiling, start) -> tuple[np.ndarray, np.ndarray]:
    """``start`` (a schedule of the family under the limit) refined on the search seeds
    of ``scenarios`` by the worst of their positioning costs over their limited fixed
    gains', each scenario held to ``start``'s position cut there (at most the target's
    with its margin) and to the payload and peak constraints."""

    def make_scorer(scenario):
        return _CostScorer(scenario, c, start)

    share = c.refine_spread
    narrow = replace(c, gain_spread=c.gain_spread * share, blend_spread=c.blend_spread * share)
    return _worst_case(make_scorer, scenarios, _Space(narrow, start), c, c.refine_iterations)


def printed(gains: np.ndarray, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A schedule as the page's schedule table shows it (:func:`_schedule_lines`), so
    that a search started from a schedule of the page starts where the page says."""
    gains = np.array([[float(_gain_text(v)) for v in row] for row in gains])
    return gains, np.array([float(_blend_text(v)) for v in knots])


def _gain_text(value: float) -> str:
    return f"{value:.3g}"


def _blend_text(value: float) -> str:
    return f"{value:.2f}"


def rounded(gains: np.ndarray, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A schedule of the family as the page prints it: gains to three significant
    digits (kept in the agent's ranges), blends to two decimals."""
    low, high = agent_gain_bounds()
    gains = np.array([[float(_gain_text(v)) for v in row] for row in gains])
    return np.clip(gains, low[:, None], high[:, None]), np.round(knots, 2)


def family_prior(gains: np.ndarray, knots: np.ndarray) -> dict:
    """A schedule of the family as the tuning envs' ``prior=`` (without its scale):
    Table 3's gains and no blend at 0 s, then at each of the prior's times the gains
    and the blend the family gives there. Between two of those times both are linear
    (the times hold :data:`GAIN_KNOTS` and the blend's knots after the first), so at
    every agent step the prior gives the family's values."""
    times = prior_times()
    if not set(GAIN_KNOTS) <= set(times):
        raise ValueError(f"the prior's times {times} must hold the gain knots {GAIN_KNOTS}")
    values = {
        g: [float(t3), *(float(f"{np.interp(t, GAIN_KNOTS, row):.6g}") for t in times[1:])]
        for g, t3, row in zip(GAINS, table3_gains(), gains)
    }
    values["surface_blend"] = prior_blend(knots)
    return {"times": times, "values": values}


def family_schedule(prior: dict) -> tuple[np.ndarray, np.ndarray]:
    """The ``(gains, knots)`` of the family a ``prior=`` of :func:`family_prior` holds
    (the blend at 0 s, which a kick-form episode never applies, as
    :func:`tools.lever_prior.blend_knots` gives it)."""
    times, values = prior["times"], prior["values"]
    gains = np.array([np.interp(GAIN_KNOTS, times, values[g]) for g in GAINS])
    return gains, blend_knots(prior)


def page_schedule(text: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The joint schedule the page holds (its ``prior:`` block), as ``(gains, knots)``."""
    return family_schedule(page_prior(DOC.read_text() if text is None else text))


def window_parts(traj, edges=WINDOWS) -> np.ndarray:
    """The position MAE of ``traj`` split over the time windows between ``edges``: each
    part sums ``|x - x_d|`` over the window's samples divided by all samples, so the
    parts of windows that cover the episode sum to its MAE."""
    error = np.abs(traj.position_error)
    window = np.digitize(traj.t, edges[1:-1])
    return np.bincount(window, weights=error, minlength=len(edges) - 1) / error.size


def _record(scenario: str, sets, n: int, nsstc_first: bool, controller_kwargs=None):
    """The batch record of each ``(gains, knots)`` of ``sets`` on the ``n`` validation
    seeds; every set starts as NSSTC (the kick form), the first one is NSSTC itself if
    ``nsstc_first``."""
    runner = ScheduleRunner(scenario, len(sets) * n, controller_kwargs)
    try:
        return runner.run(*_validation_batch(sets, n, int(nsstc_first)), GAIN_KNOTS)
    finally:
        runner.close()


def _validation_batch(sets, n: int, n_refs: int):
    """``(knots, seeds, gains, nsstc_start)`` of :func:`_batch` on the ``n`` validation
    seeds, the runner's order."""
    gains, knots, start = _batch(sets, n, n_refs)
    return knots, np.tile(VALIDATION_SEED_START + np.arange(n), len(sets)), gains, start


def evaluate(scenario: str, found, c: Ceiling, joint=None) -> dict:
    """NSSTC, the prior, ``found`` and (if given) ``joint`` under the blend force limit
    on the validation seeds: the paired cells of each against NSSTC, each's mean window
    parts, and each's mean distance to the target on the record's time grid (for the
    figure). NSSTC, which never blends, is the same episode with the limit or without."""
    n = c.eval_seeds
    gains, knots = prior_schedule()
    records = [_record(scenario, [nsstc_set(), (_as_varying(gains), knots), found], n, True)]
    rows = list(ROWS)
    if joint is not None:
        records.append(_record(scenario, [joint], n, False, LIMIT))
        rows.append(JOINT)
    trajectories = [r.trajectory(i) for r in records for i in range(r.num_runs)]
    metrics = [_criteria(tr) for tr in trajectories]
    parts = np.array([window_parts(tr) for tr in trajectories]).reshape(len(rows), n, -1)
    values = {m: np.array([r[m] for r in metrics]).reshape(len(rows), n) for m in CRITERIA}
    cells = {
        row: {m: _paired(values[m][j], values[m][0], c.seed) for m in CRITERIA}
        for j, row in enumerate(rows[1:], start=1)
    }
    if joint is not None:
        cells[JOINT][LEVER_COST] = _cost_cell(scenario, joint, c)
    curves = np.concatenate([_error_curves(r) for r in records]).reshape(len(rows), n, -1)
    return {
        "cells": cells,
        "windows": dict(zip(rows, parts.mean(axis=1))),
        "t": records[0].t,
        "curves": dict(zip(rows, np.nanmean(curves, axis=1))),
    }


def _cost_cell(scenario: str, joint, c: Ceiling) -> dict:
    """``joint``'s positioning cost against the limited fixed gains' on the validation
    seeds, paired (each priced against NSSTC's episode on the same seed)."""
    n = c.eval_seeds
    sets = [nsstc_set(), limited_set(scenario), joint]
    runner = ScheduleRunner(scenario, len(sets) * n, LIMIT)
    try:
        cost = runner.metrics(*_validation_batch(sets, n, 2), GAIN_KNOTS)[LEVER_COST]
    finally:
        runner.close()
    return _paired(cost[2 * n :], cost[n : 2 * n], c.seed)


def _error_curves(record) -> np.ndarray:
    """``|x - target|`` of every run on the record's time grid (NaN after a stop)."""
    target = np.broadcast_to(record.target, (record.num_runs,))[:, None]
    return np.abs(record.state[:, :, 0] - target)


def _criteria(traj) -> dict[str, float]:
    metrics = episode_metrics(traj)
    return {m: metrics[m] for m in CRITERIA}


def _late_share(windows: dict[str, np.ndarray], row: str) -> float | None:
    """The share of ``row``'s cut in the position MAE (against NSSTC's) that lies after
    :data:`LATE`; ``None`` unless ``row`` cuts it in every window (a share of a net cut
    with gains and losses in different windows says little)."""
    cut = windows["NSSTC"] - windows[row]
    if np.any(cut < 0) or cut.sum() <= 0:
        return None
    return float(cut[np.asarray(WINDOWS[:-1]) >= LATE].sum() / cut.sum())


def _result_lines(results: dict, p: dict) -> list[str]:
    lines = []
    for sc, result in results.items():
        for row, cells in result["cells"].items():
            text = [sc, row]
            for m in (*CRITERIA, LEVER_COST):
                if m in cells:
                    text += [percent_text(cells[m]["relative"]), f"{p[row][sc][m]:.2g}"]
                else:
                    text += ["-", "-"]
            text.append("yes" if _meets(cells, p[row][sc]) else "no")
            lines.append("| " + " | ".join(text) + " |")
    return lines


def _window_lines(results: dict) -> list[str]:
    spans = [f"{a:g}-{b:g} s" for a, b in pairwise(WINDOWS)]
    lines = [
        "| scenario | schedule | position MAE | " + " | ".join(spans) + " |",
        "|---|---|---|" + "---|" * len(spans),
    ]
    for sc, result in results.items():
        for row, parts in result["windows"].items():
            cells = " | ".join(f"{v:.4f}" for v in parts)
            lines.append(f"| {sc} | {row} | {parts.sum():.4f} | {cells} |")
    return lines


def _late_text(results: dict) -> str:
    def share(windows, row):
        value = _late_share(windows, row)
        return "not a cut in every window" if value is None else f"{value:.0%}"

    return "; ".join(
        f"{sc}: the prior's {share(r['windows'], ROWS[1])}, this page's schedule's "
        f"{share(r['windows'], ROWS[2])}"
        for sc, r in results.items()
    )


def _schedule_lines(found: dict) -> list[str]:
    """One row per gain and knot, one column per scenario."""
    names = [f"{g} at {k:g} s" for g in GAINS for k in GAIN_KNOTS]
    names += [f"surface_blend at {k:g} s" for k in KNOTS]
    columns = [
        [_gain_text(v) for v in gains.ravel()] + [_blend_text(v) for v in knots]
        for gains, knots in found.values()
    ]
    lines = ["| tunable | " + " | ".join(found) + " |", "|---|" + "---|" * len(found)]
    for i, name in enumerate(names):
        lines.append(f"| {name} | " + " | ".join(col[i] for col in columns) + " |")
    return lines


def page(results: dict, found: dict, joint, c: Ceiling, seconds: float) -> str:
    rows = list(next(iter(results.values()))["cells"])
    p = _adjusted({row: {sc: results[sc]["cells"][row] for sc in results} for row in rows})
    tests = sum(len(cells) for row in p.values() for cells in row.values())
    first = next(iter(found))
    lines = [
        "# How far the gain-schedule channel moves the position error",
        "",
        f"Generated by `{COMMAND}` in {seconds:.0f} s; do not edit by hand.",
        "",
        "The gain-schedule agent's target asks, on each scenario below, for a position MAE "
        f"at least {LEVER_POSITION_GAIN:.0%} below NSSTC's at a payload MAE significantly "
        "lower and a peak force not significantly larger. The prior of "
        '[LEVER_PRIOR.md](LEVER_PRIOR.md) ("the prior" below) is one open-loop '
        "schedule for all three scenarios, with constant gains; "
        "[LEVER_FRONTIER.md](LEVER_FRONTIER.md) searches "
        "such schedules per scenario. This page widens the family and searches each "
        "scenario on its own: each of the six gains piecewise linear through "
        f"{', '.join(f'{k:g}' for k in GAIN_KNOTS)} s (inside the agent's ranges), "
        "`surface_blend` through the frontier's knots, and NSSTC alone over the first "
        f"{CONTROL_PERIOD * 1000:.0f} ms agent step, so the initial force kick is NSSTC's. "
        f"The cross-entropy search ({c.iterations} rounds of {c.population} candidates, "
        f"{c.elites} elites) starts from the prior and scores the position change alone, "
        f"with penalties ({c.penalty:g} per unit share) for a payload MAE above "
        f"{1 - PAYLOAD_MARGIN:.0%} of NSSTC's or any peak above NSSTC's, on search seeds "
        f"from {TUNE_SEED_START} ({c.search_seeds} per candidate on the paper cases, "
        f"{c.mismatch_search_seeds} on mismatch). The positioning cost against the best "
        "fixed gains, the target's fourth criterion, is not scored: the question is how "
        "far the position error can go under the other three. What the search finds is what "
        "this family reaches as far as the search goes, not a bound: the family is narrower "
        "in time than a policy that picks its gains every step, and wider in amplitude than "
        "the gain-schedule agent, whose residual moves each tunable by a fraction of its "
        "range around its prior.",
        "",
        f"Last, one schedule for {', '.join(found)} at once ({JOINT}): NSSTC with its blend "
        "force limit (`blend_force_limit` of `baselines.params.SurfaceParams`: the blend "
        "is held back wherever it would raise the commanded force above the larger of the "
        "episode's peak so far and the force without any blend, so a fast surface early "
        "in a move cannot add to the force peak on a start that is already moving), "
        f"searched as above but in {c.joint_iterations} rounds, from {first}'s schedule (as "
        "the last table prints it), and by the worst of the scenarios' "
        "scores, so the one schedule must keep every scenario's constraints. That "
        "schedule is then refined on the target's fourth criterion, in "
        f"{c.refine_iterations} rounds from it (the first round's spread "
        f"{c.refine_spread:g} of the search's): by the worst of the scenarios' positioning "
        "costs (the agent's reward) over those of the scenario's best fixed gains under "
        "the limit (`nsstc-tuned-schedule-limited`, TUNING_LEVER_LIMITED.md), run in the "
        "same batch, with penalties "
        f"({REFINE_PENALTY:g} per unit share) for a position cut short of the one the "
        "schedule gave there before the refinement (at most "
        f"{LEVER_POSITION_GAIN + POSITION_MARGIN:.0%}), for the payload and for the peak "
        "as above. It is the gain-schedule agent's prior (the last section).",
        "",
        f"NSSTC, the prior and the schedules found then run on {c.eval_seeds} "
        f"validation seeds per scenario from {VALIDATION_SEED_START}. Each change is the "
        "paired mean difference over NSSTC's mean, with its seeded bootstrap 95% "
        "interval; p: two-sided Wilcoxon signed-rank test, Holm-corrected over the "
        f"{tests} tests of this page (the prior's rows rerun LEVER_PRIOR.md's validation "
        "episodes, Holm-corrected there over another family). The positioning cost of the "
        "joint schedule is held against that of the limited fixed gains (the change over "
        "their mean). The last column applies the target's first three criteria against "
        "NSSTC and, where the cost is shown, its fourth against the limited fixed gains "
        "(the agent's target also asks it to beat `nsstc-tuned-schedule`, tuned without "
        "the limit, which this page does not run):",
        "",
        "| scenario | schedule | position MAE | p | payload MAE | p | peak force | p "
        "| positioning cost vs the limited fixed gains | p | meets the target |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *_result_lines(results, p),
        "",
        "## Where the position error lies",
        "",
        "The position MAE [m] split over time windows: each part sums the error's samples "
        "in its window over all of the episode's samples, so the parts sum to the MAE "
        "(means over the same validation seeds). The share of each cut against NSSTC that "
        f"lies after {LATE:g} s: {_late_text(results)}.",
        "",
        *_window_lines(results),
        "",
        f"![mean position error](figures/{FIGURE.name})",
        "",
        "## The schedules found",
        "",
        *_schedule_lines({**found, JOINT: joint}),
        "",
        "## The agent's prior",
        "",
        f"The last column above ({JOINT}) as the tuning envs' `prior=`, with "
        f"`controller_kwargs: {{blend_force_limit: true}}` beside it "
        "(agents/hyperparams/sac.yml carries both, with the residual's scale; a test pins "
        "them equal):",
        "",
        *prior_block(family_prior(*joint)),
        "",
    ]
    return "\n".join(lines)


def plot(results: dict, figure: Path = FIGURE) -> None:
    fig, axes = figure_row(len(results))
    for ax, (sc, result) in zip(axes, results.items()):
        for row, curve in result["curves"].items():
            ax.plot(result["t"], curve, label=row)
        ax.set_title(sc)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("mean |x - x_d| [m]")
    save_figure(fig, axes, figure)


def searches(scenarios, c: Ceiling) -> tuple[dict, tuple]:
    """Each scenario's schedule and the joint one under the limit (from the first
    scenario's), in worker processes: the searches are deterministic, so the result is
    the same as one after another."""
    gains, knots = prior_schedule()
    start = (_as_varying(gains), knots)
    joint_search = replace(c, iterations=c.joint_iterations)
    workers = min(len(scenarios) + 1, os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        each = {sc: pool.submit(search, [sc], c, start) for sc in scenarios}
        first = printed(*each[scenarios[0]].result())
        joint = pool.submit(search, scenarios, joint_search, first, LIMIT)
        return {sc: f.result() for sc, f in each.items()}, rounded(*joint.result())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    p.add_argument("--iterations", type=int, default=Ceiling.iterations)
    p.add_argument("--eval-seeds", type=int, default=Ceiling.eval_seeds)
    p.add_argument("--scenarios", nargs="+", default=list(LEVER_SCENARIOS))
    p.add_argument("--doc", type=Path, default=DOC)
    args = p.parse_args(argv)
    c = Ceiling(iterations=args.iterations, eval_seeds=args.eval_seeds)
    start = time.perf_counter()
    found, joint = searches(args.scenarios, c)
    print(f"searched them ({time.perf_counter() - start:.0f} s)", flush=True)
    joint = rounded(*refine(args.scenarios, c, joint))
    print(f"refined the joint schedule ({time.perf_counter() - start:.0f} s)", flush=True)
    results = {}
    for sc in args.scenarios:
        results[sc] = evaluate(sc, found[sc], c, joint)
        for row in (ROWS[2], JOINT):
            cells = results[sc]["cells"][row]
            changes = ", ".join(f"{m} {cells[m]['relative'].mean:+.2%}" for m in CRITERIA)
            print(f"{sc}, {row}: {changes}", flush=True)
    plot(results, args.doc.parent / "figures" / FIGURE.name)
    args.doc.write_text(page(results, found, joint, c, time.perf_counter() - start))
    print(f"wrote {args.doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
