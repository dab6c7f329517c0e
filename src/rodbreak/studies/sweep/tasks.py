"""Tasks of a sweep: a module-level callable ``task(point: dict) -> dict`` named by its import
path "package.module:function", so that worker processes and a resumed sweep find it, and the
record of one point run by it (status, result or error, wall time [s], attempts, worker).
"""

from __future__ import annotations

import importlib
import json
import os
import socket
import time
import traceback
from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

from ...errors import ParameterError
from .points import plain

Task = Callable[[dict], dict]
Record = dict[str, Any]


@lru_cache(maxsize=None)
def load_task(path: str) -> Task:
    """The callable at an import path "package.module:function"."""
    module_name, _, qualname = path.partition(":")
    if not module_name or not qualname:
        raise ParameterError(f"task must be an import path 'package.module:function', got {path!r}")
    try:
        obj = importlib.import_module(module_name)
    except ImportError as exc:
        raise ParameterError(f"task module {module_name!r} cannot be imported: {exc}") from None
    for attr in qualname.split("."):
        if not hasattr(obj, attr):
            raise ParameterError(f"task {path!r}: {module_name} has no attribute {qualname!r}")
        obj = getattr(obj, attr)
    if not callable(obj):
        raise ParameterError(f"task {path!r} is not callable")
    return obj


def task_path(task: str | Task) -> str:
    """The import path "module:qualname" of a task given as a module-level callable or a path string."""
    if isinstance(task, str):
        path = task.strip()
        if ":" not in path:
            module, _, name = path.rpartition(".")
            path = f"{module}:{name}"
        load_task(path)
        return path
    module, qualname = getattr(task, "__module__", None), getattr(task, "__qualname__", None)
    if not callable(task) or not module or not qualname or "<" in qualname:
        raise ParameterError(f"task must be a module-level function or 'package.module:function', got {task!r}")
    if module == "__main__":
        raise ParameterError(f"task {qualname} is defined in __main__, which worker processes and a resumed "
                             "sweep cannot import; move it into a module and pass it or 'module:function'")
    path = f"{module}:{qualname}"
    if load_task(path) is not task:
        raise ParameterError(f"task {path} does not import back as the same object; pass a module-level function")
    return path


def _worker_name() -> str:
    """host:pid of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _plain_result(result: Any) -> dict:
    """The task's result as a dict of plain JSON values (NaN and inf as null: strict JSON), or TypeError."""
    from ...output.io import json_ready

    if not isinstance(result, Mapping):
        raise TypeError(f"task must return a dict, got {type(result).__name__}")
    return json.loads(json.dumps(json_ready(plain(result)), allow_nan=False))


def execute(params: dict, path: str, retries: int = 0) -> Record:
    """Run the task at path on one point here; an exception is retried `retries` times, then recorded."""
    task = load_task(path)
    wall_time, error, trace = 0.0, None, None
    for attempt in range(1, retries + 2):
        start = time.perf_counter()
        try:
            result = _plain_result(task(dict(params)))
        except Exception as exc:
            wall_time += time.perf_counter() - start
            error, trace = f"{type(exc).__name__}: {exc}", traceback.format_exc()
            continue
        wall_time += time.perf_counter() - start
        return {"status": "ok", "result": result, "error": None, "wall_time": wall_time,
                "attempts": attempt, "worker": _worker_name()}
    return {"status": "error", "result": None, "error": error, "traceback": trace,
            "wall_time": wall_time, "attempts": retries + 1, "worker": _worker_name()}


def crash_record(message: str, attempts: int) -> Record:
    """Error record for a point whose worker process died."""
    return {"status": "error", "result": None, "error": message, "wall_time": None, "attempts": attempts}
