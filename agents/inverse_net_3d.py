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
:func:`slip_gym.agents.inverse_net.train_mlp` (MSE on the standardised outputs, Adam,
early stopping) and evaluated in float64 by a compiled loop; answers are clipped to the
action bounds.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numba as nb
import numpy as np

from slip_gym.agents.base import (
    AgentConfig,
    SteeringAgent,
    SteeringConfig,
    nan_action_where_not_finite,
    steering_scalars,
)
from slip_gym.agents.inverse_net import MlpWeights, _layers, train_mlp
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map_3d import return_map_3d_codes

__all__ = ["InverseNet3DAgent", "InverseNet3DConfig", "generate_dataset_3d"]


@dataclass(frozen=True)
class InverseNet3DConfig(SteeringConfig):
    """Network, training and dataset options (the training ones as ``inverse_net``'s);
    ``n_samples``: training samples kept; ``chunk``: samples simulated per batch."""

    hidden: tuple[int, ...] = (20, 50, 20)
    learning_rate: float = 3e-3
    batch_size: int = 1024
    max_epochs: int = 80
    patience: int = 20
    lr_patience: int = 4
    lr_factor: float = 0.5
    min_lr: float = 1e-5
    val_fraction: float = 0.1
    max_train_seconds: float = 600.0
    torch_threads: int = 1
    seed: int = 0
    n_samples: int = 300_000
    chunk: int = 65_536

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if not self.hidden or min(self.hidden) < 1 or max(self.hidden) > 64:
            raise ValueError(
                f"InverseNet3DConfig.hidden must be widths in [1, 64], got {self.hidden!r}")
        if not 0.0 < self.val_fraction < 1.0:
            raise ValueError("InverseNet3DConfig.val_fraction must be in (0, 1)")
        for name in ("batch_size", "max_epochs", "n_samples", "chunk", "torch_threads"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"InverseNet3DConfig.{name} must be an int >= 1, got {value!r}")
        if not self.learning_rate > 0.0:
            raise ValueError("InverseNet3DConfig.learning_rate must be positive")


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


@nb.njit(cache=True)
def _forward_one(v, t, d, x_mean, x_std, theta, sizes, y_mean, y_std, a_lo, a_hi, p_max,
                 a, b):
    """(alpha, psi) for one query through the exported network."""
    a[0] = (v - x_mean[0]) / x_std[0]
    a[1] = (t - x_mean[1]) / x_std[1]
    a[2] = (abs(d) - x_mean[2]) / x_std[2]
    out = _layers(a, b, theta, sizes)
    angle = out[0] * y_std[0] + y_mean[0]
    azimuth = d * (out[1] * y_std[1] + y_mean[1])
    return min(max(angle, a_lo), a_hi), min(max(azimuth, -p_max), p_max)


@nb.njit(cache=True, nogil=True)
def _forward_many(v, t, d, x_mean, x_std, theta, sizes, y_mean, y_std, a_lo, a_hi, p_max,
                  out_a, out_p):
    width = 0
    for s in sizes:
        width = max(width, s)
    a = np.empty(width)
    b = np.empty(width)
    for i in range(v.shape[0]):
        out_a[i], out_p[i] = _forward_one(v[i], t[i], d[i], x_mean, x_std, theta, sizes,
                                          y_mean, y_std, a_lo, a_hi, p_max, a, b)


@nb.njit(cache=True)
def _forward_scalar(v, t, d, x_mean, x_std, theta, sizes, y_mean, y_std, a_lo, a_hi, p_max):
    a = np.empty(64)
    b = np.empty(64)
    return _forward_one(v, t, d, x_mean, x_std, theta, sizes, y_mean, y_std, a_lo, a_hi,
                        p_max, a, b)


