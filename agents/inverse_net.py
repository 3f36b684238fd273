"""``inverse_net``: the paper's supervised inverse return map (Xin et al., section III).

A multilayer perceptron ``alpha = g(v_n, v_n+1)`` trained on return-map samples
(:mod:`agents.dataset`): inputs standardised (``(x - mean) / std``), three hidden
layers 20-50-20 with ReLU and dropout, one linear output (the standardised angle),
MSE loss, Adam, a validation split with early stopping and learning-rate reduction on
plateau, seeded (:func:`slip_gym.agents.mlp.train_mlp`). 2 -> 20 -> 50 -> 20 -> 1 holds
2 151 numbers.

At run time the network is not torch: the weights are exported to one flat float64
vector and answered by the compiled pass of :mod:`slip_gym.agents.mlp` (a few hundred
nanoseconds for one query from Python), tested equal to the torch model (trained in
float32) to float32 round-off. Answers are clipped to the angle bounds.

Loss curves (``train/loss``, ``val/loss``, ``train/lr``) go to TensorBoard when a log
directory is given.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from slip_gym.agents.base import AgentConfig, FootPlacementAgent
from slip_gym.agents.dataset import Dataset, DatasetConfig, generate_dataset
from slip_gym.agents.mlp import (
    MlpTraining,
    NetworkAgent,
    build_torch,
    load_into_torch,
    train_mlp,
)
from slip_gym.slip.params import SlipParams

__all__ = ["InverseNetAgent", "InverseNetConfig"]


@dataclass(frozen=True)
class InverseNetConfig(AgentConfig, MlpTraining):
    """The operating region (:class:`~slip_gym.agents.base.AgentConfig`), how the
    network is trained (:class:`~slip_gym.agents.mlp.MlpTraining`) and ``dataset``:
    :class:`~slip_gym.agents.dataset.DatasetConfig` overrides used when no dataset is
    given to :meth:`InverseNetAgent.train`.
    """

    dataset: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        AgentConfig.__post_init__(self)
        MlpTraining.__post_init__(self)
        DatasetConfig.from_dict(dict(self.dataset), "InverseNetConfig.dataset")

    def dataset_config(self) -> DatasetConfig:
        """The dataset to generate: this agent's bounds unless overridden."""
        base = {
            "speed_min": self.speed_min,
            "speed_max": self.speed_max,
            "angle_min": self.angle_min,
            "angle_max": self.angle_max,
            "target_min": self.speed_min - 0.1,
            "target_max": self.speed_max + 0.1,
            "seed": self.seed,
        }
        return DatasetConfig.from_dict({**base, **dict(self.dataset)})


class InverseNetAgent(NetworkAgent, FootPlacementAgent):
    """The supervised inverse-map network (see the module docstring)."""

    kind: ClassVar[str] = "inverse_net"
    config_class: ClassVar[type[AgentConfig]] = InverseNetConfig
    config: InverseNetConfig

    def __init__(self, params: SlipParams, config: InverseNetConfig) -> None:
        super().__init__(params, config)
        self._torch_state: dict[str, Any] | None = None

    @property
    def n_parameters(self) -> int:
        """Stored numbers of the network (weights and biases)."""
        return self._trained_weights().n_parameters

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
        weights, summary, model = train_mlp(dataset.x, dataset.y, c.training(), log_dir=log_dir,
                                            progress=progress, desc=self.kind)
        self.weights = weights
        self._torch_state = {k: v.clone() for k, v in model.state_dict().items()}
        self.dataset_hash = dataset.hash
        self.info = {"training": summary, "dataset": {
            "counts": dataset.metadata["counts"], "kept": dataset.metadata["kept"],
            "seconds": dataset.metadata["seconds"]}}
        return summary

    def _angle(self, apex_speed: float, target_speed: float) -> float:
        return self._compiled().one(apex_speed, target_speed)

    def _bind_compiled(self) -> None:
        # once trained, one query is the compiled pass itself, with no Python frame
        # between the dispatch and C (before, _angle says the agent is not trained)
        if self._net is None:
            self.__dict__.pop("_angle", None)
        else:
            self._angle = self._net.one  # type: ignore[method-assign]

    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        return self._compiled().many(np.column_stack([apex_speed, target_speed]))

    def torch_model(self) -> Any:
        """The trained torch ``nn.Sequential`` in eval mode, from its own state dict
        (``model.pt``), not from the exported vector: the two are compared in tests."""
        w = self._trained_weights()
        model = build_torch(tuple(int(s) for s in w.sizes), self.config.dropout)
        if self._torch_state is None:
            load_into_torch(model, w)
        else:
            model.load_state_dict(self._torch_state)
        model.eval()
        return model

    def torch_touchdown_angle(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        """The same answer computed by the float32 torch model (unclipped), for the
        equality test (the compiled pass runs the same weights in float64, so the two
        agree to float32 round-off, about 1e-6 rad)."""
        import torch

        w = self._trained_weights()
        x = np.column_stack([np.ravel(apex_speed), np.ravel(target_speed)]).astype(np.float64)
        with torch.no_grad():
            z = self.torch_model()(torch.from_numpy(((x - w.x_mean) / w.x_std).astype(np.float32)))
        return z.numpy()[:, 0].astype(np.float64) * w.y_std + w.y_mean

    def _save_payload(self, directory: Path) -> None:
        super()._save_payload(directory)
        if self._torch_state is not None:
            import torch

            torch.save(self._torch_state, directory / "model.pt")

    def _load_payload(self, directory: Path) -> None:
        super()._load_payload(directory)
        self._torch_state = None
        if (directory / "model.pt").is_file():
            import torch

            self._torch_state = torch.load(directory / "model.pt", weights_only=True)
