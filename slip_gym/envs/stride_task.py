"""What every stride-level environment shares, whatever world runs its strides (the SLIP
template in 2D or 3D, the humanoid): its operating region (:func:`task_config`), the
score of a stride (:func:`score_stride`: reward terms, end, ``is_success``; the one
definition, which the vector env's kernel compiles), the task itself
(:class:`StrideTask`: target schedule, reward terms, success flag;
:class:`PlanarStrideTask` adds the planar spaces, the action clip, the targets the
template reaches and the first ``info`` keys; :class:`TemplateStrideEnv` is the
constructor of the envs whose strides the SLIP template runs), the episode horizon
behind the failure penalty, the stride outcomes that end an episode, and the checks of
constructor arguments, task options, reset options and actions (every bad value a
``TypeError`` or ``ValueError`` naming the argument).

A failed stride forfeits the rest of the episode, so it costs::

    reward_failure = -failure_penalty * n_left,   n_left = max(1, H - strides_before)

with ``H`` the episode limit *in force*: the ``TimeLimit`` that ``gym.make`` applied
(``max_episode_steps=`` of the call, else the registered one), which
:class:`EpisodeHorizon` (registered as an additional wrapper of the slip_gym envs)
hands to the unwrapped env; without a ``TimeLimit`` (a directly constructed env), the
env's ``max_episode_steps`` constructor argument, else its default. So ending an
episode early never pays, whatever the limit. ``SlipReturnMap-v0`` also has a
``vector_entry_point``, beside which ``gymnasium.make_vec`` refuses additional wrappers:
its registration is a :class:`slip_gym.HorizonSpec`, which ``gym.make`` applies with
``EpisodeHorizon`` and ``make_vec`` copies without it (its vector env counts against
its own ``max_episode_steps``).

A stride whose next apex has a negative forward speed went backward: it ends the
episode with status ``backward`` (:func:`stride_status`), as on the SLIP template,
where such a stride has no next apex in the running direction. A failed stride
terminates the episode: a ``step`` after it, before ``reset``, is a ``RuntimeError``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numba as nb
import numpy as np
from gymnasium import spaces

from slip_gym.config import SlipConfig, load_slip_config
from slip_gym.slip import dynamics as _dyn
from slip_gym.slip import dynamics_3d as _dyn3
from slip_gym.slip.analysis import stride_period
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import as_real_array
from slip_gym.slip.return_map_3d import wrap_angle
from slip_gym.slip.status import Status
from slip_gym.slip.template import Template, make_template

__all__ = [
    "INFO_DOCS",
    "PLANAR_ACTION_DOC",
    "PLANAR_OBSERVATION_DOC",
    "SPATIAL_INFO",
    "TEMPLATE_STATUS_DOCS",
    "Doc",
    "EpisodeHorizon",
    "EpisodeHorizonMixin",
    "PlanarStrideTask",
    "SpatialStrideTask",
    "StrideTask",
    "TemplateStrideEnv",
    "action_angle",
    "apex_speed_arg",
    "band_interval",
    "check_max_episode_steps",
    "check_options",
    "check_seed",
    "check_task_options",
    "draw_start",
    "draw_target",
    "float32_angle_max",
    "forfeited_strides",
    "int_arg",
    "is_finite_number",
    "number_arg",
    "planar_spaces",
    "real_action",
    "refuse_copy",
    "score_stride",
    "shared_info",
    "speed_pair_arg",
    "stride_rate",
    "stride_status",
    "target_interval",
    "target_schedule_arg",
    "task_config",
    "time_limit_of",
    "velocity_error",
    "whole_frame_time",
]


class Doc(NamedTuple):
    """What one quantity of an env is, for its reference (``docs/envs.md``): its unit
    (``""`` for a flag, a name, a count or a ratio without unit) and its meaning."""

    unit: str
    meaning: str


#: The ``info`` keys the stride-level envs share (made by :meth:`StrideTask._step_result`,
#: :meth:`PlanarStrideTask._stride_info` and the envs' ``reset``/``step``), by name. An
#: env's ``RESET_INFO``/``STEP_INFO`` name those it returns, with its own keys beside
#: these.
INFO_DOCS: dict[str, Doc] = {
    "apex_speed": Doc("m/s", "forward speed at the apex the stride starts from (reset: the "
                             "start apex)"),
    "target_speed": Doc("m/s", "target of this stride (reset: of the first stride)"),
    "apex_height": Doc("m", "height of the apex the observation shows: after a step the "
                            "next apex (NaN where the template's stride failed); reset: the "
                            "start apex"),
    "next_apex_speed": Doc("m/s", "forward speed at the apex the stride ends at (NaN where "
                                  "no next apex was reached)"),
    "next_target_speed": Doc("m/s", "target of the next stride (the observation's)"),
    "touchdown_angle": Doc("rad", "the action's touchdown angle from the horizontal, "
                                  "clipped to the action bounds"),
    "action_clipped": Doc("", "whether the action was outside the action space (and "
                              "clipped to it)"),
    "status": Doc("", "how the stride ended: `ok` or the failure that terminated the "
                      "episode (the statuses below)"),
    "tracking_error": Doc("", "relative tracking error `abs(v_next - v_target) / v_target` "
                              "(a fraction; NaN on a failed stride)"),
    "reward_tracking": Doc("", "`-tracking_error` (0 on a failed stride)"),
    "reward_failure": Doc("", "`-failure_penalty * max(1, H - strides_before)`: the strides "
                              "a failure forfeits (0 on a successful stride)"),
    "is_success": Doc("", "whether every stride of the episode so far succeeded within "
                          "`success_tolerance` of its target"),
}

#: The stride outcomes of the template envs (:class:`~slip_gym.slip.status.Status`);
#: every one but ``ok`` terminates the episode.
TEMPLATE_STATUS_DOCS: dict[str, str] = {
    Status.OK.value: "the stride reached its next apex",
    Status.NO_TOUCHDOWN.value: "the apex is not above the touchdown height `l0 sin(angle)`",
    Status.FALL.value: "the mass reached the ground in stance (or never lifted off)",
    Status.NO_FLIGHT.value: "the leg reached its rest length without upward velocity",
    Status.BACKWARD.value: "the forward velocity at lift-off is negative",
    Status.INVALID_STATE.value: "NaN or infinite input, a negative speed, a speed above the "
                                "energy's maximum or an angle outside (0, pi/2]",
}

#: ``(name, Doc)`` of each component of the planar observation and action
#: (:func:`planar_spaces`)
PLANAR_OBSERVATION_DOC: tuple[tuple[str, Doc], ...] = (
    ("apex_speed", Doc("m/s", "forward speed at the flight apex")),
    ("target_speed", Doc("m/s", "the speed the next apex should have")),
)
PLANAR_ACTION_DOC: tuple[tuple[str, Doc], ...] = (
    ("touchdown_angle", Doc("rad", "leg angle from the horizontal at touchdown, in the "
                                   "running direction")),
)


def shared_info(*names: str) -> dict[str, Doc]:
    """The :data:`INFO_DOCS` entries of ``names``, in that order."""
    return {name: INFO_DOCS[name] for name in names}


def stride_status(status: str, next_apex_speed: float) -> str:
    """The stride's status with a backward stride named as one: ``backward`` when the
    stride was otherwise ``ok`` but its next apex speed [m/s] is negative."""
    if status == Status.OK and next_apex_speed < 0.0:
        return Status.BACKWARD.value
    return status


@nb.njit(cache=True)
def forfeited_strides(horizon: int, strides_before: int) -> int:
    """Strides a failure at stride ``strides_before + 1`` forfeits, itself included:
    ``max(1, horizon - strides_before)`` (compiled, so that the vector env's kernel
    calls it too)."""
    return max(1, int(horizon) - int(strides_before))


def score_stride(ok: bool, error: float, strides_before: int, horizon: int,
                 failure_penalty: float, success_tolerance: float,
                 succeeded: bool) -> tuple[float, float, float, bool, bool]:
    """The score of one stride, the one definition every stride-level env uses (the
    single envs through :meth:`StrideTask._score_stride`, the vector env's compiled
    kernel through a compiled copy of this function, tested equal to it).

    Args:
        ok: whether the stride succeeded (status ``ok``).
        error: its relative tracking error ``e`` (NaN, or anything, when it failed).
        strides_before: strides of the episode before this one.
        horizon: ``H``, the episode horizon the failure penalty counts against
            (:attr:`EpisodeHorizonMixin.episode_horizon`).
        failure_penalty: the cost of each forfeited stride.
        success_tolerance: the largest ``e`` of a stride that keeps the episode a
            success.
        succeeded: whether every earlier stride of the episode kept it a success.

    Returns:
        ``(reward_tracking, reward_failure, reward, terminated, is_success)``::

            reward_tracking = -e          (0 on a failed stride)
            reward_failure  = -failure_penalty * max(1, H - strides_before)
                                          (0 on a successful stride)
            reward          = reward_tracking + reward_failure
            terminated      = not ok
            is_success      = succeeded and ok and e <= success_tolerance

    So an episode whose every stride is a success returns at least
    ``-success_tolerance * H`` over ``H`` strides: the ``reward_threshold`` of the
    registered envs.
    """
    if ok:
        tracking = -error
        failure = 0.0
    else:
        tracking = 0.0
        failure = -failure_penalty * forfeited_strides(horizon, strides_before)
    return (tracking, failure, tracking + failure, not ok,
            succeeded and ok and error <= success_tolerance)


def check_max_episode_steps(value: Any) -> int | None:
    """``None`` or an int >= 1 (the ``max_episode_steps`` constructor argument)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"max_episode_steps must be None or an int >= 1, got {value!r}")
    return int(value)


