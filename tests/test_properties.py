"""Property-based tests (hypothesis): no NaN in the valid domain, friction only
dissipates, the work-energy balance under random forces, and seeded reproducibility.

The energy properties allow no tuned tolerance: each step's allowance is a proven bound
(derived in ``EnergyRun``), evaluated with the validated interval arithmetic
of ``tests/enclosures.py``."""

import inspect
import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest
from enclosures import INTERVAL_MATH, Series, hull, point, width
from hypothesis import example, given, settings
from hypothesis import strategies as st

import crane_gym  # noqa: F401  (registers the ids)
from crane_gym import TABLE2, physics
from crane_gym.actuator import DEFAULT_MAX_FORCE, DEFAULT_MAX_VOLTAGE
from crane_gym.disturbances import PaperMatchedDisturbance
from crane_gym.envs.dp_crane import DPCraneEnv
from crane_gym.scenarios import SCENARIOS

#: The loaded profile's search (tests/conftest.py): 40 examples, or more with
#: ``--hypothesis-profile=thorough``.
PROPERTY = settings()
DT = 1e-3
STEPS = 300
NO_UNMATCHED = (0.0, 0.0, 0.0)
#: RK4 is a fourth-order method: its error on an invariant starts at dt^5.
RK4_ERROR_ORDER = 5
UNIT_ROUNDOFF = 2.0**-53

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
    for k in range(STEPS):
        t = k * DT
        state = physics.rk4_step(math, c, state, u_of_t(t), DT, t, matched_fn, D, wind)
        assert all(math.isfinite(s) for s in state), (k, state)
    assert math.isfinite(physics.energy(math, c, state))


# Energy balance with proven allowances ---------------------------------------------------
def rk4_step_and_work(xp, c, state, u, dt, t, matched, D, wind=None):
    """The RK4 step of ``physics.rk4_step`` together with the same RK4 step of the work
    equation ``W' = P`` (``P`` = ``physics.mechanical_power``): ``(new state, work)``,
    the work being ``dt/6 (P1 + 2 P2 + 2 P3 + P4)`` at the stage states and times."""
    half = 0.5 * dt
    d = (0.0, 0.0, 0.0) if matched is None else (matched(t), matched(t + half), matched(t + dt))
    stage_forces = (d[0], d[1], d[1], d[2])
    stages, slopes = [state], []
    for advance, d_stage in zip((half, half, dt, None), stage_forces):
        slopes.append(physics.derivatives(xp, c, stages[-1], u, d_stage, D, wind))
        if advance is not None:
            stages.append(tuple(s + advance * k for s, k in zip(state, slopes[-1])))
    P = [
        physics.mechanical_power(xp, c, s, u, d_s, D, wind) for s, d_s in zip(stages, stage_forces)
    ]
    sixth = dt / 6.0
    new = tuple(
        s + sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4) for s, k1, k2, k3, k4 in zip(state, *slopes)
    )
    return new, sixth * (P[0] + 2.0 * P[1] + 2.0 * P[2] + P[3])


