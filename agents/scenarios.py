"""Named start scenarios shared by training (as a start distribution) and the benchmark.

A scenario fixes how an episode starts: the initial 6-state and the target. Random
starts are drawn from a generator seeded by the episode seed alone (not from the
env's ``np_random``), so every policy sees the same start for the same seed, and
the env's own stream (the unmatched disturbance) is consumed identically.

Seed ranges are kept apart so nothing is evaluated on the seeds it was trained on:
training envs use ``seed + rank`` (small numbers, then unseeded resets),
the training-time evaluation uses ``EVAL_SEED_START + k``, the benchmark
``BENCHMARK_SEED_START + k``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crane_gym.envs.dp_crane import PAPER_NONZERO_STATE, PAPER_ZERO_STATE

__all__ = [
    "BENCHMARK_SEED_START",
    "EVAL_SEED_START",
    "SCENARIOS",
    "Scenario",
    "get_scenario",
]

EVAL_SEED_START = 10_000
BENCHMARK_SEED_START = 1_000_000
#: Separates the start-state stream from any other use of the same seed.
_START_STREAM = 0x5CE7A210


@dataclass(frozen=True)
class Scenario:
    """A start: a fixed ``initial_state``, or uniform in ``[low, high]`` per seed."""

    name: str
    description: str
    initial_state: tuple[float, ...] | None = None
    low: tuple[float, ...] | None = None
    high: tuple[float, ...] | None = None
    target: float = 1.0

    def __post_init__(self) -> None:
        fixed = self.initial_state is not None
        boxed = self.low is not None and self.high is not None
        if fixed == boxed:
            raise ValueError(f"Scenario {self.name!r} needs initial_state or low/high, not both")
        if boxed and not np.all(np.asarray(self.low) <= np.asarray(self.high)):
            raise ValueError(f"Scenario {self.name!r}: low must be <= high")

    def start_text(self) -> str:
        """The start as text, for reports (numbers come from the definition)."""
        if self.initial_state is not None:
            return f"X0 = {list(self.initial_state)}, target {self.target} m"
        return f"X0 uniform in {list(self.low)} .. {list(self.high)}, target {self.target} m"

    def initial_state_for(self, seed: int) -> np.ndarray:
        if self.initial_state is not None:
            return np.array(self.initial_state, dtype=np.float64)
        rng = np.random.default_rng([_START_STREAM, int(seed)])
        return rng.uniform(np.asarray(self.low), np.asarray(self.high))

    def reset_options(self, seed: int) -> dict:
        """``reset(options=...)`` for the episode with this seed."""
        return {"initial_state": self.initial_state_for(seed).tolist(), "target": self.target}


#: Random start box: cart anywhere from 1.5 m short of to 1 m past the 1 m target,
#: moving at up to 0.4 m/s, sways and rates up to 0.1 (the paper's nonzero magnitudes).
_RANDOM_LOW = (-0.5, -0.4, -0.1, -0.1, -0.1, -0.1)
_RANDOM_HIGH = (2.0, 0.4, 0.1, 0.1, 0.1, 0.1)

SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("paper-zero", "the paper's zero initial state (Sect. 4)", PAPER_ZERO_STATE),
        Scenario(
            "paper-nonzero", "the paper's nonzero initial state (Sect. 4)", PAPER_NONZERO_STATE
        ),
        Scenario("random-ic", "uniform random start per seed", low=_RANDOM_LOW, high=_RANDOM_HIGH),
    )
}


def get_scenario(name: str) -> Scenario:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; choose from {sorted(SCENARIOS)}") from None
