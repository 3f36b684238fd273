"""The speed span of the G1, measured: HumanoidRun-v2 (the energy-regulating template,
constant apex height) from 0.5 to 1.5 m/s, and why the conservative template has none.

Default: ``slip_gym/HumanoidRun-v2`` as a user gets it (``gymnasium.make``, reset options,
``info``; SLIP set ``g1_v2``, target band 0.5-1.5 m/s, apex height ``h*`` of its
``energy_policy``). ``--env ID`` runs another ``HumanoidRun`` version of the energy
template instead (refused for another template): its SLIP set (the version's ``params``)
gives the agents, ``h*`` and the speed step, and its target band ``lo``-``hi`` the default
speeds: ``--schedule`` ``lo hi lo+0.3(hi-lo) lo+0.7(hi-lo)`` and ``--steady-speeds``
``lo (lo+hi)/2 hi``, each rounded to 0.05 m/s (on v2: 0.5 1.5 0.8 1.2 and 0.5 1.0 1.5).
Every stride's figures come from ``info``; the real-time factor (RTF)
of an episode is its simulated time ``env.unwrapped.runner.t`` over the CPU time its own
process spent stepping it.

1. **Schedule** ``--schedule`` (0.5 -> 1.5 -> 0.8 -> 1.2 m/s), ``--hold`` strides each,
   ``reset(seed=0, options={"apex_speed": 0.5, "target_schedule": [...]})``, for each of
   ``--schedule-agents``: falls, the shortest flight of a completed stride, for each
   target the strides until the next apex speed is within 5 % of it and stays there for
   the rest of the hold (``n`` strides: from the ``n``-th stride of the hold on; "not
   settled" otherwise), the mean relative error over those settled strides, the apex
   height range against ``h*``, the template-to-robot gap ``next_apex_speed -
   slip_prediction`` (median of its absolute value), the peak torque ratio, the peak
   joint speed ratio (``qd/lim``: the largest ``|qd|`` over the URDF velocity limit of
   any joint on any tick; the JSON also has the ticks beyond a limit), QP failures,
   joint-limit fallbacks and the RTF.
2. **Steady running**: ``--steady-strides`` strides at each of ``--steady-speeds`` (start
   at ``v``, target ``v``) with deadbeat_energy: strides before a fall, the mean error
   after two settling strides, the apex height range and its largest deviation from
   ``h*``, the shortest flight and the peak joint speed ratio.
3. **Default episodes**: ``reset(seed=s)`` without options, ``--seeds`` x ``--strides``,
   for each of ``--agents``: falls, strides run, the mean error over strides at least two
   strides after a target change, the shortest flight, strides with under 40 ms of
   flight, the median |pitch CAM| at lift-off, the median |gap|, the peak torque ratio,
   the peak joint speed ratio, QP failures, fallbacks and the RTF.
4. **Plot** (``--plot PATH.png``): over the schedule, per stride, the robot's next apex
   speed, the template's prediction and the target (top) and the gap (bottom), one line
   per agent.
5. **Peak torques** per joint group (knee, hip pitch, ankle pitch, waist pitch; both
   sides together) from the runner's per-tick log: ``max |tau| / limit`` over all ticks,
   and the share of stance ticks with a joint of the group at >= 99 % of its limit; per
   part and agent and over all episodes, with the joint of the largest ratio overall.
6. **Stretch** (``--stretch V``): from an apex at 1.0 m/s toward the target ``V``, which
   the energy policy approaches by its speed step a stride, then ``--hold`` strides more
   (env ``target_band=(0.5, V)``, ``speed_range=(0.4, V + 0.1)``, deadbeat_energy): the
   top apex speed of the strides that end at a running apex (within 2 cm of ``h*``,
   before any that does not: a collapsing robot lands lower and faster), and part 5's
   torque ratios of that episode.
7. **Schedule variants**: the episode of part 1 is deterministic, and near 1.5 m/s the
   robot's strides scatter by about 0.03 m/s from stride to stride, so one run can settle
   a hold within 4 strides or not. Part 7 runs the schedule again for each of
   ``--schedule-agents`` from every combination of a start apex speed ``--variant-starts``
   (offsets from the first target) and a first hold of ``--variant-leads`` strides (the
   later holds keep ``--hold``): falls, and per target change the variants that settle
   within :data:`SETTLE_WITHIN` strides, with each variant's strides to settle.

    MUJOCO_GL=egl nice -n 5 python benchmarks/bench_humanoid_span.py \\
        --agents-dir artifacts/g1_v2 --workers 2 --stretch 2.0 \\
        --plot docs/img/humanoid_span_v2.png --json results/humanoid_span_v2.json

Agents: deadbeat_energy, lookup_table_energy and raibert_energy are built on the spot
(``configs/agents/<name>.yaml``, SLIP set g1_v2) when ``--agents-dir`` lacks them;
inverse_net_energy and ppo_energy are loaded from ``--agents-dir/<name>`` (refused if
made for other parameters) and skipped, with the line to train them, when missing:
``slip-gym train inverse_net_energy --params g1_v2 --config
configs/agents/inverse_net_energy.yaml --out DIR/inverse_net_energy`` (the same for
ppo_energy). ``--workers N`` runs the episodes in N spawned processes.

``--conservative`` measures instead why the energy template is needed. The
conservative SLIP template conserves its energy ``E``, so a slower apex is a higher one:
holding apex speeds ``v_lo`` and ``v_hi`` needs apex heights ``(v_hi^2 - v_lo^2) / (2 g)``
apart, and the slow end pays for it with a long flight and a hard landing.

Part 1, the template (seconds). For each stiffness ``k`` and energy ``E`` on a grid
(``E = m g (l0 + h) + m (1 m/s)^2 / 2``, ``h`` the apex height above ``l0`` at 1 m/s), the
fixed points of the return map over 55-89.5 deg; the 1 m/s window ``[v_hi - 1, v_hi]``
with ``v_hi`` the fastest fixed point whose flight is at least ``--min-flight``; printed
for the windows with the shortest slow-end flight: that flight, the vertical landing
speed, the leg compression, peak leg force and stance time of the slow-end gait.

Part 2, the robot (minutes). For each template of ``--robot`` (``k:E`` pairs), the
deadbeat agent of that template places the G1's strides (controllers/running.py, the
shipped configs/humanoid/g1_run.yaml with only its template's stiffness and energy
changed): first 10 strides at a constant target at the window's low end, middle and high
end, each from a fresh start; then one episode stepping mid -> high -> low (10 strides
each, as the running benchmark). Printed: strides before a fall (of 10 / 30), mean apex-speed
error after two settling strides, how far the CoM stays above the template's stance
(mean over strides of the largest ``z - z_ref`` in stance) and the fraction of stance
ticks with the waist pitch (35 N m) at its torque limit.

    MUJOCO_GL=egl taskset -c 0 python benchmarks/bench_humanoid_span.py --conservative \\
        --json results/humanoid_span.json

(about 4 min on one core.)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from bench_humanoid_robust import run_jobs  # the episode pool

from slip_gym.compare.humanoid_figures import (
    AT_LIMIT,
    JOINT_GROUPS,
    RUNNING_APEX_TOL,
    SETTLE_TOL,
    SETTLE_WITHIN,
    apex_heights,
    default_summary,
    joint_speed_use,
    merge_torque_use,
    ramp_strides,
    running_top,
    schedule_summary,
    strict_json,
    strides_after_change,
    torque_use,
    variants_summary,
)
from slip_gym.io import atomic_path, atomic_write_text

if TYPE_CHECKING:
    from slip_gym.agents import AgentBase

ROOT = Path(__file__).resolve().parent.parent
#: the defaults of --env and its SLIP set
ENV_ID = "slip_gym/HumanoidRun-v2"
SLIP_SET = "g1_v2"
#: built from configs/agents/<name>.yaml when --agents-dir lacks them; the rest are trained
BUILT = ("deadbeat_energy", "lookup_table_energy", "raibert_energy")
TRAINED = ("inverse_net_energy", "ppo_energy")
#: per-stride info keys kept (JSON, tables, plot)
STRIDE_KEYS = ("target_speed", "next_apex_speed", "slip_prediction", "tracking_error",
               "touchdown_angle", "apex_height", "flight_time", "stance_time",
               "peak_torque_ratio", "qp_failures", "joint_limit_fallbacks", "energy",
               "next_energy")


def resolve_env(env_id: str) -> str:
    """The SLIP set of the registered ``HumanoidRun`` version ``env_id``
    (:func:`slip_gym.envs.humanoid_run.registered_version`); :class:`ValueError` naming
    ``env_id`` when it is not registered, is not a ``HumanoidRun`` version or its
    template is not the energy-regulating one."""
    import slip_gym  # noqa: F401  (the registration)
    from slip_gym.envs.humanoid_run import registered_version

    try:
        version = registered_version(env_id)
    except ValueError as err:
        raise ValueError(f"--env {err}") from None
    if version.template != "energy":
        raise ValueError(f"--env {env_id!r} follows the {version.template!r} template; this "
                         "benchmark needs the energy-regulating one ('energy', e.g. "
                         f"{ENV_ID})")
    return version.params


def band_defaults(slip_set: str) -> tuple[list[float], list[float]]:
    """The default ``--schedule`` and ``--steady-speeds`` [m/s] of SLIP set ``slip_set``
    from its target band ``lo``-``hi``: ``[lo, hi, lo + 0.3 (hi - lo), lo + 0.7 (hi - lo)]``
    and ``[lo, (lo + hi) / 2, hi]``, each rounded to 0.05 m/s."""
    from slip_gym.config import load_slip_config

    slip = load_slip_config(slip_set)
    lo, hi = float(slip.target_min), float(slip.target_max)

    def r(v: float) -> float:
        return round(round(v / 0.05) * 0.05, 2)

    return ([r(lo), r(hi), r(lo + 0.3 * (hi - lo)), r(lo + 0.7 * (hi - lo))],
            [r(lo), r(0.5 * (lo + hi)), r(hi)])


def energy_agent(name: str, agents_dir: Path | None,
                 slip_set: str = SLIP_SET) -> AgentBase | None:
    """Agent ``name`` for SLIP set ``slip_set`` (default HumanoidRun-v2's g1_v2):
    ``agents_dir/name`` if saved there (refused if made for other parameters than the
    set's, or for another energy policy: g1_energy has g1_v2's parameters and a 0.1 m/s
    speed step), else built if it is one of :data:`BUILT`, else None."""
    from slip_gym import agents
    from slip_gym.agents.builder import build_agent
    from slip_gym.config import load_energy_policy, load_slip_config

    if agents_dir is not None and (agents_dir / name / "agent.json").is_file():
        return agents.load(agents_dir / name, params=load_slip_config(slip_set).params,
                           policy=load_energy_policy(slip_set))
    if name in BUILT:
        return build_agent(name, None, slip_set)
    return None


def missing_agent_line(name: str, agents_dir: Path | None,
                       slip_set: str = SLIP_SET) -> str | None:
    """Why ``name`` cannot run (and how to train it for SLIP set ``slip_set``), None when
    it can."""
    if name in BUILT or (agents_dir is not None and (agents_dir / name / "agent.json").is_file()):
        return None
    where = f"{agents_dir}/{name}" if agents_dir is not None else "--agents-dir (not given)"
    line = f"{name}: no agent.json in {where}, skipped"
    if name in TRAINED:
        out = agents_dir / name if agents_dir is not None else f"DIR/{name}"
        line += (f"; train it with: slip-gym train {name} --params {slip_set} --config "
                 f"configs/agents/{name}.yaml --out {out}")
    return line


#: the (env, agent) pairs that ran a stride in this process (see :func:`episode`)
_WARM: set[tuple[str, str]] = set()


def episode(job: dict) -> dict:
    """One episode of ``job`` (env id and its SLIP set, default HumanoidRun-v2's; agent,
    seed, strides, reset options, env keywords): its
    per-stride info (:data:`STRIDE_KEYS`), the fields
    :func:`~slip_gym.compare.humanoid_figures.episodes_summary` reads and its
    torque use (:func:`torque_use`)."""
    # in the worker process: gymnasium and the registration of the slip_gym envs
    import gymnasium as gym

    import slip_gym  # noqa: F401

    env_id = job.get("env", ENV_ID)
    agent = energy_agent(job["agent"], job["agents_dir"], job.get("slip_set", SLIP_SET))
    env = gym.make(env_id, max_episode_steps=job["strides"], **job.get("env_kwargs", {}))
    if (env_id, job["agent"]) not in _WARM:
        # one untimed stride first: compiling the agent's and the env's kernels in this
        # process would otherwise count as stepping time of its first episode
        obs, _ = env.reset(seed=0, options={"apex_speed": 1.0, "target_schedule": [1.0]})
        env.step(agent.predict(obs, deterministic=True)[0])
        _WARM.add((env_id, job["agent"]))
    obs, _ = env.reset(seed=job["seed"], options=job.get("options"))
    infos, done = [], False
    cpu0 = time.process_time()
    while not done:  # until a failed stride or gym.make's TimeLimit at job["strides"]
        obs, _, terminated, truncated, info = env.step(agent.predict(obs,
                                                                     deterministic=True)[0])
        infos.append(info)
        done = terminated or truncated
    cpu = time.process_time() - cpu0
    runner = env.unwrapped.runner
    torques = torque_use(np.asarray(runner.log.tau), np.asarray(runner.log.mode) == 1,
                         np.asarray(runner.limits))
    speeds = joint_speed_use(np.asarray(runner.log.qd))
    sim = float(runner.t)
    env.close()
    ok = [i["status"] == "ok" for i in infos]
    settled = strides_after_change([i["target_speed"] for i in infos], ok)
    rows = [{**{k: float(i[k]) for k in STRIDE_KEYS}, "status": i["status"]} for i in infos]
    return {
        "part": job["part"], "agent": job["agent"], "seed": job["seed"],
        "variant": job.get("variant"),
        "options": job.get("options"), "env_kwargs": job.get("env_kwargs", {}),
        "rows": rows, "strides": sum(ok), "strides_planned": job["strides"],
        "status": infos[-1]["status"] if infos else "none", "fell": not all(ok),
        "settled_errors": [i["tracking_error"] for i, s in zip(infos, settled, strict=True)
                           if s],
        "flights": [i["flight_time"] for i, k in zip(infos, ok, strict=True) if k],
        "cam_liftoff": [list(map(float, i["angular_momentum_liftoff"]))
                        for i, k in zip(infos, ok, strict=True) if k],
        "qp_failures": int(sum(i["qp_failures"] for i in infos)),
        "joint_limit_fallbacks": int(sum(i["joint_limit_fallbacks"] for i in infos)),
        "peak_torque_ratio": float(max((i["peak_torque_ratio"] for i in infos), default=0)),
        "sim_time": sim, "cpu_time": cpu, "rtf_cpu": sim / cpu if cpu > 0 else math.nan,
        "torques": torques, **speeds,
    }


def plot_schedule(results: dict[str, dict], out: Path, env_id: str = ENV_ID) -> None:
    """Part 4: next apex speed, template prediction and target per stride (top), the
    gap per stride (bottom), one colour per agent."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True,
                                      height_ratios=(2, 1))
    longest = max(results.values(), key=lambda res: len(res["rows"]))
    strides = np.arange(1, len(longest["rows"]) + 1)
    top.step(strides, [r["target_speed"] for r in longest["rows"]], "k--", where="mid",
             lw=1, label="target")
    for (name, res), colour in zip(results.items(), plt.rcParams["axes.prop_cycle"],
                                   strict=False):
        c = colour["color"]
        n = np.arange(1, len(res["rows"]) + 1)
        ok = np.array([r["status"] == "ok" for r in res["rows"]])
        robot = np.where(ok, [r["next_apex_speed"] for r in res["rows"]], np.nan)
        pred = np.array([r["slip_prediction"] for r in res["rows"]])
        top.plot(n, robot, "o-", ms=3, color=c, label=f"{name}: robot")
        top.plot(n, pred, ":", color=c, label=f"{name}: template")
        bottom.plot(n, robot - pred, "o-", ms=3, color=c, label=name)
    top.set_ylabel("next apex speed [m/s]")
    top.set_title(f"{env_id}: speed schedule")
    top.legend(fontsize=7, ncol=2)
    bottom.axhline(0.0, color="k", lw=0.8)
    bottom.set_xlabel("stride")
    bottom.set_ylabel("robot - template [m/s]")
    bottom.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def fmt_range(lo: float, hi: float) -> str:
    return f"{lo:.3f}-{hi:.3f}" if math.isfinite(lo) else "-"


