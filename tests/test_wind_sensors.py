"""Wind on the payload (Dryden gusts, its physics) and the batched sensor models."""

import math

import gymnasium as gym
import numpy as np
import pytest
from helpers import LARGE_SWING, NO_UNMATCHED, point_positions, simulate_with_work

from crane_gym import TABLE2, physics
from crane_gym.disturbances import DrydenGustWind, NoWind, UniformUnmatchedDisturbance
from crane_gym.envs.dp_crane import DPCraneEnv
from crane_gym.episodes import first_episode_stream
from crane_gym.protocols import Capability, has_capability
from crane_gym.scenarios import Scenario
from crane_gym.sensors import GaussianStateNoise, PerfectSensor, SensorChain, StateDelay


def gust_series(wind, times):
    """Gust ``u_g = w - V`` at each time, one row per time (``(len(times), N)``)."""
    n = len(wind._rngs)
    return np.array([wind.speed(np.full(n, t)) - wind.mean_speed for t in times])


def expected_gusts(wind, rng, cells):
    """The AR(1) recursion written out from the generator ``rng``: the stationary
    draw, then one innovation per grid cell; entry ``k`` is the gust in cell ``k``."""
    u = rng.normal(0.0, wind.sigma)
    out = np.empty(cells)
    for k in range(cells):
        u = wind.phi * u + wind.sigma * math.sqrt(1.0 - wind.phi**2) * rng.normal()
        out[k] = u
    return out


# Dryden gust process ----------------------------------------------------------------
def test_gust_parameters_follow_the_documented_formulas():
    w = DrydenGustWind(mean_speed=8.0, intensity=0.15, length_scale=40.0, period=0.02)
    assert w.sigma == pytest.approx(0.15 * 8.0)
    assert w.phi == pytest.approx(math.exp(-0.02 * 8.0 / 40.0))
    assert w.drag_gain == pytest.approx(0.5 * 1.225 * 1.2 * 0.5)


def test_gust_is_stationary_with_sigma_and_ar1_autocorrelation():
    """One long seeded run: mean 0, std ``intensity * V``, autocorrelation ``phi^k``.

    A short length scale (correlation time L/V = 0.1 s) gives ~3000 correlation
    times in 600 s; tolerances are 5 standard errors of the AR(1) estimators.
    """
    wind = DrydenGustWind(mean_speed=5.0, intensity=0.2, length_scale=0.5, period=0.01)
    wind.reset([np.random.default_rng(2024)])
    n = 60_000
    g = np.array([wind.speed(k * wind.period)[0] for k in range(n)]) - wind.mean_speed
    sigma, phi = wind.sigma, wind.phi
    assert sigma == pytest.approx(1.0)
    se_mean = sigma * math.sqrt((1 + phi) / (1 - phi) / n)
    se_std = sigma * math.sqrt((1 + phi**2) / (1 - phi**2) / (2 * n))
    assert abs(g.mean()) < 5 * se_mean
    assert abs(g.std() - sigma) < 5 * se_std
    x = g - g.mean()
    for lag in (1, 5, 20):
        acf = np.dot(x[:-lag], x[lag:]) / np.dot(x, x)
        # Bartlett's formula for an AR(1) process.
        var = (1 + phi**2) * (1 - phi ** (2 * lag)) / (1 - phi**2) - 2 * lag * phi ** (2 * lag)
        assert abs(acf - phi**lag) < 5 * math.sqrt(var / n), (lag, acf, phi**lag)


def test_default_gust_law_over_many_instances():
    """Defaults (5 m/s, 20 %, L = 20 m): each instance starts in the stationary law,
    the correlation over 5 s is ``exp(-5 V / L)`` and the mean drag force is
    ``0.5 rho C_d A (V^2 + sigma^2)`` (the wind never reverses at 5 sigma)."""
    n = 2000
    wind = DrydenGustWind()
    wind.reset([np.random.default_rng(s) for s in range(n)])
    start = wind.speed(np.zeros(n)) - wind.mean_speed
    force_start = wind.drag_gain * (start + wind.mean_speed) ** 2
    later = wind.speed(np.full(n, 5.0)) - wind.mean_speed
    sigma = wind.sigma
    assert sigma == pytest.approx(1.0)
    for g in (start, later):
        assert abs(g.mean()) < 5 * sigma / math.sqrt(n)
        assert abs(g.std() - sigma) < 5 * sigma / math.sqrt(2 * n)
    rho = np.corrcoef(start, later)[0, 1]
    expected = math.exp(-5.0 * 5.0 / 20.0)
    assert abs(rho - expected) < 5 * (1 - expected**2) / math.sqrt(n)
    mean_force = wind.drag_gain * (wind.mean_speed**2 + sigma**2)
    assert mean_force == pytest.approx(9.555, abs=1e-9)  # the value in the docstring
    se_force = force_start.std() / math.sqrt(n)
    assert abs(force_start.mean() - mean_force) < 5 * se_force


