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
to arrive under the CoM at the template's lift-off, moving with the CoM (or
``trailing_end_speed_ratio`` times as fast, ahead of it). At lift-off the
other leg takes over: a quintic from its trailing curve to the touchdown point above,
replanned at the apex with the agent's angle, arriving with zero horizontal speed and
the CoM's vertical speed. The pelvis is held upright or leaning (yaw optionally free), the waist at
its posture, the arms more loosely (``arm_weight``); torque limits are the URDF's,
enforced by the QP. Each stride is recorded as a :class:`Stride`.

Stride to stride (:meth:`RunGait.learn_touchdown`, :meth:`RunGait.adapt`), three
feedbacks bring the robot's strides to the template's: the touchdown angle, the stance
energy and the template angle. Their feed-forward (:meth:`RunGait.feedforward`, measured
by ``tools/calibrate_run_feedforward.py``) adds what they settle to at each speed, so a
change of speed does not wait for them. The pelvis target may lean forward with the
speed (:meth:`RunGait.trunk_target`).

Steering (``steering: true``). Everything above is planned in a frame that turns with the
run's heading (x forward, y to the left; :meth:`RunGait.set_heading`), the references
turned into the world's, the swing soles and the pelvis yawed to the heading, the stance
sole holding the yaw it landed with. The heading is the apex velocity's yaw less the
sway, ``sway_speed`` towards the coming stance sole (:meth:`RunGait.apex_heading`). The
touchdown sole lands ``l0 cos(alpha) cos(psi)`` ahead of the CoM at touchdown and
sideways where the template's stance from the predicted touchdown turns the velocity by
the template's heading change for the agent's angle and azimuth and keeps the sway
(:meth:`RunGait._steering_touchdown`); the heading and the template feedbacks learn one
value per stance side (:meth:`RunGait.adapt_heading`, :meth:`RunGait.adapt`). Without
steering the frame changes are the identity (the same arithmetic as before).
"""

from __future__ import annotations

import bisect
import collections
import functools
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from slip_gym.config import CONFIG_DIR, from_mapping, load_yaml
from slip_gym.controllers import _wbc
from slip_gym.controllers.g1_loop import (
    Controller,
    G1Loop,
    Gait,
    HumanoidConfig,
    HumanoidFile,
    Sensed,
)
from slip_gym.controllers.slip_embedding import StanceReference, SwingTrajectory, time_to_height
from slip_gym.robots import g1
from slip_gym.slip import SlipParams, return_map
from slip_gym.slip.return_map_3d import return_map_3d, wrap_angle
from slip_gym.slip.return_map_energy import energy_return_map

__all__ = [
    "PUSH_DURATION", "G1Runner", "RunConfig", "RunFile", "RunGait", "RunSettings", "Stride",
    "load_run_config",
]

#: A push's impulse is applied at the pelvis as a constant force over this time [s].
PUSH_DURATION = 0.1

_SIGN = {"left": 1.0, "right": -1.0}
_EYE3 = np.eye(3)
_NAN3 = np.full(3, math.nan)  # a flight tick's CoM reference (copied for the log)
_OTHER = {"left": "right", "right": "left"}
#: a commanded angle this close [rad] to one of RunGait.angle_bounds is at it
_BOUND_TOL = 1e-6  # float32 action bounds round by up to 6e-8 rad
#: RunSettings' feed-forward values, one per feedforward_speeds entry
_FEEDFORWARD = ("feedforward_energy", "feedforward_angle_deg", "feedforward_touchdown_deg")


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
    joint_limit_fallback: bool = False
    free_trunk_yaw: bool = False
    arm_weight: float = -1.0
    energy_regulation: str = "bottom"
    trailing_speed_ratio: float = 1.0
    min_flight: float = 0.005
    liftoff_timeout: float = 0.05
    liftoff_min_fraction: float = 0.5
    first_side: str = "right"
    template_feedback_gain: float = 0.0
    #: the template feedback steps by the mean of the last this many strides' misses
    #: (2: a left and a right stance, whose misses alternate in sign at speed)
    template_feedback_strides: int = 1
    template_feedback_max_deg: float = 8.0
    touchdown_angle_gain: float = 0.0
    pivot_offset: float = 0.0
    energy_feedback_gain: float = 0.0
    energy_feedback_max: float = 10.0
    #: feed-forward of the three feedbacks over the CoM's forward speed [m/s]: the
    #: stance energy [J], the template angle and the touchdown angle [deg] added at each
    #: speed (linear in between, the end values beyond); an empty list: none
    feedforward_speeds: tuple[float, ...] = ()
    feedforward_energy: tuple[float, ...] = ()
    feedforward_angle_deg: tuple[float, ...] = ()
    feedforward_touchdown_deg: tuple[float, ...] = ()
    #: the pelvis pitched forward by ``trunk_pitch_deg + trunk_pitch_per_speed_deg v``
    #: [deg], ``v`` the CoM's forward speed [m/s] of the latest swing plan
    trunk_pitch_deg: float = 0.0
    trunk_pitch_per_speed_deg: float = 0.0
    #: steering: the gait plans in a frame turning with the run's heading, and the swing
    #: sole is placed at the agent's leg azimuth from it (:meth:`RunGait.set_azimuth`)
    steering: bool = False
    #: steering: the lateral CoM speed [m/s] at an apex towards the coming stance sole
    #: (the biped's sway) that the lateral placement keeps; it sets the step width
    sway_speed: float = 0.12
    #: heading feedback [-]: the heading change asked of the stance moves by this share
    #: of what the robot missed against the template's (:meth:`RunGait.adapt_heading`)
    heading_feedback_gain: float = 0.0
    heading_feedback_max_deg: float = 5.0
    #: the first apex's swing curves start at the soles' velocity (the whole robot moves
    #: at the start speed) rather than at rest in the world
    moving_start: bool = False
    #: where the CoM's ballistic apex is below the touchdown height of the planned angle,
    #: the swing sole is planned to land at that apex (False: within the shortest plan,
    #: 30 ms, which lands it long before the CoM comes down)
    touchdown_at_low_apex: bool = False
    #: the trailing sole's forward speed at the template's lift-off over the CoM's
    #: (1: with the CoM): faster, it starts the flight's swing to the touchdown point
    #: already moving ahead
    trailing_end_speed_ratio: float = 1.0
    #: an accelerating stance asks this share of the energy it is to gain (the asked
    #: energy less the start apex's, when positive) on top: the robot's accelerating
    #: stances end short of it, and the next flight is then short and low
    acceleration_energy_ratio: float = 0.0

    #: given in degrees as ``touchdown_angle_deg`` in a config (:func:`from_mapping`)
    angle_fields: ClassVar[tuple[str, ...]] = ("touchdown_angle",)

    def __post_init__(self) -> None:
        if self.energy_regulation not in ("none", "touchdown", "bottom", "push"):
            raise ValueError("RunSettings.energy_regulation must be none, touchdown, bottom "
                             f"or push, got {self.energy_regulation!r}")
        if self.first_side not in g1.SIDES:
            raise ValueError(f"RunSettings.first_side must be left or right, got "
                             f"{self.first_side!r}")
        for name in ("pivot_offset", "trunk_pitch_deg", "trunk_pitch_per_speed_deg"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"RunSettings.{name} must be finite, got "
                                 f"{getattr(self, name)!r}")
        strides = self.template_feedback_strides
        if isinstance(strides, bool) or not isinstance(strides, int) or strides < 1:
            raise ValueError("RunSettings.template_feedback_strides must be an integer >= 1, "
                             f"got {strides!r}")
        if not 0.0 < self.touchdown_angle <= math.pi / 2:
            raise ValueError(f"RunSettings.touchdown_angle must be in (0, pi/2], got "
                             f"{self.touchdown_angle!r}")
        for name in ("initial_speed", "lateral_offset", "swing_height", "clearance",
                     "lift_time", "initial_lateral_speed", "initial_drop",
                     "trailing_end_speed_ratio", "acceleration_energy_ratio",
                     "touchdown_velocity_ratio", "stance_foot_kp",
                     "trailing_orientation_weight", "trailing_speed_ratio",
                     "min_flight", "liftoff_timeout", "liftoff_min_fraction",
                     "template_feedback_gain", "sway_speed", "heading_feedback_gain",
                     "heading_feedback_max_deg",
                     "template_feedback_max_deg", "touchdown_angle_gain", "energy_feedback_gain",
                     "energy_feedback_max"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"RunSettings.{name} must be finite and >= 0, got {value!r}")
        speeds = self.feedforward_speeds
        for name in ("feedforward_speeds", *_FEEDFORWARD):
            value = getattr(self, name)
            if not all(math.isfinite(x) for x in value):
                raise ValueError(f"RunSettings.{name} must hold finite numbers, got {value!r}")
            if name != "feedforward_speeds" and len(value) not in (0, len(speeds)):
                raise ValueError(f"RunSettings.{name} must be empty or have one value per "
                                 f"speed of feedforward_speeds ({len(speeds)}), got {value!r}")
        if any(b <= a for a, b in itertools.pairwise(speeds)):
            raise ValueError(f"RunSettings.feedforward_speeds must increase, got {speeds!r}")


@dataclass(frozen=True)
class RunConfig:
    humanoid: HumanoidConfig
    run: RunSettings


@dataclass(frozen=True)
class RunFile(HumanoidFile):
    """A run config file as written: a :class:`~slip_gym.controllers.g1_loop.HumanoidFile`
    naming its SLIP set (``slip_set``) with a ``run`` section."""

    run: RunSettings = field(default_factory=RunSettings)


def load_run_config(path: str | Path | None = None) -> RunConfig:
    """Load ``configs/humanoid/g1_run.yaml`` (or ``path``) strictly (:class:`RunFile`):
    unknown keys and values of the wrong type are errors naming them; the template is
    the SLIP set its ``slip_set`` names."""
    path = Path(path) if path is not None else CONFIG_DIR / "humanoid" / "g1_run.yaml"
    data = from_mapping(RunFile, load_yaml(path), str(path))
    if data.slip_set is None:
        raise ValueError(f"{path}: a run config names its SLIP set (slip_set: a name in "
                         "configs/slip/), not the template's parameters")
    return RunConfig(data.humanoid(path), data.run)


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
    #: the commanded leg azimuth [rad] from the heading, positive to the left (steering)
    azimuth: float = 0.0
    #: steering: the largest stance-sole yaw moment the QP asked for, over what friction
    #: at the sole's corners can give, ``|M_z| / (mu f_z r)`` in the sole's axes (``r``
    #: its half-diagonal), over the stance ticks whose sole carries a tenth of the weight
    #: or more (NaN without one)
    peak_yaw_moment_ratio: float = math.nan
    #: the run's heading [rad], world yaw, at the apex the stride starts from and at the one
    #: it ends at (steering; :meth:`RunGait.apex_heading`)
    heading: float = math.nan
    next_heading: float = math.nan
    complete: bool = False
    status: str = "running"

    @property
    def stance_time(self) -> float:
        return self.t_liftoff - self.t_touchdown


class RunGait(Gait):
    """Running stride by stride (the module docstring): a :class:`Gait` of
    :class:`~slip_gym.controllers.g1_loop.G1Loop`, driven apex to apex by
    :class:`G1Runner`."""

    name = "run"

    def __init__(self, settings: RunSettings, initial_speed: float | None = None,
                 initial_energy: float | None = None) -> None:
        self.settings = settings
        self.joint_limit_fallback = settings.joint_limit_fallback
        self.initial_speed = settings.initial_speed if initial_speed is None else float(
            initial_speed)
        #: the template energy [J] of the first apex (None: the template's ``E``)
        self.initial_energy = initial_energy
        #: the energy [J] the coming stance regulates to (None: the template's ``E``)
        self.energy_target: float | None = None
        self.angle = settings.touchdown_angle
        #: touchdown angle [rad] added to the commanded one so that the robot's next apex
        #: speed follows the template's (``template_feedback_gain``, :meth:`adapt`)
        self.angle_bias = 0.0
        #: the template feedback's latest steps before averaging [rad], at most
        #: ``template_feedback_strides`` of them
        self._template_steps: collections.deque[float] = collections.deque(
            maxlen=settings.template_feedback_strides)
        #: the agent's angle bounds [rad] (set by the env): a commanded angle at a bound
        #: neither takes the :attr:`angle_bias` that works against it nor teaches it
        self.angle_bounds: tuple[float, float] | None = None
        #: touchdown angle [rad] added so that the measured touchdown angle is the
        #: intended one (``touchdown_angle_gain``, :meth:`learn_touchdown`)
        self.touchdown_bias = 0.0
        #: stance energy minus the asked one [J], learnt from the measured apexes
        self.energy_bias = 0.0
        #: the CoM's forward speed [m/s] the feed-forward reads (:meth:`feedforward`):
        #: the one of the latest swing plan
        self.feedforward_speed = self.initial_speed
        self.td_side = settings.first_side
        self.stance_side: str | None = None
        self.flight = True
        self.apex_seen = True  # the run starts at an apex
        self.strides: list[Stride] = []
        self.stride: Stride | None = None
        #: pushes as (stride index, seconds after that stride's apex, impulse [N s])
        self.pushes: list[tuple[int, float, np.ndarray]] = []
        self._swing: dict[str, SwingTrajectory] = {}
        self._swing_t0 = {s: 0.0 for s in g1.SIDES}
        self._lateral_ref: _Lateral | None = None
        #: the stance's times, template rows and lateral rows (made at each touchdown)
        self._stance_arrays: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._t_event = 0.0
        self._stance: StanceReference | None = None
        #: steering: the commanded leg azimuth [rad], and the heading change [rad] added
        #: to the template's so that the robot's follow it (``heading_feedback_gain``),
        #: one per stance side (turning, the inner and outer stances differ)
        self.azimuth = 0.0
        self.heading_bias = {s: 0.0 for s in g1.SIDES}
        #: steering: the template feedback's :attr:`angle_bias` and latest steps per
        #: stance side
        self.side_angle_bias = {s: 0.0 for s in g1.SIDES}
        self._side_steps = {s: collections.deque(maxlen=settings.template_feedback_strides)
                            for s in g1.SIDES}
        #: steering: the heading change [rad] the coming stance is placed for
        self.planned_turn = 0.0
        self.heading = 0.0
        self._cs = (1.0, 0.0)
        #: steering: the heading the run starts at [rad] (set before :meth:`attach`)
        self.initial_heading = 0.0
        #: the latest trunk pitch [rad] and its rotation (:meth:`trunk_target`)
        self._pitch: tuple[float, np.ndarray] = (math.nan, _EYE3)

    def in_flight(self) -> bool:
        return self.flight

    def attach(self, loop: G1Loop) -> None:
        """From standing: the first apex at ``initial_speed`` (its template height plus
        ``initial_drop``), moving towards the first stance sole."""
        run = self.settings
        p = loop.config.slip
        v0 = self.initial_speed
        apex_z = float(p.apex_height(v0)) if self.initial_energy is None else (
            self.initial_energy - 0.5 * p.mass * v0 * v0) / (p.mass * p.gravity)
        com_z = float(loop.robot.com_world()[2])  # CoM above the soles at the posture
        drop = max(apex_z - com_z, 0.0) + run.initial_drop
        if run.steering:
            self.set_heading(self.initial_heading)
            loop.place_initial_state(drop, yaw=self.initial_heading)
            # towards the first stance sole, as in the symmetric gait
            vel = self._world(np.array([v0, _SIGN[run.first_side] * run.initial_lateral_speed,
                                        0.0]))
            loop.data.qvel[0], loop.data.qvel[1] = vel[0], vel[1]
        else:
            loop.place_initial_state(drop)
            loop.data.qvel[0] = v0
            # towards the first stance sole, as in the symmetric gait
            loop.data.qvel[1] = _SIGN[run.first_side] * run.initial_lateral_speed
        loop.mujoco.mj_forward(loop.model, loop.data)
        q, qd = g1.mujoco_to_placo_state(loop.data.qpos, loop.data.qvel, loop.index,
                                         loop.nq, loop.nv)
        loop.wbc.set_state(q, qd)
        loop.com_velocity = np.asarray(loop.robot.com_jacobian() @ qd)
        loop.phases.contact = {"left": False, "right": False}
        for side in g1.SIDES:
            loop.wbc.set_contact(side, False)
        loop.wbc.set_com_active(False)
        if run.free_trunk_yaw:
            # the pelvis keeps roll and pitch; its yaw is left to the hips, so the stance
            # sole is not asked for the yaw moment that holding it against the swinging
            # leg would need (MuJoCo's point contacts cannot always give it)
            loop.wbc.free_trunk_yaw()
        if run.arm_weight >= 0.0:
            # arms held more loosely than the waist: the QP may swing them against the
            # legs' angular momentum (pitch); the waist keeps the upper-body weight
            loop.wbc.set_arm_weight(run.arm_weight)
        trailing = _OTHER[self.td_side]
        velocity = loop.sole_velocity if run.moving_start else (lambda side: np.zeros(3))
        self._plan_trailing(loop, trailing, loop.sole(trailing), velocity(trailing))
        self._plan_touchdown(loop, self.td_side, loop.sole(self.td_side),
                             velocity(self.td_side))

    # -- the heading frame (steering) ------------------------------------------------------

    def set_heading(self, heading: float) -> None:
        """The run's heading [rad] (world yaw): the frame the gait plans in."""
        self.heading = float(heading)
        self._cs = (math.cos(self.heading), math.sin(self.heading))

    def _frame(self, x: np.ndarray) -> np.ndarray:
        """A world vector in the heading frame (x forward, y to the left); without
        steering ``x`` itself."""
        if not self.settings.steering:
            return x
        c, s = self._cs
        return np.array([c * x[0] + s * x[1], c * x[1] - s * x[0], x[2]])

    def _world(self, x: np.ndarray) -> np.ndarray:
        """A heading-frame vector in world axes; without steering ``x`` itself."""
        if not self.settings.steering:
            return x
        c, s = self._cs
        return np.array([c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]])

    def _yaw_rotation(self, yaw: float | None = None) -> np.ndarray:
        yaw = self.heading if yaw is None else yaw
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def apex_heading(self, velocity: np.ndarray, side: str) -> float:
        """The run's heading [rad] at an apex with CoM ``velocity`` [m/s] before a
        touchdown on ``side``: the velocity's yaw less the sway, a lateral speed of
        ``sway_speed`` towards that side (which alternates from apex to apex)."""
        vx, vy = float(velocity[0]), float(velocity[1])
        speed = math.hypot(vx, vy)
        sway = _SIGN[side] * self.settings.sway_speed / max(speed, 1e-6)
        return math.atan2(vy, vx) - math.asin(min(max(sway, -0.5), 0.5))

    def set_azimuth(self, loop: G1Loop, azimuth: float) -> None:
        """The agent's leg azimuth [rad] from the heading, positive to the left (needs
        ``steering``); in flight the swing sole is replanned."""
        if not self.settings.steering:
            raise ValueError("a leg azimuth needs a run config with steering: true")
        if not (math.isfinite(azimuth) and abs(azimuth) < math.pi / 2):
            raise ValueError(f"leg azimuth must be finite and within +-pi/2, got {azimuth!r}")
        self.azimuth = float(azimuth)
        if self.flight:
            p, v, _ = self._swing_state(loop, self.td_side)
            self._plan_touchdown(loop, self.td_side, p, v)

    # -- planning ------------------------------------------------------------------------

    def _at_bound(self, angle: float) -> int:
        """+1 (-1) when ``angle`` is at the upper (lower) of :attr:`angle_bounds`, else 0."""
        if self.angle_bounds is None:
            return 0
        lo, hi = self.angle_bounds
        return 1 if angle >= hi - _BOUND_TOL else -1 if angle <= lo + _BOUND_TOL else 0

    def feedforward(self, speed: float | None = None) -> tuple[float, float, float]:
        """``(energy [J], template angle [rad], touchdown angle [rad])`` of the run
        settings' feed-forward at ``speed`` [m/s] (default :attr:`feedforward_speed`;
        zeros without a feed-forward)."""
        run = self.settings
        if not run.feedforward_speeds:
            return 0.0, 0.0, 0.0
        speed = self.feedforward_speed if speed is None else speed
        energy, angle, touchdown = (
            float(np.interp(speed, run.feedforward_speeds, values))
            if (values := getattr(run, name)) else 0.0 for name in _FEEDFORWARD)
        return energy, math.radians(angle), math.radians(touchdown)

    def commanded_speed(self, params: SlipParams) -> float:
        """The apex speed [m/s] the coming stride's asked energy gives at the apex
        height the stride starts from, ``sqrt(2 (E_a / m - g z))`` (:attr:`feedforward_speed`
        outside a stride): the speed the stance's energy feed-forward is read at."""
        if self.stride is None:
            return self.feedforward_speed
        kinetic = self.asked_energy(params) / params.mass - params.gravity * self.stride.apex_height
        return math.sqrt(max(2.0 * kinetic, 0.0))

    def trunk_target(self) -> np.ndarray:
        """The pelvis orientation target: pitched forward (about the world y axis, with
        steering the heading frame's) by ``trunk_pitch_deg + trunk_pitch_per_speed_deg``
        times :attr:`feedforward_speed` [deg]; upright without them; with steering yawed
        to the heading."""
        run = self.settings
        if run.trunk_pitch_deg == 0.0 and run.trunk_pitch_per_speed_deg == 0.0:
            return self._yaw_rotation() if run.steering else _EYE3.copy()
        pitch = math.radians(run.trunk_pitch_deg
                             + run.trunk_pitch_per_speed_deg * self.feedforward_speed)
        if pitch != self._pitch[0]:  # the speed changes at the swing plans only
            c, s = math.cos(pitch), math.sin(pitch)
            self._pitch = (pitch, np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]))
        rotation = self._pitch[1].copy()
        # steering: pitched about the heading frame's y axis, yawed to the heading
        return self._yaw_rotation() @ rotation if run.steering else rotation

    def template_bias(self, angle: float) -> float:
        """The :attr:`angle_bias` plus the feed-forward's template angle applied to the
        commanded ``angle`` [rad]: all of it, except at the upper bound (the most speed
        the agent may ask for) only a positive one and at the lower bound only a negative
        one, so the template feedback never takes back what a saturated agent asks for."""
        angle_bias = (self.side_angle_bias[self.td_side] if self.settings.steering
                      else self.angle_bias)
        bias = angle_bias + self.feedforward()[1]
        side = self._at_bound(angle)
        if side > 0:
            return max(bias, 0.0)
        if side < 0:
            return min(bias, 0.0)
        return bias

    @property
    def planned_angle(self) -> float:
        """The angle [rad] the swing sole is placed for: the commanded one plus
        :meth:`template_bias`, :attr:`touchdown_bias` and the feed-forward's touchdown
        angle."""
        angle = (self.angle + self.template_bias(self.angle) + self.touchdown_bias
                 + self.feedforward()[2])
        return min(max(angle, 0.1), math.pi / 2)

    def _flight_left(self, loop: G1Loop) -> float:
        """Predicted time [s] until the CoM comes down to the touchdown height (at least
        30 ms); with ``touchdown_at_low_apex``, until its apex where that is below the
        touchdown height."""
        p = loop.config.slip
        com = loop.robot.com_world()
        z, vz = float(com[2]), float(loop.com_velocity[2])
        height = p.rest_length * math.sin(self.planned_angle)
        if self.settings.touchdown_at_low_apex and z + 0.5 * max(vz, 0.0) ** 2 / p.gravity < height:
            # the flight's apex is below the touchdown height: land at the apex
            return max(vz / p.gravity, 0.03)
        return max(time_to_height(z, vz, height, p.gravity), 0.03)

    def _plan_touchdown(self, loop: G1Loop, side: str, start: np.ndarray,
                        start_vel: np.ndarray) -> None:
        p, run = loop.config.slip, self.settings
        com, v = self._frame(loop.robot.com_world()), self._frame(loop.com_velocity)
        self.feedforward_speed = float(v[0])  # the plan's speed: read by planned_angle
        T = self._flight_left(loop)
        if run.steering:
            end = self._world(self._steering_touchdown(loop, side, com, v, T))
            loop.wbc.set_foot_rotation(side, self._yaw_rotation())
        else:
            end = np.array([
                com[0] + v[0] * T + p.rest_length * math.cos(self.planned_angle)
                - run.pivot_offset,
                com[1] + v[1] * T + _SIGN[side] * run.lateral_offset + run.lateral_gain * v[1],
                0.0,
            ])
        vz_td = float(v[2]) - p.gravity * T
        self._swing[side] = SwingTrajectory(
            start=np.asarray(start, float), end=end, duration=T, clearance=0.0,
            start_velocity=np.asarray(start_vel, float),
            end_velocity=np.array([0.0, 0.0, run.touchdown_velocity_ratio * min(vz_td, 0.0)]),
        )
        self._swing_t0[side] = loop.t
        weight = loop.wbc.gains.swing_weight
        loop.wbc.set_swing_weights(side, weight, weight)

    def _steering_touchdown(self, loop: G1Loop, side: str, com: np.ndarray, v: np.ndarray,
                            T: float) -> np.ndarray:
        """The touchdown sole [m] in the heading frame (CoM ``com`` and velocity ``v``
        there, touchdown in ``T`` [s]). Forward: the template's foot at the azimuth,
        ``l0 cos(alpha) cos(psi)`` ahead of the CoM at touchdown. Sideways: where the
        stance turns the velocity by the template's heading change for the agent's action,
        ``dtheta = f_theta(v, alpha, psi)`` (plus the side's :attr:`heading_bias`), and
        leaves the
        sway towards the next sole: the lift-off lateral speed the template's stance from
        the predicted touchdown gives, ``v_y' = P (y_td - y_s) + Q v_y`` (the lateral
        equation ``y'' = (z'' + g)(y - y_s) / z`` along its sagittal motion), is set to
        ``v' sin(dtheta) - s u cos(dtheta)`` (``u`` the ``sway_speed``, ``s`` the side's
        sign, ``v'`` the template's next apex speed)."""
        p, run = loop.config.slip, self.settings
        alpha = self.planned_angle
        reach = p.rest_length * math.cos(alpha)
        x_sole = com[0] + v[0] * T + reach * math.cos(self.azimuth) - run.pivot_offset
        com_td = np.array([com[0] + v[0] * T, 0.0, p.rest_length * math.sin(alpha)])
        vel_td = np.array([v[0], 0.0, min(float(v[2]) - p.gravity * T, -1e-3)])
        stance = StanceReference.from_touchdown(
            np.array([x_sole + run.pivot_offset, 0.0, 0.0]), com_td, vel_td, p,
            regulation=run.energy_regulation, energy=self.stance_energy(p))
        P = float(_lateral_reference(stance, 1.0, 0.0, 0.0, p.gravity)[-1, 1])
        Q = float(_lateral_reference(stance, 0.0, 1.0, 0.0, p.gravity)[-1, 1])
        speed, turn = return_map_3d(max(float(v[0]), 1e-3), self.angle, self.azimuth, p)[:2]
        if not (math.isfinite(speed) and math.isfinite(turn)):
            speed, turn = float(v[0]), 0.0  # a failing template stride: keep the heading
        turn += self.heading_bias[side]
        self.planned_turn = turn
        want = speed * math.sin(turn) - _SIGN[side] * run.sway_speed * math.cos(turn)
        y_td = com[1] + v[1] * T
        return np.array([x_sole, y_td - (want - Q * float(v[1])) / P, 0.0])

    def _plan_trailing(self, loop: G1Loop, side: str, start: np.ndarray,
                       start_vel: np.ndarray, end_x: float | None = None,
                       duration: float | None = None) -> None:
        """The trailing sole. At lift-off (``end_x`` None): a quintic that lifts it to
        ``swing_height`` within ``lift_time`` while moving forward at
        ``trailing_speed_ratio`` times the CoM's speed (then it moves on at that speed):
        in flight the trailing leg swings back relative to the hip while the touchdown
        leg swings forward, so their angular momenta about the CoM cancel. At touchdown:
        a quintic to ``end_x`` (under the CoM at the template's lift-off) in ``duration``,
        arriving at the CoM's speed times ``trailing_end_speed_ratio``."""
        run = self.settings
        com, v = self._frame(loop.robot.com_world()), self._frame(loop.com_velocity)
        speed = float(v[0])
        if end_x is None:
            duration = run.lift_time
            speed *= run.trailing_speed_ratio
            end_x = float(self._frame(start)[0]) + speed * duration
        elif run.trailing_end_speed_ratio != 1.0:
            speed *= run.trailing_end_speed_ratio
        duration = max(float(duration), 0.03)
        end = self._world(np.array([end_x, com[1] + _SIGN[side] * run.lateral_offset,
                                    run.swing_height]))
        self._swing[side] = SwingTrajectory(
            start=np.asarray(start, float), end=end, duration=duration,
            clearance=run.clearance, start_velocity=np.asarray(start_vel, float),
            end_velocity=self._world(np.array([speed, 0.0, 0.0])),
        )
        if run.steering:
            loop.wbc.set_foot_rotation(side, self._yaw_rotation())
        self._swing_t0[side] = loop.t
        # a trailing sole need not stay flat; the touchdown sole must
        loop.wbc.set_swing_weights(side, loop.wbc.gains.swing_weight,
                                   run.trailing_orientation_weight)

    def _swing_state(self, loop: G1Loop, side: str) -> tuple[np.ndarray, np.ndarray,
                                                               np.ndarray]:
        return self._swing[side].sample(loop.t - self._swing_t0[side])

    def set_touchdown_angle(self, loop: G1Loop, angle: float) -> None:
        """The agent's angle [rad] for the coming touchdown; in flight the swing sole is
        replanned from its current target state."""
        if not (math.isfinite(angle) and 0.0 < angle <= math.pi / 2):
            raise ValueError(f"touchdown angle must be in (0, pi/2], got {angle!r}")
        self.angle = float(angle)
        if self.flight:
            p, v, _ = self._swing_state(loop, self.td_side)
            self._plan_touchdown(loop, self.td_side, p, v)

    # -- events --------------------------------------------------------------------------

    def _start_stance(self, loop: G1Loop) -> None:
        p, run = loop.config.slip, self.settings
        side = self.td_side
        sole = loop.sole(side)
        sole[2] = 0.0
        com, v = self._frame(loop.robot.com_world()), self._frame(loop.com_velocity.copy())
        sole_f = self._frame(sole)
        foot = np.array([sole_f[0] + run.pivot_offset, com[1], 0.0])
        self._stance = StanceReference.from_touchdown(
            foot, com, np.array([v[0], 0.0, min(float(v[2]), -1e-3)]), p,
            regulation=run.energy_regulation, energy=self.stance_energy(p),
        )
        lateral = _lateral_reference(self._stance, float(com[1]), float(v[1]),
                                     float(sole_f[1]), p.gravity)
        self._lateral_ref = _Lateral(lateral, self._stance)
        # the same as arrays, for the compiled sampling of the CoM reference
        self._stance_arrays = (np.ascontiguousarray(self._stance.t, dtype=float),
                               self._stance.rows, lateral)
        loop.sole_hold[side] = sole
        if run.steering:
            # the stance sole holds the yaw it landed with
            R = loop.robot.get_T_world_frame(g1.SOLE_FRAMES[side])[:3, :3]
            loop.wbc.set_foot_rotation(side, self._yaw_rotation(math.atan2(R[1, 0], R[0, 0])))
        self.stance_side = side
        loop.wbc.set_contact(side, True)
        loop.wbc.set_foot_kp(side, run.stance_foot_kp)
        loop.wbc.set_com_active(True)
        trailing = _OTHER[side]
        ps, vs, _ = self._swing_state(loop, trailing)
        self._plan_trailing(loop, trailing, ps, vs, end_x=float(self._stance.position[-1, 0]),
                            duration=self._stance.duration)
        self.flight = False
        self._t_event = loop.t
        stride = self.stride
        if stride is not None:
            stride.t_touchdown = loop.t
            stride.measured_touchdown_angle = math.atan2(float(com[2]),
                                                         float(foot[0] - com[0]))
            stride.angular_momentum_touchdown = loop.angular_momentum()
            self.learn_touchdown(stride)

    def _lifting_off(self, loop: G1Loop, com: np.ndarray, since: float) -> bool:
        stance = self._stance
        r = self._frame(com) - stance.foot
        r[1] = 0.0
        extending = float(r.dot(self._frame(loop.com_velocity))) > 0.0
        reached = math.sqrt(r.dot(r)) >= stance.liftoff_length  # np.linalg.norm(r)
        if since >= self.settings.liftoff_min_fraction * stance.duration and reached \
                and extending:
            return True
        return since >= stance.duration + self.settings.liftoff_timeout

    def _start_flight(self, loop: G1Loop) -> None:
        lifted = self.stance_side
        loop.wbc.set_contact(lifted, False)
        loop.wbc.set_foot_kp(lifted, loop.wbc.gains.foot_kp)
        loop.wbc.set_com_active(False)
        self.flight = True
        self._t_event = loop.t
        self.apex_seen = False
        new_td = _OTHER[lifted]
        ps, vs, _ = self._swing_state(loop, new_td)
        self.td_side = new_td
        self._plan_touchdown(loop, new_td, ps, vs)
        self._plan_trailing(loop, lifted, loop.sole(lifted), loop.sole_velocity(lifted))
        self.stance_side = None
        if self.stride is not None:
            self.stride.t_liftoff = loop.t
            self.stride.angular_momentum_liftoff = loop.angular_momentum()

    # -- one tick ------------------------------------------------------------------------

    def plan(self, loop: G1Loop, sensed: Sensed) -> np.ndarray:
        com, wbc = sensed.com, loop.wbc
        vz = float(loop.com_velocity[2])
        since = loop.t - self._t_event
        if self.flight:
            landing = loop.phases.contact[self.td_side] and vz < 0.0
            if landing and since >= self.settings.min_flight:
                self._start_stance(loop)
                since = 0.0
        elif self._lifting_off(loop, com, since):
            self._start_flight(loop)
            since = 0.0

        if self.flight:
            ref = _NAN3.copy()
            wbc.set_com_target(com)
        else:
            # within the template's times in C (controllers/_wbc.c), the same values as
            # sample_values and _sample_lateral below
            reference = _wbc.stance_sample(*self._stance_arrays, since)
            if reference is None:
                x, _, z, vx, _, vz, ax, _, az = self._stance.sample_values(since)
                y, vy, ay = _sample_lateral(self._lateral_ref, self._stance, since)
                reference = np.array([x, y, z]), np.array([vx, vy, vz]), np.array([ax, ay, az])
            p_ref, v_ref, a_ref = reference
            if self.settings.steering:
                p_ref, v_ref, a_ref = self._world(p_ref), self._world(v_ref), self._world(a_ref)
            ref = p_ref
            wbc.set_com_target(p_ref, v_ref, a_ref)
            wbc.set_foot_target(self.stance_side, loop.sole_hold[self.stance_side])
        for side in g1.SIDES:
            if side != self.stance_side:
                wbc.set_foot_target(side, *self._swing_state(loop, side))
        wbc.set_trunk_target(self.trunk_target())
        return ref

    def observe(self, loop: G1Loop, sensed: Sensed, result: Any) -> None:
        """The stride's figures: flight time, peak force, QP failures and fallbacks,
        torque ratios, the swing sole touching the floor in stance."""
        stride = self.stride
        if stride is None:
            return
        forces = sensed.forces
        dt = loop.timestep
        if forces["left"] <= 0.0 and forces["right"] <= 0.0:
            stride.flight_time += dt
        stride.peak_force = max(stride.peak_force, forces["left"] + forces["right"])
        stride.qp_failures += int(not result.ok)
        stride.joint_limit_fallbacks += int(loop.fallback_tick)
        peak = _wbc.peak_ratio(result.tau, loop.limits)  # (|tau| / limits).max()
        stride.peak_torque_ratio = max(stride.peak_torque_ratio, peak)
        if peak >= 0.99:
            stride.saturation_time += dt
        if not self.flight and forces[_OTHER[self.stance_side]] > 0.0:
            stride.other_foot_contacts += 1
        if self.settings.steering and not self.flight and result.ok:
            wrench = result.wrench[self.stance_side]
            # the normal force and the yaw moment in the sole's axes
            z = loop.robot.get_T_world_frame(g1.SOLE_FRAMES[self.stance_side])[:3, 2]
            fz, mz = float(z @ wrench[:3]), float(z @ wrench[3:])
            p = loop.config.slip
            if fz > 0.1 * p.mass * p.gravity:  # the sole carries weight
                lever = 0.5 * math.hypot(g1.SOLE_LENGTH, g1.SOLE_WIDTH)
                ratio = abs(mz) / (loop.wbc.gains.mu * fz * lever)
                peak = stride.peak_yaw_moment_ratio
                stride.peak_yaw_moment_ratio = ratio if math.isnan(peak) else max(peak, ratio)

    def at_apex(self, loop: G1Loop) -> bool:
        """In flight with the CoM no longer rising, for the first time this flight."""
        return self.flight and not self.apex_seen and float(loop.com_velocity[2]) <= 0.0

    def learn_touchdown(self, stride: Stride) -> None:
        """Touchdown-angle feedback (``touchdown_angle_gain`` ``K``): with ``a`` the
        intended angle (the commanded one plus :meth:`template_bias`) and ``a_m`` the
        measured one (CoM to the template's foot at touchdown),

            touchdown_bias <- clip(touchdown_bias - K (a_m - a), +-template_feedback_max_deg),

        so a touchdown that comes late and steep (the swing sole lagging its target at
        speed) places the next soles further ahead."""
        gain = self.settings.touchdown_angle_gain
        intended = stride.touchdown_angle + self.template_bias(stride.touchdown_angle)
        error = stride.measured_touchdown_angle - intended
        if gain <= 0.0 or not math.isfinite(error):
            return
        limit = math.radians(self.settings.template_feedback_max_deg)
        self.touchdown_bias = min(max(self.touchdown_bias - gain * error, -limit), limit)

    def asked_energy(self, params: SlipParams) -> float:
        """The energy [J] the coming stride was asked for: :attr:`energy_target`, else
        the template's ``E``."""
        return params.energy if self.energy_target is None else self.energy_target

    def stance_energy(self, params: SlipParams) -> float:
        """The energy [J] the stance reference regulates to: :meth:`asked_energy` plus
        :attr:`energy_bias`, the feed-forward's energy at :meth:`commanded_speed` and,
        with ``acceleration_energy_ratio`` ``r`` and an energy asked of the stride,
        ``r max(E_a - E_0, 0)`` (``E_0`` the energy of the apex the stride starts from)."""
        energy = (self.asked_energy(params) + self.energy_bias
                  + self.feedforward(self.commanded_speed(params))[0])
        ratio = self.settings.acceleration_energy_ratio
        if ratio and self.stride is not None and self.energy_target is not None:
            start = _apex_energy(params, self.stride.apex_speed, self.stride.apex_height)
            energy += ratio * max(self.energy_target - start, 0.0)
        return energy

    def adapt(self, stride: Stride, params: SlipParams) -> None:
        """Stride-to-stride feedback towards the template after a completed stride.

        Energy (``energy_feedback_gain`` ``K_E``): with ``E_a`` the energy the stride was
        asked for (:attr:`energy_target`, else the template's ``E``) and
        ``E_r = m g z' + m v'^2 / 2`` the one its next apex reached,

            energy_bias <- clip(energy_bias + K_E (E_a - E_r), +-energy_feedback_max),

        so the stance makes up what the robot loses (:meth:`stance_energy`).

        Speed (``template_feedback_gain`` ``K``): with ``v' = f(v, a)`` the template's
        return map at the stride's apex speed and commanded angle (the energy-regulating
        map from the apex's energy to ``E_a`` when an energy was asked for), and
        ``v'_robot`` the robot's next apex speed,

            bias <- clip(bias + K (f(v, a) - v'_robot) / (df/da), +-bias_max),

        ``df/da`` by a central difference of 0.5 deg; the next strides are placed for
        ``a + bias``, so the robot's return map approaches the template's. With
        ``template_feedback_strides`` ``N`` > 1 the step is the mean of the last ``N``
        strides' ``K (f(v, a) - v'_robot) / (df/da)`` (fewer at the start): at speed the
        left and right stances miss by turns, and the mean of two passes on their common
        part only. A stride commanded at one of :attr:`angle_bounds` leaves the bias (and
        the steps averaged) as they are. With steering, ``f`` is the spatial map at the
        stride's azimuth and each stance side has its own bias and steps
        (:attr:`side_angle_bias`): turning, the inner and outer stances miss apart."""
        if not stride.complete:
            return
        gain = self.settings.energy_feedback_gain
        if gain > 0.0:
            reached = _apex_energy(params, stride.next_apex_speed, stride.next_apex_height)
            limit = self.settings.energy_feedback_max
            step = gain * (self.asked_energy(params) - reached)
            self.energy_bias = min(max(self.energy_bias + step, -limit), limit)
        gain = self.settings.template_feedback_gain
        if gain <= 0.0 or self._at_bound(stride.touchdown_angle):
            return  # at a bound the agent cannot follow: the bias would only wind up
        v, a, d = stride.apex_speed, stride.touchdown_angle, math.radians(0.5)
        speeds, angles = np.array([v, v, v]), np.array([a, a - d, a + d])
        if self.settings.steering:
            pred, lo, hi = return_map_3d(speeds, angles, np.full(3, stride.azimuth), params)[0]
        elif self.energy_target is None:
            pred, lo, hi = return_map(speeds, angles, params)[0]
        else:
            # the energy-regulating template from the stride's apex energy to its E'
            pred, lo, hi = energy_return_map(
                speeds, angles, self.energy_target, params,
                energy=_apex_energy(params, v, stride.apex_height))[0]
        slope = (hi - lo) / (2.0 * d)
        if not (math.isfinite(pred) and math.isfinite(slope) and slope > 1e-3):
            return
        limit = math.radians(self.settings.template_feedback_max_deg)
        if self.settings.steering:
            # per stance side: turning, the inner and the outer stance miss apart
            steps = self._side_steps[stride.side]
            steps.append(gain * (pred - stride.next_apex_speed) / slope)
            bias = self.side_angle_bias[stride.side] + sum(steps) / len(steps)
            self.side_angle_bias[stride.side] = min(max(bias, -limit), limit)
            return
        self._template_steps.append(gain * (pred - stride.next_apex_speed) / slope)
        step = sum(self._template_steps) / len(self._template_steps)
        self.angle_bias = min(max(self.angle_bias + step, -limit), limit)

    def adapt_heading(self, stride: Stride, params: SlipParams) -> None:
        """Heading feedback after a completed stride (steering, ``heading_feedback_gain``
        ``K``): with ``dtheta`` the template's heading change for the stride's apex speed
        and commanded action and ``dtheta_robot`` the robot's (the change of
        :attr:`heading`), the stride's side's ``heading_bias <- clip(heading_bias + K
        (dtheta - dtheta_robot), +-heading_feedback_max_deg)``."""
        gain = self.settings.heading_feedback_gain
        if gain <= 0.0 or not stride.complete:
            return
        turn = return_map_3d(stride.apex_speed, stride.touchdown_angle, stride.azimuth,
                             params)[1]
        if not math.isfinite(turn):
            return
        measured = float(wrap_angle(stride.next_heading - stride.heading))
        limit = math.radians(self.settings.heading_feedback_max_deg)
        step = gain * (turn - measured)
        bias = self.heading_bias[stride.side] + step
        self.heading_bias[stride.side] = min(max(bias, -limit), limit)

    def next_heading(self, loop: G1Loop) -> float:
        """The run's heading [rad] at the apex now (steering): :meth:`apex_heading` before
        the coming touchdown."""
        return self.apex_heading(loop.com_velocity, self.td_side)


