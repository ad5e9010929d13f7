"""agents.benchmark: determinism, common random numbers, one time grid, stats, atomic files."""

import hashlib
import importlib
import json
import os
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from agents.atomic import atomic_savefig, atomic_write_text
from agents.benchmark import DEFAULT_EPISODES, PRESETS, run_benchmark
from agents.benchmark import main as benchmark_main
from agents.policies import PolicySpec, load_policy_spec
from agents.provenance import SOURCE_MODULES, metrics_fingerprint
from agents.report import agent_verdicts, markdown_tables
from agents.results import METRIC_COLUMNS, PAIRED_METRICS, BenchmarkResult
from agents.rollout import run_vector_episodes
from agents.scenarios import SCENARIOS, get_scenario
from agents.stats import MIN_PAIRS
from crane_gym.recording import EpisodeRecorder

BASELINES = ["nsstc", "mstc", "ismc"]
SHORT = 0.3  # [s] episodes: 300 substeps at 1 kHz


def _specs(names):
    return [load_policy_spec(n) for n in names]


def test_benchmark_on_baselines_is_deterministic():
    scenarios = [get_scenario("random-ic")]
    kwargs = dict(episodes=2, duration=SHORT, progress=False)
    first = run_benchmark(_specs([*BASELINES, "zero"]), scenarios, **kwargs)
    second = run_benchmark(_specs([*BASELINES, "zero"]), scenarios, **kwargs)
    assert len(first.rows) == 8
    assert first.rows == second.rows
    assert first.analyse() == second.analyse()
    assert first.rows[0]["mae_position"] != first.rows[1]["mae_position"], "seeds differ"


def test_cli_outputs_are_byte_identical_across_runs(tmp_path):
    argv = ["--policies", "nsstc", "zero", "--scenarios", "paper-nonzero", "--episodes", "2",
            "--duration", str(SHORT), "--no-progress-bar"]  # fmt: skip
    suffixes = ("episodes.csv", "episodes.json", "tables.md")
    runs = []
    for _ in range(2):  # same command line twice, into the same folder
        assert benchmark_main([*argv, "--out", str(tmp_path), "--no-plots"]) == 0
        runs.append([(tmp_path / f"results_{s}").read_bytes() for s in suffixes])
    assert runs[0] == runs[1]
    data = json.loads((tmp_path / "results_episodes.json").read_text())
    assert len(data["episodes"]) == 4 and data["metadata"]["reference"] == "nsstc"
    assert {r["metric"] for r in data["paired"]} >= {"mae_position", "mae_payload", "peak_force"}


def test_common_random_numbers_and_one_time_grid():
    """Every policy gets the same start and the same disturbance draws per seed, and a
    baseline (controller at every substep) and a 20 ms-step policy are recorded on the
    same 1 kHz grid."""
    scenario = get_scenario("random-ic")
    records = {}
    for spec in (
        load_policy_spec("nsstc"),
        PolicySpec("zero-20ms", "zero", "DPCrane-v0", {"control_period": 0.02}),
    ):
        env = gym.make_vec(spec.env_id, num_envs=2, vectorization_mode="vector_entry_point",
                           episode_duration=SHORT, scenario=scenario,
                           **spec.env_kwargs)  # fmt: skip
        for seed, (traj, _, _) in zip((7, 8), run_vector_episodes(env, [7, 8], None)):
            records[(spec.label, seed)] = traj
    for seed in (7, 8):
        a, b = records[("nsstc", seed)], records[("zero-20ms", seed)]
        np.testing.assert_array_equal(a.t, b.t)
        assert a.t.size == round(SHORT / 0.001)
        np.testing.assert_array_equal(a.state[0], b.state[0])
        np.testing.assert_array_equal(a.extras["unmatched"], b.extras["unmatched"])
        assert a.xi is not None and b.xi is None
    assert not np.array_equal(records[("nsstc", 7)].state[0], records[("nsstc", 8)].state[0])
    assert not np.array_equal(
        records[("nsstc", 7)].extras["unmatched"], records[("nsstc", 8)].extras["unmatched"]
    )


