"""Robustness of the G1 running on HumanoidRun-v1, as a user gets it.

Three measurements, printed as tables (and written with ``--json``):

1. **Default episodes**: ``gymnasium.make("slip_gym/HumanoidRun-v1")``, ``reset(seed=s)``
   with no options (start speed and targets drawn over the SLIP set's target band),
   ``--strides`` strides per episode, for each agent. Per agent: falls, strides run,
   the mean apex-speed error over strides at least two strides after a target change,
   the shortest flight of a completed stride, the median |pitch CAM| at lift-off,
   QP failures, joint-limit fallbacks, the peak torque ratio and the real-time factor
   (simulated time / CPU time of the episode's stepping, one process per episode).
2. **Pushes** at a steady ``--push-speed``: forward and backward ``--push-sagittal``
   N s, left and right ``--push-lateral`` N s, each at stride ``--push-stride`` and
   0, 0.05, 0.1 and 0.15 s after its apex; an episode counts when it runs
   ``--push-strides`` strides without a fall (deadbeat places the strides).
3. **Per-tick CPU split** over all default episodes: MuJoCo step, QP build, QP solve and
   the rest (Python: sensing, planning, logging).

    MUJOCO_GL=egl python benchmarks/bench_humanoid_robust.py --agents-dir artifacts/g1_v1 \\
        --json results/humanoid_robust.json

Agents: deadbeat, lookup_table and raibert are built when ``--agents-dir`` lacks them;
inverse_net and ppo must be trained first (``slip-gym train inverse_net --params g1_v1
--config configs/agents/inverse_net_g1.yaml --out artifacts/g1_v1/inverse_net``, the same
for ppo). ``--workers`` runs episodes in parallel processes; each episode's real-time
factor is its own process's CPU time, so it is a one-core figure either way.

``--env ID`` runs another ``HumanoidRun`` version (default ``slip_gym/HumanoidRun-v1``):
one of the conservative template as above, or one of the energy-regulating template
(``HumanoidRun-v2``), where every agent is the env's own: ``agents.make(name, env=env)``
(``deadbeat`` -> ``deadbeat_energy``, with its config's defaults; the pushes' deadbeat as
well) or the agent saved as ``--agents-dir/<name>``, loaded for the env. Pushes need a
version that takes them.

    MUJOCO_GL=egl python benchmarks/bench_humanoid_robust.py --env slip_gym/HumanoidRun-v2 \\
        --agents deadbeat --push-speed 1.0
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from bench_humanoid_run import get_agent  # a saved G1 agent, or one built on the spot

from slip_gym.compare.humanoid_figures import episodes_summary, strides_after_change

#: the default of --env
ENV_ID = "slip_gym/HumanoidRun-v1"
#: the templates whose agents this benchmark builds (the planar ones: bench_humanoid_run)
RUN_TEMPLATES = ("planar", "energy")
PUSH_TIMES = (0.0, 0.05, 0.1, 0.15)


def resolve_env(env_id: str) -> tuple[str, bool]:
    """The template kind (one of :data:`RUN_TEMPLATES`) of the registered ``HumanoidRun``
    version ``env_id`` and whether it takes pushes; :class:`ValueError` naming
    ``env_id`` when it is not registered, is not a ``HumanoidRun`` version or follows
    another template."""
    import slip_gym  # noqa: F401  (the registration)
    from slip_gym.envs.humanoid_run import registered_version

    try:
        version = registered_version(env_id)
    except ValueError as err:
        raise ValueError(f"--env {err}") from None
    if version.template not in RUN_TEMPLATES:
        raise ValueError(f"--env {env_id!r} follows the {version.template!r} template; this "
                         f"benchmark runs {' and '.join(map(repr, RUN_TEMPLATES))} ones")
    return version.template, version.pushes


def env_agent(name: str, agents_dir: Path | None, env: Any) -> Any:
    """Agent ``name`` for ``env``: on the planar template :func:`get_agent` (None when
    ``name`` is neither saved nor built); on another, ``agents_dir/name`` loaded for the
    env if saved there, else ``agents.make(name, env=env)`` (the env template's agent of
    that algorithm)."""
    from slip_gym import agents

    u = env.unwrapped
    if u.template_kind == "planar":
        return get_agent(name, agents_dir, u.PARAMS)
    if agents_dir is not None and (agents_dir / name / "agent.json").is_file():
        return agents.load(agents_dir / name, env=env)
    return agents.make(name, env=env)


def episode(job: dict) -> dict:
    """One episode: ``job`` names the env (default :data:`ENV_ID`), agent, seed, strides
    and reset options."""
    import gymnasium as gym

    import slip_gym  # noqa: F401

    env = gym.make(job.get("env", ENV_ID), max_episode_steps=job["strides"])
    agent = env_agent(job["agent"], job["agents_dir"], env)
    obs, _ = env.reset(seed=job["seed"], options=job.get("options"))
    rows = []
    cpu0 = time.process_time()
    for _ in range(job["strides"]):
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        rows.append(info)
        if terminated or truncated:
            break
    cpu = time.process_time() - cpu0
    runner = env.unwrapped.runner
    sim = runner.t
    split = dict(runner.cpu_time)
    env.close()
    after = strides_after_change([r["target_speed"] for r in rows],
                                 [r["status"] == "ok" for r in rows])
    settled = [r["tracking_error"] for r, keep in zip(rows, after, strict=True) if keep]
    ok = [r for r in rows if r["status"] == "ok"]
    return {
        "agent": job["agent"], "seed": job["seed"], "strides": len(ok),
        "status": rows[-1]["status"] if rows else "none",
        "fell": any(r["status"] != "ok" for r in rows),
        "settled_errors": settled,
        "flights": [r["flight_time"] for r in ok],
        "cam_liftoff": [list(map(float, r["angular_momentum_liftoff"])) for r in ok],
        "qp_failures": int(sum(r["qp_failures"] for r in rows)),
        "joint_limit_fallbacks": int(sum(r["joint_limit_fallbacks"] for r in rows)),
        "peak_torque_ratio": float(max((r["peak_torque_ratio"] for r in rows), default=0)),
        "sim_time": sim, "cpu_time": cpu, "cpu_split": split,
    }


def run_jobs(jobs: list[dict], workers: int,
             run: Callable[[dict], dict] | None = None) -> list[dict]:
    """``run`` (default :func:`episode`) for each job, results in the jobs' order, with a
    progress bar; ``workers > 1``: in that many spawned processes (a process that forks
    after torch started its threads can hang)."""
    from tqdm import tqdm

    run = episode if run is None else run
    bar = tqdm(total=len(jobs), desc="episodes", unit="ep")
    if workers <= 1 or len(jobs) <= 1:
        results = []
        for job in jobs:
            results.append(run(job))
            bar.update()
    else:
        with ProcessPoolExecutor(min(workers, len(jobs)),
                                 mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = [pool.submit(run, job) for job in jobs]
            for _ in as_completed(futures):
                bar.update()
        results = [f.result() for f in futures]
    bar.close()
    return results


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--env", default=ENV_ID, metavar="ID",
                        help=f"a HumanoidRun version (default {ENV_ID}); on one of the "
                        "energy template the agents are the env's own (module docstring)")
    parser.add_argument("--agents", nargs="+",
                        default=["deadbeat", "inverse_net", "lookup_table", "ppo", "raibert"],
                        help="agents (folders of --agents-dir; deadbeat, lookup_table and "
                        "raibert are built when missing)")
    parser.add_argument("--agents-dir", type=Path, default=None,
                        help="folder of saved G1 agents, one sub-folder each")
    parser.add_argument("--seeds", type=int, default=20, help="default episodes per agent")
    parser.add_argument("--seed0", type=int, default=0, help="first seed")
    parser.add_argument("--strides", type=int, default=60, help="strides per default episode")
    parser.add_argument("--push-speed", type=float, default=0.9,
                        help="steady speed of the push episodes [m/s]")
    parser.add_argument("--push-sagittal", type=float, default=10.0,
                        help="forward/backward push impulse [N s]")
    parser.add_argument("--push-lateral", type=float, default=5.0,
                        help="left/right push impulse [N s]")
    parser.add_argument("--push-stride", type=int, default=5, help="stride of the push")
    parser.add_argument("--push-strides", type=int, default=15,
                        help="strides a push episode must run without a fall")
    parser.add_argument("--no-pushes", action="store_true", help="skip the push episodes")
    parser.add_argument("--workers", type=int, default=1,
                        help="parallel episode processes (default 1)")
    parser.add_argument("--json", type=Path, default=None, help="write all figures here")
    args = parser.parse_args()
    for name in ("seeds", "strides", "push_strides", "workers"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")

    try:
        template, takes_pushes = resolve_env(args.env)
    except ValueError as err:
        print(f"{parser.prog}: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    if not (takes_pushes or args.no_pushes):
        parser.error(f"--env {args.env} takes no pushes; give --no-pushes")

    os.environ.setdefault("MUJOCO_GL", "egl")
    # checked without loading (the workers load them)
    built = ("deadbeat", "lookup_table", "raibert")
    available = [a for a in args.agents if a in built or (
        args.agents_dir is not None and (args.agents_dir / a / "agent.json").is_file())]
    for a in sorted(set(args.agents) - set(available)):
        print(f"{a}: not trained (no {a}/agent.json in --agents-dir), skipped")
    jobs = [{"env": args.env, "agent": a, "seed": s, "strides": args.strides,
             "agents_dir": args.agents_dir}
            for a in available for s in range(args.seed0, args.seed0 + args.seeds)]
    results = run_jobs(jobs, args.workers)
    table = {a: episodes_summary([r for r in results if r["agent"] == a])
             for a in available}
    print(f"\n{args.env}, default reset(seed=s), seeds {args.seed0}-{args.seed0 + args.seeds - 1}"
          f", {args.strides} strides")
    print(f"{'agent':<13}{'falls':>7}{'strides':>9}{'err %':>7}{'fl min':>8}{'|Ly| lo':>8}"
          f"{'QPfail':>7}{'JLfb':>6}{'tau/lim':>8}{'RTF':>6}  fall statuses")
    for a, s in table.items():
        print(f"{a:<13}{s['falls']:>4}/{s['episodes']:<2}{s['strides']:>9}"
              f"{s['error_mean_pct']:>7.1f}{s['flight_min_s'] * 1e3:>7.0f}m"
              f"{s['cam_pitch_liftoff_median']:>8.2f}{s['qp_failures']:>7}"
              f"{s['joint_limit_fallbacks']:>6}{s['peak_torque_ratio']:>8.2f}"
              f"{s['rtf_cpu']:>6.2f}  {', '.join(s['end_statuses'])}")
    split = {k: sum(r["cpu_split"][k] for r in results) for k in results[0]["cpu_split"]}
    ticks = sum(r["sim_time"] for r in results) / 1e-3
    other = split["tick"] - split["mujoco_step"] - split["qp_build"] - split["qp_solve"]
    print("\nper-tick CPU [us]: " + ", ".join(
        f"{k} {1e6 * v / ticks:.0f}" for k, v in split.items())
        + f", other Python {1e6 * other / ticks:.0f}")

    pushes = None
    if not args.no_pushes:
        directions = {"forward": [args.push_sagittal, 0, 0],
                      "backward": [-args.push_sagittal, 0, 0],
                      "left": [0, args.push_lateral, 0], "right": [0, -args.push_lateral, 0]}
        push_jobs = [
            {"env": args.env, "agent": "deadbeat", "seed": 0, "strides": args.push_strides,
             "agents_dir": args.agents_dir, "direction": d, "time": t,
             "options": {"apex_speed": args.push_speed, "target_schedule": [args.push_speed],
                         "pushes": [{"stride": args.push_stride, "time": t, "impulse": imp}]}}
            for d, imp in directions.items() for t in PUSH_TIMES]
        push_results = run_jobs(push_jobs, args.workers)
        deadbeat = "deadbeat" if template == "planar" else f"deadbeat_{template}"
        pushes = []
        print(f"\npushes at {args.push_speed} m/s, stride {args.push_stride}, "
              f"{args.push_strides} strides ({deadbeat}): strides run")
        for job, res in zip(push_jobs, push_results, strict=True):
            pushes.append({"direction": job["direction"], "time": job["time"],
                           "strides": res["strides"], "fell": res["fell"],
                           "status": res["status"]})
        for d in directions:
            row = [p for p in pushes if p["direction"] == d]
            print(f"  {d:<9}" + "  ".join(f"t={p['time']:.2f}: {p['strides']:>2}"
                                          f"{'' if not p['fell'] else ' (' + p['status'] + ')'}"
                                          for p in row))
        survived = sum(not p["fell"] for p in pushes)
        print(f"  {survived}/{len(pushes)} push episodes ran {args.push_strides} strides")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"default": table, "episodes": results,
                                         "cpu_split_s": split, "pushes": pushes},
                                        indent=1, default=str))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
