"""``slip-gym plot``: figures written as PNG files."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from slip_gym.commands import check_list, positive_float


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
                    "(default: 62 65 68 71 74; at most 100 angles)")
    rm.add_argument("--speed-range", type=positive_float, nargs=2, default=[2.0, 6.0],
                    metavar=("LOW", "HIGH"), help="apex speed axis [m/s] (default: 2 6)")
    rm.set_defaults(func=_return_map)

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
                    help="output folder (default: %(default)s)")
    r3.add_argument("--speeds", type=float, nargs="+", default=[3.5, 4.0, 4.5, 5.0],
                    metavar="V", help="apex speeds [m/s] of the steering curves "
                    "(default: 3.5 4 4.5 5; at most 100 speeds)")
    r3.add_argument("--angle", type=float, default=68.0, metavar="DEG",
                    help="touchdown angle [deg] of the steering curves and the multiplier "
                    "(default: %(default)s)")
    r3.add_argument("--apex-speed", type=float, default=4.5, metavar="V",
                    help="apex speed [m/s] of the reachable set (default: %(default)s)")
    r3.set_defaults(func=_return_map_3d)


#: The figures ``plot return-map-3d`` writes into ``--out``.
PLOTS_3D = ("steering.png", "reachable_set_3d.png", "heading_multiplier.png")


def _return_map(args: argparse.Namespace) -> int:
    # imported on use: `slip-gym --help` imports every command module
    import matplotlib

    matplotlib.use("Agg")
    from slip_gym.config import load_slip_config
    from slip_gym.io import check_output_dir
    from slip_gym.plots import plot_return_map, plot_status_map, save_figure

    check_list(args.angles, "cli.curves", "--angles")
    names = ("return_map.png", "status_map.png")
    # the folder is shared with `plot return-map-3d`: its figures are ours too
    check_output_dir(args.out, (*names, *PLOTS_3D), args.force, "--out")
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
    from slip_gym.plots import (
        plot_heading_multiplier,
        plot_reachable_set_3d,
        plot_steering,
        save_figure,
    )

    check_list(args.speeds, "cli.curves", "--speeds")
    cfg = load_slip_config(args.params)
    box = (math.degrees(cfg.angle_min), math.degrees(cfg.angle_max))
    psi_max = math.degrees(cfg.azimuth_max)
    paths = [
        save_figure(plot_steering(cfg.params, tuple(args.speeds), args.angle, psi_max),
                    args.out / "steering.png"),
        save_figure(plot_reachable_set_3d(cfg.params, args.apex_speed, box, psi_max),
                    args.out / "reachable_set_3d.png"),
        save_figure(plot_heading_multiplier(cfg.params, angle_deg=args.angle),
                    args.out / "heading_multiplier.png"),
    ]
    print("\n".join(f"wrote {p}" for p in paths))
    return 0
