"""VecNormalize statistics as plain arrays (``.npz``), beside SB3's pickle.

SB3 saves ``VecNormalize`` with ``pickle``, and unpickling a file runs whatever code
it names. Every statistics file this package writes therefore comes in two forms with
the same stem: ``vecnormalize.pkl`` (SB3's, for rl-zoo3 and SB3 tools) and
``vecnormalize.npz`` (numbers only: ``obs_rms`` mean/var/count, ``ret_rms``, the
clipping, ``gamma``, ``epsilon``, the flags and the normalised keys of a dict
observation). Loading prefers the ``.npz`` (``np.load(allow_pickle=False)``) and
falls back to the pickle with a warning.

Export the ``.npz`` of existing pickles (e.g. the shipped models)::

    python -m agents.normalization --export-npz agents/zoo/*/
"""

from __future__ import annotations

import argparse
import io
import pickle
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from .atomic import atomic_write_bytes

__all__ = ["NormalizationStats", "load_stats", "npz_path", "pickle_path", "save_vecnormalize"]

_SCALARS = ("clip_obs", "clip_reward", "gamma", "epsilon")
_FLAGS = ("norm_obs", "norm_reward")


def npz_path(stats_path) -> Path:
    return Path(stats_path).with_suffix(".npz")


def pickle_path(stats_path) -> Path:
    return Path(stats_path).with_suffix(".pkl")


def _rms(mean, var, count) -> RunningMeanStd:
    rms = RunningMeanStd(shape=np.shape(mean))
    rms.mean = np.array(mean, dtype=np.float64)
    rms.var = np.array(var, dtype=np.float64)
    rms.count = float(count)
    return rms


@dataclass
class NormalizationStats:
    """Everything ``VecNormalize`` needs to normalise as it did when saved.

    ``obs_rms`` is one ``RunningMeanStd``, or a dict of them (one per key in
    ``obs_keys``) for a dict observation space.
    """

    obs_rms: RunningMeanStd | dict[str, RunningMeanStd] | None
    ret_rms: RunningMeanStd
    clip_obs: float = 10.0
    clip_reward: float = 10.0
    gamma: float = 0.99
    epsilon: float = 1e-8
    norm_obs: bool = True
    norm_reward: bool = True
    obs_keys: list[str] | None = None

    @classmethod
    def from_vecnormalize(cls, norm: VecNormalize) -> NormalizationStats:
        obs_rms = getattr(norm, "obs_rms", None)
        keys = list(obs_rms) if isinstance(obs_rms, dict) else None
        return cls(
            obs_rms=obs_rms,
            ret_rms=norm.ret_rms,
            **{k: float(getattr(norm, k)) for k in _SCALARS},
            **{k: bool(getattr(norm, k)) for k in _FLAGS},
            obs_keys=keys,
        )

    # Files ------------------------------------------------------------------
    def to_npz_bytes(self) -> bytes:
        arrays: dict[str, np.ndarray] = {}
        for name, rms in self._obs_items():
            arrays[f"obs_rms{name}_mean"] = rms.mean
            arrays[f"obs_rms{name}_var"] = rms.var
            arrays[f"obs_rms{name}_count"] = np.float64(rms.count)
        arrays["ret_rms_mean"] = np.asarray(self.ret_rms.mean)
        arrays["ret_rms_var"] = np.asarray(self.ret_rms.var)
        arrays["ret_rms_count"] = np.float64(self.ret_rms.count)
        for key in _SCALARS:
            arrays[key] = np.float64(getattr(self, key))
        for key in _FLAGS:
            arrays[key] = np.bool_(getattr(self, key))
        arrays["obs_keys"] = np.array(self.obs_keys or [], dtype=np.str_)
        arrays["has_obs_rms"] = np.bool_(self.obs_rms is not None)
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        return buffer.getvalue()

    @classmethod
    def from_npz(cls, path) -> NormalizationStats:
        with np.load(path, allow_pickle=False) as data:
            keys = [str(k) for k in data["obs_keys"]]

            def rms(prefix):
                return _rms(data[f"{prefix}_mean"], data[f"{prefix}_var"], data[f"{prefix}_count"])

            obs_rms = None
            if bool(data["has_obs_rms"]):
                obs_rms = {k: rms(f"obs_rms.{k}") for k in keys} if keys else rms("obs_rms")
            return cls(
                obs_rms=obs_rms,
                ret_rms=rms("ret_rms"),
                **{k: float(data[k]) for k in _SCALARS},
                **{k: bool(data[k]) for k in _FLAGS},
                obs_keys=keys or None,
            )

    def _obs_items(self):
        if self.obs_rms is None:
            return []
        if isinstance(self.obs_rms, dict):
            return [(f".{key}", rms) for key, rms in self.obs_rms.items()]
        return [("", self.obs_rms)]

    # Use --------------------------------------------------------------------
    def normalize_obs(self, obs):
        """``VecNormalize.normalize_obs``: ``clip((obs - mean) / sqrt(var + eps))``."""
        if not self.norm_obs or self.obs_rms is None:
            return obs
        if isinstance(self.obs_rms, dict):
            out = dict(obs)
            for key, rms in self.obs_rms.items():
                out[key] = self._scale(obs[key], rms)
            return out
        return self._scale(obs, self.obs_rms)

    def _scale(self, obs, rms: RunningMeanStd) -> np.ndarray:
        scaled = (np.asarray(obs) - rms.mean) / np.sqrt(rms.var + self.epsilon)
        return np.clip(scaled, -self.clip_obs, self.clip_obs).astype(np.float32)

    def to_vecnormalize(self, venv: VecEnv, training: bool) -> VecNormalize:
        """``venv`` wrapped in a ``VecNormalize`` holding these statistics."""
        norm = VecNormalize(
            venv,
            training=training,
            norm_obs=self.norm_obs,
            norm_reward=self.norm_reward,
            **{k: getattr(self, k) for k in _SCALARS},
            norm_obs_keys=self.obs_keys,
        )
        if self.obs_rms is not None:
            norm.obs_rms = self.obs_rms
        norm.ret_rms = self.ret_rms
        return norm


