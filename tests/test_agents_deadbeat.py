"""Deadbeat optimiser: residuals, branch choice, unreachable targets."""

from __future__ import annotations

import math

import numpy as np

from slip_gym import agents
from slip_gym.agents.deadbeat import NO_VALID_ANGLE, REACHED, TOO_FAST, TOO_SLOW
from slip_gym.slip import return_map_codes

AMIN, AMAX = math.radians(62.0), math.radians(74.0)


def test_reachable_targets_are_hit_to_1e_9():
    agent = agents.make("deadbeat")
    rng = np.random.default_rng(3)
    v = rng.uniform(3.0, 5.2, 300)
    t = rng.uniform(3.0, 5.2, 300)
    res = agent.solve(v, t)
    ok = res.outcome == REACHED
    assert ok.sum() > 100
    v1, code = return_map_codes(v[ok], res.angle[ok], agent.params)
    assert np.all(code == 0)
    assert np.max(np.abs(v1 - t[ok])) <= 1e-9
    assert np.all((res.angle[ok] >= AMIN) & (res.angle[ok] <= AMAX))


def test_solution_is_on_the_increasing_branch():
    # At 5.1 m/s f(v, .) peaks near 70 deg and falls again: 5.13 m/s is reached twice.
    agent = agents.make("deadbeat")
    angle = agent.touchdown_angle(5.1, 5.13)
    h = 1e-6
    f, _ = return_map_codes(np.array([5.1, 5.1]), np.array([angle, angle + h]), agent.params)
    assert f[1] > f[0]
    assert abs(f[0] - 5.13) < 1e-9
    assert angle < math.radians(70.1)


def test_unreachable_gets_the_closest_angle_with_residual():
    agent = agents.make("deadbeat")
    grid = np.linspace(AMIN, AMAX, 2001)
    for v, t, outcome in [(3.0, 5.0, TOO_FAST), (4.8, 3.0, TOO_SLOW), (5.1, 5.2, TOO_FAST)]:
        res = agent.solve(np.array([v]), np.array([t]))
        assert res.outcome[0] == outcome
        f, _ = return_map_codes(np.full_like(grid, v), grid, agent.params)
        best = np.nanmin(np.abs(f - t))
        assert abs(res.residual[0]) <= best + 1e-9
        fa, _ = return_map_codes(v, res.angle[0], agent.params)
        assert abs(fa - t - res.residual[0]) < 1e-12


def test_no_valid_angle():
    agent = agents.make("deadbeat", angle_min_deg=80.0, angle_max_deg=89.0)
    res = agent.solve(np.array([5.0]), np.array([5.0]))
    assert res.outcome[0] == NO_VALID_ANGLE
    assert math.isnan(res.residual[0])
    assert AMIN < agent.touchdown_angle(5.0, 5.0) < math.radians(90.0)


def test_draw_kept_keeps_the_first_rows_of_its_batches():
    """The held-out sets' rejection sampler: the first ``n`` kept rows, batches of at
    least ``min_batch`` draws, the same rows for the same seed."""
    from slip_gym.agents.evaluation import draw_kept

    sizes = []

    def draw(rng, m):
        sizes.append(m)
        x = rng.uniform(0.0, 1.0, m)
        return x[x < 0.25][:, None]

    rows = draw_kept(100, 7, 64, draw)
    assert rows.shape == (100, 1) and np.all(rows < 0.25)
    assert sizes[0] == 160 and min(sizes) >= 64
    again = draw_kept(100, 7, 64, lambda rng, m: rng.uniform(0.0, 1.0, m)[:, None])
    expected = np.random.default_rng(7).uniform(0.0, 1.0, 160)[:100, None]
    assert np.array_equal(again, expected)
