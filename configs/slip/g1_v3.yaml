description: >
  SLIP template of the Unitree G1 running on HumanoidRun-v3 (configs/humanoid/g1_run_v3.yaml):
  the energy-regulating template of g1_v2.yaml (the same mass, stiffness, rest length, apex
  height h* = 0.681 m and speed step of 0.3 m/s a stride) over targets of 0.5-2.6 m/s, up
  to Froude number 1.03 (v^2 / (g l0) at 2.6 m/s). The energy ceiling is that of an apex
  at h* moving at 3.5 m/s (m g h* + m (3.5 m/s)^2 / 2), so a ramp may go on past the band
  toward 3.3 m/s, the real G1's record. Braking by 0.3 m/s from the top of the band asks
  for angles near 70 deg, hence the 65 deg lower bound (g1_v2: 75).
params:
  mass: 33.34         # kg
  stiffness: 15000.0  # N/m
  rest_length: 0.671  # m
  gravity: 9.81       # m/s^2
  energy: 427.0       # J, the energy ceiling
bounds:
  angle_min_deg: 65.0
  angle_max_deg: 90.0  # the leg vertical at touchdown
  speed_min: 0.4      # m/s
  speed_max: 3.5
  target_min: 0.5
  target_max: 2.6
energy_policy:
  apex_height: 0.681  # m
  speed_step: 0.3     # m/s a stride
