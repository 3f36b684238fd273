"""The energy-regulating SLIP stride by an independent integrator (scipy ``solve_ivp``,
DOP853 with events), and the golden table it writes for the tests:
``tests/data/slip_energy_return_map_golden.csv`` (rtol = atol = 1e-12), read by
``tests/test_return_map_energy.py``; ``bench_return_map_energy.py`` times it.

The reference follows the model of :mod:`slip_gym.slip.dynamics_energy` without its
code: closed-form fall to touchdown; stance integrated to the event ``r' = 0`` (maximum
compression, direction +1); the rest length set to
``l0 + d = r_b + sqrt(2 (E' - T_b - V_b) / k)`` (``fall`` if ``E' <= T_b + V_b``); stance
integrated on to the event ``r = l0 + d`` (direction +1); a ground event ``y = 0`` in both
phases is a ``fall``. Lift-off with ``vy <= 0`` is ``no_flight``, ``vx < -1e-9`` is
``backward``. Rows with ``E' = E`` integrate the stance in one piece.

    python benchmarks/slip_energy_reference.py [--rows-g1 N] [--rows-human N]
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "slip_energy_return_map_golden.csv"
FIELDS = ("mass", "stiffness", "rest_length", "gravity", "energy", "next_energy",
          "apex_speed", "touchdown_angle", "next_apex_speed", "rest_length_change",
          "status")
TOL = 1e-12
#: (mass, stiffness, rest_length, gravity, energy): the G1 and human SLIP sets.
G1 = (33.34, 15000.0, 0.671, 9.81, 239.4)
HUMAN = (80.0, 20000.0, 1.0, 9.81, 1784.8)


def reference_stride(v: float, a: float, e_next: float, m: float, k: float, l0: float,
                     g: float, e: float, tol: float = TOL) -> tuple[float, float, str]:
    """(next apex speed, rest-length change d, status) of one stride, solve_ivp at
    rtol = atol = ``tol``."""
    nan = math.nan
    y_apex = (e - 0.5 * m * v * v) / (m * g)
    y_td = l0 * math.sin(a)
    drop = y_apex - y_td
    if not drop > 0.0:
        return nan, nan, "no_touchdown"
    t_end = 50.0 * math.pi / math.sqrt(k / m)

    def field(rest: float):
        def f(_t, z):
            r = math.hypot(z[0], z[1])
            acc = k / m * (rest / r - 1.0)
            return [z[2], z[3], acc * z[0], acc * z[1] - g]
        return f

    def ground(_t, z):
        return z[1]

    ground.terminal = True  # type: ignore[attr-defined]

    def bottom(_t, z):
        return (z[0] * z[2] + z[1] * z[3]) / math.hypot(z[0], z[1])

    bottom.terminal = True  # type: ignore[attr-defined]
    bottom.direction = 1  # type: ignore[attr-defined]
    z = [-l0 * math.cos(a), y_td, v, -math.sqrt(2.0 * g * drop)]
    d = 0.0
    rest = l0
    if e_next != e:
        sol = solve_ivp(field(l0), (0.0, t_end), z, method="DOP853", rtol=tol, atol=tol,
                        events=(bottom, ground))
        if sol.t_events[0].size == 0:
            return nan, nan, "fall"
        z = list(sol.y_events[0][0])
        r_b = math.hypot(z[0], z[1])
        spring = e_next - 0.5 * m * (z[2] ** 2 + z[3] ** 2) - m * g * z[1]
        if not spring > 0.0:
            return nan, nan, "fall"
        rest = r_b + math.sqrt(2.0 * spring / k)
        d = rest - l0

    def liftoff(_t, z):
        return math.hypot(z[0], z[1]) - rest

    liftoff.terminal = True  # type: ignore[attr-defined]
    liftoff.direction = 1  # type: ignore[attr-defined]
    sol = solve_ivp(field(rest), (0.0, t_end), z, method="DOP853", rtol=tol, atol=tol,
                    events=(liftoff, ground))
    if sol.t_events[0].size == 0:
        return nan, d, "fall"
    vx, vy = sol.y_events[0][0][2:4]
    if not vy > 0.0:
        return nan, d, "no_flight"
    if vx < -1e-9:
        return nan, d, "backward"
    return max(float(vx), 0.0), d, "ok"


def rows(n_g1: int, n_human: int, seed: int = 0) -> list[dict[str, float | str]]:
    rng = np.random.default_rng(seed)
    out: list[dict[str, float | str]] = []
    for params, n, speeds, angles_deg, e_span, de_span in (
        (G1, n_g1, (0.2, 1.6), (74.0, 89.0), (-5.0, 30.0), (-30.0, 35.0)),
        (HUMAN, n_human, (2.0, 6.0), (58.0, 80.0), (-50.0, 150.0), (-250.0, 250.0)),
    ):
        m, k, l0, g, e0 = params
        for i in range(n):
            e = e0 + rng.uniform(*e_span)
            v = rng.uniform(*speeds)
            a = math.radians(rng.uniform(*angles_deg))
            e_next = e if i % 10 == 0 else e + rng.uniform(*de_span)
            v_next, d, status = reference_stride(v, a, e_next, m, k, l0, g, e)
            out.append(dict(zip(FIELDS, (m, k, l0, g, e, e_next, v, a, v_next, d, status),
                                strict=True)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows-g1", type=int, default=200, help="G1 rows (default 200)")
    parser.add_argument("--rows-human", type=int, default=100,
                        help="human-runner rows (default 100)")
    args = parser.parse_args()
    table = rows(args.rows_g1, args.rows_human)
    tmp = OUT.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        writer.writeheader()
        for row in table:
            writer.writerow({key: repr(val) if isinstance(val, float) else val
                             for key, val in row.items()})
    tmp.replace(OUT)
    counts: dict[str, int] = {}
    for row in table:
        counts[str(row["status"])] = counts.get(str(row["status"]), 0) + 1
    print(f"wrote {OUT} ({len(table)} rows: {counts})")


if __name__ == "__main__":
    main()
