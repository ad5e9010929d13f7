"""ObservationNoise, ObservationDelay and ActionRateLimit: exact behaviour, seeding,
validation, and composition in any order."""

import itertools
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import crane_gym  # noqa: F401  (registers the ids)
from crane_gym.wrappers import ActionRateLimit, ObservationDelay, ObservationNoise

STEPS = 120
STD = np.array([0.01, 0.02, 0.01, 0.02, 0.01, 0.02, 0.01, 0.0])


def make():
    return gym.make("DPCrane-v0")


def raw_actions(seed=0, n=STEPS):
    return np.random.default_rng(seed).uniform(-1.5, 1.5, (n, 1)).astype(np.float32)


def rollout(env, actions, seed=3):
    """Observations (reset first), true states and infos along ``actions``."""
    obs, info = env.reset(seed=seed)
    observations, states, infos = [obs], [info["state"]], [info]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        observations.append(obs)
        states.append(info["state"])
        infos.append(info)
        assert not (terminated or truncated)
    return np.array(observations), np.array(states), infos


def limited_actions(actions, max_delta, initial=0.0):
    """The rate limit written out: clip to the box, then to ``previous +- max_delta``."""
    out, prev = [], np.full(1, initial)
    for a in actions:
        prev = np.clip(np.clip(a.astype(np.float64), -1, 1), prev - max_delta, prev + max_delta)
        prev = prev.astype(np.float32).astype(np.float64)
        out.append(prev.astype(np.float32))
    return np.array(out)


# Validation ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda e: ObservationNoise(e, std=-0.1), "ObservationNoise.std"),
        (lambda e: ObservationNoise(e, std=float("nan")), "ObservationNoise.std"),
        (lambda e: ObservationNoise(e, std=[0.1, 0.2]), "ObservationNoise.std"),
        (lambda e: ObservationNoise(e, std="loud"), "ObservationNoise.std"),
        (lambda e: ObservationDelay(e, steps=-1), "ObservationDelay.steps"),
        (lambda e: ObservationDelay(e, steps=1.5), "ObservationDelay.steps"),
        (lambda e: ObservationDelay(e, steps=True), "ObservationDelay.steps"),
        (lambda e: ObservationDelay(e, steps="2"), "ObservationDelay.steps"),
        (lambda e: ActionRateLimit(e, max_delta=0.0), "ActionRateLimit.max_delta"),
        (lambda e: ActionRateLimit(e, max_delta=-0.1), "ActionRateLimit.max_delta"),
        (lambda e: ActionRateLimit(e, max_delta=float("inf")), "ActionRateLimit.max_delta"),
        (lambda e: ActionRateLimit(e, max_delta=[0.1, 0.1]), "ActionRateLimit.max_delta"),
        (lambda e: ActionRateLimit(e, max_delta=None), "ActionRateLimit.max_delta"),
        (lambda e: ActionRateLimit(e, 0.1, initial_action=[2.0]), "initial_action"),
        (lambda e: ActionRateLimit(e, 0.1, initial_action=[0.0, 0.0]), "initial_action"),
        (lambda e: ActionRateLimit(e, 0.1, initial_action=[float("nan")]), "initial_action"),
    ],
)
def test_wrappers_reject_bad_arguments_naming_the_field(build, match):
    with pytest.raises(ValueError, match=match):
        build(make())


class DictObsEnv(gym.Env):
    observation_space = spaces.Dict({"a": spaces.Box(-1, 1, (1,))})
    action_space = spaces.Discrete(2)


def test_wrappers_reject_spaces_they_cannot_handle():
    with pytest.raises(ValueError, match="Box observation space"):
        ObservationNoise(DictObsEnv(), std=0.1)
    with pytest.raises(ValueError, match="Box action space"):
        ActionRateLimit(DictObsEnv(), max_delta=0.1)


# ObservationNoise ------------------------------------------------------------------------
def test_noise_leaves_the_plant_alone_and_has_the_requested_statistics():
    actions = raw_actions()
    clean, states, _ = rollout(make(), actions)
    noisy, noisy_states, _ = rollout(ObservationNoise(make(), std=STD), actions)
    np.testing.assert_array_equal(noisy_states, states)  # same plant, same env stream
    err = noisy.astype(np.float64) - clean
    np.testing.assert_array_equal(err[:, 7], 0.0)  # zero std: exact channel
    z = (err[:, :7] / STD[:7]).ravel()
    n = z.size
    assert abs(z.mean()) < 5 / np.sqrt(n)
    assert abs(z.std() - 1) < 5 / np.sqrt(2 * n)


