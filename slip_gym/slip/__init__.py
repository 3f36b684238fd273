"""The SLIP template: parameters, compiled stride dynamics, return map and analysis."""

from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import (
    StrideTrajectory,
    return_map,
    return_map_codes,
    stride_trajectory,
)
from slip_gym.slip.status import STATUS_NAMES, Status

__all__ = [
    "STATUS_NAMES",
    "SlipParams",
    "Status",
    "StrideTrajectory",
    "return_map",
    "return_map_codes",
    "stride_trajectory",
]
