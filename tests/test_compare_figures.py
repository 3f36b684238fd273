"""The one definition of settled (slip_gym.compare.metrics.settle) as the comparison
and the humanoid benchmarks count it, and the figures of humanoid episodes
(slip_gym.compare.humanoid_figures): strides after a target change, torque use per joint
group, holds of a schedule and its variants, the stretch's top speed, strict JSON."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from slip_gym.compare import humanoid_figures as figures
from slip_gym.compare.metrics import settle


def test_a_segment_settles_from_the_first_stride_that_stays_within_the_tolerance():
    assert settle([0.3, 0.04, 0.08, 0.03, 0.01], 0.05) == (4, [0.03, 0.01])
    assert settle([0.01, 0.02], 0.05) == (1, [0.01, 0.02])
    # in the band early but not at the end, or a failed stride: not settled
    assert settle([0.01, 0.2], 0.05) == (None, [])
    assert settle([0.01, math.nan], 0.05) == (None, [])
    assert settle([0.01, math.inf], 0.05) == (None, [])
    assert settle([], 0.05) == (None, [])
    # a segment its episode cut short, against the length it was planned for
    assert settle([0.01, 0.01], 0.05, length=3) == (None, [])
    assert settle([0.01, 0.01], 0.05, length=2) == (1, [0.01, 0.01])
    # the tolerance is inclusive; a failed stride before the settling one is allowed
    assert settle([0.05], 0.05) == (1, [0.05])
    assert settle([math.nan, 0.01], 0.05) == (2, [0.01])


def test_a_segment_that_enters_the_band_and_leaves_it_settles_later():
    """Errors of 10, 3, 8, 2, 1 % in a 5 % band: stride 2 is within it, stride 3 leaves
    it again, so the segment settles at stride 4 (not 2), with the errors of strides 4-5.
    A schedule's hold counts it the same, its settled error the mean of those [%]."""
    errors = [0.10, 0.03, 0.08, 0.02, 0.01]
    assert settle(errors, 0.05) == (4, [0.02, 0.01])
    s = figures.schedule_summary(_variant([errors], lead=5), [1.0], 5, 0.681)
    assert s["holds"][0]["strides_to_settle"] == 4
    assert s["holds"][0]["settled_error_mean_pct"] == pytest.approx(1.5)


def test_strides_count_after_the_last_target_change():
    targets = [1.0, 1.0, 1.0, 1.2, 1.2, 1.2, 1.2]
    ok = [True] * 6 + [False]
    assert figures.strides_after_change(targets, ok) == [False, False, True, False, False,
                                                         True, False]
    assert figures.strides_after_change([0.5] * 4, [True] * 4, after=0) == [True] * 4


def test_torque_use_per_joint_group():
    from slip_gym.robots import g1

    names = list(g1.JOINT_NAMES)
    limits = np.full(len(names), 10.0)
    tau = np.zeros((4, len(names)))
    knee_l, knee_r = names.index("left_knee_joint"), names.index("right_knee_joint")
    waist = names.index("waist_pitch_joint")
    tau[0, knee_l] = -10.0  # at the limit, in stance
    tau[1, knee_r] = 9.95  # at >= 99 %, in stance
    tau[2, waist] = 10.0  # at the limit, in flight: counts for the peak only
    tau[3, knee_l] = 5.0
    stance = np.array([True, True, False, True])
    use = figures.torque_use(tau, stance, limits)
    assert use["stance_ticks"] == 3
    assert use["groups"]["knee"] == {"peak_ratio": 1.0, "at_limit_ticks": 2}
    assert use["groups"]["waist_pitch"] == {"peak_ratio": 1.0, "at_limit_ticks": 0}
    assert use["groups"]["hip_pitch"] == {"peak_ratio": 0.0, "at_limit_ticks": 0}
    assert use["joints"]["left_knee_joint"] == {"peak_ratio": 1.0, "at_limit_ticks": 1}
    assert sum(len(ix) for ix in figures.joint_groups().values()) == 7  # 3 pairs + waist
    both = figures.merge_torque_use([use, figures.torque_use(tau[:1] * 0.5, stance[:1],
                                                             limits)])
    assert both["stance_ticks"] == 4
    assert both["groups"]["knee"] == {"peak_ratio": 1.0, "at_limit_ticks": 2}


