"""Argument checks shared by every layer: each raises a ValueError that names the
argument, the value and what is allowed."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any

import numpy as np

INT_TYPES = (int, np.integer)


def check_choice(name: str, value: Any, allowed: tuple | list) -> None:
    """Raise a ValueError naming ``value`` and the allowed values if it is not one."""
    if value not in allowed:
        raise ValueError(f"{name}={value!r} is not allowed; choose one of {list(allowed)}")


def check_int_range(name: str, value: Any, lo: int, hi: int) -> int:
    """Return ``value`` as int if it is an integer in [lo, hi], else raise ValueError."""
    if isinstance(value, bool) or not isinstance(value, INT_TYPES):
        raise ValueError(f"{name}={value!r} must be an integer in [{lo}, {hi}]")
    if not lo <= value <= hi:
        raise ValueError(f"{name}={value!r} is out of range; allowed: integers in [{lo}, {hi}]")
    return int(value)


def check_positive(name: str, value: Any, *, allow_none: bool = False, unit: str = "") -> float | None:
    """Return ``value`` as a float if it is a positive finite number, else ValueError."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and value > 0):
        raise ValueError(f"{name}={value!r} must be a positive finite number{' of ' + unit if unit else ''}")
    return float(value)


def check_vector(name: str, value: Any, n: int, what: str) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``n`` finite floats, else ValueError naming it."""
    try:
        vals = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be {n} numbers ({what})") from None
    if len(vals) != n:
        raise ValueError(f"{name}={value!r} must have {n} values ({what}), got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{name}={value!r} must be finite ({what})")
    return vals


def check_probability(name: str, value: Any) -> float:
    """Return ``value`` as a float if it is a probability in [0, 1], else ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not 0.0 <= float(value) <= 1.0:
        raise ValueError(f"{name}={value!r} must be a probability in [0, 1]")
    return float(value)


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse ``type=`` for integer flags: the text as an int >= ``minimum``, else an
    ``argparse.ArgumentTypeError`` that the parser prints as one line, e.g.
    ``argument --episodes: -5 is not an integer >= 1`` (the one wording of the check for
    every command-line tool)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"{text} is not an integer >= {minimum}")
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse
