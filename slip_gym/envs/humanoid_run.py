"""``slip_gym/HumanoidRun-v0`` to ``-v3`` and ``slip_gym/HumanoidSteer-v0``: the G1
humanoid running (and turning), one step per stride, five configurations of one env.

One step is one stride of the robot, flight apex to flight apex, simulated by the 1 kHz
MuJoCo + whole-body-QP loop of :class:`controllers.running.G1Runner` (flight, touchdown,
one-leg stance, lift-off). Observation and action are those of ``SlipReturnMap-v0``:
``[apex_speed, target_speed]`` (m/s; the apex forward CoM speed *measured on the
robot*) and ``[touchdown_angle]`` (rad from the horizontal), so every agent plugs in
unchanged. :class:`HumanoidRunEnv` is composed of a run config (the robot's gait
settings, ``configs/humanoid/``), the SLIP set it names (``slip_set``: the template and
the bounds, ``configs/slip/``; ``env.unwrapped.slip_params``), a whole-body controller
and a template kind; a :class:`HumanoidRunVersion` names them, and each registered id is one
of :data:`VERSIONS`:

======  ==================  ========  ============  ============  ======
id      run config          SLIP set  controller    template      pushes
======  ==================  ========  ============  ============  ======
v0      ``g1_run.yaml``     ``g1``    placo_wbc     planar        no
v1      ``g1_run_v1.yaml``  ``g1_v1`` momentum_wbc  planar        yes
v2      ``g1_run_v2.yaml``  ``g1_v2`` momentum_wbc  energy        yes
v3      ``g1_run_v3.yaml``  ``g1_v3`` momentum_wbc  energy        yes
======  ==================  ========  ============  ============  ======

Controllers (:data:`controllers.g1_loop.CONTROLLERS`): ``placo_wbc`` is Placo's
``DynamicsSolver`` with the run config's ``wbc`` gains; ``momentum_wbc`` is
:class:`~slip_gym.controllers.momentum_wbc.MomentumWbc`, a QP that regulates the
centroidal angular momentum (CAM) and weighs the sole moments per axis, so the momentum
left at lift-off is removed through the centre of pressure instead of pulling the CoM
off the template; it needs the run config's ``momentum_wbc`` section and adds the
``info`` keys ``angular_momentum_touchdown`` and ``angular_momentum_liftoff``, the CAM
vector [kg m^2/s] about the CoM in world axes at the controller's touchdown and lift-off
of that stride (NaN where the stride did not get there).

Templates (``env.unwrapped.template``): ``planar`` is the conservative SLIP of
:mod:`slip_gym.slip.return_map` at the SLIP set's energy; targets are drawn from the
speeds it reaches from the measured apex speed. ``energy`` is the energy-regulating SLIP
of :mod:`slip_gym.slip.return_map_energy`: before each stride the env asks the stance
for the energy of the SLIP set's :class:`~slip_gym.slip.energy_policy.ApexHeightPolicy`
(its ``energy_policy`` section),

    v_cmd = v + clip(v_target - v, -speed_step, speed_step)
    E'    = min(m g h* + m v_cmd^2 / 2, E_max),

and the stance reference's rest length changes at maximum compression so that it ends
with ``E'`` (the run config's ``energy_regulation: push``, see
:class:`~slip_gym.controllers.slip_embedding.StanceReference`). A speed change then
costs no apex height; targets are drawn uniformly from the band (every speed is a target
at constant height); the agents of the energy template (``deadbeat_energy``,
``lookup_table_energy``, ``inverse_net_energy``) know ``E'`` from the observation. It
adds the ``info`` keys ``energy`` [J], the CoM's ``m g z + m v^2 / 2`` at the apex the
observation shows (also in the reset's ``info``), and ``next_energy`` [J], the ``E'``
the stride was asked for; ``slip_prediction`` is the energy-regulating template's next
apex speed from the measured apex.

Reward (terms in ``info``), as in ``SlipReturnMap-v0``::

    reward          = reward_tracking + reward_failure
    reward_tracking = -|v_next - v_target| / v_target              (0 on a failed stride)
    reward_failure  = -failure_penalty * n_left                    (0 on a successful stride)

``n_left`` counts against the episode limit in force (the ``TimeLimit`` of
``gym.make(..., max_episode_steps=H)``, else the constructor's ``max_episode_steps``,
else 60; :mod:`slip_gym.envs.stride_task`). A stride fails, terminating the episode,
with status ``backward`` when its next apex has a negative forward speed, or on a fall
(``status`` ``fall_pelvis_height``: pelvis below 0.4 m; ``fall_trunk_tilt``: pelvis z
axis over 45 deg from the vertical, a yaw does not count; ``fall_body_contact``: a body
other than the feet reaches the floor) or when no apex follows within
``max_stride_seconds`` (``timeout``).

Reset: the robot starts at a flight apex with forward speed ``apex_speed`` (option, or
drawn from ``speed_range``, by default the SLIP set's target band ``target_min`` to
``target_max``, its speed bounds unless it sets them), its CoM at the template's apex
height for that speed (the energy template: the policy's apex height) plus
``initial_drop`` of the run config (the legs in the bent standing posture). So the first
observation is the requested speed exactly; later ones are measured.
``options={"target_schedule": [...]}`` gives one target per stride (the last one held);
without it targets are drawn every ``target_hold_strides`` strides within
``target_band``. The first reset compiles the MuJoCo model and builds the Placo robot
(about 2 s of CPU); a later one starts them again
(:meth:`~slip_gym.controllers.g1_loop.G1Loop.restart`, a few milliseconds,
``benchmarks/bench_humanoid_reset.py``), and its episode is the one a new env runs.

Pushes for robustness tests (the versions with ``pushes``)::

    env.reset(options={"pushes": [{"stride": 5, "time": 0.05, "impulse": [10, 0, 0]}]})

applies the impulse [N s] (world frame) to the pelvis as a constant force over
:data:`~slip_gym.controllers.running.PUSH_DURATION` (0.1 s), starting ``time`` [s]
after the apex that starts stride ``stride`` (0-based); a push may outlast its stride.
``info["push_impulse"]`` is the total impulse of the pushes scheduled for that stride.

``info`` per stride: ``next_apex_speed``, ``target_speed``, ``next_target_speed``,
``touchdown_angle``, ``measured_touchdown_angle`` (the CoM-to-sole angle at the
measured touchdown [rad]), ``apex_height`` (of the next apex, CoM [m]), ``flight_time`` (s
with both soles unloaded in MuJoCo within the stride: the end of the flight it starts
in plus the start of the flight it ends in), ``stance_time`` (controller touchdown to
lift-off [s]), ``slip_prediction`` (the template's next apex speed from the same apex
speed and angle, NaN where the template fails), ``peak_ground_force`` [N],
``qp_failures`` (ticks whose QP failed: the last valid torques were sent),
``joint_limit_fallbacks`` (ticks solved only without Placo's joint-limit constraints,
see ``joint_limit_fallback`` in the run config), ``torque_saturation_time`` [s] (any
joint within 1 % of its limit), ``peak_torque_ratio``, ``status``, ``tracking_error``,
``reward_tracking``, ``reward_failure``, ``sim_time`` [s], ``is_success`` (every stride
of the episode so far succeeded within ``SUCCESS_TOLERANCE``, 5 %, of its target), and
those of the controller, the template and the pushes above.

Rendering (which mode for what: ``docs/guide.md``, "Rendering and video"):

* ``render_mode="rgb_array_list"``, **for a video**: ``render()`` returns the frames
  drawn every 33 ms of simulated time (``frame_fps`` 30 rounded to the 1 ms ticks;
  ``render_fps`` is 30.3) during the steps since the last call (the current state where
  there are none), for ``gymnasium.utils.save_video.save_video(env.render(), folder,
  fps=env.metadata["render_fps"])``: a smooth real-time clip. Not for ``RecordVideo``,
  which keeps the last frame of each list: one frame per stride at 30.3 fps, ten
  times too fast.
* ``render_mode="rgb_array"``, for ``RecordVideo``: one frame per step (the apex a
  stride ends at) at ``metadata["render_fps"] = 1 / stride_seconds``, the robot's mean
  stride time: on the conservative versions over the env's ``target_band`` (the
  template's stride periods over the band times the share the robot measured, the
  version's ``stride_time_ratio``; 0.36 s on v1, 0.30 s on v0 for the default band), on
  v2 the version's measured ``stride_seconds`` (0.32 s), so ``RecordVideo`` (one frame
  per step and one at reset, written at the ``render_fps`` it reads when it wraps the
  env) plays a default episode at about the simulated pace, a frame per stride: within
  7 % on v1 over six seeds. One rate holds for the whole env: a v1 stride lasts 0.40 s
  at 0.55 m/s and 0.30 s at 1.15 m/s, so for a clip at one speed make the env with
  ``target_band=(v, v)`` (and reset with that speed's ``target_schedule``).
* ``render_mode="human"``, to watch: MuJoCo's passive viewer
  (``mujoco.viewer.launch_passive``, ``env.unwrapped.viewer``), opened at the first
  reset, shows the run every 33 ms of simulated time and paces the steps so that they
  take at least their simulated time; it draws a copy of the state, so the run is the
  one without rendering. ``env.close()`` closes it; ``render()`` returns None. It needs
  a display (``DISPLAY``): without one, a warning and nothing shown.

Both offscreen modes use MuJoCo's renderer, a camera tracking the pelvis; on a Linux
machine without a display and without ``MUJOCO_GL``, the env sets it to the first of
EGL and OSMesa that opens (:func:`slip_gym.humanoid_media.select_gl_backend`).

Steering (``HumanoidSteer-v0``, the ``spatial`` template: the 3D SLIP with steering of
the SLIP set ``g1_steer``, conservative at its energy, which each stance regulates to).
The agent sees ``[apex_speed, target_speed, target_heading_change]`` (m/s, m/s, rad; the
CoM's speed along the run's heading measured on the robot) and answers
``[touchdown_angle, azimuth]`` (rad), exactly as on ``SlipReturnMap3D-v0``, so every
agent of the spatial template plugs in. The gait plans in a frame turning with the
run's heading (``steering: true`` in the run config,
:class:`~slip_gym.controllers.running.RunGait`): the swing sole lands ``l0 cos(alpha)
cos(psi)`` ahead of the CoM and sideways where the template's stance from the predicted
touchdown turns the velocity by the template's heading change for the action
(``heading_change_prediction``) while keeping the biped's sway; the soles and the
pelvis yaw to the heading; the QP regulates the yaw angular momentum and weighs the
soles' yaw moments. The heading is the apex velocity's yaw less the sway, the lateral
speed ``sway_speed`` of the run config towards the coming stance sole. Reward, as on
``SlipReturnMap3D-v0``: ``reward_tracking = -|v'_h - v*_h| / v*`` (``v'_h = v' (cos
dtheta, sin dtheta)`` the next apex velocity in the frame of the current heading,
``v*_h`` the target's), ``reward_failure`` as above. Targets ``(v*, dtheta*)`` are drawn
every ``target_hold_strides`` strides from what the template reaches from the measured
apex with an action drawn from the action box
(:class:`~slip_gym.envs.stride_task.SpatialStrideTask`); ``reset(options=...)`` takes
``apex_speed`` (else uniform in ``speed_range``), ``heading`` [rad] (the start heading),
``target_schedule`` (``(speed, heading_change)`` pairs, one per stride, the last one
held) and ``pushes``. ``info`` has every key above that a stride of the robot makes and
those of ``SlipReturnMap3D-v0`` (``heading_change``, ``target_heading_change``,
``heading``, ``apex_position``, ``foot_position``, ``velocity_error``, ...; radians and
metres), the CoM position and the yaw angular momentum at touchdown and lift-off.

Version history:

* v3: the G1 running up to Froude number 1: v2's controller on the energy template of
  the SLIP set ``g1_v3`` (0.5-2.6 m/s, the same speed step; an energy ceiling of an apex
  at 3.5 m/s and touchdown angles down to 65 deg), whose run config ``g1_run_v3.yaml``
  holds the waist (the stance hip holds the trunk) and the pelvis in flight, leans it
  less, moves the lifted sole forward through the flight and past the CoM at lift-off,
  lands the touchdown sole faster than the CoM comes down, gives an accelerating stance
  more energy, leaves the touchdown angle's miss to the feed-forward, keeps the joint
  speeds within 0.95 of the URDF limits and starts the first stride's swing at the
  start speed; MuJoCo's and the QP's models carry the motors' rotor inertia
  (``docs/humanoid_run_v3.md``). Its strides differ from v2's at every speed (v2 keeps
  its own); the same spaces and ``info`` keys.
* HumanoidSteer-v0: the G1 turning while it runs: v2's controller in a heading frame
  (``configs/humanoid/g1_steer.yaml``) on the spatial template of ``g1_steer``; the
  stance sole's roll moment weighs less and the roll angular momentum more than on v2
  (the CoM's lateral motion, which the heading change is, follows the template's to
  0.01 m/s instead of 0.06).

* v2: the G1 changing speed at constant apex height: v1's controller on the energy
  template of the SLIP set ``g1_v2`` (0.5-1.5 m/s, speed changes of up to 0.3 m/s a
  stride), whose run config ``g1_run_v2.yaml`` puts the template's foot at the ankle,
  turns on the gait's stride-to-stride feedbacks on the touchdown angle, the stance
  energy and the next apex speed
  (:meth:`~slip_gym.controllers.running.RunGait.learn_touchdown`,
  :meth:`~slip_gym.controllers.running.RunGait.adapt`) with what they settle to at each
  speed applied ahead (:meth:`~slip_gym.controllers.running.RunGait.feedforward`), and
  leans the pelvis forward with speed: the flights stay long over the whole band, where
  the conservative template's fastest apexes fly under 60 ms. Added ``info`` keys
  ``energy`` and ``next_energy``.
* v1: the momentum-aware QP (``configs/humanoid/g1_run_v1.yaml``) on the SLIP set
  ``g1_v1`` (v0's ``g1`` with 3 J more energy and touchdown angles up to 87 deg; agents
  are built or trained for it with ``--params g1_v1``). Added the ``pushes`` reset
  option and the ``info`` keys ``angular_momentum_touchdown``,
  ``angular_momentum_liftoff`` and ``push_impulse``.
* v0: the first version: Placo's ``DynamicsSolver`` on the conservative template of the
  SLIP set ``g1`` (``configs/humanoid/g1_run.yaml``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from slip_gym.config import CONFIG_DIR, load_energy_policy, load_slip_config
from slip_gym.controllers.g1_loop import CONTROLLERS, config_controller
from slip_gym.controllers.running import G1Runner, RunGait, load_run_config
from slip_gym.envs.stride_task import (
    INFO_DOCS,
    SPATIAL_INFO,
    Doc,
    PlanarStrideTask,
    SpatialStrideTask,
    check_options,
    check_seed,
    check_task_options,
    int_arg,
    number_arg,
    refuse_copy,
    shared_info,
    speed_pair_arg,
    stride_rate,
    stride_status,
    task_config,
    velocity_error,
    whole_frame_time,
)
from slip_gym.humanoid_media import (
    LiveViewer,
    follow_pelvis,
    free_camera,
    has_display,
    offscreen_renderer,
    select_gl_backend,
)
from slip_gym.robots.g1 import ContactSettings
from slip_gym.slip.analysis import stride_period
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import return_map
from slip_gym.slip.return_map_3d import return_map_3d, wrap_angle
from slip_gym.slip.return_map_energy import energy_return_map

__all__ = [
    "ALL_VERSIONS",
    "STEER_VERSIONS",
    "VERSIONS",
    "HumanoidRunEnv",
    "HumanoidRunVersion",
    "parse_pushes",
    "registered_version",
]

#: angles sampled to find the speeds the template reaches (as ``SlipReturnMap-v0``)
_REACHABLE_SAMPLES = 9
#: actions drawn to find the targets the spatial template reaches (as ``SlipReturnMap3D-v0``)
_SPATIAL_SAMPLES = 32
#: the default largest turn [rad] a drawn target asks of a stride on the spatial template:
#: 8 deg, about 0.45 rad/s at 1 m/s
TARGET_HEADING_MAX = math.radians(8.0)


_PUSH_KEYS = {"stride", "time", "impulse"}
#: the template kinds of :class:`HumanoidRunVersion` (``spatial``: :class:`HumanoidSteerEnv`)
TEMPLATES = ("planar", "energy", "spatial")


@dataclasses.dataclass(frozen=True)
class HumanoidRunVersion:
    """One configuration of :class:`HumanoidRunEnv` (the module docstring).

    Attributes:
        name: the id it is registered as, for messages (``HumanoidRun-v1``).
        run_config: the default run config, a file name in ``configs/humanoid/``.
        params: the SLIP set (a name in ``configs/slip/``) that ``run_config`` names
            (its ``slip_set``, the env's default of ``params``).
        controller: the whole-body controller, a name in
            :data:`controllers.g1_loop.CONTROLLERS`.
        template: the kind of :mod:`slip_gym.slip.template` the env follows,
            ``"planar"`` (the conservative SLIP), ``"energy"`` (the energy-regulating
            SLIP of the SLIP set's ``energy_policy``) or ``"spatial"`` (the 3D SLIP with
            steering, :class:`HumanoidSteerEnv`).
        pushes: whether ``reset`` takes the ``pushes`` option (and ``info`` has
            ``push_impulse``).
        stride_time_ratio: the robot's apex-to-apex time over the template's stride
            period at the same apex speed [-], measured with deadbeat over default
            episodes; ``rgb_array`` draws one frame per stride at the mean over the
            target band (:attr:`HumanoidRunEnv.stride_seconds`). None where
            ``stride_seconds`` is given.
        stride_seconds: the robot's mean apex-to-apex time [s] measured over default
            episodes, used as it is instead (None: from ``stride_time_ratio``).
    """

    name: str
    run_config: str
    params: str
    controller: str
    template: str
    pushes: bool
    stride_time_ratio: float | None = None
    stride_seconds: float | None = None

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ValueError(f"HumanoidRunVersion.controller must be one of "
                             f"{sorted(CONTROLLERS)}, got {self.controller!r}")
        if self.template not in TEMPLATES:
            raise ValueError(f"HumanoidRunVersion.template must be one of {list(TEMPLATES)}, "
                             f"got {self.template!r}")
        timing = [x for x in (self.stride_time_ratio, self.stride_seconds) if x is not None]
        if len(timing) != 1 or not (math.isfinite(timing[0]) and timing[0] > 0.0):
            raise ValueError("HumanoidRunVersion needs exactly one of stride_time_ratio and "
                             f"stride_seconds, finite and > 0, got {self.stride_time_ratio!r} "
                             f"and {self.stride_seconds!r}")


#: the registered configurations, ``slip_gym/HumanoidRun-<key>``
VERSIONS: dict[str, HumanoidRunVersion] = {
    # seeds 0-2: 26 strides before the falls, sum of the robot's times over the sum of
    # the template's
    "v0": HumanoidRunVersion("HumanoidRun-v0", "g1_run.yaml", "g1", "placo_wbc",
                             "planar", pushes=False, stride_time_ratio=0.89),
    # seeds 0-3, 240 strides
    "v1": HumanoidRunVersion("HumanoidRun-v1", "g1_run_v1.yaml", "g1_v1", "momentum_wbc",
                             "planar", pushes=True, stride_time_ratio=1.003),
    # deadbeat_energy, seeds 100-119 x 60 strides (0.316 s)
    "v2": HumanoidRunVersion("HumanoidRun-v2", "g1_run_v2.yaml", "g1_v2", "momentum_wbc",
                             "energy", pushes=True, stride_seconds=0.32),
    # deadbeat_energy, seeds 300-305 x 60 strides (0.301 s)
    "v3": HumanoidRunVersion("HumanoidRun-v3", "g1_run_v3.yaml", "g1_v3", "momentum_wbc",
                             "energy", pushes=True, stride_seconds=0.30),
}
#: the registered configurations on the spatial template, ``slip_gym/HumanoidSteer-<key>``
STEER_VERSIONS: dict[str, HumanoidRunVersion] = {
    # deadbeat_3d, default episodes
    "v0": HumanoidRunVersion("HumanoidSteer-v0", "g1_steer.yaml", "g1_steer", "momentum_wbc",
                             "spatial", pushes=True, stride_seconds=0.33),
}
#: every configuration by the ``version`` key the registry passes: those of
#: :data:`VERSIONS`, and ``steer-<key>`` for those of :data:`STEER_VERSIONS`
ALL_VERSIONS: dict[str, HumanoidRunVersion] = {
    **VERSIONS, **{f"steer-{k}": v for k, v in STEER_VERSIONS.items()}}


def registered_version(env_id: str) -> HumanoidRunVersion:
    """The :class:`HumanoidRunVersion` the registered id ``env_id`` makes (its
    ``gym.spec(env_id).kwargs["version"]``, a key of :data:`ALL_VERSIONS` or a version);
    :class:`ValueError` naming ``env_id`` when it is not registered or is not a
    ``HumanoidRunEnv`` configuration."""
    try:
        spec = gym.spec(env_id)
    except gym.error.Error as err:
        raise ValueError(f"{env_id!r} is not a registered environment ({err})") from None
    version = (spec.kwargs or {}).get("version")
    if isinstance(version, str):
        version = ALL_VERSIONS.get(version)
    if not isinstance(version, HumanoidRunVersion):
        raise ValueError(f"{env_id!r} is not a HumanoidRun version")
    return version


#: The ``info`` keys of ``reset`` (:meth:`HumanoidRunEnv.reset`; the energy template adds
#: ``energy``)
RESET_INFO: dict[str, Doc] = {
    "apex_speed": Doc("m/s", "forward CoM speed of the start apex (the requested one)"),
    "target_speed": INFO_DOCS["target_speed"],
    "apex_height": Doc("m", "CoM height of the start apex"),
}
#: The ``info`` keys of every ``step`` (:meth:`HumanoidRunEnv.step`); the version adds
#: :data:`CONTROLLER_INFO`, :data:`PUSH_INFO` and :data:`ENERGY_INFO`
STEP_INFO: dict[str, Doc] = {
    "next_apex_speed": Doc("m/s", "forward CoM speed measured at the apex the stride ends "
                                  "at (NaN where none was reached)"),
    **shared_info("target_speed", "next_target_speed", "touchdown_angle"),
    "measured_touchdown_angle": Doc("rad", "CoM-to-sole angle from the horizontal at the "
                                           "measured touchdown"),
    "action_clipped": INFO_DOCS["action_clipped"],
    "apex_height": Doc("m", "CoM height at the apex the stride ends at (NaN where none "
                            "was reached)"),
    "flight_time": Doc("s", "time with both soles unloaded within the stride: the end of "
                            "the flight it starts in plus the start of the one it ends in"),
    "stance_time": Doc("s", "controller touchdown to lift-off"),
    "slip_prediction": Doc("m/s", "the template's next apex speed from the same apex speed "
                                  "and angle (NaN where the template fails)"),
    "peak_ground_force": Doc("N", "largest total normal force of the floor on the feet"),
    "qp_failures": Doc("", "ticks whose QP failed (the last valid torques were sent)"),
    "joint_limit_fallbacks": Doc("", "ticks solved only without the joint-limit "
                                     "constraints"),
    "torque_saturation_time": Doc("s", "time with any joint within 1 % of its torque limit"),
    "peak_torque_ratio": Doc("", "largest joint torque over its limit"),
    "status": INFO_DOCS["status"],
    "tracking_error": INFO_DOCS["tracking_error"],
    **shared_info("reward_tracking", "reward_failure"),
    "sim_time": Doc("s", "simulated time since reset"),
    "is_success": INFO_DOCS["is_success"],
}
#: The ``info`` keys of the ``momentum_wbc`` controller
CONTROLLER_INFO: dict[str, Doc] = {
    "angular_momentum_touchdown": Doc("kg m^2/s", "centroidal angular momentum about the "
                                                  "CoM in world axes at the controller's "
                                                  "touchdown (NaN where not reached)"),
    "angular_momentum_liftoff": Doc("kg m^2/s", "the same at the controller's lift-off "
                                                "(NaN where not reached)"),
}
#: The ``info`` key of the versions with pushes
PUSH_INFO: dict[str, Doc] = {
    "push_impulse": Doc("N s", "total impulse (world frame) of the pushes scheduled for "
                               "the stride"),
}
#: The ``info`` keys of the energy template
ENERGY_INFO: dict[str, Doc] = {
    "energy": Doc("J", "the CoM's `m g z + m v^2 / 2` at the apex the observation shows"),
    "next_energy": Doc("J", "`E'`, the energy the stride was asked to end with"),
}
#: The outcomes of a stride of the robot; every one but ``ok`` terminates the episode
STATUS_DOCS: dict[str, str] = {
    "ok": "the robot reached the next flight apex",
    "backward": "the next apex has a negative forward speed",
    "fall_pelvis_height": "the pelvis went below the fall height (default 0.4 m)",
    "fall_trunk_tilt": "the pelvis z axis tilted over the fall angle (default 45 deg) from "
                       "the vertical (a yaw does not count)",
    "fall_body_contact": "a body other than the feet reached the floor, or a knee came "
                         "within the knee height (default 0.03 m) of it",
    "timeout": "no apex followed within `max_stride_seconds`",
}


#: The ``info`` keys of ``reset`` on the spatial template (``HumanoidSteer-v0``)
STEER_RESET_INFO: dict[str, Doc] = {
    "apex_speed": RESET_INFO["apex_speed"],
    "target_speed": RESET_INFO["target_speed"],
    "target_heading_change": Doc("rad", "target heading change of the first stride"),
    "heading": Doc("rad", "the start heading, world yaw of the apex velocity, "
                          "counter-clockwise from above"),
    "apex_position": Doc("m", "world horizontal position `(x, y)` of the CoM at the start "
                              "apex"),
    "com_position": Doc("m", "world position of the CoM at the start apex"),
    "apex_height": RESET_INFO["apex_height"],
}
#: The ``info`` keys of every ``step`` on the spatial template (with those of
#: :data:`CONTROLLER_INFO` and :data:`PUSH_INFO`)
STEER_STEP_INFO: dict[str, Doc] = {
    "apex_speed": Doc("m/s", "forward CoM speed along the heading at the apex the stride "
                             "starts from"),
    "next_apex_speed": Doc("m/s", "forward CoM speed along the heading at the apex the "
                                  "stride ends at (NaN where none was reached)"),
    "heading_change": Doc("rad", "the robot's heading change `dtheta` over the stride, in "
                                 "(-pi, pi] (NaN where no next apex was reached)"),
    "heading_change_prediction": Doc("rad", "the template's heading change for the same "
                                            "apex speed and action (NaN where it fails)"),
    "target_speed": INFO_DOCS["target_speed"],
    "target_heading_change": SPATIAL_INFO["target_heading_change"],
    "next_target_speed": INFO_DOCS["next_target_speed"],
    "next_target_heading_change": SPATIAL_INFO["next_target_heading_change"],
    "touchdown_angle": INFO_DOCS["touchdown_angle"],
    "azimuth": SPATIAL_INFO["azimuth"],
    "action_clipped": INFO_DOCS["action_clipped"],
    "heading": Doc("rad", "the run's heading after the stride: world yaw of the apex "
                          "velocity less the sway towards the next stance sole"),
    "apex_position": Doc("m", "world horizontal position `(x, y)` of the CoM at the apex "
                              "the stride ends at (NaN where none was reached)"),
    "com_position": Doc("m", "world position of the CoM at the end of the stride"),
    "foot_position": Doc("m", "world horizontal position `(x, y)` of the stance sole "
                              "(NaN where the stride had no touchdown)"),
    "stride_time": SPATIAL_INFO["stride_time"],
    "velocity_error": SPATIAL_INFO["velocity_error"],
    "speed_error": SPATIAL_INFO["speed_error"],
    "heading_error": SPATIAL_INFO["heading_error"],
    "yaw_momentum_touchdown": Doc("kg m^2/s", "the vertical component of the centroidal "
                                              "angular momentum at the controller's "
                                              "touchdown (NaN where not reached)"),
    "yaw_momentum_liftoff": Doc("kg m^2/s", "the same at the controller's lift-off (NaN "
                                            "where not reached)"),
    "peak_yaw_moment_ratio": Doc("", "the largest yaw moment the QP asked of the stance "
                                     "sole over what friction at its corners gives, "
                                     "`abs(M_z) / (mu f_z r)` with `r` the sole's "
                                     "half-diagonal, over the ticks the sole carries a "
                                     "tenth of the weight or more (NaN without one)"),
    **{k: STEP_INFO[k] for k in (
        "measured_touchdown_angle", "apex_height", "flight_time", "stance_time",
        "peak_ground_force", "qp_failures", "joint_limit_fallbacks",
        "torque_saturation_time", "peak_torque_ratio", "status", "sim_time")},
    "slip_prediction": Doc("m/s", "the template's next apex speed from the same apex speed "
                                  "and action (NaN where the template fails)"),
    "tracking_error": Doc("", "`velocity_error / v*` (NaN on a failed stride)"),
    **shared_info("reward_tracking", "reward_failure"),
    "is_success": Doc("", "whether every stride of the episode so far succeeded with "
                          "`velocity_error / v*` within `SUCCESS_TOLERANCE` (5 %)"),
}


def parse_pushes(pushes: Any) -> list[tuple[int, float, np.ndarray]]:
    """Check a ``pushes`` reset option and return ``(stride, time, impulse)`` tuples.

    Raises:
        ValueError: naming the push and the field that is not a non-negative integer
            stride, a finite non-negative time [s] or three finite impulse components.
    """
    if isinstance(pushes, str | bytes | Mapping) or not isinstance(pushes, Sequence):
        raise ValueError(f"pushes must be a list of dicts, got {pushes!r}")
    out = []
    for i, push in enumerate(pushes):
        if not isinstance(push, Mapping):
            raise ValueError(f"pushes[{i}] must be a dict with {sorted(_PUSH_KEYS)}, "
                             f"got {push!r}")
        keys = set(push)
        if keys != _PUSH_KEYS:
            raise ValueError(f"pushes[{i}] must have exactly the keys {sorted(_PUSH_KEYS)}, "
                             f"got {sorted(map(str, keys))}")
        stride = push["stride"]
        if isinstance(stride, bool) or not isinstance(stride, int | np.integer) or stride < 0:
            raise ValueError(f"pushes[{i}].stride must be an integer >= 0, got {stride!r}")
        t = push["time"]
        if isinstance(t, bool) or not isinstance(t, int | float | np.number) or not (
                math.isfinite(float(t)) and float(t) >= 0.0):
            raise ValueError(f"pushes[{i}].time must be a finite number >= 0 [s], got {t!r}")
        try:
            impulse = np.asarray(push["impulse"], dtype=float)
        except (TypeError, ValueError):
            impulse = None
        if impulse is None or impulse.shape != (3,) or not np.all(np.isfinite(impulse)):
            raise ValueError(f"pushes[{i}].impulse must be three finite numbers [N s], "
                             f"got {push['impulse']!r}")
        out.append((int(stride), float(t), impulse))
    return out


class HumanoidRunEnv(PlanarStrideTask, SpatialStrideTask, gym.Env):
    """The G1 running stride by stride (see the module docstring).

    Args:
        run_config: path of the running config (default the version's, in
            ``configs/humanoid/``).
        params: the SLIP set (name or YAML path) giving the template and the bounds, or
            a :class:`SlipParams` (then the bounds of the run config's SLIP set; not with
            the energy template, whose policy is a section of the set); default the SLIP
            set the run config names (its ``slip_set``); another set must have the same
            template parameters (the robot is what it is).
        speed_range, target_band, target_hold_strides, failure_penalty: as in
            ``SlipReturnMap-v0``.
        max_stride_seconds: simulated time [s] after which a stride without apex fails.
        render_mode: ``None``, ``"human"`` (MuJoCo's viewer), ``"rgb_array"`` (a frame per
            stride, for ``RecordVideo``) or ``"rgb_array_list"`` (every frame, for a
            smooth video); ``width``/``height`` of the frames. ``target_band`` also sets
            the ``rgb_array`` frame rate (module docstring).
        max_episode_steps: the episode horizon of the failure penalty when no
            ``TimeLimit`` is around the env (``gym.make`` applies one and that one counts).
        version: a key of :data:`ALL_VERSIONS` (``"v0"``, ``"v1"``, ``"v2"``, ``"v3"``,
            ``"steer-v0"``) or a :class:`HumanoidRunVersion`: the controller, the template
            kind, the pushes and the defaults of ``run_config`` and ``params``.
        target_heading_max: spatial template: the largest turn [rad] a drawn target asks
            of a stride, in ``(0, pi]`` (default :data:`TARGET_HEADING_MAX`, 8 deg); a
            target schedule is not limited by it.

    The run config must configure the version's controller and nothing it leaves unused
    (the ``momentum_wbc`` QP needs a ``momentum_wbc`` section, Placo's ``DynamicsSolver``
    refuses one), and the energy template a stance with ``energy_regulation: push``.
    The env holds a MuJoCo model and a Placo solver: it cannot be pickled or
    deep-copied (a ``TypeError`` says so); make another one instead.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["human", "rgb_array", "rgb_array_list"], "render_fps": 30}
    RESET_INFO = RESET_INFO
    STEP_INFO = STEP_INFO
    STATUS_DOCS = STATUS_DOCS
    #: frames per second of simulated time in ``rgb_array_list`` and ``human`` modes
    frame_fps = 30.0
    DEFAULT_HORIZON = 60
    #: ``success_tolerance``: the relative tracking error every stride of a successful
    #: episode stays within (``info["is_success"]``), the 5 % band the span benchmark
    #: counts a hold settled in
    SUCCESS_TOLERANCE = 0.05

    def __init__(
        self,
        run_config: str | Path | None = None,
        params: str | Path | SlipParams | None = None,
        speed_range: tuple[float, float] | None = None,
        target_band: tuple[float, float] | None = None,
        target_hold_strides: int = 5,
        failure_penalty: float = 1.0,
        max_stride_seconds: float = 2.0,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
        max_episode_steps: int | None = None,
        version: str | HumanoidRunVersion = "v0",
        target_heading_max: float | None = None,
    ) -> None:
        if isinstance(version, str) and version in ALL_VERSIONS:
            version = ALL_VERSIONS[version]
        elif not isinstance(version, HumanoidRunVersion):
            raise ValueError(f"version must be one of {sorted(ALL_VERSIONS)} or a "
                             f"HumanoidRunVersion, got {version!r:.80}")
        #: the configuration this env runs
        self.version = version
        #: the kind of its template (``env.unwrapped.template``)
        self.template_kind = version.template
        spatial = version.template == "spatial"
        #: the task's pieces of the template (observation, action, targets, info keys)
        self._task = SpatialStrideTask if spatial else PlanarStrideTask
        self.OBSERVATION_DOC, self.ACTION_DOC = self._task.OBSERVATION_DOC, self._task.ACTION_DOC
        self._init_episode_horizon(max_episode_steps)

        if render_mode is not None and not (isinstance(render_mode, str)
                                            and render_mode in self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None, 'human', 'rgb_array' or "
                             f"'rgb_array_list', got {render_mode!r:.80}")
        if render_mode in ("rgb_array", "rgb_array_list"):
            select_gl_backend()  # before the first reset imports MuJoCo
        if number_arg("max_stride_seconds", max_stride_seconds) <= 0.0:
            raise ValueError(f"max_stride_seconds must be > 0, got {max_stride_seconds!r}")
        width, height = int_arg("width", width, 1, 16384), int_arg("height", height, 1, 16384)
        if run_config is not None and not isinstance(run_config, str | Path):
            raise TypeError(f"run_config must be a path or None, got {run_config!r:.80}")
        if run_config is None:
            run_config = CONFIG_DIR / "humanoid" / version.run_config
        if params is not None and not isinstance(params, str | Path | SlipParams):
            raise TypeError(f"params must be a SlipParams or the name of a SLIP set, got "
                            f"{params!r:.80}")
        try:
            self.run_config = load_run_config(run_config)
        except (OSError, ValueError) as err:
            raise ValueError(f"run_config: {err}") from None
        #: the SLIP set the run config names (its ``slip_set``; the default of ``params``)
        self.PARAMS = self.run_config.humanoid.slip_set
        explicit = params is not None
        params = self.PARAMS if params is None else params
        try:
            slip = load_slip_config(self.PARAMS if isinstance(params, SlipParams) else params)
        except (ValueError, FileNotFoundError) as err:
            raise ValueError(f"params: {err}") from None
        if isinstance(params, SlipParams) and params != slip.params:
            raise ValueError(f"params {params} differ from the G1 template {slip.params}")
        if target_band is None and speed_range is not None:
            # the target band defaults to the start range: say which argument is bad
            speed_pair_arg("speed_range", speed_range, slip.params.max_apex_speed)
        if explicit and slip.params != self.run_config.humanoid.slip:
            # the robot's controller tracks the run config's template: another set's
            # predictions and bounds would be of a template it does not run
            raise ValueError(
                f"params: the SLIP set {params!r} ({slip.params}) differs from the run "
                f"config's template, the SLIP set {self.PARAMS!r} it names "
                f"({self.run_config.humanoid.slip})"
            )
        # the targets are those the template reaches, within its bounds
        cfg = task_config(slip.params, slip.angle_min, slip.angle_max,
                          (slip.target_min, slip.target_max) if speed_range is None
                          else speed_range, slip.azimuth_max)
        samples = _SPATIAL_SAMPLES if spatial else _REACHABLE_SAMPLES
        band = check_task_options(cfg, None, [], target_hold_strides, failure_penalty,
                                  samples, 2, target_band)
        self._init_task(cfg, band, target_hold_strides, failure_penalty, samples,
                        self.SUCCESS_TOLERANCE, render_mode)
        self._angle_lo, self._angle_hi = self._init_spaces(cfg)
        #: the robot's mean stride time [s] over the target band (``rgb_array`` draws one
        #: frame per stride at ``render_fps = 1 / stride_seconds``)
        self.stride_seconds = self._stride_seconds()
        if render_mode in ("rgb_array_list", "human"):
            fps = self._frame_rate()
        elif render_mode == "rgb_array":
            fps = 1.0 / self.stride_seconds
        else:
            fps = stride_rate(self.slip_params, cfg, self._angle_lo, self._angle_hi) or 2
        self.metadata = {**self.metadata, "render_fps": fps}
        self.max_stride_seconds = float(max_stride_seconds)
        self.width, self.height = int(width), int(height)
        self.runner = None
        #: called as ``frame_callback(runner)`` at 30 Hz of simulated time inside a step
        #: (video recording); None for none
        self.frame_callback = None
        self._renderer = None
        #: ``human``: the :class:`~slip_gym.humanoid_media.LiveViewer` showing the run
        #: (None before the first reset and without a display)
        self.viewer: LiveViewer | None = None
        self._viewer_warned = False
        self._frames: list[np.ndarray] = []
        self._check_controller(run_config)
        self._pushes: list[tuple[int, float, np.ndarray]] = []
        self._reset_options = frozenset({"apex_speed", "target_schedule"}
                                        | ({"pushes"} if version.pushes else set())
                                        | ({"heading"} if spatial else set()))
        #: the energy template's :class:`~slip_gym.slip.energy_policy.ApexHeightPolicy`
        #: (None on the conservative template)
        self.policy = None
        if version.template == "energy":
            self._setup_energy(run_config, params)
        if target_heading_max is not None:
            if not spatial:
                raise ValueError(f"target_heading_max: {version.name} runs straight ahead (the "
                                 f"{version.template} template has no heading change)")
            target_heading_max = number_arg("target_heading_max", target_heading_max)
            if not 0.0 < target_heading_max <= math.pi:
                raise ValueError(f"target_heading_max must be in (0, pi] rad, got "
                                 f"{target_heading_max!r}")
        #: spatial: the largest turn [rad] a drawn target asks of a stride
        self.target_heading_max = (None if not spatial else TARGET_HEADING_MAX
                                   if target_heading_max is None else target_heading_max)
        if spatial and not self.run_config.run.steering:
            raise ValueError(f"run config {run_config}: {version.name} follows the spatial "
                             "template, so its gait must steer (steering: true in its run "
                             "section)")

    def _check_controller(self, run_config: str | Path) -> None:
        """The run config configures the version's controller (``run_config``: its path,
        for the message)."""
        name, configured = self.version.controller, config_controller(self.run_config.humanoid)
        if name == "momentum_wbc" and configured != name:
            raise ValueError(f"run config {run_config} has no momentum_wbc section: "
                             f"{self.version.name} runs on the momentum-aware QP")
        if name != configured:
            raise ValueError(f"run config {run_config} has a {configured} section, which "
                             f"{self.version.name}'s {name} controller does not use")

    def _setup_energy(self, run_config: str | Path, params: str | Path | SlipParams) -> None:
        """The energy policy of the SLIP set ``params`` (its ``energy_policy`` section)
        and a stance that regulates to it (``energy_regulation: push``)."""
        if not isinstance(params, str | Path):
            raise TypeError(f"params must be the name or path of a SLIP set with an "
                            f"energy_policy section, got {params!r:.80}")
        policy = load_energy_policy(params)
        if policy is None:
            raise ValueError(f"params: the SLIP set {params!r} has no energy_policy section")
        if self.run_config.run.energy_regulation != "push":
            raise ValueError(f"run config {run_config}: {self.version.name} needs "
                             f"energy_regulation: push, got "
                             f"{self.run_config.run.energy_regulation!r}")
        policy.check_template(self.slip_params, self._angle_lo)
        self.policy = policy
        #: the energy [J] of the apex the observation shows
        self.energy = math.nan
        self._asked = math.nan

    # -- helpers ------------------------------------------------------------------------

    def _stride_seconds(self) -> float:
        """The robot's mean apex-to-apex time [s] over the target band ``[v_lo, v_hi]``,
        where the drawn targets lie::

            T = c / (v_hi - v_lo) * integral of T_slip(v) dv over [v_lo, v_hi]

        with ``T_slip`` the template's stride period at apex speed ``v``
        (:func:`~slip_gym.slip.analysis.stride_period`, trapezoids on 9 speeds; ``v_lo``
        alone for a one-speed band) and ``c`` the version's ``stride_time_ratio``, the
        robot's measured share of it, as a rate moviepy writes every frame at
        (:func:`~slip_gym.envs.stride_task.whole_frame_time`); the version's
        ``stride_seconds`` where it gives one."""
        if self.version.stride_seconds is not None:
            return whole_frame_time(self.version.stride_seconds)
        lo, hi = self.target_band
        speeds = np.linspace(lo, hi, 9) if hi > lo else np.array([lo])
        periods = np.array([stride_period(self.slip_params, float(v), self._angle_lo,
                                          self._angle_hi) for v in speeds])
        ok = np.isfinite(periods) & (periods > 0.0)
        if not ok.any():  # no template stride holds these speeds: 2 fps, as without render
            return 0.5
        if ok.all() and speeds.size > 1:
            mean = float(np.trapezoid(periods, speeds)) / (hi - lo)
        else:
            mean = float(periods[ok].mean())
        return whole_frame_time(self.version.stride_time_ratio * mean)

    def _frame_rate(self) -> float:
        """Frames per second of ``rgb_array_list``: the runner draws every ``round(1 /
        (frame_fps dt))`` ticks of ``dt``, so 1 / (that many ticks) [Hz] (30.3 at 1 kHz)."""
        # the model's timestep (G1Loop builds the model with these contact settings)
        dt = ContactSettings().timestep
        return 1.0 / (max(round(1.0 / (self.frame_fps * dt)), 1) * dt)

    # -- the template's task -----------------------------------------------------------

    def _init_spaces(self, cfg: Any) -> tuple[float, float]:
        return self._task._init_spaces(self, cfg)

    def _new_target(self, speed: float) -> Any:
        return self._task._new_target(self, speed)

    def _obs(self) -> np.ndarray:
        high = float(self.observation_space.high[0])
        v = min(max(self._apex_speed, 0.0), high)
        if self.template_kind == "spatial":
            return np.array([v, *self._target], dtype=np.float32)
        return np.array([v, self._target], dtype=np.float32)

    def _start_episode(self, options: dict[str, Any]) -> float:
        """The task's start from the checked reset ``options``; returns the start apex
        speed. Spatial: ``apex_speed`` (else uniform in ``speed_range``), ``heading``
        and the first target (``target_schedule``, else drawn)."""
        self._heading = 0.0
        return self._task._start_episode(self, options)

    def _target_interval(self, speed: float) -> tuple[float, float, bool]:
        if self.policy is not None:  # every speed of the band is a target at constant height
            return self.target_band[0], self.target_band[1], True
        return super()._target_interval(speed)

    def _apex_energy(self) -> float:
        """``m g z + m v^2 / 2`` [J] of the CoM now (at an apex)."""
        p = self.slip_params
        v, z = self.runner.apex_state()
        return p.mass * p.gravity * z + 0.5 * p.mass * v * v

    # -- gymnasium API ------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start the robot at a flight apex (see the module docstring for ``options``);
        on the energy template ``info["energy"]`` is the start apex's energy [J]."""
        check_seed(seed)
        options = check_options(options, self._reset_options)
        pushes = parse_pushes(options.pop("pushes")) if "pushes" in options else []
        super().reset(seed=seed)
        v0 = self._start_episode(options)
        self._start_runner(v0)
        self.runner.gait.angle_bounds = (self._angle_lo, self._angle_hi)
        self._frames = []
        if self.render_mode == "human":
            self._show(pace=False, new_episode=True)
        self._apex_speed, apex_height = self.runner.apex_state()
        info = {"apex_speed": self._apex_speed, "target_speed": self._target,
                "apex_height": apex_height}
        self._pushes = pushes
        self.runner.pushes = list(pushes)
        if self.policy is not None:
            self.energy = self._apex_energy()
            info["energy"] = self.energy
        if self.template_kind == "spatial":
            com = np.asarray(self.runner.robot.com_world(), float).copy()
            info = {"apex_speed": info["apex_speed"], "target_speed": self._target[0],
                    "target_heading_change": self._target[1], "heading": self._heading,
                    "apex_position": com[:2].copy(), "com_position": com,
                    "apex_height": info["apex_height"]}
        return self._obs(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.runner is None:
            raise RuntimeError("call reset() before step()")
        self._check_not_ended()
        if self.template_kind == "spatial":
            return self._step_spatial(action)
        index = self._strides
        angle, clipped = self._clip_angle(action)
        v, target = self._apex_speed, self._target
        energy = self._stride_energy(v, target)
        prediction = self._prediction(v, angle, energy) if v > 0 else math.nan
        stride = self.runner.run_stride(angle, max_seconds=self.max_stride_seconds,
                                        frame_callback=self._stride_frame_callback(),
                                        fps=self.frame_fps, energy=energy)
        status = stride_status(stride.status, stride.next_apex_speed)
        ok = status == "ok"
        if ok:
            self._apex_speed = stride.next_apex_speed
            tracking_error = abs(stride.next_apex_speed - target) / target
        else:
            tracking_error = math.nan
        # a measured apex speed outside the template's range draws from its nearest end
        score = self._score_stride(ok, tracking_error,
                                   min(max(self._apex_speed, 0.0), self.slip_params.max_apex_speed))
        reward_tracking, reward_failure = score[:2]
        info = {
            **self._stride_info(stride.next_apex_speed, target, angle),
            **self._robot_info(stride, status),
            "action_clipped": clipped,
            "slip_prediction": prediction,
            "tracking_error": tracking_error,
            "reward_tracking": reward_tracking,
            "reward_failure": reward_failure,
        }
        info.update(self._version_info(index, stride, ok))
        return self._step_result(info, score)

    def _robot_info(self, stride: Any, status: str) -> dict[str, Any]:
        """The ``info`` keys of what the robot measured in ``stride``."""
        return {
            "measured_touchdown_angle": stride.measured_touchdown_angle,
            "apex_height": stride.next_apex_height,
            "flight_time": stride.flight_time,
            "stance_time": stride.stance_time,
            "peak_ground_force": stride.peak_force,
            "qp_failures": stride.qp_failures,
            "joint_limit_fallbacks": stride.joint_limit_fallbacks,
            "torque_saturation_time": stride.saturation_time,
            "peak_torque_ratio": stride.peak_torque_ratio,
            "status": status,
            "sim_time": self.runner.t,
        }

    def _version_info(self, index: int, stride: Any, ok: bool) -> dict[str, Any]:
        """The ``info`` keys of the controller, the pushes and the template for stride
        ``index`` (0-based), ``ok`` or failed, as the runner recorded it (``stride``)."""
        info: dict[str, Any] = {}
        if self.version.controller == "momentum_wbc":
            info["angular_momentum_touchdown"] = np.asarray(stride.angular_momentum_touchdown,
                                                            dtype=float).copy()
            info["angular_momentum_liftoff"] = np.asarray(stride.angular_momentum_liftoff,
                                                          dtype=float).copy()
        if self.version.pushes:
            info["push_impulse"] = sum((p[2] for p in self._pushes if p[0] == index),
                                       np.zeros(3))
        if self.policy is not None:
            if ok:
                self.energy = self._apex_energy()
            info["energy"] = self.energy
            info["next_energy"] = self._asked  # what this stride asked for (_stride_energy)
        return info

    def info_docs(self, at: str) -> dict[str, Doc]:
        """The ``info`` keys of ``reset`` (``at="reset"``) or ``step`` (``"step"``) on this
        version, each with its unit and meaning."""
        spatial = self.version.template == "spatial"
        if at in ("reset", "step"):
            docs = dict({"reset": STEER_RESET_INFO, "step": STEER_STEP_INFO}[at] if spatial
                        else {"reset": RESET_INFO, "step": STEP_INFO}[at])
        else:
            docs = dict(super().info_docs(at))  # the message naming a bad `at`
        energy = self.version.template == "energy"
        if at == "reset":
            return docs | ({"energy": Doc("J", "the CoM's `m g z + m v^2 / 2` at the start "
                                               "apex")} if energy else {})
        if self.version.controller == "momentum_wbc":
            docs |= CONTROLLER_INFO
        if self.version.pushes:
            docs |= PUSH_INFO
        return docs | (ENERGY_INFO if energy else {})

    def _start_runner(self, apex_speed: float) -> None:
        """:attr:`runner` at the start of an episode from an apex of ``apex_speed`` [m/s]
        (on the energy template, at the policy's energy for that speed; spatial: at the
        episode's start heading): built at the first reset, restarted on its model and
        robot at the later ones."""
        energy = None if self.policy is None else float(
            self.policy.energy_at(apex_speed, self.slip_params))
        heading = self._heading
        if self.runner is None:
            self.runner = G1Runner(self.run_config, initial_speed=apex_speed,
                                   initial_energy=energy, controller=self.version.controller,
                                   initial_heading=heading)
        else:
            gait = RunGait(self.run_config.run, apex_speed, energy)
            gait.initial_heading = heading
            self.runner.restart(gait)

    def _stride_energy(self, apex_speed: float, target: float) -> float | None:
        """The energy [J] the coming stance regulates to (None: the template's ``E``)."""
        if self.policy is None:
            return None
        self._asked = float(self.policy.next_energy(apex_speed, target, self.slip_params))
        return self._asked

    def _prediction(self, apex_speed: float, angle: float, energy: float | None) -> float:
        """The template's next apex speed [m/s] for this stride (``slip_prediction``)."""
        if self.policy is None:
            return float(return_map(apex_speed, angle, self.slip_params)[0])
        return float(energy_return_map(apex_speed, angle, energy, self.slip_params,
                                       energy=self.energy)[0])

    def _stride_frame_callback(self) -> Any:
        """What the runner calls at ``frame_fps`` inside a step: the user's
        ``frame_callback`` and, in ``rgb_array_list`` mode, a frame for :meth:`render`
        (``human``: the viewer shows the state, in simulated time)."""
        if self.render_mode == "rgb_array_list":
            def draw(runner: Any) -> None:
                self._frames.append(self._draw())
        elif self.render_mode == "human":
            def draw(runner: Any) -> None:
                self._show(pace=True)
        else:
            return self.frame_callback
        user = self.frame_callback

        def callback(runner: Any) -> None:
            draw(runner)
            if user is not None:
                user(runner)

        return callback

    def set_target(self, target_speed: float,
                   target_heading_change: float | None = None) -> np.ndarray:
        """Replace the coming stride's target (a command, for a user or a path follower
        steering the run live): ``target_speed`` [m/s] and, on the spatial template,
        ``target_heading_change`` [rad]. The target drawn or scheduled for the strides
        after it is unchanged. Returns the observation with the new target.

        Raises:
            ValueError: a speed outside ``(0, max_apex_speed]``, a heading change not
                finite or over pi, or one given (missing) on a planar (spatial) template.
        """
        if self.runner is None:
            raise RuntimeError("call reset() before set_target()")
        v_max = self.slip_params.max_apex_speed
        speed = number_arg("target_speed", target_speed)
        if not 0.0 < speed <= v_max:
            raise ValueError(f"target_speed must be in (0, {v_max:.6g}] m/s, got "
                             f"{target_speed!r}")
        spatial = self.template_kind == "spatial"
        if spatial != (target_heading_change is not None):
            raise ValueError(f"the {self.template_kind} template's target "
                             f"{'needs' if spatial else 'has no'} target_heading_change")
        if spatial:
            turn = number_arg("target_heading_change", target_heading_change)
            if abs(turn) > math.pi:
                raise ValueError(f"target_heading_change must be within +-pi rad, got "
                                 f"{target_heading_change!r}")
            self._target = (speed, turn)
        else:
            self._target = speed
        return self._obs()

    def _step_spatial(self, action: Any) -> tuple[np.ndarray, float, bool, bool,
                                                   dict[str, Any]]:
        """:meth:`step` on the spatial template: the action ``[touchdown_angle, azimuth]``,
        the robot's heading change against the target's (:data:`STEER_STEP_INFO`)."""
        index = self._strides
        angle, azimuth, clipped = self._clip_action(action)
        v, (target_speed, target_turn) = self._apex_speed, self._target
        heading = self._heading
        if v > 0:
            prediction, predicted_turn = (float(x) for x in return_map_3d(
                v, angle, azimuth, self.slip_params)[:2])
        else:
            prediction = predicted_turn = math.nan
        stride = self.runner.run_stride(angle, max_seconds=self.max_stride_seconds,
                                        frame_callback=self._stride_frame_callback(),
                                        fps=self.frame_fps, azimuth=azimuth)
        status = stride_status(stride.status, stride.next_apex_speed)
        ok = status == "ok"
        com = np.asarray(self.runner.robot.com_world(), float).copy()
        if ok:
            v_next = stride.next_apex_speed
            turn = float(wrap_angle(stride.next_heading - heading))
            error = velocity_error(v_next, turn, target_speed, target_turn)
            speed_error = v_next - target_speed
            heading_error = float(wrap_angle(turn - target_turn))
            self._apex_speed = float(v_next)
            self._heading = float(wrap_angle(stride.next_heading))
            apex_position = com[:2].copy()
        else:
            turn = error = speed_error = heading_error = math.nan
            apex_position = np.full(2, math.nan)
        touched = math.isfinite(stride.t_touchdown)
        foot = (self.runner.sole_hold[stride.side][:2].copy() if touched
                else np.full(2, math.nan))
        score = self._score_stride(ok, error / target_speed,
                                   min(max(self._apex_speed, 0.0),
                                       self.slip_params.max_apex_speed))
        reward_tracking, reward_failure = score[:2]
        info = {
            "apex_speed": v,
            "next_apex_speed": stride.next_apex_speed,
            "heading_change": turn,
            "heading_change_prediction": predicted_turn,
            "target_speed": target_speed,
            "target_heading_change": target_turn,
            "next_target_speed": self._target[0],
            "next_target_heading_change": self._target[1],
            "touchdown_angle": angle,
            "azimuth": azimuth,
            "action_clipped": clipped,
            "heading": self._heading,
            "apex_position": apex_position,
            "com_position": com,
            "foot_position": foot,
            "stride_time": stride.t_end - stride.t_start if ok else math.nan,
            "velocity_error": error,
            "speed_error": speed_error,
            "heading_error": heading_error,
            "yaw_momentum_touchdown": float(stride.angular_momentum_touchdown[2]),
            "yaw_momentum_liftoff": float(stride.angular_momentum_liftoff[2]),
            "peak_yaw_moment_ratio": stride.peak_yaw_moment_ratio,
            **self._robot_info(stride, status),
            "slip_prediction": prediction,
            "tracking_error": error / target_speed,
            "reward_tracking": reward_tracking,
            "reward_failure": reward_failure,
        }
        info.update(self._version_info(index, stride, ok))
        return self._step_result(info, score)

    def render(self) -> np.ndarray | list[np.ndarray] | None:
        """``rgb_array``: the current state as one frame; ``rgb_array_list``: the frames
        drawn since the last call (the current state where there are none); ``human``:
        the viewer shows the current state (it shows every frame of the steps and the
        reset by itself) and None is returned."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        if self.runner is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "human":
            self._show(pace=False)
            return None
        if self.render_mode == "rgb_array_list":
            frames = self._frames or [self._draw()]
            self._frames = []
            return frames
        return self._draw()

    def _show(self, pace: bool, new_episode: bool = False) -> None:
        """``human``: the viewer (opened on the first call, again after its model
        changed) shows the runner's state; with ``pace`` in simulated time. Without a
        display, one warning and nothing shown (the env runs as without a render mode,
        so that Gymnasium's ``check_env`` passes on a server)."""
        if self.viewer is not None and self.viewer.model is not self.runner.model:
            self.viewer.close()
            self.viewer = None
        if self.viewer is None:
            if not has_display():
                if not self._viewer_warned:
                    gym.logger.warn("render_mode='human' opens MuJoCo's viewer, which needs a "
                                    "display, and DISPLAY is not set: nothing is shown (run "
                                    "under a desktop or xvfb-run)")
                    self._viewer_warned = True
                return
            self.viewer = LiveViewer(self.runner.model)
        if new_episode:
            self.viewer.restart_clock()
        self.viewer.show(self.runner.data, self.runner.t, pace=pace)

    def _draw(self) -> np.ndarray:
        """The current state as one RGB frame (height, width, 3)."""
        if self._renderer is None or self._renderer_model is not self.runner.model:
            self._close_renderer()
            self._renderer = offscreen_renderer(self.runner.model, self.height, self.width)
            self._renderer_model = self.runner.model
            self._camera = free_camera(2.4)
        follow_pelvis(self._camera, self.runner.data)
        self._renderer.update_scene(self.runner.data, camera=self._camera)
        return self._renderer.render().copy()

    def __reduce_ex__(self, protocol: Any) -> Any:
        refuse_copy(self)

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def close(self) -> None:
        """Free the offscreen renderer and close the viewer's window."""
        self._close_renderer()
        if self.viewer is not None:
            self.viewer.close()
            self.viewer = None
