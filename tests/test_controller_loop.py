"""Residual-action and gain-tuning envs (crane_gym/envs/controller_loop.py)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import crane_gym  # noqa: F401  (registers the envs)
from baselines import CLASSICAL_CONTROLLERS, ISMC, MSTC, NSSTC, make_controller
from crane_gym.envs import PAPER_NONZERO_STATE, DPCraneEnv, DPCraneResidualEnv, DPCraneTuningEnv
from crane_gym.envs.features import (
    INTERNAL_BOUNDS,
    XI_SCALE,
    TuningSpec,
    internal_features,
    residual_force,
)

OPTIONS = {"initial_state": list(PAPER_NONZERO_STATE), "target": 1.0}


def _baseline_alone(name, steps, seed=0):
    """The reference rollout: the controller alone at every substep of DPCraneEnv."""
    env = DPCraneEnv()
    env.reset(seed=seed, options=OPTIONS)
    ctrl = make_controller(name)
    ctrl.reset(env.state[None], env.reference_state(0.0)[None])
    out = []
    for _ in range(steps):
        obs, reward, *_ = env.step_with(
            lambda s, t: ctrl.compute(s[None], env.reference_state(t)[None])[0]
        )
        out.append((env.state, obs, reward))
    return out


ZERO_CASES = [
    *((name, "force") for name in ("nsstc", "ismc", *CLASSICAL_CONTROLLERS)),
    *((name, "reference") for name in ("nsstc", "mstc", "lqr")),
    *((name, "switching") for name in ("nsstc", "mstc", "ismc")),
]


@pytest.mark.parametrize(("name", "residual"), ZERO_CASES)
def test_zero_residual_reproduces_the_baseline_alone(name, residual):
    env = gym.make("DPCraneResidual-v0", baseline=name, residual=residual)
    env.reset(seed=0, options=OPTIONS)
    reference = _baseline_alone(name, steps=100)
    for state, obs, reward in reference:
        o, r, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        np.testing.assert_allclose(info["state"], state, rtol=0, atol=1e-12)
        np.testing.assert_allclose(o[:8], obs, rtol=0, atol=1e-12)
        assert r == pytest.approx(reward * env.unwrapped.control_period, abs=1e-12)  # per second
        assert info["controller"]["applied_force"] == info["controller"]["baseline_force"]
    assert not (terminated or truncated)


def test_residual_is_added_to_the_baseline_force():
    env = DPCraneResidualEnv(DPCraneEnv(), make_controller("nsstc"), residual_scale=0.1)
    env.reset(seed=0, options=OPTIONS)
    _, _, _, _, info = env.step(np.array([0.5], dtype=np.float32))
    c = info["controller"]
    assert c["residual_force"] == pytest.approx(0.5 * 0.1 * 250.0)
    assert c["applied_force"] == pytest.approx(c["baseline_force"] + c["residual_force"])
    env.step(np.array([3.0]))  # out of range: clipped
    assert env.step(np.array([3.0]))[4]["controller"]["residual_force"] == pytest.approx(25.0)
    for bad in (np.array([np.nan]), np.zeros(2), "a"):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)


def test_tuning_action_sets_theta_and_gamma_and_changes_the_force():
    forces = {}
    for a in (-1.0, 1.0):
        env = gym.make("DPCraneTuning-v0")
        env.reset(seed=0, options=OPTIONS)
        ctrl = env.unwrapped.controller
        f = []
        for _ in range(20):
            obs, _, _, _, info = env.step(np.array([a, a], dtype=np.float32))
            f.append(info["controller"]["applied_force"])
        expected = (2.0, 1.0) if a < 0 else (10.0, 100.0)
        assert (ctrl.theta[0], ctrl.gamma[0]) == pytest.approx(expected)
        assert (info["controller"]["theta"], info["controller"]["gamma"]) == pytest.approx(expected)
        np.testing.assert_allclose(obs[11:], [a, a])  # current gains, mapped back
        forces[a] = np.array(f)
    assert np.abs(forces[-1.0] - forces[1.0]).max() > 0.1


def test_tuning_resets_gains_and_controller_state():
    env = DPCraneTuningEnv(
        DPCraneEnv(), make_controller("nsstc"), tunables=("theta", "gamma", "lambda2")
    )
    obs0, _ = env.reset(seed=1, options=OPTIONS)
    for _ in range(5):
        env.step(np.ones(3, dtype=np.float32))
    obs1, _ = env.reset(seed=1, options=OPTIONS)
    np.testing.assert_array_equal(obs0, obs1)
    c = env.controller
    assert (c.theta[0], c.gamma[0], c.lambda2[0]) == (3.0, 50.0, 30.0)
    assert c.clock[0] == 0.0 and c.integral[0] == 0.0
    assert env.observation_names[-3:] == ("theta_fraction", "gamma_fraction", "lambda2_fraction")


def test_bad_kwargs_get_clear_errors():
    cases = [
        ({"tunables": ("theta", "bogus")}, "unknown tunable"),
        ({"ranges": {"gamma": (80.0, 5.0)}}, "low < high"),
        ({"ranges": {"theta": (1.0, 10.0)}}, ">= 2"),
        ({"ranges": {"lambda1": (0.0, 60.0)}}, "not in tunables"),
        ({"ranges": {"gamma": (0.0, np.inf)}}, "finite"),
        ({"baseline": "mstc"}, "unknown tunable"),  # MSTC has no theta
        ({"tunables": ()}, "at least one"),
    ]
    for kwargs, match in cases:
        with pytest.raises(ValueError, match=match):
            gym.make("DPCraneTuning-v0", **kwargs)
    with pytest.raises(ValueError, match="residual_scale"):
        gym.make("DPCraneResidual-v0", residual_scale=0.0)
    with pytest.raises(ValueError, match="unknown controller"):
        gym.make("DPCraneResidual-v0", baseline="pid")
    with pytest.raises(ValueError, match="dt"):
        DPCraneResidualEnv(DPCraneEnv(), make_controller("nsstc", dt=0.002))
    with pytest.raises(ValueError, match="DPCraneEnv"):
        DPCraneResidualEnv(gym.make("CartPole-v1"), make_controller("nsstc"))


def test_kwargs_select_the_baseline_and_its_parameters():
    for name, cls in (("ismc", ISMC), ("mstc", MSTC), ("nsstc", NSSTC)):
        assert type(gym.make("DPCraneResidual-v0", baseline=name).unwrapped.controller) is cls
    env = gym.make(
        "DPCraneTuning-v0",
        baseline="mstc",
        tunables=("lambda1", "lambda3"),
        controller_kwargs={"formulation": "paper"},
        control_period=0.02,
    )
    assert env.unwrapped.controller.surface.formulation == "paper"
    assert env.unwrapped.env.n_substeps == 20
    assert env.action_space.shape == (2,)


def test_observation_appends_scaled_internals_at_the_current_state():
    env = gym.make("DPCraneResidual-v0")
    obs, info = env.reset(seed=0, options=OPTIONS)
    assert env.observation_space.shape == (11,) and obs.dtype == np.float32
    crane, ctrl = env.unwrapped.env, env.unwrapped.controller
    ev = ctrl.evaluate(crane.state[None], crane.reference_state(0.0)[None])
    assert obs[8] == 0.0 and obs[9] == 0.0  # xi(0) = 0, w(0) = 0
    assert obs[10] == pytest.approx(ev.force[0] / 250.0, rel=1e-6)
    for _ in range(30):
        obs, *_ = env.step(np.zeros(1))
    ev = ctrl.evaluate(crane.state[None], crane.reference_state(crane.time)[None])
    assert obs[8] == pytest.approx(ev.xi[0] / XI_SCALE, rel=1e-5) and obs[8] != 0.0
    assert env.observation_space.contains(obs)


def test_batched_helpers():
    spec = TuningSpec.build(("theta", "gamma", "lambda1"), ("theta", "lambda1"))
    a = np.array([[-1.0, 1.0], [0.0, -3.0], [0.5, 0.25]])
    values = spec.values(a)
    np.testing.assert_allclose(values["theta"], [2.0, 6.0, 8.0])
    np.testing.assert_allclose(values["lambda1"], [60.0, 0.0, 37.5])
    np.testing.assert_allclose(spec.normalized(values), np.clip(a, -1, 1))
    np.testing.assert_allclose(residual_force([[2.0], [-0.5]], 50.0), [50.0, -25.0])
    feats = internal_features([1e6, -5.0], [np.nan, 25.0], [300.0, -100.0], 250.0)
    np.testing.assert_allclose(feats, [[10.0, 0.0, 1.0], [-0.5, 0.5, -0.4]])
    assert (np.abs(feats) <= INTERNAL_BOUNDS).all()


@pytest.mark.parametrize(
    "env_id, kwargs",
    [
        ("DPCraneResidual-v0", {}),
        ("DPCraneResidual-v0", {"residual": "reference", "reward": "paper"}),
        ("DPCraneResidual-v0", {"residual": "switching", "observe_plant": True}),
        ("DPCraneResidual-v0", {"baseline_subtracted": True, "reward": "paper"}),
        ("DPCraneResidual-v0", {"reward": lambda signals: -signals.dt * signals.active.sum()}),
        ("DPCraneTuning-v0", {}),
        ("DPCraneTuning-v0", {"reward": "tracking", "observe_plant": True}),
        ("DPCraneTuning-v0", {"tunables": ("theta", "surface_blend"), "ranges": "safe",
                              "baseline_subtracted": True}),
        ("DPCraneTuning-v0", {"baseline": "ismc", "tunables": ("k", "eta")}),
    ],
)
def test_env_checkers_pass_with_warnings_as_errors(env_id, kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, **kwargs)
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped)


def test_voltage_mode_applies_the_baseline_force_through_eq9():
    env = gym.make("DPCraneResidual-v0", action_mode="voltage", control_period=0.001)
    env.reset(seed=0, options=OPTIONS)
    for _ in range(50):
        _, _, terminated, _, info = env.step(np.zeros(1))
    crane = env.unwrapped.env
    v_start = crane.state[1]  # close to the substep's start speed: compare loosely
    force = crane.params.voltage_gain * info["input"] - crane.params.back_emf_damping * v_start
    assert not terminated
    assert force == pytest.approx(info["controller"]["baseline_force"], abs=0.5)


def test_a_plant_change_alone_leaves_the_controllers_nominal_model_alone():
    from crane_gym import TABLE2

    heavy = TABLE2.replace(m_p=9.0)
    env = gym.make("DPCraneResidual-v0", params=heavy)
    assert env.unwrapped.env.params == heavy
    assert env.unwrapped.controller.nominal_params == TABLE2 == env.unwrapped.nominal_params
    told = gym.make("DPCraneResidual-v0", params=heavy, nominal_params=heavy)
    assert told.unwrapped.controller.nominal_params == heavy
    vec = gym.make_vec("DPCraneResidual-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       params=heavy)
    assert vec.unwrapped.controller.nominal_params == TABLE2
