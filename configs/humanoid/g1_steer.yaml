# Running and turning G1 (HumanoidSteer-v0): HumanoidRun-v2's controller
# (configs/humanoid/g1_run_v2.yaml, whose settings these are unless a comment says
# otherwise) planning in a frame that turns with the run's heading, on the spatial SLIP
# template: each stance regulated to the template's energy, the swing sole placed where
# the template's stance turns the velocity by the template's heading change for the
# agent's leg azimuth.
# Loaded strictly by controllers.running.load_run_config.
description: >
  One-legged SLIP running of the G1 on the momentum-aware QP, turning stride by stride
  as the 3D SLIP with steering does, each stance regulated to the template's energy.

# The SLIP template: the set configs/slip/g1_steer.yaml (the spatial template of
# HumanoidRun-v1's parameters, leg azimuths up to 25 deg).
slip_set: g1_steer

posture:
  bend: 0.33

momentum_wbc:
  # Task gains [1/s^2] and weights [-]; the CoM (linear momentum) weighs most.
  com_kp: 900.0
  com_weight: 1000.0
  # CAM regulation dk/dt = -cam_gain (k - k_ref) [1/s], weights per world axis
  # (x roll, y pitch, z yaw); k_ref turns the pelvis upright at cam_orientation_gain [1/s].
  cam_gain: 20.0
  cam_orientation_gain: 5.0
  # roll weighs 10 times v2's: the lateral CoM motion follows the template's stance
  # (lift-off lateral speed within 0.012 m/s rms, 0.062 with v2's 10)
  cam_weight_x: 100.0
  cam_weight_y: 100.0
  cam_weight_z: 100.0
  # Pelvis orientation, per world axis; in flight every axis has flight_trunk_weight,
  # the yaw flight_trunk_weight_z.
  trunk_kp: 400.0
  trunk_weight_x: 300.0
  trunk_weight_y: 300.0
  trunk_weight_z: 300.0
  flight_trunk_weight: 1.0
  # The yaw held in flight too: with 1.0 the pelvis is yawed by -4 to -5 deg before one
  # side's touchdown and -10 to -12 deg before the other's, the two sides' soles land
  # 8 ms apart in time and their stances 0.05 m/s apart in speed (at 1.5 m/s).
  flight_trunk_weight_z: 100.0
  waist_weight: 1.0
  arm_weight: 0.1
  foot_kp: 2000.0               # swing soles [1/s^2]: the touchdown sole keeps up in the last ms
  swing_weight: 100.0
  swing_orientation_weight: 100.0
  posture_kp: 400.0
  posture_weight: 0.001
  torque_cost: 0.0001
  force_weight: 0.0
  mu: 0.8
  cop_fraction: 1.0
  min_normal_force: 0.0
  # Sole moments per sole axis: roll and yaw expensive, pitch nearly free (the centre
  # of pressure moves along the sole to regulate the pitch momentum).
  moment_weight_x: 30.0         # a tenth of v2's: the sole may roll its centre of pressure
  moment_weight_y: 0.001
  moment_weight_z: 300.0
  # The stance sole's yaw moment within what friction at its corners gives (turning asks
  # the sole for yaw moments; without the bound the QP asked up to 6.5 times that at
  # lift-off ticks).
  yaw_friction: true
  qdd_safe: 100.0
  # Joint-limit safety; a QP infeasible with it is solved again without (counted).
  joint_limits: true
  dt: 0.001

