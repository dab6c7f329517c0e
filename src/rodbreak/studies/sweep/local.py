"""Running a sweep's points here: one after the other in this process, or on a pool of spawned
local worker processes, where a point whose worker dies is run again alone and, if it kills that
process too, recorded as an error.

Local processes are started with "spawn" (safe with threads and numba/OpenMP in the parent), so
a script that calls run_sweep needs the usual ``if __name__ == "__main__":`` guard, and the task
must live in an importable module (not __main__ or a notebook cell).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures.process import BrokenProcessPool

from .tasks import Record, crash_record, execute

log = logging.getLogger("rodbreak.studies.sweep")

#: called with (key, parameters, record) as each point finishes
OnRecord = Callable[[str, dict, Record], None]


def run_inline(todo: list[tuple[str, dict]], path: str, retries: int, on_record: OnRecord) -> None:
    """Run the points one after the other in this process."""
    for key, params in todo:
        on_record(key, params, execute(params, path, retries))


def _worker_init(parent: int) -> None:
    """Worker start: ignore Ctrl-C (the sweep stops the workers) and exit if the sweep process
    (pid parent, taken in the sweep: a worker still importing when the sweep died has already
    been handed to another parent) dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def exit_when_orphaned() -> None:
        while os.getppid() == parent:
            time.sleep(0.25)
        os._exit(1)

    threading.Thread(target=exit_when_orphaned, name="rodbreak-sweep-orphan-watch", daemon=True).start()


def _new_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A pool of spawned worker processes (no fork: safe with threads and numba/OpenMP in the parent)."""
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                  initializer=_worker_init, initargs=(os.getpid(),))


def _stop_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Cancel queued points and end the worker processes now, without waiting for running points."""
    if hasattr(pool, "terminate_workers"):  # Python >= 3.14
        with contextlib.suppress(Exception):
            pool.terminate_workers()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()


def _drain_pool(queue: deque, path: str, workers: int, retries: int, on_record: OnRecord) -> list[tuple[str, dict]]:
    """Run queued points on one pool, at most one per worker at a time; the points running when a worker died."""
    pool = _new_pool(workers)
    running: dict[cf.Future, tuple[str, dict]] = {}
    suspects: list[tuple[str, dict]] = []
    try:
        while queue or running:
            with contextlib.suppress(BrokenProcessPool):  # a worker died: the running futures tell which points
                while queue and len(running) < workers:
                    running[pool.submit(execute, queue[0][1], path, retries)] = queue[0]
                    queue.popleft()
            if not running:  # broke with nothing running: go on with a new pool
                break
            done, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            if any(isinstance(future.exception(), BrokenProcessPool) for future in done):
                cf.wait(running)
            for future in [f for f in running if f.done()]:
                if isinstance(future.exception(), BrokenProcessPool):
                    suspects.append(running.pop(future))
                else:
                    on_record(*running.pop(future), future.result())
            if suspects:
                log.warning("a worker process died; re-running %d point(s) one at a time", len(suspects))
                break
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown()
    return suspects


def _run_isolated(key: str, params: dict, path: str, retries: int, on_record: OnRecord) -> None:
    """Run a point in a process of its own; record an error if it kills that process retries + 1 times."""
    for attempt in range(1, retries + 2):
        pool = _new_pool(1)
        try:
            record = pool.submit(execute, params, path, retries).result()
        except BrokenProcessPool:
            pool.shutdown()
            continue
        except BaseException:
            _stop_pool(pool)
            raise
        pool.shutdown()
        on_record(key, params, record)
        return
    on_record(key, params, crash_record(
        f"WorkerDied: the worker process died while running this point ({retries + 1} time(s) "
        "in a process of its own), e.g. a segfault, os._exit or the memory limit", retries + 1))


def run_local(todo: list[tuple[str, dict]], path: str, workers: int, retries: int, on_record: OnRecord) -> None:
    """Run the points on local worker processes; points running when a worker dies are re-run alone."""
    queue, suspects = deque(todo), []
    while queue:
        suspects += _drain_pool(queue, path, min(workers, len(queue)), retries, on_record)
    for key, params in suspects:
        _run_isolated(key, params, path, retries, on_record)


def default_workers() -> int:
    """CPUs this process may use (its affinity where the OS tells it, else os.cpu_count())."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1
