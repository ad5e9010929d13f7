"""Benchmark policies on named scenarios with common random numbers.

Example (regenerates ``docs/RESULTS.md`` and ``docs/figures/results_*``)::

    python -m agents.benchmark --preset results

or any mix, under any condition::

    python -m agents.benchmark --policies nsstc ismc zero agents/zoo/DPCraneGainSchedule-v0 \\
        --scenarios paper-zero random-ic --episodes 100 --plant m_p=9.0 --target 1.5

Every policy runs episode ``k`` of a scenario with seed ``seed_start + k``: the same
start, plant, gusts, sensor noise and disturbance stream, all drawn from the
instance's generator (and the streams spawned from it) seeded by ``reset(seed=...)``
(:mod:`agents.scenarios`). All episodes of a (policy, scenario) run as one batch of
the env's native vector env (at most :data:`MAX_BATCH` at once), which equals that
many scalar envs; ``scalar=True`` (``--scalar``) runs them one at a time on scalar
envs instead, with the same per-episode metrics to rounding
(``tests/test_vector_benchmark.py``).
Each policy runs on the env it needs (a baseline inside ``DPCraneResidual-v0`` with
a zero residual, an agent on the env it was trained on) and every record is taken
at the 1 kHz physics substep grid (:mod:`agents.rollout`), so all metrics compare
like with like.

Conditions apply to every policy's env: ``env_kwargs`` (``--env-kwargs``,
``--plant``, ``--nominal``) where the policy's env id takes the keyword, and reset
``options`` (``--target``, ``--initial-state``) in every episode. ``params`` is the
plant alone; the controllers keep ``nominal_params`` (Table 2 unless set), so a
plant change is a model mismatch.
"""

from __future__ import annotations

import argparse
import inspect
import math
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cache
from pathlib import Path

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator
from tqdm.auto import tqdm

import baselines
import crane_gym
from crane_gym.config import CraneConfig
from crane_gym.params import TABLE2, CraneParams

from . import ZOO_DIR
from .cli import TRUST_EPILOG, HelpFormatter
from .envs import check_env_id, parse_env_kwargs
from .policies import (
    PolicySpec,
    ScenarioPolicy,
    batch_predictor,
    is_scenario_policy,
    load_policy_spec,
    load_scenario_policy,
)
from .results import COST_COLUMNS, METRIC_COLUMNS, BenchmarkResult
from .rollout import run_scalar_episodes, run_vector_episodes
from .scenarios import (
    BENCHMARK_SEED_START,
    CONDITION_ENV_KWARGS,
    OFF_DISTRIBUTION,
    SCENARIOS,
    Scenario,
    benchmark_scenario,
)
from .stats import MIN_PAIRS

__all__ = [
    "DEFAULT_EPISODES",
    "MAX_BATCH",
    "PRESETS",
    "build_parser",
    "main",
    "BenchmarkPlan",
    "plan_benchmark",
    "policy_env_kwargs",
    "run_benchmark",
    "run_plan",
]

#: Episodes per policy and scenario of a plain run: enough pairs for significance marks.
DEFAULT_EPISODES = 2 * MIN_PAIRS
#: Most episodes in one vector env: its 1 kHz record holds about 1 MB per 10 s episode.
MAX_BATCH = 128
#: NSSTC-ISM on the LQR-designed surface, as a baseline file.
DESIGNED_PRESET = Path(baselines.__file__).resolve().parent / "presets" / "nsstc_designed.yml"
#: Plot samples: every 10th substep (10 ms) is plenty for time responses.
PLOT_STRIDE = 10
#: Env keywords that are not conditions: they choose the policy or the scenario.
NOT_CONDITIONS = {
    "scenario": "--scenarios (or Scenario objects)",
    "baseline": "the policy name",
    "controller_kwargs": "a baseline file, name@file.yml",
}

