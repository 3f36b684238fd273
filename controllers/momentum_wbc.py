"""Momentum-aware whole-body inverse dynamics of the G1, one QP per 1 ms tick.

The QP is built each tick on ``placo.Problem`` from pinocchio quantities of the
``placo.RobotWrapper`` (Placo's own ``DynamicsSolver`` has no centroidal-momentum task
and one moment weight for all three sole axes). The decision variable is

    x = [qdd (nv), w_left (6), w_right (6)],

the generalised accelerations (pinocchio free-flyer convention, base twist in the base
frame) and each sole's contact wrench ``w = [f; m]`` at the sole frame's origin (the
centre of the sole rectangle), in world axes. The joint torques are affine in ``x``:

    tau = M_j qdd + h_j - J_cj^T w                  (rows of the actuated joints),

so they are not variables. Hard constraints:

- floating-base dynamics ``M_b qdd + h_b = J_cb^T w`` (the six unactuated rows of
  ``M qdd + h = S^T tau + J_c^T w``);
- torque limits ``|tau_i| <= tau_max_i`` (URDF efforts, never relaxed);
- per contact, in the sole's own axes ``w_s = diag(R^T, R^T) w``: unilateral
  ``f_z >= min_normal_force``, the friction pyramid ``|f_x|, |f_y| <= mu f_z`` and the
  centre of pressure inside the sole ``|m_x| <= (W/2) f_z``, ``|m_y| <= (L/2) f_z``;
  a sole that is not a contact has ``w = 0``;
- a contact sole's acceleration ``J qdd + dJ qd = -kp e - kd v`` (it holds its pose);
- joint-limit safety (optional): the velocity towards a limit after the tick stays
  below ``sqrt(2 qdd_safe d)``, ``d`` the distance to that limit [rad], and, with
  ``velocity_limit_ratio`` ``r`` > 0, below ``r`` times the joint's URDF velocity limit
  (``|qd + qdd dt| <= r v_max``).

Soft tasks, each a weighted least-squares term ``w |A x + b|^2``, with accelerations
``a* = a_ref + kp (x_ref - x) + kd (v_ref - v)``, ``kd = 2 sqrt(kp)``:

- ``com``: CoM acceleration from the linear momentum, ``(A_lin qdd + dA_lin qd) / m =
  a*_com`` (stance only: in flight the CoM is ballistic whatever the joints do);
- ``cam``: centroidal angular momentum regulation ``A_ang qdd + dA_ang qd = -K_L (k -
  k_ref)``, ``k = A_ang qd`` [kg m^2/s] about the CoM in world axes, one weight per
  axis (``A_G`` from ``pinocchio.computeCentroidalMap``, ``dA_G qd`` from
  ``computeCentroidalMomentumTimeVariation`` at ``qdd = 0``). The reference turns the
  pelvis back upright as a rigid body would: ``k_ref = I_G K_R log(R_ref R^T)``, with
  ``I_G`` the rotational part of the centroidal composite rigid-body inertia
  (``pinocchio.ccrba``) and ``K_R`` = ``cam_orientation_gain`` [1/s];
- ``trunk``: pelvis orientation, ``J_w qdd + dJ_w qd = kp log(R_ref R^T) - kd w``;
- ``swing``: a swinging sole's position and orientation (flat, yaw 0);
- ``posture``: every joint towards the reference posture (small weight), the waist and
  the arms with their own weights;
- ``moments``: the contact moments in the sole's axes, one weight per axis (roll and
  yaw high; pitch low, so the centre of pressure may move along the 17 cm sole, the
  cheapest lever on the pitch momentum);
- ``force``: optionally the stance force held at a reference (the template's);
- ``torque``: ``torque_cost |tau|^2``.

A QP that fails (Placo raises, or the result is not finite) is counted in
:attr:`MomentumWbc.failures` and the last valid torques are returned; with joint-limit
safety on, the QP is first solved again without it (counted in
:attr:`MomentumWbc.joint_limit_fallbacks`; MuJoCo still enforces the joint ranges).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from slip_gym.controllers import _wbc
from slip_gym.robots import g1

if TYPE_CHECKING:
    import placo

__all__ = ["MomentumGains", "MomentumWbc", "MomentumWbcResult"]

_EYE3 = np.eye(3)
#: the zero velocity and acceleration of a target set without them (read-only: shared)
_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False


@dataclass(frozen=True)
class MomentumGains:
    """Gains [1/s^2, 1/s], weights [-] and contact model of :class:`MomentumWbc`.

    ``cam_weight_*`` and ``trunk_weight_*`` weigh the CAM and pelvis-orientation tasks
    per world axis (x roll, y pitch, z yaw; in flight the pelvis has
    ``flight_trunk_weight`` on every axis, its yaw ``flight_trunk_weight_z`` unless that
    is None); ``moment_weight_*`` weigh the contact moments per sole axis.
    """

    com_kp: float = 900.0
    com_weight: float = 10.0
    cam_gain: float = 10.0
    cam_orientation_gain: float = 0.0
    cam_weight_x: float = 1.0
    cam_weight_y: float = 1.0
    cam_weight_z: float = 1.0
    trunk_kp: float = 400.0
    trunk_weight_x: float = 100.0
    trunk_weight_y: float = 100.0
    trunk_weight_z: float = 100.0
    flight_trunk_weight: float = 1.0
    flight_trunk_weight_z: float | None = None
    waist_weight: float = 1.0
    arm_weight: float = 0.1
    foot_kp: float = 1000.0
    swing_weight: float = 100.0
    swing_orientation_weight: float = 100.0
    posture_kp: float = 100.0
    posture_weight: float = 1e-3
    torque_cost: float = 1e-4
    force_weight: float = 0.0
    mu: float = 0.8
    #: the centre of pressure is kept within this fraction of the sole's half length
    #: and half width (1: the whole rectangle)
    cop_fraction: float = 1.0
    min_normal_force: float = 0.0
    moment_weight_x: float = 300.0
    moment_weight_y: float = 1.0
    moment_weight_z: float = 300.0
    qdd_safe: float = 100.0
    joint_limits: bool = True
    #: with the joint limits, the speed after each tick is kept within this share of
    #: the joint's URDF velocity limit (0: not limited)
    velocity_limit_ratio: float = 0.0
    dt: float = 0.001
    #: a contact sole's yaw moment kept within what friction at its corners gives,
    #: ``|M_z| <= mu f_z r`` (``r`` the sole's half-diagonal; sole axes)
    yaw_friction: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "flight_trunk_weight_z" and value is None:
                continue
            if f.name in ("joint_limits", "yaw_friction"):
                if not isinstance(value, bool):
                    raise ValueError(f"MomentumGains.{f.name} must be a bool, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"MomentumGains.{f.name} must be a number, got {value!r}")
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"MomentumGains.{f.name} must be finite and >= 0, got {value!r}")
        if self.dt <= 0.0:
            raise ValueError(f"MomentumGains.dt must be > 0, got {self.dt!r}")
        if not 0.0 < self.cop_fraction <= 1.0:
            raise ValueError(f"MomentumGains.cop_fraction must be in (0, 1], got "
                             f"{self.cop_fraction!r}")


@dataclass(frozen=True)
class MomentumWbcResult:
    """One tick's solution: joint torques [N m] (:data:`g1.JOINT_NAMES` order), whether
    the QP succeeded, ``qdd`` (pinocchio order), each sole's wrench ``[f; m]`` (world
    axes, at the sole frame), and the times [s] of building and solving the QP
    (``time.perf_counter``)."""

    tau: np.ndarray
    ok: bool
    qdd: np.ndarray
    wrench: dict[str, np.ndarray]
    build_cpu_time: float
    solve_cpu_time: float
    joint_limit_fallback: bool = False

    @property
    def solve_time(self) -> float:  # the name the loop's log uses
        return self.build_cpu_time + self.solve_cpu_time


def _expression(A: np.ndarray, b: np.ndarray):
    import placo

    e = placo.Expression()
    e.A = A
    e.b = b
    return e


def _rotation_error(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector [rad] of ``E = R_ref R^T`` (world axes): ``theta / (2 sin theta)
    vee(E - E^T)``, ``cos theta = (tr E - 1) / 2`` (``controllers/_wbc.c``); near a half
    turn, where the skew part vanishes, pinocchio's ``log3``."""
    E = R_ref.dot(R.T)
    e = _wbc.rotation_error(E)
    if e is None:
        import pinocchio as pin

        return np.asarray(pin.log3(E))
    return e


