"""The failure penalty counts against the episode limit in force; a backward stride ends
the episode on the robot as on the template; the humanoid env refuses to be copied."""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym.envs.slip_return_map_v0 import SlipReturnMapEnv

DEG = math.pi / 180.0


def _fail_at_second_stride(env):
    """Stride 1 ok (3.0 m/s, 74 deg), stride 2 backward (62 deg at about 2.98 m/s)."""
    env.reset(seed=0, options={"apex_speed": 3.0, "target_schedule": [3.0]})
    _, _, terminated, _, info = env.step(np.array([74 * DEG], np.float32))
    assert info["status"] == "ok" and not terminated
    _, reward, terminated, _, info = env.step(np.array([62 * DEG], np.float32))
    assert info["status"] == "backward" and terminated
    return reward, info


@pytest.mark.parametrize("limit", [10, 1000])
def test_failure_penalty_uses_the_limit_of_gym_make(limit):
    """gym.make(..., max_episode_steps=N): a failure at stride 2 forfeits N - 1 strides;
    the same id still builds its batched vector env through make_vec."""
    env = gym.make("slip_gym/SlipReturnMap-v0", max_episode_steps=limit)
    assert env.unwrapped.episode_horizon == limit
    reward, info = _fail_at_second_stride(env)
    assert info["reward_failure"] == -(limit - 1)
    assert reward == info["reward_failure"]
    vec = gym.make_vec("slip_gym/SlipReturnMap-v0", num_envs=2,
                       vectorization_mode="vector_entry_point", max_episode_steps=limit)
    assert type(vec).__name__ == "SlipReturnMapVectorEnv"
    assert vec.unwrapped._env.episode_horizon == limit
    assert gym.make_vec("slip_gym/SlipReturnMap-v0", num_envs=2).max_episode_steps == 200


def test_failure_penalty_of_the_registered_limit_and_of_the_constructor():
    reward, _ = _fail_at_second_stride(gym.make("slip_gym/SlipReturnMap-v0"))
    assert reward == -199
    reward, _ = _fail_at_second_stride(SlipReturnMapEnv(max_episode_steps=7))
    assert reward == -6
    reward, _ = _fail_at_second_stride(SlipReturnMapEnv())
    assert reward == -199
    with pytest.raises(ValueError, match="max_episode_steps"):
        SlipReturnMapEnv(max_episode_steps=0)


def test_the_limit_survives_a_remake_from_the_spec():
    env = gym.make("slip_gym/SlipReturnMap-v0", max_episode_steps=12)
    again = gym.make(env.spec)
    assert again.unwrapped.episode_horizon == 12
    env = gym.make("slip_gym/SlipReturnMap3D-v0", max_episode_steps=12)
    assert gym.make(env.spec).unwrapped.episode_horizon == 12


def test_shared_rules():
    from slip_gym.envs.stride_task import forfeited_strides, stride_status

    assert stride_status("ok", -0.371) == "backward"
    assert stride_status("ok", 0.0) == "ok"
    assert stride_status("fall_trunk_tilt", -1.0) == "fall_trunk_tilt"
    assert forfeited_strides(10, 1) == 9 and forfeited_strides(10, 12) == 1


def test_score_stride_terms_end_and_success():
    """The one scoring of a stride: -e on a success, the forfeited strides' penalty on a
    failure (at least one, on the horizon's last stride and past it), the reward their
    sum, the end on a failure, and is_success while every stride is within the
    tolerance (inclusive), lost for good once not."""
    from slip_gym.envs.stride_task import score_stride

    assert score_stride(True, 0.01, 3, 10, 1.0, 0.02, True) == (-0.01, 0.0, -0.01, False, True)
    assert score_stride(True, 0.02, 3, 10, 1.0, 0.02, True)[4] is True
    assert score_stride(True, 0.03, 3, 10, 1.0, 0.02, True)[4] is False
    assert score_stride(True, 0.0, 3, 10, 1.0, 0.02, False)[4] is False
    assert score_stride(False, math.nan, 3, 10, 0.5, 0.02, True) == (0.0, -3.5, -3.5, True,
                                                                      False)
    assert score_stride(False, math.nan, 9, 10, 2.0, 0.02, True)[:3] == (0.0, -2.0, -2.0)
    assert score_stride(False, math.nan, 12, 10, 2.0, 0.02, True)[:3] == (0.0, -2.0, -2.0)
    assert score_stride(False, 0.0, 0, 1, 1.0, 1.0, True) == (0.0, -1.0, -1.0, True, False)


@pytest.mark.parametrize(("env_id", "agent", "slip"), [
    ("slip_gym/SlipReturnMap-v0", "deadbeat", "human"),
    ("slip_gym/SlipReturnMap3D-v0", "deadbeat_3d", "human"),
    ("slip_gym/SlipReturnMapEnergy-v0", "deadbeat_energy", "g1_energy")])
