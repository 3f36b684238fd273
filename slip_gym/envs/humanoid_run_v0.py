"""``slip_gym/HumanoidRun-v0``: the G1 humanoid running, one step per stride.

One step is one stride of the robot, flight apex to flight apex, simulated by the 1 kHz
MuJoCo + Placo loop of :class:`controllers.running.G1Runner` (flight, touchdown, one-leg
stance, lift-off). Observation and action are those of ``SlipReturnMap-v0``:
``[apex_speed, target_speed]`` (m/s; the apex forward CoM speed *measured on the
robot*) and ``[touchdown_angle]`` (rad from the horizontal), so every agent plugs in
unchanged. ``env.unwrapped.slip_params`` is the G1 template (``configs/slip/g1.yaml``,
the same parameters as ``configs/humanoid/g1_run.yaml``).

Reward (terms in ``info``), as in ``SlipReturnMap-v0``::

    reward          = reward_tracking + reward_failure
    reward_tracking = -|v_next - v_target| / v_target              (0 on a failed stride)
    reward_failure  = -failure_penalty * n_left                    (0 on a successful stride)

``n_left`` counts against the episode limit in force (the ``TimeLimit`` of
``gym.make(..., max_episode_steps=H)``, else the constructor's ``max_episode_steps``,
else 60; :mod:`slip_gym.envs.stride_task`). A stride fails, terminating the episode,
with status ``backward`` when its next apex has a negative forward speed, or on a fall
(``status`` ``fall_pelvis_height``: pelvis below 0.4 m; ``fall_trunk_tilt``: pelvis z
axis over 45 deg from the vertical, a yaw does not count; ``fall_body_contact``: a body
other than the feet reaches the floor) or when no apex follows within
``max_stride_seconds`` (``timeout``).

Reset: the robot starts at a flight apex with forward speed ``apex_speed`` (option, or
drawn from ``speed_range``, by default the SLIP set's target band ``target_min`` to
``target_max``, its speed bounds unless it sets them), its CoM at the template's apex
height for that speed plus ``initial_drop`` of the run config (the legs in the bent
standing posture). So the first observation is the requested speed exactly; later ones
are measured.
``options={"target_schedule": [...]}`` gives one target per stride (the last one held);
without it targets are drawn every ``target_hold_strides`` strides from the speeds the
*template* reaches from the measured apex speed, within ``target_band``.

``info`` per stride: ``next_apex_speed``, ``target_speed``, ``next_target_speed``,
``touchdown_angle``, ``measured_touchdown_angle`` (the CoM-to-sole angle at the
measured touchdown [rad]), ``apex_height`` (of the next apex, CoM [m]), ``flight_time`` (s
with both soles unloaded in MuJoCo within the stride: the end of the flight it starts
in plus the start of the flight it ends in), ``stance_time`` (controller touchdown to
lift-off [s]), ``slip_prediction`` (the template's next apex speed from the same apex
speed and angle, NaN where the template fails), ``peak_ground_force`` [N],
``qp_failures`` (ticks whose QP failed: the last valid torques were sent),
``joint_limit_fallbacks`` (ticks solved only without Placo's joint-limit constraints,
see ``joint_limit_fallback`` in the run config), ``torque_saturation_time`` [s] (any
joint within 1 % of its limit), ``peak_torque_ratio``, ``status``, ``tracking_error``,
``reward_tracking``,
``reward_failure``, ``sim_time`` [s], ``is_success`` (every stride of the episode so far
succeeded within ``SUCCESS_TOLERANCE``, 5 %, of its target).

``render_mode="rgb_array"``: MuJoCo's offscreen renderer, a camera tracking the pelvis
(set ``MUJOCO_GL=egl`` without a display), one frame per step (the apex a stride ends
at); ``metadata["render_fps"]`` is ``1 / stride_seconds``, the robot's mean stride time
over the env's ``target_band`` (the template's stride periods over the band times the
share the robot measured, ``stride_time_ratio``; 0.36 s on v1, 0.30 s on v0 for the
default band), so ``RecordVideo`` (one frame per step and one at reset, written at
the ``render_fps`` it reads when it wraps the env) plays a default episode at about
the simulated pace: within 7 % on v1 over six seeds. One rate holds for the whole
env: a v1 stride lasts 0.40 s at 0.55 m/s and 0.30 s at 1.15 m/s, so for a clip at
one speed make the env with ``target_band=(v, v)`` (and reset with that speed's
``target_schedule``). For every frame of a stride, ``render_mode="rgb_array_list"``:
``render()`` returns the frames drawn every 33 ms of simulated time (``frame_fps`` 30
rounded to the 1 ms ticks; ``render_fps`` is 30.3) during the steps since the last
call, for ``gymnasium.utils.save_video.save_video(frames, fps=env.metadata
["render_fps"])``: a real-time video.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from slip_gym.config import load_slip_config
from slip_gym.controllers.running import G1Runner, load_run_config
from slip_gym.envs.stride_task import (
    PlanarStrideTask,
    check_options,
    check_seed,
    check_task_options,
    int_arg,
    number_arg,
    refuse_copy,
    speed_pair_arg,
    stride_rate,
    stride_status,
    task_config,
)
from slip_gym.robots.g1 import ContactSettings
from slip_gym.slip.analysis import stride_period
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import return_map

__all__ = ["HumanoidRunEnv"]

#: angles sampled to find the speeds the template reaches (as ``SlipReturnMap-v0``)
_REACHABLE_SAMPLES = 9


def _whole_frames(seconds: float) -> float:
    """The frame time nearest to ``seconds`` [s] in steps of 1/4096 s, ``T``, at which
    moviepy writes every frame: ``RecordVideo`` writes ``ImageSequenceClip(frames,
    fps=1 / T)``, which lasts the sum of ``1 / fps`` over its frames and writes
    ``int(duration * fps)`` of them. That is every frame where ``1 / fps`` is ``T`` again
    (a multiple of 1/4096, so the sum is exact) and the float ``fps`` is not below the
    exact ``1 / T``; at other rates the sum can round down and the last frame is dropped
    (1/0.29 s writes 61 frames as 60)."""
    k0 = max(round(seconds * 4096), 1)
    for k in sorted(range(max(k0 - 64, 1), k0 + 65), key=lambda k: abs(k / 4096 - seconds)):
        t = k / 4096
        if 1.0 / (1.0 / t) == t and Fraction(1.0 / t) * Fraction(t) >= 1:
            return t
    return k0 / 4096  # pragma: no cover - every 64 steps hold some


class HumanoidRunEnv(PlanarStrideTask, gym.Env):
    """The G1 running stride by stride (see the module docstring).

    Args:
        run_config: path of the running config (default ``configs/humanoid/g1_run.yaml``).
        params: the SLIP set (name or YAML path) giving the template and the bounds, or
            a :class:`SlipParams` (then the bounds of :attr:`PARAMS`); default
            :attr:`PARAMS` (``g1``); the parameters must equal the run config's ``slip``
            section (the robot is what it is).
        speed_range, target_band, target_hold_strides, failure_penalty: as in
            ``SlipReturnMap-v0``.
        max_stride_seconds: simulated time [s] after which a stride without apex fails.
        render_mode: ``None``, ``"rgb_array"`` or ``"rgb_array_list"``; ``width``/``height``
            of the frames. ``target_band`` also sets the ``rgb_array`` frame rate (module
            docstring).
        max_episode_steps: the episode horizon of the failure penalty when no
            ``TimeLimit`` is around the env (``gym.make`` applies one and that one counts).

    The env holds a MuJoCo model and a Placo solver: it cannot be pickled or
    deep-copied (a ``TypeError`` says so); make another one instead.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "rgb_array_list"],
                                          "render_fps": 30}
    #: frames per second of simulated time in ``rgb_array_list`` mode
    frame_fps = 30.0
    #: the robot's apex-to-apex time over the template's stride period at the same apex
    #: speed, measured with deadbeat over default episodes (seeds 0-2: 26 strides before
    #: the falls, sum of the robot's times over the sum of the template's); v1: 1.003
    stride_time_ratio = 0.89
    DEFAULT_HORIZON = 60
    #: ``success_tolerance``: the relative tracking error every stride of a successful
    #: episode stays within (``info["is_success"]``), the 5 % band the span benchmark
    #: counts a hold settled in
    SUCCESS_TOLERANCE = 0.05
    #: the SLIP set a ``SlipParams`` argument must equal (``params`` defaults to it)
    PARAMS = "g1"

    def __init__(
        self,
        run_config: str | Path | None = None,
        params: str | SlipParams | None = None,
        speed_range: tuple[float, float] | None = None,
        target_band: tuple[float, float] | None = None,
        target_hold_strides: int = 5,
        failure_penalty: float = 1.0,
        max_stride_seconds: float = 2.0,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
        max_episode_steps: int | None = None,
    ) -> None:
        self._init_episode_horizon(max_episode_steps)

        if render_mode is not None and not (isinstance(render_mode, str)
                                            and render_mode in self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None, 'rgb_array' or 'rgb_array_list', "
                             f"got {render_mode!r:.80}")
        if number_arg("max_stride_seconds", max_stride_seconds) <= 0.0:
            raise ValueError(f"max_stride_seconds must be > 0, got {max_stride_seconds!r}")
        width, height = int_arg("width", width, 1, 16384), int_arg("height", height, 1, 16384)
        if run_config is not None and not isinstance(run_config, str | Path):
            raise TypeError(f"run_config must be a path or None, got {run_config!r:.80}")
        params = self.PARAMS if params is None else params
        if not isinstance(params, str | Path | SlipParams):
            raise TypeError(f"params must be a SlipParams or the name of a SLIP set, got "
                            f"{params!r:.80}")
        try:
            self.run_config = load_run_config(run_config)
        except (OSError, ValueError) as err:
            raise ValueError(f"run_config: {err}") from None
        try:
            slip = load_slip_config(self.PARAMS if isinstance(params, SlipParams) else params)
        except (ValueError, FileNotFoundError) as err:
            raise ValueError(f"params: {err}") from None
        if isinstance(params, SlipParams) and params != slip.params:
            raise ValueError(f"params {params} differ from the G1 template {slip.params}")
        if target_band is None and speed_range is not None:
            # the target band defaults to the start range: say which argument is bad
            speed_pair_arg("speed_range", speed_range, slip.params.max_apex_speed)
        if slip.params != self.run_config.humanoid.slip:
            raise ValueError(
                f"the SLIP set {params!r} ({slip.params}) differs from the run config's "
                f"template ({self.run_config.humanoid.slip})"
            )
        # the targets are those the template reaches, within its bounds
        cfg = task_config(slip.params, slip.angle_min, slip.angle_max,
                          (slip.target_min, slip.target_max) if speed_range is None
                          else speed_range)
        band = check_task_options(cfg, None, [], target_hold_strides, failure_penalty,
                                  _REACHABLE_SAMPLES, 2, target_band)
        self._init_planar(cfg, band, target_hold_strides, failure_penalty, _REACHABLE_SAMPLES,
                          self.SUCCESS_TOLERANCE, render_mode)
        #: the robot's mean stride time [s] over the target band (``rgb_array`` draws one
        #: frame per stride at ``render_fps = 1 / stride_seconds``)
        self.stride_seconds = self._stride_seconds()
        if render_mode == "rgb_array_list":
            fps = self._frame_rate()
        elif render_mode == "rgb_array":
            fps = 1.0 / self.stride_seconds
        else:
            fps = stride_rate(self.slip_params, cfg, self._angle_lo, self._angle_hi) or 2
        self.metadata = {**self.metadata, "render_fps": fps}
        self.max_stride_seconds = float(max_stride_seconds)
        self.width, self.height = int(width), int(height)
        self.runner = None
        #: called as ``frame_callback(runner)`` at 30 Hz of simulated time inside a step
        #: (video recording); None for none
        self.frame_callback = None
        self._renderer = None
        self._frames: list[np.ndarray] = []

    # -- helpers ------------------------------------------------------------------------

    def _stride_seconds(self) -> float:
        """The robot's mean apex-to-apex time [s] over the target band ``[v_lo, v_hi]``,
        where the drawn targets lie::

            T = c / (v_hi - v_lo) * integral of T_slip(v) dv over [v_lo, v_hi]

        with ``T_slip`` the template's stride period at apex speed ``v``
        (:func:`~slip_gym.slip.analysis.stride_period`, trapezoids on 9 speeds; ``v_lo``
        alone for a one-speed band) and ``c = stride_time_ratio`` the robot's measured
        share of it, as a rate moviepy writes every frame at (:func:`_whole_frames`)."""
        lo, hi = self.target_band
        speeds = np.linspace(lo, hi, 9) if hi > lo else np.array([lo])
        periods = np.array([stride_period(self.slip_params, float(v), self._angle_lo,
                                          self._angle_hi) for v in speeds])
        ok = np.isfinite(periods) & (periods > 0.0)
        if not ok.any():  # no template stride holds these speeds: 2 fps, as without render
            return 0.5
        if ok.all() and speeds.size > 1:
            mean = float(np.trapezoid(periods, speeds)) / (hi - lo)
        else:
            mean = float(periods[ok].mean())
        return _whole_frames(self.stride_time_ratio * mean)

    def _frame_rate(self) -> float:
        """Frames per second of ``rgb_array_list``: the runner draws every ``round(1 /
        (frame_fps dt))`` ticks of ``dt``, so 1 / (that many ticks) [Hz] (30.3 at 1 kHz)."""
        # the model's timestep (G1Loop builds the model with these contact settings)
        dt = ContactSettings().timestep
        return 1.0 / (max(round(1.0 / (self.frame_fps * dt)), 1) * dt)

    def _obs(self) -> np.ndarray:
        high = float(self.observation_space.high[0])
        v = min(max(self._apex_speed, 0.0), high)
        return np.array([v, self._target], dtype=np.float32)

    # -- gymnasium API ------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start the robot at a flight apex (see the module docstring for ``options``)."""
        check_seed(seed)
        options = check_options(options, frozenset({"apex_speed", "target_schedule"}))
        super().reset(seed=seed)
        v0 = self._start_episode(options)
        self.runner = self._make_runner(v0)
        self.runner.gait.angle_bounds = (self._angle_lo, self._angle_hi)
        self._frames = []
        self._apex_speed, apex_height = self.runner.apex_state()
        info = {"apex_speed": self._apex_speed, "target_speed": self._target,
                "apex_height": apex_height}
        return self._obs(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.runner is None:
            raise RuntimeError("call reset() before step()")
        angle, clipped = self._clip_angle(action)
        v, target = self._apex_speed, self._target
        energy = self._stride_energy(v, target)
        prediction = self._prediction(v, angle, energy) if v > 0 else math.nan
        stride = self.runner.run_stride(angle, max_seconds=self.max_stride_seconds,
                                        frame_callback=self._stride_frame_callback(),
                                        fps=self.frame_fps, energy=energy)
        status = stride_status(stride.status, stride.next_apex_speed)
        ok = status == "ok"
        if ok:
            self._apex_speed = stride.next_apex_speed
            tracking_error = abs(stride.next_apex_speed - target) / target
        else:
            tracking_error = math.nan
        # a measured apex speed outside the template's range draws from its nearest end
        score = self._score_stride(ok, tracking_error,
                                   min(max(self._apex_speed, 0.0), self.slip_params.max_apex_speed))
        reward_tracking, reward_failure = score[:2]
        info = {
            **self._stride_info(stride.next_apex_speed, target, angle),
            "measured_touchdown_angle": stride.measured_touchdown_angle,
            "action_clipped": clipped,
            "apex_height": stride.next_apex_height,
            "flight_time": stride.flight_time,
            "stance_time": stride.stance_time,
            "slip_prediction": prediction,
            "peak_ground_force": stride.peak_force,
            "qp_failures": stride.qp_failures,
            "joint_limit_fallbacks": stride.joint_limit_fallbacks,
            "torque_saturation_time": stride.saturation_time,
            "peak_torque_ratio": stride.peak_torque_ratio,
            "status": status,
            "tracking_error": tracking_error,
            "reward_tracking": reward_tracking,
            "reward_failure": reward_failure,
            "sim_time": self.runner.t,
        }
        return self._step_result(info, score)

    def _make_runner(self, apex_speed: float) -> G1Runner:
        """The runner of an episode starting at an apex of ``apex_speed`` [m/s]."""
        return G1Runner(self.run_config, initial_speed=apex_speed)

    def _stride_energy(self, apex_speed: float, target: float) -> float | None:
        """The energy [J] the coming stance regulates to (None: the template's ``E``)."""
        return None

    def _prediction(self, apex_speed: float, angle: float, energy: float | None) -> float:
        """The template's next apex speed [m/s] for this stride (``slip_prediction``)."""
        return float(return_map(apex_speed, angle, self.slip_params)[0])

    def _stride_frame_callback(self) -> Any:
        """What the runner calls at ``frame_fps`` inside a step: the user's
        ``frame_callback`` and, in ``rgb_array_list`` mode, a frame for :meth:`render`."""
        if self.render_mode != "rgb_array_list":
            return self.frame_callback
        user = self.frame_callback

        def callback(runner: Any) -> None:
            self._frames.append(self._draw())
            if user is not None:
                user(runner)

        return callback

    def render(self) -> np.ndarray | list[np.ndarray] | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        if self.runner is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "rgb_array_list":
            frames = self._frames or [self._draw()]
            self._frames = []
            return frames
        return self._draw()

    def _draw(self) -> np.ndarray:
        """The current state as one RGB frame (height, width, 3)."""
        import mujoco

        if self._renderer is None or self._renderer_model is not self.runner.model:
            self.close()
            self._renderer = mujoco.Renderer(self.runner.model, height=self.height,
                                             width=self.width)
            self._renderer_model = self.runner.model
            self._camera = mujoco.MjvCamera()
            self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
            self._camera.distance = 2.4
            self._camera.azimuth = 135.0
            self._camera.elevation = -12.0
        pelvis = self.runner.data.qpos[:3]
        self._camera.lookat[:] = [pelvis[0], pelvis[1], 0.55]
        self._renderer.update_scene(self.runner.data, camera=self._camera)
        return self._renderer.render().copy()

    def __reduce_ex__(self, protocol: Any) -> Any:
        refuse_copy(self)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
