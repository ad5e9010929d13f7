"""The naive reference implementation the benchmark measures the simulator against: the
same equations of motion written the textbook way, building the mass matrix and the
right-hand side per call and solving with ``np.linalg.solve``, one instance at a time
in a Python loop. :func:`naive_agreement` checks it against ``physics.rk4_step``, so the
speed-ups compare like with like."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from crane_gym import TABLE2, physics
from crane_gym.disturbances import PaperMatchedDisturbance

DT = 0.001  # [s], the substep of every timed row


def naive_rk4_step(p, state: np.ndarray, u: float, dt: float, t: float, d_matched, d_unmatched):
    """Textbook RK4 of the same EOM: build M, c + G per call and ``np.linalg.solve``."""

    def f(s, tt):
        x, v, th, wh, tp, wp = s
        M_hp = p.m_h + p.m_p
        M = np.array(
            [
                [p.m_c + M_hp, M_hp * p.L1 * np.cos(th), p.m_p * p.L2 * np.cos(tp)],
                [M_hp * p.L1 * np.cos(th), M_hp * p.L1**2, p.m_p * p.L1 * p.L2 * np.cos(th - tp)],
                [p.m_p * p.L2 * np.cos(tp), p.m_p * p.L1 * p.L2 * np.cos(th - tp), p.m_p * p.L2**2],
            ]
        )
        friction = (
            p.alpha1 * (np.tanh(p.beta1 * v) - np.tanh(p.beta2 * v))
            + p.alpha2 * np.tanh(p.beta3 * v)
            + p.alpha3 * v
        )
        rhs = np.array(
            [
                u - friction + d_matched(tt)
                + M_hp * p.L1 * np.sin(th) * wh**2 + p.m_p * p.L2 * np.sin(tp) * wp**2,
                -p.m_p * p.L1 * p.L2 * np.sin(th - tp) * wp**2 - M_hp * p.g * p.L1 * np.sin(th),
                p.m_p * p.L1 * p.L2 * np.sin(th - tp) * wh**2 - p.m_p * p.g * p.L2 * np.sin(tp),
            ]
        )  # fmt: skip
        acc = np.linalg.solve(M, rhs) + d_unmatched
        return np.array([v, acc[0], wh, acc[1], wp, acc[2]])

    k1 = f(state, t)
    k2 = f(state + 0.5 * dt * k1, t + 0.5 * dt)
    k3 = f(state + 0.5 * dt * k2, t + 0.5 * dt)
    k4 = f(state + dt * k3, t + dt)
    return state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def naive_agreement() -> float:
    """Max difference of one naive substep from ``physics.rk4_step`` (a sanity check)."""
    rng = np.random.default_rng(0)
    c = physics.coefficients(TABLE2)
    matched = PaperMatchedDisturbance().force
    worst = 0.0
    for _ in range(20):
        s = rng.normal(0, 0.3, 6)
        d = rng.uniform(-0.1, 0.1, 3)
        ref = physics.rk4_step(math, c, tuple(s), 30.0, DT, 0.5, matched, tuple(d))
        got = naive_rk4_step(TABLE2, s, 30.0, DT, 0.5, matched, d)
        worst = max(worst, float(np.max(np.abs(got - np.array(ref)))))
    return worst


def naive_runner(instances: int) -> Callable[[], int]:
    """A timing block: one naive substep of each of ``instances`` cranes near rest."""
    rng = np.random.default_rng(0)
    states = [rng.uniform(-0.02, 0.02, 6) for _ in range(instances)]
    matched = PaperMatchedDisturbance().force
    d = np.zeros(3)
    clock = [0.0]

    def block():
        t = clock[0]
        for i in range(instances):  # per-instance Python loop
            states[i] = naive_rk4_step(TABLE2, states[i], 10.0, DT, t, matched, d)
        clock[0] = t + DT
        return instances

    return block