def print_schedule(table: dict[str, dict], schedule: list[float], hold: int,
                   h_star: float, env_id: str = ENV_ID) -> None:
    path = " -> ".join(f"{v:.2f}" for v in schedule)
    print(f"\n1. {env_id}, schedule {path} m/s, {hold} strides each, reset(seed=0, "
          f"apex_speed {schedule[0]:.2f}); apex height h* = {h_star:.3f} m")
    print(f"{'agent':<21}{'falls':>6}{'strides':>8}{'fl min':>8}{'err %':>7}"
          f"{'apex z [m]':>13}{'|gap|':>7}{'tau/lim':>8}{'qd/lim':>7}{'QPfail':>7}{'JLfb':>6}"
          f"{'RTF':>6}  end")
    for a, s in table.items():
        print(f"{a:<21}{s['falls']:>6}{s['strides']:>8}{s['flight_min_s'] * 1e3:>6.0f}ms"
              f"{s['settled_error_mean_pct']:>7.1f}"
              f"{fmt_range(s['apex_height_min'], s['apex_height_max']):>13}"
              f"{s['gap_median']:>7.3f}{s['peak_torque_ratio']:>8.2f}"
              f"{s['peak_speed_ratio']:>7.2f}{s['qp_failures']:>7}"
              f"{s['joint_limit_fallbacks']:>6}{s['rtf_cpu']:>6.2f}  {s['status']}")
    print(f"strides until within {100 * SETTLE_TOL:.0f} % for the rest of the hold "
          "(mean error over those strides):")
    for a, s in table.items():
        parts = []
        for h in s["holds"]:
            move = f"{h['from']:.2f}->{h['to']:.2f}" if h["from"] is not None \
                else f"start {h['to']:.2f}"
            n = h["strides_to_settle"]
            parts.append(f"{move}: " + ("not settled" if n is None else
                                        f"{n} ({h['settled_error_mean_pct']:.1f} %)"))
        print(f"  {a:<21}" + ", ".join(parts))


