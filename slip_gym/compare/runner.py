"""The comparison runner: build or load every agent, evaluate all of them on the same
episodes, write the results folder.

Results folder::

    summary.csv     deterministic metrics per (agent, variant): same config -> same bytes
    paired.csv      per variant and pair of agents: probability of improvement and paired
                    difference of episode errors, with stratified-bootstrap intervals
    timing.csv      wall-clock figures (query latency, build time): machine-dependent
    summary.md      the ranking and the tables, readable
    config.yaml     the resolved config
    versions.json   package versions, git revision, machine
    plots/          PNG figures
    records/        per-stride records, one .npz per (agent, variant)
    tensorboard/    one run per (agent, variant)
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import platform
import shutil
import subprocess
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from tqdm.auto import tqdm

import slip_gym
from slip_gym import agents
from slip_gym.agents.builder import agent_config
from slip_gym.compare import plots
from slip_gym.compare.config import AgentSpec, CompareConfig, VariantSpec
from slip_gym.compare.evaluate import (
    EvalJob,
    commanded_path,
    make_env,
    measure_latency,
    run_eval_job,
)
from slip_gym.compare.executor import check_backend, make_executor
from slip_gym.compare.metrics import (
    ROBOT_METRICS,
    STEERING_METRICS,
    Records,
    agent_metrics,
    episode_scores,
    steering_metrics,
    template_gap,
)
from slip_gym.compare.stats import MIN_SAMPLES_PER_STRATUM, paired_statistics
from slip_gym.compare.tensorboard_log import write_runs
from slip_gym.config import load_slip_config
from slip_gym.io import atomic_path, atomic_write_text, check_output_dir, staged_dir

__all__ = ["PAIRED_COLUMNS", "RESULTS_ENTRIES", "RESULTS_MARKER", "ROBOT_COLUMNS",
           "STEERING_COLUMNS", "SUMMARY_COLUMNS", "BuildJob", "CompareResult", "read_records",
           "run_build_job", "run_compare", "train_seed_count"]

SUMMARY_COLUMNS = (
    "agent", "variant", "train_seeds", "strides", "failures", "failures_per_100",
    "failures_per_100_ci_low", "failures_per_100_ci_high", "error_median", "error_p95",
    "error_iqm", "error_iqm_ci_low", "error_iqm_ci_high", "samples_per_stratum",
    "settle_strides_median", "settled_fraction", "stored_numbers", "train_samples",
)
PAIRED_COLUMNS = (
    "variant", "agent", "other", "episodes", "wins", "ties", "losses",
    "probability_of_improvement", "probability_of_improvement_ci_low",
    "probability_of_improvement_ci_high", "error_difference", "error_difference_ci_low",
    "error_difference_ci_high",
)
#: Extra columns of a steering comparison (``SlipReturnMap3D-v0``).
STEERING_COLUMNS = STEERING_METRICS
#: Extra columns of a comparison on a robot (``HumanoidRun-v*``, ``HumanoidSteer-v*``): the
#: template-to-robot gap.
ROBOT_COLUMNS = ROBOT_METRICS
TIMING_COLUMNS = ("agent", "latency_median_us", "latency_p99_us", "build_seconds",
                  "train_seconds", "cached")


@dataclass(frozen=True)
class BuildJob:
    """Build or load one agent; ``progress``: show the training's own progress bars."""

    spec: AgentSpec
    params_name: str
    config: dict[str, Any]
    directory: str
    progress: bool = False
    trust_old_format: bool = False


def train_seed_count(spec: AgentSpec, config: CompareConfig) -> int:
    """``config.train_seeds`` for an agent whose training is random (its config has a
    ``seed`` field), else 1; for saved agents, how many (1 for a ``directory``, one per
    training seed of ``directories``)."""
    if spec.saved:
        return len(spec.saved)
    fields = {f.name for f in dataclasses.fields(agents.agent_class(spec.kind).config_class)}
    return config.train_seeds if "seed" in fields else 1


