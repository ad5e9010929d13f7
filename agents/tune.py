"""Tune the baselines' gains and the agents' RL hyperparameters with Optuna.

Examples::

    python -m agents.tune gains --scenario paper-zero                   # NSSTC theta, gamma
    python -m agents.tune gains --scenario wind --params theta gamma lambda1 lambda2 \\
        lambda3 lambda4 --cost tracking --n-trials 60
    python -m agents.tune rl --algo sac --env DPCraneResidual-v0 --n-trials 20
    python -m agents.tune report --preset docs                          # docs/TUNING.md
    python -m agents.tune report --preset lever                         # docs/TUNING_LEVER.md
    python -m agents.tune report --preset lever-limited         # docs/TUNING_LEVER_LIMITED.md

A study lives in ``--out/<study-name>/`` (default ``runs/tune/<study-name>/``): its
SQLite storage ``study.db`` (unless ``--storage`` names another), ``trials.json``,
``best.yml`` (gains) or ``best_hyperparams.yml`` (RL) and the Optuna plots. Running
the same command again continues the study up to ``--n-trials`` in total; a second
worker is the same command, with the same ``--study-name`` and ``--storage``, in
another shell or on another machine. ``optuna-dashboard sqlite:///runs/tune/<study>/study.db``
(``pip install optuna-dashboard``) shows a study live.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .cli import TRUST_EPILOG, HelpFormatter, notice
from .scenarios import TUNE_SEED_START

__all__ = ["build_parser", "main"]

PROG = "crane-tune"
DEFAULT_OUT = Path("runs") / "tune"
#: Gain trials evaluated in one batched simulation by default.
DEFAULT_BATCH = 8

_EPILOG = """\
workers: --n-trials is the study's TOTAL; every worker of a study stops when the study
holds that many finished trials (none lost, none run twice). A worker killed mid-trial
leaves its trial RUNNING until its heartbeat is --grace-period old; the next worker that
looks fails it and runs it again with the same parameters (at most --max-retry times)."""


def _study_options(p: argparse.ArgumentParser, n_trials: int, batch: int) -> None:
    g = p.add_argument_group("study")
    g.add_argument("--n-trials", type=int, default=n_trials, help="total trials of the study")
    g.add_argument("--study-name", default=None, help="study name (default: from the settings)")
    g.add_argument(
        "--storage",
        default=None,
        help="SQLAlchemy URL (sqlite:///f.db, postgresql://...) or journal:<path> "
        "(default: sqlite:///<out>/<study-name>/study.db)",
    )
    g.add_argument("--out", default=str(DEFAULT_OUT), help="parent folder of the run folder")
    g.add_argument("--seed", type=int, default=0, help="sampler seed")
    g.add_argument("--batch", type=int, default=batch, help="trials asked and evaluated together")
    g.add_argument(
        "--heartbeat-interval", type=int, default=60, help="seconds between heartbeats; 0 disables"
    )
    g.add_argument(
        "--grace-period",
        type=int,
        default=None,
        help="seconds without a heartbeat after which a running trial is failed and "
        "retried (default: twice the interval)",
    )
    g.add_argument("--max-retry", type=int, default=3, help="retries of a killed worker's trial")
    g.add_argument(
        "--progress-bar", action=argparse.BooleanOptionalAction, default=True, help="progress bar"
    )
    g.add_argument(
        "--plots", action=argparse.BooleanOptionalAction, default=True, help="write the plots"
    )


def _gain_options(p: argparse.ArgumentParser) -> None:
    from baselines import CONTROLLERS
    from crane_gym.costs import PRESETS
    from crane_gym.scenarios import SCENARIOS

    p.add_argument("--baseline", default="nsstc", choices=sorted(CONTROLLERS), help="controller")
    p.add_argument("--scenario", default="paper-zero", choices=list(SCENARIOS), help="scenario")
    p.add_argument(
        "--params",
        nargs="+",
        default=None,
        help="parameters to search (default: the baseline's default space, theta gamma for "
        "nsstc; agents.tuning.space lists each controller's)",
    )
    p.add_argument("--cost", default="paper", choices=sorted(PRESETS), help="cost preset")
    p.add_argument(
        "--cost-weight",
        nargs="+",
        action="extend",
        default=[],
        metavar="TERM=W",
        help="override cost weights, e.g. mae_xi=0 (crane_gym.costs)",
    )
    p.add_argument(
        "--controller-kwargs",
        default="{}",
        help="fixed controller parameters as a JSON object, e.g. '{\"lambda4\": 4}'",
    )
    p.add_argument("--episodes", type=int, default=64, help="training episodes (seeds) per trial")
    p.add_argument("--seed-start", type=int, default=TUNE_SEED_START, help="first training seed")
    p.add_argument("--episode-duration", type=float, default=10.0, help="episode length [s]")
    p.add_argument(
        "--control-period",
        type=float,
        default=0.01,
        help="env step [s]: the resolution at which a constraint stop is detected",
    )
    p.add_argument(
        "--enqueue-defaults",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="make trial 0 of a new study the baseline's preset (Table 3)",
    )
    # Seconds each batch sleeps before it runs: lets a test kill a worker mid-trial.
    p.add_argument("--trial-delay", type=float, default=0.0, help=argparse.SUPPRESS)


def _rl_options(p: argparse.ArgumentParser) -> None:
    from .config import ALGOS

    p.add_argument("--algo", required=True, choices=sorted(ALGOS), help="RL algorithm")
    p.add_argument("--env", default="DPCraneResidual-v0", help="registered env id")
    p.add_argument(
        "--env-kwargs", nargs="+", default=None, help="env kwargs (as agents.train's flag)"
    )
    p.add_argument(
        "--hyperparams",
        default=None,
        help="base rl-zoo3 file (default: agents/hyperparams/<algo>.yml)",
    )
    p.add_argument(
        "--hyperparam",
        nargs="+",
        action="extend",
        default=[],
        metavar="KEY=VALUE",
        help="fixed overrides applied before the sampled values (values parsed as YAML)",
    )
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: the entry's)")
    p.add_argument("--timesteps", type=int, default=20_000, help="env steps per trial")
    p.add_argument("--eval-freq", type=int, default=5_000, help="env steps between evaluations")
    p.add_argument("--eval-episodes", type=int, default=4, help="tuning seeds per evaluation")
    p.add_argument("--train-seed", type=int, default=0, help="seed of every trial's training")
    p.add_argument("--pruner", choices=("median", "none"), default="median", help="trial pruner")
    p.add_argument(
        "--n-startup-trials", type=int, default=5, help="trials before the pruner may prune"
    )
    p.add_argument("--vec-env", default="auto", help="VecEnv backend (as agents.train's flag)")
    p.add_argument("--device", default="cpu", help="torch device")
    p.add_argument("--torch-threads", type=int, default=1, help="torch intra-op threads")


def _report_options(p: argparse.ArgumentParser) -> None:
    from crane_gym.scenarios import SCENARIOS

    from .tuning.report import CAMPAIGNS

    p.add_argument("--preset", default="docs", choices=sorted(CAMPAIGNS), help="the campaign")
    p.add_argument(
        "--scenarios",
        nargs="+",
        default=None,
        choices=list(SCENARIOS),
        help="override the campaign's scenarios",
    )
    for flag, kind, what in (
        ("--n-trials", int, "trials per study"),
        ("--episodes", int, "training episodes per trial"),
        ("--episode-duration", float, "episode length [s]"),
        ("--batch", int, "trials per batched run"),
        ("--eval-episodes", int, "held-out episodes per scenario"),
        ("--jobs", int, "studies run in parallel processes"),
    ):
        p.add_argument(flag, type=kind, default=None, help=f"override the campaign's {what}")
    p.add_argument(
        "--runs", default=None, help=f"folder of the studies (default: {DEFAULT_OUT}/<preset>)"
    )
    p.add_argument("--doc", default=None, help="the page to write (default: the campaign's)")
    p.add_argument("--tuned-dir", default="agents/tuned", help="folder of the tuned presets")
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--fresh", action="store_true", help="delete an earlier campaign in --runs first"
    )
    g.add_argument("--resume", action="store_true", help="continue an earlier campaign in --runs")
    p.add_argument(
        "--progress-bar", action=argparse.BooleanOptionalAction, default=True, help="progress bars"
    )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description=__doc__.split("\n\n")[0],
        epilog=_EPILOG,
        formatter_class=HelpFormatter,
    )
    sub = p.add_subparsers(dest="command", required=True)
    gains = sub.add_parser(
        "gains",
        help="tune a baseline's parameters on a scenario",
        description="Tune a baseline's parameters: each trial is the mean episode cost over "
        "the training seeds, all trials of a batch in one batched simulation.",
        epilog=_EPILOG,
        formatter_class=HelpFormatter,
    )
    _gain_options(gains)
    _study_options(gains, n_trials=50, batch=DEFAULT_BATCH)

    rl = sub.add_parser(
        "rl",
        help="tune agents.train's RL hyperparameters",
        description="Tune RL hyperparameters (rl-zoo3's samplers) on short trainings, "
        "pruning on the intermediate evaluations.",
        epilog=f"{_EPILOG}\n\n{TRUST_EPILOG}",
        formatter_class=HelpFormatter,
    )
    _rl_options(rl)
    _study_options(rl, n_trials=20, batch=1)

    report = sub.add_parser(
        "report",
        help="run the documented tuning campaign and write docs/TUNING.md",
        description="Tune NSSTC's gains per scenario on training seeds, compare them with "
        "Table 3 on held-out seeds, write the page and agents/tuned/<scenario>/<space>/best.yml.",
        formatter_class=HelpFormatter,
    )
    _report_options(report)
    return p


# Gains ------------------------------------------------------------------------
def _cost(args):
    from crane_gym.costs import PRESETS

    preset = PRESETS[args.cost]
    weights = dict(_weight(item) for item in args.cost_weight)
    return preset.replace(weights=weights) if weights else preset


def _weight(item: str) -> tuple[str, float]:
    term, _, text = item.partition("=")
    try:
        if term:
            return term, float(text)
    except ValueError:
        pass
    raise ValueError(f"--cost-weight entries must look like TERM=NUMBER, got {item!r}")


def _controller_kwargs(text: str) -> dict:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--controller-kwargs is not valid JSON: {exc}") from None
    if not isinstance(value, dict):
        raise ValueError("--controller-kwargs must be a JSON object")
    return value


def gain_study_of(args):
    from .tuning.gains import GainStudy

    return GainStudy(
        baseline=args.baseline,
        scenario=args.scenario,
        params=tuple(args.params or ()),
        cost=_cost(args),
        episodes=args.episodes,
        seed_start=args.seed_start,
        episode_duration=args.episode_duration,
        control_period=args.control_period,
        controller_kwargs=_controller_kwargs(args.controller_kwargs),
    )


def study_options(args):
    from .tuning.study import StudyOptions

    return StudyOptions(
        n_trials=args.n_trials,
        batch=args.batch,
        seed=args.seed,
        storage=args.storage,
        out=Path(args.out),
        heartbeat_interval=args.heartbeat_interval,
        grace_period=args.grace_period,
        max_retry=args.max_retry,
        progress=args.progress_bar,
        plots=args.plots,
    )


def run_gains(args) -> Path:
    """Run (or continue) a gain study; returns its run folder."""
    from .tuning.gains import tune_gains

    result = tune_gains(
        gain_study_of(args),
        study_options(args),
        args.study_name,
        delay=args.trial_delay,
        enqueue_defaults=args.enqueue_defaults,
        prog=PROG,
    )
    if result.best_kwargs is not None:
        print(f"best of {result.name}: cost {result.best_value:.4g} with {result.best_kwargs}")
    print(f"study {result.name}: {result.run_dir}")
    return result.run_dir


# Command line -----------------------------------------------------------------
def _quiet_optuna(args) -> None:
    """With a progress bar, Optuna's per-study info lines would break it (as in
    ``Study.optimize(show_progress_bar=True)``): warnings only."""
    if getattr(args, "progress_bar", False):
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else list(argv))
    _quiet_optuna(args)
    try:
        if args.command == "gains":
            run_gains(args)
        elif args.command == "rl":
            from .tuning.rl import run_rl

            run_rl(args, study_options(args), PROG)
        else:
            from .tuning.report import run_report

            args.runs = args.runs or str(DEFAULT_OUT / args.preset)
            run_report(args)
    except ValueError as exc:  # bad input, or a resumed study with other settings
        parser.error(str(exc))
    except KeyboardInterrupt:
        notice(PROG, "interrupted; the study keeps its finished trials (rerun to continue)")
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
