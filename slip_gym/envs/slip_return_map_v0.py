"""``slip_gym/SlipReturnMap-v0``: the SLIP apex return map as a stride-level task.

One step is one stride, apex to apex. The agent sees ``[apex_speed, target_speed]``
(m/s) at a flight apex and answers ``[touchdown_angle]`` (rad, from the horizontal, in
the running direction); the exact return map gives the next apex speed.

Reward (terms in ``info``)::

    reward          = reward_tracking + reward_failure
    reward_tracking = -|v_next - v_target| / v_target          (0 on a failed stride)
    reward_failure  = -failure_penalty * n_left                (0 on a successful stride)

where ``n_left`` is the number of strides the failure forfeits, this one included
(``H - strides_before``, at least 1, with ``H`` the episode horizon: the ``TimeLimit``
that :class:`~slip_gym.envs.stride_task.EpisodeHorizon` hands down, else the
constructor's ``max_episode_steps``, else 200, the registered limit; see
:mod:`slip_gym.envs.stride_task`), so that ending an episode early never pays: each
forfeited stride costs ``failure_penalty`` (default 1.0, a 100 % tracking error), so
``gym.make(..., max_episode_steps=H)`` counts against ``H``. The vector env counts
against its own ``max_episode_steps``.
A failed stride terminates the episode with ``info["status"]`` naming the failure.

Target schedule: at reset and every ``target_hold_strides`` strides, the next target is
drawn uniformly from the speeds the current apex can reach with an angle in the action
bounds, intersected with ``target_band`` (when the two do not overlap, the reachable
speed nearest the band). ``reset(options={"target_schedule": [...]})`` replaces it with
given targets, one per stride (the last one held), as used for comparing agents on one
schedule.

``info["is_success"]`` after every stride: whether every stride of the episode so far
succeeded and ended within ``success_tolerance`` (default 0.02, a 2 % tracking error)
of its target; read at an episode's end (as stable-baselines3's ``EvalCallback``
does), it says whether the whole episode tracked its targets.

The action box is the touchdown angle in radians (62-74 degrees for ``human``), not
``[-1, 1]``: for a generic RL algorithm, wrap the env in
``gymnasium.wrappers.RescaleAction(env, -1.0, 1.0)``.

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` gives
:class:`~slip_gym.envs.slip_return_map_v0_vector.SlipReturnMapVectorEnv`, which steps
all N strides in one call of the batched return map.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from slip_gym.envs.stride_task import (
    EpisodeHorizonMixin,
    action_angle,
    check_options,
    check_seed,
    check_task_options,
    number_arg,
    task_config,
)
from slip_gym.slip import dynamics as _dyn
from slip_gym.slip.analysis import stride_period
from slip_gym.slip.params import SlipParams
from slip_gym.slip.status import STATUS_NAMES

__all__ = ["SlipReturnMapEnv", "band_interval", "draw_start", "draw_target", "target_interval",
           "target_schedule_arg"]

_RESET_OPTIONS = frozenset({"apex_speed", "target_schedule"})


def target_interval(
    speed: float, angle_lo: float, angle_hi: float, samples: int, args: tuple[float, ...],
    band: tuple[float, float],
) -> tuple[float, float, bool]:
    """(low, high, overlaps): the speeds reachable from ``speed`` with ``samples`` angles
    in ``[angle_lo, angle_hi]``, within ``band``; when they miss the band, the reachable
    speed nearest to it (twice)."""
    lo, hi = _dyn.reachable_range(speed, angle_lo, angle_hi, samples, *args)
    return band_interval(speed, lo, hi, band)


def band_interval(speed: float, lo: float, hi: float,
                  band: tuple[float, float]) -> tuple[float, float, bool]:
    """:func:`target_interval` from the reachable range ``(lo, hi)`` (NaN: none)."""
    band_lo, band_hi = band
    if math.isnan(lo):
        nearest = min(max(speed, band_lo), band_hi)
        return nearest, nearest, False
    a, b = max(lo, band_lo), min(hi, band_hi)
    if a > b:
        nearest = hi if hi < band_lo else lo
        return nearest, nearest, False
    return a, b, True


def draw_start(rng: np.random.Generator, speed_range: tuple[float, float],
               interval_of: Any) -> tuple[float, tuple[float, float, bool]]:
    """A start apex speed drawn uniformly in ``speed_range`` among those from which the
    target band is reachable (at most 100 tries), and its target interval."""
    for _ in range(100):
        v0 = float(rng.uniform(*speed_range))
        interval = interval_of(v0)
        if interval[2]:
            break
    return v0, interval


def draw_target(rng: np.random.Generator, interval: tuple[float, float, bool]) -> float:
    """A target drawn uniformly in ``interval`` (no draw when it is one point)."""
    a, b, _ = interval
    return float(a) if a == b else float(rng.uniform(a, b))


def target_schedule_arg(schedule: Any, v_max: float) -> list[float]:
    """``options['target_schedule']``: a non-empty sequence of speeds in (0, v_max]."""
    name = "options['target_schedule']"
    if isinstance(schedule, str | bytes | dict):
        raise TypeError(f"{name} must be a sequence of speeds, got {schedule!r:.80}")
    try:
        array = np.atleast_1d(np.asarray(schedule, dtype=np.float64))
    except (TypeError, ValueError, OverflowError):
        raise TypeError(f"{name} must be a sequence of speeds, got {schedule!r:.80}") from None
    values = [float(t) for t in array.reshape(-1)]
    if array.ndim != 1 or not values or not all(
            math.isfinite(t) and 0.0 < t <= v_max for t in values):
        raise ValueError(f"{name} must be non-empty speeds in (0, {v_max:.6g}], got "
                         f"{schedule!r:.80}")
    return values


class SlipReturnMapEnv(EpisodeHorizonMixin, gym.Env):
    """SLIP return-map environment (see the module docstring for reward and schedule).

    Args:
        params: a :class:`SlipParams`, or the name (or YAML path) of a set in
            ``configs/slip/`` whose bounds then give the defaults below.
        angle_min, angle_max: action bounds [rad]. Default: the named config's, or
            62 and 74 degrees for a bare ``SlipParams``.
        speed_range: (low, high) apex speeds [m/s] a reset starts from. Default: the
            config's ``target_min``/``target_max`` (3.1 and 5.1 m/s for ``human``: the
            speeds some angle can hold), or 0.45 and 0.78 of ``params.max_apex_speed``
            for a bare ``SlipParams``.
        target_band: (low, high) [m/s] the drawn targets must lie in; default
            ``speed_range``.
        target_hold_strides: K, strides each drawn target is held for.
        failure_penalty: cost of each stride forfeited by a failure.
        reachable_samples: angles sampled to find the reachable speeds.
        success_tolerance: the relative tracking error every stride of a successful
            episode stays within (``info["is_success"]``).
        render_mode: ``None`` or ``"rgb_array"`` (draws the last stride). One frame per
            stride, so ``metadata["render_fps"]`` is this instance's strides per second:
            ``1 / T`` with ``T`` the apex-to-apex time of the stride that holds the
            middle of ``speed_range`` (:func:`~slip_gym.slip.analysis.stride_period`),
            and ``RecordVideo`` plays in simulated time.
        max_episode_steps: the episode horizon of the failure penalty when no
            ``TimeLimit`` is around the env (``gym.make`` applies one and that one counts).

    Observation ``Box([0, 0], [v_max, v_max])`` float32 with ``v_max =
    params.max_apex_speed`` (the apex on the ground). After a failed stride the
    observation repeats the last apex speed (the next one does not exist).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 2}
    DEFAULT_HORIZON = 200

    def __init__(
        self,
        params: SlipParams | str = "human",
        angle_min: float | None = None,
        angle_max: float | None = None,
        speed_range: tuple[float, float] | None = None,
        target_band: tuple[float, float] | None = None,
        target_hold_strides: int = 5,
        failure_penalty: float = 1.0,
        reachable_samples: int = 9,
        success_tolerance: float = 0.02,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        self._init_episode_horizon(max_episode_steps)
        cfg = task_config(params, angle_min, angle_max, speed_range)
        band = check_task_options(cfg, render_mode, self.metadata["render_modes"],
                                  target_hold_strides, failure_penalty, reachable_samples,
                                  2, target_band, success_tolerance=success_tolerance)

        self.config = cfg
        self.slip_params: SlipParams = cfg.params
        self.target_band = band
        self.target_hold_strides = target_hold_strides
        self.failure_penalty = float(failure_penalty)
        self.reachable_samples = reachable_samples
        self.success_tolerance = float(success_tolerance)
        self.render_mode = render_mode

        p = self.slip_params
        self._args = (p.mass, p.stiffness, p.rest_length, p.gravity, p.energy)
        v_high = np.nextafter(np.float32(p.max_apex_speed), np.float32(np.inf))
        self.observation_space = spaces.Box(
            low=np.zeros(2, np.float32), high=np.full(2, v_high, np.float32), dtype=np.float32
        )
        self.action_space = spaces.Box(
            low=np.float32(cfg.angle_min), high=np.float32(cfg.angle_max), shape=(1,),
            dtype=np.float32,
        )
        self._angle_lo = float(self.action_space.low[0])
        self._angle_hi = float(self.action_space.high[0])
        period = stride_period(p, 0.5 * (cfg.speed_min + cfg.speed_max), self._angle_lo,
                               self._angle_hi)
        if math.isfinite(period) and period > 0:
            self.metadata = {**self.metadata, "render_fps": 1.0 / period}

        self._apex_speed = math.nan
        self._target = math.nan
        self._strides = 0
        self._schedule: list[float] | None = None
        self._last_stride: tuple[float, float] | None = None
        self._all_within = True

    # -- schedule -----------------------------------------------------------------------

    def _target_interval(self, speed: float) -> tuple[float, float, bool]:
        return target_interval(speed, self._angle_lo, self._angle_hi, self.reachable_samples,
                               self._args, self.target_band)

    def _draw_target(self, interval: tuple[float, float, bool]) -> float:
        return draw_target(self.np_random, interval)

    def _next_target(self, speed: float) -> float:
        if self._schedule is not None:
            return self._schedule[min(self._strides, len(self._schedule) - 1)]
        if self._strides % self.target_hold_strides == 0:
            return self._draw_target(self._target_interval(speed))
        return self._target

    # -- gymnasium API ------------------------------------------------------------------

    def _obs(self) -> np.ndarray:
        return np.array([self._apex_speed, self._target], dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start at a flight apex.

        ``options``: ``apex_speed`` [m/s] to start from (else drawn uniformly from
        ``speed_range`` among the speeds from which the target band is reachable);
        ``target_schedule``: a sequence of targets [m/s], one per stride.
        """
        check_seed(seed)
        options = check_options(options, _RESET_OPTIONS)
        super().reset(seed=seed)
        v_max = self.slip_params.max_apex_speed
        interval = None
        if "apex_speed" in options:
            v0 = number_arg("options['apex_speed']", options["apex_speed"])
            if not 0.0 <= v0 <= v_max:
                raise ValueError(f"options['apex_speed'] must be in [0, {v_max:.6g}], got "
                                 f"{v0!r}")
        else:
            v0, interval = draw_start(self.np_random,
                                      (self.config.speed_min, self.config.speed_max),
                                      self._target_interval)
        schedule = options.get("target_schedule")
        if schedule is not None:
            values = target_schedule_arg(schedule, v_max)
            self._schedule = values
        else:
            self._schedule = None
        self._apex_speed = v0
        self._strides = 0
        if self._schedule is not None:
            self._target = self._schedule[0]
        else:
            if interval is None:
                interval = self._target_interval(v0)
            self._target = self._draw_target(interval)
        self._last_stride = None
        self._all_within = True
        info = {
            "apex_speed": v0,
            "target_speed": self._target,
            "apex_height": float(self.slip_params.apex_height(v0)),
        }
        return self._obs(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if math.isnan(self._apex_speed):
            raise RuntimeError("call reset() before step()")
        angle = action_angle(action)
        clipped = angle < self._angle_lo or angle > self._angle_hi
        angle = min(max(angle, self._angle_lo), self._angle_hi)

        v = self._apex_speed
        target = self._target
        v_next, code = _dyn.stride_scalar(v, angle, *self._args)[:2]
        self._last_stride = (v, angle)
        status = STATUS_NAMES[code]
        if code == _dyn.OK:
            tracking_error = abs(v_next - target) / target
            reward_tracking = -tracking_error
            reward_failure = 0.0
            terminated = False
            self._apex_speed = float(v_next)
            apex_height = float(self.slip_params.apex_height(v_next))
        else:
            tracking_error = math.nan
            reward_tracking = 0.0
            reward_failure = self.failure_reward(self.failure_penalty, self._strides)
            terminated = True
            apex_height = math.nan
        self._strides += 1
        self._all_within = self._all_within and tracking_error <= self.success_tolerance
        if not terminated:
            self._target = self._next_target(self._apex_speed)
        info = {
            "next_apex_speed": float(v_next),
            "target_speed": target,
            "next_target_speed": self._target,
            "touchdown_angle": angle,
            "apex_height": apex_height,
            "status": status,
            "action_clipped": clipped,
            "tracking_error": tracking_error,
            "reward_tracking": reward_tracking,
            "reward_failure": reward_failure,
            "is_success": self._all_within,
        }
        return self._obs(), reward_tracking + reward_failure, terminated, False, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        from slip_gym.render import render_stride

        if self._last_stride is None:
            return render_stride(self.slip_params, self._apex_speed, None)
        return render_stride(self.slip_params, *self._last_stride)
