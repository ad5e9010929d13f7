"""One closed-loop run and its measurements: the paper cases, a controller in
``DPCraneResidual-v0`` (:func:`run_env`) or batched (:func:`run_batch`), and the
metrics the reproduction reports (:func:`measure`). Every run is a
:class:`baselines.simulate.BatchRecord`."""

from __future__ import annotations

import math

import numpy as np

from baselines import TABLE3_NSSTC, make_controller
from baselines.envs import make_residual_env
from baselines.simulate import BatchRecord, simulate
from crane_gym import metrics, physics
from crane_gym.actuator import DEFAULT_MAX_FORCE
from crane_gym.disturbances import NoUnmatchedDisturbance
from crane_gym.envs.dp_crane import DEFAULT_DT, PAPER_NONZERO_STATE, PAPER_ZERO_STATE
from crane_gym.params import TABLE2
from crane_gym.recording import INTERNALS, EpisodeRecorder

NAMES = ("ismc", "mstc", "nsstc")
LABELS = {"ismc": "ISMC", "mstc": "MSTC-ISM", "nsstc": "NSSTC-ISM"}
CASES = {"zero": PAPER_ZERO_STATE, "nonzero": PAPER_NONZERO_STATE}
CASE_LABELS = {"zero": "zero initial state", "nonzero": "X0 = [1.5, 0.4, 0.1, 0, 0.1, 0.1]"}
TARGET = 1.0
#: The physics substep and controller period [s] (the env's default).
DT = DEFAULT_DT
#: The signals whose MAE/MSE the paper compares (Figs. 6 and 9).
SIGNALS = ("position", "hook", "payload", "force", "xi")
#: The two actuator settings of the literal-formulation runs [N].
LITERAL_LIMITS = {"limited": DEFAULT_MAX_FORCE, "unlimited": 1e12}


def run_env(
    name: str,
    x0,
    *,
    seed: int = 0,
    duration: float,
    unmatched: bool = True,
    controller_kwargs: dict | None = None,
) -> BatchRecord:
    """One controller in ``DPCraneResidual-v0`` with a zero residual (the official
    path: the controller at every substep of a 10 ms env step), recorded at every
    substep start as a one-row :class:`BatchRecord`."""
    env_kwargs = {} if unmatched else {"unmatched_disturbance": NoUnmatchedDisturbance()}
    env = make_residual_env(
        name, episode_duration=duration, controller_kwargs=controller_kwargs, **env_kwargs
    )
    ctrl = env.controller
    recorder = EpisodeRecorder(env, lambda: {k: getattr(ctrl, k) for k in INTERNALS})
    env.reset(seed=seed, options={"initial_state": list(x0), "target": TARGET})
    terminated = truncated = False
    info = {}
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(np.zeros(1))
    recorder.close()
    return recorder.record(TARGET, terminated, info.get("termination_reason", ""))


def run_batch(name: str, x0s, seeds, *, duration: float, advance=None, tunables=None, **kwargs):
    """Batched runs (``baselines.simulate``) of one controller. ``kwargs`` go to
    ``simulate`` except ``controller_kwargs``; ``tunables`` are set per instance."""
    ctrl = make_controller(name, num_envs=len(x0s), **kwargs.pop("controller_kwargs", {}))
    if tunables:
        ctrl.set_tunables(**tunables)
    return simulate(
        ctrl, x0s, target=TARGET, duration=duration, seeds=seeds, progress=advance, **kwargs
    )


def one_run(rec: BatchRecord, i: int) -> BatchRecord:
    """Run ``i`` of ``rec`` as a one-run record of its own (copies, so the batch can go)."""
    rows = slice(i, i + 1)
    return BatchRecord(
        rec.t.copy(),
        rec.state[rows].copy(),
        rec.force[rows].copy(),
        *(getattr(rec, name)[rows].copy() for name in INTERNALS),
        rec.matched.copy(),
        rec.unmatched[rows].copy(),
        rec.target_of(i),
        rec.terminated[rows].copy(),
        rec.end[rows].copy(),
        rec.reason[rows].copy(),
    )


# Measurements ---------------------------------------------------------------------------
def window(traj: metrics.Trajectory, until: float) -> metrics.Trajectory:
    """The samples of ``traj`` before ``until`` seconds."""
    n = int(np.searchsorted(traj.t, until - 1e-9))
    return metrics.Trajectory(
        traj.t[:n], traj.state[:n], traj.force[:n], traj.target, traj.terminated, xi=traj.xi[:n]
    )


def first_arrival(traj: metrics.Trajectory) -> float:
    """First time the position error enters the metrics module's settling band."""
    e = traj.position_error
    inside = np.flatnonzero(np.abs(e) <= settling_band(traj.state[0, 0]))
    return float(traj.t[inside[0]]) if inside.size else math.inf


def settling_band(x0: float) -> float:
    """The metrics module's 2 % settling band [m] for a start at cart position ``x0``."""
    return metrics.SETTLING_FRACTION * max(abs(TARGET - x0), metrics.MIN_SETTLING_DISTANCE)


def measure(traj: metrics.Trajectory, u_sw=None) -> dict[str, float]:
    m = metrics.episode_metrics(traj)
    m["first_arrival"] = first_arrival(traj)
    m["peak_xi"] = float(np.max(np.abs(traj.xi)))
    m["residual_position"] = metrics.residual_peak(traj.t, traj.position_error)
    if u_sw is not None:
        m["u_sw_total_variation"] = metrics.total_variation(u_sw)
    return m


def min_gamma_b(records) -> float:
    """Smallest ``|Gamma B(X)|`` met along the valid states of ``records`` (nominal model)."""
    c = physics.coefficients(TABLE2, friction=False)
    Gm = np.array(TABLE3_NSSTC.surface.Gamma)
    lo = math.inf
    for rec in records:
        for i, n in enumerate(rec.end):
            th, wh, tp, wp = (rec.state[i, : int(n), j] for j in (2, 3, 4, 5))
            _, _, _, b1, b2, b3 = physics.control_affine(np, c, th, wh, tp, wp)
            lo = min(lo, float(np.min(np.abs(Gm[1] * b1 + Gm[3] * b2 + Gm[5] * b3))))
    return lo
