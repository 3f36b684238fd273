"""``inverse_net``: the paper's supervised inverse return map (Xin et al., section III).

A multilayer perceptron ``alpha = g(v_n, v_n+1)`` trained on return-map samples
(:mod:`agents.dataset`): inputs standardised (``(x - mean) / std``), three hidden
layers 20-50-20 with ReLU and dropout, one linear output (the standardised angle),
MSE loss, Adam, a validation split with early stopping and learning-rate reduction on
plateau, seeded. 2 -> 20 -> 50 -> 20 -> 1 holds 2 151 numbers.

At run time the network is not torch: the weights are exported to one flat float64
vector and evaluated in float64 by a compiled loop (:func:`mlp_forward`), a few
microseconds per query, tested equal to the torch model (trained in float32) to float32
round-off. Answers are clipped to the angle bounds.

Loss curves (``train/loss``, ``val/loss``, ``train/lr``) go to TensorBoard when a log
directory is given.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numba as nb
import numpy as np

from slip_gym.agents.base import (
    AgentConfig,
    FootPlacementAgent,
    as_scalar,
    nan_where_not_finite,
)
from slip_gym.agents.dataset import Dataset, DatasetConfig, generate_dataset
from slip_gym.slip.params import SlipParams

__all__ = [
    "PAPER_SIZES",
    "InverseNetAgent",
    "InverseNetConfig",
    "MlpWeights",
    "mlp_forward",
    "train_mlp",
]


@dataclass(frozen=True)
class InverseNetConfig(AgentConfig):
    """Network and training options.

    ``hidden``: hidden-layer widths; ``dropout``: drop probability after each hidden
    ReLU (training only); ``learning_rate`` for Adam; ``batch_size``; ``max_epochs``;
    ``patience``: epochs without validation improvement before stopping;
    ``lr_patience``/``lr_factor``: plateau schedule; ``val_fraction``: held-out share;
    ``max_train_seconds``: wall-clock cap of the training loop; ``torch_threads``;
    ``seed``; ``dataset``: :class:`~agents.dataset.DatasetConfig` overrides used when
    no dataset is given to :meth:`InverseNetAgent.train`.
    """

    hidden: tuple[int, ...] = (20, 50, 20)
    dropout: float = 0.0
    learning_rate: float = 3e-3
    batch_size: int = 1024
    max_epochs: int = 400
    patience: int = 20
    lr_patience: int = 4
    lr_factor: float = 0.5
    min_lr: float = 1e-5
    val_fraction: float = 0.1
    max_train_seconds: float = 110.0
    torch_threads: int = 1
    seed: int = 0
    dataset: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if not self.hidden or min(self.hidden) < 1:
            raise ValueError(
                f"InverseNetConfig.hidden must be positive widths, got {self.hidden!r}"
            )
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"InverseNetConfig.dropout must be in [0, 1), got {self.dropout!r}")
        if not 0.0 < self.val_fraction < 1.0:
            raise ValueError("InverseNetConfig.val_fraction must be in (0, 1)")
        if self.learning_rate <= 0 or self.batch_size < 1 or self.max_epochs < 1:
            raise ValueError("InverseNetConfig: learning_rate, batch_size, max_epochs must be > 0")
        DatasetConfig.from_dict(dict(self.dataset), "InverseNetConfig.dataset")

    def dataset_config(self) -> DatasetConfig:
        """The dataset to generate: this agent's bounds unless overridden."""
        base = {
            "speed_min": self.speed_min,
            "speed_max": self.speed_max,
            "angle_min_deg": self.angle_min_deg,
            "angle_max_deg": self.angle_max_deg,
            "target_min": self.speed_min - 0.1,
            "target_max": self.speed_max + 0.1,
            "seed": self.seed,
        }
        return DatasetConfig.from_dict({**base, **dict(self.dataset)})


