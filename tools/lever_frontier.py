"""What the gain-schedule lever can reach without learning: ``python -m tools.lever_frontier``.

The gain-schedule agent's target (``agents.verdicts``) asks for a position MAE at
least 20 % below Table 3's NSSTC, a lower payload MAE and no larger peak force, on
``paper-zero``, ``paper-nonzero`` and ``mismatch``, and a cost on its own reward
(``agents.verdicts.LEVER_REWARD``) below the best fixed gains'
(``nsstc-tuned-schedule``). Whether a failed target is the learner's shortfall or the
channel's limit is a question about the channel, so this tool searches the channel
directly, per scenario, by the cross-entropy method on search
seeds (``TUNE_SEED_START`` onward), in three forms:

* ``blend``: an open-loop schedule of ``surface_blend`` (piecewise linear in time
  through :data:`KNOTS`), the other gains at Table 3's; scored by the position MAE
  with penalties for a payload MAE above ``1 - PAYLOAD_MARGIN`` of NSSTC's or any
  peak force above NSSTC's (means over the search seeds);
* ``full``: the agent's whole channel held open-loop: the six gains at searched
  constants inside the agent's ranges (``ranges="safe"``) and the same
  ``surface_blend`` schedule; scored by the agent's cost over the best fixed gains',
  with penalties for missing any of the three criteria against NSSTC;
* ``kick``: ``full`` that starts as NSSTC: over the first agent step Table 3's gains
  and no blend, so the initial force kick, which sets the peak on a step from rest, is
  NSSTC's; the searched constants and schedule from the second step on. The agent can
  act so (it picks its gains every step); a schedule with one set of gains cannot.

The best of each search is then run on the benchmark's held-out seeds, paired with
NSSTC (and, for ``full`` and ``kick``, with the best fixed gains), and written to
``docs/LEVER_FRONTIER.md`` with its figure. :func:`search_jointly` searches one schedule
for several scenarios at once (``tools.lever_prior``, where ``tools.lever_ceiling``'s
searches start).

What it shows is what one searched schedule reaches, not a bound: a search that finds
no schedule meeting the criteria does not show that none exists; and a schedule tuned
for one scenario may do what one policy trained over many starts, targets and plants
does not (and the reverse: an open-loop schedule cannot see the plant).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import crane_gym  # noqa: F401  (registers the ids)
from agents.benchmark import TUNED_DIR
from agents.results import BETTER, WORSE, verdict_of
from agents.scenarios import BENCHMARK_SEED_START, TUNE_SEED_START
from agents.stats import holm, paired_relative_difference, signed_rank_test
from agents.tuning.presets import load_preset
from agents.verdicts import (
    LEVER_COST,
    LEVER_POSITION_GAIN,
    LEVER_REWARD,
    LEVER_SCENARIOS,
    percent_text,
)
from baselines.nsstc import NSSTC
from baselines.params import NSSTCParams
from crane_gym.costs import cost_metrics, episode_cost, excess_metrics
from crane_gym.envs.features import TuningSpec
from crane_gym.recording import run_batch

COMMAND = "python -m tools.lever_frontier"
ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "LEVER_FRONTIER.md"
FIGURE = ROOT / "docs" / "figures" / "lever_frontier.png"
ENV_ID = "DPCraneGainSchedule-v0"
#: Times [s] of the schedule's knots; it holds the last value after the last knot.
KNOTS = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0)
#: The shipped gain-schedule agent's step (agents/hyperparams/sac.yml; a test pins it):
#: a schedule holds each value for as long as the agent holds its action.
CONTROL_PERIOD = 0.25
GAINS = ("theta", "gamma", "lambda1", "lambda2", "lambda3", "lambda4")
TUNABLES = (*GAINS, "surface_blend")
CRITERIA = ("mae_position", "mae_payload", "peak_force")
METRICS = (*CRITERIA, LEVER_COST)
CHANNELS = ("blend", "full", "kick")
#: The channels that search the six gains too and are scored by the agent's cost.
GAIN_CHANNELS = ("full", "kick")
#: The search keeps the payload MAE this share below NSSTC's, to leave room on new seeds.
PAYLOAD_MARGIN = 0.02
#: ... and, for ``full`` and ``kick``, the position MAE this share past the target's gain.
POSITION_MARGIN = 0.02
PENALTY = 3.0


@dataclass(frozen=True)
class Search:
    population: int = 16
    elites: int = 4
    iterations: int = 20
    full_population: int = 24  # the full channel searches 15 numbers, not 9
    full_elites: int = 6
    full_iterations: int = 30
    search_seeds: int = 4  # per candidate, paper cases
    mismatch_search_seeds: int = 8  # a plant per seed
    eval_seeds: int = 100
    seed: int = 0
    penalty: float = PENALTY  # per unit share by which a candidate misses a criterion

    def shape(self, channel: str) -> tuple[int, int, int]:
        """``(population, elites, iterations)`` of a channel's search."""
        if channel in GAIN_CHANNELS:
            return self.full_population, self.full_elites, self.full_iterations
        return self.population, self.elites, self.iterations


