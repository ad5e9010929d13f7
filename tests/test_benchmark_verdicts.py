"""agents.benchmark/report/verdicts: per-scenario policy files, the cost and xi columns,
the agents' second reference in the Holm family, and the agents' verdicts."""

import math
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from agents.benchmark import PRESETS, TUNED_DIR, run_benchmark
from agents.policies import PolicySpec, load_policy_spec, load_scenario_policy
from agents.report import markdown_tables
from agents.results import (
    COST_COLUMNS,
    METRIC_COLUMNS,
    NO_DIFFERENCE,
    PAIRED_METRICS,
    WORSE,
    BenchmarkResult,
)
from agents.scenarios import OFF_DISTRIBUTION, benchmark_scenario, get_scenario
from agents.verdicts import (
    LEVER_COST,
    OFF_DISTRIBUTION_TOLERANCE,
    named_agent_verdicts,
    off_distribution_fails,
    off_distribution_verdicts,
)
from crane_gym.costs import episode_cost, excess_metrics

SHORT = 0.3  # [s]


def _tuned_copy(tmp_path: Path) -> str:
    """A tuned-gains folder holding only paper-zero's theta/gamma file; its template."""
    target = tmp_path / "paper-zero" / "theta-gamma"
    target.mkdir(parents=True)
    shutil.copy(TUNED_DIR / "paper-zero" / "theta-gamma" / "best.yml", target / "best.yml")
    return f"tuned=nsstc@{tmp_path}/{{scenario}}/theta-gamma/best.yml"


def test_scenario_policy_resolves_per_scenario_and_skips_missing_files(tmp_path):
    template = _tuned_copy(tmp_path)
    policy = load_scenario_policy(template, ["paper-zero", "random-ic"])
    assert sorted(policy.specs) == ["paper-zero"] and sorted(policy.missing) == ["random-ic"]
    scenarios = [get_scenario("paper-zero"), get_scenario("random-ic")]
    result = run_benchmark([load_policy_spec("nsstc"), policy], scenarios, episodes=2,
                           duration=SHORT, progress=False)  # fmt: skip
    assert {(r["policy"], r["scenario"]) for r in result.rows} == {
        ("nsstc", "paper-zero"), ("nsstc", "random-ic"), ("tuned", "paper-zero"),
    }  # fmt: skip
    tuned_theta = policy.specs["paper-zero"].env_kwargs["controller_kwargs"]["theta"]
    assert (
        tuned_theta != 4 and result.specs[1].env_kwargs["controller_kwargs"]["theta"] == tuned_theta
    )
    (skip,) = result.skipped
    assert (skip["policy"], skip["scenario"]) == ("tuned", "random-ic")
    assert (
        "python -m agents.tune gains --scenario random-ic --params theta gamma" in skip["command"]
    )
    tables = markdown_tables(result)
    (line,) = [x for x in tables.splitlines() if "is left out of random-ic" in x]
    assert "python -m agents.tune gains" in line
    random_ic = tables.split("### random-ic")[1].split("Settling time")[0]
    assert "| tuned |" not in random_ic and "| nsstc |" in random_ic


def test_scenario_policy_needs_a_label():
    with pytest.raises(ValueError, match="needs a label"):
        load_scenario_policy("nsstc@agents/tuned/{scenario}/gains/best.yml", ["paper-zero"])


def test_results_preset_has_the_tuned_policies_and_noisy():
    preset = PRESETS["results"]
    assert preset["scenarios"] == ["paper-zero", "paper-nonzero", "mismatch", "noisy"]
    labels = [p.partition("=")[0] for p in preset["policies"]]
    assert {"nsstc-tuned", "nsstc-tuned-gains", "schedule", "tuning"} <= set(labels)
    assert "residual" not in labels
    assert "random-ic" in PRESETS["scenarios"]["scenarios"]
    off = PRESETS["off-distribution"]["scenarios"]
    assert [benchmark_scenario(n) for n in off] == list(OFF_DISTRIBUTION)


