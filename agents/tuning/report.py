"""The documented tuning campaign: ``python -m agents.tune report --preset docs``.

For every scenario of the campaign and each search space (NSSTC's ``theta, gamma``,
then ``theta, gamma, lambda1..lambda4``) it runs a gain study on the training seeds,
then evaluates Table 3's gains and both tuned sets on held-out seeds (the benchmark's
range, :data:`agents.scenarios.BENCHMARK_SEED_START` onward) in one batched run per
scenario, compares each tuned set with Table 3 on the same seeds (paired differences
with BCa intervals, Wilcoxon signed-rank tests, Holm's correction over the campaign:
:mod:`agents.stats`), writes each best preset to ``agents/tuned/<scenario>/<space>/best.yml``
and the page ``docs/TUNING.md``. It measures the campaign's wall time and every
study's throughput (trials per minute of wall and of CPU time).
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import shutil
import time
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from crane_gym.costs import PAPER_SCALES_SOURCE, PRESETS, needs_baseline

from .. import stats
from ..atomic import atomic_write_text
from ..scenarios import BENCHMARK_SEED_START, TUNE_SEED_START
from ..verdicts import LEVER_REWARD
from .evaluate import EpisodeSetup, GainEvaluator
from .gains import GainStudy, tune_gains
from .presets import write_preset
from .space import search_space
from .study import StudyOptions

__all__ = ["CAMPAIGNS", "Campaign", "run_report"]

REPO = Path(__file__).resolve().parents[2]
#: The metrics the held-out table shows beside the cost.
SHOWN_METRICS = (
    "mae_position",
    "mae_payload",
    "peak_force",
    "mae_force",
    "force_variation_rate",
    "terminated",
    "duration",
)


@dataclass(frozen=True)
class Campaign:
    """What the report tunes and how (a preset of ``report``)."""

    scenarios: tuple[str, ...]
    spaces: tuple[tuple[str, tuple[str, ...]], ...]  # (label, params)
    baseline: str = "nsstc"
    cost: str = "paper"
    n_trials: int = 48
    episodes: int = 64
    episode_duration: float = 10.0
    batch: int = 8
    eval_episodes: int = 100
    seed: int = 0
    jobs: int = 2
    doc: str = "docs/TUNING.md"
    #: The online agent these fixed gains are the yardstick of (the page says so).
    yardstick_for: str = "an online tuner (`DPCraneTuning-v0`)"
    #: Controller parameters held fixed in every study (that agent's controller).
    controller_kwargs: Mapping = field(default_factory=dict)


#: The searched spaces: ``(label, params)``; a space's best set is
#: ``agents/tuned/<scenario>/<label>/best.yml``.
SPACES = (
    ("theta-gamma", ("theta", "gamma")),
    ("gains", ("theta", "gamma", "lambda1", "lambda2", "lambda3", "lambda4")),
)
#: Every NSSTC tunable with a fixed blend of the state feedback: the yardstick of the
#: gain-schedule agent, on its own reward.
LEVER_SPACES = (
    ("schedule", ("theta", "gamma", "lambda1", "lambda2", "lambda3", "lambda4", "surface_blend")),
)
CAMPAIGNS = {
    "docs": Campaign(
        ("paper-zero", "paper-nonzero", "random-ic", "mismatch", "noisy", "wind", "s-curve"), SPACES
    ),
    "lever": Campaign(
        ("paper-zero", "paper-nonzero", "random-ic", "mismatch", "noisy", "wind", "s-curve"),
        LEVER_SPACES,
        cost=LEVER_REWARD,
        doc="docs/TUNING_LEVER.md",
        yardstick_for=(
            f"the gain-schedule agent (`DPCraneGainSchedule-v0`, on the `{LEVER_REWARD}` reward)"
        ),
    ),
    "lever-limited": Campaign(
        ("paper-zero", "paper-nonzero", "random-ic", "mismatch", "noisy", "wind", "s-curve"),
        (("schedule-limited", LEVER_SPACES[0][1]),),
        cost=LEVER_REWARD,
        doc="docs/TUNING_LEVER_LIMITED.md",
        yardstick_for=(
            f"the gain-schedule agent (`DPCraneGainSchedule-v0`, on the `{LEVER_REWARD}` "
            "reward, whose NSSTC has the blend force limit)"
        ),
        controller_kwargs={"blend_force_limit": True},
    ),
}


def command_of(preset: str) -> str:
    """The command that regenerates campaign ``preset``'s page and presets."""
    return f"python -m agents.tune report --preset {preset}"