#: The best fixed NSSTC gains of each scenario's Optuna study (``agents.tune report``).
TUNED_DIR = Path(__file__).resolve().parent / "tuned"
#: The shipped agents (trained on the mismatch plants from paper-zero, paper-nonzero and
#: random-ic starts, targets 0.5..1.5 m, 10 s episodes).
AGENTS = [
    f"schedule={ZOO_DIR / 'DPCraneGainSchedule-v0'}",
    f"tuning={ZOO_DIR / 'DPCraneTuning-v0'}",
]
#: The open-loop schedule the gain-schedule agent acts around, alone (its zero action):
#: what the agent's learned residual adds is its difference to this.
SCHEDULE_PRIOR = f"schedule-prior=prior@{ZOO_DIR / 'DPCraneGainSchedule-v0'}"
#: NSSTC with the scenario's tuned theta/gamma and with all its tuned gains (both on the
#: paper cost), and with all gains and a fixed F blend tuned on the gain-schedule
#: agent's reward (the positioning cost), without and with the blend force limit.
TUNED_POLICIES = [
    f"nsstc-tuned=nsstc@{TUNED_DIR / '{scenario}' / 'theta-gamma' / 'best.yml'}",
    f"nsstc-tuned-gains=nsstc@{TUNED_DIR / '{scenario}' / 'gains' / 'best.yml'}",
    f"nsstc-tuned-schedule=nsstc@{TUNED_DIR / '{scenario}' / 'schedule' / 'best.yml'}",
    "nsstc-tuned-schedule-limited="
    f"nsstc@{TUNED_DIR / '{scenario}' / 'schedule-limited' / 'best.yml'}",
]
#: The yardsticks and the shipped agents, in every results page.
RESULTS_POLICIES = [
    "nsstc",
    "mstc",
    "ismc",
    f"nsstc-designed=nsstc@{DESIGNED_PRESET}",
    *TUNED_POLICIES,
    "lqr",
    "lqi",
    "pd",
    "zvd",
    "zero",
    SCHEDULE_PRIOR,
    *AGENTS,
]
#: The agents are also tested against these (where the run has them), in the same
#: Holm family as the tests against the reference.
DEFAULT_AGENT_REFERENCES = (
    "nsstc-tuned",
    "nsstc-tuned-gains",
    "nsstc-tuned-schedule",
    "nsstc-tuned-schedule-limited",
)

# ``results``: the training distribution's cases (paper starts, the mismatch plants) and
# the noisy sensors; ``scenarios``: the other named scenarios, random-ic among them (the
# agents were trained on its starts, but the paper's controllers were not tuned there);
# ``off-distribution``: conditions outside the agents' training distribution.
PRESETS = {
    "results": {
        "policies": RESULTS_POLICIES,
        "scenarios": ["paper-zero", "paper-nonzero", "mismatch", "noisy"],
        "episodes": 100,
        "out": "docs/figures",
        "report": "docs/RESULTS.md",
        "probes": True,
        "notes": str(ZOO_DIR / "NOTES.md"),
        "links": {"Off the training distribution": "RESULTS_OFFDIST.md"},
    },
    "scenarios": {
        "policies": RESULTS_POLICIES,
        "scenarios": ["random-ic", "wind", "s-curve"],
        "episodes": 100,
        "out": "docs/figures",
        "prefix": "scenarios_",
        "report": "docs/RESULTS_SCENARIOS.md",
        "probes": False,
    },
    "off-distribution": {
        "policies": [
            "nsstc",
            f"nsstc-designed=nsstc@{DESIGNED_PRESET}",
            "lqr",
            SCHEDULE_PRIOR,
            *AGENTS,
        ],
        "scenarios": [s.name for s in OFF_DISTRIBUTION],
        "episodes": 100,
        "out": "docs/figures",
        "prefix": "offdist_",
        "report": "docs/RESULTS_OFFDIST.md",
        "probes": False,
        "off_distribution": True,
    },
}
#: ``--preset all`` runs every preset in turn: the one command behind every results page.
ALL_PRESETS = "all"


def _downsample(traj) -> dict:
    """Every :data:`PLOT_STRIDE`-th sample, copied: a view would keep the whole batch's
    record alive."""
    s = slice(None, None, PLOT_STRIDE)
    return {
        "t": traj.t[s].copy(),
        "state": traj.state[s].copy(),
        "force": traj.force[s].copy(),
        "xi": None if traj.xi is None else traj.xi[s].copy(),
        "target": traj.target,
    }


