description: >
  SLIP template of the Unitree G1 running on HumanoidRun-v1 (configs/humanoid/g1_run_v1.yaml):
  the mass, stiffness and rest length of g1.yaml, E = m g (l0 + 1.9 cm) + m (1 m/s)^2 / 2
  (3 J above g1.yaml) and touchdown angles up to 87 deg. At constant energy a slower apex
  is higher: the fixed points run from 0.53 m/s (86 deg, 0.22 s flight) to 1.20 m/s
  (80 deg, 0.08 s), so the fastest targets of the band keep flights of 40 ms and more on
  the robot, and the slowest a margin below the upper bound. The env draws start speeds
  and targets in 0.55-1.15 m/s (target_min, target_max); agents are built for apex and
  target speeds of 0.40-1.20 m/s (speed_min: the fixed point at 87 deg), the speeds a
  robot that drifts off the band still reaches.
params:
  mass: 33.34         # kg
  stiffness: 15000.0  # N/m
  rest_length: 0.671  # m
  gravity: 9.81       # m/s^2
  energy: 242.4       # J
bounds:
  angle_min_deg: 78.0
  angle_max_deg: 87.0
  speed_min: 0.40     # m/s
  speed_max: 1.20
  target_min: 0.55
  target_max: 1.15
