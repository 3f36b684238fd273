"""Dataset generation: labels reproduce the samples, filters, counts, hash, save/load."""

from __future__ import annotations

import numpy as np
import pytest

from slip_gym.agents.dataset import DatasetConfig, generate_dataset, load_dataset, save_dataset
from slip_gym.config import load_slip_config
from slip_gym.slip import return_map_codes

HUMAN = load_slip_config("human").params


@pytest.fixture(scope="module")
def data():
    return generate_dataset(HUMAN, DatasetConfig(n_valid=5000, chunk=3000, seed=4), progress=False)


def test_samples_are_return_map_samples_on_the_increasing_branch(data):
    v0, v1 = data.x[:, 0], data.x[:, 1]
    f, code = return_map_codes(v0, data.y, HUMAN)
    assert np.all(code == 0)
    # return_map_codes and the scalar kernel may differ by round-off.
    np.testing.assert_allclose(f, v1, rtol=0, atol=1e-12)
    up, _ = return_map_codes(v0, data.y + 1e-5, HUMAN)
    assert np.all(up > v1)
    assert np.all((v1 >= 2.9) & (v1 <= 5.3))
    assert len(data) == 5000


def test_counts_add_up(data):
    counts = data.metadata["counts"]
    statuses = ["ok", "no_touchdown", "fall", "no_flight", "backward", "invalid_state"]
    assert sum(counts[s] for s in statuses) == data.metadata["simulated"]
    dropped = counts["decreasing_branch"] + counts["branch_edge"] + counts["outside_target_range"]
    assert counts["ok"] - dropped >= len(data)
    assert counts["backward"] > 0 and counts["outside_target_range"] > 0


def test_seeded_and_hashed_round_trip(data, tmp_path):
    again = generate_dataset(HUMAN, DatasetConfig(n_valid=5000, chunk=3000, seed=4),
                             progress=False)
    assert again.hash == data.hash
    path = save_dataset(data, tmp_path / "d.npz")
    loaded = load_dataset(path)
    assert loaded.hash == data.hash
    np.testing.assert_array_equal(loaded.x, data.x)
    assert loaded.metadata["config"]["seed"] == 4


def test_tampered_file_is_refused(data, tmp_path):
    path = save_dataset(data, tmp_path / "d.npz")
    with np.load(path) as z:
        x, y, meta = z["x"].copy(), z["y"], z["metadata"]
    x[0, 0] += 1e-3
    np.savez(path, x=x, y=y, metadata=meta)
    with pytest.raises(ValueError, match="hash"):
        load_dataset(path)


def test_energy_family_has_three_inputs():
    d = generate_dataset(HUMAN, DatasetConfig(n_valid=500, chunk=1000, energy_min=1700.0,
                                              energy_max=1900.0), progress=False)
    assert d.x.shape == (500, 3)
    assert 1700.0 <= d.x[:, 2].min() and d.x[:, 2].max() <= 1900.0
    for row, angle in zip(d.x[:20], d.y[:20], strict=True):
        f, _ = return_map_codes(row[0], angle, HUMAN.replace(energy=float(row[2])))
        assert f == pytest.approx(row[1], abs=1e-12)
