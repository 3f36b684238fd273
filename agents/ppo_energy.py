"""``ppo_energy``: stable-baselines3 PPO trained on ``slip_gym/SlipReturnMapEnergy-v0``.

As ``ppo`` (the same hyperparameters, scaling, training, checkpoints, resume and
TensorBoard run, :class:`~slip_gym.agents.ppo.PPOTraining`), on the energy-regulating
SLIP: the policy sees ``[v, v*]`` scaled to about [-1, 1] and acts in [-1, 1], mapped onto
the angle bounds (:class:`~slip_gym.agents.ppo.PolicyScaling`); the env's energy policy
(``apex_height``, ``speed_step``, from the set's ``energy_policy`` section or the config)
sets each stride's energy ``E'`` for the commanded speed ``v_cmd``. The third input, the
energy, is not seen: the policy answers for an apex at ``h*``, where every landed stride
ends.

``reward``: ``command`` (default) trains on the error from the command the stride's
energy was set for, the quantity the energy agents are judged by::

    reward = -|v' - v_cmd| / v_cmd        (a successful stride; a failure as the env's)

``target`` keeps the env's own reward, ``-|v' - v*| / v*``, which a target farther than
``speed_step`` cannot meet in one stride (it asks the stride to overshoot ``v_cmd``, and
the apex then leaves ``h*``). TensorBoard holds SB3's tags, ``slip_energy/`` (the env's
tracking error of the training strides, from the target) and ``eval/`` (the simulated
angles' errors from ``v_cmd`` on held-out feasible queries,
:mod:`slip_gym.agents.evaluation_energy`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from slip_gym.agents.base import AgentConfig
from slip_gym.agents.deadbeat_energy import DeadbeatEnergyConfig, EnergyAgent
from slip_gym.agents.ppo import (
    ENERGY_ENV,
    PolicyScaling,
    PPOAgent,
    PPOConfig,
    policy_spaces,
    robot_env,
    scaled_env,
)
from slip_gym.slip.energy_policy import ApexHeightPolicy
from slip_gym.slip.params import SlipParams
from slip_gym.slip.template import EnergyTemplate

__all__ = ["CommandReward", "PPOEnergyAgent", "PPOEnergyConfig", "make_energy_env"]

REWARDS = ("command", "target")


@dataclass(frozen=True)
class PPOEnergyConfig(PPOConfig, DeadbeatEnergyConfig):
    """:class:`~slip_gym.agents.ppo.PPOConfig` on the energy env, with the policy
    (``apex_height``, ``speed_step``) of :class:`DeadbeatEnergyConfig`; ``reward``:
    ``command`` or ``target`` (see the module docstring)."""

    template_env: ClassVar[str] = ENERGY_ENV

    env_id: str = ENERGY_ENV
    reward: str = "command"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.reward not in REWARDS:
            raise ValueError(f"PPOEnergyConfig.reward must be one of {list(REWARDS)}, got "
                             f"{self.reward!r}")


class CommandReward(gym.Wrapper):
    """The reward of a successful stride replaced by ``-|v' - v_cmd| / v_cmd``; a failed
    stride keeps the env's failure reward. ``v_cmd`` is the stride's
    ``info["commanded_speed"]`` where the env reports it (the SLIP env), else
    ``policy.commanded_speed`` of the observed apex speed and the stride's target (a
    robot env, whose stance asks for that command's energy)."""

    def __init__(self, env: gym.Env, policy: ApexHeightPolicy) -> None:
        super().__init__(env)
        self.policy = policy
        self._apex_speed = float("nan")

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._apex_speed = float(obs[0])
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if info["status"] == "ok":
            v_cmd = info.get("commanded_speed")
            if v_cmd is None:
                v_cmd = self.policy.commanded_speed(self._apex_speed, info["target_speed"])
            reward = -abs(info["next_apex_speed"] - v_cmd) / v_cmd
        self._apex_speed = float(obs[0])
        return obs, float(reward), terminated, truncated, info


def make_energy_env(params: SlipParams, config: PPOEnergyConfig) -> gym.Env:
    """``SlipReturnMapEnergy-v0`` for these params, bounds and energy policy (its starts
    from the agent's speed bounds), or ``config.env_id`` where that is a robot env of the
    agent's template (:func:`~slip_gym.agents.ppo.robot_env`), with :class:`CommandReward`
    when ``reward`` is ``command``, seen through :class:`~slip_gym.agents.ppo.PolicyScaling`."""
    import slip_gym  # noqa: F401  (registers the environments)

    policy = ApexHeightPolicy(config.apex_height, config.speed_step)
    if config.on_robot:
        env = robot_env(config, EnergyTemplate(params, policy=policy))
    else:
        env = gym.make(ENERGY_ENV, params=params, apex_height=config.apex_height,
                       speed_step=config.speed_step, angle_min=config.angle_min,
                       angle_max=config.angle_max,
                       speed_range=(config.speed_min, config.speed_max),
                       **dict(config.env_kwargs))
    if config.reward == "command":
        env = CommandReward(env, policy)
    scaling = PolicyScaling(config)
    return scaled_env(env, scaling.observation, scaling.action, policy_spaces(params, config))


class PPOEnergyAgent(PPOAgent, EnergyAgent):
    """A PPO policy of the energy-regulating SLIP (see the module docstring); ``train()``
    before use."""

    kind: ClassVar[str] = "ppo_energy"
    config_class: ClassVar[type[AgentConfig]] = PPOEnergyConfig
    config: PPOEnergyConfig
    make_env = staticmethod(make_energy_env)
    make_policy_spaces = staticmethod(policy_spaces)

    def _tracking_callback(self, eval_freq: int) -> Any:
        # imported on use: the callbacks import stable-baselines3, needed only to train
        from slip_gym.agents._ppo_callbacks import EnergyTrackingCallback

        return EnergyTrackingCallback(self, eval_freq)

    def _angles_at_energy(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                          energy: np.ndarray) -> np.ndarray:
        return self._angles(apex_speed, target_speed)