def print_variants(table: dict[str, dict], starts: list[float], leads: list[int]) -> None:
    offsets = ", ".join(f"{o:+.2f}" for o in starts)
    print(f"\n7. schedule variants: start apex speed = first target {offsets} m/s, "
          f"first hold {', '.join(map(str, leads))} strides ({len(starts) * len(leads)} "
          f"episodes per agent); target changes settled within {SETTLE_WITHIN} strides "
          "(each variant's strides to settle; - not settled)")
    for a, s in table.items():
        parts = [f"{c['from']:.2f}->{c['to']:.2f}: {c['within']}/{c['of']} ("
                 + " ".join("-" if n is None else str(n) for n in c["strides_to_settle"]) + ")"
                 for c in s["changes"]]
        print(f"  {a:<21}falls {s['falls']}; " + ", ".join(parts))


def print_steady(rows: list[dict], strides: int) -> None:
    print(f"\n2. steady running, deadbeat_energy, {strides} strides from an apex at v "
          "toward the target v")
    print(f"{'v m/s':>6}{'strides':>8}{'err %':>7}{'apex z [m]':>13}{'|z-h*|':>8}"
          f"{'fl min':>8}{'qd/lim':>7}  end")
    for r in rows:
        print(f"{r['speed']:>6.2f}{r['strides']:>8}{r['error_mean_pct']:>7.1f}"
              f"{fmt_range(r['apex_height_min'], r['apex_height_max']):>13}"
              f"{r['apex_height_dev_max']:>8.3f}{r['flight_min_s'] * 1e3:>6.0f}ms"
              f"{r['peak_speed_ratio']:>7.2f}  {r['status']}")


