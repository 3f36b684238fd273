"""RL Baselines3 Zoo trains PPO on SlipReturnMap-v0 from the shipped hyperparams/ppo.yml
(51 200 of its 499 712 steps, a few minutes)."""

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
ENV = "slip_gym/SlipReturnMap-v0"


@pytest.mark.slow
def test_rl_zoo_trains_ppo_from_the_shipped_file(tmp_path):
    pytest.importorskip("rl_zoo3")
    from gymnasium.wrappers import RescaleAction
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import slip_gym  # noqa: F401

    steps = 51200
    subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV,
         "--gym-packages", "slip_gym", "--conf-file", str(ROOT / "hyperparams" / "ppo.yml"),
         "-n", str(steps), "-f", str(tmp_path), "--eval-freq", "-1", "--seed", "0"],
        check=True, capture_output=True, text=True, timeout=900, cwd=tmp_path)
    run = tmp_path / "ppo" / "slip_gym-SlipReturnMap-v0_1"
    model = PPO.load(run / "slip_gym-SlipReturnMap-v0.zip", device="cpu")
    assert model.num_timesteps == steps and model.gamma == 0.0
    used = (run / "slip_gym-SlipReturnMap-v0" / "config.yml").read_text()
    assert "gymnasium.wrappers.RescaleAction" in used and "failure_penalty" in used

    def make():
        return RescaleAction(gym.make(ENV, failure_penalty=0.05, max_episode_steps=30),
                             -1.0, 1.0)

    env = VecNormalize.load(str(run / "slip_gym-SlipReturnMap-v0" / "vecnormalize.pkl"),
                            DummyVecEnv([make]))
    env.training, env.norm_reward = False, False
    env.seed(123)
    _, lengths = evaluate_policy(model, env, n_eval_episodes=20, return_episode_rewards=True)

    class Uniform:  # the same episodes with uniformly random angles
        rng = np.random.default_rng(0)

        def predict(self, obs, state=None, episode_start=None, deterministic=False):
            return self.rng.uniform(-1, 1, (len(obs), 1)), state

    env.seed(123)
    _, random_lengths = evaluate_policy(Uniform(), env, n_eval_episodes=20,
                                        return_episode_rewards=True)
    # it learned: measured 30 of 30 strides in every episode, random angles 4.9
    assert np.mean(lengths) >= 25, lengths
    assert np.mean(lengths) >= 2 * np.mean(random_lengths), (lengths, random_lengths)
