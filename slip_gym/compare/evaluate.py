"""Evaluation jobs: one trained agent, one evaluation seed, one variant, every episode
of the config.

A job runs in a worker process (or a Ray task), loads the agent from its artifact
directory, drives the environment through ``gymnasium.make`` with the shared target
schedules and returns per-stride records as numpy arrays.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from slip_gym import agents
from slip_gym.compare.config import CompareConfig, VariantSpec
from slip_gym.config import load_energy_policy, load_slip_config

__all__ = ["EvalJob", "commanded_path", "episode_plan", "make_env", "measure_latency",
           "run_eval_job"]


@dataclass(frozen=True)
class EvalJob:
    agent_name: str
    agent_dir: str
    variant: VariantSpec
    seed_index: int
    config: CompareConfig
    train_seed: int = 0


def episode_plan(config: CompareConfig, seed_index: int,
                 episode: int) -> tuple[float, list[Any]]:
    """(start apex speed, per-stride targets) of episode ``episode`` of evaluation seed
    ``seed_index``: the same for every agent and training seed; each evaluation seed
    draws its own list.

    Targets are speeds [m/s], or on the steering env (speed [m/s], heading change per
    stride [rad]) pairs."""
    rng = np.random.default_rng([config.seed_base + seed_index, episode])
    v0 = float(rng.uniform(*config.start_speed_range))
    n_targets = math.ceil(config.strides / config.target_hold)
    targets = rng.uniform(*config.target_band, size=n_targets)
    speeds = np.repeat(targets, config.target_hold)[: config.strides]
    if not config.steering:
        return v0, [float(t) for t in speeds]
    turns = np.radians(rng.uniform(*config.target_heading_band_deg, size=n_targets))
    turns = np.repeat(turns, config.target_hold)[: config.strides]
    return v0, [(float(v), float(d)) for v, d in zip(speeds, turns, strict=True)]


def make_env(config: CompareConfig, variant: VariantSpec) -> gym.Env:
    """The comparison's env under ``variant`` (``gymnasium.make`` of its ``env_id``)."""
    kwargs = dict(config.env_kwargs)
    base = load_slip_config(config.params)
    env_params = variant.apply(base.params)
    # a set with an energy policy is passed by name where the variant keeps its
    # parameters: the policy is the set's, not that of another set of the same parameters
    named = env_params == base.params and load_energy_policy(config.params) is not None
    kwargs.setdefault("params", config.params if named else env_params)
    template_env = config.env_id.split("/")[-1].startswith("SlipReturnMap")
    if "angle_min" not in kwargs and template_env and (
            config.steering or config.env_id.endswith("SlipReturnMap-v0")):
        kwargs["angle_min"], kwargs["angle_max"] = base.angle_min, base.angle_max
    if config.steering and template_env:
        kwargs.setdefault("azimuth_max", base.azimuth_max)
    return gym.make(config.env_id, max_episode_steps=config.strides, **kwargs)


def commanded_path(config: CompareConfig, seed_index: int = 0, episode: int = 0) -> np.ndarray:
    """The path a steering episode's targets command: the apex positions [m], ``(n + 1,
    2)`` from the origin, of the strides the exact spatial inverse (``deadbeat_3d`` on the
    comparison's nominal template, ``SlipReturnMap3D-v0`` of its SLIP set where the
    comparison runs a robot) runs through episode ``episode`` of evaluation seed
    ``seed_index`` (:func:`episode_plan`): every reachable target met to the inverse's
    precision. Ends at a failed stride (a ``ValueError`` on a comparison that does not
    steer)."""
    if not config.steering:
        raise ValueError(f"commanded_path: the comparison {config.name!r} on "
                         f"{config.env_id} does not steer (no heading targets)")
    v0, targets = episode_plan(config, seed_index, episode)
    if config.env_id.split("/")[-1].startswith("SlipReturnMap3D"):
        env = make_env(config, VariantSpec("nominal"))
    else:  # a robot: the path the template runs through the targets
        template = dataclasses.replace(config, env_id="slip_gym/SlipReturnMap3D-v0",
                                       env_kwargs={})
        env = make_env(template, VariantSpec("nominal"))
    try:
        agent = agents.make("deadbeat", env=env)  # the spatial one on the steering env
        obs, info = env.reset(seed=config.seed_base + seed_index,
                              options={"apex_speed": v0, "target_schedule": targets})
        path = [np.asarray(info["apex_position"], dtype=float)]
        for _ in targets:
            action, _ = agent.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            if info["status"] != "ok":
                break
            path.append(np.asarray(info["apex_position"], dtype=float))
            if terminated or truncated:
                break
    finally:
        env.close()
    return np.array(path)


