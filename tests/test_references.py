"""Reference generators ``X^d(t)``: step, quintic S-curve and waypoint chains."""

import numpy as np
import pytest

from crane_gym.reference import QuinticReference, StepReference, WaypointReference

H = 1e-5  # central-difference step [s]


def central_difference(fn, t, h=H):
    return (fn(t + h) - fn(t - h)) / (2 * h)


def position(ref):
    return lambda t: ref.state(t)[..., 0]


def velocity(ref):
    return lambda t: ref.state(t)[..., 1]


# Step ------------------------------------------------------------------------------
def test_step_reference_shapes_and_values():
    ref = StepReference(1.5)
    s = ref.state(0.3)
    assert s.shape == (6,)
    np.testing.assert_array_equal(s, [1.5, 0, 0, 0, 0, 0])
    assert ref.acceleration(0.3) == 0.0 and isinstance(ref.acceleration(0.3), float)
    t = np.linspace(0.0, 10.0, 7)
    batch = ref.state(t)
    assert batch.shape == (7, 6)
    np.testing.assert_array_equal(batch, np.tile([1.5, 0, 0, 0, 0, 0], (7, 1)))
    assert ref.acceleration(t).shape == (7,)
    np.testing.assert_array_equal(ref.acceleration(t), 0.0)
    assert ref.final_position() == 1.5 and ref.target == 1.5


# Quintic ---------------------------------------------------------------------------
@pytest.mark.parametrize(("start", "target"), [(0.0, 1.0), (2.5, -0.5), (1.0, 1.0)])
def test_quintic_boundary_conditions_at_both_ends(start, target):
    ref = QuinticReference(start, target, duration=3.0, t0=0.5)
    for t, x in ((0.5, start), (3.5, target)):
        s = ref.state(t)
        assert s[0] == pytest.approx(x, abs=1e-15)
        assert s[1] == 0.0 and ref.acceleration(t) == 0.0
        np.testing.assert_array_equal(s[2:], 0.0)
    # One-sided limits: velocity and acceleration go to zero continuously.
    for t in (0.5 + 1e-6, 3.5 - 1e-6):
        assert abs(ref.state(t)[1]) < 1e-9
        assert abs(ref.acceleration(t)) < 1e-4
    # Held outside the move.
    before, after = ref.state(np.array([-1.0, 0.0])), ref.state(np.array([3.6, 100.0]))
    np.testing.assert_array_equal(before[:, 0], start)
    np.testing.assert_array_equal(after[:, 0], target)
    np.testing.assert_array_equal(before[:, 1], 0.0)
    np.testing.assert_array_equal(after[:, 1], 0.0)


@pytest.mark.parametrize(("start", "target"), [(0.0, 1.0), (2.5, -0.5)])
def test_quintic_is_monotone_with_peak_speed_1_875_d_over_T(start, target):
    duration = 4.0
    ref = QuinticReference(start, target, duration)
    t = np.linspace(-0.5, duration + 0.5, 20_001)
    x = ref.state(t)[:, 0]
    direction = np.sign(target - start)
    assert np.all(direction * np.diff(x) >= 0)
    assert np.all(direction * np.diff(x)[(t[1:] > 0.01) & (t[1:] < duration - 0.01)] > 0)
    peak = 1.875 * abs(target - start) / duration
    speed = np.abs(ref.state(t)[:, 1])
    assert speed.max() == pytest.approx(peak, rel=1e-6)
    assert abs(ref.state(duration / 2)[1]) == pytest.approx(peak, rel=1e-14)
    assert t[speed.argmax()] == pytest.approx(duration / 2, abs=1e-3)


def test_quintic_velocity_and_acceleration_are_the_derivatives():
    """Velocity is d/dt of position, acceleration d/dt of velocity (central differences)."""
    ref = QuinticReference(0.2, 1.7, duration=2.5, t0=0.3)
    t = np.linspace(0.3 + 2 * H, 2.8 - 2 * H, 401)
    np.testing.assert_allclose(central_difference(position(ref), t), ref.state(t)[:, 1], atol=1e-8)
    np.testing.assert_allclose(central_difference(velocity(ref), t), ref.acceleration(t), atol=1e-7)
    assert np.abs(ref.acceleration(t)).max() > 0.5  # the check was not trivially zero


