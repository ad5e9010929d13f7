"""The Markdown of docs/PERFORMANCE.md and the console summary: the rates table, the
ratios against the throughput targets, where the time of one substep goes (from the
kernel timings), the memory check, and the "Before/after" section of a
``--against REV`` run. That section is written on its own (:func:`merge_section`
replaces it in the page or appends it), and a full run keeps the one already there."""

from __future__ import annotations

import numpy as np

import crane_gym

from .against import Comparison, Revision
from .collect import (
    BENCHMARK_SCENARIO,
    NAIVE,
    PPO_ADAPTER,
    PPO_DUMMY,
    SCALAR,
    SCALAR_NSSTC,
    VECTOR_SIZES,
    EpisodeRate,
    KernelCost,
    Row,
    vector_name,
)
from .headline import HEADLINE_ENVS, SUBSTEPS_PER_STEP

COMMAND = "python -m benchmarks.throughput"
#: The simulator's throughput targets (checked as ratios of this run where they are ratios).
TARGET_VECTOR_NSSTC_RATE = 1e6
TARGET_VS_NAIVE = 100.0
TARGET_VS_SCALAR = 20.0
TARGET_SCALAR_STEPS = 5000.0
#: The benchmark's vector path against its scalar path, episodes/s, per policy.
TARGET_BENCHMARK_VECTOR_VS_SCALAR = 30.0
BEFORE_AFTER = "## Before/after"


def fmt_rate(x: float) -> str:
    return f"{x:,.0f}"


def ratios(rows: list[Row]) -> list[tuple[str, float, float | None]]:
    """(description, value, target or None) for the throughput targets."""
    by = {r.name: r.substeps_per_s for r in rows}
    naive, scalar, scalar_nsstc = by[NAIVE], by[SCALAR], by[SCALAR_NSSTC]
    big = by[vector_name(VECTOR_SIZES[-1], True)]
    big_plain = by[vector_name(VECTOR_SIZES[-1], False)]
    out = [
        (f"vector + NSSTC N={VECTOR_SIZES[-1]}: substeps/s", big, TARGET_VECTOR_NSSTC_RATE),
        ("  / naive reference", big / naive, TARGET_VS_NAIVE),
        ("  / scalar env", big / scalar, TARGET_VS_SCALAR),
        ("  / scalar env + NSSTC", big / scalar_nsstc, None),
        (f"vector N={VECTOR_SIZES[-1]} (no controller) / scalar env", big_plain / scalar, None),
        ("scalar env: env steps/s", scalar / SUBSTEPS_PER_STEP, TARGET_SCALAR_STEPS),
        ("scalar env / naive reference", scalar / naive, None),
    ]
    if PPO_ADAPTER in by and PPO_DUMMY in by:
        out.append(("PPO training: adapter / DummyVecEnv", by[PPO_ADAPTER] / by[PPO_DUMMY], None))
    return out


def benchmark_ratios(rates: list[EpisodeRate]) -> list[tuple[str, float, float | None]]:
    """(description, vector / scalar episodes/s, target) for each benchmark policy."""
    by = {(r.policy, r.path): r.episodes_per_s for r in rates}
    policies = dict.fromkeys(r.policy for r in rates)
    return [
        (f"benchmark, {p}: vector / scalar episodes/s", by[p, "vector"] / by[p, "scalar"],
         TARGET_BENCHMARK_VECTOR_VS_SCALAR)
        for p in policies
    ]  # fmt: skip


def benchmark_section(rates: list[EpisodeRate], duration: float | None) -> list[str]:
    """The "Benchmark" section: episodes/s of ``agents.benchmark`` on both paths."""
    length = "full-length (10 s)" if duration is None else f"{duration:g} s"
    lines = [
        "## The benchmark itself",
        "",
        f"`agents.benchmark` on `{BENCHMARK_SCENARIO}` with {length} episodes, timed end to "
        "end by `run_plan` (policy loading, the 1 kHz record and the metrics included): the "
        "vector path runs all episodes of a policy as one batch of the native vector env, "
        "the scalar path (`--scalar`) one episode at a time; both give the same metrics. "
        "Each row is the best of the interleaved rounds.",
        "",
        "| policy | path | episodes | episodes/s |",
        "|---|---|---:|---:|",
    ]
    lines += [f"| {r.policy} | {r.path} | {r.episodes} | {r.episodes_per_s:.2f} |" for r in rates]
    return lines


