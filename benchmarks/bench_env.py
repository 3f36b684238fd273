"""SlipReturnMap-v0 steps per second through ``gymnasium.make`` (all default wrappers).

Two policies: a fixed 68-degree angle (episodes run long, so steps dominate) and
uniform random angles drawn in advance (episodes end after a few strides, so resets
count too). Reset latency is printed on its own.

    python benchmarks/bench_env.py [--steps N]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import gymnasium as gym
import numpy as np

import slip_gym  # noqa: F401  (registers the env)


def run(env: gym.Env, actions: np.ndarray) -> tuple[float, int]:
    env.reset(seed=0)
    resets = 0
    t0 = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
            resets += 1
    return len(actions) / (time.perf_counter() - t0), resets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=50_000, help="steps per run (default 50000)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per policy (default 3)")
    args = parser.parse_args()
    env = gym.make("slip_gym/SlipReturnMap-v0")
    env.reset(seed=0)
    fixed = np.full((args.steps, 1), math.radians(68), np.float32)
    rng = np.random.default_rng(0)
    low, high = env.action_space.low, env.action_space.high
    random = rng.uniform(low, high, (args.steps, 1)).astype(np.float32)
    for name, actions in (("fixed 68 deg", fixed), ("random angles", random)):
        rates, resets = zip(*(run(env, actions) for _ in range(args.repeats)), strict=True)
        print(f"{name}: {statistics.median(rates):,.0f} steps/s through gymnasium.make "
              f"({resets[0]} resets in {args.steps} steps)")
    t0 = time.perf_counter()
    for i in range(2000):
        env.reset(seed=i)
    print(f"reset: {(time.perf_counter() - t0) / 2000 * 1e6:.0f} us per call")


if __name__ == "__main__":
    main()
