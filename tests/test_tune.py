"""``python -m agents.tune``: search spaces, batched gain trials, presets, shared studies
(exact budgets, heartbeats, several workers, a killed worker), RL studies and the report."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import optuna
import pytest
import yaml
from optuna.trial import TrialState

from agents import scenarios
from agents.config import load_train_config, parse_kwargs_string
from agents.tune import main as tune_main
from agents.tuning import load_preset
from agents.tuning.evaluate import EpisodeSetup, GainEvaluator
from agents.tuning.gains import GainStudy, check_training_seeds, tune_gains
from agents.tuning.presets import write_preset
from agents.tuning.space import SEARCH_SPACES, search_space
from agents.tuning.study import (
    HEARTBEAT_ATTR,
    StudyConfigMismatch,
    StudyOptions,
    _quiet_experimental,
    open_storage,
    open_study,
    run_worker,
)
from crane_gym.envs.features import DEFAULT_RANGES

ROOT = Path(__file__).resolve().parents[1]
#: A gain study small enough for a test: 2 seeds of 0.2 s episodes per trial.
TINY = ["--scenario", "paper-zero", "--episodes", "2", "--episode-duration", "0.2"]
TINY_SPEC = GainStudy(scenario="paper-zero", episodes=2, episode_duration=0.2)


def _options(tmp_path, **kw):
    base = {"n_trials": 4, "batch": 2, "out": tmp_path, "progress": False, "plots": False}
    return StudyOptions(**{**base, **kw})


def _states(study):
    counts = {}
    for t in study.get_trials(deepcopy=False):
        counts[t.state.name] = counts.get(t.state.name, 0) + 1
    return counts


# Search spaces -----------------------------------------------------------------------------------
def test_search_spaces_come_from_the_controllers_tunables():
    nsstc = SEARCH_SPACES["nsstc"]
    assert nsstc.default == ("theta", "gamma")
    gains = ("theta", "gamma", "lambda1", "lambda2", "lambda3", "lambda4", "surface_blend")
    assert nsstc.names == gains
    for d in nsstc.dimensions:
        assert (d.low, d.high) == DEFAULT_RANGES[d.name]
    assert [d.name for d in nsstc.dimensions if d.log] == ["gamma"]
    assert SEARCH_SPACES["ismc"].names == ("k", "eta", "surface_blend")
    sub = search_space("nsstc", ["lambda1", "theta"])
    assert sub.names == ("theta", "lambda1")  # the space's order
    with pytest.raises(ValueError, match=r"\['zeta'\] are not searchable for 'nsstc'"):
        search_space("nsstc", ["zeta"])
    with pytest.raises(ValueError, match="no search space for baseline 'pid'"):
        search_space("pid")


# Batched trials ----------------------------------------------------------------------------------
def test_trials_batched_in_one_run_equal_separate_runs():
    """Gain sets share one vector env (instance j*len(seeds)+i = set j, seed i) and get the
    same episodes as each set run alone, bit for bit; a cached env keeps no earlier gains."""
    setup = EpisodeSetup("nsstc", "mismatch", episode_duration=0.3)
    sets = [{"theta": 2.5, "gamma": 20.0}, {}, {"theta": 6.0, "lambda1": 10.0}]
    evaluator = GainEvaluator(setup, seeds=[5, 6])
    together = evaluator.run(sets)
    alone = [GainEvaluator(setup, seeds=[5, 6]).run([s])[0] for s in sets]
    again = evaluator.run([sets[1]])[0]  # after the batch: Table 3 again
    for rows_a, rows_b in zip(together, alone):
        for a, b in zip(rows_a, rows_b):
            assert a == b
    assert again == alone[1]
    assert together[0][0] != together[1][0]


def test_a_baseline_relative_evaluator_prices_each_episode_over_the_default_gains():
    from crane_gym.costs import EXCESS_TERMS, excess_metrics

    setup = EpisodeSetup("nsstc", "paper-nonzero", episode_duration=0.5)
    fast = {"lambda1": 60.0, "lambda2": 60.0}
    plain = GainEvaluator(setup, seeds=[5, 6]).run([{}, fast])
    relative = GainEvaluator(setup, seeds=[5, 6], baseline_relative=True).run([{}, fast])
    for i in range(2):
        assert relative[0][i] == {**plain[0][i], **{t: 0.0 for t in EXCESS_TERMS}}
        assert relative[1][i] == {**plain[1][i], **excess_metrics(plain[1][i], plain[0][i])}
    assert relative[1][0]["peak_force_excess"] > 0.0
    # Without a default set in the batch the evaluator runs the default gains itself.
    alone = GainEvaluator(setup, seeds=[5, 6], baseline_relative=True).run([fast])
    assert alone[0] == relative[1]


def test_training_seeds_stay_below_the_benchmarks():
    assert scenarios.EVAL_SEED_START < scenarios.TUNE_SEED_START < scenarios.BENCHMARK_SEED_START
    assert list(check_training_seeds(scenarios.TUNE_SEED_START, 3)) == [100_000, 100_001, 100_002]
    with pytest.raises(ValueError, match="reaches the benchmark's seeds"):
        check_training_seeds(scenarios.BENCHMARK_SEED_START - 1, 2)
    with pytest.raises(SystemExit):
        tune_main(["gains", *TINY, "--seed-start", str(scenarios.BENCHMARK_SEED_START)])


# Presets -----------------------------------------------------------------------------------------
def test_a_preset_file_round_trips_and_the_env_takes_its_kwargs(tmp_path):
    path = write_preset(
        tmp_path / "best.yml",
        "nsstc",
        {"theta": np.float64(4.5), "gamma": 12.0},
        scenario="wind",
        cost="paper",
    )
    name, kwargs = load_preset(path)
    assert (name, kwargs) == ("nsstc", {"theta": 4.5, "gamma": 12.0})
    env = gym.make_vec(
        "DPCraneResidual-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        baseline=name,
        controller_kwargs=kwargs,
    )
    assert env.controller.params.theta == 4.5 and list(env.controller.gamma) == [12.0, 12.0]
    env.close()


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("- 1\n", "must be a mapping with 'baseline'"),
        ("baseline: pid\n", "unknown baseline 'pid'"),
        ("baseline: nsstc\ncontroller_kwargs: [1]\n", "controller_kwargs must be a mapping"),
        ("baseline: nsstc\ncontroller_kwargs: {zeta: 1}\n", r"no field\(s\) \['zeta'\]"),
        ("baseline: nsstc\ncontroller_kwargs: {theta: 1.0}\n", "theta must be finite and >= 2"),
        ("baseline: [\n", "not valid YAML"),
    ],
)
def test_bad_preset_files_are_refused_naming_the_file(tmp_path, text, match):
    path = tmp_path / "p.yml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        load_preset(path)
    assert str(path) in str(err.value)
    with pytest.raises(ValueError, match="does not exist"):
        load_preset(tmp_path / "missing.yml")


# One worker --------------------------------------------------------------------------------------
def test_a_gain_study_writes_its_run_folder_and_starts_from_table3(tmp_path):
    result = tune_gains(TINY_SPEC, _options(tmp_path, n_trials=5, batch=3, plots=True))
    study = result.study
    assert _states(study) == {"COMPLETE": 5}  # batches of 3 then 2: exactly the budget
    first = study.trials[0]
    assert first.params == {"theta": 3.0, "gamma": 50.0} and first.user_attrs["preset"]
    assert set(first.user_attrs) >= {"cost_std", "mae_position", "terminated"}
    run = result.run_dir
    assert {p.name for p in run.iterdir()} >= {
        "study.db",
        "trials.json",
        "best.yml",
        "history.png",
        "importances.png",
        "parallel_coordinate.png",
    }
    name, kwargs = load_preset(run / "best.yml")
    assert kwargs == study.best_params and name == "nsstc"
    record = yaml.safe_load((run / "best.yml").read_text())
    assert record["scenario"] == "paper-zero" and record["value"] == pytest.approx(study.best_value)
    rows = json.loads((run / "trials.json").read_text())["trials"]
    assert [r["number"] for r in rows] == [0, 1, 2, 3, 4]
    # The same command continues the study to the new total.
    again = tune_gains(TINY_SPEC, _options(tmp_path, n_trials=7, batch=3))
    assert again.finished_here == 2 and _states(again.study) == {"COMPLETE": 7}


def test_one_worker_reproduces_a_study_from_its_seed(tmp_path):
    def params(folder, seed):
        r = tune_gains(
            TINY_SPEC, _options(folder, n_trials=3, batch=3, seed=seed), enqueue_defaults=False
        )
        return [t.params for t in r.study.trials]

    a, b = params(tmp_path / "a", 3), params(tmp_path / "b", 3)
    assert a == b
    assert params(tmp_path / "c", 4) != a


def test_a_resumed_study_must_measure_the_same_thing(tmp_path):
    tune_gains(TINY_SPEC, _options(tmp_path, n_trials=1, batch=1))
    other = GainStudy(scenario="paper-zero", episodes=3, episode_duration=0.2)
    with pytest.raises(StudyConfigMismatch, match="episodes differ"):
        tune_gains(other, _options(tmp_path, n_trials=1), name=TINY_SPEC.default_name())


def test_a_trial_beyond_the_budget_is_given_back_before_it_runs(tmp_path):
    storage, heartbeat = open_storage(None, tmp_path / "s.db", heartbeat_interval=0)
    study, _ = open_study("s", storage, "minimize", {}, seed=0)
    for _ in range(2):  # another worker's trials, still running
        study.ask().suggest_float("x", 0, 1)
    evaluated = []

    def evaluate(trials, payloads):
        evaluated.extend(t.number for t in trials)
        return [0.0 for _ in trials]

    # Asks race: simulate a worker that counted before the two were asked.
    from agents.tuning import study as study_module

    kept = study_module._ask_batch(study, 2, 3, lambda t: t.suggest_float("x", 0, 1), 0, heartbeat)
    assert [t.number for t, _ in kept] == [2]
    over = study.trials[3]
    assert over.state == TrialState.FAIL and over.user_attrs["over_budget"]
    assert (
        run_worker(
            study, heartbeat, n_trials=3, suggest=lambda t: None, evaluate=evaluate, progress=False
        )
        == 0
    )  # budget full; no heartbeat, so no waiting
    assert evaluated == []


def test_an_error_fails_the_batch_and_is_raised(tmp_path):
    storage, heartbeat = open_storage(None, tmp_path / "s.db", heartbeat_interval=0)
    study, _ = open_study("s", storage, "minimize", {}, seed=0)

    def evaluate(trials, payloads):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        run_worker(
            study,
            heartbeat,
            n_trials=3,
            suggest=lambda t: t.suggest_float("x", 0, 1),
            evaluate=evaluate,
            batch=2,
            progress=False,
        )
    assert _states(study) == {"FAIL": 2}


def _assert_failed_and_retried(study, dead, live) -> None:
    """``dead`` is failed and queued again with its parameters; ``live`` still runs."""
    trials = study.get_trials()
    assert trials[dead.number].state == TrialState.FAIL
    assert trials[live.number].state == TrialState.RUNNING
    retry = trials[-1]
    assert retry.state == TrialState.WAITING and retry.params == trials[dead.number].params
    assert retry.system_attrs["failed_trial"] == dead.number


def test_journal_storage_heartbeats_fail_and_retry_a_dead_workers_trial(tmp_path):
    """Optuna's journal storage has no heartbeat: the fallback keeps it in a system attribute."""
    storage, heartbeat = open_storage(
        f"journal:{tmp_path / 'j.log'}",
        tmp_path / "unused.db",
        heartbeat_interval=1,
        grace_period=2,
    )
    study, _ = open_study("j", storage, "minimize", {}, seed=0)
    dead = study.ask()
    dead.suggest_float("x", 0, 1)
    heartbeat.beat(dead._trial_id)
    live = study.ask()
    live.suggest_float("x", 0, 1)
    storage.set_trial_system_attr(dead._trial_id, HEARTBEAT_ATTR, time.time() - 10)
    heartbeat.beat(live._trial_id)
    assert heartbeat.fail_stale(study) == [dead.number]
    _assert_failed_and_retried(study, dead, live)
    assert heartbeat.fail_stale(study) == []


