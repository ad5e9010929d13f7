"""The learning tasks' levers: selectable rewards, the residual channels, the surface
schedule, safe ranges and the plant observation (crane_gym/envs/controller_loop.py,
crane_gym/envs/step_signals.py, crane_gym/envs/features.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import crane_gym  # noqa: F401  (registers the ids)
from baselines import NSSTC, make_controller
from baselines.design import designed_surface
from baselines.envs import make_tuning_env, make_tuning_vector
from baselines.params import TABLE3_STATE_FEEDBACK
from crane_gym import TABLE2, costs, physics
from crane_gym.envs import PAPER_NONZERO_STATE, PAPER_ZERO_STATE, DPCraneTuningEnv
from crane_gym.envs.features import (
    ACCELERATION_SCALE,
    DEFAULT_RANGES,
    SAFE_LIMITS,
    SAFE_RANGES,
    TIME_SCALE,
    TuningSpec,
)
from crane_gym.envs.step_signals import PresetReward, StepSignals, episode_return
from crane_gym.protocols import Capability
from crane_gym.recording import EpisodeRecorder, run_batch
from tools import lever_table

ZERO = {"initial_state": list(PAPER_ZERO_STATE), "target": 1.0}
NONZERO = {"initial_state": list(PAPER_NONZERO_STATE), "target": 1.0}


def _vector(env_id, num_envs, **kwargs):
    return gym.make_vec(
        env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
    ).unwrapped


def _scalar_episode(env, actions, options, seed=0):
    """Run one episode of a scalar env recording every substep; returns the return, the
    trajectory and whether it terminated."""
    ctrl = env.unwrapped.controller
    recorder = EpisodeRecorder(env.unwrapped, internals=lambda: {"xi": ctrl.xi})
    env.reset(seed=seed, options=options)
    total, k, terminated, truncated = 0.0, 0, False, False
    while not (terminated or truncated):
        _, r, terminated, truncated, _ = env.step(actions(k))
        total += r
        k += 1
    recorder.close()
    return total, recorder.trajectory(options["target"], terminated), terminated


# Rewards ----------------------------------------------------------------------------
def test_tracking_return_is_per_second_and_compares_across_control_periods():
    """Before the per-second accrual NSSTC scored about 50 times more at 1 ms than at
    50 ms; now both are the same integral of the cost, sampled differently."""
    returns = {}
    for period in (0.001, 0.05):
        env = gym.make("DPCraneResidual-v0", control_period=period, episode_duration=3.0)
        returns[period], _, _ = _scalar_episode(env, lambda k: np.zeros(1), ZERO)
    assert returns[0.001] == pytest.approx(returns[0.05], rel=0.05)
    assert returns[0.001] < 0


def _sway_residual(k):
    return np.array([0.6 * np.sin(0.05 * k)], dtype=np.float32)


@pytest.mark.parametrize("name", ["paper", "motion"])
def test_preset_return_equals_minus_horizon_times_the_episode_cost_of_the_1khz_record(name):
    preset = costs.PRESETS[name]
    env = gym.make("DPCraneResidual-v0", reward=name)
    horizon = env.unwrapped.episode_duration
    total, traj, terminated = _scalar_episode(env, _sway_residual, NONZERO)
    assert not terminated
    assert traj.t.size == env.unwrapped.max_substeps
    cost = costs.episode_cost(preset, traj, horizon)
    assert total == pytest.approx(-horizon * cost, rel=1e-9)
    assert total == pytest.approx(
        episode_return(preset, costs.cost_metrics(traj, horizon), horizon), rel=1e-9
    )


def test_a_step_pays_for_the_force_peak_it_makes():
    """The peak term is charged as the episode's peak grows: the step with the initial
    kick pays for all of it, and the charges add up to the episode's peak."""
    peak_only = costs.CostPreset("peak", weights={"peak_force": 1.0}, scales={"peak_force": 100.0})
    env = gym.make("DPCraneResidual-v0", reward=peak_only, episode_duration=2.0)
    ctrl = env.unwrapped.controller
    recorder = EpisodeRecorder(env.unwrapped, internals=lambda: {"xi": ctrl.xi})
    env.reset(seed=0, options=ZERO)
    rewards, truncated = [], False
    while not truncated:
        _, r, _, truncated, _ = env.step(np.zeros(1, dtype=np.float32))
        rewards.append(r)
    recorder.close()
    peak = np.max(np.abs(recorder.trajectory(1.0, False).force))
    assert sum(rewards) == pytest.approx(-2.0 * peak / 100.0, rel=1e-12)
    assert rewards[0] < 0.0 and rewards[0] == min(rewards)  # NSSTC's kick is at the start
    assert sum(r == 0.0 for r in rewards) > len(rewards) // 2  # no new peak, no charge


def _excess_case_actions(k):
    """Fast gains and the designed F early (a larger peak and sway than NSSTC's), then
    Table 3's slow end of the ranges: the running excess grows, then shrinks."""
    return np.full(7, 0.9 if k < 4 else -0.9, dtype=np.float32)


def test_positioning_return_is_its_cost_over_the_twins_on_the_1khz_records():
    """The excess terms accrue to the episode's excess over the baseline twin: the
    return is -H times the positioning cost of the episode (its excess metrics over
    NSSTC's episode on the same draw) minus NSSTC's own (no excess)."""
    horizon = 3.0
    kwargs = {"episode_duration": horizon, "control_period": 0.25}
    env = gym.make(
        "DPCraneGainSchedule-v0", reward="positioning", baseline_subtracted=True, **kwargs
    )
    total, traj, terminated = _scalar_episode(env, _excess_case_actions, NONZERO, seed=3)
    assert not terminated
    alone = gym.make("DPCraneGainSchedule-v0", reward="motion", **kwargs)
    neutral = alone.unwrapped.default_action
    _, base_traj, _ = _scalar_episode(alone, lambda k: neutral, NONZERO, seed=3)
    mine, base = costs.cost_metrics(traj, horizon), costs.cost_metrics(base_traj, horizon)
    excess = costs.excess_metrics(mine, base)
    assert excess["peak_force_excess"] > 0 and excess["mae_payload_excess"] > 0
    assert costs.excess_metrics(base, base) == {t: 0.0 for t in costs.EXCESS_TERMS}
    cost = costs.episode_cost("positioning", {**mine, **excess})
    base_cost = costs.episode_cost("positioning", {**base, **costs.excess_metrics(base, base)})
    assert total == pytest.approx(-horizon * (cost - base_cost), rel=1e-9)


def test_positioning_on_the_vector_env_equals_the_scalar_env():
    kwargs = {"reward": "positioning", "baseline_subtracted": True, "episode_duration": 2.0,
              "control_period": 0.25, "scenario": "mismatch"}  # fmt: skip
    vec = _vector("DPCraneGainSchedule-v0", 2, **kwargs)
    vec.reset(seed=[5, 6])
    rows = []
    for k in range(8):
        _, r, _, _, _ = vec.step(np.stack([_excess_case_actions(k), -_excess_case_actions(k)]))
        rows.append(r)
    for i, (seed, sign) in enumerate(((5, 1.0), (6, -1.0))):
        env = gym.make("DPCraneGainSchedule-v0", **kwargs)
        env.reset(seed=seed)
        scalar = [env.step(sign * _excess_case_actions(k))[1] for k in range(8)]
        np.testing.assert_allclose([row[i] for row in rows], scalar, rtol=1e-10, atol=1e-12)


def test_a_reward_priced_over_the_baseline_needs_the_twin():
    with pytest.raises(ValueError, match="pass baseline_subtracted=True"):
        gym.make("DPCraneGainSchedule-v0", reward="positioning")
    with pytest.raises(ValueError, match="pass baseline_subtracted=True"):
        _vector("DPCraneGainSchedule-v0", 2, reward="positioning")


def test_every_episode_pays_its_own_force_peak():
    """The running peak restarts with the episode: the same episode twice returns the
    same, each -H times its own motion cost."""
    env = gym.make("DPCraneGainSchedule-v0", reward="motion", episode_duration=1.0)
    half = np.zeros(7, dtype=np.float32)
    returns = []
    for _ in range(2):
        total, traj, terminated = _scalar_episode(env, lambda k: half, ZERO)
        assert not terminated
        assert total == pytest.approx(-1.0 * costs.episode_cost("motion", traj, 1.0), rel=1e-9)
        returns.append(total)
    assert returns[0] == returns[1]


