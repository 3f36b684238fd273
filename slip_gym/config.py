"""Strict YAML configuration loading.

Configs are YAML overrides of typed defaults: an unknown key is an error naming it and
the file, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from slip_gym import configs as _configs_package
from slip_gym.io import atomic_write_text
from slip_gym.slip.params import SlipParams

__all__ = [
    "CONFIG_DIR",
    "SlipConfig",
    "atomic_write_text",
    "check_keys",
    "load_slip_config",
    "load_yaml",
    "resolve_config_path",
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


def load_yaml(path: str | Path) -> dict[str, Any]:
    with open(path, encoding="utf-8") as fh:
        data = yaml.safe_load(fh) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def check_keys(data: dict[str, Any], allowed: set[str] | frozenset[str], where: str) -> None:
    """Raise ``ValueError`` naming every key of ``data`` not in ``allowed``."""
    unknown = sorted(set(data) - set(allowed))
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
    left; default 20 degrees).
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

    def __post_init__(self) -> None:
        if self.target_min is None:
            object.__setattr__(self, "target_min", self.speed_min)
        if self.target_max is None:
            object.__setattr__(self, "target_max", self.speed_max)
        for field in ("angle_min", "angle_max", "speed_min", "speed_max", "target_min",
                      "target_max", "azimuth_max"):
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


_SLIP_KEYS = frozenset({"params", "bounds", "description"})
_BOUND_KEYS = frozenset({"angle_min_deg", "angle_max_deg", "speed_min", "speed_max"})
_OPTIONAL_BOUND_KEYS = frozenset({"target_min", "target_max", "azimuth_max_deg"})


def load_slip_config(name_or_path: str | Path = "human") -> SlipConfig:
    """Load ``configs/slip/<name>.yaml`` (or a YAML path) strictly."""
    path = resolve_config_path(name_or_path, "slip")
    data = load_yaml(path)
    check_keys(data, _SLIP_KEYS, str(path))
    if "params" not in data or "bounds" not in data:
        raise ValueError(f"{path}: needs both 'params' and 'bounds' sections")
    try:
        params = SlipParams.from_dict(dict(data["params"]))
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None
    bounds = dict(data["bounds"])
    check_keys(bounds, _BOUND_KEYS | _OPTIONAL_BOUND_KEYS, f"{path}: bounds")
    missing = sorted(_BOUND_KEYS - set(bounds))
    if missing:
        raise ValueError(f"{path}: bounds is missing {missing}")
    return SlipConfig(
        name=path.stem,
        params=params,
        angle_min=math.radians(float(bounds["angle_min_deg"])),
        angle_max=math.radians(float(bounds["angle_max_deg"])),
        speed_min=float(bounds["speed_min"]),
        speed_max=float(bounds["speed_max"]),
        target_min=float(bounds["target_min"]) if "target_min" in bounds else None,
        target_max=float(bounds["target_max"]) if "target_max" in bounds else None,
        azimuth_max=math.radians(float(bounds.get("azimuth_max_deg", 20.0))),
    )
