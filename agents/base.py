"""The foot-placement agent interface, agent configs and the saved-agent format.

A planar agent (:class:`FootPlacementAgent`) maps a flight apex
``[apex_speed, target_speed]`` (m/s) to a touchdown angle (rad, from the horizontal
ground, in the running direction); a steering agent (:class:`SteeringAgent`) maps
``[apex_speed, target_speed, target_heading_change]`` (m/s, m/s, rad) to
``[touchdown_angle, azimuth]`` (rad; the azimuth from the apex velocity, positive to the
left) for the spatial SLIP; an agent of the energy-regulating template
(:class:`EnergyAgent`) answers ``[apex_speed, target_speed]`` with a touchdown angle for
an apex at the policy's height, and ``touchdown_angle_at_energy`` with the energy as a
third input. Every agent offers

- ``touchdown_angle(apex_speed, target_speed)`` (planar) or
  ``touchdown_action(apex_speed, target_speed, target_heading_change)`` (steering):
  numpy broadcasting, float64 radians; scalars (Python or numpy numbers, 0-d arrays)
  give floats through a fast scalar path; strings, bytes and complex numbers are a
  ``TypeError``; an input that is not physical gives a NaN action (every agent: a NaN,
  infinite or negative speed, or one faster than the template's apex can be,
  :func:`physical_speeds`; no angle is right for a speed that is not a speed, and a NaN
  action is refused by the envs);
- ``predict(observation, state=None, episode_start=None, deterministic=True)``: the
  stable-baselines3 signature, so ``evaluate_policy`` drives any agent.

All share :class:`AgentBase`: parameters, the template check, ``predict`` and
persistence.

Each algorithm is one class deriving from :class:`AgentBase`, written once over the
template: its options are plain frozen dataclasses, composed with the template's
operating region (:data:`REGIONS`: :class:`AgentConfig`, :class:`SteeringConfig`,
:class:`EnergyConfig`) into each template's config by :func:`compose_config` (single
inheritance, from the region); :func:`template_agents` joins the algorithm with each
template's interface (:data:`INTERFACES`: :class:`FootPlacementAgent`,
:class:`SteeringAgent`, :class:`EnergyAgent`) into the agent classes the registry names.
The algorithm implements the interface's batch answer (``_angles``, ``_actions``,
``_angles_at_energy``) and, where one query has a faster path, ``_angle`` or
``_action`` (:func:`scalar_or_array` dispatches between them); where the math differs
by template (the deadbeat kernels, the Raibert formulas) it branches on
``self.template_kind``.

A saved agent is a directory::

    agent.json      kind, SLIP parameters, config, dataset hash, package version, extras,
                    the list of its payload files and their digest
    <payload>       the agent's weights / table (one or more files, agent-specific)

Other files in the directory (a ``.DS_Store``, notes) are not part of the agent: the
digest covers ``agent.json`` and the files it lists, nothing else. A saved agent is
written into a temporary sibling directory and renamed into place, so a reader sees
the old agent or the new one, never half of one.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
import time
import typing
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any, ClassVar

import numpy as np

from slip_gym import __version__
from slip_gym.config import (
    CONFIG_DIR,
    SlipConfig,
    check_field_types,
    check_size,
    find_slip_config,
    from_mapping,
    load_energy_policy,
    load_slip_config,
    load_yaml,
)
from slip_gym.io import check_output_dir, staged_dir
from slip_gym.slip.energy_policy import ApexHeightPolicy
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import as_real_array
from slip_gym.slip.template import (
    Template,
    TemplateMismatchError,
    make_template,
    params_text,
)

__all__ = [
    "METADATA_FILE",
    "PAYLOAD_NAMES",
    "AgentBase",
    "AgentConfig",
    "AgentFileError",
    "FootPlacementAgent",
    "ParamsMismatchError",
    "SteeringAgent",
    "SteeringConfig",
    "TemplateMismatchError",
    "agent_folder_names",
    "as_scalar",
    "check_counts",
    "check_sizes",
    "env_template",
    "human_bounds",
    "human_default",
    "load_agent_config",
    "nan_where_not_finite",
    "payload_digest",
    "physical_speeds",
    "radians_from_deg_keys",
    "read_metadata",
    "scalar_or_array",
    "speed_limit",
    "verify_saved_agent",
]

METADATA_FILE = "agent.json"
#: 3: ``agent.json`` lists its payload files (``payload_files``) and holds
#: ``payload_sha256``, a digest of itself and those files (2: of every file in the folder).
FORMAT_VERSION = 3
#: Formats this version reads (1: before the digest, so nothing shows an edit: loaded
#: only when trusted, ``trust_old_format``, with a warning).
READABLE_FORMATS = (1, 2, 3)
DIGEST_KEY = "payload_sha256"
PAYLOAD_KEY = "payload_files"
#: The payload files the agents of this package write: what an agent folder of format 2
#: (which lists none) holds beside ``agent.json`` and the training logs.
PAYLOAD_NAMES = frozenset({"table.npy", "weights.npz", "model.pt", "model.zip"})


#: An agent built for one template (kind, SLIP parameters, energy policy) is used with
#: another: the one error type of every such refusal, whose message names both (the name
#: agents raised before templates had one of their own).
ParamsMismatchError = TemplateMismatchError


class AgentFileError(ValueError):
    """A saved agent cannot be used as it is: unreadable, corrupt, edited since it was
    saved, or of an unknown format. The message names the directory or file."""


def radians_from_deg_keys(data: dict[str, Any], names: tuple[str, ...],
                          where: str) -> dict[str, float]:
    """``{name: radians}`` for each ``<name>_deg`` key of ``data`` (degrees) whose name is
    in ``names``; a ``ValueError`` naming ``where`` when both forms are given or the value
    is not a number."""
    out = {}
    for name in names:
        key = f"{name}_deg"
        if key not in data:
            continue
        if name in data:
            raise ValueError(f"{where}: give {name} [rad] or {key} [deg], not both")
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, float | int):
            raise ValueError(f"{where}: {key} must be a number, got {value!r}")
        out[name] = math.radians(value)
    return out


def check_counts(config: Any, minimum: int, *names: str) -> None:
    """Refuse (``ValueError`` naming the field and value) a field of ``config`` in
    ``names`` that is not an int of at least ``minimum`` (bools are not counts)."""
    for name in names:
        value = getattr(config, name)
        if isinstance(value, bool) or not (isinstance(value, int) and value >= minimum):
            raise ValueError(f"{type(config).__name__}.{name} must be an int >= {minimum}, "
                             f"got {value!r}")


def check_sizes(config: Any, **ceilings: str) -> None:
    """Refuse (``ValueError`` naming the field, the ceiling and what the value would
    take) a count field of ``config`` above its ceiling: ``ceilings`` maps a field name
    to its key in :data:`~slip_gym.config.CEILINGS`; a tuple field (network widths) has
    each value checked and its length against ``network.layers``."""
    for name, key in ceilings.items():
        value = getattr(config, name)
        where = f"{type(config).__name__}.{name}"
        if isinstance(value, tuple):
            check_size(len(value), "network.layers", f"the length of {where}")
            for i, v in enumerate(value):
                check_size(v, key, f"{where}[{i}]")
        elif isinstance(value, int) and not isinstance(value, bool):
            check_size(value, key, where)


@functools.cache
def human_bounds() -> SlipConfig:
    """The ``human`` set of ``configs/slip/`` whose bounds are the configs' defaults."""
    return load_slip_config("human")


