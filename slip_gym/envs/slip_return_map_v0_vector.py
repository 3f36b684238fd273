"""``SlipReturnMap-v0`` as a batched Gymnasium ``VectorEnv``: N strides per call of the
compiled return map.

``gymnasium.make_vec("slip_gym/SlipReturnMap-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` builds it. Sub-environment ``i`` behaves
exactly as ``gymnasium.make("slip_gym/SlipReturnMap-v0")`` does inside
``SyncVectorEnv``: the same dynamics, reward terms, target draws (its own
``np_random``, seeded ``seed + i`` by ``reset(seed=seed)``), ``TimeLimit`` truncation
at ``max_episode_steps`` and ``info`` keys with their ``_key`` masks. The failure
penalty counts the strides a failure forfeits against that same ``max_episode_steps``
(without a limit, the single env's default horizon), every stride scored by the single
env's :func:`~slip_gym.envs.stride_task.score_stride`, and bad arguments, seeds, options
and actions raise the ``TypeError``/``ValueError`` naming them that the single env
raises. Autoreset
follows Gymnasium's default ``NEXT_STEP`` mode: the step after an episode ends resets
that sub-environment (reward 0, not terminated, not truncated, the reset's ``info``);
``SAME_STEP`` resets at once and puts the last observation and info in
``info["final_obs"]`` and ``info["final_info"]``.

Per step one compiled kernel (:func:`_step_kernel`) runs the strides of all N, their
reward terms and ends, the autoresets and the ``info`` arrays, with the strides
integrated side by side in SIMD lanes (:func:`_strides`: the scalar stance step and
lift-off location applied lane by lane, so every result equals the scalar return map's
to the bit). The target intervals of the sub-environments that draw a new target and
of those that reset (the 9 sampled strides of each) go through the lanes together, and
the draws are made inside the kernel from each sub-environment's own generator: the
C function ``Generator.random()`` calls (numpy's ``BitGenerator.ctypes`` interface) on
that generator's state, so each value and each generator's state are those of the
single env's ``uniform`` calls.
"""

from __future__ import annotations

import ctypes
import math
from typing import Any, ClassVar

import numba as nb
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from slip_gym.envs.slip_return_map_v0 import (
    SlipReturnMapEnv,
    target_schedule_arg,
)
from slip_gym.envs.stride_task import (
    check_max_episode_steps,
    check_options,
    check_seed,
    int_arg,
    number_arg,
    real_action,
    score_stride,
)
from slip_gym.slip import dynamics as _dyn
from slip_gym.slip._dop853 import dop853_radial_step, dop853_stance_step
from slip_gym.slip.status import STATUS_NAMES

__all__ = ["SlipReturnMapVectorEnv"]

_STEP_FLOAT_KEYS = ("next_apex_speed", "target_speed", "next_target_speed", "touchdown_angle",
                    "apex_height", "tracking_error", "reward_tracking", "reward_failure")
_RESET_OPTIONS = frozenset({"apex_speed", "target_schedule", "reset_mask"})


#: status names by code, and None (the masked entries of a vector info) at the end
_STATUS_OBJECTS = np.array([*STATUS_NAMES, None], dtype=object)
_NO_STATUS = len(STATUS_NAMES)

#: strides integrated side by side (SIMD lanes of one core)
_LANES = 8

# The stance step of slip.dynamics, compiled to be inlined into a loop over lanes. With
# numpy's error model a division has no zero check (a stance radius is never 0), so the
# loop vectorises; every lane does the scalar step's IEEE operations in the same order,
# so its result is the scalar step's to the bit (tests/test_env_vector.py checks it).
_lane_step = nb.njit(error_model="numpy", inline="always", cache=True)(
    dop853_stance_step.py_func)


@nb.njit(error_model="numpy", cache=True)
def _step_lanes(x, y, u, w, h, kc, l0, g, x1, y1, u1, w1):  # pragma: no cover - compiled
    """One stance step of every lane (the same step as ``dop853_stance_step``)."""
    for j in range(x.shape[0]):
        x1[j], y1[j], u1[j], w1[j] = _lane_step(x[j], y[j], u[j], w[j], h[j], kc, l0, g)


#: the single envs' scoring of a stride (reward terms, end, success), compiled for the kernel
_score_stride = nb.njit(cache=True)(score_stride)

_lane_radial_step = nb.njit(error_model="numpy", inline="always", cache=True)(
    dop853_radial_step.py_func)


@nb.njit(error_model="numpy", cache=True)
def _radial_lanes(x, y, u, w, t, dr, kc, l0, g, x1, y1, u1, w1):  # pragma: no cover
    """One radial (Henon) step of every lane (the same step as ``dop853_radial_step``)."""
    for j in range(x.shape[0]):
        x1[j], y1[j], u1[j], w1[j], _ = _lane_radial_step(x[j], y[j], u[j], w[j], t[j],
                                                          dr[j], kc, l0, g)


