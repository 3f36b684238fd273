"""SLIP template parameters.

All quantities are SI: mass [kg], stiffness [N/m], rest_length [m], gravity [m/s^2],
energy [J]. The energy is the total mechanical energy of the stride,

    E = m g y + 1/2 m (vx^2 + vy^2) + 1/2 k (l0 - r)^2,

which is constant (the model is conservative). At a flight apex vy = 0 and the spring
is unloaded, so the apex height follows from the apex forward speed:
``y_apex = (E - m v^2 / 2) / (m g)``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

__all__ = ["SlipParams"]

_FIELDS = ("mass", "stiffness", "rest_length", "gravity", "energy")


@dataclass(frozen=True)
class SlipParams:
    """Parameters of the spring-loaded inverted pendulum (SI units).

    Every field must be a finite positive number; a bad value raises ``ValueError``
    naming the field and the value. ``energy`` is the total mechanical energy: it sets
    the apex height at each apex speed, and the largest apex speed ``max_apex_speed``
    (apex on the ground). A positive energy always leaves the apex at rest above the
    ground, ``energy / (mass * gravity)`` metres high.
    """

    mass: float = 80.0
    stiffness: float = 20_000.0
    rest_length: float = 1.0
    gravity: float = 9.81
    energy: float = 1784.8

    def __post_init__(self) -> None:
        for name in _FIELDS:
            value = getattr(self, name)
            if isinstance(value, bool | str | bytes):
                raise ValueError(f"SlipParams.{name} must be a number, got {value!r}")
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"SlipParams.{name} must be a number, got {value!r}") from None
            except OverflowError:
                raise ValueError(
                    f"SlipParams.{name} must be finite and positive, got a number too large "
                    f"for a float ({value!r:.40})"
                ) from None
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(
                    f"SlipParams.{name} must be finite and positive, got {value!r}"
                )
            object.__setattr__(self, name, value)
        if self.energy / (self.mass * self.gravity) <= 0.0:  # pragma: no cover - defensive
            raise ValueError(f"SlipParams.energy={self.energy!r} leaves no apex above ground")

    # -- derived quantities -------------------------------------------------------------

    @property
    def max_apex_speed(self) -> float:
        """Largest apex speed [m/s] the energy allows (the apex then lies on the ground)."""
        return math.sqrt(2.0 * self.energy / self.mass)

    @property
    def natural_frequency(self) -> float:
        """Spring-mass angular frequency sqrt(k/m) [rad/s]."""
        return math.sqrt(self.stiffness / self.mass)

    def apex_height(self, apex_speed: Any) -> Any:
        """Apex height [m] at the given apex forward speed [m/s] (numpy-friendly)."""
        return (self.energy - 0.5 * self.mass * apex_speed**2) / (self.mass * self.gravity)

    def apex_speed_at_height(self, apex_height: Any) -> Any:
        """Apex forward speed [m/s] whose apex lies at ``apex_height`` [m]."""
        import numpy as np

        return np.sqrt(2.0 * (self.energy - self.mass * self.gravity * apex_height) / self.mass)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def replace(self, **changes: float) -> SlipParams:
        """A copy with some fields changed (validated again)."""
        unknown = set(changes) - set(_FIELDS)
        if unknown:
            raise ValueError(f"unknown SlipParams field(s): {sorted(unknown)}")
        return SlipParams(**{**self.as_dict(), **changes})

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SlipParams:
        """Build from a mapping; an unknown or missing key is an error naming it."""
        unknown = set(data) - set(_FIELDS)
        if unknown:
            raise ValueError(f"unknown SlipParams key(s): {sorted(unknown)}")
        missing = set(_FIELDS) - set(data)
        if missing:
            raise ValueError(f"missing SlipParams key(s): {sorted(missing)}")
        return cls(**data)
