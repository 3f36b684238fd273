"""ppo on the robot: config strictness, the --init checks, and a tiny fine-tuning run on
HumanoidRun-v0 end to end (template PPO -> 8 robot strides -> saved, loaded, refused
for other params)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from slip_gym import agents
from slip_gym.agents.builder import build_agent
from slip_gym.agents.ppo import TEMPLATE_ENV, PPOConfig, run_directory
from slip_gym.cli import main
from slip_gym.config import CONFIG_DIR, load_slip_config, load_yaml

ROBOT_ENV = "slip_gym/HumanoidRun-v0"
ROBOT_CONFIG = CONFIG_DIR / "agents" / "ppo_g1_robot.yaml"
TINY_TEMPLATE = dict(total_timesteps=128, n_envs=2, n_steps=32, batch_size=32, n_epochs=1,
                     eval_freq=10_000, checkpoint_freq=10_000, eval_pairs=50,
                     eval_episodes=0, net_arch=[16, 16])
TINY_ROBOT = dict(env_id=ROBOT_ENV, total_timesteps=8, n_envs=1, n_steps=8, batch_size=8,
                  n_epochs=1, eval_freq=8, checkpoint_freq=4, eval_pairs=50,
                  eval_episodes=0, net_arch=[16, 16], init_log_std=-2.0,
                  env_kwargs={"failure_penalty": 0.05})


def _yaml(path, data):
    import yaml

    path.write_text(yaml.safe_dump(data))
    return path


# -- config ---------------------------------------------------------------------------


def test_robot_config_is_strict_and_reads_its_bounds_from_the_slip_set():
    data = load_yaml(ROBOT_CONFIG)
    assert data["env_id"] == ROBOT_ENV and data["gamma"] == 0.0
    assert not {"speed_min", "speed_max", "angle_min_deg", "angle_max_deg"} & set(data)
    agent = build_agent("ppo", ROBOT_CONFIG, "g1")
    slip = load_slip_config("g1")
    c = agent.config
    assert c.on_robot and agent.params == slip.params
    assert (c.speed_min, c.speed_max) == (slip.speed_min, slip.speed_max)
    assert math.isclose(c.angle_min, slip.angle_min) and math.isclose(c.angle_max, slip.angle_max)
    # the template config it fine-tunes from has the same networks
    template = build_agent("ppo", CONFIG_DIR / "agents" / "ppo_g1.yaml", "g1").config
    assert template.env_id == TEMPLATE_ENV and template.net_arch == c.net_arch


@pytest.mark.parametrize("bad, match", [
    ({"env_id": "slip_gym/Nope-v0"}, "env_id"),
    ({"vec_env": "threads"}, "vec_env .*threads"),
    ({"init_log_std": 5.0}, "init_log_std"),
    ({"eval_episodes": -1}, "eval_episodes"),
    ({"env_kwargs": {"run_config": "x.yaml"}}, "run_config"),
    ({"env_ids": ROBOT_ENV}, "env_ids"),
])
def test_bad_robot_options_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        PPOConfig.from_dict(bad)


def test_a_robot_env_checks_its_kwargs_and_template_when_made():
    """Another env than the template's is made with its own constructor's checks, and
    refused when it follows another template than the agent's."""
    from slip_gym.agents.ppo import make_training_env

    g1 = load_slip_config("g1").params
    bad = build_agent("ppo", None, "g1").config
    bad = PPOConfig.from_dict({**bad.as_dict(), "env_id": ROBOT_ENV,
                               "vec_env": "dummy", "env_kwargs": {"reachable_samples": 8}})
    with pytest.raises(ValueError, match=r"env_kwargs.*reachable_samples"):
        make_training_env(g1, bad)
    with pytest.raises(ValueError, match="SLIP env of another template"):
        agents.make("ppo", env_id="slip_gym/SlipReturnMap3D-v0", vec_env="dummy")
    planar = build_agent("ppo", None, "g1_v2").config
    planar = PPOConfig.from_dict({**planar.as_dict(), "env_id": "slip_gym/HumanoidRun-v2",
                                  "vec_env": "dummy"})
    with pytest.raises(agents.TemplateMismatchError,
                       match=r"planar SLIP.*follows the energy-regulating SLIP"):
        make_training_env(load_slip_config("g1_v2").params, planar)


def test_robot_kwargs_are_accepted():
    c = PPOConfig.from_dict({"env_id": ROBOT_ENV, "vec_env": "subproc", "eval_episodes": 0,
                             "env_kwargs": {"max_stride_seconds": 1.5, "run_config": "r.yaml",
                                            "target_band": [0.8, 1.0]}})
    assert c.on_robot and c.vec_env == "subproc"


