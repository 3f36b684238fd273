"""Dataset generation speed: 1 000 000 valid samples of the human SLIP (target <= 60 s).

    PYTHONPATH=. python benchmarks/bench_dataset.py [--n-valid N] [--workers W]
"""

from __future__ import annotations

import argparse
import json
import time

from slip_gym.agents.builder import dataset_config
from slip_gym.agents.dataset import generate_dataset
from slip_gym.config import load_slip_config


def bench_dataset(n_valid: int = 1_000_000, workers: int = 2, params: str = "human",
                  progress: bool = True) -> dict:
    """Generate ``n_valid`` samples (warm kernels) and return the timing and counts."""
    p = load_slip_config(params).params
    generate_dataset(p, dataset_config(params, {"n_valid": 1000, "workers": 1}),
                     progress=False)  # compile / load the kernels
    config = dataset_config(params, {"n_valid": n_valid, "workers": workers})
    t0 = time.perf_counter()
    data = generate_dataset(p, config, progress=progress)
    seconds = time.perf_counter() - t0
    return {"n_valid": len(data), "seconds": seconds, "workers": workers,
            "simulated": data.metadata["simulated"], "counts": data.metadata["counts"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-valid", type=int, default=1_000_000)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    r = bench_dataset(args.n_valid, args.workers)
    print(f"dataset: {r['n_valid']} valid samples ({r['simulated']} strides) in "
          f"{r['seconds']:.1f} s on {r['workers']} threads (target <= 60 s)")
    print("counts: " + json.dumps(r["counts"]))


if __name__ == "__main__":
    main()
