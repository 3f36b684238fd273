"""Strict YAML configuration loading.

Configs are YAML overrides of typed defaults, read into dataclasses by
:func:`from_mapping`: an unknown key is an error naming it and the file, so a typo never
silently falls back to a default, and a value of the wrong type one naming its dotted
path and the value.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml

from slip_gym import configs as _configs_package
from slip_gym.io import atomic_write_text
from slip_gym.slip.energy_policy import ApexHeightPolicy
from slip_gym.slip.params import SlipParams
from slip_gym.slip.template import TEMPLATE_KINDS, EnergyTemplate, Template

__all__ = [
    "CEILINGS",
    "CEILING_COSTS",
    "CONFIG_DIR",
    "IDENTIFIER_MAX",
    "UNIT_COSTS",
    "ConfigLoader",
    "ConfigTypeError",
    "SlipConfig",
    "atomic_write_text",
    "check_ceiling",
    "check_field_types",
    "check_identifier",
    "check_keys",
    "check_size",
    "coerce_value",
    "cost_estimate",
    "find_slip_config",
    "from_mapping",
    "load_energy_policy",
    "load_slip_config",
    "load_yaml",
    "parse_yaml",
    "resolve_config_path",
    "slip_agent_config",
    "slip_set_of",
    "yaml_line",
]

#: The shipped YAML files: ``configs/`` in a source checkout, installed as the
#: ``slip_gym.configs`` package (the folder of its ``__init__.py`` in both cases).
CONFIG_DIR = Path(_configs_package.__file__).resolve().parent


def resolve_config_path(name_or_path: str | Path, group: str) -> Path:
    """A YAML path as given, or ``configs/<group>/<name>.yaml`` for a bare name."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise FileNotFoundError(f"config file not found: {path}")
        return path
    candidate = CONFIG_DIR / group / f"{name_or_path}.yaml"
    if not candidate.is_file():
        available = sorted(p.stem for p in (CONFIG_DIR / group).glob("*.yaml"))
        raise ValueError(
            f"unknown {group} config {str(name_or_path)!r}; available: {available}"
        )
    return candidate


class ConfigLoader(yaml.SafeLoader):
    """PyYAML's safe loader for hand-written configs: no anchors or aliases (a few
    nested aliases expand to gigabytes: the "billion laughs"), no key given twice in
    one mapping, and YAML 1.2 floats, so ``3e-4`` is a number (YAML 1.1 reads it as a
    string)."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
            kind = "alias" if isinstance(event, yaml.AliasEvent) else "anchor"
            raise yaml.composer.ComposerError(
                None, None, f"YAML {kind} {'*&'[kind == 'anchor']}{event.anchor} not allowed "
                "in a config (write the values out)", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
        """PyYAML's mapping, but a key given twice is an error at its second line (PyYAML
        keeps the last value: a silently wrong config)."""
        if isinstance(node, yaml.MappingNode):
            first: dict[Any, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    seen = first.get(key)
                except TypeError:  # an unhashable key: PyYAML's own error follows
                    continue
                if seen is not None:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (first given on line {seen + 1})",
                        key_node.start_mark)
                first[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep)


ConfigLoader.yaml_implicit_resolvers = {
    k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
ConfigLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def parse_yaml(text: str, where: str = "<string>") -> Any:
    """Parse config text with :class:`ConfigLoader`; a syntax error, an anchor, an
    alias or a duplicate key raises ``ValueError`` naming ``where`` and the line."""
    try:
        return yaml.load(text, Loader=ConfigLoader)  # ConfigLoader is a SafeLoader
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(err, "problem", None) or str(err)
        raise ValueError(f"{where}:{line}: {problem}") from None


def load_yaml(path: str | Path) -> dict[str, Any]:
    """A YAML config file as a mapping (:func:`parse_yaml`; empty file: ``{}``)."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except UnicodeDecodeError as err:
        raise ValueError(f"{path}: not UTF-8 text ({err})") from None
    data = parse_yaml(text, str(path)) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def yaml_line(path: str | Path, keys: tuple[str | int, ...]) -> int | None:
    """The line (1-based) of the node at ``keys`` (mapping keys and list indices) in the
    YAML file ``path``, or None when it is not there: for messages about a value that
    is wrong only next to another one (a name given twice)."""
    try:
        node = yaml.compose(Path(path).read_text(encoding="utf-8"), Loader=ConfigLoader)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    for key in keys:
        if isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if k.value == key), None)
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int):
            node = node.value[key] if 0 <= key < len(node.value) else None
        else:
            node = None
        if node is None:
            return None
    return node.start_mark.line + 1


