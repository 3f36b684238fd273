"""Figures of humanoid running episodes, from their per-stride ``info`` rows and the
runner's per-tick log: what ``benchmarks/bench_humanoid_span.py`` and
``benchmarks/bench_humanoid_robust.py`` print and write.

An episode result (one dict, as those benchmarks build it) holds ``rows`` (per stride:
``status``, ``tracking_error``, ``target_speed``, ``next_apex_speed``,
``slip_prediction``, ``apex_height``), ``strides`` (completed), ``fell``, ``status`` (of
the last stride), ``settled_errors`` (the errors of the strides
:func:`strides_after_change` keeps), ``flights`` [s], ``cam_liftoff`` (the centroidal
angular momentum at each lift-off, [kg m^2/s]), ``qp_failures``,
``joint_limit_fallbacks``, ``peak_torque_ratio``, ``sim_time`` and ``cpu_time`` [s];
where the benchmark measures them, ``peak_speed_ratio`` (the largest ``|qd| / limit`` of a
joint over the episode's ticks, the URDF's velocity limits) and ``speed_over_ticks``
(the ticks with a joint beyond its velocity limit), :func:`joint_speed_use`.

A hold of a schedule is settled as :func:`slip_gym.compare.metrics.settle` defines it,
within :data:`SETTLE_TOL`: from the stride on whose every next apex speed to the end of
the hold is within 5 % of the target.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from slip_gym.compare.metrics import settle
from slip_gym.robots import g1

__all__ = [
    "AT_LIMIT",
    "JOINT_GROUPS",
    "RUNNING_APEX_TOL",
    "SETTLE_TOL",
    "SETTLE_WITHIN",
    "apex_heights",
    "default_summary",
    "episodes_summary",
    "gaps",
    "hold_bounds",
    "joint_groups",
    "joint_speed_use",
    "median_abs",
    "merge_torque_use",
    "ramp_strides",
    "running_top",
    "schedule_summary",
    "strict_json",
    "strides_after_change",
    "torque_use",
    "variants_summary",
]

#: the band of a settled hold: the relative tracking error every stride from the settling
#: one to the end of the hold stays within (:func:`~slip_gym.compare.metrics.settle`)
SETTLE_TOL = 0.05
#: the schedule variants count the target changes settled within this many strides
SETTLE_WITHIN = 4
#: the joint groups of the torque use: every joint of ``g1.JOINT_NAMES`` ending in
#: ``"<group>_joint"``
JOINT_GROUPS = ("knee", "hip_pitch", "ankle_pitch", "waist_pitch")
#: a tick "at the limit": ``|tau|`` at least this share of the joint's limit
AT_LIMIT = 0.99
#: the stretch counts strides whose next apex is within this of ``h*`` [m] (running apexes)
RUNNING_APEX_TOL = 0.02


def strides_after_change(targets: list[float], ok: list[bool], after: int = 2) -> list[bool]:
    """Per stride: completed and at least ``after`` strides after the last target change
    (the start counts as one): the strides whose errors a default episode's mean error
    counts (``settled_errors``)."""
    since, out = 0, []
    for i, target in enumerate(targets):
        since = 0 if i > 0 and target != targets[i - 1] else since + (i > 0)
        out.append(ok[i] and since >= after)
    return out


def joint_groups() -> dict[str, list[int]]:
    """Indices into the runner's torque vector (``g1.JOINT_NAMES`` order) per group of
    :data:`JOINT_GROUPS`."""
    return {grp: [i for i, n in enumerate(g1.JOINT_NAMES) if n.endswith(f"{grp}_joint")]
            for grp in JOINT_GROUPS}


def torque_use(tau: np.ndarray, stance: np.ndarray, limits: np.ndarray) -> dict:
    """The torque use of one episode from the per-tick torques ``tau`` (ticks, joints)
    [N m], the stance flags ``stance`` (ticks,) and the limits (joints,) [N m], with
    ``ratio = |tau| / limit``: ``stance_ticks``; per joint (``g1.JOINT_NAMES``) the peak
    ratio over all ticks and the stance ticks at >= :data:`AT_LIMIT`; per group of
    :data:`JOINT_GROUPS` the peak ratio of its joints and the stance ticks with any of
    them at >= :data:`AT_LIMIT`. The same figures of any per-joint quantity against its
    limits: the joint speeds [rad/s] against the velocity limits give their use."""
    ratio = np.abs(np.asarray(tau, dtype=float).reshape(-1, len(limits))) / limits
    stance = np.asarray(stance, dtype=bool)
    at_limit = ratio[stance] >= AT_LIMIT
    peak = ratio.max(axis=0) if len(ratio) else np.zeros(len(limits))
    return {
        "stance_ticks": int(stance.sum()),
        "joints": {n: {"peak_ratio": float(peak[j]), "at_limit_ticks": int(at_limit[:, j].sum())}
                   for j, n in enumerate(g1.JOINT_NAMES)},
        "groups": {grp: {"peak_ratio": float(peak[idx].max()),
                         "at_limit_ticks": int(at_limit[:, idx].any(axis=1).sum())}
                   for grp, idx in joint_groups().items()},
    }


def joint_speed_use(qd: np.ndarray) -> dict:
    """``peak_speed_ratio``, the largest ``|qd| / limit`` over the per-tick joint speeds
    ``qd`` (ticks, joints in ``g1.JOINT_NAMES`` order) [rad/s] against the URDF's velocity
    limits (``g1.velocity_limits()``), the joint it is at (``peak_speed_joint``) and
    ``speed_over_ticks``, the ticks with any joint beyond its limit."""
    limits = np.array([g1.velocity_limits()[n] for n in g1.JOINT_NAMES])
    ratio = np.abs(np.asarray(qd, dtype=float).reshape(-1, len(limits))) / limits
    if not len(ratio):
        return {"peak_speed_ratio": 0.0, "peak_speed_joint": None, "speed_over_ticks": 0}
    joint = int(ratio.max(axis=0).argmax())
    return {"peak_speed_ratio": float(ratio[:, joint].max()),
            "peak_speed_joint": g1.JOINT_NAMES[joint],
            "speed_over_ticks": int((ratio > 1.0).any(axis=1).sum())}


def merge_torque_use(uses: list[dict]) -> dict:
    """:func:`torque_use` over several episodes: peaks the largest, ticks summed."""
    def merged(key: str) -> dict:
        names = uses[0][key] if uses else {}
        return {n: {"peak_ratio": max(u[key][n]["peak_ratio"] for u in uses),
                    "at_limit_ticks": sum(u[key][n]["at_limit_ticks"] for u in uses)}
                for n in names}

    return {"stance_ticks": sum(u["stance_ticks"] for u in uses),
            "joints": merged("joints"), "groups": merged("groups")}


def episodes_summary(results: list[dict]) -> dict:
    """Falls, completed strides, the mean error of the ``settled_errors`` [%], the
    shortest flight [s], the median |pitch CAM| at lift-off, QP failures, joint-limit
    fallbacks, the peak torque ratio, the peak joint speed ratio and the ticks beyond a
    velocity limit (NaN and 0 where the results have none), the real-time factor
    (simulated over CPU time) and the statuses that ended the episodes that fell, over
    ``results``."""
    errors = [e for r in results for e in r["settled_errors"]]
    flights = [f for r in results for f in r["flights"]]
    cam = np.array([c for r in results for c in r["cam_liftoff"]]).reshape(-1, 3)
    return {
        "episodes": len(results),
        "falls": int(sum(r["fell"] for r in results)),
        "strides": int(sum(r["strides"] for r in results)),
        "error_mean_pct": 100 * float(np.mean(errors)) if errors else math.nan,
        "flight_min_s": float(min(flights)) if flights else math.nan,
        "cam_pitch_liftoff_median": float(np.median(np.abs(cam[:, 1]))) if len(cam) else math.nan,
        "qp_failures": int(sum(r["qp_failures"] for r in results)),
        "joint_limit_fallbacks": int(sum(r["joint_limit_fallbacks"] for r in results)),
        "peak_torque_ratio": float(max(r["peak_torque_ratio"] for r in results)),
        "peak_speed_ratio": float(max((r.get("peak_speed_ratio", math.nan) for r in results),
                                      default=math.nan)),
        "speed_over_ticks": int(sum(r.get("speed_over_ticks", 0) for r in results)),
        "rtf_cpu": float(sum(r["sim_time"] for r in results)
                         / max(sum(r["cpu_time"] for r in results), 1e-9)),
        "end_statuses": sorted({r["status"] for r in results if r["fell"]}),
    }


def gaps(rows: list[dict]) -> list[float]:
    """``next_apex_speed - slip_prediction`` [m/s] of the completed strides the template
    predicts."""
    return [r["next_apex_speed"] - r["slip_prediction"] for r in rows
            if r["status"] == "ok" and math.isfinite(r["slip_prediction"])]


def apex_heights(results: list[dict], h_star: float) -> dict[str, float]:
    """Apex height range [m] of the completed strides and its largest deviation from
    ``h_star``."""
    z = [r["apex_height"] for res in results for r in res["rows"] if r["status"] == "ok"]
    if not z:
        return {"apex_height_min": math.nan, "apex_height_max": math.nan,
                "apex_height_dev_max": math.nan}
    return {"apex_height_min": min(z), "apex_height_max": max(z),
            "apex_height_dev_max": max(abs(v - h_star) for v in z)}


def median_abs(values: list[float]) -> float:
    """The median of ``|values|`` (NaN for none)."""
    return float(np.median(np.abs(values))) if values else math.nan


def hold_bounds(n_targets: int, hold: int, lead: int | None = None) -> list[tuple[int, int]]:
    """``(first, end)`` stride indices of each target's hold: the first target ``lead``
    strides (default ``hold``), every later one ``hold``."""
    lead = hold if lead is None else lead
    return [(0, lead)] + [(lead + (b - 1) * hold, lead + b * hold) for b in range(1, n_targets)]


def schedule_summary(res: dict, schedule: list[float], hold: int, h_star: float,
                     lead: int | None = None) -> dict:
    """One schedule episode (its first hold ``lead`` strides long, default ``hold``):
    per hold the strides to settle within :data:`SETTLE_TOL` (None: not settled; a hold
    the episode did not finish is not) and the mean settled error [%]; the mean over
    every settled stride; falls, the shortest flight, the apex heights, the median
    template gap, the peak torque ratio, QP failures, fallbacks and the RTF."""
    rows = res["rows"]
    holds, settled = [], []
    for b, (target, (i, j)) in enumerate(zip(schedule, hold_bounds(len(schedule), hold,
                                                                     lead), strict=True)):
        errors = [r["tracking_error"] if r["status"] == "ok" else math.nan
                  for r in rows[i:j]]
        n, errs = settle(errors, SETTLE_TOL, length=j - i)
        holds.append({"from": schedule[b - 1] if b else None, "to": target,
                      "strides_to_settle": n,
                      "settled_error_mean_pct": 100 * float(np.mean(errs)) if errs
                      else math.nan})
        settled += errs
    base = episodes_summary([res])
    return {
        "falls": base["falls"], "strides": res["strides"], "status": res["status"],
        "flight_min_s": base["flight_min_s"], "holds": holds,
        "settled_error_mean_pct": 100 * float(np.mean(settled)) if settled else math.nan,
        **apex_heights([res], h_star), "gap_median": median_abs(gaps(rows)),
        "peak_torque_ratio": base["peak_torque_ratio"], "qp_failures": base["qp_failures"],
        "peak_speed_ratio": base["peak_speed_ratio"],
        "speed_over_ticks": base["speed_over_ticks"],
        "joint_limit_fallbacks": base["joint_limit_fallbacks"], "rtf_cpu": base["rtf_cpu"],
    }


def variants_summary(results: list[dict], schedule: list[float], hold: int,
                     h_star: float) -> dict:
    """The variants of a schedule (each result with its ``variant``: ``start_offset``
    and ``lead``, its first hold): falls, and per target change the strides to settle
    of every variant (None: not settled) and how many settle within
    :data:`SETTLE_WITHIN`."""
    per = [(r["variant"], schedule_summary(r, schedule, hold, h_star,
                                           lead=r["variant"]["lead"])) for r in results]
    changes = []
    for b in range(1, len(schedule)):
        ns = [s["holds"][b]["strides_to_settle"] for _, s in per]
        changes.append({"from": schedule[b - 1], "to": schedule[b], "strides_to_settle": ns,
                        "within": sum(n is not None and n <= SETTLE_WITHIN for n in ns),
                        "of": len(ns)})
    return {"variants": [v for v, _ in per], "falls": sum(s["falls"] for _, s in per),
            "changes": changes}


def default_summary(results: list[dict], h_star: float) -> dict:
    """Default episodes of one agent: :func:`episodes_summary` plus the flights under
    40 ms, the median template gap and the apex heights."""
    flights = [f for r in results for f in r["flights"]]
    return {**episodes_summary(results),
            "flights_under_40ms": sum(f < 0.04 for f in flights),
            "gap_median": median_abs([g for r in results for g in gaps(r["rows"])]),
            **apex_heights(results, h_star)}


def running_top(rows: list[dict], h_star: float | Sequence[float],
                tol: float = RUNNING_APEX_TOL) -> tuple[float, int | None, int]:
    """The stretch's top speed: ``(speed [m/s], stride, n)`` over the first ``n``
    strides that complete with their next apex within ``tol`` [m] of ``h_star`` (a
    running apex; one height for every stride, or one per stride: a conservative
    template's apex height at each stride's speed); a collapsing stride that lands lower
    and faster ends the count. ``(nan, None, 0)`` when the first stride is not one."""
    heights = (np.broadcast_to(float(h_star), len(rows)) if np.ndim(h_star) == 0
               else np.asarray(h_star, dtype=float))
    if len(heights) != len(rows):
        raise ValueError(f"h_star must be one height or one per stride ({len(rows)}), got "
                         f"{len(heights)}")
    n = 0
    while (n < len(rows) and rows[n]["status"] == "ok"
           and abs(rows[n]["apex_height"] - heights[n]) <= tol):
        n += 1
    if n == 0:
        return math.nan, None, 0
    speeds = [r["next_apex_speed"] for r in rows[:n]]
    top = max(speeds)
    return top, speeds.index(top) + 1, n


def ramp_strides(v0: float, v_top: float, step: float, hold: int) -> int:
    """Strides of the stretch: the energy policy's ramp from ``v0`` to ``v_top`` [m/s]
    by ``step`` [m/s] a stride, then ``hold`` more."""
    return math.ceil((v_top - v0) / step - 1e-9) + hold


def strict_json(value: Any) -> Any:
    """``value`` as strict JSON: numpy to Python, paths to strings, non-finite floats to
    None."""
    if isinstance(value, dict):
        return {str(k): strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    if hasattr(value, "__fspath__"):
        return str(value)
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
