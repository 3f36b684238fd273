"""lookup_table and raibert: interpolation identities, clamping, the heuristic's formula."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slip_gym import agents
from slip_gym.agents.deadbeat import solve_batch


@pytest.fixture(scope="module")
def table():
    return agents.make("lookup_table", n_speed=12, n_target=10)


def test_nodes_hold_deadbeat_angles(table):
    c = table.config
    v = np.linspace(c.speed_min, c.speed_max, c.n_speed)
    t = np.linspace(c.speed_min, c.speed_max, c.n_target)
    vv, tt = np.meshgrid(v, t, indexing="ij")
    res = solve_batch(vv, tt, table.params, c.angle_min, c.angle_max)
    np.testing.assert_allclose(table.touchdown_angle(vv, tt), res.angle, atol=1e-12)
    assert table.stored_numbers == 120


def test_bilinear_is_linear_along_an_edge_and_clamps(table):
    c = table.config
    dv = (c.speed_max - c.speed_min) / (c.n_speed - 1)
    t = c.speed_min + 3 * (c.speed_max - c.speed_min) / (c.n_target - 1)
    a0 = table.touchdown_angle(c.speed_min + 2 * dv, t)
    a1 = table.touchdown_angle(c.speed_min + 3 * dv, t)
    mid = table.touchdown_angle(c.speed_min + 2.25 * dv, t)
    assert mid == pytest.approx(0.75 * a0 + 0.25 * a1, abs=1e-12)
    assert table.touchdown_angle(1.0, t) == table.touchdown_angle(c.speed_min, t)
    fast = 0.5 * (c.speed_max + table.params.max_apex_speed)  # beyond the grid, physical
    assert table.touchdown_angle(fast, fast) == table.touchdown_angle(c.speed_max, c.speed_max)


def test_nearest_returns_node_values(table):
    near = agents.make("lookup_table", n_speed=12, n_target=10, interpolation="nearest")
    c = near.config
    dv = (c.speed_max - c.speed_min) / (c.n_speed - 1)
    assert near.touchdown_angle(c.speed_min + 4.4 * dv, 4.0) == near.touchdown_angle(
        c.speed_min + 4 * dv, 4.0)
    assert set(np.unique(near.touchdown_angle(np.linspace(3, 5.2, 50), 4.0))) <= set(
        np.unique(near.table))


def test_raibert_formula():
    agent = agents.make("raibert", gain=0.1, stance_time=0.2)
    v, t = 4.0, 4.5
    x_f = v * 0.2 / 2 + 0.1 * (v - t)
    assert agent.touchdown_angle(v, t) == pytest.approx(math.acos(x_f), abs=1e-12)
    faster = agent.touchdown_angle(np.array([4.0]), np.array([4.8]))[0]
    assert faster > agent.touchdown_angle(v, t)  # steeper leg to speed up


def test_raibert_measures_stance_time():
    agent = agents.make("raibert")
    assert 0.1 < agent.stance_time < 0.3
