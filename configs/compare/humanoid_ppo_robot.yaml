# PPO trained on the template against the same PPO fine-tuned on the robot, on
# HumanoidRun-v0 with the episodes of configs/compare/humanoid_v1.yaml (a superset: 3 seeds
# x 4 episodes x 30 strides per agent; seeds 0-1, episodes 0-1 are humanoid_v1.yaml's).
# The runner cannot rebuild a fine-tuned agent from a config, so both are saved agents:
#   slip-gym train ppo --params g1 --config configs/agents/ppo_g1.yaml --out artifacts/g1/ppo
#   slip-gym train ppo --params g1 --config configs/agents/ppo_g1_robot.yaml \
#     --init artifacts/g1/ppo --out artifacts/g1/ppo_robot
env_id: slip_gym/HumanoidRun-v0
params: g1
agents:
  ppo: {kind: ppo, directory: artifacts/g1/ppo}
  ppo_robot: {kind: ppo, directory: artifacts/g1/ppo_robot}
seeds: 3
episodes: 4
strides: 30
target_hold: 10
target_band: [0.8, 1.05]       # m/s, as configs/compare/humanoid_v1.yaml
start_speed_range: [0.85, 0.95]
settle_tolerance: 0.1
backend: process
workers: 2
artifacts: artifacts
