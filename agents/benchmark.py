"""Benchmark policies on named scenarios with common random numbers.

Example (regenerates ``docs/RESULTS.md`` and ``docs/figures/results_*``)::

    python -m agents.benchmark --preset results

or any mix::

    python -m agents.benchmark --policies nsstc ismc zero agents/zoo/DPCraneResidual-v0 \\
        --scenarios paper-zero random-ic --episodes 10 --out runs/benchmark

Every policy runs episode ``k`` of a scenario with seed ``seed_start + k`` on an env
made with ``scenario=name``: the same start, plant, gusts, sensor noise and
disturbance stream, all drawn from ``env.np_random`` (and the streams spawned from it)
seeded by ``reset(seed=...)``
(:mod:`agents.scenarios`). Each policy runs on the env
configuration it needs (baselines on ``DPCrane-v0`` with ``control_period=0.001``,
agents on the env they were trained on) but every record is taken at the 1 kHz
physics substep grid (:mod:`agents.rollout`), so all metrics compare like with like.
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import gymnasium as gym
from tqdm.auto import tqdm

from . import ZOO_DIR
from .cli import TRUST_EPILOG, HelpFormatter
from .envs import check_env_id
from .policies import PolicySpec, load_policy_spec
from .results import METRIC_COLUMNS, BenchmarkResult
from .rollout import SubstepRecorder, run_episode
from .scenarios import BENCHMARK_SEED_START, SCENARIOS, Scenario, get_scenario
from .stats import MIN_PAIRS

__all__ = ["DEFAULT_EPISODES", "PRESETS", "build_parser", "main", "run_benchmark"]

#: Episodes per policy and scenario of a plain run: enough pairs for significance marks.
DEFAULT_EPISODES = 2 * MIN_PAIRS
#: Plot samples: every 10th substep (10 ms) is plenty for time responses.
PLOT_STRIDE = 10

PRESETS = {
    "results": {
        "policies": [
            "nsstc",
            "mstc",
            "ismc",
            "zero",
            f"residual={ZOO_DIR / 'DPCraneResidual-v0'}",
            f"tuning={ZOO_DIR / 'DPCraneTuning-v0'}",
        ],
        "scenarios": ["paper-zero", "paper-nonzero", "random-ic", "mismatch"],
        "episodes": 20,
        "out": "docs/figures",
        "report": "docs/RESULTS.md",
        "probes": True,
        "notes": str(ZOO_DIR / "NOTES.md"),
    }
}


def _downsample(traj) -> dict:
    s = slice(None, None, PLOT_STRIDE)
    return {
        "t": traj.t[s],
        "state": traj.state[s],
        "force": traj.force[s],
        "xi": None if traj.xi is None else traj.xi[s],
        "target": traj.target,
    }


def _make_env(spec: PolicySpec, scenario: Scenario, duration: float | None):
    kwargs = {**spec.env_kwargs, "scenario": scenario.name}
    if duration is not None:
        kwargs["episode_duration"] = duration
    return gym.make(spec.env_id, **kwargs)


def run_benchmark(
    specs: Sequence[PolicySpec],
    scenarios: Sequence[Scenario],
    episodes: int,
    seed_start: int = BENCHMARK_SEED_START,
    duration: float | None = None,
    reference: str | None = "nsstc",
    progress: bool = True,
) -> BenchmarkResult:
    """Run every policy on every scenario for ``episodes`` seeded episodes."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise ValueError(f"policy labels must be unique, got {labels}; use label=path")
    seeds = [seed_start + k for k in range(episodes)]
    result = BenchmarkResult(
        list(specs), list(scenarios), seeds, reference=reference if reference in labels else None
    )
    bar = tqdm(total=len(specs) * len(scenarios) * episodes, disable=not progress, unit="ep")
    with bar:
        for spec in specs:
            for sc in scenarios:
                env = _make_env(spec, sc, duration)
                policy = spec.build(env)
                recorder = SubstepRecorder(env, spec.xi_source(env, policy))
                bar.set_description(f"{spec.label} / {sc.name}")
                for k, seed in enumerate(seeds):
                    traj, ret, info = run_episode(env, policy, recorder, seed, None)
                    result.rows.append(_row(spec, sc, k, seed, traj, ret, info))
                    if k == 0:
                        result.examples[(spec.label, sc.name)] = _downsample(traj)
                    bar.update()
                env.close()
    return result


def run_probes(result: BenchmarkResult, duration: float | None = None) -> list[dict]:
    """:func:`agents.probes.authority_probes` for every agent env in the run (once per
    env id and kwargs), on the first scenario and seed."""
    from .probes import authority_probes

    rows, done = [], set()
    for spec in result.specs:
        key = (spec.env_id, repr(sorted(spec.env_kwargs.items())))
        if spec.kind != "model" or key in done:
            continue
        done.add(key)
        kwargs = dict(spec.env_kwargs)
        if duration is not None:
            kwargs["episode_duration"] = duration
        probe = authority_probes(spec.env_id, kwargs, result.scenarios[0], result.seeds[0])
        rows += [{"policy": spec.label, "scenario": result.scenarios[0].name, **r} for r in probe]
    return rows


def _row(spec, sc, k, seed, traj, ret, info) -> dict:
    from crane_gym.metrics import episode_metrics

    metrics = episode_metrics(traj)
    row = {
        "policy": spec.label,
        "scenario": sc.name,
        "episode": k,
        "seed": seed,
        "return": float(ret),
        "terminated": bool(traj.terminated),
        "termination_reason": info.get("termination_reason", ""),
        "duration": float(traj.t[-1] - traj.t[0] + (traj.t[1] - traj.t[0])),
    }
    row.update({m: metrics.get(m, math.nan) for m in METRIC_COLUMNS})
    return row


