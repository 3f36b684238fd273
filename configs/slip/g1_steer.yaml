description: >
  Spatial SLIP template of the Unitree G1 running while it steers: the parameters of
  g1_v1.yaml (the same mass, stiffness, rest length and energy, conservative), its
  touchdown angles 78-87 deg and speeds 0.40-1.20 m/s, and a leg azimuth of up to 25 deg.
  The straight fixed points run from 0.40 m/s at 87.0 deg through 0.60 (85.5 deg), 0.80
  (83.9), 1.00 (82.2) and 1.10 (81.2) to 1.20 m/s at 80.0 deg; flights of 0.23 s at
  0.40 m/s to 0.08 s at 1.20 (0.21-0.12 s over the target band 0.6-1.1 m/s), strides of
  0.41-0.28 s. From the straight fixed-point angle an azimuth of 10 / 20 / 25 deg turns
  the heading by -5.9 / -11.1 / -13.3 deg a stride at 0.8 m/s, -5.3 / -10.1 / -12.1 deg
  at 1.0 m/s and -5.0 / -9.4 / -11.3 deg at 1.1 m/s (a foot to the left turns the runner
  right) and speeds it up (1.0 -> 1.074 m/s at 25 deg). Holding the speed while turning
  12 deg a stride takes an azimuth of 16.8 deg at 0.4 m/s to 22.8 deg at 1.2 m/s and
  angles 86.8-78.9 deg, inside the bounds; at 1.0 m/s a turn of 7.5 deg a stride (90 deg
  in 12 strides, 4.0 s) takes 13.3 deg of azimuth and 10 deg takes 17.3. The steering
  agents are built for turns of up to 12 deg a stride (heading_max_deg). `template:
  spatial`: the set serves the spatial template only; the planar one of these parameters
  is g1_v1.
template: spatial
params:
  mass: 33.34         # kg
  stiffness: 15000.0  # N/m
  rest_length: 0.671  # m
  gravity: 9.81       # m/s^2
  energy: 242.4       # J
bounds:
  angle_min_deg: 78.0
  angle_max_deg: 87.0
  azimuth_max_deg: 25.0  # leg azimuth from the apex velocity, +-
  heading_max_deg: 12.0  # target heading change per stride the steering agents serve, +-
  speed_min: 0.40     # m/s, apex and target speeds the agents are built for
  speed_max: 1.20
  target_min: 0.60    # m/s, apex speeds the envs start from and ask for
  target_max: 1.10
agent_configs:         # the files in configs/agents/ its agents are built with by default
  lookup_table_3d: lookup_table_3d_g1.yaml
  raibert_3d: raibert_3d_g1.yaml
  ppo_3d: ppo_3d_g1.yaml
