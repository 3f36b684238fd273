"""``ppo``: stable-baselines3 PPO trained on its template's SLIP env or on a robot env of it.

One algorithm for every template (``ppo``, ``ppo_3d``, ``ppo_energy``; the training env
``slip_gym/SlipReturnMap-v0``, ``-3D-v0`` or ``-Energy-v0`` by default): the spaces,
scaling, reward and evaluation come from the template. The policy sees the observation
affinely scaled to about [-1, 1] (a fixed map from the speed range, so no running
statistics have to be saved; VecNormalize is not used) and acts in [-1, 1], mapped
linearly onto the action box::

    obs_n  = (obs - (v_min + v_max) / 2) / ((v_max - v_min) / 2)
    angle  = angle_min + (a + 1) / 2 (angle_max - angle_min)

and on the spatial template ``dtheta* / heading_max`` as the third observation and
``psi = a_2 psi_max`` as the second action. On the energy template the policy sees
``[v, v*]`` (the energy is not seen: it answers for an apex at ``h*``, where every landed
stride ends) and, with ``reward: command`` (default), trains on the error from the
command the stride's energy was set for, ``-|v' - v_cmd| / v_cmd`` (:class:`CommandReward`;
``target`` keeps the env's ``-|v' - v*| / v*``, which a target farther than ``speed_step``
cannot meet in one stride).

Each stride's reward depends on that stride's action alone (the environment already
charges a failure for every stride it forfeits), so the default discount is
``gamma = 0``: the task is a contextual bandit and a longer horizon only adds variance.

Training (:meth:`PPO.train`) logs to ``OUT/tensorboard`` (SB3's ``train/`` and
``rollout/`` tags plus ``slip/tracking_error_pct`` of the training strides and
``eval/tracking_median_pct``/``eval/tracking_p95_pct`` on held-out feasible pairs, in
percent of the target), runs
``EvalCallback`` (best model in ``OUT/checkpoints/run-<hash>/best_model.zip``) and
``CheckpointCallback`` (``OUT/checkpoints/run-<hash>/ppo_<steps>_steps.zip``), and can
resume from a checkpoint, continuing the step count and the TensorBoard run. Each run keeps
its checkpoints in its own folder, ``OUT/checkpoints/run-<hash>/``, with ``run.json``
(the SLIP parameters and the config but ``total_timesteps``): ``resume="latest"``
takes the newest checkpoint of *this* config, and a checkpoint of another config is
refused. A saved agent is loaded without unpickling anything from its zip: the policy
is rebuilt from ``agent.json`` and only the tensors are read.

On a robot env (``env_id: slip_gym/HumanoidRun-v2``, one step = one G1 stride, about
0.3 s of CPU) the same agent trains stride by stride, from scratch or fine-tuned from a
saved template-trained ``ppo`` (``train(init=DIR)``: its policy and value weights are
copied into a PPO built with this config's hyperparameters; the scaling bounds and the
network widths must match, so the observation/action map stays the template's). The
TensorBoard tags are then ``robot/tracking_error_pct`` (per rollout) and
``robot/stride_tracking_error_pct`` (per stride), ``robot/falls`` and
``robot/failure_rate``; ``eval/`` still holds the template evaluation (how far the
policy moved from the template's inverse map). The saved agent's ``config.env_id``
and ``info["training"]`` (``env_id``, ``init``, ``run_config``: path, sha256 and
content of the running config) say where it was trained.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import warnings
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from slip_gym import agents
from slip_gym.agents._batched_vec_env import BatchedVecEnv
from slip_gym.agents._ppo_callbacks import (
    EnergyTrackingCallback,
    ProgressCallback,
    SteeringTrackingCallback,
    TrackingCallback,
)
from slip_gym.agents.base import (
    INPUT_NAMES,
    REGIONS,
    AgentBase,
    check_counts,
    check_sizes,
    compose_config,
    nan_where_not_finite,
    physical_speeds,
    radians_from_deg_keys,
    template_agents,
)
from slip_gym.agents.ray_backend import RayVecEnv
from slip_gym.config import CONFIG_DIR, check_size, load_yaml
from slip_gym.io import zip_size_problem
from slip_gym.slip.energy_policy import ApexHeightPolicy
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import as_real_array
from slip_gym.slip.template import Template, make_template

__all__ = [
    "ENV_IDS",
    "PPO",
    "CommandReward",
    "PPO3DAgent",
    "PPO3DConfig",
    "PPOAgent",
    "PPOConfig",
    "PPOEnergyAgent",
    "PPOEnergyConfig",
    "PolicyScaling",
    "SteeringScaling",
    "checkpoint_problem",
    "latest_checkpoint",
    "load_ppo_weights",
    "make_training_env",
    "policy_scaling",
    "policy_spaces",
    "robot_env",
    "run_directory",
    "run_record",
    "scaled_env",
]

MODEL_FILE = "model.zip"
#: The SLIP env of each template: where a PPO agent trains unless ``env_id`` names another
#: registered env of its template (a robot's).
TEMPLATE_ENV = "slip_gym/SlipReturnMap-v0"
STEERING_ENV = "slip_gym/SlipReturnMap3D-v0"
ENERGY_ENV = "slip_gym/SlipReturnMapEnergy-v0"
#: The template envs -> the ``env_kwargs`` each accepts (another env's are checked by its
#: constructor when the training env is made).
ENV_IDS: dict[str, frozenset[str]] = {
    TEMPLATE_ENV: frozenset({"target_hold_strides", "failure_penalty", "reachable_samples",
                             "target_band"}),
    STEERING_ENV: frozenset({"target_hold_strides", "failure_penalty", "reachable_samples",
                             "target_band", "target_heading_max"}),
    ENERGY_ENV: frozenset({"target_hold_strides", "failure_penalty", "target_band"}),
}
#: The template kind of each SLIP env.
_ENV_KIND = {TEMPLATE_ENV: "planar", STEERING_ENV: "spatial", ENERGY_ENV: "energy"}
#: How the training envs are stepped (:class:`PPOOptions`' ``vec_env``).
VEC_ENVS = ("dummy", "subproc", "ray", "batched")
#: Fine-tuning record kept beside the checkpoints, so a resumed run still knows its init.
INIT_RECORD = "init.json"


@dataclass(frozen=True)
class PPOOptions:
    """PPO hyperparameters (stable-baselines3 names) and training schedule.

    ``env_id``: the training environment: the template's SLIP env
    (:attr:`template_env`, ``slip_gym/SlipReturnMap-v0`` for this class) or any other
    registered env of the agent's template, e.g. ``slip_gym/HumanoidRun-v0`` (the G1, one
    step per stride; refused when it follows another template); ``env_kwargs``: passed to
    it (keys of the template envs in :data:`ENV_IDS`, others checked by the env's
    constructor); ``total_timesteps``: environment steps
    (strides); ``n_envs``: parallel environments, stepped in this process one by one
    (``vec_env: dummy``), one process each (``subproc``), in Ray actors spread over a
    cluster (``ray``: :class:`~slip_gym.agents.ray_backend.RayVecEnv`, on the cluster
    this process is connected to, else a local Ray instance; the same transitions as
    ``dummy``) or, on the template, all in one
    call of the batched return map (``batched``: the ``vector_entry_point`` env, the
    same transitions as ``dummy``); ``net_arch``: hidden widths
    of policy and value networks; ``eval_freq``/``checkpoint_freq``: in environment
    steps; ``eval_episodes``: EvalCallback episodes on the training env (0: none);
    ``eval_pairs``: held-out template pairs of the tracking-error evaluation;
    ``init_log_std``: when fine-tuning from a saved agent, the exploration log-std the
    copied policy restarts from (None keeps the saved one); ``torch_threads``.
    """

    #: The SLIP env of the agent's template, the default ``env_id`` (a class attribute
    #: of each template's config).
    template_env: ClassVar[str]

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
        object.__setattr__(self, "net_arch", tuple(int(h) for h in self.net_arch))
        check_counts(self, 1, "total_timesteps", "n_envs", "n_steps", "batch_size", "n_epochs",
                     "eval_freq", "checkpoint_freq", "eval_pairs", "torch_threads")
        check_counts(self, 0, "eval_episodes")
        check_sizes(self, total_timesteps="ppo.total_timesteps", n_envs="ppo.n_envs",
                    n_steps="ppo.rollout", batch_size="ppo.rollout", n_epochs="ppo.n_epochs",
                    net_arch="network.width", eval_freq="ppo.eval_freq",
                    checkpoint_freq="ppo.eval_freq", eval_pairs="evaluation.pairs",
                    eval_episodes="evaluation.episodes", torch_threads="threads")
        check_size(self.n_steps * self.n_envs, "ppo.rollout",
                   "PPOConfig: the rollout (n_steps x n_envs)")
        if not self.net_arch or min(self.net_arch) < 1:
            raise ValueError(f"PPOConfig.net_arch must be one or more widths >= 1, got "
                             f"{self.net_arch!r}")
        for name in ("gamma", "gae_lambda"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"PPOConfig.{name} must be in [0, 1], got "
                                 f"{getattr(self, name)!r}")
        for name in ("learning_rate", "clip_range", "max_grad_norm"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"PPOConfig.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("ent_coef", "vf_coef"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"PPOConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.batch_size < 2:
            raise ValueError(f"PPOConfig.batch_size must be >= 2 (advantages are "
                             f"normalised per batch), got {self.batch_size!r}")
        if self.env_id not in gym.registry:
            known = sorted(i for i in gym.registry if i.startswith("slip_gym/"))
            raise ValueError(
                f"{type(self).__name__}.env_id must be a registered env of the agent's "
                f"template (the slip_gym ones: {known}), got {self.env_id!r}"
            )
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"PPOConfig.vec_env must be one of {list(VEC_ENVS)}, got "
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
        if self.env_id in ENV_IDS and self.env_id != self.template_env:
            raise ValueError(
                f"{type(self).__name__}.env_id {self.env_id!r} is the SLIP env of another "
                f"template; this agent's is {self.template_env!r} (or a robot env of it)")
        unknown = set(self.env_kwargs) - ENV_IDS.get(self.env_id, set(self.env_kwargs))
        if unknown:
            raise ValueError(
                f"PPOConfig.env_kwargs: unknown key(s) {sorted(unknown)} for {self.env_id}; "
                f"allowed: {sorted(ENV_IDS[self.env_id])}"
            )

    @property
    def on_robot(self) -> bool:
        """Whether the agent trains on another env than its template's SLIP env (a
        robot's, e.g. ``HumanoidRun-v0``: one step a stride, logged per stride)."""
        return self.env_id != self.template_env


