"""The standing and hopping figures of the G1 humanoid, measured and printed.

    MUJOCO_GL=egl taskset -c 0 python benchmarks/bench_humanoid.py \\
        [--hop-seconds 8] [--plots docs/img] [--video results/humanoid/hop.mp4] [--json F]

Standing: 10 s with a 0.1 s, 40 N push along +x at the pelvis at t = 3 s; CoM error
to its target at rest; largest excursion and recovery time after the push.
Hopping: hops, consecutive hops with both feet off for >= 50 ms, flight times, stance
CoM height error to the SLIP reference, torque saturation time and peak torques.
Loop speed: real-time factor (simulated / wall time, simulation plus controller, one
process; pin it to one core with ``taskset -c 0``) and Placo solve time per tick.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from slip_gym.controllers.g1_loop import (
    G1Loop,
    hop_metrics,
    load_humanoid_config,
    stand_metrics,
)
from slip_gym.humanoid_media import VideoRecorder, plot_run, summarise
from slip_gym.robots import g1


def _print(title: str, figures: dict) -> None:
    print(f"== {title}")
    for key, value in figures.items():
        if isinstance(value, dict):
            print(f"  {key}:")
            for k, v in value.items():
                print(f"    {k}: {v:.4g}")
        elif isinstance(value, list):
            print(f"  {key}: [{', '.join(f'{v:.3f}' for v in value)}]")
        elif isinstance(value, float):
            print(f"  {key}: {value:.4g}")
        else:
            print(f"  {key}: {value}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stand-seconds", type=float, default=10.0)
    parser.add_argument("--hop-seconds", type=float, default=8.0)
    parser.add_argument("--plots", type=Path, default=None, help="folder for the PNG plots")
    parser.add_argument("--video", type=Path, default=None, help="mp4 of the hopping run")
    parser.add_argument("--stand-video", type=Path, default=None, help="mp4 of the stand run")
    parser.add_argument("--json", type=Path, default=None, help="write all figures as JSON")
    args = parser.parse_args(argv)
    config = load_humanoid_config()
    print(f"affinity: {sorted(os.sched_getaffinity(0))} (cores this process may use)")
    results: dict = {}

    loop = G1Loop(config, "stand")
    s = config.stand
    loop.add_push(s.push_start, s.push_duration, np.array([s.push_force, 0.0, 0.0]))
    recorder = VideoRecorder(loop.model) if args.stand_video else None
    log = loop.run(args.stand_seconds, frame_callback=recorder)
    stand = {**summarise(loop, log), **stand_metrics(loop, log)}
    stand["push"] = f"{s.push_force} N x {s.push_duration} s at t = {s.push_start} s"
    _print("stand", stand)
    results["stand"] = stand
    if args.plots:
        title = f"G1 standing, {s.push_force:g} N push for {s.push_duration:g} s"
        print(f"wrote {plot_run(loop, log, args.plots / 'humanoid_stand.png', title)}")
    if recorder is not None:
        print(f"wrote {recorder.save(args.stand_video)}")

    loop = G1Loop(config, "hop")
    recorder = VideoRecorder(loop.model) if args.video else None
    log = loop.run(args.hop_seconds, frame_callback=recorder)
    hop = {**summarise(loop, log), **hop_metrics(loop, log)}
    limits = {n: g1.effort_limits()[n] for n in g1.JOINT_NAMES}
    hop["peak_torque_over_limit"] = {
        n: hop["peak_torques"][n] / limits[n] for n in g1.JOINT_NAMES[:12]
    }
    hop["peak_torques"] = {n: hop["peak_torques"][n] for n in g1.JOINT_NAMES[:12]}
    _print("hop", hop)
    results["hop"] = hop
    if args.plots:
        title = "G1 hopping on both legs: CoM against the SLIP stance reference"
        print(f"wrote {plot_run(loop, log, args.plots / 'humanoid_hop.png', title)}")
        zoom = _zoom(log, 2.0, 3.0)
        title = "G1 hopping, 2-3 s"
        print(f"wrote {plot_run(loop, zoom, args.plots / 'humanoid_hop_zoom.png', title)}")
    if recorder is not None:
        print(f"wrote {recorder.save(args.video)}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=2, default=str))
        print(f"wrote {args.json}")
    return 0


def _zoom(log, t0: float, t1: float):
    """A copy of ``log`` restricted to ``t0 <= t < t1`` (for a readable plot)."""
    from slip_gym.controllers.g1_loop import RunLog

    t = np.asarray(log.t)
    keep = (t >= t0) & (t < t1)
    zoom = RunLog()
    for key, values in log.as_arrays().items():
        setattr(zoom, key, list(values[keep]))
    return zoom


if __name__ == "__main__":
    raise SystemExit(main())
