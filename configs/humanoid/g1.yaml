# SLIP template and whole-body controller of the Unitree G1 (29 DoF, example-robot-data).
# Loaded strictly by controllers.g1_loop.load_humanoid_config: unknown keys are errors.
description: >
  Two-legged vertical hopping of the G1 embedded on a stiff SLIP with mildly bent legs.

slip:
  # Total mass of the URDF, the same in Placo and MuJoCo (tests/test_g1_model.py) [kg].
  mass: 33.34
  # Rest length l0 [m]: CoM to the midpoint of the two soles with hip pitch -b, knee 2b,
  # ankle pitch -b and b = 0.33 rad (Placo FK: 0.668 m at b = 0.35, 0.676 m at b = 0.30).
  # Touching down with mildly bent legs keeps the knee and hip torques inside the URDF
  # limits (b = 0.35 rad needs at most 65 % of a limit at 3 mg).
  rest_length: 0.671
  # Stiffness k [N/m]: omega = sqrt(k/m) = 21.2 rad/s. At the touchdown speed of a 0.1 s
  # flight (0.49 m/s) the leg compresses at most mg/k + sqrt((mg/k)^2 + (v/omega)^2)
  # = 2.2 + 3.2 = 5.4 cm (b rises to about 0.55 rad) and pushes at most k * 0.054 = 810 N
  # (2.5 mg) shared by two legs; stance lasts about 0.2 s.
  stiffness: 15000.0
  gravity: 9.81
  # Energy E = m g (l0 + h) [J] with h = 1.5 cm the apex height above touchdown: flight
  # time 2 sqrt(2 h / g) = 0.11 s, touchdown speed sqrt(2 g h) = 0.54 m/s.
  energy: 224.36

posture:
  # Leg bend b [rad] of the standing and reference posture (hip -b, knee 2b, ankle -b).
  bend: 0.33

wbc:
  com_kp: 900.0          # CoM task stiffness [1/s^2] (kd = 2 sqrt(kp) = 60 1/s)
  com_weight: 10.0
  trunk_kp: 400.0        # pelvis orientation [1/s^2]
  trunk_weight: 100.0
  flight_trunk_weight: 3.0  # in flight the legs swing against the trunk (angular momentum)
  upper_body_weight: 1.0  # waist and arms held at the posture (no arm swinging for the CoM)
  foot_kp: 1000.0        # sole pose, stance and swing [1/s^2]
  swing_weight: 100.0    # swing-foot task weight (stance feet are hard tasks)
  posture_kp: 100.0      # posture regularisation [1/s^2]
  posture_weight: 0.001
  torque_cost: 0.0001    # weight of sum(tau^2)
  mu: 0.8                # friction assumed by the controller (MuJoCo uses 1.0)
  moment_weight: 0.1     # cost of sole contact moments (keeps the CoP central, no yaw)
  qdd_safe: 100.0        # joint-limit braking acceleration [rad/s^2] (Placo default 1)
  dt: 0.001              # control period [s] (1 kHz, one MuJoCo step per tick)

hop:
  # Height of the clearance bump added to the swing-sole curve at mid-flight [m].
  clearance: 0.01
  # Touchdown angle from the horizontal [deg]: 90 = hop in place (soles under the CoM).
  touchdown_angle_deg: 90.0
  # How the stance reference reaches the template energy E (impacts lose energy):
  # touchdown = start at the speed that gives E; bottom = start from the measured
  # state and stiffen the spring at maximum compression; none = measured state only.
  energy_regulation: bottom
  # Horizontal velocity feedback on the touchdown point, offset += gain * v [s]. The
  # stance CoM task pulls the CoM over the support midpoint, so a sole placed *against*
  # the drift (negative gain) brakes it: measured drift over 8 s 0.33 m at 0, about
  # 0.1 m at -0.07, 0.04 m at -0.1 (stance CoM error then 2 cm), a fall at -0.2.
  raibert_gain: -0.07
  # Initial drop: the robot starts at rest in the air, soles this high above the floor [m].
  drop_height: 0.015
  # A flight shorter than this is treated as contact chatter [s].
  min_flight: 0.02

stand:
  # Push applied at the pelvis in the standing benchmark: force [N], start and length [s].
  push_force: 40.0
  push_start: 3.0
  push_duration: 0.1

fall:
  pelvis_height: 0.4     # fall: pelvis below [m]
  tilt_deg: 45.0         # fall: pelvis z axis this far from the vertical [deg]
  knee_height: 0.03      # fall: a knee origin below [m]
