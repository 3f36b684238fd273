"""Steering gain, heading multiplier and reachable set of the spatial map; the figures."""

import math

import numpy as np
import pytest

from slip_gym import SlipParams, return_map_3d
from slip_gym.slip.analysis_3d import heading_multiplier, reachable_set_3d, steering_gain

P = SlipParams()
A68 = math.radians(68)


def test_steering_gain_values_and_sign():
    assert steering_gain(5.0, A68, P) == pytest.approx(-0.35, abs=0.01)
    assert steering_gain(4.0, A68, P) == pytest.approx(-1.46, abs=0.01)
    # the gain is the slope of the map: a small azimuth turns by about G psi
    _v, dth, _s = return_map_3d(4.5, A68, 1e-3, P)
    assert dth == pytest.approx(steering_gain(4.5, A68, P) * 1e-3, rel=1e-4)


@pytest.mark.parametrize("speed", [3.8, 4.5, 5.0])
def test_heading_multiplier_neutral_and_world_fixed(speed):
    assert heading_multiplier(speed, A68, P) == pytest.approx(1.0, abs=1e-9)
    mu = heading_multiplier(speed, A68, P, world_fixed=True)
    assert mu == pytest.approx(1.0 - steering_gain(speed, A68, P), rel=1e-5)
    assert mu > 1.0
    assert math.isnan(heading_multiplier(6.0, math.radians(80), P))


def test_reachable_set_matches_the_map():
    rs = reachable_set_3d(4.5, P, math.radians(62), math.radians(74), math.radians(20), 7, 5)
    assert rs.next_apex_speed.shape == (7, 5)
    v1, d1, s1 = return_map_3d(4.5, rs.angle, rs.azimuth, P)
    np.testing.assert_array_equal(rs.next_apex_speed, v1)
    np.testing.assert_array_equal(rs.heading_change, d1)
    assert np.all(s1 == "ok") and np.all(rs.status == 0)
    # mirror image: the set is symmetric in the heading change
    np.testing.assert_array_equal(rs.heading_change[:, ::-1], -rs.heading_change)
    with pytest.raises(ValueError, match="n_angle"):
        reachable_set_3d(4.5, P, 1.1, 1.2, 0.3, 1, 5)


def test_plot_return_map_3d_command(tmp_path):
    from slip_gym.cli import main

    assert main(["plot", "return-map-3d", "--out", str(tmp_path)]) == 0
    for name in ("steering.png", "reachable_set_3d.png", "heading_multiplier.png"):
        assert (tmp_path / name).stat().st_size > 10_000
