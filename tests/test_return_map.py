"""Physics identities of the return map and its trajectory companion."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from slip_gym import SlipParams, return_map, stride_trajectory
from slip_gym.config import load_slip_config
from slip_gym.slip import dynamics as dyn
from slip_gym.slip import return_map_codes
from slip_gym.slip.analysis import (
    feasible_angle_interval,
    fixed_point_curve,
    fixed_point_flight,
    fixed_points,
    reachable_speed_range,
)

P = SlipParams()


def _liftoff_energy(v, a, p=P):
    out = dyn.stride_scalar(v, a, p.mass, p.stiffness, p.rest_length, p.gravity, p.energy)
    status, x, y, vx, vy = out[1], *out[4:8]
    r = math.hypot(x, y)
    e = 0.5 * p.mass * (vx * vx + vy * vy) + p.mass * p.gravity * y
    e += 0.5 * p.stiffness * (p.rest_length - r) ** 2
    return status, e, r


def test_energy_conserved_through_stride():
    rng = np.random.default_rng(0)
    checked = 0
    worst = 0.0
    for p in (P, SlipParams(mass=60.0, stiffness=15000.0, rest_length=0.9, energy=1400.0)):
        for _ in range(1500):
            v = rng.uniform(0.0, p.max_apex_speed)
            a = rng.uniform(0.5, math.pi / 2)
            status, e, r = _liftoff_energy(v, a, p)
            if status in (dyn.OK, dyn.NO_FLIGHT, dyn.BACKWARD):
                checked += 1
                worst = max(worst, abs(e - p.energy) / p.energy)
                assert r == pytest.approx(p.rest_length, abs=1e-12)
    assert checked > 1000
    assert worst <= 1e-9


def test_trajectory_energy_and_agreement():
    for v, deg in [(5.0, 68.0), (4.3, 66.0), (3.5, 72.0), (4.8, 63.0)]:
        a = math.radians(deg)
        tr = stride_trajectory(v, a, P, dt=5e-4)
        v_next, status = return_map(v, a, P)
        assert tr.status == status == "ok"
        assert tr.next_apex_speed == pytest.approx(v_next, abs=1e-9)
        e = tr.energy()
        assert np.max(np.abs(e - P.energy)) / P.energy <= 1e-9
        # events: touchdown at l0 sin(a), lift-off at l0 from the foot, apex with vy = 0
        i_td = np.argmin(np.abs(tr.t - tr.touchdown_time))
        assert tr.position[i_td, 1] == pytest.approx(P.rest_length * math.sin(a), abs=1e-12)
        assert tr.velocity[-1, 1] == pytest.approx(0.0, abs=1e-9)
        assert tr.position[-1, 1] == pytest.approx(P.apex_height(v_next), abs=1e-9)
        assert np.all(np.diff(tr.t) > 0)
        assert tr.phase[i_td] == 1 and tr.phase[0] == 0 and tr.phase[-1] == 0


def test_trajectory_of_failures_ends_early():
    tr = stride_trajectory(6.0, math.radians(80), P)
    assert tr.status == "no_touchdown" and len(tr.t) == 1
    tr = stride_trajectory(3.0, math.radians(62), P)
    assert tr.status == "backward" and math.isnan(tr.next_apex_speed)
    assert tr.velocity[-1, 0] < 0


def test_matches_solve_ivp_reference():
    rng = np.random.default_rng(3)
    m, k, l0, g, _E = P.mass, P.stiffness, P.rest_length, P.gravity, P.energy

    def f(_t, z):
        r = math.hypot(z[0], z[1])
        acc = k / m * (l0 / r - 1.0)
        return [z[2], z[3], acc * z[0], acc * z[1] - g]

    def liftoff(_t, z):
        return math.hypot(z[0], z[1]) - l0

    liftoff.terminal = True
    liftoff.direction = 1
    n = 0
    while n < 12:
        v, a = rng.uniform(3.5, 5.1), rng.uniform(math.radians(62), math.radians(74))
        v_next, status = return_map(v, a, P)
        if status != "ok":
            continue
        n += 1
        y_td = l0 * math.sin(a)
        vy = -math.sqrt(2 * g * (P.apex_height(v) - y_td))
        sol = solve_ivp(f, (0, 2), [-l0 * math.cos(a), y_td, v, vy], method="DOP853",
                        rtol=1e-12, atol=1e-12, events=liftoff)
        assert v_next == pytest.approx(sol.y_events[0][0][2], abs=1e-8)


def test_broadcasting_and_types():
    v, s = return_map(5.0, 1.2, P)
    assert isinstance(v, float) and isinstance(s, str)
    v, s = return_map(np.float32(5.0), np.float64(1.2), P)
    assert isinstance(v, float) and isinstance(s, str)
    v, s = return_map(np.linspace(3, 5, 4)[:, None], np.radians([62, 68, 74]), P)
    assert v.shape == s.shape == (4, 3)
    assert v.dtype == np.float64
    assert set(np.unique(s)) <= {"ok", "no_touchdown", "fall", "no_flight", "backward"}
    assert np.all(np.isnan(v[s != "ok"])) and np.all(np.isfinite(v[s == "ok"]))
    v, s = return_map([], [], P)
    assert v.shape == (0,)
    _codes_v, codes = return_map_codes([5.0, -1.0], 1.2, P)
    assert codes.dtype == np.int8 and list(codes) == [dyn.OK, dyn.INVALID_STATE]


def test_statuses():
    assert return_map(math.nan, 1.2, P)[1] == "invalid_state"
    assert return_map(-0.1, 1.2, P)[1] == "invalid_state"
    assert return_map(P.max_apex_speed * 1.0001, 1.2, P)[1] == "invalid_state"
    assert return_map(5.0, 0.0, P)[1] == "invalid_state"
    assert return_map(5.0, 1.6, P)[1] == "invalid_state"
    assert return_map(6.0, math.radians(70), P)[1] == "no_touchdown"
    assert return_map(3.0, math.radians(62), P)[1] == "backward"
    assert return_map(4.36, 1.4533, P)[1] == "no_flight"
    assert return_map(2.0, math.radians(42), P)[1] == "fall"
    v_next, status = return_map(0.0, math.pi / 2, P)  # vertical hop in place
    assert status == "ok" and v_next == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(TypeError):
        return_map(5.0, 1.2, {"mass": 80})


def test_fixed_points_human_68deg():
    fps = fixed_points(math.radians(68), P)
    assert len(fps) == 2
    unstable, stable = fps
    assert unstable.speed == pytest.approx(4.29, abs=0.01) and not unstable.stable
    assert stable.speed == pytest.approx(5.12, abs=0.01) and stable.stable
    for fp in fps:
        assert return_map(fp.speed, fp.angle, P)[0] == pytest.approx(fp.speed, abs=1e-9)


def test_fixed_point_curve_holds_speeds_with_their_flight():
    g1 = load_slip_config("g1").params
    angles = np.radians(np.arange(80.0, 88.1, 2.0))  # 78 deg: none
    curve = fixed_point_curve(g1, angles)
    assert len(curve) >= len(angles)
    assert [fp.speed for fp in curve] == sorted(fp.speed for fp in curve)
    for fp in curve:
        assert return_map(fp.speed, fp.angle, g1)[0] == pytest.approx(fp.speed, abs=1e-9)
        tr = stride_trajectory(fp.speed, fp.angle, g1)
        flight = tr.touchdown_time + tr.apex_time - tr.liftoff_time
        assert fixed_point_flight(fp.speed, fp.angle, g1) == pytest.approx(flight, abs=1e-6)
    # a slower fixed point is a higher apex, so a longer flight
    flights = [fixed_point_flight(fp.speed, fp.angle, g1) for fp in curve]
    assert flights == sorted(flights, reverse=True)
    kept = fixed_point_curve(g1, angles, min_flight=0.1)
    assert 0 < len(kept) < len(curve)
    assert all(fixed_point_flight(fp.speed, fp.angle, g1) >= 0.1 for fp in kept)
    with pytest.raises(ValueError, match="min_flight"):
        fixed_point_curve(g1, angles, min_flight=-1.0)


def test_feasible_interval_and_reachable():
    lo, hi = feasible_angle_interval(4.5, P)
    assert lo < hi
    assert return_map(4.5, lo + 1e-7, P)[1] == "ok"
    assert return_map(4.5, hi - 1e-7, P)[1] == "ok"
    assert return_map(4.5, lo - 1e-6, P)[1] != "ok"
    assert return_map(4.5, hi + 1e-6, P)[1] != "ok"
    assert all(math.isnan(x) for x in feasible_angle_interval(6.6, P))
    rlo, rhi = reachable_speed_range(4.5, P, math.radians(62), math.radians(74))
    grid = np.linspace(math.radians(62), math.radians(74), 9)
    v_next, _s = return_map(4.5, grid, P)
    assert rlo == pytest.approx(np.nanmin(v_next)) and rhi == pytest.approx(np.nanmax(v_next))
    assert all(math.isnan(x) for x in reachable_speed_range(6.6, P, 1.0, 1.2))


def test_each_stride_depends_on_its_own_inputs_only():
    """Same input, same bits, whatever else is in the batch: a shuffled batch gives the
    shuffled results, and every element equals the scalar kernel's stride."""
    rng = np.random.default_rng(5)
    v, a = rng.uniform(0, 7, 1000), rng.uniform(0, 1.7, 1000)
    speed, status = return_map(v, a, P)
    order = rng.permutation(v.size)
    shuffled, shuffled_status = return_map(v[order], a[order], P)
    np.testing.assert_array_equal(shuffled, speed[order])
    np.testing.assert_array_equal(shuffled_status, status[order])
    assert len(set(status.tolist())) > 1  # failures and successes are mixed in the batch
    codes = return_map_codes(v, a, P)[1]
    for i in range(0, v.size, 50):
        out = dyn.stride_scalar(v[i], a[i], P.mass, P.stiffness, P.rest_length, P.gravity,
                                P.energy)
        assert out[1] == codes[i]
        np.testing.assert_array_equal(out[0], speed[i])


def test_unrolled_kernel_matches_its_generator():
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    gen_path = root / "tools" / "generate_dop853_kernel.py"
    spec = importlib.util.spec_from_file_location("gen", gen_path)
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert (root / "slip_gym" / "slip" / "_dop853.py").read_text() == gen.generate()


def test_unrolled_step_is_8th_order():
    from slip_gym.slip._dop853 import dop853_stance_step

    kc, l0, g = P.stiffness / P.mass, P.rest_length, P.gravity
    z0 = (-0.37, 0.927, 5.0, -0.8)

    def integrate(n, t_end=0.1):
        z = z0
        for _ in range(n):
            z = dop853_stance_step(*z, t_end / n, kc, l0, g)
        return np.array(z)

    ref = integrate(400)
    e1 = np.abs(integrate(4) - ref).max()
    e2 = np.abs(integrate(8) - ref).max()
    assert 2**7 < e1 / e2 < 2**10  # halving the step divides the error by about 2^8
