"""Outcome of one stride of the SLIP return map."""

from __future__ import annotations

from enum import StrEnum

import numpy as np

__all__ = ["STATUS_NAMES", "Status", "status_names"]


class Status(StrEnum):
    """Why a stride ended where it did. A ``StrEnum``: ``Status.OK == "ok"``.

    - ``ok``: the mass left the ground and reached the next apex.
    - ``no_touchdown``: the apex is not above the touchdown height ``l0 sin(angle)``.
    - ``fall``: the mass reached the ground in stance (or never lifted off).
    - ``no_flight``: the leg reached its rest length without upward velocity.
    - ``backward``: the forward velocity at lift-off is negative.
    - ``invalid_state``: NaN/inf input, negative speed, a speed above the energy's
      maximum, or an angle outside (0, pi/2].
    """

    OK = "ok"
    NO_TOUCHDOWN = "no_touchdown"
    FALL = "fall"
    NO_FLIGHT = "no_flight"
    BACKWARD = "backward"
    INVALID_STATE = "invalid_state"


#: Status names indexed by the integer codes of :mod:`slip_gym.slip.dynamics`.
STATUS_NAMES: tuple[str, ...] = tuple(s.value for s in Status)
_NAME_ARRAY = np.array(STATUS_NAMES)


def status_names(codes: np.ndarray) -> np.ndarray:
    """Integer status codes -> array of status strings (same shape)."""
    return _NAME_ARRAY[np.asarray(codes, dtype=np.intp)]
