"""Closed-loop simulation of N cranes under one batched controller.

This is the controller-only fast path used by the paper reproduction (sweeps,
multi-seed checks): no observations or rewards, just the physics of
``crane_gym.physics`` and the disturbances of ``crane_gym.disturbances`` exactly as
``DPCraneEnv`` uses them (same seeds give the same unmatched draws, the matched
disturbance at the RK4 stage times, saturation at ``max_force``). Its agreement
with ``DPCraneEnv`` + ``step_with`` is pinned by ``tests/test_baselines.py``.

Constraints are checked after every substep (the env checks them once per env
step); a terminated instance is frozen and its later samples are NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crane_gym import physics
from crane_gym.actuator import DEFAULT_MAX_FORCE
from crane_gym.constraints import ConstraintMonitor
from crane_gym.disturbances import (
    NoMatchedDisturbance,
    NoUnmatchedDisturbance,
    PaperMatchedDisturbance,
    UniformUnmatchedDisturbance,
)
from crane_gym.envs.dp_crane import first_episode_stream
from crane_gym.metrics import Trajectory
from crane_gym.params import TABLE2, CraneParams

from .base import Controller

__all__ = ["BatchRecord", "simulate"]

_BLOW_UP = 1e9  # same divergence threshold as DPCraneEnv


@dataclass
class BatchRecord:
    """Per-substep record of N closed-loop runs; rows are sampled at substep starts.

    ``state`` is ``(N, T, 6)``; ``force``, ``xi``, ``w``, ``u_eq``, ``u_sw`` are
    ``(N, T)`` (``force`` after saturation); ``matched`` is ``(T,)`` [N] and
    ``unmatched`` ``(N, T, 3)``. ``terminated[i]`` tells whether run ``i`` hit a
    constraint; ``end[i]`` is its number of valid samples and ``reason[i]`` why.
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
    target: float
    terminated: np.ndarray
    end: np.ndarray
    reason: np.ndarray

    def trajectory(self, i: int) -> Trajectory:
        """Run ``i`` as a :class:`crane_gym.metrics.Trajectory` (valid samples only)."""
        n = int(self.end[i])
        return Trajectory(
            self.t[:n],
            self.state[i, :n],
            self.force[i, :n],
            self.target,
            terminated=bool(self.terminated[i]),
            xi=self.xi[i, :n],
        )


def simulate(
    controller: Controller,
    initial_states,
    *,
    target: float = 1.0,
    duration: float = 10.0,
    plant: CraneParams = TABLE2,
    perturbed: bool = True,
    unmatched: bool | None = None,
    seeds=0,
    max_force: float = DEFAULT_MAX_FORCE,
    rail_limits=(-2.0, 4.0),
    progress=None,
) -> BatchRecord:
    """Run ``controller`` on ``N`` plants from ``initial_states`` ``(N, 6)``.

    ``perturbed`` switches friction and both disturbances as in ``DPCraneEnv``;
    ``unmatched=False`` drops only the unmatched one (an ablation). ``seeds`` (an int
    or ``N`` ints) seed each instance's unmatched draws like ``env.reset(seed=)``.
    ``progress`` is an optional callable ``(substeps_done)`` for a progress bar.
    """
    x0 = np.array(initial_states, dtype=np.float64, ndmin=2)
    n = x0.shape[0]
    dt = controller.dt
    steps = int(round(duration / dt))
    seeds = np.broadcast_to(np.asarray(seeds), (n,))
    c = physics.coefficients(plant, friction=perturbed)
    matched = PaperMatchedDisturbance() if perturbed else NoMatchedDisturbance()
    use_unmatched = perturbed if unmatched is None else unmatched
    noise = UniformUnmatchedDisturbance() if use_unmatched else NoUnmatchedDisturbance()
    noise.reset([first_episode_stream(int(s), "unmatched") for s in seeds])
    monitor = ConstraintMonitor(rail_limits)
    reference = np.zeros((n, 6))
    reference[:, 0] = target
    controller.reset(x0, reference)

    t = np.arange(steps) * dt
    rec = {k: np.full((n, steps), np.nan) for k in ("force", "xi", "w", "u_eq", "u_sw")}
    states = np.full((n, steps, 6), np.nan)
    unmatched_rec = np.full((n, steps, 3), np.nan)
    alive = np.ones(n, dtype=bool)
    end = np.full(n, steps)
    reason = np.full(n, "", dtype=object)
    state = x0.copy()
    for k in range(steps):
        tk = k * dt
        force = np.clip(controller.compute(state, reference), -max_force, max_force)
        d = noise.sample(np.full(n, tk))
        states[alive, k] = state[alive]
        for name, arr in (("force", force), ("xi", controller.xi), ("w", controller.w)):
            rec[name][alive, k] = arr[alive]
        rec["u_eq"][alive, k] = controller.u_eq[alive]
        rec["u_sw"][alive, k] = controller.u_sw[alive]
        unmatched_rec[alive, k] = d[alive]
        comps = physics.state_components(state)
        new = physics.rk4_step(np, c, comps, force, dt, tk, matched.force, tuple(d.T))
        new = physics.stack_components(new)
        diverged = ~(np.isfinite(new).all(axis=1) & (np.abs(new) < _BLOW_UP).all(axis=1))
        why = monitor.reasons(np.where(diverged[:, None], state, new), diverged)
        stop = alive & (why != "")
        end[stop] = k + 1
        reason[stop] = why[stop]
        alive &= ~stop
        state = np.where((alive | stop)[:, None] & ~diverged[:, None], new, state)
        if progress is not None:
            progress(1)
        if not alive.any():
            break
    matched_rec = np.array([matched.force(float(tk)) for tk in t])
    return BatchRecord(
        t,
        states,
        rec["force"],
        rec["xi"],
        rec["w"],
        rec["u_eq"],
        rec["u_sw"],
        matched_rec,
        unmatched_rec,
        float(target),
        reason != "",
        end,
        reason,
    )