@pytest.mark.parametrize("name", ["paper", "motion"])
def test_preset_return_of_the_vector_env_equals_the_episode_cost_of_its_record(name):
    kwargs = {} if name == "paper" else {"reward": name}
    env = make_tuning_vector(2, scenario="paper-nonzero", **kwargs)
    assert env.reward == name
    actions = np.array([[-1.0, 1.0], [1.0, -1.0]])
    record, returns = run_batch(
        env, [3, 3], lambda obs: actions, internals=lambda: {"xi": env.controller.xi}
    )
    for i in range(2):
        cost = costs.episode_cost(name, record.trajectory(i), env.episode_duration)
        assert returns[i] == pytest.approx(-env.episode_duration * cost, rel=1e-9)
    assert returns[0] != returns[1]


@pytest.mark.parametrize("name", ["paper", "motion"])
def test_a_terminated_episode_pays_the_stop_penalty_over_the_horizon(name):
    preset = costs.PRESETS[name]
    env = gym.make(
        "DPCraneResidual-v0", reward=name, max_force=2500.0, residual_scale=1.0,
        rail_limits=(-1.0, 1.5),
    )  # fmt: skip
    horizon = env.unwrapped.episode_duration
    total, traj, terminated = _scalar_episode(env, lambda k: np.ones(1), ZERO)
    assert terminated
    metrics = costs.cost_metrics(traj, horizon)
    assert 0.0 < metrics["unfinished"] < 1.0
    expected = episode_return(preset, metrics, horizon)
    assert total == pytest.approx(expected, rel=1e-9)
    parts = preset.contributions(metrics)
    stop = horizon * (parts["terminated"] + parts["unfinished"])
    assert stop >= horizon * preset.weights["terminated"] > 0.0
    assert total < -stop  # the measured terms come on top


def test_a_reward_callable_gets_the_steps_substep_signals():
    seen = []

    def reward(signals: StepSignals):
        seen.append((signals.state.shape, signals.active.all(), signals.dt))
        return PresetReward(costs.PAPER)(signals)

    mine = gym.make("DPCraneTuning-v0", reward=reward, scenario="paper-zero")
    paper = gym.make("DPCraneTuning-v0", scenario="paper-zero")
    mine.reset(seed=1)
    paper.reset(seed=1)
    for _ in range(20):
        a = np.array([0.3, -0.2], dtype=np.float32)
        assert mine.step(a)[1] == paper.step(a)[1]
    assert seen[0] == ((1, 10, 6), True, 0.001) and len(seen) == 20


def test_a_reward_mapping_is_its_preset_with_the_weights_changed():
    """The YAML form ``{"preset": ..., "weights": ...}`` earns what the replaced
    CostPreset earns, step by step, in the scalar and the vector env."""
    weights = {"mae_position": 2.0, "mae_payload": 0.0}
    spec = {"preset": "positioning", "weights": weights}
    preset = costs.POSITIONING.replace(weights=weights)
    kwargs = {"baseline_subtracted": True, "scenario": "paper-nonzero"}
    mine = gym.make("DPCraneGainSchedule-v0", reward=spec, **kwargs)
    theirs = gym.make("DPCraneGainSchedule-v0", reward=preset, **kwargs)
    plain = gym.make("DPCraneGainSchedule-v0", reward="positioning", **kwargs)
    vec = _vector("DPCraneGainSchedule-v0", 2, reward=spec, **kwargs)
    for env in (mine, theirs, plain):
        env.reset(seed=4)
    vec.reset(seed=[4, 4])
    mine_total = plain_total = 0.0
    for k in range(6):
        a = _excess_case_actions(k)
        r = mine.step(a)[1]
        assert r == theirs.step(a)[1]
        assert vec.step(np.stack([a, a]))[1] == pytest.approx([r, r], rel=1e-10, abs=1e-12)
        mine_total += r
        plain_total += plain.step(a)[1]
    assert abs(mine_total - plain_total) > 1e-6  # the weights took effect


def test_a_reward_mapping_without_excess_terms_needs_no_twin():
    """Excess weights at 0 price nothing over the twin; no weights keeps the preset."""
    spec = {"preset": "positioning", "weights": {"mae_payload_excess": 0, "peak_force_excess": 0}}
    env = gym.make("DPCraneGainSchedule-v0", reward=spec)  # no baseline_subtracted
    linear = costs.POSITIONING.replace(weights=spec["weights"])
    twin = gym.make("DPCraneGainSchedule-v0", reward=linear)
    env.reset(seed=2)
    twin.reset(seed=2)
    a = np.full(7, 0.5, dtype=np.float32)
    assert env.step(a)[1] == twin.step(a)[1] < 0.0
    plain = gym.make("DPCraneTuning-v0", reward={"preset": "paper", "weights": None})
    assert plain.unwrapped._reward_fn.name == "paper"


@pytest.mark.parametrize(
    "spec, match",
    [
        ({"preset": "bogus"}, "reward mapping takes"),
        ({"preset": "tracking"}, "reward mapping takes"),
        ({"preset": "paper", "scale": 2}, "reward mapping takes"),
        ({"preset": "paper", "weights": 1.0}, "must be a mapping"),
        ({"preset": "paper", "weights": {"mae_sway": 1.0}}, "no term"),
        ({"preset": "paper", "weights": {"mae_xi": -1.0}}, "weights of 'paper'.*finite and >= 0"),
        ({"preset": ["paper"]}, "reward mapping takes"),
    ],
)
def test_bad_reward_mappings_are_refused(spec, match):
    with pytest.raises(ValueError, match=match):
        gym.make("DPCraneTuning-v0", reward=spec)


def test_bad_rewards_are_refused_with_clear_errors():
    with pytest.raises(ValueError, match="reward must be one of"):
        gym.make("DPCraneResidual-v0", reward="bogus")
    with pytest.raises(ValueError, match="reward must be one of"):
        gym.make("DPCraneResidual-v0", reward=3)
    with pytest.raises(ValueError, match="cannot be accrued"):
        gym.make(
            "DPCraneResidual-v0",
            reward=costs.PAPER.replace(
                weights={"settling_time": 1.0}, scales={"settling_time": 1.0}
            ),
        )
    env = gym.make("DPCraneResidual-v0", reward=lambda s: np.zeros(3))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(1))
    with pytest.raises(ValueError, match="bool"):
        gym.make("DPCraneResidual-v0", baseline_subtracted=1)


def test_default_rewards_of_the_registered_ids():
    assert gym.make("DPCraneTuning-v0").unwrapped.reward == "paper"
    assert gym.make("DPCraneResidual-v0").unwrapped.reward == "tracking"
    assert _vector("DPCraneTuning-v0", 2).reward == "paper"
    assert _vector("DPCraneResidual-v0", 2).reward == "tracking"


def test_a_preset_with_the_xi_term_dropped_ignores_the_sliding_variable():
    preset = costs.PAPER.replace(weights={"mae_xi": 0.0})
    kwargs = {"scenario": "paper-zero"}
    full, dropped = (gym.make("DPCraneResidual-v0", reward=r, **kwargs) for r in ("paper", preset))
    full.reset(seed=0)
    dropped.reset(seed=0)
    for _ in range(30):
        r_full, r_dropped = full.step(np.zeros(1))[1], dropped.step(np.zeros(1))[1]
    assert r_dropped > r_full  # the xi term is a cost: without it the reward is higher


# Baseline subtraction -------------------------------------------------------------
NEUTRAL_CASES = [
    ("DPCraneResidual-v0", {"residual": "force"}),
    ("DPCraneResidual-v0", {"residual": "reference", "reward": "paper"}),
    ("DPCraneResidual-v0", {"residual": "switching"}),
    ("DPCraneTuning-v0", {"tunables": ("theta", "lambda2", "surface_blend")}),
    ("DPCraneTuning-v0", {"tunables": ("lambda1", "surface_blend"), "reward": "positioning"}),
]


def _neutral(env, size):
    return getattr(env, "default_action", np.zeros(size, dtype=np.float32))


