"""Tuned preset files: a controller name and its ``controller_kwargs``, as YAML.

A gain study writes its best parameters as ``best.yml``::

    baseline: nsstc
    controller_kwargs: {theta: 3.4, gamma: 21.7}
    scenario: paper-zero        # the rest is for the record
    cost: paper
    ...

The benchmark loads it as ``--policies nsstc@runs/tune/<study>/best.yml`` and the
controller-loop envs take its kwargs: ``gym.make("DPCraneResidual-v0",
baseline=name, controller_kwargs=kwargs)`` with ``name, kwargs = load_preset(path)``.
:func:`load_preset` is the one reader.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from agents.atomic import atomic_write_text

__all__ = ["load_preset", "plain_data", "preset_dict", "write_preset"]


def plain_data(value):
    """YAML-safe plain data (tuples as lists, numpy scalars as floats)."""
    if isinstance(value, Mapping):
        return {str(k): plain_data(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain_data(v) for v in value]
    if hasattr(value, "item") and callable(value.item):
        return value.item()
    return value


def preset_dict(baseline: str, controller_kwargs: Mapping, **record: Any) -> dict[str, Any]:
    """The preset file's content: ``baseline``, ``controller_kwargs``, then ``record``."""
    return {
        "baseline": baseline,
        "controller_kwargs": plain_data(controller_kwargs),
        **plain_data(record),
    }


def write_preset(path, baseline: str, controller_kwargs: Mapping, **record: Any) -> Path:
    """Write a preset file atomically (its folder is created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = preset_dict(baseline, controller_kwargs, **record)
    return atomic_write_text(path, yaml.safe_dump(data, sort_keys=False))


def load_preset(path) -> tuple[str, dict]:
    """``(baseline, controller_kwargs)`` of a preset file (read by
    :func:`agents.policies.read_baseline_file`, the one reader), checked by building the
    controller (so a wrong name or field is a ``ValueError`` naming the file)."""
    from baselines import CONTROLLERS, make_controller

    from ..policies import read_baseline_file

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"preset file {str(path)!r} does not exist")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"preset file {path}: not valid YAML ({exc})") from None
    if not isinstance(data, Mapping) or "baseline" not in data:
        raise ValueError(
            f"preset file {path} must be a mapping with 'baseline' and 'controller_kwargs' "
            "(an RL study writes best_hyperparams.yml, for agents.train --hyperparams)"
        )
    name = data["baseline"]
    if name not in CONTROLLERS:
        raise ValueError(
            f"preset file {path}: unknown baseline {name!r}; allowed: {sorted(CONTROLLERS)}"
        )
    kwargs, _ = read_baseline_file(path, name)
    try:
        make_controller(name, **kwargs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"preset file {path}: {exc}") from None
    return name, kwargs
