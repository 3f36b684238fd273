"""Measure the feed-forward of a running config's stride-to-stride feedbacks.

The running gait corrects three things from stride to stride (``RunGait.adapt`` and
``RunGait.learn_touchdown`` of ``controllers/running.py``): the stance energy, the
template angle and the touchdown angle. Each correction is learnt as one number, so
after a speed change the robot takes several strides to learn the new speed's values.
What the feedbacks settle to at a steady speed is a property of the robot and the
controller, not of an episode: this tool measures it, so the run config can apply it
ahead (``feedforward_speeds`` and the three ``feedforward_*`` lists of its ``run``
section) and leave the feedbacks only the rest.

For each speed ``v`` of ``--speeds`` and each offset ``o`` of ``--start-offsets``, an
episode of ``--strides`` strides of ``slip_gym/HumanoidRun-v2`` (``--env``) starts at an
apex at ``v + o`` with ``v`` as the only target, placed by the deadbeat agent of the env's
SLIP set (with the start and the target given, an episode does not depend on the
reset's seed, so the offsets are what makes the episodes of a speed differ). From stride
``--skip`` on, each stride's total correction (the feed-forward at the stride's speed
plus the learnt bias) and its apex speed are recorded. The table printed is a
least-squares polynomial (``--degree``) of each correction over the measured apex
speeds, evaluated at ``--speeds``, as YAML lines for the ``run`` section.

``--without-feedforward`` measures the config with its feed-forward lists removed (the
feedbacks alone): that is how the table of ``configs/humanoid/g1_run_v2.yaml`` was made,
and the command below prints it again. Without the flag the config's own feed-forward
takes part, and the table printed is the feed-forward plus what the feedbacks still
learn. While measuring, the energy and template feedback gains are ``--energy-gain`` and
``--template-gain`` (a config may run smaller ones, which would not settle within the
episode), the template feedback steps by each stride's miss alone (``--template-strides``
strides averaged, ``template_feedback_strides``), and the energy feedback's clip
(``energy_feedback_max``) is raised to ``--energy-max`` so that it does not cut what is
measured.

    MUJOCO_GL=egl python tools/calibrate_run_feedforward.py --without-feedforward \\
        --workers 2 --json results/run_feedforward_v2.json

(about 1 minute on two cores with the defaults.)
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
#: the corrections recorded, as named in the run section (degrees for angles)
KEYS = ("feedforward_energy", "feedforward_angle_deg", "feedforward_touchdown_deg")


def episode(job: dict) -> dict:
    """One steady episode of ``job``: per completed stride from ``skip`` on, the apex
    speed and the three total corrections."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import gymnasium as gym

    import slip_gym  # noqa: F401
    from slip_gym.agents.builder import build_agent

    env = gym.make(job["env"], max_episode_steps=job["strides"], run_config=job["run_config"])
    # the energy template's deadbeat where the env asks each stride for an energy
    energy = getattr(env.unwrapped, "policy", None) is not None
    agent = build_agent("deadbeat_energy" if energy else "deadbeat", None, env.unwrapped.PARAMS)
    v = job["speed"]
    obs, _ = env.reset(seed=0, options={"apex_speed": v + job["offset"],
                                        "target_schedule": [v]})
    rows, done, k = [], False, 0
    while not done:
        gait = env.unwrapped.runner.gait
        speed = float(obs[0])
        obs, _, terminated, truncated, info = env.step(agent.predict(obs, deterministic=True)[0])
        done = terminated or truncated
        if info["status"] != "ok":
            break
        k += 1
        if k > job["skip"]:
            energy, angle, touchdown = gait.feedforward()
            rows.append({"speed": speed,
                         "feedforward_energy": energy + gait.energy_bias,
                         "feedforward_angle_deg": math.degrees(angle + gait.angle_bias),
                         "feedforward_touchdown_deg": math.degrees(touchdown
                                                                   + gait.touchdown_bias)})
    env.close()
    return {"speed": v, "offset": job["offset"], "strides": k, "status": info["status"],
            "rows": rows}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--env", default="slip_gym/HumanoidRun-v2",
                        help="env id (default slip_gym/HumanoidRun-v2)")
    parser.add_argument("--run-config", type=Path,
                        default=ROOT / "configs" / "humanoid" / "g1_run_v2.yaml",
                        help="run config measured (default configs/humanoid/g1_run_v2.yaml)")
    parser.add_argument("--speeds", type=float, nargs="+",
                        default=[0.5, 0.7, 0.9, 1.1, 1.3, 1.5],
                        help="steady speeds [m/s] (default 0.5 0.7 0.9 1.1 1.3 1.5)")
    parser.add_argument("--start-offsets", type=float, nargs="+", default=[0.0],
                        help="start apex speed minus the target [m/s], one episode each "
                             "(default 0)")
    parser.add_argument("--strides", type=int, default=36,
                        help="strides per episode (default 36)")
    parser.add_argument("--skip", type=int, default=10,
                        help="strides left out at the start of each episode (default 10)")
    parser.add_argument("--degree", type=int, default=2,
                        help="degree of the fitted polynomial (default 2)")
    parser.add_argument("--without-feedforward", action="store_true",
                        help="remove the config's feedforward_* lists before measuring")
    parser.add_argument("--energy-gain", type=float, default=0.5,
                        help="energy_feedback_gain while measuring (default 0.5)")
    parser.add_argument("--template-gain", type=float, default=0.25,
                        help="template_feedback_gain while measuring (default 0.25)")
    parser.add_argument("--template-strides", type=int, default=1,
                        help="template_feedback_strides while measuring: strides whose "
                             "misses the template feedback averages (default 1)")
    parser.add_argument("--energy-max", type=float, default=40.0,
                        help="energy_feedback_max [J] while measuring (default 40)")
    parser.add_argument("--workers", type=int, default=1,
                        help="episodes run at a time, in spawned processes (default 1)")
    parser.add_argument("--json", type=Path, default=None,
                        help="also write every stride's figures and the table here")
    args = parser.parse_args()
    for flag, value, low in (("--strides", args.strides, 1), ("--workers", args.workers, 1),
                             ("--skip", args.skip, 0), ("--degree", args.degree, 0),
                             ("--template-strides", args.template_strides, 1)):
        if value < low:
            parser.error(f"{flag} must be >= {low}, got {value}")
    if args.skip >= args.strides:
        parser.error(f"--skip ({args.skip}) must be below --strides ({args.strides})")
    if len(args.speeds) <= args.degree:
        parser.error(f"--degree {args.degree} needs more than {args.degree} speeds")

    from slip_gym.config import load_yaml

    config = load_yaml(args.run_config)
    config["run"]["energy_feedback_max"] = args.energy_max
    config["run"]["energy_feedback_gain"] = args.energy_gain
    config["run"]["template_feedback_gain"] = args.template_gain
    config["run"]["template_feedback_strides"] = args.template_strides
    if args.without_feedforward:
        for key in ("feedforward_speeds", *KEYS):
            config["run"].pop(key, None)
    from tqdm import tqdm

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / args.run_config.name
        path.write_text(yaml.safe_dump(config))
        jobs = [{"env": args.env, "run_config": str(path), "speed": v, "offset": o,
                 "strides": args.strides, "skip": args.skip}
                for v in args.speeds for o in args.start_offsets]
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(args.workers, mp_context=ctx) as pool:
            results = list(tqdm(pool.map(episode, jobs), total=len(jobs), desc="episodes",
                                unit="ep"))
    for r in results:
        if r["status"] != "ok":
            print(f"speed {r['speed']} (start {r['speed'] + r['offset']:.3g}): {r['status']} "
                  f"after {r['strides']} strides", file=sys.stderr)
    rows = [row for r in results for row in r["rows"]]
    if len(rows) <= args.degree:
        sys.exit("too few completed strides to fit")
    speed = np.array([row["speed"] for row in rows])
    table = {"feedforward_speeds": [round(v, 3) for v in args.speeds]}
    print(f"\n{len(rows)} strides; per speed: mean apex speed and mean correction")
    for key in KEYS:
        values = np.array([row[key] for row in rows])
        fit = np.polyfit(speed, values, args.degree)
        table[key] = [round(float(np.polyval(fit, v)), 3) for v in args.speeds]
        spread = float(np.std(values - np.polyval(fit, speed)))
        print(f"  {key}: residual sd {spread:.3f}")
    for v in args.speeds:
        mine = [row for r in results if r["speed"] == v for row in r["rows"]]
        if mine:
            print(f"  {v:.2f} m/s: apex {np.mean([m['speed'] for m in mine]):.3f}, " + ", ".join(
                f"{k[12:]} {np.mean([m[k] for m in mine]):+.3f}" for k in KEYS))
    print("\nrun:")
    for key, values in table.items():
        print(f"  {key}: [{', '.join(f'{x:g}' for x in values)}]")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.json.with_name(args.json.name + ".tmp")
        tmp.write_text(json.dumps({"table": table, "episodes": results}, indent=1))
        tmp.replace(args.json)


if __name__ == "__main__":
    main()