def test_baselines_run_inside_the_residual_env_with_a_zero_residual():
    spec = load_policy_spec("ismc")
    assert (spec.env_id, spec.env_kwargs) == ("DPCraneResidual-v0", {"baseline": "ismc"})
    result = run_benchmark([spec], ["paper-nonzero"], episodes=1, duration=SHORT, progress=False)
    env = gym.make("DPCraneResidual-v0", baseline="ismc", scenario="paper-nonzero",
                   episode_duration=SHORT)  # fmt: skip
    recorder = EpisodeRecorder(env.unwrapped)
    env.reset(seed=result.seeds[0])
    done = False
    while not done:
        *_, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        done = terminated or truncated
    peak = np.abs(recorder.forces).max()
    assert result.rows[0]["peak_force"] == pytest.approx(peak, rel=1e-12)
    assert info["controller"]["residual_force"] == 0.0


def test_recorder_sees_every_substep_of_a_controller_in_the_loop():
    """A 10 ms step that changes the input every 1 ms is recorded at 1 kHz."""
    env = gym.make("DPCrane-v0", episode_duration=0.02)
    recorder = EpisodeRecorder(env.unwrapped)
    env.reset(seed=0)
    env.unwrapped.step_with(lambda state, t: 100.0 * t)
    assert recorder.t == pytest.approx([0.001 * k for k in range(10)])
    assert recorder.forces == pytest.approx([100.0 * 0.001 * k for k in range(10)])


def test_atomic_writes_leave_old_file_on_failure(tmp_path):
    target = tmp_path / "table.md"
    atomic_write_text(target, "complete\n")

    class Broken:
        def savefig(self, path, **kwargs):
            with open(path, "w") as fh:
                fh.write("half a fig")
            raise KeyboardInterrupt  # interrupted mid-write

    png = tmp_path / "fig.png"
    atomic_write_text(png, "old figure")
    with pytest.raises(KeyboardInterrupt):
        atomic_savefig(Broken(), png)
    assert png.read_text() == "old figure"
    assert target.read_text() == "complete\n"
    assert sorted(os.listdir(tmp_path)) == ["fig.png", "table.md"], "no temporary left behind"


def test_report_and_figures_are_written(tmp_path):
    report = tmp_path / "RESULTS.md"
    argv = ["--policies", "nsstc", "ismc", "--scenarios", "paper-zero", "--episodes", "2",
            "--duration", "0.2", "--out", str(tmp_path / "figs"), "--report", str(report),
            "--no-progress-bar"]  # fmt: skip
    assert benchmark_main(argv) == 0
    text = report.read_text()
    assert "Generated by `python -m agents.benchmark --policies nsstc ismc" in text
    assert "Paired comparisons vs nsstc" in text
    for kind in ("response", "mae_mse"):
        png = tmp_path / "figs" / f"results_paper-zero_{kind}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"figs/results_paper-zero_{kind}.png" in text


