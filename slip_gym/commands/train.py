"""``slip-gym train <agent>``: build or train an agent and save it to a directory."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from slip_gym.commands import count, non_negative_int

AGENT_NAMES = ("deadbeat", "lookup_table", "inverse_net", "ppo", "raibert",
               "deadbeat_3d", "lookup_table_3d", "inverse_net_3d", "ppo_3d", "raibert_3d",
               "deadbeat_energy", "lookup_table_energy", "inverse_net_energy", "raibert_energy",
               "ppo_energy")


def quick_evaluation(agent: Any, n_pairs: int = 2000, seed: int = 12345) -> dict[str, float]:
    """Tracking figures on ``n_pairs`` held-out feasible pairs (see agents.evaluation);
    for a steering agent, speed and heading errors on held-out reachable targets (see
    agents.evaluation); for an agent of the energy-regulating SLIP, errors from the
    commanded speed on held-out feasible queries (see agents.evaluation)."""
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.agents import SteeringAgent
    from slip_gym.agents.base import EnergyAgent
    from slip_gym.agents.evaluation import agent_stats, feasible_pairs

    if isinstance(agent, EnergyAgent):
        # imported on use: `slip-gym --help` imports every command module
        from slip_gym.agents.evaluation import energy_agent_stats, feasible_energy_queries

        return energy_agent_stats(agent, feasible_energy_queries(agent, n_pairs,
                                                                 seed=seed)).as_dict()
    c = agent.config
    if isinstance(agent, SteeringAgent):
        # imported on use: `slip-gym --help` imports every command module
        from slip_gym.agents.evaluation import agent_steering_stats, reachable_targets

        targets = reachable_targets(agent.params, n_pairs, c.speed_min, c.speed_max,
                                    c.angle_min, c.angle_max, c.azimuth_max, c.heading_max,
                                    seed=seed)
        return agent_steering_stats(agent, *targets).as_dict()
    v0, target, _ = feasible_pairs(agent.params, n_pairs, c.speed_min, c.speed_max,
                                   c.angle_min, c.angle_max, seed=seed)
    return agent_stats(agent, v0, target).as_dict()


def _for_env(args: argparse.Namespace) -> tuple[str, str, Any, dict[str, Any]]:
    """``(agent kind, SLIP set, agent YAML, overrides)`` of ``train AGENT --env ID``: the
    algorithm's agent for the env's template (another template's agent refused naming
    both), the env's SLIP set (``--params`` must be it), and for PPO the env as its
    training env (on a robot env with ``configs/agents/ppo_g1_robot.yaml``'s fine-tuning
    schedule unless ``--config`` is given)."""
    # imported on use: `slip-gym --help` imports every command module
    import gymnasium as gym

    import slip_gym  # noqa: F401  (registers the environments)
    from slip_gym.agents import agent_class, agent_for_template, algorithm_of
    from slip_gym.config import CONFIG_DIR, slip_set_of

    if args.env not in gym.registry:
        known = sorted(i for i in gym.registry if i.startswith("slip_gym/"))
        raise ValueError(f"--env {args.env!r}: not a registered env; the slip_gym ones: {known}")
    env = gym.make(args.env)
    try:
        template = env.unwrapped.template
    finally:
        env.close()
    kind = agent_for_template(args.agent, template, f"--env {args.env}")
    slip = slip_set_of(template)
    if args.params is not None and args.params != slip:
        raise ValueError(f"--params {args.params!r}: {args.env} runs on the SLIP set {slip!r} "
                         "(leave --params out with --env)")
    config, overrides = args.config, {}
    if algorithm_of(kind) == "ppo":
        overrides["env_id"] = args.env
        on_template = args.env == agent_class(kind).config_class.template_env
        if config is None and not on_template:
            config = CONFIG_DIR / "agents" / "ppo_g1_robot.yaml"
    return kind, slip, config, overrides


def _vec_env_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The config overrides of ``--workers`` and ``--backend`` (``n_envs``, ``vec_env``),
    refused for an agent that steps no environments, and ``--address`` without
    ``--backend ray``; with ``--backend ray``, Ray must be installed."""
    given = [f"--{name}" for name in ("workers", "backend", "address")
             if getattr(args, name) is not None]
    if not given:
        return {}
    if not args.agent.startswith("ppo"):
        raise ValueError(f"{'/'.join(given)}: {args.agent} steps no environments; only ppo "
                         "does")
    if args.address is not None and args.backend != "ray":
        raise ValueError(f"--address {args.address!r}: a Ray cluster's address, for "
                         "--backend ray only")
    overrides: dict[str, Any] = {}
    if args.workers is not None:
        overrides["n_envs"] = args.workers
    if args.backend == "ray":
        # imported on use: Ray is optional, and `slip-gym --help` imports this module
        from slip_gym.agents.ray_backend import import_ray, parse_address

        import_ray()
        if args.address is not None:
            parse_address(args.address, "--address")
        overrides["vec_env"] = "ray"
    elif args.workers == 1:
        overrides["vec_env"] = "dummy"
    else:  # --backend subprocess, or --workers N > 1
        overrides["vec_env"] = "subproc"
    return overrides


def _seed_override(args: argparse.Namespace) -> dict[str, Any]:
    """``{"seed": --seed}`` for an agent whose training is random (its config has a
    ``seed``), refused for one without; ``{}`` without ``--seed``."""
    if args.seed is None:
        return {}
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.agents import agent_class

    if "seed" not in {f.name for f in dataclasses.fields(agent_class(args.agent).config_class)}:
        raise ValueError(f"--seed {args.seed}: {args.agent} has no random training (no seed "
                         "in its config)")
    return {"seed": args.seed}


