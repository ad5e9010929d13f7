"""The equations of motion in ``crane_gym.physics``, checked against physics itself.

Every check here is independent of the code under test where it can be: the
reference model is assembled from the ERRATA geometry (cart at ``x``, hook at
``(x + L1 sin th, -L1 cos th)``, payload a further ``(L2 sin tp, -L2 cos tp)``),
and the integrator is judged by invariants (energy, momentum, work) and by its
convergence order, not by comparison with stored numbers.
"""

import math

import numpy as np
import pytest
from helpers import LARGE_SWING, point_positions

from crane_gym import TABLE2, CraneParams, physics
from crane_gym.disturbances import PaperMatchedDisturbance, UniformUnmatchedDisturbance

NO_UNMATCHED = (0.0, 0.0, 0.0)


# Independent reference model -----------------------------------------------------
def point_jacobians(p: CraneParams, th, tp):
    """Jacobians d(position)/d(x, th, tp) of cart, hook and payload (2x3 each)."""
    cart = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    hook = np.array([[1.0, p.L1 * math.cos(th), 0.0], [0.0, p.L1 * math.sin(th), 0.0]])
    payload = hook + np.array([[0.0, 0.0, p.L2 * math.cos(tp)], [0.0, 0.0, p.L2 * math.sin(tp)]])
    return cart, hook, payload


def convective_accelerations(p: CraneParams, th, wh, tp, wp):
    """``(dJ/dt) q'`` of cart, hook and payload: the acceleration at ``q'' = 0``."""
    hook = np.array([-p.L1 * math.sin(th) * wh**2, p.L1 * math.cos(th) * wh**2])
    payload = hook + np.array([-p.L2 * math.sin(tp) * wp**2, p.L2 * math.cos(tp) * wp**2])
    return np.zeros(2), hook, payload


def eq7_friction(p: CraneParams, v):
    return (
        p.alpha1 * (math.tanh(p.beta1 * v) - math.tanh(p.beta2 * v))
        + p.alpha2 * math.tanh(p.beta3 * v)
        + p.alpha3 * v
    )


def reference_model(p: CraneParams, state):
    """``M(q)``, the bias ``C(q, q') q' + G(q)``, kinetic and potential energy, by d'Alembert."""
    x, v, th, wh, tp, wp = state
    masses = (p.m_c, p.m_h, p.m_p)
    jacobians = point_jacobians(p, th, tp)
    convective = convective_accelerations(p, th, wh, tp, wp)
    qdot = np.array([v, wh, wp])
    up = np.array([0.0, 1.0])
    M = sum(m * J.T @ J for m, J in zip(masses, jacobians))
    bias = sum(m * J.T @ (a + p.g * up) for m, J, a in zip(masses, jacobians, convective))
    kinetic = 0.5 * sum(m * np.sum((J @ qdot) ** 2) for m, J in zip(masses, jacobians))
    rest = point_positions(p, (x, 0.0, 0.0))
    now = point_positions(p, (x, th, tp))
    potential = sum(m * p.g * (r1[1] - r0[1]) for m, r0, r1 in zip(masses, rest, now))
    return M, bias, kinetic, potential


def reference_accelerations(p, state, force, d_matched, d_unmatched, payload_force=0.0):
    """Solve ``M q'' = Q - C q' - G`` with numpy, then add the unmatched accelerations.

    ``Q`` is the cart force minus eq. (7) friction plus the matched disturbance, plus
    a horizontal payload force mapped through the payload Jacobian (virtual work).
    """
    M, bias, _, _ = reference_model(p, state)
    Q = np.array([force - eq7_friction(p, state[1]) + d_matched, 0.0, 0.0])
    payload_jacobian = point_jacobians(p, state[2], state[4])[2]
    Q += payload_jacobian.T @ np.array([payload_force, 0.0])
    return np.linalg.solve(M, Q - bias) + np.asarray(d_unmatched)


