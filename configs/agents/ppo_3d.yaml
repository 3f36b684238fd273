# PPO on slip_gym/SlipReturnMap3D-v0 (agents/ppo.py, stable-baselines3 names).
# Observation scaled to about [-1, 1], action in [-1, 1]^2 mapped onto the action box.
total_timesteps: 200704  # 98 rollouts of 2048 steps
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
seed: 0
torch_threads: 1