#: The longest name :func:`check_identifier` accepts [characters].
IDENTIFIER_MAX = 64
_IDENTIFIER = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*")


def check_identifier(value: Any, where: str) -> str:
    """``value`` when it is a name safe to become part of a file name: letters, digits,
    ``_``, ``-`` and ``.``, not starting with ``.``, at most :data:`IDENTIFIER_MAX`
    characters (no path separator, no ``..``, nothing absolute); else a ``ValueError``
    naming ``where`` and the value."""
    if not (isinstance(value, str) and len(value) <= IDENTIFIER_MAX
            and _IDENTIFIER.fullmatch(value)):
        raise ValueError(
            f"{where} must be a name of letters, digits, '_', '-' and '.' (not starting "
            f"with '.', at most {IDENTIFIER_MAX} characters), got {value!r:.80}"
        )
    return value


#: The ceiling of each count and size a config or the command line gives, checked
#: before anything is allocated (docs/guide.md lists them): ``compare.*`` the fields of
#: a comparison (``agents``, ``variants``: how many; ``*_in_all``: their products, see
#: :class:`~slip_gym.compare.config.CompareConfig`), ``evaluation.pairs`` the held-out
#: pairs (``evaluate --n-pairs``, ``train --eval-pairs``, PPO ``eval_pairs``),
#: ``dataset.samples`` the samples a network learns from (``generate-data --n-valid``,
#: ``n_valid``, ``n_samples``), ``table.cells`` the cells of a lookup table,
#: ``network.*`` and ``training.*`` the networks', ``ppo.*`` PPO's sizes (``rollout``:
#: ``n_steps x n_envs``), ``threads`` every thread or worker count, ``solver.*`` the
#: deadbeat solvers' iterations, ``cli.*`` the command line's lists and counts.
CEILINGS: dict[str, int] = {
    "compare.agents": 64, "compare.variants": 64, "compare.seeds": 1000,
    "compare.train_seeds": 100, "compare.episodes": 10_000, "compare.strides": 10_000,
    "compare.target_hold": 10_000, "compare.latency_queries": 1_000_000,
    "compare.bootstrap_reps": 100_000, "compare.workers": 256,
    "compare.strides_in_all": 10_000_000, "compare.bootstrap_in_all": 100_000_000,
    "evaluation.pairs": 1_000_000, "evaluation.episodes": 100_000,
    "dataset.samples": 10_000_000, "dataset.chunk": 10_000_000,
    "table.cells": 1_000_000,
    "network.width": 4096, "network.layers": 16,
    "training.batch_size": 1_000_000, "training.epochs": 1_000_000,
    "training.patience": 1_000_000,
    "ppo.total_timesteps": 1_000_000_000, "ppo.n_envs": 256, "ppo.rollout": 10_000_000,
    "ppo.n_epochs": 1000, "ppo.eval_freq": 1_000_000_000,
    "threads": 256,
    "solver.n_scan": 10_000, "solver.max_newton": 1000,
    "cli.curves": 100, "cli.targets": 100, "cli.hold": 10_000, "cli.sizes": 64,
}

#: What one unit of a bounded count costs: ``(peak memory [bytes], wall time [s])``,
#: measured by ``benchmarks/bench_ceilings.py`` (two x86-64 cores, shared; a compare
#: stride with the deadbeat agent, among the fastest). A value above its ceiling is
#: refused with these figures times the units it asks for: an order of magnitude, not
#: a promise.
UNIT_COSTS: dict[str, tuple[float, float]] = {
    "compare_stride": (320.0, 400e-6),
    "bootstrap_element": (20.0, 140e-9),
    "evaluation_pair": (96.0, 900e-6),
    "dataset_sample": (105.0, 30e-6),
    "table_cell": (47.0, 410e-6),
    "ppo_step": (0.0, 3.7e-3),
}


