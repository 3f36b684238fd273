"""``deadbeat_3d``: the action that makes the next apex hit the target speed and turn.

For the spatial map ``F(alpha, psi) = (v'(v, alpha, psi), dtheta(v, alpha, psi))`` the
deadbeat action solves the 2 x 2 system

    v'(v, alpha, psi) = v*,      dtheta(v, alpha, psi) = dtheta*

inside the action box ``[alpha_min, alpha_max] x [-psi_max, psi_max]``.

Algorithm (compiled):

1. the mirror symmetry (``v'`` even, ``dtheta`` odd in ``psi``) lets us solve for
   ``|dtheta*|`` and flip the azimuth's sign, so the answer is exactly mirror symmetric;
   a straight target (``dtheta* = 0``) is the planar deadbeat angle with ``psi = 0``;
2. decoupled guess: the planar deadbeat angle for the speed
   (:func:`slip_gym.agents.deadbeat._solve_one`), and ``psi_0 = dtheta* / G`` with the
   steering gain ``G = d dtheta / d psi`` at ``(v, alpha_0, psi = 0)``;
3. Newton's method with a forward-difference Jacobian, each step halved until the
   residual norm ``|F - (v*, dtheta*)|`` decreases, iterates clipped to the box;
4. bounded fallback when Newton stalls (near a fold of the map, where ``dv'/dalpha``
   vanishes): the six best nodes of an ``n_scan x n_scan`` grid of the box start Newton
   again, in turn; the best point seen is returned.

The residuals ``(v' - v*, dtheta - dtheta*)`` [m/s, rad] come with every answer
(:meth:`Deadbeat3DAgent.solve`); ``REACHED`` means both are within ``tol``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numba as nb
import numpy as np

from slip_gym.agents.base import (
    AgentConfig,
    SteeringAgent,
    SteeringConfig,
    check_counts,
    check_sizes,
)
from slip_gym.agents.deadbeat import NO_VALID_ANGLE, REACHED, Solutions, _solve_one
from slip_gym.slip.dynamics_3d import stride_scalar_3d
from slip_gym.slip.params import SlipParams

__all__ = [
    "REACHED",
    "UNREACHED",
    "Deadbeat3DAgent",
    "Deadbeat3DConfig",
    "Deadbeat3DResult",
    "solve_batch_3d",
]

#: Outcome of a query whose best action misses the target by more than ``tol``.
UNREACHED = 1
_FD_STEP = 1e-7


@dataclass(frozen=True)
class Deadbeat3DConfig(SteeringConfig):
    """Solver options: ``tol`` on both residuals (m/s and rad); ``max_newton``
    iterations per start; ``n_scan``: planar scan angles and the fallback grid's side."""

    tol: float = 1e-11
    max_newton: int = 30
    n_scan: int = 24

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.tol > 0.0:
            raise ValueError(f"Deadbeat3DConfig.tol must be positive, got {self.tol!r}")
        check_counts(self, 1, "max_newton")
        check_counts(self, 3, "n_scan")
        check_sizes(self, max_newton="solver.max_newton", n_scan="solver.n_scan")


@nb.njit(cache=True)
def _residual(v, a, psi, vt, dt, m, k, l0, g, E):
    out = stride_scalar_3d(v, a, psi, m, k, l0, g, E)
    if out[2] != 0:
        return math.nan, math.nan
    return out[0] - vt, out[1] - dt


@nb.njit(cache=True)
def _norm(rv, rd):
    return rv * rv + rd * rd if math.isfinite(rv) and math.isfinite(rd) else math.inf


@nb.njit(cache=True)
def _partial(v, a, psi, vt, dt, da, dp, rv, rd, lo_a, hi_a, lo_p, hi_p, m, k, l0, g, E):
    """Forward difference of the residual along (da, dp), backward at the box edge."""
    s = 1.0
    if a + da > hi_a or psi + dp > hi_p:
        s = -1.0
    rv1, rd1 = _residual(v, a + s * da, psi + s * dp, vt, dt, m, k, l0, g, E)
    if not (math.isfinite(rv1) and math.isfinite(rd1)):
        s = -s
        rv1, rd1 = _residual(v, a + s * da, psi + s * dp, vt, dt, m, k, l0, g, E)
    h = s * (da + dp)
    return (rv1 - rv) / h, (rd1 - rd) / h