def print_default(table: dict[str, dict], seeds: range, strides: int,
                  env_id: str = ENV_ID) -> None:
    print(f"\n3. {env_id}, default reset(seed=s), seeds {seeds.start}-{seeds.stop - 1}, "
          f"{strides} strides")
    print(f"{'agent':<21}{'falls':>7}{'strides':>8}{'err %':>7}{'fl min':>8}{'<40ms':>6}"
          f"{'|Ly| lo':>8}{'|gap|':>7}{'tau/lim':>8}{'qd/lim':>7}{'QPfail':>7}{'JLfb':>6}"
          f"{'RTF':>6}  fall statuses")
    for a, s in table.items():
        print(f"{a:<21}{s['falls']:>4}/{s['episodes']:<3}{s['strides']:>7}"
              f"{s['error_mean_pct']:>7.1f}{s['flight_min_s'] * 1e3:>6.0f}ms"
              f"{s['flights_under_40ms']:>6}{s['cam_pitch_liftoff_median']:>8.2f}"
              f"{s['gap_median']:>7.3f}{s['peak_torque_ratio']:>8.2f}"
              f"{s['peak_speed_ratio']:>7.2f}{s['qp_failures']:>7}"
              f"{s['joint_limit_fallbacks']:>6}{s['rtf_cpu']:>6.2f}  "
              f"{', '.join(s['end_statuses'])}")


