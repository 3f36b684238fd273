# PPO on the robot: slip_gym/HumanoidRun-v2 (the G1 in MuJoCo under the momentum-aware
# whole-body QP, the energy-regulating template of configs/slip/g1_v2.yaml), agents/ppo.py.
# Fine-tunes the template PPO of configs/agents/ppo_energy.yaml (--params g1_v2); bounds,
# start speeds and targets come from g1_v2 (the env draws them in that set's target
# band), so nothing here names a speed. configs/agents/ppo_g1_robot.yaml is v0's.
#   slip-gym train ppo --env slip_gym/HumanoidRun-v2 \
#     --config configs/agents/ppo_energy_robot.yaml --init DIR_OF_THE_TEMPLATE_PPO --out DIR
env_id: slip_gym/HumanoidRun-v2
vec_env: dummy         # subproc: one process per env (only worth it with free cores)
total_timesteps: 2560  # strides: 20 rollouts of 128, about 380 s of CPU (one core, resets included)
n_envs: 1
learning_rate: 1.0e-4  # a third of the template's: a few thousand noisy strides refine, not relearn
n_steps: 128           # strides per rollout
batch_size: 64
n_epochs: 5
gamma: 0.0             # each stride's reward depends on its own action only, as on the template
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
log_std_init: -2.5     # from scratch: std 0.08 in [-1, 1] action units
init_log_std: -2.5     # fine-tuning restarts the exploration at std 0.08 units (0.6 deg over 75-90 deg)
net_arch: [64, 64]     # must equal the --init agent's
eval_freq: 4096        # strides between robot evaluations (beyond the budget: the final one only)
eval_episodes: 1
eval_pairs: 1000
checkpoint_freq: 512
env_kwargs:
  failure_penalty: 0.05  # per forfeited stride, as on the template
seed: 0
torch_threads: 1
