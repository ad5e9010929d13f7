"""The runs behind docs/REPRODUCTION.md, as data: every closed-loop run is a
:class:`baselines.simulate.BatchRecord` (the env path records one as well), and every
measurement is a ``crane_gym.metrics`` dict. :func:`collect` runs, as independent
jobs (:mod:`tools.reproduction.jobs`, optionally in worker processes): the three
controllers in ``DPCraneEnv`` on the paper's two cases (seed 0, with and without the
unmatched disturbance), the batched simulator on further seeds, a theta x gamma sweep
of NSSTC, the literal ``formulation="paper"`` reading and the runs of
:mod:`tools.reproduction.variants` (classical baselines, designed surface); it
returns a :class:`Results`. Nothing here formats text or draws."""

from __future__ import annotations

import itertools
import math

import numpy as np

from baselines import TABLE3_NSSTC, make_controller
from baselines.simulate import BatchRecord
from crane_gym import physics
from crane_gym.disturbances import PaperMatchedDisturbance, UniformUnmatchedDisturbance
from crane_gym.envs.dp_crane import DPCraneEnv
from crane_gym.params import TABLE2

from . import variants
from .jobs import Job, Progress, no_progress, run_jobs
from .results import QUICK, Results, Settings
from .runs import (
    CASE_LABELS,
    CASES,
    DT,
    LABELS,
    LITERAL_LIMITS,
    NAMES,
    SIGNALS,
    TARGET,
    first_arrival,
    measure,
    min_gamma_b,
    run_batch,
    run_env,
    window,
)

__all__ = [
    "CASES",
    "CASE_LABELS",
    "DT",
    "LABELS",
    "LITERAL_LIMITS",
    "NAMES",
    "QUICK",
    "SIGNALS",
    "TARGET",
    "Results",
    "Settings",
    "collect",
    "env_records",
    "first_arrival",
    "measure",
    "min_gamma_b",
    "window",
]


# Derived numbers --------------------------------------------------------------------------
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


def env_records(out: Results) -> list[BatchRecord]:
    """Every ``DPCraneEnv`` run: with and without the unmatched disturbance."""
    return [*out.runs.values(), *out.ablation_runs.values()]


# The jobs (module-level, so that worker processes can run them) -------------------------------
def agreement_duration(s: Settings) -> float:
    return min(2.0, s.duration)


def agreement_states(name: str, duration: float) -> np.ndarray:
    """``(cases, T, 6)`` states of a short batched run of both cases (seed 0)."""
    return run_batch(name, list(CASES.values()), 0, duration=duration).state


def _sweep_grid(s: Settings):
    grid = list(itertools.product(s.thetas, s.gammas))
    return grid, [CASES[c] for c in CASES for _ in grid]


def sweep_metrics(s: Settings) -> list[dict]:
    """NSSTC over the theta x gamma grid, seed 0, both cases in one batch."""
    grid, x0s = _sweep_grid(s)
    tunables = {
        "theta": [th for _ in CASES for th, _ in grid],
        "gamma": [ga for _ in CASES for _, ga in grid],
    }
    rec = run_batch("nsstc", x0s, 0, duration=s.sweep_duration, tunables=tunables)
    return [measure(rec.trajectory(i)) for i in range(len(x0s))]


def literal_record(name: str, duration: float, limit: float) -> BatchRecord:
    """``formulation="paper"`` on both cases (seed 0) with the actuator ``limit``."""
    return run_batch(
        name,
        list(CASES.values()),
        0,
        duration=duration,
        max_force=limit,
        controller_kwargs={"formulation": "paper"},
    )


def jobs(s: Settings) -> dict:
    """The runs of the paper's three with Table 3's ``F``, roughly longest first (their
    other seeds run in :mod:`~tools.reproduction.variants`' stacked batch)."""
    out = {("sweep",): Job(sweep_metrics, (s,))}
    for unmatched in (True, False):
        for case in CASES:
            for n in NAMES:
                out[("env", case, n, unmatched)] = Job(
                    run_env, (n, CASES[case]), {"duration": s.duration, "unmatched": unmatched}
                )
    for n in NAMES:
        for label, limit in LITERAL_LIMITS.items():
            out[("literal", n, label)] = Job(literal_record, (n, s.literal_duration, limit))
    for n in NAMES:
        out[("agree", n)] = Job(agreement_states, (n, agreement_duration(s)))
    return out


# Assembling the results ------------------------------------------------------------------------
def env_runs(s: Settings, done: dict) -> Results:
    """Seed 0 in ``DPCraneEnv``, with and without the unmatched disturbance."""
    runs, ablation = {}, {}
    for unmatched in (True, False):
        for case in CASES:
            for n in NAMES:
                (runs if unmatched else ablation)[(case, n)] = done[("env", case, n, unmatched)]
    out = Results(s, runs, ablation)
    out.res = {k: measure(r.trajectory(0), r.u_sw[0]) for k, r in runs.items()}
    out.res_window = {k: measure(window(r.trajectory(0), s.window)) for k, r in runs.items()}
    out.abl = {k: measure(r.trajectory(0), r.u_sw[0]) for k, r in ablation.items()}
    return out


def batch_agreement(out: Results, done: dict) -> None:
    """Max state difference of the batched simulator from the env runs (short)."""
    worst = 0.0
    for n in NAMES:
        states = done[("agree", n)]
        for i, case in enumerate(CASES):
            env_state = out.runs[(case, n)].state[0, : states.shape[1]]
            worst = max(worst, float(np.max(np.abs(states[i] - env_state))))
    out.agreement, out.agreement_duration = worst, agreement_duration(out.settings)


def other_seeds(out: Results) -> list[dict]:
    """The full runs on ``settings.seeds`` (batched); returns their metrics."""
    s = out.settings
    out.per_seed = [{} for _ in s.seeds]
    found = []
    for case in CASES:
        for n in NAMES:
            for i, m in enumerate(out.variants[(n, True)].others(case)):
                out.per_seed[i][(case, n)] = m
                found.append(m)
    return found


def sweep(out: Results, done: dict) -> None:
    grid, x0s = _sweep_grid(out.settings)
    for i, m in enumerate(done[("sweep",)]):
        th, ga = grid[i % len(grid)]
        out.sweep[(list(CASES)[i // len(grid)], th, ga)] = m


def literal(out: Results, done: dict) -> None:
    for n in NAMES:
        for label in LITERAL_LIMITS:
            rec = done[("literal", n, label)]
            for i, case in enumerate(CASES):
                out.literal[(case, n, label)] = (rec, i)


def collect(s: Settings, progress: Progress = no_progress, workers: int = 1) -> Results:
    """Run everything (in ``workers`` processes); returns the records and their metrics."""
    done = run_jobs({**variants.jobs(s), **jobs(s)}, workers, progress)
    out = env_runs(s, done)
    variants.assemble(out, done)
    batch_agreement(out, done)
    seed_metrics_found = other_seeds(out)
    sweep(out, done)
    literal(out, done)
    working = (*out.res.values(), *out.abl.values(), *seed_metrics_found, *out.sweep.values())
    out.peak_all = max(m["peak_force"] for m in working)
    out.eigs = closed_loop_eigs()
    out.facts = facts()
    out.min_gamma_b = min_gamma_b(env_records(out))
    out.gamma_b0 = make_controller("nsstc").gamma_b0
    out.unmatched_period = DPCraneEnv().unmatched_disturbance.period
    return out
