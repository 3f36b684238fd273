"""``slip-gym generate-data``: sample the return map into an ``.npz`` training set."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from slip_gym.commands import count, non_negative_int
from slip_gym.config import CONFIG_DIR, load_slip_config, load_yaml


def _is_dataset(path: Path) -> bool:
    """Whether ``path`` is an ``.npz`` written by ``generate-data`` (x, y, metadata)."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            return {"x.npy", "y.npy", "metadata.npy"} <= set(z.namelist())
    except (OSError, zipfile.BadZipFile):
        return False


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: every command module is imported by `slip-gym --help`
    from slip_gym.agents.builder import dataset_config
    from slip_gym.agents.dataset import generate_dataset, save_dataset
    from slip_gym.io import check_output_file

    out_path = Path(args.out)
    if out_path.suffix != ".npz":
        raise ValueError(f"--out must be a .npz path, got {args.out!r}")
    check_output_file(out_path, _is_dataset, args.force, "--out")

    path = args.config if args.config is not None else CONFIG_DIR / "agents" / "dataset.yaml"
    overrides = load_yaml(path)
    if args.n_valid is not None:
        overrides["n_valid"] = args.n_valid
    if args.seed is not None:
        overrides["seed"] = args.seed
    config = dataset_config(args.params, overrides)
    params = load_slip_config(args.params).params
    dataset = generate_dataset(params, config, progress=not args.quiet)
    out = save_dataset(dataset, args.out)
    meta = dataset.metadata
    print(f"wrote {out}: {meta['kept']} samples from {meta['simulated']} strides in "
          f"{meta['seconds']:.1f} s; sha256 {meta['hash'][:16]}")
    print("counts: " + json.dumps(meta["counts"]))
    return 0


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "generate-data",
        help="sample the SLIP return map into an inverse-map training set (.npz)",
        description="Sample (v0, angle0) uniformly, simulate one stride, keep successful "
        "strides on the increasing branch whose next speed lies in the target range, and "
        "save x=[v0, v1], y=angle0 with metadata (params, ranges, seed, counts, hash).",
    )
    p.add_argument("--out", required=True,
                   help="output .npz path: new, or a dataset written earlier (replaced); any "
                   "other file is refused")
    p.add_argument("--force", action="store_true",
                   help="replace --out even when it is not a dataset")
    p.add_argument("--params", default="human",
                   help="SLIP parameter set in configs/slip/ or a YAML path (default: human)")
    p.add_argument("--config", default=None,
                   help="dataset YAML (default: configs/agents/dataset.yaml)")
    p.add_argument("--n-valid", type=count("dataset.samples"),
                   default=None, help="samples to keep (overrides config; at most 10000000, "
                   "about 1 GB and 5 min)")
    p.add_argument("--seed", type=non_negative_int, default=None,
                   help="random seed (overrides config)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
