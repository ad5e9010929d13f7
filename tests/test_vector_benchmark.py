"""The benchmark's batched vector path, its scalar reference and its conditions."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest
import yaml

from agents.benchmark import main as benchmark_main
from agents.benchmark import plan_benchmark, run_benchmark
from agents.policies import float64_policy, load_policy_spec
from agents.probes import authority_probes
from agents.results import METRIC_COLUMNS
from agents.rollout import run_scalar_episodes, run_vector_episodes
from agents.scenarios import SCENARIOS, Scenario, get_scenario
from crane_gym import TABLE2
from crane_gym.metrics import episode_metrics

ZOO_TUNING = "agents/zoo/DPCraneTuning-v0"
#: An SB3 model on a residual env (untrained: the tests pin paths, not skill).
RESIDUAL_ENV_KWARGS = {"control_period": 0.05, "residual_scale": 0.4}
SHORT = 0.5  # [s]
#: A rail end that some random starts lie beyond and that some runs reach.
TIGHT_RAIL = {"rail_limits": (-0.04, 1.3)}


@pytest.fixture(scope="module")
def residual_agent(tmp_path_factory) -> str:
    """A saved SAC model with its config.yml, as ``agents.train`` writes them."""
    from stable_baselines3 import SAC

    folder = tmp_path_factory.mktemp("residual_agent")
    env = gym.make("DPCraneResidual-v0", **RESIDUAL_ENV_KWARGS)
    SAC("MlpPolicy", env, seed=0, policy_kwargs={"net_arch": [64, 64]}).save(folder / "model")
    config = {"algo": "sac", "env_id": "DPCraneResidual-v0", "env_kwargs": RESIDUAL_ENV_KWARGS}
    (folder / "config.yml").write_text(yaml.safe_dump(config))
    return str(folder)


def _specs(names):
    return [load_policy_spec(n) for n in names]


def _vector_env(env_id, num_envs, **kwargs):
    return gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                        **kwargs)  # fmt: skip


def _assert_same_rows(vector, scalar, model_rtol=1e-9):
    """Equal rows; ``model_rtol`` for the models' rows (see the full-episode test)."""
    models = {spec.label for spec in vector.specs if spec.kind == "model"}
    assert len(vector.rows) == len(scalar.rows) > 0
    for v, s in zip(vector.rows, scalar.rows):
        rtol = model_rtol if v["policy"] in models else 1e-9
        assert (v["policy"], v["scenario"], v["seed"]) == (s["policy"], s["scenario"], s["seed"])
        for key in ("terminated", "termination_reason"):
            assert v[key] == s[key]
        for key in ("return", "duration", *METRIC_COLUMNS):
            np.testing.assert_allclose(v[key], s[key], rtol=rtol, atol=1e-12, err_msg=key)


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_vector_path_equals_scalar_path_on_every_scenario(scenario, residual_agent):
    """Per-episode metrics of the batched path equal one-at-a-time scalar episodes to
    1e-9 (measured: about 1e-14) for a baseline, zero force and a shipped agent."""
    specs = _specs(["nsstc", "zero", residual_agent])
    kwargs = dict(episodes=2, duration=SHORT, progress=False)
    vector = run_benchmark(specs, [scenario], **kwargs)
    scalar = run_benchmark(specs, [scenario], scalar=True, **kwargs)
    _assert_same_rows(vector, scalar)


def test_vector_path_equals_scalar_path_through_terminations():
    specs = _specs(["ismc", "zero", ZOO_TUNING])
    kwargs = dict(episodes=6, duration=1.0, progress=False, env_kwargs=TIGHT_RAIL)
    vector = run_benchmark(specs, ["random-ic"], **kwargs)
    scalar = run_benchmark(specs, ["random-ic"], scalar=True, **kwargs)
    _assert_same_rows(vector, scalar)
    for label in ("ismc", "zero", "sac@DPCraneTuning-v0"):
        reasons = {r["termination_reason"] for r in vector.rows if r["policy"] == label}
        assert reasons == {"rail_limit", ""}, f"{label}: both endings are compared"