def test_joint_speed_use_against_the_urdf_velocity_limits():
    from slip_gym.robots import g1

    names = list(g1.JOINT_NAMES)
    limits = g1.velocity_limits()
    qd = np.zeros((3, len(names)))
    knee, ankle = names.index("left_knee_joint"), names.index("right_ankle_roll_joint")
    qd[0, knee] = -0.5 * limits["left_knee_joint"]
    qd[1, ankle] = 1.25 * limits["right_ankle_roll_joint"]  # beyond: one tick
    qd[2, knee] = 1.0 * limits["left_knee_joint"]  # at the limit: not beyond
    use = figures.joint_speed_use(qd)
    assert use == {"peak_speed_ratio": 1.25, "peak_speed_joint": "right_ankle_roll_joint",
                   "speed_over_ticks": 1}
    assert figures.joint_speed_use(np.zeros((0, len(names))))["speed_over_ticks"] == 0
    base = {"settled_errors": [], "flights": [0.1], "cam_liftoff": [[0.0, 0.0, 0.0]],
            "fell": False, "strides": 1, "qp_failures": 0, "joint_limit_fallbacks": 0,
            "peak_torque_ratio": 0.5, "sim_time": 1.0, "cpu_time": 1.0, "status": "ok"}
    summary = figures.episodes_summary([{**base, **use}, {**base, "peak_speed_ratio": 0.4,
                                                          "speed_over_ticks": 0}])
    assert summary["peak_speed_ratio"] == 1.25 and summary["speed_over_ticks"] == 1
    # results measured without joint speeds (the robustness benchmark's) give NaN and 0
    assert math.isnan(figures.episodes_summary([base])["peak_speed_ratio"])


def test_figures_are_strict_json(tmp_path):
    data = {"a": np.float64(math.nan), "b": [np.int64(3), (1.5, math.inf)], "c": tmp_path}
    assert json.loads(json.dumps(figures.strict_json(data))) == {
        "a": None, "b": [3, [1.5, None]], "c": str(tmp_path)}


def test_the_stretch_counts_running_apexes_only():
    """A collapsing stride lands lower and faster: it and what follows do not count."""
    def row(v, z, status="ok"):
        return {"next_apex_speed": v, "apex_height": z, "status": status}

    rows = [row(1.26, 0.688), row(1.78, 0.687), row(1.83, 0.548), row(2.53, 0.45),
            row(math.nan, math.nan, "fall_pelvis_height")]
    assert figures.running_top(rows, 0.681) == (1.78, 2, 2)
    assert figures.running_top(rows[:1], 0.681) == (1.26, 1, 1)
    top, at, n = figures.running_top(rows[2:], 0.681)
    assert math.isnan(top) and at is None and n == 0
    # one height per stride (a conservative template's apex height at each speed)
    assert figures.running_top(rows[:2], [0.688, 0.72]) == (1.26, 1, 1)
    with pytest.raises(ValueError, match="one per stride"):
        figures.running_top(rows, [0.681, 0.681])
    assert figures.ramp_strides(1.0, 2.0, 0.1, 10) == 20
    assert figures.ramp_strides(1.0, 1.25, 0.1, 3) == 6


def test_holds_of_a_schedule_variant():
    assert figures.hold_bounds(4, 10) == [(0, 10), (10, 20), (20, 30), (30, 40)]
    assert figures.hold_bounds(3, 10, lead=8) == [(0, 8), (8, 18), (18, 28)]


