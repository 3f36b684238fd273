"""Tracking-error figures of an agent, measured on the exact return map.

The held-out set is ``n`` pairs ``(v0, v*)`` drawn uniformly over ``[speed_min,
speed_max]^2`` with their own seed, kept when the target is *feasible*: some angle in
the bounds reaches it (the deadbeat optimiser finds it with a residual of at most
``1e-9`` m/s). The agent's angle for each pair is simulated with
:func:`slip_gym.slip.return_map_codes`; the relative tracking error is
``|f(v0, alpha) - v*| / v*``. A failed stride counts as an infinite error (it is in the
percentiles and counted in ``failure_rate``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from slip_gym.agents.deadbeat import solve_batch
from slip_gym.slip import return_map_codes
from slip_gym.slip.params import SlipParams

__all__ = [
    "ErrorFigures",
    "TrackingStats",
    "agent_stats",
    "draw_kept",
    "feasible_pairs",
    "mean_query_seconds",
    "tracking_errors",
    "tracking_stats",
]


class ErrorFigures:
    """What the error-figure dataclasses share: their fields as a dict of floats."""

    def as_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class TrackingStats(ErrorFigures):
    """Relative tracking-error figures (fractions, not percent)."""

    n: int
    median: float
    p95: float
    mean: float
    max: float
    failure_rate: float

    def line(self) -> str:
        return (f"median {100 * self.median:.3f} %  p95 {100 * self.p95:.3f} %  "
                f"mean {100 * self.mean:.3f} %  max {100 * self.max:.3g} %  "
                f"failures {100 * self.failure_rate:.2f} %  (n={self.n})")


def draw_kept(n: int, seed: int, min_batch: int,
              draw: Callable[[np.random.Generator, int], np.ndarray]) -> np.ndarray:
    """The first ``n`` rows that ``draw(rng, m)`` keeps of batches of ``m`` draws, ``m =
    max(min_batch, int(1.6 * (n - kept so far)))``, from ``np.random.default_rng(seed)``
    (``draw`` returns the kept rows, shape ``(k, columns)``)."""
    rng = np.random.default_rng(seed)
    parts: list[np.ndarray] = []
    have = 0
    while have < n:
        rows = draw(rng, max(min_batch, int(1.6 * (n - have))))
        parts.append(rows)
        have += len(rows)
    return np.concatenate(parts)[:n]


def feasible_pairs(params: SlipParams, n: int, speed_min: float, speed_max: float,
                   angle_min: float, angle_max: float,
                   seed: int = 12345) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` feasible held-out pairs: (v0, v*, deadbeat angle) [m/s, m/s, rad]."""

    def draw(rng: np.random.Generator, m: int) -> np.ndarray:
        v = rng.uniform(speed_min, speed_max, m)
        t = rng.uniform(speed_min, speed_max, m)
        res = solve_batch(v, t, params, angle_min, angle_max)
        ok = res.reachable & (np.abs(res.residual) <= 1e-9)
        return np.column_stack([v[ok], t[ok], res.angle[ok]])

    out = draw_kept(n, seed, 64, draw)
    return out[:, 0].copy(), out[:, 1].copy(), out[:, 2].copy()


def tracking_errors(
    params: SlipParams, apex_speed: np.ndarray, target: np.ndarray, angle: np.ndarray
) -> np.ndarray:
    """Relative tracking errors (inf where the stride fails)."""
    v1, code = return_map_codes(apex_speed, angle, params)
    err = np.abs(v1 - target) / target
    return np.where(code == 0, err, np.inf)


def tracking_stats(errors: np.ndarray) -> TrackingStats:
    """Summary of relative tracking errors."""
    errors = np.asarray(errors, np.float64)
    finite = np.isfinite(errors)
    return TrackingStats(
        n=int(errors.size),
        median=float(np.quantile(errors, 0.5)),
        p95=float(np.quantile(errors, 0.95)),
        mean=float(errors[finite].mean()) if finite.any() else math.inf,
        max=float(errors.max()),
        failure_rate=float(1.0 - finite.mean()),
    )


def agent_stats(agent: Any, v0: np.ndarray, target: np.ndarray) -> TrackingStats:
    """Tracking figures of ``agent`` on the pairs (its vectorised ``touchdown_angle``)."""
    angle = np.asarray(agent.touchdown_angle(v0, target), np.float64)
    return tracking_stats(tracking_errors(agent.params, v0, target, angle))


def mean_query_seconds(fn: Callable[..., Any], *inputs: np.ndarray, repeats: int = 5,
                       max_queries: int = 2000) -> float:
    """Median over ``repeats`` of the mean time [s] of one scalar call ``fn(*query)``,
    the queries being the rows of the ``inputs`` columns (at most ``max_queries``):
    ``(v0, target)`` for a planar agent's ``touchdown_angle``, ``(v0, target,
    heading_change)`` for a steering agent's ``touchdown_action``. (The comparison
    suite's latency, :func:`slip_gym.compare.evaluate.measure_latency`, keeps every
    query's own time instead.)"""
    queries = [tuple(map(float, row)) for row in
               zip(*(np.asarray(x)[:max_queries] for x in inputs), strict=True)]
    fn(*queries[0])  # compile / warm up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for q in queries:
            fn(*q)
        times.append((time.perf_counter() - t0) / len(queries))
    return float(np.median(times))


