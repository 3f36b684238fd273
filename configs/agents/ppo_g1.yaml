# G1 templates (configs/slip/g1_v1.yaml for HumanoidRun-v1, g1.yaml for v0): train with
# --params g1_v1 (or g1); bounds come from that set.
# PPO on slip_gym/SlipReturnMap-v0 (agents/ppo.py, stable-baselines3 names).
# Observation scaled to about [-1, 1] and action in [-1, 1] by a fixed affine map (no VecNormalize).
total_timesteps: 499712  # 244 rollouts of 2048 steps, as for the human runner (about 4.5 min on one core)
n_envs: 8
learning_rate: 3.0e-4
n_steps: 256          # per environment and rollout: 2048 steps per update
batch_size: 256
n_epochs: 10
gamma: 0.0            # each stride's reward depends on its own action only (a contextual bandit)
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
log_std_init: -1.0    # initial std 0.37 in [-1, 1] action units (2.2 degrees)
net_arch: [64, 64]
eval_freq: 20000      # environment steps between evaluations
eval_episodes: 5
eval_pairs: 1000
checkpoint_freq: 20000
env_kwargs:
  failure_penalty: 0.05  # per forfeited stride; the env default (1.0) makes a failure worth -200
seed: 0
torch_threads: 1
