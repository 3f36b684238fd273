"""Speed and heading errors of a steering agent, measured on the exact spatial map.

Held-out targets are *reachable* by construction: an apex speed ``v0`` uniform over
``[speed_min, speed_max]`` and an action uniform over the action box are simulated, and
the pair ``(v*, dtheta*)`` they reach is kept when the stride succeeds, ``v*`` lies in
the speed range and ``|dtheta*| <= heading_max``. An agent's action for each target is
simulated with :func:`slip_gym.slip.return_map_3d_codes`; the speed error is
``|v' - v*| / v*`` and the heading error ``|dtheta - dtheta*|`` [rad]. A failed stride
counts as an infinite error (in the percentiles and in ``failure_rate``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from slip_gym.agents.evaluation import ErrorFigures, draw_kept
from slip_gym.slip import return_map_3d_codes
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map_3d import wrap_angle

__all__ = [
    "SteeringStats",
    "agent_steering_stats",
    "reachable_targets",
    "steering_errors",
    "steering_stats",
]


@dataclass(frozen=True)
class SteeringStats(ErrorFigures):
    """Error figures: speed errors relative (fractions), heading errors in rad."""

    n: int
    speed_median: float
    speed_p95: float
    speed_max: float
    heading_median: float
    heading_p95: float
    heading_max: float
    failure_rate: float

    def line(self) -> str:
        deg = math.degrees
        return (f"speed median {100 * self.speed_median:.4f} %  p95 {100 * self.speed_p95:.4f} %"
                f"  max {100 * self.speed_max:.3g} %;  heading median "
                f"{deg(self.heading_median):.4f} deg  p95 {deg(self.heading_p95):.4f} deg  max "
                f"{deg(self.heading_max):.3g} deg;  failures {100 * self.failure_rate:.2f} %"
                f"  (n={self.n})")


def reachable_targets(params: SlipParams, n: int, speed_min: float, speed_max: float,
                      angle_min: float, angle_max: float, azimuth_max: float,
                      heading_max: float,
                      seed: int = 12345) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` held-out reachable targets ``(v0, v*, dtheta*)`` [m/s, m/s, rad]."""

    def draw(rng: np.random.Generator, m: int) -> np.ndarray:
        v = rng.uniform(speed_min, speed_max, m)
        a = rng.uniform(angle_min, angle_max, m)
        psi = rng.uniform(-azimuth_max, azimuth_max, m)
        v1, d1, code = return_map_3d_codes(v, a, psi, params)
        ok = (code == 0) & (v1 >= speed_min) & (v1 <= speed_max) & (np.abs(d1) <= heading_max)
        return np.column_stack([v[ok], v1[ok], d1[ok]])

    out = draw_kept(n, seed, 256, draw)
    return out[:, 0].copy(), out[:, 1].copy(), out[:, 2].copy()


def steering_errors(
    params: SlipParams, apex_speed: np.ndarray, target_speed: np.ndarray,
    target_heading_change: np.ndarray, angle: np.ndarray, azimuth: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(relative speed errors, heading errors [rad]), inf where the stride fails."""
    v1, d1, code = return_map_3d_codes(apex_speed, angle, azimuth, params)
    ok = code == 0
    speed = np.where(ok, np.abs(v1 - target_speed) / target_speed, np.inf)
    heading = np.where(ok, np.abs(wrap_angle(np.where(ok, d1, 0.0) - target_heading_change)),
                       np.inf)
    return speed, heading


def steering_stats(speed_errors: np.ndarray, heading_errors: np.ndarray) -> SteeringStats:
    """Summary of the errors of one set of targets."""
    s = np.asarray(speed_errors, np.float64)
    h = np.asarray(heading_errors, np.float64)
    return SteeringStats(
        n=int(s.size),
        speed_median=float(np.quantile(s, 0.5)), speed_p95=float(np.quantile(s, 0.95)),
        speed_max=float(s.max()),
        heading_median=float(np.quantile(h, 0.5)), heading_p95=float(np.quantile(h, 0.95)),
        heading_max=float(h.max()),
        failure_rate=float(1.0 - np.isfinite(s).mean()),
    )


def agent_steering_stats(agent: Any, apex_speed: np.ndarray, target_speed: np.ndarray,
                         target_heading_change: np.ndarray) -> SteeringStats:
    """Error figures of ``agent`` on the targets (its vectorised ``touchdown_action``)."""
    angle, azimuth = agent.touchdown_action(apex_speed, target_speed, target_heading_change)
    return steering_stats(*steering_errors(agent.params, apex_speed, target_speed,
                                           target_heading_change, np.asarray(angle),
                                           np.asarray(azimuth)))
