"""Tiny task functions for tests/test_sweep.py, importable as "sweep_tasks:<name>" by worker processes."""

from __future__ import annotations

import json
import os
import time
from collections import Counter

import numpy as np

LOG_ENV = "SWEEP_TASKS_LOG"
FAIL_AT = 3
CRASH_AT = 2
_calls: Counter = Counter()


def _log_completion(point: dict) -> None:
    """Append one line {"x", "pid"} to the file named by $SWEEP_TASKS_LOG (if set)."""
    log_file = os.environ.get(LOG_ENV)
    if log_file:
        with open(log_file, "a") as handle:
            handle.write(json.dumps({"x": point["x"], "pid": os.getpid()}) + "\n")


def square(point: dict) -> dict:
    """x^2 and 2x after sleeping point["sleep"] seconds (default 0)."""
    time.sleep(point.get("sleep", 0.0))
    return {"square": point["x"] ** 2, "double": 2 * point["x"]}


def logged_square(point: dict) -> dict:
    """square(point), then a completion line in the log, just before returning."""
    result = square(point)
    _log_completion(point)
    return result


def failing_square(point: dict) -> dict:
    """square(point), but ValueError for x == FAIL_AT."""
    if point["x"] == FAIL_AT:
        raise ValueError(f"x = {FAIL_AT} is cursed")
    return square(point)


def crashing_square(point: dict) -> dict:
    """square(point), but the process dies (os._exit, like a segfault) for x == CRASH_AT."""
    if point["x"] == CRASH_AT:
        os._exit(7)
    return square(point)


def flaky_square(point: dict) -> dict:
    """square(point), after raising on the first point["failures"] calls for this x in this process."""
    _calls[point["x"]] += 1
    if _calls[point["x"]] <= point["failures"]:
        raise RuntimeError(f"flaky failure {_calls[point['x']]} for x = {point['x']}")
    return square(point)


def numpy_result(point: dict) -> dict:
    """Results in numpy types (an int64, a float64 and an array)."""
    x = np.int64(point["x"])
    return {"cube": x ** 3, "root": np.sqrt(np.float64(x)), "digits": np.arange(x)}


def not_a_dict(point: dict) -> list:
    """A bad task: returns a list."""
    return [point["x"]]
