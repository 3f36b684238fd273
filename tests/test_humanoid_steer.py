"""HumanoidSteer-v0: the G1 turning while it runs, on the spatial template."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401
from slip_gym import agents
from slip_gym.envs.humanoid_run import HumanoidRunEnv
from slip_gym.slip.return_map_3d import return_map_3d, wrap_angle
from slip_gym.slip.template import TemplateMismatchError

ENV_ID = "slip_gym/HumanoidSteer-v0"


@pytest.fixture(scope="module")
def env():
    env = gym.make(ENV_ID)
    yield env
    env.close()


@pytest.fixture(scope="module")
def deadbeat(env):
    return agents.make("deadbeat_3d", env=env)


def _run(env, agent, options, strides):
    obs, info = env.reset(seed=0, options=options)
    rows = [info]
    for _ in range(strides):
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        rows.append(info)
        if terminated or truncated:
            break
    return rows


def test_the_spatial_agents_plug_in_and_the_others_are_refused(env, deadbeat):
    u = env.unwrapped
    assert type(u) is HumanoidRunEnv and u.template.kind == "spatial"
    assert env.observation_space.shape == (3,) and env.action_space.shape == (2,)
    assert deadbeat.template.same_as(u.template)
    with pytest.raises(TemplateMismatchError):
        agents.make("deadbeat_energy", env=env)


def test_a_commanded_turn_follows_the_template(env, deadbeat):
    """8 deg a stride for 6 strides: the robot turns left by what the template predicts
    for the agent's action (to 2 deg a stride); info's heading adds up its heading
    changes, its apex position is the CoM's, and the template's prediction is the 3D
    map's for the apex and action."""
    turn = math.radians(8.0)
    h0 = 0.4
    schedule = [(1.0, 0.0)] * 2 + [(1.0, turn)] * 6 + [(1.0, 0.0)]
    rows = _run(env, deadbeat, {"apex_speed": 1.0, "heading": h0,
                                "target_schedule": schedule}, len(schedule))
    reset, steps = rows[0], rows[1:]
    assert reset["heading"] == pytest.approx(h0) and reset["target_heading_change"] == 0.0
    assert all(r["status"] == "ok" for r in steps)
    heading = reset["heading"]
    params = env.unwrapped.slip_params
    for r in steps:
        heading = float(wrap_angle(heading + r["heading_change"]))
        assert r["heading"] == pytest.approx(heading, abs=1e-12)
        v_pred, turn_pred = return_map_3d(r["apex_speed"], r["touchdown_angle"], r["azimuth"],
                                          params)[:2]
        assert r["slip_prediction"] == pytest.approx(v_pred, abs=1e-12)
        assert r["heading_change_prediction"] == pytest.approx(turn_pred, abs=1e-12)
        assert np.allclose(r["apex_position"], r["com_position"][:2])
        assert np.all(np.isfinite(r["foot_position"]))
        assert math.isfinite(r["yaw_momentum_liftoff"])
        assert r["peak_torque_ratio"] <= 1.0 + 1e-6
        # the QP keeps the stance sole's yaw moment within its corners' friction
        assert r["peak_yaw_moment_ratio"] <= 1.05
        assert r["flight_time"] >= 0.04
    turning = steps[3:8]
    assert all(r["azimuth"] < 0.0 for r in turning)  # a foot to the right turns left
    for r in turning:
        assert abs(r["heading_change"] - r["heading_change_prediction"]) < math.radians(2.0)
        assert abs(r["heading_error"]) < math.radians(2.0)
    assert steps[-1]["heading"] - h0 == pytest.approx(6 * turn, abs=math.radians(4.0))


def test_the_run_is_the_same_whatever_the_start_heading(env, deadbeat):
    """The world's yaw symmetry: the strides from a start heading of 1.2 rad are those
    from 0, to rounding."""
    schedule = [(1.0, 0.0), (1.0, math.radians(8.0)), (1.0, math.radians(8.0))]
    runs = []
    for h0 in (0.0, 1.2):
        rows = _run(env, deadbeat, {"apex_speed": 1.0, "heading": h0,
                                    "target_schedule": schedule}, 3)[1:]
        runs.append(np.array([[r["next_apex_speed"], r["heading_change"], r["heading"] - h0]
                              for r in rows]))
    assert np.allclose(runs[0], runs[1], atol=1e-9, rtol=0.0)


def test_reset_options_set_target_and_errors(env):
    u = env.unwrapped
    with pytest.raises(ValueError, match="heading"):
        env.reset(seed=0, options={"heading": float("nan")})
    with pytest.raises(ValueError, match="target_schedule"):
        env.reset(seed=0, options={"target_schedule": [(1.0, 4.0)]})
    obs, info = env.reset(seed=3, options={"apex_speed": 0.9, "pushes": [
        {"stride": 1, "time": 0.05, "impulse": [0.0, 10.0, 0.0]}]})
    assert obs[0] == pytest.approx(0.9) and set(info) == set(u.info_docs("reset"))
    obs = u.set_target(1.0, 0.1)
    assert obs[1] == pytest.approx(1.0) and obs[2] == pytest.approx(0.1)
    with pytest.raises(ValueError, match="target_heading_change"):
        u.set_target(1.0)
    with pytest.raises(ValueError, match="target_speed"):
        u.set_target(0.0, 0.1)
    with pytest.raises(ValueError, match="target_heading_change"):
        u.set_target(1.0, 7.0)
    with pytest.raises(ValueError, match=r"action must hold \[touchdown_angle, azimuth\]"):
        env.step(np.array([1.4], np.float32))


def test_a_planar_env_refuses_a_heading():
    env = gym.make("slip_gym/HumanoidRun-v2")
    try:
        with pytest.raises(ValueError, match="heading"):
            env.reset(seed=0, options={"heading": 0.3})
        env.reset(seed=0)
        with pytest.raises(ValueError, match="has no target_heading_change"):
            env.unwrapped.set_target(1.0, 0.1)
    finally:
        env.close()


def test_the_yaw_friction_bound_is_a_flag():
    from slip_gym.controllers.momentum_wbc import MomentumGains

    assert MomentumGains().yaw_friction is False  # the HumanoidRun versions run without
    with pytest.raises(ValueError, match="yaw_friction must be a bool"):
        MomentumGains(yaw_friction=1.0)
