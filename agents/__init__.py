"""Foot-placement agents: one interface, one module per agent.

``make(name, params=SlipParams(...), **config)`` (or ``env=env``, ``slip="g1"``) builds
an agent from its name, the SLIP it serves with that set's bounds, and config overrides
(strict: an unknown key is an error);
``load(directory)`` restores a saved one. Agent modules are imported on first use, so
``import agents`` does not import torch or stable-baselines3.
"""

from __future__ import annotations

import dataclasses
import importlib
import pickle
import zipfile
from pathlib import Path
from typing import Any

from slip_gym.agents.base import (
    AgentBase,
    AgentConfig,
    AgentFileError,
    FootPlacementAgent,
    ParamsMismatchError,
    SteeringAgent,
    SteeringConfig,
    load_agent_config,
    read_metadata,
    verify_saved_agent,
)
from slip_gym.config import SlipConfig, find_slip_config, load_energy_policy, load_slip_config
from slip_gym.slip.energy_policy import ApexHeightPolicy
from slip_gym.slip.params import SlipParams

__all__ = [  # the registry and the interface re-exported from slip_gym.agents.base
    "AGENTS",
    "ENERGY_AGENTS",
    "PLANAR_AGENTS",
    "STEERING_AGENTS",
    "AgentBase",
    "AgentConfig",
    "AgentFileError",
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
    "deadbeat_energy": "slip_gym.agents.deadbeat_energy:DeadbeatEnergyAgent",
    "lookup_table_energy": "slip_gym.agents.lookup_table_energy:LookupTableEnergyAgent",
    "inverse_net_energy": "slip_gym.agents.inverse_net_energy:InverseNetEnergyAgent",
    "raibert_energy": "slip_gym.agents.raibert_energy:RaibertEnergyAgent",
    "ppo_energy": "slip_gym.agents.ppo_energy:PPOEnergyAgent",
}
#: The steering agents of the spatial SLIP (``SlipReturnMap3D-v0``), a subset of AGENTS.
STEERING_AGENTS: tuple[str, ...] = tuple(name for name in AGENTS if name.endswith("_3d"))
#: The agents of the energy-regulating SLIP (``SlipReturnMapEnergy-v0``), a subset of AGENTS.
ENERGY_AGENTS: tuple[str, ...] = tuple(name for name in AGENTS if name.endswith("_energy"))
#: The planar agents (``SlipReturnMap-v0``, ``HumanoidRun-v*``).
PLANAR_AGENTS: tuple[str, ...] = tuple(name for name in AGENTS
                                       if name not in STEERING_AGENTS + ENERGY_AGENTS)


def agent_class(name: str) -> type[AgentBase]:
    """The class implementing agent ``name``."""
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; available: {sorted(AGENTS)}")
    module, cls = AGENTS[name].split(":")
    return getattr(importlib.import_module(module), cls)


_BOUND_KEYS = ("angle_min", "angle_max", "speed_min", "speed_max")


def _bounds_of(slip: SlipConfig) -> dict[str, float]:
    return {"angle_min": slip.angle_min, "angle_max": slip.angle_max,
            "azimuth_max": slip.azimuth_max,
            "speed_min": slip.speed_min, "speed_max": slip.speed_max}


def _env_bounds(env: Any) -> tuple[SlipParams, dict[str, float]]:
    """The SLIP and bounds an environment (or its ``unwrapped``) runs with: its action
    space for the angles (the named set's where they agree to float32 round-off), the
    named set's speed bounds (else the env's start speeds)."""
    u = getattr(env, "unwrapped", env)
    params = getattr(u, "slip_params", None)
    if not isinstance(params, SlipParams):
        raise TypeError(f"env must be a slip_gym environment with slip_params, got "
                        f"{type(env).__name__}")
    bounds = {"angle_min": float(u.action_space.low[0]),
              "angle_max": float(u.action_space.high[0])}
    if u.action_space.shape == (2,):  # the spatial SLIP: [angle, azimuth]
        bounds["azimuth_max"] = float(u.action_space.high[1])
    named = find_slip_config(params)
    if named is not None:
        for key, exact in _bounds_of(named).items():
            if key in bounds and abs(exact - bounds[key]) < 1e-6:
                bounds[key] = exact
        bounds.update(speed_min=named.speed_min, speed_max=named.speed_max)
    else:
        bounds.update(speed_min=u.config.speed_min, speed_max=u.config.speed_max)
    return params, bounds


