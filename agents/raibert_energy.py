"""``raibert_energy``: Raibert's foot placement (1986) for the energy-regulating SLIP.

The energy policy (:class:`~slip_gym.slip.energy_policy.ApexHeightPolicy`) asks each
stride for the commanded speed ``v_cmd = v + clip(v* - v, -dv_max, dv_max)`` at the apex
height ``h*`` and sets the stride's energy ``E'`` for it; the foot goes to the neutral
point plus a correction proportional to the error from that command::

    x_f = v T_s / 2 + k_v (v - v_cmd)          [m]
    alpha = arccos(x_f / l0)                   [rad, from the horizontal]

with ``T_s`` the stance duration [s] and ``k_v`` the gain [s], clipped to the angle
bounds. The heuristic places the foot by the forward speed alone: the third input, the
energy (the apex height), does not change the angle.

``stance_time: null`` (default) measures ``T_s`` once from the template itself: the
stance of the steady stride (``E' = E``) at the middle of the speed range at ``h*`` (the
deadbeat angle that keeps that speed). The gain of ``configs/agents/raibert_energy.yaml``
is the best 95th-percentile error of a grid of gains on tuning queries of the G1 set,
drawn with another seed than the evaluation's (:func:`fit_gain`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from slip_gym.agents.base import AgentConfig
from slip_gym.agents.deadbeat_energy import REACHED, DeadbeatEnergyConfig, EnergyAgent
from slip_gym.agents.evaluation_energy import energy_agent_stats, feasible_energy_queries
from slip_gym.agents.raibert import RaibertConfig, raibert_angles
from slip_gym.slip.dynamics_energy import energy_stride_scalar
from slip_gym.slip.params import SlipParams

__all__ = ["RaibertEnergyAgent", "RaibertEnergyConfig", "fit_gain"]


@dataclass(frozen=True)
class RaibertEnergyConfig(DeadbeatEnergyConfig, RaibertConfig):
    """``gain`` k_v [s] and ``stance_time`` T_s [s] (None: measured from the template),
    checked as :class:`~slip_gym.agents.raibert.RaibertConfig`; the policy
    (``apex_height``, ``speed_step``) and the deadbeat options that find the steady
    stride as :class:`DeadbeatEnergyConfig`."""

    gain: float = 0.1


class RaibertEnergyAgent(EnergyAgent):
    """Neutral point plus proportional correction toward the commanded speed (see the
    module docstring)."""

    kind: ClassVar[str] = "raibert_energy"
    config_class: ClassVar[type[AgentConfig]] = RaibertEnergyConfig
    config: RaibertEnergyConfig

    def __init__(self, params: SlipParams, config: RaibertEnergyConfig) -> None:
        super().__init__(params, config)
        self._setup()

    def _setup(self) -> None:
        c, p = self.config, self.params
        if c.stance_time is None:
            mid = 0.5 * (c.speed_min + c.speed_max)
            res = self.solve(mid, mid)
            if res.outcome != REACHED:
                raise ValueError(f"raibert_energy: no steady stride at {mid} m/s and "
                                 f"h* = {self.policy.apex_height} m within the angle bounds")
            e = float(self.policy.energy_at(mid, p))
            out = energy_stride_scalar(mid, float(res.angle), e, p.mass, p.stiffness,
                                       p.rest_length, p.gravity, e)
            self.stance_time = float(out[4])
        else:
            self.stance_time = float(c.stance_time)
        self.info = {"stance_time": self.stance_time}

    def _load_payload(self, directory: object) -> None:
        self._setup()

    def _angles_at_energy(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                          energy: np.ndarray) -> np.ndarray:
        return self._angles(apex_speed, target_speed)

    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        c = self.config
        v_cmd = np.asarray(self.policy.commanded_speed(apex_speed, target_speed), np.float64)
        return raibert_angles(apex_speed, v_cmd, self.stance_time, c.gain,
                              self.params.rest_length, c.angle_min, c.angle_max)

    def _angle(self, apex_speed: float, target_speed: float) -> float:
        c = self.config
        step = self.policy.speed_step
        v_cmd = apex_speed + min(max(target_speed - apex_speed, -step), step)
        x_f = apex_speed * self.stance_time / 2.0 + c.gain * (apex_speed - v_cmd)
        ratio = min(max(x_f / self.params.rest_length, -1.0), 1.0)
        return min(max(math.acos(ratio), c.angle_min), c.angle_max)


def fit_gain(agent: RaibertEnergyAgent, gains: Sequence[float], n: int = 5000,
             seed: int = 0) -> tuple[float, dict[float, float]]:
    """The gain of ``gains`` [s] with the smallest 95th-percentile error from ``v_cmd``
    on ``n`` feasible queries drawn with ``seed`` (as the evaluation's, but another
    draw), and the p95 of each: ``(best, {gain: p95})``."""
    queries = feasible_energy_queries(agent, n, seed=seed)
    p95 = {}
    for gain in gains:
        config = dataclasses.replace(agent.config, gain=float(gain),
                                     stance_time=agent.stance_time)
        p95[float(gain)] = energy_agent_stats(RaibertEnergyAgent(agent.params, config),
                                              queries).p95
    return min(p95, key=p95.__getitem__), p95
