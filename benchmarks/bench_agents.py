"""Every figure of the foot-placement agents, measured in one run.

Each agent's angle on held-out feasible (v0, target) pairs of the ``human`` SLIP is
simulated with the exact return map (:mod:`agents.evaluation`); latencies are of single
scalar ``touchdown_angle(v, t)`` calls, all measured in this run on this machine.

    PYTHONPATH=. python benchmarks/bench_agents.py [--net DIR] [--ppo DIR] [--json FILE]

Without ``--net`` the network is trained here from scratch (dataset generation plus
training, timed: target <= 2 min on 2 cores). Without ``--ppo`` PPO is skipped (train
it with ``slip-gym train ppo --out DIR``: about 5 minutes).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from slip_gym import agents
from slip_gym.agents.builder import build_agent
from slip_gym.agents.deadbeat import REACHED
from slip_gym.agents.evaluation import (
    agent_stats,
    feasible_pairs,
    mean_query_seconds,
)
from slip_gym.slip import return_map_codes


def _fmt(stats: dict[str, float]) -> str:
    return (f"median {100 * stats['median']:.4f} %, p95 {100 * stats['p95']:.4f} %, "
            f"failures {100 * stats['failure_rate']:.3f} %")


def run(args: argparse.Namespace) -> dict[str, Any]:
    results: dict[str, Any] = {}
    deadbeat = build_agent("deadbeat", None, "human")
    c = deadbeat.config
    t0 = time.perf_counter()
    v0, target, _ = feasible_pairs(deadbeat.params, args.pairs, c.speed_min, c.speed_max,
                                   c.angle_min, c.angle_max, seed=args.seed)
    print(f"held-out: {args.pairs} feasible pairs of human over [{c.speed_min}, "
          f"{c.speed_max}]^2 m/s, angles [{math.degrees(c.angle_min):g}, "
          f"{math.degrees(c.angle_max):g}] deg "
          f"(seed {args.seed}, {time.perf_counter() - t0:.1f} s)")
    lat_v, lat_t = v0[: args.latency_queries], target[: args.latency_queries]

    # deadbeat: residual on every reachable pair, by simulating its angle.
    res = deadbeat.solve(v0, target)
    v1, _ = return_map_codes(v0, res.angle, deadbeat.params)
    reached = res.outcome == REACHED
    resid = np.abs(v1 - target)
    lat_db = mean_query_seconds(deadbeat.touchdown_angle, lat_v, lat_t, repeats=3)
    results["deadbeat"] = {
        "max_residual_m_s": float(resid[reached].max()),
        "reached_fraction": float(reached.mean()),
        "latency_us": 1e6 * lat_db,
        **agent_stats(deadbeat, v0, target).as_dict(),
    }
    print(f"deadbeat:     max residual {resid[reached].max():.2e} m/s on "
          f"{reached.sum()}/{reached.size} pairs (target <= 1e-6); "
          f"{1e6 * lat_db:.1f} us/query (target <= 1000)")

    # inverse_net
    if args.net:
        net = agents.load(args.net, params=deadbeat.params)
        train_s = net.info.get("training", {}).get("seconds", math.nan)
        data_s = net.info.get("dataset", {}).get("seconds", math.nan)
        where = f"loaded {args.net}"
    else:
        net = build_agent("inverse_net", None, "human")
        t1 = time.perf_counter()
        net.train(progress=not args.quiet)
        total = time.perf_counter() - t1
        train_s = net.info["training"]["seconds"]
        data_s = net.info["dataset"]["seconds"]
        where = f"trained here: dataset {data_s:.1f} s + training {train_s:.1f} s = {total:.1f} s"
    net_stats = agent_stats(net, v0, target).as_dict()
    lat_net = mean_query_seconds(net.touchdown_angle, lat_v, lat_t)
    results["inverse_net"] = {
        **net_stats, "latency_us": 1e6 * lat_net, "speedup_vs_deadbeat": lat_db / lat_net,
        "stored_numbers": net.n_parameters, "train_seconds": train_s,
        "dataset_seconds": data_s, "epochs": net.info.get("training", {}).get("epochs"),
    }
    print(f"inverse_net:  {_fmt(net_stats)} (targets 0.5 %, 2 %); {1e6 * lat_net:.2f} us/query "
          f"(target <= 10), {lat_db / lat_net:.0f}x faster than deadbeat (target >= 100); "
          f"{net.n_parameters} numbers; {where}")

    # lookup_table at the network's budget, both interpolations.
    for interp in ("bilinear", "nearest"):
        table = build_agent("lookup_table", None, "human")
        if interp != table.config.interpolation:
            table = agents.make("lookup_table", params=table.params,
                                **{**table.config.as_dict(), "interpolation": interp})
        st = agent_stats(table, v0, target).as_dict()
        lat = mean_query_seconds(table.touchdown_angle, lat_v, lat_t)
        results[f"lookup_table_{interp}"] = {**st, "latency_us": 1e6 * lat,
                                             "stored_numbers": table.stored_numbers}
        print(f"lookup_table ({interp}, {table.config.n_speed}x{table.config.n_target} = "
              f"{table.stored_numbers} numbers): {_fmt(st)}; {1e6 * lat:.2f} us/query "
              f"(target <= 5)")

    # raibert
    raibert = build_agent("raibert", None, "human")
    st = agent_stats(raibert, v0, target).as_dict()
    lat = mean_query_seconds(raibert.touchdown_angle, lat_v, lat_t)
    results["raibert"] = {**st, "latency_us": 1e6 * lat, "gain_s": raibert.config.gain,
                          "stance_time_s": raibert.stance_time}
    print(f"raibert (gain {raibert.config.gain} s, T_s {raibert.stance_time:.4f} s): "
          f"{_fmt(st)}; {1e6 * lat:.2f} us/query (no target: the classic baseline)")

    # ppo
    if args.ppo:
        ppo = agents.load(args.ppo, params=deadbeat.params)
        st = agent_stats(ppo, v0, target).as_dict()
        lat = mean_query_seconds(ppo.touchdown_angle, lat_v[:200], lat_t[:200])
        steps = ppo.info.get("training", {}).get("timesteps")
        results["ppo"] = {**st, "latency_us": 1e6 * lat, "timesteps": steps}
        print(f"ppo ({steps} env steps): {_fmt(st)} (target median <= 2 %); "
              f"{1e6 * lat:.1f} us/query")
        curve = ppo.info.get("training", {}).get("evaluations", [])
        if curve:
            print("  learning curve (held-out median): " + ", ".join(
                f"{int(r['timesteps'])}: {100 * r['median']:.2f} %" for r in curve))
    else:
        print("ppo: skipped (pass --ppo DIR of an agent from `slip-gym train ppo`)")

    if not args.skip_dataset:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_dataset import bench_dataset

        r = bench_dataset(1_000_000, 2, progress=not args.quiet)
        results["dataset"] = {k: r[k] for k in ("n_valid", "seconds", "workers", "simulated")}
        print(f"dataset: {r['n_valid']} valid samples in {r['seconds']:.1f} s on 2 threads "
              f"(target <= 60 s)")
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--net", default=None, help="saved inverse_net (default: train here)")
    parser.add_argument("--ppo", default=None, help="saved ppo agent (default: skip)")
    parser.add_argument("--pairs", type=int, default=20_000, help="held-out pairs")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the held-out pairs")
    parser.add_argument("--latency-queries", type=int, default=500)
    parser.add_argument("--skip-dataset", action="store_true", help="skip the 1M-sample run")
    parser.add_argument("--json", default=None, help="also write the figures here")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args()
    results = run(args)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
