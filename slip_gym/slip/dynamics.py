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

Integrated with the explicit 8th-order Dormand-Prince tableau (DOP853, 12 stages;
unrolled into scalar code in :mod:`slip_gym.slip._dop853`) at a fixed step
``h = c / sqrt(k/m + (v_td / l0)^2)``, c = :data:`STEP_FRACTION`. Lift-off ``r = l0``
(with ``r' > 0``) is located exactly with Henon's trick: from the last state before the
crossing, one DOP853 step is taken with ``r`` as the independent variable,
``dz/dr = (dz/dt) / r'``, of length ``l0 - r``, which lands on ``r = l0``; Newton steps
in time polish the residual to round-off. A mass that reaches ``y <= 0`` falls.

Lift-off -> apex (closed form). ``v_next = vx_lo`` if ``vy_lo > 0`` (else ``no_flight``)
and ``vx_lo >= -1e-9`` (else ``backward``; the tolerance absorbs the round-off of a
stride in place), checked in that order.

Status codes index :data:`slip_gym.slip.status.STATUS_NAMES`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from slip_gym.slip._dop853 import dop853_radial_step, dop853_stance_step

OK = 0
NO_TOUCHDOWN = 1
FALL = 2
NO_FLIGHT = 3
BACKWARD = 4
INVALID_STATE = 5

#: Step size as a fraction of the fastest time scale of the stance dynamics.
STEP_FRACTION = 0.25
#: Lift-off forward velocity [m/s] below -this is ``backward``; above it, round-off.
BACKWARD_TOLERANCE = 1e-9
#: Stance lasting longer than this many spring half-periods counts as a fall.
MAX_STANCE_HALF_PERIODS = 50.0
#: Lift-off is located to |r - l0| <= this * l0.
_LIFTOFF_TOL = 1e-13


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
def _liftoff_status(vx, vy):
    """(status, vx): no_flight before backward; tiny negative vx is round-off -> 0."""
    if not vy > 0.0:
        return NO_FLIGHT, vx
    if vx < -BACKWARD_TOLERANCE:
        return BACKWARD, vx
    return OK, max(vx, 0.0)


@nb.njit(cache=True)
def _radial(x, y, vx, vy):
    r = math.sqrt(x * x + y * y)
    return r, (x * vx + y * vy) / r


@nb.njit(cache=True)
def _locate_liftoff(x, y, vx, vy, t, h, kc, l0, g, x1, y1, vx1, vy1):
    """The lift-off state on r = l0, given the last state (x, y, vx, vy, t) with r < l0
    whose step h ends in (x1, y1, vx1, vy1) with r >= l0.

    Henon's trick (one step with r as the independent variable) when r' stays clearly
    positive across the step, so that dz/dr = (dz/dt) / r' is smooth; otherwise (a
    grazing crossing, or the dip through r < l0 right after touchdown)
    :func:`_liftoff_in_time`. Newton steps in time then polish |r - l0| to round-off.
    """
    r0, rdot0 = _radial(x, y, vx, vy)
    _, rdot1 = _radial(x1, y1, vx1, vy1)
    if rdot0 > 0.0 and rdot0 > 0.7 * rdot1:
        x2, y2, vx2, vy2, t2 = dop853_radial_step(x, y, vx, vy, t, l0 - r0, kc, l0, g)
    else:
        x2, y2, vx2, vy2, t2 = _liftoff_in_time(x, y, vx, vy, t, h, kc, l0, g,
                                                x1, y1, vx1, vy1)
    return _polish_liftoff(x2, y2, vx2, vy2, t2, kc, l0, g)


@nb.njit(cache=True)
def _liftoff_in_time(x, y, vx, vy, t, h, kc, l0, g, x1, y1, vx1, vy1):
    """The crossing of r = l0 inside the step h from (x, y, vx, vy, t) to
    (x1, y1, vx1, vy1): safeguarded Newton iteration in time, each iterate a fresh step
    from the last state, bracketed in (0, h]."""
    r0 = math.sqrt(x * x + y * y)
    r1 = math.sqrt(x1 * x1 + y1 * y1)
    lo = 0.0
    hi = h
    tau = h * (l0 - r0) / (r1 - r0) if r1 > r0 and l0 > r0 else 0.5 * h
    x2, y2, vx2, vy2, t2 = x1, y1, vx1, vy1, t + h
    for _ in range(100):
        if not (lo < tau < hi):
            tau = 0.5 * (lo + hi)
        x2, y2, vx2, vy2 = dop853_stance_step(x, y, vx, vy, tau, kc, l0, g)
        t2 = t + tau
        r, rdot = _radial(x2, y2, vx2, vy2)
        if r >= l0:
            hi = tau
        else:
            lo = tau
        if abs(r - l0) <= _LIFTOFF_TOL * l0 or hi - lo <= 1e-15 * h:
            break
        tau = tau + (l0 - r) / rdot if rdot > 0.0 else 0.5 * (lo + hi)
    return x2, y2, vx2, vy2, t2


@nb.njit(cache=True)
def _polish_liftoff(x2, y2, vx2, vy2, t2, kc, l0, g):
    """Newton steps in time from a state near r = l0 onto it, to round-off."""
    for _ in range(4):
        r, rdot = _radial(x2, y2, vx2, vy2)
        if abs(r - l0) <= _LIFTOFF_TOL * l0 or not abs(rdot) > 0.0:
            break
        dt = (l0 - r) / rdot
        x2, y2, vx2, vy2 = dop853_stance_step(x2, y2, vx2, vy2, dt, kc, l0, g)
        t2 += dt
    return x2, y2, vx2, vy2, t2


@nb.njit(cache=True)
def _stance(x, y, vx, vy, m, k, l0, g, out, record_dt):
    """Integrate stance from the touchdown state (relative to the foot) to lift-off.

    Returns (status, x, y, vx, vy, t_stance, n_rows): the lift-off state for
    ok/no_flight/backward. With ``record_dt > 0`` the step is min(record_dt, the
    default) and each state (x, y, vx, vy, t) is written to the rows of ``out``
    (touchdown first, the last state included) while they last.
    """
    kc = k / m
    h = _stance_step_size(vx, vy, m, k, l0)
    if record_dt > 0.0:
        h = min(h, record_dt)
    t_max = MAX_STANCE_HALF_PERIODS * math.pi / math.sqrt(kc)
    l0sq = l0 * l0
    cap = out.shape[0]
    t = 0.0
    n = 0
    if n < cap:
        out[n, 0], out[n, 1], out[n, 2], out[n, 3], out[n, 4] = x, y, vx, vy, t
        n += 1
    while t < t_max:
        x1, y1, vx1, vy1 = dop853_stance_step(x, y, vx, vy, h, kc, l0, g)
        if not (y1 > 0.0 and math.isfinite(x1) and math.isfinite(vx1)):
            if n < cap:
                out[n, 0], out[n, 1], out[n, 2], out[n, 3], out[n, 4] = x1, y1, vx1, vy1, t + h
                n += 1
            return FALL, x1, y1, vx1, vy1, t + h, n
        if x1 * x1 + y1 * y1 >= l0sq:
            x, y, vx, vy, t = _locate_liftoff(x, y, vx, vy, t, h, kc, l0, g, x1, y1, vx1, vy1)
            status, vx = _liftoff_status(vx, vy)
            if n < cap:
                out[n, 0], out[n, 1], out[n, 2], out[n, 3], out[n, 4] = x, y, vx, vy, t
                n += 1
            return status, x, y, vx, vy, t, n
        x, y, vx, vy, t = x1, y1, vx1, vy1, t + h
        if n < cap:
            out[n, 0], out[n, 1], out[n, 2], out[n, 3], out[n, 4] = x, y, vx, vy, t
            n += 1
    return FALL, x, y, vx, vy, t, n


@nb.njit(cache=True)
def stride_scalar(v, alpha, m, k, l0, g, E):
    """One apex-to-apex stride.

    Returns (next_apex_speed, status, t_flight_down, t_stance, x_lo, y_lo, vx_lo, vy_lo)
    with the lift-off state relative to the foot (NaN where it does not exist);
    next_apex_speed is NaN unless status is OK.
    """
    nan = math.nan
    status, x, y, vx, vy, t_fall = _touchdown(v, alpha, m, k, l0, g, E)
    if status != OK:
        return nan, status, nan, nan, nan, nan, nan, nan
    no_record = np.empty((0, 5))
    status, x, y, vx, vy, t, _ = _stance(x, y, vx, vy, m, k, l0, g, no_record, 0.0)
    if status == FALL:
        return nan, status, t_fall, nan, nan, nan, nan, nan
    v_next = vx if status == OK else nan
    return v_next, status, t_fall, t, x, y, vx, vy


@nb.njit(cache=True)
def return_map_batch(v, alpha, m, k, l0, g, E, out_v, out_status):
    """Flat arrays in, flat arrays out: the batched return map (one core)."""
    no_record = np.empty((0, 5))
    for n in range(v.shape[0]):
        status, x, y, vx, vy, _ = _touchdown(v[n], alpha[n], m, k, l0, g, E)
        if status == OK:
            status, x, y, vx, vy, _, _ = _stance(x, y, vx, vy, m, k, l0, g, no_record, 0.0)
        out_status[n] = status
        out_v[n] = vx if status == OK else math.nan


@nb.njit(cache=True)
def stance_samples(v, alpha, m, k, l0, g, E, dt_max):
    """Stance states (x, y, vx, vy, t) relative to the foot every <= dt_max seconds,
    lift-off (or the first state below ground) included.

    Returns (status, t_fall, states (N, 5)); states is empty unless touchdown happened.
    """
    status, x, y, vx, vy, t_fall = _touchdown(v, alpha, m, k, l0, g, E)
    if status != OK:
        return status, math.nan, np.empty((0, 5))
    h = min(dt_max, _stance_step_size(vx, vy, m, k, l0))
    t_max = MAX_STANCE_HALF_PERIODS * math.pi / math.sqrt(k / m)
    out = np.empty((int(t_max / h) + 4, 5))
    status, _, _, _, _, _, n = _stance(x, y, vx, vy, m, k, l0, g, out, h)
    return status, t_fall, out[:n].copy()


@nb.njit(cache=True)
def reachable_range(v, angle_lo, angle_hi, samples, m, k, l0, g, E):
    """(min, max) next apex speed over ``samples`` evenly spaced angles in
    [angle_lo, angle_hi] whose stride succeeds; (nan, nan) if none does."""
    no_record = np.empty((0, 5))
    lo = math.inf
    hi = -math.inf
    for n in range(samples):
        alpha = angle_lo + (angle_hi - angle_lo) * n / (samples - 1)
        status, x, y, vx, vy, _ = _touchdown(v, alpha, m, k, l0, g, E)
        if status != OK:
            continue
        status, x, y, vx, vy, _, _ = _stance(x, y, vx, vy, m, k, l0, g, no_record, 0.0)
        if status == OK:
            lo = min(lo, vx)
            hi = max(hi, vx)
    if lo > hi:
        return math.nan, math.nan
    return lo, hi


@nb.njit(cache=True)
def reachable_range_batch(v, angle_lo, angle_hi, samples, m, k, l0, g, E, out_lo, out_hi):
    """:func:`reachable_range` for every speed of the flat array ``v`` (one core)."""
    for n in range(v.shape[0]):
        out_lo[n], out_hi[n] = reachable_range(v[n], angle_lo, angle_hi, samples, m, k, l0, g, E)
