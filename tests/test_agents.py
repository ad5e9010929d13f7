"""agents.train: config parsing, smoke training on every registered env, resume, CLI errors."""

import pickle
import shutil
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import crane_gym
from agents import HYPERPARAMS_DIR
from agents.config import ALGOS, LinearSchedule, load_train_config, parse_kwargs_string
from agents.envs import find_vecnormalize, make_vec_env, parse_env_kwargs
from agents.policies import load_policy_spec
from agents.train import main as train_main
from agents.wrappers import RandomizedStart

#: Tiny, fast settings per algorithm (overrides of the shipped YAML).
TINY = {
    "ppo": ["n_steps=32", "batch_size=32", "n_epochs=1", "n_envs=2"],
    "sac": ["learning_starts=32", "batch_size=16", "buffer_size=1000", "train_freq=4",
            "gradient_steps=1"],
    "td3": ["learning_starts=32", "batch_size=16", "buffer_size=1000", "train_freq=4",
            "gradient_steps=1"],
}  # fmt: skip
TINY_NET = 'policy_kwargs="dict(net_arch=[8])"'
SHORT_EPISODES = ["--env-kwargs", "episode_duration=0.3"]


def _train(tmp: Path, algo: str, env_id: str, timesteps: int = 96, extra=()):
    out = tmp / f"{algo}_{env_id}"
    argv = [
        "--algo", algo, "--env", env_id, "--timesteps", str(timesteps),
        "--hyperparam", *TINY[algo], TINY_NET,
        *SHORT_EPISODES,
        "--eval-freq", str(timesteps), "--eval-episodes", "1",
        "--checkpoint-freq", "0", "--output", str(out), "--tensorboard-log", "",
        "--no-progress-bar", "--vec-env", "dummy", *extra,
    ]  # fmt: skip
    assert train_main(argv) == 0
    return out


# Config ---------------------------------------------------------------------
@pytest.mark.parametrize("algo", sorted(ALGOS))
@pytest.mark.parametrize("env_id", sorted(crane_gym.ENV_IDS))
def test_shipped_hyperparams_resolve_for_every_env(algo, env_id):
    cfg = load_train_config(algo, env_id)
    assert cfg.source.endswith(f"[{env_id}]"), "every registered id has its own entry"
    kwargs = cfg.model_kwargs()
    assert isinstance(kwargs["policy_kwargs"], dict)
    assert cfg.n_timesteps > 0 and cfg.n_envs >= 1


def test_unknown_env_id_falls_back_to_default_entry():
    assert load_train_config("sac", "NotACrane-v9").source.endswith("[default]")


def test_hyperparam_files_are_valid_rl_zoo3_tables():
    for algo in ALGOS:
        table = yaml.safe_load((HYPERPARAMS_DIR / f"{algo}.yml").read_text())
        assert "default" in table
        assert all("n_timesteps" in entry and "policy" in entry for entry in table.values())


def test_kwargs_strings_are_evaluated_safely():
    import torch

    value = parse_kwargs_string("dict(net_arch=dict(pi=[64, 64], vf=[32]), activation_fn=nn.Tanh)")
    assert value == {"net_arch": {"pi": [64, 64], "vf": [32]}, "activation_fn": torch.nn.Tanh}
    assert parse_kwargs_string("dict(log_std_init=-2.5, ortho_init=False)")["log_std_init"] == -2.5
    for bad in ("__import__('os').system('true')", "dict(a=open('x'))", "nn.__class__", "[1, 2]"):
        with pytest.raises(ValueError):
            parse_kwargs_string(bad)


def test_linear_schedule_and_bad_schedule(tmp_path):
    cfg = load_train_config("ppo", "DPCrane-v0")
    cfg.algo_kwargs["learning_rate"] = "lin_1e-3"
    lr = cfg.model_kwargs()["learning_rate"]
    assert isinstance(lr, LinearSchedule) and lr(0.5) == pytest.approx(5e-4)
    cfg.algo_kwargs["learning_rate"] = "cosine_1e-3"
    with pytest.raises(ValueError, match="lin_3e-4"):
        cfg.model_kwargs()