def time_limit_of(env: gym.Env) -> int | None:
    """``max_episode_steps`` of the outermost ``TimeLimit`` around ``env``, or None."""
    while isinstance(env, gym.Wrapper):
        if isinstance(env, gym.wrappers.TimeLimit):
            return int(env._max_episode_steps)
        env = env.env
    return None


class EpisodeHorizonMixin:
    """``episode_horizon``: the limit the failure penalty counts against (see the module
    docstring). Call :meth:`_init_episode_horizon` in ``__init__``."""

    #: the horizon without a TimeLimit or a constructor argument
    DEFAULT_HORIZON: int = 200

    def _init_episode_horizon(self, max_episode_steps: int | None) -> None:
        self._max_episode_steps = check_max_episode_steps(max_episode_steps)
        self._time_limit: int | None = None

    def set_time_limit(self, limit: int | None) -> None:
        """The ``TimeLimit`` in force around this env (set by :class:`EpisodeHorizon`)."""
        self._time_limit = check_max_episode_steps(limit)

    @property
    def episode_horizon(self) -> int:
        """Strides an episode lasts at most: the TimeLimit in force, else the
        constructor's ``max_episode_steps``, else ``DEFAULT_HORIZON``."""
        for value in (self._time_limit, self._max_episode_steps):
            if value is not None:
                return value
        return self.DEFAULT_HORIZON


