"""The runs behind docs/REPRODUCTION.md, as data: every closed-loop run is a
:class:`baselines.simulate.BatchRecord` (the env path records one as well), and every
measurement is a ``crane_gym.metrics`` dict. :func:`collect` runs, in order, the three
controllers in ``DPCraneEnv`` on the paper's two cases (seed 0, with and without the
unmatched disturbance), the batched simulator on further seeds, a theta x gamma sweep
of NSSTC and the literal ``formulation="paper"`` reading, and returns a :class:`Results`.
Nothing here formats text or draws."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, field

import numpy as np

from baselines import TABLE3_NSSTC, make_controller
from baselines.envs import make_residual_env
from baselines.simulate import BatchRecord, simulate
from crane_gym import metrics, physics
from crane_gym.actuator import DEFAULT_MAX_FORCE
from crane_gym.disturbances import (
    NoUnmatchedDisturbance,
    PaperMatchedDisturbance,
    UniformUnmatchedDisturbance,
)
from crane_gym.envs.dp_crane import (
    DEFAULT_DT,
    PAPER_NONZERO_STATE,
    PAPER_ZERO_STATE,
    DPCraneEnv,
)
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

#: ``progress(description, total)`` opens a bar; the callable it yields advances it.
Progress = Callable[[str, int], AbstractContextManager[Callable[[int], None]]]


@contextmanager
def no_progress(description: str, total: int) -> Iterator[Callable[[int], None]]:
    yield lambda done=1: None


@dataclass(frozen=True)
class Settings:
    duration: float = 30.0  # [s] long enough for 2 % settling (see the report)
    window: float = 10.0  # [s] the env's default episode, for the 10-s MAE/MSE table
    seeds: tuple[int, ...] = tuple(range(1, 9))
    thetas: tuple[float, ...] = (2.0, 2.5, 3.0, 4.0, 6.0, 10.0)
    gammas: tuple[float, ...] = (0.0, 1.0, 5.0, 20.0, 50.0, 200.0)
    sweep_duration: float = 10.0
    literal_duration: float = 10.0


#: A short smoke run (checks the tool, not the paper).
QUICK = Settings(
    duration=3.0,
    window=2.0,
    seeds=(1,),
    thetas=(2.0, 3.0),
    gammas=(0.0, 50.0),
    sweep_duration=1.0,
    literal_duration=2.0,
)


@dataclass
class Results:
    """Everything the report, the claims and the figures read. Keys are
    ``(case, controller)``; ``sweep`` keys ``(case, theta, gamma)``; ``literal`` keys
    ``(case, controller, "limited" | "unlimited")`` map to ``(record, row)``."""

    settings: Settings
    runs: dict[tuple[str, str], BatchRecord]
    ablation_runs: dict[tuple[str, str], BatchRecord]
    res: dict = field(default_factory=dict)  # metrics, seed 0, full run
    res_window: dict = field(default_factory=dict)  # metrics over the first ``window`` s
    abl: dict = field(default_factory=dict)  # metrics without the unmatched disturbance
    per_seed: list[dict] = field(default_factory=list)  # ``res`` of each other seed
    agreement: float = math.nan
    agreement_duration: float = math.nan
    sweep: dict = field(default_factory=dict)
    literal: dict = field(default_factory=dict)
    peak_all: float = math.nan
    eigs: tuple = ()
    facts: dict = field(default_factory=dict)
    min_gamma_b: float = math.nan
    gamma_b0: float = math.nan
    unmatched_period: float = math.nan
    runtime: float = math.nan  # [s], set by the caller


# Running ------------------------------------------------------------------------------
def run_env(name: str, x0, *, seed: int = 0, duration: float, unmatched: bool = True):
    """One controller in ``DPCraneResidual-v0`` with a zero residual (the official
    path: the controller at every substep of a 10 ms env step), recorded at every
    substep start as a one-row :class:`BatchRecord`."""
    env_kwargs = {} if unmatched else {"unmatched_disturbance": NoUnmatchedDisturbance()}
    env = make_residual_env(name, episode_duration=duration, **env_kwargs)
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
    band = metrics.SETTLING_FRACTION * max(
        abs(TARGET - traj.state[0, 0]), metrics.MIN_SETTLING_DISTANCE
    )
    inside = np.flatnonzero(np.abs(e) <= band)
    return float(traj.t[inside[0]]) if inside.size else math.inf


def measure(traj: metrics.Trajectory, u_sw=None) -> dict[str, float]:
    m = metrics.episode_metrics(traj)
    m["first_arrival"] = first_arrival(traj)
    m["peak_xi"] = float(np.max(np.abs(traj.xi)))
    if u_sw is not None:
        m["u_sw_total_variation"] = metrics.total_variation(u_sw)
    return m


def closed_loop_eigs() -> tuple[np.ndarray, np.ndarray]:
    """``eig(A_lin - B0 F)`` and ``eig(A_chain - B0 F)`` with Table 3's ``F``."""
    A_lin, B0 = physics.linearize(TABLE2)
    chain = np.zeros((6, 6))
    chain[0, 1] = chain[2, 3] = chain[4, 5] = 1.0
    F = np.array(TABLE3_NSSTC.surface.F)
    return np.linalg.eigvals(A_lin - np.outer(B0, F)), np.linalg.eigvals(chain - np.outer(B0, F))