class InverseNet3DAgent(SteeringAgent):
    """The mirror-symmetric inverse network of the spatial map (module docstring)."""

    kind: ClassVar[str] = "inverse_net_3d"
    config_class: ClassVar[type[AgentConfig]] = InverseNet3DConfig
    config: InverseNet3DConfig

    def __init__(self, params: SlipParams, config: InverseNet3DConfig) -> None:
        super().__init__(params, config)
        self.weights: MlpWeights | None = None

    def _args(self) -> tuple[Any, ...]:
        w = self.weights
        if w is None:
            raise RuntimeError("inverse_net_3d is not trained: call train() or agents.load()")
        c = self.config
        return (w.x_mean, w.x_std, w.theta, w.sizes, np.asarray(w.y_mean, np.float64),
                np.asarray(w.y_std, np.float64), c.angle_min, c.angle_max, c.azimuth_max)

    @property
    def stored_numbers(self) -> int:
        """Weights and biases of the network."""
        return 0 if self.weights is None else self.weights.n_parameters

    def training_facts(self) -> dict[str, float | None]:
        training = self.info.get("training", {})
        return {"train_samples": training.get("n_train"),
                "train_seconds": training.get("seconds")}

    def train(self, log_dir: str | Path | None = None, progress: bool = True) -> dict[str, Any]:
        """Generate the dataset and fit the network; returns the training summary."""
        c = self.config
        x, y, facts = generate_dataset_3d(self.params, c, progress=progress)
        weights, summary, _model = train_mlp(
            x, y, hidden=c.hidden, dropout=0.0, learning_rate=c.learning_rate,
            batch_size=c.batch_size, max_epochs=c.max_epochs, patience=c.patience,
            lr_patience=c.lr_patience, lr_factor=c.lr_factor, min_lr=c.min_lr,
            val_fraction=c.val_fraction, max_train_seconds=c.max_train_seconds, seed=c.seed,
            torch_threads=c.torch_threads, log_dir=log_dir, progress=progress,
        )
        self.weights = weights
        self.dataset_hash = facts["sha256"]
        self.info = {"training": summary, "dataset": facts}
        return summary

    def touchdown_action(
        self,
        apex_speed: np.ndarray | float,
        target_speed: np.ndarray | float,
        target_heading_change: np.ndarray | float,
    ) -> tuple[np.ndarray | float, np.ndarray | float]:
        args = self._args()
        scalars = steering_scalars(apex_speed, target_speed, target_heading_change)
        if scalars is not None:
            if not all(map(math.isfinite, scalars)):
                return math.nan, math.nan
            v, t, d = scalars
            return _forward_scalar(v, t, d, *args)
        v, t, d = np.broadcast_arrays(np.asarray(apex_speed, np.float64),
                                      np.asarray(target_speed, np.float64),
                                      np.asarray(target_heading_change, np.float64))
        flat = [np.ascontiguousarray(q).ravel() for q in (v, t, d)]
        out_a = np.empty(flat[0].shape[0])
        out_p = np.empty(flat[0].shape[0])
        _forward_many(*flat, *args, out_a, out_p)
        out_a, out_p = nan_action_where_not_finite(tuple(flat), out_a, out_p)
        return out_a.reshape(v.shape), out_p.reshape(v.shape)

    def _save_payload(self, directory: Path) -> None:
        if self.weights is None:
            raise RuntimeError("inverse_net_3d is not trained: nothing to save")
        np.savez(directory / "weights.npz", **self.weights.as_arrays())

    def _load_payload(self, directory: Path) -> None:
        with np.load(directory / "weights.npz", allow_pickle=False) as data:
            weights = MlpWeights.from_arrays(data)
        sizes = tuple(int(s) for s in weights.sizes)
        expect = (3, *self.config.hidden, 2)
        if sizes != expect or weights.theta.shape[0] != sum(
                sizes[i] * sizes[i + 1] + sizes[i + 1] for i in range(len(sizes) - 1)):
            raise ValueError(f"{directory}: network {sizes} does not match the config {expect}")
        if not np.all(np.isfinite(weights.theta)):
            raise ValueError(f"{directory}: weights hold non-finite values")
        self.weights = weights
