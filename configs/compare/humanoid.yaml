# All agents on HumanoidRun-v0 (the G1 in MuJoCo under the Placo running controller),
# each built or trained on the G1 template (configs/slip/g1.yaml, --params g1). One
# stride costs about 0.35 s of simulation at a real-time factor near 1 on one core, so
# this is small: 2 seeds x 2 episodes x 30 strides per agent (about 1 min per agent
# and seed on one core, plus the robot's 2-3 s model build per episode).
env_id: slip_gym/HumanoidRun-v0
params: g1
agents:
  deadbeat: {config: configs/agents/deadbeat_g1.yaml}
  lookup_table: {config: configs/agents/lookup_table_g1.yaml}
  inverse_net: {config: configs/agents/inverse_net_g1.yaml}
  raibert: {config: configs/agents/raibert_g1.yaml}
  ppo: {config: configs/agents/ppo_g1.yaml}     # trained on the template (about 4.5 min)
seeds: 2
episodes: 2
strides: 30
target_hold: 10
target_band: [0.8, 1.05]       # m/s, inside the template's fixed points (0.52-1.19 m/s)
start_speed_range: [0.85, 0.95]
settle_tolerance: 0.1
backend: process
workers: 2
artifacts: artifacts
