"""HumanoidRun-v0 and the running controller: config, SLIP pieces, one stride, check_env."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym.config import CONFIG_DIR, load_slip_config
from slip_gym.controllers.running import RunSettings, _lateral_reference, load_run_config
from slip_gym.controllers.slip_embedding import StanceReference
from slip_gym.slip import return_map
from slip_gym.slip.analysis import stride_period

INFO_KEYS = {
    "next_apex_speed", "target_speed", "apex_height", "flight_time", "stance_time",
    "slip_prediction", "peak_ground_force", "qp_failures", "torque_saturation_time",
    "reward_tracking", "reward_failure", "status", "joint_limit_fallbacks",
}


def test_slip_set_g1_is_the_run_template():
    assert load_slip_config("g1").params == load_run_config().humanoid.slip


def test_run_config_is_strict(tmp_path):
    text = (CONFIG_DIR / "humanoid" / "g1_run.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  lift_time:", "  lift_tme:"))
    with pytest.raises(ValueError, match="lift_tme"):
        load_run_config(bad)


@pytest.mark.parametrize("field,value", [
    ("energy_regulation", "sometimes"), ("first_side", "middle"),
    ("touchdown_angle", 2.0), ("swing_height", -0.1),
])
def test_run_settings_validated(field, value):
    with pytest.raises(ValueError, match=field):
        RunSettings(**{field: value})


def test_template_feedback_moves_the_touchdown_towards_the_template():
    from slip_gym.controllers.running import RunGait, Stride

    params = load_slip_config("g1").params
    v, a = 0.8, math.radians(85.0)
    pred = float(return_map(v, a, params)[0])
    lo, hi = return_map(np.array([v, v]), np.array([a - math.radians(0.5),
                                                    a + math.radians(0.5)]), params)[0]
    slope = (hi - lo) / math.radians(1.0)

    def stride(next_speed, complete=True):
        s = Stride(v, 0.7, a, "left", 0.0, next_apex_speed=next_speed)
        s.complete = complete
        return s

    gait = RunGait(RunSettings(template_feedback_gain=0.5))
    gait.adapt(stride(pred - 0.05), params)  # the robot is slower: land steeper
    assert gait.angle_bias == pytest.approx(0.5 * 0.05 / slope, rel=1e-9)
    assert gait.planned_angle == pytest.approx(gait.angle + gait.angle_bias)
    bias = gait.angle_bias
    gait.adapt(stride(math.nan, complete=False), params)  # a fall teaches nothing
    assert gait.angle_bias == bias
    for _ in range(50):  # clipped at template_feedback_max_deg
        gait.adapt(stride(pred + 0.5), params)
    assert gait.angle_bias == pytest.approx(-math.radians(8.0))
    off = RunGait(RunSettings())
    off.adapt(stride(pred - 0.05), params)
    assert off.angle_bias == 0.0 and off.planned_angle == off.angle


def test_lateral_reference_pushes_away_from_the_sole():
    params = load_slip_config("g1").params
    stance = StanceReference.from_touchdown(
        np.zeros(3), np.array([-0.1, 0.0, 0.664]), np.array([1.0, 0.0, -0.5]), params,
        regulation="none",
    )
    centred = _lateral_reference(stance, 0.0, 0.0, 0.0, params.gravity)
    assert np.allclose(centred, 0.0)
    left_of_sole = _lateral_reference(stance, 0.0, 0.0, -0.03, params.gravity)
    # the leg force points from the sole to the CoM: pushed away, never pulled back
    assert np.all(left_of_sole[:, 1] >= 0.0) and left_of_sole[-1, 1] > 0.05
    # y'' = (z'' + g)(y - y_sole)/z at every sample
    z = stance.position[:, 2]
    expected = (stance.acceleration[:, 2] + params.gravity) * (left_of_sole[:, 0] + 0.03) / z
    assert np.allclose(left_of_sole[:, 2], expected)


def test_run_config_booleans_and_angle_in_degrees():
    run = load_run_config().run
    assert isinstance(run.joint_limit_fallback, bool)
    assert run.touchdown_angle == pytest.approx(math.radians(82.0))


def test_env_spaces_and_template():
    env = gym.make("slip_gym/HumanoidRun-v0")
    slip = load_slip_config("g1")
    assert env.unwrapped.slip_params == slip.params
    assert env.action_space.low[0] == pytest.approx(slip.angle_min, rel=1e-6)
    assert env.observation_space.shape == (2,)


def test_env_takes_the_template_params_as_the_compare_runner_passes_them():
    slip = load_slip_config("g1")
    env = gym.make("slip_gym/HumanoidRun-v0", params=slip.params)
    assert env.unwrapped.slip_params == slip.params
    with pytest.raises(ValueError, match="differ"):
        gym.make("slip_gym/HumanoidRun-v0", params=slip.params.replace(stiffness=1.0e4))


def test_env_draws_starts_and_targets_in_the_slip_sets_target_band(tmp_path):
    import yaml

    data = yaml.safe_load((CONFIG_DIR / "slip" / "g1.yaml").read_text())
    data["bounds"].update(target_min=0.8, target_max=1.0)
    (tmp_path / "g1_band.yaml").write_text(yaml.safe_dump(data))
    for params, band in (("g1", None), (str(tmp_path / "g1_band.yaml"), (0.8, 1.0))):
        slip = load_slip_config(params)
        env = gym.make("slip_gym/HumanoidRun-v0", params=params).unwrapped
        expected = band or (slip.speed_min, slip.speed_max)
        assert (env.config.speed_min, env.config.speed_max) == expected
        assert env.target_band == expected
        # the task's start draw without building the robot (that takes seconds)
        env.np_random = np.random.default_rng(3)
        starts, targets = [], []
        for _ in range(20):
            starts.append(env._start_episode({}))
            targets.append(env._target)
        assert expected[0] <= min(starts) and max(starts) <= expected[1]
        assert expected[0] <= min(targets) and max(targets) <= expected[1]
        assert len(set(starts)) == 20


def test_compare_config_runs_every_agent_on_the_humanoid():
    from slip_gym.compare.config import load_compare_config

    cfg = load_compare_config("humanoid")
    assert cfg.env_id == "slip_gym/HumanoidRun-v1" and cfg.params == "g1"
    assert cfg.seeds >= 5  # a 95 % interval from two seeds is only their min and max
    from slip_gym.compare.stats import MIN_SAMPLES_PER_STRATUM

    assert cfg.episodes * cfg.train_seeds >= MIN_SAMPLES_PER_STRATUM  # an interval per stratum
    assert {a.kind for a in cfg.agents} == {"deadbeat", "lookup_table", "inverse_net", "raibert",
                                            "ppo"}


def test_one_stride_of_running():
    """One apex-to-apex stride at 1 m/s, 82 deg: a touchdown, one stance, a flight."""
    env = gym.make("slip_gym/HumanoidRun-v0")
    obs, info = env.reset(seed=0, options={"apex_speed": 1.0, "target_schedule": [1.0]})
    assert obs.dtype == np.float32 and obs[0] == pytest.approx(1.0)
    angle = math.radians(82.0)
    obs, reward, terminated, truncated, info = env.step(np.array([angle], np.float32))
    assert INFO_KEYS <= set(info)
    assert info["status"] == "ok" and not terminated and not truncated
    assert info["flight_time"] >= 0.03
    assert 0.1 < info["stance_time"] < 0.4
    assert obs[0] == pytest.approx(info["next_apex_speed"], rel=1e-6)
    assert reward == pytest.approx(info["reward_tracking"] + info["reward_failure"])
    assert info["reward_tracking"] == pytest.approx(
        -abs(info["next_apex_speed"] - 1.0) / 1.0)
    assert info["slip_prediction"] == pytest.approx(
        float(return_map(1.0, float(np.float32(angle)), env.unwrapped.slip_params)[0]))
    assert 0.0 < info["next_apex_speed"] < 2.0


@pytest.mark.slow
def test_check_env():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("slip_gym/HumanoidRun-v0", render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.slow
def test_deadbeat_runs_thirty_strides_with_flight():
    """30 strides at 0.95 m/s placed by the deadbeat agent: no fall, flight in every
    stride, mean apex-speed error within 10 % after two settling strides (about 25 s)."""
    from slip_gym.agents.builder import build_agent

    agent = build_agent("deadbeat", CONFIG_DIR / "agents" / "deadbeat_g1.yaml", "g1")
    env = gym.make("slip_gym/HumanoidRun-v0", max_episode_steps=30)
    obs, _ = env.reset(seed=0, options={"apex_speed": 0.95, "target_schedule": [0.95]})
    infos = []
    for _ in range(30):
        action, _ = agent.predict(obs)
        obs, _, terminated, _, info = env.step(action)
        infos.append(info)
        assert not terminated, info["status"]
    assert min(i["flight_time"] for i in infos) >= 0.03
    assert np.mean([i["tracking_error"] for i in infos[2:]]) <= 0.10
    assert all(i["peak_torque_ratio"] <= 1.0 + 1e-9 for i in infos)


@pytest.mark.slow
def test_record_video_plays_in_simulated_time(tmp_path):
    """RecordVideo on HumanoidRun: one frame per stride at the template's stride rate,
    so the clip spans about the simulated time of its strides (measured 4.13 s of clip
    for 3.48 s simulated at 0.95 m/s: the robot's strides are shorter than the
    template's). In rgb_array_list mode render() returns every frame of the strides at
    30 Hz of simulated time: a real-time video for save_video."""
    from gymnasium.wrappers import RecordVideo

    from slip_gym.agents.builder import build_agent

    agent = build_agent("deadbeat", CONFIG_DIR / "agents" / "deadbeat_g1.yaml", "g1")
    strides = 12
    env = RecordVideo(gym.make("slip_gym/HumanoidRun-v0", render_mode="rgb_array",
                               max_episode_steps=strides),
                      str(tmp_path), episode_trigger=lambda e: True, disable_logger=True)
    obs, _ = env.reset(seed=0, options={"apex_speed": 0.95, "target_schedule": [0.95]})
    t0 = env.unwrapped.runner.t
    for _ in range(strides):
        obs, _, terminated, _, info = env.step(agent.predict(obs)[0])
        assert not terminated, info["status"]
    sim = info["sim_time"] - t0
    fps = env.metadata["render_fps"]
    env.close()
    import imageio.v3 as iio

    (clip,) = tmp_path.glob("*.mp4")
    frames = sum(1 for _ in iio.imiter(clip))
    assert frames == strides + 1  # the reset's apex and one per stride
    u = env.unwrapped
    mid = 0.5 * (u.config.speed_min + u.config.speed_max)
    assert fps == pytest.approx(1.0 / stride_period(u.slip_params, mid, u._angle_lo, u._angle_hi))
    assert abs(strides / fps - sim) <= 0.25 * sim, (strides / fps, sim)

    env = gym.make("slip_gym/HumanoidRun-v0", render_mode="rgb_array_list")
    assert env.metadata["render_fps"] == 30
    obs, _ = env.reset(seed=0, options={"apex_speed": 0.95, "target_schedule": [0.95]})
    t0 = env.unwrapped.runner.t
    total = 0
    for _ in range(3):
        obs, _, terminated, _, info = env.step(agent.predict(obs)[0])
        total += len(env.render())
    assert abs(total - 30 * (info["sim_time"] - t0)) <= 3
