"""The native vector envs, pinned to N scalar envs (as Gymnasium's test_cartpole_vector_equiv)."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from helpers import TERMINATING, BlowsUpInstanceZero

import crane_gym
from baselines import CLASSICAL_CONTROLLERS
from crane_gym import TABLE2, physics, straight_line
from crane_gym.disturbances import PaperMatchedDisturbance
from crane_gym.scenarios import SCENARIOS
from crane_gym.vector import DPCraneVectorEnv

#: Agreement required: |vector - scalar| <= TOL * (1 + |scalar|). Absolute for O(1)
#: signals; relative for large ones (a sliding variable of 1e3 differs in its last
#: bits when a (N, 6) @ (6,) product takes another BLAS path than (1, 6) @ (6,)).
TOL = 1e-12
#: ... over a run of a thousand steps, where those last-bit differences grow through the
#: sliding mode's switching (on one AMD EPYC machine to 6.5e-12 relative by step 842 of
#: a bang-bang run): two orders of margin above that, and still far below what a
#: difference in logic between the two paths gives.
LONG_RUN_TOL = 1e-9
N = 4
def assert_tree_close(expected, actual, path="info", tol=TOL):
    """Vector info dicts equal: same keys and masks, values within ``tol``."""
    assert expected.keys() == actual.keys(), (path, sorted(expected), sorted(actual))
    for key, want in expected.items():
        got = actual[key]
        where = f"{path}[{key!r}]"
        if isinstance(want, dict):
            assert_tree_close(want, got, where, tol)
            continue
        assert isinstance(got, np.ndarray), where
        assert (got.dtype, got.shape) == (want.dtype, want.shape), where
        if want.dtype == object:
            for w, g in zip(want, got):
                if isinstance(w, np.ndarray):
                    np.testing.assert_allclose(g, w, rtol=TOL, atol=TOL, err_msg=where)
                else:
                    assert w == g, where
        elif want.dtype == bool:
            np.testing.assert_array_equal(got, want, err_msg=where)
        else:
            np.testing.assert_allclose(got, want, rtol=tol, atol=tol, err_msg=where)


def scalar_and_vector(env_id, n=N, autoreset_mode=AutoresetMode.NEXT_STEP, **kwargs):
    scalar = SyncVectorEnv(
        [lambda: gym.make(env_id, **kwargs) for _ in range(n)], autoreset_mode=autoreset_mode
    )
    vector = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=autoreset_mode,
        **kwargs,
    )
    return scalar, vector


def run_pair(scalar, vector, steps, actions_fn, seed=0):
    """Step both with the same actions; returns the termination reasons seen and the
    numbers of terminations and truncations."""
    tol = LONG_RUN_TOL if steps >= 1000 else TOL
    want, got = scalar.reset(seed=seed), vector.reset(seed=seed)
    np.testing.assert_allclose(got[0], want[0], rtol=tol, atol=tol)
    assert_tree_close(want[1], got[1], "reset info", tol)
    rng = np.random.default_rng(seed)
    reasons, ends = set(), np.zeros(2, dtype=int)
    for step in range(steps):
        actions = actions_fn(rng, scalar.single_action_space.shape[0])
        want, got = scalar.step(actions), vector.step(actions)
        for name, w, g in zip(("obs", "reward", "terminated", "truncated"), want, got):
            assert g.shape == w.shape and g.dtype == w.dtype, (step, name)
            np.testing.assert_allclose(g, w, rtol=tol, atol=tol, err_msg=f"step {step} {name}")
        assert_tree_close(want[4], got[4], f"step {step} info", tol)
        ends += [want[2].sum(), want[3].sum()]
        reasons.update(r for r in want[4].get("termination_reason", []) if r)
    return reasons, ends


def bang_bang(rng, size=1):
    return np.sign(rng.uniform(-1, 1, (N, size))).astype(np.float32)


def uniform(rng, size=1):
    return rng.uniform(-1, 1, (N, size)).astype(np.float32)


# Pinned equality ------------------------------------------------------------------
#: Per id, what else it takes to end episodes under a paper controller: a residual
#: large enough to override the baseline; for gain tuning (the controller keeps the
#: crane well inside the rail) a rail edge that some random initial states lie beyond.
ENDING = {
    "DPCraneResidual-v0": {"residual_scale": 4.0},
    "DPCraneTuning-v0": {"rail_limits": (-0.04, 2.0)},
    "DPCraneGainSchedule-v0": {"rail_limits": (-0.04, 2.0)},
}
#: Reasons each id must have shown in the 1000 steps.
REASONS_SEEN = {"DPCraneTuning-v0": {"rail_limit"}, "DPCraneGainSchedule-v0": {"rail_limit"}}


@pytest.mark.parametrize("env_id", list(crane_gym.ENV_IDS))
def test_vector_env_equals_scalar_envs_through_terminations_and_autoresets(env_id):
    scalar, vector = scalar_and_vector(env_id, **{**TERMINATING, **ENDING.get(env_id, {})})
    assert isinstance(vector.unwrapped, DPCraneVectorEnv)
    reasons, (terminations, truncations) = run_pair(scalar, vector, 1000, bang_bang)
    assert REASONS_SEEN.get(env_id, {"rail_limit", "sway_limit"}) <= reasons
    assert terminations >= 1 and truncations >= 2


def _scenario_acted(name, info):
    """Each scenario visibly acts in the pinned runs (else the equality proves little)."""
    sc = SCENARIOS[name]
    if sc.parameter_ranges is not None:
        assert len(set(info["plant"]["L2"].tolist())) == N  # a different plant per instance
    if sc.wind is not None:
        assert (info["disturbance"]["wind"][info["_state"]] > 0).all()
    if sc.sensor_noise is not None or sc.sensor_delay:
        assert not np.array_equal(info["measured_state"], info["state"])
    if sc.rate_limit is not None:  # from 0 N at reset, bang-bang commands of 2.5 kN
        assert (np.abs(info["input"]) <= sc.rate_limit * info["time"] + 1e-9).all()
    if sc.reference == "s-curve":
        moving = info["time"] < sc.move_duration
        assert (info["reference"][moving, 1] != 0).any()


@pytest.mark.parametrize("env_id", ["DPCrane-v0", "DPCraneResidual-v0"])
@pytest.mark.parametrize("name", sorted(set(SCENARIOS) - {"default"}))  # default: above
def test_vector_env_equals_scalar_envs_under_every_scenario(env_id, name):
    """300 bang-bang steps through terminations and autoresets: the scenario's draws
    (initial state, plant, wind, sensor) and its reference, sensor and rate limit
    are the same in the native vector env as in N scalar envs (measured deviation:
    <= 7e-15 relative)."""
    kwargs = {**TERMINATING, **ENDING.get(env_id, {}), "scenario": name}
    scalar, vector = scalar_and_vector(env_id, **kwargs)
    _, (terminations, truncations) = run_pair(scalar, vector, 300, bang_bang)
    assert terminations + truncations >= 5
    vector.reset(seed=1)
    for _ in range(5):
        *_, info = vector.step(bang_bang(np.random.default_rng(1)))
    _scenario_acted(name, info)


@pytest.mark.parametrize("env_id", ["DPCraneNominal-v0", "DPCraneTuning-v0"])
def test_vector_env_equals_scalar_envs_under_the_stress_scenario(env_id):
    kwargs = {**TERMINATING, **ENDING.get(env_id, {}), "scenario": "stress"}
    scalar, vector = scalar_and_vector(env_id, **kwargs)
    run_pair(scalar, vector, 300, bang_bang)


def test_vector_env_equals_scalar_envs_with_default_settings():
    scalar, vector = scalar_and_vector("DPCrane-v0", n=N)
    _, (terminations, truncations) = run_pair(scalar, vector, 1002, uniform, seed=5)
    assert truncations >= 1  # the 10 s limit, then the autoreset step


def test_same_step_autoreset_equals_sync_vector_env():
    scalar, vector = scalar_and_vector(
        "DPCrane-v0", autoreset_mode=AutoresetMode.SAME_STEP, **TERMINATING
    )
    assert vector.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    reasons, (terminations, truncations) = run_pair(scalar, vector, 300, bang_bang)
    assert terminations >= 5


def test_per_instance_plants_and_voltage_mode_equal_scalar_envs():
    plants = [TABLE2.replace(m_p=2.0 + i, L2=0.2 + 0.1 * i) for i in range(N)]
    kwargs = {**TERMINATING, "action_mode": "voltage", "nominal_params": TABLE2}
    del kwargs["params"]
    scalar = SyncVectorEnv([lambda p=p: gym.make("DPCrane-v0", params=p, **kwargs) for p in plants])
    vector = DPCraneVectorEnv(N, params=plants, perturbed=True, **kwargs)
    run_pair(scalar, vector, 200, bang_bang)


def test_step_with_a_substep_controller_equals_scalar_step_with():
    def pd_law(state, t):  # works on (6,) and (N, 6) states alike
        return -400.0 * (state[..., 0] - 1.0) - 300.0 * state[..., 1] + 0.0 * t

    scalar = [gym.make("DPCrane-v0").unwrapped for _ in range(N)]
    vector = DPCraneVectorEnv(N)
    vector.reset(seed=3)
    for i, env in enumerate(scalar):
        env.reset(seed=3 + i)
    for _ in range(50):
        obs, reward, *_, info = vector.step_with(pd_law)
        for i, env in enumerate(scalar):
            o, r, *_, inf = env.step_with(pd_law)
            np.testing.assert_allclose(obs[i], o, rtol=TOL, atol=TOL)
            np.testing.assert_allclose(reward[i], r, rtol=TOL, atol=TOL)
            np.testing.assert_allclose(info["input"][i], inf["input"], rtol=TOL, atol=TOL)


# Conventions -----------------------------------------------------------------------
@pytest.mark.parametrize("env_id", list(crane_gym.ENV_IDS))
def test_make_vec_uses_the_native_vector_env(env_id):
    env = gym.make_vec(env_id, num_envs=3)
    single = gym.make(env_id)
    assert isinstance(env.unwrapped, DPCraneVectorEnv)
    assert env.single_observation_space == single.observation_space
    assert env.single_action_space == single.action_space
    assert env.observation_space.shape == (3, *single.observation_space.shape)
    assert env.action_space.shape == (3, *single.action_space.shape)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = env.reset(seed=1)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert info["_state"].all()


def test_instances_are_seeded_independently_and_reproducibly():
    env = DPCraneVectorEnv(3)
    obs_a, info_a = env.reset(seed=11)
    for _ in range(3):
        *_, step_a = env.step(np.zeros((3, 1), np.float32))
    obs_b, info_b = env.reset(seed=11)
    for _ in range(3):
        *_, step_b = env.step(np.zeros((3, 1), np.float32))
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(
        step_a["disturbance"]["unmatched"], step_b["disturbance"]["unmatched"]
    )
    states, draws = info_a["state"], step_a["disturbance"]["unmatched"]
    assert len({tuple(s) for s in states}) == 3 and len({tuple(d) for d in draws}) == 3
    single = gym.make("DPCrane-v0")
    _, single_info = single.reset(seed=12)
    np.testing.assert_array_equal(states[1], single_info["state"])


def test_partial_reset_and_reset_options_touch_only_the_masked_instances():
    env = DPCraneVectorEnv(3)
    env.reset(seed=0)
    env.step(np.full((3, 1), 0.5, np.float32))
    before = env.state
    mask = np.array([False, True, False])
    obs, info = env.reset(options={"reset_mask": mask, "initial_state": [0.1, 0, 0, 0, 0, 0]})
    np.testing.assert_array_equal(env.state[[0, 2]], before[[0, 2]])
    np.testing.assert_array_equal(env.state[1], [0.1, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(info["_state"], mask)
    assert info["time"][1] == 0.0 and info["state"][0].tolist() == [0.0] * 6
    env.reset(options={"target": [0.5, 1.0, 2.0]})
    np.testing.assert_array_equal(env.target, [0.5, 1.0, 2.0])


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"target": 9.0}, "target must lie on the rail"),
        ({"target": [1.0, 2.0]}, "options\\['target'\\] must"),
        ({"initial_state": [0.0] * 5}, "options\\['initial_state'\\] must"),
        ({"initial_state": [0, 0, 2.0, 0, 0, 0]}, "violates the constraints"),
        ({"reset_mask": np.array([1, 0, 1])}, "reset_mask"),
        ({"reset_mask": np.zeros(3, bool)}, "at least one"),
        ({"speed": 1}, "unknown reset option"),
    ],
)
def test_bad_reset_options_raise_and_change_nothing(options, match):
    env = DPCraneVectorEnv(3)
    env.reset(seed=0)
    before = env.state
    with pytest.raises(ValueError, match=match):
        env.reset(seed=1, options=options)
    np.testing.assert_array_equal(env.state, before)


@pytest.mark.parametrize(
    ("actions", "match"),
    [
        (np.zeros((4, 1), np.float32), r"shape \(3, 1\)"),
        (np.zeros((3, 2), np.float32), r"shape \(3, 1\)"),
        (np.zeros(3, complex), "real and numeric"),
        (np.array(["a", "b", "c"]), "real and numeric"),
    ],
)
def test_wrong_actions_raise(actions, match):
    env = DPCraneVectorEnv(3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(actions)


def test_nan_in_one_action_raises_and_corrupts_no_instance():
    env, twin = DPCraneVectorEnv(3), DPCraneVectorEnv(3)
    env.reset(seed=4)
    twin.reset(seed=4)
    bad = np.array([[0.2], [np.nan], [0.3]], np.float32)
    with pytest.raises(ValueError, match=r"instance\(s\) \[1\]"):
        env.step(bad)
    good = np.array([[0.2], [0.1], [0.3]], np.float32)
    for _ in range(5):
        a, b = env.step(good), twin.step(good)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[4]["state"], b[4]["state"])


def test_a_diverging_instance_terminates_alone():
    env = DPCraneVectorEnv(N, matched_disturbance=BlowsUpInstanceZero())
    twin = DPCraneVectorEnv(N)
    env.reset(seed=2)
    twin.reset(seed=2)
    actions = np.full((N, 1), 0.1, np.float32)
    steps = 0
    while steps < 4:
        obs, reward, terminated, truncated, info = env.step(actions)
        want = twin.step(actions)
        steps += 1
        assert np.isfinite(obs).all() and np.isfinite(info["state"]).all()
        np.testing.assert_array_equal(obs[1:], want[0][1:])
        if terminated[0]:
            break
    assert steps == 3 and terminated.tolist() == [True, False, False, False]
    assert info["termination_reason"][0] == "non_finite_state"
    assert info["time"][0] < 0.03  # frozen at its last finite substep
    env.step(actions)  # NEXT_STEP: instance 0 starts over, the others go on
    assert env.time[0] == 0.0 and env.time[1] == pytest.approx(0.04)


def test_disabled_autoreset_requires_a_masked_reset():
    env = DPCraneVectorEnv(2, autoreset_mode="Disabled", episode_duration=0.02)
    env.reset(seed=0)
    env.step(np.zeros((2, 1), np.float32))
    *_, truncated, _ = env.step(np.zeros((2, 1), np.float32))
    assert truncated.all()
    with pytest.raises(RuntimeError, match="reset the finished instances"):
        env.step(np.zeros((2, 1), np.float32))
    env.reset(options={"reset_mask": np.array([True, True])})
    env.step(np.zeros((2, 1), np.float32))


def test_attribute_access_is_per_instance_where_it_matters():
    env = DPCraneVectorEnv(2)
    env.reset(seed=0, options={"target": [1.0, 2.0]})
    assert env.get_attr("target") == (1.0, 2.0)
    assert env.get_attr("dt") == (0.001, 0.001)
    assert len(env.get_attr("state")) == 2 and env.get_attr("state")[0].shape == (6,)
    env.set_attr("reward_fn", env.reward_fn)
    with pytest.raises(ValueError, match="per-instance"):
        env.set_attr("state", None)
    assert env.call("reference_state")[1][0] == 2.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"num_envs": 0}, "num_envs"),
        ({"autoreset_mode": "sometimes"}, "autoreset_mode"),
        ({"params": [TABLE2]}, "sequence of 1"),
        ({"dt": -1.0}, "dt"),
        ({"max_episode_steps": 0}, "max_episode_steps"),
    ],
)
def test_bad_constructor_arguments_raise(kwargs, match):
    kwargs = {"num_envs": 2, **kwargs}
    with pytest.raises(ValueError, match=match):
        DPCraneVectorEnv(**kwargs)


def test_step_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        DPCraneVectorEnv(2).step(np.zeros((2, 1), np.float32))


# The straight-line fast path of the scalar env ------------------------------------
def wind_cases(rng, size=None):
    """The wind arguments of every mode (``physics.rk4_step``'s keywords): none, a
    held payload force, a held air speed with a drag gain (either sign of the
    relative speed: the payload moves at up to a few m/s here)."""
    return (
        {},
        {"payload_force": rng.normal(0.0, 10.0, size)},
        {"air_speed": rng.normal(0.0, 3.0, size), "drag_gain": float(rng.uniform(0.1, 1.0))},
    )


def test_straight_line_rk4_is_bit_for_bit_physics():
    rng = np.random.default_rng(0)
    plants = [TABLE2, TABLE2.replace(m_p=2.0, L1=1.0)]
    for plant, friction, voltage in [(plants[0], True, False), (plants[1], False, True)]:
        c = physics.coefficients(plant, friction=friction, voltage_input=voltage)
        for _ in range(200):
            state = tuple(rng.normal(0.0, 0.5, 6))
            u, t = float(rng.normal(0.0, 100.0)), float(rng.uniform(0.0, 10.0))
            d = tuple(rng.uniform(-0.1, 0.1, 3))
            for matched in (PaperMatchedDisturbance().force, None):
                for wind in wind_cases(rng):
                    wind = {k: float(v) for k, v in wind.items()}
                    want = physics.rk4_step(math, c, state, u, 0.001, t, matched, d, **wind)
                    got = straight_line.rk4_step(c, state, u, 0.001, t, matched, d, **wind)
                    assert got == want


def test_straight_line_code_is_traced_from_physics():
    source = straight_line.traced_source(wind="none")
    assert source.count("tanh(") == 12  # 3 per RK4 stage (friction)
    assert source.count("cos(") == 8 and source.count("sin(") == 8  # physics.trig: 2 each
    assert "pf" not in source and "pf" in straight_line.traced_source(wind="force")
    relative = straight_line.traced_source(wind="air speed")
    assert "d1, ws, kd, c_M_chp" in relative.splitlines()[0]  # the held wind arguments
    assert relative.count("abs(") == 4  # the drag of each stage's relative speed
    assert relative.count("cos(") == 8  # the payload speed reuses the stage's cosines
    baked = straight_line.traced_source("none", constants=physics.coefficients(TABLE2))
    assert "c_" not in baked and " 1.0 * " not in baked and " 0.0 * " not in baked  # folded
    with pytest.raises(ValueError, match="wind must be one of"):
        straight_line.traced_source(wind=True)


@pytest.mark.parametrize("num_envs", [1, 5])
def test_batched_control_affine_is_bit_for_bit_physics(num_envs):
    rng = np.random.default_rng(2)
    plants = [TABLE2.replace(m_p=1.0 + i, L2=0.2 + 0.1 * i) for i in range(num_envs)]
    shared = physics.coefficients(TABLE2, friction=False)
    per_instance = physics.stack_coefficients([physics.coefficients(p) for p in plants])
    for c in (shared, per_instance):
        names, key = ("th", "wh", "tp", "wp"), ("control_affine",)
        model = straight_line.BatchedFunction(physics.control_affine, names, c, num_envs, key)
        for _ in range(3):  # the buffers are reused between calls
            angles = tuple(rng.normal(0.0, 0.5, num_envs) for _ in range(4))
            want = physics.control_affine(np, c, *angles)
            for w, g in zip(want, model(*angles)):
                np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("num_envs", [1, 5])
def test_batched_straight_line_rk4_is_bit_for_bit_physics(num_envs):
    rng = np.random.default_rng(1)
    shared = physics.coefficients(TABLE2)
    plants = [TABLE2.replace(m_p=1.0 + i, L2=0.2 + 0.1 * i) for i in range(num_envs)]
    per_instance = physics.stack_coefficients(
        [physics.coefficients(p, friction=i % 2 == 0) for i, p in enumerate(plants)]
    )
    for c in (shared, per_instance):
        stepper = straight_line.BatchedRK4(c, num_envs)
        for matched in (PaperMatchedDisturbance().force, None):
            for wind in wind_cases(rng, num_envs):
                state = tuple(rng.normal(0.0, 0.5, num_envs) for _ in range(6))
                u, t = rng.normal(0.0, 100.0, num_envs), rng.uniform(0.0, 10.0, num_envs)
                d = tuple(rng.uniform(-0.1, 0.1, num_envs) for _ in range(3))
                want = physics.rk4_step(np, c, state, u, 0.001, t, matched, d, **wind)
                times = (t, t + 0.5 * 0.001, t + 0.001)
                stages = None if matched is None else tuple(matched(tt) for tt in times)
                for given in (matched, stages, matched):  # buffers are reused between calls
                    got = stepper(state, u, 0.001, t, given, d, **wind)
                    for w, g in zip(want, got):
                        np.testing.assert_array_equal(g, w)
                trig = physics.trig(np, state[2], state[4])  # as a controller hands it over
                stacked = np.stack(state)
                got = stepper.step_array(stacked, u, 0.001, t, matched, d, trig=trig, **wind)
                np.testing.assert_array_equal(got, np.stack(want))


@pytest.mark.parametrize("env_id", ["DPCraneResidual-v0", "DPCraneTuning-v0"])
def test_controller_loop_reuses_the_observation_evaluation_only_while_it_is_valid(env_id):
    """The observation's controller evaluation serves the next step's first substep (9
    fresh evaluations for 10 substeps) unless the gains changed since (tuning envs)."""
    env = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    ctrl = env.unwrapped.controller if hasattr(env, "unwrapped") else env.controller
    calls = []
    evaluate = ctrl.evaluate
    ctrl.evaluate = lambda *a, **k: calls.append(1) or evaluate(*a, **k)
    env.step(np.zeros(env.action_space.shape, np.float32))
    fresh_per_step = len(calls) - 1  # one more for the new observation
    assert fresh_per_step == (9 if env_id == "DPCraneResidual-v0" else 10)


def test_step_with_input_fn_cannot_modify_the_state_it_is_shown():
    env = DPCraneVectorEnv(2)
    env.reset(seed=0)

    def meddling(state, t):
        state[:, 0] = 100.0
        return np.zeros(2)

    with pytest.raises(ValueError, match="read-only"):
        env.step_with(meddling)


@pytest.mark.parametrize(("scenario", "shared"), [("default", True), ("noisy", False)])
def test_integrator_reuses_the_controllers_trigonometry_only_for_the_true_state(scenario, shared):
    """With a perfect sensor the controller evaluated the very state the integrator
    starts from, so its first RK4 stage takes the controller's sin/cos; with sensor
    noise the controller saw another state and nothing is shared."""
    env = gym.make_vec(
        "DPCraneResidual-v0", num_envs=3, vectorization_mode="vector_entry_point", scenario=scenario
    )
    env.reset(seed=0)
    env.step(np.zeros((3, 1), np.float32))
    kernels = env.unwrapped._rk4._buffers if hasattr(env, "unwrapped") else env._rk4._buffers
    assert (("accelerations", "none", "given trig") in kernels) == shared


def test_generated_integrator_source_is_inspectable():
    env = DPCraneVectorEnv(4)
    env.reset(seed=0)
    env.step(np.zeros((4, 1)))
    sources = env.integrator_sources()
    assert sources and all(src.startswith("def _kernel(") for src in sources.values())
    compile(next(iter(sources.values())), "<kernel>", "exec")  # it is the code that runs


# Classical controllers in the native controller-loop envs --------------------------------
@pytest.mark.parametrize("name", list(CLASSICAL_CONTROLLERS))
def test_native_vector_residual_env_equals_scalar_envs(name):
    kwargs = {**TERMINATING, **ENDING["DPCraneResidual-v0"]}
    scalar, vector = scalar_and_vector("DPCraneResidual-v0", baseline=name, **kwargs)
    _, (terminations, truncations) = run_pair(
        scalar, vector, 300, bang_bang
    )
    assert terminations + truncations >= 5
    kernels = vector.unwrapped._rk4._buffers
    assert ("accelerations", False, "given trig") not in kernels  # trig is None: computed


def test_native_vector_tuning_env_equals_scalar_envs_for_the_pd():
    kwargs = {**TERMINATING, "rail_limits": (-0.04, 2.0)}
    scalar, vector = scalar_and_vector(
        "DPCraneTuning-v0", baseline="pd", tunables=("kp", "kd"), **kwargs
    )
    run_pair(scalar, vector, 200, uniform)




# The levers of the controller-loop envs, native vector == scalar ----------------------------
LEVER_CASES = {
    "reference": ("DPCraneResidual-v0", {"residual": "reference", "reward": "paper"}),
    "switching": ("DPCraneResidual-v0", {"residual": "switching", "observe_plant": True}),
    "force-plant-paper": ("DPCraneResidual-v0", {"observe_plant": True, "reward": "paper"}),
    "residual-subtracted": (
        "DPCraneResidual-v0", {"baseline_subtracted": True, "residual": "reference"}
    ),
    "tuning-blend": (
        "DPCraneTuning-v0", {"tunables": ("theta", "lambda1", "surface_blend"),
                             "observe_plant": True},
    ),
    "tuning-subtracted": ("DPCraneTuning-v0", {"baseline_subtracted": True, "reward": "tracking"}),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(LEVER_CASES))
def test_native_vector_levers_equal_scalar_envs(case):
    """Every residual channel, reward, plant observation and the baseline twin, through
    terminations and autoresets."""
    env_id, kwargs = LEVER_CASES[case]
    scalar, vector = scalar_and_vector(env_id, **{**TERMINATING, **ENDING[env_id], **kwargs})
    _, (terminations, truncations) = run_pair(scalar, vector, 150, uniform)
    assert terminations + truncations >= N  # every instance ended an episode at least once


def test_native_vector_gain_schedule_env_equals_scalar_envs_as_the_shipped_agent_trains():
    """The shipped entry's env (agents/hyperparams/sac.yml): the positioning reward's
    excess over the twin and the schedule prior, per instance across terminations and
    autoresets."""
    import yaml

    entry = yaml.safe_load(open("agents/hyperparams/sac.yml"))["DPCraneGainSchedule-v0"]
    kwargs = {**entry["env_kwargs"], **TERMINATING, **ENDING["DPCraneGainSchedule-v0"]}
    kwargs["control_period"] = 0.05
    assert kwargs["reward"] == "positioning" and "prior" in kwargs
    scalar, vector = scalar_and_vector("DPCraneGainSchedule-v0", **kwargs)
    _, (terminations, truncations) = run_pair(scalar, vector, 120, uniform)
    assert terminations >= 1 and truncations >= 2


def test_native_vector_gain_schedule_env_equals_scalar_envs_on_the_motion_reward():
    """The peak-force term and the progress columns accrue per instance across
    terminations and autoresets, with the baseline twin subtracted, on the plant draws,
    the observation and the control period the shipped lever agent trains with."""
    kwargs = {**TERMINATING, **ENDING["DPCraneGainSchedule-v0"], "control_period": 0.05}
    scalar, vector = scalar_and_vector(
        "DPCraneGainSchedule-v0", reward="motion", baseline_subtracted=True,
        observe_plant=True, observe_progress=True, scenario="mismatch", **kwargs,
    )  # fmt: skip
    _, (terminations, truncations) = run_pair(scalar, vector, 120, uniform)
    assert terminations >= 1 and truncations >= 2
