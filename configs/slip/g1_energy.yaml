description: >
  The G1 template of g1.yaml (the same mass, stiffness and rest length) run as the
  energy-regulating SLIP (slip_gym.slip.return_map_energy): the leg's rest length changes
  at maximum compression so that each stride ends at the energy of an apex 1 cm above
  l0 (apex_height 0.681 m) at the commanded speed, which moves toward the target by at
  most 0.1 m/s a stride. Targets 0.5-1.5 m/s; at that height the conservative fixed
  points lie at 85.6 deg (0.5 m/s) to 78.9 deg (1.5 m/s), and a 0.2 m/s change a stride
  needs 76-89 deg. The energy is the ceiling E_max = m g 0.681 + m (2 m/s)^2 / 2: apex
  speeds stay below its 4.17 m/s.
params:
  mass: 33.34         # kg
  stiffness: 15000.0  # N/m
  rest_length: 0.671  # m
  gravity: 9.81       # m/s^2
  energy: 289.4       # J, the energy ceiling
bounds:
  angle_min_deg: 75.0
  angle_max_deg: 89.0
  speed_min: 0.4      # m/s
  speed_max: 1.6
  target_min: 0.5
  target_max: 1.5
energy_policy:
  apex_height: 0.681  # m
  speed_step: 0.1     # m/s a stride
