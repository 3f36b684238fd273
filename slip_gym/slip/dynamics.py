"""Compiled SLIP stride kernels (numba).

Model (section II-A of Xin et al.; Seyfarth et al. 2002). A point mass ``m`` on a
massless spring leg of stiffness ``k`` and rest length ``l0``. Angles are measured from
the horizontal ground, in the running direction.

Flight (closed form). From an apex at height ``y_a = (E - m v^2/2) / (m g)`` with forward
speed ``v`` the mass falls ballistically; the leg touches down when the mass reaches
``y_td = l0 sin(alpha)``, with vertical velocity ``-sqrt(2 g (y_a - y_td))``. If
``y_a <= y_td`` there is no touchdown.

Stance (integrated). With the foot at the origin and ``p = (x, y)`` the mass position,
``r = |p|``:

    m p'' = k (l0 - r) p / r - m g e_y.

Integrated with the explicit 8th-order Dormand-Prince tableau (DOP853, 12 stages) at a
fixed step ``h = c / sqrt(k/m + (v_td / l0)^2)``. Lift-off ``r = l0`` (with ``r' > 0``)
is located exactly with Henon's trick: from the last state before the crossing, one
DOP853 step is taken with ``r`` as the independent variable,
``dz/dr = (dz/dt) / r'``, of length ``l0 - r``, which lands on ``r = l0``.

Lift-off -> apex (closed form). ``v_next = vx_lo`` if ``vy_lo > 0`` (else ``no_flight``) and ``vx_lo >= 0`` (else
``backward``), checked in that order.

Status codes are those of :data:`slip_gym.slip.status.STATUS_NAMES`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dop

OK = 0
NO_TOUCHDOWN = 1
FALL = 2
NO_FLIGHT = 3
BACKWARD = 4
INVALID_STATE = 5

# DOP853 tableau (Hairer's coefficients as shipped by scipy): only the 12 stages of the
# 8th-order step are needed, neither the error estimate nor dense output.
_NS = 12
_A = np.ascontiguousarray(_dop.A[:_NS, :_NS], dtype=np.float64)
_B = np.ascontiguousarray(_dop.B[:_NS], dtype=np.float64)

#: Step size as a fraction of the fastest time scale of the stance dynamics.
STEP_FRACTION = 0.25
#: Stance lasting longer than this many spring half-periods counts as a fall.
MAX_STANCE_HALF_PERIODS = 50.0

_NZ = 5  # x, y, vx, vy, t


@nb.njit(cache=True, inline="always")
def _deriv(z, kc, l0, g, wrt_r, out):
    """dz/dt (wrt_r False) or dz/dr (wrt_r True) for z = (x, y, vx, vy, t)."""
    x = z[0]
    y = z[1]
    vx = z[2]
    vy = z[3]
    r = math.sqrt(x * x + y * y)
    a = kc * (l0 / r - 1.0)
    scale = 1.0
    if wrt_r:
        rdot = (x * vx + y * vy) / r
        scale = 1.0 / rdot
    out[0] = vx * scale
    out[1] = vy * scale
    out[2] = a * x * scale
    out[3] = (a * y - g) * scale
    out[4] = scale


@nb.njit(cache=True)
def _dop853_step(z, h, kc, l0, g, wrt_r, K, tmp, out):
    """One DOP853 step of size h from z into out (K: (12, 5) stage work array)."""
    _deriv(z, kc, l0, g, wrt_r, K[0])
    for s in range(1, _NS):
        for i in range(_NZ):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            tmp[i] = z[i] + h * acc
        _deriv(tmp, kc, l0, g, wrt_r, K[s])
    for i in range(_NZ):
        acc = 0.0
        for s in range(_NS):
            acc += _B[s] * K[s, i]
        out[i] = z[i] + h * acc


@nb.njit(cache=True)
def _touchdown(v, alpha, m, k, l0, g, E):
    """Validate the apex state and fall to touchdown.

    Returns (status, x, y, vx, vy, t_flight) with (x, y) relative to the foot.
    """
    if not (math.isfinite(v) and math.isfinite(alpha)):
        return INVALID_STATE, 0.0, 0.0, 0.0, 0.0, 0.0
    if v < 0.0 or 0.5 * m * v * v > E:
        return INVALID_STATE, 0.0, 0.0, 0.0, 0.0, 0.0
    if alpha <= 0.0 or alpha > 0.5 * math.pi:
        return INVALID_STATE, 0.0, 0.0, 0.0, 0.0, 0.0
    y_apex = (E - 0.5 * m * v * v) / (m * g)
    y_td = l0 * math.sin(alpha)
    drop = y_apex - y_td
    if not drop > 0.0:
        return NO_TOUCHDOWN, 0.0, 0.0, 0.0, 0.0, 0.0
    vy = -math.sqrt(2.0 * g * drop)
    t_fall = -vy / g
    return OK, -l0 * math.cos(alpha), y_td, v, vy, t_fall


@nb.njit(cache=True)
def _stance_step_size(vx, vy, m, k, l0):
    rate2 = k / m + (vx * vx + vy * vy) / (l0 * l0)
    return STEP_FRACTION / math.sqrt(rate2)


@nb.njit(cache=True)
def _liftoff_status(z):
    if not z[3] > 0.0:
        return NO_FLIGHT
    if z[2] < 0.0:
        return BACKWARD
    return OK


@nb.njit(cache=True)
def _stance(z, m, k, l0, g, h, K, tmp, znew):
    """Integrate stance in place on z from touchdown to lift-off; returns a status.

    On OK/NO_FLIGHT/BACKWARD, z holds the lift-off state (x, y, vx, vy, t_stance).
    """
    kc = k / m
    t_max = MAX_STANCE_HALF_PERIODS * math.pi / math.sqrt(kc)
    l0sq = l0 * l0
    while z[4] < t_max:
        _dop853_step(z, h, kc, l0, g, False, K, tmp, znew)
        if not (znew[1] > 0.0 and math.isfinite(znew[0]) and math.isfinite(znew[2])):
            return FALL
        r2 = znew[0] * znew[0] + znew[1] * znew[1]
        if r2 >= l0sq:
            _locate_liftoff(z, h, kc, l0, g, K, tmp, znew)
            return _liftoff_status(z)
        for i in range(_NZ):
            z[i] = znew[i]
    return FALL


@nb.njit(cache=True)
def _radial_speed(z):
    r = math.sqrt(z[0] * z[0] + z[1] * z[1])
    return r, (z[0] * z[2] + z[1] * z[3]) / r


@nb.njit(cache=True)
def _locate_liftoff(z, h, kc, l0, g, K, tmp, znew):
    """Move z onto r = l0, given that the step h from z ends in znew with r >= l0.

    Henon's trick (one step with r as the independent variable) when r' stays clearly
    positive across the step, so that dz/dr = (dz/dt) / r' is smooth; otherwise
    (grazing or a dip through r < l0 just after touchdown) safeguarded Newton iteration
    in time, dt = (l0 - r) / r', each iterate a fresh step from z, bracketed in (0, h].
    Ends with Newton polish to round-off.
    """
    r0, rdot0 = _radial_speed(z)
    r1, rdot1 = _radial_speed(znew)
    if rdot0 > 0.0 and rdot0 > 0.7 * rdot1:
        _dop853_step(z, l0 - r0, kc, l0, g, True, K, tmp, znew)
        for i in range(_NZ):
            z[i] = znew[i]
    else:
        lo = 0.0
        hi = h
        tau = h * (l0 - r0) / (r1 - r0) if r1 > r0 and l0 > r0 else 0.5 * h
        for _ in range(100):
            if not (lo < tau < hi):
                tau = 0.5 * (lo + hi)
            _dop853_step(z, tau, kc, l0, g, False, K, tmp, znew)
            r, rdot = _radial_speed(znew)
            if r >= l0:
                hi = tau
            else:
                lo = tau
            if abs(r - l0) <= 1e-13 * l0 or hi - lo <= 1e-15 * h:
                break
            tau = tau + (l0 - r) / rdot if rdot > 0.0 else 0.5 * (lo + hi)
        for i in range(_NZ):
            z[i] = znew[i]
    for _ in range(4):
        r, rdot = _radial_speed(z)
        if abs(r - l0) <= 1e-13 * l0 or not abs(rdot) > 0.0:
            break
        _dop853_step(z, (l0 - r) / rdot, kc, l0, g, False, K, tmp, znew)
        for i in range(_NZ):
            z[i] = znew[i]


@nb.njit(cache=True)
def stride_scalar(v, alpha, m, k, l0, g, E):
    """One apex-to-apex stride.

    Returns (next_apex_speed, status, t_flight_down, t_stance, x_lo, y_lo, vx_lo, vy_lo);
    next_apex_speed is NaN unless status is OK.
    """
    nan = math.nan
    status, x, y, vx, vy, t_fall = _touchdown(v, alpha, m, k, l0, g, E)
    if status != OK:
        return nan, status, nan, nan, nan, nan, nan, nan
    K = np.empty((_NS, _NZ))
    tmp = np.empty(_NZ)
    znew = np.empty(_NZ)
    z = np.empty(_NZ)
    z[0] = x
    z[1] = y
    z[2] = vx
    z[3] = vy
    z[4] = 0.0
    h = _stance_step_size(vx, vy, m, k, l0)
    status = _stance(z, m, k, l0, g, h, K, tmp, znew)
    if status == FALL:
        return nan, status, t_fall, nan, nan, nan, nan, nan
    v_next = z[2] if status == OK else nan
    return v_next, status, t_fall, z[4], z[0], z[1], z[2], z[3]


@nb.njit(cache=True)
def return_map_batch(v, alpha, m, k, l0, g, E, out_v, out_status):
    """Flat arrays in, flat arrays out: the batched return map (one core)."""
    K = np.empty((_NS, _NZ))
    tmp = np.empty(_NZ)
    znew = np.empty(_NZ)
    z = np.empty(_NZ)
    for n in range(v.shape[0]):
        status, x, y, vx, vy, _ = _touchdown(v[n], alpha[n], m, k, l0, g, E)
        if status == OK:
            z[0] = x
            z[1] = y
            z[2] = vx
            z[3] = vy
            z[4] = 0.0
            h = _stance_step_size(vx, vy, m, k, l0)
            status = _stance(z, m, k, l0, g, h, K, tmp, znew)
        out_status[n] = status
        out_v[n] = z[2] if status == OK else math.nan


@nb.njit(cache=True)
def stance_samples(v, alpha, m, k, l0, g, E, dt_max):
    """Stance states (relative to the foot) every <= dt_max seconds, lift-off included.

    Returns (status, t_fall, states (N, 5)); states is empty unless touchdown happened.
    The step is min(dt_max, the return map's step), so samples are at least as accurate
    as :func:`stride_scalar`.
    """
    status, x, y, vx, vy, t_fall = _touchdown(v, alpha, m, k, l0, g, E)
    if status != OK:
        return status, math.nan, np.empty((0, _NZ))
    K = np.empty((_NS, _NZ))
    tmp = np.empty(_NZ)
    znew = np.empty(_NZ)
    z = np.empty(_NZ)
    z[0] = x
    z[1] = y
    z[2] = vx
    z[3] = vy
    z[4] = 0.0
    h = min(dt_max, _stance_step_size(vx, vy, m, k, l0))
    kc = k / m
    t_max = MAX_STANCE_HALF_PERIODS * math.pi / math.sqrt(kc)
    cap = int(t_max / h) + 3
    out = np.empty((cap, _NZ))
    out[0, :] = z
    n = 1
    l0sq = l0 * l0
    status = FALL
    while z[4] < t_max and n < cap - 1:
        _dop853_step(z, h, kc, l0, g, False, K, tmp, znew)
        if not (znew[1] > 0.0 and math.isfinite(znew[0]) and math.isfinite(znew[2])):
            out[n, :] = znew
            n += 1
            status = FALL
            break
        if znew[0] * znew[0] + znew[1] * znew[1] >= l0sq:
            _locate_liftoff(z, h, kc, l0, g, K, tmp, znew)
            out[n, :] = z
            n += 1
            status = _liftoff_status(z)
            break
        for i in range(_NZ):
            z[i] = znew[i]
        out[n, :] = z
        n += 1
    return status, t_fall, out[:n].copy()
