"""agents.stats against hand-computed values, textbook examples and scipy references."""

import math
import warnings

import numpy as np
import pytest
from scipy import stats

from agents.stats import (
    clopper_pearson,
    holm,
    kaplan_meier,
    mcnemar_exact,
    mean_ci,
    paired_difference,
    paired_relative_difference,
    restricted_mean,
    settling_survival,
    signed_rank_test,
)


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# Means of non-negative metrics ------------------------------------------------
def test_bootstrap_interval_is_scipys_seeded_bca():
    x = np.random.default_rng(3).lognormal(size=15)
    ref = stats.bootstrap(
        (x,), np.mean, n_resamples=9999, method="BCa", rng=np.random.default_rng(0)
    ).confidence_interval
    assert mean_ci(x) == pytest.approx((np.mean(x), ref.low, ref.high))
    assert mean_ci(x) == mean_ci(x), "seeded: a rerun gives the same interval"
    assert mean_ci(x, seed=1) != mean_ci(x)


def test_skewed_non_negative_metric_interval_stays_above_zero():
    """One large value among zeros (a chattering episode): Student-t reaches below zero."""
    x = np.array([0.0] * 9 + [200.0])
    half = stats.sem(x) * stats.t.ppf(0.975, x.size - 1)
    assert np.mean(x) - half < 0.0  # what a t interval would print
    mean, low, high = mean_ci(x)
    assert mean == 20.0 and 0.0 <= low <= mean <= high <= 200.0


@pytest.mark.parametrize("seed", range(20))
def test_no_interval_of_a_non_negative_sample_crosses_zero(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 30))
    x = rng.exponential(size=n) * (rng.random(n) < 0.3)  # mostly zeros, some large
    _, low, high = mean_ci(x)
    assert 0.0 <= low <= high


def test_mean_ci_edge_cases():
    assert mean_ci([4.0]) == (4.0, None, None)  # one value: no interval
    assert mean_ci([4.0, 4.0]) == (4.0, 4.0, 4.0)
    assert mean_ci([0.0, 0.0, 0.0]) == (0.0, 0.0, 0.0)
    assert mean_ci([1.0, math.inf]) == (math.inf, None, None)
    with pytest.raises(ValueError, match="NaN"):
        mean_ci([1.0, math.nan])
    with pytest.raises(ValueError, match="empty"):
        mean_ci([])


def test_paired_difference():
    rng = np.random.default_rng(0)
    base = rng.normal(size=30)
    better = base - 1.0 + 0.01 * rng.normal(size=30)
    mean, low, high = paired_difference(better, base)
    assert mean == pytest.approx(-1.0, abs=0.01) and low < mean < high < 0.0
    assert paired_difference(base + 2.0, base) == pytest.approx((2.0, 2.0, 2.0))
    assert paired_difference([math.inf, 1.0], [math.inf, 1.0]) == (None, None, None)
    assert paired_difference([math.inf, 1.0], [1.0, 1.0]) == (math.inf, None, None)
    with pytest.raises(ValueError, match="differ in length"):
        paired_difference([1.0], [1.0, 2.0])


# Wilcoxon signed-rank with effect sizes ---------------------------------------
def test_signed_rank_by_hand():
    # d = [1, -2, 3, 4, -5]: ranks 1..5, R+ = 1+3+4 = 8, R- = 2+5 = 7, r = 1/15.
    # Exact two-sided p: 16 of the 32 sign patterns have R- <= 7, so p = 2 * 16/32 = 1.
    t = signed_rank_test([1.0, -2.0, 3.0, 4.0, -5.0], np.zeros(5))
    assert t.rank_biserial == pytest.approx(1 / 15) and t.p_value == pytest.approx(1.0)
    assert (t.wins, t.ties, t.losses, t.win_rate) == (2, 0, 3, 0.4)
    # Lower on all six pairs: r = -1 and p = 2 / 2**6.
    t = signed_rank_test(np.zeros(6), np.arange(1.0, 7.0))
    assert t.rank_biserial == -1.0 and t.p_value == pytest.approx(2 / 64) and t.win_rate == 1.0


def test_signed_rank_zeros_count_as_half_wins_and_leave_the_test():
    # d = [0, 0, -1, -2, 3]: ranks of |-1|, |-2|, |3| = 1, 2, 3; R+ = 3 = R-, so r = 0.
    t = signed_rank_test([5.0, 5.0, 1.0, 2.0, 9.0], [5.0, 5.0, 2.0, 4.0, 6.0])
    assert (t.wins, t.ties, t.losses) == (2, 2, 1)
    assert t.win_rate == pytest.approx((2 + 0.5 * 2) / 5) and t.rank_biserial == 0.0
    assert t.p_value == pytest.approx(stats.wilcoxon([-1.0, -2.0, 3.0]).pvalue)


