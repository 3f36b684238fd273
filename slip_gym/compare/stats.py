"""Statistics for comparing agents (after Agarwal et al. 2021, rliable).

Scores form an array ``(train_seeds, eval_seeds, episodes)``: one entry per training
seed of the agent, evaluation seed and episode. Each evaluation seed draws its own
episode list (start speeds and target schedules); within an evaluation seed, every
agent and every training seed runs that same list, so episode ``(s, e)`` is one *task*
that all agents share and pairs can be compared episode by episode.

Intervals come from a *stratified* bootstrap: the strata are the evaluation seeds.
One replicate resamples the training seeds of each agent with replacement (one index
list applied to all episodes: a trained agent is one draw of the training randomness)
and, within every evaluation seed, its episodes with replacement (the same indices for
every agent of a paired statistic). The samples per stratum are ``train_seeds x
episodes``; below :data:`MIN_SAMPLES_PER_STRATUM` no interval is reported (the
values are, instead).

Statistics (``x`` and ``y`` the episode errors of agents X and Y; lower is better):

- IQM: the mean of the middle 50 % of all scores.
- Probability of improvement (rliable's definition, for errors): for each task ``m``,
  ``P(X_m < Y_m) = 1/(N K) sum_i sum_j [x_mi < y_mj] + 1/2 [x_mi = y_mj]`` over the
  ``N`` training seeds of X and ``K`` of Y, averaged over the episodes of a seed and
  then over the seeds.
- Paired difference: the mean over tasks of ``mean_i x_mi - mean_j y_mj``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "MIN_SAMPLES_PER_STRATUM",
    "bootstrap_ci",
    "iqm",
    "paired_difference",
    "paired_statistics",
    "performance_profile",
    "probability_of_improvement",
    "samples_per_stratum",
    "stratified_bootstrap_ci",
]

#: Fewest samples per stratum (training seeds x episodes) a 95 % interval is reported from.
MIN_SAMPLES_PER_STRATUM = 5


def iqm(scores: np.ndarray, axis: int | None = None) -> float | np.ndarray:
    """Interquartile mean: the mean of the entries between the 25th and 75th percentile,
    with fractional weights at the two edges (scipy's ``trim_mean(x, 0.25)`` for sample
    sizes divisible by 4, exact interpolation otherwise). ``axis=None``: over all
    entries; ``axis=-1``: along the last axis (one IQM per row)."""
    x = np.asarray(scores, dtype=np.float64)
    if axis is None:
        x = x.ravel()
    else:
        x = np.moveaxis(x, axis, -1)
    n = x.shape[-1]
    if n == 0:
        return float("nan") if axis is None else np.full(x.shape[:-1], np.nan)
    x = np.sort(x, axis=-1)
    lo, hi = 0.25 * n, 0.75 * n
    # weight of sample i = overlap of [i, i+1) with [lo, hi)
    idx = np.arange(n)
    w = np.clip(np.minimum(idx + 1, hi) - np.maximum(idx, lo), 0.0, 1.0)
    out = (x @ w) / w.sum()
    return float(out) if axis is None else out


def _as_3d(scores: np.ndarray) -> np.ndarray:
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim == 1:
        s = s[None, None, :]
    elif s.ndim == 2:
        s = s[None, :, :]
    if s.ndim != 3:
        raise ValueError(f"scores must be (train_seeds, eval_seeds, episodes), got {s.shape}")
    return s


def samples_per_stratum(scores: np.ndarray) -> int:
    """Training seeds x episodes of a ``(train_seeds, eval_seeds, episodes)`` array (a
    2-d array is ``(eval_seeds, episodes)`` of one training seed)."""
    s = _as_3d(scores)
    return int(s.shape[0] * s.shape[2])


def _resample(s: np.ndarray, train_idx: np.ndarray, episode_idx: np.ndarray) -> np.ndarray:
    """Replicates ``(reps, T, S, E, ...)`` for training-seed indices ``(reps, T)`` and
    episode indices ``(reps, S, E)``."""
    seeds = np.arange(s.shape[1])[None, None, :, None]
    return s[train_idx[:, :, None, None], seeds, episode_idx[:, None, :, :]]


def _indices(rng: np.random.Generator, reps: int, n_train: int, n_seeds: int,
             n_episodes: int) -> tuple[np.ndarray, np.ndarray]:
    return (rng.integers(0, n_train, size=(reps, n_train)),
            rng.integers(0, n_episodes, size=(reps, n_seeds, n_episodes)))


def _interval(stats: np.ndarray, confidence: float) -> tuple[float, float]:
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(stats, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def stratified_bootstrap_ci(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], np.ndarray] | None = None,
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile interval of ``statistic`` over a ``(train_seeds, eval_seeds,
    episodes, ...)`` array (2-d: ``(eval_seeds, episodes)``), stratified by evaluation
    seed; trailing axes travel with their episode.

    ``statistic(replicates)`` gets the ``(reps, train_seeds, eval_seeds, episodes,
    ...)`` replicates and returns ``reps`` values; default: the IQM of each replicate."""
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim < 3:
        s = _as_3d(s)
    if s.size == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    t_idx, e_idx = _indices(rng, reps, *s.shape[:3])
    replicates = _resample(s, t_idx, e_idx)
    if statistic is None:
        stats = iqm(replicates.reshape(reps, -1), axis=-1)
    else:
        stats = statistic(replicates)
    return _interval(np.asarray(stats, dtype=np.float64), confidence)


