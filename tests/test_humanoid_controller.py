"""State coupling, SLIP embedding, phase machine and the closed loop of the G1."""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("placo")

from slip_gym.controllers.g1_loop import (  # noqa: E402
    G1Loop,
    hop_metrics,
    load_humanoid_config,
    stand_metrics,
)
from slip_gym.controllers.phases import Phase, PhaseMachine  # noqa: E402
from slip_gym.controllers.slip_embedding import (  # noqa: E402
    StanceReference,
    SwingTrajectory,
    flight_time,
    slip_com_acceleration,
    time_to_height,
    touchdown_offset,
)
from slip_gym.robots import g1  # noqa: E402
from slip_gym.slip import SlipParams  # noqa: E402


@pytest.fixture(scope="module")
def models():
    model = g1.make_mujoco_model()
    robot = g1.make_placo_robot()
    return model, robot, g1.StateMap(model, robot)


@pytest.fixture(scope="module")
def config():
    return load_humanoid_config()


def _random_state(model, rng):
    qpos = np.zeros(model.nq)
    qpos[0:3] = rng.normal(size=3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    for name in g1.JOINT_NAMES:
        joint = model.joint(name)
        qpos[joint.qposadr[0]] = rng.uniform(*joint.range)
    return qpos, rng.normal(size=model.nv)


# -- state coupling -----------------------------------------------------------------------


def test_state_round_trip(models):
    model, _, index = models
    rng = np.random.default_rng(1)
    for _ in range(20):
        qpos, qvel = _random_state(model, rng)
        q, qd = g1.mujoco_to_placo_state(qpos, qvel, index, model.nq, model.nv)
        back_qpos, back_qvel = g1.placo_to_mujoco_state(q, qd, index, model.nq, model.nv)
        np.testing.assert_allclose(back_qpos, qpos, atol=1e-12)
        np.testing.assert_allclose(back_qvel, qvel, atol=1e-12)


def test_quaternion_order_is_converted(models):
    model, _, index = models
    qpos = np.zeros(model.nq)
    qpos[3:7] = [0.5, 0.5, -0.5, 0.5]  # MuJoCo (w, x, y, z)
    q, _ = g1.mujoco_to_placo_state(qpos, np.zeros(model.nv), index, model.nq, model.nv)
    np.testing.assert_allclose(q[3:7], [0.5, -0.5, 0.5, 0.5])  # pinocchio (x, y, z, w)


def test_velocities_mean_the_same_motion(models):
    """The pelvis origin velocity and the CoM velocity agree between the two sides, so
    the world (MuJoCo) vs local (pinocchio) linear velocity is converted, not copied."""
    model, robot, index = models
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2)
    for _ in range(5):
        qpos, qvel = _random_state(model, rng)
        data.qpos[:], data.qvel[:] = qpos, qvel
        mujoco.mj_forward(model, data)
        q, qd = g1.mujoco_to_placo_state(qpos, qvel, index, model.nq, model.nv)
        robot.state.q, robot.state.qd = q, qd
        robot.update_kinematics()
        jac = robot.frame_jacobian(g1.TRUNK_FRAME, "local_world_aligned")
        np.testing.assert_allclose((jac @ qd)[:3], qvel[:3], atol=1e-9)
        rotation = data.xmat[model.body(g1.TRUNK_FRAME).id].reshape(3, 3)
        np.testing.assert_allclose((jac @ qd)[3:], rotation @ qvel[3:6], atol=1e-9)
        mujoco.mj_subtreeVel(model, data)
        np.testing.assert_allclose(robot.com_jacobian() @ qd, data.subtree_linvel[0], atol=1e-9)


# -- SLIP embedding -------------------------------------------------------------------------


def test_spring_acceleration_is_hooke_along_the_leg():
    params = SlipParams(mass=30.0, stiffness=15_000.0, rest_length=0.7, gravity=9.81, energy=220)
    r = np.array([0.1, 0.0, 0.6])
    a = slip_com_acceleration(r, params)
    force = params.stiffness * (0.7 - np.linalg.norm(r)) * r / np.linalg.norm(r)
    np.testing.assert_allclose(a, force / 30.0 - np.array([0, 0, 9.81]))
    np.testing.assert_allclose(slip_com_acceleration(np.array([0, 0, 0.8]), params), [0, 0, -9.81])


