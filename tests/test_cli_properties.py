"""Any value of a numeric command-line option or of a compare config field gives a
result or a one-line error naming the option or field: never a traceback, never more
than 2 GB of memory.

The properties run in one child process whose address space is capped at what it
holds after its imports plus 2 GiB (``RLIMIT_AS``): a value that made a command
allocate more would fail there with a ``MemoryError``, and fail this test. Commands
whose valid values are cheap run for real (``evaluate``, ``train raibert``,
``generate-data``, with small valid values drawn often); for the others (``compare``,
``run-humanoid``, ``plot``, ``dashboard``, and ``evaluate --episodes``, whose episodes
need stable-baselines3) the property covers what they check before
any work: the argument types and, for ``compare``, the config with its overrides.
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys
from pathlib import Path

#: Headroom over the child's address space after its imports [bytes].
HEADROOM = 2 * 1024**3


def test_numeric_options_and_compare_fields(tmp_path):
    proc = subprocess.run([sys.executable, __file__, str(tmp_path)], capture_output=True,
                          text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, (proc.stdout[-3000:], proc.stderr[-6000:])
    assert "properties held" in proc.stdout


# -- the child ---------------------------------------------------------------------------


def _cap_memory() -> None:
    import resource

    with open("/proc/self/status") as fh:
        size = next(int(line.split()[1]) * 1024 for line in fh if line.startswith("VmSize:"))
    resource.setrlimit(resource.RLIMIT_AS, (size + HEADROOM, size + HEADROOM))


def _names(option: str) -> tuple[str, ...]:
    """How a message may name ``option``: ``--n-pairs`` or ``n_pairs``."""
    return option, option.lstrip("-").replace("-", "_")


def _one_line_naming(text: str, option: str) -> None:
    assert "Traceback" not in text, text
    lines = [line for line in text.strip().splitlines() if line.strip()]
    error = [line for line in lines if ": error: " in line]
    assert len(error) == 1 and error[0] == lines[-1], text  # usage lines may precede it
    assert any(name in error[0] for name in _names(option)), (option, text)


def _child(tmp: Path) -> None:
    import yaml
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from slip_gym import agents
    from slip_gym.cli import build_parser, main
    from slip_gym.commands.compare import config_from_args
    from slip_gym.compare.config import load_compare_config

    agent_dir = tmp / "agent"
    agents.make("raibert").save(agent_dir)
    tiny = tmp / "tiny.yaml"
    tiny.write_text("agents: {deadbeat: {}}\nseeds: 1\nepisodes: 1\nstrides: 2\n"
                    "backend: serial\n")
    small = tmp / "dataset.yaml"
    small.write_text("chunk: 512\nworkers: 1\n")  # a few samples need no 65536-stride chunk
    _cap_memory()

    integers = st.one_of(
        st.integers(0, 6).map(str),  # small valid values: the command runs
        st.integers(-10**40, 10**40).map(str),
        st.floats().map(repr),
        st.text(max_size=6),
        st.sampled_from(["", "-1", "0", "1e9", "1_000", "0x10", " 3", "--", "-x", "10**9",
                         str(2**64), str(10**6 + 1), str(10**9 + 1)]),
    )
    floats = st.one_of(st.floats().map(repr), integers,
                       st.floats(0.5, 8.0).map(repr))
    out = str(tmp / "out")
    runs = {  # option -> argv around the value; these commands run for real
        "--n-pairs": ["evaluate", str(agent_dir), "--episodes", "0", "--n-pairs"],
        "--seed": ["evaluate", str(agent_dir), "--n-pairs", "5", "--episodes", "0", "--seed"],
        "--eval-pairs": ["train", "raibert", "--out", out, "--force", "--quiet",
                         "--eval-pairs"],
        "--total-steps": ["train", "raibert", "--out", out, "--force", "--quiet",
                          "--eval-pairs", "5", "--total-steps"],
        "--n-valid": ["generate-data", "--out", out + ".npz", "--force", "--quiet",
                      "--config", str(small), "--n-valid"],
        "--seed ": ["generate-data", "--out", out + ".npz", "--config", str(small),
                    "--force", "--quiet", "--n-valid", "5", "--seed"],
    }
    parsed = {  # option -> argv around the value; checked as far as before any work
        "--episodes": ["evaluate", str(agent_dir), "--episodes"],
        "--seeds": ["compare", "--config", str(tiny), "--seeds"],
        "--train-seeds": ["compare", "--config", str(tiny), "--train-seeds"],
        "--episodes ": ["compare", "--config", str(tiny), "--episodes"],
        "--workers": ["compare", "--config", str(tiny), "--workers"],
        "--hold": ["run-humanoid", "--mode", "run", "--hold"],
        "--seconds": ["run-humanoid", "--seconds"],
        "--push": ["run-humanoid", "--push"],
        "--targets": ["run-humanoid", "--mode", "run", "--targets"],
        "--angles": ["plot", "return-map", "--angles"],
        "--speed-range": ["plot", "return-map", "--speed-range", "3.0"],
        "--speeds": ["plot", "return-map-3d", "--speeds"],
        "--angle": ["plot", "return-map-3d", "--angle"],
        "--apex-speed": ["plot", "return-map-3d", "--apex-speed"],
        "--port": ["dashboard", str(tmp), "--port"],
    }
    def fast(n: int):
        return settings(max_examples=n, deadline=None, database=None,
                        suppress_health_check=list(HealthCheck))

    @fast(60)
    @given(st.sampled_from(sorted(runs)), integers)
    def cli_runs(option, value):
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            try:
                code = main([*runs[option], value])
            except SystemExit as exit_:  # argparse: usage and one error line
                code = exit_.code
        assert code in (0, 2), (option, value, code, err.getvalue())
        if code == 2:
            _one_line_naming(err.getvalue(), option.strip())

    @fast(120)
    @given(st.sampled_from(sorted(parsed)), st.one_of(integers, floats))
    def cli_checks(option, value):
        argv = [*parsed[option], value]
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            try:
                args = build_parser().parse_args(argv)
            except SystemExit as exit_:
                assert exit_.code == 2
                _one_line_naming(err.getvalue(), option.strip())
                return
        if argv[0] == "compare":
            try:
                config_from_args(args).check_targets_reachable()
            except (ValueError, TypeError) as error:  # what main prints as one line
                _one_line_naming(f"slip-gym compare: error: {error}", option.strip())

    fields = ["seeds", "train_seeds", "seed_base", "episodes", "strides", "target_hold",
              "target_band", "start_speed_range", "target_heading_band_deg",
              "settle_tolerance", "latency_queries", "bootstrap_reps", "workers",
              "scale", "obs_noise_std"]
    scalars = st.one_of(st.integers(0, 60), st.integers(-10**30, 10**30), st.floats(),
                        st.floats(0.01, 10.0), st.text(max_size=5), st.booleans(), st.none())
    yaml_values = st.one_of(scalars, st.lists(scalars, max_size=3),
                            st.lists(st.floats(0.5, 9.0), min_size=2, max_size=2),
                            st.dictionaries(st.text(max_size=3), scalars, max_size=2))

    @fast(200)
    @given(st.sampled_from(fields), yaml_values)
    def compare_fields(field, value):
        data: dict = {"agents": {"deadbeat": {}}}
        if field in ("scale", "obs_noise_std"):
            data["variants"] = [{"name": "nominal",
                                 field: {"stiffness": value} if field == "scale" else value}]
        else:
            data[field] = value
        path = tmp / "fields.yaml"
        path.write_text(yaml.safe_dump(data))
        try:
            load_compare_config(path).check_targets_reachable()
        except (ValueError, TypeError) as error:
            _one_line_naming(f"slip-gym compare: error: {error}", field)

    import time

    for prop in (cli_runs, cli_checks, compare_fields):
        t0 = time.perf_counter()
        prop()
        print(f"{prop.__name__}: {time.perf_counter() - t0:.1f} s")
    print("properties held")


if __name__ == "__main__":
    _child(Path(sys.argv[1]))