@pytest.mark.parametrize("dt", [0.001, 0.0005, 0.01, 0.03])
def test_gust_does_not_depend_on_how_often_it_is_sampled(dt):
    """Cell ``k`` holds the ``k``-th AR(1) value whatever the sampling times:
    finer, equal and coarser than the grid (skipped cells still draw)."""
    wind = DrydenGustWind(period=0.01)
    seed, cells = 7, 120
    wind.reset([np.random.default_rng(seed)])
    expected = expected_gusts(wind, np.random.default_rng(seed), cells)
    steps = np.arange(int(round(cells * wind.period / dt)))
    got = gust_series(wind, steps * dt)[:, 0]
    cell = np.floor(steps * dt / wind.period + 1e-9).astype(int)
    np.testing.assert_allclose(got, expected[cell], rtol=0, atol=1e-12)


def test_gust_is_held_within_a_cell():
    wind = DrydenGustWind(period=0.01)
    wind.reset([np.random.default_rng(3)])
    g = gust_series(wind, np.arange(30) * 0.001)[:, 0]
    for first in (0, 10, 20):
        assert np.all(g[first : first + 10] == g[first])
    assert g[0] != g[10] != g[20]


def test_gust_instances_are_independent_and_match_single_runs():
    seeds = (10, 11, 12)
    times = np.arange(400) * 0.01
    wind = DrydenGustWind(length_scale=1.0)
    wind.reset([np.random.default_rng(s) for s in seeds])
    batch = gust_series(wind, times)
    for i, seed in enumerate(seeds):
        alone = DrydenGustWind(length_scale=1.0)
        alone.reset([np.random.default_rng(seed)])
        np.testing.assert_array_equal(batch[:, i], gust_series(alone, times)[:, 0])
    assert not np.array_equal(batch[:, 0], batch[:, 1])
    # Long uncorrelated runs: cross-correlation ~ N(0, ~(1+phi^2)/(1-phi^2)/n).
    wind = DrydenGustWind(length_scale=0.5)
    wind.reset([np.random.default_rng(s) for s in (100, 101)])
    pair = gust_series(wind, np.arange(20_000) * 0.01)
    phi = wind.phi
    se = math.sqrt((1 + phi**2) / (1 - phi**2) / len(pair))
    assert abs(np.corrcoef(pair.T)[0, 1]) < 5 * se


def test_gust_reset_with_same_seed_reproduces_and_masks_restart_one_instance():
    times = np.arange(50) * 0.003
    wind = DrydenGustWind()
    wind.reset([np.random.default_rng(s) for s in (1, 2, 3)])
    first = gust_series(wind, times)
    wind.reset([np.random.default_rng(s) for s in (1, 2, 3)])
    np.testing.assert_array_equal(gust_series(wind, times), first)

    for indices in ([False, True, False], [1]):
        before = wind.speed(np.full(3, times[-1]))
        wind.reset([np.random.default_rng(s) for s in (1, 2, 3)], indices)
        now = wind.speed(np.array([times[-1], 0.0, times[-1]]))
        assert now[0] == before[0] and now[2] == before[2]
        assert now[1] - wind.mean_speed == first[0, 1]  # instance 1 replays from t = 0


def test_wind_force_is_drag_of_the_wind_speed_and_a_float_time_serves_a_batch():
    wind = DrydenGustWind(mean_speed=-4.0, intensity=0.1)  # wind blowing towards -x
    wind.reset([np.random.default_rng(s) for s in range(4)])
    t = 0.25
    w = wind.speed(np.full(4, t))
    np.testing.assert_array_equal(wind.sample(np.full(4, t)), wind.drag_gain * w * np.abs(w))
    assert np.all(wind.sample(np.full(4, t)) < 0)
    np.testing.assert_array_equal(wind.sample(t), wind.sample(np.full(4, t)))


