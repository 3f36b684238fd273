"""Compiled stride kernels of the energy-regulating SLIP (numba).

Model. The SLIP of :mod:`slip_gym.slip.dynamics` (point mass ``m``, massless leg of
stiffness ``k`` and rest length ``l0``, foot at the origin, ``r = |p|``) whose leg
changes its rest length once per stride, at maximum compression, so that the stride
ends with a chosen mechanical energy ``E'`` (``next_energy``):

1. Flight (closed form) from an apex of speed ``v`` at the current energy ``E``:
   ``y_a = (E - m v^2/2) / (m g)``, touchdown at ``y_td = l0 sin(alpha)`` with
   ``vy = -sqrt(2 g (y_a - y_td))`` (``no_touchdown`` if ``y_a <= y_td``).
2. Compression, ``m p'' = k (l0 - r) p / r - m g e_y``, integrated with the same DOP853
   step and step size as the conservative kernel until the leg stops shortening,
   ``r' = p . p' / r = 0`` (maximum compression, the "bottom"). The bottom is located by
   Newton's method in time on ``r'``, with

       r'' = (|p'|^2 - r'^2) / r + (k/m) (l0 - r) - g y / r,

   each iterate a fresh DOP853 step from the last state before the crossing.
3. Leg change at the bottom. The rest length jumps from ``l0`` to ``l0 + d``. The mass
   does not move during the jump (no work on it); only the spring energy changes. With
   ``T_b = m |p'_b|^2 / 2`` and ``V_b = m g y_b`` the mass's kinetic and potential energy
   at the bottom (``r = r_b``), the spring must hold ``S' = E' - T_b - V_b`` afterwards:

       1/2 k (l0 + d - r_b)^2 = E' - T_b - V_b
       =>  d = r_b - l0 + sqrt(2 (E' - T_b - V_b) / k).

   ``d > 0`` (a push-off) adds energy, ``d < 0`` removes it. Taking ``T_b`` and ``V_b``
   from the integrated state (not ``E`` minus the model's spring energy) cancels the
   compression phase's integration error, so the lift-off energy is ``E'`` to the
   decompression's integration error alone. ``E' <= T_b + V_b`` would leave the spring
   no energy to push with: the mass never lifts off, status ``fall``.
4. Decompression with rest length ``l0 + d`` from the bottom, the same step, to
   lift-off at ``r = l0 + d`` (``r' > 0``), located by Newton's method in time on
   ``r - (l0 + d)`` (each iterate a fresh DOP853 step from the last state before the
   crossing; :func:`slip_gym.slip.dynamics._liftoff_in_time`). Its energy is
   conserved, so at lift-off ``m g y_lo + m |p'_lo|^2 / 2 = E'``.
5. Lift-off to apex (closed form) as in the conservative map: ``v' = vx_lo`` with the
   ``no_flight`` / ``backward`` checks; the next apex lies at
   ``y_a' = (E' - m v'^2/2) / (m g)``. The leg returns to ``l0`` in flight, so the next
   stride starts from the same template at energy ``E'``.

A jump of the rest length multiplies the leg force at the bottom by
``sqrt(S' / S_b)`` (``S_b`` the spring energy before it), a jump of the stiffness by
``S' / S_b``: the rest length gives the smaller force step for the same energy, one
formula for both signs and a map smooth in ``E'``.

``E' == E`` exactly skips step 3 (``d = 0``) and integrates the stance in one piece: the
same floating-point operations as :func:`slip_gym.slip.dynamics.stride_scalar`, so the
map is bit-identical to the conservative one there.

Status codes index :data:`slip_gym.slip.status.STATUS_NAMES`; ``invalid_state`` also for
a non-finite or non-positive ``E`` or ``E'``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from slip_gym.slip import dynamics as _dyn
from slip_gym.slip._dop853 import dop853_stance_step
from slip_gym.slip.dynamics import (
    FALL,
    INVALID_STATE,
    MAX_STANCE_HALF_PERIODS,
    OK,
    _liftoff_status,
    _radial,
    _stance,
    _stance_step_size,
    _touchdown,
)

__all__ = [
    "BOTTOM_TOLERANCE",
    "energy_return_map_batch",
    "energy_stride_scalar",
]

#: The bottom is located to ``|r'| <= BOTTOM_TOLERANCE * (|p'| + sqrt(k/m) l0)`` [m/s].
BOTTOM_TOLERANCE = 1e-14


@nb.njit(cache=True)
def _radial_acceleration(x, y, vx, vy, kc, l0, g):
    """(r, r', r'') of the stance dynamics, kc = k / m."""
    r, rdot = _radial(x, y, vx, vy)
    rddot = (vx * vx + vy * vy - rdot * rdot) / r + kc * (l0 - r) - g * y / r
    return r, rdot, rddot


@nb.njit(cache=True)
def _locate_bottom(x, y, vx, vy, t, h, kc, l0, g, rdot1):
    """The state of maximum compression (r' = 0) inside the step of size h from
    (x, y, vx, vy, t), where r' < 0, to a state with r' = rdot1 >= 0.

    Safeguarded Newton in time, each iterate a fresh DOP853 step from the start state,
    bracketed in (0, h]; the secant of r' is the first guess.
    """
    _, rdot0, _ = _radial_acceleration(x, y, vx, vy, kc, l0, g)
    scale = math.sqrt(vx * vx + vy * vy) + math.sqrt(kc) * l0
    lo = 0.0
    hi = h
    tau = h * (-rdot0) / (rdot1 - rdot0) if rdot1 > rdot0 else 0.5 * h
    x2, y2, vx2, vy2 = x, y, vx, vy
    for _ in range(60):
        if not (lo < tau <= hi):
            tau = 0.5 * (lo + hi)
        x2, y2, vx2, vy2 = dop853_stance_step(x, y, vx, vy, tau, kc, l0, g)
        _, rdot, rddot = _radial_acceleration(x2, y2, vx2, vy2, kc, l0, g)
        if rdot >= 0.0:
            hi = tau
        else:
            lo = tau
        if abs(rdot) <= BOTTOM_TOLERANCE * scale or hi - lo <= 1e-15 * h:
            break
        tau = tau - rdot / rddot if rddot > 0.0 else 0.5 * (lo + hi)
    return x2, y2, vx2, vy2, t + tau


@nb.njit(cache=True)
def _locate_liftoff(x, y, vx, vy, t, h, kc, l0, g, x1, y1, vx1, vy1):
    """The lift-off state on r = l0 inside the step h from (x, y, vx, vy, t), r < l0, to
    (x1, y1, vx1, vy1), r >= l0: Newton's method in time, each iterate a fresh DOP853
    step from (x, y, vx, vy), then Newton steps onto r = l0 to round-off.

    Not Henon's step in r (the conservative kernel's first choice): after a push-off or a
    brake r' often changes by 40 % or more in the last step, where one step in r of a
    whole time step's length misses r = l0 by 1e-9 m and the energy by 1e-9 of itself.
    """
    x2, y2, vx2, vy2, t2 = _dyn._liftoff_in_time(x, y, vx, vy, t, h, kc, l0, g,
                                                 x1, y1, vx1, vy1)
    return _dyn._polish_liftoff(x2, y2, vx2, vy2, t2, kc, l0, g)


@nb.njit(cache=True)
def _stance_phase(x, y, vx, vy, m, k, l0, g, to_bottom):
    """Integrate one phase of the stance from (x, y, vx, vy), relative to the foot, with
    rest length l0: to maximum compression (``to_bottom``) or to lift-off at r = l0.

    Returns (status, x, y, vx, vy, t): OK with the bottom state, or the lift-off state
    with OK / NO_FLIGHT / BACKWARD; FALL when the mass reached the ground or the phase
    outlasted MAX_STANCE_HALF_PERIODS. The step size is the conservative kernel's.
    """
    kc = k / m
    h = _stance_step_size(vx, vy, m, k, l0)
    t_max = MAX_STANCE_HALF_PERIODS * math.pi / math.sqrt(kc)
    l0sq = l0 * l0
    t = 0.0
    while t < t_max:
        x1, y1, vx1, vy1 = dop853_stance_step(x, y, vx, vy, h, kc, l0, g)
        if not (y1 > 0.0 and math.isfinite(x1) and math.isfinite(vx1)):
            return FALL, x1, y1, vx1, vy1, t + h
        if to_bottom:
            _, rdot1 = _radial(x1, y1, vx1, vy1)
            if rdot1 >= 0.0:
                x, y, vx, vy, t = _locate_bottom(x, y, vx, vy, t, h, kc, l0, g, rdot1)
                return OK, x, y, vx, vy, t
        elif x1 * x1 + y1 * y1 >= l0sq:
            x, y, vx, vy, t = _locate_liftoff(x, y, vx, vy, t, h, kc, l0, g, x1, y1, vx1, vy1)
            status, vx = _liftoff_status(vx, vy)
            return status, x, y, vx, vy, t
        x, y, vx, vy, t = x1, y1, vx1, vy1, t + h
    return FALL, x, y, vx, vy, t


@nb.njit(cache=True)
def _rest_length_change(x, y, vx, vy, m, k, l0, g, E_next):
    """(feasible, d, r_b): the rest-length change d at the bottom state that leaves the
    spring holding E_next - T_b - V_b (see the module docstring)."""
    r_b = math.sqrt(x * x + y * y)
    spring = E_next - 0.5 * m * (vx * vx + vy * vy) - m * g * y
    if not spring > 0.0:
        return False, math.nan, r_b
    return True, r_b + math.sqrt(2.0 * spring / k) - l0, r_b


@nb.njit(cache=True)
def energy_stride_scalar(v, alpha, E_next, m, k, l0, g, E):
    """One apex-to-apex stride of the energy-regulating SLIP.

    Returns (next_apex_speed, status, t_flight_down, t_bottom, t_stance, x_lo, y_lo,
    vx_lo, vy_lo, rest_length_change, bottom_leg_length): times from touchdown, the
    lift-off state relative to the foot (NaN where it does not exist); the bottom time,
    ``d`` and ``r_b`` are NaN where the stride never reached the bottom (and for
    ``E' == E``, where the stance is one conservative piece, ``d = 0`` and the bottom
    is not located). next_apex_speed is NaN unless status is OK.
    """
    nan = math.nan
    if not (math.isfinite(E) and E > 0.0 and math.isfinite(E_next) and E_next > 0.0):
        return nan, INVALID_STATE, nan, nan, nan, nan, nan, nan, nan, nan, nan
    status, x, y, vx, vy, t_fall = _touchdown(v, alpha, m, k, l0, g, E)
    if status != OK:
        return nan, status, nan, nan, nan, nan, nan, nan, nan, nan, nan
    no_record = np.empty((0, 5))
    if E_next == E:
        status, x, y, vx, vy, t, _ = _stance(x, y, vx, vy, m, k, l0, g, no_record, 0.0)
        if status == FALL:
            return nan, status, t_fall, nan, nan, nan, nan, nan, nan, 0.0, nan
        v_next = vx if status == OK else nan
        return v_next, status, t_fall, nan, t, x, y, vx, vy, 0.0, nan
    status, x, y, vx, vy, t_b = _stance_phase(x, y, vx, vy, m, k, l0, g, True)
    if status != OK:
        return nan, status, t_fall, nan, nan, nan, nan, nan, nan, nan, nan
    feasible, d, r_b = _rest_length_change(x, y, vx, vy, m, k, l0, g, E_next)
    if not feasible:
        return nan, FALL, t_fall, t_b, nan, nan, nan, nan, nan, nan, r_b
    status, x, y, vx, vy, t = _stance_phase(x, y, vx, vy, m, k, l0 + d, g, False)
    if status == FALL:
        return nan, status, t_fall, t_b, nan, nan, nan, nan, nan, d, r_b
    v_next = vx if status == OK else nan
    return v_next, status, t_fall, t_b, t_b + t, x, y, vx, vy, d, r_b


@nb.njit(cache=True)
def energy_return_map_batch(v, alpha, E_next, E, m, k, l0, g, out_v, out_d, out_status):
    """Flat arrays in (speed, angle, next energy, current energy), flat arrays out (next
    speed, rest-length change, status): the batched energy return map (one core)."""
    for n in range(v.shape[0]):
        out = energy_stride_scalar(v[n], alpha[n], E_next[n], m, k, l0, g, E[n])
        out_v[n] = out[0]
        out_status[n] = out[1]
        out_d[n] = out[9]