@dataclass
class MlpWeights:
    """A ReLU MLP in the layout :func:`mlp_forward` reads.

    ``sizes`` (L+1,) int64 layer widths; ``theta``: for each layer the transposed
    weight matrix (in, out) row-major, then the bias; ``x_mean``/``x_std`` input standardisation;
    ``y_mean``/``y_std`` output de-standardisation (floats for one output, arrays of
    the output width for several).
    """

    sizes: np.ndarray
    theta: np.ndarray
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: float | np.ndarray
    y_std: float | np.ndarray

    @property
    def n_parameters(self) -> int:
        """Weights and biases (the standardisation constants are not counted)."""
        return int(self.theta.shape[0])

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {
            "sizes": self.sizes, "theta": self.theta, "x_mean": self.x_mean,
            "x_std": self.x_std, "y_mean": np.array(self.y_mean), "y_std": np.array(self.y_std),
        }

    @classmethod
    def from_arrays(cls, data: Any) -> MlpWeights:
        return cls(
            sizes=np.ascontiguousarray(data["sizes"], np.int64),
            theta=np.ascontiguousarray(data["theta"], np.float64),
            x_mean=np.ascontiguousarray(data["x_mean"], np.float64),
            x_std=np.ascontiguousarray(data["x_std"], np.float64),
            y_mean=_float_or_array(data["y_mean"]),
            y_std=_float_or_array(data["y_std"]),
        )


def _float_or_array(value: Any) -> float | np.ndarray:
    arr = np.asarray(value, np.float64)
    return float(arr) if arr.ndim == 0 else np.ascontiguousarray(arr)


@nb.njit(cache=True, inline="always")
def _layers(a, b, theta, sizes):
    """Run the standardised input in ``a`` through the layers; returns the buffer whose
    first ``sizes[-1]`` entries hold the output.

    Weights are stored transposed, (in, out) row-major, so the inner loop runs over
    contiguous outputs and vectorises.
    """
    n_layers = sizes.shape[0] - 1
    off = 0
    for layer in range(n_layers):
        n_in = sizes[layer]
        n_out = sizes[layer + 1]
        bias = off + n_in * n_out
        for o in range(n_out):
            b[o] = theta[bias + o]
        for q in range(n_in):
            aq = a[q]
            row = off + q * n_out
            for o in range(n_out):
                b[o] += theta[row + o] * aq
        if layer < n_layers - 1:
            for o in range(n_out):
                if b[o] < 0.0:
                    b[o] = 0.0
        off = bias + n_out
        a, b = b, a
    return a


@nb.njit(cache=True, nogil=True)
def _forward(x, x_mean, x_std, theta, sizes, y_mean, y_std, lo, hi, out):
    """out[i] = clip(MLP(x[i]), lo, hi) for x (n, d)."""
    width = 0
    for s in sizes:
        width = max(width, s)
    a = np.empty(width)
    b = np.empty(width)
    for i in range(x.shape[0]):
        for j in range(sizes[0]):
            a[j] = (x[i, j] - x_mean[j]) / x_std[j]
        y = _layers(a, b, theta, sizes)[0] * y_std + y_mean
        out[i] = min(max(y, lo), hi)


@nb.njit(cache=True)
def _forward_pair(v, t, x_mean, x_std, theta, sizes, y_mean, y_std, lo, hi):
    """The network on one (v, t) pair of a 2-input net of width <= 64."""
    a = np.empty(64)
    b = np.empty(64)
    a[0] = (v - x_mean[0]) / x_std[0]
    a[1] = (t - x_mean[1]) / x_std[1]
    y = _layers(a, b, theta, sizes)[0] * y_std + y_mean
    return min(max(y, lo), hi)


try:  # the C single-query pass (agents/_mlp.c), built on install
    from slip_gym.agents._mlp import PaperNet as _PaperNet
except ImportError:  # pragma: no cover - not built: numba's _forward_paper serves
    _PaperNet = None

