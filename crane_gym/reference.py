"""Reference generators: the desired state ``X^d(t)`` the crane tracks.

A reference gives ``state(t)`` (``[x_d, x_d', 0, 0, 0, 0]``) and
``acceleration(t)`` (``x_d''``, for controllers' feed-forward), for a float ``t``
(shape ``(6,)``) or an ``(N,)`` array of times (shape ``(N, 6)``). Sways are always
referenced to zero.

* :class:`StepReference` - the paper's set point (Sect. 4).
* :class:`QuinticReference` - a smooth S-curve from ``start`` to ``target``: the
  5th-order polynomial with zero velocity and acceleration at both ends.
* :class:`WaypointReference` - a chain of S-curves through waypoints, with dwells.
* :class:`ReferenceBatch` - what the envs use: ``N`` references of one kind, each
  from its own start to its own target (step, S-curve or S-curves via waypoints),
  written with the same arithmetic as the single references above.
"""

from __future__ import annotations

import numpy as np

from .params import finite_real as _finite
from .params import validate_positive

__all__ = [
    "REFERENCE_KINDS",
    "QuinticReference",
    "ReferenceBatch",
    "StepReference",
    "WaypointReference",
]


def _pack(t, position, velocity) -> np.ndarray:
    if np.ndim(t) == 0:
        out = np.zeros(6)
        out[0], out[1] = float(position), float(velocity)
        return out
    out = np.zeros((np.size(t), 6))
    out[:, 0], out[:, 1] = position, velocity
    return out


class StepReference:
    """The paper's set point: ``X^d = [target, 0, 0, 0, 0, 0]`` for all ``t``."""

    def __init__(self, target: float = 1.0):
        self.target = _finite("StepReference", "target", target)

    def state(self, t) -> np.ndarray:
        return _pack(t, self.target + 0.0 * np.asarray(t, dtype=float), 0.0)

    def acceleration(self, t):
        return 0.0 * np.asarray(t, dtype=float) if np.ndim(t) else 0.0

    def final_position(self) -> float:
        return self.target

    def __repr__(self) -> str:
        return f"StepReference(target={self.target})"


def _quintic(tau):
    """Position, velocity and acceleration shapes of ``10 s^3 - 15 s^4 + 6 s^5`` on [0, 1]."""
    # Products, not powers: NumPy's vectorised pow may differ from the scalar one in
    # the last bit, and a float time must give the same reference as an array of them.
    s = np.clip(tau, 0.0, 1.0)
    inside = (tau > 0.0) & (tau < 1.0)
    s2, r = s * s, 1.0 - s
    pos = s2 * s * (10.0 - 15.0 * s + 6.0 * s * s)
    vel = np.where(inside, 30.0 * s2 * (r * r), 0.0)
    acc = np.where(inside, 60.0 * s * r * (1.0 - 2.0 * s), 0.0)
    return pos, vel, acc


class QuinticReference:
    """A rest-to-rest S-curve from ``start`` to ``target`` over ``duration`` seconds,
    beginning at ``t0``: ``x_d = start + (target - start) * (10 s^3 - 15 s^4 + 6 s^5)``
    with ``s = (t - t0) / duration``. Velocity and acceleration are zero at both ends;
    the peak speed is ``1.875 |target - start| / duration``."""

    def __init__(self, start: float, target: float, duration: float = 4.0, t0: float = 0.0):
        self.start = _finite("QuinticReference", "start", start)
        self.target = _finite("QuinticReference", "target", target)
        self.duration = _finite("QuinticReference", "duration", duration)
        self.t0 = _finite("QuinticReference", "t0", t0)
        if self.duration <= 0.0:
            raise ValueError(f"QuinticReference.duration must be > 0, got {duration!r}")

    def _shape(self, t):
        tau = (np.asarray(t, dtype=float) - self.t0) / self.duration
        return _quintic(tau)

    def state(self, t) -> np.ndarray:
        pos, vel, _ = self._shape(t)
        dist = self.target - self.start
        return _pack(t, self.start + dist * pos, dist * vel / self.duration)

    def acceleration(self, t):
        _, _, acc = self._shape(t)
        a = (self.target - self.start) * acc / self.duration**2
        return float(a) if np.ndim(t) == 0 else a

    def final_position(self) -> float:
        return self.target

    def __repr__(self) -> str:
        return (
            f"QuinticReference(start={self.start}, target={self.target}, "
            f"duration={self.duration}, t0={self.t0})"
        )