def test_noise_is_reproducible_from_the_reset_seed_and_continues_without_one():
    actions = raw_actions(n=20)

    def episodes(env, seed):
        first = rollout(env, actions, seed=seed)[0].astype(np.float64)
        second = rollout(env, actions, seed=None)[0].astype(np.float64)  # streams continue
        return first, second

    a1, a2 = episodes(ObservationNoise(make(), std=0.05), 5)
    b1, b2 = episodes(ObservationNoise(make(), std=0.05), 5)
    np.testing.assert_array_equal(a1, b1)
    np.testing.assert_array_equal(a2, b2)
    c1, _ = episodes(ObservationNoise(make(), std=0.05), 6)
    assert not np.array_equal(a1, c1)
    clean1, clean2 = episodes(make(), 5)
    # The unseeded second episode draws new noise, not a replay of the first's.
    assert np.abs((a2 - clean2) - (a1 - clean1)).max() > 0.01


def test_noise_stream_is_not_the_envs_own_stream():
    env = ObservationNoise(make(), std=1.0, clip=False)
    env.reset(seed=8)
    draws = env.noise_random.standard_normal(8)
    assert not np.allclose(draws, np.random.default_rng(8).standard_normal(8))


def test_stacked_noise_layers_are_independent():
    """Two layers of std s add variance 2 s^2 (identical streams would give 4 s^2)."""
    actions = raw_actions(n=300)
    clean, _, _ = rollout(make(), actions)
    twice, _, _ = rollout(ObservationNoise(ObservationNoise(make(), 0.01), 0.01), actions)
    z = ((twice.astype(np.float64) - clean) / 0.01).ravel()
    assert z.var() == pytest.approx(2.0, rel=5 * np.sqrt(2 / z.size))


def test_noisy_observation_stays_in_the_box():
    env = ObservationNoise(make(), std=100.0)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for a in raw_actions(n=10):
        obs = env.step(a)[0]
        assert env.observation_space.contains(obs)
        assert np.any(np.abs(obs) == env.observation_space.high)  # clipping happened


# ObservationDelay ----------------------------------------------------------------------------
@pytest.mark.parametrize("k", [0, 1, 4])
def test_delay_returns_the_observation_from_exactly_k_steps_ago(k):
    actions = raw_actions()
    clean, states, infos = rollout(make(), actions)
    delayed, delayed_states, delayed_infos = rollout(ObservationDelay(make(), k), actions)
    np.testing.assert_array_equal(delayed_states, states)
    for j in range(len(clean)):
        np.testing.assert_array_equal(delayed[j], clean[max(j - k, 0)])
    assert delayed_infos[-1]["time"] == infos[-1]["time"]  # info is not delayed


def test_delay_buffer_is_refilled_at_reset():
    env = ObservationDelay(make(), 3)
    rollout(env, raw_actions(n=10), seed=1)
    obs0, _ = make().reset(seed=2)
    first, _ = env.reset(seed=2)
    np.testing.assert_array_equal(first, obs0)
    for a in raw_actions(n=3):
        np.testing.assert_array_equal(env.step(a)[0], obs0)  # not the old episode's


# ActionRateLimit -------------------------------------------------------------------------------
def test_rate_limit_is_exact_and_drives_the_plant_with_the_limited_action():
    max_delta = 0.15
    actions = raw_actions()
    want = limited_actions(actions, max_delta)
    env = ActionRateLimit(make(), max_delta=max_delta)
    obs, states, infos = rollout(env, actions)
    applied = np.array([i["applied_action"] for i in infos[1:]])
    np.testing.assert_array_equal(applied, want)
    steps = np.abs(np.diff(np.concatenate([[[0.0]], applied.astype(np.float64)]), axis=0))
    assert steps.max() <= max_delta + 1e-7
    assert np.isclose(steps, max_delta, atol=1e-6).sum() > 10  # the limit was active
    # obs[7] is the last force as a fraction of the limit: the applied action.
    np.testing.assert_allclose(obs[1:, 7], applied[:, 0], atol=1e-7)
    _, direct_states, _ = rollout(make(), want)
    np.testing.assert_array_equal(states, direct_states)


