"""The training and benchmark command lines: interrupts, kills, broken checkpoints, silent
data problems, help and error conventions, and the trust boundary."""

import os
import pickle
import shlex
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3 import PPO

import crane_gym  # noqa: F401  (registers the ids)
from agents import ZOO_DIR
from agents.benchmark import build_parser as benchmark_parser
from agents.benchmark import main as benchmark_main
from agents.checkpoints import checkpoint_problem, checkpoint_steps, save_checkpoint
from agents.config import parse_kwargs_string, resolve_wrapper
from agents.envs import auto_backend, find_vecnormalize, make_vec_env
from agents.normalization import NormalizationStats, load_stats, save_vecnormalize
from agents.policies import load_policy_spec
from agents.train import INTERRUPTED_EXIT_CODE
from agents.train import build_parser as train_parser
from agents.train import main as train_main

REPO = Path(__file__).resolve().parents[1]
#: A PPO run small enough to save a checkpoint every rollout (64 steps, well under 1 s).
TINY_PPO = [
    "--algo", "ppo", "--env", "DPCrane-v0",
    "--hyperparam", "n_steps=32", "batch_size=32", "n_epochs=1", "n_envs=2",
    'policy_kwargs="dict(net_arch=[8])"',
    "--env-kwargs", "episode_duration=0.3",
    "--tensorboard-log", "", "--no-progress-bar", "--vec-env", "dummy",
]  # fmt: skip
#: Restores Python's Ctrl-C handler: a background process may inherit SIGINT ignored.
CHILD = (
    "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "from agents.train import main; sys.exit(main(sys.argv[1:]))"
)


def _ppo(out, timesteps, *extra):
    return [*TINY_PPO, "--timesteps", str(timesteps), "--output", str(out), *extra]


