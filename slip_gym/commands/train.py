"""``slip-gym train <agent>``: build or train an agent and save it to a directory."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from slip_gym.commands import count

AGENT_NAMES = ("deadbeat", "lookup_table", "inverse_net", "ppo", "raibert",
               "deadbeat_3d", "lookup_table_3d", "inverse_net_3d", "ppo_3d", "raibert_3d",
               "deadbeat_energy", "lookup_table_energy", "inverse_net_energy", "raibert_energy",
               "ppo_energy")


def quick_evaluation(agent: Any, n_pairs: int = 2000, seed: int = 12345) -> dict[str, float]:
    """Tracking figures on ``n_pairs`` held-out feasible pairs (see agents.evaluation);
    for a steering agent, speed and heading errors on held-out reachable targets (see
    agents.evaluation_3d); for an agent of the energy-regulating SLIP, errors from the
    commanded speed on held-out feasible queries (see agents.evaluation_energy)."""
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.agents import SteeringAgent
    from slip_gym.agents.deadbeat_energy import EnergyAgent
    from slip_gym.agents.evaluation import agent_stats, feasible_pairs

    if isinstance(agent, EnergyAgent):
        # imported on use: `slip-gym --help` imports every command module
        from slip_gym.agents.evaluation_energy import energy_agent_stats, feasible_energy_queries

        return energy_agent_stats(agent, feasible_energy_queries(agent, n_pairs,
                                                                 seed=seed)).as_dict()
    c = agent.config
    if isinstance(agent, SteeringAgent):
        # imported on use: `slip-gym --help` imports every command module
        from slip_gym.agents.evaluation_3d import agent_steering_stats, reachable_targets

        targets = reachable_targets(agent.params, n_pairs, c.speed_min, c.speed_max,
                                    c.angle_min, c.angle_max, c.azimuth_max, c.heading_max,
                                    seed=seed)
        return agent_steering_stats(agent, *targets).as_dict()
    v0, target, _ = feasible_pairs(agent.params, n_pairs, c.speed_min, c.speed_max,
                                   c.angle_min, c.angle_max, seed=seed)
    return agent_stats(agent, v0, target).as_dict()


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: every command module is imported by `slip-gym --help`
    from slip_gym.agents.base import agent_folder_names
    from slip_gym.agents.builder import build_agent
    from slip_gym.agents.evaluation import TrackingStats
    from slip_gym.agents.evaluation_3d import SteeringStats
    from slip_gym.io import check_output_dir

    out = Path(args.out)
    # before any training log is written there: never into a folder that is not ours
    check_output_dir(out, agent_folder_names(out), args.force, "--out")
    if args.force and out.exists() and not out.is_dir():
        out.unlink()
    agent = build_agent(args.agent, args.config, args.params)
    t0 = time.perf_counter()
    if args.agent == "inverse_net":
        # imported on use: `slip-gym --help` imports every command module
        from slip_gym.agents.dataset import load_dataset

        dataset = load_dataset(args.dataset) if args.dataset else None
        out.mkdir(parents=True, exist_ok=True)
        agent.train(dataset=dataset, log_dir=out / "tensorboard", progress=not args.quiet)
    elif args.agent in ("inverse_net_3d", "inverse_net_energy"):
        if args.dataset or args.resume or args.total_steps or args.init:
            raise ValueError(f"{args.agent} takes no --dataset/--resume/--total-steps/--init")
        out.mkdir(parents=True, exist_ok=True)
        agent.train(log_dir=out / "tensorboard", progress=not args.quiet)
    elif args.agent in ("ppo", "ppo_3d", "ppo_energy"):
        agent.train(out_dir=out, resume=args.resume, total_timesteps=args.total_steps,
                    progress=not args.quiet, init=args.init)
    elif args.dataset or args.resume or args.total_steps or args.init:
        raise ValueError(f"{args.agent} takes no --dataset/--resume/--total-steps/--init")
    seconds = time.perf_counter() - t0
    stats = quick_evaluation(agent, n_pairs=args.eval_pairs)
    agent.info["build_or_train_seconds"] = seconds
    agent.info["evaluation"] = {"n_pairs": args.eval_pairs, **stats}
    path = agent.save(out, force=args.force)
    stats_class = SteeringStats if "speed_median" in stats else TrackingStats
    line = stats_class(**{**stats, "n": int(stats["n"])}).line()
    print(f"{args.agent}: built/trained in {seconds:.1f} s, saved to {path}")
    print(f"held-out tracking error on the template: {line}")
    if args.agent in ("inverse_net", "inverse_net_3d", "inverse_net_energy"):
        print("training: " + json.dumps(agent.info.get("training", {})))
    robot = agent.info.get("training", {}).get("robot_strides")
    if robot is not None:
        print(f"on {agent.config.env_id}: {robot['strides']} strides, {robot['falls']} falls, "
              f"{robot['failures']} failed strides, mean tracking error of the others "
              f"{100 * robot['tracking_error_mean']:.2f} %")
    return 0


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "train",
        help="build or train a foot-placement agent and save it",
        description="Build (deadbeat, lookup_table, raibert) or train (inverse_net, ppo) "
        "an agent from configs/agents/<agent>.yaml and the SLIP parameter set, evaluate it "
        "on held-out feasible pairs of the template and save it atomically to --out. The "
        "_3d agents steer the spatial SLIP (slip_gym/SlipReturnMap3D-v0): they are "
        "evaluated on held-out reachable (speed, heading change) targets by their speed and "
        "heading errors. The _energy agents serve the energy-regulating SLIP "
        "(slip_gym/SlipReturnMapEnergy-v0, --params g1_energy): they are evaluated on "
        "held-out feasible (speed, target, energy) queries by their error from the "
        "commanded speed. TensorBoard logs go to OUT/tensorboard, PPO checkpoints to "
        "OUT/checkpoints. PPO "
        "trains on the env its config's env_id names: slip_gym/SlipReturnMap-v0 (the "
        "template) or slip_gym/HumanoidRun-v0 (the G1, one step per stride, e.g. "
        "configs/agents/ppo_g1_robot.yaml), from scratch or from --init.",
    )
    p.add_argument("agent", choices=AGENT_NAMES, help="agent to build or train")
    p.add_argument("--out", required=True,
                   help="directory to save the agent to: new, empty, or a saved agent "
                   "(replaced); a folder holding anything an agent folder does not (notes, "
                   "other files or folders) or a file is refused")
    p.add_argument("--force", action="store_true",
                   help="replace --out even when it holds other files (they are deleted)")
    p.add_argument("--config", default=None,
                   help="agent YAML (default: configs/agents/<agent>.yaml)")
    p.add_argument("--params", default="human",
                   help="SLIP parameter set in configs/slip/ or a YAML path (default: human)")
    p.add_argument("--dataset", default=None,
                   help="inverse_net: train on this .npz (default: generate one per config; "
                   "inverse_net_3d and inverse_net_energy always generate their own)")
    p.add_argument("--resume", default=None,
                   help="ppo, ppo_3d, ppo_energy: resume from this checkpoint .zip (or 'latest' in "
                   "OUT/checkpoints)")
    p.add_argument("--total-steps", type=count("ppo.total_timesteps"),
                   default=None,
                   help="ppo, ppo_3d, ppo_energy: environment steps, strides on the robot "
                   "(overrides config total_timesteps; at most 1000000000)")
    p.add_argument("--init", default=None,
                   help="ppo: start from the weights of this saved ppo agent (e.g. one "
                   "trained on the template, fine-tuned here on the robot); its SLIP "
                   "parameters, bounds and net_arch must match")
    p.add_argument("--eval-pairs", type=count("evaluation.pairs"),
                   default=2000, help="held-out pairs for the final evaluation (default: "
                   "2000; at most 1000000)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)
