"""The Gymnasium environments ``DPCrane-v0`` and ``DPCraneNominal-v0``."""

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import crane_gym
from crane_gym import TABLE2, CraneParams
from crane_gym.actuator import DEFAULT_MAX_FORCE, DEFAULT_MAX_VOLTAGE
from crane_gym.disturbances import UniformUnmatchedDisturbance
from crane_gym.envs import PAPER_NONZERO_STATE, PAPER_ZERO_STATE, DPCraneEnv


def action(value):
    return np.array([value], dtype=np.float32)


def run(env, actions):
    """Step through ``actions``; returns per-step (obs, reward, state, unmatched) arrays."""
    rows = []
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(action(a))
        assert not (terminated or truncated)
        rows.append((obs, reward, info["state"], info["disturbance"]["unmatched"]))
    return [np.array(col) for col in zip(*rows)]


ACTIONS = np.sin(np.arange(60) * 0.3) * 0.8


# Registration and API checkers ------------------------------------------------------
@pytest.mark.parametrize("env_id", list(crane_gym.ENV_IDS))
def test_gymnasium_and_sb3_checkers_pass_without_warnings(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for render_mode in (None, "rgb_array"):
            env = gym.make(env_id, render_mode=render_mode)
            gym_check_env(env.unwrapped, skip_render_check=render_mode is None)
            env.close()
        sb3_check_env(gym.make(env_id).unwrapped, warn=True)


def test_make_with_module_prefix_and_registered_settings():
    env = gym.make("crane_gym:DPCrane-v0")
    assert isinstance(env.unwrapped, DPCraneEnv)
    _, info = env.reset(seed=0)
    assert env.unwrapped.perturbed and env.unwrapped.friction
    assert info["disturbance"]["matched"] == pytest.approx(3.0)  # 2 sin 0 + cos 0 + 2
    _, _, _, _, info = env.step(action(0.3))
    assert info["friction"] != 0.0 and np.any(info["disturbance"]["unmatched"] != 0.0)

    nominal = gym.make("DPCraneNominal-v0")
    _, info = nominal.reset(seed=0)
    assert not nominal.unwrapped.friction
    _, _, _, _, info = nominal.step(action(0.3))
    assert info["friction"] == 0.0 and info["disturbance"]["matched"] == 0.0
    np.testing.assert_array_equal(info["disturbance"]["unmatched"], 0.0)


def test_spaces_and_info_contents():
    env = DPCraneEnv()
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (8,)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32
    for key in ("state", "time", "target", "force", "input", "friction", "disturbance"):
        assert key in info
    assert info["state"].dtype == np.float64 and info["state"].shape == (6,)
    assert env.metadata["render_fps"] == 100


# Determinism and pickling ---------------------------------------------------------------
def test_same_seed_same_trajectory_different_seed_different():
    a, b, c = DPCraneEnv(), DPCraneEnv(), DPCraneEnv()
    a.reset(seed=123)
    b.reset(seed=123)
    c.reset(seed=124)
    ra, rb, rc = run(a, ACTIONS), run(b, ACTIONS), run(c, ACTIONS)
    for col_a, col_b in zip(ra, rb):
        np.testing.assert_array_equal(col_a, col_b)
    assert not np.array_equal(ra[2], rc[2])
    assert not np.array_equal(ra[3], rc[3])


def test_seed_drives_the_unmatched_disturbance_from_a_fixed_start():
    options = {"initial_state": PAPER_ZERO_STATE}
    runs = []
    for seed in (5, 5, 6):
        env = DPCraneEnv()
        env.reset(seed=seed, options=options)
        runs.append(run(env, ACTIONS[:20]))
    np.testing.assert_array_equal(runs[0][3], runs[1][3])
    np.testing.assert_array_equal(runs[0][2], runs[1][2])
    assert not np.array_equal(runs[0][3], runs[2][3])
    assert not np.array_equal(runs[0][2], runs[2][2])


@pytest.mark.parametrize("make", [DPCraneEnv, lambda: gym.make("DPCrane-v0")])
def test_pickle_mid_episode_continues_identically(make):
    env = make()
    env.reset(seed=7)
    run(env, ACTIONS[:25])
    clone = pickle.loads(pickle.dumps(env))
    original, copied = run(env, ACTIONS[25:]), run(clone, ACTIONS[25:])
    for col_a, col_b in zip(original, copied):
        np.testing.assert_array_equal(col_a, col_b)
    # A fresh episode after unpickling also matches (the generator travelled along).
    env.reset()
    clone.reset()
    np.testing.assert_array_equal(run(env, ACTIONS[:5])[2], run(clone, ACTIONS[:5])[2])


# Reset options: the paper's cases ------------------------------------------------------
@pytest.mark.parametrize("initial_state", [PAPER_ZERO_STATE, PAPER_NONZERO_STATE])
def test_paper_cases_via_reset_options(initial_state):
    env = DPCraneEnv()
    obs, info = env.reset(seed=0, options={"initial_state": initial_state, "target": 1.0})
    np.testing.assert_array_equal(info["state"], initial_state)
    assert info["target"] == 1.0 and info["time"] == 0.0
    x, v, th, wh, tp, wp = initial_state
    payload_x = x + TABLE2.L1 * math.sin(th) + TABLE2.L2 * math.sin(tp)
    expected = [x - 1.0, v, th, wh, tp, wp, payload_x - 1.0, 0.0]
    np.testing.assert_allclose(obs, expected, rtol=1e-6, atol=1e-7)


def test_default_start_is_small_and_random():
    env = DPCraneEnv()
    starts = np.array([env.reset(seed=s)[1]["state"] for s in range(20)])
    assert np.all(np.abs(starts[:, :2]) <= 0.05) and np.all(np.abs(starts[:, 2:]) <= 0.02)
    assert len(np.unique(starts[:, 0])) == 20


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"initial_state": [0.0] * 5}, "initial_state"),
        ({"initial_state": [0.0, 0, float("nan"), 0, 0, 0]}, "initial_state"),
        ({"initial_state": [0.0, 0, 2.0, 0, 0, 0]}, "initial_state"),  # beyond the sway limit
        ({"target": 10.0}, "target"),
        ({"target": float("nan")}, "target"),
        ({"start": 1}, "start"),
    ],
)
def test_bad_reset_options_raise(options, match):
    with pytest.raises(ValueError, match=match):
        DPCraneEnv().reset(seed=0, options=options)