def human_default(name: str) -> Any:
    """A dataclass field defaulting to bound ``name`` of the ``human`` set."""
    return field(default_factory=lambda: getattr(human_bounds(), name))


@dataclass(frozen=True)
class AgentConfig:
    """Options every agent shares: the operating region it serves.

    ``angle_min``/``angle_max`` bound the touchdown angle [rad]; ``speed_min``/
    ``speed_max`` bound the apex and target speeds [m/s] the agent is built or trained
    for. Defaults: the bounds of ``configs/slip/human.yaml``. A mapping given to
    :meth:`from_dict` (a YAML file, ``agents.make`` keywords, a saved ``agent.json``) may
    give an angle in degrees under its name with ``_deg`` appended (``angle_min_deg``).
    """

    angle_min: float = human_default("angle_min")
    angle_max: float = human_default("angle_max")
    speed_min: float = human_default("speed_min")
    speed_max: float = human_default("speed_max")

    #: The fields that hold angles [rad] (``<name>_deg`` in a mapping gives degrees).
    angle_fields: ClassVar[tuple[str, ...]] = ("angle_min", "angle_max")

    def __post_init__(self) -> None:
        check_field_types(self)
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float | int) and not isinstance(value, bool):
                if not math.isfinite(value):
                    raise ValueError(
                        f"{type(self).__name__}.{f.name} must be finite, got {value!r}"
                    )
        if not 0.0 < self.angle_min < self.angle_max <= 0.5 * math.pi:
            raise ValueError(
                f"need 0 < angle_min < angle_max <= pi/2 rad, got {self.angle_min!r}, "
                f"{self.angle_max!r}"
            )
        if not 0.0 <= self.speed_min < self.speed_max:
            raise ValueError(
                f"need 0 <= speed_min < speed_max, got {self.speed_min!r}, {self.speed_max!r}"
            )

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def field_names(cls) -> frozenset[str]:
        return frozenset(f.name for f in dataclasses.fields(cls))

    @classmethod
    def accepted_keys(cls) -> frozenset[str]:
        """The field names and, for the angle fields, their ``_deg`` forms."""
        return cls.field_names() | {f"{name}_deg" for name in cls.angle_fields}

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "config") -> AgentConfig:
        """Build strictly (:func:`~slip_gym.config.from_mapping`, the one loader of every
        config): an unknown key is a ``ValueError`` naming it and ``where``; ``<angle>_deg``
        keys are converted to radians."""
        return from_mapping(cls, data, where)


@dataclass(frozen=True)
class SteeringConfig(AgentConfig):
    """The operating region of a steering agent: :class:`AgentConfig`'s plus
    ``azimuth_max`` (``|psi| <= azimuth_max`` [rad]; the human set's 20 degrees) and
    ``heading_max``: the largest target heading change per stride [rad] the agent is
    built for: the range a table or a network covers (beyond it they extrapolate or
    clamp) and the held-out targets it is evaluated on span."""

    azimuth_max: float = human_default("azimuth_max")
    heading_max: float = math.radians(30.0)

    angle_fields: ClassVar[tuple[str, ...]] = ("angle_min", "angle_max", "azimuth_max",
                                               "heading_max")

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 < self.azimuth_max < 0.5 * math.pi:
            raise ValueError(
                f"{type(self).__name__}.azimuth_max must be in (0, pi/2) rad, got "
                f"{self.azimuth_max!r}"
            )
        if not 0.0 < self.heading_max <= 0.5 * math.pi:
            raise ValueError(
                f"{type(self).__name__}.heading_max must be in (0, pi/2] rad, got "
                f"{self.heading_max!r}"
            )


@dataclass(frozen=True)
class EnergyConfig(AgentConfig):
    """The operating region of an agent of the energy-regulating template:
    :class:`AgentConfig`'s plus the energy policy it answers for, ``apex_height`` [m]
    and ``speed_step`` [m/s] (the policy's ``h*`` and ``dv_max``; None takes them from
    the ``energy_policy`` section of the agent's SLIP set), and the options of the
    deadbeat solve every agent of the template labels, tabulates or calibrates with:
    ``n_scan`` angles of the initial scan, ``speed_tol`` [m/s] (stop when ``|f - v_cmd|``
    is below it), ``angle_tol`` [rad] (stop when the bracket is narrower)."""

    n_scan: int = 48
    speed_tol: float = 1e-10
    angle_tol: float = 1e-13
    apex_height: float | None = None
    speed_step: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        check_counts(self, 3, "n_scan")
        check_sizes(self, n_scan="solver.n_scan")
        if not (self.speed_tol > 0.0 and self.angle_tol > 0.0):
            raise ValueError(f"{type(self).__name__}.speed_tol and angle_tol must be "
                             f"positive, got {self.speed_tol!r}, {self.angle_tol!r}")
        if self.apex_height is not None or self.speed_step is not None:
            ApexHeightPolicy(0.5 if self.apex_height is None else self.apex_height,
                             0.1 if self.speed_step is None else self.speed_step)