class G1Runner(G1Loop):
    """The closed loop with a :class:`RunGait`: :meth:`run_stride` takes a touchdown
    angle at an apex and simulates to the next apex.

    Args:
        config: the run config (:func:`load_run_config`).
        initial_speed: the first apex speed [m/s] (default ``run.initial_speed``).
        initial_energy: the template energy [J] of the first apex (None: the template's
            ``E``).
        controller: the whole-body controller (see :class:`G1Loop`).
    """

    def __init__(self, config: RunConfig, initial_speed: float | None = None,
                 initial_energy: float | None = None,
                 controller: str | Controller | None = None,
                 initial_heading: float = 0.0) -> None:
        gait = RunGait(config.run, initial_speed, initial_energy)
        if initial_heading != 0.0 and not config.run.steering:
            raise ValueError("an initial heading needs a run config with steering: true")
        gait.initial_heading = float(initial_heading)
        super().__init__(config.humanoid, gait, controller)

    @property
    def strides(self) -> list[Stride]:
        """The strides run so far."""
        return self.gait.strides

    @property
    def pushes(self) -> list[tuple[int, float, np.ndarray]]:
        """Pushes as ``(stride index, seconds after that stride's apex, impulse [N s])``,
        applied over :data:`PUSH_DURATION` when that stride starts."""
        return self.gait.pushes

    @pushes.setter
    def pushes(self, value: list[tuple[int, float, np.ndarray]]) -> None:
        self.gait.pushes = list(value)

    @property
    def angle(self) -> float:
        """The commanded touchdown angle [rad]."""
        return self.gait.angle

    @property
    def td_side(self) -> str:
        """The side of the coming (or current) touchdown."""
        return self.gait.td_side

    @property
    def in_flight(self) -> bool:
        return self.gait.flight

    def set_touchdown_angle(self, angle: float) -> None:
        """The agent's angle [rad] for the coming touchdown (see :class:`RunGait`)."""
        self.gait.set_touchdown_angle(self, angle)

    def at_apex(self) -> bool:
        """In flight with the CoM no longer rising, for the first time this flight."""
        return self.gait.at_apex(self)

    def apex_state(self) -> tuple[float, float]:
        """``(forward CoM speed [m/s], CoM height [m])`` now; forward along the heading
        with steering."""
        return (float(self.gait._frame(self.com_velocity)[0]),
                float(self.robot.com_world()[2]))

    def set_azimuth(self, azimuth: float) -> None:
        """The agent's leg azimuth [rad] for the coming touchdown (steering)."""
        self.gait.set_azimuth(self, azimuth)

    def run_stride(self, angle: float | None = None, max_seconds: float = 2.0,
                   frame_callback: Any = None, fps: float = 30.0,
                   energy: float | None = None, azimuth: float | None = None) -> Stride:
        """From an apex: set ``angle`` [rad] (else keep the current one), simulate to the
        next apex (or a fall, or ``max_seconds``) and return the stride's figures.
        ``energy`` [J]: what the stance regulates to (``regulation: push`` or ``bottom``;
        None: the template's ``E``). ``azimuth`` [rad]: the leg azimuth (steering; else
        keep the current one)."""
        gait = self.gait
        if energy is not None and not (math.isfinite(energy) and energy > 0.0):
            raise ValueError(f"energy must be finite and > 0 [J], got {energy!r}")
        gait.energy_target = None if energy is None else float(energy)
        if azimuth is not None:
            gait.set_azimuth(self, azimuth)
        if angle is not None:
            self.set_touchdown_angle(angle)
        gait.apex_seen = True
        v, z = self.apex_state()
        stride = Stride(v, z, gait.angle, gait.td_side, self.t)
        if gait.settings.steering:
            stride.azimuth, stride.heading = gait.azimuth, gait.heading
        index = len(gait.strides)
        for k, delay, impulse in gait.pushes:
            if k == index:
                self.add_push(self.t + delay, PUSH_DURATION,
                              np.asarray(impulse, float) / PUSH_DURATION)
        gait.stride = stride
        every = max(round(1.0 / (fps * self.model.opt.timestep)), 1)
        ticks = round(max_seconds / self.model.opt.timestep)
        for _ in range(ticks):
            self.step()
            if frame_callback is not None and round(self.t / self.model.opt.timestep) % every == 0:
                frame_callback(self)
            reason = self.fall_reason()
            if reason is not None:
                stride.status = reason
                self.log.fell = True
                break
            if gait.at_apex(self) and not math.isnan(stride.t_liftoff):
                if gait.settings.steering:
                    stride.next_heading = gait.next_heading(self)
                    gait.set_heading(stride.next_heading)
                stride.next_apex_speed, stride.next_apex_height = self.apex_state()
                stride.complete = True
                stride.status = "ok"
                gait.adapt(stride, self.config.slip)
                if gait.settings.steering:
                    gait.adapt_heading(stride, self.config.slip)
                break
        else:
            stride.status = "timeout"
        stride.t_end = self.t
        gait.strides.append(stride)
        gait.stride = None
        return stride


