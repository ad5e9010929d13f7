"""Stable-Baselines3 agents for crane-gym: training (``agents.train``), benchmarking
(``agents.benchmark``) and the trained models shipped under ``agents/zoo/``."""

from pathlib import Path

__all__ = ["HYPERPARAMS_DIR", "ZOO_DIR"]

#: rl-zoo3-style hyperparameter files, one per algorithm, keyed by env id.
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
#: Shipped trained models: ``zoo/<env-id>/model.zip`` with ``vecnormalize.pkl``.
ZOO_DIR = Path(__file__).resolve().parent / "zoo"
