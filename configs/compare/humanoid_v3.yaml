# All agents on HumanoidRun-v3, the recommended humanoid (the G1 in MuJoCo under the
# momentum-aware whole-body QP, running up to Froude number 1). Each name builds its
# algorithm's agent for v3's energy-regulating template (deadbeat -> deadbeat_energy,
# configs/agents/<agent>_energy.yaml) on the SLIP set g1_v3; ppo and inverse_net train on
# the template. 5 seeds x 5 episodes x 30 strides per agent: 5 evaluation seeds as
# strata, 5 episodes in each, the fewest a 95 % interval is reported from
# (MIN_SAMPLES_PER_STRATUM). configs/compare/humanoid.yaml runs v2 (0.5-1.5 m/s).
env_id: slip_gym/HumanoidRun-v3
params: g1_v3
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
target_band: [0.6, 2.5]        # m/s, inside the set's target band (0.5-2.6 m/s)
start_speed_range: [0.8, 2.2]
settle_tolerance: 0.1
backend: process
workers: 2
artifacts: artifacts