#: The config of each template's operating region (the base of its agents' configs).
REGIONS: dict[str, type[AgentConfig]] = {"planar": AgentConfig, "spatial": SteeringConfig,
                                         "energy": EnergyConfig}


def compose_config(name: str, region: type[AgentConfig], *options: type,
                   doc: str | None = None, **class_attributes: Any) -> type[AgentConfig]:
    """The frozen config dataclass ``name`` of an agent: the fields of ``region`` (a
    template's operating region, :data:`REGIONS`) followed by those of each ``options``
    dataclass (an algorithm's options; a later one's field of the same name wins),
    derived from ``region`` alone. Its ``__post_init__`` checks the region, then runs
    each option class's own ``__post_init__`` on it; the options' methods and class
    settings (``ClassVar``) are the config's too, ``class_attributes`` overriding them."""
    hints: dict[str, Any] = {}
    specs: dict[str, Any] = {}
    for opt in options:
        hints |= typing.get_type_hints(opt)
        for f in dataclasses.fields(opt):
            specs[f.name] = dataclasses.field(default=f.default, default_factory=f.default_factory)
    checks = [opt.__post_init__ for opt in options if hasattr(opt, "__post_init__")]

    def __post_init__(self: Any) -> None:
        region.__post_init__(self)
        for check in checks:
            check(self)

    namespace = {"__post_init__": __post_init__, "__doc__": doc or options[-1].__doc__,
                 **class_attributes}
    for opt in options:  # the options' methods and class settings, not dataclass machinery
        for klass in opt.__mro__[:-1]:
            for key, value in vars(klass).items():
                if not key.startswith("__") and key not in specs:
                    namespace.setdefault(key, value)
    cls = dataclasses.make_dataclass(name, [(k, hints[k], v) for k, v in specs.items()],
                                     bases=(region,), frozen=True, namespace=namespace)
    cls.__qualname__, cls.__module__ = name, options[-1].__module__
    return cls


def load_agent_config(kind: str, path: str | Path | None = None) -> dict[str, Any]:
    """The YAML overrides for an agent: ``path`` or ``configs/agents/<kind>.yaml``."""
    file = Path(path) if path is not None else CONFIG_DIR / "agents" / f"{kind}.yaml"
    if not file.is_file():
        raise FileNotFoundError(f"agent config not found: {file}")
    return load_yaml(file)


def read_metadata(directory: str | Path) -> dict[str, Any]:
    """The ``agent.json`` of a saved agent (a mapping with ``kind``, ``slip_params`` and
    ``config``; anything else raises :class:`AgentFileError` naming the file)."""
    file = Path(directory) / METADATA_FILE
    if not file.is_file():
        raise FileNotFoundError(f"{directory} is not a saved agent (no {METADATA_FILE})")
    try:
        with open(file, encoding="utf-8") as fh:
            meta = _from_standard_json(json.load(fh))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise AgentFileError(f"{file}: not readable as JSON ({err})") from None
    except RecursionError:
        raise AgentFileError(f"{file}: nested too deeply to be an agent's metadata") from None
    if not isinstance(meta, dict):
        raise AgentFileError(f"{file}: must hold a JSON object, got {type(meta).__name__}")
    for key, kind in (("kind", str), ("slip_params", dict), ("config", dict)):
        if key not in meta:
            raise AgentFileError(f"{file}: missing {key!r}")
        if not isinstance(meta[key], kind):
            raise AgentFileError(f"{file}: {key!r} must be a {kind.__name__}, got "
                                 f"{type(meta[key]).__name__}")
    return meta


def _payload_files(directory: Path, skip: tuple[str, ...]) -> list[Path]:
    """Every file under ``directory`` but ``agent.json`` and the folders ``skip``."""
    files = []
    for path in sorted(directory.rglob("*")):
        rel = path.relative_to(directory)
        if rel.parts[0] in skip or rel.name == METADATA_FILE or not path.is_file():
            continue
        files.append(path)
    return files


def _listed_files(directory: Path, metadata: dict[str, Any]) -> list[Path]:
    """The payload files ``agent.json`` lists (format 3), each a relative path inside
    ``directory`` that exists; else :class:`AgentFileError` naming the entry."""
    listed = metadata.get(PAYLOAD_KEY)
    if not (isinstance(listed, list) and all(isinstance(n, str) for n in listed)):
        raise AgentFileError(f"{directory}: {METADATA_FILE} must list its payload files "
                             f"({PAYLOAD_KEY}: a list of names), got {listed!r:.80}")
    if len(set(listed)) != len(listed):
        raise AgentFileError(f"{directory}: {METADATA_FILE} lists a payload file twice")
    files = []
    for name in sorted(listed):
        rel = PurePosixPath(name)
        if (not name or rel.is_absolute() or ".." in rel.parts or rel.as_posix() != name
                or "\\" in name or rel.name == METADATA_FILE):
            raise AgentFileError(f"{directory}: {METADATA_FILE} lists {name!r}, which is not "
                                 "a file name inside the agent's folder")
        path = directory / rel
        if not path.is_file():
            raise AgentFileError(f"{directory}: payload file {name} listed in "
                                 f"{METADATA_FILE} is missing")
        files.append(path)
    return files


