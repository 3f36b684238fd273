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
forfeited stride costs ``failure_penalty`` (default 1.0, a 100 % tracking error). This
id has a ``vector_entry_point``, next to which ``gymnasium.make_vec`` refuses additional
wrappers, so ``gym.make`` does not apply ``EpisodeHorizon`` here: with another
``max_episode_steps=H``, wrap the env: ``EpisodeHorizon(gym.make(...,
max_episode_steps=H))``. The vector env counts against its own ``max_episode_steps``.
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

from slip_gym.envs.stride_task import (
    PlanarStrideTask,
    band_interval,
    check_options,
    check_seed,
    check_task_options,
    draw_start,
    draw_target,
    stride_rate,
    target_interval,
    target_schedule_arg,
    task_config,
)
from slip_gym.render import render_stride
from slip_gym.slip import dynamics as _dyn
from slip_gym.slip.params import SlipParams
from slip_gym.slip.status import STATUS_NAMES

# band_interval, draw_start, draw_target, target_interval and target_schedule_arg are
# the planar target schedule's pieces (slip_gym.envs.stride_task), kept importable here
__all__ = ["SlipReturnMapEnv", "band_interval", "draw_start", "draw_target", "target_interval",
           "target_schedule_arg"]

_RESET_OPTIONS = frozenset({"apex_speed", "target_schedule"})


class SlipReturnMapEnv(PlanarStrideTask, gym.Env):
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

        self._init_planar(cfg, band, target_hold_strides, failure_penalty, reachable_samples,
                          success_tolerance, render_mode)
        rate = stride_rate(self.slip_params, cfg, self._angle_lo, self._angle_hi)
        if rate is not None:
            self.metadata = {**self.metadata, "render_fps": rate}
        self._last_stride: tuple[float, float] | None = None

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
        v0 = self._start_episode(options)
        self._last_stride = None
        info = {
            "apex_speed": v0,
            "target_speed": self._target,
            "apex_height": float(self.slip_params.apex_height(v0)),
        }
        return self._obs(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if math.isnan(self._apex_speed):
            raise RuntimeError("call reset() before step()")
        angle, clipped = self._clip_angle(action)
        v = self._apex_speed
        target = self._target
        v_next, code = _dyn.stride_scalar(v, angle, *self._args)[:2]
        self._last_stride = (v, angle)
        ok = code == _dyn.OK
        if ok:
            tracking_error = abs(v_next - target) / target
            self._apex_speed = float(v_next)
            apex_height = float(self.slip_params.apex_height(v_next))
        else:
            tracking_error = apex_height = math.nan
        reward_tracking, reward_failure = self._rewards(ok, tracking_error)
        self._end_stride(ok, tracking_error, self._apex_speed)
        info = {
            **self._stride_info(float(v_next), target, angle),
            "apex_height": apex_height,
            "status": STATUS_NAMES[code],
            "action_clipped": clipped,
            "tracking_error": tracking_error,
            "reward_tracking": reward_tracking,
            "reward_failure": reward_failure,
            "is_success": self._all_within,
        }
        return self._obs(), reward_tracking + reward_failure, not ok, False, info

    def _render(self) -> np.ndarray:
        if self._last_stride is None:
            return render_stride(self.slip_params, self._apex_speed, None)
        return render_stride(self.slip_params, *self._last_stride)