def test_rows_have_every_cost_and_xi_only_with_a_sliding_surface(tmp_path):
    result = run_benchmark(_specs("nsstc", "lqr"), [get_scenario("paper-zero")], episodes=2,
                           duration=SHORT, progress=False)  # fmt: skip
    for row in result.rows:
        assert all(row[column] > 0 for column in COST_COLUMNS)
        assert math.isnan(row["mae_xi"]) == (row["policy"] == "lqr")
    nsstc = next(r for r in result.rows if r["policy"] == "nsstc")
    assert not nsstc["terminated"]
    assert nsstc["cost_tracking"] == pytest.approx(
        episode_cost("tracking", {**nsstc, "unfinished": 0.0})
    )
    for row in (r for r in result.rows if r["seed"] == nsstc["seed"]):
        assert not row["terminated"]
        # An excess term prices the episode over the reference's (nsstc's) on its seed.
        metrics = {"mae_xi": 0.0, **row, "unfinished": 0.0, **excess_metrics(row, nsstc)}
        for column in ("cost_tracking", "cost_motion", "cost_positioning"):  # from the row
            assert row[column] == pytest.approx(
                episode_cost(COST_COLUMNS[column], metrics), rel=1e-12
            )
    lqr_row = next(r for r in result.rows if r["policy"] == "lqr" and r["seed"] == nsstc["seed"])
    assert excess_metrics(lqr_row, nsstc)["peak_force_excess"] > 0  # the test can see it
    table = markdown_tables(result).split("Settling time")[0]
    for header in ("MSE θh [rad²]", "MAE ξ [-]", "MSE ξ [-]", "cost paper [-]",
                   "cost tracking [-]", "cost motion [-]", "cost positioning [-]", "TV(F) [N]",
                   "peak F [N]"):  # fmt: skip
        assert header in table
    lqr = next(line for line in table.splitlines() if line.startswith("| lqr |"))
    assert " | - | - | " in lqr  # its two xi cells


def test_a_models_prior_runs_alone_as_the_zero_action_in_its_env(tmp_path):
    """``prior@MODEL`` needs only the model's config.yml: its env with the zero action,
    i.e. the prior schedule playing alone."""
    import yaml

    prior = {"times": [0.0, 0.25], "values": {"surface_blend": [0.0, 0.6]}, "scale": 0.5}
    kwargs = {"control_period": 0.05, "prior": prior}
    (tmp_path / "model.zip").write_bytes(b"")
    config = {"algo": "sac", "env_id": "DPCraneGainSchedule-v0", "env_kwargs": kwargs}
    (tmp_path / "config.yml").write_text(yaml.safe_dump(config))
    spec = load_policy_spec(f"alone=prior@{tmp_path}")
    assert (spec.label, spec.kind) == ("alone", "prior")
    result = run_benchmark([spec], [get_scenario("paper-nonzero")], episodes=2, duration=SHORT,
                           progress=False, reference=None)  # fmt: skip
    env = gym.make("DPCraneGainSchedule-v0", scenario="paper-nonzero", episode_duration=SHORT,
                   **kwargs)  # fmt: skip
    for row in result.rows:
        env.reset(seed=row["seed"])
        total, done = 0.0, False
        while not done:
            _, r, terminated, truncated, info = env.step(np.zeros(7, dtype=np.float32))
            total, done = total + r, terminated or truncated
        assert row["return"] == pytest.approx(total, rel=1e-9)
        assert info["controller"]["surface_blend"] == pytest.approx(0.6)
    (tmp_path / "config.yml").write_text(yaml.safe_dump({**config, "env_kwargs": {}}))
    with pytest.raises(ValueError, match="no env_id and env prior"):
        load_policy_spec(f"prior@{tmp_path}")


def _specs(*names):
    return [load_policy_spec(n) for n in names]


AGENT = "agent"


def _synthetic(
    scenario="paper-zero", factors=None, episodes=12, agent_references=(), tuned="nsstc-tuned"
):
    """nsstc, ``tuned`` (a label or a tuple of them) and the model ``agent``: each metric
    of a policy is nsstc's times ``factors[policy][metric]`` (default 1), with a small
    per-seed jitter."""
    factors = factors or {}
    labels = ["nsstc", *((tuned,) if isinstance(tuned, str) else tuned), AGENT]
    specs = [PolicySpec(label, "baseline", "DPCraneResidual-v0") for label in labels[:-1]]
    specs.append(PolicySpec(AGENT, "model", "DPCraneResidual-v0"))
    seeds = list(range(episodes))
    result = BenchmarkResult(specs, [get_scenario(scenario)], seeds, reference="nsstc")
    result.agent_references = tuple(agent_references)
    rng = np.random.default_rng(3)
    for k in seeds:
        base = {m: 1.0 + rng.random() for m in METRIC_COLUMNS}
        base.update(success=1.0, settling_time=1.0, duration=10.0)
        for i, label in enumerate(labels):
            jitter = 1.0 + 1e-3 * (rng.random() - 0.5) if i else 1.0
            own = factors.get(label, {})
            row = {m: base[m] * own.get(m, 1.0) * jitter for m in PAIRED_METRICS}
            row = {**base, **row, "policy": label, "scenario": scenario, "episode": k}
            result.rows.append(row)
    return result


