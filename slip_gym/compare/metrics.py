"""Per-agent metrics from per-stride evaluation records.

Definitions (``e`` is the relative tracking error ``|v_next - v*| / v*`` of a stride):

Records come as ``records[train_seed][eval_seed]``, one dict of per-stride arrays each.

- ``error_median``, ``error_p95``: over all successful strides of all seeds.
- ``error_iqm`` and its 95 % CI: IQM of the (training seed x evaluation seed x episode)
  array of episode scores, an episode's score being the mean of ``e`` over its planned
  strides with a failed stride and every stride it forfeits counted as ``e = 1`` (a
  100 % error); stratified bootstrap (:mod:`slip_gym.compare.stats`). With fewer than
  :data:`~slip_gym.compare.stats.MIN_SAMPLES_PER_STRATUM` samples per stratum the CI
  columns are NaN (``samples_per_stratum`` says how many there were).
- ``failures_per_100``: failed strides per 100 strides run; CI by the same bootstrap.
- on the steering env ``e`` is the velocity-vector error ``|v'_h - v*_h| / v*`` (speed
  and turn together), and :func:`steering_metrics` adds the speed and heading errors
  apart.
- on a robot env :func:`template_gap` adds ``gap_median``: the median over the
  successful strides of ``|v_next - v_slip|`` [m/s], the robot's next apex speed against
  the template's prediction for the same apex speed and action (strides the template
  fails are left out).
- ``settle_strides_median``: per target segment (the strides from a target change, or
  an episode's start, to the next), the stride it settles at as :func:`settle` defines
  it with ``settle_tolerance``: from that stride to the segment's last every stride ends
  within the tolerance of the target (1 = at once); a segment that does not settle (its
  last stride outside the band or failed) counts as its length + 1.
  ``settled_fraction``: the share of segments that settle.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from slip_gym.compare.stats import MIN_SAMPLES_PER_STRATUM, iqm, stratified_bootstrap_ci

__all__ = ["ROBOT_METRICS", "STEERING_METRICS", "Records", "agent_metrics", "episode_failures",
           "episode_scores", "settle", "steering_metrics", "target_segments", "template_gap"]

#: ``records[train_seed][eval_seed]``: per-stride arrays of one evaluation job.
Records = list[list[dict[str, np.ndarray]]]
#: The columns :func:`steering_metrics` adds on the steering env.
STEERING_METRICS = ("speed_error_median", "speed_error_p95", "heading_error_median_deg",
                    "heading_error_p95_deg")
#: The columns :func:`template_gap` adds on a robot env.
ROBOT_METRICS = ("gap_median", "gap_strides")


def episode_scores(records: Records, episodes: int, strides: int) -> np.ndarray:
    """(train seeds, eval seeds, episodes) array of mean error per planned stride
    (failures and forfeited strides count 1)."""
    out = np.ones((len(records), len(records[0]), episodes))
    for t, per_seed in enumerate(records):
        for s, rec in enumerate(per_seed):
            for e in range(episodes):
                m = rec["episode"] == e
                ok = rec["status"][m] == "ok"
                errs = rec["tracking_error"][m][ok]
                out[t, s, e] = (errs.sum() + (strides - ok.sum())) / strides
    return out


def episode_failures(records: Records, episodes: int) -> np.ndarray:
    """(train seeds, eval seeds, episodes, 2): failed strides and strides run."""
    out = np.zeros((len(records), len(records[0]), episodes, 2))
    for t, per_seed in enumerate(records):
        for s, rec in enumerate(per_seed):
            for e in range(episodes):
                m = rec["episode"] == e
                out[t, s, e] = (np.count_nonzero(rec["status"][m] != "ok"), m.sum())
    return out


def settle(errors: Sequence[float], tolerance: float,
           length: int | None = None) -> tuple[int | None, list[float]]:
    """When the strides that held one target settle: the one definition of "settled",
    which the comparison's ``settle_strides_median`` and ``settled_fraction``, the
    humanoid figures (:mod:`slip_gym.compare.humanoid_figures`) and the benchmarks count.

    ``errors`` are the relative tracking errors ``e = |v_next - v*| / v*`` (a fraction,
    not %) of the segment's strides in order (NaN or inf for a failed stride). The
    segment settles at stride ``n`` (1-based) when that stride and every later one of
    the segment end within the band, ``e <= tolerance`` (inclusive), and stride
    ``n - 1`` does not: the settling time of a step response, counted in strides. A
    segment that reaches the band and leaves it again settles only from the stride on
    that stays. Its settled errors are the errors of strides ``n`` to the last (their
    mean is what the docs report as the error once settled).

    Returns ``(n, settled errors)``, or ``(None, [])`` when the segment does not settle:
    its last stride is outside the band or failed, it is empty, or ``length`` (the
    strides the segment was planned to last) is given and it is shorter (its episode
    ended inside it).
    """
    values = [float(e) for e in errors]
    if not values or (length is not None and len(values) < length):
        return None, []
    k = len(values)
    while k > 0 and values[k - 1] <= tolerance:
        k -= 1
    return (k + 1, values[k:]) if k < len(values) else (None, [])


def target_segments(rec: dict[str, np.ndarray]) -> list[np.ndarray]:
    """The tracking errors of every target segment of one seed's records, episode by
    episode: the strides from a target change (or the episode's start) to the next, a
    failed stride as ``inf`` (an episode that fails ends inside its last segment)."""
    segments: list[np.ndarray] = []
    for e in np.unique(rec["episode"]):
        m = rec["episode"] == e
        targets = rec["target_speed"][m]
        errs = np.where(rec["status"][m] == "ok", rec["tracking_error"][m], np.inf)
        starts = [0] + [i for i in range(1, len(targets)) if targets[i] != targets[i - 1]]
        segments += [errs[a:b] for a, b in itertools.pairwise([*starts, len(targets)])]
    return segments


def _failure_rate(replicates: np.ndarray) -> np.ndarray:
    fails = replicates[..., 0].reshape(len(replicates), -1).sum(axis=1)
    run = replicates[..., 1].reshape(len(replicates), -1).sum(axis=1)
    return 100.0 * fails / np.maximum(run, 1)


def agent_metrics(
    records: Records,
    episodes: int,
    strides: int,
    settle_tolerance: float,
    bootstrap_reps: int,
) -> dict[str, float]:
    """The deterministic metric columns of ``summary.csv`` for one agent and variant."""
    flat = [rec for per_seed in records for rec in per_seed]
    statuses = np.concatenate([r["status"] for r in flat])
    errors = np.concatenate([r["tracking_error"] for r in flat])
    ok_errors = errors[statuses == "ok"]
    scores = episode_scores(records, episodes, strides)
    n_stratum = int(scores.shape[0] * scores.shape[2])
    if n_stratum >= MIN_SAMPLES_PER_STRATUM:
        iqm_lo, iqm_hi = stratified_bootstrap_ci(scores, reps=bootstrap_reps, seed=0)
        fail_lo, fail_hi = stratified_bootstrap_ci(
            episode_failures(records, episodes), statistic=_failure_rate,
            reps=bootstrap_reps, seed=1)
    else:
        iqm_lo = iqm_hi = fail_lo = fail_hi = math.nan
    counts, settled = [], []
    for segment in (seg for r in flat for seg in target_segments(r)):
        n, _ = settle(segment, settle_tolerance)
        counts.append(len(segment) + 1 if n is None else n)
        settled.append(n is not None)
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
        "train_seeds": len(records),
        "samples_per_stratum": n_stratum,
    }


def steering_metrics(records: Records) -> dict[str, float]:
    """Speed and heading columns of a steering comparison (successful strides of every
    training and evaluation seed): the relative speed error ``|v' - v*| / v*`` and the
    heading error ``|dtheta - dtheta*|`` [deg], median and 95th percentile."""
    flat = [r for per_seed in records for r in per_seed]
    ok = np.concatenate([r["status"] == "ok" for r in flat])
    speed = np.concatenate([r["speed_error"] for r in flat])[ok]
    heading = np.degrees(np.concatenate([r["heading_error"] for r in flat])[ok])
    nan = math.nan
    return {
        "speed_error_median": float(np.median(speed)) if speed.size else nan,
        "speed_error_p95": float(np.percentile(speed, 95)) if speed.size else nan,
        "heading_error_median_deg": float(np.median(heading)) if heading.size else nan,
        "heading_error_p95_deg": float(np.percentile(heading, 95)) if heading.size else nan,
    }


def template_gap(records: Records) -> dict[str, float]:
    """The template-to-robot gap of a robot comparison: ``gap_median`` [m/s], the median
    of ``|next_apex_speed - slip_prediction|`` over the successful strides of every
    training and evaluation seed whose template prediction is finite (the template
    fails for none of them), and ``gap_strides``, how many strides that is (NaN median
    for none)."""
    flat = [r for per_seed in records for r in per_seed]
    if any("slip_prediction" not in r for r in flat):
        raise ValueError("template_gap: the records hold no slip_prediction (a template "
                         "env's records, not a robot's)")
    ok = np.concatenate([r["status"] == "ok" for r in flat])
    pred = np.concatenate([r["slip_prediction"] for r in flat])
    gap = np.abs(np.concatenate([r["next_apex_speed"] for r in flat]) - pred)
    gap = gap[ok & np.isfinite(pred)]
    return {"gap_median": float(np.median(gap)) if gap.size else math.nan,
            "gap_strides": int(gap.size)}
