"""Foot-placement agents: one interface, one module per algorithm.

Each algorithm (:data:`ALGORITHMS`: deadbeat, lookup table, inverse-map network, PPO,
Raibert) is one class written once over the template protocol
(:mod:`slip_gym.slip.template`), joined with each template's interface into the agents
users name: ``deadbeat`` (planar), ``deadbeat_3d`` (spatial), ``deadbeat_energy``
(energy-regulating), ... (:data:`AGENTS`).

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
    AGENT_CLASSES,
    KIND_SUFFIX,
    AgentBase,
    AgentConfig,
    AgentFileError,
    EnergyAgent,
    EnergyConfig,
    FootPlacementAgent,
    ParamsMismatchError,
    SteeringAgent,
    SteeringConfig,
    env_template,
    load_agent_config,
    read_metadata,
    verify_saved_agent,
)
from slip_gym.config import SlipConfig, find_slip_config, load_energy_policy, load_slip_config
from slip_gym.slip.energy_policy import ApexHeightPolicy
from slip_gym.slip.params import SlipParams
from slip_gym.slip.template import (
    EnergyTemplate,
    PlanarTemplate,
    SpatialTemplate,
    Template,
    TemplateMismatchError,
)

__all__ = [  # the registry and the interface re-exported from slip_gym.agents.base
    "AGENTS",
    "ALGORITHMS",
    "ENERGY_AGENTS",
    "PLANAR_AGENTS",
    "STEERING_AGENTS",
    "AgentBase",
    "AgentConfig",
    "AgentFileError",
    "EnergyAgent",
    "EnergyConfig",
    "FootPlacementAgent",
    "ParamsMismatchError",
    "SteeringAgent",
    "SteeringConfig",
    "TemplateMismatchError",
    "agent_class",
    "agent_for_template",
    "algorithm_of",
    "load",
    "load_agent_config",
    "make",
    "read_metadata",
    "template_kind_of",
]

#: The five algorithms, one module each, written once over the template; each name is
#: also the agent of that algorithm for the template of the env it is made with
#: (``agents.make("deadbeat", env=env)``).
ALGORITHMS: tuple[str, ...] = ("deadbeat", "lookup_table", "inverse_net", "ppo", "raibert")
#: Agent name -> ``(algorithm, template kind)``: each algorithm for each template, named
#: with the template's suffix (:data:`~slip_gym.agents.base.KIND_SUFFIX`: ``deadbeat``,
#: ``deadbeat_3d``, ``deadbeat_energy``, ...), the names saved agents carry.
AGENTS: dict[str, tuple[str, str]] = {
    algorithm + suffix: (algorithm, kind)
    for kind, suffix in KIND_SUFFIX.items() for algorithm in ALGORITHMS}
#: Template kind -> how messages name it (the templates' own titles).
_KIND_TITLE = {cls.kind: f"the {cls.title}"
               for cls in (PlanarTemplate, EnergyTemplate, SpatialTemplate)}


def template_kind_of(name: str) -> str:
    """The template kind (``planar``, ``energy`` or ``spatial``) agent ``name`` serves."""
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; available: {sorted(AGENTS)}")
    return AGENTS[name][1]


def algorithm_of(name: str) -> str:
    """The algorithm of agent ``name`` (``deadbeat_3d`` -> ``deadbeat``)."""
    template_kind_of(name)
    return AGENTS[name][0]


def agent_for_template(name: str, template: Template | str, where: str = "agents") -> str:
    """The agent kind of ``name``'s algorithm for ``template`` (a
    :class:`~slip_gym.slip.template.Template` or its kind): an algorithm's name
    (``deadbeat``) gives that template's agent (``deadbeat_energy`` for ``energy``); a
    name that already names a template's agent (``deadbeat_3d``) is returned as it is
    when that is ``template``'s kind, else refused with :class:`TemplateMismatchError`
    naming both templates."""
    kind = template.kind if isinstance(template, Template) else template
    if kind not in _KIND_TITLE:
        raise ValueError(f"{where}: unknown template kind {kind!r}; known: {list(_KIND_TITLE)}")
    if name in ALGORITHMS:
        return name + KIND_SUFFIX[kind]
    own = template_kind_of(name)
    if own != kind:
        generic = algorithm_of(name)
        theirs = template.describe() if isinstance(template, Template) else _KIND_TITLE[kind]
        raise TemplateMismatchError(
            f"{where}: agent {name!r} is built for {_KIND_TITLE[own]} but the environment "
            f"follows {theirs}; {generic!r} builds the {generic} agent of the env's "
            f"template ({agent_for_template(generic, kind)!r})")
    return name


def _of_kind(kind: str) -> tuple[str, ...]:
    return tuple(name for name, (_, k) in AGENTS.items() if k == kind)


#: The steering agents of the spatial SLIP (``SlipReturnMap3D-v0``), a subset of AGENTS.
STEERING_AGENTS: tuple[str, ...] = _of_kind("spatial")
#: The agents of the energy-regulating SLIP (``SlipReturnMapEnergy-v0``, ``HumanoidRun-v2``).
ENERGY_AGENTS: tuple[str, ...] = _of_kind("energy")
#: The planar agents (``SlipReturnMap-v0``, ``HumanoidRun-v0``/``-v1``).
PLANAR_AGENTS: tuple[str, ...] = _of_kind("planar")


def agent_class(name: str) -> type[AgentBase]:
    """The class implementing agent ``name``: its algorithm's class for its template."""
    importlib.import_module(f"slip_gym.agents.{algorithm_of(name)}")
    return AGENT_CLASSES[name]