def _digest(directory: Path, metadata: dict[str, Any], files: list[Path]) -> str:
    h = hashlib.sha256()
    meta = {k: v for k, v in metadata.items() if k != DIGEST_KEY}
    h.update(json.dumps(meta, sort_keys=True, default=_json_default).encode())
    for path in files:
        h.update(b"\0" + path.relative_to(directory).as_posix().encode() + b"\0")
        with open(path, "rb") as fh:
            h.update(hashlib.file_digest(fh, "sha256").digest())
    return h.hexdigest()


def payload_digest(directory: str | Path, metadata: dict[str, Any],
                   skip: tuple[str, ...] = ("tensorboard", "checkpoints")) -> str:
    """sha256 over ``agent.json`` (all but its digest) and the payload files (name and
    bytes): those ``agent.json`` lists, or for format 2 every file of the folder but
    the training-log folders ``skip``."""
    directory = Path(directory)
    if metadata.get("format_version") == 2:
        return _digest(directory, metadata, _payload_files(directory, skip))
    return _digest(directory, metadata, _listed_files(directory, metadata))


def verify_saved_agent(directory: str | Path, metadata: dict[str, Any],
                       trust_old_format: bool = False) -> None:
    """Refuse an unknown ``format_version``, a format-2 or -3 agent whose payload files
    or ``agent.json`` changed since it was saved, and a format-1 agent (saved before the
    digest: an edit cannot be detected) unless ``trust_old_format``, with which it is
    loaded with a warning (:class:`AgentFileError`).

    Files a format-3 ``agent.json`` does not list are not part of the agent and are
    ignored. Format 2 covered every file of the folder: a file added since (one not
    in :data:`PAYLOAD_NAMES`) is ignored, with a warning naming it, when the digest
    holds without it."""
    import warnings

    version = metadata.get("format_version")
    if isinstance(version, bool) or version not in READABLE_FORMATS:
        raise AgentFileError(
            f"{directory}: unknown agent format_version {version!r} (this version of "
            f"slip_gym reads {list(READABLE_FORMATS)})"
        )
    if version == 1:
        if not trust_old_format:
            raise AgentFileError(
                f"{directory}: saved in agent format 1, before agents carried a digest, so an "
                f"edit of its files cannot be detected; if you trust them, load it with "
                f"--trust-old-format (Python: agents.load(..., trust_old_format=True)) and "
                f"save it again"
            )
        warnings.warn(f"{directory}: saved before agents carried a digest (format 1); loaded "
                      "unverified as trusted; save it again to add one", UserWarning,
                      stacklevel=3)
        return
    expected = metadata.get(DIGEST_KEY)
    if not isinstance(expected, str):
        raise AgentFileError(f"{directory}: {METADATA_FILE} has no {DIGEST_KEY}")
    directory = Path(directory)
    if payload_digest(directory, metadata) == expected:
        return
    extra: list[str] = []
    if version == 2:
        files = _payload_files(directory, AgentBase.KEEP_ON_SAVE)
        payload = [p for p in files if p.relative_to(directory).as_posix() in PAYLOAD_NAMES]
        extra = [p.relative_to(directory).as_posix() for p in files if p not in payload]
        if extra and _digest(directory, metadata, payload) == expected:
            warnings.warn(f"{directory}: ignored {', '.join(extra)}: not part of the agent "
                          "(save it again to list its payload files)", UserWarning,
                          stacklevel=3)
            return
    raise AgentFileError(
        f"{directory}: {METADATA_FILE} or the payload files changed since the agent was "
        f"saved (digest mismatch); refusing to load it"
    )


def agent_folder_names(directory: str | Path) -> set[str]:
    """What an agent folder of this package holds at its top level (for
    :func:`~slip_gym.io.check_output_dir`): ``agent.json``, the :data:`PAYLOAD_NAMES`,
    the training-log folders (``name/``) and, where ``agent.json`` is of format 3 and
    holds, the payload files it lists."""
    directory = Path(directory)
    names = {METADATA_FILE, *PAYLOAD_NAMES, *(f"{n}/" for n in AgentBase.KEEP_ON_SAVE)}
    try:
        meta = read_metadata(directory)
        if meta.get("format_version") == FORMAT_VERSION:
            verify_saved_agent(directory, meta)
            for path in _listed_files(directory, meta):
                parts = path.relative_to(directory).parts
                names.add(parts[0] if len(parts) == 1 else f"{parts[0]}/")
    except (OSError, ValueError):
        pass  # not a readable agent of this format: only the fixed names are ours
    return names


def as_scalar(value: Any) -> float | None:
    """``value`` as a Python float when it is a single real number (float, int, numpy
    scalar, 0-d array), else None (arrays, sequences and anything else)."""
    kind = type(value)
    if kind is float:
        return value
    if kind in _NUMBER_TYPES:
        return float(value)
    if kind is np.ndarray and value.ndim == 0 and value.dtype.kind in "fiu":
        return float(value)
    return None


#: Exact types :func:`as_scalar` converts (a set lookup: cheaper than ``isinstance``).
_NUMBER_TYPES = frozenset({int, np.float16, np.float32, np.float64, np.longdouble, np.int8,
                           np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32,
                           np.uint64})
#: The scalar types of the agents' fast path (Python and numpy floats).
_FLOAT_TYPES = frozenset({float, np.float64, np.float32})
#: The observation dtypes of ``predict``'s fast path (the envs' float32, and float64),
#: compared by identity: hashing a dtype costs more than the whole query.
_FLOAT32, _FLOAT64 = np.dtype(np.float32), np.dtype(np.float64)


def speed_limit(params: SlipParams) -> float:
    """The fastest apex or target speed [m/s] an agent answers for: the template's
    ``max_apex_speed`` (the apex on the ground; faster, its return map calls the state
    ``invalid_state``) rounded up to float32, as the envs' observation bound holds it, so
    that every observation inside the observation space gets an answer."""
    return float(np.nextafter(np.float32(params.max_apex_speed), np.float32(np.inf)))


