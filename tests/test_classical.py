"""The classical baselines (lqr, lqi, pd, zvd): the battery every paper controller passes,
their pinned designs, integral action, anti-windup and input shaping."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crane_gym  # noqa: F401  (registers the envs)
from baselines import (
    CLASSICAL_CONTROLLERS,
    CONTROLLERS,
    PAPER_CONTROLLERS,
    ZVD,
    BatchedController,
    ControllerPolicy,
    LQIParams,
    LQRParams,
    PDParams,
    ZVDParams,
    make_controller,
)
from baselines.design import pendulum_modes
from crane_gym import TABLE2, physics
from crane_gym.envs.dp_crane import PAPER_NONZERO_STATE, PAPER_ZERO_STATE

#: The designs of the presets on Table 2, as the docstrings quote them (``python -m
#: baselines``); 4 significant digits, hence rtol 5e-4.
PINNED = {  # poles: one of each conjugate pair, as the docstrings list them
    "lqr": {
        "K": [250, 403, -2957, -109, 1650, 99.17],
        "poles": [-4.875, -1.111, -0.7316 + 6.908j, -0.6686 + 1.536j],
    },
    "lqi": {
        "K": [909.9, 739.5, -2851, 368, 1767, 51.15],
        "poles": [-8.627, -0.8827 + 0.5122j, -0.5746 + 6.854j, -0.3976 + 1.683j],
    },
    "pd": {
        "K": [200, 200, 0, 0, 0, 0],
        "poles": [-1.861 + 0.788j, -0.1377 + 1.757j, -0.001255 + 6.802j],
    },
}
PINNED["zvd"] = PINNED["pd"]
RTOL = 5e-4


def _reference(n, target=1.0):
    ref = np.zeros((n, 6))
    ref[:, 0] = target
    return ref


def _states(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(scale=[0.5, 0.3, 0.05, 0.1, 0.05, 0.1], size=(n, 6))


def _assert_pinned(values, expected):
    """``values`` (closed under conjugation) equal ``expected`` (one of each pair)."""
    values = np.asarray(values, dtype=complex)
    assert np.allclose(np.sort_complex(values), np.sort_complex(values.conj()))
    upper = np.sort_complex(values[values.imag >= 0.0])
    np.testing.assert_allclose(upper, np.sort_complex(np.asarray(expected)), rtol=RTOL, atol=1e-3)


# Designs ------------------------------------------------------------------------
@pytest.mark.parametrize("name", CLASSICAL_CONTROLLERS)
def test_preset_gains_and_closed_loop_poles_are_pinned(name):
    c = make_controller(name)
    np.testing.assert_allclose(c.K, PINNED[name]["K"], rtol=RTOL, atol=1e-9)
    _assert_pinned(c.poles, PINNED[name]["poles"])
    assert c.poles.real.max() < 0.0


def test_lqr_gain_solves_the_riccati_equation_of_the_nominal_model():
    c = make_controller("lqr")
    A, B = physics.linearize(TABLE2)
    np.testing.assert_array_equal(c.A_lin, A)
    Q, R = np.diag(c.params.Q), c.params.R
    import scipy.linalg

    P = scipy.linalg.solve_continuous_are(A, B[:, None], Q, np.array([[R]]))
    np.testing.assert_allclose(c.K, B @ P / R, rtol=1e-12)
    assert make_controller("lqi").integral_gain == pytest.approx(433.0, rel=RTOL)


def test_designs_use_the_nominal_model_only():
    heavier = TABLE2.replace(m_p=9.0, L1=2.0)
    for name in CLASSICAL_CONTROLLERS:
        nominal, other = make_controller(name), make_controller(name, nominal_params=heavier)
        assert not np.allclose(nominal.poles, other.poles), name
    # The env hands its nominal model over, never the plant of a mismatched episode.
    env = gym.make("DPCraneResidual-v0", baseline="lqr", scenario="mismatch")
    env.reset(seed=0)
    crane = env.unwrapped.env
    assert crane.params != TABLE2
    np.testing.assert_array_equal(env.unwrapped.controller.K, make_controller("lqr").K)


def test_zvd_shapes_both_pendulum_modes_of_the_nominal_loop():
    z = make_controller("zvd")
    freqs = [m.frequency for m in z.modes]
    damping = [m.damping for m in z.modes]
    np.testing.assert_allclose(freqs, [1.762, 6.802], rtol=RTOL)
    np.testing.assert_allclose(damping, [0.0781, 0.000185], rtol=5e-3)  # 3 digits
    np.testing.assert_allclose(
        z.impulse_times, [0, 0.4619, 0.9238, 1.788, 2.25, 2.712, 3.576, 4.038, 4.5], rtol=RTOL
    )
    np.testing.assert_allclose(
        z.impulse_amplitudes,
        [0.07879, 0.1575, 0.0787, 0.1232, 0.2462, 0.1231, 0.04816, 0.09625, 0.0481],
        rtol=RTOL,
    )
    assert z.impulse_amplitudes.sum() == pytest.approx(1.0, abs=1e-12)
    # A stiff, lightly damped cart loop: its cart mode is the least damped pair, and
    # still the two pendulum modes are the ones shaped.
    stiff = make_controller("zvd", kp=1e4, kd=10.0)
    cart_mode = max(abs(s) for s in stiff.poles)
    assert cart_mode > 14.0 and all(m.frequency < 7.0 for m in stiff.modes)
    with pytest.raises(ValueError, match="2 oscillatory pendulum modes"):
        pendulum_modes(-np.eye(6), TABLE2.L1, TABLE2.L2)


# The interface the envs drive -----------------------------------------------------
@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_every_controller_has_the_interface_the_envs_use(name):
    c = make_controller(name, num_envs=3)
    assert isinstance(c, BatchedController) and c.NAME == name and c.num_envs == 3
    assert c.dt == 0.001 and isinstance(c.generation, int)
    assert all(hasattr(c.params, t) for t in c.TUNABLES)
    c.reset(_states(3), _reference(3))
    generation = c.generation
    ev = c.evaluate(_states(3, 1), _reference(3))
    assert c.generation == generation  # evaluate has no side effects
    force = c.compute(_states(3, 1), _reference(3), evaluation=ev)
    assert c.generation > generation
    np.testing.assert_array_equal(force, ev.force)
    for field in ("xi", "w", "u_eq", "u_sw", "force"):
        assert getattr(c, field).shape == (3,)
    if name in CLASSICAL_CONTROLLERS:
        assert c.trig is None  # the integrator computes its own sin/cos
        np.testing.assert_array_equal(ev.xi, 0.0)
        np.testing.assert_array_equal(ev.u_sw, 0.0)
        np.testing.assert_array_equal(ev.u_eq, ev.force)
    else:
        assert c.trig is not None


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_a_batch_equals_n_single_runs_bit_for_bit(name):
    n = 4
    batch = make_controller(name, num_envs=n)
    singles = [make_controller(name) for _ in range(n)]
    states, ref = _states(n), _reference(n)
    ref[:, 1] = 0.1  # a moving reference, with its feed-forward
    rate = np.zeros((n, 6))
    rate[:, 0], rate[:, 1] = 0.1, 0.3
    batch.reset(states, ref)
    for i, c in enumerate(singles):
        c.reset(states[i : i + 1], ref[i : i + 1])
    rng = np.random.default_rng(5)
    for k in range(300):
        s = states + 0.002 * k * rng.normal(size=states.shape)
        if k == 150:  # a masked reset restarts instance 2 alone
            mask = np.arange(n) == 2
            batch.reset(s, ref, mask=mask)
            singles[2].reset(s[2:3], ref[2:3])
        got = batch.compute(s, ref, rate)
        for i, c in enumerate(singles):
            want = c.compute(s[i : i + 1], ref[i : i + 1], rate[i : i + 1])
            assert got[i] == want[0], (name, k, i)
    for field in ("w", "u_eq", "force"):
        np.testing.assert_array_equal(
            getattr(batch, field), [getattr(c, field)[0] for c in singles]
        )


@pytest.mark.parametrize("name", CLASSICAL_CONTROLLERS)
def test_policy_predict_matches_the_in_loop_controller(name):
    env = gym.make("DPCrane-v0", control_period=0.001, episode_duration=0.3)
    policy = ControllerPolicy.from_env(env, name)
    obs, _ = env.reset(seed=0, options={"initial_state": list(PAPER_NONZERO_STATE)})
    ref = make_controller(name)
    ref.reset(env.unwrapped.state[None], _reference(1))
    done, start = False, True
    while not done:
        action, _ = policy.predict(obs, episode_start=np.array([start]))
        expected = np.clip(ref.compute(env.unwrapped.state[None], _reference(1))[0] / 250, -1, 1)
        assert action[0] == pytest.approx(expected, abs=1e-4)  # float32 observation
        obs, _, term, trunc, _ = env.step(action)
        done, start = term or trunc, False


# Parameters -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: LQRParams(Q=(1.0, 2.0)), "LQRParams.Q"),
        (lambda: LQRParams(Q=(1, 1, -1, 1, 1, 1)), "LQRParams.Q"),
        (lambda: LQRParams(Q="abc"), "LQRParams.Q"),
        (lambda: LQRParams(R=0.0), "LQRParams.R"),
        (lambda: LQIParams(integral_weight=0.0), "LQIParams.integral_weight"),
        (lambda: LQIParams(max_force=-1.0), "LQIParams.max_force"),
        (lambda: LQIParams(R=np.nan), "LQIParams.R"),
        (lambda: LQIParams(bumpless_start="yes"), "LQIParams.bumpless_start"),
        (lambda: PDParams(kp=0.0), "PDParams.kp"),
        (lambda: PDParams(kd=-1.0), "PDParams.kd"),
        (lambda: ZVDParams(kd=np.inf), "ZVDParams.kd"),
        (lambda: LQRParams().replace(q=1.0), "no field"),
        (lambda: make_controller("lqr", Q=(0, 1, 1, 1, 1, 1)), "LQRParams.Q"),
        (lambda: make_controller("lqi", Q=(1, 1, 1, 1, 1, 1), R=-1.0), "LQIParams.R"),
        (lambda: make_controller("pd", kd=-2.0), "PDParams.kd"),
        (lambda: make_controller("lqr", surface="designed"), "surface"),
        (lambda: make_controller("lqr", params=PDParams()), "LQRParams"),
        (lambda: make_controller("lqr").set_tunables(kp=1.0), "no tunable"),
        (lambda: make_controller("pd").set_tunables(kp=-1.0), "kp"),
        (lambda: gym.make("DPCraneTuning-v0", baseline="lqr"), "no tunable gains"),
        (lambda: gym.make("DPCraneTuning-v0", baseline="pd"), "unknown tunable"),
    ],
)
def test_bad_parameters_raise_naming_the_field(build, field):
    with pytest.raises(ValueError, match=field):
        build()


def test_presets_are_frozen_and_replace_validates():
    p = LQIParams()
    with pytest.raises(AttributeError):
        p.R = 1.0
    q = p.replace(integral_weight=5.0)
    assert q.integral_weight == 5.0 and p.integral_weight == 3.0
    assert make_controller("pd", kp=300.0).params.kp == 300.0


# Tracking -------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["lqr", "lqi", "pd"])
def test_reference_rate_is_feed_forward_on_the_nominal_model(name):
    c = make_controller(name)
    s, ref = np.array([PAPER_NONZERO_STATE]), _reference(1)
    c.reset(s, ref)
    still = c.evaluate(s, ref).force[0]
    moving_ref = ref.copy()
    moving_ref[0, 1] = 0.2  # x_d' = 0.2 m/s: the speed error changes by -0.2
    rate = np.array([[0.2, 0.5, 0.0, 0.0, 0.0, 0.0]])  # x_d', x_d''
    moving = c.evaluate(s, moving_ref, rate).force[0]
    A, B = physics.linearize(TABLE2)
    feed_forward = (rate[0, 1] - A[1] @ moving_ref[0]) / B[1]  # the cart row, inverted
    assert feed_forward == pytest.approx(TABLE2.m_c * 0.5, rel=1e-6)
    assert moving - still == pytest.approx(feed_forward + c.K[1] * 0.2, rel=1e-9)


def test_pd_ignores_the_sway():
    c = make_controller("pd", num_envs=2)
    s = np.array([PAPER_ZERO_STATE, PAPER_ZERO_STATE])
    s[1, 2:] = [0.1, -0.2, 0.05, 0.3]
    c.reset(s, _reference(2))
    f = c.compute(s, _reference(2))
    assert f[0] == f[1] == pytest.approx(200.0)
    c.set_tunables(kp=[100.0, 300.0], kd=0.0)
    np.testing.assert_allclose(c.compute(s, _reference(2)), [100.0, 300.0])


def _rollout(name, seconds, controller_kwargs=None, control_period=0.01, **env_kwargs):
    """``(t, states)`` of ``DPCraneResidual-v0`` with zero residual from the zero state
    towards 1 m (the controller alone, on the fast scalar path); it must not terminate."""
    env = gym.make(
        "DPCraneResidual-v0",
        baseline=name,
        controller_kwargs=controller_kwargs,
        control_period=control_period,
        episode_duration=seconds,
        **env_kwargs,
    )
    env.reset(seed=0, options={"initial_state": list(PAPER_ZERO_STATE), "target": 1.0})
    t, states, done = [0.0], [np.zeros(6)], False
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(1))
        assert not terminated, info["termination_reason"]
        t.append(info["time"])
        states.append(info["state"])
        done = truncated
    return np.array(t), np.array(states)


def _constant_push_offset(name, cart_force=0.0, payload_force=0.0, seconds=25.0):
    """Final cart offset on the nominal plant (no friction, no paper disturbances)
    under a constant force on the cart and/or on the payload."""
    _, states = _rollout(
        name,
        seconds,
        control_period=0.1,
        perturbed=False,
        matched_disturbance=_ConstantForce(cart_force),
        wind=_ConstantWind(payload_force),
    )
    return states[-1, 0] - 1.0


class _ConstantForce:
    def __init__(self, value):
        self.value = float(value)

    def force(self, t):
        return self.value if isinstance(t, float) else np.full(np.shape(t), self.value)


class _ConstantWind:
    """A wind-like object: a constant horizontal force on the payload."""

    def __init__(self, value):
        self.value = float(value)

    def reset(self, rngs, indices=None):
        self.n = len(rngs) if indices is None else self.n

    def sample(self, t):
        return np.full(max(np.size(t), 1), self.value)


@pytest.mark.parametrize(("cart", "payload"), [(20.0, 0.0), (0.0, 10.0)])
def test_lqi_leaves_no_steady_offset_under_a_constant_force(cart, payload):
    assert abs(_constant_push_offset("lqi", cart, payload)) < 2e-3
    assert abs(_constant_push_offset("lqr", cart, payload)) > 0.05  # without integral action


def test_lqi_bumpless_start_avoids_the_integral_overshoot():
    overshoot = {}
    for bumpless in (True, False):
        _, states = _rollout("lqi", 8.0, {"bumpless_start": bumpless}, perturbed=False)
        overshoot[bumpless] = states[:, 0].max() - 1.0
    assert overshoot[True] < 0.02 and overshoot[False] > 0.2


def test_lqi_integrator_does_not_wind_up_during_a_long_saturation():
    """A stuck cart 4 m short of its target for 10 s: the integral moves only until the
    force reaches the limit, then holds, and integrates again once the force leaves
    the limit; without the limit it winds up by 10 s x 4 m."""
    stuck = np.array([[-1.0, 0, 0, 0, 0, 0]])
    ref = _reference(1, 3.0)
    wound = {}
    for bumpless, limit in ((False, 250.0), (True, 250.0), (False, 1e9)):
        c = make_controller("lqi", max_force=limit, bumpless_start=bumpless)
        c.reset(stuck, ref)
        start = c.integral[0]
        for _ in range(10_000):
            force = c.compute(stuck, ref)[0]
        wound[bumpless, limit] = start - c.integral[0]
        assert abs(force) <= limit
    assert wound[False, 250.0] == 0.0  # saturated from the start: held throughout
    assert wound[False, 1e9] == pytest.approx(40.0, rel=1e-9)
    # With the bumpless start the force starts at 0 and reaches the limit first.
    assert 0.0 < wound[True, 250.0] <= 250.0 / c.integral_gain + 4.0 * c.dt
    c = make_controller("lqi")
    c.reset(stuck, ref)
    for _ in range(10_000):
        c.compute(stuck, ref)
    unsaturated = -c.K[0] * (-4.0) - c.integral_gain * c.integral[0]
    assert 250.0 <= unsaturated < 250.0 + c.integral_gain * 4.0 * c.dt
    ev = c.evaluate(stuck + np.array([0.1, 0, 0, 0, 0, 0]), ref)  # the cart moves: below the limit
    assert abs(ev.force[0]) < 250.0 and ev.w_rate[0] == pytest.approx(-3.9)
    np.testing.assert_array_equal(ev.w, c.integral)


def test_lqi_keeps_the_cart_on_the_rail_in_the_wind_where_nsstc_leaves_it():
    steps = {}
    for name in ("lqi", "nsstc"):
        env = gym.make("DPCraneResidual-v0", baseline=name, scenario="wind", control_period=0.05)
        env.reset(seed=0)
        terminated = truncated = False
        n = 0
        while not (terminated or truncated) and n < 60:  # 3 s
            _, _, terminated, truncated, info = env.step(np.zeros(1))
            n += 1
        steps[name] = (n, info.get("termination_reason"))
    assert steps["lqi"] == (60, None) and steps["nsstc"][1] == "rail_limit"


# Input shaping ----------------------------------------------------------------------
def test_zvd_reference_is_a_staircase_from_the_episode_start_and_resets():
    z = make_controller("zvd", num_envs=2)
    start = np.zeros((2, 6))
    start[1, 0] = 0.5
    ref = _reference(2, 2.0)
    z.reset(start, ref)
    times, amps = z.impulse_times, z.impulse_amplitudes
    seen = []
    for _ in range(int(round(times[-1] / z.dt)) + 2):
        seen.append(z.shaped_reference(ref)[:, 0])
        z.compute(start, ref)
    seen = np.array(seen)
    for t in (0.0, 0.3, 1.0, 2.5, 4.0, 4.5):
        k = int(round(t / z.dt))
        fraction = amps[np.rint(times / z.dt) <= k].sum()
        np.testing.assert_allclose(seen[k], start[:, 0] + fraction * (2.0 - start[:, 0]))
    assert seen[0, 0] == pytest.approx(2.0 * amps[0]) and seen[-1, 1] == pytest.approx(2.0)
    # A new episode of instance 0 alone restarts its staircase from its new start.
    restart = start.copy()
    restart[0, 0] = 1.0
    new_ref = _reference(2, 2.0)
    new_ref[0, 0] = 0.0
    z.reset(restart, new_ref, mask=[True, False])
    shaped = z.shaped_reference(new_ref)[:, 0]
    np.testing.assert_allclose(shaped, [1.0 - amps[0], 2.0])


def test_zvd_suppresses_the_residual_sway_the_pd_leaves():
    sway = {}
    for name in ("pd", "zvd"):
        t, states = _rollout(name, 8.0, perturbed=False)
        sway[name] = np.abs(states[t >= 6.0][:, [2, 4]]).max()
        assert abs(states[-1, 0] - 1.0) < 0.05, name
    assert sway["zvd"] < 0.1 * sway["pd"]


def test_zvd_is_exported_and_takes_no_tunables():
    z = make_controller("zvd")
    assert isinstance(z, ZVD) and z.TUNABLES == ()
    assert set(CLASSICAL_CONTROLLERS) | set(PAPER_CONTROLLERS) == set(CONTROLLERS)