def save_vecnormalize(norm: VecNormalize, path) -> Path:
    """Write ``path`` (``.pkl``, SB3's format) and the ``.npz`` beside it, atomically.

    The ``.npz`` is written first, so a complete pickle always has its arrays.
    """
    path = pickle_path(path)
    atomic_write_bytes(npz_path(path), NormalizationStats.from_vecnormalize(norm).to_npz_bytes())
    atomic_write_bytes(path, pickle.dumps(norm))
    return path


def load_stats(path) -> NormalizationStats:
    """Statistics from ``path`` (``.npz`` or ``.pkl``): the ``.npz`` without unpickling
    when it exists, else the pickle (with a warning: a pickle can run code)."""
    path = Path(path)
    arrays = npz_path(path)
    if arrays.is_file():
        try:
            return NormalizationStats.from_npz(arrays)
        except (OSError, ValueError, KeyError) as exc:
            raise ValueError(
                f"VecNormalize statistics {str(arrays)!r} are unreadable: {exc}"
            ) from exc
    pkl = pickle_path(path)
    if not pkl.is_file():
        raise ValueError(f"no VecNormalize statistics at {str(arrays)!r} or {str(pkl)!r}")
    warnings.warn(
        f"{pkl}: loading VecNormalize statistics from a pickle (no {arrays.name} beside it); "
        "a pickle can run code, load only files you made. "
        f"Write the arrays with: python -m agents.normalization --export-npz {pkl}",
        stacklevel=2,
    )
    try:
        with open(pkl, "rb") as fh:
            norm = pickle.load(fh)
    except (OSError, EOFError, pickle.UnpicklingError) as exc:
        raise ValueError(f"VecNormalize statistics {str(pkl)!r} are unreadable: {exc}") from exc
    return NormalizationStats.from_vecnormalize(norm)


def _pickles_in(target: Path) -> list[Path]:
    if target.is_dir():
        return sorted(target.glob("*vecnormalize*.pkl"))
    return [target]


def export_npz(targets) -> list[Path]:
    """Write the ``.npz`` beside each VecNormalize pickle in ``targets`` (files or folders)."""
    written = []
    for target in map(Path, targets):
        pickles = _pickles_in(target)
        if not pickles or not all(p.is_file() for p in pickles):
            raise ValueError(f"no VecNormalize pickle at {str(target)!r}")
        for pkl in pickles:
            with open(pkl, "rb") as fh:
                norm = pickle.load(fh)
            if not isinstance(norm, VecNormalize):
                raise ValueError(f"{pkl} holds a {type(norm).__name__}, not a VecNormalize")
            stats = NormalizationStats.from_vecnormalize(norm)
            written.append(atomic_write_bytes(npz_path(pkl), stats.to_npz_bytes()))
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m agents.normalization",
        description="Write VecNormalize statistics as plain arrays (.npz) beside their pickle.",
        epilog="Unpickling runs code: export only pickles you made or trust.",
    )
    parser.add_argument(
        "--export-npz",
        nargs="+",
        required=True,
        metavar="PATH",
        help="VecNormalize .pkl files, or folders whose *vecnormalize*.pkl files to export",
    )
    args = parser.parse_args(argv)
    try:
        written = export_npz(args.export_npz)
    except ValueError as exc:
        parser.error(str(exc))
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
