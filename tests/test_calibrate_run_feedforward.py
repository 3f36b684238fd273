"""tools/calibrate_run_feedforward.py refuses bad counts before it runs anything."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parent.parent / "tools" / "calibrate_run_feedforward.py"


@pytest.mark.parametrize("args, message", [
    (["--workers", "0"], "--workers must be >= 1, got 0"),
    (["--strides", "0"], "--strides must be >= 1, got 0"),
    (["--skip", "-1"], "--skip must be >= 0, got -1"),
    (["--degree", "-1"], "--degree must be >= 0, got -1"),
    (["--template-strides", "0"], "--template-strides must be >= 1, got 0"),
    (["--skip", "36"], "--skip (36) must be below --strides (36)"),
    (["--degree", "6"], "--degree 6 needs more than 6 speeds"),
])
def test_bad_counts_are_refused_naming_the_value(args, message):
    out = subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2
    assert message in out.stderr
