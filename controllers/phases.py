"""Stance / flight phase machine driven by measured foot contact.

Each foot is *in contact* once its measured normal force has exceeded ``on_force``
[N] for ``debounce_ticks`` consecutive ticks and *off* once it has stayed below
``off_force`` [N] as long (hysteresis: ``off_force <= on_force``), so contact chatter
of one millisecond does not flip the phase. The phase follows from the two feet:

    both on -> DOUBLE_SUPPORT, left only -> LEFT_STANCE, right only -> RIGHT_STANCE,
    none -> FLIGHT.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

__all__ = ["Phase", "PhaseMachine"]


class Phase(Enum):
    DOUBLE_SUPPORT = "double_support"
    LEFT_STANCE = "left_stance"
    RIGHT_STANCE = "right_stance"
    FLIGHT = "flight"

    @property
    def airborne(self) -> bool:
        return self is Phase.FLIGHT


@dataclass
class PhaseMachine:
    """Debounced contact state of two feet and the resulting :class:`Phase`."""

    on_force: float = 20.0
    off_force: float = 5.0
    debounce_ticks: int = 2
    contact: dict[str, bool] = field(default_factory=lambda: {"left": True, "right": True})
    _count: dict[str, int] = field(default_factory=lambda: {"left": 0, "right": 0})

    def __post_init__(self) -> None:
        if not 0.0 <= self.off_force <= self.on_force:
            raise ValueError(
                f"need 0 <= off_force <= on_force, got {self.off_force!r}, {self.on_force!r}"
            )
        if self.debounce_ticks < 1:
            raise ValueError(f"debounce_ticks must be >= 1, got {self.debounce_ticks!r}")

    @property
    def phase(self) -> Phase:
        left, right = self.contact["left"], self.contact["right"]
        if left and right:
            return Phase.DOUBLE_SUPPORT
        if left:
            return Phase.LEFT_STANCE
        if right:
            return Phase.RIGHT_STANCE
        return Phase.FLIGHT

    def update(self, normal_force: dict[str, float]) -> Phase:
        """Feed the measured normal force [N] per foot of this tick; return the phase."""
        for side in ("left", "right"):
            force = float(normal_force[side])
            flipping = force < self.off_force if self.contact[side] else force > self.on_force
            self._count[side] = self._count[side] + 1 if flipping else 0
            if self._count[side] >= self.debounce_ticks:
                self.contact[side] = not self.contact[side]
                self._count[side] = 0
        return self.phase
