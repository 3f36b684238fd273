"""Sub-commands of ``slip-gym``: one module per command, each with ``register(subparsers)``.

The argument types below turn a bad number into argparse's one-line usage error.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from slip_gym.config import CEILING_COSTS, CEILINGS, cost_estimate

__all__ = ["check_list", "count", "finite_float", "non_negative_int", "port", "positive_float",
           "positive_int"]


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1."""
    value = _int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def count(ceiling: str, minimum: int = 1) -> Callable[[str], int]:
    """An integer from ``minimum`` to ``CEILINGS[ceiling]``
    (:data:`~slip_gym.config.CEILINGS`); a larger one is refused with an estimate of
    what it would take where the ceiling has a cost (:data:`~slip_gym.config.CEILING_COSTS`)."""
    limit = CEILINGS[ceiling]
    cost = CEILING_COSTS.get(ceiling)

    def parse(text: str) -> int:
        value = _int(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        if value > limit:
            estimate = "" if cost is None else f": {cost_estimate(value, cost)}"
            raise argparse.ArgumentTypeError(f"must be at most {limit}, got {value}{estimate}")
        return value

    parse.__name__ = "count"
    return parse


def check_list(values: list, ceiling: str, option: str) -> None:
    """Refuse (``ValueError`` naming ``option``) a list option longer than
    ``CEILINGS[ceiling]``."""
    if len(values) > CEILINGS[ceiling]:
        raise ValueError(f"{option}: at most {CEILINGS[ceiling]} values, got {len(values)}")


def non_negative_int(text: str) -> int:
    """An integer >= 0."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def finite_float(text: str) -> float:
    """A finite number."""
    return _float(text)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {value:g}")
    return value


def port(text: str) -> int:
    """A TCP port, 1-65535."""
    value = _int(text)
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must be a port in 1-65535, got {value}")
    return value