@nb.njit(cache=True)
def _newton(v, vt, dt, a, psi, lo_a, hi_a, pmax, tol, max_iter, m, k, l0, g, E):
    """Damped Newton from (a, psi) in the box; returns the best (a, psi, rv, rd)."""
    rv, rd = _residual(v, a, psi, vt, dt, m, k, l0, g, E)
    f = _norm(rv, rd)
    if f == math.inf:
        return a, psi, rv, rd
    for _ in range(max_iter):
        if abs(rv) <= tol and abs(rd) <= tol:
            break
        j11, j21 = _partial(v, a, psi, vt, dt, _FD_STEP, 0.0, rv, rd, lo_a, hi_a, -pmax, pmax,
                            m, k, l0, g, E)
        j12, j22 = _partial(v, a, psi, vt, dt, 0.0, _FD_STEP, rv, rd, lo_a, hi_a, -pmax, pmax,
                            m, k, l0, g, E)
        det = j11 * j22 - j12 * j21
        if not (math.isfinite(det) and det != 0.0):
            break
        step_a = -(j22 * rv - j12 * rd) / det
        step_p = -(-j21 * rv + j11 * rd) / det
        lam = 1.0
        improved = False
        for _ in range(30):
            a1 = min(max(a + lam * step_a, lo_a), hi_a)
            p1 = min(max(psi + lam * step_p, -pmax), pmax)
            rv1, rd1 = _residual(v, a1, p1, vt, dt, m, k, l0, g, E)
            f1 = _norm(rv1, rd1)
            if f1 < f:
                a, psi, rv, rd, f = a1, p1, rv1, rd1, f1
                improved = True
                break
            lam *= 0.5
        if not improved:
            break
    return a, psi, rv, rd


@nb.njit(cache=True)
def _solve_one_3d(v, vt, dt, lo_a, hi_a, pmax, n_scan, tol, max_iter, m, k, l0, g, E):
    """(angle, azimuth, speed residual, heading residual, outcome) for one query."""
    sign = -1.0 if dt < 0.0 else 1.0
    dabs = abs(dt)
    a0, _r, code = _solve_one(v, vt, lo_a, hi_a, n_scan, 1e-12, 1e-13, m, k, l0, g, E)
    if code == NO_VALID_ANGLE or not math.isfinite(a0):
        a0 = 0.5 * (lo_a + hi_a)
    if dabs == 0.0:  # straight on: the symmetric answer, the planar deadbeat with psi = 0
        rv, rd = _residual(v, a0, 0.0, vt, 0.0, m, k, l0, g, E)
        outcome = REACHED if abs(rv) <= tol else UNREACHED
        return a0, 0.0, rv, rd, outcome
    psi0 = 0.0
    d1 = stride_scalar_3d(v, a0, 1e-6, m, k, l0, g, E)
    if d1[2] == 0 and d1[1] != 0.0:
        gain = d1[1] / 1e-6
        psi0 = min(max(dabs / gain, -pmax), pmax)
    a, psi, rv, rd = _newton(v, vt, dabs, a0, psi0, lo_a, hi_a, pmax, tol, max_iter,
                             m, k, l0, g, E)
    if not (abs(rv) <= tol and abs(rd) <= tol):
        # the best few grid nodes start Newton again (one may sit on a fold of the map)
        n_best = 6
        best_f = np.full(n_best, np.inf)
        best_a = np.empty(n_best)
        best_p = np.empty(n_best)
        for i in range(n_scan):
            ai = lo_a + (hi_a - lo_a) * i / (n_scan - 1)
            for j in range(n_scan):
                pj = -pmax + 2.0 * pmax * j / (n_scan - 1)
                rvi, rdi = _residual(v, ai, pj, vt, dabs, m, k, l0, g, E)
                fi = _norm(rvi, rdi)
                slot = n_best
                while slot > 0 and fi < best_f[slot - 1]:
                    slot -= 1
                if slot < n_best:
                    for q in range(n_best - 1, slot, -1):
                        best_f[q] = best_f[q - 1]
                        best_a[q] = best_a[q - 1]
                        best_p[q] = best_p[q - 1]
                    best_f[slot], best_a[slot], best_p[slot] = fi, ai, pj
        for q in range(n_best):
            if best_f[q] == math.inf:
                break
            a2, p2, rv2, rd2 = _newton(v, vt, dabs, best_a[q], best_p[q], lo_a, hi_a, pmax,
                                       tol, max_iter, m, k, l0, g, E)
            if _norm(rv2, rd2) < _norm(rv, rd):
                a, psi, rv, rd = a2, p2, rv2, rd2
            if abs(rv) <= tol and abs(rd) <= tol:
                break
    outcome = REACHED if abs(rv) <= tol and abs(rd) <= tol else UNREACHED
    return a, sign * psi, rv, sign * rd, outcome