#: The paper's architecture; a forward pass specialised to it (constant loop bounds
#: let the compiler unroll and vectorise) halves the single-query latency.
PAPER_SIZES = (2, 20, 50, 20, 1)
_PAPER_OFFSETS = (0, 60, 1110, 2130)
_PAPER_LAYERS = (0, 1, 2, 3)


#: Layout of the packed vector of :func:`_forward_paper`: 8 constants, then theta.
_PACK_HEAD = 8


@nb.njit(cache=True)
def _forward_paper(v, t, packed):
    """:func:`_forward_pair` for the 2-20-50-20-1 network, all numbers in one vector
    ``[x_mean (2), x_std (2), y_mean, y_std, lo, hi, theta...]`` (one argument to
    unbox per call instead of six)."""
    a = np.empty(64)
    b = np.empty(64)
    a[0] = (v - packed[0]) / packed[2]
    a[1] = (t - packed[1]) / packed[3]
    for layer in nb.literal_unroll(_PAPER_LAYERS):
        n_in = PAPER_SIZES[layer]
        n_out = PAPER_SIZES[layer + 1]
        off = _PAPER_OFFSETS[layer] + _PACK_HEAD
        bias = off + n_in * n_out
        for o in range(n_out):
            b[o] = packed[bias + o]
        for q in range(n_in):
            aq = a[q]
            for o in range(n_out):
                b[o] += packed[off + q * n_out + o] * aq
        if layer < 3:
            for o in range(n_out):
                a[o] = b[o] if b[o] > 0.0 else 0.0
    y = b[0] * packed[5] + packed[4]
    return min(max(y, packed[6]), packed[7])


def mlp_forward(weights: MlpWeights, x: np.ndarray, lo: float = -np.inf,
                hi: float = np.inf) -> np.ndarray:
    """Evaluate the exported network on ``x`` (n, d); returns (n,) float64."""
    x = np.ascontiguousarray(x, np.float64)
    out = np.empty(x.shape[0])
    w = weights
    _forward(x, w.x_mean, w.x_std, w.theta, w.sizes, w.y_mean, w.y_std, lo, hi, out)
    return out


def _build_torch(sizes: tuple[int, ...], dropout: float) -> Any:
    """The torch network (float32, as trained)."""
    import torch.nn as nn

    layers: list[Any] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
            if dropout > 0.0:
                layers.append(nn.Dropout(dropout))
    return nn.Sequential(*layers)


def _export(model: Any, sizes: tuple[int, ...], x_mean: np.ndarray, x_std: np.ndarray,
            y_mean: float | np.ndarray, y_std: float | np.ndarray) -> MlpWeights:
    import torch.nn as nn

    parts = []
    for module in model:
        if isinstance(module, nn.Linear):
            parts.append(module.weight.detach().cpu().numpy().astype(np.float64).T.ravel())
            parts.append(module.bias.detach().cpu().numpy().astype(np.float64).ravel())
    return MlpWeights(
        sizes=np.asarray(sizes, np.int64), theta=np.ascontiguousarray(np.concatenate(parts)),
        x_mean=np.asarray(x_mean, np.float64), x_std=np.asarray(x_std, np.float64),
        y_mean=_float_or_array(y_mean), y_std=_float_or_array(y_std),
    )


def _load_theta(model: Any, weights: MlpWeights) -> None:
    import torch
    import torch.nn as nn

    off = 0
    sizes = weights.sizes
    li = 0
    with torch.no_grad():
        for module in model:
            if isinstance(module, nn.Linear):
                n_in, n_out = int(sizes[li]), int(sizes[li + 1])
                w = weights.theta[off:off + n_in * n_out].reshape(n_in, n_out).T.copy()
                off += n_in * n_out
                b = weights.theta[off:off + n_out]
                off += n_out
                module.weight.copy_(torch.from_numpy(w.astype(np.float32)))
                module.bias.copy_(torch.from_numpy(b.astype(np.float32)))
                li += 1