def random_state(rng, swing=1.3):
    x, v = rng.uniform(-2, 4), rng.uniform(-2, 2)
    th, tp = rng.uniform(-swing, swing, size=2)
    wh, wp = rng.uniform(-3, 3, size=2)
    return (float(x), float(v), float(th), float(wh), float(tp), float(wp))


def random_params(rng):
    """A plant with every field scaled by a random factor in [0.5, 2]."""
    scaled = {k: v * float(rng.uniform(0.5, 2.0)) for k, v in TABLE2.as_dict().items()}
    return CraneParams(**scaled)


# The reference model itself ------------------------------------------------------
def test_reference_geometry_derivatives_match_finite_differences():
    """Guards the hand-written Jacobians/convective terms the checks below rely on."""
    rng = np.random.default_rng(0)
    p, h = TABLE2, 1e-6
    for _ in range(5):
        x, v, th, wh, tp, wp = random_state(rng)
        q, qdot = np.array([x, th, tp]), np.array([v, wh, wp])
        jac = point_jacobians(p, th, tp)
        conv = convective_accelerations(p, th, wh, tp, wp)
        plus, minus, mid = (point_positions(p, q + s * h * qdot) for s in (1, -1, 0))
        for J, a, rp, rm, r0 in zip(jac, conv, plus, minus, mid):
            np.testing.assert_allclose((rp - rm) / (2 * h), J @ qdot, atol=1e-7)
            np.testing.assert_allclose((rp - 2 * r0 + rm) / h**2, a, atol=2e-3)


# Equations of motion ---------------------------------------------------------------
@pytest.mark.parametrize("payload_force", [None, 7.5])
@pytest.mark.parametrize("voltage_input", [False, True])
def test_accelerations_match_independent_mass_matrix_solve(voltage_input, payload_force):
    rng = np.random.default_rng(1)
    for trial in range(40):
        p = TABLE2 if trial < 20 else random_params(rng)
        c = physics.coefficients(p, friction=True, voltage_input=voltage_input)
        state = random_state(rng)
        u = float(rng.uniform(-200, 200))
        d = float(rng.uniform(-5, 5))
        D = tuple(float(z) for z in rng.uniform(-0.1, 0.1, size=3))
        v = state[1]
        force = p.voltage_gain * u - p.back_emf_damping * v if voltage_input else u
        expected = reference_accelerations(p, state, force, d, D, payload_force or 0.0)
        got = physics.derivatives(math, c, state, u, d, D, payload_force)
        assert got[0::2] == state[1::2]  # positions integrate the rates exactly
        np.testing.assert_allclose(
            got[1::2], expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max()
        )


def test_eq9_voltage_equals_force_input():
    """``F_c = K_m/(R r_p) V - K_m K_E/(R r_p^2) v``, written from the raw Table 2 fields."""
    p = TABLE2
    c_volt = physics.coefficients(p, voltage_input=True)
    c_force = physics.coefficients(p)
    rng = np.random.default_rng(2)
    for _ in range(10):
        state = random_state(rng)
        V = float(rng.uniform(-240, 240))
        F = p.K_m / (p.R * p.r_p) * V - p.K_m * p.K_E / (p.R * p.r_p**2) * state[1]
        a_volt = physics.derivatives(math, c_volt, state, V, 1.0, NO_UNMATCHED)
        a_force = physics.derivatives(math, c_force, state, F, 1.0, NO_UNMATCHED)
        np.testing.assert_allclose(a_volt, a_force, rtol=1e-12, atol=1e-12)


def test_energy_matches_independent_kinetic_plus_potential():
    rng = np.random.default_rng(3)
    for trial in range(20):
        p = TABLE2 if trial < 10 else random_params(rng)
        c = physics.coefficients(p)
        state = random_state(rng)
        _, _, kinetic, potential = reference_model(p, state)
        assert physics.energy(math, c, state) == pytest.approx(kinetic + potential, rel=1e-12)


