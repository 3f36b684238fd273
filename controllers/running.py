"""Running: the G1 on one leg per stance, each stride placed by a touchdown angle.

A stride runs from one flight apex to the next. At the apex the touchdown angle
``alpha`` (from the horizontal, running direction +x) fixes where the next stance sole
lands, relative to the CoM at the predicted touchdown time ``T``::

    z_CoM(T) = l0 sin(alpha),  p_sole = p_CoM(T) + (l0 cos(alpha), s d + k_y v_y, -l0 sin(alpha))

(``s`` = +1 left, -1 right, ``d`` the lateral offset [m], ``k_y`` [s] a lateral velocity
gain), the sagittal part being equation (3) of :mod:`controllers.slip_embedding`.

Stance (one sole a contact). The sagittal CoM (x, z) follows the template from the
measured touchdown state: :class:`StanceReference` of the SLIP with its foot at
``(x_sole, y_CoM, 0)``, so the sagittal reference is exactly the template's stance
(energy regulated to ``E``, ``regulation: bottom``). The lateral CoM follows the same
leg force pointed at the real sole (no moment about the CoM)::

    y'' = (z'' + g) (y - y_sole) / z,

integrated along the sagittal reference. Lift-off when the robot's sagittal virtual
leg reaches ``l0`` while extending (after ``liftoff_min_fraction`` of the template
stance), or ``liftoff_timeout`` after the template's lift-off.

Swing. The leg that lifts off *trails*: a world-frame quintic from its lift-off state up
to ``swing_height`` within ``lift_time``, moving forward at ``trailing_speed_ratio``
times the CoM's speed (0: it stays where it is, so in flight it swings back relative to
the hip while the touchdown leg swings forward); at the next touchdown it is replanned
to arrive under the CoM at the template's lift-off, moving with the CoM. At lift-off the
other leg takes over: a quintic from its trailing curve to the touchdown point above,
replanned at the apex with the agent's angle, arriving with zero horizontal speed and
the CoM's vertical speed. The pelvis is held upright (yaw optionally free), the waist at
its posture, the arms more loosely (``arm_weight``); torque limits are the URDF's,
enforced by the QP. Each stride is recorded as a :class:`Stride`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from slip_gym.config import CONFIG_DIR, check_keys, load_yaml
from slip_gym.controllers.g1_loop import G1Loop, HumanoidConfig, humanoid_config_from_dict
from slip_gym.controllers.slip_embedding import StanceReference, SwingTrajectory, time_to_height
from slip_gym.robots import g1

__all__ = ["PUSH_DURATION", "G1Runner", "RunConfig", "RunSettings", "Stride", "load_run_config"]

#: A push's impulse is applied at the pelvis as a constant force over this time [s].
PUSH_DURATION = 0.1

_SIGN = {"left": 1.0, "right": -1.0}
_OTHER = {"left": "right", "right": "left"}


@dataclass(frozen=True)
class RunSettings:
    """Running settings (see ``configs/humanoid/g1_run.yaml``): speeds [m/s], angles
    [rad], lengths [m], gains and times [s]."""

    initial_speed: float = 1.5
    touchdown_angle: float = math.radians(80.0)
    lateral_offset: float = 0.06
    lateral_gain: float = 0.1
    swing_height: float = 0.08
    clearance: float = 0.02
    lift_time: float = 0.1
    initial_lateral_speed: float = 0.1
    initial_drop: float = 0.04
    touchdown_velocity_ratio: float = 1.0
    stance_foot_kp: float = 1000.0
    trailing_orientation_weight: float = 100.0
    fall_pelvis_height: float = 0.4
    fall_tilt_deg: float = 45.0
    fall_knee_height: float = 0.03
    joint_limit_fallback: bool = False
    free_trunk_yaw: bool = False
    arm_weight: float = -1.0
    energy_regulation: str = "bottom"
    trailing_speed_ratio: float = 1.0
    min_flight: float = 0.005
    liftoff_timeout: float = 0.05
    liftoff_min_fraction: float = 0.5
    first_side: str = "right"

    def __post_init__(self) -> None:
        if self.energy_regulation not in ("none", "touchdown", "bottom"):
            raise ValueError("RunSettings.energy_regulation must be none, touchdown or bottom, "
                             f"got {self.energy_regulation!r}")
        if self.first_side not in g1.SIDES:
            raise ValueError(f"RunSettings.first_side must be left or right, got "
                             f"{self.first_side!r}")
        if not 0.0 < self.touchdown_angle <= math.pi / 2:
            raise ValueError(f"RunSettings.touchdown_angle must be in (0, pi/2], got "
                             f"{self.touchdown_angle!r}")
        for name in ("initial_speed", "lateral_offset", "swing_height", "clearance",
                     "lift_time", "initial_lateral_speed", "initial_drop",
                     "touchdown_velocity_ratio", "stance_foot_kp",
                     "trailing_orientation_weight", "trailing_speed_ratio",
                     "min_flight", "liftoff_timeout", "liftoff_min_fraction",
                     "fall_pelvis_height", "fall_tilt_deg", "fall_knee_height"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"RunSettings.{name} must be finite and >= 0, got {value!r}")


@dataclass(frozen=True)
class RunConfig:
    humanoid: HumanoidConfig
    run: RunSettings


def load_run_config(path: str | Path | None = None) -> RunConfig:
    """Load ``configs/humanoid/g1_run.yaml`` (or ``path``) strictly."""
    path = Path(path) if path is not None else CONFIG_DIR / "humanoid" / "g1_run.yaml"
    data = load_yaml(path)
    section = dict(data.pop("run", None) or {})
    if "touchdown_angle_deg" in section:
        section["touchdown_angle"] = math.radians(float(section.pop("touchdown_angle_deg")))
    check_keys(section, set(RunSettings.__dataclass_fields__), f"{path}: run")
    run = RunSettings(**{
        k: v if isinstance(v, str | bool) else float(v) for k, v in section.items()
    })
    return RunConfig(humanoid_config_from_dict(data, str(path)), run)


@dataclass
class Stride:
    """One apex-to-apex stride as measured on the robot (SI units)."""

    apex_speed: float
    apex_height: float
    touchdown_angle: float
    side: str
    t_start: float
    t_touchdown: float = math.nan
    measured_touchdown_angle: float = math.nan  # CoM-to-sole angle at touchdown [rad]
    t_liftoff: float = math.nan
    t_end: float = math.nan
    next_apex_speed: float = math.nan
    next_apex_height: float = math.nan
    flight_time: float = 0.0  # both soles unloaded (MuJoCo forces), within the stride
    peak_force: float = 0.0  # largest total normal force [N]
    qp_failures: int = 0  # ticks whose QP failed (the last valid torques were sent)
    joint_limit_fallbacks: int = 0  # ticks solved only without Placo's joint limits
    saturation_time: float = 0.0  # any joint within 1 % of its torque limit
    peak_torque_ratio: float = 0.0
    other_foot_contacts: int = 0  # ticks the swing sole touched the floor during stance
    #: centroidal angular momentum [kg m^2/s] about the CoM, world axes, at the
    #: controller's touchdown and lift-off of this stride
    angular_momentum_touchdown: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    angular_momentum_liftoff: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    complete: bool = False
    status: str = "running"

    @property
    def stance_time(self) -> float:
        return self.t_liftoff - self.t_touchdown


class G1Runner(G1Loop):
    """The closed loop running stride by stride: :meth:`run_stride` takes a touchdown
    angle at an apex and simulates to the next apex."""

    def __init__(self, config: RunConfig, initial_speed: float | None = None) -> None:
        super().__init__(config.humanoid, "stand")
        self.mode = "run"
        self.run_cfg = config.run
        p = self.config.slip
        v0 = config.run.initial_speed if initial_speed is None else float(initial_speed)
        apex_z = float(p.apex_height(v0))
        com_z = float(self.robot.com_world()[2])  # CoM above the soles at the posture
        drop = max(apex_z - com_z, 0.0) + config.run.initial_drop
        self._place_initial_state(drop)
        self.data.qvel[0] = v0
        # towards the first stance sole, as in the symmetric gait
        self.data.qvel[1] = _SIGN[config.run.first_side] * config.run.initial_lateral_speed
        self.mujoco.mj_forward(self.model, self.data)
        q, qd = g1.mujoco_to_placo_state(self.data.qpos, self.data.qvel, self.index,
                                         self.nq, self.nv)
        self.wbc.set_state(q, qd)
        self._com_vel = np.asarray(self.robot.com_jacobian() @ qd)
        self.phases.contact = {"left": False, "right": False}
        self.angle = config.run.touchdown_angle
        self.td_side = config.run.first_side
        self.stance_side: str | None = None
        self._swing_t0 = {s: 0.0 for s in g1.SIDES}
        self._lateral_ref: np.ndarray | None = None
        self._apex_seen = True  # the run starts at an apex
        self.strides: list[Stride] = []
        self._stride: Stride | None = None
        self.in_flight = True
        self._t_event = 0.0
        self._stance = None
        self._fallback_tick = False
        #: pushes as (stride index, seconds after that stride's apex, impulse [N s])
        self.pushes: list[tuple[int, float, np.ndarray]] = []
        self._push_windows: list[tuple[float, float, np.ndarray]] = []
        #: time [s] spent per part of the ticks so far (``time.perf_counter``: on a core
        #: of its own, the CPU time): the whole tick, MuJoCo's step, building and
        #: solving the QP (the rest is Python)
        self.cpu_time = {"tick": 0.0, "mujoco_step": 0.0, "qp_build": 0.0, "qp_solve": 0.0}
        for side in g1.SIDES:
            self.wbc.set_contact(side, False)
        self.wbc.set_com_active(False)
        if config.run.free_trunk_yaw:
            # the pelvis keeps roll and pitch; its yaw is left to the hips, so the stance
            # sole is not asked for the yaw moment that holding it against the swinging
            # leg would need (MuJoCo's point contacts cannot always give it)
            self.wbc.free_trunk_yaw()
        if config.run.arm_weight >= 0.0:
            # arms held more loosely than the waist: the QP may swing them against the
            # legs' angular momentum (pitch); the waist keeps the upper-body weight
            self.wbc.set_arm_weight(config.run.arm_weight)
        trailing = _OTHER[self.td_side]
        self._plan_trailing(trailing, self._sole(trailing), np.zeros(3))
        self._plan_touchdown(self.td_side, self._sole(self.td_side), np.zeros(3))

    # -- planning ------------------------------------------------------------------------

    def _flight_left(self) -> float:
        """Predicted time [s] until the CoM comes down to the touchdown height."""
        p = self.config.slip
        com = self.robot.com_world()
        return max(time_to_height(float(com[2]), float(self._com_vel[2]),
                                  p.rest_length * math.sin(self.angle), p.gravity), 0.03)

    def _plan_touchdown(self, side: str, start: np.ndarray, start_vel: np.ndarray) -> None:
        p, run = self.config.slip, self.run_cfg
        com, v = self.robot.com_world(), self._com_vel
        T = self._flight_left()
        end = np.array([
            com[0] + v[0] * T + p.rest_length * math.cos(self.angle),
            com[1] + v[1] * T + _SIGN[side] * run.lateral_offset + run.lateral_gain * v[1],
            0.0,
        ])
        vz_td = float(v[2]) - p.gravity * T
        self._swing[side] = SwingTrajectory(
            start=np.asarray(start, float), end=end, duration=T, clearance=0.0,
            start_velocity=np.asarray(start_vel, float),
            end_velocity=np.array([0.0, 0.0, run.touchdown_velocity_ratio * min(vz_td, 0.0)]),
        )
        self._swing_t0[side] = self.t
        weight = self.wbc.gains.swing_weight
        self.wbc.set_swing_weights(side, weight, weight)

    def _plan_trailing(self, side: str, start: np.ndarray, start_vel: np.ndarray,
                       end_x: float | None = None, duration: float | None = None) -> None:
        """The trailing sole. At lift-off (``end_x`` None): a quintic that lifts it to
        ``swing_height`` within ``lift_time`` while moving forward at
        ``trailing_speed_ratio`` times the CoM's speed (then it moves on at that speed):
        in flight the trailing leg swings back relative to the hip while the touchdown
        leg swings forward, so their angular momenta about the CoM cancel. At touchdown:
        a quintic to ``end_x`` (under the CoM at the template's lift-off) in ``duration``,
        arriving at the CoM's speed."""
        run = self.run_cfg
        com, v = self.robot.com_world(), self._com_vel
        speed = float(v[0])
        if end_x is None:
            duration = run.lift_time
            speed *= run.trailing_speed_ratio
            end_x = float(start[0]) + speed * duration
        duration = max(float(duration), 0.03)
        end = np.array([end_x, com[1] + _SIGN[side] * run.lateral_offset, run.swing_height])
        self._swing[side] = SwingTrajectory(
            start=np.asarray(start, float), end=end, duration=duration,
            clearance=run.clearance, start_velocity=np.asarray(start_vel, float),
            end_velocity=np.array([speed, 0.0, 0.0]),
        )
        self._swing_t0[side] = self.t
        self._configure_swing(side, run.trailing_orientation_weight)

    def _configure_swing(self, side: str, orientation_weight: float) -> None:
        """A swinging sole's task weights: position ``swing_weight``, orientation as given
        (a trailing sole need not stay flat; the touchdown sole must)."""
        self.wbc.set_swing_weights(side, self.wbc.gains.swing_weight, orientation_weight)

    def _swing_state(self, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._swing[side].sample(self.t - self._swing_t0[side])

    def set_touchdown_angle(self, angle: float) -> None:
        """The agent's angle [rad] for the coming touchdown; in flight the swing sole is
        replanned from its current target state."""
        if not (math.isfinite(angle) and 0.0 < angle <= math.pi / 2):
            raise ValueError(f"touchdown angle must be in (0, pi/2], got {angle!r}")
        self.angle = float(angle)
        if self.in_flight:
            p, v, _ = self._swing_state(self.td_side)
            self._plan_touchdown(self.td_side, p, v)

    # -- events --------------------------------------------------------------------------

    def _start_stance(self) -> None:
        p, run = self.config.slip, self.run_cfg
        side = self.td_side
        sole = self._sole(side)
        sole[2] = 0.0
        com, v = self.robot.com_world(), self._com_vel.copy()
        foot = np.array([sole[0], com[1], 0.0])
        self._stance = StanceReference.from_touchdown(
            foot, com, np.array([v[0], 0.0, min(float(v[2]), -1e-3)]), p,
            regulation=run.energy_regulation,
        )
        self._lateral_ref = _lateral_reference(self._stance, float(com[1]), float(v[1]),
                                               float(sole[1]), p.gravity)
        self._sole_hold[side] = sole
        self.stance_side = side
        self.wbc.set_contact(side, True)
        self.wbc.set_foot_kp(side, run.stance_foot_kp)
        self.wbc.set_com_active(True)
        trailing = _OTHER[side]
        ps, vs, _ = self._swing_state(trailing)
        self._plan_trailing(trailing, ps, vs, end_x=float(self._stance.position[-1, 0]),
                            duration=self._stance.duration)
        self.in_flight = False
        self._t_event = self.t
        if self._stride is not None:
            self._stride.t_touchdown = self.t
            self._stride.measured_touchdown_angle = math.atan2(
                float(com[2]), float(sole[0] - com[0]))
            self._stride.angular_momentum_touchdown = self.angular_momentum()

    def _lifting_off(self, com: np.ndarray, since: float) -> bool:
        stance = self._stance
        r = com - stance.foot
        r[1] = 0.0
        extending = float(r @ self._com_vel) > 0.0
        reached = float(np.linalg.norm(r)) >= self.config.slip.rest_length
        if since >= self.run_cfg.liftoff_min_fraction * stance.duration and reached and extending:
            return True
        return since >= stance.duration + self.run_cfg.liftoff_timeout

    def _start_flight(self) -> None:
        lifted = self.stance_side
        self.wbc.set_contact(lifted, False)
        self.wbc.set_foot_kp(lifted, self.wbc.gains.foot_kp)
        self.wbc.set_com_active(False)
        self.in_flight = True
        self._t_event = self.t
        self._apex_seen = False
        new_td = _OTHER[lifted]
        ps, vs, _ = self._swing_state(new_td)
        self.td_side = new_td
        self._plan_touchdown(new_td, ps, vs)
        self._plan_trailing(lifted, self._sole(lifted), self._sole_velocity(lifted))
        self.stance_side = None
        if self._stride is not None:
            self._stride.t_liftoff = self.t
            self._stride.angular_momentum_liftoff = self.angular_momentum()

    # -- one tick ------------------------------------------------------------------------

    def step(self) -> None:
        """One 1 ms tick: events, task targets, QP, MuJoCo step, log."""
        tick_start = time.perf_counter()
        mj, model, data = self.mujoco, self.model, self.data
        forces, phase, com = self._sense()
        vz = float(self._com_vel[2])
        since = self.t - self._t_event
        ref = np.full(3, np.nan)
        if self.in_flight:
            landing = self.phases.contact[self.td_side] and vz < 0.0
            if landing and since >= self.run_cfg.min_flight:
                self._start_stance()
                since = 0.0
        elif self._lifting_off(com, since):
            self._start_flight()
            since = 0.0

        if self.in_flight:
            self.wbc.set_com_target(com)
        else:
            p_ref, v_ref, a_ref = self._stance.sample(since)
            y, vy, ay = _sample_lateral(self._lateral_ref, self._stance, since)
            p_ref = np.array([p_ref[0], y, p_ref[2]])
            v_ref = np.array([v_ref[0], vy, v_ref[2]])
            a_ref = np.array([a_ref[0], ay, a_ref[2]])
            ref = p_ref
            self.wbc.set_com_target(p_ref, v_ref, a_ref)
            self.wbc.set_foot_target(self.stance_side, self._sole_hold[self.stance_side])
        for side in g1.SIDES:
            if side != self.stance_side:
                self.wbc.set_foot_target(side, *self._swing_state(side))
        self.wbc.set_trunk_target(np.eye(3))

        result = self._solve()
        data.ctrl[self.index.mj_ctrl] = result.tau
        data.xfrc_applied[self.pelvis_id, :3] = self._push_force()
        step_start = time.perf_counter()
        mj.mj_step(model, data)
        cpu = self.cpu_time
        cpu["mujoco_step"] += time.perf_counter() - step_start
        cpu["qp_build"] += getattr(result, "build_cpu_time", 0.0)  # Placo's: in the solve
        cpu["qp_solve"] += result.solve_cpu_time
        self.t += model.opt.timestep

        stride = self._stride
        if stride is not None:
            dt = model.opt.timestep
            if forces["left"] <= 0.0 and forces["right"] <= 0.0:
                stride.flight_time += dt
            stride.peak_force = max(stride.peak_force, forces["left"] + forces["right"])
            stride.qp_failures += int(not result.ok)
            stride.joint_limit_fallbacks += int(self._fallback_tick)
            ratio = np.abs(result.tau) / self.limits
            stride.peak_torque_ratio = max(stride.peak_torque_ratio, float(ratio.max()))
            if ratio.max() >= 0.99:
                stride.saturation_time += dt
            if not self.in_flight and forces[_OTHER[self.stance_side]] > 0.0:
                stride.other_foot_contacts += 1

        self._record(com, ref, phase, self.in_flight, forces, result)
        cpu["tick"] += time.perf_counter() - tick_start

    def _solve(self):
        """The QP; with ``joint_limit_fallback``, a failed QP is solved again without the
        joint-limit constraints (counted per stride)."""
        if self.run_cfg.joint_limit_fallback:
            result, self._fallback_tick = self.wbc.solve_with_fallback()
        else:
            result, self._fallback_tick = self.wbc.solve(), False
        return result

    def _push_force(self) -> np.ndarray:
        """The sum of the pushes acting now [N], world frame."""
        force = np.zeros(3)
        for start, stop, f in self._push_windows:
            if start <= self.t < stop:
                force += f
        return force

    @property
    def joint_limit_fallbacks(self) -> int:
        """Ticks solved only without the joint-limit constraints, since the start."""
        return self.wbc.joint_limit_fallbacks

    # -- strides -------------------------------------------------------------------------

    def at_apex(self) -> bool:
        """In flight with the CoM no longer rising, for the first time this flight."""
        return self.in_flight and not self._apex_seen and float(self._com_vel[2]) <= 0.0

    def angular_momentum(self) -> np.ndarray:
        """Centroidal angular momentum [kg m^2/s] about the CoM, world axes, now."""
        robot = self.robot
        return (np.asarray(robot.centroidal_map()) @ np.asarray(robot.state.qd))[3:].copy()

    def apex_state(self) -> tuple[float, float]:
        """``(forward CoM speed [m/s], CoM height [m])`` now."""
        return float(self._com_vel[0]), float(self.robot.com_world()[2])

    def fall_reason(self) -> str | None:
        """Why the robot counts as fallen, or None (thresholds in the run config): pelvis
        below ``fall_pelvis_height`` [m], pelvis tilt over ``fall_tilt_deg`` (its z axis
        from the vertical; a yaw does not count), or a body other than the feet reaching
        the floor (only the foot spheres collide in the model, so this is checked on the
        geoms' bounding spheres, and the knee origins below ``fall_knee_height`` [m])."""
        data, run = self.data, self.run_cfg
        if data.qpos[2] < run.fall_pelvis_height:
            return "fall_pelvis_height"
        tilt = g1.pelvis_tilt(data.qpos[3:7])
        if tilt > math.radians(run.fall_tilt_deg):
            return "fall_trunk_tilt"
        low = data.geom_xpos[self._body_geoms, 2] - self.model.geom_rbound[self._body_geoms]
        knees = data.xpos[self._knee_bodies_ids, 2]
        if np.any(low < 0.0) or np.any(knees < run.fall_knee_height):
            return "fall_body_contact"
        return None

    @property
    def _body_geoms(self) -> np.ndarray:
        """Geoms above the knees (their bounding spheres are small against their height);
        the shank and foot links are checked by the knee origins instead."""
        if not hasattr(self, "_body_geom_ids"):
            model = self.model
            low_links = {model.body(f"{s}_{n}_link").id for s in g1.SIDES
                         for n in ("knee", "ankle_pitch", "ankle_roll")}
            self._body_geom_ids = np.array([
                i for i in range(model.ngeom)
                if int(model.geom_bodyid[i]) not in low_links | {0}
            ], dtype=int)
            self._knee_bodies = np.array([model.body(f"{s}_knee_link").id for s in g1.SIDES])
        return self._body_geom_ids

    @property
    def _knee_bodies_ids(self) -> np.ndarray:
        _ = self._body_geoms  # builds both index arrays
        return self._knee_bodies

    def run_stride(self, angle: float | None = None, max_seconds: float = 2.0,
                   frame_callback: Any = None, fps: float = 30.0) -> Stride:
        """From an apex: set ``angle`` [rad] (else keep the current one), simulate to the
        next apex (or a fall, or ``max_seconds``) and return the stride's figures."""
        if angle is not None:
            self.set_touchdown_angle(angle)
        self._apex_seen = True
        v, z = self.apex_state()
        stride = Stride(v, z, self.angle, self.td_side, self.t)
        index = len(self.strides)
        for k, delay, impulse in self.pushes:
            if k == index:
                start = self.t + delay
                self._push_windows.append((start, start + PUSH_DURATION,
                                           np.asarray(impulse, float) / PUSH_DURATION))
        self._stride = stride
        every = max(round(1.0 / (fps * self.model.opt.timestep)), 1)
        ticks = round(max_seconds / self.model.opt.timestep)
        for _ in range(ticks):
            self.step()
            tick = round(self.t / self.model.opt.timestep)
            if frame_callback is not None and tick % every == 0:
                frame_callback(self)
            reason = self.fall_reason()
            if reason is not None:
                stride.status = reason
                self.log.fell = True
                break
            if self.at_apex() and not math.isnan(stride.t_liftoff):
                stride.next_apex_speed, stride.next_apex_height = self.apex_state()
                stride.complete = True
                stride.status = "ok"
                break
        else:
            stride.status = "timeout"
        stride.t_end = self.t
        self.strides.append(stride)
        self._stride = None
        return stride


def _lateral_reference(stance: StanceReference, y0: float, vy0: float, y_sole: float,
                       gravity: float) -> np.ndarray:
    """``[y, vy, ay]`` per template sample: ``y'' = (z'' + g)(y - y_sole) / z`` (semi-
    implicit Euler on the template's time grid)."""
    n = len(stance.t)
    out = np.zeros((n, 3))
    y, vy = y0, vy0
    for i in range(n):
        z = max(float(stance.position[i, 2]), 0.1)
        ay = (float(stance.acceleration[i, 2]) + gravity) * (y - y_sole) / z
        out[i] = (y, vy, ay)
        if i + 1 < n:
            h = float(stance.t[i + 1] - stance.t[i])
            vy += ay * h
            y += vy * h
    return out


def _sample_lateral(lateral: np.ndarray, stance: StanceReference,
                    t: float) -> tuple[float, float, float]:
    if t >= stance.duration:
        y, vy, _ = lateral[-1]
        return float(y + vy * (t - stance.duration)), float(vy), 0.0
    return tuple(float(np.interp(t, stance.t, lateral[:, j])) for j in range(3))