@nb.njit(cache=True)
def _liftoffs(n, bx, by, bu, bv, bt, bh, bx1, by1, bu1, bv1, bjob, kc, l0, g, out_v,
              out_code):  # pragma: no cover - compiled
    """``dynamics._locate_liftoff`` and ``_liftoff_status`` of the first ``n`` buffered
    crossings (the last state before it, its time and step, the state after it), side
    by side: Henon's step and the Newton polish in lanes, each crossing with the scalar
    function's tests, steps and step sizes; a crossing that needs the bracketed Newton
    search takes the scalar function."""
    w_ = bx.shape[0]
    x2, y2, u2, v2 = np.empty(w_), np.empty(w_), np.empty(w_), np.empty(w_)
    dr, dt = np.zeros(w_), np.zeros(w_)
    xs, ys, us, vs = np.empty(w_), np.empty(w_), np.empty(w_), np.empty(w_)
    active = np.zeros(w_, np.bool_)
    for e in range(w_):
        if e >= n:  # a harmless state for the idle lanes
            bx[e], by[e], bu[e], bv[e], bt[e], dr[e] = 0.0, l0, 0.0, 1.0, 0.0, 0.0
            continue
        r0, rdot0 = _dyn._radial(bx[e], by[e], bu[e], bv[e])
        _, rdot1 = _dyn._radial(bx1[e], by1[e], bu1[e], bv1[e])
        active[e] = rdot0 > 0.0 and rdot0 > 0.7 * rdot1
        dr[e] = l0 - r0
    _radial_lanes(bx, by, bu, bv, bt, dr, kc, l0, g, x2, y2, u2, v2)
    for e in range(n):
        if not active[e]:
            x2[e], y2[e], u2[e], v2[e], _ = _dyn._locate_liftoff(
                bx[e], by[e], bu[e], bv[e], bt[e], bh[e], kc, l0, g, bx1[e], by1[e],
                bu1[e], bv1[e])
    for e in range(n, w_):
        x2[e], y2[e], u2[e], v2[e] = 0.0, l0, 0.0, 1.0
    for _ in range(4):
        more = False
        for e in range(n):
            if not active[e]:
                continue
            r, rdot = _dyn._radial(x2[e], y2[e], u2[e], v2[e])
            if abs(r - l0) <= _dyn._LIFTOFF_TOL * l0 or not abs(rdot) > 0.0:
                active[e] = False
            else:
                dt[e] = (l0 - r) / rdot
                more = True
        if not more:
            break
        _step_lanes(x2, y2, u2, v2, dt, kc, l0, g, xs, ys, us, vs)
        for e in range(n):
            if active[e]:
                x2[e], y2[e], u2[e], v2[e] = xs[e], ys[e], us[e], vs[e]
    for e in range(n):
        status, vx = _dyn._liftoff_status(u2[e], v2[e])
        i = bjob[e]
        out_code[i] = status
        out_v[i] = vx if status == _dyn.OK else math.nan