def where_time_goes(rows: list[Row], kernels: list[KernelCost]) -> list[str]:
    """Generated sentences and a table on per-substep costs (no number typed by hand)."""
    by = {r.name: r.substeps_per_s for r in rows}
    n = VECTOR_SIZES[-1]
    plain, nsstc = by[vector_name(n, False)], by[vector_name(n, True)]
    per_plain, per_nsstc = 1e6 / plain, 1e6 / nsstc  # microseconds per instance-substep
    small = by[vector_name(VECTOR_SIZES[0], False)]
    batch_us = n * per_nsstc
    rk4, _, control = (k.traced_us for k in kernels)
    lines = [
        f"At N={n} one instance-substep costs {per_plain:.2f} us without a controller and "
        f"{per_nsstc:.2f} us with NSSTC. Every cost is NumPy calls over (N,) arrays, paid "
        f"once per substep for all instances: at N={VECTOR_SIZES[0]} a substep costs "
        f"{1e6 / small:.0f} us, almost all of it per-call overhead, which N={n} amortises. "
        f"The naive reference spends {1e6 / by[NAIVE]:.0f} us per substep, the scalar env "
        f"{1e6 / by[SCALAR]:.1f} us (straight-line RK4 traced from `physics.py`, see "
        "`crane_gym/straight_line.py`).",
        "",
        f"The pieces of one substep of the N={n} NSSTC row ({batch_us:.0f} us for the whole "
        f"batch), timed alone in the same run: the RK4 substep {rk4:.0f} us "
        f"({100 * rk4 / batch_us:.0f}%), the controller step {control:.0f} us "
        f"({100 * control / batch_us:.0f}%); the rest "
        f"({100 * max(batch_us - rk4 - control, 0.0) / batch_us:.0f}%) is the disturbances, "
        "the input and finiteness checks and, once per env step, the observation, reward "
        "and info. The traced kernels against the same computation written generically "
        "in `physics.py` (one NumPy call per operation, fresh temporaries):",
        "",
        f"| kernel, N={n} | traced [us/call] | generic [us/call] | speed-up |",
        "|---|---:|---:|---:|",
    ]
    for k in kernels:
        generic = "-" if k.generic_us is None else f"{k.generic_us:.0f}"
        ratio = "-" if k.generic_us is None else f"{k.generic_us / k.traced_us:.2f}"
        lines.append(f"| {k.name} | {k.traced_us:.0f} | {generic} | {ratio} |")
    return lines


def machine_text(meta: dict) -> str:
    return (
        f"Machine: {meta['cpu']}, {meta['cores']} cores shared with other jobs "
        f"(load average {meta['load_start']} at the start, {meta['load_end']} at the end); "
        f"Python {meta['python']}, NumPy {np.__version__}, crane-gym {crane_gym.__version__}."
    )


def rates_table(rows: list[Row]) -> list[str]:
    lines = ["| configuration | substeps/s | env steps/s | note |", "|---|---:|---:|---|"]
    lines += [
        f"| {r.name} | {fmt_rate(r.substeps_per_s)} | {fmt_rate(r.env_steps_per_s)} | {r.note} |"
        for r in rows
    ]
    return lines


def targets_table(checks) -> list[str]:
    lines = ["| quantity | value | target | met |", "|---|---:|---:|---|"]
    for name, value, target in checks:
        shown = fmt_rate(value) if value >= 1000 else f"{value:.2f}"
        if target is None:
            lines.append(f"| {name.strip()} | {shown} | - | - |")
        else:
            tshown = fmt_rate(target) if target >= 1000 else f"{target:g}"
            met = "yes" if value >= target else "no"
            lines.append(f"| {name.strip()} | {shown} | {tshown} | {met} |")
    return lines


