"""Return-map speed and accuracy against scipy's solve_ivp, measured in the same run.

Prints: batched throughput (100 000 random (speed, angle) pairs, one core), single-call
latency, and the same stride computed by ``solve_ivp`` (DOP853 with a lift-off event),
plus the largest difference from a tight ``solve_ivp`` reference.

    python benchmarks/bench_return_map.py [--pairs N] [--scipy-pairs N]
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

from slip_gym import SlipParams, return_map
from slip_gym.slip import return_map_codes


def scipy_stride(v: float, a: float, p: SlipParams, rtol: float) -> float:
    """One stride with solve_ivp: closed-form fall, integrated stance, event at r = l0."""
    m, k, l0, g = p.mass, p.stiffness, p.rest_length, p.gravity
    y_td = l0 * math.sin(a)
    drop = p.apex_height(v) - y_td
    if drop <= 0:
        return math.nan

    def f(_t, z):
        r = math.hypot(z[0], z[1])
        acc = k / m * (l0 / r - 1.0)
        return [z[2], z[3], acc * z[0], acc * z[1] - g]

    def liftoff(_t, z):
        return math.hypot(z[0], z[1]) - l0

    def ground(_t, z):
        return z[1]

    liftoff.terminal = True
    liftoff.direction = 1
    ground.terminal = True
    z0 = [-l0 * math.cos(a), y_td, v, -math.sqrt(2 * g * drop)]
    sol = solve_ivp(f, (0.0, 5.0), z0, method="DOP853", rtol=rtol, atol=rtol,
                    events=(liftoff, ground))
    if sol.t_events[0].size == 0:
        return math.nan
    vx, vy = sol.y_events[0][0][2:4]
    return vx if vy > 0 and vx >= 0 else math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=100_000, help="batch size (default 100000)")
    parser.add_argument("--scipy-pairs", type=int, default=400,
                        help="pairs timed with solve_ivp (default 400)")
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats (default 5)")
    args = parser.parse_args()

    p = SlipParams()
    rng = np.random.default_rng(0)
    v = rng.uniform(3.0, 7.0, args.pairs)
    a = rng.uniform(math.radians(62), math.radians(74), args.pairs)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}")
    return_map_codes(v[:10], a[:10], p)  # compile / load the numba cache

    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        v_next, codes = return_map_codes(v, a, p)
        times.append(time.perf_counter() - t0)
    batch_rate = args.pairs / statistics.median(times)
    ok = codes == 0
    print(f"batch: {args.pairs} pairs (3-7 m/s x 62-74 deg, {ok.mean():.1%} ok), "
          f"median {statistics.median(times) * 1e3:.1f} ms -> {batch_rate:,.0f} strides/s")

    n_single = 20_000
    vs, as_ = v[:n_single].tolist(), a[:n_single].tolist()
    lat = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        for vi, ai in zip(vs, as_, strict=True):
            return_map(vi, ai, p)
        lat.append((time.perf_counter() - t0) / n_single)
    single_us = statistics.median(lat) * 1e6
    print(f"single call return_map(float, float): median {single_us:.2f} us per call")

    n = args.scipy_pairs
    for rtol in (1e-8, 1e-10):
        t0 = time.perf_counter()
        ref = [scipy_stride(float(v[i]), float(a[i]), p, rtol) for i in range(n)]
        scipy_s = (time.perf_counter() - t0) / n
        ours = v_next[:n]
        both = np.isfinite(ours) & np.isfinite(ref)
        err = np.max(np.abs(ours[both] - np.asarray(ref)[both])) if both.any() else math.nan
        print(f"solve_ivp DOP853 rtol=atol={rtol:g} with events: {scipy_s * 1e6:,.0f} us per "
              f"stride ({1 / scipy_s:,.0f} strides/s); batch is {batch_rate * scipy_s:,.0f}x, "
              f"single call {scipy_s * 1e6 / single_us:,.0f}x faster; max |diff| {err:.2e} m/s")

    ref = np.array([scipy_stride(float(v[i]), float(a[i]), p, 1e-12) for i in range(n)])
    both = np.isfinite(v_next[:n]) & np.isfinite(ref)
    print(f"accuracy vs solve_ivp rtol=atol=1e-12 on {both.sum()} ok pairs: max |diff| "
          f"{np.max(np.abs(v_next[:n][both] - ref[both])):.2e} m/s")


if __name__ == "__main__":
    main()