def test_grid_processes_accept_one_float_time_for_a_batch():
    """``sample(t)`` with a float ``t`` for ``N > 1`` instances broadcasts the time."""
    d = UniformUnmatchedDisturbance()
    d.reset([np.random.default_rng(s) for s in range(3)])
    float_time = d.sample(0.013)
    d.reset([np.random.default_rng(s) for s in range(3)])
    np.testing.assert_array_equal(float_time, d.sample(np.full(3, 0.013)))


def test_zero_intensity_is_a_steady_wind_and_nowind_is_zero():
    wind = DrydenGustWind(mean_speed=3.0, intensity=0.0)
    wind.reset([np.random.default_rng(0)])
    np.testing.assert_array_equal(gust_series(wind, np.arange(20) * 0.01), 0.0)
    none = NoWind()
    none.reset([np.random.default_rng(0)] * 2)
    np.testing.assert_array_equal(none.sample(np.zeros(2)), np.zeros(2))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"mean_speed": float("nan")}, "mean_speed"),
        ({"mean_speed": "breezy"}, "mean_speed"),
        ({"intensity": -0.1}, "intensity"),
        ({"length_scale": 0.0}, "length_scale"),
        ({"air_density": -1.0}, "air_density"),
        ({"drag_coefficient": float("inf")}, "drag_coefficient"),
        ({"area": 0.0}, "area"),
        ({"period": 0.0}, "period"),
    ],
)
def test_wind_rejects_bad_parameters_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"DrydenGustWind.{field}"):
        DrydenGustWind(**kwargs)


# Wind physics ------------------------------------------------------------------------
def payload_x(p, q):
    return point_positions(p, q)[2][0]


def test_payload_force_enters_as_the_payload_jacobian_transpose():
    """Generalised wind force ``M (q''_F - q''_0)`` equals ``F_w d(payload x)/dq``
    (a central difference of the independent geometry), and its power is
    ``F_w d(payload x)/dt``."""
    p = TABLE2
    c = physics.coefficients(p, friction=True)
    rng = np.random.default_rng(11)
    h = 1e-6
    for _ in range(10):
        x, v, th, wh, tp, wp = state = tuple(
            float(s) for s in rng.uniform([-1, -1, -1.2, -2, -1.2, -2], [3, 1, 1.2, 2, 1.2, 2])
        )
        F = float(rng.uniform(-30, 30))
        q = np.array([x, th, tp])
        grad = np.array(
            [(payload_x(p, q + h * e) - payload_x(p, q - h * e)) / (2 * h) for e in np.eye(3)]
        )
        with_wind = physics.derivatives(math, c, state, 10.0, 1.0, NO_UNMATCHED, F)
        without = physics.derivatives(math, c, state, 10.0, 1.0, NO_UNMATCHED)
        a, b, cc, d, e, f = physics.mass_matrix_entries(math, c, th, tp)
        M = np.array([[a, b, cc], [b, d, e], [cc, e, f]])
        generalised = M @ (np.array(with_wind[1::2]) - np.array(without[1::2]))
        np.testing.assert_allclose(generalised, F * grad, rtol=1e-8, atol=1e-8)
        qdot = np.array([v, wh, wp])
        extra_power = physics.mechanical_power(
            math, c, state, 10.0, 1.0, NO_UNMATCHED, F
        ) - physics.mechanical_power(math, c, state, 10.0, 1.0, NO_UNMATCHED)
        speed = (payload_x(p, q + h * qdot) - payload_x(p, q - h * qdot)) / (2 * h)
        assert extra_power == pytest.approx(F * speed, rel=1e-8, abs=1e-9)


@pytest.mark.parametrize("wind_force", [5.0, -20.0, 60.0])
def test_constant_wind_static_equilibrium_matches_statics(wind_force):
    """A horizontal force ``F`` on the payload, cart held by ``-F``: statics gives
    ``tan th_h = F / ((m_h + m_p) g)`` (the upper rope carries both weights) and
    ``tan th_p = F / (m_p g)``. There every acceleration must vanish, and only there."""
    p = TABLE2
    c = physics.coefficients(p, friction=True)
    th = math.atan(wind_force / ((p.m_h + p.m_p) * p.g))
    tp = math.atan(wind_force / (p.m_p * p.g))
    state = (0.7, 0.0, th, 0.0, tp, 0.0)
    acc = physics.derivatives(math, c, state, -wind_force, 0.0, NO_UNMATCHED, wind_force)[1::2]
    np.testing.assert_allclose(acc, 0.0, atol=1e-12)
    off = (0.7, 0.0, th * 0.9, 0.0, tp, 0.0)
    acc_off = physics.derivatives(math, c, off, -wind_force, 0.0, NO_UNMATCHED, wind_force)
    assert abs(acc_off[3]) > 1e-3  # a wrong angle is not an equilibrium


