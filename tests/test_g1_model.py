"""The G1 description is the same for MuJoCo and Placo: mass, joints, limits, feet FK."""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("placo")

from slip_gym.robots import g1  # noqa: E402


@pytest.fixture(scope="module")
def models():
    model = g1.make_mujoco_model()
    robot = g1.make_placo_robot()
    return model, robot, g1.StateMap(model, robot)


def _random_state(model, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    qpos = np.zeros(model.nq)
    qvel = rng.normal(size=model.nv)
    qpos[0:3] = rng.normal(size=3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    for name in g1.JOINT_NAMES:
        joint = model.joint(name)
        lo, hi = joint.range
        qpos[joint.qposadr[0]] = rng.uniform(lo, hi)
    return qpos, qvel


def test_total_mass_is_equal(models):
    model, robot, _ = models
    assert math.isclose(float(np.sum(model.body_mass)), robot.total_mass(), rel_tol=1e-9)
    assert 33.0 < robot.total_mass() < 33.7  # the G1's URDF: 33.3 kg


def test_joint_lists_are_equal(models):
    model, robot, _ = models
    mj_hinges = [
        model.joint(i).name for i in range(model.njnt)
        if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
    ]
    assert mj_hinges == list(g1.JOINT_NAMES)
    assert list(robot.joint_names()) == list(g1.JOINT_NAMES)
    assert model.nv == len(robot.state.qd) == 6 + 29
    assert model.nq == len(robot.state.q) == 7 + 29


def test_actuators_are_torque_motors_with_urdf_effort_limits(models):
    model, robot, _ = models
    efforts = g1.effort_limits()
    pin_effort = np.asarray(robot.model.effortLimit)
    for name in g1.JOINT_NAMES:
        act = model.actuator(name)
        assert act.trntype == mujoco.mjtTrn.mjTRN_JOINT
        assert model.actuator_gainprm[act.id, 0] == 1.0  # tau = ctrl
        assert model.actuator_ctrllimited[act.id]
        np.testing.assert_allclose(act.ctrlrange, [-efforts[name], efforts[name]])
        assert pin_effort[robot.get_joint_v_offset(name)] == efforts[name]
    assert efforts["left_knee_joint"] == 139.0
    assert efforts["left_hip_pitch_joint"] == 88.0
    assert efforts["left_ankle_pitch_joint"] == 35.0


def test_velocity_limits_are_the_urdf_ones(models):
    """g1.velocity_limits() reads the URDF's <limit velocity>: pinocchio, which parses the
    same file, holds the same values."""
    _, robot, _ = models
    speeds = g1.velocity_limits()
    assert set(speeds) == set(g1.JOINT_NAMES)
    pin_velocity = np.asarray(robot.model.velocityLimit)
    for name in g1.JOINT_NAMES:
        assert pin_velocity[robot.get_joint_v_offset(name)] == speeds[name]
    assert speeds["left_knee_joint"] == 20.0
    assert speeds["right_hip_pitch_joint"] == 32.0
    assert speeds["left_ankle_pitch_joint"] == 30.0
    assert speeds["waist_pitch_joint"] == 30.0


def test_joint_ranges_are_equal(models):
    model, robot, _ = models
    lower = np.asarray(robot.model.lowerPositionLimit)
    upper = np.asarray(robot.model.upperPositionLimit)
    for name in g1.JOINT_NAMES:
        i = robot.get_joint_offset(name)
        np.testing.assert_allclose(model.joint(name).range, [lower[i], upper[i]], atol=1e-9)


def test_feet_and_com_forward_kinematics_agree(models):
    model, robot, index = models
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    for _ in range(10):
        qpos, qvel = _random_state(model, rng)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        q, _ = g1.mujoco_to_placo_state(qpos, qvel, index, model.nq, model.nv)
        robot.state.q = q
        robot.update_kinematics()
        for side in g1.SIDES:
            T = robot.get_T_world_frame(g1.SOLE_FRAMES[side])
            site = data.site(g1.SOLE_FRAMES[side])
            np.testing.assert_allclose(T[:3, 3], site.xpos, atol=1e-9)
            np.testing.assert_allclose(T[:3, :3], site.xmat.reshape(3, 3), atol=1e-9)
            body = data.body(g1.FOOT_BODIES[side])
            T_body = robot.get_T_world_frame(g1.FOOT_BODIES[side])
            np.testing.assert_allclose(T_body[:3, 3], body.xpos, atol=1e-9)
        np.testing.assert_allclose(robot.com_world(), data.subtree_com[0], atol=1e-9)


def test_only_the_foot_spheres_touch_the_floor(models):
    model, _, _ = models
    colliding = [
        i for i in range(model.ngeom) if model.geom_contype[i] or model.geom_conaffinity[i]
    ]
    floor = model.geom("floor").id
    spheres = [i for i in colliding if i != floor]
    assert len(spheres) == 8
    for i in spheres:
        assert model.geom_type[i] == mujoco.mjtGeom.mjGEOM_SPHERE
        body = model.body(model.geom_bodyid[i]).name
        assert body in g1.FOOT_BODIES.values()
        # the sphere bottoms lie on the sole plane
        assert math.isclose(model.geom_pos[i][2] - model.geom_size[i][0], g1.SOLE_OFFSET[2])


def test_sole_frame_is_centred_between_the_contact_spheres():
    xs = [p[0] for p in g1.SOLE_CONTACT_POINTS]
    ys = [p[1] for p in g1.SOLE_CONTACT_POINTS]
    assert math.isclose(g1.SOLE_OFFSET[0], 0.5 * (min(xs) + max(xs)))
    assert math.isclose(g1.SOLE_LENGTH, max(xs) - min(xs))
    assert g1.SOLE_WIDTH <= max(ys) - min(ys)


def test_pelvis_tilt_counts_roll_and_pitch_not_yaw():
    from scipy.spatial.transform import Rotation

    def wxyz(rot):
        x, y, z, w = rot.as_quat()
        return np.array([w, x, y, z])

    assert g1.pelvis_tilt(np.array([1.0, 0.0, 0.0, 0.0])) == 0.0
    assert g1.pelvis_tilt(wxyz(Rotation.from_euler("z", 90, degrees=True))) < 1e-12
    for axis in "xy":
        tilt = g1.pelvis_tilt(wxyz(Rotation.from_euler(axis, 30, degrees=True)))
        assert tilt == pytest.approx(np.radians(30))
    # yaw 60 deg then pitch 20 deg (intrinsic): a 20 deg tilt
    rot = Rotation.from_euler("ZY", [60, 20], degrees=True)
    assert g1.pelvis_tilt(wxyz(rot)) == pytest.approx(np.radians(20))
    # upside down, and an unnormalised quaternion
    assert g1.pelvis_tilt(wxyz(Rotation.from_euler("x", 180, degrees=True))) == pytest.approx(np.pi)
    assert g1.pelvis_tilt(3.0 * wxyz(Rotation.from_euler("y", 40, degrees=True))) == pytest.approx(
        np.radians(40))


def test_foot_normal_forces_by_geom_sides_are_the_contacts_sums(models):
    model, _, _ = models
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    data.qpos[2] = 1.0
    mujoco.mj_forward(model, data)
    while data.ncon < 8:  # lowered until every foot sphere presses on the floor
        data.qpos[2] -= 0.002
        mujoco.mj_forward(model, data)
    foot_body = g1.foot_body_ids(model)
    expected = {s: 0.0 for s in g1.SIDES}
    wrench = np.zeros(6)
    for i in range(data.ncon):
        for geom in data.contact.geom[i]:
            side = foot_body.get(int(model.geom_bodyid[geom]))
            if side is not None:
                mujoco.mj_contactForce(model, data, i, wrench)
                expected[side] += float(wrench[0])
    assert min(expected.values()) > 0.0
    geom_side = g1.foot_geom_sides(model)
    assert g1.foot_normal_forces(model, data, geom_side=geom_side) == expected
    assert g1.foot_normal_forces(model, data, foot_body) == expected
    assert g1.foot_normal_forces(model, data) == expected


def test_rotor_inertias_cover_every_joint_and_default_off(models):
    model, robot, _ = models
    inertias = g1.rotor_inertias()
    assert set(inertias) == set(g1.JOINT_NAMES)
    assert all(0.003 < value < 0.03 for value in inertias.values())
    assert inertias["left_knee_joint"] == inertias["right_hip_roll_joint"] == 0.025101925
    assert inertias["right_ankle_roll_joint"] == 0.00721945
    # without the option neither model has any (the URDF's joints move their links only)
    assert not np.any(model.dof_armature)
    assert not np.any(np.asarray(robot.model.armature))


def test_rotor_inertia_is_the_same_in_both_mass_matrices(models):
    """With rotor_inertia, each joint's diagonal entry of the mass matrix grows by its
    rotor inertia in MuJoCo (mj_fullM) and in pinocchio (Placo's mass_matrix) alike, and
    the joint block of the two matrices stays equal at random states."""
    _, _, index = models
    model = g1.make_mujoco_model(rotor_inertia=True)
    robot = g1.make_placo_robot(rotor_inertia=True)
    plain = g1.make_placo_robot()
    inertias = g1.rotor_inertias()
    for name in g1.JOINT_NAMES:
        assert model.dof_armature[model.joint(name).dofadr[0]] == inertias[name]
        assert np.asarray(robot.model.armature)[robot.get_joint_v_offset(name)] == inertias[name]
    data = mujoco.MjData(model)
    rng = np.random.default_rng(11)
    mj_dofs = [model.joint(name).dofadr[0] for name in g1.JOINT_NAMES]
    pin_dofs = [robot.get_joint_v_offset(name) for name in g1.JOINT_NAMES]
    added = np.array([inertias[name] for name in g1.JOINT_NAMES])
    for _ in range(3):
        qpos, qvel = _random_state(model, rng)
        data.qpos[:], data.qvel[:] = qpos, qvel
        mujoco.mj_forward(model, data)
        M_mj = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, M_mj)
        q, qd = g1.mujoco_to_placo_state(qpos, qvel, index, model.nq, model.nv)
        for r in (robot, plain):
            r.state.q, r.state.qd = q, qd
            r.update_kinematics()
        M = robot.mass_matrix()
        np.testing.assert_allclose(M[np.ix_(pin_dofs, pin_dofs)],
                                   M_mj[np.ix_(mj_dofs, mj_dofs)], atol=1e-9)
        np.testing.assert_allclose(np.diag(M - plain.mass_matrix())[pin_dofs], added,
                                   atol=1e-12)
