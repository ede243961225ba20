"""Aggregate statistics over runs, following rliable (Agarwal et al., NeurIPS 2021).

- :func:`iqm`: the interquartile mean, ``scipy.stats.trim_mean(x, 0.25)``: the mean
  of the middle 50 % of runs. Robust to one outlier seed, far less noisy than the
  median.
- :func:`stratified_bootstrap_ci`: percentile 95 % confidence interval of a statistic
  by resampling runs with replacement *within each task* (stratum), as rliable's
  ``StratifiedBootstrap`` does. With one task it is the ordinary bootstrap over runs.
- :func:`probability_of_improvement`: ``P(X > Y) + 0.5 P(X = Y)`` between the runs of
  two algorithms, averaged over tasks (the Mann-Whitney U statistic, normalised).

rliable itself does not import beside pandas 3, so these are written on numpy and
scipy. Every function is deterministic given its ``seed``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy import stats as _scipy_stats

BOOTSTRAP_REPS = 2000
"""Bootstrap resamples used for the leaderboard."""
CONFIDENCE = 0.95


def iqm(values: Sequence[float] | np.ndarray) -> float:
    """Interquartile mean: the mean after cutting 25 % of values off each end.

    Args:
        values: one score per run (any order). NaNs are not allowed.

    Returns:
        ``scipy.stats.trim_mean(values, 0.25)``; with fewer than 4 values nothing is
        cut and it is the plain mean.
    """
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise ValueError("iqm of no values")
    return float(_scipy_stats.trim_mean(x, 0.25))


def t_interval(values: Sequence[float] | np.ndarray, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Mean and half-width of the Student-t confidence interval, non-finite values dropped.

    For the few-seed tables (3 training seeds), where a bootstrap over 3 values says
    little. With one value the half-width is NaN (unknown), with none both are NaN.
    """
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    if x.size == 1:
        return float(x[0]), float("nan")
    half = _scipy_stats.t.ppf(0.5 + confidence / 2, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    return float(x.mean()), float(half)


def _as_matrix(scores: Sequence[float] | Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    x = np.asarray(scores, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"scores must be (runs,) or (runs, tasks) with runs >= 1; got shape {x.shape}")
    return x


def stratified_bootstrap_ci(
    scores: Sequence[float] | Sequence[Sequence[float]] | np.ndarray,
    statistic: Callable[[np.ndarray], float] = iqm,
    *,
    reps: int = BOOTSTRAP_REPS,
    confidence: float = CONFIDENCE,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap CI of ``statistic`` over runs, stratified by task.

    Args:
        scores: ``(runs,)`` or ``(runs, tasks)``. Each resample draws ``runs`` rows
            with replacement independently in every task column.
        statistic: maps a ``(runs, tasks)`` resample to a number; the default IQM
            pools all entries (rliable's aggregate IQM).
        reps: number of bootstrap resamples.
        confidence: two-sided coverage, e.g. 0.95.
        seed: seed of the resampling generator.

    Returns:
        ``(low, high)``: the ``(1 - confidence) / 2`` and ``(1 + confidence) / 2``
        percentiles of the bootstrap distribution (numpy's linear interpolation).
    """
    x = _as_matrix(scores)
    runs, tasks = x.shape
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, runs, size=(reps, runs, tasks))
    cols = np.arange(tasks)[None, None, :]
    resamples = x[idx, cols]  # (reps, runs, tasks)
    if statistic is iqm:  # vectorised fast path, same numbers as calling iqm per resample
        dist = _scipy_stats.trim_mean(resamples.reshape(reps, -1), 0.25, axis=1)
    else:
        dist = np.array([statistic(r) for r in resamples])
    alpha = (1.0 - confidence) / 2.0
    low, high = np.percentile(dist, [100 * alpha, 100 * (1 - alpha)])
    return float(low), float(high)


def probability_of_improvement(
    x: Sequence[float] | Sequence[Sequence[float]] | np.ndarray,
    y: Sequence[float] | Sequence[Sequence[float]] | np.ndarray,
) -> float:
    """``P(X > Y) + 0.5 P(X = Y)`` for a random run of X against one of Y, averaged over tasks.

    Args:
        x: ``(runs_x,)`` or ``(runs_x, tasks)`` scores of algorithm X (higher is better).
        y: ``(runs_y,)`` or ``(runs_y, tasks)`` scores of algorithm Y, same tasks.

    Returns:
        A probability in [0, 1]; 0.5 means no difference.
    """
    a, b = _as_matrix(x), _as_matrix(y)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x and y must cover the same tasks; got {a.shape[1]} and {b.shape[1]}")
    per_task = []
    for t in range(a.shape[1]):
        diff = a[:, t][:, None] - b[:, t][None, :]
        per_task.append(float(np.mean(diff > 0) + 0.5 * np.mean(diff == 0)))
    return float(np.mean(per_task))