def print_torques(table: dict[str, dict]) -> None:
    print(f"\n5. peak |tau| / limit per joint group (share of stance ticks with a joint of "
          f"the group at >= {100 * AT_LIMIT:.0f} % of its limit), and the joint most often "
          "at its limit")
    print(f"{'episodes':<32}" + "".join(f"{g:>16}" for g in JOINT_GROUPS)
          + "  most at its limit")
    for label, use in table.items():
        ticks = max(use["stance_ticks"], 1)
        cells = [f"{u['peak_ratio']:>8.2f} ({100 * u['at_limit_ticks'] / ticks:3.0f}%)"
                 for u in (use["groups"][g] for g in JOINT_GROUPS)]
        name, most = max(use["joints"].items(),
                         key=lambda item: (item[1]["at_limit_ticks"], item[1]["peak_ratio"]))
        print(f"{label:<32}" + "".join(f"{c:>16}" for c in cells)
              + f"  {name} {100 * most['at_limit_ticks'] / ticks:.0f} %")


def span_jobs(args: argparse.Namespace, available: list[str]) -> list[dict]:
    """Every episode of parts 1-3, 6 and 7 on ``args.env`` (SLIP set ``args.slip_set``), in
    one list (one progress bar, one pool)."""
    from slip_gym.config import load_energy_policy, load_slip_config

    common = {"agents_dir": args.agents_dir, "env": args.env, "slip_set": args.slip_set}
    targets = [v for v in args.schedule for _ in range(args.hold)]
    jobs = [{"part": "schedule", "agent": a, "seed": 0, "strides": len(targets),
             "options": {"apex_speed": args.schedule[0], "target_schedule": targets}, **common}
            for a in args.schedule_agents if a in available]
    jobs += [{"part": "variant", "agent": a, "seed": 0,
              "strides": lead + (len(args.schedule) - 1) * args.hold,
              "options": {"apex_speed": args.schedule[0] + offset,
                          "target_schedule": [args.schedule[0]] * lead + targets[args.hold:]},
              "variant": {"start_offset": offset, "lead": lead}, **common}
             for a in args.schedule_agents if a in available
             for offset in args.variant_starts for lead in args.variant_leads]
    jobs += [{"part": "steady", "agent": "deadbeat_energy", "seed": 0,
              "strides": args.steady_strides,
              "options": {"apex_speed": v, "target_schedule": [v]}, **common}
             for v in args.steady_speeds]
    jobs += [{"part": "default", "agent": a, "seed": s, "strides": args.strides, **common}
             for a in args.agents if a in available
             for s in range(args.seed0, args.seed0 + args.seeds)]
    if args.stretch is not None:
        step = load_energy_policy(args.slip_set).speed_step
        lo = float(load_slip_config(args.slip_set).target_min)  # the band widened up to V
        v = args.stretch
        jobs.append({"part": "stretch", "agent": "deadbeat_energy", "seed": 0,
                     "strides": ramp_strides(1.0, v, step, args.hold),
                     "options": {"apex_speed": 1.0, "target_schedule": [v]},
                     "env_kwargs": {"target_band": (lo, v),
                                    "speed_range": (lo - 0.1, v + 0.1)},
                     **common})
    return jobs


def measure_span(args: argparse.Namespace) -> dict:
    """Parts 1-7 on ``args.env``: run the episodes, print the tables, return every
    figure."""
    from slip_gym.config import load_energy_policy

    h_star = load_energy_policy(args.slip_set).apex_height
    names = dict.fromkeys([*args.schedule_agents, *args.agents]
                          + (["deadbeat_energy"] if args.steady_speeds or args.stretch else []))
    available = []
    for name in names:
        line = missing_agent_line(name, args.agents_dir, args.slip_set)
        if line:
            print(line)
        else:
            available.append(name)
    jobs = span_jobs(args, available)
    results = run_jobs(jobs, args.workers, episode)
    by_part = {p: [r for r in results if r["part"] == p]
               for p in ("schedule", "variant", "steady", "default", "stretch")}
    variant_agents = list(dict.fromkeys(r["agent"] for r in by_part["variant"]))
    out: dict = {"env": args.env, "slip_set": args.slip_set, "apex_height_target": h_star}

    schedule = {r["agent"]: r for r in by_part["schedule"]}
    out["schedule"] = {a: schedule_summary(r, args.schedule, args.hold, h_star)
                       for a, r in schedule.items()}
    if schedule:
        print_schedule(out["schedule"], args.schedule, args.hold, h_star, args.env)

    out["steady"] = []
    for v, res in zip(args.steady_speeds, by_part["steady"], strict=True):
        errs = res["settled_errors"]
        out["steady"].append({
            "speed": v, "strides": res["strides"], "of": args.steady_strides,
            "status": res["status"],
            "error_mean_pct": 100 * float(np.mean(errs)) if errs else math.nan,
            "flight_min_s": min(res["flights"], default=math.nan),
            "peak_speed_ratio": res["peak_speed_ratio"],
            "peak_speed_joint": res["peak_speed_joint"],
            "speed_over_ticks": res["speed_over_ticks"],
            **apex_heights([res], h_star)})
    if out["steady"]:
        print_steady(out["steady"], args.steady_strides)

    agents_run = list(dict.fromkeys(r["agent"] for r in by_part["default"]))
    out["default"] = {a: default_summary([r for r in by_part["default"] if r["agent"] == a],
                                         h_star) for a in agents_run}
    if out["default"]:
        print_default(out["default"], range(args.seed0, args.seed0 + args.seeds),
                      args.strides, args.env)

    if args.plot is not None and schedule:
        plot_schedule(schedule, args.plot, args.env)
        print(f"\n4. wrote {args.plot}")

    torques = {f"schedule {a}": r["torques"] for a, r in schedule.items()}
    torques |= {f"steady {r['options']['apex_speed']:.2f} m/s": r["torques"]
                for r in by_part["steady"]}
    torques |= {f"default {a}": merge_torque_use([r["torques"] for r in by_part["default"]
                                                  if r["agent"] == a]) for a in agents_run}
    torques |= {f"stretch to {args.stretch:.2f} m/s": r["torques"]
                for r in by_part["stretch"]}
    torques |= {f"variants {a}": merge_torque_use([r["torques"] for r in by_part["variant"]
                                                   if r["agent"] == a]) for a in variant_agents}
    if torques:
        torques["all episodes"] = merge_torque_use([r["torques"] for r in results])
        print_torques(torques)
    out["torques"] = torques

    out["stretch"] = None
    for res in by_part["stretch"]:
        top, at, running = running_top(res["rows"], h_star)
        out["stretch"] = {"target": args.stretch, "strides": res["strides"],
                          "of": res["strides_planned"], "status": res["status"],
                          "top_apex_speed": top, "top_at_stride": at,
                          "running_strides": running, "torques": res["torques"]}
        s = out["stretch"]
        print(f"\n6. stretch 1.00 -> {args.stretch:.2f} m/s (deadbeat_energy): top apex "
              f"speed {top:.3f} m/s at stride {at} ({running} strides with the apex within "
              f"{100 * RUNNING_APEX_TOL:.0f} cm of h*), {s['strides']} strides of {s['of']} "
              f"run, {s['status']}; peak torque ratios " + ", ".join(
                  f"{g} {res['torques']['groups'][g]['peak_ratio']:.2f}" for g in JOINT_GROUPS))

    out["variants"] = {a: variants_summary([r for r in by_part["variant"] if r["agent"] == a],
                                           args.schedule, args.hold, h_star)
                       for a in variant_agents}
    if out["variants"]:
        print_variants(out["variants"], args.variant_starts, args.variant_leads)

    out["episodes"] = results
    return out


