"""Saved agents: digest-checked, known formats only, PPO zips read without unpickling,
one line naming the file for every kind of damage."""

from __future__ import annotations

import json
import shutil
import zipfile

import numpy as np
import pytest

from slip_gym import agents
from slip_gym.agents.base import METADATA_FILE
from slip_gym.cli import main
from slip_gym.config import load_slip_config

TINY_PPO = dict(total_timesteps=128, n_envs=2, n_steps=64, batch_size=64, n_epochs=1,
                eval_freq=10_000, checkpoint_freq=64, eval_pairs=20, eval_episodes=0,
                net_arch=(8, 8))


#: what loading a damaged or edited agent raises (``AgentFileError``, a ValueError)
AgentFileError = getattr(agents, "AgentFileError", ValueError)


def _edit_meta(directory, change, resign=False):
    file = directory / METADATA_FILE
    meta = json.loads(file.read_text())
    change(meta)
    if resign:  # a tamperer can recompute the digest as well
        from slip_gym.agents.base import DIGEST_KEY, payload_digest

        meta[DIGEST_KEY] = payload_digest(directory, meta)
    file.write_text(json.dumps(meta))


@pytest.fixture(scope="module")
def table_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("lookup") / "agent"
    agents.make("lookup_table", n_speed=6, n_target=6).save(out)
    return out


@pytest.fixture(scope="module")
def ppo_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("ppo") / "agent"
    agent = agents.make("ppo", **TINY_PPO)
    agent.train(out, progress=False)
    agent.save(out)
    return out


def _copy(src, tmp_path):
    dst = tmp_path / "copy"
    shutil.copytree(src, dst)
    return dst


# -- digest and format (an edited agent.json is not trusted) ------------------------------


def test_edited_slip_params_are_refused(table_dir, tmp_path):
    d = _copy(table_dir, tmp_path)
    g1 = load_slip_config("g1").params.as_dict()
    _edit_meta(d, lambda m: m.update(slip_params=g1))
    with pytest.raises(AgentFileError, match="changed since"):
        agents.load(d, params=load_slip_config("g1").params)


def test_edited_payload_is_refused(table_dir, tmp_path):
    d = _copy(table_dir, tmp_path)
    table = np.load(d / "table.npy")
    np.save(d / "table.npy", table + 0.01)
    with pytest.raises(AgentFileError, match=str(d)):
        agents.load(d)


def test_unknown_format_version_is_refused(table_dir, tmp_path):
    d = _copy(table_dir, tmp_path)
    _edit_meta(d, lambda m: m.update(format_version=99), resign=True)
    with pytest.raises(AgentFileError, match="format_version 99"):
        agents.load(d)


def test_untouched_agent_loads_and_training_logs_are_not_payload(table_dir, tmp_path):
    d = _copy(table_dir, tmp_path)
    (d / "tensorboard").mkdir()
    (d / "tensorboard" / "events.out").write_text("log")
    assert agents.load(d).kind == "lookup_table"