def test_env_kwargs_parsing():
    assert parse_env_kwargs(['{"perturbed": false, "target": 2}']) == {
        "perturbed": False,
        "target": 2,
    }
    assert parse_env_kwargs(["perturbed=false", "control_period=0.02"]) == {
        "perturbed": False,
        "control_period": 0.02,
    }
    with pytest.raises(ValueError, match="key=value"):
        parse_env_kwargs(["perturbed"])
    with pytest.raises(ValueError, match="JSON"):
        parse_env_kwargs(["{bad json"])


def test_randomized_start_is_seeded_and_covers_the_scenarios():
    env = RandomizedStart(gym.make("DPCrane-v0"))
    starts = [env.reset(seed=s)[1]["state"] for s in range(30)]
    again = [env.reset(seed=s)[1]["state"] for s in range(30)]
    np.testing.assert_array_equal(starts, again)
    rounded = {tuple(np.round(s, 6)) for s in starts}
    assert (0.0,) * 6 in rounded and (1.5, 0.4, 0.1, 0.0, 0.1, 0.1) in rounded
    assert len(rounded) > 3, "random-ic draws differ per episode"
    explicit = env.reset(seed=0, options={"initial_state": [0.2, 0, 0, 0, 0, 0]})[1]["state"]
    assert explicit[0] == 0.2
    with pytest.raises(ValueError, match="weights"):
        RandomizedStart(gym.make("DPCrane-v0"), weights=[1.0])


def test_randomized_start_draws_targets_from_the_range():
    from agents.wrappers import RandomizedStartVector

    env = RandomizedStart(gym.make("DPCrane-v0"), targets=(0.5, 1.5))
    targets = [env.reset(seed=s)[1]["target"] for s in range(20)]
    assert all(0.5 <= t <= 1.5 for t in targets) and len(set(targets)) == 20
    assert targets == [env.reset(seed=s)[1]["target"] for s in range(20)]
    venv = RandomizedStartVector(
        gym.make_vec("DPCrane-v0", num_envs=4, vectorization_mode="vector_entry_point"),
        targets=(0.25, 0.3),
    )
    _, info = venv.reset(seed=[1, 2, 3, 4])
    assert np.all((info["target"] >= 0.25) & (info["target"] <= 0.3))
    for bad in [(1.5, 0.5), (0.0, np.inf), 1.0]:
        with pytest.raises(ValueError, match="targets"):
            RandomizedStart(gym.make("DPCrane-v0"), targets=bad)


def test_find_vecnormalize_naming(tmp_path):
    (tmp_path / "model.zip").touch()
    assert find_vecnormalize(tmp_path / "model.zip") is None
    (tmp_path / "vecnormalize.pkl").touch()
    assert find_vecnormalize(tmp_path / "model.zip") == tmp_path / "vecnormalize.pkl"
    (tmp_path / "rl_model_vecnormalize_64_steps.pkl").touch()
    found = find_vecnormalize(tmp_path / "rl_model_64_steps.zip")
    assert found == tmp_path / "rl_model_vecnormalize_64_steps.pkl"
    (tmp_path / "best_model_vecnormalize.pkl").touch()
    assert find_vecnormalize(tmp_path / "best_model.zip").name == "best_model_vecnormalize.pkl"


