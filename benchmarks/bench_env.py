"""SlipReturnMap-v0 steps per second: one env through ``gymnasium.make``, 64 envs in
Gymnasium's ``SyncVectorEnv`` and in the batched ``vector_entry_point`` env (one call of
the compiled return map per step), and PPO training wall time with SB3's
``DummyVecEnv`` against the batched env. With the default target schedule a new target
is drawn every 5 strides from the speeds 9 sampled angles reach, so a step costs about
1 + 9/5 strides of the return map in either vector env (the batched env integrates them
side by side in SIMD lanes, and makes the resets' draws in the same compiled call); a
third case holds each target for the whole episode to show the stepping alone.

Two policies: a fixed 68-degree angle (episodes run long, so steps dominate) and
uniform random angles drawn in advance (episodes end after a few strides, so resets
count too). Everything runs on one core (the process is pinned to its first allowed
CPU), the ratios are against the sync vector env measured in the same run.

    python benchmarks/bench_env.py [--steps N] [--num-envs 64] [--ppo-steps N] [--clock cpu]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import slip_gym  # noqa: F401  (registers the env)

ENV = "slip_gym/SlipReturnMap-v0"


#: the clock the rates are measured with (``--clock``)
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
clock = time.perf_counter


def run(env: gym.Env, actions: np.ndarray) -> tuple[float, int]:
    env.reset(seed=0)
    resets = 0
    t0 = clock()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
            resets += 1
    return len(actions) / (clock() - t0), resets


def run_vector(env, actions: np.ndarray) -> tuple[float, int]:
    """Env steps per second of a vector env (autoreset inside); ``actions`` (T, N, 1)."""
    env.reset(seed=0)
    ends = 0
    t0 = clock()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        ends += int(np.count_nonzero(terminated | truncated))
    return actions.shape[0] * actions.shape[1] / (clock() - t0), ends


def bench_vector(num_envs: int, steps: int, repeats: int) -> None:
    space = gym.make(ENV).action_space
    rng = np.random.default_rng(1)
    t = max(1, steps // num_envs)
    fixed = np.full((t, num_envs, 1), math.radians(68), np.float32)
    cases = {
        "fixed 68 deg": (fixed, {}),
        "random angles": (rng.uniform(space.low, space.high, (t, num_envs, 1)).astype(
            np.float32), {}),
        # a target drawn only at reset: no 9-stride reachable-range search every 5 strides
        "fixed 68 deg, targets held all episode": (fixed, {"target_hold_strides": 200}),
    }
    for name, (actions, kwargs) in cases.items():
        envs = {mode: gym.make_vec(ENV, num_envs=num_envs, vectorization_mode=mode, **kwargs)
                for mode in ("sync", "vector_entry_point")}
        for env in envs.values():
            run_vector(env, actions[: max(1, t // 10)])  # warm up (JIT, caches)
        # the two alternate, so that a change in the machine's load hits both alike
        runs = {mode: [] for mode in envs}
        for _ in range(repeats):
            for mode, env in envs.items():
                runs[mode].append(run_vector(env, actions)[0])
        rates = {mode: statistics.median(r) for mode, r in runs.items()}
        for env in envs.values():
            env.close()
        print(f"{name}, {num_envs} envs: SyncVectorEnv {rates['sync']:,.0f} steps/s, "
              f"vector_entry_point {rates['vector_entry_point']:,.0f} steps/s "
              f"({rates['vector_entry_point'] / rates['sync']:.1f}x)")


def bench_ppo(steps: int) -> None:
    """PPO training wall time, DummyVecEnv against the batched env; a short training of
    each first, so neither pays the imports and JIT warm-up."""
    import torch

    from slip_gym import agents

    def train(vec: str, n: int, tag: str):
        agent = agents.make("ppo", total_timesteps=n, vec_env=vec, eval_freq=10**9,
                            checkpoint_freq=10**9, eval_episodes=0, eval_pairs=50)
        with tempfile.TemporaryDirectory(prefix=f"bench_env_ppo_{vec}_{tag}_") as out:
            t0 = time.perf_counter()
            agent.train(out_dir=Path(out) / "ppo", progress=False)
            seconds = time.perf_counter() - t0
        return seconds, [p.detach().clone() for p in agent.model.policy.parameters()]

    for vec in ("dummy", "batched"):
        train(vec, 2048, "warmup")
    (t_dummy, w_dummy), (t_batched, w_batched) = (train(v, steps, "timed")
                                                  for v in ("dummy", "batched"))
    same = all(torch.equal(a, b) for a, b in zip(w_dummy, w_batched, strict=True))
    print(f"PPO (configs/agents/ppo.yaml, 8 envs), {steps} steps: DummyVecEnv "
          f"{t_dummy:.1f} s, batched {t_batched:.1f} s ({t_dummy / t_batched:.2f}x); "
          f"identical weights: {same}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=50_000,
                        help="env steps per run (default 50000)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per policy (default 3)")
    parser.add_argument("--num-envs", type=int, default=64,
                        help="sub-environments of the vector envs (default 64)")
    parser.add_argument("--ppo-steps", type=int, default=51_200,
                        help="PPO training steps per vec env kind (default 51200; 0: skip)")
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="wall",
                        help="wall: elapsed time (default); cpu: this process's CPU time, "
                             "the time the core ran it, for a machine others share (the "
                             "env steps only; PPO times are wall-clock)")
    args = parser.parse_args()
    global clock
    clock = CLOCKS[args.clock]
    print(f"rates per second of {args.clock} time")
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        os.environ.setdefault("OMP_NUM_THREADS", "1")
    env = gym.make(ENV)
    env.reset(seed=0)
    fixed = np.full((args.steps, 1), math.radians(68), np.float32)
    rng = np.random.default_rng(0)
    low, high = env.action_space.low, env.action_space.high
    random = rng.uniform(low, high, (args.steps, 1)).astype(np.float32)
    for name, actions in (("fixed 68 deg", fixed), ("random angles", random)):
        rates, resets = zip(*(run(env, actions) for _ in range(args.repeats)), strict=True)
        print(f"{name}: {statistics.median(rates):,.0f} steps/s through gymnasium.make "
              f"({resets[0]} resets in {args.steps} steps)")
    t0 = clock()
    for i in range(2000):
        env.reset(seed=i)
    print(f"reset: {(clock() - t0) / 2000 * 1e6:.0f} us per call")
    bench_vector(args.num_envs, 4 * args.steps, args.repeats)
    if args.ppo_steps > 0:
        bench_ppo(args.ppo_steps)


if __name__ == "__main__":
    main()
