"""Energy-regulating return-map speed and accuracy, against the conservative map and scipy's
solve_ivp measured in the same run (the G1 SLIP set).

Prints: batched throughput of :func:`energy_return_map_codes` and of the conservative
:func:`return_map_codes` on the same (speed, angle) pairs (one core), their ratio,
single-call latency, the same strides by ``solve_ivp`` (DOP853 with bottom and lift-off
events, :mod:`slip_energy_reference`) and the largest difference from a tight
``solve_ivp`` reference, and the largest lift-off energy error.

    python benchmarks/bench_return_map_energy.py [--pairs N] [--scipy-pairs N] [--repeats N]
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import time

import numpy as np
from slip_energy_reference import reference_stride  # the independent solve_ivp stride

from slip_gym.config import load_slip_config
from slip_gym.slip import dynamics_energy as _dyne
from slip_gym.slip import energy_return_map, energy_return_map_codes, return_map_codes


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=100_000, help="batch size (default 100000)")
    parser.add_argument("--scipy-pairs", type=int, default=300,
                        help="strides timed with solve_ivp (default 300)")
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats (default 5)")
    args = parser.parse_args()

    p = load_slip_config("g1").params
    m, k, l0, g = p.mass, p.stiffness, p.rest_length, p.gravity
    rng = np.random.default_rng(0)
    v = rng.uniform(0.4, 1.6, args.pairs)
    a = np.radians(rng.uniform(76.0, 87.0, args.pairs))
    e_next = p.energy + rng.uniform(-10.0, 30.0, args.pairs)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}")
    energy_return_map_codes(v[:10], a[:10], e_next[:10], p)  # compile / load the caches
    return_map_codes(v[:10], a[:10], p)

    out: dict[str, tuple] = {}

    def energy_batch() -> None:
        out["energy"] = energy_return_map_codes(v, a, e_next, p)

    def conservative_batch() -> None:
        out["conservative"] = return_map_codes(v, a, p)

    t_energy = _median_time(energy_batch, args.repeats)
    t_cons = _median_time(conservative_batch, args.repeats)
    v_next, codes, _ = out["energy"]
    ok = codes == 0
    print(f"batch: {args.pairs} strides (0.4-1.6 m/s x 76-87 deg, E' = E - 10 .. E + 30 J, "
          f"{ok.mean():.1%} ok)")
    print(f"  energy map       median {t_energy * 1e3:7.1f} ms -> "
          f"{args.pairs / t_energy:,.0f} strides/s")
    print(f"  conservative map median {t_cons * 1e3:7.1f} ms -> "
          f"{args.pairs / t_cons:,.0f} strides/s (energy map takes {t_energy / t_cons:.2f}x)")

    n_single = 20_000
    vs, as_, es = v[:n_single].tolist(), a[:n_single].tolist(), e_next[:n_single].tolist()

    def singles() -> None:
        for vi, ai, ei in zip(vs, as_, es, strict=True):
            energy_return_map(vi, ai, ei, p)

    single_us = _median_time(singles, args.repeats) / n_single * 1e6
    print(f"single call energy_return_map(float, float, float): median {single_us:.2f} us")

    n = args.scipy_pairs
    batch_rate = args.pairs / t_energy
    for tol in (1e-8, 1e-10):
        t0 = time.perf_counter()
        ref = np.array([reference_stride(float(v[i]), float(a[i]), float(e_next[i]), m, k, l0,
                                         g, p.energy, tol)[0] for i in range(n)])
        scipy_s = (time.perf_counter() - t0) / n
        both = np.isfinite(v_next[:n]) & np.isfinite(ref)
        err = np.max(np.abs(v_next[:n][both] - ref[both])) if both.any() else math.nan
        print(f"solve_ivp DOP853 rtol=atol={tol:g} with events: {scipy_s * 1e6:,.0f} us per "
              f"stride; batch is {batch_rate * scipy_s:,.0f}x, single call "
              f"{scipy_s * 1e6 / single_us:,.0f}x faster; max |diff| {err:.2e} m/s")
    ref = np.array([reference_stride(float(v[i]), float(a[i]), float(e_next[i]), m, k, l0, g,
                                     p.energy, 1e-12)[0] for i in range(n)])
    both = np.isfinite(v_next[:n]) & np.isfinite(ref)
    print(f"accuracy vs solve_ivp rtol=atol=1e-12 on {both.sum()} ok strides: max |diff| "
          f"{np.max(np.abs(v_next[:n][both] - ref[both])):.2e} m/s")

    worst = 0.0
    for i in range(min(args.pairs, 20_000)):
        res = _dyne.energy_stride_scalar(v[i], a[i], e_next[i], m, k, l0, g, p.energy)
        if res[1] == 0:
            y, vx, vy = res[6:9]
            lift = m * g * y + 0.5 * m * (vx * vx + vy * vy)
            worst = max(worst, abs(lift - e_next[i]) / e_next[i])
    print(f"lift-off energy vs E' on the first {min(args.pairs, 20_000)} strides: max relative "
          f"error {worst:.1e}")


if __name__ == "__main__":
    main()