def test_quintic_scalar_and_batch_agree():
    ref = QuinticReference(0.0, 2.0, duration=3.0)
    t = np.linspace(-1.0, 4.0, 51)
    batch, acc = ref.state(t), ref.acceleration(t)
    assert batch.shape == (51, 6) and acc.shape == (51,)
    for i, ti in enumerate(t):  # equal to rounding (numpy's array pow may differ by an ulp)
        np.testing.assert_allclose(ref.state(float(ti)), batch[i], rtol=1e-15, atol=1e-15)
        assert ref.acceleration(float(ti)) == pytest.approx(acc[i], rel=1e-14, abs=1e-15)
        assert isinstance(ref.acceleration(float(ti)), float)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"start": float("nan"), "target": 1.0}, "start"),
        ({"start": 0.0, "target": float("inf")}, "target"),
        ({"start": 0.0, "target": "far"}, "target"),
        ({"start": 0.0, "target": 1.0, "duration": 0.0}, "duration"),
        ({"start": 0.0, "target": 1.0, "duration": -2.0}, "duration"),
        ({"start": 0.0, "target": 1.0, "t0": float("nan")}, "t0"),
    ],
)
def test_quintic_rejects_bad_arguments_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"QuinticReference.{field}"):
        QuinticReference(**kwargs)


# Waypoints -------------------------------------------------------------------------
WAYPOINTS = (1.0, 0.2, 2.0)
LEG, DWELL = 2.0, 0.5


def waypoint_reference():
    return WaypointReference(0.0, WAYPOINTS, leg_duration=LEG, dwell=DWELL)


def test_waypoint_legs_reach_each_waypoint_and_dwell_there():
    ref = waypoint_reference()
    starts = (0.0, *WAYPOINTS[:-1])
    for i, (a, b) in enumerate(zip(starts, WAYPOINTS)):
        t0 = i * (LEG + DWELL)
        assert ref.state(t0)[0] == pytest.approx(a, abs=1e-15)
        assert ref.state(t0 + LEG / 2)[0] == pytest.approx((a + b) / 2, abs=1e-12)
        assert abs(ref.state(t0 + LEG / 2)[1]) == pytest.approx(1.875 * abs(b - a) / LEG)
        dwell = np.linspace(t0 + LEG, t0 + LEG + DWELL, 11)[:-1]
        np.testing.assert_allclose(ref.state(dwell)[:, 0], b, atol=1e-15)
        np.testing.assert_array_equal(ref.state(dwell)[:, 1], 0.0)
        np.testing.assert_array_equal(ref.acceleration(dwell), 0.0)
        # Monotone within the leg, in the leg's direction.
        leg = ref.state(np.linspace(t0, t0 + LEG, 201))[:, 0]
        assert np.all(np.sign(b - a) * np.diff(leg) >= 0)
    end = len(WAYPOINTS) * (LEG + DWELL)
    np.testing.assert_array_equal(ref.state(np.array([end, end + 50.0]))[:, 0], WAYPOINTS[-1])
    np.testing.assert_array_equal(ref.state(np.array([-3.0]))[:, 0], 0.0)
    assert ref.final_position() == WAYPOINTS[-1] == ref.target


def test_waypoint_reference_is_continuous_with_continuous_derivatives():
    ref = waypoint_reference()
    boundaries = [i * (LEG + DWELL) + d for i in range(len(WAYPOINTS)) for d in (0.0, LEG)]
    eps = 1e-7
    for tb in boundaries:
        left, right = ref.state(tb - eps), ref.state(tb + eps)
        assert right[0] - left[0] == pytest.approx(0.0, abs=1e-9)
        assert right[1] - left[1] == pytest.approx(0.0, abs=1e-6)
        assert ref.acceleration(tb + eps) - ref.acceleration(tb - eps) == pytest.approx(
            0.0, abs=1e-4
        )
    # Derivative consistency over the whole chain (boundaries are C^2, so no kinks).
    t = np.linspace(0.01, len(WAYPOINTS) * (LEG + DWELL), 997)
    np.testing.assert_allclose(central_difference(position(ref), t), ref.state(t)[:, 1], atol=1e-8)
    np.testing.assert_allclose(central_difference(velocity(ref), t), ref.acceleration(t), atol=1e-6)