# Actuator: force and voltage modes, saturation ---------------------------------------
def test_force_mode_scales_and_saturates():
    env = DPCraneEnv(control_period=0.001)
    env.reset(seed=0)
    for a, expected in ((0.5, 0.5 * DEFAULT_MAX_FORCE), (2.0, 250.0), (-7.0, -250.0)):
        _, _, _, _, info = env.step(action(a))
        assert info["input"] == pytest.approx(expected) and info["force"] == info["input"]
    _, _, _, _, info = env.step_with(lambda state, t: 1e6)
    assert info["input"] == DEFAULT_MAX_FORCE == 250.0
    small = DPCraneEnv(max_force=100.0)
    small.reset(seed=0)
    assert small.step(action(1.0))[4]["force"] == 100.0


def test_voltage_mode_force_is_eq9():
    p = TABLE2
    assert DEFAULT_MAX_VOLTAGE == pytest.approx(244.3, abs=0.05)  # the documented limit
    assert DEFAULT_MAX_VOLTAGE * p.K_m / (p.R * p.r_p) == pytest.approx(DEFAULT_MAX_FORCE)
    env = DPCraneEnv(action_mode="voltage")
    env.reset(seed=0, options={"initial_state": PAPER_NONZERO_STATE})
    for a in (0.7, -0.4, 1.0, 3.0):
        _, _, _, _, info = env.step(action(a))
        V = float(np.clip(np.float32(a), -1, 1)) * DEFAULT_MAX_VOLTAGE  # actions are float32
        v = info["state"][1]
        expected = p.K_m / (p.R * p.r_p) * V - p.K_m * p.K_E / (p.R * p.r_p**2) * v
        assert info["input"] == pytest.approx(V, rel=1e-12)
        assert info["force"] == pytest.approx(expected, rel=1e-12, abs=1e-9)
        assert abs(v) > 0.01  # the back-EMF term was really exercised
    _, _, _, _, info = env.step_with(lambda state, t: -1e4)
    assert info["input"] == -DEFAULT_MAX_VOLTAGE