def test_random_ic_starts_are_seed_determined_and_inside_the_box():
    from agents.scenarios import start_text

    sc = SCENARIOS["random-ic"]
    env = gym.make("DPCraneResidual-v0", scenario="random-ic")
    first = env.reset(seed=3)[1]["state"]
    np.testing.assert_array_equal(first, env.reset(seed=3)[1]["state"])
    assert not np.array_equal(first, env.reset(seed=4)[1]["state"])
    center = np.zeros(6)
    center[0] = sc.initial_center
    assert np.all(np.abs(first - center) <= np.array(sc.initial_spread))
    assert start_text(SCENARIOS["paper-nonzero"]).startswith("X0 = [1.5, 0.4, 0.1, 0.0, 0.1, 0.1]")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--policies", "nsstc", "no/such/model.zip"], "unknown policy 'no/such/model.zip'"),
        (["--policies", "pid"], "unknown policy 'pid'"),
        (["--scenarios", "moon-landing"], "unknown scenario 'moon-landing'"),
        (["--episodes", "0"], "--episodes must be >= 1"),
        (["--preset", "nope"], "invalid choice: 'nope'"),
    ],
)
def test_benchmark_cli_errors_are_clear(capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        benchmark_main([*argv, "--no-progress-bar"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "crane-benchmark: error:" in err and message in err


def test_model_without_config_needs_model_env(tmp_path, capsys):
    (tmp_path / "model.zip").write_bytes(b"PK")
    with pytest.raises(SystemExit):
        benchmark_main(["--policies", str(tmp_path / "model.zip"), "--no-progress-bar"])
    assert "--model-env" in capsys.readouterr().err


@pytest.mark.parametrize("env_id", ["DPCrane-v0", "DPCraneResidual-v0"])
def test_recording_does_not_change_the_rollout(env_id):
    def rollout(record):
        env = gym.make(env_id, episode_duration=0.1)
        recorder = EpisodeRecorder(env.unwrapped) if record else None
        env.reset(seed=4, options={"initial_state": [0.2, 0.1, 0.05, 0, -0.05, 0], "target": 1.0})
        for k in range(10):
            obs, reward, *_, info = env.step(np.array([0.3 * (-1) ** k], dtype=np.float32))
        return obs, reward, info["state"], recorder

    plain, recorded = rollout(False), rollout(True)
    np.testing.assert_array_equal(plain[0], recorded[0])
    np.testing.assert_array_equal(plain[2], recorded[2])
    assert plain[1] == recorded[1]
    assert len(recorded[3].t) == 100


def _fake_result(agent_peak_shift, episodes=12):
    """An agent about 5 % below nsstc on every metric but peak force, on every seed."""
    specs = [load_policy_spec("nsstc"), PolicySpec("agent", "model", "DPCraneResidual-v0")]
    seeds = list(range(episodes))
    result = BenchmarkResult(specs, [get_scenario("paper-zero")], seeds, reference="nsstc")
    rng = np.random.default_rng(1)
    for k in seeds:
        base = {m: 1.0 + 0.1 * rng.random() for m in METRIC_COLUMNS}
        base.update(success=float(k % 2), settling_time=[1.0, np.inf][k % 2], duration=8.0)
        jitter = 0.01 * rng.random()  # distinct differences: no ties in the signed ranks
        for label, shift in (("nsstc", 0.0), ("agent", -0.05 - jitter)):
            row = {**base, **{m: base[m] + shift for m in PAIRED_METRICS}}
            if label == "agent":
                row["peak_force"] = base["peak_force"] + agent_peak_shift + jitter
            result.rows.append({"policy": label, "scenario": "paper-zero", "episode": k, **row})
    return result


def test_verdicts_follow_the_holm_adjusted_tests():
    (line,) = agent_verdicts(_fake_result(agent_peak_shift=-0.05))
    assert "meets the target" in line and "beats nsstc on all" in line
    (line,) = agent_verdicts(_fake_result(agent_peak_shift=+0.05))
    assert "does not meet the target" in line and "peak force significantly larger" in line
    tables = markdown_tables(_fake_result(agent_peak_shift=-0.05))
    assert "✔" in tables and "Too few pairs" not in tables


def test_too_few_pairs_give_no_marks_and_no_verdicts():
    """The same clear-cut differences on fewer than MIN_PAIRS seeds: no ✔/✘, no verdict."""
    result = _fake_result(agent_peak_shift=-0.05, episodes=MIN_PAIRS - 1)
    assert agent_verdicts(result) == []
    tables = markdown_tables(result)
    assert "✔" not in tables and "✘" not in tables
    (warning,) = [line for line in tables.splitlines() if "Too few pairs" in line]
    assert f"{MIN_PAIRS - 1} episodes per scenario" in warning


def test_small_benchmark_run_prints_no_marks(tmp_path):
    report = tmp_path / "RESULTS.md"
    argv = ["--policies", "nsstc", "zero", "--scenarios", "paper-zero", "--episodes", "2",
            "--duration", str(SHORT), "--out", str(tmp_path), "--report", str(report),
            "--no-plots", "--no-progress-bar"]  # fmt: skip
    assert benchmark_main(argv) == 0
    for text in ((tmp_path / "results_tables.md").read_text(), report.read_text()):
        assert "✔" not in text and "✘" not in text
        assert "Too few pairs for significance" in text
    assert "meets the target" not in report.read_text()
    data = json.loads((tmp_path / "results_episodes.json").read_text())
    assert data["statistics"]["enough_pairs"] is False
    assert {r["verdict"] for r in data["paired"]} == {"too few pairs"}


def test_default_run_has_enough_pairs():
    assert DEFAULT_EPISODES >= MIN_PAIRS
    assert PRESETS["results"]["episodes"] >= 100


def test_report_states_the_holm_family_and_its_size():
    result = _fake_result(agent_peak_shift=-0.05)
    analysis = result.analyse()
    # 14 Wilcoxon metrics and McNemar on success, 1 policy, 1 scenario
    assert analysis.family_size == len(PAIRED_METRICS) + 1 == 15
    tables = markdown_tables(result, analysis)
    assert "Holm correction over the family of all 15 paired tests" in tables
    assert "(15 tests of 1 policy against nsstc)" in tables and "on 1 scenario." in tables
    ps = sorted(c.p_value for c in analysis.comparisons)
    assert min(c.p_holm for c in analysis.comparisons) == pytest.approx(15 * ps[0])


def test_bootstrap_intervals_of_means_never_cross_zero():
    result = run_benchmark(_specs(["nsstc", "zero"]), [get_scenario("random-ic")], episodes=3,
                           duration=SHORT, progress=False)  # fmt: skip
    means = result.analyse().means
    assert {m.metric for m in means if m.policy == "zero" and m.mean == 0.0} >= {"peak_force"}
    for m in means:
        assert m.ci_low is not None and 0.0 <= m.ci_low <= m.mean <= m.ci_high


def test_settling_and_success_are_summarised_without_nan():
    analysis = _fake_result(agent_peak_shift=0.0).analyse()
    (settling,) = [s for s in analysis.settling if s.policy == "nsstc"]
    assert (settling.settled, settling.n, settling.horizon) == (6, 12, 8.0)
    assert settling.median == 1.0 and settling.restricted_mean == pytest.approx((6 + 48) / 12)
    (success,) = [s for s in analysis.success if s.policy == "agent"]
    assert (success.successes, success.n) == (6, 12) and success.ci_low < 0.5 < success.ci_high
    mcnemar = analysis.comparison("agent", "paper-zero", "success")
    assert mcnemar.test == "mcnemar" and mcnemar.p_value == 1.0  # identical success records


def test_outputs_record_metrics_fingerprint_and_source_hashes(tmp_path):
    report = tmp_path / "RESULTS.md"
    argv = ["--policies", "nsstc", "--scenarios", "paper-zero", "--episodes", "1", "--duration",
            "0.1", "--out", str(tmp_path), "--report", str(report), "--no-plots",
            "--no-progress-bar"]  # fmt: skip
    assert benchmark_main(argv) == 0
    meta = json.loads((tmp_path / "results_episodes.json").read_text())["metadata"]
    assert meta["metrics_fingerprint"] == metrics_fingerprint()
    for name in SOURCE_MODULES:
        source = Path(importlib.import_module(name).__file__).read_bytes()
        assert meta["source_sha256"][name] == hashlib.sha256(source).hexdigest()
    line = next(x for x in report.read_text().splitlines() if x.startswith("Generated by"))
    assert meta["metrics_fingerprint"][:16] in line and meta["sources_sha256"][:16] in line


def test_report_does_not_import_the_benchmark():
    """The report formats results (agents.results); it must not need the benchmark runner."""
    saved = {k: m for k, m in sys.modules.items() if k == "agents" or k.startswith("agents.")}
    try:
        for name in saved:
            del sys.modules[name]
        importlib.import_module("agents.report")
        assert "agents.benchmark" not in sys.modules
    finally:
        for name in [k for k in sys.modules if k == "agents" or k.startswith("agents.")]:
            del sys.modules[name]
        sys.modules.update(saved)


def test_report_says_when_the_family_is_too_large_for_its_pairs():
    """10 pairs: the smallest p is 2/2^10; times 15 tests it is below 0.05, times 60 not."""
    result = _fake_result(agent_peak_shift=-0.05, episodes=MIN_PAIRS)
    assert "not even a policy" not in markdown_tables(result)
    result.scenarios.append(get_scenario("paper-nonzero"))
    result.specs.append(PolicySpec("agent2", "model", "DPCraneResidual-v0"))
    result.rows += [
        {**r, "scenario": "paper-nonzero"} for r in result.rows if r["scenario"] == "paper-zero"
    ]
    result.rows += [{**r, "policy": "agent2"} for r in result.rows if r["policy"] == "agent"]
    analysis = result.analyse()
    assert analysis.family_size == 60
    assert all(c.p_holm >= 0.05 for c in analysis.comparisons)
    assert "so with 60 tests not even a policy" in markdown_tables(result, analysis)


def test_demo_default_has_pairs_enough_for_holm_over_its_family():
    """With n pairs no Wilcoxon test gives p below 2/2^n; times the demo's family size
    (2 scenarios x 4 policies against nsstc x every paired test) it must stay below
    ALPHA, else the demo could never show a mark."""
    from importlib.util import module_from_spec, spec_from_file_location

    from agents.stats import ALPHA

    path = Path(__file__).resolve().parents[1] / "examples" / "demo.py"
    loader = spec_from_file_location("demo", path)
    demo = module_from_spec(loader)
    loader.loader.exec_module(demo)
    family = 2 * 4 * (len(PAIRED_METRICS) + 1)
    assert demo.DEFAULT_EPISODES >= MIN_PAIRS
    assert family * 2 / 2**demo.DEFAULT_EPISODES < ALPHA
    assert family * 2 / 2**MIN_PAIRS > ALPHA, "MIN_PAIRS alone would not do"


def test_sources_are_repository_relative_also_after_a_policy_prefix(monkeypatch, tmp_path):
    from agents.report import _relative

    monkeypatch.chdir(tmp_path)
    assert _relative(str(tmp_path / "a" / "best.yml")) == os.path.join("a", "best.yml")
    assert _relative("nsstc@" + str(tmp_path / "best.yml")) == "nsstc@best.yml"
    assert _relative("prior@" + str(tmp_path / "model.zip")) == "prior@model.zip"
    assert _relative("nsstc@baselines/presets/x.yml") == "nsstc@baselines/presets/x.yml"
    assert _relative("nsstc") == "nsstc"
    folder = tmp_path / "a@b" / "model.zip"  # an "@" inside a path is not a prefix
    assert _relative(str(folder)) == os.path.join("a@b", "model.zip")


def test_the_committed_results_name_no_absolute_path():
    """The pages' episode files do not depend on where the repository was checked out."""
    root = Path(__file__).resolve().parents[1]
    for path in sorted((root / "docs" / "figures").glob("*_episodes.json")):
        meta = json.loads(path.read_text())["metadata"]
        sources = [p["source"] for p in meta["policies"]]
        sources += list(meta["per_scenario_sources"].values())
        for source in sources:
            assert not os.path.isabs(source.partition("@")[2] or source), (path.name, source)