def _apex_energy(params: SlipParams, speed: float, height: float) -> float:
    """``m g z + m v^2 / 2`` [J] of an apex at forward ``speed`` and CoM ``height``."""
    return params.mass * (params.gravity * height + 0.5 * speed * speed)


def _lateral_reference(stance: StanceReference, y0: float, vy0: float, y_sole: float,
                       gravity: float) -> np.ndarray:
    """``[y, vy, ay]`` per template sample: ``y'' = (z'' + g)(y - y_sole) / z`` (semi-
    implicit Euler on the template's time grid: ``ay = (az + g) (y - y_sole) /
    max(z, 0.1)``, then ``vy += ay h``, ``y += vy h``; compiled in ``controllers/_wbc.c``,
    those float expressions in that order)."""
    if not len(stance.position) == len(stance.acceleration) == len(stance.t):
        raise ValueError("the stance reference's times, positions and accelerations must "
                         "have one row each")
    return _wbc.lateral_reference(
        np.ascontiguousarray(stance.t, dtype=float),
        np.ascontiguousarray(stance.position[:, 2], dtype=float),
        np.ascontiguousarray(stance.acceleration[:, 2], dtype=float),
        float(y0), float(vy0), float(y_sole), float(gravity))


class _Lateral:
    """A :func:`_lateral_reference` (``values``, ``(n, 3)``) with the template's times and
    its rows as floats (made at their first use), for :func:`_sample_lateral`."""

    def __init__(self, values: np.ndarray, stance: StanceReference) -> None:
        self.values = values
        self._stance = stance

    @functools.cached_property
    def times(self) -> list[float]:
        return self._stance.t.tolist()

    @functools.cached_property
    def rows(self) -> list[list[float]]:
        return self.values.tolist()


