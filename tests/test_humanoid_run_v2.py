"""HumanoidRun-v2: the G1 on the energy-regulating template (registration, the energy
asked of each stance, constant apex height in closed loop, bad sets)."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")

import slip_gym  # noqa: F401
from slip_gym.agents.builder import build_agent
from slip_gym.config import CONFIG_DIR, load_energy_policy, load_slip_config
from slip_gym.envs.humanoid_run import HumanoidRunEnv
from slip_gym.slip import energy_return_map


def _episode(seed: int, strides: int, options: dict | None = None) -> list[dict]:
    agent = build_agent("deadbeat_energy", None, "g1_v2")
    env = gym.make("slip_gym/HumanoidRun-v2", max_episode_steps=strides)
    obs, info = env.reset(seed=seed, options=options)
    rows = [info]
    for _ in range(strides):
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        rows.append(info)
        if terminated or truncated:
            break
    env.close()
    return rows


def test_registered_on_its_energy_set_with_the_v1_spaces_and_controller():
    v2 = gym.make("slip_gym/HumanoidRun-v2")
    assert v2.spec.max_episode_steps == 60
    env = v2.unwrapped
    slip = load_slip_config("g1_v2")
    assert env.slip_params == slip.params
    assert env.target_band == (slip.target_min, slip.target_max) == (0.5, 1.5)
    assert env.run_config.run.energy_regulation == "push"
    assert env.run_config.humanoid.momentum is not None
    assert env.policy == load_energy_policy("g1_v2")
    assert env.policy.speed_step == 0.3
    assert np.isclose(env.action_space.low[0], slip.angle_min)
    v2.close()


def test_the_v2_set_is_the_energy_set_with_a_larger_speed_step_and_a_vertical_leg():
    """g1_v2 is g1_energy (the SLIP-level set) but for the speed step and the largest
    touchdown angle (90 deg, the leg vertical, against 89): the same template, speed
    bounds and apex height."""
    v2, energy = load_slip_config("g1_v2"), load_slip_config("g1_energy")
    assert v2.params == energy.params
    assert (v2.angle_min, v2.speed_min, v2.speed_max, v2.target_min, v2.target_max) == (
        energy.angle_min, energy.speed_min, energy.speed_max, energy.target_min,
        energy.target_max)
    assert (v2.angle_max, energy.angle_max) == (math.pi / 2, math.radians(89.0))
    a, b = load_energy_policy("g1_v2"), load_energy_policy("g1_energy")
    assert a.apex_height == b.apex_height and (a.speed_step, b.speed_step) == (0.3, 0.1)


def test_each_stride_asks_the_policy_energy_and_keeps_the_apex_height():
    """Three strides from 0.8 m/s toward 1.2 m/s: E' from the policy, the template's
    prediction from the measured apex, the apex within 1 cm of h*, flights of 80 ms and
    more (the conservative template's fast apexes fly under 60 ms)."""
    rows = _episode(0, 3, {"apex_speed": 0.8, "target_schedule": [1.2, 1.2, 1.2]})
    env_params = load_slip_config("g1_v2").params
    policy = load_energy_policy("g1_v2")
    apex, energy = rows[0]["apex_speed"], rows[0]["energy"]
    for info in rows[1:]:
        assert info["status"] == "ok"
        asked = policy.next_energy(apex, 1.2, env_params)
        assert info["next_energy"] == pytest.approx(asked, rel=1e-12)
        pred = energy_return_map(apex, info["touchdown_angle"], asked, env_params,
                                 energy=energy)[0]
        assert info["slip_prediction"] == pytest.approx(pred, rel=1e-12)
        assert abs(info["apex_height"] - policy.apex_height) < 0.01
        assert info["flight_time"] >= 0.08
        assert info["energy"] == pytest.approx(
            env_params.mass * (env_params.gravity * info["apex_height"]
                               + 0.5 * info["next_apex_speed"] ** 2), rel=1e-9)
        apex, energy = info["next_apex_speed"], info["energy"]
    assert rows[-1]["next_apex_speed"] > 1.1  # at most 0.3 m/s a stride toward 1.2
    for key in ("angular_momentum_liftoff", "push_impulse", "measured_touchdown_angle"):
        assert key in rows[-1]


def test_same_seed_same_episode():
    first, second = _episode(5, 2), _episode(5, 2)
    assert pickle.dumps(first) == pickle.dumps(second)


def test_a_set_without_an_energy_policy_or_a_conservative_stance_is_refused(tmp_path):
    no_policy = tmp_path / "no_policy.yaml"
    text = (CONFIG_DIR / "slip" / "g1_v2.yaml").read_text()
    no_policy.write_text(text[:text.index("energy_policy:")])
    with pytest.raises(ValueError, match="energy_policy"):
        HumanoidRunEnv(version="v2", params=str(no_policy))
    with pytest.raises(ValueError, match="run config's template"):
        HumanoidRunEnv(version="v2", params="g1")
    text = (CONFIG_DIR / "humanoid" / "g1_run_v2.yaml").read_text()
    bottom = tmp_path / "bottom.yaml"
    bottom.write_text(text.replace("energy_regulation: push", "energy_regulation: bottom"))
    with pytest.raises(ValueError, match="energy_regulation: push"):
        HumanoidRunEnv(version="v2", run_config=bottom)


def test_the_stride_feedbacks_learn_from_the_measured_strides():
    """The shipped run config's feedbacks (touchdown angle, energy, template) change
    after completed strides, on top of the feed-forward; the template's foot is the
    ankle's point on the floor (``pivot_offset`` -0.035 m behind the sole centre); the
    pelvis leans forward with speed."""
    run = HumanoidRunEnv(version="v2").run_config.run
    assert run.pivot_offset == -0.035
    assert run.touchdown_angle_gain > 0 and run.energy_feedback_gain > 0
    assert run.template_feedback_gain > 0
    assert len(run.feedforward_speeds) > 1 and run.trunk_pitch_per_speed_deg > 0
    agent = build_agent("deadbeat_energy", None, "g1_v2")
    env = gym.make("slip_gym/HumanoidRun-v2", max_episode_steps=3)
    obs, _ = env.reset(seed=2, options={"apex_speed": 1.0, "target_schedule": [1.0]})
    gait = env.unwrapped.runner.gait
    assert gait.touchdown_bias == gait.energy_bias == gait.angle_bias == 0.0
    for _ in range(3):
        obs, _, terminated, _, info = env.step(agent.predict(obs, deterministic=True)[0])
        assert info["status"] == "ok" and not terminated
    assert gait.touchdown_bias != 0.0 and gait.energy_bias != 0.0 and gait.angle_bias != 0.0
    rotation = env.unwrapped.runner.wbc.trunk_target  # leaning 5.33 deg per m/s
    lean = np.degrees(np.arctan2(rotation[0, 2], rotation[2, 2]))
    assert lean == pytest.approx(run.trunk_pitch_per_speed_deg * gait.feedforward_speed)
    assert 4.0 < lean < 7.0  # at about 1 m/s
    last = {"left": "right", "right": "left"}[gait.td_side]  # the last stance's side
    sole = env.unwrapped.runner.sole_hold[last]
    assert gait._stance.foot[0] == pytest.approx(sole[0] - 0.035, abs=1e-12)
    env.close()


def test_is_success_and_the_reward_are_the_stride_score():
    """Two strides placed by deadbeat_energy at 1.0 m/s (within the humanoid's 5 %), then
    the lowest angle: each stride's reward terms, end and is_success are score_stride's,
    and is_success holds until the stride that misses (about 2 s reset, 3 strides)."""
    from slip_gym.envs.stride_task import score_stride

    agent = build_agent("deadbeat_energy", None, "g1_v2")
    env = gym.make("slip_gym/HumanoidRun-v2", max_episode_steps=10)
    tol = env.unwrapped.success_tolerance
    assert tol == env.unwrapped.SUCCESS_TOLERANCE == 0.05
    obs, _ = env.reset(seed=0, options={"apex_speed": 1.0, "target_schedule": [1.0]})
    succeeded, flags = True, []
    for n in range(3):
        action = agent.predict(obs, deterministic=True)[0] if n < 2 else env.action_space.low
        obs, reward, terminated, _, info = env.step(action)
        expected = score_stride(info["status"] == "ok", info["tracking_error"], n, 10, 1.0,
                                tol, succeeded)
        assert (info["reward_tracking"], info["reward_failure"], reward, terminated,
                info["is_success"]) == expected, info["status"]
        succeeded = expected[4]
        flags.append(succeeded)
        if terminated:
            break
    assert flags == [True, True, False], flags
    env.close()