def _seeded_config(spec: AgentSpec, cfg: dict[str, Any], train_seed: int) -> dict[str, Any]:
    """The agent's config for training seed ``train_seed`` (seed ``base + train_seed``)."""
    if train_seed == 0:
        return cfg
    base = cfg.get("seed")
    if base is None:
        cls = agents.agent_class(spec.kind).config_class
        base = next(f.default for f in dataclasses.fields(cls) if f.name == "seed")
    return {**cfg, "seed": int(base) + train_seed}


def _artifact_dir(root: Path, spec: AgentSpec, params_name: str, cfg: dict[str, Any]) -> Path:
    key = json.dumps({"kind": spec.kind, "params": load_slip_config(params_name).params.as_dict(),
                      "config": cfg, "version": slip_gym.__version__},
                     sort_keys=True, default=str)
    digest = hashlib.sha256(key.encode()).hexdigest()[:12]
    slip_name = load_slip_config(params_name).name  # a set's name, or a YAML path's stem
    return root / f"{spec.name}-{slip_name}-{digest}"


def run_build_job(job: BuildJob) -> dict[str, Any]:
    """Load the cached agent in ``job.directory``, or build/train and save it there."""
    params = load_slip_config(job.params_name).params
    directory = Path(job.directory)
    if job.spec.saved:
        # a saved agent: fail, never rebuild
        agent = agents.load(directory, params=params, trust_old_format=job.trust_old_format)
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
    algorithm = agents.algorithm_of(job.spec.kind)
    if algorithm == "inverse_net":
        agent.train(log_dir=training / "tensorboard", progress=job.progress)
    elif algorithm == "ppo":
        agent.train(out_dir=training, progress=job.progress)
    agent.save(directory, force=True)  # the cache folder's name is ours (its config hash)
    return {"name": job.spec.name, "cached": False, "build_seconds": time.perf_counter() - t0}


def _agent_facts(directory: Path, trust_old_format: bool = False) -> dict[str, Any]:
    """Stored numbers, training samples and time of a saved agent."""
    agent = agents.load(directory, trust_old_format=trust_old_format)
    return {"stored_numbers": agent.stored_numbers, **agent.training_facts()}


@dataclass
class CompareResult:
    """What :func:`run_compare` wrote; ``records[(agent, variant)][train_seed][seed]``."""

    out: Path
    summary: list[dict[str, Any]]
    timing: list[dict[str, Any]]
    records: dict[tuple[str, str], Records]
    paired: list[dict[str, Any]] = dataclasses.field(default_factory=list)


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


def _pct(x: Any) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.3g}"


def _with_ci(row: dict[str, Any], key: str, fmt: Any) -> str:
    """``value [low, high]`` of ``row[key]`` and its ``_ci_low``/``_ci_high`` (just the
    value where there is no interval)."""
    lo, hi = row[f"{key}_ci_low"], row[f"{key}_ci_high"]
    if math.isnan(lo):
        return fmt(row[key])
    return f"{fmt(row[key])} [{fmt(lo)}, {fmt(hi)}]"


def _values(scores: np.ndarray, limit: int = 20) -> str:
    """The samples themselves, in %, where too few for an interval."""
    v = [f"{100 * x:.3g}" for x in np.sort(scores.ravel())]
    shown = ", ".join(v[:limit]) + (f", ... ({len(v)} in all)" if len(v) > limit else "")
    return f"values: {shown}"


def _ranking_lines(variant: str, rows: list[dict], paired: list[dict]) -> list[str]:
    """The agents in IQM order, each neighbour pair with its probability of improvement."""
    order = [r["agent"] for r in rows]
    by_pair = {(p["agent"], p["other"]): p for p in paired if p["variant"] == variant}
    parts = [f"**{order[0]}**"]
    for a, b in itertools.pairwise(order):
        p = by_pair[(a, b)]
        ci = (f" [{p['probability_of_improvement_ci_low']:.2f}, "
              f"{p['probability_of_improvement_ci_high']:.2f}]"
              if not math.isnan(p["probability_of_improvement_ci_low"]) else "")
        parts.append(f"> **{b}** (P = {p['probability_of_improvement']:.2f}{ci}, lower error in "
                     f"{p['wins']} of {p['episodes']} episodes)")
    return [f"Ranking ({variant}, by IQM; P: probability that the agent before has the lower "
            f"episode error than the one after): " + " ".join(parts), ""]