def render_markdown(rows, kernels, memory, checks, meta, benchmark=None) -> str:
    """The page; ``benchmark`` is ``(episode rates, episode duration)`` or ``None``."""
    lines = [
        "# Performance",
        "",
        f"Generated by `{COMMAND}` ({meta['mode']} run, {meta['date']}); do not edit by hand.",
        "",
        machine_text(meta) + " Everything runs in one process on one thread. The simulator "
        f"rows are timed in {meta['rounds']} interleaved rounds (each configuration once per "
        "round, the best round kept), so a burst of load from other jobs hits all rows alike. "
        "On a shared machine the absolute rates move with the load; compare the ratios, which "
        "come from the same run.",
        "",
        "A substep is one 1 ms RK4 step of one crane; an env step is "
        f'{SUBSTEPS_PER_STEP} substeps. "+ NSSTC" runs the batched NSSTC-ISM controller '
        "at every substep (`DPCraneResidual-v0` with zero residual). PPO rows are "
        "end-to-end training (rollouts and gradient updates) with SB3 defaults except "
        "`n_steps`, `n_epochs=2`.",
        "",
        *rates_table(rows),
        "",
        "## Ratios and targets",
        "",
        *targets_table(checks),
        "",
        f"The naive reference agrees with `physics.rk4_step` to {meta['naive_agreement']:.1e} "
        "per substep (it is the same model, written the textbook way).",
        "",
        "## Where the time goes",
        "",
        *where_time_goes(rows, kernels),
    ]
    if memory is not None:
        lines += ["", *memory_section(memory)]
    if benchmark is not None:
        lines += ["", *benchmark_section(*benchmark)]
    return "\n".join(lines) + "\n"


def memory_section(memory) -> list[str]:
    first, last = memory["checkpoints"][1], memory["checkpoints"][-1]
    return [
        "## Memory",
        "",
        f"The vector env ran {memory['instance_steps']:,} instance-steps (random actions, "
        "0.5 s episodes, so many autoresets). Memory at steps of the run (RSS is the "
        "whole process's, everything loaded before included):",
        "",
        *_memory_table(memory),
        "",
        f"tracemalloc peak: {memory['traced_peak']:.2f} MiB. From step "
        f"{first[0]:,} to the end RSS changed by {last[1] - first[1]:+.2f} MiB and "
        f"tracemalloc by {last[2] - first[2]:+.3f} "
        "MiB; what grows before that is warm-up (allocator pools, first autoresets).",
    ]


def _memory_table(memory) -> list[str]:
    steps = [f"step {k:,}" for k, _, _ in memory["checkpoints"]]
    rss = [f"{r:.1f}" for _, r, _ in memory["checkpoints"]]
    traced = [f"{t:.2f}" for _, _, t in memory["checkpoints"]]
    return [
        f"| measure ({memory['envs']} envs) | " + " | ".join(steps) + " |",
        "|---|" + "---:|" * len(steps),
        "| RSS [MiB] | " + " | ".join(rss) + " |",
        "| tracemalloc current [MiB] | " + " | ".join(traced) + " |",
    ]


# Before/after ---------------------------------------------------------------------------------
def headline_rows(comparison: Comparison) -> list[tuple[str, float, float]]:
    """``(quantity, before, after)`` for the headline rows and their ratio."""
    before, after = comparison.rates["before"], comparison.rates["after"]

    def steps(side):
        return side["scalar"] / SUBSTEPS_PER_STEP

    def ratio(side):
        return side["vector_nsstc"] / side["scalar"]

    vector = f"{vector_name(HEADLINE_ENVS, True)}: substeps/s"
    return [
        (f"{SCALAR}: env steps/s", steps(before), steps(after)),
        (vector, before["vector_nsstc"], after["vector_nsstc"]),
        ("vector + NSSTC / scalar env (substeps/s)", ratio(before), ratio(after)),
    ]


def revision_text(revision: Revision) -> str:
    if revision.label == "working tree":
        changes = ", with uncommitted changes" if revision.dirty else ""
        return f"the working tree (HEAD `{revision.commit[:10]}`{changes}: {revision.subject})"
    named = "" if revision.commit.startswith(revision.label) else f"`{revision.label}` = "
    return f"{named}`{revision.commit[:10]}` ({revision.subject})"


