"""``slip_gym/HumanoidRun-v2``: the G1 changing speed at constant apex height.

HumanoidRun-v1's robot and controller (:mod:`slip_gym.envs.humanoid_run_v1`: every
``info`` key, the ``pushes`` option) following the energy-regulating SLIP of
:mod:`slip_gym.slip.return_map_energy` instead of the conservative one: before each
stride the env asks the stance for the energy of
:class:`~slip_gym.slip.energy_policy.ApexHeightPolicy`,

    v_cmd = v + clip(v_target - v, -speed_step, speed_step)
    E'    = min(m g h* + m v_cmd^2 / 2, E_max),

and the stance reference's rest length changes at maximum compression so that it ends
with ``E'`` (``energy_regulation: push`` in ``configs/humanoid/g1_run_v2.yaml``, see
:class:`~slip_gym.controllers.slip_embedding.StanceReference`). That run config also
puts the template's foot at the ankle and turns on the gait's stride-to-stride
feedbacks on the touchdown angle, the stance energy and the next apex speed
(:meth:`~slip_gym.controllers.running.RunGait.learn_touchdown`,
:meth:`~slip_gym.controllers.running.RunGait.adapt`), with what they settle to at
each speed applied ahead (:meth:`~slip_gym.controllers.running.RunGait.feedforward`),
and leans the pelvis forward with speed. A speed change then costs no apex height, so
the flights stay long over the whole band (0.5-1.5 m/s of ``configs/slip/g1_v2.yaml``,
speed changes of up to 0.3 m/s a stride), where the conservative template's fastest
apexes fly under 60 ms.

The agent sees ``[apex_speed, target_speed]`` and answers ``[touchdown_angle]``, as on
v0 and v1; the agents of the energy template (``deadbeat_energy``,
``lookup_table_energy``, ``inverse_net_energy``) know ``E'`` from those two numbers.
Targets are drawn uniformly from the band (every speed is a target at constant height).
Added ``info`` keys: ``energy`` [J], the CoM's ``m g z + m v^2 / 2`` at the apex the
observation shows (also in the reset's ``info``), and ``next_energy`` [J], the ``E'``
the stride was asked for; ``slip_prediction`` is the energy-regulating template's next
apex speed from the measured apex.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from slip_gym.config import load_energy_policy
from slip_gym.controllers.running import G1Runner
from slip_gym.envs.humanoid_run_v0 import _whole_frames
from slip_gym.envs.humanoid_run_v1 import HumanoidRunV1Env
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map_energy import energy_return_map

__all__ = ["HumanoidRunV2Env"]


class HumanoidRunV2Env(HumanoidRunV1Env):
    """The G1 on the energy-regulating template (module docstring).

    Args: as :class:`~slip_gym.envs.humanoid_run_v1.HumanoidRunV1Env`; ``run_config``
    defaults to ``configs/humanoid/g1_run_v2.yaml`` and ``params`` to ``g1_v2``, a
    SLIP set (name or YAML path) with an ``energy_policy`` section and the run config's
    template.
    """

    template_kind: ClassVar[str] = "energy"

    #: the robot's mean apex-to-apex time [s] with deadbeat_energy on default episodes,
    #: seeds 100-119 x 60 strides (0.316 s); ``rgb_array`` draws one frame per stride at
    #: ``1 / stride_seconds``
    robot_stride_seconds = 0.32

    RUN_CONFIG = "g1_run_v2.yaml"
    PARAMS = "g1_v2"

    def _setup(self, run_config: str | Path, params: str | Path | SlipParams) -> None:
        """The energy policy of the SLIP set ``params`` (its ``energy_policy`` section)
        and a stance that regulates to it (``energy_regulation: push``)."""
        if not isinstance(params, str | Path):
            raise TypeError(f"params must be the name or path of a SLIP set with an "
                            f"energy_policy section, got {params!r:.80}")
        policy = load_energy_policy(params)
        if policy is None:
            raise ValueError(f"params: the SLIP set {params!r} has no energy_policy section")
        if self.run_config.run.energy_regulation != "push":
            raise ValueError(f"run config {run_config}: HumanoidRun-v2 needs "
                             f"energy_regulation: push, got "
                             f"{self.run_config.run.energy_regulation!r}")
        policy.check_template(self.slip_params, self._angle_lo)
        self.policy = policy
        #: the energy [J] of the apex the observation shows
        self.energy = math.nan
        self._asked = math.nan

    def _target_interval(self, speed: float) -> tuple[float, float, bool]:
        return self.target_band[0], self.target_band[1], True

    def _stride_seconds(self) -> float:
        return _whole_frames(self.robot_stride_seconds)

    def _apex_energy(self) -> float:
        p = self.slip_params
        v, z = self.runner.apex_state()
        return p.mass * p.gravity * z + 0.5 * p.mass * v * v

    def _make_runner(self, apex_speed: float) -> G1Runner:
        energy = float(self.policy.energy_at(apex_speed, self.slip_params))
        return G1Runner(self.run_config, initial_speed=apex_speed, initial_energy=energy)

    def _stride_energy(self, apex_speed: float, target: float) -> float:
        self._asked = float(self.policy.next_energy(apex_speed, target, self.slip_params))
        return self._asked

    def _prediction(self, apex_speed: float, angle: float, energy: float | None) -> float:
        return float(energy_return_map(apex_speed, angle, energy, self.slip_params,
                                       energy=self.energy)[0])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """As v1; ``info["energy"]`` is the start apex's energy [J]."""
        obs, info = super().reset(seed=seed, options=options)
        self.energy = self._apex_energy()
        info["energy"] = self.energy
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = super().step(action)
        if info["status"] == "ok":
            self.energy = self._apex_energy()
        info["energy"] = self.energy
        info["next_energy"] = self._asked  # what this stride asked for (_stride_energy)
        return obs, reward, terminated, truncated, info
