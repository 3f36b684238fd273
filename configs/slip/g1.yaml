description: >
  SLIP template of the Unitree G1 running (configs/humanoid/g1_run.yaml): the URDF mass,
  l0 = CoM to sole with the bent-leg posture (b = 0.33 rad), k = 15 kN/m for one stance
  leg, E = m g (l0 + 1 cm) + m (1 m/s)^2 / 2. At constant energy a slower apex is higher:
  the fixed points run from 0.52 m/s (86 deg, 0.20 s flight) to 1.15 m/s (80 deg, 0.06 s).
params:
  mass: 33.34         # kg
  stiffness: 15000.0  # N/m
  rest_length: 0.671  # m
  gravity: 9.81       # m/s^2
  energy: 239.4       # J
bounds:
  angle_min_deg: 78.0
  angle_max_deg: 86.0
  speed_min: 0.55     # m/s
  speed_max: 1.15