@pytest.mark.parametrize(("env_id", "kwargs"), NEUTRAL_CASES)
def test_baseline_subtracted_reward_is_exactly_zero_for_the_neutral_action(env_id, kwargs):
    env = gym.make(env_id, baseline_subtracted=True, episode_duration=0.3, **kwargs).unwrapped
    action = _neutral(env, 1)
    if env_id == "DPCraneTuning-v0":  # the neutral action maps onto the defaults exactly
        values = env.tuning.values(action[None])
        assert {n: float(v[0]) for n, v in values.items()} == env.default_gains
    for seed in (0, 1, None, None):  # seeded and unseeded resets
        env.reset(seed=seed)
        done = False
        while not done:
            _, r, terminated, truncated, _ = env.step(action)
            assert r == 0.0
            done = terminated or truncated
    env.reset(seed=2)
    rewards = [env.step(np.full(action.shape, 0.9, np.float32))[1] for _ in range(20)]
    assert np.abs(rewards).max() > 0.0


@pytest.mark.parametrize(("env_id", "kwargs"), NEUTRAL_CASES)
def test_vector_baseline_subtracted_reward_is_exactly_zero_through_autoresets(env_id, kwargs):
    env = _vector(env_id, 3, baseline_subtracted=True, episode_duration=0.3, **kwargs)
    action = np.broadcast_to(_neutral(env, (3, 1)), (3, env.single_action_space.shape[0]))
    for seed in (0, None):
        env.reset(seed=seed)
        ends = 0
        for _ in range(70):  # 30 steps per episode: autoresets included
            _, r, terminated, truncated, _ = env.step(action)
            assert (r == 0.0).all()
            ends += int((terminated | truncated).sum())
        assert ends >= 6


def test_the_twin_follows_unseeded_resets_of_its_env():
    """Unseeded resets draw new starts; the twin starts where its env starts."""
    env = gym.make("DPCraneResidual-v0", baseline_subtracted=True).unwrapped
    env.reset(seed=4)
    starts = []
    for _ in range(3):
        env.reset()
        np.testing.assert_array_equal(env._twin.state, env.state)
        starts.append(env.state)
    assert not np.array_equal(starts[0], starts[1])


# The schedule prior ------------------------------------------------------------------
PRIOR = {
    "times": [0.0, 0.5, 2.0],
    "values": {"lambda1": [30.0, 10.0, 10.0], "surface_blend": [0.0, 0.2, 0.8]},
    "scale": 0.5,
}


def test_the_zero_action_plays_the_prior_and_an_action_moves_around_it():
    env = gym.make("DPCraneGainSchedule-v0", prior=PRIOR, control_period=0.25).unwrapped
    env.reset(seed=0)
    seen = []
    for k in range(10):
        action = np.zeros(7, dtype=np.float32)
        if k == 9:
            action[-1] = 1.0  # half the blend range above the prior's 0.8
        env.step(action)
        c = env.controller
        seen.append((c.lambda1.item(), c.surface_blend.item(), c.theta.item()))
    t = 0.25 * np.arange(10)
    knots = PRIOR["times"]
    lam, blend = (np.interp(t[:9], knots, PRIOR["values"][n]) for n in ("lambda1", "surface_blend"))
    np.testing.assert_allclose([s[0] for s in seen[:9]], lam)
    np.testing.assert_allclose([s[1] for s in seen[:9]], blend)
    assert {s[2] for s in seen} == {env.default_gains["theta"]}  # unnamed: at its default
    assert seen[9][1] == pytest.approx(1.0)  # 0.8 is 0.6 normalised; + 0.5 * 1, clipped


#: DPCraneGainSchedule-v0 tunes every NSSTC tunable.
TUNABLE_NAMES = NSSTC.TUNABLES


def test_a_prior_can_give_each_tunable_its_own_reach():
    """With a scale per tunable, the same action moves the blend by its own share of its
    range and lambda1 by its own."""
    scale = {**dict.fromkeys(TUNABLE_NAMES, 0.1), "surface_blend": 0.6}
    env = gym.make(
        "DPCraneGainSchedule-v0", prior={**PRIOR, "scale": scale}, control_period=0.25
    ).unwrapped
    env.reset(seed=0)
    assert env.tuning.names == TUNABLE_NAMES
    env.step(-np.ones(7, dtype=np.float32))  # at 0 s: lambda1 30, blend 0 in the prior
    c, low, high = env.controller, env.tuning.low, env.tuning.high
    assert c.lambda1.item() == pytest.approx(30.0 - 0.1 * 0.5 * (high[2] - low[2]))
    assert c.surface_blend.item() == pytest.approx(0.0)  # clipped at the range's bottom
    env.step(np.ones(7, dtype=np.float32))  # at 0.25 s: blend 0.1 in the prior
    assert c.surface_blend.item() == pytest.approx(0.1 + 0.6 * 0.5 * (high[6] - low[6]))


@pytest.mark.parametrize(
    ("prior", "match"),
    [
        ({"times": [0.0, 1.0]}, "'times' and 'values'"),
        ({**PRIOR, "times": [0.5, 1.0, 2.0]}, "start at 0 and increase"),
        ({**PRIOR, "times": [0.0, 1.0, 1.0]}, "start at 0 and increase"),
        ({**PRIOR, "scale": 0.0}, "scale must be finite and > 0"),
        ({**PRIOR, "scale": {"surface_blend": 0.5}}, "scale must name each of"),
        ({**PRIOR, "scale": dict.fromkeys(TUNABLE_NAMES, -1.0)}, "finite and > 0"),
        ({**PRIOR, "scale": "wide"}, "a number or a mapping"),
        ({**PRIOR, "values": {"kappa": [1, 2, 3]}}, "must map tunables"),
        ({**PRIOR, "values": {"lambda1": [1.0, 2.0]}}, "must be 3 finite numbers"),
        ({**PRIOR, "values": {"theta": [3.0, 4.0, 3.0]}}, r"must lie in its range \[2, 3\]"),
        ({**PRIOR, "extra": 1}, "unknown key"),
    ],
)
def test_a_bad_prior_is_refused(prior, match):
    with pytest.raises(ValueError, match=match):
        gym.make("DPCraneGainSchedule-v0", prior=prior)
    with pytest.raises(ValueError, match=match):
        _vector("DPCraneGainSchedule-v0", 2, prior=prior)


# The residual channels ---------------------------------------------------------------
def test_reference_offset_is_smooth_and_bounded_and_the_task_is_unchanged():
    env = gym.make(
        "DPCraneResidual-v0", residual="reference", scenario="paper-zero", reward="paper"
    ).unwrapped
    env.reset(seed=0)
    ch = env.channel
    rng = np.random.default_rng(0)
    offsets, rates, xis = [], [], []
    a = np.ones(1)
    for k in range(400):
        if k % 40 == 0:
            a = np.sign(rng.uniform(-1, 1, 1))
        obs, _, _, _, info = env.step(a)
        c = info["controller"]
        offsets.append(c["reference_offset"])
        rates.append(c["reference_offset_rate"])
        xis.append(c["xi"])
        np.testing.assert_allclose(obs[11:13], [ch.offset[0] / 0.5, ch.offset_rate[0] / 1.0],
                                   rtol=1e-6)  # fmt: skip
    reference, rate = ch.held(env.book.reference_state(), None)  # the internals' reference
    ev = env.controller.evaluate(env.book.measured, reference, rate)
    assert obs[10] == pytest.approx(ev.force[0] / 250.0, rel=1e-6)
    offsets, rates = np.array(offsets), np.array(rates)
    assert np.abs(offsets).max() <= ch.max_offset
    assert np.abs(rates).max() <= ch.max_offset_rate + 1e-12
    period = env.control_period
    assert np.abs(np.diff(rates)).max() <= ch.max_offset_acceleration * period + 1e-12
    assert np.abs(xis).max() < 50.0  # a continuous reference velocity: no sliding-variable jump
    # Holding the goal: the cart settles at target + offset; the task's error says so.
    for _ in range(900):
        obs, *_ = env.step(np.ones(1))
    assert ch.offset[0] == pytest.approx(0.5, abs=1e-6)
    assert env.state[0] == pytest.approx(1.5, abs=0.05)
    assert obs[0] == pytest.approx(env.state[0] - 1.0, abs=1e-6)


