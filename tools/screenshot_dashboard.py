"""Screenshot a results folder's TensorBoard dashboard with headless Chromium, as a
user opening ``slip-gym dashboard RESULTS`` sees it.

    python tools/screenshot_dashboard.py results/compare docs/img/dashboard.png

Starts ``slip-gym dashboard``'s TensorBoard on the results folder itself (every run, no
selection) on a free localhost port, waits until every run is served, then lets
Debian's ``chromium`` render the page (default: the one TensorBoard opens on; its charts
drawn as SVG, since headless Chromium has no WebGL).
"""

from __future__ import annotations

import argparse
import json
import shutil
import socket
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

from slip_gym.compare.tensorboard_log import logdir_of, tensorboard_command


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="results folder of slip-gym compare")
    parser.add_argument("out", type=Path, help="PNG to write")
    parser.add_argument("--page", default="",
                        help="TensorBoard dashboard to show, e.g. scalars, custom_scalars, "
                        "hparams (default: none given, the page TensorBoard opens on)")
    parser.add_argument("--size", default="1400,1000", help="window W,H (default 1400,1000)")
    parser.add_argument("--wait-ms", type=int, default=20000,
                        help="virtual time Chromium gives the page to load (default 20000)")
    args = parser.parse_args()
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("needs Debian's chromium: apt-get install chromium")
    port = _free_port()
    runs = {run.name for run in logdir_of(args.results).iterdir() if run.is_dir()}
    tb = subprocess.Popen(tensorboard_command(args.results, port, "127.0.0.1"),
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            try:
                url = f"http://127.0.0.1:{port}/data/plugin/scalars/tags"
                with urllib.request.urlopen(url, timeout=5) as r:
                    if set(json.loads(r.read())) >= runs:
                        break
            except OSError:
                pass
            time.sleep(1)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory() as profile:
            subprocess.run([
                chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
                f"--window-size={args.size}", f"--virtual-time-budget={args.wait_ms}",
                f"--screenshot={args.out.resolve()}",
                # forceSVG: TensorBoard's SVG line charts (headless Chromium draws no WebGL)
                f"http://127.0.0.1:{port}/?forceSVG=true" + (f"#{args.page}" if args.page else ""),
            ], check=True, timeout=180, capture_output=True)
        print(f"wrote {args.out}")
    finally:
        tb.terminate()
        tb.wait(timeout=20)


if __name__ == "__main__":
    main()