def test_mass_matrix_entries_match_reference():
    rng = np.random.default_rng(4)
    c = physics.coefficients(TABLE2)
    for _ in range(10):
        state = random_state(rng)
        M, _, _, _ = reference_model(TABLE2, state)
        a, b, cc, d, e, f = physics.mass_matrix_entries(math, c, state[2], state[4])
        np.testing.assert_allclose([[a, b, cc], [b, d, e], [cc, e, f]], M, rtol=1e-13)


@pytest.mark.parametrize("xp", [math, np])
def test_control_affine_form_reproduces_derivatives(xp):
    """Paper eq. (2): ``q'' = g(X) + b(X) F`` for the net cart force ``F``."""
    rng = np.random.default_rng(5)
    c = physics.coefficients(TABLE2, friction=True)
    states = [random_state(rng) for _ in range(30)]
    forces = rng.uniform(-250, 250, size=30)
    matched = rng.uniform(-5, 5, size=30)
    if xp is math:
        cases = [(s, float(u), float(d)) for s, u, d in zip(states, forces, matched)]
    else:
        cases = [(physics.state_components(np.array(states)), forces, matched)]
    for state, u, d in cases:
        x, v, th, wh, tp, wp = state
        g1, g2, g3, b1, b2, b3 = physics.control_affine(xp, c, th, wh, tp, wp)
        net = u - physics.friction_force(xp, c, v) + d
        got = physics.derivatives(xp, c, state, u, d, (0.0, 0.0, 0.0))
        for acc, g, b in zip(got[1::2], (g1, g2, g3), (b1, b2, b3)):
            np.testing.assert_allclose(acc, g + b * net, rtol=1e-12, atol=1e-12)


def test_payload_is_not_directly_actuated_at_rest():
    """At rest ``b3 = 0`` (ERRATA item 5) and the cart force swings the hook by ``-b1/L1``."""
    c = physics.coefficients(TABLE2)
    g1, g2, g3, b1, b2, b3 = physics.control_affine(math, c, 0.0, 0.0, 0.0, 0.0)
    assert (g1, g2, g3) == (0.0, 0.0, 0.0)
    assert b1 == pytest.approx(1.0 / TABLE2.m_c, rel=1e-12)
    assert b2 == pytest.approx(-b1 / TABLE2.L1, rel=1e-12)
    assert abs(b3) < 1e-15


def test_mechanical_power_is_the_energy_rate_along_the_flow():
    """``dE/dt = grad E . f(X)`` (central difference along f) equals ``mechanical_power``."""
    rng = np.random.default_rng(6)
    h = 1e-5
    for voltage_input in (False, True):
        c = physics.coefficients(TABLE2, friction=True, voltage_input=voltage_input)
        for _ in range(10):
            state = random_state(rng)
            u, d = float(rng.uniform(-200, 200)), float(rng.uniform(-5, 5))
            D = tuple(float(z) for z in rng.uniform(-0.1, 0.1, size=3))
            wind = float(rng.uniform(-10, 10))  # horizontal force on the payload
            f = physics.derivatives(math, c, state, u, d, D, wind)
            ahead = tuple(s + h * k for s, k in zip(state, f))
            behind = tuple(s - h * k for s, k in zip(state, f))
            rate = (physics.energy(math, c, ahead) - physics.energy(math, c, behind)) / (2 * h)
            power = physics.mechanical_power(math, c, state, u, d, D, wind)
            # O(h^2) truncation plus eps*E/h rounding: ~1e-9 of the energy scale.
            scale = abs(physics.energy(math, c, state)) + abs(power)
            assert power == pytest.approx(rate, abs=1e-7 * scale)


