"""The template protocol: what a foot-placement agent sees and answers, and the map it
plans on.

A *template* is the reduced model an env follows and an agent is built for. It states

- the agent's inputs (names and bounds): the observation at a flight apex;
- the agent's actions (names and bounds): the touchdown action;
- its forward map: a batch of inputs and actions -> the stride's outcome (the next apex
  speed and, in 3D, the heading change) and a status code per row
  (:data:`~slip_gym.slip.status.STATUS_NAMES`);
- the outcome each input row asks for (:meth:`Template.goal`): a deadbeat action is one
  whose outcome equals its goal;
- its identity: a kind, the SLIP parameters and, for the energy-regulating template, its
  energy policy. Two templates are the same when their identities are; the bounds are
  the operating region an agent or env serves, not part of the identity.

Three implementations:

``planar`` (:class:`PlanarTemplate`)
    The conservative SLIP, inputs ``[apex_speed, target_speed]`` [m/s], action
    ``[touchdown_angle]`` [rad]; ``forward`` is :func:`~slip_gym.slip.return_map.return_map`
    and the goal is ``target_speed``.
``energy`` (:class:`EnergyTemplate`)
    The energy-regulating SLIP of :mod:`slip_gym.slip.return_map_energy` under an
    :class:`~slip_gym.slip.energy_policy.ApexHeightPolicy`: the same inputs and action;
    a stride from ``(v, v*)`` starts with the energy of an apex at ``h*``,
    ``E = m g h* + m v^2 / 2``, and ends with ``E' = policy.next_energy(v, v*)``; its goal
    is the commanded speed ``v + clip(v* - v, -dv_max, dv_max)``.
``spatial`` (:class:`SpatialTemplate`)
    The 3D SLIP with steering, inputs ``[apex_speed, target_speed,
    target_heading_change]`` (m/s, m/s, rad), actions ``[touchdown_angle, azimuth]``
    (rad; the azimuth from the apex velocity, positive to the left); ``forward`` is
    :func:`~slip_gym.slip.return_map_3d.return_map_3d` and the goal
    ``(target_speed, target_heading_change)``.

Every env exposes the template it follows as ``env.unwrapped.template`` and every agent
the one it was built for as ``agent.template``; :meth:`Template.check` refuses another
with :class:`TemplateMismatchError`, naming both.
"""

from __future__ import annotations

import hashlib
import json
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from slip_gym.slip.energy_policy import ApexHeightPolicy
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import return_map_codes
from slip_gym.slip.return_map_3d import return_map_3d_codes
from slip_gym.slip.return_map_energy import energy_return_map_codes

__all__ = [
    "TEMPLATE_KINDS",
    "EnergyTemplate",
    "PlanarTemplate",
    "SpatialTemplate",
    "Template",
    "TemplateMismatchError",
    "make_template",
    "params_text",
]

#: The template kinds, in the order the docs list them.
TEMPLATE_KINDS: tuple[str, ...] = ("planar", "energy", "spatial")


class TemplateMismatchError(ValueError):
    """An agent built for one template (kind, SLIP parameters, energy policy) is used with
    an env, or asked for by a caller, of another. The message names both."""


def params_text(params: SlipParams) -> str:
    """``mass=80, stiffness=20000, ...``: SLIP parameters for a message."""
    return ", ".join(f"{k}={v:.10g}" for k, v in params.as_dict().items())


