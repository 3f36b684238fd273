"""The momentum-aware whole-body QP: dynamics identity, CAM map against finite
differences, contact model, failures counted, standing on it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")
pin = pytest.importorskip("pinocchio")

from slip_gym.controllers.g1_loop import G1Loop, load_humanoid_config, stand_metrics  # noqa: E402
from slip_gym.controllers.momentum_wbc import MomentumGains, MomentumWbc  # noqa: E402
from slip_gym.robots import g1  # noqa: E402


@pytest.fixture(scope="module")
def stance_state():
    """A perturbed standing state: the robot, its posture and a state with velocity."""
    robot = g1.make_placo_robot()
    posture = g1.bent_leg_posture(0.33)
    for name, value in posture.items():
        robot.set_joint(name, value)
    robot.update_kinematics()
    rng = np.random.default_rng(7)
    q = np.asarray(robot.state.q).copy()
    q[7:] += rng.normal(0.0, 0.05, q.size - 7)
    qd = rng.normal(0.0, 0.5, robot.model.nv)
    return robot, posture, q, qd


def _wbc(robot, posture, q, qd, contacts=("left", "right"), **gains):
    wbc = MomentumWbc(robot, MomentumGains(**gains), posture)
    wbc.set_state(q, qd)
    for side in g1.SIDES:
        wbc.set_contact(side, side in contacts)
        wbc.set_foot_target(side, np.asarray(robot.get_T_world_frame(g1.SOLE_FRAMES[side]))[:3, 3])
    wbc.set_com_target(np.asarray(robot.com_world()) + np.array([0.01, 0.0, 0.02]))
    return wbc


@pytest.mark.parametrize("joint_limits", [True, False])
@pytest.mark.parametrize("contacts", [("left", "right"), ("right",), ()])
def test_torques_satisfy_the_floating_base_dynamics(stance_state, contacts, joint_limits):
    """M qdd + h = S^T tau + J_c^T w to 1e-8, torques inside the URDF limits."""
    robot, posture, q, qd = stance_state
    wbc = _wbc(robot, posture, q, qd, contacts, joint_limits=joint_limits)
    result = wbc.solve()
    assert result.ok
    M = np.asarray(robot.mass_matrix())
    h = np.asarray(robot.non_linear_effects())
    lhs = M @ result.qdd + h
    rhs = np.zeros(robot.model.nv)
    rhs[wbc._v_index] = result.tau
    for side in g1.SIDES:
        J = np.asarray(robot.frame_jacobian(g1.SOLE_FRAMES[side], "local_world_aligned"))
        rhs += J.T @ result.wrench[side]
        if side not in contacts:
            assert np.all(result.wrench[side] == 0.0)
    np.testing.assert_allclose(lhs, rhs, atol=1e-8)
    assert np.all(np.abs(result.tau) <= wbc.limits + 1e-9)
    if not contacts:
        # in flight the centroidal momentum changes by gravity alone
        A_G, dAv = wbc._centroidal()
        rate = A_G @ result.qdd + dAv
        np.testing.assert_allclose(rate, [0.0, 0.0, -wbc.mass * 9.81, 0.0, 0.0, 0.0],
                                   atol=1e-6)


@pytest.mark.parametrize("contacts", [("left", "right"), ()])
def test_the_speed_after_the_tick_stays_within_the_velocity_limit_share(stance_state,
                                                                         contacts):
    """With velocity_limit_ratio r the QP keeps |qd + qdd dt| <= r v_max for every joint
    (a knee moving at 0.99 of its URDF limit is braked to r of it, where the QP without
    the ratio leaves it faster)."""
    robot, posture, q, qd = stance_state
    qd = qd.copy()
    knee = robot.get_joint_v_offset("left_knee_joint")
    limits = g1.velocity_limits()
    qd[knee] = 0.99 * limits["left_knee_joint"]
    caps = np.array([limits[n] for n in g1.JOINT_NAMES])
    wbc = _wbc(robot, posture, q, qd, contacts, velocity_limit_ratio=0.8)
    result = wbc.solve()
    assert result.ok and not result.joint_limit_fallback
    after = qd + wbc.gains.dt * result.qdd
    assert np.all(np.abs(after[wbc._v_index]) <= 0.8 * caps + 1e-9)
    assert after[knee] == pytest.approx(0.8 * limits["left_knee_joint"], rel=1e-6)
    free = _wbc(robot, posture, q, qd, contacts).solve()
    assert (qd + wbc.gains.dt * free.qdd)[knee] > 0.85 * limits["left_knee_joint"]


def test_contact_wrench_inside_the_friction_pyramid_and_the_sole(stance_state):
    robot, posture, q, qd = stance_state
    gains = MomentumGains()
    result = _wbc(robot, posture, q, qd).solve()
    assert result.ok
    for side in g1.SIDES:
        R = np.asarray(robot.get_T_world_frame(g1.SOLE_FRAMES[side]))[:3, :3]
        f, m = R.T @ result.wrench[side][:3], R.T @ result.wrench[side][3:]
        assert f[2] >= -1e-9
        assert abs(f[0]) <= gains.mu * f[2] + 1e-9 and abs(f[1]) <= gains.mu * f[2] + 1e-9
        assert abs(m[0]) <= 0.5 * g1.SOLE_WIDTH * f[2] + 1e-9
        assert abs(m[1]) <= 0.5 * g1.SOLE_LENGTH * f[2] + 1e-9


def test_centroidal_momentum_rate_against_finite_differences(stance_state):
    """The CAM task's map: A_G(q) qdd + dA_G(q, qd) qd is the time derivative of
    k = A_G(q) qd, checked by a central difference along (qd, qdd)."""
    robot, posture, q, qd = stance_state
    wbc = _wbc(robot, posture, q, qd)
    rng = np.random.default_rng(3)
    qdd = rng.normal(0.0, 2.0, robot.model.nv)
    A_G, dAv = wbc._centroidal()
    predicted = A_G @ qdd + dAv
    model = robot.model
    data = pin.Data(model)

    def momentum(t):
        q_t = pin.integrate(model, q, qd * t + 0.5 * qdd * t * t)
        return np.asarray(pin.computeCentroidalMap(model, data, q_t)) @ (qd + qdd * t)

    eps = 1e-6
    numeric = (momentum(eps) - momentum(-eps)) / (2.0 * eps)
    np.testing.assert_allclose(predicted, numeric, rtol=1e-5, atol=1e-5)
    # and the momentum the controller reports is A_G qd
    np.testing.assert_allclose(wbc.centroidal_momentum(), A_G @ qd, atol=1e-12)


def test_infeasible_qp_is_reported_and_counted(stance_state):
    robot, posture, q, qd = stance_state
    wbc = _wbc(robot, posture, q, qd)
    first = wbc.solve()
    assert first.ok
    # a normal force no sole may give with the torques it has: the QP is infeasible
    wbc.gains = dataclasses.replace(wbc.gains, min_normal_force=1e5)
    result = wbc.solve()
    assert not result.ok
    assert wbc.failures == 1
    np.testing.assert_array_equal(result.tau, first.tau)  # the last valid torques


def test_per_axis_moment_weights_move_the_centre_of_pressure(stance_state):
    """A low pitch-moment weight lets the QP use the sole's length to regulate the
    pitch momentum; a high one keeps the centre of pressure central."""
    robot, posture, q, qd = stance_state

    def pitch_moment(weight):
        wbc = _wbc(robot, posture, q, qd, ("right",), moment_weight_y=weight,
                   cam_weight_y=100.0)
        wbc.cam_target = np.array([0.0, 3.0, 0.0])
        result = wbc.solve()
        assert result.ok
        R = np.asarray(robot.get_T_world_frame(g1.SOLE_FRAMES["right"]))[:3, :3]
        return abs(float((R.T @ result.wrench["right"][3:])[1]))

    assert pitch_moment(1e-3) > 3.0 * pitch_moment(1e3)


def test_force_task_pulls_the_stance_force_to_its_reference(stance_state):
    """With a reference force and a weight, the one contact's force moves towards it."""
    robot, posture, q, qd = stance_state
    reference = np.array([30.0, 0.0, 500.0])

    def force_error(weight):
        wbc = _wbc(robot, posture, q, qd, ("right",), force_weight=weight)
        wbc.set_force_target("right", reference)
        result = wbc.solve()
        assert result.ok
        return float(np.linalg.norm(result.wrench["right"][:3] - reference))

    assert force_error(10.0) < 0.5 * force_error(0.0)