_BOUND_KEYS = ("angle_min", "angle_max", "speed_min", "speed_max")


def _bounds_of(slip: SlipConfig) -> dict[str, float]:
    return {"angle_min": slip.angle_min, "angle_max": slip.angle_max,
            "azimuth_max": slip.azimuth_max, "heading_max": slip.heading_max,
            "speed_min": slip.speed_min, "speed_max": slip.speed_max}


def _env_bounds(env: Any, kind: str | None) -> tuple[SlipParams, dict[str, float]]:
    """The SLIP and bounds an environment (or its ``unwrapped``) runs with: its action
    space for the angles (the named set's where they agree to float32 round-off), the
    named set's speed bounds (else the env's start speeds) and heading bound; the named
    set is the one of its parameters made for ``kind``, the env's template kind
    (:func:`~slip_gym.config.find_slip_config`)."""
    u = getattr(env, "unwrapped", env)
    params = getattr(u, "slip_params", None)
    if not isinstance(params, SlipParams):
        raise TypeError(f"env must be a slip_gym environment with slip_params, got "
                        f"{type(env).__name__}")
    bounds = {"angle_min": float(u.action_space.low[0]),
              "angle_max": float(u.action_space.high[0])}
    if u.action_space.shape == (2,):  # the spatial SLIP: [angle, azimuth]
        bounds["azimuth_max"] = float(u.action_space.high[1])
    named = find_slip_config(params, kind)
    if named is not None:
        for key, exact in _bounds_of(named).items():
            if key in bounds and abs(exact - bounds[key]) < 1e-6:
                bounds[key] = exact
        bounds.update(speed_min=named.speed_min, speed_max=named.speed_max,
                      heading_max=named.heading_max)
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
    With ``env``, the agent is built for the env's template
    (``env.unwrapped.template``): an algorithm's name (:data:`ALGORITHMS`: ``deadbeat``,
    ``lookup_table``, ``inverse_net``, ``ppo``, ``raibert``) gives that template's agent
    (``deadbeat_energy`` on ``HumanoidRun-v2``, ``deadbeat_3d`` on ``SlipReturnMap3D-v0``),
    and a name of another template's agent raises :class:`TemplateMismatchError` naming
    both templates. Deadbeat, lookup table and Raibert (planar and ``_3d``) are ready to use;
    ``inverse_net``, ``ppo`` and their ``_3d`` forms need ``train()``.
    """
    where = f"agents.make({name!r})"
    if sum(x is not None for x in (params, env, slip)) > 1:
        raise ValueError(f"{where}: give one of params, slip and env")
    template = None if env is None else env_template(env)
    if template is not None:
        name = agent_for_template(name, template, where)
    cls = agent_class(name)
    policy = None  # the energy policy, where env or slip (by name or path) has one
    if env is not None:
        params, bounds = _env_bounds(env, cls.template_kind)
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
        named = find_slip_config(params, cls.template_kind)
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
    agent = cls(params, cfg)
    if template is not None:
        agent.check_template(template, "the environment it was made with")
    return agent


def load(directory: str | Path, params: SlipParams | None = None,
         policy: ApexHeightPolicy | None = None, *, template: Template | None = None,
         env: Any = None, trust_old_format: bool = False) -> AgentBase:
    """Restore a saved agent; with ``params``, refuse it if it was built for others; with
    ``policy`` (an energy policy, e.g. ``load_energy_policy("g1_v2")``), refuse it unless
    it is an agent of the energy template built for that policy (two sets may share the
    parameters and differ in the policy); with ``template`` (or ``env``, whose template
    counts), refuse it unless it was built for that template. Every refusal is a
    :class:`TemplateMismatchError` naming both.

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
    if template is not None:
        agent.check_template(template, "the requested template")
    if env is not None:
        agent.check_env(env)
    return agent