@dataclass
class EnergyRun:
    """A float RK4 run (``physics.rk4_step``) with the float energies and step works, and
    the proven per-step allowances of the two energy properties, derived here.

    Notation: ``y_k`` the float state after ``k`` steps; ``E`` the exact energy,
    ``E~`` its float evaluation; ``P`` the exact power of every non-conservative input
    (``physics.mechanical_power``), so that ``dE/dt = P`` along the model's motion.

    0. Augment the state with the work ``W`` (``W' = P``). ``I = E - W`` is then an
       invariant of the exact flow, and RK4 on the augmented system is
       ``rk4_step_and_work``: ``y_{k+1} = RK4(y_k)``, ``W_k = dt/6 (P1 + 2 P2 + 2 P3 + P4)``.
    1. Truncation. Let ``phi(xi) = E(RK4_xi(y_k)) - E(y_k) - W_k(xi)``, one exact-arithmetic
       step of length ``xi``. RK4 has order 4 (inputs held, the matched force taken at
       the stage times), so ``RK4_xi = flow_xi + O(xi^5)``; ``I`` is invariant under the
       flow, hence ``phi`` and its first four derivatives vanish at 0, and Taylor's
       theorem gives ``phi(DT) = phi^(5)(xi*) DT^5 / 5!`` for some ``xi*`` in ``[0, DT]``.
       Taylor arithmetic on intervals with ``xi`` as the variable encloses
       ``phi^(5)(xi) / 5!`` for every ``xi`` in ``[0, DT]`` at once, so
       ``|phi(DT)| <= tau_k := DT^5 max |[phi_5]|``. (The enclosures of ``phi_1..phi_4``
       contain their value 0 at ``xi = 0``; the test asserts it, which a model whose
       power ``P`` missed a term, ``E' != P``, would fail.)
    2. Rounding of the step. The float step ``y_{k+1}`` and the exact-arithmetic step
       ``RK4(y_k)`` both lie in the box ``H``, the hull of ``y_{k+1}`` and the enclosure
       of ``RK4(y_k)``, so ``|E(y_{k+1}) - E(RK4(y_k))| <= width E(H)``.
    3. Rounding of the evaluations. ``E~(y)`` and ``E(y)`` both lie in the enclosure
       ``[E(y)]`` (the float operations are the ones the enclosure rounds outwards; the
       test asserts the float values are inside), so ``|E~ - E| <= width [E]``; likewise
       for the float work. Forming ``E~_{k+1} - E~_k`` errs by at most
       ``2^-53 (|E~_{k+1}| + |E~_k|)`` (twice that is allowed).

    Summing, ``(E~_{k+1} - E~_k) - W_k`` lies within ``tau_k + rho_k`` of 0, ``rho_k`` the
    widths of steps 2-3. Without inputs ``W_k`` is the friction work, ``<= 0`` when friction
    only dissipates (``P = -F_f(v) v`` with ``F_f`` odd and of the sign of ``v``, as eq. 7
    is for ``beta1 >= beta2``), so then ``E~_{k+1} - E~_k <= tau_k + rho_k``.
    """

    c: physics.Coefficients
    states: np.ndarray  # (n + 1, 6)
    inputs: np.ndarray  # (n,) held input of each step
    times: np.ndarray  # (n,) start time of each step
    matched: object
    D: tuple
    wind: float | None
    energies: np.ndarray  # (n + 1,)
    works: np.ndarray  # (n,)

    @classmethod
    def simulate(cls, c, state, steps, input_of_time, matched=None, D=NO_UNMATCHED, wind=None):
        states, inputs, times, works = [tuple(state)], [], [], []
        for k in range(steps):
            t = k * DT
            u = input_of_time(t)
            works.append(rk4_step_and_work(math, c, states[-1], u, DT, t, matched, D, wind)[1])
            states.append(physics.rk4_step(math, c, states[-1], u, DT, t, matched, D, wind))
            inputs.append(u)
            times.append(t)
        energies = [physics.energy(math, c, s) for s in states]
        arrays = [np.array(v, dtype=np.float64) for v in (states, inputs, times, energies, works)]
        states, inputs, times, energies, works = arrays
        return cls(c, states, inputs, times, matched, D, wind, energies, works)

    def _enclosed_step(self, steps, order, dt):
        """``rk4_step_and_work`` on series of ``order`` from the float states of ``steps``."""
        start = tuple(point(self.states[steps, i], order) for i in range(6))
        times = point(self.times[steps], order)
        inputs = point(self.inputs[steps], order)  # as series, so products with them round
        n = len(steps)  # outwards too (e.g. wind * L1 in physics.derivatives)
        wind = None if self.wind is None else point(np.full(n, self.wind), order)
        D = tuple(point(np.full(n, d), order) for d in self.D)
        return rk4_step_and_work(
            INTERVAL_MATH, self.c, start, inputs, dt, times, self.matched, D, wind
        )

    def _energy_of(self, components) -> Series:
        return physics.energy(INTERVAL_MATH, self.c, tuple(components))

    def rounding(self):
        """``(rho, work enclosure)``: ``rho_k`` of steps 2-3 of :class:`EnergyRun`
        for every step, and the enclosure of each step's exact work ``W_k``."""
        steps = np.arange(len(self.times))
        E = self._energy_of(point(self.states[:, i]) for i in range(6))
        exact_new, work = self._enclosed_step(steps, 0, DT)
        floats_new = (point(self.states[1:, i]) for i in range(6))
        E_step = self._energy_of(hull(a, b) for a, b in zip(exact_new, floats_new))
        inside = (E.lo[0] <= self.energies) & (self.energies <= E.hi[0])
        assert inside.all(), "a float energy lies outside its enclosure"
        inside = (work.lo[0] <= self.works) & (self.works <= work.hi[0])
        assert inside.all(), "a float work lies outside its enclosure"
        w = width(E)
        subtraction = 2.0 * UNIT_ROUNDOFF * (np.abs(self.energies[1:]) + np.abs(self.energies[:-1]))
        return w[1:] + w[:-1] + width(E_step) + 2.0 * subtraction, work

    def truncation(self, steps) -> np.ndarray:
        """``tau_k = DT^5 max |[phi_5]|`` (step 1 of :class:`EnergyRun`)."""
        order = RK4_ERROR_ORDER
        lo, hi = np.zeros((order + 1, len(steps))), np.zeros((order + 1, len(steps)))
        hi[0], lo[1], hi[1] = DT, 1.0, 1.0  # the step length xi in [0, DT], the variable
        new, work = self._enclosed_step(steps, order, Series(lo, hi))
        phi = self._energy_of(new) - work
        low_orders = phi.lo[1:order], phi.hi[1:order]
        assert np.all((low_orders[0] <= 0.0) & (low_orders[1] >= 0.0)), "E' = P fails"
        largest = np.maximum(np.abs(phi.lo[order]), np.abs(phi.hi[order]))
        return largest * DT**order * (1.0 + 8.0 * UNIT_ROUNDOFF)