def test_every_template_env_scores_its_strides_with_score_stride(env_id, agent, slip):
    """Short episodes, every other one placed by deadbeat, the rest by random actions
    (failures, strides off the target, strides at the limit): each stride's reward
    terms, reward, end and is_success are score_stride's of its status and relative
    error, its strides before, the limit in force and the default tolerance."""
    from slip_gym import agents
    from slip_gym.envs.stride_task import score_stride

    limit = 4
    env = gym.make(env_id, max_episode_steps=limit, failure_penalty=0.7)
    tol = env.unwrapped.success_tolerance
    placer = agents.make(agent, slip=slip)
    env.action_space.seed(5)
    seen = {"failed": 0, "success": 0, "no success": 0}
    for episode in range(12):
        obs, _ = env.reset(seed=episode)
        succeeded, done, n = True, False, 0
        while not done:
            action = (placer.predict(obs, deterministic=True)[0] if episode % 2 == 0
                      else env.action_space.sample())
            obs, reward, terminated, truncated, info = env.step(action)
            ok = info["status"] == "ok"
            error = (info["velocity_error"] / info["target_speed"] if "velocity_error" in info
                     else info["tracking_error"])
            expected = score_stride(ok, error, n, limit, 0.7, tol, succeeded)
            assert (info["reward_tracking"], info["reward_failure"], reward, terminated,
                    info["is_success"]) == expected, (episode, n, info["status"])
            assert type(info["is_success"]) is bool
            succeeded, n, done = expected[4], n + 1, terminated or truncated
            seen["failed"] += not ok
        seen["success" if succeeded else "no success"] += 1
    assert min(seen.values()) > 0, seen


def test_every_registered_env_has_the_reward_threshold_of_its_success_tolerance():
    """reward_threshold = -success_tolerance * max_episode_steps on every slip_gym id:
    the least an episode of the registered length returns when it ends a success."""
    ids = sorted(i for i in gym.registry if i.startswith("slip_gym/"))
    assert len(ids) == 8, ids
    for env_id in ids:
        spec = gym.spec(env_id)
        env = gym.make(env_id)
        tol = env.unwrapped.success_tolerance
        assert tol > 0.0, env_id
        assert spec.reward_threshold == pytest.approx(-tol * spec.max_episode_steps), env_id
        env.close()


def test_humanoid_takes_the_limit_of_gym_make_without_a_reset():
    assert gym.make("slip_gym/HumanoidRun-v0").unwrapped.episode_horizon == 60
    assert gym.make("slip_gym/HumanoidRun-v0",
                    max_episode_steps=7).unwrapped.episode_horizon == 7


def test_humanoid_backward_stride_ends_the_episode():
    """reset(seed=0), then the lowest angle twice: the second stride goes backward
    (about 2 s reset + 2 strides)."""
    env = gym.make("slip_gym/HumanoidRun-v0", max_episode_steps=7)
    obs, _ = env.reset(seed=0)
    low = env.action_space.low
    infos, rewards, ended = [], [], False
    for _ in range(2):
        obs, reward, terminated, _, info = env.step(low)
        infos.append(info)
        rewards.append(reward)
        if terminated:
            ended = True
            break
    assert ended, [i["status"] for i in infos]
    last = infos[-1]
    assert last["next_apex_speed"] < 0.0
    assert last["status"] == "backward"
    assert last["reward_failure"] == -(7 - (len(infos) - 1))
    # the observation repeats the last apex speed: a backward stride has no next apex
    assert obs[0] > 0.0


def test_humanoid_env_refuses_pickle_and_deepcopy():
    env = gym.make("slip_gym/HumanoidRun-v0").unwrapped
    for attempt in (lambda: pickle.dumps(env), lambda: copy.deepcopy(env)):
        with pytest.raises(TypeError, match="cannot be pickled or deep-copied"):
            attempt()


@pytest.mark.parametrize("limit", [None, 10, 1000])
def test_steering_env_failure_penalty_uses_the_limit_in_force(limit):
    """With no azimuth the spatial stride is the planar one: 3.0 m/s at 74 deg, then
    62 deg goes backward at stride 2, forfeiting H - 1 strides."""
    from slip_gym.envs.slip_return_map_3d_v0 import SlipReturnMap3DEnv

    kwargs = {} if limit is None else {"max_episode_steps": limit}
    env = gym.make("slip_gym/SlipReturnMap3D-v0", **kwargs)
    horizon = 200 if limit is None else limit
    assert env.unwrapped.episode_horizon == horizon
    env.reset(seed=0, options={"apex_speed": 3.0, "target_schedule": [(3.0, 0.0)]})
    _, _, terminated, _, info = env.step(np.array([74 * DEG, 0.0], np.float32))
    assert info["status"] == "ok" and not terminated
    _, reward, terminated, _, info = env.step(np.array([62 * DEG, 0.0], np.float32))
    assert terminated and info["status"] == "backward"
    assert reward == info["reward_failure"] == -(horizon - 1)
    assert SlipReturnMap3DEnv(max_episode_steps=7).episode_horizon == 7
    with pytest.raises(ValueError, match="max_episode_steps"):
        SlipReturnMap3DEnv(max_episode_steps=0)


