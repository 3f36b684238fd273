"""``ppo``: stable-baselines3 PPO trained on ``slip_gym/SlipReturnMap-v0``.

The policy sees the observation affinely scaled to about [-1, 1] (a fixed map from the
speed range, so no running statistics have to be saved; VecNormalize is not used) and
acts in [-1, 1], mapped linearly onto ``[angle_min, angle_max]``::

    obs_n  = (obs - (v_min + v_max) / 2) / ((v_max - v_min) / 2)
    angle  = angle_min + (a + 1) / 2 (angle_max - angle_min)

Each stride's reward depends on that stride's action alone (the environment already
charges a failure for every stride it forfeits), so the default discount is
``gamma = 0``: the task is a contextual bandit and a longer horizon only adds variance.

Training (:meth:`PPOAgent.train`) logs to ``OUT/tensorboard`` (SB3's ``train/`` and
``rollout/`` tags plus ``slip/tracking_error`` of the training strides and
``eval/tracking_median``/``eval/tracking_p95`` on held-out feasible pairs), runs
``EvalCallback`` (best model in ``OUT/checkpoints/best_model.zip``) and
``CheckpointCallback`` (``OUT/checkpoints/ppo_<steps>_steps.zip``), and can resume
from a checkpoint, continuing the step count and the TensorBoard run.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agents.base import AgentConfig, FootPlacementAgent
from slip_gym.slip.params import SlipParams

__all__ = ["PPOAgent", "PPOConfig", "ScaledEnv", "latest_checkpoint", "make_training_env"]

MODEL_FILE = "model.zip"


@dataclass(frozen=True)
class PPOConfig(AgentConfig):
    """PPO hyperparameters (stable-baselines3 names) and training schedule.

    ``total_timesteps``: environment steps; ``n_envs``: parallel environments
    (DummyVecEnv); ``net_arch``: hidden widths of policy and value networks;
    ``eval_freq``/``checkpoint_freq``: in environment steps; ``eval_pairs``: held-out
    pairs of the tracking-error evaluation; ``env_kwargs``: passed to
    ``SlipReturnMap-v0``; ``torch_threads``.
    """

    total_timesteps: int = 500_000
    n_envs: int = 8
    learning_rate: float = 3e-4
    n_steps: int = 256
    batch_size: int = 256
    n_epochs: int = 10
    gamma: float = 0.0
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    log_std_init: float = -1.0
    net_arch: tuple[int, ...] = (64, 64)
    eval_freq: int = 50_000
    eval_episodes: int = 5
    eval_pairs: int = 1000
    checkpoint_freq: int = 50_000
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    torch_threads: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "net_arch", tuple(int(h) for h in self.net_arch))
        for name in ("total_timesteps", "n_envs", "n_steps", "batch_size", "n_epochs",
                     "eval_freq", "checkpoint_freq", "eval_episodes", "eval_pairs"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"PPOConfig.{name} must be an int >= 1, got {value!r}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"PPOConfig.gamma must be in [0, 1], got {self.gamma!r}")
        unknown = set(self.env_kwargs) - {"target_hold_strides", "failure_penalty",
                                          "reachable_samples", "target_band"}
        if unknown:
            raise ValueError(f"PPOConfig.env_kwargs: unknown key(s) {sorted(unknown)}")


def latest_checkpoint(directory: str | Path) -> Path | None:
    """The checkpoint with the most steps in ``directory`` (``ppo_<steps>_steps.zip``)."""
    best: tuple[int, Path] | None = None
    for path in Path(directory).glob("ppo_*_steps.zip"):
        m = re.fullmatch(r"ppo_(\d+)_steps\.zip", path.name)
        if m and (best is None or int(m.group(1)) > best[0]):
            best = (int(m.group(1)), path)
    return None if best is None else best[1]


class ScaledEnv(gym.Wrapper):
    """Observation scaled to about [-1, 1], action in [-1, 1] (see the module docstring)."""

    def __init__(self, env: gym.Env, config: PPOConfig) -> None:
        super().__init__(env)
        self._obs_mid = 0.5 * (config.speed_min + config.speed_max)
        self._obs_half = 0.5 * (config.speed_max - config.speed_min)
        self._a_lo = config.angle_min
        self._a_span = config.angle_max - config.angle_min
        v_max = env.unwrapped.slip_params.max_apex_speed
        lim = np.float32((v_max - self._obs_mid) / self._obs_half + 1.0)
        self.observation_space = spaces.Box(-lim, lim, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def _obs(self, obs: np.ndarray) -> np.ndarray:
        return ((obs - self._obs_mid) / self._obs_half).astype(np.float32)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        return self._obs(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = float(np.clip(np.asarray(action, np.float64).reshape(-1)[0], -1.0, 1.0))
        angle = self._a_lo + 0.5 * (a + 1.0) * self._a_span
        obs, reward, terminated, truncated, info = self.env.step(np.array([angle]))
        return self._obs(obs), reward, terminated, truncated, info


def make_training_env(params: SlipParams, config: PPOConfig) -> ScaledEnv:
    """``SlipReturnMap-v0`` for these params and bounds, wrapped in :class:`ScaledEnv`."""
    import slip_gym  # noqa: F401  (registers the environments)

    env = gym.make(
        "slip_gym/SlipReturnMap-v0", params=params, angle_min=config.angle_min,
        angle_max=config.angle_max, speed_range=(config.speed_min, config.speed_max),
        **dict(config.env_kwargs),
    )
    return ScaledEnv(env, config)


class PPOAgent(FootPlacementAgent):
    """A PPO policy (see the module docstring); ``train()`` before use."""

    kind: ClassVar[str] = "ppo"
    config_class: ClassVar[type[AgentConfig]] = PPOConfig
    config: PPOConfig

    def __init__(self, params: SlipParams, config: PPOConfig) -> None:
        super().__init__(params, config)
        self.model: Any = None

    # -- policy -------------------------------------------------------------------------

    def _model(self) -> Any:
        if self.model is None:
            raise RuntimeError("ppo is not trained: call train() or agents.load()")
        return self.model

    def _scaled_obs(self, v: np.ndarray, t: np.ndarray) -> np.ndarray:
        c = self.config
        mid = 0.5 * (c.speed_min + c.speed_max)
        half = 0.5 * (c.speed_max - c.speed_min)
        return np.column_stack([(v - mid) / half, (t - mid) / half]).astype(np.float32)

    def _angle(self, action: np.ndarray) -> np.ndarray:
        c = self.config
        a = np.clip(np.asarray(action, np.float64).reshape(-1), -1.0, 1.0)
        return c.angle_min + 0.5 * (a + 1.0) * (c.angle_max - c.angle_min)

    def _act(self, v: np.ndarray, t: np.ndarray, deterministic: bool) -> np.ndarray:
        action, _ = self._model().predict(self._scaled_obs(v, t), deterministic=deterministic)
        return self._angle(action)

    def touchdown_angle(
        self, apex_speed: np.ndarray | float, target_speed: np.ndarray | float
    ) -> np.ndarray | float:
        scalar = np.isscalar(apex_speed) and np.isscalar(target_speed)
        v, t = np.broadcast_arrays(np.asarray(apex_speed, np.float64),
                                   np.asarray(target_speed, np.float64))
        out = self._act(v.ravel(), t.ravel(), deterministic=True)
        return float(out[0]) if scalar else out.reshape(v.shape)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """As :meth:`FootPlacementAgent.predict`; ``deterministic=False`` samples."""
        obs = np.asarray(observation, np.float64)
        flat = obs.reshape(-1, 2)
        angle = self._act(flat[:, 0], flat[:, 1], deterministic).astype(np.float32)
        action = angle.reshape(-1, 1)
        return (action[0] if obs.ndim == 1 else action), state

    @property
    def stored_numbers(self) -> int:
        """Parameters the deterministic policy uses online: the actor network and its
        action head (the value network and the exploration std serve training only)."""
        return int(sum(
            p.numel() for name, p in self._model().policy.named_parameters()
            if name.startswith(("mlp_extractor.policy_net", "action_net"))
        ))

    def training_facts(self) -> dict[str, float | None]:
        training = self.info.get("training", {})
        return {"train_samples": training.get("timesteps"),
                "train_seconds": training.get("seconds_this_run")}

    # -- training -----------------------------------------------------------------------

    def make_env(self) -> Any:
        """One training environment (scaled wrapper over ``SlipReturnMap-v0``)."""
        return make_training_env(self.params, self.config)

    def train(
        self,
        out_dir: str | Path,
        resume: str | Path | None = None,
        total_timesteps: int | None = None,
        progress: bool = True,
    ) -> dict[str, Any]:
        """Train (or resume) for ``total_timesteps`` environment steps in all.

        ``resume``: a checkpoint ``.zip``, or ``"latest"`` for the newest one in
        ``out_dir/checkpoints``. Returns a summary (steps, seconds, last evaluation).
        """
        import time

        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import (
            CallbackList,
            CheckpointCallback,
            EvalCallback,
        )
        from stable_baselines3.common.env_util import make_vec_env

        from agents._ppo_callbacks import ProgressCallback, TrackingCallback

        c = self.config
        torch.set_num_threads(max(1, c.torch_threads))
        out = Path(out_dir)
        ckpt_dir = out / "checkpoints"
        ckpt_dir.mkdir(parents=True, exist_ok=True)
        total = int(total_timesteps or c.total_timesteps)
        env = make_vec_env(lambda: self.make_env(), n_envs=c.n_envs, seed=c.seed)
        eval_env = make_vec_env(lambda: self.make_env(), n_envs=1, seed=c.seed + 10_000)
        if resume is not None:
            path = latest_checkpoint(ckpt_dir) if str(resume) == "latest" else Path(resume)
            if path is None or not Path(path).is_file():
                raise FileNotFoundError(f"no checkpoint to resume from: {resume}")
            model = PPO.load(path, env=env, device="cpu",
                             tensorboard_log=str(out / "tensorboard"))
            resumed_from = str(path)
        else:
            model = PPO(
                "MlpPolicy", env, learning_rate=c.learning_rate, n_steps=c.n_steps,
                batch_size=c.batch_size, n_epochs=c.n_epochs, gamma=c.gamma,
                gae_lambda=c.gae_lambda, clip_range=c.clip_range, ent_coef=c.ent_coef,
                vf_coef=c.vf_coef, max_grad_norm=c.max_grad_norm, seed=c.seed,
                policy_kwargs={"net_arch": list(c.net_arch), "log_std_init": c.log_std_init},
                tensorboard_log=str(out / "tensorboard"), device="cpu", verbose=0,
            )
            resumed_from = None
        self.model = model
        remaining = max(0, total - int(model.num_timesteps))
        per_call = c.n_envs
        tracking = TrackingCallback(self, eval_freq=max(1, c.eval_freq // per_call),
                                    n_pairs=c.eval_pairs, seed=c.seed)
        callbacks = CallbackList([
            tracking,
            CheckpointCallback(save_freq=max(1, c.checkpoint_freq // per_call),
                               save_path=str(ckpt_dir), name_prefix="ppo"),
            EvalCallback(eval_env, n_eval_episodes=c.eval_episodes,
                         eval_freq=max(1, c.eval_freq // per_call),
                         best_model_save_path=str(ckpt_dir), log_path=str(ckpt_dir),
                         deterministic=True, verbose=0),
            ProgressCallback(total=remaining, disable=not progress),
        ])
        t0 = time.perf_counter()
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=callbacks, tb_log_name="ppo",
                        reset_num_timesteps=resume is None)
        seconds = time.perf_counter() - t0
        final = tracking.evaluate_now()
        model.save(ckpt_dir / f"ppo_{int(model.num_timesteps)}_steps.zip")
        env.close()
        eval_env.close()
        summary = {
            "timesteps": int(model.num_timesteps),
            "seconds_this_run": seconds,
            "resumed_from": resumed_from,
            "final_tracking": final,
            "evaluations": tracking.history,
        }
        self.info = {"training": summary}
        return summary

    # -- persistence --------------------------------------------------------------------

    def _save_payload(self, directory: Path) -> None:
        self._model().save(directory / MODEL_FILE)

    def _load_payload(self, directory: Path) -> None:
        from stable_baselines3 import PPO

        self.model = PPO.load(directory / MODEL_FILE, device="cpu")
