"""``SlipReturnMap-v0`` as a batched Gymnasium ``VectorEnv``: N strides per call of the
compiled return map.

``gymnasium.make_vec("slip_gym/SlipReturnMap-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` builds it. Sub-environment ``i`` behaves
exactly as ``gymnasium.make("slip_gym/SlipReturnMap-v0")`` does inside
``SyncVectorEnv``: the same dynamics, reward terms, target draws (its own
``np_random``, seeded ``seed + i`` by ``reset(seed=seed)``), ``TimeLimit`` truncation
at ``max_episode_steps`` and ``info`` keys with their ``_key`` masks. The failure
penalty counts the strides a failure forfeits against that same ``max_episode_steps``
(:func:`~slip_gym.envs.stride_task.forfeited_strides`; without a limit, the single env's
default horizon), and bad arguments, seeds, options and actions raise the
``TypeError``/``ValueError`` naming them that the single env raises. Autoreset
follows Gymnasium's default ``NEXT_STEP`` mode: the step after an episode ends resets
that sub-environment (reward 0, not terminated, not truncated, the reset's ``info``);
``SAME_STEP`` resets at once and puts the last observation and info in
``info["final_obs"]`` and ``info["final_info"]``.

Per step the successful strides, rewards and observations are numpy operations over
all N; only target draws (every ``target_hold_strides`` strides, from each
sub-environment's generator) and resets touch one sub-environment at a time.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numba as nb
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from slip_gym.envs.slip_return_map_v0 import (
    SlipReturnMapEnv,
    band_interval,
    draw_start,
    draw_target,
    target_schedule_arg,
)
from slip_gym.envs.stride_task import (
    check_max_episode_steps,
    check_options,
    check_seed,
    int_arg,
    number_arg,
)
from slip_gym.slip import dynamics as _dyn
from slip_gym.slip.status import STATUS_NAMES

__all__ = ["SlipReturnMapVectorEnv"]

_STEP_FLOAT_KEYS = ("next_apex_speed", "target_speed", "next_target_speed", "touchdown_angle",
                    "apex_height", "tracking_error", "reward_tracking", "reward_failure")
_RESET_KEYS = ("apex_speed", "target_speed", "apex_height")
_RESET_OPTIONS = frozenset({"apex_speed", "target_schedule", "reset_mask"})


_STATUS_OBJECTS = np.array(STATUS_NAMES, dtype=object)

@nb.njit(cache=True)
def _step_kernel(speed, target, strides, all_within, live, angle, penalty, tol, horizon,
                 two, m, k, l0, g, E, out_v, out_code, out_ok, out_error, out_tracking,
                 out_failure, out_height):
    """One stride of every live sub-environment: the return map, the reward terms of
    :class:`SlipReturnMapEnv.step` and the apex height; ``speed``, ``strides`` and
    ``all_within`` are updated in place. A failure costs ``penalty * max(1, horizon -
    strides)`` (:func:`~slip_gym.envs.stride_task.forfeited_strides`).

    ``two`` is 2.0, passed at run time so that ``v ** two`` stays libm's ``pow``, which
    Python's float ``**`` in the single env calls (a constant 2 compiles to ``v * v``,
    which differs in the last bit for about 0.1 % of speeds)."""
    nan = math.nan
    no_record = np.empty((0, 5))
    for i in range(speed.shape[0]):
        out_ok[i] = False
        out_height[i] = nan
        if not live[i]:
            out_v[i] = 0.0
            out_code[i] = 0
            out_error[i] = nan
            out_tracking[i] = 0.0
            out_failure[i] = 0.0
            continue
        status, x, y, vx, vy, _ = _dyn._touchdown(speed[i], angle[i], m, k, l0, g, E)
        if status == _dyn.OK:
            status, x, y, vx, vy, _, _ = _dyn._stance(x, y, vx, vy, m, k, l0, g, no_record,
                                                      0.0)
        out_code[i] = status
        if status == _dyn.OK:
            out_v[i] = vx
            err = abs(vx - target[i]) / target[i]
            out_ok[i] = True
            out_error[i] = err
            out_tracking[i] = -err
            out_failure[i] = 0.0
            speed[i] = vx
            out_height[i] = (E - 0.5 * m * vx**two) / (m * g)
        else:
            out_v[i] = nan
            out_error[i] = nan
            out_tracking[i] = 0.0
            out_failure[i] = -penalty * max(1, horizon - strides[i])
        strides[i] += 1
        all_within[i] = all_within[i] and out_error[i] <= tol


def _masked(values: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, Any]:
    """Gymnasium's vector ``info`` of the sub-environments in ``mask``: each key's array
    (0, False or None elsewhere) and its ``_key`` mask; keys none of them has are left
    out."""
    out: dict[str, Any] = {}
    if not mask.any():
        return out
    every = bool(mask.all())
    for key, value in values.items():
        if every:
            out[key] = value.copy()
        else:
            out[key] = np.where(mask, value, None if value.dtype == object else 0).astype(
                value.dtype)
        out[f"_{key}"] = mask.copy()
    return out


def _merge(info: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """``info`` with ``extra``'s keys added where ``extra``'s masks are set."""
    out = dict(info)
    for key, value in extra.items():
        if key.startswith("_"):
            continue
        m = extra[f"_{key}"]
        if key in out:
            out[key] = np.where(m, value, out[key])
            out[f"_{key}"] = out[f"_{key}"] | m
        else:
            out[key], out[f"_{key}"] = value, m.copy()
    return out


class SlipReturnMapVectorEnv(VectorEnv):
    """N ``SlipReturnMap-v0`` sub-environments stepped together (module docstring).

    Args:
        num_envs: N.
        max_episode_steps: strides after which a sub-environment is truncated
            (``None``: never), as ``gymnasium.make``'s ``TimeLimit``; also the horizon
            of the failure penalty (``None``: the single env's default).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default) or ``SAME_STEP``.
        **kwargs: :class:`SlipReturnMapEnv`'s (``params``, bounds, band, hold,
            penalty, ...), the same for every sub-environment; no rendering.
    """

    metadata: ClassVar[dict[str, Any]] = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1,
                 max_episode_steps: int | None = SlipReturnMapEnv.DEFAULT_HORIZON,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **kwargs: Any) -> None:
        num_envs = int_arg("num_envs", num_envs, 1)
        max_episode_steps = check_max_episode_steps(max_episode_steps)
        if kwargs.get("render_mode") is not None:
            raise ValueError("the vector env does not render; use gymnasium.make for videos")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be next_step or same_step, got "
                             f"{autoreset_mode!r:.80}") from None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be next_step or same_step, got {mode}")
        self.metadata = {"autoreset_mode": mode}
        self.autoreset_mode = mode
        # one single env holds the validated config, spaces and helpers; its state is unused
        self._env = SlipReturnMapEnv(**kwargs)
        e = self._env
        e.set_time_limit(max_episode_steps)  # the limit this env truncates at counts
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.slip_params = e.slip_params
        self.single_observation_space = e.observation_space
        self.single_action_space = e.action_space
        self.observation_space = batch_space(e.observation_space, num_envs)
        self.action_space = batch_space(e.action_space, num_envs)
        self.render_mode = None
        self._args = e._args
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._speed = np.full(num_envs, np.nan)
        self._target = np.full(num_envs, np.nan)
        self._strides = np.zeros(num_envs, np.int64)
        self._all_within = np.ones(num_envs, bool)
        self._scheduled = np.zeros(num_envs, bool)
        self._schedule = np.zeros(1)
        self._autoreset = np.zeros(num_envs, bool)
        self._out_v = np.empty(num_envs)
        self._out_status = np.empty(num_envs, np.int64)

    @property
    def np_random_generators(self) -> list[np.random.Generator | None]:
        """Each sub-environment's generator (what ``env.np_random`` is in a single env)."""
        return self._rngs

    # -- resets ---------------------------------------------------------------------------

    def _reset_one(self, i: int, seed: int | None, options: dict[str, Any]) -> None:
        """Sub-environment ``i`` as :meth:`SlipReturnMapEnv.reset` does it."""
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random(seed)
        rng = self._rngs[i]
        e = self._env
        interval = None
        if "apex_speed" in options:
            v0 = float(options["apex_speed"])
        else:
            v0, interval = draw_start(rng, (e.config.speed_min, e.config.speed_max),
                                      e._target_interval)
        self._speed[i] = v0
        self._strides[i] = 0
        self._all_within[i] = True
        self._scheduled[i] = "target_schedule" in options
        if self._scheduled[i]:
            self._target[i] = self._schedule[0]
        else:
            self._target[i] = draw_target(rng, interval or e._target_interval(v0))

    def _check_options(self, options: dict[str, Any]) -> dict[str, Any]:
        """The reset options as the single env checks them (``apex_speed`` as a float)."""
        v_max = self.slip_params.max_apex_speed
        if "apex_speed" in options:
            v0 = number_arg("options['apex_speed']", options["apex_speed"])
            if not 0.0 <= v0 <= v_max:
                raise ValueError(f"options['apex_speed'] must be in [0, {v_max:.6g}], got "
                                 f"{v0!r}")
            options = {**options, "apex_speed": v0}
        if "target_schedule" in options:
            self._schedule = np.asarray(target_schedule_arg(options["target_schedule"], v_max))
        return options

    def _apex_heights(self, speeds: np.ndarray) -> list[float]:
        # per float, as the single env computes it: Python's v**2 (libm pow) differs from
        # numpy's v*v in the last bit for about 0.1 % of speeds
        height = self.slip_params.apex_height
        return [height(v) for v in speeds.tolist()]

    def _reset_info(self, mask: np.ndarray) -> dict[str, Any]:
        v = self._speed
        info: dict[str, Any] = {}
        heights = np.zeros(self.num_envs)
        heights[mask] = self._apex_heights(v[mask])
        values = {"apex_speed": v, "target_speed": self._target, "apex_height": heights}
        for key in _RESET_KEYS:
            info[key] = np.where(mask, values[key], 0.0)
            info[f"_{key}"] = mask.copy()
        return info

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-environment (or those of ``options["reset_mask"]``); ``seed``:
        ``None``, an int (``seed + i`` for sub-environment ``i``) or one per env."""
        options = check_options(options, _RESET_OPTIONS)
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, bool)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_
                  and mask.shape == (self.num_envs,) and mask.any()):
            raise ValueError(f"options['reset_mask'] must be a bool array of shape "
                             f"({self.num_envs},) with a True, got {mask!r}")
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            check_seed(seed)
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            if isinstance(seed, str | bytes | dict) or not hasattr(seed, "__len__"):
                raise TypeError(f"seed must be None, an int >= 0 or one per env, got "
                                f"{seed!r:.80}")
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for num_envs={self.num_envs}")
            for s in seeds:
                check_seed(s)
        options = self._check_options(options)
        for i in np.flatnonzero(mask):
            self._reset_one(int(i), seeds[i], options)
        self._autoreset[mask] = False
        return self._obs(), self._reset_info(mask)

    # -- steps ----------------------------------------------------------------------------

    def _obs(self) -> np.ndarray:
        return np.stack([self._speed, self._target], axis=1).astype(np.float32)

    def _angles(self, actions: Any) -> tuple[np.ndarray, np.ndarray]:
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            raise TypeError(f"actions must be {self.num_envs} touchdown angles [rad], got "
                            f"{actions!r:.80}") from None
        if a.shape not in ((self.num_envs, 1), (self.num_envs,)):
            raise ValueError(f"actions must have shape ({self.num_envs}, 1), got {a.shape}")
        a = a.reshape(self.num_envs)
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"touchdown angle of env {i} must be finite, got {a[i]!r}")
        lo, hi = self._env._angle_lo, self._env._angle_hi
        return np.clip(a, lo, hi), (a < lo) | (a > hi)

    def _new_targets(self, idx: np.ndarray) -> None:
        """Targets after a successful stride of the sub-environments ``idx``."""
        sched = idx[self._scheduled[idx]]
        if sched.size:
            pos = np.minimum(self._strides[sched], self._schedule.size - 1)
            self._target[sched] = self._schedule[pos]
        free = idx[~self._scheduled[idx]]
        e = self._env
        due = free[self._strides[free] % e.target_hold_strides == 0]
        if not due.size:
            return
        speeds = self._speed[due]
        lo, hi = np.empty(due.size), np.empty(due.size)
        _dyn.reachable_range_batch(speeds, e._angle_lo, e._angle_hi, e.reachable_samples,
                                   *self._args, lo, hi)
        band = e.target_band
        for i, v, a, b in zip(due.tolist(), speeds.tolist(), lo.tolist(), hi.tolist(),
                              strict=True):
            self._target[i] = draw_target(self._rngs[i], band_interval(v, a, b, band))

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        if self._rngs[0] is None:
            raise RuntimeError("call reset() before step()")
        angle, clipped = self._angles(actions)
        n = self.num_envs
        resetting = self._autoreset.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP \
            else np.zeros(n, bool)
        live = ~resetting
        target = self._target.copy()
        v_next, codes, ok = np.empty(n), np.empty(n, np.int64), np.empty(n, bool)
        error, reward_tracking, reward_failure, apex_height = (np.empty(n) for _ in range(4))
        _step_kernel(self._speed, target, self._strides, self._all_within, live, angle,
                     self._env.failure_penalty, self._env.success_tolerance,
                     self._env.episode_horizon,
                     2.0, *self._args, v_next, codes, ok, error, reward_tracking, reward_failure,
                     apex_height)
        self._new_targets(np.flatnonzero(ok))
        terminated = live & ~ok
        truncated = live & (self._strides >= self.max_episode_steps) \
            if self.max_episode_steps is not None else np.zeros(n, bool)
        rewards = reward_tracking + reward_failure

        step_values = {"next_apex_speed": v_next, "target_speed": target,
                       "next_target_speed": self._target.copy(), "touchdown_angle": angle,
                       "apex_height": apex_height, "tracking_error": error,
                       "reward_tracking": reward_tracking, "reward_failure": reward_failure}
        step_info: dict[str, Any] = {k: step_values[k] for k in _STEP_FLOAT_KEYS}
        step_info["status"] = _STATUS_OBJECTS[codes]
        step_info["action_clipped"] = clipped
        step_info["is_success"] = self._all_within.copy()
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            info = _masked(step_info, live)
            ended = resetting
        else:
            info = _masked(step_info, live & ~done)
            ended = done
            if done.any():
                last = self._obs()
                final_obs = np.full(n, None, dtype=object)
                for i in np.flatnonzero(done).tolist():
                    final_obs[i] = last[i]
                info["final_obs"], info["_final_obs"] = final_obs, done.copy()
                info["final_info"], info["_final_info"] = _masked(step_info, done), done.copy()
        if ended.any():
            for i in np.flatnonzero(ended).tolist():
                self._reset_one(i, None, {})
            info = _merge(info, self._reset_info(ended))
        obs = self._obs()
        self._autoreset = done if self.autoreset_mode == AutoresetMode.NEXT_STEP \
            else np.zeros(n, bool)
        return obs, rewards, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        self._env.close()
