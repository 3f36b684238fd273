"""Wall-clock and CPU time of ``reset`` on the humanoid envs: the first reset of a new env
and the ones after it.

For each version the env is made with ``gymnasium.make`` (its construction timed too),
then reset ``--resets`` times with the same seed, each reset followed by ``--strides``
strides at the middle of the action bounds (fewer if one fails), so that every reset
after the first starts from an episode that ran. CPU time is the process's
(``time.process_time``: all its threads), wall time ``time.perf_counter``.

    python benchmarks/bench_humanoid_reset.py [--versions v0 v1 v2] [--resets 3] [--strides 2]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import slip_gym  # noqa: F401  (registers the envs)


def timed(fn, *args, **kwargs) -> tuple[object, float, float]:
    """``fn(*args, **kwargs)``, its wall and CPU time [s]."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - wall, time.process_time() - cpu


def bench(version: str, resets: int, strides: int) -> list[tuple[str, float, float]]:
    """``(what, wall [s], cpu [s])`` rows of one version."""
    env, wall, cpu = timed(gym.make, f"slip_gym/HumanoidRun-{version}")
    rows = [("make", wall, cpu)]
    low, high = env.action_space.low, env.action_space.high
    action = (0.5 * (low + high)).astype(np.float32)
    try:
        for k in range(resets):
            _, wall, cpu = timed(env.reset, seed=0)
            rows.append((f"reset {k + 1}", wall, cpu))
            for _ in range(strides):
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    break
    finally:
        env.close()
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--versions", nargs="+", default=["v0", "v1", "v2"],
                        choices=["v0", "v1", "v2"])
    parser.add_argument("--resets", type=int, default=3, help="resets per env (>= 1)")
    parser.add_argument("--strides", type=int, default=2,
                        help="strides stepped after each reset (>= 0)")
    args = parser.parse_args(argv)
    if args.resets < 1:
        parser.error(f"--resets must be >= 1, got {args.resets}")
    if args.strides < 0:
        parser.error(f"--strides must be >= 0, got {args.strides}")
    print(f"{'env':<18} {'':<9} {'wall [s]':>9} {'cpu [s]':>9}")
    for version in args.versions:
        for what, wall, cpu in bench(version, args.resets, args.strides):
            print(f"HumanoidRun-{version:<6} {what:<9} {wall:9.3f} {cpu:9.3f}")


if __name__ == "__main__":
    main()
