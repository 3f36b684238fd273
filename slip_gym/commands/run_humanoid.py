"""``slip-gym run-humanoid``: the G1 in MuJoCo under the Placo whole-body controller.

``--mode stand`` stands (optionally absorbing a push at the pelvis); ``--mode hop`` hops
in place on both legs, each stance following the SLIP template of
``configs/humanoid/g1.yaml``; ``--mode run`` runs on ``--env`` (``HumanoidRun-v3`` by
default) with the strides placed by ``--agent`` (a name, built for the env's template, or
a saved agent directory of that template)
towards ``--targets``. ``--video`` records an mp4 through MuJoCo's offscreen
renderer (on a machine without a display and without ``MUJOCO_GL``, the first of EGL and
OSMesa that opens: :func:`~slip_gym.humanoid_media.select_gl_backend`); ``--viewer``
shows the run in MuJoCo's viewer in simulated time (the env's ``render_mode="human"``;
it needs a display); ``--plot`` writes a PNG of CoM height, contact phases and the SLIP
reference against the robot.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from slip_gym.commands import check_list, count, finite_float, positive_float
from slip_gym.humanoid_media import (
    LiveViewer,
    VideoRecorder,
    has_display,
    plot_run,
    plot_steering,
    plot_strides,
    select_gl_backend,
    summarise,
)

__all__ = ["MAX_SECONDS", "register"]

#: The longest ``--seconds`` [s] of simulated time: the run log grows by about 13 MB a
#: simulated second (measured in hop mode), so this keeps a run under about 1.6 GB.
MAX_SECONDS = 120.0


#: The humanoid env ``--mode run`` runs by default: the recommended one.
RUN_ENV = "slip_gym/HumanoidRun-v3"

def _seconds(text: str) -> float:
    """``--seconds``: a finite number in (0, MAX_SECONDS]."""
    value = positive_float(text)
    if value > MAX_SECONDS:
        raise argparse.ArgumentTypeError(
            f"must be at most {MAX_SECONDS:g} s, got {value:g} (the run log grows by about "
            f"13 MB a simulated second: {value:g} s would need about {value * 13e-3:.3g} GB)")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "run-humanoid",
        help="run the G1 humanoid (MuJoCo + Placo): stand, hop or run",
        description="Simulate the Unitree G1 in MuJoCo under the Placo whole-body "
        "controller at 1 kHz and print a summary of the run.",
    )
    parser.add_argument("--mode", choices=("stand", "hop", "run"), default=None,
                        help="stand still (with an optional push), hop in place on both "
                        "legs with flight phases, or run with an agent placing the strides "
                        "(default: stand; --agent implies run, and is refused with stand or "
                        "hop)")
    parser.add_argument("--agent", default=None, metavar="NAME|DIR",
                        help="run mode: deadbeat, lookup_table or raibert (built on the spot "
                        "for the --env's template and SLIP set: deadbeat_energy on "
                        "HumanoidRun-v3) or a directory saved by `slip-gym train ... --env "
                        "ID` for that template (default: deadbeat)")
    parser.add_argument("--env", default=RUN_ENV, metavar="ID",
                        help="run mode: the humanoid env (default: %(default)s, the "
                        "recommended one; HumanoidRun-v0 to -v2 stay for their results)")
    parser.add_argument("--targets", type=positive_float, nargs="+", default=[0.9], metavar="V",
                        help="run mode: target apex speeds [m/s], each held --hold strides "
                        "(default: %(default)s; at most 100 of them)")
    parser.add_argument("--turns", type=finite_float, nargs="+", default=None, metavar="DEG",
                        help="run mode on a steering env (HumanoidSteer-v0): target heading "
                        "changes [deg a stride], each held --hold strides; --targets pairs "
                        "with them one to one, or one target serves them all (default: 0, "
                        "straight ahead)")
    parser.add_argument("--hold", type=count("cli.hold"), default=10,
                        help="run mode: strides per target (default: %(default)s; at most "
                        "10000)")
    parser.add_argument("--seconds", type=_seconds, default=4.0, metavar="S",
                        help="simulated duration [s], at most 120 (default: %(default)s)")
    parser.add_argument("--video", type=Path, default=None, metavar="FILE",
                        help="write an mp4 video of the run (MuJoCo's offscreen renderer; "
                        "without a display and without MUJOCO_GL set, EGL or else OSMesa)")
    parser.add_argument("--viewer", action="store_true",
                        help="show the run in MuJoCo's interactive viewer, paced in "
                        "simulated time (a slower simulation is shown as it comes); needs a "
                        "display (DISPLAY; xvfb-run on a server); the run goes on when the "
                        "window is closed")
    parser.add_argument("--plot", type=Path, default=None, metavar="FILE",
                        help="write a PNG: stand and hop, CoM height, contact phases and the "
                        "SLIP reference against the robot; run, the next apex speed per "
                        "stride against the target and the template (on a steering env "
                        "also the top view: the CoM's path and the footholds against the "
                        "commanded heading)")
    parser.add_argument("--force", action="store_true",
                        help="replace --video and --plot files that exist already")
    parser.add_argument("--trust-old-format", action="store_true",
                        help="run mode: load a saved agent of format 1, before agents "
                        "carried a digest (an edit of its files cannot be detected)")
    parser.add_argument("--config", type=Path, default=None, metavar="YAML",
                        help="humanoid config (default: configs/humanoid/g1.yaml; run mode: the "
                        "--env's running config, e.g. configs/humanoid/g1_run_v2.yaml)")
    parser.add_argument("--push", type=finite_float, default=None, metavar="N",
                        help="stand mode: horizontal push at the pelvis along +x [N], for "
                        "the duration and start time of the config's 'stand' section "
                        "(default: the config's push_force; 0 for none)")
    parser.set_defaults(func=_run)




def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any simulation, a ``--video`` or ``--plot`` file that exists
    already (unless ``--force``)."""
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.io import check_output_file

    for option, path in (("--video", args.video), ("--plot", args.plot)):
        if path is not None:
            check_output_file(path, lambda _: False, args.force, option)