def test_stance_reference_conserves_energy_and_lifts_off_at_rest_length():
    params = SlipParams(mass=33.34, stiffness=15_000.0, rest_length=0.671, energy=224.36)
    ref = StanceReference.from_touchdown(
        np.zeros(3), np.array([0, 0, 0.671]), np.array([0, 0, -0.1]), params
    )
    assert ref.lifted_off
    r = ref.position
    compression = np.clip(params.rest_length - np.linalg.norm(r, axis=1), 0, None)
    energy = (params.mass * params.gravity * r[:, 2]
              + 0.5 * params.mass * np.sum(ref.velocity**2, axis=1)
              + 0.5 * params.stiffness * compression**2)
    np.testing.assert_allclose(energy, params.energy, rtol=1e-6)  # eq. (2) sets E
    assert math.isclose(np.linalg.norm(r[-1]), params.rest_length, abs_tol=1e-9)
    # symmetric vertical bounce: lift-off speed = touchdown speed
    assert math.isclose(ref.velocity[-1, 2], -ref.velocity[0, 2], rel_tol=1e-3)
    assert 0.15 < ref.duration < 0.3
    _, v, a = ref.sample(ref.duration + 0.05)
    assert math.isclose(a[2], -params.gravity)
    assert math.isclose(v[2], ref.velocity[-1, 2] - params.gravity * 0.05, rel_tol=1e-9)


def test_stance_reference_matches_an_adaptive_integrator_in_3d():
    from scipy.integrate import solve_ivp

    params = SlipParams(mass=33.34, stiffness=15_000.0, rest_length=0.671, energy=239.4)
    foot = np.array([0.3, 0.05, 0.0])
    com = np.array([0.19, 0.02, 0.66])
    vel = np.array([0.9, -0.1, -0.6])
    ref = StanceReference.from_touchdown(foot, com, vel, params, regulation="none")
    assert ref.lifted_off

    def rhs(_t, y):
        return np.concatenate([y[3:], slip_com_acceleration(y[:3] - foot, params)])

    def lift(_t, y):
        return np.linalg.norm(y[:3] - foot) - params.rest_length

    lift.terminal, lift.direction = True, 1.0
    sol = solve_ivp(rhs, (1e-3, 1.0), np.concatenate(
        [*ref.sample(1e-3)[:2]]), rtol=1e-11, atol=1e-12, events=lift)
    assert ref.duration == pytest.approx(sol.t_events[0][0], abs=1e-5)
    np.testing.assert_allclose(ref.position[-1], sol.y_events[0][0][:3], atol=1e-6)
    np.testing.assert_allclose(ref.velocity[-1], sol.y_events[0][0][3:], atol=1e-5)
    for i in range(0, len(ref.t), 37):
        np.testing.assert_allclose(
            ref.acceleration[i], slip_com_acceleration(ref.position[i] - foot, params),
            atol=1e-9)
    bottom = StanceReference.from_touchdown(foot, com, vel, params, regulation="bottom")
    r = bottom.position[-1] - foot
    energy = params.mass * (params.gravity * r[2] + 0.5 * bottom.velocity[-1] @ bottom.velocity[-1])
    assert energy == pytest.approx(params.energy, rel=1e-4)  # regulated to E by lift-off



@pytest.mark.parametrize("speed,angle_deg,next_speed", [
    (0.8, 84.0, 1.0), (1.2, 80.0, 0.9), (1.0, 82.0, 1.1)])