def agent_spec() -> TuningSpec:
    """The agent's ranges (its env's ``ranges="safe"``): the full channel searches in them."""
    return TuningSpec.build(NSSTC.TUNABLES, TUNABLES, "safe")


def agent_gain_bounds() -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` of :data:`GAINS` in the agent's ranges."""
    spec = agent_spec()
    index = [spec.names.index(g) for g in GAINS]
    return np.asarray(spec.low)[index], np.asarray(spec.high)[index]


class ScheduleRunner:
    """Runs open-loop schedules on a scenario, one episode per (schedule, seed) pair, as
    one batch of the native vector env. A schedule is its six gains (constant, or
    piecewise linear in time, :meth:`run`) and its ``surface_blend`` at each knot; the
    env's ranges are the defaults, wide enough for Table 3, the agent's ranges and the
    best fixed gains alike; ``controller_kwargs`` go to NSSTC (``blend_force_limit=``)."""

    def __init__(self, scenario: str, num_envs: int, controller_kwargs: dict | None = None):
        self.env = gym.make_vec(
            ENV_ID,
            num_envs=num_envs,
            vectorization_mode="vector_entry_point",
            scenario=scenario,
            control_period=CONTROL_PERIOD,
            tunables=list(TUNABLES),
            ranges=None,
            controller_kwargs=controller_kwargs,
        ).unwrapped
        self.num_envs = num_envs
        self.horizon = float(self.env.episode_duration)  # [s], for a stopped episode's cost
        self.table3 = table3_gains()

    def run(self, schedules: np.ndarray, seeds, gains=None, nsstc_start=None, gain_knots=None):
        """The batch record of the schedules. ``schedules``: ``(num_envs, len(KNOTS))``
        blends in [0, 1]; ``gains``: ``(num_envs, 6)`` values of :data:`GAINS` (default
        Table 3's; with a row of zero blends that is NSSTC alone), or with ``gain_knots``
        (times [s]) ``(num_envs, 6, len(gain_knots))``, each gain piecewise linear
        through its values there and held before the first and after the last (like the
        blend); ``nsstc_start``: ``(num_envs,)`` bools, the rows that
        run NSSTC alone over the first agent step (the ``kick`` channel)."""
        spec = self.env.tuning
        gains = np.tile(self.table3, (self.num_envs, 1)) if gains is None else gains
        if gain_knots is None:
            gains, gain_knots = gains[:, :, None], (0.0,)
        start = np.zeros(self.num_envs, bool) if nsstc_start is None else nsstc_start
        steps = [0]

        def predict(obs):
            t = steps[0] * CONTROL_PERIOD
            steps[0] += 1
            blend = np.array([np.interp(t, KNOTS, row) for row in schedules])
            weights = [np.interp(t, gain_knots, unit) for unit in np.eye(len(gain_knots))]
            now = gains @ np.asarray(weights)
            if t == 0.0:  # the nsstc_start rows run NSSTC alone over the first step
                now = np.where(start[:, None], self.table3, now)
                blend = np.where(start, 0.0, blend)
            return spec.normalized({**dict(zip(GAINS, now.T)), "surface_blend": blend})

        record, _ = run_batch(self.env, seeds, predict, record_internals=())
        return record

    def metrics(self, schedules: np.ndarray, seeds, gains=None, nsstc_start=None, gain_knots=None):
        """Each of :data:`METRICS` of :meth:`run` as a ``(num_envs,)`` array. The rows
        are blocks of one episode per seed, the first block NSSTC's: the agent's cost
        prices each row's excess over NSSTC's episode on the same seed."""
        record = self.run(schedules, seeds, gains, nsstc_start, gain_knots)
        rows = [cost_metrics(record.trajectory(i), self.horizon) for i in range(self.num_envs)]
        n_seeds = _block_size(seeds)
        for i, row in enumerate(rows):
            excess = excess_metrics(row, rows[i % n_seeds])
            row[LEVER_COST] = episode_cost(LEVER_REWARD, {**row, **excess})
        return {m: np.array([r[m] for r in rows]) for m in METRICS}

    def close(self) -> None:
        self.env.close()


def _block_size(seeds) -> int:
    """The seeds per block of a batch whose blocks repeat the first one's seeds."""
    seeds = np.asarray(seeds)
    n = len(np.unique(seeds))
    if seeds.size % n or not np.array_equal(seeds, np.tile(seeds[:n], seeds.size // n)):
        raise ValueError(f"the batch's seeds must repeat one block of distinct seeds: {seeds}")
    return n


def table3_gains() -> np.ndarray:
    """Table 3's values of :data:`GAINS`."""
    table3 = NSSTCParams()
    return np.array([float(getattr(table3, g)) for g in GAINS])


def tuned_schedule(scenario: str, space: str = "schedule") -> tuple[np.ndarray, np.ndarray]:
    """The best fixed gains of ``scenario`` (``nsstc-tuned-schedule``; ``space=
    "schedule-limited"``: ``nsstc-tuned-schedule-limited``, tuned under the blend force
    limit) as a schedule: ``(gains, knots)``, its blend constant."""
    _, kwargs = load_preset(TUNED_DIR / scenario / space / "best.yml")
    gains = np.array([float(kwargs.get(g, v)) for g, v in zip(GAINS, table3_gains())])
    return gains, np.full(len(KNOTS), float(kwargs.get("surface_blend", 0.0)))


def _references(scenario: str, channel: str) -> list[tuple]:
    """What a channel's candidates are held against, as ``(gains, knots)``: NSSTC, and
    for the gain channels also the best fixed gains."""
    sets = [(table3_gains(), np.zeros(len(KNOTS)))]
    if channel in GAIN_CHANNELS:
        sets.append(tuned_schedule(scenario))
    return sets


def _score(relative: dict[str, np.ndarray], penalty: float = PENALTY) -> np.ndarray:
    """``blend``: lower is better: the position change, plus penalties for a payload not
    ``PAYLOAD_MARGIN`` below NSSTC's or a peak above it (shares of NSSTC's means)."""
    payload = np.maximum(relative["mae_payload"] + PAYLOAD_MARGIN, 0.0)
    peak = np.maximum(relative["peak_force"], 0.0)
    return relative["mae_position"] + penalty * (payload + peak)


def _full_score(
    relative: dict[str, np.ndarray],
    cost_over_tuned: np.ndarray,
    penalty: float = PENALTY,
    position_cut: float = LEVER_POSITION_GAIN + POSITION_MARGIN,
) -> np.ndarray:
    """``full``: the agent's cost's change over the best fixed gains', plus penalties for
    a position cut short of ``position_cut`` (the target's with ``POSITION_MARGIN``), a
    payload not ``PAYLOAD_MARGIN`` below NSSTC's or a peak above NSSTC's."""
    position = np.maximum(relative["mae_position"] + position_cut, 0.0)
    payload = np.maximum(relative["mae_payload"] + PAYLOAD_MARGIN, 0.0)
    peak = np.maximum(relative["peak_force"], 0.0)
    return cost_over_tuned + penalty * (position + payload + peak)


def unit_gains(gains: np.ndarray) -> np.ndarray:
    """``gains`` (``(6,)`` values of :data:`GAINS`) as points of the agent's ranges mapped
    onto [0, 1], clipped into them."""
    low, high = agent_gain_bounds()
    return (np.clip(gains, low, high) - low) / (high - low)


class _Candidates:
    """A channel's candidates as points of the unit cube: for the gain channels the six
    gains (mapped onto the agent's ranges) then the knots; for ``blend`` the knots alone."""

    def __init__(self, channel: str, table3: np.ndarray):
        self.channel = channel
        self.low, self.high = agent_gain_bounds()
        self.table3 = table3
        knots = np.interp(KNOTS, (0.0, 1.0, 2.0, 6.0), (0.0, 0.3, 1.0, 1.0))
        if channel in GAIN_CHANNELS:
            unit = unit_gains(table3)
            self.mean = np.concatenate([unit, knots])
            self.spread = np.concatenate([np.full(len(GAINS), 0.25), np.full(len(KNOTS), 0.35)])
        else:
            self.mean, self.spread = knots, np.full(len(KNOTS), 0.35)

    def split(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(gains, knots)`` of ``(n, dim)`` points."""
        if self.channel not in GAIN_CHANNELS:
            return np.tile(self.table3, (len(points), 1)), points
        n = len(GAINS)
        return self.low + points[:, :n] * (self.high - self.low), points[:, n:]


def set_rows(sets, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(gains, knots)`` of a batch that runs each ``(gains, knots)`` of ``sets`` on ``n``
    seeds: ``n`` rows per set, set after set."""
    gains = np.concatenate([np.repeat(np.asarray(g)[None], n, axis=0) for g, _ in sets])
    knots = np.concatenate([np.repeat(np.asarray(k)[None], n, axis=0) for _, k in sets])
    return gains, knots


def _nsstc_start(channel: str, n_refs: int, n_candidates: int) -> np.ndarray:
    """The rows of a batch (references first) that start as NSSTC: ``kick``'s candidates."""
    return np.repeat([False, channel == "kick"], [n_refs, n_candidates])


class _ScenarioScorer:
    """Scores a channel's candidates on one scenario's search seeds (lower is better),
    each against the scenario's references run in the same batch."""

    def __init__(self, scenario: str, s: Search, channel: str):
        population, _, _ = s.shape(channel)
        self.channel = channel
        self.penalty = s.penalty
        self.n_seeds = s.mismatch_search_seeds if scenario == "mismatch" else s.search_seeds
        self.references = _references(scenario, channel)
        n_refs = len(self.references)
        self.seeds = np.tile(TUNE_SEED_START + np.arange(self.n_seeds), population + n_refs)
        self.runner = ScheduleRunner(scenario, (population + n_refs) * self.n_seeds)
        self.start = _nsstc_start(channel, n_refs * self.n_seeds, population * self.n_seeds)

    def __call__(self, gains: np.ndarray, knots: np.ndarray) -> np.ndarray:
        n, n_refs = self.n_seeds, len(self.references)
        all_gains, all_knots = set_rows([*self.references, *zip(gains, knots)], n)
        values = self.runner.metrics(all_knots, self.seeds, all_gains, self.start)
        means = {m: v.reshape(-1, n).mean(axis=1) for m, v in values.items()}
        relative = {m: means[m][n_refs:] / means[m][0] - 1.0 for m in CRITERIA}
        if self.channel not in GAIN_CHANNELS:
            return _score(relative, self.penalty)
        cost = means[LEVER_COST][n_refs:] / means[LEVER_COST][1] - 1.0
        return _full_score(relative, cost, self.penalty)

    def close(self) -> None:
        self.runner.close()


def search(scenario: str, s: Search, channel: str = "blend") -> tuple[np.ndarray, np.ndarray]:
    """The best ``(gains, knots)`` the cross-entropy search finds on the search seeds."""
    return search_jointly([scenario], s, channel)


def search_jointly(scenarios, s: Search, channel: str) -> tuple[np.ndarray, np.ndarray]:
    """One ``(gains, knots)`` for all ``scenarios``: the cross-entropy search on the mean
    of their scores, so a miss on any one of them is penalised (one scenario: :func:`search`)."""
    scorers = []
    try:
        for scenario in scenarios:
            scorers.append(_ScenarioScorer(scenario, s, channel))
        space = _Candidates(channel, table3_gains())

        def score(candidates):
            gains, knots = space.split(candidates)
            return np.mean([scorer(gains, knots) for scorer in scorers], axis=0)

        best = cross_entropy(score, space.mean, space.spread, s.shape(channel), s.seed)
    finally:
        for scorer in scorers:
            scorer.close()
    gains, knots = space.split(best[None])
    return gains[0], knots[0]


def cross_entropy(score, mean, spread, shape, seed, include_start=False) -> np.ndarray:
    """The best point of the unit cube the cross-entropy method finds for ``score``
    (``(n, dim)`` points to ``(n,)``, lower is better): ``shape`` is ``(population,
    elites, iterations)``; each round samples around the elites' mean and spread (at
    least 0.05). ``include_start``: the first round's first candidate is ``mean`` itself,
    so the result scores no worse than the start."""
    population, n_elites, iterations = shape
    rng = np.random.default_rng(seed)
    best, best_score = mean, np.inf
    for round_ in range(iterations):
        noise = rng.standard_normal((population, mean.size))
        candidates = np.clip(mean + spread * noise, 0.0, 1.0)
        if include_start and round_ == 0:
            candidates[0] = mean
        values = score(candidates)
        order = np.argsort(values)
        if values[order[0]] < best_score:
            best, best_score = candidates[order[0]], values[order[0]]
        elites = candidates[order[:n_elites]]
        mean, spread = elites.mean(axis=0), np.maximum(elites.std(axis=0), 0.05)
    return best


def _paired(mine: np.ndarray, reference: np.ndarray, seed: int) -> dict:
    return {
        "relative": paired_relative_difference(mine, reference, seed=seed),
        "test": signed_rank_test(mine, reference),
    }


def evaluate(
    scenario: str,
    found: tuple[np.ndarray, np.ndarray],
    s: Search,
    channel: str,
    seed_start: int = BENCHMARK_SEED_START,
):
    """The schedule against NSSTC (and, for the gain channels, the best fixed gains) on
    ``s.eval_seeds`` seeds from ``seed_start`` (the benchmark's held-out ones), paired."""
    n = s.eval_seeds
    seeds = seed_start + np.arange(n)
    sets = [*_references(scenario, channel), found]
    n_refs = len(sets) - 1
    runner = ScheduleRunner(scenario, len(sets) * n)
    try:
        gains, knots = set_rows(sets, n)
        start = _nsstc_start(channel, n_refs * n, n)
        values = runner.metrics(knots, np.tile(seeds, len(sets)), gains, start)
    finally:
        runner.close()
    mine = {m: v[n_refs * n :] for m, v in values.items()}
    out = {m: _paired(mine[m], values[m][:n], s.seed) for m in CRITERIA}
    if channel in GAIN_CHANNELS:
        out[LEVER_COST] = _paired(mine[LEVER_COST], values[LEVER_COST][n : 2 * n], s.seed)
    return out


def _verdict(cell: dict, p: float) -> str:
    """The benchmark's verdict (:func:`agents.results.verdict_of`) of one paired test."""
    test = cell["test"]
    pairs = test.wins + test.ties + test.losses
    return verdict_of(p, int(-np.sign(test.rank_biserial)), pairs)


def _meets(cells: dict, p: dict) -> bool:
    """The target's criteria against NSSTC (``agents.verdicts``), and with a cost
    cell (the gain channels) its fourth: significantly below the best fixed gains'."""
    position = cells["mae_position"]["relative"]
    ok = (
        position is not None
        and position.mean <= -LEVER_POSITION_GAIN
        and _verdict(cells["mae_payload"], p["mae_payload"]) == BETTER
        and _verdict(cells["peak_force"], p["peak_force"]) != WORSE
    )
    if LEVER_COST in cells:
        ok = ok and _verdict(cells[LEVER_COST], p[LEVER_COST]) == BETTER
    return ok


def _adjusted(results: dict) -> dict:
    """Holm-adjusted p of every test on the page, ``[channel][scenario][metric]``."""
    family = [(ch, sc, m) for ch in results for sc in results[ch] for m in results[ch][sc]]
    adjusted = holm([results[ch][sc][m]["test"].p_value for ch, sc, m in family])
    p = {ch: {sc: {} for sc in results[ch]} for ch in results}
    for (ch, sc, m), value in zip(family, adjusted):
        p[ch][sc][m] = value
    return p


def _result_rows(results: dict, p: dict, metrics) -> list[str]:
    rows = []
    for sc, cells in results.items():
        row = [sc]
        for m in metrics:
            row += [percent_text(cells[m]["relative"]), f"{p[sc][m]:.2g}"]
        row.append("yes" if _meets(cells, p[sc]) else "no")
        rows.append("| " + " | ".join(row) + " |")
    return rows


def _blend_section(results: dict, found: dict, p: dict, s: Search) -> list[str]:
    population, elites, iterations = s.shape("blend")
    lines = [
        "## The F schedule alone (`blend`)",
        "",
        "An open-loop schedule of `surface_blend` (piecewise linear through the knots "
        f"{', '.join(f'{k:g}' for k in KNOTS)} s), the other gains at Table 3's, "
        f"searched by the cross-entropy method ({iterations} rounds of {population} "
        f"schedules, {elites} elites), scored by the position MAE with penalties for a "
        f"payload MAE above {1 - PAYLOAD_MARGIN:.0%} of NSSTC's or any peak above NSSTC's. "
        "The last column applies the target's criteria against NSSTC as `agents.verdicts` "
        f"does (position at least {LEVER_POSITION_GAIN:.0%} lower; payload significantly "
        "lower; peak not significantly higher):",
        "",
        "| scenario | position MAE | p | payload MAE | p | peak force | p "
        "| meets the criteria against NSSTC |",
        "|---|---|---|---|---|---|---|---|",
        *_result_rows(results, p, CRITERIA),
        "",
        "The schedules found (`surface_blend` at each knot):",
        "",
        "| scenario | " + " | ".join(f"{k:g} s" for k in KNOTS) + " |",
        "|---|" + "---|" * len(KNOTS),
    ]
    for sc, (_, knots) in found.items():
        lines.append(f"| {sc} | " + " | ".join(f"{v:.2f}" for v in knots) + " |")
    return lines


def _full_intro(s: Search) -> list[str]:
    population, elites, iterations = s.shape("full")
    ranges = ", ".join(f"{g} [{lo:g}, {hi:g}]" for g, lo, hi in zip(GAINS, *agent_gain_bounds()))
    return [
        "## The whole channel open-loop (`full`)",
        "",
        "The six gains at searched constants inside the agent's ranges "
        f"({ranges}) and the same `surface_blend` schedule, searched by the "
        f"cross-entropy method ({iterations} rounds of {population} candidates, {elites} "
        f"elites), scored by the agent's reward, the `{LEVER_REWARD}` cost, over the best "
        "fixed gains' "
        "(`nsstc-tuned-schedule`, docs/TUNING_LEVER.md) with penalties for a position "
        f"MAE short of {LEVER_POSITION_GAIN + POSITION_MARGIN:.0%} below NSSTC's, a "
        f"payload MAE above {1 - PAYLOAD_MARGIN:.0%} of NSSTC's or any peak above NSSTC's. "
        f"The `{LEVER_REWARD}` cost is against the best fixed gains, the other columns against "
        "NSSTC; the last column applies all four of the target's criteria:",
    ]


def _kick_intro() -> list[str]:
    return [
        "## The whole channel, starting as NSSTC (`kick`)",
        "",
        "As `full`, searched and scored the same way, but over the first agent step "
        f"(the first {CONTROL_PERIOD * 1000:.0f} ms) the controller is NSSTC itself: "
        "Table 3's gains and no blend, so the initial force kick of a step from rest, "
        "which sets the peak force there, is NSSTC's. The searched constants and "
        "schedule act from the second step on. The agent can act so, since it picks "
        "its gains every step; one set of constant gains cannot:",
    ]


def _gain_section(channel: str, results: dict, found: dict, p: dict, s: Search) -> list[str]:
    intro = _kick_intro() if channel == "kick" else _full_intro(s)
    lines = [
        *intro,
        "",
        "| scenario | position MAE | p | payload MAE | p | peak force | p "
        f"| {LEVER_REWARD} cost vs best fixed gains | p | meets the target |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *_result_rows(results, p, METRICS),
        "",
        "The schedules found (the gains, then `surface_blend` at each knot):",
        "",
        "| scenario | " + " | ".join(GAINS) + " | " + " | ".join(f"{k:g} s" for k in KNOTS) + " |",
        "|---|" + "---|" * (len(GAINS) + len(KNOTS)),
    ]
    for sc, (gains, knots) in found.items():
        cells = [f"{v:.3g}" for v in gains] + [f"{v:.2f}" for v in knots]
        lines.append(f"| {sc} | " + " | ".join(cells) + " |")
    return lines


def page(results: dict, found: dict, s: Search, seconds: float) -> str:
    p = _adjusted(results)
    tests = sum(len(p[ch][sc]) for ch in p for sc in p[ch])
    lines = [
        "# What the gain-schedule lever can reach",
        "",
        f"Generated by `{COMMAND}` in {seconds:.0f} s; do not edit by hand.",
        "",
        "The gain-schedule agent's target asks for a position MAE at least "
        f"{LEVER_POSITION_GAIN:.0%} below Table 3's NSSTC, a significantly lower payload MAE, "
        f"a peak force not significantly larger, and a cost on its reward (`{LEVER_REWARD}`) "
        "significantly below the best fixed gains'. This page asks what its channel "
        "reaches without learning: open-loop schedules, applied every "
        f"{CONTROL_PERIOD * 1000:.0f} ms (the shipped agent's step), searched per "
        "scenario on search seeds from "
        f"{TUNE_SEED_START} ({s.search_seeds} per candidate on the paper cases, "
        f"{s.mismatch_search_seeds} on mismatch), the best of each search then run on the "
        f"benchmark's {s.eval_seeds} held-out seeds (from {BENCHMARK_SEED_START}). "
        "It shows what one searched schedule reaches, not a bound: a search that finds "
        "none meeting the criteria does not show that none exists, a schedule tuned for "
        "one scenario may do what one policy trained over many starts, targets and plants "
        "does not, and an open-loop schedule cannot see the plant.",
        "",
        "Each change is the paired mean difference over the reference's mean, with its "
        "seeded bootstrap 95% interval; p: two-sided Wilcoxon signed-rank test, "
        f"Holm-corrected over the {tests} tests of this page (a smaller family than the "
        "benchmark's).",
        "",
    ]
    if "blend" in results:
        lines += [*_blend_section(results["blend"], found["blend"], p["blend"], s), ""]
    for ch in GAIN_CHANNELS:
        if ch in results:
            lines += [*_gain_section(ch, results[ch], found[ch], p[ch], s), ""]
    lines += [
        "The figure draws each schedule's `surface_blend` as the env applies it: held over "
        f"each agent step of {CONTROL_PERIOD * 1000:.0f} ms, and for `kick` none over the "
        "first step.",
        "",
        f"![schedules](figures/{FIGURE.name})",
        "",
    ]
    return "\n".join(lines)


def applied_blend(t: np.ndarray, knots: np.ndarray, channel: str) -> np.ndarray:
    """The blend a schedule applies at times ``t``: held over each agent step at its
    value at the step's start, and zero over the first step of a ``kick`` schedule."""
    start = np.floor(np.asarray(t) / CONTROL_PERIOD + 1e-9) * CONTROL_PERIOD
    blend = np.interp(start, KNOTS, knots)
    return np.where((start == 0.0) & (channel == "kick"), 0.0, blend)


def figure_row(n: int):
    """A figure of ``n`` panels side by side, and its axes (the lever pages' figures)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, n, figsize=(5 * n, 3), squeeze=False)
    return fig, axes[0]


def save_figure(fig, axes, path: Path) -> None:
    """Each panel's legend and grid, then the figure to ``path``."""
    import matplotlib.pyplot as plt

    for ax in axes:
        ax.legend()
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot(found: dict) -> None:
    t = np.linspace(0.0, 10.0, 401)
    fig, axes = figure_row(len(found))
    for ax, (channel, schedules) in zip(axes, found.items()):
        for sc, (_, knots) in schedules.items():
            ax.step(t, applied_blend(t, knots, channel), where="post", label=sc)
        ax.set_title(channel + (" (NSSTC over the first step)" if channel == "kick" else ""))
        ax.set_xlabel("t [s]")
        ax.set_ylabel("surface_blend")
        ax.set_ylim(-0.05, 1.05)
    save_figure(fig, axes, FIGURE)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    p.add_argument("--scenarios", nargs="+", default=list(LEVER_SCENARIOS))
    p.add_argument("--channels", nargs="+", choices=CHANNELS, default=list(CHANNELS))
    p.add_argument("--iterations", type=int, default=None, help="rounds of every search")
    p.add_argument("--eval-seeds", type=int, default=Search.eval_seeds)
    p.add_argument("--doc", type=Path, default=DOC)
    args = p.parse_args(argv)
    rounds = (
        {}
        if args.iterations is None
        else {"iterations": args.iterations, "full_iterations": args.iterations}
    )
    s = Search(eval_seeds=args.eval_seeds, **rounds)
    start = time.perf_counter()
    found = {ch: {} for ch in args.channels}
    results = {ch: {} for ch in args.channels}
    for ch in args.channels:
        for sc in args.scenarios:
            found[ch][sc] = search(sc, s, ch)
            results[ch][sc] = evaluate(sc, found[ch][sc], s, ch)
            print(
                f"{ch} {sc}: searched and evaluated ({time.perf_counter() - start:.0f} s)",
                flush=True,
            )
    args.doc.write_text(page(results, found, s, time.perf_counter() - start))
    plot(found)
    print(f"wrote {args.doc} and {FIGURE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
