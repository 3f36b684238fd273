"""``slip_gym/SlipReturnMap3D-v0``: the spatial SLIP return map as a steering task.

One step is one stride, apex to apex. The agent sees
``[apex_speed, target_speed, target_heading_change]`` (m/s, m/s, rad) at a flight apex
and answers ``[touchdown_angle, azimuth]`` (rad): the angle from the horizontal ground
and the leg azimuth from the apex velocity, positive to the left (see
:mod:`slip_gym.slip.return_map_3d`). The exact spatial return map gives the next apex
speed ``v'`` and heading change ``dtheta``.

Reward (terms in ``info``): the horizontal velocity at the next apex, expressed in the
frame of the current one, ``v'_h = v' (cos dtheta, sin dtheta)``, is compared with the
target ``v*_h = v* (cos dtheta*, sin dtheta*)``::

    reward          = reward_tracking + reward_failure
    reward_tracking = -|v'_h - v*_h| / v*
                    = -sqrt(v'^2 + v*^2 - 2 v' v* cos(dtheta - dtheta*)) / v*
                                                           (0 on a failed stride)
    reward_failure  = -failure_penalty * n_left            (0 on a successful stride)

with ``n_left`` the strides the failure forfeits, this one included, as in
``SlipReturnMap-v0`` (``H - strides_before``, at least 1, with ``H`` the episode limit in
force: the ``TimeLimit`` of ``gym.make(..., max_episode_steps=H)``, else the
constructor's ``max_episode_steps``, else 200; see :mod:`slip_gym.envs.stride_task`).
``info`` also holds the speed error ``v' - v*`` [m/s], the heading error
``dtheta - dtheta*`` [rad], the world heading and apex position after the stride (so a
path can be drawn), the foot position, the stride time and the angular momentum ``L_z``
about the vertical through the foot.

Targets: at reset and every ``target_hold_strides`` strides a target pair
``(v*, dtheta*)`` is drawn from what the current apex can reach with the bounded action:
``reachable_samples`` actions are drawn uniformly from the action box, simulated, and the
first whose next speed lies in ``target_band`` (and, with ``target_heading_max``, whose
turn is at most that, ``|dtheta| <= target_heading_max``) becomes the target (when none
does, the one nearest to the band, its turn clipped to ``target_heading_max``). The pair
is held: a held ``dtheta*`` asks for the same turn at every stride (a circle).
``reset(options={"target_schedule": [(v, dtheta), ...]})`` replaces it with given
targets, one per stride (the last one held).

``info["is_success"]`` after every stride: whether every stride of the episode so far
succeeded with a relative velocity error ``|v'_h - v*_h| / v*`` within
``success_tolerance`` (default 0.02); read at an episode's end (as stable-baselines3's
``EvalCallback`` does), it says whether the whole episode tracked its targets.

The action box is in radians, not ``[-1, 1]``: for a generic RL algorithm, wrap the env
in ``gymnasium.wrappers.RescaleAction(env, -1.0, 1.0)``. ``render_fps`` is the stride
rate of the straight gait in the middle of the start speeds, so a ``RecordVideo`` clip
(one frame per stride) plays in simulated time at that speed (``speed_range=(v, v)``,
``target_band=(v, v)``); strides at other speeds last longer or shorter than a frame.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from slip_gym.config import SlipConfig
from slip_gym.envs.stride_task import (
    INFO_DOCS,
    SPATIAL_INFO,
    Doc,
    SpatialStrideTask,
    TemplateStrideEnv,
    check_options,
    check_seed,
    number_arg,
    shared_info,
    task_config,
    velocity_error,
)
from slip_gym.render import render_stride_3d
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map_3d import stride_3d, wrap_angle

__all__ = ["SlipReturnMap3DEnv", "velocity_error"]

_RESET_OPTIONS = frozenset({"apex_speed", "heading", "target_schedule"})


class SlipReturnMap3DEnv(SpatialStrideTask, TemplateStrideEnv):
    """Spatial SLIP return-map environment (see the module docstring).

    Args:
        azimuth_max: azimuth bound [rad], ``|psi| <= azimuth_max``. Default: the config's
            (20 degrees for ``human``).
        target_heading_max: the largest turn per stride [rad] a drawn target asks for, in
            ``(0, pi]`` (default None: any turn the action box reaches); a target schedule
            is not limited by it.
        params, angle_min, angle_max, speed_range, and as keywords ``target_band``,
            ``target_hold_strides``, ``failure_penalty``, ``reachable_samples`` (actions
            drawn from the action box to find a reachable target, default 32),
            ``success_tolerance`` (of the relative velocity error), ``render_mode`` (the
            last stride from above and from the side), ``max_episode_steps``: those of
            :class:`~slip_gym.envs.stride_task.TemplateStrideEnv`.

    Observation ``Box([0, 0, -pi], [v_max, v_max, pi])`` float32, ``v_max =
    params.max_apex_speed``. After a failed stride the observation repeats the last apex
    speed.
    """

    REACHABLE_SAMPLES = 32
    MIN_REACHABLE_SAMPLES = 1

    _HEADING = Doc("rad", "world heading of the apex velocity, counter-clockwise from above "
                          "(reset: the start heading)")
    _POSITION = Doc("m", "world horizontal position `(x, y)` of the apex the observation "
                         "shows (reset: the origin)")
    RESET_INFO: ClassVar[dict[str, Doc]] = {
        **shared_info("apex_speed", "target_speed"),
        "target_heading_change": Doc("rad", "target heading change of the first stride"),
        "heading": _HEADING, "apex_position": _POSITION,
        "apex_height": INFO_DOCS["apex_height"],
    }
    STEP_INFO: ClassVar[dict[str, Doc]] = {
        **shared_info("apex_speed", "next_apex_speed"),
        "heading_change": Doc("rad", "heading change `dtheta` of the stride, in (-pi, pi] "
                                     "(NaN where no next apex was reached)"),
        "target_speed": INFO_DOCS["target_speed"],
        "target_heading_change": SPATIAL_INFO["target_heading_change"],
        "next_target_speed": INFO_DOCS["next_target_speed"],
        "next_target_heading_change": SPATIAL_INFO["next_target_heading_change"],
        "touchdown_angle": INFO_DOCS["touchdown_angle"],
        "azimuth": SPATIAL_INFO["azimuth"],
        **shared_info("status", "action_clipped"),
        "heading": Doc("rad", "world heading of the apex velocity after the stride"),
        "apex_position": _POSITION,
        "apex_height": INFO_DOCS["apex_height"],
        "foot_position": Doc("m", "world horizontal position `(x, y)` of the foot in stance "
                                  "(NaN where the stride had no touchdown)"),
        "stride_time": SPATIAL_INFO["stride_time"],
        "angular_momentum_z": Doc("kg m^2/s", "angular momentum `L_z` about the vertical "
                                              "through the foot (NaN where the stride had no "
                                              "touchdown)"),
        "velocity_error": SPATIAL_INFO["velocity_error"],
        "speed_error": SPATIAL_INFO["speed_error"],
        "heading_error": SPATIAL_INFO["heading_error"],
        "reward_tracking": Doc("", "`-velocity_error / v*` (0 on a failed stride)"),
        **shared_info("reward_failure"),
        "is_success": Doc("", "whether every stride of the episode so far succeeded with "
                              "`velocity_error / v*` within `success_tolerance`"),
    }

    def __init__(
        self,
        params: SlipParams | str = "human",
        angle_min: float | None = None,
        angle_max: float | None = None,
        azimuth_max: float | None = None,
        speed_range: tuple[float, float] | None = None,
        target_heading_max: float | None = None,
        **options: Any,
    ) -> None:
        self._azimuth_max = azimuth_max
        if target_heading_max is not None:
            target_heading_max = number_arg("target_heading_max", target_heading_max)
            if not 0.0 < target_heading_max <= math.pi:
                raise ValueError(f"target_heading_max must be in (0, pi] rad, got "
                                 f"{target_heading_max!r}")
        self.target_heading_max = target_heading_max
        super().__init__(params, angle_min, angle_max, speed_range, **options)

    def _task_config(self, params: SlipParams | str, angle_min: Any, angle_max: Any,
                     speed_range: Any) -> SlipConfig:
        return task_config(params, angle_min, angle_max, speed_range, self._azimuth_max)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start at a flight apex at the origin.

        ``options``: ``apex_speed`` [m/s] to start from (else drawn uniformly from
        ``speed_range``); ``heading`` [rad] of the first apex velocity (default 0);
        ``target_schedule``: a sequence of ``(speed, heading_change)`` targets, one per
        stride.
        """
        check_seed(seed)
        options = check_options(options, _RESET_OPTIONS)
        super().reset(seed=seed)
        v0 = self._start_episode(options)
        self._position = np.zeros(2)
        self._last_stride = None
        info = {
            "apex_speed": v0,
            "target_speed": self._target[0],
            "target_heading_change": self._target[1],
            "heading": self._heading,
            "apex_position": self._position.copy(),
            "apex_height": float(self.slip_params.apex_height(v0)),
        }
        return self._obs(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if math.isnan(self._apex_speed):
            raise RuntimeError("call reset() before step()")
        self._check_not_ended()
        angle, azimuth, clipped = self._clip_action(action)

        v = self._apex_speed
        target_speed, target_turn = self._target
        stride = stride_3d(v, angle, azimuth, self.slip_params)
        origin = self._position.copy()
        heading = self._heading
        to_world = np.array([[math.cos(heading), -math.sin(heading)],
                             [math.sin(heading), math.cos(heading)]])
        foot = origin + to_world @ np.asarray(stride.foot)
        self._last_stride = (v, angle, azimuth, heading, origin)
        ok = stride.status == "ok"
        if ok:
            v_next, turn = stride.next_apex_speed, stride.heading_change
            error = velocity_error(v_next, turn, target_speed, target_turn)
            speed_error = v_next - target_speed
            heading_error = float(wrap_angle(turn - target_turn))
            self._apex_speed = float(v_next)
            self._heading = float(wrap_angle(heading + turn))
            self._position = origin + to_world @ np.asarray(stride.next_apex)
            apex_height = float(self.slip_params.apex_height(v_next))
        else:
            error = speed_error = heading_error = apex_height = math.nan
        score = self._score_stride(ok, error / target_speed, self._apex_speed)
        info = {
            "apex_speed": v,
            "next_apex_speed": float(stride.next_apex_speed),
            "heading_change": float(stride.heading_change),
            "target_speed": target_speed,
            "target_heading_change": target_turn,
            "next_target_speed": self._target[0],
            "next_target_heading_change": self._target[1],
            "touchdown_angle": angle,
            "azimuth": azimuth,
            "status": stride.status,
            "action_clipped": clipped,
            "heading": self._heading,
            "apex_position": self._position.copy(),
            "apex_height": apex_height,
            "foot_position": foot,
            "stride_time": float(stride.stride_time),
            "angular_momentum_z": float(stride.angular_momentum_z),
            "velocity_error": error,
            "speed_error": speed_error,
            "heading_error": heading_error,
        }
        return self._step_result(info, score)

    def _render(self) -> np.ndarray:
        if self._last_stride is None:
            return render_stride_3d(self.slip_params, self._apex_speed, None, None,
                                    heading=self._heading, start=tuple(self._position))
        v, angle, azimuth, heading, origin = self._last_stride
        return render_stride_3d(self.slip_params, v, angle, azimuth, heading=heading,
                                start=tuple(origin))

