"""Checks of measured arrays: finite, positive, one value per sample."""

from __future__ import annotations

import numpy as np

from ...errors import ParameterError


def positive_array(name: str, values, unit: str) -> np.ndarray:
    """values as a 1-D float array (n,) [unit], ParameterError unless all finite and > 0."""
    array = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    if array.size == 0 or not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise ParameterError(f"{name} must be a non-empty array of finite values > 0 {unit}")
    return array


def finite_array(name: str, values, unit: str) -> np.ndarray:
    """values as a 1-D float array (n,) [unit], ParameterError unless all finite."""
    array = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    if array.size == 0 or not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be a non-empty array of finite values {unit}")
    return array


def same_size(name: str, array: np.ndarray, size: int) -> None:
    """ParameterError unless array has the given size."""
    if array.size != size:
        raise ParameterError(f"{name} must have one value per sample ({size}), got {array.size}")


def sample_stderr(name: str, stderr, size: int, unit: str) -> np.ndarray | None:
    """Per-sample standard errors (n,) [unit] from a scalar or array, or None for 'estimate from the scatter'."""
    if stderr is None:
        return None
    array = positive_array(name, stderr, unit)
    if array.size == 1:
        array = np.full(size, array[0])
    same_size(name, array, size)
    return array