def campaign_of(args) -> Campaign:
    c = CAMPAIGNS[args.preset]
    changes = {
        k: getattr(args, k)
        for k in ("n_trials", "episodes", "episode_duration", "batch", "eval_episodes", "jobs")
        if getattr(args, k) is not None
    }
    if args.scenarios:
        changes["scenarios"] = tuple(args.scenarios)
    c = replace(c, **changes)
    if c.eval_episodes < 1 or c.jobs < 1:
        raise ValueError("--eval-episodes and --jobs must be >= 1")
    return c


# Tuning ---------------------------------------------------------------------------
@dataclass(frozen=True)
class StudySummary:
    scenario: str
    space: str
    name: str
    best_kwargs: dict
    best_value: float
    preset_value: float | None  # trial 0 (Table 3) on the training seeds
    finished_here: int
    seconds: float
    cpu_seconds: float


def _spec(c: Campaign, scenario: str, params) -> GainStudy:
    return GainStudy(
        baseline=c.baseline,
        scenario=scenario,
        params=tuple(params),
        cost=PRESETS[c.cost],
        episodes=c.episodes,
        seed_start=TUNE_SEED_START,
        episode_duration=c.episode_duration,
        controller_kwargs=c.controller_kwargs,
    )


def _tune_one(c: Campaign, scenario: str, label: str, params, runs: Path, progress: bool):
    options = StudyOptions(
        n_trials=c.n_trials, batch=c.batch, seed=c.seed, out=runs, progress=progress
    )
    r = tune_gains(_spec(c, scenario, params), options)
    if r.best_kwargs is None:
        raise RuntimeError(f"study {r.name} finished no trial")
    preset = [t for t in r.study.trials if t.user_attrs.get("preset") and t.value is not None]
    return StudySummary(
        scenario,
        label,
        r.name,
        r.best_kwargs,
        r.best_value,
        preset[0].value if preset else None,
        r.finished_here,
        r.seconds,
        r.cpu_seconds,
    )


def _tune_all(c: Campaign, runs: Path, progress: bool) -> list[StudySummary]:
    """Every study of the campaign (in parallel processes for ``jobs > 1``; each study has
    one worker, so each is reproducible), in scenario-then-space order."""
    jobs = [(s, label, params) for s in c.scenarios for label, params in c.spaces]
    if c.jobs == 1:
        return [_tune_one(c, *job, runs, progress) for job in jobs]
    with ProcessPoolExecutor(max_workers=c.jobs) as pool:
        futures = {pool.submit(_tune_one, c, *job, runs, False): job for job in jobs}
        for future in as_completed(futures):
            s = future.result()
            print(f"tuned {s.name}: cost {s.best_value:.4g} in {s.seconds:.0f} s", flush=True)
        return [f.result() for f in futures]


# Held-out evaluation ----------------------------------------------------------------
@dataclass(frozen=True)
class Comparison:
    scenario: str
    space: str
    kwargs: dict
    cost: stats.Interval
    difference: stats.Interval  # tuned - Table 3
    test: stats.SignedRankTest
    metrics: dict


