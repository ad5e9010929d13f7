"""Benchmark outputs: per-episode CSV/JSON, Markdown tables, figures and the report.

Every file is written atomically (:mod:`agents.atomic`). Numbers in the Markdown come
from the :class:`~agents.results.BenchmarkResult` and its
:class:`~agents.results.Analysis`; nothing is typed by hand.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
from pathlib import Path

import numpy as np

import crane_gym
from crane_gym.metrics import SETTLING_FRACTION, TRACKING_METRICS

from .atomic import atomic_savefig, atomic_write_text
from .provenance import SOURCE_MODULES
from .results import BETTER, COST_COLUMNS, WORSE, Analysis, BenchmarkResult, Comparison
from .scenarios import SCENARIOS, start_text
from .stats import ALPHA, CONFIDENCE, MIN_PAIRS
from .verdicts import (
    AGENT_VERDICTS,
    named_agent_verdicts,
    off_distribution_rule,
    off_distribution_verdicts,
)

__all__ = ["agent_verdicts", "markdown_tables", "write_outputs"]

#: Columns of the per-policy Markdown table (metric, header, unit): the paper's criteria
#: (eqs. 48-49) of every signal, the force's peak and chattering, and the episode costs.
TABLE_METRICS = (
    ("mae_position", "MAE x-x_d", "m"),
    ("mse_position", "MSE x-x_d", "m²"),
    ("mae_hook", "MAE θh", "rad"),
    ("mse_hook", "MSE θh", "rad²"),
    ("mae_payload", "MAE θp", "rad"),
    ("mse_payload", "MSE θp", "rad²"),
    ("mae_force", "MAE F", "N"),
    ("mse_force", "MSE F", "N²"),
    ("mae_xi", "MAE ξ", "-"),
    ("mse_xi", "MSE ξ", "-"),
    ("peak_force", "peak F", "N"),
    ("force_total_variation", "TV(F)", "N"),
    *((column, f"cost {name}", "-") for column, name in COST_COLUMNS.items()),
)
#: A cell of a metric the policy does not have (``xi`` without a sliding surface).
NONE_CELL = "-"
#: Metrics of the verdicts.
HEADLINE = (
    *TRACKING_METRICS,
    "peak_force",
)
#: The agents' target: these significantly lower, with no significantly larger peak force.
TARGET = ("mae_position", "mae_payload")
MARKS = {BETTER: "✔", WORSE: "✘"}
SIGNALS = (
    ("position", "x - x_d [m]"),
    ("hook", "θh [rad]"),
    ("payload", "θp [rad]"),
    ("force", "F_c [N]"),
    ("xi", "ξ"),
)


def fmt(x: float | None) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    if x == 0:
        return "0"
    return f"{x:.4g}"


def fmt_p(p: float) -> str:
    return f"{p:.2g}"


def _interval(mean, low, high) -> str:
    return fmt(mean) if low is None else f"{fmt(mean)} [{fmt(low)}, {fmt(high)}]"


def _json_safe(value):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _json_safe(dataclasses.asdict(value))  # CraneParams, Scenario, ...
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (np.floating,)):
        return _json_safe(float(value))
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def episodes_csv(result: BenchmarkResult) -> str:
    buf = io.StringIO()
    header = list(result.rows[0].keys()) if result.rows else []
    writer = csv.DictWriter(buf, fieldnames=header, lineterminator="\n")
    writer.writeheader()
    for row in result.rows:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    return buf.getvalue()


def metadata(result: BenchmarkResult, command: str) -> dict:
    return {
        "command": command,
        "crane_gym_version": crane_gym.__version__,
        **result.provenance,
        "time_grid": "every 1 ms physics substep: state at its start, force applied over it",
        "confidence": CONFIDENCE,
        "seeds": result.seeds,
        "reference": result.reference,
        "agent_references": list(result.agent_references),
        "skipped": result.skipped,
        "per_scenario_sources": {k: _relative(v) for k, v in result.cell_sources.items()},
        "policies": [
            {
                "label": s.label,
                "kind": s.kind,
                "env_id": s.env_id,
                "env_kwargs": s.env_kwargs,
                "source": _relative(s.source),
            }
            for s in result.specs
        ],
        "conditions": result.conditions,
        "scenarios": [_scenario_entry(s) for s in result.scenarios],
    }


def _scenario_entry(scenario) -> dict:
    """Name and start; the whole definition when it is not the registered scenario."""
    entry = {"name": scenario.name, "start": start_text(scenario)}
    if SCENARIOS.get(scenario.name) != scenario:
        entry["definition"] = scenario
    return entry


def _relative(source: str) -> str:
    """Repository-relative paths, also after a ``name@`` prefix (``nsstc@FILE``,
    ``prior@MODEL``), so outputs do not depend on the checkout location."""
    name, at, path = source.partition("@")
    if at and "/" not in name and os.sep not in name:  # a prefix, not a folder's name
        return name + at + _relative(path)
    try:
        return os.path.relpath(source) if os.path.isabs(source) else source
    except ValueError:
        return source


def episodes_json(result: BenchmarkResult, command: str, analysis: Analysis) -> str:
    data = {
        "metadata": metadata(result, command),
        "episodes": result.rows,
        **analysis.to_dict(),
        "probes": result.probes,
    }
    return json.dumps(_json_safe(data), indent=1, allow_nan=False) + "\n"


# Markdown tables --------------------------------------------------------------
def sample_size_warning(analysis: Analysis) -> str:
    """One line saying why no marks or verdicts are given; empty with enough pairs."""
    if analysis.enough_pairs:
        return ""
    return (
        f"**Too few pairs for significance:** {analysis.pairs} episodes per scenario, fewer "
        f"than the {MIN_PAIRS} pairs that significance marks and verdicts need, so none are "
        "given; the intervals and p-values below describe this sample only."
    )


def family_text(analysis: Analysis) -> str:
    """Which family the Holm correction ran over, and how many tests it holds."""
    fam = analysis.family()
    if not fam["tests"]:
        return "No paired tests (no reference policy in this run)."
    parts = [
        f"{n} tests of {_count(fam['policies_by_reference'][ref], 'policy', 'policies')} "
        f"against {ref}"
        for ref, n in fam["tests_by_reference"].items()
    ]
    return (
        f"Multiple testing: Holm correction over the family of all {fam['tests']} paired tests "
        f"of this report ({'; '.join(parts)}), that is the Wilcoxon signed-rank test on "
        f"{_count(fam['wilcoxon_metrics'], 'metric')} and the exact McNemar test on success, "
        f"on {_count(fam['scenarios'], 'scenario')}. A mark needs a Holm-adjusted p < "
        f"{ALPHA:.2g} and at least {MIN_PAIRS} pairs." + _floor_text(analysis)
    )


def _floor_text(analysis: Analysis) -> str:
    """Say so when no test of the family can be significant, however large the effect."""
    n, m = analysis.pairs, analysis.family_size
    floor = m * 2.0 ** (1 - n)  # the smallest two-sided p of n pairs is 2 / 2^n
    if floor < ALPHA:
        return ""
    return (
        f" With {n} pairs no test can give p below 2/2^{n}, so with {m} tests not even a "
        "policy that is better on every seed can reach significance."
    )


def _count(items, singular: str, plural: str | None = None) -> str:
    n = len(items)
    return f"{n} {singular if n == 1 else plural or singular + 's'}"


def _means_index(analysis: Analysis) -> dict:
    return {(r.scenario, r.policy, r.metric): r for r in analysis.means}


def policy_table(result: BenchmarkResult, analysis: Analysis, scenario: str) -> str:
    """Mean and interval of every :data:`TABLE_METRICS` column, per policy that ran here."""
    idx = _means_index(analysis)
    head = ["policy", *[f"{h} [{u}]" for _, h, u in TABLE_METRICS]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for spec in result.specs:
        if not result.ran(spec.label, scenario):
            continue
        cells = [spec.label]
        for metric, _, _ in TABLE_METRICS:
            r = idx.get((scenario, spec.label, metric))
            cells.append(NONE_CELL if r is None else _interval(r.mean, r.ci_low, r.ci_high))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def skipped_lines(result: BenchmarkResult, scenario: str | None = None) -> list[str]:
    """One line per per-scenario policy left out (of ``scenario``, or of any)."""
    return [
        f"- {s['policy']} is left out of {s['scenario']}: no `{s['path']}`; {s['command']}."
        for s in result.skipped
        if scenario is None or s["scenario"] == scenario
    ]


def settling_success_table(result: BenchmarkResult, analysis: Analysis, scenario: str) -> str:
    settling = {r.policy: r for r in analysis.settling if r.scenario == scenario}
    success = {r.policy: r for r in analysis.success if r.scenario == scenario}
    head = ["policy", "settled", "median settling [s]", "restricted mean settling [s]",
            "success", f"success rate [{CONFIDENCE:.0%} CI]"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for spec in result.specs:
        st, su = settling.get(spec.label), success.get(spec.label)
        if st is None or su is None:
            continue
        median = "not reached" if st.median is None else fmt(st.median)
        lines.append(
            f"| {spec.label} | {st.settled}/{st.n} | {median} | {fmt(st.restricted_mean)} | "
            f"{su.successes}/{su.n} | "
            f"{su.rate:.2f} [{su.ci_low:.2f}, {su.ci_high:.2f}] |"
        )
    return "\n".join(lines)


def _effect_cells(c: Comparison) -> list[str]:
    if c.test == "mcnemar":
        return [f"{c.difference:+.2f} in rate ({c.wins}:{c.losses} discordant)", "—"]
    return [_interval(c.difference, c.ci_low, c.ci_high), f"{c.rank_biserial:+.2f}"]


def paired_table(result: BenchmarkResult, analysis: Analysis, scenario: str) -> str:
    rows = [c for c in analysis.comparisons if c.scenario == scenario]
    if not rows:
        return "_no reference policy in this run_"
    head = ["policy", "vs", "metric", f"Δ mean [{CONFIDENCE:.0%} BCa CI]", "r", "win rate",
            "p (Holm)", "mark"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in rows:
        delta, r = _effect_cells(c)
        mark = MARKS.get(c.verdict, "") if analysis.enough_pairs else ""
        cells = [c.policy, c.reference, c.metric, delta, r, f"{c.win_rate:.2f}",
                 fmt_p(c.p_holm), mark]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _paired_legend(reference: str, marks: bool, agent_references=()) -> str:
    mark_text = "✔ significantly better, ✘ significantly worse" if marks else "no marks"
    also = (
        f" (the trained agents also vs {', '.join(agent_references)}, column vs)"
        if agent_references
        else ""
    )
    return (
        f"Paired comparisons vs {reference}{also} on the same seeds (Δ = policy − reference; "
        "lower is better, success higher). Δ mean with its seeded bootstrap (BCa) "
        f"{CONFIDENCE:.0%} interval; r: matched-pairs rank-biserial correlation (−1: lower on "
        "every seed; zero differences dropped, as in the test); win rate: share of seeds where "
        f"the policy is better (success: succeeds where {reference} fails), ties counting one "
        "half; p: two-sided Wilcoxon signed-rank test (success: exact McNemar test on the "
        f"discordant pairs), Holm-adjusted; {mark_text}:\n"
    )


def markdown_tables(
    result: BenchmarkResult, analysis: Analysis | None = None, preamble: bool = True
) -> str:
    """The tables of every scenario; ``preamble``: first the sample-size warning and the
    Holm family (the report says both in its own sections)."""
    analysis = result.analyse() if analysis is None else analysis
    parts = []
    if preamble:
        parts += [line + "\n" for line in (sample_size_warning(analysis),) if line]
        if result.reference:
            parts.append(family_text(analysis) + "\n")
    for sc in result.scenarios:
        parts.append(f"### {sc.name}: {sc.description}\n\n{start_text(sc)}\n")
        parts.append(
            f"Mean [{CONFIDENCE:.0%} seeded bootstrap (BCa) CI] over {len(result.seeds)} "
            "episodes:\n"
        )
        parts.append(policy_table(result, analysis, sc.name) + "\n")
        parts += [line + "\n" for line in skipped_lines(result, sc.name)]
        horizon = next((s.horizon for s in analysis.settling if s.scenario == sc.name), None)
        parts.append(
            f"Settling time ({SETTLING_FRACTION:.0%} band): a run that never settles is censored "
            "at the horizon "
            f"({fmt(horizon)} s, the longest episode); median and restricted "
            "mean (area under the survival curve up to the horizon) from the Kaplan–Meier "
            f"estimate. Success rate with its Clopper–Pearson {CONFIDENCE:.0%} interval:\n"
        )
        parts.append(settling_success_table(result, analysis, sc.name) + "\n")
        if result.reference:
            parts.append(
                _paired_legend(result.reference, analysis.enough_pairs, result.agent_references)
            )
            parts.append(paired_table(result, analysis, sc.name) + "\n")
    return "\n".join(parts)


def _relative_change(result, analysis: Analysis, policy, scenario, metric) -> str:
    """``-3.1 % [-3.5, -2.7]``: the paired difference as a share of the reference mean."""
    base = float(np.mean(result.values(result.reference, scenario, metric)))
    c = analysis.comparison(policy, scenario, metric)
    if not base or not math.isfinite(base) or c.ci_low is None:
        return "n/a"
    pct = [100.0 * v / base for v in (c.difference, c.ci_low, c.ci_high)]
    return f"{pct[0]:+.2g} % [{pct[1]:+.2g}, {pct[2]:+.2g}]"


def agent_verdicts(result: BenchmarkResult, analysis: Analysis | None = None) -> list[str]:
    """One plain sentence per (trained agent, scenario), from the Holm-adjusted tests.

    None below ``MIN_PAIRS`` pairs (:func:`sample_size_warning` says why)."""
    if result.reference is None:
        return []
    analysis = result.analyse() if analysis is None else analysis
    if not analysis.enough_pairs:
        return []
    ref = result.reference
    lines = []
    for spec in result.specs:
        if spec.kind != "model":
            continue
        if spec.label in AGENT_VERDICTS:
            lines += named_agent_verdicts(result, analysis, spec.label)
            continue
        for sc in result.scenarios:
            v = {m: analysis.comparison(spec.label, sc.name, m).verdict for m in HEADLINE}
            tracking = [m for m in HEADLINE if m != "peak_force"]
            better = [m for m in tracking if v[m] == BETTER]
            worse = [m for m in tracking if v[m] == WORSE]
            force_ok = v["peak_force"] != WORSE
            target = all(v[m] == BETTER for m in TARGET) and force_ok
            everything = len(better) == len(tracking) and force_ok
            peak = {WORSE: "significantly larger", BETTER: "significantly smaller"}.get(
                v["peak_force"], "not significantly different"
            )
            sizes = "; ".join(
                f"{m} {_relative_change(result, analysis, spec.label, sc.name, m)}" for m in TARGET
            )
            lines.append(
                f"- **{spec.label}** on **{sc.name}**: "
                + ("meets" if target else "does not meet")
                + f" the target (position MAE and payload-sway MAE significantly below {ref}'s "
                "without a significantly larger peak force); "
                + ("beats" if everything else "does not beat")
                + f" {ref} on all of position, hook-sway and payload-sway MAE and MSE. "
                + f"Significantly better: {', '.join(better) or 'none'}; "
                + f"significantly worse: {', '.join(worse) or 'none'}; peak force {peak}. "
                + f"Size of the change against {ref}: {sizes}."
            )
    return lines


#: What in a winner's design explains its win of a column (fixed words; the choice of
#: winner and every number come from the run). No entry: the report names no mechanism.
_SMOOTH = "a linear law with no switching term"
WHY = {
    ("pd", "mae_position"): "it drives the cart alone and ignores the sways, so nothing "
    "holds the cart back on its way to the target",
    ("pd", "force_total_variation"): _SMOOTH,
    ("pd", "mae_force"): "without sway feedback it asks for no corrective force",
    ("pd", "peak_force"): "without sway feedback it asks for no corrective force",
    ("zvd", "mae_payload"): "its shaper takes both pendulum modes out of the reference, so "
    "little sway is excited in the first place",
    ("zvd", "mae_force"): "the shaped reference moves the target in small steps",
    ("zvd", "peak_force"): "the shaped reference moves the target in small steps",
    ("zvd", "force_total_variation"): _SMOOTH,
    ("lqi", "mae_position"): "its integral action removes the offset that a constant or "
    "slowly varying force on the cart or the payload leaves under state feedback alone",
    ("lqi", "peak_force"): "its bumpless start pre-loads the integrator, so a step asks for "
    "no initial force kick",
    ("lqr", "mae_position"): "its state feedback places the closed-loop modes faster than "
    "Table 3's F",
    ("lqr", "mae_payload"): "its state feedback damps the sway modes faster than Table 3's F",
    ("lqr", "mae_force"): _SMOOTH,
    ("lqr", "force_total_variation"): _SMOOTH,
    ("designed", "mae_position"): "F, not the switching gains, sets the motion on the "
    "surface, and the designed F is faster than Table 3's",
    ("designed", "mae_payload"): "F, not the switching gains, sets the motion on the "
    "surface, and the designed F damps the sway modes faster than Table 3's",
}


#: The columns of the "who wins what" list (lower is better for all).
WIN_METRICS = (
    ("mae_position", "position MAE"),
    ("mae_payload", "payload-sway MAE"),
    ("mae_force", "force MAE"),
    ("force_total_variation", "TV(F)"),
    ("peak_force", "peak force"),
)


def _why(label: str, spec_of: dict, metric: str) -> str:
    spec = spec_of.get(label)
    if spec is None or spec.kind != "baseline":
        return ""
    name = spec.env_kwargs.get("baseline", "")
    surface = (spec.env_kwargs.get("controller_kwargs") or {}).get("surface", "table3")
    family = "designed" if surface == "designed" else name
    reason = WHY.get((family, metric))
    return f" ({reason})" if reason else ""


def winners(result: BenchmarkResult, analysis: Analysis) -> list[str]:
    """Per scenario: which policy has the lowest mean of each headline metric, and how many
    of each policy's episodes ended at a constraint; every number from the run."""
    idx = _means_index(analysis)
    spec_of = {s.label: s for s in result.specs}
    lines = []
    for sc in result.scenarios:
        stopped = []
        for spec in result.specs:
            v = result.values(spec.label, sc.name, "terminated")
            if v.size and v.sum() > 0:
                stopped.append(f"{spec.label} {int(v.sum())}/{v.size}")
        wins = []
        for metric, words in WIN_METRICS:
            cells = [
                (idx[(sc.name, s.label, metric)].mean, s.label)
                for s in result.specs
                if (sc.name, s.label, metric) in idx and s.kind != "zero"
            ]
            cells = [c for c in cells if c[0] is not None and math.isfinite(c[0])]
            if not cells:
                continue
            value, label = min(cells)
            wins.append(f"{words}: **{label}** ({fmt(value)}){_why(label, spec_of, metric)}")
        late = [
            f"{spec.label} {100 * v.max():.3g}"
            for spec in result.specs
            if (v := result.values(spec.label, sc.name, "late_position_error")).size
            and np.isfinite(v).all()
        ]
        if late:
            wins.append(
                "largest late position error over the seeds (mean abs(x - x_d) over the last "
                "2 s, in cm): " + ", ".join(late)
            )
        ended = (
            ("episodes stopped at a constraint: " + ", ".join(stopped))
            if stopped
            else ("no episode stopped at a constraint")
        )
        lines.append(f"- **{sc.name}** ({ended}). Lowest mean " + "; ".join(wins) + ".")
    return lines


