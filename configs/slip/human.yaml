description: >
  Human runner of the seed paper (section II): 80 kg, 20 kN/m, 1 m leg. The energy
  puts the apex 1 m above the ground at 5 m/s. At 68 degrees the return map has a
  stable fixed point near 5.12 m/s and an unstable one near 4.29 m/s.
params:
  mass: 80.0          # kg
  stiffness: 20000.0  # N/m
  rest_length: 1.0    # m
  gravity: 9.81       # m/s^2
  energy: 1784.8      # J
bounds:
  angle_min_deg: 62.0  # touchdown angle from the horizontal
  angle_max_deg: 74.0
  azimuth_max_deg: 20.0  # leg azimuth from the apex velocity (spatial model), +-
  heading_max_deg: 30.0  # target heading change per stride the steering agents serve, +-
  speed_min: 3.0       # m/s, apex and target speeds the agents are built for
  speed_max: 5.2       # touchdown stops being possible just above 5.2 m/s at 62 deg
  # Apex speeds the envs start from and ask for: speeds some angle in 62-74 deg can
  # hold, between the unstable fixed point at 74 deg (3.015 m/s; below it every angle
  # slows the runner down) and the highest stable one (5.121 m/s near 69 deg).
  target_min: 3.1
  target_max: 5.1