def _held_out(c: Campaign, summaries: list[StudySummary]):
    """Per scenario: Table 3's costs and metrics, and a :class:`Comparison` per space."""
    seeds = range(BENCHMARK_SEED_START, BENCHMARK_SEED_START + c.eval_episodes)
    cost = PRESETS[c.cost]
    table3, comparisons = {}, []
    for scenario in c.scenarios:
        tuned = [s for s in summaries if s.scenario == scenario]
        setup = EpisodeSetup(c.baseline, scenario, c.episode_duration)
        evaluator = GainEvaluator(setup, seeds, baseline_relative=needs_baseline(cost))
        try:
            rows = evaluator.run([{}] + [s.best_kwargs for s in tuned])
        finally:
            evaluator.close()
        costs = [np.array([cost(m) for m in r]) for r in rows]
        table3[scenario] = (stats.mean_ci(costs[0]), _means(rows[0], cost), costs[0])
        for s, r, values in zip(tuned, rows[1:], costs[1:]):
            comparisons.append(
                Comparison(
                    scenario,
                    s.space,
                    s.best_kwargs,
                    stats.mean_ci(values),
                    stats.paired_difference(values, costs[0]),
                    stats.signed_rank_test(values, costs[0]),
                    _means(r, cost),
                )
            )
    return table3, comparisons


def _means(rows, cost) -> dict:
    """Metric means, and the cost term with the largest mean share (``largest_term``)."""
    out = {k: float(np.mean([m[k] for m in rows])) for k in SHOWN_METRICS}
    parts = {k: float(np.mean([cost.contributions(m)[k] for m in rows])) for k in cost.terms}
    top = max(parts, key=parts.get)
    out["largest_term"] = f"`{top}` ({parts[top] / sum(parts.values()):.0%})"
    return out


# Writing ------------------------------------------------------------------------------
def _fmt(x, digits=4) -> str:
    if x is None:
        return "-"
    return f"{x:.{digits}g}"


def _interval(iv: stats.Interval) -> str:
    if iv.low is None:
        return _fmt(iv.mean)
    return f"{_fmt(iv.mean)} [{_fmt(iv.low)}, {_fmt(iv.high)}]"


def _gains(kwargs: dict) -> str:
    return ", ".join(f"{k} = {v:.4g}" for k, v in kwargs.items())


def _verdict(cmp: Comparison, p_holm: float, n: int) -> str:
    if n < stats.MIN_PAIRS:
        return f"too few seeds (< {stats.MIN_PAIRS})"
    if p_holm >= stats.ALPHA or cmp.difference.mean is None:
        return "no significant difference"
    return "tuned better ✔" if cmp.difference.mean < 0 else "tuned worse ✘"


def _rate(trials: int, seconds: float) -> float | None:
    return 60.0 * trials / seconds if trials and seconds > 0 else None


def _throughput(c: Campaign, summaries, tuning_seconds: float) -> list[str]:
    lines = [
        f"Per study, this run's trials of {c.episodes} episodes × {c.episode_duration:g} s, "
        f"{c.batch} trials per batched run. Trials per minute of wall time depend on the "
        "machine's load; per minute of the worker's CPU time they show what one unshared "
        "core does.",
        "",
        "| study | trials run | wall [s] | trials/min (wall) | trials/min (CPU) |",
        "|---|---:|---:|---:|---:|",
    ]
    rates, cpu_rates = [], []
    for s in summaries:
        rate, cpu = _rate(s.finished_here, s.seconds), _rate(s.finished_here, s.cpu_seconds)
        if rate is not None:
            rates.append(rate)
            cpu_rates.append(cpu)
        lines.append(
            f"| {s.name} | {s.finished_here} | {s.seconds:.0f} | {_fmt(rate, 3)} | {_fmt(cpu, 3)} |"
        )
    median = float(np.median(rates)) if rates else None
    median_cpu = float(np.median(cpu_rates)) if cpu_rates else None
    met = "not measured" if median is None else ("met" if median >= 30 else "not met")
    together = _rate(sum(s.finished_here for s in summaries), tuning_seconds)
    lines += [
        "",
        f"Median over the studies: **{_fmt(median, 3)} trials/min** of wall time per worker "
        f"(target ≥ 30: {met}), {_fmt(median_cpu, 3)} trials/min of CPU time; the "
        f"{c.jobs} workers together: {_fmt(together, 3)} trials/min.",
    ]
    return lines


