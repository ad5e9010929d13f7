"""The frozen metrics module: every number the project reports comes from here.

Signals are sampled on a uniform grid ``t`` (any rate; the rate is part of the
result, so compare policies at the same rate). Definitions:

* ``MAE(s) = sum |s| / N`` and ``MSE(s) = sum s^2 / N`` (paper eqs. 48-49).
* Settling time (2 %): the first sample time after which ``|x - x_d|`` stays within
  ``0.02 * max(|x_d - x(0)|, 0.05 m)``; ``inf`` if the run never settles.
* Peak sway: ``max |theta|``; residual sway: ``max |theta|`` over the final
  ``residual_window`` seconds (2 s by default).
* Late position error: ``mean |x - x_d|`` over the same final window (how well a
  controller holds the load once it has arrived; added in version 2).
* Peak force: ``max |F_c|``; chattering: the total variation ``sum |F_{k+1} - F_k|``.
* Success: not terminated, settled, and residual payload sway below 0.02 rad.

Changing a definition changes every published number: bump ``METRICS_VERSION``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "METRICS_VERSION",
    "TRACKING_METRICS",
    "Trajectory",
    "episode_metrics",
    "mae",
    "mse",
    "residual_mean",
    "residual_peak",
    "settling_time",
    "total_variation",
]

METRICS_VERSION = "2"
#: The tracking criteria of eqs. (48)-(49): MAE and MSE of position error and both sways.
TRACKING_METRICS = (
    "mae_position",
    "mse_position",
    "mae_hook",
    "mse_hook",
    "mae_payload",
    "mse_payload",
)
SETTLING_FRACTION = 0.02
MIN_SETTLING_DISTANCE = 0.05  # [m]
SUCCESS_RESIDUAL_SWAY = 0.02  # [rad]
RESIDUAL_WINDOW = 2.0  # [s]


def _signal(s) -> np.ndarray:
    a = np.asarray(s, dtype=np.float64).reshape(-1)
    if a.size == 0:
        raise ValueError("metrics need a non-empty signal")
    return a


def mae(s) -> float:
    """Mean absolute value, paper eq. (48)."""
    return float(np.mean(np.abs(_signal(s))))


def mse(s) -> float:
    """Mean squared value, paper eq. (49)."""
    a = _signal(s)
    return float(np.mean(a * a))


def settling_time(t, error, band: float) -> float:
    """First time after which ``|error| <= band`` holds to the end; ``inf`` if never."""
    t, e = _signal(t), _signal(error)
    if t.shape != e.shape:
        raise ValueError(f"t and error differ in length: {t.shape} vs {e.shape}")
    outside = np.flatnonzero(np.abs(e) > band)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return float(t[last + 1]) if last + 1 < t.size else math.inf


def total_variation(s) -> float:
    """``sum |s_{k+1} - s_k|``: the chattering measure of a control signal."""
    return float(np.sum(np.abs(np.diff(_signal(s)))))


def residual_peak(t, s, window: float = RESIDUAL_WINDOW) -> float:
    """``max |s|`` over the last ``window`` seconds of the record."""
    t, a = _signal(t), _signal(s)
    return float(np.max(np.abs(a[t >= t[-1] - window])))


def residual_mean(t, s, window: float = RESIDUAL_WINDOW) -> float:
    """``mean |s|`` over the last ``window`` seconds of the record."""
    t, a = _signal(t), _signal(s)
    return float(np.mean(np.abs(a[t >= t[-1] - window])))


@dataclass
class Trajectory:
    """One episode's record on a uniform grid. ``xi`` is optional (controllers only)."""

    t: np.ndarray
    state: np.ndarray  # (T, 6)
    force: np.ndarray  # (T,) applied cart force [N]
    target: float
    terminated: bool = False
    xi: np.ndarray | None = None
    extras: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = _signal(self.t)
        self.state = np.asarray(self.state, dtype=np.float64).reshape(-1, 6)
        self.force = _signal(self.force)
        if not (self.t.size == self.state.shape[0] == self.force.size):
            raise ValueError(
                f"Trajectory arrays differ in length: t {self.t.size}, "
                f"state {self.state.shape[0]}, force {self.force.size}"
            )

    @property
    def position_error(self) -> np.ndarray:
        return self.state[:, 0] - self.target


def episode_metrics(traj: Trajectory) -> dict[str, float]:
    """All scalar metrics of one episode (see the module docstring)."""
    e = traj.position_error
    th, tp = traj.state[:, 2], traj.state[:, 4]
    band = SETTLING_FRACTION * max(abs(traj.target - traj.state[0, 0]), MIN_SETTLING_DISTANCE)
    t_settle = settling_time(traj.t, e, band)
    out: dict[str, float] = {}
    for name, sig in (("position", e), ("hook", th), ("payload", tp), ("force", traj.force)):
        out[f"mae_{name}"] = mae(sig)
        out[f"mse_{name}"] = mse(sig)
    if traj.xi is not None:
        out["mae_xi"] = mae(traj.xi)
        out["mse_xi"] = mse(traj.xi)
    out.update(
        settling_time=t_settle,
        peak_hook=float(np.max(np.abs(th))),
        peak_payload=float(np.max(np.abs(tp))),
        residual_hook=residual_peak(traj.t, th),
        residual_payload=residual_peak(traj.t, tp),
        peak_force=float(np.max(np.abs(traj.force))),
        force_total_variation=total_variation(traj.force),
        final_position_error=float(abs(e[-1])),
        late_position_error=residual_mean(traj.t, e),
    )
    out["success"] = float(
        (not traj.terminated)
        and math.isfinite(t_settle)
        and out["residual_payload"] < SUCCESS_RESIDUAL_SWAY
    )
    return out


def aggregate(rows: list[Mapping[str, float]]) -> dict[str, float]:
    """Mean of each metric over episodes (``inf`` settling times stay ``inf``)."""
    keys = rows[0].keys()
    return {k: float(np.mean([r[k] for r in rows])) for k in keys}