def _transform_error(R_ref: np.ndarray, T: np.ndarray) -> np.ndarray:
    """:func:`_rotation_error` of ``R_ref`` and the rotation of the transform ``T`` (4, 4),
    in one compiled call (the same ``E``, numpy's product, and the same error)."""
    e = _wbc.transform_error(R_ref, T)
    return _rotation_error(R_ref, T[:3, :3]) if e is None else e


class _Layout:
    """The QP of one contact set: its blocks' buffers, zero wherever no task writes
    (the joint-limit rows, constant, filled here), the problem and its variable, and its
    constraints, made once: each tick writes its blocks into their expressions in place
    (an expression's ``A`` and ``b`` replaced are the constraint a new ``e == 0`` or
    ``e >= 0`` would make: Placo's ``e - 0`` adds ``-0.0`` to ``b``, which changes no
    value).

    The inequality block is given to Placo as up to three constraints of its consecutive
    rows (the contacts', the joint limits', the torque limits'), which Placo stacks in that
    order into the same rows of one matrix: the QP is the one of a single constraint, and
    the joint limits' constant ``A`` is copied into the problem once."""

    def __init__(self, wbc: MomentumWbc, contacts: int, joint_limits: bool) -> None:
        import placo

        nv, nj = wbc.nv, len(g1.JOINT_NAMES)
        n = nv + 6 * contacts
        self.problem = placo.Problem()
        self.x = self.problem.add_variable(n)
        n_eq = 6 + 6 * contacts
        # the contacts' rows, the joint-limit rows, the torque limits' (two per joint)
        k0 = 9 * contacts
        k1 = k0 + (2 * nj if joint_limits else 0)
        n_ineq = k1 + 2 * nj
        ineq_A, ineq_b = np.zeros((n_ineq, n)), np.zeros(n_ineq)
        #: the joint-limit rows' b (upper bounds, then lower), or None
        self.limit_b = ineq_b[k0:k1] if joint_limits else None
        if joint_limits:
            ineq_A[k0:k1] = wbc._limit_rows[:, :n]
        rows = wbc._soft_rows
        #: eq_A, eq_b, ineq_A, ineq_b, tau_A, tau_b, S, sb
        self.blocks = (np.zeros((n_eq, n)), np.zeros(n_eq), ineq_A, ineq_b,
                       np.zeros((nj, n)), np.zeros(nj), np.zeros((rows, n)), np.zeros(rows))
        eq_A, eq_b, _, _, _, _, S, sb = self.blocks
        # (A or None where it is constant, b) of each hard constraint, in the order Placo
        # receives them: the equalities, the inequalities' rows
        hard = [(eq_A, eq_b)]
        if contacts:
            hard.append((ineq_A[:k0], ineq_b[:k0]))
        if joint_limits:
            hard.append((None, ineq_b[k0:k1]))
        hard.append((ineq_A[k1:], ineq_b[k1:]))
        problem = self.problem
        #: (expression, A, b) written each tick (A None: constant), then the soft block's
        #: expression (its rows change with the tasks) and the yaw friction's (or None)
        self.hard = []
        for k, (A, b) in enumerate(hard):
            e = _expression(ineq_A[k0:k1] if A is None else A, b)
            c = problem.add_constraint(e == 0) if k == 0 else problem.add_constraint(e >= 0)
            self.hard.append((c.expression, A, b))
        soft = problem.add_constraint(_expression(S, sb) == 0)
        soft.configure("soft", 1.0)
        self.soft = soft.expression
        self.yaw = None
        if wbc.gains.yaw_friction and contacts:
            self.yaw = problem.add_constraint(
                _expression(np.zeros((2 * contacts, n)), np.zeros(2 * contacts)) >= 0).expression


