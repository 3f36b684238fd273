"""The helpers of benchmarks/bench_humanoid_span.py: settling of a hold, the strides
after a target change, torque use per joint group, atomic outputs, the agent lines and
one stride of an episode job (the info keys it reads)."""

from __future__ import annotations

import importlib
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.fixture(scope="module")
def span():
    sys.path.insert(0, str(BENCHMARKS))  # benchmarks import each other by module name
    try:
        yield importlib.import_module("bench_humanoid_span")
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_a_hold_settles_from_the_first_stride_that_stays_within_the_tolerance(span):
    assert span.settling([0.3, 0.04, 0.08, 0.03, 0.01], 5) == (4, [0.03, 0.01])
    assert span.settling([0.01, 0.02], 2) == (1, [0.01, 0.02])
    # leaving the band at the end, a failed stride or a hold cut short: not settled
    assert span.settling([0.01, 0.2], 2) == (None, [])
    assert span.settling([0.01, math.nan], 2) == (None, [])
    assert span.settling([0.01, 0.01], 3) == (None, [])
    # the tolerance is inclusive
    assert span.settling([0.05], 1, tol=0.05) == (1, [0.05])


def test_strides_count_after_the_last_target_change(span):
    targets = [1.0, 1.0, 1.0, 1.2, 1.2, 1.2, 1.2]
    ok = [True] * 6 + [False]
    assert span.settled_after_change(targets, ok) == [False, False, True, False, False,
                                                      True, False]
    assert span.settled_after_change([0.5] * 4, [True] * 4, after=0) == [True] * 4


def test_torque_use_per_joint_group(span):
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
    use = span.torque_use(tau, stance, limits)
    assert use["stance_ticks"] == 3
    assert use["groups"]["knee"] == {"peak_ratio": 1.0, "at_limit_ticks": 2}
    assert use["groups"]["waist_pitch"] == {"peak_ratio": 1.0, "at_limit_ticks": 0}
    assert use["groups"]["hip_pitch"] == {"peak_ratio": 0.0, "at_limit_ticks": 0}
    assert use["joints"]["left_knee_joint"] == {"peak_ratio": 1.0, "at_limit_ticks": 1}
    assert sum(len(ix) for ix in span.joint_groups().values()) == 7  # 3 pairs + waist
    both = span.merge_torque_use([use, span.torque_use(tau[:1] * 0.5, stance[:1], limits)])
    assert both["stance_ticks"] == 4
    assert both["groups"]["knee"] == {"peak_ratio": 1.0, "at_limit_ticks": 2}


def test_outputs_are_strict_json_and_replace_the_file_whole(span, tmp_path):
    out = tmp_path / "sub" / "figures.json"
    data = {"a": np.float64(math.nan), "b": [np.int64(3), (1.5, math.inf)], "c": out}
    span.write_atomically(out, lambda tmp: tmp.write_text(json.dumps(span.plain(data))))
    assert json.loads(out.read_text()) == {"a": None, "b": [3, [1.5, None]], "c": str(out)}

    def broken(tmp: Path) -> None:
        tmp.write_text("half")
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        span.write_atomically(out, broken)
    assert json.loads(out.read_text())["b"] == [3, [1.5, None]]
    assert sorted(p.name for p in out.parent.iterdir()) == ["figures.json"]


def test_a_missing_agent_says_how_to_train_it(span, tmp_path):
    assert span.missing_agent_line("deadbeat_energy", None) is None
    line = span.missing_agent_line("inverse_net_energy", tmp_path)
    assert "skipped" in line and (f"slip-gym train inverse_net_energy --params g1_v2 "
                                  f"--config configs/agents/inverse_net_energy.yaml --out "
                                  f"{tmp_path / 'inverse_net_energy'}") in line
    assert "slip-gym train" not in span.missing_agent_line("my_agent", tmp_path)
    assert span.ramp_strides(1.0, 2.0, 0.1, 10) == 20
    assert span.ramp_strides(1.0, 1.25, 0.1, 3) == 6


def test_the_stretch_counts_running_apexes_only(span):
    """A collapsing stride lands lower and faster: it and what follows do not count."""
    def row(v, z, status="ok"):
        return {"next_apex_speed": v, "apex_height": z, "status": status}

    rows = [row(1.26, 0.688), row(1.78, 0.687), row(1.83, 0.548), row(2.53, 0.45),
            row(math.nan, math.nan, "fall_pelvis_height")]
    assert span.running_top(rows, 0.681) == (1.78, 2, 2)
    assert span.running_top(rows[:1], 0.681) == (1.26, 1, 1)
    top, at, n = span.running_top(rows[2:], 0.681)
    assert math.isnan(top) and at is None and n == 0


