"""Matched and unmatched disturbances (paper Assumption 4, ERRATA item 3)."""

import math

import numpy as np
import pytest

from crane_gym.disturbances import (
    NoMatchedDisturbance,
    NoUnmatchedDisturbance,
    PaperMatchedDisturbance,
    UniformUnmatchedDisturbance,
)


def test_paper_matched_disturbance_formula_for_floats_and_arrays():
    d = PaperMatchedDisturbance()
    t = np.linspace(0.0, 10.0, 101)
    expected = 2 * np.sin(3 * t) + np.cos(t) + 2
    np.testing.assert_allclose(d.force(t), expected, rtol=0, atol=1e-14)
    assert [d.force(float(s)) for s in t] == pytest.approx(expected, abs=1e-14)
    assert d.force(0.0) == 3.0
    assert isinstance(d.force(0.5), float)


def test_no_disturbances_are_zero_with_the_right_shapes():
    assert NoMatchedDisturbance().force(1.0) == 0.0
    np.testing.assert_array_equal(NoMatchedDisturbance().force(np.ones(4)), np.zeros(4))
    none = NoUnmatchedDisturbance()
    none.reset([np.random.default_rng(0)] * 3)
    np.testing.assert_array_equal(none.sample(np.zeros(3)), np.zeros((3, 3)))


def sample_on_grid(disturbance, times, n=1):
    return np.array([disturbance.sample(np.full(n, t)).copy() for t in times])


@pytest.mark.parametrize("block", [1, 7, 64])
def test_unmatched_cell_k_is_the_kth_draw_of_the_generator(block):
    """Cell ``floor(t / period)`` holds draw number ``k``, whatever the sampling times
    and however far ahead the generator is read."""
    amplitude, period, seed, cells = 0.1, 0.01, 42, 100
    expected = np.random.default_rng(seed).uniform(-amplitude, amplitude, size=(cells, 3))
    for dt in (0.001, 0.0005, 0.01, 0.03, 0.09):  # finer, equal and coarser than the grid
        d = UniformUnmatchedDisturbance(amplitude, period, block=block)
        d.reset([np.random.default_rng(seed)])
        steps = np.arange(int(round(cells * period / dt)))
        times = steps * dt  # built from integer substeps, as the env does
        got = sample_on_grid(d, times)[:, 0]
        cell = np.floor(steps * dt / period + 1e-9).astype(int)
        np.testing.assert_array_equal(got, expected[cell])


def test_unmatched_is_held_within_a_cell_and_changes_between_cells():
    d = UniformUnmatchedDisturbance()
    d.reset([np.random.default_rng(1)])
    values = sample_on_grid(d, np.arange(30) * 0.001)[:, 0]
    for first in (0, 10, 20):
        assert np.all(values[first : first + 10] == values[first])
    assert np.all(values[0] != values[10]) and np.all(values[10] != values[20])


def test_unmatched_range_and_statistics():
    amplitude = 0.1
    d = UniformUnmatchedDisturbance(amplitude=amplitude, period=0.01)
    d.reset([np.random.default_rng(2)])
    values = sample_on_grid(d, np.arange(4000) * 0.01)[:, 0]
    assert np.all(np.abs(values) <= amplitude)
    # Uniform on [-a, a]: mean 0, std a/sqrt(3); 12000 draws give ~1e-3 standard errors.
    assert abs(values.mean()) < 5 * amplitude / math.sqrt(3 * values.size)
    assert values.std() == pytest.approx(amplitude / math.sqrt(3), rel=0.03)
    assert values.min() < -0.99 * amplitude and values.max() > 0.99 * amplitude


def test_unmatched_amplitude_zero_gives_zero():
    d = UniformUnmatchedDisturbance(amplitude=0.0)
    d.reset([np.random.default_rng(3)])
    np.testing.assert_array_equal(sample_on_grid(d, np.arange(50) * 0.001), 0.0)


def test_unmatched_batch_instances_are_independent_and_partially_resettable():
    seeds = (10, 11, 12)
    d = UniformUnmatchedDisturbance()
    d.reset([np.random.default_rng(s) for s in seeds])
    times = np.arange(25) * 0.001
    batch = sample_on_grid(d, times, n=3)
    for i, seed in enumerate(seeds):
        alone = UniformUnmatchedDisturbance()
        alone.reset([np.random.default_rng(seed)])
        np.testing.assert_array_equal(batch[:, i], sample_on_grid(alone, times)[:, 0])

    # Restart instance 1 only (mask or index list): it replays its stream from t = 0,
    # while instance 0 keeps its current cell.
    for indices in ([False, True, False], [1]):
        before = d.sample(np.full(3, times[-1])).copy()
        rngs = [np.random.default_rng(s) for s in seeds]
        d.reset(rngs, indices)
        now = d.sample(np.array([times[-1], 0.0, times[-1]]))
        np.testing.assert_array_equal(now[0], before[0])
        np.testing.assert_array_equal(now[1], batch[0, 1])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"amplitude": -0.1}, "amplitude"),
        ({"amplitude": float("nan")}, "amplitude"),
        ({"period": 0.0}, "period"),
        ({"period": float("inf")}, "period"),
        ({"period": "fast"}, "period"),
        ({"block": 0}, "block"),
        ({"block": 2.5}, "block"),
        ({"block": "many"}, "block"),
    ],
)
def test_unmatched_rejects_bad_parameters_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"UniformUnmatchedDisturbance.{field}"):
        UniformUnmatchedDisturbance(**kwargs)