def _fixed(kwargs: Mapping) -> str:
    """Fixed controller parameters as the page names them (the agent's, as its YAML)."""
    shown = (f"`{k}: {str(v).lower() if isinstance(v, bool) else v}`" for k, v in kwargs.items())
    return ", ".join(shown)


def _campaign(c: Campaign) -> list[str]:
    scenarios = ", ".join(f"`{s}`" for s in c.scenarios)
    spaces = "; ".join(f"`{label}` = " + ", ".join(params) for label, params in c.spaces)
    space = search_space(c.baseline, c.spaces[-1][1])
    defaults = _spec(c, c.scenarios[0], space.names).default_params()
    lines = [
        f"* Scenarios: {scenarios}; {c.episode_duration:g} s episodes, NSSTC-ISM inside "
        "`DPCraneResidual-v0` with a zero residual, recorded at 1 kHz"
        + (f", with {_fixed(c.controller_kwargs)} in every trial." if c.controller_kwargs else "."),
        f"* Search spaces: {spaces} (`agents.tuning.space`, the online tuning env's ranges):",
        "",
        "| parameter | range | scale | Table 3 |",
        "|---|---|---|---:|",
    ]
    for d in space.dimensions:
        scale = "log" if d.log else "linear"
        lines.append(f"| `{d.name}` | [{d.low:g}, {d.high:g}] | {scale} | {defaults[d.name]:g} |")
    return [
        *lines,
        "",
        f"* Each study: {c.n_trials} trials, trial 0 being Table 3; TPE with the constant liar, "
        f"each trial sampled with a seed made of {c.seed} and its number. A trial's value is "
        f"the mean `{c.cost}` cost over {c.episodes} training seeds ({TUNE_SEED_START} "
        "onward, `agents.scenarios.TUNE_SEED_START`).",
        f"* Held out: {c.eval_episodes} seeds from `agents.scenarios.BENCHMARK_SEED_START` = "
        f"{BENCHMARK_SEED_START}, the same seeds for Table 3 and both tuned sets (paired).",
    ]


def _scales_text(cost: str) -> str:
    if cost == "paper":
        return (
            "Each measured term's scale is its mean under Table 3 on the paper cases "
            f"({PAPER_SCALES_SOURCE}; written by `python -m tools.cost_scales --write`), so "
            "Table 3 costs about 1 there."
        )
    return f"The weights and scales are the `{cost}` preset's own: {PRESETS[cost].description}."


def _cost(c: Campaign) -> list[str]:
    preset = PRESETS[c.cost]
    lines = [
        f"### The `{c.cost}` cost (`crane_gym.costs`)",
        "",
        "Lower is better: the sum of weight × term / scale over the terms below. "
        + _scales_text(c.cost)
        + " A constraint stop adds the `terminated` weight plus the `unfinished` weight times "
        "the share of the episode it cut off.",
        "",
        "| term | weight | scale |",
        "|---|---:|---:|",
    ]
    for term in preset.terms:
        lines.append(f"| `{term}` | {preset.weights[term]:.4g} | {preset.scales[term]:.4g} |")
    return lines


def _best(summaries) -> list[str]:
    lines = [
        "| scenario | space | best gains | training cost | Table 3 training cost |",
        "|---|---|---|---:|---:|",
    ]
    for s in summaries:
        gains = _gains({k: s.best_kwargs[k] for k in sorted(s.best_kwargs)})
        lines.append(
            f"| `{s.scenario}` | {s.space} | {gains} | {_fmt(s.best_value)} | "
            f"{_fmt(s.preset_value)} |"
        )
    return lines