@dataclass(frozen=True)
class PPO3DOptions(PPOOptions):
    """:class:`PPOOptions` on the steering env."""

    env_id: str = STEERING_ENV


#: The rewards a PPO agent of the energy template trains on (see the module docstring).
REWARDS = ("command", "target")


@dataclass(frozen=True)
class PPOEnergyOptions(PPOOptions):
    """:class:`PPOOptions` on the energy env; ``reward``: ``command`` or ``target`` (see
    the module docstring)."""

    env_id: str = ENERGY_ENV
    reward: str = "command"

    def __post_init__(self) -> None:
        PPOOptions.__post_init__(self)
        if self.reward not in REWARDS:
            raise ValueError(f"{type(self).__name__}.reward must be one of {list(REWARDS)}, "
                             f"got {self.reward!r}")


PPOConfig = compose_config("PPOConfig", REGIONS["planar"], PPOOptions,
                           template_env=TEMPLATE_ENV)
PPO3DConfig = compose_config("PPO3DConfig", REGIONS["spatial"], PPO3DOptions,
                             template_env=STEERING_ENV)
PPOEnergyConfig = compose_config("PPOEnergyConfig", REGIONS["energy"], PPOEnergyOptions,
                                 template_env=ENERGY_ENV)


#: The most bytes the ``data`` member of a PPO zip may inflate to (SB3 writes some
#: 11 kB of JSON) and any member but the ``.pth`` tensors (a version, system facts).
MAX_ZIP_DATA_BYTES = 2**24
MAX_ZIP_OTHER_BYTES = 2**20
#: The most bytes a ``.pth`` member of a checkpoint may inflate to when the network is
#: not known (:func:`checkpoint_problem`); :func:`load_ppo_weights` bounds it by the
#: network's size.
MAX_ZIP_TENSOR_BYTES = 2**28


