"""benchmarks/bench_humanoid_ramp.py: the ramp's schedule, starts, ceiling and stride
timing, and a 3-stride ramp of one episode through the script's main function (the JSON
fields, the Froude number ``v^2 / (g l0)``, the limit shares)."""

from __future__ import annotations

import importlib
import json
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.fixture(scope="module")
def ramp():
    sys.path.insert(0, str(BENCHMARKS))  # benchmarks import each other by module name
    try:
        yield importlib.import_module("bench_humanoid_ramp")
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_schedule_offsets_and_froude(ramp):
    assert ramp.ramp_schedule(1.0, 0.3, 2.0, 6) == pytest.approx([1.3, 1.6, 1.9, 2.0, 2.0, 2.0])
    assert ramp.start_offsets(5, 0.02) == pytest.approx([0.0, 0.02, -0.02, 0.04, -0.04])
    params = SimpleNamespace(gravity=9.81, rest_length=0.671)
    assert ramp.froude(2.0, params) == pytest.approx(4.0 / (9.81 * 0.671))


def test_swing_and_placing_times_follow_the_sides(ramp):
    def stride(side, td, lo):
        return SimpleNamespace(side=side, t_touchdown=td, t_liftoff=lo)

    strides = [stride("right", 0.1, 0.3), stride("left", 0.4, 0.55), stride("right", 0.7, 0.85),
               stride("left", 1.0, math.nan)]
    timing = ramp.stride_timing(strides)
    assert math.isnan(timing[0]["swing_time"]) and math.isnan(timing[0]["placing_time"])
    assert math.isnan(timing[1]["swing_time"])  # the left leg never stood before
    assert timing[1]["placing_time"] == pytest.approx(0.1)
    assert timing[2]["swing_time"] == pytest.approx(0.4)  # right: lift-off 0.3, touchdown 0.7
    assert timing[2]["placing_time"] == pytest.approx(0.15)
    assert timing[3]["swing_time"] == pytest.approx(0.45)


def test_the_ceiling_of_v2_is_the_energy_ceiling_at_h_star(ramp):
    env = ramp.make_env("slip_gym/HumanoidRun-v2", None, None)
    try:
        ceiling, why = ramp.ramp_ceiling(env)
    finally:
        env.close()
    # g1_v2: E_max 289.4 J, m 33.34 kg, h* 0.681 m
    assert ceiling == pytest.approx(math.sqrt(2 * (289.4 / 33.34 - 9.81 * 0.681)))
    assert 1.99 < ceiling < 2.0 and "h* = 0.681" in why


def test_bad_options_are_refused(ramp):
    with pytest.raises(SystemExit):
        ramp.parse_args(["--step", "0"])
    with pytest.raises(SystemExit):
        ramp.parse_args(["--plot", "x.svg"])


def test_a_three_stride_ramp(ramp, tmp_path, capsys):
    pytest.importorskip("mujoco")
    pytest.importorskip("placo")
    out = tmp_path / "ramp.json"
    ramp.main(["--seeds", "1", "--strides", "3", "--top", "2.5", "--json", str(out),
               "--plot", str(tmp_path / "ramp.png")])
    printed = capsys.readouterr().out
    assert "clipped" in printed and (tmp_path / "ramp.png").stat().st_size > 0
    fig = json.loads(out.read_text())
    ramp_info = fig["ramp"]
    assert ramp_info["clipped"] and ramp_info["top"] == ramp_info["ceiling"]
    assert ramp_info["step"] == 0.3  # g1_v2's speed_step
    assert fig["agent"] == "deadbeat_energy"
    (ep,) = fig["episodes"]
    targets = [1.3, 1.6, 1.9][:len(ep["rows"])]
    assert [r["target_speed"] for r in ep["rows"]] == pytest.approx(targets)
    for key in ("top_apex_speed", "top_froude", "top_at_stride", "running_strides", "end",
                "near_top", "limits", "fell"):
        assert key in ep
    l0, g = fig["rest_length"], fig["gravity"]
    assert l0 == 0.671 and g == 9.81
    if ep["top_apex_speed"] is not None:
        running = [r for r in ep["rows"] if r["running"]]
        assert ep["top_apex_speed"] == max(r["next_apex_speed"] for r in running)
        assert ep["top_froude"] == pytest.approx(ep["top_apex_speed"] ** 2 / (g * l0))
        s = fig["summary"]
        assert s["top_froude"] == pytest.approx(s["top_apex_speed"] ** 2 / (g * l0))
    row = ep["rows"][0]
    for key in ("flight_time", "stance_time", "swing_time", "placing_time", "status"):
        assert key in row
    use = ep["limits"]["episode"]
    assert set(use) == {"torque", "speed", "speed_all"}
    assert use["torque"]["stance_ticks"] > 0
    assert use["speed_all"]["stance_ticks"] > use["speed"]["stance_ticks"]
    joints = fig["summary"]["joints_episode"]
    assert len(joints) == 29 and all(0 <= j["torque_share"] <= 1 for j in joints)
    assert all(j["speed_peak"] > 0 for j in joints)


def test_the_log_holds_the_joint_speeds_of_each_tick(ramp):
    pytest.importorskip("mujoco")
    pytest.importorskip("placo")
    import numpy as np

    from slip_gym.robots import g1

    env = ramp.make_env("slip_gym/HumanoidRun-v2", None, None)
    try:
        env.reset(seed=0, options={"apex_speed": 1.0, "target_schedule": [1.0]})
        env.step(np.array([1.43], dtype=np.float32))
        runner = env.unwrapped.runner
        qd = np.asarray(runner.log.qd)
        assert qd.shape == (len(runner.log.t), len(g1.JOINT_NAMES))
        knee = runner.model.joint("left_knee_joint").dofadr[0]
        assert qd[-1, g1.JOINT_NAMES.index("left_knee_joint")] == runner.data.qvel[knee]
    finally:
        env.close()
