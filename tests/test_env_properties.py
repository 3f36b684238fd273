"""Property tests over every env's public surface: constructors, reset and step given
arbitrary floats, ints, bools, None, strings and shapes either work or raise a
TypeError/ValueError that names the argument; never another exception."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym.envs.humanoid_run_v0 import HumanoidRunEnv
from slip_gym.envs.slip_return_map_v0 import SlipReturnMapEnv

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
scalars = st.one_of(
    floats, st.integers(min_value=-(10**30), max_value=10**30), st.just(10**400),
    st.booleans(), st.none(), st.text(max_size=12),
)
arrays = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.float32, np.int64, np.bool_]),
    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=3),
)
anything = st.one_of(scalars, arrays, st.lists(scalars, max_size=4),
                     st.tuples(scalars, scalars))

SLIP_ARGS = ("params", "angle_min", "angle_max", "speed_range", "target_band",
             "target_hold_strides", "failure_penalty", "reachable_samples", "render_mode",
             "max_episode_steps")
HUMANOID_ARGS = ("run_config", "params", "speed_range", "target_band",
                 "target_hold_strides", "failure_penalty", "max_stride_seconds",
                 "render_mode", "width", "height", "max_episode_steps")
ACCEPTED = (TypeError, ValueError)


def _names(err: Exception, name: str) -> None:
    text = str(err)
    assert name in text, f"{type(err).__name__} does not name {name!r}: {text}"


def _try(call, name):
    try:
        return call()
    except ACCEPTED as err:
        _names(err, name)
        return None


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(SLIP_ARGS), anything)
def test_slip_constructor(name, value):
    env = _try(lambda: SlipReturnMapEnv(**{name: value}), name)
    if env is not None:
        env.reset(seed=0)
        env.step(env.action_space.sample())


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.one_of(st.none(), anything),
       key=st.sampled_from(["apex_speed", "target_schedule", "other", None]),
       value=anything)
def test_slip_reset(seed, key, value):
    slip_env = gym.make("slip_gym/SlipReturnMap-v0")
    options = None if key is None else {key: value}
    name = "seed" if _bad_seed(seed) else "options"
    out = _try(lambda: slip_env.reset(seed=seed, options=options), name)
    if out is not None:
        obs, _ = out
        assert obs.shape == (2,) and np.all(np.isfinite(obs))


def _bad_seed(seed) -> bool:
    return seed is not None and not (type(seed) is int and seed >= 0)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(action=anything)
def test_slip_step(action):
    slip_env = gym.make("slip_gym/SlipReturnMap-v0")
    slip_env.reset(seed=1)
    out = _try(lambda: slip_env.step(action), "action")
    if out is not None:
        _, reward, _, _, info = out
        assert math.isfinite(reward) and info["status"] in {
            "ok", "no_touchdown", "fall", "no_flight", "backward"}


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(HUMANOID_ARGS), anything)
def test_humanoid_constructor(name, value):
    """Construction only (no reset: a reset builds the robot, about 2 s)."""
    _try(lambda: HumanoidRunEnv(**{name: value}), name)


@pytest.fixture(scope="module")
def humanoid_env():
    env = gym.make("slip_gym/HumanoidRun-v0")
    env.reset(seed=0)
    return env


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(seed=st.one_of(st.none(), anything),
       key=st.sampled_from(["apex_speed", "target_schedule", "other"]), value=anything,
       action=anything)
def test_humanoid_reset_and_step(humanoid_env, seed, key, value, action):
    """Each valid reset builds the robot (2 s) and each valid action runs a stride (1 s)."""
    name = "seed" if _bad_seed(seed) else "options"
    if _try(lambda: humanoid_env.reset(seed=seed, options={key: value}), name) is None:
        humanoid_env.reset(seed=0)
    _try(lambda: humanoid_env.step(action), "action")