def _tensor_bytes_limit(model: Any) -> int:
    """The most bytes a ``.pth`` member of ``model``'s zip can need: 16 MiB for the
    torch container plus 64 bytes per parameter (float32 weights and two Adam moments
    take 12)."""
    n = sum(int(p.numel()) for p in model.policy.parameters())
    return 2**24 + 64 * n


def checkpoint_problem(path: str | Path,
                       max_tensor_bytes: int = MAX_ZIP_TENSOR_BYTES) -> str | None:
    """Why ``path`` is not a usable checkpoint (truncated, not a zip, no weights, a
    member that inflates beyond its bound: :data:`MAX_ZIP_DATA_BYTES` for ``data``,
    ``max_tensor_bytes`` for a ``.pth``, :data:`MAX_ZIP_OTHER_BYTES` for the others), or
    None when it is one. Member sizes are checked from the zip's directory before
    anything is inflated; nothing in it is unpickled."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            missing = sorted({"data", "policy.pth"} - names)
            if missing:
                return f"it has no {', '.join(missing)}"
            limits = {name: max_tensor_bytes for name in names if name.endswith(".pth")}
            limits["data"] = MAX_ZIP_DATA_BYTES
            problem = zip_size_problem(archive, limits, MAX_ZIP_OTHER_BYTES)
            if problem is not None:
                return problem
            bad = archive.testzip()
            if bad is not None:
                return f"its member {bad} is corrupt"
    except (OSError, zipfile.BadZipFile, EOFError) as err:
        return f"it is not a readable zip file ({err})"
    return None


def latest_checkpoint(directory: str | Path) -> Path | None:
    """The usable checkpoint with the most steps in ``directory``
    (``ppo_<steps>_steps.zip``); a truncated or corrupt one is skipped with a warning
    naming it."""
    import warnings

    found = []
    for path in Path(directory).glob("ppo_*_steps.zip"):
        m = re.fullmatch(r"ppo_(\d+)_steps\.zip", path.name)
        if m:
            found.append((int(m.group(1)), path))
    for _, path in sorted(found, reverse=True):
        problem = checkpoint_problem(path)
        if problem is None:
            return path
        warnings.warn(f"skipping checkpoint {path}: {problem}", UserWarning, stacklevel=2)
    return None


#: The record of a training run kept in its checkpoint folder: SLIP parameters and the
#: config (without ``total_timesteps``, which a resumed run may extend).
RUN_FILE = "run.json"


def run_record(params: SlipParams, config: PPOConfig) -> dict[str, Any]:
    """What a run's checkpoints depend on: resuming under anything else is refused."""
    cfg = json.loads(json.dumps(config.as_dict(), default=list))
    cfg.pop("total_timesteps")
    return {"slip_params": params.as_dict(), "config": cfg}


def run_directory(out_dir: str | Path, params: SlipParams, config: PPOConfig) -> Path:
    """``OUT/checkpoints/run-<hash>``: the checkpoint folder of this run's record, so
    runs with other configs in one ``OUT`` never share (or overwrite) checkpoints."""
    text = json.dumps(run_record(params, config), sort_keys=True)
    return Path(out_dir) / "checkpoints" / f"run-{hashlib.sha256(text.encode()).hexdigest()[:12]}"


