"""Where the G1's centroidal angular momentum (CAM) comes from, on HumanoidRun-v0 and v1.

One steady episode per environment at ``--speed`` (deadbeat places ``--strides``
strides, the first ``--skip`` are not counted). Per stride, the pitch component
``k_y`` [kg m^2/s] of the CAM ``k = A_G,ang(q) qd`` about the CoM (world axes):

- **impact**: its change from the last tick before the stance sole's first MuJoCo
  contact force to ``--impact-ms`` after it (the touchdown impulse);
- **stance**: its change from there to the controller's lift-off (the ground moment
  about the CoM integrated over the stance);
- **lift-off split**: ``k`` at lift-off as the sum of the columns of ``A_G,ang`` times
  the joint velocities of each group: the floating base (the whole body turning and
  moving as one), the stance leg's joints, the swing leg's, the waist's and the arms'.

Printed as medians of the absolute values over the strides (the two stance legs
alternate, so signed medians would cancel), with ``--json`` for every stride::

    MUJOCO_GL=egl python benchmarks/bench_humanoid_momentum.py --json results/momentum.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from slip_gym.compare.momentum import GROUPS, measure


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--envs", nargs="+",
                        default=["slip_gym/HumanoidRun-v0", "slip_gym/HumanoidRun-v1"],
                        help="environment ids")
    parser.add_argument("--speed", type=float, default=0.9, help="steady target [m/s]")
    parser.add_argument("--strides", type=int, default=16, help="strides per episode")
    parser.add_argument("--skip", type=int, default=3, help="settling strides not counted")
    parser.add_argument("--impact-ms", type=float, default=10.0,
                        help="length of the touchdown impact window [ms]")
    parser.add_argument("--json", type=Path, default=None, help="write every stride here")
    args = parser.parse_args()

    out = {}
    print(f"pitch CAM k_y [kg m^2/s], {args.speed} m/s, medians over strides "
          f"{args.skip}..{args.strides - 1}")
    print(f"{'env':<26}{'n':>3}{'|impact|':>8}{'|stance|':>8}{'|lift-off|':>11}  "
          + "  ".join(f"|{g}|" for g in GROUPS))
    for env_id in args.envs:
        rows = measure(env_id, args.speed, args.strides, args.impact_ms)[args.skip:]
        out[env_id] = rows
        if not rows:
            print(f"{env_id:<26} no completed stride after {args.skip}")
            continue

        def med(key: str, absolute: bool = False, rows=rows) -> float:
            values = np.array([r[key] for r in rows])
            return float(np.median(np.abs(values) if absolute else values))

        print(f"{env_id:<26}{len(rows):>3}{med('impact_y', True):>8.2f}"
              f"{med('stance_y', True):>8.2f}"
              f"{med('liftoff_y', True):>11.2f}  "
              + "  ".join(f"{med(f'liftoff_{g}_y', True):>{len(g) + 2}.2f}" for g in GROUPS))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=1))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
