# Running G1 fast (HumanoidRun-v3): HumanoidRun-v2's controller and settings
# (configs/humanoid/g1_run_v2.yaml) with the waist held, the trunk held in flight, a
# swing timed to the shorter strides and less lean, following the energy-regulating
# SLIP of configs/slip/g1_v3.yaml (0.5-2.6 m/s). The settings that differ from v2's
# say so ("v3:"), with what each did in steady runs of deadbeat_energy (docs/humanoid_run_v3.md
# has the record).
# Loaded strictly by controllers.running.load_run_config.
description: >
  One-legged SLIP running of the G1 on the momentum-aware QP up to Froude number 1,
  each stance regulated to the energy of an apex at constant height moving at the
  commanded speed.

# The SLIP template: the set configs/slip/g1_v3.yaml (its energy is the policy's
# ceiling).
slip_set: g1_v3

posture:
  bend: 0.33

# v3: the motors' rotor inertia in both models (v2: none, the URDF's links alone). Without
# it the first contact of a sole spins the light foot about its ankle: at steady 2.6 m/s
# the ankle rolls reached 3.0 times their URDF velocity limit on 10-13 impact ticks (the
# ankle pitches 1.2 times); with it no joint exceeds its limit (the knees peak at 0.96).
# In MuJoCo's model alone, not the QP's, the run fell within 12 strides.
robot:
  rotor_inertia: true

momentum_wbc:
  # Task gains [1/s^2] and weights [-]; the CoM (linear momentum) weighs most.
  com_kp: 900.0
  com_weight: 1000.0
  # CAM regulation dk/dt = -cam_gain (k - k_ref) [1/s], weights per world axis
  # (x roll, y pitch, z yaw); k_ref turns the pelvis upright at cam_orientation_gain [1/s].
  cam_gain: 20.0
  cam_orientation_gain: 5.0
  cam_weight_x: 10.0
  cam_weight_y: 100.0
  cam_weight_z: 100.0
  # Pelvis orientation, per world axis; in flight every axis has flight_trunk_weight,
  # the yaw flight_trunk_weight_z.
  trunk_kp: 400.0
  trunk_weight_x: 300.0
  trunk_weight_y: 300.0
  trunk_weight_z: 300.0
  # v3: 30 (v2: 1): the pelvis held in flight too; with the waist held (below) and 1, the
  # pelvis pitch reaches 20 deg at steady 2.0 m/s (error 1.7 %; with 30: 15 deg, 0.8 %).
  flight_trunk_weight: 30.0
  # The yaw held in flight too: with 1.0 the pelvis is yawed by -4 to -5 deg before one
  # side's touchdown and -10 to -12 deg before the other's, the two sides' soles land
  # 8 ms apart in time and their stances 0.05 m/s apart in speed (at 1.5 m/s).
  flight_trunk_weight_z: 100.0
  # v3: 100 (v2: 1): the waist held to its posture, so the stance hip, not the waist,
  # holds the trunk. With 1 the upper body is swung about the waist as a reaction mass:
  # from 1.6 m/s on the waist pitch stays at its 0.52 rad limit for whole strides and
  # the trunk tilts over within 2-5 strides (steady 2.0 m/s with the swing below: 5
  # strides with 1, 20 of 20 with 100 or 1000).
  waist_weight: 100.0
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
  moment_weight_x: 300.0
  moment_weight_y: 0.001
  moment_weight_z: 300.0
  qdd_safe: 100.0
  # Joint-limit safety; a QP infeasible with it is solved again without (counted).
  joint_limits: true
  # v3: with the joint limits, every joint's speed after the tick stays within 0.95 of
  # its URDF velocity limit (v2: not limited). The folding swing knee is the one that
  # reaches it: a default episode (seed 212) ran its left knee at 22.5 rad/s (1.13 times
  # its 20 rad/s) over 31 flight ticks; 0.95 with it. Default episodes, seeds 500-519:
  # no fall with it or without.
  velocity_limit_ratio: 0.95
  dt: 0.001

