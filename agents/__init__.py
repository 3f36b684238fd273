"""Foot-placement agents: one interface, one module per agent.

``make(name, params=SlipParams(...), **config)`` builds an agent from its name, the
SLIP it serves and config overrides (strict: an unknown key is an error);
``load(directory)`` restores a saved one. Agent modules are imported on first use, so
``import agents`` does not import torch or stable-baselines3.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from slip_gym.agents.base import (
    AgentBase,
    AgentConfig,
    FootPlacementAgent,
    ParamsMismatchError,
    SteeringAgent,
    SteeringConfig,
    load_agent_config,
    read_metadata,
)
from slip_gym.slip.params import SlipParams

__all__ = [
    "AGENTS",
    "PLANAR_AGENTS",
    "STEERING_AGENTS",
    "AgentBase",
    "AgentConfig",
    "FootPlacementAgent",
    "ParamsMismatchError",
    "SteeringAgent",
    "SteeringConfig",
    "agent_class",
    "load",
    "load_agent_config",
    "make",
    "read_metadata",
]

#: Agent name -> "module:class".
AGENTS: dict[str, str] = {
    "deadbeat": "slip_gym.agents.deadbeat:DeadbeatAgent",
    "lookup_table": "slip_gym.agents.lookup_table:LookupTableAgent",
    "inverse_net": "slip_gym.agents.inverse_net:InverseNetAgent",
    "ppo": "slip_gym.agents.ppo:PPOAgent",
    "raibert": "slip_gym.agents.raibert:RaibertAgent",
    "deadbeat_3d": "slip_gym.agents.deadbeat_3d:Deadbeat3DAgent",
    "lookup_table_3d": "slip_gym.agents.lookup_table_3d:LookupTable3DAgent",
    "inverse_net_3d": "slip_gym.agents.inverse_net_3d:InverseNet3DAgent",
    "ppo_3d": "slip_gym.agents.ppo_3d:PPO3DAgent",
    "raibert_3d": "slip_gym.agents.raibert_3d:Raibert3DAgent",
}
#: The steering agents of the spatial SLIP (``SlipReturnMap3D-v0``), a subset of AGENTS.
STEERING_AGENTS: tuple[str, ...] = tuple(name for name in AGENTS if name.endswith("_3d"))
#: The planar agents (``SlipReturnMap-v0``, ``HumanoidRun-v*``).
PLANAR_AGENTS: tuple[str, ...] = tuple(name for name in AGENTS if name not in STEERING_AGENTS)


def agent_class(name: str) -> type[AgentBase]:
    """The class implementing agent ``name``."""
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; available: {sorted(AGENTS)}")
    module, cls = AGENTS[name].split(":")
    return getattr(importlib.import_module(module), cls)


def make(name: str, params: SlipParams | None = None, **config: Any) -> AgentBase:
    """Build agent ``name`` for ``params`` (default: the ``human`` SLIP).

    ``config`` overrides the fields of the agent's config dataclass. Deadbeat, lookup
    table and Raibert (planar and ``_3d``) are ready to use; ``inverse_net``, ``ppo``
    and their ``_3d`` forms need ``train()``.
    """
    cls = agent_class(name)
    if params is None:
        params = SlipParams.named("human")
    cfg = cls.config_class.from_dict(dict(config), f"agents.make({name!r})")
    return cls(params, cfg)


def load(directory: str | Path, params: SlipParams | None = None) -> AgentBase:
    """Restore a saved agent; with ``params``, refuse it if it was built for others."""
    directory = Path(directory)
    meta = read_metadata(directory)
    kind = meta.get("kind")
    if kind not in AGENTS:
        raise ValueError(f"{directory}: unknown agent kind {kind!r}")
    agent = agent_class(kind)._restore(directory, meta)
    if params is not None:
        agent.check_params(params, "the requested parameters")
    return agent
