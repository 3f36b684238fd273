"""HumanoidRun-v0, -v1 and -v2 stride for stride as recorded: a SHA-256 over every value a
few strides log.

Each version is made with ``gym.make`` and its default arguments, reset with a fixed seed
and run for :data:`STRIDES` strides with a deterministic touchdown-angle rule (the
template's angle nearest the target on a grid over the action bounds, computed from
:mod:`slip_gym.slip` alone). The digest covers the reset's observation and ``info``, each
step's observation, reward, ``terminated``, ``truncated`` and the ``info`` values of
:data:`STEP_INFO_KEYS` (the keys a version had when the digests were recorded: keys added
later do not change the digest), and then every per-tick array of the runner's log (the
wall-clock solve times left out), every field of every stride the runner recorded and its
push windows. A second reset with the same seed on the same env object must give the same
digest, on the compiled MuJoCo model and the Placo robot of the first: an episode after
the first is the episode a fresh env runs.

The digests are those of the recorded software on x86-64 Linux with the pinned MuJoCo and
Placo of the project's environment; a different build of either may round differently.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import struct
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym.config import CONFIG_DIR
from slip_gym.controllers.momentum_wbc import MomentumWbc
from slip_gym.controllers.placo_wbc import PlacoWbc
from slip_gym.envs.humanoid_run import STEER_VERSIONS, VERSIONS, HumanoidRunEnv
from slip_gym.slip.return_map import return_map_codes

STRIDES = 4
SEED = 7
#: the grid of touchdown angles over the action bounds the rule chooses from
ANGLE_SAMPLES = 65
#: v1 to v3 take a push in their second stride (v0 has no ``pushes`` option)
PUSHES = [{"stride": 1, "time": 0.05, "impulse": [4.0, -2.0, 0.0]}]

_V0_INFO = (
    "next_apex_speed", "target_speed", "next_target_speed", "touchdown_angle",
    "measured_touchdown_angle", "action_clipped", "apex_height", "flight_time",
    "stance_time", "slip_prediction", "peak_ground_force", "qp_failures",
    "joint_limit_fallbacks", "torque_saturation_time", "peak_torque_ratio", "status",
    "tracking_error", "reward_tracking", "reward_failure", "sim_time",
)
_V1_INFO = (*_V0_INFO, "angular_momentum_touchdown", "angular_momentum_liftoff",
            "push_impulse")
#: the step ``info`` keys hashed, per version
STEP_INFO_KEYS = {
    "v0": _V0_INFO,
    "v1": _V1_INFO,
    "v2": (*_V1_INFO, "energy", "next_energy"),
    "v3": (*_V1_INFO, "energy", "next_energy"),
}
#: the reset ``info`` keys hashed, per version
RESET_INFO_KEYS = {
    "v0": ("apex_speed", "target_speed", "apex_height"),
    "v1": ("apex_speed", "target_speed", "apex_height"),
    "v2": ("apex_speed", "target_speed", "apex_height", "energy"),
    "v3": ("apex_speed", "target_speed", "apex_height", "energy"),
}
#: the per-tick log arrays hashed (``solve_time`` and ``solve_cpu_time`` are clock times)
LOG_KEYS = ("t", "com", "com_vel", "com_ref", "phase", "mode", "force", "tau", "qp_ok",
            "sole_z", "pelvis_z")

#: recorded digests, per version
DIGESTS = {
    "v0": "2fb8f94fd5662022fd7371bd87500efe72cd2279c336cc39c0e2dc58506c0afe",
    "v1": "08d99073322addc534880edba542f04e23cfd4692b91769b116544230a8df8b7",
    "v2": "9af1d6e65ad53b7bac7a2c84ceaf903a6e9500a32eaa7f820ebf9779bf67b105",
    "v3": "5f516b5d0b0b7223c5571d62c67de0c484ce61bbf5f43a6c168c4c0963c1e6fa",
}


#: fields of the hashed dataclasses added after the digests were recorded (the steering
#: fields of ``Stride``): hashed only where a version sets them off their defaults
_LATER_FIELDS = frozenset({"azimuth", "heading", "next_heading", "peak_yaw_moment_ratio"})


def _at_default(value: Any, f: dataclasses.Field) -> bool:
    x = getattr(value, f.name)
    default = f.default
    if isinstance(x, float) and isinstance(default, float) and math.isnan(default):
        return math.isnan(x)
    return x == default


def _feed(h: Any, value: Any) -> None:
    """Add ``value`` to the hash ``h`` with its type and shape (NaN in one form)."""
    if value is None:
        h.update(b"N")
    elif isinstance(value, bool | np.bool_):
        h.update(b"B" + bytes([bool(value)]))
    elif isinstance(value, int | np.integer):
        h.update(b"I" + struct.pack("<q", int(value)))
    elif isinstance(value, float | np.floating):
        x = float(value)
        h.update(b"F" + struct.pack("<d", math.nan if math.isnan(x) else x))
    elif isinstance(value, str):
        data = value.encode()
        h.update(b"S" + struct.pack("<q", len(data)) + data)
    elif isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        if a.dtype.kind == "f":
            a = np.where(np.isnan(a), np.nan, a).astype(a.dtype)
        elif a.dtype.kind == "O":
            _feed(h, a.tolist())
            return
        h.update(b"A" + a.dtype.str.encode() + struct.pack("<q", a.ndim)
                 + struct.pack(f"<{a.ndim}q", *a.shape) + a.tobytes())
    elif isinstance(value, list | tuple):
        h.update(b"L" + struct.pack("<q", len(value)))
        for item in value:
            _feed(h, item)
    elif dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            if f.name in _LATER_FIELDS and _at_default(value, f):
                continue  # a field added after the digests, as the versions leave it
            _feed(h, f.name)
            _feed(h, getattr(value, f.name))
    else:
        raise TypeError(f"cannot hash {type(value).__name__}: {value!r:.80}")


def _angle(env: gym.Env, obs: np.ndarray) -> np.ndarray:
    """The template's touchdown angle whose next apex speed is nearest the target."""
    u = env.unwrapped
    lo, hi = float(u.action_space.low[0]), float(u.action_space.high[0])
    grid = np.linspace(lo, hi, ANGLE_SAMPLES)
    nxt, codes = return_map_codes(np.full(grid.shape, float(obs[0])), grid, u.slip_params)
    err = np.where(codes == 0, np.abs(nxt - float(obs[1])), np.inf)
    angle = grid[int(np.argmin(err))] if np.isfinite(err).any() else 0.5 * (lo + hi)
    return np.array([angle], dtype=np.float32)


