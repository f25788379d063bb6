"""Statistics over seeds (rliable's recommendations, with scipy and numpy): percentile bootstrap CIs
of the mean and the IQM, bootstrap bands for learning curves, and the probability of improvement."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from scipy import stats

Array = np.ndarray[Any, Any]
SOLVED = 475.0  # gymnasium's reward_threshold for CartPole-v1: a test mean at least this solves it
RESAMPLES = 10_000
BAND_RESAMPLES = 2_000


def mean_ci(scores: Array, confidence: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap CI of the mean over seeds (scipy; with one task, the stratified bootstrap)."""
    return _ci(scores, np.mean, confidence)


def iqm(scores: Array) -> float:
    """Interquartile mean: the mean of the middle 50% (scipy's 25% trimmed mean)."""
    return float(stats.trim_mean(scores, 0.25))


def iqm_ci(scores: Array, confidence: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap CI of the IQM over seeds."""
    return _ci(scores, lambda x, axis=-1: stats.trim_mean(x, 0.25, axis=axis), confidence)


def _ci(scores: Array, statistic: Any, confidence: float) -> tuple[float, float]:
    scores = np.asarray(scores, dtype=float)
    if len(scores) < 2:
        return float("nan"), float("nan")
    if np.all(scores == scores[0]):
        return float(scores[0]), float(scores[0])
    result = stats.bootstrap(
        (scores,),
        statistic,
        confidence_level=confidence,
        n_resamples=RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(0),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def bootstrap_band(
    curves: Array, low: float = -np.inf, high: float = np.inf, confidence: float = 0.95
) -> tuple[Array, Array, Array]:
    """Mean over seeds and its percentile bootstrap CI at each point of ``curves`` (seeds x points),
    clipped to the metric's range [low, high]; NaN entries (a seed that ended earlier) are skipped."""
    curves = np.asarray(curves, dtype=float)
    rng = np.random.default_rng(0)
    seeds = curves.shape[0]
    picks = rng.integers(0, seeds, size=(BAND_RESAMPLES, seeds))
    with warnings.catch_warnings():  # points no seed reached stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(curves, axis=0)
        resampled = np.nanmean(curves[picks], axis=1)  # (resamples, points)
        tail = (1 - confidence) / 2
        band_low, band_high = np.nanquantile(resampled, [tail, 1 - tail], axis=0)
    return mean, np.clip(band_low, low, high), np.clip(band_high, low, high)


def probability_of_improvement(x: Array, y: Array) -> float:
    """P(X > Y) for a random seed of each (ties count half): the Mann-Whitney U statistic / (n m)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    greater = (x[:, None] > y[None, :]).mean()
    ties = (x[:, None] == y[None, :]).mean()
    return float(greater + 0.5 * ties)


def probability_of_improvement_ci(x: Array, y: Array, confidence: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap CI of :func:`probability_of_improvement`, each sample resampled alone."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) < 2 or len(y) < 2:
        return float("nan"), float("nan")
    value = probability_of_improvement(x, y)
    if np.all(x == x[0]) and np.all(y == y[0]):
        return value, value
    result = stats.bootstrap(
        (x, y),
        lambda a, b, axis=-1: np.mean(
            (a[..., :, None] > b[..., None, :]) + 0.5 * (a[..., :, None] == b[..., None, :]), axis=(-2, -1)
        ),
        confidence_level=confidence,
        n_resamples=RESAMPLES,
        method="percentile",
        paired=False,
        vectorized=True,
        rng=np.random.default_rng(0),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)