@dataclass(frozen=True)
class Template(ABC):
    """One template (module docstring): SLIP parameters and the operating region.

    ``angle_min``/``angle_max`` [rad] bound the touchdown angle, ``speed_min``/
    ``speed_max`` [m/s] the apex and target speeds; neither is part of the identity.
    """

    params: SlipParams
    angle_min: float = field(default=math.radians(60.0), compare=False)
    angle_max: float = field(default=math.radians(80.0), compare=False)
    speed_min: float = field(default=0.0, compare=False)
    speed_max: float = field(default=math.inf, compare=False)

    kind: ClassVar[str]
    #: what the template calls itself in messages
    title: ClassVar[str]
    input_names: ClassVar[tuple[str, ...]] = ("apex_speed", "target_speed")
    action_names: ClassVar[tuple[str, ...]] = ("touchdown_angle",)
    outcome_names: ClassVar[tuple[str, ...]] = ("next_apex_speed",)

    def __post_init__(self) -> None:
        if not isinstance(self.params, SlipParams):
            raise TypeError(f"{type(self).__name__}.params must be a SlipParams, got "
                            f"{type(self.params).__name__}")

    # -- spaces -------------------------------------------------------------------------

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @property
    def n_actions(self) -> int:
        return len(self.action_names)

    @property
    def input_low(self) -> np.ndarray:
        return np.array([self.speed_min, self.speed_min], np.float64)

    @property
    def input_high(self) -> np.ndarray:
        return np.array([self.speed_max, self.speed_max], np.float64)

    @property
    def action_low(self) -> np.ndarray:
        return np.array([self.angle_min], np.float64)

    @property
    def action_high(self) -> np.ndarray:
        return np.array([self.angle_max], np.float64)

    # -- the map ------------------------------------------------------------------------

    @abstractmethod
    def forward(self, inputs: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(outcomes, status)`` for ``inputs`` of shape (n, :attr:`n_inputs`) and
        ``actions`` of shape (n, :attr:`n_actions`): outcomes (n, len(outcome_names))
        float64, NaN where the stride failed; status int8 codes."""

    @abstractmethod
    def goal(self, inputs: np.ndarray) -> np.ndarray:
        """The outcomes (n, len(outcome_names)) each input row asks for."""

    # -- identity -----------------------------------------------------------------------

    def identity(self) -> dict[str, Any]:
        """What makes two templates the same: kind and SLIP parameters (and, for the
        energy template, the policy)."""
        return {"kind": self.kind, "slip_params": self.params.as_dict()}

    @property
    def digest(self) -> str:
        """A short sha256 of :meth:`identity` (16 hex digits)."""
        text = json.dumps(self.identity(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def same_as(self, other: Template) -> bool:
        return isinstance(other, Template) and self.identity() == other.identity()

    def describe(self) -> str:
        """One line for messages: the title and the parameters."""
        return f"the {self.title} ({params_text(self.params)})"

    def check(self, other: Any, what: str, where: str) -> None:
        """Raise :class:`TemplateMismatchError` unless ``other`` is the same template:
        "``what`` was built for <this> but ``where`` follows <other>"."""
        if isinstance(other, Template) and self.same_as(other):
            return
        theirs = other.describe() if isinstance(other, Template) else repr(other)
        raise TemplateMismatchError(f"{what} was built for {self.describe()} but {where} "
                                    f"follows {theirs}")

    @staticmethod
    def _columns(array: np.ndarray, width: int, name: str) -> np.ndarray:
        out = np.asarray(array, np.float64)
        if out.ndim != 2 or out.shape[1] != width:
            raise ValueError(f"{name} must have shape (n, {width}), got {out.shape}")
        return out


@dataclass(frozen=True)
class PlanarTemplate(Template):
    """The conservative planar SLIP (module docstring)."""

    kind: ClassVar[str] = "planar"
    title: ClassVar[str] = "planar SLIP template"

    def forward(self, inputs: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = self._columns(inputs, 2, "inputs")
        a = self._columns(actions, 1, "actions")
        v_next, status = return_map_codes(x[:, 0], a[:, 0], self.params)
        return v_next[:, None], status

    def goal(self, inputs: np.ndarray) -> np.ndarray:
        return self._columns(inputs, 2, "inputs")[:, 1:2].copy()


@dataclass(frozen=True)
class EnergyTemplate(Template):
    """The energy-regulating planar SLIP under ``policy`` (module docstring)."""

    policy: ApexHeightPolicy = field(kw_only=True)

    kind: ClassVar[str] = "energy"
    title: ClassVar[str] = "energy-regulating SLIP template"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.policy, ApexHeightPolicy):
            raise TypeError(f"EnergyTemplate.policy must be an ApexHeightPolicy, got "
                            f"{type(self.policy).__name__}")

    def forward(self, inputs: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = self._columns(inputs, 2, "inputs")
        a = self._columns(actions, 1, "actions")
        v, t = x[:, 0], x[:, 1]
        energy = np.asarray(self.policy.energy_at(v, self.params), np.float64)
        e_next = np.asarray(self.policy.next_energy(v, t, self.params), np.float64)
        v_next, status, _ = energy_return_map_codes(v, a[:, 0], e_next, self.params, energy)
        return v_next[:, None], status

    def goal(self, inputs: np.ndarray) -> np.ndarray:
        x = self._columns(inputs, 2, "inputs")
        return np.asarray(self.policy.commanded_speed(x[:, 0], x[:, 1]), np.float64)[:, None]

    def identity(self) -> dict[str, Any]:
        return super().identity() | {"apex_height": self.policy.apex_height,
                                     "speed_step": self.policy.speed_step}

    def describe(self) -> str:
        return (f"the {self.title} ({params_text(self.params)}; apex_height "
                f"{self.policy.apex_height:g} m, speed_step {self.policy.speed_step:g} m/s)")


@dataclass(frozen=True)
class SpatialTemplate(Template):
    """The 3D SLIP with steering (module docstring); ``azimuth_max`` bounds ``|psi|``,
    ``heading_max`` the target heading change [rad] (neither part of the identity)."""

    azimuth_max: float = field(default=math.radians(20.0), compare=False)
    heading_max: float = field(default=math.radians(30.0), compare=False)

    kind: ClassVar[str] = "spatial"
    title: ClassVar[str] = "spatial SLIP template (3D, steering)"
    input_names: ClassVar[tuple[str, ...]] = ("apex_speed", "target_speed",
                                              "target_heading_change")
    action_names: ClassVar[tuple[str, ...]] = ("touchdown_angle", "azimuth")
    outcome_names: ClassVar[tuple[str, ...]] = ("next_apex_speed", "heading_change")

    @property
    def input_low(self) -> np.ndarray:
        return np.array([self.speed_min, self.speed_min, -self.heading_max], np.float64)

    @property
    def input_high(self) -> np.ndarray:
        return np.array([self.speed_max, self.speed_max, self.heading_max], np.float64)

    @property
    def action_low(self) -> np.ndarray:
        return np.array([self.angle_min, -self.azimuth_max], np.float64)

    @property
    def action_high(self) -> np.ndarray:
        return np.array([self.angle_max, self.azimuth_max], np.float64)

    def forward(self, inputs: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = self._columns(inputs, 3, "inputs")
        a = self._columns(actions, 2, "actions")
        v_next, dtheta, status = return_map_3d_codes(x[:, 0], a[:, 0], a[:, 1], self.params)
        return np.column_stack([v_next, dtheta]), status

    def goal(self, inputs: np.ndarray) -> np.ndarray:
        return self._columns(inputs, 3, "inputs")[:, 1:3].copy()


def make_template(kind: str, params: SlipParams, *, policy: ApexHeightPolicy | None = None,
                  **bounds: float) -> Template:
    """The template of ``kind`` (one of :data:`TEMPLATE_KINDS`) for ``params``; ``policy``
    is required for ``energy`` and refused otherwise; ``bounds`` are the dataclass bound
    fields of that kind (``angle_min``, ``speed_max``, ``azimuth_max``, ...)."""
    if kind == "planar":
        cls: type[Template] = PlanarTemplate
    elif kind == "energy":
        if policy is None:
            raise ValueError("the energy template needs an energy policy (ApexHeightPolicy)")
        return EnergyTemplate(params, policy=policy, **bounds)
    elif kind == "spatial":
        cls = SpatialTemplate
    else:
        raise ValueError(f"unknown template kind {kind!r}; known: {list(TEMPLATE_KINDS)}")
    if policy is not None:
        raise ValueError(f"the {kind} template has no energy policy, got {policy}")
    return cls(params, **bounds)