def _episode_digest(env: gym.Env, version: str) -> str:
    """Reset with :data:`SEED`, run :data:`STRIDES` strides (fewer on a failure) and hash."""
    h = hashlib.sha256()
    options = {} if version == "v0" else {"pushes": PUSHES}
    obs, info = env.reset(seed=SEED, options=options)
    _feed(h, obs)
    for key in RESET_INFO_KEYS[version]:
        _feed(h, key)
        _feed(h, info[key])
    for _ in range(STRIDES):
        obs, reward, terminated, truncated, info = env.step(_angle(env, obs))
        missing = set(STEP_INFO_KEYS[version]) - set(info)
        assert not missing, f"{version}: info lacks {sorted(missing)}"
        for value in (obs, reward, terminated, truncated):
            _feed(h, value)
        for key in STEP_INFO_KEYS[version]:
            _feed(h, key)
            _feed(h, info[key])
        if terminated or truncated:
            break
    runner = env.unwrapped.runner
    arrays = runner.log.as_arrays()
    for key in LOG_KEYS:
        _feed(h, key)
        _feed(h, arrays[key])
    _feed(h, runner.log.fell)
    _feed(h, [(t, ref) for t, ref in runner.log.stance_refs])
    _feed(h, list(runner.strides))
    _feed(h, [list(w) for w in runner.push_windows])
    return h.hexdigest()


