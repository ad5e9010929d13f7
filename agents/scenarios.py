"""Scenarios for training and benchmarking: the registry of :mod:`crane_gym.scenarios`.

The benchmark runs scenario ``name`` by making every policy's env with
``scenario=name``. The env then draws the start from ``env.np_random`` and the
plant, the gusts, the sensor noise and the unmatched disturbance from child
streams spawned from it, in a fixed order. A seed therefore gives every policy the same episode
(common random numbers), whatever env type the policy needs.

Seed ranges are kept apart, so nothing is evaluated on the seeds it was trained on:

* training envs use ``seed + rank`` (small numbers), then unseeded resets;
* the training-time evaluation uses ``EVAL_SEED_START + k``;
* tuning (``python -m agents.tune``: the gain studies' training episodes and the RL
  studies' trial evaluations) uses ``TUNE_SEED_START + k``, below the benchmark's;
* the benchmark uses ``BENCHMARK_SEED_START + k``.
"""

from __future__ import annotations

from crane_gym.scenarios import SCENARIOS, Scenario, get_scenario

__all__ = [
    "BENCHMARK_SEED_START",
    "EVAL_SEED_START",
    "SCENARIOS",
    "TUNE_SEED_START",
    "Scenario",
    "get_scenario",
    "start_only",
    "start_text",
]

EVAL_SEED_START = 10_000
TUNE_SEED_START = 100_000
BENCHMARK_SEED_START = 1_000_000


def start_only(scenario: Scenario) -> bool:
    """True if the scenario changes only the start and target (no plant draws, wind,
    sensor, moving reference or slew limit), so it is fully set by reset options."""
    return (
        scenario.reference == "step"
        and scenario.parameter_ranges is None
        and scenario.wind is None
        and scenario.sensor_noise is None
        and scenario.sensor_delay == 0
        and scenario.rate_limit is None
    )


def start_text(scenario: Scenario) -> str:
    """The start as text, for reports (numbers come from the definition)."""
    if scenario.initial_state is not None:
        return f"X0 = {list(scenario.initial_state)}, target {scenario.target} m"
    low = [-s for s in scenario.initial_spread]
    high = list(scenario.initial_spread)
    low[0] += scenario.initial_center
    high[0] += scenario.initial_center
    return f"X0 uniform in {low} .. {high}, target {scenario.target} m"