def test_the_flight_yaw_weight_weighs_the_pelvis_yaw_in_flight_only(stance_state):
    """In flight the pelvis yaw task weighs flight_trunk_weight_z (None: the other axes'
    flight_trunk_weight): heavier, the yaw's acceleration follows its task closer; in
    stance it changes nothing."""
    from slip_gym.controllers.momentum_wbc import _rotation_error

    robot, posture, q, qd = stance_state
    c, s = math.cos(0.2), math.sin(0.2)
    yawed = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def solve(contacts, **gains):
        wbc = _wbc(robot, posture, q, qd, contacts, **gains)
        wbc.set_com_active(bool(contacts))  # as the running gait: the CoM task in stance
        wbc.set_trunk_target(yawed @ wbc._frame_T(g1.TRUNK_FRAME)[:3, :3])
        result = wbc.solve()
        assert result.ok
        return wbc, result

    def yaw_residual(wbc, result):
        J = np.asarray(robot.frame_jacobian(g1.TRUNK_FRAME, "local_world_aligned"))[3:]
        dJ = np.asarray(robot.frame_jacobian_time_variation(g1.TRUNK_FRAME,
                                                            "local_world_aligned"))[3:]
        kp = wbc.gains.trunk_kp
        e = _rotation_error(wbc.trunk_target, wbc._frame_T(g1.TRUNK_FRAME)[:3, :3])
        target = kp * e - 2.0 * math.sqrt(kp) * (J @ qd)
        return abs(float((J @ result.qdd + dJ @ qd - target)[2]))

    base = solve((), flight_trunk_weight=1.0)
    same = solve((), flight_trunk_weight=1.0, flight_trunk_weight_z=1.0)
    np.testing.assert_array_equal(base[1].qdd, same[1].qdd)
    heavy = solve((), flight_trunk_weight=1.0, flight_trunk_weight_z=100.0)
    assert yaw_residual(*heavy) < 0.5 * yaw_residual(*base)
    stance = [solve(("right",), flight_trunk_weight_z=w)[1].qdd for w in (None, 100.0)]
    np.testing.assert_array_equal(*stance)


