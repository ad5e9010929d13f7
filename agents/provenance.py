"""What a benchmark result depends on, recorded with it as hashes.

* The metrics fingerprint: every metric of :mod:`crane_gym.metrics` computed on fixed
  synthetic ("golden") signals and hashed. It changes exactly when a metric's
  definition does, whatever ``METRICS_VERSION`` says; ``tests/test_metrics.py`` stores
  the values per version, so a changed definition without a version bump fails CI.
* The hashes of the physics and disturbance sources, read from the imported modules'
  files at run time.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import math
from pathlib import Path

import numpy as np

from crane_gym import metrics
from crane_gym.metrics import METRICS_VERSION, Trajectory

__all__ = [
    "SOURCE_MODULES",
    "golden_metric_values",
    "golden_trajectories",
    "metrics_fingerprint",
    "run_provenance",
    "source_hashes",
]

#: Modules whose source defines the simulated plant and its perturbations.
SOURCE_MODULES = ("crane_gym.physics", "crane_gym.straight_line", "crane_gym.disturbances")
#: Significant digits kept before hashing, so last-bit differences of the float
#: arithmetic (SIMD paths, summation order) do not change the fingerprint.
DIGITS = 10


#: ``|x - x_d|`` of the "on_the_edges" case: on its 2 % band (a 1 m move), in binary too.
SETTLING_EDGE = 0.02


def _grid(duration: float, dt: float = 0.01) -> np.ndarray:
    return np.round(np.arange(round(duration / dt) + 1) * dt, 9)


def _state(t, position, hook, payload) -> np.ndarray:
    state = np.zeros((t.size, 6))
    state[:, 0], state[:, 2], state[:, 4] = position, hook, payload
    state[:, 1] = np.gradient(position, t)
    state[:, 3], state[:, 5] = np.gradient(hook, t), np.gradient(payload, t)
    return np.round(state, 9)  # rounded so the signals do not depend on libm's last bit


def golden_trajectories() -> dict[str, Trajectory]:
    """Synthetic episodes that reach every branch of :func:`crane_gym.metrics.episode_metrics`:
    one settles and succeeds, one never settles, one stops early from next to its target,
    one ends exactly on the settling band and on the success threshold of the sway."""
    t = _grid(6.0)
    decay = np.exp(-1.5 * t)
    settles = Trajectory(
        t=t,
        state=_state(
            t,
            1.0 - decay * (np.cos(2.0 * t) + 0.75 * np.sin(2.0 * t)),
            0.05 * np.exp(-0.8 * t) * np.sin(3.1 * t),
            0.04 * np.exp(-0.7 * t) * np.sin(4.3 * t + 0.3),
        ),
        force=np.round(20.0 * np.exp(-t) * np.cos(2.0 * t) + 0.5 * np.sign(np.sin(40.0 * t)), 9),
        target=1.0,
        xi=np.round(0.1 * np.exp(-2.0 * t) * np.sin(7.0 * t), 9),
    )
    drifts = Trajectory(
        t=t,
        state=_state(
            t,
            0.8 * t / 6.0 + 0.05 * np.sin(5.0 * t),
            0.03 * np.cos(2.9 * t),
            0.05 * np.sin(4.1 * t),
        ),
        force=np.round(8.0 * np.cos(0.5 * t), 9),
        target=1.0,
    )
    ts = _grid(1.5)
    stops = Trajectory(
        t=ts,
        state=_state(
            ts,
            0.99 + 0.01 * (1.0 - np.exp(-5.0 * ts)),
            0.002 * np.sin(3.0 * ts),
            0.001 * np.sin(4.0 * ts),
        ),
        force=np.round(2.0 * np.exp(-5.0 * ts), 9),
        target=1.0,
        terminated=True,
        xi=np.round(0.01 * np.cos(6.0 * ts), 9),
    )
    tb = _grid(4.0)
    on_the_edges = Trajectory(  # ends exactly on the settling band and the success sway
        t=tb,
        state=_state(
            tb,
            np.where(tb < 2.0, 1.0 - 0.49 * tb, SETTLING_EDGE),
            0.01 * np.sin(2.0 * tb),
            np.where(tb < 2.0, 0.03 * np.sin(3.0 * tb), metrics.SUCCESS_RESIDUAL_SWAY),
        ),
        force=np.round(-5.0 * np.cos(tb), 9),
        target=0.0,
    )
    return {"settles": settles, "drifts": drifts, "stops": stops, "on_the_edges": on_the_edges}


def _text(value: float) -> str:
    return repr(value) if math.isinf(value) else f"{value:.{DIGITS}g}"


def golden_metric_values() -> dict[str, str]:
    """``{"case/metric": value}`` for every metric on the golden signals, as text."""
    trajs = golden_trajectories()
    out: dict[str, str] = {}
    rows = {}
    for name, traj in trajs.items():
        rows[name] = metrics.episode_metrics(traj)
        out.update({f"{name}/{k}": _text(v) for k, v in rows[name].items()})
        # the helpers with other arguments than episode_metrics passes
        e = traj.position_error
        out[f"{name}/settling_time_band_0.1"] = _text(metrics.settling_time(traj.t, e, 0.1))
        out[f"{name}/residual_mean_window_0.5"] = _text(
            metrics.residual_mean(traj.t, traj.state[:, 0], window=0.5)
        )
        out[f"{name}/residual_peak_window_0.5"] = _text(
            metrics.residual_peak(traj.t, traj.state[:, 2], window=0.5)
        )
    common = sorted(set.intersection(*(set(r) for r in rows.values())))
    mean = metrics.aggregate([{k: r[k] for k in common} for r in rows.values()])
    out.update({f"aggregate/{k}": _text(v) for k, v in mean.items()})
    out.update({f"constants/{k}": _text(v) for k, v in _constants().items()})
    return dict(sorted(out.items()))


def _constants() -> dict[str, float]:
    """The module's numeric settings (thresholds a golden signal may not sit next to)."""
    return {
        k: float(v)
        for k, v in vars(metrics).items()
        if k.isupper() and isinstance(v, (int, float)) and not isinstance(v, bool)
    }


def metrics_fingerprint() -> str:
    """SHA-256 of :func:`golden_metric_values` (canonical JSON)."""
    text = json.dumps(golden_metric_values(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def source_hashes() -> dict[str, str]:
    """SHA-256 of each of :data:`SOURCE_MODULES`' source file, as imported now."""
    return {
        name: hashlib.sha256(Path(importlib.import_module(name).__file__).read_bytes()).hexdigest()
        for name in SOURCE_MODULES
    }


def combined_source_hash(hashes: dict[str, str]) -> str:
    """One SHA-256 over the per-module hashes (for a one-line mention)."""
    text = "".join(f"{name}:{digest}\n" for name, digest in sorted(hashes.items()))
    return hashlib.sha256(text.encode()).hexdigest()


def run_provenance() -> dict:
    """What to record with a result: metrics version and fingerprint, source hashes."""
    hashes = source_hashes()
    return {
        "metrics_version": METRICS_VERSION,
        "metrics_fingerprint": metrics_fingerprint(),
        "source_sha256": hashes,
        "sources_sha256": combined_source_hash(hashes),
    }
