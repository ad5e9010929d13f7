"""Episode bookkeeping for ``N`` cranes: everything an env does around the integrator.

The scalar env is this module at ``N = 1``; the vector env at any ``N``. Only the
integrators (a float loop and a batched one) differ between them, so the reset
draws and their order, the observation, reward, info rows, action checks,
termination reasons, the reference ``X^d(t)`` and the disturbance grid bookkeeping
live here once:

* :class:`EpisodeBook` holds the per-instance episode state and turns it into
  observations, rewards, outcomes and info rows;
* :func:`checked_actions` validates actions before anything moves;
* :class:`HeldUnmatched` and :class:`MatchedForceTable` are the fast paths of the
  disturbances that declare :class:`~crane_gym.protocols.Capability` values.

Draw order at every reset, per instance (``rng`` is its ``np_random``): the
initial state from ``rng`` (unless fixed); then ``rng.spawn`` gives four child
streams (:data:`EPISODE_STREAMS`), each read only by its component. Spawning draws
nothing from ``rng``, so a seed gives the same start, unmatched disturbance, plant
and gusts under every scenario that has them, and under every policy.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from .config import CraneConfig
from .params import CraneParams
from .protocols import Capability, has_capability, warn_generic_path
from .reference import ReferenceBatch

__all__ = [
    "BLOW_UP",
    "SubstepListeners",
    "EPISODE_STREAMS",
    "OBSERVATION_NAMES",
    "EpisodeBook",
    "HeldUnmatched",
    "MatchedForceTable",
    "build_observation",
    "checked_actions",
    "episode_streams",
    "first_episode_stream",
]

#: A state component beyond this magnitude counts as a numerical blow-up.
BLOW_UP = 1e9
#: Child generators spawned from an episode's generator at every reset, in this order.
EPISODE_STREAMS = ("plant", "wind", "sensor", "unmatched")
#: Observation layout (see ``DPCraneEnv``'s table).
OBSERVATION_NAMES = (
    "position_error",
    "velocity_error",
    "hook_angle",
    "hook_rate",
    "payload_angle",
    "payload_rate",
    "payload_position_error",
    "last_force_fraction",
)
#: Substeps a lookup table covers at most; later substeps are evaluated directly,
#: so memory does not grow with the episode duration.
TABLE_SUBSTEPS = 100_000


def episode_streams(rng: np.random.Generator) -> list[np.random.Generator]:
    """The per-episode child generators of :data:`EPISODE_STREAMS`.

    ``Generator.spawn`` derives them from ``rng``'s seed sequence without drawing
    from ``rng``; a generator without one falls back to seeding the children from
    ``rng``'s own draws.
    """
    try:
        return rng.spawn(len(EPISODE_STREAMS))
    except (TypeError, ValueError):
        seeds = rng.integers(0, 2**63, size=len(EPISODE_STREAMS))
        return [np.random.default_rng(int(s)) for s in seeds]


def first_episode_stream(seed: int, name: str) -> np.random.Generator:
    """The ``name`` stream of the first episode after ``reset(seed=seed)``."""
    rng, _ = seeding.np_random(int(seed))
    return episode_streams(rng)[EPISODE_STREAMS.index(name)]


def build_observation(state, reference_state, last_force, params: CraneParams, force_scale):
    """Observation rows (float64) for ``(N, 6)`` measured states."""
    e = state - reference_state
    payload_x = state[:, 0] + params.L1 * np.sin(state[:, 2]) + params.L2 * np.sin(state[:, 4])
    obs = np.empty((state.shape[0], len(OBSERVATION_NAMES)), dtype=np.float64)
    obs[:, 0:2] = e[:, 0:2]
    obs[:, 2:6] = state[:, 2:6]
    obs[:, 6] = payload_x - reference_state[:, 0]
    obs[:, 7] = last_force / force_scale
    return obs


def checked_actions(actions, num_envs: int, size: int, stepping=None, *, single=False):
    """``(N, size)`` float64 actions, or ``ValueError`` before anything moves.

    ``single`` (a scalar env) accepts shape ``(size,)`` (or a scalar for ``size`` 1);
    a vector env accepts ``(N, size)``, and ``(N,)`` for ``size`` 1. Only the
    instances in ``stepping`` must be finite (the others are being reset).
    """
    a = np.asarray(actions)
    if not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
        word = "action" if single else "actions"  # complex would lose its imaginary part
        raise ValueError(f"{word} must be real and numeric, got dtype {a.dtype}")
    if single:
        if a.size != size or a.ndim > 1:
            raise ValueError(f"action must have shape ({size},), got shape {a.shape}")
        a = a.astype(np.float64).reshape(1, size)
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a[0].tolist()}")
        return a
    allowed = ((num_envs, size), (num_envs,)) if size == 1 else ((num_envs, size),)
    if a.shape not in allowed:
        shapes = " or ".join(str(s) for s in allowed)
        raise ValueError(f"actions must have shape {shapes}, got shape {a.shape}")
    a = a.astype(np.float64).reshape(num_envs, size)
    finite = np.isfinite(a).all(axis=1)
    bad = ~finite if stepping is None else stepping & ~finite
    if bad.any():
        idx = np.flatnonzero(bad).tolist()
        raise ValueError(
            f"actions must be finite, got {a[bad].tolist()} for instance(s) {idx}; "
            "no instance was stepped"
        )
    return a


class SubstepListeners:
    """The substep-listener registry of an env (its integrator calls each listener)."""

    def add_substep_listener(self, listener: Callable) -> None:
        """Call ``listener`` at every substep (the env's docs give its arguments)."""
        if not callable(listener):
            raise ValueError(f"a substep listener must be callable, got {listener!r}")
        self._listeners = [*self.substep_listeners, listener]

    def remove_substep_listener(self, listener: Callable) -> None:
        listeners = list(self.substep_listeners)
        listeners.remove(listener)
        self._listeners = listeners

    @property
    def substep_listeners(self) -> list:
        return getattr(self, "_listeners", [])


class MatchedForceTable:
    """A time-only matched force at the RK4 stage times ``k dt``, ``k dt + dt/2`` and
    ``k dt + dt`` of the first substeps ``k`` of an episode, computed once by the
    same ``force`` on the same times (so the values are the same). Later substeps
    are evaluated directly."""

    @classmethod
    def of(cls, disturbance, dt: float, substeps: int):
        """The table, or ``None`` unless ``disturbance`` declares ``TIME_ONLY``."""
        if not has_capability(disturbance, Capability.TIME_ONLY):
            warn_generic_path(disturbance, Capability.TIME_ONLY, "the matched force")
            return None
        return cls(disturbance.force, dt, min(substeps, TABLE_SUBSTEPS))

    def __init__(self, force: Callable, dt: float, substeps: int):
        self.force, self.dt = force, dt
        t = np.arange(substeps + 1) * dt
        values = (force(t), force(t + 0.5 * dt), force(t + dt))
        self._values = tuple(
            np.broadcast_to(np.asarray(v, dtype=np.float64), t.shape) for v in values
        )
        self.size = t.size

    def stage_values(self, substep: np.ndarray, t: np.ndarray) -> tuple:
        """``(d(t), d(t + dt/2), d(t + dt))`` for instances at ``substep`` (times ``t``)."""
        if substep.max() < self.size:
            return tuple(v.take(substep) for v in self._values)
        dt = self.dt
        return (self.force(t), self.force(t + 0.5 * dt), self.force(t + dt))


class HeldUnmatched:
    """The unmatched accelerations each substep: sampled once per grid cell when the
    disturbance declares ``CELL_CONSTANT`` (constant within a cell), else every
    substep. The vector env asks with integer substeps, the scalar env with float
    times; both reach the disturbance's own ``sample`` at the same times."""

    def __init__(self, disturbance, dt: float, substeps: int):
        self.disturbance = disturbance
        self.cell_constant = has_capability(disturbance, Capability.CELL_CONSTANT)
        if not self.cell_constant:
            warn_generic_path(disturbance, Capability.CELL_CONSTANT, "the unmatched disturbance")
        self._dt, self._substeps = dt, min(substeps, TABLE_SUBSTEPS)
        self._cells = None  # cell of each substep k (times k dt), made on first use
        self.forget()

    def forget(self) -> None:
        """Drop the held values (new draws after a reset)."""
        self._held = None  # (cells (N,), (N, 3), (3, N))
        self._scalar = (None, ())  # (cell, floats)

    def at_substeps(self, substep: np.ndarray, t_sample, everyone: bool):
        """``(N, 3)`` values and their ``(3, N)`` copy at ``t_sample``; while no instance
        changes cell (known from its integer ``substep``) the last values are reused."""
        disturbance = self.disturbance
        cells = None
        if everyone and self.cell_constant:
            if self._cells is None:
                t = np.arange(self._substeps + 1) * self._dt
                self._cells = disturbance.cells_of(t)
            if substep.max() < self._cells.size:
                cells = self._cells.take(substep)
                held = self._held
                if held is not None and np.array_equal(held[0], cells):
                    return held[1], held[2]
        unmatched = disturbance.sample(t_sample)
        d = np.ascontiguousarray(unmatched.T)
        self._held = None if cells is None else (cells, unmatched, d)
        return unmatched, d

    def at_time(self, t: float) -> tuple:
        """The values of instance 0 at float time ``t``, as floats (the scalar env)."""
        disturbance = self.disturbance
        cell = disturbance.cell_of(t) if self.cell_constant else None
        if cell is None or cell != self._scalar[0]:
            self._scalar = (cell, tuple(disturbance.sample(t)[0].tolist()))
        return self._scalar[1]


class EpisodeBook:
    """Per-instance episode state of ``num_envs`` cranes and what is derived from it.

    The integrators write ``state``, ``measured``, ``substep`` and the ``last_*``
    input signals; everything else (observation, reward, outcome, info rows,
    reference, reset draws) is computed here.
    """

    def __init__(self, config: CraneConfig, num_envs: int, plants: Sequence[CraneParams]):
        self.config = config
        self.num_envs = n = int(num_envs)
        self.base_plants = list(plants)
        self.plants = list(plants)
        self.state = np.zeros((n, 6))
        self.measured = self.state.copy()
        self.substep = np.zeros(n, dtype=np.int64)
        self.episode_steps = np.zeros(n, dtype=np.int64)
        #: Bumped whenever ``state`` or ``measured`` change (what a cached evaluation keys on).
        self.version = 0
        sc = config.scenario
        self.reference = ReferenceBatch(
            n,
            sc.reference,
            sc.move_duration,
            target=config.target,
            waypoints=sc.waypoints,
            dwell=sc.dwell,
        )
        self.last_input = np.zeros(n)
        self.last_force = np.zeros(n)
        self.last_friction = np.zeros(n)
        self.last_matched = np.zeros(n)
        self.last_unmatched = np.zeros((n, 3))
        self.last_wind = np.zeros(n)
        self.plant_info = {
            k: np.array([float(getattr(p, k)) for p in plants]) for k in CraneParams().as_dict()
        }
        self._obs_high = config.observation_bounds()
        #: The force each instance's action unit stands for: that of its base plant
        #: (a scenario's per-episode draw does not rescale actions).
        self.force_scale = np.array([config.force_scale_of(p) for p in plants])

    # Reading ------------------------------------------------------------
    @property
    def time(self) -> np.ndarray:
        return self.substep * self.config.dt

    def reference_state(self, t=None) -> np.ndarray:
        """``(N, 6)`` ``X^d`` at times ``t`` (default: each instance's time)."""
        return self.reference.state(self.time if t is None else t)

    def reference_rate(self, t) -> np.ndarray | None:
        """``dX^d/dt`` rows (``None`` for a step), the controllers' feed-forward."""
        return self.reference.rate(t)

    # Reset ----------------------------------------------------------------
    def check_reset_options(self, options: dict[str, Any], *, vector: bool):
        """Validated ``(targets, fixed initial states or None)`` per instance."""
        allowed = (
            ("initial_state", "target", "reset_mask") if vector else ("initial_state", "target")
        )
        unknown = set(options) - set(allowed)
        if unknown:
            quoted = ", ".join(repr(a) for a in allowed)
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {quoted}")
        n, config = self.num_envs, self.config
        targets = [config.target] * n
        initial: list = [None] * n
        if "target" in options:
            value = np.asarray(options["target"], dtype=np.float64)
            if value.shape not in ((), (n,)):
                raise ValueError(
                    f"options['target'] must be a float or have shape ({n},), got {value.shape}"
                )
            targets = [config.check_target(v) for v in np.broadcast_to(value, (n,))]
        if "initial_state" in options:
            value = np.asarray(options["initial_state"])
            if value.shape not in ((6,), (n, 6)):
                shapes = "6 finite floats" if n == 1 else f"shape (6,) or ({n}, 6)"
                raise ValueError(
                    f"options['initial_state'] must be {shapes}, got {options['initial_state']!r}"
                )
            initial = [config.check_initial_state(v) for v in np.broadcast_to(value, (n, 6))]
        return targets, initial

    def start(self, mask: np.ndarray, rngs, targets, initial) -> list[list]:
        """Start episodes for the instances in ``mask``, drawing from their ``rngs`` in
        the documented order; returns the per-instance stream lists of the components
        (wind, sensor, unmatched), ``None`` for instances that did not start."""
        config = self.config
        ranges = config.scenario.parameter_ranges
        streams: list[list] = [[None] * self.num_envs for _ in range(3)]
        idx = np.flatnonzero(mask)
        for i in idx.tolist():
            rng = rngs[i]
            fixed = initial[i]
            self.state[i] = config.scenario.draw_initial_state(rng) if fixed is None else fixed
            plant_rng, *components = episode_streams(rng)
            for column, stream in zip(streams, components):
                column[i] = stream
            if ranges is not None:
                self.set_plant(i, ranges.sample(self.base_plants[i], plant_rng))
        self.reference.restart(mask, self.state[:, 0], np.asarray(targets, dtype=np.float64))
        for arr in (
            self.substep,
            self.episode_steps,
            self.last_input,
            self.last_force,
            self.last_friction,
            self.last_unmatched,
            self.last_wind,
        ):
            arr[mask] = 0
        self.last_matched[mask] = config.matched_disturbance.force(np.zeros(idx.size))
        self.measured[mask] = self.state[mask]  # the sensor starts at the true state
        self.version += 1
        return streams

    def set_plant(self, i: int, plant: CraneParams) -> None:
        """Instance ``i``'s plant for this episode (a scenario's draw)."""
        self.plants[i] = plant
        for name, column in self.plant_info.items():
            column[i] = float(getattr(plant, name))

    # Stepping -------------------------------------------------------------
    def outcome(self, stepping: np.ndarray, diverged: np.ndarray, max_episode_steps=None):
        """``(reasons, terminated, truncated)`` after a step of the ``stepping`` instances."""
        reasons = self.config.constraints.reasons(self.state, diverged)
        terminated = stepping & (reasons != "")
        self.episode_steps += stepping
        truncated = stepping & ~terminated & (self.substep >= self.config.max_substeps)
        if max_episode_steps is not None:
            truncated |= stepping & ~terminated & (self.episode_steps >= max_episode_steps)
        return reasons, terminated, truncated

    def observations(self) -> np.ndarray:
        """``(N, 8)`` float32 observations of the measured state, clipped to the box."""
        obs = build_observation(
            self.measured,
            self.reference_state(),
            self.last_force,
            self.config.nominal_params,
            self.force_scale,
        )
        high = self._obs_high
        return np.minimum(np.maximum(obs.astype(np.float32), -high), high)  # np.clip, faster

    def rewards(self) -> np.ndarray:
        """``(N,)`` rewards of the true state and the applied force."""
        e_x = self.state[:, 0] - self.reference_state()[:, 0]
        effort = self.last_force / self.force_scale
        reward = self.config.reward_fn(e_x, self.state[:, 2], self.state[:, 4], effort)
        return np.asarray(reward, dtype=np.float64).reshape(self.num_envs)

    def info_rows(self) -> dict[str, Any]:
        """Every info entry as an array over instances (nested dicts for groups)."""
        return {
            "state": self.state,
            "time": self.time,
            "target": self.reference.target,
            "force": self.last_force,
            "input": self.last_input,
            "friction": self.last_friction,
            "disturbance": {
                "matched": self.last_matched,
                "unmatched": self.last_unmatched,
                "wind": self.last_wind,
            },
            "reference": self.reference_state(),
            "measured_state": self.measured,
            "plant": self.plant_info,
        }


def scalar_info(rows: dict[str, Any], i: int = 0) -> dict[str, Any]:
    """Instance ``i`` of info rows as a scalar env's info: floats and fresh arrays."""
    out = {}
    for key, value in rows.items():
        if isinstance(value, dict):
            out[key] = scalar_info(value, i)
        elif value.ndim == 1:
            out[key] = float(value[i])
        else:
            out[key] = value[i].copy()
    return out


def vector_info(rows: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """Gymnasium's vector info layout: each key over instances, ``"_key"`` marking the
    instances in ``mask`` (the others zeroed)."""
    hidden = None if mask.all() else ~mask
    out: dict[str, Any] = {}
    for key, value in rows.items():
        if isinstance(value, dict):
            out[key] = vector_info(value, mask)
        elif value.dtype == object:
            value = value.copy()
            if hidden is not None:
                value[hidden] = None
            out[key] = value
        else:
            value = np.array(value, dtype=np.float64)
            if hidden is not None:
                value[hidden] = 0.0
            out[key] = value
        out[f"_{key}"] = mask.copy()
    return out
