"""The comparison runner: build or load every agent, evaluate all of them on the same
episodes, write the results folder.

Results folder::

    summary.csv     deterministic metrics per (agent, variant): same config -> same bytes
    timing.csv      wall-clock figures (query latency, build time): machine-dependent
    summary.md      both tables, readable
    config.yaml     the resolved config
    versions.json   package versions, git revision, machine
    plots/          PNG figures
    records/        per-stride records, one .npz per (agent, variant)
    tensorboard/    one run per (agent, variant, seed)
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import platform
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from slip_gym.compare.config import AgentSpec, CompareConfig
from slip_gym.compare.evaluate import EvalJob, measure_latency, run_eval_job
from slip_gym.compare.executor import make_executor
from slip_gym.compare.metrics import agent_metrics, steering_metrics
from slip_gym.io import atomic_path, atomic_write_text, check_output_dir, staged_dir

__all__ = ["RESULTS_MARKER", "STEERING_COLUMNS", "SUMMARY_COLUMNS", "BuildJob", "CompareResult",
           "run_build_job", "run_compare"]

SUMMARY_COLUMNS = (
    "agent", "variant", "strides", "failures", "failures_per_100", "failures_per_100_ci_low",
    "failures_per_100_ci_high", "error_median", "error_p95", "error_iqm", "error_iqm_ci_low",
    "error_iqm_ci_high", "settle_strides_median", "settled_fraction", "stored_numbers",
    "train_samples",
)
#: Extra columns of a steering comparison (``SlipReturnMap3D-v0``).
STEERING_COLUMNS = ("speed_error_median", "speed_error_p95", "heading_error_median_deg",
                    "heading_error_p95_deg")
TIMING_COLUMNS = ("agent", "latency_median_us", "latency_p99_us", "build_seconds",
                  "train_seconds", "cached")


@dataclass(frozen=True)
class BuildJob:
    spec: AgentSpec
    params_name: str
    config: dict[str, Any]
    directory: str


def _resolved_agent_config(spec: AgentSpec, params_name: str) -> dict[str, Any]:
    """The agent's config: the SLIP set's bounds, then its YAML, then inline overrides."""
    from slip_gym.agents import STEERING_AGENTS, load_agent_config
    from slip_gym.config import CONFIG_DIR, load_slip_config

    slip = load_slip_config(params_name)
    cfg: dict[str, Any] = {
        "angle_min_deg": math.degrees(slip.angle_min),
        "angle_max_deg": math.degrees(slip.angle_max),
        "speed_min": slip.speed_min,
        "speed_max": slip.speed_max,
    }
    if spec.kind in STEERING_AGENTS:
        cfg["azimuth_max_deg"] = math.degrees(slip.azimuth_max)
    if spec.config is not None:
        cfg.update(load_agent_config(spec.kind, spec.config))
    elif (CONFIG_DIR / "agents" / f"{spec.kind}.yaml").is_file():
        cfg.update(load_agent_config(spec.kind))
    cfg.update(spec.overrides)
    return cfg


def _artifact_dir(root: Path, spec: AgentSpec, params_name: str, cfg: dict[str, Any]) -> Path:
    import slip_gym
    from slip_gym.config import load_slip_config

    key = json.dumps({"kind": spec.kind, "params": load_slip_config(params_name).params.as_dict(),
                      "config": cfg, "version": slip_gym.__version__},
                     sort_keys=True, default=str)
    digest = hashlib.sha256(key.encode()).hexdigest()[:12]
    return root / f"{spec.name}-{params_name}-{digest}"


def run_build_job(job: BuildJob) -> dict[str, Any]:
    """Load the cached agent in ``job.directory``, or build/train and save it there."""
    from slip_gym import agents
    from slip_gym.config import load_slip_config

    params = load_slip_config(job.params_name).params
    directory = Path(job.directory)
    if job.spec.directory is not None:
        agent = agents.load(directory, params=params)  # a saved agent: fail, never rebuild
        if agent.kind != job.spec.kind:
            raise ValueError(f"agents.{job.spec.name}: {directory} holds a {agent.kind} "
                             f"agent, the config says kind {job.spec.kind!r}")
        return {"name": job.spec.name, "cached": True, "build_seconds": 0.0}
    if (directory / agents.base.METADATA_FILE).is_file():
        try:
            agents.load(directory, params=params)
            return {"name": job.spec.name, "cached": True, "build_seconds": 0.0}
        except (ValueError, FileNotFoundError, RuntimeError, KeyError):
            shutil.rmtree(directory)
    t0 = time.perf_counter()
    agent = agents.make(job.spec.kind, params=params, **job.config)
    training = directory.with_name(directory.name + ".training")
    if job.spec.kind in ("inverse_net", "inverse_net_3d"):
        agent.train(log_dir=training / "tensorboard", progress=False)
    elif job.spec.kind in ("ppo", "ppo_3d"):
        agent.train(out_dir=training, progress=False)
    agent.save(directory, force=True)  # the cache folder's name is ours (its config hash)
    return {"name": job.spec.name, "cached": False, "build_seconds": time.perf_counter() - t0}


def _agent_facts(directory: Path) -> dict[str, Any]:
    """Stored numbers, training samples and time of a saved agent."""
    from slip_gym import agents

    agent = agents.load(directory)
    return {"stored_numbers": agent.stored_numbers, **agent.training_facts()}


@dataclass
class CompareResult:
    out: Path
    summary: list[dict[str, Any]]
    timing: list[dict[str, Any]]
    records: dict[tuple[str, str], list[dict[str, np.ndarray]]]


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def _csv_text(rows: list[dict[str, Any]], columns: tuple[str, ...]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in columns])
    return buf.getvalue()


def _versions() -> dict[str, Any]:
    from importlib import metadata

    pkgs = {}
    for name in ("slip-gym", "numpy", "scipy", "numba", "gymnasium", "stable-baselines3",
                 "torch", "mujoco", "placo", "tensorboard"):
        try:
            pkgs[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pkgs[name] = None
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=10).stdout.strip()
        dirty = bool(subprocess.run(["git", "status", "--porcelain"], capture_output=True,
                                    text=True, cwd=Path(__file__).resolve().parent,
                                    timeout=10).stdout.strip())
    except (OSError, subprocess.SubprocessError):
        rev, dirty = None, None
    return {"packages": pkgs, "git_revision": rev or None, "git_dirty": dirty,
            "python": platform.python_version(), "machine": platform.machine(),
            "cpus": os.cpu_count()}


def _markdown(config: CompareConfig, summary: list[dict], timing: list[dict]) -> str:
    def pct(x: Any) -> str:
        return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.3g}"

    lines = [f"# Comparison `{config.name}` on `{config.env_id}`", "",
             f"{config.seeds} seeds x {config.episodes} episodes x {config.strides} strides "
             f"per agent and variant; targets in {list(config.target_band)} m/s"
             + (f" and {list(config.target_heading_band_deg)} deg of turn per stride"
                if config.steering else "")
             + f" held {config.target_hold} strides. Errors in % of the target; IQM with a 95 % "
             "stratified-bootstrap CI over seeds (failed and forfeited strides count 100 %).",
             "",
             "| agent | variant | median err % | p95 err % | IQM err % [95 % CI] | "
             "failures /100 strides [CI] | settle strides (median) | settled | stored numbers |",
             "| --- | --- | ---: | ---: | --- | --- | ---: | ---: | ---: |"]
    for r in summary:
        lines.append(
            f"| {r['agent']} | {r['variant']} | {pct(r['error_median'])} | {pct(r['error_p95'])} "
            f"| {pct(r['error_iqm'])} [{pct(r['error_iqm_ci_low'])}, {pct(r['error_iqm_ci_high'])}]"
            f" | {r['failures_per_100']:.3g} [{r['failures_per_100_ci_low']:.3g}, "
            f"{r['failures_per_100_ci_high']:.3g}] | {r['settle_strides_median']:.3g} "
            f"| {100 * r['settled_fraction']:.0f} % | {r['stored_numbers']} |")
    if config.steering:
        lines += ["", "Steering: the error above is the velocity-vector error "
                  "|v'_h - v*_h| / v*; speed and heading errors apart (successful strides):",
                  "", "| agent | variant | speed err median % | speed err p95 % | "
                  "heading err median [deg] | heading err p95 [deg] |",
                  "| --- | --- | ---: | ---: | ---: | ---: |"]
        for r in summary:
            lines.append(f"| {r['agent']} | {r['variant']} | {pct(r['speed_error_median'])} | "
                         f"{pct(r['speed_error_p95'])} | {r['heading_error_median_deg']:.3g} | "
                         f"{r['heading_error_p95_deg']:.3g} |")
    lines += ["", "| agent | latency median [us] | latency p99 [us] | build [s] | cached |",
              "| --- | ---: | ---: | ---: | --- |"]
    for t in timing:
        lines.append(f"| {t['agent']} | {t['latency_median_us']:.3g} | {t['latency_p99_us']:.3g}"
                     f" | {t['build_seconds']:.3g} | {t['cached']} |")
    return "\n".join(lines) + "\n"


#: A file every results folder holds: a folder with it is an earlier comparison's.
RESULTS_MARKER = "summary.csv"


def run_compare(config: CompareConfig, out: str | Path, progress: bool = True,
                force: bool = False) -> CompareResult:
    """Run the whole comparison and write the results folder ``out``.

    ``out`` must be absent, empty or an earlier results folder (it is replaced as a
    whole); any other folder or file raises
    :class:`~slip_gym.io.OutputNotOursError` unless ``force``. The results are written
    into a temporary sibling and moved onto ``out`` at the end, so ``out`` always holds
    one complete run: nothing of an older run stays, two runs into one folder never mix
    (the last to finish wins) and a failed run leaves the old results as they were.
    """
    out = Path(out)
    config.check_targets_reachable()
    check_output_dir(out, (RESULTS_MARKER,), (), force, "results folder")
    if force and out.exists() and not out.is_dir():
        out.unlink()
    with staged_dir(out) as tmp:
        result = _run_compare(config, tmp, progress)
    result.out = out
    return result


def _run_compare(config: CompareConfig, out: Path, progress: bool) -> CompareResult:
    from tqdm.auto import tqdm

    from slip_gym.compare import plots
    from slip_gym.compare.tensorboard_log import write_runs

    artifacts = Path(config.artifacts)
    t_start = time.perf_counter()

    builds = []
    for spec in config.agents:
        if spec.directory is not None:
            builds.append(BuildJob(spec, config.params, {}, spec.directory))
            continue
        cfg = _resolved_agent_config(spec, config.params)
        builds.append(BuildJob(spec, config.params, cfg,
                               str(_artifact_dir(artifacts, spec, config.params, cfg))))
    with make_executor(config.backend, config.workers, config.ray_address) as ex:
        with tqdm(total=len(builds), desc="build agents", disable=not progress) as bar:
            built = ex.map(run_build_job, builds, progress=bar.update)
        jobs = [EvalJob(b.spec.name, b.directory, variant, s, config)
                for b in builds for variant in config.variants for s in range(config.seeds)]
        with tqdm(total=len(jobs), desc="evaluate", disable=not progress) as bar:
            results = ex.map(run_eval_job, jobs, progress=bar.update)

    records: dict[tuple[str, str], list[dict[str, np.ndarray]]] = {}
    for job, rec in zip(jobs, results, strict=True):
        records.setdefault((job.agent_name, job.variant.name), []).append(rec)

    from slip_gym import agents

    summary, timing, metrics = [], [], {}
    latency: dict[str, np.ndarray] = {}
    for b, info in zip(builds, built, strict=True):
        facts = _agent_facts(Path(b.directory))
        lat = measure_latency(agents.load(b.directory), config)
        latency[b.spec.name] = lat
        timing.append({"agent": b.spec.name, "latency_median_us": float(np.median(lat) * 1e6),
                       "latency_p99_us": float(np.percentile(lat, 99) * 1e6),
                       "build_seconds": info["build_seconds"],
                       "train_seconds": facts["train_seconds"], "cached": info["cached"]})
        for variant in config.variants:
            key = (b.spec.name, variant.name)
            m = agent_metrics(records[key], config.episodes, config.strides,
                              config.settle_tolerance, config.bootstrap_reps)
            if config.steering:
                m = {**m, **steering_metrics(records[key])}
            metrics[key] = m
            summary.append({"agent": b.spec.name, "variant": variant.name, **m,
                            "stored_numbers": facts["stored_numbers"],
                            "train_samples": facts["train_samples"]})

    columns = SUMMARY_COLUMNS + (STEERING_COLUMNS if config.steering else ())
    atomic_write_text(out / "summary.csv", _csv_text(summary, columns))
    atomic_write_text(out / "timing.csv", _csv_text(timing, TIMING_COLUMNS))
    atomic_write_text(out / "config.yaml", yaml.safe_dump(config.as_dict(), sort_keys=False))
    atomic_write_text(out / "versions.json", json.dumps(_versions(), indent=2))
    (out / "records").mkdir(exist_ok=True)
    for (agent, variant), per_seed in records.items():
        flat = {f"seed{s:02d}_{k}": v for s, rec in enumerate(per_seed) for k, v in rec.items()}
        with atomic_path(out / "records" / f"{agent}__{variant}.npz") as tmp:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **flat)

    nominal = config.variants[0].name
    plot_dir = out / "plots"
    images = {
        "error_cdf": plots.plot_error_cdf(
            {a: np.concatenate([r["tracking_error"] for r in records[(a, nominal)]])
             for a in latency}, plot_dir / "error_cdf.png"),
        "speed_tracking": plots.plot_tracking(
            {a: _first_episode(records[(a, nominal)][0]) for a in latency},
            plot_dir / "speed_tracking.png", title=f"seed 0, episode 0 ({nominal})"),
        "latency": plots.plot_latency(latency, plot_dir / "latency.png"),
        "accuracy_vs_stored_numbers": plots.plot_stored_numbers(
            [r for r in summary if r["variant"] == nominal],
            plot_dir / "accuracy_vs_stored_numbers.png"),
    }
    if config.steering:
        first = {a: _first_episode(records[(a, nominal)][0]) for a in latency}
        images["paths"] = plots.plot_paths(first, plot_dir / "paths.png",
                                           title=f"seed 0, episode 0 ({nominal}), from above")
        images["heading_tracking"] = plots.plot_heading_tracking(
            first, plot_dir / "heading_tracking.png", title=f"seed 0, episode 0 ({nominal})")
    if config.tensorboard:
        write_runs(out / "tensorboard", config.env_id, records, metrics, config.strides,
                   stride_scalars=config.stride_scalars, images=images)
    atomic_write_text(out / "summary.md", _markdown(config, summary, timing)
                      + f"\nTotal wall time: {time.perf_counter() - t_start:.0f} s.\n")
    return CompareResult(out, summary, timing, records)


def _first_episode(rec: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    m = rec["episode"] == 0
    return {k: v[m] for k, v in rec.items()}
