"""``raibert_3d``: Raibert's foot placement (1986) in both horizontal directions.

In the velocity frame of the apex (x along the velocity, y to the left) the foot goes to
the neutral point plus a correction proportional to the velocity error, forward as in
``raibert`` and sideways for the lateral velocity the turn asks for,
``v*_y = v* sin(dtheta*)`` (the apex has none)::

    x_f = v T_s / 2 + k_v (v - v*)                    [m]
    y_f = -k_y v* sin(dtheta*)                        [m]
    alpha = arccos(sqrt(x_f^2 + y_f^2) / l0),  psi = atan2(y_f, x_f)    [rad]

A foot to the right (``y_f < 0``) pushes the runner to the left, hence the sign. Both
angles are clipped to the bounds; ``alpha`` is even and ``psi`` odd in ``dtheta*``.

``stance_time: null`` measures ``T_s`` from the SLIP (the steady stride at the middle
speed, as ``raibert``); ``lateral_gain: null`` calibrates ``k_y`` so that the
linearised turn is exact there: with the steering gain ``G = d dtheta / d psi`` at that
stride and ``psi ~ y_f / x_f``, ``k_y = -x_f / (G v)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from slip_gym.agents.base import (
    AgentConfig,
    SteeringAgent,
    SteeringConfig,
)
from slip_gym.agents.raibert import steady_stance_time
from slip_gym.slip.analysis_3d import steering_gain
from slip_gym.slip.params import SlipParams

__all__ = ["Raibert3DAgent", "Raibert3DConfig"]


@dataclass(frozen=True)
class Raibert3DConfig(SteeringConfig):
    """``gain`` k_v [s]; ``lateral_gain`` k_y [s] or None (calibrated); ``stance_time``
    T_s [s] or None (measured)."""

    gain: float = 0.05
    lateral_gain: float | None = None
    stance_time: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if not math.isfinite(self.gain):
            raise ValueError(f"Raibert3DConfig.gain must be finite, got {self.gain!r}")
        if self.lateral_gain is not None and not math.isfinite(self.lateral_gain):
            raise ValueError(
                f"Raibert3DConfig.lateral_gain must be finite, got {self.lateral_gain!r}")
        if self.stance_time is not None and not self.stance_time > 0.0:
            raise ValueError(
                f"Raibert3DConfig.stance_time must be positive, got {self.stance_time!r}")


class Raibert3DAgent(SteeringAgent):
    """Neutral point plus proportional velocity correction (see the module docstring)."""

    kind: ClassVar[str] = "raibert_3d"
    config_class: ClassVar[type[AgentConfig]] = Raibert3DConfig
    config: Raibert3DConfig

    def __init__(self, params: SlipParams, config: Raibert3DConfig) -> None:
        super().__init__(params, config)
        self._setup()

    def _setup(self) -> None:
        c = self.config
        mid = 0.5 * (c.speed_min + c.speed_max)
        self.stance_time = (steady_stance_time(self.params, mid, c.angle_min, c.angle_max)
                            if c.stance_time is None else float(c.stance_time))
        if c.lateral_gain is None:
            x_f = mid * self.stance_time / 2.0
            angle = math.acos(min(x_f / self.params.rest_length, 1.0))
            self.lateral_gain = -x_f / (steering_gain(mid, angle, self.params) * mid)
        else:
            self.lateral_gain = float(c.lateral_gain)
        self.info.update(stance_time=self.stance_time, lateral_gain=self.lateral_gain)

    def _load_payload(self, directory: object) -> None:
        self._setup()

    def _action(self, apex_speed: float, target_speed: float,
                target_heading_change: float) -> tuple[float, float]:
        c = self.config
        v, t, d = apex_speed, target_speed, target_heading_change
        x_f = v * self.stance_time / 2.0 + c.gain * (v - t)
        y_f = -self.lateral_gain * t * math.sin(d)
        ratio = min(math.hypot(x_f, y_f) / self.params.rest_length, 1.0)
        angle = min(max(math.acos(ratio), c.angle_min), c.angle_max)
        return angle, min(max(math.atan2(y_f, x_f), -c.azimuth_max), c.azimuth_max)

    def _actions(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                 target_heading_change: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        v, t, d = apex_speed, target_speed, target_heading_change
        x_f = v * self.stance_time / 2.0 + c.gain * (v - t)
        y_f = -self.lateral_gain * t * np.sin(d)
        ratio = np.clip(np.hypot(x_f, y_f) / self.params.rest_length, -1.0, 1.0)
        angle = np.clip(np.arccos(ratio), c.angle_min, c.angle_max)
        return angle, np.clip(np.arctan2(y_f, x_f), -c.azimuth_max, c.azimuth_max)
