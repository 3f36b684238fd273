"""slip_gym.compare.momentum measures the CAM the env reports: at each stride's lift-off
tick its k_y equals info["angular_momentum_liftoff"], and the split by joint groups adds
up to it."""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")

from slip_gym.compare import momentum


def test_the_lift_off_momentum_is_the_controllers_and_its_split_adds_up():
    rows = momentum.measure("slip_gym/HumanoidRun-v1", 0.9, 4, 10.0)
    assert len(rows) >= 3
    for row in rows:
        assert row["liftoff_y"] == pytest.approx(row["liftoff_controller_y"], abs=1e-9)
        split = sum(row[f"liftoff_{g}_y"] for g in momentum.GROUPS)
        assert split == pytest.approx(row["liftoff_y"], abs=1e-9)
    # the strides differ (a stored view of the state would give every tick the last one)
    assert len({round(r["liftoff_y"], 6) for r in rows}) == len(rows)