def run_eval_job(job: EvalJob) -> dict[str, np.ndarray]:
    """Run every episode of one (agent, variant, seed); per-stride records (on a robot,
    with ``slip_prediction``: the template's next apex speed for the stride's apex speed
    and action, NaN where the template fails)."""
    cfg = job.config
    agent = agents.load(job.agent_dir, trust_old_format=cfg.trust_old_format)
    env = make_env(cfg, job.variant)
    noise_rng = np.random.default_rng([cfg.seed_base + job.seed_index, 7919])
    steering = cfg.steering
    names = ["episode", "stride", "apex_speed", "target_speed", "next_apex_speed", "angle",
             "status", "tracking_error"]
    if steering:
        names += ["target_heading_change", "heading_change", "azimuth", "heading",
                  "x", "y", "speed_error", "heading_error"]
    if cfg.on_robot:
        names.append("slip_prediction")  # the template's next apex speed for the same action
    cols: dict[str, list] = {k: [] for k in names}
    for episode in range(cfg.episodes):
        v0, schedule = episode_plan(cfg, job.seed_index, episode)
        obs, _ = env.reset(
            seed=cfg.seed_base + 100_003 * job.seed_index + episode,
            options={"apex_speed": v0, "target_schedule": schedule},
        )
        for stride in range(cfg.strides):
            seen = np.array(obs, dtype=np.float32)
            if job.variant.obs_noise_std > 0:
                seen[0] += np.float32(noise_rng.normal(0.0, job.variant.obs_noise_std))
                # a noisy speed stays a speed (the agents answer NaN to a negative one)
                seen = np.clip(seen, env.observation_space.low, env.observation_space.high)
            action, _ = agent.predict(seen, deterministic=True)
            obs_next, _, terminated, truncated, info = env.step(action)
            cols["episode"].append(episode)
            cols["stride"].append(stride)
            cols["apex_speed"].append(float(obs[0]))
            cols["target_speed"].append(float(info["target_speed"]))
            cols["next_apex_speed"].append(float(info["next_apex_speed"]))
            cols["angle"].append(float(info["touchdown_angle"]))
            cols["status"].append(str(info["status"]))
            ok = info["status"] == "ok"
            if steering:
                # the steering error: the velocity-vector distance relative to the target
                cols["tracking_error"].append(
                    float(info["velocity_error"]) / info["target_speed"] if ok else math.nan)
                cols["target_heading_change"].append(float(info["target_heading_change"]))
                cols["heading_change"].append(float(info["heading_change"]))
                cols["azimuth"].append(float(info["azimuth"]))
                cols["heading"].append(float(info["heading"]))
                cols["x"].append(float(info["apex_position"][0]))
                cols["y"].append(float(info["apex_position"][1]))
                cols["speed_error"].append(
                    abs(float(info["speed_error"])) / info["target_speed"] if ok else math.nan)
                cols["heading_error"].append(abs(float(info["heading_error"])) if ok
                                             else math.nan)
            else:
                cols["tracking_error"].append(float(info["tracking_error"]) if ok else math.nan)
            if cfg.on_robot:
                cols["slip_prediction"].append(float(info["slip_prediction"]))
            obs = obs_next
            if terminated or truncated:
                break
    env.close()
    out = {k: np.asarray(v) for k, v in cols.items()}
    out["status"] = out["status"].astype("U16")
    return out


def measure_latency(agent: Any, config: CompareConfig, n: int | None = None) -> np.ndarray:
    """Seconds per single ``touchdown_angle(float, float)`` query (steering agents:
    ``touchdown_action(float, float, float)``), ``n`` queries over observations drawn
    from the target bands."""
    n = n or config.latency_queries
    rng = np.random.default_rng(12345)
    v = rng.uniform(*config.target_band, n).tolist()
    t = rng.uniform(*config.target_band, n).tolist()
    if config.steering:
        d = np.radians(rng.uniform(*config.target_heading_band_deg, n)).tolist()
        queries = [(a, b, c) for a, b, c in zip(v, t, d, strict=True)]
        fn = agent.touchdown_action
    else:
        queries = [(a, b) for a, b in zip(v, t, strict=True)]
        fn = agent.touchdown_angle
    for q in queries[:50]:  # warm up caches and JITs
        fn(*q)
    out = np.empty(n)
    clock = time.perf_counter
    for i, q in enumerate(queries):
        t0 = clock()
        fn(*q)
        out[i] = clock() - t0
    return out
