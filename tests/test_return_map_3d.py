"""Identities of the spatial return map: the planar case, mirror symmetry, conservation
laws, rotation invariance, an independent reference and the golden table."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from slip_gym import SlipParams, return_map, return_map_3d, stride_trajectory_3d
from slip_gym.slip import dynamics_3d as dyn3
from slip_gym.slip import return_map_3d_codes
from slip_gym.slip.return_map_3d import rotate_z, wrap_angle

P = SlipParams()
#: From an independent integrator (scipy DOP853, rtol = atol = 1e-12), kept with the tests.
GOLDEN = Path(__file__).resolve().parent / "data" / "slip3d_return_map_golden.csv"


def _random_actions(n, seed, psi_max=1.2):
    rng = np.random.default_rng(seed)
    v = rng.uniform(0.0, P.max_apex_speed, n)
    a = rng.uniform(0.6, math.pi / 2, n)
    psi = rng.uniform(-psi_max, psi_max, n)
    return v, a, psi


def test_zero_azimuth_is_the_planar_map():
    v, a, _ = _random_actions(20_000, 1)
    v2, s2 = return_map(v, a, P)
    v3, dth, s3 = return_map_3d(v, a, 0.0, P)
    np.testing.assert_array_equal(s3, s2)
    assert {"ok", "no_touchdown", "backward", "no_flight", "fall"} <= set(np.unique(s2))
    ok = s2 == "ok"
    assert np.max(np.abs(v3[ok] - v2[ok])) <= 1e-12
    assert np.all(dth[ok] == 0.0)
    assert np.all(np.isnan(v3[~ok]) & np.isnan(dth[~ok]))


def test_mirror_symmetry():
    v, a, psi = _random_actions(20_000, 2)
    vp, dp, sp = return_map_3d(v, a, psi, P)
    vm, dm, sm = return_map_3d(v, a, -psi, P)
    np.testing.assert_array_equal(sp, sm)
    ok = sp == "ok"
    assert ok.sum() > 5000
    np.testing.assert_array_equal(vp[ok], vm[ok])  # v' even in psi
    np.testing.assert_array_equal(dp[ok], -dm[ok])  # dtheta odd in psi


def test_energy_and_vertical_angular_momentum_conserved_in_stance():
    rng = np.random.default_rng(4)
    checked = 0
    worst_e = worst_l = 0.0
    for p in (P, SlipParams(mass=60.0, stiffness=15000.0, rest_length=0.9, energy=1400.0)):
        for _ in range(1500):
            v = rng.uniform(0.0, p.max_apex_speed)
            a = rng.uniform(0.6, math.pi / 2)
            psi = rng.uniform(-1.2, 1.2)
            out = dyn3.stride_scalar_3d(v, a, psi, p.mass, p.stiffness, p.rest_length,
                                        p.gravity, p.energy)
            status = out[2]
            if status not in (dyn3.OK, 3, 4):  # ok, no_flight, backward: a lift-off state
                continue
            x, y, z, vx, vy, vz = out[5:11]
            r = math.sqrt(x * x + y * y + z * z)
            assert r == pytest.approx(p.rest_length, abs=1e-12)
            e = 0.5 * p.mass * (vx * vx + vy * vy + vz * vz) + p.mass * p.gravity * z
            lz = p.mass * (x * vy - y * vx)
            lz0 = p.mass * v * p.rest_length * math.cos(a) * math.sin(psi)
            worst_e = max(worst_e, abs(e - p.energy) / p.energy)
            # relative to the momentum scale m v l0 (the energy is relative to E)
            worst_l = max(worst_l, abs(lz - lz0) / (p.mass * max(v, 1e-3) * p.rest_length))
            checked += 1
    assert checked > 1000
    assert worst_e <= 1e-9
    assert worst_l <= 1e-9


def test_trajectory_conserves_energy_and_lz_and_agrees_with_the_map():
    for v, deg, psi_deg in [(5.0, 68.0, 10.0), (4.3, 66.0, -15.0), (3.5, 72.0, 5.0),
                            (4.8, 63.0, 20.0)]:
        a, psi = math.radians(deg), math.radians(psi_deg)
        tr = stride_trajectory_3d(v, a, psi, P, heading=0.3, dt=5e-4)
        v_next, dth, status = return_map_3d(v, a, psi, P)
        assert tr.status == status == "ok"
        assert tr.next_apex_speed == pytest.approx(v_next, abs=1e-9)
        assert tr.heading_change == pytest.approx(dth, abs=1e-9)
        assert np.max(np.abs(tr.energy() - P.energy)) / P.energy <= 1e-9
        lz = tr.angular_momentum_z()
        lz0 = P.mass * v * P.rest_length * math.cos(a) * math.sin(psi)
        assert np.max(np.abs(lz - lz0)) / (P.mass * v * P.rest_length) <= 1e-9
        i_td = np.argmin(np.abs(tr.t - tr.touchdown_time))
        leg = tr.foot - tr.position[i_td]
        np.testing.assert_allclose(
            leg, P.rest_length * np.array([math.cos(a) * math.cos(0.3 + psi),
                                           math.cos(a) * math.sin(0.3 + psi), -math.sin(a)]),
            atol=1e-12)
        assert tr.velocity[-1, 2] == pytest.approx(0.0, abs=1e-9)
        heading_after = math.atan2(tr.velocity[-1, 1], tr.velocity[-1, 0])
        assert wrap_angle(heading_after - 0.3) == pytest.approx(dth, abs=1e-9)
        assert np.all(np.diff(tr.t) > 0)


def test_rotation_invariance_of_the_trajectory():
    a, psi = math.radians(67.0), math.radians(12.0)
    base = stride_trajectory_3d(4.6, a, psi, P, dt=1e-3)
    for theta in (0.4, -2.0, math.pi, 7.5):
        tr = stride_trajectory_3d(4.6, a, psi, P, heading=theta, start=(1.5, -2.0), dt=1e-3)
        np.testing.assert_array_equal(tr.t, base.t)
        expect = rotate_z(base.position, theta) + np.array([1.5, -2.0, 0.0])
        np.testing.assert_allclose(tr.position, expect, atol=1e-12)
        np.testing.assert_allclose(tr.velocity, rotate_z(base.velocity, theta), atol=1e-12)
        assert tr.next_apex_speed == base.next_apex_speed
        assert tr.heading_change == base.heading_change
        np.testing.assert_allclose(tr.energy(), base.energy(), rtol=0, atol=1e-9)


def test_world_frame_reference_at_any_heading():
    """An independent integrator in the world frame, heading theta, foot at theta + psi."""
    m, k, l0, g = P.mass, P.stiffness, P.rest_length, P.gravity

    def f(_t, s):
        r = math.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2)
        acc = k / m * (l0 / r - 1.0)
        return [s[3], s[4], s[5], acc * s[0], acc * s[1], acc * s[2] - g]

    def liftoff(_t, s):
        return math.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2) - l0

    liftoff.terminal = True
    liftoff.direction = 1
    rng = np.random.default_rng(6)
    n = 0
    while n < 10:
        v, a = rng.uniform(3.5, 5.1), rng.uniform(math.radians(62), math.radians(74))
        psi, theta = rng.uniform(-0.35, 0.35), rng.uniform(-math.pi, math.pi)
        v_next, dth, status = return_map_3d(v, a, psi, P)
        if status != "ok":
            continue
        n += 1
        z_td = l0 * math.sin(a)
        vz = -math.sqrt(2 * g * (P.apex_height(v) - z_td))
        rel = [-l0 * math.cos(a) * math.cos(theta + psi), -l0 * math.cos(a) * math.sin(theta + psi),
               z_td]
        s0 = [*rel, v * math.cos(theta), v * math.sin(theta), vz]
        sol = solve_ivp(f, (0, 2), s0, method="DOP853", rtol=1e-12, atol=1e-12, events=liftoff)
        vx, vy = sol.y_events[0][0][3:5]
        assert v_next == pytest.approx(math.hypot(vx, vy), abs=1e-8)
        assert dth == pytest.approx(wrap_angle(math.atan2(vy, vx) - theta), abs=1e-8)


def _golden_rows():
    if not GOLDEN.is_file():
        pytest.fail(f"golden table missing: {GOLDEN}")
    with open(GOLDEN, newline="") as fh:
        return list(csv.DictReader(fh))


def test_golden_table_reproduced():
    rows = _golden_rows()
    assert len(rows) == 300
    assert {"ok", "no_touchdown", "no_flight", "backward"} <= {r["status"] for r in rows}
    worst_v = worst_th = 0.0
    for i, row in enumerate(rows):
        params = SlipParams(
            mass=float(row["mass"]), stiffness=float(row["stiffness"]),
            rest_length=float(row["rest_length"]), gravity=float(row["gravity"]),
            energy=float(row["energy"]),
        )
        v_next, dth, status = return_map_3d(float(row["apex_speed"]),
                                            float(row["touchdown_angle"]),
                                            float(row["azimuth"]), params)
        assert status == row["status"], f"row {i}: {status} vs {row['status']}"
        if status == "ok":
            worst_v = max(worst_v, abs(v_next - float(row["next_apex_speed"])))
            worst_th = max(worst_th, abs(dth - float(row["heading_change"])))
        else:
            assert math.isnan(v_next) and math.isnan(dth)
    assert worst_v <= 1e-9
    assert worst_th <= 1e-9


def test_golden_batch_equals_scalar():
    rows = _golden_rows()
    cols = [np.array([float(r[c]) for r in rows]) for c in ("apex_speed", "touchdown_angle",
                                                            "azimuth")]
    bv, bth, bs = return_map_3d(*cols, P)
    for i in range(len(rows)):
        sv, sth, ss = return_map_3d(float(cols[0][i]), float(cols[1][i]), float(cols[2][i]), P)
        assert ss == bs[i]
        assert (math.isnan(sv) and math.isnan(bv[i])) or (sv == bv[i] and sth == bth[i])


def test_reference_value():
    v_next, dth, status = return_map_3d(5.0, math.radians(68), math.radians(10), P)
    assert status == "ok"
    assert v_next == pytest.approx(5.111955, abs=5e-7)
    assert math.degrees(dth) == pytest.approx(-3.3483, abs=5e-5)


def test_broadcasting_types_and_statuses():
    v, d, s = return_map_3d(5.0, 1.2, 0.1, P)
    assert isinstance(v, float) and isinstance(d, float) and isinstance(s, str)
    v, d, s = return_map_3d(np.linspace(3, 5, 4)[:, None, None], np.radians([62, 68, 74])[:, None],
                            np.radians([-20, 0, 20]), P)
    assert v.shape == d.shape == s.shape == (4, 3, 3)
    v, d, s = return_map_3d([], [], [], P)
    assert v.shape == (0,)
    for psi in (math.pi / 2, -math.pi / 2, 2.0, math.nan, math.inf):
        v, d, s = return_map_3d(5.0, 1.2, psi, P)
        assert s == "invalid_state" and math.isnan(v) and math.isnan(d)
    assert return_map_3d(math.nan, 1.2, 0.1, P)[2] == "invalid_state"
    assert return_map_3d(5.0, 0.0, 0.1, P)[2] == "invalid_state"
    assert return_map_3d(6.0, math.radians(70), 0.1, P)[2] == "no_touchdown"
    assert return_map_3d(2.0, math.radians(42), 0.1, P)[2] == "fall"
    # backward: the lift-off velocity points backwards, |dtheta| > pi/2
    assert return_map_3d(3.0, math.radians(62), 0.0, P)[2] == "backward"
    _v, _d, codes = return_map_3d_codes([5.0, 5.0], 1.2, [0.1, 1.6], P)
    assert codes.dtype == np.int8 and list(codes) == [dyn3.OK, dyn3.INVALID_STATE]
    with pytest.raises(TypeError):
        return_map_3d(5.0, 1.2, 0.1, {"mass": 80})
    with pytest.raises(TypeError):
        return_map_3d(5.0, 1.2, "left", P)


def test_heading_change_stays_within_a_quarter_turn_when_ok():
    v, a, psi = _random_actions(20_000, 8, psi_max=1.5)
    _v, dth, s = return_map_3d(v, a, psi, P)
    ok = s == "ok"
    assert np.all(np.abs(dth[ok]) <= math.pi / 2)
    assert np.all(np.isnan(dth[~ok]))


def test_trajectory_of_failures_ends_early():
    tr = stride_trajectory_3d(6.0, math.radians(80), 0.1, P)
    assert tr.status == "no_touchdown" and len(tr.t) == 1
    tr = stride_trajectory_3d(5.0, 1.2, 1.6, P)
    assert tr.status == "invalid_state" and len(tr.t) == 1
    tr = stride_trajectory_3d(3.0, math.radians(62), 0.0, P)
    assert tr.status == "backward" and math.isnan(tr.next_apex_speed)
    with pytest.raises(ValueError, match="dt"):
        stride_trajectory_3d(5.0, 1.2, 0.1, P, dt=0.0)


def test_wrap_angle():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    np.testing.assert_allclose(wrap_angle(np.array([3 * math.pi / 2, -3 * math.pi / 2, 0.2])),
                               [-math.pi / 2, math.pi / 2, 0.2])
