"""The return map reproduces the golden table (DOP853, rtol = atol = 1e-12)."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from slip_gym import SlipParams, return_map

#: From an independent integrator (scipy DOP853, rtol = atol = 1e-12), kept with the tests.
GOLDEN = Path(__file__).resolve().parent / "data" / "slip_return_map_golden.csv"

#: Rows whose inputs lie within 1e-6 of a failure boundary, where the outcome may
#: legitimately differ. With the current integrator every row agrees, so none is listed.
BOUNDARY_ROWS: frozenset[int] = frozenset()


def _rows():
    if not GOLDEN.is_file():
        pytest.fail(f"golden table missing: {GOLDEN}")
    with open(GOLDEN, newline="") as fh:
        return list(csv.DictReader(fh))


def test_golden_rows_reproduced():
    rows = _rows()
    assert len(rows) == 300
    statuses = {r["status"] for r in rows}
    assert {"ok", "no_touchdown", "no_flight", "backward"} <= statuses
    worst = 0.0
    mismatched = []
    for i, row in enumerate(rows):
        params = SlipParams(
            mass=float(row["mass"]), stiffness=float(row["stiffness"]),
            rest_length=float(row["rest_length"]), gravity=float(row["gravity"]),
            energy=float(row["energy"]),
        )
        v_next, status = return_map(float(row["apex_speed"]), float(row["touchdown_angle"]), params)
        if status != row["status"]:
            mismatched.append(i)
            continue
        if status == "ok":
            err = abs(v_next - float(row["next_apex_speed"]))
            worst = max(worst, err)
            assert err <= 1e-7, f"row {i}: {v_next} vs {row['next_apex_speed']}"
        else:
            assert math.isnan(v_next)
    assert set(mismatched) <= BOUNDARY_ROWS, f"status differs on rows {mismatched}"
    assert worst < 1e-7


def test_golden_batch_equals_scalar():
    rows = _rows()
    p = SlipParams(energy=float(rows[0]["energy"]))
    v = np.array([float(r["apex_speed"]) for r in rows])
    a = np.array([float(r["touchdown_angle"]) for r in rows])
    batch_v, batch_s = return_map(v, a, p)
    for i in range(len(rows)):
        sv, ss = return_map(float(v[i]), float(a[i]), p)
        assert ss == batch_s[i]
        assert (math.isnan(sv) and math.isnan(batch_v[i])) or sv == batch_v[i]