def gusty_work_run(dt, relative):
    """``simulate_with_work`` for 2 s of friction, a held cart force, the unmatched grid
    and Dryden gusts: a held force, or with ``relative`` drag on the relative air speed."""
    c = physics.coefficients(TABLE2, friction=True)
    wind = DrydenGustWind(mean_speed=5.0, intensity=0.3, length_scale=2.0, relative=relative)
    wind.reset([np.random.default_rng(5)])
    grid = UniformUnmatchedDisturbance()
    grid.reset([np.random.default_rng(6)])
    wind_of_time = wind.speed if relative else wind.sample
    return simulate_with_work(
        c,
        LARGE_SWING,
        dt,
        int(round(2.0 / dt)),
        lambda t: 40.0 * math.sin(2.0 * 0.01 * math.floor(t / 0.01 + 1e-9)),
        wind_of_time=lambda t: float(wind_of_time(t)[0]),
        unmatched_of_time=lambda t: tuple(grid.sample(t)[0].tolist()),
        drag_gain=wind.drag_gain if relative else None,
    )


@pytest.mark.parametrize("relative", [False, True])
def test_work_energy_balance_with_gusty_wind_on(relative):
    coarse, scale, _ = gusty_work_run(2e-3, relative)
    fine, _, _ = gusty_work_run(1e-3, relative)
    assert fine / scale <= 1e-10  # a missing wind-power term would give ~1e-2
    assert 16 / 1.3 <= coarse / fine <= 16 * 1.3  # RK4's O(dt^4)


def test_relative_drag_changes_the_gusty_run():
    """Guards the balance above: the two wind forms give measurably different energies."""
    _, scale, relative = gusty_work_run(2e-3, True)
    _, _, held_force = gusty_work_run(2e-3, False)
    assert np.abs(relative - held_force).max() / scale > 1e-4


def test_work_energy_would_fail_without_the_wind_power_term():
    """Guards the test above: the balance computed without the payload force's power
    misses by far more than the tolerance."""
    c = physics.coefficients(TABLE2, friction=True)
    dt, steps = 1e-3, 1000
    _, scale, energies = simulate_with_work(c, LARGE_SWING, dt, steps, lambda t: 0.0, lambda t: 9.0)
    _, _, no_wind = simulate_with_work(c, LARGE_SWING, dt, steps, lambda t: 0.0)
    assert np.abs(energies - no_wind).max() / scale > 1e-4


# Drag on the relative air speed --------------------------------------------------------
#: The drag gain of DrydenGustWind's documented defaults, 0.5 rho C_d A.
DEFAULT_DRAG_GAIN = 0.5 * 1.225 * 1.2 * 0.5
#: A swing of hook and payload that starts at rest otherwise.
SWING = (0.0, 0.0, 0.1, 0.0, 0.2, 0.0)


def payload_speed(p, state, h=1e-6):
    """Horizontal payload velocity by a central difference of the geometry."""
    x, v, th, wh, tp, wp = state
    q, qdot = np.array([x, th, tp]), np.array([v, wh, wp])
    return (payload_x(p, q + h * qdot) - payload_x(p, q - h * qdot)) / (2 * h)


def rk4_stage_states(c, state, u, dt, **wind):
    """The four states at which one RK4 step evaluates the derivatives."""
    k1 = physics.derivatives(math, c, state, u, 0.0, NO_UNMATCHED, **wind)
    s2 = tuple(s + 0.5 * dt * k for s, k in zip(state, k1))
    k2 = physics.derivatives(math, c, s2, u, 0.0, NO_UNMATCHED, **wind)
    s3 = tuple(s + 0.5 * dt * k for s, k in zip(state, k2))
    k3 = physics.derivatives(math, c, s3, u, 0.0, NO_UNMATCHED, **wind)
    return state, s2, s3, tuple(s + dt * k for s, k in zip(state, k3))


