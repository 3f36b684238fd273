"""How fast the G1 runs: ramp the target speed up stride by stride until the robot falls,
and report the top running speed, its Froude number and the joint limits that bind.

Each episode runs ``gymnasium.make(--env)`` (default ``slip_gym/HumanoidRun-v2``; any
``HumanoidRun`` version; ``--run-config PATH`` and ``--params SET`` are passed to the env,
so a draft controller config is ramped the same way, the run config's ``slip_set``
matching ``--params``) with its band widened to the ramp, ``target_band=(start, top)``
and ``speed_range`` over the start apexes, from ``reset(seed=i, options={"apex_speed":
start_i, "target_schedule": [...]})``. The target of stride ``k`` (0-based) is
``min(--start + (k + 1) --step, --top)``: raised by ``--step`` a stride (default the energy
policy's ``speed_step``, else 0.1 m/s), then held at the top until the first failed stride
(``info["status"] != "ok"``) or ``--strides`` strides.

Top target. On the energy template the apex energy is at most the SLIP set's ceiling
``E_max``, so an apex at the policy's height ``h*`` moves at most
``v_max = sqrt(2 (E_max / m - g h*))`` (2.0 m/s on v2's ``g1_v2``); on the conservative
template an apex whose height ``(E - m v^2 / 2) / (m g)`` is below the lowest touchdown
height ``l0 sin(angle_min)`` touches down on no leg. ``--top`` defaults to that ceiling and
is clipped to it (the output says so).

Episodes (``--seeds N``). With the start and the targets given, an episode does not depend
on the reset's seed, so episode ``i`` starts at ``--start`` plus an offset: 0, +d, -d, +2d,
-2d, ... with ``d = --offset`` m/s (as ``tools/calibrate_run_feedforward.py`` varies its
starts). ``--workers N`` runs them in N spawned processes, with a progress bar.

Figures, per episode and over all:

- **top speed**: the largest next apex speed of a *running* stride, one that completes
  with its apex within 2 cm of the template's apex height (``h*``; conservative: the
  template's height at that apex speed), counted up to the first stride that is not one
  (:func:`~slip_gym.compare.humanoid_figures.running_top`: a collapsing robot lands lower
  and faster), and its Froude number ``v^2 / (g l0)`` (``l0`` the template's rest length,
  ``g`` its gravity);
- **end**: the failed stride (1-based), its status (the cause: ``fall_trunk_tilt``,
  ``fall_pelvis_height``, ``fall_body_contact``, ``backward``, ``timeout``), its target and
  the apex speed it started from; ``none`` when all ``--strides`` completed;
- **limits**, per joint of ``g1.JOINT_NAMES``: the share of stance ticks at >= 99 % of the
  URDF effort limit (``|tau|`` of the runner's per-tick log) and of the URDF velocity limit
  (``|qd|``, the logged joint speeds after each tick; ``g1.velocity_limits()``), the share
  of every tick at the velocity limit (a swing leg moves fastest in the other leg's stance
  and in flight), and the peaks ``max |tau| / limit`` and ``max |qd| / limit`` over every
  tick; over the running strides (``running``) and over the whole episode with its failed
  stride (``episode``). A torque limit *binds* where at least :data:`BINDING_SHARE` (5 %)
  of the stance ticks are at it, a velocity limit where that share of every tick is;
- **timing** per stride: ``flight_time`` (both soles unloaded within the stride, from
  ``info``), ``stance_time``, the swing leg's ``swing_time`` (its own lift-off to its
  touchdown) and ``placing_time`` (the other leg's lift-off to this touchdown: the flight
  in which the swing sole moves to the touchdown point); ``near_top``: their means over the
  running strides whose next apex is within :data:`NEAR_TOP` of the top speed.

``--agent`` (default ``deadbeat``: the deadbeat agent of the env's template, built with
``slip_gym.agents.make(name, env=env)`` and the agent's config file; ``deadbeat_energy`` on
v2) or a saved agent ``--agents-dir/<name>`` (loaded for the env: refused for another
template, SLIP or energy policy). ``--json PATH`` writes every figure and every stride;
``--plot PATH.png`` the apex speed and the target per stride (top) and the per-joint limit
shares of the running strides (bottom).

    MUJOCO_GL=egl nice -n 5 taskset -c 1 .venv/bin/python benchmarks/bench_humanoid_ramp.py \\
        --seeds 3 --json /tmp/ramp_v2.json

(50 s on one core of a loaded machine: every episode fell within six strides.)
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from bench_humanoid_robust import run_jobs  # the episode pool (spawned, progress bar)

from slip_gym.compare.humanoid_figures import (
    AT_LIMIT,
    RUNNING_APEX_TOL,
    merge_torque_use,
    running_top,
    strict_json,
    torque_use,
)
from slip_gym.io import atomic_write_text

ENV_ID = "slip_gym/HumanoidRun-v2"
#: the share of the running strides' stance ticks at a limit from which it binds
BINDING_SHARE = 0.05
#: the strides "near the top": a next apex speed within this of the top speed [m/s]
NEAR_TOP = 0.05
#: the ramp's step without an energy policy [m/s a stride]
PLANAR_STEP = 0.1
#: per-stride info keys kept
STRIDE_KEYS = ("target_speed", "next_apex_speed", "slip_prediction", "touchdown_angle",
               "apex_height", "flight_time", "stance_time", "peak_torque_ratio",
               "peak_ground_force", "qp_failures", "joint_limit_fallbacks")
#: the timing figures of a stride (:func:`stride_timing` and ``info``) [s]
TIMING_KEYS = ("flight_time", "stance_time", "swing_time", "placing_time")


def make_env(env_id: str, run_config: str | None, params: str | None,
             **kwargs: Any) -> Any:
    """``gymnasium.make(env_id)`` with the run config and SLIP set given (None: the
    version's) and ``kwargs``."""
    import gymnasium as gym

    import slip_gym  # noqa: F401  (registers the envs)

    given = {k: v for k, v in (("run_config", run_config), ("params", params))
             if v is not None}
    return gym.make(env_id, **given, **kwargs)


def ramp_ceiling(env: Any) -> tuple[float, str]:
    """The largest apex speed [m/s] the env's template runs at and why: the energy
    template's ``sqrt(2 (E_max / m - g h*))``, the conservative template's apex at the
    lowest touchdown height ``l0 sin(angle_min)``."""
    u = env.unwrapped
    p = u.slip_params
    policy = getattr(u, "policy", None)
    if policy is not None:
        h, why = policy.apex_height, (f"the energy ceiling {p.energy:.1f} J at the policy's "
                                      f"apex height h* = {policy.apex_height:.3f} m")
    else:
        alpha = float(u.action_space.low[0])
        h = p.rest_length * math.sin(alpha)
        why = (f"the template's energy {p.energy:.1f} J with the apex at the lowest "
               f"touchdown height l0 sin({math.degrees(alpha):.1f} deg) = {h:.3f} m")
    room = p.energy / p.mass - p.gravity * h
    if room <= 0.0:
        raise ValueError(f"{u.version.name}: no apex above {h:.3f} m ({why})")
    return math.sqrt(2.0 * room), why


def ramp_schedule(start: float, step: float, top: float, strides: int) -> list[float]:
    """Targets [m/s] of ``strides`` strides: ``min(start + (k + 1) step, top)``."""
    return [min(start + (k + 1) * step, top) for k in range(strides)]


def start_offsets(n: int, offset: float) -> list[float]:
    """``0, +d, -d, +2d, -2d, ...`` (``n`` of them, ``d = offset`` [m/s])."""
    return [(1 if i % 2 else -1) * ((i + 1) // 2) * offset for i in range(n)]


def froude(speed: float, params: Any) -> float:
    """``v^2 / (g l0)`` of the template ``params``."""
    return speed * speed / (params.gravity * params.rest_length)


def running_heights(rows: list[dict], env: Any) -> float | list[float]:
    """The apex height [m] a running stride ends at: the energy policy's ``h*``; on the
    conservative template, its apex height at each stride's next apex speed (NaN where
    none)."""
    u = env.unwrapped
    policy = getattr(u, "policy", None)
    if policy is not None:
        return policy.apex_height
    return [float(u.slip_params.apex_height(r["next_apex_speed"]))
            if math.isfinite(r["next_apex_speed"]) else math.nan for r in rows]


def stride_timing(strides: list[Any]) -> list[dict[str, float]]:
    """Per stride of the runner (:class:`~slip_gym.controllers.running.Stride`): the
    touchdown leg's ``swing_time`` (its latest lift-off to this touchdown) and
    ``placing_time`` (the latest lift-off of any leg to this touchdown) [s]; NaN without
    that lift-off (the start drops from an apex with both soles in the air) or without a
    touchdown."""
    lifted: dict[str, float] = {}
    last = math.nan
    out = []
    for s in strides:
        out.append({"swing_time": s.t_touchdown - lifted.get(s.side, math.nan),
                    "placing_time": s.t_touchdown - last})
        if math.isfinite(s.t_liftoff):
            lifted[s.side] = last = s.t_liftoff
    return out


def resolve_agent_name(name: str, env: Any) -> str:
    """The agent of ``name``'s algorithm for the env's template (``deadbeat`` ->
    ``deadbeat_energy`` on v2); another template's agent is refused."""
    from slip_gym import agents
    from slip_gym.agents.base import env_template

    return agents.agent_for_template(name, env_template(env), "--agent")


def ramp_agent(name: str, agents_dir: Path | None, env: Any, params: str | None) -> Any:
    """``agents_dir/<agent>`` (the template's agent of ``name``, else ``name``) loaded
    for ``env``, or the agent built with ``agents.make(agent, env=env)`` and the config
    file of the SLIP set (``params``, else the run config's) or ``configs/agents/``."""
    from slip_gym import agents
    from slip_gym.config import CONFIG_DIR, slip_agent_config

    kind = resolve_agent_name(name, env)
    if agents_dir is not None:
        for folder in dict.fromkeys((agents_dir / kind, agents_dir / name)):
            if (folder / "agent.json").is_file():
                return agents.load(folder, env=env)
    file = slip_agent_config(params or env.unwrapped.PARAMS, kind)
    if file is None and (CONFIG_DIR / "agents" / f"{kind}.yaml").is_file():
        file = CONFIG_DIR / "agents" / f"{kind}.yaml"
    config = {} if file is None else agents.load_agent_config(kind, file)
    return agents.make(kind, env=env, **config)


#: the figures of :func:`limit_use`: torques and speeds over the stance ticks, speeds
#: over every tick
USES = ("torque", "speed", "speed_all")


def limit_use(tau: np.ndarray, qd: np.ndarray, stance: np.ndarray) -> dict:
    """Per joint (:func:`torque_use`): the peak ratios over the ticks given, the stance
    ticks at >= :data:`AT_LIMIT` of the effort limit (``torque``) and of the velocity
    limit (``speed``), and every tick at the velocity limit (``speed_all``, its
    ``stance_ticks`` the ticks: a swing leg moves fastest in the other leg's stance and in
    flight)."""
    from slip_gym.robots import g1

    effort = np.array([g1.effort_limits()[n] for n in g1.JOINT_NAMES])
    speed = np.array([g1.velocity_limits()[n] for n in g1.JOINT_NAMES])
    return {"torque": torque_use(tau, stance, effort), "speed": torque_use(qd, stance, speed),
            "speed_all": torque_use(qd, np.ones(len(qd), dtype=bool), speed)}


def merge_limit_use(uses: list[dict]) -> dict:
    """:func:`limit_use` over several episodes (peaks the largest, ticks summed)."""
    return {k: merge_torque_use([u[k] for u in uses]) for k in USES}


def limit_table(use: dict) -> list[dict]:
    """Per joint: ``torque_share`` and ``speed_share`` (of the stance ticks at the
    limit), ``speed_share_all`` (of every tick) and the peak ratios, the most used
    first."""
    rows = []
    for name, t in use["torque"]["joints"].items():
        s, a = use["speed"]["joints"][name], use["speed_all"]["joints"][name]
        stance = max(use["torque"]["stance_ticks"], 1)
        rows.append({"joint": name, "torque_share": t["at_limit_ticks"] / stance,
                     "torque_peak": t["peak_ratio"], "speed_share": s["at_limit_ticks"] / stance,
                     "speed_share_all": a["at_limit_ticks"] / max(use["speed_all"]
                                                                  ["stance_ticks"], 1),
                     "speed_peak": s["peak_ratio"]})
    rows.sort(key=lambda r: (max(r["torque_share"], r["speed_share_all"]),
                             max(r["torque_peak"], r["speed_peak"])), reverse=True)
    return rows


def binding(use: dict) -> list[str]:
    """The limits that bind: ``<joint> torque`` with at least :data:`BINDING_SHARE` of
    the stance ticks at the effort limit, ``<joint> speed`` with that share of every tick
    at the velocity limit; the most used first."""
    found = [(share, f"{r['joint']} {kind}") for r in limit_table(use)
             for kind, share in (("torque", r["torque_share"]),
                                 ("speed", r["speed_share_all"])) if share >= BINDING_SHARE]
    return [name for _, name in sorted(found, key=lambda x: -x[0])]


def near_top(rows: list[dict], n_running: int, top: float) -> dict[str, float]:
    """Means of :data:`TIMING_KEYS` [s] over the first ``n_running`` strides whose next
    apex is within :data:`NEAR_TOP` of ``top`` (and how many)."""
    near = [r for r in rows[:n_running] if r["next_apex_speed"] >= top - NEAR_TOP]
    out: dict[str, float] = {"strides": len(near)}
    for k in TIMING_KEYS:
        values = [r[k] for r in near if math.isfinite(r[k])]
        out[k] = float(np.mean(values)) if values else math.nan
    return out


def episode(job: dict) -> dict:
    """One ramp episode of ``job`` (:func:`ramp_jobs`): per stride the info of
    :data:`STRIDE_KEYS`, the timing and the running flag; the top speed, its Froude
    number, the end and the limit use (module docstring)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = make_env(job["env"], job["run_config"], job["params"],
                   max_episode_steps=len(job["schedule"]), **job["env_kwargs"])
    agent = ramp_agent(job["agent"], job["agents_dir"], env, job["params"])
    obs, _ = env.reset(seed=job["seed"], options={"apex_speed": job["start"],
                                                  "target_schedule": job["schedule"]})
    infos, starts, done = [], [], False
    while not done:  # until a failed stride or the TimeLimit at len(schedule)
        starts.append(float(obs[0]))
        obs, _, terminated, truncated, info = env.step(agent.predict(obs,
                                                                     deterministic=True)[0])
        infos.append(info)
        done = terminated or truncated
    runner = env.unwrapped.runner
    log = runner.log
    t, stance = np.asarray(log.t), np.asarray(log.mode) == 1
    tau, qd = np.asarray(log.tau), np.asarray(log.qd)
    timing = stride_timing(runner.strides)
    rows = [{"stride": i + 1, "apex_speed": v, **{k: float(info[k]) for k in STRIDE_KEYS},
             **tm, "status": info["status"]}
            for i, (v, info, tm) in enumerate(zip(starts, infos, timing, strict=True))]
    heights = running_heights(rows, env)
    top, at, n_running = running_top(rows, heights)
    for r in rows:
        r["running"] = r["stride"] <= n_running
    params = env.unwrapped.slip_params
    # the running strides' ticks: up to the end of the last one
    end = runner.strides[n_running - 1].t_end if n_running else -math.inf
    window = t <= end + 1e-9
    failed = next((r for r in rows if r["status"] != "ok"), None)
    env.close()
    return {
        "seed": job["seed"], "start": job["start"], "offset": job["offset"],
        "rows": rows, "strides": sum(r["status"] == "ok" for r in rows),
        "strides_planned": len(job["schedule"]),
        "top_apex_speed": top, "top_at_stride": at, "top_froude": froude(top, params),
        "running_strides": n_running,
        "fell": failed is not None,
        "end": None if failed is None else {
            "stride": failed["stride"], "status": failed["status"],
            "target_speed": failed["target_speed"], "apex_speed": failed["apex_speed"]},
        "near_top": near_top(rows, n_running, top),
        "limits": {"running": limit_use(tau[window], qd[window], stance[window]),
                   "episode": limit_use(tau, qd, stance)},
        "sim_time": float(runner.t),
    }


def ramp_jobs(args: argparse.Namespace, top: float) -> list[dict]:
    """One job per episode of ``--seeds``: the start, the target schedule, the env."""
    schedule = ramp_schedule(args.start, args.step, top, args.strides)
    offsets = start_offsets(args.seeds, args.offset)
    starts = [args.start + o for o in offsets]
    env_kwargs = {"target_band": (min(args.start, top), top),
                  "speed_range": (min(starts), max(max(starts), top))}
    return [{"env": args.env, "run_config": args.run_config, "params": args.params,
             "agent": args.agent, "agents_dir": args.agents_dir, "seed": args.seed0 + i,
             "start": v0, "offset": o, "schedule": schedule, "env_kwargs": env_kwargs}
            for i, (v0, o) in enumerate(zip(starts, offsets, strict=True))]


def summarise(results: list[dict], params: Any) -> dict:
    """Over all episodes: the top speed (the largest of the episodes' tops) and its
    Froude number, the tops, the falls and their causes, the limits and those that bind,
    the timing near the top (means over the episodes' near-top means)."""
    tops = [r["top_apex_speed"] for r in results if math.isfinite(r["top_apex_speed"])]
    top = max(tops, default=math.nan)
    running = merge_limit_use([r["limits"]["running"] for r in results])
    whole = merge_limit_use([r["limits"]["episode"] for r in results])
    near = {k: float(np.nanmean([r["near_top"][k] for r in results]))
            if any(math.isfinite(r["near_top"][k]) for r in results) else math.nan
            for k in TIMING_KEYS}
    return {
        "episodes": len(results), "top_apex_speed": top, "top_froude": froude(top, params),
        "top_apex_speeds": [r["top_apex_speed"] for r in results],
        "top_apex_speed_min": min(tops, default=math.nan),
        "top_apex_speed_median": float(np.median(tops)) if tops else math.nan,
        "falls": sum(r["fell"] for r in results),
        "end_statuses": sorted({r["end"]["status"] for r in results if r["fell"]}),
        "fall_strides": [r["end"]["stride"] if r["fell"] else None for r in results],
        "near_top": near,
        "limits": {"running": running, "episode": whole},
        "joints_running": limit_table(running), "joints_episode": limit_table(whole),
        "binding_running": binding(running), "binding_episode": binding(whole),
    }


def fmt(x: float, spec: str = ".3f") -> str:
    return format(x, spec) if isinstance(x, int | float) and math.isfinite(x) else "-"


def ms(seconds: float) -> str:
    """``seconds`` in whole milliseconds (``-`` for NaN)."""
    return f"{1e3 * seconds:.0f}ms" if math.isfinite(seconds) else "-"


def print_report(out: dict, show_joints: int) -> None:
    ramp, s = out["ramp"], out["summary"]
    print(f"\n{out['env']} ({out['agent']}, SLIP set {out['slip_set']}, l0 "
          f"{out['rest_length']:.3f} m): from an apex at {ramp['start']:.2f} m/s (+ offsets "
          f"{', '.join(f'{o:+.2f}' for o in ramp['offsets'])}) the target rises "
          f"{ramp['step']:.2f} m/s a stride to {ramp['top']:.3f} m/s, then holds; up to "
          f"{ramp['strides']} strides")
    print(f"ceiling {ramp['ceiling']:.3f} m/s: {ramp['ceiling_reason']}"
          + (f"; --top {ramp['top_asked']:.3f} clipped to it" if ramp["clipped"] else ""))
    print(f"running strides: apex within {100 * RUNNING_APEX_TOL:.0f} cm of the template's "
          f"apex height; near the top: next apex within {NEAR_TOP:.2f} m/s of the top")
    print(f"{'ep':>3}{'start':>7}{'top v':>8}{'Fr':>6}{'at':>4}{'run':>5}{'end':>5}  "
          f"{'status':<20}{'flight':>8}{'stance':>8}{'swing':>8}{'placing':>8}  binding")
    for i, r in enumerate(out["episodes"]):
        end = r["end"] or {"stride": "-", "status": "none"}
        nt = r["near_top"]
        print(f"{i:>3}{r['start']:>7.2f}{fmt(r['top_apex_speed']):>8}"
              f"{fmt(r['top_froude'], '.2f'):>6}{r['top_at_stride'] or '-':>4}"
              f"{r['running_strides']:>5}{end['stride']:>5}  {end['status']:<20}"
              + "".join(f"{ms(nt[k]):>8}" for k in TIMING_KEYS)
              + "  " + ", ".join(binding(r["limits"]["running"])[:3]))
    nt = s["near_top"]
    print(f"all: top {fmt(s['top_apex_speed'])} m/s (Froude {fmt(s['top_froude'], '.3f')}; "
          f"episodes' tops {', '.join(fmt(v) for v in s['top_apex_speeds'])}), falls "
          f"{s['falls']}/{s['episodes']} ({', '.join(s['end_statuses']) or 'none'}); near "
          f"the top: " + ", ".join(f"{k.replace('_time', '')} {ms(nt[k])}"
                                   for k in TIMING_KEYS))
    best = max(range(len(out["episodes"])),
               key=lambda i: np.nan_to_num(out["episodes"][i]["top_apex_speed"], nan=-1.0))
    print(f"\nper stride, episode {best} (the fastest): swing = the touchdown leg's lift-off "
          "to its touchdown, placing = the other leg's lift-off to it, flight = both soles "
          "unloaded within the stride")
    print(f"{'k':>3}{'target':>8}{'apex v':>8}{'next v':>8}{'next z':>8}{'run':>5}"
          + "".join(f"{k.removesuffix('_time'):>9}" for k in TIMING_KEYS) + "  status")
    for r in out["episodes"][best]["rows"]:
        print(f"{r['stride']:>3}{r['target_speed']:>8.2f}{r['apex_speed']:>8.3f}"
              f"{fmt(r['next_apex_speed']):>8}{fmt(r['apex_height']):>8}"
              f"{'yes' if r['running'] else 'no':>5}"
              + "".join(f"{ms(r[k]):>9}" for k in TIMING_KEYS)
              + f"  {r['status']}")
    # the whole episodes differ from their running strides where a stride was not one
    labels = ["running"] + (["episode"] if any(r["running_strides"] < len(r["rows"])
                                               for r in out["episodes"]) else [])
    for label in labels:
        rows = s[f"joints_{label}"]
        use = s["limits"][label]
        what = ("the running strides" if label == "running"
                else "the whole episodes (with the strides that were not running)")
        print(f"\nlimits over {what} of all episodes "
              f"({use['torque']['stance_ticks']} stance ticks of {use['speed_all']['stance_ticks']}"
              f"; share at >= {100 * AT_LIMIT:.0f} % of the limit; peak |x| / limit over "
              f"every tick), the {show_joints} most used joints:")
        print(f"{'joint':<28}{'tau stance':>11}{'tau peak':>9}{'qd stance':>10}{'qd all':>8}"
              f"{'qd peak':>9}")
        for r in rows[:show_joints]:
            print(f"{r['joint']:<28}{100 * r['torque_share']:>10.1f}%{r['torque_peak']:>9.2f}"
                  f"{100 * r['speed_share']:>9.1f}%{100 * r['speed_share_all']:>7.1f}%"
                  f"{r['speed_peak']:>9.2f}")
        print(f"binding (torque: >= {100 * BINDING_SHARE:.0f} % of the stance ticks; speed: "
              f"of every tick): " + (", ".join(s[f"binding_{label}"]) or "none"))


def plot_ramp(out: dict, path: Path, show_joints: int) -> None:
    """Apex speed and target per stride, one colour per episode, running strides filled
    (top); the running strides' per-joint limit shares, the most used joints (bottom)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from slip_gym.plots import save_figure

    fig, (top, bars) = plt.subplots(2, 1, figsize=(9, 7.5), dpi=110, height_ratios=(3, 2))
    longest = max(out["episodes"], key=lambda r: len(r["rows"]))
    n = [r["stride"] for r in longest["rows"]]
    top.step(n, [r["target_speed"] for r in longest["rows"]], "k--", where="mid", lw=1,
             label="target")
    top.axhline(out["ramp"]["ceiling"], color="0.6", lw=0.8, ls=":", label="ceiling")
    for (i, res), colour in zip(enumerate(out["episodes"]), plt.rcParams["axes.prop_cycle"](),
                                strict=False):
        c = colour["color"]
        rows = res["rows"]
        x = [r["stride"] for r in rows]
        v = [r["next_apex_speed"] for r in rows]
        top.plot(x, v, "-", color=c, lw=1, label=f"ep {i}: start {res['start']:.2f} m/s")
        run = [(a, b) for a, b, r in zip(x, v, rows, strict=True) if r["running"]]
        other = [(a, b) for a, b, r in zip(x, v, rows, strict=True) if not r["running"]]
        if run:
            top.plot(*zip(*run, strict=True), "o", ms=4, color=c)
        if other:
            top.plot(*zip(*other, strict=True), "o", ms=4, mfc="none", color=c)
    top.set_xlabel("stride")
    top.set_ylabel("next apex speed [m/s]")
    top.set_title(f"{out['env']}: speed ramp (filled: running strides), top "
                  f"{fmt(out['summary']['top_apex_speed'], '.2f')} m/s")
    top.legend(fontsize=7)
    joints = out["summary"]["joints_running"][:show_joints]
    idx = np.arange(len(joints))
    bars.bar(idx - 0.2, [100 * r["torque_share"] for r in joints], 0.4,
             label="torque (of the stance ticks)")
    bars.bar(idx + 0.2, [100 * r["speed_share_all"] for r in joints], 0.4,
             label="speed (of every tick)")
    bars.set_xticks(idx, [r["joint"].removesuffix("_joint") for r in joints], rotation=30,
                    ha="right", fontsize=7)
    bars.set_ylabel(f"ticks at >= {100 * AT_LIMIT:.0f} %\nof the limit [%]")
    bars.set_title("running strides of all episodes", fontsize=9)
    bars.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def measure(args: argparse.Namespace) -> dict:
    """Build the env once for its template, run the episodes, print and return every
    figure."""
    import gymnasium as gym

    try:
        env = make_env(args.env, args.run_config, args.params)
    except (gym.error.Error, TypeError, ValueError) as err:
        raise SystemExit(f"--env {args.env} (--run-config {args.run_config}, --params "
                         f"{args.params}): {err}") from None
    u = env.unwrapped
    if getattr(u, "template_kind", None) not in ("planar", "energy"):
        raise SystemExit(f"--env {args.env}: the ramp runs a HumanoidRun version (a planar "
                         f"or energy template), got {type(u).__name__} "
                         f"({getattr(u, 'template_kind', None)})")
    ceiling, why = ramp_ceiling(env)
    policy = getattr(u, "policy", None)
    if args.step is None:
        args.step = policy.speed_step if policy is not None else PLANAR_STEP
    top_asked = ceiling if args.top is None else args.top
    top = min(top_asked, ceiling)
    if args.start + max(start_offsets(args.seeds, args.offset)) > ceiling or \
            args.start + min(start_offsets(args.seeds, args.offset)) <= 0.0:
        raise SystemExit(f"--start {args.start} with --offset {args.offset} leaves the "
                         f"speeds (0, {ceiling:.3f}] m/s of the ceiling ({why})")
    if top <= args.start:
        raise SystemExit(f"--top {top_asked:.3f} m/s (the ceiling {ceiling:.3f}) must lie above "
                         f"--start {args.start}")
    try:
        agent = resolve_agent_name(args.agent, env)
    except ValueError as err:  # TemplateMismatchError is one
        raise SystemExit(str(err)) from None
    params = u.slip_params
    slip_set = args.params or u.PARAMS
    env.close()
    results = run_jobs(ramp_jobs(args, top), args.workers, episode)
    out = {
        "env": args.env, "run_config": args.run_config, "slip_set": str(slip_set),
        "agent": agent, "rest_length": params.rest_length, "gravity": params.gravity,
        "apex_height_target": None if policy is None else policy.apex_height,
        "ramp": {"start": args.start, "offsets": start_offsets(args.seeds, args.offset),
                 "step": args.step, "top": top, "top_asked": top_asked,
                 "clipped": top_asked > ceiling, "ceiling": ceiling,
                 "ceiling_reason": why, "strides": args.strides},
        "binding_share": BINDING_SHARE, "at_limit": AT_LIMIT, "near_top_window": NEAR_TOP,
        "running_apex_tol": RUNNING_APEX_TOL,
        "episodes": results,
    }
    out["summary"] = summarise(results, params)
    print_report(out, args.joints)
    if args.plot is not None:
        plot_ramp(out, args.plot, args.joints)
        print(f"\nwrote {args.plot}")
    return out


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--env", default=ENV_ID,
                        help=f"a HumanoidRun version id (default {ENV_ID})")
    parser.add_argument("--run-config", default=None, metavar="PATH",
                        help="run config passed to the env (default the version's); its "
                        "slip_set must match --params")
    parser.add_argument("--params", default=None, metavar="SET",
                        help="SLIP set (name in configs/slip/ or YAML path) passed to the env "
                        "(default the run config's slip_set)")
    parser.add_argument("--agent", default="deadbeat",
                        help="agent: an algorithm (deadbeat, lookup_table, raibert, ...: the "
                        "one of the env's template) or a template's agent name; built, or "
                        "loaded from --agents-dir (default deadbeat)")
    parser.add_argument("--agents-dir", type=Path, default=None,
                        help="folder of saved agents: --agent is loaded from its sub-folder "
                        "of the template's agent name (deadbeat_energy) or of --agent "
                        "where one has an agent.json (default: build it)")
    parser.add_argument("--start", type=float, default=1.0,
                        help="apex speed the episodes start at and the ramp rises from "
                        "[m/s] (default 1.0)")
    parser.add_argument("--step", type=float, default=None,
                        help="target raised by this a stride [m/s] (default the energy "
                        f"policy's speed_step, else {PLANAR_STEP})")
    parser.add_argument("--top", type=float, default=None,
                        help="the ramp's last target, then held [m/s] (default and at most "
                        "the template's ceiling, see above)")
    parser.add_argument("--strides", type=int, default=40,
                        help="strides per episode at most (default 40)")
    parser.add_argument("--seeds", type=int, default=3,
                        help="episodes, each from its own start offset (default 3)")
    parser.add_argument("--seed0", type=int, default=0,
                        help="reset seed of the first episode, then +1 (default 0)")
    parser.add_argument("--offset", type=float, default=0.02,
                        help="start offsets 0, +d, -d, +2d, ... of the episodes [m/s] "
                        "(default 0.02)")
    parser.add_argument("--workers", type=int, default=1,
                        help="episodes run at a time, in spawned processes (default 1)")
    parser.add_argument("--joints", type=int, default=8,
                        help="joints shown in the tables and the plot, the most used "
                        "first (default 8; the JSON has all)")
    parser.add_argument("--json", type=Path, default=None, metavar="PATH",
                        help="write every figure and every stride here (atomically)")
    parser.add_argument("--plot", type=Path, default=None, metavar="PATH.png",
                        help="write the ramp plot here (PNG)")
    args = parser.parse_args(argv)
    for flag in ("strides", "seeds", "workers", "joints"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag} must be >= 1, got {getattr(args, flag)}")
    for flag in ("start", "step", "top"):
        v = getattr(args, flag)
        if v is not None and not (math.isfinite(v) and v > 0.0):
            parser.error(f"--{flag} must be a finite speed > 0 m/s, got {v}")
    if not (math.isfinite(args.offset) and args.offset >= 0.0):
        parser.error(f"--offset must be finite and >= 0 m/s, got {args.offset}")
    if args.plot is not None and args.plot.suffix.lower() != ".png":
        parser.error(f"--plot must name a .png file, got {args.plot}")
    if args.agents_dir is not None and not args.agents_dir.is_dir():
        parser.error(f"--agents-dir {args.agents_dir} is not a folder")
    return args


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    figures = measure(args)
    if args.json is not None:
        atomic_write_text(args.json, json.dumps(strict_json(figures), indent=1, default=float))
        print(f"wrote {args.json}")
    return figures


if __name__ == "__main__":
    main()
