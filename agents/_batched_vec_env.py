"""A stable-baselines3 ``VecEnv`` over the batched ``SlipReturnMap-v0`` vector env.

``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`` in ``SAME_STEP``
autoreset mode steps all sub-environments in one call of the compiled return map; this
adapter gives it SB3's interface (``terminal_observation`` and
``TimeLimit.truncated`` in each info, Monitor's ``episode`` record at an episode's end)
and the ``ppo`` agent's fixed affine scaling of :class:`~slip_gym.agents.ppo.PolicyScaling`.
Sub-environment ``i`` is seeded ``seed + i``, as ``make_vec_env`` seeds a
``DummyVecEnv``, so both give the same transitions.
"""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

__all__ = ["BatchedVecEnv"]


def _per_env(info: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Gymnasium's vector info (arrays and ``_key`` masks) as one dict per env."""
    keys = [k for k in info if not k.startswith("_") and k not in ("final_obs", "final_info")]
    columns = [info[k].tolist() for k in keys]
    masks = [info[f"_{k}"] for k in keys]
    if all(m.all() for m in masks):
        return [dict(zip(keys, row, strict=True)) for row in zip(*columns, strict=True)]
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, column, mask in zip(keys, columns, masks, strict=True):
        for i in np.flatnonzero(mask).tolist():
            out[i][key] = column[i]
    return out


class BatchedVecEnv(VecEnv):
    """SB3 view of ``n_envs`` batched template environments (see the module docstring).

    ``obs_mid``, ``obs_half``: the observation map ``(obs - mid) / half``; ``angle_lo``,
    ``angle_span``: the action map ``angle = lo + (a + 1) / 2 span`` for ``a`` clipped
    to [-1, 1]; ``kwargs``: the environment's."""

    def __init__(self, env_id: str, n_envs: int, obs_mid: float, obs_half: float,
                 angle_lo: float, angle_span: float, **kwargs: Any) -> None:
        from gymnasium.vector import AutoresetMode

        self.vec = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                                autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
        self._mid, self._half = obs_mid, obs_half
        self._lo, self._span = angle_lo, angle_span
        v_max = self.vec.unwrapped.slip_params.max_apex_speed
        lim = np.float32((v_max - obs_mid) / obs_half + 1.0)
        super().__init__(n_envs, spaces.Box(-lim, lim, shape=(2,), dtype=np.float32),
                         spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32))
        self._seed: int | None = None
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(n_envs)
        self._lengths = np.zeros(n_envs, np.int64)
        self._t0 = time.time()

    def _obs(self, obs: np.ndarray) -> np.ndarray:
        return ((obs - self._mid) / self._half).astype(np.float32)

    def reset(self) -> np.ndarray:
        obs, _ = self.vec.reset(seed=self._seed)
        self._seed = None
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return self._obs(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        a = np.clip(self._actions[:, 0], -1.0, 1.0)
        angle = self._lo + 0.5 * (a + 1.0) * self._span
        obs, rewards, terminated, truncated, info = self.vec.step(angle[:, None])
        done = terminated | truncated
        self._returns += rewards
        self._lengths += 1
        infos = _per_env(info, self.num_envs)
        if done.any():
            finals = _per_env(info["final_info"], self.num_envs)
            for i in np.flatnonzero(done).tolist():
                final = finals[i]
                final["terminal_observation"] = self._obs(info["final_obs"][i])
                final["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                final["episode"] = {"r": float(self._returns[i]), "l": int(self._lengths[i]),
                                    "t": round(time.time() - self._t0, 6)}
                infos[i] = final
                self._returns[i] = 0.0
                self._lengths[i] = 0
        return self._obs(obs), rewards.astype(np.float32), done, infos

    def seed(self, seed: int | None = None) -> list[int | None]:
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def close(self) -> None:
        self.vec.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.vec.unwrapped, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError("the batched env's sub-environments have no attributes to set")

    def env_method(self, method_name: str, *args: Any, indices: Any = None,
                   **kwargs: Any) -> list[Any]:
        raise AttributeError(f"the batched env has no per-env method {method_name!r}")

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        from stable_baselines3.common.monitor import Monitor

        # Monitor's episode record is in the infos, as if each env were wrapped in it
        return [wrapper_class is Monitor] * len(self._indices(indices))

    def _indices(self, indices: Any) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)
