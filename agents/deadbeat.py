"""``deadbeat``: the touchdown angle that makes the next apex speed equal the target.

Seed eq. 3: ``alpha* = argmin_{alpha in [alpha_min, alpha_max]} |v* - f(v, alpha)|``
on the exact return map ``f``. For the human runner ``f(v, .)`` is valid on one
interval of angles (below it the runner bounces backward, above it the foot cannot
touch down or the runner does not leave the ground) and increases with the angle up to
a peak; near the top speed it then decreases, so two angles can reach one target. We
stay on the increasing branch ``[alpha_lo, alpha_peak]``.

Algorithm (compiled; one query 82-130 us in ``benchmarks/bench_agents.py``, docs/results.md):

1. scan ``n_scan`` angles evenly over the bounds; the largest valid ``f`` gives the
   peak's neighbourhood, and walking left while ``f`` decreases gives the branch;
2. target inside the scanned values: bracket it between two scan points and solve
   ``f(v, alpha) = v*`` by Illinois regula falsi with a bisection step every fourth iteration;
3. target above the scanned maximum: refine the peak by golden-section search (invalid
   strides count as -inf), then solve in ``[alpha_i, alpha_peak]`` or, unreachable,
   return ``alpha_peak``;
4. target below the branch's first value: locate the validity boundary by bisection
   when the branch starts inside the bounds, solve there or, unreachable, return the
   end closest to the target.

An unreachable target gets the angle that comes closest along the branch; its residual
``f(v, alpha) - v*`` [m/s] is returned by :meth:`DeadbeatAgent.solve`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numba as nb
import numpy as np

from slip_gym.agents.base import (
    AgentConfig,
    FootPlacementAgent,
    check_counts,
    check_sizes,
)
from slip_gym.slip.dynamics import stride_scalar
from slip_gym.slip.params import SlipParams

__all__ = [
    "NO_VALID_ANGLE",
    "REACHED",
    "TOO_FAST",
    "TOO_SLOW",
    "DeadbeatAgent",
    "DeadbeatConfig",
    "DeadbeatResult",
    "Solutions",
    "solve_batch",
]

#: Outcome codes of :func:`solve_batch`.
REACHED = 0
TOO_FAST = 1  # target above every speed the branch reaches
TOO_SLOW = 2  # target below every speed the branch reaches
NO_VALID_ANGLE = 3  # no angle in the bounds gives a successful stride

_GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)


@dataclass(frozen=True)
class DeadbeatConfig(AgentConfig):
    """Deadbeat optimiser options.

    ``n_scan``: angles of the initial scan (sets how thin a valid interval it can
    find: (angle range) / (n_scan - 1)); ``speed_tol`` [m/s]: stop when
    ``|f - v*|`` is below it; ``angle_tol`` [rad]: stop when the bracket is narrower.
    """

    n_scan: int = 24
    speed_tol: float = 1e-10
    angle_tol: float = 1e-13

    def __post_init__(self) -> None:
        super().__post_init__()
        check_counts(self, 3, "n_scan")
        check_sizes(self, n_scan="solver.n_scan")
        if not (self.speed_tol > 0.0 and self.angle_tol > 0.0):
            raise ValueError("DeadbeatConfig.speed_tol and angle_tol must be positive")


@nb.njit(cache=True)
def _f(v, a, m, k, l0, g, E):
    out = stride_scalar(v, a, m, k, l0, g, E)
    return out[0] if out[1] == 0 else math.nan


@nb.njit(cache=True)
def _solve_bracket(v, target, lo, f_lo, hi, f_hi, speed_tol, angle_tol, m, k, l0, g, E):
    """Root of f(v, .) - target in [lo, hi] with f_lo <= target <= f_hi (f increasing)."""
    g_lo = f_lo - target
    g_hi = f_hi - target
    if abs(g_lo) <= speed_tol:
        return lo, g_lo
    if abs(g_hi) <= speed_tol:
        return hi, g_hi
    best_a = lo if abs(g_lo) < abs(g_hi) else hi
    best_g = g_lo if abs(g_lo) < abs(g_hi) else g_hi
    side = 0
    for it in range(200):
        width = hi - lo
        if width <= angle_tol:
            break
        if it % 4 == 3:
            x = 0.5 * (lo + hi)  # safeguard: guarantees the bracket shrinks
        else:
            x = lo - g_lo * (hi - lo) / (g_hi - g_lo)
            if not (lo < x < hi):
                x = 0.5 * (lo + hi)
        fx = _f(v, x, m, k, l0, g, E)
        if math.isnan(fx):
            # Inside a valid bracket this only happens at round-off of a boundary.
            x = 0.5 * (lo + hi)
            fx = _f(v, x, m, k, l0, g, E)
            if math.isnan(fx):
                break
        gx = fx - target
        if abs(gx) < abs(best_g):
            best_a = x
            best_g = gx
        if abs(gx) <= speed_tol:
            break
        # Illinois: halve the stale end's value when the same end moves twice.
        if gx < 0.0:
            lo = x
            g_lo = gx
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            hi = x
            g_hi = gx
            if side == 1:
                g_lo *= 0.5
            side = 1
    return best_a, best_g


@nb.njit(cache=True)
def _peak(v, a, b, m, k, l0, g, E, angle_tol):
    """Golden-section maximum of f(v, .) on [a, b]; invalid strides count as -inf."""
    c = b - _GOLDEN * (b - a)
    d = a + _GOLDEN * (b - a)
    fc = _f(v, c, m, k, l0, g, E)
    fd = _f(v, d, m, k, l0, g, E)
    for _ in range(80):
        if b - a <= angle_tol:
            break
        vc = -math.inf if math.isnan(fc) else fc
        vd = -math.inf if math.isnan(fd) else fd
        if vc >= vd:
            b = d
            d = c
            fd = fc
            c = b - _GOLDEN * (b - a)
            fc = _f(v, c, m, k, l0, g, E)
        else:
            a = c
            c = d
            fc = fd
            d = a + _GOLDEN * (b - a)
            fd = _f(v, d, m, k, l0, g, E)
    vc = -math.inf if math.isnan(fc) else fc
    vd = -math.inf if math.isnan(fd) else fd
    if vc >= vd:
        return c, fc
    return d, fd


@nb.njit(cache=True)
def _boundary(v, bad, good, m, k, l0, g, E, angle_tol):
    """Bisection for the validity boundary between an invalid and a valid angle."""
    f_good = _f(v, good, m, k, l0, g, E)
    for _ in range(80):
        if abs(good - bad) <= angle_tol:
            break
        mid = 0.5 * (bad + good)
        fm = _f(v, mid, m, k, l0, g, E)
        if math.isnan(fm):
            bad = mid
        else:
            good = mid
            f_good = fm
    return good, f_good


@nb.njit(cache=True)
def _solve_one(v, target, amin, amax, n_scan, speed_tol, angle_tol, m, k, l0, g, E):
    """(angle, residual f - target, outcome code) for one query."""
    grid = np.empty(n_scan)
    fg = np.empty(n_scan)
    imax = -1
    for i in range(n_scan):
        grid[i] = amin + (amax - amin) * i / (n_scan - 1)
        fg[i] = _f(v, grid[i], m, k, l0, g, E)
        if not math.isnan(fg[i]) and (imax < 0 or fg[i] > fg[imax]):
            imax = i
    if imax < 0:
        return math.nan, math.nan, NO_VALID_ANGLE
    j = imax
    while j > 0 and not math.isnan(fg[j - 1]) and fg[j - 1] < fg[j]:
        j -= 1
    if target <= fg[imax]:
        if target >= fg[j]:
            kk = j
            while kk < imax and fg[kk + 1] < target:
                kk += 1
            if kk == imax:  # target == fg[imax]
                return grid[imax], fg[imax] - target, REACHED
            a, r = _solve_bracket(v, target, grid[kk], fg[kk], grid[kk + 1], fg[kk + 1],
                                  speed_tol, angle_tol, m, k, l0, g, E)
            return a, r, REACHED if abs(r) <= 1e3 * speed_tol else TOO_SLOW
        # Below the branch's first scanned value.
        if j > 0 and math.isnan(fg[j - 1]):
            b, fb = _boundary(v, grid[j - 1], grid[j], m, k, l0, g, E, angle_tol)
            if fb <= target:
                a, r = _solve_bracket(v, target, b, fb, grid[j], fg[j],
                                      speed_tol, angle_tol, m, k, l0, g, E)
                return a, r, REACHED if abs(r) <= 1e3 * speed_tol else TOO_SLOW
            return b, fb - target, TOO_SLOW
        return grid[j], fg[j] - target, TOO_SLOW
    # Above the scanned maximum: refine the peak around the best scan point.
    lo_i = imax - 1 if imax > 0 else 0
    hi_i = imax + 1 if imax < n_scan - 1 else n_scan - 1
    ap, fp = _peak(v, grid[lo_i], grid[hi_i], m, k, l0, g, E, angle_tol)
    if math.isnan(fp) or fp < fg[imax]:
        ap = grid[imax]
        fp = fg[imax]
    if fp < target:
        return ap, fp - target, TOO_FAST
    if ap > grid[imax]:
        a, r = _solve_bracket(v, target, grid[imax], fg[imax], ap, fp,
                              speed_tol, angle_tol, m, k, l0, g, E)
    elif imax > j:
        a, r = _solve_bracket(v, target, grid[imax - 1], fg[imax - 1], ap, fp,
                              speed_tol, angle_tol, m, k, l0, g, E)
    else:
        return ap, fp - target, REACHED if abs(fp - target) <= 1e3 * speed_tol else TOO_FAST
    return a, r, REACHED if abs(r) <= 1e3 * speed_tol else TOO_FAST


@nb.njit(cache=True, nogil=True)
def _solve_many(v, target, amin, amax, n_scan, speed_tol, angle_tol, m, k, l0, g, E,
                out_a, out_r, out_c):
    for i in range(v.shape[0]):
        a, r, c = _solve_one(v[i], target[i], amin, amax, n_scan, speed_tol, angle_tol,
                             m, k, l0, g, E)
        out_a[i] = a
        out_r[i] = r
        out_c[i] = c


class Solutions:
    """What the deadbeat solutions of a batch share: ``outcome`` per query, and
    :attr:`reachable` where it is :data:`REACHED`."""

    outcome: np.ndarray

    @property
    def reachable(self) -> np.ndarray:
        return self.outcome == REACHED


@dataclass(frozen=True)
class DeadbeatResult(Solutions):
    """Solutions of a batch of queries (arrays of the broadcast shape).

    ``angle`` [rad]; ``residual`` = f(v, angle) - target [m/s]; ``outcome``:
    :data:`REACHED`, :data:`TOO_FAST`, :data:`TOO_SLOW` or :data:`NO_VALID_ANGLE`.
    """

    angle: np.ndarray
    residual: np.ndarray
    outcome: np.ndarray


def solve_batch(
    apex_speed: np.ndarray | float,
    target_speed: np.ndarray | float,
    params: SlipParams,
    angle_min: float,
    angle_max: float,
    n_scan: int = 24,
    speed_tol: float = 1e-10,
    angle_tol: float = 1e-13,
) -> DeadbeatResult:
    """Deadbeat angles [rad] for every (apex_speed, target_speed) pair [m/s]."""
    v, t = np.broadcast_arrays(
        np.asarray(apex_speed, np.float64), np.asarray(target_speed, np.float64)
    )
    shape = v.shape
    vf = np.ascontiguousarray(v).ravel()
    tf = np.ascontiguousarray(t).ravel()
    out_a = np.empty(vf.shape[0])
    out_r = np.empty(vf.shape[0])
    out_c = np.empty(vf.shape[0], np.int8)
    p = params
    _solve_many(vf, tf, float(angle_min), float(angle_max), int(n_scan), float(speed_tol),
                float(angle_tol), p.mass, p.stiffness, p.rest_length, p.gravity, p.energy,
                out_a, out_r, out_c)
    return DeadbeatResult(out_a.reshape(shape), out_r.reshape(shape), out_c.reshape(shape))


class DeadbeatAgent(FootPlacementAgent):
    """Solves seed eq. 3 online for every query (see the module docstring)."""

    kind: ClassVar[str] = "deadbeat"
    config_class: ClassVar[type[AgentConfig]] = DeadbeatConfig
    config: DeadbeatConfig

    def solve(
        self, apex_speed: np.ndarray | float, target_speed: np.ndarray | float
    ) -> DeadbeatResult:
        """Angles with their residuals and outcomes."""
        c = self.config
        return solve_batch(apex_speed, target_speed, self.params, c.angle_min, c.angle_max,
                           c.n_scan, c.speed_tol, c.angle_tol)

    def _angle(self, apex_speed: float, target_speed: float) -> float:
        c = self.config
        p = self.params
        a, _, code = _solve_one(apex_speed, target_speed, c.angle_min, c.angle_max, c.n_scan,
                                c.speed_tol, c.angle_tol, p.mass, p.stiffness, p.rest_length,
                                p.gravity, p.energy)
        return a if code != NO_VALID_ANGLE else 0.5 * (c.angle_min + c.angle_max)

    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        c = self.config
        res = self.solve(apex_speed, target_speed)
        # With no valid angle at all any angle fails; answer the middle of the bounds.
        return np.where(res.outcome == NO_VALID_ANGLE, 0.5 * (c.angle_min + c.angle_max),
                        res.angle)