def _make_agent(name: str, env: Any, trust_old_format: bool = False) -> Any:
    """A saved agent (refused unless built for ``env``'s template) or, by an algorithm's
    name, one built on the spot for the env's template and SLIP set (planar templates
    with ``configs/agents/<name>_g1.yaml``, others with the config their SLIP set names, else
    their agent's default)."""
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym import agents

    path = Path(name)
    if (path / "agent.json").is_file():
        return agents.load(path, env=env, trust_old_format=trust_old_format)
    if name not in agents.AGENTS:
        raise ValueError(f"--agent {name!r}: neither a saved agent directory nor an agent "
                         f"name ({', '.join(agents.ALGORITHMS)})")
    template = env.unwrapped.template
    kind = agents.agent_for_template(name, template, f"--agent {name}")
    algorithm = agents.algorithm_of(kind)
    if algorithm not in ("deadbeat", "lookup_table", "raibert"):
        raise ValueError(f"--agent {name!r}: only deadbeat, lookup_table and raibert are built "
                         "on the spot (train the others with `slip-gym train <agent> --env "
                         f"{env.spec.id if env.spec else RUN_ENV} --out DIR`)")
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.agents.builder import build_agent
    from slip_gym.config import CONFIG_DIR, slip_set_of

    config = CONFIG_DIR / "agents" / f"{algorithm}_g1.yaml" if template.kind == "planar" else None
    agent = build_agent(kind, config, slip_set_of(template))
    agent.check_env(env)
    return agent


