"""Helpers the test modules share (no test module imports another)."""

from __future__ import annotations

import math

import numpy as np

from crane_gym import TABLE2, physics
from crane_gym.disturbances import PaperMatchedDisturbance
from crane_gym.params import CraneParams

#: No unmatched disturbance, as the float physics takes it.
NO_UNMATCHED = (0.0, 0.0, 0.0)
#: Vector instances of the tests that need a batch.
N = 4

#: Short ropes, a short rail, short episodes and a strong actuator: random bang-bang
#: actions hit both termination reasons and the time limit many times in 1000 steps.
TERMINATING = {
    "params": TABLE2.replace(L1=0.5, L2=0.1),
    "episode_duration": 1.0,
    "rail_limits": (-1.0, 2.0),
    "max_force": 2500.0,
}


LARGE_SWING = (0.0, 0.5, 1.0, 0.8, -1.2, -1.5)  # x, v, th_h, th_h', th_p, th_p'


def point_positions(p: CraneParams, q):
    x, th, tp = q
    hook = np.array([x + p.L1 * math.sin(th), -p.L1 * math.cos(th)])
    payload = hook + np.array([p.L2 * math.sin(tp), -p.L2 * math.cos(tp)])
    return np.array([x, 0.0]), hook, payload


def simulate_with_work(
    c,
    state,
    dt,
    steps,
    input_of_time,
    wind_of_time=None,
    unmatched_of_time=None,
    matched=None,
    drag_gain=None,
):
    """RK4 run with the work of every non-conservative input integrated alongside,
    using the RK4 stage weights on ``physics.mechanical_power`` (as
    ``tests/test_physics.py``): ``E - E0 - W`` is then an O(dt^4) quantity.

    Inputs are callables of the substep start time, held over the substep.
    ``wind_of_time`` gives the payload force [N], or with ``drag_gain`` the air
    speed [m/s] whose drag on the payload's relative speed is evaluated at every
    stage. Returns ``(residual, scale, energies)``: the largest ``|E - E0 - W|``,
    ``E0 + int |P| dt`` and the energy after each step.
    """
    E0 = physics.energy(math, c, state)
    work = total = residual = 0.0
    energies = np.empty(steps)
    for k in range(steps):
        t, half = k * dt, 0.5 * dt
        u = input_of_time(t)
        wind = held_wind(None if wind_of_time is None else wind_of_time(t), drag_gain)
        D = NO_UNMATCHED if unmatched_of_time is None else unmatched_of_time(t)
        d0, dh, d1 = (0.0, 0.0, 0.0) if matched is None else (matched(t + s) for s in (0, half, dt))
        k1 = physics.derivatives(math, c, state, u, d0, D, **wind)
        s2 = tuple(s + half * q for s, q in zip(state, k1))
        k2 = physics.derivatives(math, c, s2, u, dh, D, **wind)
        s3 = tuple(s + half * q for s, q in zip(state, k2))
        k3 = physics.derivatives(math, c, s3, u, dh, D, **wind)
        s4 = tuple(s + dt * q for s, q in zip(state, k3))
        powers = [
            physics.mechanical_power(math, c, s, u, d, D, **wind)
            for s, d in ((state, d0), (s2, dh), (s3, dh), (s4, d1))
        ]
        step_work = dt / 6.0 * (powers[0] + 2 * powers[1] + 2 * powers[2] + powers[3])
        work += step_work
        total += abs(step_work)
        state = physics.rk4_step(math, c, state, u, dt, t, matched, D, **wind)
        energies[k] = physics.energy(math, c, state)
        residual = max(residual, abs(energies[k] - E0 - work))
    return residual, E0 + total, energies


def held_wind(value, drag_gain=None) -> dict:
    """The physics' wind keywords: none, a payload force, or an air speed with its gain."""
    if value is None:
        return {}
    if drag_gain is None:
        return {"payload_force": value}
    return {"air_speed": value, "drag_gain": drag_gain}


class BlowsUpInstanceZero(PaperMatchedDisturbance):
    """The paper's matched force, but infinite for instance 0 after 25 ms."""

    capabilities = frozenset()  # no longer a function of time alone

    def force(self, t):
        f = super().force(t)
        if isinstance(t, np.ndarray) and t.size == N:
            f = np.where((np.arange(N) == 0) & (t > 0.025), np.inf, f)
        return f


