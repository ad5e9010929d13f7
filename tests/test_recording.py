"""Recording only some controller internals: same episodes, clear errors."""

import numpy as np
import pytest

from agents.tuning.evaluate import EpisodeSetup, GainEvaluator
from crane_gym.recording import INTERNALS, TRAJECTORY_INTERNALS, run_batch
from crane_gym.vector import DPCraneVectorEnv
from tests.helpers import BlowsUpInstanceZero, N


def _gain_trial(setup, seeds, sets, record_internals):
    evaluator = GainEvaluator(setup, seeds)
    evaluator.record_internals = record_internals
    try:
        return evaluator.run(sets)
    finally:
        evaluator.close()


@pytest.mark.parametrize("scenario", ["mismatch", "random-ic"])
def test_a_gain_trial_costs_the_same_recording_only_xi(scenario):
    """Every cost metric of every (set, seed) is equal (==) with all internals recorded
    and with only ``xi``, the evaluator's default."""
    setup = EpisodeSetup("nsstc", scenario, episode_duration=0.4)
    sets = [{}, {"theta": 6.0, "lambda1": 10.0}]
    seeds = [3, 11, 12]
    full = _gain_trial(setup, seeds, sets, INTERNALS)
    only_xi = _gain_trial(setup, seeds, sets, TRAJECTORY_INTERNALS)
    assert full == only_xi
    assert all("mae_xi" in row for rows in only_xi for row in rows)
    assert GainEvaluator.record_internals == ("xi",)


def test_unrecorded_internals_are_read_only_nan():
    env = DPCraneVectorEnv(2, episode_duration=0.02)
    xi = np.array([1.0, 2.0])
    provided = {"xi": xi, "w": xi}  # more than recorded: "w" is not read
    record, _ = run_batch(env, [0, 1], internals=lambda: provided, record_internals=["xi"])
    np.testing.assert_array_equal(record.xi, np.broadcast_to(xi[:, None], record.xi.shape))
    for name in ("w", "u_eq", "u_sw"):
        signal = getattr(record, name)
        assert signal.shape == record.force.shape and np.isnan(signal).all()
        assert not signal.flags.writeable


@pytest.mark.parametrize(
    "names, match",
    [
        (["xi", "sigma"], r"record_internals: unknown \['sigma'\]; allowed: \['xi', 'w'"),
        ("xi", "record_internals must be a sequence of names"),
    ],
)
def test_unknown_internals_are_refused_by_name(names, match):
    env = DPCraneVectorEnv(2, episode_duration=0.02)
    with pytest.raises(ValueError, match=match):
        run_batch(env, [0, 1], internals=lambda: {}, record_internals=names)
    with pytest.raises(ValueError, match=match):
        run_batch(env, [0, 1], record_internals=names)  # also without a controller


@pytest.mark.filterwarnings("ignore:BlowsUpInstanceZero does not declare")
def test_an_instance_that_stops_mid_step_ends_its_record_alone():
    """Instance 0 diverges inside an env step (it misses substeps the others record): the
    others' records equal those of a twin env without it, instance 0's ends at its last
    finite substep, NaN after it."""
    records = []
    for matched in (BlowsUpInstanceZero(), None):
        env = DPCraneVectorEnv(N, episode_duration=0.05, matched_disturbance=matched)
        xi = np.arange(N, dtype=np.float64)
        record, _ = run_batch(env, 2, internals=lambda xi=xi: {"xi": xi}, record_internals=["xi"])
        records.append(record)
    blown, twin = records
    assert blown.end.tolist() == [26, 50, 50, 50] and twin.end.tolist() == [50] * N
    for name in ("state", "force", "unmatched", "xi"):
        np.testing.assert_array_equal(getattr(blown, name)[1:], getattr(twin, name)[1:])
        assert np.isfinite(getattr(blown, name)[0, :26]).all()
        assert np.isnan(getattr(blown, name)[0, 26:]).all()
