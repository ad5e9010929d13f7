"""What a study leaves in its run folder: the trials, the best parameters and plots.

* ``trials.json``: every trial (number, state, parameters, value, user attributes);
* ``best.yml`` (gain studies, :mod:`agents.tuning.presets` format) or
  ``best_hyperparams.yml`` (RL studies, an rl-zoo3 hyperparameter file for
  ``agents.train --hyperparams``);
* ``history.png``, ``importances.png``, ``parallel_coordinate.png`` from
  ``optuna.visualization.matplotlib`` (when matplotlib is installed and the study has
  enough finished trials for each plot).

Every file is written atomically, so workers finishing together never leave a
truncated one.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

from optuna.exceptions import ExperimentalWarning
from optuna.trial import TrialState

from ..atomic import atomic_savefig, atomic_write_text
from ..cli import notice
from .presets import plain_data

__all__ = ["PLOTS", "trial_rows", "write_plots", "write_trials"]

#: Plot file -> optuna.visualization.matplotlib function and the parameters it needs.
PLOTS = {
    "history.png": ("plot_optimization_history", 1),
    "importances.png": ("plot_param_importances", 2),
    "parallel_coordinate.png": ("plot_parallel_coordinate", 1),
}


def trial_rows(study) -> list[dict]:
    """The trials as plain data, in trial-number order."""
    rows = []
    for t in sorted(study.get_trials(deepcopy=False), key=lambda t: t.number):
        rows.append(
            {
                "number": t.number,
                "state": t.state.name,
                "value": t.value if t.state == TrialState.COMPLETE else None,
                "params": dict(t.params),
                "user_attrs": plain_data(dict(t.user_attrs)),
                "retried_from": t.system_attrs.get("failed_trial"),
            }
        )
    return rows


def write_trials(study, out: Path) -> Path:
    data = {
        "study": study.study_name,
        "direction": study.direction.name,
        "trials": trial_rows(study),
    }
    return atomic_write_text(out / "trials.json", json.dumps(data, indent=1, default=str) + "\n")


def write_plots(study, out: Path, prog: str = "crane-tune") -> list[Path]:
    """The Optuna plots that the study's finished trials support; returns the files."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from optuna.visualization import matplotlib as ovm
    except ImportError:
        notice(prog, "matplotlib is not installed (pip install crane-gym[plot]): no plots")
        return []
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    n_params = len({name for t in complete for name in t.params})
    written = []
    for name, (function, min_params) in PLOTS.items():
        if len(complete) < 2 or n_params < min_params:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExperimentalWarning)
            warnings.simplefilter("ignore", UserWarning)  # matplotlib on flat axes
            ax = getattr(ovm, function)(study)
        fig = (ax.flat[0] if hasattr(ax, "flat") else ax).figure
        fig.set_size_inches(8, 5)
        fig.tight_layout()
        written.append(atomic_savefig(fig, out / name, dpi=100))
        plt.close(fig)
    return written