def test_unknown_key_in_the_robot_yaml_fails_on_the_command_line(tmp_path, capsys):
    cfg = _yaml(tmp_path / "bad.yaml", {**load_yaml(ROBOT_CONFIG), "n_step": 4})
    assert main(["train", "ppo", "--params", "g1", "--config", str(cfg),
                 "--out", str(tmp_path / "x"), "--quiet"]) == 2
    assert "n_step" in capsys.readouterr().err


# -- fine-tuning ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def template_ppo(tmp_path_factory):
    """A (barely) trained G1-template PPO, saved as `slip-gym train` saves it."""
    root = tmp_path_factory.mktemp("ppo_robot")
    cfg = _yaml(root / "template.yaml", TINY_TEMPLATE)
    assert main(["train", "ppo", "--params", "g1", "--config", str(cfg),
                 "--out", str(root / "template"), "--eval-pairs", "50", "--quiet"]) == 0
    return root


def test_init_must_match_params_bounds_and_networks(template_ppo, tmp_path):
    init = template_ppo / "template"
    human = agents.make("ppo", **{**TINY_ROBOT, "env_id": TEMPLATE_ENV})
    with pytest.raises(agents.ParamsMismatchError, match="mass=80"):
        human.train(tmp_path / "a", init=init, progress=False)
    wider = build_agent("ppo", _yaml(tmp_path / "w.yaml", {**TINY_ROBOT, "net_arch": [8]}),
                        "g1")
    with pytest.raises(ValueError, match="net_arch"):
        wider.train(tmp_path / "b", init=init, progress=False)
    slower = build_agent("ppo", _yaml(tmp_path / "s.yaml", {**TINY_ROBOT, "speed_max": 1.0}),
                         "g1")
    with pytest.raises(ValueError, match="speed_max"):
        slower.train(tmp_path / "c", init=init, progress=False)
    build_agent("raibert", CONFIG_DIR / "agents" / "raibert_g1.yaml", "g1").save(tmp_path / "r")
    with pytest.raises(ValueError, match="raibert"):
        wider.train(tmp_path / "d", init=tmp_path / "r", progress=False)