def test_push_regulation_is_the_energy_regulating_slip(speed, angle_deg, next_speed):
    """From an apex at h* = 0.681 m: the flight to the touchdown at ``alpha``, the stance
    with the rest-length push, lift-off at ``l0 + d`` with the energy asked for, and the
    next apex speed of :func:`slip_gym.slip.energy_return_map` (RK4 at 0.5 ms against
    the DOP853 kernel)."""
    from slip_gym.slip import energy_return_map

    params = SlipParams(mass=33.34, stiffness=15_000.0, rest_length=0.671, energy=289.4)
    m, g, l0 = params.mass, params.gravity, params.rest_length
    h, alpha = 0.681, math.radians(angle_deg)
    energy = m * g * h + 0.5 * m * speed**2
    target = m * g * h + 0.5 * m * next_speed**2
    z_td = l0 * math.sin(alpha)
    com = np.array([-l0 * math.cos(alpha), 0.0, z_td])
    vel = np.array([speed, 0.0, -math.sqrt(2.0 * g * (h - z_td))])
    ref = StanceReference.from_touchdown(np.zeros(3), com, vel, params, regulation="push",
                                         energy=target)
    assert ref.lifted_off
    r, v = ref.position[-1], ref.velocity[-1]
    assert np.linalg.norm(r) == pytest.approx(ref.liftoff_length, abs=1e-7)  # last step lerped
    assert m * (g * r[2] + 0.5 * v @ v) == pytest.approx(target, rel=1e-5)  # RK4, 0.5 ms
    if target != energy:  # a push lengthens the leg, braking shortens it
        assert (ref.liftoff_length > l0) == (target > energy)
    expected, status = energy_return_map(speed, alpha, target, params, energy=energy)
    assert status == "ok"
    assert v[0] == pytest.approx(expected, abs=2e-4)
    # no push asked for: the conservative stance, lifting off at l0
    same = StanceReference.from_touchdown(np.zeros(3), com, vel, params, regulation="push",
                                          energy=energy)
    assert same.liftoff_length == pytest.approx(l0, abs=1e-6)
    with pytest.raises(ValueError, match="energy"):
        StanceReference.from_touchdown(np.zeros(3), com, vel, params, regulation="push",
                                       energy=-1.0)
    with pytest.raises(ValueError, match="regulation"):
        StanceReference.from_touchdown(np.zeros(3), com, vel, params, regulation="later")

def test_swing_trajectory_boundary_conditions():
    p0, p1 = np.array([0.0, 0.1, 0.0]), np.array([0.05, 0.12, 0.0])
    v0, v1 = np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.0, -0.5])
    swing = SwingTrajectory(p0, p1, 0.1, 0.02, v0, v1)
    pos, vel, acc = swing.sample(0.0)
    np.testing.assert_allclose(pos, p0, atol=1e-12)
    np.testing.assert_allclose(vel, v0, atol=1e-12)
    np.testing.assert_allclose(acc, 0.0, atol=1e-12)
    pos, vel, acc = swing.sample(0.1 - 1e-12)
    np.testing.assert_allclose(pos, p1, atol=1e-9)
    np.testing.assert_allclose(vel, v1, atol=1e-9)
    np.testing.assert_allclose(acc, 0.0, atol=1e-6)
    assert swing.sample(0.05)[0][2] > 0.01  # clearance
    # velocity and acceleration are the derivatives of the position
    h = 1e-6
    for t in (0.02, 0.05, 0.08):
        (pa, va, aa), (pb, vb, _) = swing.sample(t), swing.sample(t + h)
        np.testing.assert_allclose((pb - pa) / h, va, atol=1e-4)
        np.testing.assert_allclose((vb - va) / h, aa, atol=1e-2)


def test_touchdown_offset_and_flight_time():
    np.testing.assert_allclose(touchdown_offset(math.pi / 2, 0.7), [0, 0, -0.7], atol=1e-12)
    off = touchdown_offset(math.radians(68), 1.0)
    assert math.isclose(np.linalg.norm(off), 1.0)
    assert off[0] > 0 and off[2] < 0  # ahead of and below the CoM
    assert math.isclose(time_to_height(0.7, 0.5, 0.7, 9.81), 2 * 0.5 / 9.81)
    # a ballistic flight between equal heights: up and back down to the lift-off height
    for vz, g in ((0.5, 9.81), (1.2, 9.81), (0.3, 1.62)):
        assert flight_time(vz, g) == pytest.approx(2 * vz / g)
        assert flight_time(vz, g) == pytest.approx(time_to_height(0.9, vz, 0.9, g))
        t = flight_time(vz, g)
        assert 0.9 + vz * t - 0.5 * g * t * t == pytest.approx(0.9, abs=1e-12)
    assert flight_time(-0.2, 9.81) == 0.0  # moving down at lift-off: no flight


