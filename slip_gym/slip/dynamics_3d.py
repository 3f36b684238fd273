"""Compiled kernels of the spatial (3D) SLIP stride (numba).

The same point mass ``m`` on a massless spring leg (stiffness ``k``, rest length ``l0``)
as :mod:`slip_gym.slip.dynamics`, now free to turn. Everything is computed in the
**velocity frame** of the apex: x along the apex's horizontal velocity, y to the left,
z up. The heading ``theta`` of the apex velocity then drops out (rotation invariance),
and the mirror ``y -> -y`` maps the stride at azimuth ``psi`` onto the stride at
``-psi`` operation for operation (exact mirror symmetry).

Flight down (closed form), as in 2D: from the apex at height
``z_a = (E - m v^2/2) / (m g)`` the mass falls to ``z_td = l0 sin(alpha)``. The foot is
placed at ``CoM + l0 (cos a cos psi, cos a sin psi, -sin a)``, so relative to the foot
the touchdown state is

    p = -l0 (cos a cos psi, cos a sin psi, -sin a),   p' = (v, 0, -sqrt(2 g (z_a - z_td))).

Stance (integrated, Cartesian: cylindrical coordinates are singular when the mass passes
over the foot). With the foot at the origin and ``r = |p|``:

    m p'' = k (l0 - r) p / r - m g e_z.

The force is central about the foot plus vertical gravity, so the energy
``E = m |p'|^2 / 2 + m g z + k (l0 - r)^2 / 2`` and the angular momentum about the vertical
through the foot, ``L_z = m (x y' - y x') = m v l0 cos(a) sin(psi)``, are conserved.
Integrated with the unrolled DOP853 tableau (:func:`~slip_gym.slip._dop853.dop853_stance_step_3d`)
at the 2D step ``h = c / sqrt(k/m + |p'_td|^2 / l0^2)``; lift-off ``r = l0`` with
``r' > 0`` is located exactly (Henon's trick, then Newton in time), as in 2D. With
``psi = 0`` the lateral components stay zero and every operation is the planar one, so
the result is the 2D return map's bit for bit.

Lift-off -> apex (closed form). No upward velocity at lift-off is ``no_flight``; a
lift-off velocity pointing backwards, ``x' < -1e-9`` (``|dtheta| > pi/2``), is
``backward`` (checked in that order; the tolerance absorbs round-off, as in 2D). The next
apex speed is ``v' = |(x', y')|`` and the heading change ``dtheta = atan2(y', x')``.

Status codes index :data:`slip_gym.slip.status.STATUS_NAMES`.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from slip_gym.slip._dop853 import dop853_radial_step_3d, dop853_stance_step_3d
from slip_gym.slip.dynamics import (
    _LIFTOFF_TOL,
    FALL,
    INVALID_STATE,
    MAX_STANCE_HALF_PERIODS,
    OK,
    _liftoff_status,
    _stance_step_size,
    _touchdown,
)

__all__ = [
    "reachable_box_3d",
    "return_map_3d_batch",
    "stance_samples_3d",
    "stride_scalar_3d",
]


@nb.njit(cache=True)
def _touchdown_3d(v, alpha, psi, m, k, l0, g, E):
    """Validate the apex state and fall to touchdown, in the velocity frame.

    Returns (status, x, y, z, vx, vy, vz, t_flight) relative to the foot.
    """
    if not (math.isfinite(psi) and abs(psi) < 0.5 * math.pi):
        return INVALID_STATE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    status, x, z, vx, vz, t_fall = _touchdown(v, alpha, m, k, l0, g, E)
    # 0.0 + (...) turns the -0.0 of psi = 0 into +0.0 (same arithmetic otherwise).
    return status, x * math.cos(psi), 0.0 + x * math.sin(psi), z, vx, 0.0, vz, t_fall


@nb.njit(cache=True)
def _radial_3d(x, y, z, vx, vy, vz):
    r = math.sqrt(x * x + y * y + z * z)
    return r, (x * vx + y * vy + z * vz) / r


@nb.njit(cache=True)
def _locate_liftoff_3d(x, y, z, vx, vy, vz, t, h, kc, l0, g, s1):
    """The lift-off state on r = l0 from the last state with r < l0, whose step h ends
    in ``s1 = (x1, y1, z1, vx1, vy1, vz1)`` with r >= l0 (see the planar
    :func:`slip_gym.slip.dynamics._locate_liftoff`: Henon's trick when r' stays clearly
    positive, otherwise safeguarded Newton in time; Newton polishing in both cases)."""
    x1, y1, z1, vx1, vy1, vz1 = s1
    r0, rdot0 = _radial_3d(x, y, z, vx, vy, vz)
    r1, rdot1 = _radial_3d(x1, y1, z1, vx1, vy1, vz1)
    if rdot0 > 0.0 and rdot0 > 0.7 * rdot1:
        x2, y2, z2, vx2, vy2, vz2, t2 = dop853_radial_step_3d(
            x, y, z, vx, vy, vz, t, l0 - r0, kc, l0, g
        )
    else:
        lo = 0.0
        hi = h
        tau = h * (l0 - r0) / (r1 - r0) if r1 > r0 and l0 > r0 else 0.5 * h
        x2, y2, z2, vx2, vy2, vz2, t2 = x1, y1, z1, vx1, vy1, vz1, t + h
        for _ in range(100):
            if not (lo < tau < hi):
                tau = 0.5 * (lo + hi)
            x2, y2, z2, vx2, vy2, vz2 = dop853_stance_step_3d(x, y, z, vx, vy, vz, tau, kc, l0, g)
            t2 = t + tau
            r, rdot = _radial_3d(x2, y2, z2, vx2, vy2, vz2)
            if r >= l0:
                hi = tau
            else:
                lo = tau
            if abs(r - l0) <= _LIFTOFF_TOL * l0 or hi - lo <= 1e-15 * h:
                break
            tau = tau + (l0 - r) / rdot if rdot > 0.0 else 0.5 * (lo + hi)
    for _ in range(4):
        r, rdot = _radial_3d(x2, y2, z2, vx2, vy2, vz2)
        if abs(r - l0) <= _LIFTOFF_TOL * l0 or not abs(rdot) > 0.0:
            break
        dt = (l0 - r) / rdot
        x2, y2, z2, vx2, vy2, vz2 = dop853_stance_step_3d(x2, y2, z2, vx2, vy2, vz2, dt, kc, l0, g)
        t2 += dt
    return x2, y2, z2, vx2, vy2, vz2, t2


@nb.njit(cache=True)
def _record(out, n, x, y, z, vx, vy, vz, t):
    if n < out.shape[0]:
        out[n, 0], out[n, 1], out[n, 2] = x, y, z
        out[n, 3], out[n, 4], out[n, 5], out[n, 6] = vx, vy, vz, t
        return n + 1
    return n


@nb.njit(cache=True)
def _stance_3d(x, y, z, vx, vy, vz, m, k, l0, g, out, record_dt):
    """Integrate stance from the touchdown state (relative to the foot) to lift-off.

    Returns (status, x, y, z, vx, vy, vz, t_stance, n_rows): the lift-off state for
    ok/no_flight/backward (``vx`` clamped at 0 within the backward tolerance). With
    ``record_dt > 0`` the step is min(record_dt, the default) and each state
    (x, y, z, vx, vy, vz, t) is written to the rows of ``out`` while they last.
    """
    kc = k / m
    h = _stance_step_size(vx, vz, m, k, l0)  # the touchdown velocity has vy = 0
    if record_dt > 0.0:
        h = min(h, record_dt)
    t_max = MAX_STANCE_HALF_PERIODS * math.pi / math.sqrt(kc)
    l0sq = l0 * l0
    t = 0.0
    n = _record(out, 0, x, y, z, vx, vy, vz, t)
    while t < t_max:
        x1, y1, z1, vx1, vy1, vz1 = dop853_stance_step_3d(x, y, z, vx, vy, vz, h, kc, l0, g)
        if not (z1 > 0.0 and math.isfinite(x1) and math.isfinite(y1) and math.isfinite(vx1)):
            n = _record(out, n, x1, y1, z1, vx1, vy1, vz1, t + h)
            return FALL, x1, y1, z1, vx1, vy1, vz1, t + h, n
        if x1 * x1 + y1 * y1 + z1 * z1 >= l0sq:
            x, y, z, vx, vy, vz, t = _locate_liftoff_3d(
                x, y, z, vx, vy, vz, t, h, kc, l0, g, (x1, y1, z1, vx1, vy1, vz1)
            )
            status, vx = _liftoff_status(vx, vz)
            n = _record(out, n, x, y, z, vx, vy, vz, t)
            return status, x, y, z, vx, vy, vz, t, n
        x, y, z, vx, vy, vz, t = x1, y1, z1, vx1, vy1, vz1, t + h
        n = _record(out, n, x, y, z, vx, vy, vz, t)
    return FALL, x, y, z, vx, vy, vz, t, n


@nb.njit(cache=True)
def _apex_3d(status, vx, vy):
    """(v', dtheta) at the next apex from the lift-off horizontal velocity; NaN unless ok."""
    if status != OK:
        return math.nan, math.nan
    return math.hypot(vx, vy), math.atan2(vy, vx) + 0.0


@nb.njit(cache=True)
def stride_scalar_3d(v, alpha, psi, m, k, l0, g, E):
    """One apex-to-apex stride in the velocity frame.

    Returns (next_apex_speed, heading_change, status, t_flight_down, t_stance,
    x_lo, y_lo, z_lo, vx_lo, vy_lo, vz_lo) with the lift-off state relative to the foot
    (NaN where it does not exist); speed and heading change are NaN unless ok.
    """
    nan = math.nan
    status, x, y, z, vx, vy, vz, t_fall = _touchdown_3d(v, alpha, psi, m, k, l0, g, E)
    if status != OK:
        return nan, nan, status, nan, nan, nan, nan, nan, nan, nan, nan
    no_record = np.empty((0, 7))
    status, x, y, z, vx, vy, vz, t, _ = _stance_3d(x, y, z, vx, vy, vz, m, k, l0, g,
                                                   no_record, 0.0)
    if status == FALL:
        return nan, nan, status, t_fall, nan, nan, nan, nan, nan, nan, nan
    v_next, dtheta = _apex_3d(status, vx, vy)
    return v_next, dtheta, status, t_fall, t, x, y, z, vx, vy, vz


@nb.njit(cache=True)
def return_map_3d_batch(v, alpha, psi, m, k, l0, g, E, out_v, out_dtheta, out_status):
    """Flat arrays in, flat arrays out: the batched 3D return map (one core)."""
    no_record = np.empty((0, 7))
    for n in range(v.shape[0]):
        status, x, y, z, vx, vy, vz, _ = _touchdown_3d(v[n], alpha[n], psi[n], m, k, l0, g, E)
        if status == OK:
            status, x, y, z, vx, vy, vz, _, _ = _stance_3d(x, y, z, vx, vy, vz, m, k, l0, g,
                                                           no_record, 0.0)
        out_status[n] = status
        out_v[n], out_dtheta[n] = _apex_3d(status, vx, vy)


@nb.njit(cache=True)
def stance_samples_3d(v, alpha, psi, m, k, l0, g, E, dt_max):
    """Stance states (x, y, z, vx, vy, vz, t) relative to the foot, in the velocity frame,
    every <= dt_max seconds, lift-off (or the first state below ground) included.

    Returns (status, t_fall, states (N, 7)); states is empty unless touchdown happened.
    """
    status, x, y, z, vx, vy, vz, t_fall = _touchdown_3d(v, alpha, psi, m, k, l0, g, E)
    if status != OK:
        return status, math.nan, np.empty((0, 7))
    h = min(dt_max, _stance_step_size(vx, vz, m, k, l0))
    t_max = MAX_STANCE_HALF_PERIODS * math.pi / math.sqrt(k / m)
    out = np.empty((int(t_max / h) + 4, 7))
    status, _, _, _, _, _, _, _, n = _stance_3d(x, y, z, vx, vy, vz, m, k, l0, g, out, h)
    return status, t_fall, out[:n].copy()


@nb.njit(cache=True)
def reachable_box_3d(v, angle_lo, angle_hi, psi_max, n_angle, n_psi, m, k, l0, g, E, out):
    """Next apex (v', dtheta) over an ``n_angle x n_psi`` grid of the action box
    ``[angle_lo, angle_hi] x [-psi_max, psi_max]`` from one apex speed; ``out`` is
    (n_angle * n_psi, 3) and receives (v', dtheta, status) row by row."""
    no_record = np.empty((0, 7))
    row = 0
    for i in range(n_angle):
        alpha = angle_lo + (angle_hi - angle_lo) * i / max(n_angle - 1, 1)
        for j in range(n_psi):
            psi = psi_max * (2 * j - (n_psi - 1)) / max(n_psi - 1, 1)  # mirror-exact
            status, x, y, z, vx, vy, vz, _ = _touchdown_3d(v, alpha, psi, m, k, l0, g, E)
            if status == OK:
                status, x, y, z, vx, vy, vz, _, _ = _stance_3d(x, y, z, vx, vy, vz, m, k, l0,
                                                               g, no_record, 0.0)
            out[row, 0], out[row, 1] = _apex_3d(status, vx, vy)
            out[row, 2] = status
            row += 1