@pytest.mark.slow
@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_vector_path_equals_scalar_path_over_full_episodes(scenario, residual_agent):
    """Over full 10 s episodes the controllers and zero force still agree to 1e-9. A
    model sees float32 observations: the two paths' states differ by about 1e-15, and
    where that difference straddles a float32 rounding step an observation differs by
    one float32 ulp (6e-8 relative), which moves the metrics by up to about 1e-8
    (measured: 4e-9 on s-curve, seed 1000001, for the residual agent)."""
    specs = _specs(["nsstc", "mstc", "ismc", "zero", residual_agent, ZOO_TUNING])
    vector = run_benchmark(specs, [scenario], episodes=2, progress=False)
    scalar = run_benchmark(specs, [scenario], episodes=2, progress=False, scalar=True)
    _assert_same_rows(vector, scalar, model_rtol=1e-7)


def test_batches_split_evenly_and_give_the_same_episodes(monkeypatch):
    import agents.benchmark as benchmark

    specs = _specs(["nsstc"])
    whole = run_benchmark(specs, ["random-ic"], episodes=5, duration=0.2, progress=False)
    monkeypatch.setattr(benchmark, "MAX_BATCH", 2)
    assert benchmark._chunks(list(range(5))) == [[0, 1], [2, 3], [4]]
    split = run_benchmark(specs, ["random-ic"], episodes=5, duration=0.2, progress=False)
    assert split.rows == whole.rows


def test_plot_examples_do_not_keep_the_batch_record_alive():
    result = run_benchmark(_specs(["nsstc"]), ["paper-zero"], episodes=3, duration=0.2,
                           progress=False)  # fmt: skip
    example = result.examples[("nsstc", "paper-zero")]
    for key in ("t", "state", "force", "xi"):
        assert example[key].base is None, f"{key} is a view into the (N, T) record"


def test_model_actions_do_not_depend_on_the_batch(residual_agent):
    """float32 matrix products round differently for one row and for many; the
    benchmark evaluates the policy network in float64, where they agree."""
    model = load_policy_spec(residual_agent).build().model
    obs = np.random.default_rng(0).normal(0, 0.3, (64, 11)).astype(np.float32)

    def rows_alone(policy):
        return np.concatenate([policy.predict(o[None], deterministic=True)[0] for o in obs])

    float32_gap = np.abs(model.predict(obs, deterministic=True)[0] - rows_alone(model)).max()
    double = float64_policy(model.policy)
    float64_gap = np.abs(double.predict(obs, deterministic=True)[0] - rows_alone(double)).max()
    assert float32_gap > 1e-8 > 1e-14 > float64_gap
    assert str(model.policy.actor.mu.weight.dtype) == "torch.float32", "the model is unchanged"


# Conditions ----------------------------------------------------------------------------
CUSTOM = Scenario("custom-start", "Not registered: a fixed swinging start.",
                  initial_state=(0.3, 0.1, 0.05, 0.0, -0.05, 0.0), target=0.5)  # fmt: skip
PLANT = TABLE2.replace(m_p=9.0, L2=0.5)


def _explicit_metrics(nominal, episodes=2, target=1.5):
    """nsstc on the custom scenario, plant and target, built by hand."""
    env = _vector_env("DPCraneResidual-v0", episodes, baseline="nsstc", scenario=CUSTOM,
                      params=PLANT, nominal_params=nominal, episode_duration=SHORT)  # fmt: skip
    seeds = [1_000_000 + k for k in range(episodes)]
    runs = run_vector_episodes(env, seeds, None, {"target": target})
    return [episode_metrics(traj) for traj, _, _ in runs]


def test_custom_scenario_target_and_plant_change_keep_the_nominal_controller():
    kwargs = dict(episodes=2, duration=SHORT, env_kwargs={"params": PLANT},
                  options={"target": 1.5})  # fmt: skip
    plan = plan_benchmark(_specs(["nsstc", "zero"]), [CUSTOM], **kwargs)
    env = gym.make("DPCraneResidual-v0", **plan.specs[0].env_kwargs).unwrapped
    assert env.params == PLANT and env.controller.nominal_params == TABLE2
    result = run_benchmark(_specs(["nsstc", "zero"]), [CUSTOM], progress=False, **kwargs)
    rows = [r for r in result.rows if r["policy"] == "nsstc"]
    assert {r["scenario"] for r in result.rows} == {"custom-start"}
    mismatched, matched = _explicit_metrics(TABLE2), _explicit_metrics(PLANT)
    for row, want, other in zip(rows, mismatched, matched):
        assert row["mae_position"] == pytest.approx(want["mae_position"], rel=1e-12)
        assert row["mae_position"] != pytest.approx(other["mae_position"], rel=1e-6)
    zero = [r for r in result.rows if r["policy"] == "zero"]
    assert zero[0]["final_position_error"] == pytest.approx(1.5 - 0.3, abs=0.3), "target 1.5"