def _comparison(c: Campaign, table3, comparisons, p_holm) -> list[str]:
    lines = [
        f"Mean `{c.cost}` cost per episode with its 95 % BCa interval; the paired difference "
        "tuned − Table 3 (negative: tuned better) with its BCa interval; the Wilcoxon "
        f"signed-rank test, Holm-adjusted over the {len(comparisons)} comparisons; the win "
        f"rate (share of seeds where tuned costs less). A verdict needs a Holm p below "
        f"{stats.ALPHA}.",
        "",
        "| scenario | gains | cost | Δ vs Table 3 | Holm p | win rate | verdict |",
        "|---|---|---:|---:|---:|---:|---|",
    ]
    for scenario in c.scenarios:
        lines.append(f"| `{scenario}` | Table 3 | {_interval(table3[scenario][0])} | | | | |")
        for cmp, p in zip(comparisons, p_holm):
            if cmp.scenario == scenario:
                lines.append(
                    f"| | tuned {cmp.space} | {_interval(cmp.cost)} | "
                    f"{_interval(cmp.difference)} | {p:.2g} | {cmp.test.win_rate:.2f} | "
                    f"{_verdict(cmp, p, c.eval_episodes)} |"
                )
    lines += [
        "",
        "Episode metrics behind the costs (means over the held-out seeds; `duration` is the "
        "time an episode ran before a stop, if any):",
        "",
        "| scenario | gains | "
        + " | ".join(f"`{m}`" for m in SHOWN_METRICS)
        + " | largest cost term |",
        "|---|---|" + "---:|" * len(SHOWN_METRICS) + "---|",
    ]
    for scenario in c.scenarios:
        rows = [("Table 3", table3[scenario][1])]
        rows += [(f"tuned {x.space}", x.metrics) for x in comparisons if x.scenario == scenario]
        for i, (label, m) in enumerate(rows):
            name = f"`{scenario}`" if i == 0 else ""
            values = " | ".join(_fmt(m[k]) for k in SHOWN_METRICS)
            lines.append(f"| {name} | {label} | {values} | {m['largest_term']} |")
    stopped = [
        sc
        for sc in c.scenarios
        if table3[sc][1]["terminated"] == 1.0
        and all(x.metrics["terminated"] == 1.0 for x in comparisons if x.scenario == sc)
    ]
    for sc in stopped:
        lines += [
            "",
            f"In `{sc}` every held-out episode of every gain set hit a constraint (Table 3 after "
            f"{table3[sc][1]['duration']:.3g} s on average): no fixed gains of the space hold the "
            "crane there, and the costs compare the motion before the stop.",
        ]
    return lines


_USAGE = """Use one in the benchmark as `--policies nsstc@<file>`, or in an env as
`name, kwargs = agents.tuning.load_preset(file)`, then
`gym.make("DPCraneResidual-v0", baseline=name, controller_kwargs=kwargs)`.

## Running studies

```bash
python -m agents.tune gains --scenario wind --params theta gamma lambda1 lambda2 lambda3 lambda4
python -m agents.tune gains --scenario wind --storage sqlite:///runs/tune/wind.db  # + worker 2
python -m agents.tune rl --algo sac --env DPCraneResidual-v0 --n-trials 20
optuna-dashboard sqlite:///runs/tune/<study>/study.db   # pip install optuna-dashboard
```

See `agents/README.md` (Tuning) for storage, workers, heartbeats and outputs.
"""


