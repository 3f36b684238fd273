"""How much energy the energy-regulating SLIP ends each stride with: constant apex height.

A conservative SLIP changes its apex speed only by trading apex height,
``dh = (v_hi^2 - v_lo^2) / (2 g)``. :class:`ApexHeightPolicy` instead asks every stride
for the energy of an apex at the set height ``h*`` moving at the commanded speed:

    v_cmd = v + clip(v_target - v, -dv_max, dv_max)
    E'    = min(m g h* + m v_cmd^2 / 2, E_max)

``v`` the apex speed [m/s], ``v_target`` the target [m/s], ``dv_max`` the largest speed
change a stride is asked for [m/s], ``E_max = params.energy`` the template's energy
ceiling [J] (which keeps every apex speed below ``params.max_apex_speed``, the bound of
the envs' observation). A stride whose touchdown angle lands on ``v' = v_cmd`` ends at
the apex ``(v_cmd, h*)``; one that misses ends at height
``y' = (E' - m v'^2 / 2) / (m g)``, and the next stride's energy brings it back to
``h*``. The command depends only on the apex speed and the target, so an agent that
sees ``[v, v_target]`` knows the energy its stride will end with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from slip_gym.slip.params import SlipParams

__all__ = ["ApexHeightPolicy"]


@dataclass(frozen=True)
class ApexHeightPolicy:
    """Constant apex height ``apex_height`` [m], speed changes of at most ``speed_step``
    [m/s] a stride (equations in the module docstring). Both finite and positive; a bad
    value raises ``ValueError`` naming the field and the value."""

    apex_height: float
    speed_step: float = 0.1

    def __post_init__(self) -> None:
        for name in ("apex_height", "speed_step"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating
                                                          | np.integer):
                raise ValueError(f"ApexHeightPolicy.{name} must be a number, got {value!r:.80}")
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(
                    f"ApexHeightPolicy.{name} must be finite and positive, got {value!r}")
            object.__setattr__(self, name, float(value))

    def commanded_speed(self, apex_speed: Any, target_speed: Any) -> Any:
        """``v + clip(v_target - v, -dv_max, dv_max)`` [m/s] (numpy-friendly)."""
        step = np.clip(np.subtract(target_speed, apex_speed), -self.speed_step,
                       self.speed_step)
        out = np.add(apex_speed, step)
        return float(out) if np.ndim(out) == 0 else out

    def energy_at(self, speed: Any, params: SlipParams) -> Any:
        """``min(m g h* + m v^2 / 2, E_max)`` [J]: the energy of an apex at ``h*`` moving
        at ``speed`` [m/s], at most the template's ``params.energy``."""
        m, g = params.mass, params.gravity
        out = np.minimum(m * g * self.apex_height + 0.5 * m * np.square(speed), params.energy)
        return float(out) if np.ndim(out) == 0 else out

    def next_energy(self, apex_speed: Any, target_speed: Any, params: SlipParams) -> Any:
        """The energy ``E'`` [J] a stride from ``apex_speed`` toward ``target_speed`` ends
        with: :meth:`energy_at` the :meth:`commanded_speed`."""
        return self.energy_at(self.commanded_speed(apex_speed, target_speed), params)

    def check_template(self, params: SlipParams, angle_min: float) -> None:
        """``ValueError`` naming ``apex_height`` unless it lies above the lowest touchdown
        height ``l0 sin(angle_min)`` and below the ceiling's apex at rest,
        ``E_max / (m g)``: outside, no apex at ``h*`` touches down or exists."""
        low = params.rest_length * math.sin(angle_min)
        high = params.energy / (params.mass * params.gravity)
        if not low < self.apex_height < high:
            raise ValueError(
                f"apex_height must lie between the lowest touchdown height l0 sin(angle_min) "
                f"= {low:.4g} m and the apex at rest of the energy ceiling E_max / (m g) = "
                f"{high:.4g} m, got {self.apex_height!r}")
