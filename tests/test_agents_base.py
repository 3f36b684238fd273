"""The agent interface: make/load, save/load round trips, parameter mismatch, configs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from slip_gym import agents
from slip_gym.agents.base import METADATA_FILE, ParamsMismatchError
from slip_gym.agents.dataset import DatasetConfig, generate_dataset
from slip_gym.config import load_slip_config

HUMAN = load_slip_config("human").params


@pytest.fixture(scope="module")
def tiny_net() -> agents.FootPlacementAgent:
    agent = agents.make("inverse_net", max_epochs=2, hidden=(8, 8, 8), batch_size=256)
    data = generate_dataset(HUMAN, DatasetConfig(n_valid=3000, workers=1, chunk=4096),
                            progress=False)
    agent.train(data, progress=False)
    return agent


def _ready(name: str, tiny_net: agents.FootPlacementAgent) -> agents.FootPlacementAgent:
    if name == "inverse_net":
        return tiny_net
    if name == "lookup_table":
        return agents.make(name, n_speed=8, n_target=9)
    return agents.make(name)


QUERY_V = np.linspace(3.0, 5.2, 13)
QUERY_T = np.linspace(5.0, 3.2, 13)

STATIC = ["deadbeat", "lookup_table", "raibert", "inverse_net"]


@pytest.mark.parametrize("name", STATIC)
def test_round_trip_gives_identical_outputs(name, tiny_net, tmp_path):
    agent = _ready(name, tiny_net)
    path = agent.save(tmp_path / name)
    loaded = agents.load(path)
    assert type(loaded) is type(agent)
    assert loaded.params == agent.params
    assert loaded.config == agent.config
    np.testing.assert_array_equal(loaded.touchdown_angle(QUERY_V, QUERY_T),
                                  agent.touchdown_angle(QUERY_V, QUERY_T))
    meta = json.loads((path / METADATA_FILE).read_text())
    assert meta["kind"] == name
    assert meta["slip_params"] == HUMAN.as_dict()
    assert set(meta) >= {"config", "dataset_hash", "package_version"}


@pytest.mark.parametrize("name", STATIC)
def test_predict_matches_touchdown_angle(name, tiny_net):
    agent = _ready(name, tiny_net)
    obs = np.column_stack([QUERY_V, QUERY_T]).astype(np.float32)
    action, state = agent.predict(obs)
    assert action.shape == (13, 1) and action.dtype == np.float32 and state is None
    expected = agent.touchdown_angle(obs[:, 0].astype(np.float64), obs[:, 1].astype(np.float64))
    np.testing.assert_allclose(action[:, 0], expected, rtol=1e-6)
    single, _ = agent.predict(obs[3])
    assert single.shape == (1,)
    np.testing.assert_allclose(single[0], action[3, 0], rtol=1e-6)
    scalar = agent.touchdown_angle(float(QUERY_V[4]), float(QUERY_T[4]))
    assert isinstance(scalar, float)
    assert scalar == pytest.approx(agent.touchdown_angle(QUERY_V, QUERY_T)[4], abs=1e-12)


def test_load_with_other_params_is_refused_naming_both(tmp_path):
    agent = agents.make("raibert")
    agent.save(tmp_path / "r")
    other = HUMAN.replace(stiffness=25_000.0)
    with pytest.raises(ParamsMismatchError) as err:
        agents.load(tmp_path / "r", params=other)
    text = str(err.value)
    assert "stiffness=20000" in text and "stiffness=25000" in text


def test_env_with_other_params_is_refused():
    class FakeEnv:
        slip_params = HUMAN.replace(energy=1900.0)

        @property
        def unwrapped(self):
            return self

    with pytest.raises(ParamsMismatchError, match=r"energy=1784\.8.*energy=1900"):
        agents.make("deadbeat").check_env(FakeEnv())


def test_save_replaces_atomically_and_keeps_logs(tmp_path):
    target = tmp_path / "agent"
    (target / "tensorboard").mkdir(parents=True)
    (target / "tensorboard" / "events").write_text("log")
    agents.make("raibert", gain=0.01).save(target)
    agents.make("raibert", gain=0.02).save(target)
    assert agents.load(target).config.gain == 0.02
    assert (target / "tensorboard" / "events").read_text() == "log"
    assert [p.name for p in tmp_path.iterdir()] == ["agent"]


def test_unknown_config_key_is_an_error():
    with pytest.raises(ValueError, match="gian"):
        agents.make("raibert", gian=0.1)
    with pytest.raises(ValueError, match="unknown agent"):
        agents.make("nope")


def test_shipped_configs_are_valid():
    for name in ["deadbeat", "lookup_table", "inverse_net", "raibert"]:
        cfg = agents.load_agent_config(name)
        agents.agent_class(name).config_class.from_dict(cfg, name)
    DatasetConfig.from_dict(agents.load_agent_config("dataset"))


def test_stored_numbers_and_training_facts():
    from slip_gym.agents import make

    assert make("deadbeat").stored_numbers == 0
    assert make("raibert").stored_numbers == 0
    table = make("lookup_table", n_speed=12, n_target=9)
    assert table.stored_numbers == 108
    assert make("deadbeat").training_facts() == {"train_samples": None, "train_seconds": None}
