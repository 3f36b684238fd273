"""stable-baselines3 ``evaluate_policy`` drives every agent in SlipReturnMap-v0."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy

import slip_gym  # noqa: F401
from slip_gym import agents
from slip_gym.agents.base import ParamsMismatchError
from slip_gym.agents.dataset import DatasetConfig, generate_dataset
from slip_gym.config import load_slip_config

HUMAN = load_slip_config("human").params


def _agent(name, tmp_path):
    if name == "inverse_net":
        a = agents.make(name, max_epochs=3, max_train_seconds=10.0)
        a.train(generate_dataset(HUMAN, DatasetConfig(n_valid=5000, chunk=4096),
                                 progress=False), progress=False)
        return a
    if name == "ppo":
        a = agents.make(name, total_timesteps=128, n_envs=2, n_steps=64, batch_size=64,
                        n_epochs=1, eval_pairs=20, eval_episodes=1)
        a.train(tmp_path, progress=False)
        return a
    if name == "lookup_table":
        return agents.make(name, n_speed=10, n_target=10)
    return agents.make(name)


@pytest.mark.parametrize("name", sorted(agents.PLANAR_AGENTS))
def test_evaluate_policy_runs(name, tmp_path):
    """SB3's evaluate_policy scores the episodes the agent's own actions give: its
    returns equal those of a rollout by hand on the same seeds."""
    agent = _agent(name, tmp_path)
    env = gym.make("slip_gym/SlipReturnMap-v0", max_episode_steps=20)
    agent.check_env(env)
    env.reset(seed=0)
    returns, lengths = evaluate_policy(agent, env, n_eval_episodes=2, deterministic=True,
                                       warn=False, return_episode_rewards=True)
    by_hand = gym.make("slip_gym/SlipReturnMap-v0", max_episode_steps=20)
    by_hand.reset(seed=0)
    expected, strides = [], []
    for _ in range(2):
        obs, _ = by_hand.reset()
        total, n, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = by_hand.step(agent.predict(obs)[0])
            assert reward == info["reward_tracking"] + info["reward_failure"]
            total, n, done = total + reward, n + 1, terminated or truncated
        expected.append(total)
        strides.append(n)
    assert lengths == strides
    # evaluate_policy sums the vectorised env's float32 rewards
    np.testing.assert_allclose(returns, expected, rtol=1e-6)
    assert max(returns) <= 0.0  # no reward term is positive


@pytest.mark.parametrize("name", ["deadbeat_3d", "lookup_table_3d", "raibert_3d"])
def test_evaluate_policy_runs_steering_agents(name):
    agent = agents.make(name)
    env = gym.make("slip_gym/SlipReturnMap3D-v0", max_episode_steps=20)
    agent.check_env(env)
    env.reset(seed=0)
    mean, std = evaluate_policy(agent, env, n_eval_episodes=2, deterministic=True, warn=False)
    assert np.isfinite(mean) and np.isfinite(std)


def test_deadbeat_tracks_a_feasible_schedule_exactly():
    env = gym.make("slip_gym/SlipReturnMap-v0")
    agent = agents.make("deadbeat")
    obs, _ = env.reset(seed=1, options={"apex_speed": 4.0,
                                         "target_schedule": [4.2, 4.5, 4.5, 4.1, 3.8]})
    for _ in range(5):
        action, _ = agent.predict(obs)
        obs, _, terminated, _, info = env.step(action)
        assert info["status"] == "ok" and not terminated
        # The observation is float32: the angle is exact for the rounded speed.
        assert info["tracking_error"] < 1e-6


def test_env_with_other_params_is_refused():
    env = gym.make("slip_gym/SlipReturnMap-v0", params=HUMAN.replace(mass=70.0))
    with pytest.raises(ParamsMismatchError, match=r"mass=80.*mass=70"):
        agents.make("deadbeat").check_env(env)
