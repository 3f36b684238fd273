"""Property tests: any float input gives a status, never an exception."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from slip_gym import SlipParams, return_map

P = SlipParams()
anything = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)


def _valid_input(v: float, a: float) -> bool:
    return (
        math.isfinite(v) and math.isfinite(a) and 0.0 <= v and 0.5 * P.mass * v * v <= P.energy
        and 0.0 < a <= math.pi / 2
    )


@settings(max_examples=400, deadline=None)
@given(anything, anything)
def test_scalar_never_raises_and_invalid_never_ok(v, a):
    v_next, status = return_map(v, a, P)
    assert status in {"ok", "no_touchdown", "fall", "no_flight", "backward", "invalid_state"}
    if not _valid_input(v, a):
        assert status == "invalid_state"
        assert math.isnan(v_next)
    if status == "ok":
        assert math.isfinite(v_next) and 0.0 <= v_next <= P.max_apex_speed * (1 + 1e-9)
    else:
        assert math.isnan(v_next)


@settings(max_examples=100, deadline=None)
@given(st.lists(anything, min_size=1, max_size=20), st.lists(anything, min_size=1, max_size=20))
def test_batch_never_raises(vs, angles):
    v = np.array(vs)[:, None]
    a = np.array(angles)[None, :]
    _v_next, status = return_map(v, a, P)
    assert status.shape == (len(vs), len(angles))
    for i, vi in enumerate(vs):
        for j, aj in enumerate(angles):
            if not _valid_input(vi, aj):
                assert status[i, j] == "invalid_state"


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, P.max_apex_speed), st.floats(0.01, math.pi / 2))
def test_valid_input_is_never_invalid(v, a):
    _, status = return_map(v, a, P)
    assert status != "invalid_state"
