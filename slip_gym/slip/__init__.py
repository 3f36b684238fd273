"""The SLIP template: parameters, compiled stride dynamics, return maps (2D, 3D and
energy-regulating) and analysis."""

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
from slip_gym.slip.return_map_energy import (
    EnergyStride,
    energy_return_map,
    energy_return_map_codes,
    energy_stride,
)
from slip_gym.slip.status import STATUS_NAMES, Status
from slip_gym.slip.template import (
    TEMPLATE_KINDS,
    EnergyTemplate,
    PlanarTemplate,
    SpatialTemplate,
    Template,
    TemplateMismatchError,
    make_template,
)

__all__ = [
    "STATUS_NAMES",
    "TEMPLATE_KINDS",
    "EnergyStride",
    "EnergyTemplate",
    "PlanarTemplate",
    "SlipParams",
    "SpatialTemplate",
    "Status",
    "StrideTrajectory",
    "StrideTrajectory3D",
    "Template",
    "TemplateMismatchError",
    "energy_return_map",
    "energy_return_map_codes",
    "energy_stride",
    "make_template",
    "return_map",
    "return_map_3d",
    "return_map_3d_codes",
    "return_map_codes",
    "stride_trajectory",
    "stride_trajectory_3d",
]