def physical_speeds(apex_speed: Any, target_speed: Any, speed_max: float) -> Any:
    """Whether the speeds [m/s] are ones the template's apex can have, ``0 <= v <=
    speed_max`` (:func:`speed_limit`) for both: False for a negative, too fast, NaN or
    infinite speed. Floats give a bool, arrays a bool array. The one definition of the
    physical inputs of every agent's dispatch (:func:`scalar_or_array`): anywhere else its
    answer is NaN."""
    return ((0.0 <= apex_speed) & (apex_speed <= speed_max)
            & (0.0 <= target_speed) & (target_speed <= speed_max))


def nan_where_not_finite(apex_speed: np.ndarray, target_speed: np.ndarray,
                         angle: np.ndarray, speed_max: float = math.inf) -> np.ndarray:
    """``angle`` with NaN wherever a speed is NaN or infinite, or not physical
    (:func:`physical_speeds`) for ``speed_max`` (the agents' rule)."""
    bad = ~(np.isfinite(apex_speed) & np.isfinite(target_speed)
            & physical_speeds(apex_speed, target_speed, speed_max))
    if bad.any():
        angle = np.where(bad, np.nan, angle)
    return angle


#: The names of an agent's inputs, in order (the messages of :func:`scalar_or_array`).
INPUT_NAMES = ("apex_speed", "target_speed", "target_heading_change")


def scalar_or_array(inputs: tuple[Any, ...], single: Any, batch: Any, n_out: int,
                    speed_max: float) -> Any:
    """The agents' dispatch: when every input is a single number (:func:`as_scalar`),
    ``single(*floats)``; otherwise the inputs (real numbers only: strings, bytes and
    complex numbers are a ``TypeError`` naming the input) are broadcast, flattened and
    ``batch(*arrays)`` answers the entries it may answer, each output reshaped to the
    broadcast shape. Inputs ``(apex_speed, target_speed[, target_heading_change])``: where
    the speeds are not physical (:func:`physical_speeds` for ``speed_max``) or the heading
    change is not finite, the answer is NaN and the entry is not passed on. ``n_out``
    outputs: one array, or a tuple of them."""
    values = [as_scalar(x) for x in inputs]
    if all(v is not None for v in values):
        if not physical_speeds(values[0], values[1], speed_max) or (
                len(values) > 2 and not math.isfinite(values[2])):
            return math.nan if n_out == 1 else (math.nan,) * n_out
        return single(*values)
    arrays = np.broadcast_arrays(*(as_real_array(x, name)
                                   for x, name in zip(inputs, INPUT_NAMES, strict=False)))
    flat = [np.ascontiguousarray(x).ravel() for x in arrays]
    ok = physical_speeds(flat[0], flat[1], speed_max)
    for x in flat[2:]:
        ok &= np.isfinite(x)
    every = bool(ok.all())
    answers = batch(*flat) if every else batch(*(x[ok] for x in flat))
    outs = []
    for answer in ((answers,) if n_out == 1 else answers):
        if every:
            full = np.asarray(answer, np.float64)
        else:
            full = np.full(ok.shape[0], np.nan)
            full[ok] = answer
        outs.append(full.reshape(arrays[0].shape))
    return outs[0] if n_out == 1 else tuple(outs)


