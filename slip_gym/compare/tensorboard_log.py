"""TensorBoard output of a comparison: one run per (agent, variant, seed).

Each run holds ``eval/`` scalars per stride (step = episode * strides + stride) and per
episode (step = episode), one hparams entry whose metrics are the agent's final
figures, and, in the first run only, the custom-scalars layout (every agent on one
chart per metric) and the comparison plots as images. Nothing else is written, so the
folder holds exactly those runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["EPISODE_TAGS", "STEERING_STRIDE_TAGS", "STRIDE_TAGS", "run_name", "write_runs"]

STRIDE_TAGS = ("eval/tracking_error", "eval/apex_speed", "eval/target_speed",
               "eval/touchdown_angle_deg")
#: Further per-stride tags of a steering comparison.
STEERING_STRIDE_TAGS = ("eval/azimuth_deg", "eval/target_heading_change_deg",
                        "eval/heading_change_deg", "eval/speed_error", "eval/heading_error_deg")
EPISODE_TAGS = ("eval/episode_error", "eval/episode_failures", "eval/episode_strides")


def run_name(env_id: str, agent: str, variant: str, seed: int) -> str:
    env = env_id.split("/")[-1]
    return f"{env}__{agent}__{variant}__seed{seed:02d}"


def _layout(agents: list[str]) -> dict:
    charts = {
        "tracking error (per stride)": ["Multiline", [r"eval/tracking_error"]],
        "episode error": ["Multiline", [r"eval/episode_error"]],
        "episode failures": ["Multiline", [r"eval/episode_failures"]],
        "apex speed": ["Multiline", [r"eval/apex_speed", r"eval/target_speed"]],
        "heading change": ["Multiline", [r"eval/heading_change_deg",
                                         r"eval/target_heading_change_deg"]],
    }
    return {"comparison (" + ", ".join(agents) + ")": charts}


def write_runs(
    logdir: Path,
    env_id: str,
    records: dict[tuple[str, str], list[dict[str, np.ndarray]]],
    metrics: dict[tuple[str, str], dict[str, float]],
    strides: int,
    stride_scalars: bool = True,
    images: dict[str, Path] | None = None,
) -> list[str]:
    """Write every run; returns their names."""
    from torch.utils.tensorboard import SummaryWriter
    from torch.utils.tensorboard.summary import hparams

    names = []
    first = True
    agents = sorted({a for a, _ in records})
    for (agent, variant), per_seed in records.items():
        final = {f"final/{k}": float(v) for k, v in metrics[(agent, variant)].items()
                 if isinstance(v, int | float) and np.isfinite(v)}
        for seed, rec in enumerate(per_seed):
            name = run_name(env_id, agent, variant, seed)
            names.append(name)
            w = SummaryWriter(log_dir=str(logdir / name))
            steps = rec["episode"] * strides + rec["stride"]
            if stride_scalars:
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
            for e in np.unique(rec["episode"]).tolist():
                m = rec["episode"] == e
                ok = rec["status"][m] == "ok"
                score = (rec["tracking_error"][m][ok].sum() + strides - ok.sum()) / strides
                w.add_scalar("eval/episode_error", score, e)
                w.add_scalar("eval/episode_failures", float((~ok).sum()), e)
                w.add_scalar("eval/episode_strides", float(m.sum()), e)
            exp, ssi, sei = hparams(
                {"agent": agent, "variant": variant, "seed": seed}, final
            )
            w.file_writer.add_summary(exp)
            w.file_writer.add_summary(ssi)
            w.file_writer.add_summary(sei)
            for tag, value in final.items():
                w.add_scalar(tag, value, 0)
            if first:
                w.add_custom_scalars(_layout(agents))
                for tag, path in (images or {}).items():
                    from PIL import Image

                    img = np.asarray(Image.open(path).convert("RGB"))
                    w.add_image(f"plots/{tag}", img, 0, dataformats="HWC")
                first = False
            w.close()
    return names