@nb.njit(cache=True)
def _strides(v, alpha, m, k, l0, g, E, out_v, out_code):  # pragma: no cover - compiled
    """The return map of every ``(v[i], alpha[i])``, as ``dynamics.return_map_batch``
    computes it (the same flight, stance steps, lift-off and status), with ``_LANES``
    stances integrated side by side: each lane takes the next stride when its own ends,
    and the lift-offs are located ``_LANES`` at a time (:func:`_liftoffs`)."""
    n = v.shape[0]
    kc = k / m
    t_max = _dyn.MAX_STANCE_HALF_PERIODS * math.pi / math.sqrt(kc)
    l0sq = l0 * l0
    w_ = _LANES
    sx, sy = np.zeros(w_), np.full(w_, l0)  # an idle lane steps a harmless state
    su, sv, st, sh = np.zeros(w_), np.zeros(w_), np.zeros(w_), np.zeros(w_)
    x1, y1, u1, w1 = np.empty(w_), np.empty(w_), np.empty(w_), np.empty(w_)
    bx, by, bu, bv, bt, bh = (np.empty(w_), np.empty(w_), np.empty(w_), np.empty(w_),
                              np.empty(w_), np.empty(w_))
    bx1, by1, bu1, bv1 = np.empty(w_), np.empty(w_), np.empty(w_), np.empty(w_)
    bjob = np.empty(w_, np.int64)
    nbuf = 0
    job = np.full(w_, -1)
    nxt = 0
    busy = 0
    while True:
        for s in range(w_):
            while job[s] < 0 and nxt < n:
                i = nxt
                nxt += 1
                status, x, y, vx, vy, _ = _dyn._touchdown(v[i], alpha[i], m, k, l0, g, E)
                if status != _dyn.OK:
                    out_code[i] = status
                    out_v[i] = math.nan
                    continue
                job[s] = i
                sx[s], sy[s], su[s], sv[s], st[s] = x, y, vx, vy, 0.0
                sh[s] = _dyn._stance_step_size(vx, vy, m, k, l0)
                busy += 1
        if busy == 0:
            _liftoffs(nbuf, bx, by, bu, bv, bt, bh, bx1, by1, bu1, bv1, bjob, kc, l0, g,
                      out_v, out_code)
            return
        _step_lanes(sx, sy, su, sv, sh, kc, l0, g, x1, y1, u1, w1)
        for s in range(w_):
            i = job[s]
            if i < 0:
                continue
            t, h = st[s], sh[s]
            if not t < t_max:  # _stance's loop ran out: a fall
                out_code[i], out_v[i], job[s] = _dyn.FALL, math.nan, -1
                busy -= 1
            elif not (y1[s] > 0.0 and math.isfinite(x1[s]) and math.isfinite(u1[s])):
                out_code[i], out_v[i], job[s] = _dyn.FALL, math.nan, -1
                busy -= 1
            elif x1[s] * x1[s] + y1[s] * y1[s] >= l0sq:
                bx[nbuf], by[nbuf], bu[nbuf], bv[nbuf] = sx[s], sy[s], su[s], sv[s]
                bt[nbuf], bh[nbuf], bjob[nbuf] = t, h, i
                bx1[nbuf], by1[nbuf], bu1[nbuf], bv1[nbuf] = x1[s], y1[s], u1[s], w1[s]
                nbuf += 1
                if nbuf == w_:
                    _liftoffs(nbuf, bx, by, bu, bv, bt, bh, bx1, by1, bu1, bv1, bjob, kc,
                              l0, g, out_v, out_code)
                    nbuf = 0
                job[s] = -1
                busy -= 1
            else:
                sx[s], sy[s], su[s], sv[s], st[s] = x1[s], y1[s], u1[s], w1[s], t + h


@nb.njit(cache=True)
def _target_intervals(v, angle_lo, angle_hi, samples, m, k, l0, g, E, band_lo, band_hi,
                      out_a, out_b, out_ok):  # pragma: no cover - compiled
    """``band_interval(v, *reachable_range(v, ...), band)`` of every speed of ``v``: the
    ``samples`` strides of each speed go through :func:`_strides` together, and the
    min/max and the band are taken in the order of the scalar functions."""
    n = v.shape[0]
    vv = np.empty(n * samples)
    aa = np.empty(n * samples)
    for i in range(n):
        for j in range(samples):
            vv[i * samples + j] = v[i]
            aa[i * samples + j] = angle_lo + (angle_hi - angle_lo) * j / (samples - 1)
    ov = np.empty(n * samples)
    oc = np.empty(n * samples, np.int64)
    _strides(vv, aa, m, k, l0, g, E, ov, oc)
    for i in range(n):
        lo = math.inf
        hi = -math.inf
        for j in range(samples):
            if oc[i * samples + j] == _dyn.OK:
                lo = min(lo, ov[i * samples + j])
                hi = max(hi, ov[i * samples + j])
        speed = v[i]
        if lo > hi:  # none succeeds (reachable_range's NaN)
            nearest = min(max(speed, band_lo), band_hi)
            out_a[i], out_b[i], out_ok[i] = nearest, nearest, False
            continue
        a, b = max(lo, band_lo), min(hi, band_hi)
        if a > b:
            nearest = hi if hi < band_lo else lo
            out_a[i], out_b[i], out_ok[i] = nearest, nearest, False
        else:
            out_a[i], out_b[i], out_ok[i] = a, b, True


