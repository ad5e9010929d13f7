"""What the F-schedule lever can reach without learning: ``python -m tools.lever_frontier``.

The gain-schedule agent's target (``agents.verdicts``) asks for a position MAE at
least 20 % below Table 3's NSSTC, a lower payload MAE and no larger peak force, on
``paper-zero``, ``paper-nonzero`` and ``mismatch``. Whether a failed target is the
learner's shortfall or the channel's limit is a question about the channel, so this
tool searches the channel directly: an open-loop schedule of ``surface_blend``
(piecewise linear in time through :data:`KNOTS`, the other gains at Table 3's), one
per scenario, by the cross-entropy method on search seeds (``TUNE_SEED_START``
onward), scored by the position MAE with penalties for a payload MAE above
``1 - PAYLOAD_MARGIN`` of NSSTC's or any peak force above NSSTC's (means over the
search seeds). The best schedule this search finds is then run against NSSTC on the
benchmark's held-out seeds, paired, and written to ``docs/LEVER_FRONTIER.md`` with its
figure.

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
from agents.results import BETTER, WORSE, verdict_of
from agents.scenarios import BENCHMARK_SEED_START, TUNE_SEED_START
from agents.stats import holm, paired_relative_difference, signed_rank_test
from agents.verdicts import LEVER_POSITION_GAIN, LEVER_SCENARIOS, percent_text
from crane_gym.metrics import episode_metrics
from crane_gym.recording import run_batch

COMMAND = "python -m tools.lever_frontier"
ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "LEVER_FRONTIER.md"
FIGURE = ROOT / "docs" / "figures" / "lever_frontier.png"
#: Times [s] of the schedule's knots; it holds the last value after the last knot.
KNOTS = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0)
CONTROL_PERIOD = 0.05
METRICS = ("mae_position", "mae_payload", "peak_force")
#: The search keeps the payload MAE this share below NSSTC's, to leave room on new seeds.
PAYLOAD_MARGIN = 0.02
PENALTY = 3.0


@dataclass(frozen=True)
class Search:
    population: int = 16
    elites: int = 4
    iterations: int = 20
    search_seeds: int = 4  # per candidate, paper cases
    mismatch_search_seeds: int = 8  # a plant per seed
    eval_seeds: int = 100
    seed: int = 0


class ScheduleRunner:
    """Runs open-loop ``surface_blend`` schedules on a scenario, one episode per
    (schedule, seed) pair, as one batch of the native vector env."""

    def __init__(self, scenario: str, num_envs: int):
        self.env = gym.make_vec(
            "DPCraneGainSchedule-v0",
            num_envs=num_envs,
            vectorization_mode="vector_entry_point",
            scenario=scenario,
            control_period=CONTROL_PERIOD,
            tunables=["surface_blend"],
        ).unwrapped
        self.num_envs = num_envs

    def metrics(self, schedules: np.ndarray, seeds) -> dict[str, np.ndarray]:
        """``schedules``: ``(num_envs, len(KNOTS))`` blends in [0, 1] (a row of zeros is
        NSSTC alone). Returns each metric as a ``(num_envs,)`` array."""
        spec = self.env.tuning
        steps = [0]

        def predict(obs):
            t = steps[0] * CONTROL_PERIOD
            steps[0] += 1
            blend = np.array([np.interp(t, KNOTS, row) for row in schedules])
            return spec.normalized({"surface_blend": blend}).astype(np.float32)

        record, _ = run_batch(self.env, seeds, predict, record_internals=())
        rows = [episode_metrics(record.trajectory(i)) for i in range(self.num_envs)]
        return {m: np.array([r[m] for r in rows]) for m in METRICS}

    def close(self) -> None:
        self.env.close()


def _score(relative: dict[str, np.ndarray]) -> np.ndarray:
    """Lower is better: the position change, plus penalties for a payload not
    ``PAYLOAD_MARGIN`` below NSSTC's or a peak above it (shares of NSSTC's means)."""
    payload = np.maximum(relative["mae_payload"] + PAYLOAD_MARGIN, 0.0)
    peak = np.maximum(relative["peak_force"], 0.0)
    return relative["mae_position"] + PENALTY * (payload + peak)


def search(scenario: str, s: Search) -> np.ndarray:
    """The best schedule the cross-entropy search finds on the search seeds."""
    n_seeds = s.mismatch_search_seeds if scenario == "mismatch" else s.search_seeds
    seeds = np.tile(TUNE_SEED_START + np.arange(n_seeds), s.population + 1)
    runner = ScheduleRunner(scenario, (s.population + 1) * n_seeds)
    rng = np.random.default_rng(s.seed)
    mean = np.interp(KNOTS, (0.0, 1.0, 2.0, 6.0), (0.0, 0.3, 1.0, 1.0))
    spread = np.full(len(KNOTS), 0.35)
    best, best_score = mean, np.inf
    try:
        for _ in range(s.iterations):
            noise = rng.standard_normal((s.population, len(KNOTS)))
            candidates = np.clip(mean + spread * noise, 0.0, 1.0)
            rows = np.vstack([np.zeros((1, len(KNOTS))), candidates])  # row 0: NSSTC
            values = runner.metrics(np.repeat(rows, n_seeds, axis=0), seeds)
            means = {m: v.reshape(-1, n_seeds).mean(axis=1) for m, v in values.items()}
            relative = {m: means[m][1:] / means[m][0] - 1.0 for m in METRICS}
            score = _score(relative)
            order = np.argsort(score)
            if score[order[0]] < best_score:
                best, best_score = candidates[order[0]], score[order[0]]
            elites = candidates[order[: s.elites]]
            mean, spread = elites.mean(axis=0), np.maximum(elites.std(axis=0), 0.05)
    finally:
        runner.close()
    return best


def evaluate(scenario: str, schedule: np.ndarray, s: Search) -> dict[str, dict]:
    """The schedule and NSSTC on the held-out seeds, paired."""
    seeds = BENCHMARK_SEED_START + np.arange(s.eval_seeds)
    runner = ScheduleRunner(scenario, 2 * s.eval_seeds)
    try:
        nsstc = np.zeros((s.eval_seeds, len(KNOTS)))
        rows = np.vstack([nsstc, np.tile(schedule, (s.eval_seeds, 1))])
        values = runner.metrics(rows, np.concatenate([seeds, seeds]))
    finally:
        runner.close()
    out = {}
    for m in METRICS:
        nsstc, mine = values[m][: s.eval_seeds], values[m][s.eval_seeds :]
        out[m] = {
            "relative": paired_relative_difference(mine, nsstc, seed=s.seed),
            "test": signed_rank_test(mine, nsstc),
        }
    return out


def _verdict(cell: dict, p: float) -> str:
    """The benchmark's verdict (:func:`agents.results.verdict_of`) of one paired test."""
    test = cell["test"]
    pairs = test.wins + test.ties + test.losses
    return verdict_of(p, int(-np.sign(test.rank_biserial)), pairs)


