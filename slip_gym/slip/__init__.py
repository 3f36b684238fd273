"""The SLIP template: parameters, compiled stride dynamics, return map and analysis."""

from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import (
    StrideTrajectory,
    return_map,
    return_map_codes,
    stride_trajectory,
)
from slip_gym.slip.return_map_3d import (
    StrideTrajectory3D,
    return_map_3d,
    return_map_3d_codes,
    stride_trajectory_3d,
)
from slip_gym.slip.status import STATUS_NAMES, Status

__all__ = [
    "STATUS_NAMES",
    "SlipParams",
    "Status",
    "StrideTrajectory",
    "StrideTrajectory3D",
    "return_map",
    "return_map_3d",
    "return_map_3d_codes",
    "return_map_codes",
    "stride_trajectory",
    "stride_trajectory_3d",
]
