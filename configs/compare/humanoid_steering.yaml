# Every steering agent on HumanoidSteer-v0: the G1 in MuJoCo turning while it runs, each
# stride placed by an agent of the spatial template of the SLIP set g1_steer (the names
# build their algorithm's agent for that template: deadbeat -> deadbeat_3d, ...; ppo and
# inverse_net train on the template, about 2 and 8 minutes on 2 cores, unless cached in
# artifacts/). The same episodes for every agent: 5 evaluation seeds as strata, 5
# episodes in each (the fewest a 95 % interval is reported from), 30 strides; a target is
# a (speed, heading change per stride) pair held for 6 strides. One stride costs about
# 0.2-0.3 s of CPU: 3750 strides in all, about 10 minutes on 2 cores.
env_id: slip_gym/HumanoidSteer-v0
params: g1_steer
agents:
  deadbeat: {}
  lookup_table: {}
  inverse_net: {}
  raibert: {}
  ppo: {}
seeds: 5
episodes: 5
strides: 30
target_hold: 6
target_band: [0.7, 1.05]              # m/s, inside the set's target band (0.6-1.1 m/s)
target_heading_band_deg: [-8.0, 8.0]  # deg of turn per stride (about 0.45 rad/s at 1 m/s)
start_speed_range: [0.8, 1.0]
settle_tolerance: 0.1
backend: process
workers: 2
artifacts: artifacts
