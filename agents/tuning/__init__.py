"""Tuning: offline gain studies of the baselines and RL hyperparameter studies on
Optuna (the command is ``python -m agents.tune``, see :mod:`agents.tune`).

Importing this package is light (no Optuna): :func:`load_preset` reads a tuned
preset file for the benchmark and the envs.
"""

from .presets import load_preset, preset_dict

__all__ = ["load_preset", "preset_dict"]
