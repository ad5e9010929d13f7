"""agents.benchmark: determinism, common random numbers, one time grid, stats, atomic files."""

import json
import math
import os

import gymnasium as gym
import numpy as np
import pytest

from agents.atomic import atomic_savefig, atomic_write_text
from agents.benchmark import main as benchmark_main
from agents.benchmark import run_benchmark, verdict
from agents.policies import PolicySpec, load_policy_spec
from agents.rollout import SubstepRecorder, run_episode
from agents.scenarios import SCENARIOS, get_scenario
from agents.stats import mean_ci, paired_difference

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
    assert first.paired() == second.paired()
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
    """Every policy gets the same start and the same disturbance draws per seed, and the
    baseline (1 ms env step) and a 10 ms-step policy are recorded on the same grid."""
    scenario = get_scenario("random-ic")
    records = {}
    for spec in (
        load_policy_spec("nsstc"),
        PolicySpec("zero-10ms", "zero", "DPCrane-v0", {}),
    ):
        env = gym.make(
            spec.env_id, episode_duration=SHORT, scenario=scenario.name, **spec.env_kwargs
        )
        policy = spec.build(env)
        recorder = SubstepRecorder(env, spec.xi_source(env, policy))
        for seed in (7, 8):
            traj, _, _ = run_episode(env, policy, recorder, seed, None)
            records[(spec.label, seed)] = traj
    for seed in (7, 8):
        a, b = records[("nsstc", seed)], records[("zero-10ms", seed)]
        np.testing.assert_array_equal(a.t, b.t)
        assert a.t.size == round(SHORT / 0.001)
        np.testing.assert_array_equal(a.state[0], b.state[0])
        np.testing.assert_array_equal(a.extras["unmatched"], b.extras["unmatched"])
        assert a.xi is not None and b.xi is None
    assert not np.array_equal(records[("nsstc", 7)].state[0], records[("nsstc", 8)].state[0])
    assert not np.array_equal(
        records[("nsstc", 7)].extras["unmatched"], records[("nsstc", 8)].extras["unmatched"]
    )


def test_recorder_sees_every_substep_of_a_controller_in_the_loop():
    """A 10 ms step that changes the input every 1 ms is recorded at 1 kHz."""
    env = gym.make("DPCrane-v0", episode_duration=0.02)
    recorder = SubstepRecorder(env)
    env.reset(seed=0)
    env.unwrapped.step_with(lambda state, t: 100.0 * t)
    assert recorder.t == pytest.approx([0.001 * k for k in range(10)])
    assert recorder.forces == pytest.approx([100.0 * 0.001 * k for k in range(10)])


def test_mean_ci_and_paired_bootstrap():
    mean, low, high = mean_ci([1.0, 2.0, 3.0])
    assert mean == 2.0 and low < 2.0 < high
    assert mean_ci([4.0, 4.0]) == (4.0, 4.0, 4.0)
    m, lo, hi = mean_ci([1.0, math.inf])
    assert math.isinf(m) and math.isnan(lo)
    rng = np.random.default_rng(0)
    base = rng.normal(size=30)
    better = base - 1.0 + 0.01 * rng.normal(size=30)
    d = paired_difference(better, base)
    assert d == paired_difference(better, base), "seeded bootstrap"
    assert d[0] == pytest.approx(-1.0, abs=0.01) and d[2] < 0.0
    assert verdict(d[1], d[2]) == "better"
    assert paired_difference(base + 2.0, base) == pytest.approx((2.0, 2.0, 2.0))
    assert verdict(-0.1, 0.2) == "no significant difference" and verdict(0.1, 0.2) == "worse"
    with pytest.raises(ValueError, match="differ in length"):
        paired_difference([1.0], [1.0, 2.0])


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
    assert "Paired differences vs nsstc" in text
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
        recorder = SubstepRecorder(env) if record else None
        env.reset(seed=4, options={"initial_state": [0.2, 0.1, 0.05, 0, -0.05, 0], "target": 1.0})
        for k in range(10):
            obs, reward, *_, info = env.step(np.array([0.3 * (-1) ** k], dtype=np.float32))
        return obs, reward, info["state"], recorder

    plain, recorded = rollout(False), rollout(True)
    np.testing.assert_array_equal(plain[0], recorded[0])
    np.testing.assert_array_equal(plain[2], recorded[2])
    assert plain[1] == recorded[1]
    assert len(recorded[3].t) == 100


def _fake_result(agent_peak_shift):
    from agents.benchmark import METRIC_COLUMNS, BenchmarkResult

    specs = [load_policy_spec("nsstc"), PolicySpec("agent", "model", "DPCraneResidual-v0")]
    result = BenchmarkResult(specs, [get_scenario("paper-zero")], [0, 1, 2, 3], reference="nsstc")
    rng = np.random.default_rng(1)
    for k in range(4):
        base = {m: 1.0 + 0.1 * rng.random() for m in METRIC_COLUMNS}
        for label, shift in (("nsstc", 0.0), ("agent", -0.05)):
            row = {m: v + shift for m, v in base.items()}
            if label == "agent":
                row["peak_force"] = base["peak_force"] + agent_peak_shift
            result.rows.append({"policy": label, "scenario": "paper-zero", "episode": k, **row})
    return result


def test_verdicts_follow_the_paired_cis():
    from agents.report import agent_verdicts

    (line,) = agent_verdicts(_fake_result(agent_peak_shift=-0.05))
    assert "meets the target" in line and "beats nsstc on all" in line
    (line,) = agent_verdicts(_fake_result(agent_peak_shift=+0.05))
    assert "does not meet the target" in line and "peak force significantly larger" in line
