"""What the stride-level SLIP environments share: their operating region and the checks
of their task options."""

from __future__ import annotations

import math
from typing import Any

from slip_gym.config import SlipConfig, load_slip_config
from slip_gym.slip.params import SlipParams

__all__ = ["check_task_options", "task_config"]


def task_config(
    params: SlipParams | str,
    angle_min: float | None,
    angle_max: float | None,
    speed_range: tuple[float, float] | None,
    azimuth_max: float | None = None,
) -> SlipConfig:
    """The env's operating region: a named set's bounds (``speed_range`` defaulting to its
    target band), or for a bare :class:`SlipParams` 62-74 degrees and 0.45-0.78 of
    ``max_apex_speed``, each overridden by the arguments given."""
    if isinstance(params, SlipParams):
        p = params
        base = SlipConfig(name="custom", params=p, angle_min=math.radians(62.0),
                          angle_max=math.radians(74.0), speed_min=0.45 * p.max_apex_speed,
                          speed_max=0.78 * p.max_apex_speed)
    else:
        base = load_slip_config(params)
    return SlipConfig(
        name=base.name,
        params=base.params,
        angle_min=base.angle_min if angle_min is None else float(angle_min),
        angle_max=base.angle_max if angle_max is None else float(angle_max),
        speed_min=base.target_min if speed_range is None else float(speed_range[0]),
        speed_max=base.target_max if speed_range is None else float(speed_range[1]),
        azimuth_max=base.azimuth_max if azimuth_max is None else float(azimuth_max),
    )


def check_task_options(
    render_mode: str | None,
    render_modes: list[str],
    target_hold_strides: Any,
    failure_penalty: Any,
    reachable_samples: Any,
    min_samples: int,
    band: Any,
    success_tolerance: Any = 0.0,
) -> tuple[float, float]:
    """Raise ``ValueError`` naming the first bad option; returns the target band as floats.

    ``render_mode`` None or one of ``render_modes``; ``target_hold_strides`` an int >= 1;
    ``failure_penalty`` finite and >= 0; ``reachable_samples`` an int >= ``min_samples``;
    ``band`` a finite (low, high) with low <= high; ``success_tolerance`` finite and >= 0.
    """
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
    if not (isinstance(target_hold_strides, int) and target_hold_strides >= 1):
        raise ValueError(
            f"target_hold_strides must be an int >= 1, got {target_hold_strides!r}"
        )
    if not (math.isfinite(failure_penalty) and failure_penalty >= 0.0):
        raise ValueError(f"failure_penalty must be finite and >= 0, got {failure_penalty!r}")
    if not (isinstance(reachable_samples, int) and reachable_samples >= min_samples):
        raise ValueError(
            f"reachable_samples must be an int >= {min_samples}, got {reachable_samples!r}"
        )
    if not (len(band) == 2 and all(math.isfinite(b) for b in band) and band[0] <= band[1]):
        raise ValueError(
            f"target_band must be finite (low, high) with low <= high, got {band!r}"
        )
    if not (math.isfinite(success_tolerance) and success_tolerance >= 0.0):
        raise ValueError(f"success_tolerance must be finite and >= 0, got {success_tolerance!r}")
    return float(band[0]), float(band[1])