def slow_end_gait(params, speed: float, angle: float) -> dict[str, float]:
    """Flight, landing speed, compression, peak force and stance of the fixed point."""
    from slip_gym.slip.analysis import fixed_point_flight
    from slip_gym.slip.return_map import stride_trajectory

    tr = stride_trajectory(speed, angle, params)
    stance = tr.phase == 1
    leg = np.hypot(tr.position[stance, 0] - tr.foot_x, tr.position[stance, 1])
    compression = params.rest_length - float(leg.min())
    flight = fixed_point_flight(speed, angle, params)
    return {
        "flight_s": flight,
        "landing_speed": 0.5 * params.gravity * flight,
        "compression_m": compression,
        "peak_force_n": params.stiffness * compression,
        "stance_s": tr.liftoff_time - tr.touchdown_time,
    }


def one_metre_window(params, min_flight: float, span: float = 1.0) -> dict | None:
    """The window ``[v_hi - span, v_hi]`` of fixed points (``v_hi`` the fastest with
    ``min_flight``), or None when the fixed points do not reach that far down."""
    from slip_gym.slip.analysis import fixed_point_curve

    curve = fixed_point_curve(params, np.radians(np.arange(55.0, 89.51, 0.5)), min_flight)
    if not curve:
        return None
    v_hi, a_hi = curve[-1].speed, curve[-1].angle
    low = [fp for fp in curve if fp.speed >= v_hi - span]
    if curve[0].speed > v_hi - span or not low:
        return None
    v_lo, a_lo = low[0].speed, low[0].angle
    return {"v_lo": v_lo, "v_hi": v_hi, "angle_lo_deg": math.degrees(a_lo),
            "angle_hi_deg": math.degrees(a_hi), **slow_end_gait(params, v_lo, a_lo)}


def template_table(min_flight: float, mass: float, l0: float) -> list[dict]:
    from slip_gym.slip.params import SlipParams

    rows = []
    for k in (4000.0, 6000.0, 8000.0, 10000.0, 15000.0, 20000.0, 25000.0):
        for h in np.arange(-0.04, 0.081, 0.01):
            energy = round(mass * 9.81 * (l0 + h) + 0.5 * mass, 1)
            p = SlipParams(mass=mass, stiffness=k, rest_length=l0, gravity=9.81, energy=energy)
            w = one_metre_window(p, min_flight)
            if w is not None:
                rows.append({"stiffness": k, "energy": energy, "h_at_1ms": round(float(h), 3),
                             **w})
    rows.sort(key=lambda r: r["flight_s"])
    return rows


def run_config_with(stiffness: float, energy: float):
    """configs/humanoid/g1_run.yaml with another template stiffness and energy (the
    parameters of no named SLIP set)."""
    import dataclasses

    from slip_gym.controllers.running import load_run_config

    config = load_run_config(ROOT / "configs" / "humanoid" / "g1_run.yaml")
    slip = config.humanoid.slip.replace(stiffness=float(stiffness), energy=float(energy))
    return dataclasses.replace(
        config, humanoid=dataclasses.replace(config.humanoid, slip=slip, slip_set=None))