def test_waypoint_scalar_and_batch_agree():
    ref = waypoint_reference()
    t = np.linspace(-1.0, 9.0, 41)
    batch, acc = ref.state(t), ref.acceleration(t)
    assert batch.shape == (41, 6) and acc.shape == (41,)
    for i, ti in enumerate(t):
        np.testing.assert_allclose(ref.state(float(ti)), batch[i], rtol=1e-15, atol=1e-15)
        assert ref.acceleration(float(ti)) == pytest.approx(acc[i], rel=1e-14, abs=1e-15)


def test_single_waypoint_without_dwell_is_one_quintic():
    ref = WaypointReference(0.5, 2.0, leg_duration=3.0, dwell=0.0)
    quintic = QuinticReference(0.5, 2.0, 3.0)
    t = np.linspace(-1.0, 5.0, 61)
    np.testing.assert_allclose(ref.state(t), quintic.state(t), rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"waypoints": []}, "waypoints"),
        ({"waypoints": [1.0, float("nan")]}, "waypoints"),
        ({"waypoints": [1.0], "start": float("inf")}, "start"),
        ({"waypoints": [1.0], "leg_duration": 0.0}, "leg_duration"),
        ({"waypoints": [1.0], "leg_duration": "slow"}, "leg_duration"),
        ({"waypoints": [1.0], "dwell": -1.0}, "dwell"),
        ({"waypoints": [1.0], "dwell": float("nan")}, "dwell"),
    ],
)
def test_waypoint_rejects_bad_arguments_naming_the_field(kwargs, field):
    kwargs = {"start": 0.0, **kwargs}
    with pytest.raises(ValueError, match=f"WaypointReference.{field}"):
        WaypointReference(**kwargs)


def test_step_rejects_non_finite_target():
    with pytest.raises(ValueError, match=r"StepReference\.target"):
        StepReference(float("nan"))


# The envs' batched reference -----------------------------------------------------------
def test_reference_batch_equals_the_single_references_bit_for_bit():
    from crane_gym.reference import ReferenceBatch

    starts, targets = np.array([0.0, 0.4, -0.3]), np.array([1.0, 2.5, 0.7])
    times = np.array([0.0, 0.3, 1.7, 3.99, 4.0, 5.2, 9.0, 12.0])
    curve = ReferenceBatch(3, "s-curve", 4.0)
    chain = ReferenceBatch(3, "waypoints", 2.0, waypoints=(1.5, 0.5), dwell=0.5)
    for batch in (curve, chain):
        batch.restart(np.ones(3, dtype=bool), starts, targets)
    for i, (a, b) in enumerate(zip(starts, targets)):
        single = QuinticReference(a, b, 4.0)
        legs = WaypointReference(a, (1.5, 0.5, b), leg_duration=2.0, dwell=0.5)
        for t in times:
            t_all = np.full(3, t)
            np.testing.assert_array_equal(curve.state(t_all)[i], single.state(float(t)))
            assert curve.rate(t_all)[i, 1] == single.acceleration(float(t))
            np.testing.assert_allclose(chain.state(t_all)[i], legs.state(float(t)), atol=1e-15)
            np.testing.assert_allclose(chain.rate(t_all)[i, 1], legs.acceleration(float(t)),
                                       atol=1e-12)


def test_waypoint_scenario_runs_through_its_waypoints_in_scalar_and_vector_envs():
    import gymnasium as gym

    from crane_gym.scenarios import Scenario

    sc = Scenario("tour", "two legs via 2 m", initial_state=(0, 0, 0, 0, 0, 0),
                  reference="waypoints", waypoints=(2.0,), move_duration=1.0, dwell=0.5)
    env = gym.make("DPCrane-v0", scenario=sc, control_period=0.01, episode_duration=3.0)
    vec = gym.make_vec("DPCrane-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       scenario=sc, control_period=0.01, episode_duration=3.0)
    env.reset(seed=0)
    vec.reset(seed=0)
    seen = []
    for _ in range(300):
        *_, info = env.step(np.zeros(1, np.float32))
        *_, vinfo = vec.step(np.zeros((2, 1), np.float32))
        np.testing.assert_array_equal(info["reference"], vinfo["reference"][0])
        seen.append(info["reference"][0])
    assert max(seen) == 2.0 and seen[-1] == 1.0  # reached the waypoint, then the target
    with pytest.raises(ValueError, match="waypoints"):
        Scenario("bad", "no waypoints", reference="waypoints")
