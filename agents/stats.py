"""Statistics of benchmark results, chosen so that small or awkward samples do not overclaim.

* Means of the (non-negative) metrics: seeded bootstrap intervals (BCa, percentile where
  BCa is undefined), which stay inside the range of the data, so never below zero.
* Paired comparisons on the same seeds: the Wilcoxon signed-rank test, with the
  matched-pairs rank-biserial correlation and the win rate as effect sizes, next to the
  bootstrap interval of the mean difference.
* Success: Clopper-Pearson intervals; two policies compared by the exact McNemar test.
* Settling time: right-censored at the horizon when a run never settles; summarised by
  the Kaplan-Meier median and restricted mean.
* :func:`holm` corrects a family of p-values for multiple testing.

No function returns NaN: an undefined value is ``None`` (and an infinite one only comes
from an infinite sample). NaN input and mismatched lengths raise ``ValueError``.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
from scipy import stats

__all__ = [
    "ALPHA",
    "CONFIDENCE",
    "MIN_PAIRS",
    "N_RESAMPLES",
    "Interval",
    "McNemarTest",
    "SignedRankTest",
    "Survival",
    "clopper_pearson",
    "holm",
    "kaplan_meier",
    "mcnemar_exact",
    "mean_ci",
    "paired_difference",
    "paired_relative_difference",
    "restricted_mean",
    "settling_survival",
    "signed_rank_test",
]

#: Significance level of the (Holm-adjusted) tests.
ALPHA = 0.05
#: Level of the confidence intervals.
CONFIDENCE = 1.0 - ALPHA
N_RESAMPLES = 9999
#: Fewer pairs than this: no significance marks and no verdicts.
MIN_PAIRS = 10


class Interval(NamedTuple):
    """A mean and its confidence interval (``None``: undefined, see :func:`mean_ci`)."""

    mean: float | None
    low: float | None
    high: float | None


class SignedRankTest(NamedTuple):
    """Wilcoxon signed-rank test of ``values - baseline`` (lower values are better).

    ``rank_biserial`` is in ``[-1, 1]``: ``-1`` if ``values`` is lower on every pair.
    ``win_rate`` is the share of pairs where ``values`` is lower, ties counting one half.
    """

    p_value: float
    rank_biserial: float
    win_rate: float
    wins: int
    ties: int
    losses: int


class McNemarTest(NamedTuple):
    """Exact McNemar test of two paired success records.

    ``wins``: pairs where only the policy succeeds; ``losses``: only the reference;
    ``ties``: both or neither. ``win_rate`` counts ties one half, as above.
    """

    p_value: float
    win_rate: float
    wins: int
    ties: int
    losses: int


class Survival(NamedTuple):
    """Kaplan-Meier summary of times to an event, censored at ``horizon``."""

    n: int
    events: int
    horizon: float
    median: float | None  # ``None``: the survival curve never falls to one half
    restricted_mean: float  # area under the survival curve from 0 to ``horizon``


def _sample(values, name: str = "values") -> np.ndarray:
    a = np.asarray(values, dtype=np.float64).reshape(-1)
    if a.size == 0:
        raise ValueError(f"{name} is empty")
    if np.isnan(a).any():
        raise ValueError(f"{name} contains NaN")
    return a


def _pair(values, baseline) -> tuple[np.ndarray, np.ndarray]:
    a, b = _sample(values), _sample(baseline, "baseline")
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.size} vs {b.size}")
    return a, b


def _bootstrap_mean(a: np.ndarray, seed: int, confidence: float) -> Interval:
    """Seeded BCa interval of the mean; the percentile method where BCa is undefined.

    ``a`` may hold infinities and NaN (from ``inf - inf``): no interval, and no mean
    where it is undefined."""
    if not np.isfinite(a).all():
        with np.errstate(invalid="ignore"):
            mean = float(np.mean(a))
        return Interval(None if np.isnan(mean) else mean, None, None)
    mean = float(np.mean(a))
    if a.size < 2:
        return Interval(mean, None, None)
    if np.ptp(a) == 0.0:
        return Interval(mean, mean, mean)
    interval = _bootstrap((a,), np.mean, seed, confidence)
    if interval is None:
        raise AssertionError("the percentile bootstrap of finite data is finite")
    return Interval(mean, *interval)


def _bootstrap(samples, statistic, seed: int, confidence: float, paired: bool = False):
    """Seeded BCa ``(low, high)`` of ``statistic``, the percentile method where BCa is
    undefined; ``None`` if neither is finite."""
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # BCa warns where it is undefined: fall back
            res = stats.bootstrap(
                samples,
                statistic,
                paired=paired,
                n_resamples=N_RESAMPLES,
                confidence_level=confidence,
                method=method,
                rng=np.random.default_rng(seed),
            )
        low, high = res.confidence_interval
        if np.isfinite(low) and np.isfinite(high):
            return float(low), float(high)
    return None


def mean_ci(values, seed: int = 0, confidence: float = CONFIDENCE) -> Interval:
    """Mean over episodes with a seeded bootstrap interval.

    A bootstrap interval lies within the range of the data, so the interval of a
    non-negative metric never reaches below zero. One value has no interval; identical
    values a zero-width one; an infinite value an infinite mean and no interval.
    """
    return _bootstrap_mean(_sample(values), seed, confidence)


def paired_difference(values, baseline, seed: int = 0, confidence: float = CONFIDENCE) -> Interval:
    """Mean of ``values - baseline`` (same seeds, same order) with its bootstrap interval.

    An infinity on either side leaves no interval; on both sides of one pair, no mean.
    """
    a, b = _pair(values, baseline)
    with np.errstate(invalid="ignore"):
        return _bootstrap_mean(a - b, seed, confidence)


def paired_relative_difference(
    values, baseline, seed: int = 0, confidence: float = CONFIDENCE
) -> Interval | None:
    """The mean paired difference as a share of the baseline's mean,
    ``(mean(values) - mean(baseline)) / mean(baseline)`` (``-0.2``: 20 % lower), with a
    seeded paired bootstrap interval; ``None`` where the baseline's mean is 0 or a value
    is not finite. A ratio of means, not a mean of per-seed ratios: a few seeds where the
    baseline is nearly 0 would dominate the latter."""
    a, b = _pair(values, baseline)
    if not (np.isfinite(a).all() and np.isfinite(b).all()) or np.mean(b) == 0:
        return None

    def relative(x, y, axis=-1):
        return (np.mean(x, axis=axis) - np.mean(y, axis=axis)) / np.mean(y, axis=axis)

    estimate = float(relative(a, b))
    if a.size < 2:
        return Interval(estimate, None, None)
    if np.ptp(a - b) == 0.0 and np.ptp(b) == 0.0:
        return Interval(estimate, estimate, estimate)
    interval = _bootstrap((a, b), relative, seed, confidence, paired=True)
    return Interval(estimate, *(interval or (None, None)))


def _differences(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a - b`` for ranking: equal values (also equal infinities) tie at 0 and an
    infinite difference ranks above every finite one."""
    with np.errstate(invalid="ignore"):
        d = np.where(a == b, 0.0, a - b)
    finite = np.isfinite(d)
    if not finite.all():
        top = 2.0 * (np.max(np.abs(d[finite]), initial=0.0) + 1.0)
        d = np.where(finite, d, np.sign(d) * top)
    return d


