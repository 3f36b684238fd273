"""``ppo``: stable-baselines3 PPO trained on ``slip_gym/SlipReturnMap-v0`` or on the robot.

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

On the robot (``env_id: slip_gym/HumanoidRun-v0``, one step = one G1 stride, about
0.3 s of CPU) the same agent trains stride by stride, from scratch or fine-tuned from a
saved template-trained ``ppo`` (``train(init=DIR)``: its policy and value weights are
copied into a PPO built with this config's hyperparameters; the scaling bounds and the
network widths must match, so the observation/action map stays the template's). The
TensorBoard tags are then ``robot/tracking_error`` (per rollout) and
``robot/stride_tracking_error`` (per stride), ``robot/falls`` and
``robot/failure_rate``; ``eval/`` still holds the template evaluation (how far the
policy moved from the template's inverse map). The saved agent's ``config.env_id``
and ``info["training"]`` (``env_id``, ``init``, ``run_config``: path, sha256 and
content of the running config) say where it was trained.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from slip_gym.agents.base import AgentConfig, FootPlacementAgent
from slip_gym.slip.params import SlipParams

__all__ = [
    "ENV_IDS",
    "PPOAgent",
    "PPOConfig",
    "PPOTraining",
    "ScaledEnv",
    "latest_checkpoint",
    "make_training_env",
]

MODEL_FILE = "model.zip"
TEMPLATE_ENV = "slip_gym/SlipReturnMap-v0"
ROBOT_ENV = "slip_gym/HumanoidRun-v0"
STEERING_ENV = "slip_gym/SlipReturnMap3D-v0"
#: Training environments -> the ``env_kwargs`` each accepts.
ENV_IDS: dict[str, frozenset[str]] = {
    TEMPLATE_ENV: frozenset({"target_hold_strides", "failure_penalty", "reachable_samples",
                             "target_band"}),
    STEERING_ENV: frozenset({"target_hold_strides", "failure_penalty", "reachable_samples",
                             "target_band"}),
    ROBOT_ENV: frozenset({"target_hold_strides", "failure_penalty", "target_band",
                          "max_stride_seconds", "run_config"}),
}
#: Fine-tuning record kept beside the checkpoints, so a resumed run still knows its init.
INIT_RECORD = "init.json"


@dataclass(frozen=True)
class PPOConfig(AgentConfig):
    """PPO hyperparameters (stable-baselines3 names) and training schedule.

    ``env_id``: the training environment, ``slip_gym/SlipReturnMap-v0`` (template) or
    ``slip_gym/HumanoidRun-v0`` (the G1, one step per stride); ``env_kwargs``: passed
    to it (keys per env in :data:`ENV_IDS`); ``total_timesteps``: environment steps
    (strides); ``n_envs``: parallel environments, stepped in this process one by one
    (``vec_env: dummy``), one process each (``subproc``) or, on the template, all in one
    call of the batched return map (``batched``: the ``vector_entry_point`` env, the
    same transitions as ``dummy``); ``net_arch``: hidden widths
    of policy and value networks; ``eval_freq``/``checkpoint_freq``: in environment
    steps; ``eval_episodes``: EvalCallback episodes on the training env (0: none);
    ``eval_pairs``: held-out template pairs of the tracking-error evaluation;
    ``init_log_std``: when fine-tuning from a saved agent, the exploration log-std the
    copied policy restarts from (None keeps the saved one); ``torch_threads``.
    """

    #: The training environments this agent's policy can act in.
    env_ids: ClassVar[tuple[str, ...]] = (TEMPLATE_ENV, ROBOT_ENV)

    env_id: str = TEMPLATE_ENV
    vec_env: str = "dummy"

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
    init_log_std: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "net_arch", tuple(int(h) for h in self.net_arch))
        for name in ("total_timesteps", "n_envs", "n_steps", "batch_size", "n_epochs",
                     "eval_freq", "checkpoint_freq", "eval_pairs", "torch_threads"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"PPOConfig.{name} must be an int >= 1, got {value!r}")
        if not (isinstance(self.eval_episodes, int) and self.eval_episodes >= 0):
            raise ValueError(
                f"PPOConfig.eval_episodes must be an int >= 0, got {self.eval_episodes!r}"
            )
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"PPOConfig.gamma must be in [0, 1], got {self.gamma!r}")
        if self.env_id not in self.env_ids:
            raise ValueError(
                f"{type(self).__name__}.env_id must be one of {sorted(self.env_ids)}, got "
                f"{self.env_id!r}"
            )
        if self.vec_env not in ("dummy", "subproc", "batched"):
            raise ValueError(f"PPOConfig.vec_env must be 'dummy', 'subproc' or 'batched', got "
                             f"{self.vec_env!r}")
        if self.vec_env == "batched" and self.env_id != TEMPLATE_ENV:
            raise ValueError(f"PPOConfig.vec_env 'batched' needs env_id {TEMPLATE_ENV}, got "
                             f"{self.env_id!r}")
        if self.init_log_std is not None and not (
            isinstance(self.init_log_std, float | int) and -20.0 <= self.init_log_std <= 2.0
        ):
            raise ValueError(
                f"PPOConfig.init_log_std must be None or in [-20, 2], got {self.init_log_std!r}"
            )
        unknown = set(self.env_kwargs) - ENV_IDS[self.env_id]
        if unknown:
            raise ValueError(
                f"PPOConfig.env_kwargs: unknown key(s) {sorted(unknown)} for {self.env_id}; "
                f"allowed: {sorted(ENV_IDS[self.env_id])}"
            )

    @property
    def on_robot(self) -> bool:
        """Whether the training environment is the humanoid (``HumanoidRun-v0``)."""
        return self.env_id == ROBOT_ENV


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
    """``config.env_id`` for these params and bounds, wrapped in :class:`ScaledEnv`.

    On the template the resets start from the agent's speed bounds. On the robot the
    environment's own defaults apply: starts and targets from the SLIP set's target
    band (``configs/slip/g1.yaml``), action bounds from that set, which must equal the
    agent's (the robot env cannot take others).
    """
    import slip_gym  # noqa: F401  (registers the environments)

    if config.on_robot:
        env = gym.make(ROBOT_ENV, params=params, **dict(config.env_kwargs))
        space = env.unwrapped.action_space
        bounds = (float(space.low[0]), float(space.high[0]))
        if not np.allclose(bounds, (config.angle_min, config.angle_max), atol=1e-6):
            env.close()
            raise ValueError(
                f"ppo angle bounds {np.degrees([config.angle_min, config.angle_max])} deg "
                f"differ from {ROBOT_ENV}'s {np.degrees(bounds)} deg"
            )
    else:
        env = gym.make(
            TEMPLATE_ENV, params=params, angle_min=config.angle_min,
            angle_max=config.angle_max, speed_range=(config.speed_min, config.speed_max),
            **dict(config.env_kwargs),
        )
    return ScaledEnv(env, config)


def run_config_record(config: PPOConfig) -> dict[str, Any]:
    """Path, sha256 and content of the running config a robot-trained agent used."""
    from slip_gym.config import CONFIG_DIR, load_yaml

    run_config = config.env_kwargs.get("run_config")
    path = Path(run_config) if run_config else CONFIG_DIR / "humanoid" / "g1_run.yaml"
    return {"path": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
            "content": load_yaml(path)}


class PPOTraining:
    """PPO training and persistence shared by ``ppo`` and ``ppo_3d``: a subclass supplies
    the environment factory (:meth:`_env_factory`) and the tracking callback
    (:meth:`_tracking_callback`); ``self.model`` is the SB3 ``PPO``."""

    model: Any
    params: SlipParams
    config: Any
    info: dict[str, Any]
    kind: ClassVar[str]

    def _model(self) -> Any:
        if self.model is None:
            raise RuntimeError(f"{self.kind} is not trained: call train() or agents.load()")
        return self.model

    def _env_factory(self) -> Any:
        """A picklable zero-argument callable building one training environment."""
        raise NotImplementedError

    def _tracking_callback(self, eval_freq: int) -> Any:
        """The callback that logs and evaluates tracking during training."""
        raise NotImplementedError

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
        """One training environment (scaled observation and action over ``config.env_id``)."""
        return self._env_factory()()

    def _batched_vec_env(self, n_envs: int, seed: int) -> Any:
        """All ``n_envs`` training environments stepped by one batched call
        (``vec_env: batched``); only agents whose env has a batched form implement it."""
        raise ValueError(f"{self.kind}: vec_env 'batched' is not available for "
                         f"{self.config.env_id}")

    def _vec_env(self, n_envs: int, seed: int) -> Any:
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

        if self.config.vec_env == "batched":
            return self._batched_vec_env(n_envs, seed)
        cls = SubprocVecEnv if self.config.vec_env == "subproc" and n_envs > 1 else DummyVecEnv
        return make_vec_env(self._env_factory(), n_envs=n_envs, seed=seed, vec_env_cls=cls)

    def _check_init(self, init: Any, directory: Path) -> Any:
        """Refuse an init agent whose scaling or networks differ from this config's."""
        if type(init) is not type(self):
            raise ValueError(f"--init {directory}: a {init.kind} agent, not a {self.kind} one")
        self.check_params(init.params, f"the agent to fine-tune from {directory}")
        mine, theirs = self.config, init.config
        for name in ("angle_min_deg", "angle_max_deg", "speed_min", "speed_max", "net_arch"):
            if getattr(mine, name) != getattr(theirs, name):
                raise ValueError(
                    f"--init {directory}: {name} is {getattr(theirs, name)!r} there but "
                    f"{getattr(mine, name)!r} here (the scaling and networks must match; "
                    f"retrain the template agent after a change of the SLIP set)"
                )
        return init

    def train(
        self,
        out_dir: str | Path,
        resume: str | Path | None = None,
        total_timesteps: int | None = None,
        progress: bool = True,
        init: str | Path | None = None,
    ) -> dict[str, Any]:
        """Train (or resume) for ``total_timesteps`` environment steps in all.

        ``resume``: a checkpoint ``.zip``, or ``"latest"`` for the newest one in
        ``out_dir/checkpoints``. ``init``: the directory of a saved ``ppo`` agent
        (same SLIP parameters, bounds and ``net_arch``) whose weights start the
        training, e.g. a template-trained agent fine-tuned here on the robot; the step
        count starts at 0. With both, ``resume`` restores the weights and the record of
        ``init`` kept in ``checkpoints/init.json`` is checked against ``init``. Returns
        a summary (steps, seconds, last evaluation).
        """
        import time

        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import (
            CallbackList,
            CheckpointCallback,
            EvalCallback,
        )

        from slip_gym import agents
        from slip_gym.agents._ppo_callbacks import ProgressCallback

        c = self.config
        torch.set_num_threads(max(1, c.torch_threads))
        out = Path(out_dir)
        ckpt_dir = out / "checkpoints"
        ckpt_dir.mkdir(parents=True, exist_ok=True)
        total = int(total_timesteps or c.total_timesteps)
        init_record: dict[str, Any] | None = None
        init_agent: Any = None
        if init is not None:
            init_agent = self._check_init(agents.load(init), Path(init))
            training = init_agent.info.get("training", {})
            init_record = {"directory": str(Path(init).resolve()),
                           "env_id": init_agent.config.env_id,
                           "timesteps": training.get("timesteps"),
                           "saved_at": agents.read_metadata(init).get("saved_at")}
        env = self._vec_env(c.n_envs, c.seed)
        eval_env = self._vec_env(1, c.seed + 10_000) if c.eval_episodes > 0 else None
        if resume is not None:
            path = latest_checkpoint(ckpt_dir) if str(resume) == "latest" else Path(resume)
            if path is None or not Path(path).is_file():
                raise FileNotFoundError(f"no checkpoint to resume from: {resume}")
            model = PPO.load(path, env=env, device="cpu",
                             tensorboard_log=str(out / "tensorboard"))
            resumed_from = str(path)
            record_file = ckpt_dir / INIT_RECORD
            saved = json.loads(record_file.read_text()) if record_file.is_file() else None
            if init_record is not None and (saved or {}).get("directory") != \
                    init_record["directory"]:
                raise ValueError(f"--init {init} does not match the run being resumed "
                                 f"(its init: {saved})")
            init_record = saved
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
            (ckpt_dir / INIT_RECORD).unlink(missing_ok=True)  # a record of an older run
            if init_agent is not None:
                model.policy.load_state_dict(init_agent._model().policy.state_dict())
                if c.init_log_std is not None:
                    with torch.no_grad():
                        model.policy.log_std.fill_(float(c.init_log_std))
                (ckpt_dir / INIT_RECORD).write_text(json.dumps(init_record, indent=1) + "\n")
        self.model = model
        remaining = max(0, total - int(model.num_timesteps))
        per_call = c.n_envs
        tracking = self._tracking_callback(max(1, c.eval_freq // per_call))
        callbacks = [
            tracking,
            CheckpointCallback(save_freq=max(1, c.checkpoint_freq // per_call),
                               save_path=str(ckpt_dir), name_prefix="ppo"),
            ProgressCallback(total=remaining, disable=not progress,
                             unit="stride" if c.on_robot else "step",
                             desc=f"{self.kind} seed {c.seed}"),
        ]
        if eval_env is not None:
            callbacks.append(EvalCallback(
                eval_env, n_eval_episodes=c.eval_episodes,
                eval_freq=max(1, c.eval_freq // per_call), best_model_save_path=str(ckpt_dir),
                log_path=str(ckpt_dir), deterministic=True, verbose=0))
        t0 = time.perf_counter()
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=CallbackList(callbacks),
                        tb_log_name="ppo", reset_num_timesteps=resume is None)
        seconds = time.perf_counter() - t0
        final = tracking.evaluate_now()
        model.save(ckpt_dir / f"ppo_{int(model.num_timesteps)}_steps.zip")
        env.close()
        if eval_env is not None:
            eval_env.close()
        summary = {
            "env_id": c.env_id,
            "timesteps": int(model.num_timesteps),
            "seconds_this_run": seconds,
            "resumed_from": resumed_from,
            "init": init_record,
            "final_tracking": final,
            "evaluations": tracking.history,
        }
        if c.on_robot:
            summary["run_config"] = run_config_record(c)
            summary["robot_strides"] = tracking.robot_totals()
        self.info = {"training": summary}
        return summary

    # -- persistence --------------------------------------------------------------------

    def _save_payload(self, directory: Path) -> None:
        self._model().save(directory / MODEL_FILE)

    def _load_payload(self, directory: Path) -> None:
        from stable_baselines3 import PPO

        self.model = PPO.load(directory / MODEL_FILE, device="cpu")


class PPOAgent(PPOTraining, FootPlacementAgent):
    """A PPO policy (see the module docstring); ``train()`` before use."""

    kind: ClassVar[str] = "ppo"
    config_class: ClassVar[type[AgentConfig]] = PPOConfig
    config: PPOConfig

    def __init__(self, params: SlipParams, config: PPOConfig) -> None:
        super().__init__(params, config)
        self.model: Any = None

    def _env_factory(self) -> Any:
        from functools import partial

        return partial(make_training_env, self.params, self.config)

    def _batched_vec_env(self, n_envs: int, seed: int) -> Any:
        from slip_gym.agents._batched_vec_env import BatchedVecEnv

        c = self.config
        env = BatchedVecEnv(
            TEMPLATE_ENV, n_envs, 0.5 * (c.speed_min + c.speed_max),
            0.5 * (c.speed_max - c.speed_min), c.angle_min, c.angle_max - c.angle_min,
            params=self.params, angle_min=c.angle_min, angle_max=c.angle_max,
            speed_range=(c.speed_min, c.speed_max), **dict(c.env_kwargs))
        env.seed(seed)
        return env

    def _tracking_callback(self, eval_freq: int) -> Any:
        from slip_gym.agents._ppo_callbacks import TrackingCallback

        c = self.config
        return TrackingCallback(self, eval_freq=eval_freq, n_pairs=c.eval_pairs, seed=c.seed,
                                prefix="robot" if c.on_robot else "slip",
                                per_stride=c.on_robot)

    # -- policy -------------------------------------------------------------------------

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
