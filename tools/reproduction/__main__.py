"""Reproduce Sect. 4 of Shehu & Li (ISMC vs MSTC-ISM vs NSSTC-ISM) and write the report.

    python -m tools.reproduction            # writes docs/REPRODUCTION.md + docs/figures/
    python -m tools.reproduction --quick    # short smoke run into /tmp (not for the docs)
    python -m tools.reproduction --workers 1  # every run in this process

Every number in docs/REPRODUCTION.md comes from this command. It runs:

1. the three controllers (working ``formulation="linearized"``) on the paper's two
   cases in ``DPCraneEnv`` (perturbed plant, 1 ms RK4, controller at every substep
   through ``step_with``), seed 0;
2. the same without the unmatched disturbance (an ablation, for the chattering claim);
3. the same on further seeds with the batched simulator (``baselines.simulate``),
   to tell how robust each claim is to the random unmatched disturbance;
4. a theta x gamma sweep of NSSTC;
5. the literal ``formulation="paper"`` reading, with and without the actuator limit;
6. the classical baselines (LQR, LQI, PD, ZVD) and the paper's three on the designed
   surface (``surface="designed"``), batched on seeds 0-8, with the paper's
   disturbances and without the unmatched one, and NSSTC with its lambdas scaled.

The runs are independent jobs, spread over ``--workers`` processes; the numbers do
not depend on how many.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from tqdm import tqdm

from .collect import QUICK, Settings, collect
from .figures import draw_all
from .report import render

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
QUICK_DIR = Path("/tmp/crane_repro_quick")
#: One worker per core of the machine the docs are generated on (two).
DEFAULT_WORKERS = 2


@contextmanager
def bar(description: str, total: int) -> Iterator[Callable[[int], None]]:
    with tqdm(total=total, desc=description) as progress:
        yield progress.update


def parse(argv) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="python -m tools.reproduction",
        description=__doc__,
        formatter_class=argparse.RawTextHelpFormatter,
    )
    p.add_argument("--quick", action="store_true", help="short smoke run into --out-dir")
    p.add_argument(
        "--out-dir", type=Path, default=None, help=f"default: docs/ (--quick: {QUICK_DIR})"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=DEFAULT_WORKERS,
        help=f"worker processes for the runs (default {DEFAULT_WORKERS}; 1: no pool)",
    )
    args = p.parse_args(argv)
    if args.workers < 1:
        p.error(f"--workers must be >= 1, got {args.workers}")
    return args


def main(argv=None) -> int:
    args = parse(argv)
    settings = QUICK if args.quick else Settings()
    out_dir = args.out_dir or (QUICK_DIR if args.quick else DOCS)
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    data = collect(settings, progress=bar, workers=args.workers)
    data.runtime = time.perf_counter() - start
    draw_all(data, out_dir / "figures")
    (out_dir / "REPRODUCTION.md").write_text(render(data))
    print(
        f"wrote {out_dir / 'REPRODUCTION.md'} and {out_dir / 'figures'} in "
        f"{time.perf_counter() - start:.0f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