class MomentumWbc:
    """The momentum-aware QP (see the module docstring) on a Placo robot.

    Targets are set between ticks (``set_*``); :meth:`solve` builds and solves one QP
    from the state given to :meth:`set_state`.
    """

    def __init__(
        self, robot: placo.RobotWrapper, gains: MomentumGains, posture: dict[str, float]
    ) -> None:
        import pinocchio as pin

        self._pin = pin
        self.robot = robot
        self.gains = gains
        self.model = robot.model
        self.pin_data = pin.Data(self.model)
        self.nv = self.model.nv
        self.mass = float(robot.total_mass())
        self.failures = 0
        self.joint_limit_fallbacks = 0
        self._v_index = np.array([robot.get_joint_v_offset(n) for n in g1.JOINT_NAMES])
        self._q_index = np.array([robot.get_joint_offset(n) for n in g1.JOINT_NAMES])
        self.limits = np.array([g1.effort_limits()[n] for n in g1.JOINT_NAMES])
        lower, upper = [], []
        for name in g1.JOINT_NAMES:
            lo, hi = robot.get_joint_limits(name)
            lower.append(lo)
            upper.append(hi)
        self.q_lower, self.q_upper = np.array(lower), np.array(upper)
        self.posture = np.array([posture[n] for n in g1.JOINT_NAMES])
        waist = set(g1.WAIST_JOINTS)
        arms = {*g1.ARM_JOINTS["left"], *g1.ARM_JOINTS["right"]}
        self._waist_mask = np.array([n in waist for n in g1.JOINT_NAMES])
        self._arm_mask = np.array([n in arms for n in g1.JOINT_NAMES])
        self.contact = {s: True for s in g1.SIDES}  # both soles on the floor at first
        robot.update_kinematics()
        self.foot_target = {s: (self._frame_T(g1.SOLE_FRAMES[s])[:3, 3].copy(), np.zeros(3),
                                np.zeros(3)) for s in g1.SIDES}
        self.com_target = (np.asarray(robot.com_world(), float).copy(), np.zeros(3),
                           np.zeros(3))
        self.com_active = True
        self.trunk_target = np.eye(3)
        #: sole orientation targets (world frame rotation matrices): flat, yaw 0 by default
        self.foot_rotation = {s: _EYE3 for s in g1.SIDES}
        self.trunk_yaw_free = False
        self.cam_target = np.zeros(3)
        self.force_target: dict[str, np.ndarray | None] = {s: None for s in g1.SIDES}
        self.foot_kp = {s: gains.foot_kp for s in g1.SIDES}
        self.swing_weights = {s: (gains.swing_weight, gains.swing_orientation_weight)
                              for s in g1.SIDES}
        self.arm_weight = gains.arm_weight
        self._last_tau = np.zeros(len(g1.JOINT_NAMES))
        self.last_cam = np.zeros(3)
        #: the soles' world transforms (:data:`g1.SIDES` order) at the state of the last
        #: :meth:`build`; None after :meth:`set_state` until the next build
        self.sole_transforms: tuple[np.ndarray, np.ndarray] | None = None
        n = self.nv + 12  # the most columns: qdd and both soles' wrenches
        nj = len(g1.JOINT_NAMES)
        self._joint_rows = np.arange(nj)
        #: joint-limit safety rows: [-dt; dt] on the actuated joints' accelerations
        self._limit_rows = np.zeros((2 * nj, n))
        self._limit_rows[self._joint_rows, self._v_index] = -gains.dt
        self._limit_rows[nj + self._joint_rows, self._v_index] = gains.dt
        #: the URDF's velocity limits [rad/s], and (gains, their speed caps or None)
        self._velocity_limits = np.array([g1.velocity_limits()[n] for n in g1.JOINT_NAMES])
        self._caps: tuple[MomentumGains | None, np.ndarray | None] = (None, None)
        # the most soft rows: torques, 2 soles (moments and force, or
        # swing pose), CoM, CAM, trunk, posture
        self._soft_rows = nj + 2 * 6 + 3 + 3 + 3 + nj
        self._sqrt_moment_w = np.sqrt([gains.moment_weight_x, gains.moment_weight_y,
                                       gains.moment_weight_z])
        cam_w = np.array([gains.cam_weight_x, gains.cam_weight_y, gains.cam_weight_z])
        self._cam_active = bool(np.any(cam_w > 0.0))
        self._sqrt_cam_w = np.sqrt(cam_w)
        self._posture_w_key: float | None = None
        self._posture_w = np.zeros(nj)
        self._tau_map = (np.zeros((nj, n)), np.zeros(nj))
        self._trunk_w: dict[tuple[bool, bool], np.ndarray] = {}
        self._layouts: dict[tuple[bool, bool, bool, bool], _Layout] = {}
        self._zero3 = np.zeros(3)
        self._zero_v = np.zeros(self.nv)
        self._params_gains: MomentumGains | None = None
        self._params = np.zeros(19)
        self._sole_params: tuple[float, ...] | None = None

    # -- state and targets ----------------------------------------------------------------

    def _frame_T(self, frame: str) -> np.ndarray:
        return np.asarray(self.robot.get_T_world_frame(frame))

    def set_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        """The measured pinocchio state (see :func:`g1.mujoco_to_placo_state`)."""
        robot = self.robot
        state = robot.state  # a reference to the robot's
        state.q = q
        state.qd = qd
        robot.update_kinematics()
        self.sole_transforms = None

    def set_contact(self, side: str, active: bool) -> None:
        """Make a sole a contact (it holds its pose, its wrench is free) or a swing sole."""
        self.contact[side] = bool(active)

    def set_foot_target(self, side: str, position: np.ndarray,
                        velocity: np.ndarray | None = None,
                        acceleration: np.ndarray | None = None) -> None:
        """Sole target [m, m/s, m/s^2], world frame; the sole is kept flat at the yaw of
        :meth:`set_foot_rotation` (0 unless set)."""
        self.foot_target[side] = (
            np.ascontiguousarray(position, float),
            _ZERO3 if velocity is None else np.ascontiguousarray(velocity, float),
            _ZERO3 if acceleration is None else np.ascontiguousarray(acceleration, float),
        )

    def set_foot_rotation(self, side: str, rotation: np.ndarray) -> None:
        """Sole orientation target (world frame rotation matrix) of ``side``, held by its
        pose task in contact and in swing."""
        self.foot_rotation[side] = np.asarray(rotation, float)

    def set_com_target(self, position: np.ndarray, velocity: np.ndarray | None = None,
                       acceleration: np.ndarray | None = None) -> None:
        """CoM target [m, m/s, m/s^2] in the world frame."""
        self.com_target = (
            np.ascontiguousarray(position, float),
            _ZERO3 if velocity is None else np.ascontiguousarray(velocity, float),
            _ZERO3 if acceleration is None else np.ascontiguousarray(acceleration, float),
        )

    def set_com_active(self, active: bool) -> None:
        """CoM task on (stance) or off (flight); the trunk weight follows (in flight the
        legs can only swing if the trunk may counter-rotate a little)."""
        self.com_active = bool(active)

    def set_force_target(self, side: str, force: np.ndarray | None) -> None:
        """Reference contact force [N] (world) for the soft force task, or None."""
        self.force_target[side] = None if force is None else np.ascontiguousarray(force, float)

    def set_trunk_target(self, rotation: np.ndarray) -> None:
        """Pelvis orientation target (world frame rotation matrix)."""
        self.trunk_target = np.asarray(rotation, float)

    def free_trunk_yaw(self) -> None:
        """Leave the pelvis yaw free (the trunk task keeps roll and pitch)."""
        self.trunk_yaw_free = True

    def set_foot_kp(self, side: str, kp: float) -> None:
        """Stiffness [1/s^2] of a sole's pose task (contact or swing)."""
        self.foot_kp[side] = float(kp)

    def set_swing_weights(self, side: str, position: float, orientation: float) -> None:
        """Task weights of a swinging sole's position and orientation."""
        self.swing_weights[side] = (float(position), float(orientation))

    def set_arm_weight(self, weight: float) -> None:
        """Weight of the arm posture [-] (the waist keeps ``waist_weight``)."""
        self.arm_weight = float(weight)

    def solve_with_fallback(self) -> tuple[MomentumWbcResult, bool]:
        """:meth:`solve` (which falls back without the joint-limit constraints itself);
        returns the result and whether that fallback gave it."""
        result = self.solve()
        return result, result.joint_limit_fallback

    # -- quantities -------------------------------------------------------------------

    def centroidal_momentum(self) -> np.ndarray:
        """``[m v_CoM; k]`` [kg m/s, kg m^2/s] about the CoM, world axes."""
        return np.asarray(self.robot.centroidal_map()) @ np.asarray(self.robot.state.qd)

    def _centroidal(self, q: np.ndarray | None = None,
                    qd: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``A_G`` (6 x nv) and ``dA_G qd`` (6) at the current state (``q``, ``qd``: the
        robot's, given by a caller that has them)."""
        import pinocchio as pin

        if q is None or qd is None:
            q, qd = np.asarray(self.robot.state.q), np.asarray(self.robot.state.qd)
        pin.computeCentroidalMomentumTimeVariation(self.model, self.pin_data, q, qd,
                                                   self._zero_v)
        return self.robot.centroidal_map(), np.asarray(self.pin_data.dhg.vector)

    # -- the QP --------------------------------------------------------------------------

    def build(self, joint_limits: bool) -> tuple[placo.Problem, placo.Variable]:
        """Build this tick's QP (returns the problem and its variable).

        Only the contact soles have wrench columns (``x = [qdd, w_c...]``, contacts in
        :data:`g1.SIDES` order). The rows are stacked into one equality block, one
        inequality block (``>= 0``; its last rows are the torque limits, as
        ``placo.Problem.add_limit`` would add them) and one soft block whose rows carry
        ``sqrt(weight)``: the same cost as one soft constraint per task. The blocks live
        in buffers kept per contact set (:meth:`_layout`) and are filled by the compiled
        ``assemble`` of ``controllers/_wbc.c`` from the pinocchio quantities and the
        matrix-vector products computed here (``ndarray.dot``: the BLAS call of ``@`` for
        these C-contiguous operands, the same values at a third of the call's cost); the
        problem, its variable and its constraints are kept per contact set too, the blocks
        written into the constraints' expressions each tick (:class:`_Layout`). The
        torques' affine map ``tau = T x + t`` is kept for :meth:`solve`.
        """
        g = self.gains
        robot = self.robot
        contact = self.contact
        layout = self._layout(contact["left"], contact["right"], joint_limits)
        state = robot.state
        qd = np.asarray(state.qd)
        q = np.asarray(state.q)
        if g.cam_orientation_gain > 0.0:
            # ccrba's A_G is computeCentroidalMap's (Placo's centroidal_map) bit for bit:
            # the one pass gives it with I_G
            pin = self._pin
            A_G = pin.ccrba(self.model, self.pin_data, q, qd)
            I_G = np.asarray(self.pin_data.Ig.inertia)
            pin.computeCentroidalMomentumTimeVariation(self.model, self.pin_data, q, qd,
                                                       self._zero_v)
            dAv = np.asarray(self.pin_data.dhg.vector)
        else:
            A_G, dAv = self._centroidal(q, qd)
        self.last_cam = A_G[3:].dot(qd)
        get_T = robot.get_T_world_frame
        e_t = _transform_error(self.trunk_target, get_T(g1.TRUNK_FRAME))
        cam_ref = self.cam_target
        if g.cam_orientation_gain > 0.0:
            cam_ref = cam_ref + I_G @ (g.cam_orientation_gain * e_t)

        M = robot.mass_matrix()
        h = robot.non_linear_effects()
        jacobian, jacobian_rate = robot.frame_jacobian, robot.frame_jacobian_time_variation
        frame = g1.SOLE_FRAMES["left"]
        J_l, T_l = jacobian(frame, "local_world_aligned"), get_T(frame)
        bias_l = jacobian_rate(frame, "local_world_aligned").dot(qd)
        v_l, e_l = J_l.dot(qd), _transform_error(self.foot_rotation["left"], T_l)
        frame = g1.SOLE_FRAMES["right"]
        J_r, T_r = jacobian(frame, "local_world_aligned"), get_T(frame)
        bias_r = jacobian_rate(frame, "local_world_aligned").dot(qd)
        v_r, e_r = J_r.dot(qd), _transform_error(self.foot_rotation["right"], T_r)
        self.sole_transforms = (T_l, T_r)
        com_on = self.com_active and g.com_weight > 0.0
        J_t = jacobian(g1.TRUNK_FRAME, "local_world_aligned")[3:]
        bias_t = jacobian_rate(g1.TRUNK_FRAME, "local_world_aligned")[3:].dot(qd)
        params = self._gain_params()
        sole_params = (self.foot_kp["left"], self.foot_kp["right"],
                       *self.swing_weights["left"], *self.swing_weights["right"])
        if sole_params != self._sole_params:  # they change at the gait's events
            params[:6] = self._sole_params = sole_params
        params[12] = g.com_weight if com_on else 0.0
        eq_A, eq_b, ineq_A, ineq_b, tau_A, tau_b, S, sb = layout.blocks
        foot, force = self.foot_target, self.force_target
        rows = _wbc.assemble(
            eq_A, eq_b, ineq_A, ineq_b, tau_A, tau_b, S, sb,
            M, h, J_l, J_r, bias_l, bias_r, T_l, T_r, v_l, v_r, e_l, e_r,
            *foot["left"], *foot["right"], force["left"], force["right"],
            A_G, dAv, self.last_cam, np.ascontiguousarray(cam_ref, float), J_t, bias_t,
            J_t.dot(qd), e_t, robot.com_world() if com_on else self._zero3,
            A_G[:3].dot(qd) if com_on else None, *self.com_target,
            q, qd, self.posture, self.q_lower, self.q_upper, self._sqrt_posture_w(),
            self._sqrt_trunk_w(), self._sqrt_cam_w if self._cam_active else None,
            self._sqrt_moment_w, self._v_index, self._q_index,
            contact["left"], contact["right"], joint_limits, params, self.limits)
        self._tau_map = (tau_A, tau_b)
        if layout.limit_b is not None and (caps := self._speed_caps()) is not None:
            # qd + dt qdd <= min(sqrt(2 qdd_safe d_up), cap), >= -min(sqrt(2 qdd_safe
            # d_down), cap): the rows' b are up - qd and down + qd
            b, nj, qdj = layout.limit_b, len(caps), qd[self._v_index]
            np.minimum(b[:nj], caps - qdj, out=b[:nj])
            np.minimum(b[nj:], caps + qdj, out=b[nj:])

        for e, A, b in layout.hard:
            if A is not None:
                e.A = A
            e.b = b
        e = layout.soft
        e.A, e.b = S[:rows], sb[:rows]
        if layout.yaw is not None:
            layout.yaw.A = self._yaw_friction_rows(layout, T_l, T_r)
        return layout.problem, layout.x

    def _speed_caps(self) -> np.ndarray | None:
        """``velocity_limit_ratio`` times the URDF's velocity limits [rad/s] per joint
        (None where the ratio is 0), made again when the gains are replaced."""
        g = self.gains
        if self._caps[0] is not g:
            ratio = g.velocity_limit_ratio
            self._caps = (g, ratio * self._velocity_limits if ratio > 0.0 else None)
        return self._caps[1]

    def _yaw_friction_rows(self, layout: Any, T_l: np.ndarray, T_r: np.ndarray) -> np.ndarray:
        """The rows ``A`` of ``A x >= 0``, ``mu r f_z -+ M_z >= 0`` per contact sole, in its
        axes (``gains.yaw_friction``): the yaw moment friction at the sole's corners can
        give."""
        n = layout.blocks[0].shape[1]
        lever = self.gains.mu * 0.5 * math.hypot(g1.SOLE_LENGTH, g1.SOLE_WIDTH)
        rows = []
        k = 0
        for side, T in (("left", T_l), ("right", T_r)):
            if not self.contact[side]:
                continue
            col = self.nv + 6 * k
            k += 1
            z = np.asarray(T)[:3, 2]  # the sole's z axis in world axes
            row = np.zeros((2, n))
            row[:, col:col + 3] = lever * z
            row[0, col + 3:col + 6] = -z
            row[1, col + 3:col + 6] = z
            rows.append(row)
        return np.vstack(rows)

    def _gain_params(self) -> np.ndarray:
        """The scalars of ``assemble`` (controllers/_wbc.c) from :attr:`gains` (made again
        when the gains are replaced); the first six and ``com_weight`` are the tick's."""
        g = self.gains
        if self._params_gains is not g:
            self._params[:] = (
                0.0, 0.0, 0.0, 0.0, 0.0, 0.0, g.torque_cost, g.mu,
                0.5 * g1.SOLE_WIDTH * g.cop_fraction, 0.5 * g1.SOLE_LENGTH * g.cop_fraction,
                g.min_normal_force, g.force_weight, 0.0, g.com_kp, self.mass, g.cam_gain,
                g.trunk_kp, g.posture_kp, g.qdd_safe)
            self._params_gains = g
            self._sole_params = None
            self._trunk_w.clear()
        return self._params

    def _sqrt_trunk_w(self) -> np.ndarray:
        """sqrt of the trunk task's weights per world axis: stance or flight, the yaw
        free or not."""
        key = (self.com_active, self.trunk_yaw_free)
        w = self._trunk_w.get(key)
        if w is None:
            g = self.gains
            if self.com_active:
                trunk_w = np.array([g.trunk_weight_x, g.trunk_weight_y, g.trunk_weight_z])
            else:
                trunk_w = np.full(3, g.flight_trunk_weight)
                if g.flight_trunk_weight_z is not None:
                    trunk_w[2] = g.flight_trunk_weight_z
            if self.trunk_yaw_free:
                trunk_w[2] = 0.0
            w = self._trunk_w[key] = np.sqrt(trunk_w)
        return w

    def _layout(self, left: bool, right: bool, joint_limits: bool) -> _Layout:
        """The buffers, problem, variable and constraints of a contact set (made on first
        use; the yaw-friction rows are part of the problem where the gains ask for them)."""
        key = (left, right, joint_limits, self.gains.yaw_friction)
        layout = self._layouts.get(key)
        if layout is None:
            layout = self._layouts[key] = _Layout(self, int(left) + int(right), joint_limits)
        return layout

    def _sqrt_posture_w(self) -> np.ndarray:
        """sqrt of the posture weights per joint (waist and arms apart)."""
        key = self.arm_weight
        if self._posture_w_key != key:
            g = self.gains
            weights = np.full(len(g1.JOINT_NAMES), g.posture_weight)
            weights[self._waist_mask] = max(g.waist_weight, g.posture_weight)
            weights[self._arm_mask] = max(self.arm_weight, g.posture_weight)
            self._posture_w = np.sqrt(weights)
            self._posture_w_key = key
        return self._posture_w

    def solve(self) -> MomentumWbcResult:
        """Build and solve the QP; on failure count it and return the last valid torques
        (Placo raises its ``QPError`` as a ``RuntimeError``)."""
        attempts = (True, False) if self.gains.joint_limits else (False,)
        build_time = solve_time = 0.0
        for joint_limits in attempts:
            t0 = time.perf_counter()
            problem, x = self.build(joint_limits)
            t1 = time.perf_counter()
            ok = True
            try:
                problem.solve()
                sol = np.asarray(x.value)
                ok = _wbc.all_finite(sol)
            except RuntimeError:
                ok = False
            t2 = time.perf_counter()
            build_time += t1 - t0
            solve_time += t2 - t1
            if ok:
                break
        if not ok:
            self.failures += 1
            return MomentumWbcResult(self._last_tau.copy(), False, np.zeros(self.nv),
                                     {s: np.zeros(6) for s in g1.SIDES}, build_time,
                                     solve_time)
        fallback = self.gains.joint_limits and not joint_limits
        self.joint_limit_fallbacks += int(fallback)
        # qdd, the wrenches (a sole that is not a contact has no wrench column: w = 0) and
        # tau = tau_A.dot(sol) + tau_b, as copies (controllers/_wbc.c)
        tau_A, tau_b = self._tau_map
        contact = self.contact
        qdd, w_l, w_r, tau, self._last_tau = _wbc.solution(
            sol, tau_A, tau_b, self.nv, contact["left"], contact["right"])
        return MomentumWbcResult(tau, True, qdd, {"left": w_l, "right": w_r}, build_time,
                                 solve_time, fallback)
