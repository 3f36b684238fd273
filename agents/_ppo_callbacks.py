"""stable-baselines3 callbacks of the ``ppo`` agent (imported only when training)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from tqdm import tqdm

from slip_gym.agents.evaluation import (
    agent_stats,
    agent_steering_stats,
    energy_agent_stats,
    feasible_energy_queries,
    feasible_pairs,
    reachable_targets,
)

__all__ = ["EnergyTrackingCallback", "HeldOutCallback", "ProgressCallback",
           "SteeringTrackingCallback", "TrackingCallback"]


class HeldOutCallback(BaseCallback):
    """What the tracking callbacks share: every call, the infos of the strides that
    ended (those holding ``stride_key``) are counted and handed to
    :meth:`_count_stride`; every ``eval_freq`` calls the deterministic policy is
    evaluated on the held-out set (:meth:`evaluate_now`, kept in ``history``) and the
    figures are handed to :meth:`_log_eval`."""

    #: the ``info`` key of a finished stride
    stride_key: str

    def __init__(self, agent: Any, eval_freq: int) -> None:
        super().__init__(verbose=0)
        self.agent = agent
        self.eval_freq = eval_freq
        self.history: list[dict[str, float]] = []
        self._failures = 0
        self._strides = 0

    def _held_out_stats(self) -> Any:
        """The agent's error figures on the held-out set (an ``as_dict()`` dataclass)."""
        raise NotImplementedError

    def _count_stride(self, info: dict[str, Any]) -> None:
        raise NotImplementedError

    def _log_eval(self, record: dict[str, float]) -> None:
        raise NotImplementedError

    def evaluate_now(self) -> dict[str, float]:
        stats = self._held_out_stats()
        record = {"timesteps": int(self.agent.model.num_timesteps), **stats.as_dict()}
        self.history.append(record)
        return record

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            if self.stride_key in info:
                self._strides += 1
                self._count_stride(info)
        if self.n_calls % self.eval_freq == 0:
            self._log_eval(self.evaluate_now())
        return True


class TrackingCallback(HeldOutCallback):
    """Logs our tracking-error metric to TensorBoard, in percent of the target (as the
    comparison's dashboard and ``summary.md``; the tag names the unit).

    ``<prefix>/tracking_error_pct`` and ``<prefix>/tracking_error_median_pct``: mean and
    median relative tracking error of the training strides of each rollout (successful
    strides; ``<prefix>/failure_rate`` counts the others as a fraction, and
    ``<prefix>/falls`` those whose status starts with ``fall``);
    ``eval/tracking_median_pct`` and ``eval/tracking_p95_pct``: the deterministic policy
    on ``n_pairs`` held-out feasible pairs of the *template*, every ``eval_freq`` calls
    (x n_envs steps). The prefix is ``slip`` on the template, ``robot`` on the humanoid,
    where ``per_stride`` also writes every stride: ``robot/stride_tracking_error_pct``
    (NaN-free: failed strides are left out) and ``robot/stride_fall`` (1 at a fall), at
    the step count. ``history`` and :meth:`robot_totals` keep fractions.
    """

    stride_key = "tracking_error"

    def __init__(self, agent: Any, eval_freq: int, n_pairs: int, seed: int,
                 prefix: str = "slip", per_stride: bool = False) -> None:
        super().__init__(agent, eval_freq)
        self.prefix = prefix
        self.per_stride = per_stride
        self._writer: Any = None
        self.totals = {"strides": 0, "failures": 0, "falls": 0, "error_sum": 0.0}
        self._draw_held_out(n_pairs, 54321 + seed)
        self._errors: list[float] = []
        self._falls = 0

    def robot_totals(self) -> dict[str, float]:
        """Strides, failures, falls and the mean tracking error of the successful
        strides, over this training run."""
        t = self.totals
        ok = t["strides"] - t["failures"]
        return {"strides": t["strides"], "failures": t["failures"], "falls": t["falls"],
                "tracking_error_mean": t["error_sum"] / ok if ok else math.nan}

    def _on_training_start(self) -> None:
        if self.per_stride:
            from stable_baselines3.common.logger import TensorBoardOutputFormat

            self._writer = next((f.writer for f in self.logger.output_formats
                                 if isinstance(f, TensorBoardOutputFormat)), None)

    def _draw_held_out(self, n: int, seed: int) -> None:
        """The held-out set: ``n`` feasible pairs of the template."""
        c = self.agent.config
        self.v0, self.target, _ = feasible_pairs(self.agent.params, n, c.speed_min,
                                                 c.speed_max, c.angle_min, c.angle_max,
                                                 seed=seed)

    def _held_out_stats(self) -> Any:
        return agent_stats(self.agent, self.v0, self.target)

    def _count_stride(self, info: dict[str, Any]) -> None:
        self.totals["strides"] += 1
        err = info["tracking_error"]
        fall = str(info.get("status", "")).startswith("fall")
        if math.isfinite(err):
            self._errors.append(float(err))
            self.totals["error_sum"] += float(err)
        else:
            self._failures += 1
            self.totals["failures"] += 1
        if fall:
            self._falls += 1
            self.totals["falls"] += 1
        if self._writer is not None:
            step = self.num_timesteps
            if math.isfinite(err):
                self._writer.add_scalar(f"{self.prefix}/stride_tracking_error_pct",
                                        100.0 * err, step)
            self._writer.add_scalar(f"{self.prefix}/stride_fall", float(fall), step)

    def _log_eval(self, record: dict[str, float]) -> None:
        self.logger.record("eval/tracking_median_pct", 100.0 * record["median"])
        self.logger.record("eval/tracking_p95_pct", 100.0 * record["p95"])
        self.logger.record("eval/tracking_failure_rate", record["failure_rate"])

    def _on_rollout_end(self) -> None:
        p = self.prefix
        if self._errors:
            self.logger.record(f"{p}/tracking_error_pct", 100.0 * float(np.mean(self._errors)))
            self.logger.record(f"{p}/tracking_error_median_pct",
                               100.0 * float(np.median(self._errors)))
        if self._strides:
            self.logger.record(f"{p}/failure_rate", self._failures / self._strides)
            self.logger.record(f"{p}/falls", self._falls)
        self._errors.clear()
        self._failures = 0
        self._falls = 0
        self._strides = 0