@nb.njit(cache=True)
def _draw_starts(rows, pre_speed, next_double, states, low, high, angle_lo, angle_hi,
                 samples, m, k, l0, g, E, band_lo, band_hi, v0, a, b, pre_a,
                 pre_b):  # pragma: no cover - compiled
    """``draw_start`` of the sub-environments ``rows``: from each one's own generator a
    start speed ``low + (high - low) * random()`` (numpy's ``uniform``) until the target
    band is reachable from it, at most 100 tries, and its target interval ``[a, b]``.
    The intervals of ``pre_speed`` (targets due in the same step) are computed in the
    first batch too (``pre_a``, ``pre_b``), so that one call of :func:`_strides` fills
    the lanes with the strides of both. ``next_double`` is the generators' C function
    (``BitGenerator.ctypes.next_double``, which ``Generator.random()`` calls) and
    ``states[i]`` the state address of sub-environment ``i``'s generator: every draw is
    the one ``random()`` would make and advances the same state."""
    p = pre_speed.shape[0]
    n = rows.shape[0]
    speeds = np.empty(p + n)
    speeds[:p] = pre_speed
    for j in range(n):
        v0[j] = low + (high - low) * next_double(states[rows[j]])
        speeds[p + j] = v0[j]
    aa, bb, ok = np.empty(p + n), np.empty(p + n), np.empty(p + n, np.bool_)
    _target_intervals(speeds, angle_lo, angle_hi, samples, m, k, l0, g, E, band_lo, band_hi,
                      aa, bb, ok)
    pre_a[:] = aa[:p]
    pre_b[:] = bb[:p]
    pending = np.empty(n, np.int64)
    n_pending = 0
    for j in range(n):
        a[j], b[j] = aa[p + j], bb[p + j]
        if not ok[p + j]:
            pending[n_pending] = j
            n_pending += 1
    tries = 1
    while n_pending and tries < 100:
        tries += 1
        vv = np.empty(n_pending)
        for q in range(n_pending):
            j = pending[q]
            v0[j] = low + (high - low) * next_double(states[rows[j]])
            vv[q] = v0[j]
        aa, bb, ok = np.empty(n_pending), np.empty(n_pending), np.empty(n_pending, np.bool_)
        _target_intervals(vv, angle_lo, angle_hi, samples, m, k, l0, g, E, band_lo, band_hi,
                          aa, bb, ok)
        left = 0
        for q in range(n_pending):
            j = pending[q]
            a[j], b[j] = aa[q], bb[q]
            if not ok[q]:
                pending[left] = j
                left += 1
        n_pending = left


@nb.njit(cache=True)
def _draw_targets(rows, a, b, next_double, states, out):  # pragma: no cover - compiled
    """``draw_target`` of the intervals ``[a[j], b[j]]`` from the generators of ``rows``
    (see :func:`_draw_starts`): numpy's ``uniform(a, b)``, no draw where ``a == b``."""
    for j in range(rows.shape[0]):
        d = next_double(states[rows[j]]) if a[j] != b[j] else 0.0
        out[j] = a[j] + (b[j] - a[j]) * d