def _sample_lateral(lateral: _Lateral, stance: StanceReference,
                    t: float) -> tuple[float, float, float]:
    """``(y, vy, ay)`` at ``t`` [s]: ``np.interp`` of each column on the template's times
    (rounding for rounding, one search for the three), the lift-off's lateral speed kept
    after the template's lift-off."""
    if t >= stance.duration:
        y, vy, _ = lateral.values[-1]
        return float(y + vy * (t - stance.duration)), float(vy), 0.0
    xp, rows = lateral.times, lateral.rows
    if not xp[0] <= t <= xp[-1]:  # NaN, or outside the times: np.interp's ends
        return tuple(float(np.interp(t, stance.t, lateral.values[:, j])) for j in range(3))
    j = bisect.bisect_right(xp, t) - 1
    if j == len(xp) - 1 or xp[j] == t:
        return tuple(rows[j])
    out = []
    for y0, y1 in zip(rows[j], rows[j + 1], strict=True):
        slope = (y1 - y0) / (xp[j + 1] - xp[j])
        value = slope * (t - xp[j]) + y0
        if value != value:  # NaN one way: np.interp tries the other
            value = slope * (t - xp[j + 1]) + y1
            if value != value and y0 == y1:
                value = y0
        out.append(value)
    return tuple(out)