def train_mlp(
    x: np.ndarray,
    y: np.ndarray,
    hidden: tuple[int, ...] = (20, 50, 20),
    dropout: float = 0.0,
    learning_rate: float = 3e-3,
    batch_size: int = 1024,
    max_epochs: int = 400,
    patience: int = 20,
    lr_patience: int = 4,
    lr_factor: float = 0.5,
    min_lr: float = 1e-5,
    val_fraction: float = 0.1,
    max_train_seconds: float = 110.0,
    seed: int = 0,
    torch_threads: int = 1,
    log_dir: str | Path | None = None,
    progress: bool = True,
) -> tuple[MlpWeights, dict[str, Any], Any]:
    """Fit ``y ~ MLP(x)`` with MSE and Adam; returns the best-validation weights, a
    training summary (epochs, seconds, losses in standardised units, stop reason) and
    the torch model (eval mode). ``y`` is (n,) for one output or (n, k) for k, each
    column standardised on its own."""
    import torch
    from tqdm import tqdm

    torch.set_num_threads(max(1, int(torch_threads)))
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    n = y.shape[0]
    perm = rng.permutation(n)
    n_val = max(1, round(val_fraction * n))
    val_idx, tr_idx = perm[:n_val], perm[n_val:]
    x_mean = x[tr_idx].mean(axis=0)
    x_std = x[tr_idx].std(axis=0)
    x_std[x_std == 0.0] = 1.0
    if y.ndim == 1:
        y_mean: float | np.ndarray = float(y[tr_idx].mean())
        y_std: float | np.ndarray = float(y[tr_idx].std()) or 1.0
        yt = torch.from_numpy(((y - y_mean) / y_std).astype(np.float32)).unsqueeze(1)
    else:
        y_mean = y[tr_idx].mean(axis=0)
        y_std = y[tr_idx].std(axis=0)
        y_std[y_std == 0.0] = 1.0
        yt = torch.from_numpy(((y - y_mean) / y_std).astype(np.float32))
    xt = torch.from_numpy(((x - x_mean) / x_std).astype(np.float32))
    x_tr, y_tr, x_val, y_val = xt[tr_idx], yt[tr_idx], xt[val_idx], yt[val_idx]
    sizes = (x.shape[1], *hidden, 1 if y.ndim == 1 else y.shape[1])
    model = _build_torch(sizes, dropout)
    opt = torch.optim.Adam(model.parameters(), lr=learning_rate)
    sched = torch.optim.lr_scheduler.ReduceLROnPlateau(
        opt, factor=lr_factor, patience=lr_patience, min_lr=min_lr
    )
    writer = None
    if log_dir is not None:
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(str(log_dir))
    best = math.inf
    best_state = None
    stale = 0
    reason = "max_epochs"
    t0 = time.perf_counter()
    loss_fn = torch.nn.MSELoss()
    n_tr = x_tr.shape[0]
    gen = torch.Generator().manual_seed(seed)
    bar = tqdm(range(max_epochs), desc=f"inverse_net seed {seed}", unit="epoch",
               disable=not progress)
    epoch = 0
    train_loss = math.nan
    for epoch in bar:
        model.train()
        order = torch.randperm(n_tr, generator=gen)
        total = 0.0
        out_of_time = False
        for start in range(0, n_tr, batch_size):
            if time.perf_counter() - t0 > max_train_seconds:
                out_of_time = True  # the cap holds even when an epoch is slow
                break
            idx = order[start:start + batch_size]
            opt.zero_grad(set_to_none=True)
            loss = loss_fn(model(x_tr[idx]), y_tr[idx])
            loss.backward()
            opt.step()
            total += float(loss.detach()) * idx.shape[0]
        train_loss = total / max(1, min(n_tr, start + batch_size))
        model.eval()
        with torch.no_grad():
            val_loss = float(loss_fn(model(x_val), y_val))
        sched.step(val_loss)
        lr = opt.param_groups[0]["lr"]
        if writer is not None:
            writer.add_scalar("train/loss", train_loss, epoch)
            writer.add_scalar("val/loss", val_loss, epoch)
            writer.add_scalar("train/lr", lr, epoch)
        bar.set_postfix(val=f"{val_loss:.2e}", lr=f"{lr:.1e}")
        if val_loss < best * (1.0 - 1e-4):
            best = val_loss
            best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
            stale = 0
        else:
            stale += 1
        if stale >= patience:
            reason = "early_stopping"
            break
        if out_of_time or time.perf_counter() - t0 > max_train_seconds:
            reason = "time_limit"
            break
    bar.close()
    if writer is not None:
        writer.close()
    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()
    weights = _export(model, sizes, x_mean, x_std, y_mean, y_std)
    summary = {
        "epochs": epoch + 1,
        "seconds": time.perf_counter() - t0,
        "best_val_mse_std": best,
        "val_rmse_rad": (math.sqrt(best) * y_std if y.ndim == 1
                         else (math.sqrt(best) * np.asarray(y_std)).tolist()),
        "last_train_mse_std": train_loss,
        "stop_reason": reason,
        "n_train": int(n_tr),
        "n_val": int(n_val),
        "n_parameters": weights.n_parameters,
    }
    return weights, summary, model


