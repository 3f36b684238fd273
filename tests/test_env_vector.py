"""The batched vector env (``vector_entry_point``) against N sync envs: the same
observations, rewards, terminations, truncations and infos for the same seeds."""

import copy
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import slip_gym  # noqa: F401
from slip_gym.envs.slip_return_map_v0_vector import SlipReturnMapVectorEnv
from slip_gym.envs.stride_task import EpisodeHorizon

ENV = "slip_gym/SlipReturnMap-v0"


def _same_info(a: dict, b: dict, where: str) -> None:
    assert set(a) == set(b), (where, sorted(set(a) ^ set(b)))
    for key in a:
        if isinstance(a[key], dict):
            _same_info(a[key], b[key], f"{where} {key}")
            continue
        x, y = np.asarray(a[key]), np.asarray(b[key])
        assert x.dtype == y.dtype, (where, key, x.dtype, y.dtype)
        if x.dtype == object:
            assert len(x) == len(y)
            for u, v in zip(x, y, strict=True):
                assert (u is None and v is None) or np.array_equal(u, v), (where, key, u, v)
        else:
            np.testing.assert_array_equal(x, y, err_msg=f"{where} {key}")


def _pair(n: int, **kwargs):
    vec = gym.make_vec(ENV, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    mode = kwargs.pop("autoreset_mode", AutoresetMode.NEXT_STEP)
    # EpisodeHorizon: each sync env's failure penalty counts against its TimeLimit
    sync = gym.make_vec(ENV, num_envs=n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": mode}, wrappers=[EpisodeHorizon],
                        **kwargs)
    return vec, sync


def _run_both(vec, sync, steps: int, seed: int, low: float, high: float, options=None):
    o1, i1 = vec.reset(seed=seed, options=options)
    o2, i2 = sync.reset(seed=seed, options=options)
    np.testing.assert_array_equal(o1, o2)
    _same_info(i1, i2, "reset")
    rng = np.random.default_rng(seed)
    ends = 0
    for t in range(steps):
        actions = rng.uniform(low, high, (vec.num_envs, 1)).astype(np.float32)
        r1, r2 = vec.step(actions), sync.step(actions)
        for j, name in enumerate(("obs", "reward", "terminated", "truncated")):
            np.testing.assert_array_equal(r1[j], r2[j], err_msg=f"step {t} {name}")
        _same_info(r1[4], r2[4], f"step {t}")
        ends += int(np.sum(r1[2] | r1[3]))
    return ends


def test_make_vec_uses_the_vector_entry_point():
    env = gym.make_vec(ENV, num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(env.unwrapped, SlipReturnMapVectorEnv)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert env.observation_space.shape == (4, 2) and env.action_space.shape == (4, 1)
    assert env.single_action_space == gym.make(ENV).action_space
    env.close()


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_same_trajectories_as_sync_envs(mode):
    """Random angles over the whole box: many failures, so autoresets every few steps."""
    vec, sync = _pair(8, autoreset_mode=mode)
    space = vec.single_action_space
    ends = _run_both(vec, sync, 400, seed=5, low=float(space.low[0]), high=float(space.high[0]))
    assert ends > 50


def test_same_trajectories_with_truncation_kwargs_and_options():
    """Long episodes (angles near the fixed point), truncation at 25 strides, other env
    kwargs, a reset with a given start and schedule, and a masked reset."""
    vec, sync = _pair(6, max_episode_steps=25, target_hold_strides=3, failure_penalty=0.5)
    ends = _run_both(vec, sync, 200, seed=11, low=1.17, high=1.21)
    assert ends >= 6 * (200 // 26)  # the truncations
    options = {"apex_speed": 4.6, "target_schedule": [4.5, 4.7, 4.4]}
    _run_both(vec, sync, 60, seed=2, low=1.17, high=1.21, options=options)
    mask = np.array([True, False, True, False, False, True])
    o1, i1 = vec.reset(options={"reset_mask": mask})
    o2, i2 = sync.reset(options={"reset_mask": mask.copy()})
    np.testing.assert_array_equal(o1, o2)
    _same_info(i1, i2, "masked reset")


def test_same_trajectories_when_a_truncation_falls_on_a_due_target():
    """SAME_STEP with truncation at 6 strides and targets held 3: the last stride of an
    episode draws its due target and then the reset draws its start, from the same
    generator, in that order."""
    vec, sync = _pair(5, autoreset_mode=AutoresetMode.SAME_STEP, max_episode_steps=6,
                      target_hold_strides=3)
    ends = _run_both(vec, sync, 40, seed=3, low=1.17, high=1.21)
    assert ends >= 5 * (40 // 6)


def test_step_needs_every_sub_environment_reset():
    env = SlipReturnMapVectorEnv(3)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.full((3, 1), 1.2))
    # a first reset cannot leave sub-environments without an apex
    with pytest.raises(ValueError, match="never reset"):
        env.reset(seed=0, options={"reset_mask": np.array([True, False, True])})
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.full((3, 1), 1.2))
    env.reset(seed=0)
    env.reset(options={"reset_mask": np.array([False, True, False])})
    env.step(np.full((3, 1), 1.2))
    assert all(isinstance(g, np.random.Generator) for g in env.np_random_generators)


def test_a_copy_draws_from_its_own_generators():
    """deepcopy and pickle: the copy goes on as the original would, and leaves the
    original's generators alone."""
    import pickle

    env = SlipReturnMapVectorEnv(4)
    env.reset(seed=1)
    space = env.single_action_space
    actions = np.random.default_rng(0).uniform(space.low, space.high, (30, 4, 1))
    for copy_of in (copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))):
        twin = copy_of(env)
        states = [g.bit_generator.state for g in env.np_random_generators]
        outs = [twin.step(a) for a in actions]
        assert [g.bit_generator.state for g in env.np_random_generators] == states
        for a, out in zip(actions, outs, strict=True):
            mine = env.step(a)
            for x, y in zip(mine[:4], out[:4], strict=True):
                np.testing.assert_array_equal(x, y)
        env.reset(seed=1)


