"""inverse_net_energy: a small training run, judged by simulating the angles it returns
(held out with the energy as the third input, and in the env's closed loop)."""

import math

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym import agents
from slip_gym.config import load_slip_config
from slip_gym.slip import energy_return_map

P = load_slip_config("g1_energy").params
H = 0.681
#: 4 000 samples, 60 epochs: the code paths of the default (20 000, 400) in seconds.
SHORT = {"n_samples": 4000, "max_epochs": 60}


@pytest.fixture(scope="module")
def net():
    agent = agents.make("inverse_net_energy", slip="g1_energy", **SHORT)
    agent.train(progress=False)
    return agent


def test_untrained_network_refuses_to_answer():
    agent = agents.make("inverse_net_energy", slip="g1_energy", **SHORT)
    with pytest.raises(RuntimeError, match="not trained"):
        agent.touchdown_angle(1.0, 1.1)
    assert agent.stored_numbers == 0


def test_trained_on_deadbeat_labels(net):
    assert net.stored_numbers == 2171  # 3-20-50-20-1
    x, y = net.samples()
    assert x.shape == (net.info["samples"]["kept"], 3) and y.shape == (x.shape[0],)
    assert 0.9 * SHORT["n_samples"] < x.shape[0] <= SHORT["n_samples"]
    assert np.all((x[:, 2] >= H - 0.02) & (x[:, 2] <= H + 0.02))
    assert net.dataset_hash is not None and net.config.apex_height == H


def test_held_out_queries_simulated(net):
    deadbeat = agents.make("deadbeat_energy", slip="g1_energy")
    rng = np.random.default_rng(1)
    v, t = rng.uniform(0.5, 1.5, 2000), rng.uniform(0.5, 1.5, 2000)
    y = H + rng.uniform(-0.015, 0.015, 2000)
    energy = P.mass * P.gravity * y + 0.5 * P.mass * v * v
    res = deadbeat.solve(v, t, energy)
    ok = res.reachable
    angle = net.touchdown_angle_at_energy(v, t, energy)
    assert np.all((angle >= net.config.angle_min) & (angle <= net.config.angle_max))
    v_next, status = energy_return_map(v, angle, res.next_energy, P, energy=energy)
    landed = ok & (status == "ok")
    assert landed.sum() > 0.99 * ok.sum()
    err = np.abs(v_next - res.commanded_speed)[landed]
    assert err.mean() < 0.015 and np.percentile(err, 99) < 0.06


def test_closed_loop_in_the_env(net):
    env = gym.make("slip_gym/SlipReturnMapEnergy-v0")
    obs, _ = env.reset(seed=0, options={"apex_speed": 0.5,
                                        "target_schedule": [1.5] * 15 + [0.5] * 15})
    for _ in range(30):
        action, _ = net.predict(obs)
        obs, _, term, _, info = env.step(action)
        assert not term, info["status"]
        assert abs(info["apex_height"] - H) < 5e-3
    assert info["next_apex_speed"] == pytest.approx(0.5, abs=0.02)


def test_scalar_batch_and_invalid_inputs(net):
    v, t = np.array([0.6, 1.0, 1.4]), np.array([0.7, 1.0, 1.3])
    batch = net.touchdown_angle(v, t)
    for i in range(3):
        assert net.touchdown_angle(float(v[i]), float(t[i])) == pytest.approx(batch[i],
                                                                              abs=1e-12)
    energy = P.mass * P.gravity * H + 0.5 * P.mass * v * v
    np.testing.assert_allclose(net.touchdown_angle_at_energy(v, t, energy), batch, atol=1e-12)
    assert math.isnan(net.touchdown_angle_at_energy(1.0, 1.0, math.nan))


def test_saved_loaded_and_tampered(net, tmp_path):
    net.save(tmp_path / "net")
    loaded = agents.load(tmp_path / "net", params=P)
    v = np.linspace(0.5, 1.5, 9)
    np.testing.assert_array_equal(loaded.touchdown_angle(v, v[::-1]),
                                  net.touchdown_angle(v, v[::-1]))
    weights = dict(np.load(tmp_path / "net" / "weights.npz"))
    weights["theta"] = weights["theta"] * 1.01
    np.savez(tmp_path / "net" / "weights.npz", **weights)
    with pytest.raises(agents.AgentFileError):
        agents.load(tmp_path / "net")


@pytest.mark.parametrize(("overrides", "match"), [
    ({"n_samples": 10}, "n_samples"),
    ({"height_span": -0.01}, "height_span"),
    ({"max_epochs": 0}, "max_epochs"),
])
def test_bad_config_names_the_value(overrides, match):
    with pytest.raises(ValueError, match=match):
        agents.make("inverse_net_energy", slip="g1_energy", **overrides)