# Smoke training --------------------------------------------------------------
@pytest.mark.parametrize("algo", sorted(ALGOS))
@pytest.mark.parametrize("env_id", sorted(crane_gym.ENV_IDS))
def test_smoke_train_save_load_predict(tmp_path, algo, env_id):
    out = _train(tmp_path, algo, env_id)
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["algo"] == algo and cfg["env_id"] == env_id
    assert cfg["command"].startswith(f"python -m agents.train --algo {algo} --env {env_id}")
    assert cfg["total_timesteps"] >= 96
    assert set(cfg["eval_metrics"]) >= {"mae_position", "mae_payload", "mae_force"}
    assert (out / "vecnormalize.pkl").is_file(), "shipped configs normalize observations"
    spec = load_policy_spec(str(out / "model.zip"))
    env = gym.make(spec.env_id, **spec.env_kwargs)
    policy = spec.build()
    with open(out / "vecnormalize.pkl", "rb") as fh:
        saved = pickle.load(fh)
    np.testing.assert_array_equal(policy.obs_normalizer.obs_rms.mean, saved.obs_rms.mean)
    obs, _ = env.reset(seed=3)
    action, _ = policy.predict(obs)
    assert action.shape == env.action_space.shape
    assert env.action_space.contains(action.astype(np.float32))
    expected, _ = policy.model.predict(saved.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(action, expected, rtol=0, atol=1e-5)  # float64 network copy


def test_eval_callback_logs_paper_metrics_to_tensorboard(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out = _train(tmp_path, "ppo", "DPCrane-v0", extra=["--tensorboard-log", str(tmp_path / "tb")])
    (run,) = (tmp_path / "tb").iterdir()
    acc = EventAccumulator(str(run))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    for name in ("mean_reward", "mae_position", "mse_position", "mae_hook", "mse_hook",
                 "mae_payload", "mse_payload", "mae_force", "mse_force"):  # fmt: skip
        assert f"eval/{name}" in tags
    data = np.load(out / "evaluations.npz")
    assert data["metric_mae_position"].shape == (1,)
    assert (out / "best" / "best_model.zip").is_file()
    assert (out / "best" / "best_model_vecnormalize.pkl").is_file()


def test_eval_seeds_are_fixed(tmp_path):
    from agents.callbacks import evaluate_on_seeds
    from agents.policies import ZeroPolicy

    venv = make_vec_env("DPCrane-v0", 1, None, {"episode_duration": 0.2}, backend="dummy")
    first = evaluate_on_seeds(ZeroPolicy(), venv, [5, 6])
    second = evaluate_on_seeds(ZeroPolicy(), venv, [5, 6])
    assert first[0] == second[0] and first[2] == second[2]
    assert first[0][0] != first[0][1], "different seeds, different episodes"


class _ObservationPolicy:
    """A deterministic policy that acts on what it observes (7 gains)."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.tanh(3.0 * obs[:, :7]), state


def test_a_batched_evaluation_equals_the_one_env_evaluation_seed_by_seed():
    from agents.callbacks import evaluate_on_seeds

    kwargs = {
        "episode_duration": 0.6, "control_period": 0.05, "scenario": "mismatch",
        "reward": "motion", "baseline_subtracted": True, "observe_plant": True,
        "observe_progress": True, "rail_limits": (-0.01, 1.55),  # seed 7 ends early
    }  # fmt: skip
    wrappers = [("agents.wrappers.RandomizedStart", {"targets": [0.5, 1.5]})]
    one = make_vec_env("DPCraneGainSchedule-v0", 1, None, kwargs, wrappers, backend="dummy")
    batch = make_vec_env("DPCraneGainSchedule-v0", 2, None, kwargs, wrappers, backend="native")
    seeds = [7, 8, 9]  # two batches, the second with an instance left over
    want = evaluate_on_seeds(_ObservationPolicy(), one, seeds)
    got = evaluate_on_seeds(_ObservationPolicy(), batch, seeds)
    np.testing.assert_allclose(got[0], want[0], rtol=1e-9, atol=1e-12)
    assert got[1] == want[1] == [3, 12, 12]  # one instance stops while its batch runs on
    for got_row, want_row in zip(got[2], want[2]):
        assert got_row.keys() == want_row.keys()
        for key in want_row:
            np.testing.assert_allclose(got_row[key], want_row[key], rtol=1e-9, atol=1e-12)
    assert len(set(want[0])) == 3, "different seeds, different episodes"
    with pytest.raises(ValueError, match="consecutive seeds"):
        evaluate_on_seeds(_ObservationPolicy(), batch, [7, 9])


def test_resume_from_checkpoint_continues_counts_and_stats(tmp_path):
    out = _train(tmp_path, "ppo", "DPCrane-v0", timesteps=128, extra=["--checkpoint-freq", "64"])
    ckpt = out / "checkpoints" / "rl_model_64_steps.zip"
    assert ckpt.is_file() and (out / "checkpoints" / "rl_model_vecnormalize_64_steps.pkl").is_file()
    with open(out / "checkpoints" / "rl_model_vecnormalize_64_steps.pkl", "rb") as fh:
        count_at_checkpoint = pickle.load(fh).obs_rms.count
    resumed = tmp_path / "resumed"
    argv = [
        "--algo", "ppo", "--env", "DPCrane-v0", "--timesteps", "192", "--resume", str(ckpt),
        "--hyperparam", *TINY["ppo"], TINY_NET, *SHORT_EPISODES, "--eval-freq", "0",
        "--checkpoint-freq", "0", "--output", str(resumed), "--tensorboard-log", "",
        "--no-progress-bar", "--vec-env", "dummy",
    ]  # fmt: skip
    assert train_main(argv) == 0
    assert yaml.safe_load((resumed / "config.yml").read_text())["total_timesteps"] == 192
    with open(resumed / "vecnormalize.pkl", "rb") as fh:
        assert pickle.load(fh).obs_rms.count > count_at_checkpoint


def test_zoo_copy_ships_model_stats_and_config(tmp_path):
    zoo = tmp_path / "zoo"
    extra = ["--zoo", "--zoo-dir", str(zoo), "--eval-freq", "32"]
    out = _train(tmp_path, "sac", "DPCrane-v0", extra=extra)
    shipped = zoo / "DPCrane-v0"
    assert {p.name for p in shipped.iterdir()} == {
        "model.zip",
        "vecnormalize.pkl",
        "vecnormalize.npz",
        "config.yml",
    }
    cfg = yaml.safe_load((shipped / "config.yml").read_text())
    assert cfg["model_selection"] == "best mean eval return"
    assert load_policy_spec(str(shipped)).env_id == "DPCrane-v0"
    logged = np.load(out / "evaluations.npz")
    means = logged["results"].mean(axis=1)
    best = int(np.argmax(means))  # the first of equal bests, as the callback keeps it
    assert best < len(means) - 1 == 2, "this seed's best is not its last: tells them apart"
    assert cfg["selected_at_timesteps"] == logged["timesteps"][best]
    assert cfg["best_mean_eval_return"] == pytest.approx(means[best])
    for name, value in cfg["eval_metrics"].items():  # the kept model's, not the last one's
        assert value == pytest.approx(logged[f"metric_{name}"][best], nan_ok=True), name


# CLI errors ------------------------------------------------------------------
@pytest.mark.parametrize(
    "argv, message",
    [
        (["--algo", "ppo", "--env", "NoSuchCrane-v0"], "unknown env 'NoSuchCrane-v0'"),
        (["--algo", "a2c", "--env", "DPCrane-v0"], "invalid choice: 'a2c'"),
        (["--algo", "sac", "--env", "DPCrane-v0", "--resume", "nope.zip"], "does not exist"),
        (["--algo", "sac", "--env", "DPCrane-v0", "--hyperparams", "nope.yml"], "does not exist"),
        (["--algo", "sac", "--env", "DPCrane-v0", "--env-kwargs", "target=99"], "target"),
        (["--algo", "sac", "--env", "DPCrane-v0", "--env-kwargs", "bogus=1"], "bogus"),
        (
            ["--algo", "ppo", "--env", "DPCrane-v0", "--hyperparam", "policy_kwargs=os.system"],
            "unknown name",
        ),
    ],
)
def test_train_cli_errors_are_clear(capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        train_main([*argv, "--no-progress-bar", "--tensorboard-log", ""])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "crane-train: error:" in err and message in err


# rl-zoo3 --------------------------------------------------------------------
def test_rl_zoo3_trains_with_the_shipped_hyperparams(tmp_path):
    pytest.importorskip("rl_zoo3")
    repo = Path(__file__).resolve().parents[1]
    conf = tmp_path / "ppo.yml"
    shutil.copyfile(repo / "agents" / "hyperparams" / "ppo.yml", conf)
    started = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "DPCrane-v0",
         "--gym-packages", "crane_gym", "--conf-file", str(conf), "-n", "256",
         "--eval-freq", "-1", "--save-freq", "-1", "-f", str(tmp_path / "logs"),
         "--env-kwargs", "episode_duration:0.5", "-params", "n_steps:64", "n_envs:2",
         "--seed", "0"],
        capture_output=True, text=True, cwd=repo, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    (model,) = (tmp_path / "logs" / "ppo").glob("DPCrane-v0_*/DPCrane-v0.zip")
    assert (model.parent / "DPCrane-v0" / "vecnormalize.pkl").is_file()
    assert time.perf_counter() - started < 300


def test_training_uses_the_native_vector_env_by_default(tmp_path):
    out = tmp_path / "native"
    argv = [
        "--algo", "ppo", "--env", "DPCraneResidual-v0", "--timesteps", "64",
        "--hyperparam", *TINY["ppo"], TINY_NET, *SHORT_EPISODES,
        "--eval-freq", "64", "--eval-episodes", "1", "--checkpoint-freq", "0",
        "--output", str(out), "--tensorboard-log", "", "--no-progress-bar",
    ]  # fmt: skip
    assert train_main(argv) == 0
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["vec_env"] == "native"
    assert cfg["eval_metrics"]["mae_position"] > 0.0


def test_randomized_start_vector_draws_for_the_reset_rows():
    from agents.wrappers import RandomizedStartVector

    venv = RandomizedStartVector(
        gym.make_vec("DPCrane-v0", num_envs=3, vectorization_mode="vector_entry_point"),
        scenarios=("paper-nonzero",),
    )
    _, info = venv.reset(seed=[1, 2, 3])
    np.testing.assert_array_equal(info["state"], np.tile([1.5, 0.4, 0.1, 0.0, 0.1, 0.1], (3, 1)))
    venv.step(np.zeros((3, 1), dtype=np.float32))
    mask = np.array([False, True, False])
    _, info = venv.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(info["state"][1], [1.5, 0.4, 0.1, 0.0, 0.1, 0.1])
    _, *_, info = venv.step(np.zeros((3, 1), dtype=np.float32))
    assert info["time"][1] < info["time"][0] == info["time"][2], "only instance 1 restarted"


def test_randomized_start_vector_draws_what_the_scalar_wrapper_draws_seed_by_seed():
    from agents.wrappers import RandomizedStartVector

    targets = (0.5, 1.5)
    venv = RandomizedStartVector(
        gym.make_vec("DPCrane-v0", num_envs=3, vectorization_mode="vector_entry_point"),
        targets=targets,
    )
    scalars = [RandomizedStart(gym.make("DPCrane-v0"), targets=targets) for _ in range(3)]
    _, info = venv.reset(seed=[4, 5, 6])
    _, again = venv.reset(options={"reset_mask": np.ones(3, dtype=bool)})  # unseeded
    for i, env in enumerate(scalars):
        for vector_info, kwargs in ((info, {"seed": 4 + i}), (again, {})):
            scalar_info = env.reset(**kwargs)[1]
            np.testing.assert_array_equal(vector_info["state"][i], scalar_info["state"])
            assert vector_info["target"][i] == scalar_info["target"]
    assert len(set(info["target"])) == 3
    # A seed reseeds only the instances being reset: 0 and 2 draw on from their streams.
    venv.reset(seed=[9, 9, 9], options={"reset_mask": np.array([False, True, False])})
    _, later = venv.reset(options={"reset_mask": np.ones(3, dtype=bool)})
    scalars[1].reset(seed=9)
    for i, env in enumerate(scalars):
        assert later["target"][i] == env.reset()[1]["target"]
    _, by_int = venv.reset(seed=4)  # one int: instance i gets 4 + i
    np.testing.assert_array_equal(by_int["target"], info["target"])


def test_force_budget_penalises_only_force_beyond_the_budget():
    from agents.wrappers import ForceBudget, ForceBudgetVector

    env = ForceBudget(gym.make("DPCrane-v0"), budget=100.0, weight=2.0, scale=250.0)
    plain = gym.make("DPCrane-v0")
    for wrapped_env in (env, plain):
        wrapped_env.reset(seed=0)
    for action in (0.2, 1.0):  # 50 N (inside the budget), 250 N (150 N beyond)
        a = np.array([action], dtype=np.float32)
        _, r_wrapped, *_, info = env.step(a)
        _, r_plain, *_ = plain.step(a)
        expected = 2.0 * (max(abs(info["force"]) - 100.0, 0.0) / 250.0) ** 2
        assert r_plain - r_wrapped == pytest.approx(expected)
        assert info["force_budget_penalty"] == pytest.approx(expected)
    assert expected > 0.0
    venv = ForceBudgetVector(
        gym.make_vec("DPCrane-v0", num_envs=2, vectorization_mode="vector_entry_point"),
        budget=100.0, weight=2.0,
    )  # fmt: skip
    raw = gym.make_vec("DPCrane-v0", num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    raw.reset(seed=0)
    a = np.array([[1.0], [0.1]], dtype=np.float32)
    _, r_wrapped, *_, infos = venv.step(a)
    _, r_raw, *_ = raw.step(a)
    penalty = 2.0 * (np.maximum(np.abs(infos["force"]) - 100.0, 0.0) / 250.0) ** 2
    np.testing.assert_allclose(r_raw - r_wrapped, penalty)
    assert penalty[0] > 0.0 and penalty[1] == 0.0
    with pytest.raises(ValueError, match="budget"):
        ForceBudget(gym.make("DPCrane-v0"), budget=-1.0)


def test_relative_force_budget_follows_the_controllers_starting_force():
    from agents.wrappers import ForceBudget, ForceBudgetVector

    env = ForceBudget(gym.make("DPCraneResidual-v0"), budget=1.0, relative=0.5)
    obs, _ = env.reset(seed=0, options={"initial_state": [0.0] * 6, "target": 1.0})
    assert env.episode_budget == pytest.approx(0.5 * abs(obs[10]) * 250.0)
    assert env.episode_budget > 1.0
    _, _, *_, info = env.step(np.array([1.0], dtype=np.float32))
    assert info["force_budget_penalty"] > 0.0, "a full push at the start exceeds the budget"
    venv = ForceBudgetVector(
        gym.make_vec("DPCraneResidual-v0", num_envs=2, vectorization_mode="vector_entry_point"),
        budget=1.0, relative=0.5,
    )  # fmt: skip
    obs, _ = venv.reset(seed=0, options={"initial_state": [0.0] * 6, "target": 1.0})
    np.testing.assert_allclose(venv.episode_budget, 0.5 * np.abs(obs[:, 10]) * 250.0)
    with pytest.raises(ValueError, match="relative"):
        ForceBudget(gym.make("DPCrane-v0"), relative=-1.0)


def test_action_penalty_charges_the_mean_square_of_the_clipped_action():
    from agents.wrappers import ActionPenalty, ActionPenaltyVector

    def vector():
        return gym.make_vec(
            "DPCraneTuning-v0", num_envs=2, vectorization_mode="vector_entry_point",
            scenario="paper-zero",
        )  # fmt: skip

    env = ActionPenalty(gym.make("DPCraneTuning-v0", scenario="paper-zero"), weight=0.5)
    plain = gym.make("DPCraneTuning-v0", scenario="paper-zero")
    venv, raw = ActionPenaltyVector(vector(), weight=0.5), vector()
    for e in (env, plain):
        e.reset(seed=3)
    for e in (venv, raw):
        e.reset(seed=[3, 4])
    for a in ([0.0, 0.0], [0.6, -0.2], [2.0, 1.0]):  # the last clipped to [1, 1]
        action = np.array(a, dtype=np.float32)
        _, r_wrapped, *_, info = env.step(action)
        r_plain = plain.step(action)[1]
        expected = 0.5 * np.mean(np.clip(action, -1, 1).astype(np.float64) ** 2)
        assert r_plain - r_wrapped == pytest.approx(expected, abs=1e-15)
        assert info["action_penalty"] == pytest.approx(expected, abs=1e-15)
        rows = np.stack([action, -0.5 * action])
        r_vec, r_raw = venv.step(rows)[1], raw.step(rows)[1]
        np.testing.assert_allclose(
            r_raw - r_vec, [expected, 0.5 * np.mean(np.clip(-0.5 * action, -1, 1) ** 2)]
        )
        assert r_vec[0] == pytest.approx(r_wrapped, rel=1e-10, abs=1e-12)
    assert expected == pytest.approx(0.5)
    with pytest.raises(ValueError, match="weight"):
        ActionPenalty(gym.make("DPCraneTuning-v0"), weight=float("nan"))
    with pytest.raises(ValueError, match="weight"):
        ActionPenaltyVector(raw, weight=-1.0)
    flat = ActionPenaltyVector(  # size-1 actions given as (N,): charged row by row
        gym.make_vec("DPCraneResidual-v0", num_envs=3, vectorization_mode="vector_entry_point"),
        weight=1.0,
    )
    flat_raw = gym.make_vec(
        "DPCraneResidual-v0", num_envs=3, vectorization_mode="vector_entry_point"
    )
    for e in (flat, flat_raw):
        e.reset(seed=0)
    actions = np.array([0.0, 1.0, 0.5], dtype=np.float32)
    charged = flat_raw.step(actions)[1] - flat.step(actions)[1]
    np.testing.assert_allclose(charged, [0.0, 1.0, 0.25])


# Validation on fresh episodes (agents.validate) ---------------------------------------
def test_validation_on_the_training_eval_seeds_reproduces_the_runs_own_evaluation(tmp_path):
    """``agents.validate`` builds the training-time evaluation from the model's own
    config.yml (env, kwargs, wrappers, normalisation): on the eval seeds it gives back
    the return and metrics the run recorded for the model it kept."""
    from agents.scenarios import EVAL_SEED_START, VALIDATION_SEED_START
    from agents.validate import validate

    extra = ["--hyperparam", "n_envs=4", "--eval-episodes", "3"]
    out = _train(tmp_path, "sac", "DPCraneGainSchedule-v0", extra=extra)
    logged = np.load(out / "evaluations.npz")
    best = int(np.argmax(logged["results"].mean(axis=1)))  # the evaluation that kept it
    returns, rows = validate(out / "best" / "best_model.zip", 3, EVAL_SEED_START)
    np.testing.assert_allclose(returns, logged["results"][best], rtol=1e-6, atol=1e-9)
    for name in ("mae_position", "mae_payload", "peak_force"):
        want = logged[f"metric_{name}"][best]
        assert np.mean([r[name] for r in rows]) == pytest.approx(want, rel=1e-6), name
    fresh, _ = validate(out / "best" / "best_model.zip", 3)
    assert not np.allclose(fresh, returns), "fresh seeds, other episodes"
    assert VALIDATION_SEED_START > EVAL_SEED_START + 1000


def test_validate_refuses_a_model_without_its_run_config_and_the_benchmark_seeds(
    tmp_path, capsys
):
    from agents import ZOO_DIR
    from agents.validate import main as validate_main

    shipped = ZOO_DIR / "DPCraneTuning-v0"
    shutil.copy(shipped / "model.zip", tmp_path / "model.zip")  # no config.yml beside it
    assert validate_main([str(tmp_path), "--episodes", "4"]) == 2
    assert "config.yml" in capsys.readouterr().err
    assert validate_main([str(shipped), "--episodes", "4", "--seed-start", "999998"]) == 2
    assert "benchmark" in capsys.readouterr().err


def test_validate_prints_the_paired_change_in_return_and_in_the_motion_terms(capsys):
    """A model against itself: zero change in the return and in every term."""
    from agents import ZOO_DIR
    from agents.validate import TERMS
    from agents.validate import main as validate_main

    shipped = str(ZOO_DIR / "DPCraneTuning-v0")
    assert validate_main([shipped, shipped, "--episodes", "3"]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if " - " in x]
    assert "return +0.000 [+0.000, +0.000]" in line
    for term in TERMS:
        assert f"{term} +0.0% [+0.0%, +0.0%]" in line


def test_validate_runs_a_models_prior_alone_and_refuses_a_model_without_one(capsys):
    """``prior@MODEL``: the zero action in the model's training-time evaluation env."""
    from agents import ZOO_DIR
    from agents.validate import main as validate_main
    from agents.validate import validate

    schedule = ZOO_DIR / "DPCraneGainSchedule-v0"
    prior, rows = validate(f"prior@{schedule}", 3)
    model, _ = validate(schedule, 3)
    assert len(rows) == 3 and np.all(np.isfinite(prior))
    assert not np.allclose(prior, model), "the model's residual moves its return"
    assert validate_main([f"prior@{ZOO_DIR / 'DPCraneTuning-v0'}", "--episodes", "3"]) == 2
    assert "env prior" in capsys.readouterr().err
