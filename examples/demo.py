"""The README's demo: the paper's controllers, the classical yardsticks and the shipped agents.

    python examples/demo.py                  # under two minutes on 2 cores
    python examples/demo.py --episodes 100   # tighter confidence intervals

Runs ``agents.benchmark`` on the paper's two cases (zero initial state and
``X0 = [1.5, 0.4, 0.1, 0, 0.1, 0.1]``, 1 m target, perturbed plant) with common
random numbers: ISMC, MSTC-ISM, NSSTC-ISM (Table 3's surface and the designed one),
LQR, LQI, PD, ZVD and every trained agent found in ``agents/zoo/``, all episodes of
a policy and scenario in one batch of the native vector env. It prints the metrics
tables (means with 95 % confidence intervals, paired differences against NSSTC-ISM,
Holm-corrected marks) and writes CSV/JSON and plots to ``demo_output/``. The default
:data:`DEFAULT_EPISODES` seeds are enough pairs for a consistent difference to stay
significant after the Holm correction over all the demo's paired tests (with n
pairs no test gives p below 2/2^n); ``time python examples/demo.py`` measures the run.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from agents.benchmark import DESIGNED_PRESET
from agents.benchmark import main as benchmark_main
from agents.stats import MIN_PAIRS

ZOO = Path(__file__).resolve().parents[1] / "agents" / "zoo"
AGENTS = {"schedule": "DPCraneGainSchedule-v0", "tuning": "DPCraneTuning-v0"}
#: Seeds per policy and scenario.
DEFAULT_EPISODES = 4 * MIN_PAIRS


def shipped_agents() -> list[str]:
    """``label=path`` for each agent that has a saved model in the zoo."""
    return [
        f"{label}={ZOO / env_id}"
        for label, env_id in AGENTS.items()
        if (ZOO / env_id / "model.zip").is_file()
    ]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=DEFAULT_EPISODES)
    parser.add_argument("--out", type=Path, default=Path("demo_output"))
    args = parser.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    yardsticks = ["nsstc", "mstc", "ismc", f"nsstc-designed=nsstc@{DESIGNED_PRESET}",
                  "lqr", "lqi", "pd", "zvd"]  # fmt: skip
    policies = [*yardsticks, *shipped_agents()]
    benchmark_main([
        "--policies", *policies,
        "--scenarios", "paper-zero", "paper-nonzero",
        "--episodes", str(args.episodes),
        "--out", str(args.out),
        "--prefix", "demo_",
        "--no-probes",
    ])
    print()
    print((args.out / "demo_tables.md").read_text())
    print(f"plots and per-episode results: {args.out}/")


if __name__ == "__main__":
    main()
