"""``slip_gym/HumanoidRun-v1``: the G1 running on the momentum-aware whole-body QP.

The task of ``HumanoidRun-v0`` (observation ``[apex_speed, target_speed]``, action
``[touchdown_angle]``, reward terms, statuses, targets and every ``info`` key, see
:mod:`slip_gym.envs.humanoid_run_v0`), with the robot controlled by
:class:`~slip_gym.controllers.momentum_wbc.MomentumWbc` from
``configs/humanoid/g1_run_v1.yaml``: a QP that regulates the centroidal angular
momentum (CAM) and weighs the sole moments per axis, so the momentum left at lift-off
is removed through the centre of pressure instead of pulling the CoM off the template.
The template and the bounds are the SLIP set ``configs/slip/g1_v1.yaml`` (v0's
``g1.yaml`` with 3 J more energy and touchdown angles up to 87 deg); agents are built or
trained for it with ``--params g1_v1``.

Added ``info`` keys per stride: ``angular_momentum_touchdown`` and
``angular_momentum_liftoff``, the CAM vector [kg m^2/s] about the CoM in world axes at
the controller's touchdown and lift-off of that stride (NaN where the stride did not
get there).

Pushes for robustness tests::

    env.reset(options={"pushes": [{"stride": 5, "time": 0.05, "impulse": [10, 0, 0]}]})

applies the impulse [N s] (world frame) to the pelvis as a constant force over
:data:`~slip_gym.controllers.running.PUSH_DURATION` (0.1 s), starting ``time`` [s]
after the apex that starts stride ``stride`` (0-based); a push may outlast its stride.
``info["push_impulse"]`` is the total impulse of the pushes scheduled for that stride.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from slip_gym.config import CONFIG_DIR
from slip_gym.envs.humanoid_run_v0 import HumanoidRunEnv
from slip_gym.envs.stride_task import check_options, check_seed
from slip_gym.slip.params import SlipParams

__all__ = ["HumanoidRunV1Env", "parse_pushes"]

_PUSH_KEYS = {"stride", "time", "impulse"}
_RESET_OPTIONS = frozenset({"apex_speed", "target_schedule", "pushes"})


def parse_pushes(pushes: Any) -> list[tuple[int, float, np.ndarray]]:
    """Check a ``pushes`` reset option and return ``(stride, time, impulse)`` tuples.

    Raises:
        ValueError: naming the push and the field that is not a non-negative integer
            stride, a finite non-negative time [s] or three finite impulse components.
    """
    if isinstance(pushes, str | bytes | Mapping) or not isinstance(pushes, Sequence):
        raise ValueError(f"pushes must be a list of dicts, got {pushes!r}")
    out = []
    for i, push in enumerate(pushes):
        if not isinstance(push, Mapping):
            raise ValueError(f"pushes[{i}] must be a dict with {sorted(_PUSH_KEYS)}, "
                             f"got {push!r}")
        keys = set(push)
        if keys != _PUSH_KEYS:
            raise ValueError(f"pushes[{i}] must have exactly the keys {sorted(_PUSH_KEYS)}, "
                             f"got {sorted(map(str, keys))}")
        stride = push["stride"]
        if isinstance(stride, bool) or not isinstance(stride, int | np.integer) or stride < 0:
            raise ValueError(f"pushes[{i}].stride must be an integer >= 0, got {stride!r}")
        t = push["time"]
        if isinstance(t, bool) or not isinstance(t, int | float | np.number) or not (
                math.isfinite(float(t)) and float(t) >= 0.0):
            raise ValueError(f"pushes[{i}].time must be a finite number >= 0 [s], got {t!r}")
        try:
            impulse = np.asarray(push["impulse"], dtype=float)
        except (TypeError, ValueError):
            impulse = None
        if impulse is None or impulse.shape != (3,) or not np.all(np.isfinite(impulse)):
            raise ValueError(f"pushes[{i}].impulse must be three finite numbers [N s], "
                             f"got {push['impulse']!r}")
        out.append((int(stride), float(t), impulse))
    return out


class HumanoidRunV1Env(HumanoidRunEnv):
    """The G1 running stride by stride on the momentum-aware QP (module docstring).

    Args: as :class:`~slip_gym.envs.humanoid_run_v0.HumanoidRunEnv` (every keyword,
    ``max_episode_steps`` included, is passed on); ``run_config`` defaults to
    ``configs/humanoid/`` :attr:`RUN_CONFIG` and must configure a ``momentum_wbc``,
    ``params`` to :attr:`PARAMS`. Like v0
    it cannot be pickled or deep-copied (a ``TypeError`` says why).
    """

    #: see :attr:`HumanoidRunEnv.stride_time_ratio`: measured with deadbeat over default
    #: episodes (seeds 0-3, 240 strides)
    stride_time_ratio = 1.003

    #: the run config (in ``configs/humanoid/``) and the SLIP set when none is given
    RUN_CONFIG = "g1_run_v1.yaml"
    PARAMS = "g1_v1"

    def __init__(
        self,
        run_config: str | Path | None = None,
        params: str | Path | SlipParams | None = None,
        **kwargs: Any,
    ) -> None:
        path = CONFIG_DIR / "humanoid" / self.RUN_CONFIG if run_config is None else run_config
        params = self.PARAMS if params is None else params
        super().__init__(run_config=path, params=params, **kwargs)
        if self.run_config.humanoid.momentum is None:
            raise ValueError(f"run config {path} has no momentum_wbc section: "
                             "HumanoidRun-v1 runs on the momentum-aware QP")
        self._pushes: list[tuple[int, float, np.ndarray]] = []
        self._setup(path, params)

    def _setup(self, run_config: str | Path, params: str | Path | SlipParams) -> None:
        """What a later version checks and builds on the env once it is built, from the
        ``run_config`` path and the ``params`` it was given (nothing for v1)."""

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """As v0, plus the ``pushes`` option (see the module docstring)."""
        check_seed(seed)
        options = check_options(options, _RESET_OPTIONS)
        pushes = parse_pushes(options.pop("pushes")) if "pushes" in options else []
        obs, info = super().reset(seed=seed, options=options)
        self._pushes = pushes
        self.runner.pushes = list(pushes)
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        index = self._strides
        obs, reward, terminated, truncated, info = super().step(action)
        stride = self.runner.strides[-1]
        info["angular_momentum_touchdown"] = np.asarray(stride.angular_momentum_touchdown,
                                                        dtype=float).copy()
        info["angular_momentum_liftoff"] = np.asarray(stride.angular_momentum_liftoff,
                                                      dtype=float).copy()
        info["push_impulse"] = sum((p[2] for p in self._pushes if p[0] == index),
                                   np.zeros(3))
        return obs, reward, terminated, truncated, info
