"""What every stride-level environment shares: its operating region (:func:`task_config`),
the episode horizon behind the failure penalty, the stride outcomes that end an episode,
and the checks of constructor arguments, task options, reset options and actions (every
bad value a ``TypeError`` or ``ValueError`` naming the argument).

A failed stride forfeits the rest of the episode, so it costs::

    reward_failure = -failure_penalty * n_left,   n_left = max(1, H - strides_before)

with ``H`` the episode limit *in force*: the ``TimeLimit`` that ``gym.make`` applied
(``max_episode_steps=`` of the call, else the registered one), which
:class:`EpisodeHorizon` (registered as an additional wrapper of the slip_gym envs)
hands to the unwrapped env; without a ``TimeLimit`` (a directly constructed env), the
env's ``max_episode_steps`` constructor argument, else its default. So ending an
episode early never pays, whatever the limit. ``SlipReturnMap-v0`` also has a
``vector_entry_point``, beside which ``gymnasium.make_vec`` refuses additional wrappers:
its registration is a :class:`HorizonSpec`, which ``gym.make`` applies with
``EpisodeHorizon`` and ``make_vec`` copies without it (its vector env counts against
its own ``max_episode_steps``).

A stride whose next apex has a negative forward speed went backward: it ends the
episode with status ``backward`` (:func:`stride_status`), as on the SLIP template,
where such a stride has no next apex in the running direction.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec

from slip_gym.config import SlipConfig, load_slip_config
from slip_gym.slip.params import SlipParams
from slip_gym.slip.status import Status

__all__ = [
    "EpisodeHorizon",
    "EpisodeHorizonMixin",
    "HorizonSpec",
    "action_angle",
    "check_max_episode_steps",
    "check_options",
    "check_seed",
    "check_task_options",
    "forfeited_strides",
    "int_arg",
    "is_finite_number",
    "number_arg",
    "refuse_copy",
    "speed_pair_arg",
    "stride_status",
    "task_config",
    "time_limit_of",
]


def stride_status(status: str, next_apex_speed: float) -> str:
    """The stride's status with a backward stride named as one: ``backward`` when the
    stride was otherwise ``ok`` but its next apex speed [m/s] is negative."""
    if status == Status.OK and next_apex_speed < 0.0:
        return Status.BACKWARD.value
    return status


def forfeited_strides(horizon: int, strides_before: int) -> int:
    """Strides a failure at stride ``strides_before + 1`` forfeits, itself included:
    ``max(1, horizon - strides_before)``."""
    return max(1, int(horizon) - int(strides_before))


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

    def failure_reward(self, failure_penalty: float, strides_before: int) -> float:
        """``-failure_penalty * n_left`` for a failure after ``strides_before`` strides."""
        return -failure_penalty * forfeited_strides(self.episode_horizon, strides_before)


class EpisodeHorizon(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Hands the ``TimeLimit`` below it to the unwrapped env (``set_time_limit``);
    otherwise transparent. ``gym.make`` applies it after ``TimeLimit``."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        setter = getattr(env.unwrapped, "set_time_limit", None)
        if setter is not None:
            setter(time_limit_of(env))


@dataclasses.dataclass
class HorizonSpec(EnvSpec):
    """The registration of an env with both :class:`EpisodeHorizon` (an additional
    wrapper, so that ``gym.make(id, max_episode_steps=H)`` counts the failure penalty
    against ``H``) and a ``vector_entry_point``, beside which ``gymnasium.make_vec``
    refuses additional wrappers. ``make_vec`` works on a deep copy of the spec, so a
    deep copy leaves ``EpisodeHorizon`` out (a plain :class:`EnvSpec`): the vector env
    counts against its own ``max_episode_steps``, and the sync and async envs of
    ``make_vec`` against the registered limit unless ``wrappers=[EpisodeHorizon]`` is
    given. ``gym.make`` takes the registered spec itself and applies it."""

    def __deepcopy__(self, memo: dict[int, Any]) -> EnvSpec:
        fields = {f.name: copy.deepcopy(getattr(self, f.name), memo)
                  for f in dataclasses.fields(EnvSpec) if f.init}
        fields["additional_wrappers"] = tuple(
            w for w in fields["additional_wrappers"] if w.name != "EpisodeHorizon")
        return EnvSpec(**fields)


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


def action_angle(action: Any) -> float:
    """The touchdown angle [rad] an action holds: one finite number (an array of shape
    (1,), a 1-element sequence or a scalar); ``TypeError``/``ValueError`` naming it."""
    if type(action) is np.ndarray and action.shape == (1,) and action.dtype.kind == "f":
        angle = float(action[0])
    else:
        try:
            a = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError, OverflowError):
            raise TypeError(f"action must be one touchdown angle [rad], got {action!r:.80}"
                            ) from None
        if a.size != 1 or action is None:
            raise ValueError(f"action must hold one touchdown angle, got shape "
                             f"{np.shape(action)}" if action is not None else
                             "action must hold one touchdown angle, got None")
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
                      speed_min=starts[0], speed_max=starts[1], azimuth_max=psi_max)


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
