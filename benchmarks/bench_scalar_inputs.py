"""Single-query latency of every agent for each kind of scalar input.

Python floats, numpy float64/float32 scalars (what the envs' observations hold) and 0-d
arrays should all take the agents' scalar path; a one-element array (the batch path) is
timed beside them as the reference of what the slow path costs. Prints microseconds per
call and the ratio to Python floats, all measured in this run.

    python benchmarks/bench_scalar_inputs.py [--queries N]
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from slip_gym import agents

KINDS = {
    "float": float,
    "np.float64": np.float64,
    "np.float32": np.float32,
    "0-d array": np.array,
    "1-element array": lambda x: np.array([x]),
}


def _time(fn: Any, vs: list[Any], ts: list[Any], repeats: int = 5) -> float:
    fn(vs[0], ts[0])
    best = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for v, t in zip(vs, ts, strict=True):
            fn(v, t)
        best.append((time.perf_counter() - t0) / len(vs))
    return float(np.median(best))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=2000, help="calls per timing")
    args = parser.parse_args()
    net = agents.make("inverse_net", max_epochs=2, dataset={"n_valid": 5000})
    net.train(progress=False)
    pool = {"deadbeat": agents.make("deadbeat"), "lookup_table": agents.make("lookup_table"),
            "raibert": agents.make("raibert"), "inverse_net": net}
    rng = np.random.default_rng(0)
    v = rng.uniform(3.5, 5.0, args.queries)
    t = rng.uniform(3.5, 5.0, args.queries)
    header = "agent          " + "".join(f"{k:>18s}" for k in KINDS)
    print("microseconds per touchdown_angle call (ratio to Python floats)")
    print(header)
    for name, agent in pool.items():
        row = {}
        for kind, convert in KINDS.items():
            row[kind] = _time(agent.touchdown_angle, [convert(x) for x in v],
                              [convert(x) for x in t])
        base = row["float"]
        print(f"{name:15s}" + "".join(f"{1e6 * s:9.2f} ({s / base:5.1f}x)" for s in row.values()))


if __name__ == "__main__":
    main()