def _variant(errors_per_hold: list[list[float]], lead: int, fell: bool = False) -> dict:
    rows = [{"tracking_error": e, "next_apex_speed": 1.0, "slip_prediction": 1.0,
             "apex_height": 0.681, "status": "ok" if math.isfinite(e) else "fall_trunk_tilt"}
            for hold in errors_per_hold for e in hold]
    ok = [r["status"] == "ok" for r in rows]
    return {"rows": rows, "strides": sum(ok), "fell": fell, "status": rows[-1]["status"],
            "flights": [0.1] * sum(ok), "cam_liftoff": [[0.0, 0.0, 0.0]] * sum(ok),
            "settled_errors": [], "sim_time": 1.0, "cpu_time": 1.0, "peak_torque_ratio": 1.0,
            "qp_failures": 0, "joint_limit_fallbacks": 0,
            "variant": {"start_offset": 0.0, "lead": lead}}


def test_schedule_variants_count_the_changes_settled_within_four_strides():
    """Each variant's holds start after its own first hold; a change counts when its hold
    is within 5 % from its 4th stride on."""
    ok, late = 0.01, 0.2
    a = _variant([[ok] * 8, [late] * 3 + [ok] * 3, [late] * 4 + [ok] * 2], lead=8)
    b = _variant([[ok] * 12, [late] * 1 + [ok] * 5, [late, ok, ok, ok, ok, late]], lead=12)
    c = _variant([[ok] * 10, [late] * 2 + [ok, math.nan]], lead=10, fell=True)
    s = figures.variants_summary([a, b, c], [0.5, 1.5, 0.8], 6, 0.681)
    assert s["falls"] == 1 and [v["lead"] for v in s["variants"]] == [8, 12, 10]
    first, second = s["changes"]
    assert (first["from"], first["to"]) == (0.5, 1.5)
    assert first["strides_to_settle"] == [4, 2, None] and first["within"] == 2
    assert second["strides_to_settle"] == [5, None, None] and second["within"] == 0
    assert second["of"] == 3


def test_a_schedule_hold_reports_its_settled_error():
    """The mean error of a hold from its settling stride on, and over every settled
    stride of the schedule [%]; a hold cut short by a fall is not settled."""
    res = _variant([[0.2, 0.04, 0.02], [0.3, 0.01, math.nan]], lead=3, fell=True)
    s = figures.schedule_summary(res, [1.0, 1.2], 3, 0.681)
    first, second = s["holds"]
    assert first["strides_to_settle"] == 2
    assert first["settled_error_mean_pct"] == pytest.approx(3.0)
    assert second["strides_to_settle"] is None and math.isnan(second["settled_error_mean_pct"])
    assert s["settled_error_mean_pct"] == pytest.approx(3.0) and s["falls"] == 1


def test_the_comparison_and_a_schedule_count_the_same_settling():
    """The comparison's settle columns and a schedule's holds count by the one settle:
    the same strides give the same strides to settle (a segment that does not settle
    counts as its length + 1 in the comparison's median)."""
    from slip_gym.compare.metrics import agent_metrics

    holds = [[0.10, 0.03, 0.08, 0.02, 0.01],  # enters the band, leaves it, settles at 4
             [0.01, 0.09, 0.09, 0.09, 0.09],  # within it at once, then out: not settled
             [0.01, 0.01, 0.02, 0.01, 0.03]]  # settled at once
    targets = [1.0, 1.2, 0.9]
    rec = {"episode": np.zeros(15, dtype=int), "target_speed": np.repeat(targets, 5),
           "status": np.array(["ok"] * 15),
           "tracking_error": np.array([e for hold in holds for e in hold])}
    m = agent_metrics([[rec]], episodes=1, strides=15, settle_tolerance=0.05,
                      bootstrap_reps=10)
    s = figures.schedule_summary(_variant(holds, lead=5), targets, 5, 0.681)
    ns = [h["strides_to_settle"] for h in s["holds"]]
    assert ns == [4, None, 1]
    assert m["settle_strides_median"] == np.median([6 if n is None else n for n in ns]) == 4
    assert m["settled_fraction"] == pytest.approx(2 / 3)
