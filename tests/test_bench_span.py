"""benchmarks/bench_humanoid_span.py's own parts: its --env (the SLIP set and the default
speeds), the agent lines, the agents it loads, its jobs and one stride of an episode job
(the info keys it reads); and bench_humanoid_robust.py's --env and one push stride on the
energy template. Their figures are slip_gym.compare.humanoid_figures'
(tests/test_compare_figures.py)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.fixture(scope="module")
def span():
    sys.path.insert(0, str(BENCHMARKS))  # benchmarks import each other by module name
    try:
        yield importlib.import_module("bench_humanoid_span")
    finally:
        sys.path.remove(str(BENCHMARKS))


@pytest.fixture(scope="module")
def robust():
    sys.path.insert(0, str(BENCHMARKS))
    try:
        yield importlib.import_module("bench_humanoid_robust")
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_env_gives_the_slip_set_and_the_default_speeds(span):
    assert span.resolve_env("slip_gym/HumanoidRun-v2") == "g1_v2"
    # v2's band 0.5-1.5 m/s gives the speeds the benchmark always had
    assert span.band_defaults("g1_v2") == ([0.5, 1.5, 0.8, 1.2], [0.5, 1.0, 1.5])
    # another band, 0.55-1.15 m/s: lo hi lo+0.3(hi-lo) lo+0.7(hi-lo), rounded to 0.05
    assert span.band_defaults("g1_v1") == ([0.55, 1.15, 0.75, 0.95], [0.55, 0.85, 1.15])
    for env_id, why in (("slip_gym/HumanoidRun-v1", "'planar' template"),
                        ("slip_gym/HumanoidSteer-v0", "'spatial' template"),
                        ("slip_gym/SlipReturnMap-v0", "not a HumanoidRun version"),
                        ("slip_gym/HumanoidRun-v99", "not a registered")):
        with pytest.raises(ValueError, match=why):
            span.resolve_env(env_id)


def test_a_planar_env_is_refused_with_one_line(span, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["bench_humanoid_span.py", "--env",
                                      "slip_gym/HumanoidRun-v1"])
    with pytest.raises(SystemExit) as exit_:
        span.main()
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "slip_gym/HumanoidRun-v1" in err and "'planar'" in err


def test_robust_env_takes_planar_and_energy_versions(robust):
    assert robust.resolve_env("slip_gym/HumanoidRun-v1") == ("planar", True)
    assert robust.resolve_env("slip_gym/HumanoidRun-v2") == ("energy", True)
    assert robust.resolve_env("slip_gym/HumanoidRun-v0") == ("planar", False)
    with pytest.raises(ValueError, match="'spatial' template"):
        robust.resolve_env("slip_gym/HumanoidSteer-v0")


def test_a_robust_push_job_on_the_energy_template(robust):
    """Deadbeat on HumanoidRun-v2 is the energy template's (deadbeat_energy), pushed in
    its first stride."""
    pytest.importorskip("mujoco")
    pytest.importorskip("placo")
    job = {"env": "slip_gym/HumanoidRun-v2", "agent": "deadbeat", "seed": 0, "strides": 1,
           "agents_dir": None,
           "options": {"apex_speed": 1.0, "target_schedule": [1.0],
                       "pushes": [{"stride": 0, "time": 0.0, "impulse": [2.0, 0, 0]}]}}
    res = robust.episode(job)
    assert res["strides"] == 1 and not res["fell"] and res["sim_time"] > 0.1


def test_a_missing_agent_says_how_to_train_it(span, tmp_path):
    assert span.missing_agent_line("deadbeat_energy", None) is None
    line = span.missing_agent_line("inverse_net_energy", tmp_path)
    assert "skipped" in line and (f"slip-gym train inverse_net_energy --params g1_v2 "
                                  f"--config configs/agents/inverse_net_energy.yaml --out "
                                  f"{tmp_path / 'inverse_net_energy'}") in line
    assert "slip-gym train" not in span.missing_agent_line("my_agent", tmp_path)


def test_an_agent_saved_for_the_energy_set_is_refused(span, tmp_path):
    """g1_energy has g1_v2's parameters but a 0.1 m/s speed step: an agent saved for it
    would ask every stride for another energy than the env, so it is refused."""
    from slip_gym import agents

    assert "--params g1_v3 " in span.missing_agent_line("ppo_energy", tmp_path, "g1_v3")
    agents.make("deadbeat_energy", slip="g1_energy").save(tmp_path / "deadbeat_energy")
    with pytest.raises(ValueError, match="energy policy"):
        span.energy_agent("deadbeat_energy", tmp_path)
    agents.make("deadbeat_energy", slip="g1_v2").save(tmp_path / "v2" / "deadbeat_energy")
    assert span.energy_agent("deadbeat_energy", tmp_path / "v2").policy.speed_step == 0.3


def test_one_stride_of_an_episode_job(span):
    pytest.importorskip("mujoco")
    pytest.importorskip("placo")
    job = {"part": "steady", "env": "slip_gym/HumanoidRun-v2", "slip_set": "g1_v2",
           "agent": "deadbeat_energy", "seed": 0, "strides": 1,
           "agents_dir": None, "options": {"apex_speed": 1.0, "target_schedule": [1.0]}}
    res = span.episode(job)
    assert [r["status"] for r in res["rows"]] == ["ok"] and res["strides"] == 1
    assert res["rows"][0]["target_speed"] == 1.0
    assert res["sim_time"] > 0.1 and res["cpu_time"] > 0
    assert res["torques"]["stance_ticks"] > 0
    assert len(res["cam_liftoff"]) == 1 and len(res["flights"]) == 1
    summary = span.default_summary([res], 0.681)
    assert summary["falls"] == 0 and summary["strides"] == 1


def test_variant_jobs_cover_every_start_and_first_hold(span):
    import argparse

    args = argparse.Namespace(
        env="slip_gym/HumanoidRun-v2", slip_set="g1_v2", agents_dir=None,
        schedule=[0.5, 1.5, 0.8], hold=10, schedule_agents=["deadbeat_energy"],
        variant_starts=[-0.03, 0.03], variant_leads=[8, 12], steady_speeds=[],
        steady_strides=30, agents=[], seed0=0, seeds=1, strides=60, stretch=None)
    jobs = [j for j in span.span_jobs(args, ["deadbeat_energy"]) if j["part"] == "variant"]
    assert len(jobs) == 4
    assert all(j["env"] == "slip_gym/HumanoidRun-v2" and j["slip_set"] == "g1_v2"
               for j in jobs)
    for j in jobs:
        lead = j["variant"]["lead"]
        targets = j["options"]["target_schedule"]
        assert targets == [0.5] * lead + [1.5] * 10 + [0.8] * 10 and j["strides"] == len(targets)
        assert j["options"]["apex_speed"] == pytest.approx(0.5 + j["variant"]["start_offset"])
    args.variant_leads = []
    assert not [j for j in span.span_jobs(args, ["deadbeat_energy"]) if j["part"] == "variant"]


def test_the_stretch_widens_the_env_band_to_v(span):
    import argparse

    args = argparse.Namespace(
        env="slip_gym/HumanoidRun-v2", slip_set="g1_v2", agents_dir=None, schedule=[0.5],
        hold=2, schedule_agents=[], variant_starts=[0.0], variant_leads=[], steady_speeds=[],
        steady_strides=3, agents=[], seed0=0, seeds=1, strides=3, stretch=2.0)
    (job,) = span.span_jobs(args, [])
    assert job["part"] == "stretch" and job["env_kwargs"] == {
        "target_band": (0.5, 2.0), "speed_range": (0.4, 2.1)}