def test_switching_residual_enters_the_reaching_law():
    ctrl = make_controller("nsstc")
    state = np.array([[0.1, 0.2, 0.03, -0.1, 0.02, 0.05]])
    ref = np.array([[1.0, 0, 0, 0, 0, 0]])
    ctrl.reset(np.zeros((1, 6)), ref)
    plain = ctrl.evaluate(state, ref)
    ctrl.set_reaching_offset(7.5)
    shifted = ctrl.evaluate(state, ref)
    assert shifted.reaching[0] == pytest.approx(plain.reaching[0] + 7.5, rel=1e-12)
    assert shifted.u_sw[0] * shifted.gamma_b[0] == pytest.approx(shifted.reaching[0], rel=1e-12)
    assert shifted.u_eq[0] == plain.u_eq[0]
    with pytest.raises(ValueError, match="finite"):
        ctrl.set_reaching_offset(np.nan)
    ctrl.reset(np.zeros((1, 6)), ref)
    assert ctrl.reaching_offset[0] == 0.0
    env = gym.make("DPCraneResidual-v0", residual="switching", residual_scale=0.1).unwrapped
    env.reset(seed=0)
    info = env.step(np.array([0.5]))[4]
    bound = 0.1 * 250.0 * abs(env.controller.gamma_b0)
    assert info["controller"]["reaching_offset"] == pytest.approx(0.5 * bound)
    for name in ("lqr", "pd"):
        with pytest.raises(ValueError, match="reaching law"):
            gym.make("DPCraneResidual-v0", baseline=name, residual="switching")
    with pytest.raises(ValueError, match="residual must be one of"):
        gym.make("DPCraneResidual-v0", residual="voltage")
    with pytest.raises(ValueError, match="max_offset"):
        gym.make("DPCraneResidual-v0", residual="reference", max_offset=0.0)


# The surface schedule -----------------------------------------------------------------
def test_the_surface_blend_is_hurwitz_over_its_whole_range():
    A_lin, B0 = physics.linearize(TABLE2)
    F_table3 = np.array(TABLE3_STATE_FEEDBACK)
    F_designed = np.array(designed_surface(TABLE2).F)
    low, high = DEFAULT_RANGES["surface_blend"]
    for sigma in np.linspace(low, high, 1001):
        F = (1.0 - sigma) * F_table3 + sigma * F_designed
        assert np.linalg.eigvals(A_lin - np.outer(B0, F)).real.max() < -0.1


@pytest.mark.parametrize("name", ["ismc", "mstc", "nsstc"])
def test_the_surface_blend_interpolates_the_state_feedback_per_instance(name):
    rng = np.random.default_rng(0)
    states = rng.normal(0, [0.3, 0.2, 0.05, 0.1, 0.05, 0.1], (3, 6))
    ref = np.tile([1.0, 0, 0, 0, 0, 0], (3, 1))
    blended = make_controller(name, num_envs=3)
    blended.reset(states, ref)
    blended.set_tunables(surface_blend=np.array([0.0, 1.0, 0.25]))
    table3, designed = make_controller(name), make_controller(name, surface="designed")
    for i, other in enumerate((table3, designed)):  # sigma = 0, then 1
        other.reset(states[i : i + 1], ref[:1])
        want = other.evaluate(states[i : i + 1], ref[:1]).force[0]
        assert blended.evaluate(states, ref).force[i] == pytest.approx(want, rel=1e-12, abs=1e-12)
    F = blended.state_feedback
    np.testing.assert_allclose(F[2], 0.75 * F[0] + 0.25 * F[1], rtol=1e-12)
    with pytest.raises(ValueError, match="surface_blend"):
        blended.set_tunables(surface_blend=1.5)
    with pytest.raises(ValueError, match="<= 1"):
        TuningSpec.build(blended.TUNABLES, ("surface_blend",), {"surface_blend": (0.0, 2.0)})


# The blend force limit ---------------------------------------------------------------
def _limited_pair(states, ref, blend, peak):
    """An NSSTC with ``blend_force_limit`` (its episode peak set to ``peak``), one
    without, and one with no blend, each reset on ``states``."""
    n = len(states)
    pair = []
    for kwargs, sigma in (({"blend_force_limit": True}, blend), ({}, blend), ({}, 0.0)):
        ctrl = make_controller("nsstc", num_envs=n, **kwargs)
        ctrl.reset(states, ref)
        ctrl.set_tunables(surface_blend=sigma)
        pair.append(ctrl)
    pair[0].peak_command = np.asarray(peak, float)
    return pair


def test_the_blend_force_limit_keeps_the_force_within_the_peak_and_blends_as_far_as_it_may():
    rng = np.random.default_rng(3)
    n = 400
    states = rng.normal(0, [0.5, 0.3, 0.1, 0.3, 0.1, 0.3], (n, 6))
    ref = np.tile([1.0, 0, 0, 0, 0, 0], (n, 1))
    blend = rng.uniform(0.0, 1.0, n)
    limited, free, unblended = _limited_pair(states, ref, blend, rng.uniform(0, 60, n))
    u = limited.evaluate(states, ref).force
    u_free = free.evaluate(states, ref).force
    u0 = unblended.evaluate(states, ref).force
    bound = np.maximum(limited.peak_command, np.abs(u0))
    assert (np.abs(u) <= bound * (1 + 1e-12)).all()
    kept = np.abs(u_free) <= bound
    assert 0 < kept.sum() < n  # both cases occur
    np.testing.assert_allclose(u[kept], u_free[kept], rtol=1e-12, atol=1e-9)  # not held back
    # Held back only as far as the bound: the force sits on it, between u0 and u_free.
    np.testing.assert_allclose(np.abs(u[~kept]), bound[~kept], rtol=1e-9)
    assert (np.abs(u[~kept] - u0[~kept]) <= np.abs(u_free[~kept] - u0[~kept]) + 1e-9).all()


def test_the_blend_force_limit_tracks_the_episode_peak_and_changes_nothing_without_a_blend():
    ref = np.tile([1.0, 0, 0, 0, 0, 0], (2, 1))
    states = np.array([PAPER_ZERO_STATE, PAPER_NONZERO_STATE], dtype=float)
    limited = make_controller("nsstc", num_envs=2, blend_force_limit=True)
    plain = make_controller("nsstc", num_envs=2)
    for ctrl in (limited, plain):
        ctrl.reset(states, ref)
    peak = np.zeros(2)
    for _ in range(50):  # no blend: bit for bit NSSTC, while the peak is kept
        u = limited.compute(states, ref)
        assert np.array_equal(u, plain.compute(states, ref))
        peak = np.maximum(peak, np.abs(u))
        np.testing.assert_array_equal(limited.peak_command, peak)
    limited.reset(states, ref, mask=np.array([True, False]))
    assert limited.peak_command[0] == 0.0 and limited.peak_command[1] == peak[1]
    with pytest.raises(ValueError, match="blend_force_limit"):
        make_controller("nsstc", blend_force_limit="yes")


def test_the_blend_force_limit_leaves_unblended_rows_and_a_zero_slope_as_nsstc():
    """In a blended batch under the limit, rows without a blend and a row at the target
    (where the two surfaces' feedback agree) get NSSTC's force bit for bit."""
    rng = np.random.default_rng(5)
    states = rng.normal(0, [0.5, 0.3, 0.1, 0.3, 0.1, 0.3], (4, 6))
    ref = np.tile([1.0, 0, 0, 0, 0, 0], (4, 1))
    states[3] = ref[3]  # zero error: F e is zero for every blend
    limited, _, unblended = _limited_pair(states, ref, np.array([0.7, 0.0, 0.0, 0.9]), 5.0)
    assert limited._blended
    u = limited.evaluate(states, ref).force
    u0 = unblended.evaluate(states, ref).force
    assert np.isfinite(u).all()
    np.testing.assert_array_equal(u[1:], u0[1:])


