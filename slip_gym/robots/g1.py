"""Unitree G1 (29 DoF): the one robot description read by MuJoCo and by Placo.

Both sides compile the same URDF, ``g1_29dof_rev_1_0.urdf`` from the installed
``example-robot-data`` package (found under ``cmeel.prefix``; nothing is downloaded):

- Placo loads it with two fixed, massless *sole* links appended (one per foot, at
  :data:`SOLE_OFFSET` in the ankle-roll link), so that planar contacts sit on the sole.
- MuJoCo compiles it through :class:`mujoco.MjSpec` after the ``package://`` mesh prefix
  is stripped and a ``<mujoco><compiler meshdir=...>`` element is added; the sole frames
  become sites at the same offset, the pelvis gets a free joint, a floor is added and
  every joint gets a torque motor whose control range is the URDF effort limit.

Only the feet touch the world: each foot collides through the four 5 mm spheres of the
URDF (heel at x = -0.05 m, toe at x = 0.12 m, 3 cm below the ankle-roll axis); every
other collision geometry stays in the model but has its collisions switched off.

State conventions (see :func:`mujoco_to_placo_state`):

- MuJoCo ``qpos = [p_world (3), quat_wxyz (4), q_joints]``,
  ``qvel = [v_world (3), omega_local (3), dq_joints]``;
- pinocchio/Placo ``q = [p_world (3), quat_xyzw (4), q_joints]``,
  ``qd = [v_local (3), omega_local (3), dq_joints]`` with ``v_local = R^T v_world``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # imported lazily: building either model is optional
    import mujoco
    import placo

__all__ = [
    "ARM_JOINTS",
    "FOOT_BODIES",
    "JOINT_NAMES",
    "LEG_JOINTS",
    "SIDES",
    "SOLE_CONTACT_POINTS",
    "SOLE_FRAMES",
    "SOLE_LENGTH",
    "SOLE_OFFSET",
    "SOLE_WIDTH",
    "TORSO_FRAME",
    "TRUNK_FRAME",
    "WAIST_JOINTS",
    "ContactSettings",
    "StateMap",
    "bent_leg_posture",
    "effort_limits",
    "foot_body_ids",
    "foot_geom_sides",
    "foot_normal_forces",
    "make_mujoco_model",
    "make_placo_robot",
    "mujoco_to_placo_state",
    "pelvis_tilt",
    "placo_to_mujoco_state",
    "rotor_inertias",
    "share_dir",
    "urdf_path",
    "velocity_limits",
]

_URDF_RELATIVE = "example-robot-data/robots/g1_description/urdf/g1_29dof_rev_1_0.urdf"
_MESH_PREFIX = "package://example-robot-data/robots/g1_description/meshes/"

SIDES: tuple[str, str] = ("left", "right")

LEG_JOINTS: dict[str, tuple[str, ...]] = {
    side: tuple(
        f"{side}_{name}_joint"
        for name in ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
    )
    for side in SIDES
}
WAIST_JOINTS: tuple[str, ...] = ("waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint")
ARM_JOINTS: dict[str, tuple[str, ...]] = {
    side: tuple(
        f"{side}_{name}_joint"
        for name in (
            "shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow",
            "wrist_roll", "wrist_pitch", "wrist_yaw",
        )
    )
    for side in SIDES
}
#: The 29 actuated joints in URDF (and MuJoCo) order.
JOINT_NAMES: tuple[str, ...] = (
    *LEG_JOINTS["left"], *LEG_JOINTS["right"], *WAIST_JOINTS,
    *ARM_JOINTS["left"], *ARM_JOINTS["right"],
)

FOOT_BODIES: dict[str, str] = {side: f"{side}_ankle_roll_link" for side in SIDES}
SOLE_FRAMES: dict[str, str] = {side: f"{side}_sole" for side in SIDES}
#: The frame whose orientation the trunk task controls (the floating base).
TRUNK_FRAME: str = "pelvis"
#: The upper-body frame kept upright as well (above the waist joints).
TORSO_FRAME: str = "torso_link"

#: Centre of the sole in the ankle-roll link [m]: midway between heel (x=-0.05) and toe
#: (x=0.12) spheres, on the plane their bottoms touch (z = -0.03 - 0.005).
SOLE_OFFSET: tuple[float, float, float] = (0.035, 0.0, -0.035)
#: Contact rectangle of the sole [m] (x extent heel-to-toe, y extent between spheres).
SOLE_LENGTH: float = 0.17
SOLE_WIDTH: float = 0.05
#: The four contact-sphere centres in the ankle-roll link [m] (from the URDF).
SOLE_CONTACT_POINTS: tuple[tuple[float, float, float], ...] = (
    (-0.05, 0.025, -0.03), (-0.05, -0.025, -0.03), (0.12, 0.03, -0.03), (0.12, -0.03, -0.03),
)
_SPHERE_RADIUS = 0.005


def share_dir() -> Path:
    """The ``share`` folder of the installed cmeel prefix holding ``example-robot-data``.

    cmeel packages install under ``<site-packages>/cmeel.prefix``; the ``cmeel`` module
    itself sits beside that folder.
    """
    import cmeel

    share = Path(cmeel.__file__).resolve().parent.parent / "cmeel.prefix" / "share"
    if not (share / _URDF_RELATIVE).is_file():
        raise FileNotFoundError(
            f"the G1 URDF of example-robot-data was not found under {share}; "
            "install the 'example-robot-data' package"
        )
    return share


def urdf_path() -> Path:
    """Path of ``g1_29dof_rev_1_0.urdf`` inside the installed package."""
    return share_dir() / _URDF_RELATIVE


def _sole_links_xml() -> str:
    x, y, z = SOLE_OFFSET
    return "".join(
        f'<link name="{SOLE_FRAMES[s]}"/>'
        f'<joint name="{SOLE_FRAMES[s]}_joint" type="fixed">'
        f'<origin xyz="{x} {y} {z}" rpy="0 0 0"/>'
        f'<parent link="{FOOT_BODIES[s]}"/><child link="{SOLE_FRAMES[s]}"/></joint>'
        for s in SIDES
    )


@cache
def _urdf_text() -> str:
    return urdf_path().read_text(encoding="utf-8")


#: Each motor's rotor inertia reflected through its gearbox [kg m^2], by joint family:
#: the ``armature`` of the joints in Unitree's own MuJoCo description of the G1 (29 DoF,
#: as MuJoCo Menagerie ships it). The URDF has none: its joints move only their links.
_ROTOR_INERTIA = {
    "hip_pitch": 0.01017752004, "hip_yaw": 0.01017752004, "waist_yaw": 0.01017752004,
    "hip_roll": 0.025101925, "knee": 0.025101925,
    "ankle_pitch": 0.00721945, "ankle_roll": 0.00721945,
    "waist_pitch": 0.00721945, "waist_roll": 0.00721945,
    "shoulder_pitch": 0.003609725, "shoulder_roll": 0.003609725,
    "shoulder_yaw": 0.003609725, "elbow": 0.003609725, "wrist_roll": 0.003609725,
    "wrist_pitch": 0.00425, "wrist_yaw": 0.00425,
}


def rotor_inertias() -> dict[str, float]:
    """Each joint's reflected rotor inertia [kg m^2] per joint name (:data:`JOINT_NAMES`),
    added to the joint's diagonal of the mass matrix by :func:`make_mujoco_model` and
    :func:`make_placo_robot` with ``rotor_inertia=True``. At an impact it is what keeps a
    light link from being spun up by the sole's first contact: the foot's own inertia
    about its ankle roll axis is 0.0004 kg m^2 (the mass matrix's entry at the zero
    posture), its rotor's 0.0072."""
    inertias = {}
    for name in JOINT_NAMES:
        family = name.removeprefix("left_").removeprefix("right_").removesuffix("_joint")
        inertias[name] = _ROTOR_INERTIA[family]
    return inertias