@contextlib.contextmanager
def _ray_connection(args: argparse.Namespace) -> Iterator[None]:
    """With ``--backend ray``: connected to the cluster of ``--address`` (or a new local
    Ray instance) for the block, the connection made here ended after it."""
    if args.backend != "ray":
        yield
        return
    # imported on use: Ray is optional, and `slip-gym --help` imports this module
    from slip_gym.agents.ray_backend import connect, import_ray

    owned = connect(args.address, what="--address")
    try:
        yield
    finally:
        if owned:
            import_ray().shutdown()


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: every command module is imported by `slip-gym --help`
    from slip_gym.agents import make
    from slip_gym.agents.base import agent_folder_names
    from slip_gym.agents.builder import agent_config, build_agent
    from slip_gym.agents.evaluation import SteeringStats, TrackingStats
    from slip_gym.config import load_slip_config
    from slip_gym.io import check_output_dir

    out = Path(args.out)
    # before any training log is written there: never into a folder that is not ours
    check_output_dir(out, agent_folder_names(out), args.force, "--out")
    if args.force and out.exists() and not out.is_dir():
        out.unlink()
    stepping = _vec_env_overrides(args)  # before any work: Ray may be missing
    overrides: dict[str, Any] = {}
    if args.env is not None:
        args.agent, args.params, args.config, overrides = _for_env(args)
    overrides |= stepping | _seed_override(args)
    if overrides:
        slip = args.params or "human"
        agent = make(args.agent, params=load_slip_config(slip).params,
                     **agent_config(args.agent, slip, args.config, overrides))
    else:
        agent = build_agent(args.agent, args.config, args.params or "human")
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
        with _ray_connection(args):
            agent.train(out_dir=out, resume=args.resume, total_timesteps=args.total_steps,
                        progress=not args.quiet, init=args.init,
                        trust_old_format=args.trust_old_format)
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
        "an agent from its config (configs/agents/<agent>.yaml unless the SLIP set names "
        "another) and the SLIP parameter set, evaluate it "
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
    p.add_argument("agent", choices=AGENT_NAMES,
                   help="agent to build or train (with --env, an algorithm's name builds it "
                   "for the env's template)")
    p.add_argument("--out", required=True,
                   help="directory to save the agent to: new, empty, or a saved agent "
                   "(replaced); a folder holding anything an agent folder does not (notes, "
                   "other files or folders) or a file is refused")
    p.add_argument("--force", action="store_true",
                   help="replace --out even when it holds other files (they are deleted)")
    p.add_argument("--config", default=None,
                   help="agent YAML (default: the one the --params set names for the agent "
                   "in its agent_configs section, else configs/agents/<agent>.yaml)")
    p.add_argument("--params", default=None,
                   help="SLIP parameter set in configs/slip/ or a YAML path (default: human, "
                   "or the --env's set)")
    p.add_argument("--env", default=None, metavar="ID",
                   help="build the agent for this registered env's template and SLIP set "
                   "(an algorithm's name, e.g. deadbeat, gives that template's agent: "
                   "deadbeat_energy on slip_gym/HumanoidRun-v2); ppo trains on the env "
                   "itself, on a robot env with configs/agents/ppo_g1_robot.yaml's schedule "
                   "unless --config is given, typically with --init")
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
    p.add_argument("--workers", type=count("ppo.n_envs"), default=None,
                   help="ppo, ppo_3d, ppo_energy: step this many environments, each in its "
                   "own process (SB3's SubprocVecEnv; overrides config n_envs and vec_env; "
                   "1: one env in this process), or with --backend ray in Ray actors")
    p.add_argument("--backend", choices=("subprocess", "ray"), default=None,
                   help="ppo, ppo_3d, ppo_energy: where the training environments step: "
                   "subprocess (the default with --workers: one local process each, 1 "
                   "worker in this process) or ray (Ray actors spread over the cluster of "
                   "--address, one environment each while the cluster has a CPU for each, "
                   "else a few each; the same seed gives the same weights as subprocess; "
                   "needs pip install 'slip-gym[ray]' and slip-gym on every node); without "
                   "--workers the config's n_envs environments")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="--backend ray: the cluster to train on: 'auto' (the cluster this "
                   "machine is a node of), 'HOST:PORT' (its head node's GCS port, 6379 by "
                   "default, as `ray start --head` prints it) or 'ray://HOST:PORT' (its "
                   "Ray Client server, 10001 by default); default: a local Ray instance "
                   "started for the run")
    p.add_argument("--seed", type=non_negative_int, default=None,
                   help="inverse_net, ppo: the training seed (overrides config seed), e.g. "
                   "0, 1, 2 for three training seeds of one config")
    p.add_argument("--init", default=None,
                   help="ppo: start from the weights of this saved ppo agent (e.g. one "
                   "trained on the template, fine-tuned here on the robot); its SLIP "
                   "parameters, bounds and net_arch must match")
    p.add_argument("--trust-old-format", action="store_true",
                   help="--init: accept an agent saved in format 1, before agents carried a "
                   "digest (an edit of its files cannot be detected)")
    p.add_argument("--eval-pairs", type=count("evaluation.pairs"),
                   default=2000, help="held-out pairs for the final evaluation (default: "
                   "2000; at most 1000000)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run, interrupted="the agent was not saved; --out holds what it held "
                   "before and the training logs written so far (tensorboard/ and, for ppo, "
                   "checkpoints/, from which --resume latest continues)")
