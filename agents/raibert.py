"""``raibert``: the classic foot-placement heuristic (Raibert 1986), as a touchdown angle.

The foot is placed ahead of the hip by the neutral point plus a speed correction::

    x_f = v T_s / 2 + k_v (v - v*)          [m]
    alpha = arccos(x_f / l0)                [rad, from the horizontal]

with ``v`` the apex (= touchdown) forward speed, ``v*`` the target, ``T_s`` the stance
duration [s] and ``k_v`` the gain [s]. Placing the foot further forward (smaller
angle) brakes; the angle is clipped to the bounds.

``stance_time: null`` (default) measures ``T_s`` once from the SLIP itself: the stance
duration of the steady stride at the middle of the speed range (the deadbeat angle
that keeps that speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from slip_gym.agents.base import (
    AgentConfig,
    FootPlacementAgent,
)
from slip_gym.agents.deadbeat import REACHED, solve_batch
from slip_gym.slip.dynamics import stride_scalar
from slip_gym.slip.params import SlipParams

__all__ = ["RaibertAgent", "RaibertConfig", "raibert_angles", "steady_stance_time"]


@dataclass(frozen=True)
class RaibertConfig(AgentConfig):
    """``gain`` k_v [s]; ``stance_time`` T_s [s], or None to measure it from the SLIP."""

    gain: float = 0.05
    stance_time: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        name = type(self).__name__
        if not math.isfinite(self.gain):
            raise ValueError(f"{name}.gain must be finite, got {self.gain!r}")
        if self.stance_time is not None and not self.stance_time > 0.0:
            raise ValueError(f"{name}.stance_time must be positive, got {self.stance_time!r}")


def raibert_angles(apex_speed: np.ndarray, target_speed: np.ndarray, stance_time: float,
                   gain: float, rest_length: float, angle_min: float,
                   angle_max: float) -> np.ndarray:
    """``clip(arccos(x_f / l0), angle_min, angle_max)`` [rad] with
    ``x_f = v T_s / 2 + k_v (v - v*)`` (arrays of apex and target speeds [m/s])."""
    x_f = apex_speed * stance_time / 2.0 + gain * (apex_speed - target_speed)
    return np.clip(np.arccos(np.clip(x_f / rest_length, -1.0, 1.0)), angle_min, angle_max)


def steady_stance_time(params: SlipParams, speed: float, angle_min: float,
                       angle_max: float) -> float:
    """Stance duration [s] of the stride that keeps ``speed`` [m/s] (deadbeat angle)."""

    res = solve_batch(np.array([speed]), np.array([speed]), params, angle_min, angle_max)
    angle = float(res.angle[0])
    if res.outcome[0] != REACHED:
        raise ValueError(f"no steady stride at {speed} m/s within the angle bounds")
    p = params
    out = stride_scalar(speed, angle, p.mass, p.stiffness, p.rest_length, p.gravity, p.energy)
    return float(out[3])


class RaibertAgent(FootPlacementAgent):
    """Neutral point plus proportional speed correction (see the module docstring)."""

    kind: ClassVar[str] = "raibert"
    config_class: ClassVar[type[AgentConfig]] = RaibertConfig
    config: RaibertConfig

    def __init__(self, params: SlipParams, config: RaibertConfig) -> None:
        super().__init__(params, config)
        self._setup()

    def _setup(self) -> None:
        c = self.config
        if c.stance_time is None:
            self.stance_time = steady_stance_time(
                self.params, 0.5 * (c.speed_min + c.speed_max), c.angle_min, c.angle_max
            )
        else:
            self.stance_time = float(c.stance_time)
        self.info = {"stance_time": self.stance_time}

    def _load_payload(self, directory: object) -> None:
        self._setup()

    def _angle(self, apex_speed: float, target_speed: float) -> float:
        c = self.config
        x_f = apex_speed * self.stance_time / 2.0 + c.gain * (apex_speed - target_speed)
        ratio = min(max(x_f / self.params.rest_length, -1.0), 1.0)
        return min(max(math.acos(ratio), c.angle_min), c.angle_max)

    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        c = self.config
        return raibert_angles(apex_speed, target_speed, self.stance_time, c.gain,
                              self.params.rest_length, c.angle_min, c.angle_max)