def test_a_trial_whose_worker_died_before_its_first_heartbeat_is_failed_and_retried(tmp_path):
    """Optuna's RDB storage never fails a running trial without a heartbeat: a worker
    killed between creating a trial and its first beat would leave it running for ever,
    and every other worker waiting for it. It is failed by its start time instead."""
    storage, heartbeat = open_storage(
        None, tmp_path / "s.db", heartbeat_interval=1, grace_period=2
    )
    assert heartbeat.native
    study, _ = open_study("s", storage, "minimize", {}, seed=0)
    with _quiet_experimental():  # as the worker asks
        dead = study.ask()  # never beats
        live = study.ask()
    dead.suggest_float("x", 0, 1)
    live.suggest_float("x", 0, 1)
    heartbeat.beat(live._trial_id)
    assert heartbeat.fail_stale(study) == []  # not past the grace period yet
    time.sleep(2.5)
    heartbeat.beat(live._trial_id)
    assert heartbeat.fail_stale(study) == [dead.number]
    _assert_failed_and_retried(study, dead, live)
    assert heartbeat.fail_stale(study) == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"spec": "mysql"}, "must be a SQLAlchemy URL"),
        ({"heartbeat_interval": 5, "grace_period": 5}, "must exceed --heartbeat-interval"),
        ({"heartbeat_interval": -1}, "--heartbeat-interval must be >= 0"),
    ],
)
def test_bad_storage_settings_are_refused(tmp_path, kwargs, match):
    spec = kwargs.pop("spec", None)
    with pytest.raises(ValueError, match=match):
        open_storage(spec, tmp_path / "s.db", **kwargs)


