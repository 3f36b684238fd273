name: humanoid_v2_ppo_robot
env_id: slip_gym/HumanoidRun-v2
env_kwargs: {}
params: g1_v2
agents:
  deadbeat:
    kind: deadbeat_energy
    config: null
    overrides: {}
  inverse_net:
    kind: inverse_net_energy
    config: null
    overrides: {}
  ppo:
    kind: ppo_energy
    config: null
    overrides: {}
  ppo_robot:
    kind: ppo_energy
    config: null
    overrides: {}
    directories:
    - artifacts/g1_v2/ppo_robot_s0
    - artifacts/g1_v2/ppo_robot_s1
    - artifacts/g1_v2/ppo_robot_s2
variants:
- name: nominal
  scale: {}
  obs_noise_std: 0.0
seeds: 5
train_seeds: 1
seed_base: 1000
episodes: 5
strides: 30
target_hold: 10
target_band:
- 0.6
- 1.4
start_speed_range:
- 0.8
- 1.2
target_heading_band_deg:
- -5.0
- 5.0
settle_tolerance: 0.1
latency_queries: 2000
bootstrap_reps: 2000
backend: process
workers: 1
ray_address: null
artifacts: artifacts
tensorboard: true
stride_scalars: true
trust_old_format: false
