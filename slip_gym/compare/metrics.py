"""Per-agent metrics from per-stride evaluation records.

Definitions (``e`` is the relative tracking error ``|v_next - v*| / v*`` of a stride):

- ``error_median``, ``error_p95``: over all successful strides of all seeds.
- ``error_iqm`` and its 95 % CI: IQM of the (seed x episode) matrix of episode scores,
  an episode's score being the mean of ``e`` over its planned strides with a failed
  stride and every stride it forfeits counted as ``e = 1`` (a 100 % error); stratified
  bootstrap over seeds (:mod:`slip_gym.compare.stats`).
- ``failures_per_100``: failed strides per 100 strides run; CI by bootstrap over seeds.
- on the steering env ``e`` is the velocity-vector error ``|v'_h - v*_h| / v*`` (speed
  and turn together), and :func:`steering_metrics` adds the speed and heading errors
  apart.
- ``settle_strides_median``: strides from a target change (or an episode's start) until
  the first stride that ends within ``settle_tolerance`` of the target (1 = at once);
  a segment that never gets there counts as its length + 1. ``settled_fraction``: the
  share of segments that got there.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from slip_gym.compare.stats import bootstrap_ci, iqm, stratified_bootstrap_ci

__all__ = ["agent_metrics", "episode_scores", "settle_strides", "steering_metrics"]


def episode_scores(records: list[dict[str, np.ndarray]], episodes: int, strides: int) -> np.ndarray:
    """(seeds, episodes) matrix of mean error per planned stride (failures count 1)."""
    out = np.ones((len(records), episodes))
    for s, rec in enumerate(records):
        for e in range(episodes):
            m = rec["episode"] == e
            ok = rec["status"][m] == "ok"
            errs = rec["tracking_error"][m][ok]
            out[s, e] = (errs.sum() + (strides - ok.sum())) / strides
    return out


def settle_strides(rec: dict[str, np.ndarray], tolerance: float) -> tuple[list[int], list[bool]]:
    """Strides to settle for every target segment of one seed's records."""
    counts: list[int] = []
    settled: list[bool] = []
    for e in np.unique(rec["episode"]):
        m = rec["episode"] == e
        targets = rec["target_speed"][m]
        errs = np.where(rec["status"][m] == "ok", rec["tracking_error"][m], np.inf)
        starts = [0] + [i for i in range(1, len(targets)) if targets[i] != targets[i - 1]]
        bounds = [*starts, len(targets)]
        for a, b in itertools.pairwise(bounds):
            within = np.nonzero(errs[a:b] <= tolerance)[0]
            if within.size:
                counts.append(int(within[0]) + 1)
                settled.append(True)
            else:
                counts.append(b - a + 1)
                settled.append(False)
    return counts, settled


def agent_metrics(
    records: list[dict[str, np.ndarray]],
    episodes: int,
    strides: int,
    settle_tolerance: float,
    bootstrap_reps: int,
) -> dict[str, float]:
    """The deterministic metric columns of ``summary.csv`` for one agent and variant."""
    statuses = np.concatenate([r["status"] for r in records])
    errors = np.concatenate([r["tracking_error"] for r in records])
    ok_errors = errors[statuses == "ok"]
    per_seed_fail = np.array([
        100.0 * np.count_nonzero(r["status"] != "ok") / max(len(r["status"]), 1)
        for r in records
    ])
    scores = episode_scores(records, episodes, strides)
    iqm_lo, iqm_hi = stratified_bootstrap_ci(scores, reps=bootstrap_reps, seed=0)
    fail_lo, fail_hi = bootstrap_ci(per_seed_fail, reps=bootstrap_reps, seed=1)
    counts, settled = [], []
    for r in records:
        c, s = settle_strides(r, settle_tolerance)
        counts += c
        settled += s
    nan = math.nan
    return {
        "strides": int(statuses.size),
        "failures": int(np.count_nonzero(statuses != "ok")),
        "failures_per_100": float(100.0 * np.count_nonzero(statuses != "ok") / statuses.size),
        "failures_per_100_ci_low": fail_lo,
        "failures_per_100_ci_high": fail_hi,
        "error_median": float(np.median(ok_errors)) if ok_errors.size else nan,
        "error_p95": float(np.percentile(ok_errors, 95)) if ok_errors.size else nan,
        "error_iqm": iqm(scores),
        "error_iqm_ci_low": iqm_lo,
        "error_iqm_ci_high": iqm_hi,
        "settle_strides_median": float(np.median(counts)) if counts else nan,
        "settled_fraction": float(np.mean(settled)) if settled else nan,
    }


def steering_metrics(records: list[dict[str, np.ndarray]]) -> dict[str, float]:
    """Speed and heading columns of a steering comparison (successful strides): the
    relative speed error ``|v' - v*| / v*`` and the heading error ``|dtheta - dtheta*|``
    [deg], median and 95th percentile."""
    ok = np.concatenate([r["status"] == "ok" for r in records])
    speed = np.concatenate([r["speed_error"] for r in records])[ok]
    heading = np.degrees(np.concatenate([r["heading_error"] for r in records])[ok])
    nan = math.nan
    return {
        "speed_error_median": float(np.median(speed)) if speed.size else nan,
        "speed_error_p95": float(np.percentile(speed, 95)) if speed.size else nan,
        "heading_error_median_deg": float(np.median(heading)) if heading.size else nan,
        "heading_error_p95_deg": float(np.percentile(heading, 95)) if heading.size else nan,
    }
