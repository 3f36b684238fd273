"""TensorBoard output of a comparison: one run per (agent, variant).

Few runs, so TensorBoard's default selection (every run, up to 40) shows every agent
on every chart when the dashboard opens. In each run:

- ``eval/episode_error``, ``eval/episode_failures``, ``eval/episode_strides`` per
  episode, at step ``seed * episodes + episode`` (the same episode at the same step
  for every agent; the mean over the agent's training seeds), and with several
  training seeds each one's episode errors as ``train_seed/episode_error_<t>``;
- ``eval/tracking_error``, ``eval/apex_speed``, ``eval/target_speed``,
  ``eval/touchdown_angle_deg`` per stride of training seed 0, at step ``(seed *
  episodes + episode) * strides + stride``; on the steering env also
  :data:`STEERING_STRIDE_TAGS` (the azimuth, the heading change and its target, the
  speed and heading errors);
- ``final/<metric>`` and one hparams session (agent, variant, training seeds) whose
  metrics are that row's own ``summary.csv`` figures (on the steering env with the
  speed and heading error columns).

The first run also holds the custom-scalars layout (every agent on one chart per
metric) and the comparison plots as images. Nothing else is written, so the folder
holds exactly those runs.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from slip_gym.compare.metrics import STEERING_METRICS, Records, episode_failures, episode_scores

__all__ = ["EPISODE_TAGS", "HPARAM_METRICS", "STEERING_STRIDE_TAGS", "STRIDE_TAGS", "logdir_of",
           "run_name", "tensorboard_command", "write_runs"]

STRIDE_TAGS = ("eval/tracking_error", "eval/apex_speed", "eval/target_speed",
               "eval/touchdown_angle_deg")
#: Further per-stride tags of a steering comparison.
STEERING_STRIDE_TAGS = ("eval/azimuth_deg", "eval/target_heading_change_deg",
                        "eval/heading_change_deg", "eval/speed_error", "eval/heading_error_deg")
EPISODE_TAGS = ("eval/episode_error", "eval/episode_failures", "eval/episode_strides")
#: The hparams metrics, in the order the HPARAMS table shows them (TensorBoard ticks the
#: first five when the page opens: the error figures and the failure rate).
HPARAM_METRICS = ("error_iqm", "error_median", "error_p95", "failures_per_100",
                  "settle_strides_median", "error_iqm_ci_low", "error_iqm_ci_high",
                  "failures_per_100_ci_low", "failures_per_100_ci_high", "settled_fraction",
                  "strides", "failures")


def run_name(env_id: str, agent: str, variant: str) -> str:
    env = env_id.split("/")[-1]
    return f"{env}__{agent}__{variant}"


def _layout(agents: list[str], steering: bool) -> dict:
    charts = {
        "episode error (mean over training seeds)": ["Multiline", [r"eval/episode_error"]],
        "tracking error (per stride, training seed 0)": ["Multiline", [r"eval/tracking_error"]],
        "episode failures": ["Multiline", [r"eval/episode_failures"]],
        "apex speed": ["Multiline", [r"eval/apex_speed", r"eval/target_speed"]],
    }
    if steering:
        charts["heading change"] = ["Multiline", [r"eval/heading_change_deg",
                                                  r"eval/target_heading_change_deg"]]
        charts["speed and heading errors"] = ["Multiline", [r"eval/speed_error",
                                                            r"eval/heading_error_deg"]]
    return {"comparison (" + ", ".join(agents) + ")": charts}


def _hparams_summaries(agent: str, variant: str, train_seeds: int,
                       metric_names: tuple[str, ...]):
    """Experiment, session-start and session-end summaries of one hparams row. Every run
    of a comparison declares the same metric list (``final/<metric>``), so the columns
    agree."""
    from torch.utils.tensorboard.summary import hparams

    return hparams({"agent": agent, "variant": variant, "train_seeds": train_seeds},
                   {f"final/{m}": 0.0 for m in metric_names})


def write_runs(
    logdir: Path,
    env_id: str,
    records: dict[tuple[str, str], Records],
    metrics: dict[tuple[str, str], dict[str, float]],
    strides: int,
    stride_scalars: bool = True,
    images: dict[str, Path] | None = None,
) -> list[str]:
    """Write every run; returns their names."""
    from torch.utils.tensorboard import SummaryWriter

    names = []
    first = True
    agents = sorted({a for a, _ in records})
    for (agent, variant), per_train in records.items():
        m = metrics[(agent, variant)]
        steering = all(k in m for k in STEERING_METRICS)
        metric_names = HPARAM_METRICS + (STEERING_METRICS if steering else ())
        final = {k: float(m[k]) for k in metric_names if np.isfinite(m[k])}
        name = run_name(env_id, agent, variant)
        names.append(name)
        w = SummaryWriter(log_dir=str(logdir / name))
        n_seeds = len(per_train[0])
        episodes = int(max(r["episode"].max() for r in per_train[0] if r["episode"].size) + 1)
        scores = episode_scores(per_train, episodes, strides)  # (T, S, E)
        fails = episode_failures(per_train, episodes)          # (T, S, E, 2)
        for s in range(n_seeds):
            for e in range(episodes):
                step = s * episodes + e
                w.add_scalar("eval/episode_error", scores[:, s, e].mean(), step)
                w.add_scalar("eval/episode_failures", fails[:, s, e, 0].mean(), step)
                w.add_scalar("eval/episode_strides", fails[:, s, e, 1].mean(), step)
                if len(per_train) > 1:
                    for t in range(len(per_train)):
                        w.add_scalar(f"train_seed/episode_error_{t}", scores[t, s, e], step)
        if stride_scalars:
            for s, rec in enumerate(per_train[0]):
                steps = (s * episodes + rec["episode"]) * strides + rec["stride"]
                for i, step in enumerate(steps.tolist()):
                    if rec["status"][i] == "ok":
                        w.add_scalar("eval/tracking_error", rec["tracking_error"][i], step)
                    w.add_scalar("eval/apex_speed", rec["apex_speed"][i], step)
                    w.add_scalar("eval/target_speed", rec["target_speed"][i], step)
                    w.add_scalar("eval/touchdown_angle_deg", np.degrees(rec["angle"][i]), step)
                    if "heading_change" in rec:  # steering: the turn and the path
                        w.add_scalar("eval/azimuth_deg", np.degrees(rec["azimuth"][i]), step)
                        w.add_scalar("eval/target_heading_change_deg",
                                     np.degrees(rec["target_heading_change"][i]), step)
                        if rec["status"][i] == "ok":
                            w.add_scalar("eval/heading_change_deg",
                                         np.degrees(rec["heading_change"][i]), step)
                            w.add_scalar("eval/speed_error", rec["speed_error"][i], step)
                            w.add_scalar("eval/heading_error_deg",
                                         np.degrees(rec["heading_error"][i]), step)
        for summary in _hparams_summaries(agent, variant, len(per_train), metric_names):
            w.file_writer.add_summary(summary)
        for tag, value in final.items():
            w.add_scalar(f"final/{tag}", value, 0)
        if first:
            w.add_custom_scalars(_layout(agents, steering))
            for tag, path in (images or {}).items():
                from PIL import Image

                img = np.asarray(Image.open(path).convert("RGB"))
                w.add_image(f"plots/{tag}", img, 0, dataformats="HWC")
            first = False
        w.close()
    return names


def logdir_of(results: Path) -> Path:
    """The TensorBoard log folder of a results folder: ``results/tensorboard``, else
    ``results`` itself (a folder of event files)."""
    tb = results / "tensorboard"
    logdir = tb if tb.is_dir() else results
    if not logdir.is_dir():
        raise FileNotFoundError(f"no results folder at {results}")
    return logdir


def tensorboard_command(results: Path, port: int, host: str) -> list[str]:
    """The command line serving ``results``' runs with this Python's TensorBoard."""
    return [sys.executable, "-m", "tensorboard.main", "--logdir", str(logdir_of(results)),
            "--port", str(port), "--host", host]