def _meets(cells: dict, p: dict) -> bool:
    """The target's criteria against NSSTC (``agents.verdicts``); the fourth, against
    the best fixed gains on the motion cost, is the agent's alone."""
    position = cells["mae_position"]["relative"]
    return (
        position is not None
        and position.mean <= -LEVER_POSITION_GAIN
        and _verdict(cells["mae_payload"], p["mae_payload"]) == BETTER
        and _verdict(cells["peak_force"], p["peak_force"]) != WORSE
    )


def page(results: dict, schedules: dict, s: Search, seconds: float) -> str:
    family = [(sc, m) for sc in results for m in METRICS]
    adjusted = holm([results[sc][m]["test"].p_value for sc, m in family])
    p = {sc: {} for sc in results}
    for (sc, m), value in zip(family, adjusted):
        p[sc][m] = value
    lines = [
        "# What the F-schedule lever can reach",
        "",
        f"Generated by `{COMMAND}` in {seconds:.0f} s; do not edit by hand.",
        "",
        "The gain-schedule agent's target asks for a position MAE at least "
        f"{LEVER_POSITION_GAIN:.0%} below Table 3's NSSTC, a significantly lower payload MAE "
        "and a peak force not significantly larger. This page asks what its channel "
        "reaches without learning: an open-loop schedule of `surface_blend` "
        f"(piecewise linear through the knots {', '.join(f'{k:g}' for k in KNOTS)} s, "
        "the other gains at Table 3's), searched per scenario by the cross-entropy "
        f"method ({s.iterations} rounds of {s.population} schedules, {s.elites} elites) on "
        f"search seeds from {TUNE_SEED_START} ({s.search_seeds} per schedule on the paper "
        f"cases, {s.mismatch_search_seeds} on mismatch), scored by the position MAE with "
        f"penalties for a payload MAE above {1 - PAYLOAD_MARGIN:.0%} of NSSTC's or any peak "
        "above NSSTC's. The best schedule the search found is then run against NSSTC on "
        f"the benchmark's {s.eval_seeds} held-out seeds (from {BENCHMARK_SEED_START}). "
        "It shows what one searched schedule reaches, not a bound: a search that finds "
        "none meeting the criteria does not show that none exists, a schedule tuned for "
        "one scenario may do what one policy trained over many starts, targets and plants "
        "does not, and an open-loop schedule cannot see the plant.",
        "",
        "Change against NSSTC (paired mean difference over NSSTC's mean, seeded bootstrap "
        "95% interval; p: two-sided Wilcoxon signed-rank test, Holm-corrected over the "
        f"{len(family)} tests of this table, a smaller family than the benchmark's). The last "
        "column applies the target's criteria against NSSTC as `agents.verdicts` does "
        f"(position at least {LEVER_POSITION_GAIN:.0%} lower; payload significantly lower; "
        "peak not significantly higher); the target's fourth criterion, a motion cost "
        "below the best fixed gains', is the agent's alone:",
        "",
        "| scenario | position MAE | p | payload MAE | p | peak force | p "
        "| meets the criteria against NSSTC |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sc, cells in results.items():
        row = [sc]
        for m in METRICS:
            row += [percent_text(cells[m]["relative"]), f"{p[sc][m]:.2g}"]
        row.append("yes" if _meets(cells, p[sc]) else "no")
        lines.append("| " + " | ".join(row) + " |")
    lines += [
        "",
        "The schedules found (`surface_blend` at each knot):",
        "",
        "| scenario | " + " | ".join(f"{k:g} s" for k in KNOTS) + " |",
        "|---|" + "---|" * len(KNOTS),
    ]
    for sc, sched in schedules.items():
        lines.append(f"| {sc} | " + " | ".join(f"{v:.2f}" for v in sched) + " |")
    lines += ["", f"![schedules](figures/{FIGURE.name})", ""]
    return "\n".join(lines)


def plot(schedules: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.linspace(0.0, 10.0, 401)
    fig, ax = plt.subplots(figsize=(6, 3))
    for sc, sched in schedules.items():
        ax.plot(t, np.interp(t, KNOTS, sched), label=sc)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("surface_blend")
    ax.set_ylim(-0.05, 1.05)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    p.add_argument("--scenarios", nargs="+", default=list(LEVER_SCENARIOS))
    p.add_argument("--iterations", type=int, default=Search.iterations)
    p.add_argument("--eval-seeds", type=int, default=Search.eval_seeds)
    p.add_argument("--doc", type=Path, default=DOC)
    args = p.parse_args(argv)
    s = Search(iterations=args.iterations, eval_seeds=args.eval_seeds)
    start = time.perf_counter()
    schedules, results = {}, {}
    for sc in args.scenarios:
        schedules[sc] = search(sc, s)
        results[sc] = evaluate(sc, schedules[sc], s)
        print(f"{sc}: searched and evaluated ({time.perf_counter() - start:.0f} s)", flush=True)
    args.doc.write_text(page(results, schedules, s, time.perf_counter() - start))
    plot(schedules)
    print(f"wrote {args.doc} and {FIGURE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