def make_placo_robot(rotor_inertia: bool = False) -> placo.RobotWrapper:
    """A fresh Placo ``RobotWrapper`` of the G1 with the sole frames added; with
    ``rotor_inertia`` its pinocchio model's ``armature`` is :func:`rotor_inertias`
    (pinocchio's mass matrix, and so the whole-body QP's dynamics, count it).

    Collision meshes are ignored (contacts are modelled by the controller). Takes about
    2 s (mesh loading by pinocchio).
    """
    import placo

    os.environ["ROS_PACKAGE_PATH"] = str(share_dir())
    text = _urdf_text().replace("</robot>", _sole_links_xml() + "</robot>")
    robot = placo.RobotWrapper(str(urdf_path().parent), placo.Flags.ignore_collisions, text)
    if rotor_inertia:
        model = robot.model
        armature = np.array(model.armature, dtype=float)
        for name, inertia in rotor_inertias().items():
            armature[model.joints[model.getJointId(name)].idx_v] = inertia
        model.armature = armature
    return robot


@dataclass(frozen=True)
class ContactSettings:
    """MuJoCo contact and solver settings for stiff foot contact.

    ``solref = (timeconst [s], dampratio)``: a time constant of 2-5 simulation steps
    gives a stiff but stable contact; ``friction`` is the sliding coefficient (the
    controller assumes the same ``mu``).
    """

    timestep: float = 0.001
    solref_timeconst: float = 0.004
    solref_dampratio: float = 1.0
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    friction: float = 1.0
    iterations: int = 50


