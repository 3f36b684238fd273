"""The tick's compiled passes of ``controllers/_wbc.c`` equal, bit for bit, the Python and
numpy expressions they replaced (kept here, or still in the package, as references), on
random operands and at the edges (NaN, ends of the template's times, half turns)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from slip_gym.config import load_slip_config
from slip_gym.controllers import _wbc, running
from slip_gym.controllers.momentum_wbc import _rotation_error, _transform_error
from slip_gym.controllers.slip_embedding import StanceReference, SwingTrajectory
from slip_gym.robots import g1


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def _swing_reference(curve: SwingTrajectory, t: float):
    """SwingTrajectory.sample as it was written in Python (floats and numpy products)."""
    T = max(curve.duration, 1e-6)
    p0, p1 = np.asarray(curve.start, float), np.asarray(curve.end, float)
    v0 = np.zeros(3) if curve.start_velocity is None else np.asarray(curve.start_velocity)
    v1 = np.zeros(3) if curve.end_velocity is None else np.asarray(curve.end_velocity)
    basis = np.array([p0, v0 * T, v1 * T, p1])
    if t >= T:
        return p1 + v1 * (t - T), v1.copy(), np.zeros(3)
    s = max(t / T, 0.0)
    s2, s3, s4, s5 = s**2, s**3, s**4, s**5
    h = np.array([1 - 10 * s3 + 15 * s4 - 6 * s5, s - 6 * s3 + 8 * s4 - 3 * s5,
                  -4 * s3 + 7 * s4 - 3 * s5, 10 * s3 - 15 * s4 + 6 * s5])
    dh = np.array([-30 * s2 + 60 * s3 - 30 * s4, 1 - 18 * s2 + 32 * s3 - 15 * s4,
                   -12 * s2 + 28 * s3 - 15 * s4, 30 * s2 - 60 * s3 + 30 * s4])
    ddh = np.array([-60 * s + 180 * s2 - 120 * s3, -36 * s + 96 * s2 - 60 * s3,
                    -24 * s + 84 * s2 - 60 * s3, 60 * s - 180 * s2 + 120 * s3])
    T2 = T**2
    u = 1 - s
    u2, u3 = u**2, u**3
    c = 64 * s3 * u3
    dc = 64 * (3 * s2 * u3 - 3 * s3 * u2) / T
    ddc = 64 * (6 * s * u3 - 18 * s2 * u2 + 6 * s3 * u) / T2
    (px, py, pz), (vx, vy, vz), (ax, ay, az) = (
        h.dot(basis).tolist(), dh.dot(basis).tolist(), ddh.dot(basis).tolist())
    ux, uy, uz = (curve.clearance * np.array([0.0, 0.0, 1.0])).tolist()
    return (np.array([px + ux * c, py + uy * c, pz + uz * c]),
            np.array([vx / T + ux * dc, vy / T + uy * dc, vz / T + uz * dc]),
            np.array([ax / T2 + ux * ddc, ay / T2 + uy * ddc, az / T2 + uz * ddc]))


def test_swing_curve_is_the_python_curve():
    rng = np.random.default_rng(0)
    for k in range(2000):
        curve = SwingTrajectory(
            start=rng.normal(size=3), end=rng.normal(size=3),
            duration=float(rng.uniform(0.005, 1.0)) if k % 7 else int(rng.integers(1, 3)),
            clearance=float(rng.uniform(0.0, 0.1)),
            start_velocity=rng.normal(size=3) if k % 5 else None,
            end_velocity=rng.normal(size=3) if k % 3 else None)
        for t in [*rng.uniform(-0.1, 1.2, 4), 0.0, math.nan, 0.5 * curve.duration]:
            for got, want in zip(curve.sample(float(t)), _swing_reference(curve, float(t)),
                                 strict=True):
                assert _same(got, want), (k, t)


def _stance(rng: np.random.Generator) -> StanceReference:
    params = load_slip_config("g1").params
    foot = np.array([rng.uniform(0.1, 0.3), 0.0, 0.0])
    com = np.array([0.0, rng.uniform(-0.05, 0.05), rng.uniform(0.6, 0.75)])
    v = np.array([rng.uniform(0.5, 2.0), 0.0, -rng.uniform(0.1, 1.0)])
    return StanceReference.from_touchdown(foot, com, v, params, regulation="push")


def _lateral_python(stance: StanceReference, y0: float, vy0: float, y_sole: float,
                    gravity: float) -> np.ndarray:
    """running._lateral_reference as it was written in Python."""
    t = stance.t.tolist()
    n = len(t)
    out = []
    y, vy = y0, vy0
    for i, (z, az) in enumerate(zip(stance.position[:, 2].tolist(),
                                    stance.acceleration[:, 2].tolist(), strict=True)):
        ay = (az + gravity) * (y - y_sole) / max(z, 0.1)
        out.append((y, vy, ay))
        if i + 1 < n:
            h = t[i + 1] - t[i]
            vy += ay * h
            y += vy * h
    return np.array(out, dtype=float).reshape(n, 3)


def test_stance_references_are_the_python_ones():
    rng = np.random.default_rng(1)
    gravity = load_slip_config("g1").params.gravity
    for _ in range(30):
        stance = _stance(rng)
        args = (float(rng.normal() * 0.05), float(rng.normal() * 0.1),
                float(rng.normal() * 0.05), gravity)
        lateral = running._lateral_reference(stance, *args)
        assert _same(lateral, _lateral_python(stance, *args))
        ref = running._Lateral(lateral, stance)
        arrays = (np.ascontiguousarray(stance.t), stance.rows, lateral)
        times = [*rng.uniform(-0.01, 1.05 * stance.duration, 30), *stance.t[:3],
                 *stance.t[-2:], 0.0, -0.0, stance.duration, math.nan]
        sampled = 0
        for t in map(float, times):
            got = _wbc.stance_sample(*arrays, t)
            if not stance.t[0] <= t < stance.duration:
                assert got is None
                continue
            x, _, z, vx, _, vz, ax, _, az = stance.sample_values(t)
            y, vy, ay = running._sample_lateral(ref, stance, t)
            want = (np.array([x, y, z]), np.array([vx, vy, vz]), np.array([ax, ay, az]))
            assert all(_same(a, b) for a, b in zip(got, want, strict=True)), t
            sampled += 1
        assert sampled > 20


def test_state_conversion_and_tilt_are_the_robots_functions():
    model, robot = g1.make_mujoco_model(), g1.make_placo_robot()
    index = g1.StateMap(model, robot)
    nq, nv = len(robot.state.q), len(robot.state.qd)
    take = (index.q_take.astype(np.int64), index.qd_take.astype(np.int64))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2)
    for k in range(500):
        data.qpos[:] = rng.normal(size=model.nq) * (1.0 if k % 3 else 1e-3)
        if k % 11 == 0:
            data.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        data.qvel[:] = 3.0 * rng.normal(size=model.nv)
        got = _wbc.placo_state(data.qpos, data.qvel, *take)
        want = g1.mujoco_to_placo_state(data.qpos, data.qvel, index, nq, nv)
        assert _same(got[0], want[0]) and _same(got[1], want[1])
        assert _wbc.pelvis_tilt(data.qpos[3:7]) == g1.pelvis_tilt(data.qpos[3:7])


def test_orientation_errors_are_the_numpy_ones():
    rng = np.random.default_rng(3)
    for k in range(2000):
        T = np.eye(4)
        T[:3, :3] = pin.exp3(rng.normal(size=3) * (0.05 if k % 2 else 1.5))
        if k % 97 == 0:
            T[:3, :3] = pin.exp3(np.array([math.pi - 1e-4, 0.0, 0.0]))  # log3's branch
        R_ref = pin.exp3(rng.normal(size=3) * 0.1) if k % 3 else np.eye(3)
        if k % 5 == 0:
            R_ref = np.asfortranarray(R_ref)
        assert _same(_transform_error(R_ref, T), _rotation_error(R_ref, T[:3, :3]))


def test_checks_and_solution_split_are_the_numpy_expressions():
    rng = np.random.default_rng(4)
    values = rng.normal(size=(7, 3))
    index = np.array([2, 5, 20], dtype=np.int64)
    bounds = rng.normal(size=3)
    want = bool(np.count_nonzero(values.ravel().take(index) < bounds))
    assert _wbc.any_below(values, index, bounds) is want
    assert _wbc.any_below(values, index, 0.1) is bool(
        np.count_nonzero(values.ravel().take(index) < 0.1))
    with pytest.raises(IndexError, match="any_below"):
        _wbc.any_below(values, np.array([21], dtype=np.int64), 0.0)
    tau, limits = rng.normal(size=29), rng.uniform(1.0, 100.0, 29)
    assert _wbc.peak_ratio(tau, limits) == float((np.abs(tau) / limits).max())
    tau[3] = math.nan
    assert math.isnan(_wbc.peak_ratio(tau, limits))
    assert _wbc.all_finite(limits) and not _wbc.all_finite(tau)
    nv, nj = 35, 29
    for left, right in ((True, True), (True, False), (False, True), (False, False)):
        n = nv + 6 * (left + right)
        sol, tau_A, tau_b = rng.normal(size=n), rng.normal(size=(nj, n)), rng.normal(size=nj)
        qdd, w_l, w_r, tau, tau_copy = _wbc.solution(sol, tau_A, tau_b, nv, left, right)
        assert _same(qdd, sol[:nv])
        assert _same(w_l, sol[nv:nv + 6] if left else np.zeros(6))
        assert _same(w_r, sol[n - 6:] if right else np.zeros(6))
        assert _same(tau, tau_A.dot(sol) + tau_b) and _same(tau_copy, tau)
        assert tau_copy is not tau
    with pytest.raises(ValueError, match="solution: sol must have"):
        _wbc.solution(rng.normal(size=nv), tau_A, tau_b, nv, True, False)
