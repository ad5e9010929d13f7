"""Benchmark outputs: per-episode CSV/JSON, Markdown tables, figures and the report.

Every file is written atomically (:mod:`agents.atomic`). Numbers in the Markdown
come from the :class:`~agents.benchmark.BenchmarkResult`; nothing is typed by hand.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path

import numpy as np

import crane_gym
from crane_gym.metrics import METRICS_VERSION, TRACKING_METRICS

from .atomic import atomic_savefig, atomic_write_text
from .benchmark import METRIC_COLUMNS, BenchmarkResult
from .scenarios import start_text
from .stats import CONFIDENCE

__all__ = ["markdown_tables", "write_outputs"]

#: Columns of the per-policy Markdown table (metric, header, unit).
TABLE_METRICS = (
    ("mae_position", "MAE x-x_d", "m"),
    ("mse_position", "MSE x-x_d", "m²"),
    ("mae_hook", "MAE θh", "rad"),
    ("mae_payload", "MAE θp", "rad"),
    ("mse_payload", "MSE θp", "rad²"),
    ("mae_force", "MAE F", "N"),
    ("peak_force", "peak F", "N"),
    ("force_total_variation", "TV(F)", "N"),
    ("residual_payload", "resid. θp", "rad"),
)
#: Headline metrics of the paired table and the verdicts.
HEADLINE = (
    *TRACKING_METRICS,
    "peak_force",
)
#: The issue's target: these significantly lower, with no significantly larger peak force.
TARGET = ("mae_position", "mae_payload")
SIGNALS = (
    ("position", "x - x_d [m]"),
    ("hook", "θh [rad]"),
    ("payload", "θp [rad]"),
    ("force", "F_c [N]"),
    ("xi", "ξ"),
)


def fmt(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    if x == 0:
        return "0"
    return f"{x:.4g}"


def _json_safe(value):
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
        "metrics_version": METRICS_VERSION,
        "time_grid": "every 1 ms physics substep: state at its start, force applied over it",
        "confidence": CONFIDENCE,
        "seeds": result.seeds,
        "reference": result.reference,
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
        "scenarios": [{"name": s.name, "start": start_text(s)} for s in result.scenarios],
    }


def _relative(path: str) -> str:
    """Repository-relative paths so outputs do not depend on the checkout location."""
    try:
        return os.path.relpath(path) if os.path.isabs(path) else path
    except ValueError:
        return path


def episodes_json(result: BenchmarkResult, command: str) -> str:
    data = {
        "metadata": metadata(result, command),
        "episodes": result.rows,
        "summary": result.summary(),
        "paired": result.paired(),
        "probes": result.probes,
    }
    return json.dumps(_json_safe(data), indent=1, allow_nan=False) + "\n"


def _summary_index(result: BenchmarkResult) -> dict:
    return {(r["scenario"], r["policy"], r["metric"]): r for r in result.summary()}


def _cell(entry) -> str:
    if entry is None:
        return "n/a"
    mean, low, high = entry["mean"], entry["ci_low"], entry["ci_high"]
    if math.isnan(low):
        return fmt(mean)
    return f"{fmt(mean)} [{fmt(low)}, {fmt(high)}]"


def policy_table(result: BenchmarkResult, scenario: str) -> str:
    idx = _summary_index(result)
    head = ["policy", *[f"{h} [{u}]" for _, h, u in TABLE_METRICS], "settled", "success"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for spec in result.specs:
        cells = [spec.label]
        cells += [_cell(idx.get((scenario, spec.label, m))) for m, _, _ in TABLE_METRICS]
        settle = result.values(spec.label, scenario, "settling_time")
        success = result.values(spec.label, scenario, "success")
        cells.append(f"{int(np.isfinite(settle).sum())}/{settle.size}")
        cells.append(f"{int(success.sum())}/{success.size}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def paired_table(result: BenchmarkResult, scenario: str) -> str:
    rows = [r for r in result.paired() if r["scenario"] == scenario and r["metric"] in HEADLINE]
    if not rows:
        return "_no reference policy in this run_"
    head = ["policy", *[f"Δ {m}" for m in HEADLINE]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for spec in result.specs:
        if spec.label == result.reference:
            continue
        cells = [spec.label]
        for m in HEADLINE:
            r = next(x for x in rows if x["policy"] == spec.label and x["metric"] == m)
            mark = {"better": " ✔", "worse": " ✘"}.get(r["verdict"], "")
            cells.append(
                f"{fmt(r['mean_difference'])} [{fmt(r['ci_low'])}, {fmt(r['ci_high'])}]{mark}"
            )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def markdown_tables(result: BenchmarkResult) -> str:
    parts = []
    for sc in result.scenarios:
        parts.append(f"### {sc.name}: {sc.description}\n\n{start_text(sc)}\n")
        parts.append(f"Mean [{CONFIDENCE:.0%} CI] over {len(result.seeds)} episodes:\n")
        parts.append(policy_table(result, sc.name) + "\n")
        if result.reference:
            parts.append(
                f"Paired differences vs {result.reference} (policy − {result.reference}, "
                f"same seeds; bootstrap {CONFIDENCE:.0%} CI; ✔ significantly lower, "
                "✘ significantly higher):\n"
            )
            parts.append(paired_table(result, sc.name) + "\n")
    return "\n".join(parts)


def _relative_change(result, policy, scenario, metric, paired) -> str:
    """``-3.1 % [-3.5, -2.7]``: the paired difference as a share of the reference mean."""
    base = float(np.mean(result.values(result.reference, scenario, metric)))
    r = paired[(policy, scenario, metric)]
    if not base or not math.isfinite(base):
        return "n/a"
    pct = [100.0 * r[k] / base for k in ("mean_difference", "ci_low", "ci_high")]
    return f"{pct[0]:+.2g} % [{pct[1]:+.2g}, {pct[2]:+.2g}]"


def agent_verdicts(result: BenchmarkResult) -> list[str]:
    """One plain sentence per (trained agent, scenario), from the paired CIs."""
    if result.reference is None:
        return []
    paired = {(r["policy"], r["scenario"], r["metric"]): r for r in result.paired()}
    ref = result.reference
    lines = []
    for spec in result.specs:
        if spec.kind != "model":
            continue
        for sc in result.scenarios:
            v = {m: paired[(spec.label, sc.name, m)]["verdict"] for m in HEADLINE}
            tracking = [m for m in HEADLINE if m != "peak_force"]
            better = [m for m in tracking if v[m] == "better"]
            worse = [m for m in tracking if v[m] == "worse"]
            force_ok = v["peak_force"] != "worse"
            target = all(v[m] == "better" for m in TARGET) and force_ok
            everything = len(better) == len(tracking) and force_ok
            peak = {"worse": "significantly larger", "better": "significantly smaller"}.get(
                v["peak_force"], "not significantly different"
            )
            sizes = "; ".join(
                f"{m} {_relative_change(result, spec.label, sc.name, m, paired)}" for m in TARGET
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


def mae_mse_figure(result: BenchmarkResult, scenario: str):
    """Bars like the paper's Figs. 6 and 9: MSE (top) and MAE (bottom) per signal."""
    import matplotlib.pyplot as plt

    idx = _summary_index(result)
    labels = [s.label for s in result.specs]
    fig, axes = plt.subplots(2, len(SIGNALS), figsize=(14, 6))
    x = np.arange(len(labels))
    for row, kind in enumerate(("mse", "mae")):
        for col, (name, title) in enumerate(SIGNALS):
            ax = axes[row, col]
            entries = [idx.get((scenario, lab, f"{kind}_{name}")) for lab in labels]
            means = np.array([e["mean"] if e else np.nan for e in entries])
            lows = np.array([e["ci_low"] if e else np.nan for e in entries])
            highs = np.array([e["ci_high"] if e else np.nan for e in entries])
            err = np.vstack([np.nan_to_num(means - lows), np.nan_to_num(highs - means)])
            ax.bar(x, np.nan_to_num(means), yerr=err, color=[f"C{i}" for i in x], capsize=3)
            ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=8)
            ax.set_title(f"{kind.upper()} {title}", fontsize=9)
            ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{scenario}: MSE and MAE with {CONFIDENCE:.0%} CI ({len(result.seeds)} episodes)")
    fig.tight_layout()
    return fig


