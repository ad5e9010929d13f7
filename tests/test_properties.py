"""Property-based tests (hypothesis): no NaN in the valid domain, friction only
dissipates, the work-energy balance under random forces, and seeded reproducibility."""

import inspect
import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from test_wind_sensors import simulate_with_work

import crane_gym  # noqa: F401  (registers the ids)
from crane_gym import TABLE2, physics
from crane_gym.actuator import DEFAULT_MAX_FORCE, DEFAULT_MAX_VOLTAGE
from crane_gym.disturbances import PaperMatchedDisturbance
from crane_gym.envs.dp_crane import DPCraneEnv
from crane_gym.scenarios import SCENARIOS

#: Fastest linearised pendulum frequency [rad/s] (eigenvalues of A are +-i w).
FASTEST_MODE = float(np.max(np.abs(np.linalg.eigvals(physics.linearize(TABLE2)[0]))))
PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
DT = 1e-3
NO_UNMATCHED = (0.0, 0.0, 0.0)

# Valid states: cart on the rail, |angles| < 1.2 rad, moderate speeds and rates.
states = st.tuples(
    st.floats(-2.0, 4.0),
    st.floats(-2.0, 2.0),
    st.floats(-1.2, 1.2),
    st.floats(-3.0, 3.0),
    st.floats(-1.2, 1.2),
    st.floats(-3.0, 3.0),
)
#: Piecewise-constant cart forces within the actuator limit, 50 ms per segment.
force_segments = st.lists(st.floats(-DEFAULT_MAX_FORCE, DEFAULT_MAX_FORCE), min_size=1, max_size=6)
unmatched = st.tuples(*[st.floats(-0.1, 0.1)] * 3)  # paper Assumption 4 bounds
wind_forces = st.floats(-40.0, 40.0)  # ~4x the default Dryden mean force


def piecewise(values, hold=0.05):
    return lambda t: float(values[min(int(t / hold + 1e-9), len(values) - 1)])


@PROPERTY
@given(
    state=states,
    forces=force_segments,
    D=unmatched,
    wind=wind_forces,
    friction=st.booleans(),
    voltage=st.booleans(),
    matched=st.booleans(),
)
def test_random_valid_states_and_inputs_never_produce_nan(
    state, forces, D, wind, friction, voltage, matched
):
    c = physics.coefficients(TABLE2, friction=friction, voltage_input=voltage)
    scale = DEFAULT_MAX_VOLTAGE / DEFAULT_MAX_FORCE if voltage else 1.0
    u_of_t = piecewise([f * scale for f in forces])
    matched_fn = PaperMatchedDisturbance().force if matched else None
    for k in range(300):
        t = k * DT
        state = physics.rk4_step(math, c, state, u_of_t(t), DT, t, matched_fn, D, wind)
        assert all(math.isfinite(s) for s in state), (k, state)
    assert math.isfinite(physics.energy(math, c, state))


@PROPERTY
@given(state=states)
@example(state=(0.0, 0.0, 0.0, 0.0, 0.0, 0.125))  # the worst case hypothesis found
def test_energy_never_increases_with_friction_on_and_no_inputs(state):
    c = physics.coefficients(TABLE2, friction=True)
    E0 = E = physics.energy(math, c, state)
    # RK4 is not energy-monotone: each step may add a truncation error of order
    # (w_max dt)^5 E, w_max the fastest pendulum mode (a payload-only swing,
    # state (0, 0, 0, 0, 0, 0.125), reaches 1.07 times that). Friction must not add more.
    tolerance = 2.0 * (FASTEST_MODE * DT) ** 5 * E0 + 1e-15
    for k in range(300):
        state = physics.rk4_step(math, c, state, 0.0, DT, k * DT, None, NO_UNMATCHED)
        E_next = physics.energy(math, c, state)
        assert E_next <= E + tolerance, (k, E, E_next)
        E = E_next
    if abs(state[1]) > 1e-3:  # the cart moved, so friction took some energy
        assert E < E0


@PROPERTY
@given(state=states, forces=force_segments, D=unmatched, wind=wind_forces, matched=st.booleans())
def test_work_energy_balance_under_random_piecewise_constant_forces(
    state, forces, D, wind, matched
):
    """``E(t) - E(0)`` equals the work of every input (actuator, friction, matched,
    unmatched, wind) to RK4 accuracy; a missing term would miss by ~1e-3 or more."""
    c = physics.coefficients(TABLE2, friction=True)
    residual, scale, _ = simulate_with_work(
        c,
        state,
        DT,
        300,
        piecewise(forces),
        wind_of_time=lambda t: wind,
        unmatched_of_time=lambda t: D,
        matched=PaperMatchedDisturbance().force if matched else None,
    )
    assert residual <= 1e-8 * scale  # measured <= 2e-10 on 40 random runs


# Env level: seeded reproducibility ----------------------------------------------------------
ENV_ACCEPTS_SCENARIO = "scenario" in inspect.signature(DPCraneEnv.__init__).parameters
ENV_CASES = (
    [("DPCrane-v0", {"scenario": name}) for name in sorted(SCENARIOS)]
    if ENV_ACCEPTS_SCENARIO
    else [("DPCrane-v0", {}), ("DPCraneNominal-v0", {})]
)


def episode(env, seed, action_seed, steps=40):
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(seed=seed)
    trace = [(obs, 0.0, info["state"])]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(
            rng.uniform(-1, 1, 1).astype(np.float32)
        )
        trace.append((obs, reward, info["state"]))
        if terminated or truncated:
            break
    return trace


def assert_same_trace(a, b):
    assert len(a) == len(b)
    for (oa, ra, sa), (ob, rb, sb) in zip(a, b):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
        np.testing.assert_array_equal(sa, sb)


@pytest.mark.parametrize(("env_id", "kwargs"), ENV_CASES, ids=[str(c) for c in ENV_CASES])
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), action_seed=st.integers(0, 2**31 - 1))
def test_reset_with_the_same_seed_gives_the_same_trajectory(env_id, kwargs, seed, action_seed):
    env = gym.make(env_id, **kwargs)
    first = episode(env, seed, action_seed)
    episode(env, seed + 1, action_seed + 1)  # something else in between
    again = episode(env, seed, action_seed)
    fresh = episode(gym.make(env_id, **kwargs), seed, action_seed)
    assert_same_trace(first, again)
    assert_same_trace(first, fresh)
    other = episode(env, seed + 1, action_seed)  # a different seed changes the run
    assert any(not np.array_equal(a[2], b[2]) for a, b in zip(first, other))