@pytest.mark.parametrize("damage,match", [
    (lambda d: (d / METADATA_FILE).write_text("[1, 2]"), "JSON object"),
    (lambda d: (d / METADATA_FILE).write_text("{not json"), "not readable as JSON"),
    (lambda d: _edit_meta(d, lambda m: m.pop("slip_params")), "missing 'slip_params'"),
    (lambda d: (d / "table.npy").write_bytes(b"\x93NUMPY garbage"), r"table\.npy|changed"),
])
def test_damaged_agents_give_one_line_naming_the_file(table_dir, tmp_path, capsys, damage,
                                                      match):
    d = _copy(table_dir, tmp_path)
    damage(d)
    with pytest.raises(AgentFileError, match=match):
        agents.load(d)
    assert main(["evaluate", str(d), "--episodes", "0", "--n-pairs", "10"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(d) in err


def test_corrupt_payload_with_a_matching_digest_names_the_file(table_dir, tmp_path):
    d = _copy(table_dir, tmp_path)
    (d / "table.npy").write_bytes(b"garbage")
    _edit_meta(d, lambda m: None, resign=True)
    with pytest.raises(AgentFileError, match="table"):
        agents.load(d)


# -- PPO: nothing from the zip is unpickled ---------------------------------------------


def test_tampered_ppo_zip_runs_no_code(ppo_dir, tmp_path, tamper_ppo_zip):
    d = _copy(ppo_dir, tmp_path)
    marker = tmp_path / "code_ran"
    tamper_ppo_zip(ppo_dir / "model.zip", d / "model.zip", marker)
    _edit_meta(d, lambda m: None, resign=True)  # a tamperer can re-sign agent.json too
    agent = agents.load(d)
    assert not marker.exists()
    original = agents.load(ppo_dir)
    v, t = np.linspace(3.2, 5.0, 5), np.linspace(4.8, 3.4, 5)
    np.testing.assert_array_equal(agent.touchdown_angle(v, t), original.touchdown_angle(v, t))


def test_tampered_checkpoint_runs_no_code_on_resume(ppo_dir, tmp_path, tamper_ppo_zip):
    from slip_gym.agents.ppo import latest_checkpoint, run_directory

    agent = agents.make("ppo", **{**TINY_PPO, "total_timesteps": 256})
    out = tmp_path / "out"
    shutil.copytree(ppo_dir / "checkpoints", out / "checkpoints")
    run_dir = run_directory(out, agent.params, agent.config)
    newest = latest_checkpoint(run_dir)
    marker = tmp_path / "code_ran"
    tamper_ppo_zip(newest, tmp_path / "t.zip", marker)
    shutil.move(tmp_path / "t.zip", newest)
    summary = agent.train(out, resume="latest", progress=False)
    assert not marker.exists()
    assert summary["timesteps"] == 256


def test_ppo_weights_of_another_network_are_refused(ppo_dir, tmp_path):
    d = _copy(ppo_dir, tmp_path)
    _edit_meta(d, lambda m: m["config"].update(net_arch=[4]), resign=True)
    with pytest.raises(AgentFileError, match=r"model\.zip"):
        agents.load(d)


@pytest.mark.parametrize("damage", ["truncate", "not_zip", "no_data"])
def test_corrupt_ppo_zip_names_the_file(ppo_dir, tmp_path, damage):
    d = _copy(ppo_dir, tmp_path)
    z = d / "model.zip"
    raw = z.read_bytes()
    if damage == "truncate":
        z.write_bytes(raw[: len(raw) // 2])
    elif damage == "not_zip":
        z.write_bytes(b"hello")
    else:
        with zipfile.ZipFile(tmp_path / "x.zip", "w") as zout, zipfile.ZipFile(z) as zin:
            for item in zin.infolist():
                if item.filename != "data":
                    zout.writestr(item, zin.read(item.filename))
        shutil.move(tmp_path / "x.zip", z)
    _edit_meta(d, lambda m: None, resign=True)
    with pytest.raises(AgentFileError, match=r"model\.zip"):
        agents.load(d)


# -- PPO runs: one checkpoint folder per config, resume refused across configs ------------


def test_resume_latest_takes_this_configs_run(ppo_dir, tmp_path):
    """A finished run's folder reused for another config, interrupted, then resumed."""
    from slip_gym.agents.ppo import run_directory

    out = tmp_path / "out"
    shutil.copytree(ppo_dir, out)
    old_run = run_directory(out, load_slip_config("human").params, agents.load(ppo_dir).config)
    before = sorted(p.name for p in old_run.iterdir())
    other = {**TINY_PPO, "n_epochs": 2, "total_timesteps": 128}
    agents.make("ppo", **other).train(out, progress=False)  # "interrupted" at 128 of 256
    assert sorted(p.name for p in old_run.iterdir()) == before  # not overwritten
    resumed = agents.make("ppo", **{**other, "total_timesteps": 256})
    summary = resumed.train(out, resume="latest", progress=False)
    assert summary["resumed_from"] == str(
        run_directory(out, resumed.params, resumed.config) / "ppo_128_steps.zip")
    assert summary["timesteps"] == 256


def test_resume_with_another_config_is_refused(ppo_dir, tmp_path):
    from slip_gym.agents.ppo import latest_checkpoint, run_directory

    out = tmp_path / "out"
    shutil.copytree(ppo_dir, out)
    mine = agents.load(ppo_dir)
    checkpoint = latest_checkpoint(run_directory(out, mine.params, mine.config))
    other = agents.make("ppo", **{**TINY_PPO, "gamma": 0.5})
    with pytest.raises(ValueError, match="gamma"):
        other.train(out, resume=checkpoint, progress=False)
    with pytest.raises(FileNotFoundError, match="gamma"):
        other.train(out, resume="latest", progress=False)


def test_truncated_checkpoint_is_skipped_with_a_message(ppo_dir, tmp_path):
    from slip_gym.agents.ppo import latest_checkpoint, run_directory

    mine = agents.load(ppo_dir)
    run_dir = run_directory(tmp_path, mine.params, mine.config)
    shutil.copytree(run_directory(ppo_dir, mine.params, mine.config), run_dir)
    good = latest_checkpoint(run_dir)
    bad = run_dir / "ppo_999_steps.zip"
    bad.write_bytes(good.read_bytes()[:100])
    with pytest.warns(UserWarning, match=r"ppo_999_steps\.zip"):
        assert latest_checkpoint(run_dir) == good


def test_an_agent_saved_with_angles_in_degrees_loads_with_the_same_radians(tmp_path):
    """Agents saved before the configs took radians hold ``angle_min_deg`` (and, steering,
    ``azimuth_max_deg``/``heading_max_deg``) in ``agent.json``: they load, verified by
    their digest, with the angles those degrees give."""
    import math

    from slip_gym.agents.base import DIGEST_KEY, payload_digest

    for name in ("raibert", "raibert_3d"):
        path = agents.make(name).save(tmp_path / name)
        meta = json.loads((path / METADATA_FILE).read_text())
        config = meta["config"]
        for key in ("angle_min", "angle_max", "azimuth_max", "heading_max"):
            if key in config:
                config[f"{key}_deg"] = math.degrees(config.pop(key))
        meta[DIGEST_KEY] = payload_digest(path, meta)
        (path / METADATA_FILE).write_text(json.dumps(meta))
        loaded = agents.load(path)
        fresh = agents.make(name)
        assert loaded.config == fresh.config
        if name == "raibert":
            assert loaded.touchdown_angle(4.0, 4.5) == fresh.touchdown_angle(4.0, 4.5)
        else:
            assert loaded.touchdown_action(4.0, 4.5, 0.05) == fresh.touchdown_action(4.0, 4.5,
                                                                                     0.05)


def test_a_run_recorded_in_degrees_resumes(tmp_path):
    """A run started when the configs held degrees keeps ``angle_min_deg`` in its
    ``run.json`` (and its folder's hash): ``resume="latest"`` still finds it, and an
    explicit checkpoint of it is accepted."""
    import math

    from slip_gym.agents.ppo import RUN_FILE, run_directory

    out = tmp_path / "out"
    agents.make("ppo", **TINY_PPO).train(out, progress=False)
    agent = agents.make("ppo", **TINY_PPO)
    run_dir = run_directory(out, agent.params, agent.config)
    record = json.loads((run_dir / RUN_FILE).read_text())
    for key in ("angle_min", "angle_max"):
        record["config"][f"{key}_deg"] = math.degrees(record["config"].pop(key))
    old = run_dir.with_name("run-000000000000")
    run_dir.rename(old)
    (old / RUN_FILE).write_text(json.dumps(record))
    summary = agents.make("ppo", **{**TINY_PPO, "total_timesteps": 256}).train(
        out, resume="latest", progress=False)
    assert summary["resumed_from"] == str(old / "ppo_128_steps.zip")
    assert summary["timesteps"] == 256