# Figures --------------------------------------------------------------------
def _signal(example, name):
    if name == "position":
        return example["state"][:, 0] - example["target"]
    if name == "hook":
        return example["state"][:, 2]
    if name == "payload":
        return example["state"][:, 4]
    if name == "force":
        return example["force"]
    return example["xi"]


def response_figure(result: BenchmarkResult, scenario: str):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(SIGNALS), 1, figsize=(8, 10), sharex=True)
    for i, spec in enumerate(result.specs):
        ex = result.examples.get((spec.label, scenario))
        if ex is None:
            continue
        for ax, (name, _) in zip(axes, SIGNALS):
            sig = _signal(ex, name)
            if sig is not None:  # one colour per policy in every panel
                ax.plot(ex["t"], sig, label=spec.label, lw=1.1, color=f"C{i}")
    for ax, (_, ylabel) in zip(axes, SIGNALS):
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=3, fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{scenario}: time responses (seed {result.seeds[0]})")
    fig.tight_layout()
    return fig


def mae_mse_figure(result: BenchmarkResult, analysis: Analysis, scenario: str):
    """Bars like the paper's Figs. 6 and 9: MSE (top) and MAE (bottom) per signal."""
    import matplotlib.pyplot as plt

    idx = _means_index(analysis)
    labels = [s.label for s in result.specs]
    fig, axes = plt.subplots(2, len(SIGNALS), figsize=(14, 6))
    x = np.arange(len(labels))
    for row, kind in enumerate(("mse", "mae")):
        for col, (name, title) in enumerate(SIGNALS):
            ax = axes[row, col]
            entries = [idx.get((scenario, lab, f"{kind}_{name}")) for lab in labels]
            means = np.array([_or_zero(e and e.mean) for e in entries])
            lows = np.array([_or_zero(e and e.ci_low, e and e.mean) for e in entries])
            highs = np.array([_or_zero(e and e.ci_high, e and e.mean) for e in entries])
            ax.bar(x, means, yerr=[means - lows, highs - means], color=[f"C{i}" for i in x],
                   capsize=3)  # fmt: skip
            ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=8)
            ax.set_title(f"{kind.upper()} {title}", fontsize=9)
            ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{scenario}: MSE and MAE with {CONFIDENCE:.0%} CI ({len(result.seeds)} episodes)")
    fig.tight_layout()
    return fig