# Several workers ---------------------------------------------------------------------------------
def _worker(storage, out, n_trials, *extra):
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    cmd = [
        sys.executable,
        "-m",
        "agents.tune",
        "gains",
        *TINY,
        "--n-trials",
        str(n_trials),
        "--batch",
        "2",
        "--study-name",
        "shared",
        "--storage",
        storage,
        "--out",
        str(out),
        "--no-progress-bar",
        "--no-plots",
        "--heartbeat-interval",
        "1",
        "--grace-period",
        "3",
        *extra,
    ]
    return subprocess.Popen(
        cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def _load(storage):
    if storage.startswith("journal:"):
        backend = optuna.storages.journal.JournalFileBackend(storage[len("journal:") :])
        return optuna.load_study(
            study_name="shared", storage=optuna.storages.JournalStorage(backend)
        )
    return optuna.load_study(study_name="shared", storage=storage)


def _check_exact(study, n):
    trials = study.get_trials()
    numbers = [t.number for t in trials]
    assert len(set(numbers)) == len(numbers)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    assert len(complete) == n
    assert not [t for t in trials if t.state in (TrialState.RUNNING, TrialState.WAITING)]
    params = [tuple(sorted(t.params.items())) for t in complete]
    assert len(set(params)) == n  # no parameter set run twice
    return trials


@pytest.mark.parametrize("kind", ["sqlite", "journal"])
def test_two_workers_together_finish_exactly_the_requested_trials(tmp_path, kind):
    storage = (
        f"sqlite:///{tmp_path / 'shared.db'}"
        if kind == "sqlite"
        else f"journal:{tmp_path / 'j.log'}"
    )
    workers = [_worker(storage, tmp_path, 9, "--seed", "0") for _ in range(2)]
    outputs = [w.communicate(timeout=120)[0] for w in workers]
    assert [w.returncode for w in workers] == [0, 0], outputs
    trials = _check_exact(_load(storage), 9)
    assert not [
        t for t in trials if t.state == TrialState.FAIL and not t.user_attrs.get("over_budget")
    ]


def test_a_killed_workers_trial_is_failed_by_heartbeat_and_rerun(tmp_path):
    storage = f"sqlite:///{tmp_path / 'shared.db'}"
    victim = _worker(storage, tmp_path, 5, "--trial-delay", "120")
    names = set(TINY_SPEC.space.names)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        time.sleep(0.3)
        try:
            running = _load(storage).get_trials(states=(TrialState.RUNNING,))
        except KeyError:  # study not created yet
            continue
        # Wait for wholly sampled trials: one killed before all its parameters are drawn
        # is retried with the ones it had and fresh draws of the rest.
        if running and all(set(t.params) == names for t in running):
            break
    assert running, "the victim never started a trial"
    killed = sorted(t.number for t in running)
    os.kill(victim.pid, signal.SIGKILL)
    victim.communicate()
    survivor = _worker(storage, tmp_path, 5)
    out = survivor.communicate(timeout=120)[0]
    assert survivor.returncode == 0, out
    trials = _check_exact(_load(storage), 5)
    by_number = {t.number: t for t in trials}
    for number in killed:
        assert by_number[number].state == TrialState.FAIL
        retries = [t for t in trials if t.system_attrs.get("failed_trial") == number]
        assert len(retries) == 1 and retries[0].state == TrialState.COMPLETE
        assert retries[0].params == by_number[number].params


# RL studies --------------------------------------------------------------------------------------
RL_TINY = [
    "rl", "--algo", "sac", "--env", "DPCraneResidual-v0",
    "--env-kwargs", "episode_duration=0.3", "control_period=0.05",
    "--timesteps", "96", "--n-envs", "2", "--eval-freq", "32", "--eval-episodes", "1",
    "--hyperparam", "learning_starts=16", "buffer_size=500",
    "--no-progress-bar", "--no-plots",
]  # fmt: skip


def test_an_rl_study_tunes_and_writes_a_hyperparameter_file(tmp_path):
    pytest.importorskip("rl_zoo3")
    assert (
        tune_main([*RL_TINY, "--n-trials", "1", "--out", str(tmp_path), "--study-name", "r"]) == 0
    )
    study = optuna.load_study(study_name="r", storage=f"sqlite:///{tmp_path / 'r' / 'study.db'}")
    assert _states(study) == {"COMPLETE": 1}
    assert all(len(t.intermediate_values) == 3 for t in study.trials)
    best_file = tmp_path / "r" / "best_hyperparams.yml"
    cfg = load_train_config("sac", "DPCraneResidual-v0", best_file)
    sampled = study.best_trial.user_attrs["hyperparams"]
    for key, value in sampled.items():
        assert cfg.algo_kwargs[key] == value
    assert cfg.n_timesteps == load_train_config("sac", "DPCraneResidual-v0").n_timesteps
    parse_kwargs_string(cfg.algo_kwargs["policy_kwargs"])


def test_an_rl_trial_below_the_median_is_pruned(tmp_path):
    pytest.importorskip("rl_zoo3")
    storage = f"sqlite:///{tmp_path / 'p.db'}"
    study = optuna.create_study(study_name="p", storage=storage, direction="maximize")
    for _ in range(5):  # earlier trials that returned far more at every evaluation
        study.add_trial(
            optuna.trial.create_trial(
                value=1e9, intermediate_values={1: 1e9, 2: 1e9, 3: 1e9}, params={}, distributions={}
            )
        )
    args = [
        *RL_TINY,
        "--n-trials",
        "6",
        "--storage",
        storage,
        "--study-name",
        "p",
        "--out",
        str(tmp_path),
        "--n-startup-trials",
        "5",
    ]
    assert tune_main(args) == 0  # the command adopts the study (it stored no settings yet)
    last = study.trials[-1]
    assert last.state == TrialState.PRUNED and len(last.intermediate_values) == 1


def test_sampled_policy_kwargs_are_written_as_kwargs_strings():
    from torch import nn

    from agents.tuning.rl import kwargs_string

    text = kwargs_string(
        {"net_arch": {"pi": [64], "vf": [64, 64]}, "activation_fn": nn.ReLU, "log_std_init": -1.5}
    )
    assert (
        text
        == "dict(net_arch=dict(pi=[64], vf=[64, 64]), activation_fn=nn.ReLU, log_std_init=-1.5)"
    )
    assert parse_kwargs_string(text) == {
        "net_arch": {"pi": [64], "vf": [64, 64]},
        "activation_fn": nn.ReLU,
        "log_std_init": -1.5,
    }


# The report --------------------------------------------------------------------------------------
def test_the_report_tunes_compares_and_writes_the_page_and_presets(tmp_path):
    doc, tuned = tmp_path / "TUNING.md", tmp_path / "tuned"
    argv = [
        "report",
        "--scenarios",
        "paper-nonzero",
        "--n-trials",
        "3",
        "--episodes",
        "2",
        "--episode-duration",
        "0.2",
        "--batch",
        "3",
        "--eval-episodes",
        "10",
        "--jobs",
        "1",
        "--runs",
        str(tmp_path / "runs"),
        "--doc",
        str(doc),
        "--tuned-dir",
        str(tuned),
        "--no-progress-bar",
    ]
    assert tune_main(argv) == 0
    page = doc.read_text()
    assert page.startswith("# Tuning: the best fixed gains\n\nGenerated by ")
    assert "`python -m agents.tune report --preset docs`" in page.splitlines()[2]
    for heading in (
        "## Throughput",
        "## Best gains (training seeds)",
        "## Held-out comparison with Table 3",
    ):
        assert heading in page
    assert page.count("| | tuned ") == 2  # both spaces compared with Table 3
    expected = {"theta-gamma": {"theta", "gamma"}, "gains": set(SEARCH_SPACES["nsstc"].names)}
    expected["gains"].discard("surface_blend")  # the report's "gains" space lists its names
    for space, names in expected.items():
        name, kwargs = load_preset(tuned / "paper-nonzero" / space / "best.yml")
        assert name == "nsstc" and set(kwargs) == names
    with pytest.raises(SystemExit):  # an earlier campaign is neither mixed in nor deleted silently
        tune_main(argv)


def test_the_committed_tuned_presets_load_and_the_page_lists_them():
    """agents/tuned/ and its pages come from `python -m agents.tune report --preset <name>`."""
    from agents.tuning.report import CAMPAIGNS, command_of

    files = sorted((ROOT / "agents" / "tuned").glob("*/*/best.yml"))
    assert files, "run: python -m agents.tune report --preset docs --fresh"
    pages = {
        label: (name, (ROOT / c.doc).read_text())
        for name, c in CAMPAIGNS.items()
        for label, _ in c.spaces
    }
    for path in files:
        name, kwargs = load_preset(path)
        record = yaml.safe_load(path.read_text())
        scenario, space = path.parent.parent.name, path.parent.name
        preset, page = pages[space]
        assert record["generated_by"] == command_of(preset)
        assert name == "nsstc" and record["scenario"] == scenario
        assert record["training_seeds"]["start"] == scenarios.TUNE_SEED_START
        assert record["held_out"]["seeds"]["start"] == scenarios.BENCHMARK_SEED_START
        assert f"`agents/tuned/{scenario}/{space}/best.yml`" in page