def _record_differences(saved: dict[str, Any], mine: dict[str, Any]) -> list[str]:
    """What differs between a run record read from disk and ours; a record of a run
    started when the configs held degrees (``angle_min_deg``) compares in radians."""
    out = []
    for section in ("slip_params", "config"):
        a, b = saved.get(section) or {}, mine[section]
        if section == "config":
            names = ("angle_min", "angle_max", "azimuth_max", "heading_max")
            a = {**{k: v for k, v in a.items() if k.removesuffix("_deg") not in names},
                 **radians_from_deg_keys(a, names, RUN_FILE),
                 **{k: v for k, v in a.items() if k in names}}
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                out.append(f"{key}: {a.get(key, '(absent)')!r} there, {b.get(key, '(absent)')!r} "
                           "here")
    return out


def policy_spaces(params: SlipParams, config: Any) -> tuple[spaces.Box, spaces.Box]:
    """The policy's observation and action spaces (scaled, see the module docstring)."""
    if config.template_env == STEERING_ENV:
        return steering_policy_spaces(params, config)
    mid = 0.5 * (config.speed_min + config.speed_max)
    half = 0.5 * (config.speed_max - config.speed_min)
    lim = np.float32((params.max_apex_speed - mid) / half + 1.0)
    return (spaces.Box(-lim, lim, shape=(2,), dtype=np.float32),
            spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32))


def steering_policy_spaces(params: SlipParams,
                           config: Any) -> tuple[spaces.Box, spaces.Box]:
    """The policy's observation and action spaces (scaled, see the module docstring)."""
    mid = 0.5 * (config.speed_min + config.speed_max)
    half = 0.5 * (config.speed_max - config.speed_min)
    lim_v = (params.max_apex_speed - mid) / half + 1.0
    lim_h = math.pi / config.heading_max
    high = np.array([lim_v, lim_v, lim_h], np.float32)
    return (spaces.Box(-high, high, dtype=np.float32),
            spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32))


class _SpacesEnv(gym.Env):
    """Only the policy's spaces: what a PPO needs to exist for inference."""

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box) -> None:
        self.observation_space = observation_space
        self.action_space = action_space

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[Any, dict]:
        raise RuntimeError("a loaded ppo agent is not trained further through this env")

    def step(self, action: Any) -> Any:
        raise RuntimeError("a loaded ppo agent is not trained further through this env")


class PolicyScaling:
    """The fixed affine maps between the env and the policy (see the module
    docstring): :meth:`observation` (env -> policy, float32) and :meth:`action`
    (policy -> env angle, clipped to [-1, 1] first). The training env's wrappers and
    the agent's answers use the same two functions. Gymnasium's ``RescaleAction`` is
    not used: it computes the map in the action space's float32 (measured: up to
    1.2e-7 rad from the float64 map), which would change every trained policy."""

    def __init__(self, config: Any) -> None:
        self.obs_mid = 0.5 * (config.speed_min + config.speed_max)
        self.obs_half = 0.5 * (config.speed_max - config.speed_min)
        self.angle_lo = config.angle_min
        self.angle_span = config.angle_max - config.angle_min

    def observation(self, obs: np.ndarray) -> np.ndarray:
        """In the precision of ``obs`` (the env's float32, the agent's float64 queries)."""
        return ((np.asarray(obs) - self.obs_mid) / self.obs_half).astype(np.float32)

    def action(self, action: np.ndarray) -> np.ndarray:
        a = np.clip(np.asarray(action, np.float64), -1.0, 1.0)
        return self.angle_lo + 0.5 * (a + 1.0) * self.angle_span


class SteeringScaling:
    """The fixed affine maps between the steering env and the policy (see the module
    docstring): :meth:`observation` (env -> policy, float32) and :meth:`action`
    (policy rows (n, 2) -> env actions (n, 2), clipped to [-1, 1] first)."""

    def __init__(self, config: Any) -> None:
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


def policy_scaling(config: Any) -> PolicyScaling | SteeringScaling:
    """The scaling of ``config``'s template: :class:`SteeringScaling` on the spatial one,
    else :class:`PolicyScaling`."""
    return SteeringScaling(config) if config.template_env == STEERING_ENV else PolicyScaling(config)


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


def scaled_env(env: gym.Env, observation: Any, action: Any, spaces_: tuple[spaces.Box,
               spaces.Box]) -> gym.Env:
    """``env`` seen through the policy's maps: Gymnasium's ``TransformObservation`` and
    ``TransformAction`` with the policy's ``(observation_space, action_space)``."""
    from gymnasium.wrappers import TransformAction, TransformObservation

    obs_space, act_space = spaces_
    return TransformAction(TransformObservation(env, observation, obs_space), action, act_space)


