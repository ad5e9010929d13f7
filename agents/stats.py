"""Confidence intervals for benchmark results (95 % by default)."""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import stats

__all__ = ["CONFIDENCE", "mean_ci", "paired_difference"]

CONFIDENCE = 0.95
N_RESAMPLES = 9999


def _finite(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).reshape(-1)


def mean_ci(values, confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """``(mean, low, high)``: Student-t interval of the mean over episodes.

    Non-finite samples (an unsettled run's ``inf``) make the mean and interval
    ``inf``; a single sample or identical samples give a zero-width interval.
    """
    a = _finite(values)
    mean = float(np.mean(a))
    if not np.isfinite(a).all():
        return mean, math.nan, math.nan
    if a.size < 2 or np.ptp(a) == 0.0:
        return mean, mean, mean
    half = stats.sem(a) * stats.t.ppf(0.5 + confidence / 2, a.size - 1)
    return mean, float(mean - half), float(mean + half)


def paired_difference(
    values, baseline, seed: int = 0, confidence: float = CONFIDENCE
) -> tuple[float, float, float]:
    """``(mean, low, high)`` of ``values - baseline`` (same seeds, same order).

    The interval is ``scipy.stats.bootstrap`` (BCa, ``N_RESAMPLES``, seeded so a
    rerun reproduces it); it falls back to the percentile method where BCa is
    undefined (nearly constant differences) and is zero-width when all differences
    are equal. ``nan`` if any difference is not finite.
    """
    a, b = _finite(values), _finite(baseline)
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.size} vs {b.size}")
    d = a - b
    mean = float(np.mean(d))
    if not np.isfinite(d).all():
        return mean, math.nan, math.nan
    if d.size < 2 or np.ptp(d) == 0.0:
        return mean, mean, mean
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = stats.bootstrap(
                (d,),
                np.mean,
                n_resamples=N_RESAMPLES,
                confidence_level=confidence,
                method=method,
                rng=np.random.default_rng(seed),
            )
        low, high = res.confidence_interval
        if np.isfinite(low) and np.isfinite(high):
            return mean, float(low), float(high)
    return mean, math.nan, math.nan