run:
  initial_speed: 1.0            # apex speed [m/s] when reset gives none
  touchdown_angle_deg: 82.0     # touchdown angle before an agent gives one [deg]
  lateral_offset: 0.02          # touchdown sole beside the CoM [m]
  lateral_gain: 0.32            # lateral velocity gain of the touchdown point [s]
  swing_height: 0.11            # trailing sole height when it passes under the hip [m]
  #                               (the folded swing leg swings forward faster at speed;
  #                               v3: 0.11, v2: 0.09)
  clearance: 0.0                # clearance bump of the swing curve [m]
  lift_time: 0.12               # the trailing sole rises to swing_height within [s]
  initial_lateral_speed: 0.1    # lateral CoM speed at the start, towards the first sole [m/s]
  initial_drop: 0.02            # first apex above the template's [m]
  energy_regulation: push       # rest length changes at maximum compression to E'
  # The template's foot is the ankle's point on the floor, 3.5 cm behind the sole centre
  # (the ankle pitch, 35 N m, cannot hold a pivot at the sole centre at peak force) [m].
  pivot_offset: -0.035
  # Stride-to-stride feedback [-]: the swing sole is placed ahead by a share of the
  # measured touchdown angle error (v2: half; the sole lags its target at speed; v3:
  # none, below); the stance asks a fifth of
  # the energy the last apex missed on top of E' (at most energy_feedback_max J); the
  # angle moves by 0.3 of the next apex speed's miss against the energy template's,
  # averaged over the last two strides (at speed the left and right stances miss by
  # turns: over one stride, 0.2 raises the scatter at steady 1.5 m/s from 0.026 to
  # 0.043 m/s, and 0.1 is still learning 1.2 m/s's angle after 20 strides). (The
  # feed-forward below does most of their work; larger gains pass on more of one
  # stride's scatter to the next.)
  # v3: 0 (v2: 0.5): the touchdown angle's miss is left to the feed-forward below. The
  # miss of a stride that accelerates from a short flight (late, 5-6 deg steep) placed
  # the next sole ahead by half of it, and that stride, after a long flight, landed early
  # and flat, lost 0.2-0.3 m/s and rose 4-5 cm: the schedule 1.0 -> 2.6 -> 1.2 -> 2.2 m/s
  # settled its changes in 7-8 / 6-7 / 5-6 strides with 0.5, in 5 / 5 / 3-5 with 0
  # (default episodes, seeds 500-519: 1 fall in 20 with 0.5, none with 0).
  touchdown_angle_gain: 0.0
  energy_feedback_gain: 0.2
  energy_feedback_max: 10.0
  template_feedback_gain: 0.3
  template_feedback_strides: 2
  # What those three feedbacks settle to at steady speeds, applied ahead (so a speed
  # change does not wait for them to learn the new speed's values): the stance energy
  # [J] at the speed the stride's asked energy gives, the template and touchdown angles
  # [deg] at the flight speed; linear in between. v3: the mean correction at each speed
  # measured on this config (rotor inertia, the lean of 3 deg per m/s) with its feedback
  # gains and the touchdown angle feedback at 0.5 (its earlier table applied), a
  # quadratic in the speed; the touchdown column is what that feedback settled to:
  #   python tools/calibrate_run_feedforward.py --run-config configs/humanoid/g1_run_v3.yaml \
  #     --speeds 0.5 0.7 0.9 1.1 1.3 1.5 1.7 1.9 2.1 2.3 2.45 2.6 --energy-gain 0.2 \
  #     --template-gain 0.3 --template-strides 2 --energy-max 10 --workers 2
  feedforward_speeds: [0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.7, 1.9, 2.1, 2.3, 2.45, 2.6]                 # m/s
  feedforward_energy: [4.884, 8.311, 11.179, 13.488, 15.239, 16.431, 17.064, 17.138, 16.654, 15.611, 14.462, 12.999]    # J
  feedforward_angle_deg: [2.755, 2.989, 3.163, 3.277, 3.33, 3.323, 3.256, 3.128, 2.94, 2.692, 2.466, 2.206]    # deg
  feedforward_touchdown_deg: [-0.518, -0.543, -0.593, -0.667, -0.765, -0.888, -1.035, -1.206, -1.402, -1.623, -1.804, -1.999]  # deg
  # The pelvis leans forward by 3 deg per m/s (7.8 deg at 2.6 m/s), as runners do.
  # v3: 3 (v2: 5.33, whose 13 deg at 2.45 m/s tilted the trunk over in 19 strides of a
  # steady 2.45 m/s run; 4: 25 of 25; 6.5: 3). With the rotor inertia, default episodes
  # over 0.5-2.6 m/s (seeds 500-519) fell 4 times in 20 with 4, once with 3 (with the
  # earlier feed-forward table and with the one below); at 4 the strides after a fast
  # speed change pitched the pelvis by 20-25 deg.
  trunk_pitch_per_speed_deg: 3.0
  # v3: 0.7 (v2: 0): the lifted trailing sole moves forward at 0.7 of the CoM's speed, so
  # the swing spreads over the flight instead of leaving the whole way to the other
  # leg's short stance (the ramp from 1.0 m/s at 0.3 m/s a stride: top 1.86 m/s with 0,
  # 2.48 with 0.5; steady 2.3 m/s: 5 strides with 0.5, 20 of 20 with 0.6).
  trailing_speed_ratio: 0.7     # lifted trailing sole's forward speed / the CoM's
  min_flight: 0.005             # shorter flights are contact chatter [s]
  liftoff_timeout: 0.05         # lift-off at the latest this long after the template's [s]
  first_side: right
  # v3: 1.3 (v2: 1): the touchdown sole comes down faster than the CoM, so it lands on
  # time though it lags its curve (steady 2.6 m/s: 14 strides with 1, 30 of 30 with 1.3).
  touchdown_velocity_ratio: 1.3 # touchdown sole's vertical speed / the CoM's
  stance_foot_kp: 1000.0        # stance sole pose gain [1/s^2]
  trailing_orientation_weight: 1.0  # trailing sole orientation weight
  joint_limit_fallback: true    # counted per stride (see momentum_wbc.joint_limits)
  free_trunk_yaw: false
  # v3: the first swing curves start at the soles' velocity, the start speed (v2: at
  # rest, which pulls the legs back at a fast start: a steady run started at 2.45 m/s fell
  # after 6 strides, with this one ran 20 of 20).
  moving_start: true
  # v3: 1.3 (v2: 1): the trailing sole passes under the CoM at lift-off 1.3 times as fast
  # as it, so the flight's swing to the touchdown point starts already moving ahead (the
  # ramp to 2.6 m/s: a fall after 12 strides with 1, 20 of 20 with 1.3 and 1.6).
  trailing_end_speed_ratio: 1.3
  # v3: where the flight's apex is below the touchdown height of the planned angle (after
  # an accelerating stance), the swing sole is planned to land at that apex, not within
  # 30 ms (which brought it down long before the CoM).
  touchdown_at_low_apex: true
  # v3: an accelerating stance asks 0.3 of the energy it is to gain on top of E' (v2: 0):
  # the robot's accelerating stances above 2 m/s ended 1-2 cm low, the next flight short
  # and its sole late. Default episodes with targets to 2.45 m/s, seeds 100-105 and
  # 600-611: 5 of 18 fell with 0, none with 0.3; to 2.6 m/s, seeds 700-711: 1 of 12.
  acceleration_energy_ratio: 0.3
  arm_weight: 1.0               # arm posture weight (the waist keeps waist_weight): arms
  #                               held firmer than v1's 0.1 (fewer trunk-tilt falls at speed)

fall:
  pelvis_height: 0.4     # fall: pelvis below [m]
  tilt_deg: 45.0         # fall: pelvis z axis this far from the vertical [deg]
  knee_height: 0.03      # fall: a knee origin below [m]