def make_training_env(params: SlipParams, config: Any) -> gym.Env:
    """``config.env_id`` for these params and bounds (and, on the energy template, the
    energy policy, with :class:`CommandReward` when ``reward`` is ``command``), seen
    through the policy's scaling (:func:`scaled_env`).

    On the template the resets start from the agent's speed bounds. On a robot env
    (:func:`robot_env`) the environment's own defaults apply: starts and targets from
    its SLIP set's target band, action bounds from that set, which must equal the
    agent's (the robot env cannot take others).
    """
    import slip_gym  # noqa: F401  (registers the environments)

    kind = _ENV_KIND[config.template_env]
    policy = (ApexHeightPolicy(config.apex_height, config.speed_step) if kind == "energy"
              else None)
    bounds = {"params": params, "angle_min": config.angle_min,
              "angle_max": config.angle_max, "speed_range": (config.speed_min, config.speed_max)}
    if config.on_robot:
        template = (make_template(kind, params) if policy is None
                    else make_template(kind, params, policy=policy))
        env = robot_env(config, template)
    elif kind == "spatial":
        env = gym.make(STEERING_ENV, azimuth_max=config.azimuth_max, **bounds,
                       **dict(config.env_kwargs))
    elif kind == "energy":
        env = gym.make(ENERGY_ENV, apex_height=config.apex_height,
                       speed_step=config.speed_step, **bounds, **dict(config.env_kwargs))
    else:
        env = gym.make(TEMPLATE_ENV, **bounds, **dict(config.env_kwargs))
    if kind == "energy" and config.reward == "command":
        env = CommandReward(env, policy)
    scaling = policy_scaling(config)
    act = scaling.env_action if kind == "spatial" else scaling.action
    return scaled_env(env, scaling.observation, act, policy_spaces(params, config))


def robot_env(config: PPOConfig, template: Template) -> gym.Env:
    """``config.env_id`` (not the template's SLIP env) with its own defaults and
    ``config.env_kwargs``, refused (:class:`~slip_gym.slip.template.TemplateMismatchError`)
    unless it follows ``template``, the agent's, and (``ValueError``) unless its
    touchdown-angle bounds are the agent's: the robot env is what it is."""
    import slip_gym  # noqa: F401  (registers the environments)

    try:
        env = gym.make(config.env_id, **dict(config.env_kwargs))
    except TypeError as err:
        raise ValueError(f"PPOConfig.env_kwargs {sorted(config.env_kwargs)} for "
                         f"{config.env_id}: {err}") from None
    theirs = getattr(env.unwrapped, "template", None)
    if not isinstance(theirs, Template) or not template.same_as(theirs):
        env.close()
        template.check(theirs, "the ppo agent", config.env_id)
    space = env.unwrapped.action_space
    bounds = (float(space.low[0]), float(space.high[0]))
    if not np.allclose(bounds, (config.angle_min, config.angle_max), atol=1e-6):
        env.close()
        raise ValueError(
            f"ppo angle bounds {np.degrees([config.angle_min, config.angle_max])} deg "
            f"differ from {config.env_id}'s {np.degrees(bounds)} deg"
        )
    return env


def run_config_record(config: PPOConfig) -> dict[str, Any]:
    """Path, sha256 and content of the running config a robot-trained agent used."""

    run_config = config.env_kwargs.get("run_config")
    path = Path(run_config) if run_config else CONFIG_DIR / "humanoid" / "g1_run.yaml"
    return {"path": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
            "content": load_yaml(path)}


