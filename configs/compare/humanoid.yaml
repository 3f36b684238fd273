# All agents on HumanoidRun-v2, the recommended humanoid (the G1 in MuJoCo under the
# momentum-aware whole-body QP, changing speed at constant apex height). Each name builds
# its algorithm's agent for v2's energy-regulating template (deadbeat -> deadbeat_energy,
# configs/agents/<agent>_energy.yaml) on the SLIP set g1_v2; ppo and inverse_net train on
# the template. One stride costs about 0.6 s of CPU; 5 seeds x 5 episodes x 30 strides per
# agent: 5 evaluation seeds as strata, 5 episodes in each, the fewest a 95 % interval is
# reported from (MIN_SAMPLES_PER_STRATUM). configs/compare/humanoid_v1.yaml runs v1.
# On a Ray cluster: backend: ray with ray_address: HEAD:PORT here, or
# `slip-gym compare --config humanoid --backend ray --address HEAD:PORT`; the jobs spread
# over the nodes and summary.csv is the process pool's (docs/guide.md, "On a Ray cluster").
env_id: slip_gym/HumanoidRun-v2
params: g1_v2
agents:
  deadbeat: {}
  lookup_table: {}
  inverse_net: {}
  raibert: {}
  ppo: {}
seeds: 5
episodes: 5
strides: 30
target_hold: 10
target_band: [0.6, 1.4]        # m/s, inside the set's target band (0.5-1.5 m/s)
start_speed_range: [0.8, 1.2]
settle_tolerance: 0.1
backend: process
workers: 2
artifacts: artifacts
