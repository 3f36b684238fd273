"""`slip-gym dashboard` serves every run and eval/ tag (TensorBoard's data endpoints)."""

import json
import socket
import subprocess
import time
import urllib.request

import pytest

from slip_gym.commands.dashboard import tensorboard_command
from slip_gym.compare import AgentSpec, CompareConfig, run_compare


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str):
    with urllib.request.urlopen(url, timeout=5) as r:
        return json.loads(r.read())


@pytest.mark.slow
def test_dashboard_serves_every_run_and_tag(tmp_path):
    cfg = CompareConfig(
        name="tiny", agents=(AgentSpec("deadbeat", "deadbeat"), AgentSpec("raibert", "raibert")),
        seeds=2, episodes=2, strides=8, backend="serial", workers=1,
        artifacts=str(tmp_path / "artifacts"), latency_queries=50, bootstrap_reps=100,
    )
    result = run_compare(cfg, tmp_path / "out", progress=False)
    expected_runs = {p.name for p in (result.out / "tensorboard").iterdir()}
    port = _free_port()
    proc = subprocess.Popen(tensorboard_command(result.out, port, "127.0.0.1"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        base = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 90
        tags = {}
        while time.monotonic() < deadline:
            try:
                tags = _get(f"{base}/data/plugin/scalars/tags")
                if set(tags) >= expected_runs:
                    break
            except OSError:
                pass
            time.sleep(1.0)
        assert set(tags) == expected_runs
        for run in expected_runs:
            for tag in ("eval/tracking_error", "eval/apex_speed", "eval/episode_error"):
                assert tag in tags[run], (run, tag)
        assert set(_get(f"{base}/data/runs")) == expected_runs
        layout = _get(f"{base}/data/plugin/custom_scalars/layout")
        assert "category" in layout
    finally:
        proc.terminate()
        proc.wait(timeout=20)


@pytest.mark.slow
def test_term_signal_stops_the_server(tmp_path):
    """`kill -TERM` on `slip-gym dashboard` stops TensorBoard: nothing keeps the port."""
    import os
    import signal
    import sys

    (tmp_path / "tensorboard").mkdir()
    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "slip_gym.cli", "dashboard", str(tmp_path),
                             "--port", str(port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            try:
                _get(f"http://127.0.0.1:{port}/data/runs")
                break
            except OSError:
                time.sleep(1.0)
        else:
            pytest.fail("TensorBoard did not start")
        os.kill(proc.pid, signal.SIGTERM)
        proc.wait(timeout=30)
        time.sleep(1.0)
        with pytest.raises(OSError):
            _get(f"http://127.0.0.1:{port}/data/runs")
    finally:
        if proc.poll() is None:
            proc.kill()
