"""Robot strides per second with N workers, measured in one run.

The PPO agents train on a humanoid env through SB3's ``SubprocVecEnv`` with ``slip-gym
train ppo --env ID --workers N``, or through Ray actors with ``--backend ray``; this
script measures what that buys: for each worker count, ``N`` copies of the env (as
``make_vec_env`` builds them for training: ``--backend subprocess``, each in its own
process, one worker in this process; ``--backend ray``, each in its own Ray actor
(:class:`~slip_gym.agents.ray_backend.RayVecEnv`), one worker too, on a local Ray
instance of as many CPUs as the most workers, or on the cluster of ``--address``) are
stepped together with the deadbeat agent's touchdown angles for ``--seconds`` of wall
time after a warm-up, and the strides that ended are counted (an episode that ends is
reset by the vector env, as in training). The ratio is against the first worker count
in the same run, on the same backend. On a machine whose load changes, repeat the counts
(``--workers 1 2 1 2``): they are measured interleaved, and the median of each count's
rows is printed too.

    python benchmarks/bench_humanoid_workers.py [--env slip_gym/HumanoidRun-v2]
        [--workers 1 2] [--seconds 60] [--backend subprocess|ray] [--address ADDR]
        [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

import slip_gym  # noqa: F401  (registers the environments)
from slip_gym import agents
from slip_gym.agents.ray_backend import RayVecEnv, connect, import_ray


def strides_per_second(env_id: str, workers: int, seconds: float, seed: int,
                       backend: str = "subprocess") -> dict:
    """Strides per wall-clock second of ``workers`` envs stepped together."""
    cls: type = SubprocVecEnv if workers > 1 else DummyVecEnv
    if backend == "ray":
        cls = RayVecEnv
    venv = make_vec_env(env_id, n_envs=workers, seed=seed, vec_env_cls=cls)
    probe = gym.make(env_id)
    agent = agents.make("deadbeat", env=probe)
    probe.close()
    obs = venv.reset()
    for _ in range(2):  # warm-up: the workers' first strides build their controllers
        obs, *_ = venv.step(agent.predict(obs)[0])
    strides, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        obs, *_ = venv.step(agent.predict(obs)[0])
        strides += workers
    wall = time.perf_counter() - t0
    venv.close()
    return {"backend": backend, "workers": workers, "strides": strides, "seconds": wall,
            "strides_per_second": strides / wall}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="slip_gym/HumanoidRun-v2", help="registered env id")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                        help="worker counts to measure, in this order (default: 1 2)")
    parser.add_argument("--seconds", type=float, default=60.0,
                        help="wall time stepped per worker count, after the warm-up")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first env")
    parser.add_argument("--backend", choices=("subprocess", "ray"), default="subprocess",
                        help="what steps the envs: local processes (SubprocVecEnv) or Ray "
                        "actors (RayVecEnv)")
    parser.add_argument("--address", default=None,
                        help="--backend ray: the cluster ('auto', 'host:port', "
                        "'ray://host:port'; default: a local Ray instance)")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = parser.parse_args(argv)
    if args.address is not None and args.backend != "ray":
        parser.error("--address is for --backend ray")
    owned = False
    if args.backend == "ray":
        owned = connect(args.address, num_cpus=max(args.workers))
    try:
        rows = [strides_per_second(args.env, n, args.seconds, args.seed, args.backend)
                for n in args.workers]
    finally:
        if owned:
            import_ray().shutdown()
    base = rows[0]["strides_per_second"]
    print(f"{args.env}, deadbeat, backend {args.backend}, {args.seconds:g} s of stepping per "
          "row:")
    for r in rows:
        r["ratio_to_first"] = r["strides_per_second"] / base
        print(f"  {r['workers']} worker(s): {r['strides']:5d} strides in {r['seconds']:.1f} s "
              f"= {r['strides_per_second']:.2f} strides/s, {r['ratio_to_first']:.2f} x "
              f"{rows[0]['workers']} worker(s)")
    medians = {n: float(np.median([r["strides_per_second"] for r in rows if r["workers"] == n]))
               for n in dict.fromkeys(args.workers)}
    if len(medians) < len(rows):  # a count measured more than once, interleaved
        first = medians[rows[0]["workers"]]
        print("  median of each count's rows: " + ", ".join(
            f"{n} worker(s) {m:.2f} strides/s ({m / first:.2f} x)" for n, m in medians.items()))
    if args.json is not None:
        args.json.write_text(json.dumps({"env": args.env, "backend": args.backend, "rows": rows,
                                         "median_strides_per_second": medians},
                                        indent=1) + "\n")
    return 0 if np.isfinite(base) else 1


if __name__ == "__main__":
    raise SystemExit(main())
