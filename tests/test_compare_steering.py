"""The steering comparison: shared speed-turn schedules, steering columns, paths, TensorBoard."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from slip_gym.compare import AgentSpec, CompareConfig, run_compare
from slip_gym.compare.config import load_compare_config
from slip_gym.compare.evaluate import commanded_path, episode_plan
from slip_gym.compare.runner import STEERING_COLUMNS


def steering_config(tmp_path, **changes):
    cfg = CompareConfig(
        name="tiny_steering", env_id="slip_gym/SlipReturnMap3D-v0",
        agents=(AgentSpec("deadbeat_3d", "deadbeat_3d"),
                AgentSpec("table", "lookup_table_3d",
                          overrides={"n_speed": 4, "n_target": 4, "n_heading": 3}),
                AgentSpec("raibert_3d", "raibert_3d")),
        seeds=2, episodes=2, strides=10, target_hold=5, target_band=(4.2, 4.8),
        target_heading_band_deg=(-4.0, 4.0), start_speed_range=(4.3, 4.7), backend="serial",
        workers=1, artifacts=str(tmp_path / "artifacts"), latency_queries=50,
        bootstrap_reps=100,
    )
    return cfg.replace(**changes)


@pytest.fixture(scope="module")
def steering_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("steering")
    cfg = steering_config(tmp)
    return cfg, run_compare(cfg, tmp / "out", progress=False)


def test_schedule_is_shared_pairs_held():
    cfg = steering_config(Path("/nonexistent"))
    assert cfg.steering
    v0, plan = episode_plan(cfg, 0, 1)
    assert plan == episode_plan(cfg, 0, 1)[1] and len(plan) == cfg.strides
    assert all(len(p) == 2 for p in plan) and plan[0] == plan[4] != plan[5]
    assert all(4.2 <= v <= 4.8 and abs(math.degrees(d)) <= 4.0 for v, d in plan)
    assert 4.3 <= v0 <= 4.7
    with pytest.raises(ValueError, match="target_heading_band_deg"):
        cfg.replace(target_heading_band_deg=(5.0, -5.0))


def test_steering_results(steering_run):
    _cfg, result = steering_run
    out = result.out
    with open(out / "summary.csv") as fh:
        rows = {r["agent"]: r for r in csv.DictReader(fh)}
    assert set(STEERING_COLUMNS) <= set(next(iter(rows.values())))
    assert float(rows["deadbeat_3d"]["speed_error_median"]) < 1e-5
    assert float(rows["deadbeat_3d"]["heading_error_median_deg"]) < 1e-4
    assert float(rows["raibert_3d"]["speed_error_median"]) > 0.01
    assert rows["table"]["stored_numbers"] == str(2 * 4 * 4 * 3)
    for plot in ("paths", "heading_tracking", "speed_tracking"):
        assert (out / "plots" / f"{plot}.png").stat().st_size > 1000
    rec = result.records[("deadbeat_3d", "nominal")][0][0]
    ep = rec["episode"] == 0
    # the path advances about one stride length per stride and turns as asked
    steps = np.hypot(np.diff(rec["x"][ep]), np.diff(rec["y"][ep]))
    assert np.all((steps > 1.0) & (steps < 4.0))
    np.testing.assert_allclose(rec["heading_change"][ep], rec["target_heading_change"][ep],
                               atol=1e-5)
    assert "heading change per stride" not in (out / "summary.md").read_text()
    assert "heading err median" in (out / "summary.md").read_text()


def test_steering_paired_statistics(steering_run):
    """The steering run ranks its agents by paired episodes as the planar one does:
    paired.csv for every pair, the ranking in summary.md, the performance profiles."""
    cfg, result = steering_run
    with open(result.out / "paired.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3  # 3 agents, 1 variant
    pairs = {(r["agent"], r["other"]): r for r in rows}
    better = pairs[("deadbeat_3d", "raibert_3d")]
    assert float(better["probability_of_improvement"]) > 0.9
    assert int(better["episodes"]) == cfg.seeds * cfg.episodes
    assert float(better["error_difference"]) < 0
    md = (result.out / "summary.md").read_text()
    assert "Ranking (nominal" in md and "**deadbeat_3d**" in md
    assert (result.out / "plots" / "performance_profile.png").stat().st_size > 1000


def test_steering_tensorboard_tags(steering_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    _cfg, result = steering_run
    runs = sorted(p.name for p in (result.out / "tensorboard").iterdir())
    assert runs == sorted(f"SlipReturnMap3D-v0__{a}__nominal"
                          for a in ("deadbeat_3d", "table", "raibert_3d"))
    acc = EventAccumulator(
        str(result.out / "tensorboard" / "SlipReturnMap3D-v0__deadbeat_3d__nominal"))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"stride/heading_change_deg", "stride/target_heading_change_deg",
            "stride/azimuth_deg", "stride/speed_error_pct", "stride/heading_error_deg",
            "stride/tracking_error_pct", "episode/error_pct", "final/error_iqm_pct",
            "final/speed_error_median_pct", "final/heading_error_median_deg"} <= tags
    # the first run holds the dashboard layout, with the steering charts
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader
    from tensorboard.plugins.custom_scalar import layout_pb2
    from tensorboard.util import tensor_util

    first = result.out / "tensorboard" / "SlipReturnMap3D-v0__deadbeat_3d__nominal"
    layouts = [layout_pb2.Layout.FromString(tensor_util.make_ndarray(v.tensor).item())
               for f in first.glob("events.out.tfevents.*")
               for ev in EventFileLoader(str(f)).Load() for v in ev.summary.value
               if v.tag == "custom_scalars__config__"]
    assert len(layouts) == 1
    charts = {c.title: list(c.multiline.tag) for cat in layouts[0].category for c in cat.chart}
    assert charts["heading change [deg]"] == ["stride/heading_change_deg",
                                              "stride/target_heading_change_deg"]
    assert "stride/heading_error_deg" in charts["speed error % and heading error [deg]"]
    # the per-episode comparison leads: the first category, the stride traces after it
    first_category, second = layouts[0].category
    assert first_category.title.startswith("episodes:")
    assert first_category.chart[0].title == (
        "episode error % (mean over training seeds)")
    assert all(t.startswith("stride/") for c in second.chart for t in c.multiline.tag)

def test_steering_preset_loads():
    cfg = load_compare_config("steering")
    assert cfg.steering and cfg.env_id == "slip_gym/SlipReturnMap3D-v0"
    assert {a.kind for a in cfg.agents} == {"deadbeat_3d", "lookup_table_3d", "inverse_net_3d",
                                            "ppo_3d", "raibert_3d"}


def test_the_commanded_path_is_the_exact_inverse_meeting_every_target(steering_run):
    cfg, result = steering_run
    path = commanded_path(cfg)
    assert path.shape == (cfg.strides + 1, 2)
    np.testing.assert_array_equal(path[0], [0.0, 0.0])
    # the deadbeat of the comparison ran the same episode: the same apexes
    rec = result.records[("deadbeat_3d", "nominal")][0][0]
    first = rec["episode"] == 0
    np.testing.assert_allclose(path[1:], np.column_stack([rec["x"][first], rec["y"][first]]),
                               atol=1e-9)
    with pytest.raises(ValueError, match="does not steer"):
        commanded_path(load_compare_config("default"))


def test_the_humanoid_steering_preset_runs_on_the_robot():
    """configs/compare/humanoid_steering.yaml: every algorithm on HumanoidSteer-v0 with
    (speed, turn) targets; its env is the registered one on the set's template."""
    from slip_gym.compare.config import VariantSpec
    from slip_gym.compare.evaluate import make_env

    cfg = load_compare_config("humanoid_steering")
    assert cfg.steering and cfg.env_id == "slip_gym/HumanoidSteer-v0"
    assert sorted(a.name for a in cfg.agents) == [
        "deadbeat", "inverse_net", "lookup_table", "ppo", "raibert"]
    assert cfg.seeds >= 5
    _, targets = episode_plan(cfg, 0, 0)
    assert all(abs(d) <= math.radians(8.0) + 1e-12 for _, d in targets)
    env = make_env(cfg, VariantSpec("nominal"))
    try:
        assert env.unwrapped.template.kind == "spatial"
        assert env.unwrapped.PARAMS == "g1_steer"
    finally:
        env.close()
    # the commanded path is the template's through the targets, not the robot's
    path = commanded_path(cfg)
    assert path.shape == (cfg.strides + 1, 2) and np.all(path[0] == 0.0)
