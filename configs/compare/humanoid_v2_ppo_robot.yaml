# PPO trained on the template against the same PPO fine-tuned on the robot, on
# HumanoidRun-v2 with the episodes of configs/compare/humanoid.yaml (5 seeds x 5 episodes x
# 30 strides per agent and training seed), beside deadbeat and inverse_net. deadbeat,
# inverse_net and ppo are humanoid.yaml's agents (each name builds its algorithm's agent for
# v2's energy template, the trained ones on the template; cached in artifacts/). The runner
# cannot fine-tune, so the robot-trained PPO is three saved agents, one per training seed,
# compared as one agent's training seeds (tools/paired_by_train_seed.py: seed by seed):
#   slip-gym train ppo_energy --params g1_v2 --out artifacts/g1_v2/ppo  # the weights `ppo` builds
#   for s in 0 1 2; do
#     slip-gym train ppo --env slip_gym/HumanoidRun-v2 --config configs/agents/ppo_energy_robot.yaml \
#       --seed $s --init artifacts/g1_v2/ppo --out artifacts/g1_v2/ppo_robot_s$s
#   done
#   slip-gym compare --config humanoid_v2_ppo_robot --workers 1
env_id: slip_gym/HumanoidRun-v2
params: g1_v2
agents:
  deadbeat: {}
  inverse_net: {}
  ppo: {}
  ppo_robot:
    kind: ppo
    directories: [artifacts/g1_v2/ppo_robot_s0, artifacts/g1_v2/ppo_robot_s1,
                  artifacts/g1_v2/ppo_robot_s2]
seeds: 5
episodes: 5
strides: 30
target_hold: 10
target_band: [0.6, 1.4]        # m/s, as configs/compare/humanoid.yaml
start_speed_range: [0.8, 1.2]
settle_tolerance: 0.1
backend: process
workers: 1
artifacts: artifacts
