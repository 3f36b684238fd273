"""Spatial return-map speed and accuracy against scipy's solve_ivp, measured in the same run.

Prints: batched throughput (100 000 random (speed, angle, azimuth) triples, one core),
single-call latency of ``return_map_3d(float, float, float)``, and the same stride
computed by ``solve_ivp`` (DOP853 with a lift-off event, in the world frame at a random
heading), with the ratios, plus the largest difference from a tight ``solve_ivp``
reference. Targets: batch >= 300x solve_ivp at rtol 1e-8, single call <= 10 us.

    python benchmarks/bench_return_map_3d.py [--triples N] [--scipy-triples N]
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from slip_gym import SlipParams, return_map_3d
from slip_gym.slip import return_map_3d_codes
from slip_gym.slip.return_map_3d import wrap_angle


def scipy_stride_3d(v: float, a: float, psi: float, theta: float, p: SlipParams,
                    rtol: float) -> tuple[float, float]:
    """One stride with solve_ivp in the world frame: closed-form fall, integrated stance,
    event at r = l0. Returns (v', dtheta), NaN on failure."""
    m, k, l0, g = p.mass, p.stiffness, p.rest_length, p.gravity
    z_td = l0 * math.sin(a)
    drop = p.apex_height(v) - z_td
    if drop <= 0:
        return math.nan, math.nan

    def f(_t, s):
        r = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
        acc = k / m * (l0 / r - 1.0)
        return [s[3], s[4], s[5], acc * s[0], acc * s[1], acc * s[2] - g]

    def liftoff(_t, s):
        return math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) - l0

    def ground(_t, s):
        return s[2]

    liftoff.terminal = True
    liftoff.direction = 1
    ground.terminal = True
    c = l0 * math.cos(a)
    s0 = [-c * math.cos(theta + psi), -c * math.sin(theta + psi), z_td,
          v * math.cos(theta), v * math.sin(theta), -math.sqrt(2 * g * drop)]
    sol = solve_ivp(f, (0.0, 5.0), s0, method="DOP853", rtol=rtol, atol=rtol,
                    events=(liftoff, ground))
    if sol.t_events[0].size == 0:
        return math.nan, math.nan
    vx, vy, vz = sol.y_events[0][0][3:6]
    dtheta = wrap_angle(math.atan2(vy, vx) - theta)
    if not vz > 0 or abs(dtheta) > math.pi / 2:
        return math.nan, math.nan
    return math.hypot(vx, vy), dtheta


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--triples", type=int, default=100_000,
                        help="batch size (default 100000)")
    parser.add_argument("--scipy-triples", type=int, default=300,
                        help="triples timed with solve_ivp (default 300)")
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats (default 5)")
    args = parser.parse_args()

    p = SlipParams()
    rng = np.random.default_rng(0)
    n = args.triples
    v = rng.uniform(3.0, 5.5, n)
    a = rng.uniform(math.radians(62), math.radians(74), n)
    psi = rng.uniform(math.radians(-20), math.radians(20), n)
    theta = rng.uniform(-math.pi, math.pi, n)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}")
    return_map_3d_codes(v[:10], a[:10], psi[:10], p)  # compile / load the numba cache
    return_map_3d(5.0, 1.2, 0.1, p)

    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        v_next, dth, codes = return_map_3d_codes(v, a, psi, p)
        times.append(time.perf_counter() - t0)
    batch_rate = n / statistics.median(times)
    print(f"batch: {n} triples (3-5.5 m/s x 62-74 deg x +-20 deg, {(codes == 0).mean():.1%} ok),"
          f" median {statistics.median(times) * 1e3:.1f} ms -> {batch_rate:,.0f} strides/s")

    n_single = 20_000
    vs, as_, ps = v[:n_single].tolist(), a[:n_single].tolist(), psi[:n_single].tolist()
    lat = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        for vi, ai, pi in zip(vs, as_, ps, strict=True):
            return_map_3d(vi, ai, pi, p)
        lat.append((time.perf_counter() - t0) / n_single)
    single_us = statistics.median(lat) * 1e6
    print(f"single call return_map_3d(float, float, float): median {single_us:.2f} us per call "
          f"(target <= 10 us: {'met' if single_us <= 10 else 'NOT met'})")

    m = args.scipy_triples
    for rtol in (1e-8, 1e-10):
        t0 = time.perf_counter()
        ref = np.array([scipy_stride_3d(float(v[i]), float(a[i]), float(psi[i]),
                                        float(theta[i]), p, rtol) for i in range(m)])
        scipy_s = (time.perf_counter() - t0) / m
        both = np.isfinite(v_next[:m]) & np.isfinite(ref[:, 0])
        err_v = np.max(np.abs(v_next[:m][both] - ref[both, 0]))
        err_th = np.max(np.abs(dth[:m][both] - ref[both, 1]))
        ratio = batch_rate * scipy_s
        target = ""
        if rtol == 1e-8:
            target = f" (target >= 300x: {'met' if ratio >= 300 else 'NOT met'})"
        print(f"solve_ivp DOP853 rtol=atol={rtol:g} with events: {scipy_s * 1e6:,.0f} us per "
              f"stride; batch is {ratio:,.0f}x{target}, single call "
              f"{scipy_s * 1e6 / single_us:,.0f}x faster; max |diff| {err_v:.2e} m/s, "
              f"{err_th:.2e} rad")

    ref = np.array([scipy_stride_3d(float(v[i]), float(a[i]), float(psi[i]), float(theta[i]),
                                    p, 1e-12) for i in range(m)])
    both = np.isfinite(v_next[:m]) & np.isfinite(ref[:, 0])
    print(f"accuracy vs solve_ivp rtol=atol=1e-12 (world frame, random heading) on {both.sum()} "
          f"ok triples: max |diff| {np.max(np.abs(v_next[:m][both] - ref[both, 0])):.2e} m/s, "
          f"{np.max(np.abs(dth[:m][both] - ref[both, 1])):.2e} rad")


if __name__ == "__main__":
    main()
