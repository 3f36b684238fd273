"""The ``slip-gym`` command: parses arguments and dispatches to ``slip_gym.commands``.

Each module in :mod:`slip_gym.commands` defines ``register(subparsers)``, which adds
its sub-command with a ``func(args) -> int`` default (and, where an interrupted run
leaves more than nothing, an ``interrupted`` default saying what); adding a command is
one new file. Bad input and Ctrl-C end a command with one line on stderr (exit status 2
and 130).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

import slip_gym.commands


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="slip-gym",
        description="SLIP return-map and humanoid running environments, foot-placement "
        "agents and their comparison.",
    )
    parser.add_argument("--version", action="version", version=f"slip-gym {slip_gym.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for info in sorted(pkgutil.iter_modules(slip_gym.commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"slip_gym.commands.{info.name}")
        module.register(sub)
    return parser


#: What an interrupted command leaves, unless its sub-parser sets ``interrupted``.
INTERRUPTED = "nothing was written: every output is replaced only when it is complete"


def main(argv: list[str] | None = None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("slip-gym: interrupted", file=sys.stderr)
        return 130
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        # Ctrl-C: one line saying what is left, not the traceback of wherever it landed
        kept = getattr(args, "interrupted", INTERRUPTED)
        print(f"slip-gym {args.command}: interrupted; {kept}", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError) as err:
        # bad input (values, types, files, permissions): one line naming it
        text = str(err) if not isinstance(err, OSError) or not err.filename else \
            f"{err.strerror or err}: {err.filename}"
        print(f"slip-gym {args.command}: error: {text}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
