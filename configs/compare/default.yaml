# All five agents on SlipReturnMap-v0 (human runner), 10 evaluation seeds x 20 episodes x
# 30 strides; inverse_net and ppo trained with 3 seeds each (every copy evaluated).
env_id: slip_gym/SlipReturnMap-v0
params: human
agents:
  deadbeat: {}
  lookup_table: {}
  inverse_net: {}
  ppo: {}
  raibert: {}
seeds: 10
train_seeds: 3
episodes: 20
strides: 30
target_hold: 5
target_band: [3.8, 5.1]       # m/s, targets drawn uniformly
start_speed_range: [4.0, 5.0] # m/s, first apex of each episode
settle_tolerance: 0.02        # within 2 % of the target counts as settled
backend: process
workers: 2
artifacts: artifacts