def _markdown(config: CompareConfig, summary: list[dict], timing: list[dict],
              paired: list[dict], scores: dict[tuple[str, str], np.ndarray]) -> str:
    pct = _pct
    seeded = {r["agent"]: r["train_seeds"] for r in summary if r["train_seeds"] > 1}
    trained = ("; " + ", ".join(f"{a} trained with {n} seeds" for a, n in seeded.items())
               + ", each trained copy evaluated on every evaluation seed" if seeded else "")
    lines = [f"# Comparison `{config.name}` on `{config.env_id}`", "",
             f"{config.seeds} evaluation seeds x {config.episodes} episodes x {config.strides} "
             f"strides per agent and variant{trained}. Each evaluation seed draws its own "
             "episodes (start speed, targets in "
             f"{list(config.target_band)} m/s"
             + (f" and {list(config.target_heading_band_deg)} deg of turn per stride"
                if config.steering else "")
             + f" held {config.target_hold} strides); every agent "
             "runs the same ones. Errors in % of the target; an episode's error is the mean "
             "over its planned strides, a failed or forfeited stride counting 100 %. IQM with "
             "a 95 % stratified-bootstrap CI (strata: evaluation seeds; resampled: episodes "
             "and training seeds); no CI from fewer than "
             f"{MIN_SAMPLES_PER_STRATUM} samples per stratum (the values instead).", ""]
    for variant in config.variants:
        rows = sorted((r for r in summary if r["variant"] == variant.name),
                      key=lambda r: (r["error_iqm"], r["failures_per_100"]))
        if len(rows) > 1:
            lines += _ranking_lines(variant.name, rows, paired)
    lines += ["| agent | variant | train seeds | median err % | p95 err % | IQM err % [95 % CI] "
              "| failures /100 strides [CI] | settle strides (median) | settled | "
              "stored numbers |",
              "| --- | --- | ---: | ---: | ---: | --- | --- | ---: | ---: | ---: |"]
    for r in summary:
        if math.isnan(r["error_iqm_ci_low"]):
            iqm_cell = f"{pct(r['error_iqm'])} ({_values(scores[(r['agent'], r['variant'])])})"
        else:
            iqm_cell = _with_ci(r, "error_iqm", pct)
        fail_cell = _with_ci(r, "failures_per_100", lambda x: f"{x:.3g}")
        lines.append(
            f"| {r['agent']} | {r['variant']} | {r['train_seeds']} | {pct(r['error_median'])} "
            f"| {pct(r['error_p95'])} | {iqm_cell} | {fail_cell} "
            f"| {r['settle_strides_median']:.3g} | {100 * r['settled_fraction']:.0f} % "
            f"| {r['stored_numbers']} |")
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
    if config.on_robot:
        lines += ["", "Template-to-robot gap: the median over the successful strides of "
                  "|v' - v'_slip|, the robot's next apex speed against the template's "
                  "prediction for the same apex speed and action:", "",
                  "| agent | variant | gap median [m/s] | strides |", "| --- | --- | ---: | ---: |"]
        for r in summary:
            lines.append(f"| {r['agent']} | {r['variant']} | {r['gap_median']:.3g} | "
                         f"{r['gap_strides']} |")
    if paired:
        lines += ["", "Paired comparison (`paired.csv`): P = probability that `agent` has the "
                  "lower episode error than `other` (ties count half), with its 95 % "
                  "stratified-bootstrap CI; episodes where `agent` is lower / tied / higher; "
                  "mean paired difference of episode errors (agent - other) in % with its CI.",
                  "", "| variant | agent | other | P [95 % CI] | lower / tied / higher | "
                  "error difference % [95 % CI] |", "| --- | --- | --- | --- | --- | --- |"]
        for p in paired:
            poi = _with_ci(p, "probability_of_improvement", lambda x: f"{x:.3f}")
            if math.isnan(p["probability_of_improvement_ci_low"]):
                poi += " (too few samples for a CI)"
            diff = _with_ci(p, "error_difference", pct)
            lines.append(f"| {p['variant']} | {p['agent']} | {p['other']} | {poi} | "
                         f"{p['wins']} / {p['ties']} / {p['losses']} | {diff} |")
    lines += ["", "| agent | latency median [us] | latency p99 [us] | build [s] | cached |",
              "| --- | ---: | ---: | ---: | --- |"]
    for t in timing:
        lines.append(f"| {t['agent']} | {t['latency_median_us']:.3g} | {t['latency_p99_us']:.3g}"
                     f" | {t['build_seconds']:.3g} | {t['cached']} |")
    return "\n".join(lines) + "\n"


