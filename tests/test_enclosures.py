"""The validated arithmetic of ``tests/enclosures.py`` encloses exact values: checked
against 40-digit mpmath evaluations of the same functions (``crane_gym.physics`` runs
on mpmath numbers too, being written over ``xp``)."""

import math

import mpmath
import numpy as np
import pytest
from enclosures import INTERVAL_MATH, Series, point

from crane_gym import TABLE2, physics

mpmath.mp.dps = 40
C = physics.coefficients(TABLE2, friction=True)
C_EXACT = physics.Coefficients(*(mpmath.mpf(v) for v in C))  # the same floats, exactly


def composite(xp, x):
    return xp.sin(x) / (1.0 + x) * xp.tanh(3.0 * x) + xp.cos(2.0 * x) * x * x - 7.0 / (2.0 + x)


def contains(enclosure: Series, case: int, value, coefficient: int = 0) -> bool:
    return enclosure.lo[coefficient, case] <= value <= enclosure.hi[coefficient, case]


def test_taylor_coefficients_are_enclosed_over_the_whole_base_interval():
    order = 5
    lo, hi = np.zeros((order + 1, 1)), np.zeros((order + 1, 1))
    hi[0], lo[1], hi[1] = 0.1, 1.0, 1.0  # the variable xi in [0, 0.1]
    enclosure = composite(INTERVAL_MATH, Series(lo, hi))
    for xi in np.linspace(0.0, 0.1, 11):
        exact = mpmath.taylor(lambda t: composite(mpmath, t), mpmath.mpf(float(xi)), order)
        for k in range(order + 1):
            assert contains(enclosure, 0, exact[k], k), (xi, k)


def random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    bounds = [(-2, 4), (-2, 2), (-1.2, 1.2), (-3, 3), (-1.2, 1.2), (-3, 3)]
    states = np.column_stack([rng.uniform(a, b, n) for a, b in bounds])
    states[0] = [0.0, 0.0, 1e-7, 0.0, 0.0, 0.0625]  # 1 - cos(th) at th ~ 0
    return states


def test_energy_and_rk4_step_enclosures_contain_the_exact_and_the_float_values():
    states = random_states(20)
    u, dt, D = 0.3, 1e-3, (0.05, -0.02, 0.1)
    n = len(states)
    start = tuple(point(states[:, i]) for i in range(6))
    energy = physics.energy(INTERVAL_MATH, C, start)
    new = physics.rk4_step(
        INTERVAL_MATH, C, start, point(np.full(n, u)), dt, 0.0, None,
        tuple(point(np.full(n, d)) for d in D),
    )  # fmt: skip
    exact = mpmath.mpf
    for case, state in enumerate(states):
        exact_state = tuple(exact(float(v)) for v in state)
        assert contains(energy, case, physics.energy(mpmath, C_EXACT, exact_state))
        assert contains(energy, case, physics.energy(math, C, tuple(state)))
        exact_new = physics.rk4_step(
            mpmath, C_EXACT, exact_state, exact(u), exact(dt), 0.0, None, tuple(map(exact, D))
        )
        assert all(contains(s, case, value) for s, value in zip(new, exact_new))


@pytest.mark.parametrize(
    ("fn", "lo", "hi", "expected_low", "expected_high"),
    [
        (np.sin, 1.5, 1.7, None, 1.0),  # reaches pi/2
        (np.sin, -1.7, -1.5, -1.0, None),
        (np.cos, -0.1, 0.1, None, 1.0),  # reaches 0
        (np.cos, 3.0, 3.3, -1.0, None),  # reaches pi
        (np.sin, 0.0, 7.0, -1.0, 1.0),  # a whole turn
    ],
)
def test_sin_and_cos_ranges_reach_their_extrema(fn, lo, hi, expected_low, expected_high):
    x = Series(np.array([[lo]]), np.array([[hi]]))
    y = INTERVAL_MATH.sin(x) if fn is np.sin else INTERVAL_MATH.cos(x)
    grid = fn(np.linspace(lo, hi, 10001))
    assert y.lo[0, 0] <= grid.min() and grid.max() <= y.hi[0, 0]
    if expected_low is not None:
        assert y.lo[0, 0] == expected_low
    if expected_high is not None:
        assert y.hi[0, 0] == expected_high


def test_dividing_by_an_interval_that_contains_zero_raises():
    with pytest.raises(ZeroDivisionError):
        1.0 / Series(np.array([[-1.0]]), np.array([[1.0]]))