# Conditions -----------------------------------------------------------------------
@cache
def env_keywords(env_id: str) -> frozenset[str]:
    """The keywords ``gym.make(env_id, ...)`` takes: its entry point's named
    parameters and, for a crane-gym id, every crane keyword."""
    entry = gym.spec(env_id).entry_point
    creator = load_env_creator(entry) if isinstance(entry, str) else entry
    named = {
        p.name
        for p in inspect.signature(creator).parameters.values()
        if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
    }
    if env_id in crane_gym.ENV_IDS:
        named |= {"params", *CraneConfig.keywords()}
    return frozenset(named)


def check_conditions(specs: Sequence[PolicySpec], env_kwargs: dict) -> None:
    """ValueError for a condition keyword that chooses a policy or scenario, or that
    no policy's env takes."""
    for key in env_kwargs:
        if key in NOT_CONDITIONS:
            raise ValueError(
                f"env kwarg {key!r} is not a condition; set it with {NOT_CONDITIONS[key]}"
            )
        if not any(key in env_keywords(s.env_id) for s in specs):
            ids = sorted({s.env_id for s in specs})
            raise ValueError(f"env kwarg {key!r} is not a keyword of any policy's env {ids}")


def policy_env_kwargs(spec: PolicySpec, env_kwargs: dict, duration: float | None = None) -> dict:
    """The policy's own env kwargs with the conditions its env id takes, and
    ``episode_duration`` if ``duration`` is given."""
    accepted = env_keywords(spec.env_id)
    kwargs = {**spec.env_kwargs, **{k: v for k, v in env_kwargs.items() if k in accepted}}
    if duration is not None:
        kwargs["episode_duration"] = duration
    return kwargs


def _check_scenarios(scenarios: Sequence[Scenario | str]) -> list[Scenario]:
    out = [benchmark_scenario(s) for s in scenarios]
    names = [s.name for s in out]
    if len(set(names)) != len(names):
        raise ValueError(f"scenario names must be unique, got {names}")
    return out


def _scenario_kwargs(spec: PolicySpec, scenario: Scenario) -> dict:
    """The env kwargs of ``spec`` on ``scenario`` (which replaces any in a model's config)."""
    return {**spec.env_kwargs, "scenario": scenario}


def _episode_horizon(env) -> float:
    """The episode length [s] of a crane env (an agent env wraps the crane as ``.env``)."""
    crane = env.unwrapped
    return float(getattr(crane, "env", crane).episode_duration)


def _check_episode_starts(cells: dict, scenarios, seed: int, options: dict | None) -> dict:
    """Make and reset every env once (scalar, cheap), so a bad condition fails before
    the first batch rather than after hours; returns each cell's episode length [s]."""
    by_name = {sc.name: sc for sc in scenarios}
    horizons = {}
    for (label, name), spec in cells.items():
        env = gym.make(spec.env_id, **_scenario_kwargs(spec, by_name[name]))
        try:
            env.reset(seed=seed, options=options)
            horizons[(label, name)] = _episode_horizon(env)
        finally:
            env.close()
    return horizons