def test_humanoid_v1_takes_the_limit_and_refuses_pickle():
    env = gym.make("slip_gym/HumanoidRun-v1", max_episode_steps=9).unwrapped
    assert env.episode_horizon == 9
    for attempt in (lambda: pickle.dumps(env), lambda: copy.deepcopy(env)):
        with pytest.raises(TypeError, match="HumanoidRunEnv cannot be pickled"):
            attempt()
    with pytest.raises(ValueError, match="options"):
        env.reset(seed=0, options={"other": 1})
    with pytest.raises(ValueError, match="pushes"):
        env.reset(seed=0, options={"pushes": "strong"})


def test_template_envs_share_one_constructor():
    """The SLIP template envs take the task options through one constructor: the same
    names and defaults, each its own ``reachable_samples`` default and minimum, its
    ``render_fps`` the stride rate (the energy env's at the policy's energy), the 3D
    env's azimuth bound and the energy env's policy before the bounds."""
    from slip_gym.envs.slip_return_map_3d_v0 import SlipReturnMap3DEnv
    from slip_gym.envs.slip_return_map_energy_v0 import SlipReturnMapEnergyEnv
    from slip_gym.envs.stride_task import TemplateStrideEnv, stride_rate

    planar, spatial = SlipReturnMapEnv(), SlipReturnMap3DEnv("human", None, None, 0.2)
    energy = SlipReturnMapEnergyEnv("g1_energy", 0.68, 0.05, 1.35)
    for env in (planar, spatial, energy):
        assert isinstance(env, TemplateStrideEnv)
        assert env.target_hold_strides == 5 and env.failure_penalty == 1.0
        assert env.success_tolerance == 0.02 and env.episode_horizon == 200
    assert (energy.policy.apex_height, energy.policy.speed_step) == (0.68, 0.05)
    assert energy.config.angle_min == 1.35
    v_mid = 0.5 * (energy.config.speed_min + energy.config.speed_max)
    steady = dataclasses.replace(energy.slip_params,
                                 energy=energy.policy.energy_at(v_mid, energy.slip_params))
    assert energy.metadata["render_fps"] == stride_rate(
        steady, energy.config, energy._angle_lo, energy._angle_hi)
    with pytest.raises(TypeError, match="reachable_samples"):
        SlipReturnMapEnergyEnv(reachable_samples=9)
    assert (planar.reachable_samples, spatial.reachable_samples) == (9, 32)
    assert spatial.config.azimuth_max == 0.2 and spatial.action_space.high[1] == np.float32(0.2)
    for env in (planar, spatial):
        lo, hi = float(env.action_space.low[0]), float(env.action_space.high[0])
        assert env.metadata["render_fps"] == stride_rate(env.slip_params, env.config, lo, hi)
    assert SlipReturnMapEnv(reachable_samples=None).reachable_samples == 9
    with pytest.raises(ValueError, match="reachable_samples must be an int >= 2"):
        SlipReturnMapEnv(reachable_samples=1)
    assert SlipReturnMap3DEnv(reachable_samples=1).reachable_samples == 1
    with pytest.raises(TypeError, match="target_hold"):
        SlipReturnMap3DEnv(target_hold=3)


def test_step_reward_is_the_sum_of_its_terms_listed_last():
    from slip_gym.envs.slip_return_map_3d_v0 import SlipReturnMap3DEnv
    from slip_gym.envs.slip_return_map_energy_v0 import SlipReturnMapEnergyEnv

    for env in (SlipReturnMapEnv(), SlipReturnMap3DEnv(), SlipReturnMapEnergyEnv()):
        env.reset(seed=3)
        env.action_space.seed(3)
        for _ in range(5):
            _, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert list(info)[-3:] == ["reward_tracking", "reward_failure", "is_success"]
            assert reward == info["reward_tracking"] + info["reward_failure"]
            assert terminated == (info["status"] != "ok") and not truncated
            if terminated:
                break


@pytest.mark.parametrize("env_id", ["slip_gym/SlipReturnMap-v0", "slip_gym/SlipReturnMap3D-v0",
                                    "slip_gym/SlipReturnMapEnergy-v0"])
def test_an_angle_bound_of_90_deg_is_a_valid_action(env_id):
    """float32 rounds pi/2 up: the action space's bound must not, or an action at it (or
    clipped to it) is outside (0, pi/2] and the stride fails as invalid_state."""
    from slip_gym.envs.stride_task import float32_angle_max

    assert float(float32_angle_max(math.pi / 2)) <= math.pi / 2
    assert float32_angle_max(math.pi / 2) == np.nextafter(np.float32(math.pi / 2), np.float32(0))
    assert float32_angle_max(math.radians(89)) == np.float32(math.radians(89))
    env = gym.make(env_id, angle_max=math.pi / 2)
    high = env.action_space.high.copy()
    assert float(high[0]) <= math.pi / 2
    for action in (high, high + np.float32(0.5)):
        env.reset(seed=0, options={"apex_speed": 1.0})
        _, _, _, _, info = env.step(action)
        assert info["status"] != "invalid_state"
        assert info["touchdown_angle"] <= math.pi / 2