def facts() -> dict[str, float]:
    """Derived numbers quoted in the report (so none is typed by hand)."""
    p = TABLE3_NSSTC
    ctrl = make_controller("nsstc")
    gm = np.abs(np.array(p.surface.Gamma))
    ismc = make_controller("ismc").params
    t = np.linspace(0.0, 2 * np.pi, 20001)
    d_max = float(np.max(np.abs(PaperMatchedDisturbance().force(t))))
    amplitude = UniformUnmatchedDisturbance().amplitude
    return {
        "theta": p.theta,
        "y": (p.theta - 1) / p.theta,
        "M": (p.theta - 2) / p.theta,
        "gamma": abs(p.gamma),
        "decay_time": math.log(100.0) / abs(p.gamma),
        "k": ismc.k,
        "eta": ismc.eta,
        "lambda2": p.lambda2,
        "matched_bound": abs(ctrl.gamma_b0) * d_max,
        "unmatched_bound": amplitude * float(gm[1] + gm[3] + gm[5]),
        "floor": p.surface.min_gamma_b,
        "u_eq0": float(p.surface.F[0]) * TARGET,
    }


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


def env_records(out: Results) -> list[BatchRecord]:
    """Every ``DPCraneEnv`` run: with and without the unmatched disturbance."""
    return [*out.runs.values(), *out.ablation_runs.values()]


# The stages ---------------------------------------------------------------------------------
def env_runs(s: Settings, progress: Progress) -> Results:
    """Seed 0 in ``DPCraneEnv``, with and without the unmatched disturbance."""
    runs, ablation = {}, {}
    jobs = [(case, n, unm) for unm in (True, False) for case in CASES for n in NAMES]
    with progress("env runs (seed 0)", len(jobs)) as advance:
        for case, n, unm in jobs:
            rec = run_env(n, CASES[case], duration=s.duration, unmatched=unm)
            (runs if unm else ablation)[(case, n)] = rec
            advance(1)
    out = Results(s, runs, ablation)
    out.res = {k: measure(r.trajectory(0), r.u_sw[0]) for k, r in runs.items()}
    out.res_window = {k: measure(window(r.trajectory(0), s.window)) for k, r in runs.items()}
    out.abl = {k: measure(r.trajectory(0), r.u_sw[0]) for k, r in ablation.items()}
    return out


def batch_agreement(out: Results) -> None:
    """Max state difference of the batched simulator from the env runs (short)."""
    duration = min(2.0, out.settings.duration)
    worst = 0.0
    for n in NAMES:
        rec = run_batch(n, list(CASES.values()), 0, duration=duration)
        for i, case in enumerate(CASES):
            env_state = out.runs[(case, n)].state[0, : rec.t.size]
            worst = max(worst, float(np.max(np.abs(rec.state[i] - env_state))))
    out.agreement, out.agreement_duration = worst, duration


def other_seeds(out: Results, progress: Progress) -> list[dict]:
    """The full runs on ``settings.seeds`` (batched); returns their metrics."""
    s = out.settings
    x0s = [CASES[c] for c in CASES for _ in s.seeds]
    seeds = [sd for _ in CASES for sd in s.seeds]
    out.per_seed = [{} for _ in s.seeds]
    found = []
    steps = int(round(s.duration / DT))
    with progress(f"seeds {s.seeds[0]}-{s.seeds[-1]}", steps * len(NAMES)) as advance:
        for n in NAMES:
            rec = run_batch(n, x0s, seeds, duration=s.duration, advance=advance)
            for i in range(len(x0s)):
                m = measure(rec.trajectory(i), rec.u_sw[i])
                out.per_seed[i % len(s.seeds)][(list(CASES)[i // len(s.seeds)], n)] = m
                found.append(m)
    return found


def sweep(out: Results, progress: Progress) -> None:
    """NSSTC over the theta x gamma grid, seed 0, both cases in one batch."""
    s = out.settings
    grid = list(itertools.product(s.thetas, s.gammas))
    x0s = [CASES[c] for c in CASES for _ in grid]
    tunables = {
        "theta": [th for _ in CASES for th, _ in grid],
        "gamma": [ga for _ in CASES for _, ga in grid],
    }
    with progress("theta x gamma sweep", int(round(s.sweep_duration / DT))) as advance:
        rec = run_batch(
            "nsstc", x0s, 0, duration=s.sweep_duration, advance=advance, tunables=tunables
        )
    for i in range(len(x0s)):
        th, ga = grid[i % len(grid)]
        out.sweep[(list(CASES)[i // len(grid)], th, ga)] = measure(rec.trajectory(i))


def literal(out: Results, progress: Progress) -> None:
    """``formulation="paper"`` with and without the actuator limit."""
    with progress('formulation="paper"', len(NAMES)) as advance:
        for n in NAMES:
            for label, limit in LITERAL_LIMITS.items():
                rec = run_batch(
                    n,
                    list(CASES.values()),
                    0,
                    duration=out.settings.literal_duration,
                    max_force=limit,
                    controller_kwargs={"formulation": "paper"},
                )
                for i, case in enumerate(CASES):
                    out.literal[(case, n, label)] = (rec, i)
            advance(1)


def collect(s: Settings, progress: Progress = no_progress) -> Results:
    """Run everything; returns the records and their metrics."""
    out = env_runs(s, progress)
    batch_agreement(out)
    seed_metrics = other_seeds(out, progress)
    sweep(out, progress)
    literal(out, progress)
    working = (*out.res.values(), *out.abl.values(), *seed_metrics, *out.sweep.values())
    out.peak_all = max(m["peak_force"] for m in working)
    out.eigs = closed_loop_eigs()
    out.facts = facts()
    out.min_gamma_b = min_gamma_b(env_records(out))
    out.gamma_b0 = make_controller("nsstc").gamma_b0
    out.unmatched_period = DPCraneEnv().unmatched_disturbance.period
    return out