def test_signed_rank_matches_scipy_without_ties():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=25), rng.normal(size=25) + 0.4
    assert signed_rank_test(a, b).p_value == pytest.approx(stats.wilcoxon(a, b).pvalue)


def test_signed_rank_degenerate_samples():
    assert signed_rank_test([1.0, 2.0], [1.0, 2.0]) == (1.0, 0.0, 0.5, 0, 2, 0)  # all zero
    one = signed_rank_test([1.0], [2.0])
    assert one.p_value == 1.0 and one.rank_biserial == -1.0 and one.win_rate == 1.0
    # An infinite difference ranks above every finite one; equal infinities tie.
    t = signed_rank_test([math.inf, math.inf, 3.0, 1.0], [1.0, math.inf, 1.0, 2.0])
    assert (t.wins, t.ties, t.losses) == (1, 1, 2)
    assert t.rank_biserial == pytest.approx((3 + 2 - 1) / 6)


# Holm -------------------------------------------------------------------------
def test_holm_textbook_example():
    """The four-hypothesis example of the Holm-Bonferroni method: at alpha = 0.05 it
    rejects H1 (p = 0.01) and H4 (p = 0.005) and keeps H2 and H3."""
    adjusted = holm([0.01, 0.04, 0.03, 0.005])
    # sorted: 4 * 0.005 = 0.02, 3 * 0.01 = 0.03, 2 * 0.03 = 0.06, max(1 * 0.04, 0.06) = 0.06
    assert adjusted == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert [p < 0.05 for p in adjusted] == [True, False, False, True]


def test_holm_caps_at_one_and_checks_input():
    assert holm([0.5, 0.6, 1.0]) == [1.0, 1.0, 1.0]
    assert holm([]) == []
    assert holm([0.2, 0.2]) == pytest.approx([0.4, 0.4])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        holm([0.1, math.nan])


# Success ----------------------------------------------------------------------
def test_clopper_pearson_by_hand_and_beta_quantiles():
    low, high = clopper_pearson(0, 10)  # none of 10: upper bound 1 - (alpha/2)^(1/n)
    assert low == 0.0 and high == pytest.approx(1 - 0.025**0.1)
    low, high = clopper_pearson(10, 10)
    assert low == pytest.approx(0.025**0.1) and high == 1.0
    low, high = clopper_pearson(3, 10)
    assert low == pytest.approx(stats.beta.ppf(0.025, 3, 8))
    assert high == pytest.approx(stats.beta.ppf(0.975, 4, 7))
    assert (round(low, 4), round(high, 4)) == (0.0667, 0.6525)
    assert clopper_pearson(1, 1) == pytest.approx((0.025, 1.0))
    for bad in ((1, 0), (3, 2), (-1, 5)):
        with pytest.raises(ValueError, match="successes"):
            clopper_pearson(*bad)


def test_mcnemar_exact_by_hand():
    policy = [1, 1, 1, 1, 1, 1, 0, 0, 1, 1]
    reference = [0, 0, 0, 0, 0, 0, 0, 0, 1, 1]
    t = mcnemar_exact(policy, reference)  # 6 discordant pairs, all for the policy
    assert (t.wins, t.ties, t.losses) == (6, 4, 0)
    assert t.p_value == pytest.approx(2 * 0.5**6) and t.win_rate == pytest.approx(0.8)
    t = mcnemar_exact([1, 0, 1, 0, 1], [0, 1, 1, 0, 0])  # 2 vs 1 discordant: p = 1
    assert (t.wins, t.losses) == (2, 1) and t.p_value == 1.0
    assert mcnemar_exact([1, 0], [1, 0]).p_value == 1.0  # no discordant pair
    with pytest.raises(ValueError, match="0/1"):
        mcnemar_exact([0.5, 1.0], [1.0, 1.0])


