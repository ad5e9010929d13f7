"""Scenarios for training and benchmarking: the registry of :mod:`crane_gym.scenarios`.

The benchmark runs scenario ``name`` by making every policy's env with
``scenario=name``. The env then draws the start from ``env.np_random`` and the
plant, the gusts, the sensor noise and the unmatched disturbance from child
streams spawned from it, in a fixed order. A seed therefore gives every policy the same episode
(common random numbers), whatever env type the policy needs.

Seed ranges are kept apart, so nothing is evaluated on the seeds it was trained on:

* training envs use ``seed + rank`` (small numbers), then unseeded resets;
* the training-time evaluation uses ``EVAL_SEED_START + k``;
* the validation of trained models on fresh episodes of their training distribution
  (``python -m agents.validate``) uses ``VALIDATION_SEED_START + k``;
* tuning (``python -m agents.tune``: the gain studies' training episodes and the RL
  studies' trial evaluations) uses ``TUNE_SEED_START + k``, below the benchmark's;
* the benchmark uses ``BENCHMARK_SEED_START + k``.
"""

from __future__ import annotations

from dataclasses import replace

from crane_gym.scenarios import SCENARIOS, ParameterRanges, Scenario, get_scenario

__all__ = [
    "BENCHMARK_SEED_START",
    "CONDITION_ENV_KWARGS",
    "EVAL_SEED_START",
    "OFF_DISTRIBUTION",
    "SCENARIOS",
    "TUNE_SEED_START",
    "VALIDATION_SEED_START",
    "Scenario",
    "benchmark_scenario",
    "get_scenario",
    "start_only",
    "start_text",
]

EVAL_SEED_START = 10_000
VALIDATION_SEED_START = 20_000
TUNE_SEED_START = 100_000
BENCHMARK_SEED_START = 1_000_000

# Off the agents' training distribution ---------------------------------------------
# The agents train on the mismatch scenario's plant draws, from paper-zero, paper-nonzero
# and random-ic starts, to targets in 0.5..1.5 m, over 10 s. Each condition below keeps
# the mismatch plants and the random-ic starts and leaves that distribution in one way.
_TRAINING = replace(
    SCENARIOS["random-ic"],
    name="training-like",
    parameter_ranges=SCENARIOS["mismatch"].parameter_ranges,
)
#: Wider than training: masses x0.5..2, ropes x0.4..1.8, friction x0.3..2.
WIDE_PLANT = ParameterRanges(
    {
        "m_h": (0.5, 2.0),
        "m_p": (0.5, 2.0),
        "L1": (0.4, 1.8),
        "L2": (0.4, 1.8),
        "alpha1": (0.3, 2.0),
        "alpha2": (0.3, 2.0),
        "alpha3": (0.3, 2.0),
    }
)
OFF_DISTRIBUTION = (
    replace(
        _TRAINING,
        name="wide-plant",
        description="Random-ic starts, plant drawn wider than training: masses x0.5..2, "
        "ropes x0.4..1.8, friction x0.3..2.",
        parameter_ranges=WIDE_PLANT,
    ),
    replace(
        _TRAINING,
        name="far-target",
        description="Random-ic starts, mismatch plants, target 2 m (training: 0.5..1.5 m).",
        target=2.0,
    ),
    replace(
        _TRAINING,
        name="near-target",
        description="Random-ic starts, mismatch plants, target 0.25 m (training: 0.5..1.5 m).",
        target=0.25,
    ),
    replace(
        _TRAINING,
        name="long-horizon",
        description="Random-ic starts, mismatch plants, 1 m target, 30 s episodes "
        "(training: 10 s).",
    ),
)
#: Env kwargs a condition needs beyond its Scenario (the episode length is an env keyword).
CONDITION_ENV_KWARGS = {"long-horizon": {"episode_duration": 30.0}}
_CONDITIONS = {s.name: s for s in OFF_DISTRIBUTION}


def benchmark_scenario(name: str | Scenario) -> Scenario:
    """A registered scenario or an off-distribution condition, by name."""
    if isinstance(name, str) and name in _CONDITIONS:
        return _CONDITIONS[name]
    return get_scenario(name)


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