def test_rate_limit_reset_restores_the_initial_action():
    env = ActionRateLimit(make(), max_delta=0.1, initial_action=[0.5])
    env.reset(seed=0)
    for _ in range(5):
        info = env.step(np.array([-1.0], dtype=np.float32))[-1]
    assert info["applied_action"][0] == pytest.approx(0.0, abs=1e-6)
    env.reset(seed=0)
    info = env.step(np.array([1.0], dtype=np.float32))[-1]
    assert info["applied_action"][0] == pytest.approx(0.6, abs=1e-6)


@pytest.mark.parametrize("bad", [[float("nan")], [float("inf")], [1.0j], [0.1, 0.2], "go"])
def test_rate_limit_rejects_bad_actions_and_leaves_everything_unchanged(bad):
    env = ActionRateLimit(make(), max_delta=0.1)
    env.reset(seed=0)
    env.step(np.array([1.0], dtype=np.float32))
    state, memory = env.unwrapped.state, env.limit([1.0])
    with pytest.raises(ValueError, match="action"):
        env.step(np.array(bad))
    np.testing.assert_array_equal(env.unwrapped.state, state)
    np.testing.assert_array_equal(env.limit([1.0]), memory)
    assert env.step(np.array([1.0], dtype=np.float32))[-1]["applied_action"][0] == pytest.approx(
        0.2, abs=1e-6
    )


# Composition ---------------------------------------------------------------------------------
LAYERS = {
    "noise": lambda e: ObservationNoise(e, std=STD),
    "delay": lambda e: ObservationDelay(e, steps=2),
    "rate": lambda e: ActionRateLimit(e, max_delta=0.3),
}


@pytest.mark.parametrize("order", list(itertools.permutations(LAYERS)))
def test_wrappers_compose_in_any_order(order):
    """``order`` lists layers inside out. The plant follows the rate-limited actions
    whatever the order; the delay shifts the noise too when it wraps the noise
    layer, and shifts only the clean observation when the noise wraps it."""
    k = 2
    actions = raw_actions()
    limited = limited_actions(actions, 0.3)
    clean, states, _ = rollout(make(), limited)
    noisy, _, _ = rollout(LAYERS["noise"](make()), limited)
    noise = noisy.astype(np.float64) - clean  # the single layer's draws (float32 rounded)

    env = make()
    for name in order:
        env = LAYERS[name](env)
    obs, got_states, _ = rollout(env, actions)
    np.testing.assert_array_equal(got_states, states)
    delay_outside = order.index("delay") > order.index("noise")
    for j in range(len(obs)):
        past = max(j - k, 0)
        if delay_outside:
            np.testing.assert_array_equal(obs[j], noisy[past])
        else:
            np.testing.assert_allclose(obs[j], clean[past] + noise[j], rtol=0, atol=1e-6)


def test_full_stack_passes_gymnasium_check_env_and_rebuilds_from_its_spec():
    env = ActionRateLimit(ObservationDelay(ObservationNoise(make(), std=STD), 2), 0.3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    messages = [str(w.message) for w in caught]
    unexpected = [m for m in messages if "different from the unwrapped" not in m]
    assert not unexpected, unexpected
    rebuilt = gym.make(env.spec)
    names = [w.name for w in rebuilt.spec.additional_wrappers]
    assert names[-3:] == ["ObservationNoise", "ObservationDelay", "ActionRateLimit"]
    actions = raw_actions(n=15)
    np.testing.assert_array_equal(rollout(rebuilt, actions)[0], rollout(env, actions)[0])


def test_wrappers_work_on_the_controller_in_the_loop_envs():
    env = ObservationDelay(ObservationNoise(gym.make("DPCraneResidual-v0"), std=0.01), 1)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (11,) and env.observation_space.contains(obs)
    for _ in range(3):
        obs = env.step(np.zeros(1, dtype=np.float32))[0]
        assert env.observation_space.contains(obs)