class PPO(AgentBase):
    """A stable-baselines3 PPO policy (see the module docstring) on the template's SLIP
    env or a robot env of the template; ``train()`` or ``agents.load`` before use.
    ``self.model`` is the SB3 ``PPO`` (None until trained or loaded)."""

    kind: ClassVar[str] = "ppo"

    def __init__(self, params: SlipParams, config: Any) -> None:
        super().__init__(params, config)  # the agent interface, next in the MRO
        self.model: Any = None

    def _model(self) -> Any:
        if self.model is None:
            raise RuntimeError(f"{self.kind} is not trained: call train() or agents.load()")
        return self.model

    def _env_factory(self) -> Any:
        """A picklable zero-argument callable building one training environment."""
        return partial(make_training_env, self.params, self.config)

    def _tracking_callback(self, eval_freq: int) -> Any:
        """The callback that logs and evaluates tracking during training."""
        c = self.config
        if self.template_kind == "spatial":
            return SteeringTrackingCallback(self, eval_freq=eval_freq, n_targets=c.eval_pairs,
                                            seed=c.seed)
        if self.template_kind == "energy":
            return EnergyTrackingCallback(self, eval_freq, on_robot=c.on_robot)
        return TrackingCallback(self, eval_freq=eval_freq, n_pairs=c.eval_pairs, seed=c.seed,
                                prefix="robot" if c.on_robot else "slip",
                                per_stride=c.on_robot)

    def _policy_spaces(self) -> tuple[spaces.Box, spaces.Box]:
        """The policy's (scaled) observation and action spaces, from the config alone."""
        return policy_spaces(self.params, self.config)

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
        (``vec_env: batched``: the planar SLIP env's batched form)."""
        if self.template_kind != "planar":
            raise ValueError(f"{self.kind}: vec_env 'batched' is not available for "
                             f"{self.config.env_id}")
        c = self.config
        m = PolicyScaling(c)
        env = BatchedVecEnv(
            TEMPLATE_ENV, n_envs, m.obs_mid, m.obs_half, m.angle_lo, m.angle_span,
            params=self.params, angle_min=c.angle_min, angle_max=c.angle_max,
            speed_range=(c.speed_min, c.speed_max), **dict(c.env_kwargs))
        env.seed(seed)
        return env

    def _vec_env(self, n_envs: int, seed: int, local: bool = False) -> Any:
        """``n_envs`` training environments as ``config.vec_env`` steps them (``local``:
        in this process, for ``subproc`` and ``ray``), env ``i`` seeded ``seed + i``."""
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

        if self.config.vec_env == "batched":
            return self._batched_vec_env(n_envs, seed)
        cls: Any = DummyVecEnv
        if self.config.vec_env == "subproc" and n_envs > 1 and not local:
            cls = SubprocVecEnv
        elif self.config.vec_env == "ray" and not local:
            cls = RayVecEnv
        return make_vec_env(self._env_factory(), n_envs=n_envs, seed=seed, vec_env_cls=cls)

    def _check_init(self, init: Any, directory: Path) -> Any:
        """Refuse an init agent whose scaling or networks differ from this config's."""
        if type(init) is not type(self):
            raise ValueError(f"--init {directory}: a {init.kind} agent, not a {self.kind} one")
        self.check_params(init.params, f"the agent to fine-tune from {directory}")
        mine, theirs = self.config, init.config
        for name in ("angle_min", "angle_max", "speed_min", "speed_max", "net_arch"):
            if getattr(mine, name) != getattr(theirs, name):
                raise ValueError(
                    f"--init {directory}: {name} is {getattr(theirs, name)!r} there but "
                    f"{getattr(mine, name)!r} here (the scaling and networks must match; "
                    f"retrain the template agent after a change of the SLIP set)"
                )
        return init

    def _new_model(self, env: Any, seed: int | None = None,
                   tensorboard_log: str | None = None) -> Any:
        """A PPO with this config's hyperparameters and networks on ``env``."""
        from stable_baselines3 import PPO

        c = self.config
        with warnings.catch_warnings():
            # the batch-size divisibility note concerns training envs, not a loaded policy
            warnings.filterwarnings("ignore", message=".*mini-batch size.*")
            return PPO(
                "MlpPolicy", env, learning_rate=c.learning_rate, n_steps=c.n_steps,
                batch_size=c.batch_size, n_epochs=c.n_epochs, gamma=c.gamma,
                gae_lambda=c.gae_lambda, clip_range=c.clip_range, ent_coef=c.ent_coef,
                vf_coef=c.vf_coef, max_grad_norm=c.max_grad_norm, seed=seed,
                policy_kwargs={"net_arch": list(c.net_arch), "log_std_init": c.log_std_init},
                tensorboard_log=tensorboard_log, device="cpu", verbose=0,
            )

    def _resume_path(self, resume: str | Path, out: Path, run_dir: Path,
                     record: dict[str, Any]) -> Path:
        """The checkpoint to resume from; refused when it was trained under another
        config or SLIP set (its folder's ``run.json``)."""
        if str(resume) == "latest":
            path = latest_checkpoint(run_dir) if run_dir.is_dir() else None
            if path is not None:
                return path
            message = f"no checkpoint of this config to resume from in {run_dir}"
            others = sorted(d for d in (out / "checkpoints").glob("run-*")
                            if (d / RUN_FILE).is_file() and d != run_dir)
            for other in others:  # a run of this config whose record held degrees
                same = not _record_differences(json.loads((other / RUN_FILE).read_text()),
                                               record)
                if same and (path := latest_checkpoint(other)) is not None:
                    return path
            if others:
                diffs = _record_differences(json.loads((others[-1] / RUN_FILE).read_text()),
                                            record)
                message += (f"; {out / 'checkpoints'} holds runs of other configs, e.g. "
                            f"{others[-1].name} ({'; '.join(diffs)})")
            raise FileNotFoundError(message)
        path = Path(resume)
        if not path.is_file():
            raise FileNotFoundError(f"no checkpoint to resume from: {resume}")
        problem = checkpoint_problem(path)
        if problem is not None:
            raise ValueError(f"cannot resume from {path}: {problem}")
        run_file = path.parent / RUN_FILE
        if not run_file.is_file():
            raise ValueError(f"cannot resume from {path}: no {RUN_FILE} beside it records the "
                             "config it was trained with")
        diffs = _record_differences(json.loads(run_file.read_text()), record)
        if diffs:
            raise ValueError(f"cannot resume from {path}: it was trained with other "
                             f"settings ({'; '.join(diffs)})")
        return path

    def train(
        self,
        out_dir: str | Path,
        resume: str | Path | None = None,
        total_timesteps: int | None = None,
        progress: bool = True,
        init: str | Path | None = None,
        trust_old_format: bool = False,
    ) -> dict[str, Any]:
        """Train (or resume) for ``total_timesteps`` environment steps in all.

        ``resume``: a checkpoint ``.zip`` of a run with this config and SLIP set, or
        ``"latest"`` for the newest usable one in this run's folder
        ``out_dir/checkpoints/run-<hash>`` (:func:`run_directory`). ``init``: the
        directory of a saved ``ppo`` agent (same SLIP parameters, bounds and
        ``net_arch``) whose weights start the training, e.g. a template-trained agent
        fine-tuned here on the robot; the step count starts at 0. With both, ``resume``
        restores the weights and the record of ``init`` kept in the run folder's
        ``init.json`` is checked against ``init``. ``trust_old_format``: accept an
        ``init`` agent of format 1 (see :func:`slip_gym.agents.load`). Returns
        a summary (steps, seconds, last evaluation).
        """
        import time

        import torch

        c = self.config
        torch.set_num_threads(max(1, c.torch_threads))
        out = Path(out_dir)
        total = int(total_timesteps or c.total_timesteps)
        init_agent, init_record = self._init_source(init, trust_old_format)
        record = run_record(self.params, c)
        run_dir = run_directory(out, self.params, c)
        path = None if resume is None else self._resume_path(resume, out, run_dir, record)
        env = self._vec_env(c.n_envs, c.seed)
        eval_env = self._vec_env(1, c.seed + 10_000, local=True) if c.eval_episodes > 0 \
            else None
        model = self._new_model(env, seed=c.seed, tensorboard_log=str(out / "tensorboard"))
        if path is not None:
            run_dir = path.parent
            init_record = self._resume_weights(model, path, init, init_record)
        else:
            self._start_run(model, run_dir, record, init_agent, init_record)
        self.model = model
        remaining = max(0, total - int(model.num_timesteps))
        tracking = self._tracking_callback(max(1, c.eval_freq // c.n_envs))
        callbacks = self._callbacks(tracking, run_dir, eval_env, remaining, progress)
        t0 = time.perf_counter()
        if remaining > 0:
            with warnings.catch_warnings():
                # the evaluation env is one env in this process, the training envs may be
                # worker processes or Ray actors (vec_env subproc, ray): the same env
                warnings.filterwarnings("ignore", message="Training and eval env are not of")
                model.learn(total_timesteps=remaining, callback=callbacks, tb_log_name="ppo",
                            reset_num_timesteps=resume is None)
        seconds = time.perf_counter() - t0
        final = tracking.evaluate_now()
        model.save(run_dir / f"ppo_{int(model.num_timesteps)}_steps.zip")
        env.close()
        if eval_env is not None:
            eval_env.close()
        summary = {
            "env_id": c.env_id,
            "timesteps": int(model.num_timesteps),
            "seconds_this_run": seconds,
            "resumed_from": None if path is None else str(path),
            "init": init_record,
            "final_tracking": final,
            "evaluations": tracking.history,
        }
        if c.on_robot:
            summary["run_config"] = run_config_record(c)
            summary["robot_strides"] = tracking.robot_totals()
        self.info = {"training": summary}
        return summary

    def _init_source(self, init: str | Path | None, trust_old_format: bool = False
                     ) -> tuple[Any, dict[str, Any] | None]:
        """The saved agent to fine-tune from (checked against this config) and its record
        (directory, env, steps, save time); ``(None, None)`` without one."""

        if init is None:
            return None, None
        init_agent = self._check_init(agents.load(init, trust_old_format=trust_old_format),
                                      Path(init))
        training = init_agent.info.get("training", {})
        return init_agent, {"directory": str(Path(init).resolve()),
                            "env_id": init_agent.config.env_id,
                            "timesteps": training.get("timesteps"),
                            "saved_at": agents.read_metadata(init).get("saved_at")}

    def _resume_weights(self, model: Any, path: Path, init: str | Path | None,
                        init_record: dict[str, Any] | None) -> dict[str, Any] | None:
        """Load the checkpoint ``path`` into ``model`` (weights and step counts); returns
        the init record kept beside it, refused when ``init`` names another agent."""
        facts = load_ppo_weights(model, path)
        model.num_timesteps = facts["num_timesteps"]
        model._n_updates = facts["n_updates"]
        record_file = path.parent / INIT_RECORD
        saved = json.loads(record_file.read_text()) if record_file.is_file() else None
        if init_record is not None and (saved or {}).get("directory") != \
                init_record["directory"]:
            raise ValueError(f"--init {init} does not match the run being resumed "
                             f"(its init: {saved})")
        return saved

    def _start_run(self, model: Any, run_dir: Path, record: dict[str, Any], init_agent: Any,
                   init_record: dict[str, Any] | None) -> None:
        """A fresh run folder (an earlier run of this very config gives way) with its
        record; the weights of ``init_agent`` copied into ``model`` when fine-tuning."""
        import torch

        run_dir.mkdir(parents=True, exist_ok=True)
        for old in [*run_dir.glob("ppo_*_steps.zip"), run_dir / "best_model.zip",
                    run_dir / "evaluations.npz", run_dir / INIT_RECORD]:
            old.unlink(missing_ok=True)
        (run_dir / RUN_FILE).write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
        if init_agent is not None:
            model.policy.load_state_dict(init_agent._model().policy.state_dict())
            if self.config.init_log_std is not None:
                with torch.no_grad():
                    model.policy.log_std.fill_(float(self.config.init_log_std))
            (run_dir / INIT_RECORD).write_text(json.dumps(init_record, indent=1) + "\n")

    def _callbacks(self, tracking: Any, run_dir: Path, eval_env: Any, remaining: int,
                   progress: bool) -> Any:
        """Tracking, checkpoints, the progress bar and (with ``eval_env``) SB3's
        ``EvalCallback``; frequencies in environment steps, counted per vector step."""
        from stable_baselines3.common.callbacks import (
            CallbackList,
            CheckpointCallback,
            EvalCallback,
        )


        c = self.config
        per_call = c.n_envs
        callbacks = [
            tracking,
            CheckpointCallback(save_freq=max(1, c.checkpoint_freq // per_call),
                               save_path=str(run_dir), name_prefix="ppo"),
            ProgressCallback(total=remaining, disable=not progress,
                             unit="stride" if c.on_robot else "step",
                             desc=f"{self.kind} seed {c.seed}"),
        ]
        if eval_env is not None:
            callbacks.append(EvalCallback(
                eval_env, n_eval_episodes=c.eval_episodes,
                eval_freq=max(1, c.eval_freq // per_call), best_model_save_path=str(run_dir),
                log_path=str(run_dir), deterministic=True, verbose=0))
        return CallbackList(callbacks)

    # -- persistence --------------------------------------------------------------------

    def _save_payload(self, directory: Path) -> None:
        self._model().save(directory / MODEL_FILE)

    def _load_payload(self, directory: Path) -> None:
        """Rebuild the policy from ``agent.json``'s config and load only its tensors:
        nothing in ``model.zip`` is unpickled (SB3's ``PPO.load`` would unpickle the
        zip's ``data``, running whatever code it names)."""
        from stable_baselines3.common.vec_env import DummyVecEnv

        obs_space, act_space = self._policy_spaces()
        env = DummyVecEnv([lambda: _SpacesEnv(obs_space, act_space)])
        model = self._new_model(env)
        load_ppo_weights(model, directory / MODEL_FILE)
        self.model = model

    # -- policy -------------------------------------------------------------------------

    def _act_planar(self, apex_speed: Any, target_speed: Any, deterministic: bool) -> Any:
        if deterministic:
            return self.touchdown_angle(apex_speed, target_speed)
        v, t = np.broadcast_arrays(as_real_array(apex_speed, "apex_speed"),
                                   as_real_array(target_speed, "target_speed"))
        angle = self._policy_angles(v.ravel(), t.ravel(), deterministic=False)
        angle = nan_where_not_finite(v.ravel(), t.ravel(), angle,
                                     self.speed_max).reshape(v.shape)
        return float(angle) if angle.ndim == 0 else angle

    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        return self._policy_angles(apex_speed, target_speed, deterministic=True)

    def _policy_angles(self, v: np.ndarray, t: np.ndarray, deterministic: bool) -> np.ndarray:
        ok = physical_speeds(v, t, self.speed_max)
        if not ok.all():  # torch's Normal refuses NaN; those answers become NaN after
            v = np.where(ok, v, self.config.speed_min)
            t = np.where(ok, t, self.config.speed_min)
        scaling = PolicyScaling(self.config)
        obs = scaling.observation(np.column_stack([v, t]))
        action, _ = self._model().predict(obs, deterministic=deterministic)
        return scaling.action(action).reshape(-1)

    def _angles_at_energy(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                          energy: np.ndarray) -> np.ndarray:
        return self._angles(apex_speed, target_speed)

    def _act(self, *inputs: Any) -> Any:
        if self.template_kind != "spatial":
            return self._act_planar(*inputs)
        apex_speed, target_speed, target_heading_change, deterministic = inputs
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


PPOAgent, PPO3DAgent, PPOEnergyAgent = template_agents(PPO, PPOConfig, PPO3DConfig, PPOEnergyConfig)


def _first_line(err: BaseException) -> str:
    """The first line of an error's message, without advice to load unsafely."""
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    return "" if "weights_only" in text else text[:300]


def load_ppo_weights(model: Any, path: str | Path) -> dict[str, int]:
    """Load the tensors of an SB3 PPO zip (policy and optimizer state) into ``model``.

    Only the ``.pth`` members are read, with ``torch.load(weights_only=True)``; the
    pickled entries of ``data`` are never deserialised (of it, only the plain JSON
    step counts are read). Returns ``num_timesteps`` and ``n_updates``. A file that is
    not such a zip, one with a member larger than its bound (:func:`checkpoint_problem`;
    a ``.pth`` member: :func:`_tensor_bytes_limit` of ``model``), one whose ``.pth``
    members hold anything but tensors, or whose tensors do not fit ``model``, raises
    ``ValueError`` naming it.
    """
    import pickle
    import zipfile

    from stable_baselines3.common.save_util import load_from_zip_file

    problem = checkpoint_problem(path, _tensor_bytes_limit(model))
    if problem is not None:
        raise ValueError(f"{path}: not a usable PPO file: {problem}")
    try:
        _, params, _ = load_from_zip_file(path, load_data=False, device="cpu")
    except pickle.UnpicklingError:
        # torch's refusal: an object that is not a tensor (its advice to unpickle it is
        # not passed on)
        raise ValueError(f"{path}: its .pth members hold objects other than tensors; "
                         f"refused (nothing in the file is unpickled)") from None
    except (RuntimeError, ValueError, KeyError, TypeError, EOFError, OSError) as err:
        raise ValueError(f"{path}: its .pth members are not readable tensors "
                         f"({type(err).__name__}: {_first_line(err)})") from None
    try:
        model.set_parameters(params, exact_match=True, device="cpu")
    except (RuntimeError, ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{path}: its tensors do not fit the network of the agent's config "
                         f"({type(err).__name__}: {_first_line(err)})") from None
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (ValueError, OSError, zipfile.BadZipFile, RecursionError) as err:
        raise ValueError(f"{path}: its data entry is not JSON ({err})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: its data entry is not a JSON object")
    counts = {"num_timesteps": data.get("num_timesteps", 0), "n_updates": data.get("_n_updates", 0)}
    for key, value in counts.items():
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"{path}: {key} must be an int >= 0, got {value!r}")
    return counts
