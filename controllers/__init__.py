"""Whole-body control of the humanoid: Placo inverse dynamics, contact phases, SLIP embedding."""

from slip_gym.controllers.phases import Phase, PhaseMachine
from slip_gym.controllers.slip_embedding import (
    StanceReference,
    SwingTrajectory,
    slip_com_acceleration,
    touchdown_offset,
)

__all__ = [
    "Phase",
    "PhaseMachine",
    "StanceReference",
    "SwingTrajectory",
    "slip_com_acceleration",
    "touchdown_offset",
]