#: The :data:`UNIT_COSTS` entry of each ceiling whose cost grows with its value.
CEILING_COSTS: dict[str, str] = {
    "evaluation.pairs": "evaluation_pair", "dataset.samples": "dataset_sample",
    "table.cells": "table_cell", "ppo.total_timesteps": "ppo_step",
    "compare.strides_in_all": "compare_stride", "compare.bootstrap_in_all": "bootstrap_element",
}


def _amount(n_bytes: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n_bytes >= size:
            return f"{n_bytes / size:.3g} {unit}"
    return f"{n_bytes:.3g} B"


def _duration(seconds: float) -> str:
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def cost_estimate(units: float, cost: str) -> str:
    """``"about 8 GB of memory and 3.1 h"``: what ``units`` of ``UNIT_COSTS[cost]``
    take."""
    n_bytes, seconds = UNIT_COSTS[cost]
    parts = ([f"{_amount(units * n_bytes)} of memory"] if n_bytes else []) + (
        [_duration(units * seconds)] if seconds else [])
    return "about " + " and ".join(parts)


def check_ceiling(value: int, ceiling: int, where: str, cost: str | None = None,
                  units: float | None = None) -> None:
    """Refuse a count above its ceiling, before anything is allocated: a ``ValueError``
    naming ``where``, the value, the ceiling and, with ``cost`` (a key of
    :data:`UNIT_COSTS`), what ``units`` (default: ``value``) of it would take."""
    if value <= ceiling:
        return
    estimate = ""
    if cost is not None:
        n = value if units is None else units
        noun = cost.rsplit("_", 1)[-1] + "s"
        estimate = (f" ({n:.3g} {noun}{'' if units is None else ' in all'}: "
                    f"{cost_estimate(n, cost)})")
    raise ValueError(f"{where} is {value}, above its ceiling of {ceiling}{estimate}")


def check_size(value: int, key: str, where: str) -> None:
    """:func:`check_ceiling` against ``CEILINGS[key]``, with its :data:`CEILING_COSTS`
    estimate."""
    check_ceiling(value, CEILINGS[key], where, CEILING_COSTS.get(key))


def check_keys(data: Mapping[Any, Any], allowed: set[str] | frozenset[str], where: str) -> None:
    """Raise ``ValueError`` naming ``where``, every key of ``data`` not in ``allowed``
    and the allowed ones."""
    unknown = sorted(set(data) - set(allowed), key=str)
    if unknown:
        raise ValueError(
            f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}"
        )


@dataclass(frozen=True)
class SlipConfig:
    """A named SLIP parameter set with the operating ranges used by envs and agents.

    ``angle_min``/``angle_max`` [rad] bound the touchdown angle (the env's action
    space); ``speed_min``/``speed_max`` [m/s] bound the apex and target speeds agents
    are built for; ``target_min``/``target_max`` [m/s] (default: the speed bounds) bound
    the apex speeds the envs start from and the targets they ask for: a band of speeds
    that some angle in the bounds can hold (a fixed point of the map), so that a held
    target stays reachable. ``azimuth_max`` [rad] bounds the leg azimuth of the spatial
    model, ``|psi| <= azimuth_max`` (measured from the apex velocity, positive to the
    left; default 20 degrees), and ``heading_max`` [rad] the target heading change per
    stride its steering agents are built for, ``|dtheta*| <= heading_max`` (default 30
    degrees). ``template`` names the one template kind the set is made for (``spatial``
    for a steering set that shares its SLIP parameters with a planar one), or None: any
    (:func:`find_slip_config`).
    """

    name: str
    params: SlipParams
    angle_min: float
    angle_max: float
    speed_min: float
    speed_max: float
    target_min: float | None = None
    target_max: float | None = None
    azimuth_max: float = math.radians(20.0)
    heading_max: float = math.radians(30.0)
    template: str | None = None

    def __post_init__(self) -> None:
        if self.target_min is None:
            object.__setattr__(self, "target_min", self.speed_min)
        if self.target_max is None:
            object.__setattr__(self, "target_max", self.speed_max)
        for field in ("angle_min", "angle_max", "speed_min", "speed_max", "target_min",
                      "target_max", "azimuth_max", "heading_max"):
            value = getattr(self, field)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"SlipConfig.{field} must be a finite number, got {value!r}")
        if not 0.0 < self.angle_min < self.angle_max <= math.pi / 2:
            raise ValueError(
                f"need 0 < angle_min < angle_max <= pi/2, got angle_min={self.angle_min!r}, "
                f"angle_max={self.angle_max!r}"
            )
        if not 0.0 < self.azimuth_max < math.pi / 2:
            raise ValueError(f"need 0 < azimuth_max < pi/2, got azimuth_max={self.azimuth_max!r}")
        if not 0.0 < self.heading_max <= math.pi / 2:
            raise ValueError(f"need 0 < heading_max <= pi/2, got heading_max={self.heading_max!r}")
        if self.template is not None and self.template not in TEMPLATE_KINDS:
            raise ValueError(f"template must be one of {list(TEMPLATE_KINDS)} or None, got "
                             f"{self.template!r:.80}")
        if not 0.0 <= self.speed_min < self.speed_max <= self.params.max_apex_speed:
            raise ValueError(
                f"need 0 <= speed_min < speed_max <= max_apex_speed="
                f"{self.params.max_apex_speed:.4g}, got speed_min={self.speed_min!r}, "
                f"speed_max={self.speed_max!r}"
            )
        if not 0.0 <= self.target_min < self.target_max <= self.params.max_apex_speed:
            raise ValueError(
                f"need 0 <= target_min < target_max <= max_apex_speed, got target_min="
                f"{self.target_min!r}, target_max={self.target_max!r}"
            )