def test_conditions_reach_every_env_id_that_takes_them(residual_agent):
    specs = _specs(["nsstc", "zero", residual_agent])
    plan = plan_benchmark(specs, ["paper-zero"], 1, env_kwargs={"residual_scale": 0.1,
                          "rate_limit": 3000.0})  # fmt: skip
    by_label = {s.label: s.env_kwargs for s in plan.specs}
    assert by_label["zero"] == {"rate_limit": 3000.0}  # DPCrane-v0 takes no residual_scale
    assert by_label["nsstc"]["residual_scale"] == 0.1
    agent = by_label["sac@DPCraneResidual-v0"]
    assert agent["residual_scale"] == 0.1 and agent["control_period"] == 0.05, "own kwargs kept"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"env_kwargs": {"scenario": "wind"}}, "'scenario' is not a condition"),
        ({"env_kwargs": {"baseline": "mstc"}}, "'baseline' is not a condition"),
        ({"env_kwargs": {"no_such_keyword": 1}}, "not a keyword of any policy's env"),
        ({"options": {"target": 9.0}}, "target must lie on the rail"),
        ({"options": {"initial_state": [0.0] * 5}}, "initial_state"),
        ({"options": {"reset_mask": [True]}}, "unknown reset option"),
        ({"duration": 1.0, "env_kwargs": {"episode_duration": 2.0}}, "episode length once"),
    ],
)
def test_bad_conditions_fail_before_running(kwargs, message):
    with pytest.raises(ValueError, match=message):
        plan_benchmark(_specs(["nsstc", "zero"]), ["paper-zero"], 1, **kwargs)


