"""Statistics for comparing agents across seeds (after Agarwal et al. 2021, rliable).

Scores form a matrix ``(n_runs, n_tasks)``: here one row per seed and one column per
evaluation episode (every seed runs the same episode list). The interquartile mean
(IQM) is the mean of the middle 50 % of all scores; its confidence interval comes from
a *stratified* bootstrap: each column's runs are resampled with replacement on their
own, so every task keeps its weight.
"""

from __future__ import annotations

import numpy as np

__all__ = ["bootstrap_ci", "iqm", "stratified_bootstrap_ci"]


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of all entries: the mean of those between the 25th and 75th
    percentile, with fractional weights at the two edges (scipy's ``trim_mean(x,
    0.25)`` for sample sizes divisible by 4, exact interpolation otherwise)."""
    x = np.sort(np.asarray(scores, dtype=np.float64).ravel())
    n = x.size
    if n == 0:
        return float("nan")
    lo, hi = 0.25 * n, 0.75 * n
    # weight of sample i = overlap of [i, i+1) with [lo, hi)
    idx = np.arange(n)
    w = np.clip(np.minimum(idx + 1, hi) - np.maximum(idx, lo), 0.0, 1.0)
    return float(np.dot(w, x) / w.sum())


def stratified_bootstrap_ci(
    scores: np.ndarray,
    statistic=iqm,
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile confidence interval of ``statistic`` over a ``(runs, tasks)`` matrix,
    resampling runs with replacement within each task (column)."""
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim == 1:
        s = s[:, None]
    n_runs, n_tasks = s.shape
    if n_runs == 0 or n_tasks == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    stats = np.empty(reps)
    cols = np.arange(n_tasks)[None, :]
    for r in range(reps):
        rows = rng.integers(0, n_runs, size=(n_runs, n_tasks))
        stats[r] = statistic(s[rows, cols])
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(stats, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def bootstrap_ci(
    values: np.ndarray,
    statistic=np.mean,
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic`` over a 1-d sample."""
    v = np.asarray(values, dtype=np.float64).ravel()
    if v.size == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, v.size, size=(reps, v.size))
    stats = np.array([statistic(v[i]) for i in idx])
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(stats, [alpha, 1.0 - alpha])
    return float(lo), float(hi)
