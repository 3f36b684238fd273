"""Agents take their bounds from the SLIP set they serve, never silently the human's."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym import agents
from slip_gym.cli import main
from slip_gym.config import load_slip_config

G1 = load_slip_config("g1")


@pytest.mark.parametrize("name", ["deadbeat", "lookup_table", "raibert"])
def test_named_params_bring_their_bounds(name):
    agent = agents.make(name, params=load_slip_config("g1").params, **(
        {"n_speed": 6, "n_target": 6} if name == "lookup_table" else {}))
    assert (agent.config.angle_min, agent.config.angle_max) == (G1.angle_min, G1.angle_max)
    assert (agent.config.speed_min, agent.config.speed_max) == (G1.speed_min, G1.speed_max)
    v = np.linspace(G1.speed_min, G1.speed_max, 7)
    angles = agent.touchdown_angle(v, v[::-1].copy())
    assert np.all(angles >= G1.angle_min - 1e-12) and np.all(angles <= G1.angle_max + 1e-12)


def test_g1_deadbeat_answers_a_g1_angle():
    agent = agents.make("deadbeat", params=load_slip_config("g1").params)
    assert math.degrees(agent.touchdown_angle(1.0, 1.0)) > 78.0


def test_env_and_slip_forms():
    env = gym.make("slip_gym/SlipReturnMap-v0", params="g1")
    by_env = agents.make("deadbeat", env=env)
    by_slip = agents.make("deadbeat", slip="g1")
    assert by_env.params == by_slip.params == G1.params
    assert by_env.config == by_slip.config
    custom = gym.make("slip_gym/SlipReturnMap-v0", params="g1", angle_max=math.radians(84.0))
    assert agents.make("deadbeat", env=custom).config.angle_max == pytest.approx(
        math.radians(84.0), abs=1e-7)
    with pytest.raises(ValueError, match="one of"):
        agents.make("deadbeat", params=G1.params, env=env)


def test_params_of_no_named_set_need_bounds():
    odd = load_slip_config("human").params.replace(mass=75.0)
    with pytest.raises(ValueError, match="angle_min"):
        agents.make("deadbeat", params=odd)
    agent = agents.make("deadbeat", params=odd, angle_min_deg=62.0, angle_max_deg=74.0,
                        speed_min=3.0, speed_max=5.2)
    assert agent.params == odd
    assert agent.config.angle_min == math.radians(62.0)  # degrees only where a key says _deg
    in_radians = agents.make("deadbeat", params=odd, angle_min=math.radians(62.0),
                             angle_max=math.radians(74.0), speed_min=3.0, speed_max=5.2)
    assert in_radians.config == agent.config
    with pytest.raises(ValueError, match="not both"):
        agents.make("deadbeat", params=odd, angle_min=1.1, angle_min_deg=62.0,
                    angle_max_deg=74.0, speed_min=3.0, speed_max=5.2)


def test_run_humanoid_refuses_an_agent_for_other_params(tmp_path, capsys):
    agents.make("raibert").save(tmp_path / "human_raibert")
    assert main(["run-humanoid", "--agent", str(tmp_path / "human_raibert"),
                 "--targets", "0.9", "--hold", "1"]) == 2
    err = capsys.readouterr().err
    assert "mass=80" in err and "mass=33" in err