@nb.njit(cache=True, nogil=True)
def _solve_many_3d(v, vt, dt, lo_a, hi_a, pmax, n_scan, tol, max_iter, m, k, l0, g, E,
                   out_a, out_p, out_rv, out_rd, out_c):
    for i in range(v.shape[0]):
        a, p, rv, rd, c = _solve_one_3d(v[i], vt[i], dt[i], lo_a, hi_a, pmax, n_scan, tol,
                                        max_iter, m, k, l0, g, E)
        out_a[i], out_p[i], out_rv[i], out_rd[i], out_c[i] = a, p, rv, rd, c


@dataclass(frozen=True)
class Deadbeat3DResult(Solutions):
    """Solutions of a batch of queries (arrays of the broadcast shape): ``angle`` and
    ``azimuth`` [rad], ``speed_residual`` ``v' - v*`` [m/s], ``heading_residual``
    ``dtheta - dtheta*`` [rad] (NaN where the best action still fails), ``outcome``
    (:data:`REACHED` or :data:`UNREACHED`)."""

    angle: np.ndarray
    azimuth: np.ndarray
    speed_residual: np.ndarray
    heading_residual: np.ndarray
    outcome: np.ndarray


def solve_batch_3d(
    apex_speed: np.ndarray | float,
    target_speed: np.ndarray | float,
    target_heading_change: np.ndarray | float,
    params: SlipParams,
    angle_min: float,
    angle_max: float,
    azimuth_max: float,
    n_scan: int = 24,
    tol: float = 1e-11,
    max_newton: int = 30,
) -> Deadbeat3DResult:
    """Deadbeat actions for every (apex speed, target speed, target heading change)."""
    v, t, d = np.broadcast_arrays(np.asarray(apex_speed, np.float64),
                                  np.asarray(target_speed, np.float64),
                                  np.asarray(target_heading_change, np.float64))
    shape = v.shape
    flat = [np.ascontiguousarray(x).ravel() for x in (v, t, d)]
    n = flat[0].shape[0]
    outs = [np.empty(n) for _ in range(4)] + [np.empty(n, np.int8)]
    p = params
    _solve_many_3d(*flat, float(angle_min), float(angle_max), float(azimuth_max), int(n_scan),
                   float(tol), int(max_newton), p.mass, p.stiffness, p.rest_length, p.gravity,
                   p.energy, *outs)
    return Deadbeat3DResult(*(o.reshape(shape) for o in outs))


class Deadbeat3DAgent(SteeringAgent):
    """Solves the 2 x 2 deadbeat system online for every query (module docstring)."""

    kind: ClassVar[str] = "deadbeat_3d"
    config_class: ClassVar[type[AgentConfig]] = Deadbeat3DConfig
    config: Deadbeat3DConfig

    def solve(self, apex_speed: np.ndarray | float, target_speed: np.ndarray | float,
              target_heading_change: np.ndarray | float) -> Deadbeat3DResult:
        """Actions with their residuals and outcomes."""
        c = self.config
        return solve_batch_3d(apex_speed, target_speed, target_heading_change, self.params,
                              c.angle_min, c.angle_max, c.azimuth_max, c.n_scan, c.tol,
                              c.max_newton)

    def _action(self, apex_speed: float, target_speed: float,
                target_heading_change: float) -> tuple[float, float]:
        c = self.config
        p = self.params
        a, psi, _rv, _rd, _c = _solve_one_3d(
            apex_speed, target_speed, target_heading_change, c.angle_min, c.angle_max,
            c.azimuth_max, c.n_scan, c.tol, c.max_newton, p.mass, p.stiffness,
            p.rest_length, p.gravity, p.energy)
        return a, psi

    def _actions(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                 target_heading_change: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        res = self.solve(apex_speed, target_speed, target_heading_change)
        return res.angle, res.azimuth