def env_template(env: Any) -> Template | None:
    """The template an env (a wrapper, a gymnasium vector env or the env itself) follows:
    its ``unwrapped.template``; None for an env without one."""
    template = getattr(getattr(env, "unwrapped", env), "template", None)
    return template if isinstance(template, Template) else None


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
        #: the fastest apex or target speed answered [m/s] (:func:`speed_limit`)
        self.speed_max = speed_limit(params)
        #: sha256 of the training data (None for agents without a dataset).
        self.dataset_hash: str | None = None
        #: Extra facts stored in the metadata (training time, table size, ...).
        self.info: dict[str, Any] = {}
        self._resolve()

    def _resolve(self) -> None:  # noqa: B027 - optional hook
        """What the template adds to the agent once its parameters and config are set
        (default: nothing; the energy template: its policy)."""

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
                f"{self.kind} agent was built for SLIP parameters ({params_text(self.params)}) "
                f"but {where} uses ({params_text(params)})"
            )

    #: The kind of template the agent is built for
    #: (:data:`~slip_gym.slip.template.TEMPLATE_KINDS`).
    template_kind: ClassVar[str] = "planar"

    @property
    def template(self) -> Template:
        """The template the agent is built for (:mod:`slip_gym.slip.template`): its kind,
        the SLIP parameters (and, for the energy template, the policy), with the agent's
        bounds as the operating region."""
        c = self.config
        bounds = {"angle_min": c.angle_min, "angle_max": c.angle_max,
                  "speed_min": c.speed_min, "speed_max": c.speed_max}
        if self.template_kind == "spatial":
            bounds |= {"azimuth_max": c.azimuth_max, "heading_max": c.heading_max}
        policy = getattr(self, "policy", None) if self.template_kind == "energy" else None
        return make_template(self.template_kind, self.params, policy=policy, **bounds)

    def check_template(self, template: Template, where: str = "the environment") -> None:
        """Raise :class:`TemplateMismatchError` naming both templates unless ``template``
        is the agent's (same kind, SLIP parameters and energy policy)."""
        self.template.check(template, f"{self.kind} agent", where)

    def check_env(self, env: Any) -> None:
        """Refuse an environment (or a gymnasium or SB3 vector env) that follows another
        template than the agent's (:class:`TemplateMismatchError` naming both); an env
        without a ``template`` is checked by its ``slip_params``."""
        if hasattr(env, "get_attr"):  # an SB3 VecEnv
            for t in env.get_attr("template"):
                self.check_template(t, "the vectorised environment")
            return
        template = env_template(env)
        if template is None:
            self.check_params(env.unwrapped.slip_params)
            return
        self.check_template(template)

    # -- policy -------------------------------------------------------------------------

    #: Observation width: 2 (planar: ``[apex_speed, target_speed]``) or 3 (steering: and
    #: ``target_heading_change``).
    n_inputs: ClassVar[int]

    def _act(self, *inputs_and_deterministic: Any) -> Any:
        """The action of :meth:`predict` for the observation's columns (floats or arrays)
        and ``deterministic``: the agent's touchdown action (a float or an array for a
        planar agent, a pair for a steering one)."""
        raise NotImplementedError

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """stable-baselines3 interface: an observation of shape (d,) or (n, d) (``d``
        = :attr:`n_inputs`) -> an action of shape (k,) or (n, k), float32 like the
        environment's action space (``[angle]``, or ``[angle, azimuth]`` when steering).
        ``state`` is returned unchanged (agents are memoryless); ``deterministic`` is
        ignored except by the PPO agents.
        """
        d = self.n_inputs
        if (type(observation) is np.ndarray and observation.shape == (d,)
                and (observation.dtype is _FLOAT32 or observation.dtype is _FLOAT64)):
            # one observation of an env (float32): its values as Python floats, the same
            # numbers the general path below passes on; a deterministic action is every
            # agent's touchdown answer (what _act gives for deterministic=True)
            values = observation.tolist()
            if not deterministic:
                out = self._act(*values, deterministic)
            elif d == 2:
                v, t = values
                # touchdown_angle's own fast path, inline: one Python frame less
                out = (self._angle(v, t)  # type: ignore[attr-defined]
                       if 0.0 <= v <= self.speed_max and 0.0 <= t <= self.speed_max
                       else self.touchdown_angle(v, t))  # type: ignore[attr-defined]
            else:
                out = self.touchdown_action(*values)  # type: ignore[attr-defined]
            if type(out) is tuple:
                return np.array(out, _FLOAT32), state
            action = np.empty(1, _FLOAT32)  # cheaper than np.array((out,), np.float32)
            action[0] = out
            return action, state
        obs = as_real_array(observation, "observation")
        if obs.shape[-1:] != (d,) or obs.ndim not in (1, 2):
            raise ValueError(f"observation must have shape ({d},) or (n, {d}), got {obs.shape}")
        if obs.ndim == 1:
            out = self._act(*(float(x) for x in obs), deterministic)
            return np.array(out if isinstance(out, tuple) else (out,), np.float32), state
        out = self._act(*obs.T, deterministic)
        return np.column_stack(out if isinstance(out, tuple) else (out,)).astype(np.float32), state

    # -- persistence --------------------------------------------------------------------

    def metadata(self) -> dict[str, Any]:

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

    def save(self, directory: str | Path, force: bool = False) -> Path:
        """Save atomically to ``directory``.

        ``directory`` must be absent, empty, or hold only what an agent folder holds
        (:func:`agent_folder_names`: a saved agent, replaced as a whole, or the
        ``KEEP_ON_SAVE`` folders of a training); anything else raises
        :class:`~slip_gym.io.OutputNotOursError` naming the first foreign entry unless
        ``force``. The payload
        and ``agent.json`` are written into a temporary sibling, which is then renamed
        onto ``directory``; the ``KEEP_ON_SAVE`` sub-folders (training logs) are moved
        across first.
        """
        target = Path(directory).absolute()
        check_output_dir(target, agent_folder_names(target), force, "agent folder")
        if force and target.exists() and not target.is_dir():
            target.unlink()
        with staged_dir(target) as tmp:
            os.chmod(tmp, 0o755)  # an agent is a plain folder
            self._save_payload(tmp)
            meta = _from_standard_json(_standard_json(self.metadata()))  # as read back
            meta[PAYLOAD_KEY] = [p.relative_to(tmp).as_posix()
                                 for p in _payload_files(tmp, self.KEEP_ON_SAVE)]
            meta[DIGEST_KEY] = payload_digest(tmp, meta, self.KEEP_ON_SAVE)
            text = json.dumps(_standard_json(meta), indent=2, sort_keys=True, allow_nan=False)
            (tmp / METADATA_FILE).write_text(text + "\n", encoding="utf-8")
            for name in self.KEEP_ON_SAVE:
                if (target / name).is_dir() and not (tmp / name).exists():
                    os.replace(target / name, tmp / name)
        return target

    @classmethod
    def _saved_arguments(cls, directory: Path, config: AgentConfig) -> dict[str, Any]:
        """Constructor keywords read from a saved agent's payload, for agents whose
        ``__init__`` would otherwise compute what was saved (default: none)."""
        return {}

    @classmethod
    def _restore(cls, directory: Path, metadata: dict[str, Any]) -> AgentBase:
        params = SlipParams.from_dict(metadata["slip_params"])
        config = cls.config_class.from_dict(metadata["config"], f"{directory}/{METADATA_FILE}")
        agent = cls(params, config, **cls._saved_arguments(directory, config))
        agent.dataset_hash = metadata.get("dataset_hash")
        agent.info = dict(metadata.get("info") or {})
        agent._load_payload(directory)
        return agent

    def __repr__(self) -> str:
        return f"{type(self).__name__}(params=({params_text(self.params)}))"