def _poi(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Probability of improvement of ``x`` over ``y`` for replicate arrays ``(..., N, S,
    E)`` and ``(..., K, S, E)``: mean over tasks of ``P(x < y)`` (ties count half)."""
    xs, ys = x[..., :, None, :, :], y[..., None, :, :, :]
    wins = (xs < ys).mean(axis=(-4, -3)) + 0.5 * (xs == ys).mean(axis=(-4, -3))
    return wins.mean(axis=(-2, -1))


def _diff(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return (x.mean(axis=-3) - y.mean(axis=-3)).mean(axis=(-2, -1))


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X better than Y): errors ``x`` ``(N, S, E)`` and ``y`` ``(K, S, E)`` on the same
    tasks (see the module docstring)."""
    return float(_poi(_as_3d(x), _as_3d(y)))


def paired_difference(x: np.ndarray, y: np.ndarray) -> float:
    """Mean paired difference of errors ``x - y`` over the shared tasks."""
    return float(_diff(_as_3d(x), _as_3d(y)))


def paired_statistics(
    x: np.ndarray,
    y: np.ndarray,
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> dict[str, float]:
    """Probability of improvement and paired difference of X over Y with their
    stratified-bootstrap intervals (the same resampled episodes for both agents, the
    training seeds of each resampled on their own), and episode counts: ``wins`` where
    X's error (mean over its training seeds) is lower than Y's, ``ties``, ``losses``."""
    x, y = _as_3d(x), _as_3d(y)
    if x.shape[1:] != y.shape[1:]:
        raise ValueError(f"x and y must share (eval_seeds, episodes): {x.shape} vs {y.shape}")
    rng = np.random.default_rng(seed)
    _, n_seeds, n_episodes = x.shape
    e_idx = rng.integers(0, n_episodes, size=(reps, n_seeds, n_episodes))
    tx = rng.integers(0, x.shape[0], size=(reps, x.shape[0]))
    ty = rng.integers(0, y.shape[0], size=(reps, y.shape[0]))
    poi_reps = np.empty(reps)
    diff_reps = np.empty(reps)
    chunk = 250  # bounds the (chunk, N, K, S, E) comparison array
    for a in range(0, reps, chunk):
        b = min(reps, a + chunk)
        xr = _resample(x, tx[a:b], e_idx[a:b])
        yr = _resample(y, ty[a:b], e_idx[a:b])
        poi_reps[a:b] = _poi(xr, yr)
        diff_reps[a:b] = _diff(xr, yr)
    mx, my = x.mean(axis=0), y.mean(axis=0)
    poi_lo, poi_hi = _interval(poi_reps, confidence)
    d_lo, d_hi = _interval(diff_reps, confidence)
    return {
        "episodes": int(mx.size),
        "wins": int(np.count_nonzero(mx < my)),
        "ties": int(np.count_nonzero(mx == my)),
        "losses": int(np.count_nonzero(mx > my)),
        "probability_of_improvement": probability_of_improvement(x, y),
        "probability_of_improvement_ci_low": poi_lo,
        "probability_of_improvement_ci_high": poi_hi,
        "error_difference": paired_difference(x, y),
        "error_difference_ci_low": d_lo,
        "error_difference_ci_high": d_hi,
    }


def performance_profile(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """Fraction of all scores (episode errors) at or below each ``tau``:
    ``F(tau) = #{score <= tau} / n``."""
    s = np.sort(np.asarray(scores, dtype=np.float64).ravel())
    if s.size == 0:
        return np.full(np.shape(taus), np.nan)
    return np.searchsorted(s, np.asarray(taus, dtype=np.float64), side="right") / s.size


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
    return _interval(stats, confidence)