# -- phase machine -------------------------------------------------------------------------


def test_phase_machine_debounces_and_classifies():
    machine = PhaseMachine(on_force=20.0, off_force=5.0, debounce_ticks=2)
    assert machine.phase is Phase.DOUBLE_SUPPORT
    assert machine.update({"left": 0.0, "right": 100.0}) is Phase.DOUBLE_SUPPORT  # 1 tick
    assert machine.update({"left": 0.0, "right": 100.0}) is Phase.RIGHT_STANCE
    assert machine.update({"left": 0.0, "right": 0.0}) is Phase.RIGHT_STANCE
    assert machine.update({"left": 0.0, "right": 0.0}) is Phase.FLIGHT
    assert machine.update({"left": 10.0, "right": 0.0}) is Phase.FLIGHT  # below on_force
    machine.update({"left": 30.0, "right": 0.0})
    assert machine.update({"left": 30.0, "right": 0.0}) is Phase.LEFT_STANCE
    with pytest.raises(ValueError):
        PhaseMachine(on_force=1.0, off_force=2.0)


# -- configuration --------------------------------------------------------------------------


def test_config_is_strict(tmp_path, config):
    assert math.isclose(config.slip.mass, 33.34)
    from slip_gym.config import CONFIG_DIR

    text = (CONFIG_DIR / "humanoid" / "g1.yaml").read_text()
    path = tmp_path / "g1.yaml"
    path.write_text(text.replace("slip:", "slip:\n  typo_key: 1.0", 1))
    with pytest.raises(ValueError, match="typo_key"):
        load_humanoid_config(path)


# -- closed loop -----------------------------------------------------------------------------


def test_standing_two_seconds_with_a_push(config):
    loop = G1Loop(config, "stand")
    loop.add_push(0.5, 0.1, np.array([40.0, 0.0, 0.0]))  # 40 N x 0.1 s at the pelvis
    log = loop.run(2.0)
    assert not log.fell
    metrics = stand_metrics(loop, log)
    assert metrics["com_error_rest_before_push_max"] < 0.01
    assert 1e-4 < metrics["com_excursion_after_push_max"] < 0.02  # it was pushed
    assert metrics["com_error_rest_last_2s_max"] < 0.01
    com = np.asarray(log.com)
    assert np.linalg.norm(com[-1] - loop.stand_target) < 0.01
    assert loop.wbc.failures == 0
    tau = np.abs(np.asarray(log.tau))
    assert np.all(tau <= loop.limits + 1e-6)


def test_bad_hop_settings_are_rejected():
    from slip_gym.controllers.g1_loop import HopSettings

    with pytest.raises(ValueError, match="energy_regulation"):
        HopSettings(energy_regulation="sometimes")
    with pytest.raises(ValueError, match="touchdown_angle"):
        HopSettings(touchdown_angle=2.0)


def test_qp_failure_is_counted_and_handled(config):
    loop = G1Loop(config, "stand")
    for _ in range(5):
        loop.step()
    last = np.asarray(loop.log.tau[-1])
    # an infeasible problem: hard CoM and trunk tasks with (almost) no torque
    for name in g1.JOINT_NAMES:
        loop.wbc.solver.set_torque_limit(name, 1e-3)
    loop.wbc.trunk_task.configure("trunk", "hard", 1.0)
    loop.wbc.com_task.configure("com", "hard", 1.0)
    loop.wbc.set_com_target(loop.stand_target + np.array([0.0, 0.0, 0.1]))
    result = loop.wbc.solve()
    assert not result.ok
    assert loop.wbc.failures == 1
    assert np.any(last != 0.0)
    np.testing.assert_array_equal(result.tau, last)  # the torques of the last valid solve
    result.tau[:] = 0.0  # the caller's copy: changing it leaves the fallback torques alone
    again = loop.wbc.solve()
    assert not again.ok and loop.wbc.failures == 2
    np.testing.assert_array_equal(again.tau, last)

    class Raising:
        def solve(self, integrate):
            raise RuntimeError("QP infeasible")

    loop.wbc.solver = Raising()
    loop.step()  # no exception ends the episode
    assert loop.wbc.failures == 3
    assert loop.log.qp_ok[-1] is False
    assert np.all(np.isfinite(loop.log.tau[-1]))
    assert last.shape == loop.log.tau[-1].shape


