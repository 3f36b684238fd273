"""The G1 turning while it runs, on HumanoidSteer-v0, as a user gets it.

Four measurements, printed as tables (and written with ``--json``):

1. **90 deg turns** at ``--turn-speed`` (default 1.0 m/s): 5 strides straight, a turn of
   +90 deg, 5 strides straight, a turn of -90 deg, 5 strides straight. The commanded
   heading ramps by ``--turn-rate`` degrees a stride towards each turn's goal; each
   stride's target heading change is what brings the robot's heading to the next ramp
   value (``env.unwrapped.set_target``), at most ``--max-turn`` degrees. Per turn: the
   strides until the robot's heading is within 5 deg of the goal, its mean yaw rate over
   the ramp's strides, and the heading error 3 strides after the ramp ends. Seeds vary
   the start heading (uniform) and speed (+-5 %).
2. **Default episodes**: ``gymnasium.make("slip_gym/HumanoidSteer-v0")``,
   ``reset(seed=s)`` without options (start speed and (speed, heading change) targets
   drawn by the env), ``--strides`` strides, for each agent: falls, the mean speed error
   and the median heading error per stride at least ``--settle`` strides after a target
   change, the shortest flight of a completed stride, the template-to-robot gap of the
   heading change (median of |robot - template|), the peak torque ratio, the largest
   stance-sole yaw moment over what the sole's corner friction gives, the real-time
   factor (simulated time over the episode's CPU time, one process per episode).
3. **Lateral pushes** of ``--push`` N s to the left and right at ``--turn-speed`` while
   turning ``--push-turn`` deg a stride, at stride 5 and 0, 0.08, 0.16 and 0.24 s after
   its apex (deadbeat_3d places the strides); an episode counts when it runs
   ``--push-strides`` strides without a fall.
4. **Per-tick CPU split** over the default episodes.

    MUJOCO_GL=egl python benchmarks/bench_humanoid_steer.py --agents-dir artifacts/g1_steer \\
        --workers 2 --json results/humanoid_steer.json --plot results/steer_gap.png

Agents: deadbeat_3d, lookup_table_3d and raibert_3d are built for the env's template
when ``--agents-dir`` lacks them; inverse_net_3d and ppo_3d must be trained first
(``slip-gym train inverse_net_3d --params g1_steer --out artifacts/g1_steer/inverse_net_3d``,
the same for ppo_3d).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import numpy as np
from bench_humanoid_robust import run_jobs

from slip_gym.slip.return_map_3d import wrap_angle

ENV_ID = "slip_gym/HumanoidSteer-v0"
BUILT = ("deadbeat_3d", "lookup_table_3d", "raibert_3d")
PUSH_TIMES = (0.0, 0.08, 0.16, 0.24)


def _agent(name: str, agents_dir: Path | None, env):
    from slip_gym import agents

    if agents_dir is not None and (agents_dir / name / "agent.json").is_file():
        return agents.load(agents_dir / name, env=env)
    return agents.make(name, env=env)


def _row(info: dict) -> dict:
    keep = ("status", "next_apex_speed", "target_speed", "target_heading_change",
            "heading_change", "heading_change_prediction", "heading", "stride_time",
            "flight_time", "peak_torque_ratio", "qp_failures", "speed_error",
            "heading_error", "peak_yaw_moment_ratio")
    out = {k: info[k] for k in keep}
    out["apex_position"] = [float(x) for x in info["apex_position"]]
    out["foot_position"] = [float(x) for x in info["foot_position"]]
    return out


def episode(job: dict) -> dict:
    """One episode (``job["kind"]``: ``default``, ``turn`` or ``push``)."""
    import gymnasium as gym

    import slip_gym  # noqa: F401

    kind = job["kind"]
    env = gym.make(ENV_ID, max_episode_steps=job["strides"])
    u = env.unwrapped
    agent = _agent(job["agent"], job["agents_dir"], env)
    options = dict(job.get("options") or {})
    if kind == "turn":
        rng = np.random.default_rng(job["seed"])
        options = {"heading": float(rng.uniform(-math.pi, math.pi)),
                   "apex_speed": job["speed"] * float(rng.uniform(0.95, 1.05)),
                   "target_schedule": [(job["speed"], 0.0)]}
    obs, info = env.reset(seed=job["seed"], options=options or None)
    rows = []
    plan = _turn_plan(job, info["heading"]) if kind == "turn" else None
    cpu0 = time.process_time()
    for k in range(job["strides"]):
        if plan is not None:
            rate = math.radians(job["max_turn"])
            want = min(max(float(wrap_angle(plan[k + 1] - u._heading)), -rate), rate)
            obs = u.set_target(job["speed"], want)
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        rows.append(_row(info))
        if terminated or truncated:
            break
    cpu = time.process_time() - cpu0
    runner = u.runner
    out = {"agent": job["agent"], "kind": kind, "seed": job["seed"], "rows": rows,
           "sim_time": runner.t, "cpu_time": cpu, "cpu_split": dict(runner.cpu_time),
           "fell": any(r["status"] != "ok" for r in rows),
           "strides": sum(r["status"] == "ok" for r in rows)}
    if plan is not None:
        out["plan"] = plan
    for key in ("direction", "time"):
        if key in job:
            out[key] = job[key]
    env.close()
    return out


def _turn_plan(job: dict, h0: float) -> list[float]:
    """The commanded heading at each apex: ``straight`` strides at ``h0``, a ramp of
    ``turn_rate`` deg a stride to ``h0 + 90 deg``, ``straight`` strides, a ramp back to
    ``h0``, ``straight`` strides (and held to the end)."""
    rate, straight = math.radians(job["turn_rate"]), job["straight"]
    plan = [h0] * (straight + 1)
    for goal in (h0 + math.pi / 2, h0):
        h = plan[-1]
        while abs(goal - h) > 1e-9:
            h += min(max(goal - h, -rate), rate)
            plan.append(h)
        plan += [goal] * straight
    return plan + [plan[-1]] * (job["strides"] + 2 - len(plan))


def turn_figures(result: dict, job: dict) -> list[dict]:
    """Per turn of a turn episode: strides until within 5 deg, mean yaw rate over the
    ramp, the heading error 3 strides after the ramp ends."""
    rows, plan = result["rows"], result["plan"]
    headings = [None] + [r["heading"] for r in rows]  # after stride k: headings[k + 1]
    out = []
    straight = job["straight"]
    start = straight
    ramp = math.ceil(90.0 / job["turn_rate"] - 1e-9)
    for goal_index in range(2):
        end = start + ramp  # apex index where the ramp reaches the goal
        goal = plan[end]
        within = None
        for k in range(start, len(rows)):
            if rows[k]["status"] != "ok":
                break
            if abs(float(wrap_angle(headings[k + 1] - goal))) <= math.radians(5.0):
                within = k + 1 - start
                break
        turned = [r for r in rows[start:end] if r["status"] == "ok"]
        rate = (abs(sum(r["heading_change"] for r in turned))
                / max(sum(r["stride_time"] for r in turned), 1e-9)) if turned else math.nan
        check = end + 3
        err = (math.degrees(float(wrap_angle(headings[check] - goal)))
               if check < len(headings) and rows[check - 1]["status"] == "ok" else math.nan)
        out.append({"turn": goal_index, "strides_to_5deg": within, "yaw_rate": rate,
                    "error_3_after_deg": err, "ramp_strides": ramp})
        start = end + straight
    return out


def _after_change(rows: list[dict], settle: int) -> list[bool]:
    keep, since, last = [], settle, None
    for r in rows:
        target = (r["target_speed"], r["target_heading_change"])
        since = 0 if target != last else since + 1
        last = target
        keep.append(since >= settle and r["status"] == "ok")
    return keep


def default_summary(results: list[dict], settle: int) -> dict:
    speed, heading, gap, flights, torque, sim, cpu, qp = [], [], [], [], [], 0.0, 0.0, 0
    yaw = []
    for res in results:
        rows = res["rows"]
        for r, keep in zip(rows, _after_change(rows, settle), strict=True):
            if keep:
                speed.append(abs(r["speed_error"]) / r["target_speed"])
                heading.append(abs(math.degrees(r["heading_error"])))
        ok = [r for r in rows if r["status"] == "ok"]
        gap += [abs(math.degrees(r["heading_change"] - r["heading_change_prediction"]))
                for r in ok if math.isfinite(r["heading_change_prediction"])]
        flights += [r["flight_time"] for r in ok]
        torque += [r["peak_torque_ratio"] for r in rows]
        yaw += [r["peak_yaw_moment_ratio"] for r in ok
                if math.isfinite(r["peak_yaw_moment_ratio"])]
        qp += sum(r["qp_failures"] for r in rows)
        sim += res["sim_time"]
        cpu += res["cpu_time"]
    return {
        "episodes": len(results), "falls": sum(r["fell"] for r in results),
        "strides": sum(r["strides"] for r in results),
        "end_statuses": sorted({r["rows"][-1]["status"] for r in results if r["fell"]}),
        "speed_error_mean_pct": 100.0 * float(np.mean(speed)) if speed else math.nan,
        "heading_error_median_deg": float(np.median(heading)) if heading else math.nan,
        "heading_error_p90_deg": float(np.percentile(heading, 90)) if heading else math.nan,
        "gap_median_deg": float(np.median(gap)) if gap else math.nan,
        "gap_p90_deg": float(np.percentile(gap, 90)) if gap else math.nan,
        "flight_min_s": float(min(flights)) if flights else math.nan,
        "peak_torque_ratio": float(max(torque)) if torque else math.nan,
        "yaw_moment_ratio_max": float(max(yaw)) if yaw else math.nan,
        "yaw_moment_ratio_p99": float(np.percentile(yaw, 99)) if yaw else math.nan,
        "qp_failures": int(qp), "rtf_cpu": sim / cpu if cpu > 0 else math.nan,
    }


def plot_gap(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, hx) = plt.subplots(1, 2, figsize=(10, 4.2))
    agents = sorted({r["agent"] for r in results})
    lim, outside = 15.0, 0
    for a in agents:
        pairs = [(math.degrees(r["heading_change_prediction"]),
                  math.degrees(r["heading_change"]))
                 for res in results if res["agent"] == a for r in res["rows"]
                 if r["status"] == "ok" and math.isfinite(r["heading_change_prediction"])]
        if not pairs:
            continue
        x, y = np.array(pairs).T
        outside += int(np.sum((np.abs(x) > lim) | (np.abs(y) > lim)))
        ax.plot(x, y, ".", ms=3, alpha=0.5, label=a)
        hx.hist(y - x, bins=np.linspace(-4, 4, 41), histtype="step", label=a)
    ax.plot((-lim, lim), (-lim, lim), "k--", lw=0.8, label="robot = template")
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim),
           xlabel="template's heading change [deg/stride]",
           ylabel="robot's heading change [deg/stride]",
           title=f"heading change per stride ({outside} strides beyond +-{lim:g} deg)")
    ax.legend(fontsize=7)
    hx.set(xlabel="robot - template [deg/stride]", ylabel="strides",
           title="template-to-robot gap")
    hx.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--agents", nargs="+",
                        default=["deadbeat_3d", "inverse_net_3d", "lookup_table_3d", "ppo_3d",
                                 "raibert_3d"],
                        help="agents of the default episodes (folders of --agents-dir; "
                        f"{', '.join(BUILT)} are built when missing)")
    parser.add_argument("--turn-agents", nargs="+", default=["deadbeat_3d", "inverse_net_3d"],
                        help="agents of the 90 deg turns")
    parser.add_argument("--agents-dir", type=Path, default=None,
                        help="folder of saved agents for the env's template, one sub-folder "
                        "each")
    parser.add_argument("--seeds", type=int, default=20, help="default episodes per agent")
    parser.add_argument("--turn-seeds", type=int, default=10, help="turn episodes per agent")
    parser.add_argument("--push-seeds", type=int, default=2,
                        help="push episodes per direction and time (seeds vary the start "
                        "heading)")
    parser.add_argument("--seed0", type=int, default=100, help="first seed")
    parser.add_argument("--strides", type=int, default=60, help="strides per default episode")
    parser.add_argument("--settle", type=int, default=2,
                        help="strides after a target change left out of the errors")
    parser.add_argument("--turn-speed", type=float, default=1.0, help="speed of the turns [m/s]")
    parser.add_argument("--turn-rate", type=float, default=10.0,
                        help="the commanded heading's ramp [deg a stride]")
    parser.add_argument("--max-turn", type=float, default=12.0,
                        help="largest target heading change of a stride [deg]")
    parser.add_argument("--straight", type=int, default=5,
                        help="straight strides before, between and after the turns")
    parser.add_argument("--push", type=float, default=10.0, help="lateral push impulse [N s]")
    parser.add_argument("--push-turn", type=float, default=6.0,
                        help="heading change a stride while pushed [deg]")
    parser.add_argument("--push-strides", type=int, default=15,
                        help="strides a push episode must run without a fall")
    parser.add_argument("--skip", nargs="*", default=[], choices=["turns", "default", "pushes"],
                        help="measurements to leave out")
    parser.add_argument("--workers", type=int, default=1, help="parallel episode processes")
    parser.add_argument("--json", type=Path, default=None, help="write all figures here")
    parser.add_argument("--plot", type=Path, default=None,
                        help="write the template-to-robot gap figure here (PNG)")
    args = parser.parse_args()
    for name in ("seeds", "turn_seeds", "push_seeds", "strides", "push_strides", "workers",
                 "straight"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    for name in ("turn_speed", "turn_rate", "max_turn", "push"):
        if not getattr(args, name) > 0:
            parser.error(f"--{name.replace('_', '-')} must be > 0, got {getattr(args, name)}")
    os.environ.setdefault("MUJOCO_GL", "egl")

    def available(names: list[str]) -> list[str]:
        have = [a for a in names if a in BUILT or (
            args.agents_dir is not None and (args.agents_dir / a / "agent.json").is_file())]
        for a in sorted(set(names) - set(have)):
            print(f"{a}: not trained (no {a}/agent.json in --agents-dir), skipped")
        return have

    report: dict = {}
    seeds = range(args.seed0, args.seed0 + args.seeds)
    if "turns" not in args.skip:
        ramp = math.ceil(90.0 / args.turn_rate - 1e-9)
        strides = 3 * args.straight + 2 * ramp + 3
        base = {"kind": "turn", "strides": strides, "agents_dir": args.agents_dir,
                "speed": args.turn_speed, "turn_rate": args.turn_rate,
                "max_turn": args.max_turn, "straight": args.straight}
        jobs = [{**base, "agent": a, "seed": s} for a in available(args.turn_agents)
                for s in range(args.seed0, args.seed0 + args.turn_seeds)]
        results = run_jobs(jobs, args.workers, episode)
        print(f"\n90 deg turns at {args.turn_speed} m/s (ramp {args.turn_rate} deg a stride, "
              f"{ramp} strides), seeds {args.seed0}-{args.seed0 + args.turn_seeds - 1}")
        print(f"{'agent':<16}{'falls':>7}{'to 5 deg':>10}{'yaw rate':>10}"
              f"{'|err| 3 after':>15}{'within 5 deg':>14}")
        turns = {}
        for a in available(args.turn_agents):
            mine = [(r, j) for r, j in zip(results, jobs, strict=True) if r["agent"] == a]
            figs = [f for r, j in mine for f in turn_figures(r, j)]
            strides_to = [f["strides_to_5deg"] for f in figs]
            errs = [abs(f["error_3_after_deg"]) for f in figs]
            rates = [f["yaw_rate"] for f in figs if math.isfinite(f["yaw_rate"])]
            turns[a] = {"falls": sum(r["fell"] for r, _ in mine), "episodes": len(mine),
                        "turns": figs,
                        "strides_to_5deg_max": (max(strides_to) if None not in strides_to
                                                else None),
                        "yaw_rate_mean": float(np.mean(rates)) if rates else math.nan,
                        "yaw_rate_min": float(min(rates)) if rates else math.nan,
                        "error_3_after_max_deg": float(np.nanmax(errs)) if errs else math.nan,
                        "within_5deg": sum(e <= 5.0 for e in errs), "turns_total": len(errs)}
            t = turns[a]
            print(f"{a:<16}{t['falls']:>4}/{t['episodes']:<2}"
                  f"{str(t['strides_to_5deg_max']) + ' max':>10}"
                  f"{t['yaw_rate_min']:>6.2f} min{t['error_3_after_max_deg']:>11.1f} max"
                  f"{t['within_5deg']:>9}/{t['turns_total']}")
        report["turns"] = turns
        report["turn_episodes"] = results

    if "default" not in args.skip:
        names = available(args.agents)
        jobs = [{"kind": "default", "agent": a, "seed": s, "strides": args.strides,
                 "agents_dir": args.agents_dir} for a in names for s in seeds]
        results = run_jobs(jobs, args.workers, episode)
        table = {a: default_summary([r for r in results if r["agent"] == a], args.settle)
                 for a in names}
        print(f"\n{ENV_ID}, default reset(seed=s), seeds {seeds[0]}-{seeds[-1]}, "
              f"{args.strides} strides; errors {args.settle} strides after a target change")
        print(f"{'agent':<16}{'falls':>7}{'strides':>9}{'v err %':>9}{'dth err':>9}"
              f"{'gap med':>9}{'gap p90':>9}{'fl min':>8}{'tau/lim':>8}{'Mz/fric':>8}"
              f"{'RTF':>6}  falls")
        for a, s in table.items():
            print(f"{a:<16}{s['falls']:>4}/{s['episodes']:<2}{s['strides']:>9}"
                  f"{s['speed_error_mean_pct']:>9.2f}{s['heading_error_median_deg']:>8.2f}d"
                  f"{s['gap_median_deg']:>8.2f}d{s['gap_p90_deg']:>8.2f}d"
                  f"{s['flight_min_s'] * 1e3:>7.0f}m{s['peak_torque_ratio']:>8.3f}"
                  f"{s['yaw_moment_ratio_max']:>8.2f}"
                  f"{s['rtf_cpu']:>6.2f}  {', '.join(s['end_statuses'])}")
        split = {k: sum(r["cpu_split"][k] for r in results) for k in results[0]["cpu_split"]}
        ticks = sum(r["sim_time"] for r in results) / 1e-3
        other = split["tick"] - split["mujoco_step"] - split["qp_build"] - split["qp_solve"]
        print("per-tick CPU [us]: " + ", ".join(
            f"{k} {1e6 * v / ticks:.0f}" for k, v in split.items())
            + f", other Python {1e6 * other / ticks:.0f}")
        report["default"] = table
        report["default_episodes"] = results
        report["cpu_split_s"] = split
        if args.plot is not None:
            plot_gap(results, args.plot)
            print(f"wrote {args.plot}")

    if "pushes" not in args.skip:
        turn = math.radians(args.push_turn)
        jobs = [{"kind": "push", "agent": "deadbeat_3d", "seed": s,
                 "strides": args.push_strides, "agents_dir": args.agents_dir,
                 "direction": d, "time": t,
                 "options": {"apex_speed": args.turn_speed,
                             "heading": float(np.random.default_rng(s).uniform(-3.1, 3.1)),
                             "target_schedule": [(args.turn_speed, turn)],
                             "pushes": [{"stride": 5, "time": t, "impulse": imp}]}}
                for s in range(args.seed0, args.seed0 + args.push_seeds)
                for d, imp in (("left", None), ("right", None)) for t in PUSH_TIMES]
        for job in jobs:
            # lateral to the heading the pushed stride starts at
            h = job["options"]["heading"] + 5 * turn
            sign = 1.0 if job["direction"] == "left" else -1.0
            job["options"]["pushes"][0]["impulse"] = [-sign * args.push * math.sin(h),
                                                      sign * args.push * math.cos(h), 0.0]
        results = run_jobs(jobs, args.workers, episode)
        ran = sum(r["strides"] >= args.push_strides for r in results)
        print(f"\nlateral pushes of {args.push} N s at {args.turn_speed} m/s turning "
              f"{args.push_turn} deg a stride (deadbeat_3d): {ran}/{len(results)} episodes "
              f"ran {args.push_strides} strides")
        for r in results:
            if r["strides"] < args.push_strides:
                print(f"  seed {r['seed']} {r['direction']} t={r['time']:.2f}: "
                      f"{r['strides']} strides, {r['rows'][-1]['status']}")
        report["pushes"] = {"ran": ran, "episodes": len(results),
                            "results": [{k: r[k] for k in ("seed", "direction", "time",
                                                           "strides", "fell")}
                                        for r in results]}
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=1, default=str))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