def signed_rank_test(values, baseline) -> SignedRankTest:
    """Two-sided Wilcoxon signed-rank test of ``values - baseline`` with effect sizes.

    Zero differences are dropped (Wilcoxon's convention) from the test and from the
    rank-biserial correlation; they count as ties in the win rate. scipy gives the
    exact p-value without ties, exhaustive permutations with ties up to 13 pairs, the
    normal approximation above. All-zero differences: ``p = 1``, ``r = 0``.
    """
    d = _differences(*_pair(values, baseline))
    wins, ties = int(np.sum(d < 0)), int(np.sum(d == 0))
    losses = d.size - wins - ties
    win_rate = (wins + 0.5 * ties) / d.size
    nonzero = d[d != 0]
    if nonzero.size == 0:
        return SignedRankTest(1.0, 0.0, win_rate, wins, ties, losses)
    ranks = stats.rankdata(np.abs(nonzero))
    r = float((ranks[nonzero > 0].sum() - ranks[nonzero < 0].sum()) / ranks.sum())
    p = float(stats.wilcoxon(nonzero, method="auto").pvalue)
    return SignedRankTest(min(p, 1.0), r, win_rate, wins, ties, losses)


def holm(p_values) -> list[float]:
    """Holm's step-down adjusted p-values: reject ``H_i`` at level ``alpha`` iff
    ``adjusted[i] < alpha`` controls the family-wise error rate."""
    p = np.asarray(p_values, dtype=np.float64).reshape(-1)
    if np.isnan(p).any() or (p < 0).any() or (p > 1).any():
        raise ValueError(f"p-values must lie in [0, 1], got {p.tolist()}")
    m = p.size
    order = np.argsort(p, kind="stable")
    stepped = np.maximum.accumulate((m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.minimum(stepped, 1.0)
    return adjusted.tolist()


def clopper_pearson(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a success probability from ``successes``/``n``."""
    if n < 1 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n and n >= 1, got {successes}/{n}")
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence, method="exact")
    return float(ci.low), float(ci.high)


def _binary(values, name: str) -> np.ndarray:
    a = _sample(values, name)
    if not np.isin(a, (0.0, 1.0)).all():
        raise ValueError(f"{name} must be 0/1 success flags, got {sorted(set(a.tolist()))}")
    return a.astype(bool)


def mcnemar_exact(policy_success, reference_success) -> McNemarTest:
    """Exact McNemar test: a two-sided binomial test (p = 1/2) on the discordant pairs."""
    a = _binary(policy_success, "policy_success")
    b = _binary(reference_success, "reference_success")
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.size} vs {b.size}")
    wins, losses = int(np.sum(a & ~b)), int(np.sum(~a & b))
    ties = a.size - wins - losses
    discordant = wins + losses
    p = float(stats.binomtest(wins, discordant).pvalue) if discordant else 1.0
    return McNemarTest(min(p, 1.0), (wins + 0.5 * ties) / a.size, wins, ties, losses)


def kaplan_meier(times, observed) -> tuple[np.ndarray, np.ndarray]:
    """Kaplan-Meier survival curve: the distinct event times and ``S`` just after each.

    ``observed[i]`` is False for a censored time (the event had not happened by then);
    a censored subject is still at risk at its own censoring time.
    """
    t = _sample(times, "times")
    event = np.asarray(observed, dtype=bool).reshape(-1)
    if event.shape != t.shape:
        raise ValueError(f"times and observed differ in length: {t.size} vs {event.size}")
    event_times = np.unique(t[event])
    at_risk = (t[None, :] >= event_times[:, None]).sum(axis=1)
    events = ((t[None, :] == event_times[:, None]) & event[None, :]).sum(axis=1)
    return event_times, np.cumprod(1.0 - events / at_risk)


def restricted_mean(times, observed, horizon: float) -> float:
    """Kaplan-Meier restricted mean: the area under ``S(t)`` from 0 to ``horizon``."""
    return _restricted_mean(*kaplan_meier(times, observed), float(horizon))


def _restricted_mean(event_times, survival, horizon: float) -> float:
    inside = event_times < horizon
    edges = np.concatenate([[0.0], event_times[inside], [horizon]])
    levels = np.concatenate([[1.0], survival[inside]])
    return float(np.sum(np.diff(edges) * levels))


def settling_survival(settling_times, horizon: float) -> Survival:
    """Settling times with ``inf`` (never settled) censored at ``horizon`` [s]."""
    t = _sample(settling_times, "settling_times")
    if not (np.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon must be finite and > 0, got {horizon}")
    settled = np.isfinite(t)
    if (t[settled] < 0).any() or (t[settled] > horizon).any():
        raise ValueError(f"settling times must lie in [0, horizon={horizon}], got {t.tolist()}")
    times = np.where(settled, t, horizon)
    event_times, survival = kaplan_meier(times, settled)
    half = np.flatnonzero(survival <= 0.5)
    median = float(event_times[half[0]]) if half.size else None
    return Survival(
        n=int(t.size),
        events=int(settled.sum()),
        horizon=float(horizon),
        median=median,
        restricted_mean=_restricted_mean(event_times, survival, float(horizon)),
    )