def _or_zero(value, fallback=None) -> float:
    """A finite bar height or error-bar end: ``value``, else ``fallback``, else 0."""
    for v in (value, fallback):
        if v is not None and math.isfinite(v):
            return float(v)
    return 0.0


def _figures(
    result: BenchmarkResult, analysis: Analysis, out: Path, prefix: str
) -> dict[str, list[Path]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made: dict[str, list[Path]] = {}
    for sc in result.scenarios:
        paths = []
        for kind, fig in (
            ("response", response_figure(result, sc.name)),
            ("mae_mse", mae_mse_figure(result, analysis, sc.name)),
        ):
            paths.append(
                atomic_savefig(
                    fig, out / f"{prefix}{sc.name}_{kind}.png", dpi=90, metadata={"Software": None}
                )
            )
            plt.close(fig)
        made[sc.name] = paths
    return made


def probes_table(result: BenchmarkResult) -> str:
    from .probes import PROBE_METRICS

    if not result.probes:
        return ""
    first = result.probes[0]
    head = ["agent", "env", "constant action", *[f"Δ {m}" for m in PROBE_METRICS]]
    lines = [
        f"Open-loop extreme actions on {first['scenario']} (seed {result.seeds[0]}), as the "
        "change from NSSTC alone (the zero residual, or the default gains held; "
        "`agents.probes`):\n",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for r in result.probes:
        cells = [r["policy"], f"`{r['env_id']}`", r["action"]]
        cells += [f"{fmt(r[f'delta_{m}'])} (of {fmt(r[f'zero_{m}'])})" for m in PROBE_METRICS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# Report ---------------------------------------------------------------------
def _zoo_section(result: BenchmarkResult) -> str:
    lines = []
    for spec in result.specs:
        if spec.kind != "model":
            continue
        cfg = spec.config
        lines.append(f"- **{spec.label}**: `{_relative(spec.source)}`")
        if cfg:
            lines.append(
                f"  {cfg.get('algo', '?')} on `{cfg.get('env_id')}`, "
                f"{cfg.get('total_timesteps', '?')} env steps in "
                f"{cfg.get('train_seconds', '?')} s ({cfg.get('model_selection', 'final')} model), "
                f"trained by `{cfg.get('command', '?')}`"
            )
    return "\n".join(lines) if lines else "_no trained agents in this run_"


def provenance_text(result: BenchmarkResult) -> str:
    """The metrics version and fingerprint and the source hashes, in one line."""
    prov = result.provenance
    modules = ", ".join(f"`{m}`" for m in SOURCE_MODULES)
    return (
        f"Metrics: `crane_gym.metrics` version {prov['metrics_version']}, fingerprint "
        f"`{prov['metrics_fingerprint'][:16]}`; sources of {modules}: SHA-256 "
        f"`{prov['sources_sha256'][:16]}` (full hashes in the JSON metadata)."
    )


def _conditions_lines(result: BenchmarkResult) -> list[str]:
    """A method line naming the run's conditions, if it has any."""
    conditions = _json_safe(result.conditions)
    given = {k: v for k, v in conditions.items() if v}
    if not given:
        return []
    text = "; ".join(f"{k} `{json.dumps(v, sort_keys=True)}`" for k, v in sorted(given.items()))
    return [
        f"- Conditions of every policy's env (where its id takes the keyword): {text}. "
        "`params` is the plant integrated, `nominal_params` the model the controllers know "
        "(Table 2 unless given)."
    ]


def _method(result: BenchmarkResult, analysis: Analysis) -> list[str]:
    ref = result.reference
    lines = [
        "## Method\n",
        "- Each policy runs on the env it needs: a baseline controller inside "
        "`DPCraneResidual-v0` with a zero residual (it computes the force at every 1 ms "
        "substep of each 10 ms env step, on the nominal model), the agents on the env they "
        "were trained on. All episodes of a policy and scenario run as one batch of the "
        "native vector env (`crane_gym.recording.run_batch`).",
        "- Every record is taken on the same 1 kHz grid: each physics substep's starting "
        "state and the cart force applied over it (a substep listener, "
        "`crane_gym.recording`). MAE and MSE (paper eqs. 48-49) and all other metrics are "
        "computed on that grid.",
        *_conditions_lines(result),
        "- Scenarios are those of `crane_gym.scenarios`: every policy's env is made with "
        "`scenario=<name>`. Common random numbers: episode k of a scenario uses the same seed "
        "for every policy, hence the same start and the same disturbance draws (and plant, "
        "gusts and sensor noise where the scenario has them). The seeds "
        f"({result.seeds[0]} onward) are disjoint from the training and training-eval seeds.",
        f"- Means carry seeded bootstrap (BCa) {CONFIDENCE:.0%} intervals, which stay within "
        "the range of the data. Settling time is censored at the horizon where a run never "
        "settles (Kaplan–Meier); success rates carry Clopper–Pearson intervals.",
    ]
    lines += _cost_lines(result)
    if ref:
        also = (
            f" The trained agents are also tested against {', '.join(result.agent_references)} "
            "on every scenario that has them."
            if result.agent_references
            else ""
        )
        lines.append(
            f"- Against {ref}, per seed: the two-sided Wilcoxon signed-rank test with the "
            "rank-biserial correlation and the win rate, beside the BCa interval of the mean "
            f"difference; success by the exact McNemar test.{also} " + family_text(analysis)
        )
    return [*lines, ""]


def _cost_lines(result: BenchmarkResult) -> list[str]:
    """What the cost columns are, and which per-scenario files the run used."""
    names = ", ".join(f"`{name}`" for name in COST_COLUMNS.values())
    lines = [
        f"- Cost columns: the episode cost of each named preset of `crane_gym.costs` ({names}; "
        "`episode_cost` of `cost_metrics` on the 1 kHz record, with the episode's horizon). "
        "The envs' rewards are these costs per second, so they compare every policy on what "
        "the agents optimise. A policy without a sliding variable adds 0 for ξ, as in the "
        "envs' rewards; its ξ columns show -."
    ]
    if result.cell_sources or result.skipped:
        lines.append(
            "- Per-scenario policies (a `{scenario}` in the file path) use the scenario's own "
            "file; where it does not exist the policy is left out of that scenario"
            + (":" if result.skipped else " (every scenario of this run has its file).")
        )
        lines += [f"  {line}" for line in skipped_lines(result)]
    return lines


def off_distribution_section(result: BenchmarkResult, analysis: Analysis) -> list[str]:
    """The rule and one verdict line per (agent, condition)."""
    warning = sample_size_warning(analysis)
    lines = off_distribution_verdicts(result, analysis)
    return [
        "## Off the training distribution\n",
        "Each condition leaves the agents' training distribution in one way (the scenario "
        "descriptions under Tables say how). " + off_distribution_rule() + "\n",
        warning or "\n".join(lines) or "_no trained agents in this run_",
        "",
    ]


def report_markdown(
    result: BenchmarkResult,
    analysis: Analysis,
    command: str,
    figures: dict,
    report_path: Path,
    notes: str = "",
    links: dict | None = None,
    off_distribution: bool = False,
) -> str:
    rel = {
        sc: [os.path.relpath(p, report_path.parent) for p in paths] for sc, paths in figures.items()
    }
    verdicts = agent_verdicts(result, analysis)
    warning = sample_size_warning(analysis)
    parts = [
        "# Results: trained agents against the paper's controllers\n",
        f"Generated by `{command}`; do not edit by hand. {provenance_text(result)}\n",
        *[f"See also: [{title}]({path}).\n" for title, path in (links or {}).items()],
        *_method(result, analysis),
        *(off_distribution_section(result, analysis) if off_distribution else []),
        "## Who wins what\n",
        "Lowest mean over the seeds of each scenario (the zero policy left out); where a "
        "mechanism in the winner's design explains the win, the words after its name say "
        "which. Whether a difference is significant is in the paired tables below.\n",
        "\n".join(winners(result, analysis)),
        "",
        "## Verdicts\n",
        warning or "\n".join(verdicts) or "_no trained agents in this run_",
        "",
        "## Agents\n",
        _zoo_section(result),
        "",
    ]
    if result.probes:
        parts += ["## How much can the agents change?\n", probes_table(result), ""]
    if notes:
        parts += ["## What was tried\n", notes.strip(), ""]
    parts.append("## Tables\n")
    parts.append(markdown_tables(result, analysis, preamble=False))
    parts.append("## Figures\n")
    for sc in result.scenarios:
        for path in rel.get(sc.name, []):
            parts.append(f"![{sc.name}]({path})\n")
    return "\n".join(parts) + "\n"


def write_outputs(
    result: BenchmarkResult,
    out: Path,
    prefix: str = "results_",
    command: str = "",
    report: Path | None = None,
    plots: bool = True,
    notes_file: Path | None = None,
    links: dict | None = None,
    off_distribution: bool = False,
) -> list[Path]:
    """Write CSV, JSON, Markdown tables, figures and (optionally) the report."""
    out = Path(out)
    analysis = result.analyse()
    written = [
        atomic_write_text(out / f"{prefix}episodes.csv", episodes_csv(result)),
        atomic_write_text(out / f"{prefix}episodes.json", episodes_json(result, command, analysis)),
        atomic_write_text(out / f"{prefix}tables.md", markdown_tables(result, analysis)),
    ]
    figures = _figures(result, analysis, out, prefix) if plots else {}
    written += [p for paths in figures.values() for p in paths]
    if report is not None:
        notes = notes_file.read_text() if notes_file and notes_file.is_file() else ""
        text = report_markdown(
            result, analysis, command, figures, report, notes, links, off_distribution
        )
        written.append(atomic_write_text(report, text))
    return written
