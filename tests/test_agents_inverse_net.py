"""inverse_net: compiled forward pass equals torch; small, fast training improves."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from slip_gym import agents
from slip_gym.agents.dataset import DatasetConfig, generate_dataset
from slip_gym.agents.evaluation import agent_stats, feasible_pairs
from slip_gym.agents.mlp import CompiledMlp, MlpWeights, mlp_forward, mlp_reference
from slip_gym.config import load_slip_config

HUMAN = load_slip_config("human").params


@pytest.fixture(scope="module")
def trained():
    data = generate_dataset(HUMAN, DatasetConfig(n_valid=20_000, chunk=8192, seed=1),
                            progress=False)
    agent = agents.make("inverse_net", max_epochs=8, max_train_seconds=20.0)
    summary = agent.train(data, progress=False)
    return agent, summary, data


def test_compiled_forward_equals_torch(trained):
    agent, _, _ = trained
    rng = np.random.default_rng(0)
    v = rng.uniform(3.0, 5.2, 500)
    t = rng.uniform(3.0, 5.2, 500)
    torch_angle = agent.torch_touchdown_angle(v, t)
    w = agent.weights
    compiled = mlp_forward(w, np.column_stack([v, t]))
    # torch runs the float32 model, the compiled pass the same weights in float64.
    np.testing.assert_allclose(compiled, torch_angle, rtol=0, atol=2e-6)
    c = agent.config
    batch = agent.touchdown_angle(v, t)
    np.testing.assert_allclose(batch, np.clip(compiled, c.angle_min, c.angle_max), atol=1e-15)
    for i in range(50):
        assert agent.touchdown_angle(float(v[i]), float(t[i])) == pytest.approx(
            float(batch[i]), abs=1e-14)


def test_paper_network_size_and_metadata(trained):
    agent, summary, data = trained
    assert agent.n_parameters == 2151
    assert agent.dataset_hash == data.hash
    assert summary["epochs"] >= 1 and summary["n_val"] == 2000


def test_short_training_already_tracks_within_a_few_percent(trained):
    agent, _, _ = trained
    c = agent.config
    v, t, _ = feasible_pairs(HUMAN, 1000, c.speed_min, c.speed_max, c.angle_min, c.angle_max)
    stats = agent_stats(agent, v, t)
    assert stats.failure_rate == 0.0
    assert stats.median < 0.03


def test_training_is_seeded():
    data = generate_dataset(HUMAN, DatasetConfig(n_valid=2000, chunk=4096), progress=False)
    runs = []
    for _ in range(2):
        a = agents.make("inverse_net", max_epochs=2, hidden=(6, 6, 6), dropout=0.1)
        a.train(data, progress=False)
        runs.append(a.weights.theta)
    np.testing.assert_array_equal(runs[0], runs[1])


def test_training_writes_tensorboard(tmp_path):
    data = generate_dataset(HUMAN, DatasetConfig(n_valid=1000, chunk=2048), progress=False)
    a = agents.make("inverse_net", max_epochs=2, hidden=(4, 4, 4))
    a.train(data, log_dir=tmp_path / "tb", progress=False)
    assert any(p.name.startswith("events.out.tfevents") for p in (tmp_path / "tb").iterdir())


def test_dataset_for_other_params_is_refused():
    data = generate_dataset(HUMAN.replace(energy=1800.0), DatasetConfig(n_valid=100),
                            progress=False)
    with pytest.raises(ValueError, match="1800"):
        agents.make("inverse_net").train(data, progress=False)


@pytest.mark.slow
def test_default_config_reaches_its_tracking_targets():
    """The shipped config: median <= 0.5 %, p95 <= 2 % (about 100 s on 2 cores)."""
    from slip_gym.agents.builder import build_agent

    agent = build_agent("inverse_net", None, "human")
    agent.train(progress=False)
    c = agent.config
    v, t, _ = feasible_pairs(HUMAN, 5000, c.speed_min, c.speed_max, c.angle_min, c.angle_max,
                             seed=99)
    stats = agent_stats(agent, v, t)
    assert stats.median <= 0.005 and stats.p95 <= 0.02


def _random_weights(sizes, seed):
    rng = np.random.default_rng(seed)
    n = int(sum(a * b + b for a, b in itertools.pairwise(sizes)))
    k = sizes[-1]
    return MlpWeights(sizes=np.array(sizes, np.int64), theta=rng.normal(0, 0.3, n),
                      x_mean=rng.uniform(3.0, 5.0, sizes[0]), x_std=rng.uniform(0.5, 1.0, sizes[0]),
                      y_mean=1.19 if k == 1 else rng.uniform(0.5, 1.5, k),
                      y_std=0.05 if k == 1 else rng.uniform(0.01, 0.1, k))


@pytest.mark.parametrize("sizes", [(2, 20, 50, 20, 1), (2, 7, 1), (3, 20, 50, 20, 2),
                                   (3, 130, 2)])
def test_compiled_pass_equals_the_equations(sizes):
    """One query and a batch give the same numbers to the last bit, equal to the layer
    equations written in numpy to round-off, clipped per output."""
    w = _random_weights(sizes, seed=sum(sizes))
    x = np.random.default_rng(1).uniform(3.0, 5.2, (300, sizes[0]))
    reference = mlp_reference(w, x)
    lo, hi = np.quantile(reference, 0.2, axis=0), np.quantile(reference, 0.8, axis=0)
    net = CompiledMlp(w, lo, hi)
    batch = net.many(x)
    np.testing.assert_allclose(batch, np.clip(reference, lo, hi).reshape(batch.shape),
                               rtol=0, atol=1e-12)
    single = np.array([net.one(*row) for row in x.tolist()])
    np.testing.assert_array_equal(single.reshape(batch.shape), batch)
    assert isinstance(net.one(*x[0].tolist()), float if sizes[-1] == 1 else tuple)


def test_compiled_pass_refuses_a_wrong_layout():
    w = _random_weights((2, 5, 1), seed=0)
    with pytest.raises(ValueError, match="packed must hold"):
        CompiledMlp(MlpWeights(w.sizes, w.theta[:-1], w.x_mean, w.x_std, w.y_mean, w.y_std))
    with pytest.raises(TypeError, match="takes 2 floats"):
        CompiledMlp(w).one(1.0)


def test_single_queries_equal_the_batch_pass():
    """Two floats take the single-query path: the same numbers as an array, to the last
    bit; the weights setter builds the compiled network, not a closure."""
    agent = agents.make("inverse_net")
    agent.weights = _random_weights((2, 20, 50, 20, 1), seed=4)
    assert isinstance(agent._net, CompiledMlp)
    rng = np.random.default_rng(4)
    v, t = rng.uniform(3.1, 5.1, 300), rng.uniform(3.1, 5.1, 300)
    single = np.array([agent.touchdown_angle(a, b) for a, b in zip(v.tolist(), t.tolist(),
                                                                    strict=True)])
    np.testing.assert_array_equal(single, agent.touchdown_angle(v, t))


@pytest.mark.parametrize("name", ["inverse_net", "inverse_net_g1"])
def test_shipped_configs_budget_epochs_not_seconds(name):
    """The weights must not depend on the machine's load: the budget is ``max_epochs``
    and the wall-clock cap only a safety margin (both configs train in about 1 min here,
    see their comments)."""
    from slip_gym.config import CONFIG_DIR, load_yaml

    data = load_yaml(CONFIG_DIR / "agents" / f"{name}.yaml")
    assert data["max_epochs"] <= 400 and data["max_train_seconds"] >= 300.0
    assert data["torch_threads"] == 1