def test_an_agent_saved_for_the_energy_set_is_refused(span, tmp_path):
    """g1_energy has g1_v2's parameters but a 0.1 m/s speed step: an agent saved for it
    would ask every stride for another energy than the env, so it is refused."""
    from slip_gym import agents

    agents.make("deadbeat_energy", slip="g1_energy").save(tmp_path / "deadbeat_energy")
    with pytest.raises(ValueError, match="energy policy"):
        span.energy_agent("deadbeat_energy", tmp_path)
    agents.make("deadbeat_energy", slip="g1_v2").save(tmp_path / "v2" / "deadbeat_energy")
    assert span.energy_agent("deadbeat_energy", tmp_path / "v2").policy.speed_step == 0.3


def test_one_stride_of_an_episode_job(span):
    pytest.importorskip("mujoco")
    pytest.importorskip("placo")
    job = {"part": "steady", "agent": "deadbeat_energy", "seed": 0, "strides": 1,
           "agents_dir": None, "options": {"apex_speed": 1.0, "target_schedule": [1.0]}}
    res = span.episode(job)
    assert [r["status"] for r in res["rows"]] == ["ok"] and res["strides"] == 1
    assert res["rows"][0]["target_speed"] == 1.0
    assert res["sim_time"] > 0.1 and res["cpu_time"] > 0
    assert res["torques"]["stance_ticks"] > 0
    assert len(res["cam_liftoff"]) == 1 and len(res["flights"]) == 1
    summary = span.default_summary([res], 0.681)
    assert summary["falls"] == 0 and summary["strides"] == 1


def test_holds_of_a_schedule_variant(span):
    assert span.hold_bounds(4, 10) == [(0, 10), (10, 20), (20, 30), (30, 40)]
    assert span.hold_bounds(3, 10, lead=8) == [(0, 8), (8, 18), (18, 28)]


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


def test_schedule_variants_count_the_changes_settled_within_four_strides(span):
    """Each variant's holds start after its own first hold; a change counts when its hold
    is within 5 % from its 4th stride on."""
    ok, late = 0.01, 0.2
    a = _variant([[ok] * 8, [late] * 3 + [ok] * 3, [late] * 4 + [ok] * 2], lead=8)
    b = _variant([[ok] * 12, [late] * 1 + [ok] * 5, [late, ok, ok, ok, ok, late]], lead=12)
    c = _variant([[ok] * 10, [late] * 2 + [ok, math.nan]], lead=10, fell=True)
    s = span.variants_summary([a, b, c], [0.5, 1.5, 0.8], 6, 0.681)
    assert s["falls"] == 1 and [v["lead"] for v in s["variants"]] == [8, 12, 10]
    first, second = s["changes"]
    assert (first["from"], first["to"]) == (0.5, 1.5)
    assert first["strides_to_settle"] == [4, 2, None] and first["within"] == 2
    assert second["strides_to_settle"] == [5, None, None] and second["within"] == 0
    assert second["of"] == 3


def test_variant_jobs_cover_every_start_and_first_hold(span):
    import argparse

    args = argparse.Namespace(
        agents_dir=None, schedule=[0.5, 1.5, 0.8], hold=10, schedule_agents=["deadbeat_energy"],
        variant_starts=[-0.03, 0.03], variant_leads=[8, 12], steady_speeds=[],
        steady_strides=30, agents=[], seed0=0, seeds=1, strides=60, stretch=None)
    jobs = [j for j in span.v2_jobs(args, ["deadbeat_energy"]) if j["part"] == "variant"]
    assert len(jobs) == 4
    for j in jobs:
        lead = j["variant"]["lead"]
        targets = j["options"]["target_schedule"]
        assert targets == [0.5] * lead + [1.5] * 10 + [0.8] * 10 and j["strides"] == len(targets)
        assert j["options"]["apex_speed"] == pytest.approx(0.5 + j["variant"]["start_offset"])
    args.variant_leads = []
    assert not [j for j in span.v2_jobs(args, ["deadbeat_energy"]) if j["part"] == "variant"]
