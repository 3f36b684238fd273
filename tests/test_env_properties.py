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
from slip_gym.envs.humanoid_run import HumanoidRunEnv
from slip_gym.envs.slip_return_map_3d_v0 import SlipReturnMap3DEnv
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
SLIP_3D_ARGS = ("params", "angle_min", "angle_max", "azimuth_max", "speed_range",
                "target_band", "target_hold_strides", "failure_penalty", "reachable_samples",
                "render_mode", "max_episode_steps")
STATUSES = {"ok", "no_touchdown", "fall", "no_flight", "backward", "invalid_state"}
HUMANOID_ARGS = ("run_config", "params", "speed_range", "target_band",
                 "target_hold_strides", "failure_penalty", "max_stride_seconds",
                 "render_mode", "width", "height", "max_episode_steps", "version")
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


#: env id -> (class, constructor arguments, reset option keys, observation size)
SLIP_ENVS = {
    "slip_gym/SlipReturnMap-v0": (SlipReturnMapEnv, SLIP_ARGS,
                                  ["apex_speed", "target_schedule", "other", None], 2),
    "slip_gym/SlipReturnMap3D-v0": (SlipReturnMap3DEnv, SLIP_3D_ARGS,
                                    ["apex_speed", "heading", "target_schedule", "other", None],
                                    3),
}


@pytest.mark.parametrize("env_id", SLIP_ENVS)
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), value=anything)
def test_slip_constructor(env_id, data, value):
    cls, args, _, _ = SLIP_ENVS[env_id]
    name = data.draw(st.sampled_from(args), label="argument")
    env = _try(lambda: cls(**{name: value}), name)
    if env is not None:
        env.reset(seed=0)
        env.step(env.action_space.sample())


@pytest.mark.parametrize("env_id", SLIP_ENVS)
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), seed=st.one_of(st.none(), anything), value=anything)
def test_slip_reset(env_id, data, seed, value):
    _, _, keys, size = SLIP_ENVS[env_id]
    key = data.draw(st.sampled_from(keys), label="option")
    env = gym.make(env_id)
    options = None if key is None else {key: value}
    name = "seed" if _bad_seed(seed) else "options"
    out = _try(lambda: env.reset(seed=seed, options=options), name)
    if out is not None:
        obs, _ = out
        assert obs.shape == (size,) and np.all(np.isfinite(obs))


def _bad_seed(seed) -> bool:
    return seed is not None and not (type(seed) is int and seed >= 0)


@pytest.mark.parametrize("env_id", SLIP_ENVS)
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(action=anything)
def test_slip_step(env_id, action):
    env = gym.make(env_id)
    env.reset(seed=1)
    out = _try(lambda: env.step(action), "action")
    if out is not None:
        _, reward, _, _, info = out
        assert math.isfinite(reward) and info["status"] in STATUSES


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(HUMANOID_ARGS), anything)
def test_humanoid_constructor(name, value):
    """Construction only (no reset: a reset builds the robot, about 2 s)."""
    _try(lambda: HumanoidRunEnv(**{name: value}), name)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(HUMANOID_ARGS), anything)
def test_humanoid_v1_constructor(name, value):
    """The v1 configuration takes and checks the same arguments (construction only)."""
    _try(lambda: HumanoidRunEnv(**{"version": "v1", name: value}), name)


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
