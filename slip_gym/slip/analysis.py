"""Analysis of the return map: fixed points and their stability, feasible angles,
reachable speeds.

A fixed point of the map at angle ``alpha`` is a speed ``v*`` with ``f(v*, alpha) = v*``;
it is stable when the slope ``|df/dv| < 1`` there (a period-1 running gait that
recovers from small speed perturbations without control, Seyfarth et al. 2002).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from slip_gym.slip import dynamics as _dyn
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import return_map_codes, stride_trajectory

__all__ = [
    "FixedPoint",
    "feasible_angle_interval",
    "fixed_point_curve",
    "fixed_point_flight",
    "fixed_points",
    "map_slope",
    "max_touchdown_speed",
    "reachable_speed_range",
    "stride_period",
]


@dataclass(frozen=True)
class FixedPoint:
    """A period-1 gait: ``f(speed, angle) = speed``; ``slope = df/dv`` at it."""

    speed: float
    angle: float
    slope: float

    @property
    def stable(self) -> bool:
        return abs(self.slope) < 1.0


def _f(v: float, alpha: float, p: SlipParams) -> tuple[float, int]:
    out = _dyn.stride_scalar(v, alpha, p.mass, p.stiffness, p.rest_length, p.gravity, p.energy)
    return out[0], out[1]


def max_touchdown_speed(angle: float, params: SlipParams) -> float:
    """Largest apex speed [m/s] whose apex is still above the touchdown height."""
    p = params
    drop_energy = p.energy - p.mass * p.gravity * p.rest_length * math.sin(angle)
    return math.sqrt(2.0 * drop_energy / p.mass) if drop_energy > 0 else 0.0


def map_slope(speed: float, angle: float, params: SlipParams, step: float = 1e-5) -> float:
    """Central finite difference ``df/dv`` [-] (NaN if either side fails)."""
    hi, s_hi = _f(speed + step, angle, params)
    lo, s_lo = _f(speed - step, angle, params)
    if s_hi != _dyn.OK or s_lo != _dyn.OK:
        return math.nan
    return (hi - lo) / (2.0 * step)


def fixed_points(
    angle: float,
    params: SlipParams,
    speed_range: tuple[float, float] | None = None,
    samples: int = 400,
) -> list[FixedPoint]:
    """All fixed points of ``f(., angle)`` in ``speed_range`` (default: every speed with a
    touchdown), located by sign changes of ``f(v) - v`` on a grid and refined with Brent's
    method to 1e-12 m/s; sorted by speed."""
    lo, hi = speed_range if speed_range is not None else (0.0, max_touchdown_speed(angle, params))
    grid = np.linspace(lo, hi, samples)
    v_next, codes = return_map_codes(grid, angle, params)
    g = v_next - grid
    points: list[FixedPoint] = []
    for i in range(samples - 1):
        if codes[i] != _dyn.OK or codes[i + 1] != _dyn.OK:
            continue
        if g[i] == 0.0:
            root = float(grid[i])
        elif g[i] * g[i + 1] < 0.0:
            root = brentq(
                lambda v: _f(v, angle, params)[0] - v, grid[i], grid[i + 1], xtol=1e-12
            )
        else:
            continue
        points.append(FixedPoint(float(root), float(angle), map_slope(root, angle, params)))
    return points


def feasible_angle_interval(
    speed: float,
    params: SlipParams,
    angle_bounds: tuple[float, float] = (0.05, math.pi / 2),
    samples: int = 256,
    tol: float = 1e-10,
) -> tuple[float, float]:
    """The widest interval of touchdown angles [rad] whose stride succeeds from ``speed``.

    Found on a grid of ``samples`` angles in ``angle_bounds``, the ends refined by
    bisection to ``tol``; ``(nan, nan)`` if no grid angle succeeds.
    """
    grid = np.linspace(angle_bounds[0], angle_bounds[1], samples)
    _, codes = return_map_codes(speed, grid, params)
    ok = codes == _dyn.OK
    if not ok.any():
        return math.nan, math.nan
    # longest run of successes
    best = (0, 0)
    start = None
    for i, flag in enumerate(np.append(ok, False)):
        if flag and start is None:
            start = i
        elif not flag and start is not None:
            if i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    i0, i1 = best[0], best[1] - 1

    def edge(good: float, bad: float) -> float:
        while abs(good - bad) > tol:
            mid = 0.5 * (good + bad)
            if _f(speed, mid, params)[1] == _dyn.OK:
                good = mid
            else:
                bad = mid
        return good

    low = edge(grid[i0], grid[i0 - 1]) if i0 > 0 else float(grid[0])
    high = edge(grid[i1], grid[i1 + 1]) if i1 < samples - 1 else float(grid[-1])
    return float(low), float(high)


def reachable_speed_range(
    speed: float, params: SlipParams, angle_min: float, angle_max: float, samples: int = 9
) -> tuple[float, float]:
    """(min, max) next apex speed over ``samples`` angles in [angle_min, angle_max] whose
    stride succeeds; ``(nan, nan)`` if none does. Every speed in between is reached by
    some angle when the successful angles form one interval (continuity of ``f``)."""
    if samples < 2:
        raise ValueError(f"samples must be >= 2, got {samples!r}")
    p = params
    lo, hi = _dyn.reachable_range(
        float(speed), float(angle_min), float(angle_max), int(samples),
        p.mass, p.stiffness, p.rest_length, p.gravity, p.energy,
    )
    return float(lo), float(hi)


def fixed_point_flight(speed: float, angle: float, params: SlipParams) -> float:
    """Flight time [s] of the period-1 gait at ``(speed, angle)``: the apex falls to the
    touchdown height ``l0 sin(angle)`` and, by symmetry, lift-off is at that height too
    (0 where the apex is not above it)."""
    p = params
    drop = float(p.apex_height(speed)) - p.rest_length * math.sin(angle)
    return 2.0 * math.sqrt(2.0 * drop / p.gravity) if drop > 0.0 else 0.0


def fixed_point_curve(
    params: SlipParams, angles: np.ndarray, min_flight: float = 0.0, samples: int = 200
) -> list[FixedPoint]:
    """The fixed points of every angle [rad] in ``angles`` whose gait keeps at least
    ``min_flight`` [s] of flight, sorted by speed: the speeds the template can hold."""
    if not (math.isfinite(min_flight) and min_flight >= 0.0):
        raise ValueError(f"min_flight must be finite and >= 0, got {min_flight!r}")
    points = [
        fp for angle in np.asarray(angles, dtype=float).ravel()
        for fp in fixed_points(float(angle), params, samples=samples)
        if fixed_point_flight(fp.speed, fp.angle, params) >= min_flight
    ]
    return sorted(points, key=lambda fp: fp.speed)


def stride_period(params: SlipParams, speed: float, angle_lo: float, angle_hi: float,
                  samples: int = 241) -> float:
    """Apex-to-apex time [s] of the stride at ``speed`` [m/s] whose angle in ``[angle_lo,
    angle_hi]`` (``samples`` of them) comes closest to holding the speed, ``v_next =
    v``: the gait's stride period near that speed. NaN if no sampled stride succeeds."""

    angles = np.linspace(angle_lo, angle_hi, samples)
    v_next, codes = return_map_codes(np.full(samples, float(speed)), angles, params)
    gap = np.where(codes == _dyn.OK, np.abs(v_next - speed), np.inf)
    if not np.isfinite(gap).any():
        return math.nan
    return float(stride_trajectory(speed, float(angles[np.argmin(gap)]), params).apex_time)