def test_fine_tuning_on_the_robot_end_to_end(template_ppo, capsys):
    """8 strides on HumanoidRun-v0 from the template agent (about 10 s): saved
    atomically, loads, records env and run config, refused for other params."""
    init = template_ppo / "template"
    cfg = _yaml(template_ppo / "robot.yaml", TINY_ROBOT)
    out = template_ppo / "robot"
    assert main(["train", "ppo", "--params", "g1", "--config", str(cfg), "--init", str(init),
                 "--out", str(out), "--eval-pairs", "50", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert f"on {ROBOT_ENV}: 8 strides" in printed
    # atomic save: the agent folder and nothing half-written beside it
    assert sorted(p.name for p in template_ppo.iterdir() if p.name.startswith(".")) == []
    meta = agents.read_metadata(out)
    training = meta["info"]["training"]
    assert meta["config"]["env_id"] == ROBOT_ENV and training["env_id"] == ROBOT_ENV
    assert training["timesteps"] == 8 and training["robot_strides"]["strides"] == 8
    assert training["init"]["directory"] == str(init.resolve())
    assert training["init"]["env_id"] == TEMPLATE_ENV
    run_cfg = CONFIG_DIR / "humanoid" / "g1_run.yaml"
    assert training["run_config"]["content"] == load_yaml(run_cfg)
    loaded = agents.load(out)
    run_dir = run_directory(out, loaded.params, loaded.config)
    assert json.loads((run_dir / "init.json").read_text()) == training["init"]
    assert (run_dir / "ppo_8_steps.zip").is_file()

    tuned = agents.load(out)
    start = agents.load(init)
    c = tuned.config
    v = np.linspace(c.speed_min, c.speed_max, 9)
    t = v[::-1].copy()
    angles = tuned.touchdown_angle(v, t)
    assert np.all((angles >= c.angle_min) & (angles <= c.angle_max))
    # the robot strides moved the weights: the policy is not the template's any more
    assert not np.array_equal(angles, start.touchdown_angle(v, t))
    # the exploration restarted at init_log_std, then one update moved it a little
    assert abs(float(tuned.model.policy.log_std.detach()[0]) - (-2.0)) < 0.05

    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = sorted((out / "tensorboard").rglob("events.out.tfevents*"))
    acc = EventAccumulator(str(events[-1].parent))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"robot/stride_tracking_error_pct", "robot/stride_fall", "robot/tracking_error_pct",
            "robot/falls", "eval/tracking_median_pct"} <= tags
    falls = [e.value for e in acc.Scalars("robot/stride_fall")]
    assert len(falls) == 8 and sum(falls) == training["robot_strides"]["falls"]

    with pytest.raises(agents.ParamsMismatchError, match=r"mass=33\.34"):
        agents.load(out, params=load_slip_config("human").params)


def test_resuming_a_fine_tuning_keeps_its_init(template_ppo, tmp_path):
    """Resume at the step count already reached (no stride to run): the init record comes
    back from the run folder's init.json; another --init is refused."""
    import shutil

    out = template_ppo / "robot"
    if not (out / "agent.json").is_file():
        pytest.skip("needs test_fine_tuning_on_the_robot_end_to_end")
    shutil.copytree(out / "checkpoints", tmp_path / "checkpoints")
    cfg = _yaml(tmp_path / "robot.yaml", TINY_ROBOT)
    agent = build_agent("ppo", cfg, "g1")
    summary = agent.train(tmp_path, resume="latest", progress=False)
    assert summary["resumed_from"].endswith("ppo_8_steps.zip") and summary["timesteps"] == 8
    assert summary["init"] == agents.read_metadata(out)["info"]["training"]["init"]
    other = tmp_path / "other_template"
    shutil.copytree(template_ppo / "template", other)
    with pytest.raises(ValueError, match="does not match the run being resumed"):
        build_agent("ppo", cfg, "g1").train(tmp_path, resume="latest", init=other,
                                            progress=False)


@pytest.mark.slow
def test_training_from_scratch_on_the_robot(tmp_path):
    """No --init: a fresh policy learns on HumanoidRun-v0 (16 strides, two updates, with
    the EvalCallback on one robot episode; about 40 s)."""
    cfg = {**TINY_ROBOT, "total_timesteps": 16, "eval_freq": 16, "eval_episodes": 1,
           "log_std_init": -1.5}
    agent = build_agent("ppo", _yaml(tmp_path / "c.yaml", cfg), "g1")
    summary = agent.train(tmp_path / "out", progress=False)
    assert summary["init"] is None and summary["timesteps"] == 16
    assert summary["robot_strides"]["strides"] == 16
    run_dir = run_directory(tmp_path / "out", agent.params, agent.config)
    assert (run_dir / "evaluations.npz").is_file()
    assert not (run_dir / "init.json").exists()
    # log_std_init applies to a fresh policy (init_log_std only to a copied one)
    assert abs(float(agent.model.policy.log_std.detach()[0]) - cfg["log_std_init"]) < 0.05


def test_compare_preset_pairs_the_two_saved_ppo_agents():
    from slip_gym.compare.config import load_compare_config

    cfg = load_compare_config("humanoid_ppo_robot")
    assert cfg.env_id == ROBOT_ENV and cfg.params == "g1"
    assert {(a.name, a.kind, a.directory) for a in cfg.agents} == {
        ("ppo", "ppo", "artifacts/g1/ppo"), ("ppo_robot", "ppo", "artifacts/g1/ppo_robot")}


def test_v2_robot_config_fine_tunes_the_v2_template_ppo():
    """configs/agents/ppo_energy_robot.yaml: the energy template's PPO on HumanoidRun-v2,
    bounds from g1_v2, the networks of configs/agents/ppo_energy.yaml (the --init agent's)."""
    path = CONFIG_DIR / "agents" / "ppo_energy_robot.yaml"
    data = load_yaml(path)
    assert data["env_id"] == "slip_gym/HumanoidRun-v2" and data["gamma"] == 0.0
    assert not {"speed_min", "speed_max", "angle_min_deg", "angle_max_deg"} & set(data)
    agent = build_agent("ppo_energy", path, "g1_v2")
    slip = load_slip_config("g1_v2")
    c = agent.config
    assert c.on_robot and agent.params == slip.params and c.n_envs == 1
    assert math.isclose(c.angle_min, slip.angle_min) and math.isclose(c.angle_max, slip.angle_max)
    template = build_agent("ppo_energy", CONFIG_DIR / "agents" / "ppo_energy.yaml", "g1_v2")
    assert not template.config.on_robot and template.config.net_arch == c.net_arch


def test_v2_compare_preset_runs_humanoid_yamls_episodes_with_three_training_seeds():
    """configs/compare/humanoid_v2_ppo_robot.yaml: the episodes of humanoid.yaml (the v2
    preset), its deadbeat, inverse_net and ppo, and the robot-trained PPO as one agent of
    three saved training seeds."""
    from slip_gym.compare.config import load_compare_config

    cfg = load_compare_config("humanoid_v2_ppo_robot")
    v2 = load_compare_config("humanoid")
    episodes = ("env_id", "params", "seeds", "seed_base", "episodes", "strides",
                "target_hold", "target_band", "start_speed_range", "settle_tolerance")
    assert {k: getattr(cfg, k) for k in episodes} == {k: getattr(v2, k) for k in episodes}
    specs = {a.name: a for a in cfg.agents}
    assert list(specs) == ["deadbeat", "inverse_net", "ppo", "ppo_robot"]
    for name in ("deadbeat", "inverse_net", "ppo"):
        assert specs[name] == next(a for a in v2.agents if a.name == name)
    assert specs["ppo_robot"].kind == "ppo" and specs["ppo_robot"].saved == tuple(
        f"artifacts/g1_v2/ppo_robot_s{s}" for s in range(3))


def test_train_seed_option_sets_the_config_seed(tmp_path, capsys):
    """`train --seed N` trains with config seed N (another policy than seed 0's); an
    agent without random training refuses it."""
    tiny = _yaml(tmp_path / "template.yaml", TINY_TEMPLATE)
    for seed in (0, 3):
        assert main(["train", "ppo_energy", "--params", "g1_v2", "--config", str(tiny),
                     "--seed", str(seed), "--out", str(tmp_path / f"s{seed}"),
                     "--eval-pairs", "50", "--quiet"]) == 0
    assert agents.read_metadata(tmp_path / "s3")["config"]["seed"] == 3
    a, b = (agents.load(tmp_path / f"s{s}") for s in (0, 3))
    v = np.linspace(0.6, 1.4, 9)
    assert not np.array_equal(a.touchdown_angle(v, v[::-1]), b.touchdown_angle(v, v[::-1]))
    capsys.readouterr()
    assert main(["train", "deadbeat", "--params", "g1", "--seed", "1",
                 "--out", str(tmp_path / "d")]) == 2
    assert "--seed 1: deadbeat has no random training" in capsys.readouterr().err


@pytest.mark.slow
def test_train_ppo_on_the_energy_humanoid_by_env_id(tmp_path, capsys):
    """`train ppo --env slip_gym/HumanoidRun-v2 --init DIR`: the plain name trains the
    energy template's PPO on the robot from a template-trained one, and the result runs
    in `run-humanoid` on that env and is refused on v1."""
    v2 = "slip_gym/HumanoidRun-v2"
    tiny = _yaml(tmp_path / "template.yaml", TINY_TEMPLATE)
    assert main(["train", "ppo", "--env", "slip_gym/SlipReturnMapEnergy-v0", "--params",
                 "g1_v2", "--config", str(tiny), "--out", str(tmp_path / "t"),
                 "--eval-pairs", "50", "--quiet"]) == 2  # the energy env's own set is g1_energy
    assert "g1_energy" in capsys.readouterr().err
    assert main(["train", "ppo_energy", "--params", "g1_v2", "--config", str(tiny),
                 "--out", str(tmp_path / "t"), "--eval-pairs", "50", "--quiet"]) == 0
    robot = _yaml(tmp_path / "robot.yaml", {**TINY_ROBOT, "env_id": v2})
    assert main(["train", "ppo", "--env", v2, "--config", str(robot), "--init",
                 str(tmp_path / "t"), "--out", str(tmp_path / "r"), "--eval-pairs", "50",
                 "--quiet"]) == 0
    assert f"on {v2}: 8 strides" in capsys.readouterr().out
    meta = agents.read_metadata(tmp_path / "r")
    assert meta["kind"] == "ppo_energy" and meta["config"]["env_id"] == v2
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = sorted((tmp_path / "r" / "tensorboard").rglob("events.out.tfevents*"))
    acc = EventAccumulator(str(events[-1].parent))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])  # the robot's strides under robot/, as on v0
    assert {"robot/stride_tracking_error_pct", "robot/stride_fall",
            "robot/tracking_error_pct", "eval/tracking_median_pct"} <= tags
    assert not any(tag.startswith("slip_energy/") for tag in tags)
    assert main(["run-humanoid", "--env", v2, "--agent", str(tmp_path / "r"), "--targets",
                 "1.0", "--hold", "2"]) == 0
    assert "strides without a fall" in capsys.readouterr().out
    assert main(["run-humanoid", "--env", "slip_gym/HumanoidRun-v1", "--agent",
                 str(tmp_path / "r"), "--targets", "1.0", "--hold", "1"]) == 2
    assert "energy-regulating" in capsys.readouterr().err