def test_seeding_reproduces_and_differs():
    a = gym.make_vec(ENV, num_envs=3, vectorization_mode="vector_entry_point")
    b = gym.make_vec(ENV, num_envs=3, vectorization_mode="vector_entry_point")
    oa, _ = a.reset(seed=7)
    ob, _ = b.reset(seed=7)
    np.testing.assert_array_equal(oa, ob)
    assert len({tuple(row) for row in oa.tolist()}) == 3  # seeds 7, 8, 9
    oc, _ = b.reset(seed=8)
    np.testing.assert_array_equal(oc[0], oa[1])


def test_bad_actions_are_refused_by_name():
    env = gym.make_vec(ENV, num_envs=3, vectorization_mode="vector_entry_point")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.full((3, 1), 1.2))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="env 1"):
        env.step(np.array([[1.2], [np.nan], [1.2]]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.full((2, 1), 1.2))
    with pytest.raises(ValueError, match="render"):
        SlipReturnMapVectorEnv(2, render_mode="rgb_array")


@pytest.mark.parametrize("limit", [10, 1000])
def test_failure_penalty_counts_against_the_vector_limit(limit):
    """As the single env under a TimeLimit: a failure at the second stride forfeits
    limit - 1 strides (stride 1 ok at 74 deg from 3.0 m/s, stride 2 backward at 62 deg)."""
    env = gym.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point",
                       max_episode_steps=limit)
    env.reset(seed=0, options={"apex_speed": 3.0, "target_schedule": [3.0]})
    deg = np.pi / 180.0
    _, _, terminated, _, info = env.step(np.full((2, 1), 74 * deg, np.float32))
    assert not terminated.any() and list(info["status"]) == ["ok", "ok"]
    _, reward, terminated, _, info = env.step(np.array([[62 * deg], [74 * deg]], np.float32))
    assert info["status"][0] == "backward" and terminated[0] and not terminated[1]
    assert reward[0] == info["reward_failure"][0] == -(limit - 1)
    single = gym.make(ENV, max_episode_steps=limit)  # EpisodeHorizon from the registration
    single.reset(seed=0, options={"apex_speed": 3.0, "target_schedule": [3.0]})
    single.step(np.array([74 * deg], np.float32))
    assert single.step(np.array([62 * deg], np.float32))[1] == reward[0]
    unlimited = SlipReturnMapVectorEnv(1, max_episode_steps=None)
    assert unlimited._env.episode_horizon == SlipReturnMapVectorEnv(1)._env.episode_horizon