def test_cli_conditions_reach_the_envs_and_the_metadata(tmp_path):
    argv = ["--policies", "nsstc", "--scenarios", "paper-zero", "--episodes", "1",
            "--duration", "0.3", "--plant", "m_p=9.0", "--nominal", "L2=0.35",
            "--target", "1.2", "--initial-state", "0.1", "0", "0", "0", "0", "0",
            "--env-kwargs", "rate_limit=5000", "--out", str(tmp_path), "--no-plots",
            "--no-progress-bar"]  # fmt: skip
    assert benchmark_main(argv) == 0
    data = json.loads((tmp_path / "results_episodes.json").read_text())
    kwargs = data["metadata"]["policies"][0]["env_kwargs"]
    assert kwargs["params"]["m_p"] == 9.0 and kwargs["params"]["L2"] == TABLE2.L2
    assert kwargs["nominal_params"]["L2"] == 0.35 and kwargs["nominal_params"]["m_p"] == TABLE2.m_p
    assert kwargs["rate_limit"] == 5000 and kwargs["baseline"] == "nsstc"
    assert data["metadata"]["conditions"]["options"] == {
        "target": 1.2,
        "initial_state": [0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
    }
    (row,) = data["episodes"]
    explicit = _vector_env("DPCraneResidual-v0", 1, scenario="paper-zero",
                           params=TABLE2.replace(m_p=9.0), nominal_params=TABLE2.replace(L2=0.35),
                           rate_limit=5000.0, episode_duration=0.3)  # fmt: skip
    ((traj, _, _),) = run_vector_episodes(
        explicit, [row["seed"]], None, {"target": 1.2, "initial_state": [0.1, 0, 0, 0, 0, 0]}
    )
    assert row["mae_position"] == pytest.approx(episode_metrics(traj)["mae_position"], rel=1e-12)


def test_scalar_flag_runs_the_scalar_path_with_the_same_metrics(tmp_path, residual_agent):
    rows = {}
    for flag in ([], ["--scalar"]):
        out = tmp_path / (flag[0][2:] if flag else "vector")
        argv = ["--policies", "nsstc", residual_agent, "--scenarios", "random-ic", "--episodes",
                "2", "--duration", "0.3", "--out", str(out), "--no-plots",
                "--no-progress-bar"]  # fmt: skip
        assert benchmark_main([*argv, *flag]) == 0
        rows[bool(flag)] = json.loads((out / "results_episodes.json").read_text())["episodes"]
    for v, s in zip(rows[False], rows[True], strict=True):
        assert v["mae_payload"] == pytest.approx(s["mae_payload"], rel=1e-9)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--plant", "m_q=9"], "--plant: CraneParams has no field(s) ['m_q']"),
        (["--nominal", "m_p"], "--nominal entries must look like field=number"),
        (["--plant", "m_p=-1"], "m_p"),
        (["--env-kwargs", "params=1"], "use --plant field=value"),
        (["--env-kwargs", "scenario=wind"], "'scenario' is not a condition"),
        (["--target", "99"], "target must lie on the rail"),
        (["--initial-state", "0", "0"], "expected 6 arguments"),
        (["--torch-threads", "0"], "--torch-threads must be >= 1"),
    ],
)
def test_condition_flags_give_clear_errors(capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        benchmark_main(["--policies", "nsstc", "--episodes", "1", *argv, "--no-progress-bar"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "crane-benchmark: error:" in err and message in err


# Baseline files ------------------------------------------------------------------------
def test_baseline_file_sets_the_controller_parameters(tmp_path):
    path = tmp_path / "best.yml"
    path.write_text("baseline: nsstc\ncontroller_kwargs:\n  theta: 4.0\n  gamma: 20.0\n")
    spec = load_policy_spec(f"nsstc@{path}")
    assert spec.label == "nsstc@best" and spec.kind == "baseline"
    assert spec.env_kwargs == {"baseline": "nsstc",
                               "controller_kwargs": {"theta": 4.0, "gamma": 20.0}}  # fmt: skip
    env = gym.make(spec.env_id, **spec.env_kwargs).unwrapped
    assert (env.controller.params.theta, env.controller.params.gamma) == (4.0, 20.0)
    result = run_benchmark([load_policy_spec("nsstc"), spec], ["random-ic"], episodes=1,
                           duration=SHORT, progress=False)  # fmt: skip
    plain, tuned = (r["mae_position"] for r in result.rows)
    assert plain != tuned


@pytest.mark.parametrize(
    "text, message",
    [
        ("controller_kwargs: {theta: 4}\nenv_kwarg: {}\n", r"unknown key\(s\) \['env_kwarg'\]"),
        ("baseline: mstc\ncontroller_kwargs: {theta: 4}\n", "for baseline 'mstc', not 'nsstc'"),
        ("baseline: nsstc\n", "has no controller_kwargs"),
        ("controller_kwargs: [4]\n", "controller_kwargs must be a mapping"),
        ("controller_kwargs: {no_gain: 4}\n", "no_gain"),
        ("controller_kwargs: {}\nenv_kwargs: {scenario: wind}\n", "may not set"),
        ("controller_kwargs: {theta: 4\n", "not valid YAML"),
    ],
)
def test_bad_baseline_files_are_refused(tmp_path, text, message):
    path = tmp_path / "best.yml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_policy_spec(f"nsstc@{path}")


def test_missing_baseline_file_is_named(tmp_path):
    with pytest.raises(ValueError, match="cannot read baseline file"):
        load_policy_spec(f"nsstc@{tmp_path / 'none.yml'}")


# Probes ------------------------------------------------------------------------------
def test_probes_equal_scalar_runs_of_the_constant_actions(residual_agent):
    spec = load_policy_spec(residual_agent)
    kwargs = {**spec.env_kwargs, "episode_duration": SHORT}
    scenario = get_scenario("paper-zero")
    rows = authority_probes(spec.env_id, kwargs, scenario, 5)
    assert [r["action"] for r in rows] == ["+1 (largest push)", "-1 (largest pull)"]

    class Constant:
        def __init__(self, value):
            self.value = np.full(1, value, dtype=np.float32)

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return self.value, state

    env = gym.make(spec.env_id, **kwargs, scenario=scenario)
    metrics = [episode_metrics(next(run_scalar_episodes(env, Constant(a), [5]))[0])
               for a in (0.0, 1.0)]  # fmt: skip
    assert rows[0]["zero_mae_position"] == pytest.approx(metrics[0]["mae_position"], rel=1e-9)
    delta = metrics[1]["peak_force"] - metrics[0]["peak_force"]
    assert rows[0]["delta_peak_force"] == pytest.approx(delta, rel=1e-9)
    assert not math.isclose(delta, 0.0)