def make_mujoco_model(settings: ContactSettings | None = None,
                      rotor_inertia: bool = False) -> mujoco.MjModel:
    """Compile the G1 for MuJoCo from the same URDF, with floor, free joint and motors.

    One ``motor`` actuator per joint (named after the joint), control range
    ``[-effort, effort]`` [N m] from the URDF, ``ctrllimited`` on, so MuJoCo clips any
    command beyond the URDF limit. Sites ``left_sole``/``right_sole`` mark the sole frames.
    With ``rotor_inertia`` every joint's ``armature`` is :func:`rotor_inertias` (the
    URDF's joints have none).
    """
    import mujoco

    settings = settings or ContactSettings()
    mesh_dir = urdf_path().parent.parent / "meshes"
    text = _urdf_text().replace(_MESH_PREFIX, "")
    head = f'<mujoco><compiler meshdir="{mesh_dir}" discardvisual="false"/></mujoco>'
    start = text.index(">", text.index("<robot")) + 1
    text = text[:start] + head + text[start:]
    spec = mujoco.MjSpec.from_string(text)
    spec.option.timestep = settings.timestep
    spec.option.iterations = settings.iterations
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC

    pelvis = spec.body("pelvis")
    pelvis.add_freejoint(name="floating_base")
    foot_bodies = set(FOOT_BODIES.values())
    for geom in spec.geoms:
        body = geom.parent.name if geom.parent is not None else ""
        is_foot_sphere = (
            body in foot_bodies and geom.type == mujoco.mjtGeom.mjGEOM_SPHERE
        )
        if is_foot_sphere:
            geom.contype, geom.conaffinity = 1, 0
            geom.condim = 3
            geom.friction = [settings.friction, 0.005, 0.0001]
            geom.solref = [settings.solref_timeconst, settings.solref_dampratio]
            geom.solimp = [*settings.solimp, 0.5, 2.0]
        else:
            geom.contype, geom.conaffinity = 0, 0
    for side in SIDES:
        spec.body(FOOT_BODIES[side]).add_site(
            name=SOLE_FRAMES[side], pos=list(SOLE_OFFSET), size=[0.01, 0.01, 0.01]
        )
    # a checkerboard of 0.25 m squares, so a video shows the speed over the ground
    spec.add_texture(
        name="checker", type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.62, 0.66, 0.7],
        rgb2=[0.42, 0.46, 0.5], width=256, height=256,
    )
    floor_material = spec.add_material(name="checker", texrepeat=[2, 2], texuniform=True)
    floor_material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "checker"
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
        contype=0, conaffinity=1, material="checker",
        friction=[settings.friction, 0.005, 0.0001],
        solref=[settings.solref_timeconst, settings.solref_dampratio],
        solimp=[*settings.solimp, 0.5, 2.0],
    )
    spec.worldbody.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1])
    inertias = rotor_inertias() if rotor_inertia else {}
    for joint in spec.joints:
        if joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        if rotor_inertia:
            joint.armature = inertias[joint.name]
        act = spec.add_actuator(name=joint.name, target=joint.name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_motor()
        effort = _effort_limits()[joint.name]
        act.ctrllimited = True
        act.ctrlrange = [-effort, effort]
    return spec.compile()


@cache
def _urdf_limits(attribute: str) -> dict[str, float]:
    """The ``attribute`` of every revolute joint's ``<limit>`` in the URDF, per name."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(_urdf_text())
    limits = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") == "revolute" and limit is not None:
            limits[joint.get("name")] = float(limit.get(attribute))
    return limits


def _effort_limits() -> dict[str, float]:
    return _urdf_limits("effort")


def effort_limits() -> dict[str, float]:
    """URDF effort limits [N m] per joint name."""
    return dict(_effort_limits())


def velocity_limits() -> dict[str, float]:
    """URDF velocity limits [rad/s] per joint name (the ``velocity`` of each revolute
    joint's ``<limit>``); the MuJoCo model's motors limit only the torque, so a run can
    exceed them (``benchmarks/bench_humanoid_ramp.py`` counts the ticks that come near)."""
    return dict(_urdf_limits("velocity"))


def bent_leg_posture(bend: float) -> dict[str, float]:
    """Joint angles [rad] of a symmetric bent-leg stance: hip pitch ``-b``, knee ``2b``,
    ankle pitch ``-b`` on both legs (thigh and shank then tilt by ``b`` each way, so the
    sole stays flat under the hip); elbows at 0.6 rad and shoulders rolled out by
    0.15 rad (arms clear of the torso), all other joints zero."""
    posture = {name: 0.0 for name in JOINT_NAMES}
    for side in SIDES:
        posture[f"{side}_hip_pitch_joint"] = -bend
        posture[f"{side}_knee_joint"] = 2.0 * bend
        posture[f"{side}_ankle_pitch_joint"] = -bend
        posture[f"{side}_elbow_joint"] = 0.6
        posture[f"{side}_shoulder_roll_joint"] = 0.15 if side == "left" else -0.15
    return posture


class StateMap:
    """Index maps between MuJoCo's and Placo's joint orderings, built by joint name.

    ``mj_qpos[i]`` and ``placo_q[j]`` for the same joint name; the floating bases are
    at ``qpos[0:7]``/``qvel[0:6]`` (MuJoCo) and ``q[0:7]``/``qd[0:6]`` (Placo).
    """

    def __init__(self, model: mujoco.MjModel, robot: placo.RobotWrapper) -> None:
        self.mj_qpos = np.array([model.joint(n).qposadr[0] for n in JOINT_NAMES])
        self.mj_qvel = np.array([model.joint(n).dofadr[0] for n in JOINT_NAMES])
        self.mj_ctrl = np.array([model.actuator(n).id for n in JOINT_NAMES])
        self.placo_q = np.array([robot.get_joint_offset(n) for n in JOINT_NAMES])
        self.placo_v = np.array([robot.get_joint_v_offset(n) for n in JOINT_NAMES])
        #: one copy each way: pinocchio's q from MuJoCo's qpos (the base position, the
        #: quaternion's (x, y, z, w) from MuJoCo's (w, x, y, z), the joints), pinocchio's
        #: qd[3:] from MuJoCo's qvel (the base's angular velocity, the joints)
        self.q_from_qpos = (np.concatenate([[0, 1, 2, 3, 4, 5, 6], self.placo_q]),
                            np.concatenate([[0, 1, 2, 4, 5, 6, 3], self.mj_qpos]))
        self.qd_from_qvel = (np.concatenate([[3, 4, 5], self.placo_v]),
                             np.concatenate([[3, 4, 5], self.mj_qvel]))
        free = model.joint("floating_base")
        if free.qposadr[0] != 0 or free.dofadr[0] != 0:
            raise ValueError("the free joint must come first in qpos/qvel")
        #: the same copies as one gather each, ``q = qpos[q_take]`` and ``qd[3:] =
        #: qvel[qd_take][3:]``, where the maps cover every entry (None otherwise)
        self.q_take = _gather(*self.q_from_qpos, model.nq)
        self.qd_take = _gather(*self.qd_from_qvel, model.nv, start=3)


def _gather(to: np.ndarray, source: np.ndarray, size: int,
            start: int = 0) -> np.ndarray | None:
    """``g`` with ``x[to] = y[source]`` the same as ``x[start:] = y[g][start:]`` when ``to``
    covers ``start .. size - 1`` once each (None otherwise)."""
    if len(to) != size - start or sorted(to.tolist()) != list(range(start, size)):
        return None
    g = np.zeros(size, dtype=np.intp)
    g[to] = source
    return g


def _quat_wxyz_to_matrix(quat_wxyz: np.ndarray) -> np.ndarray:
    # np.linalg.norm's sum (x.dot(x)) and square root; Python floats after: the same
    # roundings as numpy's scalars, at a fraction of their cost
    # (an array over a float is the floats' division; nine floats reshaped: the same
    # C-ordered matrix as the nested lists)
    quat = np.asarray(quat_wxyz, dtype=float).ravel()
    norm = math.sqrt(quat.dot(quat))
    w, x, y, z = quat.tolist()
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return np.array([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ]).reshape(3, 3)


def pelvis_tilt(quat_wxyz: np.ndarray) -> float:
    """Angle [rad] between the pelvis z axis and the world's vertical, for MuJoCo's
    ``(w, x, y, z)`` free-joint quaternion: roll and pitch count, a yaw does not."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=float).tolist()
    norm2 = w * w + x * x + y * y + z * z
    cos_tilt = 1.0 - 2.0 * (x * x + y * y) / norm2  # R[2, 2]
    return math.acos(min(1.0, max(-1.0, cos_tilt)))


def mujoco_to_placo_state(
    qpos: np.ndarray, qvel: np.ndarray, index: StateMap, nq: int, nv: int
) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo ``(qpos, qvel)`` to pinocchio ``(q, qd)``.

    ``q[0:3] = p_world``, ``q[3:7] = (x, y, z, w)`` from MuJoCo's ``(w, x, y, z)``;
    ``qd[0:3] = R_world_base^T v_world`` (pinocchio's free-flyer linear velocity is in
    the base frame), ``qd[3:6] = omega_local`` (the same in both); joints by name.
    """
    q_take, qd_take = index.q_take, index.qd_take
    if q_take is not None and len(q_take) == nq:
        q = qpos.take(q_take).astype(float, copy=False)
    else:
        q = np.zeros(nq)
        to, source = index.q_from_qpos
        q[to] = qpos[source]
    if qd_take is not None and len(qd_take) == nv:
        qd = qvel.take(qd_take).astype(float, copy=False)  # qd[0:3] written below
    else:
        qd = np.zeros(nv)
        to, source = index.qd_from_qvel
        qd[to] = qvel[source]
    rotation = _quat_wxyz_to_matrix(qpos[3:7])
    qd[0:3] = rotation.T.dot(qvel[0:3])
    return q, qd


def placo_to_mujoco_state(
    q: np.ndarray, qd: np.ndarray, index: StateMap, nq: int, nv: int
) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`mujoco_to_placo_state`: pinocchio ``(q, qd)`` to MuJoCo."""
    qpos = np.zeros(nq)
    qvel = np.zeros(nv)
    qpos[0:3] = q[0:3]
    qpos[3] = q[6]
    qpos[4:7] = q[3:6]
    rotation = _quat_wxyz_to_matrix(qpos[3:7])
    qvel[0:3] = rotation @ qd[0:3]
    qvel[3:6] = qd[3:6]
    qpos[index.mj_qpos] = q[index.placo_q]
    qvel[index.mj_qvel] = qd[index.placo_v]
    return qpos, qvel


def foot_body_ids(model: mujoco.MjModel) -> dict[int, str]:
    """The foot bodies' ids in ``model``, to their side."""
    return {model.body(FOOT_BODIES[s]).id: s for s in SIDES}


def foot_geom_sides(model: mujoco.MjModel,
                    foot_body: dict[int, str] | None = None) -> list[str | None]:
    """Per geom of ``model``, the side of the foot body it belongs to, else None
    (``foot_body``: :func:`foot_body_ids` of ``model``, where the caller keeps it)."""
    if foot_body is None:
        foot_body = foot_body_ids(model)
    return [foot_body.get(body) for body in model.geom_bodyid.tolist()]


def foot_normal_forces(model: mujoco.MjModel, data: mujoco.MjData,
                       foot_body: dict[int, str] | None = None,
                       geom_side: list[str | None] | None = None) -> dict[str, float]:
    """Measured normal contact force [N] on each foot (sum over its active contacts);
    ``foot_body``: :func:`foot_body_ids` of ``model``, or ``geom_side``:
    :func:`foot_geom_sides`, where the caller keeps them."""
    forces = dict.fromkeys(SIDES, 0.0)
    if data.ncon == 0:
        return forces
    import mujoco

    if geom_side is None:
        geom_side = foot_geom_sides(model, foot_body)
    contact_force = mujoco.mj_contactForce
    wrench = np.zeros(6)
    # each contact's two geoms, in the contacts' order
    for i, geoms in enumerate(data.contact.geom.tolist()):
        for geom in geoms:
            side = geom_side[geom]
            if side is not None:
                contact_force(model, data, i, wrench)
                forces[side] += wrench.item(0)
    return forces
    import mujoco

    contact_force, side_of = mujoco.mj_contactForce, foot_body.get
    wrench = np.zeros(6)
    # each contact's two geoms' bodies, in the contacts' order
    for i, bodies in enumerate(model.geom_bodyid[data.contact.geom].tolist()):
        for body in bodies:
            side = side_of(body)
            if side is not None:
                contact_force(model, data, i, wrench)
                forces[side] += wrench.item(0)
    return forces