def test_friction_is_odd_and_opposes_velocity():
    c = physics.coefficients(TABLE2, friction=True)
    v = np.concatenate([np.geomspace(1e-6, 5.0, 200), [0.02, 0.1, 1.0]])
    f = physics.friction_force(np, c, v)
    np.testing.assert_array_equal(physics.friction_force(np, c, -v), -f)
    assert np.all(f > 0)
    assert physics.friction_force(math, c, 0.0) == 0.0
    expected = [eq7_friction(TABLE2, float(s)) for s in v]
    np.testing.assert_allclose(f, expected, rtol=1e-14)
    off = physics.coefficients(TABLE2, friction=False)
    np.testing.assert_array_equal(physics.friction_force(np, off, v), 0.0)


# Integrator: invariants -------------------------------------------------------------
def horizontal_momentum(c, state):
    x, v, th, wh, tp, wp = state
    return c.M_chp * v + c.M_hp_L1 * math.cos(th) * wh + c.mp_L2 * math.cos(tp) * wp


def test_energy_and_momentum_conserved_without_friction_force_or_disturbance():
    """10 s at dt = 1 ms from a large swing: RK4's O(dt^4) energy error stays below 1e-9."""
    c = physics.coefficients(TABLE2, friction=False)
    dt, state = 1e-3, LARGE_SWING
    E0, p0 = physics.energy(math, c, state), horizontal_momentum(c, state)
    energy_drift = momentum_drift = 0.0
    max_swing = 0.0
    for k in range(10_000):
        state = physics.rk4_step(math, c, state, 0.0, dt, k * dt, None, NO_UNMATCHED)
        energy_drift = max(energy_drift, abs(physics.energy(math, c, state) - E0))
        momentum_drift = max(momentum_drift, abs(horizontal_momentum(c, state) - p0))
        max_swing = max(max_swing, abs(state[2]), abs(state[4]))
    assert max_swing > 1.0  # the test really ran through large angles
    assert energy_drift / E0 <= 1e-9
    # The cart row has no gravity term, so horizontal momentum is conserved too.
    assert momentum_drift <= 1e-9 * abs(p0)


def simulate_work_energy(dt, *, matched, unmatched, voltage_input, seed=0, duration=3.0):
    """Run RK4 and integrate the power with the RK4 stage weights alongside.

    That is RK4 on the state augmented with the work ``W``; ``E - W`` is a first
    integral of the augmented flow, so its error is RK4's O(dt^4). Returns the
    largest ``|E(t) - E(0) - W(t)|``, the energy scale ``E(0) + int |P| dt`` and
    the number of cart-velocity sign changes (friction reversals).
    """
    c = physics.coefficients(TABLE2, friction=True, voltage_input=voltage_input)
    force_of_time = PaperMatchedDisturbance().force if matched else None
    grid = UniformUnmatchedDisturbance()
    grid.reset([np.random.default_rng(seed)])
    state = (0.0, 0.3, 0.4, -0.2, -0.5, 0.6)
    E0 = physics.energy(math, c, state)
    work = total_work = residual = 0.0
    reversals = 0
    for k in range(int(round(duration / dt))):
        t, half = k * dt, 0.5 * dt
        u = 60.0 * math.sin(2.5 * 0.01 * math.floor(t / 0.01 + 1e-9))  # held per 10 ms
        D = tuple(float(z) for z in grid.sample(t)[0]) if unmatched else NO_UNMATCHED
        d0, dh, d1 = (force_of_time(s) if matched else 0.0 for s in (t, t + half, t + dt))
        k1 = physics.derivatives(math, c, state, u, d0, D)
        s2 = tuple(s + half * q for s, q in zip(state, k1))
        k2 = physics.derivatives(math, c, s2, u, dh, D)
        s3 = tuple(s + half * q for s, q in zip(state, k2))
        k3 = physics.derivatives(math, c, s3, u, dh, D)
        s4 = tuple(s + dt * q for s, q in zip(state, k3))
        powers = [
            physics.mechanical_power(math, c, s, u, d, D)
            for s, d in ((state, d0), (s2, dh), (s3, dh), (s4, d1))
        ]
        step_work = dt / 6.0 * (powers[0] + 2 * powers[1] + 2 * powers[2] + powers[3])
        work += step_work
        total_work += abs(step_work)
        new = physics.rk4_step(math, c, state, u, dt, t, force_of_time, D)
        reversals += new[1] * state[1] < 0
        state = new
        residual = max(residual, abs(physics.energy(math, c, state) - E0 - work))
    return residual, E0 + total_work, reversals


