"""Stable-Baselines3 agents for crane-gym, and how they are judged.

* ``agents.train`` (``crane-train``): training with rl-zoo3-style hyperparameter YAML
  (``agents/hyperparams``), checkpoints, ``--resume``, TensorBoard logs;
  ``agents.callbacks`` evaluates on held-out seeds with the paper's metrics.
* ``agents.benchmark`` (``crane-benchmark``): any policy on any scenario with common
  random numbers; ``agents.results`` holds what it measures, ``agents.stats`` the
  statistics, ``agents.report`` the Markdown and figures.
* ``agents.envs``, ``agents.policies``, ``agents.normalization``: building envs,
  loading policies and their observation statistics.
* ``agents/zoo/``: the shipped trained models.
"""

from pathlib import Path

__all__ = ["HYPERPARAMS_DIR", "ZOO_DIR"]

#: rl-zoo3-style hyperparameter files, one per algorithm, keyed by env id.
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
#: Shipped trained models: ``zoo/<env-id>/model.zip`` with ``vecnormalize.pkl``.
ZOO_DIR = Path(__file__).resolve().parent / "zoo"