# Kaplan-Meier -----------------------------------------------------------------
def test_kaplan_meier_by_hand():
    """Events at 1, 2, 3; censored at 2 (still at risk at 2) and at 4.
    S: 4/5 after t=1, 4/5 * 3/4 = 0.6 after t=2, 0.6 * 1/2 = 0.3 after t=3."""
    times, observed = [1.0, 2.0, 2.0, 3.0, 4.0], [True, True, False, True, False]
    event_times, survival = kaplan_meier(times, observed)
    assert event_times.tolist() == [1.0, 2.0, 3.0]
    assert survival == pytest.approx([0.8, 0.6, 0.3])
    # area: 1 * 1 + 1 * 0.8 + 1 * 0.6 + 1 * 0.3 up to 4
    assert restricted_mean(times, observed, 4.0) == pytest.approx(2.7)
    assert restricted_mean(times, observed, 2.5) == pytest.approx(1 + 0.8 + 0.5 * 0.6)


def test_settling_censored_at_the_horizon():
    s = settling_survival([0.5, 1.0, math.inf, math.inf], horizon=2.0)
    assert (s.n, s.events, s.horizon) == (4, 2, 2.0)
    assert s.median == 1.0  # S falls to 1/2 at the second settling
    # With every censoring at the horizon the restricted mean is the mean of min(T, H).
    assert s.restricted_mean == pytest.approx((0.5 + 1.0 + 2.0 + 2.0) / 4)
    fewer = settling_survival([0.5, math.inf, math.inf], horizon=2.0)
    assert fewer.median is None and fewer.restricted_mean == pytest.approx(4.5 / 3)


@pytest.mark.parametrize(
    "times, median, mean",
    [
        ([math.inf], None, 3.0),
        ([math.inf] * 4, None, 3.0),
        ([0.0, 0.0], 0.0, 0.0),
        ([1.5], 1.5, 1.5),
        ([3.0, math.inf], 3.0, 3.0),  # settles at the very end
    ],
)
def test_settling_edge_cases_are_finite(times, median, mean):
    s = settling_survival(times, horizon=3.0)
    assert s.median == median and s.restricted_mean == pytest.approx(mean)
    assert math.isfinite(s.restricted_mean)


def test_settling_input_checks():
    with pytest.raises(ValueError, match="horizon"):
        settling_survival([1.0], horizon=0.0)
    with pytest.raises(ValueError, match="lie in"):
        settling_survival([4.0], horizon=3.0)
    with pytest.raises(ValueError, match="differ in length"):
        kaplan_meier([1.0, 2.0], [True])


# No NaN and no warnings on awkward samples ------------------------------------
@pytest.mark.parametrize(
    "a, b",
    [
        ([1.0], [1.0]),
        ([1.0], [0.0]),
        ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ([2.0, 2.0, 2.0], [1.0, 1.0, 1.0]),
        ([1.0, 2.0, 2.0, 3.0], [2.0, 2.0, 1.0, 3.0]),
        ([math.inf, 1.0, 0.0], [1.0, 1.0, 0.0]),
    ],
)
def test_awkward_samples_give_no_nan(a, b):
    values = [*mean_ci(a), *paired_difference(a, b), *signed_rank_test(a, b)]
    assert not any(isinstance(v, float) and math.isnan(v) for v in values)


def test_percentile_bootstrap_where_bca_is_undefined(monkeypatch):
    """scipy's BCa returns NaN bounds for some degenerate bootstrap distributions."""
    real = stats.bootstrap

    def bca_undefined(*args, method, **kwargs):
        res = real(*args, method=method, **kwargs)
        if method == "BCa":
            res.confidence_interval = type(res.confidence_interval)(math.nan, math.nan)
        return res

    monkeypatch.setattr(stats, "bootstrap", bca_undefined)
    x = np.array([0.0, 0.0, 1.0, 5.0])
    ref = real((x,), np.mean, n_resamples=9999, method="percentile", rng=np.random.default_rng(0))
    assert mean_ci(x)[1:] == pytest.approx(tuple(ref.confidence_interval))


def test_relative_difference_is_a_ratio_of_means_not_a_mean_of_ratios():
    baseline = np.array([1.0, 1.0, 1.0, 0.001])
    values = np.array([0.8, 0.8, 0.8, 0.01])  # lower on most seeds, 10x on the tiny one
    rel = paired_relative_difference(values, baseline)
    assert rel.mean == pytest.approx((values.mean() - baseline.mean()) / baseline.mean())
    assert rel.mean < 0 < np.mean((values - baseline) / baseline)
    assert rel.low <= rel.mean <= rel.high
    assert paired_relative_difference(values, np.zeros(4)) is None
    assert paired_relative_difference([1.0, np.inf], [1.0, 1.0]) is None