@nb.njit(cache=True)
def _step_kernel(speed, target, strides, all_within, live, same_step, angle, clipped,
                 scheduled, schedule, hold, limit, penalty, tol, horizon, two, angle_lo,
                 angle_hi, samples, band_lo, band_hi, start_lo, start_hi, none_code,
                 next_double, states, m, k, l0, g, E, out_obs, out_last_obs, out_v,
                 out_code, out_target, out_next_target, out_angle, out_clipped, out_error,
                 out_tracking, out_failure, out_height, out_success, out_reward,
                 out_terminated, out_truncated, out_ended, out_start,
                 out_start_height):  # pragma: no cover - compiled
    """One step of every sub-environment, as :meth:`SlipReturnMapEnv.step` and the
    autoreset do it, the ``info`` arrays included.

    The sub-environments in ``live`` take a stride (:func:`_strides`): reward terms, the
    apex height, termination, truncation at ``limit`` strides (``limit`` 0: none) and the
    next target, from the schedule or drawn every ``hold`` strides from the interval
    of the new speed. Those that end reset: with ``same_step`` the ones done now, else
    the ones not in ``live`` (done at the last step), each drawing its start speed and
    target (:func:`_draw_starts`, :func:`_draw_targets`) after any target due in this
    step; the intervals of the due targets and of the starts are computed together.
    ``speed``, ``target``, ``strides`` and ``all_within`` are updated in place. Each
    stride's reward terms, reward, termination and ``is_success`` are those of
    :func:`~slip_gym.envs.stride_task.score_stride` (compiled), so a failure costs
    ``penalty * max(1, horizon - strides)``.

    The step's ``info`` arrays hold 0 (status code ``none_code``) outside ``live``, as
    Gymnasium's masked vector infos; without ``same_step`` the starts' ``target_speed``
    and ``apex_height`` are written into them (a resetting sub-environment takes no
    stride), so they are the whole step's info. ``out_last_obs`` is each observation
    before any reset (``final_obs``), ``out_obs`` after.

    ``two`` is 2.0, passed at run time so that ``v ** two`` stays libm's ``pow``, which
    Python's float ``**`` in the single env calls (a constant 2 compiles to ``v * v``,
    which differs in the last bit for about 0.1 % of speeds)."""
    nan = math.nan
    n_env = speed.shape[0]
    idx = np.flatnonzero(live)
    v_live = np.empty(idx.size)
    code_live = np.empty(idx.size, np.int64)
    _strides(speed[idx], angle[idx], m, k, l0, g, E, v_live, code_live)
    for i in range(n_env):
        out_v[i] = 0.0
        out_code[i] = none_code
        out_target[i] = 0.0
        out_next_target[i] = 0.0
        out_angle[i] = 0.0
        out_clipped[i] = False
        out_error[i] = 0.0
        out_tracking[i] = 0.0
        out_failure[i] = 0.0
        out_height[i] = 0.0
        out_success[i] = False
        out_reward[i] = 0.0
        out_terminated[i] = False
        out_truncated[i] = False
        out_ended[i] = not same_step and not live[i]
        out_start[i] = 0.0
        out_start_height[i] = 0.0
    due = np.empty(idx.size, np.int64)
    n_due = 0
    for n in range(idx.size):
        i = idx[n]
        status = code_live[n]
        vx = v_live[n]
        out_code[i] = status
        out_target[i] = target[i]
        out_angle[i] = angle[i]
        out_clipped[i] = clipped[i]
        ok = status == _dyn.OK
        if ok:
            out_v[i] = vx
            out_error[i] = abs(vx - target[i]) / target[i]
            speed[i] = vx
            out_height[i] = (E - 0.5 * m * vx**two) / (m * g)
        else:
            out_v[i] = nan
            out_error[i] = nan
            out_height[i] = nan
        (out_tracking[i], out_failure[i], out_reward[i], out_terminated[i],
         all_within[i]) = _score_stride(ok, out_error[i], strides[i], horizon, penalty, tol,
                                        all_within[i])
        out_success[i] = all_within[i]
        strides[i] += 1
        out_truncated[i] = limit > 0 and strides[i] >= limit
        if same_step:
            out_ended[i] = out_terminated[i] or out_truncated[i]
        if status == _dyn.OK:
            if scheduled[i]:
                target[i] = schedule[min(strides[i], schedule.shape[0] - 1)]
            elif strides[i] % hold == 0:
                due[n_due] = i
                n_due += 1
    due = due[:n_due]
    # a sub-environment both due and ending (truncated on a due stride) draws its due
    # target before its start speed, so its start goes in a second batch
    n_first = 0
    n_second = 0
    first = np.empty(n_env, np.int64)
    second = np.empty(n_env, np.int64)
    is_due = np.zeros(n_env, np.bool_)
    is_due[due] = True
    for i in range(n_env):
        if out_ended[i]:
            if is_due[i]:
                second[n_second] = i
                n_second += 1
            else:
                first[n_first] = i
                n_first += 1
    first = first[:n_first]
    second = second[:n_second]
    v0, a, b = np.empty(n_first), np.empty(n_first), np.empty(n_first)
    due_a, due_b = np.empty(n_due), np.empty(n_due)
    if n_due or n_first:
        _draw_starts(first, speed[due], next_double, states, start_lo, start_hi, angle_lo,
                     angle_hi, samples, m, k, l0, g, E, band_lo, band_hi, v0, a, b, due_a,
                     due_b)
    if n_due:
        drawn = np.empty(n_due)
        _draw_targets(due, due_a, due_b, next_double, states, drawn)
        target[due] = drawn
    for i in idx:
        out_next_target[i] = target[i]
    for i in range(n_env):
        out_last_obs[i, 0] = speed[i]
        out_last_obs[i, 1] = target[i]
    v0_2, a_2, b_2 = np.empty(n_second), np.empty(n_second), np.empty(n_second)
    if n_second:
        _draw_starts(second, np.empty(0), next_double, states, start_lo, start_hi, angle_lo,
                     angle_hi, samples, m, k, l0, g, E, band_lo, band_hi, v0_2, a_2, b_2,
                     np.empty(0), np.empty(0))
    for rows, starts, lo, hi in ((first, v0, a, b), (second, v0_2, a_2, b_2)):
        drawn = np.empty(rows.size)
        _draw_targets(rows, lo, hi, next_double, states, drawn)
        for j in range(rows.size):
            i = rows[j]
            speed[i] = starts[j]
            target[i] = drawn[j]
            strides[i] = 0
            all_within[i] = True
            scheduled[i] = False
            out_start[i] = starts[j]
            out_start_height[i] = (E - 0.5 * m * starts[j]**two) / (m * g)
            if not same_step:
                out_target[i] = target[i]
                out_height[i] = out_start_height[i]
    for i in range(n_env):
        out_obs[i, 0] = speed[i]
        out_obs[i, 1] = target[i]


