# Agents built for the nominal human runner, evaluated on a perturbed one and with
# noisy apex-speed measurements. Mass variants scale the energy with the mass, so each
# apex speed keeps its apex height.
env_id: slip_gym/SlipReturnMap-v0
params: human
agents:
  deadbeat: {}
  lookup_table: {}
  inverse_net: {}
  ppo: {}
  raibert: {}
variants:
  - {name: nominal}
  - {name: stiffness_x0.9, scale: {stiffness: 0.9}}
  - {name: stiffness_x1.1, scale: {stiffness: 1.1}}
  - {name: mass_x0.9, scale: {mass: 0.9}}
  - {name: mass_x1.1, scale: {mass: 1.1}}
  - {name: speed-noise-0.05, obs_noise_std: 0.05}
  - {name: speed-noise-0.1, obs_noise_std: 0.1}
seeds: 10
episodes: 10
strides: 30
target_hold: 5
target_band: [3.8, 5.1]
start_speed_range: [4.0, 5.0]
settle_tolerance: 0.02
backend: process
workers: 2
artifacts: artifacts
stride_scalars: false