def make(name: str, params: SlipParams | None = None, *, env: Any = None,
         slip: SlipConfig | str | None = None, **config: Any) -> AgentBase:
    """Build agent ``name`` for one SLIP and its operating region.

    The SLIP and the default bounds (``angle_min``, ``angle_max`` [rad],
    ``speed_min``, ``speed_max`` [m/s] and, for a steering agent, ``azimuth_max``) come
    from one of: ``env`` (a slip_gym environment:
    its ``slip_params``, its action bounds, its named set's speed bounds), ``slip`` (a
    :class:`~slip_gym.config.SlipConfig` or the name of a set in ``configs/slip/``),
    ``params`` (the named set they belong to; parameters of no named set need the four
    bounds in ``config``), or nothing (the ``human`` set). An agent of the
    energy-regulating template takes the energy policy (``apex_height``, ``speed_step``)
    of ``env`` or of ``slip`` given by name or path where they have one, else of the
    named set of its parameters. ``config`` overrides the
    fields of the agent's config dataclass (strict: an unknown key is an error; an
    angle may be given in degrees as ``<name>_deg``, e.g. ``angle_max_deg=74``).
    Deadbeat, lookup table and Raibert (planar and ``_3d``) are ready to use;
    ``inverse_net``, ``ppo`` and their ``_3d`` forms need ``train()``.
    """
    cls = agent_class(name)
    where = f"agents.make({name!r})"
    if sum(x is not None for x in (params, env, slip)) > 1:
        raise ValueError(f"{where}: give one of params, slip and env")
    policy = None  # the energy policy, where env or slip (by name or path) has one
    if env is not None:
        params, bounds = _env_bounds(env)
        policy = getattr(getattr(env, "unwrapped", env), "policy", None)
    elif slip is not None:
        if not isinstance(slip, SlipConfig):
            policy = load_energy_policy(slip)
            slip = load_slip_config(slip)
        params, bounds = slip.params, _bounds_of(slip)
    else:
        if params is None:
            params = load_slip_config("human").params
        if not isinstance(params, SlipParams):
            raise TypeError(f"{where}: params must be a SlipParams, got {type(params).__name__}")
        named = find_slip_config(params)
        if named is not None:
            bounds = _bounds_of(named)
        else:
            missing = [k for k in _BOUND_KEYS if k not in config and f"{k}_deg" not in config]
            if missing:
                raise ValueError(
                    f"{where}: the SLIP parameters ({params}) belong to no named set in "
                    f"configs/slip/, so the agent's bounds are unknown: give {missing}, "
                    f"slip=SlipConfig(...) or env=..."
                )
            bounds = {}
    if isinstance(policy, ApexHeightPolicy):
        bounds |= dataclasses.asdict(policy)  # apex_height, speed_step: config fields too
    fields = cls.config_class.field_names()
    given = {k.removesuffix("_deg") for k in config}
    bounds = {k: v for k, v in bounds.items() if k in fields and k not in given}
    cfg = cls.config_class.from_dict({**bounds, **config}, where)
    return cls(params, cfg)


def load(directory: str | Path, params: SlipParams | None = None,
         policy: ApexHeightPolicy | None = None, *,
         trust_old_format: bool = False) -> AgentBase:
    """Restore a saved agent; with ``params``, refuse it if it was built for others; with
    ``policy`` (an energy policy, e.g. ``load_energy_policy("g1_v2")``), refuse it unless
    it is an agent of the energy template built for that policy (two sets may share the
    parameters and differ in the policy).

    An agent whose ``agent.json`` or payload changed since it was saved, of an unknown
    format, or whose files cannot be read raises :class:`AgentFileError` naming it. An
    agent of format 1 (saved before agents carried a digest, so an edit cannot be
    detected) is refused as well unless ``trust_old_format``.
    """
    directory = Path(directory)
    meta = read_metadata(directory)
    kind = meta["kind"]
    if kind not in AGENTS:
        raise AgentFileError(f"{directory}: unknown agent kind {kind!r}")
    verify_saved_agent(directory, meta, trust_old_format)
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
    if policy is not None:
        check = getattr(agent, "check_policy", None)
        if check is None:
            raise ParamsMismatchError(f"{directory}: a {kind} agent has no energy policy; "
                                      f"the requested one is {policy}")
        check(policy, "the requested policy")
    return agent
