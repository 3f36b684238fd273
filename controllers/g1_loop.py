"""The closed loop: MuJoCo simulates the G1, a whole-body QP drives it, a gait plans.

One closed loop for every gait (:class:`G1Loop`). One tick (1 ms): **sense** MuJoCo's
state and foot contact forces (converted to Placo's conventions, the phase machine
updated), **plan** (the gait, a :class:`Gait` strategy: :class:`StandGait`,
:class:`HopGait` or :class:`~slip_gym.controllers.running.RunGait`, turns events into
task targets), **solve** the inverse-dynamics QP of the loop's whole-body controller (a
:data:`CONTROLLERS` entry: Placo's ``DynamicsSolver`` or the momentum-aware
:class:`~slip_gym.controllers.momentum_wbc.MomentumWbc`), **actuate** (the joint torques
as MuJoCo motor controls, pushes at the pelvis, one MuJoCo step) and **log**. A
:class:`FallDetector` with the config's ``fall`` thresholds ends a run. The compiled
MuJoCo model and the Placo robot are built once per loop; :meth:`G1Loop.restart` starts
a new run on them.

Hopping on two legs is a SLIP with its stance point at the midpoint of the soles:

- stance: the CoM height tracks the vertical :class:`StanceReference` from the measured
  touchdown state (energy regulated to the template's ``E``), the horizontal CoM goes
  to the support midpoint at rest by the template's lift-off; both soles are planar
  contacts;
- lift-off when the robot's virtual leg reaches ``l0`` while extending (or 50 ms after
  the template's lift-off): the contacts are released, the CoM task is off (ballistic
  CoM) and each sole follows a world-frame :class:`SwingTrajectory` to its touchdown
  point ``p_CoM(T) + l0 (cos a e_x - sin a e_z) + lateral offset + k_r v`` (touchdown
  angle ``a``, 90 deg in place), reached at the predicted touchdown time ``T`` with the
  CoM's vertical velocity;
- the next stance starts when the measured phase leaves FLIGHT while the CoM descends.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import numpy as np

from slip_gym.config import CONFIG_DIR, from_mapping, load_slip_config, load_yaml
from slip_gym.controllers import _wbc
from slip_gym.controllers.momentum_wbc import MomentumGains, MomentumWbc
from slip_gym.controllers.phases import Phase, PhaseMachine
from slip_gym.controllers.placo_wbc import PlacoWbc, WbcGains
from slip_gym.controllers.slip_embedding import (
    StanceReference,
    SwingTrajectory,
    time_to_height,
    touchdown_offset,
)
from slip_gym.robots import g1
from slip_gym.slip import SlipParams

__all__ = [
    "CONTROLLERS",
    "Controller",
    "FallDetector",
    "FallSettings",
    "G1Loop",
    "Gait",
    "HopGait",
    "HopSettings",
    "HumanoidConfig",
    "HumanoidFile",
    "Posture",
    "RobotSettings",
    "RunLog",
    "Sensed",
    "StandGait",
    "StandSettings",
    "config_controller",
    "hop_metrics",
    "load_humanoid_config",
    "momentum_controller",
    "placo_controller",
    "stand_metrics",
]

_PHASE_CODE = {
    Phase.DOUBLE_SUPPORT: 3, Phase.LEFT_STANCE: 1, Phase.RIGHT_STANCE: 2, Phase.FLIGHT: 0,
}


@dataclass(frozen=True)
class HopSettings:
    """Hopping settings: ``touchdown_angle`` [rad], ``energy_regulation`` (see
    :meth:`StanceReference.from_touchdown`), ``clearance`` [m], ``raibert_gain`` [s],
    ``drop_height`` [m], ``min_flight`` [s] (see ``configs/humanoid/g1.yaml``)."""

    clearance: float = 0.02
    touchdown_angle: float = math.pi / 2
    energy_regulation: str = "touchdown"
    raibert_gain: float = 0.0
    drop_height: float = 0.015
    min_flight: float = 0.02

    #: given in degrees as ``touchdown_angle_deg`` in a config (:func:`from_mapping`)
    angle_fields: ClassVar[tuple[str, ...]] = ("touchdown_angle",)

    def __post_init__(self) -> None:
        if self.energy_regulation not in ("none", "touchdown", "bottom"):
            raise ValueError(
                "HopSettings.energy_regulation must be none, touchdown or bottom, got "
                f"{self.energy_regulation!r}"
            )
        if not 0.0 < self.touchdown_angle <= math.pi / 2:
            raise ValueError(f"HopSettings.touchdown_angle must be in (0, pi/2], got "
                             f"{self.touchdown_angle!r}")
        for name in ("clearance", "drop_height", "min_flight"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"HopSettings.{name} must be >= 0, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class StandSettings:
    """Push of the standing benchmark: ``push_force`` [N] at the pelvis along +x from
    ``push_start`` [s] for ``push_duration`` [s]."""

    push_force: float = 40.0
    push_start: float = 3.0
    push_duration: float = 0.1


@dataclass(frozen=True)
class FallSettings:
    """When the robot counts as fallen (see :class:`FallDetector`): pelvis below
    ``pelvis_height`` [m], tilted over ``tilt_deg`` [deg], a knee origin below
    ``knee_height`` [m]."""

    pelvis_height: float = 0.4
    tilt_deg: float = 45.0
    knee_height: float = 0.03

    def __post_init__(self) -> None:
        for name in ("pelvis_height", "tilt_deg", "knee_height"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"FallSettings.{name} must be finite and >= 0, got {value!r}")


@dataclass(frozen=True)
class RobotSettings:
    """The ``robot`` section: what the G1's models carry beyond the URDF.
    ``rotor_inertia``: each joint's reflected rotor inertia
    (:func:`~slip_gym.robots.g1.rotor_inertias`) in MuJoCo's model and in the
    whole-body QP's (off: the URDF's links alone, as HumanoidRun-v0 to -v2 have it)."""

    rotor_inertia: bool = False


@dataclass(frozen=True)
class HumanoidConfig:
    slip: SlipParams
    bend: float
    gains: WbcGains
    hop: HopSettings
    stand: StandSettings
    #: The momentum-aware QP's gains (YAML section ``momentum_wbc``); None: Placo's
    #: ``DynamicsSolver`` with :attr:`gains`.
    momentum: MomentumGains | None = None
    #: fall thresholds (YAML section ``fall``), for every gait
    fall: FallSettings = field(default_factory=FallSettings)
    #: the SLIP set :attr:`slip` is read from (a name in ``configs/slip/`` or a YAML path);
    #: None where the config gives the parameters themselves
    slip_set: str | None = None
    #: the robot models' settings (YAML section ``robot``)
    robot: RobotSettings = field(default_factory=RobotSettings)


@dataclass(frozen=True)
class Posture:
    """The ``posture`` section: the leg bend ``bend`` [rad] of the standing and reference
    posture (hip pitch ``-bend``, knee ``2 bend``, ankle pitch ``-bend``)."""

    bend: float = 0.33


@dataclass(frozen=True)
class HumanoidFile:
    """A humanoid config file (``configs/humanoid/*.yaml``) as written, read by
    :func:`~slip_gym.config.from_mapping`: the SLIP template is ``slip_set``, the name of
    a set in ``configs/slip/`` (or the path of one, relative to the config's folder),
    or ``slip``, its five parameters written out (a template that is no named set, as
    hopping's); exactly one of the two."""

    description: str = ""
    slip_set: str | None = None
    slip: dict[str, Any] | None = None
    posture: Posture = field(default_factory=Posture)
    wbc: WbcGains = field(default_factory=WbcGains)
    momentum_wbc: MomentumGains | None = None
    hop: HopSettings = field(default_factory=HopSettings)
    stand: StandSettings = field(default_factory=StandSettings)
    fall: FallSettings = field(default_factory=FallSettings)
    robot: RobotSettings = field(default_factory=RobotSettings)

    def humanoid(self, path: str | Path) -> HumanoidConfig:
        """The :class:`HumanoidConfig` of the file at ``path`` (named in errors; a
        ``slip_set`` path is relative to its folder)."""
        if (self.slip_set is None) == (self.slip is None):
            raise ValueError(f"{path}: give the SLIP template as slip_set (a set of "
                             "configs/slip/) or as slip (its parameters), one of the two")
        slip_set = self.slip_set
        if slip_set is None:
            try:
                params = SlipParams.from_dict(dict(self.slip or {}))
            except ValueError as err:
                raise ValueError(f"{path}: slip: {err}") from None
        else:
            if slip_set.endswith((".yaml", ".yml")):
                slip_set = str(Path(path).parent / slip_set)
            try:
                params = load_slip_config(slip_set).params
            except (OSError, ValueError) as err:
                raise ValueError(f"{path}: slip_set {self.slip_set!r}: {err}") from None
        return HumanoidConfig(slip=params, bend=self.posture.bend, gains=self.wbc,
                              hop=self.hop, stand=self.stand, momentum=self.momentum_wbc,
                              fall=self.fall, slip_set=slip_set, robot=self.robot)


def load_humanoid_config(path: str | Path | None = None) -> HumanoidConfig:
    """Load ``configs/humanoid/g1.yaml`` (or ``path``) strictly: unknown keys and values
    of the wrong type are errors naming them (:class:`HumanoidFile`)."""
    path = Path(path) if path is not None else CONFIG_DIR / "humanoid" / "g1.yaml"
    return from_mapping(HumanoidFile, load_yaml(path), str(path)).humanoid(path)


#: A whole-body controller of :class:`G1Loop`: ``controller(robot, config, posture)``
#: builds it on the loop's Placo robot from the config's gains and the posture [rad].
Controller = Callable[[Any, HumanoidConfig, dict[str, float]], Any]


def placo_controller(robot: Any, config: HumanoidConfig,
                     posture: dict[str, float]) -> PlacoWbc:
    """Placo's ``DynamicsSolver`` with the config's ``wbc`` gains."""
    return PlacoWbc(robot, config.gains, posture)


def momentum_controller(robot: Any, config: HumanoidConfig,
                        posture: dict[str, float]) -> MomentumWbc:
    """The momentum-aware QP with the config's ``momentum_wbc`` gains.

    Raises:
        ValueError: the config has no ``momentum_wbc`` section.
    """
    if config.momentum is None:
        raise ValueError("the momentum_wbc controller needs a momentum_wbc section in the "
                         "humanoid config")
    return MomentumWbc(robot, config.momentum, posture)


#: the whole-body controllers by name
CONTROLLERS: dict[str, Controller] = {
    "placo_wbc": placo_controller,
    "momentum_wbc": momentum_controller,
}


def config_controller(config: HumanoidConfig) -> str:
    """The name of the controller a config's sections configure: ``momentum_wbc`` with a
    ``momentum_wbc`` section, else ``placo_wbc``."""
    return "placo_wbc" if config.momentum is None else "momentum_wbc"


@dataclass
class RunLog:
    """Per-tick records of a run (arrays after :meth:`G1Loop.run`)."""

    t: list = field(default_factory=list)
    com: list = field(default_factory=list)
    com_vel: list = field(default_factory=list)
    com_ref: list = field(default_factory=list)  # NaN where no stance reference
    phase: list = field(default_factory=list)  # measured: 0 flight, 1 L, 2 R, 3 double
    mode: list = field(default_factory=list)  # controller: 0 flight, 1 stance/stand
    force: list = field(default_factory=list)  # normal force per foot [N]
    tau: list = field(default_factory=list)
    #: joint speeds [rad/s] after the tick's step (``g1.JOINT_NAMES`` order)
    qd: list = field(default_factory=list)
    qp_ok: list = field(default_factory=list)
    solve_time: list = field(default_factory=list)
    solve_cpu_time: list = field(default_factory=list)
    sole_z: list = field(default_factory=list)
    pelvis_z: list = field(default_factory=list)
    stance_refs: list = field(default_factory=list)  # (t_touchdown, StanceReference)
    wall_time: float = 0.0
    cpu_time: float = 0.0
    fell: bool = False

    def as_arrays(self) -> dict[str, np.ndarray]:
        skip = {"stance_refs", "wall_time", "cpu_time", "fell"}
        return {k: np.asarray(v) for k, v in self.__dict__.items() if k not in skip}


class Sensed(NamedTuple):
    """What one tick senses: sole normal forces [N], the measured contact phase and the
    CoM position [m] in the world (the CoM velocity is :attr:`G1Loop.com_velocity`)."""

    forces: dict[str, float]
    phase: Phase
    com: np.ndarray


class FallDetector:
    """Whether the robot has fallen, by the thresholds of a :class:`FallSettings`:
    pelvis below ``pelvis_height`` [m], pelvis tilt over ``tilt_deg`` (its z axis from
    the vertical; a yaw does not count), or a body other than the feet reaching the
    floor (only the foot spheres collide in the model, so this is checked on the geoms'
    bounding spheres above the knees, and the knee origins below ``knee_height`` [m])."""

    def __init__(self, settings: FallSettings, model: Any) -> None:
        self.settings = settings
        self._tilt = math.radians(settings.tilt_deg)
        low_links = {model.body(f"{s}_{n}_link").id for s in g1.SIDES
                     for n in ("knee", "ankle_pitch", "ankle_roll")}
        self._geoms = np.array([i for i in range(model.ngeom)
                                if int(model.geom_bodyid[i]) not in low_links | {0}], dtype=int)
        self._radius = model.geom_rbound[self._geoms]
        self._knees = np.array([model.body(f"{s}_knee_link").id for s in g1.SIDES])
        # the heights' places in the flattened (n, 3) position arrays
        self._geom_z = (3 * self._geoms + 2).astype(np.int64)
        self._knee_z = (3 * self._knees + 2).astype(np.int64)
        self._knee_height = float(settings.knee_height)

    def reason(self, data: Any) -> str | None:
        """``fall_pelvis_height``, ``fall_trunk_tilt``, ``fall_body_contact`` or None."""
        qpos = data.qpos
        if qpos[2] < self.settings.pelvis_height:
            return "fall_pelvis_height"
        if _wbc.pelvis_tilt(qpos[3:7]) > self._tilt:  # g1.pelvis_tilt, compiled
            return "fall_trunk_tilt"
        # z - r < 0 exactly where z < r
        if _wbc.any_below(data.geom_xpos, self._geom_z, self._radius) or \
                _wbc.any_below(data.xpos, self._knee_z, self._knee_height):
            return "fall_body_contact"
        return None


class Gait:
    """A gait of the closed loop (the strategy of :class:`G1Loop`): it moves the robot
    to its start state, turns events into task targets each tick (:meth:`plan`) and
    keeps its own figures (:meth:`observe`).

    Attributes: ``name``; ``joint_limit_fallback`` (a QP infeasible with the joint-limit
    constraints is solved again without them, counted by the loop).
    """

    name = "gait"
    joint_limit_fallback = False

    def attach(self, loop: G1Loop) -> None:
        """Called once when the loop is built (the robot stands, the WBC exists)."""

    def plan(self, loop: G1Loop, sensed: Sensed) -> np.ndarray:
        """Events and the WBC's task targets for this tick; returns the CoM reference
        [m] (NaN where there is none) for the log."""
        raise NotImplementedError

    def in_flight(self) -> bool:
        """Whether the controller is in its flight mode (logged)."""
        return False

    def observe(self, loop: G1Loop, sensed: Sensed, result: Any) -> None:
        """After the tick's MuJoCo step (``loop.t`` already advanced)."""


class StandGait(Gait):
    """Standing on both soles: the CoM held over the support midpoint, soles held."""

    name = "stand"

    def plan(self, loop: G1Loop, sensed: Sensed) -> np.ndarray:
        loop.wbc.set_com_target(loop.stand_target)
        for side in g1.SIDES:
            loop.wbc.set_foot_target(side, loop.sole_hold[side])
        loop.wbc.set_trunk_target(np.eye(3))
        return np.full(3, np.nan)


class HopGait(Gait):
    """Hopping on two legs as a SLIP over the soles' midpoint (the module docstring)."""

    name = "hop"

    def __init__(self, settings: HopSettings) -> None:
        self.settings = settings
        self.flight = True
        self.stance: StanceReference | None = None
        self._t_event = 0.0
        self._swing: dict[str, SwingTrajectory] = {}
        self._stance_xy: SwingTrajectory | None = None
        self.touchdown_angle = settings.touchdown_angle
        self.flight_expected = 0.0

    def in_flight(self) -> bool:
        return self.flight

    def attach(self, loop: G1Loop) -> None:
        loop.place_initial_state(self.settings.drop_height)
        loop.phases.contact = {"left": False, "right": False}
        self._start_flight(loop, initial=True)

    def _start_flight(self, loop: G1Loop, initial: bool = False) -> None:
        com = loop.robot.com_world()
        params = loop.config.slip
        hop = self.settings
        v = loop.com_velocity
        expected = time_to_height(float(com[2]), float(v[2]), params.rest_length,
                                  params.gravity)
        self.flight_expected = expected
        l0 = params.rest_length
        # Equation (3) with the configured touchdown angle (90 deg: under the CoM), plus
        # a velocity feedback term k_r v for any horizontal drift left at lift-off.
        offset = touchdown_offset(hop.touchdown_angle, l0)
        d = np.array([offset[0], 0.0, 0.0]) + hop.raibert_gain * np.array([v[0], v[1], 0.0])
        d_norm = float(np.linalg.norm(d))
        if d_norm > 0.5 * l0:
            d *= 0.5 * l0 / d_norm
        self.touchdown_angle = math.atan2(math.sqrt(l0**2 - float(d @ d)), float(d[0]))
        self._swing = {}
        com_td = com + v * expected
        vz_td = float(v[2]) - params.gravity * expected
        for side in g1.SIDES:
            start = loop.sole(side)
            end = com_td + d + loop.lateral[side]
            end[2] = 0.0
            self._swing[side] = SwingTrajectory(
                start=start, end=end, duration=max(expected, 0.03),
                clearance=0.0 if initial else hop.clearance,
                start_velocity=loop.sole_velocity(side),
                end_velocity=np.array([0.0, 0.0, min(vz_td, 0.0)]),
            )
            loop.wbc.set_contact(side, False)
        loop.wbc.set_com_active(False)
        self.flight = True
        self._t_event = loop.t

    def _start_stance(self, loop: G1Loop) -> None:
        params = loop.config.slip
        soles = {s: loop.sole(s) for s in g1.SIDES}
        mid = 0.5 * (soles["left"] + soles["right"])
        mid[2] = 0.0
        # Hopping in place: the template is the vertical SLIP over the support midpoint.
        # The horizontal CoM error and velocity at touchdown are brought to zero by the
        # lift-off along a quintic (same curve as the swing feet, no clearance), so the
        # next flight starts without horizontal drift.
        com = loop.robot.com_world()
        v = loop.com_velocity
        self.stance = StanceReference.from_touchdown(
            mid, np.array([mid[0], mid[1], com[2]]),
            np.array([0.0, 0.0, min(float(v[2]), -1e-3)]),
            params, regulation=self.settings.energy_regulation,
        )
        flat = np.array([1.0, 1.0, 0.0])
        self._stance_xy = SwingTrajectory(
            start=com * flat, end=mid * flat, duration=self.stance.duration, clearance=0.0,
            start_velocity=v * flat,
        )
        loop.log.stance_refs.append((loop.t, self.stance))
        for side in g1.SIDES:
            hold = soles[side].copy()
            hold[2] = 0.0
            loop.sole_hold[side] = hold
            loop.wbc.set_contact(side, True)
        loop.wbc.set_com_active(True)
        self.flight = False
        self._t_event = loop.t

    def _lifting_off(self, loop: G1Loop, com: np.ndarray, since: float) -> bool:
        """Lift-off of the robot's virtual leg: it has reached ``l0`` and extends, once
        the template has passed its bottom; or 50 ms after the template's lift-off."""
        stance = self.stance
        r = com - stance.foot
        extending = float(r @ loop.com_velocity) > 0.0
        reached = float(np.linalg.norm(r)) >= loop.config.slip.rest_length
        if since >= 0.5 * stance.duration and reached and extending:
            return True
        return since >= stance.duration + 0.05

    def plan(self, loop: G1Loop, sensed: Sensed) -> np.ndarray:
        wbc, com = loop.wbc, sensed.com
        ref = np.full(3, np.nan)
        since = loop.t - self._t_event
        landing = sensed.phase is not Phase.FLIGHT and loop.com_velocity[2] < 0.0
        if self.flight and landing and since >= self.settings.min_flight:
            self._start_stance(loop)
            since = 0.0
        elif not self.flight and self._lifting_off(loop, com, since):
            self._start_flight(loop)
            since = 0.0
        if self.flight:
            for side in g1.SIDES:
                wbc.set_foot_target(side, *self._swing[side].sample(since))
            wbc.set_com_target(com)
        else:
            p_ref, v_ref, a_ref = self.stance.sample(since)
            p_xy, v_xy, a_xy = self._stance_xy.sample(min(since, self.stance.duration))
            if since >= self.stance.duration:
                v_xy, a_xy = np.zeros(3), np.zeros(3)
            p_ref = np.array([p_xy[0], p_xy[1], p_ref[2]])
            v_ref = np.array([v_xy[0], v_xy[1], v_ref[2]])
            a_ref = np.array([a_xy[0], a_xy[1], a_ref[2]])
            ref = p_ref
            wbc.set_com_target(p_ref, v_ref, a_ref)
            for side in g1.SIDES:
                wbc.set_foot_target(side, loop.sole_hold[side])
        wbc.set_trunk_target(np.eye(3))
        return ref


class G1Loop:
    """The MuJoCo + whole-body-QP closed loop of the G1, one gait as its strategy.

    One tick (:meth:`step`): **sense** (MuJoCo's state into the Placo model, CoM
    velocity, sole forces, contact phase), **plan** (the gait's events and task
    targets), **solve** (the QP, with the gait's joint-limit fallback), **actuate**
    (torques as MuJoCo motor controls, pushes at the pelvis, one MuJoCo step), then the
    gait's own bookkeeping and the **log**. :meth:`run` stops at a fall
    (:class:`FallDetector`, thresholds in the config's ``fall`` section).

    Args:
        config: robot, template, QP gains and gait settings.
        gait: ``"stand"``, ``"hop"`` or a :class:`Gait` (running:
            :class:`~slip_gym.controllers.running.RunGait`).
        controller: the whole-body controller, a name in :data:`CONTROLLERS` or a
            :data:`Controller`; None: the one the config configures
            (:func:`config_controller`).
    """

    def __init__(self, config: HumanoidConfig, gait: str | Gait = "stand",
                 controller: str | Controller | None = None) -> None:
        import mujoco

        gait = self._gait(config, gait)
        if controller is None:
            controller = config_controller(config)
        if isinstance(controller, str):
            if controller not in CONTROLLERS:
                raise ValueError(f"controller must be one of {sorted(CONTROLLERS)} or a "
                                 f"callable, got {controller!r}")
            controller = CONTROLLERS[controller]
        elif not callable(controller):
            raise TypeError(f"controller must be one of {sorted(CONTROLLERS)} or a callable, "
                            f"got {controller!r:.80}")
        self.mujoco = mujoco
        self.config = config
        #: builds :attr:`wbc` on the robot (a :data:`Controller`)
        self.controller = controller
        self.model = g1.make_mujoco_model(rotor_inertia=config.robot.rotor_inertia)
        self.robot = g1.make_placo_robot(rotor_inertia=config.robot.rotor_inertia)
        #: the robot's state as built (``q``, ``qd``, ``qdd``), restored by :meth:`restart`
        self._built_state = tuple(np.array(x, copy=True) for x in (
            self.robot.state.q, self.robot.state.qd, self.robot.state.qdd))
        self.index = g1.StateMap(self.model, self.robot)
        self.nq, self.nv = len(self.robot.state.q), len(self.robot.state.qd)
        # the state conversion's gathers where they cover the state (the compiled
        # conversion of controllers/_wbc.c), else None (g1.mujoco_to_placo_state)
        index = self.index
        self._state_take = (
            (index.q_take.astype(np.int64), index.qd_take.astype(np.int64))
            if index.q_take is not None and len(index.q_take) == self.nq
            and index.qd_take is not None and len(index.qd_take) == self.nv else None)
        self.posture = g1.bent_leg_posture(config.bend)
        self.limits = np.array([g1.effort_limits()[n] for n in g1.JOINT_NAMES])
        self.pelvis_id = self.model.body(g1.TRUNK_FRAME).id
        self._foot_geom_side = g1.foot_geom_sides(self.model)
        #: the motors are MuJoCo's actuators in their order: the torques are its ctrl
        self._ctrl_in_order = np.array_equal(self.index.mj_ctrl, np.arange(self.model.nu))
        self._sole_frames = tuple(g1.SOLE_FRAMES[s] for s in g1.SIDES)
        self.fall_detector = FallDetector(config.fall, self.model)
        self.restart(gait)

    @staticmethod
    def _gait(config: HumanoidConfig, gait: str | Gait) -> Gait:
        if isinstance(gait, str):
            if gait not in ("stand", "hop"):
                raise ValueError(f"gait must be 'stand', 'hop' or a Gait, got {gait!r}")
            return StandGait() if gait == "stand" else HopGait(config.hop)
        if not isinstance(gait, Gait):
            raise TypeError(f"gait must be 'stand', 'hop' or a Gait, got {gait!r:.80}")
        return gait

    def restart(self, gait: str | Gait) -> None:
        """Start a new run with ``gait`` (as the constructor's) on the loop's compiled
        MuJoCo model and Placo robot: new MuJoCo data, the robot's state as built, a new
        whole-body controller, phase machine and log, time 0, no pushes; the run is the
        one a new loop runs. The previous run's :attr:`data`, :attr:`log` and gait are
        left as they were."""
        gait = self._gait(self.config, gait)
        self.gait = gait
        self.data = self.mujoco.MjData(self.model)
        #: MuJoCo's timestep [s] (``model.opt.timestep``, read here: the run's tick)
        self.timestep = float(self.model.opt.timestep)
        robot = self.robot
        q, qd, qdd = self._built_state
        robot.state.q, robot.state.qd, robot.state.qdd = q.copy(), qd.copy(), qdd.copy()
        self.place_initial_state(0.0)
        self.wbc = self.controller(robot, self.config, self.posture)
        self.phases = PhaseMachine()
        self.com_velocity = np.zeros(3)
        self.t = 0.0
        #: pushes at the pelvis: (start [s], stop [s], force [N], world frame)
        self.push_windows: list[tuple[float, float, np.ndarray]] = []
        self.log = RunLog()
        #: time [s] spent per part of the ticks so far (``time.perf_counter``: on a core
        #: of its own, the CPU time): the whole tick, MuJoCo's step, building and
        #: solving the QP (the rest is Python)
        self.cpu_time = {"tick": 0.0, "mujoco_step": 0.0, "qp_build": 0.0, "qp_solve": 0.0}
        #: stance targets: the soles where they are
        self.sole_hold = {s: self.sole(s) for s in g1.SIDES}
        sole_mid = 0.5 * (self.sole_hold["left"] + self.sole_hold["right"])
        com = robot.com_world()
        self.stand_target = np.array([sole_mid[0], sole_mid[1], com[2]])
        #: each sole's offset from the soles' midpoint (z = 0)
        self.lateral = {s: self.sole_hold[s] - sole_mid for s in g1.SIDES}
        for s in self.lateral:
            self.lateral[s][2] = 0.0
        self.fallback_tick = False
        gait.attach(self)

    @property
    def mode(self) -> str:
        """The gait's name: ``stand``, ``hop`` or ``run``."""
        return self.gait.name

    # -- state ---------------------------------------------------------------------------

    def place_initial_state(self, sole_height: float, yaw: float = 0.0) -> None:
        """Bent-leg posture, pelvis upright and turned by ``yaw`` [rad] about the vertical,
        soles ``sole_height`` [m] above the floor."""
        robot = self.robot
        q = robot.state.q.copy()
        q[:7] = [0, 0, 0, 0, 0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)]
        robot.state.q = q
        robot.state.qd = np.zeros(self.nv)
        for name, value in self.posture.items():
            robot.set_joint(name, value)
        robot.update_kinematics()
        lowest = min(robot.get_T_world_frame(g1.SOLE_FRAMES[s])[2, 3] for s in g1.SIDES)
        q = robot.state.q.copy()
        q[2] += sole_height - lowest + 1e-4
        robot.state.q = q
        robot.update_kinematics()
        qpos, qvel = g1.placo_to_mujoco_state(robot.state.q, robot.state.qd, self.index,
                                              self.nq, self.nv)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        self.mujoco.mj_forward(self.model, self.data)

    def sole_velocity(self, side: str) -> np.ndarray:
        """A sole's linear velocity [m/s], world frame."""
        jac = self.robot.frame_jacobian(g1.SOLE_FRAMES[side], "local_world_aligned")
        return np.asarray(jac @ self.robot.state.qd)[:3]

    def sole(self, side: str) -> np.ndarray:
        """A sole's position [m], world frame."""
        return self.robot.get_T_world_frame(g1.SOLE_FRAMES[side])[:3, 3].copy()

    def angular_momentum(self) -> np.ndarray:
        """Centroidal angular momentum [kg m^2/s] about the CoM, world axes, now."""
        robot = self.robot
        return (np.asarray(robot.centroidal_map()) @ np.asarray(robot.state.qd))[3:].copy()

    def add_push(self, start: float, duration: float, force: np.ndarray) -> None:
        """A constant force [N] (world frame) at the pelvis over ``[start, start +
        duration)`` [s] of simulated time."""
        self.push_windows.append((float(start), float(start) + float(duration),
                                  np.asarray(force, float)))

    def push_force(self) -> np.ndarray:
        """The sum of the pushes acting now [N], world frame."""
        force = np.zeros(3)
        for start, stop, f in self.push_windows:
            if start <= self.t < stop:
                force += f
        return force

    @property
    def joint_limit_fallbacks(self) -> int:
        """Ticks solved only without the joint-limit constraints, since the start."""
        return self.wbc.joint_limit_fallbacks

    def fall_reason(self) -> str | None:
        """Why the robot counts as fallen now (see :class:`FallDetector`), or None."""
        return self.fall_detector.reason(self.data)

    def fallen(self) -> bool:
        return self.fall_reason() is not None

    # -- one tick ------------------------------------------------------------------------

    def sense(self) -> Sensed:
        """MuJoCo's state into Placo, the CoM velocity, sole forces and the phase."""
        data = self.data
        if self._state_take is not None:  # g1.mujoco_to_placo_state, compiled
            q, qd = _wbc.placo_state(data.qpos, data.qvel, *self._state_take)
        else:
            q, qd = g1.mujoco_to_placo_state(data.qpos, data.qvel, self.index, self.nq,
                                             self.nv)
        self.wbc.set_state(q, qd)
        self.com_velocity = self.robot.com_jacobian().dot(qd)
        forces = g1.foot_normal_forces(self.model, data, geom_side=self._foot_geom_side)
        return Sensed(forces, self.phases.update(forces), self.robot.com_world())

    def solve(self) -> Any:
        """The QP; with the gait's ``joint_limit_fallback``, a failed QP is solved again
        without the joint-limit constraints (:attr:`fallback_tick` says so)."""
        if self.gait.joint_limit_fallback:
            result, self.fallback_tick = self.wbc.solve_with_fallback()
        else:
            result, self.fallback_tick = self.wbc.solve(), False
        return result

    def actuate(self, result: Any) -> None:
        """Torques as motor controls, the pushes at the pelvis, one MuJoCo step."""
        model, data = self.model, self.data
        if self._ctrl_in_order:
            data.ctrl[:] = result.tau
        else:
            data.ctrl[self.index.mj_ctrl] = result.tau
        if self.push_windows:  # without pushes the pelvis force stays MjData's zero
            pelvis = data.xfrc_applied[self.pelvis_id]
            pelvis[:] = 0.0
            pelvis[:3] = self.push_force()
        start = time.perf_counter()
        self.mujoco.mj_step(model, data)
        self.cpu_time["mujoco_step"] += time.perf_counter() - start
        self.t += self.timestep

    def step(self) -> None:
        """One 1 ms tick: sense, plan, solve, actuate, the gait's figures, log."""
        tick_start = time.perf_counter()
        sensed = self.sense()
        ref = self.gait.plan(self, sensed)
        result = self.solve()
        self.actuate(result)
        cpu = self.cpu_time
        cpu["qp_build"] += getattr(result, "build_cpu_time", 0.0)  # Placo's: in the solve
        cpu["qp_solve"] += result.solve_cpu_time
        self.gait.observe(self, sensed, result)
        self._record(sensed, ref, result)
        cpu["tick"] += time.perf_counter() - tick_start

    def _record(self, sensed: Sensed, ref: np.ndarray, result: Any) -> None:
        """Append one tick to :attr:`log`."""
        log = self.log
        log.t.append(self.t)
        log.com.append(sensed.com.copy())
        log.com_vel.append(self.com_velocity.copy())
        log.com_ref.append(ref)
        log.phase.append(_PHASE_CODE[sensed.phase])
        log.mode.append(0 if self.gait.in_flight() else 1)
        log.force.append((sensed.forces["left"], sensed.forces["right"]))
        log.tau.append(result.tau.copy())
        log.qd.append(self.data.qvel.take(self.index.mj_qvel))  # a copy
        log.qp_ok.append(result.ok)
        log.solve_time.append(result.solve_time)
        log.solve_cpu_time.append(result.solve_cpu_time)
        # the soles' transforms of this tick's QP where its controller keeps them (the
        # state has not changed since), else read again
        soles = getattr(self.wbc, "sole_transforms", None)
        if soles is None:
            T_world = self.robot.get_T_world_frame
            soles = tuple(T_world(frame) for frame in self._sole_frames)
        log.sole_z.append((soles[0][2, 3], soles[1][2, 3]))
        log.pelvis_z.append(float(self.data.qpos[2]))

    def run(self, seconds: float, frame_callback: Any = None, fps: float = 30.0) -> RunLog:
        """Run for ``seconds`` [s] (stops early on a fall); ``frame_callback(loop)`` is
        called at ``fps`` for rendering."""
        ticks = round(seconds / self.model.opt.timestep)
        every = max(round(1.0 / (fps * self.model.opt.timestep)), 1)
        start = time.perf_counter()
        start_cpu = time.process_time()
        for i in range(ticks):
            self.step()
            if frame_callback is not None and i % every == 0:
                frame_callback(self)
            if self.fallen():
                self.log.fell = True
                break
        self.log.wall_time = time.perf_counter() - start
        self.log.cpu_time = time.process_time() - start_cpu
        return self.log


# -- figures of a run ---------------------------------------------------------------------


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(start, stop)`` index pairs of the maximal runs of ``True`` in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def hop_metrics(loop: G1Loop, log: RunLog, min_flight: float = 0.05) -> dict[str, Any]:
    """Hopping figures measured from the log.

    A *hop* is one controller flight phase after a stance (the initial drop is not one);
    its *both-feet-off time* is the longest stretch within it in which MuJoCo reports no
    contact force on either sole. ``consecutive_hops`` is the longest streak of hops
    whose both-feet-off time is at least ``min_flight`` [s]. The stance CoM error is
    ``|z_CoM - z_ref|`` over every controller-stance tick. A tick is *saturated* when any
    joint's commanded torque is within 1 % of its URDF limit.
    """
    a = log.as_arrays()
    dt = loop.model.opt.timestep
    airborne = (a["force"][:, 0] <= 0.0) & (a["force"][:, 1] <= 0.0)
    flights = _runs(a["mode"] == 0)
    off_times = []
    for start, stop in flights:
        if start == 0:
            continue  # the initial drop
        runs = _runs(airborne[start:stop + 40])  # the sole may leave a few ms late
        off_times.append(max((e - s for s, e in runs), default=0) * dt)
    streak = best = 0
    for off in off_times:
        streak = streak + 1 if off >= min_flight else 0
        best = max(best, streak)
    stance = a["mode"] == 1
    err = np.abs(a["com"][:, 2] - a["com_ref"][:, 2])[stance & ~np.isnan(a["com_ref"][:, 2])]
    ratio = np.abs(a["tau"]) / loop.limits
    saturated = np.any(ratio >= 0.99, axis=1)
    peak = np.max(np.abs(a["tau"]), axis=0)
    return {
        "hops": len(off_times),
        "consecutive_hops": best,
        "flight_times": off_times,
        "flight_min_s": float(min(off_times)) if off_times else 0.0,
        "flight_mean_s": float(np.mean(off_times)) if off_times else 0.0,
        "stance_com_z_error_max": float(err.max()) if err.size else float("nan"),
        "stance_com_z_error_rms": float(np.sqrt(np.mean(err**2))) if err.size else float("nan"),
        "saturation_time_s": float(np.sum(saturated) * dt),
        "saturation_time_per_joint_s": {
            name: float(np.sum(ratio[:, i] >= 0.99) * dt)
            for i, name in enumerate(g1.JOINT_NAMES) if np.any(ratio[:, i] >= 0.99)
        },
        "saturation_fraction": float(np.mean(saturated)),
        "peak_torque_ratio": float(ratio.max()),
        "peak_torques": {name: float(peak[i]) for i, name in enumerate(g1.JOINT_NAMES)},
        "drift_xy_m": float(np.linalg.norm(a["com"][-1, :2] - a["com"][0, :2])),
    }


def stand_metrics(loop: G1Loop, log: RunLog) -> dict[str, Any]:
    """Standing figures: CoM error to its target at rest (the 2 s before the push and
    the last 2 s), the largest CoM excursion after the push and the time until the CoM
    is back within 1 cm of its target."""
    a = log.as_arrays()
    t = a["t"]
    err = np.linalg.norm(a["com"] - loop.stand_target, axis=1)
    push_start = loop.push_windows[0][0] if loop.push_windows else t[-1]
    before = (t >= push_start - 2.0) & (t < push_start)
    last = t >= t[-1] - 2.0
    after = t >= push_start
    recovered = float("nan")
    if loop.push_windows and np.any(after):
        outside = np.flatnonzero(after & (err > 0.01))
        recovered = float(t[outside[-1]] - push_start) if outside.size else 0.0
    return {
        "com_error_rest_before_push_max": float(err[before].max()) if before.any() else 0.0,
        "com_error_rest_last_2s_max": float(err[last].max()),
        "com_excursion_after_push_max": float(err[after].max()) if after.any() else 0.0,
        "recovery_time_s": recovered,
        "peak_torque_ratio": float((np.abs(a["tau"]) / loop.limits).max()),
    }
