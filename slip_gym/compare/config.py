"""The comparison config: typed defaults, YAML overrides validated strictly."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from slip_gym.config import (
    CEILINGS,
    check_ceiling,
    check_field_types,
    check_identifier,
    check_keys,
    from_mapping,
    load_slip_config,
    load_yaml,
    resolve_config_path,
    yaml_line,
)
from slip_gym.slip.dynamics import reachable_range

__all__ = [
    "STEERING_ENVS",
    "AgentSpec",
    "CompareConfig",
    "ScalingPreset",
    "VariantSpec",
    "load_compare_config",
    "load_preset",
]

_PARAM_FIELDS = ("mass", "stiffness", "rest_length", "gravity", "energy")
#: the envs (id names without the version) whose targets are speed-turn pairs
STEERING_ENVS = ("SlipReturnMap3D", "HumanoidSteer")


@dataclass(frozen=True)
class AgentSpec:
    """One agent to compare: ``kind`` for ``agents.make``, ``config`` a YAML of overrides
    (default: the one the SLIP set names for ``kind``, else ``configs/agents/<kind>.yaml``),
    ``overrides`` inline ones applied last.

    ``directory``: instead, a saved agent (``slip-gym train ... --out DIR``) used as it
    is, e.g. a PPO fine-tuned on the robot, which the runner cannot rebuild from a
    config alone; it must exist, be of this ``kind`` and serve the comparison's
    parameters (never rebuilt, never deleted). ``directories``: several saved agents,
    one per training seed (e.g. ``train ... --seed 0``, ``--seed 1``, ...), evaluated and
    reported as one agent's training seeds, as the runner's own ``train_seeds`` are."""

    name: str
    kind: str
    config: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)
    directory: str | None = None
    directories: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_identifier(self.name, "agents: the agent name")  # it names files and folders
        check_field_types(self, f"agents.{self.name}")
        if self.directory is not None and self.directories:
            raise ValueError(f"agents.{self.name}: give a saved 'directory' or "
                             "'directories' (one per training seed), not both")
        if self.saved and (self.config is not None or self.overrides):
            key = "directory" if self.directory is not None else "directories"
            raise ValueError(f"agents.{self.name}: a saved {key!r} takes no config or "
                             "overrides (it is used as it was trained)")
        if len(set(self.directories)) != len(self.directories):
            raise ValueError(f"agents.{self.name}: directories repeat a folder: "
                             f"{list(self.directories)}")

    @property
    def saved(self) -> tuple[str, ...]:
        """The saved agents this spec names, one per training seed (none: built from a
        config)."""
        return (self.directory,) if self.directory is not None else self.directories

    @classmethod
    def from_dict(cls, name: str, data: dict[str, Any] | None, where: str) -> AgentSpec:
        """The spec ``agents.<name>`` of the config ``where`` (:func:`from_mapping`:
        ``kind`` defaults to the name, ``overrides`` to none)."""
        if not isinstance(name, str):
            raise ValueError(f"{where}: agent names must be strings, got {name!r}")
        data = {} if data is None else data
        if isinstance(data, dict) and data.get("overrides", {}) is None:
            data = {k: v for k, v in data.items() if k != "overrides"}  # `overrides:` empty
        return from_mapping(cls, {"kind": name, **data} if isinstance(data, dict) else data,
                            where, section=f"agents.{name}", fixed={"name": name})


@dataclass(frozen=True)
class VariantSpec:
    """An evaluation condition. ``scale`` multiplies fields of the environment's
    SlipParams (the agents keep the parameters they were built for); scaling ``mass``
    scales ``energy`` too, so each apex speed keeps its apex height. ``obs_noise_std``
    [m/s] is Gaussian noise on the apex speed the agent observes (kept inside the
    observation space: a noisy speed is never negative)."""

    name: str
    scale: dict[str, float] = field(default_factory=dict)
    obs_noise_std: float = 0.0

    def __post_init__(self) -> None:
        check_identifier(self.name, "variants: the variant name")  # it names files
        check_field_types(self, f"variant {self.name!r}")
        for key, value in self.scale.items():
            if key not in _PARAM_FIELDS:
                raise ValueError(f"variant {self.name!r}: unknown SlipParams field {key!r}")
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"variant {self.name!r}: scale.{key} must be a number, got "
                                 f"{value!r}")
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"variant {self.name!r}: scale.{key} must be > 0, got {value!r}")
        if not (math.isfinite(self.obs_noise_std) and self.obs_noise_std >= 0):
            raise ValueError(
                f"variant {self.name!r}: obs_noise_std must be >= 0, got {self.obs_noise_std!r}"
            )

    def apply(self, params):
        """The environment's SlipParams under this variant."""
        changes = {k: getattr(params, k) * v for k, v in self.scale.items()}
        if "mass" in self.scale and "energy" not in self.scale:
            changes["energy"] = params.energy * self.scale["mass"]
        return params.replace(**changes) if changes else params