class ConfigTypeError(TypeError, ValueError):
    """A config value of the wrong type (a ``TypeError`` and, for callers that catch
    config mistakes as such, a ``ValueError``)."""


def _type_name(hint: Any) -> str:
    return getattr(hint, "__name__", None) or str(hint).replace("typing.", "")


def _label(where: str, path: str) -> str:
    """How a message names the value at the dotted ``path`` of the config ``where``."""
    if not path or not where:
        return where or path
    return f"{where}{path}" if path.startswith("[") else f"{where}: {path}"


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def coerce_value(value: Any, hint: Any, name: str) -> Any:
    """``value`` checked against the annotation ``hint`` (float, int, bool, str, their
    ``| None``, ``tuple[X, ...]``, ``tuple[X, Y]``, ``Literal[...]``, ``dict[...]``,
    ``Any``, a dataclass: built from a mapping with :func:`from_mapping`), converted
    where the conversion loses nothing (int -> float, an integral float -> int, a list
    -> tuple). Anything else raises :class:`ConfigTypeError` naming ``name``."""
    return _coerce(value, hint, name, "")


def _coerce(value: Any, hint: Any, where: str, path: str) -> Any:
    """:func:`coerce_value` of the value at ``path`` (dotted field names and ``[i]``
    indices) of the config ``where``."""
    name = _label(where, path)
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if hint is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [arg for arg in args if arg is not type(None)]
        if len(options) == 1:  # X | None: X's own message
            return _coerce(value, options[0], where, path)
        for arg in options:
            try:
                return _coerce(value, arg, where, path)
            except ConfigTypeError:
                continue
        raise ConfigTypeError(f"{name} must be {_type_name(hint)}, got {value!r:.80}")
    if origin is typing.Literal:
        if any(type(a) is type(value) and a == value for a in args):
            return value
        raise ConfigTypeError(f"{name} must be one of {list(args)}, got {value!r:.80}")
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigTypeError(f"{name} must be a number, got {value!r:.80}")
        try:
            return float(value)
        except OverflowError:
            raise ConfigTypeError(f"{name} is too large for a float: {value!r:.80}") from None
    if hint is int:
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigTypeError(f"{name} must be an integer, got {value!r:.80}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigTypeError(f"{name} must be true or false, got {value!r:.80}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigTypeError(f"{name} must be a string, got {value!r:.80}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigTypeError(f"{name} must be a list, got {value!r:.80}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], where, f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigTypeError(f"{name} must hold {len(args)} values, got {value!r:.80}")
        return tuple(_coerce(v, a, where, f"{path}[{i}]")
                     for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if origin is dict or hint is dict:
        if not isinstance(value, dict):
            raise ConfigTypeError(f"{name} must be a mapping, got {value!r:.80}")
        return value
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        if isinstance(value, hint):
            return value
        return _build(hint, value, where, path)
    if isinstance(hint, type) and not isinstance(value, hint):
        raise ConfigTypeError(f"{name} must be a {hint.__name__}, got {value!r:.80}")
    return value


@functools.cache
def _field_hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def check_field_types(obj: Any, where: str | None = None) -> None:
    """Check (and losslessly convert, see :func:`coerce_value`) every field of the
    dataclass ``obj`` against its annotation; call it first in ``__post_init__``."""
    hints = _field_hints(type(obj))
    prefix = where or type(obj).__name__
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        checked = coerce_value(value, hints[f.name], f"{prefix}.{f.name}")
        if checked is not value:
            object.__setattr__(obj, f.name, checked)


T = TypeVar("T")


def from_mapping(cls: type[T], data: Any, where: str, *, section: str = "",
                 fixed: Mapping[str, Any] | None = None) -> T:
    """The dataclass ``cls`` built strictly from the mapping ``data`` (a YAML section).

    Each key names a field (its ``init`` fields; ``fixed`` gives some of them from the
    caller instead, and those are no keys); a key of another name is a ``ValueError``
    naming it, the allowed keys and ``where``. Each value is checked against the field's
    annotation with :func:`coerce_value`, converted where that loses nothing; a
    dataclass-typed field is built from a nested mapping the same way. A field the
    mapping leaves out takes the dataclass default (one without a default is a
    ``ValueError`` naming it). The fields named in a ``ClassVar`` ``angle_fields`` of
    ``cls`` [rad] may be given in degrees under ``<name>_deg`` instead. A wrong value is a
    :class:`ConfigTypeError` naming ``where``, the dotted path of the field and the
    value (``section``: the dotted path of ``data`` itself in ``where``, as
    ``agents.ppo``); an error of the dataclass's own checks gets ``where`` and
    ``section`` in front."""
    return _build(cls, data, where, section, fixed)


def _build(cls: type[T], data: Any, where: str, path: str,
           fixed: Mapping[str, Any] | None = None) -> T:
    here = _label(where, path)
    if not isinstance(data, Mapping):
        raise ConfigTypeError(f"{here} must be a mapping, got {data!r:.80}")
    fixed = dict(fixed or {})
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init and f.name not in fixed}
    angles = tuple(a for a in getattr(cls, "angle_fields", ()) if a in fields)
    check_keys(data, set(fields) | {f"{a}_deg" for a in angles}, here)
    hints = _field_hints(cls)
    values = {name: _coerce(data[name], hints[name], where, _join(path, name))
              for name in fields if name in data}
    for name in angles:
        key = f"{name}_deg"
        if key in data:
            if name in data:
                raise ValueError(f"{here}: give {name} [rad] or {key} [deg], not both")
            values[name] = math.radians(_coerce(data[key], float, where, _join(path, key)))
    missing = [name for name, f in fields.items() if name not in values
               and f.default is dataclasses.MISSING
               and f.default_factory is dataclasses.MISSING]
    if missing:
        raise ValueError(f"{here}: missing key(s) {missing}")
    try:
        return cls(**fixed, **values)
    except ValueError as err:
        if not here or here in str(err):
            raise
        kind = ConfigTypeError if isinstance(err, ConfigTypeError) else ValueError
        raise kind(f"{here}: {err}") from None


@dataclass(frozen=True)
class _SlipBounds:
    """The ``bounds`` section of a SLIP set: angles [deg], speeds [m/s]."""

    angle_min_deg: float
    angle_max_deg: float
    speed_min: float
    speed_max: float
    target_min: float | None = None
    target_max: float | None = None
    azimuth_max_deg: float = 20.0
    heading_max_deg: float = 30.0


@dataclass(frozen=True)
class _SlipFile:
    """A ``configs/slip/<name>.yaml`` file as written (``params``: the five
    :class:`~slip_gym.slip.params.SlipParams` fields, all of them; ``template``: the
    template kind the set is made for, left out for any; ``agent_configs``: agent name
    -> the file in ``configs/agents/`` its agents of that name are built with by
    default, see :func:`slip_agent_config`)."""

    params: dict[str, Any]
    bounds: _SlipBounds
    description: str = ""
    energy_policy: ApexHeightPolicy | None = None
    template: Literal["planar", "energy", "spatial"] | None = None
    agent_configs: dict[str, str] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        for kind, file in self.agent_configs.items():
            check_identifier(kind, "agent_configs: an agent name")
            check_identifier(file, f"agent_configs: {kind}")
            if not (CONFIG_DIR / "agents" / file).is_file():
                raise ValueError(f"agent_configs: {kind}: no file {file!r} in "
                                 f"{CONFIG_DIR / 'agents'}")


def _load_slip_file(name_or_path: str | Path) -> tuple[Path, _SlipFile]:
    path = resolve_config_path(name_or_path, "slip")
    return path, from_mapping(_SlipFile, load_yaml(path), str(path))


def load_slip_config(name_or_path: str | Path = "human") -> SlipConfig:
    """Load ``configs/slip/<name>.yaml`` (or a YAML path) strictly."""
    path, data = _load_slip_file(name_or_path)
    try:
        params = SlipParams.from_dict(data.params)
    except ValueError as err:
        raise ValueError(f"{path}: params: {err}") from None
    bounds = data.bounds
    try:
        return SlipConfig(
            name=path.stem,
            params=params,
            angle_min=math.radians(bounds.angle_min_deg),
            angle_max=math.radians(bounds.angle_max_deg),
            speed_min=bounds.speed_min,
            speed_max=bounds.speed_max,
            target_min=bounds.target_min,
            target_max=bounds.target_max,
            azimuth_max=math.radians(bounds.azimuth_max_deg),
            heading_max=math.radians(bounds.heading_max_deg),
            template=data.template,
        )
    except ValueError as err:
        raise ValueError(f"{path}: bounds: {err}") from None


def slip_agent_config(name_or_path: str | Path, kind: str) -> Path | None:
    """The agent config (a file in ``configs/agents/``) the SLIP set ``name_or_path``
    names for agent ``kind`` in its ``agent_configs`` section (``lookup_table_3d:
    lookup_table_3d_g1.yaml``: a grid for the set's scale), or None when it names none."""
    file = _load_slip_file(name_or_path)[1].agent_configs.get(kind)
    return None if file is None else CONFIG_DIR / "agents" / file


def load_energy_policy(name_or_path: str | Path) -> ApexHeightPolicy | None:
    """The ``energy_policy`` section (``apex_height`` [m], optional ``speed_step``
    [m/s]) of ``configs/slip/<name>.yaml`` (or a YAML path) as an
    :class:`~slip_gym.slip.energy_policy.ApexHeightPolicy`; None when the set has none.
    Unknown keys and bad values raise ``ValueError`` naming the file."""
    return _load_slip_file(name_or_path)[1].energy_policy


def _named_sets(params: SlipParams, kind: str | None) -> list[tuple[Path, SlipConfig]]:
    """The sets of ``configs/slip/`` with parameters ``params`` that serve the template
    ``kind``, those made for it (their ``template``) first, then those made for any;
    sorted by name within each. ``kind`` None: the sets made for any."""
    found = [(path, load_slip_config(path))
             for path in sorted((CONFIG_DIR / "slip").glob("*.yaml"))]
    found = [(path, slip) for path, slip in found if slip.params == params]
    own = [(path, slip) for path, slip in found if kind is not None and slip.template == kind]
    return own + [(path, slip) for path, slip in found if slip.template is None]


def slip_set_of(template: Template) -> str:
    """The name of the set in ``configs/slip/`` that ``template`` is made of: its SLIP
    parameters and, for the energy template, its energy policy (``g1_energy`` and
    ``g1_v2`` share the parameters); a set made for the template's kind comes before one
    made for any (``g1_steer`` and ``g1_v1`` share the parameters: ``g1_steer`` for the
    spatial template, ``g1_v1`` for the planar one); ``ValueError`` naming the template
    when none is."""
    for path, _slip in _named_sets(template.params, template.kind):
        policy = load_energy_policy(path)
        if not isinstance(template, EnergyTemplate) or policy == template.policy:
            return path.stem
    raise ValueError(f"no SLIP set in {CONFIG_DIR / 'slip'} is {template.describe()}")


def find_slip_config(params: SlipParams, kind: str | None = None) -> SlipConfig | None:
    """The named set in ``configs/slip/`` whose parameters equal ``params`` (with its
    bounds), or None when they belong to none. With ``kind`` (a template kind) a set made
    for that kind comes first (see :func:`slip_set_of`); a set made for another kind
    is never the answer."""
    found = _named_sets(params, kind)
    return found[0][1] if found else None
