"""The probability of improvement of each training seed of one agent against the others.

    python tools/paired_by_train_seed.py RESULTS AGENT [--variant nominal]

RESULTS is a folder ``slip-gym compare`` wrote; ``paired.csv`` there pools an agent's
training seeds, this prints them one by one: for training seed ``t`` of ``AGENT`` and every
other agent of the variant, the probability that ``AGENT``'s seed ``t`` has the lower
episode error (ties half) with its 95 % stratified-bootstrap interval, the episodes it is
lower / tied / higher in, and the mean paired error difference in % with its interval:
:func:`slip_gym.compare.stats.paired_statistics` of that seed's episode errors against the
other agent's (all its training seeds), with the comparison's bootstrap settings.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import yaml

from slip_gym.compare.metrics import episode_scores
from slip_gym.compare.runner import read_records
from slip_gym.compare.stats import paired_statistics


def per_train_seed(folder: str | Path, agent: str,
                   variant: str = "nominal") -> list[dict[str, Any]]:
    """One row per (training seed of ``agent``, other agent): ``train_seed``, ``other`` and
    the :func:`paired_statistics` columns (``ValueError`` naming an unknown agent or
    variant)."""
    folder = Path(folder)
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    records = read_records(folder)
    if (agent, variant) not in records:
        known = sorted({a for a, v in records if v == variant}) or sorted(records)
        raise ValueError(f"{folder}: no agent {agent!r} in variant {variant!r}; there: {known}")
    variants = [v["name"] for v in cfg["variants"]]
    seed = 17 + variants.index(variant)  # as the runner's paired.csv
    scores = {a: episode_scores(r, cfg["episodes"], cfg["strides"])
              for (a, v), r in records.items() if v == variant}
    mine = scores.pop(agent)
    return [{"train_seed": t, "other": other,
             **paired_statistics(mine[t:t + 1], y, reps=cfg["bootstrap_reps"], seed=seed)}
            for t in range(mine.shape[0]) for other, y in scores.items()]


def markdown(rows: list[dict[str, Any]], agent: str) -> str:
    """The rows as a Markdown table."""
    lines = [f"| {agent} training seed | other | P [95 % CI] | lower / tied / higher | "
             "error difference % [95 % CI] |", "| ---: | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(
            f"| {r['train_seed']} | {r['other']} | {r['probability_of_improvement']:.3f} "
            f"[{r['probability_of_improvement_ci_low']:.3f}, "
            f"{r['probability_of_improvement_ci_high']:.3f}] | {r['wins']} / {r['ties']} / "
            f"{r['losses']} | {100 * r['error_difference']:.3g} "
            f"[{100 * r['error_difference_ci_low']:.3g}, "
            f"{100 * r['error_difference_ci_high']:.3g}] |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("results", help="a results folder of slip-gym compare")
    p.add_argument("agent", help="the agent whose training seeds are taken one by one")
    p.add_argument("--variant", default="nominal")
    args = p.parse_args(argv)
    try:
        print(markdown(per_train_seed(args.results, args.agent, args.variant), args.agent),
              end="")
    except (ValueError, FileNotFoundError) as err:
        print(f"paired_by_train_seed: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
