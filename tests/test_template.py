"""The template protocol: each forward map is its return map, each goal what a deadbeat
action must reach, and the identity tells templates apart by kind, parameters and policy
(not by bounds)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slip_gym import agents
from slip_gym.config import load_energy_policy, load_slip_config
from slip_gym.slip import energy_return_map_codes, return_map_3d_codes, return_map_codes
from slip_gym.slip.template import (
    EnergyTemplate,
    PlanarTemplate,
    SpatialTemplate,
    TemplateMismatchError,
    make_template,
)

HUMAN = load_slip_config("human").params
G1 = load_slip_config("g1_v2").params
RNG = np.random.default_rng(4)


def test_the_planar_forward_map_is_the_return_map():
    t = PlanarTemplate(HUMAN)
    x = np.column_stack([RNG.uniform(3, 5.5, 200), RNG.uniform(3, 5.5, 200)])
    a = RNG.uniform(math.radians(55), math.radians(80), (200, 1))
    out, status = t.forward(x, a)
    v, s = return_map_codes(x[:, 0], a[:, 0], HUMAN)
    np.testing.assert_array_equal(out[:, 0], v)
    np.testing.assert_array_equal(status, s)
    np.testing.assert_array_equal(t.goal(x)[:, 0], x[:, 1])


def test_the_spatial_forward_map_is_the_3d_return_map_and_its_known_value():
    t = SpatialTemplate(HUMAN)
    out, status = t.forward(np.array([[5.0, 5.0, 0.0]]),
                            np.array([[math.radians(68), math.radians(10)]]))
    assert status[0] == 0
    assert out[0, 0] == pytest.approx(5.111955, abs=1e-6)
    assert math.degrees(out[0, 1]) == pytest.approx(-3.3483, abs=1e-4)
    x = np.column_stack([RNG.uniform(3, 5, 50), RNG.uniform(3, 5, 50), RNG.uniform(-.3, .3, 50)])
    a = np.column_stack([RNG.uniform(1.1, 1.3, 50), RNG.uniform(-.3, .3, 50)])
    out, status = t.forward(x, a)
    v, d, s = return_map_3d_codes(x[:, 0], a[:, 0], a[:, 1], HUMAN)
    np.testing.assert_array_equal(out, np.column_stack([v, d]))
    np.testing.assert_array_equal(status, s)
    np.testing.assert_array_equal(t.goal(x), x[:, 1:])


def test_the_energy_forward_map_starts_at_the_set_height_and_ends_at_the_command():
    policy = load_energy_policy("g1_v2")
    t = EnergyTemplate(G1, policy=policy)
    x = np.column_stack([RNG.uniform(0.5, 1.5, 100), RNG.uniform(0.5, 1.5, 100)])
    a = RNG.uniform(math.radians(75), math.radians(88), (100, 1))
    out, status = t.forward(x, a)
    e = policy.energy_at(x[:, 0], G1)
    e_next = policy.next_energy(x[:, 0], x[:, 1], G1)
    v, s, _ = energy_return_map_codes(x[:, 0], a[:, 0], e_next, G1, e)
    np.testing.assert_array_equal(out[:, 0], v)
    np.testing.assert_array_equal(status, s)
    goal = t.goal(x)[:, 0]
    np.testing.assert_array_equal(goal, policy.commanded_speed(x[:, 0], x[:, 1]))
    assert np.all(np.abs(goal - x[:, 0]) <= policy.speed_step + 1e-12)


def test_the_deadbeat_agents_answer_the_templates_goal():
    """The action each deadbeat returns, simulated through its template, lands on the
    goal: the protocol is what the agents solve."""
    for name, kwargs, x in (
        ("deadbeat", {}, np.array([[4.5, 4.8], [5.0, 4.6]])),
        ("deadbeat_3d", {}, np.array([[4.5, 4.6, 0.05], [5.0, 5.0, -0.05]])),
        ("deadbeat_energy", {"slip": "g1_v2"}, np.array([[1.0, 1.2], [1.2, 0.9]])),
    ):
        agent = agents.make(name, **kwargs)
        action, _ = agent.predict(x)
        out, status = agent.template.forward(x, action.astype(np.float64))
        assert np.all(status == 0), name
        np.testing.assert_allclose(out, agent.template.goal(x), atol=2e-5, err_msg=name)


def test_identity_is_kind_params_and_policy_not_bounds():
    a = PlanarTemplate(HUMAN, angle_min=1.0, angle_max=1.2)
    assert a.same_as(PlanarTemplate(HUMAN)) and a.digest == PlanarTemplate(HUMAN).digest
    assert not a.same_as(SpatialTemplate(HUMAN))
    assert not a.same_as(PlanarTemplate(HUMAN.replace(mass=70.0)))
    v2, energy = load_energy_policy("g1_v2"), load_energy_policy("g1_energy")
    assert v2 != energy
    assert not EnergyTemplate(G1, policy=v2).same_as(EnergyTemplate(G1, policy=energy))
    with pytest.raises(TemplateMismatchError, match=r"speed_step 0\.3.*speed_step 0\.1"):
        EnergyTemplate(G1, policy=v2).check(EnergyTemplate(G1, policy=energy), "x", "y")


def test_make_template_checks_its_arguments():
    assert make_template("spatial", HUMAN, azimuth_max=0.2).action_high[1] == 0.2
    with pytest.raises(ValueError, match="energy policy"):
        make_template("energy", G1)
    with pytest.raises(ValueError, match="no energy policy"):
        make_template("planar", G1, policy=load_energy_policy("g1_v2"))
    with pytest.raises(ValueError, match="unknown template kind 'wobbly'"):
        make_template("wobbly", HUMAN)
    with pytest.raises(ValueError, match=r"inputs must have shape \(n, 2\)"):
        PlanarTemplate(HUMAN).forward(np.zeros((3, 3)), np.zeros((3, 1)))