def test_the_kernel_scores_every_stride_with_score_stride():
    """Random batches with failed strides and strides at the limit: every
    sub-environment's reward terms, reward, termination and is_success are the single
    envs' score_stride of its status and tracking error, its strides so far and the
    vector limit (the horizon of its failure penalty)."""
    from slip_gym.envs.stride_task import score_stride

    n, limit, tol, penalty = 64, 4, 0.1, 0.7
    env = gym.make_vec(ENV, num_envs=n, vectorization_mode="vector_entry_point",
                       max_episode_steps=limit, speed_range=(2.5, 5.1), success_tolerance=tol,
                       failure_penalty=penalty)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    low, high = env.single_action_space.low, env.single_action_space.high
    strides, succeeded = np.zeros(n, int), np.ones(n, bool)
    seen = {"failed": 0, "failed last": 0, "success": 0, "no success": 0}
    for _ in range(30):
        _, reward, terminated, truncated, info = env.step(rng.uniform(low, high, (n, 1)))
        for i in np.flatnonzero(info.get("_status", np.zeros(n, bool))).tolist():
            ok = info["status"][i] == "ok"
            expected = score_stride(ok, float(info["tracking_error"][i]), int(strides[i]),
                                    limit, penalty, tol, bool(succeeded[i]))
            got = (info["reward_tracking"][i], info["reward_failure"][i], reward[i],
                   terminated[i], info["is_success"][i])
            assert got == expected, (i, strides[i], info["status"][i])
            seen["failed"] += not ok
            seen["failed last"] += not ok and strides[i] == limit - 1
            strides[i] += 1
            succeeded[i] = expected[4]
            if terminated[i] or truncated[i]:
                seen["success" if expected[4] else "no success"] += 1
        ended = terminated | truncated  # NEXT_STEP: reset at the next step
        strides[ended], succeeded[ended] = 0, True
    assert min(seen.values()) > 0, seen


def test_the_compiled_score_is_score_stride_to_the_bit():
    """The kernel's compiled copy against the Python function on random strides: failed
    ones (NaN error), errors at the tolerance, strides before the horizon, on its last
    stride and past it."""
    from slip_gym.envs.slip_return_map_v0_vector import _score_stride
    from slip_gym.envs.stride_task import score_stride

    rng = np.random.default_rng(7)
    for _ in range(2000):
        ok = bool(rng.random() < 0.7)
        tol = float(rng.choice([0.0, 0.02, rng.uniform(0, 0.2)]))
        error = float(rng.choice([tol, rng.uniform(0, 0.2)])) if ok else math.nan
        horizon = int(rng.integers(1, 12))
        args = (ok, error, int(rng.integers(0, horizon + 3)), horizon,
                float(rng.uniform(0, 2)), tol, bool(rng.random() < 0.8))
        a, b = _score_stride(*args), score_stride(*args)
        assert [np.float64(x).tobytes() for x in a[:3]] == [
            np.float64(x).tobytes() for x in b[:3]], args
        assert (bool(a[3]), bool(a[4])) == b[3:], args


def test_bad_arguments_are_refused_by_name():
    """The single env's rules: TypeError/ValueError naming the argument."""
    for kwargs, error, name in (({"num_envs": 0}, ValueError, "num_envs"),
                                ({"num_envs": True}, TypeError, "num_envs"),
                                ({"max_episode_steps": 0}, ValueError, "max_episode_steps"),
                                ({"failure_penalty": -1.0}, ValueError, "failure_penalty"),
                                ({"target_band": (1.0,)}, TypeError, "target_band"),
                                ({"autoreset_mode": "later"}, ValueError, "autoreset_mode")):
        with pytest.raises(error, match=name):
            SlipReturnMapVectorEnv(**{"num_envs": 2, **kwargs})
    env = SlipReturnMapVectorEnv(2)
    for kwargs, error, name in (({"seed": -1}, ValueError, "seed"),
                                ({"seed": "a"}, TypeError, "seed"),
                                ({"seed": [0, -3]}, ValueError, "seed"),
                                ({"options": {"speed": 4.0}}, ValueError, "speed"),
                                ({"options": [("apex_speed", 4.0)]}, TypeError, "options"),
                                ({"options": {"apex_speed": "4"}}, TypeError, "apex_speed"),
                                ({"options": {"apex_speed": 99.0}}, ValueError, "apex_speed"),
                                ({"options": {"target_schedule": []}}, ValueError,
                                 "target_schedule")):
        with pytest.raises(error, match=name):
            env.reset(**kwargs)
    env.reset(seed=0)
    with pytest.raises(TypeError, match="actions"):
        env.step([["a"], ["b"]])