@pytest.mark.parametrize(
    ("matched", "unmatched", "voltage_input"),
    [(False, False, False), (True, True, False), (True, True, True)],
    ids=["friction+force", "friction+force+disturbances", "friction+voltage+disturbances"],
)
def test_work_energy_balance(matched, unmatched, voltage_input):
    kw = dict(matched=matched, unmatched=unmatched, voltage_input=voltage_input)
    coarse, scale, reversals = simulate_work_energy(2e-3, **kw)
    fine, _, _ = simulate_work_energy(1e-3, **kw)
    assert reversals >= 2  # friction changes sign during the run
    # Measured ~1e-11 at 1 ms; any missing power term would give O(1e-2) or more.
    assert fine / scale <= 1e-10
    # RK4: the residual is an O(dt^4) integration error, so halving dt divides it by ~16.
    assert 16 / 1.3 <= coarse / fine <= 16 * 1.3


# Integrator: linearisation and convergence ----------------------------------------
def rest_matrices(p: CraneParams):
    """``M(0)`` and the gravity stiffness ``K = d G / d q`` at rest, from the reference model."""
    M0, _, _, _ = reference_model(p, (0.0,) * 6)
    K0 = np.diag([0.0, p.M_hp * p.g * p.L1, p.m_p * p.g * p.L2])
    return M0, K0


def pendulum_modes(p: CraneParams):
    """Angular frequencies and mode shapes of the two pendulum modes (cart free)."""
    M0, K0 = rest_matrices(p)
    w2, shapes = np.linalg.eig(np.linalg.solve(M0, K0))
    order = np.argsort(w2.real)
    w2, shapes = w2.real[order], shapes.real[:, order]
    assert abs(w2[0]) < 1e-9 * w2[2]  # the rigid cart mode
    return np.sqrt(w2[1:]), shapes[:, 1:]


def test_linearize_matches_independent_rest_matrices():
    A, B = physics.linearize(TABLE2)
    M0, K0 = rest_matrices(TABLE2)
    minv = np.linalg.inv(M0)
    positions, rates = [0, 2, 4], [1, 3, 5]
    np.testing.assert_allclose(A[np.ix_(positions, rates)], np.eye(3), atol=1e-9)
    np.testing.assert_allclose(A[np.ix_(positions, positions)], 0.0, atol=1e-9)
    np.testing.assert_allclose(A[np.ix_(rates, rates)], 0.0, atol=1e-9)  # no friction
    np.testing.assert_allclose(A[np.ix_(rates, positions)], -minv @ K0, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(B[rates], minv[:, 0], rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(B[positions], 0.0, atol=1e-12)
    omegas, _ = pendulum_modes(TABLE2)
    from_A = np.sort(np.abs(np.linalg.eigvals(A).imag))[-4::2]
    np.testing.assert_allclose(from_A, omegas, rtol=1e-7)


def zero_crossing_times(t, y):
    """Linearly interpolated times where ``y`` changes sign."""
    idx = np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)
    return t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])


