"""stable-baselines3 callbacks of the ``ppo`` agent (imported only when training)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

from agents.evaluation import agent_stats, feasible_pairs

__all__ = ["ProgressCallback", "TrackingCallback"]


class TrackingCallback(BaseCallback):
    """Logs our tracking-error metric to TensorBoard.

    ``slip/tracking_error``: mean relative tracking error of the training strides of
    each rollout (successful strides; ``slip/failure_rate`` counts the others);
    ``eval/tracking_median`` and ``eval/tracking_p95``: the deterministic policy on
    ``n_pairs`` held-out feasible pairs, every ``eval_freq`` calls (x n_envs steps).
    """

    def __init__(self, agent: Any, eval_freq: int, n_pairs: int, seed: int) -> None:
        super().__init__(verbose=0)
        self.agent = agent
        self.eval_freq = eval_freq
        c = agent.config
        self.v0, self.target, _ = feasible_pairs(agent.params, n_pairs, c.speed_min,
                                                 c.speed_max, c.angle_min, c.angle_max,
                                                 seed=54321 + seed)
        self.history: list[dict[str, float]] = []
        self._errors: list[float] = []
        self._failures = 0
        self._strides = 0

    def evaluate_now(self) -> dict[str, float]:
        stats = agent_stats(self.agent, self.v0, self.target)
        record = {"timesteps": int(self.agent.model.num_timesteps), **stats.as_dict()}
        self.history.append(record)
        return record

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            if "tracking_error" not in info:
                continue
            self._strides += 1
            err = info["tracking_error"]
            if math.isfinite(err):
                self._errors.append(float(err))
            else:
                self._failures += 1
        if self.n_calls % self.eval_freq == 0:
            record = self.evaluate_now()
            self.logger.record("eval/tracking_median", record["median"])
            self.logger.record("eval/tracking_p95", record["p95"])
            self.logger.record("eval/tracking_failure_rate", record["failure_rate"])
        return True

    def _on_rollout_end(self) -> None:
        if self._errors:
            self.logger.record("slip/tracking_error", float(np.mean(self._errors)))
            self.logger.record("slip/tracking_error_median", float(np.median(self._errors)))
        if self._strides:
            self.logger.record("slip/failure_rate", self._failures / self._strides)
        self._errors.clear()
        self._failures = 0
        self._strides = 0


class ProgressCallback(BaseCallback):
    """A tqdm bar over environment steps (SB3's own bar needs ``rich``)."""

    def __init__(self, total: int, disable: bool = False) -> None:
        super().__init__(verbose=0)
        self.total = total
        self.disable = disable
        self.bar: Any = None

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.total, desc="ppo", unit="step", disable=self.disable)

    def _on_step(self) -> bool:
        if self.bar is not None:
            self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()