class FootPlacementAgent(AgentBase):
    """Base class of the planar foot-placement agents: implement :meth:`_angles` (the
    batch case) and, where a single query has a faster path, :meth:`_angle`."""

    n_inputs: ClassVar[int] = 2

    # -- policy -------------------------------------------------------------------------

    def touchdown_angle(
        self, apex_speed: np.ndarray | float, target_speed: np.ndarray | float
    ) -> np.ndarray | float:
        """Touchdown angle [rad] that should take ``apex_speed`` to ``target_speed``.

        Broadcasts like numpy; two scalars (see :func:`as_scalar`) give a float through
        :meth:`_angle`, otherwise a float64 array through :meth:`_angles`; NaN where a
        speed is not physical (:func:`physical_speeds`: NaN, infinite, negative or above
        :attr:`speed_max`; those entries are not passed on).
        """
        # the query of an env loop, two physical speeds as Python or numpy floats, goes
        # straight to _angle: the same floats scalar_or_array would pass it
        if type(apex_speed) in _FLOAT_TYPES and type(target_speed) in _FLOAT_TYPES:
            v, t = float(apex_speed), float(target_speed)
            if 0.0 <= v <= self.speed_max and 0.0 <= t <= self.speed_max:
                return self._angle(v, t)
        return scalar_or_array((apex_speed, target_speed), self._angle, self._angles, 1,
                               self.speed_max)

    @abstractmethod
    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        """Touchdown angles [rad] for two flat float64 arrays of finite speeds."""

    def _angle(self, apex_speed: float, target_speed: float) -> float:
        """The touchdown angle for one pair of finite Python floats (default: a batch of
        one)."""
        return float(self._angles(np.array([apex_speed]), np.array([target_speed]))[0])

    def _act(self, apex_speed: Any, target_speed: Any, deterministic: bool) -> Any:
        """The action of :meth:`predict`: the touchdown angle (agents with a stochastic
        policy sample when not ``deterministic``)."""
        return self.touchdown_angle(apex_speed, target_speed)