def _blended_peak(blend: float, **kwargs) -> float:
    """The force peak of paper-nonzero's seed 5 under NSSTC with ``blend`` from the
    second 250 ms agent step on (none over the first, so the initial kick is NSSTC's)."""
    from crane_gym.metrics import episode_metrics

    env = _vector(
        "DPCraneGainSchedule-v0", 1, scenario="paper-nonzero", control_period=0.25, **kwargs
    )
    gains = {k: np.full(1, float(v)) for k, v in env.default_gains.items()}
    steps = [0]

    def act(obs):
        sigma = 0.0 if steps[0] == 0 else blend
        steps[0] += 1
        return env.tuning.normalized({**gains, "surface_blend": np.full(1, sigma)})

    record, _ = run_batch(env, [5], act, record_internals=())
    env.close()
    return episode_metrics(record.trajectory(0))["peak_force"]


def test_the_blend_force_limit_holds_a_full_blend_to_nsstcs_peak_on_paper_nonzeros_start():
    """On paper-nonzero's start a full blend from the second agent step raises the
    force peak above NSSTC's; with the limit it stays at NSSTC's."""
    nsstc = _blended_peak(0.0)
    assert _blended_peak(1.0) > 1.2 * nsstc
    limited = _blended_peak(1.0, controller_kwargs={"blend_force_limit": True})
    assert limited <= nsstc * (1 + 1e-9)