@pytest.mark.parametrize("mode", [0, 1])
def test_free_swing_frequency_matches_linearisation(mode):
    """Start in one mode shape at 1 mrad, measure the period by zero crossings of th_h."""
    omegas, shapes = pendulum_modes(TABLE2)
    omega = omegas[mode]
    shape = shapes[:, mode] / np.abs(shapes[1:, mode]).max() * 1e-3
    c = physics.coefficients(TABLE2, friction=False)
    dt = 2e-3
    periods = 4
    n = int(round(periods * 2 * math.pi / omega / dt)) + 10
    state = (float(shape[0]), 0.0, float(shape[1]), 0.0, float(shape[2]), 0.0)
    hook = np.empty(n + 1)
    hook[0] = state[2]
    for k in range(n):
        state = physics.rk4_step(math, c, state, 0.0, dt, k * dt, None, NO_UNMATCHED)
        hook[k + 1] = state[2]
    crossings = zero_crossing_times(np.arange(n + 1) * dt, hook)
    assert len(crossings) >= 2 * periods - 1
    measured = math.pi / np.diff(crossings).mean()
    # Amplitude 1 mrad: the nonlinear shift is ~theta^2/16 ~ 1e-7; RK4 phase error ~1e-9.
    assert measured == pytest.approx(omega, rel=1e-5)


def test_rk4_is_fourth_order():
    """Friction, matched and (step-aligned) unmatched disturbance on; 1.5 s horizon.

    Measured orders ~3.9 and ~4.0 at dt = 2, 1, 0.5 ms (4 ms is not yet asymptotic:
    the Coulomb term ``tanh(70 v)`` is sharp when the cart reverses).
    """
    c = physics.coefficients(TABLE2, friction=True)
    force_of_time = PaperMatchedDisturbance().force

    def final_state(dt):
        grid = UniformUnmatchedDisturbance(period=0.02)  # every tested dt divides it
        grid.reset([np.random.default_rng(7)])
        state = (0.0, 0.2, 0.6, -0.4, -0.8, 1.0)
        for k in range(int(round(1.5 / dt))):
            D = tuple(float(z) for z in grid.sample(k * dt)[0])
            state = physics.rk4_step(math, c, state, -40.0, dt, k * dt, force_of_time, D)
        return np.array(state)

    reference = final_state(1.25e-4)  # its error is ~1/4000 of the finest run's
    errors = [np.abs(final_state(dt) - reference).max() for dt in (2e-3, 1e-3, 5e-4)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 4.0) <= 0.3), (errors, orders)


# Float path vs batched path ---------------------------------------------------------
@pytest.mark.parametrize("relative_drag", [False, True])
def test_float_and_batched_paths_agree(relative_drag):
    rng = np.random.default_rng(8)
    n, steps, dt = 6, 500, 1e-3
    plants = [random_params(rng) for _ in range(n)]
    coefs = [
        physics.coefficients(p, friction=i % 3 != 0, voltage_input=i % 2 == 1)
        for i, p in enumerate(plants)
    ]
    batch = physics.stack_coefficients(coefs)
    states = [random_state(rng, swing=1.0) for _ in range(n)]
    inputs = rng.uniform(-100, 100, size=(steps, n))
    force_of_time = PaperMatchedDisturbance().force
    grid = UniformUnmatchedDisturbance()
    grid.reset([np.random.default_rng(100 + i) for i in range(n)])
    batched = physics.state_components(np.array(states))
    scalars = list(states)
    air_speeds = rng.uniform(-6, 6, size=(steps, n)) if relative_drag else None
    for k in range(steps):
        t = k * dt
        D = grid.sample(np.full(n, t))
        air = {} if air_speeds is None else {"air_speed": air_speeds[k], "drag_gain": 0.4}
        batched = physics.rk4_step(
            np, batch, batched, inputs[k], dt, t, force_of_time, tuple(D.T), **air
        )
        for i in range(n):
            Di = tuple(float(z) for z in D[i])
            air_i = {} if air_speeds is None else {**air, "air_speed": float(air_speeds[k, i])}
            scalars[i] = physics.rk4_step(
                math, coefs[i], scalars[i], float(inputs[k, i]), dt, t, force_of_time, Di, **air_i
            )
    batched = physics.stack_components(batched)
    scalars = np.array(scalars)
    assert not np.allclose(scalars, np.array(states))  # they moved
    np.testing.assert_allclose(batched, scalars, rtol=1e-12, atol=1e-12)
