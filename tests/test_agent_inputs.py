"""Every agent: numpy scalars and 0-d arrays take the scalar path; one rule for
non-finite speeds (a NaN angle)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slip_gym import agents

SCALARS = [4.5, np.float64(4.5), np.float32(4.5), np.array(4.5), np.array(4.5, np.float32),
           np.int64(4)]


@pytest.fixture(scope="module")
def every_agent():
    net = agents.make("inverse_net", max_epochs=2, max_train_seconds=10.0,
                      dataset={"n_valid": 3000})
    net.train(progress=False)
    ppo = agents.make("ppo", total_timesteps=128, n_envs=2, n_steps=64, batch_size=64,
                      n_epochs=1, eval_freq=10_000, checkpoint_freq=10_000, eval_pairs=20,
                      eval_episodes=0, net_arch=(8, 8))
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        ppo.train(tmp, progress=False)
    return {
        "deadbeat": agents.make("deadbeat"),
        "lookup_table": agents.make("lookup_table", n_speed=8, n_target=8),
        "raibert": agents.make("raibert"),
        "inverse_net": net,
        "ppo": ppo,
    }


def _block_batch_path(monkeypatch, name, agent):
    """Make the array path raise, so only the scalar path can answer."""
    def refuse(*args, **kwargs):
        raise AssertionError("the array path was taken for a scalar")

    monkeypatch.setattr(agent, "_angles", refuse)


@pytest.mark.parametrize("name", ["deadbeat", "lookup_table", "raibert", "inverse_net"])
@pytest.mark.parametrize("value", SCALARS, ids=lambda v: f"{type(v).__name__}-{np.ndim(v)}")
def test_numpy_scalars_take_the_scalar_path(every_agent, monkeypatch, name, value):
    agent = every_agent[name]
    expected = agent.touchdown_angle(float(value), 4.8)
    _block_batch_path(monkeypatch, name, agent)
    answer = agent.touchdown_angle(value, np.float32(4.8) if np.ndim(value) else 4.8)
    assert type(answer) is float
    assert answer == pytest.approx(expected, abs=1e-6)  # float32 rounding of 4.8 at most


@pytest.mark.parametrize("name", ["deadbeat", "lookup_table", "raibert", "inverse_net", "ppo"])
def test_scalars_give_floats_and_arrays_give_arrays(every_agent, name):
    agent = every_agent[name]
    for value in SCALARS:
        assert type(agent.touchdown_angle(value, np.array(4.8))) is float
    out = agent.touchdown_angle(np.array([4.5]), 4.8)
    assert isinstance(out, np.ndarray) and out.shape == (1,)


@pytest.mark.parametrize("name", ["deadbeat", "lookup_table", "raibert", "inverse_net", "ppo"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_speeds_give_nan(every_agent, name, bad):
    agent = every_agent[name]
    assert math.isnan(agent.touchdown_angle(bad, 4.5))
    assert math.isnan(agent.touchdown_angle(4.5, bad))
    out = agent.touchdown_angle(np.array([4.5, bad, 4.0]), np.array([4.5, 4.5, bad]))
    assert np.isfinite(out[0]) and np.isnan(out[1]) and np.isnan(out[2])
    action, _ = agent.predict(np.array([bad, 4.5], np.float32))
    assert action.shape == (1,) and np.isnan(action[0])