def _check_env_id(env_id: str) -> None:
    """Refuse an ``env_id`` that names no registered environment, before any work."""
    try:
        gym.spec(env_id)
    except gym.error.Error:
        known = sorted(k for k in gym.registry if k.startswith("slip_gym/"))
        raise ValueError(f"compare config: env_id {env_id!r} is not a registered "
                         f"environment; the slip_gym ones are {known}") from None


@dataclass(frozen=True)
class CompareConfig:
    """Everything a comparison run depends on (the resolved copy is written with the
    results). Episodes: ``strides`` strides from an apex speed drawn in
    ``start_speed_range``, targets drawn uniformly in ``target_band`` and held for
    ``target_hold`` strides. Each evaluation seed ``s`` has its own list of episodes
    (episode ``e`` of seed ``s`` is drawn from ``(seed_base + s, e)``), and every agent
    and training seed runs that same list, so agents are compared episode by episode.
    On the steering env (``SlipReturnMap3D-v0``) each target is a pair: the speed from
    ``target_band`` and the heading change per stride [deg] from
    ``target_heading_band_deg``.

    ``train_seeds``: how many times an agent whose training is random (its config has
    a ``seed``: ``inverse_net``, ``ppo``) is trained, with seeds ``seed, seed + 1,
    ...``; every trained copy is evaluated on every evaluation seed. Agents without
    randomness (and saved ``directory`` agents) are built once.

    ``trust_old_format``: load saved ``directory`` agents of format 1 (saved before
    agents carried a digest, so an edit of their files cannot be detected; refused
    otherwise)."""

    name: str = "default"
    env_id: str = "slip_gym/SlipReturnMap-v0"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    params: str = "human"
    agents: tuple[AgentSpec, ...] = ()
    variants: tuple[VariantSpec, ...] = (VariantSpec("nominal"),)
    seeds: int = 10
    train_seeds: int = 1
    seed_base: int = 1000
    episodes: int = 20
    strides: int = 30
    target_hold: int = 5
    target_band: tuple[float, float] = (3.8, 5.1)
    start_speed_range: tuple[float, float] = (4.0, 5.0)
    target_heading_band_deg: tuple[float, float] = (-5.0, 5.0)
    settle_tolerance: float = 0.02
    latency_queries: int = 2000
    bootstrap_reps: int = 2000
    backend: str = "process"
    workers: int = 2
    ray_address: str | None = None
    artifacts: str = "artifacts"
    tensorboard: bool = True
    stride_scalars: bool = True
    trust_old_format: bool = False

    def __post_init__(self) -> None:
        check_field_types(self, "compare config")
        _check_env_id(self.env_id)
        if not self.agents:
            raise ValueError("compare config: 'agents' must name at least one agent")
        names = [a.name for a in self.agents]
        if len(set(names)) != len(names):
            raise ValueError(f"compare config: duplicate agent names {names}")
        names = [v.name for v in self.variants]
        if len(set(names)) != len(names):
            raise ValueError(f"compare config: duplicate variant names {names}")
        for key in ("seeds", "train_seeds", "episodes", "strides", "target_hold", "latency_queries",
                    "bootstrap_reps", "workers"):
            value = getattr(self, key)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"compare config: {key} must be an integer >= 1, got {value!r}")
        if not (isinstance(self.seed_base, int) and self.seed_base >= 0):
            raise ValueError(f"compare config: seed_base must be an integer >= 0, got "
                             f"{self.seed_base!r}")
        self._check_ceilings()
        for key in ("target_band", "start_speed_range"):
            lo, hi = getattr(self, key)
            if not (0 < lo <= hi and math.isfinite(hi)):
                raise ValueError(f"compare config: {key} must be 0 < low <= high, got {(lo, hi)}")
        lo, hi = self.target_heading_band_deg
        if not (-90.0 < lo <= hi < 90.0):
            raise ValueError("compare config: target_heading_band_deg must be -90 < low <= "
                             f"high < 90, got {(lo, hi)}")
        if not 0 < self.settle_tolerance < 1:
            raise ValueError(
                f"compare config: settle_tolerance must be in (0, 1), got {self.settle_tolerance}"
            )
        if self.ray_address:  # empty: a local Ray instance
            # imported on use: the module holds the Ray VecEnv (stable-baselines3, torch)
            from slip_gym.agents.ray_backend import parse_address

            parse_address(self.ray_address, "compare config: ray_address")

    def _check_ceilings(self) -> None:
        """Each count at most its ceiling (``compare.*`` of
        :data:`~slip_gym.config.CEILINGS`), and so are the strides in all (agents x
        variants x train_seeds x seeds x episodes x strides: records of about 320 B a
        stride) and the bootstrap per (agent, variant) (bootstrap_reps x train_seeds x
        seeds x episodes resampled episode errors: about 20 B each); the message
        estimates what the run would take."""
        runs = len(self.agents) * len(self.variants) * self.train_seeds * self.seeds
        strides = runs * self.episodes * self.strides
        resampled = self.bootstrap_reps * self.train_seeds * self.seeds * self.episodes
        costs = {"seeds": ("compare_stride", strides), "train_seeds": ("compare_stride", strides),
                 "episodes": ("compare_stride", strides), "strides": ("compare_stride", strides),
                 "bootstrap_reps": ("bootstrap_element", resampled)}
        sizes = {"agents": len(self.agents), "variants": len(self.variants)}
        for key in ("agents", "variants", "seeds", "train_seeds", "episodes", "strides",
                    "target_hold", "latency_queries", "bootstrap_reps", "workers"):
            cost, units = costs.get(key, (None, None))
            value = sizes[key] if key in sizes else getattr(self, key)
            check_ceiling(value, CEILINGS[f"compare.{key}"], f"compare config: {key}", cost,
                          units)
        check_ceiling(strides, CEILINGS["compare.strides_in_all"], "compare config: the "
                      "strides in all (agents x variants x train_seeds x seeds x episodes x "
                      "strides)", "compare_stride")
        check_ceiling(resampled, CEILINGS["compare.bootstrap_in_all"], "compare config: the "
                      "bootstrap (bootstrap_reps x train_seeds x seeds x episodes)",
                      "bootstrap_element")

    @property
    def on_robot(self) -> bool:
        """Whether the comparison runs on a robot env (not a SLIP template's own env), whose
        strides the template predicts (``info["slip_prediction"]``)."""
        return not self.env_id.split("/")[-1].startswith("SlipReturnMap")

    @property
    def steering(self) -> bool:
        """Whether the comparison runs on the steering env (targets are speed-turn pairs)."""
        return self.env_id.split("/")[-1].startswith(STEERING_ENVS)

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["agents"] = {a.name: {"kind": a.kind, "config": a.config, "overrides": a.overrides,
                                **({"directory": a.directory} if a.directory else {}),
                                **({"directories": list(a.directories)} if a.directories
                                   else {})}
                       for a in self.agents}
        d["variants"] = [dataclasses.asdict(v) for v in self.variants]
        d["target_band"] = list(self.target_band)
        d["start_speed_range"] = list(self.start_speed_range)
        d["target_heading_band_deg"] = list(self.target_heading_band_deg)
        return d

    def replace(self, **changes: Any) -> CompareConfig:
        return dataclasses.replace(self, **changes)

    def check_targets_reachable(self, samples: int = 25) -> None:
        """Refuse a ``target_band`` that no agent can reach: one that misses every next
        apex speed the SLIP set's template reaches, with an angle in its bounds, from
        the start speeds and the set's speed range (a generous superset of what an
        episode visits)."""
        slip = load_slip_config(self.params)
        p = slip.params
        lo = min(self.start_speed_range[0], slip.speed_min)
        hi = min(max(self.start_speed_range[1], slip.speed_max), p.max_apex_speed)
        reach_lo, reach_hi = math.inf, -math.inf
        for v in np.linspace(lo, hi, samples):
            a, b = reachable_range(float(v), slip.angle_min, slip.angle_max, 17, p.mass,
                                   p.stiffness, p.rest_length, p.gravity, p.energy)
            if math.isfinite(a):
                reach_lo, reach_hi = min(reach_lo, a), max(reach_hi, b)
        band_lo, band_hi = self.target_band
        if not (reach_lo <= band_hi and band_lo <= reach_hi):
            reach = (f"{reach_lo:.3g}-{reach_hi:.3g} m/s" if math.isfinite(reach_lo)
                     else "none")
            raise ValueError(
                f"compare config {self.name!r}: target_band {list(self.target_band)} m/s "
                f"cannot be reached: from apex speeds {lo:.3g}-{hi:.3g} m/s with angles in "
                f"[{math.degrees(slip.angle_min):.4g}, {math.degrees(slip.angle_max):.4g}] deg "
                f"the {slip.name} template reaches {reach}"
            )


