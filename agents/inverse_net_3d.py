"""``inverse_net_3d``: the supervised inverse of the spatial map, mirror symmetric by
construction.

The network answers ``[v, v*, dtheta*] -> [alpha, psi]``. The map's mirror symmetry
(``v'`` even, ``dtheta`` odd in ``psi``) is built in: the network ``N`` sees
``(v, v*, |dtheta*|)`` and gives the angle and the azimuth per unit of turn,

    alpha = N_1(v, v*, |dtheta*|),     psi = dtheta* N_2(v, v*, |dtheta*|),

so ``alpha`` is even and ``psi`` odd in ``dtheta*`` exactly, whatever the weights (and
``psi = 0`` for a straight target). ``N_2 ~ 1 / G`` is the inverse steering gain, smooth
where ``psi`` itself would be proportional to the turn.

Training data (:func:`generate_dataset_3d`): apex speeds uniform over the speed range
and actions uniform over the action box are simulated; a sample ``(v, v', |dtheta|) ->
(alpha, psi / dtheta)`` is kept when the stride succeeds, ``v'`` lies within 0.1 m/s of
the speed range, ``|dtheta| <= heading_max`` + 2 degrees, ``|psi|`` is at least 1e-4 rad
(so ``psi / dtheta`` is well conditioned) and the angle is on the increasing branch of
``v'`` (``v'(alpha + 1e-5) > v'(alpha)``, as the planar dataset). The network
(3-20-50-20-2 by default: 2 192 numbers) is fitted by
:func:`slip_gym.agents.mlp.train_mlp` (MSE on the standardised outputs, Adam, early
stopping) and answered in float64 by the compiled pass of :mod:`slip_gym.agents.mlp`;
answers are clipped to the action bounds.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from slip_gym.agents.base import (
    AgentConfig,
    SteeringAgent,
    SteeringConfig,
    check_counts,
    check_sizes,
)
from slip_gym.agents.mlp import MlpTraining, NetworkAgent, train_mlp
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map_3d import return_map_3d_codes

__all__ = ["InverseNet3DAgent", "InverseNet3DConfig", "generate_dataset_3d"]


@dataclass(frozen=True)
class InverseNet3DConfig(SteeringConfig, MlpTraining):
    """The operating region (:class:`~slip_gym.agents.base.SteeringConfig`), how the
    network is trained (:class:`~slip_gym.agents.mlp.MlpTraining`, 80 epochs and a
    600 s cap by default) and the dataset: ``n_samples`` training samples kept,
    ``chunk`` samples simulated per batch."""

    max_epochs: int = 80
    max_train_seconds: float = 600.0
    n_samples: int = 300_000
    chunk: int = 65_536

    def __post_init__(self) -> None:
        SteeringConfig.__post_init__(self)
        MlpTraining.__post_init__(self)
        check_counts(self, 1, "n_samples", "chunk")
        check_sizes(self, n_samples="dataset.samples", chunk="dataset.chunk")


def generate_dataset_3d(params: SlipParams, config: InverseNet3DConfig,
                        progress: bool = True) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Training samples ``x = (v, v', |dtheta|)``, ``y = (alpha, psi / dtheta)`` (see the
    module docstring) and facts about them (counts, seconds, sha256)."""
    from tqdm import tqdm

    c = config
    rng = np.random.default_rng(c.seed)
    t0 = time.perf_counter()
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    have = simulated = 0
    heading_cap = c.heading_max + math.radians(2.0)
    with tqdm(total=c.n_samples, desc="inverse_net_3d data", unit="sample",
              disable=not progress) as bar:
        while have < c.n_samples:
            v = rng.uniform(c.speed_min, c.speed_max, c.chunk)
            a = rng.uniform(c.angle_min, c.angle_max, c.chunk)
            psi = rng.uniform(-c.azimuth_max, c.azimuth_max, c.chunk)
            v1, d1, code = return_map_3d_codes(v, a, psi, params)
            v2, _d2, code2 = return_map_3d_codes(v, a + 1e-5, psi, params)
            simulated += 2 * c.chunk
            keep = ((code == 0) & (v1 >= c.speed_min - 0.1) & (v1 <= c.speed_max + 0.1)
                    & (np.abs(d1) <= heading_cap) & (np.abs(psi) >= 1e-4)
                    & (code2 == 0) & (v2 > v1))
            xs.append(np.column_stack([v[keep], v1[keep], np.abs(d1[keep])]))
            ys.append(np.column_stack([a[keep], psi[keep] / d1[keep]]))
            n_new = int(keep.sum())
            bar.update(min(n_new, c.n_samples - have))
            have += n_new
    x = np.ascontiguousarray(np.concatenate(xs)[:c.n_samples])
    y = np.ascontiguousarray(np.concatenate(ys)[:c.n_samples])
    digest = hashlib.sha256(x.tobytes() + y.tobytes()).hexdigest()
    facts = {"n_samples": int(x.shape[0]), "strides_simulated": simulated,
             "seconds": time.perf_counter() - t0, "sha256": digest}
    return x, y, facts


class InverseNet3DAgent(NetworkAgent, SteeringAgent):
    """The mirror-symmetric inverse network of the spatial map (module docstring)."""

    kind: ClassVar[str] = "inverse_net_3d"
    config_class: ClassVar[type[AgentConfig]] = InverseNet3DConfig
    config: InverseNet3DConfig

    def _output_bounds(self) -> tuple[Any, Any]:
        # the angle output is clipped to its bounds; psi = dtheta* N_2 is clipped after
        c = self.config
        return [c.angle_min, -math.inf], [c.angle_max, math.inf]

    def train(self, log_dir: str | Path | None = None, progress: bool = True) -> dict[str, Any]:
        """Generate the dataset and fit the network; returns the training summary."""
        c = self.config
        x, y, facts = generate_dataset_3d(self.params, c, progress=progress)
        weights, summary, _model = train_mlp(x, y, c.training(), log_dir=log_dir,
                                             progress=progress, desc=self.kind)
        self.weights = weights
        self.dataset_hash = facts["sha256"]
        self.info = {"training": summary, "dataset": facts}
        return summary

    def _action(self, apex_speed: float, target_speed: float,
                target_heading_change: float) -> tuple[float, float]:
        angle, per_turn = self._compiled().one(apex_speed, target_speed,
                                               abs(target_heading_change))
        p_max = self.config.azimuth_max
        return angle, min(max(target_heading_change * per_turn, -p_max), p_max)

    def _actions(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                 target_heading_change: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = self._compiled().many(
            np.column_stack([apex_speed, target_speed, np.abs(target_heading_change)]))
        p_max = self.config.azimuth_max
        return out[:, 0], np.clip(target_heading_change * out[:, 1], -p_max, p_max)

    def _load_payload(self, directory: Path) -> None:
        weights = self._read_weights(directory)
        sizes = tuple(int(s) for s in weights.sizes)
        expect = (3, *self.config.hidden, 2)
        if sizes != expect or weights.theta.shape[0] != sum(
                sizes[i] * sizes[i + 1] + sizes[i + 1] for i in range(len(sizes) - 1)):
            raise ValueError(f"{directory}: network {sizes} does not match the config {expect}")
        if not np.all(np.isfinite(weights.theta)):
            raise ValueError(f"{directory}: weights hold non-finite values")
        self.weights = weights