@nb.njit(cache=True)
def _clip_angles(a, lo, hi, out, clipped):  # pragma: no cover - compiled
    """``out = clip(a, lo, hi)`` and ``clipped = (a < lo) | (a > hi)``; the index of the
    first angle that is not finite, or -1."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return i
        clipped[i] = a[i] < lo or a[i] > hi
        out[i] = min(max(a[i], lo), hi)
    return -1


@nb.njit(cache=True)
def _apex_heights(v, mask, two, m, g, E, out):  # pragma: no cover - compiled
    """``SlipParams.apex_height`` of the speeds in ``mask`` (0 elsewhere), with libm's
    ``pow`` as Python's ``v ** 2`` (see :func:`_step_kernel`)."""
    for i in range(v.shape[0]):
        out[i] = (E - 0.5 * m * v[i]**two) / (m * g) if mask[i] else 0.0


def _masked(values: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, Any]:
    """Gymnasium's vector ``info`` of the sub-environments in ``mask``: each key's array
    (0, False or None elsewhere) and its ``_key`` mask; keys none of them has are left
    out."""
    out: dict[str, Any] = {}
    if not mask.any():
        return out
    every = bool(mask.all())
    for key, value in values.items():
        if every:
            out[key] = value  # a fresh array of this step
        else:
            out[key] = np.where(mask, value, None if value.dtype == object else 0).astype(
                value.dtype)
        out[f"_{key}"] = mask.copy()
    return out