def random_swing(rng):
    return tuple(
        float(s) for s in rng.uniform([-1, -2, -1.2, -3, -1.2, -3], [3, 2, 1.2, 3, 1.2, 3])
    )


def test_relative_drag_is_the_drag_of_the_independent_payload_velocity():
    """With a held air speed ``w`` the payload force is ``k (w - v_p) |w - v_p|``,
    ``v_p`` the payload's horizontal velocity from the geometry; it enters as the
    payload Jacobian transpose and does work at ``v_p``."""
    p = TABLE2
    c = physics.coefficients(p, friction=True)
    rng = np.random.default_rng(21)
    h = 1e-6
    for _ in range(20):
        state = random_swing(rng)
        w, k = float(rng.uniform(-8, 8)), float(rng.uniform(0.1, 1.0))
        vp = payload_speed(p, state)
        F = k * (w - vp) * abs(w - vp)
        assert physics.relative_drag(math, c, state, w, k) == pytest.approx(F, rel=1e-8, abs=1e-9)
        air = {"air_speed": w, "drag_gain": k}
        with_drag = physics.derivatives(math, c, state, 10.0, 1.0, NO_UNMATCHED, **air)
        without = physics.derivatives(math, c, state, 10.0, 1.0, NO_UNMATCHED)
        q = np.array(state[0::2])
        grad = np.array(
            [(payload_x(p, q + h * e) - payload_x(p, q - h * e)) / (2 * h) for e in np.eye(3)]
        )
        a, b, cc, d, e, f = physics.mass_matrix_entries(math, c, state[2], state[4])
        M = np.array([[a, b, cc], [b, d, e], [cc, e, f]])
        generalised = M @ (np.array(with_drag[1::2]) - np.array(without[1::2]))
        np.testing.assert_allclose(generalised, F * grad, rtol=1e-7, atol=1e-8)
        power = physics.mechanical_power(math, c, state, 10.0, 1.0, NO_UNMATCHED, **air)
        baseline = physics.mechanical_power(math, c, state, 10.0, 1.0, NO_UNMATCHED)
        assert power - baseline == pytest.approx(F * vp, rel=1e-7, abs=1e-9)


def test_relative_drag_takes_one_wind_form():
    c = physics.coefficients(TABLE2)
    both = {"payload_force": 1.0, "air_speed": 5.0, "drag_gain": 0.3}
    with pytest.raises(ValueError, match="not both"):
        physics.rk4_step(math, c, SWING, 0.0, 1e-3, 0.0, None, NO_UNMATCHED, **both)
    with pytest.raises(ValueError, match="not both"):
        physics.mechanical_power(math, c, SWING, 0.0, 0.0, NO_UNMATCHED, **both)


def test_still_air_drag_never_does_positive_work_at_any_rk4_stage():
    """Zero wind (``mean_speed=0``, ``intensity=0``): the drag power ``F v_p`` is
    ``-k |v_p|^3`` at every stage state of a step, so drag only ever removes energy."""
    wind = DrydenGustWind(mean_speed=0.0, intensity=0.0)
    wind.reset([np.random.default_rng(0)])
    air = {"air_speed": float(wind.speed(0.0)[0]), "drag_gain": wind.drag_gain}
    assert air["air_speed"] == 0.0
    c = physics.coefficients(TABLE2, friction=True)
    rng = np.random.default_rng(22)
    checked = 0
    for _ in range(200):
        u = float(rng.uniform(-250, 250))
        for stage in rk4_stage_states(c, random_swing(rng), u, 0.01, **air):
            vp = physics.payload_velocity(math, c, stage)
            drag_power = physics.relative_drag(math, c, stage, **air) * vp
            assert drag_power <= 0.0
            assert drag_power == pytest.approx(-wind.drag_gain * abs(vp) ** 3, rel=1e-12)
            total = physics.mechanical_power(math, c, stage, u, 0.0, NO_UNMATCHED, **air)
            baseline = physics.mechanical_power(math, c, stage, u, 0.0, NO_UNMATCHED)
            assert total - baseline <= 1e-12 * (abs(baseline) + 1.0)
            checked += abs(vp) > 0.1
    assert checked > 500  # most stages move the payload: the bound is not vacuous


