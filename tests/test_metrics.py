"""crane_gym.metrics against values computed by hand on tiny signals."""

import math

import numpy as np
import pytest

from crane_gym.metrics import (
    Trajectory,
    aggregate,
    episode_metrics,
    mae,
    mse,
    residual_peak,
    settling_time,
    total_variation,
)


def test_mae_mse_by_hand():
    assert mae([1.0, -2.0, 3.0]) == pytest.approx(2.0)
    assert mse([1.0, -2.0, 3.0]) == pytest.approx(14.0 / 3.0)
    assert mae([[0.5], [-0.5]]) == pytest.approx(0.5)  # any shape is flattened


def test_empty_signal_is_rejected():
    with pytest.raises(ValueError, match="non-empty"):
        mae([])


def test_settling_time_cases():
    t = [0.0, 1.0, 2.0, 3.0, 4.0]
    # Last sample outside the band is index 3, so it settles at t[4].
    assert settling_time(t, [1.0, 0.5, 0.01, 0.3, 0.01], 0.02) == 4.0
    assert settling_time(t, [0.0, 0.01, -0.01, 0.0, 0.02], 0.02) == 0.0  # always inside
    assert settling_time(t, [0.0, 0.0, 0.0, 0.0, 0.5], 0.02) == math.inf  # leaves at the end
    with pytest.raises(ValueError, match="differ in length"):
        settling_time(t, [0.0, 1.0], 0.02)


def test_total_variation_and_residual_peak():
    assert total_variation([0.0, 1.0, -1.0, 2.0]) == pytest.approx(6.0)
    assert total_variation([3.0]) == 0.0
    t = [0.0, 1.0, 2.0, 3.0, 4.0]
    assert residual_peak(t, [5.0, -1.0, 3.0, -2.0, 1.0], window=2.0) == pytest.approx(3.0)
    assert residual_peak(t, [5.0, -1.0, 3.0, -2.0, 1.0], window=0.5) == pytest.approx(1.0)


def _tiny(terminated=False, payload=(0.0, 0.03, -0.01, 0.005)):
    state = np.zeros((4, 6))
    state[:, 0] = [0.0, 0.5, 0.99, 1.0]
    state[:, 2] = [0.1, -0.2, 0.05, 0.0]
    state[:, 4] = payload
    return Trajectory(
        t=[0.0, 1.0, 2.0, 3.0],
        state=state,
        force=[10.0, -10.0, 5.0, 0.0],
        target=1.0,
        terminated=terminated,
        xi=np.array([1.0, -1.0, 1.0, -1.0]),
    )


def test_episode_metrics_by_hand():
    m = episode_metrics(_tiny())
    # e = x - 1 = [-1, -0.5, -0.01, 0]
    assert m["mae_position"] == pytest.approx((1 + 0.5 + 0.01) / 4)
    assert m["mse_position"] == pytest.approx((1 + 0.25 + 0.0001) / 4)
    assert m["mae_hook"] == pytest.approx((0.1 + 0.2 + 0.05) / 4)
    assert m["mse_payload"] == pytest.approx((0.03**2 + 0.01**2 + 0.005**2) / 4)
    assert m["mae_force"] == pytest.approx(25.0 / 4)
    assert m["mse_force"] == pytest.approx(225.0 / 4)
    assert m["mae_xi"] == pytest.approx(1.0) and m["mse_xi"] == pytest.approx(1.0)
    # band = 2 % of the 1 m move = 0.02: outside at t=0 and t=1, so settled at t=2.
    assert m["settling_time"] == 2.0
    assert m["peak_hook"] == pytest.approx(0.2)
    assert m["peak_payload"] == pytest.approx(0.03)
    # residual window 2 s covers t >= 1.
    assert m["residual_hook"] == pytest.approx(0.2)
    assert m["residual_payload"] == pytest.approx(0.03)
    assert m["peak_force"] == pytest.approx(10.0)
    assert m["force_total_variation"] == pytest.approx(40.0)
    assert m["final_position_error"] == pytest.approx(0.0)
    assert m["success"] == 0.0  # residual payload sway 0.03 >= 0.02 rad


def test_success_needs_small_residual_sway_and_no_termination():
    calm = (0.0, 0.01, -0.01, 0.005)
    assert episode_metrics(_tiny(payload=calm))["success"] == 1.0
    assert episode_metrics(_tiny(payload=calm, terminated=True))["success"] == 0.0


def test_settling_band_has_a_floor_for_short_moves():
    state = np.zeros((3, 6))
    state[:, 0] = [0.99, 0.9995, 0.9995]  # a 1 cm move: band = 2 % of 5 cm = 1 mm
    traj = Trajectory([0.0, 0.1, 0.2], state, [0.0, 0.0, 0.0], target=1.0)
    assert episode_metrics(traj)["settling_time"] == pytest.approx(0.1)


def test_no_xi_no_xi_metrics_and_length_check():
    traj = _tiny()
    traj.xi = None
    assert "mae_xi" not in episode_metrics(traj)
    with pytest.raises(ValueError, match="differ in length"):
        Trajectory([0.0, 1.0], np.zeros((3, 6)), [0.0, 0.0], target=1.0)


def test_aggregate_means():
    rows = [{"a": 1.0, "b": 2.0}, {"a": 3.0, "b": math.inf}]
    out = aggregate(rows)
    assert out["a"] == 2.0 and out["b"] == math.inf
