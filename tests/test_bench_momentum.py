"""benchmarks/bench_humanoid_momentum.py measures the CAM the env reports: at each
stride's lift-off tick its k_y equals info["angular_momentum_liftoff"], and the split by
joint groups adds up to it."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


@pytest.fixture(scope="module")
def momentum():
    sys.path.insert(0, str(BENCHMARKS))
    try:
        yield importlib.import_module("bench_humanoid_momentum")
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_the_lift_off_momentum_is_the_controllers_and_its_split_adds_up(momentum):
    rows = momentum.measure("slip_gym/HumanoidRun-v1", 0.9, 4, 10.0)
    assert len(rows) >= 3
    for row in rows:
        assert row["liftoff_y"] == pytest.approx(row["liftoff_controller_y"], abs=1e-9)
        split = sum(row[f"liftoff_{g}_y"] for g in momentum.GROUPS)
        assert split == pytest.approx(row["liftoff_y"], abs=1e-9)
    # the strides differ (a stored view of the state would give every tick the last one)
    assert len({round(r["liftoff_y"], 6) for r in rows}) == len(rows)
