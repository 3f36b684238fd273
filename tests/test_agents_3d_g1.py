"""The steering agents of the G1 steering set (``configs/slip/g1_steer.yaml``): the set's
facts measured on the spatial map, the set found for the spatial template of its
parameters (the planar one stays ``g1_v1``), the agent configs it names, and each
agent's answers simulated with the exact spatial map and driven through
``SlipReturnMap3D-v0`` on the set (the trained ones in the slow tests)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from slip_gym import agents, return_map_3d
from slip_gym.agents.builder import agent_config, build_agent
from slip_gym.agents.evaluation import agent_steering_stats, reachable_targets
from slip_gym.config import (
    CONFIG_DIR,
    find_slip_config,
    load_slip_config,
    slip_agent_config,
    slip_set_of,
)
from slip_gym.slip.return_map import return_map
from slip_gym.slip.template import PlanarTemplate, SpatialTemplate

STEER = load_slip_config("g1_steer")
G1 = STEER.params
ENV = "slip_gym/SlipReturnMap3D-v0"


def _held_out(n: int, seed: int):
    c = STEER
    return reachable_targets(G1, n, c.speed_min, c.speed_max, c.angle_min, c.angle_max,
                             c.azimuth_max, c.heading_max, seed=seed)


@pytest.fixture(scope="module")
def held_out():
    return _held_out(2000, seed=11)


# -- the set ---------------------------------------------------------------------------


def test_the_set_is_g1_v1_with_steering_bounds():
    v1 = load_slip_config("g1_v1")
    assert G1 == v1.params
    assert (STEER.angle_min, STEER.angle_max) == (v1.angle_min, v1.angle_max)
    assert (STEER.speed_min, STEER.speed_max) == (v1.speed_min, v1.speed_max)
    assert (STEER.target_min, STEER.target_max) == (0.6, 1.1)
    assert STEER.azimuth_max == pytest.approx(math.radians(25.0))
    assert STEER.heading_max == pytest.approx(math.radians(12.0))
    assert STEER.template == "spatial"


def test_the_spatial_template_of_the_parameters_is_g1_steer_the_planar_one_g1_v1():
    assert slip_set_of(SpatialTemplate(G1)) == "g1_steer"
    assert slip_set_of(PlanarTemplate(G1)) == "g1_v1"
    assert find_slip_config(G1).name == "g1_v1"
    assert find_slip_config(G1, "planar").name == "g1_v1"
    assert find_slip_config(G1, "spatial").name == "g1_steer"
    # the human set serves both templates
    human = load_slip_config("human").params
    assert slip_set_of(SpatialTemplate(human)) == slip_set_of(PlanarTemplate(human)) == "human"
    # agents built from the parameters or an env take the bounds of their template's set
    steer = agents.make("deadbeat_3d", params=G1)
    assert steer.config.azimuth_max == STEER.azimuth_max
    assert steer.config.heading_max == STEER.heading_max
    env = gym.make(ENV, params="g1_steer")
    from_env = agents.make("deadbeat", env=env)
    assert from_env.kind == "deadbeat_3d"
    assert from_env.config.azimuth_max == STEER.azimuth_max
    assert from_env.config.heading_max == STEER.heading_max
    assert env.unwrapped.template.heading_max == STEER.heading_max
    planar = agents.make("deadbeat", env=gym.make("slip_gym/SlipReturnMap-v0", params="g1_v1"))
    assert planar.config.speed_min == 0.40


def _fixed_point_angle(speed: float) -> float:
    from scipy.optimize import brentq

    return brentq(lambda a: float(return_map(speed, a, G1)[0]) - speed, math.radians(79.0),
                  math.radians(87.5), xtol=1e-13)


# (speed [m/s], straight fixed-point angle [deg], heading change [deg] at azimuth 10 / 20 /
# 25 deg): the figures of the set's description
DESCRIBED = [(0.8, 83.9, (-5.9, -11.1, -13.3)), (1.0, 82.2, (-5.3, -10.1, -12.1)),
             (1.1, 81.2, (-5.0, -9.4, -11.3))]


@pytest.mark.parametrize(("speed", "angle_deg", "turns"), DESCRIBED)
def test_the_described_fixed_points_and_turns(speed, angle_deg, turns):
    angle = _fixed_point_angle(speed)
    assert math.degrees(angle) == pytest.approx(angle_deg, abs=0.05)
    for psi, turn in zip((10.0, 20.0, 25.0), turns, strict=True):
        _v1, d1, status = return_map_3d(speed, angle, math.radians(psi), G1)
        assert status == "ok"
        assert math.degrees(d1) == pytest.approx(turn, abs=0.05)


def test_the_band_holds_its_speed_while_turning_within_the_bounds():
    """Every speed of 0.40-1.20 m/s holds itself while turning 12 deg (heading_max) a
    stride either way, with the action inside 78-87 deg and +-25 deg."""
    speeds = np.linspace(0.42, 1.2, 14)
    for turn in (STEER.heading_max, -STEER.heading_max, math.radians(7.5)):
        res = agents.make("deadbeat_3d", slip="g1_steer").solve(speeds, speeds, turn)
        assert res.reachable.all(), speeds[~res.reachable]
        v1, d1, _ = return_map_3d(speeds, res.angle, res.azimuth, G1)
        np.testing.assert_allclose(v1, speeds, atol=1e-9)
        np.testing.assert_allclose(d1, turn, atol=1e-9)


def test_the_set_names_its_agents_configs():
    assert slip_agent_config("g1_steer", "lookup_table_3d") == (
        CONFIG_DIR / "agents" / "lookup_table_3d_g1.yaml")
    assert slip_agent_config("g1_steer", "deadbeat_3d") is None
    assert slip_agent_config("human", "lookup_table_3d") is None
    table = agent_config("lookup_table_3d", "g1_steer")
    assert (table["n_speed"], table["n_target"], table["n_heading"]) == (15, 15, 5)
    assert table["heading_max_deg"] == pytest.approx(12.0)
    assert agent_config("raibert_3d", "g1_steer")["gain"] == 0.15
    # a given file still wins, and the human set keeps configs/agents/<kind>.yaml
    assert agent_config("raibert_3d", "g1_steer", CONFIG_DIR / "agents" / "raibert_3d.yaml")[
        "gain"] == 0.05
    assert agent_config("lookup_table_3d", "human")["n_speed"] == 10
    # PPO trains on the turns the set's agents are built for
    ppo = agent_config("ppo_3d", "g1_steer")
    assert ppo["env_kwargs"]["target_heading_max"] == pytest.approx(STEER.heading_max, abs=1e-15)


@pytest.mark.parametrize(("section", "message"), [
    ("agent_configs:\n  lookup_table_3d: missing_g1.yaml\n", "no file 'missing_g1.yaml'"),
    ("agent_configs:\n  lookup_table_3d: ../slip/human.yaml\n", "agent_configs: lookup_table_3d"),
    ("template: steering\n", "template must be one of"),
])
def test_a_bad_set_section_is_named(tmp_path, section, message):
    path = tmp_path / "steer.yaml"
    path.write_text((CONFIG_DIR / "slip" / "g1_steer.yaml").read_text().split(
        "agent_configs:")[0].replace("template: spatial\n", "") + section)
    with pytest.raises(ValueError, match=message):
        slip_agent_config(path, "lookup_table_3d")


# -- the agents on the map --------------------------------------------------------------


def test_deadbeat_3d_meets_g1_targets_exactly(held_out):
    agent = build_agent("deadbeat_3d", None, "g1_steer")
    v, t, d = held_out
    angle, azimuth = agent.touchdown_action(v, t, d)
    v1, d1, status = return_map_3d(v, angle, azimuth, G1)
    assert np.all(status == "ok")
    assert np.max(np.abs(v1 - t)) <= 1e-9
    assert np.max(np.abs(d1 - d)) <= 1e-9
    assert np.all(np.abs(azimuth) <= STEER.azimuth_max)


# measured on 20 000 held-out targets (benchmarks/bench_agents_3d.py --params g1_steer):
# table 0.074 % / 1.31 %, 0.039 / 0.24 deg; Raibert 2.2 % / 7.9 %, 0.36 / 1.8 deg
# (median / p95). The bounds: the p95 with about 50 % margin.
FAST_BOUNDS = {"lookup_table_3d": (0.02, math.radians(0.4)),
               "raibert_3d": (0.12, math.radians(2.7))}


@pytest.fixture(scope="module")
def built():
    return {name: build_agent(name, None, "g1_steer") for name in FAST_BOUNDS}


@pytest.mark.parametrize("name", sorted(FAST_BOUNDS))
def test_table_and_raibert_track_g1_targets(name, held_out, built):
    agent = built[name]
    stats = agent_steering_stats(agent, *held_out)
    speed_p95, heading_p95 = FAST_BOUNDS[name]
    assert stats.failure_rate == 0.0
    assert stats.speed_p95 <= speed_p95, stats.line()
    assert stats.heading_p95 <= heading_p95, stats.line()


def _turn_schedule() -> list[tuple[float, float]]:
    """A 90 deg left turn at 1.0 m/s in 12 strides, a speed-up to 1.1 m/s, a right turn of
    10 deg a stride at 1.1 m/s, a slow-down to 0.7 m/s turning 5 deg a stride."""
    left = [(1.0, math.radians(7.5))] * 12
    return (left + [(1.05, 0.0), (1.1, 0.0)] + [(1.1, math.radians(-10.0))] * 4
            + [(0.95, math.radians(5.0)), (0.8, math.radians(5.0)), (0.7, math.radians(5.0))])


def drive(agent, schedule) -> tuple[np.ndarray, np.ndarray, float]:
    """(relative speed errors, heading errors [rad], world heading turned [rad]) of
    ``agent`` driving ``SlipReturnMap3D-v0`` on the set from 1.0 m/s through
    ``schedule``."""
    env = gym.make(ENV, params="g1_steer")
    agent.check_env(env)
    obs, _ = env.reset(seed=0, options={"apex_speed": 1.0, "target_schedule": schedule})
    speed, heading = [], []
    for _ in schedule:
        action, _ = agent.predict(obs, deterministic=True)
        obs, _reward, terminated, _truncated, info = env.step(action)
        assert not terminated, info["status"]
        speed.append(info["speed_error"] / info["target_speed"])
        heading.append(info["heading_error"])
    return np.abs(speed), np.abs(heading), info["heading"]


def test_deadbeat_3d_turns_90_deg_in_12_strides_on_the_env():
    schedule = _turn_schedule()
    speed, heading, turned = drive(build_agent("deadbeat_3d", None, "g1_steer"), schedule)
    # float32 observations and actions: the errors are round-off of those
    assert speed.max() < 1e-5
    assert heading.max() < 1e-5
    assert turned == pytest.approx(sum(d for _v, d in schedule), abs=1e-4)
    assert sum(d for _v, d in schedule[:12]) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("name", sorted(FAST_BOUNDS))
def test_table_and_raibert_drive_the_env(name, built):
    """Measured (median): table 0.080 % and 0.063 deg, Raibert 0.87 % and 0.98 deg."""
    speed, heading, _ = drive(built[name], _turn_schedule())
    speed_bound, heading_bound = FAST_BOUNDS[name]
    assert np.median(speed) <= speed_bound
    assert np.median(heading) <= heading_bound


# -- the trained agents -----------------------------------------------------------------


@pytest.mark.slow
def test_trained_inverse_net_3d_tracks_g1_targets():
    """The default network trained for the set (about 20-100 s): measured 0.053 % / 0.21 %
    and 0.009 / 0.051 deg (median / p95) on 20 000 held-out targets, medians of 0.21 % and
    0.043 deg on the env's turn schedule."""
    net = build_agent("inverse_net_3d", None, "g1_steer")
    net.train(progress=False)
    stats = agent_steering_stats(net, *_held_out(20_000, seed=2026))
    assert stats.speed_median <= 0.0015 and stats.speed_p95 <= 0.005, stats.line()
    assert stats.heading_median <= math.radians(0.03), stats.line()
    assert stats.heading_p95 <= math.radians(0.15), stats.line()
    assert stats.failure_rate <= 0.001
    speed, heading, _ = drive(net, _turn_schedule())
    assert np.median(speed) <= 0.01 and np.median(heading) <= math.radians(0.1)


@pytest.mark.slow
def test_trained_ppo_3d_tracks_g1_targets(tmp_path):
    """The set's PPO config (499 712 steps, 2-8 min on the 2-core machine): measured
    0.69 % / 3.99 % and 0.50 / 1.86 deg (median / p95) on 2000 held-out targets, medians
    of 0.48 % and 0.40 deg on the env's turn schedule."""
    agent = build_agent("ppo_3d", None, "g1_steer")
    agent.train(tmp_path, progress=False)
    stats = agent_steering_stats(agent, *_held_out(2000, seed=12345))
    assert stats.speed_median <= 0.015 and stats.speed_p95 <= 0.06, stats.line()
    assert stats.heading_median <= math.radians(1.0), stats.line()
    assert stats.heading_p95 <= math.radians(3.0), stats.line()
    assert stats.failure_rate == 0.0
    speed, heading, _ = drive(agent, _turn_schedule())
    assert np.median(speed) <= 0.03 and np.median(heading) <= math.radians(1.5)