@PROPERTY
@given(state=states)
@example(state=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0625))  # rose by ~1e3 ulp of E: 1 - cos th rounding
@example(state=(0.0, 0.0, 0.0, 0.0, 0.0, 0.125))
def test_energy_never_increases_with_friction_on_and_no_inputs(state):
    """Per step the float energy rises by no more than the proven ``tau_k + rho_k`` of
    :class:`EnergyRun`, and no step's friction work is proven positive.

    ``tau_k`` costs a Taylor pass, so it is only evaluated for the steps whose rise
    exceeds ``rho_k`` (for a payload-only swing the hook's potential
    ``M_hp g L1 (1 - cos th)`` at ``th ~ 0`` alone rounds by ~5e-14 J, ``M_hp g L1``
    times the rounding of ``cos``)."""
    c = physics.coefficients(TABLE2, friction=True)
    run = EnergyRun.simulate(c, state, STEPS, lambda t: 0.0)
    rise = np.diff(run.energies)
    allowance, work = run.rounding()
    assert np.all(work.lo[0] <= 0.0), "friction did provably positive work"
    needs_truncation = np.flatnonzero(rise > allowance)
    if needs_truncation.size:
        allowance[needs_truncation] += run.truncation(needs_truncation)
    excess = rise - allowance
    assert np.all(excess <= 0.0), (int(np.argmax(excess)), float(np.max(excess)))


@PROPERTY
@given(state=states, forces=force_segments, D=unmatched, wind=wind_forces, matched=st.booleans())
def test_work_energy_balance_under_random_piecewise_constant_forces(
    state, forces, D, wind, matched
):
    """Every step's ``E(t + dt) - E(t)`` equals the RK4 work of every input (actuator,
    friction, matched, unmatched, wind) within the proven ``tau_k + rho_k`` of
    :class:`EnergyRun`; a missing power term would miss by its work, ~1e-3 J."""
    matched_fn = PaperMatchedDisturbance().force if matched else None
    c = physics.coefficients(TABLE2, friction=True)
    run = EnergyRun.simulate(c, state, STEPS, piecewise(forces), matched_fn, D, wind)
    residual = np.diff(run.energies) - run.works
    rho, work = run.rounding()
    bound = run.truncation(np.arange(STEPS)) + rho + width(work)
    bound += 2.0 * UNIT_ROUNDOFF * np.abs(run.works)  # the float subtraction of the work
    excess = np.abs(residual) - bound
    assert np.all(excess <= 0.0), (int(np.argmax(excess)), float(np.max(excess)))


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
@settings(max_examples=max(1, settings.default.max_examples // 5))  # each runs 4 episodes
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
