"""HumanoidRun-v3: the G1 running up to Froude number 1 (registration, the SLIP set
g1_v3 against g1_v2, the run settings v3 adds to v2's controller)."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")

import slip_gym  # noqa: F401
from slip_gym.config import CONFIG_DIR, load_energy_policy, load_slip_config
from slip_gym.controllers.running import RunGait, RunSettings, load_run_config


def test_registered_on_its_set_with_v2s_spaces_and_controller():
    v3 = gym.make("slip_gym/HumanoidRun-v3")
    try:
        env = v3.unwrapped
        slip = load_slip_config("g1_v3")
        assert v3.spec.max_episode_steps == 60
        assert env.slip_params == slip.params
        assert env.target_band == (slip.target_min, slip.target_max) == (0.5, 2.6)
        assert env.policy == load_energy_policy("g1_v3")
        assert np.isclose(env.action_space.low[0], math.radians(65.0))
        assert np.isclose(env.action_space.high[0], math.pi / 2)
        # v2's spaces over the wider speed bounds, v2's controller
        v2 = gym.make("slip_gym/HumanoidRun-v2")
        assert v2.observation_space.shape == v3.observation_space.shape == (2,)
        assert env.version.controller == v2.unwrapped.version.controller == "momentum_wbc"
        assert env.version.template == "energy" and env.version.pushes
        v2.close()
    finally:
        v3.close()


def test_the_v3_set_is_v2s_template_with_room_to_3_5_m_s():
    """g1_v3 is g1_v2's template (mass, stiffness, rest length, apex height, speed step)
    with an energy ceiling of an apex at h* moving at 3.5 m/s, targets to 2.6 m/s
    (Froude number 1.03) and angles down to 65 deg."""
    v3, v2 = load_slip_config("g1_v3"), load_slip_config("g1_v2")
    assert dataclasses.replace(v3.params, energy=v2.params.energy) == v2.params
    a, b = load_energy_policy("g1_v3"), load_energy_policy("g1_v2")
    assert (a.apex_height, a.speed_step) == (b.apex_height, b.speed_step)
    p = v3.params
    ceiling_speed = math.sqrt(2.0 * (p.energy / p.mass - p.gravity * a.apex_height))
    assert ceiling_speed == pytest.approx(3.5, abs=1e-3)
    assert v3.target_max ** 2 / (p.gravity * p.rest_length) == pytest.approx(1.027, abs=1e-3)
    assert v3.angle_min == pytest.approx(math.radians(65.0))


def test_v3_settings_are_v2s_but_for_the_fast_running_ones():
    v2 = load_run_config(CONFIG_DIR / "humanoid" / "g1_run_v2.yaml")
    v3 = load_run_config(CONFIG_DIR / "humanoid" / "g1_run_v3.yaml")
    run_changed = {f.name for f in dataclasses.fields(RunSettings)
                   if getattr(v2.run, f.name) != getattr(v3.run, f.name)}
    assert run_changed == {
        "swing_height", "trunk_pitch_per_speed_deg", "trailing_speed_ratio",
        "touchdown_velocity_ratio", "moving_start", "trailing_end_speed_ratio",
        "touchdown_at_low_apex", "acceleration_energy_ratio", "touchdown_angle_gain",
        *(f"feedforward_{k}" for k in ("speeds", "energy", "angle_deg", "touchdown_deg"))}
    gains_changed = {f.name for f in dataclasses.fields(v2.humanoid.momentum)
                     if getattr(v2.humanoid.momentum, f.name)
                     != getattr(v3.humanoid.momentum, f.name)}
    assert gains_changed == {"waist_weight", "flight_trunk_weight", "velocity_limit_ratio"}
    # the motors' rotor inertia in v3's models only (v0-v2: the URDF's links alone)
    assert v3.humanoid.robot.rotor_inertia and not v2.humanoid.robot.rotor_inertia
    for name in ("g1_run.yaml", "g1_run_v1.yaml"):
        assert not load_run_config(CONFIG_DIR / "humanoid" / name).humanoid.robot.rotor_inertia
    # v2's run settings leave the new ones at their defaults: the same behaviour
    defaults = RunSettings()
    for name in ("moving_start", "trailing_end_speed_ratio", "touchdown_at_low_apex",
                 "acceleration_energy_ratio"):
        assert getattr(v2.run, name) == getattr(defaults, name)


def test_moving_start_swings_from_the_soles_velocity():
    """With ``moving_start`` the first swing curves start at the soles' velocity (the
    start speed forward); without, at rest."""
    for version, forward in (("v3", 2.0), ("v2", 0.0)):
        env = gym.make(f"slip_gym/HumanoidRun-{version}")
        try:
            env.reset(seed=0, options={"apex_speed": 1.4 if version == "v2" else 2.0,
                                       "target_schedule": [1.4]})
            runner = env.unwrapped.runner
            gait = runner.gait
            side = gait.td_side
            start = gait._swing[side].start_velocity
            if forward:
                assert start[0] == pytest.approx(forward, abs=0.05)
                np.testing.assert_allclose(start, runner.sole_velocity(side), atol=1e-12)
            else:
                np.testing.assert_array_equal(start, np.zeros(3))
        finally:
            env.close()


def _flight_left(low_apex: bool, z: float, vz: float, angle_deg: float) -> float:
    gait = RunGait(RunSettings(touchdown_at_low_apex=low_apex))
    gait.angle = math.radians(angle_deg)
    params = load_slip_config("g1_v3").params
    loop = SimpleNamespace(config=SimpleNamespace(slip=params),
                           robot=SimpleNamespace(com_world=lambda: np.array([0.0, 0.0, z])),
                           com_velocity=np.array([2.0, 0.0, vz]))
    return gait._flight_left(loop)


def test_a_flight_whose_apex_is_below_the_touchdown_height_lands_at_the_apex():
    g, l0 = 9.81, 0.671
    height = l0 * math.sin(math.radians(85.0))  # 0.668 m
    # rising at 0.3 m/s from 0.65 m: the apex at 0.6546 m is below the touchdown height
    assert 0.65 + 0.3 ** 2 / (2 * g) < height
    assert _flight_left(True, 0.65, 0.3, 85.0) == pytest.approx(0.3 / g)
    assert _flight_left(False, 0.65, 0.3, 85.0) == 0.03  # the shortest plan
    # an apex above the touchdown height: both plan the descending crossing
    z, vz = 0.66, 0.5
    t = (vz + math.sqrt(vz * vz + 2 * g * (z - height))) / g
    assert _flight_left(True, z, vz, 85.0) == pytest.approx(t)
    assert _flight_left(False, z, vz, 85.0) == pytest.approx(t)


def test_trailing_end_speed_ratio_is_validated():
    with pytest.raises(ValueError, match="trailing_end_speed_ratio"):
        RunSettings(trailing_end_speed_ratio=-0.5)
    with pytest.raises(ValueError, match="trailing_end_speed_ratio"):
        RunSettings(trailing_end_speed_ratio=math.nan)


def test_an_accelerating_stance_asks_a_share_of_the_energy_it_gains():
    """``acceleration_energy_ratio`` r: the stance energy is the asked E' plus
    r max(E' - E_0, 0), E_0 the start apex's energy; nothing more when braking."""
    from slip_gym.controllers.running import Stride

    params = load_slip_config("g1_v3").params
    m, g = params.mass, params.gravity
    for ratio in (0.0, 0.3):
        gait = RunGait(RunSettings(acceleration_energy_ratio=ratio))
        gait.stride = Stride(apex_speed=2.0, apex_height=0.681,
                             touchdown_angle=math.radians(78.0), side="right", t_start=0.0)
        start = m * (g * 0.681 + 0.5 * 2.0 ** 2)
        for asked in (start + 20.0, start - 20.0):
            gait.energy_target = asked
            extra = ratio * max(asked - start, 0.0)
            assert gait.stance_energy(params) == pytest.approx(asked + extra, rel=1e-12)
    with pytest.raises(ValueError, match="acceleration_energy_ratio"):
        RunSettings(acceleration_energy_ratio=-0.1)


def test_the_robot_section_is_read_strictly(tmp_path):
    text = (CONFIG_DIR / "humanoid" / "g1_run_v3.yaml").read_text(encoding="utf-8")
    for bad, named in (("rotor_inertia: maybe", "rotor_inertia"),
                       ("rotor_inertias: true", "rotor_inertias")):
        path = tmp_path / "bad.yaml"
        path.write_text(text.replace("rotor_inertia: true", bad), encoding="utf-8")
        with pytest.raises(ValueError, match=named):
            load_run_config(path)


def test_a_v3_loop_carries_the_rotor_inertia_in_both_models():
    from slip_gym.controllers.g1_loop import G1Loop
    from slip_gym.robots import g1

    config = load_run_config(CONFIG_DIR / "humanoid" / "g1_run_v3.yaml").humanoid
    loop = G1Loop(config, "stand")
    inertias = g1.rotor_inertias()
    for name in g1.JOINT_NAMES:
        assert loop.model.dof_armature[loop.model.joint(name).dofadr[0]] == inertias[name]
        v = loop.robot.get_joint_v_offset(name)
        assert np.asarray(loop.robot.model.armature)[v] == inertias[name]
