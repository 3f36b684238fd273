"""``ppo_3d``: stable-baselines3 PPO trained on ``slip_gym/SlipReturnMap3D-v0``.

As ``ppo`` (the same hyperparameters, training, checkpoints, resume and TensorBoard
run, :class:`~slip_gym.agents.ppo.PPOTraining`), with the steering observation and
action. The policy sees the observation affinely scaled to about [-1, 1] and acts in
[-1, 1]^2, mapped linearly onto the action box::

    obs_n = ((v - v_mid) / v_half, (v* - v_mid) / v_half, dtheta* / heading_max)
    alpha = alpha_min + (a_1 + 1) / 2 (alpha_max - alpha_min),   psi = a_2 psi_max

with ``v_mid``, ``v_half`` the middle and half-width of the speed range. TensorBoard
holds SB3's ``train/`` and ``rollout/`` tags, ``slip3d/`` (errors of the training
strides) and ``eval/`` (speed and heading errors on held-out reachable targets).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from slip_gym.agents._ppo_callbacks import SteeringTrackingCallback
from slip_gym.agents.base import (
    INPUT_NAMES,
    AgentConfig,
    SteeringAgent,
    SteeringConfig,
    physical_speeds,
)
from slip_gym.agents.ppo import STEERING_ENV, PPOConfig, PPOTraining, robot_env, scaled_env
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import as_real_array
from slip_gym.slip.template import SpatialTemplate

__all__ = ["PPO3DAgent", "PPO3DConfig", "SteeringScaling", "make_steering_env",
           "steering_policy_spaces"]


@dataclass(frozen=True)
class PPO3DConfig(PPOConfig, SteeringConfig):
    """:class:`~slip_gym.agents.ppo.PPOConfig` on the steering env, with the steering
    bounds of :class:`~slip_gym.agents.base.SteeringConfig`."""

    template_env: ClassVar[str] = STEERING_ENV

    env_id: str = STEERING_ENV


def steering_policy_spaces(params: SlipParams,
                           config: PPO3DConfig) -> tuple[spaces.Box, spaces.Box]:
    """The policy's observation and action spaces (scaled, see the module docstring)."""
    mid = 0.5 * (config.speed_min + config.speed_max)
    half = 0.5 * (config.speed_max - config.speed_min)
    lim_v = (params.max_apex_speed - mid) / half + 1.0
    lim_h = math.pi / config.heading_max
    high = np.array([lim_v, lim_v, lim_h], np.float32)
    return (spaces.Box(-high, high, dtype=np.float32),
            spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32))


class SteeringScaling:
    """The fixed affine maps between the steering env and the policy (see the module
    docstring): :meth:`observation` (env -> policy, float32) and :meth:`action`
    (policy rows (n, 2) -> env actions (n, 2), clipped to [-1, 1] first)."""

    def __init__(self, config: PPO3DConfig) -> None:
        self._mid = 0.5 * (config.speed_min + config.speed_max)
        self._half = 0.5 * (config.speed_max - config.speed_min)
        self._heading = config.heading_max
        self._a_lo = config.angle_min
        self._a_span = config.angle_max - config.angle_min
        self._psi = config.azimuth_max

    def observation(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, np.float64)
        out = np.empty_like(obs)
        out[..., 0:2] = (obs[..., 0:2] - self._mid) / self._half
        out[..., 2] = obs[..., 2] / self._heading
        return out.astype(np.float32)

    def action(self, action: Any) -> np.ndarray:
        a = np.clip(np.asarray(action, np.float64).reshape(-1, 2), -1.0, 1.0)
        angle = self._a_lo + 0.5 * (a[:, 0] + 1.0) * self._a_span
        return np.column_stack([angle, a[:, 1] * self._psi])

    def env_action(self, action: Any) -> np.ndarray:
        """:meth:`action` for one env step: (2,)."""
        return self.action(action)[0]


def make_steering_env(params: SlipParams, config: PPO3DConfig) -> gym.Env:
    """``SlipReturnMap3D-v0`` for these params and bounds, seen through
    :class:`SteeringScaling` (:func:`~slip_gym.agents.ppo.scaled_env`)."""
    import slip_gym  # noqa: F401  (registers the environments)

    if config.on_robot:  # another registered env of the spatial template
        env = robot_env(config, SpatialTemplate(params))
    else:
        env = gym.make(STEERING_ENV, params=params, angle_min=config.angle_min,
                       angle_max=config.angle_max, azimuth_max=config.azimuth_max,
                       speed_range=(config.speed_min, config.speed_max),
                       **dict(config.env_kwargs))
    scaling = SteeringScaling(config)
    return scaled_env(env, scaling.observation, scaling.env_action,
                      steering_policy_spaces(params, config))


class PPO3DAgent(PPOTraining, SteeringAgent):
    """A PPO steering policy (see the module docstring); ``train()`` before use."""

    kind: ClassVar[str] = "ppo_3d"
    config_class: ClassVar[type[AgentConfig]] = PPO3DConfig
    config: PPO3DConfig
    make_env = staticmethod(make_steering_env)
    make_policy_spaces = staticmethod(steering_policy_spaces)

    def _tracking_callback(self, eval_freq: int) -> Any:

        c = self.config
        return SteeringTrackingCallback(self, eval_freq=eval_freq, n_targets=c.eval_pairs,
                                        seed=c.seed)

    def _act(self, apex_speed: Any, target_speed: Any, target_heading_change: Any,
             deterministic: bool) -> tuple[Any, Any]:
        if deterministic:
            return self.touchdown_action(apex_speed, target_speed, target_heading_change)
        arrays = np.broadcast_arrays(*(as_real_array(x, name) for x, name in zip(
            (apex_speed, target_speed, target_heading_change), INPUT_NAMES, strict=True)))
        out = self._policy_actions(np.column_stack([x.ravel() for x in arrays]), False)
        angle, azimuth = (out[:, i].reshape(arrays[0].shape) for i in (0, 1))
        if angle.ndim == 0:
            return float(angle), float(azimuth)
        return angle, azimuth

    def _actions(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                 target_heading_change: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = self._policy_actions(
            np.column_stack([apex_speed, target_speed, target_heading_change]), True)
        return out[:, 0], out[:, 1]

    def _policy_actions(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        """Actions for the rows of ``obs``; NaN rows where a speed is not physical or the
        heading change not finite (:func:`~slip_gym.agents.base.physical_speeds`)."""
        scaling = SteeringScaling(self.config)
        ok = physical_speeds(obs[:, 0], obs[:, 1], self.speed_max) & np.isfinite(obs[:, 2])
        if not ok.all():  # torch's Normal refuses NaN; those answers become NaN after
            obs = np.where(ok[:, None], obs, [self.config.speed_min, self.config.speed_min, 0.0])
        action, _ = self._model().predict(scaling.observation(obs), deterministic=deterministic)
        out = scaling.action(action)
        if not ok.all():
            out[~ok] = np.nan
        return out
