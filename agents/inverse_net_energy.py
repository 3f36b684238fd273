"""``inverse_net_energy``: a network ``alpha = g(v, v*, E)`` for the energy-regulating SLIP.

The network of :mod:`slip_gym.agents.inverse_net` (inputs standardised, hidden layers
20-50-20 with ReLU, one linear output, MSE, Adam, early stopping; trained by
:func:`slip_gym.agents.mlp.train_mlp`) with three inputs: the apex speed, the target
speed and the current energy ``E``, which enters as the apex height it gives,
``y = (E - m v^2/2) / (m g)`` (the same information, on the scale of the other inputs).
3 -> 20 -> 50 -> 20 -> 1 holds 2 171 numbers.

Training samples: ``n_samples`` apexes ``(v, y)`` and targets ``v*`` drawn uniformly from
``[speed_min, speed_max]^2 x [h* - height_span, h* + height_span]`` (seeded), each
labelled with the :mod:`deadbeat_energy <slip_gym.agents.deadbeat_energy>` angle of the
policy's stride; the samples the deadbeat does not reach are left out. From
``[v, v*]`` alone the apex is taken at ``h*``. Answers are clipped to the angle bounds.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from slip_gym.agents.base import AgentConfig, check_counts, check_sizes
from slip_gym.agents.deadbeat_energy import REACHED, DeadbeatEnergyConfig, EnergyAgent
from slip_gym.agents.mlp import MlpTraining, NetworkAgent, train_mlp

__all__ = ["InverseNetEnergyAgent", "InverseNetEnergyConfig"]


@dataclass(frozen=True)
class InverseNetEnergyConfig(DeadbeatEnergyConfig, MlpTraining):
    """The operating region and the policy (:class:`DeadbeatEnergyConfig`, whose solver
    options label the samples), how the network is trained (:class:`MlpTraining`), and
    the samples: ``n_samples`` drawn, apex heights ``h* +- height_span`` [m]."""

    n_samples: int = 20_000
    height_span: float = 0.02

    def __post_init__(self) -> None:
        DeadbeatEnergyConfig.__post_init__(self)
        MlpTraining.__post_init__(self)
        check_counts(self, 100, "n_samples")
        check_sizes(self, n_samples="dataset.samples")
        if not self.height_span > 0.0:
            raise ValueError(f"InverseNetEnergyConfig.height_span must be positive, got "
                             f"{self.height_span!r}")


class InverseNetEnergyAgent(NetworkAgent, EnergyAgent):
    """The network of the energy-regulating SLIP (see the module docstring)."""

    kind: ClassVar[str] = "inverse_net_energy"
    config_class: ClassVar[type[AgentConfig]] = InverseNetEnergyConfig
    config: InverseNetEnergyConfig

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """The training inputs ``(n, 3)`` ``[v, v*, y]`` and deadbeat angles ``(n,)`` (the
        reached samples of ``n_samples`` seeded draws)."""
        c = self.config
        rng = np.random.default_rng(c.seed)
        v = rng.uniform(c.speed_min, c.speed_max, c.n_samples)
        target = rng.uniform(c.speed_min, c.speed_max, c.n_samples)
        y = rng.uniform(c.apex_height - c.height_span, c.apex_height + c.height_span,
                        c.n_samples)
        res = self.solve(v, target, self.energy_of(v, y))
        keep = res.outcome == REACHED
        return np.column_stack([v, target, y])[keep], res.angle[keep]

    def train(self, log_dir: str | Path | None = None, progress: bool = True) -> dict[str, Any]:
        """Label the samples and fit the network; returns the training summary."""
        t0 = time.perf_counter()
        x, y = self.samples()
        label_seconds = time.perf_counter() - t0
        weights, summary, _ = train_mlp(x, y, self.config.training(), log_dir=log_dir,
                                        progress=progress, desc=self.kind)
        self.weights = weights
        self.dataset_hash = hashlib.sha256(x.tobytes() + y.tobytes()).hexdigest()
        self.info = {"training": summary, "samples": {
            "drawn": self.config.n_samples, "kept": int(y.shape[0]),
            "seconds": label_seconds}}
        return summary

    def _angles_at_energy(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                          energy: np.ndarray) -> np.ndarray:
        y = self.apex_height_of(apex_speed, energy)
        return self._compiled().many(np.column_stack([apex_speed, target_speed, y]))

    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        y = np.full(apex_speed.shape[0], self.config.apex_height)
        return self._compiled().many(np.column_stack([apex_speed, target_speed, y]))

    def _angle(self, apex_speed: float, target_speed: float) -> float:
        return self._compiled().one(apex_speed, target_speed, self.config.apex_height)