def test_voltage_mode_integrates_eq9_continuously():
    """One 1 ms substep in voltage mode equals force mode fed eq. (9) at each RK4 stage."""
    import crane_gym.physics as physics

    state = tuple(PAPER_NONZERO_STATE)
    volt = DPCraneEnv(action_mode="voltage", perturbed=False, control_period=0.001)
    volt.reset(options={"initial_state": state})
    volt.step(action(0.5))
    c = physics.coefficients(TABLE2, friction=False)
    V = 0.5 * DEFAULT_MAX_VOLTAGE
    gain, damping = TABLE2.voltage_gain, TABLE2.back_emf_damping

    def f(s):
        force = gain * V - damping * s[1]
        return physics.derivatives(math, c, s, force, 0.0, (0.0, 0.0, 0.0))

    dt, s = 1e-3, state
    k1 = f(s)
    k2 = f(tuple(a + dt / 2 * b for a, b in zip(s, k1)))
    k3 = f(tuple(a + dt / 2 * b for a, b in zip(s, k2)))
    k4 = f(tuple(a + dt * b for a, b in zip(s, k3)))
    expected = [a + dt / 6 * (p + 2 * q + 2 * r + w) for a, p, q, r, w in zip(s, k1, k2, k3, k4)]
    np.testing.assert_allclose(volt.state, expected, rtol=1e-13, atol=1e-15)


# Timing and validation --------------------------------------------------------------
def test_control_period_sets_the_substep_count():
    env = DPCraneEnv(control_period=0.001)
    assert env.n_substeps == 1
    env.reset(seed=0)
    calls = []
    env.step_with(lambda state, t: calls.append(t) or 0.0)
    assert calls == [0.0] and env.time == pytest.approx(0.001)
    assert env.metadata["render_fps"] == 1000
    default = DPCraneEnv()
    assert default.n_substeps == 10 and default.control_period == pytest.approx(0.01)
    default.reset(seed=0)
    calls.clear()
    default.step_with(lambda state, t: calls.append(t) or 0.0)
    np.testing.assert_allclose(calls, np.arange(10) * 0.001)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": -0.001}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"control_period": 0.0}, "control_period"),
        ({"control_period": float("inf")}, "control_period"),
        ({"control_period": 0.0015}, "control_period"),  # not a multiple of dt
        ({"control_period": 0.0004}, "control_period"),  # shorter than dt
        ({"episode_duration": 0.0}, "episode_duration"),
        ({"params": "Table 2"}, "params"),
        ({"action_mode": "torque"}, "action_mode"),
        ({"rail_limits": (4.0, -2.0)}, "rail_limits"),
        ({"target": 9.0}, "target"),
        ({"render_mode": "ascii"}, "render_mode"),
    ],
)
def test_invalid_env_arguments_raise_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        DPCraneEnv(**kwargs)


@pytest.mark.parametrize(
    ("field", "value"),
    [("m_c", 0.0), ("m_h", -1.0), ("m_p", float("nan")), ("L1", 0.0), ("L2", float("inf")),
     ("g", -9.8), ("R", 0.0), ("r_p", 0.0), ("alpha1", -0.1), ("beta3", float("nan")),
     ("K_m", "strong")],
)  # fmt: skip
def test_invalid_params_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"CraneParams.{field}"):
        CraneParams(**{field: value})
    with pytest.raises(ValueError, match=field):
        TABLE2.replace(**{field: value})


def test_unknown_param_field_raises():
    with pytest.raises(ValueError, match="mass"):
        TABLE2.replace(mass=1.0)


