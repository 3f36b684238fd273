"""Bad input from the command line, configs and the API: one clear error naming the value
or file (never a traceback from deep inside), checked types and ranges."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slip_gym import SlipParams, return_map, stride_trajectory
from slip_gym.cli import main
from slip_gym.compare import AgentSpec, CompareConfig, run_compare
from slip_gym.compare.config import load_compare_config
from slip_gym.envs.slip_return_map_v0 import SlipReturnMapEnv


def _one_line(capsys, *names):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for name in names:
        assert str(name) in err, err
    return err


def _compare_yaml(tmp_path, text):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return path


# -- item by item: the command line ------------------------------------------------------


def test_compare_out_is_a_file(tmp_path, capsys):
    out = tmp_path / "summary.txt"
    out.write_text("mine")
    assert main(["compare", "--config", "default", "--out", str(out), "--quiet"]) == 2
    _one_line(capsys, out)
    assert out.read_text() == "mine"


def test_out_below_a_file_is_one_line(tmp_path, capsys):
    notes = tmp_path / "notes.txt"
    notes.write_text("x")
    assert main(["train", "raibert", "--out", str(notes / "agent"), "--quiet"]) == 2
    _one_line(capsys, notes)


def test_read_only_out_is_one_line(tmp_path, capsys, monkeypatch):
    import slip_gym.agents.base as base

    def denied(target):
        raise PermissionError(13, "Permission denied", str(target))

    monkeypatch.setattr(base, "staged_dir", denied)
    assert main(["train", "raibert", "--out", str(tmp_path / "ro"), "--quiet",
                 "--eval-pairs", "20"]) == 2
    _one_line(capsys, "Permission denied", tmp_path / "ro")


@pytest.mark.parametrize("argv,word", [
    (["run-humanoid", "--mode", "run", "--hold", "0"], "--hold"),
    (["dashboard", ".", "--port", "-1"], "--port"),
    (["compare", "--config", "default", "--seeds", "0"], "--seeds"),
    (["plot", "return-map", "--speed-range", "2", "nan"], "--speed-range"),
])
def test_bad_numbers_are_usage_errors(capsys, argv, word):
    with pytest.raises(SystemExit) as done:
        main(argv)
    assert done.value.code == 2
    assert word in capsys.readouterr().err


@pytest.mark.parametrize("text,match", [
    ("agents:\n  - deadbeat\n  - raibert\n", "agents must be a mapping"),
    ("agents: {deadbeat: {}}\ntarget_band: 4\n", "target_band must be a pair"),
    ("agents: {deadbeat: {}}\nvariants:\n  - scale: {mass: 1.1}\n",
     r"variants\[0\] needs a 'name'"),
    ("agents: {deadbeat: {}}\nseeds: true\n", "seeds must be an integer"),
    ("agents: {deadbeat: {}}\ntensorboard: 'no'\n", "tensorboard must be true or false"),
    ("agents: {deadbeat: [1]}\n", "agents.deadbeat must be a mapping"),
    ("agents: {deadbeat: {}}\nvariants: [{name: x, scale: {mass: true}}]\n", "scale.mass"),
])
def test_compare_config_mistakes(tmp_path, capsys, text, match):
    path = _compare_yaml(tmp_path, text)
    with pytest.raises(ValueError, match=match):
        load_compare_config(path)
    assert main(["compare", "--config", str(path), "--out", str(tmp_path / "o")]) == 2
    _one_line(capsys, "c.yaml")


def test_corrupt_cached_artifact_is_rebuilt(tmp_path):
    cfg = CompareConfig(name="t", agents=(AgentSpec("raibert", "raibert"),), seeds=1,
                        episodes=1, strides=3, backend="serial", workers=1,
                        artifacts=str(tmp_path / "artifacts"), latency_queries=20,
                        bootstrap_reps=50, tensorboard=False)
    run_compare(cfg, tmp_path / "a", progress=False)
    (cached,) = (tmp_path / "artifacts").iterdir()
    (cached / "agent.json").write_text("[1, 2]")  # not an agent.json any more
    result = run_compare(cfg, tmp_path / "b", progress=False)
    assert not result.timing[0]["cached"]
    (cached / "agent.json").unlink()  # a half-deleted cache entry
    (cached / "stray.npy").write_bytes(b"x")
    result = run_compare(cfg, tmp_path / "c", progress=False)
    assert not result.timing[0]["cached"] and not (cached / "stray.npy").exists()


# -- types --------------------------------------------------------------------------------


def test_yaml_1_1_float_is_a_float_and_a_string_is_refused(tmp_path):
    from slip_gym.agents.ppo import PPOConfig
    from slip_gym.config import ConfigTypeError, load_yaml

    path = tmp_path / "ppo.yaml"
    path.write_text("learning_rate: 3e-4\n")
    cfg = PPOConfig.from_dict(load_yaml(path))
    assert cfg.learning_rate == 3e-4 and type(cfg.learning_rate) is float
    with pytest.raises(ConfigTypeError, match="learning_rate must be a number"):
        PPOConfig.from_dict({"learning_rate": "3e-4"})


@pytest.mark.parametrize("build,match", [
    (lambda: SlipParams(mass=True), "SlipParams.mass must be a number"),
    (lambda: SlipParams(mass="80"), "SlipParams.mass must be a number"),
    (lambda: SlipReturnMapEnv(target_hold_strides=True), "target_hold_strides"),
    (lambda: SlipReturnMapEnv(failure_penalty="1"), "failure_penalty"),
    (lambda: SlipReturnMapEnv(params=3), "params"),
])
def test_wrong_types_are_refused(build, match):
    with pytest.raises((TypeError, ValueError), match=match):
        build()


def test_return_map_of_none_is_a_type_error():
    with pytest.raises(TypeError, match="apex_speed"):
        return_map(None, 1.2, SlipParams())
    with pytest.raises(TypeError, match="touchdown_angle"):
        return_map(np.array([4.0]), [None], SlipParams())


# -- ranges -------------------------------------------------------------------------------


@pytest.mark.parametrize("band", [(-5.0, -1.0), (10.0, 20.0), (4.0, 3.0)])
def test_env_target_band_out_of_range(band):
    with pytest.raises(ValueError, match="target_band"):
        SlipReturnMapEnv(target_band=band)


def test_unreachable_compare_band_is_refused_before_the_run(tmp_path):
    cfg = CompareConfig(name="far", agents=(AgentSpec("deadbeat", "deadbeat"),),
                        target_band=(5.6, 6.0), backend="serial", workers=1,
                        artifacts=str(tmp_path / "artifacts"))
    with pytest.raises(ValueError, match=r"target_band \[5\.6, 6\.0\] m/s cannot be reached"):
        run_compare(cfg, tmp_path / "out", progress=False)
    assert not (tmp_path / "artifacts").exists() and not (tmp_path / "out").exists()


def test_shipped_presets_have_reachable_bands():
    from slip_gym.compare.config import CompareConfig as Config
    from slip_gym.compare.config import load_preset
    from slip_gym.config import CONFIG_DIR

    for path in sorted((CONFIG_DIR / "compare").glob("*.yaml")):
        preset = load_preset(path)
        if isinstance(preset, Config):
            preset.check_targets_reachable()


@pytest.mark.parametrize("changes,match", [
    ({"clip_range": -1.0}, "clip_range"), ({"net_arch": []}, "net_arch"),
    ({"learning_rate": 0.0}, "learning_rate"), ({"gae_lambda": 1.5}, "gae_lambda"),
])
def test_ppo_config_ranges(changes, match):
    from slip_gym.agents.ppo import PPOConfig

    with pytest.raises(ValueError, match=match):
        PPOConfig.from_dict(changes)


def test_huge_and_infinite_params_are_value_errors():
    with pytest.raises(ValueError, match="mass"):
        SlipParams(mass=10**400)
    with pytest.raises(ValueError, match="mass"):
        SlipParams(mass=1e400)


def test_tiny_dt_is_refused_before_allocating():
    with pytest.raises(ValueError, match="dt=1e-09"):
        stride_trajectory(5.0, math.radians(68.0), SlipParams(), dt=1e-9)
    assert stride_trajectory(5.0, math.radians(68.0), SlipParams(), dt=1e-5).status == "ok"


# -- the dashboard becomes TensorBoard ------------------------------------------------------


def test_dashboard_execs_tensorboard_in_place(tmp_path, monkeypatch):
    """No child process: TensorBoard replaces slip-gym, so kill -TERM reaches it."""
    import slip_gym.commands.dashboard as dashboard
    from slip_gym.compare.tensorboard_log import tensorboard_command

    calls = []

    def fake_execv(path, argv):
        calls.append((path, argv))
        raise SystemExit(0)

    monkeypatch.setattr(dashboard.os, "execv", fake_execv)
    (tmp_path / "tensorboard").mkdir()
    with pytest.raises(SystemExit):
        main(["dashboard", str(tmp_path), "--port", "6123"])
    (path, argv), = calls
    assert argv == tensorboard_command(tmp_path, 6123, "127.0.0.1")
    assert path == argv[0]