def _merge(info: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """``info`` with ``extra``'s keys added where ``extra``'s masks are set."""
    out = dict(info)
    for key, value in extra.items():
        if key.startswith("_"):
            continue
        m = extra[f"_{key}"]
        if key in out:
            out[key] = np.where(m, value, out[key])
            out[f"_{key}"] = out[f"_{key}"] | m
        else:
            out[key], out[f"_{key}"] = value, m.copy()
    return out


class SlipReturnMapVectorEnv(VectorEnv):
    """N ``SlipReturnMap-v0`` sub-environments stepped together (module docstring).

    Args:
        num_envs: N.
        max_episode_steps: strides after which a sub-environment is truncated
            (``None``: never), as ``gymnasium.make``'s ``TimeLimit``; also the horizon
            of the failure penalty (``None``: the single env's default).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default) or ``SAME_STEP``.
        **kwargs: :class:`SlipReturnMapEnv`'s (``params``, bounds, band, hold,
            penalty, ...), the same for every sub-environment; no rendering.
    """

    metadata: ClassVar[dict[str, Any]] = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1,
                 max_episode_steps: int | None = SlipReturnMapEnv.DEFAULT_HORIZON,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **kwargs: Any) -> None:
        num_envs = int_arg("num_envs", num_envs, 1)
        max_episode_steps = check_max_episode_steps(max_episode_steps)
        if kwargs.get("render_mode") is not None:
            raise ValueError("the vector env does not render; use gymnasium.make for videos")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be next_step or same_step, got "
                             f"{autoreset_mode!r:.80}") from None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be next_step or same_step, got {mode}")
        self.metadata = {"autoreset_mode": mode}
        self.autoreset_mode = mode
        # one single env holds the validated config, spaces and helpers; its state is unused
        self._env = SlipReturnMapEnv(**kwargs)
        e = self._env
        e.set_time_limit(max_episode_steps)  # the limit this env truncates at counts
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.slip_params = e.slip_params
        #: the template the env follows: the single env's (planar)
        self.template = e.template
        self.single_observation_space = e.observation_space
        self.single_action_space = e.action_space
        self.observation_space = batch_space(e.observation_space, num_envs)
        self.action_space = batch_space(e.action_space, num_envs)
        self.render_mode = None
        self._args = e._args
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        # the state address of each generator and their C draw (see _draw_starts)
        self._states = np.zeros(num_envs, np.uintp)
        self._next_double: Any = None
        self._seeded = np.zeros(num_envs, bool)
        self._speed = np.full(num_envs, np.nan)
        self._target = np.full(num_envs, np.nan)
        self._strides = np.zeros(num_envs, np.int64)
        self._all_within = np.ones(num_envs, bool)
        self._scheduled = np.zeros(num_envs, bool)
        self._schedule = np.zeros(1)
        self._autoreset = np.zeros(num_envs, bool)
        self._out_v = np.empty(num_envs)
        self._out_status = np.empty(num_envs, np.int64)

    @property
    def np_random_generators(self) -> tuple[np.random.Generator | None, ...]:
        """Each sub-environment's generator (what ``env.np_random`` is in a single env);
        ``reset(seed=...)`` replaces them."""
        return tuple(self._rngs)

    def _seed(self, i: int, seed: int | None) -> None:
        """A new generator for sub-environment ``i`` (``seeding.np_random``'s PCG64), and
        its state address for the compiled draws."""
        rng, _ = seeding.np_random(seed)
        bits = rng.bit_generator.ctypes
        if self._next_double is None:
            self._next_double = bits.next_double
        elif ctypes.cast(bits.next_double, ctypes.c_void_p).value != ctypes.cast(
                self._next_double, ctypes.c_void_p).value:  # pragma: no cover - numpy
            raise RuntimeError("the sub-environments' generators draw with different "
                               "functions")
        self._rngs[i] = rng  # holds the state the address points to
        self._states[i] = bits.state_address
        self._seeded[i] = True

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_next_double"] = None  # a C function pointer, found again from the copies
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """A copy (``copy.deepcopy``, pickle) draws from its own copies of the
        generators: their state addresses, not the original's."""
        self.__dict__.update(state)
        self._states = np.zeros(self.num_envs, np.uintp)
        for i, rng in enumerate(self._rngs):
            if rng is not None:
                self._states[i] = rng.bit_generator.ctypes.state_address
                self._next_double = rng.bit_generator.ctypes.next_double

    # -- resets ---------------------------------------------------------------------------

    def _intervals(self, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The single env's ``_target_interval`` of every speed (low, high, overlaps)."""
        e = self._env
        n = speeds.size
        a, b, ok = np.empty(n), np.empty(n), np.empty(n, bool)
        _target_intervals(np.ascontiguousarray(speeds, np.float64), e._angle_lo, e._angle_hi,
                          e.reachable_samples, *self._args, *e.target_band, a, b, ok)
        return a, b, ok

    def _reset_many(self, idx: list[int], seeds: list[int | None] | None,
                    options: dict[str, Any]) -> None:
        """The sub-environments ``idx`` as :meth:`SlipReturnMapEnv.reset` resets each
        (``seeds``: one per env, or None), their intervals computed together: each env
        draws from its own generator in the single env's order (a start speed until the
        band is reachable, at most 100 tries as ``draw_start``, then the target)."""
        if not idx:
            return
        rngs = self._rngs
        for i in idx:
            if (seeds is not None and seeds[i] is not None) or rngs[i] is None:
                self._seed(i, None if seeds is None else seeds[i])
        rows = np.asarray(idx, np.int64)
        n = rows.size
        e = self._env
        scheduled = "target_schedule" in options
        if "apex_speed" in options:
            v0 = np.full(n, float(options["apex_speed"]))
            a, b, _ = self._intervals(v0) if not scheduled else (None, None, None)
        else:
            v0, a, b = np.empty(n), np.empty(n), np.empty(n)
            _draw_starts(rows, np.empty(0), self._next_double, self._states,
                         e.config.speed_min, e.config.speed_max, e._angle_lo, e._angle_hi,
                         e.reachable_samples, *self._args, *e.target_band, v0, a, b,
                         np.empty(0), np.empty(0))
        self._speed[rows] = v0
        self._strides[rows] = 0
        self._all_within[rows] = True
        self._scheduled[rows] = scheduled
        if scheduled:
            self._target[rows] = self._schedule[0]
            return
        target = np.empty(n)
        _draw_targets(rows, a, b, self._next_double, self._states, target)
        self._target[rows] = target

    def _check_options(self, options: dict[str, Any]) -> dict[str, Any]:
        """The reset options as the single env checks them (``apex_speed`` as a float)."""
        v_max = self.slip_params.max_apex_speed
        if "apex_speed" in options:
            v0 = number_arg("options['apex_speed']", options["apex_speed"])
            if not 0.0 <= v0 <= v_max:
                raise ValueError(f"options['apex_speed'] must be in [0, {v_max:.6g}], got "
                                 f"{v0!r}")
            options = {**options, "apex_speed": v0}
        if "target_schedule" in options:
            self._schedule = np.asarray(target_schedule_arg(options["target_schedule"], v_max))
        return options

    def _reset_info(self, mask: np.ndarray) -> dict[str, Any]:
        p = self.slip_params
        heights = np.empty(self.num_envs)
        _apex_heights(self._speed, mask, 2.0, p.mass, p.gravity, p.energy, heights)
        return {"apex_speed": np.where(mask, self._speed, 0.0), "_apex_speed": mask.copy(),
                "target_speed": np.where(mask, self._target, 0.0),
                "_target_speed": mask.copy(), "apex_height": heights,
                "_apex_height": mask.copy()}

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-environment (or those of ``options["reset_mask"]``); ``seed``:
        ``None``, an int (``seed + i`` for sub-environment ``i``) or one per env."""
        options = check_options(options, _RESET_OPTIONS)
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, bool)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_
                  and mask.shape == (self.num_envs,) and mask.any()):
            raise ValueError(f"options['reset_mask'] must be a bool array of shape "
                             f"({self.num_envs},) with a True, got {mask!r}")
        never = np.flatnonzero(~mask & ~self._seeded)
        if never.size:  # they would have no apex to observe
            raise ValueError(f"options['reset_mask'] leaves sub-environment(s) "
                             f"{never.tolist()[:10]} out, which were never reset; reset every "
                             f"sub-environment first (reset() without a mask)")
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            check_seed(seed)
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            if isinstance(seed, str | bytes | dict) or not hasattr(seed, "__len__"):
                raise TypeError(f"seed must be None, an int >= 0 or one per env, got "
                                f"{seed!r:.80}")
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for num_envs={self.num_envs}")
            for s in seeds:
                check_seed(s)
        options = self._check_options(options)
        self._reset_many(np.flatnonzero(mask).tolist(), seeds, options)
        self._autoreset[mask] = False
        return self._obs(), self._reset_info(mask)

    # -- steps ----------------------------------------------------------------------------

    def _obs(self) -> np.ndarray:
        return np.stack([self._speed, self._target], axis=1).astype(np.float32)

    def _angles(self, actions: Any) -> tuple[np.ndarray, np.ndarray]:
        a = real_action(actions, f"{self.num_envs} touchdown angles [rad]", "actions")
        if a.shape not in ((self.num_envs, 1), (self.num_envs,)):
            raise ValueError(f"actions must have shape ({self.num_envs}, 1), got {a.shape}")
        a = a.reshape(self.num_envs)
        angle, clipped = np.empty(self.num_envs), np.empty(self.num_envs, bool)
        i = _clip_angles(a, self._env._angle_lo, self._env._angle_hi, angle, clipped)
        if i >= 0:
            raise ValueError(f"touchdown angle of env {i} must be finite, got {a[i]!r}")
        return angle, clipped

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        if not self._seeded.all():
            raise RuntimeError("call reset() before step(): a reset of every sub-environment")
        angle, clipped = self._angles(actions)
        n = self.num_envs
        e = self._env
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        live = ~self._autoreset
        obs, last_obs = np.empty((n, 2), np.float32), np.empty((n, 2), np.float32)
        (v_next, target, next_target, angles, error, reward_tracking, reward_failure,
         apex_height, rewards, start, start_height) = (np.empty(n) for _ in range(11))
        codes = np.empty(n, np.int64)
        clipped_out, success, terminated, truncated, ended = (np.empty(n, bool)
                                                              for _ in range(5))
        _step_kernel(self._speed, self._target, self._strides, self._all_within, live,
                     same_step, angle, clipped, self._scheduled, self._schedule,
                     e.target_hold_strides, self.max_episode_steps or 0, e.failure_penalty,
                     e.success_tolerance, e.episode_horizon, 2.0, e._angle_lo, e._angle_hi,
                     e.reachable_samples, *e.target_band, e.config.speed_min,
                     e.config.speed_max, _NO_STATUS, self._next_double, self._states,
                     *self._args, obs, last_obs, v_next, codes, target, next_target, angles,
                     clipped_out, error, reward_tracking, reward_failure, apex_height,
                     success, rewards, terminated, truncated, ended, start, start_height)
        step_info: dict[str, Any] = {
            "next_apex_speed": v_next, "target_speed": target,
            "next_target_speed": next_target, "touchdown_angle": angles,
            "apex_height": apex_height, "tracking_error": error,
            "reward_tracking": reward_tracking, "reward_failure": reward_failure,
            "status": _STATUS_OBJECTS[codes], "action_clipped": clipped_out,
            "is_success": success}
        any_ended = bool(ended.any())
        if not same_step:
            # the kernel wrote the starts' target_speed and apex_height into the step's
            info: dict[str, Any] = {}
            if live.any():
                for key, value in step_info.items():
                    info[key], info[f"_{key}"] = value, live.copy()
            if any_ended:
                info["apex_speed"], info["_apex_speed"] = start, ended.copy()
                for key in ("target_speed", "apex_height"):
                    info[key], info[f"_{key}"] = step_info[key], live | ended
            self._autoreset = terminated | truncated
            return obs, rewards, terminated, truncated, info
        info = _masked(step_info, ~ended)
        if any_ended:
            final_obs = np.full(n, None, dtype=object)
            for i in np.flatnonzero(ended).tolist():
                final_obs[i] = last_obs[i]
            info["final_obs"], info["_final_obs"] = final_obs, ended.copy()
            info["final_info"], info["_final_info"] = _masked(step_info, ended), ended.copy()
            info = _merge(info, {"apex_speed": start, "_apex_speed": ended,
                                 "target_speed": np.where(ended, self._target, 0.0),
                                 "_target_speed": ended, "apex_height": start_height,
                                 "_apex_height": ended})
        return obs, rewards, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        self._env.close()