def _spawn(argv) -> subprocess.Popen:
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    return subprocess.Popen(
        [sys.executable, "-c", CHILD, *argv],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _checkpoints(out: Path) -> list[Path]:
    return sorted((out / "checkpoints").glob("rl_model_*_steps.zip"))


def _wait_for(predicate, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if proc.poll() is not None:
            raise AssertionError(f"training ended early: {proc.communicate()[1][-2000:]}")
        if time.monotonic() > deadline:
            proc.kill()
            raise AssertionError("timed out waiting for the training subprocess")
        time.sleep(0.02)


def _exit_code(argv, main=train_main) -> int:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code


@pytest.fixture(scope="module")
def run192(tmp_path_factory):
    """A finished run with checkpoints at 64, 128 and 192 steps."""
    out = tmp_path_factory.mktemp("run") / "ppo"
    assert train_main(_ppo(out, 192, "--checkpoint-freq", "64", "--eval-freq", "0")) == 0
    return out


# Ctrl-C -----------------------------------------------------------------------
def test_ctrl_c_saves_model_statistics_and_config_and_exits_130(tmp_path):
    out = tmp_path / "run"
    argv = _ppo(out, 10**6, "--checkpoint-freq", "64", "--eval-freq", "64", "--eval-episodes", "1")
    proc = _spawn(argv)
    _wait_for(lambda: _checkpoints(out) and (out / "evaluations.npz").is_file(), proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == INTERRUPTED_EXIT_CODE == 130, err[-3000:]  # why, if it ever fails
    assert "Traceback" not in err, err[-3000:]
    (line,) = [x for x in err.splitlines() if "interrupted" in x]
    assert line.startswith("crane-train: interrupted at ") and str(out) in line
    model = PPO.load(out / "model.zip", device="cpu")
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["status"] == "interrupted"
    assert config["total_timesteps"] == model.num_timesteps > 0
    with open(out / "vecnormalize.pkl", "rb") as fh:
        saved = pickle.load(fh)
    assert load_stats(out / "vecnormalize.npz").obs_rms.count == saved.obs_rms.count > 1
    policy = load_policy_spec(str(out)).build()
    assert policy.obs_normalizer is not None


# SIGKILL and broken checkpoints ---------------------------------------------------
def _assert_every_checkpoint_complete(out: Path) -> None:
    for path in _checkpoints(out):
        assert checkpoint_problem(path) is None, path
        stats = find_vecnormalize(path)
        assert stats is not None and stats.suffix == ".npz", path
        load_stats(stats)


def test_sigkill_leaves_only_complete_checkpoints_and_resume_continues(tmp_path):
    out = tmp_path / "run"
    resume: list[str] = []
    for delay in (0.0, 0.07, 0.15):  # three kills, at different points of a rollout
        before = len(_checkpoints(out))
        proc = _spawn([*_ppo(out, 10**6, "--checkpoint-freq", "64", "--eval-freq", "0"),
                       "--force", *resume])  # fmt: skip
        _wait_for(lambda n=before: len(_checkpoints(out)) >= n + 2, proc)
        time.sleep(delay)
        proc.kill()
        proc.communicate(timeout=60)
        _assert_every_checkpoint_complete(out)
        newest = max(_checkpoints(out), key=checkpoint_steps)
        resume = ["--resume", str(newest)]
    steps = PPO.load(newest, device="cpu").num_timesteps
    resumed = tmp_path / "resumed"
    assert train_main([*_ppo(resumed, steps + 64, "--checkpoint-freq", "0", "--eval-freq", "0"),
                       *resume]) == 0  # fmt: skip
    assert yaml.safe_load((resumed / "config.yml").read_text())["total_timesteps"] == steps + 64


def test_an_interrupted_checkpoint_write_leaves_no_file(tmp_path):
    class SavesHalf:
        replay_buffer = None

        def save(self, fh):
            fh.write(b"PK\x03\x04 half a zip")
            raise KeyboardInterrupt

        def get_vec_normalize_env(self):
            return None

    target = tmp_path / "rl_model_64_steps.zip"
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(SavesHalf(), target)
    assert os.listdir(tmp_path) == [], "neither a truncated checkpoint nor a temporary file"


@pytest.mark.parametrize("damage", ["truncate", "empty"])
def test_broken_resume_checkpoint_names_the_newest_complete_one(run192, tmp_path, damage, capsys):
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    for path in (run192 / "checkpoints").iterdir():
        (folder / path.name).write_bytes(path.read_bytes())
    broken = folder / "rl_model_192_steps.zip"
    data = broken.read_bytes()
    broken.write_bytes(data[: len(data) // 2] if damage == "truncate" else b"")
    argv = _ppo(tmp_path / "resumed", 256, "--resume", str(broken))
    assert _exit_code(argv) == 2
    err = capsys.readouterr().err
    assert f"--resume {broken} cannot be used" in err
    assert ("empty" if damage == "empty" else "zip") in err
    assert f"pass --resume {folder / 'rl_model_128_steps.zip'}" in err
    assert "Traceback" not in err


def test_resume_without_statistics_is_refused(run192, tmp_path, capsys):
    ckpt = tmp_path / "rl_model_128_steps.zip"
    ckpt.write_bytes((run192 / "checkpoints" / ckpt.name).read_bytes())
    assert _exit_code(_ppo(tmp_path / "a", 256, "--resume", str(ckpt))) == 2
    assert "would restart from zero" in capsys.readouterr().err
    argv = _ppo(tmp_path / "b", 256, "--resume", str(run192 / "checkpoints" / ckpt.name))
    assert _exit_code([*argv, "--hyperparam", "normalize=false"]) == 2
    assert "pass --hyperparam normalize=true" in capsys.readouterr().err


# Silent data problems ------------------------------------------------------------
def test_model_whose_config_normalizes_needs_its_statistics(run192, tmp_path, capsys):
    for name in ("model.zip", "config.yml"):
        (tmp_path / name).write_bytes((run192 / name).read_bytes())
    with pytest.raises(ValueError, match="raw observations"):
        load_policy_spec(str(tmp_path))
    argv = ["--policies", str(tmp_path), "--episodes", "1", "--no-progress-bar"]
    assert _exit_code(argv, benchmark_main) == 2
    assert "no VecNormalize statistics lie beside it" in capsys.readouterr().err


def test_benchmark_reference_must_be_one_of_the_policies(tmp_path, capsys):
    argv = ["--policies", "nsstc", "zero", "--reference", "nstc", "--scenarios", "paper-zero",
            "--episodes", "1", "--out", str(tmp_path), "--no-progress-bar"]  # fmt: skip
    assert _exit_code(argv, benchmark_main) == 2
    err = capsys.readouterr().err
    assert "--reference 'nstc'" in err and "['nsstc', 'zero']" in err
    assert not any(tmp_path.iterdir()), "nothing was run"


def test_rerun_makes_a_new_run_folder_and_explicit_output_needs_force(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = [*TINY_PPO, "--timesteps", "64", "--checkpoint-freq", "0", "--eval-freq", "0"]
    assert train_main(argv) == 0
    first = tmp_path / "runs" / "DPCrane-v0" / "ppo_seed0"
    before = (first / "model.zip").read_bytes()
    assert train_main(argv) == 0
    second = first.with_name("ppo_seed0_2")
    assert (second / "model.zip").is_file() and (first / "model.zip").read_bytes() == before
    explicit = [*argv, "--output", str(first)]
    assert _exit_code(explicit) == 2
    assert train_main([*explicit, "--force"]) == 0


def test_recorded_command_is_shell_quoted(run192):
    command = yaml.safe_load((run192 / "config.yml").read_text())["command"]
    words = shlex.split(command)
    assert words[:3] == ["python", "-m", "agents.train"]
    assert words[3:] == _ppo(run192, 192, "--checkpoint-freq", "64", "--eval-freq", "0")


# CLI conventions ------------------------------------------------------------------
@pytest.mark.parametrize("make_parser", [train_parser, benchmark_parser])
def test_every_flag_has_help_and_no_fake_default(make_parser):
    parser = make_parser()
    for action in parser._actions:
        assert action.help, f"{action.option_strings} has no help"
    text = " ".join(parser.format_help().split())
    assert "default: None" not in text and "default: []" not in text
    assert "trust:" in text and "Load only models and statistics you made" in text


def test_help_says_where_yaml_defaults_come_from():
    text = " ".join(train_parser().format_help().split())
    for flag in ("--n-envs N_ENVS", "--timesteps TIMESTEPS"):
        assert flag in text
    assert "(default: the entry's n_envs)" in text
    assert "(default: the entry's n_timesteps)" in text
    assert "(default: agents/hyperparams/<algo>.yml)" in text


def test_unknown_hyperparameter_names_the_close_match(tmp_path, capsys):
    assert _exit_code(_ppo(tmp_path / "a", 64, "--hyperparam", "n_step=64")) == 2
    err = capsys.readouterr().err
    assert "unknown hyperparameter 'n_step' for ppo; did you mean 'n_steps'?" in err
    assert "allowed:" in err and "gae_lambda" in err and "Traceback" not in err
    typo = tmp_path / "ppo.yml"
    typo.write_text("default:\n  policy: MlpPolicy\n  n_timesteps: 64\n  lerning_rate: 0.001\n")
    assert _exit_code(["--algo", "ppo", "--env", "DPCrane-v0", "--hyperparams", str(typo)]) == 2
    err = capsys.readouterr().err
    assert "ppo.yml[default]: unknown hyperparameter 'lerning_rate'" in err
    assert "did you mean 'learning_rate'?" in err


#: SAC collecting train_freq=5 x n_envs=1 steps per rollout.
TINY_SAC = [
    "--algo", "sac", "--env", "DPCrane-v0", "--n-envs", "1",
    "--hyperparam", "learning_starts=16", "batch_size=8", "buffer_size=500", "train_freq=5",
    "gradient_steps=1", 'policy_kwargs="dict(net_arch=[8])"',
    "--env-kwargs", "episode_duration=0.3",
    "--tensorboard-log", "", "--no-progress-bar", "--vec-env", "dummy",
]  # fmt: skip


@pytest.mark.parametrize(
    "base, timesteps, planned",
    [(TINY_PPO, 100, 128), (TINY_SAC, 48, 50)],  # PPO: n_steps=32 x n_envs=2; SAC: 5 x 1
)
def test_timesteps_rounding_is_announced(tmp_path, capsys, base, timesteps, planned):
    out = tmp_path / "run"
    argv = [*base, "--timesteps", str(timesteps), "--output", str(out),
            "--checkpoint-freq", "0", "--eval-freq", "0"]  # fmt: skip
    assert train_main(argv) == 0
    assert f"--timesteps {timesteps} becomes {planned} env steps" in capsys.readouterr().err
    assert yaml.safe_load((out / "config.yml").read_text())["total_timesteps"] == planned


def test_auto_vec_env_uses_the_native_env_only_where_it_is_faster():
    assert auto_backend("DPCrane-v0", 1) == "dummy"
    assert auto_backend("DPCraneResidual-v0", 1) == "dummy"
    assert auto_backend("DPCraneResidual-v0", 2) == "native"
    assert auto_backend("DPCrane-v0", 64) == "native"
    assert auto_backend("CartPole-v1", 64) == "dummy", "not a crane id"
    with pytest.raises(ValueError, match="only crane-gym ids"):
        make_vec_env("CartPole-v1", 2, 0, backend="native")


def test_non_crane_id_trains_with_auto_vec_env(tmp_path):
    argv = ["--algo", "ppo", "--env", "CartPole-v1", "--timesteps", "32", "--n-envs", "1",
            "--hyperparam", "n_steps=32", "batch_size=32", "n_epochs=1",
            "--eval-freq", "0", "--checkpoint-freq", "0", "--output", str(tmp_path / "cp"),
            "--tensorboard-log", "", "--no-progress-bar"]  # fmt: skip
    assert train_main(argv) == 0
    assert yaml.safe_load((tmp_path / "cp" / "config.yml").read_text())["vec_env"] == "dummy"


# Trust boundary -------------------------------------------------------------------
def test_hyperparameter_file_cannot_run_a_command(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    marker = tmp_path / "pwned"
    evil = tmp_path / "evil.yml"
    evil.write_text(
        "default: {policy: MlpPolicy, n_timesteps: 64, "
        f"env_wrapper: [{{typing.cast: {{val: 'touch {marker}'}}}}, os.system]}}\n"
    )
    argv = ["--algo", "ppo", "--env", "DPCrane-v0", "--hyperparams", str(evil),
            "--tensorboard-log", "", "--no-progress-bar"]  # fmt: skip
    assert _exit_code(argv) == 2
    err = capsys.readouterr().err
    assert "env_wrapper 'typing.cast' is not allowed" in err and "agents.wrappers.*" in err
    assert not marker.exists()
    assert not (tmp_path / "runs").exists()


def test_wrapper_and_kwargs_names_are_allowlisted():
    import torch

    assert resolve_wrapper("gymnasium.wrappers.TimeLimit") is gym.wrappers.TimeLimit
    assert resolve_wrapper("agents.wrappers.RandomizedStart").__name__ == "RandomizedStart"
    for path in ("os.system", "crane_gym.wrappers.core.np", "agents.wrappersx.Y"):
        with pytest.raises(ValueError, match="not"):
            resolve_wrapper(path)
    good = parse_kwargs_string("dict(activation_fn=nn.ReLU, optimizer_class=th.optim.Adam)")
    assert good == {"activation_fn": torch.nn.ReLU, "optimizer_class": torch.optim.Adam}
    for bad in ("th.load", "th.hub.load", "nn.init.xavier_uniform_", "nn.functional",
                "torch.optim.Optimizer.zero_grad"):  # fmt: skip
        with pytest.raises(ValueError):
            parse_kwargs_string(f"dict(activation_fn={bad})")


def _observations(env_id, env_kwargs=None, n=40):
    """Observations of a random-action rollout (with resets)."""
    env = gym.make(env_id, **(env_kwargs or {}))
    rows = [env.reset(seed=0)[0]]
    rng = np.random.default_rng(0)
    while len(rows) < n:
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        obs, _, terminated, truncated, _ = env.step(action)
        rows.append(env.reset()[0] if terminated or truncated else obs)
    return np.asarray(rows, dtype=np.float32)


@pytest.mark.parametrize("model", sorted(p.name for p in ZOO_DIR.iterdir() if p.is_dir()))
def test_shipped_npz_statistics_equal_their_pickles(model):
    folder = ZOO_DIR / model
    with open(folder / "vecnormalize.pkl", "rb") as fh:
        pickled = pickle.load(fh)
    arrays = NormalizationStats.from_npz(folder / "vecnormalize.npz")
    config = yaml.safe_load((folder / "config.yml").read_text())
    obs = _observations(config["env_id"], config["env_kwargs"])
    np.testing.assert_array_equal(arrays.normalize_obs(obs), pickled.normalize_obs(obs))
    assert arrays.clip_obs == pickled.clip_obs and arrays.norm_reward == pickled.norm_reward
    assert find_vecnormalize(folder / "model.zip") == folder / "vecnormalize.npz"


def test_npz_loads_like_the_pickle_and_the_pickle_alone_warns(tmp_path):
    venv = make_vec_env("DPCrane-v0", 2, 0, {"episode_duration": 0.3}, backend="dummy")
    from stable_baselines3.common.vec_env import VecNormalize

    norm = VecNormalize(venv, clip_obs=5.0, gamma=0.9)
    norm.reset()
    for _ in range(20):
        norm.step(np.ones((2, 1), dtype=np.float32))
    path = save_vecnormalize(norm, tmp_path / "vecnormalize.pkl")
    rebuilt = load_stats(path).to_vecnormalize(venv, training=False)
    obs = _observations("DPCrane-v0", {"episode_duration": 0.3})
    np.testing.assert_array_equal(rebuilt.normalize_obs(obs), norm.normalize_obs(obs))
    np.testing.assert_array_equal(rebuilt.ret_rms.var, norm.ret_rms.var)
    assert (rebuilt.clip_obs, rebuilt.gamma) == (5.0, 0.9)
    (tmp_path / "vecnormalize.npz").unlink()
    with pytest.warns(UserWarning, match="pickle can run code"):
        from_pickle = load_stats(path)
    np.testing.assert_array_equal(from_pickle.normalize_obs(obs), norm.normalize_obs(obs))
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        save_vecnormalize(norm, path)
        load_stats(path)  # the .npz again: no warning


@pytest.mark.parametrize("prefix", ["../../escaped_", "/tmp/absolute_", "sub/../../x_"])
def test_benchmark_prefix_cannot_leave_out(tmp_path, capsys, prefix):
    out = tmp_path / "a" / "out"
    argv = ["--policies", "zero", "--scenarios", "paper-zero", "--episodes", "1",
            "--duration", "0.05", "--out", str(out), "--prefix", prefix,
            "--no-progress-bar"]  # fmt: skip
    assert _exit_code(argv, benchmark_main) == 2
    assert "would write outside --out" in capsys.readouterr().err
    assert not any(tmp_path.rglob("*escaped_*")) and not out.exists()
