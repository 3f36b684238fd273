"""What one unit of each bounded count costs: the figures behind the estimates that a
value above its ceiling is refused with (``slip_gym.config.UNIT_COSTS``).

    PYTHONPATH=. python benchmarks/bench_ceilings.py

Per unit: wall time [us] and peak memory [bytes] traced by ``tracemalloc`` (numpy's
arrays included), each measured at two sizes to show that it grows linearly:

- a compare stride (one agent, one variant; the deadbeat agent, among the fastest);
- a bootstrap element (one resampled episode error of one replicate: reps x training
  seeds x evaluation seeds x episodes of them per agent and variant);
- an evaluation pair (held-out feasible pair + the agent's simulated stride);
- a dataset sample (``generate-data``, one thread);
- a lookup-table cell (filled by the deadbeat solver);
- a PPO environment step on the template (tiny network, one env).
"""

from __future__ import annotations

import time
import tracemalloc
from collections.abc import Callable
from typing import Any

from slip_gym import agents
from slip_gym.compare import AgentSpec, CompareConfig
from slip_gym.compare.evaluate import EvalJob, run_eval_job
from slip_gym.config import UNIT_COSTS, load_slip_config


def measure(run: Callable[[int], Any], sizes: tuple[int, int]) -> list[tuple[int, float, float]]:
    """``(size, seconds per unit, peak bytes per unit)`` for each size (after a warm-up)."""
    run(max(2, sizes[0] // 10))  # compile the kernels, fill caches
    out = []
    for n in sizes:
        tracemalloc.start()
        t0 = time.perf_counter()
        run(n)
        seconds = time.perf_counter() - t0
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        out.append((n, seconds / n, peak / n))
    return out


def compare_strides(tmp: str) -> Callable[[int], Any]:
    directory = f"{tmp}/deadbeat"
    agents.make("deadbeat").save(directory, force=True)

    def run(n: int) -> Any:
        cfg = CompareConfig(agents=(AgentSpec("deadbeat", "deadbeat"),), seeds=1,
                            episodes=max(1, n // 100), strides=100, backend="serial")
        return run_eval_job(EvalJob("deadbeat", directory, cfg.variants[0], 0, cfg))
    return run


def bootstrap_elements(n: int) -> Any:
    import numpy as np

    from slip_gym.compare.stats import stratified_bootstrap_ci

    scores = np.random.default_rng(0).random((2, 10, 100))  # train seeds, seeds, episodes
    return stratified_bootstrap_ci(scores, reps=max(1, n // scores.size), seed=0)


def evaluation_pairs(n: int) -> Any:
    from slip_gym.agents.evaluation import agent_stats, feasible_pairs

    agent = agents.make("deadbeat")
    c = agent.config
    v0, target, _ = feasible_pairs(agent.params, n, c.speed_min, c.speed_max, c.angle_min,
                                   c.angle_max)
    return agent_stats(agent, v0, target)


def dataset_samples(n: int) -> Any:
    from slip_gym.agents.builder import dataset_config
    from slip_gym.agents.dataset import generate_dataset

    params = load_slip_config("human").params
    return generate_dataset(params, dataset_config("human", {"n_valid": n, "workers": 1}),
                            progress=False)


def table_cells(n: int) -> Any:
    side = max(2, round(n ** 0.5))
    return agents.make("lookup_table", n_speed=side, n_target=max(2, n // side))


def ppo_steps(n: int) -> Any:
    agent = agents.make("ppo", total_timesteps=max(64, n), n_envs=1, n_steps=64,
                        batch_size=64, n_epochs=1, eval_freq=10**9, checkpoint_freq=10**9,
                        eval_pairs=20, eval_episodes=0, net_arch=(64, 64))
    import tempfile

    with tempfile.TemporaryDirectory() as out:
        agent.train(out, progress=False)
    return agent


def main() -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        cases = {
            "compare_stride": (compare_strides(tmp), (2_000, 8_000)),
            "bootstrap_element": (bootstrap_elements, (400_000, 1_600_000)),
            "evaluation_pair": (evaluation_pairs, (5_000, 20_000)),
            "dataset_sample": (dataset_samples, (20_000, 80_000)),
            "table_cell": (table_cells, (400, 1_600)),
            "ppo_step": (ppo_steps, (1_024, 4_096)),
        }
        for name, (run, sizes) in cases.items():
            rows = measure(run, sizes)
            used = UNIT_COSTS.get(name)
            shown = ", ".join(f"n={n}: {1e6 * s:.3g} us, {b:.3g} B" for n, s, b in rows)
            print(f"{name:16s} {shown}   (in use: {1e6 * used[1]:.3g} us, {used[0]:.3g} B)"
                  if used else f"{name:16s} {shown}")


if __name__ == "__main__":
    main()