class InverseNetAgent(FootPlacementAgent):
    """The supervised inverse-map network (see the module docstring)."""

    kind: ClassVar[str] = "inverse_net"
    config_class: ClassVar[type[AgentConfig]] = InverseNetConfig
    config: InverseNetConfig

    def __init__(self, params: SlipParams, config: InverseNetConfig) -> None:
        super().__init__(params, config)
        self._torch_state: dict[str, Any] | None = None
        self.weights = None

    @property
    def weights(self) -> MlpWeights | None:
        """The exported network (None until trained or loaded)."""
        return self._weights_value

    @weights.setter
    def weights(self, value: MlpWeights | None) -> None:
        self._weights_value = value
        #: (v, t) -> angle for two Python floats: the C pass (agents/_mlp.c) for the
        #: paper's shape, a compiled (numba) one for other 2-input nets of width <= 64.
        self._single: Any = None
        if value is None:
            return
        c = self.config
        if tuple(int(s) for s in value.sizes) == PAPER_SIZES:
            head = [*value.x_mean, *value.x_std, value.y_mean, value.y_std,
                    c.angle_min, c.angle_max]
            packed = np.concatenate([np.asarray(head, np.float64), value.theta])
            if _PaperNet is not None:
                self._single = _PaperNet(packed).angle
            else:
                self._single = lambda v, t, p=packed: _forward_paper(v, t, p)
        elif value.sizes[0] == 2 and int(value.sizes.max()) <= 64:
            args = (value.x_mean, value.x_std, value.theta, value.sizes, value.y_mean,
                    value.y_std, c.angle_min, c.angle_max)
            self._single = lambda v, t, args=args: _forward_pair(v, t, *args)

    @property
    def n_parameters(self) -> int:
        """Stored numbers of the network (weights and biases)."""
        return self._weights().n_parameters

    @property
    def stored_numbers(self) -> int:
        return self.n_parameters

    def training_facts(self) -> dict[str, float | None]:
        training = self.info.get("training", {})
        return {"train_samples": training.get("n_train"),
                "train_seconds": training.get("seconds")}

    def _weights(self) -> MlpWeights:
        if self.weights is None:
            raise RuntimeError("inverse_net is not trained: call train() or agents.load()")
        return self.weights

    def train(
        self,
        dataset: Dataset | None = None,
        log_dir: str | Path | None = None,
        progress: bool = True,
    ) -> dict[str, Any]:
        """Fit on ``dataset`` (default: generate ``config.dataset_config()``)."""
        c = self.config
        if dataset is None:
            dataset = generate_dataset(self.params, c.dataset_config(), progress=progress)
        elif dataset.metadata.get("slip_params") != self.params.as_dict():
            raise ValueError(
                f"dataset was generated for SLIP parameters {dataset.metadata.get('slip_params')} "
                f"but this agent serves {self.params.as_dict()}"
            )
        if dataset.x.shape[1] != 2:
            raise ValueError(f"inverse_net needs 2 inputs, the dataset has {dataset.x.shape[1]}")
        weights, summary, model = train_mlp(
            dataset.x, dataset.y, hidden=c.hidden, dropout=c.dropout,
            learning_rate=c.learning_rate, batch_size=c.batch_size, max_epochs=c.max_epochs,
            patience=c.patience, lr_patience=c.lr_patience, lr_factor=c.lr_factor,
            min_lr=c.min_lr, val_fraction=c.val_fraction,
            max_train_seconds=c.max_train_seconds, seed=c.seed,
            torch_threads=c.torch_threads, log_dir=log_dir, progress=progress,
        )
        self.weights = weights
        self._torch_state = {k: v.clone() for k, v in model.state_dict().items()}
        self.dataset_hash = dataset.hash
        self.info = {"training": summary, "dataset": {
            "counts": dataset.metadata["counts"], "kept": dataset.metadata["kept"],
            "seconds": dataset.metadata["seconds"]}}
        return summary

    def touchdown_angle(
        self, apex_speed: np.ndarray | float, target_speed: np.ndarray | float
    ) -> np.ndarray | float:
        single = self._single
        vs, ts = as_scalar(apex_speed), as_scalar(target_speed)
        scalar = vs is not None and ts is not None
        if scalar and single is not None:
            if not (math.isfinite(vs) and math.isfinite(ts)):
                return math.nan
            return single(vs, ts)
        w = self._weights()
        c = self.config
        v, t = np.broadcast_arrays(np.asarray(apex_speed, np.float64),
                                   np.asarray(target_speed, np.float64))
        x = np.column_stack([v.ravel(), t.ravel()])
        out = np.empty(x.shape[0])
        _forward(x, w.x_mean, w.x_std, w.theta, w.sizes, w.y_mean, w.y_std,
                 c.angle_min, c.angle_max, out)
        out = nan_where_not_finite(x[:, 0], x[:, 1], out)
        return float(out[0]) if scalar else out.reshape(v.shape)

    def torch_model(self) -> Any:
        """The trained torch ``nn.Sequential`` in eval mode, from its own state dict
        (``model.pt``), not from the exported vector: the two are compared in tests."""
        w = self._weights()
        model = _build_torch(tuple(int(s) for s in w.sizes), self.config.dropout)
        if self._torch_state is None:
            _load_theta(model, w)
        else:
            model.load_state_dict(self._torch_state)
        model.eval()
        return model

    def torch_touchdown_angle(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        """The same answer computed by the float32 torch model (unclipped), for the
        equality test (the compiled pass runs the same weights in float64, so the two
        agree to float32 round-off, about 1e-6 rad)."""
        import torch

        w = self._weights()
        x = np.column_stack([np.ravel(apex_speed), np.ravel(target_speed)]).astype(np.float64)
        with torch.no_grad():
            z = self.torch_model()(torch.from_numpy(((x - w.x_mean) / w.x_std).astype(np.float32)))
        return z.numpy()[:, 0].astype(np.float64) * w.y_std + w.y_mean

    def _save_payload(self, directory: Path) -> None:
        np.savez(directory / "weights.npz", **self._weights().as_arrays())
        if self._torch_state is not None:
            import torch

            torch.save(self._torch_state, directory / "model.pt")

    def _load_payload(self, directory: Path) -> None:
        with np.load(directory / "weights.npz", allow_pickle=False) as data:
            self.weights = MlpWeights.from_arrays(data)
        self._torch_state = None
        if (directory / "model.pt").is_file():
            import torch

            self._torch_state = torch.load(directory / "model.pt", weights_only=True)
