# Every steering agent on SlipReturnMap3D-v0 (human runner): the same episodes for all,
# 5 seeds x 10 episodes x 30 strides. A target is a (speed, heading change per stride) pair
# held for 5 strides. Training is part of the run (inverse_net_3d about 1 min, ppo_3d about
# 2 min on 2 cores) unless the agents are cached in artifacts/.
env_id: slip_gym/SlipReturnMap3D-v0
params: human
agents:
  deadbeat_3d: {}
  lookup_table_3d: {}
  inverse_net_3d: {}
  ppo_3d:
    overrides:
      total_timesteps: 100352   # 49 rollouts of 2048 steps, to keep the run within minutes
  raibert_3d: {}
seeds: 5
episodes: 10
strides: 30
target_hold: 5
target_band: [4.0, 4.9]             # m/s
target_heading_band_deg: [-6.0, 6.0] # deg of turn per stride
start_speed_range: [4.2, 4.8]       # m/s
settle_tolerance: 0.02
latency_queries: 1000
backend: process
workers: 2
artifacts: artifacts