def _paired_rows(config: CompareConfig, summary: list[dict],
                 scores: dict[tuple[str, str], np.ndarray]) -> list[dict[str, Any]]:
    """Every pair of agents per variant, the better-ranked (lower IQM) one first."""
    out = []
    for v_index, variant in enumerate(config.variants):
        rows = sorted((r for r in summary if r["variant"] == variant.name),
                      key=lambda r: (r["error_iqm"], r["failures_per_100"]))
        for i, a in enumerate(rows):
            for b in rows[i + 1:]:
                x, y = scores[(a["agent"], variant.name)], scores[(b["agent"], variant.name)]
                stats = paired_statistics(x, y, reps=config.bootstrap_reps, seed=17 + v_index)
                if min(x.shape[0], y.shape[0]) * x.shape[2] < MIN_SAMPLES_PER_STRATUM:
                    for key in stats:
                        if key.endswith(("_ci_low", "_ci_high")):
                            stats[key] = math.nan
                out.append({"variant": variant.name, "agent": a["agent"], "other": b["agent"],
                            **stats})
    return out


#: A file every results folder holds: a folder with it is an earlier comparison's.
RESULTS_MARKER = "summary.csv"
#: Everything a results folder holds (``name/``: a folder): any other entry in ``--out``
#: is someone else's.
RESULTS_ENTRIES = (RESULTS_MARKER, "paired.csv", "timing.csv", "summary.md", "config.yaml",
                   "versions.json", "plots/", "records/", "tensorboard/")


def for_env_template(config: CompareConfig) -> CompareConfig:
    """``config`` with each agent's kind for the template of its env (the nominal
    variant's ``env.unwrapped.template``): an algorithm's name (``deadbeat``) becomes the
    template's agent (``deadbeat_energy`` on an energy-regulating env), a name of another
    template's agent and a saved ``directory`` agent built for another template are
    refused with :class:`~slip_gym.slip.template.TemplateMismatchError` naming both,
    before any work."""
    env = make_env(config, VariantSpec("nominal"))
    try:
        template = env.unwrapped.template
    finally:
        env.close()
    specs = []
    for spec in config.agents:
        where = f"compare config {config.name!r}: agents.{spec.name}"
        kind = agents.agent_for_template(spec.kind, template, where)
        for directory in spec.saved:
            agents.load(directory, trust_old_format=config.trust_old_format).check_template(
                template, f"the {config.env_id} env")
        specs.append(spec if kind == spec.kind else dataclasses.replace(spec, kind=kind))
    return config.replace(agents=tuple(specs))


def run_compare(config: CompareConfig, out: str | Path, progress: bool = True,
                force: bool = False) -> CompareResult:
    """Run the whole comparison and write the results folder ``out``.

    ``out`` must be absent, empty or an earlier results folder, holding nothing but
    :data:`RESULTS_ENTRIES` (it is replaced as a whole); any other folder or file
    raises :class:`~slip_gym.io.OutputNotOursError` naming the first foreign entry
    unless ``force``. The results are written
    into a temporary sibling and moved onto ``out`` at the end, so ``out`` always holds
    one complete run: nothing of an older run stays, two runs into one folder never mix
    (the last to finish wins) and a failed run leaves the old results as they were.
    Each agent is built for the env's template (:func:`for_env_template`).
    """
    out = Path(out)
    check_backend(config.backend)
    config.check_targets_reachable()
    config = for_env_template(config)
    check_output_dir(out, RESULTS_ENTRIES, force, "results folder")
    if force and out.exists() and not out.is_dir():
        out.unlink()
    with staged_dir(out) as tmp:
        result = _run_compare(config, tmp, progress)
    result.out = out
    return result


