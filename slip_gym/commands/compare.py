"""``slip-gym compare``: run a comparison preset and write its results folder."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from slip_gym.commands import count


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare",
        help="compare foot-placement agents on one set of episodes",
        description="Build or load every agent of the config (cached artifacts are reused, "
        "missing ones trained with their configs, agents with random training once per "
        "training seed), evaluate all of them on the same episodes of every evaluation "
        "seed, and write summary.csv/md, paired.csv (probability of improvement and paired "
        "error difference of every pair of agents), timing.csv, config.yaml, "
        "versions.json, plots/ and tensorboard/ into the output folder.",
    )
    p.add_argument("--config", required=True,
                   help="a preset in configs/compare/ (default, robustness, scaling, ...) or "
                   "a YAML path; a preset with 'experiment: scaling' runs the 2- vs 3-input "
                   "scaling experiment instead (only --out and --quiet apply to it)")
    p.add_argument("--out", type=Path, default=None,
                   help="results folder (default: results/<config name>): new, empty or an "
                   "earlier results folder, which is replaced as a whole when the run "
                   "completes; a folder holding anything a results folder does not, or a file, is "
                   "refused")
    p.add_argument("--force", action="store_true",
                   help="replace --out even when it holds other files (they are deleted)")
    p.add_argument("--backend", choices=("serial", "process", "ray"), default=None,
                   help="where jobs run: in this process, a local process pool, or a Ray "
                   "cluster (default: the config's, normally process)")
    p.add_argument("--workers", type=count("compare.workers"), default=None,
                   help="parallel jobs for the process pool / local Ray (default: config; "
                   "at most 256)")
    p.add_argument("--address", "--ray-address", dest="ray_address", default=None,
                   metavar="ADDR",
                   help="--backend ray: the cluster to run the jobs on (one CPU each, spread "
                   "over its nodes; slip-gym installed on every node): 'auto' (the cluster "
                   "this machine is a node of), 'HOST:PORT' (its head node's GCS port, as "
                   "`ray start --head` prints it) or 'ray://HOST:PORT' (its Ray Client "
                   "server, 10001 by default); default: the config's ray_address, else a "
                   "local Ray instance of --workers CPUs")
    p.add_argument("--seeds", type=count("compare.seeds"), default=None,
                   help="override the number of evaluation seeds (at most 1000)")
    p.add_argument("--train-seeds", type=count("compare.train_seeds"), default=None,
                   help="override how many times each agent with random training "
                   "(inverse_net, ppo) is trained, seeds seed, seed + 1, ... (at most 100)")
    p.add_argument("--episodes", type=count("compare.episodes"), default=None,
                   help="override the episodes per seed (at most 10000; the config's other "
                   "ceilings, e.g. 10 million strides in all, are listed in docs/guide.md)")
    p.add_argument("--artifacts", default=None,
                   help="folder of cached agents (default: the config's, normally artifacts/)")
    p.add_argument("--no-tensorboard", action="store_true", help="skip the TensorBoard runs")
    p.add_argument("--trust-old-format", action="store_true",
                   help="load saved 'directory' agents of format 1, before agents carried a "
                   "digest (an edit of their files cannot be detected)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_run, interrupted="the results folder is as it was; the agents built "
                   "so far are kept in the artifacts folder and reused by the next run")


def config_from_args(args: argparse.Namespace) -> Any:
    """The preset of ``--config`` with the options' overrides, checked (a comparison's
    :class:`~slip_gym.compare.config.CompareConfig`, or a scaling preset as it is)."""
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.compare.config import ScalingPreset, load_preset

    config = load_preset(args.config)
    if isinstance(config, ScalingPreset):
        return config
    changes = {k: v for k, v in {
        "backend": args.backend, "workers": args.workers, "ray_address": args.ray_address,
        "seeds": args.seeds, "train_seeds": args.train_seeds, "episodes": args.episodes,
        "artifacts": args.artifacts,
    }.items() if v is not None}
    if args.no_tensorboard:
        changes["tensorboard"] = False
    if args.trust_old_format:
        changes["trust_old_format"] = True
    return config.replace(**changes)


def _run(args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    import matplotlib

    matplotlib.use("Agg")
    from slip_gym.compare import run_compare
    from slip_gym.compare.config import ScalingPreset

    config = config_from_args(args)
    if isinstance(config, ScalingPreset):
        return _run_scaling(config, args)
    out = args.out or Path("results") / config.name
    result = run_compare(config, out, progress=not args.quiet, force=args.force)
    print((result.out / "summary.md").read_text())
    print(f"results in {result.out}")
    return 0


def _run_scaling(preset, args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    from slip_gym.compare.scaling import ScalingConfig, run_scaling_into
    from slip_gym.config import CONFIG_DIR, load_slip_config, load_yaml

    path = preset.config or CONFIG_DIR / "agents" / "scaling.yaml"
    data = {**load_yaml(path), **preset.overrides}
    config = ScalingConfig.from_dict(data, str(path))
    out = args.out or Path("results") / preset.name
    run_scaling_into(load_slip_config(preset.params).params, config, out,
                     progress=not args.quiet, force=args.force)
    print((Path(out) / "scaling.md").read_text())
    print(f"results in {out}")
    return 0