def free_swing(wind, steps=600, initial=SWING):
    """The energies and states of an undriven, frictionless crane under ``wind``,
    one per 10 ms step (``DPCraneNominal-v0``, zero action)."""
    env = gym.make("DPCraneNominal-v0", wind=wind).unwrapped
    _, info = env.reset(seed=0, options={"initial_state": initial})
    states = [info["state"]]
    for _ in range(steps):
        *_, terminated, truncated, info = env.step(np.zeros(1, np.float32))
        assert not (terminated or truncated)
        states.append(info["state"])
    energies = np.array([physics.energy(math, env.coefs, s) for s in states])
    return energies, np.array(states)


def test_still_air_drag_decays_a_free_swing_and_the_ablation_does_not():
    energies, _ = free_swing(DrydenGustWind(mean_speed=0.0, intensity=0.0))
    E0 = energies[0]
    assert np.diff(energies).max() <= 1e-12 * E0  # never gains energy (to rounding)
    assert energies[-1] < 0.97 * E0  # loses a measurable part in 6 s (measured: 6 %)
    ablation, _ = free_swing(DrydenGustWind(mean_speed=0.0, intensity=0.0, relative=False))
    assert np.abs(ablation - E0).max() <= 1e-9 * E0  # zero force: energy conserved


def test_relative_drag_damps_the_swing_faster_than_the_absolute_ablation():
    """The same steady 5 m/s wind: the drag on the relative speed damps the payload
    sway (its rate amplitude shrinks within 6 s: measured to a third); the held
    absolute-speed force only shifts the equilibrium (measured: 93 % left)."""

    def sway_rate_amplitudes(relative):
        _, states = free_swing(DrydenGustWind(mean_speed=5.0, intensity=0.0, relative=relative))
        rate = states[:, 5]
        return np.abs(rate[:100]).max(), np.abs(rate[-100:]).max()

    first, last = sway_rate_amplitudes(True)
    first_ablation, last_ablation = sway_rate_amplitudes(False)
    assert last < 0.5 * first
    assert last_ablation > 0.8 * first_ablation
    assert last < 0.5 * last_ablation


