"""Whole-body inverse dynamics of the G1 with Placo's ``DynamicsSolver`` (1 kHz).

Each tick the solver finds joint accelerations ``qdd``, joint torques ``tau`` and
contact wrenches ``f`` of the active contacts that satisfy the floating-base dynamics

    M(q) qdd + h(q, qd) = S^T tau + J_c(q)^T f,     |tau_i| <= tau_max_i (URDF effort),

with the joint limits kept (Placo bounds the velocity towards a limit by
``sqrt(2 qdd_safe (q_max - q))``; its default ``qdd_safe`` of 1 rad/s^2 caps a knee at
about 1 rad/s and makes the hopping QP infeasible, so ``qdd_safe`` is a gain here), ``f``
inside the friction pyramids (``mu``) and the centre of pressure inside each
sole rectangle, while minimising the weighted task errors. Every task asks for an
acceleration ``ddx* = ddx_ref + kp (x_ref - x) + kd (dx_ref - dx)`` with
``kd = 2 sqrt(kp)`` (critical damping) unless set:

- ``com``: the centre of mass (soft, weight ``com_weight``); off in flight, where the CoM
  is ballistic whatever the joints do;
- ``trunk``: the pelvis orientation (soft); ``upper_body``: waist and arm joints at
  their posture (soft);
- ``left_foot``/``right_foot``: sole frame pose; ``hard`` while the foot is a contact
  (its acceleration is then held at the PD value by the contact wrench), soft with
  weight ``swing_weight`` while it swings;
- ``posture``: all joints towards a reference posture (soft, small weight);
- torque regularisation ``torque_cost * sum(tau^2)`` and contact-moment regularisation
  ``moment_weight * |m|^2`` per sole. Placo's planar contact bounds the centre of
  pressure and the friction force but leaves the yaw moment free; MuJoCo's four
  point contacts per sole (condim 3) cannot always supply it, and without this cost
  the soles twist and slide as soon as their normal force is small.

A QP that fails (an exception from Placo or ``success == False``) is counted in
:attr:`PlacoWbc.failures` and the last valid torques are returned again; the episode
goes on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from slip_gym.robots import g1

if TYPE_CHECKING:
    import placo

__all__ = ["PlacoWbc", "WbcGains", "WbcResult"]


@dataclass(frozen=True)
class WbcGains:
    """Task gains [1/s^2], weights [-] and contact model of the whole-body controller."""

    com_kp: float = 400.0
    com_weight: float = 1.0
    trunk_kp: float = 400.0
    trunk_weight: float = 1.0
    flight_trunk_weight: float = 0.01
    upper_body_weight: float = 1.0
    foot_kp: float = 1000.0
    swing_weight: float = 10.0
    posture_kp: float = 100.0
    posture_weight: float = 1e-3
    torque_cost: float = 1e-4
    mu: float = 0.8
    moment_weight: float = 0.1
    qdd_safe: float = 100.0
    dt: float = 0.001

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0.0):
                raise ValueError(f"WbcGains.{name} must be a finite number >= 0, got {value!r}")
        if self.dt <= 0.0:
            raise ValueError(f"WbcGains.dt must be > 0, got {self.dt!r}")


@dataclass(frozen=True)
class WbcResult:
    """Joint torques [N m] in :data:`g1.JOINT_NAMES` order, whether the QP succeeded, the
    wall-clock solve time [s] and the CPU time of this thread in the solve [s] (the
    latter excludes time the process was preempted on a shared core)."""

    tau: np.ndarray
    ok: bool
    solve_time: float
    solve_cpu_time: float = float("nan")


class PlacoWbc:
    """Placo dynamics solver with CoM, trunk, two sole and posture tasks and two planar
    sole contacts (friction ``mu``, sole rectangle from :mod:`slip_gym.robots.g1`)."""

    def __init__(
        self, robot: placo.RobotWrapper, gains: WbcGains, posture: dict[str, float]
    ) -> None:
        import placo

        self.robot = robot
        self.gains = gains
        self.failures = 0
        self.joint_limit_fallbacks = 0
        self._posture = dict(posture)
        self.solver = placo.DynamicsSolver(robot)
        self.solver.dt = gains.dt
        self.solver.mask_fbase(False)
        self.solver.enable_torque_limits(True)
        self.solver.enable_joint_limits(True)
        self.solver.torque_cost = gains.torque_cost
        robot.update_kinematics()

        self.foot_task = {}
        self.contact = {}
        for side in g1.SIDES:
            frame = g1.SOLE_FRAMES[side]
            task = self.solver.add_frame_task(frame, robot.get_T_world_frame(frame))
            task.configure(f"{side}_foot", "hard", 1.0, 1.0)
            task.position().kp = gains.foot_kp
            task.orientation().kp = gains.foot_kp
            contact = self.solver.add_planar_contact(task)
            contact.length = g1.SOLE_LENGTH
            contact.width = g1.SOLE_WIDTH
            contact.mu = gains.mu
            contact.weight_moments = gains.moment_weight
            self.foot_task[side] = task
            self.contact[side] = contact
        self.com_task = self.solver.add_com_task(robot.com_world())
        self.com_task.configure("com", "soft", gains.com_weight)
        self.com_task.kp = gains.com_kp
        self.trunk_task = self.solver.add_orientation_task(g1.TRUNK_FRAME, np.eye(3))
        self.trunk_task.configure("trunk", "soft", gains.trunk_weight)
        self.trunk_task.kp = gains.trunk_kp
        # The upper body (waist and arms) held at its posture: otherwise the QP swings
        # the light arms and leans the torso to shift the CoM, until the waist pitch
        # reaches its limit (a MuJoCo limit impulse) and the arms spin at ~10 rad/s.
        upper = (*g1.WAIST_JOINTS, *g1.ARM_JOINTS["left"], *g1.ARM_JOINTS["right"])
        self.upper_body_task = self.solver.add_joints_task()
        self.upper_body_task.set_joints({name: posture[name] for name in upper})
        self.upper_body_task.configure("upper_body", "soft", gains.upper_body_weight)
        self.upper_body_task.kp = gains.posture_kp
        self.posture_task = self.solver.add_joints_task()
        self.posture_task.set_joints(dict(posture))
        self.posture_task.configure("posture", "soft", gains.posture_weight)
        self.posture_task.kp = gains.posture_kp
        for name in g1.JOINT_NAMES:
            self.solver.set_qdd_safe(name, gains.qdd_safe)
        self._v_index = np.array([robot.get_joint_v_offset(n) for n in g1.JOINT_NAMES])
        self._last_tau = np.zeros(len(g1.JOINT_NAMES))
        self._com_on = True

    # -- state and targets ----------------------------------------------------------------

    def set_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Set the measured pinocchio state (see :func:`g1.mujoco_to_placo_state`)."""
        self.robot.state.q = q
        self.robot.state.qd = qd
        self.robot.update_kinematics()

    def set_contact(self, side: str, active: bool) -> None:
        """Make a sole a contact (hard pose task, contact wrench on) or a swing foot."""
        if self.contact[side].active == active:
            return
        self.contact[side].active = active
        if active:
            self.foot_task[side].configure(f"{side}_foot", "hard", 1.0, 1.0)
        else:
            w = self.gains.swing_weight
            self.foot_task[side].configure(f"{side}_foot", "soft", w, w)

    def set_foot_target(
        self,
        side: str,
        position: np.ndarray,
        velocity: np.ndarray | None = None,
        acceleration: np.ndarray | None = None,
    ) -> None:
        """Sole target [m, m/s, m/s^2], world frame; the sole is kept flat (yaw 0)."""
        task = self.foot_task[side]
        task.T_world_frame = _translation(position)
        task.position().dtarget_world = np.zeros(3) if velocity is None else velocity
        task.position().ddtarget_world = np.zeros(3) if acceleration is None else acceleration

    def set_com_target(
        self,
        position: np.ndarray,
        velocity: np.ndarray | None = None,
        acceleration: np.ndarray | None = None,
    ) -> None:
        """CoM target [m, m/s, m/s^2] in the world frame."""
        self.com_task.target_world = np.asarray(position, dtype=float)
        self.com_task.dtarget_world = np.zeros(3) if velocity is None else velocity
        self.com_task.ddtarget_world = np.zeros(3) if acceleration is None else acceleration

    def set_com_active(self, active: bool) -> None:
        """Switch the CoM task on (stance) or off (flight: the CoM is ballistic, and the
        trunk weight drops to ``flight_trunk_weight`` since the angular momentum is
        conserved: the legs can only swing if the trunk may counter-rotate a little)."""
        if active != self._com_on:
            g = self.gains
            self.com_task.configure("com", "soft", g.com_weight if active else 0.0)
            trunk_weight = g.trunk_weight if active else g.flight_trunk_weight
            self.trunk_task.configure("trunk", "soft", trunk_weight)
            self._com_on = active

    def set_trunk_target(self, rotation: np.ndarray) -> None:
        """Pelvis orientation target (world frame rotation matrix)."""
        self.trunk_task.R_world_frame = rotation

    def free_trunk_yaw(self) -> None:
        """Leave the pelvis yaw free (the trunk task keeps roll and pitch)."""
        self.trunk_task.mask.set_axises("xy", "world")

    def set_foot_kp(self, side: str, kp: float) -> None:
        """Position and orientation stiffness [1/s^2] of a sole's task."""
        task = self.foot_task[side]
        task.position().kp = kp
        task.orientation().kp = kp

    def set_swing_weights(self, side: str, position: float, orientation: float) -> None:
        """Task weights of a swinging sole (ignored while the sole is a contact)."""
        if not self.contact[side].active:
            self.foot_task[side].configure(f"{side}_foot", "soft", position, orientation)

    def set_arm_weight(self, weight: float) -> None:
        """Hold the arms with ``weight`` and the waist with ``upper_body_weight`` apart
        (by default both share the upper-body task)."""
        self.upper_body_task.configure("upper_body", "soft", weight)
        waist = self.solver.add_joints_task()
        waist.set_joints({n: self._posture[n] for n in g1.WAIST_JOINTS})
        waist.configure("waist", "soft", self.gains.upper_body_weight)
        waist.kp = self.gains.posture_kp
        self._waist_task = waist

    def solve_with_fallback(self) -> tuple[WbcResult, bool]:
        """:meth:`solve`; a QP that fails is solved again without Placo's joint-limit
        constraints (torque limits stay; MuJoCo enforces the joint ranges). Returns the
        result and whether the fallback gave it (then counted in
        :attr:`joint_limit_fallbacks`, not in :attr:`failures`)."""
        result = self.solve()
        if result.ok:
            return result, False
        self.solver.enable_joint_limits(False)
        try:
            retry = self.solve()
        finally:
            self.solver.enable_joint_limits(True)
        if retry.ok:
            self.failures -= 1  # counted once, as a fallback
            self.joint_limit_fallbacks += 1
            return retry, True
        return result, False

    # -- solving -----------------------------------------------------------------------

    def solve(self) -> WbcResult:
        """Solve the QP; on failure count it and return the last valid torques."""
        start = time.perf_counter()
        start_cpu = time.thread_time()
        try:
            result = self.solver.solve(False)
            ok = bool(result.success)
            tau = np.asarray(result.tau)[self._v_index] if ok else None
            if tau is not None and not np.all(np.isfinite(tau)):
                ok = False
        except (RuntimeError, ValueError):
            ok = False
            tau = None
        elapsed = time.perf_counter() - start
        elapsed_cpu = time.thread_time() - start_cpu
        if not ok:
            self.failures += 1
            return WbcResult(self._last_tau.copy(), False, elapsed, elapsed_cpu)
        self._last_tau = tau.copy()
        return WbcResult(tau, True, elapsed, elapsed_cpu)


def _translation(position: np.ndarray) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, 3] = position
    return transform
