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
from functools import partial
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from slip_gym.agents.base import AgentConfig, SteeringAgent, SteeringConfig, as_scalar
from slip_gym.agents.ppo import STEERING_ENV, PPOConfig, PPOTraining
from slip_gym.slip.params import SlipParams

__all__ = ["PPO3DAgent", "PPO3DConfig", "ScaledSteeringEnv", "make_steering_env",
           "steering_policy_spaces"]


@dataclass(frozen=True)
class PPO3DConfig(PPOConfig, SteeringConfig):
    """:class:`~slip_gym.agents.ppo.PPOConfig` on the steering env, with the steering
    bounds of :class:`~slip_gym.agents.base.SteeringConfig`."""

    env_ids: ClassVar[tuple[str, ...]] = (STEERING_ENV,)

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


class ScaledSteeringEnv(gym.Wrapper):
    """Observation scaled to about [-1, 1], action in [-1, 1]^2 (module docstring)."""

    def __init__(self, env: gym.Env, config: PPO3DConfig) -> None:
        super().__init__(env)
        self._mid = 0.5 * (config.speed_min + config.speed_max)
        self._half = 0.5 * (config.speed_max - config.speed_min)
        self._heading = config.heading_max
        self._a_lo = config.angle_min
        self._a_span = config.angle_max - config.angle_min
        self._psi = config.azimuth_max
        self.observation_space, self.action_space = steering_policy_spaces(
            env.unwrapped.slip_params, config)

    def scale_obs(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, np.float64)
        out = np.empty_like(obs)
        out[..., 0:2] = (obs[..., 0:2] - self._mid) / self._half
        out[..., 2] = obs[..., 2] / self._heading
        return out.astype(np.float32)

    def action(self, action: Any) -> np.ndarray:
        a = np.clip(np.asarray(action, np.float64).reshape(-1, 2), -1.0, 1.0)
        angle = self._a_lo + 0.5 * (a[:, 0] + 1.0) * self._a_span
        return np.column_stack([angle, a[:, 1] * self._psi])

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        return self.scale_obs(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(self.action(action)[0])
        return self.scale_obs(obs), reward, terminated, truncated, info


def make_steering_env(params: SlipParams, config: PPO3DConfig) -> ScaledSteeringEnv:
    """``SlipReturnMap3D-v0`` for these params and bounds, wrapped for the policy."""
    import slip_gym  # noqa: F401  (registers the environments)

    env = gym.make(STEERING_ENV, params=params, angle_min=config.angle_min,
                   angle_max=config.angle_max, azimuth_max=config.azimuth_max,
                   speed_range=(config.speed_min, config.speed_max),
                   **dict(config.env_kwargs))
    return ScaledSteeringEnv(env, config)


class PPO3DAgent(PPOTraining, SteeringAgent):
    """A PPO steering policy (see the module docstring); ``train()`` before use."""

    kind: ClassVar[str] = "ppo_3d"
    config_class: ClassVar[type[AgentConfig]] = PPO3DConfig
    config: PPO3DConfig

    def __init__(self, params: SlipParams, config: PPO3DConfig) -> None:
        super().__init__(params, config)
        self.model: Any = None
        self._scaler: ScaledSteeringEnv | None = None

    def _env_factory(self) -> Any:
        return partial(make_steering_env, self.params, self.config)

    def _tracking_callback(self, eval_freq: int) -> Any:
        from slip_gym.agents._ppo_callbacks import SteeringTrackingCallback

        c = self.config
        return SteeringTrackingCallback(self, eval_freq=eval_freq, n_targets=c.eval_pairs,
                                        seed=c.seed)

    def _policy_spaces(self) -> tuple[spaces.Box, spaces.Box]:
        return steering_policy_spaces(self.params, self.config)

    def _scaling(self) -> ScaledSteeringEnv:
        """The observation/action map (an env built once; a restored agent has none yet)."""
        if getattr(self, "_scaler", None) is None:
            self._scaler = make_steering_env(self.params, self.config)
        return self._scaler

    def _act(self, obs: np.ndarray, deterministic: bool) -> np.ndarray:
        """Actions for the rows of ``obs``; NaN rows where an input is NaN or infinite."""
        scaler = self._scaling()
        ok = np.all(np.isfinite(obs), axis=1)
        if not ok.all():  # torch's Normal refuses NaN; those answers become NaN after
            obs = np.where(ok[:, None], obs, [self.config.speed_min, self.config.speed_min, 0.0])
        action, _ = self._model().predict(scaler.scale_obs(obs), deterministic=deterministic)
        out = scaler.action(action)
        if not ok.all():
            out[~ok] = np.nan
        return out

    def touchdown_action(
        self,
        apex_speed: np.ndarray | float,
        target_speed: np.ndarray | float,
        target_heading_change: np.ndarray | float,
    ) -> tuple[np.ndarray | float, np.ndarray | float]:
        scalar = all(as_scalar(x) is not None
                     for x in (apex_speed, target_speed, target_heading_change))
        v, t, d = np.broadcast_arrays(np.asarray(apex_speed, np.float64),
                                      np.asarray(target_speed, np.float64),
                                      np.asarray(target_heading_change, np.float64))
        out = self._act(np.column_stack([v.ravel(), t.ravel(), d.ravel()]), True)
        if scalar:
            return float(out[0, 0]), float(out[0, 1])
        return out[:, 0].reshape(v.shape), out[:, 1].reshape(v.shape)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """As :meth:`SteeringAgent.predict`; ``deterministic=False`` samples."""
        obs = np.asarray(observation, np.float64)
        if obs.shape[-1:] != (3,) or obs.ndim not in (1, 2):
            raise ValueError(f"observation must have shape (3,) or (n, 3), got {obs.shape}")
        action = self._act(obs.reshape(-1, 3), deterministic).astype(np.float32)
        return (action[0] if obs.ndim == 1 else action), state
