"""``slip-gym run-humanoid``: the G1 in MuJoCo under the Placo whole-body controller.

``--mode stand`` stands (optionally absorbing a push at the pelvis); ``--mode hop`` hops
in place on both legs, each stance following the SLIP template of
``configs/humanoid/g1.yaml``; ``--mode run`` runs on ``HumanoidRun-v1`` with the strides
placed by ``--agent`` (a name, built on the G1 template, or a saved agent directory)
towards ``--targets``. ``--video`` records an mp4 through MuJoCo's offscreen
renderer (set ``MUJOCO_GL=egl`` on a machine without a display); ``--plot`` writes a PNG
of CoM height, contact phases and the SLIP reference against the robot.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from slip_gym.commands import check_list, count, finite_float, positive_float
from slip_gym.humanoid_media import VideoRecorder, plot_run, plot_strides, summarise

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "run-humanoid",
        help="run the G1 humanoid (MuJoCo + Placo): stand, hop or run",
        description="Simulate the Unitree G1 in MuJoCo under the Placo whole-body "
        "controller at 1 kHz and print a summary of the run.",
    )
    parser.add_argument("--mode", choices=("stand", "hop", "run"), default="stand",
                        help="stand still (with an optional push), hop in place on both "
                        "legs with flight phases, or run with an agent placing the strides "
                        "(default: %(default)s; --agent implies run)")
    parser.add_argument("--agent", default=None, metavar="NAME|DIR",
                        help="run mode: deadbeat, lookup_table or raibert (built on the G1 "
                        "template of HumanoidRun-v1, configs/agents/<name>_g1.yaml) or a "
                        "directory saved by `slip-gym train ... --params g1_v1` (default: "
                        "deadbeat)")
    parser.add_argument("--targets", type=positive_float, nargs="+", default=[0.9], metavar="V",
                        help="run mode: target apex speeds [m/s], each held --hold strides "
                        "(default: %(default)s; at most 100 of them)")
    parser.add_argument("--hold", type=count("cli.hold"), default=10,
                        help="run mode: strides per target (default: %(default)s; at most "
                        "10000)")
    parser.add_argument("--seconds", type=positive_float, default=4.0, metavar="S",
                        help="simulated duration [s] (default: %(default)s)")
    parser.add_argument("--video", type=Path, default=None, metavar="FILE",
                        help="write an mp4 video of the run (MuJoCo offscreen renderer; "
                        "use MUJOCO_GL=egl without a display)")
    parser.add_argument("--plot", type=Path, default=None, metavar="FILE",
                        help="write a PNG of CoM height, contact phases and the SLIP "
                        "reference against the robot")
    parser.add_argument("--config", type=Path, default=None, metavar="YAML",
                        help="humanoid config (default: configs/humanoid/g1.yaml; run mode: "
                        "configs/humanoid/g1_run_v1.yaml, HumanoidRun-v1)")
    parser.add_argument("--push", type=finite_float, default=None, metavar="N",
                        help="stand mode: horizontal push at the pelvis along +x [N], for "
                        "the duration and start time of the config's 'stand' section "
                        "(default: the config's push_force; 0 for none)")
    parser.set_defaults(func=_run)


def _make_agent(name: str, params: Any, slip: str) -> Any:
    """A saved agent (refused unless built for ``params``, the robot's template) or one
    built on the spot for the SLIP set ``slip`` (the env's)."""
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym import agents

    path = Path(name)
    if (path / "agent.json").is_file():
        return agents.load(path, params=params)
    if name not in ("deadbeat", "lookup_table", "raibert"):
        raise ValueError(f"--agent {name!r}: not a saved agent directory, and only deadbeat, "
                         "lookup_table and raibert are built on the spot (train the others "
                         f"with `slip-gym train <agent> --params {slip} --out DIR`)")
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.agents.builder import build_agent
    from slip_gym.config import CONFIG_DIR

    return build_agent(name, CONFIG_DIR / "agents" / f"{name}_g1.yaml", slip)


def _run_strides(args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.envs.humanoid_run_v1 import HumanoidRunV1Env

    env = HumanoidRunV1Env(run_config=args.config)
    agent = _make_agent(args.agent or "deadbeat", env.slip_params, env.PARAMS)
    targets = [v for v in args.targets for _ in range(args.hold)]
    obs, _ = env.reset(seed=0, options={"apex_speed": targets[0], "target_schedule": targets})

    def caption(runner: Any) -> str:
        return (f"CoM speed {runner.com_velocity[0]:.2f} m/s   target {env._target:.2f} m/s   "
                f"t = {runner.t:.2f} s")

    recorder = VideoRecorder(env.runner.model, caption=caption) if args.video else None
    env.frame_callback = recorder
    rows = []
    for i in range(len(targets)):
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, _, info = env.step(action)
        rows.append(info)
        print(f"stride {i + 1:2d}: target {info['target_speed']:.2f} m/s, angle "
              f"{math.degrees(info['touchdown_angle']):.1f} deg -> apex "
              f"{info['next_apex_speed']:.3f}"
              f" m/s (SLIP {info['slip_prediction']:.3f}), flight {info['flight_time'] * 1e3:.0f}"
              f" ms, {info['status']}")
        if terminated:
            break
    ok = [r for r in rows if r["status"] == "ok"]
    print(f"strides without a fall: {len(ok)} of {len(targets)}")
    if recorder is not None:
        print(f"wrote {recorder.save(args.video)}")
    if args.plot is not None:
        plot_strides(rows, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _run(args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.controllers.g1_loop import G1Loop, load_humanoid_config

    check_list(args.targets, "cli.targets", "--targets")
    if args.mode == "run" or args.agent is not None:
        return _run_strides(args)
    if args.seconds <= 0:
        raise ValueError(f"--seconds must be > 0, got {args.seconds}")
    config = load_humanoid_config(args.config)
    loop = G1Loop(config, args.mode)
    if args.mode == "stand":
        force = config.stand.push_force if args.push is None else args.push
        if force:
            loop.add_push(config.stand.push_start, config.stand.push_duration,
                          np.array([force, 0.0, 0.0]))
    recorder = VideoRecorder(loop.model) if args.video else None
    log = loop.run(args.seconds, frame_callback=recorder)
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