def test_the_blend_force_limit_plays_the_same_episode_in_the_scalar_and_the_vector_env():
    kwargs = dict(
        scenario="paper-nonzero",
        control_period=0.25,
        tunables=["surface_blend"],
        controller_kwargs={"blend_force_limit": True},
    )
    actions = lambda k: np.array([0.6 if k % 3 else 1.0], dtype=np.float32)  # noqa: E731
    scalar = gym.make("DPCraneGainSchedule-v0", **kwargs)
    _, traj, _ = _scalar_episode(scalar, actions, NONZERO, seed=4)
    vector = _vector("DPCraneGainSchedule-v0", 1, **kwargs)
    steps = [0]

    def act(obs):
        a = actions(steps[0])[None]
        steps[0] += 1
        return a

    record, _ = run_batch(vector, [4], act, record_internals=(), options=NONZERO)
    mine = record.trajectory(0)
    np.testing.assert_allclose(mine.force, traj.force, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(mine.state, traj.state, rtol=1e-12, atol=1e-12)


# Safe ranges -------------------------------------------------------------------------
def test_the_safe_ranges_keep_the_heavy_payload_bounded_and_the_default_ones_do_not():
    (lo, hi), gammas = SAFE_RANGES["theta"], SAFE_RANGES["gamma"]
    rows = lever_table.safety_rows(thetas=(lo, hi, DEFAULT_RANGES["theta"][1]), gammas=gammas)

    def safe(r):
        return not r["reason"] and all(r[k] <= v for k, v in SAFE_LIMITS.items())

    inside = [r for r in rows if lo <= r["theta"] <= hi]
    assert len(inside) == 8 and all(safe(r) for r in inside)
    assert not any(safe(r) for r in rows if r["theta"] > hi)
    spec = TuningSpec.build(("theta", "gamma", "lambda1"), ("theta", "lambda1"), "safe")
    assert spec.low.tolist() == [2.0, 0.0] and spec.high.tolist() == [3.0, 60.0]
    with pytest.raises(ValueError, match='"safe"'):
        TuningSpec.build(("theta",), ("theta",), "unsafe")
    assert make_tuning_env(ranges="safe").tuning.high[0] == 3.0


# The plant observation ------------------------------------------------------------------
class _ConstantForce:
    capabilities = (Capability.TIME_ONLY,)

    def __init__(self, value):
        self.value = value

    def force(self, t):
        return self.value if isinstance(t, float) else np.full(np.shape(t), self.value)


def test_the_plant_columns_reveal_a_constant_matched_disturbance():
    env = gym.make(
        "DPCraneResidual-v0",
        scenario="paper-zero",
        perturbed=False,
        matched_disturbance=_ConstantForce(-20.0),
        observe_plant=True,
    ).unwrapped
    obs, _ = env.reset(seed=0)
    assert env.observation_space.shape == (14,)
    assert env.observation_names[-3:] == (
        "uncertainty_force_fraction", "mean_force_fraction", "cart_acceleration"
    )  # fmt: skip
    np.testing.assert_array_equal(obs[-3:], 0.0)  # nothing stepped yet
    estimates = []
    forces = []
    env.add_substep_listener(lambda s, u, t, d: forces.append(u))
    for _ in range(300):
        v0 = env.measured_state[1]
        forces.clear()
        obs, *_ = env.step(np.zeros(1))
        estimates.append(obs[-3] * 250.0)
        assert obs[-2] == pytest.approx(np.mean(forces) / 250.0, rel=1e-5, abs=1e-7)
        accel = (env.measured_state[1] - v0) / env.control_period / ACCELERATION_SCALE
        assert obs[-1] == pytest.approx(accel, rel=1e-5, abs=1e-7)
    assert np.mean(estimates[100:]) == pytest.approx(-20.0, rel=0.02)
    classical = gym.make("DPCraneResidual-v0", baseline="lqr", observe_plant=True)
    classical.reset(seed=0)
    assert classical.step(np.zeros(1))[0][-3] == 0.0  # no sliding surface: no estimate


def test_observe_plant_is_off_by_default_so_the_shipped_observations_stay_valid():
    assert gym.make("DPCraneResidual-v0").observation_space.shape == (11,)
    assert gym.make("DPCraneTuning-v0").observation_space.shape == (13,)
    assert gym.make("DPCraneTuning-v0", observe_plant=True).observation_space.shape == (16,)
    assert gym.make("DPCraneTuning-v0", observe_progress=True).observation_space.shape == (15,)


def test_the_progress_columns_are_the_elapsed_time_and_each_episodes_own_peak_force():
    env = gym.make(
        "DPCraneGainSchedule-v0", scenario="paper-zero", control_period=0.05,
        observe_plant=True, observe_progress=True,
    ).unwrapped  # fmt: skip
    assert env.observation_names[-2:] == ("elapsed_time", "peak_force_fraction")
    forces = []
    env.add_substep_listener(lambda s, u, t, d: forces.append(abs(u)))
    peaks = []
    # Episode 2 is far gentler than episode 1, so a peak carried over would show.
    for blend in (1.0, 0.0):
        obs, _ = env.reset(seed=0)
        np.testing.assert_array_equal(obs[-2:], 0.0)
        forces.clear()
        action = env.default_action.copy()
        action[env.tuning.names.index("surface_blend")] = 2.0 * blend - 1.0
        for k in range(1, 31):
            obs, *_ = env.step(action)
            assert obs[-2] == pytest.approx(k * 0.05 / TIME_SCALE, rel=1e-6)
            assert obs[-1] == pytest.approx(max(forces) / 250.0, rel=1e-6)
        peaks.append(obs[-1])
    assert peaks[0] > 1.5 * peaks[1]


def test_progress_bounds_and_validation():
    with pytest.raises(ValueError, match="observe_progress"):
        gym.make("DPCraneTuning-v0", observe_progress="yes")
    env = gym.make("DPCraneResidual-v0", observe_progress=True)
    assert env.observation_space.high[-2:].tolist() == [10.0, 2.0]


# The lever table in the docstring --------------------------------------------------------
def test_the_docstring_lever_table_is_what_the_command_computes():
    doc = DPCraneTuningEnv.__doc__
    assert lever_table.BEGIN in doc, "run: python -m tools.lever_table"
    assert lever_table.docstring_table(doc) == lever_table.lever_table(), (
        "stale: run python -m tools.lever_table"
    )


# The lever frontier (tools/lever_frontier.py) -----------------------------------------
def test_a_zero_blend_schedule_is_nsstc_alone_and_a_late_blend_moves_the_cart_sooner():
    from crane_gym.metrics import episode_metrics
    from tools import lever_frontier as lf

    runner = lf.ScheduleRunner("paper-zero", 2)
    try:
        knots = len(lf.KNOTS)
        schedules = np.vstack([np.zeros(knots), np.full(knots, 1.0)])
        schedules[1, :3] = 0.0  # Table 3's F for the first second, then the designed one
        m = runner.metrics(schedules, [5, 5])
    finally:
        runner.close()
    alone = _vector(
        "DPCraneResidual-v0", 1, scenario="paper-zero", control_period=lf.CONTROL_PERIOD
    )
    record, _ = run_batch(alone, [5], record_internals=())
    nsstc = episode_metrics(record.trajectory(0))
    for name in lf.CRITERIA:  # NSSTC alone, through another env and channel
        assert m[name][0] == pytest.approx(nsstc[name], rel=1e-12)
    assert m["mae_position"][1] < 0.9 * m["mae_position"][0]
    assert m["peak_force"][1] == pytest.approx(m["peak_force"][0])  # the kick is Table 3's


def test_the_kick_channel_is_nsstc_over_the_first_agent_step_and_its_own_after():
    """A ``kick`` row runs NSSTC alone over the first agent step whatever its gains and
    blend, and the same row without it does not; from the second step on its own
    schedule acts."""
    from tools import lever_frontier as lf

    spec = lf.agent_spec()
    wild = np.array([spec.low[spec.names.index(g)] for g in lf.GAINS])  # far from Table 3
    runner = lf.ScheduleRunner("paper-zero", 3)
    try:
        knots = np.vstack([np.zeros(len(lf.KNOTS)), np.ones((2, len(lf.KNOTS)))])
        gains = np.vstack([runner.table3, wild, wild])
        record = runner.run(knots, [3, 3, 3], gains, np.array([False, True, False]))
        first = int(np.sum(record.t < lf.CONTROL_PERIOD - 1e-9))  # substeps of step one
        forces = record.force
        starts = lf._nsstc_start("kick", 2, 3), lf._nsstc_start("full", 2, 3)
    finally:
        runner.close()
    np.testing.assert_array_equal(forces[1][:first], forces[0][:first])
    assert np.abs(forces[2][:first] - forces[0][:first]).max() > 1.0
    assert np.abs(forces[1][first:] - forces[0][first:]).max() > 1.0
    assert starts[0].tolist() == [False] * 2 + [True] * 3 and not starts[1].any()


def test_the_frontier_score_penalises_payload_and_peak_only_past_their_bounds():
    from tools import lever_frontier as lf

    rel = {
        "mae_position": np.array([-0.2, -0.2, -0.2, -0.3]),
        "mae_payload": np.array([-0.05, 0.0, -0.05, -0.05]),
        "peak_force": np.array([0.0, 0.0, 0.1, 0.0]),
    }
    score = lf._score(rel)
    assert score[0] == pytest.approx(-0.2)
    assert score[1] == pytest.approx(-0.2 + lf.PENALTY * lf.PAYLOAD_MARGIN)
    assert score[2] == pytest.approx(-0.2 + lf.PENALTY * 0.1)
    assert np.argmin(score) == 3


def test_the_full_frontier_score_prices_the_agents_cost_and_misses_only_past_the_criteria():
    from tools import lever_frontier as lf

    gain = -(lf.LEVER_POSITION_GAIN + lf.POSITION_MARGIN)
    rel = {
        "mae_position": np.array([gain - 0.1, gain + 0.05, gain, gain, gain - 0.1]),
        "mae_payload": np.array([-0.05, -0.05, 0.0, -0.05, -0.05]),
        "peak_force": np.array([-0.2, 0.0, 0.0, 0.1, -0.2]),
    }
    cost = np.array([-0.03, -0.03, -0.03, -0.03, -0.06])
    score = lf._full_score(rel, cost)
    # Beating a bound earns nothing: only the agent's cost is left.
    assert score[0] == pytest.approx(-0.03)
    assert score[1] == pytest.approx(-0.03 + lf.PENALTY * 0.05)
    assert score[2] == pytest.approx(-0.03 + lf.PENALTY * lf.PAYLOAD_MARGIN)
    assert score[3] == pytest.approx(-0.03 + lf.PENALTY * 0.1)
    assert score[4] == pytest.approx(-0.06)
    assert np.argmin(score) == 4


def test_the_full_frontier_holds_criteria_to_nsstc_and_its_cost_to_the_tuned_gains(monkeypatch):
    """Each row's metrics are its theta, so a swapped reference row shows in the result."""
    from tools import lever_frontier as lf

    class TaggedRunner:
        def __init__(self, scenario, num_envs):
            self.table3 = np.array([3.0, 50.0, 30.0, 30.0, 20.0, 5.0])

        def metrics(self, schedules, seeds, gains, nsstc_start=None):
            return {m: gains[:, 0].copy() for m in lf.METRICS}

        def close(self):
            pass

    tuned = (np.array([4.0, 50.0, 30.0, 30.0, 20.0, 5.0]), np.zeros(len(lf.KNOTS)))
    monkeypatch.setattr(lf, "ScheduleRunner", TaggedRunner)
    monkeypatch.setattr(lf, "tuned_schedule", lambda scenario: tuned)
    found = (np.array([2.0, 50.0, 30.0, 30.0, 20.0, 5.0]), np.zeros(len(lf.KNOTS)))
    cells = lf.evaluate("paper-nonzero", found, lf.Search(eval_seeds=12), "full")
    for m in lf.CRITERIA:  # 2 against NSSTC's 3
        assert cells[m]["relative"].mean == pytest.approx(2.0 / 3.0 - 1.0)
    assert cells[lf.LEVER_COST]["relative"].mean == pytest.approx(2.0 / 4.0 - 1.0)
    assert set(lf.evaluate("paper-nonzero", found, lf.Search(eval_seeds=12), "blend")) == set(
        lf.CRITERIA
    )


def test_the_frontier_runs_at_the_shipped_agents_step_on_its_reward():
    import yaml

    from agents.tuning.report import CAMPAIGNS
    from tools import lever_frontier as lf

    hyperparams = yaml.safe_load((lf.ROOT / "agents" / "hyperparams" / "sac.yml").read_text())
    entry = hyperparams["DPCraneGainSchedule-v0"]
    assert entry["env_kwargs"]["control_period"] == lf.CONTROL_PERIOD
    # The verdict, the frontier and the yardstick's tuning all price the agent's reward.
    assert entry["env_kwargs"]["reward"] == lf.LEVER_REWARD == CAMPAIGNS["lever"].cost
    assert lf.LEVER_COST == f"cost_{lf.LEVER_REWARD}"


def test_the_full_frontier_searches_the_agents_ranges_and_holds_the_best_fixed_gains():
    """The full channel's cube maps onto the agent's ranges, and the yardstick row it is
    scored against is ``nsstc-tuned-schedule`` as the benchmark runs it."""
    from agents.benchmark import TUNED_DIR
    from agents.policies import read_baseline_file
    from crane_gym.metrics import episode_metrics
    from tools import lever_frontier as lf

    runner = lf.ScheduleRunner("paper-nonzero", 2)
    try:
        space = lf._Candidates("full", runner.table3)
        dim = len(lf.GAINS) + len(lf.KNOTS)
        gains, knots = space.split(np.vstack([np.zeros(dim), np.ones(dim)]))
        spec = lf.agent_spec()
        for j, g in enumerate(lf.GAINS):
            k = spec.names.index(g)
            assert (gains[0, j], gains[1, j]) == (spec.low[k], spec.high[k])
        assert gains[1, 0] == 3.0  # theta stays inside the safe range
        assert knots.tolist() == [[0.0] * len(lf.KNOTS), [1.0] * len(lf.KNOTS)]
        tuned_gains, tuned_knots = lf.tuned_schedule("paper-nonzero")
        nsstc_knots = np.zeros((1, len(lf.KNOTS)))
        m = runner.metrics(
            np.vstack([nsstc_knots, tuned_knots[None]]),
            [7, 7],
            np.vstack([runner.table3[None], tuned_gains[None]]),
        )
    finally:
        runner.close()
    kwargs, _ = read_baseline_file(TUNED_DIR / "paper-nonzero" / "schedule" / "best.yml", "nsstc")
    alone = _vector(
        "DPCraneResidual-v0",
        1,
        scenario="paper-nonzero",
        control_period=lf.CONTROL_PERIOD,
        controller_kwargs=kwargs,
    )
    record, _ = run_batch(alone, [7], record_internals=())
    tuned = episode_metrics(record.trajectory(0))
    for name in lf.CRITERIA:
        assert m[name][1] == pytest.approx(tuned[name], rel=1e-9)
    # The agent's cost prices the excess over NSSTC's episode (the batch's first block).
    nsstc = _vector(
        "DPCraneResidual-v0", 1, scenario="paper-nonzero", control_period=lf.CONTROL_PERIOD
    )
    base_record, _ = run_batch(nsstc, [7], record_internals=())
    horizon = alone.episode_duration
    mine = costs.cost_metrics(record.trajectory(0), horizon)
    base = costs.cost_metrics(base_record.trajectory(0), horizon)
    cost = costs.episode_cost(lf.LEVER_REWARD, {**mine, **costs.excess_metrics(mine, base)})
    assert m[lf.LEVER_COST][1] == pytest.approx(cost, rel=1e-9)
    assert m[lf.LEVER_COST][0] == pytest.approx(
        costs.episode_cost(lf.LEVER_REWARD, {**base, **costs.excess_metrics(base, base)}), rel=1e-9
    )
    with pytest.raises(ValueError, match="repeat one block"):
        lf._block_size([7, 8, 8, 7])


# The first prior (tools/lever_prior.py) ------------------------------------------------
def test_a_kick_schedule_as_a_prior_plays_the_same_episode_as_the_frontier_runs_it():
    """The page's evaluation describes the env the agent acts in: the ``kick`` schedule
    through ``ScheduleRunner`` and its ``prior=`` under the zero action agree."""
    from crane_gym.metrics import episode_metrics
    from tools import lever_frontier as lf
    from tools import lever_prior

    gains, knots = lever_prior.rounded(
        np.array([2.61, 37.3, 8.34, 18.5, 15.4, 1.14]),
        np.array([0.5, 0.09, 0.02, 1.0, 0.98, 0.82, 0.39, 0.84, 0.95]),
    )
    runner = lf.ScheduleRunner("paper-nonzero", 1)
    try:
        m = runner.metrics(knots[None], [9], gains[None], np.array([True]))
    finally:
        runner.close()
    prior = {**lever_prior.as_prior(gains, knots), "scale": 0.5}
    env = _vector(
        "DPCraneGainSchedule-v0",
        1,
        scenario="paper-nonzero",
        control_period=lf.CONTROL_PERIOD,
        prior=prior,
    )
    record, _ = run_batch(env, [9], lambda obs: np.zeros((1, 7)), record_internals=())
    mine = episode_metrics(record.trajectory(0))
    for name in lf.CRITERIA:
        assert mine[name] == pytest.approx(m[name][0], rel=1e-9)


def _schedule_agent_kwargs() -> dict:
    import yaml

    from tools import lever_ceiling

    entry = yaml.safe_load((lever_ceiling.ROOT / "agents" / "hyperparams" / "sac.yml").read_text())
    return entry["DPCraneGainSchedule-v0"]["env_kwargs"]


def test_the_gain_schedule_agent_acts_around_the_prior_its_page_found():
    from tools import lever_ceiling

    env_kwargs = _schedule_agent_kwargs()
    prior = dict(env_kwargs["prior"])
    assert lever_ceiling.DOC.exists(), f"run: {lever_ceiling.COMMAND}"
    prior.pop("scale")
    assert prior == lever_ceiling.page_prior(lever_ceiling.DOC.read_text()), (
        f"sac.yml's prior is not the one {lever_ceiling.COMMAND} found"
    )
    assert env_kwargs["controller_kwargs"] == lever_ceiling.LIMIT


def test_the_joint_search_finds_one_schedule_for_all_scenarios(monkeypatch):
    """``search_jointly`` minimises the scenarios' scores together: with one scenario
    wanting a first blend of 0.2 and another 0.8, it settles between them."""
    from tools import lever_frontier as lf

    wanted = {"paper-zero": 0.2, "mismatch": 0.8}

    class Scorer:
        def __init__(self, scenario, s, channel):
            self.target = wanted[scenario]

        def __call__(self, gains, knots):
            return (knots[:, 0] - self.target) ** 2

        def close(self):
            pass

    monkeypatch.setattr(lf, "_ScenarioScorer", Scorer)
    s = lf.Search(full_iterations=15)
    _, alone = lf.search("paper-zero", s, "kick")
    _, joint = lf.search_jointly(list(wanted), s, "kick")
    assert alone[0] == pytest.approx(0.2, abs=0.05)
    assert joint[0] == pytest.approx(0.5, abs=0.05)


def test_the_frontier_figure_draws_the_blend_as_applied():
    """Held over each agent step; a ``kick`` schedule's first step is NSSTC's (no blend)."""
    from tools import lever_frontier as lf

    knots = np.linspace(0.2, 1.0, len(lf.KNOTS))
    t = np.array([0.0, 0.1, 0.25, 0.3, 0.5, 0.74, 9.0])
    held = np.interp([0.0, 0.0, 0.25, 0.25, 0.5, 0.5, 9.0], lf.KNOTS, knots)
    np.testing.assert_allclose(lf.applied_blend(t, knots, "full"), held)
    np.testing.assert_allclose(lf.applied_blend(t, knots, "kick"), [0, 0, *held[2:]])


# How far the channel reaches (tools/lever_ceiling.py) ----------------------------------
def test_the_ceilings_joint_schedule_is_the_episode_the_agents_env_plays_under_the_zero_action():
    """The ceiling page's joint schedule (read back from its ``prior:`` block, run with
    the gains given per gain knot and the blend force limit) is the episode the agent's
    env plays under the zero action, with sac.yml's prior and controller keywords."""
    from crane_gym.metrics import episode_metrics
    from tools import lever_ceiling as lc
    from tools import lever_frontier as lf

    gains, knots = lc.page_schedule()
    runner = lf.ScheduleRunner("paper-nonzero", 1, lc.LIMIT)
    try:
        record = runner.run(knots[None], [9], gains[None], np.array([True]), lc.GAIN_KNOTS)
    finally:
        runner.close()
    mine = episode_metrics(record.trajectory(0))
    assert lc.window_parts(record.trajectory(0)).sum() == pytest.approx(mine["mae_position"])
    env_kwargs = _schedule_agent_kwargs()
    env = _vector(
        "DPCraneGainSchedule-v0",
        1,
        scenario="paper-nonzero",
        control_period=lf.CONTROL_PERIOD,
        prior=env_kwargs["prior"],
        controller_kwargs=env_kwargs["controller_kwargs"],
    )
    played, _ = run_batch(env, [9], lambda obs: np.zeros((1, 7)), record_internals=())
    theirs = episode_metrics(played.trajectory(0))
    for name in lf.CRITERIA:
        assert mine[name] == pytest.approx(theirs[name], rel=1e-9)


def test_a_family_prior_gives_back_the_schedule_it_was_made_from():
    from tools import lever_ceiling as lc

    rng = np.random.default_rng(1)
    low, high = lc.agent_gain_bounds()
    gains, knots = lc.rounded(
        low[:, None] + rng.random((len(low), len(lc.GAIN_KNOTS))) * (high - low)[:, None],
        rng.random(len(lc.KNOTS)),
    )
    back_gains, back_knots = lc.family_schedule(lc.family_prior(gains, knots))
    np.testing.assert_allclose(back_gains, gains, rtol=1e-12)
    np.testing.assert_allclose(back_knots, knots, atol=1e-4)  # the prior keeps 4 decimals
    prior = lc.family_prior(gains, knots)
    assert prior["values"]["surface_blend"][0] == 0.0  # the first step is NSSTC's
    assert [v[0] for g, v in prior["values"].items() if g != "surface_blend"] == list(
        lc.table3_gains()
    )


def test_gains_given_per_knot_are_piecewise_linear_in_time(monkeypatch):
    """The runner hands the env each gain interpolated through its knots at every step."""
    from tools import lever_frontier as lf

    seen = []

    def fake_run_batch(env, seeds, predict, record_internals=()):
        for _ in range(3):
            seen.append(predict(None))
        return None, None

    monkeypatch.setattr(lf, "run_batch", fake_run_batch)
    runner = lf.ScheduleRunner("paper-zero", 1)
    try:
        gains = np.tile(lf.table3_gains()[:, None], (1, 2))
        gains[1] = (10.0, 60.0)  # gamma from 10 at 0.25 s to 60 at 0.75 s
        runner.run(np.zeros((1, len(lf.KNOTS))), [0], gains[None], None, (0.25, 0.75))
        spec = runner.env.tuning
    finally:
        runner.close()
    gamma = [spec.values(a)["gamma"] for a in seen]
    assert np.ravel(gamma) == pytest.approx([10.0, 10.0, 35.0])  # at 0, 0.25 and 0.5 s


def test_the_refinement_holds_each_scenario_to_its_starts_position_cut(monkeypatch):
    """A scenario's cut is the start's there, capped at the target's with its margin; a
    candidate short of it pays the refinement's penalty per unit share, one at it none."""
    from tools import lever_ceiling as lc

    def scorer_for(cut):
        scorer = object.__new__(lc._CostScorer)
        scorer.references = [lc.nsstc_set(), lc.nsstc_set()]
        scorer.penalty = lc.REFINE_PENALTY
        scorer.position_cut = lc.LEVER_POSITION_GAIN + lc.POSITION_MARGIN
        means = {
            "mae_position": np.array([1.0, 0.9, 1.0 - cut, 1.0 - cut + 0.01]),
            "mae_payload": np.array([1.0, 1.0, 0.9, 0.9]),
            "peak_force": np.array([1.0, 1.0, 1.0, 1.0]),
            lc.LEVER_COST: np.array([1.0, 0.8, 0.76, 0.72]),
        }
        monkeypatch.setattr(scorer, "means", lambda gains, knots: means, raising=False)
        return scorer

    start = lc.nsstc_set()
    held = scorer_for(0.205)
    held.hold(start, 2)
    assert held.position_cut == pytest.approx(0.205)
    capped = scorer_for(0.3)
    capped.hold(start, 2)
    assert capped.position_cut == pytest.approx(lc.LEVER_POSITION_GAIN + lc.POSITION_MARGIN)
    score = held(None, None)  # the two candidates: at the cut, and 1 % short of it
    assert score[0] == pytest.approx(0.76 / 0.8 - 1.0)
    assert score[1] == pytest.approx(0.72 / 0.8 - 1.0 + lc.REFINE_PENALTY * 0.01)


def test_a_ceiling_batch_runs_its_references_as_they_are_and_its_candidates_as_nsstc_first():
    from tools import lever_ceiling as lc

    sets = [lc.nsstc_set(), lc.limited_set("paper-nonzero"), lc.nsstc_set(), lc.nsstc_set()]
    gains, knots, start = lc._batch(sets, 3, n_refs=2)
    assert gains.shape == (12, 6, len(lc.GAIN_KNOTS)) and knots.shape == (12, len(lc.KNOTS))
    assert start.tolist() == [False] * 6 + [True] * 6
    np.testing.assert_array_equal(gains[3:6], np.repeat(sets[1][0][None], 3, axis=0))


def test_the_ceilings_searches_in_worker_processes_are_the_searches_one_after_another():
    from dataclasses import replace

    from tools import lever_ceiling as lc

    c = lc.Ceiling(
        population=3, elites=2, iterations=1, joint_iterations=1, search_seeds=2,
        mismatch_search_seeds=2,
    )  # fmt: skip
    scenarios = ["paper-zero", "paper-nonzero"]
    found, joint = lc.searches(scenarios, c)
    gains, knots = lc.prior_schedule()
    start = (lc._as_varying(gains), knots)
    for sc in scenarios:
        for mine, theirs in zip(found[sc], lc.search([sc], c, start)):
            np.testing.assert_array_equal(mine, theirs)
    first = lc.printed(*found[scenarios[0]])
    alone = lc.rounded(*lc.search(scenarios, replace(c, iterations=1), first, lc.LIMIT))
    for mine, theirs in zip(joint, alone):
        np.testing.assert_array_equal(mine, theirs)


def test_the_ceiling_page_has_its_sections_and_names_its_command():
    from tools import lever_ceiling as lc
    from tools import lever_frontier as lf

    rng = np.random.default_rng(0)
    c = lc.Ceiling(eval_seeds=12)
    nsstc = {m: 1.0 + rng.random(12) for m in lf.CRITERIA}
    cells = {
        row: {m: lf._paired(nsstc[m] * (0.7 if row == lc.ROWS[2] else 0.9), nsstc[m], 0)
              for m in lf.CRITERIA}
        for row in lc.ROWS[1:]
    }  # fmt: skip
    cells[lc.JOINT] = {m: lf._paired(nsstc[m] * 0.8, nsstc[m], 0) for m in lf.CRITERIA}
    cost = nsstc["mae_position"]
    cells[lc.JOINT][lc.LEVER_COST] = lf._paired(cost * 0.95, cost, 0)
    windows = {row: np.full(len(lc.WINDOWS) - 1, 0.01 * (3 - j)) for j, row in enumerate(lc.ROWS)}
    windows[lc.JOINT] = windows[lc.ROWS[2]]
    results = {"paper-zero": {"cells": cells, "windows": windows}}
    found = {"paper-zero": lc.prior_schedule()}
    found["paper-zero"] = (lc._as_varying(found["paper-zero"][0]), found["paper-zero"][1])
    joint = lc.rounded(*found["paper-zero"])
    text = lc.page(results, found, joint, c, 1.0)
    assert f"Generated by `{lc.COMMAND}`" in text
    for heading in ("## Where the position error lies", "## The schedules found"):
        assert heading in text
    assert "## The agent's prior" in text
    assert lc.page_prior(text) == lc.family_prior(*joint)
    assert "| paper-zero | this page's schedule | -30 %" in text
    assert text.count(" | - | - | ") == 2  # no cost against the limited gains but the joint row's
    assert f"| paper-zero | {lc.JOINT} | -20 %" in text and " | -5 % [" in text
    assert f"(figures/{lc.FIGURE.name})" in text
    assert text.count("| theta at ") == len(lc.GAIN_KNOTS)
    # Both cut a hundredth in each of five windows, two of them after 3 s.
    assert "paper-zero: the prior's 40%, this page's schedule's 40%" in text


def test_the_late_share_of_a_cut_needs_a_cut_in_every_window():
    from tools import lever_ceiling as lc

    windows = {"NSSTC": np.array([1.0, 1.0, 1.0, 2.0, 2.0]), "the prior": np.ones(5)}
    assert lc._late_share(windows, "the prior") == pytest.approx(1.0)
    windows["the prior"] = np.array([1.0, 1.0, 1.0, 2.2, 1.0])  # worse in one window
    assert lc._late_share(windows, "the prior") is None


def test_a_prior_gives_back_the_kick_schedule_it_was_made_from():
    from tools import lever_prior

    gains = np.array([2.9, 10.0, 5.85, 9.99, 16.5, 0.928])
    knots = np.array([0.4, 0.13, 0.2, 0.03, 0.85, 0.96, 1.0, 0.72, 0.98])
    back_gains, back_knots = lever_prior.schedule_of(lever_prior.as_prior(gains, knots))
    assert back_gains == pytest.approx(gains)
    assert back_knots == pytest.approx(knots, abs=1e-4)  # the prior keeps 4 decimals


def test_the_frontier_and_ceiling_figures_draw_one_panel_per_entry(tmp_path, monkeypatch):
    import matplotlib.image

    from tools import lever_ceiling as lc
    from tools import lever_frontier as lf

    knots = np.linspace(0.0, 1.0, len(lf.KNOTS))
    monkeypatch.setattr(lf, "FIGURE", tmp_path / "frontier.png")
    lf.plot({"blend": {"paper-zero": (None, knots)}, "kick": {"paper-zero": (None, knots)}})
    t = np.linspace(0.0, 10.0, 11)
    curves = {row: np.ones(t.size) for row in (*lc.ROWS, lc.JOINT)}
    results = {sc: {"t": t, "curves": curves} for sc in ("a", "b", "c")}
    lc.plot(results, tmp_path / "ceiling.png")
    frontier = matplotlib.image.imread(tmp_path / "frontier.png")
    ceiling = matplotlib.image.imread(tmp_path / "ceiling.png")
    assert frontier.shape[1] == 2 * 5 * 120 and ceiling.shape[1] == 3 * 5 * 120  # 5 in each