# Bad actions ---------------------------------------------------------------------------
BAD_ACTIONS = [
    np.array([np.nan], dtype=np.float32),
    np.array([np.inf]),
    np.array([-np.inf]),
    np.array([0.1, 0.2], dtype=np.float32),
    np.array([[0.5]], dtype=np.float32),
    np.zeros(0, dtype=np.float32),
    "push",
    None,
    [1 + 1j],
    np.array([True]),
    np.array([object()]),
]


@pytest.mark.parametrize("bad", BAD_ACTIONS, ids=[f"bad{i}" for i in range(len(BAD_ACTIONS))])
def test_bad_action_raises_and_leaves_the_env_untouched(bad):
    env = DPCraneEnv()
    env.reset(seed=0)
    env.step(action(0.2))
    state, time = env.state, env.time
    with pytest.raises(ValueError, match="action"):
        env.step(bad)
    np.testing.assert_array_equal(env.state, state)
    assert env.time == time
    # The user can carry on, and the episode is the same as one without the bad call.
    reference = DPCraneEnv()
    reference.reset(seed=0)
    reference.step(action(0.2))
    np.testing.assert_array_equal(env.step(action(-0.3))[0], reference.step(action(-0.3))[0])


def test_non_finite_input_fn_keeps_state_and_time_consistent():
    """A NaN mid-period raises; the substeps already taken stay taken, state and time agree."""
    env = DPCraneEnv(perturbed=False)
    env.reset(seed=0)
    calls = []

    def input_fn(state, t):
        calls.append(t)
        return 50.0 if len(calls) <= 4 else float("nan")

    with pytest.raises(ValueError, match="non-finite"):
        env.step_with(input_fn)
    assert env.time == pytest.approx(0.004)
    reference = DPCraneEnv(perturbed=False, control_period=0.001)
    reference.reset(seed=0)
    for _ in range(4):
        reference.step_with(lambda state, t: 50.0)
    np.testing.assert_array_equal(env.state, reference.state)
    assert all(np.isfinite(env.step(action(0.0))[0]))


# Termination and truncation ---------------------------------------------------------------
def step_until_done(env, a=0.0, max_steps=2000):
    for _ in range(max_steps):
        obs, reward, terminated, truncated, info = env.step(action(a))
        assert env.observation_space.contains(obs) and np.isfinite(reward)
        if terminated or truncated:
            return obs, terminated, truncated, info
    raise AssertionError("episode did not end")


def test_termination_on_sway_limit():
    env = DPCraneEnv(perturbed=False)
    env.reset(options={"initial_state": [0.0, 0.0, 1.5, 3.0, 0.0, 0.0]})
    _, terminated, truncated, info = step_until_done(env)
    assert terminated and not truncated
    assert info["termination_reason"] == "sway_limit"
    assert max(abs(info["state"][2]), abs(info["state"][4])) >= math.pi / 2


@pytest.mark.parametrize(("start", "speed"), [(3.9, 2.0), (-1.9, -2.0)])
def test_termination_on_rail_limit(start, speed):
    env = DPCraneEnv(perturbed=False, rail_limits=(-2.0, 4.0))
    env.reset(options={"initial_state": [start, speed, 0.0, 0.0, 0.0, 0.0]})
    _, terminated, truncated, info = step_until_done(env)
    assert terminated and not truncated and info["termination_reason"] == "rail_limit"
    assert not (-2.0 <= info["state"][0] <= 4.0)


class HugeForce:
    """A matched disturbance that blows the integration up."""

    def __init__(self, value):
        self.value = value

    def force(self, t):
        return self.value


@pytest.mark.parametrize("value", [1e20, 1e308, float("nan")])
def test_termination_on_divergence_keeps_observations_finite(value):
    env = DPCraneEnv(matched_disturbance=HugeForce(value))
    env.reset(seed=0)
    obs, terminated, truncated, info = step_until_done(env)
    assert terminated and info["termination_reason"] == "non_finite_state"
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(info["state"]))


