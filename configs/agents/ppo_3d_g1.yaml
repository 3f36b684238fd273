# PPO on slip_gym/SlipReturnMap3D-v0 (agents/ppo.py, stable-baselines3 names) for the G1 steering
# set (configs/slip/g1_steer.yaml, which names this file for ppo_3d). As ppo_3d.yaml but for
# the steps and the training targets. At the G1's speeds a uniformly drawn action turns the
# runner by up to some 45 deg a stride; the training env draws only targets within the set's
# 12 deg (target_heading_max), the turns the agent is built for and judged on. Heading error
# median / p95 on 2000 held-out targets (slip-gym train): ppo_3d.yaml as it is 1.3 / 7.2 deg,
# with 499 712 steps 1.0 / 6.1 deg, and with the limit too (this file) 0.50 / 1.9 deg.
total_timesteps: 499712  # 244 rollouts of 2048 steps, as ppo_g1.yaml
n_envs: 8
learning_rate: 3.0e-4
n_steps: 256
batch_size: 256
n_epochs: 10
gamma: 0.0            # each stride's reward depends on its own action only (a contextual bandit)
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
log_std_init: -1.0
net_arch: [64, 64]
eval_freq: 50000
eval_episodes: 0
eval_pairs: 1000
checkpoint_freq: 50000
env_kwargs:
  failure_penalty: 0.05
  target_heading_max: 0.20943951023931956  # rad, 12 deg: the set's heading_max_deg
seed: 0
torch_threads: 1