# Running --------------------------------------------------------------------------
def _chunks(seeds: list[int]) -> list[list[int]]:
    """``seeds`` in equal consecutive batches of at most :data:`MAX_BATCH`."""
    count = -(-len(seeds) // MAX_BATCH)
    size = -(-len(seeds) // count)
    return [seeds[i : i + size] for i in range(0, len(seeds), size)]


def _vector_episodes(spec, policy, sc, seeds, options, bar):
    predict = batch_predictor(policy)
    for chunk in _chunks(seeds):
        env = gym.make_vec(
            spec.env_id,
            num_envs=len(chunk),
            vectorization_mode="vector_entry_point",
            **_scenario_kwargs(spec, sc),
        )
        try:
            yield from run_vector_episodes(env.unwrapped, chunk, predict, options)
        finally:
            env.close()
        bar.update(len(chunk))


def _scalar_episodes(spec, policy, sc, seeds, options, bar):
    env = gym.make(spec.env_id, **_scenario_kwargs(spec, sc))
    try:
        for episode in run_scalar_episodes(env, policy, seeds, options):
            yield episode
            bar.update()
    finally:
        env.close()


def _uses_vector_env(spec: PolicySpec, scalar: bool) -> bool:
    return not scalar and gym.spec(spec.env_id).vector_entry_point is not None


@dataclass(frozen=True)
class BenchmarkPlan:
    """A validated benchmark run (:func:`plan_benchmark`); :func:`run_plan` runs it."""

    specs: list[PolicySpec]  # one per label, with the run's conditions applied
    scenarios: list[Scenario]
    seeds: list[int]
    reference: str | None
    env_kwargs: dict
    options: dict | None
    scalar: bool
    #: ``(label, scenario) -> spec`` run there, with its conditions; a cell that is
    #: missing is a per-scenario policy without its file (``skipped``).
    cells: dict = field(default_factory=dict)
    skipped: list = field(default_factory=list)
    agent_references: tuple = ()
    horizons: dict = field(default_factory=dict)  # (label, scenario) -> episode length [s]
    scenario_env_kwargs: dict = field(default_factory=dict)


def tune_command(path: str, scenario: str) -> str:
    """How to make the missing tuned-gains file ``path`` of ``scenario``, in words."""
    from .tuning.report import CAMPAIGNS

    space = Path(path).parent.name
    found = [(dict(c.spaces)[space], c.cost) for c in CAMPAIGNS.values() if space in dict(c.spaces)]
    if not found:
        return f"a baseline file at `{_display_path(path)}`"
    params, cost = found[0]
    return (
        f"`python -m agents.tune gains --scenario {scenario} --params {' '.join(params)} "
        f"--cost {cost}` makes it (copy its best.yml to `{_display_path(path)}`)"
    )


def _display_path(path: str) -> str:
    try:
        return str(Path(path).resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _skip_record(label: str, scenario: str, path: str) -> dict:
    return {
        "policy": label,
        "scenario": scenario,
        "path": _display_path(path),
        "command": tune_command(path, scenario),
    }


def _representatives(items, scenarios) -> tuple[list[PolicySpec], dict, list[dict]]:
    """One spec per label, the ``(label, scenario)`` cells, and the skipped ones."""
    specs, cells, skipped = [], {}, []
    for item in items:
        if isinstance(item, ScenarioPolicy):
            unknown = [sc.name for sc in scenarios if sc.name not in {**item.specs, **item.missing}]
            if unknown:
                raise ValueError(
                    f"policy {item.label!r} was not resolved for scenario(s) {unknown}; "
                    "load it with load_scenario_policy for the run's scenarios"
                )
            present = [item.specs[sc.name] for sc in scenarios if sc.name in item.specs]
            specs += present[:1]
            cells.update({(item.label, n): s for n, s in item.specs.items()})
            skipped += [
                _skip_record(item.label, n, p) for n, p in item.missing.items()
                if n in {sc.name for sc in scenarios}
            ]  # fmt: skip
        else:
            specs.append(item)
            cells.update({(item.label, sc.name): item for sc in scenarios})
    return specs, cells, skipped


def _condition_kwargs(
    env_kwargs: dict, scenario_env_kwargs: dict, scenario: str, duration: float | None
) -> dict:
    """The run's conditions with the scenario's own (ValueError on a conflict)."""
    own = scenario_env_kwargs.get(scenario, {})
    clash = sorted(set(own) & set(env_kwargs))
    if clash or (duration is not None and "episode_duration" in own):
        raise ValueError(
            f"scenario {scenario!r} sets {sorted(own)} itself; do not give "
            f"{clash or ['duration']} for the run"
        )
    return {**env_kwargs, **own}


def _conditioned_cells(cells, scenarios, env_kwargs, scenario_env_kwargs, duration) -> dict:
    out = {}
    for (label, name), spec in cells.items():
        kwargs = _condition_kwargs(env_kwargs, scenario_env_kwargs, name, duration)
        out[(label, name)] = replace(spec, env_kwargs=policy_env_kwargs(spec, kwargs, duration))
    return out


def plan_benchmark(
    specs: Sequence[PolicySpec | ScenarioPolicy],
    scenarios: Sequence[Scenario | str],
    episodes: int,
    seed_start: int = BENCHMARK_SEED_START,
    duration: float | None = None,
    reference: str | None = "nsstc",
    *,
    env_kwargs: dict | None = None,
    options: dict | None = None,
    scalar: bool = False,
    agent_references: Sequence[str] = (),
    scenario_env_kwargs: dict | None = None,
) -> BenchmarkPlan:
    """Check the arguments of :func:`run_benchmark` (ValueError), including that every
    policy's env takes the conditions and starts an episode with ``options``.

    A :class:`~agents.policies.ScenarioPolicy` runs on the scenarios it has a file for;
    the others are ``skipped``. ``scenario_env_kwargs`` maps a scenario name to env
    kwargs of its own (``{"long-horizon": {"episode_duration": 30.0}}``)."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    labels = [s.label for s in specs]
    if len(set(labels)) != len(labels):
        raise ValueError(f"policy labels must be unique, got {labels}; use label=path")
    env_kwargs = dict(env_kwargs or {})
    scenario_env_kwargs = dict(scenario_env_kwargs or {})
    if duration is not None and "episode_duration" in env_kwargs:
        raise ValueError("give the episode length once: duration or env_kwargs['episode_duration']")
    scenarios = _check_scenarios(scenarios)
    specs, cells, skipped = _representatives(specs, scenarios)
    for own in [env_kwargs, *scenario_env_kwargs.values()]:
        check_conditions(specs, own)
    seeds = [seed_start + k for k in range(episodes)]
    specs = [replace(s, env_kwargs=policy_env_kwargs(s, env_kwargs, duration)) for s in specs]
    cells = _conditioned_cells(cells, scenarios, env_kwargs, scenario_env_kwargs, duration)
    options = dict(options) if options else None
    horizons = _check_episode_starts(cells, scenarios, seeds[0], options)
    present = {s.label for s in specs}
    reference = reference if reference in present else None
    agent_references = tuple(r for r in agent_references if r in present and r != reference)
    return BenchmarkPlan(
        specs, scenarios, seeds, reference, env_kwargs, options, scalar, cells, skipped,
        agent_references, horizons, scenario_env_kwargs,
    )  # fmt: skip


def _new_result(plan: BenchmarkPlan) -> BenchmarkResult:
    result = BenchmarkResult(
        list(plan.specs), list(plan.scenarios), list(plan.seeds), reference=plan.reference
    )
    result.agent_references = plan.agent_references
    result.skipped = list(plan.skipped)
    result.conditions = {"env_kwargs": plan.env_kwargs, "options": plan.options or {}}
    if plan.scenario_env_kwargs:
        result.conditions["scenario_env_kwargs"] = plan.scenario_env_kwargs
    result.cell_sources = {
        f"{label} / {name}": spec.source
        for (label, name), spec in plan.cells.items()
        if spec.source != next(s.source for s in plan.specs if s.label == label)
    }
    return result


def run_plan(plan: BenchmarkPlan, progress: bool = True) -> BenchmarkResult:
    """Run every policy of ``plan`` on every scenario it has, episode ``k`` with seed ``k``."""
    result = _new_result(plan)
    seeds = plan.seeds
    with tqdm(total=len(plan.cells) * len(seeds), disable=not progress, unit="ep") as bar:
        for spec in plan.specs:
            policy = spec.build()
            vector = _uses_vector_env(spec, plan.scalar)
            run = _vector_episodes if vector else _scalar_episodes
            for sc in plan.scenarios:
                cell = plan.cells.get((spec.label, sc.name))
                if cell is None:
                    continue
                horizon = plan.horizons[(spec.label, sc.name)]
                bar.set_description(f"{spec.label} / {sc.name}")
                outcomes = run(cell, policy, sc, seeds, plan.options, bar)
                for k, (seed, (traj, ret, reason)) in enumerate(zip(seeds, outcomes)):
                    result.rows.append(_row(cell, sc, k, seed, traj, ret, reason, horizon))
                    if k == 0:
                        result.examples[(spec.label, sc.name)] = _downsample(traj)
    add_excess_costs(result)
    return result


def run_benchmark(
    specs: Sequence[PolicySpec],
    scenarios: Sequence[Scenario | str],
    episodes: int,
    *,
    progress: bool = True,
    **kwargs,
) -> BenchmarkResult:
    """Run every policy on every scenario (a :class:`Scenario` or a registered name)
    for ``episodes`` seeded episodes. ``kwargs`` are :func:`plan_benchmark`'s:
    ``seed_start``, ``duration``, ``reference``, the conditions ``env_kwargs``
    (applied where each policy's env id takes them, see :func:`policy_env_kwargs`)
    and reset ``options`` (``target``, ``initial_state``) of every episode, and
    ``scalar`` to run the episodes one at a time on scalar envs instead of batched on
    the native vector env (the same metrics, much slower)."""
    return run_plan(plan_benchmark(specs, scenarios, episodes, **kwargs), progress)


def run_probes(result: BenchmarkResult) -> list[dict]:
    """:func:`agents.probes.authority_probes` for every agent env in the run (once per
    env id and kwargs), on the first scenario and seed, under the run's conditions
    (the specs carry its env kwargs)."""
    from .probes import authority_probes

    rows, done = [], set()
    scenario, seed = result.scenarios[0], result.seeds[0]
    options = result.conditions.get("options") or None
    for spec in result.specs:
        key = (spec.env_id, repr(sorted(spec.env_kwargs.items())))
        if spec.kind != "model" or key in done:
            continue
        done.add(key)
        probe = authority_probes(spec.env_id, spec.env_kwargs, scenario, seed, options)
        rows += [{"policy": spec.label, "scenario": scenario.name, **r} for r in probe]
    return rows


def episode_costs(metrics: dict) -> dict:
    """The episode cost under each preset of :data:`~agents.results.COST_COLUMNS`, from
    :func:`crane_gym.costs.cost_metrics`. Without a sliding variable its term is 0, as in
    the envs' rewards (their ``xi`` is 0 without one). A preset with excess terms
    (``crane_gym.costs.EXCESS_TERMS``) gets its other terms here and the excess over the
    reference's episode from :func:`add_excess_costs`."""
    from crane_gym.costs import episode_cost

    metrics = {"mae_xi": 0.0, **metrics}
    return {c: episode_cost(_split(name)[0], metrics) for c, name in COST_COLUMNS.items()}


@cache
def _split(name: str):
    """Preset ``name`` as ``(its other terms, its excess terms)`` (built once per name)."""
    from crane_gym.costs import EXCESS_TERMS, PRESETS

    preset = PRESETS[name]
    own = preset.replace(weights={t: 0.0 for t in preset.terms if t in EXCESS_TERMS})
    excess = preset.replace(weights={t: 0.0 for t in preset.terms if t not in EXCESS_TERMS})
    return own, excess


def add_excess_costs(result: BenchmarkResult) -> None:
    """Add to each row's cost of a preset with excess terms the excess of its episode
    over the reference policy's on the same scenario and seed (NaN where the reference
    did not run it), as the envs' twin prices it."""
    from crane_gym.costs import episode_cost, excess_metrics, needs_baseline

    priced = {c: _split(n)[1] for c, n in COST_COLUMNS.items() if needs_baseline(n)}
    if not priced:
        return
    base = {(r["scenario"], r["seed"]): r for r in result.rows if r["policy"] == result.reference}
    for row in result.rows:
        reference = base.get((row["scenario"], row["seed"]))
        excess = None if reference is None else excess_metrics(row, reference)
        for column, preset in priced.items():
            row[column] = math.nan if excess is None else row[column] + episode_cost(preset, excess)


def _row(spec, sc, k, seed, traj, ret, reason, horizon: float) -> dict:
    from crane_gym.costs import cost_metrics

    metrics = cost_metrics(traj, horizon)
    metrics.update(episode_costs(metrics))
    row = {
        "policy": spec.label,
        "scenario": sc.name,
        "episode": k,
        "seed": seed,
        "return": float(ret),
        "terminated": bool(traj.terminated),
        "termination_reason": reason,
        "duration": float(traj.t[-1] - traj.t[0] + (traj.t[1] - traj.t[0])),
    }
    row.update({m: metrics.get(m, math.nan) for m in METRIC_COLUMNS})
    if not has_sliding_variable(spec):  # the classical controllers record xi = 0
        row.update(mae_xi=math.nan, mse_xi=math.nan)
    return row


def has_sliding_variable(spec: PolicySpec) -> bool:
    """Whether the policy's force comes from a sliding-mode controller (with ``xi``)."""
    from baselines.envs import DEFAULT_BASELINE
    from baselines.registry import PAPER_CONTROLLERS

    if spec.kind == "zero":
        return False
    return spec.env_kwargs.get("baseline", DEFAULT_BASELINE) in PAPER_CONTROLLERS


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
    p.add_argument(
        "--preset",
        choices=[*sorted(PRESETS), ALL_PRESETS],
        help=f"a named full configuration; {ALL_PRESETS}: each preset in turn, with the "
        "other flags given (the command behind every results page)",
    )
    p.add_argument(
        "--policies",
        nargs="+",
        help="[label=] a controller of baselines.CONTROLLERS (nsstc, mstc, ismc, ...), "
        "optionally name@file.yml with its controller_kwargs, zero, or a path to a saved SB3 "
        f"model (.zip or folder) (default: the preset's, else {' '.join(DEFAULT_POLICIES)})",
    )
    p.add_argument(
        "--scenarios",
        nargs="+",
        help=f"from {sorted(SCENARIOS)} or the off-distribution conditions "
        f"{[s.name for s in OFF_DISTRIBUTION]} of agents.scenarios "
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
        "--env-kwargs",
        nargs="+",
        default=None,
        metavar="KEY=VALUE",
        help="conditions for every policy's env where its id takes the keyword: key=value "
        "pairs (values parsed as YAML) or one JSON object, e.g. rate_limit=2000 "
        "control_period=0.02; the plant and the nominal model have their own flags",
    )
    p.add_argument(
        "--plant",
        nargs="+",
        default=None,
        metavar="FIELD=VALUE",
        help="the plant integrated (params): Table 2 with these CraneParams fields changed, "
        "e.g. m_p=9.0; the controllers keep their nominal model, so this is a mismatch",
    )
    p.add_argument(
        "--nominal",
        nargs="+",
        default=None,
        metavar="FIELD=VALUE",
        help="the model the controllers know (nominal_params): Table 2 with these fields "
        "changed; the plant is unchanged unless --plant says otherwise",
    )
    p.add_argument(
        "--target",
        type=float,
        default=None,
        help="target cart position [m] of every episode (a reset option; default: the scenario's)",
    )
    p.add_argument(
        "--initial-state",
        type=float,
        nargs=6,
        default=None,
        metavar="X",
        help="initial state x x' theta_h theta_h' theta_p theta_p' of every episode (a reset "
        "option; default: the scenario's)",
    )
    p.add_argument(
        "--scalar",
        action="store_true",
        help="run the episodes one at a time on scalar envs (the reference the default "
        "batched vector path equals to rounding; much slower)",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=1,
        help="torch intra-op threads for the models' predictions",
    )
    p.add_argument(
        "--reference",
        default=None,
        help="policy label the paired differences compare against "
        f"(default: {DEFAULT_REFERENCE} when it is among the policies, else none)",
    )
    p.add_argument(
        "--agent-references",
        nargs="*",
        default=None,
        help="policy labels the trained agents are also compared against, in the same Holm "
        f"family (default: those of {list(DEFAULT_AGENT_REFERENCES)} among the policies)",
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
        default=None,
        help="file name prefix of the outputs (default: the preset's, else results_); "
        "they must stay inside --out",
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


def parse_params(items: Sequence[str], flag: str) -> CraneParams:
    """Table 2 with the ``field=value`` changes of ``items`` (ValueError naming ``flag``)."""
    changes = {}
    for item in items:
        key, sep, text = item.partition("=")
        try:
            changes[key.strip()] = float(text)
        except ValueError:
            sep = ""
        if not sep or not key.strip():
            raise ValueError(f"{flag} entries must look like field=number, got {item!r}")
    try:
        return TABLE2.replace(**changes)
    except ValueError as exc:
        raise ValueError(f"{flag}: {exc}") from None


def _conditions(args) -> tuple[dict, dict]:
    """``(env_kwargs, reset options)`` of the condition flags."""
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    for key, flag in (("params", "--plant"), ("nominal_params", "--nominal")):
        if key in env_kwargs:
            raise ValueError(f"--env-kwargs cannot set {key}; use {flag} field=value")
    if args.plant:
        env_kwargs["params"] = parse_params(args.plant, "--plant")
    if args.nominal:
        env_kwargs["nominal_params"] = parse_params(args.nominal, "--nominal")
    options = {}
    if args.target is not None:
        options["target"] = args.target
    if args.initial_state is not None:
        options["initial_state"] = list(args.initial_state)
    return env_kwargs, options


def _resolve_args(args, parser):
    preset = PRESETS.get(args.preset, {})
    for key in ("policies", "scenarios", "episodes", "out", "prefix", "report", "probes", "notes"):
        if getattr(args, key) is None and key in preset:
            setattr(args, key, preset[key])
    args.links = preset.get("links", {})
    args.off_distribution = preset.get("off_distribution", False)
    args.policies = args.policies or list(DEFAULT_POLICIES)
    args.scenarios = args.scenarios or list(DEFAULT_SCENARIOS)
    args.episodes = DEFAULT_EPISODES if args.episodes is None else args.episodes
    args.out = args.out or DEFAULT_OUT
    args.prefix = "results_" if args.prefix is None else args.prefix
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.duration is not None and not args.duration > 0:
        parser.error(f"--duration must be > 0, got {args.duration}")
    _check_prefix(Path(args.out), args.prefix, parser)
    try:
        scenarios = [benchmark_scenario(n) for n in args.scenarios]
        specs = _load_policies(args.policies, [s.name for s in scenarios], args.model_env)
        args.env_kwargs, args.options = _conditions(args)
    except ValueError as exc:
        parser.error(str(exc))
    if args.torch_threads < 1:
        parser.error(f"--torch-threads must be >= 1, got {args.torch_threads}")
    args.reference = _resolve_reference(args, specs, parser)
    args.agent_references = _resolve_agent_references(args, specs, parser)
    args.scenario_env_kwargs = {
        s.name: CONDITION_ENV_KWARGS[s.name] for s in scenarios if s.name in CONDITION_ENV_KWARGS
    }
    return specs, scenarios


def _load_policies(texts, scenario_names, model_env) -> list[PolicySpec | ScenarioPolicy]:
    """The ``--policies`` entries; one with ``{scenario}`` in its path per scenario."""
    out = []
    for text in texts:
        if is_scenario_policy(text):
            item = load_scenario_policy(text, scenario_names, model_env)
            envs = [s.env_id for s in item.specs.values()]
        else:
            item = load_policy_spec(text, model_env)
            envs = [item.env_id]
        for env_id in envs:
            check_env_id(env_id)
        out.append(item)
    return out


def _resolve_agent_references(args, specs, parser) -> tuple[str, ...]:
    labels = [s.label for s in specs]
    if args.agent_references is None:
        return tuple(r for r in DEFAULT_AGENT_REFERENCES if r in labels)
    unknown = [r for r in args.agent_references if r not in labels]
    if unknown:
        parser.error(f"--agent-references {unknown} are not policies of this run: {labels}")
    return tuple(args.agent_references)


def command_line(argv: Sequence[str]) -> str:
    """The command as a shell would take it back (arguments quoted where needed)."""
    return shlex.join(["python", "-m", "agents.benchmark", *argv])


def _each_preset(argv: list[str]) -> int:
    """``--preset all``: every preset in turn with the other arguments."""
    rest, skip = [], False
    for item in argv:
        if skip or item == "--preset":
            skip = not skip
            continue
        if not item.startswith("--preset="):
            rest.append(item)
    for name in PRESETS:
        print(f"preset {name}", flush=True)
        code = main(["--preset", name, *rest])
        if code:
            return code
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    if args.preset == ALL_PRESETS:
        return _each_preset(argv)
    specs, scenarios = _resolve_args(args, parser)
    started = time.perf_counter()
    try:
        plan = plan_benchmark(
            specs, scenarios, args.episodes, args.seed_start, args.duration, args.reference,
            env_kwargs=args.env_kwargs, options=args.options, scalar=args.scalar,
            agent_references=args.agent_references,
            scenario_env_kwargs=args.scenario_env_kwargs,
        )  # fmt: skip
    except ValueError as exc:
        parser.error(str(exc))
    if any(s.kind == "model" for s in plan.specs):
        import torch

        torch.set_num_threads(args.torch_threads)
    result = run_plan(plan, progress=args.progress_bar)
    if args.probes:
        result.probes = run_probes(result)
    from .report import write_outputs

    written = write_outputs(
        result,
        Path(args.out),
        prefix=args.prefix,
        command=command_line(argv),
        report=Path(args.report) if args.report else None,
        plots=args.plots,
        notes_file=Path(args.notes) if args.notes else None,
        links=args.links,
        off_distribution=args.off_distribution,
    )
    print(f"benchmark of {len(result.rows)} episodes took {time.perf_counter() - started:.0f} s")
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
