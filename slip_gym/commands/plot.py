"""``slip-gym plot``: figures written as PNG files."""

from __future__ import annotations

import argparse
from pathlib import Path

from slip_gym.commands import positive_float


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "plot",
        help="write figures (PNG)",
        description="Write figures as PNG files.",
    )
    kinds = parser.add_subparsers(dest="figure", metavar="FIGURE", required=True)
    rm = kinds.add_parser(
        "return-map",
        help="return map for several angles + status heatmap",
        description="Write return_map.png (next apex speed against apex speed for several "
        "touchdown angles, identity line, fixed points) and status_map.png (the stride "
        "outcome over apex speed x touchdown angle).",
    )
    rm.add_argument("--params", default="human",
                    help="named SLIP parameter set in configs/slip/ or a YAML path "
                    "(default: %(default)s)")
    rm.add_argument("--out", type=Path, default=Path("results/plots"),
                    help="output folder (default: %(default)s): new, empty or one holding "
                    "these figures already (only they are replaced); any other folder or "
                    "file is refused")
    rm.add_argument("--force", action="store_true",
                    help="write into --out even when it holds other files (those are kept; "
                    "a file at --out is replaced by the folder)")
    rm.add_argument("--angles", type=positive_float, nargs="+", default=[62, 65, 68, 71, 74],
                    metavar="DEG", help="touchdown angles in degrees from the horizontal "
                    "(default: 62 65 68 71 74)")
    rm.add_argument("--speed-range", type=positive_float, nargs=2, default=[2.0, 6.0],
                    metavar=("LOW", "HIGH"), help="apex speed axis [m/s] (default: 2 6)")
    rm.set_defaults(func=_return_map)


def _return_map(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from slip_gym.config import load_slip_config
    from slip_gym.io import check_output_dir
    from slip_gym.plots import plot_return_map, plot_status_map, save_figure

    names = ("return_map.png", "status_map.png")
    check_output_dir(args.out, names, (), args.force, "--out")
    if args.force and args.out.exists() and not args.out.is_dir():
        args.out.unlink()
    params = load_slip_config(args.params).params
    a = save_figure(
        plot_return_map(params, tuple(args.angles), tuple(args.speed_range)),
        args.out / names[0],
    )
    b = save_figure(plot_status_map(params), args.out / names[1])
    print(f"wrote {a}\nwrote {b}")
    return 0