def test_lane_kernels_are_the_scalar_functions_to_the_bit():
    """The strides integrated side by side in SIMD lanes (and their lift-offs located
    in lanes) give the scalar return map's speeds and statuses bit for bit, over the
    whole box of speeds and a wide band of angles (every status occurs); the batched
    target intervals are the single env's; the compiled draws from the sub-environments'
    generators are numpy's ``uniform`` (``draw_start``, ``draw_target``) and leave each
    generator in the state numpy's would."""
    from slip_gym.envs.slip_return_map_v0 import draw_start, draw_target, target_interval
    from slip_gym.envs.slip_return_map_v0_vector import (
        _draw_starts,
        _draw_targets,
        _strides,
    )
    from slip_gym.slip import dynamics as _dyn

    env = SlipReturnMapVectorEnv(2)
    args = env._args
    rng = np.random.default_rng(3)
    n = 20_000
    v = rng.uniform(0.0, env.slip_params.max_apex_speed, n)
    alpha = rng.uniform(0.6, 1.55, n)
    v_ref, code_ref = np.empty(n), np.empty(n, np.int64)
    _dyn.return_map_batch(v, alpha, *args, v_ref, code_ref)
    v_out, code_out = np.empty(n), np.empty(n, np.int64)
    _strides(v, alpha, *args, v_out, code_out)
    np.testing.assert_array_equal(code_out, code_ref)
    np.testing.assert_array_equal(v_out.view(np.int64), v_ref.view(np.int64))
    assert len(set(code_ref.tolist())) >= 4

    e = env._env
    speeds = rng.uniform(0.5, 6.0, 300)
    a, b, ok = env._intervals(speeds)
    for i, s in enumerate(speeds.tolist()):
        ref = target_interval(s, e._angle_lo, e._angle_hi, e.reachable_samples, e._args,
                              e.target_band)
        assert (a[i], b[i], bool(ok[i])) == ref, (s, ref)

    # band (4.9, 5.1): many start speeds cannot reach it, so draw_start retries
    n = 50
    env = SlipReturnMapVectorEnv(n, target_band=(4.9, 5.1))
    env.reset(seed=100)
    e = env._env
    ref = copy.deepcopy(env.np_random_generators)
    rows = np.arange(n)
    v0, a, b = np.empty(n), np.empty(n), np.empty(n)
    _draw_starts(rows, np.empty(0), env._next_double, env._states, e.config.speed_min,
                 e.config.speed_max, e._angle_lo, e._angle_hi, e.reachable_samples, *e._args,
                 *e.target_band, v0, a, b, np.empty(0), np.empty(0))
    speed_range = (e.config.speed_min, e.config.speed_max)
    retried = 0
    for i, rng in enumerate(ref):
        first = copy.deepcopy(rng).uniform(*speed_range)
        start, interval = draw_start(rng, speed_range, e._target_interval)
        assert (v0[i], a[i], b[i]) == (start, *interval[:2]), i
        retried += start != first
    assert retried >= 10
    a[::7] = b[::7]  # one-point intervals: no draw
    drawn = np.empty(n)
    _draw_targets(rows, a, b, env._next_double, env._states, drawn)
    assert drawn.tolist() == [draw_target(rng, (a[i], b[i], True)) for i, rng in enumerate(ref)]
    assert [g.random() for g in env.np_random_generators] == [g.random() for g in ref]