@pytest.mark.parametrize("env_id", list(crane_gym.ENV_IDS))
def test_truncation_at_ten_seconds_and_not_before(env_id):
    env = gym.make(env_id)
    env.reset(seed=0, options={"initial_state": PAPER_ZERO_STATE})
    zero = np.zeros(env.action_space.shape, dtype=np.float32)  # tuning envs take k gains
    for k in range(1, 1001):
        obs, _, terminated, truncated, info = env.step(zero)
        assert not terminated
        assert truncated == (k == 1000), k
    assert info["time"] == pytest.approx(10.0)


def test_truncation_follows_episode_duration_and_control_period():
    env = DPCraneEnv(control_period=0.02, episode_duration=1.0)
    env.reset(seed=0)
    flags = [env.step(action(0.0))[3] for _ in range(50)]
    assert flags == [False] * 49 + [True]


# Disturbances in the env ---------------------------------------------------------------
class RecordingUnmatched(UniformUnmatchedDisturbance):
    """Records every value the env samples, keyed by time."""

    capabilities = frozenset()  # sampled at every substep, not once per cell

    def __init__(self):
        super().__init__()
        self.log = {}

    def sample(self, t):
        values = super().sample(t)
        self.log[round(float(np.asarray(t).reshape(-1)[0]), 9)] = values[0].copy()
        return values


def test_unmatched_disturbance_is_independent_of_the_integrator_step():
    logs, infos = [], []
    for dt in (0.001, 0.0005):
        disturbance = RecordingUnmatched()
        env = DPCraneEnv(dt=dt, control_period=0.01, unmatched_disturbance=disturbance)
        env.reset(seed=11)
        infos.append(run(env, ACTIONS[:30])[3])
        logs.append(disturbance.log)
    common = sorted(set(logs[0]) & set(logs[1]))
    assert len(common) == 300  # every 1 ms substep time of the coarse run
    for t in common:
        np.testing.assert_array_equal(logs[0][t], logs[1][t])
    np.testing.assert_array_equal(infos[0], infos[1])
    assert len({tuple(v) for v in infos[0]}) == 30  # a new draw every 10 ms cell


def test_user_supplied_disturbances_are_used():
    env = DPCraneEnv(matched_disturbance=HugeForce(5.0), unmatched_disturbance=None)
    env.reset(seed=0)
    assert env.step(action(0.0))[4]["disturbance"]["matched"] == 5.0


def test_friction_in_info_opposes_velocity():
    env = DPCraneEnv()
    env.reset(seed=3)
    signs = set()
    for k in range(300):
        _, _, _, _, info = env.step(action(0.6 * math.sin(0.05 * k)))
        v, friction = info["state"][1], info["friction"]
        assert np.sign(friction) == np.sign(v)
        signs.add(np.sign(v))
    assert signs == {-1.0, 1.0}  # both directions were exercised


def test_observations_stay_inside_the_observation_space():
    env = DPCraneEnv()
    env.action_space.seed(0)
    env.reset(seed=0, options={"initial_state": PAPER_NONZERO_STATE})
    for _ in range(300):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            env.reset()
    # A fast swing near the sway limit is clipped into the box rather than escaping it.
    env.reset(options={"initial_state": [3.99, 0.0, 1.56, 60.0, -1.56, -60.0]})
    obs, *_ = env.step(action(1.0))
    assert env.observation_space.contains(obs)


# Rendering -------------------------------------------------------------------------------
def test_rgb_array_render_returns_uint8_frames_that_show_the_state():
    env = gym.make("DPCrane-v0", render_mode="rgb_array")
    env.reset(seed=0, options={"initial_state": PAPER_ZERO_STATE})
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[:2] == (500, 800)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 5  # something is drawn
    env.unwrapped.reset(options={"initial_state": [2.0, 0.0, 0.5, 0.0, -0.5, 0.0]})
    assert not np.array_equal(env.render(), frame)
    env.close()


def test_human_render_runs_headless():
    env = gym.make("DPCrane-v0", render_mode="human")
    env.reset(seed=0)
    for _ in range(3):
        env.step(action(0.5))
    assert env.render() is None
    env.close()