def render(c: Campaign, summaries, table3, comparisons, timing: dict, tuned_files: dict) -> str:
    """The Markdown page."""
    p_holm = stats.holm([cmp.test.p_value for cmp in comparisons]) if comparisons else []
    t = timing
    return "\n".join(
        [
            "# Tuning: the best fixed gains",
            "",
            f"Generated by `{t['command']}` ({t['date']}); do not edit by hand.",
            "",
            f"Machine: {t['machine']}; load average {t['load_start']} at the start, "
            f"{t['load_end']} at the end ({t['cores']} cores, shared with other jobs). The "
            f"campaign took {t['total']:.0f} s ({t['total'] / 60:.1f} min): tuning "
            f"{t['tuning']:.0f} s in {c.jobs} worker process(es) (their CPU time: "
            f"{sum(x.cpu_seconds for x in summaries):.0f} s), the held-out evaluation "
            f"{t['evaluation']:.0f} s.",
            "",
            "These are the best *fixed* gains of NSSTC-ISM per scenario, found offline on "
            "training seeds and checked on held-out seeds against Table 3's gains: the "
            f"yardstick {c.yardstick_for} must beat.",
            "",
            "## Campaign",
            "",
            *_campaign(c),
            "",
            *_cost(c),
            "",
            "## Throughput",
            "",
            *_throughput(c, summaries, t["tuning"]),
            "",
            "## Best gains (training seeds)",
            "",
            *_best(summaries),
            "",
            "## Held-out comparison with Table 3",
            "",
            *_comparison(c, table3, comparisons, p_holm),
            "",
            "## The tuned presets",
            "",
            "Each best set is a preset file (`agents.tuning.load_preset` reads it; its record "
            "holds the study, the training cost and the held-out summary):",
            "",
            *[f"* `{path}`" for path in tuned_files.values()],
            "",
            _USAGE,
        ]
    )


def _load() -> str:
    try:
        return ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "unknown"


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, Python {platform.python_version()}, NumPy {np.__version__}"


def _prepare_runs(runs: Path, fresh: bool, resume: bool) -> None:
    if runs.exists() and any(runs.iterdir()):
        if fresh:
            shutil.rmtree(runs)
        elif not resume:
            raise ValueError(
                f"{runs} holds an earlier campaign: pass --fresh to start over (deletes it) or "
                "--resume to continue it (its throughput then covers the new trials only)"
            )
    runs.mkdir(parents=True, exist_ok=True)


def run_report(args) -> Path:
    """Run the campaign of ``args`` and write the page and the presets; returns the page."""
    c = campaign_of(args)
    runs = Path(args.runs)
    doc, tuned_dir = Path(args.doc or c.doc), Path(args.tuned_dir)
    _prepare_runs(runs, args.fresh, args.resume)
    load_start, start = _load(), time.perf_counter()
    summaries = _tune_all(c, runs, args.progress_bar)
    tuned_at = time.perf_counter()
    table3, comparisons = _held_out(c, summaries)
    done = time.perf_counter()
    tuned_files = {}
    by_key = {(cmp.scenario, cmp.space): cmp for cmp in comparisons}
    for s in summaries:
        cmp = by_key[(s.scenario, s.space)]
        path = tuned_dir / s.scenario / s.space / "best.yml"
        write_preset(
            path,
            c.baseline,
            s.best_kwargs,
            scenario=s.scenario,
            cost=c.cost,
            study=s.name,
            training_seeds={"start": TUNE_SEED_START, "count": c.episodes},
            training_cost=s.best_value,
            held_out={
                "seeds": {"start": BENCHMARK_SEED_START, "count": c.eval_episodes},
                "cost": cmp.cost.mean,
                "table3_cost": table3[s.scenario][0].mean,
            },
            episode_duration=c.episode_duration,
            generated_by=command_of(args.preset),
        )
        tuned_files[(s.scenario, s.space)] = _display(path)
    timing = {
        "command": command_of(args.preset),
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": _machine(),
        "cores": os.cpu_count(),
        "load_start": load_start,
        "load_end": _load(),
        "total": done - start,
        "tuning": tuned_at - start,
        "evaluation": done - tuned_at,
    }
    doc.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(doc, render(c, summaries, table3, comparisons, timing, tuned_files))
    print(f"wrote {doc} ({timing['total']:.0f} s)")
    return doc


def _display(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(REPO))
    except ValueError:
        return str(path)