def test_absolute_ablation_reproduces_the_held_force_trajectory_exactly():
    """``relative=False`` is the earlier form: the force ``k w |w|`` of the wind speed,
    held over each substep. Rebuilt here from the documented defaults, the AR(1) gust
    of the wind's episode stream and ``physics.rk4_step``: the env's states are equal."""
    env = gym.make("DPCraneNominal-v0", wind=DrydenGustWind(relative=False)).unwrapped
    _, info = env.reset(seed=3, options={"initial_state": LARGE_SWING})
    steps, dt = 50, env.dt
    gusts = expected_gusts(env.wind, first_episode_stream(3, "wind"), steps)
    state = tuple(LARGE_SWING)
    for step in range(steps):
        *_, info = env.step(np.zeros(1, np.float32))
        for substep in range(10 * step, 10 * step + 10):
            w = 5.0 + gusts[substep // 10]  # period 10 ms, dt 1 ms
            force = DEFAULT_DRAG_GAIN * w * abs(w)
            state = physics.rk4_step(
                math, env.coefs, state, 0.0, dt, substep * dt, None, NO_UNMATCHED, force
            )
        assert info["state"].tolist() == list(state), step
        assert info["disturbance"]["wind"] == force


class HeldForceWind:
    """A user's wind with only the protocol's ``reset``/``sample``: a force."""

    def __init__(self, **kwargs):
        self.inner = DrydenGustWind(**kwargs)

    def reset(self, rngs, indices=None):
        self.inner.reset(rngs, indices)

    def sample(self, t):
        return self.inner.sample(t)


class AirSpeedWind(HeldForceWind):
    """A user's wind that declares the air-speed capability."""

    capabilities = frozenset({Capability.AIR_SPEED})

    def speed(self, t):
        return self.inner.speed(t)

    @property
    def drag_gain(self):
        return self.inner.drag_gain


def test_relative_switch_is_declared_as_the_air_speed_capability():
    assert has_capability(DrydenGustWind(), Capability.AIR_SPEED)
    assert DrydenGustWind().relative is True
    ablation = DrydenGustWind(relative=False)
    assert not has_capability(ablation, Capability.AIR_SPEED)
    assert has_capability(ablation, Capability.CELL_CONSTANT)
    assert "relative=False" in repr(ablation)
    for bad in (1, "yes", None):
        with pytest.raises(ValueError, match=r"DrydenGustWind\.relative"):
            DrydenGustWind(relative=bad)


def test_envs_pick_the_wind_form_by_the_capability():
    """A wind without ``AIR_SPEED`` is a held force (``sample``); one with it is the
    relative drag of its ``speed``; a scenario's ``wind`` dict passes ``relative``."""

    def states(wind=None, scenario="default"):
        env = DPCraneEnv(wind=wind, scenario=scenario, perturbed=False)
        _, info = env.reset(seed=4, options={"initial_state": SWING})
        out = []
        for a in np.sin(np.arange(40) * 0.3):
            *_, info = env.step(np.array([a], np.float32))
            out.append(info["state"])
        return np.array(out)

    relative = states(DrydenGustWind())
    absolute = states(DrydenGustWind(relative=False))
    assert not np.array_equal(relative, absolute)
    np.testing.assert_array_equal(states(HeldForceWind()), absolute)
    np.testing.assert_array_equal(states(AirSpeedWind()), relative)
    np.testing.assert_array_equal(states(scenario="wind"), relative)
    ablation = Scenario("wind-ablation", "absolute-speed drag", wind={"relative": False})
    np.testing.assert_array_equal(states(scenario=ablation), absolute)
    with pytest.raises(ValueError, match="relative"):
        Scenario("bad", "bad wind", wind={"relative": "no"})


# Sensors -----------------------------------------------------------------------------
def state_sequence(n, count, seed=0):
    return np.random.default_rng(seed).normal(size=(count, n, 6))


def test_perfect_sensor_is_the_identity():
    s = state_sequence(2, 1)[0]
    sensor = PerfectSensor()
    sensor.reset(None, s)
    np.testing.assert_array_equal(sensor.measure(s), s)


@pytest.mark.parametrize("k", [0, 1, 5])
def test_state_delay_is_exactly_k_calls(k):
    seq = state_sequence(3, 20)
    initial = np.full((3, 6), 9.0)
    delay = StateDelay(k)
    delay.reset(None, initial)
    for j, s in enumerate(seq):
        want = seq[j - k] if j >= k else initial
        np.testing.assert_array_equal(delay.measure(s), want)


@pytest.mark.parametrize("indices", [[False, True, False], [1], np.array([1])])
def test_state_delay_partial_reset_restarts_only_the_masked_instance(indices):
    k = 3
    seq = state_sequence(3, 12)
    delay = StateDelay(k)
    delay.reset(None, seq[0])
    for s in seq[:6]:
        delay.measure(s)
    fresh = np.full((3, 6), -4.0)
    delay.reset(None, fresh, indices)
    for j in range(6, 12):
        out = delay.measure(seq[j])
        np.testing.assert_array_equal(out[[0, 2]], seq[j - k][[0, 2]])
        want = fresh[1] if j - k < 6 else seq[j - k][1]
        np.testing.assert_array_equal(out[1], want)


def test_gaussian_noise_statistics_per_channel():
    std = np.array([1e-3, 5e-3, 2e-3, 0.0, 1e-2, 5e-3])
    noise = GaussianStateNoise(std)
    n, calls = 4, 5000
    noise.reset([np.random.default_rng(s) for s in range(n)], np.zeros((n, 6)))
    state = np.arange(n * 6, dtype=float).reshape(n, 6)
    err = np.array([noise.measure(state) - state for _ in range(calls)]).reshape(-1, 6)
    m = len(err)
    np.testing.assert_array_equal(err[:, 3], 0.0)  # zero std: exact channel
    live = std > 0
    assert np.all(np.abs(err[:, live].mean(0)) < 5 * std[live] / math.sqrt(m))
    assert np.all(np.abs(err[:, live].std(0) / std[live] - 1) < 5 / math.sqrt(2 * m))
    corr = np.corrcoef(err[:, live].T)
    assert np.abs(corr - np.eye(live.sum())).max() < 5 / math.sqrt(m)


def test_gaussian_noise_is_seeded_per_instance_and_partially_resettable():
    std = GaussianStateNoise.DEFAULT_STD
    state = np.zeros((3, 6))

    def run(sensor, calls=5):
        return np.array([sensor.measure(state) for _ in range(calls)])

    a = GaussianStateNoise()
    a.reset([np.random.default_rng(s) for s in (1, 2, 3)], state)
    first = run(a)
    for i, seed in enumerate((1, 2, 3)):  # instance i is its own generator's stream
        rng = np.random.default_rng(seed)
        want = np.array([rng.standard_normal(6) * std for _ in range(5)])
        np.testing.assert_array_equal(first[:, i], want)
    for indices in ([True, False, False], [0]):
        a.reset([np.random.default_rng(s) for s in (1, 2, 3)], state, indices)
        again = run(a)
        np.testing.assert_array_equal(again[:, 0], first[:, 0])  # restarted
        assert not np.array_equal(again[:, 1], first[:, 1])  # continued


def test_chain_order_matters_delay_then_noise_vs_noise_then_delay():
    """Delay-then-noise measures ``s[j-k] + n[j]`` (fresh noise every call);
    noise-then-delay measures ``s[j-k] + n[j-k]`` and the exact initial state first."""
    k, std, seed = 2, np.full(6, 0.1), 4
    seq = state_sequence(1, 10)
    initial = seq[0]
    rng = np.random.default_rng(seed)
    draws = np.array([rng.standard_normal(6) * std for _ in range(len(seq))])[:, None]

    def chain(*models):
        c = SensorChain(*models)
        c.reset([np.random.default_rng(seed)], initial)
        return np.array([c.measure(s) for s in seq])

    delay_noise = chain(StateDelay(k), GaussianStateNoise(std))
    noise_delay = chain(GaussianStateNoise(std), StateDelay(k))
    for j in range(len(seq)):
        delayed = seq[j - k] if j >= k else initial
        np.testing.assert_allclose(delay_noise[j], delayed + draws[j], rtol=0, atol=1e-15)
        want = seq[j - k] + draws[j - k] if j >= k else initial
        np.testing.assert_allclose(noise_delay[j], want, rtol=0, atol=1e-15)


def test_chain_partial_reset_restarts_every_model_for_the_masked_instance_only():
    k, std, seeds = 2, np.full(6, 0.1), (20, 21)
    seq = state_sequence(2, 8)

    def fresh_chain():
        c = SensorChain(StateDelay(k), GaussianStateNoise(std))
        c.reset([np.random.default_rng(s) for s in seeds], seq[0])
        return c

    reference = fresh_chain()
    expected = np.array([reference.measure(s) for s in seq])
    chain = fresh_chain()
    for s in seq[:5]:
        chain.measure(s)
    chain.reset([np.random.default_rng(s) for s in seeds], seq[0], [False, True])
    got = np.array([chain.measure(s) for s in seq[5:8]])
    restarted = fresh_chain()
    want_restarted = np.array([restarted.measure(s) for s in seq[5:8]])
    # Instance 0 goes on as if nothing happened; instance 1 starts over (held initial
    # state in its delay line, the first draws of its new generator).
    np.testing.assert_array_equal(got[:, 0], expected[5:8, 0])
    np.testing.assert_array_equal(got[:, 1], want_restarted[:, 1])
    assert not np.array_equal(got[:, 1], expected[5:8, 1])


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: GaussianStateNoise([1e-3] * 5), "GaussianStateNoise.std"),
        (lambda: GaussianStateNoise([1e-3] * 5 + [-1.0]), r"GaussianStateNoise.std\[5\]"),
        (lambda: GaussianStateNoise([1e-3] * 5 + [float("nan")]), r"std\[5\]"),
        (lambda: StateDelay(-1), "StateDelay.substeps"),
        (lambda: StateDelay(2.5), "StateDelay.substeps"),
        (lambda: StateDelay(float("nan")), "StateDelay.substeps"),
        (lambda: StateDelay(True), "StateDelay.substeps"),
        (lambda: SensorChain(StateDelay(1), "noise"), r"SensorChain.models\[1\]"),
    ],
)
def test_sensors_reject_bad_arguments_naming_the_field(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_sensor_reset_rejects_out_of_range_indices_and_unreset_noise():
    delay = StateDelay(1)
    delay.reset(None, np.zeros((2, 6)))
    with pytest.raises(ValueError, match="indices"):
        delay.reset(None, np.zeros((2, 6)), [5])
    with pytest.raises(ValueError, match="mask"):
        delay.reset(None, np.zeros((2, 6)), [True, False, True])
    with pytest.raises(ValueError, match="reset"):
        GaussianStateNoise().measure(np.zeros((2, 6)))
