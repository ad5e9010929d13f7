"""The normalising scales of the ``"paper"`` cost preset, computed and written into
:mod:`crane_gym.costs`: ``python -m tools.cost_scales`` prints them, ``--write``
rewrites the ``PAPER_SCALES`` block of ``crane_gym/costs.py``.

Each scale is the mean of its term (:data:`crane_gym.costs.SCALED_TERMS`: the ``"paper"``
and ``"motion"`` terms) under Table 3's
NSSTC-ISM on the paper's two cases, ``paper-zero`` and ``paper-nonzero``: 10 s
episodes recorded at 1 kHz, seeds :data:`CALIBRATION_SEEDS` for the unmatched
disturbance of each case. ``tests/test_costs.py`` checks that the stored scales equal
what this command computes.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np

from agents.tuning.evaluate import EpisodeSetup, GainEvaluator
from crane_gym.costs import SCALED_TERMS

COMMAND = "python -m tools.cost_scales --write"
COSTS_FILE = Path(__file__).resolve().parents[1] / "crane_gym" / "costs.py"
CASES = ("paper-zero", "paper-nonzero")
CALIBRATION_SEEDS = tuple(range(4))
DURATION = 10.0
_BLOCK = re.compile(r"(# BEGIN PAPER_SCALES[^\n]*\n)(.*?)(# END PAPER_SCALES)", re.S)


def calibration_metrics() -> list[dict[str, float]]:
    """``cost_metrics`` of Table 3 on both cases and every calibration seed."""
    rows = []
    for case in CASES:
        evaluator = GainEvaluator(EpisodeSetup("nsstc", case, DURATION), CALIBRATION_SEEDS)
        try:
            rows += evaluator.run([{}])[0]
        finally:
            evaluator.close()
    if any(r["terminated"] for r in rows):
        raise RuntimeError(
            "a Table 3 calibration episode hit a constraint; the scales would be wrong"
        )
    return rows


def compute_scales(rows: list[dict[str, float]] | None = None) -> dict[str, float]:
    """Mean of every scaled term over both cases and the calibration seeds."""
    rows = calibration_metrics() if rows is None else rows
    return {k: float(np.mean([r[k] for r in rows])) for k in SCALED_TERMS}


def source_text() -> str:
    seeds = f"seeds {CALIBRATION_SEEDS[0]}..{CALIBRATION_SEEDS[-1]}"
    return f"Table 3 NSSTC-ISM, {' and '.join(CASES)}, {DURATION:g} s at 1 kHz, {seeds}"


def block_text(scales: dict[str, float]) -> str:
    lines = ["PAPER_SCALES = {"]
    # json.dumps: double-quoted strings, as the formatter writes them
    lines += [f"    {json.dumps(k)}: {v!r}," for k, v in scales.items()]
    lines += ["}", f"PAPER_SCALES_SOURCE = {json.dumps(source_text())}", ""]
    return "\n".join(lines)


def write_scales(scales: dict[str, float], path: Path = COSTS_FILE) -> None:
    text = path.read_text()
    if not _BLOCK.search(text):
        raise RuntimeError(f"{path} has no '# BEGIN PAPER_SCALES' ... '# END PAPER_SCALES' block")
    new = _BLOCK.sub(lambda m: m.group(1) + block_text(scales) + m.group(3), text, count=1)
    path.write_text(new)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m tools.cost_scales", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--write", action="store_true", help=f"rewrite the block in {COSTS_FILE.name}")
    args = p.parse_args(argv)
    scales = compute_scales()
    print(block_text(scales), end="")
    if args.write:
        write_scales(scales)
        print(f"wrote {COSTS_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