class EnergyTrackingCallback(TrackingCallback):
    """:class:`TrackingCallback` for ``ppo_energy``: the held-out set is ``n`` feasible
    queries of the energy-regulating SLIP and ``eval/`` holds the errors of the
    simulated angles from the policy's commanded speed
    (:mod:`slip_gym.agents.evaluation`); the training strides are logged under
    ``slip_energy/`` on the template and ``robot/`` (with the per-stride tags) on a robot
    env (``on_robot``); the set's size and seed from the agent's ``eval_pairs`` and
    ``seed``."""

    def __init__(self, agent: Any, eval_freq: int, on_robot: bool = False) -> None:
        super().__init__(agent, eval_freq, agent.config.eval_pairs, agent.config.seed,
                         prefix="robot" if on_robot else "slip_energy",
                         per_stride=on_robot)

    def _draw_held_out(self, n: int, seed: int) -> None:
        self.queries = feasible_energy_queries(self.agent, n, seed=seed)

    def _held_out_stats(self) -> Any:
        return energy_agent_stats(self.agent, self.queries)


class ProgressCallback(BaseCallback):
    """A tqdm bar over environment steps (SB3's own bar needs ``rich``)."""

    def __init__(self, total: int, disable: bool = False, unit: str = "step",
                 desc: str = "ppo") -> None:
        super().__init__(verbose=0)
        self.total = total
        self.desc = desc
        self.disable = disable
        self.unit = unit
        self.bar: Any = None

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.total, desc=self.desc, unit=self.unit, disable=self.disable)

    def _on_step(self) -> bool:
        if self.bar is not None:
            self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()


class SteeringTrackingCallback(HeldOutCallback):
    """The steering form of :class:`TrackingCallback` for ``ppo_3d``.

    ``slip3d/velocity_error_pct``, ``slip3d/speed_error_pct``,
    ``slip3d/heading_error_deg`` (means of the training strides of each rollout:
    relative velocity-vector error and relative speed error in percent of the target,
    absolute heading error) and ``slip3d/failure_rate``; ``eval/speed_median_pct``,
    ``eval/heading_median_deg`` (and p95, failure rate) of the deterministic policy on
    ``n_targets`` held-out reachable targets every ``eval_freq`` calls.
    """

    stride_key = "velocity_error"

    def __init__(self, agent: Any, eval_freq: int, n_targets: int, seed: int) -> None:
        super().__init__(agent, eval_freq)
        c = agent.config
        self.targets = reachable_targets(agent.params, n_targets, c.speed_min, c.speed_max,
                                         c.angle_min, c.angle_max, c.azimuth_max,
                                         c.heading_max, seed=54321 + seed)
        self._rows: list[tuple[float, float, float]] = []

    def _held_out_stats(self) -> Any:
        return agent_steering_stats(self.agent, *self.targets)

    def _count_stride(self, info: dict[str, Any]) -> None:
        if info["status"] == "ok":
            target = info["target_speed"]
            self._rows.append((info["velocity_error"] / target,
                               abs(info["speed_error"]) / target,
                               abs(info["heading_error"])))
        else:
            self._failures += 1

    def _log_eval(self, record: dict[str, float]) -> None:
        self.logger.record("eval/speed_median_pct", 100.0 * record["speed_median"])
        self.logger.record("eval/speed_p95_pct", 100.0 * record["speed_p95"])
        self.logger.record("eval/heading_median_deg", math.degrees(record["heading_median"]))
        self.logger.record("eval/heading_p95_deg", math.degrees(record["heading_p95"]))
        self.logger.record("eval/failure_rate", record["failure_rate"])

    def _on_rollout_end(self) -> None:
        if self._rows:
            rows = np.asarray(self._rows)
            self.logger.record("slip3d/velocity_error_pct", 100.0 * float(rows[:, 0].mean()))
            self.logger.record("slip3d/speed_error_pct", 100.0 * float(rows[:, 1].mean()))
            self.logger.record("slip3d/heading_error_deg", float(np.degrees(rows[:, 2]).mean()))
        if self._strides:
            self.logger.record("slip3d/failure_rate", self._failures / self._strides)
        self._rows.clear()
        self._failures = 0
        self._strides = 0