def before_after_section(comparison: Comparison, meta: dict) -> str:
    """The "Before/after" section of a ``--against`` run."""
    before, after = comparison.before, comparison.after
    lines = [
        BEFORE_AFTER,
        "",
        f"Generated by `{COMMAND} --against {before.label}` ({meta['mode']} run, "
        f"{meta['date']}); do not edit by hand. Before: {revision_text(before)}; after: "
        f"{revision_text(after)}. Each side runs in its own process from its own tree "
        "(checked out into a temporary git worktree), the same timing loop for both; "
        f"the two are timed in {comparison.rounds} interleaved rounds of "
        f"{comparison.block_seconds:g} s per row, the best round of each kept. "
        + machine_text(meta),
        "",
        f"| quantity | before (`{before.commit[:10]}`) | after (working tree) | after / before |",
        "|---|---:|---:|---:|",
    ]
    for name, old, new in headline_rows(comparison):
        shown = fmt_rate if min(old, new) >= 1000 else (lambda x: f"{x:.2f}")
        lines.append(f"| {name} | {shown(old)} | {shown(new)} | {new / old:.2f} |")
    return "\n".join(lines) + "\n"


def split_section(text: str, heading: str = BEFORE_AFTER) -> tuple[str, str]:
    """``(text without the section, the section)``; a section runs to the next ``## ``."""
    start = text.find("\n" + heading + "\n")
    if start < 0:
        return text, ""
    end = text.find("\n## ", start + 1)
    end = len(text) if end < 0 else end
    rest = text[: start + 1] + text[end + 1 :]
    return rest.rstrip("\n") + "\n", text[start + 1 : end].rstrip("\n") + "\n"


def merge_section(text: str, section: str) -> str:
    """``text`` with its Before/after section replaced by ``section`` (appended if none)."""
    rest, _ = split_section(text)
    return rest + ("\n" + section if section else "")


def print_benchmark(rates: list[EpisodeRate]) -> None:
    print(f"\n{'benchmark policy':<28} {'path':<7} {'episodes':>8} {'episodes/s':>11}")
    for r in rates:
        print(f"{r.policy:<28} {r.path:<7} {r.episodes:>8} {r.episodes_per_s:>11.2f}")
    for name, value, target in benchmark_ratios(rates):
        verdict = "met" if value >= target else "NOT met"
        print(f"  {name:<62} {value:,.2f} (target {target:g}: {verdict})")


def print_table(rows, checks, kernels, memory) -> None:
    width = max(len(r.name) for r in rows)
    print(f"\n{'configuration':<{width}}  {'substeps/s':>14}  {'env steps/s':>12}")
    for r in rows:
        print(
            f"{r.name:<{width}}  {fmt_rate(r.substeps_per_s):>14}  "
            f"{fmt_rate(r.env_steps_per_s):>12}"
        )
    print("\nratios and targets:")
    for name, value, target in checks:
        verdict = "met" if target is not None and value >= target else "NOT met"
        mark = "" if target is None else f" (target {target:g}: {verdict})"
        print(f"  {name:<48} {value:,.2f}{mark}")
    print(f"\nkernels at N={VECTOR_SIZES[-1]} [us/call]: traced (generic)")
    for k in kernels:
        generic = "" if k.generic_us is None else f" ({k.generic_us:.0f})"
        print(f"  {k.name:<64} {k.traced_us:.0f}{generic}")
    if memory is not None:
        print(
            f"\nmemory over {memory['instance_steps']:,} instance-steps: RSS "
            f"{memory['rss_start']:.1f} -> {memory['rss_end']:.1f} MiB, traced "
            f"{memory['traced_start']:.2f} -> {memory['traced_end']:.2f} MiB"
        )


def print_comparison(comparison: Comparison) -> None:
    print(f"\n{'quantity':<58} {'before':>14} {'after':>14} {'after/before':>12}")
    for name, old, new in headline_rows(comparison):
        print(f"{name:<58} {old:>14,.2f} {new:>14,.2f} {new / old:>12.2f}")
