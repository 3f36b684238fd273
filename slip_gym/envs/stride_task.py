"""What every stride-level environment shares: the episode horizon behind the failure
penalty, and the stride outcomes that end an episode.

A failed stride forfeits the rest of the episode, so it costs::

    reward_failure = -failure_penalty * n_left,   n_left = max(1, H - strides_before)

with ``H`` the episode limit *in force*: the ``TimeLimit`` that ``gym.make`` applied
(``max_episode_steps=`` of the call, else the registered one), which
:class:`EpisodeHorizon` (registered as an additional wrapper of every slip_gym env)
hands to the unwrapped env; without a ``TimeLimit`` (a directly constructed env), the
env's ``max_episode_steps`` constructor argument, else its default. So ending an
episode early never pays, whatever the limit.

A stride whose next apex has a negative forward speed went backward: it ends the
episode with status ``backward`` (:func:`stride_status`), as on the SLIP template,
where such a stride has no next apex in the running direction.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym

from slip_gym.slip.status import Status

__all__ = [
    "EpisodeHorizon",
    "EpisodeHorizonMixin",
    "check_max_episode_steps",
    "forfeited_strides",
    "is_finite_number",
    "refuse_copy",
    "stride_status",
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
    return (not isinstance(value, bool) and isinstance(value, int | float)
            and math.isfinite(value))
