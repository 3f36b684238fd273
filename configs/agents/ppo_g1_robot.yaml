# PPO on the robot: slip_gym/HumanoidRun-v0 (the G1 in MuJoCo under the Placo running
# controller, one step = one stride, about 0.3 s of CPU), agents/ppo.py. Train with
# --params g1; bounds, start speeds and targets come from configs/slip/g1.yaml (the env
# draws starts and targets in that set's target band), so nothing here names a speed.
#   fine-tune:    slip-gym train ppo --params g1 --config configs/agents/ppo_g1_robot.yaml \
#                   --init DIR_OF_A_PPO_TRAINED_WITH_ppo_g1.yaml --out DIR
#   from scratch: the same without --init
env_id: slip_gym/HumanoidRun-v0
vec_env: dummy         # subproc: one process per env (only worth it with free cores)
total_timesteps: 2048  # strides: 16 rollouts of 128
n_envs: 1
learning_rate: 1.0e-4  # a third of the template's: a few thousand noisy strides refine, not relearn
n_steps: 128           # strides per rollout (about 70 s on one core with the resets after falls)
batch_size: 64
n_epochs: 5
gamma: 0.0             # each stride's reward depends on its own action only, as on the template
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
log_std_init: -2.0     # from scratch: std 0.14 in [-1, 1] action units
init_log_std: -2.0     # fine-tuning restarts the exploration at std 0.14 units (0.5 deg)
net_arch: [64, 64]     # must equal the --init agent's
eval_freq: 1024        # strides between evaluations (template pairs + EvalCallback on the robot)
eval_episodes: 1       # one robot episode, deterministic (at most 60 strides, about 30 s)
eval_pairs: 1000
checkpoint_freq: 256
env_kwargs:
  failure_penalty: 0.05  # per forfeited stride, as on the template: a fall at stride 10 costs 2.5
seed: 0
torch_threads: 1
