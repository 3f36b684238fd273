"""``slip-gym dashboard``: TensorBoard on localhost for a results folder."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from slip_gym.commands import port


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "dashboard",
        help="start TensorBoard for a results folder",
        description="Serve the TensorBoard runs of a comparison (RESULTS/tensorboard, or "
        "RESULTS itself if it holds event files) on localhost until interrupted.",
    )
    p.add_argument("results", type=Path, help="a results folder written by slip-gym compare")
    p.add_argument("--port", type=port, default=6006, help="port (default: %(default)s)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default: %(default)s, this machine only)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    """Replace this process by TensorBoard (``exec``): a signal to ``slip-gym dashboard``
    (Ctrl-C, ``kill -TERM``) reaches TensorBoard itself, so no server outlives it."""
    # imported here, not at the top: every command module is imported by `slip-gym --help`
    from slip_gym.compare.tensorboard_log import logdir_of, tensorboard_command

    cmd = tensorboard_command(args.results, args.port, args.host)
    logdir = logdir_of(args.results)
    if next(logdir.rglob("events.out.tfevents.*"), None) is None:
        print(f"no runs in {logdir} (no TensorBoard event files): the dashboard stays empty "
              f"until `slip-gym compare --out {args.results}` writes some", file=sys.stderr)
    print(f"TensorBoard at http://{args.host}:{args.port}/ (Ctrl-C to stop)", flush=True)
    sys.stderr.flush()
    os.execv(cmd[0], cmd)
    return 0  # not reached: execv does not return
