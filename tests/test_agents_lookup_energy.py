"""lookup_table_energy: the nodes hold the deadbeat angles, the energy is the third input,
and the angles it returns are judged by simulating them (held out and in the env)."""

import math

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym import agents
from slip_gym.agents.lookup_table_energy import LookupTableEnergyAgent
from slip_gym.config import load_slip_config
from slip_gym.slip import energy_return_map

P = load_slip_config("g1_energy").params
H = 0.681


@pytest.fixture(scope="module")
def table():
    return agents.make("lookup_table_energy", slip="g1_energy")


@pytest.fixture(scope="module")
def deadbeat():
    return agents.make("deadbeat_energy", slip="g1_energy")


def test_nodes_hold_the_deadbeat_angles(table, deadbeat):
    c = table.config
    assert isinstance(table, LookupTableEnergyAgent)
    assert table.table.shape == (24, 24, 5) and table.stored_numbers == 2880
    assert table.policy == deadbeat.policy and c.apex_height == H
    speeds = np.linspace(c.speed_min, c.speed_max, c.n_speed)
    heights = np.linspace(H - c.height_span, H + c.height_span, c.n_height)
    for i, j, q in [(0, 0, 0), (5, 17, 2), (23, 11, 4), (12, 12, 1)]:
        v, t = speeds[i], speeds[j]
        energy = P.mass * P.gravity * heights[q] + 0.5 * P.mass * v * v
        expected = deadbeat.touchdown_angle_at_energy(v, t, energy)
        assert table.table[i, j, q] == pytest.approx(expected, abs=1e-12)
        assert table.touchdown_angle_at_energy(v, t, energy) == pytest.approx(expected,
                                                                              abs=1e-9)
    assert table.touchdown_angle(speeds[5], speeds[17]) == pytest.approx(
        table.table[5, 17, 2], abs=1e-12)  # from [v, v*] alone: the apex at h*


def test_held_out_queries_simulated(table, deadbeat):
    """Random apexes within 15 mm of h*: the table's angles, simulated on the energy map,
    land within 0.1 m/s of the command (mean 5 mm/s) wherever the deadbeat reaches it."""
    rng = np.random.default_rng(1)
    v, t = rng.uniform(0.5, 1.5, 2000), rng.uniform(0.5, 1.5, 2000)
    y = H + rng.uniform(-0.015, 0.015, 2000)
    energy = P.mass * P.gravity * y + 0.5 * P.mass * v * v
    res = deadbeat.solve(v, t, energy)
    ok = res.reachable
    assert ok.mean() > 0.95
    angle = table.touchdown_angle_at_energy(v, t, energy)
    v_next, status = energy_return_map(v, angle, res.next_energy, P, energy=energy)
    assert (status[ok] == "ok").all()
    err = np.abs(v_next - res.commanded_speed)[ok]
    assert err.max() < 0.1 and err.mean() < 0.005


def test_closed_loop_in_the_env(table):
    env = gym.make("slip_gym/SlipReturnMapEnergy-v0")
    obs, _ = env.reset(seed=0, options={"apex_speed": 0.5,
                                        "target_schedule": [1.5] * 15 + [0.5] * 15})
    for _ in range(30):
        action, _ = table.predict(obs)
        obs, _, term, _, info = env.step(action)
        assert not term, info["status"]
        assert abs(info["apex_height"] - H) < 2e-3
    assert info["next_apex_speed"] == pytest.approx(0.5, abs=1e-3)


def test_scalar_batch_and_invalid_inputs(table):
    v = np.array([0.55, 1.02, 1.49])
    t = np.array([1.3, 0.8, 1.49])
    batch = table.touchdown_angle(v, t)
    for i in range(3):
        assert table.touchdown_angle(float(v[i]), float(t[i])) == pytest.approx(batch[i],
                                                                                abs=1e-12)
    out = table.touchdown_angle_at_energy([1.0, math.nan, 1.0], 1.0, [250.0, 250.0, math.inf])
    assert math.isfinite(out[0]) and np.isnan(out[1:]).all()


def test_saved_loaded_and_tampered(table, tmp_path):
    table.save(tmp_path / "lt")
    loaded = agents.load(tmp_path / "lt", params=P)
    np.testing.assert_array_equal(loaded.table, table.table)
    assert loaded.config == table.config
    with pytest.raises(agents.ParamsMismatchError):
        agents.load(tmp_path / "lt", params=load_slip_config("g1").params)
    np.save(tmp_path / "lt" / "table.npy", table.table[:, :, :3])
    with pytest.raises(agents.AgentFileError):
        agents.load(tmp_path / "lt")


@pytest.mark.parametrize(("overrides", "match"), [
    ({"n_height": 1}, "n_height"),
    ({"height_span": 0.0}, "height_span"),
    ({"interpolation": "cubic"}, "interpolation"),
])
def test_bad_config_names_the_value(overrides, match):
    with pytest.raises(ValueError, match=match):
        agents.make("lookup_table_energy", slip="g1_energy", **overrides)