def _figures(result: BenchmarkResult, out: Path, prefix: str) -> dict[str, list[Path]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made: dict[str, list[Path]] = {}
    for sc in result.scenarios:
        paths = []
        for kind, maker in (("response", response_figure), ("mae_mse", mae_mse_figure)):
            fig = maker(result, sc.name)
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
        "change from the zero action, which is NSSTC alone (`agents.probes`):\n",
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


def report_markdown(result, command, figures, report_path: Path, notes: str = "") -> str:
    rel = {
        sc: [os.path.relpath(p, report_path.parent) for p in paths] for sc, paths in figures.items()
    }
    verdicts = agent_verdicts(result)
    parts = [
        "# Results: trained agents against the paper's controllers\n",
        f"Generated by `{command}`; do not edit by hand. "
        f"Metrics: `crane_gym.metrics` version {METRICS_VERSION}.\n",
        "## Method\n",
        "- Each policy runs on the env it needs: the baselines on `DPCrane-v0` with "
        "`control_period=0.001` (one controller update per 1 ms substep), the agents on the "
        "env they were trained on, with the controller running inside every substep.",
        "- Every record is taken on the same 1 kHz grid: each physics substep's starting "
        "state and the cart force applied over it (`agents.rollout.SubstepRecorder`). MAE and "
        "MSE (paper eqs. 48-49) and all other metrics are computed on that grid.",
        "- Scenarios are those of `crane_gym.scenarios`: every policy's env is made with "
        "`scenario=<name>`. Common random numbers: episode k of a scenario uses the same seed "
        "for every policy, hence the same start and the same disturbance draws (and plant, "
        "gusts and sensor noise where the scenario has them). The seeds "
        f"({result.seeds[0]} onward) are disjoint from the training and training-eval seeds.",
        f"- Means carry Student-t {CONFIDENCE:.0%} CIs; differences against "
        f"{result.reference} are paired per seed with `scipy.stats.bootstrap` (BCa) "
        f'{CONFIDENCE:.0%} CIs. "Better" means the whole CI is below zero.\n',
        "## Verdicts\n",
        "\n".join(verdicts) if verdicts else "_no trained agents in this run_",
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
    parts.append(markdown_tables(result))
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
) -> list[Path]:
    """Write CSV, JSON, Markdown tables, figures and (optionally) the report."""
    out = Path(out)
    written = [
        atomic_write_text(out / f"{prefix}episodes.csv", episodes_csv(result)),
        atomic_write_text(out / f"{prefix}episodes.json", episodes_json(result, command)),
        atomic_write_text(out / f"{prefix}tables.md", markdown_tables(result)),
    ]
    figures = _figures(result, out, prefix) if plots else {}
    written += [p for paths in figures.values() for p in paths]
    if report is not None:
        notes = notes_file.read_text() if notes_file and notes_file.is_file() else ""
        written.append(
            atomic_write_text(report, report_markdown(result, command, figures, report, notes))
        )
    return written


__all__ += ["METRIC_COLUMNS"]
