"""Simulator throughput, every configuration measured side by side in one run.

    python -m benchmarks.throughput                 # full run (minutes), writes docs/PERFORMANCE.md
    python -m benchmarks.throughput --quick         # tiny sizes: checks the script, not the speed
    python -m benchmarks.throughput --against REV   # headline rows of REV vs the working tree
    python -m benchmarks.throughput --benchmark-only  # the benchmark's episodes/s (~1 min)

Rates are physics substeps per second (1 ms RK4 substeps; an env step is 10 of
them) on one process and one thread. Each rate is the best of a few interleaved rounds,
because the machines are shared: absolute numbers move with the load, the ratios
between rows of one run much less. The memory check runs the vector env for a
million instance-steps and reports RSS and traced (tracemalloc) growth.

``--against REV`` times only the headline rows (scalar DPCrane-v0 env steps/s, vector +
NSSTC at N=1024 substeps/s, their ratio) of the git revision REV and of the working
tree, each side in its own process from its own tree, interleaved round by round, and
writes the "Before/after" section of the page (the rest of the page is kept; a full
run in turn keeps that section).

``--benchmark-only`` times only the benchmark rows (``agents.benchmark`` episodes/s,
vector path against scalar path) and prints them; it writes no page.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from datetime import datetime, timezone
from pathlib import Path

from . import against, report
from .collect import QUICK, Sizes, measure_benchmark, run
from .naive import naive_agreement

DEFAULT_OUTPUT = Path(__file__).resolve().parents[2] / "docs" / "PERFORMANCE.md"


def parse(argv) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog=report.COMMAND,
        description=__doc__.split("\n")[0],
        epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="tiny sizes (checks the script only)")
    parser.add_argument(
        "--output",
        type=Path,
        default=None,
        help=f"markdown file (default {DEFAULT_OUTPUT}; quick: none)",
    )
    parser.add_argument("--no-ppo", action="store_true", help="skip the PPO rows")
    parser.add_argument("--no-memory", action="store_true", help="skip the memory check")
    parser.add_argument(
        "--benchmark-only",
        action="store_true",
        help="time only the benchmark rows (vector vs scalar episodes/s) and print them",
    )
    parser.add_argument(
        "--against",
        metavar="REV",
        default=None,
        help="a git revision: time only the headline rows of REV and of the working tree",
    )
    return parser.parse_args(argv)


def load_average() -> str:
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def run_meta(quick: bool, rounds: int, load_start: str) -> dict:
    return {
        "mode": "quick" if quick else "full",
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": platform.processor() or cpu_model(),
        "cores": os.cpu_count(),
        "load_start": load_start,
        "load_end": load_average(),
        "python": platform.python_version(),
        "rounds": rounds,
    }


def write(output: Path, text: str) -> None:
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(text)
    print(f"\nwrote {output}")


def full_run(args, sizes: Sizes, output: Path | None) -> None:
    load_start = load_average()
    rows, kernels, memory, rates = run(
        sizes, with_ppo=not args.no_ppo, with_memory=not args.no_memory
    )
    checks = report.ratios(rows) + report.benchmark_ratios(rates)
    report.print_table(rows, checks, kernels, memory)
    report.print_benchmark(rates)
    meta = run_meta(args.quick, sizes.rounds, load_start)
    meta["naive_agreement"] = naive_agreement()
    if output is not None:
        kept = report.split_section(output.read_text())[1] if output.exists() else ""
        benchmark = (rates, sizes.benchmark_duration)
        text = report.render_markdown(rows, kernels, memory, checks, meta, benchmark)
        write(output, report.merge_section(text, kept))


def side_by_side(args, sizes: Sizes, output: Path | None) -> None:
    load_start = load_average()
    comparison = against.compare(args.against, sizes.rounds, sizes.block_seconds)
    report.print_comparison(comparison)
    if output is not None:
        section = report.before_after_section(
            comparison, run_meta(args.quick, sizes.rounds, load_start)
        )
        old = output.read_text() if output.exists() else ""
        write(output, report.merge_section(old, section))


def main(argv=None) -> int:
    args = parse(argv)
    sizes = QUICK if args.quick else Sizes()
    output = args.output if args.output is not None else (None if args.quick else DEFAULT_OUTPUT)
    if args.benchmark_only:
        report.print_benchmark(measure_benchmark(sizes))
    elif args.against is not None:
        try:
            side_by_side(args, sizes, output)
        except (ValueError, RuntimeError) as exc:  # a bad revision, a child that failed
            raise SystemExit(f"{report.COMMAND}: error: {exc}") from None
    else:
        full_run(args, sizes, output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
