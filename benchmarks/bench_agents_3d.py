"""The steering agents on held-out reachable targets of the spatial SLIP, in one run.

Each agent's action for 20 000 held-out reachable targets ``(v0, v*, dtheta*)`` of a
SLIP set (``--params``, default ``human``; ``g1_steer`` for the G1 steering;
:mod:`slip_gym.agents.evaluation`) is simulated with the exact spatial map. The agents
are built with the configs the set names (``agent_configs`` in ``configs/slip/``, else
``configs/agents/<agent>.yaml``). Printed per agent: speed errors (relative) and heading
errors (deg), failures, the single-call latency of ``touchdown_action(v, v*, dtheta*)``
and the stored numbers; for ``deadbeat_3d`` the largest residuals in m/s and rad. Then
each agent drives ``SlipReturnMap3D-v0`` on the set (``--episodes``; targets drawn by the
env within the agents' ``heading_max``), with the per-stride errors printed. The
scaling part compares the table with the network at equal stored numbers and builds the
table at the planar table's resolution (46 points per axis) to show what it costs and
buys. Targets: deadbeat residuals <= 1e-9 (m/s and rad); inverse_net_3d median speed
error <= 0.3 % and median heading error <= 0.1 deg.

    python benchmarks/bench_agents_3d.py [--params SET] [--net DIR] [--ppo DIR]
        [--episodes N] [--no-full-table]

Without ``--net`` the network is trained here (dataset and training timed). Without
``--ppo`` PPO is skipped (``slip-gym train ppo_3d --params SET --out DIR``). A saved
agent of another set is refused.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import slip_gym  # noqa: F401  (registers the environments)
from slip_gym import agents, return_map_3d
from slip_gym.agents.builder import build_agent
from slip_gym.agents.evaluation import agent_steering_stats, mean_query_seconds, reachable_targets


def _line(name: str, stats: dict[str, float], latency: float, stored: int) -> str:
    deg = math.degrees
    return (f"{name:>16}: speed median {100 * stats['speed_median']:.4f} % p95 "
            f"{100 * stats['speed_p95']:.4f} %; heading median {deg(stats['heading_median']):.4f}"
            f" deg p95 {deg(stats['heading_p95']):.4f} deg; failures "
            f"{100 * stats['failure_rate']:.3f} %; {latency * 1e6:.2f} us/call; "
            f"{stored} numbers")


def env_errors(agent: Any, params_name: str, episodes: int, seed: int) -> dict[str, float]:
    """Per-stride errors of ``agent`` driving ``SlipReturnMap3D-v0`` on the set for
    ``episodes`` episodes (targets drawn by the env, held 5 strides, turns limited to the
    agent's ``heading_max``): relative speed and absolute heading errors [rad] (median,
    p95) of the strides and the fraction of episodes a failed stride ended."""
    env = gym.make("slip_gym/SlipReturnMap3D-v0", params=params_name, target_hold_strides=5,
                   target_heading_max=agent.config.heading_max)
    agent.check_env(env)
    speed, heading, failed = [], [], 0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        done = False
        while not done:
            action, _ = agent.predict(obs, deterministic=True)
            obs, _r, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            if info["status"] == "ok":
                speed.append(abs(info["speed_error"]) / info["target_speed"])
                heading.append(abs(info["heading_error"]))
            failed += int(terminated)
    env.close()
    s, h = np.asarray(speed), np.asarray(heading)
    return {"strides": float(s.size), "speed_median": float(np.median(s)),
            "speed_p95": float(np.quantile(s, 0.95)), "heading_median": float(np.median(h)),
            "heading_p95": float(np.quantile(h, 0.95)), "failed_episodes": failed / episodes}


def run(args: argparse.Namespace) -> dict[str, Any]:
    results: dict[str, Any] = {}
    deadbeat = build_agent("deadbeat_3d", None, args.params)
    c = deadbeat.config
    targets = reachable_targets(deadbeat.params, args.targets, c.speed_min, c.speed_max,
                                c.angle_min, c.angle_max, c.azimuth_max, c.heading_max,
                                seed=args.seed)
    v, t, d = targets
    print(f"{len(v)} held-out reachable targets: v0 in [{c.speed_min}, {c.speed_max}] m/s, "
          f"|dtheta*| <= {math.degrees(c.heading_max):g} deg, actions in "
          f"{math.degrees(c.angle_min):g}-{math.degrees(c.angle_max):g} deg x "
          f"+-{math.degrees(c.azimuth_max):g} deg")

    t0 = time.perf_counter()
    res = deadbeat.solve(v, t, d)
    solve_s = time.perf_counter() - t0
    v1, d1, s1 = return_map_3d(v, res.angle, res.azimuth, deadbeat.params)
    ok = s1 == "ok"
    worst_v = float(np.max(np.abs(v1[ok] - t[ok]))) if ok.any() else math.nan
    worst_d = float(np.max(np.abs(d1[ok] - d[ok]))) if ok.any() else math.nan
    verdict = "met" if ok.all() and worst_v <= 1e-9 and worst_d <= 1e-9 else "NOT met"
    print(f"deadbeat_3d: {res.reachable.mean():.2%} reached, simulated residuals max "
          f"{worst_v:.2e} m/s and {worst_d:.2e} rad (target <= 1e-9: {verdict}); "
          f"{1e6 * solve_s / len(v):.0f} us per solve in batch")
    results["deadbeat_3d_residuals"] = {"speed": worst_v, "heading": worst_d,
                                        "reached": float(res.reachable.mean())}

    built: dict[str, Any] = {"deadbeat_3d": deadbeat}
    for name in ("lookup_table_3d", "raibert_3d"):
        t0 = time.perf_counter()
        built[name] = build_agent(name, None, args.params)
        print(f"{name}: built in {time.perf_counter() - t0:.1f} s")
    if args.net:
        built["inverse_net_3d"] = agents.load(args.net, deadbeat.params)
    else:
        net = build_agent("inverse_net_3d", None, args.params)
        t0 = time.perf_counter()
        summary = net.train(progress=not args.quiet)
        print(f"inverse_net_3d: dataset and training {time.perf_counter() - t0:.1f} s "
              f"({summary['epochs']} epochs, {summary['n_train']} samples)")
        built["inverse_net_3d"] = net
    if args.ppo:
        built["ppo_3d"] = agents.load(args.ppo, deadbeat.params)

    for name, agent in built.items():
        stats = agent_steering_stats(agent, v, t, d).as_dict()
        n_lat = 300 if name == "deadbeat_3d" else 2000
        latency = mean_query_seconds(agent.touchdown_action, v, t, d, max_queries=n_lat)
        stored = agent.stored_numbers
        print(_line(name, stats, latency, stored))
        results[name] = {**stats, "latency_s": latency, "stored_numbers": stored}
    if args.episodes:
        print(f"on SlipReturnMap3D-v0 ({args.params}): {args.episodes} episodes of 200 strides, "
              f"targets drawn by the env with |dtheta*| <= {math.degrees(c.heading_max):g} deg, "
              "held 5 strides")
    for name, agent in built.items() if args.episodes else ():
        on_env = env_errors(agent, args.params, args.episodes, args.seed)
        print(f"{name:>16}: speed median {100 * on_env['speed_median']:.4f} % p95 "
              f"{100 * on_env['speed_p95']:.4f} %; heading median "
              f"{math.degrees(on_env['heading_median']):.4f} deg p95 "
              f"{math.degrees(on_env['heading_p95']):.4f} deg; "
              f"{100 * on_env['failed_episodes']:.1f} % of episodes ended by a failed stride")
        results[name]["env"] = on_env
    net_stats = results["inverse_net_3d"]
    ok_net = net_stats["speed_median"] <= 0.003 and math.degrees(net_stats["heading_median"]) <= 0.1
    print(f"inverse_net_3d targets (median speed <= 0.3 %, heading <= 0.1 deg): "
          f"{'met' if ok_net else 'NOT met'}")

    table, net = results["lookup_table_3d"], results["inverse_net_3d"]
    print(f"scaling at equal stored numbers: table {table['stored_numbers']} numbers, median "
          f"{100 * table['speed_median']:.4f} % / {math.degrees(table['heading_median']):.4f} "
          f"deg; network {net['stored_numbers']} numbers, median "
          f"{100 * net['speed_median']:.4f} % / {math.degrees(net['heading_median']):.4f} deg")
    if args.full_table:
        t0 = time.perf_counter()
        full = agents.make("lookup_table_3d", deadbeat.params, **{
            **{k: getattr(c, k) for k in ("angle_min", "angle_max", "speed_min",
                                          "speed_max", "azimuth_max", "heading_max")},
            "n_speed": 46, "n_target": 46, "n_heading": 46})
        seconds = time.perf_counter() - t0
        stats = agent_steering_stats(full, v, t, d).as_dict()
        print(f"46-point table: {full.stored_numbers} numbers (2 x 46^3), built in {seconds:.0f} s"
              f", median {100 * stats['speed_median']:.4f} % / "
              f"{math.degrees(stats['heading_median']):.4f} deg, p95 "
              f"{100 * stats['speed_p95']:.4f} % / {math.degrees(stats['heading_p95']):.4f} deg")
        results["lookup_table_3d_46"] = {**stats, "stored_numbers": full.stored_numbers,
                                         "build_seconds": seconds}
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="human",
                        help="SLIP set in configs/slip/ (default human; g1_steer: the G1)")
    parser.add_argument("--targets", type=int, default=20_000,
                        help="held-out reachable targets (default 20000)")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the held-out targets")
    parser.add_argument("--net", default=None, help="saved inverse_net_3d (default: train one)")
    parser.add_argument("--ppo", default=None, help="saved ppo_3d (default: skip PPO)")
    parser.add_argument("--episodes", type=int, default=20,
                        help="episodes on SlipReturnMap3D-v0 per agent (default 20; 0: none)")
    parser.add_argument("--no-full-table", dest="full_table", action="store_false",
                        help="skip building the 46 x 46 x 46 table")
    parser.add_argument("--json", default=None, help="also write the figures to this file")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args()
    results = run(args)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
