"""The foot-placement agent interface, agent configs and the saved-agent format.

A planar agent (:class:`FootPlacementAgent`) maps a flight apex
``[apex_speed, target_speed]`` (m/s) to a touchdown angle (rad, from the horizontal
ground, in the running direction); a steering agent (:class:`SteeringAgent`) maps
``[apex_speed, target_speed, target_heading_change]`` (m/s, m/s, rad) to
``[touchdown_angle, azimuth]`` (rad; the azimuth from the apex velocity, positive to the
left) for the spatial SLIP. Every agent offers

- ``touchdown_angle(apex_speed, target_speed)`` (planar) or
  ``touchdown_action(apex_speed, target_speed, target_heading_change)`` (steering):
  numpy broadcasting, float64 radians;
- ``predict(observation, state=None, episode_start=None, deterministic=True)``: the
  stable-baselines3 signature, so ``evaluate_policy`` drives any agent.

Both share :class:`AgentBase`: parameters, the params check and persistence.

A saved agent is a directory::

    agent.json      kind, SLIP parameters, config, dataset hash, package version, extras
    <payload>       the agent's weights / table (one or more files, agent-specific)

written into a temporary sibling directory and renamed into place, so a reader sees
the old agent or the new one, never half of one.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import tempfile
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from slip_gym.config import CONFIG_DIR, check_keys, load_yaml
from slip_gym.slip.params import SlipParams

__all__ = [
    "METADATA_FILE",
    "AgentBase",
    "AgentConfig",
    "FootPlacementAgent",
    "ParamsMismatchError",
    "SteeringAgent",
    "SteeringConfig",
    "load_agent_config",
    "read_metadata",
]

METADATA_FILE = "agent.json"
FORMAT_VERSION = 1


class ParamsMismatchError(ValueError):
    """An agent built for one SLIP is used with another."""


@dataclass(frozen=True)
class AgentConfig:
    """Options every agent shares: the operating region it serves.

    ``angle_min_deg``/``angle_max_deg`` bound the touchdown angle [deg];
    ``speed_min``/``speed_max`` bound the apex and target speeds [m/s] the agent is
    built or trained for. Defaults: the bounds of ``configs/slip/human.yaml``.
    """

    angle_min_deg: float = 62.0
    angle_max_deg: float = 74.0
    speed_min: float = 3.0
    speed_max: float = 5.2

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float | int) and not isinstance(value, bool):
                if not math.isfinite(value):
                    raise ValueError(
                        f"{type(self).__name__}.{f.name} must be finite, got {value!r}"
                    )
        if not 0.0 < self.angle_min_deg < self.angle_max_deg <= 90.0:
            raise ValueError(
                f"need 0 < angle_min_deg < angle_max_deg <= 90, got {self.angle_min_deg!r}, "
                f"{self.angle_max_deg!r}"
            )
        if not 0.0 <= self.speed_min < self.speed_max:
            raise ValueError(
                f"need 0 <= speed_min < speed_max, got {self.speed_min!r}, {self.speed_max!r}"
            )

    @property
    def angle_min(self) -> float:
        """Lower touchdown-angle bound [rad]."""
        return math.radians(self.angle_min_deg)

    @property
    def angle_max(self) -> float:
        """Upper touchdown-angle bound [rad]."""
        return math.radians(self.angle_max_deg)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def field_names(cls) -> frozenset[str]:
        return frozenset(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "config") -> AgentConfig:
        """Build strictly: an unknown key is a ``ValueError`` naming it and ``where``."""
        check_keys(data, cls.field_names(), where)
        converted = {}
        for f in dataclasses.fields(cls):
            if f.name in data:
                value = data[f.name]
                converted[f.name] = tuple(value) if isinstance(value, list) else value
        return cls(**converted)


@dataclass(frozen=True)
class SteeringConfig(AgentConfig):
    """The operating region of a steering agent: :class:`AgentConfig`'s plus
    ``azimuth_max_deg`` (``|psi| <= azimuth_max``, degrees; the human set's 20) and
    ``heading_max_deg``: the largest target heading change per stride [deg] the agent is
    built for: the range a table or a network covers (beyond it they extrapolate or
    clamp) and the held-out targets it is evaluated on span."""

    azimuth_max_deg: float = 20.0
    heading_max_deg: float = 30.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 < self.azimuth_max_deg < 90.0:
            raise ValueError(
                f"{type(self).__name__}.azimuth_max_deg must be in (0, 90), got "
                f"{self.azimuth_max_deg!r}"
            )
        if not 0.0 < self.heading_max_deg <= 90.0:
            raise ValueError(
                f"{type(self).__name__}.heading_max_deg must be in (0, 90], got "
                f"{self.heading_max_deg!r}"
            )

    @property
    def azimuth_max(self) -> float:
        """Azimuth bound [rad]."""
        return math.radians(self.azimuth_max_deg)

    @property
    def heading_max(self) -> float:
        """Largest target heading change served [rad]."""
        return math.radians(self.heading_max_deg)


def load_agent_config(kind: str, path: str | Path | None = None) -> dict[str, Any]:
    """The YAML overrides for an agent: ``path`` or ``configs/agents/<kind>.yaml``."""
    file = Path(path) if path is not None else CONFIG_DIR / "agents" / f"{kind}.yaml"
    if not file.is_file():
        raise FileNotFoundError(f"agent config not found: {file}")
    return load_yaml(file)


def read_metadata(directory: str | Path) -> dict[str, Any]:
    """The ``agent.json`` of a saved agent."""
    file = Path(directory) / METADATA_FILE
    if not file.is_file():
        raise FileNotFoundError(f"{directory} is not a saved agent (no {METADATA_FILE})")
    with open(file, encoding="utf-8") as fh:
        return json.load(fh)


def _params_text(params: SlipParams) -> str:
    return ", ".join(f"{k}={v:.10g}" for k, v in params.as_dict().items())


class AgentBase(ABC):
    """What every agent shares: the SLIP it serves, its config, the params check and
    persistence. Subclasses set ``kind`` and ``config_class`` and, when they hold learned
    or computed data, implement ``_save_payload``/``_load_payload``.
    """

    kind: ClassVar[str]
    config_class: ClassVar[type[AgentConfig]] = AgentConfig

    def __init__(self, params: SlipParams, config: AgentConfig) -> None:
        if not isinstance(params, SlipParams):
            raise TypeError(f"params must be a SlipParams, got {type(params).__name__}")
        if not isinstance(config, self.config_class):
            raise TypeError(
                f"{self.kind} needs a {self.config_class.__name__}, got {type(config).__name__}"
            )
        self.params = params
        self.config = config
        #: sha256 of the training data (None for agents without a dataset).
        self.dataset_hash: str | None = None
        #: Extra facts stored in the metadata (training time, table size, ...).
        self.info: dict[str, Any] = {}

    # -- what it costs --------------------------------------------------------------------

    @property
    def stored_numbers(self) -> int:
        """Numbers the agent stores to answer (network parameters, table entries); 0 for
        agents that compute their answer (deadbeat, Raibert)."""
        return 0

    def training_facts(self) -> dict[str, float | None]:
        """``train_samples`` (samples or environment steps learnt from) and
        ``train_seconds`` (wall-clock training time); None where there was no training."""
        return {"train_samples": None, "train_seconds": None}

    # -- parameters ---------------------------------------------------------------------

    def check_params(self, params: SlipParams, where: str = "the environment") -> None:
        """Raise :class:`ParamsMismatchError` naming both parameter sets if they differ."""
        if params != self.params:
            raise ParamsMismatchError(
                f"{self.kind} agent was built for SLIP parameters ({_params_text(self.params)}) "
                f"but {where} uses ({_params_text(params)})"
            )

    def check_env(self, env: Any) -> None:
        """Refuse an environment (or VecEnv) whose ``slip_params`` differ from ours."""
        if hasattr(env, "get_attr"):
            for p in env.get_attr("slip_params"):
                self.check_params(p, "the vectorised environment")
            return
        self.check_params(env.unwrapped.slip_params)

    # -- persistence --------------------------------------------------------------------

    def metadata(self) -> dict[str, Any]:
        from slip_gym import __version__

        return {
            "format_version": FORMAT_VERSION,
            "kind": self.kind,
            "slip_params": self.params.as_dict(),
            "config": self.config.as_dict(),
            "dataset_hash": self.dataset_hash,
            "package_version": __version__,
            "saved_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "info": self.info,
        }

    def _save_payload(self, directory: Path) -> None:  # noqa: B027 - optional hook
        """Write the agent's data files into ``directory`` (default: none)."""

    def _load_payload(self, directory: Path) -> None:  # noqa: B027 - optional hook
        """Restore the data written by :meth:`_save_payload` (default: none)."""

    #: Sub-folders of an existing agent directory that :meth:`save` carries over
    #: (training logs written there before the agent itself).
    KEEP_ON_SAVE: ClassVar[tuple[str, ...]] = ("tensorboard", "checkpoints")

    def save(self, directory: str | Path) -> Path:
        """Save atomically to ``directory`` (replacing an agent already there).

        The payload and ``agent.json`` are written into a temporary sibling, which is
        then renamed onto ``directory``; sub-folders named in ``KEEP_ON_SAVE`` (training
        logs) are moved across first.
        """
        target = Path(directory).resolve()
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.tmp-"))
        try:
            os.chmod(tmp, 0o755)  # mkdtemp makes it private; an agent is a plain folder
            self._save_payload(tmp)
            text = json.dumps(self.metadata(), indent=2, sort_keys=True, default=_json_default)
            (tmp / METADATA_FILE).write_text(text + "\n", encoding="utf-8")
            for name in self.KEEP_ON_SAVE:
                if (target / name).is_dir() and not (tmp / name).exists():
                    os.replace(target / name, tmp / name)
            if target.exists():
                old = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.old-"))
                os.replace(target, old / "agent")
                os.replace(tmp, target)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(tmp, target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return target

    @classmethod
    def _restore(cls, directory: Path, metadata: dict[str, Any]) -> AgentBase:
        params = SlipParams.from_dict(metadata["slip_params"])
        config = cls.config_class.from_dict(metadata["config"], f"{directory}/{METADATA_FILE}")
        agent = cls.__new__(cls)
        AgentBase.__init__(agent, params, config)
        agent.dataset_hash = metadata.get("dataset_hash")
        agent.info = dict(metadata.get("info") or {})
        agent._load_payload(directory)
        return agent

    def __repr__(self) -> str:
        return f"{type(self).__name__}(params=({_params_text(self.params)}))"


class FootPlacementAgent(AgentBase):
    """Base class of the planar foot-placement agents: implement :meth:`touchdown_angle`."""

    # -- policy -------------------------------------------------------------------------

    @abstractmethod
    def touchdown_angle(
        self, apex_speed: np.ndarray | float, target_speed: np.ndarray | float
    ) -> np.ndarray | float:
        """Touchdown angle [rad] that should take ``apex_speed`` to ``target_speed``.

        Broadcasts like numpy; two scalars give a float, otherwise a float64 array.
        """

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """stable-baselines3 interface: ``[apex_speed, target_speed]`` -> ``[angle]``.

        ``observation`` has shape (2,) or (n, 2); the action has shape (1,) or (n, 1),
        float32 like the environment's action space. ``state`` is returned unchanged
        (agents are memoryless); ``deterministic`` is ignored except by ``ppo``.
        """
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape == (2,):
            angle = self.touchdown_angle(float(obs[0]), float(obs[1]))
            return np.array([angle], dtype=np.float32), state
        if obs.shape[-1] != 2 or obs.ndim not in (1, 2):
            raise ValueError(
                f"observation must have shape (2,) or (n, 2), got {obs.shape}"
            )
        flat = obs.reshape(-1, 2)
        angle = np.asarray(self.touchdown_angle(flat[:, 0], flat[:, 1]), dtype=np.float32)
        action = angle.reshape(-1, 1)
        return (action[0] if obs.ndim == 1 else action), state


class SteeringAgent(AgentBase):
    """Base class of the steering agents of the spatial SLIP: implement
    :meth:`touchdown_action`."""

    config_class: ClassVar[type[AgentConfig]] = SteeringConfig
    config: SteeringConfig

    @abstractmethod
    def touchdown_action(
        self,
        apex_speed: np.ndarray | float,
        target_speed: np.ndarray | float,
        target_heading_change: np.ndarray | float,
    ) -> tuple[np.ndarray | float, np.ndarray | float]:
        """``(touchdown_angle, azimuth)`` [rad] that should take the apex at
        ``apex_speed`` to ``target_speed`` with the heading turned by
        ``target_heading_change``.

        Broadcasts like numpy; three scalars give two floats, otherwise float64 arrays.
        """

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """stable-baselines3 interface: ``[apex_speed, target_speed,
        target_heading_change]`` -> ``[touchdown_angle, azimuth]``.

        ``observation`` has shape (3,) or (n, 3); the action has shape (2,) or (n, 2),
        float32 like the environment's action space. ``state`` is returned unchanged;
        ``deterministic`` is ignored except by ``ppo_3d``.
        """
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape == (3,):
            angle, azimuth = self.touchdown_action(float(obs[0]), float(obs[1]), float(obs[2]))
            return np.array([angle, azimuth], dtype=np.float32), state
        if obs.shape[-1] != 3 or obs.ndim not in (1, 2):
            raise ValueError(f"observation must have shape (3,) or (n, 3), got {obs.shape}")
        flat = obs.reshape(-1, 3)
        angle, azimuth = self.touchdown_action(flat[:, 0], flat[:, 1], flat[:, 2])
        action = np.column_stack([np.asarray(angle), np.asarray(azimuth)]).astype(np.float32)
        return action, state


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
