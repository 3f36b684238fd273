"""Foot-placement agents: one interface, one module per agent.

``make(name, params=SlipParams(...), **config)`` builds an agent from its name, the
SLIP it serves and config overrides (strict: an unknown key is an error);
``load(directory)`` restores a saved one. Agent modules are imported on first use, so
``import agents`` does not import torch or stable-baselines3.
"""

from __future__ import annotations

import importlib
import pickle
import zipfile
from pathlib import Path
from typing import Any

from slip_gym.agents.base import (
    AgentConfig,
    AgentFileError,
    FootPlacementAgent,
    ParamsMismatchError,
    load_agent_config,
    read_metadata,
    verify_saved_agent,
)
from slip_gym.slip.params import SlipParams

__all__ = [
    "AGENTS",
    "AgentConfig",
    "AgentFileError",
    "FootPlacementAgent",
    "ParamsMismatchError",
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
}


def agent_class(name: str) -> type[FootPlacementAgent]:
    """The class implementing agent ``name``."""
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; available: {sorted(AGENTS)}")
    module, cls = AGENTS[name].split(":")
    return getattr(importlib.import_module(module), cls)


def make(name: str, params: SlipParams | None = None, **config: Any) -> FootPlacementAgent:
    """Build agent ``name`` for ``params`` (default: the ``human`` SLIP).

    ``config`` overrides the fields of the agent's config dataclass. Deadbeat, lookup
    table and Raibert are ready to use; ``inverse_net`` and ``ppo`` need ``train()``.
    """
    cls = agent_class(name)
    if params is None:
        params = SlipParams.named("human")
    cfg = cls.config_class.from_dict(dict(config), f"agents.make({name!r})")
    return cls(params, cfg)


def load(directory: str | Path, params: SlipParams | None = None) -> FootPlacementAgent:
    """Restore a saved agent; with ``params``, refuse it if it was built for others.

    An agent whose ``agent.json`` or payload changed since it was saved, of an unknown
    format, or whose files cannot be read raises :class:`AgentFileError` naming it.
    """
    directory = Path(directory)
    meta = read_metadata(directory)
    kind = meta["kind"]
    if kind not in AGENTS:
        raise AgentFileError(f"{directory}: unknown agent kind {kind!r}")
    verify_saved_agent(directory, meta)
    try:
        agent = agent_class(kind)._restore(directory, meta)
    except AgentFileError:
        raise
    except (OSError, EOFError, KeyError, TypeError, ValueError, zipfile.BadZipFile,
            pickle.UnpicklingError) as err:
        raise AgentFileError(f"{directory}: cannot restore the {kind} agent "
                             f"({type(err).__name__}: {err})") from None
    if params is not None:
        agent.check_params(params, "the requested parameters")
    return agent
