description: >
  SLIP template of the Unitree G1 running on HumanoidRun-v2 (configs/humanoid/g1_run_v2.yaml):
  the energy-regulating template of g1_energy.yaml (the same mass, stiffness, rest length,
  energy ceiling, speed bounds and apex height h* = 0.681 m) with speed changes of up to
  0.3 m/s a stride, so a 1 m/s change of target is reached in four strides, and a
  touchdown angle of up to 90 deg (g1_energy: 89): from 0.5 m/s the template reaches
  0.79 m/s in one stride at 90 deg, 0.73 at 89. Near 1.5 m/s a 0.3 m/s change asks for
  the 75 deg bound when braking.
params:
  mass: 33.34         # kg
  stiffness: 15000.0  # N/m
  rest_length: 0.671  # m
  gravity: 9.81       # m/s^2
  energy: 289.4       # J, the energy ceiling
bounds:
  angle_min_deg: 75.0
  angle_max_deg: 90.0  # the leg vertical at touchdown
  speed_min: 0.4      # m/s
  speed_max: 1.6
  target_min: 0.5
  target_max: 1.5
energy_policy:
  apex_height: 0.681  # m
  speed_step: 0.3     # m/s a stride
