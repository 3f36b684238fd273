# All agents on HumanoidRun-v1 (the G1 in MuJoCo under the momentum-aware whole-body QP),
# the comparison docs/results.md reports for v1; each built or trained on v1's G1
# template (configs/slip/g1_v1.yaml, --params g1_v1). One stride costs about 0.35 s of
# simulation; 5 seeds x 5 episodes x 30 strides per agent:
# 5 evaluation seeds as strata, 5 episodes in each, the fewest a 95 % interval is
# reported from (MIN_SAMPLES_PER_STRATUM).
env_id: slip_gym/HumanoidRun-v1
params: g1_v1
agents:
  deadbeat: {config: configs/agents/deadbeat_g1.yaml}
  lookup_table: {config: configs/agents/lookup_table_g1.yaml}
  inverse_net: {config: configs/agents/inverse_net_g1.yaml}
  raibert: {config: configs/agents/raibert_g1.yaml}
  ppo: {config: configs/agents/ppo_g1.yaml}     # trained on the template (about 4.5 min)
seeds: 5
episodes: 5
strides: 30
target_hold: 10
target_band: [0.8, 1.05]       # m/s, inside the template's fixed points (0.53-1.20 m/s)
start_speed_range: [0.85, 0.95]
settle_tolerance: 0.1
backend: process
workers: 2
artifacts: artifacts