def test_bad_gains_are_rejected():
    with pytest.raises(ValueError, match="cam_gain"):
        MomentumGains(cam_gain=-1.0)
    with pytest.raises(ValueError, match="flight_trunk_weight_z"):
        MomentumGains(flight_trunk_weight_z=-1.0)
    with pytest.raises(ValueError, match="flight_trunk_weight_z"):
        MomentumGains(flight_trunk_weight_z="100")
    with pytest.raises(ValueError, match="cop_fraction"):
        MomentumGains(cop_fraction=0.0)
    with pytest.raises(ValueError, match="joint_limits"):
        MomentumGains(joint_limits=1)
    with pytest.raises(ValueError, match="torque_cost"):
        MomentumGains(torque_cost=math.nan)


def test_standing_on_the_momentum_qp_with_a_push():
    """The standing loop on the momentum QP: no fall, back within 1 cm after a 40 N x
    0.1 s push, torques inside the limits."""
    config = dataclasses.replace(load_humanoid_config(), momentum=MomentumGains())
    loop = G1Loop(config, "stand")
    assert isinstance(loop.wbc, MomentumWbc)
    loop.add_push(0.5, 0.1, np.array([40.0, 0.0, 0.0]))
    log = loop.run(2.0)
    assert not log.fell
    metrics = stand_metrics(loop, log)
    assert 1e-4 < metrics["com_excursion_after_push_max"] < 0.03
    assert np.linalg.norm(np.asarray(log.com)[-1] - loop.stand_target) < 0.01
    assert loop.wbc.failures == 0
    assert np.all(np.abs(np.asarray(log.tau)) <= loop.limits + 1e-6)