def _run_compare(config: CompareConfig, out: Path, progress: bool) -> CompareResult:
    artifacts = Path(config.artifacts)
    t_start = time.perf_counter()

    builds: list[BuildJob] = []
    seeds_of: dict[str, int] = {}
    show_training = progress and config.backend != "ray"  # Ray workers' stderr is not ours
    for spec in config.agents:
        seeds_of[spec.name] = train_seed_count(spec, config)
        if spec.saved:
            builds += [BuildJob(spec, config.params, {}, directory,
                                trust_old_format=config.trust_old_format)
                       for directory in spec.saved]
            continue
        cfg = agent_config(spec.kind, config.params, spec.config, spec.overrides)
        for t in range(seeds_of[spec.name]):
            seeded = _seeded_config(spec, cfg, t)
            builds.append(BuildJob(spec, config.params, seeded,
                                   str(_artifact_dir(artifacts, spec, config.params, seeded)),
                                   progress=show_training))
    train_index: list[int] = []  # the training seed of each build
    for i, b in enumerate(builds):
        train_index.append(sum(1 for c in builds[:i] if c.spec is b.spec))
    with make_executor(config.backend, config.workers, config.ray_address) as ex:
        with tqdm(total=len(builds), desc="build agents", disable=not progress) as bar:
            built = ex.map(run_build_job, builds, progress=bar.update)
        jobs = [EvalJob(b.spec.name, b.directory, variant, s, config, t)
                for b, t in zip(builds, train_index, strict=True)
                for variant in config.variants for s in range(config.seeds)]
        with tqdm(total=len(jobs), desc="evaluate", disable=not progress) as bar:
            results = ex.map(run_eval_job, jobs, progress=bar.update)

    records: dict[tuple[str, str], Records] = {}
    for job, rec in zip(jobs, results, strict=True):
        per_train = records.setdefault((job.agent_name, job.variant.name), [])
        if job.train_seed == len(per_train):
            per_train.append([])
        per_train[job.train_seed].append(rec)

    summary, timing, metrics, scores = [], [], {}, {}
    latency: dict[str, np.ndarray] = {}
    for spec in config.agents:
        mine = [(b, info) for b, info in zip(builds, built, strict=True) if b.spec is spec]
        first = Path(mine[0][0].directory)
        trust = config.trust_old_format
        facts = _agent_facts(first, trust)
        lat = measure_latency(agents.load(first, trust_old_format=trust), config)
        latency[spec.name] = lat
        train_seconds = [_agent_facts(Path(b.directory), trust)["train_seconds"]
                         for b, _ in mine]
        timing.append({"agent": spec.name, "latency_median_us": float(np.median(lat) * 1e6),
                       "latency_p99_us": float(np.percentile(lat, 99) * 1e6),
                       "build_seconds": sum(info["build_seconds"] for _, info in mine),
                       "train_seconds": (None if any(t is None for t in train_seconds)
                                         else sum(train_seconds)),
                       "cached": all(info["cached"] for _, info in mine)})
        for variant in config.variants:
            key = (spec.name, variant.name)
            m = agent_metrics(records[key], config.episodes, config.strides,
                              config.settle_tolerance, config.bootstrap_reps)
            if config.steering:
                m = {**m, **steering_metrics(records[key])}
            if config.on_robot:
                m = {**m, **template_gap(records[key])}
            metrics[key] = m
            scores[key] = episode_scores(records[key], config.episodes, config.strides)
            summary.append({"agent": spec.name, "variant": variant.name, **m,
                            "stored_numbers": facts["stored_numbers"],
                            "train_samples": facts["train_samples"]})
    paired = _paired_rows(config, summary, scores)

    columns = (SUMMARY_COLUMNS + (STEERING_COLUMNS if config.steering else ())
               + (ROBOT_COLUMNS if config.on_robot else ()))
    atomic_write_text(out / "summary.csv", _csv_text(summary, columns))
    atomic_write_text(out / "paired.csv", _csv_text(paired, PAIRED_COLUMNS))
    atomic_write_text(out / "timing.csv", _csv_text(timing, TIMING_COLUMNS))
    atomic_write_text(out / "config.yaml", yaml.safe_dump(config.as_dict(), sort_keys=False))
    atomic_write_text(out / "versions.json", json.dumps(_versions(), indent=2))
    (out / "records").mkdir(exist_ok=True)
    for (agent, variant), per_train in records.items():
        flat = {f"train{t:02d}_seed{s:02d}_{k}": v for t, per_seed in enumerate(per_train)
                for s, rec in enumerate(per_seed) for k, v in rec.items()}
        with atomic_path(out / "records" / f"{agent}__{variant}.npz") as tmp:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **flat)

    nominal = config.variants[0].name
    plot_dir = out / "plots"
    # the most accurate agent is drawn last, on top (the near-exact ones dashed)
    medians = {r["agent"]: r["error_median"] for r in summary if r["variant"] == nominal}
    images = {
        "performance_profile": plots.plot_performance_profile(
            {a: scores[(a, nominal)] for a in latency}, plot_dir / "performance_profile.png",
            reps=min(500, config.bootstrap_reps)),
        "error_cdf": plots.plot_error_cdf(
            {a: np.concatenate([r["tracking_error"] for per_seed in records[(a, nominal)]
                                for r in per_seed]) for a in latency},
            plot_dir / "error_cdf.png"),
        "speed_tracking": plots.plot_tracking(
            {a: _first_episode(records[(a, nominal)][0][0]) for a in latency},
            plot_dir / "speed_tracking.png",
            title=f"evaluation seed 0, episode 0 ({nominal}; training seed 0)",
            median_errors=medians),
        "latency": plots.plot_latency(latency, plot_dir / "latency.png"),
        "accuracy_vs_stored_numbers": plots.plot_stored_numbers(
            [r for r in summary if r["variant"] == nominal],
            plot_dir / "accuracy_vs_stored_numbers.png"),
    }
    if config.steering:
        first = {a: _first_episode(records[(a, nominal)][0][0]) for a in latency}
        shown = f"evaluation seed 0, episode 0 ({nominal}; training seed 0)"
        images["paths"] = plots.plot_paths(first, plot_dir / "paths.png",
                                           title=f"{shown}, from above",
                                           commanded=commanded_path(config),
                                           median_errors=medians)
        images["heading_tracking"] = plots.plot_heading_tracking(
            first, plot_dir / "heading_tracking.png", title=shown, median_errors=medians)
    if config.tensorboard:
        write_runs(out / "tensorboard", config.env_id, records, metrics, config.strides,
                   stride_scalars=config.stride_scalars, images=images)
    atomic_write_text(out / "summary.md", _markdown(config, summary, timing, paired, scores)
                      + f"\nTotal wall time: {time.perf_counter() - t_start:.0f} s.\n")
    return CompareResult(out, summary, timing, records, paired)


def read_records(folder: str | Path) -> dict[tuple[str, str], Records]:
    """The per-stride records of the results folder ``folder`` (its ``records/``), as
    :attr:`CompareResult.records` held them: ``records[(agent, variant)][train_seed][seed]``
    (``FileNotFoundError`` naming the folder where it has none)."""
    files = sorted((Path(folder) / "records").glob("*__*.npz"))
    if not files:
        raise FileNotFoundError(f"{folder}: no records/<agent>__<variant>.npz (not a results "
                                "folder of slip-gym compare?)")
    out: dict[tuple[str, str], Records] = {}
    for path in files:
        agent, variant = path.stem.rsplit("__", 1)
        nested: dict[int, dict[int, dict[str, np.ndarray]]] = {}
        with np.load(path) as data:
            for key in data.files:
                t, s, name = key.split("_", 2)
                nested.setdefault(int(t[5:]), {}).setdefault(int(s[4:]), {})[name] = data[key]
        out[(agent, variant)] = [[nested[t][s] for s in sorted(nested[t])]
                                 for t in sorted(nested)]
    return out


def _first_episode(rec: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    m = rec["episode"] == 0
    return {k: v[m] for k, v in rec.items()}