class WaypointReference:
    """S-curves through ``waypoints`` starting from ``start``: each leg takes
    ``leg_duration`` seconds and is followed by ``dwell`` seconds at rest."""

    def __init__(self, start: float, waypoints, leg_duration: float = 3.0, dwell: float = 1.0):
        owner = "WaypointReference"
        flat = np.asarray(waypoints, dtype=object).reshape(-1)
        points = [_finite(owner, "waypoints", w) for w in flat]
        if not points:
            raise ValueError("WaypointReference.waypoints must hold at least one position")
        validate_positive(owner, "leg_duration", leg_duration)
        validate_positive(owner, "dwell", dwell, allow_zero=True)
        self.start = _finite(owner, "start", start)
        self.waypoints = tuple(points)
        self.leg_duration = float(leg_duration)
        self.dwell = float(dwell)
        period = self.leg_duration + self.dwell
        self.legs = [
            QuinticReference(a, b, leg_duration, t0=i * period)
            for i, (a, b) in enumerate(zip((self.start, *points[:-1]), points))
        ]
        self.target = points[-1]

    def _leg_index(self, t) -> np.ndarray:
        starts = np.array([leg.t0 for leg in self.legs])
        return np.clip(
            np.searchsorted(starts, np.asarray(t, dtype=float), side="right") - 1,
            0,
            len(self.legs) - 1,
        )

    def _select(self, t, fn):
        if np.ndim(t) == 0:
            return fn(self.legs[int(self._leg_index(t))], t)
        idx = self._leg_index(t)
        rows = [fn(self.legs[int(i)], ti) for i, ti in zip(idx, np.asarray(t, dtype=float))]
        return np.array(rows)

    def state(self, t) -> np.ndarray:
        return self._select(t, lambda leg, ti: leg.state(float(ti)))

    def acceleration(self, t):
        return self._select(t, lambda leg, ti: leg.acceleration(float(ti)))

    def final_position(self) -> float:
        return self.target

    def __repr__(self) -> str:
        return f"WaypointReference(start={self.start}, waypoints={list(self.waypoints)})"


#: Kinds of :class:`ReferenceBatch` (a scenario's ``reference``).
REFERENCE_KINDS = ("step", "s-curve", "waypoints")


class ReferenceBatch:
    """``X^d(t)`` of ``num_envs`` instances: one ``kind`` for all, each instance with its
    own ``start`` and ``target`` (set by :meth:`restart` at every episode start).

    * ``"step"``: ``[target, 0, 0, 0, 0, 0]`` (the paper's set point);
    * ``"s-curve"``: :class:`QuinticReference` from ``start`` to ``target`` over
      ``move_duration`` seconds;
    * ``"waypoints"``: :class:`WaypointReference` from ``start`` through the shared
      ``waypoints`` to the instance's ``target`` (legs of ``move_duration`` seconds
      followed by ``dwell`` seconds at rest).
    """

    def __init__(
        self,
        num_envs: int,
        kind: str = "step",
        move_duration: float = 4.0,
        *,
        target: float = 1.0,
        waypoints=(),
        dwell: float = 0.0,
    ):
        if kind not in REFERENCE_KINDS:
            raise ValueError(f"reference kind must be one of {REFERENCE_KINDS}, got {kind!r}")
        validate_positive("ReferenceBatch", "move_duration", move_duration)
        validate_positive("ReferenceBatch", "dwell", dwell, allow_zero=True)
        self.kind = kind
        self.move_duration = float(move_duration)
        self.dwell = float(dwell)
        self.waypoints = tuple(_finite("ReferenceBatch", "waypoints", w) for w in waypoints)
        if kind == "waypoints" and not self.waypoints:
            raise ValueError("ReferenceBatch: kind 'waypoints' needs at least one waypoint")
        self.start = np.zeros(num_envs)
        self.target = np.full(num_envs, float(target))

    @property
    def moving(self) -> bool:
        """Whether ``X^d`` changes with time (a feed-forward is needed)."""
        return self.kind != "step"

    def restart(self, mask, start, target) -> None:
        """New episodes for the instances in ``mask``: ``(N,)`` starts and targets."""
        self.start[mask] = np.asarray(start, dtype=np.float64)[mask]
        self.target[mask] = np.asarray(target, dtype=np.float64)[mask]

    def _leg(self, t):
        """``(start, target, tau)`` of the current leg of each instance at times ``t``."""
        tau = (np.asarray(t, dtype=np.float64) - 0.0) / self.move_duration
        if self.kind == "s-curve":
            return self.start, self.target, tau
        n = self.start.shape[0]
        points = np.column_stack(
            [self.start, np.broadcast_to(self.waypoints, (n, len(self.waypoints))), self.target]
        )
        period = self.move_duration + self.dwell
        t = np.broadcast_to(np.asarray(t, dtype=np.float64), (n,))
        leg = np.clip(np.floor(t / period).astype(np.int64), 0, points.shape[1] - 2)
        rows = np.arange(n)
        tau = (t - leg * period) / self.move_duration
        return points[rows, leg], points[rows, leg + 1], tau

    def state(self, t) -> np.ndarray:
        """``(N, 6)`` desired states at times ``t`` (a float or ``(N,)``)."""
        ref = np.zeros((self.start.shape[0], 6))
        if self.kind == "step":
            ref[:, 0] = self.target
            return ref
        start, target, tau = self._leg(t)
        pos, vel, _ = _quintic(tau)
        dist = target - start
        ref[:, 0] = start + dist * pos
        ref[:, 1] = dist * vel / self.move_duration
        return ref

    def rate(self, t) -> np.ndarray | None:
        """``dX^d/dt`` rows ``[x_d', x_d'', 0, 0, 0, 0]`` (``None`` for a step)."""
        if self.kind == "step":
            return None
        start, target, tau = self._leg(t)
        _, vel, acc = _quintic(tau)
        dist = target - start
        rate = np.zeros((self.start.shape[0], 6))
        rate[:, 0] = dist * vel / self.move_duration
        rate[:, 1] = dist * acc / self.move_duration**2
        return rate