def robot_episode(config, agent, targets: list[float], hold: int) -> dict:
    """Deadbeat-placed strides on the G1 through the schedule; figures as printed."""
    from slip_gym.controllers.running import G1Runner
    from slip_gym.robots import g1

    runner = G1Runner(config, initial_speed=targets[0])
    waist = list(g1.JOINT_NAMES).index("waist_pitch_joint")
    schedule = [v for v in targets for _ in range(hold)]
    errors, z_above, waist_sat, stance_ticks, ok = [], [], 0, 0, 0
    status = "ok"
    for i, target in enumerate(schedule):
        v, _ = runner.apex_state()
        angle = float(agent.touchdown_angle(float(v), float(target)))
        n0 = len(runner.log.t)
        stride = runner.run_stride(angle)
        mode = np.asarray(runner.log.mode[n0:]) == 1
        if mode.any():
            com = np.asarray(runner.log.com[n0:])[mode]
            ref = np.asarray(runner.log.com_ref[n0:])[mode]
            tau = np.asarray(runner.log.tau[n0:])[mode, waist]
            z_above.append(float(np.nanmax(com[:, 2] - ref[:, 2])))
            waist_sat += int(np.sum(np.abs(tau) >= 0.99 * runner.limits[waist]))
            stance_ticks += int(mode.sum())
        if stride.status != "ok":
            status = stride.status
            break
        ok += 1
        if i % hold >= 2:
            errors.append(abs(stride.next_apex_speed - target) / target)
    return {
        "targets": targets, "strides": len(schedule), "strides_ok": ok, "end": status,
        "error_mean_pct": 100.0 * float(np.mean(errors)) if errors else math.nan,
        "com_above_template_m": float(np.mean(z_above)) if z_above else math.nan,
        "waist_pitch_saturated": waist_sat / stance_ticks if stance_ticks else math.nan,
    }


def robot_table(pairs: list[tuple[float, float]], min_flight: float, hold: int) -> list[dict]:
    from tqdm import tqdm

    from slip_gym import agents

    rows = []
    bar = tqdm(total=4 * len(pairs), desc="robot episodes", unit="episode")
    for stiffness, energy in pairs:
        config = run_config_with(stiffness, energy)
        p = config.humanoid.slip
        window = one_metre_window(p, min_flight)
        if window is None:
            rows.append({"stiffness": stiffness, "energy": energy, "window": None})
            bar.update(4)
            continue
        hi = math.floor(window["v_hi"] * 100.0) / 100.0  # inside the window
        lo, mid = hi - 1.0, hi - 0.5
        agent = agents.make("deadbeat", params=p, angle_min_deg=window["angle_hi_deg"] - 3.0,
                            angle_max_deg=89.5, speed_min=0.05, speed_max=hi + 0.3)
        episodes = {}
        for name, targets in (("low", [lo]), ("mid", [mid]), ("high", [hi]),
                              ("schedule", [mid, hi, lo])):
            episodes[name] = robot_episode(config, agent, targets, hold)
            bar.update(1)
        rows.append({"stiffness": stiffness, "energy": energy, "window": window,
                     "episodes": episodes})
    bar.close()
    return rows


