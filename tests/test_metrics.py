"""crane_gym.metrics against values computed by hand on tiny signals, and the
fingerprint that ties every metric definition to ``METRICS_VERSION``."""

import math

import numpy as np
import pytest

from agents.provenance import golden_metric_values, golden_trajectories, metrics_fingerprint
from crane_gym.metrics import (
    METRICS_VERSION,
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


#: Every metric on the golden signals of ``agents.provenance``, per ``METRICS_VERSION``.
#: A changed definition changes these: bump ``METRICS_VERSION`` and add its table (keep
#: the old ones), so a published number never silently means something else.
GOLDEN_METRICS = {
    "1": {
        "fingerprint": "d33df07ea4a4ab12f8f8281a7b4a86fbbdfd531679a580498cc6cd8d09439859",
        "values": {
            "aggregate/final_position_error": "0.067365397",
            "aggregate/force_total_variation": "33.42244567",
            "aggregate/mae_force": "2.764763005",
            "aggregate/mae_hook": "0.008283220925",
            "aggregate/mae_payload": "0.01473080753",
            "aggregate/mae_position": "0.2435572157",
            "aggregate/mse_force": "16.38445253",
            "aggregate/mse_hook": "0.000155395772",
            "aggregate/mse_payload": "0.0004519236483",
            "aggregate/mse_position": "0.1627667584",
            "aggregate/peak_force": "8.824259152",
            "aggregate/peak_hook": "0.01911216625",
            "aggregate/peak_payload": "0.02848883",
            "aggregate/residual_hook": "0.01083593375",
            "aggregate/residual_payload": "0.018343237",
            "aggregate/settling_time": "inf",
            "aggregate/success": "0.25",
            "constants/MIN_SETTLING_DISTANCE": "0.05",
            "constants/RESIDUAL_WINDOW": "2",
            "constants/SETTLING_FRACTION": "0.02",
            "constants/SUCCESS_RESIDUAL_SWAY": "0.02",
            "drifts/final_position_error": "0.249401581",
            "drifts/force_total_variation": "15.91993997",
            "drifts/mae_force": "4.962008514",
            "drifts/mae_hook": "0.01897478215",
            "drifts/mae_payload": "0.03220610536",
            "drifts/mae_position": "0.5986341571",
            "drifts/mse_force": "30.5644602",
            "drifts/mse_hook": "0.000446912097",
            "drifts/mse_payload": "0.001270638489",
            "drifts/mse_position": "0.4114716867",
            "drifts/peak_force": "8",
            "drifts/peak_hook": "0.03",
            "drifts/peak_payload": "0.049999862",
            "drifts/residual_hook": "0.029998683",
            "drifts/residual_payload": "0.049999862",
            "drifts/residual_peak_window_0.5": "0.029125555",
            "drifts/settling_time": "inf",
            "drifts/settling_time_band_0.1": "inf",
            "drifts/success": "0",
            "on_the_edges/final_position_error": "0.02",
            "on_the_edges/force_total_variation": "11.73176921",
            "on_the_edges/mae_force": "3.447699587",
            "on_the_edges/mae_hook": "0.00642806107",
            "on_the_edges/mae_payload": "0.01988993409",
            "on_the_edges/mae_position": "0.2656109726",
            "on_the_edges/mse_force": "14.05528408",
            "on_the_edges/mse_hook": "5.089469492e-05",
            "on_the_edges/mse_payload": "0.0004348826843",
            "on_the_edges/mse_position": "0.1710914389",
            "on_the_edges/peak_force": "5",
            "on_the_edges/peak_hook": "0.009999819",
            "on_the_edges/peak_payload": "0.029999914",
            "on_the_edges/residual_hook": "0.009999819",
            "on_the_edges/residual_payload": "0.02",
            "on_the_edges/residual_peak_window_0.5": "0.009999819",
            "on_the_edges/settling_time": "2",
            "on_the_edges/settling_time_band_0.1": "1.84",
            "on_the_edges/success": "0",
            "settles/final_position_error": "5.4476e-05",
            "settles/force_total_variation": "104.0391796",
            "settles/mae_force": "2.377908433",
            "settles/mae_hook": "0.006492142275",
            "settles/mae_payload": "0.006170629784",
            "settles/mae_position": "0.1086265555",
            "settles/mae_xi": "0.00521986828",
            "settles/mse_force": "20.63969951",
            "settles/mse_hook": "0.0001218678326",
            "settles/mse_payload": "0.0001016542753",
            "settles/mse_position": "0.06849694892",
            "settles/mse_xi": "0.0001922895531",
            "settles/peak_force": "20.29703661",
            "settles/peak_hook": "0.034448963",
            "settles/peak_payload": "0.032955573",
            "settles/residual_hook": "0.00134535",
            "settles/residual_payload": "0.002373115",
            "settles/residual_peak_window_0.5": "0.000597875",
            "settles/settling_time": "2.38",
            "settles/settling_time_band_0.1": "0.95",
            "settles/success": "1",
            "stops/final_position_error": "5.531e-06",
            "stops/force_total_variation": "1.998893831",
            "stops/mae_force": "0.271435484",
            "stops/mae_hook": "0.001237898205",
            "stops/mae_payload": "0.000656560894",
            "stops/mae_position": "0.00135717745",
            "stops/mae_xi": "0.006231003781",
            "stops/mse_force": "0.278366332",
            "stops/mse_hook": "1.908463324e-06",
            "stops/mse_payload": "5.191445217e-07",
            "stops/mse_position": "6.959158417e-06",
            "stops/mse_xi": "4.820511321e-05",
            "stops/peak_force": "2",
            "stops/peak_hook": "0.001999883",
            "stops/peak_payload": "0.000999971",
            "stops/residual_hook": "0.001999883",
            "stops/residual_payload": "0.000999971",
            "stops/residual_peak_window_0.5": "0.00195506",
            "stops/settling_time": "0.47",
            "stops/settling_time_band_0.1": "0",
            "stops/success": "0",
        },
    },
    "2": {
        "fingerprint": "3121102ec93c1f343f58975945bae8b513b357e75f0c2f4cb6178800d37b8af9",
        "values": {
            "aggregate/final_position_error": "0.067365397",
            "aggregate/force_total_variation": "33.42244567",
            "aggregate/late_position_error": "0.08847460298",
            "aggregate/mae_force": "2.764763005",
            "aggregate/mae_hook": "0.008283220925",
            "aggregate/mae_payload": "0.01473080753",
            "aggregate/mae_position": "0.2435572157",
            "aggregate/mse_force": "16.38445253",
            "aggregate/mse_hook": "0.000155395772",
            "aggregate/mse_payload": "0.0004519236483",
            "aggregate/mse_position": "0.1627667584",
            "aggregate/peak_force": "8.824259152",
            "aggregate/peak_hook": "0.01911216625",
            "aggregate/peak_payload": "0.02848883",
            "aggregate/residual_hook": "0.01083593375",
            "aggregate/residual_payload": "0.018343237",
            "aggregate/settling_time": "inf",
            "aggregate/success": "0.25",
            "constants/MIN_SETTLING_DISTANCE": "0.05",
            "constants/RESIDUAL_WINDOW": "2",
            "constants/SETTLING_FRACTION": "0.02",
            "constants/SUCCESS_RESIDUAL_SWAY": "0.02",
            "drifts/final_position_error": "0.249401581",
            "drifts/force_total_variation": "15.91993997",
            "drifts/late_position_error": "0.3320800966",
            "drifts/mae_force": "4.962008514",
            "drifts/mae_hook": "0.01897478215",
            "drifts/mae_payload": "0.03220610536",
            "drifts/mae_position": "0.5986341571",
            "drifts/mse_force": "30.5644602",
            "drifts/mse_hook": "0.000446912097",
            "drifts/mse_payload": "0.001270638489",
            "drifts/mse_position": "0.4114716867",
            "drifts/peak_force": "8",
            "drifts/peak_hook": "0.03",
            "drifts/peak_payload": "0.049999862",
            "drifts/residual_hook": "0.029998683",
            "drifts/residual_mean_window_0.5": "0.749486723",
            "drifts/residual_payload": "0.049999862",
            "drifts/residual_peak_window_0.5": "0.029125555",
            "drifts/settling_time": "inf",
            "drifts/settling_time_band_0.1": "inf",
            "drifts/success": "0",
            "on_the_edges/final_position_error": "0.02",
            "on_the_edges/force_total_variation": "11.73176921",
            "on_the_edges/late_position_error": "0.02",
            "on_the_edges/mae_force": "3.447699587",
            "on_the_edges/mae_hook": "0.00642806107",
            "on_the_edges/mae_payload": "0.01988993409",
            "on_the_edges/mae_position": "0.2656109726",
            "on_the_edges/mse_force": "14.05528408",
            "on_the_edges/mse_hook": "5.089469492e-05",
            "on_the_edges/mse_payload": "0.0004348826843",
            "on_the_edges/mse_position": "0.1710914389",
            "on_the_edges/peak_force": "5",
            "on_the_edges/peak_hook": "0.009999819",
            "on_the_edges/peak_payload": "0.029999914",
            "on_the_edges/residual_hook": "0.009999819",
            "on_the_edges/residual_mean_window_0.5": "0.02",
            "on_the_edges/residual_payload": "0.02",
            "on_the_edges/residual_peak_window_0.5": "0.009999819",
            "on_the_edges/settling_time": "2",
            "on_the_edges/settling_time_band_0.1": "1.84",
            "on_the_edges/success": "0",
            "settles/final_position_error": "5.4476e-05",
            "settles/force_total_variation": "104.0391796",
            "settles/late_position_error": "0.0004611378109",
            "settles/mae_force": "2.377908433",
            "settles/mae_hook": "0.006492142275",
            "settles/mae_payload": "0.006170629784",
            "settles/mae_position": "0.1086265555",
            "settles/mae_xi": "0.00521986828",
            "settles/mse_force": "20.63969951",
            "settles/mse_hook": "0.0001218678326",
            "settles/mse_payload": "0.0001016542753",
            "settles/mse_position": "0.06849694892",
            "settles/mse_xi": "0.0001922895531",
            "settles/peak_force": "20.29703661",
            "settles/peak_hook": "0.034448963",
            "settles/peak_payload": "0.032955573",
            "settles/residual_hook": "0.00134535",
            "settles/residual_mean_window_0.5": "1.000044772",
            "settles/residual_payload": "0.002373115",
            "settles/residual_peak_window_0.5": "0.000597875",
            "settles/settling_time": "2.38",
            "settles/settling_time_band_0.1": "0.95",
            "settles/success": "1",
            "stops/final_position_error": "5.531e-06",
            "stops/force_total_variation": "1.998893831",
            "stops/late_position_error": "0.00135717745",
            "stops/mae_force": "0.271435484",
            "stops/mae_hook": "0.001237898205",
            "stops/mae_payload": "0.000656560894",
            "stops/mae_position": "0.00135717745",
            "stops/mae_xi": "0.006231003781",
            "stops/mse_force": "0.278366332",
            "stops/mse_hook": "1.908463324e-06",
            "stops/mse_payload": "5.191445217e-07",
            "stops/mse_position": "6.959158417e-06",
            "stops/mse_xi": "4.820511321e-05",
            "stops/peak_force": "2",
            "stops/peak_hook": "0.001999883",
            "stops/peak_payload": "0.000999971",
            "stops/residual_hook": "0.001999883",
            "stops/residual_mean_window_0.5": "0.9999750257",
            "stops/residual_payload": "0.000999971",
            "stops/residual_peak_window_0.5": "0.00195506",
            "stops/settling_time": "0.47",
            "stops/settling_time_band_0.1": "0",
            "stops/success": "0",
        },
    },
}


def test_metric_definitions_match_their_frozen_version():
    assert METRICS_VERSION in GOLDEN_METRICS, (
        f"METRICS_VERSION {METRICS_VERSION!r} has no golden table: add one to this test"
    )
    golden = GOLDEN_METRICS[METRICS_VERSION]
    changed = {
        k: (golden["values"].get(k), v)
        for k, v in golden_metric_values().items()
        if golden["values"].get(k) != v
    }
    missing = sorted(set(golden["values"]) - set(golden_metric_values()))
    assert not changed and not missing, (
        f"metric definitions changed under METRICS_VERSION {METRICS_VERSION!r} "
        f"(name: (frozen, now)) {changed}, missing {missing}: bump METRICS_VERSION"
    )
    assert metrics_fingerprint() == golden["fingerprint"]


def test_golden_signals_reach_every_branch():
    trajs = golden_trajectories()
    m = {name: episode_metrics(traj) for name, traj in trajs.items()}
    assert m["settles"]["success"] == 1.0 and math.isfinite(m["settles"]["settling_time"])
    assert m["drifts"]["settling_time"] == math.inf and "mae_xi" not in m["drifts"]
    assert trajs["stops"].terminated and m["stops"]["success"] == 0.0
    assert math.isfinite(m["stops"]["settling_time"])  # settled, but stopped early
    # a move shorter than MIN_SETTLING_DISTANCE: the band floor applies
    assert abs(trajs["stops"].target - trajs["stops"].state[0, 0]) < 0.05
    # exactly on the band (inside: settled) and on the sway threshold (not below: failure)
    edges = m["on_the_edges"]
    assert edges["final_position_error"] == 0.02 and edges["settling_time"] == 2.0
    assert edges["residual_payload"] == 0.02 and edges["success"] == 0.0
