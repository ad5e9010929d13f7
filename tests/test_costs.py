"""The named episode costs of ``crane_gym.costs``: data, definitions and their calibration."""

import math
import subprocess
import sys

import numpy as np
import pytest

from crane_gym import costs
from crane_gym.actuator import DEFAULT_MAX_FORCE
from crane_gym.costs import (
    MOTION,
    MOTION_TERMS,
    PAPER,
    PAPER_SCALES,
    PAPER_TERMS,
    PRESETS,
    SCALED_TERMS,
    TRACKING,
    CostPreset,
    cost_metrics,
    episode_cost,
    excess_metrics,
    needs_baseline,
    resolve_cost,
)
from crane_gym.metrics import Trajectory
from crane_gym.reward import QuadraticCost


def _trajectory(n=400, dt=0.001, terminated=False, seed=0, amplitude=0.05):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    state = amplitude * rng.standard_normal((n, 6))
    state[:, 0] += 1.0
    force = 20.0 * rng.standard_normal(n)
    xi = rng.standard_normal(n)
    return Trajectory(t, state, force, target=1.0, terminated=terminated, xi=xi)


# Calibration ----------------------------------------------------------------------------
def test_stored_paper_scales_are_what_the_command_computes():
    """The PAPER_SCALES block is written by `python -m tools.cost_scales --write`."""
    from tools import cost_scales

    rows = cost_scales.calibration_metrics()
    computed = cost_scales.compute_scales(rows)
    assert set(computed) == set(SCALED_TERMS) == set(PAPER_SCALES)
    assert set(PAPER_TERMS) | set(MOTION_TERMS) == set(SCALED_TERMS)
    for term in SCALED_TERMS:
        assert PAPER_SCALES[term] == pytest.approx(computed[term], rel=1e-6), (
            f"{term}: run python -m tools.cost_scales --write"
        )
    assert costs.PAPER_SCALES_SOURCE == cost_scales.source_text()
    # Normalised by their own means, Table 3 on the paper cases costs the weights' sum, 1.
    assert np.mean([PAPER(r) for r in rows]) == pytest.approx(1.0, rel=1e-6)
    assert sum(PAPER.weights[k] for k in PAPER_TERMS) == pytest.approx(1.0)
    assert np.mean([MOTION(r) for r in rows]) == pytest.approx(1.0, rel=1e-6)


def test_the_scales_block_is_rewritten_in_place(tmp_path):
    from tools import cost_scales

    target = tmp_path / "costs.py"
    target.write_text(
        "head\n# BEGIN PAPER_SCALES (x)\nPAPER_SCALES = {}\n# END PAPER_SCALES\ntail\n"
    )
    cost_scales.write_scales({"mae_position": 0.5}, target)
    text = target.read_text()
    assert text.startswith(
        'head\n# BEGIN PAPER_SCALES (x)\nPAPER_SCALES = {\n    "mae_position": 0.5,'
    )
    assert text.endswith("# END PAPER_SCALES\ntail\n")
    target.write_text("no block\n")
    with pytest.raises(RuntimeError, match="BEGIN PAPER_SCALES"):
        cost_scales.write_scales({"mae_position": 0.5}, target)


# Definitions ------------------------------------------------------------------------------
def test_tracking_is_minus_the_mean_default_reward():
    """On a full episode the tracking cost is minus the mean QuadraticCost reward per sample."""
    traj = _trajectory()
    e = traj.state[:, 0] - traj.target
    reward = QuadraticCost()(e, traj.state[:, 2], traj.state[:, 4], traj.force / DEFAULT_MAX_FORCE)
    assert episode_cost("tracking", traj) == pytest.approx(-np.mean(reward), rel=1e-12)
    assert episode_cost(TRACKING, traj) == episode_cost("tracking", traj)


def test_paper_cost_by_hand():
    traj = _trajectory()
    m = cost_metrics(traj)
    duration = traj.t.size * 0.001
    assert m["duration"] == pytest.approx(duration)
    assert m["force_variation_rate"] == pytest.approx(
        np.sum(np.abs(np.diff(traj.force))) / duration
    )
    by_hand = sum(m[k] / PAPER_SCALES[k] for k in PAPER_TERMS) / len(PAPER_TERMS)
    assert episode_cost("paper", traj) == pytest.approx(by_hand, rel=1e-12)
    assert PAPER.contributions(m)["mae_xi"] == pytest.approx(
        m["mae_xi"] / PAPER_SCALES["mae_xi"] / 6
    )


def test_motion_cost_by_hand():
    """Position error and payload sway as MAE and the peak force, equally weighted."""
    traj = _trajectory()
    m = cost_metrics(traj)
    assert m["peak_force"] == pytest.approx(np.max(np.abs(traj.force)))
    assert m["mae_payload"] == pytest.approx(np.mean(np.abs(traj.state[:, 4])))
    by_hand = sum(m[k] / PAPER_SCALES[k] for k in MOTION_TERMS) / 3
    assert episode_cost("motion", traj) == pytest.approx(by_hand, rel=1e-12)
    assert MOTION.terms == (*MOTION_TERMS, "terminated", "unfinished")
    louder = Trajectory(traj.t, traj.state, 2.0 * traj.force, traj.target, xi=traj.xi)
    assert episode_cost("motion", louder) - episode_cost("motion", traj) == pytest.approx(
        m["peak_force"] / PAPER_SCALES["peak_force"] / 3
    )