def _run_strides(args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    import gymnasium as gym

    import slip_gym  # noqa: F401  (registers the environments)

    kwargs = {} if args.config is None else {"run_config": args.config}
    if args.viewer:
        kwargs["render_mode"] = "human"
    env = gym.make(args.env, **kwargs).unwrapped
    try:
        return _run_env_strides(args, env)
    finally:
        env.close()


def _run_env_strides(args: argparse.Namespace, env: Any) -> int:
    """``--mode run`` on the made env ``env`` (unwrapped)."""
    v_max = env.slip_params.max_apex_speed
    for v in args.targets:
        if v > v_max:
            raise ValueError(f"--targets {v:g}: a target apex speed must be at most "
                             f"{v_max:.4g} m/s (the fastest apex of the {env.PARAMS} template)")
    agent = _make_agent(args.agent or "deadbeat", env, args.trust_old_format)
    spatial = env.template.kind == "spatial"
    if args.turns is not None and not spatial:
        raise ValueError(f"--turns: {args.env} runs straight ahead (the {env.template.kind} "
                         "template); turning takes a steering env, slip_gym/HumanoidSteer-v0")
    if spatial:
        turns = args.turns or [0.0]
        speeds = args.targets
        if len(speeds) not in (1, len(turns)) and len(turns) != 1:
            raise ValueError(f"--targets has {len(speeds)} speeds and --turns {len(turns)} "
                             "heading changes: give as many of each, or one of either")
        count_ = max(len(speeds), len(turns))
        pairs = [(speeds[min(i, len(speeds) - 1)], math.radians(turns[min(i, len(turns) - 1)]))
                 for i in range(count_)]
        targets = [p for p in pairs for _ in range(args.hold)]
        start = targets[0][0]
    else:
        targets = [v for v in args.targets for _ in range(args.hold)]
        start = targets[0]
    obs, _ = env.reset(seed=0, options={"apex_speed": start, "target_schedule": targets})

    def caption(runner: Any) -> str:
        if spatial:
            v = runner.gait._frame(runner.com_velocity)[0]
            return (f"{v:.2f} m/s (target {env._target[0]:.2f})  turn "
                    f"{math.degrees(env._target[1]):+.1f} deg/stride  heading "
                    f"{math.degrees(runner.gait.heading):.0f} deg  t {runner.t:.1f} s")
        return (f"CoM speed {runner.com_velocity[0]:.2f} m/s   target {env._target:.2f} m/s   "
                f"t = {runner.t:.2f} s")

    recorder = VideoRecorder(env.runner.model, caption=caption) if args.video else None
    env.frame_callback = recorder
    rows = []
    for i in range(len(targets)):
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, _, info = env.step(action)
        rows.append(info)
        turn = (f", turn {math.degrees(info['heading_change']):+.1f} deg (target "
                f"{math.degrees(info['target_heading_change']):+.1f}, SLIP "
                f"{math.degrees(info['heading_change_prediction']):+.1f}, azimuth "
                f"{math.degrees(info['azimuth']):+.1f})" if spatial else "")
        print(f"stride {i + 1:2d}: target {info['target_speed']:.2f} m/s, angle "
              f"{math.degrees(info['touchdown_angle']):.1f} deg -> apex "
              f"{info['next_apex_speed']:.3f}"
              f" m/s (SLIP {info['slip_prediction']:.3f}){turn}, flight "
              f"{info['flight_time'] * 1e3:.0f} ms, {info['status']}")
        if terminated:
            break
    ok = [r for r in rows if r["status"] == "ok"]
    print(f"strides without a fall: {len(ok)} of {len(targets)}")
    if recorder is not None:
        print(f"wrote {recorder.save(args.video)}")
    if args.plot is not None:
        title = (f"{args.env}, agent {agent.kind} ({len(ok)} of {len(targets)} strides "
                 "without a fall)")
        if spatial:
            com = np.asarray(env.runner.log.com)
            plot_steering(rows, com[:, :2], start_position=np.asarray(env.runner.log.com[0]),
                          start_heading=0.0, path=args.plot, title=title)
        else:
            plot_strides(rows, args.plot, f"{args.env}, agent {agent.kind}: next apex speed "
                         f"per stride ({len(ok)} of {len(targets)} strides without a fall)")
        print(f"wrote {args.plot}")
    return 0


def _run(args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.controllers.g1_loop import G1Loop, load_humanoid_config

    if args.agent is not None and args.mode in ("stand", "hop"):
        raise ValueError(f"--agent {args.agent!r} places the strides of run mode; --mode "
                         f"{args.mode} uses no agent (drop --agent, or use --mode run)")
    _check_outputs(args)
    check_list(args.targets, "cli.targets", "--targets")
    if args.video is not None:
        select_gl_backend()  # before anything imports MuJoCo
    if args.viewer and not has_display():
        raise ValueError("--viewer opens MuJoCo's viewer, which needs a display, and DISPLAY "
                         "is not set (run under a desktop or xvfb-run; --video records "
                         "without one)")
    if args.mode == "run" or args.agent is not None:
        return _run_strides(args)
    args.mode = args.mode or "stand"
    config = load_humanoid_config(args.config)
    loop = G1Loop(config, args.mode)
    if args.mode == "stand":
        force = config.stand.push_force if args.push is None else args.push
        if force:
            loop.add_push(config.stand.push_start, config.stand.push_duration,
                          np.array([force, 0.0, 0.0]))
    recorder = VideoRecorder(loop.model) if args.video else None
    viewer = LiveViewer(loop.model) if args.viewer else None

    def frame(loop: G1Loop) -> None:
        if recorder is not None:
            recorder(loop)
        if viewer is not None:
            viewer.show(loop.data, loop.t)

    try:
        shown = recorder is not None or viewer is not None
        log = loop.run(args.seconds, frame_callback=frame if shown else None)
    finally:
        if viewer is not None:
            viewer.close()
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.controllers.g1_loop import hop_metrics, stand_metrics

    figures = summarise(loop, log)
    metrics = hop_metrics(loop, log) if args.mode == "hop" else stand_metrics(loop, log)
    figures.update({k: v for k, v in metrics.items() if not isinstance(v, list | dict)})
    for key, value in figures.items():
        print(f"{key}: {value:.4g}" if isinstance(value, float) else f"{key}: {value}")
    if recorder is not None:
        print(f"wrote {recorder.save(args.video)}")
    if args.plot is not None:
        print(f"wrote {plot_run(loop, log, args.plot)}")
    return 0
