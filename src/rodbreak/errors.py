"""The error a parameter outside its allowed range raises, and the range checks every module uses."""

from __future__ import annotations

import math


class ParameterError(ValueError):
    """A parameter is outside its allowed range; the message names it and the range."""


def require_positive(name: str, value: float, unit: str = "") -> float:
    """Return float(value) or raise ParameterError if it is not finite and > 0."""
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ParameterError(f"{name} must be > 0{(' ' + unit) if unit else ''}, got {value!r}")
    return value


def require_nonnegative(name: str, value: float, unit: str = "") -> float:
    """Return float(value) or raise ParameterError if it is not finite and >= 0."""
    value = float(value)
    if not math.isfinite(value) or value < 0.0:
        raise ParameterError(f"{name} must be >= 0{(' ' + unit) if unit else ''}, got {value!r}")
    return value
