"""The paper's controllers (baselines/): presets, formulations, tracking, policy adapter."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import crane_gym  # registers the envs
import crane_gym.physics
from baselines import (
    ISMC,
    MSTC,
    NSSTC,
    TABLE3_GAMMA,
    TABLE3_NSSTC,
    TABLE3_STATE_FEEDBACK,
    ControllerPolicy,
    NSSTCParams,
    SurfaceParams,
    designed_surface,
    make_controller,
)
from baselines.simulate import simulate
from crane_gym import metrics
from crane_gym.disturbances import NoUnmatchedDisturbance
from crane_gym.envs.dp_crane import PAPER_NONZERO_STATE, PAPER_ZERO_STATE, DPCraneEnv

NAMES = ("ismc", "mstc", "nsstc")
CASES = (PAPER_ZERO_STATE, PAPER_NONZERO_STATE)


def _reference(n, target=1.0):
    ref = np.zeros((n, 6))
    ref[:, 0] = target
    return ref


def _env_rollout(name, x0, duration, control_period=0.05, seed=0, **kwargs):
    """BatchedController at every substep of DPCraneEnv; returns (times, states, terminated)."""
    env = DPCraneEnv(episode_duration=duration, control_period=control_period)
    env.reset(seed=seed, options={"initial_state": list(x0), "target": 1.0})
    ctrl = make_controller(name, **kwargs)
    ctrl.reset(env.state[None], env.reference_state(0.0)[None])
    times, states = [0.0], [env.state]
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step_with(
            lambda s, t: ctrl.compute(s[None], env.reference_state(t)[None])[0]
        )
        times.append(env.time)
        states.append(env.state)
    return np.array(times), np.array(states), terminated


def test_table3_preset_and_documented_defaults():
    p = TABLE3_NSSTC
    assert p.surface.Gamma == (950.0, 480.0, 2150.0, 2250.0, -1950.0, -1200.0) == TABLE3_GAMMA
    assert p.surface.F == (105.0, 190.0, -2000.0, -815.0, 55.0, 60.0) == TABLE3_STATE_FEEDBACK
    assert (p.lambda1, p.lambda2, p.lambda3, p.lambda4) == (30.0, 30.0, 20.0, 5.0)
    assert (p.theta, p.gamma, p.surface.formulation) == (3.0, 50.0, "linearized")
    ismc = make_controller("ismc")
    assert (ismc.params.k, ismc.params.eta) == (30.0, 30.0)


def test_linearized_loop_is_hurwitz_while_the_literal_chain_keeps_zeros():
    lin, paper = make_controller("nsstc"), make_controller("nsstc", formulation="paper")
    B0 = np.zeros(6)
    B0[1], B0[3] = 1.0 / 50.0, -1.0 / (50.0 * 3.0)  # b(X) at rest: 1/m_c, -1/(m_c L1), 0
    eig_lin = np.linalg.eigvals(lin.A - np.outer(B0, lin.F))
    eig_chain = np.linalg.eigvals(paper.A - np.outer(B0, paper.F))
    assert eig_lin.real.max() < -0.1
    assert np.sum(np.abs(eig_chain) < 1e-9) >= 2  # not Hurwitz (ERRATA 5)
    assert lin.gamma_b0 == pytest.approx(480 / 50 - 2250 / 150)


def test_nsstc_with_theta_2_and_no_decay_is_mstc():
    rng = np.random.default_rng(3)
    states = rng.normal(scale=[0.5, 0.3, 0.05, 0.1, 0.05, 0.1], size=(4, 6))
    nsstc = make_controller("nsstc", theta=2.0, gamma=0.0, num_envs=4)
    mstc = make_controller("mstc", num_envs=4)
    for c in (nsstc, mstc):
        c.reset(states, _reference(4))
    for k in range(50):
        s = states + 0.01 * k * rng.normal(size=states.shape)
        np.testing.assert_allclose(nsstc.compute(s, _reference(4)), mstc.compute(s, _reference(4)))
    np.testing.assert_allclose(nsstc.w, mstc.w)
    default = make_controller("nsstc", num_envs=4)
    default.reset(states, _reference(4))
    default.compute(s, _reference(4))
    assert not np.allclose(default.u_sw, mstc.u_sw)  # theta = 3 and the decay do matter


@pytest.mark.parametrize("name", NAMES)
def test_controller_drives_perturbed_crane_to_target_and_holds_it(name):
    for x0 in CASES:
        t, states, terminated = _env_rollout(name, x0, duration=16.0)
        assert not terminated and np.isfinite(states).all()
        late = t >= 14.0
        assert np.abs(states[late, 0] - 1.0).max() < 0.05  # at the 1 m target, and stays
        assert np.abs(states[:, [2, 4]]).max() < 0.15  # sway bounded throughout
        assert np.abs(states[late][:, [2, 4]]).max() < 0.02  # and small at the end


def test_literal_formulation_diverges_without_limit_and_saturates_with_it():
    for name in NAMES:
        free = simulate(
            make_controller(name, formulation="paper", num_envs=2),
            CASES,
            duration=3.0,
            max_force=1e12,
        )
        assert free.terminated.all(), name  # sway/rail/divergence within 3 s
        assert (np.nanmax(np.abs(free.force), axis=1) > 1e4).all()
        limited = simulate(
            make_controller(name, formulation="paper", num_envs=2), CASES, duration=1.3
        )
        assert (np.nanmax(np.abs(limited.force), axis=1) >= 250.0).all(), name
        working = simulate(make_controller(name, num_envs=2), CASES, duration=0.3)
        assert np.nanmax(np.abs(working.force)) < 150.0


def test_batched_simulator_matches_the_env():
    for name in NAMES:
        rec = simulate(make_controller(name, num_envs=2), CASES, duration=0.5)
        for i, x0 in enumerate(CASES):
            _, states, _ = _env_rollout(name, x0, duration=0.5, control_period=0.001)
            np.testing.assert_allclose(rec.state[i], states[:-1], rtol=0, atol=1e-9)


def test_reset_mask_restarts_only_selected_instances():
    c = make_controller("nsstc", num_envs=2)
    s = np.tile(np.array(PAPER_NONZERO_STATE), (2, 1))
    c.reset(s, _reference(2))
    for _ in range(20):
        c.compute(s, _reference(2))
    assert (c.clock > 0).all() and (c.integral != 0).all() and (c.w_state != 0).all()
    before = (c.integral[1], c.w_state[1], c.clock[1])
    s2 = s.copy()
    s2[0, 0] = 0.3
    c.reset(s2, _reference(2), mask=[True, False])
    assert (c.integral[0], c.w_state[0], c.clock[0]) == (0.0, 0.0, 0.0)
    assert (c.integral[1], c.w_state[1], c.clock[1]) == before
    assert c.e0[0, 0] == pytest.approx(0.3 - 1.0)
    ev = c.evaluate(s2, _reference(2))
    assert ev.xi[0] == 0.0 and ev.xi[1] != 0.0
    for name in ("xi", "w", "u_eq", "u_sw"):
        assert getattr(c, name).shape == (2,)


def test_per_instance_gains_and_their_validation():
    c = make_controller("nsstc", num_envs=2)
    s = np.tile(np.array(PAPER_NONZERO_STATE), (2, 1))
    c.reset(s, _reference(2))
    c.set_tunables(theta=[2.0, 8.0], gamma=[50.0, 5.0])
    for _ in range(30):
        f = c.compute(s + 0.01, _reference(2))
    assert abs(f[0] - f[1]) > 1e-3
    with pytest.raises(ValueError, match="theta"):
        c.set_tunables(theta=1.5)
    with pytest.raises(ValueError, match="no tunable"):
        c.set_tunables(kappa=1.0)
    with pytest.raises(ValueError, match="lambda1"):
        c.set_tunables(lambda1=-1.0)
    with pytest.raises(ValueError, match="no tunable"):
        make_controller("mstc").set_tunables(theta=3.0)


def test_bad_parameters_are_rejected():
    with pytest.raises(ValueError, match="formulation"):
        SurfaceParams(formulation="chain")
    with pytest.raises(ValueError, match="Gamma"):
        SurfaceParams(Gamma=(1.0, 2.0))
    with pytest.raises(ValueError, match="theta"):
        NSSTCParams(theta=1.9)
    with pytest.raises(ValueError, match="unknown controller"):
        make_controller("pid")
    with pytest.raises(ValueError, match="no field"):
        make_controller("nsstc", kappa=2.0)
    with pytest.raises(ValueError, match="Gamma B"):  # Gamma B0 = 0: no (Gamma B)^-1
        make_controller("nsstc", Gamma=(1.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="state"):
        make_controller("ismc").compute(np.zeros(6), np.zeros(6))


def test_near_singular_gamma_b_is_floored_and_flagged():
    c = make_controller("nsstc")
    s = np.array([[0.5, 0.0, 0.11, 0.0, -0.36, 0.0]])  # Gamma B(X) crosses 0 near here
    c.reset(s, _reference(1))
    ev = c.evaluate(s, _reference(1))
    assert ev.singular[0] and abs(ev.gamma_b[0]) == c.surface.min_gamma_b
    assert np.isfinite(c.compute(s, _reference(1))).all() and c.singular[0]


def test_reference_rate_enters_the_equivalent_control():
    c = make_controller("nsstc")
    s = np.array([PAPER_NONZERO_STATE])
    c.reset(s, _reference(1))
    rate = np.array([[0.2, 0.5, 0.0, 0.0, 0.0, 0.0]])  # moving reference: x_d', x_d''
    still, moving = c.evaluate(s, _reference(1)), c.evaluate(s, _reference(1), rate)
    Gm = np.array(TABLE3_GAMMA)
    assert moving.u_eq[0] - still.u_eq[0] == pytest.approx(rate[0] @ Gm / still.gamma_b[0])


def test_controller_classes_and_nominal_model_mismatch():
    assert {type(make_controller(n)) for n in NAMES} == {ISMC, MSTC, NSSTC}
    plant = crane_gym.TABLE2
    heavier = plant.replace(m_p=9.0)
    s = np.array([PAPER_NONZERO_STATE])
    a, b = make_controller("nsstc"), make_controller("nsstc", nominal_params=heavier)
    for c in (a, b):
        c.reset(s, _reference(1))
    assert a.compute(s, _reference(1))[0] != b.compute(s, _reference(1))[0]


def test_policy_predict_under_gym_make_matches_the_in_loop_controller():
    env = gym.make("DPCrane-v0", control_period=0.001, episode_duration=0.3)
    policy = ControllerPolicy.from_env(env, "nsstc")
    obs, _ = env.reset(seed=0, options={"initial_state": list(PAPER_NONZERO_STATE)})
    ref = make_controller("nsstc")
    ref.reset(env.unwrapped.state[None], _reference(1))
    done, start = False, True
    while not done:
        action, _ = policy.predict(obs, episode_start=np.array([start]))
        assert action.shape == (1,) and action.dtype == np.float32
        expected = ref.compute(env.unwrapped.state[None], _reference(1))[0] / 250.0
        assert action[0] == pytest.approx(expected, abs=1e-4)  # float32 observation
        obs, _, term, trunc, _ = env.step(action)
        done, start = term or trunc, False
    mean, _ = evaluate_policy(policy, Monitor(env), n_eval_episodes=2)  # SB3's own loop
    assert np.isfinite(mean)
    batch = np.stack([obs, obs])
    actions, state = policy.predict(batch, episode_start=np.array([True, False]))
    assert actions.shape == (2, 1) and state is None
    with pytest.raises(ValueError, match="control_period"):
        ControllerPolicy.from_env(gym.make("DPCrane-v0"), "nsstc")


# The designed sliding surface ---------------------------------------------------------
def _closed_loop_poles(F):
    A, B = crane_gym.physics.linearize(crane_gym.TABLE2)
    poles = np.linalg.eigvals(A - np.outer(B, F))
    return np.sort_complex(poles[poles.imag >= 0.0])  # one of each conjugate pair


def test_designed_surface_gain_and_poles_are_pinned():
    """The numbers ``baselines.design.designed_surface`` quotes (``python -m baselines``)."""
    F = np.array(designed_surface().F)
    np.testing.assert_allclose(F, [250, 403, -2957, -109, 1650, 99.17], rtol=5e-4)
    want = np.sort_complex(np.array([-4.875, -1.111, -0.7316 + 6.908j, -0.6686 + 1.536j]))
    np.testing.assert_allclose(_closed_loop_poles(F), want, rtol=5e-4)
    table3 = _closed_loop_poles(TABLE3_STATE_FEEDBACK)
    assert table3.real.max() == pytest.approx(-0.1156, rel=5e-4)  # Table 3's slowest pair
    np.testing.assert_allclose(np.abs(table3[-1].imag), 6.637, rtol=5e-4)


@pytest.mark.parametrize("name", NAMES)
def test_surface_designed_replaces_only_f(name):
    table3, designed = make_controller(name), make_controller(name, surface="designed")
    assert make_controller(name, surface="table3").surface == table3.surface
    assert table3.surface.F == TABLE3_STATE_FEEDBACK  # the paper's numbers stay unchanged
    assert designed.surface.F == designed_surface().F != TABLE3_STATE_FEEDBACK
    assert designed.surface.Gamma == TABLE3_GAMMA
    for gain in designed.TUNABLES:
        assert getattr(designed.params, gain) == getattr(table3.params, gain)
    paper = make_controller(name, surface="designed", formulation="paper")
    assert paper.surface.formulation == "paper" and paper.surface.F == designed.surface.F
    heavier = crane_gym.TABLE2.replace(m_p=9.0)  # designed on the nominal model it is given
    assert make_controller(name, surface="designed", nominal_params=heavier).surface.F != (
        designed.surface.F
    )
    with pytest.raises(ValueError, match="surface"):
        make_controller(name, surface="lqr")


@pytest.mark.parametrize("env_id", ["DPCraneResidual-v0", "DPCraneTuning-v0"])
def test_controller_kwargs_select_the_designed_surface_in_every_env(env_id):
    kwargs = {"baseline": "nsstc", "controller_kwargs": {"surface": "designed"}}
    scalar = gym.make(env_id, **kwargs).unwrapped.controller
    vector = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    for c in (scalar, vector.unwrapped.controller):
        assert c.surface.F == designed_surface().F


def test_nsstc_with_the_designed_surface_settles_within_5_s():
    """Zero state, 1 m step, friction and the matched disturbance on, the unmatched one
    ablated: the designed surface settles into the 2 % band; Table 3's does not in 6 s."""
    settling = {}
    for surface in ("designed", "table3"):
        env = gym.make(
            "DPCraneResidual-v0",
            controller_kwargs={"surface": surface},
            scenario="paper-zero",
            unmatched_disturbance=NoUnmatchedDisturbance(),
            episode_duration=6.0,
        )
        env.reset(seed=0)
        t, x, done = [0.0], [0.0], False
        while not done:
            _, _, terminated, truncated, info = env.step(np.zeros(1))
            t.append(info["time"])
            x.append(info["state"][0])
            done = terminated or truncated
        settling[surface] = metrics.settling_time(t, np.array(x) - 1.0, 0.02)
    assert settling["designed"] <= 5.0 and settling["table3"] == np.inf