def conservative(args: argparse.Namespace) -> dict:
    """The conservative templates' 1 m/s windows and the G1 on them (module
    docstring, ``--conservative``): prints the tables, returns the figures."""
    from slip_gym.controllers.running import load_run_config

    shipped = load_run_config().humanoid.slip
    print(f"G1 template mass {shipped.mass} kg, l0 {shipped.rest_length} m; 1 m/s windows "
          f"of fixed points with >= {args.min_flight * 1e3:.0f} ms flight at the fast end, "
          "shortest slow-end flight first:")
    table = template_table(args.min_flight, shipped.mass, shipped.rest_length)
    print(f"{'k N/m':>7}{'E J':>7}{'v_lo':>6}{'v_hi':>6}{'a_lo':>6}{'a_hi':>6}{'flight':>8}"
          f"{'v_land':>7}{'compr':>7}{'F_peak':>7}{'stance':>8}")
    for r in table[: args.top]:
        print(f"{r['stiffness']:>7.0f}{r['energy']:>7.1f}{r['v_lo']:>6.2f}{r['v_hi']:>6.2f}"
              f"{r['angle_lo_deg']:>6.1f}{r['angle_hi_deg']:>6.1f}{r['flight_s'] * 1e3:>6.0f}ms"
              f"{r['landing_speed']:>7.2f}{r['compression_m'] * 100:>5.1f}cm"
              f"{r['peak_force_n']:>6.0f}N{r['stance_s'] * 1e3:>6.0f}ms")

    pairs = [tuple(float(x) for x in s.split(":")) for s in args.robot]
    robot = robot_table(pairs, args.min_flight, args.hold) if pairs else []
    if robot:
        print("\nThe G1 with deadbeat on each template (strides ok / strides, mean error "
              "after 2 settling strides, CoM above the template's stance, waist pitch at its "
              "limit):")
    for row in robot:
        if row["window"] is None:
            print(f"k={row['stiffness']:.0f} E={row['energy']:.1f}: no 1 m/s window")
            continue
        print(f"k={row['stiffness']:.0f} N/m E={row['energy']:.1f} J, window "
              f"{row['window']['v_lo']:.2f}-{row['window']['v_hi']:.2f} m/s:")
        for name, ep in row["episodes"].items():
            targets = " ".join(f"{v:.2f}" for v in ep["targets"])
            print(f"   {name:<9}[{targets}] {ep['strides_ok']:>2}/{ep['strides']:<3}"
                  f" err {ep['error_mean_pct']:5.1f} %"
                  f"  CoM above {100 * ep['com_above_template_m']:4.1f} cm"
                  f"  waist sat {100 * ep['waist_pitch_saturated']:3.0f} %  {ep['end']}")
    return {"templates": table, "robot": robot}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    counts = []  # options that must be >= 1

    def count(flag: str, default: int, text: str) -> None:
        parser.add_argument(flag, type=int, default=default, help=f"{text} (default {default})")
        counts.append(flag)

    parser.add_argument("--env", default=ENV_ID, metavar="ID",
                        help="a HumanoidRun version of the energy template (default "
                        f"{ENV_ID}); its SLIP set gives the agents, h* and the default "
                        "speeds (module docstring)")
    parser.add_argument("--agents", nargs="*", default=sorted([*BUILT, *TRAINED]),
                        help="agents of the default episodes, part 3 (default all five; "
                        "none: skip the part); a name is a folder of --agents-dir, "
                        f"{', '.join(BUILT)} are built when it is missing")
    parser.add_argument("--agents-dir", type=Path, default=None,
                        help="folder of agents saved for the env's SLIP set (g1_v2 on v2), "
                        "one sub-folder (agent.json) "
                        "each; inverse_net_energy and ppo_energy are skipped without it")
    parser.add_argument("--schedule-agents", nargs="*",
                        default=["inverse_net_energy", "deadbeat_energy"],
                        help="agents of the schedule episode, part 1 (default "
                        "inverse_net_energy deadbeat_energy; none: skip the part)")
    parser.add_argument("--schedule", type=float, nargs="+", default=None,
                        help="target speeds of part 1 [m/s], each held --hold strides; the "
                        "episode starts at an apex at the first (default 0.5 1.5 0.8 1.2 on "
                        "v2; on another --env lo hi lo+0.3(hi-lo) lo+0.7(hi-lo) of its SLIP "
                        "set's target band lo-hi, rounded to 0.05)")
    count("--hold", 10, "strides per target of the schedule, of the stretch's top speed, "
          "and (with --conservative) of each robot episode's targets")
    parser.add_argument("--steady-speeds", type=float, nargs="*", default=None,
                        help="speeds of the steady episodes, part 2 [m/s] (default 0.5 1.0 "
                        "1.5 on v2; on another --env lo (lo+hi)/2 hi of its target band, "
                        "rounded to 0.05; none: skip the part)")
    count("--steady-strides", 30, "strides per steady episode")
    parser.add_argument("--variant-starts", type=float, nargs="+", default=[-0.03, 0.0, 0.03],
                        help="part 7: start apex speeds of the schedule variants, as offsets "
                        "from the first target [m/s] (default -0.03 0 0.03)")
    parser.add_argument("--variant-leads", type=int, nargs="*", default=[8, 10, 12],
                        help="part 7: strides at the first target before the first change, "
                        "one variant each with every start (default 8 10 12; none: skip "
                        "the part)")
    count("--seeds", 20, "default episodes per agent, part 3")
    parser.add_argument("--seed0", type=int, default=0, help="first seed of part 3")
    count("--strides", 60, "strides per default episode")
    parser.add_argument("--stretch", type=float, default=None, metavar="V",
                        help="part 6: ramp from 1.0 m/s to V [m/s] (> 1) at the policy's "
                        "speed step, then --hold strides at V; the env's target band is "
                        "widened up to V (default: off)")
    count("--workers", 1, "parallel episode processes (spawned); each episode's RTF is "
          "its own process's CPU time")
    parser.add_argument("--plot", type=Path, default=None, metavar="PATH.png",
                        help="part 4: write the schedule plot here (PNG)")
    parser.add_argument("--json", type=Path, default=None,
                        help="write every figure (and every stride's info) here, atomically")
    parser.add_argument("--conservative", action="store_true",
                        help="measure the conservative templates' 1 m/s windows and the G1 "
                        "on them instead (the options below)")
    parser.add_argument("--min-flight", type=float, default=0.045,
                        help="--conservative: flight [s] the fast end of a window must keep "
                        "(default 0.045: 30 ms on the robot with a margin)")
    parser.add_argument("--robot", nargs="*", default=["15000:239.4", "10000:236.1",
                                                       "6000:232.9", "4000:229.6"],
                        help="--conservative: templates K:E [N/m:J] the G1 runs with "
                        "deadbeat (default: the shipped template and three softer ones; "
                        "none: skip)")
    count("--top", 12, "--conservative: template windows to print")
    args = parser.parse_args()
    try:
        args.slip_set = resolve_env(args.env)
    except ValueError as err:
        print(f"{parser.prog}: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    schedule, steady = band_defaults(args.slip_set)
    if args.schedule is None:
        args.schedule = schedule
    if args.steady_speeds is None:
        args.steady_speeds = steady
    for flag in counts:
        value = getattr(args, flag[2:].replace("-", "_"))
        if value < 1:
            parser.error(f"{flag} must be >= 1, got {value}")
    for v in [*args.schedule, *args.steady_speeds,
              *(args.schedule[0] + o for o in args.variant_starts)]:
        if not (math.isfinite(v) and v > 0):
            parser.error(f"speeds (and the first target plus each --variant-starts) must be "
                         f"finite and > 0 m/s, got {v}")
    for lead in args.variant_leads:
        if lead < 1:
            parser.error(f"--variant-leads must be >= 1, got {lead}")
    if args.stretch is not None and not (math.isfinite(args.stretch) and args.stretch > 1.0):
        parser.error(f"--stretch must be a speed above the start's 1.0 m/s, got {args.stretch}")
    if args.plot is not None and args.plot.suffix.lower() != ".png":
        parser.error(f"--plot must name a .png file, got {args.plot}")
    os.environ.setdefault("MUJOCO_GL", "egl")

    figures = conservative(args) if args.conservative else measure_span(args)
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(strict_json(figures), indent=1, default=float))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