def test_positioning_cost_by_hand():
    """Position and payload MAE, and the payload MAE and peak above the baseline's."""
    traj = _trajectory()
    louder = Trajectory(traj.t, traj.state * 1.5, 2.0 * traj.force, traj.target, xi=traj.xi)
    m, base = cost_metrics(louder), cost_metrics(traj)
    excess = excess_metrics(m, base)
    assert excess["peak_force_excess"] == pytest.approx(m["peak_force"] - base["peak_force"])
    assert excess["mae_payload_excess"] == pytest.approx(m["mae_payload"] - base["mae_payload"])
    assert excess_metrics(base, m) == {"mae_payload_excess": 0.0, "peak_force_excess": 0.0}
    share = {k: m[k] / PAPER_SCALES[k] for k in ("mae_position", "mae_payload")}
    by_hand = share["mae_position"] / 2 + share["mae_payload"] / 4 + 2 * (
        excess["mae_payload_excess"] / PAPER_SCALES["mae_payload"]
        + excess["peak_force_excess"] / PAPER_SCALES["peak_force"]
    )
    assert episode_cost("positioning", {**m, **excess}) == pytest.approx(by_hand, rel=1e-12)
    assert needs_baseline("positioning") and not needs_baseline("motion")
    with pytest.raises(ValueError, match="needs the metric"):
        episode_cost("positioning", traj)


def test_a_stop_costs_more_the_earlier_it_comes():
    horizon = 1.0
    early = _trajectory(n=200, terminated=True)  # 0.2 s of a 1 s episode
    late = _trajectory(n=800, terminated=True)
    full = _trajectory(n=1000)
    m_early, m_late = cost_metrics(early, horizon), cost_metrics(late, horizon)
    assert m_early["unfinished"] == pytest.approx(0.8)
    assert m_late["unfinished"] == pytest.approx(0.2)
    assert cost_metrics(full, horizon)["unfinished"] == 0.0
    assert cost_metrics(early)["unfinished"] == 1.0  # no horizon: wholly unfinished

    def stop_cost(m):
        c = PAPER.contributions(m)
        return c["terminated"] + c["unfinished"]

    penalty = costs.PAPER_STOP_PENALTY
    assert stop_cost(m_early) == pytest.approx(penalty / 2 * (1 + 0.8))
    assert stop_cost(m_late) == pytest.approx(penalty / 2 * (1 + 0.2))
    assert stop_cost(cost_metrics(full, horizon)) == 0.0
    with pytest.raises(ValueError, match="horizon"):
        cost_metrics(early, horizon=0.0)


def test_replace_updates_the_named_terms_and_a_zero_weight_is_not_required():
    no_xi = PAPER.replace(weights={"mae_xi": 0.0})
    assert no_xi.weights["mae_position"] == PAPER.weights["mae_position"]
    assert "mae_xi" not in no_xi.terms
    traj = _trajectory()
    traj.xi = None  # a controller without a sliding variable
    with pytest.raises(
        ValueError, match=r"needs the metric\(s\) \['mae_xi'\].*weights=\{'mae_xi': 0.0\}"
    ):
        episode_cost(PAPER, traj)
    m = cost_metrics(traj)
    assert episode_cost(no_xi, traj) == pytest.approx(
        sum(m[k] / PAPER_SCALES[k] for k in PAPER_TERMS if k != "mae_xi") / 6
    )
    rescaled = PAPER.replace(scales={"mae_position": 2 * PAPER_SCALES["mae_position"]}, name="p2")
    assert rescaled.name == "p2" and rescaled.scales["mae_hook"] == PAPER_SCALES["mae_hook"]
    with pytest.raises(ValueError, match="unknown field"):
        PAPER.replace(weight={})


@pytest.mark.parametrize(
    ("weights", "scales", "match"),
    [
        ({"a": -1.0}, {"a": 1.0}, r"weights\['a'\] must be finite and >= 0"),
        ({"a": math.nan}, {"a": 1.0}, "finite"),
        ({"a": "x"}, {"a": 1.0}, "must be a number"),
        ({"a": 1.0}, {"a": 0.0}, r"scales\['a'\] must be finite and > 0"),
        ({"a": 1.0}, {}, r"weighted terms \['a'\] have no scale"),
        ([("a", 1.0)], {"a": 1.0}, "weights must be a mapping"),
    ],
)
def test_bad_presets_are_refused(weights, scales, match):
    with pytest.raises(ValueError, match=match):
        CostPreset("bad", weights=weights, scales=scales)


def test_presets_are_frozen_data():
    assert set(PRESETS) == {"paper", "tracking", "motion", "positioning"}
    with pytest.raises(TypeError):
        PAPER.weights["mae_xi"] = 2.0
    assert PAPER.to_dict()["weights"]["mae_position"] == pytest.approx(1 / 6)


def test_a_callable_is_accepted_where_a_preset_is():
    traj = _trajectory()
    assert episode_cost(lambda m: 2 * m["mae_position"], traj) == pytest.approx(
        2 * np.mean(np.abs(traj.position_error))
    )
    assert episode_cost("paper", cost_metrics(traj)) == episode_cost("paper", traj)
    presets = r"\['motion', 'paper', 'positioning', 'tracking'\]"
    with pytest.raises(ValueError, match=r"unknown cost 'nope'; presets: " + presets):
        resolve_cost("nope")
    with pytest.raises(ValueError, match="must be a preset name"):
        resolve_cost(3)
    with pytest.raises(ValueError, match="Trajectory or a metrics mapping"):
        episode_cost("paper", [1, 2])


def test_the_cost_module_imports_no_env():
    code = (
        "import sys, crane_gym.costs\n"
        "bad = [m for m in sys.modules if m.startswith(('crane_gym.envs', 'crane_gym.vector', "
        "'baselines', 'agents'))]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
