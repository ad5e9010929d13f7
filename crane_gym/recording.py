"""Recording runs at the physics substep rate, through the envs' substep listeners.

:class:`BatchRecord` is the one record type of the suite: ``N`` runs on the same
1 kHz grid (the benchmark, the paper reproduction and the baselines' simulator all
produce it), and :meth:`BatchRecord.trajectory` turns one run into a
:class:`~crane_gym.metrics.Trajectory` for the frozen metrics.

* :class:`BatchRecorder` listens to a native vector env (``N`` runs at once), and
  :func:`run_batch` runs one episode per instance with it;
* :class:`EpisodeRecorder` listens to a scalar env, one episode at a time.

Both record the true state at each substep's start, the cart force applied over it
(from the applied input and the episode's plant), the unmatched disturbance and,
optionally, a controller's internals (``internals()`` returning ``(N,)`` arrays by
name, read right after the substep's input was computed). A batch records only the
internals its caller asks for (``record_internals``); the others cost no memory and
no work per substep (read-only NaN arrays of the record's shape).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from .metrics import Trajectory

__all__ = [
    "INTERNALS",
    "TRAJECTORY_INTERNALS",
    "BatchRecord",
    "BatchRecorder",
    "EpisodeRecorder",
    "controller_signals",
    "run_batch",
]

#: Controller internals a record keeps (NaN where no controller provides them).
INTERNALS = ("xi", "w", "u_eq", "u_sw")
#: The internals :meth:`BatchRecord.trajectory` carries, i.e. all the metrics read.
TRAJECTORY_INTERNALS = ("xi",)


def checked_internals(names: Iterable[str]) -> tuple[str, ...]:
    """``names`` as a tuple in :data:`INTERNALS` order; ValueError for unknown names."""
    if isinstance(names, str):
        raise ValueError(f"record_internals must be a sequence of names, got the string {names!r}")
    names = tuple(names)
    unknown = [name for name in names if name not in INTERNALS]
    if unknown:
        raise ValueError(f"record_internals: unknown {unknown}; allowed: {list(INTERNALS)}")
    return tuple(name for name in INTERNALS if name in names)


def controller_signals(controller, names: Iterable[str] = TRAJECTORY_INTERNALS):
    """The ``internals()`` callable of a recorder: ``controller``'s attributes ``names``
    (those it has), read when called."""
    present = [name for name in names if hasattr(controller, name)]
    return lambda: {name: getattr(controller, name) for name in present}


@dataclass
class BatchRecord:
    """Per-substep record of ``N`` runs; rows are sampled at substep starts.

    ``state`` is ``(N, T, 6)``; ``force`` and the controller internals ``(N, T)``
    (``force`` as applied, after saturation); ``matched`` ``(T,)`` [N] and
    ``unmatched`` ``(N, T, 3)``. ``end[i]`` is run ``i``'s number of valid samples
    (NaN after it), ``terminated[i]`` whether it hit a constraint and ``reason[i]``
    which one (``""`` if none). ``target`` is a float or ``(N,)``. An internal the
    batch did not record is a read-only all-NaN array.
    """

    t: np.ndarray
    state: np.ndarray
    force: np.ndarray
    xi: np.ndarray
    w: np.ndarray
    u_eq: np.ndarray
    u_sw: np.ndarray
    matched: np.ndarray
    unmatched: np.ndarray
    target: float | np.ndarray
    terminated: np.ndarray
    end: np.ndarray
    reason: np.ndarray
    extras: dict = field(default_factory=dict)

    @property
    def num_runs(self) -> int:
        return self.state.shape[0]

    def target_of(self, i: int) -> float:
        return float(np.broadcast_to(self.target, (self.num_runs,))[i])

    def trajectory(self, i: int) -> Trajectory:
        """Run ``i`` as a :class:`crane_gym.metrics.Trajectory` (valid samples only)."""
        n = int(self.end[i])
        xi = self.xi[i, :n]
        return Trajectory(
            self.t[:n],
            self.state[i, :n],
            self.force[i, :n],
            self.target_of(i),
            terminated=bool(self.terminated[i]),
            xi=None if np.isnan(xi).all() else xi,
            extras={"unmatched": self.unmatched[i, :n]},
        )


class BatchRecorder:
    """Records the first ``substeps`` substeps of every instance of a vector env.

    It listens from construction on; call :meth:`episode_end` after each env step
    with its ``terminated | truncated`` flags and ``info`` so an instance stops
    recording when its episode ends (what a NEXT_STEP autoreset does next is not
    recorded), and :meth:`close` to stop listening.

    ``record_internals`` names the :data:`INTERNALS` to record (all by default;
    without ``internals`` none is recorded). ``internals()`` may return more names:
    the others are not read.
    """

    def __init__(
        self,
        env,
        substeps: int,
        internals: Callable[[], dict] | None = None,
        record_internals: Iterable[str] = INTERNALS,
    ):
        self.env = env
        self.internals = internals
        kept = checked_internals(record_internals)
        kept = kept if internals is not None else ()
        n, T = env.num_envs, int(substeps)
        self.t = np.arange(T) * env.dt
        self.state = np.full((n, T, 6), np.nan)
        self.force = np.full((n, T), np.nan)
        self.signals = {name: np.full((n, T), np.nan) for name in kept}
        self.unmatched = np.full((n, T, 3), np.nan)
        self.count = np.zeros(n, dtype=np.int64)
        self.recording = np.ones(n, dtype=bool)
        self.terminated = np.zeros(n, dtype=bool)
        self.reason = np.full(n, "", dtype=object)
        self.target = env.target.copy()
        # While no recording instance has missed a substep, all of them are at sample
        # ``_step``: one scalar column index instead of a per-row gather.
        self._aligned = True
        self._step = 0
        env.add_substep_listener(self)

    def __call__(self, state, u, t, unmatched, active) -> None:
        if self._aligned and not (self.recording & ~active).any():
            if self._step >= self.t.size or not self.recording.any():
                return
            every = self.recording.all()
            rows = slice(None) if every else np.flatnonzero(self.recording)
            k = self._step
            self._step += 1
        else:
            self._aligned = False
            rows = np.flatnonzero(active & self.recording & (self.count < self.t.size))
            if rows.size == 0:
                return
            k = self.count[rows]
        self._write(rows, k, state, u, unmatched)
        self.count[rows] += 1

    def _write(self, rows, k, state, u, unmatched) -> None:
        """Sample ``k`` (an int, or one per row) of instances ``rows``."""
        self.state[rows, k] = state[rows]
        force = self.env.force_of_input(u, state[:, 1])
        self.force[rows, k] = np.broadcast_to(force, u.shape)[rows]
        self.unmatched[rows, k] = unmatched[rows]
        if self.signals:
            values = self.internals()
            for name, signal in self.signals.items():
                if name in values:
                    signal[rows, k] = np.asarray(values[name])[rows]

    def episode_end(self, done: np.ndarray, info: dict) -> None:
        """Stop recording the instances whose episode just ended."""
        ending = np.asarray(done, dtype=bool) & self.recording
        if not ending.any():
            return
        reasons = info.get("termination_reason")
        if reasons is not None:
            hit = ending & info["_termination_reason"]
            self.terminated |= hit
            self.reason[hit] = reasons[hit]
        self.recording &= ~ending

    def close(self) -> None:
        self.env.remove_substep_listener(self)

    def record(self) -> BatchRecord:
        """What was recorded, as a :class:`BatchRecord`."""
        matched = np.asarray(self.env.matched_disturbance.force(self.t), dtype=np.float64)
        unrecorded = np.broadcast_to(np.nan, self.force.shape)  # read-only, no memory
        return BatchRecord(
            self.t,
            self.state,
            self.force,
            *(self.signals.get(name, unrecorded) for name in INTERNALS),
            np.broadcast_to(matched, self.t.shape).copy(),
            self.unmatched,
            self.target,
            self.terminated.copy(),
            self.count.copy(),
            self.reason.copy(),
        )


class EpisodeRecorder:
    """Records every substep of a scalar crane env's episodes (clear it per episode).

    ``env`` is a ``DPCraneEnv`` or an env with ``add_substep_listener`` (the
    controller-loop envs forward it to their crane).
    """

    def __init__(self, env, internals: Callable[[], dict] | None = None):
        self.env = env
        self.internals = internals
        env.add_substep_listener(self)
        self.clear()

    def clear(self) -> None:
        self.t, self.states, self.forces, self.unmatched = [], [], [], []
        self.signals = {name: [] for name in INTERNALS}

    def close(self) -> None:
        self.env.remove_substep_listener(self)

    def __call__(self, state, u, t, unmatched) -> None:
        self.t.append(t)
        self.states.append(state)
        self.forces.append(float(self.env.force_of_input(u, state[1])))
        self.unmatched.append(np.array(unmatched, dtype=np.float64))
        if self.internals is not None:
            for name, value in self.internals().items():
                self.signals[name].append(float(np.asarray(value).reshape(-1)[0]))

    def record(self, target: float, terminated: bool, reason: str = "") -> BatchRecord:
        """The recorded episode as a one-run :class:`BatchRecord`."""
        t = np.asarray(self.t, dtype=np.float64)
        signals = [np.asarray(self.signals[name], dtype=np.float64) for name in INTERNALS]
        signals = [v[None] if v.size else np.full((1, t.size), np.nan) for v in signals]
        matched = np.asarray(self.env.matched_disturbance.force(t), dtype=np.float64)
        return BatchRecord(
            t,
            np.asarray(self.states, dtype=np.float64).reshape(1, -1, 6),
            np.asarray(self.forces, dtype=np.float64)[None],
            *signals,
            np.broadcast_to(matched, t.shape).copy(),
            np.asarray(self.unmatched, dtype=np.float64).reshape(1, -1, 3),
            float(target),
            np.array([terminated]),
            np.array([t.size]),
            np.array([reason], dtype=object),
        )

    def trajectory(self, target: float, terminated: bool) -> Trajectory:
        xi = self.signals["xi"]
        return Trajectory(
            np.asarray(self.t),
            np.asarray(self.states),
            np.asarray(self.forces),
            target,
            terminated=terminated,
            xi=np.asarray(xi) if xi else None,
            extras={"unmatched": np.asarray(self.unmatched)},
        )


def run_batch(
    env,
    seeds,
    predict: Callable[[np.ndarray], np.ndarray] | None = None,
    *,
    options: dict | None = None,
    internals: Callable[[], dict] | None = None,
    record_internals: Iterable[str] = INTERNALS,
    progress: Callable[[int], None] | None = None,
) -> tuple[BatchRecord, np.ndarray]:
    """One episode per instance of the native vector ``env`` (``NEXT_STEP`` autoreset),
    seeded with ``seeds`` (one per instance), recorded at every substep; returns the
    record and the ``(N,)`` episode returns.

    ``predict(obs) -> actions`` chooses the actions (``None``: zero actions, e.g. a
    controller-loop env running its controller alone); ``options`` are the reset
    options of every instance; ``progress(steps)`` is called after each env step.
    ``record_internals`` names the internals to record (:class:`BatchRecorder`).
    """
    n = env.num_envs
    seeds = [int(s) for s in np.broadcast_to(np.asarray(seeds), (n,))]
    recorder = BatchRecorder(env, env.config.max_substeps, internals, record_internals)
    obs, _ = env.reset(seed=seeds, options=options)
    recorder.target = env.target.copy()
    zero = np.zeros((n, *env.single_action_space.shape), dtype=np.float32)
    returns = np.zeros(n)
    try:
        while recorder.recording.any():
            actions = zero if predict is None else predict(obs)
            obs, rewards, terminated, truncated, info = env.step(actions)
            returns += np.where(recorder.recording, rewards, 0.0)
            recorder.episode_end(terminated | truncated, info)
            if progress is not None:
                progress(1)
    finally:
        recorder.close()
    return recorder.record(), returns