@pytest.mark.slow
def test_hopping_twenty_hops_with_flight(config):
    loop = G1Loop(config, "hop")
    log = loop.run(7.0)
    metrics = hop_metrics(loop, log)
    assert not log.fell
    assert metrics["consecutive_hops"] >= 20
    assert metrics["stance_com_z_error_max"] < 0.03
    assert metrics["peak_torque_ratio"] <= 1.0 + 1e-9


# -- one loop, gaits as strategies ---------------------------------------------------------


def test_the_loop_takes_a_gait_name_or_a_gait(config):
    from slip_gym.controllers.g1_loop import Gait, StandGait

    with pytest.raises(ValueError, match="'walk'"):
        G1Loop(config, "walk")
    with pytest.raises(TypeError, match="Gait"):
        G1Loop(config, 3)

    class Counting(StandGait):
        name = "counting"

        def __init__(self):
            self.planned = self.observed = 0

        def plan(self, loop, sensed):
            self.planned += 1
            return super().plan(loop, sensed)

        def observe(self, loop, sensed, result):
            self.observed += 1
            assert loop.t == pytest.approx(self.observed * loop.model.opt.timestep)

    gait = Counting()
    assert isinstance(gait, Gait)
    loop = G1Loop(config, gait)
    loop.run(0.01)
    assert loop.mode == "counting"
    assert gait.planned == gait.observed == len(loop.log.t) == 10
    assert set(loop.cpu_time) == {"tick", "mujoco_step", "qp_build", "qp_solve"}
    assert loop.cpu_time["tick"] >= loop.cpu_time["mujoco_step"] > 0.0


def test_fall_thresholds_come_from_the_config(tmp_path, config):
    import dataclasses

    from slip_gym.config import CONFIG_DIR
    from slip_gym.controllers.g1_loop import FallSettings

    # standing, the pelvis is about 0.7 m up: a threshold above it is a fall at once
    loop = G1Loop(dataclasses.replace(config, fall=FallSettings(pelvis_height=0.9)), "stand")
    log = loop.run(0.05)
    assert log.fell and len(log.t) == 1
    assert loop.fall_reason() == "fall_pelvis_height"
    assert G1Loop(config, "stand").fall_reason() is None
    text = (CONFIG_DIR / "humanoid" / "g1.yaml").read_text()
    path = tmp_path / "g1.yaml"
    path.write_text(text.replace("  tilt_deg: 45.0", "  tilt_deg: 5.0", 1))
    assert load_humanoid_config(path).fall.tilt_deg == 5.0
    path.write_text(text.replace("  tilt_deg: 45.0", "  tilt_dg: 5.0", 1))
    with pytest.raises(ValueError, match="tilt_dg"):
        load_humanoid_config(path)
    with pytest.raises(ValueError, match="knee_height"):
        FallSettings(knee_height=-1.0)


def test_a_body_at_the_floor_is_a_fall(config):
    """A geom above the knees whose bounding sphere reaches below the floor, or a knee
    origin below ``knee_height``, is a body contact; the feet's geoms are not."""
    import dataclasses

    from slip_gym.controllers.g1_loop import FallSettings

    loop = G1Loop(config, "stand")
    detector = loop.fall_detector
    assert loop.fall_reason() is None
    for geom, radius in zip(detector._geoms[:3], detector._radius[:3], strict=True):
        z = float(loop.data.geom_xpos[geom, 2])
        loop.data.geom_xpos[geom, 2] = radius * (1.0 - 1e-9)
        assert loop.fall_reason() == "fall_body_contact"
        loop.data.geom_xpos[geom, 2] = radius
        assert loop.fall_reason() is None
        loop.data.geom_xpos[geom, 2] = z
    feet = [i for i in range(loop.model.ngeom) if i not in set(detector._geoms.tolist())]
    loop.data.geom_xpos[feet, 2] = -1.0
    assert loop.fall_reason() is None
    high_knees = G1Loop(dataclasses.replace(config, fall=FallSettings(knee_height=1.0)), "stand")
    assert high_knees.fall_reason() == "fall_body_contact"
