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
from pathlib import Path
from typing import Any

import numpy as np

from slip_gym.commands import finite_float, positive_float, positive_int

__all__ = ["VideoRecorder", "plot_run", "register", "summarise"]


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
                        "template, configs/agents/<name>_g1.yaml) or a directory saved by "
                        "`slip-gym train ... --params g1` (default: deadbeat)")
    parser.add_argument("--targets", type=positive_float, nargs="+", default=[0.9], metavar="V",
                        help="run mode: target apex speeds [m/s], each held --hold strides "
                        "(default: %(default)s)")
    parser.add_argument("--hold", type=positive_int, default=10,
                        help="run mode: strides per target (default: %(default)s)")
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


class VideoRecorder:
    """Frames of a run through MuJoCo's offscreen renderer, a camera following the pelvis.

    ``caption(loop) -> str``, when given, is drawn in the top-left corner of each frame
    (e.g. the CoM speed and the target).
    """

    def __init__(self, model: Any, width: int = 640, height: int = 480,
                 caption: Any = None) -> None:
        import mujoco

        self.mujoco = mujoco
        self.renderer = mujoco.Renderer(model, height=height, width=width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = 2.2
        self.camera.azimuth = 135.0
        self.camera.elevation = -12.0
        self.caption = caption
        self.frames: list[np.ndarray] = []

    def __call__(self, loop: Any) -> None:
        pelvis = loop.data.qpos[:3]
        self.camera.lookat[:] = [pelvis[0], pelvis[1], 0.55]
        self.renderer.update_scene(loop.data, camera=self.camera)
        frame = self.renderer.render().copy()
        if self.caption is not None:
            frame = _draw_caption(frame, self.caption(loop))
        self.frames.append(frame)

    def save(self, path: Path, fps: float = 30.0) -> Path:
        import imageio.v2 as imageio

        path.parent.mkdir(parents=True, exist_ok=True)
        with imageio.get_writer(path, fps=fps, codec="libx264", quality=7,
                                macro_block_size=1) as writer:
            for frame in self.frames:
                writer.append_data(frame)
        return path


def _draw_caption(frame: np.ndarray, text: str) -> np.ndarray:
    """``frame`` with ``text`` in white on a dark band at its top-left corner."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=max(frame.shape[0] // 24, 10))
    left, top, right, bottom = draw.textbbox((10, 8), text, font=font)
    draw.rectangle((left - 6, top - 4, right + 6, bottom + 4), fill=(20, 20, 20))
    draw.text((10, 8), text, fill=(255, 255, 255), font=font)
    return np.asarray(image)


def plot_run(loop: Any, log: Any, path: Path, title: str = "") -> Path:
    """Top: CoM height against the SLIP stance reference (hop) or the CoM error to its
    target with the push window (stand); middle: sole normal forces; bottom: measured
    both-feet-off intervals and the controller's flight phases."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = log.as_arrays()
    t = a["t"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True,
                             gridspec_kw={"height_ratios": [3, 2, 1]})
    ax = axes[0]
    if loop.mode == "stand":
        error_mm = (a["com"] - loop.stand_target) * 1e3
        for i, axis in enumerate("xyz"):
            ax.plot(t, error_mm[:, i], label=f"CoM {axis} - target", lw=1.2)
        for k, (start, stop, _) in enumerate(loop.push_windows):
            ax.axvspan(start, stop, color="C3", alpha=0.25, label="push" if k == 0 else None)
        ax.set_ylabel("CoM error [mm]")
        ax.legend(loc="upper right", fontsize=8)
    else:
        ax.plot(t, a["com"][:, 2], label="robot CoM height", color="C0", lw=1.2)
        ax.plot(t, a["com_ref"][:, 2], label="SLIP stance reference", color="C3", lw=1.2,
                ls="--")
        ax.axhline(loop.config.slip.rest_length, color="0.5", lw=0.8, ls=":",
                   label="SLIP rest length $l_0$")
        ax.set_ylabel("height above floor [m]")
        ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title or f"G1, mode {loop.mode}")
    ax = axes[1]
    ax.plot(t, a["force"][:, 0], label="left sole", lw=0.8)
    ax.plot(t, a["force"][:, 1], label="right sole", lw=0.8)
    ax.set_ylabel("normal force [N]")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[2]
    airborne = (a["force"][:, 0] <= 0.0) & (a["force"][:, 1] <= 0.0)
    ax.fill_between(t, 0, airborne.astype(float), step="post", color="C2", alpha=0.6,
                    label="both feet off (measured)")
    ax.plot(t, 1.0 - a["mode"], color="k", lw=0.8, drawstyle="steps-post",
            label="controller flight")
    ax.set_yticks([0, 1])
    ax.set_yticklabels(["stance", "flight"])
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def summarise(loop: Any, log: Any) -> dict[str, float]:
    """A few figures of a run: duration, fall, QP failures, solve time, real-time factor.

    Wall-clock figures include any time the process waited for a shared core; the
    ``_cpu`` figures count only this process's CPU time (one core, unshared)."""
    a = log.as_arrays()
    sim_time = float(a["t"][-1]) if len(a["t"]) else 0.0
    solve = a["solve_time"] * 1e3
    solve_cpu = a["solve_cpu_time"] * 1e3
    return {
        "simulated_s": sim_time,
        "fell": bool(log.fell),
        "qp_failures": int(loop.wbc.failures),
        "solve_ms_median": float(np.median(solve)),
        "solve_ms_p99": float(np.percentile(solve, 99)),
        "solve_cpu_ms_median": float(np.median(solve_cpu)),
        "solve_cpu_ms_p99": float(np.percentile(solve_cpu, 99)),
        "real_time_factor": sim_time / log.wall_time if log.wall_time > 0 else float("nan"),
        "real_time_factor_cpu": sim_time / log.cpu_time if log.cpu_time > 0 else float("nan"),
        "peak_torque_ratio": float(np.max(np.abs(a["tau"]) / loop.limits)),
    }


def _make_agent(name: str, params: Any) -> Any:
    """A saved agent (refused unless built for ``params``, the robot's template) or one
    built on the spot for the G1."""
    from slip_gym import agents

    path = Path(name)
    if (path / "agent.json").is_file():
        return agents.load(path, params=params)
    if name not in ("deadbeat", "lookup_table", "raibert"):
        raise ValueError(f"--agent {name!r}: not a saved agent directory, and only deadbeat, "
                         "lookup_table and raibert are built on the spot (train the others "
                         "with `slip-gym train <agent> --params g1 --out DIR`)")
    from slip_gym.commands.train import build_agent
    from slip_gym.config import CONFIG_DIR

    return build_agent(name, CONFIG_DIR / "agents" / f"{name}_g1.yaml", "g1")


def _run_strides(args: argparse.Namespace) -> int:
    import math

    from slip_gym.envs.humanoid_run_v1 import HumanoidRunV1Env

    env = HumanoidRunV1Env(run_config=args.config)
    agent = _make_agent(args.agent or "deadbeat", env.slip_params)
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
        _plot_strides(rows, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _plot_strides(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = range(1, len(rows) + 1)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.step(n, [r["target_speed"] for r in rows], "k--", where="mid", label="target")
    ax.plot(n, [r["next_apex_speed"] for r in rows], "o-", label="robot next apex speed")
    ax.plot(n, [r["slip_prediction"] for r in rows], "x", label="SLIP prediction")
    ax.set_xlabel("stride")
    ax.set_ylabel("apex speed [m/s]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _run(args: argparse.Namespace) -> int:
    from slip_gym.controllers.g1_loop import G1Loop, load_humanoid_config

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