run:
  initial_speed: 1.0            # apex speed [m/s] when reset gives none
  touchdown_angle_deg: 82.0     # touchdown angle before an agent gives one [deg]
  lateral_offset: 0.02          # trailing sole beside the CoM [m] (steering places the touchdown sole)
  lateral_gain: 0.32            # unused when steering (the lateral placement is the template's)
  swing_height: 0.09            # trailing sole height when it passes under the hip [m]
  #                               (the folded swing leg swings forward faster at speed)
  clearance: 0.0                # clearance bump of the swing curve [m]
  lift_time: 0.12               # the trailing sole rises to swing_height within [s]
  initial_lateral_speed: 0.1    # lateral CoM speed at the start, towards the first sole [m/s]
  initial_drop: 0.02            # first apex above the template's [m]
  energy_regulation: push       # rest length changes at maximum compression to E'
  # The template's foot is the ankle's point on the floor, 3.5 cm behind the sole centre
  # (the ankle pitch, 35 N m, cannot hold a pivot at the sole centre at peak force) [m].
  pivot_offset: -0.035
  # Stride-to-stride feedback [-]: the swing sole is placed ahead by half the measured
  # touchdown angle error (the sole lags its target at speed); the stance asks a fifth of
  # the energy the last apex missed on top of E' (at most energy_feedback_max J); the
  # angle moves by 0.3 of the next apex speed's miss against the energy template's,
  # averaged over the last two strides (at speed the left and right stances miss by
  # turns: over one stride, 0.2 raises the scatter at steady 1.5 m/s from 0.026 to
  # 0.043 m/s, and 0.1 is still learning 1.2 m/s's angle after 20 strides). (The
  # feed-forward below does most of their work; larger gains pass on more of one
  # stride's scatter to the next.)
  touchdown_angle_gain: 0.5
  energy_feedback_gain: 0.2
  energy_feedback_max: 10.0
  template_feedback_gain: 0.3
  template_feedback_strides: 2   # per stance side (steering): the mean of its last two misses;
  #                               one (each stance's own) let the sides' biases chase each other
  #                               into a growing speed and heading oscillation at 0.6-0.7 m/s
  # What those three feedbacks settle to at steady speeds, applied ahead (so a speed
  # change does not wait for them to learn the new speed's values): the stance energy
  # [J] at the speed the stride's asked energy gives, the template and touchdown angles
  # [deg] at the flight speed; linear in between. Measured on this config without them:
  #   python tools/calibrate_run_feedforward.py --without-feedforward
  feedforward_speeds: [0.5, 0.7, 0.9, 1.1, 1.3, 1.5]                 # m/s
  feedforward_energy: [-0.054, 2.606, 4.948, 6.974, 8.683, 10.075]    # J
  feedforward_angle_deg: [0.254, 0.761, 1.213, 1.609, 1.95, 2.236]    # deg
  feedforward_touchdown_deg: [-0.524, -0.697, -0.975, -1.36, -1.851, -2.448]  # deg
  # The pelvis leans forward by 5.33 deg per m/s (8 deg at 1.5 m/s), as runners do: at
  # speed an upright trunk leaves the waist pitch (35 N m) and the knees at their limits
  # for most of the stance, and at 1.5 m/s the robot's stance misses the template's by
  # 0.033 m/s from stride to stride (standard deviation; 0.015 leaning 8 deg).
  trunk_pitch_per_speed_deg: 5.33
  trailing_speed_ratio: 0.0     # lifted trailing sole's forward speed / the CoM's
  min_flight: 0.005             # shorter flights are contact chatter [s]
  liftoff_timeout: 0.05         # lift-off at the latest this long after the template's [s]
  first_side: right
  touchdown_velocity_ratio: 1.0 # touchdown sole's vertical speed / the CoM's
  stance_foot_kp: 1000.0        # stance sole pose gain [1/s^2]
  trailing_orientation_weight: 1.0  # trailing sole orientation weight
  joint_limit_fallback: true    # counted per stride (see momentum_wbc.joint_limits)
  free_trunk_yaw: false
  # Steering: the gait plans in the heading frame; the lateral placement keeps a sway of
  # 0.12 m/s at each apex towards the coming stance sole (the step width follows from
  # it), and the heading change asked of a stance moves by half of what the last stride
  # missed against the template's (the robot turns about 0.8 deg a stride less than the
  # template without it).
  steering: true
  sway_speed: 0.12              # [m/s]
  heading_feedback_gain: 0.5
  heading_feedback_max_deg: 5.0
  arm_weight: 1.0               # arm posture weight (the waist keeps waist_weight): arms
  #                               held firmer than v1's 0.1 (fewer trunk-tilt falls at speed)

fall:
  pelvis_height: 0.4     # fall: pelvis below [m]
  tilt_deg: 45.0         # fall: pelvis z axis this far from the vertical [deg]
  knee_height: 0.03      # fall: a knee origin below [m]