@pytest.mark.parametrize("version", ["v0", "v1", "v2", "v3"])
def test_identical_behaviour(version: str) -> None:
    env = gym.make(f"slip_gym/HumanoidRun-{version}")
    try:
        first = _episode_digest(env, version)
        runner = env.unwrapped.runner
        model, robot = runner.model, runner.robot
        again = _episode_digest(env, version)
    finally:
        env.close()
    # the second reset restarted the compiled model and the robot, not new ones
    assert env.unwrapped.runner.model is model and env.unwrapped.runner.robot is robot
    assert again == first, f"{version}: a second reset runs another episode"
    assert first == DIGESTS[version], f"{version}: digest {first}"
    wbc = {"v0": PlacoWbc, "v1": MomentumWbc, "v2": MomentumWbc, "v3": MomentumWbc}[version]
    assert type(env.unwrapped.runner.wbc) is wbc


def test_one_env_class_the_versions_are_configurations():
    """Every humanoid id makes the one HumanoidRunEnv with its version's configuration;
    no class derives from it, and it derives from no other env."""
    for key, version in VERSIONS.items():
        spec = gym.spec(f"slip_gym/HumanoidRun-{key}")
        assert spec.entry_point == "slip_gym.envs.humanoid_run:HumanoidRunEnv"
        assert spec.kwargs == {"version": key}
        env = gym.make(f"slip_gym/HumanoidRun-{key}").unwrapped
        assert type(env) is HumanoidRunEnv and env.version is version
        assert env.PARAMS == version.params
        assert (env.policy is not None) == (version.template == "energy")
    for key, version in STEER_VERSIONS.items():
        spec = gym.spec(f"slip_gym/HumanoidSteer-{key}")
        assert spec.entry_point == "slip_gym.envs.humanoid_run:HumanoidRunEnv"
        assert spec.kwargs == {"version": f"steer-{key}"}
        env = gym.make(f"slip_gym/HumanoidSteer-{key}").unwrapped
        assert type(env) is HumanoidRunEnv and env.version is version
        assert env.template.kind == "spatial" and env.PARAMS == version.params
    assert HumanoidRunEnv.__subclasses__() == []
    # the template's task pieces: planar (and energy) or spatial, picked by the version
    assert [b.__name__ for b in HumanoidRunEnv.__bases__] == [
        "PlanarStrideTask", "SpatialStrideTask", "Env"]


def test_a_version_is_composed_of_its_parts(tmp_path):
    """A configuration of parts of the registered ones builds; bad parts and a run
    config that does not configure the controller are refused, naming the value."""
    mixed = dataclasses.replace(VERSIONS["v1"], name="v0's parts, v1's stride time",
                                controller="placo_wbc", run_config="g1_run.yaml", params="g1",
                                pushes=False)
    env = HumanoidRunEnv(version=mixed)
    assert env.version.controller == "placo_wbc" and env.PARAMS == "g1"
    with pytest.raises(ValueError, match=r"version must be one of.*'v9'"):
        HumanoidRunEnv(version="v9")
    with pytest.raises(ValueError, match=r"controller must be one of.*'osc'"):
        dataclasses.replace(VERSIONS["v0"], controller="osc")
    with pytest.raises(ValueError, match=r"template must be one of.*'spring'"):
        dataclasses.replace(VERSIONS["v0"], template="spring")
    with pytest.raises(ValueError, match="exactly one of stride_time_ratio"):
        dataclasses.replace(VERSIONS["v0"], stride_seconds=0.3)
    with pytest.raises(ValueError, match="has a momentum_wbc section"):
        HumanoidRunEnv(run_config=CONFIG_DIR / "humanoid" / "g1_run_v1.yaml", params="g1_v1")
    with pytest.raises(ValueError, match=r"options.*pushes"):
        gym.make("slip_gym/HumanoidRun-v0").reset(seed=0, options={"pushes": []})