class EpisodeHorizon(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Hands the ``TimeLimit`` below it to the unwrapped env (``set_time_limit``);
    otherwise transparent. ``gym.make`` applies it after ``TimeLimit``."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        limit = time_limit_of(env)
        spec = env.unwrapped.spec
        registered = gym.envs.registry.get(spec.id) if spec is not None else None
        if limit is None and registered is not None and registered.max_episode_steps:
            # gym.make(..., max_episode_steps=-1) leaves the TimeLimit out
            raise ValueError(
                f"max_episode_steps must be an int >= 1, got -1 (no TimeLimit): {spec.id}'s "
                f"failure penalty counts the strides a failure forfeits against the limit")
        setter = getattr(env.unwrapped, "set_time_limit", None)
        if setter is not None:
            setter(limit)


def refuse_copy(env: Any) -> None:
    """Raise the ``TypeError`` a copy or pickle of an env holding a simulator gets."""
    name = type(env).__name__
    raise TypeError(
        f"{name} cannot be pickled or deep-copied: it holds MuJoCo and Placo objects "
        f"(model, data, solver) that have no serialised form; create another one with "
        f"gym.make(...) and reset it with the same seed instead"
    )


def is_finite_number(value: Any) -> bool:
    """Whether ``value`` is a real number (not a bool) with a finite value."""
    return (not isinstance(value, bool) and isinstance(value, int | float | np.floating
                                                          | np.integer)
            and math.isfinite(value))


def number_arg(name: str, value: Any) -> float:
    """``value`` as a finite float; ``TypeError``/``ValueError`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise TypeError(f"{name} must be a number, got {value!r:.80}")
    try:
        out = float(value)
    except OverflowError:
        raise ValueError(f"{name} must be finite, got {value!r:.40}") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return out


def int_arg(name: str, value: Any, minimum: int, maximum: int | None = None) -> int:
    """``value`` as an int in [minimum, maximum] (bools refused), naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an int >= {minimum}, got {value!r:.80}")
    if value < minimum:
        raise ValueError(f"{name} must be an int >= {minimum}, got {value!r:.40}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be an int in [{minimum}, {maximum}], got {value!r:.40}")
    return int(value)


def speed_pair_arg(name: str, value: Any, v_max: float) -> tuple[float, float]:
    """``(low, high)`` speeds [m/s] with ``0 < low <= high <= v_max`` (the largest apex
    speed of the SLIP's energy): a band outside it holds no apex at all."""
    items = None
    if not isinstance(value, str | bytes | dict):
        try:
            items = list(value)
        except TypeError:
            items = None
    if items is None or len(items) != 2:
        raise TypeError(f"{name} must be a pair (low, high) of speeds, got {value!r:.80}")
    low, high = (number_arg(f"{name}[{i}]", v) for i, v in enumerate(items))
    if not 0.0 < low <= high <= v_max:
        raise ValueError(f"{name} must satisfy 0 < low <= high <= {v_max:.4g} m/s (the "
                         f"largest apex speed of the SLIP's energy), got {value!r}")
    return low, high


def check_seed(seed: Any) -> None:
    """``reset(seed=...)``: None or an int >= 0 (``TypeError``/``ValueError``)."""
    if seed is not None:
        int_arg("seed", seed, 0)


def check_options(options: Any, allowed: frozenset[str]) -> dict[str, Any]:
    """``reset(options=...)``: None or a mapping with only ``allowed`` keys."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise TypeError(f"options must be a dict or None, got {options!r:.80}")
    unknown = set(options) - allowed
    if unknown:
        raise ValueError(f"options: unknown reset option(s) {sorted(map(str, unknown))}; "
                         f"allowed: {sorted(allowed)}")
    return dict(options)


def real_action(action: Any, what: str, name: str = "action") -> np.ndarray:
    """``action`` as a float64 array when it holds only real numbers
    (:func:`~slip_gym.slip.return_map.as_real_array`), else a ``TypeError`` saying that
    ``name`` must be ``what``: strings, bytes and complex numbers are never converted."""
    try:
        return as_real_array(action, name)
    except TypeError:
        raise TypeError(f"{name} must be {what}, got {action!r:.80}") from None


def action_angle(action: Any) -> float:
    """The touchdown angle [rad] an action holds: one finite real number (an array of
    shape (1,), a 1-element sequence or a scalar); ``TypeError``/``ValueError`` naming
    it."""
    if type(action) is np.ndarray and action.shape == (1,) and action.dtype.kind == "f":
        angle = float(action[0])
    else:
        a = real_action(action, "one touchdown angle [rad]").reshape(-1)
        if a.size != 1:
            raise ValueError(f"action must hold one touchdown angle, got shape "
                             f"{np.shape(action)}")
        angle = float(a[0])
    if not math.isfinite(angle):
        raise ValueError(f"action: the touchdown angle must be finite, got {angle!r}")
    return angle


def task_config(
    params: SlipParams | str | Path,
    angle_min: Any,
    angle_max: Any,
    speed_range: Any,
    azimuth_max: Any = None,
) -> SlipConfig:
    """The env's operating region: a named set's bounds (``speed_range`` defaulting to its
    target band), or for a bare :class:`SlipParams` 62-74 degrees, 20 degrees of azimuth
    and 0.45-0.78 of ``max_apex_speed``, each overridden by the arguments given (checked:
    ``0 < angle_min < angle_max <= pi/2``, ``0 < azimuth_max < pi/2``,
    ``0 < low < high <= max_apex_speed``)."""
    if isinstance(params, SlipParams):
        p = params
        base = SlipConfig(name="custom", params=p, angle_min=math.radians(62.0),
                          angle_max=math.radians(74.0), speed_min=0.45 * p.max_apex_speed,
                          speed_max=0.78 * p.max_apex_speed)
    elif isinstance(params, str | Path):
        try:
            base = load_slip_config(params)
        except (ValueError, FileNotFoundError) as err:
            raise ValueError(f"params: {err}") from None
        p = base.params
    else:
        raise TypeError(f"params must be a SlipParams or the name of a SLIP set, got "
                        f"{params!r:.80}")
    angle_lo = base.angle_min if angle_min is None else number_arg("angle_min", angle_min)
    angle_hi = base.angle_max if angle_max is None else number_arg("angle_max", angle_max)
    if not 0.0 < angle_lo < angle_hi <= math.pi / 2:
        raise ValueError(f"need 0 < angle_min < angle_max <= pi/2, got angle_min="
                         f"{angle_lo!r}, angle_max={angle_hi!r}")
    psi_max = base.azimuth_max if azimuth_max is None else number_arg("azimuth_max",
                                                                        azimuth_max)
    if not 0.0 < psi_max < math.pi / 2:
        raise ValueError(f"azimuth_max must be in (0, pi/2), got {azimuth_max!r}")
    if speed_range is not None:
        starts = speed_pair_arg("speed_range", speed_range, p.max_apex_speed)
        if starts[0] == starts[1]:
            raise ValueError(f"speed_range must have low < high, got {speed_range!r}")
    else:
        starts = (base.target_min, base.target_max)
    return SlipConfig(name=base.name, params=p, angle_min=angle_lo, angle_max=angle_hi,
                      speed_min=starts[0], speed_max=starts[1], azimuth_max=psi_max,
                      heading_max=base.heading_max, template=base.template)


def check_task_options(
    cfg: SlipConfig,
    render_mode: Any,
    render_modes: list[str],
    target_hold_strides: Any,
    failure_penalty: Any,
    reachable_samples: Any,
    min_samples: int,
    target_band: Any,
    success_tolerance: Any = 0.0,
) -> tuple[float, float]:
    """Raise ``TypeError``/``ValueError`` naming the first bad option; returns the target
    band [m/s] as floats (default: ``cfg``'s start speeds).

    ``render_mode`` None or one of ``render_modes``; ``target_hold_strides`` an int >= 1;
    ``failure_penalty`` finite and >= 0; ``reachable_samples`` an int in
    [``min_samples``, 100000]; ``target_band`` None or speeds
    ``0 < low <= high <= max_apex_speed``; ``success_tolerance`` (the relative error of
    ``info["is_success"]``) finite and >= 0.
    """
    if render_mode is not None and not (isinstance(render_mode, str)
                                        and render_mode in render_modes):
        raise ValueError(f"render_mode must be None or one of {render_modes}, got "
                         f"{render_mode!r:.80}")
    int_arg("target_hold_strides", target_hold_strides, 1)
    if number_arg("failure_penalty", failure_penalty) < 0.0:
        raise ValueError(f"failure_penalty must be finite and >= 0, got {failure_penalty!r}")
    int_arg("reachable_samples", reachable_samples, min_samples, 100_000)
    if number_arg("success_tolerance", success_tolerance) < 0.0:
        raise ValueError(f"success_tolerance must be finite and >= 0, got {success_tolerance!r}")
    if target_band is None:
        return float(cfg.speed_min), float(cfg.speed_max)
    return speed_pair_arg("target_band", target_band, cfg.params.max_apex_speed)


def apex_speed_arg(value: Any, v_max: float) -> float:
    """``options['apex_speed']``: a speed [m/s] in ``[0, v_max]``."""
    v0 = number_arg("options['apex_speed']", value)
    if not 0.0 <= v0 <= v_max:
        raise ValueError(f"options['apex_speed'] must be in [0, {v_max:.6g}], got {v0!r}")
    return v0


def stride_rate(params: SlipParams, cfg: SlipConfig, angle_lo: float,
                angle_hi: float) -> float | None:
    """Strides per second ``1 / T`` of the template's stride that holds the middle of the
    start speeds ``cfg.speed_min``-``cfg.speed_max``
    (:func:`~slip_gym.slip.analysis.stride_period`), ``T`` rounded to the nearest frame
    time that moviepy writes every frame at (:func:`whole_frame_time`); None where none
    holds it."""
    period = stride_period(params, 0.5 * (cfg.speed_min + cfg.speed_max), angle_lo, angle_hi)
    return 1.0 / whole_frame_time(period) if math.isfinite(period) and period > 0 else None


def whole_frame_time(seconds: float) -> float:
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


def planar_spaces(cfg: SlipConfig) -> tuple[spaces.Box, spaces.Box]:
    """Observation ``Box([0, 0], [v_max, v_max])`` (apex speed, target speed [m/s],
    ``v_max = max_apex_speed`` rounded up to float32) and action
    ``Box(angle_min, angle_max, (1,))`` [rad], both float32."""
    v_high = np.nextafter(np.float32(cfg.params.max_apex_speed), np.float32(np.inf))
    observation = spaces.Box(low=np.zeros(2, np.float32), high=np.full(2, v_high, np.float32),
                             dtype=np.float32)
    action = spaces.Box(low=np.float32(cfg.angle_min), high=float32_angle_max(cfg.angle_max),
                        shape=(1,), dtype=np.float32)
    return observation, action


def float32_angle_max(angle_max: float) -> np.float32:
    """``angle_max`` [rad] as a float32 action bound, but never above ``pi/2``: float32
    rounds ``pi/2`` up, and an action clipped to that bound would be outside the
    touchdown angles every map accepts, ``(0, pi/2]`` (a failed stride, or an error on
    the robot, for an action inside the action space)."""
    high = np.float32(angle_max)
    limit = np.float32(math.pi / 2)
    if float(limit) > math.pi / 2:
        limit = np.nextafter(limit, np.float32(0.0))
    return min(high, limit)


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


class StrideTask(EpisodeHorizonMixin):
    """The task of a stride-level env, whatever world runs the stride: the target
    schedule, the reward terms and the success flag. A subclass calls
    :meth:`_init_task` in ``__init__`` and supplies ``_new_target(speed)``, the target
    drawn after an apex of forward speed ``speed``.

    Target schedule: ``options['target_schedule']`` gives one target per stride (the
    last one held); without it a target is drawn at reset and every
    ``target_hold_strides`` strides. Reward terms, end and ``is_success`` of a stride:
    :func:`score_stride` (``is_success``: every stride so far succeeded with
    ``e <= success_tolerance``).
    """

    #: The kind of template the env follows (:data:`~slip_gym.slip.template.TEMPLATE_KINDS`);
    #: an ``energy`` env holds its :class:`~slip_gym.slip.energy_policy.ApexHeightPolicy` as
    #: ``policy``.
    template_kind: ClassVar[str] = "planar"

    #: ``(name, Doc)`` of each observation and action component, in order (the bounds
    #: are the spaces')
    OBSERVATION_DOC: ClassVar[tuple[tuple[str, Doc], ...]] = PLANAR_OBSERVATION_DOC
    ACTION_DOC: ClassVar[tuple[tuple[str, Doc], ...]] = PLANAR_ACTION_DOC
    #: the ``info`` keys ``reset`` and ``step`` return, each with its unit and meaning
    RESET_INFO: ClassVar[Mapping[str, Doc]] = {}
    STEP_INFO: ClassVar[Mapping[str, Doc]] = {}
    #: the ``info`` keys whose sum is the reward
    REWARD_TERMS: ClassVar[tuple[str, ...]] = ("reward_tracking", "reward_failure")
    #: every ``info["status"]`` a stride can end with, and what it means
    STATUS_DOCS: ClassVar[Mapping[str, str]] = TEMPLATE_STATUS_DOCS

    def info_docs(self, at: str) -> Mapping[str, Doc]:
        """The ``info`` keys this env's ``reset`` (``at="reset"``) or ``step``
        (``at="step"``) returns, each with its unit and meaning (``RESET_INFO``,
        ``STEP_INFO``)."""
        if at == "reset":
            return self.RESET_INFO
        if at == "step":
            return self.STEP_INFO
        raise ValueError(f"at must be 'reset' or 'step', got {at!r:.40}")

    @property
    def template(self) -> Template:
        """The template this env follows (:mod:`slip_gym.slip.template`): its kind, SLIP
        parameters (and energy policy), with the action space's bounds and the SLIP set's
        speed bounds as its operating region."""
        low, high = self.action_space.low, self.action_space.high
        bounds = {"angle_min": float(low[0]), "angle_max": float(high[0]),
                  "speed_min": self.config.speed_min, "speed_max": self.config.speed_max}
        if self.template_kind == "spatial":
            bounds["azimuth_max"] = float(high[1])
            bounds["heading_max"] = self.config.heading_max
        return make_template(self.template_kind, self.slip_params,
                             policy=getattr(self, "policy", None)
                             if self.template_kind == "energy" else None, **bounds)

    def _init_task(self, cfg: SlipConfig, band: tuple[float, float], target_hold_strides: int,
                   failure_penalty: float, reachable_samples: int, success_tolerance: float,
                   render_mode: str | None) -> None:
        self.config = cfg
        self.slip_params: SlipParams = cfg.params
        self.target_band = band
        self.target_hold_strides = target_hold_strides
        self.failure_penalty = float(failure_penalty)
        self.reachable_samples = reachable_samples
        self.success_tolerance = float(success_tolerance)
        self.render_mode = render_mode
        p = cfg.params
        self._args = (p.mass, p.stiffness, p.rest_length, p.gravity, p.energy)
        self._strides = 0
        self._schedule: list[Any] | None = None
        self._all_within = True
        self._terminated = False  # a failed stride ended the episode

    def _new_target(self, speed: float) -> Any:
        raise NotImplementedError

    def _check_not_ended(self) -> None:
        """Refuse a step after a failed stride terminated the episode (Gymnasium's rule:
        once ``step`` returns ``terminated=True``, ``reset`` comes next): a
        ``RuntimeError`` naming the stride and its status."""
        if self._terminated:
            raise RuntimeError(f"the episode ended: stride {self._strides} failed and step() "
                               f"returned terminated=True; call reset() before step()")

    def render(self) -> Any:
        """The frame of ``render_mode`` (the subclass's ``_render()``); without a render
        mode, None and a warning."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        return self._render()

    def _render(self) -> Any:
        raise NotImplementedError

    def _next_target(self, speed: float) -> Any:
        """The target of the next stride, from an apex of forward speed ``speed``."""
        if self._schedule is not None:
            return self._schedule[min(self._strides, len(self._schedule) - 1)]
        if self._strides % self.target_hold_strides == 0:
            return self._new_target(speed)
        return self._target

    def _score_stride(self, ok: bool, error: float,
                      speed: float) -> tuple[float, float, float, bool, bool]:
        """:func:`score_stride` of this stride (relative error ``error``) in this episode;
        then the stride counted and, after a successful stride, the next target drawn
        from the apex speed ``speed``. Returns the score."""
        score = score_stride(ok, error, self._strides, self.episode_horizon,
                             self.failure_penalty, self.success_tolerance, self._all_within)
        self._all_within = score[4]
        self._strides += 1
        self._terminated = bool(score[3])  # a failed stride ended the episode
        if ok:
            self._target = self._next_target(speed)
        return score

    def _step_result(self, info: dict[str, Any], score: tuple[float, float, float, bool, bool]
                     ) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """``step``'s answer from the stride's :meth:`_score_stride`: ``info`` ends with
        the reward terms (unless it holds them already) and ``is_success``."""
        tracking, failure, reward, terminated, success = score
        info.update(reward_tracking=tracking, reward_failure=failure, is_success=success)
        return self._obs(), reward, terminated, False, info

    def _obs(self) -> Any:
        raise NotImplementedError


class PlanarStrideTask(StrideTask):
    """:class:`StrideTask` with the planar observation and action (:func:`planar_spaces`)
    and targets drawn uniformly from the speeds the template reaches from the apex speed
    with an angle in the action bounds, within ``target_band`` (when the two do not
    overlap, the reachable speed nearest the band): the task of ``SlipReturnMap-v0``
    and ``HumanoidRun-v*``."""

    def _init_planar(self, cfg: SlipConfig, band: tuple[float, float], target_hold_strides: int,
                     failure_penalty: float, reachable_samples: int, success_tolerance: float,
                     render_mode: str | None) -> None:
        self._init_task(cfg, band, target_hold_strides, failure_penalty, reachable_samples,
                        success_tolerance, render_mode)
        self._init_spaces(cfg)

    def _init_spaces(self, cfg: SlipConfig) -> tuple[float, float]:
        """The planar spaces, the action bounds and the state before a reset; returns the
        touchdown-angle bounds [rad] as the action space holds them."""
        self.observation_space, self.action_space = planar_spaces(cfg)
        self._angle_lo = float(self.action_space.low[0])
        self._angle_hi = float(self.action_space.high[0])
        self._apex_speed = math.nan
        self._target = math.nan
        return self._angle_lo, self._angle_hi

    def _target_interval(self, speed: float) -> tuple[float, float, bool]:
        return target_interval(speed, self._angle_lo, self._angle_hi, self.reachable_samples,
                               self._args, self.target_band)

    def _new_target(self, speed: float) -> float:
        return draw_target(self.np_random, self._target_interval(speed))

    def _obs(self) -> np.ndarray:
        """``[apex_speed, target_speed]`` (float32)."""
        return np.array([self._apex_speed, self._target], dtype=np.float32)

    def _clip_angle(self, action: Any) -> tuple[float, bool]:
        """The action's touchdown angle [rad] clipped to the action bounds, and whether it
        was outside them."""
        angle = action_angle(action)
        clipped = angle < self._angle_lo or angle > self._angle_hi
        return min(max(angle, self._angle_lo), self._angle_hi), clipped

    def _start_episode(self, options: dict[str, Any]) -> float:
        """Reset the task from checked reset ``options`` and return the start apex speed:
        ``apex_speed`` or one drawn uniformly from the start speeds among those from
        which the target band is reachable; the first target from
        ``target_schedule`` or drawn."""
        v_max = self.slip_params.max_apex_speed
        interval = None
        if "apex_speed" in options:
            v0 = apex_speed_arg(options["apex_speed"], v_max)
        else:
            v0, interval = draw_start(self.np_random,
                                      (self.config.speed_min, self.config.speed_max),
                                      self._target_interval)
        schedule = options.get("target_schedule")
        self._schedule = None if schedule is None else target_schedule_arg(schedule, v_max)
        self._apex_speed = v0
        self._strides = 0
        self._terminated = False
        if self._schedule is not None:
            self._target = self._schedule[0]
        else:
            self._target = draw_target(self.np_random, interval or self._target_interval(v0))
        self._all_within = True
        return v0

    def _stride_info(self, next_apex_speed: float, target: float,
                     angle: float) -> dict[str, Any]:
        """The first ``info`` keys of a stride (the stride ended, its target already
        advanced)."""
        return {"next_apex_speed": next_apex_speed, "target_speed": target,
                "next_target_speed": self._target, "touchdown_angle": angle}


def velocity_error(speed: Any, heading_change: Any, target_speed: Any,
                   target_heading_change: Any) -> Any:
    """``|v'_h - v*_h|`` [m/s]: the distance of the horizontal velocity vectors
    ``v' (cos dtheta, sin dtheta)`` and ``v* (cos dtheta*, sin dtheta*)`` (numpy-friendly)."""
    d = np.asarray(heading_change) - np.asarray(target_heading_change)
    # v'^2 + v*^2 - 2 v' v* cos(d), written as a sum of squares that stays >= 0
    sq = (np.asarray(speed) - target_speed) ** 2 + 4.0 * speed * target_speed * np.sin(0.5 * d) ** 2
    out = np.sqrt(sq)
    return float(out) if np.ndim(out) == 0 else out


#: The ``info`` keys of a stride on the spatial template that every spatial env returns
#: with the same meaning (``SlipReturnMap3D-v0``, ``HumanoidSteer-v0``)
SPATIAL_INFO: dict[str, Doc] = {
    "target_heading_change": Doc("rad", "target heading change `dtheta*` of this stride"),
    "next_target_heading_change": Doc("rad", "target heading change of the next stride"),
    "azimuth": Doc("rad", "the action's leg azimuth, clipped to the action bounds"),
    "stride_time": Doc("s", "apex-to-apex time of the stride (NaN where it failed)"),
    "velocity_error": Doc("m/s", "`abs(v'_h - v*_h)`, the distance of the horizontal "
                                 "velocity from its target (NaN on a failed stride)"),
    "speed_error": Doc("m/s", "`v' - v*` (NaN on a failed stride)"),
    "heading_error": Doc("rad", "`dtheta - dtheta*` wrapped to (-pi, pi] (NaN on a "
                                "failed stride)"),
}

class SpatialStrideTask(StrideTask):
    """:class:`StrideTask` with the spatial observation ``[apex_speed, target_speed,
    target_heading_change]`` and action ``[touchdown_angle, azimuth]`` of the 3D SLIP
    with steering, and targets ``(v*, dtheta*)`` drawn from what the template reaches
    from the apex speed with an action drawn from the action box (within ``target_band``
    and, where ``target_heading_max`` [rad] is set, with a turn of at most that; when none
    does, the one nearest to the band, its turn clipped): the task of
    ``SlipReturnMap3D-v0`` and ``HumanoidSteer-v0``. A subclass calls :meth:`_init_task`
    and :meth:`_init_spaces`."""

    template_kind: ClassVar[str] = "spatial"
    #: the largest turn per stride [rad] of a drawn target (None: any the action box reaches)
    target_heading_max: float | None = None

    OBSERVATION_DOC = (
        ("apex_speed", Doc("m/s", "horizontal speed at the flight apex")),
        ("target_speed", Doc("m/s", "the speed `v*` the next apex should have")),
        ("target_heading_change", Doc("rad", "the heading change `dtheta*` the stride "
                                             "should make, counter-clockwise from above")),
    )
    ACTION_DOC = (
        ("touchdown_angle", Doc("rad", "leg angle from the horizontal ground at touchdown")),
        ("azimuth", Doc("rad", "leg azimuth from the apex velocity, positive to the left")),
    )
    def _init_spaces(self, cfg: SlipConfig) -> tuple[float, float]:
        """The spatial spaces and the state before a reset; returns the touchdown-angle
        bounds [rad] as the action space holds them."""
        v_high = np.nextafter(np.float32(cfg.params.max_apex_speed), np.float32(np.inf))
        pi32 = np.float32(math.pi)
        self.observation_space = spaces.Box(
            low=np.array([0.0, 0.0, -pi32], np.float32),
            high=np.array([v_high, v_high, pi32], np.float32), dtype=np.float32,
        )
        self.action_space = spaces.Box(
            low=np.array([cfg.angle_min, -cfg.azimuth_max], np.float32),
            high=np.array([float32_angle_max(cfg.angle_max), cfg.azimuth_max], np.float32),
            dtype=np.float32,
        )
        self._lo = self.action_space.low.astype(np.float64)
        self._hi = self.action_space.high.astype(np.float64)
        self._apex_speed = math.nan
        self._heading = 0.0
        self._position = np.zeros(2)
        self._target = (math.nan, math.nan)
        # the stride rate is that of psi = 0, where the spatial stride is the planar one
        return float(self._lo[0]), float(self._hi[0])

    # -- schedule -----------------------------------------------------------------------

    def reachable_targets(self, speed: float, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` actions drawn uniformly from the action box (``np_random``) and the
        ``(n, 2)`` array of the (v', dtheta) they reach from ``speed`` (NaN rows where
        the stride fails)."""
        actions = self.np_random.uniform(self._lo, self._hi, size=(n, 2))
        v_next = np.empty(n)
        dtheta = np.empty(n)
        codes = np.empty(n, np.int8)
        _dyn3.return_map_3d_batch(np.full(n, float(speed)), actions[:, 0].copy(),
                                  actions[:, 1].copy(), *self._args, v_next, dtheta, codes)
        return actions, np.column_stack([v_next, dtheta])

    def _draw_target(self, speed: float) -> tuple[float, float]:
        _actions, reach = self.reachable_targets(speed, self.reachable_samples)
        band_lo, band_hi = self.target_band
        ok = np.isfinite(reach[:, 0])
        inside = ok & (reach[:, 0] >= band_lo) & (reach[:, 0] <= band_hi)
        limit = self.target_heading_max
        if limit is not None:
            inside &= np.abs(reach[:, 1]) <= limit
        if inside.any():
            v, d = reach[np.flatnonzero(inside)[0]]
            return float(v), float(d)
        if ok.any():
            gap = np.where(ok, np.maximum(band_lo - reach[:, 0], reach[:, 0] - band_hi), np.inf)
            v, d = reach[int(np.argmin(gap))]
            if limit is not None:
                d = min(max(d, -limit), limit)
            return float(v), float(d)
        return float(min(max(speed, band_lo), band_hi)), 0.0

    def _new_target(self, speed: float) -> tuple[float, float]:
        return self._draw_target(speed)

    # -- gymnasium API ------------------------------------------------------------------

    def _obs(self) -> np.ndarray:
        return np.array([self._apex_speed, *self._target], dtype=np.float32)

    def _parse_schedule(self, schedule: Any) -> list[tuple[float, float]]:
        """``options['target_schedule']``: non-empty ``(speed, heading_change)`` pairs."""
        name = "options['target_schedule']"
        v_max = self.slip_params.max_apex_speed
        try:
            if isinstance(schedule, str | bytes | dict):
                raise TypeError
            arr = np.asarray(schedule, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            raise TypeError(f"{name} must be a sequence of (speed, heading_change) pairs, got "
                            f"{schedule!r:.80}") from None
        if arr.size == 0 or arr.size % 2 or not (
            np.all(np.isfinite(arr)) and np.all(arr.reshape(-1, 2)[:, 0] > 0.0)
            and np.all(arr.reshape(-1, 2)[:, 0] <= v_max)
            and np.all(np.abs(arr.reshape(-1, 2)[:, 1]) <= math.pi)
        ):
            raise ValueError(
                f"{name} must be non-empty (speed, heading_change) pairs with speeds in "
                f"(0, {v_max:.6g}] and |heading_change| <= pi, got {schedule!r:.80}"
            )
        return [(float(v), float(d)) for v, d in arr.reshape(-1, 2)]

    def _parse_action(self, action: Any) -> tuple[float, float]:
        a = real_action(action, "[touchdown_angle, azimuth] [rad]").reshape(-1)
        if a.size != 2:
            raise ValueError(
                f"action must hold [touchdown_angle, azimuth], got shape {np.shape(action)}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()!r}")
        return float(a[0]), float(a[1])

    def _start_episode(self, options: dict[str, Any]) -> float:
        """Reset the task from checked reset ``options`` and return the start apex speed:
        ``apex_speed`` (else drawn uniformly from the start speeds), ``heading`` [rad]
        (default 0) and the first target (``target_schedule``, else drawn)."""
        if "apex_speed" in options:
            v0 = apex_speed_arg(options["apex_speed"], self.slip_params.max_apex_speed)
        else:
            v0 = float(self.np_random.uniform(self.config.speed_min, self.config.speed_max))
        heading = number_arg("options['heading']", options.get("heading", 0.0))
        schedule = options.get("target_schedule")
        self._schedule = None if schedule is None else self._parse_schedule(schedule)
        self._apex_speed = v0
        self._heading = float(wrap_angle(heading))
        self._strides = 0
        self._terminated = False
        self._target = self._schedule[0] if self._schedule else self._draw_target(v0)
        self._all_within = True
        return v0

    def _clip_action(self, action: Any) -> tuple[float, float, bool]:
        """The action's touchdown angle and azimuth [rad] clipped to the action bounds,
        and whether either was outside them."""
        angle, azimuth = self._parse_action(action)
        lo, hi = self._lo, self._hi
        clipped = not (lo[0] <= angle <= hi[0] and lo[1] <= azimuth <= hi[1])
        return (min(max(angle, lo[0]), hi[0]), min(max(azimuth, lo[1]), hi[1]), clipped)


class TemplateStrideEnv(StrideTask, gym.Env):
    """A stride-level env whose strides the SLIP template runs (``SlipReturnMap-v0``,
    ``SlipReturnMap3D-v0``, ``SlipReturnMapEnergy-v0``): its constructor, the checks of
    its arguments and its ``render_fps`` (none for an env without render modes). A
    subclass supplies ``_init_spaces(cfg)`` (its spaces and the state before a reset;
    returns the touchdown-angle bounds) and, where its operating region has more bounds
    than the touchdown angle's, ``_task_config``.

    Args:
        params: a :class:`SlipParams`, or the name (or YAML path) of a set in
            ``configs/slip/`` whose bounds then give the defaults below.
        angle_min, angle_max: touchdown-angle bounds [rad]. Default: the named config's,
            or 62 and 74 degrees for a bare ``SlipParams``.
        speed_range: (low, high) apex speeds [m/s] a reset starts from. Default: the
            config's ``target_min``/``target_max`` (3.1 and 5.1 m/s for ``human``: the
            speeds some angle can hold), or 0.45 and 0.78 of ``params.max_apex_speed``
            for a bare ``SlipParams``.
        target_band: (low, high) [m/s] the drawn target speeds must lie in; default
            ``speed_range``.
        target_hold_strides: K, strides each drawn target is held for.
        failure_penalty: cost of each stride forfeited by a failure.
        reachable_samples: samples of the action bounds that find the reachable targets
            (at least ``MIN_REACHABLE_SAMPLES``); None: ``REACHABLE_SAMPLES``.
        success_tolerance: the relative tracking error every stride of a successful
            episode stays within (``info["is_success"]``).
        render_mode: ``None`` or ``"rgb_array"`` (draws the last stride). One frame per
            stride, so ``metadata["render_fps"]`` is this instance's strides per second:
            ``1 / T`` with ``T`` the apex-to-apex time of the straight stride that holds
            the middle of ``speed_range`` (:func:`~slip_gym.slip.analysis.stride_period`),
            and ``RecordVideo`` plays in simulated time at that speed (strides at other
            speeds last longer or shorter than a frame).
        max_episode_steps: the episode horizon of the failure penalty when no
            ``TimeLimit`` is around the env (``gym.make`` applies one and that one counts).

    Bad arguments raise a ``TypeError`` or ``ValueError`` naming them.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 2}
    DEFAULT_HORIZON = 200
    #: ``reachable_samples`` by default, and the fewest accepted
    REACHABLE_SAMPLES: ClassVar[int] = 9
    MIN_REACHABLE_SAMPLES: ClassVar[int] = 2

    def __init__(
        self,
        params: SlipParams | str = "human",
        angle_min: float | None = None,
        angle_max: float | None = None,
        speed_range: tuple[float, float] | None = None,
        target_band: tuple[float, float] | None = None,
        target_hold_strides: int = 5,
        failure_penalty: float = 1.0,
        reachable_samples: int | None = None,
        success_tolerance: float = 0.02,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        self._init_episode_horizon(max_episode_steps)
        cfg = self._task_config(params, angle_min, angle_max, speed_range)
        if reachable_samples is None:
            reachable_samples = self.REACHABLE_SAMPLES
        band = check_task_options(cfg, render_mode, self.metadata["render_modes"],
                                  target_hold_strides, failure_penalty, reachable_samples,
                                  self.MIN_REACHABLE_SAMPLES, target_band,
                                  success_tolerance=success_tolerance)
        self._init_task(cfg, band, target_hold_strides, failure_penalty, reachable_samples,
                        success_tolerance, render_mode)
        angle_lo, angle_hi = self._init_spaces(cfg)
        # an env that draws nothing has no frame rate
        rate = (stride_rate(self.slip_params, cfg, angle_lo, angle_hi)
                if self.metadata["render_modes"] else None)
        if rate is not None:
            self.metadata = {**self.metadata, "render_fps": rate}
        self._last_stride: tuple[Any, ...] | None = None

    def _task_config(self, params: SlipParams | str, angle_min: Any, angle_max: Any,
                     speed_range: Any) -> SlipConfig:
        """The operating region (:func:`task_config`)."""
        return task_config(params, angle_min, angle_max, speed_range)

    def _init_spaces(self, cfg: SlipConfig) -> tuple[float, float]:
        raise NotImplementedError