class SteeringAgent(AgentBase):
    """Base class of the steering agents of the spatial SLIP: implement :meth:`_actions`
    (the batch case) and, where a single query has a faster path, :meth:`_action`."""

    config_class: ClassVar[type[AgentConfig]] = SteeringConfig
    config: SteeringConfig
    n_inputs: ClassVar[int] = 3
    template_kind: ClassVar[str] = "spatial"

    def touchdown_action(
        self,
        apex_speed: np.ndarray | float,
        target_speed: np.ndarray | float,
        target_heading_change: np.ndarray | float,
    ) -> tuple[np.ndarray | float, np.ndarray | float]:
        """``(touchdown_angle, azimuth)`` [rad] that should take the apex at
        ``apex_speed`` to ``target_speed`` with the heading turned by
        ``target_heading_change``.

        Broadcasts like numpy; three scalars (see :func:`as_scalar`) give two floats
        through :meth:`_action`, otherwise float64 arrays through :meth:`_actions`; NaN
        where a speed is not physical (:func:`physical_speeds`) or the heading change is
        not finite (those entries are not passed on).
        """
        return scalar_or_array((apex_speed, target_speed, target_heading_change), self._action,
                               self._actions, 2, self.speed_max)

    @abstractmethod
    def _actions(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                 target_heading_change: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(angle, azimuth)`` [rad] for three flat float64 arrays of finite inputs."""

    def _action(self, apex_speed: float, target_speed: float,
                target_heading_change: float) -> tuple[float, float]:
        """The action for one query of finite Python floats (default: a batch of one)."""
        angle, azimuth = self._actions(np.array([apex_speed]), np.array([target_speed]),
                                       np.array([target_heading_change]))
        return float(angle[0]), float(azimuth[0])

    def _act(self, apex_speed: Any, target_speed: Any, target_heading_change: Any,
             deterministic: bool) -> tuple[Any, Any]:
        """The action of :meth:`predict`: :meth:`touchdown_action` (agents with a
        stochastic policy sample when not ``deterministic``)."""
        return self.touchdown_action(apex_speed, target_speed, target_heading_change)


def _resolve_policy(params: SlipParams, config: EnergyConfig, kind: str) -> ApexHeightPolicy:
    """The energy policy of an agent: the config's ``apex_height``/``speed_step`` where
    given, else the ``energy_policy`` of the named set of ``params``."""
    named = find_slip_config(params, "energy")
    base = None if named is None else load_energy_policy(named.name)
    height = config.apex_height if config.apex_height is not None else (
        None if base is None else base.apex_height)
    if height is None:
        raise ValueError(
            f"{kind} needs {type(config).__name__}.apex_height: the SLIP parameters "
            f"({params}) belong to no set with an energy_policy section")
    step = config.speed_step if config.speed_step is not None else (
        0.1 if base is None else base.speed_step)
    return ApexHeightPolicy(apex_height=height, speed_step=step)


class EnergyAgent(FootPlacementAgent):
    """Base class of the agents of the energy-regulating SLIP: the policy, resolved at
    construction from the config or the SLIP set (the config then holds its
    ``apex_height`` and ``speed_step``, so a saved agent keeps them), the third input
    ``energy`` (:meth:`touchdown_angle_at_energy`) and, from ``[v, v*]`` alone, the
    energy of an apex at ``h*``. Implement :meth:`_angles_at_energy` (and, where it
    has a faster path, :meth:`_angle`)."""

    config_class: ClassVar[type[AgentConfig]] = EnergyConfig
    config: EnergyConfig
    template_kind: ClassVar[str] = "energy"

    def _resolve(self) -> None:
        self.policy = _resolve_policy(self.params, self.config, self.kind)
        self.policy.check_template(self.params, self.config.angle_min)
        self.config = dataclasses.replace(self.config, apex_height=self.policy.apex_height,
                                          speed_step=self.policy.speed_step)

    def check_policy(self, policy: ApexHeightPolicy, where: str = "the environment") -> None:
        """Raise :class:`ParamsMismatchError` naming both energy policies if ``policy``
        is not the agent's: sets such as ``g1_energy`` and ``g1_v2`` share the SLIP
        parameters but not the policy, and an agent of the other would ask each stride
        for another energy than the env."""
        if policy != self.policy:
            raise ParamsMismatchError(
                f"{self.kind} agent was built for the energy policy (apex_height "
                f"{self.policy.apex_height:g} m, speed_step {self.policy.speed_step:g} m/s) "
                f"but {where} uses (apex_height {policy.apex_height:g} m, speed_step "
                f"{policy.speed_step:g} m/s)")

    def solve(self, apex_speed: Any, target_speed: Any, energy: Any = None) -> Any:
        """Deadbeat angles of the template with their commands, energies, residuals and
        outcomes (:func:`slip_gym.agents.deadbeat.solve_energy_batch` with the config's
        solver options); ``energy`` [J] the current one (default: that of an apex at
        ``h*``)."""
        # on use: the deadbeat module builds on this one
        from slip_gym.agents.deadbeat import solve_energy_batch

        c = self.config
        if energy is None:
            energy = self.policy.energy_at(apex_speed, self.params)
        return solve_energy_batch(apex_speed, target_speed, energy, self.params, self.policy,
                                  c.angle_min, c.angle_max, c.n_scan, c.speed_tol,
                                  c.angle_tol)

    def apex_height_of(self, apex_speed: Any, energy: Any) -> Any:
        """The apex height [m] of an apex at ``apex_speed`` [m/s] holding ``energy`` [J]:
        ``y = (E - m v^2/2) / (m g)`` (numpy-friendly)."""
        p = self.params
        return (energy - 0.5 * p.mass * apex_speed * apex_speed) / (p.mass * p.gravity)

    def energy_of(self, apex_speed: Any, apex_height: Any) -> Any:
        """The energy [J] of an apex at ``apex_speed`` [m/s] and ``apex_height`` [m]:
        ``E = m g y + m v^2/2`` (numpy-friendly)."""
        p = self.params
        return p.mass * p.gravity * apex_height + 0.5 * p.mass * apex_speed * apex_speed

    def touchdown_angle_at_energy(self, apex_speed: np.ndarray | float,
                                  target_speed: np.ndarray | float,
                                  energy: np.ndarray | float) -> np.ndarray | float:
        """The touchdown angle [rad] from the apex ``(apex_speed, energy)`` [m/s, J]
        toward ``target_speed`` [m/s], broadcast; NaN where the input is not physical:
        a speed outside :func:`physical_speeds`, or an energy that is not finite or below
        the apex's kinetic energy ``m v^2 / 2`` (no apex height at or above the ground;
        the template's ``invalid_state``)."""
        v, t, e = np.broadcast_arrays(*(as_real_array(x, name) for x, name in (
            (apex_speed, "apex_speed"), (target_speed, "target_speed"), (energy, "energy"))))
        ok = (physical_speeds(v, t, self.speed_max) & np.isfinite(e)
              & (0.5 * self.params.mass * np.square(v) <= e))
        out = np.full(v.shape, np.nan)
        out[ok] = self._angles_at_energy(v[ok], t[ok], e[ok])
        return float(out) if out.ndim == 0 else out

    def _angles_at_energy(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                          energy: np.ndarray) -> np.ndarray:
        """Touchdown angles [rad] for flat float64 arrays of finite inputs."""
        raise NotImplementedError

    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        return self._angles_at_energy(apex_speed, target_speed,
                                      np.asarray(self.policy.energy_at(apex_speed, self.params)))


#: The interface class of each template kind's agents.
INTERFACES: dict[str, type[AgentBase]] = {"planar": FootPlacementAgent,
                                          "spatial": SteeringAgent, "energy": EnergyAgent}
#: How agent names mark the template they serve.
KIND_SUFFIX = {"planar": "", "spatial": "_3d", "energy": "_energy"}


#: Agent name -> its class, as each algorithm module defines them (:func:`template_agents`).
AGENT_CLASSES: dict[str, type[AgentBase]] = {}
#: How class names mark the template their agents serve.
_CLASS_SUFFIX = {"planar": "", "spatial": "3D", "energy": "Energy"}


def template_agents(algorithm: type, planar: type[AgentConfig], spatial: type[AgentConfig],
                    energy: type[AgentConfig]) -> tuple[type[AgentBase], ...]:
    """The agent classes of ``algorithm`` (written once, over the template) for the
    planar, spatial and energy templates, whose configs are given: ``algorithm`` joined
    with that template's interface (:data:`INTERFACES`), named ``<Algorithm>Agent``,
    ``<Algorithm>3DAgent`` and ``<Algorithm>EnergyAgent``, with the agent names
    ``<algorithm.kind>``, ``..._3d`` and ``..._energy`` (:data:`KIND_SUFFIX`), which
    :data:`AGENT_CLASSES` maps to them."""
    out = []
    for kind, config_class in (("planar", planar), ("spatial", spatial), ("energy", energy)):
        name = f"{algorithm.__name__}{_CLASS_SUFFIX[kind]}Agent"
        cls = type(name, (algorithm, INTERFACES[kind]), {
            "kind": algorithm.kind + KIND_SUFFIX[kind], "template_kind": kind,
            "config_class": config_class, "__module__": algorithm.__module__,
            "__qualname__": name,
            "__doc__": f"{algorithm.__doc__.splitlines()[0]} ({kind} template)."})
        AGENT_CLASSES[cls.kind] = cls
        out.append(cls)
    return tuple(out)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


#: The names ``agent.json`` stores the floats standard JSON has no number for under (the
#: names Python's ``json`` would write bare, which other readers refuse); read back as
#: the floats.
_NON_FINITE_NAMES = {"Infinity": math.inf, "-Infinity": -math.inf, "NaN": math.nan}


def _standard_json(value: Any) -> Any:
    """``value`` as plain JSON data (numpy values and tuples converted) with every NaN or
    infinite float replaced by its name in :data:`_NON_FINITE_NAMES`."""
    if isinstance(value, dict):
        return {k: _standard_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_standard_json(v) for v in (value.tolist() if isinstance(value, np.ndarray)
                                            else value)]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    return value


def _from_standard_json(value: Any) -> Any:
    """The inverse of :func:`_standard_json`: the names of non-finite floats as floats."""
    if isinstance(value, dict):
        return {k: _from_standard_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_from_standard_json(v) for v in value]
    if isinstance(value, str) and value in _NON_FINITE_NAMES:
        return _NON_FINITE_NAMES[value]
    return value
