"""Saving models atomically and telling a complete checkpoint from a broken one.

Every model zip, VecNormalize file and replay buffer goes through
:mod:`agents.atomic`, so a killed run never leaves a truncated file under its real
name. A checkpoint's parts are written buffer first, statistics next and the model zip
last: a model zip that exists has its statistics beside it.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

from .atomic import atomic_writer
from .normalization import save_vecnormalize

__all__ = [
    "checkpoint_problem",
    "checkpoint_steps",
    "newest_valid_checkpoint",
    "save_checkpoint",
    "save_model",
]

_CHECKPOINT_NAME = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip$")


def save_model(model, path) -> Path:
    """``model.save`` to ``path`` (a ``.zip``) through a temporary file."""
    path = Path(path)
    with atomic_writer(path) as fh:
        model.save(fh)
    return path


def save_checkpoint(model, path, stats_path=None, buffer_path=None) -> Path:
    """The replay buffer (if ``buffer_path``), the VecNormalize statistics (if
    ``stats_path`` and the model has them), then the model zip at ``path``."""
    if buffer_path is not None and getattr(model, "replay_buffer", None) is not None:
        with atomic_writer(buffer_path) as fh:
            model.save_replay_buffer(fh)
    norm = model.get_vec_normalize_env()
    if stats_path is not None and norm is not None:
        save_vecnormalize(norm, stats_path)
    return save_model(model, path)


def checkpoint_problem(path) -> str | None:
    """Why ``path`` is not a loadable SB3 model zip, or ``None`` if it looks complete
    (a readable zip whose members pass their CRC check and which holds ``data``)."""
    path = Path(path)
    if not path.is_file():
        return "it does not exist"
    size = path.stat().st_size
    if size == 0:
        return "it is empty (0 bytes)"
    try:
        with zipfile.ZipFile(path) as archive:
            if archive.testzip() is not None or "data" not in archive.namelist():
                return f"it is an incomplete zip ({size} bytes)"
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        return f"it is not a complete zip ({size} bytes: {exc})"
    return None


def checkpoint_steps(path) -> int | None:
    """``N`` of a CheckpointCallback file name ``<prefix>_<N>_steps.zip``."""
    match = _CHECKPOINT_NAME.match(Path(path).name)
    return int(match["steps"]) if match else None


def newest_valid_checkpoint(folder, needs_stats: bool, skip=()) -> Path | None:
    """The checkpoint in ``folder`` with the most steps that is complete (and has its
    VecNormalize statistics when ``needs_stats``), ignoring the paths in ``skip``."""
    from .envs import find_vecnormalize

    skipped = {Path(p).resolve() for p in skip}
    found = [(checkpoint_steps(p), p) for p in Path(folder).glob("*_steps.zip")]
    for _, path in sorted((s, p) for s, p in found if s is not None)[::-1]:
        if path.resolve() in skipped or checkpoint_problem(path) is not None:
            continue
        if needs_stats and find_vecnormalize(path) is None:
            continue
        return path
    return None
