"""Analysis of the spatial return map: steering gain, reachable set, heading multiplier.

- **Steering gain** ``G(v, alpha) = d dtheta / d psi`` at ``psi = 0``: the turn per unit
  of leg azimuth. For the human runner it is negative (a foot placed to the left pushes
  the runner to the right) and grows in magnitude as the runner slows down (about
  -0.35 at 5 m/s and -1.46 at 4 m/s, at 68 deg).
- **Reachable set** of one apex: the next apex ``(v', dtheta)`` over the action box
  ``[alpha_min, alpha_max] x [-psi_max, psi_max]``.
- **Heading multiplier**: how a heading error ``delta`` at one apex propagates to the
  next, ``delta' = mu delta``, for a fixed action. With the azimuth measured from the
  apex velocity (as in :func:`~slip_gym.slip.return_map_3d.return_map_3d`) the foot
  turns with the runner, the stride is the same, and ``mu = 1`` (neutral). With an
  azimuth fixed in the world, ``psi = psi_0 - delta``, so
  ``theta' = theta_0 + delta + dtheta(psi_0 - delta)`` and

      mu = 1 - d dtheta / d psi  (> 1 where G < 0: the heading error grows, unstable).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slip_gym.slip import dynamics_3d as _dyn3
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map_3d import return_map_3d

__all__ = ["ReachableSet3D", "heading_multiplier", "reachable_set_3d", "steering_gain"]


def steering_gain(speed: float, angle: float, params: SlipParams, azimuth: float = 0.0,
                  step: float = 1e-6) -> float:
    """``d dtheta / d psi`` [-] at ``(speed, angle, azimuth)`` (central difference; NaN
    where either side fails)."""
    _v, plus, s_plus = return_map_3d(speed, angle, azimuth + step, params)
    _v, minus, s_minus = return_map_3d(speed, angle, azimuth - step, params)
    if s_plus != "ok" or s_minus != "ok":
        return math.nan
    return (plus - minus) / (2.0 * step)


def heading_multiplier(speed: float, angle: float, params: SlipParams, azimuth: float = 0.0,
                       world_fixed: bool = False, delta: float = 1e-5) -> float:
    """``mu = delta' / delta`` for a heading error ``delta`` at the apex, simulated.

    ``world_fixed=False``: the azimuth is measured from the (perturbed) apex velocity;
    ``True``: the foot keeps its world azimuth, so the stride sees ``azimuth - delta``.
    """
    _v0, d0, s0 = return_map_3d(speed, angle, azimuth, params)
    psi = azimuth - delta if world_fixed else azimuth
    _v1, d1, s1 = return_map_3d(speed, angle, psi, params)
    if s0 != "ok" or s1 != "ok":
        return math.nan
    return math.remainder(delta + d1 - d0, 2.0 * math.pi) / delta


@dataclass(frozen=True)
class ReachableSet3D:
    """The next apex over an ``n_angle x n_azimuth`` grid of the action box from one apex
    speed: ``angle``, ``azimuth`` [rad] (the grid, shape (n_angle, n_azimuth)),
    ``next_apex_speed`` [m/s] and ``heading_change`` [rad] (NaN where the stride fails)
    and the integer ``status`` codes."""

    speed: float
    angle: np.ndarray
    azimuth: np.ndarray
    next_apex_speed: np.ndarray
    heading_change: np.ndarray
    status: np.ndarray


def reachable_set_3d(speed: float, params: SlipParams, angle_min: float, angle_max: float,
                     azimuth_max: float, n_angle: int = 61, n_azimuth: int = 61) -> ReachableSet3D:
    """The reachable set ``(v', dtheta)`` of the apex at ``speed`` over the action box."""
    if n_angle < 2 or n_azimuth < 2:
        raise ValueError(f"need n_angle, n_azimuth >= 2, got {n_angle}, {n_azimuth}")
    p = params
    out = np.empty((n_angle * n_azimuth, 3))
    _dyn3.reachable_box_3d(float(speed), float(angle_min), float(angle_max), float(azimuth_max),
                           n_angle, n_azimuth, p.mass, p.stiffness, p.rest_length, p.gravity,
                           p.energy, out)
    shape = (n_angle, n_azimuth)
    azimuths = azimuth_max * (2.0 * np.arange(n_azimuth) - (n_azimuth - 1)) / (n_azimuth - 1)
    angles = angle_min + (angle_max - angle_min) * np.arange(n_angle) / (n_angle - 1)
    angle, azimuth = np.meshgrid(angles, azimuths, indexing="ij")
    return ReachableSet3D(speed=float(speed), angle=angle, azimuth=azimuth,
                          next_apex_speed=out[:, 0].reshape(shape),
                          heading_change=out[:, 1].reshape(shape),
                          status=out[:, 2].astype(np.int8).reshape(shape))
