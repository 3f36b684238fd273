"""``slip-gym plot``: figures written as PNG files."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from slip_gym.commands import check_list, positive_float

#: The figures each kind of plot writes into ``--out`` (either kind's folder is ours).
RETURN_MAP_FILES = ("return_map.png", "status_map.png")
RETURN_MAP_3D_FILES = ("steering.png", "reachable_set_3d.png", "heading_multiplier.png")
_PLOT_INTERRUPTED = ("each figure is written whole: those written before the interruption "
                     "are complete, the others are as they were")


def _angle_deg(text: str) -> float:
    """A touchdown angle [deg] from the horizontal: finite, in (0, 90]."""
    value = positive_float(text)
    if value > 90.0:
        raise argparse.ArgumentTypeError(f"must be a touchdown angle in (0, 90] deg, got "
                                         f"{value:g}")
    return value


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
    rm.add_argument("--angles", type=_angle_deg, nargs="+", default=[62, 65, 68, 71, 74],
                    metavar="DEG", help="touchdown angles in degrees from the horizontal, in "
                    "(0, 90] (default: 62 65 68 71 74; at most 100 angles)")
    rm.add_argument("--speed-range", type=positive_float, nargs=2, default=[2.0, 6.0],
                    metavar=("LOW", "HIGH"), help="apex speed axis [m/s], LOW < HIGH (default: "
                    "2 6)")
    rm.set_defaults(func=_return_map, interrupted=_PLOT_INTERRUPTED)

    r3 = kinds.add_parser(
        "return-map-3d",
        help="steering of the spatial SLIP: gain, reachable set, heading multiplier",
        description="Write steering.png (heading change against leg azimuth at several "
        "apex speeds, with the steering gain d dtheta / d psi at psi = 0), "
        "reachable_set_3d.png (the next apex (speed, heading change) reachable from one "
        "apex over the action box) and heading_multiplier.png (how a heading error grows "
        "over a stride: neutral with the azimuth measured from the velocity, 1 - G with a "
        "world-fixed azimuth).",
    )
    r3.add_argument("--params", default="human",
                    help="named SLIP parameter set in configs/slip/ or a YAML path; its "
                    "angle and azimuth bounds set the action box (default: %(default)s)")
    r3.add_argument("--out", type=Path, default=Path("results/plots"),
                    help="output folder (default: %(default)s): new, empty or one holding "
                    "the figures of `slip-gym plot` already (only these are replaced); any "
                    "other folder or file is refused")
    r3.add_argument("--force", action="store_true",
                    help="write into --out even when it holds other files (those are kept; "
                    "a file at --out is replaced by the folder)")
    r3.add_argument("--speeds", type=positive_float, nargs="+", default=[3.5, 4.0, 4.5, 5.0],
                    metavar="V", help="apex speeds [m/s] of the steering curves "
                    "(default: 3.5 4 4.5 5; at most 100 speeds)")
    r3.add_argument("--angle", type=_angle_deg, default=68.0, metavar="DEG",
                    help="touchdown angle [deg] of the steering curves and the multiplier "
                    "(default: %(default)s)")
    r3.add_argument("--apex-speed", type=positive_float, default=4.5, metavar="V",
                    help="apex speed [m/s] of the reachable set (default: %(default)s)")
    r3.set_defaults(func=_return_map_3d, interrupted=_PLOT_INTERRUPTED)


def _return_map(args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    import matplotlib

    matplotlib.use("Agg")
    from slip_gym.config import load_slip_config
    from slip_gym.io import check_output_dir
    from slip_gym.plots import plot_return_map, plot_status_map, save_figure

    low, high = args.speed_range
    if not low < high:
        raise ValueError(f"--speed-range: LOW must be below HIGH, got {low:g} {high:g}")
    check_list(args.angles, "cli.curves", "--angles")
    names = RETURN_MAP_FILES
    # the folder is shared with `plot return-map-3d`: its figures are ours too
    check_output_dir(args.out, names + RETURN_MAP_3D_FILES, args.force, "--out")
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


def _return_map_3d(args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    import matplotlib

    matplotlib.use("Agg")
    from slip_gym.config import load_slip_config
    from slip_gym.io import check_output_dir
    from slip_gym.plots import (
        plot_heading_multiplier,
        plot_reachable_set_3d,
        plot_steering,
        save_figure,
    )

    check_list(args.speeds, "cli.curves", "--speeds")
    check_output_dir(args.out, RETURN_MAP_FILES + RETURN_MAP_3D_FILES, args.force, "--out")
    if args.force and args.out.exists() and not args.out.is_dir():
        args.out.unlink()
    cfg = load_slip_config(args.params)
    for name, speeds in (("--speeds", args.speeds), ("--apex-speed", [args.apex_speed])):
        too_fast = [v for v in speeds if v >= cfg.params.max_apex_speed]
        if too_fast:
            raise ValueError(f"{name}: {too_fast[0]:g} m/s is not below the largest apex speed "
                             f"of {args.params!r}, {cfg.params.max_apex_speed:.4g} m/s")
    box = (math.degrees(cfg.angle_min), math.degrees(cfg.angle_max))
    psi_max = math.degrees(cfg.azimuth_max)
    steering, reachable, multiplier = (args.out / name for name in RETURN_MAP_3D_FILES)
    paths = [
        save_figure(plot_steering(cfg.params, tuple(args.speeds), args.angle, psi_max),
                    steering),
        save_figure(plot_reachable_set_3d(cfg.params, args.apex_speed, box, psi_max),
                    reachable),
        save_figure(plot_heading_multiplier(cfg.params, angle_deg=args.angle), multiplier),
    ]
    print("\n".join(f"wrote {p}" for p in paths))
    return 0