# Command line ---------------------------------------------------------------
#: Used when neither the command line nor a preset names them.
DEFAULT_POLICIES = ["nsstc", "mstc", "ismc", "zero"]
DEFAULT_SCENARIOS = ["paper-zero", "paper-nonzero", "random-ic"]
DEFAULT_OUT = "runs/benchmark"
DEFAULT_REFERENCE = "nsstc"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="crane-benchmark",
        description="Benchmark baselines and trained agents on named crane scenarios.",
        epilog=TRUST_EPILOG,
        formatter_class=HelpFormatter,
    )
    p.add_argument("--preset", choices=sorted(PRESETS), help="a named full configuration")
    p.add_argument(
        "--policies",
        nargs="+",
        help="nsstc, mstc, ismc, zero, or [label=]path to a saved SB3 model (.zip or folder) "
        f"(default: the preset's, else {' '.join(DEFAULT_POLICIES)})",
    )
    p.add_argument(
        "--scenarios",
        nargs="+",
        help=f"from {sorted(SCENARIOS)} "
        f"(default: the preset's, else {' '.join(DEFAULT_SCENARIOS)})",
    )
    p.add_argument(
        "--episodes",
        type=int,
        help="episodes (seeds) per policy and scenario (default: the preset's, else the "
        "built-in count; episodes.json lists the seeds used)",
    )
    p.add_argument(
        "--seed-start",
        type=int,
        default=BENCHMARK_SEED_START,
        help="seed of episode 0; episode k uses seed-start + k for every policy",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        help="episode length [s] (default: each env's own episode_duration)",
    )
    p.add_argument(
        "--reference",
        default=None,
        help="policy label the paired differences compare against "
        f"(default: {DEFAULT_REFERENCE} when it is among the policies, else none)",
    )
    p.add_argument(
        "--model-env",
        default=None,
        help="env id for models without config.yml (default: the model's config.yml)",
    )
    p.add_argument(
        "--out",
        help="folder for the CSV/JSON/Markdown/figures "
        f"(default: the preset's, else {DEFAULT_OUT})",
    )
    p.add_argument(
        "--prefix",
        default="results_",
        help="file name prefix of the outputs; they must stay inside --out",
    )
    p.add_argument(
        "--report",
        default=None,
        help="also write a full Markdown report to this file (default: the preset's, else none)",
    )
    p.add_argument(
        "--notes",
        default=None,
        help="Markdown file included in the report as is (default: the preset's, else none)",
    )
    p.add_argument(
        "--plots",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="write the response and MAE/MSE figures",
    )
    p.add_argument(
        "--probes",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="measure the control authority of each agent's env (agents.probes) "
        "(default: the preset's, else off)",
    )
    p.add_argument(
        "--progress-bar",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="show a progress bar",
    )
    return p


def _check_prefix(out: Path, prefix: str, parser) -> None:
    """Every output file ``out/<prefix><name>`` must resolve to a path inside ``out``."""
    root = out.resolve()
    probe = (out / f"{prefix}episodes.csv").resolve()
    if Path(prefix).is_absolute() or not probe.is_relative_to(root):
        parser.error(
            f"--prefix {prefix!r} would write outside --out {str(out)!r} (to {probe.parent}); "
            "use a plain file name prefix such as 'results_'"
        )


def _resolve_reference(args, specs, parser) -> str | None:
    labels = [s.label for s in specs]
    if args.reference is None:
        return DEFAULT_REFERENCE if DEFAULT_REFERENCE in labels else None
    if args.reference not in labels:
        parser.error(
            f"--reference {args.reference!r} is not one of the policies of this run; "
            f"choose from {labels}"
        )
    return args.reference


def _resolve_args(args, parser):
    preset = PRESETS.get(args.preset, {})
    for key in ("policies", "scenarios", "episodes", "out", "report", "probes", "notes"):
        if getattr(args, key) is None and key in preset:
            setattr(args, key, preset[key])
    args.policies = args.policies or list(DEFAULT_POLICIES)
    args.scenarios = args.scenarios or list(DEFAULT_SCENARIOS)
    args.episodes = DEFAULT_EPISODES if args.episodes is None else args.episodes
    args.out = args.out or DEFAULT_OUT
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.duration is not None and not args.duration > 0:
        parser.error(f"--duration must be > 0, got {args.duration}")
    _check_prefix(Path(args.out), args.prefix, parser)
    try:
        scenarios = [get_scenario(n) for n in args.scenarios]
        specs = [load_policy_spec(p, args.model_env) for p in args.policies]
        for spec in specs:
            check_env_id(spec.env_id)
    except ValueError as exc:
        parser.error(str(exc))
    args.reference = _resolve_reference(args, specs, parser)
    return specs, scenarios


def command_line(argv: Sequence[str]) -> str:
    """The command as a shell would take it back (arguments quoted where needed)."""
    return shlex.join(["python", "-m", "agents.benchmark", *argv])


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    specs, scenarios = _resolve_args(args, parser)
    started = time.perf_counter()
    result = run_benchmark(
        specs,
        scenarios,
        args.episodes,
        seed_start=args.seed_start,
        duration=args.duration,
        reference=args.reference,
        progress=args.progress_bar,
    )
    if args.probes:
        result.probes = run_probes(result, duration=args.duration)
    from .report import write_outputs

    written = write_outputs(
        result,
        Path(args.out),
        prefix=args.prefix,
        command=command_line(argv),
        report=Path(args.report) if args.report else None,
        plots=args.plots,
        notes_file=Path(args.notes) if args.notes else None,
    )
    print(f"benchmark of {len(result.rows)} episodes took {time.perf_counter() - started:.0f} s")
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
