"""Running figures: agents placing the G1's strides on HumanoidRun-v0.

For each agent: one episode on a fixed target schedule (three speeds, each held
``--hold`` strides), started at the first target. Printed per agent: strides without a
fall, the longest streak of strides with at least 30 ms of flight, the minimum flight,
the mean apex-speed error (% of the target) over strides at least two strides after a
target change, QP failures, torque saturation, peak torque ratio, the real-time factor
(simulated time / CPU time of the stepping, one process), and the template-to-robot gap
(median |robot next apex speed - SLIP prediction| over completed strides). Also the
speed range of the G1 template (its fixed points within the angle bounds).

    MUJOCO_GL=egl taskset -c 0 python benchmarks/bench_humanoid_run.py \\
        --agents-dir artifacts/g1 --plots docs/img --json results/humanoid_run.json

(default schedule 0.95, 1.05, 0.85 m/s, 10 strides each: inside the speeds the G1
template reaches, 0.52-1.19 m/s; about 3 min for five agents on one core).

``--agents-dir DIR`` holds agents saved by ``slip-gym train <agent> --params g1 --out
DIR/<agent>``; an ``--agents`` name is the folder's name, so one kind can appear under
several names, e.g. ``ppo`` (trained on the template with ``configs/agents/ppo_g1.yaml``)
and ``ppo_robot`` (fine-tuned on HumanoidRun-v0: ``slip-gym train ppo --params g1
--config configs/agents/ppo_g1_robot.yaml --init DIR/ppo --out DIR/ppo_robot``), each
its own row; the environment each was trained on is printed below the table.
deadbeat, lookup_table and raibert are built on the spot when missing, a missing
trained agent is reported as such.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np


def template_range(slip) -> dict[str, float]:
    from slip_gym.slip.analysis import fixed_point_curve, fixed_point_flight

    p = slip.params
    curve = fixed_point_curve(p, np.linspace(slip.angle_min, slip.angle_max, 17), samples=400)
    with_flight = [fp for fp in curve if fixed_point_flight(fp.speed, fp.angle, p) >= 0.03]
    return {
        "fixed_point_speed_min": curve[0].speed, "fixed_point_speed_max": curve[-1].speed,
        "with_30ms_flight_min": with_flight[0].speed if with_flight else math.nan,
        "with_30ms_flight_max": with_flight[-1].speed if with_flight else math.nan,
    }


def trained_on(agent) -> str:
    """The environment a trained agent learnt on ('' for agents built, not trained)."""
    training = agent.info.get("training", {})
    env_id = getattr(agent.config, "env_id", None)
    if env_id is None:
        return ""
    init = (training.get("init") or {}).get("directory")
    text = f"{agent.kind} trained on {env_id}, {training.get('timesteps')} steps"
    return text + (f", fine-tuned from {init}" if init else "")


def get_agent(name: str, agents_dir: Path | None, slip: str = "g1"):
    """The agent saved as ``agents_dir/name`` (refused unless built for the SLIP set
    ``slip``), or deadbeat, lookup_table or raibert built for ``slip`` on the spot;
    None for another name without a saved agent."""
    from slip_gym import agents
    from slip_gym.agents.builder import build_agent
    from slip_gym.config import load_slip_config

    if agents_dir is not None and (agents_dir / name / "agent.json").is_file():
        return agents.load(agents_dir / name, params=load_slip_config(slip).params)
    if name in ("deadbeat", "lookup_table", "raibert"):
        config = Path(__file__).resolve().parent.parent / "configs" / "agents" / f"{name}_g1.yaml"
        return build_agent(name, config, slip)
    return None


def run_agent(agent, schedule: list[float], hold: int, min_flight: float = 0.03) -> dict:
    import gymnasium as gym

    import slip_gym  # noqa: F401

    env = gym.make("slip_gym/HumanoidRun-v0", max_episode_steps=len(schedule) * hold)
    targets = [v for v in schedule for _ in range(hold)]
    obs, _ = env.reset(seed=0, options={"apex_speed": schedule[0], "target_schedule": targets})
    rows = []
    cpu0, wall0 = time.process_time(), time.perf_counter()
    for _ in range(len(targets)):
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        rows.append(info)
        if terminated or truncated:
            break
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    sim = env.unwrapped.runner.t
    env.close()
    ok = [r for r in rows if r["status"] == "ok"]
    streak = best = 0
    for r in rows:
        streak = streak + 1 if r["status"] == "ok" and r["flight_time"] >= min_flight else 0
        best = max(best, streak)
    settled = [
        abs(r["next_apex_speed"] - r["target_speed"]) / r["target_speed"]
        for i, r in enumerate(rows) if r["status"] == "ok" and i % hold >= 2
    ]
    gap = [abs(r["next_apex_speed"] - r["slip_prediction"]) for r in ok
           if math.isfinite(r["slip_prediction"])]
    return {
        "strides": len(rows),
        "strides_ok": len(ok),
        "end_status": rows[-1]["status"] if rows else "none",
        "flight_streak_30ms": best,
        "flight_min_s": min((r["flight_time"] for r in ok), default=math.nan),
        "settled_error_mean_pct": 100 * float(np.mean(settled)) if settled else math.nan,
        "qp_failures": int(sum(r["qp_failures"] for r in rows)),
        "saturation_s": float(sum(r["torque_saturation_time"] for r in rows)),
        "peak_torque_ratio": float(max(r["peak_torque_ratio"] for r in rows)),
        "rtf_cpu": sim / cpu if cpu > 0 else math.nan,
        "rtf_wall": sim / wall if wall > 0 else math.nan,
        "gap_median": float(np.median(gap)) if gap else math.nan,
        "per_stride": [
            {k: r[k] for k in ("target_speed", "next_apex_speed", "slip_prediction",
                               "touchdown_angle", "flight_time", "stance_time", "status",
                               "peak_ground_force", "qp_failures")}
            for r in rows
        ],
    }


def plot(results: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, res in results.items():
        rows = [r for r in res["per_stride"] if r["status"] == "ok"]
        if not rows:
            continue
        pred = [r["slip_prediction"] for r in rows]
        robot = [r["next_apex_speed"] for r in rows]
        ax1.plot(pred, robot, "o", label=f"{name} (median gap {res['gap_median']:.3f} m/s)")
        ax2.plot(range(1, len(res["per_stride"]) + 1),
                 [r["next_apex_speed"] for r in res["per_stride"]], "o-", label=name)
    lims = ax1.get_xlim()
    ax1.plot(lims, lims, "k--", lw=0.8, label="robot = template")
    ax1.set_xlabel("SLIP prediction of the next apex speed [m/s]")
    ax1.set_ylabel("robot next apex speed [m/s]")
    ax1.set_title("template-to-robot gap, per stride")
    ax1.legend(fontsize=7)
    longest = max(results.values(), key=lambda res: len(res["per_stride"]))
    ax2.step(range(1, len(longest["per_stride"]) + 1),
             [r["target_speed"] for r in longest["per_stride"]], "k--", where="mid",
             label="target")
    ax2.set_xlabel("stride")
    ax2.set_ylabel("apex speed [m/s]")
    ax2.set_title("speed tracking on HumanoidRun-v0")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "humanoid_run_gap.png", dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agents", nargs="+",
                        default=["inverse_net", "lookup_table", "deadbeat", "raibert", "ppo",
                                 "ppo_robot"],
                        help="agent names: folders of --agents-dir (deadbeat, lookup_table "
                        "and raibert are built when missing)")
    parser.add_argument("--agents-dir", type=Path, default=None)
    parser.add_argument("--schedule", type=float, nargs="+", default=[0.95, 1.05, 0.85],
                        help="target speeds [m/s], each held --hold strides")
    parser.add_argument("--hold", type=int, default=10)
    parser.add_argument("--plots", type=Path, default=None)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()

    from slip_gym.config import load_slip_config

    slip = load_slip_config("g1")
    rng = template_range(slip)
    print(f"G1 template {slip.params}")
    print("template fixed points within {:.0f}-{:.0f} deg: {:.2f}-{:.2f} m/s; with >= 30 ms "
          "flight: {:.2f}-{:.2f} m/s".format(
              math.degrees(slip.angle_min), math.degrees(slip.angle_max),
              rng["fixed_point_speed_min"], rng["fixed_point_speed_max"],
              rng["with_30ms_flight_min"], rng["with_30ms_flight_max"]))
    print(f"schedule {args.schedule} m/s, {args.hold} strides each")
    results = {}
    header = (f"{'agent':<13}{'strides':>8}{'ok':>4}{'fl>=30ms':>9}{'fl min':>8}"
              f"{'err %':>7}{'QPfail':>7}{'sat s':>7}{'tau/lim':>8}{'RTF':>6}{'gap':>7}  end")
    print(header)
    origins = {}
    for name in args.agents:
        agent = get_agent(name, args.agents_dir)
        if agent is None:
            print(f"{name:<13}not trained (no {name}/agent.json in --agents-dir)")
            continue
        res = run_agent(agent, args.schedule, args.hold)
        res["trained_on"] = trained_on(agent)
        if res["trained_on"]:
            origins[name] = res["trained_on"]
        results[name] = res
        print(f"{name:<13}{res['strides']:>8}{res['strides_ok']:>4}"
              f"{res['flight_streak_30ms']:>9}{res['flight_min_s'] * 1e3:>7.0f}m"
              f"{res['settled_error_mean_pct']:>7.1f}{res['qp_failures']:>7}"
              f"{res['saturation_s']:>7.2f}{res['peak_torque_ratio']:>8.2f}"
              f"{res['rtf_cpu']:>6.2f}{res['gap_median']:>7.3f}  {res['end_status']}")
    for name, origin in origins.items():
        print(f"{name}: {origin}")
    if args.plots is not None and results:
        plot(results, args.plots)
        print(f"wrote {args.plots / 'humanoid_run_gap.png'}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"template": rng, "results": results}, indent=1,
                                        default=float))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
