"""SlipReturnMap3D-v0: Gymnasium/SB3 compliance, reward identities, paths, reproducibility."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401  (registers the environments)
from slip_gym import SlipParams, return_map_3d, stride_trajectory_3d
from slip_gym.config import load_slip_config
from slip_gym.envs.slip_return_map_3d_v0 import velocity_error

ENV_ID = "slip_gym/SlipReturnMap3D-v0"


def make(**kwargs):
    return gym.make(ENV_ID, **kwargs)


def test_gymnasium_and_sb3_check_env():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        check_env(make(render_mode="rgb_array").unwrapped)
        sb3_check_env(make(), warn=True)


def test_spaces_and_bounds():
    env = make()
    assert env.unwrapped.slip_params == load_slip_config("human").params
    assert env.spec.max_episode_steps == 200
    assert env.observation_space.shape == (3,) and env.observation_space.dtype == np.float32
    np.testing.assert_allclose(env.action_space.low, np.radians([62, -20]), atol=1e-6)
    np.testing.assert_allclose(env.action_space.high, np.radians([74, 20]), atol=1e-6)
    custom = make(params=SlipParams(stiffness=25000.0), azimuth_max=0.2)
    assert custom.action_space.high[1] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="azimuth_max"):
        make(azimuth_max=2.0)


def test_reward_terms_and_info_identities():
    env = make(target_hold_strides=3)
    obs, info = env.reset(seed=3)
    p = env.unwrapped.slip_params
    rng = np.random.default_rng(0)
    position = np.zeros(2)
    heading = 0.0
    for _ in range(40):
        action = rng.uniform(env.action_space.low, env.action_space.high)
        _v, v_star, d_star = (float(x) for x in obs)
        target = (info.get("next_target_speed", info["target_speed"]),
                  info.get("next_target_heading_change", info["target_heading_change"]))
        obs, reward, terminated, _truncated, info = env.step(action)
        assert (info["target_speed"], info["target_heading_change"]) == target
        assert reward == info["reward_tracking"] + info["reward_failure"]
        if terminated:
            assert info["status"] != "ok" and info["reward_failure"] < 0
            break
        v = info["apex_speed"]  # the stride's first apex, unrounded
        v_next, dth, status = return_map_3d(v, float(action[0]), float(action[1]), p)
        assert status == "ok" and v_next == info["next_apex_speed"]
        assert dth == info["heading_change"]
        # the horizontal velocity vectors, compared
        err = np.linalg.norm(v_next * np.array([math.cos(dth), math.sin(dth)])
                             - target[0] * np.array([math.cos(target[1]), math.sin(target[1])]))
        assert info["velocity_error"] == pytest.approx(err, abs=1e-12)
        assert info["reward_tracking"] == pytest.approx(-err / target[0], abs=1e-12)
        assert info["speed_error"] == pytest.approx(v_next - target[0], abs=1e-12)
        # the path: the trajectory of this stride, started where the last one ended
        tr = stride_trajectory_3d(v, float(action[0]), float(action[1]), p, heading=heading,
                                  start=tuple(position))
        np.testing.assert_allclose(info["apex_position"], tr.position[-1, :2], atol=1e-6)
        np.testing.assert_allclose(info["foot_position"], tr.foot[:2], atol=1e-6)
        assert info["stride_time"] == pytest.approx(tr.apex_time, abs=1e-6)
        lz = p.mass * v * p.rest_length * math.cos(float(action[0])) * math.sin(float(action[1]))
        assert info["angular_momentum_z"] == pytest.approx(lz, rel=1e-6)
        heading = math.remainder(heading + dth, 2 * math.pi)
        assert info["heading"] == pytest.approx(heading, abs=1e-12)
        position = info["apex_position"]
        assert 0.0 <= v_star and abs(d_star) <= math.pi
        assert obs[0] == np.float32(v_next)


def test_targets_are_reachable_and_held():
    env = make(target_hold_strides=4)
    box_lo, box_hi = env.action_space.low, env.action_space.high
    a, psi = np.meshgrid(np.linspace(box_lo[0], box_hi[0], 121),
                         np.linspace(box_lo[1], box_hi[1], 121))
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        held = [tuple(obs[1:])]
        lo, hi = env.unwrapped.target_band
        assert lo <= obs[1] <= hi
        for _ in range(4):
            # reachable: some action in the box lands close to the target (a dense grid)
            v_next, dth, _s = return_map_3d(info["next_apex_speed"] if "next_apex_speed" in info
                                            else info["apex_speed"], a, psi,
                                            env.unwrapped.slip_params)
            err = velocity_error(v_next, dth, float(obs[1]), float(obs[2]))
            assert np.nanmin(err) < 0.02
            best = np.nanargmin(err)
            obs, _r, terminated, _t, info = env.step(np.array([a.flat[best], psi.flat[best]]))
            assert not terminated
            held.append(tuple(obs[1:]))
        assert len(set(held[:4])) == 1 and held[4] != held[3]


def test_target_heading_max_limits_the_drawn_turns():
    """On the G1 steering set a uniformly drawn action turns the runner by up to some 45 deg
    within the target band; target_heading_max keeps the drawn targets to the turns the
    agents are built for."""
    limit = math.radians(12.0)
    free, limited = (make(params="g1_steer", target_hold_strides=1, **kw)
                     for kw in ({}, {"target_heading_max": limit}))
    turns = {}
    for name, env in (("free", free), ("limited", limited)):
        obs, _ = env.reset(seed=4)
        env.action_space.seed(4)
        seen = [abs(float(obs[2]))]
        for _ in range(200):
            obs, _r, terminated, truncated, _info = env.step(env.action_space.sample())
            seen.append(abs(float(obs[2])))
            if terminated or truncated:
                obs, _ = env.reset()
        turns[name] = np.array(seen)
    assert turns["free"].max() > math.radians(20.0)
    assert turns["limited"].max() <= np.float32(limit)
    assert np.median(turns["limited"]) > math.radians(3.0)  # turns are still drawn
    for bad in (0.0, -0.1, 4.0, math.nan):
        with pytest.raises(ValueError, match="target_heading_max"):
            make(target_heading_max=bad)


def test_target_schedule_and_planar_limit():
    """With psi = 0 and a straight schedule the spatial env is the planar one."""
    env3 = make()
    env2 = gym.make("slip_gym/SlipReturnMap-v0")
    schedule = [4.6, 4.8, 5.0, 5.0]
    obs3, _ = env3.reset(seed=0, options={"apex_speed": 4.5,
                                          "target_schedule": [(s, 0.0) for s in schedule]})
    obs2, _ = env2.reset(seed=0, options={"apex_speed": 4.5, "target_schedule": schedule})
    for angle in (1.15, 1.18, 1.2, 1.19, 1.17):
        obs3, r3, *_rest3, i3 = env3.step(np.array([angle, 0.0]))
        obs2, r2, *_rest2, i2 = env2.step(np.array([angle]))
        assert i3["next_apex_speed"] == i2["next_apex_speed"]
        assert i3["heading_change"] == 0.0 and i3["heading"] == 0.0
        assert r3 == pytest.approx(r2, abs=1e-12)
        assert obs3[1] == obs2[1] and obs3[2] == 0.0


def test_same_seed_same_rollout():
    def rollout(seed):
        env = make()
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        trace = [obs]
        for _ in range(30):
            obs, r, term, _trunc, info = env.step(env.action_space.sample())
            trace += [obs, np.array([r]), info["apex_position"]]
            if term:
                break
        return np.concatenate([np.ravel(t) for t in trace])

    np.testing.assert_array_equal(rollout(7), rollout(7))
    assert not np.array_equal(rollout(7), rollout(8))


def test_bad_input_is_named():
    env = make()
    with pytest.raises(RuntimeError, match="reset"):
        env.unwrapped.step([1.2, 0.0])
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([1.2]))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([1.2, math.nan]))
    with pytest.raises(ValueError, match="target_schedule"):
        env.reset(options={"target_schedule": [(4.0, 5.0)]})
    with pytest.raises(ValueError, match="target_schedule"):
        env.reset(options={"target_schedule": []})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"speed": 4.0})
    with pytest.raises(ValueError, match="apex_speed"):
        env.reset(options={"apex_speed": -1.0})
    _obs, _r, _t, _tr, info = env.step(np.array([2.0, 0.0]))  # clipped to the bounds
    assert info["action_clipped"] and info["touchdown_angle"] == pytest.approx(
        float(env.action_space.high[0]))


def test_failure_terminates_with_the_forfeit():
    env = make()
    env.reset(seed=0, options={"apex_speed": 5.5, "target_schedule": [(5.0, 0.0)]})
    _obs, reward, terminated, _tr, info = env.step(np.radians([74.0, 0.0]))
    assert terminated and info["status"] == "no_touchdown"
    assert reward == info["reward_failure"] == -200.0
    assert math.isnan(info["velocity_error"])


def test_render_from_above_and_side():
    env = make(render_mode="rgb_array")
    env.reset(seed=0)
    img0 = env.render()
    env.step(np.radians([68.0, 10.0]))
    img1 = env.render()
    assert img0.shape == img1.shape == (320, 640, 3) and img1.dtype == np.uint8
    assert not np.array_equal(img0, img1)


def test_is_success_every_stride_within_tolerance():
    """is_success: True while every stride's velocity error stays within
    success_tolerance of the target; a stride outside it or a failure ends it for the
    episode."""
    from slip_gym import agents

    env = make(max_episode_steps=10)
    agent = agents.make("deadbeat_3d", params=env.unwrapped.slip_params)
    obs, _ = env.reset(seed=0, options={"target_schedule": [(4.5, 0.02)]})
    truncated = False
    while not truncated:
        obs, _, terminated, truncated, info = env.step(agent.predict(obs)[0])
        assert not terminated and info["is_success"] is True
        assert info["velocity_error"] / info["target_speed"] <= 0.02
    env.reset(seed=0, options={"apex_speed": 4.5, "target_schedule": [(4.5, 0.0)]})
    _, _, _, _, info = env.step(np.radians([62.0, 15.0]))  # far from holding the target
    assert info["velocity_error"] / info["target_speed"] > 0.02 and info["is_success"] is False
    obs, _, _, _, info = env.step(agent.predict(obs)[0])
    assert info["is_success"] is False  # sticks once lost
    env.reset(seed=0, options={"apex_speed": 5.5, "target_schedule": [(5.0, 0.0)]})
    assert env.step(np.radians([74.0, 0.0]))[4]["is_success"] is False  # a failure
    with pytest.raises(ValueError, match="success_tolerance"):
        make(success_tolerance=math.nan)


def test_registration_and_render_rate():
    """A reward threshold as the planar env's; one frame per stride at the stride rate of
    the straight gait, which is the planar gait (psi = 0)."""
    spec = gym.spec(ENV_ID)
    assert spec.reward_threshold == gym.spec("slip_gym/SlipReturnMap-v0").reward_threshold
    env = make()
    planar = gym.make("slip_gym/SlipReturnMap-v0")
    assert env.unwrapped.metadata["render_fps"] == pytest.approx(
        planar.unwrapped.metadata["render_fps"])
    assert 0.5 < env.unwrapped.metadata["render_fps"] < 5.0