def test_agents_second_reference_joins_the_one_holm_family():
    one = _synthetic().analyse()
    both = _synthetic(agent_references=("nsstc-tuned",)).analyse()
    per_policy = len(PAIRED_METRICS) + 1  # and McNemar on success
    assert one.family_size == 2 * per_policy  # nsstc-tuned and the agent vs nsstc
    assert both.family_size == 3 * per_policy  # and the agent vs nsstc-tuned
    assert both.family()["tests_by_reference"] == {"nsstc": 2 * per_policy,
                                                   "nsstc-tuned": per_policy}  # fmt: skip
    p = sorted(c.p_value for c in both.comparisons)
    assert min(c.p_holm for c in both.comparisons) == pytest.approx(
        min(1.0, both.family_size * p[0])
    )
    assert both.comparison(AGENT, "paper-zero", "mae_position", "nsstc-tuned").reference == (
        "nsstc-tuned"
    )
    tables = markdown_tables(_synthetic(agent_references=("nsstc-tuned",)))
    assert f"family of all {both.family_size} paired tests" in tables
    assert f"{per_policy} tests of 1 policy against nsstc-tuned" in tables


def test_off_distribution_rule_on_numbers():
    assert off_distribution_fails(WORSE, OFF_DISTRIBUTION_TOLERANCE + 0.01)
    assert not off_distribution_fails(WORSE, OFF_DISTRIBUTION_TOLERANCE - 0.01)
    assert not off_distribution_fails(NO_DIFFERENCE, 1.0)
    assert not off_distribution_fails(WORSE, None)


def test_off_distribution_verdicts_fail_and_pass():
    worse = _synthetic(factors={AGENT: {"mae_payload": 1.10}})
    (fail,) = [x for x in off_distribution_verdicts(worse, worse.analyse()) if AGENT in x]
    assert "FAILS (payload MAE)" in fail
    slightly = _synthetic(factors={AGENT: {"mae_payload": 1.02, "mae_position": 1.03}})
    (ok,) = [x for x in off_distribution_verdicts(slightly, slightly.analyse()) if AGENT in x]
    assert "passes" in ok and "significantly higher" in ok  # significant, within 5 %


def _as(result: BenchmarkResult, label: str) -> BenchmarkResult:
    result.specs[-1].label = label
    for row in result.rows:
        if row["policy"] == AGENT:
            row["policy"] = label
    return result


def test_tuning_verdict_meets_and_states_the_trade_off():
    result = _as(_synthetic(factors={AGENT: {"cost_paper": 0.9, "mae_force": 0.95,
                                             "mae_xi": 1.2}},
                            agent_references=("nsstc-tuned",)), "tuning")  # fmt: skip
    (line,) = named_agent_verdicts(result, result.analyse(), "tuning")
    assert "meets its target" in line and "does not meet" not in line
    assert "it lowers force MAE" in line and "it raises xi MAE" in line
    assert "paper cost -10 %" in line and "vs nsstc-tuned" in line


def test_lever_verdict_needs_every_criterion():
    factors = {AGENT: {"mae_position": 0.75, "mae_payload": 0.8, LEVER_COST: 0.8}}
    result = _as(_synthetic(factors=factors), "schedule")
    lines = named_agent_verdicts(result, result.analyse(), "schedule")
    assert "does not meet" in lines[0] and "no nsstc-tuned-schedule on paper-zero" in lines[0]
    one = ("nsstc-tuned-schedule",)
    result = _as(_synthetic(factors=factors, tuned=one, agent_references=one), "schedule")
    line = named_agent_verdicts(result, result.analyse(), "schedule")[0]
    assert "does not meet" in line and "no nsstc-tuned-schedule-limited on paper-zero" in line
    both = ("nsstc-tuned-schedule", "nsstc-tuned-schedule-limited")
    gains = {"tuned": both, "agent_references": both}
    result = _as(_synthetic(factors=factors, **gains), "schedule")
    (line, overall) = named_agent_verdicts(result, result.analyse(), "schedule")
    assert "meets its target" in line and "does not meet" not in line
    assert "position MAE -25 %" in line
    assert line.count("positioning cost -20 %") == 2  # against each of the fixed gains
    assert "overall: does not meet" in overall and "not run on paper-nonzero, mismatch" in overall
    factors[AGENT]["mae_position"] = 0.85  # 15 % below nsstc: not enough
    result = _as(_synthetic(factors=factors, **gains), "schedule")
    assert "does not meet" in named_agent_verdicts(result, result.analyse(), "schedule")[0]
