"""Agents and datasets built from a name, a SLIP set and a YAML config.

The one place where a config for an agent is put together, in this order (later wins):
the SLIP set's bounds (``configs/slip/<set>.yaml``: angles, speeds and, for a steering
agent, the azimuth and the heading change per stride; for an agent of the
energy-regulating template, the set's ``energy_policy``), the agent's YAML (the file
given, else the one the set's ``agent_configs`` names for the agent, else
``configs/agents/<kind>.yaml``), then inline overrides. ``slip-gym train``, the
comparison runner, the humanoid command and the benchmarks all build their agents here.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from slip_gym.agents import (
    ENERGY_AGENTS,
    STEERING_AGENTS,
    AgentBase,
    load_agent_config,
    make,
)
from slip_gym.agents.dataset import DatasetConfig
from slip_gym.config import CONFIG_DIR, load_energy_policy, load_slip_config, slip_agent_config

__all__ = ["agent_config", "build_agent", "dataset_config"]


def agent_config(kind: str, params_name: str | Path, config: str | Path | None = None,
                 overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The config of agent ``kind`` on SLIP set ``params_name`` (a name in
    ``configs/slip/`` or a YAML path): the set's bounds (and energy policy), then
    ``config`` (a YAML path; default the file the set's ``agent_configs`` names for
    ``kind``, else ``configs/agents/<kind>.yaml`` where it exists), then ``overrides``."""
    slip = load_slip_config(params_name)
    cfg: dict[str, Any] = {
        "angle_min_deg": math.degrees(slip.angle_min),
        "angle_max_deg": math.degrees(slip.angle_max),
        "speed_min": slip.speed_min,
        "speed_max": slip.speed_max,
    }
    if kind in STEERING_AGENTS:
        cfg["azimuth_max_deg"] = math.degrees(slip.azimuth_max)
        cfg["heading_max_deg"] = math.degrees(slip.heading_max)
    if kind in ENERGY_AGENTS:
        # the policy of this set, not of another set with the same SLIP parameters
        policy = load_energy_policy(params_name)
        if policy is not None:
            cfg |= dataclasses.asdict(policy)  # apex_height, speed_step
    if config is None:
        config = slip_agent_config(params_name, kind)
    if config is not None:
        cfg.update(load_agent_config(kind, config))
    elif (CONFIG_DIR / "agents" / f"{kind}.yaml").is_file():
        cfg.update(load_agent_config(kind))
    cfg.update(overrides or {})
    return cfg


def build_agent(kind: str, config: str | Path | None, params_name: str | Path) -> AgentBase:
    """Agent ``kind`` built (not trained) for SLIP set ``params_name`` with the config of
    :func:`agent_config` (``config``: its YAML, default the set's ``agent_configs`` entry
    for ``kind``, else ``configs/agents/<kind>.yaml``)."""
    params = load_slip_config(params_name).params
    return make(kind, params=params, **agent_config(kind, params_name, config))


def dataset_config(params_name: str | Path, overrides: dict[str, Any]) -> DatasetConfig:
    """A :class:`~slip_gym.agents.dataset.DatasetConfig` whose sampled region defaults to
    the SLIP set's bounds, its targets to the speed bounds widened by 0.1 m/s."""
    slip = load_slip_config(params_name)
    base = {
        "speed_min": slip.speed_min,
        "speed_max": slip.speed_max,
        "angle_min_deg": math.degrees(slip.angle_min),
        "angle_max_deg": math.degrees(slip.angle_max),
        "target_min": slip.speed_min - 0.1,
        "target_max": slip.speed_max + 0.1,
    }
    return DatasetConfig.from_dict({**base, **overrides}, "dataset config")
