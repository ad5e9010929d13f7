"""What the reproduction runs with (:class:`Settings`, :data:`QUICK`) and what it
produces (:class:`Results`): the data the report, the claims and the figures read."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from baselines.simulate import BatchRecord

__all__ = ["QUICK", "Results", "Settings"]


@dataclass(frozen=True)
class Settings:
    duration: float = 30.0  # [s] long enough for 2 % settling (see the report)
    window: float = 10.0  # [s] the env's default episode, for the 10-s MAE/MSE table
    seeds: tuple[int, ...] = tuple(range(1, 9))
    thetas: tuple[float, ...] = (2.0, 2.5, 3.0, 4.0, 6.0, 10.0)
    gammas: tuple[float, ...] = (0.0, 1.0, 5.0, 20.0, 50.0, 200.0)
    sweep_duration: float = 10.0
    literal_duration: float = 10.0


#: A short smoke run (checks the tool, not the paper).
QUICK = Settings(
    duration=3.0,
    window=2.0,
    seeds=(1,),
    thetas=(2.0, 3.0),
    gammas=(0.0, 50.0),
    sweep_duration=1.0,
    literal_duration=2.0,
)


@dataclass
class Results:
    """Everything the report, the claims and the figures read. Keys are
    ``(case, controller)``; ``sweep`` keys ``(case, theta, gamma)``; ``literal`` keys
    ``(case, controller, "limited" | "unlimited")`` map to ``(record, row)``;
    ``variants`` keys ``(variant key, unmatched)`` map to a
    :class:`~tools.reproduction.variants.VariantBatch`."""

    settings: Settings
    runs: dict[tuple[str, str], BatchRecord]
    ablation_runs: dict[tuple[str, str], BatchRecord]
    res: dict = field(default_factory=dict)  # metrics, seed 0, full run
    res_window: dict = field(default_factory=dict)  # metrics over the first ``window`` s
    abl: dict = field(default_factory=dict)  # metrics without the unmatched disturbance
    per_seed: list[dict] = field(default_factory=list)  # ``res`` of each other seed
    agreement: float = math.nan
    agreement_duration: float = math.nan
    sweep: dict = field(default_factory=dict)
    literal: dict = field(default_factory=dict)
    peak_all: float = math.nan
    eigs: tuple = ()
    facts: dict = field(default_factory=dict)
    min_gamma_b: float = math.nan
    gamma_b0: float = math.nan
    unmatched_period: float = math.nan
    variants: dict = field(default_factory=dict)
    variant_agreement: float = math.nan
    variant_facts: dict = field(default_factory=dict)
    runtime: float = math.nan  # [s], set by the caller