_TOP_KEYS = frozenset(f.name for f in dataclasses.fields(CompareConfig)) - {"name"}


def load_compare_config(name_or_path: str | Path) -> CompareConfig:
    """``configs/compare/<name>.yaml`` or a YAML path, strictly (unknown keys are errors)."""
    path = resolve_config_path(name_or_path, "compare")
    return _compare_from_data(path, load_yaml(path))


def _compare_from_data(path: Path, data: dict[str, Any]) -> CompareConfig:
    try:
        return _parse_compare(path, data)
    except ValueError as err:
        raise _named(path, err) from None


def _parse_compare(path: Path, data: dict[str, Any]) -> CompareConfig:
    where = str(path)
    check_keys(data, _TOP_KEYS, where)
    agents_raw = data.pop("agents", {}) or {}
    if not isinstance(agents_raw, dict):
        raise ValueError(f"{where}: agents must be a mapping of name -> spec (e.g. "
                         f"'deadbeat: {{kind: deadbeat}}'), got a {type(agents_raw).__name__}")
    for name in agents_raw:
        check_identifier(name, f"{where}: agents: the agent name")
    agents = tuple(AgentSpec.from_dict(n, d, where) for n, d in agents_raw.items())
    variants_raw = data.pop("variants", None)
    variants = (VariantSpec("nominal"),)
    if variants_raw is not None:
        if not isinstance(variants_raw, list):
            raise ValueError(f"{where}: variants must be a list of mappings, got "
                             f"{variants_raw!r:.80}")
        out: list[VariantSpec] = []
        for i, item in enumerate(variants_raw):
            if isinstance(item, dict) and "name" not in item:
                raise ValueError(f"{where}: variants[{i}] needs a 'name' (a string)")
            if isinstance(item, dict) and isinstance(item["name"], str):
                check_identifier(item["name"], f"{where}: variants[{i}].name")
            variant = from_mapping(VariantSpec, item, where, section=f"variants[{i}]")
            taken = [v.name for v in out]
            if variant.name in taken:
                earlier = taken.index(variant.name)
                line = yaml_line(path, ("variants", i, "name"))
                raise ValueError(
                    f"{where}:{f' line {line}:' if line else ''} variants[{i}].name "
                    f"{variant.name!r} repeats variants[{earlier}] (their records would "
                    f"merge into one row): give each variant its own name")
            out.append(variant)
        variants = tuple(out)
    for key, unit in (("target_band", "speeds in m/s"), ("start_speed_range", "speeds in m/s"),
                      ("target_heading_band_deg", "heading changes in degrees")):
        if key in data and not isinstance(data[key], list | tuple):
            raise ValueError(f"{where}: {key} must be a pair [low, high] of {unit}, "
                             f"got {data[key]!r:.80}")
    return from_mapping(CompareConfig, data, where,
                        fixed={"name": path.stem, "agents": agents, "variants": variants})


def _named(path: Path, err: ValueError) -> ValueError:
    """``err`` with the file's name in front, unless it names it already."""
    return err if str(path) in str(err) else ValueError(f"{path}: {err}")


@dataclass(frozen=True)
class ScalingPreset:
    """A preset that runs the scaling experiment (:mod:`slip_gym.compare.scaling`): networks and
    tables with 2 and 3 inputs, tracking error against stored numbers. ``config`` is
    the experiment's YAML (default ``configs/agents/scaling.yaml``), ``overrides``
    change its fields."""

    name: str
    params: str = "human"
    config: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)


def load_preset(name_or_path: str | Path) -> CompareConfig | ScalingPreset:
    """A comparison preset, or a scaling preset (``experiment: scaling``)."""
    path = resolve_config_path(name_or_path, "compare")
    data = load_yaml(path)
    if data.get("experiment", "compare") == "scaling":
        data.pop("experiment")
        return from_mapping(ScalingPreset, data, str(path), fixed={"name": path.stem})
    if "experiment" in data and data["experiment"] != "compare":
        raise ValueError(f"{path}: experiment must be 'compare' or 'scaling', "
                         f"got {data['experiment']!r}")
    data.pop("experiment", None)
    return _compare_from_data(path, data)
