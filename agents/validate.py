"""Returns of trained models on fresh episodes of their training distribution:
``python -m agents.validate MODEL [MODEL ...]``.

A training run keeps the model with the best mean return on its training-time
evaluation episodes (``EVAL_SEED_START`` onward). Those episodes choose the model, so
its return on them is biased upward, and two runs whose best returns differ by less
than one run's returns move between evaluations cannot be told apart by them. This
command runs each model on episodes no run has seen (``VALIDATION_SEED_START`` onward,
disjoint from the training-time evaluation, tuning and benchmark seeds) the way the
training-time evaluation runs them: the env, its kwargs and wrappers and the
normalisation of the model's ``config.yml``, on the native vector env. It prints each
model's mean return with its seeded bootstrap 95% interval, and the paired difference
of each further model to the first on the same episodes, in the return and, as shares
of the first model's means, in the position error, the payload sway and the peak force
(the env-step-grid metrics of the training-time evaluation), so a gain in return shows
where it comes from. ``prior@MODEL`` runs the zero action in the model's env, the
open-loop schedule it acts around (``prior=``) alone, so a residual's model can be
held against its own prior. The benchmark's held-out seeds stay for the benchmark.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .callbacks import evaluate_on_seeds
from .config import config_from_entry
from .envs import find_vecnormalize, make_eval_env
from .policies import (
    PRIOR_PREFIX,
    ZeroPolicy,
    check_model_files,
    load_model,
    model_file,
    prior_model,
    read_model_config,
)
from .scenarios import BENCHMARK_SEED_START, VALIDATION_SEED_START
from .stats import mean_ci, paired_difference, paired_relative_difference

COMMAND = "python -m agents.validate"
DEFAULT_EPISODES = 256
#: The metrics whose paired change is printed beside the return's.
TERMS = ("mae_position", "mae_payload", "peak_force")


def _env_of(model_path: Path, config: dict, episodes: int):
    """The training-time evaluation env of the model's run (its ``config.yml``), its
    normalisation frozen at the model's statistics."""
    if not config.get("env_id") or not config.get("hyperparams"):
        raise ValueError(f"{str(model_path)!r} has no run config.yml (env_id, hyperparams)")
    source = f"the config.yml of {model_path}"
    cfg = config_from_entry(config.get("algo", ""), config["env_id"], source, config["hyperparams"])
    return make_eval_env(cfg, episodes, stats_path=find_vecnormalize(model_path))


def validate(model_path, episodes: int = DEFAULT_EPISODES, seed_start=None):
    """``(returns, metric_rows)`` of the model at ``model_path`` (or, for
    ``prior@MODEL``, of its prior alone) on seeds ``seed_start`` (default
    :data:`VALIDATION_SEED_START`) onward, one per episode, as
    :func:`agents.callbacks.evaluate_on_seeds` gives them."""
    text = str(model_path)
    prior_only = text.startswith(PRIOR_PREFIX)
    if prior_only:
        path, config = prior_model(text)
    else:
        path = model_file(Path(text))
        config = read_model_config(path)
    check_model_files(path, config)
    start = VALIDATION_SEED_START if seed_start is None else int(seed_start)
    if start + episodes > BENCHMARK_SEED_START:
        raise ValueError(
            f"seeds {start}..{start + episodes - 1} reach the benchmark's (from "
            f"{BENCHMARK_SEED_START}): validation must not choose on the held-out seeds"
        )
    venv = _env_of(path, config, episodes)
    try:
        model = (
            ZeroPolicy(venv.action_space.shape[0]) if prior_only else load_model(path, config).model
        )
        returns, _, rows = evaluate_on_seeds(model, venv, range(start, start + episodes))
    finally:
        venv.close()
    return np.asarray(returns, dtype=float), rows


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    p.add_argument(
        "models", nargs="+", help="model.zip files or folders holding one, or prior@MODEL"
    )
    p.add_argument("--episodes", type=int, default=DEFAULT_EPISODES)
    p.add_argument("--seed-start", type=int, default=VALIDATION_SEED_START)
    return p


def _interval_text(ci) -> str:
    return f"{ci.mean:+.3f} [{ci.low:+.3f}, {ci.high:+.3f}]"


def _share_text(ci) -> str:
    return "-" if ci is None else f"{ci.mean:+.1%} [{ci.low:+.1%}, {ci.high:+.1%}]"


def _terms(rows) -> dict[str, np.ndarray]:
    return {t: np.array([r[t] for r in rows], dtype=float) for t in TERMS}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.episodes < 2:
        print(f"{COMMAND}: --episodes must be at least 2", file=sys.stderr)
        return 2
    print(f"mean return on {args.episodes} episodes from seed {args.seed_start} [95% CI]:")
    runs = []
    for model in args.models:  # one line as each model finishes
        try:
            returns, rows = validate(model, args.episodes, args.seed_start)
        except ValueError as exc:
            print(f"{COMMAND}: {exc}", file=sys.stderr)
            return 2
        runs.append((returns, _terms(rows)))
        print(f"  {model}: {_interval_text(mean_ci(returns))}", flush=True)
    (first, first_terms), *others = runs
    for model, (returns, terms) in zip(args.models[1:], others):
        changes = ", ".join(
            f"{t} {_share_text(paired_relative_difference(terms[t], first_terms[t]))}"
            for t in TERMS
        )
        print(f"  {model} - {args.models[0]}: return "
              f"{_interval_text(paired_difference(returns, first))}; {changes}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
