"""The template-to-robot gap of a robot comparison (``gap_median`` in summary.csv)."""

import math

import numpy as np
import pytest

from slip_gym.compare.metrics import template_gap


def _record(next_speed, prediction, status):
    return {"next_apex_speed": np.array(next_speed, dtype=float),
            "slip_prediction": np.array(prediction, dtype=float),
            "status": np.array(status, dtype="U16")}


def test_gap_is_the_median_absolute_difference_of_the_successful_predicted_strides():
    """|v' - v'_slip| over the strides that succeeded and that the template predicts:
    a fall and a NaN prediction are left out; signs do not cancel; every training and
    evaluation seed is pooled."""
    a = _record([1.0, 1.2, 0.9, 5.0], [1.1, 1.0, 0.9, 1.0], ["ok", "ok", "ok", "fall"])
    b = _record([1.05, 0.7], [1.0, math.nan], ["ok", "ok"])
    out = template_gap([[a], [b]])
    # |gaps|: 0.1, 0.2, 0.0, 0.05 -> median 0.075
    assert out["gap_strides"] == 4
    assert out["gap_median"] == pytest.approx(0.075)
    assert template_gap([[_record([1.0], [0.8], ["fall"])]])["gap_strides"] == 0
    assert math.isnan(template_gap([[_record([1.0], [0.8], ["fall"])]])["gap_median"])


def test_gap_refuses_template_records():
    rec = {"next_apex_speed": np.ones(2), "status": np.array(["ok", "ok"])}
    with pytest.raises(ValueError, match="slip_prediction"):
        template_gap([[rec]])


@pytest.mark.slow
def test_a_robot_comparison_reports_the_gap_of_its_records(tmp_path):
    """On HumanoidRun-v2 the records carry the env's ``slip_prediction`` and summary.csv
    the gap computed from them; a template comparison has neither."""
    import csv

    from slip_gym.compare import AgentSpec, CompareConfig, run_compare
    from slip_gym.compare.runner import ROBOT_COLUMNS, SUMMARY_COLUMNS

    cfg = CompareConfig(name="robot", env_id="slip_gym/HumanoidRun-v2", params="g1_v2",
                        agents=(AgentSpec("deadbeat", "deadbeat"),), seeds=1, episodes=1,
                        strides=3, target_hold=3, target_band=(0.9, 1.1),
                        start_speed_range=(0.95, 1.05), settle_tolerance=0.1,
                        backend="serial", workers=1, artifacts=str(tmp_path / "artifacts"),
                        latency_queries=50, bootstrap_reps=50, tensorboard=False)
    assert cfg.on_robot
    result = run_compare(cfg, tmp_path / "out", progress=False)
    rec = result.records[("deadbeat", "nominal")][0][0]
    ok = rec["status"] == "ok"
    assert ok.sum() >= 1 and np.isfinite(rec["slip_prediction"][ok]).all()
    expected = float(np.median(np.abs(rec["next_apex_speed"] - rec["slip_prediction"])[ok]))
    with open(result.out / "summary.csv") as fh:
        row = next(csv.DictReader(fh))
    assert tuple(row) == SUMMARY_COLUMNS + ROBOT_COLUMNS
    assert float(row["gap_median"]) == pytest.approx(expected) and 0 < expected < 0.5
    assert "Template-to-robot gap" in (result.out / "summary.md").read_text()
    assert not CompareConfig(agents=(AgentSpec("deadbeat", "deadbeat"),)).on_robot
